"""Warm starts along omega in the dense verification (:class:`clearance_env.robust.verify.WarmStartEvaluator`):
the judged numbers are the cold starts' within the steady-state criterion's tolerance, at a resonance dip of the
committed paper design; a warm point the criterion rejects is continued; how the chains are formed."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from clearance_env.params import preset
from clearance_env.robust.config import load_study
from clearance_env.robust.envelope import EnvelopePoint, OperatingEnvelope
from clearance_env.robust.verify import (
    SimulatorEvaluator,
    SteadyPoint,
    SteadyState,
    WarmStartEvaluator,
    verify_design,
)

ROOT = Path(__file__).resolve().parents[2]
PAPER_DESIGN = (0.16102058819649565, -0.12656411807764184, -0.03706761259979287)
"""The design of ``results/design_paper/design.json`` (``clearance-env design --config examples/paper.toml``):
its verification's worst point is the dip at 89.36 rad/s, 300 um, 5e7 N/m."""
DIP_SPEEDS = (89.0, 89.9, 90.8)
"""Across the dip, 1 % apart (the dense pass's step is 2 %)."""


@pytest.fixture(scope="module")
def dip_runs() -> tuple[list, list, SteadyPoint, SteadyState]:  # type: ignore[type-arg]
    """Cold and warm evaluations of the dip speeds (the warm chain's head, 89 rad/s, is itself a cold start), and
    89.9 rad/s warm-started from 89 rad/s with a first run of 6 revolutions."""
    study = load_study(ROOT / "examples" / "paper.toml")
    problem = study.problem()
    base = problem.scenario_for(problem._design(PAPER_DESIGN))
    args = (base, study.envelope, "flexible", study.simulation_options("flexible"))
    crit = SteadyState()
    pts = [EnvelopePoint(w, 3e-4, 5e7) for w in DIP_SPEEDS]
    cold = SimulatorEvaluator(*args, crit)(pts[1:])
    ev = WarmStartEvaluator(*args, crit)
    warm = ev(pts)
    short = WarmStartEvaluator(*args, crit, warm_revolutions=6)
    key = (3e-4, 5e7)
    short.states[key] = [s for s in ev.states[key] if s[0] == DIP_SPEEDS[0]]
    return cold, warm, short(pts[1:2])[0], crit


def test_warm_starts_judge_a_resonance_dip_as_cold_starts_do(dip_runs) -> None:  # type: ignore[no-untyped-def]
    """Minimum force, its ratio and the loss counts of each warm-started point agree with the cold start's
    within the steady-state tolerance (0.01 of the mean nominal bearing force). Measured: 0.0072 and 0.0003; a
    40-revolution cold run gives 0.2817 and 0.2649, 0.0026 and 0.0003 above the cold starts, 0.0098 and 0.0000
    above the warm ones: the criterion's spread test passes a slow drift, from either start. (Inside the dip a
    warm start saves nothing: 8 + 8 revolutions as cold; the saving is elsewhere, docs and slow test below.)"""
    cold, warm, _, crit = dip_runs
    assert warm[0].warm_from is None  # the chain's head: the centred start
    assert [w.warm_from for w in warm[1:]] == pytest.approx(DIP_SPEEDS[:-1])
    for c, w in zip(cold, warm[1:], strict=True):
        assert c.status == w.status == 0 and c.converged and w.converged
        assert c.point == w.point and w.reference_force == pytest.approx(c.reference_force, rel=1e-12)
        assert abs(w.min_force_ratio - c.min_force_ratio) <= crit.tolerance
        assert abs(w.min_force - c.min_force) <= crit.tolerance * c.reference_force
        assert w.loss_events_per_rev == c.loss_events_per_rev == 0.0
        assert w.startup_loss_revolutions == c.startup_loss_revolutions == 0


def test_a_warm_point_that_has_not_settled_is_continued(dip_runs) -> None:  # type: ignore[no-untyped-def]
    """At 89.9 rad/s, warm-started from 89 rad/s, a first run of 6 revolutions ends on a spread above the
    tolerance: the run is continued to 12 (twice the revolutions since the start) and judged on its last 3."""
    cold, _, r, crit = dip_runs
    per = np.asarray(r.per_revolution)
    n0 = 6
    assert r.warm_from == DIP_SPEEDS[0]
    assert np.ptp(per[n0 - crit.window : n0]) > crit.tolerance  # the first run alone fails the criterion
    assert r.revolutions == r.revolutions_simulated == 2 * n0 == per.size
    assert r.converged and np.ptp(per[-crit.window :]) <= crit.tolerance
    # the judged minimum (the simulator's exact statistics) is that of the last 3 revolutions of the continued run,
    # not of the first run's window: the sampled minima there agree to the sampling's accuracy (0.4 N at 9000
    # samples a revolution: 0.0014), those of revolutions 4-6 lie 0.03 lower
    assert r.min_force_ratio == pytest.approx(per[-crit.window :].min(), abs=2e-3)
    assert per[n0 - crit.window : n0].min() < r.min_force_ratio - 10 * 2e-3
    assert abs(r.min_force_ratio - cold[0].min_force_ratio) <= crit.tolerance


def test_chains_follow_omega_within_each_line() -> None:
    """Grouped by (clearance, stiffness), ordered by omega; a point continues its predecessor's chain, or starts
    from a known state that is nearer, or cold when neither lies within ``max_speed_step``."""
    env = OperatingEnvelope(omega=(80.0, 150.0), clearance=(5e-5, 3e-4), stiffness=(5e7, 2e8))
    ev = WarmStartEvaluator(preset("paper"), env, "rigid", max_speed_step=0.05)
    known = object()
    ev.states[(3e-4, 5e7)] = [(100.5, known)]
    line = [EnvelopePoint(w, 3e-4, 5e7) for w in (103.0, 90.0, 102.0, 91.0, 100.0)]
    other = EnvelopePoint(90.0, 5e-5, 5e7)
    chains = ev.chains([*line, other])
    by_head = {
        c[0][0].omega if c[0][0] != other else "other": [(p.omega, s, w0, ch) for p, s, w0, ch in c]
        for c in chains
    }
    assert by_head == {
        90.0: [(90.0, None, None, False), (91.0, None, None, True)],  # nothing known within 5 %: cold
        100.0: [(100.0, known, 100.5, False)],  # the known state (0.5 %) is nearer than 91 (9 %)
        102.0: [(102.0, known, 100.5, False), (103.0, None, None, True)],  # 100.5 nearer than 100; then 102
        "other": [(90.0, None, None, False)],  # another clearance: its own chain, cold
    }
    assert [len(c) for c in chains] == sorted((len(c) for c in chains), reverse=True)  # longest first


def test_models_without_a_final_state_start_cold() -> None:
    """The rigid simulator returns no final state: the warm evaluator's numbers are the cold evaluator's."""
    env = OperatingEnvelope(omega=(100.0, 104.0), clearance=(5e-5, 5e-5), stiffness=(1e8, 1e8))
    base = preset("paper").with_design(0.1605, -0.1177, -0.0542)
    crit = SteadyState(revolutions=6, max_revolutions=12)
    pts = [EnvelopePoint(100.0, 5e-5, 1e8), EnvelopePoint(102.0, 5e-5, 1e8)]
    cold = SimulatorEvaluator(base, env, "rigid", criterion=crit)(pts)
    warm_ev = WarmStartEvaluator(base, env, "rigid", criterion=crit)
    warm = warm_ev(pts)
    assert warm == cold and all(w.warm_from is None for w in warm) and not warm_ev.states
    assert [w.per_revolution for w in warm] == [c.per_revolution for c in cold]


def test_bad_warm_start_arguments_are_refused() -> None:
    env = OperatingEnvelope(omega=(100.0, 100.0), clearance=(5e-5, 5e-5), stiffness=(1e8, 1e8))
    sc = preset("paper")
    for bad in (3, 9, 2.5, True):
        with pytest.raises(ValueError, match=r"warm_revolutions = .* must be an integer in \[window \+ 1"):
            WarmStartEvaluator(sc, env, "rigid", warm_revolutions=bad)  # type: ignore[arg-type]
    for bad in (0.0, -0.1, 0.6, math.nan, "x"):
        with pytest.raises(ValueError, match=r"max_speed_step = .* must be a number in \(0, 0.5\]"):
            WarmStartEvaluator(sc, env, "rigid", max_speed_step=bad)  # type: ignore[arg-type]
    from clearance_env.design import CounterweightProblem

    with pytest.raises(ValueError, match="warm_start = 'yes' must be True or False"):
        verify_design(CounterweightProblem(sc), env, (0.1, 0.0, 0.0), warm_start="yes")  # type: ignore[arg-type]


@pytest.mark.slow
def test_a_dense_line_warm_started_agrees_with_cold_starts_for_fewer_revolutions() -> None:
    """The dense pass's line 300 um, 5e7 N/m of the paper design (33 speeds, 80-150 rad/s, one chain): every point
    within the steady-state tolerance of its cold start, the same loss counts, and fewer revolutions simulated
    (measured: 304 against 424; largest difference 0.0059)."""
    from clearance_env.robust.verify import dense_speeds

    study = load_study(ROOT / "examples" / "paper.toml")
    problem = study.problem()
    base = problem.scenario_for(problem._design(PAPER_DESIGN))
    args = (base, study.envelope, "flexible", study.simulation_options("flexible"))
    crit = SteadyState()
    pts = [
        EnvelopePoint(float(w), 3e-4, 5e7) for w in dense_speeds(study.envelope.omega, 0.020017531028348353)
    ]
    cold = SimulatorEvaluator(*args, crit)(pts)
    warm = WarmStartEvaluator(*args, crit)(pts)
    assert sum(w.warm_from is not None for w in warm) == len(pts) - 1
    for c, w in zip(cold, warm, strict=True):
        assert c.status == w.status == 0 and w.converged
        assert abs(w.min_force_ratio - c.min_force_ratio) <= crit.tolerance
        assert w.loss_events_per_rev == c.loss_events_per_rev
    assert sum(w.revolutions_simulated for w in warm) < 0.8 * sum(c.revolutions_simulated for c in cold)


def test_design_command_switches_warm_starts_on(tmp_path, monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    """``--warm-verification`` and ``[verification] warm_start = true`` reach the verification (cold by default);
    the coverage text says how the points started (a synthetic verification: no simulation)."""
    import clearance_env.robust.verify as verify
    from clearance_env.cli import main

    from .test_dense_verify import Dip, _verify

    synthetic = _verify(Dip())
    seen: list[bool] = []

    def fake_verify(problem, envelope, x, requirement, **kw):  # type: ignore[no-untyped-def]
        seen.append(kw["warm_start"])
        return synthetic

    monkeypatch.setattr(verify, "verify_design", fake_verify)
    cfg = tmp_path / "c.toml"
    cfg.write_text("[operating]\nomega = [80.0, 150.0]\n")
    base = ["design", "--config", str(cfg), "--verify-design", "0.1,0,0", "--quiet"]
    assert main(base) == 0 and main([*base, "--warm-verification"]) == 0
    cfg.write_text("[operating]\nomega = [80.0, 150.0]\n[verification]\nwarm_start = true\n")
    assert main(base) == 0
    assert seen == [False, True, True]
    assert "starts: every point centred (cold)" in capsys.readouterr().out
