"""The flexible linkage model (:mod:`clearance_env.flexible_linkage`) on the crank-rocker four-bar.

* Rigid limit: with practically rigid links (E = 1e16 Pa, 5e4 x steel) the contact statistics are those of the rigid
  four-bar simulator (:func:`clearance_env.rigid.simulate_rigid`) on the same scenario, whichever links are modelled
  as beams and which as rigid bodies, with the clearance at the crank pin A and at the rocker's ground pin O4.
* Quasi-static coupler: at low speed with ideal joints the coupler is a simply supported beam under its d'Alembert
  load; its midspan deflection relative to the chord is ``-5 rhoA a_y(l/2) l^4 / (384 EI)`` (a linear load), with
  ``a_y(l/2)`` the transverse acceleration of the coupler's midpoint from the four-bar's closed-form kinematics
  (independent of the model's general-path nominal analysis), and it scales with omega^2.
* Euler-Bernoulli: the first pinned-pinned bending frequency of each beam is ``pi^2 sqrt(EI / rhoA) / l^2``.
* Rigid bodies: a link modelled as a rigid body gives what the same link as a practically rigid beam gives.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from clearance_env.flexible import FlexibleLinks, simulate_flexible
from clearance_env.flexible_linkage import build_linkage_model
from clearance_env.mechanism.analysis import nominal_solution
from clearance_env.params import ClearanceJoint, Counterweight, FourBar, Scenario
from clearance_env.rigid import simulate_rigid

FB = FourBar()
STIFF = {"youngs_modulus": 1e16, "crank_youngs_modulus": 1e16, "rotary_inertia": False}


def _scenario(joint: str = "A", omega: float = 100.0) -> Scenario:
    return Scenario(mechanism=FB, joint=ClearanceJoint(name=joint)).with_omega(omega)


@pytest.mark.parametrize(
    ("joint", "flexible", "stiffening", "rel_flight"),
    [
        ("A", None, True, 0.01),
        ("A", ("coupler",), True, 0.01),
        ("A", ("crank", "rocker"), True, 0.01),
        ("O4", ("rocker",), True, 0.01),
        ("B", ("rocker",), False, 0.02),
    ],
    ids=["A-all", "A-coupler", "A-rigid-coupler", "O4-rocker", "B-rocker"],
)
def test_practically_rigid_links_reproduce_the_rigid_four_bar(
    joint: str, flexible: tuple[str, ...] | None, stiffening: bool, rel_flight: float
) -> None:
    """E -> infinity limit: losses, loss angles, the largest contact force and the peak impact force of the steady
    revolution within 1 % of the rigid model's (measured: <= 0.2 %), the free-flight fraction within 1 % (at B 2 %;
    measured 0.9 %). At B the nominal axial forces' geometric stiffness is off: it holds the free-flying coupler and
    rocker with forces they do not carry in flight (module docstring) and turns a grazing contact into none."""
    sc = _scenario(joint)
    rigid_run = simulate_rigid(sc, revolutions=2.0)
    rigid = rigid_run.statistics
    links = FlexibleLinks(**STIFF, flexible=flexible, geometric_stiffening=stiffening)
    res = simulate_flexible(sc, links=links, revolutions=2.0)
    assert res.success, res.message
    # the driving torque (a flexible crank's clamped slope, a rigid crank's tip reaction, through a rigid coupler's
    # rows when the coupler is rigid too) sample by sample: RMS within 1 % of its range (measured 0.2 %; the
    # impacts' timing shifts the peaks slightly)
    tau, tau_rigid = res.driving_torque, rigid_run.driving_torque
    assert res.t.size == rigid_run.t.size
    assert np.sqrt(np.mean((tau - tau_rigid)[res.steady] ** 2)) < 0.01 * np.ptp(tau_rigid[res.steady])
    st = res.statistics
    assert st.loss_events_per_rev == rigid.loss_events_per_rev > 0
    np.testing.assert_allclose(st.loss_crank_angles_deg, rigid.loss_crank_angles_deg, atol=0.1)
    for name in ("max_contact_force", "peak_impact_force"):
        assert getattr(st, name) == pytest.approx(getattr(rigid, name), rel=0.01), name
    assert st.free_flight_fraction == pytest.approx(rigid.free_flight_fraction, rel=rel_flight)
    assert res.mechanism == "four-bar" and res.joint == joint


def _quasi_static_run(
    omega: float, flexible: tuple[str, ...] | None
) -> tuple[np.ndarray, np.ndarray, object]:
    links = FlexibleLinks(clearance=False, rotary_inertia=False, flexible=flexible)
    res = simulate_flexible(_scenario("A", omega), links=links, revolutions=2.0, samples_per_revolution=360)
    assert res.success, res.message
    return res.crank_angle[res.steady], res.extras["midspan_deflection"][res.steady], res


def test_quasi_static_coupler_is_a_simply_supported_beam_under_its_inertia_load() -> None:
    """Coupler flexible, crank and rocker rigid, ideal joints, 10 rad/s: the midspan deflection follows the static
    beam solution within 0.2 % of its amplitude, and the pin force at A the four-bar's nominal bearing force."""
    theta, defl, res = _quasi_static_run(10.0, ("coupler",))
    nom = nominal_solution(FB, 10.0, theta)  # the closed form (not the model's general path)
    phi = nom.poses[:, 1, 2]
    acc = nom.com_acceleration[:, 1]
    a_y = -np.sin(phi) * acc[:, 0] + np.cos(phi) * acc[:, 1]  # coupler frame
    beam = build_linkage_model(_scenario(), FlexibleLinks(rotary_inertia=False)).beams[1]
    sec, length = beam.section, beam.length
    static = -5.0 * sec.mass_per_length * a_y * length**4 / (384.0 * sec.youngs_modulus * sec.second_moment)
    amplitude = np.max(np.abs(static))
    assert amplitude > 1e-7  # a measurable deflection (about 1 um)
    assert np.max(np.abs(defl - static)) < 2e-3 * amplitude
    np.testing.assert_allclose(res.normal_force[res.steady], nom.force_magnitude("A"), rtol=5e-3)
    torque = res.driving_torque[res.steady]  # the rigid crank's: l2 times its tip's transverse reaction
    assert np.max(np.abs(torque - nom.driving_torque)) < 5e-3 * np.ptp(nom.driving_torque)


@pytest.mark.parametrize("flexible", [None, ("coupler",)], ids=["all", "coupler"])
def test_quasi_static_deflection_scales_with_omega_squared(flexible: tuple[str, ...] | None) -> None:
    """Ideal joints at low speed: the coupler's inertia load, hence its deflection, goes as omega^2 (ratio 4 from
    10 to 20 rad/s, to the dynamic correction (k omega / w1)^2 ~ 1e-4)."""
    _, d1, _ = _quasi_static_run(10.0, flexible)
    _, d2, _ = _quasi_static_run(20.0, flexible)
    assert d2.min() / d1.min() == pytest.approx(4.0, rel=2e-3)
    assert d2.max() / d1.max() == pytest.approx(4.0, rel=2e-3)


def test_first_bending_frequency_is_euler_bernoulli() -> None:
    """Pinned-pinned, no rotary inertia: w1 = pi^2 sqrt(EI / rhoA) / l^2 for every link of the four-bar."""
    model = build_linkage_model(_scenario(), FlexibleLinks(rotary_inertia=False))
    assert [b.name for b in model.beams] == ["crank", "coupler", "rocker"]
    for b in model.beams:
        sec = b.section
        exact = (
            math.pi**2 * math.sqrt(sec.youngs_modulus * sec.second_moment / sec.mass_per_length) / b.length**2
        )
        assert b.first_bending_frequency == pytest.approx(exact, rel=1e-6), b.name


@pytest.mark.parametrize("rigid", ["crank", "coupler", "rocker"])
def test_a_rigid_link_is_the_limit_of_a_stiff_beam(rigid: str) -> None:
    """Ideal joints at 100 rad/s: a link as a rigid body (its rigid-body coordinates) and the same link as a beam of
    E = 1e16 Pa give the other links' midspan deflections within 0.5 % of their range (RMS 0.1 %) and the driving
    torque within 0.5 % of its range (measured: at most 0.2 %, RMS 0.05 %, shrinking as the beam's E grows: 1.4 % at
    1e14 Pa)."""
    others = tuple(n for n in ("crank", "coupler", "rocker") if n != rigid)
    sc = _scenario()
    base = {"clearance": False, "rotary_inertia": False}
    mixed = simulate_flexible(sc, links=FlexibleLinks(**base, flexible=others), revolutions=2.0)
    stiff = simulate_flexible(
        sc, links=FlexibleLinks(**base, link_youngs_modulus={rigid: 1e16}), revolutions=2.0
    )
    assert mixed.success and stiff.success
    s = mixed.steady
    for name in others:
        a, b = mixed.extras["midspan_deflections"][name][s], stiff.extras["midspan_deflections"][name][s]
        assert np.ptp(b) > 0.0
        assert np.max(np.abs(a - b)) < 5e-3 * np.ptp(b), name
        assert np.sqrt(np.mean((a - b) ** 2)) < 1e-3 * np.ptp(b), name
    assert not np.any(mixed.extras["midspan_deflections"][rigid])  # a rigid body does not bend
    ta, tb = mixed.driving_torque[s], stiff.driving_torque[s]
    assert np.max(np.abs(ta - tb)) < 5e-3 * np.ptp(tb)


@pytest.mark.parametrize(
    ("links", "scenario", "match"),
    [
        (
            FlexibleLinks(flexible=("slider",)),
            _scenario(),
            r"FlexibleLinks.flexible = \('slider',\).*allowed: ",
        ),
        (FlexibleLinks(flexible=()), _scenario(), "at least one link must be flexible"),
        (FlexibleLinks(link_elements={"ground": 3}), _scenario(), r"FlexibleLinks.link_elements.*allowed"),
        (FlexibleLinks(flexible=("crank",)), _scenario(), "two rigid links"),
        (FlexibleLinks(flexible=("crank",)), Scenario(), "slider-crank's flexible model"),
        (FlexibleLinks(), _scenario("O2"), "driver's pin"),
        (
            FlexibleLinks(),
            Scenario(
                mechanism=FB,
                counterweight=Counterweight(0.05, 0.0, 0.0),
                extra_counterweights=(Counterweight(0.02, 0.01, 0.0),),
            ),
            r"\['coupler'\] carry more than one counterweight",
        ),
    ],
    ids=[
        "unknown-body",
        "none-flexible",
        "unknown-override",
        "rigid-dyad",
        "slider-crank",
        "driver-pin",
        "cw",
    ],
)
def test_what_the_model_does_not_carry_is_refused_naming_it(
    links: FlexibleLinks, scenario: Scenario, match: str
) -> None:
    with pytest.raises(ValueError, match=match) as err:
        simulate_flexible(scenario, links=links, revolutions=2.0)
    assert "\n" not in str(err.value)


def test_flexible_links_validates_its_names() -> None:
    with pytest.raises(ValueError, match=r"FlexibleLinks.flexible .* distinct body names"):
        FlexibleLinks(flexible=("coupler", "coupler"))
    with pytest.raises(ValueError, match=r"FlexibleLinks.link_youngs_modulus\['rocker'\] = -1"):
        FlexibleLinks(link_youngs_modulus={"rocker": -1.0})


CW = Counterweight(mass=0.2, a=0.12, b=0.05, body="coupler")


@pytest.mark.parametrize("flexible", [None, ("crank", "rocker")], ids=["all", "rigid-coupler"])
def test_practically_rigid_links_with_a_counterweight_reproduce_the_rigid_four_bar(
    flexible: tuple[str, ...] | None,
) -> None:
    """E -> infinity with a 0.2 kg counterweight on the coupler (a = 0.12 m along it from its centre of mass:
    beyond B, on the host element's rigid arm; b = 0.05 m across it): the steady revolution's losses, largest
    contact force and peak impact force within 1 % of the rigid four-bar's with the same counterweight (measured:
    0.3 %, 0.5 %, 0.1 %), the free-flight fraction within 2 % (measured 1.0-1.8 %), the driving torque's RMS
    difference within 1 % of its range (measured 0.15 %)."""
    sc = Scenario(mechanism=FB, joint=ClearanceJoint(name="A"), counterweight=CW).with_omega(100.0)
    rigid_run = simulate_rigid(sc, revolutions=2.0)
    rigid = rigid_run.statistics
    res = simulate_flexible(sc, links=FlexibleLinks(**STIFF, flexible=flexible), revolutions=2.0)
    assert res.success, res.message
    st = res.statistics
    assert st.loss_events_per_rev == rigid.loss_events_per_rev > 0
    for name in ("max_contact_force", "peak_impact_force"):
        assert getattr(st, name) == pytest.approx(getattr(rigid, name), rel=0.01), name
    assert st.free_flight_fraction == pytest.approx(rigid.free_flight_fraction, rel=0.02)
    tau, tau_rigid = res.driving_torque[res.steady], rigid_run.driving_torque[res.steady]
    assert np.sqrt(np.mean((tau - tau_rigid) ** 2)) < 0.01 * np.ptp(tau_rigid)


@pytest.mark.parametrize(
    ("joint", "flexible"),
    [("A", ("rocker",)), ("B", ("coupler",)), ("O4", ("coupler",))],
    ids=["A-rigid-crank-and-coupler", "B-rigid-rocker", "O4-rigid-rocker"],
)
def test_reactions_of_rigid_links_give_the_nominal_torque_and_pin_force(
    joint: str, flexible: tuple[str, ...]
) -> None:
    """Ideal joints, E -> infinity, the counterweight on the coupler, 10 rad/s: the driving torque (a rigid crank's
    tip reaction, through the rigid coupler's rows when it is rigid too) and the force at the joint (the reaction
    of its tied coordinates, a rigid link's rows less its other end's axial force where no flexible link is at the
    joint) are the four-bar's nominal ones with that counterweight, within 1e-6 of their ranges (measured 2e-8)."""
    sc = Scenario(mechanism=FB, joint=ClearanceJoint(name=joint), counterweight=CW).with_omega(10.0)
    links = FlexibleLinks(**STIFF, clearance=False, flexible=flexible)
    res = simulate_flexible(sc, links=links, revolutions=2.0, samples_per_revolution=360)
    assert res.success, res.message
    s = res.steady
    nom = nominal_solution(FB, 10.0, res.crank_angle[s], (CW,))  # the closed form
    assert np.max(np.abs(res.driving_torque[s] - nom.driving_torque)) < 1e-6 * np.ptp(nom.driving_torque)
    force = nom.joint_forces[joint]
    assert np.max(np.abs(res.contact_force[s] - force)) < 1e-6 * np.max(np.abs(force))


def test_a_midspan_counterweight_adds_its_point_load_deflection() -> None:
    """Coupler flexible, ideal joints, 10 rad/s, a 0.1 kg counterweight at its midpoint (a = b = 0): the coupler is a
    simply supported beam under its own linear inertia load and the counterweight's point load ``-m a_y(l/2)`` at
    midspan, so its midspan deflection relative to the chord is ``-(5 rhoA l / 384 + m / 48) a_y(l/2) l^3 / EI``
    with ``a_y(l/2)`` from the closed-form kinematics with the counterweight: within 0.3 % of its amplitude."""
    cw = Counterweight(mass=0.1, a=0.0, b=0.0, body="coupler")
    sc = Scenario(mechanism=FB, joint=ClearanceJoint(name="A"), counterweight=cw).with_omega(10.0)
    links = FlexibleLinks(clearance=False, rotary_inertia=False, flexible=("coupler",))
    res = simulate_flexible(sc, links=links, revolutions=2.0, samples_per_revolution=360)
    assert res.success, res.message
    s = res.steady
    nom = nominal_solution(FB, 10.0, res.crank_angle[s], (cw,))
    phi = nom.poses[:, 1, 2]
    acc = nom.com_acceleration[:, 1]  # the midpoint: the centre of mass, the counterweight being on it
    a_y = -np.sin(phi) * acc[:, 0] + np.cos(phi) * acc[:, 1]
    beam = build_linkage_model(sc, links).beams[1]
    sec, length = beam.section, beam.length
    ei = sec.youngs_modulus * sec.second_moment
    static = -(5.0 * sec.mass_per_length * length / 384.0 + cw.mass / 48.0) * a_y * length**3 / ei
    bare = -5.0 * sec.mass_per_length * length / 384.0 * a_y * length**3 / ei
    defl = res.extras["midspan_deflection"][s]
    amplitude = np.max(np.abs(static))
    assert np.max(np.abs(static - bare)) > 0.3 * amplitude  # the counterweight: a third of the deflection
    assert np.max(np.abs(defl - static)) < 3e-3 * amplitude
