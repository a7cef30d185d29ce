"""Rigid clearance simulation of the four-bar (clearance at A, kind 2): energy balance, the zero-clearance limit."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from clearance_env import preset
from clearance_env.mechanism.four_bar import four_bar_closed, four_bar_nominal, four_bar_terms
from clearance_env.params import Counterweight, FourBar, Scenario
from clearance_env.rigid import IntegratorOptions, simulate_rigid, subsystem_energy


@pytest.fixture(scope="module")
def four_bar() -> Scenario:
    """The four-bar of examples/four_bar.toml at 100 rad/s, 50 um at A, Kelvin-Voigt 1e8 N/m, zeta 0.1."""
    return replace(preset("paper"), mechanism=FourBar(), counterweight=Counterweight(0.0, 0.0, 0.0))


def test_energy_balance_without_damping(four_bar: Scenario) -> None:
    """c = 0: the change of the coupler + rocker kinetic energy plus the contact energy equals the crank's work
    through the pin (the motor's work), through impacts and losses."""
    sc = four_bar.with_contact(damping=0.0)
    r = simulate_rigid(sc, revolutions=2.0, transient_revolutions=0.0, options=IntegratorOptions(rtol=1e-9))
    assert r.success and r.mechanism == "four-bar" and r.joint == "A"
    assert r.statistics.loss_events_per_rev > 0
    energy = subsystem_energy(sc, r)
    work = r.extras["work_by_crank"]
    assert np.abs(energy - energy[0] - work).max() < 1e-7 * np.abs(energy).max()


def test_work_is_the_motor_torque_times_the_crank_angle(four_bar: Scenario) -> None:
    """The quadrature W equals the integral of tau omega, tau the driving torque from the sampled forces."""
    r = simulate_rigid(four_bar, revolutions=2.0, transient_revolutions=0.0, samples_per_revolution=20_000)
    w = cumulative_trapezoid(r.driving_torque * four_bar.omega, r.t, initial=0.0)
    scale = np.abs(r.extras["work_by_crank"]).max()
    assert np.abs(w - r.extras["work_by_crank"]).max() < 1e-3 * scale


def test_energy_balance_with_friction_work(four_bar: Scenario) -> None:
    """Friction on, normal damping off: d(T + V)/dt = W' + F_t v_t, with the sliding velocity
    v_t = x' . t + r_p (phi' - omega) and phi' = g . q' computed here from four_bar_terms' g (the rate the kernel
    uses for the friction moment's generalized force)."""
    sc = four_bar.with_contact(damping=0.0, friction=0.1, friction_velocity=1e-3).with_pin_radius(0.01)
    r = simulate_rigid(
        sc,
        revolutions=1.5,
        transient_revolutions=0.0,
        samples_per_revolution=100_000,
        options=IntegratorOptions(rtol=1e-9),
    )
    assert r.success
    mech, om, r_p = sc.mechanism, sc.omega, sc.joint.pin_radius
    x, xd, th = r.journal_offset, r.extras["journal_offset_rate"], r.crank_angle
    q = mech.crank_length * np.stack([np.cos(th), np.sin(th)], -1) + x
    qd = om * mech.crank_length * np.stack([-np.sin(th), np.cos(th)], -1) + xd
    *_, gx, gy = four_bar_terms(
        q[:, 0], q[:, 1], qd[:, 0], qd[:, 1], *four_bar_closed(mech, sc.counterweights)[1:]
    )
    d = np.hypot(x[:, 0], x[:, 1])
    n = x / np.where(d > 0.0, d, 1.0)[:, None]
    v_t = -n[:, 1] * xd[:, 0] + n[:, 0] * xd[:, 1] + r_p * (gx * qd[:, 0] + gy * qd[:, 1] - om)
    friction_work = cumulative_trapezoid(r.extras["tangential_force"] * v_t, r.t, initial=0.0)
    energy = subsystem_energy(sc, r)
    assert np.abs(friction_work).max() > 1e-3 * np.abs(energy).max()  # friction does work worth checking
    err = energy - energy[0] - r.extras["work_by_crank"] - friction_work
    assert np.abs(err).max() < 1e-5 * np.abs(energy).max()


def test_small_clearance_stiff_contact_gives_the_nominal_reaction(four_bar: Scenario) -> None:
    """e -> 0, k large: the journal stays in contact and the pin force approaches the nominal reaction at A, the
    driving torque the nominal torque (independent closed-form Newton-Euler analysis)."""
    sc = four_bar.with_clearance(1e-7).with_contact(stiffness=1e10)
    r = simulate_rigid(sc, revolutions=3.0)
    assert r.success and r.statistics.loss_events_per_rev == 0.0
    steady = r.t >= r.t[-1] - 2 * (2 * np.pi / sc.omega)
    na = four_bar_nominal(sc.mechanism, sc.counterweights, sc.omega, r.crank_angle[steady])
    nominal = na.joint_forces["A"]
    err = np.abs(r.contact_force[steady] - nominal).max() / np.linalg.norm(nominal, axis=1).max()
    assert err < 0.01
    torque_err = np.abs(r.driving_torque[steady] - na.driving_torque).max()
    assert torque_err < 0.01 * np.abs(na.driving_torque).max()
    assert r.slider_force is None  # no slider in a four-bar


def test_converged_under_tolerance(four_bar: Scenario) -> None:
    base = simulate_rigid(four_bar).statistics
    tight = simulate_rigid(four_bar, options=IntegratorOptions(rtol=5e-8)).statistics
    assert base.contact_lost and tight.loss_events_per_rev == base.loss_events_per_rev
    assert tight.max_contact_force == pytest.approx(base.max_contact_force, rel=1e-4)
    assert tight.free_flight_fraction == pytest.approx(base.free_flight_fraction, abs=1e-5)
    np.testing.assert_allclose(tight.loss_crank_angles_deg, base.loss_crank_angles_deg, atol=1e-3)
