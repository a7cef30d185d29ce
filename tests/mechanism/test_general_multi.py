"""Several clearance joints at once: :func:`joint_terms_multi` on the general path.

Checks: with one joint it is :func:`joint_terms`' general path bit for bit; with k joints the equations of motion
``M_x x'' + h_x = B^T M q''`` against finite differences of the assembled positions ``q(x, t)`` (``B = dq/dx`` by
central differences), the friction maps and slip rates against differences of each joint's relative angle, the
driver power against ``dT/dt`` minus the power of the joint forces; the block of one joint with the other offsets
held at zero is that joint's single-joint inertia and bias (the other joint then ideal).
"""

from __future__ import annotations

import numpy as np
import pytest

from clearance_env.mechanism.compiled import compile_mechanism
from clearance_env.mechanism.general import (
    joint_power,
    joint_power_multi,
    joint_terms,
    joint_terms_multi,
    new_workspace,
)
from clearance_env.params import SliderCrank

from .test_general_linkages import CASES, OMEGA


def _multi(cm, t, xs, xds, ws):  # type: ignore[no-untyped-def]
    k = cm.clearance_joints.size
    mx, hx, g = np.zeros((2 * k, 2 * k)), np.zeros(2 * k), np.zeros((k, 2 * k))
    slip, pc = np.zeros(k), np.zeros(2 * k + 1)
    ok = joint_terms_multi(cm, t, OMEGA, xs, xds, ws, mx, hx, g, slip, pc)
    return ok, mx, hx, g, slip, pc


MECHANISMS = {
    name: CASES[name] for name in ("four-bar counterweights", "Watt six-bar", "inclined slider-crank")
}
MECHANISMS["slider-crank"] = (SliderCrank(), ())


@pytest.mark.parametrize(
    ("name", "joint"),
    [("four-bar counterweights", "A"), ("four-bar counterweights", "O4"), ("Watt six-bar", "C"),
     ("slider-crank", "B"), ("slider-crank", "A")],
)  # fmt: skip
def test_one_joint_is_joint_terms_bit_for_bit(name: str, joint: str) -> None:
    linkage, cws = MECHANISMS[name]
    cm = compile_mechanism(linkage, cws, (joint,))
    if cm.kind != 0:
        cm = cm._replace(kind=0, closed=np.zeros(0))
    ws1, ws2 = new_workspace(cm, OMEGA, 0.0), new_workspace(cm, OMEGA, 0.0)
    rng = np.random.default_rng(3)
    for t in (0.0, 0.004, 0.021, 0.08):  # the last one a jump of the warm start (a continuation)
        x, xd, xdd = rng.uniform(-2e-4, 2e-4, 2), rng.uniform(-0.3, 0.3, 2), rng.uniform(-500, 500, 2)
        ok, m11, m12, m22, hx, hy, gx, gy, slip, _, _, _ = joint_terms(cm, t, OMEGA, *x, *xd, ws1)
        okm, mx, hm, g, sm, pc = _multi(cm, t, x.reshape(1, 2), xd.reshape(1, 2), ws2)
        assert ok and okm
        assert mx.tolist() == [[m11, m12], [m12, m22]]
        assert hm.tolist() == [hx, hy] and g.tolist() == [[gx, gy]] and sm.tolist() == [slip]
        assert joint_power_multi(OMEGA, pc, xdd) == joint_power(cm, OMEGA, *xdd, ws1)
        assert np.array_equal(ws1, np.where(np.arange(ws1.size) < ws1.size - 3, ws2, ws1))


@pytest.mark.parametrize(
    ("name", "joints"),
    [("four-bar counterweights", ("A", "B")), ("four-bar counterweights", ("A", "B", "O4")),
     ("slider-crank", ("A", "B")), ("slider-crank", ("B", "O2")), ("Watt six-bar", ("C", "O6")),
     ("inclined slider-crank", ("O2", "B"))],
)  # fmt: skip
def test_multi_joint_terms_against_finite_differences(name: str, joints: tuple[str, ...]) -> None:
    linkage, cws = MECHANISMS[name]
    cm = compile_mechanism(linkage, cws, joints)
    assert (
        cm.kind == 0
        and cm.clearance_joints.size == len(joints)
        and cm.clearance_joint == cm.clearance_joints[0]
    )
    k = len(joints)
    n = 3 * cm.body_mass.size
    ws = new_workspace(cm, OMEGA, 0.0)
    mdiag = np.repeat(cm.body_mass, 3)
    mdiag[2::3] = cm.body_inertia
    pairs = [cm.joint_bodies[j] for j in cm.clearance_joints]

    def rel_angle(q: np.ndarray, i: int) -> float:
        a, b = pairs[i]
        return (q[3 * b + 2] if b >= 0 else 0.0) - (q[3 * a + 2] if a >= 0 else 0.0)

    def q_at(t: float, x: np.ndarray, xd: np.ndarray, rates: bool = False) -> np.ndarray:
        ok, *_ = _multi(cm, t, x.reshape(k, 2), xd.reshape(k, 2), ws)
        assert ok
        return ws[: 2 * n].copy() if rates else ws[:n].copy()

    rng = np.random.default_rng(17)
    for t in (0.004, 0.021, 0.047):
        x, xd = rng.uniform(-2e-4, 2e-4, 2 * k), rng.uniform(-0.3, 0.3, 2 * k)
        xdd = rng.uniform(-500, 500, 2 * k)
        ok, mx, hx, g, slip, pc = _multi(cm, t, x.reshape(k, 2), xd.reshape(k, 2), ws)
        assert ok
        assert np.array_equal(mx, mx.T) and np.all(np.linalg.eigvalsh(mx) > 0)
        force = mx @ xdd + hx  # the stacked joint forces that give these offset accelerations
        power = joint_power_multi(OMEGA, pc, xdd)
        h = 2e-5
        taus = h * np.arange(-2, 3)
        states = np.array([q_at(t + s, x + xd * s + 0.5 * xdd * s * s, xd + xdd * s, True) for s in taus])
        qs, qds = states[:, :n], states[:, n:]
        qd = (qs[0] - 8 * qs[1] + 8 * qs[3] - qs[4]) / (12 * h)
        qdd = (-qs[0] + 16 * qs[1] - 30 * qs[2] + 16 * qs[3] - qs[4]) / (12 * h * h)
        eps = 1e-7
        bcols = []
        for c in range(2 * k):
            dx = np.zeros(2 * k)
            dx[c] = eps
            bcols.append((q_at(t, x + dx, xd) - q_at(t, x - dx, xd)) / (2 * eps))
        bmat = np.array(bcols).T
        generalized = bmat.T @ (mdiag * qdd)
        np.testing.assert_allclose(force, generalized, rtol=0, atol=2e-6 * np.abs(generalized).max())
        for i in range(k):
            gi = [rel_angle(bmat[:, c], i) for c in range(2 * k)]
            np.testing.assert_allclose(g[i], gi, rtol=0, atol=1e-6 * max(map(abs, gi)))
            assert abs(slip[i] - rel_angle(qd, i)) < 1e-6 * (abs(slip[i]) + OMEGA)
        np.testing.assert_allclose(qds[2], qd, rtol=0, atol=1e-7 * np.abs(qd).max())
        kin = 0.5 * (qds**2 @ mdiag)
        d_kin = (kin[0] - 8 * kin[1] + 8 * kin[3] - kin[4]) / (12 * h)
        assert abs(power - (d_kin - force @ xd)) < 1e-6 * (abs(d_kin) + abs(force @ xd))


def test_a_block_with_the_other_offsets_at_zero_is_the_single_joint_terms() -> None:
    """Offsets and rates of B held at zero: the A rows of ``M_x`` and ``h_x`` are the single-joint (B ideal)
    inertia and bias at A, and the slip rate at A is the same (to round-off)."""
    cm2 = compile_mechanism(SliderCrank(), (), ("A", "B"))
    cm1 = compile_mechanism(SliderCrank(), (), "A")._replace(kind=0, closed=np.zeros(0))
    ws1, ws2 = new_workspace(cm1, OMEGA), new_workspace(cm2, OMEGA)
    for t in (0.003, 0.011, 0.04):
        x = np.array([[1e-4, -3e-5], [0.0, 0.0]])
        xd = np.array([[0.2, -0.1], [0.0, 0.0]])
        ok, m11, m12, m22, hx, hy, gx, gy, slip, *_ = joint_terms(cm1, t, OMEGA, *x[0], *xd[0], ws1)
        ok2, mx, h, g, s, _ = _multi(cm2, t, x, xd, ws2)
        assert ok and ok2
        np.testing.assert_allclose(mx[:2, :2], [[m11, m12], [m12, m22]], rtol=1e-12)
        np.testing.assert_allclose(h[:2], [hx, hy], rtol=1e-10, atol=1e-10 * abs(h).max())
        np.testing.assert_allclose(g[0, :2], [gx, gy], rtol=1e-12, atol=1e-12 * abs(gy))
        assert abs(s[0] - slip) < 1e-12 * OMEGA


def test_compile_refuses_bad_joint_sets() -> None:
    with pytest.raises(ValueError, match="names a clearance joint twice"):
        compile_mechanism(SliderCrank(), (), ("A", "A"))
    with pytest.raises(ValueError, match="joint = 'Z' is not a joint"):
        compile_mechanism(SliderCrank(), (), ("A", "Z"))
    with pytest.raises(ValueError, match="at least one clearance joint"):
        compile_mechanism(SliderCrank(), (), ())
