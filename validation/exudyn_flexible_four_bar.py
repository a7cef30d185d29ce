r"""Exudyn model of the crank-rocker four-bar with flexible links (ANCF cable coupler, optionally rocker).

Run from the repository root: ``python -m validation.exudyn_flexible_four_bar`` (needs the optional extras
``validate`` and ``plot``; ``--help`` lists the options). It writes
``results/exudyn_flexible_four_bar_comparison.md`` (tables) and ``.png`` (figure) and prints the tables.
``tests/validation/test_exudyn_flexible_four_bar.py`` runs short pieces of it.

The mechanism
-------------
The four-bar of ``examples/four_bar.toml`` (:data:`validation.exudyn_four_bar.EXAMPLE`: O2 at the origin, O4
at ``(d, 0)``, crank O2-A ``l2``, coupler A-B ``l3``, rocker O4-B ``l4``, open branch), the crank driven at
constant ``omega`` from ``theta = 0``, no gravity, no friction, no counterweight. The nominal (rigid, ideal-joint)
kinematics and reactions are the closed form of :mod:`validation.exudyn_four_bar` (two-circle positions,
differentiated loop equation, Newton-Euler per link), coded there independently of the package and of Exudyn.

The Exudyn model (:func:`build_model`)
--------------------------------------
* Crank, rigid: ``ObjectRigidBody2D`` (centre of mass mid-link, ``m2 l2^2 / 12``), ideal revolute joint to the
  ground at O2, rotation ``omega t`` prescribed (:func:`validation.common.add_driven_crank`).
* Coupler, flexible: ``n3`` (``--elements``, default 8) ``ObjectANCFCable2D`` elements from A to B on
  ``NodePoint2DSlope1`` nodes (:func:`validation.exudyn_flexible._cable`: cubic Hermite position field with
  position and slope coordinates, Euler-Bernoulli, geometrically exact, no rotary inertia). A uniform line mass
  ``rho A l3 = m3`` has its centre of mass at mid-link and the centroidal inertia ``m3 l3^2 / 12``: the rigid
  four-bar's defaults, which the flexible links therefore require.
* Rocker: rigid (``ObjectRigidBody2D``, ``m4 l4^2 / 12``) or flexible (``--rocker-elements`` ANCF cable
  elements from O4 to B, same section rules).
* Sections, the package's conventions (``docs/models/flexible.md``): steel, ``rho = 7850 kg/m^3``,
  ``E = 207 GPa``; ``A = m / (rho l)`` from each link's mass, rectangular in-plane depth ``d = 5 mm``,
  ``I = A d^2 / 12`` (:class:`validation.exudyn_flexible.Section`).
* Structural damping, stiffness proportional ``C = beta K``: Exudyn's cable has the bending moment
  ``EI kappa + d_b kappa_dot`` and axial force ``EA eps + d_a eps_dot``; with ``d_b = beta EI``, ``d_a = beta EA``
  it acts on the strains only, so rigid motion is undamped. Each flexible link has its own
  ``beta = 2 zeta / w1`` with ``zeta = 0.02`` at ``w1``, that link's first pinned-pinned Euler-Bernoulli bending
  mode of the bare beam, ``w1 = (pi / l)^2 sqrt(EI / (rho A))`` (:func:`structural_damping`), as the package
  damps each link at its own first mode (``clearance_env.flexible_linkage``); each ANCF element takes its link's
  ``d_b`` and ``d_a``. With ``A = m / (rho l)`` and ``I = A d^2 / 12``, ``w1 = (pi / l)^2 d sqrt(E / (12 rho))``
  does not depend on the mass: the rocker's ``beta`` is ``(l4 / l3)^2`` of the coupler's.
* Joints: ideal revolute joints (``ObjectJointRevolute2D``, position-only: an ANCF end's slope is free, i.e. the
  links are pinned) at B (coupler end, rocker end) and O4 (ground, rocker root). Joint A: ideal, or the
  clearance: the Kelvin-Voigt connector of :mod:`validation.common`
  (``F_n = max(0, k delta + c delta_dot)`` for ``delta = |x| - e > 0``, ``x`` = coupler's A node minus the crank
  pin, ``-F_n n`` on the coupler) with the explicit ``c`` of :mod:`validation.exudyn_four_bar`
  (``c = 2 zeta_c sqrt(k M0)``, ``zeta_c = 0.1``, ``k = 1e8 N/m``).
* Start at ``theta = 0``: every link straight and undeformed in its nominal position, every node and body with
  the nominal rigid velocities, the journal centred on the pin.

Solved by generalized-alpha (index 3, ``rho_inf = 0.9``, modified Newton 1e-8 rel. / 1e-8 N abs., fixed step,
``adaptiveStep`` as a safety net), as the other Exudyn checks.

Outputs (:class:`FlexFourBarRun`)
---------------------------------
* The force at A on the coupler from the crank (``-`` Exudyn's ``Force`` output of the joint or connector, the
  convention fixed by :mod:`validation.exudyn_four_bar`'s ideal-joint check); its magnitude ``|F_A|``.
* Midspan deflection of the coupler (and of a flexible rocker) relative to its chord:
  ``n . (r(l/2) - (r_0 + r_l) / 2)``, ``n`` the chord's unit normal (+90 deg from the chord's direction A -> B,
  O4 -> B); the package's ``extras["midspan_deflections"][link]`` (transverse displacement at ``l/2`` relative to
  the chord through the deformed ends, in the nominal link frame: x from A to B, from O4 to B) is the same
  quantity to first order.

Quasi-static deflection (:func:`quasi_static_deflection`, the physical law the tests check)
---------------------------------------------------------------------------------------------
Well below the first bending mode a pinned-pinned link deflects under its own d'Alembert load. The rigid
acceleration of the coupler's material point at ``x`` from A, normal to the chord, is
``a_n(x) = a_A . n3 + alpha3 x``: linear in ``x``. The antisymmetric part of a linear load leaves the midspan of
a simply supported beam in place, so its deflection there is that of the uniform load ``q = -rho A a_n(l/2)``:
``delta3 = 5 q l3^4 / (384 EI) = -5 m3 a_n(G3) l3^3 / (384 EI3)``. For the rocker (pinned at O4, which does
not move) ``a_n(G4) = alpha4 l4 / 2``. At constant crank speed ``a_n`` at a given crank angle scales as
``omega^2``, so does ``delta``. Neglected: dynamic amplification, of relative order ``(k omega / w1)^2`` for the
``k``-th harmonic, and the axial force's geometric effect, of order ``P / P_Euler`` (``P_Euler = pi^2 EI / l^2``):
both grow as ``omega^2``.

The compared quantities and the package's side
----------------------------------------------
* Stiff limit (the check available now): Exudyn with every flexible link's E x 1e4 (``--stiff-factor``)
  against the package's rigid four-bar: with ideal joints the package's nominal reaction at A
  (:func:`clearance_env.mechanism.analysis.joint_load_and_rate`), with the clearance
  :func:`clearance_env.rigid.simulate_rigid` on ``Scenario(mechanism=FourBar(...))`` with the same explicit
  ``c`` (:func:`validation.exudyn_four_bar.package_scenario`). The clearance case is repeated with links ten
  times stiffer still and at half the step, to tell the links' remaining compliance from the step's error. The
  stiff runs use a looser Newton absolute tolerance (:data:`STIFF_NEWTON_ABSOLUTE_TOLERANCE`).
* Steel: the package's flexible four-bar, ``simulate_flexible(scenario, links=FlexibleLinks(flexible=(...),
  clearance=..., rotary_inertia=False))`` (:func:`run_package_flexible`; no rotary inertia, as Exudyn's cable),
  its default mesh. Both codes damp each link at ``zeta = 0.02`` of its own first pinned-pinned mode (the
  package's ``w1`` from its finite-element beam, Exudyn's the Euler-Bernoulli closed form; the report lists
  both).
  Where the package lacks the model, the report says "the package's flexible four-bar is not available" with
  the package's own message.
* Convergence: every case at the step halved and at the element count doubled (coupler and rocker).
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from clearance_env.contact import ResolvedContact
from clearance_env.params import Counterweight
from clearance_env.simulation import ContactStatistics, SimulationResult, statistics_from_trace

from .common import (
    FloatArray,
    add_clearance_connector,
    add_driven_crank,
    add_output_arguments,
    banner,
    check_contact_law,
    command_line,
    eii,
    exu,
    last_revolution,
    load_average,
    markdown_table,
    pyplot,
    require_matplotlib,
    save_figure,
    simulation_settings,
    solve,
    solver_counts,
    stored_sensor,
    trace_difference,
    versions_bullet,
)
from .exudyn_flexible import DAMPING_RATIO, STEEL_E, Section, _cable
from .exudyn_four_bar import (
    EXAMPLE,
    Case,
    FourBarData,
    default_cases,
    four_bar_kinematics,
    four_bar_pin_forces,
    package_scenario,
)

MODULE = "validation.exudyn_flexible_four_bar"
STIFF_FACTOR = 1e4
"""E multiplier of the 'practically rigid' Exudyn runs compared with the package's rigid four-bar."""
FLEXIBLE_BODIES = ("coupler", "rocker")
"""The links this model can make flexible (the crank carries the prescribed rotation and stays rigid)."""
STIFF_NEWTON_ABSOLUTE_TOLERANCE = 1e-2
"""Exudyn's Newton absolute tolerance [N per coordinate] of the stiff-limit runs: at E x 1e4 a coupler element's
axial stiffness EA / L_e is about 3e13 N/m, so a round-off of 1e-17 m in a nodal position leaves a residual of
about 3e-4 N, above the steel runs' 1e-8 N (Exudyn then fails to converge); 1e-2 N is 30 times that round-off
and 1e-6 of the smallest pin force."""
NOT_AVAILABLE = "the package's flexible four-bar is not available"


class PackageUnavailable(RuntimeError):
    """The package has no flexible four-bar (``FlexibleLinks(flexible=...)`` on a ``FourBar`` scenario)."""


# ----------------------------------------------------------------------------------------------------------
# settings, sections, damping


@dataclass(frozen=True)
class FlexFourBarSettings:
    """One Exudyn run of the flexible four-bar: model options and time integration."""

    step: float
    """Fixed time step h [s]."""
    coupler_elements: int = 8
    """ANCF elements of the coupler (>= 2, even: a node at midspan)."""
    rocker_elements: int = 0
    """ANCF elements of the rocker; 0: rigid rocker."""
    clearance: bool = True
    """False: ideal revolute joint at A."""
    youngs_modulus: float = STEEL_E
    """E of the flexible links [Pa]."""
    damping_ratio: float = DAMPING_RATIO
    """zeta of the stiffness-proportional damping of each flexible link at its own first pinned-pinned mode."""
    spectral_radius: float = 0.9
    newton_relative_tolerance: float = 1e-8
    newton_absolute_tolerance: float = 1e-8

    def __post_init__(self) -> None:
        if not self.step > 0.0:
            raise ValueError(f"FlexFourBarSettings.step = {self.step!r}: must be > 0 s")
        if self.coupler_elements < 2 or self.coupler_elements % 2:
            raise ValueError(
                f"FlexFourBarSettings.coupler_elements = {self.coupler_elements!r}: allowed even numbers >= 2"
            )
        if self.rocker_elements != 0 and (self.rocker_elements < 2 or self.rocker_elements % 2):
            raise ValueError(
                f"FlexFourBarSettings.rocker_elements = {self.rocker_elements!r}: allowed 0 (rigid) or even "
                "numbers >= 2"
            )
        if not self.youngs_modulus > 0.0:
            raise ValueError(f"FlexFourBarSettings.youngs_modulus = {self.youngs_modulus!r}: must be > 0 Pa")
        if not 0.0 <= self.damping_ratio <= 1.0:
            raise ValueError(f"FlexFourBarSettings.damping_ratio = {self.damping_ratio!r}: allowed [0, 1]")

    @property
    def flexible(self) -> tuple[str, ...]:
        """Names of the flexible links, as the package's ``FlexibleLinks.flexible`` takes them."""
        return ("coupler", "rocker") if self.rocker_elements else ("coupler",)

    def label(self) -> str:
        rocker = "rigid rocker" if self.rocker_elements == 0 else f"{self.rocker_elements}-el. rocker"
        joint = "clearance" if self.clearance else "ideal A"
        return f"{joint}, {self.coupler_elements}-el. coupler, {rocker}, h = {self.step:.3g} s"


def structural_damping(
    data: FourBarData, youngs_modulus: float, zeta: float, body: str = "coupler"
) -> tuple[float, float]:
    """``beta = 2 zeta / w1`` [s] and ``w1`` [rad/s] of link ``body`` (coupler or rocker), ``w1`` its own
    pinned-pinned Euler-Bernoulli mode.

    Raises
    ------
    ValueError
        When ``body`` is not one of :data:`FLEXIBLE_BODIES`.
    """
    if body not in FLEXIBLE_BODIES:
        raise ValueError(f"structural_damping: body = {body!r}; allowed {', '.join(FLEXIBLE_BODIES)}")
    length, mass = getattr(data, f"{body}_length"), getattr(data, f"{body}_mass")
    w1 = Section.of_link(length, mass, youngs_modulus).pinned_frequency()
    return 2.0 * zeta / w1, w1


def link_damping(data: FourBarData, settings: FlexFourBarSettings) -> dict[str, float]:
    """``beta`` [s] of each flexible link of ``settings``, at its own first mode (:func:`structural_damping`)."""
    return {
        body: structural_damping(data, settings.youngs_modulus, settings.damping_ratio, body)[0]
        for body in settings.flexible
    }


def require_uniform_links(data: FourBarData, flexible: Sequence[str]) -> None:
    """A flexible link is a uniform line mass: centre of mass mid-link, centroidal inertia ``m l^2 / 12``.

    Raises
    ------
    ValueError
        Naming the link and the value when ``data`` gives a flexible link another centre of mass or inertia.
    """
    for body in flexible:
        if body not in FLEXIBLE_BODIES:
            raise ValueError(f"flexible link {body!r}: allowed {', '.join(FLEXIBLE_BODIES)}")
        length, mass = getattr(data, f"{body}_length"), getattr(data, f"{body}_mass")
        com, inertia = getattr(data, f"{body}_com"), getattr(data, f"{body}_inertia")
        if abs(com[0] - 0.5 * length) > 1e-12 * length or abs(com[1]) > 1e-12 * length:
            raise ValueError(
                f"FourBarData.{body}_com = {com}: a flexible (uniform) link needs ({0.5 * length}, 0)"
            )
        uniform = mass * length**2 / 12.0
        if abs(inertia - uniform) > 1e-9 * uniform:
            raise ValueError(
                f"FourBarData.{body}_inertia = {inertia!r}: a flexible (uniform) link needs m l^2 / 12 = {uniform!r}"
            )


# ----------------------------------------------------------------------------------------------------------
# Exudyn model


@dataclass(frozen=True)
class Sensors:
    """Exudyn sensor numbers: force at A, and per flexible link its first, last and midspan points."""

    force: int
    coupler: tuple[int, int, int]
    rocker: tuple[int, int, int] | None


def build_model(
    data: FourBarData,
    omega: float,
    contact: ResolvedContact | None,
    settings: FlexFourBarSettings,
) -> tuple[Any, Any, Sensors]:
    """Exudyn SystemContainer, MainSystem and sensors of the flexible four-bar (module docstring).

    Joint A is ideal when ``settings.clearance`` is False (``contact`` is then not used). Each flexible link is
    damped at its own first mode (:func:`link_damping`).
    """
    require_uniform_links(data, settings.flexible)
    beta = link_damping(data, settings)
    if settings.clearance and contact is None:
        raise ValueError(
            "build_model: settings.clearance = True needs the contact law (contact = None given)"
        )
    kin = four_bar_kinematics(data, omega, np.array([0.0]))
    l3, l4 = data.coupler_length, data.rocker_length
    e = settings.youngs_modulus

    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddObject(eii.ObjectGround())
    n_ground = mbs.AddNode(eii.NodePointGround())
    m_gc = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n_ground, coordinate=0))

    m_pin = add_driven_crank(
        mbs,
        ground,
        m_gc,
        data.crank_length,
        data.crank_mass,
        float(data.crank_inertia),  # type: ignore[arg-type]
        omega,
        data.crank_com,
    )

    def node_marker(node: int) -> int:
        return int(mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=node)))

    pos = exu.OutputVariableType.Position

    def point_sensors(nodes: list[int], elements: list[int], le: float, n: int) -> tuple[int, int, int]:
        i_mid = n // 2
        return (
            int(
                mbs.AddSensor(eii.SensorNode(nodeNumber=nodes[0], outputVariableType=pos, storeInternal=True))
            ),
            int(
                mbs.AddSensor(
                    eii.SensorNode(nodeNumber=nodes[-1], outputVariableType=pos, storeInternal=True)
                )
            ),
            int(
                mbs.AddSensor(
                    eii.SensorNode(nodeNumber=nodes[i_mid], outputVariableType=pos, storeInternal=True)
                )
            ),
        )

    # coupler: ANCF cable A -> B, moving rigidly with the nominal motion
    sec3 = Section.of_link(l3, data.coupler_mass, e)
    a0 = (float(kin.a[0, 0]), float(kin.a[0, 1]))
    va0 = (float(kin.v_a[0, 0]), float(kin.v_a[0, 1]))
    n3 = settings.coupler_elements
    c_nodes, c_elements, c_le = _cable(
        mbs, sec3, n3, a0, va0, float(kin.phi3[0]), float(kin.w3[0]), beta["coupler"]
    )
    m_journal = node_marker(c_nodes[0])
    m_coupler_b = node_marker(c_nodes[-1])
    coupler_sensors = point_sensors(c_nodes, c_elements, c_le, n3)

    # rocker: rigid body, or ANCF cable O4 -> B
    m_ground_o4 = int(
        mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=ground, localPosition=[data.ground_length, 0.0, 0.0]))
    )
    rocker_sensors = None
    if settings.rocker_elements == 0:
        com4 = data.rocker_com
        assert com4 is not None
        g4, vg4, _ = kin.point("rocker", com4, omega)
        node = mbs.AddNode(
            eii.NodeRigidBody2D(
                referenceCoordinates=[g4[0, 0], g4[0, 1], float(kin.phi4[0])],
                initialVelocities=[vg4[0, 0], vg4[0, 1], float(kin.w4[0])],
            )
        )
        rocker = mbs.AddObject(
            eii.ObjectRigidBody2D(nodeNumber=node, mass=data.rocker_mass, inertia=float(data.rocker_inertia))  # type: ignore[arg-type]
        )
        m_rocker_b = int(
            mbs.AddMarker(
                eii.MarkerBodyPosition(bodyNumber=rocker, localPosition=[l4 - com4[0], -com4[1], 0.0])
            )
        )
        m_rocker_o4 = int(
            mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=rocker, localPosition=[-com4[0], -com4[1], 0.0]))
        )
    else:
        sec4 = Section.of_link(l4, data.rocker_mass, e)
        n4 = settings.rocker_elements
        r_nodes, r_elements, r_le = _cable(
            mbs,
            sec4,
            n4,
            (data.ground_length, 0.0),
            (0.0, 0.0),
            float(kin.phi4[0]),
            float(kin.w4[0]),
            beta["rocker"],
        )
        m_rocker_o4 = node_marker(r_nodes[0])
        m_rocker_b = node_marker(r_nodes[-1])
        rocker_sensors = point_sensors(r_nodes, r_elements, r_le, n4)

    mbs.AddObject(eii.ObjectJointRevolute2D(markerNumbers=[m_coupler_b, m_rocker_b]))
    mbs.AddObject(eii.ObjectJointRevolute2D(markerNumbers=[m_ground_o4, m_rocker_o4]))
    if settings.clearance:
        assert contact is not None
        joint_a = add_clearance_connector(mbs, m_pin, m_journal, contact)
    else:
        joint_a = int(mbs.AddObject(eii.ObjectJointRevolute2D(markerNumbers=[m_pin, m_journal])))
    force = int(
        mbs.AddSensor(
            eii.SensorObject(
                objectNumber=joint_a, outputVariableType=exu.OutputVariableType.Force, storeInternal=True
            )
        )
    )
    mbs.Assemble()
    return sc, mbs, Sensors(force, coupler_sensors, rocker_sensors)


def chord_deflection(p0: FloatArray, p1: FloatArray, pm: FloatArray) -> FloatArray:
    """``n . (pm - (p0 + p1) / 2)`` per row, ``n`` the unit normal (+90 deg) of the chord p0 -> p1 [m]."""
    chord = p1 - p0
    unit = chord / np.hypot(chord[:, 0], chord[:, 1])[:, None]
    r = pm - 0.5 * (p0 + p1)
    return unit[:, 0] * r[:, 1] - unit[:, 1] * r[:, 0]


@dataclass(frozen=True)
class FlexFourBarRun:
    """The sampled outputs of one Exudyn run (one sample per step)."""

    settings: FlexFourBarSettings
    omega: float
    t: FloatArray
    force: FloatArray
    """Force at A on the coupler from the crank pin (n, 2) [N]."""
    normal_force: FloatArray
    """|force| [N]."""
    coupler_deflection: FloatArray
    """Coupler midspan deflection relative to the chord A-B [m]."""
    rocker_deflection: FloatArray | None
    """Rocker midspan deflection relative to the chord O4-B [m] (None: rigid rocker)."""
    statistics: ContactStatistics
    wall_time_s: float
    steps: int
    nominal_steps: int
    newton_iterations: int
    beta: dict[str, float]
    """Stiffness-proportional damping coefficient of each flexible link [s] (:func:`link_damping`)."""


def run_exudyn(
    data: FourBarData,
    omega: float,
    contact: ResolvedContact | None,
    settings: FlexFourBarSettings,
    revolutions: float,
    t_start: float,
) -> FlexFourBarRun:
    """Build and solve the model over ``revolutions``; traces, and statistics over t >= t_start. Each flexible
    link is damped at ``settings.damping_ratio`` of its own first mode at ``settings.youngs_modulus``."""
    wall = time.perf_counter()
    _sc, mbs, sensors = build_model(data, omega, contact, settings)
    ss, n_steps = simulation_settings(
        revolutions * 2.0 * math.pi / omega,
        settings.step,
        settings.spectral_radius,
        settings.newton_relative_tolerance,
        settings.newton_absolute_tolerance,
    )
    solve(mbs, ss, settings.label())
    wall = time.perf_counter() - wall
    t, raw = stored_sensor(mbs, sensors.force)
    force = -raw[:, :2]

    def deflection(points: tuple[int, int, int]) -> FloatArray:
        p0, p1, pm = (stored_sensor(mbs, s)[1][:, :2] for s in points)
        return chord_deflection(p0, p1, pm)

    fn = np.hypot(force[:, 0], force[:, 1])
    threshold = 0.0 if settings.clearance else -np.inf
    counts = solver_counts(mbs)
    return FlexFourBarRun(
        settings=settings,
        omega=omega,
        t=t,
        force=force,
        normal_force=fn,
        coupler_deflection=deflection(sensors.coupler),
        rocker_deflection=None if sensors.rocker is None else deflection(sensors.rocker),
        statistics=statistics_from_trace(t, fn, omega, t_start, threshold=threshold),
        wall_time_s=wall,
        steps=counts.steps,
        nominal_steps=n_steps,
        newton_iterations=counts.newton_iterations,
        beta=link_damping(data, settings),
    )


# ----------------------------------------------------------------------------------------------------------
# closed forms


def quasi_static_deflection(
    data: FourBarData, omega: float, theta: FloatArray, youngs_modulus: float = STEEL_E
) -> tuple[FloatArray, FloatArray]:
    """Quasi-static midspan deflections of coupler and rocker relative to their chords [m] (module docstring).

    ``delta = -5 m a_n(G) l^3 / (384 EI)`` with ``a_n(G)`` the rigid acceleration of the link's centre, normal
    to its chord, from the closed-form kinematics; ``EI`` of :class:`validation.exudyn_flexible.Section`.
    """
    kin = four_bar_kinematics(data, omega, theta)
    out = []
    for body, phi in (("coupler", kin.phi3), ("rocker", kin.phi4)):
        length, mass = getattr(data, f"{body}_length"), getattr(data, f"{body}_mass")
        _, _, acc = kin.point(body, (0.5 * length, 0.0), omega)
        a_n = -np.sin(phi) * acc[:, 0] + np.cos(phi) * acc[:, 1]
        ei = Section.of_link(length, mass, youngs_modulus).bending_stiffness
        out.append(-5.0 * mass * a_n * length**3 / (384.0 * ei))
    return out[0], out[1]


def nominal_pin_force(data: FourBarData, omega: float, theta: FloatArray) -> FloatArray:
    """|R_A| of the rigid four-bar with ideal joints [N] (closed form of :mod:`validation.exudyn_four_bar`)."""
    return np.linalg.norm(four_bar_pin_forces(data, Counterweight(), omega, theta).a, axis=1)


# ----------------------------------------------------------------------------------------------------------
# the package's side


def package_rigid_pin_force(case: Case, theta: FloatArray) -> FloatArray:
    """The package's nominal reaction at A of the rigid four-bar, (n, 2) [N] (``mechanism.analysis``)."""
    from clearance_env.mechanism.analysis import joint_load_and_rate

    scenario = package_scenario(case)
    load, _ = joint_load_and_rate(scenario.mechanism, scenario.counterweights, "A", case.omega, theta)
    return np.asarray(load)


def run_package_rigid(case: Case, revolutions: float, transient: float, samples: int) -> SimulationResult:
    """``clearance_env.rigid.simulate_rigid`` on the case's four-bar scenario, densely sampled."""
    from clearance_env.rigid import simulate_rigid

    result = simulate_rigid(
        package_scenario(case),
        revolutions=revolutions,
        transient_revolutions=transient,
        samples_per_revolution=samples,
    )
    if not result.success:
        raise RuntimeError(f"simulate_rigid failed: {result.message}")
    return result


@dataclass(frozen=True)
class PackageFlexRun:
    """The package's flexible four-bar on one case: its result, deflections and warm wall time."""

    result: SimulationResult
    coupler_deflection: FloatArray | None
    rocker_deflection: FloatArray | None
    wall_time_s: float


def _package_deflection(result: SimulationResult, body: str) -> FloatArray | None:
    """A link's midspan deflection from the package result's extras (None where it reports none)."""
    extras = result.extras
    for key in (f"{body}_midspan_deflection", "midspan_deflections", "midspan_deflection"):
        value = extras.get(key)
        if value is None:
            continue
        if isinstance(value, dict):
            if body in value:
                return np.asarray(value[body])
            continue
        if key == "midspan_deflection" and body != "coupler":
            continue
        return np.asarray(value)
    return None


def run_package_flexible(
    case: Case,
    flexible: tuple[str, ...],
    clearance: bool,
    revolutions: float,
    transient: float,
    samples: int,
    options: Any = None,
    **links: Any,
) -> PackageFlexRun:
    """``clearance_env.simulate_flexible(scenario, links=FlexibleLinks(flexible=..., clearance=...))``;
    ``options`` a ``clearance_env.flexible.FlexibleOptions`` (None: the package's default time integration).

    Raises
    ------
    PackageUnavailable
        When the package has no flexible four-bar: no ``simulate_flexible`` at the top level or in
        ``clearance_env.flexible``, no ``flexible`` field of ``FlexibleLinks``, or a refusal of the four-bar
        scenario; the message starts with :data:`NOT_AVAILABLE` and gives the package's own.
    RuntimeError
        When the package's simulation reports a failure.
    """
    import clearance_env

    try:
        from clearance_env.flexible import FlexibleLinks

        simulate = getattr(clearance_env, "simulate_flexible", None)
        if simulate is None:
            from clearance_env.flexible import simulate_flexible as simulate
        scenario = package_scenario(case)
        kwargs: dict[str, Any] = {
            "links": FlexibleLinks(flexible=flexible, clearance=clearance, **links),
            "revolutions": revolutions,
            "transient_revolutions": transient,
            "samples_per_revolution": samples,
            "options": options,
        }
        simulate(scenario, **{**kwargs, "revolutions": 1.0, "transient_revolutions": 0.0})  # compile / warm
        wall = time.perf_counter()
        result = simulate(scenario, **kwargs)
        wall = time.perf_counter() - wall
    except (AttributeError, TypeError, ValueError, NotImplementedError, ImportError) as exc:
        raise PackageUnavailable(f"{NOT_AVAILABLE} ({type(exc).__name__}: {exc})") from exc
    if not result.success:
        raise RuntimeError(f"simulate_flexible failed ({flexible}, clearance={clearance}): {result.message}")
    coupler = _package_deflection(result, "coupler")
    rocker = _package_deflection(result, "rocker") if "rocker" in flexible else None
    return PackageFlexRun(result, coupler, rocker, wall)


# ----------------------------------------------------------------------------------------------------------
# report pieces


def steady(t: FloatArray, y: FloatArray, t_start: float) -> FloatArray:
    return y[t >= t_start]


def _um(x: float) -> str:
    return f"{1e6 * x:.3f}"


def _pct(a: float, b: float) -> str:
    return "-" if b == 0.0 else f"{100.0 * (a - b) / b:+.2f} %"


def run_cells(run: FlexFourBarRun, t_start: float) -> list[str]:
    """min / max / RMS |F_A|, coupler and rocker max |deflection| and RMS over t >= t_start."""
    f = steady(run.t, run.normal_force, t_start)
    d3 = steady(run.t, run.coupler_deflection, t_start)
    cells = [
        f"{run.statistics.loss_events_per_rev:.2f}" if run.settings.clearance else "-",
        f"{f.min():.2f}",
        f"{f.max():.2f}",
        f"{np.sqrt(np.mean(f**2)):.2f}",
        _um(float(np.max(np.abs(d3)))),
        _um(float(np.sqrt(np.mean(d3**2)))),
    ]
    if run.rocker_deflection is None:
        cells += ["-", "-"]
    else:
        d4 = steady(run.t, run.rocker_deflection, t_start)
        cells += [_um(float(np.max(np.abs(d4)))), _um(float(np.sqrt(np.mean(d4**2))))]
    return cells


RUN_HEADER = [
    "losses / rev",
    "min F_A [N]",
    "max F_A [N]",
    "RMS F_A [N]",
    "coupler max |defl.| [um]",
    "coupler RMS defl. [um]",
    "rocker max |defl.| [um]",
    "rocker RMS defl. [um]",
]


def _rms_against(
    ref_t: FloatArray, ref: FloatArray | None, t: FloatArray, y: FloatArray | None, t_start: float
) -> str:
    if ref is None or y is None:
        return "-"
    rms, _, rel = trace_difference(ref_t, ref, t, y, t_start)
    return f"{rms:.3g} ({100 * rel:.2f} %)"


def study_table(runs: Sequence[tuple[str, FlexFourBarRun | None]], t_start: float) -> str:
    """Runs of one case (step halved, elements doubled) against the last one that ran, the finest.

    A run given as None is a row saying that Exudyn's solver failed (its numbers are not used)."""
    header = [
        "variant",
        *RUN_HEADER,
        "RMS dF_A vs finest [N]",
        "RMS d(coupler defl.) vs finest [um]",
        "RMS d(rocker defl.) vs finest [um]",
        "steps (end / h)",
        "wall [s]",
    ]
    done = [run for _, run in runs if run is not None]
    fine = done[-1] if done else None
    rows = []
    for label, run in runs:
        if run is None or fine is None:
            rows.append([label, "Exudyn's solver failed", *[""] * (len(header) - 2)])
            continue
        if run is fine:
            diffs = ["(finest)", "-", "-"]
        else:
            f_rms, _, f_rel = trace_difference(fine.t, fine.normal_force, run.t, run.normal_force, t_start)
            d_rms, _, d_rel = trace_difference(
                fine.t, fine.coupler_deflection, run.t, run.coupler_deflection, t_start
            )
            r_cell = "-"
            if fine.rocker_deflection is not None and run.rocker_deflection is not None:
                r_rms, _, r_rel = trace_difference(
                    fine.t, fine.rocker_deflection, run.t, run.rocker_deflection, t_start
                )
                r_cell = f"{_um(r_rms)} ({100 * r_rel:.2f} %)"
            diffs = [f"{f_rms:.3f} ({100 * f_rel:.2f} %)", f"{_um(d_rms)} ({100 * d_rel:.2f} %)", r_cell]
        rows.append(
            [
                label,
                *run_cells(run, t_start),
                *diffs,
                f"{run.steps} ({run.nominal_steps})",
                f"{run.wall_time_s:.1f}",
            ]
        )
    return markdown_table(header, rows)


# ----------------------------------------------------------------------------------------------------------
# figure


def plot(
    runs: Sequence[tuple[str, FlexFourBarRun]],
    data: FourBarData,
    omega: float,
    path: Path,
) -> None:
    """|F_A| and the midspan deflections vs crank angle, last revolution, with the rigid / quasi-static
    closed forms."""
    plt = pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(11, 10), sharex=True)
    th = np.linspace(0.0, 2.0 * np.pi, 3601)
    axes[0].plot(
        np.degrees(th), nominal_pin_force(data, omega, th), "k--", lw=1.0, label="rigid, ideal joints"
    )
    qs3, qs4 = quasi_static_deflection(data, omega, th)
    axes[1].plot(np.degrees(th), 1e6 * qs3, "k--", lw=1.0, label="quasi-static closed form")
    axes[2].plot(np.degrees(th), 1e6 * qs4, "k--", lw=1.0, label="quasi-static closed form")
    for i, (label, run) in enumerate(runs):
        m, ang = last_revolution(run.t, run.t[-1], omega)
        order = np.argsort(ang)
        axes[0].plot(ang[order], run.normal_force[m][order], f"C{i}-", lw=0.8, label=label)
        axes[1].plot(ang[order], 1e6 * run.coupler_deflection[m][order], f"C{i}-", lw=0.8, label=label)
        if run.rocker_deflection is not None:
            axes[2].plot(ang[order], 1e6 * run.rocker_deflection[m][order], f"C{i}-", lw=0.8, label=label)
    axes[0].set_ylabel("|F_A| on the coupler [N]")
    axes[1].set_ylabel("coupler midspan deflection [um]")
    axes[2].set_ylabel("rocker midspan deflection [um]")
    axes[2].set_xlabel("crank angle [deg]")
    axes[2].set_xticks(range(0, 361, 60))
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", fontsize=7)
    fig.suptitle(f"flexible four-bar in Exudyn (ANCF), {omega:g} rad/s: last revolution", fontsize=11)
    save_figure(fig, path, dpi=110)


# ----------------------------------------------------------------------------------------------------------
# command line


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog=f"python -m {MODULE}",
        description="Exudyn ANCF model of the flexible four-bar; comparison with clearance_env's rigid and "
        "flexible four-bar.",
    )
    p.add_argument("--omega", type=float, default=100.0, help="crank speed [rad/s] (default 100)")
    p.add_argument("--clearance", type=float, default=5e-5, help="radial clearance at A [m] (default 5e-5)")
    p.add_argument("--revolutions", type=float, default=4.0)
    p.add_argument("--transient", type=float, default=1.0, help="revolutions discarded (default 1)")
    p.add_argument(
        "--step", type=float, default=1e-6, help="Exudyn step with the clearance [s] (default 1e-6)"
    )
    p.add_argument(
        "--ideal-step", type=float, default=2.5e-6, help="Exudyn step with ideal joints [s] (default 2.5e-6)"
    )
    p.add_argument("--elements", type=int, default=8, help="ANCF elements of the coupler (default 8)")
    p.add_argument(
        "--rocker-elements", type=int, default=8, help="ANCF elements of a flexible rocker (default 8)"
    )
    p.add_argument(
        "--stiff-factor", type=float, default=STIFF_FACTOR, help="E multiplier of the stiff-limit runs (1e4)"
    )
    p.add_argument(
        "--quasi-static-omega",
        type=float,
        default=50.0,
        help="crank speed of the quasi-static check [rad/s] (default 50)",
    )
    p.add_argument(
        "--samples-per-revolution",
        type=int,
        default=7200,
        help="clearance-env output grid for the trace comparisons (default 7200)",
    )
    p.add_argument("--no-studies", action="store_true", help="skip the step and element convergence studies")
    p.add_argument("--exudyn-only", action="store_true", help="do not run clearance-env at all")
    add_output_arguments(p, "exudyn_flexible_four_bar_comparison")
    return p.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    require_matplotlib(args.no_write)
    wall0 = time.perf_counter()
    load = load_average()
    print(banner(load))
    data, omega = EXAMPLE, args.omega
    case = default_cases(data, omega, [args.clearance], [Counterweight()])[0]
    check_contact_law(case.contact, n=500)
    period = case.period
    t0 = args.transient * period
    rev, tr = args.revolutions, args.transient
    beta, w1 = structural_damping(data, STEEL_E, DAMPING_RATIO)
    beta4, w1_4 = structural_damping(data, STEEL_E, DAMPING_RATIO, "rocker")
    ideal = FlexFourBarSettings(args.ideal_step, args.elements, clearance=False)
    clear = FlexFourBarSettings(args.step, args.elements, clearance=True)
    with_rocker = {"rocker_elements": args.rocker_elements}
    cases = {
        "(a) ideal, coupler flexible": ideal,
        "(b) ideal, coupler + rocker flexible": replace(ideal, **with_rocker),
        "(c) clearance, coupler flexible": clear,
        "(c') clearance, coupler + rocker flexible": replace(clear, **with_rocker),
    }

    def ex(settings: FlexFourBarSettings, revolutions: float = rev, w: float = omega) -> FlexFourBarRun:
        run = run_exudyn(data, w, case.contact, settings, revolutions, args.transient * 2 * math.pi / w)
        print(f"  Exudyn {settings.label()}, E = {settings.youngs_modulus:.3g}: {run.wall_time_s:.1f} s")
        return run

    def study_runs(settings: FlexFourBarSettings) -> list[tuple[str, FlexFourBarRun | None]]:
        """A study's run; where Exudyn's solver fails, that row and a retry at a 100 times looser absolute
        Newton tolerance (the residual's round-off grows with the elements' axial stiffness EA / L_e)."""
        try:
            return [(settings.label(), ex(settings))]
        except (RuntimeError, exu.SolverError) as exc:
            print(f"  Exudyn {settings.label()}: FAILED ({exc})")
        loose = replace(settings, newton_absolute_tolerance=100.0 * settings.newton_absolute_tolerance)
        label = f"{loose.label()}, Newton abs. tol. {loose.newton_absolute_tolerance:g} N"
        try:
            return [(f"{settings.label()}: solver failed", None), (label, ex(loose))]
        except (RuntimeError, exu.SolverError) as exc:
            print(f"  Exudyn {label}: FAILED ({exc})")
            return [(f"{settings.label()}: solver failed", None), (f"{label}: solver failed", None)]

    # ------------------------------------------------------------ steel runs
    steel = {name: ex(s) for name, s in cases.items()}

    # ------------------------------------------------------------ quasi-static law
    w_qs = args.quasi_static_omega
    qs_run = ex(replace(cases["(b) ideal, coupler + rocker flexible"], step=4 * args.ideal_step), 2.0, w_qs)
    qs_rows = []
    for w, run in ((w_qs, qs_run), (omega, steel["(b) ideal, coupler + rocker flexible"])):
        keep, _ = last_revolution(run.t, run.t[-1], w)
        q3, q4 = quasi_static_deflection(data, w, w * run.t[keep])
        for body, mine, ref in (
            ("coupler", run.coupler_deflection[keep], q3),
            ("rocker", run.rocker_deflection[keep], q4),  # type: ignore[index]
        ):
            err = float(np.max(np.abs(mine - ref)) / np.max(np.abs(ref)))
            qs_rows.append(
                [
                    f"{w:g}",
                    body,
                    _um(float(np.max(np.abs(ref)))),
                    _um(float(np.max(np.abs(mine)))),
                    f"{100 * err:.2f} %",
                ]
            )
    qs_table = markdown_table(
        [
            "omega [rad/s]",
            "link",
            "quasi-static max |defl.| [um]",
            "Exudyn max |defl.| [um]",
            "max |diff| / max",
        ],
        qs_rows,
    )

    # ------------------------------------------------------------ stiff limit against the package's rigid model
    stiff_e = STEEL_E * args.stiff_factor
    stiff = {
        name: ex(
            replace(s, youngs_modulus=stiff_e, newton_absolute_tolerance=STIFF_NEWTON_ABSOLUTE_TOLERANCE)
        )
        for name, s in cases.items()
    }
    # where the clearance case's remaining difference comes from: ten times stiffer links, half the step
    c_stiff = stiff["(c) clearance, coupler flexible"].settings
    stiffer_e = 10.0 * stiff_e
    stiff[f"(c) at E x {10.0 * args.stiff_factor:g}"] = ex(
        replace(
            c_stiff,
            youngs_modulus=stiffer_e,
            newton_absolute_tolerance=10.0 * STIFF_NEWTON_ABSOLUTE_TOLERANCE,
        )
    )
    stiff[f"(c) at h = {0.5 * c_stiff.step:g} s"] = ex(replace(c_stiff, step=0.5 * c_stiff.step))
    stiff_rows = []
    rigid_result = None
    if not args.exudyn_only:
        rigid_result = run_package_rigid(case, rev, tr, args.samples_per_revolution)
    for name, run in stiff.items():
        if not run.settings.clearance:
            keep = run.t >= t0
            ref = package_rigid_pin_force(case, omega * run.t[keep]) if not args.exudyn_only else None
            closed = four_bar_pin_forces(data, Counterweight(), omega, omega * run.t[keep]).a
            ref_v = closed if ref is None else ref
            ref_n = np.linalg.norm(ref_v, axis=1)
            d = np.linalg.norm(run.force[keep] - ref_v, axis=1)
            stiff_rows.append(
                [
                    name,
                    "package nominal (mechanism.analysis)" if ref is not None else "closed form",
                    f"{ref_n.max():.2f}",
                    f"{run.normal_force[keep].max():.2f}",
                    f"{100 * float(np.sqrt(np.mean(d**2)) / np.sqrt(np.mean(ref_n**2))):.3f} %",
                    f"{100 * float(d.max() / ref_n.max()):.3f} %",
                    _um(float(np.max(np.abs(run.coupler_deflection[keep])))),
                ]
            )
        elif rigid_result is not None:
            res = rigid_result
            _, dmax, rel = trace_difference(res.t, res.normal_force, run.t, run.normal_force, t0)
            st_p, st_e = res.statistics, run.statistics
            stiff_rows.append(
                [
                    name,
                    f"simulate_rigid ({st_p.loss_events_per_rev:.2f} losses / rev; Exudyn "
                    f"{st_e.loss_events_per_rev:.2f})",
                    f"{st_p.max_contact_force:.2f}",
                    f"{st_e.max_contact_force:.2f}",
                    f"{100 * rel:.3f} %",
                    f"{100 * dmax / st_p.max_contact_force:.3f} %",
                    _um(float(np.max(np.abs(steady(run.t, run.coupler_deflection, t0))))),
                ]
            )
    stiff_table = markdown_table(
        [
            "case (Exudyn E x " + f"{args.stiff_factor:g})",
            "package reference",
            "reference max |F_A| [N]",
            "Exudyn max |F_A| [N]",
            "RMS |dF| / RMS F",
            "max |dF| / max F",
            "coupler max |defl.| [um]",
        ],
        stiff_rows,
    )

    # ------------------------------------------------------------ the package's flexible four-bar
    package_lines: list[str] = []
    package_rows: list[list[str]] = []
    if args.exudyn_only:
        package_lines.append("clearance-env not run (`--exudyn-only`).")
    else:
        for name, s in cases.items():
            run = steel[name]
            try:
                pk = run_package_flexible(
                    case,
                    s.flexible,
                    s.clearance,
                    rev,
                    tr,
                    args.samples_per_revolution,
                    rotary_inertia=False,
                )
            except PackageUnavailable as exc:
                package_lines.append(f"**{exc}**; the table below lists Exudyn's results alone.")
                break
            res = pk.result
            f_cell = _rms_against(res.t, res.normal_force, run.t, run.normal_force, t0)
            d3_cell = _rms_against(res.t, pk.coupler_deflection, run.t, run.coupler_deflection, t0)
            d4_cell = _rms_against(res.t, pk.rocker_deflection, run.t, run.rocker_deflection, t0)
            fmax_p = float(np.max(steady(res.t, res.normal_force, t0)))
            fmax_e = float(np.max(steady(run.t, run.normal_force, t0)))
            d3_p = (
                "-"
                if pk.coupler_deflection is None
                else _um(float(np.max(np.abs(steady(res.t, pk.coupler_deflection, t0)))))
            )
            package_rows.append(
                [
                    name,
                    "-"
                    if not s.clearance
                    else f"{res.statistics.loss_events_per_rev:.2f} / "
                    f"{run.statistics.loss_events_per_rev:.2f}",
                    f"{fmax_p:.2f} / {fmax_e:.2f} ({_pct(fmax_e, fmax_p)})",
                    f"{d3_p} / {_um(float(np.max(np.abs(steady(run.t, run.coupler_deflection, t0)))))}",
                    f_cell,
                    d3_cell,
                    d4_cell,
                    f"{pk.wall_time_s:.2f} / {run.wall_time_s:.1f}",
                ]
            )
    # where a remaining difference comes from: the package converged (elements doubled, rtol / 10), each
    # variant against the same Exudyn run
    converge_rows: list[list[str]] = []
    first_modes: dict[str, float] = {}
    if package_rows:
        from clearance_env.flexible import FlexibleOptions

        default_options = FlexibleOptions()
        for name, s in cases.items():
            if not s.clearance:
                continue
            run = steel[name]
            variants = (
                ("default (4 el. / link, rtol 3e-5)", {}),
                ("8 el. / link", {"link_elements": {b: 8 for b in s.flexible}}),
                (
                    f"rtol {0.1 * default_options.rtol:g}",
                    {"options": replace(default_options, rtol=0.1 * default_options.rtol)},
                ),
            )
            for label, kw in variants:
                pk = run_package_flexible(
                    case, s.flexible, True, rev, tr, args.samples_per_revolution, rotary_inertia=False, **kw
                )
                res = pk.result
                if not kw:  # the package's own w1 of each flexible link (its damping's reference)
                    first_modes.update(res.extras.get("first_bending_frequencies", {}))
                converge_rows.append(
                    [
                        name,
                        label,
                        f"{res.statistics.loss_events_per_rev:.2f}",
                        f"{float(np.max(steady(res.t, res.normal_force, t0))):.2f}",
                        _rms_against(res.t, res.normal_force, run.t, run.normal_force, t0),
                        _rms_against(res.t, pk.coupler_deflection, run.t, run.coupler_deflection, t0),
                        _rms_against(res.t, pk.rocker_deflection, run.t, run.rocker_deflection, t0),
                        f"{pk.wall_time_s:.2f}",
                    ]
                )
        package_lines_after = [
            "",
            "The package converged, clearance cases: its default against its mesh doubled (8 quintic Hermite "
            "elements a flexible link) and its step-size tolerance ten times tighter, each against the same "
            "Exudyn run (the table above); a difference that stays is not the package's discretization.",
            "",
            markdown_table(
                [
                    "case",
                    "clearance-env variant",
                    "losses / rev",
                    "max |F_A| [N]",
                    "RMS dF_A against Exudyn (rel.)",
                    "RMS d(coupler defl.) [m] (rel.)",
                    "RMS d(rocker defl.) [m] (rel.)",
                    "wall [s]",
                ],
                converge_rows,
            ),
        ]
    else:
        package_lines_after = []
    package_table = (
        markdown_table(
            [
                "case",
                "losses / rev clearance-env / Exudyn",
                "max |F_A| clearance-env / Exudyn [N]",
                "coupler max |defl.| clearance-env / Exudyn [um]",
                "RMS dF_A (rel.)",
                "RMS d(coupler defl.) [m] (rel.)",
                "RMS d(rocker defl.) [m] (rel.)",
                "wall clearance-env / Exudyn [s]",
            ],
            package_rows,
        )
        if package_rows
        else ""
    )

    # ------------------------------------------------------------ convergence
    studies: list[str] = []
    if not args.no_studies:
        for name, s in cases.items():
            doubled = replace(
                s, coupler_elements=2 * s.coupler_elements, rocker_elements=2 * s.rocker_elements
            )
            rows: list[tuple[str, FlexFourBarRun | None]] = [(s.label(), steel[name])]
            for variant in (doubled, replace(s, step=0.5 * s.step)):
                rows += study_runs(variant)
            studies += ["", f"### {name}", "", study_table(rows, t0)]

    # ------------------------------------------------------------ report
    command = command_line(MODULE, argv)
    sec3 = Section.of_link(data.coupler_length, data.coupler_mass, STEEL_E)
    sec4 = Section.of_link(data.rocker_length, data.rocker_mass, STEEL_E)
    wall_lines = [
        f"* {name}: {steel[name].wall_time_s:.1f} s ({steel[name].steps} steps of h = {s.step:.3g} s)"
        for name, s in cases.items()
    ]
    parts = [
        "# Flexible four-bar in Exudyn (ANCF cable links) against clearance-env",
        "",
        f"Generated by `{command}` (from the repository root, in a venv with the `validate` and `plot` extras; "
        f"not run in CI) in {(time.perf_counter() - wall0) / 60:.1f} min. Models and settings: the docstring "
        "of `validation/exudyn_flexible_four_bar.py`.",
        "",
        versions_bullet(load),
        f"* Mechanism: the four-bar of `examples/four_bar.toml` (l2, l3, l4, d = {data.crank_length:g}, "
        f"{data.coupler_length:g}, {data.rocker_length:g}, {data.ground_length:g} m; m2, m3, m4 = "
        f"{data.crank_mass:g}, {data.coupler_mass:g}, {data.rocker_mass:g} kg), open branch, no counterweight, "
        f"omega = {omega:g} rad/s; crank rigid and driven; {rev:g} revolutions from the undeformed start with the "
        f"nominal velocities, the first {tr:g} discarded.",
        f"* Links: steel E = 207 GPa, rho = 7850 kg/m^3, A = m / (rho l), depth 5 mm, I = A d^2 / 12: coupler "
        f"EA = {sec3.axial_stiffness:.4g} N, EI = {sec3.bending_stiffness:.4g} N m^2, rho A = "
        f"{sec3.mass_per_length:.4f} kg/m; rocker EA = {sec4.axial_stiffness:.4g} N, EI = "
        f"{sec4.bending_stiffness:.4g} N m^2. Damping C = beta K per link at the link's own first "
        f"pinned-pinned Euler-Bernoulli mode, beta = 2 * 0.02 / w1: coupler w1 = {w1:.2f} rad/s, beta = "
        f"{beta:.4e} s; rocker w1 = {w1_4:.2f} rad/s, beta = {beta4:.4e} s (each ANCF element its link's)."
        + (
            ""
            if not first_modes
            else " The package's w1 (its finite-element beam, no rotary inertia): "
            + ", ".join(f"{k} {v:.2f} rad/s" for k, v in sorted(first_modes.items()))
            + "."
        ),
        f"* Clearance at A: e = {case.clearance:g} m, Kelvin-Voigt k = {case.stiffness:.0e} N/m, c = "
        f"{case.damping:.2f} N s/m (explicit, the same in both codes).",
        f"* Exudyn: {args.elements} ANCF elements on the coupler, {args.rocker_elements} on a flexible rocker; "
        f"generalized-alpha index 3, rho_inf 0.9, h = {args.ideal_step:g} s (ideal joints), {args.step:g} s "
        "(clearance).",
        "",
        "## Stiff limit: Exudyn at E x " + f"{args.stiff_factor:g} against clearance-env's rigid four-bar",
        "",
        "Ideal joints: the force vector at A against the package's nominal reaction; clearance: |F_A| against "
        "`simulate_rigid` (the same explicit contact law), on its output grid; steady revolutions. The last two "
        "rows repeat case (c) with ten times stiffer links (Newton absolute tolerance x 10, the round-off "
        "grows with EA) and with half the step: a difference that shrinks with E is the links' remaining "
        "compliance, one that shrinks with h the step's.",
        "",
        stiff_table,
        "",
        "## Quasi-static deflection: Exudyn against the closed form",
        "",
        "Case (b) (both links flexible, ideal joints), last revolution (the start transient decays as "
        "exp(-zeta w1 t), zeta w1 = 63 1/s): the midspan deflections against "
        "delta = -5 m a_n(G) l^3 / (384 EI) from the rigid kinematics (module docstring); the difference is "
        "the dynamic response (of relative order (k omega / w1)^2) and the axial force's effect, both "
        "growing as omega^2.",
        "",
        qs_table,
        "",
        "## Steel: the package's flexible four-bar",
        "",
        "clearance-env: `simulate_flexible(scenario, links=FlexibleLinks(flexible=..., clearance=..., "
        "rotary_inertia=False))` (no rotary inertia of the sections, as Exudyn's cable), its default mesh (4 "
        "quintic Hermite elements a flexible link), KED in the nominal link frame with the nominal axial "
        "forces' geometric stiffness (Exudyn: geometrically exact). Deflection: the package's "
        "`extras['midspan_deflections'][link]`, transverse displacement at l/2 relative to the chord through "
        "the deformed ends in the nominal link frame (x from A to B, from O4 to B); Exudyn's is the same "
        "relative to the deformed chord's normal (equal to first order). Damping: both codes damp each link "
        "at zeta = 0.02 of its own first pinned-pinned mode (the rocker's beta is (l4 / l3)^2 = "
        f"{(data.rocker_length / data.coupler_length) ** 2:.3f} of the coupler's). Same steady window (the "
        "revolutions after the first discarded), differences on the package's output grid.",
        "",
        *package_lines,
        "",
        *([package_table, *package_lines_after, ""] if package_table else []),
        "Exudyn, steel, steady revolutions:",
        "",
        markdown_table(["case", *RUN_HEADER], [[n, *run_cells(r, t0)] for n, r in steel.items()]),
        "",
        f"Wall time of Exudyn over {rev:g} revolutions at {omega:g} rad/s (build + solve, one run, load average "
        f"{load:.2f}):",
        "",
        *wall_lines,
    ]
    if args.no_studies:
        parts += [
            "",
            "## Exudyn convergence: elements doubled, step halved",
            "",
            "Not run in this run (`--no-studies`); the full run's tables are in this file's version of git "
            "commit bcc0129 (Exudyn alone, unchanged by this run's package comparison).",
        ]
    if studies:
        parts += [
            "",
            "## Exudyn convergence: elements doubled, step halved",
            "",
            "Each case at its step and element count, with both element counts doubled, and with the step "
            "halved (the last row, the reference of the differences).",
            *studies,
        ]
    text = "\n".join(parts) + "\n"
    print()
    print(text)
    if not args.no_write:
        fig_runs = [(n, steel[n]) for n in cases]
        args.out_dir.mkdir(parents=True, exist_ok=True)
        md, png = args.out_dir / f"{args.name}.md", args.out_dir / f"{args.name}.png"
        plot(fig_runs, data, omega, png)
        figure = f"![pin force and deflections]({png.name})\n\n## Stiff limit"
        md.write_text(text.replace("## Stiff limit", figure, 1))
        print(f"wrote {md} and {png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
