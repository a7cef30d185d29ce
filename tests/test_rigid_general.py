"""Rigid clearance simulation on the general kernel (kind 0): clearance at any revolute joint.

The general path solves the dependent coordinates by Newton with the clearance offset given exactly
(``P_second - P_first = x``), so the integrated state stays the offset at the clearance scale. Checked here: it
reproduces the closed forms (kinds 1 and 2) at A; the energy balance (motor work = change of kinetic + contact
energy without damping) at the other joints; and the zero-clearance limit, where the pin force approaches the
nominal reaction of the same joint (an independent computation: the Lagrange multipliers of the nominal analysis).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from clearance_env import preset
from clearance_env.mechanism.analysis import nominal_solution
from clearance_env.params import ClearanceJoint, Counterweight, FourBar, Scenario
from clearance_env.rigid import IntegratorOptions, simulate_rigid, subsystem_energy


def _at(sc: Scenario, joint: str) -> Scenario:
    return replace(sc, joint=replace(sc.joint, name=joint))


@pytest.fixture(scope="module")
def four_bar() -> Scenario:
    """The four-bar of examples/four_bar.toml at 100 rad/s, 50 um, Kelvin-Voigt 1e8 N/m, zeta 0.1."""
    return replace(preset("paper"), mechanism=FourBar(), counterweight=Counterweight(0.0, 0.0, 0.0))


@pytest.mark.parametrize("mechanism", ["four-bar", "slider-crank"])
def test_general_kernel_reproduces_the_closed_form_at_a(four_bar: Scenario, mechanism: str) -> None:
    """The same run on kind 0 and on the closed form (kind 2 / kind 1): statistics within 1e-6 relative (the
    terms agree to round-off, so the step sequences are the same; measured ~1e-12)."""
    sc = four_bar if mechanism == "four-bar" else preset("paper")
    closed = simulate_rigid(sc)
    general = simulate_rigid(sc, closed_form=False)
    assert closed.success and general.success and closed.statistics.contact_lost
    a, b = closed.statistics, general.statistics
    assert a.loss_events_per_rev == b.loss_events_per_rev and a.impacts_per_rev == b.impacts_per_rev
    assert b.max_contact_force == pytest.approx(a.max_contact_force, rel=1e-6)
    assert b.free_flight_fraction == pytest.approx(a.free_flight_fraction, rel=1e-6)
    np.testing.assert_allclose(b.loss_crank_angles_deg, a.loss_crank_angles_deg, rtol=1e-6)
    scale = np.abs(closed.contact_force).max()
    assert np.abs(general.contact_force - closed.contact_force).max() < 1e-6 * scale
    torque_scale = np.abs(closed.driving_torque).max()
    assert np.abs(general.driving_torque - closed.driving_torque).max() < 1e-6 * torque_scale


def _energy_error(sc: Scenario, revolutions: float = 1.5) -> tuple[float, float]:
    sc = sc.with_contact(damping=0.0)
    r = simulate_rigid(
        sc, revolutions=revolutions, transient_revolutions=0.0, options=IntegratorOptions(rtol=1e-9)
    )
    assert r.success, r.message
    energy = subsystem_energy(sc, r)  # total kinetic energy of the moving bodies + contact energy
    work = r.extras["work_by_crank"]  # the motor's work (kind 0: omega tau from the multipliers)
    return float(np.abs(energy - energy[0] - work).max() / np.abs(energy).max()), r.statistics.impacts_per_rev


@pytest.mark.parametrize(
    ("mechanism", "joint"),
    [
        ("four-bar", "B"),
        ("slider-crank", "O2"),
        pytest.param("four-bar", "O4", marks=pytest.mark.slow),
        pytest.param("slider-crank", "B", marks=pytest.mark.slow),
        pytest.param("four-bar", "O2", marks=pytest.mark.slow),
    ],
)
def test_energy_balance_at_any_joint(four_bar: Scenario, mechanism: str, joint: str) -> None:
    base = four_bar if mechanism == "four-bar" else preset("paper")
    err, impacts = _energy_error(_at(base, joint))
    assert impacts > 0  # the balance holds through impacts
    assert err < 1e-7


@pytest.mark.parametrize(
    ("mechanism", "joint"),
    [("slider-crank", "O2"), pytest.param("slider-crank", "B", marks=pytest.mark.slow), ("four-bar", "A")],
)
def test_small_clearance_stiff_contact_gives_the_nominal_reaction(
    four_bar: Scenario, mechanism: str, joint: str
) -> None:
    """e -> 0, k large, on the general kernel: the pin force at the joint approaches its nominal reaction (on the
    second body from the first), the motor torque the nominal torque.

    Not at the four-bar's B and O4: their nominal reactions pass within 1.4 % and 4.5 % of their maxima near
    theta = 350 deg while turning by ~180 deg, so the journal crosses the clearance there (B loses contact even at
    e = 0.1 um, k = 1e10 N/m) and rings for a quarter revolution afterwards, the force 10-18 % off the nominal one,
    as much at k = 1e11 N/m: the limit is not uniform where the load reverses (the energy balance holds there)."""
    base = four_bar if mechanism == "four-bar" else preset("paper")
    sc = _at(base, joint).with_clearance(1e-7).with_contact(stiffness=1e10)
    r = simulate_rigid(sc, revolutions=2.0, closed_form=False)
    assert r.success and r.statistics.loss_events_per_rev == 0.0
    assert r.mechanism == mechanism and r.joint == joint
    steady = r.steady
    na = nominal_solution(sc.mechanism, sc.omega, r.crank_angle[steady], sc.counterweights)
    nominal = na.joint_forces[joint]
    err = np.abs(r.contact_force[steady] - nominal).max() / np.linalg.norm(nominal, axis=1).max()
    assert err < 0.01
    torque_err = np.abs(r.driving_torque[steady] - na.driving_torque).max()
    assert torque_err < 0.01 * np.abs(na.driving_torque).max()


def test_an_unknown_joint_is_refused_in_one_line(four_bar: Scenario) -> None:
    with pytest.raises(ValueError, match="'C'") as info:
        simulate_rigid(replace(four_bar, joint=ClearanceJoint(clearance=5e-5, name="C")))
    assert "\n" not in str(info.value)


@pytest.mark.slow
def test_offsets_keep_the_clearance_scale_error_control_at_k_1e11() -> None:
    """At k = 1e11 N/m the offset tolerance is about 10 ulp of a link coordinate; the general kernel integrates the
    offset itself (Newton solves the links with the offset given exactly), so it follows the closed form through
    twelve losses a revolution: same counts, forces and loss angles to 1e-6."""
    sc = preset("paper").with_contact(stiffness=1e11)
    closed = simulate_rigid(sc, revolutions=2.0)
    general = simulate_rigid(sc, revolutions=2.0, closed_form=False)
    assert closed.success and general.success, general.message
    a, b = closed.statistics, general.statistics
    assert a.loss_events_per_rev == b.loss_events_per_rev > 10
    assert b.max_contact_force == pytest.approx(a.max_contact_force, rel=1e-6)
    assert b.free_flight_fraction == pytest.approx(a.free_flight_fraction, rel=1e-5)
    np.testing.assert_allclose(b.loss_crank_angles_deg, a.loss_crank_angles_deg, atol=1e-4)


def test_a_batch_of_mixed_kinds_equals_its_single_runs(four_bar: Scenario) -> None:
    """simulate_rigid_batch packs mechanisms of every kind (and the general kind's work arrays) into one compiled
    call: each run's statistics equal those of the same run alone, bit for bit."""
    from clearance_env.rigid import simulate_rigid_batch

    scs = [_at(four_bar, "B"), preset("paper"), four_bar, _at(preset("paper"), "O2")]
    batch = simulate_rigid_batch(scs, revolutions=2.0, threads=1)
    for sc, b in zip(scs, batch, strict=True):
        (single,) = simulate_rigid_batch([sc], revolutions=2.0)
        assert b.success and b.statistics == single.statistics and b.nsteps == single.nsteps
    one = simulate_rigid(_at(four_bar, "B"), revolutions=2.0).statistics
    assert batch[0].statistics == one
