"""Rigid run with clearance at A and B of the seed's slider-crank (50 um each, k = 1e8 N/m, 100 rad/s), 4 revolutions,
against the one-joint run at B on the general kernel (the ratio column: two joints / one joint, bounded by 3)."""

from __future__ import annotations

import dataclasses

from clearance_env import preset
from clearance_env.rigid import simulate_rigid
from clearance_env.rigid_multi import simulate_rigid_multi

from .harness import Case


def cases() -> list[Case]:
    sc = preset("paper")
    a = sc.joint
    b = dataclasses.replace(a, name="B")
    return [
        Case(
            "rigid, clearance at A and B, 4 revolutions at 100 rad/s (ratio: / one joint at B)",
            lambda: simulate_rigid_multi(sc, (a, b), revolutions=4.0),
            repeat=3,
            unit="s",
            per="run",
            reference=lambda: simulate_rigid(dataclasses.replace(sc, joint=b), revolutions=4.0),
            ratio_floor=3.0,
        ),
    ]
