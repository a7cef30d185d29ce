"""Counterweights on the crank of the flexible-link model (:mod:`clearance_env.flexible`): the rigid limit, the
crank's d'Alembert load against the rigid nominal analysis, and no change without them."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from clearance_env.flexible import FlexibleLinks, FlexibleOptions, build_flexible_model, simulate_flexible
from clearance_env.mechanism.analysis import nominal_solution
from clearance_env.params import Counterweight, Scenario
from clearance_env.rigid import simulate_rigid

STIFF = 207e9 * 1e4  # "E -> infinity", as in tests/test_flexible.py

# crank length 0.051 m, centre of mass at 0.0255 m: stations x_c = 0.0255 + a from O
ON_SPAN = Counterweight(0.12, 0.012, 0.02, body="crank")  # x_c = 0.0375 m, inside the second element
BEYOND_TIP = Counterweight(0.05, 0.045, -0.01, body="crank")  # x_c = 0.0705 m, on an arm from the tip
BEYOND_O = Counterweight(0.2, -0.09, 0.01, body="crank")  # x_c = -0.0645 m, on an arm from the clamp


def with_crank_counterweights(sc: Scenario, *cws: Counterweight) -> Scenario:
    return replace(sc, extra_counterweights=tuple(cws))


def steady(res, omega: float) -> np.ndarray:
    return res.t >= res.t[-1] - 2 * np.pi / omega - 1e-12


def test_rigid_limit_with_crank_counterweights_is_the_rigid_model(designs: dict[str, Scenario]) -> None:
    """With practically rigid links, counterweights on the crank (on its span, beyond its tip, beyond O) leave the
    contact force at A that of the rigid model (the crank's motion is prescribed): within 1 %."""
    sc = with_crank_counterweights(designs["margin-1.4"], ON_SPAN, BEYOND_TIP, BEYOND_O)
    rigid_run = simulate_rigid(sc)
    flex_run = simulate_flexible(
        sc,
        links=FlexibleLinks(youngs_modulus=STIFF, rotary_inertia=False),
        options=FlexibleOptions(rtol=1e-5),
    )
    rigid, flex = rigid_run.statistics, flex_run.statistics
    assert flex.loss_events_per_rev == rigid.loss_events_per_rev == 0
    assert flex.min_contact_force == pytest.approx(rigid.min_contact_force, rel=0.01)
    assert flex.max_contact_force == pytest.approx(rigid.max_contact_force, rel=0.01)
    rms = [
        np.sqrt(np.mean(np.sum(r.contact_force[steady(r, sc.omega)] ** 2, axis=1)))
        for r in (rigid_run, flex_run)
    ]
    assert rms[1] == pytest.approx(rms[0], rel=0.01)


def test_crank_load_is_the_rigid_centripetal_load(paper: Scenario) -> None:
    """The crank's d'Alembert load in its frame (``omega^2 H0``: its rigid motion is a rotation about O) changes
    by ``m omega^2 (x_c, b)`` per counterweight, summed over every node (the clamp at O included): the change of the
    reaction at O of the rigid nominal analysis (:func:`nominal_solution`), which a counterweight beyond O (on the
    clamp's arm) and the others must give alike."""
    cws = (ON_SPAN, BEYOND_TIP, BEYOND_O)
    bare = build_flexible_model(paper)
    loaded = build_flexible_model(with_crank_counterweights(paper, *cws))
    dh0 = loaded.crank[5] - bare.crank[5]  # H0: load per unit gamma'^2, link frame
    w2 = paper.omega**2
    load = w2 * np.array([dh0[0::4].sum(), dh0[1::4].sum()])  # crank frame (x along O -> A)
    # rigid nominal analysis at theta = 0 (crank frame = fixed frame there): reaction on the crank at O
    mech = paper.mechanism
    r0 = nominal_solution(mech, paper.omega, [0.0], (paper.counterweight,)).joint_forces["O2"][0]
    r1 = nominal_solution(mech, paper.omega, [0.0], (paper.counterweight, *cws)).joint_forces["O2"][0]
    # the ground must pull the counterweights toward O: the reaction change balances their d'Alembert load
    np.testing.assert_allclose(r1 - r0, -load, rtol=1e-9, atol=1e-9 * np.abs(load).max())
    expected = sum(c.mass * w2 * np.array([0.5 * mech.crank_length + c.a, c.b]) for c in cws)
    np.testing.assert_allclose(load, expected, rtol=1e-12)
    # mass: each counterweight adds its mass to a rigid translation of the crank's nodes
    rigid_x = np.zeros(loaded.crank_mesh.n_dofs)
    rigid_x[0::4] = 1.0
    dm = rigid_x @ (loaded.crank[3] - bare.crank[3]) @ rigid_x
    assert dm == pytest.approx(sum(c.mass for c in cws), rel=1e-12)


@pytest.mark.parametrize("cw", [ON_SPAN, BEYOND_TIP], ids=["on-span", "beyond-tip"])
def test_rigid_rotation_costs_no_centrifugal_energy(paper: Scenario, cw: Counterweight) -> None:
    """A small rigid rotation of the crank about O does not change the counterweight's distance to O: its
    geometric stiffness (the load ``m omega^2 x_c`` inboard of it plus its arm, eq. 19b) and its centrifugal
    softening ``-omega^2 M_t`` cancel on that displacement, ``u^T (W - M_t) u = 0`` per unit omega^2, each of them
    being ``m (x_c^2 + b^2) theta^2``."""
    bare = build_flexible_model(paper)
    model = build_flexible_model(with_crank_counterweights(paper, cw))
    n = model.crank_mesh.n_dofs
    nodes = model.crank_mesh.nodes
    u = np.zeros(n)
    u[1::4] = nodes  # u_y = theta x, slope theta = 1, no axial displacement or curvature
    u[2::4] = 1.0
    ij, wv = model.crank[7], model.crank[8]
    w = np.zeros((n, n))
    w[ij[:, 0], ij[:, 1]] = wv[3]  # the counterweights' matrix per unit omega^2
    dmt = model.crank[3] - bare.crank[3]
    r2 = (0.5 * paper.mechanism.crank_length + cw.a) ** 2 + cw.b**2
    assert u @ w @ u == pytest.approx(cw.mass * r2, rel=1e-12)
    assert u @ dmt @ u == pytest.approx(cw.mass * r2, rel=1e-12)


def test_ideal_joints_driving_torque_and_pin_force_with_crank_counterweights(paper: Scenario) -> None:
    """Ideal joints, practically rigid links: with counterweights on the crank (whose centripetal loads pass
    through O) the driving torque and the pin force at A stay those of the rigid nominal analysis with the same
    counterweights (within 1 % of their ranges); a wrong moment arm of the counterweight's load would add
    ``m omega^2 (x_c b - b x_c)``-type terms of several N m."""
    cws = (ON_SPAN, BEYOND_TIP)
    sc = with_crank_counterweights(paper, *cws)
    r = simulate_flexible(
        sc, links=FlexibleLinks(clearance=False, youngs_modulus=STIFF, rotary_inertia=False), revolutions=2.0
    )
    assert r.status == 0
    m = steady(r, paper.omega)
    ns = nominal_solution(paper.mechanism, paper.omega, r.crank_angle[m], (paper.counterweight, *cws))
    torque, pin = ns.driving_torque, ns.joint_forces["A"]
    assert np.abs(r.driving_torque[m] - torque).max() < 0.01 * np.abs(torque).max()
    assert np.abs(r.contact_force[m] - pin).max() < 0.01 * np.abs(pin).max()


def test_crank_counterweight_bends_a_flexible_crank(paper: Scenario) -> None:
    """On a flexible crank (default steel links) a counterweight with a perpendicular offset on the crank's span
    loads its bending: the pin force at A changes (ideal joints), by far more than the 1e-6 of round-off, and the
    crank's geometric stiffness gains its axial load ``m omega^2 x_c`` inboard of the counterweight."""
    links = FlexibleLinks(clearance=False)
    bare = simulate_flexible(paper, links=links, revolutions=2.0, samples_per_revolution=720)
    heavy = Counterweight(0.3, 0.012, 0.03, body="crank")
    loaded = simulate_flexible(
        with_crank_counterweights(paper, heavy), links=links, revolutions=2.0, samples_per_revolution=720
    )
    m = steady(bare, paper.omega)
    change = np.abs(loaded.contact_force[m] - bare.contact_force[m]).max()
    assert change > 1e-3 * np.abs(bare.contact_force[m]).max()
    model = build_flexible_model(with_crank_counterweights(paper, heavy))
    assert model.crank[8].shape[0] == 4  # W_0, W_1, W_2 of P(x) and the counterweights' matrix per omega^2


def test_without_crank_counterweights_nothing_changes(designs: dict[str, Scenario]) -> None:
    """Without crank counterweights the model is today's: a massless crank counterweight leaves every array of the
    model bit-identical, and a run of the seed's margin-1.4 design reproduces the numbers recorded with the code
    before crank counterweights existed (commit 0046c89, same call; they agreed there to the last bit, the
    tolerance only allows another CPU's arithmetic)."""
    sc = designs["margin-1.4"]
    ghost = with_crank_counterweights(sc, Counterweight(0.0, 0.03, 0.02, body="crank"))
    a, b = build_flexible_model(sc), build_flexible_model(ghost)
    for x, y in zip(a.crank + a.coupler, b.crank + b.coupler, strict=True):
        assert np.array_equal(x, y)
    r = simulate_flexible(sc, revolutions=1.5, transient_revolutions=0.5, samples_per_revolution=360)
    recorded = (196.5914694806027, 539.9829653359908, 233900.12205737387, 2579.4837202343133)
    got = (
        r.statistics.min_contact_force,
        r.statistics.max_contact_force,
        float(np.abs(r.contact_force).sum()),
        float(np.abs(r.driving_torque).sum()),
    )
    np.testing.assert_allclose(got, recorded, rtol=1e-9)


def test_several_coupler_counterweights_are_refused(paper: Scenario) -> None:
    sc = replace(
        paper.with_design(0.1, -0.05, 0.0),
        extra_counterweights=(Counterweight(0.05, 0.01, 0.0, body="coupler"),),
    )
    with pytest.raises(ValueError, match="one counterweight on the coupler") as err:
        build_flexible_model(sc)
    assert "\n" not in str(err.value)
