"""clearance-env: slider-crank mechanisms with revolute-joint clearance.

Physics (nominal analysis, Haines' flypast criterion and chart, rigid and flexible clearance simulators)
lives in plain modules that never import gymnasium; the Gymnasium environments are thin wrappers in
:mod:`clearance_env.envs`, registered when this package is imported.
"""

from .params import (
    ClearanceJoint,
    ContactModel,
    Counterweight,
    OperatingConditions,
    Scenario,
    SliderCrank,
    preset,
)

__version__ = "0.1.0"

from . import envs as envs  # registers the Gymnasium ids (needs __version__ first)

__all__ = [
    "ClearanceJoint",
    "ContactModel",
    "Counterweight",
    "OperatingConditions",
    "Scenario",
    "SliderCrank",
    "__version__",
    "preset",
]
