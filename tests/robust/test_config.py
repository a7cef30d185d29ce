"""The designer's TOML study: good files, bad keys and values (one line naming the key and range), the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from clearance_env.cli import main
from clearance_env.robust.config import load_study, parse_study

ROOT = Path(__file__).resolve().parents[2]


def test_shipped_examples_parse() -> None:
    paper = load_study(ROOT / "examples" / "paper.toml")
    assert paper.envelope.omega == (80.0, 150.0)
    assert paper.envelope.clearance == (5e-5, 3e-4)
    assert paper.envelope.stiffness == (5e7, 2e8)
    assert paper.scenario.mechanism.coupler_length == 0.152
    assert paper.requirement.min_force_ratio == 0.1
    sf = load_study(ROOT / "examples" / "paper_simulated_flypast.toml")
    assert sf.chart == "simulated-flypast" and paper.chart is None
    assert (sf.envelope, sf.scenario, sf.requirement) == (paper.envelope, paper.scenario, paper.requirement)
    press = load_study(ROOT / "examples" / "press.toml")
    assert press.scenario.mechanism.coupler_length == 0.4
    assert press.links.depth == 0.02
    assert press.bounds.mass == (0.0, 3.0)
    # inertias follow the new lengths and masses (m l^2 / 12), not the preset's
    assert press.scenario.mechanism.coupler_inertia == pytest.approx(2.5 * 0.4**2 / 12)


def test_defaults_fall_back_to_the_preset() -> None:
    st = parse_study("")
    assert st.envelope.omega == (100.0, 100.0) and st.envelope.clearance == (5e-5, 5e-5)
    assert st.envelope.law == "kv" and st.envelope.stiffness == (1e8, 1e8)
    st = parse_study('[clearance]\ncontact = "ln"\n')
    assert st.envelope.stiffness == (1e11, 1e11)  # the new law's default


@pytest.mark.parametrize(
    ("text", "where", "needle"),
    [
        ("colour = 1", "colour", "unknown key"),
        ("[mechanism]\nlength = 1.0", "[mechanism] length", "unknown key"),
        ("[clearance]\nradius = -1e-4", "[clearance] radius", "[1e-07, 0.01]"),
        ("[clearance]\nradius = [3e-4, 1e-4]", "[clearance] radius", "low <= high"),
        ("[clearance]\ncontact = 'hertz'", "[clearance] contact", "kv"),
        ("[operating]\nomega = 'fast'", "[operating] omega", "finite number"),
        ("[mechanism]\ncrank_length = 0.2", "[mechanism]", "coupler_length"),
        ("[mechanism]\ncoupler_mass = -1.0", "[mechanism] coupler_mass", "> 0"),
        ("[links]\nelements_coupler = 0", "[links] elements_coupler", "[1, 64]"),
        ("[links]\nstructural_damping = 2.0", "[links] structural_damping", "[0.0, 1.0]"),
        ("[counterweight]\nmass = 0.2", "[counterweight] mass", "pair"),
        ("[requirement]\nmin_force_ratio = 0", "[requirement] min_force_ratio", "(0, 1]"),
        ("[requirement]\nobjective = 'cost'", "[requirement] objective", "mass-and-inertia"),
        ("[search]\nmethod = 'sgd'", "[search] method", "multi-fidelity"),
        ("[search]\nchart = 'spline'", "[search] chart", "simulated-flypast"),
        ("[search]\ndip_lines = 'all'", "[search] dip_lines", "every-stiffness"),
        ("[search]\nrestore = 1", "[search] restore", "true or false"),
        ("[verification]\ngrid = [0, 4]", "[verification] grid", "[1, 16]"),
        ("[verification]\nrevolutions = 4", "[verification] revolutions", "[5, 200]"),
        (
            "[verification]\nrevolutions = 10\nmax_revolutions = 9",
            "[verification] max_revolutions",
            "[10, 200]",
        ),
        ("[verification]\ntolerance = 0", "[verification] tolerance", "(0, 1]"),
        ("[verification]\nresolution = 5", "[verification] resolution", "[0.1, 4]"),
        ("[verification]\nneighbourhood = 1", "[verification] neighbourhood", "true or false"),
        ("preset = 'lab'", "preset", "paper"),
        ("[clearance\nradius = 1", "", "not valid TOML"),
    ],
)
def test_bad_config_names_the_key_and_range(text: str, where: str, needle: str) -> None:
    with pytest.raises(ValueError) as info:
        parse_study(text, "my.toml")
    msg = str(info.value)
    assert msg.startswith("my.toml: ") and where in msg and needle in msg
    assert "\n" not in " ".join(msg.split())


def test_cli_bad_config_is_one_line_status_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[clearance]\nradius = [5e-5, 0.5]\n")
    assert main(["design", "--config", str(cfg)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "[clearance] radius" in err and "0.01" in err
    assert main(["design", "--config", str(tmp_path / "missing.toml")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_cli_compliant_chart_refuses_a_law_it_does_not_tabulate(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The compliant chart is tabulated for Kelvin-Voigt contact only: an LN envelope fails at once, one error
    line."""
    cfg = tmp_path / "s.toml"
    cfg.write_text('[clearance]\ncontact = "ln"\n')
    assert main(["design", "--config", str(cfg), "--method", "compliant-chart"]) == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]  # after the command's progress line
    assert last.startswith("clearance-env design: error:") and "tabulated for 'kv' only" in last


@pytest.mark.slow
def test_cli_end_to_end_small_config(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A chart method (no simulation in the search) on a one-point envelope, verified at the point only: the
    JSON
    object has the documented keys and its verdict is the conjunction of its rows."""
    cfg = tmp_path / "small.toml"
    cfg.write_text(
        "[operating]\nomega = 150.0\n[clearance]\nradius = 5e-5\n"
        "[search]\nmethod = 'envelope-chart-slsqp'\n[verification]\ngrid = [1, 1]\nrevolutions = 5\n"
        "max_revolutions = 5\nresolution = 4\nneighbourhood = false\n"
    )
    out = tmp_path / "figs"
    assert main(["design", "--config", str(cfg), "--json", "--out", str(out)]) == 0
    payload = json.loads(capsys.readouterr().out)
    for key in ("design", "objective", "passed", "verification", "method", "simulator_calls"):
        assert key in payload
    assert set(payload["design"]) == {"m", "a", "b"}
    rows = payload["verification"]
    assert rows and payload["passed"] == all(r["passed"] for r in rows)
    for r in rows:
        assert r["passed"] == (r["loss_events_per_rev"] == 0.0 and r["min_force_ratio"] >= 0.1)
    assert payload["simulator_calls"]["flexible (verification)"] == len(rows)
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ["design.json", "design_chart.png", "worst_point_force.png", "min_force_vs_omega.png"]
    )


def test_verification_keys_reach_the_verification() -> None:
    study = parse_study(
        "[verification]\ngrid = [3, 1]\nrevolutions = 10\nmax_revolutions = 30\ntolerance = 0.02\n"
        "resolution = 0.5\nneighbourhood = false\nworkers = 1\n"
    )
    kw = study.verify_options()
    assert (kw["clearances"], kw["stiffnesses"], kw["resolution"], kw["neighbourhood"], kw["workers"]) == (
        3,
        1,
        0.5,
        False,
        1,
    )
    crit = kw["criterion"]
    assert (crit.revolutions, crit.max_revolutions, crit.tolerance) == (10, 30, 0.02)
    assert kw["warm_start"] is False  # the default: every point from the centred start
    assert parse_study("[verification]\nwarm_start = true\n").verify_options()["warm_start"] is True
    with pytest.raises(ValueError, match=r"\[verification\] warm_start.*'yes' must be true or false"):
        parse_study('[verification]\nwarm_start = "yes"\n')


def test_a_small_mass_box_gets_a_start_point_inside_it() -> None:
    """The chart methods' start comes from the bounds: a box that excludes the old constant start works."""
    from clearance_env.robust.methods import robust_design

    study = parse_study("[counterweight]\nmass = [0.0, 0.005]\n")
    res = robust_design(
        study.problem(), study.envelope, "envelope-chart-slsqp", requirement=study.requirement
    )
    assert study.bounds.contains(res.x)


def test_search_chart_reaches_the_chart_stage() -> None:
    """``[search] chart`` is passed to the multi-fidelity and envelope-chart methods, to no other."""
    from clearance_env.cli.design import _method_options

    study = parse_study("[search]\nchart = 'simulated-flypast'\n", "my.toml")
    assert study.chart == "simulated-flypast" and parse_study("", "my.toml").chart is None
    assert _method_options(study, "multi-fidelity")["chart"] == "simulated-flypast"
    assert _method_options(study, "envelope-chart-slsqp") == {"chart": "simulated-flypast"}
    assert "chart" not in _method_options(study, "cma-es")
    lines = parse_study("[search]\ndip_lines = 'every-stiffness'\n", "my.toml")
    assert _method_options(lines, "multi-fidelity")["dip_lines"] == "every-stiffness"
    assert "dip_lines" not in _method_options(study, "multi-fidelity")  # the method's default
    assert "dip_lines" not in _method_options(lines, "cma-es")
    restoring = parse_study("[search]\nrestore = true\n", "my.toml")
    assert _method_options(restoring, "multi-fidelity")["restore"] is True
    assert "restore" not in _method_options(study, "multi-fidelity")
