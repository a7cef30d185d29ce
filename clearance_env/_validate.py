"""Argument validation shared by the parameter and settings dataclasses: one wording for every error.

Each function returns the value as a float or raises ``ValueError`` naming it (``label``, e.g.
``"SliderCrank.crank_length"`` or ``"h1"``), the value given and the allowed range.
"""

from __future__ import annotations

import math

__all__ = ["require_finite", "require_nonnegative", "require_positive"]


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
