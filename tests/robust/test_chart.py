"""Chart constraints over an envelope: the seed's chain rule against finite differences, the compliant "
"chart."""

from __future__ import annotations

import numpy as np
import pytest

from clearance_env.design import CounterweightProblem
from clearance_env.haines.hparams import haines_parameters
from clearance_env.params import preset
from clearance_env.robust.chart import EnvelopeChartConstraint, chart_margin
from clearance_env.robust.envelope import OperatingEnvelope
from clearance_env.robust.methods import robust_design

ENV = OperatingEnvelope(omega=(80.0, 150.0), clearance=(5e-5, 3e-4), stiffness=(5e7, 2e8))


def test_rigid_chart_reduces_the_envelope_to_its_clearances() -> None:
    con = EnvelopeChartConstraint(CounterweightProblem(preset("paper")), ENV, "rigid-physical")
    assert sorted({p.clearance for p in con.points}) == pytest.approx([5e-5, np.sqrt(5e-5 * 3e-4), 3e-4])
    assert len(con.points) == 3


@pytest.mark.parametrize("name", ["rigid-physical", "rigid-seed", "compliant"])
def test_chain_rule_gradient_matches_central_differences(name: str) -> None:
    """The seed's chain rule (margin gradient from the surface x forward differences of h) against central
    differences of the constraint value itself, at a design whose critical flypast is interior."""
    problem = CounterweightProblem(preset("paper"), objective="mass-and-inertia")
    con = EnvelopeChartConstraint(problem, ENV, name)
    x = np.array([0.12, -0.1, -0.03])
    g = con.gradient(x)
    widths = problem.bounds.upper - problem.bounds.lower
    fd = np.zeros(3)
    for j in range(3):
        d = 1e-4 * widths[j]
        e = np.eye(3)[j] * d
        fd[j] = (con.value(x + e) - con.value(x - e)) / (2 * d)
    assert np.allclose(g, fd, rtol=2e-2, atol=1e-3 * np.abs(fd).max())


def test_minimum_over_points_is_at_the_largest_clearance() -> None:
    """h1 ~ e^(-1/3): the rigid chart's worst point is the largest clearance."""
    con = EnvelopeChartConstraint(CounterweightProblem(preset("paper")), ENV, "rigid-physical")
    assert con.active_point([0.12, -0.1, -0.03]).clearance == pytest.approx(3e-4)


def test_compliant_chart_keeps_every_corner() -> None:
    """Pi = sqrt(k/M0) T with T ~ 1/omega and e^(1/3): the compliant margin depends on all three "
    "conditions."""
    con = EnvelopeChartConstraint(CounterweightProblem(preset("paper")), ENV, "compliant")
    assert len(con.points) == 9  # 8 corners and the centre
    assert con.margin.depends_on == ("omega", "clearance", "stiffness")


def test_compliant_groups_depend_on_speed_and_stiffness_through_k_over_omega_squared() -> None:
    """T ~ 1/omega and the h-parameters do not depend on omega, so (omega, k) and (2 omega, 4 k) give the same
    Pi, zeta and margin (the damping ratio is fixed)."""
    problem = CounterweightProblem(preset("paper"))
    margin = chart_margin("compliant")
    base = problem.scenario_for([0.12, -0.1, -0.03])
    qs = []
    for omega, k in ((90.0, 6e7), (180.0, 2.4e8)):
        sc = base.with_omega(omega).with_contact(stiffness=k)
        fp = haines_parameters(sc).critical_flypast
        qs.append(margin.coordinates(fp, sc))
    assert np.allclose(qs[0], qs[1], rtol=1e-9)
    m0, m1 = (margin.margin_and_gradient(q)[0] for q in qs)
    assert m0 == pytest.approx(m1, rel=1e-9)
    slow = base.with_omega(90.0).with_contact(stiffness=2.4e8)
    pi_slow = margin.coordinates(haines_parameters(slow).critical_flypast, slow)[3]
    assert pi_slow == pytest.approx(2 * qs[0][3])


def test_compliant_chart_method_meets_its_margin_at_every_point() -> None:
    """The design of 'compliant-chart-slsqp' has compliant physical margin >= 0.25 at every envelope point,
    checked through an independent path (haines_parameters with the chart criterion), and the method's
    reported worst margin is the smallest of those."""
    from clearance_env.haines.compliant_criteria import ChartCriterion

    problem = CounterweightProblem(preset("paper"), objective="mass-and-inertia")
    res = robust_design(problem, ENV, "compliant-chart-slsqp")
    assert res.success and res.chart == "compliant"
    con = EnvelopeChartConstraint(problem, ENV, "compliant")
    margins = []
    for pt in con.points:
        sc = ENV.scenario_at(problem.scenario_for(res.x), pt)
        ha = haines_parameters(sc, compliant=ChartCriterion(conservative=True))
        margins.append(min(f.compliant.physical_margin for f in ha.flypasts))
    assert min(margins) >= 0.25 - 1e-4
    assert res.worst_margin == pytest.approx(min(margins), abs=1e-9)
    rigid = robust_design(problem, ENV, "envelope-chart-slsqp")
    assert res.fun > rigid.fun  # the compliant threshold is above the rigid one here: a heavier design


def test_compliant_chart_refuses_other_laws_and_unknown_charts() -> None:
    ln = OperatingEnvelope(omega=(80.0, 150.0), clearance=(5e-5, 3e-4), stiffness=(5e10, 2e11), law="ln")
    with pytest.raises(ValueError, match="tabulated for 'kv' only"):
        EnvelopeChartConstraint(CounterweightProblem(preset("paper")), ln, "compliant").value([0.1, 0.0, 0.0])
    with pytest.raises(ValueError, match="compliant chart"):
        robust_design(
            CounterweightProblem(preset("paper")), ENV, "compliant-chart", options={"chart": "rigid-seed"}
        )
    with pytest.raises(ValueError, match="chart"):
        chart_margin("soft")


def test_simulated_flypast_margin_is_the_flypast_margin_with_its_gradient() -> None:
    """One envelope point (the reference): the constraint is the simulated-flypast margin of
    clearance_env.haines.flypast_margin, and its forward-difference gradient (step 1e-4 of the bounds)
    matches that module's central differences; its ladder starts at 0 and stays below the margin's cap."""
    from clearance_env.haines.flypast_margin import (
        simulated_flypast_margin,
        simulated_flypast_margin_gradient,
    )

    env = OperatingEnvelope(omega=100.0, clearance=5e-5, stiffness=1e8)
    problem = CounterweightProblem(preset("paper"))
    con = EnvelopeChartConstraint(problem, env, "simulated-flypast")
    assert con.step == 1e-4 and len(con.points) == 1
    x = np.array([0.15, -0.0873, -0.0197])  # the seed's margin-1.0 design
    sc = env.scenario_at(problem.scenario_for(x), con.points[0])
    ref, g_central = simulated_flypast_margin_gradient(sc)
    assert con.value(x) == ref.margin == simulated_flypast_margin(sc).margin
    np.testing.assert_allclose(con.gradient(x), g_central, rtol=3e-2)
    ladder = chart_margin("simulated-flypast").default_ladder
    assert ladder[0] == 0.0 and max(ladder) <= 1.0
