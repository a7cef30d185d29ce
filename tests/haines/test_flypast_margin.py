"""Simulated-flypast margin: its sign is the simulated flypast's verdict, the critical scale is where the
simulated flypast starts to lose contact, the critical clearance is a property of the design, the gradient
is the margin's rate of change."""

from __future__ import annotations

import math

import numpy as np
import pytest

from clearance_env.haines.flypast_margin import (
    CriticalScaleSettings,
    critical_clearance_scale,
    simulated_flypast_margin,
    simulated_flypast_margin_gradient,
)
from clearance_env.haines.flypast_simulation import simulated_flypast_criterion
from clearance_env.params import REFERENCE_DESIGNS, Scenario, preset


def _scenario(name: str) -> Scenario:
    cw = REFERENCE_DESIGNS[name]
    return preset("paper").with_design(cw.mass, cw.a, cw.b)


@pytest.fixture(scope="module")
def margins() -> dict[str, object]:
    return {name: simulated_flypast_margin(_scenario(name)) for name in REFERENCE_DESIGNS}


def test_the_sign_of_the_margin_is_the_simulated_flypast_verdict(margins: dict) -> None:
    """Every flypast of the four reference designs (k = 1e8 N/m): margin < 0 exactly where the simulated
    flypast at the design's own clearance loses contact; the original and margin-0 designs lose it at their
    second flypast, the Table 2 margin designs keep it."""
    for name, m in margins.items():
        verdict = simulated_flypast_criterion(_scenario(name))
        assert m.contact_lost_predicted == verdict.contact_lost_predicted
        for f, run in zip(m.flypasts, verdict.flypasts, strict=True):
            assert (f.margin < 0.0) == run.contact_lost == (not f.kept_at_nominal)
    assert [m.contact_lost_predicted for m in margins.values()] == [True, True, False, False]


def test_the_critical_scale_is_the_onset_of_the_loss(margins: dict) -> None:
    """Just below s* (log s - 1e-4) the window keeps contact with a positive minimum force; just above
    (+1e-4) the force reaches zero; at +1e-3 the simulator registers a loss event (the event needs a
    resolvable free flight, so it lags the onset by less than 1e-3 in log s)."""
    checked = 0
    for name, m in margins.items():
        sc = _scenario(name)
        for f in m.flypasts:
            if f.censored is not None:
                continue
            assert f.bracket[0] < f.critical_scale < f.bracket[1]
            assert math.log(f.bracket[1] / f.bracket[0]) <= CriticalScaleSettings().xtol
            assert f.margin == pytest.approx(f.critical_scale ** (1.0 / 3.0) - 1.0, rel=1e-12)

            def run(eps: float, sc: Scenario = sc, f: object = f) -> object:
                scaled = sc.with_clearance(sc.clearance * f.critical_scale * math.exp(eps))
                return simulated_flypast_criterion(scaled).flypasts[f.index]

            below, above, lost = run(-1e-4), run(1e-4), run(1e-3)
            assert not below.contact_lost and below.min_force_ratio > 0.0
            assert above.min_force_ratio == 0.0
            assert lost.contact_lost
            checked += 1
    assert checked == 5  # censored: the first flypast of the margin-1.0 design, both of the margin-1.4 one


def test_the_critical_clearance_does_not_depend_on_the_starting_clearance() -> None:
    """s* e is the clearance at which the flypast starts to lose contact: starting from 1.3 e (another
    bracketing path) gives the same clearance to the bracket's width."""
    sc = _scenario("original")
    e = sc.clearance
    a = critical_clearance_scale(sc, 1)
    b = critical_clearance_scale(sc.with_clearance(1.3 * e), 1)
    assert b.critical_scale * 1.3 * e == pytest.approx(a.critical_scale * e, rel=2e-5)
    assert a.margin < 0.0 and b.margin < a.margin  # a larger clearance: a smaller h1, a smaller margin


def test_censored_when_no_loss_within_the_bracket(margins: dict) -> None:
    m = margins["margin-1.4"]
    assert all(f.censored == "above" for f in m.flypasts)
    assert m.margin == pytest.approx(1.0)  # the largest scale, 8
    small = critical_clearance_scale(
        _scenario("margin-1.4"), 0, settings=CriticalScaleSettings(max_scale=1.5)
    )
    assert small.censored == "above" and small.margin == pytest.approx(1.5 ** (1.0 / 3.0) - 1.0)


def test_gradient_is_the_rate_of_change_of_the_margin() -> None:
    """Margin-1.0 design (active: its second flypast, margin +0.61): the central-difference gradient at the
    default step against the margin's change along a direction (step 1e-4 of the bounds, independent of
    the gradient's own steps) and against the gradient at a three times smaller step."""
    sc = _scenario("margin-1.0")
    m, g = simulated_flypast_margin_gradient(sc)
    _, g_fine = simulated_flypast_margin_gradient(sc, step=1e-4)
    np.testing.assert_allclose(g, g_fine, rtol=1e-2)
    x = np.array([sc.counterweight.mass, sc.counterweight.a, sc.counterweight.b])
    d = np.array([0.3, -0.4, 0.2]) / math.sqrt(3.0)  # a unit step in each bound's width
    t = 1e-4
    up = simulated_flypast_margin(sc.with_design(*(x + t * d))).margin
    down = simulated_flypast_margin(sc.with_design(*(x - t * d))).margin
    assert (up - down) / (2.0 * t) == pytest.approx(float(g @ d), rel=1e-2)
    assert m.margin == pytest.approx(0.6139, abs=1e-3)
    assert g[0] > 0.0 and g[1] < 0.0  # more mass helps, moving the counterweight towards +a hurts


def test_gradient_of_the_original_design_has_no_arm_terms() -> None:
    """No counterweight mass: the arms (a, b) change nothing; the mass derivative is a forward difference."""
    m, g = simulated_flypast_margin_gradient(_scenario("original"))
    assert g[1] == 0.0 and g[2] == 0.0 and g[0] > 0.0 and m.margin < 0.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"min_scale": 1.0}, "min_scale"),
        ({"max_scale": 1.0}, "max_scale"),
        ({"growth": 1.0}, "growth"),
        ({"xtol": 0.0}, "xtol"),
        ({"xtol": float("nan")}, "xtol"),
        ({"max_windows": 2}, "max_windows"),
    ],
)
def test_bad_settings(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        CriticalScaleSettings(**kwargs)


def test_bad_arguments() -> None:
    sc = _scenario("original")
    with pytest.raises(ValueError, match="index"):
        critical_clearance_scale(sc, 2)
    with pytest.raises(ValueError, match="step"):
        simulated_flypast_margin_gradient(sc, step=0.5)


def test_window_budget_is_reported() -> None:
    f = critical_clearance_scale(_scenario("original"), 1, settings=CriticalScaleSettings(max_windows=4))
    assert f.windows == 4 and "max_windows" in f.message
