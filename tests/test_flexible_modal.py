"""The Craig-Bampton reduced flexible model (FlexibleLinks.modes) against the full FE model, the row-wise reactions
against the assembled matrices, and resumed / warm-started runs (FlexibleState) against continuous ones."""

from __future__ import annotations

import numpy as np
import pytest

from clearance_env.flexible import (
    FlexibleLinks,
    FlexibleState,
    _assemble,
    _link_reaction,
    _reaction,
    build_flexible_model,
    kernel_model,
    simulate_flexible,
    simulate_flexible_sweep,
)
from clearance_env.params import Scenario, preset


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return preset("paper")


@pytest.fixture(scope="module")
def full_run(paper: Scenario):  # type: ignore[no-untyped-def]
    return simulate_flexible(paper)


def _rel(a: float, b: float) -> float:
    return abs(a / b - 1.0)


def test_every_mode_is_the_full_model(paper: Scenario, full_run) -> None:  # type: ignore[no-untyped-def]
    """modes >= the interior DOF count: the basis is square, the model the full one; only the error control's
    view of the coordinates differs, so the numbers agree to the integrator's tolerance."""
    red = simulate_flexible(paper, links=FlexibleLinks(modes=64))
    assert red.extras["model"].n_dofs == full_run.extras["model"].n_dofs
    a, b = red.statistics, full_run.statistics
    assert _rel(a.min_contact_force, b.min_contact_force) < 1e-4
    assert _rel(a.max_contact_force, b.max_contact_force) < 1e-4
    scale = np.abs(full_run.driving_torque).max()
    assert np.abs(red.driving_torque - full_run.driving_torque).max() < 1e-3 * scale


def test_three_modes_follow_the_full_model(paper: Scenario, full_run) -> None:  # type: ignore[no-untyped-def]
    """Three fixed-interface modes per link plus the static modes of the joint and d'Alembert loads: contact force
    trace and midspan deflection of the full model. Measured: min/max force 9e-6 / 1e-7, force trace RMS 1e-4 of the
    mean force, deflection 1.2e-4 of its largest value; the bounds are about 10x that."""
    red = simulate_flexible(paper, links=FlexibleLinks(modes=3))
    assert red.extras["model"].n_dofs < full_run.extras["model"].n_dofs
    a, b = red.statistics, full_run.statistics
    assert _rel(a.min_contact_force, b.min_contact_force) < 2e-4
    assert _rel(a.max_contact_force, b.max_contact_force) < 2e-4
    assert a.losses_per_revolution == b.losses_per_revolution
    mean = b.reference_force
    assert np.sqrt(np.mean((red.normal_force - full_run.normal_force) ** 2)) < 1e-3 * mean
    d_full, d_red = full_run.extras["midspan_deflection"], red.extras["midspan_deflection"]
    assert np.abs(d_red - d_full).max() < 2e-3 * np.abs(d_full).max()


def test_row_reactions_equal_the_assembled_matrices(paper: Scenario) -> None:
    """The output reactions are computed row-wise (``_link_reaction``); they equal the rows of the assembled
    eq. (29) matrices (``_reaction`` after ``_assemble``), full and reduced, clearance and ideal pin."""
    rng = np.random.default_rng(3)
    for links in (FlexibleLinks(), FlexibleLinks(modes=2), FlexibleLinks(clearance=False)):
        model = build_flexible_model(paper, links)
        km = kernel_model(paper, model)
        n = model.n_dofs
        nc, npl = km.crank.mass.shape[0], km.coupler.mass.shape[0]
        nmax = max(nc, npl)
        wk = np.zeros((12, nmax, nmax))
        mats = (np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n)), np.zeros(n))
        t = 0.0123
        _assemble(t, km, wk, *mats)
        from clearance_env.flexible import _geometric_coefficients

        th, phi, phid, phidd, aax, aay, _abx, pw_crank, pw_coupler = _geometric_coefficients(t, km)
        U, V, A = rng.normal(size=n) * 1e-5, rng.normal(size=n) * 1e-3, rng.normal(size=n)
        u, v, w = np.zeros(nmax), np.zeros(nmax), np.zeros(nmax)
        got = _link_reaction(
            km.crank, pw_crank, km.crank_pairs, th, km.kinematics[1], 0.0, 0.0, 0.0, km.beta, km.crank_map,
            km.torque_row, U, V, A, u[:nc], v[:nc], w[:nc],
        )  # fmt: skip
        ref = _reaction(0, nc, km.crank_map, km.torque_row, U, V, A, wk)
        assert got == pytest.approx(ref, rel=1e-11, abs=1e-11 * abs(ref))
        for row in (km.guide_row, 0, 1):
            got = _link_reaction(
                km.coupler, pw_coupler, km.coupler_pairs, phi, phid, phidd, aax, aay, km.beta, km.coupler_map,
                row, U, V, A, u[:npl], v[:npl], w[:npl],
            )  # fmt: skip
            ref = _reaction(6, npl, km.coupler_map, row, U, V, A, wk)
            assert got == pytest.approx(ref, rel=1e-10, abs=1e-10 * abs(ref))


def test_resumed_run_continues_the_trace(paper: Scenario) -> None:
    """Two revolutions, then two more from the final state: the contact force of the second part is the continuous
    four-revolution run's (the integrator restarts with consistent accelerations; differences at its tolerance)."""
    links = FlexibleLinks(modes=2)
    cont = simulate_flexible(paper, links=links, revolutions=4.0, transient_revolutions=1.0)
    first = simulate_flexible(paper, links=links, revolutions=2.0, transient_revolutions=1.0)
    state = first.extras["final_state"]
    assert state.in_contact and state.crank_angle == pytest.approx(4.0 * np.pi)
    second = simulate_flexible(
        paper, links=links, revolutions=2.0, transient_revolutions=0.0, initial_state=state
    )
    k = second.t.size
    # the resumed run starts at crank angle 4 pi = 0 (mod 2 pi): its samples are the continuous run's last k
    np.testing.assert_allclose(np.mod(second.crank_angle[1:], 2 * np.pi), np.mod(cont.crank_angle[-k + 1 :], 2 * np.pi),
                               atol=1e-9)  # fmt: skip
    diff = np.abs(second.normal_force - cont.normal_force[-k:]).max()
    assert diff < 1e-3 * cont.statistics.reference_force


def test_warm_start_equals_a_long_cold_start(paper: Scenario) -> None:
    """A point warm-started from the neighbouring speed (0.5 transient revolutions) has the steady statistics of a
    cold start with many transient revolutions (the journal's slow drift along the clearance circle has decayed),
    while a cold start with the default single transient revolution is further off."""
    links = FlexibleLinks(modes=3)
    warm = simulate_flexible_sweep(paper, [98.0, 100.0], links=links)[1]
    assert warm.extras["warm_start"]
    cold_long = simulate_flexible(paper, links=links, revolutions=13.0, transient_revolutions=10.0)
    a, b = warm.statistics, cold_long.statistics
    assert _rel(a.min_contact_force, b.min_contact_force) < WARM_TOL
    assert _rel(a.max_contact_force, b.max_contact_force) < WARM_TOL
    assert a.losses_per_revolution == b.losses_per_revolution
    short = simulate_flexible(paper, links=links).statistics  # 1 transient revolution
    assert _rel(short.min_contact_force, b.min_contact_force) > 2.0 * _rel(
        a.min_contact_force, b.min_contact_force
    )


WARM_TOL = 5e-3
"""Measured: 0.12 % (min) and 0.23 % (max) off the 10-revolution cold start; 1 transient revolution: 1.3 %."""


def test_bad_reduction_and_state_arguments(paper: Scenario, full_run) -> None:  # type: ignore[no-untyped-def]
    for bad in (-1, 2.5, True, "3"):
        with pytest.raises(ValueError, match="modes"):
            FlexibleLinks(modes=bad)  # type: ignore[arg-type]
    state = full_run.extras["final_state"]
    with pytest.raises(ValueError, match="DOFs"):
        simulate_flexible(paper, links=FlexibleLinks(modes=1), initial_state=state)
    with pytest.raises(ValueError, match="initial_state"):
        simulate_flexible(paper, initial_state="warm")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="omega"):
        state.at_speed(-3.0)
    with pytest.raises(ValueError, match="finite"):
        FlexibleState(0.0, 100.0, np.array([np.nan]), np.zeros(1))
    with pytest.raises(ValueError, match="warm_transient_revolutions"):
        simulate_flexible_sweep(paper, [100.0], warm_transient_revolutions=2.0)
    with pytest.raises(ValueError, match="omegas"):
        simulate_flexible_sweep(paper, [])


def test_kernel_resumes_in_chunks(paper: Scenario) -> None:
    """The compiled kernel run in two chunks (the end state, the accumulator and the event log carried over) gives
    the statistics of one call: the interface a chunked, interruptible run relies on."""
    from clearance_env.contact import cycle_mean_inertia, resolve_contact
    from clearance_env.flexible import (
        FlexRunSettings,
        GeneralizedAlpha,
        KernelState,
        _integrate_flexible,
        _joint_error_scale,
    )
    from clearance_env.nominal import mean_bearing_force
    from clearance_env.simulation.grid import run_grid
    from clearance_env.simulation.statistics import ContactStatistics, new_accumulator

    model = build_flexible_model(paper, FlexibleLinks(modes=2))
    km = kernel_model(paper, model)
    m_eff = cycle_mean_inertia(paper)
    contact = resolve_contact(paper.joint.contact, paper.clearance, m_eff, paper.joint.pin_radius)
    f_ref = mean_bearing_force(paper)
    grid = run_grid(paper.omega, 3.0, 1.0, 360, 1000)
    run = FlexRunSettings(
        t1=grid.t_end,
        t_start=grid.t_start,
        h0=1e-6 * grid.period,
        rtol=3e-5,
        joint_scale=_joint_error_scale(paper, contact, m_eff, f_ref),
        max_step=grid.period / 2000.0,
        max_steps=5_000_000,
        scheme=GeneralizedAlpha.from_spectral_radius(0.8),
    )
    n = model.n_dofs
    rest = KernelState(0.0, np.zeros(n), np.zeros(n), False, 0.0, 0.0)

    def stats(acc, log_t, log_kind):  # type: ignore[no-untyped-def]
        return ContactStatistics.from_log(acc, log_t, log_kind, paper.omega, grid.t_start, grid.t_end, f_ref)

    log_t, log_kind = grid.log_t.copy(), grid.log_kind.copy()
    one = _integrate_flexible(km, contact.params, run, grid.t_out, log_t, log_kind, rest, new_accumulator())
    s_one = stats(one[9], log_t, log_kind)
    log_t, log_kind = grid.log_t.copy(), grid.log_kind.copy()
    acc = new_accumulator()
    t_mid = 2.0 * grid.period
    first = grid.t_out[grid.t_out <= t_mid]
    a = _integrate_flexible(km, contact.params, run._replace(t1=t_mid), first, log_t, log_kind, rest, acc)
    assert a[0] == 0 and a[1] == pytest.approx(t_mid)
    end = a[11]
    assert end.step > 0.0 and end.in_contact
    b = _integrate_flexible(
        km, contact.params, run, grid.t_out[grid.t_out > t_mid], log_t, log_kind, end, acc
    )
    assert b[0] == 0
    s_two = stats(acc, log_t, log_kind)
    assert _rel(s_two.min_contact_force, s_one.min_contact_force) < 1e-3
    assert _rel(s_two.max_contact_force, s_one.max_contact_force) < 1e-3
    assert s_two.losses_per_revolution == s_one.losses_per_revolution
    assert one[10] == a[10] + b[10]  # every output sample once
