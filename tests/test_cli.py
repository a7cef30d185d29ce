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


def test_console_script_runs_in_subprocess() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "clearance_env.cli", "hparams", "--omega", "0"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "omega" in proc.stderr and "Traceback" not in proc.stderr
