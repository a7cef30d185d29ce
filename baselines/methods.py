"""Design methods for the counterweight problem, each returning a SciPy ``OptimizeResult``.

Two families, compared at equal budgets of their own currency:

* chart-based (the seed's approach, section 2): minimize the objective J subject to a Haines-chart margin
  (seed eqs. 5, 33) with the seed's gradient projection (:func:`clearance_env.optimize.gradient_projection`,
  the reference) or SciPy's SLSQP; they cost h-parameter evaluations (``nfev_chart``), no simulation;
* simulator-in-the-loop: maximize the environment's reward (measured losses and contact margin,
  (:mod:`clearance_env.rewards`) by random search, Nelder-Mead, or Stable-Baselines3 agents (PPO, SAC, TD3) on
  ``SliderCrankClearance-v1``;
  they cost simulator calls (``nfev_sim``).

Every result carries ``x`` (the design m, a, b), ``fun``, ``nit``, ``nfev``, ``success``, ``status``,
``message``, ``history`` (best-so-far against calls) and ``method``. Final designs are judged by the
same simulators in :mod:`baselines.compare`.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.optimize import OptimizeResult, minimize

from clearance_env.design import CounterweightProblem
from clearance_env.params import Scenario
from clearance_env.rewards import RewardWeights, reward_terms, shaking_force_ratio

__all__ = [
    "RL_ALGOS",
    "RewardFunction",
    "chart_gradient_projection",
    "chart_slsqp",
    "cma_es",
    "make_agent",
    "nelder_mead",
    "optuna_tpe",
    "random_search",
    "sb3_agent",
]


class RewardFunction:
    """The environment's reward of a design (:func:`clearance_env.rewards.reward_terms`), measured at the
    problem's fidelity; counted and recorded (best so far against simulator calls).

    With ``scenarios`` the reward is the mean over those operating conditions (one batched evaluation, each
    condition one simulator call): the objective of a *robust fixed design*.
    """

    def __init__(
        self,
        problem: CounterweightProblem,
        weights: RewardWeights | None = None,
        scenarios: list[Scenario] | None = None,
    ) -> None:
        self.problem = problem
        self.weights = weights or RewardWeights()
        self.scenarios = scenarios
        self.calls = 0
        self.best = (-math.inf, None)
        self.history: list[tuple[int, float]] = []

    def terms(self, x: np.ndarray) -> dict[str, Any]:
        """The reward terms of design ``x`` (clipped to the bounds) at the problem's scenario, one evaluation."""
        x = np.clip(np.asarray(x, dtype=float), self.problem.bounds.lower, self.problem.bounds.upper)
        try:
            ev = self.problem.evaluate(x)
        except (ValueError, ArithmeticError, RuntimeError):
            ev = None
        return reward_terms(self.problem.objective(x), ev, self.weights, shaking_force_ratio=self.ratio(x))

    def ratio(self, x: np.ndarray, scenario: Scenario | None = None) -> float | None:
        """F_rms / F_rms,0 of design ``x`` (at ``scenario``, default the problem's) when the reward has a balance
        term (:func:`clearance_env.rewards.shaking_force_ratio`), else None."""
        if self.weights.balance_weight <= 0.0:
            return None
        sc = self.problem.scenario if scenario is None else scenario
        return shaking_force_ratio(sc.with_design(float(x[0]), float(x[1]), float(x[2])))

    def many(self, x: np.ndarray, scenarios: list[Scenario]) -> list[dict[str, Any]]:
        """The reward terms of design ``x`` at each scenario (one batched evaluation, not counted)."""
        x = np.clip(np.asarray(x, dtype=float), self.problem.bounds.lower, self.problem.bounds.upper)
        j = self.problem.objective(x)
        try:
            evs: list[Any] = self.problem.evaluate_batch(np.tile(x, (len(scenarios), 1)), scenarios)
        except (ValueError, ArithmeticError, RuntimeError):
            evs = [None] * len(scenarios)
        return [
            reward_terms(j, ev, self.weights, shaking_force_ratio=self.ratio(x, sc))
            for ev, sc in zip(evs, scenarios, strict=True)
        ]

    def __call__(self, x: np.ndarray) -> float:
        x = np.clip(np.asarray(x, dtype=float), self.problem.bounds.lower, self.problem.bounds.upper)
        if self.scenarios is None:
            self.calls += 1
            reward = self.terms(x)["reward"]
        else:
            self.calls += len(self.scenarios)
            reward = float(np.mean([t["reward"] for t in self.many(x, self.scenarios)]))
        if reward > self.best[0]:
            self.best = (reward, x.copy())
        self.history.append((self.calls, self.best[0]))
        return float(reward)


class _BudgetSpent(Exception):
    pass


def _unit_objective(reward: RewardFunction, budget: int) -> Callable[[np.ndarray], float]:
    """``-reward(design(u))`` on the unit box, stopping the optimizer once ``budget`` simulator calls are spent."""
    bounds = reward.problem.bounds

    def neg(u: np.ndarray) -> float:
        if reward.calls >= budget:
            raise _BudgetSpent
        return -reward(bounds.from_unit(np.clip(u, -1.0, 1.0)))

    return neg


def _result(
    method: str, x: np.ndarray, fun: float, nit: int, history: list, t0: float, **extra: Any
) -> OptimizeResult:
    return OptimizeResult(
        x=np.asarray(x, dtype=float),
        fun=float(fun),
        nit=int(nit),
        method=method,
        history=history,
        wall_time_s=time.perf_counter() - t0,
        success=extra.pop("success", True),
        status=extra.pop("status", 0),
        message=extra.pop("message", ""),
        **extra,
    )


# -- chart-based ---------------------------------------------------------------------------------------
def chart_gradient_projection(
    problem: CounterweightProblem,
    x0: np.ndarray,
    *,
    margin: float = 0.0,
    kind: str = "seed",
    options: dict[str, Any] | None = None,
) -> OptimizeResult:
    """The seed's method: gradient projection on J subject to chart margin >= ``margin`` (eq. 33)."""
    t0 = time.perf_counter()
    start = dict(problem.evaluation_counts)
    con = problem.chart_constraint(margin, kind)  # type: ignore[arg-type]
    res = problem.minimize_objective(con, x0, optimizer="gradient-projection", options=options)
    used = problem.evaluation_counts["chart"] - start.get("chart", 0)
    hist = [(h["nit"], h["fun"], h["max_violation"]) for h in res.history]
    return _result(
        "gradient projection (seed, chart)",
        res.x,
        res.fun,
        res.nit,
        hist,
        t0,
        nfev_chart=used,
        nfev_sim=0,
        success=res.success,
        status=res.status,
        message=res.message,
        maxcv=res.maxcv,
    )


def chart_slsqp(
    problem: CounterweightProblem, x0: np.ndarray, *, margin: float = 0.0, kind: str = "seed"
) -> OptimizeResult:
    """SciPy SLSQP on the same chart-constrained problem."""
    t0 = time.perf_counter()
    start = dict(problem.evaluation_counts)
    hist: list[tuple[int, float, float]] = []
    con = problem.chart_constraint(margin, kind)  # type: ignore[arg-type]
    res = problem.minimize_objective(
        con, x0, callback=lambda xk: hist.append((len(hist) + 1, problem.objective(xk), 0.0))
    )
    used = problem.evaluation_counts["chart"] - start.get("chart", 0)
    maxcv = max(0.0, -float(con["fun"](res.x)))
    return _result(
        "SLSQP (chart)",
        res.x,
        res.fun,
        res.nit,
        hist,
        t0,
        nfev_chart=used,
        nfev_sim=0,
        success=bool(res.success) and maxcv <= 1e-4,
        status=int(res.status),
        message=str(res.message),
        maxcv=maxcv,
    )


# -- simulator in the loop (black box) ------------------------------------------------------------------
def random_search(
    problem: CounterweightProblem, budget: int, *, seed: int = 0, reward: RewardFunction | None = None
) -> OptimizeResult:
    """Uniform random designs in the bounds; the best reward wins."""
    t0 = time.perf_counter()
    reward = reward or RewardFunction(problem)
    rng = np.random.default_rng(seed)
    neg = _unit_objective(reward, budget)
    with contextlib.suppress(_BudgetSpent):
        while True:
            neg(rng.uniform(-1.0, 1.0, 3))
    best, x = reward.best
    return _result(
        "random search (sim)", x, -best, reward.calls, reward.history, t0, nfev_sim=reward.calls, nfev_chart=0
    )


def nelder_mead(
    problem: CounterweightProblem,
    budget: int,
    *,
    x0: np.ndarray | None = None,
    seed: int = 0,
    reward: RewardFunction | None = None,
) -> OptimizeResult:
    """Nelder-Mead on the negated reward in the unit box (clipped), simulator calls capped at ``budget``.

    Deterministic given ``x0``; ``seed`` jitters the start by a uniform offset of 0.1 in the unit box (seed 0: none),
    so that several seeds measure the method's spread.
    """
    t0 = time.perf_counter()
    reward = reward or RewardFunction(problem)
    bounds = problem.bounds
    u0 = np.zeros(3) if x0 is None else bounds.to_unit(x0)
    if seed:
        u0 = np.clip(u0 + np.random.default_rng(seed).uniform(-0.1, 0.1, 3), -1.0, 1.0)
    neg = _unit_objective(reward, budget)
    message = "simulator budget spent"
    with contextlib.suppress(_BudgetSpent):
        res = minimize(
            neg,
            u0,
            method="Nelder-Mead",
            options={
                "maxfev": 10 * int(budget),
                "xatol": 1e-4,
                "fatol": 1e-6,
                "initial_simplex": np.vstack([u0, np.clip(u0 + 0.5 * np.eye(3), -1.0, 1.0)]),
            },
        )
        message = str(res.message)
    best, x = reward.best
    return _result(
        "Nelder-Mead (sim)",
        x,
        -best,
        reward.calls,
        reward.history,
        t0,
        nfev_sim=reward.calls,
        nfev_chart=0,
        message=message,
    )


def cma_es(
    problem: CounterweightProblem,
    budget: int,
    *,
    seed: int = 0,
    sigma0: float = 0.5,
    reward: RewardFunction | None = None,
) -> OptimizeResult:
    """CMA-ES (the ``cma`` package) on the negated reward in the unit box, at ``budget`` simulator calls."""
    import cma

    t0 = time.perf_counter()
    reward = reward or RewardFunction(problem)
    neg = _unit_objective(reward, budget)
    es = cma.CMAEvolutionStrategy(
        np.zeros(3), sigma0, {"bounds": [-1.0, 1.0], "seed": seed + 1, "verbose": -9, "maxfevals": budget}
    )
    with contextlib.suppress(_BudgetSpent):
        while not es.stop():
            candidates = es.ask()
            es.tell(candidates, [neg(np.asarray(u)) for u in candidates])
    best, x = reward.best
    return _result(
        "CMA-ES (sim)", x, -best, reward.calls, reward.history, t0, nfev_sim=reward.calls, nfev_chart=0
    )


def optuna_tpe(
    problem: CounterweightProblem, budget: int, *, seed: int = 0, reward: RewardFunction | None = None
) -> OptimizeResult:
    """Optuna's tree-structured Parzen estimator on the reward, at ``budget`` simulator calls."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    t0 = time.perf_counter()
    reward = reward or RewardFunction(problem)
    neg = _unit_objective(reward, budget)
    study = optuna.create_study(direction="minimize", sampler=optuna.samplers.TPESampler(seed=seed))
    with contextlib.suppress(_BudgetSpent):
        while reward.calls < budget:
            trial = study.ask()
            u = np.array([trial.suggest_float(k, -1.0, 1.0) for k in ("m", "a", "b")])
            study.tell(trial, neg(u))
    best, x = reward.best
    return _result(
        "Optuna TPE (sim)", x, -best, reward.calls, reward.history, t0, nfev_sim=reward.calls, nfev_chart=0
    )


# -- reinforcement learning ------------------------------------------------------------------------------
RL_ALGOS = ("SAC", "TD3", "PPO")


def make_agent(algo: str, env: Any, budget: int, seed: int, tensorboard_log: str | None = None) -> Any:
    """An SB3 agent with the hyperparameters of ``hyperparams/<algo>.yml`` scaled to ``budget`` steps.

    TD3 gets Gaussian action noise (sigma 0.2): a deterministic actor explores nothing otherwise. PPO's rollout
    is a divisor of the budget, so that it trains on exactly ``budget`` steps.
    """
    import torch
    from stable_baselines3 import PPO, SAC, TD3
    from stable_baselines3.common.noise import NormalActionNoise

    torch.set_num_threads(1)
    n = int(budget)
    starts = min(100, max(1, n // 4))
    common = dict(seed=seed, device="cpu", verbose=0, tensorboard_log=tensorboard_log)
    net = dict(net_arch=[64, 64])
    if algo == "SAC":
        return SAC("MlpPolicy", env, learning_starts=starts, batch_size=64, policy_kwargs=net, **common)
    if algo == "TD3":
        n_act = int(np.prod(env.action_space.shape))  # 3 designs; 4 with a fidelity selector
        noise = NormalActionNoise(np.zeros(n_act), 0.2 * np.ones(n_act))
        return TD3(
            "MlpPolicy",
            env,
            learning_starts=starts,
            batch_size=64,
            action_noise=noise,
            learning_rate=1e-3,
            policy_kwargs=net,
            **common,
        )
    if algo == "PPO":
        rollout = max(d for d in range(1, min(64, max(2, n // 4)) + 1) if n % d == 0)
        return PPO("MlpPolicy", env, n_steps=rollout, batch_size=rollout, policy_kwargs=net, **common)
    raise ValueError(f"algo = {algo!r} must be one of {RL_ALGOS}")


def sb3_agent(
    problem: CounterweightProblem,
    budget: int,
    *,
    algo: str = "SAC",
    seed: int = 0,
    env_kwargs: dict[str, Any] | None = None,
    tensorboard_log: str | None = None,
) -> OptimizeResult:
    """Train an SB3 agent for ``budget`` environment steps (= simulator calls) on ``SliderCrankClearance-v1``.

    Reports both the best trial seen during training (``x``, ``fun``: what an optimizer would be credited with) and
    the DEPLOYABLE design, the deterministic policy's action after training, evaluated by the same reward
    (``policy_design``, ``policy_reward``).
    """
    import gymnasium as gym

    import clearance_env  # noqa: F401  (registers the ids)

    t0 = time.perf_counter()
    env = gym.make(
        "SliderCrankClearance-v1",
        scenario=problem.scenario,
        fidelity=problem.fidelity,
        objective=problem.objective_name,
        bounds=problem.bounds,
        revolutions=problem.revolutions,
        **(env_kwargs or {}),
    )
    best: dict[str, Any] = {"reward": -math.inf, "x": None}
    history: list[tuple[int, float]] = []
    calls = {"n": 0}

    class Track(gym.Wrapper):
        def step(self, action):  # type: ignore[no-untyped-def]
            obs, r, term, trunc, info = self.env.step(action)
            calls["n"] += 1
            if r > best["reward"]:
                best["reward"], best["x"] = r, np.array([info["design"][k] for k in ("m", "a", "b")])
            history.append((calls["n"], best["reward"]))
            return obs, r, term, trunc, info

    env = Track(env)
    model = make_agent(algo, env, budget, seed, tensorboard_log)
    model.learn(total_timesteps=int(budget))
    obs, _ = env.reset(seed=seed)
    action, _ = model.predict(obs, deterministic=True)
    policy_x = problem.bounds.from_unit(action)
    env.close()
    policy_reward = RewardFunction(problem).terms(policy_x)["reward"]
    return _result(
        f"{algo} (SB3, sim)",
        best["x"],
        -best["reward"],
        calls["n"],
        history,
        t0,
        nfev_sim=calls["n"] + 1,
        nfev_chart=0,
        policy_design=policy_x,
        policy_reward=policy_reward,
        model=model,
    )
