r"""The mechanism as :mod:`clearance_env.haines` takes it: the scenario's compiled mechanism and clearance joint.

The one place where the flypast analysis turns a :class:`~clearance_env.params.Scenario` into a
:class:`~clearance_env.mechanism.compiled.CompiledMechanism`
(:func:`~clearance_env.mechanism.compiled.compile_mechanism`): kind 1 for the slider-crank with its clearance at
A and its counterweights on the coupler (``closed = (l2, *CouplerBody)``, today's closed form), kind 2 for the
four-bar at A, kind 0 (the general kernels) for any other revolute joint or mechanism.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..mechanism.compiled import KIND_SLIDER_CRANK, CompiledMechanism, compile_mechanism
from ..nominal import coupler_body
from ..params import Counterweight, Scenario, SliderCrank

__all__ = ["clearance_joint_name", "mean_joint_load", "scenario_mechanism", "scenario_mechanism_and_key"]


def clearance_joint_name(scenario: Scenario) -> str:
    """Name of the scenario's clearance joint ("A": the crank pin, the only one before joints had names)."""
    return str(getattr(scenario.joint, "name", "A"))


def scenario_mechanism(scenario: Scenario) -> CompiledMechanism:
    """The scenario's mechanism, every counterweight lumped into its body, compiled for the kernels with the
    scenario's clearance joint: :func:`clearance_env.mechanism.compiled.compile_mechanism`, equal field for
    field (tested), with a fast path for the designs of the slider-crank at A (below)."""
    joint = clearance_joint_name(scenario)
    mech, cws = scenario.mechanism, scenario.counterweights
    if isinstance(mech, SliderCrank) and joint == "A" and len(cws) == 1 and cws[0].body == "coupler":
        return _slider_crank_design(mech, cws[0])
    return compile_mechanism(mech, cws, joint)


def scenario_mechanism_and_key(scenario: Scenario) -> tuple[CompiledMechanism, tuple[object, ...]]:
    """:func:`scenario_mechanism` and its :func:`clearance_env.haines.search.structure_key` (what the batched
    search groups designs by); for the slider-crank at A the key of the bare mechanism, computed once (lumping a
    counterweight changes no shared field and no shape)."""
    from .search import structure_key

    joint = clearance_joint_name(scenario)
    mech, cws = scenario.mechanism, scenario.counterweights
    if isinstance(mech, SliderCrank) and joint == "A" and len(cws) == 1 and cws[0].body == "coupler":
        return _slider_crank_design(mech, cws[0]), _bare_slider_crank(mech)[5]
    cm = compile_mechanism(mech, cws, joint)
    return cm, structure_key(cm)


_COUPLER = 1
"""Index of the coupler among the slider-crank's bodies (crank, coupler, slider)."""


@lru_cache(maxsize=64)
def _bare_slider_crank(
    mechanism: SliderCrank,
) -> tuple[CompiledMechanism, float, float, float, float, tuple[object, ...]]:
    """The bare mechanism compiled, its coupler's mass, centre of mass and inertia as Python floats, and its
    structure key."""
    from .search import structure_key

    cm = compile_mechanism(mechanism, (), "A")
    i = _COUPLER
    com = cm.body_com[i]
    key = structure_key(cm)
    return cm, float(cm.body_mass[i]), float(com[0]), float(com[1]), float(cm.body_inertia[i]), key


def _slider_crank_design(mechanism: SliderCrank, cw: Counterweight) -> CompiledMechanism:
    """``compile_mechanism(mechanism, (cw,), "A")`` without building the linkage description again for every
    design (the description is two thirds of its ~0.1 ms, which the batched environments pay per design): the bare
    mechanism compiled once per mechanism, the counterweight lumped into the coupler by the same arithmetic as
    :func:`clearance_env.mechanism.compiled.compile_mechanism`, and kind 1's ``closed`` from
    :func:`clearance_env.nominal.coupler_body` as there."""
    bare, m0, c0x, c0y, i0, _key = _bare_slider_crank(mechanism)
    m, px, py = cw.mass, c0x + cw.a, c0y + cw.b
    total = m0 + m
    cx = (m0 * c0x + m * px) / total
    cy = (m0 * c0y + m * py) / total
    mass, inertia, com = bare.body_mass.copy(), bare.body_inertia.copy(), bare.body_com.copy()
    inertia[_COUPLER] = i0 + (
        m0 * ((c0x - cx) ** 2 + (c0y - cy) ** 2) + m * ((px - cx) ** 2 + (py - cy) ** 2)
    )
    mass[_COUPLER], com[_COUPLER, 0], com[_COUPLER, 1] = total, cx, cy
    closed = np.array((mechanism.crank_length, *coupler_body(mechanism, cw).as_tuple()))
    return bare._replace(closed=closed, body_mass=mass, body_inertia=inertia, body_com=com)


def _angles(n_angles: int) -> np.ndarray:
    return np.linspace(0.0, 2.0 * np.pi, n_angles, endpoint=False)


def mean_joint_load(scenario: Scenario, n_angles: int = 360) -> float:
    """Mean magnitude of the nominal reaction at the clearance joint over one revolution [N] (the contact-force
    scale); for the slider-crank at A, :func:`clearance_env.nominal.mean_bearing_force` itself."""
    cm = scenario_mechanism(scenario)
    if cm.kind == KIND_SLIDER_CRANK:
        from ..nominal import mean_bearing_force

        return mean_bearing_force(scenario, n_angles)
    from .search import joint_load_samples, nominal_track

    r = joint_load_samples(_angles(n_angles), float(scenario.omega), cm, nominal_track(cm))
    return float(np.mean(np.hypot(r[:, 0], r[:, 1])))
