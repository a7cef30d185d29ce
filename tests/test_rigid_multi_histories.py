"""Sampled histories of the rigid run with clearance at several joints (:mod:`clearance_env.rigid_multi`).

References: the run's own event-located statistics and transition logs (an independent path through the kernel:
force extremes refined on every step, crossings located by root finding), the contact law of
:mod:`clearance_env.contact` evaluated on the sampled offsets, the power term ``W' = omega tau`` of the state,
the single-joint simulator for a second joint made nearly ideal (its histories and its slider guide force).
Case: the seed's margin-1.4 design (Table 2) at 100 rad/s, 50 um at A and at B: both joints lose contact about
twice a revolution (results/two_joint_slider_crank.md).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from clearance_env.contact import contact_force
from clearance_env.params import REFERENCE_DESIGNS, preset
from clearance_env.rigid import _resolved_contact, simulate_rigid
from clearance_env.rigid_multi import simulate_rigid_multi

REVS = 3.0


def _design():  # type: ignore[no-untyped-def]
    return replace(preset("paper"), counterweight=REFERENCE_DESIGNS["margin-1.4"])


@pytest.fixture(scope="module")
def two_worn():  # type: ignore[no-untyped-def]
    sc = _design()
    joints = (sc.joint, replace(sc.joint, name="B"))
    return sc, joints, simulate_rigid_multi(sc, joints, revolutions=REVS, transient_revolutions=1.0)


def test_sampled_normal_force_is_the_contact_law_of_the_sampled_state(two_worn) -> None:  # type: ignore[no-untyped-def]
    sc, joints, res = two_worn
    assert res.status == 0
    for j in joints:
        cp = _resolved_contact(replace(sc, joint=j, extra_joints=())).params
        x, xd = res.journal_offsets[j.name], res.journal_offset_rates[j.name]
        mode, v_imp = res.in_contact[j.name], res.impact_velocities[j.name]
        fn = np.array(
            [
                contact_force(x[i, 0], x[i, 1], xd[i, 0], xd[i, 1], cp, v_imp[i], bool(mode[i]), 0.0)[2]
                for i in range(res.t.size)
            ]
        )
        f = res.joint_forces[j.name]
        ref = res.joints[j.name].reference_force
        np.testing.assert_allclose(f[:, 2], fn, rtol=1e-12, atol=1e-12 * ref)
        # (F_x, F_y) on the second body: F_n against n = x/|x| (back towards the pin) plus F_t along
        # t = (-n_y, n_x) (frictionless here: F_t = 0)
        d = np.hypot(x[:, 0], x[:, 1])
        on = mode & (d > 0)
        nx, ny = x[on, 0] / d[on], x[on, 1] / d[on]
        np.testing.assert_allclose(f[on, 0], -f[on, 2] * nx - f[on, 3] * ny, rtol=0, atol=1e-9 * ref)
        np.testing.assert_allclose(f[on, 1], -f[on, 2] * ny + f[on, 3] * nx, rtol=0, atol=1e-9 * ref)
        assert np.all(f[~mode] == 0.0)


def test_sampled_force_lies_within_the_event_located_extremes(two_worn) -> None:  # type: ignore[no-untyped-def]
    sc, joints, res = two_worn
    steady = res.t >= 2 * np.pi / sc.omega
    for j in joints:
        st = res.joints[j.name]
        fn = res.joint_forces[j.name][steady, 2]
        tol = 1e-9 * st.reference_force
        assert fn.min() >= st.min_contact_force - tol
        assert fn.max() <= st.max_contact_force + tol
        # the sampled peak is the refined peak to the sampling resolution (3600 samples a revolution)
        assert fn.max() > 0.97 * st.max_contact_force


def test_sampled_modes_switch_exactly_across_the_logged_events(two_worn) -> None:  # type: ignore[no-untyped-def]
    """Between consecutive samples the mode changes iff an odd number of that joint's transitions was logged
    there (over the steady window, where the log holds every transition)."""
    sc, joints, res = two_worn
    t0 = 2 * np.pi / sc.omega
    for j in joints:
        ev_t, ev_k = res.events[j.name]
        assert ev_t.size > 0 and set(np.unique(ev_k)) <= {-1, 1}
        mode = res.in_contact[j.name]
        first = int(np.searchsorted(res.t, t0)) + 1
        n_between = np.diff(np.searchsorted(ev_t, res.t, side="left"))[first - 1 :]
        switched = mode[first:] != mode[first - 1 : -1]
        np.testing.assert_array_equal(switched, n_between % 2 == 1)
        # and the losses counted from the samples are the statistics' loss events
        n_steady_losses = int(np.sum(mode[first - 1 : -1] & ~mode[first:]))
        assert n_steady_losses == round(res.joints[j.name].loss_events_per_rev * (REVS - 1.0))


def test_sampled_torque_is_the_rate_of_the_sampled_motor_work(two_worn) -> None:  # type: ignore[no-untyped-def]
    sc, _joints, res = two_worn
    power = sc.omega * res.driving_torque
    dw = np.gradient(res.work_by_crank, res.t)
    scale = np.abs(power).max()
    assert np.median(np.abs(dw - power)) < 1e-3 * scale


def test_simulate_rigid_maps_the_worst_joints_histories_to_the_result(two_worn) -> None:  # type: ignore[no-untyped-def]
    sc, joints, res = two_worn
    run = simulate_rigid(replace(sc, extra_joints=joints[1:]), revolutions=REVS)
    assert run.joint == res.worst_joint and run.joint_statistics == res.joints
    w = res.worst_joint
    np.testing.assert_array_equal(run.normal_force, res.joint_forces[w][:, 2])
    np.testing.assert_array_equal(run.contact_force, res.joint_forces[w][:, :2])
    np.testing.assert_array_equal(run.in_contact, res.in_contact[w])
    np.testing.assert_array_equal(run.event_times, res.events[w][0])
    hist = run.extras["joint_histories"]
    assert set(hist) == {"A", "B"}
    np.testing.assert_array_equal(hist["B"]["force"], res.joint_forces["B"])
    e = replace(sc, extra_joints=joints[1:]).only_joint(w).clearance
    np.testing.assert_allclose(run.penetration, np.hypot(*run.journal_offset.T) - e, rtol=0, atol=1e-18)
    # clearance at B: the guide's normal force balances B's force on the slider, N = -F_By
    np.testing.assert_array_equal(run.slider_force, -res.joint_forces["B"][:, 1])
    # B ideal: its constraint force is not sampled, the guide force is refused
    ab_o2 = simulate_rigid(replace(sc, extra_joints=(replace(sc.joint, name="O2"),)), revolutions=2.0)
    with pytest.raises(ValueError, match=r"B ideal.*guide force"):
        _ = ab_o2.slider_force


def test_a_nearly_ideal_second_joint_reproduces_the_single_joint_history() -> None:
    """B at 0.1 um with k = 1e10 N/m stays in contact (its static penetration, ~ F / k = 30 nm, is a small
    compliance in series with A's 1e8 N/m): A's steady normal force follows the single-joint run's to 2 % of the
    mean nominal force, its offset to 1 % of the clearance."""
    sc = _design()
    b = replace(sc.joint, name="B", clearance=1e-7, contact=replace(sc.joint.contact, stiffness=1e10))
    multi = simulate_rigid_multi(sc, (sc.joint, b), revolutions=2.0, transient_revolutions=1.0)
    single = simulate_rigid(sc, revolutions=2.0, transient_revolutions=1.0)
    assert multi.status == 0 and multi.joints["B"].loss_events_per_rev == 0.0
    np.testing.assert_array_equal(multi.t, single.t)
    steady = single.steady
    ref = single.statistics.reference_force
    diff = np.abs(multi.joint_forces["A"][steady, 2] - single.normal_force[steady])
    assert diff.max() < 0.02 * ref
    dx = np.abs(multi.journal_offsets["A"][steady] - single.journal_offset[steady]).max()
    assert dx < 0.01 * sc.clearance


def test_the_guide_force_with_a_nearly_ideal_clearance_at_b_is_the_single_joint_guide_force() -> None:
    """N = -F_By at B (0.1 um, k = 1e10 N/m, in contact throughout) against the single-joint simulator's guide force
    (eq. (4.1) solved for the journal's acceleration, then the coupler's force balance). Measured over the steady
    revolution (3601 samples), as fractions of the mean nominal force: median 0.04 %, 90th percentile 0.45 %,
    largest 8 %, the large ones all at crank angles 302-326 deg where B's stiff contact rings; harmonics 0-7 of the
    two histories agree to 5e-5 of the largest harmonic. The opposite sign would differ by twice the force."""
    sc = _design()
    b = replace(sc.joint, name="B", clearance=1e-7, contact=replace(sc.joint.contact, stiffness=1e10))
    multi = simulate_rigid(replace(sc, extra_joints=(b,)), revolutions=2.0, transient_revolutions=1.0)
    single = simulate_rigid(sc, revolutions=2.0, transient_revolutions=1.0)
    assert multi.success and multi.joint_statistics["B"].loss_events_per_rev == 0.0
    steady = single.steady
    ref = single.statistics.reference_force
    guide, guide_single = multi.slider_force[steady], single.slider_force[steady]
    diff = np.abs(guide - guide_single)
    assert np.median(diff) < 2e-3 * ref
    assert np.percentile(diff, 90) < 0.01 * ref
    assert diff.max() < 0.15 * ref
    assert np.abs(guide_single).max() > 0.5 * ref  # a force that matters, not a near-zero one
    h, h_single = np.fft.rfft(guide[:-1])[:8], np.fft.rfft(guide_single[:-1])[:8]  # one period: drop the end
    assert np.abs(h - h_single).max() < 1e-3 * np.abs(h_single).max()


def test_the_samples_do_not_change_the_trajectory(two_worn) -> None:  # type: ignore[no-untyped-def]
    """The samples are taken on a work array of their own: the statistics and the step count are those of a run
    sampled 8 times a revolution, exactly."""
    sc, joints, res = two_worn
    sparse = simulate_rigid_multi(sc, joints, revolutions=REVS, samples_per_revolution=8)
    assert sparse.joints == res.joints and sparse.nfev == res.nfev and sparse.n_accepted == res.n_accepted
    # the same samples to rounding (the samples' own position solve warm-starts from the previous sample)
    np.testing.assert_allclose(sparse.joint_forces["A"], res.joint_forces["A"][::450], rtol=1e-10, atol=1e-9)
