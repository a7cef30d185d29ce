"""The ``"slider-crank"`` type: :class:`clearance_env.params.SliderCrank` (the default of a mechanism file; its
keys fall back to the preset's). It cannot assemble where ``|s - l2 sin(theta)| >= l3``."""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import numpy as np

from ...params import SliderCrank
from . import MechanismKey, MechanismType, register

COMMON_KEYS = {
    "crank_length": MechanismKey("crank length l2, O2 to A [m], > 0"),
    "coupler_length": MechanismKey("coupler length l3, A to B [m], > 0"),
}
"""Keys shared by the slider-crank and the four-bar."""


def _assembly(values: dict[str, Any], th: np.ndarray) -> tuple[np.ndarray, str] | None:
    l2, l3, s = values["crank_length"], values["coupler_length"], values["offset"]
    if not all(np.isfinite(v) for v in (l2, l3, s)) or l2 <= 0.0 or l3 <= 0.0:
        return None
    return np.abs(s - l2 * np.sin(th)) < l3, "|offset - crank_length sin(theta)| >= coupler_length there"


def _defaults(base: Any) -> dict[str, Any]:
    kw = {f.name: getattr(base, f.name) for f in fields(SliderCrank)} if isinstance(base, SliderCrank) else {}
    kw["crank_inertia"] = kw["coupler_inertia"] = None  # recomputed from new lengths/masses unless given
    return kw


SLIDER_CRANK = register(
    MechanismType(
        name="slider-crank",
        params_class=SliderCrank,
        keys={
            **COMMON_KEYS,
            "offset": MechanismKey("slider offset s [m] (the slider runs on y = s), |s| + l2 <= 0.985 l3"),
            "crank_mass": MechanismKey("crank mass m2 [kg], > 0"),
            "coupler_mass": MechanismKey("coupler mass m3 [kg], > 0"),
            "slider_mass": MechanismKey("slider mass m4 [kg], > 0 (a point mass at B)"),
            "crank_inertia": MechanismKey(
                "centroidal inertia of the crank [kg m^2], > 0 (default m2 l2^2 / 12)"
            ),
            "coupler_inertia": MechanismKey(
                "centroidal inertia of the coupler [kg m^2], > 0 (default m3 l3^2 / 12)"
            ),
        },
        bodies=("crank", "coupler", "slider"),
        revolute_joints=("O2", "A", "B"),
        assembly=_assembly,
        default=SliderCrank,
        defaults=_defaults,
        order=0,
    )
)
