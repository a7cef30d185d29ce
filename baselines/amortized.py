"""Amortized design: a policy trained over operating conditions against fixed designs and per-condition optimization.

The contextual environment (``SliderCrankClearanceContextual-v1``) draws the crank speed and the clearance per
episode and shows them to the agent, so a trained policy is a design rule: conditions in, counterweight out, in
one forward pass. It is judged on the package's held-out condition set
(:data:`clearance_env.envs.conditions.HELD_OUT_CONDITIONS`: 16 conditions inside the training envelope, 6 outside)
against:

(i)   the nominal optimum reused everywhere: the best design at the reference conditions (CMA-ES);
(ii)  the best robust fixed design: CMA-ES on the mean reward over a fixed sample of training conditions;
(iii) per-condition optimization, the upper bound: CMA-ES on each held-out condition at its own budget.

Reported per method: mean reward (inside and outside the envelope), conditions that lose contact, and the cost of
a NEW condition (simulator calls: 0 for a policy or a fixed design, the optimizer's budget for (iii)). Every
design is scored by the same reward (:mod:`clearance_env.rewards`) with the rigid simulator.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from clearance_env.design import CounterweightProblem
from clearance_env.envs.conditions import (
    CONTEXTUAL_ENVELOPE,
    HELD_OUT_CONDITIONS,
    ConditionSpace,
    apply_conditions,
)
from clearance_env.params import preset

from .methods import RL_ALGOS, RewardFunction, cma_es, make_agent

__all__ = ["ENV_ID", "evaluate_designs", "fixed_design_baselines", "per_condition_optimum", "train_policy"]

ENV_ID = "SliderCrankClearanceContextual-v1"
REVOLUTIONS = 4.0


def _problem() -> CounterweightProblem:
    return CounterweightProblem(
        preset("paper"), objective="mass-and-inertia", fidelity="rigid", revolutions=REVOLUTIONS
    )


def evaluate_designs(designs: np.ndarray, conditions: list[dict[str, float]]) -> list[dict[str, Any]]:
    """Reward terms of ``designs[i]`` at ``conditions[i]`` (one batched rigid evaluation)."""
    problem = _problem()
    scs = [apply_conditions(problem.scenario, c) for c in conditions]
    from clearance_env.rewards import reward_terms

    evs = problem.evaluate_batch(np.asarray(designs, dtype=float), scs)
    return [reward_terms(ev.objective, ev) for ev in evs]


def _summary(terms: list[dict[str, Any]]) -> dict[str, Any]:
    rewards = np.array([t["reward"] for t in terms])
    lost = np.array([t["loss_events_per_rev"] > 0 for t in terms])
    inside = np.arange(len(terms)) < 16
    return {
        "mean_reward": float(rewards.mean()),
        "mean_reward_inside": float(rewards[inside].mean()),
        "mean_reward_outside": float(rewards[~inside].mean()) if (~inside).any() else None,
        "conditions_losing_contact": int(lost.sum()),
        "conditions_losing_contact_inside": int(lost[inside].sum()),
        "rewards": rewards.tolist(),
    }


def train_policy(
    algo: str, steps: int, seed: int, *, num_envs: int = 4, save: Path | None = None, checkpoints: int = 3
) -> dict[str, Any]:
    """Train ``algo`` on the contextual env (batched vector env, ``num_envs`` trials per step) and score the
    deployable deterministic policy on the held-out set; with ``save`` the model is written there (SB3 ``.zip``)
    with a JSON sidecar (algorithm, env id, envelope, steps, seed)."""
    import gymnasium as gym

    import clearance_env  # noqa: F401  (registers the ids)
    from clearance_env.envs.sb3 import VectorEnvAdapter

    t0 = time.perf_counter()
    venv = VectorEnvAdapter(gym.make_vec(ENV_ID, num_envs=num_envs, revolutions=REVOLUTIONS))
    venv.seed(seed)
    model = make_agent(algo, venv, steps, seed)
    curve: list[tuple[int, float]] = []
    chunk = max(num_envs, (steps // checkpoints) // num_envs * num_envs)
    done = 0
    while done < steps:
        n = min(chunk, steps - done)
        model.learn(total_timesteps=n, reset_num_timesteps=False)
        done = int(model.num_timesteps)
        curve.append((done, policy_score(model)["mean_reward"]))
    score = policy_score(model)
    out = {
        "method": f"{algo} policy (contextual)",
        "algo": algo,
        "seed": seed,
        "train_steps": int(model.num_timesteps),
        "train_simulations": int(model.num_timesteps),
        "cost_per_new_condition": 0,
        "curve": curve,
        "wall_time_s": time.perf_counter() - t0,
        **score,
    }
    if save is not None:
        save.parent.mkdir(parents=True, exist_ok=True)
        model.save(save)
        save.with_suffix(".json").write_text(
            json.dumps(
                {
                    "algo": algo,
                    "env_id": ENV_ID,
                    "envelope": CONTEXTUAL_ENVELOPE,
                    "steps": out["train_steps"],
                    "seed": seed,
                    "revolutions": REVOLUTIONS,
                },
                indent=1,
            )
            + "\n"
        )
    venv.close()
    return out


def policy_designs(model: Any, conditions: list[dict[str, float]] | None = None) -> np.ndarray:
    """The deterministic policy's designs for ``conditions`` (default: the held-out set; one forward pass each)."""
    conditions = list(HELD_OUT_CONDITIONS) if conditions is None else conditions
    problem = _problem()
    space = ConditionSpace.around(problem.scenario, CONTEXTUAL_ENVELOPE)
    obs = np.stack([space.normalize(space.override(space.lows(), c)) for c in conditions]).astype(np.float32)
    actions, _ = model.predict(obs, deterministic=True)
    return np.stack([problem.bounds.from_unit(a) for a in actions])


def policy_score(model: Any) -> dict[str, Any]:
    """Held-out summary of a policy."""
    conds = list(HELD_OUT_CONDITIONS)
    return _summary(evaluate_designs(policy_designs(model, conds), conds))


def fixed_design_baselines(budget: int, n_train_conditions: int, seed: int) -> list[dict[str, Any]]:
    """(i) the nominal optimum reused, (ii) the robust fixed design over sampled training conditions."""
    conds = list(HELD_OUT_CONDITIONS)
    problem = _problem()
    out = []
    t0 = time.perf_counter()
    nominal = cma_es(problem, budget, seed=seed)
    out.append(
        {
            "method": "nominal optimum reused (CMA-ES)",
            "seed": seed,
            "design": nominal.x.tolist(),
            "train_simulations": int(nominal.nfev_sim),
            "cost_per_new_condition": 0,
            "wall_time_s": time.perf_counter() - t0,
            **_summary(evaluate_designs(np.tile(nominal.x, (len(conds), 1)), conds)),
        }
    )
    t0 = time.perf_counter()
    space = ConditionSpace.around(problem.scenario, CONTEXTUAL_ENVELOPE)
    rng = np.random.default_rng(10_000 + seed)
    train = [apply_conditions(problem.scenario, space.sample(rng)) for _ in range(n_train_conditions)]
    robust = cma_es(
        problem, budget * n_train_conditions, seed=seed, reward=RewardFunction(problem, scenarios=train)
    )
    out.append(
        {
            "method": f"robust fixed design (CMA-ES over {n_train_conditions} training conditions)",
            "seed": seed,
            "design": robust.x.tolist(),
            "train_simulations": int(robust.nfev_sim),
            "cost_per_new_condition": 0,
            "wall_time_s": time.perf_counter() - t0,
            **_summary(evaluate_designs(np.tile(robust.x, (len(conds), 1)), conds)),
        }
    )
    return out


def per_condition_optimum(budget: int, seed: int) -> dict[str, Any]:
    """(iii) CMA-ES on every held-out condition, ``budget`` simulator calls each (the upper bound)."""
    t0 = time.perf_counter()
    base = _problem()
    designs = []
    for c in HELD_OUT_CONDITIONS:
        designs.append(cma_es(base.with_scenario(apply_conditions(base.scenario, c)), budget, seed=seed).x)
    conds = list(HELD_OUT_CONDITIONS)
    return {
        "method": "per-condition optimization (CMA-ES, upper bound)",
        "seed": seed,
        "train_simulations": 0,
        "cost_per_new_condition": int(budget),
        "wall_time_s": time.perf_counter() - t0,
        **_summary(evaluate_designs(np.array(designs), conds)),
    }


del RL_ALGOS
