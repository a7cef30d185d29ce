"""The integrators' public ``error_scale`` option: ``"contact"`` is the default error control unchanged,
``"clearance"`` the earlier one (errors against the clearance e), which the tolerance study compares with."""

from __future__ import annotations

import math

import numpy as np
import pytest

from clearance_env import flexible, rigid
from clearance_env.flexible import FlexibleOptions, simulate_flexible
from clearance_env.params import Scenario, preset
from clearance_env.rigid import IntegratorOptions, simulate_rigid


def _earlier_rigid_tolerances(scenario, contact, effective_mass, rtol, reference_force=None, *_):  # type: ignore[no-untyped-def]
    """The earlier rigid error control, as the tolerance study re-created it by patching ``rigid._tolerances``."""
    e = scenario.clearance
    k_lin = (
        contact.stiffness * (0.1 * e) ** (contact.exponent - 1.0)
        if contact.law == "ln"
        else contact.stiffness
    )
    w = max(math.sqrt(k_lin / effective_mass), scenario.omega)
    return np.full(4, rtol), np.array([rtol * e, rtol * e, rtol * e * w, rtol * e * w]), w


def _same_run(a, b) -> bool:  # type: ignore[no-untyped-def]
    return (
        a.statistics == b.statistics
        and a.nsteps == b.nsteps
        and np.array_equal(a.event_times, b.event_times)
        and np.array_equal(a.contact_force, b.contact_force)
    )


@pytest.mark.parametrize(
    "scenario",
    [preset("paper").with_contact(stiffness=1e10), preset("paper").with_contact(law="ln", stiffness=1e11)],
    ids=["kv-stiff", "ln"],
)
def test_rigid_clearance_scale_is_the_earlier_control(
    scenario: Scenario, monkeypatch: pytest.MonkeyPatch
) -> None:
    kw = dict(revolutions=2.0, transient_revolutions=1.0, samples_per_revolution=90)
    by_option = simulate_rigid(scenario, options=IntegratorOptions(error_scale="clearance"), **kw)
    default = simulate_rigid(scenario, **kw)
    assert _same_run(
        default, simulate_rigid(scenario, options=IntegratorOptions(error_scale="contact"), **kw)
    )
    monkeypatch.setattr(rigid, "_tolerances", _earlier_rigid_tolerances)
    patched = simulate_rigid(scenario, **kw)
    assert _same_run(by_option, patched)
    # d_ref << e at this stiff contact: the contact scale is the tighter control (more steps)
    assert default.nsteps > by_option.nsteps


def test_flexible_clearance_scale_is_the_earlier_control(monkeypatch: pytest.MonkeyPatch) -> None:
    sc = preset("paper").with_contact(stiffness=1e10)
    kw = dict(revolutions=1.5, transient_revolutions=0.5, samples_per_revolution=90)
    by_option = simulate_flexible(sc, options=FlexibleOptions(error_scale="clearance"), **kw)
    default = simulate_flexible(sc, **kw)
    monkeypatch.setattr(flexible, "_joint_error_scale", lambda scenario, *args: scenario.clearance)
    patched = simulate_flexible(sc, **kw)
    assert _same_run(by_option, patched) and not _same_run(by_option, default)


@pytest.mark.parametrize("cls", [IntegratorOptions, FlexibleOptions])
def test_bad_error_scale_is_refused(cls: type) -> None:
    with pytest.raises(
        ValueError, match=rf"{cls.__name__}.error_scale = 'e' must be one of \('contact', 'clearance'\)"
    ):
        cls(error_scale="e")
