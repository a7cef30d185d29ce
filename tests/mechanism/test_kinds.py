"""The registry of named mechanism types agrees with the mechanisms it builds (every registered type)."""

from __future__ import annotations

from dataclasses import asdict, replace

import numpy as np
import pytest

from clearance_env.mechanism.kinds import MechanismType, get, mechanism_types, register, type_name
from clearance_env.params import Counterweight, Scenario, _mechanism_info
from clearance_env.robust.mechanism_file import BODIES, MECHANISM_KEYS, MECHANISM_TYPES, REVOLUTE_JOINTS

TYPES = list(mechanism_types().values())


def test_the_file_tables_are_the_registry() -> None:
    assert MECHANISM_TYPES[:2] == ("slider-crank", "four-bar")  # the default type first (messages list it so)
    assert MECHANISM_TYPES == tuple(e.name for e in TYPES)
    for e in TYPES:
        assert MECHANISM_KEYS[e.name] == {k: v.help for k, v in e.keys.items()}
        assert BODIES[e.name] == e.bodies and REVOLUTE_JOINTS[e.name] == e.revolute_joints


@pytest.mark.parametrize("entry", TYPES, ids=[e.name for e in TYPES])
def test_each_type_lists_the_bodies_and_joints_of_the_mechanism_it_builds(entry: MechanismType) -> None:
    mechanism = entry.mechanism()
    info = _mechanism_info(mechanism)
    assert info is not None
    assert set(info.bodies) == set(entry.bodies)
    assert info.revolute_joints == entry.revolute_joints
    assert set(entry.keys) <= set(asdict(entry.default())) and set(entry.required) <= set(entry.keys)
    assert entry.design_body in entry.bodies
    Scenario(mechanism=mechanism, counterweight=Counterweight(body=entry.design_body))  # validates
    assert type_name(entry.default()) == entry.name


@pytest.mark.parametrize("entry", TYPES, ids=[e.name for e in TYPES])
def test_each_default_assembles_over_the_whole_revolution(entry: MechanismType) -> None:
    judged = entry.assembly(asdict(entry.default()), np.radians(np.arange(3600) * 0.1))
    assert judged is not None and bool(judged[0].all())


def test_a_name_is_registered_once() -> None:
    entry = get("four-bar")
    assert entry is not None and register(entry) is entry  # re-registering the same entry is harmless
    with pytest.raises(ValueError, match="'four-bar' is already registered"):
        register(replace(entry, order=7))
