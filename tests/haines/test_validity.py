"""Validity map: each row is the physics of its design, the tables count right, the command and its report."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from clearance_env.cli import main
from clearance_env.contact import cycle_mean_inertia, resolve_contact
from clearance_env.haines.compliant import compliant_indicator, contact_groups
from clearance_env.haines.hparams import haines_parameters
from clearance_env.haines.validity import (
    MARGIN_BIN_EDGES,
    PREDICTORS,
    confusion,
    random_designs,
    stratification_margin,
    stratified_designs,
    summarize,
    truth_at,
    validity_task,
    validity_tasks,
)
from clearance_env.params import REFERENCE_DESIGNS, preset
from clearance_env.sweep import row_differences, run_sweep

REF = np.array([[cw.mass, cw.a, cw.b] for cw in REFERENCE_DESIGNS.values()])


@pytest.fixture(scope="module")
def reference_rows() -> list[dict]:
    return [validity_task(t) for t in validity_tasks(REF, [1e8], revolutions=4.0)]


def test_rows_are_the_physics_of_the_reference_designs(reference_rows: list[dict]) -> None:
    """k = 1e8 N/m: the original and margin-0.0 designs lose contact in steady running, 5 and 4 times a
    revolution, the Table 2 margin designs keep it; the simulated flypast says the same; the compliant
    solver's indicator is the direct solve of the flypast problem at the design's groups."""
    lost = [truth_at(r, 3) for r in reference_rows]
    assert lost == [True, True, False, False]
    assert reference_rows[0]["truth"]["losses_per_revolution"] == [5, 5, 5]
    assert reference_rows[1]["truth"]["losses_per_revolution"] == [4, 4, 4]
    assert [r["predictions"]["simulated_flypast"] for r in reference_rows] == lost
    assert [r["predictions"]["rigid_chart"] for r in reference_rows] == [True, True, False, False]
    sc = preset().with_design(*REF[0])
    rc = resolve_contact(sc.joint.contact, sc.clearance, cycle_mean_inertia(sc))
    for fp, f in zip(reference_rows[0]["flypasts"], haines_parameters(sc).flypasts, strict=True):
        ct = contact_groups(f, rc)
        assert (
            fp["pi"] == ct.pi
            and fp["solver_indicator"] == compliant_indicator(f.h1, f.h2, f.h3, ct).indicator
        )
        assert fp["rigid_physical_margin"] == f.physical_margin


def test_confusion_counts() -> None:
    p = np.array([True, True, False, False, True])
    t = np.array([True, False, False, True, True])
    c = confusion(p, t)
    assert (c["lost_both"], c["kept_both"], c["false_alarm"], c["missed"]) == (2, 1, 1, 1)
    assert c["agreement"] == pytest.approx(3 / 5)


def test_summary_tables(reference_rows: list[dict]) -> None:
    s = summarize(reference_rows, 3)
    k = s["by_stiffness"]["1e+08"]
    assert k["designs"] == 4 and k["lost_fraction"] == 0.5
    assert k["confusion"]["simulated_flypast"]["agreement"] == 1.0
    assert k["first_loss_revolution_counts"] == [2, 0, 0]
    assert sum(b["designs"] for b in s["by_pi"]) == 4
    # the covering margin of a chart is the largest margin of a losing design
    worst = [min(fp["rigid_physical_margin"] for fp in r["flypasts"]) for r in reference_rows]
    assert k["covering_margins"]["rigid_chart"]["largest_margin_of_a_loss"] == max(worst[:2])
    with pytest.raises(ValueError, match="horizon"):
        summarize(reference_rows, 4)


def test_a_failed_simulated_flypast_is_a_predicted_loss_and_a_null_in_the_report(
    reference_rows: list[dict], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A simulated flypast that failed (status -1, NaN force ratio) predicts a loss; the report is still
    written, with JSON null for that design's ratio (a strict JSON file: no NaN)."""
    import copy

    from clearance_env.haines import validity_report
    from clearance_env.haines.validity_report import write_validity_report

    monkeypatch.setattr(validity_report, "validity_markdown", lambda summary, meta: "# test\n")

    rows = copy.deepcopy(reference_rows)
    sim = rows[3]["flypasts"][0]["simulated"]  # margin-1.4: kept
    sim.update(status=-1, message="no quasi-static contact state", min_force_ratio=float("nan"))
    rows[3]["predictions"]["simulated_flypast"] = True
    s = summarize(rows, 3)
    cover = s["by_stiffness"]["1e+08"]["covering_margins"]["simulated_flypast"]
    assert cover["kept_designs_above_it"] == 1  # margin-1.0 only: the failed design is not counted as kept
    paths = write_validity_report(tmp_path, rows, s, {"command": "test"})
    assert paths[2].read_bytes()[:4] == b"\x89PNG"
    data = json.loads(paths[1].read_text())
    assert data["rows"]["simulated_min_force_ratio"][3] is None
    assert all(v is not None for v in data["rows"]["simulated_min_force_ratio"][:3])


def test_random_designs_are_reproducible_and_in_bounds() -> None:
    a, b = random_designs(50, 7), random_designs(50, 7)
    assert np.array_equal(a, b) and not np.array_equal(a, random_designs(50, 8))
    assert a[:, 0].min() >= 0.0 and a[:, 0].max() <= 0.3 and np.abs(a[:, 1]).max() <= 0.2
    with pytest.raises(ValueError, match="designs"):
        random_designs(0, 7)


def test_rows_identical_on_processes(reference_rows: list[dict]) -> None:
    tasks = validity_tasks(REF, [1e8], revolutions=4.0)
    rows = run_sweep(validity_task, tasks, executor="process", workers=2, progress=False)
    local = run_sweep(validity_task, tasks, executor="local", progress=False)
    assert row_differences(local, rows) == []
    assert [r["predictions"] for r in rows] == [r["predictions"] for r in reference_rows]


def test_command_writes_the_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "report"
    code = main(
        ["chart", "validity", "--designs", "6", "--stiffness", "1e8", "1e10", "--revolutions", "3",
         "--executor", "local", "--out", str(out), "--quiet"]
    )  # fmt: skip
    assert code == 0
    md = (out / "validity_map.md").read_text()
    data = json.loads((out / "validity_map.json").read_text())
    assert (out / "validity_map.png").stat().st_size > 10_000
    assert "| 1e+08 | 6 |" in md and "| 1e+10 | 6 |" in md
    assert set(data["summary"]["by_stiffness"]) == {"1e+08", "1e+10"}
    assert set(data["rows"]["predictions"]) == set(PREDICTORS) and len(data["rows"]["stiffness"]) == 12


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--horizon", "5", "--revolutions", "3"], "horizon"),
        (["--designs", "0"], "--designs"),
        (["--out", "NOPARENT/x"], "NOPARENT"),
    ],
)
def test_command_errors(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    args: list[str],
    match: str,
) -> None:
    monkeypatch.chdir(tmp_path)
    code = main(["chart", "validity", "--executor", "local", "--quiet", *args])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and match in err[0]


def test_stratified_designs_fill_their_strata() -> None:
    """80 % of the designs within +-0.3 of the raw compliant chart's threshold at the reference, equally
    over six strata 0.1 wide; the margins are the designs' own; seeded."""
    d, m = stratified_designs(60, 3)
    d2, m2 = stratified_designs(60, 3)
    assert np.array_equal(d, d2) and np.array_equal(m, m2)
    assert not np.array_equal(d, stratified_designs(60, 4)[0])
    counts = np.histogram(m, bins=[-np.inf, *MARGIN_BIN_EDGES, np.inf])[0]
    assert counts[1:-1].tolist() == [8] * 6 and counts[0] + counts[-1] == 12
    assert m == pytest.approx([stratification_margin(x) for x in d], abs=0.0)
    assert d[:, 0].min() >= 0.0 and d[:, 0].max() <= 0.3 and np.abs(d[:, 1]).max() <= 0.2
    # the uniform sample is mostly elsewhere: this one is not
    u = np.array([stratification_margin(x) for x in random_designs(60, 3)])
    assert np.mean(np.abs(u) < 0.3) < np.mean(np.abs(m) < 0.3) == 0.8
    for kwargs, match in [({"n": 0}, "designs"), ({"band": -0.1}, "band"), ({"strata": 0}, "strata")]:
        with pytest.raises(ValueError, match=match):
            stratified_designs(**{"n": 10, "seed": 1, **kwargs})


@pytest.fixture(scope="module")
def margin_rows() -> list[dict]:
    return [validity_task(t) for t in validity_tasks(REF, [1e8], revolutions=4.0, flypast_margin=True)]


def test_flypast_margin_rows_and_summary(margin_rows: list[dict], reference_rows: list[dict]) -> None:
    """The margin adds to a row and changes none of its predictions; the design's margin is its smallest
    flypast's and its sign is the simulated flypast's verdict; the requirement 'margin >= 0' is then the
    simulated flypast's own confusion table."""
    for r, ref in zip(margin_rows, reference_rows, strict=True):
        assert r["predictions"] == ref["predictions"] and r["truth"] == ref["truth"]
        assert r["simulated_margin"] == min(fp["simulated_margin"]["margin"] for fp in r["flypasts"])
        assert (r["simulated_margin"] < 0.0) == r["predictions"]["simulated_flypast"]
    s = summarize(margin_rows, 3)["by_stiffness"]["1e+08"]
    sm = s["simulated_margin"]
    assert sm["sign_agrees_with_verdict"] == sm["designs"] == 4
    assert sm["requirements"]["0"] == s["confusion"]["simulated_flypast"]
    assert sum(b["designs"] for b in s["by_rigid_margin"]) == 4
    assert sum(b["designs"] for b in s["by_compliant_margin"]) == 4
    assert "simulated_margin" not in summarize(reference_rows, 3)["by_stiffness"]["1e+08"]


def test_command_writes_the_stratified_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "report"
    code = main(
        ["chart", "validity", "--designs", "5", "--sample", "stratified", "--flypast-margin", "--stiffness",
         "1e8", "--revolutions", "3", "--executor", "local", "--out", str(out), "--quiet"]
    )  # fmt: skip
    assert code == 0
    md = (out / "validity_stratified.md").read_text()
    data = json.loads((out / "validity_stratified.json").read_text())
    assert (out / "validity_stratified.png").stat().st_size > 10_000 and not (
        out / "validity_map.md"
    ).exists()
    assert "--sample stratified --flypast-margin" in md and "## The simulated-flypast margin" in md
    assert data["meta"]["sample"] == "stratified" and len(data["rows"]["simulated_margin"]) == 5
