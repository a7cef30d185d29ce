"""The four-bar's closed forms: Newton-Euler and the power balance of the nominal analysis, the generalized inertia
at A against the kinetic energy, the bias against Lagrange's equations and the nominal pin force, the branches'
mirror symmetry, numba and complex inputs."""

from __future__ import annotations

from dataclasses import replace

import numba
import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from clearance_env.mechanism.four_bar import (
    four_bar_closed,
    four_bar_dyad,
    four_bar_nominal,
    four_bar_pin_force_and_rate,
    four_bar_terms,
    lumped_bodies,
)
from clearance_env.params import Counterweight, FourBar

OMEGA = 100.0
THETA = np.linspace(0.0, 2.0 * np.pi, 72, endpoint=False) + 0.013

# Off-centre centres of mass and a counterweight on every body, so that no term vanishes by symmetry.
SKEWED = FourBar(crank_com=(0.02, 0.004), coupler_com=(0.07, -0.01), rocker_com=(0.05, 0.008))
WEIGHTS = (
    Counterweight(0.05, -0.03, 0.01, body="crank"),
    Counterweight(0.12, -0.05, 0.02),
    Counterweight(0.08, 0.02, -0.015, body="rocker"),
)
CASES = [(FourBar(), ()), (SKEWED, WEIGHTS), (replace(SKEWED, branch="crossed"), WEIGHTS)]
IDS = ["example", "skewed+weights", "crossed"]


def _stencil(f, theta: np.ndarray, h: float = 1e-3) -> np.ndarray:
    """d f / d theta by the 5-point central difference (error ~ h^4 f^(5) / 30)."""
    return (f(theta - 2 * h) - 8 * f(theta - h) + 8 * f(theta + h) - f(theta + 2 * h)) / (12 * h)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


@pytest.mark.parametrize(("fb", "cws"), CASES, ids=IDS)
def test_kinematics_are_the_derivatives_of_the_positions(fb: FourBar, cws: tuple) -> None:
    """Velocities and accelerations of B and of the centres of mass equal the theta-derivatives of positions."""
    res = four_bar_nominal(fb, cws, OMEGA, THETA)

    def positions(th: np.ndarray) -> np.ndarray:
        r = four_bar_nominal(fb, cws, OMEGA, th)
        return np.stack([r.pin_b.position, *(g.position for g in r.com)], 1)

    def velocities(th: np.ndarray) -> np.ndarray:
        r = four_bar_nominal(fb, cws, OMEGA, th)
        return np.stack([r.pin_b.velocity, *(g.velocity for g in r.com)], 1)

    vel = np.stack([res.pin_b.velocity, *(g.velocity for g in res.com)], 1)
    acc = np.stack([res.pin_b.acceleration, *(g.acceleration for g in res.com)], 1)
    np.testing.assert_allclose(vel, OMEGA * _stencil(positions, THETA), atol=1e-9 * np.abs(vel).max())
    np.testing.assert_allclose(acc, OMEGA * _stencil(velocities, THETA), atol=1e-8 * np.abs(acc).max())
    # loop closure: |B - A| = l3, |B - O4| = l4
    b = res.pin_b.position
    np.testing.assert_allclose(np.hypot(*(b - res.pin_a.position).T), fb.coupler_length, rtol=1e-13)
    np.testing.assert_allclose(np.hypot(b[:, 0] - fb.ground_length, b[:, 1]), fb.rocker_length, rtol=1e-13)


@pytest.mark.parametrize(("fb", "cws"), CASES, ids=IDS)
def test_newton_euler_per_link(fb: FourBar, cws: tuple) -> None:
    """Each link's force and moment (about its centre of mass) balance with the reported joint forces, under the
    convention 'force on the second body from the first'."""
    r = four_bar_nominal(fb, cws, OMEGA, THETA)
    crank, coupler, rocker = lumped_bodies(fb, cws)
    f = r.joint_forces
    a, b = r.pin_a.position, r.pin_b.position
    o2, o4 = np.zeros_like(a), np.tile([fb.ground_length, 0.0], (a.shape[0], 1))
    g2, g3, g4 = r.com
    scale = np.abs(f["A"]).max()
    tol = dict(atol=1e-11 * scale)
    # crank: +F_O2 at O2, -F_A at A, the motor torque; no angular acceleration
    np.testing.assert_allclose(f["O2"] - f["A"], crank.mass * g2.acceleration, **tol)
    moment2 = _cross(o2 - g2.position, f["O2"]) - _cross(a - g2.position, f["A"]) + r.driving_torque
    np.testing.assert_allclose(moment2, 0.0, atol=1e-11 * scale * fb.crank_length)
    # coupler: +F_A at A, -F_B at B
    np.testing.assert_allclose(f["A"] - f["B"], coupler.mass * g3.acceleration, **tol)
    moment3 = _cross(a - g3.position, f["A"]) - _cross(b - g3.position, f["B"])
    alpha = r.angular_acceleration
    np.testing.assert_allclose(moment3, coupler.inertia * alpha[:, 1], atol=1e-11 * scale * fb.coupler_length)
    # rocker: +F_B at B, +F_O4 at O4
    np.testing.assert_allclose(f["B"] + f["O4"], rocker.mass * g4.acceleration, **tol)
    moment4 = _cross(b - g4.position, f["B"]) + _cross(o4 - g4.position, f["O4"])
    np.testing.assert_allclose(moment4, rocker.inertia * alpha[:, 2], atol=1e-11 * scale * fb.rocker_length)


@pytest.mark.parametrize(("fb", "cws"), CASES, ids=IDS)
def test_power_balance_and_shaking_from_momentum(fb: FourBar, cws: tuple) -> None:
    """tau omega = dT/dt; the shaking force is minus the rate of linear momentum, the shaking moment minus the
    rate of angular momentum about O2 (both from theta-derivatives of the positions and kinetic energy)."""
    r = four_bar_nominal(fb, cws, OMEGA, THETA)
    bodies = lumped_bodies(fb, cws)
    power = r.driving_torque * OMEGA
    dT = OMEGA * _stencil(lambda th: four_bar_nominal(fb, cws, OMEGA, th).kinetic_energy, THETA)
    np.testing.assert_allclose(power, dT, atol=1e-9 * np.abs(power).max())
    assert np.abs(power).max() > 1.0  # the balance is not trivially 0 = 0

    def momentum(th: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = four_bar_nominal(fb, cws, OMEGA, th)
        lin = sum(body.mass * g.velocity for body, g in zip(bodies, s.com, strict=True))
        ang = sum(
            body.mass * _cross(g.position, g.velocity) + body.inertia * s.angular_velocity[:, i]
            for i, (body, g) in enumerate(zip(bodies, s.com, strict=True))
        )
        return lin, ang

    dlin = OMEGA * _stencil(lambda th: momentum(th)[0], THETA)
    dang = OMEGA * _stencil(lambda th: momentum(th)[1], THETA)
    np.testing.assert_allclose(r.shaking_force, -dlin, atol=1e-9 * np.abs(dlin).max())
    np.testing.assert_allclose(r.shaking_moment, -dang, atol=1e-9 * np.abs(dang).max())


def _dyad_kinetic_energy(fb: FourBar, cws: tuple, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
    """Kinetic energy of coupler + rocker (with counterweights) for journal centre q moving at q', from the
    positions alone: velocities by the complex step of the dyad's closure in the direction q'."""
    _, coupler, rocker = lumped_bodies(fb, cws)
    l3, l4, l1, sigma = fb.coupler_length, fb.rocker_length, fb.ground_length, fb.sigma
    step = 1e-30
    z = q + 1j * step * qdot
    ux, uy, wx, wy, _ = four_bar_dyad(z[..., 0], z[..., 1], l3, l4, l1, sigma)
    c3, s3 = ux / l3, uy / l3
    gx = z[..., 0] + coupler.com_x * c3 - coupler.com_y * s3
    gy = z[..., 1] + coupler.com_x * s3 + coupler.com_y * c3
    vgx, vgy = gx.imag / step, gy.imag / step
    phid = (ux.real * uy.imag - uy.real * ux.imag) / step / l3**2
    psid = (wx.real * wy.imag - wy.real * wx.imag) / step / l4**2
    return 0.5 * (
        coupler.mass * (vgx**2 + vgy**2) + coupler.inertia * phid**2 + rocker.inertia_origin * psid**2
    )


@pytest.mark.parametrize(("fb", "cws"), CASES, ids=IDS)
@pytest.mark.parametrize("offset", [(0.0, 0.0), (3e-4, -2e-4), (-0.004, 0.006)])
def test_generalized_inertia_is_the_kinetic_energy_form(fb: FourBar, cws: tuple, offset: tuple) -> None:
    """M(q) of four_bar_terms equals the quadratic form of T (polarization), at x = 0 and off it."""
    q = fb.crank_length * np.stack([np.cos(THETA), np.sin(THETA)], -1) + np.array(offset)
    closed = four_bar_closed(fb, cws)
    zeros = np.zeros(THETA.size)
    m11, m12, m22, *_ = four_bar_terms(q[:, 0], q[:, 1], zeros, zeros, *closed[1:])
    e1, e2 = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    t1 = _dyad_kinetic_energy(fb, cws, q, np.broadcast_to(e1, q.shape))
    t2 = _dyad_kinetic_energy(fb, cws, q, np.broadcast_to(e2, q.shape))
    t12 = _dyad_kinetic_energy(fb, cws, q, np.broadcast_to(e1 + e2, q.shape))
    scale = np.abs(m22).max()
    np.testing.assert_allclose(m11, 2 * t1, atol=1e-12 * scale)
    np.testing.assert_allclose(m22, 2 * t2, atol=1e-12 * scale)
    np.testing.assert_allclose(m12, t12 - t1 - t2, atol=1e-12 * scale)
    # positive definite (two masses at least)
    assert np.all(m11 > 0) and np.all(m11 * m22 - m12**2 > 0)


@pytest.mark.parametrize(("fb", "cws"), CASES, ids=IDS)
def test_bias_satisfies_lagranges_equations_off_nominal(
    fb: FourBar, cws: tuple, rng: np.random.Generator
) -> None:
    """h = (dM/dt) q' - 1/2 q'^T (dM/dq) q' (Lagrange with M(q)), dM/dq by the complex step, at random journal
    positions within 5 mm of the crank pin and random velocities."""
    n = 40
    th = rng.uniform(0, 2 * np.pi, n)
    q = fb.crank_length * np.stack([np.cos(th), np.sin(th)], -1) + rng.uniform(-5e-3, 5e-3, (n, 2))
    v = rng.uniform(-6.0, 6.0, (n, 2))
    closed = four_bar_closed(fb, cws)
    step = 1e-30
    dm = []
    for k in range(2):
        z = q.astype(complex)
        z[:, k] += 1j * step
        zeros = np.zeros(n)
        m11, m12, m22, *_ = four_bar_terms(z[:, 0], z[:, 1], zeros, zeros, *closed[1:])
        dm.append(np.stack([np.stack([m11, m12], -1), np.stack([m12, m22], -1)], -2).imag / step)
    dmdt = dm[0] * v[:, 0, None, None] + dm[1] * v[:, 1, None, None]
    expected = np.einsum("nij,nj->ni", dmdt, v) - 0.5 * np.stack(
        [np.einsum("ni,nij,nj->n", v, dm[k], v) for k in range(2)], -1
    )
    *_, hx, hy, _, _ = four_bar_terms(q[:, 0], q[:, 1], v[:, 0], v[:, 1], *closed[1:])
    np.testing.assert_allclose(np.stack([hx, hy], -1), expected, atol=1e-10 * np.abs(expected).max())


@pytest.mark.parametrize(("fb", "cws"), CASES, ids=IDS)
def test_bias_and_inertia_give_the_nominal_pin_force(fb: FourBar, cws: tuple) -> None:
    """At x = 0, M p'' + h is the force at A on the coupler from the crank that Newton-Euler gives; (j_x, j_y)
    maps the journal velocity onto the coupler's angular velocity."""
    r = four_bar_nominal(fb, cws, OMEGA, THETA)
    p = r.pin_a
    closed = four_bar_closed(fb, cws)
    m11, m12, m22, hx, hy, jx, jy = four_bar_terms(
        p.position[:, 0], p.position[:, 1], p.velocity[:, 0], p.velocity[:, 1], *closed[1:]
    )
    a = p.acceleration
    force = np.stack([m11 * a[:, 0] + m12 * a[:, 1] + hx, m12 * a[:, 0] + m22 * a[:, 1] + hy], -1)
    np.testing.assert_allclose(force, r.joint_forces["A"], atol=1e-12 * np.abs(force).max())
    np.testing.assert_allclose(
        jx * p.velocity[:, 0] + jy * p.velocity[:, 1], r.angular_velocity[:, 1], rtol=1e-12
    )
    np.testing.assert_allclose(r.generalized_inertia[:, 0, 1], m12)


def _mirror(fb: FourBar) -> FourBar:
    flip = {
        f"{b}_com": (getattr(fb, f"{b}_com")[0], -getattr(fb, f"{b}_com")[1])
        for b in ("crank", "coupler", "rocker")
    }
    return replace(fb, branch="crossed" if fb.branch == "open" else "open", **flip)


def test_branches_are_mirror_images() -> None:
    """The crossed four-bar at theta is the open one at -theta mirrored in the line O2-O4 (centres of mass and
    counterweights mirrored too): forces mirror, torques and moments change sign, energies are equal (the
    constant-speed dynamics is even in omega)."""
    open_ = SKEWED
    mirror_cws = tuple(replace(cw, b=-cw.b) for cw in WEIGHTS)
    r = four_bar_nominal(open_, WEIGHTS, OMEGA, THETA)
    m = four_bar_nominal(_mirror(open_), mirror_cws, OMEGA, -THETA)
    s = np.array([1.0, -1.0])
    np.testing.assert_allclose(m.pin_b.position, r.pin_b.position * s, atol=1e-15)
    for name in ("O2", "A", "B", "O4"):
        np.testing.assert_allclose(m.joint_forces[name], r.joint_forces[name] * s, atol=1e-12 * 500)
    np.testing.assert_allclose(m.driving_torque, -r.driving_torque, atol=1e-12 * 50)
    np.testing.assert_allclose(m.shaking_moment, -r.shaking_moment, atol=1e-12 * 50)
    np.testing.assert_allclose(m.kinetic_energy, r.kinetic_energy, rtol=1e-13)
    sms = np.array([[1.0, -1.0], [-1.0, 1.0]])
    np.testing.assert_allclose(m.generalized_inertia, r.generalized_inertia * sms, atol=1e-14)
    # and the open branch puts B above the ground line O2-O4 at theta = 0, the crossed one below
    assert four_bar_nominal(FourBar(), (), OMEGA, [0.0]).pin_b.position[0, 1] > 0
    assert four_bar_nominal(FourBar(branch="crossed"), (), OMEGA, [0.0]).pin_b.position[0, 1] < 0


def test_counterweights_lump_into_their_bodies() -> None:
    """A counterweight on the rocker is the same as a rocker with the lumped mass, centre of mass and inertia."""
    cw = Counterweight(0.2, 0.03, -0.02, body="rocker")
    fb = FourBar()
    lumped = lumped_bodies(fb, (cw,))[2]
    m, (cx, cy) = fb.rocker_mass, fb.rocker_com
    px, py = cx + cw.a, cy + cw.b
    assert lumped.mass == pytest.approx(m + cw.mass, rel=1e-15)
    assert lumped.com_x == pytest.approx((m * cx + cw.mass * px) / (m + cw.mass), rel=1e-14)
    equivalent = replace(
        fb, rocker_mass=lumped.mass, rocker_com=(lumped.com_x, lumped.com_y), rocker_inertia=lumped.inertia
    )
    a = four_bar_nominal(fb, (cw,), OMEGA, THETA)
    b = four_bar_nominal(equivalent, (), OMEGA, THETA)
    for name in ("O2", "A", "B", "O4"):
        np.testing.assert_allclose(a.joint_forces[name], b.joint_forces[name], rtol=1e-12, atol=1e-12)
    # the parallel-axis theorem about O4: I_O4 = I_rocker + m |c|^2 + m_cw |p|^2
    assert lumped.inertia_origin == pytest.approx(
        fb.rocker_inertia + m * (cx * cx + cy * cy) + cw.mass * (px * px + py * py), rel=1e-13
    )
    # counterweights on the crank change neither M nor h at A (the crank is prescribed)
    np.testing.assert_array_equal(
        four_bar_closed(fb, (Counterweight(1.0, 0.01, body="crank"),)), four_bar_closed(fb, ())
    )


def test_terms_compile_in_numba_and_take_complex_input() -> None:
    fb = SKEWED
    closed = four_bar_closed(fb, WEIGHTS)
    jitted = numba.njit(four_bar_terms)
    args = (0.03, 0.04, -2.0, 3.0, *closed[1:])
    np.testing.assert_allclose(jitted(*args), four_bar_terms(*args), rtol=1e-14)
    z = four_bar_terms(0.03 + 1e-30j, 0.04, -2.0, 3.0, *closed[1:])
    assert all(isinstance(value, complex) for value in z)
    # outside the assembly (the journal farther than l3 + l4 from O4) the terms are NaN, never a wrong number
    with np.errstate(invalid="ignore"):
        far = four_bar_terms(-0.2, 0.0, 0.0, 0.0, *closed[1:])
    assert all(np.isnan(value) for value in far)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (
            lambda: four_bar_nominal(FourBar(), (Counterweight(body="slider"),), OMEGA, THETA),
            r"counterweights\[0\]\.body",
        ),
        (lambda: four_bar_nominal(FourBar(), (), -1.0, THETA), "omega"),
        (lambda: four_bar_nominal(FourBar(), (), OMEGA, [[0.0]]), "theta"),
        (lambda: four_bar_nominal(FourBar(), (), OMEGA, [np.nan]), "theta"),
        (lambda: lumped_bodies("four-bar"), "FourBar"),
    ],
)
def test_refusals(call, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        call()


@pytest.mark.parametrize(("fb", "cws"), CASES, ids=IDS)
def test_pin_force_and_its_exact_rate(fb: FourBar, cws: tuple) -> None:
    """R equals the Newton-Euler force at A; dR/dt (complex step) equals omega dR/dtheta (5-point stencil)."""
    force, rate = four_bar_pin_force_and_rate(fb, cws, OMEGA, THETA)
    np.testing.assert_allclose(
        force, four_bar_nominal(fb, cws, OMEGA, THETA).joint_forces["A"], atol=1e-12 * 600
    )
    fd = OMEGA * _stencil(lambda th: four_bar_nominal(fb, cws, OMEGA, th).joint_forces["A"], THETA)
    np.testing.assert_allclose(rate, fd, atol=1e-8 * np.abs(rate).max())


@st.composite
def _four_bars(draw) -> FourBar:  # type: ignore[no-untyped-def]
    lengths = {
        "crank_length": draw(st.floats(0.02, 0.08)),
        "coupler_length": draw(st.floats(0.05, 0.3)),
        "rocker_length": draw(st.floats(0.05, 0.3)),
        "ground_length": draw(st.floats(0.05, 0.3)),
    }
    coms = {
        f"{b}_com": (draw(st.floats(-0.05, 0.1)), draw(st.floats(-0.03, 0.03)))
        for b in ("crank", "coupler", "rocker")
    }
    try:
        return FourBar(**lengths, **coms, branch=draw(st.sampled_from(["open", "crossed"])))
    except ValueError:
        assume(False)
        raise


@given(fb=_four_bars())
def test_any_accepted_four_bar_balances_power_and_agrees_with_lagrange(fb: FourBar) -> None:
    """Over random crank-rockers that pass the validation: tau omega = dT/dt, M p'' + h = the Newton-Euler pin
    force, and the transmission angle stays inside the validated band at every sampled angle."""
    th = np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False)
    r = four_bar_nominal(fb, (), OMEGA, th)
    dT = OMEGA * _stencil(lambda x: four_bar_nominal(fb, (), OMEGA, x).kinetic_energy, th)
    np.testing.assert_allclose(r.driving_torque * OMEGA, dT, atol=1e-8 * np.abs(dT).max())
    force, _ = four_bar_pin_force_and_rate(fb, (), OMEGA, th)
    np.testing.assert_allclose(force, r.joint_forces["A"], atol=1e-11 * np.abs(force).max())
    lo, hi = fb.transmission_angle_range
    assert np.all(r.transmission_angle >= lo - 1e-12) and np.all(r.transmission_angle <= hi + 1e-12)
    assert np.degrees(lo) >= 20.0 - 1e-9 and np.degrees(hi) <= 160.0 + 1e-9
