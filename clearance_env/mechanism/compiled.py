r"""A mechanism compiled to flat arrays for the numba kernels.

One cached kernel serves every mechanism: the kernels branch on the integer :attr:`CompiledMechanism.kind`, as
the contact laws branch on their id (:mod:`clearance_env.contact`); passing jitted callables instead would defeat
numba's on-disk cache.

Kinds
-----
* ``KIND_GENERAL`` (0): any one-degree-of-freedom planar linkage of revolute and slider joints, solved from the
  general arrays (loop constraints by Newton).
* ``KIND_SLIDER_CRANK`` (1): the offset slider-crank with its clearance at A, today's closed form
  (:func:`clearance_env.nominal.coupler_terms`); ``closed`` holds ``(l2, l3, s, m_c, com_x, com_y, I_A, m4)``.
* ``KIND_FOUR_BAR`` (2): the four-bar with its clearance at A, a closed form of the same structure.

The general arrays are filled for every kind (so the general path can be checked against the closed forms); the
closed-form parameters only for kinds 1 and 2.

Counterweights are lumped into their body: a point mass ``m_k`` at ``c + (a_k, b_k)`` in the body frame (``c`` the
body's own centre of mass) gives the body mass ``M = m + sum m_k``, centre of mass ``c' = (m c + sum m_k p_k) / M``
and centroidal inertia ``I' = I + m |c - c'|^2 + sum m_k |p_k - c'|^2``.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from ..nominal import coupler_body
from ..params import Counterweight, FourBar, SliderCrank
from .description import GROUND, Linkage, Revolute, Slider
from .factories import four_bar_linkage, slider_crank_linkage

__all__ = [
    "JOINT_REVOLUTE",
    "JOINT_SLIDER",
    "KIND_FOUR_BAR",
    "KIND_GENERAL",
    "KIND_SLIDER_CRANK",
    "CompiledMechanism",
    "compile_mechanism",
    "linkage_of",
]

KIND_GENERAL = 0
KIND_SLIDER_CRANK = 1
KIND_FOUR_BAR = 2

JOINT_REVOLUTE = 0
JOINT_SLIDER = 1


class CompiledMechanism(NamedTuple):
    """The mechanism (with its counterweights lumped into the bodies) as the compiled kernels take it.

    Body indices run over the moving bodies, 0..n-1; ``-1`` is the ground.
    """

    kind: int
    """One of ``KIND_GENERAL``, ``KIND_SLIDER_CRANK``, ``KIND_FOUR_BAR``."""
    closed: np.ndarray
    """Closed-form parameters of kinds 1 and 2 (float64; empty for kind 0)."""
    body_mass: np.ndarray
    """(nb,) mass of each moving body, counterweights included [kg]."""
    body_inertia: np.ndarray
    """(nb,) moment of inertia about the body's centre of mass, counterweights included [kg m^2]."""
    body_com: np.ndarray
    """(nb, 2) centre of mass in the body frame, counterweights included [m]."""
    joint_type: np.ndarray
    """(nj,) int64: ``JOINT_REVOLUTE`` or ``JOINT_SLIDER``."""
    joint_bodies: np.ndarray
    """(nj, 2) int64: first and second body of each joint (-1: ground)."""
    joint_points: np.ndarray
    """(nj, 2, 2): the joint's point in the first and in the second body's frame [m]."""
    joint_axis: np.ndarray
    """(nj, 2): a slider's direction in the first (guide) body's frame (unit; zeros for revolutes)."""
    driver_body: int
    """Index of the driven body (the crank)."""
    driver_joint: int
    """Index of the driven body's revolute joint to the ground."""
    clearance_joint: int
    """Index of the revolute joint with clearance."""
    q_guess: np.ndarray
    """(3 nb,) assembly guess at crank angle 0: (x, y, angle) of each body frame's origin [m, rad]."""
    clearance_joints: np.ndarray
    """(k,) int64: indices of every revolute joint with clearance, ``clearance_joints[0] == clearance_joint``
    (k = 1: the one joint of the single-joint kernels; k > 1: the multi-joint kernel
    :func:`clearance_env.mechanism.general.joint_terms_multi`, kind 0 only)."""


def _is_four_bar(mechanism: Any) -> bool:
    return all(
        hasattr(mechanism, f) for f in ("crank_length", "coupler_length", "rocker_length", "ground_length")
    )


def linkage_of(mechanism: Any) -> Linkage:
    """The :class:`Linkage` description of a ``SliderCrank``, a ``FourBar`` or a ``Linkage``."""
    if isinstance(mechanism, Linkage):
        return mechanism
    if isinstance(mechanism, SliderCrank):
        return slider_crank_linkage(mechanism)
    if _is_four_bar(mechanism):
        return four_bar_linkage(mechanism)
    raise ValueError(f"mechanism = {mechanism!r} must be a SliderCrank, a FourBar or a Linkage")


def _counterweight_body(cw: Any) -> str:
    return getattr(cw, "body", "coupler")


def _lump(linkage: Linkage, counterweights: tuple[Any, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    names = linkage.body_names
    mass = np.array([b.mass for b in linkage.bodies], dtype=np.float64)
    inertia = np.array([b.inertia for b in linkage.bodies], dtype=np.float64)
    com = np.array([b.com for b in linkage.bodies], dtype=np.float64).reshape(len(names), 2)
    groups: dict[int, list[Any]] = {}
    for cw in counterweights:
        if not isinstance(cw, Counterweight):
            raise ValueError(f"counterweights: {cw!r} is not a Counterweight")
        body = _counterweight_body(cw)
        if body not in names:
            raise ValueError(
                f"Counterweight.body = {body!r} is not a moving body of the mechanism; known: {names}"
            )
        groups.setdefault(names.index(body), []).append(cw)
    for i, cws in groups.items():
        m0, c0 = mass[i], com[i].copy()
        pts = [(cw.mass, c0[0] + cw.a, c0[1] + cw.b) for cw in cws]
        total = m0 + sum(p[0] for p in pts)
        cx = (m0 * c0[0] + sum(p[0] * p[1] for p in pts)) / total
        cy = (m0 * c0[1] + sum(p[0] * p[2] for p in pts)) / total
        inertia[i] += m0 * ((c0[0] - cx) ** 2 + (c0[1] - cy) ** 2) + sum(
            p[0] * ((p[1] - cx) ** 2 + (p[2] - cy) ** 2) for p in pts
        )
        mass[i], com[i] = total, (cx, cy)
    return mass, inertia, com


def _slider_crank_closed(mechanism: SliderCrank, counterweights: tuple[Any, ...]) -> np.ndarray:
    """Kind 1's ``(l2, l3, s, m_c, com_x, com_y, I_A, m4)``: today's :func:`nominal.coupler_body` for one
    counterweight (bit-identical), the lumped body for several."""
    if len(counterweights) <= 1:
        cw = counterweights[0] if counterweights else Counterweight()
        return np.array((mechanism.crank_length, *coupler_body(mechanism, cw).as_tuple()), dtype=np.float64)
    l3 = mechanism.coupler_length
    m3 = mechanism.coupler_mass
    pts = [(m3, 0.5 * l3, 0.0)] + [(cw.mass, 0.5 * l3 + cw.a, cw.b) for cw in counterweights]
    mc = sum(p[0] for p in pts)
    inertia_a = mechanism.coupler_inertia + sum(p[0] * (p[1] ** 2 + p[2] ** 2) for p in pts)
    com_x = sum(p[0] * p[1] for p in pts) / mc
    com_y = sum(p[0] * p[2] for p in pts) / mc
    return np.array(
        (mechanism.crank_length, l3, mechanism.offset, mc, com_x, com_y, inertia_a, mechanism.slider_mass),
        dtype=np.float64,
    )


def _four_bar_closed(mechanism: Any, counterweights: tuple[Any, ...], joint: str) -> np.ndarray | None:
    """Kind 2's closed-form parameters (:func:`clearance_env.mechanism.four_bar.four_bar_closed`) for a ``FourBar``
    with its clearance at A (counterweights on any of its bodies), or None: then it runs on the general path."""
    from .four_bar import four_bar_closed  # the closed form imports this module's package siblings only

    if joint != "A" or not isinstance(mechanism, FourBar):
        return None
    return four_bar_closed(mechanism, counterweights)


def _clearance_indices(linkage: Linkage, joint: Any) -> list[int]:
    """Indices of the clearance joint(s): ``joint`` a name or a non-empty sequence of distinct names."""
    names = (
        [joint] if isinstance(joint, str) else list(joint) if isinstance(joint, (tuple, list)) else [joint]
    )
    if not names:
        raise ValueError("joint = () must name at least one clearance joint")
    if len(set(map(str, names))) != len(names):
        raise ValueError(f"joint = {joint!r} names a clearance joint twice")
    out = []
    for name in names:
        if not isinstance(name, str) or name not in linkage.joint_names:
            raise ValueError(
                f"joint = {name!r} is not a joint of the mechanism; known: {linkage.joint_names}"
            )
        cj = linkage.joint_index(name)
        if not isinstance(linkage.joints[cj], Revolute):
            raise ValueError(f"joint = {name!r} is a slider; a clearance joint must be a revolute")
        out.append(cj)
    return out


def compile_mechanism(
    mechanism: Any, counterweights: Any = (), joint: str | tuple[str, ...] = "A"
) -> CompiledMechanism:
    """Compile a ``SliderCrank``, ``FourBar`` or :class:`Linkage` with counterweights and the clearance ``joint``.

    Kind 1 (today's closed form) for a slider-crank with the clearance at A and counterweights on the coupler only;
    kind 2 for a four-bar when its closed form supports the case; kind 0 otherwise. The general arrays are filled for
    every kind.

    ``joint`` may also be a sequence of joint names (clearance at every one of them): ``clearance_joint`` is the
    first, ``clearance_joints`` all of them. With more than one the kind is 0 (the closed forms have one clearance
    joint); the single-joint kernels then see the first joint with the others ideal.
    """
    if isinstance(counterweights, Counterweight):
        counterweights = (counterweights,)
    counterweights = tuple(counterweights)
    linkage = linkage_of(mechanism)
    names = linkage.body_names
    index = {n: i for i, n in enumerate(names)} | {GROUND: -1}
    mass, inertia, com = _lump(linkage, counterweights)
    joints = linkage.joints
    cjs = _clearance_indices(linkage, joint)
    cj = cjs[0]
    multi = len(cjs) > 1
    if not multi:
        joint = linkage.joint_names[cj]
    nj = len(joints)
    jtype = np.zeros(nj, dtype=np.int64)
    jbodies = np.zeros((nj, 2), dtype=np.int64)
    jpoints = np.zeros((nj, 2, 2), dtype=np.float64)
    jaxis = np.zeros((nj, 2), dtype=np.float64)
    points = {b.name: b.points for b in linkage.bodies} | {GROUND: linkage.ground_points}
    for j, jt in enumerate(joints):
        pname = jt.name if isinstance(jt, Revolute) else jt.point
        jtype[j] = JOINT_REVOLUTE if isinstance(jt, Revolute) else JOINT_SLIDER
        for k, body in enumerate((jt.first, jt.second)):
            jbodies[j, k] = index[body]
            jpoints[j, k] = points[body][pname]
        if isinstance(jt, Slider):
            jaxis[j] = jt.direction
    q_guess = np.array([linkage.assembly_guess[n] for n in names], dtype=np.float64).reshape(-1)
    kind, closed = KIND_GENERAL, np.zeros(0, dtype=np.float64)
    if multi:
        pass
    elif isinstance(mechanism, SliderCrank):
        if joint == "A" and all(_counterweight_body(cw) == "coupler" for cw in counterweights):
            kind, closed = KIND_SLIDER_CRANK, _slider_crank_closed(mechanism, counterweights)
    elif not isinstance(mechanism, Linkage) and _is_four_bar(mechanism):
        four = _four_bar_closed(mechanism, counterweights, joint)
        if four is not None:
            kind, closed = KIND_FOUR_BAR, np.asarray(four, dtype=np.float64)
    return CompiledMechanism(
        kind=kind,
        closed=closed,
        body_mass=mass,
        body_inertia=inertia,
        body_com=com,
        joint_type=jtype,
        joint_bodies=jbodies,
        joint_points=jpoints,
        joint_axis=jaxis,
        driver_body=index[linkage.driver.body],
        driver_joint=linkage.joint_index(linkage.driver.joint),
        clearance_joint=cj,
        q_guess=q_guess,
        clearance_joints=np.array(cjs, dtype=np.int64),
    )
