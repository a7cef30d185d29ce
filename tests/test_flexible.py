"""Flexible-link clearance simulator: limits against the rigid model, convergence, the seed's finding."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from clearance_env.flexible import FlexibleLinks, FlexibleOptions, build_flexible_model, simulate_flexible
from clearance_env.nominal import nominal_analysis
from clearance_env.params import ClearanceJoint, Counterweight, FourBar, Scenario
from clearance_env.rigid import simulate_rigid

STIFF = 207e9 * 1e4  # "E -> infinity"


def steady(res, omega: float, revs: float = 1.0) -> np.ndarray:
    return res.t >= res.t[-1] - revs * 2 * np.pi / omega - 1e-12


def test_first_bending_frequency_of_the_default_coupler(paper: Scenario) -> None:
    w1 = build_flexible_model(paper).first_bending_frequency
    assert w1 == pytest.approx(3166.0, rel=0.01)
    # Euler-Bernoulli pinned-pinned: pi^2 sqrt(EI / (rho A l^4)); rotary inertia lowers it by ~0.04 %
    ei, rho_a, l3 = 123.25, 0.341 / 0.152, 0.152
    assert w1 < np.pi**2 * np.sqrt(ei / (rho_a * l3**4)) * (1 + 1e-4)


@pytest.mark.parametrize("name", ["original", "margin-1.4"])
def test_stiff_links_reproduce_the_rigid_model(designs: dict[str, Scenario], name: str) -> None:
    sc = designs[name]
    rigid = simulate_rigid(sc).statistics
    flex = simulate_flexible(
        sc,
        links=FlexibleLinks(youngs_modulus=STIFF, rotary_inertia=False),
        options=FlexibleOptions(rtol=1e-5),
    ).statistics
    assert flex.loss_events_per_rev == rigid.loss_events_per_rev
    np.testing.assert_allclose(flex.loss_crank_angles_deg, rigid.loss_crank_angles_deg, atol=0.05)
    assert flex.free_flight_fraction == pytest.approx(rigid.free_flight_fraction, rel=0.02, abs=1e-9)
    assert flex.max_contact_force == pytest.approx(rigid.max_contact_force, rel=0.02)
    assert flex.min_contact_force == pytest.approx(rigid.min_contact_force, rel=0.005, abs=1e-9)


def test_the_approach_to_the_rigid_model_is_monotone(paper: Scenario) -> None:
    rigid = simulate_rigid(paper).statistics
    errors = []
    for factor in (1e2, 1e3, 1e4):
        st = simulate_flexible(
            paper,
            links=FlexibleLinks(youngs_modulus=207e9 * factor, rotary_inertia=False),
            options=FlexibleOptions(rtol=1e-5),
        ).statistics
        errors.append(abs(st.free_flight_fraction - rigid.free_flight_fraction))
    assert errors[0] > errors[1] > errors[2]


def test_seed_finding_flexible_links_keep_contact(designs: dict[str, Scenario]) -> None:
    """Seed Fig. 11 (docs/reference-scenario.md): with flexible links the original mechanism keeps contact at
    100 rad/s, where the rigid model loses it five times a revolution."""
    sc = designs["original"]
    assert simulate_rigid(sc).statistics.contact_lost
    st = simulate_flexible(sc).statistics
    assert not st.contact_lost and st.min_contact_force > 20.0


def test_converged_under_tolerance_halving(paper: Scenario) -> None:
    a = simulate_flexible(paper).statistics
    b = simulate_flexible(paper, options=FlexibleOptions(rtol=1.5e-5)).statistics
    assert a.loss_events_per_rev == b.loss_events_per_rev
    assert a.min_contact_force == pytest.approx(b.min_contact_force, rel=0.005)
    assert a.max_contact_force == pytest.approx(b.max_contact_force, rel=0.005)


def ideal(sc: Scenario, **kw: object):
    return simulate_flexible(sc, links=FlexibleLinks(clearance=False, **kw), revolutions=3.0)


def test_midspan_deflection_converges_with_elements(paper: Scenario) -> None:
    peaks = []
    for n in (2, 4, 8):
        r = ideal(paper, elements_coupler=n)
        d = r.extras["midspan_deflection"][steady(r, paper.omega)]
        peaks.append(np.abs(d).max())
    assert abs(peaks[1] - peaks[2]) < abs(peaks[0] - peaks[2]) + 1e-15
    assert peaks[1] == pytest.approx(peaks[2], rel=1e-5)
    assert 1e-5 < peaks[2] < 1e-4  # tens of micrometres: the order of the clearance


def test_midspan_deflection_scales_with_omega_squared_at_low_speed(paper: Scenario) -> None:
    out = []
    for w in (5.0, 10.0):
        sc = paper.with_omega(w)
        r = simulate_flexible(sc, links=FlexibleLinks(clearance=False), revolutions=2.0)
        out.append(np.abs(r.extras["midspan_deflection"][steady(r, w)]).max())
    assert out[1] / out[0] == pytest.approx(4.0, rel=2e-3)


def test_ideal_joint_forces_follow_the_nominal_ones_for_stiff_links(paper: Scenario) -> None:
    r = ideal(paper, youngs_modulus=STIFF)
    m = steady(r, paper.omega)
    na = nominal_analysis(paper, r.crank_angle[m])
    scale = np.abs(na.bearing_force).max()
    assert np.abs(r.contact_force[m] - na.bearing_force).max() < 0.01 * scale
    assert np.abs(r.driving_torque[m] - na.driving_torque).max() < 0.01 * np.abs(na.driving_torque).max()
    assert np.abs(r.slider_force[m] - na.guide_force).max() < 0.01 * np.abs(na.guide_force).max()


def test_counterweight_enters_the_model(paper: Scenario) -> None:
    """The counterweight's mass and first moment are in the coupler matrices (rigid-translation check)."""
    cw = paper.with_design(0.16, -0.12, -0.05)
    bare, loaded = build_flexible_model(paper), build_flexible_model(cw)
    n = bare.coupler_mesh.n_dofs
    rigid_x = np.zeros(n)
    rigid_x[0::4] = 1.0  # unit axial translation of every node (link frame)
    mass = lambda m: rigid_x @ m.coupler[3] @ rigid_x  # noqa: E731
    assert mass(loaded) - mass(bare) == pytest.approx(0.16, rel=1e-12)
    first_moment = loaded.coupler[5] @ rigid_x - bare.coupler[5] @ rigid_x  # sum of H0 = m x_cw
    assert first_moment == pytest.approx(0.16 * (0.076 - 0.12), rel=1e-12)


def test_invalid_links_and_options() -> None:
    with pytest.raises(ValueError, match="elements_coupler"):
        FlexibleLinks(elements_coupler=0)
    with pytest.raises(ValueError, match="youngs_modulus"):
        FlexibleLinks(youngs_modulus=-1.0)
    with pytest.raises(ValueError, match="spectral_radius"):
        FlexibleOptions(spectral_radius=1.5)


def test_failure_is_reported(paper: Scenario) -> None:
    r = simulate_flexible(paper, options=FlexibleOptions(max_steps=30))
    assert not r.success and "budget" in r.message


def test_crank_modulus_is_its_own(paper: Scenario) -> None:
    """crank_youngs_modulus scales the crank's stiffness only (and defaults to youngs_modulus)."""
    base = build_flexible_model(paper)
    stiff = build_flexible_model(paper, FlexibleLinks(crank_youngs_modulus=207e9 * 10))
    np.testing.assert_allclose(
        stiff.crank[1], 10.0 * base.crank[1], rtol=1e-12, atol=1e-12 * stiff.crank[1].max()
    )
    np.testing.assert_array_equal(stiff.coupler[1], base.coupler[1])
    assert FlexibleLinks(youngs_modulus=1e11).crank_youngs_modulus == 1e11


def test_compiled_moving_frame_terms_equal_the_tested_python_fem(paper: Scenario) -> None:
    """The kernel's eq. (29) (``_link_global``) against the same transformation built from the FE layer's
    ``RotatedForm`` / ``RotatedVector`` (tested against the element's own derivation in tests/fem):
    ``M_g = T^T M T``, ``C_g = T^T (C_l T + 2 M T')``, ``K_g = T^T (K_l T + C_l T' + M T'')``, ``f_g = T^T f_l``
    with ``T' = g' dT/dg``, ``T'' = g'' dT/dg + g'^2 d2T/dg2``."""
    from clearance_env.fem.assembly import RotatedForm, RotatedVector
    from clearance_env.flexible import LinkArrays, _link_global, build_flexible_model

    model = build_flexible_model(paper.with_design(0.15, -0.0873, -0.0197))
    for arrays, pairs in ((model.crank, model.crank_pairs), (model.coupler, model.coupler_pairs)):
        la = LinkArrays(*arrays)
        n = la.mass.shape[0]
        g, gd, gdd, aox, aoy, beta = 0.7, 93.0, -2.1e3, 310.0, -120.0, 1.3e-5
        out = [np.zeros((n, n)) for _ in range(3)] + [np.zeros(n)] + [np.zeros((n, n)) for _ in range(2)]
        _link_global(la, np.zeros(la.geometric_values.shape[0]), pairs, g, gd, gdd, aox, aoy, beta, *out)
        mg, cg, kg, fg = out[:4]
        c_l = beta * la.stiffness + 2.0 * gd * la.gyroscopic
        k_l = la.stiffness + gdd * la.gyroscopic - gd**2 * la.translational_mass
        f_l = -la.rigid_load @ np.array([aox, aoy]) + gd**2 * la.first_moment - gdd * la.rotary_load
        form_m, form_c, form_k = (RotatedForm(a, pairs.reshape(-1, 2)) for a in (la.mass, c_l, k_l))
        m_ref = form_m(g)
        c_ref = form_c(g) + 2.0 * gd * form_m(g, right=1)
        k_ref = form_k(g) + gd * form_c(g, right=1) + gdd * form_m(g, right=1) + gd**2 * form_m(g, right=2)
        f_ref = RotatedVector(f_l, pairs.reshape(-1, 2))(g)
        for got, ref in ((mg, m_ref), (cg, c_ref), (kg, k_ref)):
            np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
        np.testing.assert_allclose(fg, f_ref, rtol=1e-12, atol=1e-12 * np.abs(f_ref).max())


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        (
            {
                "mechanism": FourBar(),
                "counterweight": Counterweight(0.05, 0.01, 0.0),
                "extra_counterweights": (Counterweight(0.02, 0.0, 0.0),),
            },
            "more than one counterweight",
        ),
        ({"joint": ClearanceJoint(name="O2")}, "clearance at A .*or B"),
        (
            {"extra_counterweights": (Counterweight(0.05, 0.01, 0.0, body="slider"),)},
            "crank and the coupler only",
        ),
        ({"counterweight": Counterweight(0.05, 0.01, 0.0, body="slider")}, "crank and the coupler only"),
    ],
    ids=[
        "four-bar-two-counterweights-on-a-link",
        "joint-O2",
        "slider-counterweight",
        "design-counterweight-on-slider",
    ],
)
def test_flexible_model_refuses_what_it_does_not_carry(changes: dict, match: str) -> None:
    """A scenario the flexible model would simulate as something else (the slider-crank at A, counterweights on
    the crank and at most one on the coupler) is refused in one line before any work."""
    sc = replace(Scenario(), **changes)
    with pytest.raises(ValueError, match=match) as err:
        simulate_flexible(sc, revolutions=1.0, transient_revolutions=0.0)
    assert "\n" not in str(err.value)
