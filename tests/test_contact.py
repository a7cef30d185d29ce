"""Contact laws: the table, formulas, switching function, friction, restitution of the Lankarani-Nikravesh law."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from clearance_env.contact import (
    ADHESIVE,
    CONTACT_LAWS,
    ContactParams,
    contact_force,
    contact_law,
    contact_potential,
    contact_switch,
    contact_switch_sign,
    kelvin_voigt_normal_force,
    lankarani_nikravesh_normal_force,
    resolve_contact,
)
from clearance_env.params import ContactModel

E = 5e-5


def prm(law: str, pin_radius: float = 0.0, **kw: float) -> ContactParams:
    return resolve_contact(ContactModel(law=law, **kw), E, 0.45, pin_radius).params


def test_the_table_names_every_law_once_with_its_properties() -> None:
    assert tuple(CONTACT_LAWS) == ("kv", "kv-eq32", "ln")
    assert sorted(c.law_id for c in CONTACT_LAWS.values()) == [0, 1, 2]
    assert ADHESIVE == (False, True, False)  # only the literal eq. (32) law can pull
    assert CONTACT_LAWS["kv-eq32"].damps_tangential and not CONTACT_LAWS["kv"].damps_tangential
    assert ContactModel(law="ln").stiffness == CONTACT_LAWS["ln"].default_stiffness == 1e11
    assert contact_law("kv").linearized_stiffness(1e8, 1.5, 300.0) == 1e8
    with pytest.raises(ValueError, match="allowed"):
        contact_law("hertz")


def test_hertzian_linearized_stiffness_is_the_tangent_at_the_static_penetration() -> None:
    k, n, f = 1e11, 1.5, 250.0
    delta = (f / k) ** (1 / n)
    tangent = (k * (delta * (1 + 1e-6)) ** n - k * (delta * (1 - 1e-6)) ** n) / (2e-6 * delta)
    assert contact_law("ln").linearized_stiffness(k, n, f) == pytest.approx(tangent, rel=1e-8)


def test_default_damping_from_effective_mass() -> None:
    c = resolve_contact(ContactModel(), E, 0.45)
    assert c.damping == pytest.approx(2 * 0.1 * math.sqrt(1e8 * 0.45))
    assert resolve_contact(ContactModel(damping=7.0), E, 0.45).damping == 7.0
    with pytest.raises(ValueError, match="effective_mass"):
        resolve_contact(ContactModel(), E, 0.0)


def test_kelvin_voigt_formula_and_no_tension() -> None:
    assert kelvin_voigt_normal_force(1e-6, 0.01, 1e8, 100.0) == pytest.approx(100.0 + 1.0)
    assert kelvin_voigt_normal_force(1e-6, -2.0, 1e8, 100.0) == 0.0  # would pull: cut off
    assert kelvin_voigt_normal_force(-1e-6, 5.0, 1e8, 100.0) == 0.0


def test_contact_force_vector_points_towards_centring() -> None:
    p = prm("kv")
    x = np.array([E + 2e-6, 0.0]) @ np.array([[0.6, 0.8], [-0.8, 0.6]])
    fx, fy, fn, ft = contact_force(x[0], x[1], 0.0, 0.0, p, 0.0, True, 0.0)
    assert fn == pytest.approx(1e8 * 2e-6) and ft == 0.0
    np.testing.assert_allclose([fx, fy], -fn * x / np.linalg.norm(x))
    assert contact_force(x[0], x[1], 0.0, 0.0, p, 0.0, False, 0.0) == (0.0, 0.0, 0.0, 0.0)


def test_eq32_damps_the_tangential_velocity() -> None:
    p = prm("kv-eq32", damping=50.0)
    _fx, fy, fn, _ft = contact_force(E + 1e-6, 0.0, 0.0, 0.2, p, 0.0, True, 0.0)
    assert fn == pytest.approx(1e8 * 1e-6)
    assert fy == pytest.approx(-50.0 * 0.2)  # viscous, opposite to the tangential relative velocity


@pytest.mark.parametrize("law", ["kv", "kv-eq32", "ln"])
def test_switch_positive_exactly_when_force_active(law: str) -> None:
    p = prm(law)
    rng = np.random.default_rng(1)
    for _ in range(400):
        delta = rng.uniform(-1e-6, 3e-6)
        ddot = rng.normal(scale=0.5)
        v_imp = 0.3
        psi = contact_switch(delta, ddot, p, v_imp)
        if law == "kv":
            f = kelvin_voigt_normal_force(delta, ddot, p.stiffness, p.damping)
            assert (psi > 0) == (f > 0)
        elif law == "ln":
            f = lankarani_nikravesh_normal_force(delta, ddot, p.stiffness, p.exponent, p.restitution, v_imp)
            assert (psi > 0) == (f > 0)
        else:
            assert (psi > 0) == (delta > 0)


@pytest.mark.parametrize("law", ["kv", "kv-eq32", "ln"])
def test_switch_sign_has_the_sign_of_the_switching_function(law: str) -> None:
    """The integrators' division-free mode check agrees with psi everywhere, at grazing and switching states too."""
    p = prm(law)
    rng = np.random.default_rng(2)
    deltas = np.concatenate([rng.uniform(-1e-6, 3e-6, 300), [0.0, -0.0, 1e-300, -1e-300, 5e-324]])
    for delta in deltas:
        for ddot in (rng.normal(scale=0.5), 0.0, -delta * p.stiffness / max(p.damping, 1e-300)):
            for v_imp in (0.3, 0.0):
                psi = contact_switch(delta, ddot, p, v_imp)
                sign = contact_switch_sign(delta, ddot, p, v_imp)
                assert (psi > 0.0) == (sign > 0.0) and (psi <= 0.0) == (sign <= 0.0), (delta, ddot, v_imp)


@pytest.mark.parametrize("restitution", [0.9, 0.95, 0.99])
def test_lankarani_nikravesh_restitution(restitution: float) -> None:
    """A mass hitting the LN contact rebounds with the coefficient of restitution (to 2 %).

    LN's damping term is derived for c_r near 1: at c_r = 0.7 the same computation rebounds at 0.80
    (the law under-dissipates), a known limitation, documented rather than tested.
    """
    m, k, n, v0 = 0.45, 1e11, 1.5, 0.2

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        f = lankarani_nikravesh_normal_force(y[0], y[1], k, n, restitution, v0)
        return [y[1], -f / m]

    def leave(_t: float, y: np.ndarray) -> float:
        return y[0] if y[1] < 0 else 1.0

    leave.terminal, leave.direction = True, -1
    sol = solve_ivp(rhs, (0, 1e-2), [0.0, v0], events=leave, rtol=1e-11, atol=1e-15, max_step=1e-6)
    v_out = -sol.y_events[0][0][1]
    assert v_out / v0 == pytest.approx(restitution, abs=0.02)


def test_potential() -> None:
    assert contact_potential(2e-6, prm("kv")) == pytest.approx(0.5 * 1e8 * 4e-12)
    assert contact_potential(2e-6, prm("ln")) == pytest.approx(1e11 * (2e-6) ** 2.5 / 2.5)
    assert contact_potential(-1e-6, prm("kv")) == 0.0


@pytest.mark.parametrize("law", ["kv", "ln"])
def test_friction_opposes_the_sliding_velocity_and_saturates_at_mu_fn(law: str) -> None:
    """Regularized Coulomb: F_t = -mu F_n v_t / sqrt(v_t^2 + v_eps^2), along t = (-n_y, n_x)."""
    mu, v_eps = 0.2, 1e-3
    p = prm(law, pin_radius=0.005, friction=mu, friction_velocity=v_eps)
    x = (E + 2e-6) * np.array([0.6, 0.8])
    n, t = x / np.linalg.norm(x), np.array([-0.8, 0.6])
    for vt_journal, slip in ((0.3, 0.0), (-0.3, 0.0), (0.0, 0.05), (2e-4, 0.0), (0.0, -1.0)):
        xd = vt_journal * t
        fx, fy, fn, ft = contact_force(x[0], x[1], xd[0], xd[1], p, 0.5, True, slip)
        vt = vt_journal + slip
        assert ft == pytest.approx(-mu * fn * vt / math.hypot(vt, v_eps), rel=1e-12)
        assert np.dot([fx, fy], t) == pytest.approx(ft, rel=1e-12)
        assert np.dot([fx, fy], n) == pytest.approx(-fn, rel=1e-12)
        assert abs(ft) <= mu * fn
    _, _, fn0, ft0 = contact_force(x[0], x[1], 0.0, 0.0, prm(law), 0.5, True, 1.0)
    assert ft0 == 0.0 and fn0 == pytest.approx(fn)  # no friction: the slip changes nothing
