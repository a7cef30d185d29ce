"""The two-joint Exudyn cross-check (validation.exudyn_two_joint): clearance at A and B at once.

* Contact parameters: each joint's damping ``c_i = 2 zeta sqrt(k M0_i)`` given to both codes is the package's
  own default (``simulate_rigid_multi`` with the damping ratio gives the same statistics as with these explicit
  ``c_i``), and ``M0`` at A equals the independent routes (slider-crank: ``cycle_mean_inertia``; four-bar: the
  closed form of ``validation.exudyn_four_bar``).
* Agreement at a short horizon on the two cases that are not step-sensitive (the full comparison,
  ``results/exudyn_two_joint_comparison.md``): the seed's slider-crank, original mechanism, and the four-bar
  of ``examples/four_bar.toml`` with its coupler counterweight; 2 revolutions from the centred start, the
  first discarded, Exudyn at h = 4e-6 s. Measured at this step: losses per revolution equal at both joints
  (4 and 5; 0 and 3), first losses within 0.02 deg, maximum force within 0.2 %, the RMS of the force traces
  within 0.1 %, the RMS of their difference 0.28 to 1.07 % of the package's RMS. The bounds (equal counts,
  0.1 deg, 1 %, 1 %, 2.5 %) fail for a wrong damping at either joint (the losses move), a wrong joint
  convention or body (tens of percent), or a wrong start state.
* ``slow``: the full comparison (4 revolutions, Exudyn h = 1e-6 and 5e-7 s, the step-sensitive cases run long)
  through the script's ``main``; in every case that is not step-sensitive, losses per revolution equal and
  forces within 2 % at both joints.

Skipped, with the reason, only when Exudyn (the optional extra ``validate``) is not installed.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

pytest.importorskip(
    "exudyn",
    reason="the Exudyn cross-checks need Exudyn: install the optional extra, pip install -e '.[validate]'",
)

from clearance_env.contact import cycle_mean_inertia
from clearance_env.rigid_multi import simulate_rigid_multi
from validation import exudyn_four_bar, exudyn_rigid
from validation import exudyn_two_joint as tj
from validation.exudyn_rigid import ExudynSettings

REVOLUTIONS = 2.0
TRANSIENT = 1.0
STEP = 4e-6
"""Exudyn step of the fast agreement test [s]."""
SAMPLES = 3600


@pytest.fixture(scope="module")
def cases() -> dict[str, tj.TwoJointCase]:
    return {c.name: c for c in tj.default_cases()}


def test_damping_is_the_package_default_and_m0_matches_independent_routes(
    cases: dict[str, tj.TwoJointCase],
) -> None:
    sc = cases["slider-crank original"]
    assert sc.m0["A"] == pytest.approx(cycle_mean_inertia(sc.scenario), rel=1e-12)
    for name in ("four-bar", "four-bar counterweight"):
        case = cases[name]
        data = exudyn_four_bar.FourBarData.from_mechanism(case.scenario.mechanism)
        assert data == exudyn_four_bar.EXAMPLE  # the file's four-bar is the one of the single-joint check
        m0 = exudyn_four_bar.cycle_mean_m0(data, case.scenario.counterweight)
        assert case.m0["A"] == pytest.approx(m0, rel=1e-10)
    # B: the inertia seen at the wrist pin is smaller than at the crank pin (the crank side is held)
    assert all(c.m0["B"] < c.m0["A"] for c in cases.values())
    explicit = simulate_rigid_multi(sc.scenario, sc.joints, revolutions=REVOLUTIONS)
    default = simulate_rigid_multi(sc.scenario, sc.default_joints, revolutions=REVOLUTIONS)
    for j in tj.JOINTS:
        a, b = explicit.joints[j], default.joints[j]
        assert a.loss_crank_angles_deg == b.loss_crank_angles_deg
        assert a.max_contact_force == b.max_contact_force


def test_builders_refuse_joints_they_do_not_model(cases: dict[str, tj.TwoJointCase]) -> None:
    case = cases["slider-crank original"]
    contact = case.contacts()["A"]
    with pytest.raises(ValueError, match=re.escape("contacts names the joints ['A', 'O']")):
        exudyn_rigid.build_joints_model(case.scenario, {"A": contact, "O": contact})
    with pytest.raises(ValueError, match=re.escape("contacts names the joints ['O2']")):
        exudyn_four_bar.build_joints_model(
            exudyn_four_bar.EXAMPLE, case.scenario.counterweight, 100.0, {"O2": contact}
        )


@pytest.mark.parametrize("name", ["slider-crank original", "four-bar counterweight"])
def test_two_joint_exudyn_model_agrees_with_simulate_rigid_multi(
    cases: dict[str, tj.TwoJointCase], name: str
) -> None:
    case = cases[name]
    pk = tj.run_package(case, REVOLUTIONS, TRANSIENT, SAMPLES, checks=False)
    ex = tj.run_exudyn(case, ExudynSettings(STEP), REVOLUTIONS, TRANSIENT * case.period)
    cmp = tj.CaseComparison(case, pk, [ex])
    for j in tj.JOINTS:
        g = tj.joint_agreement(cmp, j)
        assert tj.loss_count(ex.joints[j].statistics) == tj.loss_count(pk.result.joints[j]), (j, g)
        if g.first_loss_package is not None:
            assert g.first_loss_exudyn is not None
            assert abs(g.first_loss_exudyn - g.first_loss_package) < 0.1, (j, g)
        assert abs(g.relative_max) < 0.01, (j, g)
        assert abs(g.min_exudyn - g.min_package) <= 0.01 * g.max_package, (j, g)
        assert abs(g.rms_exudyn - g.rms_package) < 0.01 * g.rms_package, (j, g)
        assert g.relative_rms_difference < 0.025, (j, g)
        # the sampled package trace is the statistics' solution: it can only miss losses (a free flight shorter
        # than a sample), and its peak lies within 1 % of the located one (measured 0.1 % at 0.1 deg)
        trace = pk.trace_statistics[j]
        n_package, n_trace = tj.loss_count(pk.result.joints[j]), tj.loss_count(trace)
        assert n_trace <= n_package and (n_trace > 0) == (n_package > 0), (j, n_trace, n_package)
        assert abs(trace.max_contact_force - g.max_package) < 0.01 * g.max_package


@pytest.mark.slow
def test_full_two_joint_comparison(tmp_path: Path) -> None:
    """The script's full run: in the cases that are not step-sensitive, equal losses and forces within 2 %."""
    pytest.importorskip("matplotlib", reason="the cross-check's figure needs the optional extra 'plot'")
    assert tj.main(["--out-dir", str(tmp_path)]) == 0
    report = (tmp_path / "exudyn_two_joint_comparison.md").read_text()
    assert (tmp_path / "exudyn_two_joint_comparison.png").stat().st_size > 0
    verdicts = [
        line for line in report.splitlines() if line.startswith("* ") and "(not step-sensitive" in line
    ]
    assert len(verdicts) >= 2, report
    for line in verdicts:
        assert "DIFFERENT" not in line, line
        for value in re.findall(r"(?:max|min) F ([-+\d.]+) %", line) + re.findall(r"RMS dF ([\d.]+) %", line):
            assert abs(float(value)) < 2.0, line
