"""One reward: the environment, the baselines' reward function and the comparison's judge give the same numbers;
the reward's terms behave as documented (margin, chart fidelity, failures)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import clearance_env  # noqa: F401  (registers the ids)
from baselines.compare import judge
from baselines.methods import RewardFunction
from clearance_env.design import CounterweightProblem
from clearance_env.nominal import mean_bearing_force
from clearance_env.rewards import RewardWeights, reward_terms
from clearance_env.rigid import IntegratorOptions

DESIGNS = [np.array([0.0, 0.0, 0.0]), np.array([0.1605, -0.1177, -0.0542]), np.array([0.2, 0.15, -0.08])]


def test_env_baselines_and_comparison_agree() -> None:
    kw = dict(objective="mass-and-inertia", revolutions=2.0)
    rigid = CounterweightProblem(fidelity="rigid", **kw)  # type: ignore[arg-type]
    flexible = CounterweightProblem(fidelity="flexible", **kw)  # type: ignore[arg-type]
    fn = RewardFunction(rigid)
    env = gym.make("SliderCrankClearance-v1", fidelity="rigid", **kw)
    for x in DESIGNS:
        env.reset(seed=0)
        _, r_env, _, _, info = env.step(rigid.bounds.to_unit(x).astype(np.float32))
        x_env = np.array([info["design"][k] for k in "mab"])  # the float32 action, mapped back
        assert r_env == fn(x_env) == judge(x_env, rigid, flexible)["reward_rigid"]
        terms = reward_terms(rigid.objective(x_env), rigid.evaluate(x_env))
        assert r_env == terms["reward"]
        for key in ("reward_inertia", "reward_loss", "reward_flight", "reward_margin"):
            assert info[key] == terms[key]


def test_chart_fidelity_is_scored_by_its_prediction_not_as_a_failure() -> None:
    p = CounterweightProblem(fidelity="chart")
    kept, lost = DESIGNS[1], DESIGNS[0]  # the chart keeps contact for Table 2's margin 1.4, not the original
    for x, loss in ((kept, 0.0), (lost, 1.0)):
        ev = p.evaluate(x)
        t = reward_terms(p.objective(x), ev)
        assert t["loss_events_per_rev"] == loss
        assert t["contact_margin"] == pytest.approx(ev.chart["physical_margin"])
        assert t["free_flight_fraction"] == max(0.0, -ev.chart["physical_margin"])
    assert RewardFunction(p)(kept) > RewardFunction(p)(lost) > -20.0


def test_a_safety_margin_scores_better_than_grazing() -> None:
    """Same design cost, same (zero) losses: the term M* - M separates a grazing design from a safe one."""
    p = CounterweightProblem(fidelity="rigid", revolutions=2.0)
    ev = p.evaluate(DESIGNS[1])  # keeps contact with min force ~198 N
    f_ref = mean_bearing_force(p.scenario_for(DESIGNS[1]))
    assert ev.statistics.contact_margin == ev.statistics.min_contact_force / f_ref > 0.5
    w = RewardWeights()
    safe = reward_terms(1e-3, ev, w)
    assert safe["reward_margin"] == 0.0 and safe["reward"] == pytest.approx(-1.0)
    graze = reward_terms(1e-3, _with_min_force(ev, 0.0), w)
    assert graze["reward_margin"] == pytest.approx(-w.margin_weight * w.target_margin)
    assert graze["reward"] < safe["reward"]


def _with_min_force(ev, f):  # type: ignore[no-untyped-def]
    from dataclasses import replace

    return replace(ev, statistics=replace(ev.statistics, min_contact_force=f))


def test_failures_are_bounded_and_named() -> None:
    p = CounterweightProblem(
        fidelity="rigid", revolutions=2.0, simulation_options={"options": IntegratorOptions(max_steps=20)}
    )
    ev = p.evaluate(DESIGNS[1])
    assert not ev.success
    t = reward_terms(p.objective(DESIGNS[1]), ev)
    w = RewardWeights()
    assert t["loss_events_per_rev"] == w.failure_loss and t["free_flight_fraction"] == w.failure_flight
    assert math.isfinite(t["reward"]) and t["reward"] == reward_terms(p.objective(DESIGNS[1]), None)["reward"]


@pytest.mark.parametrize(
    ("field", "value"),
    [("margin_weight", -1.0), ("target_margin", 2.0), ("inertia_ref", 0.0), ("loss_weight", "x")],
)
def test_bad_weights(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=field):
        RewardWeights(**{field: value})  # type: ignore[arg-type]


def test_robust_reward_carries_the_balance_term() -> None:
    """The envelope reward charges the same shaking-force ratio (speed-independent) as the single-point reward."""
    from clearance_env.robust.envelope import OperatingEnvelope
    from clearance_env.robust.reward import robust_reward

    problem = CounterweightProblem(objective="mass-and-inertia")
    x = (0.16, -0.12, -0.05)
    env = OperatingEnvelope(omega=(150.0, 200.0), clearance=(5e-5, 1e-4))
    w0, w = RewardWeights(), RewardWeights(balance_weight=0.4)
    plain = robust_reward(problem, env, x, weights=w0, omega_samples=1)
    weighted = robust_reward(problem, env, x, weights=w, omega_samples=1)
    single = RewardFunction(problem, w).terms(np.array(x))
    assert plain["reward_balance"] == 0.0 and plain["shaking_force_ratio"] is None
    assert weighted["shaking_force_ratio"] == pytest.approx(single["shaking_force_ratio"], rel=1e-12)
    assert weighted["reward"] == plain["reward"] + weighted["reward_balance"]
    assert weighted["reward_balance"] == -0.4 * weighted["shaking_force_ratio"]
