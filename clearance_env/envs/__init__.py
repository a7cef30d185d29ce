"""Gymnasium environments over the clearance-joint physics, registered on ``import clearance_env``.

Gymnasium 1.x has no plugin entry points, so the ids are registered here, once (``import clearance_env``
arranges it without importing Gymnasium itself, :mod:`clearance_env._registration`):

* ``SliderCrankClearance-v1``: one design trial per episode (:class:`SliderCrankClearanceEnv`); batched vector
  entry point :func:`clearance_env.envs.vector.make_vector_env`.
* ``SliderCrankClearanceContextual-v1``: one trial per episode at conditions drawn from an envelope and observed
  (:class:`SliderCrankClearanceContextualEnv`); batched vector entry point.
* ``SliderCrankClearanceRefine-v1``: several trials per episode, the last one observed
  (:class:`SliderCrankClearanceRefineEnv`, 8 trials by the registry's time limit).
* Benchmark tiers: ``SliderCrankClearanceContextualAll-v1`` (a: all five conditions vary),
  ``SliderCrankClearanceSequential-v1`` (c: hidden conditions, trial budget, history observed, scored on the
  final design), ``SliderCrankClearanceMultiFidelity-v1`` (d: each trial chooses its fidelity and pays for it).
* ``FourBarClearance-v1`` and ``FourBarClearanceContextual-v1``: the first two on the crank-rocker four-bar
  (``mechanism="four-bar"``; default envelope :data:`clearance_env.envs.conditions.FOUR_BAR_ENVELOPE`).
* The ``-v0`` ids stay registered with their v0 behaviour; Gymnasium's ``make`` warns that they are out of
  date (``DeprecationWarning``). Each class docstring's *Version History* says what changed.
"""

from __future__ import annotations

import gymnasium

from .conditions import CONTEXTUAL_ENVELOPE, FULL_ENVELOPE, HELD_OUT_CONDITIONS
from .sequential import SliderCrankClearanceMultiFidelityEnv, SliderCrankClearanceSequentialEnv
from .slider_crank import (
    SliderCrankClearanceContextualAllEnv,
    SliderCrankClearanceContextualEnv,
    SliderCrankClearanceEnv,
    SliderCrankClearanceRefineEnv,
)

__all__ = [
    "CONTEXTUAL_ENVELOPE",
    "FULL_ENVELOPE",
    "HELD_OUT_CONDITIONS",
    "IDS",
    "SliderCrankClearanceContextualAllEnv",
    "SliderCrankClearanceContextualEnv",
    "SliderCrankClearanceEnv",
    "SliderCrankClearanceMultiFidelityEnv",
    "SliderCrankClearanceRefineEnv",
    "SliderCrankClearanceSequentialEnv",
    "register_envs",
]

_MODULE = "clearance_env.envs"
_SC = f"{_MODULE}.slider_crank"
IDS = {
    "SliderCrankClearance-v1": dict(
        entry_point=f"{_SC}:SliderCrankClearanceEnv", vector_entry_point=f"{_MODULE}.vector:make_vector_env"
    ),
    "SliderCrankClearanceContextual-v1": dict(
        entry_point=f"{_SC}:SliderCrankClearanceContextualEnv",
        vector_entry_point=f"{_MODULE}.vector:make_contextual_vector_env",
    ),
    "SliderCrankClearanceRefine-v1": dict(
        entry_point=f"{_SC}:SliderCrankClearanceRefineEnv", max_episode_steps=8
    ),
    "SliderCrankClearanceContextualAll-v1": dict(
        entry_point=f"{_SC}:SliderCrankClearanceContextualAllEnv",
        vector_entry_point=f"{_MODULE}.vector:make_contextual_all_vector_env",
    ),
    "SliderCrankClearanceSequential-v1": dict(
        entry_point=f"{_MODULE}.sequential:SliderCrankClearanceSequentialEnv"
    ),
    "SliderCrankClearanceMultiFidelity-v1": dict(
        entry_point=f"{_MODULE}.sequential:SliderCrankClearanceMultiFidelityEnv"
    ),
    # the four-bar of examples/four_bar.toml (clearance at A, coupler counterweight): the same classes
    "FourBarClearance-v1": dict(
        entry_point=f"{_SC}:SliderCrankClearanceEnv", kwargs={"mechanism": "four-bar"}
    ),
    "FourBarClearanceContextual-v1": dict(
        entry_point=f"{_SC}:SliderCrankClearanceContextualEnv", kwargs={"mechanism": "four-bar"}
    ),
    # deprecated: v0 behaviour, Gymnasium warns on make
    "SliderCrankClearance-v0": dict(
        entry_point=f"{_SC}:SliderCrankClearanceV0Env",
        vector_entry_point=f"{_MODULE}.vector:make_vector_env_v0",
    ),
    "SliderCrankClearanceContextual-v0": dict(
        entry_point=f"{_SC}:SliderCrankClearanceContextualV0Env",
        vector_entry_point=f"{_MODULE}.vector:make_contextual_vector_env_v0",
    ),
    "SliderCrankClearanceRefine-v0": dict(
        entry_point=f"{_SC}:SliderCrankClearanceRefineV0Env", max_episode_steps=8
    ),
}
"""Registration arguments of every id."""


def register_envs() -> None:
    """Register every id (idempotent)."""
    for env_id, kwargs in IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, **kwargs)


register_envs()
