"""Argument validation shared by the parameter and settings dataclasses: one wording for every error.

Each function returns the value as a float or raises ``ValueError`` naming it (``label``, e.g.
``"SliderCrank.crank_length"`` or ``"h1"``), the value given and the allowed range.
"""

from __future__ import annotations

import math
from typing import NamedTuple

__all__ = ["Interval", "require_finite", "require_integer", "require_nonnegative", "require_positive"]


def _number(v: float) -> str:
    """``1e6`` rather than ``1e+06``: numbers as the docs write them."""
    if v == 0.0 or 0.1 <= abs(v) < 1e3:
        return f"{v:g}"
    mantissa, exponent = f"{v:.12e}".split("e")
    return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"


class Interval(NamedTuple):
    """An allowed range of a parameter: the one statement of it that validation, help texts and docs use.

    ``str(interval)`` is the range as written everywhere, e.g. ``[1e6, 1e17]`` or ``(0, 1]``.
    """

    low: float
    high: float
    low_open: bool = False
    high_open: bool = False

    def __str__(self) -> str:
        left = "(" if self.low_open else "["
        right = ")" if self.high_open else "]"
        return f"{left}{_number(self.low)}, {_number(self.high)}{right}"

    def contains(self, value: float) -> bool:
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return bool(above and below)


def require_finite(label: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{label} = {value!r} is not a number; it must be a finite float") from None
    if not math.isfinite(v):
        raise ValueError(f"{label} = {value!r} is not finite; allowed range is a finite real number")
    return v


def require_positive(label: str, value: float) -> float:
    v = require_finite(label, value)
    if v <= 0.0:
        raise ValueError(f"{label} = {value!r} must be > 0 (allowed range: (0, inf))")
    return v


def require_nonnegative(label: str, value: float) -> float:
    v = require_finite(label, value)
    if v < 0.0:
        raise ValueError(f"{label} = {value!r} must be >= 0 (allowed range: [0, inf))")
    return v


def require_integer(label: str, value: object, low: int, high: int) -> int:
    """``value`` as an int when it is one (not a bool) in ``[low, high]``, else ``ValueError`` naming it."""
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ValueError(f"{label} = {value!r} must be an integer in [{low}, {high}]")
    return value
