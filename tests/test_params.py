"""Validation of the parameter dataclasses: every invalid value raises a ValueError naming it."""

from __future__ import annotations

import dataclasses
import math

import pytest

from clearance_env.params import (
    ClearanceJoint,
    ContactModel,
    Counterweight,
    OperatingConditions,
    Scenario,
    SliderCrank,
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
