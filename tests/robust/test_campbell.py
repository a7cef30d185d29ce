"""Campbell diagram: the link models against closed-form beam frequencies, the rigid tip mass against the
kinetic energy of the coupler pivoting about B, the step and crossings."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from clearance_env.fem.element import BeamElement
from clearance_env.flexible import FlexibleLinks
from clearance_env.params import preset
from clearance_env.robust.campbell import campbell_diagram, coupler_tip_mass, crank_angles_modes

LINKS = FlexibleLinks(rotary_inertia=False, elements_crank=8, elements_coupler=8)


def _section(length: float, mass: float) -> BeamElement:
    return BeamElement.from_link(
        length,
        mass,
        youngs_modulus=LINKS.youngs_modulus,
        depth=LINKS.depth,
        density=LINKS.density,
        rotary_inertia=False,
    )


def test_coupler_is_the_pinned_pinned_beam_at_low_speed() -> None:
    sc = preset("paper").with_design(0.0, 0.0, 0.0).with_omega(1.0)
    mech = sc.mechanism
    sec = _section(mech.coupler_length, mech.coupler_mass)
    ei = sec.youngs_modulus * sec.second_moment
    exact = math.pi**2 / mech.coupler_length**2 * math.sqrt(ei / sec.mass_per_length)
    f = crank_angles_modes(sc, LINKS, angles=4, count=1)["coupler"]
    assert f[:, 0] == pytest.approx(exact, rel=1e-4)


def test_crank_is_the_cantilever_with_the_coupler_as_tip_mass() -> None:
    """At theta = 0 the crank's transverse direction is the fixed y axis: the first mode is the clamped-free
    beam with tip mass M_yy (its axial DOF is practically rigid), 1 + cos bL cosh bL + mu bL (cos bL sinh bL -
    sin bL cosh bL) = 0, mu = M_yy / (rho A l)."""
    sc = preset("paper").with_design(0.15, -0.12, -0.04).with_omega(1.0)
    mech = sc.mechanism
    sec = _section(mech.crank_length, mech.crank_mass)
    ei = sec.youngs_modulus * sec.second_moment
    l2 = mech.crank_length
    phi0 = math.asin(mech.offset / mech.coupler_length)  # theta = 0: crank pin at (l2, 0)
    mu = coupler_tip_mass(sc, phi0)[1, 1] / (sec.mass_per_length * l2)

    def char(bl: float) -> float:
        return (
            1
            + math.cos(bl) * math.cosh(bl)
            + mu * bl * (math.cos(bl) * math.sinh(bl) - math.sin(bl) * math.cosh(bl))
        )

    bl = brentq(char, 0.1, 1.875)
    exact = bl**2 / l2**2 * math.sqrt(ei / sec.mass_per_length)
    f = crank_angles_modes(sc, LINKS, angles=4, count=1)["crank+coupler"]
    assert f[0, 0] == pytest.approx(exact, rel=2e-3)


def test_tip_mass_is_the_rigid_body_about_b() -> None:
    """Coupler along the guide (phi = 0): M_xx is the whole moving mass, M_yy the inertia about B / l3^2."""
    sc = preset("paper").with_design(0.15, -0.12, 0.0)
    mech, cw = sc.mechanism, sc.counterweight
    l3 = mech.coupler_length
    m = coupler_tip_mass(sc, 0.0)
    x_c = 0.5 * l3 + cw.a
    i_b = mech.coupler_inertia + mech.coupler_mass * (0.5 * l3) ** 2 + cw.mass * (l3 - x_c) ** 2
    assert m[0, 0] == pytest.approx(mech.coupler_mass + cw.mass + mech.slider_mass)
    assert m[1, 1] == pytest.approx(i_b / l3**2)
    assert m[0, 1] == pytest.approx(0.0, abs=1e-15) and np.allclose(m, m.T)


def test_step_and_crossings_follow_the_bands() -> None:
    sc = preset("paper").with_design(0.15, -0.12, -0.04)
    cd = campbell_diagram(sc, None, (80.0, 150.0), points=5, harmonics=40)
    assert cd.relative_step == pytest.approx(cd.beta * cd.lowest_frequency)
    for r in cd.crossings():
        assert 80.0 <= r["omega"] <= 150.0
        assert r["harmonic"] * r["omega"] == pytest.approx(r["frequency"], rel=5e-3)
        assert r["half_power_width"] == pytest.approx(2 * r["damping_ratio"] * r["omega"])
    with pytest.raises(ValueError, match="points"):
        campbell_diagram(sc, None, (80.0, 150.0), points=1)


def test_the_linkage_mode_of_a_lone_flexible_coupler_has_its_stiffness_proportional_damping() -> None:
    """Four-bar, coupler alone flexible (crank and rocker rigid), 10 rad/s: the linkage's lowest mode is damped by the
    coupler's own ``beta`` alone, ``zeta_r = beta w_r / 2`` (the geometric and spin terms are ~1e-4 of ``K`` at this
    speed), and lies below the coupler's pinned-pinned first mode (the rigid rocker lets its end B move)."""
    from clearance_env.flexible_linkage import build_linkage_model
    from clearance_env.params import ClearanceJoint, FourBar, Scenario
    from clearance_env.robust.campbell import linkage_modes

    sc = Scenario(mechanism=FourBar(), joint=ClearanceJoint(name="A")).with_omega(10.0)
    links = FlexibleLinks(flexible=("coupler",))
    modes = linkage_modes(sc, links, angles=6)
    beam = build_linkage_model(sc, links).beams[1]
    beta = 2.0 * links.damping_ratio / beam.first_bending_frequency
    w_r = modes["linkage"][:, 0]
    np.testing.assert_allclose(modes["damping_ratio"], 0.5 * beta * w_r, rtol=1e-3)
    assert np.all(w_r < beam.first_bending_frequency)
