"""Nominal analysis against physical laws and independent computations."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given

from clearance_env.nominal import (
    bearing_force,
    bearing_force_and_rate,
    coupler_body,
    coupler_terms,
    generalized_inertia,
    nominal_analysis,
)
from clearance_env.params import Scenario, SliderCrank

from .strategies import scenarios

N = 2048


def spectral_derivative(f: np.ndarray, omega: float) -> np.ndarray:
    """Time derivative of a function sampled uniformly over one revolution (exact for band-limited data)."""
    n = f.shape[0]
    k = np.fft.fftfreq(n, d=1.0 / n)
    k[n // 2] = 0.0
    shape = (n,) + (1,) * (f.ndim - 1)
    return omega * np.real(np.fft.ifft(1j * k.reshape(shape) * np.fft.fft(f, axis=0), axis=0))


def cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def loop_closure_positions(sc: Scenario, theta: np.ndarray) -> dict[str, np.ndarray]:
    """Positions of every mass from the loop closure only (no velocity formulas)."""
    m, cw = sc.mechanism, sc.counterweight
    a = m.crank_length * np.stack([np.cos(theta), np.sin(theta)], -1)
    phi = np.arcsin((m.offset - a[:, 1]) / m.coupler_length)
    ex = np.stack([np.cos(phi), np.sin(phi)], -1)
    ey = np.stack([-np.sin(phi), np.cos(phi)], -1)
    g3 = a + 0.5 * m.coupler_length * ex
    return {
        "A": a,
        "G2": 0.5 * a,
        "G3": g3,
        "B": a + m.coupler_length * ex,
        "P": g3 + cw.a * ex + cw.b * ey,
        "phi": phi,
    }


@pytest.fixture(params=["original", "margin-1.4"])
def design(request: pytest.FixtureRequest, designs: dict[str, Scenario]) -> Scenario:
    return designs[request.param]


def test_design_section_6_bearing_force_extremes(paper: Scenario) -> None:
    na = nominal_analysis(paper, n_angles=36000)
    mag = np.linalg.norm(na.bearing_force, axis=1)
    assert mag.max() == pytest.approx(470.5, abs=0.05)
    assert mag.min() == pytest.approx(56.6, abs=0.05)
    assert np.degrees(na.crank_angle[mag.argmin()]) == pytest.approx(299.4, abs=0.05)


def test_power_balance(design: Scenario) -> None:
    """Driving torque * omega = dT/dt (no gravity, no friction, constant omega)."""
    na = nominal_analysis(design, n_angles=N)
    dtdt = spectral_derivative(na.kinetic_energy, design.omega)
    power = na.driving_torque * design.omega
    assert np.max(np.abs(power - dtdt)) < 1e-9 * np.max(np.abs(power))


def test_forces_scale_with_omega_squared(design: Scenario) -> None:
    a = nominal_analysis(design, n_angles=360)
    b = nominal_analysis(design.with_omega(3.0 * design.omega), n_angles=360)
    for name in ("bearing_force", "crank_pivot_force", "slider_pin_force", "shaking_force"):
        np.testing.assert_allclose(getattr(b, name), 9.0 * getattr(a, name), rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(b.driving_torque, 9.0 * a.driving_torque, rtol=1e-12, atol=1e-10)


def test_bearing_force_against_independent_newton_euler(design: Scenario) -> None:
    """Solve the 8 Newton-Euler equations of crank, coupler(+counterweight), slider per angle."""
    m, cw, w = design.mechanism, design.counterweight, design.omega
    th = np.linspace(0, 2 * np.pi, N, endpoint=False)
    pos = loop_closure_positions(design, th)
    acc = {k: spectral_derivative(spectral_derivative(v, w), w) for k, v in pos.items()}
    na = nominal_analysis(design, th)
    # unknowns: F_O (x, y) on crank, F_A (x, y) on coupler from crank, F_B (x, y) on slider from coupler,
    # N on slider from guide, tau on crank
    for i in range(0, N, 7):
        A, B, G3, P = pos["A"][i], pos["B"][i], pos["G3"][i], pos["P"][i]
        K = np.zeros((8, 8))
        rhs = np.zeros(8)
        # crank: F_O - F_A = m2 a_G2; tau + A x (-F_A) = 0
        K[0, [0, 2]] = [1, -1]
        K[1, [1, 3]] = [1, -1]
        rhs[0:2] = m.crank_mass * acc["G2"][i]
        K[2, 2], K[2, 3], K[2, 7] = A[1], -A[0], 1.0
        # coupler + counterweight: F_A - F_B = m3 a_G3 + m a_P; moments about G3
        K[3, [2, 4]] = [1, -1]
        K[4, [3, 5]] = [1, -1]
        rhs[3:5] = m.coupler_mass * acc["G3"][i] + cw.mass * acc["P"][i]
        rA, rB = A - G3, B - G3
        K[5, 2], K[5, 3] = -rA[1], rA[0]
        K[5, 4], K[5, 5] = rB[1], -rB[0]
        rP = P - G3
        rhs[5] = m.coupler_inertia * acc["phi"][i] + cw.mass * (
            rP[0] * acc["P"][i][1] - rP[1] * acc["P"][i][0]
        )
        # slider: F_B + N e_y = m4 a_B
        K[6, 4] = 1.0
        K[7, 5], K[7, 6] = 1.0, 1.0
        rhs[6:8] = m.slider_mass * acc["B"][i]
        x = np.linalg.solve(K, rhs)
        scale = np.linalg.norm(na.bearing_force[i]) + 1.0
        np.testing.assert_allclose(x[2:4], na.bearing_force[i], atol=1e-7 * scale)
        np.testing.assert_allclose(x[0:2], na.crank_pivot_force[i], atol=1e-7 * scale)
        np.testing.assert_allclose(x[4:6], na.slider_pin_force[i], atol=1e-7 * scale)
        assert x[6] == pytest.approx(na.guide_force[i], abs=1e-7 * scale)
        assert x[7] == pytest.approx(na.driving_torque[i], abs=1e-7 * scale)


def test_kinematics_against_loop_closure(design: Scenario) -> None:
    th = np.linspace(0, 2 * np.pi, N, endpoint=False)
    pos = loop_closure_positions(design, th)
    na = nominal_analysis(design, th)
    w = design.omega
    for key, pm in (("B", na.slider), ("G3", na.coupler_com), ("P", na.counterweight), ("G2", na.crank_com)):
        np.testing.assert_allclose(pm.position, pos[key], atol=1e-14)
        np.testing.assert_allclose(pm.velocity, spectral_derivative(pos[key], w), atol=1e-9)
        np.testing.assert_allclose(
            pm.acceleration, spectral_derivative(spectral_derivative(pos[key], w), w), atol=1e-7 * w**2
        )
    np.testing.assert_allclose(na.coupler_angle, pos["phi"], atol=1e-14)
    np.testing.assert_allclose(na.slider.position[:, 1], design.mechanism.offset, atol=1e-15)


def test_shaking_force_and_moment_are_momentum_rates(design: Scenario) -> None:
    """Shaking force = -sum m a; shaking moment about O = -dH_O/dt."""
    m, cw = design.mechanism, design.counterweight
    na = nominal_analysis(design, n_angles=N)
    bodies = [(m.crank_mass, na.crank_com), (m.coupler_mass, na.coupler_com), (cw.mass, na.counterweight)]
    total = sum(mass * p.acceleration for mass, p in bodies)
    total = total + m.slider_mass * na.slider.acceleration
    np.testing.assert_allclose(na.shaking_force, -total, atol=1e-9 * np.abs(total).max())
    h = (
        m.crank_inertia * design.omega
        + m.coupler_inertia * na.coupler_angular_velocity
        + sum(mass * cross2(p.position, p.velocity) for mass, p in bodies)
        + m.slider_mass * cross2(na.slider.position, na.slider.velocity)
    )
    dh = spectral_derivative(h, design.omega)
    np.testing.assert_allclose(na.shaking_moment, -dh, atol=1e-8 * np.abs(dh).max())


def test_symmetry_of_centred_mechanism() -> None:
    """Zero offset, no counterweight: the force at -theta mirrors the force at theta about the x axis."""
    sc = Scenario(mechanism=SliderCrank(offset=0.0))
    th = np.linspace(0.1, 3.0, 25)
    f, g = bearing_force(sc, th), bearing_force(sc, -th)
    np.testing.assert_allclose(g[:, 0], f[:, 0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(g[:, 1], -f[:, 1], rtol=1e-12, atol=1e-12)


def kinetic_energy_fd(sc: Scenario, q: np.ndarray, qdot: np.ndarray, h: float = 1e-6) -> float:
    """T of coupler + counterweight + slider with velocities from central differences of positions."""
    m, cw = sc.mechanism, sc.counterweight

    def positions(qq: np.ndarray) -> tuple[np.ndarray, ...]:
        phi = np.arcsin((m.offset - qq[1]) / m.coupler_length)
        ex, ey = np.array([np.cos(phi), np.sin(phi)]), np.array([-np.sin(phi), np.cos(phi)])
        g3 = qq + 0.5 * m.coupler_length * ex
        return g3, g3 + cw.a * ex + cw.b * ey, qq + m.coupler_length * ex, np.array([phi])

    plus, minus = positions(q + h * qdot), positions(q - h * qdot)
    v = [(p - n) / (2 * h) for p, n in zip(plus, minus, strict=True)]
    return 0.5 * (
        m.coupler_mass * v[0] @ v[0]
        + cw.mass * v[1] @ v[1]
        + m.slider_mass * v[2][0] ** 2
        + m.coupler_inertia * v[3][0] ** 2
    )


def test_generalized_inertia_is_hessian_of_kinetic_energy(design: Scenario) -> None:
    th = np.linspace(0, 2 * np.pi, 13, endpoint=False)
    mass = generalized_inertia(design, th)
    l2 = design.mechanism.crank_length
    for k, t in enumerate(th):
        q = l2 * np.array([np.cos(t), np.sin(t)])
        hess = np.empty((2, 2))
        e = np.eye(2)
        for i in range(2):
            for j in range(2):  # polarization of the quadratic form T = 1/2 qd^T M qd
                hess[i, j] = (
                    kinetic_energy_fd(design, q, e[i] + e[j]) - kinetic_energy_fd(design, q, e[i] - e[j])
                ) / 2.0
        np.testing.assert_allclose(mass[k], hess, rtol=1e-7, atol=1e-9)


def test_bias_force_from_lagrange_equations(design: Scenario) -> None:
    """h = dM/dt qd - 1/2 d(qd^T M qd)/dq, with M differentiated by finite differences."""
    body = coupler_body(design.mechanism, design.counterweight)
    rng = np.random.default_rng(0)
    for _ in range(10):
        qy, v = rng.uniform(-0.05, 0.05), rng.normal(size=2)
        _, _, _, hx, hy = coupler_terms(qy, v[1], *body.as_tuple())
        d = 1e-6

        def mat(y: float) -> np.ndarray:
            m11, m12, m22, _, _ = coupler_terms(y, 0.0, *body.as_tuple())
            return np.array([[m11, m12], [m12, m22]])

        dm = (mat(qy + d) - mat(qy - d)) / (2 * d)  # dM/dq_y (M does not depend on q_x)
        expected = dm @ v * v[1] - 0.5 * np.array([0.0, v @ dm @ v])
        np.testing.assert_allclose([hx, hy], expected, rtol=1e-6, atol=1e-9)


def test_force_rate_is_time_derivative(design: Scenario) -> None:
    th = np.linspace(0, 2 * np.pi, N, endpoint=False)
    r, rdot = bearing_force_and_rate(design, th)
    np.testing.assert_allclose(r, bearing_force(design, th), rtol=1e-14, atol=1e-12)
    np.testing.assert_allclose(rdot, spectral_derivative(r, design.omega), atol=1e-8 * np.abs(rdot).max())


def test_bad_angles() -> None:
    from clearance_env.params import preset

    with pytest.raises(ValueError, match="finite"):
        nominal_analysis(preset(), [0.0, np.nan])
    with pytest.raises(ValueError, match="1-D"):
        bearing_force(preset(), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="n_angles"):
        nominal_analysis(preset(), n_angles=1)


@given(scenarios())
def test_properties_over_valid_parameters(sc: Scenario) -> None:
    na = nominal_analysis(sc, n_angles=360)
    for name in ("bearing_force", "driving_torque", "shaking_force", "shaking_moment", "kinetic_energy"):
        assert np.all(np.isfinite(getattr(na, name))), name
    mass = na.generalized_inertia
    np.testing.assert_array_equal(mass, np.swapaxes(mass, 1, 2))
    assert np.all(np.linalg.eigvalsh(mass) > 0.0)
    assert np.all((na.mohr.eccentricity >= 0.0) & (na.mohr.eccentricity < 1.0))
