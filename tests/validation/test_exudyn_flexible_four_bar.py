"""The Exudyn model of the flexible four-bar (validation.exudyn_flexible_four_bar): ANCF cable coupler and rocker.

* Quasi-static law: at 50 rad/s, far below the first bending mode (3166 rad/s), the midspan deflections of both
  pinned-pinned links relative to their chords equal the simply supported beam's under its own d'Alembert load,
  ``-5 m a_n(G) l^3 / (384 EI)``, from the closed-form rigid kinematics: measured max difference 0.21 % (coupler)
  and 0.18 % (rocker) of the peak over the second revolution (4 elements a link, h = 4e-5 s; the same with 8
  elements or h = 2e-5 s). The bound 0.6 % fails for a wrong section (EI), mass, damping that does not decay
  the start transient, or a wrong sign of the deflection (200 %). At 100 rad/s the difference grows to
  0.67 % / 0.71 % (slow test): the dynamic response and the axial force's effect, both of relative order
  omega^2.
* Stiff limit against the package: with E x 1e4 and ideal joints the force at A equals the package's nominal
  reaction of the rigid four-bar (``mechanism.analysis.joint_load_and_rate``): measured 3e-4 of the peak at
  h = 1e-5 s, 4 elements a link (generalized-alpha's error; steel gives 17 % over this first revolution, mostly
  the ringing of the undeformed start, so the bound 1e-3 tells the two apart). With the clearance (50 um, the
  same explicit contact law), over the first tenth of a revolution (free flight of the centred journal, the
  first impact, contact), Exudyn's |F_A| against ``simulate_rigid``: RMS difference measured 0.72 % at
  h = 5e-7 s with 4 or 8 coupler elements (0.98 % at 1e-6 s: the difference is the step's, not the mesh's;
  the rigid Exudyn model of the four-bar check gives 0.23 % at 1e-6 s); steel gives 55 %. Bound 1.5 %.
* Damping: each ANCF element carries its link's ``beta EI`` and ``beta EA``, ``beta = 2 zeta / w1`` at the link's
  own first pinned-pinned mode, as the package damps each link: the rocker's ``beta`` is ``(l4 / l3)^2`` of the
  coupler's (``w1 = (pi / l)^2 d sqrt(E / (12 rho))`` for these sections), and each ``w1`` equals the package's
  finite-element one within 1e-5.
* The package's flexible four-bar (``FlexibleLinks(flexible=...)``), where the package has it: pin force and
  deflections within 2 % of Exudyn's (slow; ideal joints, coupler and rocker flexible; and with the clearance,
  coupler and rocker flexible, the report's case (c'), measured 0.31 % / 0.64 % / 1.08 %).

Skipped, with the reason, only when Exudyn (the optional extra ``validate``) is not installed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip(
    "exudyn",
    reason="the Exudyn cross-checks need Exudyn: install the optional extra, pip install -e '.[validate]'",
)

from clearance_env.params import Counterweight
from validation import exudyn_flexible_four_bar as ff
from validation.common import last_revolution, trace_difference
from validation.exudyn_four_bar import EXAMPLE, default_cases

OMEGA = 100.0
CASE = default_cases(EXAMPLE, OMEGA, [5e-5], [Counterweight()])[0]


def _quasi_static_error(omega: float, step: float) -> tuple[float, float]:
    settings = ff.FlexFourBarSettings(step, 4, 4, clearance=False)
    run = ff.run_exudyn(EXAMPLE, omega, None, settings, 2.0, 0.0)
    keep, _ = last_revolution(run.t, run.t[-1], omega)
    q3, q4 = ff.quasi_static_deflection(EXAMPLE, omega, omega * run.t[keep])
    assert run.rocker_deflection is not None
    e3 = float(np.max(np.abs(run.coupler_deflection[keep] - q3)) / np.max(np.abs(q3)))
    e4 = float(np.max(np.abs(run.rocker_deflection[keep] - q4)) / np.max(np.abs(q4)))
    return e3, e4


def test_quasi_static_deflection_at_low_speed() -> None:
    e3, e4 = _quasi_static_error(50.0, 4e-5)
    assert e3 < 0.006, f"coupler: {100 * e3:.2f} % of the peak"
    assert e4 < 0.006, f"rocker: {100 * e4:.2f} % of the peak"


@pytest.mark.slow
def test_quasi_static_error_grows_with_speed() -> None:
    """The departure from the quasi-static law is of relative order omega^2: x2 speed -> about x4 (3.2 and 3.9
    measured; the bounds 2..8 fail for an error that does not grow, e.g. a wrong EI, or a resonance)."""
    low = _quasi_static_error(50.0, 4e-5)
    high = _quasi_static_error(100.0, 1e-5)
    for lo, hi in zip(low, high, strict=True):
        assert 2.0 < hi / lo < 8.0, (low, high)


def test_stiff_ideal_four_bar_gives_the_package_nominal_reaction() -> None:
    stiff = ff.FlexFourBarSettings(
        1e-5,
        4,
        4,
        clearance=False,
        youngs_modulus=ff.STEEL_E * ff.STIFF_FACTOR,
        newton_absolute_tolerance=ff.STIFF_NEWTON_ABSOLUTE_TOLERANCE,
    )
    run = ff.run_exudyn(EXAMPLE, OMEGA, None, stiff, 1.0, 0.0)
    keep = run.t >= 0.05 * run.t[-1]  # generalized-alpha's start transient
    ref = ff.package_rigid_pin_force(CASE, OMEGA * run.t[keep])
    err = float(np.max(np.linalg.norm(run.force[keep] - ref, axis=1)) / np.max(np.linalg.norm(ref, axis=1)))
    assert err < 1e-3, err
    assert np.max(np.abs(run.coupler_deflection)) < 1e-8  # 1e-4 of steel's 70 um


WINDOW = 0.1
"""Revolutions of the clearance comparison (free flight, the first impact, contact)."""


def test_stiff_clearance_four_bar_agrees_with_simulate_rigid() -> None:
    from clearance_env.rigid import simulate_rigid

    step = 5e-7
    stiff = ff.FlexFourBarSettings(
        step,
        4,
        0,
        clearance=True,
        youngs_modulus=ff.STEEL_E * ff.STIFF_FACTOR,
        newton_absolute_tolerance=ff.STIFF_NEWTON_ABSOLUTE_TOLERANCE,
    )
    run = ff.run_exudyn(EXAMPLE, OMEGA, CASE.contact, stiff, WINDOW, 0.0)
    pk = simulate_rigid(
        ff.package_scenario(CASE), revolutions=1.0, transient_revolutions=0.0, samples_per_revolution=36000
    )
    m = pk.t <= WINDOW * CASE.period * (1.0 + 1e-12)
    _, _, rel = trace_difference(pk.t[m], pk.normal_force[m], run.t, run.normal_force, 0.0)
    assert rel < 0.015, f"RMS |F_A| difference {100 * rel:.2f} %"
    t_impact = run.t[np.argmax(run.normal_force > 0.0)]
    first_impact = float(pk.event_times[pk.event_kinds == 1][0])
    assert abs(t_impact - first_impact) < 2 * step


def test_settings_refuse_bad_values() -> None:
    with pytest.raises(ValueError, match="coupler_elements = 3"):
        ff.FlexFourBarSettings(1e-6, coupler_elements=3)
    with pytest.raises(ValueError, match="rocker_elements = 1"):
        ff.FlexFourBarSettings(1e-6, rocker_elements=1)
    with pytest.raises(ValueError, match="step = 0"):
        ff.FlexFourBarSettings(0.0)
    with pytest.raises(ValueError, match="coupler_inertia"):
        ff.require_uniform_links(ff.FourBarData(coupler_inertia=1e-3), ("coupler",))


@pytest.mark.slow
def test_package_flexible_four_bar_agrees_with_exudyn() -> None:
    """Ideal joints, coupler and rocker flexible, steel, 3 revolutions at 100 rad/s (2 discarded: the start
    transient decays as exp(-zeta w1 t)): the package's pin force and deflections within 2 % (RMS of the
    difference over the RMS) of Exudyn's. The package's sections without rotary inertia, as Exudyn's cable; its
    damping is per link at the link's own first mode in both (module docstring)."""
    pk = ff.run_package_flexible(CASE, ("coupler", "rocker"), False, 3.0, 2.0, 3600, rotary_inertia=False)
    settings = ff.FlexFourBarSettings(5e-6, 8, 8, clearance=False)
    run = ff.run_exudyn(EXAMPLE, OMEGA, None, settings, 3.0, 2.0 * CASE.period)
    t0 = 2.0 * CASE.period
    res = pk.result
    _, _, rel_f = trace_difference(res.t, res.normal_force, run.t, run.normal_force, t0)
    assert rel_f < 0.02
    assert pk.coupler_deflection is not None and pk.rocker_deflection is not None
    assert run.rocker_deflection is not None
    _, _, rel_3 = trace_difference(res.t, pk.coupler_deflection, run.t, run.coupler_deflection, t0)
    _, _, rel_4 = trace_difference(res.t, pk.rocker_deflection, run.t, run.rocker_deflection, t0)
    assert rel_3 < 0.02 and rel_4 < 0.02, (rel_3, rel_4)
    assert math.isfinite(pk.wall_time_s)


def test_each_ancf_element_is_damped_at_its_own_links_first_mode() -> None:
    """The built model's coupler and rocker elements carry ``beta EI`` and ``beta EA`` of their own link:
    the rocker's beta is (l4 / l3)^2 of the coupler's, each ``w1`` the package's finite-element mode (1e-5)."""
    from clearance_env.flexible import FlexibleLinks
    from clearance_env.flexible_linkage import build_linkage_model

    settings = ff.FlexFourBarSettings(1e-5, 4, 4, clearance=False)
    beta = ff.link_damping(EXAMPLE, settings)
    ratio = (EXAMPLE.rocker_length / EXAMPLE.coupler_length) ** 2
    assert beta["rocker"] / beta["coupler"] == pytest.approx(ratio, rel=1e-12)
    links = FlexibleLinks(flexible=("coupler", "rocker"), clearance=False, rotary_inertia=False)
    model = build_linkage_model(ff.package_scenario(CASE), links)
    w1 = {b.name: b.first_bending_frequency for b in model.beams if b.flexible}
    for body in ("coupler", "rocker"):
        assert beta[body] == pytest.approx(2.0 * links.damping_ratio / w1[body], rel=1e-5), body
    _sc, mbs, _sensors = ff.build_model(EXAMPLE, OMEGA, None, settings)
    cables = [mbs.GetObject(i) for i in range(mbs.systemData.NumberOfObjects())]
    cables = [o for o in cables if "bendingDamping" in o]
    assert len(cables) == 8
    sections = {
        "coupler": ff.Section.of_link(EXAMPLE.coupler_length, EXAMPLE.coupler_mass, settings.youngs_modulus),
        "rocker": ff.Section.of_link(EXAMPLE.rocker_length, EXAMPLE.rocker_mass, settings.youngs_modulus),
    }
    for body, elements in (("coupler", cables[:4]), ("rocker", cables[4:])):
        sec = sections[body]
        for o in elements:
            assert o["bendingDamping"] == pytest.approx(beta[body] * sec.bending_stiffness, rel=1e-12), body
            assert o["axialDamping"] == pytest.approx(beta[body] * sec.axial_stiffness, rel=1e-12), body


@pytest.mark.slow
def test_package_flexible_four_bar_with_clearance_agrees_with_exudyn() -> None:
    """The report's case (c'): clearance at A (50 um), coupler and rocker flexible, steel, 4 revolutions at
    100 rad/s (the first discarded), Exudyn at h = 1e-6 s with 8 + 8 elements: both keep contact, and the
    package's pin force is within 1 %, the deflections within 2 % (RMS of the difference over the RMS) of
    Exudyn's (measured 0.31 %, 0.64 %, 1.08 %; with the rocker damped at the coupler's beta instead: 2.34 %,
    2.93 %, 9.27 %)."""
    t0 = CASE.period
    pk = ff.run_package_flexible(CASE, ("coupler", "rocker"), True, 4.0, 1.0, 7200, rotary_inertia=False)
    run = ff.run_exudyn(EXAMPLE, OMEGA, CASE.contact, ff.FlexFourBarSettings(1e-6, 8, 8), 4.0, t0)
    res = pk.result
    assert res.statistics.loss_events_per_rev == run.statistics.loss_events_per_rev == 0.0
    _, _, rel_f = trace_difference(res.t, res.normal_force, run.t, run.normal_force, t0)
    assert pk.coupler_deflection is not None and pk.rocker_deflection is not None
    assert run.rocker_deflection is not None
    _, _, rel_3 = trace_difference(res.t, pk.coupler_deflection, run.t, run.coupler_deflection, t0)
    _, _, rel_4 = trace_difference(res.t, pk.rocker_deflection, run.t, run.rocker_deflection, t0)
    assert rel_f < 0.01 and rel_3 < 0.02 and rel_4 < 0.02, (rel_f, rel_3, rel_4)
