"""Contact laws: formulas, switching function, restitution of the Lankarani-Nikravesh law."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from clearance_env.contact import (
    LAW_IDS,
    contact_force,
    contact_potential,
    contact_switch,
    kelvin_voigt_normal_force,
    lankarani_nikravesh_normal_force,
    resolve_contact,
)
from clearance_env.params import ContactModel

E = 5e-5


def prm(law: str, **kw: float) -> np.ndarray:
    return resolve_contact(ContactModel(law=law, **kw), E, 0.45).as_array()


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
    fx, fy, fn = contact_force(LAW_IDS["kv"], x[0], x[1], 0.0, 0.0, p, 0.0, True)
    assert fn == pytest.approx(1e8 * 2e-6)
    np.testing.assert_allclose([fx, fy], -fn * x / np.linalg.norm(x))
    assert contact_force(LAW_IDS["kv"], x[0], x[1], 0.0, 0.0, p, 0.0, False) == (0.0, 0.0, 0.0)


def test_eq32_damps_the_tangential_velocity() -> None:
    p = prm("kv-eq32", damping=50.0)
    _fx, fy, fn = contact_force(LAW_IDS["kv-eq32"], E + 1e-6, 0.0, 0.0, 0.2, p, 0.0, True)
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
        psi = contact_switch(LAW_IDS[law], delta, ddot, p, v_imp)
        if law == "kv":
            f = kelvin_voigt_normal_force(delta, ddot, p[1], p[2])
            assert (psi > 0) == (f > 0)
        elif law == "ln":
            f = lankarani_nikravesh_normal_force(delta, ddot, p[1], p[4], p[3], v_imp)
            assert (psi > 0) == (f > 0)
        else:
            assert (psi > 0) == (delta > 0)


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
    assert contact_potential(0, 2e-6, prm("kv")) == pytest.approx(0.5 * 1e8 * 4e-12)
    assert contact_potential(2, 2e-6, prm("ln")) == pytest.approx(1e11 * (2e-6) ** 2.5 / 2.5)
    assert contact_potential(0, -1e-6, prm("kv")) == 0.0
