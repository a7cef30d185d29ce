"""Haines' analysis at any revolute joint: the flypasts, h1-h3 and both charts' inputs at a joint other than the
slider-crank's crank pin, checked against independent references.

* the four-bar at A: its closed form (kind 2) against the general kernels (kind 0) on the same linkage;
* the reaction at the new joints (slider-crank O2 and B, four-bar O2, B and O4, all through kind 0) against the
  closed-form Newton-Euler analyses (:func:`clearance_env.nominal.nominal_analysis`,
  :func:`clearance_env.mechanism.four_bar.four_bar_nominal`), which share no code with the general path;
* the generalized inertia there against :func:`clearance_env.mechanism.analysis.joint_inertia` and, at O2,
  against the analytic ``M_O2 = m_crank I + M_A`` (the crank translates with the journal offset; the rest moves
  as the journal at A does);
* the charts' dimensionless inputs (h1-h3, Pi, zeta) from their definitions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from clearance_env.contact import cycle_mean_inertia
from clearance_env.haines.compliant_criteria import scenario_contact
from clearance_env.haines.flypast_simulation import quasi_static_state
from clearance_env.haines.hparams import (
    HainesAnalysis,
    _haines_of,
    haines_parameters,
    haines_parameters_batch,
)
from clearance_env.haines.surface import shipped_surface
from clearance_env.mechanism.analysis import joint_inertia, joint_load_and_rate
from clearance_env.mechanism.compiled import KIND_FOUR_BAR, KIND_GENERAL, compile_mechanism
from clearance_env.mechanism.factories import four_bar_linkage
from clearance_env.mechanism.four_bar import four_bar_nominal
from clearance_env.nominal import generalized_inertia, mohr_circle, nominal_analysis
from clearance_env.params import ClearanceJoint, Counterweight, FourBar, Scenario, SliderCrank

FOUR_BAR = FourBar()
COUPLER_CW = Counterweight(0.1, 0.03, -0.02)
ROCKER_CW = Counterweight(0.05, -0.02, 0.01, body="rocker")


def _scenario(mechanism: object, joint: str, **kw: object) -> Scenario:
    return Scenario(mechanism=mechanism, joint=ClearanceJoint(name=joint), **kw)  # type: ignore[arg-type]


def _assert_same_matrix(actual: np.ndarray, expected: np.ndarray, rel: float) -> None:
    """Equal to ``rel`` of the largest entry (an off-diagonal term may be round-off of zero)."""
    np.testing.assert_allclose(actual, expected, rtol=0, atol=rel * float(np.max(np.abs(expected))))


def _wrap(d: float) -> float:
    return (d + 180.0) % 360.0 - 180.0


@pytest.mark.parametrize(
    "extra",
    [{}, {"counterweight": COUPLER_CW}, {"counterweight": COUPLER_CW, "extra_counterweights": (ROCKER_CW,)}],
    ids=["bare", "coupler-cw", "coupler-and-rocker-cw"],
)
def test_four_bar_at_a_closed_form_equals_general_kernels(extra: dict[str, object]) -> None:
    sc = _scenario(FOUR_BAR, "A", **extra)
    closed = compile_mechanism(FOUR_BAR, sc.counterweights, "A")
    general = compile_mechanism(four_bar_linkage(FOUR_BAR), sc.counterweights, "A")
    assert (closed.kind, general.kind) == (KIND_FOUR_BAR, KIND_GENERAL)
    a = _haines_of(sc, closed, 720, 1e-13, shipped_surface())
    b = _haines_of(sc, general, 720, 1e-13, shipped_surface())
    assert len(a.flypasts) == len(b.flypasts) >= 2 and a.critical == b.critical
    for fa, fb in zip(a.flypasts, b.flypasts, strict=True):
        assert fb.crank_angle == pytest.approx(fa.crank_angle, abs=1e-9)
        for name in ("Ru", "Rdot_v", "M0", "h1", "h3", "time_scale", "force_scale"):
            assert getattr(fb, name) == pytest.approx(getattr(fa, name), rel=1e-9), name
        assert abs(_wrap(fb.h2 - fa.h2)) < 1e-7
        _assert_same_matrix(fb.generalized_inertia, fa.generalized_inertia, 1e-9)


def _newton_euler_reaction(sc: Scenario, theta: np.ndarray) -> np.ndarray:
    """The reaction at the scenario's joint (on its second body from its first) by the closed-form Newton-Euler
    analyses of the slider-crank and the four-bar (no code shared with the general kernels)."""
    joint = sc.joint.name
    if isinstance(sc.mechanism, SliderCrank):
        na = nominal_analysis(sc, theta)
        return {"O2": na.crank_pivot_force, "A": na.bearing_force, "B": na.slider_pin_force}[joint]
    return four_bar_nominal(sc.mechanism, sc.counterweights, sc.omega, theta).joint_forces[joint]


NEW_JOINTS = [
    (SliderCrank(), "O2", {}),
    (SliderCrank(), "B", {}),
    (SliderCrank(), "B", {"counterweight": Counterweight(0.15, -0.087, -0.02)}),
    (FOUR_BAR, "O2", {}),
    (FOUR_BAR, "B", {"counterweight": COUPLER_CW}),
    (FOUR_BAR, "O4", {"extra_counterweights": (ROCKER_CW,)}),
]
NEW_IDS = [
    "slider-crank-O2",
    "slider-crank-B",
    "slider-crank-B-cw",
    "four-bar-O2",
    "four-bar-B",
    "four-bar-O4",
]


@pytest.fixture(scope="module")
def analyses() -> dict[str, tuple[Scenario, HainesAnalysis]]:
    out = {}
    for (mech, joint, kw), name in zip(NEW_JOINTS, NEW_IDS, strict=True):
        sc = _scenario(mech, joint, **kw)
        assert compile_mechanism(sc.mechanism, sc.counterweights, joint).kind == KIND_GENERAL
        out[name] = (sc, haines_parameters(sc))
    return out


@pytest.mark.parametrize("name", NEW_IDS)
def test_flypasts_at_a_new_joint_are_minima_of_the_newton_euler_reaction(
    analyses: dict[str, tuple[Scenario, HainesAnalysis]], name: str
) -> None:
    sc, ha = analyses[name]
    assert ha.joint == sc.joint.name and len(ha.flypasts) >= 2
    theta = np.linspace(0.0, 2 * np.pi, 3600, endpoint=False)
    scale = float(np.max(np.linalg.norm(_newton_euler_reaction(sc, theta), axis=1)))
    for fp in ha.flypasts:
        th = fp.crank_angle + np.array([-1e-4, 0.0, 1e-4])
        r = _newton_euler_reaction(sc, th)
        mag = np.linalg.norm(r, axis=1)
        assert mag[1] < mag[0] and mag[1] < mag[2]
        np.testing.assert_allclose(fp.Ru * fp.u, r[1], rtol=0, atol=1e-10 * scale)
        # the force rate: central differences of the Newton-Euler force (truncation ~ h^2 |R'''|)
        h = 1e-5
        rate = (_newton_euler_reaction(sc, np.array([fp.crank_angle + h]))[0]
                - _newton_euler_reaction(sc, np.array([fp.crank_angle - h]))[0]) * sc.omega / (2 * h)  # fmt: skip
        assert rate @ fp.v == pytest.approx(fp.Rdot_v, rel=1e-6)
        assert abs(rate @ fp.u) < 1e-6 * fp.Rdot_v  # |R| is stationary at a flypast


@pytest.mark.parametrize("name", NEW_IDS)
def test_inertia_and_rate_at_a_new_joint_match_the_analysis_module(
    analyses: dict[str, tuple[Scenario, HainesAnalysis]], name: str
) -> None:
    """M at the flypast against ``joint_inertia`` (a continuation sweep from crank angle 0, not the search's
    warm-started evaluations), dR/dt against ``joint_load_and_rate``; h2, h3 rebuilt from them."""
    sc, ha = analyses[name]
    theta = np.array([f.crank_angle for f in ha.flypasts])
    m = joint_inertia(sc.mechanism, sc.counterweights, sc.joint.name, theta)
    r, rdot = joint_load_and_rate(sc.mechanism, sc.counterweights, sc.joint.name, sc.omega, theta)
    for k, fp in enumerate(ha.flypasts):
        _assert_same_matrix(fp.generalized_inertia, m[k], 1e-10)
        np.testing.assert_allclose(fp.Ru * fp.u, r[k], rtol=0, atol=1e-10 * fp.Ru + 1e-12)
        assert rdot[k] @ fp.v == pytest.approx(fp.Rdot_v, rel=1e-9)
        mk = m[k]
        muu, mvv, muv = fp.u @ mk @ fp.u, fp.v @ mk @ fp.v, fp.u @ mk @ fp.v
        m0 = 0.5 * np.trace(mk)
        assert fp.M0 == pytest.approx(m0, rel=1e-12)
        assert fp.h3 == pytest.approx(np.hypot(0.5 * (mk[0, 0] - mk[1, 1]), mk[0, 1]) / m0, rel=1e-10)
        assert abs(_wrap(fp.h2 - np.degrees(np.arctan2(muv, 0.5 * (muu - mvv))))) < 1e-8
        e = sc.clearance
        assert fp.h1 == pytest.approx(
            fp.Ru / (fp.Rdot_v ** (2 / 3) * e ** (1 / 3) * m0 ** (1 / 3)), rel=1e-12
        )


@pytest.mark.parametrize("mechanism", [SliderCrank(), FOUR_BAR], ids=["slider-crank", "four-bar"])
def test_inertia_at_o2_is_the_crank_mass_plus_the_inertia_at_a(mechanism: object) -> None:
    """With the crank's rotation prescribed, an offset at O2 translates the crank (mass m2) and moves the pin A
    with it, so the rest of the mechanism sees it as an offset at A: M_O2 = m2 I + M_A."""
    theta = np.linspace(0.0, 2 * np.pi, 37)
    cw = (Counterweight(0.12, -0.05, 0.02),)
    m_o2 = joint_inertia(mechanism, cw, "O2", theta)
    if isinstance(mechanism, SliderCrank):
        m_a = generalized_inertia(Scenario(mechanism=mechanism, counterweight=cw[0]), theta)
    else:
        m_a = four_bar_nominal(mechanism, cw, 100.0, theta).generalized_inertia
    expected = m_a + mechanism.crank_mass * np.eye(2)  # type: ignore[attr-defined]
    _assert_same_matrix(m_o2, expected, 1e-10)
    sc = _scenario(mechanism, "O2", counterweight=cw[0])
    for fp in haines_parameters(sc).flypasts:
        idx = np.array([fp.crank_angle])
        m_expected = joint_inertia(mechanism, cw, "A", idx)[0] + mechanism.crank_mass * np.eye(2)  # type: ignore[attr-defined]
        _assert_same_matrix(fp.generalized_inertia, m_expected, 1e-10)


def test_h1_scaling_laws_at_a_new_joint() -> None:
    """h1 ~ e^(-1/3), independent of omega (R ~ omega^2, Rdot ~ omega^3); h2, h3 independent of both."""
    sc = _scenario(FOUR_BAR, "B", counterweight=COUPLER_CW)
    base = haines_parameters(sc)
    fast = haines_parameters(sc.with_omega(137.0))
    wide = haines_parameters(sc.with_clearance(8 * sc.clearance))
    for b, f, w in zip(base.flypasts, fast.flypasts, wide.flypasts, strict=True):
        assert f.crank_angle == pytest.approx(b.crank_angle, abs=1e-9)
        assert f.h1 == pytest.approx(b.h1, rel=1e-9) and w.h1 == pytest.approx(b.h1 / 2.0, rel=1e-12)
        assert f.h3 == pytest.approx(b.h3, rel=1e-10) and abs(_wrap(f.h2 - b.h2)) < 1e-7
        assert f.Ru == pytest.approx(b.Ru * (137.0 / 100.0) ** 2, rel=1e-10)


def test_batch_of_mixed_mechanisms_equals_single_calls() -> None:
    """One batched call over designs of different mechanisms and joints (one compiled call per structure)."""
    scs = [
        _scenario(SliderCrank(), "A", counterweight=Counterweight(0.15, -0.087, -0.02)),
        _scenario(FOUR_BAR, "A", counterweight=COUPLER_CW),
        _scenario(FOUR_BAR, "B"),
        _scenario(SliderCrank(), "A").with_omega(150.0),
        _scenario(FOUR_BAR, "B", counterweight=COUPLER_CW).with_clearance(2e-4),
    ]
    for hb, sc in zip(haines_parameters_batch(scs), scs, strict=True):
        hs = haines_parameters(sc)
        assert hb.joint == hs.joint == sc.joint.name
        assert len(hb.flypasts) == len(hs.flypasts)
        for a, b in zip(hb.flypasts, hs.flypasts, strict=True):
            assert (a.crank_angle, a.h1, a.h2, a.h3, a.margin) == (b.crank_angle, b.h1, b.h2, b.h3, b.margin)


def test_cycle_mean_inertia_at_any_joint() -> None:
    """The contact damping's effective mass: today's value at the slider-crank's A, and the mean Mohr centre of
    the closed-form four-bar inertia at A (an independent computation)."""
    sc = _scenario(SliderCrank(), "A", counterweight=Counterweight(0.15, -0.087, -0.02))
    th = np.linspace(0.0, 2.0 * np.pi, 360, endpoint=False)
    assert cycle_mean_inertia(sc) == float(np.mean(mohr_circle(generalized_inertia(sc, th)).centre))
    fb = _scenario(FOUR_BAR, "A", counterweight=COUPLER_CW)
    m = four_bar_nominal(FOUR_BAR, fb.counterweights, 100.0, th).generalized_inertia
    assert cycle_mean_inertia(fb) == pytest.approx(
        float(np.mean(0.5 * np.trace(m, axis1=1, axis2=2))), rel=1e-12
    )


@pytest.mark.parametrize("name", ["four-bar-B", "slider-crank-O2"])
def test_both_charts_at_a_new_joint(analyses: dict[str, tuple[Scenario, HainesAnalysis]], name: str) -> None:
    """The rigid chart's margins and the compliant chart's groups at a new joint come from h1-h3 and the
    joint's own M0 and contact only (Pi = sqrt(k e / F0), zeta = c / (2 sqrt(k M0)), c = 2 zeta_sim sqrt(k
    m_eff), m_eff the cycle-mean M0 at the joint)."""
    from clearance_env.haines.hparams import place_on_compliant
    from clearance_env.robust.chart import CompliantPhysicalMargin, RigidPhysicalMargin

    sc, ha = analyses[name]
    s = shipped_surface()
    for fp in ha.flypasts:
        assert fp.margin == pytest.approx(float(s(fp.h1, fp.h2)) - fp.h3, abs=1e-12)
        assert fp.physical_margin == pytest.approx(
            fp.h1 / float(s.h1_threshold(fp.h3, fp.h2)) - 1.0, rel=1e-12
        )
        assert fp.contact_lost_predicted is bool(fp.margin < 0.0)
    th = np.linspace(0.0, 2.0 * np.pi, 360, endpoint=False)
    m = joint_inertia(sc.mechanism, sc.counterweights, sc.joint.name, th)
    m_eff = float(np.mean(0.5 * np.trace(m, axis1=1, axis2=2)))
    k, zeta_sim = sc.joint.contact.stiffness, sc.joint.contact.damping_ratio
    assert scenario_contact(sc).damping == pytest.approx(2 * zeta_sim * math.sqrt(k * m_eff), rel=1e-12)
    placed = place_on_compliant(ha, sc, "solver")
    assert placed.joint == sc.joint.name
    for fp in placed.flypasts:
        c = fp.compliant
        assert c is not None and c.success
        assert c.pi == pytest.approx(math.sqrt(k * sc.clearance / fp.force_scale), rel=1e-12)
        assert c.zeta == pytest.approx(zeta_sim * math.sqrt(m_eff / fp.M0), rel=1e-12)
        assert c.contact_lost_predicted is bool(c.physical_margin < 0.0)
        q = CompliantPhysicalMargin().coordinates(fp, sc)
        np.testing.assert_allclose(q, [fp.h1, fp.h2, fp.h3, c.pi, c.zeta], rtol=1e-12)
        assert RigidPhysicalMargin().coordinates(fp, sc)[0] == fp.h1


def _start_direction_error(sc: Scenario, t: float) -> tuple[float, float, float]:
    """(|x| - e, |R|, angle between -x and R) of the order-1 start at ``t``."""
    r_vec = _newton_euler_reaction(sc, np.array([sc.omega * t]))[0]
    x = quasi_static_state(sc, t, order=1)[:2]
    along = -x / np.hypot(*x)
    angle = abs(math.atan2(along[1], along[0]) - math.atan2(r_vec[1], r_vec[0]))
    return float(np.hypot(*x) - sc.clearance), float(np.hypot(*r_vec)), angle


@pytest.mark.parametrize(("mechanism", "joint"), [(FOUR_BAR, "B"), (SliderCrank(), "O2"), (FOUR_BAR, "A")])
def test_quasi_static_start_at_a_new_joint_is_the_static_penetration_along_the_force(
    mechanism: object, joint: str
) -> None:
    """zeta = 0, no friction, order 1: x = -(e + |R| / k) u (x the journal on the second body minus the pin on
    the first, R the force on the second body), up to the change of M and h with the offset: the direction error
    (at most 1.3e-3 rad here at e = 50 um) shrinks at least 4 times when e does 16 times."""
    sc = _scenario(mechanism, joint).with_contact(damping_ratio=0.0)
    for t in (0.001, 0.02, 0.05):
        depth, force, angle = _start_direction_error(sc, t)
        assert depth == pytest.approx(force / 1e8, rel=2e-3)
        assert angle < 2e-3
        small = _start_direction_error(sc.with_clearance(sc.clearance / 16), t)[2]
        assert small < angle / 4


@pytest.mark.parametrize(
    "design",
    [(0.2, -0.1, 0.1), (0.3, -0.1, -0.1), (0.1, 0.0, -0.05), (0.05, 0.05, 0.05)],
    ids=["margin+0.33", "margin+20", "margin-0.41", "margin-0.70"],
)
def test_simulated_flypast_at_the_four_bars_a_agrees_with_the_rigid_chart_at_large_stiffness(
    design: tuple[float, float, float],
) -> None:
    """The flypast criterion's physics carries over to the four-bar: with a stiff contact (k = 1e11 N/m, the
    rigid chart's limit) the rigid simulator round each flypast, started in quasi-static contact, keeps or loses
    contact as the rigid chart predicts, flypast by flypast. (Near the threshold the two may differ: a design
    with physical margin +0.06 loses contact in its simulated window at k = 1e10 N/m and keeps it at 1e11 N/m;
    the window carries the force history's curvature and M's change, which the chart freezes.)"""
    from clearance_env.haines.flypast_simulation import simulated_flypast_criterion

    sc = _scenario(FOUR_BAR, "A").with_design(*design).with_contact(stiffness=1e11)
    ha = haines_parameters(sc)
    assert min(abs(f.physical_margin) for f in ha.flypasts) > 0.3
    crit = simulated_flypast_criterion(sc, ha)
    assert crit.success
    for fp, sim in zip(ha.flypasts, crit.flypasts, strict=True):
        assert sim.contact_lost is fp.contact_lost_predicted, (fp.crank_angle_deg, fp.physical_margin)
        if not sim.contact_lost:
            assert sim.min_force_over_f0 > 0.1
    assert crit.contact_lost_predicted is any(f.contact_lost_predicted for f in ha.flypasts)


def test_the_slider_cranks_fast_path_is_compile_mechanism_field_by_field(rng: np.random.Generator) -> None:
    """haines' per-design shortcut for the slider-crank at A gives exactly what compile_mechanism gives."""
    from clearance_env.haines._mechanism import scenario_mechanism
    from clearance_env.params import REFERENCE_DESIGNS, preset

    base = preset("paper")
    designs = [(cw.mass, cw.a, cw.b) for cw in REFERENCE_DESIGNS.values()]
    designs += [(rng.uniform(0, 0.3), rng.uniform(-0.2, 0.2), rng.uniform(-0.1, 0.1)) for _ in range(20)]
    mechs = [base.mechanism, SliderCrank(offset=-0.02, crank_length=0.04, slider_mass=0.2)]
    for mech in mechs:
        for m, a, b in designs:
            sc = Scenario(mechanism=mech).with_design(m, a, b)
            fast, full = scenario_mechanism(sc), compile_mechanism(sc.mechanism, sc.counterweights, "A")
            for name, x, y in zip(full._fields, fast, full, strict=True):
                if isinstance(y, np.ndarray):
                    assert x.dtype == y.dtype and np.array_equal(x, y), name
                else:
                    assert x == y, name
