"""The general linkage path (any description, Newton on the loop constraints) against the closed forms.

Rows: nominal analysis at 3600 angles of the slider-crank and of the four-bar described as linkages, each timed
alternately with its closed form (the ratio column is general / closed form); the clearance-joint kernel
``joint_terms`` per call inside a compiled loop, general (kind 0) against today's slider-crank closed form (kind 1).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from clearance_env.mechanism.analysis import nominal_solution
from clearance_env.mechanism.compiled import compile_mechanism
from clearance_env.mechanism.factories import four_bar_linkage, slider_crank_linkage
from clearance_env.mechanism.four_bar import four_bar_nominal
from clearance_env.mechanism.general import joint_terms, new_workspace
from clearance_env.nominal import nominal_analysis
from clearance_env.params import Counterweight, FourBar, preset

from .harness import Case

CALLS = 10_000
"""joint_terms calls per timed run (the row reports the time of one call)."""


@njit  # not cached: numba's cache does not see changes of the kernel it calls from another module
def _joint_terms_loop(cm, omega, ws, n):  # type: ignore[no-untyped-def]
    """n calls along 1/10 revolution at a small moving offset (as the integrator's stages do)."""
    acc = 0.0
    dt = 0.2 * np.pi / omega / n
    for i in range(n):
        t = i * dt
        r = joint_terms(cm, t, omega, 2e-5 * np.cos(3e3 * t), 2e-5 * np.sin(3e3 * t), -0.06, 0.06, ws)
        acc += r[1] + r[4]
    return acc


def _per_call(cm, omega: float):  # type: ignore[no-untyped-def]
    ws = new_workspace(cm, omega, 0.0)

    def run() -> float:
        ws[:] = new_ws
        return _joint_terms_loop(cm, omega, ws, CALLS)

    new_ws = ws.copy()
    return run


def cases() -> list[Case]:
    sc = preset("paper").with_design(0.1605, -0.1177, -0.0542)
    theta = np.linspace(0.0, 2.0 * np.pi, 3600, endpoint=False)
    slider = slider_crank_linkage(sc.mechanism)
    cws = (sc.counterweight,)
    fourbar = FourBar()
    fb_cws = (Counterweight(0.1, -0.05, 0.01),)
    fb_linkage = four_bar_linkage(fourbar)
    general = compile_mechanism(slider, cws)
    closed = compile_mechanism(sc.mechanism, cws)
    return [
        Case(
            "general path: slider-crank nominal, 3600 angles",
            lambda: nominal_solution(slider, sc.omega, theta, cws),
            reference=lambda: nominal_analysis(sc, theta),
            repeat=30,
        ),
        Case(
            "general path: four-bar nominal, 3600 angles",
            lambda: nominal_solution(fb_linkage, 100.0, theta, fb_cws),
            reference=lambda: four_bar_nominal(fourbar, fb_cws, 100.0, theta),
            repeat=30,
        ),
        Case(
            f"general path: slider-crank joint_terms (per {CALLS} calls)",
            _per_call(general, sc.omega),
            reference=_per_call(closed, sc.omega),
            repeat=20,
        ),
    ]
