"""The four-bar of examples/four_bar.toml through the commands: hparams' flypasts are where the nominal
command's reaction at the clearance joint has its local minima (Haines' flypast: R . dR/dt = 0, the closest
approach of R to the origin, ``Ru* = |R|`` there), and simulate's contact-force scale is the nominal command's
mean |R| at that joint. Slow: each compiles the four-bar's kernels once."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.test_hardening import cli

ROOT = Path(__file__).resolve().parents[1]
FOUR_BAR = ROOT / "examples" / "four_bar.toml"

pytestmark = pytest.mark.slow


def _nominal_magnitude(
    capsys: pytest.CaptureFixture[str], config: Path, joint: str, samples: int
) -> np.ndarray:
    code, out, err = cli(
        capsys, "nominal", "--config", str(config), "--omega", "100", "--samples", str(samples), "--json"
    )
    assert code == 0, err
    return np.array([s["joints"][joint]["magnitude"] for s in json.loads(out)["samples"]])


def _check_flypasts_are_the_minima(flypasts: list[dict], mag: np.ndarray, omega: float) -> None:
    """Near a flypast R(t) = (Ru*, Rdot_v* (t - t*)) in its (u, v) frame to first order, so the grid's local
    minimum of |R| is ``hypot(Ru*, Rdot_v* dt)`` at the grid angle nearest the flypast, ``dt`` its time offset."""
    deg = 360.0 * np.arange(mag.size) / mag.size
    for fp in flypasts:
        offset = (deg - fp["crank_angle_deg"] + 180.0) % 360.0 - 180.0
        near = np.abs(offset) <= 1.0
        k = np.flatnonzero(near)[np.argmin(mag[near])]
        assert abs(offset[k]) <= 0.5 * 360.0 / mag.size + 1e-9  # the grid's local minimum is the flypast
        dt = np.radians(offset[k]) / omega
        assert mag[k] == pytest.approx(np.hypot(fp["Ru"], fp["Rdot_v"] * dt), rel=1e-3)


@pytest.mark.parametrize("joint", ["A", "B"])
def test_hparams_flypasts_are_the_minima_of_the_nominal_reaction(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, joint: str
) -> None:
    config = tmp_path / "fb.toml"
    config.write_text(FOUR_BAR.read_text().replace('joint = "A"', f'joint = "{joint}"'))
    argv = ["--config", str(config), "--omega", "100", "--clearance", "5e-5", "--compliant-criterion", "none"]
    code, out, err = cli(capsys, "hparams", *argv, "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["joint"] == joint and data["omega"] == 100.0 and len(data["flypasts"]) >= 1
    _check_flypasts_are_the_minima(data["flypasts"], _nominal_magnitude(capsys, config, joint, 7200), 100.0)


def test_simulate_four_bar_scales_its_contact_force_by_the_nominal_reaction(
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = ["--config", str(FOUR_BAR), "--omega", "100", "--clearance", "5e-5", "--stiffness", "1e8"]
    code, out, err = cli(
        capsys, "simulate", *argv, "--revolutions", "2", "--json", "--quiet", "--no-convergence-check"
    )
    assert code == 0, err
    data = json.loads(out)
    assert (data["mechanism"], data["joint"], data["status"]) == ("four-bar", "A", 0)
    mag = _nominal_magnitude(capsys, FOUR_BAR, "A", 360)
    assert data["reference_force"] == pytest.approx(mag.mean(), rel=1e-12)
