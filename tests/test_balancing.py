"""Balancing: the Berkof-Lowen full force balance of the four-bar and the slider-crank's rotating balance against
their analytic shaking forces; the balancing figures against their definitions."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from clearance_env.balancing import (
    balancing_quantities,
    four_bar_balancing,
    four_bar_balancing_over_speeds,
    four_bar_full_force_balance,
    slider_crank_rotating_balance,
)
from clearance_env.mechanism.four_bar import four_bar_nominal, lumped_bodies
from clearance_env.nominal import nominal_analysis
from clearance_env.params import Counterweight, FourBar, Scenario, SliderCrank

THETA = np.linspace(0.0, 2.0 * np.pi, 3600, endpoint=False)
SKEWED = FourBar(
    crank_com=(0.02, 0.004), coupler_com=(0.07, -0.01), rocker_com=(0.05, 0.008), branch="crossed"
)
CASES = [
    (FourBar(), ()),
    (FourBar(), (Counterweight(0.12, -0.05, 0.02),)),
    (SKEWED, (Counterweight(0.12, -0.05, 0.02), Counterweight(0.03, 0.01, 0.0, body="rocker"))),
]


@pytest.mark.parametrize(("fb", "cws"), CASES, ids=["example", "coupler-weight", "skewed-crossed"])
def test_berkof_lowen_counterweights_cancel_the_shaking_force_at_every_angle(fb: FourBar, cws: tuple) -> None:
    crank_cw, rocker_cw = four_bar_full_force_balance(fb, cws)
    assert (crank_cw.body, rocker_cw.body) == ("crank", "rocker")
    assert crank_cw.mass == fb.crank_mass and rocker_cw.mass == fb.rocker_mass
    unbalanced = four_bar_nominal(fb, cws, 100.0, THETA)
    balanced = four_bar_nominal(fb, (*cws, crank_cw, rocker_cw), 100.0, THETA)
    peak = np.hypot(*unbalanced.shaking_force.T).max()
    assert peak > 10.0  # the unbalanced four-bar shakes
    assert np.hypot(*balanced.shaking_force.T).max() <= 1e-9 * peak
    # the total centre of mass is stationary (positions only, independent of the reactions)
    bodies = lumped_bodies(fb, (*cws, crank_cw, rocker_cw))
    moment = sum(b.mass * g.position for b, g in zip(bodies, balanced.com, strict=True))
    assert np.ptp(moment, axis=0).max() <= 1e-12 * np.abs(moment).max() + 1e-15
    # a 1 % error in the crank counterweight's mass leaves a shaking force of the order of 1 % of its share
    off = replace(crank_cw, mass=1.01 * crank_cw.mass)
    assert (
        np.hypot(*four_bar_nominal(fb, (*cws, off, rocker_cw), 100.0, THETA).shaking_force.T).max()
        > 1e-4 * peak
    )


def test_full_force_balance_with_given_masses_and_bounds() -> None:
    fb = FourBar()
    light = four_bar_full_force_balance(fb, crank_counterweight_mass=0.5, rocker_counterweight_mass=0.6)
    assert (light[0].mass, light[1].mass) == (0.5, 0.6)
    balanced = four_bar_nominal(fb, light, 150.0, THETA)
    assert np.abs(balanced.shaking_force).max() <= 1e-9 * 560.0
    # both counterweights sit opposite their body's second joint (negative a), as the classic solution does
    assert light[0].a < 0 and light[1].a < 0
    with pytest.raises(
        ValueError, match=r"crank_counterweight_mass = 0\.001 kg is too light .* beyond the bound"
    ):
        four_bar_full_force_balance(fb, crank_counterweight_mass=1e-3)
    with pytest.raises(ValueError, match=r"rocker_counterweight_mass = -1\.0 must lie in \(0, "):
        four_bar_full_force_balance(fb, rocker_counterweight_mass=-1.0)
    # the counterweights are valid in a Scenario (within its bounds)
    assert Scenario(mechanism=fb, extra_counterweights=light).counterweights[1:] == light


def test_full_force_balance_raises_the_bearing_load_and_torque() -> None:
    """The classic side effect (reported here, asserted as a direction only: heavier links, larger forces)."""
    fb = FourBar()
    plain = four_bar_balancing(fb, (), 100.0)
    bal = four_bar_balancing(fb, four_bar_full_force_balance(fb), 100.0)
    assert bal.shaking_force_peak <= 1e-9 * plain.shaking_force_peak
    assert bal.joint_force_peaks["O2"] > plain.joint_force_peaks["O2"]
    assert bal.torque_fluctuation > plain.torque_fluctuation


@pytest.mark.parametrize("coupler_cw", [Counterweight(), Counterweight(0.16, -0.118, -0.054)])
@pytest.mark.parametrize("offset", [0.051, -0.02])
def test_slider_crank_rotating_balance_leaves_the_reciprocating_force(
    coupler_cw: Counterweight, offset: float
) -> None:
    """With the crank counterweight, the shaking force is exactly -(M3 C3 / l3 + m4) x_B'' (complex product)."""
    mech = SliderCrank(offset=offset)
    cw = slider_crank_rotating_balance(mech, coupler_cw)
    sc = Scenario(mechanism=mech, counterweight=coupler_cw)
    res = nominal_analysis(sc, THETA)
    # the crank counterweight, a point turning with the crank at constant speed, adds -m_k a_k to the shaking force
    r_k = np.array([0.5 * mech.crank_length + cw.a, cw.b])
    c, s = np.cos(THETA), np.sin(THETA)
    pos_k = np.stack([r_k[0] * c - r_k[1] * s, r_k[0] * s + r_k[1] * c], -1)
    shaking = res.shaking_force - cw.mass * (-(sc.omega**2) * pos_k)
    m3, m = mech.coupler_mass, coupler_cw.mass
    mc = m3 + m
    c3 = (
        m3 * 0.5 * mech.coupler_length + m * complex(0.5 * mech.coupler_length + coupler_cw.a, coupler_cw.b)
    ) / mc
    k = mc * c3 / mech.coupler_length + mech.slider_mass
    xb_acc = res.slider.acceleration[:, 0]
    expected = -np.stack([k.real * xb_acc, k.imag * xb_acc], -1)
    peak = np.abs(res.shaking_force).max()
    np.testing.assert_allclose(shaking, expected, atol=1e-12 * peak)
    # and the rotating balance has removed a good part of the unbalanced shaking force
    assert np.hypot(*shaking.T).max() < np.hypot(*res.shaking_force.T).max()


def test_balancing_quantities_definitions(rng: np.random.Generator) -> None:
    n = 500
    f, m, t = rng.normal(size=(n, 2)), rng.normal(size=n), rng.normal(size=n)
    q = balancing_quantities(80.0, f, m, t, {"A": 2 * f})
    assert q.shaking_force_peak == pytest.approx(np.linalg.norm(f, axis=1).max(), rel=1e-15)
    assert q.shaking_force_rms == pytest.approx(np.sqrt(np.mean(np.sum(f**2, axis=1))), rel=1e-14)
    assert q.shaking_moment_rms == pytest.approx(np.sqrt(np.mean(m**2)), rel=1e-14)
    assert q.shaking_moment_peak == np.abs(m).max() and q.torque_fluctuation == t.max() - t.min()
    assert q.joint_force_peaks["A"] == pytest.approx(2 * q.shaking_force_peak, rel=1e-15)
    with pytest.raises(ValueError, match="shaking_moment must have shape"):
        balancing_quantities(80.0, f, m[:-1], t, {})
    with pytest.raises(ValueError, match="finite"):
        balancing_quantities(80.0, f, m * np.nan, t, {})


def test_balancing_over_speeds_scales_with_omega_squared() -> None:
    fb = FourBar()
    low, high = four_bar_balancing_over_speeds(fb, (), [80.0, 150.0], n_angles=720)
    ratio = (150.0 / 80.0) ** 2
    for name in ("shaking_force_peak", "shaking_force_rms", "shaking_moment_peak", "torque_fluctuation"):
        assert getattr(high, name) == pytest.approx(ratio * getattr(low, name), rel=1e-12)
    assert high.joint_force_peaks["B"] == pytest.approx(ratio * low.joint_force_peaks["B"], rel=1e-12)
