"""Long runs in chunks: bit-identical to an uncut run; step budget and output size that hold over the stated
range of revolutions (clearance_env.simulation.chunked, clearance_env.simulation.grid)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from clearance_env import flexible, rigid
from clearance_env.cli import main
from clearance_env.cli.simulate import samples_per_revolution
from clearance_env.contact import contact_scales, cycle_mean_inertia, resolve_contact
from clearance_env.flexible import FlexibleOptions, simulate_flexible
from clearance_env.haines.flypast_simulation import quasi_static_state
from clearance_env.nominal import mean_bearing_force
from clearance_env.rigid import IntegratorOptions, simulate_rigid, simulate_rigid_window
from clearance_env.simulation.grid import MAX_REVOLUTIONS, steps_per_revolution


def _fixed_chunks(steps: int):  # type: ignore[no-untyped-def]
    """A driver for advance_in_chunks that cuts the run every ``steps`` accepted steps."""

    def drive(advance, t0, t1, period, *, first_chunk_steps, progress=False, desc=""):  # type: ignore[no-untyped-def]
        done = 0
        while True:
            t, done, status = advance(done + steps)
            if status != 0 or t >= t1:
                return

    return drive


def _same_result(a, b) -> None:  # type: ignore[no-untyped-def]
    assert (a.status, a.nfev, a.nsteps, a.nrejected) == (b.status, b.nfev, b.nsteps, b.nrejected)
    assert a.statistics == b.statistics
    for name in ("t", "normal_force", "contact_force", "journal_offset", "driving_torque", "slider_force"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    np.testing.assert_array_equal(a.in_contact, b.in_contact)
    np.testing.assert_array_equal(a.event_times, b.event_times)
    np.testing.assert_array_equal(a.event_kinds, b.event_kinds)


@pytest.mark.parametrize("steps", [1, 37, 1000])
def test_rigid_run_in_chunks_is_bit_identical(paper, monkeypatch: pytest.MonkeyPatch, steps: int) -> None:
    monkeypatch.setattr(rigid, "advance_in_chunks", _fixed_chunks(10**12))  # one uncut call
    whole = simulate_rigid(paper, revolutions=3)
    monkeypatch.setattr(rigid, "advance_in_chunks", _fixed_chunks(steps))
    cut = simulate_rigid(paper, revolutions=3)
    assert whole.statistics.losses_per_revolution == (5, 5)  # losses and impacts: switches cut by chunks
    assert whole.nsteps > 1000 and whole.event_times.size > 10
    _same_result(whole, cut)


def test_rigid_window_in_chunks_is_bit_identical(paper, monkeypatch: pytest.MonkeyPatch) -> None:
    period = 2.0 * np.pi / paper.omega
    state = quasi_static_state(paper, 0.0)
    monkeypatch.setattr(rigid, "advance_in_chunks", _fixed_chunks(10**12))
    whole = simulate_rigid_window(paper, 0.0, 1.5 * period, state)
    monkeypatch.setattr(rigid, "advance_in_chunks", _fixed_chunks(53))
    _same_result(whole, simulate_rigid_window(paper, 0.0, 1.5 * period, state))


def test_flexible_run_in_chunks_is_bit_identical(paper, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(flexible, "advance_in_chunks", _fixed_chunks(10**12))
    whole = simulate_flexible(paper, revolutions=2)
    monkeypatch.setattr(flexible, "advance_in_chunks", _fixed_chunks(41))
    cut = simulate_flexible(paper, revolutions=2)
    assert whole.event_times.size >= 2  # the centred start's first impact and rebound at least
    _same_result(whole, cut)
    np.testing.assert_array_equal(whole.extras["dofs"], cut.extras["dofs"])


def test_the_step_budget_holds_the_reference_over_the_stated_revolutions(paper) -> None:
    """The default budget of a MAX_REVOLUTIONS run exceeds, 10 times over, what the reference run needs per
    revolution (measured here) times MAX_REVOLUTIONS; a 5e6 budget (the old fixed default) did not."""
    res = simulate_rigid(paper, revolutions=6)
    assert res.success
    need = res.nsteps / 6.0 * MAX_REVOLUTIONS
    assert need > 5e6  # the old fixed budget ran out at ~1700 revolutions ("max_steps exhausted")
    m_eff = cycle_mean_inertia(paper)
    contact = resolve_contact(paper.joint.contact, paper.clearance, m_eff, paper.joint.pin_radius)
    w_c = contact_scales(paper, contact, m_eff, mean_bearing_force(paper)).frequency
    assert IntegratorOptions().step_budget(MAX_REVOLUTIONS, w_c, paper.omega) >= 10 * need
    assert FlexibleOptions().step_budget(MAX_REVOLUTIONS, w_c, paper.omega) >= 10 * need
    assert IntegratorOptions(max_steps=123).step_budget(MAX_REVOLUTIONS, w_c, paper.omega) == 123
    assert (
        IntegratorOptions().event_capacity(MAX_REVOLUTIONS) >= 10 * res.event_times.size / 6 * MAX_REVOLUTIONS
    )


def test_the_step_budget_follows_the_contact_at_slow_cranks(paper) -> None:
    """Steps per revolution grow like 1/omega once the contact's oscillation, not the crank, sets the step:
    measured at 3 rad/s, the per-revolution budget holds the run 10 times over."""
    slow = paper.with_omega(3.0)
    res = simulate_rigid(slow, revolutions=2)
    assert res.success
    m_eff = cycle_mean_inertia(slow)
    contact = resolve_contact(slow.joint.contact, slow.clearance, m_eff, slow.joint.pin_radius)
    w_c = contact_scales(slow, contact, m_eff, mean_bearing_force(slow)).frequency
    per_rev = steps_per_revolution(w_c, slow.omega)
    assert res.nsteps / 2.0 > 20_000  # far above the 3300 per revolution at 100 rad/s
    assert per_rev >= 10 * res.nsteps / 2.0  # the kernel takes ~2.6 steps per radian of contact oscillation


def test_default_samples_keep_long_runs_within_the_output_limit() -> None:
    assert samples_per_revolution(4.0, None) == 3600
    assert samples_per_revolution(MAX_REVOLUTIONS, None) * MAX_REVOLUTIONS <= 1e6
    assert samples_per_revolution(MAX_REVOLUTIONS, 2000) == 2000


def test_simulate_names_the_samples_option(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "--revolutions", "10000", "--samples-per-revolution", "3600"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "--samples-per-revolution" in err and "lower" in err
    assert main(["simulate", "--samples-per-revolution", "4"]) == 2
    assert "--samples-per-revolution = 4 must lie in [8, 100000]" in capsys.readouterr().err


@pytest.mark.slow
def test_simulate_3000_revolutions_succeeds(capsys: pytest.CaptureFixture[str]) -> None:
    """The run that exhausted the fixed 5e6-step budget (about 1 minute on an idle core)."""
    assert main(["simulate", "--revolutions", "3000", "--json", "--quiet", "--no-convergence-check"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["success"] and data["nsteps"] > 5_000_000
    assert data["loss_events_per_rev"] > 0
