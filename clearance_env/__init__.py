"""clearance-env: slider-crank mechanisms with revolute-joint clearance.

Physics (nominal analysis, Haines' flypast criterion and chart, rigid and flexible clearance simulators) lives in
plain modules that never import gymnasium; the Gymnasium environments are thin wrappers in
:mod:`clearance_env.envs`.

Importing this package registers the environment ids with Gymnasium without importing Gymnasium itself: if
Gymnasium is already imported the ids are registered at once, otherwise as soon as it is (a post-import hook), so
``import clearance_env.rigid`` stays free of Gymnasium and ``import clearance_env; gymnasium.make(...)`` works in
either import order (also as ``gymnasium.make("clearance_env:SliderCrankClearance-v1")`` in subprocess workers).
"""

from ._registration import register_on_gymnasium_import
from ._version import __version__
from .params import (
    ClearanceJoint,
    ContactModel,
    Counterweight,
    FourBar,
    OperatingConditions,
    Scenario,
    SliderCrank,
    preset,
)

register_on_gymnasium_import()

__all__ = [
    "ClearanceJoint",
    "ContactModel",
    "Counterweight",
    "FourBar",
    "OperatingConditions",
    "Scenario",
    "SliderCrank",
    "__version__",
    "preset",
]
