r"""Flexible links for linkages described as data: binary links joined by revolute joints (the four-bar first).

This is the kineto-elastodynamic (KED) model of :mod:`clearance_env.flexible` generalized from the slider-crank's
two hand-indexed beams to any linkage of :mod:`clearance_env.mechanism` whose moving bodies are straight binary
links (two joint points, body frame from the first to the second) joined by revolute joints, one of them the
driver (docs/models/flexible-linkage.md). Any subset of the links is flexible (``FlexibleLinks.flexible``); the
others are rigid bodies.

Nominal motion
--------------
The zero-clearance motion is the mechanism analysis's (:func:`clearance_env.mechanism.analysis.nominal_solution`,
general path: Newton on the loop constraints, Lagrange multipliers of ``M q'' + Phi_q^T lambda = 0``) for the
mass distribution of this FE model: each link a uniform beam of the body's mass (centre of mass mid-link,
centroidal inertia ``m l^2 / 12`` plus the sections' rotary inertia ``rhoI l`` when it is on). It is tabulated
once per run over one revolution (``NOMINAL_SAMPLES`` crank angles) and interpolated (4-point Lagrange, periodic in
the crank angle): for every link its angle ``gamma`` (less its whole turns per revolution), ``gamma'``,
``gamma''``, its frame origin's acceleration ``a_O`` in the link frame, and the axial component ``N_0`` of the
nominal joint force on the link at its first end (from the multipliers).

Links
-----
A flexible link is the beam of :mod:`clearance_env.flexible` (section ``A = m / (rho l)``, ``I = A d^2 / 12``,
quintic Hermite elements of :mod:`clearance_env.fem.element`, nodes of :mod:`clearance_env.fem.mesh`), in its
moving frame (origin at the first joint point, x toward the second), seed eq. (26)::

    M u'' + (beta K + 2 gamma' G) u' + (K + gamma'' G - gamma'^2 M_t + K_G) u
        = -P0 a_O + gamma'^2 H0 - gamma'' (H1 + R)                                         (26)

with ``beta = 2 zeta / w1`` (stiffness-proportional damping at the link's own first pinned-pinned bending mode
``w1``). Geometric stiffening ``K_G = p0 W0 + p1 W1 + p2 W2`` (:func:`.fem.assembly.link_geometric_moments`) of
the nominal axial force of the link, from the nominal joint force at its first end and its own axial
d'Alembert load (``a(x) = a_O + (gamma'' J - gamma'^2)(x, 0)``)::

    P(x) = -N_0 + rhoA (a_Ox x - gamma'^2 x^2 / 2)                                         (A)

(tension > 0; for the slider-crank's crank this is eq. A5 of :mod:`clearance_env.flexible`).

A rigid link is the same beam restricted to its three rigid-body modes, ``u = Phi_r q`` with
``q = (u_x, u_y(0), u_y(l))`` in the link frame (axial translation, transverse translations of the two ends;
``Phi_r`` exact in the element's polynomial space): every matrix of eq. (26) becomes ``Phi_r^T X Phi_r`` and
``Phi_r^T K Phi_r = 0``. This is the limit ``E -> infinity`` of the flexible link (the same mass distribution and
moving-frame terms), not a stiff beam: no elastic mode, no stiffness. Its geometric term ``Phi_r^T K_G Phi_r``
(``P / l`` on a relative transverse motion of its ends, the turning of the axial force: the P-delta effect on the
neighbours of a rigid link in tension) is kept, as on a flexible link's rigid motion, so that the rigid link is
the limit of the flexible one. Like every nominal-``P`` term it is wrong where the actual axial force departs from
the nominal one: in free flight at a clearance joint the link carries no joint force there. With the clearance at B
of the four-bar (between coupler and rocker) this shifts the grazing contacts of practically rigid links
measurably (8 instead of the rigid model's 9 losses a revolution at the preset; 9 with
``geometric_stiffening=False``, tests); at A and O4 it does not (below 0.2 %).

Joints and coordinates
----------------------
Each revolute joint has a joint frame: the fixed frame, or the frame of a rigid link at the joint (so that the
rigid link's own coordinates are the joint's: a rigid link's ends share its axial coordinate). A link's node at
the joint carries its two translations in the joint frame, ``u = T(gamma_l - gamma_j) U`` with
``T(g) = [[cos g, sin g], [-sin g, cos g]]``; premultiplying by ``T^T`` gives eq. (29) of
:mod:`clearance_env.flexible` with the relative angle, rate and acceleration of the two frames::

    T^T M T U'' + T^T (C_l T + 2 M T') U' + T^T (K_l T + C_l T' + M T'') U = T^T f_l            (29)

* A ground pin fixes the node's translations; the driver's pin also fixes the crank's slope there (flexible
  crank: clamped to the shaft, curvature free; rigid crank: no coordinate left).
* An ideal revolute joint identifies the two nodes' joint-frame translations (one set of coordinates).
* The clearance joint leaves them separate: the offset ``x = U_second - U_first`` (joint frame; ground: zero)
  enters the contact laws of :mod:`clearance_env.contact` exactly as in :mod:`clearance_env.flexible`, ``+F`` on
  the second body's node, ``-F`` on the first's. A rotating joint frame changes neither ``|x|`` nor the normal
  rate ``x . x' / |x|`` (``T^T T'`` is skew), so the normal force is frame-independent; the force and the offset
  are reported in the fixed frame (``T^T F``, ``T^T x``). Friction is not modelled here (refused).

Coordinates are merged by a union-find over the links' own coordinates (fixed ones removed), so the DOF maps,
the ties and the supports come from the mechanism description. Two rigid links that both keep coordinates cannot
share a joint (the rigid coupler-rocker dyad of a four-bar with a flexible crank): refused with a ``ValueError``.

Integration is that of :mod:`clearance_env.flexible` (generalized-alpha :func:`.flexible._alpha_system` /
:func:`.flexible._alpha_update`, the contact force condensed to a 2-by-2 Newton, error control on the joint offset
against ``rtol d_ref`` and on every DOF, events on the cubic Hermite interpolant, statistics of
:mod:`clearance_env.simulation.statistics`).

Counterweights
--------------
One point counterweight per link (``params.Counterweight``, ``body`` the link: ``m`` at ``a`` along the link from
its centre of mass and ``b`` across it), attached by :func:`clearance_env.flexible._attach_point_mass` as on the
slider-crank's links: consistently interpolated by the host element at ``x_c = l/2 + a`` (a rigid arm from the
nearest end beyond an end), ``b`` carried by the section rotation (:func:`.fem.element.point_mass_matrices`); on a
rigid link through ``Phi_r``. The nominal motion lumps it into its body (mass, centre of mass, inertia), so
``a_O`` and ``N_0`` include it; the axial force jumps by ``m a_cx`` beyond ``x_c`` and the arm carries its
d'Alembert force ``F = -m a_c`` (``a_c = a_O + (gamma'' J - gamma'^2)(x_c, b)``, link frame)::

    K_G += m a_cx W_jump + F_x W_arm,x + F_y W_arm,y        (W_jump = int_{x_c}^{l} N_y'^T N_y' dx; eq. 19b)

Outputs: from every link's residual of eq. (29) at the samples (the generalized force the rest of the mechanism
applies to it). A flexible link's rows at a joint node are the force there; a rigid link's rows
``(u_x, u_y(0), u_y(l))`` hold ``F_0x + F_lx``, ``F_0y``, ``F_ly`` (link frame), so the force at one end is its
transverse row and its axial row less the other end's axial force, from the body on the other side (a flexible
link, the contact force, or the next rigid link). The driving torque is the reaction at the crank's clamped slope
(flexible crank) or ``l2`` times the transverse force the rigid crank's tip takes beyond its own inertia (through a
rigid coupler's rows when the coupler is rigid too); with ``clearance=False`` the joint force is the reaction of
the joint's tied coordinates (a flexible side's rows first, else a rigid side's). ``midspan_deflection`` of a
flexible link: its transverse displacement at ``l/2`` relative to the chord through its deformed ends (link
frame); a rigid link's is zero.

Neglected: gravity, joint friction, a second counterweight on a link (refused), the axial forces' elastic and
clearance-induced variations (as in :mod:`clearance_env.flexible`), any mass distribution other than the uniform
beam (refused: centre of mass off mid-link, an inertia other than ``m l^2 / 12``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from .contact import ADHESIVE, contact_force, contact_scales, resolve_contact
from .fem.assembly import link_geometric_moments, natural_frequencies
from .fem.element import BeamElement
from .fem.mesh import LineMesh
from .flexible import (
    SWITCH_HYSTERESIS,
    FlexibleLinks,
    FlexibleOptions,
    FlexRunSettings,
    GeneralizedAlpha,
    _acceleration_system,
    _alpha_system,
    _alpha_update,
    _attach_point_mass,
    _hermite,
    _joint_error_scale,
    _joint_state,
    _law_loads,
    _link_arrays,
    _point_arm_stiffness,
    _solve_small,
    _step_force_extremes,
    _step_workspace,
    _switch_in_step,
)
from .mechanism.analysis import nominal_solution
from .mechanism.compiled import linkage_of
from .mechanism.description import GROUND, Body, Linkage, Revolute
from .params import Scenario, SliderCrank
from .simulation.grid import run_grid
from .simulation.result import SimulationResult
from .simulation.statistics import (
    IMPACT,
    LOSS,
    N_LOG,
    ContactStatistics,
    new_accumulator,
    push_force_sample,
    record_interval,
    record_transition,
    reset_force_samples,
    statistics_from_trace,
)
from .simulation.status import END, EVENT_LOG_FULL, NON_FINITE, STEP_BUDGET, STEP_UNDERFLOW, status_message

__all__ = [
    "NOMINAL_SAMPLES",
    "FlexibleLinkageModel",
    "LinkageBeam",
    "build_linkage_model",
    "flexible_bodies",
    "simulate_flexible_linkage",
]

NOMINAL_SAMPLES = 4096
"""Crank angles per revolution of the tabulated nominal motion (4-point Lagrange interpolation: relative
interpolation error about ``(2 pi / 4096)^4 / 24 k^4`` for a harmonic of order ``k``, below 1e-9 for ``k <= 10``)."""

_GEOMETRY_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class LinkageBeam:
    """One moving link of the model: its beam, whether it is flexible, its coordinates."""

    name: str
    length: float
    """l [m]: distance between the link's two joint points."""
    points: tuple[str, str]
    """Joint point names at the link's first end (frame origin, node 0) and second end."""
    flexible: bool
    mesh: LineMesh
    section: BeamElement
    n_coordinates: int
    """Link coordinates: the mesh DOFs (flexible) or 3 rigid-body coordinates (rigid)."""
    end_translations: tuple[tuple[int, int], tuple[int, int]] = field(repr=False)
    """Link coordinates of the (x, y) translations at the first and second end (link frame)."""
    basis: np.ndarray | None = field(default=None, repr=False)
    """Rigid link: mesh DOFs per rigid coordinate ``(n_mesh, 3)``; flexible: None."""
    first_bending_frequency: float = math.nan
    """First pinned-pinned bending frequency of the bare beam [rad/s] (flexible links)."""
    counterweight: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """(m [kg], x_c [m], b [m]): the link's counterweight at link station ``x_c = l/2 + a`` (from the first end)
    and perpendicular offset ``b`` (zero mass: none)."""


@dataclass(frozen=True, eq=False)
class FlexibleLinkageModel:
    """The assembled flexible linkage: links, coordinate maps, joint frames and the clearance joint."""

    links: FlexibleLinks
    linkage: Linkage
    """The mechanism description with the bodies' mass properties of the uniform beams (the nominal analysis's)."""
    beams: tuple[LinkageBeam, ...]
    n_dofs: int
    maps: np.ndarray = field(repr=False)
    """(n_links, n_max) link coordinate -> reduced DOF (-1: fixed or padding)."""
    pairs: np.ndarray = field(repr=False)
    """(n_links, 2, 3) translation pairs in a joint frame: (x coordinate, y coordinate, frame link or -1 fixed)."""
    n_pairs: np.ndarray = field(repr=False)
    joint: str
    """Name of the clearance joint."""
    joint_frame: int
    """Link whose frame is the clearance joint's (-1: fixed frame)."""
    joint_second: np.ndarray = field(repr=False)
    """Reduced DOFs of the second body's node translations at the clearance joint (-1: none)."""
    joint_first: np.ndarray = field(repr=False)
    dof_scale: np.ndarray = field(repr=False)
    driver: int
    """Index of the driven link."""
    counterweights: tuple[Any, ...] = ()
    """The scenario's counterweights with mass (lumped into their bodies in the nominal analysis)."""


def flexible_bodies(linkage: Linkage, links: FlexibleLinks) -> tuple[str, ...]:
    """The flexible links' names: ``links.flexible`` validated against the moving bodies (default: all)."""
    names = linkage.body_names
    chosen = getattr(links, "flexible", None)
    if chosen is None:
        return names
    unknown = [n for n in chosen if n not in names]
    if unknown:
        raise ValueError(
            f"FlexibleLinks.flexible = {tuple(chosen)!r}: {unknown} not a moving body of the mechanism; "
            f"allowed: {names}"
        )
    return tuple(n for n in names if n in chosen)


def _binary_link(body: Body) -> tuple[float, tuple[str, str]]:
    pts = list(body.points.items())
    if len(pts) != 2:
        raise ValueError(
            f"Body({body.name!r}).points = {dict(body.points)!r}: the flexible linkage model takes binary links "
            "(two joint points) only"
        )
    origin = [k for k, (x, y) in pts if x == 0.0 and y == 0.0]
    if len(origin) != 1:
        raise ValueError(f"Body({body.name!r}).points: one joint point must be the frame origin (0, 0)")
    other = next(k for k, _ in pts if k != origin[0])
    x, y = body.points[other]
    if not (x > 0.0 and abs(y) <= _GEOMETRY_RTOL * x):
        raise ValueError(
            f"Body({body.name!r}).points[{other!r}] = {(x, y)!r} must lie on the frame's +x axis (a straight link)"
        )
    return float(x), (origin[0], other)


def _check_uniform(body: Body, length: float) -> None:
    cx, cy = body.com
    ref = body.mass * length**2 / 12.0
    if abs(cx - 0.5 * length) > _GEOMETRY_RTOL * length or abs(cy) > _GEOMETRY_RTOL * length:
        raise ValueError(
            f"Body({body.name!r}).com = {body.com!r}: the flexible linkage model's links are uniform beams, centre "
            f"of mass at mid-link ({0.5 * length:g}, 0)"
        )
    if abs(body.inertia - ref) > 1e-6 * ref:
        raise ValueError(
            f"Body({body.name!r}).inertia = {body.inertia!r}: the flexible linkage model's links are uniform beams, "
            f"centroidal inertia m l^2 / 12 = {ref:g} kg m^2"
        )


def _rigid_basis(mesh: LineMesh) -> np.ndarray:
    """Mesh DOFs of the three rigid-body coordinates (u_x, u_y(0), u_y(l)) of a link, ``(n, 3)``."""
    phi = np.zeros((mesh.n_dofs, 3))
    length = mesh.length
    for k, x in enumerate(mesh.nodes):
        xi = x / length
        phi[4 * k, 0] = 1.0
        phi[4 * k + 1, 1] = 1.0 - xi
        phi[4 * k + 2, 1] = -1.0 / length
        phi[4 * k + 1, 2] = xi
        phi[4 * k + 2, 2] = 1.0 / length
    return phi


class _UnionFind:
    def __init__(self, n: int) -> None:
        self.parent = list(range(n))
        self.fixed = [False] * n

    def find(self, i: int) -> int:
        while self.parent[i] != i:
            self.parent[i] = self.parent[self.parent[i]]
            i = self.parent[i]
        return i

    def union(self, a: int, b: int) -> None:
        ra, rb = self.find(a), self.find(b)
        if ra != rb:
            self.parent[rb] = ra
            self.fixed[ra] = self.fixed[ra] or self.fixed[rb]

    def fix(self, a: int) -> None:
        self.fixed[self.find(a)] = True


def require_linkage_scenario(scenario: Scenario, links: FlexibleLinks) -> None:
    """Refuse, in one line, what the flexible linkage model does not carry."""
    if isinstance(scenario.mechanism, SliderCrank):
        raise ValueError("the slider-crank's flexible model is clearance_env.flexible (a slider joint)")
    if getattr(scenario, "extra_joints", ()):
        raise ValueError(
            f"the flexible linkage model has one clearance joint; clearance at {scenario.clearance_joint_names} "
            "(Scenario.extra_joints) needs the rigid model"
        )
    carried = [cw.body for cw in scenario.counterweights if cw.mass > 0.0]
    several = sorted({b for b in carried if carried.count(b) > 1})
    if several:
        raise ValueError(
            f"Scenario.counterweights: {several} carry more than one counterweight; the flexible linkage model "
            "takes at most one per link (lump them into one, or use the rigid model)"
        )
    if links.clearance and float(getattr(scenario.joint.contact, "friction", 0.0)) > 0.0:
        raise ValueError(
            f"ClearanceJoint.contact.friction = {scenario.joint.contact.friction!r}: the flexible linkage model has "
            "no joint friction; allowed: 0"
        )


def build_linkage_model(scenario: Scenario, links: FlexibleLinks | None = None) -> FlexibleLinkageModel:
    """Beams, rigid links, coordinate maps and joint frames of the flexible linkage model (module docstring).

    Raises ``ValueError`` for a mechanism it does not carry (slider joints, non-binary or non-uniform links,
    two counterweights on a link, friction, several clearance joints, adjacent rigid links with free coordinates)
    or for names in ``links.flexible`` that are not moving bodies."""
    links = links or FlexibleLinks()
    require_linkage_scenario(scenario, links)
    source = linkage_of(scenario.mechanism)
    for jt in source.joints:
        if not isinstance(jt, Revolute):
            raise ValueError(
                f"joint {jt.name!r} is a {type(jt).__name__}: the flexible linkage model takes revolute joints only"
            )
    flex = set(flexible_bodies(source, links))
    names = source.body_names
    for name in ("link_youngs_modulus", "link_elements"):
        unknown = [k for k, _ in getattr(links, name) if k not in names]
        if unknown:
            raise ValueError(
                f"FlexibleLinks.{name} = {getattr(links, name)!r}: {unknown} not a moving body of the mechanism; "
                f"allowed: {names}"
            )
    e_of, n_of = dict(links.link_youngs_modulus), dict(links.link_elements)
    if not flex:
        raise ValueError(
            "FlexibleLinks.flexible = (): at least one link must be flexible (else: the rigid model)"
        )
    driver_body = source.driver.body
    joint_name = str(scenario.joint.name)
    if joint_name == source.driver.joint and links.clearance:
        raise ValueError(
            f"ClearanceJoint.name = {joint_name!r} is the driver's pin: the flexible linkage model needs the crank "
            f"clamped to its shaft; allowed: {[j.name for j in source.joints if j.name != source.driver.joint]}"
        )
    carried = tuple(c for c in scenario.counterweights if c.mass > 0.0)
    unknown = [c.body for c in carried if c.body not in names]
    if unknown:
        raise ValueError(
            f"Counterweight.body: {unknown} not a moving body of the mechanism; allowed: {names}"
        )
    kw = dict(depth=links.depth, density=links.density, rotary_inertia=links.rotary_inertia)
    beams: list[LinkageBeam] = []
    bodies: list[Body] = []
    for body in source.bodies:
        length, pts = _binary_link(body)
        _check_uniform(body, length)
        is_driver = body.name == driver_body
        e_mod = e_of.get(body.name, links.crank_youngs_modulus if is_driver else links.youngs_modulus)
        n_el = n_of.get(body.name, links.elements_crank if is_driver else links.elements_coupler)
        section = BeamElement.from_link(length, body.mass, youngs_modulus=e_mod, **kw)
        mesh = LineMesh(length, n_el)
        is_flex = body.name in flex
        if is_flex:
            last = 4 * n_el
            ends = ((0, 1), (last, last + 1))
            n_c = mesh.n_dofs
            basis = None
        else:
            ends = ((0, 1), (0, 2))
            n_c = 3
            basis = _rigid_basis(mesh)
        w1 = math.nan
        if is_flex:  # first pinned-pinned bending frequency of the bare beam (the damping's reference)
            mk = _link_arrays(mesh, section)
            pinned = mesh.constraints({"start": "pinned", "end": "pinned"})
            w1 = float(natural_frequencies(mk[1], mk[0], pinned, n_modes=1).frequencies[0])
        inertia = body.mass * length**2 / 12.0 + section.rotary_inertia_per_length * length
        bodies.append(Body(body.name, body.mass, inertia, dict(body.points), (0.5 * length, 0.0)))
        cw = next(
            ((c.mass, 0.5 * length + c.a, c.b) for c in carried if c.body == body.name), (0.0, 0.0, 0.0)
        )
        beams.append(LinkageBeam(body.name, length, pts, is_flex, mesh, section, n_c, ends, basis, w1, cw))
    linkage = Linkage(
        bodies=tuple(bodies),
        joints=source.joints,
        driver=source.driver,
        ground_points=dict(source.ground_points),
        assembly_guess=dict(source.assembly_guess),
    )
    index = {b.name: i for i, b in enumerate(beams)}
    offsets = np.cumsum([0] + [b.n_coordinates for b in beams])
    uf = _UnionFind(int(offsets[-1]))

    def coord(link: int, local: int) -> int:
        return int(offsets[link] + local)

    def end_of(link: int, point: str) -> int:
        return beams[link].points.index(point)

    # rigid links whose every coordinate is fixed (the rigid driven crank): a joint's frame may be anyone's there
    static = [False] * len(beams)
    drv = index[driver_body]
    if not beams[drv].flexible:
        static[drv] = True
    pairs = -np.ones((len(beams), 2, 3), dtype=np.int64)
    n_pairs = np.zeros(len(beams), dtype=np.int64)
    clearance = links.clearance
    joint_frame = -1
    joint_nodes: dict[str, tuple[int, int] | None] = {"first": None, "second": None}
    for jt in source.joints:
        members = [(role, getattr(jt, role)) for role in ("first", "second") if getattr(jt, role) != GROUND]
        moving = [(role, index[name]) for role, name in members]
        rigid_free = [li for _, li in moving if not beams[li].flexible and not static[li]]
        if len(rigid_free) > 1:
            raise ValueError(
                f"joint {jt.name!r} joins two rigid links with free coordinates "
                f"({[beams[li].name for li in rigid_free]}): make one of them flexible (FlexibleLinks.flexible)"
            )
        rigid_any = [li for _, li in moving if not beams[li].flexible]
        frame = rigid_free[0] if rigid_free else (rigid_any[0] if rigid_any else -1)
        is_clear = clearance and jt.name == joint_name
        if is_clear:
            joint_frame = frame
        for role, li in moving:
            e = end_of(li, jt.name)
            cx, cy = beams[li].end_translations[e]
            if frame != li and (beams[li].flexible or not static[li]) and (len(members) == 2 or is_clear):
                q = n_pairs[li]
                pairs[li, q] = (cx, cy, frame)
                n_pairs[li] += 1
            if is_clear:
                joint_nodes[role] = (coord(li, cx), coord(li, cy))
            elif len(members) == 1:  # a ground pin
                uf.fix(coord(li, cx))
                uf.fix(coord(li, cy))
                if jt.name == source.driver.joint:
                    if beams[li].flexible:
                        uf.fix(coord(li, 2))  # clamped to the driven shaft: the slope at O
                    else:
                        for k in range(3):
                            uf.fix(coord(li, k))
        if not is_clear and len(moving) == 2:
            (_, la), (_, lb) = moving
            ea, eb = end_of(la, jt.name), end_of(lb, jt.name)
            for k in range(2):
                uf.union(
                    coord(la, beams[la].end_translations[ea][k]), coord(lb, beams[lb].end_translations[eb][k])
                )
    if static[drv]:
        for k in range(3):
            uf.fix(coord(drv, k))
    # reduced numbering of the free classes
    root_index: dict[int, int] = {}
    n = 0
    flat = -np.ones(int(offsets[-1]), dtype=np.int64)
    for i in range(int(offsets[-1])):
        r = uf.find(i)
        if uf.fixed[r]:
            continue
        if r not in root_index:
            root_index[r] = n
            n += 1
        flat[i] = root_index[r]
    flat = _band_order(flat, beams, offsets, n)
    n_max = max(b.n_coordinates for b in beams)
    maps = -np.ones((len(beams), n_max), dtype=np.int64)
    scale = np.zeros(n)
    for li, b in enumerate(beams):
        le = float(np.min(b.mesh.element_lengths))
        for k in range(b.n_coordinates):
            r = flat[coord(li, k)]
            maps[li, k] = r
            if r >= 0:
                s_k = (1.0, 1.0, 1.0 / le, 1.0 / le**2)[k % 4] if b.flexible else 1.0
                scale[r] = max(scale[r], s_k)

    def reduced(nodes: tuple[int, int] | None) -> np.ndarray:
        if nodes is None:
            return -np.ones(2, dtype=np.int64)
        return np.array([flat[nodes[0]], flat[nodes[1]]], dtype=np.int64)

    return FlexibleLinkageModel(
        links=links,
        linkage=linkage,
        beams=tuple(beams),
        n_dofs=n,
        maps=maps,
        pairs=pairs,
        n_pairs=n_pairs,
        joint=joint_name,
        joint_frame=joint_frame,
        joint_second=reduced(joint_nodes["second"]),
        joint_first=reduced(joint_nodes["first"]),
        dof_scale=scale,
        driver=drv,
        counterweights=carried,
    )


def _band_order(flat: np.ndarray, beams: list[LinkageBeam], offsets: np.ndarray, n: int) -> np.ndarray:
    """The reduced numbering permuted to a small bandwidth (reverse Cuthill-McKee on the coupling pattern: DOFs of
    one node or of neighbouring nodes of a beam, all coordinates of a rigid link), so that the step's elimination
    (:func:`_solve_profile`) works inside a narrow profile."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    rows, cols = [], []
    for li, b in enumerate(beams):
        red = flat[offsets[li] : offsets[li] + b.n_coordinates]
        for i in range(b.n_coordinates):
            for j in range(b.n_coordinates):
                near = (not b.flexible) or abs(i // 4 - j // 4) <= 1
                if near and red[i] >= 0 and red[j] >= 0:
                    rows.append(red[i])
                    cols.append(red[j])
    pattern = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n)).tocsr()
    order = reverse_cuthill_mckee(pattern, symmetric_mode=True)
    position = np.empty(n, dtype=np.int64)
    position[order] = np.arange(n)
    return np.where(flat >= 0, position[np.maximum(flat, 0)], -1)


# ----------------------------------------------------------------------------------------------------------
# the kernel's form


class LinkageKernel(NamedTuple):
    """The flexible linkage as the compiled kernel takes it (links padded to ``n_max`` coordinates)."""

    sizes: np.ndarray
    mass: np.ndarray
    stiffness: np.ndarray
    gyroscopic: np.ndarray
    translational_mass: np.ndarray
    rigid_load: np.ndarray
    first_moment: np.ndarray
    rotary_load: np.ndarray
    geometric: np.ndarray
    """(n_links, 6, n_max, n_max): W0, W1, W2, the counterweight's jump and its arm per unit F_x, F_y (zero
    without stiffening)."""
    rho_a: np.ndarray
    counterweight: np.ndarray
    """(n_links, 3): (m, x_c, b) of each link's counterweight (zeros: none)."""
    beta: np.ndarray
    maps: np.ndarray
    pairs: np.ndarray
    n_pairs: np.ndarray
    table: np.ndarray
    """(n_links, 6, NOMINAL_SAMPLES): gamma - turns theta, gamma', gamma'', a_Ox, a_Oy (link frame), N_0."""
    turns: np.ndarray
    omega: float
    joint_second: np.ndarray
    joint_first: np.ndarray
    joint_frame: int
    has_joint: bool
    dof_scale: np.ndarray


def _kernel_arrays(model: FlexibleLinkageModel) -> list[np.ndarray]:
    nl = len(model.beams)
    n_max = model.maps.shape[1]
    out = [np.zeros((nl, n_max, n_max)) for _ in range(4)]
    out += [np.zeros((nl, n_max, 2)), np.zeros((nl, n_max)), np.zeros((nl, n_max))]
    geo = np.zeros((nl, 6, n_max, n_max))
    rho_a = np.zeros(nl)
    beta = np.zeros(nl)
    cws = np.zeros((nl, 3))
    for li, b in enumerate(model.beams):
        arrays = _link_arrays(b.mesh, b.section)
        m_c, x_c, b_c = b.counterweight
        w = np.zeros((6, *arrays[0].shape))
        if model.links.geometric_stiffening:
            w[:3] = link_geometric_moments(b.mesh)
            if m_c > 0.0:  # the jump of P at the counterweight's station and its arm (eq. 19b per unit force)
                w[3] = link_geometric_moments(b.mesh, start=x_c)[0]
                w[4] = _point_arm_stiffness(b.mesh, x_c, b_c, (1.0, 0.0))
                w[5] = _point_arm_stiffness(b.mesh, x_c, b_c, (0.0, 1.0))
        if m_c > 0.0:
            _attach_point_mass(arrays, b.mesh, x_c, b_c, m_c)
            cws[li] = b.counterweight
        m, k, g, mt, p0, h0, h1r = arrays
        if b.basis is not None:
            phi = b.basis
            m, g, mt = (phi.T @ x @ phi for x in (m, g, mt))
            k = np.zeros((3, 3))
            p0, h0, h1r = phi.T @ p0, phi.T @ h0, phi.T @ h1r
            w = np.stack([phi.T @ wq @ phi for wq in w])  # the turning of the axial force (module docstring)
        nc = b.n_coordinates
        for q, x in enumerate((m, k, g, mt)):
            out[q][li, :nc, :nc] = x
        out[4][li, :nc] = p0
        out[5][li, :nc] = h0
        out[6][li, :nc] = h1r
        geo[li, :, :nc, :nc] = w
        rho_a[li] = b.section.mass_per_length
        beta[li] = 2.0 * model.links.damping_ratio / b.first_bending_frequency if b.flexible else 0.0
    return [*out, geo, rho_a, cws, beta]


def nominal_table(
    model: FlexibleLinkageModel, omega: float, samples: int = NOMINAL_SAMPLES
) -> tuple[np.ndarray, ...]:
    """The tabulated nominal motion of the links (module docstring): ``(table, turns)``."""
    theta = 2.0 * np.pi * np.arange(samples) / samples
    nom = nominal_solution(model.linkage, omega, theta, model.counterweights, method="general")
    nl = len(model.beams)
    table = np.zeros((nl, 6, samples))
    turns = np.zeros(nl)
    joints = {j.name: j for j in model.linkage.joints}
    for li, b in enumerate(model.beams):
        gam = np.unwrap(nom.poses[:, li, 2])
        # whole turns per revolution (the crank: 1), from the unwrapped angle over the table and its closing step
        step_end = math.remainder(nom.poses[0, li, 2] - gam[-1], 2.0 * math.pi)
        turns[li] = round((gam[-1] + step_end - gam[0]) / (2.0 * math.pi))
        gd, gdd = nom.angular_velocity[:, li], nom.angular_acceleration[:, li]
        c, s = np.cos(gam), np.sin(gam)
        agx, agy = nom.com_acceleration[:, li, 0], nom.com_acceleration[:, li, 1]
        # a_G = a_O + (gamma'' J - gamma'^2) r_G, r_G = R (l/2, 0) (the body's centre of mass, its counterweight
        # lumped in: r_G from the frame origin)
        if b.counterweight[0] > 0.0:
            rx = nom.com_position[:, li, 0] - nom.poses[:, li, 0]
            ry = nom.com_position[:, li, 1] - nom.poses[:, li, 1]
        else:
            rx, ry = 0.5 * b.length * c, 0.5 * b.length * s
        aox = agx + gdd * ry + gd * gd * rx
        aoy = agy - gdd * rx + gd * gd * ry
        jt = joints[b.points[0]]
        f = nom.joint_forces[jt.name]
        sign = 1.0 if jt.second == b.name else -1.0
        n0 = sign * (c * f[:, 0] + s * f[:, 1])
        table[li] = np.stack([gam - turns[li] * theta, gd, gdd, c * aox + s * aoy, -s * aox + c * aoy, n0])
    return table, turns


def kernel_of(model: FlexibleLinkageModel, omega: float) -> LinkageKernel:
    """The model in the compiled kernel's form at crank speed ``omega``."""
    arrays = _kernel_arrays(model)
    table, turns = nominal_table(model, omega)
    return LinkageKernel(
        np.array([b.n_coordinates for b in model.beams], dtype=np.int64),
        *arrays,
        model.maps,
        model.pairs,
        model.n_pairs,
        table,
        turns,
        float(omega),
        model.joint_second,
        model.joint_first,
        int(model.joint_frame),
        bool(model.links.clearance),
        model.dof_scale,
    )


# ----------------------------------------------------------------------------------------------------------
# compiled kernel


@njit(cache=True)
def _nominal_at(t, km, out):
    """Interpolated nominal motion of every link at ``t``: rows (gamma, gamma', gamma'', a_Ox, a_Oy, N_0)."""
    tab = km.table
    n = tab.shape[2]
    th = km.omega * t
    u = th / (2.0 * math.pi) * n
    k = math.floor(u)
    f = u - k
    w0 = -f * (f - 1.0) * (f - 2.0) / 6.0
    w1 = (f + 1.0) * (f - 1.0) * (f - 2.0) / 2.0
    w2 = -(f + 1.0) * f * (f - 2.0) / 2.0
    w3 = (f + 1.0) * f * (f - 1.0) / 6.0
    k = int(k)
    i0, i1, i2, i3 = (k - 1) % n, k % n, (k + 1) % n, (k + 2) % n
    for li in range(tab.shape[0]):
        for r in range(6):
            out[li, r] = w0 * tab[li, r, i0] + w1 * tab[li, r, i1] + w2 * tab[li, r, i2] + w3 * tab[li, r, i3]
        out[li, 0] += km.turns[li] * th


@njit(cache=True, inline="always")
def _rot(g, gd, gdd):
    c, s = math.cos(g), math.sin(g)
    return (
        c, s, -s, c,
        -s, c, -c, -s,
        gdd * -s - gd * gd * c, gdd * c - gd * gd * s, gdd * -c + gd * gd * s, gdd * -s - gd * gd * c,
    )  # fmt: skip


@njit(cache=True)
def _link_global(km, li, nom, Mg, Cg, Kg, fg):
    """Eq. (29) of link ``li`` into ``Mg, Cg, Kg, fg`` (its coordinates, translation pairs in their joint frames)."""
    n = km.sizes[li]
    M, K, G, Mt = km.mass[li], km.stiffness[li], km.gyroscopic[li], km.translational_mass[li]
    P0, H0, H1R, W = km.rigid_load[li], km.first_moment[li], km.rotary_load[li], km.geometric[li]
    gd, gdd, aox, aoy, n0 = nom[li, 1], nom[li, 2], nom[li, 3], nom[li, 4], nom[li, 5]
    ra = km.rho_a[li]
    p0, p1, p2 = -n0, ra * aox, -0.5 * ra * gd * gd
    m_c, x_c, b_c = km.counterweight[li, 0], km.counterweight[li, 1], km.counterweight[li, 2]
    acx = aox - gdd * b_c - gd * gd * x_c  # the counterweight's rigid acceleration (link frame)
    acy = aoy + gdd * x_c - gd * gd * b_c
    p3, p4, p5 = m_c * acx, -m_c * acx, -m_c * acy  # P's jump beyond x_c; the d'Alembert force on the arm
    beta = km.beta[li]
    for i in range(n):
        for j in range(n):
            Mg[i, j] = M[i, j]
            Cg[i, j] = beta * K[i, j] + 2.0 * gd * G[i, j]
            Kg[i, j] = (
                K[i, j]
                + gdd * G[i, j]
                - gd * gd * Mt[i, j]
                + p0 * W[0, i, j]
                + p1 * W[1, i, j]
                + p2 * W[2, i, j]
                + p3 * W[3, i, j]
                + p4 * W[4, i, j]
                + p5 * W[5, i, j]
            )
        fg[i] = -(P0[i, 0] * aox + P0[i, 1] * aoy) + gd * gd * H0[i] - gdd * H1R[i]
    for q in range(km.n_pairs[li]):
        a, b, fr = km.pairs[li, q, 0], km.pairs[li, q, 1], km.pairs[li, q, 2]
        g, pd, pdd = nom[li, 0], gd, gdd
        if fr >= 0:
            g, pd, pdd = g - nom[fr, 0], pd - nom[fr, 1], pdd - nom[fr, 2]
        t00, t01, t10, t11, d00, d01, d10, d11, q00, q01, q10, q11 = _rot(g, pd, pdd)
        for i in range(n):
            ma, mb = Mg[i, a], Mg[i, b]
            ca, cb = Cg[i, a], Cg[i, b]
            ka, kb = Kg[i, a], Kg[i, b]
            Mg[i, a] = ma * t00 + mb * t10
            Mg[i, b] = ma * t01 + mb * t11
            Cg[i, a] = ca * t00 + cb * t10 + 2.0 * pd * (ma * d00 + mb * d10)
            Cg[i, b] = ca * t01 + cb * t11 + 2.0 * pd * (ma * d01 + mb * d11)
            Kg[i, a] = ka * t00 + kb * t10 + pd * (ca * d00 + cb * d10) + ma * q00 + mb * q10
            Kg[i, b] = ka * t01 + kb * t11 + pd * (ca * d01 + cb * d11) + ma * q01 + mb * q11
        for j in range(n):
            ma, mb = Mg[a, j], Mg[b, j]
            Mg[a, j] = t00 * ma + t10 * mb
            Mg[b, j] = t01 * ma + t11 * mb
            ca, cb = Cg[a, j], Cg[b, j]
            Cg[a, j] = t00 * ca + t10 * cb
            Cg[b, j] = t01 * ca + t11 * cb
            ka, kb = Kg[a, j], Kg[b, j]
            Kg[a, j] = t00 * ka + t10 * kb
            Kg[b, j] = t01 * ka + t11 * kb
        fa, fb = fg[a], fg[b]
        fg[a] = t00 * fa + t10 * fb
        fg[b] = t01 * fa + t11 * fb


@njit(cache=True)
def _assemble(t, km, nom, wk, Mr, Cr, Kr, fr):
    """Reduced ``M, C, K, F`` of eq. (30) at ``t`` (and the nominal motion in ``nom``)."""
    _nominal_at(t, km, nom)
    Mr[:, :] = 0.0
    Cr[:, :] = 0.0
    Kr[:, :] = 0.0
    fr[:] = 0.0
    Mg, Cg, Kg, fg = wk[0], wk[1], wk[2], wk[3]
    for li in range(km.sizes.size):
        n = km.sizes[li]
        _link_global(km, li, nom, Mg, Cg, Kg, fg[:, 0])
        mp = km.maps[li]
        for i in range(n):
            ri = mp[i]
            if ri < 0:
                continue
            fr[ri] += fg[i, 0]
            for j in range(n):
                rj = mp[j]
                if rj < 0:
                    continue
                Mr[ri, rj] += Mg[i, j]
                Cr[ri, rj] += Cg[i, j]
                Kr[ri, rj] += Kg[i, j]


@njit(cache=True)
def _solve_profile(S, B):
    """B <- S^-1 B in place, S overwritten (Gaussian elimination with partial pivoting, as
    :func:`clearance_env.flexible._solve_dense`, restricted to each pivot row's nonzero extent, fill-in included):
    about ``n b^2`` operations for a bandwidth ``b`` (:func:`_band_order`) instead of ``n^3 / 3``. False when
    singular."""
    n = S.shape[0]
    k = B.shape[1]
    last = np.empty(n, dtype=np.int64)  # last nonzero column of each row
    low = np.empty(n, dtype=np.int64)  # last nonzero row of each column
    for r in range(n):
        j = n - 1
        while j > 0 and S[r, j] == 0.0:
            j -= 1
        last[r] = j
    for c in range(n):
        r = n - 1
        while r > 0 and S[r, c] == 0.0:
            r -= 1
        low[c] = r
    for c in range(n):
        p = c
        big = abs(S[c, c])
        lr = low[c]
        for r in range(c + 1, lr + 1):
            v = abs(S[r, c])
            if v > big:
                big, p = v, r
        if big == 0.0 or not math.isfinite(big):
            return False
        if p != c:
            end = max(last[c], last[p])
            for j in range(c, end + 1):
                S[c, j], S[p, j] = S[p, j], S[c, j]
            for j in range(k):
                B[c, j], B[p, j] = B[p, j], B[c, j]
            last[c], last[p] = last[p], last[c]
        inv = 1.0 / S[c, c]
        lc = last[c]
        for j in range(c + 1, lc + 1):  # fill-in: rows up to lr in the pivot row's columns
            if lr > low[j]:
                low[j] = lr
        for r in range(c + 1, lr + 1):
            f = S[r, c] * inv
            if f != 0.0:
                S[r, c] = 0.0
                for j in range(c + 1, lc + 1):
                    S[r, j] -= f * S[c, j]
                if lc > last[r]:
                    last[r] = lc
                for j in range(k):
                    B[r, j] -= f * B[c, j]
    for c in range(n - 1, -1, -1):
        inv = 1.0 / S[c, c]
        lc = last[c]
        for j in range(k):
            v = B[c, j]
            for m in range(c + 1, lc + 1):
                v -= S[c, m] * B[m, j]
            B[c, j] = v * inv
    return True


@njit(cache=True)
def _sel(U, s2, s1, k):
    v = 0.0
    if s2[k] >= 0:
        v += U[s2[k]]
    if s1[k] >= 0:
        v -= U[s1[k]]
    return v


@njit(cache=True)
def _joint(U, V, km):
    s2, s1 = km.joint_second, km.joint_first
    return _sel(U, s2, s1, 0), _sel(U, s2, s1, 1), _sel(V, s2, s1, 0), _sel(V, s2, s1, 1)


@njit(cache=True)
def _joint_at(th, h, j0, j1):
    x0, xd0 = _hermite(th, h, j0[0], j0[2], j1[0], j1[2])
    x1, xd1 = _hermite(th, h, j0[1], j0[3], j1[1], j1[3])
    return x0, x1, xd0, xd1


@njit(cache=True)
def _add_joint_load(km, F, rhs, col):
    s2, s1 = km.joint_second, km.joint_first
    for k in range(2):
        if s2[k] >= 0:
            rhs[s2[k], col] += F[k]
        if s1[k] >= 0:
            rhs[s1[k], col] -= F[k]


@njit(cache=True)
def _step(h, U, V, Acc, a, mats, km, cp, active, v_imp, F, sch, new, Fout, ws):
    """One generalized-alpha step with the contact force condensed (:func:`clearance_env.flexible._step`)."""
    S, sol, d, qs, vs = ws
    cb, cg = _alpha_system(h, U, V, Acc, a, mats, sch, S, sol, d, qs, vs)
    unit = np.eye(2)
    for k in range(2):
        _add_joint_load(km, unit[k], sol, 1 + k)
    if not _solve_profile(S, sol):
        return False
    s2, s1 = km.joint_second, km.joint_first
    f = np.zeros(2)
    if active:
        z = sol[:, 0]
        base = np.zeros(5)
        G = np.zeros((5, 2))
        for r in range(2):
            base[r] = _sel(qs, s2, s1, r) + cb * _sel(z, s2, s1, r)
            base[2 + r] = _sel(vs, s2, s1, r) + cg * _sel(z, s2, s1, r)
            for k in range(2):
                c = sol[:, 1 + k]
                G[r, k] = cb * _sel(c, s2, s1, r)
                G[2 + r, k] = cg * _sel(c, s2, s1, r)
        f[0], f[1] = F[0], F[1]
        y = np.empty(5)
        res = np.empty(2)
        law = np.empty(2)
        J = np.empty((2, 2))
        df = np.empty(2)
        ok = False
        for _it in range(50):
            _joint_state(base, G, f, y)
            _law_loads(y, cp, v_imp, law)
            scale = 1.0
            for k in range(2):
                res[k] = f[k] - law[k]
                scale += abs(law[k])
            if abs(res[0]) + abs(res[1]) < 1e-11 * scale:
                ok = True
                break
            eps = 1e-7 * scale
            for k in range(2):
                f[k] += eps
                _joint_state(base, G, f, y)
                _law_loads(y, cp, v_imp, df)
                f[k] -= eps
                for r in range(2):
                    J[r, k] = (1.0 if r == k else 0.0) - (df[r] - law[r]) / eps
            if not _solve_small(J, res, df):
                break
            for k in range(2):
                f[k] -= df[k]
        if not ok:
            return False
    _alpha_update(sol, f, qs, vs, d, cb, cg, sch, new)
    Fout[0], Fout[1] = f[0], f[1]
    return True


@njit(cache=True)
def _consistent_acceleration(U, V, mats, km, F, out):
    S, rhs = _acceleration_system(U, V, mats)
    n = U.size
    _add_joint_load(km, F, rhs, 0)
    if not _solve_profile(S, rhs):
        return False
    for i in range(n):
        out[i] = rhs[i, 0]
    return True


@njit(cache=True)
def _loads_at_switch(km, cp, U, V, v_imp, active, F):
    j1 = _joint(U, V, km)
    fx, fy, _fn, _ft = contact_force(j1[0], j1[1], j1[2], j1[3], cp, v_imp, active, 0.0)
    F[0], F[1] = fx, fy


@njit(cache=True)
def _integrate(km, cp, run, t_out, log_t, log_kind, acc):
    """Integrate from the centred, undeformed state at t = 0 to ``run.t1`` (:func:`.flexible._flexible_resume`'s
    loop for this model). Returns ``(status, t, nsol, nacc, nrej, out_u, out_v, out_a, out_f, out_mode, j_out)``;
    ``out_f`` the joint force (F_x, F_y, F_n) in the joint frame."""
    has_joint = km.has_joint
    n = km.dof_scale.size
    nl = km.sizes.size
    nmax = km.maps.shape[1]
    wk = np.zeros((4, nmax, nmax))
    nom = np.zeros((nl, 6))
    mats = (np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n)), np.zeros(n))
    U, V, Acc, a = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    new = (np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n))
    Un, Vn, An, an = new
    F = np.zeros(2)
    Fn = np.zeros(2)
    ws = _step_workspace(n, 2)
    n_out = t_out.size
    out_u = np.zeros((n_out, n))
    out_v = np.zeros((n_out, n))
    out_a = np.zeros((n_out, n))
    out_f = np.zeros((n_out, 3))
    out_mode = np.zeros(n_out, dtype=np.bool_)
    fbuf = np.zeros(5)
    v_imp = 0.0
    t = 0.0
    active = False
    _assemble(t, km, nom, wk, *mats)
    _consistent_acceleration(U, V, mats, km, F, Acc)
    a[:] = Acc
    push_force_sample(fbuf, t, 0.0)
    h = run.h0
    adhesive = ADHESIVE[cp.law]
    e = cp.clearance
    hyst = SWITCH_HYSTERESIS * run.joint_scale / e
    scale = km.dof_scale
    sch = run.scheme
    t1, t_start, rtol = run.t1, run.t_start, run.rtol
    joint_tol = rtol * run.joint_scale
    errc = abs(sch.beta - 1.0 / 6.0)
    s2, s1 = km.joint_second, km.joint_first
    nsol, nacc, nrej, status, j_out = 1, 0, 0, END, 0
    while t < t1 and status == END:
        if nacc >= run.max_steps:
            status = STEP_BUDGET
            break
        if h > run.max_step:
            h = run.max_step
        if t + h > t1:
            h = t1 - t
        if h < 1e-15 * max(1.0, t):
            status = STEP_UNDERFLOW
            break
        _assemble(t + h, km, nom, wk, *mats)
        ok = _step(h, U, V, Acc, a, mats, km, cp, active, v_imp, F, sch, new, Fn, ws)
        nsol += 1
        if not ok:
            h *= 0.25
            nrej += 1
            continue
        err = 0.0
        for i in range(n):
            ei = h * h * errc * (An[i] - Acc[i]) / (rtol * e * scale[i])
            err += ei * ei
        err = math.sqrt(err / n)
        if has_joint:
            ex = h * h * errc * (_sel(An, s2, s1, 0) - _sel(Acc, s2, s1, 0)) / joint_tol
            ey = h * h * errc * (_sel(An, s2, s1, 1) - _sel(Acc, s2, s1, 1)) / joint_tol
            err = max(err, math.sqrt(ex * ex + ey * ey))
        if not math.isfinite(err):
            status = NON_FINITE
            break
        if err > 1.0:
            h *= max(0.2, 0.9 * err ** (-1.0 / 3.0))
            nrej += 1
            continue
        switched = False
        th_end = 1.0
        if has_joint:
            j0 = _joint(U, V, km)
            j1 = _joint(Un, Vn, km)
            switched, th_end = _switch_in_step(h, j0, j1, cp, v_imp, active, hyst)
        t_end = t + th_end * h
        if has_joint:
            f_lo, f_hi = _step_force_extremes(fbuf, t, h, th_end, j0, j1, cp, v_imp, active)
        else:
            f_lo, f_hi = 0.0, 0.0
        while j_out < n_out and t_out[j_out] <= t_end:
            th_o = (t_out[j_out] - t) / h
            for i in range(n):
                out_u[j_out, i], out_v[j_out, i] = _hermite(th_o, h, U[i], V[i], Un[i], Vn[i])
                out_a[j_out, i] = (1.0 - th_o) * Acc[i] + th_o * An[i]
            if has_joint:
                y0, y1, yd0, yd1 = _joint_at(th_o, h, _joint(U, V, km), _joint(Un, Vn, km))
                fx, fy, fnn, _ftt = contact_force(y0, y1, yd0, yd1, cp, v_imp, active, 0.0)
                out_f[j_out, 0], out_f[j_out, 1], out_f[j_out, 2] = fx, fy, fnn
            out_mode[j_out] = active
            j_out += 1
        if not adhesive:
            f_lo = max(f_lo, 0.0)
        record_interval(acc, t, t_end, t_start, active, f_lo, f_hi)
        nacc += 1
        if switched:
            for i in range(n):
                U[i], V[i] = _hermite(th_end, h, U[i], V[i], Un[i], Vn[i])
        else:
            for i in range(n):
                U[i], V[i], Acc[i], a[i] = Un[i], Vn[i], An[i], an[i]
            F[0], F[1] = Fn[0], Fn[1]
        t = t_end
        if switched:
            active = not active
            j1 = _joint(U, V, km)
            if active:
                dd = math.sqrt(j1[0] ** 2 + j1[1] ** 2)
                v_imp = (j1[0] * j1[2] + j1[1] * j1[3]) / dd if dd > 0 else 0.0
            if not record_transition(acc, log_t, log_kind, t, t_start, IMPACT if active else LOSS):
                status = EVENT_LOG_FULL
                break
            _assemble(t, km, nom, wk, *mats)
            _loads_at_switch(km, cp, U, V, v_imp, active, F)
            _consistent_acceleration(U, V, mats, km, F, Acc)
            nsol += 1
            a[:] = Acc
            reset_force_samples(fbuf)
            push_force_sample(fbuf, t, contact_force(j1[0], j1[1], j1[2], j1[3], cp, v_imp, active, 0.0)[2])
        else:
            h *= min(2.0, max(0.2, 0.9 * (err if err > 1e-12 else 1e-12) ** (-1.0 / 3.0)))
    return status, t, nsol, nacc, nrej, out_u, out_v, out_a, out_f, out_mode, j_out


@njit(cache=True)
def _link_residual(t, km, li, U, V, A, nom, wk, out):
    """The link's own eq. (29) residual ``M_g U'' + C_g U' + K_g U - f_g`` over its coordinates at ``t`` (the
    generalized force the rest of the mechanism and the supports apply to it)."""
    _nominal_at(t, km, nom)
    Mg, Cg, Kg, fg = wk[0], wk[1], wk[2], wk[3]
    _link_global(km, li, nom, Mg, Cg, Kg, fg[:, 0])
    mp = km.maps[li]
    n = km.sizes[li]
    for i in range(n):
        r = -fg[i, 0]
        for j in range(n):
            rj = mp[j]
            if rj >= 0:
                r += Mg[i, j] * A[rj] + Cg[i, j] * V[rj] + Kg[i, j] * U[rj]
        out[i] = r


@njit(cache=True)
def _sampled(km, t_out, out_u, out_v, out_a, n_done):
    """At the samples: every link's eq. (29) residual over its coordinates (:func:`_link_residual`: the
    generalized force the rest of the mechanism applies to it, rows as assembled: joint-frame translations at its
    translation pairs, link frame elsewhere), every link's coordinates in its own frame, and the links' angles."""
    nl = km.sizes.size
    nmax = km.maps.shape[1]
    wk = np.zeros((4, nmax, nmax))
    nom = np.zeros((nl, 6))
    resid = np.zeros((n_done, nl, nmax))
    local = np.zeros((n_done, nl, nmax))
    angles = np.zeros((n_done, nl))
    for k in range(n_done):
        U, V, A = out_u[k], out_v[k], out_a[k]
        for li in range(nl):
            _link_residual(t_out[k], km, li, U, V, A, nom, wk, resid[k, li])
        for li in range(nl):
            angles[k, li] = nom[li, 0]
            mp = km.maps[li]
            for i in range(km.sizes[li]):
                local[k, li, i] = U[mp[i]] if mp[i] >= 0 else 0.0
            for q in range(km.n_pairs[li]):
                a, b, fr = km.pairs[li, q, 0], km.pairs[li, q, 1], km.pairs[li, q, 2]
                g = nom[li, 0] - (nom[fr, 0] if fr >= 0 else 0.0)
                c, s = math.cos(g), math.sin(g)
                ua, ub = local[k, li, a], local[k, li, b]
                local[k, li, a] = c * ua + s * ub
                local[k, li, b] = -s * ua + c * ub
    return resid, local, angles


def _to_fixed(angle: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Joint-frame components (``U = T(angle) U_fixed``) back to the fixed frame: ``T^T v``."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]], -1)


def _to_frame(angle: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Fixed-frame components into a frame at ``angle``: ``T(angle) v``."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1]], -1)


class _Reactions:
    """Joint forces from the links' residuals (module docstring, Outputs), fixed frame, ``(n, 2)`` [N].

    A flexible link's rows at a joint node are the force on it there. A rigid link's rows ``(u_x, u_y(0),
    u_y(l))`` (link frame) hold ``F_0x + F_lx``, ``F_0y``, ``F_ly`` of the forces at its two ends: the force at
    one end is its transverse row and the axial row less the other end's axial force, which comes from the body on
    the other side (a flexible link's rows, the contact force, or the next rigid link's rows in turn)."""

    def __init__(
        self, model: FlexibleLinkageModel, resid: np.ndarray, angles: np.ndarray, contact: np.ndarray
    ):
        self.model, self.resid, self.angles, self.contact = model, resid, angles, contact
        self.names = [b.name for b in model.beams]
        self.joints = {j.name: j for j in model.linkage.joints}
        self.n = resid.shape[0]

    def _frame_angle(self, fr: int) -> np.ndarray:
        return self.angles[:, fr] if fr >= 0 else np.zeros(self.n)

    def _own_rows(self, li: int, joint: str) -> np.ndarray:
        """Force on the flexible link ``li`` at ``joint`` from its own rows."""
        b = self.model.beams[li]
        cx, cy = b.end_translations[b.points.index(joint)]
        rows = self.resid[:, li, [cx, cy]]
        angle = self.angles[:, li]  # link frame unless the node is a translation pair in a joint frame
        for q in range(int(self.model.n_pairs[li])):
            if self.model.pairs[li, q, 0] == cx and self.model.pairs[li, q, 1] == cy:
                angle = self._frame_angle(int(self.model.pairs[li, q, 2]))
        return _to_fixed(angle, rows)

    def _rigid_rows(self, li: int, joint: str, depth: int) -> np.ndarray:
        """Force on the rigid link ``li`` at ``joint``: its rows less the other end's axial force."""
        b = self.model.beams[li]
        e = b.points.index(joint)
        other = self.from_partner(li, b.points[1 - e], depth + 1)
        other_link = _to_frame(self.angles[:, li], other)
        r = self.resid[:, li]
        local = np.stack([r[:, 0] - other_link[:, 0], r[:, 1 + e]], -1)
        return _to_fixed(self.angles[:, li], local)

    def _static(self, li: int) -> bool:
        """The rigid driven crank: no coordinate, its rows hold the motor's unknown reaction."""
        return li == self.model.driver and not self.model.beams[li].flexible

    def on_link(self, li: int, joint: str, depth: int = 0) -> np.ndarray:
        """Force on link ``li`` at ``joint``."""
        if self.model.beams[li].flexible:
            return self._own_rows(li, joint)
        if self._static(li):
            return self.from_partner(li, joint, depth)
        return self._rigid_rows(li, joint, depth)

    def from_partner(self, li: int, joint: str, depth: int = 0) -> np.ndarray:
        """Force on link ``li`` at ``joint`` from the body on the joint's other side (NaN: not determined, a ground
        pin's reaction on a rigid link)."""
        jt = self.joints[joint]
        role = "first" if jt.first == self.names[li] else "second"
        partner = jt.second if role == "first" else jt.first
        if self.model.links.clearance and joint == self.model.joint:
            f = _to_fixed(self._frame_angle(self.model.joint_frame), self.contact)
            return f if role == "second" else -f
        lp = self.names.index(partner) if partner != GROUND else -1
        if lp < 0 or self._static(lp) or depth > len(self.names):
            return np.full((self.n, 2), math.nan)
        return -self.on_link(lp, joint, depth + 1)

    def driving_torque(self) -> np.ndarray:
        """The motor's torque: the reaction at a flexible crank's clamped slope, or ``l2`` times the transverse
        force the rigid crank's tip takes beyond its own inertia (its row ``u_y(l)`` less the joint's force)."""
        drv = self.model.driver
        b = self.model.beams[drv]
        if b.flexible:
            return self.resid[:, drv, 2].copy()
        tip = _to_frame(self.angles[:, drv], self.from_partner(drv, b.points[1]))
        return b.length * (self.resid[:, drv, 2] - tip[:, 1])

    def joint_force(self, joint: str) -> np.ndarray:
        """Force on the joint's second body from its first."""
        jt = self.joints[joint]
        sides = [
            (self.names.index(b), sign) for b, sign in ((jt.second, 1.0), (jt.first, -1.0)) if b != GROUND
        ]
        sides.sort(key=lambda side: not self.model.beams[side[0]].flexible)  # a flexible side's rows first
        force = np.full((self.n, 2), math.nan)
        for li, sign in sides:
            force = sign * self.on_link(li, joint)
            if np.all(np.isfinite(force)):
                break
        return force


def _midspan(beam: LinkageBeam, local: np.ndarray) -> np.ndarray:
    """Transverse deflection at l/2 relative to the chord through the deformed ends [m] (link frame)."""
    if not beam.flexible:
        return np.zeros(local.shape[0])
    u = local[:, : beam.n_coordinates]
    mid = beam.mesh.interpolate(u, [0.5 * beam.length])[:, 0, 1]
    end = beam.mesh.n_dofs - 4
    return mid - 0.5 * (u[:, 1] + u[:, end + 1])


def simulate_flexible_linkage(
    scenario: Scenario,
    *,
    links: FlexibleLinks | None = None,
    revolutions: float = 4.0,
    transient_revolutions: float = 1.0,
    samples_per_revolution: int = 3600,
    options: FlexibleOptions | None = None,
    effective_mass: float | None = None,
) -> SimulationResult:
    """Simulate a linkage of binary links (any subset flexible) with its clearance joint from the centred,
    undeformed start (module docstring). :func:`clearance_env.flexible.simulate_flexible` dispatches every
    mechanism but the slider-crank here.

    Parameters
    ----------
    scenario : Scenario
        Mechanism (a ``FourBar`` or a ``Linkage`` of binary links and revolute joints), clearance joint, speed.
    links : FlexibleLinks, optional
        Material, section, mesh, damping; ``flexible`` names the flexible links (default: every moving link), the
        others rigid. The crank (the driven body) takes ``crank_youngs_modulus`` and ``elements_crank``, every other
        link ``youngs_modulus`` and ``elements_coupler``.
    revolutions, transient_revolutions, samples_per_revolution, options, effective_mass
        As for :func:`clearance_env.flexible.simulate_flexible`.

    Returns
    -------
    SimulationResult
        ``extras``: ``midspan_deflections`` (link name -> [m], every link; zero for a rigid one),
        ``midspan_deflection`` (the coupler's, or the first flexible link's when there is no coupler),
        ``first_bending_frequencies`` (flexible link -> [rad/s]), ``flexible_links``, ``model``, ``dofs``.
    """
    from .rigid import _nominal_scales, mechanism_type

    options = options or FlexibleOptions()
    links = links or FlexibleLinks()
    if not isinstance(links, FlexibleLinks):
        raise ValueError(f"links = {links!r} must be a FlexibleLinks")
    model = build_linkage_model(scenario, links)
    omega = scenario.omega
    grid = run_grid(
        omega, revolutions, transient_revolutions, samples_per_revolution, options.event_capacity(revolutions)
    )
    reference_force, m0 = _nominal_scales(scenario)
    m_eff = m0 if effective_mass is None else float(effective_mass)
    contact = resolve_contact(scenario.joint.contact, scenario.clearance, m_eff, scenario.joint.pin_radius)
    scales = contact_scales(scenario, contact, m_eff, reference_force)
    run = FlexRunSettings(
        t1=grid.t_end,
        t_start=grid.t_start,
        h0=1e-6 * grid.period,
        rtol=float(options.rtol),
        joint_scale=_joint_error_scale(scenario, contact, m_eff, reference_force, options.error_scale),
        max_step=options.max_step_fraction * grid.period,
        max_steps=options.step_budget(revolutions, scales.frequency, omega),
        scheme=GeneralizedAlpha.from_spectral_radius(float(options.spectral_radius)),
    )
    wall = time.perf_counter()
    km = kernel_of(model, omega)
    t_out, log_t, log_kind = grid.t_out, grid.log_t, grid.log_kind
    acc = new_accumulator()
    status, t_reached, nsol, nacc, nrej, out_u, out_v, out_a, out_f, out_mode, n_done = _integrate(
        km, contact.params, run, t_out, log_t, log_kind, acc
    )
    resid, local, angles = _sampled(km, t_out, out_u, out_v, out_a, n_done)
    reactions = _Reactions(model, resid, angles, out_f[:n_done, :2])
    torque = reactions.driving_torque()
    wall = time.perf_counter() - wall
    t = t_out[:n_done]
    frame_angle = angles[:, model.joint_frame] if model.joint_frame >= 0 else np.zeros(n_done)
    u = out_u[:n_done]
    s2, s1 = model.joint_second, model.joint_first

    def side(sel: np.ndarray, k: int) -> np.ndarray:
        return u[:, sel[k]] if sel[k] >= 0 else np.zeros(n_done)

    x_joint = np.stack([side(s2, 0) - side(s1, 0), side(s2, 1) - side(s1, 1)], -1)
    x = _to_fixed(frame_angle, x_joint)
    if links.clearance:
        force = _to_fixed(frame_angle, out_f[:n_done, :2])
        normal = out_f[:n_done, 2].copy()
        in_contact = out_mode[:n_done].copy()
        stats = ContactStatistics.from_log(
            acc, log_t, log_kind, omega, run.t_start, min(float(t_reached), run.t1), reference_force
        )
    else:  # ideal pin: the reaction of its tied coordinates, statistics of the sampled force
        force = reactions.joint_force(model.joint)
        normal = np.hypot(force[:, 0], force[:, 1])
        in_contact = np.ones(n_done, dtype=bool)
        stats = statistics_from_trace(t, normal, omega, run.t_start, -np.inf, reference_force)
    n_log = int(acc[N_LOG])
    deflections = {b.name: _midspan(b, local[:, li]) for li, b in enumerate(model.beams)}
    flexible_names = tuple(b.name for b in model.beams if b.flexible)
    main = "coupler" if "coupler" in deflections else flexible_names[0]
    return SimulationResult(
        model="flexible",
        status=0 if status == END else -1,
        message=status_message(status, "FlexibleOptions"),
        nfev=int(nsol),
        nsteps=int(nacc),
        nrejected=int(nrej),
        t=t,
        crank_angle=omega * t,
        contact_force=force,
        normal_force=normal,
        penetration=np.hypot(x[:, 0], x[:, 1]) - scenario.clearance,
        in_contact=in_contact,
        journal_offset=x,
        driving_torque=torque,
        slider_force=None,
        statistics=stats,
        steady_start=run.t_start,
        event_times=log_t[:n_log].copy(),
        event_kinds=log_kind[:n_log].copy(),
        extras={
            "wall_time_s": wall,
            "effective_mass": m_eff,
            "contact": contact,
            "midspan_deflection": deflections[main],
            "midspan_deflections": deflections,
            "first_bending_frequencies": {
                b.name: b.first_bending_frequency for b in model.beams if b.flexible
            },
            "first_bending_frequency": next(
                (b.first_bending_frequency for b in model.beams if b.name == main), math.nan
            ),
            "flexible_links": flexible_names,
            "dofs": u,
            "model": model,
        },
        mechanism=mechanism_type(scenario.mechanism),
        joint=str(scenario.joint.name),
    )
