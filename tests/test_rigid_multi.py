"""The equations of motion with clearance at several joints (:mod:`clearance_env.rigid_multi`).

The power balance ``dT/dt = omega tau + sum_i (F_i . x_i' + r_i F_t,i slip_i)`` with ``T`` the kinetic energy of
the assembled velocities at states advanced by the right-hand side's own accelerations (finite differences in
time), for two and three clearance joints in contact with friction; in free flight ``M_x x'' = -h_x``.
"""

from __future__ import annotations

import numpy as np
import pytest

from clearance_env.contact import KELVIN_VOIGT, ContactParams
from clearance_env.mechanism.compiled import compile_mechanism
from clearance_env.mechanism.general import joint_terms_multi, new_workspace
from clearance_env.params import SliderCrank
from clearance_env.rigid_multi import multi_scratch, rhs_multi, state_size

from .mechanism.test_general_linkages import CASES

OMEGA = 100.0


def _law(e: float, k: float, mu: float) -> ContactParams:
    return ContactParams(KELVIN_VOIGT, k, 50.0, 0.0, 1.5, e, mu, 1e-3, 0.01)


@pytest.mark.parametrize(
    ("mechanism", "cws", "joints"),
    [
        (SliderCrank(), (), ("A", "B")),
        (*CASES["four-bar counterweights"], ("A", "B", "O4")),
    ],
)
def test_power_balance_in_contact_with_friction(mechanism, cws, joints) -> None:  # type: ignore[no-untyped-def]
    cm = compile_mechanism(mechanism, cws, joints)
    k = len(joints)
    m = 2 * k
    n = 3 * cm.body_mass.size
    mdiag = np.repeat(cm.body_mass, 3)
    mdiag[2::3] = cm.body_inertia
    cps = tuple(_law(5e-5 * (1 + i), 1e8 / (1 + i), 0.1) for i in range(k))
    active = np.ones(k, dtype=np.bool_)
    v_imp = np.full(k, -0.05)
    ws = new_workspace(cm, OMEGA, 0.0)
    scratch = multi_scratch(k)
    forces = np.zeros((k, 4))
    rng = np.random.default_rng(5)
    for t in (0.006, 0.033):
        angle = rng.uniform(0, 2 * np.pi, k)
        radius = np.array([cp.clearance for cp in cps]) + rng.uniform(1e-7, 3e-6, k)
        x = np.stack([radius * np.cos(angle), radius * np.sin(angle)], -1).reshape(-1)
        xd = rng.uniform(-0.05, 0.05, m)
        y = np.concatenate([x, xd, [0.0]])
        dy = np.zeros(state_size(k))
        assert rhs_multi(t, y, cm, OMEGA, cps, active, v_imp, ws, dy, scratch, forces)
        assert np.all(forces[:, 2] > 0)  # every joint in contact
        slip = scratch[3].copy()
        xdd = dy[m : 2 * m]

        h = 2e-5
        kin = []
        for s in h * np.arange(-2, 3):  # T along the trajectory the right-hand side's x'' gives
            xs = (x + xd * s + 0.5 * xdd * s * s).reshape(k, 2)
            xds = (xd + xdd * s).reshape(k, 2)
            assert joint_terms_multi(cm, t + s, OMEGA, xs, xds, ws, *multi_scratch(k)[:5])
            kin.append(0.5 * float(ws[n : 2 * n] ** 2 @ mdiag))
        d_kin = (kin[0] - 8 * kin[1] + 8 * kin[3] - kin[4]) / (12 * h)
        joint_power = sum(
            forces[i, 0] * xd[2 * i]
            + forces[i, 1] * xd[2 * i + 1]
            + cps[i].pin_radius * forces[i, 3] * slip[i]
            for i in range(k)
        )
        scale = abs(d_kin) + abs(joint_power) + abs(dy[2 * m])
        assert abs(d_kin - (dy[2 * m] + joint_power)) < 1e-6 * scale
        np.testing.assert_array_equal(dy[:m], xd)


def test_free_flight_is_the_unforced_system() -> None:
    cm = compile_mechanism(SliderCrank(), (), ("A", "B"))
    cps = (_law(5e-5, 1e8, 0.1), _law(5e-5, 1e8, 0.1))
    ws = new_workspace(cm, OMEGA, 0.0)
    scratch = multi_scratch(2)
    y = np.concatenate([[1e-5, -2e-5, 3e-6, 1e-5], [0.01, -0.02, 0.03, 0.0], [0.0]])
    dy = np.zeros(9)
    forces = np.zeros((2, 4))
    assert rhs_multi(0.01, y, cm, OMEGA, cps, np.zeros(2, np.bool_), np.zeros(2), ws, dy, scratch, forces)
    assert not forces.any()
    mx, hx, g, slip, pc, _ = multi_scratch(2)
    ws2 = new_workspace(cm, OMEGA, 0.0)
    assert joint_terms_multi(
        cm, 0.01, OMEGA, y[:4].reshape(2, 2), y[4:8].reshape(2, 2), ws2, mx, hx, g, slip, pc
    )
    np.testing.assert_allclose(mx @ dy[4:8], -hx, rtol=0, atol=1e-10 * np.abs(hx).max())


def test_one_joint_is_the_single_joint_simulator_bit_for_bit() -> None:
    """k = 1 runs today's kernel (the closed form of the slider-crank at A): the same statistics, exactly."""
    from clearance_env import preset
    from clearance_env.rigid import simulate_rigid
    from clearance_env.rigid_multi import simulate_rigid_multi

    sc = preset("paper")
    one = simulate_rigid_multi(sc, (sc.joint,), revolutions=2.0, transient_revolutions=1.0)
    ref = simulate_rigid(sc, revolutions=2.0, transient_revolutions=1.0)
    assert one.status == 0 and one.worst_joint == "A"
    assert one.statistics == ref.statistics and one.nfev == ref.nfev


@pytest.mark.slow
def test_multi_kernel_with_one_joint_follows_the_single_joint_kernel() -> None:
    """The multi-joint kernel at k = 1 (its own event loop, LU solve, per-joint statistics) against the
    single-joint general kernel on the seed's slider-crank at A: the same losses at the same crank angles, the
    same force extremes to the integration tolerance."""
    from clearance_env import preset
    from clearance_env.rigid import IntegratorOptions, simulate_rigid
    from clearance_env.rigid_multi import _simulate_multi

    sc = preset("paper")
    multi = _simulate_multi(sc, (sc.joint,), 3.0, 1.0, 3600, IntegratorOptions())
    ref = simulate_rigid(sc, revolutions=3.0, transient_revolutions=1.0, closed_form=False).statistics
    got = multi.joints["A"]
    assert multi.status == 0
    assert got.losses_per_revolution == ref.losses_per_revolution
    np.testing.assert_allclose(got.loss_crank_angles_deg, ref.loss_crank_angles_deg, rtol=0, atol=0.05)
    assert abs(got.max_contact_force - ref.max_contact_force) < 1e-3 * ref.max_contact_force
    assert abs(got.free_flight_fraction - ref.free_flight_fraction) < 1e-3 * ref.free_flight_fraction


@pytest.mark.slow
def test_a_nearly_ideal_second_joint_leaves_the_first_joints_numbers() -> None:
    """Clearance at B of 0.1 um with k = 1e11 N/m (B nearly ideal): A's losses are those of the single-joint
    run, its peak force within 2 %."""
    import dataclasses

    from clearance_env import preset
    from clearance_env.rigid import simulate_rigid
    from clearance_env.rigid_multi import simulate_rigid_multi

    sc = preset("paper")
    stiff = dataclasses.replace(sc.joint.contact, stiffness=1e11)
    b = dataclasses.replace(sc.joint, name="B", clearance=1e-7, contact=stiff)
    multi = simulate_rigid_multi(sc, (sc.joint, b), revolutions=3.0, transient_revolutions=1.0)
    ref = simulate_rigid(sc, revolutions=3.0, transient_revolutions=1.0).statistics
    got = multi.joints["A"]
    assert multi.status == 0
    assert got.losses_per_revolution == ref.losses_per_revolution
    assert abs(got.max_contact_force - ref.max_contact_force) < 0.02 * ref.max_contact_force
