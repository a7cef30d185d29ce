"""The general linkage path on mechanisms without a closed form: the four-bar (both branches, counterweights on every
body), an inverted slider-crank (a slider on a moving guide) and a Watt six-bar.

Independent checks: the kinematics against spectral derivatives of the positions over one revolution; Newton-Euler
for every body (the reported joint forces, slider moments and driving torque against ``m a_G`` and ``I alpha``); the
power balance ``tau omega = dT/dt``; the momentum balances behind the shaking force and moment; the clearance-joint
terms against finite differences of the assembled positions; and the refusals (Gruebler, names, assembly).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from clearance_env.mechanism.analysis import joint_inertia, joint_load_and_rate, nominal_solution
from clearance_env.mechanism.compiled import compile_mechanism
from clearance_env.mechanism.description import Body, Driver, Linkage, Revolute, Slider
from clearance_env.mechanism.factories import four_bar_linkage, inverted_slider_crank, watt_six_bar
from clearance_env.mechanism.general import joint_power, joint_terms, new_workspace
from clearance_env.params import Counterweight

FOUR_BAR = dict(
    crank_length=0.051,
    coupler_length=0.152,
    rocker_length=0.127,
    ground_length=0.140,
    crank_mass=0.114,
    coupler_mass=0.341,
    rocker_mass=0.285,
)
N = 1024
THETA = np.linspace(0.0, 2.0 * np.pi, N, endpoint=False)
OMEGA = 100.0


def _cw(mass: float, a: float, b: float, body: str) -> Counterweight:
    return Counterweight(mass, a, b, body=body)


def inclined_slider_crank() -> Linkage:
    """A slider-crank whose guide through (0, 0.03) is inclined by 20 deg (a slider direction off the axes), with
    its crank pivot listed as (crank, ground): the ground as a joint's second body."""
    l2, l3, s0, a = 0.05, 0.16, 0.03, math.radians(20.0)
    d = (math.cos(a), math.sin(a))
    # B = (0, s0) + lam d with |B - A| = l3, A = (l2, 0) at theta = 0
    px, py = -l2, s0
    b_half = px * d[0] + py * d[1]
    lam = -b_half + math.sqrt(b_half**2 - (px * px + py * py - l3 * l3))
    bx, by = lam * d[0], s0 + lam * d[1]
    return Linkage(
        bodies=(
            Body("crank", 0.1, 3e-5, {"O2": (0, 0), "A": (l2, 0)}, (l2 / 2, 0.005)),
            Body("coupler", 0.3, 7e-4, {"A": (0, 0), "B": (l3, 0)}, (l3 / 2, 0)),
            Body("slider", 0.4, 1e-4, {"B": (0, 0), "guide": (0, 0)}, (0.01, 0.0)),
        ),
        joints=(
            Revolute("O2", "crank", "ground"),
            Revolute("A", "crank", "coupler"),
            Revolute("B", "coupler", "slider"),
            Slider("guide", body="slider", guide="ground", direction=d),
        ),
        driver=Driver("crank", "O2"),
        ground_points={"O2": (0.0, 0.0), "guide": (0.0, s0)},
        assembly_guess={
            "crank": (0, 0, 0),
            "coupler": (l2, 0, math.atan2(by, bx - l2)),
            "slider": (bx, by, 0.0),
        },
    )


CASES = {
    "inclined slider-crank": (inclined_slider_crank(), (_cw(0.05, 0.02, -0.01, "slider"),)),
    "four-bar open": (four_bar_linkage(**FOUR_BAR), ()),
    "four-bar crossed": (four_bar_linkage(**FOUR_BAR, branch="crossed"), ()),
    "four-bar counterweights": (
        four_bar_linkage(**FOUR_BAR, coupler_com=(0.07, 0.01), rocker_inertia=6e-4),
        (_cw(0.1, -0.05, 0.02, "coupler"), _cw(0.05, -0.03, 0.0, "crank"), _cw(0.2, 0.02, -0.01, "rocker")),
    ),
    "inverted slider-crank": (inverted_slider_crank(), (_cw(0.05, 0.01, 0.02, "block"),)),
    "Watt six-bar": (watt_six_bar(), ()),
}


def spectral_derivative(f: np.ndarray, omega: float) -> np.ndarray:
    n = f.shape[0]
    k = np.fft.fftfreq(n, d=1.0 / n)
    k[n // 2] = 0.0
    shape = (n,) + (1,) * (f.ndim - 1)
    return omega * np.real(np.fft.ifft(1j * k.reshape(shape) * np.fft.fft(f, axis=0), axis=0))


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def point(sol, linkage: Linkage, body: str, name: str) -> np.ndarray:  # type: ignore[no-untyped-def]
    """A body point in the fixed frame from the reported poses and the description (not from the kernel)."""
    if body == "ground":
        return np.broadcast_to(np.array(linkage.ground_points[name]), (sol.crank_angle.size, 2))
    i = linkage.body_names.index(body)
    x, y, a = sol.poses[:, i, 0], sol.poses[:, i, 1], sol.poses[:, i, 2]
    u, v = linkage.body(body).points[name]
    return np.stack([x + u * np.cos(a) - v * np.sin(a), y + u * np.sin(a) + v * np.cos(a)], -1)


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request: pytest.FixtureRequest):  # type: ignore[no-untyped-def]
    linkage, cws = CASES[request.param]
    return linkage, cws, nominal_solution(linkage, OMEGA, THETA, cws)


def test_joints_closed_and_kinematics_spectral(case) -> None:  # type: ignore[no-untyped-def]
    linkage, _cws, sol = case
    scale = max(abs(c) for b in linkage.bodies for p in b.points.values() for c in p)
    for j in linkage.joints:
        name = j.name if isinstance(j, Revolute) else j.point
        pa, pb = point(sol, linkage, j.first, name), point(sol, linkage, j.second, name)
        if isinstance(j, Revolute):
            assert np.max(np.abs(pb - pa)) < 1e-13 * scale
    d = spectral_derivative
    assert np.allclose(
        d(sol.com_position, OMEGA), sol.com_velocity, rtol=0, atol=1e-9 * np.abs(sol.com_velocity).max()
    )
    acc_scale = np.abs(sol.com_acceleration).max()
    assert np.allclose(d(sol.com_velocity, OMEGA), sol.com_acceleration, rtol=0, atol=1e-9 * acc_scale)
    ang = np.unwrap(sol.poses[:, :, 2], axis=0)
    turns = (ang[-1] - ang[0] + (ang[1] - ang[0])) / (2 * np.pi)  # the crank turns once, the rest oscillate
    periodic = ang - np.outer(THETA, np.round(turns))
    w_scale = np.abs(sol.angular_velocity).max()
    assert np.allclose(
        d(periodic, OMEGA) + OMEGA * np.round(turns), sol.angular_velocity, atol=1e-9 * w_scale
    )
    a_scale = np.abs(sol.angular_acceleration).max()
    assert np.allclose(d(sol.angular_velocity, OMEGA), sol.angular_acceleration, atol=1e-9 * a_scale)


def test_newton_euler_every_body(case) -> None:  # type: ignore[no-untyped-def]
    linkage, _cws, sol = case
    force_scale = max(np.abs(f).max() for f in sol.joint_forces.values())
    driver = linkage.body_names.index(linkage.driver.body)
    for i, body in enumerate(linkage.body_names):
        g = sol.com_position[:, i]
        force = np.zeros((N, 2))
        moment = sol.driving_torque.copy() if i == driver else np.zeros(N)
        for j in linkage.joints:
            if body not in (j.first, j.second):
                continue
            sign = 1.0 if body == j.second else -1.0
            at = point(sol, linkage, j.second, j.name if isinstance(j, Revolute) else j.point)
            f = sign * sol.joint_forces[j.name]
            force += f
            moment += cross(at - g, f) + sign * sol.joint_moments.get(j.name, 0.0)
        inertial = sol.body_mass[i] * sol.com_acceleration[:, i]
        assert np.max(np.abs(force - inertial)) < 1e-10 * force_scale
        length = max(abs(c) for p in linkage.body(body).points.values() for c in p) or 0.05
        rot = sol.body_inertia[i] * sol.angular_acceleration[:, i]
        assert np.max(np.abs(moment - rot)) < 1e-10 * force_scale * length


def test_power_and_momentum_balances(case) -> None:  # type: ignore[no-untyped-def]
    _linkage, _cws, sol = case
    dT = spectral_derivative(sol.kinetic_energy, OMEGA)
    assert np.max(np.abs(dT - sol.driver_power)) < 1e-9 * np.abs(sol.driver_power).max()
    np.testing.assert_allclose(sol.driver_power, sol.driving_torque * OMEGA, rtol=1e-15)
    m = sol.body_mass
    momentum_rate = np.einsum("b,nbk->nk", m, sol.com_acceleration)
    assert np.max(np.abs(sol.shaking_force + momentum_rate)) < 1e-10 * np.abs(momentum_rate).max()
    h_rate = np.einsum("b,nb->n", m, cross(sol.com_position, sol.com_acceleration))
    h_rate += sol.angular_acceleration @ sol.body_inertia
    assert np.max(np.abs(sol.shaking_moment + h_rate)) < 1e-10 * np.abs(h_rate).max()


def test_four_bar_open_branch_above_ground_line() -> None:
    sol = nominal_solution(four_bar_linkage(**FOUR_BAR), OMEGA, THETA)
    crossed = nominal_solution(four_bar_linkage(**FOUR_BAR, branch="crossed"), OMEGA, THETA)
    a, b = sol.poses[:, 1, :2], sol.poses[:, 2, :2]  # coupler origin A, rocker origin O4
    bpt = b + FOUR_BAR["rocker_length"] * np.stack(
        [np.cos(sol.poses[:, 2, 2]), np.sin(sol.poses[:, 2, 2])], -1
    )
    o4 = np.array([FOUR_BAR["ground_length"], 0.0])
    assert bpt[0, 1] > 0.0
    assert np.all(cross(bpt - a, o4 - a) < 0.0)
    # the crossed assembly is the mirror image of the open one run backwards: same force magnitudes
    mirror = (-np.arange(N)) % N
    np.testing.assert_allclose(crossed.force_magnitude("A"), sol.force_magnitude("A")[mirror], rtol=1e-10)


def test_counterweight_lumping_equals_the_equivalent_body() -> None:
    """A crank counterweight equals a crank whose mass, centre of mass and inertia are combined by hand."""
    m2, l2, m, a, b = FOUR_BAR["crank_mass"], FOUR_BAR["crank_length"], 0.08, -0.04, 0.015
    i2 = m2 * l2**2 / 12
    g = np.array([l2 / 2, 0.0])
    p = g + np.array([a, b])
    mt = m2 + m
    gc = (m2 * g + m * p) / mt
    it = i2 + m2 * np.sum((g - gc) ** 2) + m * np.sum((p - gc) ** 2)
    lumped = four_bar_linkage(**{**FOUR_BAR, "crank_mass": mt}, crank_com=tuple(gc), crank_inertia=it)
    with_cw = nominal_solution(four_bar_linkage(**FOUR_BAR), OMEGA, THETA, (_cw(m, a, b, "crank"),))
    by_hand = nominal_solution(lumped, OMEGA, THETA)
    for name in ("O2", "A", "B", "O4"):
        np.testing.assert_allclose(
            with_cw.joint_forces[name], by_hand.joint_forces[name], rtol=0, atol=1e-10 * 500
        )
    np.testing.assert_allclose(with_cw.shaking_moment, by_hand.shaking_moment, rtol=0, atol=1e-10 * 50)


@pytest.mark.parametrize(
    ("name", "joint"),
    [
        ("four-bar counterweights", "A"),
        ("four-bar counterweights", "B"),
        ("four-bar counterweights", "O4"),
        ("inverted slider-crank", "A"),
        ("Watt six-bar", "C"),
        ("Watt six-bar", "O6"),
        ("inclined slider-crank", "O2"),
        ("inclined slider-crank", "B"),
    ],
)
def test_joint_terms_against_finite_differences(name: str, joint: str) -> None:
    """``M_x x'' + h_x = B^T M q''`` with ``q(x, t)`` the assembled positions differentiated numerically; the
    friction factor and slip rate against differences of the relative angle; the driver power against ``dT/dt``
    minus the work rate of the joint force."""
    linkage, cws = CASES[name]
    cm = compile_mechanism(linkage, cws, joint)
    nb = cm.body_mass.size
    n = 3 * nb
    ws = new_workspace(cm, OMEGA, 0.0)
    mdiag = np.repeat(cm.body_mass, 3)
    mdiag[2::3] = cm.body_inertia
    a_body, b_body = cm.joint_bodies[cm.clearance_joint]

    def rel_angle(q: np.ndarray) -> float:
        return (q[3 * b_body + 2] if b_body >= 0 else 0.0) - (q[3 * a_body + 2] if a_body >= 0 else 0.0)

    def q_at(t: float, x: np.ndarray, xd: np.ndarray, rates: bool = False) -> np.ndarray:
        """The assembled positions (with ``rates``: and the kernel's velocities) the call leaves in ``ws``."""
        ok, *_ = joint_terms(cm, t, OMEGA, x[0], x[1], xd[0], xd[1], ws)
        assert ok
        return ws[: 2 * n].copy() if rates else ws[:n].copy()

    rng = np.random.default_rng(11)
    for t in (0.004, 0.021, 0.047):
        x, xd, xdd = rng.uniform(-2e-4, 2e-4, 2), rng.uniform(-0.3, 0.3, 2), rng.uniform(-500, 500, 2)
        ok, m11, m12, m22, hx, hy, gx, gy, slip, ax, ay, _ = joint_terms(cm, t, OMEGA, *x, *xd, ws)
        assert ok and ax == 0.0 and ay == 0.0
        mx = np.array([[m11, m12], [m12, m22]])
        assert m11 > 0 and np.linalg.det(mx) > 0
        force = mx @ xdd + (hx, hy)  # the joint force that gives this offset acceleration
        power = joint_power(cm, OMEGA, *xdd, ws)
        h = 2e-5
        taus = h * np.arange(-2, 3)
        states = np.array([q_at(t + s, x + xd * s + 0.5 * xdd * s * s, xd + xdd * s, True) for s in taus])
        qs, qds = states[:, :n], states[:, n:]
        qd = (qs[0] - 8 * qs[1] + 8 * qs[3] - qs[4]) / (12 * h)
        qdd = (-qs[0] + 16 * qs[1] - 30 * qs[2] + 16 * qs[3] - qs[4]) / (12 * h * h)
        eps = 1e-7
        bcols = []
        for k in range(2):
            dx = np.zeros(2)
            dx[k] = eps
            bcols.append((q_at(t, x + dx, xd) - q_at(t, x - dx, xd)) / (2 * eps))
        bmat = np.array(bcols).T
        generalized = bmat.T @ (mdiag * qdd)
        np.testing.assert_allclose(force, generalized, rtol=0, atol=2e-6 * np.abs(generalized).max())
        g = [rel_angle(bmat[:, k]) for k in range(2)]
        np.testing.assert_allclose((gx, gy), g, rtol=0, atol=1e-6 * max(map(abs, g)))
        assert abs(slip - rel_angle(qd)) < 1e-6 * (abs(slip) + OMEGA)
        # the kernel's velocities against the differences of its positions, then dT/dt by the same stencil
        np.testing.assert_allclose(qds[2], qd, rtol=0, atol=1e-7 * np.abs(qd).max())
        kin = 0.5 * (qds**2 @ mdiag)
        d_kin = (kin[0] - 8 * kin[1] + 8 * kin[3] - kin[4]) / (12 * h)
        assert abs(power - (d_kin - force @ xd)) < 1e-6 * (abs(d_kin) + abs(force @ xd))


def test_joint_terms_at_the_nominal_state_give_the_nominal_reaction() -> None:
    """At x = x' = 0 the bias ``h_x`` is the nominal reaction, and its complex-step time derivative through
    :func:`joint_terms` is the reaction's rate of :func:`joint_load_and_rate`; ``M_x`` is :func:`joint_inertia`."""
    linkage, cws = CASES["four-bar counterweights"]
    for joint in ("A", "B"):
        cm = compile_mechanism(linkage, cws, joint)
        theta = np.array([0.3, 1.7, 4.0])
        load, rate = joint_load_and_rate(linkage, cws, joint, OMEGA, theta)
        inertia = joint_inertia(linkage, cws, joint, theta)
        for k, th in enumerate(theta):
            ws = new_workspace(cm, OMEGA, th / OMEGA)
            h = 1e-30
            ok, m11, m12, m22, hx, hy, *_ = joint_terms(cm, th / OMEGA + 1j * h, OMEGA, 0j, 0j, 0j, 0j, ws)
            assert ok
            scale = np.abs(load).max()
            assert abs(hx.real - load[k, 0]) < 1e-10 * scale and abs(hy.real - load[k, 1]) < 1e-10 * scale
            rscale = np.abs(rate).max()
            assert abs(hx.imag / h - rate[k, 0]) < 1e-8 * rscale
            assert abs(hy.imag / h - rate[k, 1]) < 1e-8 * rscale
            np.testing.assert_allclose([[m11.real, m12.real], [m12.real, m22.real]], inertia[k], rtol=1e-10)


def test_gruebler_and_names_refused() -> None:
    fb = four_bar_linkage(**FOUR_BAR)
    with pytest.raises(ValueError, match="degrees of freedom"):
        Linkage(fb.bodies, fb.joints[:3], fb.driver, fb.ground_points, fb.assembly_guess)
    with pytest.raises(ValueError, match=r"Revolute\('B'\).second = 'rockr' is not a body"):
        Linkage(
            fb.bodies,
            (*fb.joints[:2], Revolute("B", "coupler", "rockr"), fb.joints[3]),
            fb.driver,
            fb.ground_points,
            fb.assembly_guess,
        )
    with pytest.raises(ValueError, match="needs the point 'O4' on 'ground'"):
        Linkage(fb.bodies, fb.joints, fb.driver, {"O2": (0, 0)}, fb.assembly_guess)
    with pytest.raises(
        ValueError, match=r"Driver\.joint = 'A' must be a Revolute between 'ground' and 'crank'"
    ):
        Linkage(fb.bodies, fb.joints, Driver("crank", "A"), fb.ground_points, fb.assembly_guess)
    with pytest.raises(ValueError, match=r"Body\('crank'\).mass = -1"):
        Body("crank", -1.0, 1e-5, {"O2": (0, 0)})
    with pytest.raises(ValueError, match=r"Counterweight\.body = 'slider' is not a moving body"):
        compile_mechanism(fb, (_cw(0.1, 0, 0, "slider"),))
    with pytest.raises(ValueError, match="joint = 'Z' is not a joint"):
        compile_mechanism(fb, (), joint="Z")
    with pytest.raises(ValueError, match="a clearance joint must be a revolute"):
        compile_mechanism(inverted_slider_crank(), (), joint="slide")


def test_assembly_failure_names_the_crank_angle() -> None:
    """Crank, coupler and rocker 0.1 m on a 0.14 m ground: A gets out of reach of the dyad where
    |A - O4| = 0.2 m, i.e. at theta = arccos(-0.371...) = 111.8 deg."""
    bad = four_bar_linkage(**{**FOUR_BAR, "crank_length": 0.1, "coupler_length": 0.1, "rocker_length": 0.1})
    theta = np.radians(np.arange(360.0))
    with pytest.raises(ValueError, match="cannot be assembled at crank angle") as info:
        nominal_solution(bad, OMEGA, theta)
    angle = float(re.search(r"crank angle ([-0-9.]+) deg", str(info.value)).group(1))
    limit = math.degrees(math.acos((0.1**2 + 0.14**2 - 0.2**2) / (2 * 0.1 * 0.14)))
    assert limit < angle <= limit + 1.0
    with pytest.raises(ValueError, match="cannot be assembled"):
        new_workspace(compile_mechanism(bad), OMEGA, np.radians(150.0) / OMEGA)


def test_joint_terms_refuses_a_wild_offset_and_keeps_its_warm_start() -> None:
    """A trial offset of 0.1 m (twice the crank) cannot be assembled near the prediction: ``ok`` is False, the
    outputs NaN, and the work array still gives the same answer as before for the next, sensible call."""
    linkage, cws = CASES["four-bar counterweights"]
    cm = compile_mechanism(linkage, cws, "B")
    ws = new_workspace(cm, OMEGA, 0.01)
    before = joint_terms(cm, 0.01, OMEGA, 1e-4, 0.0, 0.0, 0.0, ws)
    kept = ws.copy()
    wild = joint_terms(cm, 0.01, OMEGA, 0.0, 0.1, 0.0, 0.0, ws)
    assert wild[0] is False and all(np.isnan(v) for v in (wild[1], wild[4], wild[8]))
    np.testing.assert_array_equal(ws, kept)
    again = joint_terms(cm, 0.01, OMEGA, 1e-4, 0.0, 0.0, 0.0, ws)
    assert again[0] and np.allclose(again[1:9], before[1:9], rtol=1e-12, atol=0)
