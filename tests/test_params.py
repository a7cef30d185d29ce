"""Validation of the parameter dataclasses: every invalid value raises a ValueError naming it."""

from __future__ import annotations

import dataclasses
import math

import pytest

from clearance_env.mechanism.factories import four_bar_linkage, slider_crank_linkage
from clearance_env.params import (
    ClearanceJoint,
    ContactModel,
    Counterweight,
    FourBar,
    OperatingConditions,
    Scenario,
    SliderCrank,
    _assembly_gaps,
    _mechanism_info,
    preset,
)


def test_paper_preset_matches_design_section_1() -> None:
    sc = preset("paper")
    m = sc.mechanism
    assert (m.crank_length, m.coupler_length, m.offset) == (0.051, 0.152, 0.051)
    assert (m.crank_mass, m.coupler_mass, m.slider_mass) == (0.114, 0.341, 0.341)
    assert math.isclose(m.coupler_inertia, 0.341 * 0.152**2 / 12)
    assert math.isclose(m.crank_inertia, 0.114 * 0.051**2 / 12)
    assert sc.clearance == 5e-5 and sc.omega == 100.0
    assert sc.joint.contact.law == "kv" and sc.joint.contact.stiffness == 1e8
    assert sc.joint.contact.damping_ratio == 0.1
    assert sc.counterweight.balancing_inertia == 0.0


def test_frozen() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        preset().mechanism.crank_length = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    "name",
    [
        "crank_length",
        "coupler_length",
        "crank_mass",
        "coupler_mass",
        "slider_mass",
        "crank_inertia",
        "coupler_inertia",
    ],
)
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_mechanism_positive_fields(name: str, bad: float) -> None:
    with pytest.raises(ValueError, match=name):
        SliderCrank(**{name: bad})


@pytest.mark.parametrize("bad", [math.nan, -math.inf])
def test_offset_finite(bad: float) -> None:
    with pytest.raises(ValueError, match="offset"):
        SliderCrank(offset=bad)


@pytest.mark.parametrize(
    "kwargs", [dict(offset=0.11), dict(offset=-0.11), dict(crank_length=0.101), dict(coupler_length=0.102)]
)
def test_geometry_that_cannot_assemble(kwargs: dict) -> None:
    with pytest.raises(ValueError, match="cannot assemble"):
        SliderCrank(**kwargs)


def test_negative_offset_assembles() -> None:
    assert SliderCrank(offset=-0.05).offset == -0.05


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        (dict(mass=-0.1), "mass"),
        (dict(mass=math.nan), "mass"),
        (dict(a=math.inf), "a"),
        (dict(b=math.nan), "b"),
    ],
)
def test_counterweight(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=rf"Counterweight\.{field}"):
        Counterweight(**kwargs)


@pytest.mark.parametrize("bad", [0.0, -5e-5, math.nan, math.inf])
def test_clearance_positive(bad: float) -> None:
    with pytest.raises(ValueError, match="clearance"):
        ClearanceJoint(clearance=bad)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        (dict(law="hertz"), "law"),
        (dict(stiffness=0.0), "stiffness"),
        (dict(stiffness=math.nan), "stiffness"),
        (dict(damping_ratio=-0.1), "damping_ratio"),
        (dict(damping=-1.0), "damping"),
        (dict(restitution=0.0), "restitution"),
        (dict(restitution=1.5), "restitution"),
        (dict(exponent=0.5), "exponent"),
    ],
)
def test_contact_model(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=rf"ContactModel\.{field}"):
        ContactModel(**kwargs)


def test_contact_defaults_by_law() -> None:
    assert ContactModel().stiffness == 1e8
    assert ContactModel(law="ln").stiffness == 1e11


@pytest.mark.parametrize("bad", [0.0, -100.0, math.nan])
def test_omega_positive(bad: float) -> None:
    with pytest.raises(ValueError, match="omega"):
        OperatingConditions(omega=bad)


def test_scenario_types_and_copies() -> None:
    with pytest.raises(ValueError, match="mechanism"):
        Scenario(mechanism="paper")  # type: ignore[arg-type]
    sc = (
        preset().with_design(0.1, 0.01, -0.02).with_omega(50).with_clearance(1e-4).with_contact(stiffness=1e9)
    )
    assert (sc.counterweight.mass, sc.omega, sc.clearance, sc.joint.contact.stiffness) == (0.1, 50, 1e-4, 1e9)
    with pytest.raises(ValueError, match="preset"):
        preset("nope")


# --- the four-bar and the generalized counterweights / clearance joint ------------------------------------------


def test_four_bar_defaults_are_the_example_mechanism() -> None:
    fb = FourBar()
    assert (fb.crank_length, fb.coupler_length, fb.rocker_length, fb.ground_length) == (
        0.051,
        0.152,
        0.127,
        0.14,
    )
    assert (fb.crank_mass, fb.coupler_mass, fb.rocker_mass) == (0.114, 0.341, 0.285)
    assert math.isclose(fb.rocker_inertia, 0.285 * 0.127**2 / 12)
    assert fb.coupler_com == (0.076, 0.0) and fb.rocker_com == (0.0635, 0.0) and fb.branch == "open"


def test_four_bar_transmission_angle_closed_form_against_a_dense_sweep() -> None:
    """The extremes at theta = 0 and pi (closed form) bound the transmission angle sampled over a revolution."""
    fb = FourBar()
    l2, l3, l4, l1 = fb.crank_length, fb.coupler_length, fb.rocker_length, fb.ground_length
    mus = []
    for k in range(3601):
        th = 2 * math.pi * k / 3600
        d2 = l1 * l1 + l2 * l2 - 2 * l1 * l2 * math.cos(th)
        mus.append(math.acos((l3 * l3 + l4 * l4 - d2) / (2 * l3 * l4)))
    lo, hi = fb.transmission_angle_range
    assert math.isclose(min(mus), lo, rel_tol=1e-12) and math.isclose(max(mus), hi, rel_tol=1e-12)
    assert math.degrees(lo) == pytest.approx(35.80395, abs=1e-4)  # acos(0.031312 / 0.038608)


@pytest.mark.parametrize(
    ("kwargs", "reason"),
    [
        # non-Grashof with the crank longest: no assembly for theta in (109, 251) deg
        (
            dict(crank_length=0.2),
            r"non-Grashof.*cannot assemble at crank angles \(109, 251\) deg, so the crank cannot",
        ),
        # non-Grashof, short ground: the diagonal is too short near theta = 0
        (dict(ground_length=0.03), r"non-Grashof.*cannot assemble at crank angles \(-19\.97, 19\.97\) deg"),
        (dict(ground_length=0.3), r"non-Grashof.*\(61\.16, 298\.8\) deg, so the crank cannot be driven"),
        # Grashof with the rocker shortest (a rocker-crank): the crank only oscillates
        (
            dict(crank_length=0.13, rocker_length=0.05),
            r"the rocker is the shortest link, not the crank.*\) deg and \(",
        ),
        # Grashof with the ground shortest: a double crank, which assembles everywhere but is not supported
        (
            dict(ground_length=0.02, coupler_length=0.06, rocker_length=0.05),
            r"the ground is the shortest link, not the crank \(a double crank\).*only crank-rockers are supported",
        ),
    ],
)
def test_four_bar_refuses_what_is_not_a_crank_rocker(kwargs: dict, reason: str) -> None:
    with pytest.raises(
        ValueError, match=rf"FourBar is not a crank-rocker \(Grashof s \+ l <= p \+ q .*{reason}"
    ):
        FourBar(**kwargs)


def test_assembly_gaps_against_the_two_circle_closure() -> None:
    """Inside a reported gap the circles |B - A| = l3, |B - O4| = l4 do not meet; just outside they do."""
    l2, l3, l4, l1 = 0.13, 0.152, 0.05, 0.14
    gaps = _assembly_gaps(l2, l3, l4, l1)
    assert len(gaps) == 2

    def meets(theta_deg: float) -> bool:
        th = math.radians(theta_deg)
        d = math.hypot(l1 - l2 * math.cos(th), l2 * math.sin(th))
        return abs(l3 - l4) <= d <= l3 + l4

    for a, b in gaps:
        assert not meets(0.5 * (a + b)) and not meets(a + 1e-6) and not meets(b - 1e-6)
        assert meets(a - 1e-6) and meets(b + 1e-6)


@pytest.mark.parametrize(
    ("kwargs", "angle"),
    [
        # p + q - (s + l) = 0.001 m: the rocker nearly folds onto the coupler at theta = 180 deg (mu ~ 169 deg)
        (dict(rocker_length=0.1, ground_length=0.2), "180"),
        # the change point itself, s + l = p + q: mu = 180 deg at theta = 180 deg
        (dict(rocker_length=0.101, ground_length=0.2), "180"),
        # a short ground: d(0) = l1 - l2 = 0.03 m near l3 - l4 = 0.025 m, mu ~ 6.8 deg at theta = 0
        (dict(ground_length=0.081), "0"),
    ],
)
def test_four_bar_refuses_a_near_toggle_naming_the_crank_angle(kwargs: dict, angle: str) -> None:
    with pytest.raises(ValueError, match=rf"toggle .* at crank angle {angle} deg the transmission angle"):
        FourBar(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        (dict(rocker_length=0.0), "rocker_length"),
        (dict(ground_length=math.nan), "ground_length"),
        (dict(rocker_mass=-1.0), "rocker_mass"),
        (dict(rocker_inertia=0.0), "rocker_inertia"),
        (dict(coupler_com=(math.inf, 0.0)), r"coupler_com\[0\]"),
        (dict(crank_com=3.0), "crank_com"),
        (dict(branch="up"), "branch"),
    ],
)
def test_four_bar_fields(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=rf"FourBar\.{field}"):
        FourBar(**kwargs)


def test_scenario_with_a_four_bar_counterweights_and_joint() -> None:
    extra = Counterweight(0.05, 0.01, 0.0, body="rocker")
    sc = Scenario(mechanism=FourBar(), joint=ClearanceJoint(name="O4"), extra_counterweights=[extra])
    assert sc.counterweights == (Counterweight(), extra) and isinstance(sc.extra_counterweights, tuple)
    assert sc.with_design(0.1, 0.02, 0.0).counterweights[0] == Counterweight(0.1, 0.02, 0.0, body="coupler")
    # the mass bound scales with coupler + rocker, the arm bound with the carrying body's length
    with pytest.raises(ValueError, match=r"Counterweight\.mass = 70\.0 must lie in \[0, 62\.6\] kg"):
        Scenario(mechanism=FourBar(), counterweight=Counterweight(70.0))
    with pytest.raises(ValueError, match=r"extra_counterweights\[0\]\.a = 1\.3 .* \(10 x rocker length\)"):
        Scenario(mechanism=FourBar(), extra_counterweights=(Counterweight(0.1, 1.3, body="rocker"),))
    assert Scenario(mechanism=FourBar(), extra_counterweights=(Counterweight(0.1, 1.2, body="rocker"),))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(joint=ClearanceJoint(name="O4")), r"ClearanceJoint\.name = 'O4' is not a revolute joint"),
        (
            dict(counterweight=Counterweight(body="rocker")),
            r"Counterweight\.body = 'rocker' is not a moving body",
        ),
        (dict(extra_counterweights=(1.0,)), r"Scenario\.extra_counterweights"),
        (dict(mechanism=FourBar, joint=ClearanceJoint()), r"Scenario\.mechanism"),
    ],
)
def test_scenario_refusals_on_the_slider_crank(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        Scenario(**kwargs)


def test_slider_crank_counterweight_messages_unchanged() -> None:
    with pytest.raises(ValueError, match=r"\(100 x \(coupler mass \+ slider mass\)\)"):
        Scenario(counterweight=Counterweight(100.0))
    with pytest.raises(ValueError, match=r"\(10 x coupler length\)"):
        Scenario(counterweight=Counterweight(0.1, 2.0))
    assert Scenario(counterweight=Counterweight(0.1, 1.0, body="slider")).counterweights[0].body == "slider"


def test_scenario_accepts_a_general_linkage_with_the_same_bounds() -> None:
    """A Linkage description gets the bounds of the mechanism it describes: the four-bar's and the slider-crank's
    factories give the moving bodies, revolute joints and mass scale of FourBar and SliderCrank."""
    for mech, linkage in (
        (FourBar(), four_bar_linkage(FourBar())),
        (SliderCrank(), slider_crank_linkage(SliderCrank())),
    ):
        a, b = _mechanism_info(mech), _mechanism_info(linkage)
        assert b is not None and a is not None
        assert b.bodies == pytest.approx(a.bodies, rel=1e-15) and b.revolute_joints == a.revolute_joints
        assert b.mass_scale == pytest.approx(a.mass_scale, rel=1e-15)
    linkage = four_bar_linkage(FourBar())
    sc = Scenario(
        mechanism=linkage,
        joint=ClearanceJoint(name="B"),
        extra_counterweights=(Counterweight(body="rocker"),),
    )
    assert sc.mechanism is linkage
    with pytest.raises(
        ValueError, match=r"ClearanceJoint\.name = 'C' is not a revolute joint of the Linkage"
    ):
        Scenario(mechanism=linkage, joint=ClearanceJoint(name="C"))
    with pytest.raises(
        ValueError, match=r"Counterweight\.body = 'slider' is not a moving body of the Linkage"
    ):
        Scenario(mechanism=linkage, counterweight=Counterweight(body="slider"))
