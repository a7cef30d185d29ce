"""Batched vector environments: every sub-environment's design trial evaluated in one compiled call.

``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` builds
:class:`SliderCrankClearanceVectorEnv`: a :class:`gymnasium.vector.VectorEnv` whose ``step`` hands all N designs
to :meth:`clearance_env.design.CounterweightProblem.evaluate_batch` at once (the flypast searches and the rigid
simulations run on numba threads over the batch), instead of N Python-level steps of N environment copies.

It behaves exactly like ``gymnasium.make_vec(id, num_envs=N, vectorization_mode="sync",
vector_kwargs={"autoreset_mode": AutoresetMode.SAME_STEP})``: sub-environment i draws its conditions from its
own generator seeded with ``seed + i`` (as ``SyncVectorEnv`` seeds its copies), every step terminates every
episode and resets it in the same step (``SAME_STEP`` autoreset: the step's info is under ``infos["final_info"]``
and its observation under ``infos["final_obs"]``; the returned observation is the next episode's), so the same
seeds and actions give the same rewards and infos in both modes.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .conditions import apply_conditions, reset_conditions
from .slider_crank import (
    SliderCrankClearanceContextualAllEnv,
    SliderCrankClearanceContextualEnv,
    SliderCrankClearanceContextualV0Env,
    SliderCrankClearanceEnv,
    SliderCrankClearanceV0Env,
    check_reset_conditions,
    condition_flags,
    warn_outside,
)

__all__ = [
    "SliderCrankClearanceVectorEnv",
    "make_contextual_all_vector_env",
    "make_contextual_vector_env",
    "make_contextual_vector_env_v0",
    "make_vector_env",
    "make_vector_env_v0",
]


class SliderCrankClearanceVectorEnv(VectorEnv):
    """N one-step design trials per step, evaluated as one batch (module docstring).

    Parameters
    ----------
    num_envs : int
        Number of sub-environments, >= 1.
    env_class : type
        The single-environment class whose arguments, spaces and conditions this vector env reproduces.
    **kwargs
        The arguments of ``env_class`` (``fidelity``, ``randomize`` / ``envelope``, reward weights, ...).
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}  # noqa: RUF012

    def __init__(self, num_envs: int = 1, env_class: type = SliderCrankClearanceEnv, **kwargs: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) or num_envs < 1:
            raise ValueError(f"num_envs = {num_envs!r} must be an integer >= 1")
        if kwargs.get("render_mode") is not None:
            raise ValueError(
                "the batched vector env does not render; use vectorization_mode='sync' to render"
            )
        kwargs.pop("render_mode", None)
        kwargs.pop("max_episode_steps", None)
        self._template = env_class(**kwargs)  # validates every argument, builds the problem and the spaces
        self.num_envs = int(num_envs)
        self.single_action_space = self._template.action_space
        self.single_observation_space = self._template.observation_space
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._rngs = [seeding.np_random(None)[0] for _ in range(self.num_envs)]
        self._conditions: list[dict[str, float]] = [self._template.conditions_space.lows()] * self.num_envs
        self._scenarios = [self._template.base_scenario] * self.num_envs

    @property
    def problem(self) -> Any:
        """The design problem (with its per-fidelity evaluation counts)."""
        return self._template.problem

    def _draw(self, i: int, given: Mapping[str, float] | None) -> dict[str, Any]:
        space = self._template.conditions_space
        self._conditions[i] = space.override(space.sample(self._rngs[i]), given)
        self._scenarios[i] = apply_conditions(self._template.base_scenario, self._conditions[i])
        return {"conditions": dict(self._conditions[i]), **condition_flags(space, self._conditions[i])}

    def _obs(self, i: int) -> np.ndarray:
        return self._template.conditions_space.normalize(self._conditions[i]).astype(np.float32)

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every sub-environment; ``seed`` an int (sub-env i gets ``seed + i``) or one seed per sub-env."""
        given = reset_conditions(options)  # refused before any state changes
        check_reset_conditions(self._template.conditions_space, given, self._template.refuse_unobserved)
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, int | np.integer):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be an int or {self.num_envs} seeds, got {len(seeds)}")
        for i, s in enumerate(seeds):
            if s is not None:
                self._rngs[i] = seeding.np_random(s)[0]
        infos: dict[str, Any] = {}
        for i in range(self.num_envs):
            infos = self._add_info(infos, self._draw(i, given), i)
        if given:  # the same conditions in every sub-env: one warning
            warn_outside(self._template.conditions_space, self._conditions[0])
        return np.stack([self._obs(i) for i in range(self.num_envs)]), infos

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Evaluate every sub-environment's design in one batch; every episode ends and restarts (same step)."""
        acts = np.asarray(actions)
        if acts.shape != (self.num_envs, 3):
            raise ValueError(f"actions must have shape ({self.num_envs}, 3), got {acts.shape}")
        trials = self._template.trials
        designs = np.stack([trials.design_from_action(a) for a in acts])
        outcomes = trials.run(designs, list(self._scenarios), list(self._conditions))
        rewards = np.array([r for r, _, _ in outcomes], dtype=np.float64)
        obs = np.empty((self.num_envs, *self.single_observation_space.shape), dtype=np.float32)
        infos: dict[str, Any] = {}
        for i, (_, info, _) in enumerate(outcomes):
            info.update(condition_flags(self._template.conditions_space, self._conditions[i]))
            infos = self._add_info(infos, {"final_obs": self._obs(i), "final_info": info}, i)
            infos = self._add_info(infos, self._draw(i, None), i)
            obs[i] = self._obs(i)
        done = np.ones(self.num_envs, dtype=np.bool_)
        return obs, rewards, done, np.zeros(self.num_envs, dtype=np.bool_), infos


def make_vector_env(num_envs: int = 1, **kwargs: Any) -> SliderCrankClearanceVectorEnv:
    """Vector entry point of ``SliderCrankClearance-v1``."""
    return SliderCrankClearanceVectorEnv(num_envs, SliderCrankClearanceEnv, **kwargs)


def make_contextual_vector_env(num_envs: int = 1, **kwargs: Any) -> SliderCrankClearanceVectorEnv:
    """Vector entry point of ``SliderCrankClearanceContextual-v1``."""
    return SliderCrankClearanceVectorEnv(num_envs, SliderCrankClearanceContextualEnv, **kwargs)


def make_contextual_all_vector_env(num_envs: int = 1, **kwargs: Any) -> SliderCrankClearanceVectorEnv:
    """Vector entry point of ``SliderCrankClearanceContextualAll-v1`` (tier a)."""
    return SliderCrankClearanceVectorEnv(num_envs, SliderCrankClearanceContextualAllEnv, **kwargs)


def make_vector_env_v0(num_envs: int = 1, **kwargs: Any) -> SliderCrankClearanceVectorEnv:
    """Vector entry point of the deprecated ``SliderCrankClearance-v0``."""
    return SliderCrankClearanceVectorEnv(num_envs, SliderCrankClearanceV0Env, **kwargs)


def make_contextual_vector_env_v0(num_envs: int = 1, **kwargs: Any) -> SliderCrankClearanceVectorEnv:
    """Vector entry point of the deprecated ``SliderCrankClearanceContextual-v0``."""
    return SliderCrankClearanceVectorEnv(num_envs, SliderCrankClearanceContextualV0Env, **kwargs)


del gym
