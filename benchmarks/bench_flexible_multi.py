"""Flexible run with clearance at A and B of the seed's slider-crank (50 um each, k = 1e8 N/m, 100 rad/s, steel
links, original design), 4 revolutions, against the single-joint flexible run at A (the ratio column: two joints /
one joint, bounded by 4; about 2.5 times the accepted steps, each step's matrix eliminated block by block: crank,
coupler, slider; docs/models/flexible.md#several-joints)."""

from __future__ import annotations

import dataclasses

from clearance_env import preset
from clearance_env.flexible import simulate_flexible
from clearance_env.flexible_multi import simulate_flexible_multi

from .harness import Case


def cases() -> list[Case]:
    sc = preset("paper")
    a = sc.joint
    b = dataclasses.replace(a, name="B")
    return [
        Case(
            "flexible, clearance at A and B, 4 revolutions at 100 rad/s (ratio: / one joint at A)",
            lambda: simulate_flexible_multi(sc, (a, b), revolutions=4.0),
            repeat=3,
            unit="s",
            per="run",
            reference=lambda: simulate_flexible(sc, revolutions=4.0),
            ratio_floor=4.0,
        ),
    ]
