"""``clearance-env design`` with ``[objective] kind = "pareto"``: front.json / front.md / front.png, every front
design verified (rigid) and its reported chart margin equal to an independent evaluation; bad [objective]
tables refused with one line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from clearance_env.balance_front import chart_contact_margin
from clearance_env.robust.config import load_study
from tests.test_hardening import cli, one_line_status_2

ROOT = Path(__file__).resolve().parents[1]
EXTRA = (
    "[[counterweight]]\nbody = 'crank'\nmass = [0.0, 0.3]\na = [-0.2, 0.2]\nb = [-0.05, 0.05]\n"
    "[[counterweight]]\nbody = 'rocker'\nmass = [0.0, 0.5]\na = [-0.3, 0.3]\nb = [-0.05, 0.05]\n"
)


def _config(tmp_path: Path, objective: str) -> Path:
    text = (ROOT / "examples" / "four_bar_rigid.toml").read_text()
    head, tail = text.split("[requirement]")
    cfg = tmp_path / "pareto.toml"
    cfg.write_text(head + EXTRA + "\n[requirement]" + tail + "\n" + objective)
    return cfg


@pytest.mark.slow
def test_pareto_design_writes_a_verified_front(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    cfg = _config(
        tmp_path,
        '[objective]\nkind = "pareto"\nobjectives = ["contact_margin", "shaking_force_rms", "inertia"]\n'
        "population = 4\ngenerations = 1\nrigid_revolutions = 2\n",
    )
    out = tmp_path / "out"
    out.mkdir()
    code, stdout, err = cli(capsys, "design", "--config", str(cfg), "--out", str(out), "--json", "--quiet")
    assert code == 0, err
    data = json.loads(stdout)
    assert sorted(Path(p).name for p in data["outputs"]) == ["front.json", "front.md", "front.png"]
    assert json.loads((out / "front.json").read_text())["front"] == data["front"]
    study = load_study(cfg)
    space = study.design_space
    clearances = tuple(sorted(set(study.envelope.clearance)))
    assert data["names"] == list(space.names) and len(data["front"]) >= 1
    for d in data["front"]:
        v = d["verification"]
        assert v["model"] == "rigid" and len(v["points"]) == 9
        assert v["passed"] == (
            v["all_succeeded"] and v["worst_min_force_ratio"] >= study.requirement.min_force_ratio
        )
        x = np.array([d["design"][n] for n in space.names])
        sc = space.scenario_for(study.scenario, x)
        assert d["chart_margin"] == chart_contact_margin(sc, clearances)
    # the fully balanced (Berkof-Lowen) design is marked, with no shaking force
    assert data["marked"]["balanced"]["force_ratio"] <= 1e-12
    table = (out / "front.md").read_text()
    assert "| balanced |" in table and "| seed |" in table


@pytest.mark.parametrize(
    ("objective", "needle"),
    [
        ('[objective]\nkind = "best"\n', "[objective] kind"),
        ('[objective]\nkind = "pareto"\nobjectives = ["inertia"]\n', "[objective] objectives"),
        ('[objective]\nkind = "pareto"\npopulation = 2\n', "[objective] population"),
    ],
)
def test_bad_objective_table_is_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, objective: str, needle: str
) -> None:
    code, _, err = cli(capsys, "design", "--config", str(_config(tmp_path, objective)))
    assert one_line_status_2(code, err) and needle in err
