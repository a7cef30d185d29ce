"""Dip constraints of the multi-fidelity repair: the window minimum follows a dip that moves with the design,
repairs add windows (not points), the screening stops in a failing window, the verdict when repairs run out."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

import clearance_env.robust.methods as methods
from clearance_env.design import CounterweightProblem
from clearance_env.params import preset
from clearance_env.robust.envelope import EnvelopePoint, OperatingEnvelope, evaluate_point
from clearance_env.robust.methods import (
    DIP_WINDOW_STEPS,
    DipConstraint,
    EnvelopeSearch,
    _repair_dips,
    dip_minima,
    robust_design,
)
from clearance_env.robust.verify import SteadyPoint

# small, cheap envelope (rigid simulations of ~0.02 s)
ENV = OperatingEnvelope(omega=(150.0, 200.0), clearance=(5e-5, 1e-4))
WIDE = OperatingEnvelope(omega=(80.0, 150.0), clearance=(5e-5, 3e-4), stiffness=(5e7, 2e8))


def lorentzian(centre: float, depth: float = 0.35, width: float = 0.9):  # type: ignore[no-untyped-def]
    """Margin 0.4 but for a resonance dip of half-width ``width`` at ``centre`` [rad/s]: the minimum of a
    design whose link mode meets a crank harmonic at ``centre``."""
    calls: list[float] = []

    def margins(points: list[EnvelopePoint]) -> list[float]:
        calls.extend(p.omega for p in points)
        return [0.4 - depth / (1.0 + ((p.omega - centre) / width) ** 2) for p in points]

    return margins, calls


@pytest.mark.parametrize("centre", [93.6, 95.0, 96.4])
def test_window_minimum_follows_a_moving_dip(centre: float) -> None:
    """The dip of the repaired design was at 95 rad/s; the next designs have it 1.4 rad/s either side. The
    window minimum finds it (to the 0.05 rad/s tolerance, margin 0.05) where the old fixed point would pass."""
    dip = DipConstraint(95.0, 3e-4, 2e8, half_width=2.7)
    margins, calls = lorentzian(centre)
    ((w, m),) = dip_minima([dip], WIDE, margins)
    assert abs(w - centre) < 0.05
    assert m == pytest.approx(0.05, abs=2e-3)  # 0.35 x (1 - 1 / (1 + (0.05/0.9)^2)) = 1e-3 off at most
    # golden section: 2 + ceil(log(tol / width) / log(0.618)) evaluations
    assert len(calls) <= 2 + math.ceil(math.log(0.05 / 5.4) / math.log(0.5 * (math.sqrt(5) - 1)))
    (fixed,) = margins([dip.at(95.0)])
    if abs(centre - 95.0) > 1.0:
        assert fixed > 0.25  # the fixed point of a point repair would call this design feasible


def test_window_screening_stops_at_the_first_failing_speed() -> None:
    margins, calls = lorentzian(95.2)
    dip = DipConstraint(95.0, 3e-4, 2e8, half_width=2.7)
    assert dip_minima([dip], WIDE, margins, stop_below=0.1) is None
    seen = list(calls)
    assert len(seen) < 12  # a full minimization of the 5.4 rad/s window to 0.05 rad/s takes 12
    values = margins([EnvelopePoint(w, 3e-4, 2e8) for w in seen])
    assert values[-1] < 0.1 and min(values[:-1]) >= 0.1  # stopped at the first failing speed
    # several windows advance in lockstep, each to its own minimum
    m1, _ = lorentzian(95.2)
    m2, _ = lorentzian(121.0, depth=0.2)

    def both(points: list[EnvelopePoint]) -> list[float]:
        return [(m1 if p.omega < 110 else m2)([p])[0] for p in points]

    found = dip_minima([dip, DipConstraint(120.0, 3e-4, 5e7, 2.0)], WIDE, both)
    assert found is not None
    assert abs(found[0][0] - 95.2) < 0.05 and abs(found[1][0] - 121.0) < 0.05
    assert found[1][1] == pytest.approx(0.2, abs=2e-3)


def test_dip_window_inside_the_envelope_and_bad_input() -> None:
    assert DipConstraint(81.0, 3e-4, 2e8, 2.7).window(WIDE) == (80.0, 83.7)
    merged = DipConstraint(90.0, 3e-4, 2e8, 2.0).merged(EnvelopePoint(91.5, 3e-4, 2e8), 2.0)
    assert merged.window(WIDE) == (88.0, 93.5)
    with pytest.raises(ValueError, match=r"DipConstraint.half_width = -1"):
        DipConstraint(90.0, 3e-4, 2e8, -1.0)
    with pytest.raises(ValueError, match=r"DipConstraint.tolerance = 5"):
        DipConstraint(90.0, 3e-4, 2e8, 2.0, tolerance=5.0)


def _failing(*points: tuple[float, float, float]) -> SimpleNamespace:
    """A failed verification with these (omega, clearance, ratio) failing points, dense step 2 %."""
    pts = sorted(
        (SteadyPoint(EnvelopePoint(w, e, 1e8), r, 100 * r, r, 0.0, 100.0, 8, True) for w, e, r in points),
        key=lambda p: p.margin,
    )
    worst = pts[0]
    return SimpleNamespace(
        passed=False,
        failing=pts,
        coverage={"speeds": {"dense_relative_step": 0.02}},
        worst_min_force_ratio=worst.min_force_ratio,
        worst_point=worst.point,
        simulator_calls={"flexible": len(pts)},
    )


def test_repair_adds_window_constraints_that_the_rigid_search_minimizes() -> None:
    """Repairs give windows (no fixed point joins the search); a second dip in a window widens it; the
    evaluation of a design holds each window's minimum, at or below a 21-speed scan of the window."""
    problem = CounterweightProblem(preset("paper"), objective="mass-and-inertia")
    search = EnvelopeSearch(problem, ENV, methods.RobustRequirement(), "rigid", budget=500)
    search.repair(0.05, dips=_repair_dips(_failing((170.0, 1e-4, 0.05), (190.0, 5e-5, 0.08)), None, 0.05))
    assert search.extra_points == [] and len(search.dips) == 2
    assert search.dips[0].half_width == pytest.approx(DIP_WINDOW_STEPS * 0.02 * 170.0)
    assert search.required == pytest.approx(0.15)
    search.repair(0.05, dips=_repair_dips(_failing((172.0, 1e-4, 0.04)), None, 0.05))
    assert len(search.dips) == 2 and search.extra_points == []
    lo, hi = search.dips[0].window(ENV)
    assert lo == pytest.approx(170.0 - 5.1) and hi == pytest.approx(172.0 + 1.5 * 0.02 * 172.0)
    x = np.array([0.1, -0.05, 0.0])
    calls0 = sum(search.calls.values())
    ev = search.evaluate(x)
    dip = search.dips[0]
    window_min = ev.points[0] if dip.covers(ev.points[0].point) else ev.points[1]  # the minima come first
    assert dip.covers(window_min.point)
    scan = [
        evaluate_point(problem.scenario, ENV, x, dip.at(w), "rigid").margin for w in np.linspace(lo, hi, 11)
    ]
    # at or below the scan, up to the slope of the margin (5e-4 per rad/s here) x the 0.05 rad/s tolerance
    assert window_min.margin <= min(scan) + 1e-4
    assert ev.worst_margin <= window_min.margin
    # budget accounting: every window simulation counted once; a repeated evaluation is the cache's
    assert sum(search.calls.values()) - calls0 == sum(ev.simulator_calls.values())
    assert search.evaluate(x) is ev and sum(search.calls.values()) - calls0 == sum(
        ev.simulator_calls.values()
    )


def test_feasibility_screens_the_dip_windows_first() -> None:
    problem = CounterweightProblem(preset("paper"), objective="mass-and-inertia")
    search = EnvelopeSearch(problem, ENV, methods.RobustRequirement(), "rigid", budget=500)
    search.repair(0.85, dips=[DipConstraint(170.0, 1e-4, ENV.stiffness[0], 5.0)])  # requirement 0.95
    ev = search.evaluate(np.array([0.1, -0.05, 0.0]), feasibility=True)
    assert not ev.complete and ev.worst_margin < 0.95
    assert all(search.dips[0].covers(r.point) for r in ev.points)  # stopped in the window
    assert sum(ev.simulator_calls.values()) <= 2


def _quick_multi_fidelity(budget: int = 400, **options: object):  # type: ignore[no-untyped-def]
    """The multi-fidelity method on the paper preset over ``ENV`` with a short ladder, no bisection, one compass
    step and rigid refinement (the verification is the test's), ``options`` added (they override these)."""
    problem = CounterweightProblem(preset("paper"), objective="mass-and-inertia")
    base = {
        "refine_fidelity": "rigid",
        "ladder": (0.25, 1.0, 4.0),
        "bisections": 0,
        "step": 0.1,
        "min_step": 0.1,
        "omega_samples": 0,
    }
    return robust_design(problem, ENV, "multi-fidelity", budget=budget, options={**base, **options})


def test_multi_fidelity_says_so_when_the_repairs_run_out(monkeypatch: pytest.MonkeyPatch) -> None:
    """A verification that always fails: each repair adds a dip window and raises the requirement; after
    ``max_repairs`` the result fails with the reason."""
    seen: list[int] = []

    def fake_verify(problem, envelope, x, requirement, **kw):  # type: ignore[no-untyped-def]
        seen.append(len(seen))
        return _failing((160.0 + 15.0 * len(seen), 1e-4, 0.05))

    monkeypatch.setattr(methods, "verify_design", fake_verify)
    res = _quick_multi_fidelity(max_repairs=2)
    assert len(seen) == 3 and not res.success and res.status == 5
    assert "still fails after 2 repair(s)" in res.message and "dip constraint" in res.message
    assert res.required == pytest.approx(0.1 + 2 * 0.02)  # the default requirement step
    assert [d["omega"] for d in res.dip_constraints] == [175.0, 190.0]
    repairs = [s for s in res.stages if s["stage"].startswith("repair")]
    assert [len(s["dip_constraints"]) for s in repairs] == [1, 2]


def test_neighbouring_failing_speeds_make_one_window() -> None:
    """Failing speeds one dense step (2 %) apart on one line are one band, hence one window from the lowest
    - h to the highest + h; a failing speed farther away, or on another line, has its own; worst first."""
    v = _failing(
        (84.0, 3e-4, 0.05), (85.68, 3e-4, 0.02), (87.39, 3e-4, 0.06), (120.0, 3e-4, 0.09), (86.0, 5e-5, 0.07)
    )
    dips = _repair_dips(v, None, 0.05)
    assert len(dips) == 3
    band, single = dips[0], dips[2]
    assert band.window(WIDE) == pytest.approx((84.0 - 0.03 * 84.0, 87.39 + 0.03 * 87.39))
    assert (dips[1].clearance, dips[1].omega) == (5e-5, 86.0)
    assert single.window(WIDE) == pytest.approx((120.0 - 3.6, 120.0 + 3.6))
    assert [d.half_width for d in _repair_dips(v, 2.0, 0.05)][1:] == [2.0, 2.0]

    # the same failing points off the worst line (interior stiffness 1e8 of WIDE) inside its window: dropped
    off_line = _failing((89.5, 3e-4, 0.02), (88.9, 3e-4, 0.05))
    off_line.failing = [
        *off_line.failing,
        SteadyPoint(EnvelopePoint(89.4, 2.7e-4, 2e8), 0.06, 6.0, 0.06, 0.0, 100.0, 8, True),
        SteadyPoint(EnvelopePoint(125.0, 2.7e-4, 2e8), 0.08, 8.0, 0.08, 0.0, 100.0, 8, True),
    ]
    off_line.envelope = WIDE
    dips = _repair_dips(off_line, None, 0.05)
    assert [(d.clearance, d.stiffness) for d in dips] == [(3e-4, 1e8), (2.7e-4, 2e8)]
    assert dips[0].window(WIDE) == pytest.approx((88.9 - 0.03 * 88.9, 89.5 + 0.03 * 89.5))


def test_every_stiffness_repair_opens_each_window_on_both_stiffness_lines() -> None:
    """With dip_lines="every-stiffness" a dip seen on the 5e7 N/m line only (the verification stops at its first
    failing chunk) is constrained on the 2e8 N/m line too, at the same speeds; a window already there that holds
    those speeds is not repeated; the default constrains the failing line only; an unknown choice is refused."""
    v = SimpleNamespace(
        passed=False,
        failing=[
            SteadyPoint(EnvelopePoint(139.3, 3e-4, 5e7), 0.0, 0.0, 0.0, 1.3, 100.0, 8, True),
            SteadyPoint(EnvelopePoint(120.2, 3e-4, 5e7), 0.04, 4.0, 0.04, 0.0, 100.0, 8, True),
            SteadyPoint(EnvelopePoint(121.0, 3e-4, 2e8), 0.06, 6.0, 0.06, 0.0, 100.0, 8, True),
        ],
        coverage={"speeds": {"dense_relative_step": 0.02}},
        envelope=WIDE,
    )
    failing = _repair_dips(v, None, 0.05)
    assert [(d.omega, d.stiffness) for d in failing] == [(139.3, 5e7), (120.2, 5e7), (121.0, 2e8)]
    both = _repair_dips(v, None, 0.05, lines="every-stiffness")
    windows = sorted((d.stiffness, d.window(WIDE)) for d in both)
    band = (
        120.2 - 0.03 * 120.2,
        121.0 + 0.03 * 121.0,
    )  # 120.2 (5e7) and 121.0 (2e8) overlap: one band a line
    top = (139.3 - 0.03 * 139.3, 139.3 + 0.03 * 139.3)
    assert [k for k, _ in windows] == [5e7, 5e7, 2e8, 2e8]
    for (_, got), want in zip(windows, [band, top, band, top], strict=True):
        assert got == pytest.approx(want)
    with pytest.raises(ValueError, match="dip_lines = 'all' must be one of failing, every-stiffness"):
        _repair_dips(v, None, 0.05, lines="all")


class _BowlSearch:
    """A stand-in for :class:`EnvelopeSearch`: two points whose margins fall off linearly from the design
    ``(0.2, -0.05, 0.05)``, the second losing contact beyond 0.3 from it in the unit box (L1), more often the
    farther (``10 (d - 0.3)`` loss events a revolution), counting evaluations."""

    def __init__(self, required: float = 0.12) -> None:
        from clearance_env.design import DesignBounds

        self.problem = SimpleNamespace(bounds=DesignBounds())
        self.required, self.evaluations, self.exhausted = required, 0, False
        self.centre = self.problem.bounds.to_unit(np.array([0.2, -0.05, 0.05]))

    def evaluate(self, x: np.ndarray) -> SimpleNamespace:
        self.evaluations += 1
        d = float(np.abs(self.problem.bounds.to_unit(x) - self.centre).sum())
        point = SimpleNamespace(margin=max(0.0, 0.3 - d), loss_events_per_rev=0.0, status=0)
        lossy = SimpleNamespace(margin=0.0, loss_events_per_rev=max(0.0, 10.0 * (d - 0.3)), status=0)
        if d <= 0.3:
            lossy.margin = 0.3 - d
        return SimpleNamespace(points=(point, lossy))


def test_restoration_walks_an_infeasible_design_into_the_feasible_set() -> None:
    """From a design far from the feasible set (losing contact at one point, the worst margin 0 at both, so the
    worst margin alone does not grade it) the restoration compass lowers the graded shortfall at every accepted
    move and stops at the first feasible design (shortfall exactly 0), at most ``0.3 - 0.12`` from the centre."""
    search = _BowlSearch()
    x0 = search.problem.bounds.from_unit(search.centre + np.array([0.3, -0.2, 0.1]))  # d = 0.6
    assert methods._shortfall(search, x0) == pytest.approx(2 * 0.12 + 0.12 * 3.0)
    x, nit = methods._restore(search, x0, 0.1, 0.0125)  # type: ignore[arg-type]
    assert methods._shortfall(search, x) == 0.0 and nit >= 1
    d = float(np.abs(search.problem.bounds.to_unit(x) - search.centre).sum())
    assert 0.3 - 0.12 - 0.1 <= d <= 0.3 - 0.12 + 1e-12  # feasible, and it stopped on entering the set
    far = _BowlSearch()
    far.exhausted = True  # no budget: the start comes back unchanged
    x_same, n_same = methods._restore(far, x0, 0.1, 0.0125)  # type: ignore[arg-type]
    assert n_same == 0 and np.allclose(x_same, x0)


def test_multi_fidelity_says_so_when_no_design_is_feasible_after_a_repair(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A requirement raised to 1 (contact force at least the mean bearing force) leaves no chart design
    feasible: the loop stops after that repair and says why, with the last verified design."""
    monkeypatch.setattr(methods, "verify_design", lambda *a, **kw: _failing((175.0, 1e-4, 0.05)))
    res = _quick_multi_fidelity(repair_step=0.9)
    assert not res.success and res.status == 5 and res.required == 1.0
    assert "after repair 1 no chart margin of the ladder (up to 4)" in res.message
    assert "still fails after 1 repair(s)" in res.message
