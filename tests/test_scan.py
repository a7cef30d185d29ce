"""Scans: rows identical on every executor, resume, the designs file and its one-line errors, the command."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from clearance_env.cli import main
from clearance_env.haines.hparams import haines_parameters
from clearance_env.params import REFERENCE_DESIGNS, preset
from clearance_env.rigid import simulate_rigid
from clearance_env.scan import read_designs_file, run_scan, scan_conditions, scan_scenario, scan_tasks
from clearance_env.sweep import read_rows, row_differences

DESIGNS = [{"m": cw.mass, "a": cw.a, "b": cw.b, "name": name} for name, cw in REFERENCE_DESIGNS.items()]
CONDITIONS = scan_conditions(stiffness=[1e8, 1e9])


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def local_rows(tmp_path_factory: pytest.TempPathFactory) -> tuple[list[dict], bytes]:
    out = tmp_path_factory.mktemp("scan") / "local.jsonl"
    rows = run_scan(DESIGNS, CONDITIONS, "rigid", revolutions=2.0, out=out, progress=False)
    return rows, out.read_bytes()


def test_rows_are_the_physics(local_rows: tuple[list[dict], bytes]) -> None:
    """Each row is the simulator's statistics at its scenario: the original mechanism loses contact 5 times a
    revolution at the reference (k = 1e8 N/m), margin-1.4 keeps it; the full condition is recorded."""
    rows, _ = local_rows
    assert [r["design"]["name"] for r in rows[::2]] == list(REFERENCE_DESIGNS)
    assert [r["condition"]["stiffness"] for r in rows[:2]] == [1e8, 1e9]
    by = {(r["design"]["name"], r["condition"]["stiffness"]): r for r in rows}
    assert by[("original", 1e8)]["statistics"]["losses_per_revolution"] == [5]
    assert by[("margin-1.4", 1e8)]["statistics"]["loss_events_per_rev"] == 0.0
    assert by[("original", 1e8)]["condition"] == {
        "omega": 100.0,
        "clearance": 5e-5,
        "stiffness": 1e8,
        "damping_ratio": 0.1,
        "friction": 0.0,
        "friction_velocity": 1e-3,
        "pin_radius": 0.0,
    }
    sc = scan_scenario(DESIGNS[2], {"stiffness": 1e9})
    direct = simulate_rigid(sc, revolutions=2.0, samples_per_revolution=8).statistics.as_dict()
    assert json.loads(json.dumps(direct)) == by[("margin-1.0", 1e9)]["statistics"]


def test_identical_rows_on_processes(local_rows: tuple[list[dict], bytes], tmp_path: Path) -> None:
    rows, data = local_rows
    out = tmp_path / "proc.jsonl"
    proc = run_scan(
        DESIGNS, CONDITIONS, "rigid", revolutions=2.0, executor="process", workers=2, chunk_size=3, out=out,
        progress=False,
    )  # fmt: skip
    assert row_differences(rows, proc) == []
    strip = [{k: v for k, v in r.items() if k != "wall_time_s"} for r in read_rows(out)]
    assert strip == [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]
    assert len(data.splitlines()) == len(out.read_bytes().splitlines()) == len(DESIGNS) * len(CONDITIONS)


def test_resume_computes_only_the_missing_rows(local_rows: tuple[list[dict], bytes], tmp_path: Path) -> None:
    rows, data = local_rows
    out = tmp_path / "part.jsonl"
    lines = data.splitlines(keepends=True)
    out.write_bytes(b"".join(lines[:3]) + lines[3][:20])  # three rows and a torn line (an interrupted write)
    resumed = run_scan(DESIGNS, CONDITIONS, "rigid", revolutions=2.0, out=out, progress=False)
    assert row_differences(rows, resumed) == []
    assert [r["wall_time_s"] for r in resumed[:3]] == [r["wall_time_s"] for r in rows[:3]]  # read, not rerun
    with pytest.raises(ValueError, match="belongs to another sweep"):
        run_scan(DESIGNS, CONDITIONS, "rigid", revolutions=3.0, out=out, progress=False)


def test_chart_rows_are_the_chart(tmp_path: Path) -> None:
    rows = run_scan(DESIGNS, [{"omega": 60.0}, {}], "chart", progress=False)
    for r in rows:
        ha = haines_parameters(scan_scenario(r["design"], r["condition"]))
        assert r["chart"]["contact_lost_predicted"] == any(f.contact_lost_predicted for f in ha.flypasts)
        assert r["chart"]["physical_margin"] == ha.critical_flypast.physical_margin
        assert r["status"] == 0 and "statistics" not in r
    assert rows[1]["chart"]["contact_lost_predicted"] and not rows[-1]["chart"]["contact_lost_predicted"]


def test_designs_file(tmp_path: Path) -> None:
    f = _write(
        tmp_path / "d.csv", "# counterweights\nname, m, a, b\noriginal,0,0,0\n\nheavy, 0.3, -0.1, 0.05\n"
    )
    d = read_designs_file(f)
    assert [(x.name, x.m, x.a, x.b) for x in d] == [("original", 0.0, 0.0, 0.0), ("heavy", 0.3, -0.1, 0.05)]


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "empty"),
        ("m,a\n0,0\n", "the header lacks the required column 'b'"),
        ("m,a,b,colour\n0,0,0,red\n", "line 1: unknown column 'colour'"),
        ("m,a,b\n", "no design rows"),
        ("m,a,b\n0,0\n", "line 2: 2 values, the header has 3 columns"),
        ("m,a,b\n0,x,0\n", "line 2: column 'a': 'x' is not a number"),
        ("m,a,b\n0,0,nan\n", "column 'b': 'nan' is not finite"),
        ("m,a,b\n0,0,0\n-0.1,0,0\n", "line 3: Counterweight.mass = -0.1 must be >= 0"),
    ],
)
def test_bad_designs_file(tmp_path: Path, text: str, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        read_designs_file(_write(tmp_path / "d.csv", text))


def test_bad_scan_arguments() -> None:
    with pytest.raises(ValueError, match="fidelity"):
        scan_tasks(DESIGNS, [{}], "exact")
    with pytest.raises(ValueError, match="unknown condition key"):
        scan_conditions(speed=[1.0])
    with pytest.raises(ValueError, match=r"OperatingConditions\.omega"):
        scan_tasks(DESIGNS, scan_conditions(omega=[100.0, -1.0]), "chart")
    with pytest.raises(ValueError, match="revolutions"):
        scan_tasks(DESIGNS, [{}], "rigid", revolutions=1.5)
    with pytest.raises(ValueError, match="IntegratorOptions"):
        scan_tasks(DESIGNS, [{}], "rigid", options={"rtol": 1.0})
    with pytest.raises(ValueError, match="takes no model settings"):
        scan_tasks(DESIGNS, [{}], "rigid", settings={"youngs_modulus": 1e9})


def _cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str]:
    code = main(["scan", *args])
    err = capsys.readouterr().err.strip().splitlines()
    return code, err[-1] if err else ""


def test_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = _write(tmp_path / "d.csv", "m,a,b\n0,0,0\n0.1605,-0.1177,-0.0542\n")
    out = tmp_path / "s.jsonl"
    code, msg = _cli(
        capsys, "--designs-file", str(f), "--fidelity", "rigid", "--omega", "100", "60", "--revolutions", "2",
        "--rtol", "1e-7", "--executor", "local", "--out", str(out), "--quiet",
    )  # fmt: skip
    assert code == 0 and "4 rows (2 designs x 2 conditions)" in msg
    rows = read_rows(out)
    assert [r["condition"]["omega"] for r in rows] == [100.0, 60.0, 100.0, 60.0]
    ref = run_scan(
        [(0, 0, 0), (0.1605, -0.1177, -0.0542)], scan_conditions(omega=[100.0, 60.0]), "rigid",
        revolutions=2.0, options={"rtol": 1e-7}, progress=False,
    )  # fmt: skip
    assert row_differences(rows, ref) == []


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--fidelity", "rigid", "--out", "NODIR/s.jsonl"], "the directory NODIR does not exist"),
        (["--fidelity", "rigid", "--out", "s.txt"], "must end in one of .jsonl"),
        (["--fidelity", "rigid"], "--out FILE.jsonl is required"),
        (["--fidelity", "chart", "--revolutions", "3", "--out", "s.jsonl"], "--revolutions do not apply"),
        (["--fidelity", "rigid", "--revolutions", "1", "--out", "s.jsonl"], "--revolutions"),
        (["--fidelity", "rigid", "--stiffness", "-1", "--out", "s.jsonl"], "ContactModel.stiffness"),
    ],
)
def test_command_errors_are_one_line(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    args: list[str],
    match: str,
) -> None:
    """Bad input exits with status 2 and one line; --out is checked first (with no designs file at all, the
    message is still about --out)."""
    monkeypatch.chdir(tmp_path)
    if "NODIR" not in " ".join(args):
        _write(tmp_path / "d.csv", "m,a,b\n0,0,0\n")
    code, msg = _cli(capsys, "--designs-file", "d.csv", *args)
    assert code == 2 and match in msg and msg.startswith("clearance-env scan: error:")
    assert not (tmp_path / "s.jsonl").exists()


@pytest.mark.slow
def test_flexible_rows_take_the_model_settings(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--youngs-modulus reaches the flexible simulator: at E x 1e4 the links are practically rigid and the
    original mechanism loses contact 5 times a revolution, as in the rigid model."""
    f = _write(tmp_path / "d.csv", "m,a,b\n0,0,0\n")
    out = tmp_path / "s.jsonl"
    code, _ = _cli(
        capsys, "--designs-file", str(f), "--fidelity", "flexible", "--revolutions", "2", "--youngs-modulus",
        "2.07e15", "--executor", "local", "--out", str(out), "--quiet",
    )  # fmt: skip
    assert code == 0
    row = read_rows(out)[0]
    assert math.isclose(row["statistics"]["loss_events_per_rev"], 5.0)
    assert read_rows(out)[0]["fidelity"] == "flexible"
    assert preset().clearance == row["condition"]["clearance"]
