"""The compliant chart on the command line: hparams' criteria and batch mode, chart threshold --pi."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from clearance_env.haines.compliant import CompliantContact, compliant_indicator, h1_threshold_compliant

from .test_cli import run_cli

COMPLIANT_KEYS = ("Pi", "zeta", "h1_threshold_compliant", "physical_margin_compliant")


def _hparams_json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    code, out, err = run_cli(capsys, "hparams", "--json", *argv)
    assert code == 0, err
    return json.loads(out)


def test_hparams_default_is_the_solver_and_agrees_in_sign(capsys: pytest.CaptureFixture[str]) -> None:
    data = _hparams_json(capsys)
    assert data["compliant_criterion"] == "solver"
    for fp in data["flypasts"]:
        assert fp["margin_compliant"] is None
        assert fp["physical_margin_compliant"] == pytest.approx(fp["h1"] / fp["h1_threshold_compliant"] - 1)
        assert fp["contact_lost_predicted_compliant"] is (fp["physical_margin_compliant"] < 0.0)
    pm = [fp["physical_margin_compliant"] for fp in data["flypasts"]]
    assert data["critical_compliant"] == pm.index(min(pm))
    assert data["flypasts"][data["critical_compliant"]]["Pi"] == pytest.approx(9.62, abs=0.01)


def test_hparams_contact_options_move_pi(capsys: pytest.CaptureFixture[str]) -> None:
    """Pi = sqrt(k / M0) T: half the stiffness divides Pi by sqrt(2); the rigid chart does not move."""
    base = _hparams_json(capsys, "--compliant-criterion", "chart")
    soft = _hparams_json(
        capsys, "--compliant-criterion", "chart", "--stiffness", "5e7", "--damping-ratio", "0.2"
    )
    for a, b in zip(base["flypasts"], soft["flypasts"], strict=True):
        assert b["Pi"] == pytest.approx(a["Pi"] / math.sqrt(2.0), rel=1e-12)
        assert b["zeta"] == pytest.approx(2.0 * a["zeta"], rel=1e-12)  # c / (2 sqrt(k M0)) ~ zeta_sim
        assert b["physical_margin"] == a["physical_margin"]
    assert soft["contact"] == {"law": "kv", "stiffness": 5e7, "damping_ratio": 0.2}


@pytest.mark.parametrize(
    ("argv", "label"),
    [
        (["--compliant-criterion", "chart"], "chart-conservative"),
        (["--compliant-criterion", "chart", "--compliant-surface", "raw"], "chart-raw"),
        (["--compliant-criterion", "none"], None),
        (["--contact", "ln"], "solver"),
    ],
)
def test_hparams_criteria(capsys: pytest.CaptureFixture[str], argv: list[str], label: str | None) -> None:
    data = _hparams_json(capsys, *argv)
    assert data["compliant_criterion"] == label
    for fp in data["flypasts"]:
        assert (fp["compliant_criterion"] == label) and ((fp["Pi"] is None) is (label is None))


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "designs.csv"
    p.write_text(text)
    return p


def test_designs_file_json_lines_equal_single_designs(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = _write(tmp_path, "m,a,b,omega\n0,0,0,100\n0.1605,-0.1177,-0.0542,150\n0.15,-0.0873,-0.0197,120\n")
    code, out, _ = run_cli(
        capsys, "hparams", "--designs-file", str(path), "--json", "--compliant-criterion", "chart"
    )
    lines = out.strip().splitlines()
    assert code == 0 and len(lines) == 3
    for line, (design, omega) in zip(
        lines,
        [("0,0,0", "100"), ("0.1605,-0.1177,-0.0542", "150"), ("0.15,-0.0873,-0.0197", "120")],
        strict=True,
    ):
        single = _hparams_json(capsys, "--design", design, "--omega", omega, "--compliant-criterion", "chart")
        assert json.loads(line) == single


def test_designs_file_table(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = _write(tmp_path, "m,a,b\n0,0,0\n0.1605,-0.1177,-0.0542\n")
    code, out, _ = run_cli(capsys, "hparams", "--designs-file", str(path), "--compliant-criterion", "chart")
    assert code == 0
    assert out.index("[designs.csv line 2]") < out.index("[designs.csv line 3]")
    assert out.count("h1* compl.") == 2 and "*299.442" in out


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("0,0,0\n0.1,0,0\n", "the header line is required"),
        ("m,a,c\n0,0,0\n", "unknown column 'c'"),
        ("m,a\n0,0\n", "lacks the required column 'b'"),
        ("m,a,b\n0,0,0\n0.1,x,0\n", "line 3: column 'a': 'x' is not a number"),
        ("m,a,b\n0,0\n", "line 2: 2 values, the header has 3 columns"),
        ("m,a,b\n0,nan,0\n", "line 2: column 'a': 'nan' is not finite"),
        ("m,a,b,omega\n0,0,0,-5\n", "line 2: OperatingConditions.omega"),
        ("m,a,b\n-1,0,0\n", "line 2: .*mass"),
        ("m,a,b\n", "no design rows"),
        ("", "empty"),
    ],
)
def test_designs_file_bad_input_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, text: str, message: str
) -> None:
    import re

    code, out, err = run_cli(capsys, "hparams", "--designs-file", str(_write(tmp_path, text)))
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert re.search(message, err), err


@pytest.mark.parametrize(
    "argv",
    [
        ["hparams", "--designs-file", "/nonexistent/designs.csv"],
        ["hparams", "--contact", "ln", "--compliant-criterion", "chart"],
        ["hparams", "--compliant-criterion", "solver", "--compliant-surface", "raw"],
        ["hparams", "--compliant-criterion", "exact"],
        ["hparams", "--stiffness", "-1"],
        ["chart", "threshold", "--h3", "0.8", "--h2", "60", "--zeta", "0.1"],
        ["chart", "threshold", "--h3", "0.8", "--h2", "60", "--pi", "30"],
        ["chart", "threshold", "--h3", "0.8", "--h2", "60", "--pi", "30", "--law", "ln", "--zeta", "0.1"],
        ["chart", "threshold", "--h3", "0.8", "--h2", "60", "--pi", "0", "--zeta", "0.1"],
        ["chart", "threshold", "--h3", "0.8", "--h2", "60", "--pi", "30", "--zeta", "0.1", "--law", "hertz"],
    ],
)
def test_compliant_bad_input_one_line_exit_2(capsys: pytest.CaptureFixture[str], argv: list[str]) -> None:
    code, _, err = run_cli(capsys, *argv)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_designs_file_excludes_design(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = _write(tmp_path, "m,a,b\n0,0,0\n")
    code, _, err = run_cli(capsys, "hparams", "--designs-file", str(path), "--design", "0,0,0")
    assert code == 2 and "exclude each other" in err


def test_chart_threshold_compliant(capsys: pytest.CaptureFixture[str]) -> None:
    """The CLI's compliant threshold is the solver's outermost root (contact kept above, lost below), with the
    rigid command's threshold beside it."""
    argv = ["chart", "threshold", "--h3", "0.8", "--h2", "60"]
    code, out, _ = run_cli(capsys, *argv, "--pi", "30", "--zeta", "0.1", "--json")
    data = json.loads(out)
    ct = CompliantContact(pi=30.0, zeta=0.1)
    assert code == 0 and data["contact"]["law"] == "kv"
    assert data["h1_threshold"] == h1_threshold_compliant(0.8, 60.0, ct, all_roots=True).h1_threshold
    assert data["roots"][-1] == data["h1_threshold"]
    h1s = data["h1_threshold"]
    assert compliant_indicator(h1s * 1.001, 60.0, 0.8, ct).indicator > 0.0
    assert compliant_indicator(h1s * 0.999, 60.0, 0.8, ct).indicator < 0.0
    code, rigid_out, _ = run_cli(capsys, *argv, "--json")
    assert data["h1_threshold_rigid"] == pytest.approx(json.loads(rigid_out)["h1_threshold"], abs=1e-9)
    code, text, _ = run_cli(capsys, *argv, "--pi", "5", "--zeta", "0.3", "--law", "kv-eq32")
    assert code == 0 and "kv-eq32, Pi=5, zeta=0.3) = 0.98" in text and "rigid h1* =" in text


def test_hparams_simulated_flypast(capsys: pytest.CaptureFixture[str]) -> None:
    """--simulated-flypast adds the simulated-flypast criterion: at the reference the original mechanism
    loses contact at its critical flypast (299.4 deg) and the seed's margin-1.4 design keeps it, as in steady
    running; the JSON object is the library's ``simulated_flypast_criterion(...).as_dict()``."""
    from clearance_env import preset
    from clearance_env.haines.flypast_simulation import simulated_flypast_criterion

    orig = _hparams_json(capsys, "--simulated-flypast", "--compliant-criterion", "none")
    sim = orig["simulated_flypast"]
    assert sim["contact_lost_predicted"] and sim["success"]
    assert sim["flypasts"][sim["critical"]]["crank_angle_deg"] == pytest.approx(299.44, abs=0.01)
    kept = _hparams_json(
        capsys, "--design", "0.1605,-0.1177,-0.0542", "--simulated-flypast", "--compliant-criterion", "none"
    )
    assert not kept["simulated_flypast"]["contact_lost_predicted"]
    ref = simulated_flypast_criterion(preset("paper")).as_dict()
    assert json.loads(json.dumps(ref)) == sim
