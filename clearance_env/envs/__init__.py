"""Gymnasium environments over the clearance-joint physics, registered on ``import clearance_env``.

Gymnasium 1.x has no plugin entry points, so the ids are registered here, once:

* ``SliderCrankClearance-v0``: one design trial per episode (:class:`SliderCrankClearanceEnv`).
* ``SliderCrankClearanceRefine-v0``: several trials per episode, the last one observed
  (:class:`SliderCrankClearanceRefineEnv`, 8 trials by the registry's time limit).
"""

from __future__ import annotations

import gymnasium

from .slider_crank import SliderCrankClearanceEnv, SliderCrankClearanceRefineEnv

__all__ = ["SliderCrankClearanceEnv", "SliderCrankClearanceRefineEnv", "register_envs"]

_IDS = {
    "SliderCrankClearance-v0": dict(entry_point="clearance_env.envs.slider_crank:SliderCrankClearanceEnv"),
    "SliderCrankClearanceRefine-v0": dict(
        entry_point="clearance_env.envs.slider_crank:SliderCrankClearanceRefineEnv", max_episode_steps=8
    ),
}


def register_envs() -> None:
    """Register both ids (idempotent)."""
    for env_id, kwargs in _IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, **kwargs)


register_envs()
