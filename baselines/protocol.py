"""The evaluation protocol of the amortized-design benchmark (docs: Evaluation protocol).

Held-out conditions come from published seeds (:data:`SEEDS`) through the environment's own sampler
(:meth:`clearance_env.envs.conditions.ConditionSpace.sample`), so anyone regenerates them exactly:

* ``test``: :data:`SIZES` ["test"] (100) conditions inside the tier's envelope, the score;
* ``outside``: 20 conditions outside it (each varying condition drawn uniformly, in its sampling coordinate, over
  the envelope widened by a quarter of its width at both ends, kept when at least one lies outside the envelope:
  observed within +-1.5, never clipped), scored separately: no claim rests on them;
* ``validation``: 32 conditions inside, for checkpoint selection only (never scored);
* ``train``: 30 conditions inside, where the non-RL amortizers fit their regressions.

Every method is scored on the same conditions by the same reward (:mod:`clearance_env.rewards`, rigid links, 4
revolutions as the environment) and summarized by :mod:`baselines.statistics`: the interquartile mean (IQM) over
runs x conditions with stratified-bootstrap 95 % intervals, the probability of improvement over the best fixed
design, the contact-loss rate (fraction of run-condition pairs with a loss event) and the normalized score
(0 = the original mechanism, no counterweight; 1 = the per-condition CMA-ES optimum at :data:`OPTIMUM_BUDGET`
simulator calls). Checkpoint selection: an RL run is evaluated every quarter of its training on the validation set
and the checkpoint with the highest mean validation reward is the selected policy; final and selected policies
are both reported.

``python -m baselines.protocol run --tier contextual --stage optima`` (stages ``optima``, ``fixed``,
``amortizers``, ``agents``, then ``report``) writes ``results/protocol/<tier>/<stage>.json`` and the report
``results/protocol/<tier>/report.md``; ``python -m baselines.protocol run-all --tier contextual --steps 1000``
runs every stage not yet written, then the report.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from clearance_env.envs.conditions import (
    CONDITIONS,
    CONTEXTUAL_ENVELOPE,
    FULL_ENVELOPE,
    LOG_SAMPLED,
    ConditionSpace,
)

__all__ = [
    "OPTIMUM_BUDGET",
    "SEEDS",
    "SIZES",
    "TIERS",
    "batched_cma_es",
    "condition_sets",
    "features",
    "score_designs",
]

TIERS: dict[str, tuple[str, Mapping[str, tuple[float, float]]]] = {
    "contextual": ("SliderCrankClearanceContextual-v1", CONTEXTUAL_ENVELOPE),
    "all": ("SliderCrankClearanceContextualAll-v1", FULL_ENVELOPE),
}
"""Tier name -> (environment id, envelope)."""
SEEDS = {"test": 230_001, "outside": 230_002, "validation": 230_003, "train": 230_004}
"""The published seeds of the condition sets."""
SIZES = {"test": 100, "outside": 20, "validation": 32, "train": 30}
OPTIMUM_BUDGET = 56
"""Simulator calls of the per-condition CMA-ES optimum (8 generations of 7)."""
POPSIZE = 7
RESULTS = Path("results/protocol")


def space_of(tier: str) -> ConditionSpace:
    from clearance_env.params import preset

    if tier not in TIERS:
        raise ValueError(f"tier = {tier!r} must be one of {tuple(TIERS)}")
    return ConditionSpace.around(preset("paper"), TIERS[tier][1])


def _from_unit(space: ConditionSpace, u: np.ndarray) -> dict[str, float]:
    out = {}
    for k, uk in zip(CONDITIONS, u, strict=True):
        lo, hi = space.ranges[k]
        if hi == lo:
            out[k] = lo
        elif LOG_SAMPLED[k]:
            out[k] = math.exp(math.log(lo) + float(uk) * (math.log(hi) - math.log(lo)))
        else:
            out[k] = lo + float(uk) * (hi - lo)
    return out


def condition_sets(tier: str) -> dict[str, list[dict[str, float]]]:
    """The protocol's condition sets of ``tier`` (module docstring), regenerated from :data:`SEEDS`."""
    space = space_of(tier)
    sets = {}
    for name in ("test", "validation", "train"):
        rng = np.random.default_rng(SEEDS[name])
        sets[name] = [space.sample(rng) for _ in range(SIZES[name])]
    rng = np.random.default_rng(SEEDS["outside"])
    varying = [CONDITIONS.index(k) for k in space.varying]
    outside: list[dict[str, float]] = []
    while len(outside) < SIZES["outside"]:
        u = rng.uniform(-0.25, 1.25, len(CONDITIONS))
        if np.any((u[varying] < 0.0) | (u[varying] > 1.0)):
            outside.append(_from_unit(space, u))
    sets["outside"] = outside
    return sets


def features(space: ConditionSpace, conditions: Sequence[Mapping[str, float]]) -> np.ndarray:
    """The observation of each condition (as the environment gives it), ``(n, 5)`` float32."""
    return np.stack([space.normalize(c) for c in conditions]).astype(np.float32)


def score_designs(units: np.ndarray, conditions: Sequence[Mapping[str, float]]) -> dict[str, np.ndarray]:
    """Reward and contact loss of unit-box designs ``units[i]`` at ``conditions[i]`` (one batched evaluation)."""
    from .amortized import _problem, evaluate_designs

    bounds = _problem().bounds
    designs = np.stack([bounds.from_unit(u) for u in np.asarray(units, dtype=float)])
    terms = evaluate_designs(designs, list(conditions))
    return {
        "reward": np.array([t["reward"] for t in terms]),
        "lost": np.array([t["loss_events_per_rev"] > 0 for t in terms]),
    }


def batched_cma_es(
    conditions: Sequence[Mapping[str, float]],
    budget: int,
    *,
    seed: int = 0,
    x0: np.ndarray | None = None,
    sigma0: float = 0.5,
) -> dict[str, Any]:
    """CMA-ES on every condition in lockstep (one batched evaluation per generation), ``budget`` calls each.

    ``x0`` (``(n, 3)`` unit-box designs, e.g. a regression's) warm-starts it: the start itself is evaluated first
    (1 call, so the curve starts at the regression's score) and the search starts there with ``sigma0``.
    Returns ``units`` (best designs), ``reward``, ``lost`` (of the best) and ``history``: the calls and the
    best-so-far reward per condition after each generation.
    """
    import cma

    n = len(conditions)
    start = np.zeros((n, 3)) if x0 is None else np.clip(np.asarray(x0, dtype=float), -1.0, 1.0)
    es = [
        cma.CMAEvolutionStrategy(
            start[i],
            sigma0,
            {"bounds": [-1.0, 1.0], "seed": seed * 100_003 + i + 1, "verbose": -9, "popsize": POPSIZE},
        )
        for i in range(n)
    ]
    best_r = np.full(n, -np.inf)
    best_u = start.copy()
    best_lost = np.ones(n, dtype=bool)
    history: list[tuple[int, list[float]]] = []
    calls = 0
    if x0 is not None:
        s = score_designs(start, conditions)
        best_r, best_lost, calls = s["reward"].copy(), s["lost"].copy(), 1
        history.append((calls, best_r.tolist()))
    while calls + POPSIZE <= budget:
        asks = [np.asarray(e.ask()) for e in es]
        u = np.clip(np.concatenate(asks), -1.0, 1.0)
        s = score_designs(u, [c for c in conditions for _ in range(POPSIZE)])
        r = s["reward"].reshape(n, POPSIZE)
        lost = s["lost"].reshape(n, POPSIZE)
        for i in range(n):
            es[i].tell(list(asks[i]), list(-r[i]))
            j = int(np.argmax(r[i]))
            if r[i, j] > best_r[i]:
                best_r[i], best_u[i], best_lost[i] = r[i, j], u[i * POPSIZE + j], lost[i, j]
        calls += POPSIZE
        history.append((calls, best_r.tolist()))
    return {
        "units": best_u.tolist(),
        "reward": best_r.tolist(),
        "lost": best_lost.tolist(),
        "history": history,
    }


# -- stages ----------------------------------------------------------------------------------------------------
def _out(tier: str, stage: str) -> Path:
    return RESULTS / tier / f"{stage}.json"


def _save(tier: str, stage: str, data: dict[str, Any]) -> None:
    path = _out(tier, stage)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=None, separators=(",", ":")) + "\n")


def _load(tier: str, stage: str) -> dict[str, Any]:
    path = _out(tier, stage)
    if not path.is_file():
        raise ValueError(
            f"{path}: run the stage {stage!r} first (python -m baselines.protocol run --stage {stage})"
        )
    return json.loads(path.read_text())


def _scored(units: np.ndarray, sets: Mapping[str, list[dict[str, float]]]) -> dict[str, Any]:
    """Scores of one design rule on the test and outside sets: ``units`` maps a set name to ``(n, 3)``."""
    out = {}
    for name in ("test", "outside"):
        s = score_designs(units[name], sets[name])
        out[name] = {"reward": s["reward"].tolist(), "lost": s["lost"].tolist()}
    return out


def stage_optima(tier: str, budget: int = OPTIMUM_BUDGET) -> dict[str, Any]:
    """Per-condition CMA-ES optima on test, outside and train, and the original mechanism on test and outside."""
    sets = condition_sets(tier)
    data: dict[str, Any] = {"budget": budget, "popsize": POPSIZE}
    t0 = time.perf_counter()
    for name in ("test", "outside", "train"):
        data[name] = batched_cma_es(sets[name], budget, seed=0)
    original = {k: np.tile([-1.0, 0.0, 0.0], (len(sets[k]), 1)) for k in ("test", "outside")}
    data["original"] = _scored(original, sets)
    data["wall_time_s"] = time.perf_counter() - t0
    return data


def _fixed_rules(tier: str, seeds: int, budget: int, n_train: int) -> dict[str, Any]:
    from clearance_env.envs.conditions import apply_conditions

    from .amortized import _problem
    from .methods import RewardFunction, cma_es

    sets = condition_sets(tier)
    problem = _problem()
    space = space_of(tier)
    out: dict[str, Any] = {"nominal": [], "robust": []}
    for seed in range(seeds):
        nominal = cma_es(problem, budget, seed=seed)
        rng = np.random.default_rng(10_000 + seed)
        train = [apply_conditions(problem.scenario, space.sample(rng)) for _ in range(n_train)]
        robust = cma_es(problem, budget * n_train, seed=seed, reward=RewardFunction(problem, scenarios=train))
        for key, res in (("nominal", nominal), ("robust", robust)):
            unit = problem.bounds.to_unit(res.x)
            units = {k: np.tile(unit, (len(sets[k]), 1)) for k in ("test", "outside")}
            out[key].append(
                {"seed": seed, "unit": unit.tolist(), "calls": int(res.nfev_sim), **_scored(units, sets)}
            )
    return out


def stage_fixed(tier: str, seeds: int = 3, budget: int = 35, n_train: int = 8) -> dict[str, Any]:
    """Fixed designs: the nominal optimum reused and the robust fixed design, ``seeds`` CMA-ES seeds each."""
    t0 = time.perf_counter()
    data = _fixed_rules(tier, seeds, budget, n_train)
    data.update(budget=budget, n_train=n_train, wall_time_s=time.perf_counter() - t0)
    return data


def stage_amortizers(
    tier: str, seeds: int = 5, subset: int = 20, warm_seeds: int = 1, warm_budget: int = 8
) -> dict[str, Any]:
    """Regressions fitted to ``subset`` of the train optima (a different subset per seed), and CMA-ES warm-started
    from the linear rule on the test set (``warm_budget`` calls a condition, ``warm_seeds`` seeds)."""
    from .regression import GaussianProcessDesignRule, LinearDesignRule

    opt = _load(tier, "optima")
    sets = condition_sets(tier)
    space = space_of(tier)
    idx = [CONDITIONS.index(k) for k in space.varying]
    z_train = features(space, sets["train"])[:, idx]
    y_train = np.asarray(opt["train"]["units"])
    z = {k: features(space, sets[k])[:, idx] for k in ("test", "outside")}
    t0 = time.perf_counter()
    data: dict[str, Any] = {
        "subset": subset,
        "optimum_budget": opt["budget"],
        "linear": [],
        "gp": [],
        "warm": [],
    }
    for seed in range(seeds):
        rows = np.sort(np.random.default_rng(seed).choice(len(z_train), subset, replace=False))
        for key, rule in (("linear", LinearDesignRule()), ("gp", GaussianProcessDesignRule())):
            rule.fit(z_train[rows], y_train[rows])
            units = {k: rule.predict(z[k]) for k in ("test", "outside")}
            data[key].append({"seed": seed, "train_conditions": rows.tolist(), **_scored(units, sets)})
            if key == "linear" and seed < warm_seeds:
                warm = batched_cma_es(sets["test"], warm_budget, seed=seed + 1, x0=units["test"], sigma0=0.15)
                data["warm"].append({"seed": seed, **warm})
    data.update(warm_budget=warm_budget, wall_time_s=time.perf_counter() - t0)
    return data


def stage_agents(
    tier: str, algos: Sequence[str] = ("SAC", "TD3"), seeds: int = 10, steps: int = 1000, checkpoints: int = 2
) -> dict[str, Any]:
    """RL agents on the tier's environment: ``seeds`` runs each, checkpoint selection on the validation set."""
    import gymnasium as gym
    import torch

    import clearance_env  # noqa: F401  (registers the ids)
    from clearance_env.envs.sb3 import VectorEnvAdapter

    from .methods import make_agent

    torch.set_num_threads(1)
    env_id, envelope = TIERS[tier]
    sets = condition_sets(tier)
    space = space_of(tier)
    obs = {k: features(space, sets[k]) for k in ("test", "outside", "validation")}
    policies = RESULTS / tier / "policies"
    policies.mkdir(parents=True, exist_ok=True)
    data: dict[str, Any] = {"steps": steps, "checkpoints": checkpoints}
    t0 = time.perf_counter()
    for algo in algos:
        data[algo] = []
    for seed in range(seeds):  # seeds outermost: an interrupted run leaves every agent with as many seeds
        for algo in algos:
            t1 = time.perf_counter()
            venv = VectorEnvAdapter(gym.make_vec(env_id, num_envs=4))
            venv.seed(seed)
            model = make_agent(algo, venv, steps, seed)
            curve, best = [], (-np.inf, None, 0)
            chunk = 4 * math.ceil(steps / checkpoints / 4)  # whole vector steps of 4 environments
            while model.num_timesteps < steps:
                model.learn(
                    total_timesteps=min(chunk, steps - model.num_timesteps), reset_num_timesteps=False
                )
                units, _ = model.predict(obs["validation"], deterministic=True)
                val = float(score_designs(units, sets["validation"])["reward"].mean())
                curve.append((int(model.num_timesteps), val))
                if val > best[0]:
                    test_units = {
                        k: model.predict(obs[k], deterministic=True)[0] for k in ("test", "outside")
                    }
                    best = (val, test_units, int(model.num_timesteps))
            final_units = {k: model.predict(obs[k], deterministic=True)[0] for k in ("test", "outside")}
            path = policies / f"{algo.lower()}_seed{seed}.zip"
            model.save(path)
            path.with_suffix(".json").write_text(
                json.dumps(
                    {"algo": algo, "env_id": env_id, "envelope": envelope, "steps": steps, "seed": seed}
                )
                + "\n"
            )
            venv.close()
            data[algo].append(
                {
                    "seed": seed,
                    "validation_curve": curve,
                    "selected_step": best[2],
                    "final": (final := _scored(final_units, sets)),
                    # the last checkpoint selected: the same policy, not scored twice
                    "selected": final if best[2] == int(model.num_timesteps) else _scored(best[1], sets),
                    "train_calls": int(model.num_timesteps) + len(curve) * len(sets["validation"]),
                    "wall_time_s": time.perf_counter() - t1,
                }
            )
            _save(
                tier, "agents", {**data, "wall_time_s": time.perf_counter() - t0}
            )  # partial results survive
    data["wall_time_s"] = time.perf_counter() - t0
    return data


STAGES = {
    "optima": stage_optima,
    "fixed": stage_fixed,
    "amortizers": stage_amortizers,
    "agents": stage_agents,
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m baselines.protocol", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run one stage and write results/protocol/<tier>/<stage>.json")
    run.add_argument("--tier", choices=tuple(TIERS), default="contextual")
    run.add_argument("--stage", choices=tuple(STAGES), required=True)
    run.add_argument("--seeds", type=int, help="runs per method (default: the stage's)")
    run.add_argument("--steps", type=int, help="agents: training steps per run (default 1000)")
    every = sub.add_parser("run-all", help="every stage not yet written, in order, then the report")
    every.add_argument("--tier", choices=tuple(TIERS), default="contextual")
    every.add_argument(
        "--steps", type=int, default=1000, help="agents: training steps per run (default 1000)"
    )
    rep = sub.add_parser("report", help="write results/protocol/<tier>/report.md from the stages' JSON")
    rep.add_argument("--tier", choices=tuple(TIERS), default="contextual")
    args = parser.parse_args(argv)
    if args.command == "run":
        kwargs: dict[str, Any] = {}
        if args.seeds is not None:
            if args.stage == "optima":
                parser.error("--seeds: the optima stage has one CMA-ES seed")
            kwargs["seeds"] = args.seeds
        if args.steps is not None:
            if args.stage != "agents":
                parser.error("--steps applies to the agents stage only")
            kwargs["steps"] = args.steps
        _save(args.tier, args.stage, STAGES[args.stage](args.tier, **kwargs))
        return 0
    from .protocol_report import write_report

    if args.command == "run-all":
        for stage, func in STAGES.items():
            if not _out(args.tier, stage).is_file():
                print(f"stage {stage} ...", flush=True)
                _save(
                    args.tier, stage, func(args.tier, **({"steps": args.steps} if stage == "agents" else {}))
                )

    print(write_report(args.tier))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
