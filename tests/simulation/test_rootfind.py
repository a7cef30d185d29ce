"""The shared event locator (reverse-communication Illinois bracket of clearance_env.simulation.rootfind)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from clearance_env.simulation.rootfind import (
    EVENT_XTOL,
    ILLINOIS_MAX_ITER,
    event_bracket,
    event_bracket_open,
    event_bracket_point,
    event_bracket_update,
    illinois_point,
    illinois_update,
)


@njit(cache=True)
def _locate(a: float, b: float, lo: float, hi: float, xtol: float) -> tuple[float, float, int]:
    """Zero of g(x) = cos(a x) - b on [lo, hi] (g(lo) > 0 >= g(hi)) with the shared event bracket."""
    br = event_bracket(lo, math.cos(a * lo) - b, hi, math.cos(a * hi) - b)
    while event_bracket_open(br, xtol):
        x = event_bracket_point(br)
        g = math.cos(a * x) - b
        br = event_bracket_update(br, x, g, g <= 0.0)
    return br.lo, br.hi, br.iterations


def _reference(a: float, b: float, lo: float, hi: float, xtol: float) -> tuple[float, float, int]:
    """The loop the integrators had before the helper, in plain Python."""
    g_lo, g_hi = math.cos(a * lo) - b, math.cos(a * hi) - b
    side, n = 0.0, 0
    for _ in range(ILLINOIS_MAX_ITER):
        if hi - lo <= xtol:
            break
        x = illinois_point(lo, g_lo, hi, g_hi)
        g = math.cos(a * x) - b
        lo, g_lo, hi, g_hi, side = illinois_update(lo, g_lo, hi, g_hi, x, g, g <= 0.0, side)
        n += 1
    return lo, hi, n


def test_the_event_is_located_on_the_new_side_to_the_tolerance() -> None:
    for a, b in [(3.0, 0.5), (1.0, 0.999), (7.0, -0.3)]:
        root = math.acos(b) / a
        lo, hi, n = _locate(a, b, 0.0, 1.0, EVENT_XTOL)
        assert 0 < n < ILLINOIS_MAX_ITER and hi - lo <= EVENT_XTOL
        assert math.cos(a * hi) - b <= 0.0 < math.cos(a * lo) - b  # hi is past the switch
        assert abs(hi - root) <= 2 * EVENT_XTOL


def test_the_helper_is_the_former_loop_bit_for_bit() -> None:
    rng = np.random.default_rng(5)
    for a, b in zip(rng.uniform(1.2, 8.0, 20), rng.uniform(-0.9, 0.9, 20), strict=True):
        hi = min(1.0, math.pi / a)
        assert _locate(a, b, 0.0, hi, 1e-14) == _reference(a, b, 0.0, hi, 1e-14)


def test_the_iteration_cap_holds() -> None:
    lo, hi, n = _locate(3.0, 0.5, 0.0, 1.0, 0.0)  # xtol 0: only the cap stops it
    assert n == ILLINOIS_MAX_ITER and lo < math.acos(0.5) / 3.0 <= hi
