"""The flexible slider-crank's result: histories evaluated on first read equal the eager kernel route, the model
shared by the runs of one design is not changed by a caller, and the midspan deflection equals its full form."""

from __future__ import annotations

import numpy as np
import pytest

from clearance_env import flexible as fx
from clearance_env.params import Scenario

SHORT = {"revolutions": 1.5, "transient_revolutions": 0.5, "samples_per_revolution": 720}


def test_reactions_read_on_demand_equal_the_eager_kernel_route(
    paper: Scenario, monkeypatch: pytest.MonkeyPatch
) -> None:
    """With a clearance joint the driving torque and the guide force are computed when first read; they must be
    the numbers the kernel's eager pass (:func:`clearance_env.flexible._flexible_reactions`) gives for the run's
    own sample states, bit for bit (the same compiled code on the same inputs)."""
    captured = {}
    start = fx._flexible_start

    def spy(model, cp, run, t_out, state, acc):  # type: ignore[no-untyped-def]
        ks = start(model, cp, run, t_out, state, acc)
        captured.update(model=model, t_out=t_out, state=ks)
        return ks

    monkeypatch.setattr(fx, "_flexible_start", spy)
    res = fx.simulate_flexible(paper, **SHORT)
    assert res.success
    fx._flexible_reactions(captured["model"], captured["t_out"], captured["state"])
    out_r = captured["state"][6][5][: res.t.size]
    np.testing.assert_array_equal(res.driving_torque, out_r[:, 0])
    np.testing.assert_array_equal(res.slider_force, out_r[:, 1])
    assert np.ptp(res.driving_torque) > 1.0  # a real torque history, not the buffer's zeros


def test_a_caller_changing_a_returned_model_does_not_change_later_runs(paper: Scenario) -> None:
    """Runs of one design share the built model; each result holds its own copy, so writing into one (here: the
    coupler's mass matrix doubled) leaves the next run's contact force as it was."""
    first = fx.simulate_flexible(paper, **SHORT)
    first.extras["model"].coupler[0][...] *= 2.0
    second = fx.simulate_flexible(paper, **SHORT)
    assert second.extras["model"] is not first.extras["model"]
    np.testing.assert_array_equal(first.normal_force, second.normal_force)
    np.testing.assert_array_equal(second.extras["model"].coupler[0], 0.5 * first.extras["model"].coupler[0])


def _midspan_full_form(
    scenario: Scenario, model: fx.FlexibleModel, t: np.ndarray, u: np.ndarray
) -> np.ndarray:
    """Every coupler DOF in its frame (pairs rotated back, a reduced link expanded), then the field at l3/2."""
    mech = scenario.mechanism
    sphi = (mech.offset - mech.crank_length * np.sin(scenario.omega * t)) / mech.coupler_length
    cphi = np.sqrt(1.0 - sphi**2)
    local = np.zeros((t.size, model.coupler_map.size))
    for i, r in enumerate(model.coupler_map):
        if r >= 0:
            local[:, i] = u[:, r]
    for a, b in model.coupler_pairs:
        gx, gy = local[:, a].copy(), local[:, b].copy()
        local[:, a] = cphi * gx + sphi * gy
        local[:, b] = -sphi * gx + cphi * gy
    if model.coupler_basis is not None:
        local = model.coupler_basis.expand(local)
    mid = model.coupler_mesh.interpolate(local, [0.5 * mech.coupler_length])[:, 0, 1]
    end = model.coupler_mesh.n_dofs - 4
    return mid - 0.5 * (local[:, 1] + local[:, end + 1])


@pytest.mark.parametrize("links", [fx.FlexibleLinks(), fx.FlexibleLinks(modes=2)], ids=["full", "modes=2"])
def test_midspan_deflection_equals_its_full_form(paper: Scenario, links: fx.FlexibleLinks) -> None:
    """The reported deflection forms only the DOFs it reads; it must equal forming them all."""
    res = fx.simulate_flexible(paper, links=links, **SHORT)
    ref = _midspan_full_form(paper, res.extras["model"], res.t, res.extras["dofs"])
    assert np.abs(ref).max() > 1e-7  # the coupler bends by micrometres
    np.testing.assert_allclose(
        res.extras["midspan_deflection"], ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max()
    )


@pytest.mark.parametrize("names", [("A", "B"), ("B",)])
def test_several_joint_reactions_read_on_demand_equal_the_eager_pass(
    paper: Scenario, names: tuple[str, ...]
) -> None:
    """The several-joint model (:mod:`clearance_env.flexible_multi`) computes the driving torque and the guide force
    when first read. They must equal, bit for bit, the eager per-sample evaluation it ran before (the reactions of
    :func:`clearance_env.flexible._reactions_at_into`, fresh geometric coefficients at each sample) on the run's own
    sample states; also through :func:`clearance_env.flexible.simulate_flexible` with ``extra_joints``. ``("B",)``
    keeps A an ideal pin (the kernel model without a joint, whose pin force the on-demand pass also writes)."""
    import dataclasses

    from clearance_env.flexible_multi import simulate_flexible_multi

    joints = tuple(dataclasses.replace(paper.joint, name=n) for n in names)
    res = simulate_flexible_multi(paper, joints, **SHORT)
    assert res.status == 0
    kmodel = fx.kernel_model(paper, res.extras["model"].model)
    u, v, a = res.extras["dofs"], res.extras["velocities"], res.extras["accelerations"]
    nmax = max(kmodel.crank.mass.shape[0], kmodel.coupler.mass.shape[0])
    eager = np.zeros((res.t.size, 2))
    for k in range(res.t.size):
        pw_crank = np.zeros(kmodel.crank.geometric_values.shape[0])
        pw_coupler = np.zeros(kmodel.coupler.geometric_values.shape[0])
        torque, guide, _fx, _fy = fx._reactions_at_into(
            res.t[k], kmodel, u[k], v[k], a[k], np.zeros((3, nmax)), pw_crank, pw_coupler
        )
        eager[k] = torque, guide
    np.testing.assert_array_equal(res.driving_torque, eager[:, 0])
    np.testing.assert_array_equal(res.slider_force, eager[:, 1])
    assert res.driving_torque is res.driving_torque  # evaluated once, then kept
    assert np.ptp(res.driving_torque) > 1.0 and np.ptp(res.slider_force) > 1.0  # real histories, not zeros
    if len(joints) > 1:
        via = fx.simulate_flexible(
            dataclasses.replace(paper, joint=joints[0], extra_joints=joints[1:]), **SHORT
        )
        np.testing.assert_array_equal(via.driving_torque, eager[:, 0])
        np.testing.assert_array_equal(via.slider_force, eager[:, 1])
