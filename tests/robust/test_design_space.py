"""The design vector built from a list of counterweights (``CounterweightProblem(space=...)``): the coupler's
space gives today's numbers exactly; n variables reach the objective, its gradient, the envelope, the
simulator-driven methods and the design command; the chart methods (coupler gradients) refuse other spaces."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from clearance_env.design import CounterweightProblem
from clearance_env.params import preset
from clearance_env.robust.chart import EnvelopeChartConstraint
from clearance_env.robust.config import parse_study
from clearance_env.robust.envelope import OperatingEnvelope, evaluate_envelope
from clearance_env.robust.mechanism_file import CounterweightEntry, CounterweightSpace
from clearance_env.robust.methods import robust_design
from tests.test_hardening import cli

ROOT = Path(__file__).resolve().parents[2]

ROCKER = "[[counterweight]]\nbody = 'rocker'\nmass = [0.0, 0.2]\na = [-0.05, 0.05]\nb = [-0.05, 0.05]\n"


def _four_bar_text(extra: str = "") -> str:
    """examples/four_bar_rigid.toml (omega 95-105 rad/s) without its [verification] table, ``extra`` and a second
    designed counterweight on the rocker: six design variables."""
    text = (ROOT / "examples" / "four_bar_rigid.toml").read_text().split("[verification]")[0]
    text = text.replace("omega = [80.0, 150.0]", "omega = [95.0, 105.0]")
    return f"{text}\n{extra}{ROCKER}"


def _space_problem(objective: str = "mass-and-inertia") -> CounterweightProblem:
    space = CounterweightSpace(
        (
            CounterweightEntry("coupler", (0.0, 0.3), (-0.2, 0.2), (-0.1, 0.1)),
            CounterweightEntry("crank", (0.0, 0.2), (-0.05, 0.05), (-0.05, 0.05)),
        )
    )
    return CounterweightProblem(preset(), space=space, objective=objective)  # type: ignore[arg-type]


def test_the_coupler_space_gives_todays_problem_bit_for_bit() -> None:
    """Objective, gradient, scenario and the chart envelope evaluation: identical floats with the coupler's
    space and with today's (m, a, b)."""
    x = np.array([0.15, -0.0873, -0.0197])
    for objective in ("seed", "mass-and-inertia"):
        old = CounterweightProblem(preset(), objective=objective)  # type: ignore[arg-type]
        new = CounterweightProblem(preset(), objective=objective, space=CounterweightSpace.coupler())  # type: ignore[arg-type]
        assert new.size == 3 and new.objective(x) == old.objective(x)
        assert new.objective_gradient(x).tolist() == old.objective_gradient(x).tolist()
        assert new.scenario_for(x) == old.scenario_for(x)
    env = OperatingEnvelope.around(preset(), omega=(100.0, 200.0))
    a = evaluate_envelope(preset(), env, x, "chart")
    b = evaluate_envelope(preset(), env, x, "chart", space=CounterweightSpace.coupler())
    assert a.design == b.design and a.points == b.points
    assert b.as_dict()["design"] == {"coupler.mass": 0.15, "coupler.a": -0.0873, "coupler.b": -0.0197}


def test_the_gradient_of_a_six_variable_objective_is_its_derivative() -> None:
    """dJ/dx of J = sum over the designed counterweights of m (a^2 + b^2) (+ m l_ref^2) against central
    differences (J is quadratic in each variable, so the difference is exact up to rounding)."""
    x = np.array([0.12, -0.05, 0.03, 0.08, 0.02, -0.01])
    for objective in ("seed", "mass-and-inertia"):
        p = _space_problem(objective)
        h = 1e-6
        fd = [(p.objective(x + h * e) - p.objective(x - h * e)) / (2 * h) for e in np.eye(6)]
        np.testing.assert_allclose(p.objective_gradient(x), fd, rtol=1e-7, atol=1e-12)
    # J by hand: the crank's counterweight adds its own term to the coupler's
    p = _space_problem("seed")
    assert p.objective(x) == pytest.approx(0.12 * (0.05**2 + 0.03**2) + 0.08 * (0.02**2 + 0.01**2), rel=1e-15)


def test_a_six_variable_design_reaches_the_scenario_and_is_checked() -> None:
    p = _space_problem()
    sc = p.scenario_for([0.1, 0.02, -0.03, 0.05, 0.01, 0.04])
    assert (sc.counterweight.mass, sc.counterweight.a, sc.counterweight.b) == (0.1, 0.02, -0.03)
    assert [(c.body, c.mass, c.a, c.b) for c in sc.extra_counterweights] == [("crank", 0.05, 0.01, 0.04)]
    with pytest.raises(ValueError, match=r"must be 6 finite values \(coupler\.mass"):
        p.objective([0.1, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"crank\.mass = -0\.01 must be >= 0"):
        p.scenario_for([0.1, 0.0, 0.0, -0.01, 0.0, 0.0])
    assert p.bounds.contains(p.bounds.from_unit(np.zeros(6)))
    np.testing.assert_allclose(
        p.bounds.to_unit(p.bounds.from_unit([0.3, -0.2, 1, -1, 0, 0.5])), [0.3, -0.2, 1, -1, 0, 0.5]
    )


@pytest.mark.parametrize(
    "method", ["seed-chart", "envelope-chart-slsqp", "compliant-chart", "multi-fidelity"]
)
def test_the_chart_methods_refuse_another_design_vector_in_one_line(method: str) -> None:
    p = _space_problem()
    env = OperatingEnvelope.around(preset(), omega=(100.0, 200.0))
    with pytest.raises(
        ValueError, match=rf"^method '{method}' needs the design vector \(coupler\.mass"
    ) as exc:
        robust_design(p, env, method)
    assert "\n" not in str(exc.value) and "crank.mass" in str(exc.value)
    with pytest.raises(ValueError, match="EnvelopeChartConstraint"):
        EnvelopeChartConstraint(p, env)
    with pytest.raises(ValueError, match="chart_constraint"):
        p.chart_constraint()


@pytest.mark.slow
def test_design_command_sizes_coupler_and_rocker_counterweights_of_a_four_bar(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """``clearance-env design`` on a four-bar with counterweights free on coupler and rocker (6 variables), the
    random method, rigid verification: the design is the first sample of seed 0 in the file's box, and its J
    and verification verdict agree with an independent evaluation of that design."""
    text = _four_bar_text(
        "[verification]\nmodel = 'rigid'\ngrid = [1, 1]\nrevolutions = 5\nmax_revolutions = 5\n"
        "resolution = 4.0\nneighbourhood = false\n"
    )
    cfg = tmp_path / "four_bar_two.toml"
    cfg.write_text(text)
    study = parse_study(text, str(cfg))
    space = study.design_space
    assert space.names == tuple(f"{b}.{f}" for b in ("coupler", "rocker") for f in ("mass", "a", "b"))
    code, out, err = cli(
        capsys, "design", "--config", str(cfg), "--method", "random", "--budget", "1", "--json", "--quiet"
    )
    assert code == 0, err
    res = json.loads(out)
    assert list(res["design"]) == list(space.names)
    x = np.array(list(res["design"].values()))
    expected = space.from_unit(np.random.default_rng(0).uniform(-1.0, 1.0, 6))
    np.testing.assert_array_equal(x, expected)
    l_ref = 0.5 * 0.152
    j = sum(m * (a * a + b * b + l_ref**2) for m, a, b in (x[:3], x[3:]))
    assert res["objective"] == pytest.approx(j, rel=1e-14)
    assert res["mechanism"] == "four-bar" and res["verification_model"] == "rigid"
    rows = res["verification"]
    need = res["min_force_ratio_required"]
    assert res["passed"] == all(r["passed"] for r in rows)
    assert all(r["passed"] == (r["loss_events_per_rev"] == 0 and r["min_force_ratio"] >= need) for r in rows)


def test_a_batch_of_six_variable_designs_is_the_designs_one_by_one() -> None:
    """evaluate_batch (one compiled h-parameter call) and evaluate agree for a two-counterweight space, and the
    crank's counterweight changes the flypasts (it is not dropped on the way)."""
    p = _space_problem()
    xs = np.array([[0.1, 0.02, -0.03, 0.05, 0.01, 0.04], [0.1, 0.02, -0.03, 0.0, 0.0, 0.0]])
    batch = p.evaluate_batch(xs, fidelity="chart")
    for e, x in zip(batch, xs, strict=True):
        f = p.evaluate(x, fidelity="chart")
        assert e.design == f.design == tuple(x) and e.objective == f.objective
        assert e.haines.critical_flypast.h1 == f.haines.critical_flypast.h1
    assert batch[0].haines.critical_flypast.h1 != batch[1].haines.critical_flypast.h1


@pytest.mark.parametrize("method", ["random", "tpe"])
def test_the_simulator_driven_methods_search_six_variables(method: str) -> None:
    """A one-evaluation search on a two-counterweight space: its design lies in the six-variable box, and its
    J and worst margin are those of an independent envelope evaluation of that design."""
    p = _space_problem()
    env = OperatingEnvelope.around(preset(), omega=(100.0, 120.0))
    opts = {"omega_samples": 0, "revolutions": 2.0}
    r = robust_design(p, env, method, budget=1, options=opts)
    assert r.x.shape == (6,) and p.bounds.contains(r.x)
    assert r.fun == p.objective(r.x)
    ev = evaluate_envelope(preset(), env, r.x, "rigid", space=p.space, omega_samples=0, revolutions=2.0)
    assert r.worst_margin == ev.worst_margin and list(ev.as_dict()["design"])[3:] == [
        "crank.mass",
        "crank.a",
        "crank.b",
    ]
