"""Robust design methods: agreement with the seed's method, the black-box contract, the reward, the extras."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from clearance_env.design import CounterweightProblem
from clearance_env.params import preset
from clearance_env.rewards import RewardWeights
from clearance_env.robust.envelope import OperatingEnvelope, RobustRequirement, evaluate_envelope
from clearance_env.robust.methods import robust_design
from clearance_env.robust.reward import robust_reward
from clearance_env.robust.verify import SteadyState

# small, cheap envelope (rigid simulations of ~0.02 s)
ENV = OperatingEnvelope(omega=(150.0, 200.0), clearance=(5e-5, 1e-4))


def test_seed_chart_at_one_clearance_is_the_seeds_method() -> None:
    """With a single clearance the envelope reduces to the seed's problem: the same design as the baselines'
    gradient projection on CounterweightProblem.chart_constraint (an independent code path)."""
    from baselines.methods import chart_gradient_projection

    env = OperatingEnvelope(omega=100.0, clearance=5e-5)
    problem = CounterweightProblem(preset("paper"), objective="mass-and-inertia")
    ours = robust_design(problem, env, "seed-chart", options={"margin": 0.3})
    ref = chart_gradient_projection(
        CounterweightProblem(preset("paper"), objective="mass-and-inertia"),
        np.array([0.1, 0.0, 0.0]),
        margin=0.3,
    )
    assert ours.success
    assert np.allclose(ours.x, ref.x, atol=1e-6)
    assert ours.worst_margin == pytest.approx(0.3, abs=1e-4)
    assert ours.simulator_calls == {"chart": ours.nfev}


@pytest.mark.parametrize("method", ["random", "cma-es", "tpe"])
def test_black_box_contract(method: str) -> None:
    """Within budget, deterministic for a seed, and the returned design is the lightest feasible one it
    saw."""
    runs = [
        robust_design(
            CounterweightProblem(preset("paper"), objective="mass-and-inertia"),
            ENV,
            method,
            budget=60,
            seed=3,
            options={"omega_samples": 1},
        )
        for _ in range(2)
    ]
    a, b = runs
    assert np.array_equal(a.x, b.x)
    per_eval = 4 + 1 + 1 + 2
    assert a.simulator_calls["rigid"] <= 60 + per_eval - 1
    feasible = [h for h in a.history if h["feasible"]]
    if feasible:
        assert a.success and a.fun == pytest.approx(min(h["J"] for h in feasible))
        assert a.worst_margin >= 0.1
    else:
        assert not a.success and a.status == 1


def test_missing_optional_package_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "cma", None)
    with pytest.raises(ImportError, match=r"clearance-env\[opt\]"):
        robust_design(CounterweightProblem(preset("paper")), ENV, "cma-es", budget=10)


def test_robust_reward_scores_the_worst_point() -> None:
    problem = CounterweightProblem(preset("paper"), objective="mass-and-inertia")
    w = RewardWeights(target_margin=0.1)
    kept = robust_reward(problem, ENV, (0.16, -0.12, -0.05), weights=w, omega_samples=1)
    lost = robust_reward(problem, OperatingEnvelope(omega=80.0, clearance=3e-4), (0.0, 0.0, 0.0), weights=w)
    ev = evaluate_envelope(problem.scenario, ENV, (0.16, -0.12, -0.05), omega_samples=1)
    assert kept["contact_margin"] == pytest.approx(ev.worst_margin)
    assert kept["reward_margin"] == pytest.approx(-w.margin_weight * max(0.0, 0.1 - ev.worst_margin))
    assert kept["reward_inertia"] == pytest.approx(-problem.objective((0.16, -0.12, -0.05)) / w.inertia_ref)
    assert lost["reward_loss"] < 0.0 and lost["contact_margin"] < 0.0
    assert lost["loss_events_per_rev"] == pytest.approx(lost["envelope"].worst.loss_events_per_rev)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"method": "sgd"}, "method"),
        ({"method": "random", "budget": 0}, "budget"),
        ({"method": "random", "seed": -1}, "seed"),
        ({"method": "random", "fidelity": "chart"}, "fidelity"),
        ({"method": "cma-es", "options": {"sigma": 1.0}}, "option"),
    ],
)
def test_bad_arguments(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        robust_design(CounterweightProblem(preset("paper")), ENV, **kwargs)


@pytest.mark.slow
def test_multi_fidelity_meets_its_requirement_and_never_raises_j_in_refinement() -> None:
    problem = CounterweightProblem(preset("paper"), objective="mass-and-inertia")
    env = OperatingEnvelope(omega=(100.0, 150.0), clearance=(5e-5, 1.5e-4))
    res = robust_design(
        problem,
        env,
        "multi-fidelity",
        budget=300,
        options={
            "refine_fidelity": "rigid",
            "verify_options": {
                "clearances": 2,
                "stiffnesses": 1,
                "resolution": 4.0,
                "criterion": SteadyState(revolutions=5, max_revolutions=5),
            },
        },
    )
    calibrate = next(s for s in res.stages if s["stage"].startswith("calibrate"))
    assert res.fun <= calibrate["J"] + 1e-15
    ev = evaluate_envelope(problem.scenario, env, res.x, "rigid")
    assert ev.satisfies(RobustRequirement(res.required))
    assert res.success == res.verification.passed


def test_multi_fidelity_skips_a_chart_margin_the_chart_cannot_design(monkeypatch: pytest.MonkeyPatch) -> None:
    """A chart that cannot give a design at one margin of the ladder (an iterate outside its table: a
    ValueError) gives no candidate there: the stage says so and the calibration goes on up the ladder,
    instead of the whole design failing."""
    from clearance_env.robust import methods

    real = methods.robust_design

    def chart_fails_at_half(problem, envelope, method="multi-fidelity", **kw):  # type: ignore[no-untyped-def]
        if method == "envelope-chart-slsqp" and kw["options"]["margin"] == 0.5:
            raise ValueError("flypast (h1, h2, h3, Pi, zeta) = [...] is outside the compliant chart")
        return real(problem, envelope, method, **kw)

    monkeypatch.setattr(methods, "robust_design", chart_fails_at_half)
    problem = CounterweightProblem(preset("paper"), objective="mass-and-inertia")
    res = real(
        problem,
        ENV,
        "multi-fidelity",
        budget=40,
        options={"refine_fidelity": "rigid", "verify": False, "ladder": (0.5, 1.0, 2.0), "bisections": 0},
    )
    skipped = [s for s in res.stages if s["stage"] == "chart"]
    assert [s["chart_margin"] for s in skipped] == [0.5]
    assert "outside the compliant chart" in skipped[0]["no_design"]
    calibrate = next(s for s in res.stages if s["stage"].startswith("calibrate"))
    assert calibrate["chart_margin"] in (1.0, 2.0)


def test_compass_returns_its_last_feasible_design_when_the_budget_ends_it() -> None:
    """The refinement's compass search stopped by the budget in the middle of an iteration returns the last
    design it accepted (feasible, J never above the start's) instead of losing the refinement."""
    from clearance_env.robust.methods import EnvelopeSearch, _compass

    problem = CounterweightProblem(preset("paper"), objective="mass-and-inertia")
    x0 = robust_design(
        problem, ENV, "envelope-chart-slsqp", options={"chart": "rigid-physical", "margin": 1.0}
    ).x
    ended = 0
    for budget in range(8, 80, 9):
        search = EnvelopeSearch(problem, ENV, RobustRequirement(), "rigid", budget=budget)
        assert search.feasible(x0)
        x, _ = _compass(search, x0, 0.1, 0.0125)
        ended += search.exhausted
        assert evaluate_envelope(problem.scenario, ENV, x, "rigid").satisfies(RobustRequirement())
        assert problem.objective(x) <= problem.objective(x0) * (1 + 1e-12)  # unit-box round trip
    assert ended > 0  # the budget did end some of the searches
