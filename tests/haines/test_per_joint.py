"""Haines' prediction at each of several clearance joints (the other joints ideal), and the validity study's
statistics.

* one joint: exactly what ``clearance-env hparams --json`` prints, and at B exactly the single-joint analysis of
  ``replace(scenario, joint=B)`` whatever the other joints in the tuple;
* physics at B of the slider-crank: every flypast is a local minimum of the nominal reaction at B computed by
  :func:`clearance_env.mechanism.analysis.nominal_solution` (the force direction u is that reaction's), and the
  clearance enters only as Haines' scaling ``h1 ~ e^(-1/3)`` (angles, h2, h3 unchanged);
* the study's confusion counts on hand-made arrays, a small run repeated with the same seed, and the first design
  of each mechanism in ``results/multi_joint_validity.json`` rerun.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from clearance_env.haines.hparams import haines_parameters
from clearance_env.haines.per_joint import JointPrediction, joint_predictions
from clearance_env.mechanism.analysis import nominal_solution
from clearance_env.params import Counterweight, preset
from studies import multi_joint_validity as study
from tests.test_cli import run_cli

DESIGN = Counterweight(0.15, -0.0873, -0.0197)
"""A counterweight near the seed's margin-1.4 design (the CLI's --design 0.15,-0.0873,-0.0197)."""


def _scenario():  # type: ignore[no-untyped-def]
    return replace(preset("paper"), counterweight=DESIGN)


def test_one_joint_equals_the_hparams_command(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(
        capsys, "hparams", "--preset", "paper", "--design", "0.15,-0.0873,-0.0197", "--json"
    )
    assert code == 0
    cli = json.loads(out)
    sc = _scenario()
    p = joint_predictions(sc, (sc.joint,))["A"]
    d = p.to_dict()
    assert d["flypasts"] == cli["flypasts"]  # the same numbers, bit for bit (JSON round trip of floats)
    assert (d["critical"], d["critical_compliant"]) == (cli["critical"], cli["critical_compliant"])
    assert d["rigid_loss"] == any(f["contact_lost_predicted"] for f in cli["flypasts"])
    assert d["compliant_loss"] == any(f["contact_lost_predicted_compliant"] for f in cli["flypasts"])
    assert d["rigid_margin"] == min(f["physical_margin"] for f in cli["flypasts"])


def test_joint_b_is_the_single_joint_analysis_whatever_the_other_joints() -> None:
    sc = _scenario()
    a, b = sc.joint, replace(sc.joint, name="B")
    alone = haines_parameters(replace(sc, joint=b), compliant="solver")
    # A with another clearance and stiffness: B's prediction must not see it
    a_other = replace(a, clearance=2e-4, contact=replace(a.contact, stiffness=5e8))
    both = joint_predictions(sc, (a_other, b))
    assert list(both) == ["A", "B"]
    pb = both["B"]
    assert isinstance(pb, JointPrediction) and pb.joint == "B"
    assert pb.analysis.joint == "B" and pb.analysis.critical == alone.critical
    assert [f.as_dict() for f in pb.flypasts] == [f.as_dict() for f in alone.flypasts]
    assert pb.compliant_loss == any(f.compliant.contact_lost_predicted for f in alone.flypasts)


def test_flypasts_at_b_are_minima_of_the_nominal_reaction_and_scale_with_clearance() -> None:
    sc = _scenario()
    b = replace(sc.joint, name="B")
    p = joint_predictions(sc, (b,), compliant=None)["B"]
    assert len(p.flypasts) >= 2
    theta = np.array([[f.crank_angle - 1e-4, f.crank_angle, f.crank_angle + 1e-4] for f in p.flypasts])
    ns = nominal_solution(sc.mechanism, sc.omega, theta.ravel(), sc.counterweights)
    r = ns.joint_forces["B"].reshape(len(p.flypasts), 3, 2)
    scale = float(np.max(np.linalg.norm(r, axis=2)))
    for f, rk in zip(p.flypasts, r, strict=True):
        mag = np.linalg.norm(rk, axis=1)
        assert mag[1] < mag[0] and mag[1] < mag[2]  # a local minimum of |R_B|
        np.testing.assert_allclose(f.Ru * f.u, rk[1], rtol=0, atol=1e-9 * scale)
        # v: the side the force turns to, |u x v| = 1, u . v = 0
        rate = (rk[2] - rk[0]) / 2e-4
        assert float(np.dot(rate, f.v)) > 0 and abs(float(np.dot(f.u, f.v))) < 1e-12
    # Haines' scaling: T ~ e^(1/3), F0 ~ e^(1/3), h1 = R_u / F0 ~ e^(-1/3); the flypasts and h2, h3 stay
    q = joint_predictions(sc, (replace(b, clearance=8 * b.clearance),), compliant=None)["B"]
    for f, g in zip(p.flypasts, q.flypasts, strict=True):
        assert g.crank_angle == f.crank_angle and g.h2 == f.h2 and g.h3 == f.h3
        assert g.h1 == pytest.approx(f.h1 / 2, rel=1e-12)


def test_joint_predictions_refuses_bad_joints() -> None:
    sc = _scenario()
    with pytest.raises(ValueError, match="non-empty tuple of ClearanceJoint"):
        joint_predictions(sc, ())
    with pytest.raises(ValueError, match="must be distinct"):
        joint_predictions(sc, (sc.joint, sc.joint))
    with pytest.raises(ValueError, match="O4"):
        joint_predictions(sc, (replace(sc.joint, name="O4"),))  # the slider-crank has no O4


def test_study_statistics_on_hand_made_arrays() -> None:
    # eight designs: prediction, alone, together (True: contact lost)
    predicted = np.array([1, 1, 0, 0, 0, 0, 1, 0], dtype=bool)
    alone = np.array([1, 0, 0, 0, 1, 0, 1, 0], dtype=bool)
    together = np.array([1, 1, 1, 0, 0, 1, 0, 0], dtype=bool)
    others = np.array([0, 1, 0, 1, 0, 1, 0, 0], dtype=bool)  # some other joint lost in its own run
    s = study.joint_statistics(predicted, alone, together, others)
    t = s["vs_together"]
    assert (t["lost_both"], t["kept_both"], t["false_alarm"], t["missed"]) == (2, 3, 1, 2)
    assert t["agreement"] == 5 / 8
    a = s["vs_alone"]
    assert (a["lost_both"], a["kept_both"], a["false_alarm"], a["missed"]) == (2, 4, 1, 1)
    # kept alone: designs 1, 2, 3, 5, 7; of them lost together: 1, 2, 5; predicted safe among those: 2, 5
    assert (s["kept_alone"], s["induced"], s["induced_predicted_safe"]) == (5, 3, 2)
    assert s["of_kept_alone"] == 3 / 5
    assert s["recovered"] == 2  # designs 4 and 6: lost alone, kept together
    # kept alone with the others kept alone: 2, 7 (lost together: 2); with another lost alone: 1, 3, 5 (1, 5)
    assert (s["others_kept"], s["induced_others_kept"]) == (2, 1)
    assert (s["others_lost"], s["induced_others_lost"]) == (3, 2)
    with pytest.raises(ValueError, match="shapes"):
        study.joint_statistics(predicted, alone[:3], together)


def test_small_study_run_is_deterministic_with_the_seed() -> None:
    space = study.mechanism("slider-crank")[1]
    x = study.sample_designs(space, 2, seed=3)
    assert np.all(x >= space.lower) and np.all(x <= space.upper)
    assert np.array_equal(x, study.sample_designs(space, 2, seed=3))
    assert not np.array_equal(x, study.sample_designs(space, 2, seed=4))
    runs = [study.run(2, 0, 3, 2.0, 1) for _ in range(2)]
    strip = [[{k: v for k, v in r.items() if k != "wall"} for r in rows] for rows, _ in runs]
    assert strip[0] == strip[1]
    assert runs[0][1] == runs[1][1]
    assert runs[0][1]["slider-crank A+B"]["used"] == 2
    assert [r["design"] for r in strip[0]] == x.tolist()


def _verdicts(row: dict) -> tuple:  # type: ignore[type-arg]
    pred = {
        n: (p["rigid_loss"], p["compliant_loss"], p["flypasts_deg"]) for n, p in row["prediction"].items()
    }
    alone = {n: (a["lost"], a["losses_per_rev"]) for n, a in row["alone"].items()}
    together = {
        c: {n: (s["lost"], s["losses_per_rev"]) for n, s in t["joints"].items()}
        for c, t in row["together"].items()
    }
    return pred, alone, together


@pytest.mark.parametrize("mechanism", ["slider-crank", "four-bar"])
def test_first_design_of_the_shipped_study_is_reproduced(mechanism: str) -> None:
    """Regression against ``results/multi_joint_validity.json`` (``python -m studies.multi_joint_validity
    --designs 500 --four-bar-designs 500 --seed 0``): its first design of each mechanism, rerun, gives the same
    verdicts, flypast angles and loss counts."""
    doc = json.loads((study.RESULTS / "multi_joint_validity.json").read_text())
    shipped = next(r for r in doc["rows"] if r["mechanism"] == mechanism)
    task = study.tasks(mechanism, 1, doc["meta"]["seed"], doc["meta"]["revolutions"])[0]
    assert task["design"] == shipped["design"]
    assert _verdicts(study.design_task(task)) == _verdicts(shipped)
