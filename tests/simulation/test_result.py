"""Deferred result arrays: computed once on first read, identical to the eager value, picklable, still frozen."""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest

from clearance_env.simulation.result import Deferred

CALLS: list[int] = []


def _torque(n: int) -> np.ndarray:
    CALLS.append(n)
    return np.arange(float(n))


def _result(torque: object) -> object:
    from clearance_env import preset
    from clearance_env.rigid import simulate_rigid

    r = simulate_rigid(preset("paper"), revolutions=2.0, samples_per_revolution=8)
    return dataclasses.replace(r, driving_torque=torque)


def test_a_deferred_field_is_computed_once_when_first_read() -> None:
    CALLS.clear()
    r = _result(Deferred(_torque, (17,)))
    assert CALLS == []  # not at construction
    first = r.driving_torque
    assert CALLS == [17] and np.array_equal(first, np.arange(17.0))
    assert r.driving_torque is first and CALLS == [17]  # cached
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.driving_torque = np.zeros(3)  # type: ignore[misc]


def test_a_deferred_field_survives_pickling_and_equals_the_eager_result() -> None:
    CALLS.clear()
    lazy = pickle.loads(pickle.dumps(_result(Deferred(_torque, (5,)))))
    eager = _result(np.arange(5.0))
    assert np.array_equal(lazy.driving_torque, eager.driving_torque)
    assert np.array_equal(lazy.slider_force, eager.slider_force)


def test_the_rigid_simulator_defers_only_the_derived_histories() -> None:
    """Statistics and sampled states are ready; the sampled contact forces, torque, guide force and penetration wait
    for their first read, and the forces then read are the contact law's at the sampled states."""
    from clearance_env import preset
    from clearance_env.contact import contact_force
    from clearance_env.rigid import simulate_rigid

    r = simulate_rigid(preset("paper"), revolutions=2.0, samples_per_revolution=90)
    assert isinstance(r.__dict__["driving_torque"], Deferred) and isinstance(
        r.__dict__["slider_force"], Deferred
    )
    assert isinstance(r.__dict__["journal_offset"], np.ndarray)
    assert isinstance(r.__dict__["normal_force"], Deferred) and isinstance(
        r.__dict__["contact_force"], Deferred
    )
    cp = r.extras["contact"].params
    x, xd = r.journal_offset, r.extras["journal_offset_rate"]
    law = np.array(
        [
            contact_force(x[i, 0], x[i, 1], xd[i, 0], xd[i, 1], cp, 0.0, bool(r.in_contact[i]), 0.0)
            for i in range(r.t.size)
        ]
    )  # Kelvin-Voigt: no impact velocity; frictionless: no rotation slip
    assert r.in_contact.any() and not r.in_contact.all()
    np.testing.assert_array_equal(r.normal_force, law[:, 2])
    np.testing.assert_array_equal(r.contact_force, law[:, :2])
    assert r.slider_force.shape == r.t.shape and isinstance(r.__dict__["slider_force"], np.ndarray)
