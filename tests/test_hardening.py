"""Bad input and faults, as a new user meets them: one line and exit status 2, nothing half-written, failed runs
reported as failures, checked files, environments that refuse bad arguments at make."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import clearance_env  # noqa: F401  (registers the ids)
from baselines import compare
from clearance_env.cli import main
from clearance_env.params import SliderCrank

UNWRITABLE = "/proc/clearance-env-test"  # a directory nobody (not even root) can create files in


def cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = int(exc.code)
    out, err = capsys.readouterr()
    return code, out, err


def one_line_status_2(code: int, err: str) -> bool:
    return code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--csv", f"{UNWRITABLE}/x.csv"],
        ["simulate", "--plot", f"{UNWRITABLE}/x.png"],
        ["simulate", "--plot", "x.txt"],
        ["simulate", "--csv", "missing-dir/x.csv"],
        ["simulate", "--plot", "missing-dir/x.png"],
        ["chart", "plot", f"{UNWRITABLE}/x.png"],
        ["chart", "build", "--out", "/proc/x.npz"],
        ["reproduce", "--out", f"{UNWRITABLE}/res"],
        ["reproduce", "--out", "missing-parent/res"],
        ["hparams", "--design", "0.1,1e300,0"],
        ["hparams", "--design", "1e6,0,0"],
        ["hparams", "--clearance", "1e-30"],
        ["hparams", "--clearance", "1"],
        ["simulate", "--clearance", "1"],
        ["simulate", "--omega", "1e6"],
        ["simulate", "--stiffness", "1e30"],
        ["simulate", "--damping-ratio", "1e6"],
        ["simulate", "--friction", "-0.1"],
        ["simulate", "--pin-radius", "1"],
        ["simulate", "--revolutions", "1.5"],
        ["simulate", "--revolutions", "1e9"],
        ["simulate", "--model", "flexible", "--youngs-modulus", "1e20"],
        ["simulate", "--model", "rigid", "--youngs-modulus", "1e9"],
        ["simulate", "--elements-coupler", "8"],
        ["simulate", "--model", "rigid", "--no-clearance"],
        ["simulate", "--model", "flexible", "--elements-crank", "0"],
        ["simulate", "--model", "flexible", "--depth", "-1"],
        ["simulate", "--model", "other"],
        ["hparams", "--omega", "0"],
        ["hparams", "--design", "a,b,c"],
        ["chart", "threshold", "--h3", "0.99999", "--h2", "0", "--json"],
    ],
)
def test_every_subcommand_refuses_bad_values_in_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, argv: list[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    code, out, err = cli(capsys, *argv)
    if argv[:2] == ["chart", "threshold"]:  # h3 in [0, 1) is valid; the search itself may fail: one line too
        assert code == 0 or one_line_status_2(code, err)
        return
    assert one_line_status_2(code, err), err
    assert out == "" and list(tmp_path.iterdir()) == []  # nothing written, nothing half-written


def test_existing_file_or_directory_where_the_other_is_expected(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    afile = tmp_path / "afile"
    afile.write_text("keep me")
    code, _, err = cli(capsys, "reproduce", "--out", str(afile))
    assert one_line_status_2(code, err) and afile.read_text() == "keep me"
    code, _, err = cli(capsys, "chart", "plot", str(tmp_path))
    assert one_line_status_2(code, err)


def test_outputs_are_written_together_or_not_at_all(capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    ok = tmp_path / "ok.csv"
    code, _, err = cli(
        capsys, "simulate", "--revolutions", "2", "--csv", str(ok), "--plot", f"{UNWRITABLE}/x.png"
    )
    assert one_line_status_2(code, err) and not ok.exists()
    png = tmp_path / "f.png"
    code, _, _ = cli(capsys, "simulate", "--revolutions", "2", "--csv", str(ok), "--plot", str(png), "--json")
    assert code == 0 and ok.stat().st_size > 0 and png.read_bytes()[:4] == b"\x89PNG"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.png", "ok.csv"]  # no temporary file left


def test_a_failed_run_is_reported_not_printed_as_a_result(capsys, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    from clearance_env import rigid

    real = rigid.IntegratorOptions
    monkeypatch.setattr(rigid, "IntegratorOptions", lambda: real(max_steps=10))
    code, out, _ = cli(capsys, "simulate", "--json")
    data = json.loads(out)
    assert code == 1 and data["success"] is False and data["status"] == -1 and "budget" in data["message"]
    assert "loss_events_per_rev" not in data and "min_contact_force" not in data
    code, out, _ = cli(capsys, "simulate")
    assert code == 1 and "failed" in out and "loss" not in out


def test_extrapolated_flypasts_are_flagged(capsys) -> None:  # type: ignore[no-untyped-def]
    code, out, _ = cli(capsys, "hparams", "--design", "1,1.5,0.5", "--json")
    data = json.loads(out)
    assert code == 0 and all(fp["extrapolated"] == (fp["h3"] > 0.95) for fp in data["flypasts"])
    assert any(fp["extrapolated"] for fp in data["flypasts"])
    code, out, _ = cli(capsys, "hparams", "--design", "1,1.5,0.5")
    assert "extrapolated" in out
    code, out, _ = cli(capsys, "hparams", "--json")
    assert not any(fp["extrapolated"] for fp in json.loads(out)["flypasts"])


def test_chart_build_does_not_touch_the_shipped_chart_by_default(capsys, tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    from clearance_env.haines import chart_build

    monkeypatch.chdir(tmp_path)
    real = chart_build.build_chart

    def tiny(**kwargs):  # type: ignore[no-untyped-def]
        return real([0.0, 0.5, 0.9], np.arange(-180.0, 180.0, 90.0), workers=1, progress=False)

    monkeypatch.setattr(chart_build, "build_chart", tiny)
    code, out, _ = cli(capsys, "chart", "build", "--quiet")
    assert code == 0 and (tmp_path / "chart.npz").exists() and (tmp_path / "chart.json").exists()
    assert "chart.npz" in out


def test_singular_mechanisms_are_refused() -> None:
    with pytest.raises(ValueError, match="singular"):
        SliderCrank(offset=0.1009)
    SliderCrank(offset=0.0987)  # just inside the documented limit (|s| + l2 <= 0.985 l3)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"revolutions": 1e9}, "revolutions"),
        ({"revolutions": 1.5}, "revolutions"),
        ({"simulation_options": {"bogus": 1}, "fidelity": "rigid"}, "bogus"),
        ({"simulation_options": {"options": 3}, "fidelity": "rigid"}, "IntegratorOptions"),
        ({"simulation_options": "x", "fidelity": "rigid"}, "simulation_options"),
        ({"bounds": "x"}, "bounds"),
        ({"fidelity": "exact"}, "fidelity"),
        ({"margin_weight": -1.0}, "margin_weight"),
    ],
)
def test_env_refuses_bad_arguments_at_make(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        gym.make("SliderCrankClearance-v1", **kwargs)


def test_env_refuses_complex_actions() -> None:
    env = gym.make("SliderCrankClearance-v1", fidelity="chart")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="real"):
        env.unwrapped.step(np.array([1j, 0, 0]))


def test_env_fails_at_make_when_the_chart_is_broken(monkeypatch, tmp_path) -> None:  # type: ignore[no-untyped-def]
    from clearance_env.haines import chart_data, surface

    broken = tmp_path / "chart.npz"
    broken.write_bytes(b"not a chart")
    monkeypatch.setattr(chart_data, "shipped_chart_path", lambda: broken)
    chart_data.shipped_chart.cache_clear()
    surface.shipped_surface.cache_clear()
    try:
        with pytest.raises(ValueError, match=r"chart\.npz"):
            gym.make("SliderCrankClearance-v1", fidelity="rigid")
    finally:
        chart_data.shipped_chart.cache_clear()
        surface.shipped_surface.cache_clear()


def test_compare_refuses_bad_arguments_before_any_work(capsys, tmp_path) -> None:  # type: ignore[no-untyped-def]
    for argv in (["--seed=-1"], ["--out", f"{UNWRITABLE}/x"], ["--budget", "huge"], ["--out", __file__]):
        with pytest.raises(SystemExit) as exc:
            compare.main(argv)
        err = capsys.readouterr().err
        assert exc.value.code == 2 and len(err.strip().splitlines()) == 1, err
