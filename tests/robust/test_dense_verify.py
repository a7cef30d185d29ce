"""The dense verification: a narrow dip between dense speeds is found and refined, the steady-state
criterion, the speed grid, the one-point neighbourhood (a synthetic evaluator: no simulation)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from clearance_env.design import CounterweightProblem
from clearance_env.params import preset
from clearance_env.robust.envelope import EnvelopePoint, OperatingEnvelope, RobustRequirement
from clearance_env.robust.verify import (
    SteadyPoint,
    SteadyState,
    dense_speeds,
    golden_section,
    sampled_minimum,
    steady_point,
    verify_design,
)

ENV = OperatingEnvelope(omega=(80.0, 150.0), clearance=(5e-5, 3e-4), stiffness=(5e7, 2e8))


class Dip:
    """Steady min-force ratio 0.4 everywhere but a Lorentzian dip of half-width ``width`` at ``w0`` (only at
    the largest clearance, deepest at the smallest stiffness)."""

    def __init__(self, w0: float = 95.3, width: float = 0.9, depth: float = 0.39) -> None:
        self.w0, self.width, self.depth = w0, width, depth
        self.calls: list[EnvelopePoint] = []

    def ratio(self, p: EnvelopePoint) -> float:
        wear = (p.clearance - 5e-5) / (3e-4 - 5e-5)
        soft = math.log(2e8 / p.stiffness) / math.log(4.0)
        return 0.4 - self.depth * wear * (0.5 + 0.5 * soft) / (1.0 + ((p.omega - self.w0) / self.width) ** 2)

    def __call__(self, points):  # type: ignore[no-untyped-def]
        self.calls += list(points)
        out = []
        for p in points:
            r = self.ratio(p)
            out.append(SteadyPoint(p, r, 100.0 * r, r, 0.0, 100.0, 8, True))
        return out


def _verify(evaluator, **kw):  # type: ignore[no-untyped-def]
    problem = CounterweightProblem(preset("paper"))
    return verify_design(
        problem, kw.pop("envelope", ENV), (0.1, 0.0, 0.0), evaluator=evaluator, relative_step=0.02, **kw
    )


def test_dense_speeds_ratio_and_ends() -> None:
    w = dense_speeds((80.0, 150.0), 0.02)
    assert w[0] == pytest.approx(80.0) and w[-1] == pytest.approx(150.0)
    assert np.all(w[1:] / w[:-1] <= 1.02 + 1e-12)
    assert len(w) == math.ceil(math.log(150 / 80) / math.log(1.02)) + 1


def test_golden_section_finds_each_bracket_minimum() -> None:
    centres = [0.3, 1.7]
    seen = []

    def f(items):  # type: ignore[no-untyped-def]
        seen.append(len(items))
        return [(x - centres[j]) ** 2 for j, x in items]

    res = golden_section([(0.0, 1.0), (1.0, 3.0)], f, [1e-4, 1e-4])
    assert [r[0] for r in res] == pytest.approx(centres, abs=1e-4)
    assert seen[0] == 4 and all(n <= 2 for n in seen[1:])  # one batch per iteration


def test_narrow_dip_between_dense_speeds_is_found_and_refined() -> None:
    ws = dense_speeds(ENV.omega, 0.02)
    i = int(np.searchsorted(ws, 95.0))
    dip = Dip(w0=math.sqrt(ws[i - 1] * ws[i]))  # the dip centre half-way between two dense speeds
    assert np.min(np.abs(ws - dip.w0)) > 0.9
    v = _verify(dip)
    assert not v.passed
    worst = v.worst_point
    assert worst.clearance == pytest.approx(3e-4) and worst.stiffness == pytest.approx(5e7)
    assert worst.omega == pytest.approx(dip.w0, abs=0.1 * 0.02 * dip.w0)
    assert v.worst_margin == pytest.approx(dip.ratio(EnvelopePoint(dip.w0, 3e-4, 5e7)), abs=0.01)
    assert v.dips and v.dips[0].margin == pytest.approx(v.worst_margin, abs=0.01)
    assert len(v.neighbourhood) >= 4
    cov = v.coverage
    assert cov["speeds"]["dense"] == len(ws) and cov["clearances"][0] == pytest.approx(5e-5)
    assert cov["failing_points"] == len(v.failing) > 0


def test_a_coarse_grid_would_have_passed_it() -> None:
    """The same dip seen only at 5 equally spaced speeds: every sample passes (why the grid was wrong)."""
    dip = Dip()
    need = RobustRequirement().min_force_ratio
    assert all(dip.ratio(EnvelopePoint(w, 3e-4, 5e7)) >= need for w in np.linspace(80, 150, 5))


def test_interior_clearance_minimum_is_searched() -> None:
    class Interior(Dip):
        def ratio(self, p: EnvelopePoint) -> float:
            u = math.log(p.clearance / 5e-5) / math.log(6.0)
            return 0.4 - 0.35 * math.exp(-(((u - 0.55) / 0.15) ** 2)) / (1 + ((p.omega - 120.0) / 2.0) ** 2)

    v = _verify(Interior())
    u = math.log(v.worst_point.clearance / 5e-5) / math.log(6.0)
    assert 0.45 < u < 0.65 and not v.passed


def test_one_point_envelope_gets_neighbourhood_and_warning() -> None:
    one = OperatingEnvelope(omega=(100.0, 100.0), clearance=(2e-4, 2e-4), stiffness=(1e8, 1e8))
    with pytest.warns(UserWarning, match="single point"):
        v = _verify(Dip(w0=104.0, depth=0.5), envelope=one)
    assert v.envelope.omega == pytest.approx((90.0, 110.0))
    assert v.envelope.clearance == pytest.approx((1.6e-4, 2.4e-4))
    assert v.envelope.stiffness == pytest.approx((5e7, 2e8))
    assert not v.passed and v.coverage["warnings"]
    with pytest.warns(UserWarning, match="no neighbourhood"):
        v1 = _verify(Dip(w0=104.0, depth=0.5), envelope=one, neighbourhood=False)
    assert {p.point for p in v1.points} == {EnvelopePoint(100.0, 2e-4, 1e8)} and v1.passed


def test_steady_state_criterion_is_validated() -> None:
    with pytest.raises(ValueError, match="tolerance"):
        SteadyState(tolerance=0.0)
    with pytest.raises(ValueError, match="revolutions"):
        SteadyState(revolutions=4, window=3)


def test_sampled_minimum_is_exact_for_a_parabola() -> None:
    x = np.linspace(-1.0, 1.0, 41)
    assert sampled_minimum(100.0 * (x - 0.013) ** 2 + 3.6) == pytest.approx(3.6, abs=1e-12)
    assert sampled_minimum(np.array([5.0, 4.0, 4.0, 5.0])) <= 4.0


def test_steady_point_judges_exactly_the_last_window() -> None:
    """On the rigid simulator (cheap): the steady statistics are those of a run whose steady window is the
    last 3 of the revolutions simulated, and a settled point stops at the first run."""
    from clearance_env.rigid import simulate_rigid

    env = OperatingEnvelope(omega=(100.0, 100.0), clearance=(5e-5, 5e-5), stiffness=(1e8, 1e8))
    base = preset("paper").with_design(0.1605, -0.1177, -0.0542)
    pt = EnvelopePoint(100.0, 5e-5, 1e8)
    crit = SteadyState(revolutions=6, max_revolutions=12)
    r = steady_point((base, env, pt, "rigid", {}, crit))
    ref = simulate_rigid(
        env.scenario_at(base, pt), revolutions=r.revolutions, transient_revolutions=r.revolutions - 3
    )
    assert r.min_force == ref.statistics.min_contact_force and r.margin == ref.statistics.contact_margin
    assert r.status == 0 and len(r.per_revolution) == r.revolutions
    tail = r.per_revolution[-3:]
    assert r.converged == (max(tail) - min(tail) <= crit.tolerance)
    assert r.revolutions in (6, 12)


def test_design_cli_prints_coverage_dips_and_the_failing_verdict(tmp_path, monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    """The design command's text and JSON outputs of a verification (synthetic: a dip at 95.3 rad/s)."""
    import json

    from scipy.optimize import OptimizeResult

    import clearance_env.robust.methods as methods
    from clearance_env.cli import main

    v = _verify(Dip())

    def fake_design(problem, envelope, method, **kw):  # type: ignore[no-untyped-def]
        return OptimizeResult(
            x=np.array([0.1, 0.0, 0.0]),
            fun=v.objective,
            success=False,
            message="calibrated; the dense verification still fails after 3 repair(s)",
            simulator_calls={"flexible": 10},
            wall_time_s=1.0,
            verification=v,
        )

    monkeypatch.setattr(methods, "robust_design", fake_design)
    cfg = tmp_path / "c.toml"
    cfg.write_text("[operating]\nomega = [80.0, 150.0]\n")
    assert main(["design", "--config", str(cfg), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "NO PASSING DESIGN" in out and "coverage:" in out and "dips found" in out
    assert f"dense pass of {v.coverage['speeds']['dense']} speeds" in out
    assert main(["design", "--config", str(cfg), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["passed"] is False and payload["coverage"]["points"] == len(payload["verification"])
    assert payload["dips"] and payload["worst_neighbourhood"]
