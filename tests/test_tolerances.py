"""Default integrator tolerances against tight runs over the envelope (counts exact, forces within 0.5 %).

The reference of every comparison is a run of the same simulator at a much tighter tolerance computed
here. Where the motion is chaotic (two tight tolerances disagree about the loss count) single-run counts
cannot be compared; there the long-run mean of the losses per revolution is compared instead, within its
standard error. ``studies/tolerance_study.py`` runs the whole grid.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from clearance_env.contact import (
    contact_scales,
    cycle_mean_inertia,
    lankarani_nikravesh_normal_force,
    resolve_contact,
)
from clearance_env.flexible import FlexibleLinks, FlexibleOptions, simulate_flexible
from clearance_env.params import Scenario
from clearance_env.rigid import IntegratorOptions, simulate_rigid, subsystem_energy

FORCE_TOLERANCE = 0.005
RIGID_TIGHT = IntegratorOptions(rtol=1e-10, max_steps=50_000_000)
FLEXIBLE_TIGHT = FlexibleOptions(rtol=3e-7, max_steps=50_000_000)
STIFF = 207e9 * 1e4


def losses(stats) -> int:  # type: ignore[no-untyped-def]
    return round(stats.loss_events_per_rev * stats.revolutions)


def assert_converged(sc: Scenario, default, tight) -> None:  # type: ignore[no-untyped-def]
    """Loss count exact; min / max contact force and peak impact force within 0.5 % (near-zero forces
    against 1 % of the mean nominal bearing force, as in the tolerance study)."""
    m_eff = cycle_mean_inertia(sc)
    floor = 0.01 * contact_scales(sc, resolve_contact(sc.joint.contact, sc.clearance, m_eff), m_eff).force
    assert losses(default) == losses(tight)
    for name in ("min_contact_force", "max_contact_force", "peak_impact_force"):
        a, b = getattr(default, name), getattr(tight, name)
        assert abs(a - b) <= FORCE_TOLERANCE * max(abs(b), floor), (name, a, b)


def rigid_pair(sc: Scenario):  # type: ignore[no-untyped-def]
    return simulate_rigid(sc).statistics, simulate_rigid(sc, options=RIGID_TIGHT).statistics


# ----------------------------------------------------------------------------------------------------------
# the contact scales


@pytest.mark.parametrize("force", [3.0, 250.0, 4000.0])
def test_lankarani_nikravesh_scales_are_its_static_penetration_and_tangent_stiffness(
    paper: Scenario, force: float
) -> None:
    law = resolve_contact(paper.with_contact(law="ln", stiffness=1e11).joint.contact, 5e-5, 0.45)
    delta = law.static_penetration(force)
    assert lankarani_nikravesh_normal_force(delta, 0.0, law.stiffness, 1.5, 0.9, 1.0) == pytest.approx(force)
    h = 1e-6 * delta
    fd = (
        lankarani_nikravesh_normal_force(delta + h, 0.0, law.stiffness, 1.5, 0.9, 1.0)
        - lankarani_nikravesh_normal_force(delta - h, 0.0, law.stiffness, 1.5, 0.9, 1.0)
    ) / (2 * h)
    assert law.linearized_stiffness(force) == pytest.approx(fd, rel=1e-8)


def test_results_depend_on_stiffness_and_speed_only_through_k_over_omega_squared(paper: Scenario) -> None:
    """Time omega t and forces / omega^2 make eq. (4.1) with Kelvin-Voigt contact depend on k / omega^2
    only (the error control is scaled the same way, so the runs coincide step for step)."""
    a = simulate_rigid(paper)
    b = simulate_rigid(paper.with_omega(50.0).with_contact(stiffness=2.5e7))
    assert a.nsteps == b.nsteps and a.statistics.loss_events_per_rev == b.statistics.loss_events_per_rev > 0
    np.testing.assert_allclose(
        a.statistics.loss_crank_angles_deg, b.statistics.loss_crank_angles_deg, atol=1e-9
    )
    assert a.statistics.max_contact_force == pytest.approx(4.0 * b.statistics.max_contact_force, rel=1e-9)


# ----------------------------------------------------------------------------------------------------------
# the discrepancies reported at the previous defaults


def test_max_force_at_60_rad_s_and_large_clearance(paper: Scenario) -> None:
    """Previous defaults: 1344.6 N against 1301.7 N converged (3.3 %)."""
    sc = paper.with_omega(60.0).with_clearance(2e-4)
    default, tight = rigid_pair(sc)
    for name in ("max_contact_force", "peak_impact_force"):
        assert getattr(default, name) == pytest.approx(getattr(tight, name), rel=FORCE_TOLERANCE)


def test_lankarani_nikravesh_original_mechanism(paper: Scenario) -> None:
    """Previous defaults: 5.33 losses/rev against 5.0 converged."""
    sc = paper.with_contact(law="ln", stiffness=1e11)
    default, tight = rigid_pair(sc)
    assert_converged(sc, default, tight)
    assert losses(tight) == 15


def test_stiff_contact_with_large_clearance_keeps_contact(designs: dict[str, Scenario]) -> None:
    """k e / F ~ 1e6: an offset error against e (previous defaults) was an 11 % force error here."""
    sc = designs["margin-1.4"].with_clearance(5e-4).with_contact(stiffness=1e11, damping_ratio=0.3)
    default, tight = rigid_pair(sc)
    assert_converged(sc, default, tight)
    assert losses(tight) == 0 and tight.min_contact_force > 100.0


def test_undamped_stiff_contact_balances_energy_at_the_default_tolerance(paper: Scenario) -> None:
    """zeta = 0, k = 1e10: the journal rattles for good (elastic impacts, nothing dissipates) at every
    tolerance, a chaotic motion; what the default must get right is its energy balance."""
    sc = paper.with_contact(stiffness=1e10, damping=0.0)
    r = simulate_rigid(sc, revolutions=2.0, transient_revolutions=0.0)
    assert r.success and r.statistics.free_flight_fraction > 0.9
    energy = subsystem_energy(sc, r)
    assert np.abs(energy - energy[0] - r.extras["work_by_crank"]).max() < 1e-7 * np.abs(energy).max()


def _mean_and_standard_error(
    sc: Scenario, options: IntegratorOptions, revolutions: int
) -> tuple[float, float]:
    r = simulate_rigid(sc, revolutions=revolutions + 1.0, samples_per_revolution=8, options=options)
    period = 2 * np.pi / sc.omega
    rev = np.floor(r.event_times[r.event_kinds == -1] / period).astype(int) - 1
    counts = np.bincount(rev[rev >= 0], minlength=revolutions)[:revolutions]
    return float(counts.mean()), float(counts.std(ddof=1) / math.sqrt(revolutions))


def test_chaotic_rattle_has_reproducible_long_run_statistics(paper: Scenario) -> None:
    """Design (0.05, 0.03, 0.01) at 60 rad/s, a damped rattle (~25 losses/rev, per-revolution standard
    deviation ~14): the count over revolutions 2-4 depends on the tolerance (default 106 losses, 105 at
    rtol 1e-10 and 1e-11), and the 3-revolution mean (35/rev) is far from the long-run one; 30-revolution
    means agree within their standard errors (the per-revolution counts are uncorrelated, tau ~ 1)."""
    sc = paper.with_design(0.05, 0.03, 0.01).with_omega(60.0).with_clearance(2e-4)
    m1, s1 = _mean_and_standard_error(sc, IntegratorOptions(), 30)
    m2, s2 = _mean_and_standard_error(sc, RIGID_TIGHT, 30)
    assert m1 > 10 and m2 > 10
    assert abs(m1 - m2) < 3.0 * math.hypot(s1, s2)


def test_flexible_practically_rigid_links(paper: Scenario) -> None:
    """E x 1e4, previous defaults: max force 1.3 % below the converged flexible value."""
    links = FlexibleLinks(youngs_modulus=STIFF)
    default = simulate_flexible(paper, links=links).statistics
    tight = simulate_flexible(paper, links=links, options=FLEXIBLE_TIGHT).statistics
    assert_converged(paper, default, tight)


# ----------------------------------------------------------------------------------------------------------
# envelope corners (slow)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("design", "omega", "clearance", "law", "stiffness", "zeta", "restitution"),
    [
        ("margin-1.4", 30.0, 5e-4, "kv", 1e11, 0.3, 0.9),  # previous defaults: ~370 spurious losses/rev
        ("original", 30.0, 5e-4, "kv", 1e11, 0.3, 0.9),  # previous defaults: ~2900 spurious losses/rev
        ("original", 300.0, 1e-5, "kv", 1e11, 0.3, 0.9),
        ("margin-1.0", 30.0, 1e-5, "kv", 1e7, 0.1, 0.9),
        ("margin-1.0", 300.0, 5e-4, "kv-eq32", 1e9, 0.3, 0.9),
        ("margin-1.0", 30.0, 1e-5, "ln", 1e15, 0.1, 0.7),
        ("margin-1.0", 300.0, 5e-4, "ln", 1e15, 0.1, 0.9),
    ],
)
def test_rigid_envelope_corner(
    designs: dict[str, Scenario],
    design: str,
    omega: float,
    clearance: float,
    law: str,
    stiffness: float,
    zeta: float,
    restitution: float,
) -> None:
    sc = designs[design].with_omega(omega).with_clearance(clearance)
    if law == "ln":
        sc = sc.with_contact(law=law, stiffness=stiffness, restitution=restitution)
    else:
        sc = sc.with_contact(law=law, stiffness=stiffness, damping_ratio=zeta)
    default, tight = rigid_pair(sc)
    assert_converged(sc, default, tight)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("design", "omega", "clearance", "youngs_modulus"),
    [
        ("original", 300.0, 5e-4, 207e9),
        ("margin-1.0", 30.0, 1e-5, STIFF),
        ("margin-1.0", 100.0, 5e-4, STIFF),  # previous defaults: 15 losses missed, 60 % force error
    ],
)
def test_flexible_envelope_corner(
    designs: dict[str, Scenario], design: str, omega: float, clearance: float, youngs_modulus: float
) -> None:
    sc = designs[design].with_omega(omega).with_clearance(clearance)
    links = FlexibleLinks(youngs_modulus=youngs_modulus)
    default = simulate_flexible(sc, links=links).statistics
    tight = simulate_flexible(sc, links=links, options=FLEXIBLE_TIGHT).statistics
    assert_converged(sc, default, tight)
