"""The Exudyn flexible model with a counterweight (ANCF coupler and crank, the mass on a rigid arm at the
coupler's A node) against simulate_flexible, for the seed's margin-1.4 design (0.1605 kg, a = -0.1177 m,
b = -0.0542 m: station l3/2 + a = -0.042 m, beyond the A end).

* Ideal joint A, one revolution from the start, Exudyn h = 1e-5 s: the pin force depends on the
  counterweight's mass and on where it sits, so a wrong arm, offset sign or attachment shows. Measured RMS
  difference of |F| 0.15 % of its RMS (tolerance 0.5 %); the same Exudyn model with b of the opposite sign
  differs by 20 % (asserted > 5 %: the check can fail).
* Clearance, the first tenth of a revolution (free flight of the centred journal, the first impact, contact),
  Exudyn h = 1e-6 s: measured 0.47 % RMS (tolerance 1 %), 0.07 % in the force vector at the window's end
  (tolerance 0.5 %).
* Slow: the steady state at the reference point (100 rad/s, 50 um, 1e8 N/m), 3 revolutions with the first
  discarded, Exudyn h = 2e-6 s: both keep contact, minimum and maximum force within 1 % (the full check,
  ``python -m validation.exudyn_counterweight``, 6 revolutions with 2 discarded, finds 197.33 / 537.8 N in
  Exudyn against 197.67 / 537.6 N in clearance-env).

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

from clearance_env.flexible import FlexibleLinks, simulate_flexible
from clearance_env.params import Scenario
from validation import exudyn_counterweight, exudyn_flexible
from validation.common import trace_difference

SEED = exudyn_counterweight.SEED_MARGIN_14


def _scenario(paper: Scenario, b: float = SEED.b) -> Scenario:
    return paper.with_design(SEED.mass, SEED.a, b)


def _beta(scenario: Scenario) -> float:
    return exudyn_flexible.package_damping(scenario, exudyn_flexible.STEEL_E, exudyn_flexible.DAMPING_RATIO)[
        0
    ]


def _exudyn(
    scenario: Scenario, step: float, revolutions: float, clearance: bool
) -> exudyn_flexible.ExudynRun:
    settings = exudyn_flexible.FlexSettings(step, elements=8, crank_elements=4, clearance=clearance)
    return exudyn_flexible.run_exudyn(scenario, settings, revolutions, 0.0, _beta(scenario))


def test_counterweight_arm_ideal_joint_agrees_with_simulate_flexible(paper: Scenario) -> None:
    sc = _scenario(paper)
    assert SEED.a + 0.5 * sc.mechanism.coupler_length < 0.0  # the arm case: beyond the A end
    pk = simulate_flexible(
        sc,
        links=FlexibleLinks(clearance=False),
        revolutions=1,
        transient_revolutions=0,
        samples_per_revolution=3600,
    )
    ex = _exudyn(sc, 1e-5, 1.0, clearance=False)
    rms, _, rel = trace_difference(pk.t, pk.normal_force, ex.t, ex.normal_force, 0.0)
    assert rel < 0.005, f"RMS |F| difference {rms:.2f} N = {100 * rel:.2f} %"
    flipped = _exudyn(_scenario(paper, -SEED.b), 1e-5, 1.0, clearance=False)
    rel_flipped = trace_difference(pk.t, pk.normal_force, flipped.t, flipped.normal_force, 0.0)[2]
    assert rel_flipped > 0.05, f"b of the opposite sign differs by only {100 * rel_flipped:.2f} %"


def test_counterweight_with_clearance_first_impact_agrees(paper: Scenario) -> None:
    sc = _scenario(paper)
    window = 0.1
    ex = _exudyn(sc, 1e-6, window, clearance=True)
    pk = simulate_flexible(sc, revolutions=1, transient_revolutions=0, samples_per_revolution=36000)
    m = pk.t <= window * 2.0 * math.pi / sc.omega * (1.0 + 1e-12)
    rms, _, rel = trace_difference(pk.t[m], pk.normal_force[m], ex.t, ex.normal_force, 0.0)
    assert rel < 0.01, f"RMS |F| difference {rms:.2f} N = {100 * rel:.2f} %"
    end = np.linalg.norm(ex.force[-1] - pk.contact_force[m][-1]) / np.linalg.norm(pk.contact_force[m][-1])
    assert end < 0.005


@pytest.mark.slow
def test_counterweight_steady_state_at_the_reference_point(paper: Scenario) -> None:
    point = exudyn_counterweight.POINTS[2]
    assert (point.design, point.omega, point.clearance, point.stiffness) == (SEED, 100.0, 5e-5, 1e8)
    result = exudyn_counterweight.check_point(
        point,
        3.0,
        1.0,
        [exudyn_flexible.FlexSettings(2e-6, elements=8, crank_elements=4, clearance=True)],
        package_variants=False,
        log=lambda _: None,
    )
    pk, ex = result.package[0], result.exudyn[0]
    assert pk.losses_per_rev == ex.losses_per_rev == 0.0
    assert ex.min_force == pytest.approx(pk.min_force, rel=0.01)
    assert ex.max_force == pytest.approx(pk.max_force, rel=0.01)


def test_current_design_points_are_the_verification_worst_points() -> None:
    """Points 5-7 are the design and the three worst points of ``results/design_paper/design.json`` (the
    output of ``clearance-env design --config examples/paper.toml``): regenerating that file with another
    design or other worst points fails this until the points are updated."""
    import json

    from validation.common import ROOT

    data = json.loads((ROOT / "results" / "design_paper" / "design.json").read_text())
    design = exudyn_counterweight.ROBUST_DESIGN_DIPS
    assert (design.mass, design.a, design.b) == pytest.approx(
        (data["design"]["m"], data["design"]["a"], data["design"]["b"]), abs=1e-5
    )
    verified = [*data["verification"], *data["worst_neighbourhood"], *data["dips"]]
    worst = sorted(
        {(p["omega"], p["clearance"], p["stiffness"]): p["min_force_ratio"] for p in verified}.items(),
        key=lambda item: item[1],
    )
    points = exudyn_counterweight.POINTS[4:7]
    assert all(pt.design == design for pt in points)
    # the worst point, the worst at 2e8 N/m, the worst at 5e7 N/m outside the first one's 0.5 rad/s band
    first = worst[0][0]
    stiff = next(key for key, _ in worst if key[2] == 2e8)
    other = next(key for key, _ in worst if key[2] == 5e7 and abs(key[0] - first[0]) > 0.5)
    for pt, key in zip(points, (first, stiff, other), strict=True):
        assert (pt.omega, pt.clearance, pt.stiffness) == pytest.approx(key, abs=1e-4)
