"""The balancing-against-contact front: the non-dominated filter and the knee against hand-made sets, the
objectives against their definitions (the Berkof-Lowen design has no shaking force; the chart margin is the
smallest flypast margin), and a small seeded NSGA-II run (deterministic, its front dominated by nothing)."""

from __future__ import annotations

import numpy as np
import pytest

from clearance_env.balance_design import full_force_design
from clearance_env.balance_front import (
    chart_contact_margin,
    design_objectives,
    knee_index,
    non_dominated,
    nsga2_front,
)
from clearance_env.haines.hparams import haines_parameters
from clearance_env.params import FourBar, Scenario
from clearance_env.robust.mechanism_file import CounterweightEntry, CounterweightSpace

SPACE = CounterweightSpace(
    (
        CounterweightEntry("coupler", (0.0, 0.3), (-0.2, 0.2), (-0.1, 0.1)),
        CounterweightEntry("crank", (0.0, 0.3), (-0.2, 0.2), (-0.05, 0.05)),
        CounterweightEntry("rocker", (0.0, 0.5), (-0.3, 0.3), (-0.05, 0.05)),
    )
)
BASE = Scenario(mechanism=FourBar())
CLEARANCES = (5e-5, 3e-4)


def test_non_dominated_on_a_hand_made_set() -> None:
    pts = np.array([[0, 3], [1, 1], [3, 0], [2, 2], [1, 1], [1, 2], [np.nan, 0]], dtype=float)
    assert non_dominated(pts).tolist() == [0, 1, 2]  # (2,2) and (1,2) dominated by (1,1); the copy kept once


def test_knee_of_analytic_fronts() -> None:
    assert knee_index([0.0, 0.1, 1.0], [1.0, 0.1, 0.0]) == 1
    # f2 = (1 - sqrt(f1))^2 on [0, 1]: the distance to the chord f1 + f2 = 1 is 2 (sqrt(f1) - f1) / sqrt(2),
    # largest at f1 = 1/4; dominated points and a shuffled order change nothing
    f1 = np.linspace(0.0, 1.0, 101)
    f2 = (1.0 - np.sqrt(f1)) ** 2
    order = np.random.default_rng(0).permutation(101)
    g1, g2 = np.concatenate([f1[order], [0.5, 0.9]]), np.concatenate([f2[order], [0.5, 0.9]])
    assert g1[knee_index(g1, g2)] == pytest.approx(0.25, abs=1e-12)


def test_objectives_of_the_full_force_design_and_the_chart_margin() -> None:
    x, _ = full_force_design(FourBar(), SPACE, others=[0.0, 0.0, 0.0])
    ratio, inertia, margin = design_objectives(BASE, SPACE, x, CLEARANCES)
    assert ratio <= 1e-12  # Berkof-Lowen: no shaking force
    assert inertia == pytest.approx(SPACE.objective(x, "mass-and-inertia", 0.076), rel=1e-15)
    sc = SPACE.scenario_for(BASE, x)
    direct = min(
        fp.physical_margin for c in CLEARANCES for fp in haines_parameters(sc.with_clearance(c)).flypasts
    )
    assert margin == direct == chart_contact_margin(sc, CLEARANCES)
    bare = design_objectives(BASE, SPACE, np.zeros(SPACE.size), CLEARANCES)
    assert bare[0] == pytest.approx(1.0, rel=1e-14) and bare[1] == 0.0


def test_seeded_nsga2_front_is_deterministic_and_non_dominated() -> None:
    runs = [nsga2_front(BASE, SPACE, CLEARANCES, population=4, generations=2, seed=3) for _ in range(2)]
    (front, evaluated), (front2, _) = runs
    assert [d.design for d in front] == [d.design for d in front2]
    lo, hi = SPACE.lower, SPACE.upper
    for d in evaluated:
        assert np.all(np.asarray(d.design) >= lo) and np.all(np.asarray(d.design) <= hi)
    for d in front:
        for e in evaluated:
            better = (
                e.force_ratio <= d.force_ratio,
                e.inertia <= d.inertia,
                e.chart_margin >= d.chart_margin,
            )
            strictly = (e.force_ratio < d.force_ratio, e.inertia < d.inertia, e.chart_margin > d.chart_margin)
            assert not (all(better) and any(strictly))
