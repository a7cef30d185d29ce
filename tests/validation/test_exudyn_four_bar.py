"""The four-bar's Exudyn cross-check (validation.exudyn_four_bar): its closed-form reference and its Exudyn model.

* The closed-form kinematics close the loop and its rates are the crank-angle derivatives of its positions
  (central differences); the closed-form inverse dynamics satisfy the power balance (driving power = rate of
  kinetic energy, no gravity or friction) and the generalized inertia at A equals the one from a
  finite-difference Jacobian of the dyad's positions (an independent route to the same quadratic form).
* Exudyn with every joint ideal gives the closed-form reactions at A, B and O4 over one revolution (the
  first 5 % left out: generalized-alpha's start transient, which decays as rho_inf^n, is 1e-4 there):
  measured max |dR| / max |R| 3e-6 to 7e-6 at h = 2e-5 s (generalized-alpha's second-order error); the bound
  1e-4 fails for a wrong sign (an error of 2), a wrong mass or inertia (percent), or a wrong start state.
  This fixes the reaction sign convention of the Exudyn model: the force on the joint's second body from
  its first is minus Exudyn's ``Force`` output.

* With the clearance (50 um, no counterweight, the same explicit damping c in both codes), Exudyn and
  ``simulate_rigid`` agree over the first tenth of a revolution (free flight of the centred journal, the
  first impact, contact): RMS |F| difference 0.23 %, force vector at the end 0.13 %, first impact within a
  step of the package's located event; the bounds are about four times these. A wrong mass, start
  velocity, force sign or damping gives tens of percent.

Skipped, with the reason, only when Exudyn (the optional extra ``validate``) is not installed.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip(
    "exudyn",
    reason="the Exudyn cross-checks need Exudyn: install the optional extra, pip install -e '.[validate]'",
)

from clearance_env.params import Counterweight
from validation import exudyn_four_bar as fb
from validation.common import trace_difference
from validation.exudyn_rigid import ExudynSettings

OMEGA = 100.0
DESIGNS = [Counterweight(), Counterweight(0.15, -0.1, -0.03)]


def _theta(n: int = 73) -> np.ndarray:
    return np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)


def test_closed_form_kinematics_close_the_loop_and_differentiate() -> None:
    data, th = fb.EXAMPLE, _theta()
    kin = fb.four_bar_kinematics(data, OMEGA, th)
    assert np.allclose(np.linalg.norm(kin.b - kin.a, axis=1), data.coupler_length, rtol=1e-13)
    assert np.allclose(
        np.hypot(kin.b[:, 0] - data.ground_length, kin.b[:, 1]), data.rocker_length, rtol=1e-13
    )
    assert np.all(kin.b[:, 1] > 0.0)  # open branch: B above O2-O4 on this crank-rocker
    crossed = fb.four_bar_kinematics(fb.FourBarData(branch="crossed"), OMEGA, th)
    assert np.all(crossed.b[:, 1] < 0.0)
    dth = 1e-5
    plus, minus = (fb.four_bar_kinematics(data, OMEGA, th + s * dth) for s in (1.0, -1.0))
    for angle, rate, acc in (("phi3", "w3", "al3"), ("phi4", "w4", "al4")):
        d_angle = np.angle(np.exp(1j * (getattr(plus, angle) - getattr(minus, angle)))) / (2 * dth) * OMEGA
        d_rate = (getattr(plus, rate) - getattr(minus, rate)) / (2 * dth) * OMEGA
        scale_w, scale_a = np.max(np.abs(getattr(kin, rate))), np.max(np.abs(getattr(kin, acc)))
        assert np.max(np.abs(d_angle - getattr(kin, rate))) < 1e-7 * scale_w
        assert np.max(np.abs(d_rate - getattr(kin, acc))) < 1e-7 * scale_a


def _kinetic_energy(data: fb.FourBarData, cw: Counterweight, theta: np.ndarray) -> np.ndarray:
    kin = fb.four_bar_kinematics(data, OMEGA, theta)
    com3 = data.coupler_com
    _, v2, _ = kin.point("crank", data.crank_com, OMEGA)
    _, v3, _ = kin.point("coupler", com3, OMEGA)
    _, vc, _ = kin.point("coupler", (com3[0] + cw.a, com3[1] + cw.b), OMEGA)
    _, v4, _ = kin.point("rocker", data.rocker_com, OMEGA)
    return 0.5 * (
        data.crank_mass * np.sum(v2**2, axis=1)
        + data.coupler_mass * np.sum(v3**2, axis=1)
        + cw.mass * np.sum(vc**2, axis=1)
        + data.rocker_mass * np.sum(v4**2, axis=1)
        + data.crank_inertia * OMEGA**2
        + data.coupler_inertia * kin.w3**2
        + data.rocker_inertia * kin.w4**2
    )


@pytest.mark.parametrize("cw", DESIGNS)
def test_closed_form_inverse_dynamics_power_balance(cw: Counterweight) -> None:
    """tau omega = dT/dt: the torque (and through it R_A) balances the kinetic energy's rate."""
    data, th = fb.EXAMPLE, _theta()
    forces = fb.four_bar_pin_forces(data, cw, OMEGA, th)
    dth = 1e-5
    d_energy = (_kinetic_energy(data, cw, th + dth) - _kinetic_energy(data, cw, th - dth)) / (2 * dth) * OMEGA
    power = forces.driving_torque * OMEGA
    assert np.max(np.abs(power - d_energy)) < 1e-6 * np.max(np.abs(power))
    # the crank alone: its centre of mass moves on a circle, so R_O2 - R_A = m2 a_G2 points to O2
    kin = fb.four_bar_kinematics(data, OMEGA, th)
    g2, _, a_g2 = kin.point("crank", data.crank_com, OMEGA)
    assert np.allclose(forces.o2 - forces.a, data.crank_mass * a_g2, rtol=1e-12, atol=1e-9)
    assert np.allclose(a_g2, -(OMEGA**2) * g2, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("cw", DESIGNS)
def test_generalized_inertia_matches_a_finite_difference_jacobian(cw: Counterweight) -> None:
    data, th = fb.EXAMPLE, _theta(24)
    m = fb.generalized_inertia_at_a(data, cw, OMEGA, th)
    assert np.allclose(m, np.swapaxes(m, 1, 2), rtol=0, atol=1e-15)
    assert np.all(np.linalg.eigvalsh(m) > 0.0)
    kin = fb.four_bar_kinematics(data, OMEGA, th)
    com3, com4 = data.coupler_com, data.rocker_com
    points = {"coupler": com3, "cw": (com3[0] + cw.a, com3[1] + cw.b), "rocker": com4}

    def configuration(a: np.ndarray) -> dict[str, np.ndarray]:
        _, phi3, phi4 = fb.assemble_dyad(data, a)
        out = {"phi3": phi3, "phi4": phi4}
        for name, (px, py) in points.items():
            origin, phi = (a, phi3) if name != "rocker" else (np.array([[data.ground_length, 0.0]]), phi4)
            c, s = np.cos(phi), np.sin(phi)
            out[name] = origin + np.column_stack([c * px - s * py, s * px + c * py])
        return out

    h = 1e-7
    jac: dict[str, list[np.ndarray]] = {k: [] for k in ("phi3", "phi4", *points)}
    for i in range(2):
        step = np.zeros(2)
        step[i] = h
        plus, minus = configuration(kin.a + step), configuration(kin.a - step)
        for key in jac:
            jac[key].append((plus[key] - minus[key]) / (2 * h))
    j = {k: np.stack(v, axis=-1) for k, v in jac.items()}  # (n, 2, 2) for points, (n, 2) for angles
    fd = (
        data.coupler_mass * np.einsum("nki,nkj->nij", j["coupler"], j["coupler"])
        + cw.mass * np.einsum("nki,nkj->nij", j["cw"], j["cw"])
        + data.rocker_mass * np.einsum("nki,nkj->nij", j["rocker"], j["rocker"])
        + data.coupler_inertia * np.einsum("ni,nj->nij", j["phi3"], j["phi3"])
        + data.rocker_inertia * np.einsum("ni,nj->nij", j["phi4"], j["phi4"])
    )
    assert np.max(np.abs(fd - m)) < 1e-6 * np.max(np.abs(m))


@pytest.mark.parametrize("cw", DESIGNS)
def test_exudyn_ideal_joints_give_the_closed_form_reactions(cw: Counterweight) -> None:
    check = fb.ideal_joint_check(fb.EXAMPLE, cw, OMEGA, 2e-5, 1.0)
    for joint in ("A", "B", "O4"):
        assert check.relative_error[joint] < 1e-4, (joint, check.relative_error)
    assert check.max_force["A"] > 100.0  # the window carries real load, not a trivial one


@pytest.mark.parametrize("cw", DESIGNS)
def test_package_nominal_four_bar_equals_the_independent_closed_form(cw: Counterweight) -> None:
    """clearance_env.mechanism.analysis on FourBar against this script's closed form (coded apart): the
    reactions at every joint, the driving torque, Haines' inertia at A and the bearing load (measured
    agreement 1e-14 relative; the bound 1e-10 is the package's own general-vs-closed-form tolerance)."""
    from clearance_env.mechanism.analysis import joint_inertia, joint_load_and_rate, nominal_solution

    data, th = fb.EXAMPLE, _theta(360)
    mechanism = data.package_mechanism()
    weights = (cw,) if cw.mass > 0.0 else ()
    mine = fb.four_bar_pin_forces(data, cw, OMEGA, th)
    theirs = nominal_solution(mechanism, OMEGA, th, weights)
    for joint, force in (("O2", mine.o2), ("A", mine.a), ("B", mine.b), ("O4", mine.o4)):
        err = np.max(np.abs(theirs.joint_forces[joint] - force)) / np.max(np.abs(force))
        assert err < 1e-10, (joint, err)
    tau = mine.driving_torque
    assert np.max(np.abs(theirs.driving_torque - tau)) < 1e-10 * np.max(np.abs(tau))
    m = fb.generalized_inertia_at_a(data, cw, OMEGA, th)
    assert np.max(np.abs(joint_inertia(mechanism, weights, "A", th) - m)) < 1e-10 * np.max(np.abs(m))
    load, _ = joint_load_and_rate(mechanism, weights, "A", OMEGA, th)
    assert np.max(np.abs(load - mine.a)) < 1e-10 * np.max(np.abs(mine.a))


WINDOW = 0.1
"""Revolutions run by Exudyn in the comparison with the package (free flight, first impact, contact)."""
STEP = 1e-6
"""Exudyn step of that comparison [s]."""
BOUND = 0.01
"""RMS |F| difference over the window, relative (measured 0.23 %)."""
END_BOUND = 0.005
"""Force vector difference at the window's end, relative (measured 0.13 %)."""


def test_exudyn_four_bar_with_clearance_agrees_with_simulate_rigid() -> None:
    """The first tenth of a revolution (50 um, no counterweight, the same explicit c): the centred journal
    flies free, hits the pin and stays in contact. The package cannot run less than one revolution (its
    steady window must hold a full one), so its one-revolution run is compared over the window."""
    from clearance_env.rigid import simulate_rigid

    case = fb.default_cases(fb.EXAMPLE, OMEGA, [5e-5], [Counterweight()])[0]
    ex = fb.run_exudyn(
        case.data, case.counterweight, case.omega, case.contact, ExudynSettings(STEP), WINDOW, 0.0
    )
    pk = simulate_rigid(
        fb.package_scenario(case), revolutions=1.0, transient_revolutions=0.0, samples_per_revolution=36000
    )
    m = pk.t <= WINDOW * case.period * (1.0 + 1e-12)
    rms, _, rel = trace_difference(pk.t[m], pk.normal_force[m], ex.t, ex.normal_force, 0.0)
    assert rel < BOUND, f"RMS |F| difference {rms:.2f} N = {100 * rel:.2f} %"
    end = np.linalg.norm(ex.force_a[-1] - pk.contact_force[m][-1]) / np.linalg.norm(pk.contact_force[m][-1])
    assert end < END_BOUND
    t_impact = ex.t[np.argmax(ex.normal_force > 0.0)]
    first_impact = float(pk.event_times[pk.event_kinds == 1][0])
    assert abs(t_impact - first_impact) < 2 * STEP
