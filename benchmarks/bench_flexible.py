"""Flexible model, 4 revolutions at 100 rad/s: the full FE model (floor 0.6 s, target 0.1 s), each fast route
(accuracy against the full model, and the cost of one step piece by piece: ``python -m benchmarks.flexible_routes``),
and a warm-started speed sweep."""

from __future__ import annotations

import numpy as np

from clearance_env.flexible import FlexibleLinks, FlexibleOptions, simulate_flexible, simulate_flexible_sweep
from clearance_env.params import preset

from .harness import Case

SWEEP_OMEGAS = np.arange(95.0, 100.5, 1.0)


def cases() -> list[Case]:
    orig = preset("paper")
    kept = orig.with_design(0.1605, -0.1177, -0.0542)
    out = [
        Case(
            "flexible clearance sim, 4 rev @100 rad/s, original",
            lambda: simulate_flexible(orig),
            floor=0.6,
            repeat=7,
            unit="s",
        ),
        Case(
            "flexible clearance sim, 4 rev @100 rad/s, margin-1.4",
            lambda: simulate_flexible(kept),
            floor=0.6,
            repeat=7,
            unit="s",
        ),
    ]
    routes = {
        "modal 3": (FlexibleLinks(modes=3), FlexibleOptions()),
        "modal 2": (FlexibleLinks(modes=2), FlexibleOptions()),
        "modal 3, rtol 1e-4": (FlexibleLinks(modes=3), FlexibleOptions(rtol=1e-4)),
        "full, rtol 1e-4": (FlexibleLinks(), FlexibleOptions(rtol=1e-4)),
    }
    for name, (links, opts) in routes.items():
        out.append(
            Case(
                f"flexible route {name}, 4 rev @100 rad/s, original",
                lambda links=links, opts=opts: simulate_flexible(orig, links=links, options=opts),
                floor=None,
                repeat=5,
                unit="s",
            )
        )
    n = SWEEP_OMEGAS.size
    out += [
        Case(
            f"flexible sweep, modal 3, {n} speeds warm (0.5 + 3 rev each)",
            lambda: simulate_flexible_sweep(orig, SWEEP_OMEGAS, links=FlexibleLinks(modes=3)),
            floor=None,
            repeat=3,
            unit="s",
        ),
        Case(
            f"flexible sweep, modal 3, {n} speeds cold (1 + 3 rev each)",
            lambda: [
                simulate_flexible(orig.with_omega(w), links=FlexibleLinks(modes=3)) for w in SWEEP_OMEGAS
            ],
            floor=None,
            repeat=3,
            unit="s",
        ),
        Case(
            "flexible, ideal joint (--no-clearance), 4 rev @100 rad/s",
            lambda: simulate_flexible(orig, links=FlexibleLinks(clearance=False)),
            floor=None,
            repeat=5,
            unit="s",
        ),
        Case(
            "flexible, ideal joint, no geometric stiffening, 4 rev",
            lambda: simulate_flexible(orig, links=FlexibleLinks(clearance=False, geometric_stiffening=False)),
            floor=None,
            repeat=5,
            unit="s",
        ),
    ]
    return out
