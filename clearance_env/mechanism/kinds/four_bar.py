"""The ``"four-bar"`` type: :class:`clearance_env.params.FourBar` (its lengths and masses are required). It
cannot assemble where ``|A - O4|`` leaves ``[|l3 - l4|, l3 + l4]``, which happens exactly when the four-bar is
not a Grashof crank-rocker or double crank."""

from __future__ import annotations

from typing import Any

import numpy as np

from ...params import FourBar
from . import MechanismKey, MechanismType, register
from .slider_crank import COMMON_KEYS

REQUIRED = (
    "crank_length",
    "coupler_length",
    "rocker_length",
    "ground_length",
    "crank_mass",
    "coupler_mass",
    "rocker_mass",
)


def _assembly(values: dict[str, Any], th: np.ndarray) -> tuple[np.ndarray, str] | None:
    lengths = [values[k] for k in ("crank_length", "coupler_length", "rocker_length", "ground_length")]
    if not all(np.isfinite(v) and v > 0.0 for v in lengths):
        return None
    l2, l3, l4, l1 = lengths
    d = np.sqrt(l2 * l2 + l1 * l1 - 2.0 * l2 * l1 * np.cos(th))
    ok = (d >= abs(l3 - l4)) & (d <= l3 + l4)
    ordered = sorted((l1, l2, l3, l4))
    sl, pq = ordered[0] + ordered[3], ordered[1] + ordered[2]
    grashof = "Grashof" if sl <= pq else "not Grashof"
    why = (
        f"|A - O4| leaves [|l3 - l4|, l3 + l4] = [{abs(l3 - l4):.6g}, {l3 + l4:.6g}] m there; the four-bar "
        f"is not a crank-rocker driven by its crank ({grashof}: shortest + longest = {sl:.6g} m, the other "
        f"two = {pq:.6g} m)"
    )
    return ok, why


FOUR_BAR = register(
    MechanismType(
        name="four-bar",
        params_class=FourBar,
        keys={
            **COMMON_KEYS,
            "rocker_length": MechanismKey("rocker length l4, O4 to B [m], > 0"),
            "ground_length": MechanismKey("ground length l1 [m], > 0: O2 at the origin, O4 at (l1, 0)"),
            "crank_mass": MechanismKey("crank mass m2 [kg], > 0"),
            "coupler_mass": MechanismKey("coupler mass m3 [kg], > 0"),
            "rocker_mass": MechanismKey("rocker mass m4 [kg], > 0"),
            "crank_inertia": MechanismKey(
                "centroidal inertia of the crank [kg m^2], > 0 (default m2 l2^2 / 12)"
            ),
            "coupler_inertia": MechanismKey(
                "centroidal inertia of the coupler [kg m^2], > 0 (default m3 l3^2 / 12)"
            ),
            "rocker_inertia": MechanismKey(
                "centroidal inertia of the rocker [kg m^2], > 0 (default m4 l4^2 / 12)"
            ),
            "crank_com": MechanismKey(
                "centre of mass of the crank [x, y] in its frame (O2, x to A) [m] (default mid-link)", "point"
            ),
            "coupler_com": MechanismKey(
                "centre of mass of the coupler [x, y] in its frame (A, x to B) [m] (default mid-link)",
                "point",
            ),
            "rocker_com": MechanismKey(
                "centre of mass of the rocker [x, y] in its frame (O4, x to B) [m] (default mid-link)",
                "point",
            ),
            "branch": MechanismKey(
                '"open" (B above the line O2-O4, the default) or "crossed" (below)', ("open", "crossed")
            ),
        },
        bodies=("crank", "coupler", "rocker"),
        revolute_joints=("O2", "A", "B", "O4"),
        assembly=_assembly,
        default=FourBar,
        required=REQUIRED,
        order=1,
    )
)
