"""Haines' chart: shipped data, the bilinear threshold surface, conservativeness, margins."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import clearance_env
from clearance_env.haines.chart import (
    ChartData,
    SurfaceSettings,
    build_chart,
    conservativeness_check,
    load_chart,
    shipped_chart_path,
    shipped_surface,
    threshold_surface,
)
from clearance_env.haines.flypast import ThresholdSettings, h1_threshold

RNG = np.random.default_rng(7)


@pytest.fixture(scope="module")
def chart() -> ChartData:
    return load_chart()


@pytest.fixture(scope="module")
def surface():  # type: ignore[no-untyped-def]
    return shipped_surface()


def test_shipped_chart_records_grid_settings_and_version(chart: ChartData) -> None:
    meta = chart.metadata
    assert meta["package_version"] == clearance_env.__version__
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


def test_exact_at_nodes(surface) -> None:  # type: ignore[no-untyped-def]
    i = RNG.integers(0, surface.h1_nodes.size, 200)
    j = RNG.integers(0, surface.h2_nodes.size, 200)
    got = surface(surface.h1_nodes[i], surface.h2_nodes[j])
    assert np.array_equal(got, surface.f_nodes[i, j])
    # h2 = 180 is the node -180 (periodic)
    assert surface(surface.h1_nodes[100], 180.0) == surface.f_nodes[100, 0]


def test_gradient_against_finite_differences(surface) -> None:  # type: ignore[no-untyped-def]
    h1 = RNG.uniform(0.25, 3.9, 300)
    h2 = RNG.uniform(-180.0, 180.0, 300)
    _, g1, g2 = surface.value_and_gradient(h1, h2)
    d1, d2 = 1e-7, 1e-6
    fd1 = (surface(h1 + d1, h2) - surface(h1 - d1, h2)) / (2 * d1)
    fd2 = (surface(h1, h2 + d2) - surface(h1, h2 - d2)) / (2 * d2)
    # away from element edges, where the bilinear interpolant is smooth
    x = (h1 - surface.h1_nodes[0]) / surface.settings.h1_step
    y = (h2 + 180.0) / surface.h2_step
    inner = (np.abs(x - np.round(x)) > 1e-4) & (np.abs(y - np.round(y)) > 1e-4)
    assert inner.sum() > 250
    assert np.allclose(g1[inner], fd1[inner], rtol=1e-6, atol=1e-6)
    assert np.allclose(g2[inner], fd2[inner], rtol=1e-6, atol=1e-7)
    g1b, g2b = surface.gradient(h1, h2)
    assert np.array_equal(g1b, g1) and np.array_equal(g2b, g2)


def test_periodic_in_h2(surface) -> None:  # type: ignore[no-untyped-def]
    h1 = RNG.uniform(0.25, 3.9, 100)
    h2 = RNG.uniform(-180.0, 180.0, 100)
    assert np.allclose(surface(h1, h2), surface(h1, h2 + 360.0), atol=1e-12)
    assert np.allclose(surface(h1, h2), surface(h1, h2 - 720.0), atol=1e-12)
    # continuous across the seam at +-180 deg
    assert np.allclose(surface(h1, 180.0 - 1e-9), surface(h1, -180.0 + 1e-9), atol=1e-8)


def test_non_decreasing_in_h1_and_negative_below_the_eps0_threshold(surface) -> None:  # type: ignore[no-untyped-def]
    assert np.all(np.diff(surface.f_nodes, axis=0) >= 0.0)
    assert np.all(surface(0.3, surface.h2_nodes) < 0.0)  # h1 < h1*(0): no eccentricity is safe


def test_conservative_on_check_points_between_nodes(surface) -> None:  # type: ignore[no-untyped-def]
    """eps <= f(h1, h2) implies contact kept: at a directly solved h1*(eps, h2), f <= eps."""
    h3 = RNG.uniform(0.0, 0.95, 40)
    h2 = RNG.uniform(-180.0, 180.0, 40)
    # and the points of the chart grid farthest from the nodes, where the island region makes it hardest
    h3 = np.append(h3, [0.9375, 0.9375, 0.6125, 0.8125])
    h2 = np.append(h2, [62.5, 72.5, 167.5, 177.5])
    chk = conservativeness_check(surface, h3, h2)
    assert chk.n_violations == 0, chk.worst
    assert chk.median_slack < 0.05  # conservative, not useless


@pytest.mark.slow
def test_conservative_on_the_midpoint_grid(surface) -> None:  # type: ignore[no-untyped-def]
    """Every point midway between chart nodes in h3 and h2 (2736 direct solves)."""
    e, h = np.meshgrid(np.arange(0.0125, 0.95, 0.025), np.arange(-177.5, 180.0, 5.0), indexing="ij")
    chk = conservativeness_check(surface, e.ravel(), h.ravel(), workers=2)
    assert chk.n_violations == 0, chk.worst


def test_chart_threshold_is_the_inverse_of_f(surface) -> None:  # type: ignore[no-untyped-def]
    h3 = RNG.uniform(0.0, 0.99, 200)
    h2 = RNG.uniform(-180.0, 180.0, 200)
    h1s, d3, d2 = surface.h1_threshold_and_gradient(h3, h2)
    assert np.allclose(surface(h1s, h2), h3, atol=1e-12)
    # gradient by finite differences
    dh = 1e-7
    fd3 = (surface.h1_threshold(np.minimum(h3 + dh, 0.999), h2) - surface.h1_threshold(h3 - dh, h2)) / (
        2 * dh
    )
    fd2 = (surface.h1_threshold(h3, h2 + 1e-6) - surface.h1_threshold(h3, h2 - 1e-6)) / 2e-6
    ok = np.isfinite(fd3) & (h3 > dh) & (np.abs(fd3 - d3) < 1e-3 * (1 + abs(d3)))
    assert ok.mean() > 0.9  # a few points sit on element edges where the gradient jumps
    ok2 = np.abs(fd2 - d2) < 1e-4 * (1 + abs(d2))
    assert ok2.mean() > 0.9


def test_chart_threshold_is_conservative_at_nodes(chart: ChartData, surface) -> None:  # type: ignore[no-untyped-def]
    e, h = np.meshgrid(chart.h3, chart.h2, indexing="ij")
    assert np.all(surface.h1_threshold(e, h) >= chart.running_max - 1e-12)


def test_margins_agree_on_the_prediction(surface) -> None:  # type: ignore[no-untyped-def]
    h1 = RNG.uniform(0.3, 4.0, 500)
    h2 = RNG.uniform(-180.0, 180.0, 500)
    h3 = RNG.uniform(0.0, 0.95, 500)
    m = surface.margin(h1, h2, h3)
    pm = surface.physical_margin(h1, h2, h3)
    assert np.array_equal(m < 0.0, pm < -1e-12) or np.mean((m < 0.0) == (pm < 0.0)) == 1.0
    assert np.array_equal(surface.contact_lost_predicted(h1, h2, h3), m < 0.0)
    # physical margin: h1 = (1 + M) h1*_chart
    t = surface.h1_threshold(h3, h2)
    assert np.allclose(surface.physical_margin(2.0 * t, h2, h3), 1.0)
    # its gradient
    pm, grad = surface.physical_margin_and_gradient(h1, h2, h3)
    fd = (surface.physical_margin(h1 + 1e-7, h2, h3) - surface.physical_margin(h1 - 1e-7, h2, h3)) / 2e-7
    assert np.allclose(grad[:, 0], fd, rtol=1e-6)


def test_constraint_and_its_gradient(surface) -> None:  # type: ignore[no-untyped-def]
    """Y1 = h3 + M - f (seed eq. 33) with gradient [-f_h1, -f_h2, 1] (seed eq. 8)."""
    y1, grad = surface.constraint(1.5, 30.0, 0.7, design_margin=0.4)
    f, g1, g2 = surface.value_and_gradient(1.5, 30.0)
    assert y1 == pytest.approx(0.7 + 0.4 - f)
    assert np.allclose(grad, [-g1, -g2, 1.0])


def test_extension_above_eps_max_is_linear_in_h1(chart: ChartData, surface) -> None:  # type: ignore[no-untyped-def]
    st = SurfaceSettings()
    j_data = 0  # h2 = -180: the last contour is at h1 = 2.378
    g = chart.running_max[:, j_data]
    k_hi = int(np.searchsorted(chart.h3, chart.h3[-1] - st.extension_span + 1e-12))
    slope = (chart.h3[-1] - chart.h3[k_hi]) / (g[-1] - g[k_hi])
    h1 = np.array([3.0, 3.5, 3.9, 6.0, 20.0])
    f = surface(h1, -180.0)
    slopes = np.diff(f) / np.diff(h1)
    assert np.allclose(slopes, slopes[0], rtol=1e-9)  # linear
    # the column's own last-span slope, or the smallest of its neighbouring sub-lines (the node is the
    # minimum over its adjacent cells)
    assert 0.95 * slope < slopes[0] <= slope + 1e-12
    assert f[-1] > 2.0  # margins of 1 and more exist, as extrapolation


def test_running_max_and_jumps_in_a_synthetic_chart() -> None:
    """Non-monotone h1*(eps) and a loss island born between eps nodes, in a made-up chart."""
    h3 = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    h2 = np.arange(-180.0, 180.0, 90.0)
    col = np.array([0.3187, 0.40, 0.36, 0.45, 0.50, 1.2])  # dips at 0.2, jumps between 0.4 and 0.5
    thr = np.repeat(col[:, None], h2.size, axis=1)
    s = threshold_surface(
        ChartData(h3, h2, thr, thr[:, :, None].copy(), np.zeros(thr.shape, dtype=np.int64), {})
    )
    # h1 = 0.39 > h1*(0.2) = 0.36, but eps = 0.1 loses contact there: f follows the running maximum
    assert s(0.39, 0.0) < 0.0877 + 1e-12
    # the jump and the segment next to it are steps: f stays at 0.3 up to the 0.4 contour, at 0.4 up to
    # the 0.5 contour
    assert s(0.48, 45.0) <= 0.3 + 1e-12
    assert s(np.array([0.51, 1.0, 1.19]), 10.0) == pytest.approx(0.4, abs=1e-12)
    assert s(1.25, -100.0) >= 0.5
    assert s.h1_threshold(0.41, 0.0) >= 1.2


def test_build_small_chart_and_round_trip(tmp_path) -> None:  # type: ignore[no-untyped-def]
    data = build_chart([0.0, 0.5, 0.9], np.arange(-180.0, 180.0, 90.0), workers=2, progress=False)
    assert data.metadata["package_version"] == clearance_env.__version__
    assert data.metadata["build"]["workers"] == 2
    path = data.save(tmp_path / "c.npz")
    back = ChartData.load(path)
    assert np.array_equal(back.h1_threshold, data.h1_threshold) and back.metadata == data.metadata
    assert json.loads((tmp_path / "c.json").read_text()) == data.metadata
    assert back.h1_threshold[0] == pytest.approx(np.full(4, 0.3187), abs=5e-5)
    s = threshold_surface(back)
    assert s.f_nodes.shape == (SurfaceSettings().h1_max * 100 - 19, 16)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda s: s(0.0, 0.0), "h1"),
        (lambda s: s(math.nan, 0.0), "h1"),
        (lambda s: s(1.0, math.inf), "h2"),
        (lambda s: s.margin(1.0, 0.0, 1.0), "h3"),
        (lambda s: s.h1_threshold(-0.1, 0.0), "h3"),
        (lambda s: s.physical_margin(1.0, 0.0, math.nan), "h3"),
    ],
)
def test_bad_inputs_raise(surface, call, match: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match=match):
        call(surface)


def test_bad_surface_settings_raise() -> None:
    with pytest.raises(ValueError, match="h1_step"):
        SurfaceSettings(h1_step=0.0)
    with pytest.raises(ValueError, match="h2_refine"):
        SurfaceSettings(h2_refine=0)
