"""The general (kind 0) path on the four-bar description against the four-bar's closed form (kind 2).

The closed form (:mod:`clearance_env.mechanism.four_bar`) closes the coupler-rocker dyad by two-circle intersection
and writes Haines' inertia in the journal's absolute coordinates; the general path solves the absolute-coordinate
constraints by Newton. They must agree to 1e-10 relative.
"""

from __future__ import annotations

import numpy as np
import pytest

from clearance_env.mechanism.analysis import joint_inertia, joint_load_and_rate, nominal_solution
from clearance_env.mechanism.compiled import KIND_FOUR_BAR, KIND_GENERAL, compile_mechanism
from clearance_env.mechanism.factories import four_bar_linkage
from clearance_env.mechanism.four_bar import four_bar_nominal
from clearance_env.mechanism.general import joint_terms, new_workspace
from clearance_env.params import Counterweight, FourBar

TOL = 1e-10
THETA = np.linspace(0.0, 2.0 * np.pi, 720, endpoint=False)
CASES = {
    "example": (FourBar(), (), 100.0),
    "crossed, counterweights": (
        FourBar(branch="crossed", coupler_com=(0.08, 0.01), rocker_inertia=7e-4),
        (
            Counterweight(0.1, -0.04, 0.02, body="coupler"),
            Counterweight(0.05, 0.01, -0.01, body="crank"),
            Counterweight(0.2, -0.03, 0.01, body="rocker"),
        ),
        150.0,
    ),
}


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


@pytest.fixture(params=sorted(CASES))
def case(request: pytest.FixtureRequest):  # type: ignore[no-untyped-def]
    return CASES[request.param]


def test_kinds(case) -> None:  # type: ignore[no-untyped-def]
    fb, cws, _ = case
    assert compile_mechanism(fb, cws).kind == KIND_FOUR_BAR
    assert compile_mechanism(four_bar_linkage(fb), cws).kind == KIND_GENERAL
    assert compile_mechanism(fb, cws, joint="B").kind == KIND_GENERAL


def test_nominal_general_equals_closed_form(case) -> None:  # type: ignore[no-untyped-def]
    fb, cws, omega = case
    sol = nominal_solution(fb, omega, THETA, cws, method="general")
    ref = four_bar_nominal(fb, cws, omega, THETA)
    auto = nominal_solution(fb, omega, THETA, cws)  # the closed form, same fields
    general_linkage = nominal_solution(four_bar_linkage(fb), omega, THETA, cws)
    for field in ("poses", "com_position", "com_acceleration", "angular_acceleration", "driving_torque"):
        assert rel(getattr(auto, field), getattr(sol, field)) < TOL
        np.testing.assert_array_equal(getattr(general_linkage, field), getattr(sol, field))
    np.testing.assert_allclose(auto.body_mass, sol.body_mass, rtol=1e-15)
    np.testing.assert_allclose(auto.body_inertia, sol.body_inertia, rtol=1e-13)
    for name in ("O2", "A", "B", "O4"):
        assert rel(sol.joint_forces[name], ref.joint_forces[name]) < TOL
    assert rel(sol.driving_torque, ref.driving_torque) < TOL
    assert rel(sol.shaking_force, ref.shaking_force) < TOL
    assert rel(sol.shaking_moment, ref.shaking_moment) < TOL
    assert rel(sol.kinetic_energy, ref.kinetic_energy) < TOL
    assert rel(sol.poses, ref.poses) < TOL
    assert rel(sol.angular_acceleration, ref.angular_acceleration) < TOL


def test_joint_inertia_and_load_general_equal_closed_form(case) -> None:  # type: ignore[no-untyped-def]
    fb, cws, omega = case
    general = four_bar_linkage(fb)
    assert rel(joint_inertia(general, cws, "A", THETA), joint_inertia(fb, cws, "A", THETA)) < TOL
    load, rate = joint_load_and_rate(general, cws, "A", omega, THETA)
    load_ref, rate_ref = joint_load_and_rate(fb, cws, "A", omega, THETA)
    assert rel(load, load_ref) < TOL
    assert rel(rate, rate_ref) < TOL


def test_joint_terms_off_centre_general_equal_closed_form(case) -> None:  # type: ignore[no-untyped-def]
    fb, cws, omega = case
    cm0 = compile_mechanism(four_bar_linkage(fb), cws)
    cm2 = compile_mechanism(fb, cws)
    ws = new_workspace(cm0, omega, 0.0)
    ws2 = new_workspace(cm2, omega, 0.0)
    rng = np.random.default_rng(5)
    for t in np.sort(rng.uniform(0.0, 2.0 * np.pi / omega, 25)):
        x0, x1 = rng.uniform(-3e-4, 3e-4, 2)
        xd0, xd1 = rng.uniform(-0.5, 0.5, 2)
        ok, *general = joint_terms(cm0, t, omega, x0, x1, xd0, xd1, ws)
        ok2, m11, m12, m22, hx, hy, gx, gy, slip, ax, ay, _ = joint_terms(
            cm2, t, omega, x0, x1, xd0, xd1, ws2
        )
        assert ok and ok2
        expected = [m11, m12, m22, hx + m11 * ax + m12 * ay, hy + m12 * ax + m22 * ay, gx, gy, slip]
        mscale = abs(m11) + abs(m22)
        fscale = abs(expected[3]) + abs(expected[4])
        gscale = abs(gx) + abs(gy)
        scales = [mscale] * 3 + [fscale] * 2 + [gscale] * 2 + [abs(slip) + omega]
        for got, want, s in zip(general[:8], expected, scales, strict=True):
            assert abs(got - want) < TOL * s


def test_joint_terms_after_many_revolutions() -> None:
    """At t = 20 s (2000 rad, 318 revolutions) the crank angle's round-off is 2.3e-13 rad: the Newton's angle
    rows are judged against it, the general path still assembles and agrees with the closed form (to the
    closed form's own sensitivity to that round-off, ~1e-12)."""
    fb, cws, omega = CASES["crossed, counterweights"]
    cm0 = compile_mechanism(four_bar_linkage(fb), cws)
    cm2 = compile_mechanism(fb, cws)
    t0 = 2000.0 / omega
    ws = new_workspace(cm0, omega, t0)
    for k in range(5):
        t = t0 + 1e-3 * k
        ok, *general = joint_terms(cm0, t, omega, 1e-4, -5e-5, 0.1, 0.2, ws)
        ok2, m11, m12, m22, hx, hy, *_rest, ax, ay, _ = joint_terms(cm2, t, omega, 1e-4, -5e-5, 0.1, 0.2, ws)
        assert ok and ok2
        fx, fy = hx + m11 * ax + m12 * ay, hy + m12 * ax + m22 * ay
        assert abs(general[0] - m11) < 1e-10 * m11 and abs(general[2] - m22) < 1e-10 * m11
        assert abs(general[3] - fx) < 1e-9 * (abs(fx) + abs(fy))
        assert abs(general[4] - fy) < 1e-9 * (abs(fx) + abs(fy))
