"""The balance design method: the full force balance against its definition (vanishing shaking force), the
optimal balance against the full-force optimum and against feasible reference designs, bounds and errors."""

from __future__ import annotations

import numpy as np
import pytest

from clearance_env.balance_design import (
    BalanceWeights,
    balance_design,
    balance_objective,
    full_force_design,
)
from clearance_env.balancing import slider_crank_rotating_balance
from clearance_env.mechanism.analysis import nominal_solution
from clearance_env.params import Counterweight, FourBar, SliderCrank
from clearance_env.robust.mechanism_file import CounterweightEntry, CounterweightSpace

THETA = np.linspace(0.0, 2.0 * np.pi, 720, endpoint=False)
FB = FourBar()
FREE = CounterweightSpace(
    (
        CounterweightEntry("crank", (0.0, 0.5), (-0.3, 0.3), (-0.1, 0.1)),
        CounterweightEntry("rocker", (0.0, 0.5), (-0.4, 0.4), (-0.1, 0.1)),
    )
)


def _peak_force(mech, cws, omega: float = 100.0) -> float:
    f = nominal_solution(mech, omega, THETA, counterweights=tuple(cws)).shaking_force
    return float(np.hypot(f[:, 0], f[:, 1]).max())


def _inside(space: CounterweightSpace, x) -> bool:
    x = np.asarray(x)
    return bool(np.all(x >= space.lower) and np.all(x <= space.upper))


@pytest.mark.parametrize(
    "coupler",
    [None, CounterweightEntry("coupler", (0.12, 0.12), (-0.05, -0.05), (0.02, 0.02))],
    ids=["bare", "fixed-coupler-weight"],
)
def test_full_force_design_cancels_the_shaking_force_within_the_bounds(coupler) -> None:
    space = CounterweightSpace(FREE.entries + ((coupler,) if coupler else ()))
    res = balance_design(FB, 100.0, space, "full-force")
    assert _inside(space, res.design)
    unbalanced = _peak_force(FB, [c for c in res.counterweights if c.body == "coupler"])
    assert unbalanced > 10.0
    assert _peak_force(FB, res.counterweights) <= 1e-9 * unbalanced
    assert res.quantities.shaking_force_peak <= 1e-9 * res.reference.shaking_force_peak
    # the mass chosen minimizes the inertia cost J among the feasible balancing masses (J convex in m)
    x = np.asarray(res.design)
    lo, hi = res.details["crank"]["mass_interval"]
    d = complex(*res.details["crank"]["first_moment"])
    j0 = space.objective(x, reference_length=0.076)
    for m in np.linspace(max(lo, 1e-3), hi, 7):
        y = x.copy()
        y[0], y[1], y[2] = m, d.real / m - FB.crank_com[0], d.imag / m - FB.crank_com[1]
        if _inside(space, y):
            assert _peak_force(FB, space.counterweights(y)) <= 1e-9 * unbalanced  # still balanced
            assert space.objective(y, reference_length=0.076) >= j0 - 1e-15


def test_full_force_design_names_the_bounds_it_cannot_meet() -> None:
    light = CounterweightSpace(
        (
            CounterweightEntry("crank", (0.0, 0.01), (-0.3, 0.3), (-0.1, 0.1)),
            CounterweightEntry("rocker", (0.0, 0.5), (-0.4, 0.4), (-0.1, 0.1)),
        )
    )
    with pytest.raises(
        ValueError, match=r"crank counterweight .* crank\.mass <= 0\.01 kg and crank\.a >= -0\.3 m"
    ):
        full_force_design(FB, light)
    short = CounterweightSpace(
        (
            CounterweightEntry("crank", (0.0, 0.5), (-0.3, 0.3), (-0.1, 0.1)),
            CounterweightEntry("rocker", (0.05, 0.1), (-0.2, 0.2), (-0.1, 0.1)),
        )
    )
    with pytest.raises(
        ValueError, match=r"rocker counterweight .* rocker\.mass <= 0\.1 kg and rocker\.a >= -0\.2"
    ):
        full_force_design(FB, short)
    with pytest.raises(ValueError, match="exactly one counterweight on the rocker"):
        full_force_design(FB, CounterweightSpace(FREE.entries[:1]))
    with pytest.raises(ValueError, match="for a four-bar"):
        full_force_design(SliderCrank(), FREE)


def test_optimal_force_balance_reaches_the_full_force_optimum() -> None:
    res = balance_design(FB, 100.0, FREE, "optimal", BalanceWeights(force=1.0), starts=2)
    assert _inside(FREE, res.design)
    assert res.objective <= 1e-10  # (F_rms / F_rms,0)^2: the full force balance is its global minimum, zero
    assert res.quantities.shaking_force_peak <= 1e-4 * res.reference.shaking_force_peak
    assert res.objective == pytest.approx(
        balance_objective(FB, 100.0, res.counterweights, BalanceWeights(force=1.0)), abs=1e-15
    )


def test_optimal_moment_balance_beats_the_feasible_reference_designs() -> None:
    w = BalanceWeights(force=0.0, moment=1.0, torque=1.0)
    res = balance_design(FB, 100.0, FREE, "optimal", w, starts=2)
    assert _inside(FREE, res.design)
    full = balance_design(FB, 100.0, FREE, "full-force")
    for cws in ((), full.counterweights):  # the bare mechanism and the full force balance are in the box
        assert res.objective <= balance_objective(FB, 100.0, cws, w) + 1e-12
    # the objective does not depend on the crank speed (every term scales with omega^2)
    assert balance_objective(FB, 150.0, res.counterweights, w) == pytest.approx(res.objective, rel=1e-10)


def test_optimal_rotating_balance_of_the_slider_crank() -> None:
    mech = SliderCrank()
    space = CounterweightSpace((CounterweightEntry("crank", (0.0, 0.5), (-0.3, 0.3), (-0.1, 0.1)),))
    res = balance_design(mech, 100.0, space, "optimal", starts=2)
    assert _inside(space, res.design)
    rotating = slider_crank_rotating_balance(mech, Counterweight())
    # the primary rotating balance is a feasible design: the optimum is at least as good, and the
    # reciprocating force cannot be cancelled by a crank weight
    assert res.objective <= balance_objective(mech, 100.0, (rotating,)) + 1e-12
    assert 0.05 < res.objective < 1.0


def test_balance_weights_validation() -> None:
    with pytest.raises(ValueError, match=r"BalanceWeights\.moment = -1"):
        BalanceWeights(moment=-1)
    with pytest.raises(ValueError, match="at least one"):
        BalanceWeights(force=0.0)
    with pytest.raises(ValueError, match="kind = 'x' must be one of full-force, optimal"):
        balance_design(FB, 100.0, FREE, "x")
