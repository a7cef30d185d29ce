"""The four-bar's design of ``results/design_four_bar/design.json`` (``clearance-env design --config
examples/four_bar.toml --out results/design_four_bar``: searched and verified on the flexible four-bar, every
link a steel beam) re-simulated at its worst verification point.

The committed file is the regression reference: its design, worst point and worst steady min force ratio. The slow
test runs that point again to steady state with the file's criterion (:func:`clearance_env.robust.verify.
steady_point`, 8-24 revolutions, 9000 samples a revolution) and checks the ratio against the stored one and the
verdict against the requirement: it fails when the flexible linkage model, the study file or the verification's
steady-state judgement changes the answer, or when the stored verdict contradicts the requirement.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from clearance_env.robust.config import load_study
from clearance_env.robust.envelope import EnvelopePoint
from clearance_env.robust.verify import steady_point

ROOT = Path(__file__).resolve().parents[2]
DESIGN = ROOT / "results" / "design_four_bar" / "design.json"


def _stored() -> dict:
    return json.loads(DESIGN.read_text(encoding="utf-8"))


def test_the_committed_design_is_the_flexible_study_of_the_example() -> None:
    """design.json was made from examples/four_bar.toml on the flexible verification; its design lies in the
    file's box, its objective is the file's J of it, and its verdict is that of its rows."""
    data = _stored()
    study = load_study(ROOT / "examples" / "four_bar.toml")
    assert data["config"] == "examples/four_bar.toml" and data["verification_model"] == "flexible"
    assert data["method"] == study.method
    x = np.array([data["design"][k] for k in ("m", "a", "b")])
    lo, hi = study.problem().bounds.lower, study.problem().bounds.upper
    assert np.all(x >= lo) and np.all(x <= hi)
    assert data["objective"] == pytest.approx(study.problem().objective(x), rel=1e-9)
    need = data["min_force_ratio_required"]
    assert need == study.requirement.min_force_ratio
    rows = data["verification"]
    assert data["passed"] == all(r["passed"] for r in rows)
    assert data["worst_min_force_ratio"] == pytest.approx(min(r["min_force_ratio"] for r in rows), abs=1e-12)


@pytest.mark.slow
def test_the_committed_design_at_its_worst_point_on_the_flexible_four_bar() -> None:
    """The worst point again, to steady state on the flexible four-bar: the stored ratio within 1e-3 of the
    bearing force (tolerances for other CPUs' round-off), the stored loss events a revolution and revolutions
    simulated, and the requirement met exactly when the file says the design passed (the committed design fails:
    1.33 losses a revolution at 137.7 rad/s, 300 um, 2e8 N/m)."""
    data = _stored()
    study = load_study(ROOT / "examples" / "four_bar.toml")
    x = np.array([data["design"][k] for k in ("m", "a", "b")])
    wp = data["worst_point"]
    point = EnvelopePoint(wp["omega"], wp["clearance"], wp["stiffness"])
    vo = study.verify_options()
    got = steady_point(
        (
            study.problem().scenario_for(x),
            study.envelope,
            point,
            "flexible",
            vo["simulation_options"],
            vo["criterion"],
        )
    )
    assert got.min_force_ratio == pytest.approx(data["worst_min_force_ratio"], abs=1e-3)
    row = next(
        r
        for r in data["verification"]
        if (r["omega"], r["clearance"], r["stiffness"]) == (wp["omega"], wp["clearance"], wp["stiffness"])
    )
    assert got.loss_events_per_rev == pytest.approx(row["loss_events_per_rev"], abs=1e-9)
    assert got.revolutions == row["revolutions"] and got.converged == row["converged"]
    meets = got.loss_events_per_rev == 0.0 and got.min_force_ratio >= data["min_force_ratio_required"]
    assert meets == data["passed"], (got.min_force_ratio, got.loss_events_per_rev)
