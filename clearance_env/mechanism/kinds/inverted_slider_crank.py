r"""The ``"inverted-slider-crank"`` type: a crank O2-A whose pin carries a block sliding on a rod pivoted at
O4 = (ground_length, 0) (the quick-return / oscillating-cylinder mechanism).

The mechanism is :func:`clearance_env.mechanism.factories.inverted_slider_crank` (bodies ``crank``, ``block``,
``rod``; revolute joints ``O2``, ``A``, ``O4`` and the slider ``slide``); this module gives it a frozen parameter
class and registers it, and nothing else in the package names it.

Assembly: the block is at distance ``d(theta) = |A - O4| = sqrt(l2^2 + l1^2 - 2 l1 l2 cos(theta))`` from the
pivot along the rod, so it stays on the rod where ``0 < d(theta) <= rod_length``; the crank turns fully when
``crank_length < ground_length`` (then ``d >= l1 - l2 > 0``), which the class requires.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..._validate import require_positive
from ..factories import inverted_slider_crank
from . import MechanismKey, MechanismType, register

__all__ = ["INVERTED_SLIDER_CRANK", "InvertedSliderCrank"]


@dataclass(frozen=True)
class InvertedSliderCrank:
    """Parameters of the inverted slider-crank (SI units; defaults those of the factory)."""

    crank_length: float = 0.051
    """l2, O2 to A [m], > 0 and < ground_length."""
    ground_length: float = 0.140
    """l1, O2 to O4 [m], > 0."""
    rod_length: float = 0.250
    """Length of the rod from O4 [m], >= ground_length + crank_length (the block stays on it)."""
    crank_mass: float = 0.114
    """[kg], > 0 (centroidal inertia m l2^2 / 12, centre mid-link)."""
    block_mass: float = 0.120
    """[kg], > 0 (centre at A)."""
    rod_mass: float = 0.300
    """[kg], > 0 (centroidal inertia m l^2 / 12, centre mid-rod)."""
    block_inertia: float = 2.0e-5
    """Centroidal inertia of the block [kg m^2], > 0."""

    def __post_init__(self) -> None:
        for name in ("crank_length", "ground_length", "rod_length", "crank_mass", "block_mass", "rod_mass"):
            require_positive(f"InvertedSliderCrank.{name}", getattr(self, name))
        require_positive("InvertedSliderCrank.block_inertia", self.block_inertia)
        if not self.crank_length < self.ground_length:
            raise ValueError(
                f"InvertedSliderCrank.crank_length = {self.crank_length!r} must be < ground_length = "
                f"{self.ground_length!r} (else the rod's pivot O4 lies inside the crank circle)"
            )
        reach = self.crank_length + self.ground_length
        if not self.rod_length >= reach:
            raise ValueError(
                f"InvertedSliderCrank.rod_length = {self.rod_length!r} must be >= crank_length + ground_length "
                f"= {reach:.6g} m (the block leaves the rod at theta = 180 deg)"
            )


def _assembly(values: dict[str, Any], th: np.ndarray) -> tuple[np.ndarray, str] | None:
    lengths = [values[k] for k in ("crank_length", "ground_length", "rod_length")]
    if not all(math.isfinite(v) and v > 0.0 for v in lengths):
        return None
    l2, l1, lr = lengths
    d = np.sqrt(l2 * l2 + l1 * l1 - 2.0 * l2 * l1 * np.cos(th))
    ok = (d > 0.0) & (d <= lr)
    return ok, f"|A - O4| leaves (0, rod_length] = (0, {lr:.6g}] m there"


def _mechanism(p: InvertedSliderCrank) -> Any:
    return inverted_slider_crank(
        crank_length=p.crank_length,
        ground_length=p.ground_length,
        rod_length=p.rod_length,
        crank_mass=p.crank_mass,
        block_mass=p.block_mass,
        rod_mass=p.rod_mass,
        block_inertia=p.block_inertia,
    )


INVERTED_SLIDER_CRANK = register(
    MechanismType(
        name="inverted-slider-crank",
        params_class=InvertedSliderCrank,
        keys={
            "crank_length": MechanismKey("crank length l2, O2 to A [m], > 0"),
            "ground_length": MechanismKey("ground length l1 [m], > 0: O2 at the origin, O4 at (l1, 0)"),
            "rod_length": MechanismKey("rod length from O4 [m], >= l1 + l2 (the block slides on it)"),
            "crank_mass": MechanismKey("crank mass m2 [kg], > 0"),
            "block_mass": MechanismKey("block mass [kg], > 0 (centre at A)"),
            "rod_mass": MechanismKey("rod mass [kg], > 0"),
            "block_inertia": MechanismKey("centroidal inertia of the block [kg m^2], > 0 (default 2e-5)"),
        },
        bodies=("crank", "block", "rod"),
        revolute_joints=("O2", "A", "O4"),
        assembly=_assembly,
        default=InvertedSliderCrank,
        build=_mechanism,
        design_body="block",
        order=2,
    )
)
