"""Flexible linkage model (:mod:`clearance_env.flexible_linkage`): the four-bar of ``examples/four_bar.toml``
(``params.FourBar``), clearance at A, 4 revolutions at 100 rad/s: every link a beam (floor 1 s on 2 cores), the
coupler alone (crank and rocker rigid bodies), and ideal joints."""

from __future__ import annotations

from clearance_env.flexible import FlexibleLinks, simulate_flexible
from clearance_env.params import FourBar, Scenario

from .harness import Case


def cases() -> list[Case]:
    four_bar = Scenario(mechanism=FourBar()).with_omega(100.0)
    return [
        Case(
            "flexible four-bar, 4 rev @100 rad/s, crank + coupler + rocker beams",
            lambda: simulate_flexible(four_bar),
            floor=1.0,
            repeat=5,
            unit="s",
        ),
        Case(
            "flexible four-bar, 4 rev @100 rad/s, coupler beam (crank, rocker rigid)",
            lambda: simulate_flexible(four_bar, links=FlexibleLinks(flexible=("coupler",))),
            floor=None,
            repeat=5,
            unit="s",
        ),
        Case(
            "flexible four-bar, ideal joints, 4 rev @100 rad/s, every link a beam",
            lambda: simulate_flexible(four_bar, links=FlexibleLinks(clearance=False)),
            floor=None,
            repeat=5,
            unit="s",
        ),
    ]
