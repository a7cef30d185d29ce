"""Haines' chart data: the shipped chart, building, saving, and loading with its content checks."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

import clearance_env
from clearance_env.haines.chart_build import build_chart
from clearance_env.haines.chart_data import CHART_FORMAT, ChartData, load_chart, shipped_chart_path
from clearance_env.haines.flypast import ThresholdSettings, h1_threshold
from clearance_env.haines.surface import SurfaceSettings, threshold_surface


@pytest.fixture(scope="module")
def chart() -> ChartData:
    return load_chart()


def test_shipped_chart_records_grid_and_settings(chart: ChartData) -> None:
    meta = chart.metadata
    assert isinstance(meta["package_version"], str) and meta["format"] == CHART_FORMAT
    assert meta["solver"]["threshold"] == ThresholdSettings().as_dict()
    assert meta["grid"]["points"] == chart.h3.size * chart.h2.size and not meta["failures"]
    # at least h3 in {0, 0.05, ..., 0.95} and h2 every 10 deg
    for e in np.arange(0.0, 0.951, 0.05):
        assert np.isclose(chart.h3, e).any()
    for h in np.arange(-180.0, 180.0, 10.0):
        assert np.isclose(chart.h2, h).any()
    assert json.loads(shipped_chart_path().with_suffix(".json").read_text()) == meta
    assert np.all(np.isfinite(chart.h1_threshold))


def test_shipped_chart_reproduces_h1_star_at_zero_eccentricity(chart: ChartData) -> None:
    row = chart.h1_threshold[0]
    assert np.ptp(row) < 1e-9
    assert row[0] == pytest.approx(0.3187, abs=5e-5)


def test_shipped_chart_matches_the_current_solver(chart: ChartData) -> None:
    for k, j in [(0, 5), (20, 47), (chart.h3.size - 1, 48), (30, 0)]:
        th = h1_threshold(float(chart.h3[k]), float(chart.h2[j]), all_roots=True)
        assert th.h1_threshold == pytest.approx(chart.h1_threshold[k, j], abs=1e-8)
        assert np.allclose(th.roots, chart.roots[k, j, : len(th.roots)], atol=1e-8)


def test_multi_root_points_are_recorded(chart: ChartData) -> None:
    k, j = int(np.argmin(abs(chart.h3 - 0.95))), int(np.argmin(abs(chart.h2 - 60.0)))
    assert chart.n_roots[k, j] == 3
    assert chart.roots[k, j, :3] == pytest.approx((0.941426, 1.639758, 2.013805), abs=2e-6)
    assert chart.h1_threshold[k, j] == chart.roots[k, j, 2]


def test_build_small_chart_and_round_trip(tmp_path) -> None:  # type: ignore[no-untyped-def]
    data = build_chart([0.0, 0.5, 0.9], np.arange(-180.0, 180.0, 90.0), workers=2, progress=False)
    assert data.metadata["package_version"] == clearance_env.__version__
    assert data.metadata["build"]["workers"] == 2
    path = data.save(tmp_path / "c.npz")
    back = ChartData.load(path)
    assert np.array_equal(back.h1_threshold, data.h1_threshold)
    assert {k: v for k, v in back.metadata.items() if k != "sha256"} == data.metadata
    assert len(back.metadata["sha256"]) == 64
    assert json.loads((tmp_path / "c.json").read_text()) == back.metadata
    assert back.h1_threshold[0] == pytest.approx(np.full(4, 0.3187), abs=5e-5)
    s = threshold_surface(back)
    assert s.f_nodes.shape == (SurfaceSettings().h1_max * 100 - 19, 16)


@pytest.fixture
def chart_file(tmp_path, chart: ChartData):  # type: ignore[no-untyped-def]
    return chart.save(tmp_path / "chart.npz")


def _rewrite(path, **changes):  # type: ignore[no-untyped-def]
    with np.load(path) as z:
        items = {k: z[k] for k in z.files}
    items.update(changes)
    for k in [k for k, v in changes.items() if v is None]:
        del items[k]
    with open(path, "wb") as fh:
        np.savez(fh, **items)


@pytest.mark.parametrize(
    ("damage", "match"),
    [
        ("truncated", "unreadable or corrupt"),
        ("empty", "not a chart file"),
        ("random bytes", "not a chart file"),
        ("flipped byte", "unreadable or corrupt|checksum"),
        ("key removed", "missing entries"),
        ("thresholds negated", "checksum"),
        ("old format", "format"),
    ],
)
def test_a_damaged_chart_file_is_refused_with_its_name(chart_file, damage: str, match: str) -> None:  # type: ignore[no-untyped-def]
    raw = chart_file.read_bytes()
    if damage == "truncated":
        chart_file.write_bytes(raw[: len(raw) // 2])
    elif damage == "empty":
        chart_file.write_bytes(b"")
    elif damage == "random bytes":
        chart_file.write_bytes(np.random.default_rng(0).bytes(5000))
    elif damage == "flipped byte":
        b = bytearray(raw)
        b[len(b) // 2] ^= 0xFF
        chart_file.write_bytes(bytes(b))
    elif damage == "key removed":
        _rewrite(chart_file, roots=None)
    elif damage == "thresholds negated":
        with np.load(chart_file) as z:
            thr = -z["h1_threshold"]
        _rewrite(chart_file, h1_threshold=thr)
    elif damage == "old format":
        with np.load(chart_file) as z:
            meta = json.loads(str(z["metadata"]))
        meta["format"] = 1
        _rewrite(chart_file, metadata=np.array(json.dumps(meta)))
    with pytest.raises(ValueError, match=match) as err:
        load_chart(chart_file)
    assert str(chart_file) in str(err.value)


def test_consistent_but_implausible_values_are_refused(tmp_path, chart: ChartData) -> None:  # type: ignore[no-untyped-def]
    bad = ChartData(chart.h3, chart.h2, -chart.h1_threshold, chart.roots, chart.n_runs, chart.metadata)
    path = bad.save(tmp_path / "neg.npz")  # a valid file with a matching checksum
    with pytest.raises(ValueError, match="positive"):
        load_chart(path)
    shifted = ChartData(
        chart.h3, chart.h2, chart.h1_threshold + 0.1, chart.roots, chart.n_runs, chart.metadata
    )
    with pytest.raises(ValueError, match=r"0\.3187"):
        load_chart(shifted.save(tmp_path / "shifted.npz"))


def test_a_missing_chart_names_the_path_and_the_build_command(tmp_path) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(FileNotFoundError, match="chart build"):
        load_chart(tmp_path / "nothing.npz")


def test_saving_is_atomic(tmp_path, chart: ChartData, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """A failure while writing leaves neither a half-written chart nor its metadata file."""

    def broken(*args, **kwargs):  # type: ignore[no-untyped-def]
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", broken)
    with pytest.raises(OSError, match="disk full"):
        chart.save(tmp_path / "c.npz")
    assert list(tmp_path.iterdir()) == []
    assert zipfile.is_zipfile(shipped_chart_path())
