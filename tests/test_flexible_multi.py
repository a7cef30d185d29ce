"""The flexible slider-crank with clearance at A and B (:mod:`clearance_env.flexible_multi`).

* One joint (A) through the k-joint kernel reproduces :func:`clearance_env.flexible.simulate_flexible` (the same
  equations; only the small solve differs: LU against Cramer's rule, so agreement to rounding).
* Rigid limit: with links 1e4 times stiffer than steel the A + B statistics of the seed's margin-1.4 design are those
  of the rigid multi-joint simulator (:func:`clearance_env.rigid_multi.simulate_rigid_multi`, an independent model:
  rigid bodies, Dormand-Prince) - loss counts and their crank angles, peak forces within 1 %; with clearance at B
  alone on the original mechanism (rattling), the rigid model's losses, peak force and free-flight time.
* Newton's second law of the slider, a body of its own once B has a clearance: its momentum change in the fixed
  frame equals the impulse of the contact force at B (on the slider: -F_B, with or without friction), over every
  window of a run with flexible steel links; in free flight at B its velocity is constant.
* One joint with friction and a pin radius (the friction moment on both sections) reproduces the single-joint
  model as well.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from clearance_env import preset
from clearance_env.flexible import FlexibleLinks, simulate_flexible
from clearance_env.flexible_multi import build_flexible_multi_model, simulate_flexible_multi
from clearance_env.params import REFERENCE_DESIGNS, ClearanceJoint, ContactModel
from clearance_env.rigid_multi import simulate_rigid_multi


def _scenario(design: str = "original"):  # type: ignore[no-untyped-def]
    return dataclasses.replace(preset("paper"), counterweight=REFERENCE_DESIGNS[design])


@pytest.mark.parametrize("friction", [0.0, 0.1])
def test_one_joint_reproduces_the_single_joint_model(friction: float) -> None:
    sc = _scenario()
    if friction:  # the friction moment on the two slopes, the slip of the sections' relative rotation
        contact = dataclasses.replace(sc.joint.contact, friction=friction)
        sc = dataclasses.replace(sc, joint=dataclasses.replace(sc.joint, contact=contact, pin_radius=0.01))
    kw = dict(revolutions=1.5, transient_revolutions=0.5, samples_per_revolution=720)
    single = simulate_flexible(sc, **kw)
    multi = simulate_flexible_multi(sc, (sc.joint,), **kw)
    assert single.status == 0 and multi.status == 0
    assert multi.n_accepted == single.nsteps and multi.n_rejected == single.nrejected
    f_ref = np.max(single.normal_force)
    assert np.max(np.abs(multi.joint_forces["A"][:, 2] - single.normal_force)) < 1e-9 * f_ref
    assert np.max(np.abs(multi.journal_offsets["A"] - single.journal_offset)) < 1e-9 * sc.clearance
    assert np.allclose(
        multi.driving_torque, single.driving_torque, rtol=0, atol=1e-9 * np.ptp(single.driving_torque)
    )
    assert np.allclose(
        multi.slider_force, single.slider_force, rtol=0, atol=1e-9 * np.ptp(single.slider_force)
    )
    s, m = single.statistics, multi.statistics
    assert m.loss_events_per_rev == s.loss_events_per_rev
    assert m.max_contact_force == pytest.approx(s.max_contact_force, rel=1e-9)
    ft = single.extras["tangential_force"]
    assert np.max(np.abs(multi.joint_forces["A"][:, 3] - ft)) <= 1e-9 * f_ref
    assert (np.max(np.abs(ft)) > 0.05 * f_ref) == bool(friction)


def test_rigid_limit_two_joints() -> None:
    sc = _scenario("margin-1.4")
    joints = (sc.joint, dataclasses.replace(sc.joint, name="B"))
    rigid = simulate_rigid_multi(sc, joints, revolutions=3.0)
    flex = simulate_flexible_multi(
        sc, joints, revolutions=3.0, samples_per_revolution=360, links=FlexibleLinks(youngs_modulus=207e13)
    )
    assert rigid.status == 0 and flex.status == 0
    for name in ("A", "B"):
        r, f = rigid.joints[name], flex.joints[name]
        assert r.loss_events_per_rev > 0  # the design loses contact at both joints
        assert list(f.losses_per_revolution) == list(r.losses_per_revolution)
        assert np.allclose(f.loss_crank_angles_deg, r.loss_crank_angles_deg, atol=0.5)
        assert f.max_contact_force == pytest.approx(r.max_contact_force, rel=0.01)
        assert f.free_flight_fraction == pytest.approx(r.free_flight_fraction, rel=0.1)


def test_rigid_limit_wrist_pin_alone() -> None:
    # the original mechanism with clearance at B only (A ideal) rattles 7-8 times a revolution: the rigid model's
    # losses each recur in the stiff flexible one (one more, at 332.6 deg, in some revolutions), the same peak force
    # and free-flight time
    sc = _scenario("original")
    b = dataclasses.replace(sc.joint, name="B")
    rigid = simulate_rigid_multi(sc, (b,), revolutions=3.0)
    flex = simulate_flexible_multi(
        sc, (b,), revolutions=3.0, samples_per_revolution=360, links=FlexibleLinks(youngs_modulus=207e13)
    )
    assert rigid.status == 0 and flex.status == 0
    r, f = rigid.joints["B"], flex.joints["B"]
    assert r.loss_events_per_rev >= 5
    angles = np.asarray(f.loss_crank_angles_deg)
    for a in r.loss_crank_angles_deg:
        assert np.min(np.abs(angles - a)) < 0.3
    assert r.loss_events_per_rev <= f.loss_events_per_rev <= r.loss_events_per_rev + 1
    assert f.max_contact_force == pytest.approx(r.max_contact_force, rel=0.01)
    assert f.free_flight_fraction == pytest.approx(r.free_flight_fraction, rel=0.03)


def _slider_velocity(sc, t: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Nominal slider velocity x_B' [m/s] of the rigid zero-clearance motion."""
    mech = sc.mechanism
    th = sc.omega * t
    l2, l3 = mech.crank_length, mech.coupler_length
    sphi = (mech.offset - l2 * np.sin(th)) / l3
    cphi = np.sqrt(1.0 - sphi**2)
    phid = -l2 * sc.omega * np.cos(th) / (l3 * cphi)
    return -l2 * sc.omega * np.sin(th) - l3 * sphi * phid


@pytest.mark.parametrize("friction", [0.0, 0.1])
def test_slider_momentum_equals_the_impulse_at_b(friction: float) -> None:
    sc = _scenario("margin-1.4")
    a = dataclasses.replace(
        sc.joint, contact=dataclasses.replace(sc.joint.contact, friction=friction), pin_radius=0.01
    )
    joints = (a, dataclasses.replace(a, name="B"))
    res = simulate_flexible_multi(
        sc, joints, revolutions=1.5, transient_revolutions=0.5, samples_per_revolution=14400
    )
    assert res.status == 0
    model = res.extras["model"]
    s = model.model.slider_dof
    m4 = sc.mechanism.slider_mass
    t = res.t
    momentum = m4 * (_slider_velocity(sc, t) + res.extras["velocities"][:, s])
    on_slider = -res.joint_forces["B"][:, 0]
    impulse = np.concatenate([[0.0], np.cumsum(0.5 * (on_slider[1:] + on_slider[:-1]) * np.diff(t))])
    swing = np.ptp(momentum)
    assert swing > 0.0
    assert np.max(np.abs((momentum - momentum[0]) - impulse)) < 2e-3 * swing
    free = ~res.in_contact["B"]
    assert free.sum() > 50  # B loses contact: free-flight samples exist
    runs = np.flatnonzero(np.diff(np.concatenate([[0], free.astype(int), [0]])))
    for lo, hi in zip(runs[::2], runs[1::2], strict=True):
        if hi - lo > 3:  # the slider's fixed-frame velocity is constant in free flight
            assert np.ptp(momentum[lo + 1 : hi - 1]) < 1e-5 * swing


def test_joint_dof_table() -> None:
    sc = _scenario()
    mm = build_flexible_multi_model(sc, ("A", "B"))
    base = build_flexible_multi_model(sc, ("A",))
    assert mm.model.n_dofs == base.model.n_dofs + 2  # B's guided y freed, the slider added
    assert mm.joint_dofs[1, 2] == mm.model.slider_dof and mm.joint_dofs[1, 3] == -1
    only_b = build_flexible_multi_model(sc, ("B",))
    assert only_b.model.n_dofs == mm.model.n_dofs - 2  # A tied: the coupler A node on the crank tip
    tip = base.model.joint_dofs[2:]
    assert list(only_b.model.coupler_map[:2]) == list(tip)


@pytest.mark.parametrize(
    ("joints", "match"),
    [
        ((ClearanceJoint(name="O2"),), "joints"),
        ((ClearanceJoint(), ClearanceJoint()), "distinct"),
        ((ClearanceJoint(contact=ContactModel(friction=0.1), pin_radius=0.01, name="B"),), "modes"),
        ((), "non-empty"),
    ],
)
def test_refusals(joints, match) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match=match):
        simulate_flexible_multi(_scenario(), joints, revolutions=2.0, links=FlexibleLinks(modes=3))


@pytest.mark.parametrize(
    ("names", "blocks"),
    [
        (("A", "B"), (9, 20, 1)),  # crank, coupler, the slider's own row
        (("A",), (9, 19)),  # the slider on the coupler's B node, B's y guided
    ],
)
def test_link_blocks_equal_the_assembled_elimination(names: tuple[str, ...], blocks: tuple[int, ...]) -> None:
    # with clearance at A the links share no DOF (and with clearance at B the slider is a body of its own): the step
    # matrix is block diagonal and eliminated block by block; the assembled matrix eliminated whole must give the same
    # run (friction moments on, margin-1.4 losing contact at B: mode switches and their restarts included)
    from clearance_env.flexible_multi import _simulate_flexible_multi

    sc = _scenario("margin-1.4")
    a = dataclasses.replace(
        sc.joint, contact=dataclasses.replace(sc.joint.contact, friction=0.1), pin_radius=0.01
    )
    joints = tuple(dataclasses.replace(a, name=n) for n in names)
    kw = dict(
        revolutions=2.0, transient_revolutions=1.0, samples_per_revolution=720, options=None, links=None
    )
    by_blocks = _simulate_flexible_multi(sc, joints, **kw)
    dense = _simulate_flexible_multi(sc, joints, link_blocks=False, **kw)
    assert by_blocks.extras["step_blocks"] == blocks
    assert dense.extras["step_blocks"] == (sum(blocks),)
    assert by_blocks.status == 0 and dense.status == 0
    assert (by_blocks.n_accepted, by_blocks.n_rejected) == (dense.n_accepted, dense.n_rejected)
    if "B" in names:
        assert by_blocks.joints["B"].loss_events_per_rev > 0  # switches at B inside the compared run
    for name in names:
        for got, ref in (
            (by_blocks.joint_forces[name], dense.joint_forces[name]),
            (by_blocks.journal_offsets[name], dense.journal_offsets[name]),
        ):
            assert np.max(np.abs(got - ref)) <= 1e-12 * np.max(np.abs(ref))
        assert np.array_equal(by_blocks.in_contact[name], dense.in_contact[name])
    for field in ("driving_torque", "slider_force"):
        ref = getattr(dense, field)
        assert np.max(np.abs(getattr(by_blocks, field) - ref)) <= 1e-12 * np.max(np.abs(ref))
    ref = dense.extras["dofs"]
    assert np.all(np.abs(by_blocks.extras["dofs"] - ref) <= 1e-12 * np.max(np.abs(ref), axis=0))
