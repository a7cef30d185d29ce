"""The general (kind 0) linkage path on the slider-crank description against today's closed forms.

The closed forms of :mod:`clearance_env.nominal` are an independent derivation (loop closure in the coupler angle,
Haines' generalized inertia referred to the journal); the general path solves the absolute-coordinate constraints by
Newton and the Lagrange multipliers. Agreement to 1e-10 (relative to each quantity's largest value) checks the
constraint Jacobian, the acceleration right-hand side, the multipliers' sign convention and the projection
``M_x = B^T M B`` at once.
"""

from __future__ import annotations

import numpy as np
import pytest

from clearance_env import nominal
from clearance_env.mechanism.analysis import joint_inertia, joint_load_and_rate, nominal_solution
from clearance_env.mechanism.compiled import KIND_GENERAL, KIND_SLIDER_CRANK, compile_mechanism
from clearance_env.mechanism.factories import slider_crank_linkage
from clearance_env.mechanism.general import joint_terms, new_workspace
from clearance_env.params import Counterweight, Scenario, SliderCrank

TOL = 1e-10
THETA = nominal.crank_angles(720)

SCENARIOS = {
    "paper-original": Scenario(),
    "margin-1.0": Scenario(counterweight=Counterweight(0.1500, -0.0873, -0.0197)),
    "negative-offset": Scenario(
        mechanism=SliderCrank(offset=-0.03, crank_inertia=3e-5, slider_mass=0.5),
        counterweight=Counterweight(0.2, 0.05, 0.03),
    ).with_omega(230.0),
}


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


@pytest.fixture(params=sorted(SCENARIOS))
def scenario(request: pytest.FixtureRequest) -> Scenario:
    return SCENARIOS[request.param]


def test_compile_kinds(scenario: Scenario) -> None:
    cws = (scenario.counterweight,)
    assert compile_mechanism(scenario.mechanism, cws).kind == KIND_SLIDER_CRANK
    assert compile_mechanism(slider_crank_linkage(scenario.mechanism), cws).kind == KIND_GENERAL
    assert compile_mechanism(scenario.mechanism, cws, joint="B").kind == KIND_GENERAL


def test_nominal_solution_equals_closed_form(scenario: Scenario) -> None:
    linkage = slider_crank_linkage(scenario.mechanism)
    sol = nominal_solution(linkage, scenario.omega, THETA, (scenario.counterweight,))
    ref = nominal.nominal_analysis(scenario, THETA)
    assert rel(sol.joint_forces["A"], ref.bearing_force) < TOL
    assert rel(sol.joint_forces["O2"], ref.crank_pivot_force) < TOL
    assert rel(sol.joint_forces["B"], ref.slider_pin_force) < TOL
    # the guide pushes along its normal only; its y component is today's guide force
    assert rel(sol.joint_forces["guide"][:, 1], ref.guide_force) < TOL
    assert np.max(np.abs(sol.joint_forces["guide"][:, 0])) < TOL * np.max(np.abs(ref.guide_force))
    assert rel(sol.driving_torque, ref.driving_torque) < TOL
    assert rel(sol.shaking_force, ref.shaking_force) < TOL
    assert rel(sol.shaking_moment, ref.shaking_moment) < TOL
    assert rel(sol.kinetic_energy, ref.kinetic_energy) < TOL
    assert rel(sol.angular_velocity[:, 1], ref.coupler_angular_velocity) < TOL
    assert rel(sol.angular_acceleration[:, 1], ref.coupler_angular_acceleration) < TOL
    assert rel(sol.poses[:, 2, :2], ref.slider.position) < TOL


def test_joint_inertia_and_load_equal_closed_form(scenario: Scenario) -> None:
    linkage = slider_crank_linkage(scenario.mechanism)
    cws = (scenario.counterweight,)
    assert rel(joint_inertia(linkage, cws, "A", THETA), nominal.generalized_inertia(scenario, THETA)) < TOL
    load, rate = joint_load_and_rate(linkage, cws, "A", scenario.omega, THETA)
    load_ref, rate_ref = nominal.bearing_force_and_rate(scenario, THETA)
    assert rel(load, load_ref) < TOL
    assert rel(rate, rate_ref) < TOL


def test_kind_one_returns_todays_numbers(scenario: Scenario) -> None:
    """The fast path is today's code: bit-identical."""
    cws = (scenario.counterweight,)
    load, rate = joint_load_and_rate(scenario.mechanism, cws, "A", scenario.omega, THETA)
    load_ref, rate_ref = nominal.bearing_force_and_rate(scenario, THETA)
    np.testing.assert_array_equal(load, load_ref)
    np.testing.assert_array_equal(rate, rate_ref)
    np.testing.assert_array_equal(
        joint_inertia(scenario.mechanism, cws, "A", THETA), nominal.generalized_inertia(scenario, THETA)
    )


def test_joint_terms_off_centre_equal_coupler_terms(scenario: Scenario) -> None:
    """At an offset x != 0 the general terms equal today's: ``M_x = M_A``, ``h_x = h + M_A p''``, the friction
    factor ``g = (0, j)`` and the slip rate ``j (p_y' + x1') - omega``."""
    cws = (scenario.counterweight,)
    cm0 = compile_mechanism(slider_crank_linkage(scenario.mechanism), cws)
    cm1 = compile_mechanism(scenario.mechanism, cws)
    omega = scenario.omega
    rng = np.random.default_rng(3)
    ws = new_workspace(cm0, omega, 0.0)
    ws1 = new_workspace(cm1, omega, 0.0)
    for t in np.sort(rng.uniform(0.0, 2.0 * np.pi / omega, 25)):
        x0, x1 = rng.uniform(-3e-4, 3e-4, 2)
        xd0, xd1 = rng.uniform(-0.5, 0.5, 2)
        ok, *general = joint_terms(cm0, t, omega, x0, x1, xd0, xd1, ws)
        ok1, m11, m12, m22, hx, hy, _gx, gy, slip, ax, ay, _power = joint_terms(
            cm1, t, omega, x0, x1, xd0, xd1, ws1
        )
        assert ok and ok1
        expected = [m11, m12, m22, hx + m11 * ax + m12 * ay, hy + m12 * ax + m22 * ay]
        scale = [m11, m11, m11, abs(expected[3]) + abs(expected[4]), abs(expected[3]) + abs(expected[4])]
        for got, want, s in zip(general[:5], expected, scale, strict=True):
            assert abs(got - want) < TOL * s
        assert abs(general[5]) < TOL * abs(gy)  # gx: the crank does not turn with the offset
        assert abs(general[6] - gy) < TOL * abs(gy)
        assert abs(general[7] - slip) < TOL * (abs(slip) + omega)
        assert general[8] == 0.0 and general[9] == 0.0


def test_several_and_foreign_counterweights() -> None:
    """Two counterweights on the coupler stay kind 1 (lumped into the closed form's coupler body) and equal the
    general path; one on the crank or the slider makes the slider-crank kind 0, equal to the same description."""
    sc = SCENARIOS["margin-1.0"]
    two = (sc.counterweight, Counterweight(0.05, 0.03, -0.02))
    assert compile_mechanism(sc.mechanism, two).kind == KIND_SLIDER_CRANK
    linkage = slider_crank_linkage(sc.mechanism)
    assert rel(joint_inertia(sc.mechanism, two, "A", THETA), joint_inertia(linkage, two, "A", THETA)) < TOL
    load, rate = joint_load_and_rate(sc.mechanism, two, "A", sc.omega, THETA)
    load0, rate0 = joint_load_and_rate(linkage, two, "A", sc.omega, THETA)
    assert rel(load, load0) < TOL and rel(rate, rate0) < TOL
    for body in ("crank", "slider"):
        cws = (sc.counterweight, Counterweight(0.05, 0.01, 0.02, body=body))
        cm = compile_mechanism(sc.mechanism, cws)
        assert cm.kind == KIND_GENERAL
        np.testing.assert_array_equal(
            joint_inertia(cm, (), "A", THETA), joint_inertia(linkage, cws, "A", THETA)
        )
    # a crank counterweight changes the crank pivot force by m a_cw, not the bearing load at A
    cw = Counterweight(0.05, 0.01, 0.02, body="crank")
    with_cw = nominal_solution(sc.mechanism, sc.omega, THETA, (sc.counterweight, cw))
    without = nominal_solution(sc.mechanism, sc.omega, THETA, (sc.counterweight,))
    assert rel(with_cw.joint_forces["A"], without.joint_forces["A"]) < TOL
    pos = 0.5 * sc.mechanism.crank_length + cw.a + 1j * cw.b
    a_cw = -(sc.omega**2) * pos * np.exp(1j * THETA)
    extra = with_cw.joint_forces["O2"] - without.joint_forces["O2"]
    assert rel(extra, cw.mass * np.stack([a_cw.real, a_cw.imag], -1)) < 1e-9
