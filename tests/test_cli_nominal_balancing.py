"""``clearance-env nominal --json`` reports the balancing quantities: their definitions on the printed samples,
and the Berkof-Lowen four-bar (fixed crank and rocker counterweights in the mechanism file) has no shaking force."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from clearance_env.balancing import four_bar_full_force_balance
from clearance_env.params import FourBar
from tests.test_hardening import cli

ROOT = Path(__file__).resolve().parents[1]
KEYS = (
    "shaking_force_rms",
    "shaking_force_peak",
    "shaking_moment_rms",
    "shaking_moment_peak",
    "torque_fluctuation",
)


def _nominal(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    code, out, err = cli(capsys, "nominal", *argv, "--json")
    assert code == 0, err
    return json.loads(out)


@pytest.mark.parametrize(
    "argv", [(), ("--config", str(ROOT / "examples" / "four_bar.toml"))], ids=["seed", "four-bar"]
)
def test_balancing_quantities_follow_their_definitions_on_the_samples(
    capsys: pytest.CaptureFixture[str], argv: tuple[str, ...]
) -> None:
    data = _nominal(capsys, *argv, "--samples", "720")
    s = data["samples"]
    f = np.array([r["shaking_force"] for r in s])
    m = np.array([r["shaking_moment"] for r in s])
    tau = np.array([r["driving_torque"] for r in s])
    mag = np.hypot(f[:, 0], f[:, 1])
    assert data["shaking_force_peak"] == pytest.approx(mag.max(), rel=1e-14)
    assert data["shaking_force_rms"] == pytest.approx(np.sqrt(np.mean(mag**2)), rel=1e-14)
    assert data["shaking_moment_peak"] == pytest.approx(np.abs(m).max(), rel=1e-14)
    assert data["shaking_moment_rms"] == pytest.approx(np.sqrt(np.mean(m**2)), rel=1e-14)
    assert data["torque_fluctuation"] == pytest.approx(tau.max() - tau.min(), rel=1e-14)
    for name, peak in data["joint_force_peaks"].items():
        assert peak == pytest.approx(max(r["joints"][name]["magnitude"] for r in s), rel=1e-14)
    assert data["shaking_force_rms"] < data["shaking_force_peak"]


def test_full_force_balanced_four_bar_reports_no_shaking_force(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    example = ROOT / "examples" / "four_bar.toml"
    plain = _nominal(capsys, "--config", str(example), "--samples", "360")
    crank, rocker = four_bar_full_force_balance(FourBar())
    text = example.read_text().split("[[counterweight]]")[0]
    for c in (crank, rocker):
        text += f"[[counterweight]]\nbody = '{c.body}'\nmass = {c.mass!r}\na = {c.a!r}\nb = {c.b!r}\n"
    cfg = tmp_path / "balanced.toml"
    cfg.write_text(text)
    bal = _nominal(capsys, "--config", str(cfg), "--samples", "360")
    assert plain["shaking_force_peak"] > 100.0
    assert bal["shaking_force_peak"] <= 1e-9 * plain["shaking_force_peak"]
    # the classic side effect: a larger torque fluctuation and crank-pivot load
    assert bal["torque_fluctuation"] > plain["torque_fluctuation"]
    assert bal["joint_force_peaks"]["O2"] > plain["joint_force_peaks"]["O2"]
    assert all(k in bal for k in KEYS)
