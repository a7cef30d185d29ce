"""``clearance-env nominal``: the JSON keys documented in docs/cli.md, the slider-crank's numbers of today's
closed form, and the laws every mechanism's loads obey (the crank's Newton-Euler equations, zero mean power and
zero mean shaking force over a revolution at constant speed)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from clearance_env.nominal import nominal_analysis
from clearance_env.params import preset
from tests.test_hardening import cli, one_line_status_2

ROOT = Path(__file__).resolve().parents[1]
SEED = "0.15,-0.0873,-0.0197"


def _nominal(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    code, out, err = cli(capsys, "nominal", *argv, "--json")
    assert code == 0, err
    return json.loads(out)


def _arrays(data: dict) -> dict[str, np.ndarray]:
    s = data["samples"]
    out = {
        "theta": np.radians([r["theta_deg"] for r in s]),
        "tau": np.array([r["driving_torque"] for r in s]),
        "shaking_force": np.array([r["shaking_force"] for r in s]),
        "shaking_moment": np.array([r["shaking_moment"] for r in s]),
    }
    out["joint_names"] = list(s[0]["joints"])
    for name in s[0]["joints"]:
        out[name] = np.array([r["joints"][name]["force"] for r in s])
        mags = np.array([r["joints"][name]["magnitude"] for r in s])
        assert np.allclose(mags, np.hypot(out[name][:, 0], out[name][:, 1]), rtol=1e-14, atol=0.0)
    return out


def test_json_shape_and_angles(capsys: pytest.CaptureFixture[str]) -> None:
    data = _nominal(capsys, "--samples", "7", "--omega", "120")
    balancing = {"shaking_force_rms", "shaking_force_peak", "shaking_moment_rms", "shaking_moment_peak"}
    balancing |= {"torque_fluctuation", "joint_force_peaks"}  # tests/test_cli_nominal_balancing.py
    assert set(data) == {"omega", "samples", *balancing} and data["omega"] == 120.0
    assert [r["theta_deg"] for r in data["samples"]] == [360.0 * k / 7 for k in range(7)]
    for r in data["samples"]:
        assert set(r) == {"theta_deg", "joints", "driving_torque", "shaking_force", "shaking_moment"}
        assert list(r["joints"]) == ["O2", "A", "B", "guide"]
        assert all(len(j["force"]) == 2 for j in r["joints"].values())
        assert all(set(r["joints"][k]) == {"force", "magnitude"} for k in ("O2", "A", "B"))
        assert set(r["joints"]["guide"]) == {"force", "magnitude", "moment"}  # a slider joint
    assert len(_nominal(capsys)["samples"]) == 360


def test_slider_crank_equals_todays_closed_form(capsys: pytest.CaptureFixture[str]) -> None:
    """O2 on the crank from the ground, A on the coupler from the crank, B on the slider from the coupler, the
    guide's on the slider: today's ``crank_pivot_force``, ``bearing_force``, ``slider_pin_force``, ``(0,
    guide_force)`` (and torque, shaking force and moment)."""
    got = _arrays(_nominal(capsys, "--design", SEED, "--omega", "130", "--samples", "90"))
    sc = preset().with_design(0.15, -0.0873, -0.0197).with_omega(130.0)
    ref = nominal_analysis(sc, got["theta"])
    scale = np.abs(ref.bearing_force).max()
    for name, expected in (
        ("O2", ref.crank_pivot_force),
        ("A", ref.bearing_force),
        ("B", ref.slider_pin_force),
        ("guide", np.stack([np.zeros_like(ref.guide_force), ref.guide_force], -1)),
        ("shaking_force", ref.shaking_force),
    ):
        assert np.abs(got[name] - expected).max() <= 1e-12 * scale, name
    torque_scale = np.abs(ref.driving_torque).max()
    assert np.abs(got["tau"] - ref.driving_torque).max() <= 1e-12 * torque_scale
    assert (
        np.abs(got["shaking_moment"] - ref.shaking_moment).max() <= 1e-12 * np.abs(ref.shaking_moment).max()
    )


def _crank_laws(got: dict[str, np.ndarray], l2: float, m2: float, omega: float, com: float) -> None:
    """The crank turns at constant speed about the fixed O2: F_O2 - F_A = m2 a_G (a_G = -omega^2 r_G) and the
    moments about O2 balance, tau = r_A x F_A."""
    th = got["theta"]
    e = np.stack([np.cos(th), np.sin(th)], -1)
    residual = got["O2"] - got["A"] + m2 * omega**2 * com * e
    assert np.abs(residual).max() <= 1e-11 * np.abs(got["A"]).max()
    r_a = l2 * e
    moment = r_a[:, 0] * got["A"][:, 1] - r_a[:, 1] * got["A"][:, 0]
    assert np.abs(got["tau"] - moment).max() <= 1e-11 * np.abs(got["tau"]).max()


def _periodic_means_vanish(got: dict[str, np.ndarray]) -> None:
    """At constant crank speed the kinetic energy and the momentum are periodic: the mean driving power
    (tau omega = dT/dt) and the mean shaking force (minus the rate of the momentum) vanish over a revolution; the
    uniform sample mean of a smooth periodic function converges spectrally."""
    assert abs(got["tau"].mean()) <= 1e-9 * np.abs(got["tau"]).max()
    assert np.abs(got["shaking_force"].mean(axis=0)).max() <= 1e-9 * np.abs(got["shaking_force"]).max()


def test_slider_crank_obeys_the_crank_laws_and_the_periodic_balances(
    capsys: pytest.CaptureFixture[str],
) -> None:
    got = _arrays(_nominal(capsys, "--design", SEED))
    mech = preset().mechanism
    _crank_laws(got, mech.crank_length, mech.crank_mass, 100.0, 0.5 * mech.crank_length)
    _periodic_means_vanish(got)
    ground = -(got["O2"] + got["guide"])  # the ground holds the crank at O2 and the slider on its guide
    assert np.abs(got["shaking_force"] - ground).max() <= 1e-11 * np.abs(got["O2"]).max()


def test_four_bar_obeys_the_crank_laws_and_the_periodic_balances(capsys: pytest.CaptureFixture[str]) -> None:
    """The four-bar of examples/four_bar.toml: the crank's laws, the zero means, and the ground takes the
    shaking force through O2 and O4 alone: Fs = -(F_O2 + F_O4)."""
    got = _arrays(_nominal(capsys, "--config", str(ROOT / "examples" / "four_bar.toml"), "--omega", "100"))
    assert {"O2", "A", "B", "O4"} <= set(got)
    _crank_laws(got, 0.051, 0.114, 100.0, 0.5 * 0.051)
    _periodic_means_vanish(got)
    ground = -(got["O2"] + got["O4"])
    assert np.abs(got["shaking_force"] - ground).max() <= 1e-11 * np.abs(got["O2"]).max()


def test_table_lists_the_extremes(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = cli(capsys, "nominal", "--samples", "360")
    assert code == 0, err
    data = _arrays(_nominal(capsys, "--samples", "360"))
    mag = np.hypot(data["A"][:, 0], data["A"][:, 1])
    k = int(np.argmax(mag))
    assert (
        f"|F_A|: min {mag.min():.5g} N at" in out
        and f"max {mag[k]:.5g} N at {np.degrees(data['theta'][k]):.3f}" in out
    )
    lines = (
        2 + 2 + 360 + len(data["joint_names"]) + 2
    )  # header, table head, rows, extremes, torque, balancing
    assert len(out.splitlines()) == lines


@pytest.mark.parametrize(
    "argv",
    [
        ["--samples", "0"],
        ["--samples", "1000000"],
        ["--samples", "x"],
        ["--omega", "-5"],
        ["--clearance", "1e-4"],
        ["--design", "1,2"],
    ],
)
def test_bad_options_are_one_line(capsys: pytest.CaptureFixture[str], argv: list[str]) -> None:
    code, _, err = cli(capsys, "nominal", *argv)
    assert one_line_status_2(code, err), err


def test_a_fixed_crank_counterweight_of_the_file_reaches_the_analysis(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """[[counterweight]] body = "crank" at (a, b) from the crank's centre of mass: the crank's Newton-Euler
    equation with the lumped first moment, F_O2 - F_A = -omega^2 (m2 l2/2 e_x' + m ((l2/2 + a) e_x' + b e_y'))
    in the crank frame (e_x' along O2->A)."""
    cfg = tmp_path / "cw.toml"
    cfg.write_text(
        (ROOT / "examples" / "four_bar.toml").read_text()
        + '[[counterweight]]\nbody = "crank"\nmass = 0.05\na = -0.04\nb = 0.01\n'
    )
    got = _arrays(_nominal(capsys, "--config", str(cfg), "--omega", "90", "--samples", "72"))
    th = got["theta"]
    ex = np.stack([np.cos(th), np.sin(th)], -1)
    ey = np.stack([-np.sin(th), np.cos(th)], -1)
    first_moment = 0.114 * 0.0255 * ex + 0.05 * ((0.0255 - 0.04) * ex + 0.01 * ey)
    residual = got["O2"] - got["A"] + 90.0**2 * first_moment
    assert np.abs(residual).max() <= 1e-11 * np.abs(got["A"]).max()
    plain = _arrays(
        _nominal(
            capsys, "--config", str(ROOT / "examples" / "four_bar.toml"), "--omega", "90", "--samples", "72"
        )
    )
    assert np.abs(plain["O2"] - got["O2"]).max() > 1.0  # the counterweight changes the pivot load [N]
