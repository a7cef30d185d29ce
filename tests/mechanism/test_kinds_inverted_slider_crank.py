"""The inverted slider-crank as a named mechanism type: one module (``mechanism/kinds/inverted_slider_crank.py``)
makes it a ``[mechanism] type`` of every command and a ``mechanism=`` of the envs.

The physics checks are analytic at theta = 0, where O2, A and O4 are collinear on the x axis: the block (centre
at A) accelerates as A does, ``-omega^2 l2`` along x, and the frictionless slide along the rod (the x axis) takes
no x force, so the crank pushes the block with ``F_A = (-m_b omega^2 l2, 0)`` and the ground holds the crank with
``F_O2 = (-(m_b + m_c / 2) omega^2 l2, 0)``; the rod turns at ``omega l2 / (l1 - l2)`` with no angular
acceleration (the extreme of its rate), so ``F_O4 = (m_r (omega l2 / (l1 - l2))^2 l_r / 2, 0)``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from clearance_env.envs.trials import MECHANISMS, resolve_mechanism
from clearance_env.mechanism.factories import inverted_slider_crank
from clearance_env.mechanism.kinds import get, mechanism_types
from clearance_env.mechanism.kinds.inverted_slider_crank import InvertedSliderCrank
from clearance_env.params import preset
from clearance_env.robust.config import SCHEMA, parse_study
from tests.test_hardening import cli, one_line_status_2

# non-default values, so that a key mapped to the wrong field shows
VALUES = {
    "crank_length": 0.045,
    "ground_length": 0.150,
    "rod_length": 0.260,
    "crank_mass": 0.100,
    "block_mass": 0.150,
    "rod_mass": 0.350,
    "block_inertia": 3.0e-5,
}
OMEGA = 120.0


def _file(tmp_path: Path, **overrides: float) -> Path:
    values = {**VALUES, **overrides}
    lines = ["[mechanism]", 'type = "inverted-slider-crank"']
    lines += [f"{k} = {v!r}" for k, v in values.items()]
    lines += ["[operating]", f"omega = {OMEGA}", "[clearance]", "radius = 5e-5"]
    lines += ["[[counterweight]]", 'body = "block"', "mass = [0.0, 0.1]"]
    path = tmp_path / "isc.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_the_type_is_listed_by_the_file_schema_and_the_envs() -> None:
    entry = get("inverted-slider-crank")
    assert entry is not None and list(mechanism_types())[-1] == "inverted-slider-crank"
    assert "inverted-slider-crank" in MECHANISMS
    assert "inverted-slider-crank" in SCHEMA["mechanism"]["type"]
    for key in ("rod_length", "block_mass", "rod_mass", "block_inertia"):
        assert "(inverted-slider-crank only)" in SCHEMA["mechanism"][key]
    assert "inverted-slider-crank: O2, A, O4" in SCHEMA["clearance"]["joint"]


def test_the_file_builds_the_factory_linkage(tmp_path: Path) -> None:
    study = parse_study(_file(tmp_path).read_text())
    assert study.mechanism_type == "inverted-slider-crank"
    assert study.scenario.mechanism == inverted_slider_crank(**VALUES)
    assert study.scenario.counterweight.body == "block" and study.scenario.counterweight.mass == 0.0
    assert [e.body for e in study.counterweights] == ["block"]


def test_the_envs_take_the_name_and_the_parameters() -> None:
    sc = resolve_mechanism(preset(), "inverted-slider-crank", "O4")
    assert sc.mechanism == inverted_slider_crank() and sc.joint.name == "O4"
    sc = resolve_mechanism(preset(), InvertedSliderCrank(**VALUES), None)
    assert sc.mechanism == inverted_slider_crank(**VALUES)


def test_a_rod_too_short_is_refused_with_the_angles_where_the_block_leaves_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    l2, l1, lr = VALUES["crank_length"], VALUES["ground_length"], 0.18
    code, _, err = cli(capsys, "nominal", "--config", str(_file(tmp_path, rod_length=lr)))
    assert one_line_status_2(code, err), err
    # |A - O4| = lr at cos(theta) = (l2^2 + l1^2 - lr^2) / (2 l1 l2); beyond it (around 180 deg) the block is off
    edge = math.degrees(math.acos((l2 * l2 + l1 * l1 - lr * lr) / (2 * l1 * l2)))
    first = math.ceil(edge * 100) / 100
    assert f"cannot assemble at crank angles {first:.2f}-{360 - first:.2f} deg" in err, err
    assert "[mechanism]" in err and "rod_length" in err


def test_a_counterweight_on_a_body_it_has_not_is_refused(tmp_path: Path) -> None:
    text = _file(tmp_path).read_text().replace('body = "block"', 'body = "coupler"')
    with pytest.raises(
        ValueError,
        match=r"'coupler' must be a moving body of the inverted-slider-crank, one of "
        r"crank, block, rod",
    ):
        parse_study(text)


def test_nominal_on_the_file_obeys_newton_at_theta_zero(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, err = cli(capsys, "nominal", "--config", str(_file(tmp_path)), "--json")
    assert code == 0, err
    data = json.loads(out)
    s0 = next(s for s in data["samples"] if s["theta_deg"] == 0.0)
    l2, l1, lr = VALUES["crank_length"], VALUES["ground_length"], VALUES["rod_length"]
    mb, mc, mr = VALUES["block_mass"], VALUES["crank_mass"], VALUES["rod_mass"]
    w2l = OMEGA**2 * l2
    scale = w2l * (mb + mc + mr)
    np.testing.assert_allclose(s0["joints"]["A"]["force"], [-mb * w2l, 0.0], rtol=1e-10, atol=1e-10 * scale)
    np.testing.assert_allclose(
        s0["joints"]["O2"]["force"], [-(mb + mc / 2) * w2l, 0.0], rtol=1e-10, atol=1e-10 * scale
    )
    rate = OMEGA * l2 / (l1 - l2)
    np.testing.assert_allclose(
        s0["joints"]["O4"]["force"], [mr * rate**2 * lr / 2, 0.0], rtol=1e-10, atol=1e-10 * scale
    )
    # no dissipation, constant speed: the kinetic energy is periodic, so the driving torque averages to zero
    torque = np.array([s["driving_torque"] for s in data["samples"]])
    assert abs(torque.mean()) <= 1e-10 * np.abs(torque).max()


def test_hparams_on_the_file_sees_the_bearing_load_at_a(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, err = cli(capsys, "hparams", "--config", str(_file(tmp_path)), "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["joint"] == "A"
    at_zero = [f for f in data["flypasts"] if abs(f["crank_angle_deg"]) < 1e-6]
    assert len(at_zero) == 1, data["flypasts"]
    # the flypast's load is the nominal reaction at A: |F_A| = m_b omega^2 l2 at theta = 0 (module docstring)
    expected = VALUES["block_mass"] * OMEGA**2 * VALUES["crank_length"]
    assert at_zero[0]["Ru"] == pytest.approx(expected, rel=1e-9)
    assert all(math.isfinite(f["h1"]) and f["h1"] > 0 for f in data["flypasts"])


def test_the_env_designs_the_block_counterweight() -> None:
    from clearance_env.envs.slider_crank import SliderCrankClearanceEnv

    env = SliderCrankClearanceEnv(mechanism="inverted-slider-crank", fidelity="chart")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(env.action_space.shape))
    assert info["status"] == 0 and math.isfinite(info["chart_margin"]), info
    m, a, b = (info["design"][k] for k in ("m", "a", "b"))
    # l_ref of mass-and-inertia: half the block's length. params measures a body by its named points; the block's
    # and the rod's all sit at their frame origins (A; O4 and the moving slide point), so both take the longest
    # body's, the crank's l2 = 0.051 m
    assert info["objective"] == pytest.approx(m * (a * a + b * b) + m * 0.0255**2, rel=1e-12)
