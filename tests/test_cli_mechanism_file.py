"""One mechanism file for every command: its keys, its refusals (one line, status 2, naming the key and why), the
counterweights it attaches and the design variables it declares; the file's schema, the CLI help and the docs
list the same keys."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from clearance_env.robust.config import SCHEMA, load_study, parse_study
from clearance_env.robust.mechanism_file import (
    COUNTERWEIGHT_KEYS,
    MECHANISM_KEYS,
    assembly_failure,
)
from tests.test_hardening import cli, one_line_status_2

ROOT = Path(__file__).resolve().parents[1]

FOUR_BAR = """
[mechanism]
type = "four-bar"
crank_length = 0.051
coupler_length = 0.152
rocker_length = 0.127
ground_length = 0.140
crank_mass = 0.114
coupler_mass = 0.341
rocker_mass = 0.285
"""


def _four_bar(**changes: object) -> str:
    """The four-bar section with keys replaced (None drops a key) or added."""
    lines = []
    for line in FOUR_BAR.strip().splitlines():
        key = line.split("=")[0].strip()
        if key in changes:
            value = changes.pop(key)
            if value is not None:
                lines.append(f"{key} = {value}")
        else:
            lines.append(line)
    lines += [f"{k} = {v}" for k, v in changes.items()]
    return "\n".join(lines) + "\n"


# -- refusals: one line naming the key and why ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "where", "needle"),
    [
        ("[mechanism]\ntype = 'watt'\n", "[mechanism] type", "slider-crank, four-bar"),
        (
            "[mechanism]\nrocker_length = 0.1\n",
            "[mechanism] rocker_length",
            "unknown key for type = 'slider-crank'",
        ),
        (_four_bar(offset=0.01), "[mechanism] offset", "unknown key for type = 'four-bar'"),
        (_four_bar(rocker_length=None), "[mechanism] rocker_length", "required for type = 'four-bar'"),
        (_four_bar(crank_mass="'heavy'"), "[mechanism] crank_mass", "finite number"),
        (_four_bar(branch="'up'"), "[mechanism] branch", "'open' or 'crossed'"),
        (_four_bar(coupler_com="[0.07]"), "[mechanism] coupler_com", "pair [x, y]"),
        ("[mechanism]\ncrank_mass = -1.0\n", "[mechanism] crank_mass", "> 0"),
        ("[clearance]\njoint = 'O4'\n", "[clearance] joint", "O2, A, B"),
        ("[clearance]\njoint = 3\n", "[clearance] joint", "revolute joint"),
        (
            "[[counterweight]]\nbody = 'rocker'\nmass = 0.1\n",
            "[[counterweight]] #1 body",
            "crank, coupler, slider",
        ),
        ("[[counterweight]]\nbody = 'coupler'\n", "[[counterweight]] #1 mass", "required"),
        ("[[counterweight]]\nbody = 'coupler'\nmass = -0.1\n", "[[counterweight]] #1 mass", ">= 0"),
        (
            "[[counterweight]]\nbody = 'coupler'\nmass = [0.3, 0.1]\n",
            "[[counterweight]] #1 mass",
            "low < high",
        ),
        ("[[counterweight]]\nbody = 'coupler'\nmass = 0.1\nc = 1\n", "[[counterweight]] #1 c", "unknown key"),
        (
            "[[counterweight]]\nbody = 'coupler'\nmass = 1e4\n",
            "[[counterweight]] #1 mass",
            "must lie in [0, ",
        ),
        ("[[counterweight]]\nbody = 'coupler'\nmass = 0.1\na = 'far'\n", "[[counterweight]] #1 a", "number"),
    ],
)
def test_a_bad_mechanism_file_names_the_key_and_why(text: str, where: str, needle: str) -> None:
    with pytest.raises(ValueError) as info:
        parse_study(text, "m.toml")
    msg = " ".join(str(info.value).split())
    assert msg.startswith("m.toml: ") and where in msg and needle in msg, msg


def test_a_slider_crank_that_cannot_assemble_names_the_crank_angles() -> None:
    """|s - l2 sin(theta)| >= l3 where sin(theta) <= (s - l3) / l2: theta in [180 + t, 360 - t] deg,
    t = asin((l3 - s) / l2)."""
    with pytest.raises(ValueError) as info:
        parse_study("[mechanism]\ncrank_length = 0.2\n", "m.toml")
    msg = str(info.value)
    lo, hi = (float(v) for v in re.search(r"crank angles ([0-9.]+)-([0-9.]+) deg", msg).groups())
    t = math.degrees(math.asin((0.152 - 0.051) / 0.2))
    assert lo == pytest.approx(180.0 + t, abs=0.01) and hi == pytest.approx(360.0 - t, abs=0.01)
    assert "[mechanism]" in msg and "coupler_length" in msg


def test_a_non_grashof_four_bar_is_refused_with_the_angles_it_cannot_reach() -> None:
    """l4 = 0.05: |A - O4| = sqrt(l2^2 + l1^2 - 2 l2 l1 cos(theta)) < l3 - l4 = 0.102 for |theta| < t,
    cos(t) = (l2^2 + l1^2 - 0.102^2) / (2 l2 l1): the crank cannot pass theta = 0."""
    with pytest.raises(ValueError) as info:
        parse_study(_four_bar(rocker_length=0.05), "m.toml")
    msg = str(info.value)
    assert "[mechanism]" in msg and "not Grashof" in msg and "crank-rocker" in msg
    angles = [float(v) for v in re.findall(r"(\d+\.\d+)", msg.split("crank angles")[1].split("deg")[0])]
    t = math.degrees(math.acos((0.051**2 + 0.14**2 - 0.102**2) / (2 * 0.051 * 0.14)))
    assert angles == pytest.approx([360.0 - t, t], abs=0.01)  # one run through 0: "325.71-34.29"


def test_the_assembly_check_agrees_with_the_grashof_condition() -> None:
    """A four-bar assembles at every crank angle exactly when it is Grashof with the crank or the ground
    shortest (crank-rocker, double crank)."""
    rng = np.random.default_rng(3)
    for _ in range(400):
        l1, l2, l3, l4 = rng.uniform(0.05, 0.3, 4)
        s = sorted((l1, l2, l3, l4))
        if abs(s[0] + s[3] - s[1] - s[2]) < 1e-3:
            continue  # change point: the 0.01 deg grid cannot decide
        rotates = s[0] + s[3] <= s[1] + s[2] and min(l1, l2) == s[0]
        values = {"crank_length": l2, "coupler_length": l3, "rocker_length": l4, "ground_length": l1}
        assert (assembly_failure("four-bar", values) is None) == rotates


@pytest.mark.parametrize("command", ["hparams", "simulate", "nominal", "design", "scan"])
def test_every_command_refuses_a_bad_file_in_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, command: str
) -> None:
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[mechanism]\ncrank_length = 0.2\n")
    extra = []
    if command == "scan":
        designs = tmp_path / "d.csv"
        designs.write_text("m,a,b\n0,0,0\n")
        extra = ["--designs-file", str(designs), "--fidelity", "chart", "--out", str(tmp_path / "s.jsonl")]
    code, out, err = cli(capsys, command, "--config", str(cfg), *extra)
    assert one_line_status_2(code, err), err
    assert "bad.toml: [mechanism]" in err and "cannot assemble at crank angles" in err and out == ""


def test_preset_and_config_exclude_each_other(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = cli(
        capsys, "nominal", "--config", str(ROOT / "examples" / "paper.toml"), "--preset", "paper"
    )
    assert one_line_status_2(code, err) and "--preset and --config" in err


# -- what the file attaches -----------------------------------------------------------------------------------


def test_paper_file_is_the_preset_at_the_envelope_centre() -> None:
    from clearance_env.params import preset

    study = load_study(ROOT / "examples" / "paper.toml")
    sc = study.scenario
    assert study.mechanism_type == "slider-crank" and study.joint == "A"
    assert sc.mechanism == preset().mechanism and sc.counterweight.mass == 0.0
    assert sc.omega == 115.0 and sc.clearance == pytest.approx(math.sqrt(5e-5 * 3e-4), rel=1e-15)
    assert [v.name for v in study.design_variables] == ["coupler.mass", "coupler.a", "coupler.b"]
    assert [v.bounds for v in study.design_variables] == [(0.0, 0.3), (-0.2, 0.2), (-0.1, 0.1)]


def test_a_fixed_coupler_counterweight_is_the_design_option(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """[[counterweight]] with numbers is part of the mechanism: the nominal loads equal those of --design."""
    cfg = tmp_path / "cw.toml"
    cfg.write_text("[[counterweight]]\nbody = 'coupler'\nmass = 0.15\na = -0.0873\nb = -0.0197\n")
    study = load_study(cfg)
    assert study.design_variables == () and study.scenario.counterweight.mass == 0.15
    code, out_file, err = cli(capsys, "nominal", "--config", str(cfg), "--samples", "12", "--json")
    assert code == 0, err
    code, out_opt, err = cli(capsys, "nominal", "--design=0.15,-0.0873,-0.0197", "--samples", "12", "--json")
    assert code == 0, err
    assert out_file == out_opt


def test_design_variables_follow_the_counterweight_list() -> None:
    """Two counterweights with free mass, a and b: six design variables, in file order; a fixed field is not
    one. The design problem takes all six; the chart constraint (the coupler's gradients) refuses them, naming
    them."""
    text = (
        "[[counterweight]]\nbody = 'coupler'\nmass = [0.0, 0.3]\na = [-0.2, 0.2]\nb = [-0.1, 0.1]\n"
        "[[counterweight]]\nbody = 'crank'\nmass = [0.0, 0.2]\na = [-0.05, 0.05]\nb = [-0.05, 0.05]\n"
        "[[counterweight]]\nbody = 'slider'\nmass = 0.1\n"
    )
    study = parse_study(text, "m.toml")
    names = [v.name for v in study.design_variables]
    assert names == ["coupler.mass", "coupler.a", "coupler.b", "crank.mass", "crank.a", "crank.b"]
    assert [c.body for c in study.scenario.extra_counterweights] == ["slider"]
    assert study.design_lower.tolist() == [0.0, -0.2, -0.1, 0.0, -0.05, -0.05]
    sc = study.scenario_for([0.1, 0.02, -0.03, 0.05, 0.01, 0.04])
    assert (sc.counterweight.mass, sc.counterweight.a, sc.counterweight.b) == (0.1, 0.02, -0.03)
    assert [(c.body, c.mass, c.a, c.b) for c in sc.extra_counterweights] == [
        ("crank", 0.05, 0.01, 0.04),
        ("slider", 0.1, 0.0, 0.0),
    ]
    with pytest.raises(ValueError, match="must be 6 finite values"):
        study.scenario_for([0.1, 0.0, 0.0])
    problem = study.problem()
    assert problem.names == tuple(names) and problem.scipy_bounds()[3] == (0.0, 0.2)
    with pytest.raises(ValueError, match=r"crank\.mass, crank\.a, crank\.b\); use a simulator-based method"):
        problem.chart_constraint()


def test_the_paper_file_maps_its_design_vector_as_the_design_option() -> None:
    from clearance_env.params import preset

    study = load_study(ROOT / "examples" / "paper.toml")
    x = (0.15, -0.0873, -0.0197)
    sc = study.scenario_for(x)
    assert sc == study.scenario.with_design(*x)
    assert sc.mechanism == preset().mechanism and study.problem().scenario_for(x) == sc


# -- one list of keys: schema, help and docs ---------------------------------------------------------------


def test_schema_help_and_docs_list_the_same_keys(capsys: pytest.CaptureFixture[str]) -> None:
    from clearance_env.flexible import YOUNGS_MODULUS_RANGE

    docs = (ROOT / "docs" / "design-cli.md").read_text()
    code, out, _ = cli(capsys, "design", "--help")
    assert code == 0
    help_text = " ".join(out.split())
    keys = {k for sec in SCHEMA.values() for k in sec} | set(COUNTERWEIGHT_KEYS)
    keys |= {k for kind in MECHANISM_KEYS.values() for k in kind}
    for key in keys:
        assert f"`{key}`" in docs, key
        assert f"{key}:" in help_text, key
    assert f"in {YOUNGS_MODULUS_RANGE}" in docs and f"in {YOUNGS_MODULUS_RANGE}" in help_text


def test_the_four_bar_file_is_the_shared_four_bar() -> None:
    from clearance_env.params import FourBar

    study = load_study(ROOT / "examples" / "four_bar.toml")
    sc = study.scenario
    assert study.mechanism_type == "four-bar" and study.joint == "A" and sc.joint.name == "A"
    assert sc.mechanism == FourBar(0.051, 0.152, 0.127, 0.140, 0.114, 0.341, 0.285)
    assert sc.mechanism.coupler_inertia == pytest.approx(0.341 * 0.152**2 / 12, rel=1e-15)
    assert (study.envelope.omega, study.envelope.clearance, study.envelope.stiffness) == (
        (80.0, 150.0),
        (5e-5, 3e-4),
        (5e7, 2e8),
    )
    assert [v.name for v in study.design_variables] == ["coupler.mass", "coupler.a", "coupler.b"]
    assert study.bounds.mass == (0.0, 0.3) and study.verification_model == "flexible"


def test_a_four_bar_with_two_free_counterweights_has_six_design_variables() -> None:
    text = _four_bar(branch="'crossed'", rocker_com="[0.06, 0.01]") + (
        "[clearance]\njoint = 'B'\n"
        "[[counterweight]]\nbody = 'coupler'\nmass = [0.0, 0.3]\na = [-0.2, 0.2]\nb = [-0.1, 0.1]\n"
        "[[counterweight]]\nbody = 'rocker'\nmass = [0.0, 0.2]\na = [-0.1, 0.1]\nb = [-0.05, 0.05]\n"
    )
    study = parse_study(text, "m.toml")
    mech = study.scenario.mechanism
    assert mech.branch == "crossed" and mech.rocker_com == (0.06, 0.01) and study.joint == "B"
    assert [v.name for v in study.design_variables] == [
        f"{body}.{f}" for body in ("coupler", "rocker") for f in ("mass", "a", "b")
    ]
    sc = study.scenario_for([0.1, 0.0, 0.0, 0.2, 0.05, -0.05])
    assert [(c.body, c.mass) for c in sc.counterweights] == [("coupler", 0.1), ("rocker", 0.2)]
    # one counterweight per link: the flexible linkage model carries them (its verification on request)
    assert (
        parse_study(text + "[verification]\nmodel = 'flexible'\n", "m.toml").verification_model == "flexible"
    )
    # [links] serve `simulate --model flexible` (the flexible linkage model), the verification staying rigid
    assert parse_study(text + "[links]\ndepth = 0.01\n", "m.toml").links.depth == 0.01


def test_a_four_bar_out_of_its_transmission_range_is_refused_by_the_key() -> None:
    """Assembles at every angle (Grashof, crank shortest) but FourBar refuses it: the reason is passed on, one
    line, under [mechanism]."""
    text = _four_bar(
        ground_length=0.225
    )  # s + l = 0.276 <= p + q = 0.279: a crank-rocker near its change point
    with pytest.raises(ValueError) as info:
        parse_study(text, "m.toml")
    msg = " ".join(str(info.value).split())
    assert msg.startswith("m.toml: [mechanism]") and "transmission angle" in msg and "180 deg" in msg


def test_a_flexible_scan_of_a_four_bar_runs_the_flexible_linkage_model(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """``scan --fidelity flexible`` of a four-bar file is the flexible linkage model on the file's four-bar with the
    design's coupler counterweight: its row's statistics are those of ``simulate_flexible`` on that scenario."""
    from clearance_env.flexible import simulate_flexible
    from clearance_env.scan import scan_scenario

    cfg = ROOT / "examples" / "four_bar.toml"
    designs = tmp_path / "d.csv"
    designs.write_text("m,a,b\n0.198,-0.0911,-0.0833\n")
    out = tmp_path / "s.jsonl"
    argv = ["scan", "--config", str(cfg), "--designs-file", str(designs), "--fidelity", "flexible", "--quiet"]
    argv += ["--omega", "150", "--clearance", "3e-4", "--revolutions", "2", "--out", str(out)]
    code, _, err = cli(capsys, *argv)
    assert code in (0, 1), err
    row = json.loads(out.read_text().splitlines()[0])
    assert row["fidelity"] == "flexible" and row["status"] == 0
    config = {"source": str(cfg), "text": cfg.read_text(encoding="utf-8")}
    sc = scan_scenario(row["design"], {"omega": 150.0, "clearance": 3e-4}, config)
    assert sc.counterweight.mass == 0.198 and type(sc.mechanism).__name__ == "FourBar"
    ref = simulate_flexible(sc, revolutions=2.0).statistics
    for key in ("loss_events_per_rev", "max_contact_force", "free_flight_fraction"):
        assert row["statistics"][key] == pytest.approx(getattr(ref, key), rel=1e-9), key


def test_a_four_bar_file_names_its_flexible_links_and_their_own_modulus(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """``[links] flexible`` and ``[links.NAME]`` reach the flexible linkage model; ``--flexible-links`` replaces the
    file's list; ``--json`` reports every link's midspan deflection (a rigid link's: zero)."""
    cfg = tmp_path / "fb.toml"
    text = (ROOT / "examples" / "four_bar.toml").read_text().split("[operating]")[0]
    cfg.write_text(
        text + "[links]\nflexible = ['coupler']\n[links.coupler]\nyoungs_modulus = 1e12\nelements = 3\n"
    )
    code, out, err = cli(capsys, "simulate", "--config", str(cfg), "--model", "flexible", "--revolutions", "2",
                         "--json", "--quiet", "--no-convergence-check")  # fmt: skip
    assert code == 0, err
    data = json.loads(out)
    assert data["flexible_links"] == ["coupler"] and data["settings"]["link_elements"] == [["coupler", 3]]
    assert data["midspan_deflection_crank_min"] == data["midspan_deflection_rocker_max"] == 0.0
    assert data["midspan_deflection_min"] == data["midspan_deflection_coupler_min"] < 0.0
    argv = [
        "simulate",
        "--config",
        str(cfg),
        "--model",
        "flexible",
        "--revolutions",
        "2",
        "--json",
        "--quiet",
    ]
    code, out, err = cli(capsys, *argv, "--no-convergence-check", "--flexible-links", "coupler,rocker")
    assert code == 0, err
    data = json.loads(out)
    assert data["flexible_links"] == ["coupler", "rocker"] and data["midspan_deflection_rocker_min"] < 0.0
    bad = tmp_path / "bad.toml"
    bad.write_text(text + "[links]\nflexible = ['slider']\n")
    code, _, err = cli(capsys, "simulate", "--config", str(bad), "--model", "flexible", "--revolutions", "2")
    assert (
        one_line_status_2(code, err)
        and "FlexibleLinks.flexible" in err
        and "slider" in err
        and "allowed" in err
    )


def test_the_flexible_model_refuses_a_clearance_joint_other_than_a_or_b(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    cfg = tmp_path / "b.toml"
    cfg.write_text("[clearance]\njoint = 'O2'\n")
    code, _, err = cli(capsys, "simulate", "--config", str(cfg), "--model", "flexible")
    assert one_line_status_2(code, err) and "clearance at A" in err and "O2" in err
    assert load_study(cfg).verification_model == "rigid"  # the design's verification too
    with pytest.raises(ValueError, match=r"\[verification\] model: 'flexible' must be one of rigid"):
        parse_study("[clearance]\njoint = 'B'\n[verification]\nmodel = 'flexible'\n", "m.toml")


def test_a_four_bar_design_verifies_on_the_flexible_linkage_model() -> None:
    """The four-bar with one clearance joint other than the driven pin O2 verifies on the flexible linkage model on
    request (rigid by default); with the clearance at O2 (the crank clamped to its shaft in that model) on the rigid
    model only. examples/four_bar.toml asks for the flexible verification at 4 Campbell steps and judges its
    search points on the verification's first steady window (8 revolutions, the last 3); four_bar_rigid.toml is
    the same study on rigid links with the method's search window."""
    flexible = load_study(ROOT / "examples" / "four_bar.toml")
    assert flexible.verification_model == "flexible" and flexible.verification_resolution == 4.0
    assert flexible.search_options() == {"revolutions": 8.0, "transient_revolutions": 5.0}
    crit = flexible.verify_options()["criterion"]
    assert flexible.search_revolutions == crit.revolutions
    assert flexible.search_transient_revolutions == crit.revolutions - crit.window
    rigid = load_study(ROOT / "examples" / "four_bar_rigid.toml")
    assert rigid.verification_model == "rigid" and rigid.search_options() == {}
    for field in ("scenario", "envelope", "bounds", "requirement", "objective", "counterweights"):
        assert getattr(rigid, field) == getattr(flexible, field), field
    head = (ROOT / "examples" / "four_bar.toml").read_text().split("[operating]")[0]
    flex = "[verification]\nmodel = 'flexible'\n"
    assert parse_study(head + "[clearance]\njoint = 'O4'\n" + flex, "m.toml").verification_model == "flexible"
    assert parse_study(head + "[clearance]\njoint = 'O2'\n", "m.toml").verification_model == "rigid"
    with pytest.raises(
        ValueError, match=r"\[verification\] model: 'flexible' must be one of rigid.*other than O2"
    ):
        parse_study(head + "[clearance]\njoint = 'O2'\n[verification]\nmodel = 'flexible'\n", "m.toml")


def test_the_search_window_keys_reach_the_method_and_refuse_what_leaves_no_judged_revolution() -> None:
    """``[search] revolutions`` / ``transient_revolutions`` become the envelope evaluation's options of the
    simulator-driven methods; a start-up that leaves less than one judged revolution is refused, naming the key,
    the value and the allowed range."""
    from clearance_env.cli.design import _method_options

    study = parse_study("[search]\nrevolutions = 6\ntransient_revolutions = 3\n", "m.toml")
    opts = _method_options(study, "multi-fidelity")
    assert (opts["revolutions"], opts["transient_revolutions"]) == (6.0, 3.0)
    assert _method_options(study, "random") == {"revolutions": 6.0, "transient_revolutions": 3.0}
    assert "revolutions" not in _method_options(parse_study("", "m.toml"), "multi-fidelity")
    with pytest.raises(ValueError, match=r"\[search\] transient_revolutions: 5.5 must lie in .*\[0, 5\]"):
        parse_study("[search]\nrevolutions = 6\ntransient_revolutions = 5.5\n", "m.toml")
    with pytest.raises(ValueError, match=r"\[search\] transient_revolutions: 3.5 must lie in .*\[0, 3\]"):
        parse_study("[search]\ntransient_revolutions = 3.5\n", "m.toml")  # the method's 4 revolutions


# -- the ranges the help states are the ranges the code accepts ------------------------------------------------

_INTERVAL = re.compile(r"in ([\[(])([-+0-9.e]+), ([-+0-9.e]+)([\])])")
_INTEGER_KEYS = {"elements_crank", "elements_coupler", "budget", "revolutions", "workers", "max_revolutions"}
_INTEGER_KEYS |= {"population", "generations", "rigid_revolutions"}  # [objective] (balancing front)


def _ranged_keys() -> list[tuple[str, str, float, float, bool, bool]]:
    out = []
    for section, keys in SCHEMA.items():
        for key, text in keys.items():
            found = _INTERVAL.search(text)
            if (
                found
                and section not in ("mechanism", "counterweight")
                and key not in ("grid", "max_revolutions")
            ):
                lo, hi = float(found.group(2)), float(found.group(3))
                out.append((section, key, lo, hi, found.group(1) == "(", found.group(4) == ")"))
    return out


def _accepted(section: str, key: str, value: float) -> bool:
    text = f"{value:d}" if key in _INTEGER_KEYS else repr(float(value))
    try:
        parse_study(f"[{section}]\n{key} = {text}\n", "m.toml")
    except ValueError as exc:
        assert f"[{section}] {key}" in str(exc), exc
        return False
    return True


@pytest.mark.parametrize(("section", "key", "lo", "hi", "lo_open", "hi_open"), _ranged_keys())
def test_every_stated_range_is_the_accepted_range(
    section: str, key: str, lo: float, hi: float, lo_open: bool, hi_open: bool
) -> None:
    """At each end of the interval the help (and ``design --help``) states: the end itself is accepted exactly
    when the interval is closed there, and a value just outside is refused, naming the key."""
    if key in _INTEGER_KEYS:
        lo_i, hi_i = int(lo), int(hi)
        assert _accepted(section, key, lo_i) and _accepted(section, key, hi_i)
        assert not _accepted(section, key, lo_i - 1) and not _accepted(section, key, hi_i + 1)
        return
    step = 1e-6
    below = lo - step * max(abs(lo), 1.0) if lo <= 0 else lo * (1 - step)
    above = hi * (1 + step)
    assert _accepted(section, key, lo) is not lo_open and _accepted(section, key, hi) is not hi_open
    assert not _accepted(section, key, below) and not _accepted(section, key, above)


def test_the_docs_state_the_ranges_of_the_help() -> None:
    """The row of each ranged key in docs/design-cli.md states the help's interval."""
    rows = [ln for ln in (ROOT / "docs" / "design-cli.md").read_text().splitlines() if ln.startswith("|")]
    sections, current = [], None  # each row's section: a row starting "| `[name]` |" opens it
    for r in rows:
        first = r.strip("|").split("|")[0].strip()
        current = first.strip("`[]") if first.startswith("`[") else current
        sections.append(current)
    for section, key, lo, hi, lo_open, hi_open in _ranged_keys():
        own = [r for r, s in zip(rows, sections, strict=True) if s == section and f"`{key}`" in r]
        row = own[0] if own else next(r for r in rows if f"`{key}`" in r)
        stated = [
            (float(f.group(2)), float(f.group(3)), f.group(1) == "(", f.group(4) == ")")
            for f in _INTERVAL.finditer(row)
        ]
        assert (lo, hi, lo_open, hi_open) in stated, (key, row)


def test_the_flexible_model_takes_the_files_links_and_the_options_override_them(tmp_path: Path) -> None:
    from clearance_env.cli import build_parser
    from clearance_env.cli._common import simulator_settings
    from clearance_env.simulation.registry import get_simulator

    cfg = tmp_path / "links.toml"
    cfg.write_text("[links]\ndepth = 0.01\nelements_coupler = 6\n")
    flexible = get_simulator("flexible")
    for argv, depth, elements in (([], 0.01, 6), (["--depth", "0.02"], 0.02, 6)):
        args = build_parser().parse_args(["simulate", "--config", str(cfg), "--model", "flexible", *argv])
        links = simulator_settings(args, flexible)["links"]
        assert (links.depth, links.elements_coupler, links.elements_crank) == (depth, elements, 2)
    args = build_parser().parse_args(["simulate", "--model", "flexible"])
    assert simulator_settings(args, flexible)["links"].depth == 0.005  # no file: the defaults


def test_the_coupler_space_is_todays_design_vector() -> None:
    """CounterweightSpace.coupler(): the same box, unit map, scenario and J as DesignBounds and
    CounterweightProblem; J of a two-counterweight space is the sum of the two."""
    from clearance_env.design import CounterweightProblem, DesignBounds
    from clearance_env.params import preset
    from clearance_env.robust.mechanism_file import CounterweightEntry, CounterweightSpace

    space, bounds = CounterweightSpace.coupler(), DesignBounds()
    assert space.lower.tolist() == bounds.lower.tolist() and space.upper.tolist() == bounds.upper.tolist()
    u = np.array([0.3, -0.7, 1.4])
    assert space.from_unit(u).tolist() == bounds.from_unit(u).tolist()
    x = np.array([0.15, -0.0873, -0.0197])
    for objective in ("seed", "mass-and-inertia"):
        problem = CounterweightProblem(preset(), objective=objective)
        assert space.objective(x, objective, problem.reference_length) == problem.objective(x)
        assert space.scenario_for(preset(), x) == problem.scenario_for(x)
    two = CounterweightSpace((*space.entries, CounterweightEntry("crank", (0.0, 0.1), (-0.02, 0.02))))
    y = [*x, 0.05, 0.01]
    assert two.names[3:] == ("crank.mass", "crank.a")
    expected = space.objective(x, "seed") + 0.05 * 0.01**2
    assert two.objective(y, "seed") == pytest.approx(expected, rel=1e-15)


def test_scan_with_a_file_is_the_scan_of_its_scenario(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """A chart scan of examples/paper.toml gives the rows of the preset scan at the file's envelope centre (the
    file's text is part of the task, so only the task hash differs)."""
    designs = tmp_path / "d.csv"
    designs.write_text("m,a,b\n0,0,0\n0.15,-0.0873,-0.0197\n")
    base = ["scan", "--designs-file", str(designs), "--fidelity", "chart", "--quiet", "--executor", "local"]
    study = load_study(ROOT / "examples" / "paper.toml")
    rows = []
    for extra, name in (
        (["--config", str(ROOT / "examples" / "paper.toml")], "file.jsonl"),
        (
            ["--omega", repr(study.scenario.omega), "--clearance", repr(study.scenario.clearance)],
            "plain.jsonl",
        ),
    ):
        code, _, err = cli(capsys, *base, *extra, "--out", str(tmp_path / name))
        assert code == 0, err
        rows.append([json.loads(line) for line in (tmp_path / name).read_text().splitlines()])
    strip = ("task_hash", "wall_time_s")
    assert [{k: v for k, v in r.items() if k not in strip} for r in rows[0]] == [
        {k: v for k, v in r.items() if k not in strip} for r in rows[1]
    ]
    assert rows[0][0]["task_hash"] != rows[1][0]["task_hash"]
