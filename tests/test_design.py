"""The counterweight problem: bounds, objectives, the seed's chart sensitivities, counting, degeneracy."""

from __future__ import annotations

import numpy as np
import pytest

from clearance_env.design import CounterweightProblem, DesignBounds
from clearance_env.rigid import simulate_rigid


def test_bounds_map_and_validation() -> None:
    b = DesignBounds()
    np.testing.assert_allclose(b.from_unit([-1, -1, -1]), [0.0, -0.2, -0.1])
    np.testing.assert_allclose(b.from_unit([1, 1, 1]), [0.3, 0.2, 0.1])
    np.testing.assert_allclose(b.from_unit([5, -5, 0]), [0.3, -0.2, 0.0])  # clipped
    x = np.array([0.1605, -0.1177, -0.0542])
    np.testing.assert_allclose(b.from_unit(b.to_unit(x)), x, rtol=1e-12)
    with pytest.raises(ValueError, match="mass"):
        DesignBounds(mass=(-0.1, 0.3))
    with pytest.raises(ValueError, match="low < high"):
        DesignBounds(a=(0.2, -0.2))


@pytest.mark.parametrize("objective", ["seed", "mass-and-inertia"])
def test_objective_gradient(objective: str) -> None:
    p = CounterweightProblem(objective=objective)  # type: ignore[arg-type]
    x = np.array([0.12, -0.07, 0.03])
    g = p.objective_gradient(x)
    fd = np.array([(p.objective(x + 1e-7 * e) - p.objective(x - 1e-7 * e)) / 2e-7 for e in np.eye(3)])
    np.testing.assert_allclose(g, fd, rtol=1e-6)
    if objective == "seed":
        assert p.objective(x) == pytest.approx(0.12 * (0.07**2 + 0.03**2))


@pytest.mark.parametrize(
    ("kind", "chart", "surface"),
    [("seed", "rigid", None), ("physical", "rigid", None), ("physical", "compliant", None),
     ("physical", "compliant", "raw")],
)  # fmt: skip
def test_chart_margin_gradient_by_the_seed_chain_rule(kind: str, chart: str, surface: str | None) -> None:
    """eq. (7): chart gradient (eq. 8) times Dh/Db (eq. 9) equals the direct derivative of the margin; on the
    compliant chart the chain runs through (h1, h2, h3, Pi, zeta)."""
    p = CounterweightProblem()
    kw = {"chart": chart, "surface": surface}
    x = np.array([0.15, -0.0873, -0.0197])
    g = p.chart_margin_gradient(x, kind, central=True, **kw)  # type: ignore[arg-type]
    d = np.array([0.3, -0.4, 0.2]) * 1e-4
    direct = (p.chart_margin(x + d, kind, **kw) - p.chart_margin(x - d, kind, **kw)) / 2.0  # type: ignore[arg-type]
    assert g @ d == pytest.approx(direct, rel=2e-2)
    forward = p.chart_margin_gradient(x, kind, **kw)  # type: ignore[arg-type]
    np.testing.assert_allclose(forward, g, rtol=1e-2, atol=1e-3 * np.abs(g).max())


def test_compliant_chart_margin_is_the_flypasts_smallest() -> None:
    """The compliant chart margin equals the smallest physical margin of the flypasts placed by the chart
    criterion (an independent path: haines_parameters), and the rigid one the rigid chart's."""
    from clearance_env.haines.compliant_criteria import ChartCriterion
    from clearance_env.haines.hparams import haines_parameters

    p = CounterweightProblem()
    x = np.array([0.12, -0.1, -0.03])
    for surface in ("conservative", "raw"):
        crit = ChartCriterion(conservative=surface == "conservative")
        ha = haines_parameters(p.scenario_for(x), compliant=crit)
        expected = min(f.compliant.physical_margin for f in ha.flypasts)
        got = p.chart_margin(x, "physical", chart="compliant", surface=surface)
        assert got == pytest.approx(expected, rel=1e-12)
    rigid = min(f.physical_margin for f in haines_parameters(p.scenario_for(x)).flypasts)
    assert p.chart_margin(x, "physical", chart="rigid") == pytest.approx(rigid, rel=1e-12)


def test_default_chart_follows_the_margin_and_the_contact_law() -> None:
    p = CounterweightProblem()
    assert p.default_chart("physical") == "compliant" and p.default_chart("seed") == "rigid"
    x = [0.12, -0.1, -0.03]
    explicit = p.chart_margin(x, "physical", chart="compliant", surface="conservative")
    assert p.chart_margin(x, "physical") == explicit
    assert p.chart_margin(x) == p.chart_margin(x, "seed", chart="rigid")
    ln = CounterweightProblem(p.scenario.with_contact(law="ln", stiffness=None))
    assert ln.default_chart("physical") == "rigid"
    with pytest.raises(ValueError, match="tabulated for 'kv' only"):
        ln.chart_constraint(0.0, "physical", chart="compliant")
    with pytest.raises(ValueError, match="defined on the rigid chart only"):
        p.chart_constraint(0.0, "seed", chart="compliant")
    with pytest.raises(ValueError, match="chart = 'soft'"):
        p.chart_margin(x, "physical", chart="soft")
    with pytest.raises(ValueError, match="surface = 'smooth'"):
        p.chart_margin(x, "physical", surface="smooth")
    with pytest.raises(ValueError, match="surface applies to chart='compliant' only"):
        p.chart_margin(x, "physical", chart="rigid", surface="raw")


def test_compliant_constraint_optimum_keeps_contact_in_the_rigid_simulation() -> None:
    """The documented choice of the conservative surface (design module docstring): SLSQP on the reference
    problem at M = 0 meets the constraint, is heavier than the rigid chart's optimum, and keeps contact in
    the rigid simulation (2 revolutions), which the rigid chart's optimum does not."""
    p = CounterweightProblem(objective="mass-and-inertia", revolutions=2.0)
    out = {}
    for chart in ("compliant", "rigid"):
        con = p.chart_constraint(0.0, "physical", chart=chart)
        res = p.minimize_objective(con, [0.1, 0.0, 0.0])
        assert res.success and con["fun"](res.x) >= -1e-6
        out[chart] = (res.fun, p.evaluate(res.x, "rigid").contact_lost)
    assert out["compliant"][0] > out["rigid"][0]
    assert out["compliant"][1] is False and out["rigid"][1] is True


def test_evaluations_are_counted_per_fidelity() -> None:
    p = CounterweightProblem(fidelity="rigid", revolutions=2.0)
    x = np.array([0.1605, -0.1177, -0.0542])
    ev = p.evaluate(x)
    assert p.evaluation_counts["rigid"] == 1
    ref = simulate_rigid(p.scenario_for(x), revolutions=2.0).statistics
    assert ev.statistics == ref and not ev.contact_lost
    ev_chart = p.evaluate(np.zeros(3), "chart")
    assert p.evaluation_counts["chart"] == 1 and ev_chart.contact_lost  # the original: loss predicted
    assert ev_chart.chart["margin"] < 0 and ev_chart.statistics is None


def test_invalid_designs_and_arguments() -> None:
    p = CounterweightProblem()
    with pytest.raises(ValueError, match="3 components"):
        p.objective([0.1, 0.0])
    with pytest.raises(ValueError, match="finite"):
        p.evaluate([np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match="mass"):
        p.objective([-0.1, 0.0, 0.0])
    with pytest.raises(ValueError, match="fidelity"):
        CounterweightProblem(fidelity="exact")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="objective"):
        CounterweightProblem(objective="cheap")  # type: ignore[arg-type]


def test_seed_objective_is_degenerate() -> None:
    """The seed's objective: minimizing Y0 under the chart constraint puts m on its upper bound."""
    p = CounterweightProblem()
    res = p.minimize_objective(p.chart_constraint(1.0), [0.1, 0.0, 0.0], optimizer="gradient-projection")
    assert res.success
    assert res.x[0] == pytest.approx(0.3, abs=1e-6)
    assert p.chart_margin(res.x) >= 1.0 - 1e-4
    # the mass-and-inertia objective is not degenerate: its optimum uses far less mass
    q = CounterweightProblem(objective="mass-and-inertia")
    res2 = q.minimize_objective(q.chart_constraint(1.0), [0.1, 0.0, 0.0], optimizer="gradient-projection")
    assert res2.success and res2.x[0] < 0.25 and q.chart_margin(res2.x) >= 1.0 - 1e-4


def test_both_optimizers_reach_the_same_constrained_optimum() -> None:
    """The seed's gradient projection and SLSQP minimize the same J under the same chart constraint: their
    optima agree (to the projection's constraint tolerance ctol = 1e-4, which lets it sit marginally on the
    infeasible side, so its J is slightly lower; measured 1.3e-4 relative), and the options replace the
    defaults (one SLSQP iteration does not converge)."""
    p = CounterweightProblem(objective="mass-and-inertia")
    con = p.chart_constraint(0.25, "physical", chart="rigid")
    gp = p.minimize_objective(con, [0.1, 0.0, 0.0], optimizer="gradient-projection")
    sq = p.minimize_objective(con, [0.1, 0.0, 0.0], optimizer="slsqp")
    assert gp.success and sq.success
    assert con["fun"](sq.x) >= -1e-9 and con["fun"](gp.x) >= -1e-4
    assert gp.fun == pytest.approx(sq.fun, rel=1e-3)
    np.testing.assert_allclose(gp.x, sq.x, atol=1e-3)
    short = p.minimize_objective(con, [0.1, 0.0, 0.0], options={"maxiter": 1})
    assert short.nit == 1 and not short.success
    with pytest.raises(
        ValueError, match=r"optimizer = 'newton' must be one of \('slsqp', 'gradient-projection'\)"
    ):
        p.minimize_objective(con, [0.1, 0.0, 0.0], optimizer="newton")


@pytest.mark.parametrize("fidelity", ["chart", "rigid"])
def test_batch_evaluation_equals_single_evaluation(fidelity: str, rng: np.random.Generator) -> None:
    """evaluate_batch (parallel flypast searches, one batched rigid call) gives evaluate's numbers exactly."""
    p = CounterweightProblem(fidelity=fidelity, revolutions=2.0)
    xs = p.bounds.from_unit(rng.uniform(-1, 1, 3))[None]
    xs = np.vstack([xs, [p.bounds.from_unit(rng.uniform(-1, 1, 3)) for _ in range(4)], np.zeros((1, 3))])
    scenarios = [p.scenario.with_omega(w) for w in (80.0, 100.0, 120.0, 150.0, 100.0, 100.0)]
    batch = p.evaluate_batch(xs, scenarios)
    assert p.evaluation_counts[fidelity] == len(xs)
    for x, sc, b in zip(xs, scenarios, batch, strict=True):
        single = p.with_scenario(sc).evaluate(x)
        assert b.statistics == single.statistics and b.contact_lost == single.contact_lost
        assert b.chart == single.chart and b.objective == single.objective
        assert b.haines.critical_flypast.h1 == single.haines.critical_flypast.h1
    with pytest.raises(ValueError, match="scenarios"):
        p.evaluate_batch(xs, scenarios[:2])


def test_batch_evaluation_goes_through_the_simulator_registry(monkeypatch: pytest.MonkeyPatch) -> None:
    """The batched path is the registry entry's batch function; a simulate argument it does not take and that
    changes the numbers (here the contact damping's effective mass) sends the runs one by one, with evaluate's
    numbers, instead of being dropped."""
    from dataclasses import replace

    from clearance_env.simulation import registry

    calls: list[int] = []
    entry = registry.SIMULATORS["rigid"]
    real = entry.batch_function_object()

    def counting_batch(scenarios, **kwargs):  # type: ignore[no-untyped-def]
        calls.append(len(scenarios))
        return real(scenarios, **kwargs)

    import importlib

    def fake_load(target: str):  # type: ignore[no-untyped-def]
        if target == entry.batch:
            return counting_batch
        module, _, attribute = target.partition(":")
        return getattr(importlib.import_module(module), attribute)

    monkeypatch.setattr(registry, "_load", fake_load)
    xs = np.array([[0.0, 0.0, 0.0], [0.1, -0.05, 0.0]])
    p = CounterweightProblem(fidelity="rigid", revolutions=2.0)
    default = p.evaluate_batch(xs)
    assert calls == [2]
    heavy = CounterweightProblem(
        fidelity="rigid", revolutions=2.0, simulation_options={"effective_mass": 5.0}
    )
    batch = heavy.evaluate_batch(xs)
    assert calls == [2], "effective_mass is not an argument of the batch: the runs must go one by one"
    for x, b, d in zip(xs, batch, default, strict=True):
        assert b.statistics == heavy.evaluate(x).statistics
        assert b.statistics != d.statistics  # the argument changes the numbers: dropping it would be wrong
    monkeypatch.setitem(registry.SIMULATORS, "rigid", replace(entry, batch=None))
    single = p.evaluate_batch(xs)
    assert calls == [2] and [s.statistics for s in single] == [d.statistics for d in default]
