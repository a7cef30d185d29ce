"""Compliant flypast: rigid limit, converged start, independent SciPy checks (dimensionless problem and the
real mechanism), dimensional invariance, damping trends, the other contact laws, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from clearance_env.contact import cycle_mean_inertia, resolve_contact
from clearance_env.haines.compliant import (
    CompliantContact,
    CompliantSettings,
    CompliantThresholdSettings,
    compliant_flypast,
    compliant_indicator,
    contact_groups,
    h1_threshold_compliant,
    quasi_static_state,
)
from clearance_env.haines.direct_flypast import mechanism_flypast_loss
from clearance_env.haines.flypast import h1_threshold, min_normal_force
from clearance_env.haines.hparams import haines_parameters
from clearance_env.params import REFERENCE_DESIGNS, Scenario, preset

# ---------------------------------------------------------------------------------------------------
# rigid limit


def test_indicator_converges_to_the_rigid_minimum_force_at_rate_two() -> None:
    """min s -> min N of the rigid problem as Pi^-2 (measured: 2.1e-3, 2.2e-4, 1.5e-5 at Pi = 100, 300,
    1000 for this point, i.e. observed orders 2.0 and 2.2)."""
    rigid = min_normal_force(1.5, 60.0, 0.8).min_normal_force
    pis = (100.0, 300.0, 1000.0)
    err = [abs(compliant_indicator(1.5, 60.0, 0.8, CompliantContact(pi=p)).indicator - rigid) for p in pis]
    assert err[0] > err[1] > err[2]
    for k in range(2):
        order = math.log(err[k] / err[k + 1]) / math.log(pis[k + 1] / pis[k])
        assert 1.6 < order < 2.6
    assert err[2] < 5e-5


@pytest.mark.parametrize(("h3", "h2", "zeta"), [(0.5, 120.0, 0.1), (0.3, -60.0, 0.2)])
def test_threshold_converges_to_the_shipped_rigid_chart(h3: float, h2: float, zeta: float) -> None:
    """h1*(Pi) / h1*_rigid - 1 falls as Pi^-2 (e.g. 7.3e-5, 1.9e-5, 7.0e-6 at Pi = 300, 600, 1000)."""
    rigid = h1_threshold(h3, h2).h1_threshold
    pis = (300.0, 600.0, 1000.0)
    dev = [
        h1_threshold_compliant(h3, h2, CompliantContact(pi=p, zeta=zeta), rigid_tail=False).h1_threshold
        / rigid
        - 1
        for p in pis
    ]
    assert all(d > 0.0 for d in dev)
    for k in range(2):
        order = math.log(dev[k] / dev[k + 1]) / math.log(pis[k + 1] / pis[k])
        assert 1.6 < order < 2.4
    assert dev[-1] < 3e-5


# ---------------------------------------------------------------------------------------------------
# start and window


def test_static_start_is_the_static_penetration_along_the_force() -> None:
    ct = CompliantContact(pi=7.0, zeta=0.1)
    z = quasi_static_state(-25.0, 1.2, 30.0, 0.6, ct, order=0)
    r = np.array([1.2, -25.0])
    assert np.hypot(z[0], z[1]) == pytest.approx(1.0 + np.hypot(*r) / 49.0, rel=1e-12)
    assert math.atan2(z[1], z[0]) == pytest.approx(math.atan2(r[1], r[0]), abs=1e-12)


@pytest.mark.parametrize(("h1", "h2", "h3", "pi"), [(1.5, 60.0, 0.8, 10.0), (0.5, 0.0, 0.0, 5.0)])
def test_quasi_static_start_is_converged(h1: float, h2: float, h3: float, pi: float) -> None:
    """Undamped contact (zeta = 0: a start error never decays). Against a start at tau = -100, the
    default (order 2 at tau = -25) is within 1e-6 while the static start (order 0) is off by > 1e-5."""
    ct = CompliantContact(pi=pi, zeta=0.0)
    tight = {"rtol": 1e-12, "atol": 1e-13}
    ref = compliant_indicator(h1, h2, h3, ct, CompliantSettings(start_time=100.0, **tight)).indicator
    err = {
        order: abs(
            compliant_indicator(h1, h2, h3, ct, CompliantSettings(start_order=order, **tight)).indicator - ref
        )
        for order in (0, 2, 3)
    }
    assert err[0] > 1e-5
    assert err[2] < 1e-6 and err[3] < 1e-6
    assert err[2] < err[0] / 50.0


def test_window_end_does_not_move_damped_thresholds() -> None:
    """With damping the loss comes within a few T of the flypast: end 30 (default) and 60 agree."""
    for h3, h2, pi in [(0.8, 60.0, 30.0), (0.95, 60.0, 10.0), (0.5, 120.0, 30.0)]:
        ct = CompliantContact(pi=pi, zeta=0.1)
        a = h1_threshold_compliant(h3, h2, ct)
        b = h1_threshold_compliant(
            h3, h2, ct, CompliantThresholdSettings(flypast=CompliantSettings(end_time=60.0))
        )
        assert a.h1_threshold == pytest.approx(b.h1_threshold, abs=1e-8)


# ---------------------------------------------------------------------------------------------------
# an independent integration of the dimensionless problem (SciPy DOP853, polar-free Cartesian form)


def _reference_indicator(h1: float, h2: float, h3: float, pi: float, zeta: float) -> tuple[float, float]:
    """min over the run of min(Pi^2 d, N) by SciPy's DOP853 on m y'' = r - N y/|y|, from the same start."""
    c2, s2 = math.cos(math.radians(h2)), math.sin(math.radians(h2))
    mi = np.linalg.inv(np.eye(2) + h3 * np.array([[c2, s2], [s2, -c2]]))

    def indicator(z: np.ndarray) -> float:
        rho = math.hypot(z[0], z[1])
        d, dd = rho - 1.0, (z[0] * z[2] + z[1] * z[3]) / rho
        return min(pi * pi * d, pi * pi * d + 2.0 * zeta * pi * dd)

    def rhs(tau: float, z: np.ndarray) -> list[float]:
        rho = math.hypot(z[0], z[1])
        nn = pi * pi * (rho - 1.0) + 2.0 * zeta * pi * (z[0] * z[2] + z[1] * z[3]) / rho
        g0, g1 = h1 - nn * z[0] / rho, tau - nn * z[1] / rho
        return [z[2], z[3], mi[0, 0] * g0 + mi[0, 1] * g1, mi[1, 0] * g0 + mi[1, 1] * g1]

    z0 = quasi_static_state(-25.0, h1, h2, h3, CompliantContact(pi=pi, zeta=zeta))
    sol = solve_ivp(rhs, (-25.0, 30.0), z0, method="DOP853", rtol=1e-11, atol=1e-12, dense_output=True)
    assert sol.success
    taus = np.concatenate(
        [np.linspace(a, b, 6, endpoint=False) for a, b in zip(sol.t[:-1], sol.t[1:], strict=True)]
    )
    vals = np.array([indicator(z) for z in sol.sol(taus).T])
    k = int(np.argmin(vals))
    from scipy.optimize import minimize_scalar

    res = minimize_scalar(
        lambda t: indicator(sol.sol(t)), bounds=(taus[max(k - 1, 0)], taus[min(k + 1, taus.size - 1)]),
        method="bounded", options={"xatol": 1e-10},
    )  # fmt: skip
    return min(float(res.fun), float(vals[k])), float(res.x)


@pytest.mark.parametrize(
    "case", [(1.5, 60.0, 0.8, 10.0, 0.1), (1.8, -130.0, 0.9, 8.0, 0.0), (0.35, 0.0, 0.0, 3.0, 0.3)]
)
def test_kernel_agrees_with_independent_scipy(case: tuple[float, ...]) -> None:
    """Indicators of either sign near the loss boundary (a deep loss of the undamped bilateral motion is
    sensitive to the integration and not needed: only the sign near zero decides)."""
    h1, h2, h3, pi, zeta = case
    run = compliant_indicator(h1, h2, h3, CompliantContact(pi=pi, zeta=zeta))
    ref, tau_ref = _reference_indicator(h1, h2, h3, pi, zeta)
    assert run.success
    assert run.indicator == pytest.approx(ref, abs=2e-6 * (1.0 + abs(ref)))
    assert run.tau_at_min == pytest.approx(tau_ref, abs=1e-3)


# ---------------------------------------------------------------------------------------------------
# loss, impacts and the unilateral motion


def test_unilateral_motion_loses_contact_where_the_indicator_says() -> None:
    ct = CompliantContact(pi=10.0, zeta=0.1)
    th = h1_threshold_compliant(0.8, 60.0, ct)
    below = th.h1_threshold * (1.0 - 1e-3)
    above = th.h1_threshold * (1.0 + 1e-3)
    ind, motion = compliant_indicator(below, 60.0, 0.8, ct), compliant_flypast(below, 60.0, 0.8, ct)
    assert ind.contact_lost and ind.indicator < 0.0 and motion.contact_lost
    # the two motions are the same until the first loss
    assert motion.tau_first_loss == pytest.approx(ind.tau_first_loss, abs=1e-9)
    # a loss in the middle of the flypast is followed by an impact (the journal comes back)
    assert motion.n_impacts >= 1 and motion.n_impacts in (motion.n_losses, motion.n_losses - 1)
    assert motion.max_contact_force > np.hypot(below, motion.tau_first_loss)
    assert motion.free_flight_time > 0.0
    kept = compliant_flypast(above, 60.0, 0.8, ct)
    assert not kept.contact_lost and kept.n_impacts == 0 and kept.free_flight_time == 0.0
    assert compliant_indicator(above, 60.0, 0.8, ct).indicator > 0.0


def test_threshold_is_the_outermost_root() -> None:
    ct = CompliantContact(pi=10.0, zeta=0.0)
    th = h1_threshold_compliant(0.8, 90.0, ct, all_roots=True)
    assert th.success and th.h1_threshold == th.roots[-1]
    assert compliant_indicator(th.h1_threshold - 1e-6, 90.0, 0.8, ct).indicator < 0.0
    for h1 in th.h1_threshold + np.geomspace(1e-6, 2.0, 12):
        assert compliant_indicator(h1, 90.0, 0.8, ct, stop_at_loss=True).contact_kept


def test_two_stage_search_equals_the_accurate_search() -> None:
    accurate = CompliantThresholdSettings(scan_flypast=None)
    for h3, h2, pi, zeta in [(0.95, 60.0, 10.0, 0.1), (0.3, -50.0, 50.0, 0.05), (0.8, 87.0, 11.6, 0.0)]:
        ct = CompliantContact(pi=pi, zeta=zeta)
        a = h1_threshold_compliant(h3, h2, ct)
        b = h1_threshold_compliant(h3, h2, ct, accurate)
        assert a.h1_threshold == pytest.approx(b.h1_threshold, abs=1e-8)


@pytest.mark.slow
def test_coarse_scan_finds_the_outermost_root_of_a_fine_scan() -> None:
    """The compliant scan steps up to 0.2 in h1 (the rigid one 0.1): same root as a 0.01 scan."""
    rng = np.random.default_rng(11)
    fine = CompliantThresholdSettings(scan_step_max=0.01, scan_step_min=0.01)
    for _ in range(30):
        h3, h2 = rng.uniform(0.0, 0.95), rng.uniform(-180.0, 180.0)
        ct = CompliantContact(
            pi=float(np.exp(rng.uniform(np.log(2.0), np.log(50.0)))), zeta=float(rng.choice([0.0, 0.1, 0.3]))
        )
        assert h1_threshold_compliant(h3, h2, ct).h1_threshold == pytest.approx(
            h1_threshold_compliant(h3, h2, ct, fine).h1_threshold, abs=1e-7
        )


# ---------------------------------------------------------------------------------------------------
# physics trends and the other laws


@pytest.mark.parametrize(
    ("h3", "h2", "pi"), [(0.8, 60.0, 10.0), (0.5, 120.0, 5.0), (0.95, 60.0, 10.0), (0.0, 0.0, 2.0)]
)
def test_damping_lowers_the_threshold_at_these_points(h3: float, h2: float, pi: float) -> None:
    """zeta 0 / 0.1 / 0.3 give clearly different thresholds, decreasing with damping here (not
    everywhere: at h3 = 0.8, h2 = 60, Pi = 2 the order of 0.1 and 0.3 flips)."""
    values = [
        h1_threshold_compliant(h3, h2, CompliantContact(pi=pi, zeta=z)).h1_threshold for z in (0.0, 0.1, 0.3)
    ]
    assert values[0] > values[1] > values[2]
    assert values[0] / values[2] > 1.05


def test_the_other_laws_reduce_to_kelvin_voigt() -> None:
    """Lankarani-Nikravesh with n = 1, c_r = 1 and eq. (32) without damping are the undamped KV law."""
    kv = compliant_indicator(1.4, 40.0, 0.7, CompliantContact(pi=8.0, zeta=0.0))
    ln = compliant_indicator(
        1.4, 40.0, 0.7, CompliantContact(pi=8.0, law="ln", exponent=1.0, restitution=1.0)
    )
    eq32 = compliant_indicator(1.4, 40.0, 0.7, CompliantContact(pi=8.0, zeta=0.0, law="kv-eq32"))
    assert ln.indicator == pytest.approx(kv.indicator, abs=1e-12)
    assert eq32.indicator == pytest.approx(kv.indicator, abs=1e-12)


def test_eq32_tangential_damping_has_no_rigid_limit() -> None:
    """The eq. (32) damper also acts tangentially with 2 zeta Pi: at large Pi it holds the journal back
    while the force turns through the flypast, the force leaves the contact normal and contact is lost at
    ever larger h1 (measured at h3 = 0.8, h2 = 60: 2.16 at Pi = 100, 3.70 at 300; rigid 0.757), while
    the normal-damped law tends to the rigid chart (0.7584 at Pi = 300)."""
    rigid = h1_threshold(0.8, 60.0).h1_threshold
    kv = h1_threshold_compliant(0.8, 60.0, CompliantContact(pi=300.0, zeta=0.1)).h1_threshold
    eq32 = [
        h1_threshold_compliant(0.8, 60.0, CompliantContact(pi=p, zeta=0.1, law="kv-eq32")).h1_threshold
        for p in (100.0, 300.0)
    ]
    assert kv == pytest.approx(rigid, rel=2e-3)
    assert eq32[1] > eq32[0] > 2.0 * rigid


def test_lankarani_nikravesh_flypast_at_the_reference() -> None:
    """LN (K = 1e11 N/m^1.5, c_r = 0.9) at the reference's critical flypast: the group, a run that loses
    contact (the reference design does with every law), and a located re-impact."""
    sc = preset().with_contact(law="ln", stiffness=1e11)
    f = haines_parameters(sc).critical_flypast
    ct = contact_groups(f, resolve_contact(sc.joint.contact, sc.clearance, cycle_mean_inertia(sc)))
    assert ct.law == "ln" and ct.pi == pytest.approx(math.sqrt(1e11 * sc.clearance**1.5 / f.force_scale))
    run = compliant_indicator(f.h1, f.h2, f.h3, ct)
    motion = compliant_flypast(f.h1, f.h2, f.h3, ct)
    assert run.success and motion.success
    assert run.contact_lost == motion.contact_lost
    assert motion.tau_first_loss == pytest.approx(run.tau_first_loss, abs=1e-9)


# ---------------------------------------------------------------------------------------------------
# groups and dimensional invariance


def test_groups_depend_on_stiffness_and_speed_only_through_k_over_omega_squared() -> None:
    base = preset()
    fast = base.with_omega(200.0).with_contact(stiffness=4e8)
    out = []
    for sc in (base, fast):
        f = haines_parameters(sc).critical_flypast
        ct = contact_groups(f, resolve_contact(sc.joint.contact, sc.clearance, cycle_mean_inertia(sc)))
        out.append((f.h1, f.h2, f.h3, ct.pi, ct.zeta))
    assert out[1] == pytest.approx(out[0], rel=1e-9)
    # and the groups are what the docstring says: Pi = sqrt(k/M0) T, zeta = zeta_sim sqrt(m_eff / M0)
    f = haines_parameters(base).critical_flypast
    m_eff = cycle_mean_inertia(base)
    ct = contact_groups(f, resolve_contact(base.joint.contact, base.clearance, m_eff))
    assert ct.pi == pytest.approx(math.sqrt(1e8 / f.M0) * f.time_scale, rel=1e-12)
    assert ct.zeta == pytest.approx(0.1 * math.sqrt(m_eff / f.M0), rel=1e-12)


# ---------------------------------------------------------------------------------------------------
# the real mechanism: one flypast of the exact 2-DOF model, SciPy, compliant contact
# (clearance_env.haines.direct_flypast.mechanism_flypast_loss)


def _critical_clearance(lost_at, lo: float, hi: float, rtol: float = 2e-3) -> float:  # type: ignore[no-untyped-def]
    assert not lost_at(lo) and lost_at(hi)
    while hi / lo - 1.0 > rtol:
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if lost_at(mid) else (mid, hi)
    return math.sqrt(lo * hi)


def critical_clearances(scenario: Scenario, lo: float, hi: float) -> dict[str, float]:
    """Smallest clearance e in [lo, hi] whose critical flypast loses contact: by the direct simulation,
    by the compliant flypast problem (Pi(e), zeta at each e), by the rigid chart (physical margin < 0)."""
    m_eff = cycle_mean_inertia(scenario)

    def setup(e: float):  # type: ignore[no-untyped-def]
        sc = scenario.with_clearance(e)
        f = haines_parameters(sc).critical_flypast
        return sc, f, contact_groups(f, resolve_contact(sc.joint.contact, e, m_eff))

    def sim(e: float) -> bool:
        sc, f, _ = setup(e)
        return mechanism_flypast_loss(sc, f.crank_angle, f.time_scale, m_eff)[0]

    def compliant(e: float) -> bool:
        _, f, ct = setup(e)
        return compliant_indicator(f.h1, f.h2, f.h3, ct).indicator <= 0.0

    def rigid(e: float) -> bool:
        return setup(e)[1].physical_margin < 0.0

    return {
        name: _critical_clearance(fn, lo, hi)
        for name, fn in (("sim", sim), ("compliant", compliant), ("rigid", rigid))
    }


def test_direct_simulation_loses_contact_at_the_reference_like_the_compliant_flypast() -> None:
    """At the reference (e = 50 um) the original mechanism loses contact ~2.3 T after its critical
    flypast, in the direct simulation and in the compliant flypast problem alike."""
    sc = preset()
    f = haines_parameters(sc).critical_flypast
    m_eff = cycle_mean_inertia(sc)
    lost, tau = mechanism_flypast_loss(sc, f.crank_angle, f.time_scale, m_eff)
    ct = contact_groups(f, resolve_contact(sc.joint.contact, sc.clearance, m_eff))
    run = compliant_indicator(f.h1, f.h2, f.h3, ct)
    assert lost and run.contact_lost
    assert run.tau_first_loss == pytest.approx(tau, abs=0.1)


@pytest.mark.parametrize(
    ("design", "lo", "hi", "rigid_error_min"),
    [
        ("original", 10e-6, 100e-6, 0.10),
        pytest.param("margin-1.0", 50e-6, 2000e-6, 1.0, marks=pytest.mark.slow),
    ],
)
def test_critical_clearance_of_the_compliant_flypast_matches_the_direct_simulation(
    design: str, lo: float, hi: float, rigid_error_min: float
) -> None:
    """Measured: original 21.1 um (simulation) / 22.1 um (compliant, +4.7 %) / 18.3 um (rigid chart,
    -13 %); margin-1.0: 220.7 / 200.6 (-9.1 %) / 711 um (rigid, +222 %). The tolerance (12 %) is the
    linearized flypast's modelling error: force linear in time and M_A frozen at the flypast, while the
    loss comes ~2 T after it (h1 ~ e^(-1/3), so 12 % in e is 4 % in h1)."""
    cw = REFERENCE_DESIGNS[design]
    out = critical_clearances(preset().with_design(cw.mass, cw.a, cw.b), lo, hi)
    compliant_error = abs(out["compliant"] / out["sim"] - 1.0)
    rigid_error = abs(out["rigid"] / out["sim"] - 1.0)
    assert compliant_error < 0.12
    assert rigid_error > rigid_error_min
    assert rigid_error > 2.0 * compliant_error


# ---------------------------------------------------------------------------------------------------
# input validation and failures


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"pi": 0.0}, "pi"),
        ({"pi": math.nan}, "pi"),
        ({"pi": 5.0, "zeta": -0.1}, "zeta"),
        ({"pi": 5.0, "law": "hertz"}, "law"),
        ({"pi": 5.0, "exponent": 4.0}, "exponent"),
        ({"pi": 5.0, "restitution": 0.0}, "restitution"),
        ({"pi": 5.0, "impact_speed_floor": 0.0}, "impact_speed_floor"),
    ],
)
def test_bad_contact_raises(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        CompliantContact(**kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"rtol": 0.1},
        {"start_time": -1.0},
        {"start_order": 4},
        {"contact_step_fraction": 2.0},
        {"max_steps": 5},
    ],
)
def test_bad_settings_raise(kwargs: dict[str, float]) -> None:
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        CompliantSettings(**kwargs)


def test_bad_threshold_settings_and_arguments_raise() -> None:
    with pytest.raises(ValueError, match="scan_xtol"):
        CompliantThresholdSettings(scan_xtol=0.0)
    with pytest.raises(ValueError, match="h3"):
        compliant_indicator(1.0, 0.0, 1.0, 5.0)
    with pytest.raises(ValueError, match="h1"):
        compliant_indicator(-1.0, 0.0, 0.5, 5.0)


def test_failed_run_is_reported_not_returned_as_a_number() -> None:
    tiny = CompliantSettings(max_steps=100)
    run = compliant_indicator(1.0, 60.0, 0.9, 50.0, tiny)
    assert not run.success and "maximum number of steps" in run.status
    assert math.isnan(run.indicator) and not run.contact_kept
    th = h1_threshold_compliant(0.9, 60.0, 50.0, CompliantThresholdSettings(scan_flypast=tiny))
    assert not th.success and math.isnan(th.h1_threshold) and "maximum number of steps" in th.message


def test_soft_damped_contact_at_high_h3_has_no_root() -> None:
    """At h3 = 0.95, h2 = -180, Pi = 2, zeta = 0.3 contact is kept at every scan point down to h1 ~ 0.08:
    no threshold (reported as a failed search, with the lowest kept h1, which the chart stores)."""
    ct = CompliantContact(pi=2.0, zeta=0.3)
    th = h1_threshold_compliant(0.95, -180.0, ct)
    assert not th.success and math.isnan(th.h1_threshold) and "no root" in th.message
    assert 0.05 < th.kept_down_to < 0.1
    assert compliant_indicator(th.kept_down_to, -180.0, 0.95, ct).indicator > 0.0


# ---------------------------------------------------------------------------------------------------
# large Pi: the rigid tail, and the run limit


def test_large_pi_threshold_is_the_rigid_tail_within_the_documented_bound() -> None:
    """Above PI_DIRECT_MAX the "kv" threshold is the rigid one plus its Pi^-2 tail; against the direct solve at
    Pi = 600 it is within the bound the docs state (5.2e-6, ``python -m studies.compliant_large_pi``)."""
    from clearance_env.haines.compliant import PI_DIRECT_MAX

    ct = CompliantContact(pi=2.0 * PI_DIRECT_MAX, zeta=0.1)
    tail = h1_threshold_compliant(0.5, 120.0, ct)
    direct = h1_threshold_compliant(0.5, 120.0, ct, rigid_tail=False)
    assert tail.method == "rigid-tail" and direct.method == "direct" and tail.success and direct.success
    assert abs(tail.h1_threshold - direct.h1_threshold) <= 5.2e-6
    rigid = h1_threshold(0.5, 120.0).h1_threshold
    assert abs(tail.h1_threshold - rigid) > 1e-5  # the tail is not the rigid limit alone at this Pi


def test_pi_beyond_the_direct_range_is_answered_at_once() -> None:
    """Pi = 1e5 (k / omega^2 far above the reference): "kv" takes the tail (equal to the rigid root to
    Pi^-2 ~ 1e-9), the laws without a rigid tail and any direct run are refused at once."""
    from clearance_env.haines.compliant import PI_RUN_MAX

    th = h1_threshold_compliant(0.5883, -177.468, CompliantContact(pi=1e5, zeta=0.1))
    rigid = h1_threshold(0.5883, -177.468).h1_threshold
    assert th.success and th.method == "rigid-tail" and abs(th.h1_threshold - rigid) < 1e-8
    for law in ("ln", "kv-eq32"):
        with pytest.raises(ValueError, match=f"above {PI_RUN_MAX:g}.*law {law} has no rigid tail"):
            h1_threshold_compliant(0.5883, -177.468, CompliantContact(pi=1e5, zeta=0.1, law=law))
    with pytest.raises(ValueError, match=f"above {PI_RUN_MAX:g}"):
        compliant_indicator(1.0, 60.0, 0.5, CompliantContact(pi=2.0 * PI_RUN_MAX))
    with pytest.raises(ValueError, match=f"above {PI_RUN_MAX:g}"):
        h1_threshold_compliant(0.5, 60.0, CompliantContact(pi=2.0 * PI_RUN_MAX), rigid_tail=False)
