"""Cost of the current default tolerances against the previous ones, at a few envelope points.

The previous defaults (errors measured against the clearance e) are the options' ``error_scale="clearance"``
(:data:`clearance_env.simulation.grid.ERROR_SCALES`); both rows of a pair use the same rtol number
(rigid 1e-7, flexible 3e-5). ``python -m benchmarks tolerances``; the ratio new / old of the medians
is the cost of the accuracy (see ``results/tolerance_study.md``).
"""

from __future__ import annotations

from clearance_env.flexible import FlexibleLinks, FlexibleOptions, simulate_flexible
from clearance_env.params import preset
from clearance_env.rigid import IntegratorOptions, simulate_rigid
from studies.tolerance_study import STIFF_E

from .harness import Case

OLD_RIGID = IntegratorOptions(error_scale="clearance")
OLD_FLEXIBLE = FlexibleOptions(error_scale="clearance")


def cases() -> list[Case]:
    paper = preset("paper")
    kept = paper.with_design(0.1605, -0.1177, -0.0542)
    points = [
        ("paper (100 rad/s, e 5e-5, k 1e8), original", paper, 20),
        ("paper, margin-1.4", kept, 20),
        ("100 rad/s, e 5e-5, k 1e10, original", paper.with_contact(stiffness=1e10), 5),
        ("60 rad/s, e 2e-4, k 1e8, original", paper.with_omega(60.0).with_clearance(2e-4), 10),
        (
            "30 rad/s, e 5e-4, k 1e11, zeta 0.3, margin-1.4",
            kept.with_omega(30.0).with_clearance(5e-4).with_contact(stiffness=1e11, damping_ratio=0.3),
            3,
        ),
        ("100 rad/s, LN K 1e11, original", paper.with_contact(law="ln", stiffness=1e11), 10),
    ]
    out: list[Case] = []
    for name, sc, repeat in points:
        old = lambda sc=sc: simulate_rigid(sc, options=OLD_RIGID)  # noqa: E731
        run = lambda sc=sc: simulate_rigid(sc)  # noqa: E731
        out.append(Case(f"rigid {name}, old defaults", old, repeat=repeat))
        out.append(Case(f"rigid {name}, new defaults", run, repeat=repeat))
    for name, links in (("steel", FlexibleLinks()), ("E x 1e4", FlexibleLinks(youngs_modulus=STIFF_E))):
        old = lambda links=links: simulate_flexible(paper, links=links, options=OLD_FLEXIBLE)  # noqa: E731
        run = lambda links=links: simulate_flexible(paper, links=links)  # noqa: E731
        out.append(Case(f"flexible paper, {name}, old defaults", old, repeat=3, unit="s"))
        out.append(Case(f"flexible paper, {name}, new defaults", run, repeat=3, unit="s"))
    return out
