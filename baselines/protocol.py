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

Tiers (:data:`TIERS`): the one-step ``contextual``, ``all`` and ``four-bar`` (the crank-rocker of
``FourBarClearanceContextual-v1``: its own envelope, condition sets, optima, fixed designs and regressions, scored
on the four-bar), and the episodic ``sequential`` and ``multi-fidelity`` (:data:`EPISODIC`). On an episodic tier
the conditions are set per episode and hidden; a method is rolled out over one episode per condition
(:func:`rollout_episodes`) and scored on its FINAL design by the one-step scorer, so that its normalized score
compares with the ``contextual`` tier's (the same envelope and seeds, hence the same condition sets and
per-condition optima). Fixed designs and regressions propose their design at every step (the regressions read the
hidden conditions: an oracle); :class:`EpisodeCMAES` is CMA-ES within the episode's trial budget. Costs are
simulator calls (trials) and, as the multi-fidelity environment charges them, simulated seconds
(``info["cost_s"]``).

``python -m baselines.protocol run --tier contextual --stage optima`` (stages ``optima``, ``fixed``,
``amortizers``, ``agents``, then ``report``) writes ``results/protocol/<tier>/<stage>.json`` and the report
``results/protocol/<tier>/report.md``; ``python -m baselines.protocol run-all --tier contextual --steps 1000``
runs every stage not yet written, then the report; ``run --stage agents --seeds 10 --resume`` adds the seeds not
yet in ``agents.json`` (same steps) and keeps those on record (:func:`stage_agents`).
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from clearance_env.envs.conditions import (
    CONDITIONS,
    CONTEXTUAL_ENVELOPE,
    FOUR_BAR_ENVELOPE,
    FULL_ENVELOPE,
    LOG_SAMPLED,
    ConditionSpace,
)

__all__ = [
    "EPISODIC",
    "MECHANISMS",
    "OPTIMUM_BUDGET",
    "SEEDS",
    "SIZES",
    "TIERS",
    "EpisodeCMAES",
    "batched_cma_es",
    "condition_sets",
    "features",
    "problem_of",
    "rollout_episodes",
    "score_designs",
    "score_physical",
]

TIERS: dict[str, tuple[str, Mapping[str, tuple[float, float]]]] = {
    "contextual": ("SliderCrankClearanceContextual-v1", CONTEXTUAL_ENVELOPE),
    "all": ("SliderCrankClearanceContextualAll-v1", FULL_ENVELOPE),
    "sequential": ("SliderCrankClearanceSequential-v1", CONTEXTUAL_ENVELOPE),
    "multi-fidelity": ("SliderCrankClearanceMultiFidelity-v1", CONTEXTUAL_ENVELOPE),
    "four-bar": ("FourBarClearanceContextual-v1", FOUR_BAR_ENVELOPE),
}
"""Tier name -> (environment id, envelope)."""
MECHANISMS = {"four-bar": "four-bar"}
"""Tier name -> the environment's ``mechanism=`` (the slider-crank of the paper preset when absent)."""
EPISODIC = ("sequential", "multi-fidelity")
"""Tiers whose episodes have several trials at hidden conditions, scored on the final design
(:func:`rollout_episodes`)."""
VECTORIZED = ("contextual", "all")
"""Tiers with a batched vector entry point (the others train on SB3's ``DummyVecEnv`` of 4 environments)."""
SEEDS = {"test": 230_001, "outside": 230_002, "validation": 230_003, "train": 230_004}
"""The published seeds of the condition sets."""
SIZES = {"test": 100, "outside": 20, "validation": 32, "train": 30}
OPTIMUM_BUDGET = 56
"""Simulator calls of the per-condition CMA-ES optimum (8 generations of 7)."""
POPSIZE = 7
RESULTS = Path("results/protocol")


def _base(tier: str) -> Any:
    from clearance_env.envs.trials import resolve_mechanism
    from clearance_env.params import preset

    if tier not in TIERS:
        raise ValueError(f"tier = {tier!r} must be one of {tuple(TIERS)}")
    return resolve_mechanism(preset("paper"), MECHANISMS.get(tier), None)


def space_of(tier: str) -> ConditionSpace:
    """The condition space of ``tier``: its envelope around its mechanism's reference scenario."""
    return ConditionSpace.around(_base(tier), TIERS[tier][1])


def problem_of(tier: str = "contextual") -> Any:
    """The scoring problem of ``tier``: its mechanism, rigid links, 4 revolutions, mass-and-inertia (as the env)."""
    from clearance_env.design import CounterweightProblem

    from .amortized import REVOLUTIONS, _problem

    if MECHANISMS.get(tier) is None:
        _base(tier)  # validates the name
        return _problem()
    return CounterweightProblem(
        _base(tier), objective="mass-and-inertia", fidelity="rigid", revolutions=REVOLUTIONS
    )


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


def score_designs(
    units: np.ndarray, conditions: Sequence[Mapping[str, float]], tier: str = "contextual"
) -> dict[str, np.ndarray]:
    """Reward and contact loss of unit-box designs ``units[i]`` at ``conditions[i]`` (one batched evaluation) on
    the mechanism of ``tier`` (every slider-crank tier shares one scorer)."""
    bounds = problem_of(tier).bounds
    designs = np.stack([bounds.from_unit(u) for u in np.asarray(units, dtype=float)])
    return score_physical(designs, conditions, tier)


def score_physical(
    designs: np.ndarray, conditions: Sequence[Mapping[str, float]], tier: str = "contextual"
) -> dict[str, np.ndarray]:
    """:func:`score_designs` for physical designs ``(n, 3)`` [kg, m, m]."""
    from clearance_env.envs.conditions import apply_conditions
    from clearance_env.rewards import reward_terms

    problem = problem_of(tier)
    scs = [apply_conditions(problem.scenario, c) for c in conditions]
    evs = problem.evaluate_batch(np.asarray(designs, dtype=float), scs)
    terms = [reward_terms(ev.objective, ev) for ev in evs]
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
    tier: str = "contextual",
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
        s = score_designs(start, conditions, tier)
        best_r, best_lost, calls = s["reward"].copy(), s["lost"].copy(), 1
        history.append((calls, best_r.tolist()))
    while calls + POPSIZE <= budget:
        asks = [np.asarray(e.ask()) for e in es]
        u = np.clip(np.concatenate(asks), -1.0, 1.0)
        s = score_designs(u, [c for c in conditions for _ in range(POPSIZE)], tier)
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


# -- episodic scoring ------------------------------------------------------------------------------------------
Act = Callable[[int, np.ndarray, Mapping[str, Any]], np.ndarray]
"""An episodic policy: ``act(i, obs, info)`` -> action for condition ``i``, given the observation and the
``info`` of the previous step (of ``reset`` at the first step)."""


def _make_env(tier: str) -> Any:
    import gymnasium as gym

    import clearance_env  # noqa: F401  (registers the ids)

    return gym.make(TIERS[tier][0]).unwrapped


def rollout_episodes(
    tier: str,
    conditions: Sequence[Mapping[str, float]],
    act: Act,
    *,
    begin: Callable[[int], None] | None = None,
) -> dict[str, Any]:
    """Roll ``act`` out over one episode per condition (set by ``reset(options=...)``, never observed on the
    sequential tiers) and score the FINAL design of each episode by :func:`score_physical`, the scorer of the
    one-step tiers, so that normalized scores compare across tiers.

    ``begin(i)`` (optional) is called before episode ``i``. Returns ``reward`` and ``lost`` (of the final
    design), ``units`` (the final designs on the unit box), ``env_reward`` (the environment's own final reward,
    ``info["final_reward"]`` on the multi-fidelity tier: equal to ``reward`` for a deterministic simulator),
    ``trials`` (per episode) and ``cost_s`` (simulated seconds per episode, ``info["cost_s"]`` summed; one rigid
    trial's :data:`clearance_env.envs.sequential.FIDELITY_COST_S` per trial where the env reports no cost).
    """
    import warnings

    from clearance_env.envs.conditions import OutsideEnvelopeWarning
    from clearance_env.envs.sequential import FIDELITY_COST_S

    env = _make_env(tier)
    bounds = env.trials.problem.bounds
    finals, env_rewards, trials, costs = [], [], [], []
    for i, cond in enumerate(conditions):
        if begin is not None:
            begin(i)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", OutsideEnvelopeWarning)
            obs, info = env.reset(seed=0, options={"conditions": dict(cond)})
            done, n, cost, reward = False, 0, 0.0, 0.0
            while not done:
                obs, reward, terminated, truncated, info = env.step(act(i, obs, info))
                done = bool(terminated or truncated)
                n += 1
                cost += float(info.get("cost_s", FIDELITY_COST_S["rigid"]))
        d = info["design"]
        finals.append([d["m"], d["a"], d["b"]])
        env_rewards.append(float(info.get("final_reward", reward)))
        trials.append(n)
        costs.append(cost)
    env.close()
    designs = np.array(finals)
    s = score_physical(designs, conditions, tier)
    return {
        "reward": s["reward"].tolist(),
        "lost": s["lost"].tolist(),
        "units": [bounds.to_unit(x).tolist() for x in designs],
        "env_reward": env_rewards,
        "trials": trials,
        "cost_s": costs,
    }


def _propose(units: np.ndarray, tier: str) -> Act:
    """The policy that proposes ``units[i]`` at every step of episode ``i`` (cheapest fidelity where chosen)."""
    u = np.asarray(units, dtype=float)
    if tier == "multi-fidelity":
        u = np.concatenate([u, -np.ones((len(u), 1))], axis=1)  # Haines' chart: the trials change nothing
    return lambda i, obs, info: u[i]


class EpisodeCMAES:
    """CMA-ES inside each episode of ``budget`` trials: whole generations (population :data:`POPSIZE`, from the
    centre, sigma 0.5) fill the first ``POPSIZE * floor((budget - 1) / POPSIZE)`` trials, and the remaining ones
    (at least one) re-propose the best design seen, which is the final design scored. ``fidelity`` (the
    multi-fidelity tier's selector) is appended to every action.

    A black-box optimizer that reads only the trial rewards (``info["trial_reward"]``), never the conditions:
    the non-learning reference of the sequential tiers at their trial budget.
    """

    def __init__(self, budget: int, *, seed: int = 0, fidelity: float | None = None) -> None:
        if budget < POPSIZE + 1:
            raise ValueError(f"budget = {budget} must be >= {POPSIZE + 1} (one generation and a final trial)")
        self.search = POPSIZE * ((int(budget) - 1) // POPSIZE)
        self.seed = int(seed)
        self.fidelity = fidelity

    def begin(self, i: int) -> None:
        import cma

        self._es = cma.CMAEvolutionStrategy(
            np.zeros(3),
            0.5,
            {"bounds": [-1.0, 1.0], "seed": self.seed * 100_003 + i + 1, "verbose": -9, "popsize": POPSIZE},
        )
        self._gen: list[np.ndarray] = []
        self._told: list[float] = []
        self._best = (-np.inf, np.zeros(3))
        self._t = 0

    def __call__(self, i: int, obs: np.ndarray, info: Mapping[str, Any]) -> np.ndarray:
        if 0 < self._t <= self.search:  # the previous trial was a search trial: its reward
            r = float(info["trial_reward"])
            x_prev = np.clip(self._gen[len(self._told)], -1.0, 1.0)
            self._told.append(r)
            if r > self._best[0]:
                self._best = (r, x_prev)
            if len(self._told) == POPSIZE:
                self._es.tell(self._gen, [-v for v in self._told])
                self._gen, self._told = [], []
        if self._t < self.search:
            if not self._gen:
                self._gen = [np.asarray(x) for x in self._es.ask()]
            x = np.clip(self._gen[len(self._told)], -1.0, 1.0)
        else:
            x = self._best[1]
        self._t += 1
        a = np.asarray(x, dtype=float)
        return a if self.fidelity is None else np.append(a, self.fidelity)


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


def _scored(
    units: Mapping[str, np.ndarray], sets: Mapping[str, list[dict[str, float]]], tier: str = "contextual"
) -> dict[str, Any]:
    """Scores of one design rule on the test and outside sets: ``units`` maps a set name to ``(n, 3)``.

    On an episodic tier the rule proposes its design at every step of each episode, so the episode's final design
    is that design whatever the trials return: its episodic score (:func:`rollout_episodes`) is its one-step
    score, which is what is computed here, in one batched evaluation (tests/baselines/test_protocol.py checks
    the identity by full roll-outs); the trials and simulated seconds of such an episode are recorded with it.
    """
    out = {}
    for name in ("test", "outside"):
        s = score_designs(units[name], sets[name], tier)
        out[name] = {"reward": s["reward"].tolist(), "lost": s["lost"].tolist()}
        if tier in EPISODIC:
            trials, cost = _constant_episode(tier, sets[name][0])
            out[name].update(trials=[trials] * len(sets[name]), cost_s=[cost] * len(sets[name]))
    return out


def _constant_episode(tier: str, condition: Mapping[str, float]) -> tuple[int, float]:
    """Trials and simulated seconds of one episode of a rule proposing one design at every step (measured by a
    roll-out at ``condition``: the count does not depend on the design or the condition)."""
    r = rollout_episodes(tier, [condition], _propose(np.zeros((1, 3)), tier))
    return int(r["trials"][0]), float(r["cost_s"][0])


SAME_CONDITIONS = {"sequential": "contextual", "multi-fidelity": "contextual"}
"""Episodic tier -> the one-step tier with the same mechanism, envelope and so the same condition sets."""


def stage_optima(tier: str, budget: int = OPTIMUM_BUDGET) -> dict[str, Any]:
    """Per-condition CMA-ES optima on test, outside and train, and the original mechanism on test and outside.

    A sequential tier has the condition sets of its one-step tier (:data:`SAME_CONDITIONS`, same seeds, space
    and scorer): that tier's optima file, when written with the same budget, is reused (the CMA-ES would give the
    same numbers); the original mechanism is rolled out episodically (proposed at every step).
    """
    sets = condition_sets(tier)
    src = SAME_CONDITIONS.get(tier)
    t0 = time.perf_counter()
    original = {k: np.tile([-1.0, 0.0, 0.0], (len(sets[k]), 1)) for k in ("test", "outside")}
    if src is not None and _out(src, "optima").is_file():
        if condition_sets(src) != sets:
            raise ValueError(f"tier {tier!r}: its condition sets differ from tier {src!r}'s")
        data = _load(src, "optima")
        if int(data["budget"]) == budget:
            data = {**data, "reused_from": src, "original": _scored(original, sets, tier)}
            data["wall_time_s"] = time.perf_counter() - t0
            return data
    data = {"budget": budget, "popsize": POPSIZE}
    for name in ("test", "outside", "train"):
        data[name] = batched_cma_es(sets[name], budget, seed=0, tier=tier)
    data["original"] = _scored(original, sets, tier)
    data["wall_time_s"] = time.perf_counter() - t0
    return data


def _fixed_rules(tier: str, seeds: int, budget: int, n_train: int) -> dict[str, Any]:
    from clearance_env.envs.conditions import apply_conditions

    from .methods import RewardFunction, cma_es

    sets = condition_sets(tier)
    problem = problem_of(tier)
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
                {
                    "seed": seed,
                    "unit": unit.tolist(),
                    "calls": int(res.nfev_sim),
                    **_scored(units, sets, tier),
                }
            )
    return out


def stage_fixed(tier: str, seeds: int = 3, budget: int = 35, n_train: int = 8) -> dict[str, Any]:
    """Fixed designs: the nominal optimum reused and the robust fixed design, ``seeds`` CMA-ES seeds each (on an
    episodic tier proposed at every step of every episode)."""
    t0 = time.perf_counter()
    data = _fixed_rules(tier, seeds, budget, n_train)
    data.update(budget=budget, n_train=n_train, wall_time_s=time.perf_counter() - t0)
    return data


def stage_amortizers(
    tier: str,
    seeds: int = 5,
    subset: int = 20,
    warm_seeds: int = 1,
    warm_budget: int = 8,
    episode_seeds: int = 3,
) -> dict[str, Any]:
    """Regressions fitted to ``subset`` of the train optima (a different subset per seed), and CMA-ES warm-started
    from the linear rule on the test set (``warm_budget`` calls a condition, ``warm_seeds`` seeds).

    On an episodic tier the regressions read the conditions the agents do not see (an oracle, proposed at every
    step), there is no warm start, and :class:`EpisodeCMAES` (``episode_seeds`` seeds) is the black-box
    reference at the tier's trial budget.
    """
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
    episodic = tier in EPISODIC
    for seed in range(seeds):
        rows = np.sort(np.random.default_rng(seed).choice(len(z_train), subset, replace=False))
        for key, rule in (("linear", LinearDesignRule()), ("gp", GaussianProcessDesignRule())):
            rule.fit(z_train[rows], y_train[rows])
            units = {k: rule.predict(z[k]) for k in ("test", "outside")}
            data[key].append({"seed": seed, "train_conditions": rows.tolist(), **_scored(units, sets, tier)})
            if key == "linear" and seed < warm_seeds and not episodic:
                warm = batched_cma_es(
                    sets["test"], warm_budget, seed=seed + 1, x0=units["test"], sigma0=0.15, tier=tier
                )
                data["warm"].append({"seed": seed, **warm})
    if episodic:
        env = _make_env(tier)
        budget = int(env.budget)
        env.close()
        data["episode_cma"] = []
        for seed in range(episode_seeds):
            run: dict[str, Any] = {"seed": seed, "trial_budget": budget}
            for name in ("test", "outside"):
                es = EpisodeCMAES(budget, seed=seed, fidelity=0.0 if tier == "multi-fidelity" else None)
                r = rollout_episodes(tier, sets[name], es, begin=es.begin)
                run[name] = {k: r[k] for k in ("reward", "lost", "trials", "cost_s")}
            data["episode_cma"].append(run)
    data.update(warm_budget=warm_budget, wall_time_s=time.perf_counter() - t0)
    return data


def _cost_meter(env: Any) -> Any:
    """``env`` wrapped so that ``.spent_s`` sums ``info["cost_s"]`` (a rigid trial's cost where absent)."""
    import gymnasium as gym

    from clearance_env.envs.sequential import FIDELITY_COST_S

    class CostMeter(gym.Wrapper):  # type: ignore[misc]
        spent_s = 0.0

        def step(self, action: Any) -> Any:
            out = super().step(action)
            self.spent_s += float(out[4].get("cost_s", FIDELITY_COST_S["rigid"]))
            return out

    return CostMeter(env)


def _vec_env(tier: str, seed: int) -> tuple[Any, Callable[[], float]]:
    """The training env of ``tier`` (4 environments, seeded) and a function returning the simulated seconds its
    trials cost so far."""
    import gymnasium as gym

    import clearance_env  # noqa: F401  (registers the ids)
    from clearance_env.envs.sb3 import VectorEnvAdapter

    env_id = TIERS[tier][0]
    if tier in VECTORIZED:
        venv = VectorEnvAdapter(gym.make_vec(env_id, num_envs=4))
        venv.seed(seed)
        return venv, lambda: 0.0
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    meters = [_cost_meter(gym.make(env_id)) for _ in range(4)]
    venv = DummyVecEnv([(lambda m=m: Monitor(m)) for m in meters])
    venv.seed(seed)
    return venv, lambda: float(sum(m.spent_s for m in meters))


def _policy_scored(
    model: Any, tier: str, sets: Mapping[str, list[dict[str, float]]], names: Sequence[str]
) -> dict[str, Any]:
    """The deterministic policy's scores on the sets ``names`` (episodic roll-outs on an episodic tier)."""
    out: dict[str, Any] = {}
    if tier in EPISODIC:
        act: Act = lambda i, obs, info: model.predict(obs, deterministic=True)[0]  # noqa: E731
        for name in names:
            r = rollout_episodes(tier, sets[name], act)
            out[name] = {k: r[k] for k in ("reward", "lost", "trials", "cost_s")}
        return out
    space = space_of(tier)
    for name in names:
        units, _ = model.predict(features(space, sets[name]), deterministic=True)
        s = score_designs(units, sets[name], tier)
        out[name] = {"reward": s["reward"].tolist(), "lost": s["lost"].tolist()}
    return out


def _train_run(tier: str, algo: str, seed: int, steps: int, checkpoints: int) -> dict[str, Any]:
    """One RL run: ``algo`` trained ``steps`` steps from ``seed``, evaluated on the validation set every
    ``steps / checkpoints`` steps (whole vector steps of 4 environments), the final and the selected policy scored
    on test and outside; the final policy is saved to ``results/protocol/<tier>/policies/``.

    A run depends only on its arguments (SB3 seeds torch, NumPy and the environments from ``seed`` when the
    agent is built), not on the runs made before it in the same process. Its record carries its wall and
    process CPU times (``wall_time_s``, ``cpu_time_s``).
    """
    from .methods import make_agent

    env_id, envelope = TIERS[tier]
    sets = condition_sets(tier)
    policies = RESULTS / tier / "policies"
    policies.mkdir(parents=True, exist_ok=True)
    t1, c1 = time.perf_counter(), time.process_time()
    venv, spent = _vec_env(tier, seed)
    model = make_agent(algo, venv, steps, seed)
    curve, best = [], (-np.inf, None, 0)
    val_trials, val_cost = 0, 0.0
    chunk = 4 * math.ceil(steps / checkpoints / 4)  # whole vector steps of 4 environments
    while model.num_timesteps < steps:
        model.learn(total_timesteps=min(chunk, steps - model.num_timesteps), reset_num_timesteps=False)
        v = _policy_scored(model, tier, sets, ["validation"])["validation"]
        val = float(np.mean(v["reward"]))
        val_trials += int(sum(v.get("trials", [1] * len(v["reward"]))))
        val_cost += float(sum(v.get("cost_s", [0.0])))
        curve.append((int(model.num_timesteps), val))
        if val > best[0]:  # the policy's parameters, scored on the test sets at the end
            best = (val, copy.deepcopy(model.policy.state_dict()), int(model.num_timesteps))
    final = _policy_scored(model, tier, sets, ["test", "outside"])
    path = policies / f"{algo.lower()}_seed{seed}.zip"
    model.save(path)
    path.with_suffix(".json").write_text(
        json.dumps({"algo": algo, "env_id": env_id, "envelope": envelope, "steps": steps, "seed": seed})
        + "\n"
    )
    selected = final  # the last checkpoint selected: the same policy, not scored twice
    if best[2] != int(model.num_timesteps):
        model.policy.load_state_dict(best[1])
        selected = _policy_scored(model, tier, sets, ["test", "outside"])
    train_cost = spent()
    venv.close()
    run: dict[str, Any] = {
        "seed": seed,
        "validation_curve": curve,
        "selected_step": best[2],
        "final": final,
        "selected": selected,
        "train_calls": int(model.num_timesteps) + val_trials,
        "wall_time_s": time.perf_counter() - t1,
        "cpu_time_s": time.process_time() - c1,
    }
    if tier in EPISODIC:
        run["train_cost_s"] = train_cost + val_cost
    return run


def stage_agents(
    tier: str,
    algos: Sequence[str] = ("SAC", "TD3"),
    seeds: int = 10,
    steps: int = 1000,
    checkpoints: int = 2,
    *,
    resume: bool = False,
) -> dict[str, Any]:
    """RL agents on the tier's environment: seeds ``0 .. seeds - 1`` of each of ``algos``, checkpoint selection
    on the validation set (:func:`_train_run`).

    With ``resume`` the runs already in ``results/protocol/<tier>/agents.json`` are kept (every agent's, also
    of agents not in ``algos``) and only the seeds not on record are trained: the record must have the same
    ``steps`` and ``checkpoints`` (otherwise ``ValueError``), so that a seed added later is the run a single
    invocation would have made (a run depends only on its seed and settings). The file's ``wall_time_s`` then
    sums the invocations'.
    """
    import torch

    torch.set_num_threads(1)
    data: dict[str, Any] = {"steps": steps, "checkpoints": checkpoints}
    previous_s = 0.0
    if resume and _out(tier, "agents").is_file():
        old = _load(tier, "agents")
        for key, value in (("steps", steps), ("checkpoints", checkpoints)):
            if int(old[key]) != value:
                raise ValueError(
                    f"resume: {key} = {value} differs from the record's {old[key]} in {_out(tier, 'agents')} "
                    "(seeds are added only at the settings on record)"
                )
        data = {k: v for k, v in old.items() if k != "wall_time_s"}
        previous_s = float(old.get("wall_time_s", 0.0))
    t0 = time.perf_counter()
    for algo in algos:
        data.setdefault(algo, [])
    for seed in range(seeds):  # seeds outermost: an interrupted run leaves every agent with as many seeds
        for algo in algos:
            if any(int(r["seed"]) == seed for r in data[algo]):
                continue
            data[algo].append(_train_run(tier, algo, seed, steps, checkpoints))
            data[algo].sort(key=lambda r: int(r["seed"]))
            _save(  # partial results survive
                tier, "agents", {**data, "wall_time_s": previous_s + time.perf_counter() - t0}
            )
    data["wall_time_s"] = previous_s + time.perf_counter() - t0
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
    run.add_argument(
        "--algos",
        nargs="+",
        choices=("SAC", "TD3", "PPO"),
        help="agents: the agents to train (default SAC TD3)",
    )
    run.add_argument(
        "--resume",
        action="store_true",
        help="agents: keep the runs in agents.json (same --steps) and train only the seeds 0..N-1 not on record",
    )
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
        for name in ("algos", "resume"):
            if getattr(args, name):
                if args.stage != "agents":
                    parser.error(f"--{name} applies to the agents stage only")
                kwargs[name] = tuple(args.algos) if name == "algos" else True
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
