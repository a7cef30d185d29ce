"""The command-line interface: JSON shape, values, and one-line errors with exit status 2."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from clearance_env.cli import main


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse usage errors
        code = int(exc.code)
    out, err = capsys.readouterr()
    return code, out, err


def test_hparams_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(
        capsys, "hparams", "--preset", "paper", "--design", "0.15,-0.0873,-0.0197", "--json"
    )
    assert code == 0
    data = json.loads(out)
    crit = data["flypasts"][data["critical"]]
    assert set(crit) >= {"crank_angle_deg", "Ru", "Rdot_v", "M0", "h1", "h2", "h3"}
    assert crit["h1"] == pytest.approx(2.37, rel=0.02) and crit["h3"] == pytest.approx(0.588, abs=0.005)
    assert data["joint"] == "A"


def test_hparams_table(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(capsys, "hparams")
    assert code == 0 and "*299.442" in out and "1.0473" in out


@pytest.mark.parametrize(
    "argv",
    [
        ["hparams", "--omega", "-1"],
        ["hparams", "--design", "1,2"],
        ["hparams", "--clearance", "0"],
        ["hparams", "--design=-0.1,0,0"],
        ["hparams", "--preset", "other"],
        ["hparams", "--omega", "fast"],
        ["nosuchcommand"],
    ],
)
def test_bad_input_one_line_exit_2(capsys: pytest.CaptureFixture[str], argv: list[str]) -> None:
    code, _, err = run_cli(capsys, *argv)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.slow
def test_console_script_runs_in_subprocess() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "clearance_env.cli", "hparams", "--omega", "0"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "omega" in proc.stderr and "Traceback" not in proc.stderr


def test_simulate_rigid_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(capsys, "simulate", "--model", "rigid", "--json")
    data = json.loads(out)
    assert code == 0 and data["model"] == "rigid" and data["status"] == 0
    for key in (
        "loss_events_per_rev",
        "loss_crank_angles_deg",
        "free_flight_fraction",
        "min_contact_force",
        "max_contact_force",
        "wall_time_s",
    ):
        assert key in data
    assert data["loss_events_per_rev"] == pytest.approx(5.0)
    assert all(300 < a < 330 for a in data["loss_crank_angles_deg"])
    assert (data["mechanism"], data["joint"], data["counterweights"]) == ("slider-crank", "A", [])
    # the contact-force scale is the mean nominal bearing force |R_A| the nominal command reports
    code, out, _ = run_cli(capsys, "nominal", "--json")
    mags = [s["joints"]["A"]["magnitude"] for s in json.loads(out)["samples"]]
    assert code == 0 and data["reference_force"] == pytest.approx(sum(mags) / len(mags), rel=1e-12)


def test_simulate_flexible_json(capsys: pytest.CaptureFixture[str], tmp_path) -> None:
    csv_path = tmp_path / "run.csv"
    code, out, _ = run_cli(
        capsys,
        "simulate",
        "--model",
        "flexible",
        "--no-clearance",
        "--revolutions",
        "2",
        "--json",
        "--csv",
        str(csv_path),
    )
    data = json.loads(out)
    assert code == 0 and data["model"] == "flexible" and data["settings"]["clearance"] is False
    assert data["first_bending_frequency"] == pytest.approx(3166, rel=0.01)
    assert data["midspan_deflection_min"] < 0 < data["midspan_deflection_max"]
    rows = csv_path.read_text().splitlines()
    assert rows[0].startswith("t_s,crank_angle_deg,Fx_N") and len(rows) == 2 * 3600 + 2


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--revolutions", "1"],
        ["simulate", "--contact", "hertz"],
        ["simulate", "--stiffness", "-1"],
        ["simulate", "--no-clearance"],
        ["simulate", "--model", "flexible", "--depth", "0"],
    ],
)
def test_simulate_bad_input(capsys: pytest.CaptureFixture[str], argv: list[str]) -> None:
    code, _, err = run_cli(capsys, *argv)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_hparams_json_has_chart_predictions(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(capsys, "hparams", "--json")
    data = json.loads(out)
    for fp in data["flypasts"]:
        assert {"h1_threshold", "margin", "physical_margin", "contact_lost_predicted"} <= set(fp)
    margins = [fp["margin"] for fp in data["flypasts"]]
    assert data["critical"] == margins.index(min(margins))
    crit = data["flypasts"][data["critical"]]
    assert code == 0 and crit["contact_lost_predicted"] is True and crit["margin"] < 0.0


def test_chart_threshold_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(capsys, "chart", "threshold", "--h3", "0.95", "--h2", "60", "--json")
    data = json.loads(out)
    assert code == 0
    assert data["h1_threshold"] == pytest.approx(2.013805, abs=2e-6)
    assert data["roots"] == pytest.approx([0.941426, 1.639758, 2.013805], abs=2e-6)
    code, out, _ = run_cli(capsys, "chart", "threshold", "--h3", "0", "--h2", "-37")
    assert code == 0 and "0.3186" in out


def test_chart_plot(capsys: pytest.CaptureFixture[str], tmp_path) -> None:  # type: ignore[no-untyped-def]
    pytest.importorskip("matplotlib")
    path = tmp_path / "chart.png"
    code, _, _ = run_cli(capsys, "chart", "plot", str(path))
    assert code == 0 and path.stat().st_size > 10_000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "argv",
    [
        ["chart", "threshold", "--h3", "1.0", "--h2", "0"],
        ["chart", "threshold", "--h3", "-0.1", "--h2", "0"],
        ["chart", "threshold", "--h3", "0.5", "--h2", "nan"],
        ["chart", "threshold", "--h3", "0.5"],
        ["chart", "threshold", "--h3", "x", "--h2", "0"],
        ["chart", "plot", "out.txt"],
        ["chart", "build", "--workers", "0"],
        ["chart", "build", "--out", "chart.csv"],
        ["chart"],
    ],
)
def test_chart_bad_input_one_line_exit_2(capsys: pytest.CaptureFixture[str], argv: list[str]) -> None:
    code, _, err = run_cli(capsys, *argv)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
