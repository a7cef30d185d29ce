r"""The Illinois rule (modified regula falsi) shared by every root and event locator in the package.

A bracket ``[lo, hi]`` holds a sign change of ``g``. One iteration takes the regula falsi point

    x = (lo g(hi) - hi g(lo)) / (g(hi) - g(lo))        (the midpoint when x is not strictly inside)

and replaces the bracket end on ``x``'s side of the root by ``x``. When the same end is replaced twice in a row the
value kept at the OTHER end is halved (Illinois), which restores superlinear convergence where plain regula falsi
would stall with one end fixed. Iterate until ``hi - lo <= xtol`` or ``ILLINOIS_MAX_ITER`` iterations.

Both functions use arithmetic and comparisons only, so the same code runs on floats inside the numba kernels of
the simulators (event location on dense output) and on NumPy arrays (the vectorized flypast search of
:mod:`clearance_env.haines.hparams`), exactly as :func:`clearance_env.nominal.coupler_terms` serves both.
``side`` is the memory of the rule: 0.0 at the start, +1.0 after ``hi`` was replaced, -1.0 after ``lo`` was.

Event location. The event-locating integrators (rigid and flexible clearance simulators, compliant flypast) find
the zero of a switching function ``g(x)`` on their step's dense output, ``x`` in ``[0, 1]`` the fraction of the
step, from a bracket ``[lo, hi]`` whose ``hi`` end is on the NEW side of the switch (the next mode's). They share
:func:`event_bracket` / :func:`event_bracket_open` / :func:`event_bracket_point` / :func:`event_bracket_update`,
an Illinois iteration in reverse communication (the caller evaluates ``g`` on its own dense output; no jitted
callable is passed)::

    br = event_bracket(lo, g_lo, hi, g_hi)
    while event_bracket_open(br, EVENT_XTOL):
        x = event_bracket_point(br)
        g = ...  # g(x) on the dense output
        br = event_bracket_update(br, x, g, on_new_side(g))
    x_event = br.hi   # on the new side: the state there has switched

``EVENT_XTOL`` bounds the bracket (fraction of the step), ``ILLINOIS_MAX_ITER`` the iterations.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from numba import njit

__all__ = [
    "EVENT_XTOL",
    "ILLINOIS_MAX_ITER",
    "EventBracket",
    "event_bracket",
    "event_bracket_open",
    "event_bracket_point",
    "event_bracket_update",
    "illinois_point",
    "illinois_update",
]

ILLINOIS_MAX_ITER = 80
"""Iteration cap of every Illinois loop (the bracket shrinks superlinearly; 80 is never reached in practice)."""
EVENT_XTOL = 1e-13
"""Bracket width at which an event is located, as a fraction of the integrator step that holds it."""


def illinois_point(lo: Any, g_lo: Any, hi: Any, g_hi: Any) -> Any:
    """Regula falsi point of the bracket ``[lo, hi]`` (``lo < hi``), or its midpoint where that is not inside."""
    den = g_hi - g_lo
    safe = den + (den == 0.0)
    x = (lo * g_hi - hi * g_lo) / safe
    inside = (x > lo) & (x < hi) & (den != 0.0)
    return inside * x + (1.0 - inside) * (0.5 * (lo + hi))


def illinois_update(
    lo: Any, g_lo: Any, hi: Any, g_hi: Any, x: Any, g_x: Any, replaces_hi: Any, side: Any
) -> tuple[Any, Any, Any, Any, Any]:
    """The bracket after evaluating ``g(x) = g_x`` (``replaces_hi``: x lies on hi's side of the root).

    Returns ``(lo, g_lo, hi, g_hi, side)``.
    """
    m = replaces_hi * 1.0
    n = 1.0 - m
    half_lo = m * (side == 1.0)
    half_hi = n * (side == -1.0)
    new_lo = n * x + m * lo
    new_g_lo = (n * g_x + m * g_lo) * (1.0 - 0.5 * half_lo)
    new_hi = m * x + n * hi
    new_g_hi = (m * g_x + n * g_hi) * (1.0 - 0.5 * half_hi)
    return new_lo, new_g_lo, new_hi, new_g_hi, 2.0 * m - 1.0


illinois_point_jit = njit(cache=True, inline="always")(illinois_point)
illinois_update_jit = njit(cache=True, inline="always")(illinois_update)


class EventBracket(NamedTuple):
    """A bracket of a switching-function zero during event location (module docstring)."""

    lo: float
    """Old-side end (fraction of the step)."""
    g_lo: float
    hi: float
    """New-side end: the located event once the bracket is closed."""
    g_hi: float
    side: float
    """Illinois memory (see :func:`illinois_update`)."""
    iterations: int


@njit(cache=True, inline="always")
def event_bracket(lo: float, g_lo: float, hi: float, g_hi: float) -> EventBracket:
    """The bracket ``[lo, hi]`` with ``g(lo) = g_lo`` on the old side and ``g(hi) = g_hi`` on the new side."""
    return EventBracket(lo, g_lo, hi, g_hi, 0.0, 0)


@njit(cache=True, inline="always")
def event_bracket_open(br: EventBracket, xtol: float) -> bool:
    """True while the bracket is wider than ``xtol`` and fewer than ``ILLINOIS_MAX_ITER`` iterations were made."""
    return br.iterations < ILLINOIS_MAX_ITER and br.hi - br.lo > xtol


@njit(cache=True, inline="always")
def event_bracket_point(br: EventBracket) -> float:
    """The next point at which the caller evaluates the switching function."""
    return illinois_point_jit(br.lo, br.g_lo, br.hi, br.g_hi)


@njit(cache=True, inline="always")
def event_bracket_update(br: EventBracket, x: float, g_x: float, on_new_side: bool) -> EventBracket:
    """The bracket after ``g(x) = g_x``; ``on_new_side``: x is past the switch (it replaces ``hi``)."""
    lo, g_lo, hi, g_hi, side = illinois_update_jit(
        br.lo, br.g_lo, br.hi, br.g_hi, x, g_x, on_new_side, br.side
    )
    return EventBracket(lo, g_lo, hi, g_hi, side, br.iterations + 1)
