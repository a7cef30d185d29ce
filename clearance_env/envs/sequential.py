"""Sequential tiers of the benchmark: design under hidden conditions with a trial budget.

Tier (c), :class:`SliderCrankClearanceSequentialEnv`: the operating conditions are drawn per episode and NOT
observed; the agent has a budget of trials, sees the step index and the whole trial history, and is scored on its
final design only. Tier (d), :class:`SliderCrankClearanceMultiFidelityEnv`: the same, but each trial chooses its
fidelity (Haines' chart, rigid links, flexible links), each with a cost in simulated seconds charged against a
budget, and the final design is scored by the rigid-link simulator whatever the fidelity chosen for it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, SupportsFloat

import numpy as np
from gymnasium import spaces

from ..params import Scenario
from .conditions import CONTEXTUAL_ENVELOPE
from .slider_crank import _ClearanceDesignEnv, condition_flags
from .trials import DesignTrials

__all__ = [
    "FIDELITY_COST_S",
    "HISTORY_FEATURES",
    "SliderCrankClearanceMultiFidelityEnv",
    "SliderCrankClearanceSequentialEnv",
]

HISTORY_FEATURES = 7
"""Features per past trial: design (3, normalized to the bounds), tanh(L / 5), margin M clipped to [-1, 1],
tanh(J / inertia_ref / 10), +1 / -1 contact lost / kept (all 0 for a trial not made yet)."""

FIDELITY_COST_S: dict[str, float] = {"chart": 0.001, "rigid": 0.01, "flexible": 0.2}
"""Nominal cost of one trial [s]: the order of the measured wall time per trial on one core
(docs/environments.md, Fidelities: rigid about 100 trials/s, flexible about 5/s; the chart about 1000/s). A fixed
number, not a measured time, so that the same seed gives the same numbers."""


def _features(trials: DesignTrials, info: Mapping[str, Any], inertia_ref: float) -> np.ndarray:
    x = np.array([info["design"]["m"], info["design"]["a"], info["design"]["b"]])
    lost = bool(info["contact_lost"])
    return np.concatenate(
        [
            np.clip(trials.problem.bounds.to_unit(x), -1.0, 1.0),
            [
                np.tanh(info["loss_events_per_rev"] / 5.0),
                float(np.clip(info["contact_margin"], -1.0, 1.0)),
                np.tanh(info["objective"] / inertia_ref / 10.0),
                1.0 if lost else -1.0,
            ],
        ]
    )


class SliderCrankClearanceSequentialEnv(_ClearanceDesignEnv):
    """Tier (c): refine a design over a trial budget at conditions the agent does not see.

    ## Description
    Each episode draws operating conditions from ``envelope`` (default
    :data:`clearance_env.envs.conditions.CONTEXTUAL_ENVELOPE`) and hides them: the agent learns about them only
    through its trials. It has ``budget`` trials (default 8); each is one rigid-link evaluation of a design, and
    the observation holds the step index and every past trial. The episode is scored on the LAST design only
    (simple regret): a constant action cannot be near-optimal across episodes, because the best design moves
    with the hidden conditions. Registered as ``SliderCrankClearanceSequential-v1``.

    ## Action Space
    ``Box(-1, 1, (3,), float32)``: the design (m, a, b), mapped and clipped as in
    :class:`clearance_env.envs.slider_crank.SliderCrankClearanceEnv`.

    ## Observation Space
    ``Box(-1, 1, (1 + 7 budget,), float32)``: index 0 is the step index ``2 t / budget - 1`` (-1 before the
    first trial); then ``budget`` slots of 7 features, slot i the i-th trial (0 until it is made): design
    normalized to the bounds (3), tanh(L / 5), contact margin M clipped to [-1, 1], tanh(J / inertia_ref / 10),
    +1 if it lost contact and -1 if not. The conditions are not observed.

    ## Rewards
    0 for every trial but the last; the last trial's reward is the reward of
    :class:`clearance_env.envs.slider_crank.SliderCrankClearanceEnv` for that design at the hidden conditions.
    ``info["trial_reward"]`` holds each trial's own reward (for analysis, not for the agent's credit).

    ## Starting State
    Conditions drawn from ``self.np_random`` over the envelope; ``reset(options={"conditions": {...}})`` sets
    them (evaluation at held-out conditions), flagged as in v1 when outside.

    ## Episode End
    ``terminated=True`` after ``budget`` trials.

    ## Arguments
    Those of :class:`clearance_env.envs.slider_crank.SliderCrankClearanceEnv` except ``randomize``; ``envelope``
    (as the contextual env), ``budget`` (trials, an integer in [1, 64]).

    ## Version History
    * v1: first release.
    """

    def __init__(
        self,
        scenario: Scenario | str = "paper",
        *,
        envelope: Mapping[str, tuple[float, float]] | None = None,
        budget: int = 8,
        **kwargs: Any,
    ) -> None:
        if "randomize" in kwargs:
            raise ValueError("the sequential environment takes 'envelope', not 'randomize'")
        if isinstance(budget, bool) or not isinstance(budget, int | np.integer) or not 1 <= budget <= 64:
            raise ValueError(f"budget = {budget!r} must be an integer in [1, 64] (trials per episode)")
        super().__init__(
            scenario, randomize=dict(CONTEXTUAL_ENVELOPE if envelope is None else envelope), **kwargs
        )
        self.budget = int(budget)
        self.observation_space = spaces.Box(
            -1.0, 1.0, shape=(1 + HISTORY_FEATURES * self.budget,), dtype=np.float32
        )
        self._history = np.zeros((self.budget, HISTORY_FEATURES))
        self._t = 0

    def _on_reset(self) -> None:
        self._history = np.zeros((self.budget, HISTORY_FEATURES))
        self._t = 0

    def _obs(self) -> np.ndarray:
        index = 2.0 * self._t / self.budget - 1.0
        return np.concatenate([[index], self._history.ravel()]).astype(np.float32)

    def _record(self, info: dict[str, Any], reward: float) -> tuple[float, bool]:
        self._history[self._t] = _features(self.trials, info, self.inertia_ref)
        self._t += 1
        info["trial_reward"] = reward
        info["trial_index"] = self._t
        done = self._t >= self.budget
        return (reward if done else 0.0), done

    def step(self, action: np.ndarray) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._t >= self.budget:
            raise RuntimeError("step() after the episode ended: call reset()")
        reward, info = self._trial(action)
        out, done = self._record(info, reward)
        return self._obs(), out, done, False, info


class SliderCrankClearanceMultiFidelityEnv(SliderCrankClearanceSequentialEnv):
    """Tier (d): the sequential tier where each trial picks its fidelity and pays for it in simulated seconds.

    ## Description
    As :class:`SliderCrankClearanceSequentialEnv` (hidden conditions, history observed), with a fourth action
    that chooses the trial's fidelity: ``a[3] < -1/3`` Haines' chart (no simulation), ``[-1/3, 1/3)`` rigid
    links, ``>= 1/3`` flexible links (the seed's model). Each costs :data:`FIDELITY_COST_S` (0.001, 0.01, 0.2 s)
    from a budget of ``cost_budget`` seconds (default 0.5). The episode ends when the next trial can no longer be
    paid at the cheapest fidelity or after ``budget`` trials; its final design, the last one tried, is scored by
    the rigid-link simulator (an extra evaluation the agent does not pay for). Registered as
    ``SliderCrankClearanceMultiFidelity-v1``.

    ## Action Space
    ``Box(-1, 1, (4,), float32)``: the design (m, a, b) and the fidelity selector.

    ## Observation Space
    ``Box(-1, 1, (2 + 8 budget,), float32)``: the step index (as tier (c)), the budget left
    ``2 s_left / cost_budget - 1``, then ``budget`` slots of 8 features: the 7 of tier (c) and the fidelity used
    (-1 chart, 0 rigid, 1 flexible; 0 for an empty slot too, so read it with the slot's design).

    ## Rewards
    0 until the last trial; then the rigid-link reward of the final design at the hidden conditions.
    ``info["cost_s"]`` is each trial's cost, ``info["cost_spent_s"]`` the total, ``info["trial_reward"]`` the
    trial's own reward at its fidelity, and at the end ``info["final_reward"]``.

    ## Starting State
    As :class:`SliderCrankClearanceSequentialEnv`.

    ## Episode End
    ``terminated=True`` when the budget cannot pay another chart trial or after ``budget`` trials.

    ## Arguments
    Those of :class:`SliderCrankClearanceSequentialEnv` (``fidelity`` is not accepted: the action chooses it),
    ``cost_budget`` [s] in (0, 1e4]; ``budget`` (default 16) caps the trials.

    ## Version History
    * v1: first release.
    """

    FIDELITY_ORDER = ("chart", "rigid", "flexible")

    def __init__(
        self, scenario: Scenario | str = "paper", *, cost_budget: float = 0.5, budget: int = 16, **kwargs: Any
    ) -> None:
        if "fidelity" in kwargs:
            raise ValueError(
                "the multi-fidelity environment chooses the fidelity by its action: no 'fidelity'"
            )
        cost = float(cost_budget) if isinstance(cost_budget, int | float) else float("nan")
        if not (0.0 < cost <= 1e4):
            raise ValueError(f"cost_budget = {cost_budget!r} must be in (0, 1e4] simulated seconds")
        super().__init__(scenario, fidelity="rigid", budget=budget, **kwargs)
        self.cost_budget = cost
        self._trials_at = {"rigid": self.trials}
        for fid in ("chart", "flexible"):
            self._trials_at[fid] = DesignTrials(
                self.base_scenario,
                fidelity=fid,
                objective=self.trials.problem.objective_name,
                bounds=self.trials.problem.bounds,
                reference_length=self.trials.problem.reference_length,
                revolutions=self.trials.problem.revolutions,
                simulation_options=None,
                reward_weights=self.trials.weights,
            )
        self.action_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        self.observation_space = spaces.Box(
            -1.0, 1.0, shape=(2 + (HISTORY_FEATURES + 1) * self.budget,), dtype=np.float32
        )
        self._fid = np.zeros(self.budget)
        self._spent = 0.0

    def _on_reset(self) -> None:
        super()._on_reset()
        self._fid = np.zeros(self.budget)
        self._spent = 0.0

    def _obs(self) -> np.ndarray:
        index = 2.0 * self._t / self.budget - 1.0
        left = 2.0 * max(0.0, self.cost_budget - self._spent) / self.cost_budget - 1.0
        slots = np.concatenate([self._history, self._fid[:, None]], axis=1)
        return np.concatenate([[index, left], slots.ravel()]).astype(np.float32)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._t >= self.budget or self._spent + FIDELITY_COST_S["chart"] > self.cost_budget * (1 + 1e-12):
            raise RuntimeError("step() after the episode ended: call reset()")
        raw = np.asarray(action)
        if raw.shape != (4,):
            raise ValueError(f"action must have shape (4,), got {raw.shape}")
        selector = float(np.clip(raw.astype(np.float64)[3], -1.0, 1.0))
        k = 0 if selector < -1.0 / 3.0 else (1 if selector < 1.0 / 3.0 else 2)
        left = self.cost_budget - self._spent
        while k > 0 and FIDELITY_COST_S[self.FIDELITY_ORDER[k]] > left * (1 + 1e-12):
            k -= 1  # the budget cannot pay it: the next cheaper fidelity
        fid = self.FIDELITY_ORDER[k]
        trials = self._trials_at[fid]
        x = trials.design_from_action(raw[:3])
        reward, info, ev = trials.run(x[None], [self._scenario], [self._conditions])[0]
        info.update(condition_flags(self.conditions_space, self._conditions))
        self._last = ev
        cost = FIDELITY_COST_S[fid]
        self._spent += cost
        self._fid[self._t] = float(k - 1)
        info.update(cost_s=cost, cost_spent_s=self._spent, fidelity=fid)
        self._history[self._t] = _features(trials, info, self.inertia_ref)
        self._t += 1
        info["trial_reward"] = reward
        info["trial_index"] = self._t
        done = self._t >= self.budget or self._spent + FIDELITY_COST_S["chart"] > self.cost_budget * (
            1 + 1e-12
        )
        out = 0.0
        if done:  # the final design scored with rigid links (the trial itself if it was rigid)
            final, final_info = reward, info
            if fid != "rigid":
                final, final_info, _ = self.trials.run(x[None], [self._scenario], [self._conditions])[0]
            out = final
            info["final_reward"] = final
            info["final_contact_lost"] = final_info["contact_lost"]
        return self._obs(), out, done, False, info
