r"""Cross-check of the four-bar's rigid clearance simulation against an independent multibody code (Exudyn).

Run from the repository root: ``python -m validation.exudyn_four_bar`` (needs the optional extras ``validate``
and ``plot``; ``--help`` lists the options). It writes ``results/exudyn_four_bar_comparison.md`` (tables) and
``results/exudyn_four_bar_comparison.png`` (figure) and prints the same tables. ``tests/validation`` runs a
short piece of it.

The mechanism
-------------
The crank-rocker four-bar of ``examples/four_bar.toml`` (:data:`EXAMPLE`): ground pivots O2 at the origin and
O4 at ``(d, 0)``; crank O2-A (``l2``), coupler A-B (``l3``), rocker O4-B (``l4``). Body frames: origin at the
body's first joint, x towards its second (crank O2->A, coupler A->B, rocker O4->B); centres of mass are
body-frame points (default mid-link), inertias centroidal (default ``m l^2 / 12``). The crank turns at
constant ``omega`` from ``theta = 0``; branch ``"open"``: B on the left of the directed line A->O4, which puts
B above the line O2-O4 (:func:`four_bar_kinematics`). A counterweight is a point mass at ``(a, b)`` from the
coupler's centre of mass in the coupler frame. No gravity, no friction.

The closed-form reference with ideal joints (:func:`four_bar_kinematics`, :func:`four_bar_pin_forces`)
----------------------------------------------------------------------------------------------------
Coded here, independently of the package and of Exudyn:

* positions: ``A = l2 (cos theta, sin theta)``; B is an intersection of the circles (A, l3) and (O4, l4):
  with ``u = (O4 - A) / r``, ``r = |O4 - A|``, ``p = (l3^2 - l4^2 + r^2) / (2 r)``, ``h = sqrt(l3^2 - p^2)``,
  ``B = A + p u + s h u_perp`` (``u_perp`` = u turned +90 deg; ``s = +1`` open, ``-1`` crossed);
  ``phi3 = atan2(B - A)``, ``phi4 = atan2(B - O4)``;
* velocities and accelerations from the loop equation ``A + l3 e(phi3) = O4 + l4 e(phi4)`` differentiated
  once and twice: ``[l3 n3, -l4 n4] (w3, w4) = -v_A`` and ``[l3 n3, -l4 n4] (al3, al4) = -a_A + l3 w3^2 e3
  - l4 w4^2 e4`` (``e = (cos, sin)``, ``n = (-sin, cos)``), solved by Cramer's rule;
* Newton-Euler per link, with the reaction convention of the package (the force of a joint is the one ON
  its second body FROM its first): coupler ``R_A - R_B = m3 a_G3 + m_cw a_cw`` and, about B,
  ``(A - B) x R_A = I3 al3 + (G3 - B) x m3 a_G3 + (P_cw - B) x m_cw a_cw``; rocker ``R_B + R_O4 = m4 a_G4``
  and, about O4, ``(B - O4) x R_B = I4 al4 + (G4 - O4) x m4 a_G4``; two linear equations for ``R_A``, then
  ``R_B``, ``R_O4``; crank ``R_O2 = m2 a_G2 + R_A`` and the driving torque
  ``tau = G2 x m2 a_G2 + A x R_A``.

The Exudyn model (:func:`build_model`)
--------------------------------------
* Crank: ``ObjectRigidBody2D`` with its node at the centre of mass, ideal revolute joint to the ground at O2,
  rotation ``omega t`` prescribed (:func:`validation.common.add_driven_crank`).
* Coupler and rocker: ``ObjectRigidBody2D`` (node at the centre of mass); ideal ``ObjectJointRevolute2D`` at
  B (coupler, rocker) and at O4 (ground, rocker).
* Counterweight: an ``ObjectMassPoint2D`` pinned to the coupler (:func:`validation.common.
  add_pinned_point_mass`), omitted when ``m = 0``.
* Joint A: ideal (``ObjectJointRevolute2D``; Exudyn's ``Force`` output is the force on its first marker,
  the crank pin, so the force on the coupler is minus it; checked against the closed form, which fixes the
  sign), or with clearance: the Kelvin-Voigt connector of :mod:`validation.common`
  (``F_n = max(0, k delta + c delta_dot)`` for ``delta = |x| - e > 0``, ``x`` = journal centre on the
  coupler minus pin centre on the crank, ``-F_n n`` on the coupler).
* Start at ``theta = 0`` in the nominal configuration (journal centred on the pin) with the nominal
  velocities of the closed form.
* Clearance at several joints (:func:`build_joints_model`, used by :mod:`validation.exudyn_two_joint`): each of
  A, B, O4 named gets its own Kelvin-Voigt connector between its first body's marker (pin) and its second
  body's (journal) instead of the revolute joint.

Solved by Exudyn's generalized-alpha (index 3, ``rho_inf = 0.9``, modified Newton, fixed step with
``adaptiveStep`` as a safety net), as :mod:`validation.exudyn_rigid` does for the slider-crank; the steps
``8h, 4h, 2h, h`` are run per case (convergence by halving) and the finest is compared.

Contact damping
---------------
Both codes get the same explicit damping coefficient ``c`` (``ContactModel(damping=c)``), so the comparison
does not depend on how either resolves a damping ratio. ``c = 2 zeta sqrt(k M0)`` with ``zeta = 0.1`` and
``M0`` the cycle mean of the centre of the Mohr circle, ``(M11 + M22) / 2``, of Haines' generalized inertia
at A, computed here (:func:`generalized_inertia_at_a`): the kinetic energy of coupler, counterweight and
rocker as a quadratic form of the journal velocity with the crank held, ``T = v^T M v / 2``, from the same
loop equations. One ``c`` per case (with and without the counterweight).

The compared quantities
-----------------------
clearance-env: ``clearance_env.rigid.simulate_rigid`` on ``Scenario(mechanism=FourBar(...), ...)`` with its
defaults, its own event-located statistics over the steady revolutions. Exudyn:
:func:`clearance_env.simulation.statistics_from_trace` on the sampled ``F_n`` (one sample per step). Force
traces compared on the package's output grid (Exudyn interpolated linearly), steady revolutions. Wall times:
Exudyn = build + assemble + solve at the finest step, one run; clearance-env = median of three warm calls.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from clearance_env.contact import ResolvedContact, resolve_contact
from clearance_env.params import ContactModel, Counterweight
from clearance_env.simulation import ContactStatistics, SimulationResult, statistics_from_trace

from .common import (
    CONTACT_STATISTICS_HEADER,
    FloatArray,
    add_clearance_connector,
    add_driven_crank,
    add_output_arguments,
    add_pinned_point_mass,
    banner,
    check_contact_law,
    command_line,
    design_argument,
    eii,
    exu,
    first_loss_cell,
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
    write_report,
)
from .exudyn_rigid import ExudynSettings

MODULE = "validation.exudyn_four_bar"
STIFFNESS = 1e8
"""Kelvin-Voigt k [N/m] of ``examples/four_bar.toml``."""
DAMPING_RATIO = 0.1
"""zeta [-] of ``examples/four_bar.toml``; c = 2 zeta sqrt(k M0) (module docstring)."""


# ----------------------------------------------------------------------------------------------------------
# the mechanism, as this script sees it


@dataclass(frozen=True)
class FourBarData:
    """The four-bar's numbers, held here independently of the package's ``FourBar`` [m, kg, kg m^2].

    ``*_inertia`` are centroidal (None: ``m l^2 / 12``); ``*_com`` body-frame centres of mass (None:
    mid-link).
    """

    crank_length: float = 0.051
    coupler_length: float = 0.152
    rocker_length: float = 0.127
    ground_length: float = 0.140
    crank_mass: float = 0.114
    coupler_mass: float = 0.341
    rocker_mass: float = 0.285
    crank_inertia: float | None = None
    coupler_inertia: float | None = None
    rocker_inertia: float | None = None
    crank_com: tuple[float, float] | None = None
    coupler_com: tuple[float, float] | None = None
    rocker_com: tuple[float, float] | None = None
    branch: Literal["open", "crossed"] = "open"

    def __post_init__(self) -> None:
        for link in ("crank", "coupler", "rocker"):
            length, mass = getattr(self, f"{link}_length"), getattr(self, f"{link}_mass")
            if not (length > 0.0 and mass > 0.0):
                raise ValueError(f"FourBarData.{link}_length and {link}_mass must be > 0")
            if getattr(self, f"{link}_inertia") is None:
                object.__setattr__(self, f"{link}_inertia", mass * length**2 / 12.0)
            com = getattr(self, f"{link}_com")
            object.__setattr__(
                self, f"{link}_com", (0.5 * length, 0.0) if com is None else (float(com[0]), float(com[1]))
            )
        if self.branch not in ("open", "crossed"):
            raise ValueError(f"FourBarData.branch = {self.branch!r}: allowed 'open', 'crossed'")

    @classmethod
    def from_mechanism(cls, mechanism: Any) -> FourBarData:
        """The numbers of a package ``FourBar`` (read attribute by attribute)."""
        names = [f.name for f in cls.__dataclass_fields__.values()]  # type: ignore[attr-defined]
        return cls(**{n: getattr(mechanism, n) for n in names if hasattr(mechanism, n)})

    def package_mechanism(self) -> Any:
        """The package's ``clearance_env.params.FourBar`` with these numbers."""
        from clearance_env.params import FourBar  # type: ignore[attr-defined]

        names = [f.name for f in type(self).__dataclass_fields__.values()]  # type: ignore[attr-defined]
        return FourBar(**{n: getattr(self, n) for n in names})


EXAMPLE = FourBarData()
"""The four-bar of ``examples/four_bar.toml``."""


def _rot(phi: FloatArray, p: tuple[float, float]) -> tuple[FloatArray, FloatArray]:
    """R(phi) p, componentwise."""
    c, s = np.cos(phi), np.sin(phi)
    return c * p[0] - s * p[1], s * p[0] + c * p[1]


def _cross(ax: Any, ay: Any, bx: Any, by: Any) -> Any:
    return ax * by - ay * bx


@dataclass(frozen=True)
class FourBarKinematics:
    """Closed-form nominal kinematics at the crank angles ``theta`` (arrays of the same shape)."""

    theta: FloatArray
    a: FloatArray
    """Crank pin A (n, 2) [m]; its velocity ``v_a`` and acceleration ``acc_a``."""
    v_a: FloatArray
    acc_a: FloatArray
    b: FloatArray
    """Coupler-rocker joint B (n, 2) [m]."""
    phi3: FloatArray
    """Coupler angle [rad], rate ``w3`` [rad/s], acceleration ``al3`` [rad/s^2]; rocker: phi4, w4, al4."""
    w3: FloatArray
    al3: FloatArray
    phi4: FloatArray
    w4: FloatArray
    al4: FloatArray

    def point(
        self, body: str, local: tuple[float, float], omega: float
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Position, velocity and acceleration (each (n, 2)) of a body-frame point of crank, coupler or rocker."""
        if body == "crank":
            origin = np.zeros_like(self.a)
            v0, a0 = origin, origin
            phi, w, al = self.theta, np.full_like(self.theta, omega), np.zeros_like(self.theta)
        elif body == "coupler":
            origin, v0, a0, phi, w, al = self.a, self.v_a, self.acc_a, self.phi3, self.w3, self.al3
        elif body == "rocker":
            origin = np.zeros_like(self.a)
            origin[:, 0] = self.ground_length
            v0, a0 = np.zeros_like(self.a), np.zeros_like(self.a)
            phi, w, al = self.phi4, self.w4, self.al4
        else:
            raise ValueError(f"body = {body!r}: allowed 'crank', 'coupler', 'rocker'")
        rx, ry = _rot(phi, local)
        pos = origin + np.column_stack([rx, ry])
        vel = v0 + np.column_stack([-w * ry, w * rx])
        acc = a0 + np.column_stack([-al * ry - w * w * rx, al * rx - w * w * ry])
        return pos, vel, acc

    ground_length: float = 0.0
    """d [m]: O4 = (d, 0), the rocker's frame origin."""


def assemble_dyad(data: FourBarData, a: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Coupler and rocker for the coupler's point A at ``a`` (n, 2): B (n, 2), phi3, phi4 [rad].

    B is the intersection of the circles (A, l3) and (O4, l4) on the mechanism's branch (module docstring).
    Raises ``ValueError`` where they do not meet.
    """
    l3, l4, d = data.coupler_length, data.rocker_length, data.ground_length
    a = np.atleast_2d(np.asarray(a, dtype=float))
    dx, dy = d - a[:, 0], -a[:, 1]
    r = np.hypot(dx, dy)
    ux, uy = dx / r, dy / r
    p = (l3**2 - l4**2 + r**2) / (2.0 * r)
    h2 = l3**2 - p**2
    if np.any(h2 < 0.0):
        raise ValueError(
            "the four-bar cannot assemble at some crank angle (|O4 - A| outside [|l3-l4|, l3+l4])"
        )
    s = 1.0 if data.branch == "open" else -1.0
    h = s * np.sqrt(h2)
    b = np.column_stack([a[:, 0] + p * ux - h * uy, a[:, 1] + p * uy + h * ux])
    phi3 = np.arctan2(b[:, 1] - a[:, 1], b[:, 0] - a[:, 0])
    phi4 = np.arctan2(b[:, 1], b[:, 0] - d)
    return b, phi3, phi4


def four_bar_kinematics(data: FourBarData, omega: float, theta: FloatArray) -> FourBarKinematics:
    """Closed-form positions, velocities and accelerations of the four-bar at ``theta = omega t`` (docstring).

    Raises ``ValueError`` where the loop cannot close (the circles (A, l3) and (O4, l4) do not meet).
    """
    th = np.atleast_1d(np.asarray(theta, dtype=float))
    l2, l3, l4, d = data.crank_length, data.coupler_length, data.rocker_length, data.ground_length
    a = l2 * np.column_stack([np.cos(th), np.sin(th)])
    v_a = omega * l2 * np.column_stack([-np.sin(th), np.cos(th)])
    acc_a = -(omega**2) * a
    b, phi3, phi4 = assemble_dyad(data, a)
    e3x, e3y, e4x, e4y = np.cos(phi3), np.sin(phi3), np.cos(phi4), np.sin(phi4)
    # columns of the loop Jacobian [l3 n3, -l4 n4]
    c1x, c1y, c2x, c2y = -l3 * e3y, l3 * e3x, l4 * e4y, -l4 * e4x
    det = c1x * c2y - c2x * c1y

    def solve2(rx: FloatArray, ry: FloatArray) -> tuple[FloatArray, FloatArray]:
        return (rx * c2y - c2x * ry) / det, (c1x * ry - rx * c1y) / det

    w3, w4 = solve2(-v_a[:, 0], -v_a[:, 1])
    al3, al4 = solve2(
        -acc_a[:, 0] + l3 * w3**2 * e3x - l4 * w4**2 * e4x,
        -acc_a[:, 1] + l3 * w3**2 * e3y - l4 * w4**2 * e4y,
    )
    return FourBarKinematics(th, a, v_a, acc_a, b, phi3, w3, al3, phi4, w4, al4, ground_length=d)


@dataclass(frozen=True)
class PinForces:
    """Nominal joint reactions (each (n, 2), force ON the joint's second body FROM its first) [N]."""

    o2: FloatArray
    """On the crank from the ground."""
    a: FloatArray
    """On the coupler from the crank (Haines' bearing load)."""
    b: FloatArray
    """On the rocker from the coupler."""
    o4: FloatArray
    """On the rocker from the ground."""
    driving_torque: FloatArray
    """Torque of the motor on the crank [N m], (n,)."""


def four_bar_pin_forces(
    data: FourBarData, counterweight: Counterweight, omega: float, theta: FloatArray
) -> PinForces:
    """Newton-Euler per link on the closed-form kinematics (module docstring), ideal joints, no gravity."""
    kin = four_bar_kinematics(data, omega, theta)
    cw = counterweight
    g2, _, a_g2 = kin.point("crank", data.crank_com, omega)  # type: ignore[arg-type]
    g3, _, a_g3 = kin.point("coupler", data.coupler_com, omega)  # type: ignore[arg-type]
    com3 = data.coupler_com
    assert com3 is not None
    p_cw, _, a_cw = kin.point("coupler", (com3[0] + cw.a, com3[1] + cw.b), omega)
    g4, _, a_g4 = kin.point("rocker", data.rocker_com, omega)  # type: ignore[arg-type]
    m2, m3, m4, mc = data.crank_mass, data.coupler_mass, data.rocker_mass, cw.mass
    i3, i4 = float(data.coupler_inertia), float(data.rocker_inertia)  # type: ignore[arg-type]
    f3 = m3 * a_g3 + mc * a_cw
    b, a = kin.b, kin.a
    o4 = np.array([data.ground_length, 0.0])

    def moment(p: FloatArray, q: FloatArray, f: FloatArray) -> FloatArray:
        """(p - q) x f, rowwise."""
        return _cross(p[:, 0] - q[:, 0], p[:, 1] - q[:, 1], f[:, 0], f[:, 1])

    m3b = i3 * kin.al3 + moment(g3, b, m3 * a_g3) + moment(p_cw, b, mc * a_cw)
    o4s = np.broadcast_to(o4, b.shape)
    m4o = i4 * kin.al4 + moment(g4, o4s, m4 * a_g4)
    # (A - B) x R_A = m3b ;  (B - O4) x R_A = m4o + (B - O4) x F3
    p1x, p1y = a[:, 0] - b[:, 0], a[:, 1] - b[:, 1]
    p2x, p2y = b[:, 0] - o4[0], b[:, 1] - o4[1]
    r1, r2 = m3b, m4o + _cross(p2x, p2y, f3[:, 0], f3[:, 1])
    # rows (-p_y, p_x) . R = r
    det = (-p1y) * p2x - p1x * (-p2y)
    rax = (r1 * p2x - p1x * r2) / det
    ray = ((-p1y) * r2 - (-p2y) * r1) / det
    r_a = np.column_stack([rax, ray])
    r_b = r_a - f3
    r_o4 = m4 * a_g4 - r_b
    r_o2 = m2 * a_g2 + r_a
    tau = _cross(g2[:, 0], g2[:, 1], m2 * a_g2[:, 0], m2 * a_g2[:, 1]) + _cross(a[:, 0], a[:, 1], rax, ray)
    return PinForces(r_o2, r_a, r_b, r_o4, tau)


def generalized_inertia_at_a(
    data: FourBarData, counterweight: Counterweight, omega: float, theta: FloatArray
) -> FloatArray:
    """Haines' generalized inertia at A, (n, 2, 2) [kg]: ``T = v^T M v / 2`` of coupler, counterweight and
    rocker for a journal velocity ``v`` with the crank held, at the nominal configurations of ``theta``."""
    kin = four_bar_kinematics(data, omega, theta)
    l3, l4 = data.coupler_length, data.rocker_length
    e3x, e3y, e4x, e4y = np.cos(kin.phi3), np.sin(kin.phi3), np.cos(kin.phi4), np.sin(kin.phi4)
    c1x, c1y, c2x, c2y = -l3 * e3y, l3 * e3x, l4 * e4y, -l4 * e4x
    det = c1x * c2y - c2x * c1y
    # (w3, w4) = K v with K = -[c1 c2]^-1
    k = np.empty((th_n := kin.theta.size, 2, 2))
    k[:, 0, 0], k[:, 0, 1] = -c2y / det, c2x / det
    k[:, 1, 0], k[:, 1, 1] = c1y / det, -c1x / det
    eye = np.broadcast_to(np.eye(2), (th_n, 2, 2))

    def point_jacobian(phi: FloatArray, local: tuple[float, float], row: int, translate: bool) -> FloatArray:
        rx, ry = _rot(phi, local)
        jac = np.einsum("ni,nj->nij", np.column_stack([-ry, rx]), k[:, row, :])
        return jac + eye if translate else jac

    com3, com4 = data.coupler_com, data.rocker_com
    assert com3 is not None and com4 is not None
    cw = counterweight
    j3 = point_jacobian(kin.phi3, com3, 0, True)
    jc = point_jacobian(kin.phi3, (com3[0] + cw.a, com3[1] + cw.b), 0, True)
    j4 = point_jacobian(kin.phi4, com4, 1, False)

    def quad(j: FloatArray) -> FloatArray:
        return np.einsum("nki,nkj->nij", j, j)

    k3, k4 = k[:, 0, :], k[:, 1, :]
    return (
        data.coupler_mass * quad(j3)
        + cw.mass * quad(jc)
        + data.rocker_mass * quad(j4)
        + float(data.coupler_inertia) * np.einsum("ni,nj->nij", k3, k3)  # type: ignore[arg-type]
        + float(data.rocker_inertia) * np.einsum("ni,nj->nij", k4, k4)  # type: ignore[arg-type]
    )


def cycle_mean_m0(data: FourBarData, counterweight: Counterweight, n_angles: int = 360) -> float:
    """Cycle mean of the Mohr-circle centre ``(M11 + M22) / 2`` of :func:`generalized_inertia_at_a` [kg]."""
    th = np.linspace(0.0, 2.0 * np.pi, n_angles, endpoint=False)
    m = generalized_inertia_at_a(data, counterweight, 1.0, th)
    return float(np.mean(0.5 * (m[:, 0, 0] + m[:, 1, 1])))


def contact_damping(data: FourBarData, counterweight: Counterweight) -> float:
    """``c = 2 zeta sqrt(k M0)`` [N s/m] with this script's M0 (module docstring)."""
    return 2.0 * DAMPING_RATIO * math.sqrt(STIFFNESS * cycle_mean_m0(data, counterweight))


# ----------------------------------------------------------------------------------------------------------
# Exudyn model


@dataclass(frozen=True)
class Case:
    """One comparison: mechanism, counterweight, speed, clearance and the explicit contact law."""

    name: str
    data: FourBarData
    counterweight: Counterweight
    omega: float
    clearance: float
    damping: float
    stiffness: float = STIFFNESS

    @property
    def contact(self) -> ResolvedContact:
        """The resolved Kelvin-Voigt law (explicit c: the effective mass does not enter)."""
        model = ContactModel(law="kv", stiffness=self.stiffness, damping=self.damping)
        return resolve_contact(model, self.clearance, 1.0)

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.omega


@dataclass(frozen=True)
class Sensors:
    """Exudyn sensor numbers of the joint forces (on the second body from the first, after the sign)."""

    a: int
    b: int | None = None
    o4: int | None = None


def build_model(
    data: FourBarData,
    counterweight: Counterweight,
    omega: float,
    contact: ResolvedContact | None,
) -> tuple[Any, Any, Sensors]:
    """Exudyn SystemContainer, MainSystem and force sensors; joint A ideal when ``contact`` is None."""
    return build_joints_model(data, counterweight, omega, {} if contact is None else {"A": contact})


CLEARANCE_JOINTS = ("A", "B", "O4")
"""The four-bar's joints :func:`build_joints_model` can give a clearance (O2 carries the prescribed rotation)."""


def build_joints_model(
    data: FourBarData,
    counterweight: Counterweight,
    omega: float,
    contacts: Mapping[str, ResolvedContact],
) -> tuple[Any, Any, Sensors]:
    """The model of :func:`build_model` with clearance at the joints named in ``contacts`` (any of
    :data:`CLEARANCE_JOINTS`), each the Kelvin-Voigt connector of :mod:`validation.common` with its own law
    between its first body's marker (the pin) and its second body's (the journal): A (crank, coupler),
    B (coupler, rocker), O4 (ground, rocker). The other joints are ideal revolute joints. Every joint's force
    sensor gives minus the force on its second body, as for :func:`build_model`."""
    unknown = sorted(set(contacts) - set(CLEARANCE_JOINTS))
    if unknown:
        raise ValueError(f"contacts names the joints {unknown}: allowed {', '.join(CLEARANCE_JOINTS)}")
    kin = four_bar_kinematics(data, omega, np.array([0.0]))
    com3, com4 = data.coupler_com, data.rocker_com
    assert com3 is not None and com4 is not None
    l3, l4, cw = data.coupler_length, data.rocker_length, counterweight

    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddObject(eii.ObjectGround())
    n_ground = mbs.AddNode(eii.NodePointGround())
    m_ground_coord = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n_ground, coordinate=0))

    m_pin = add_driven_crank(
        mbs,
        ground,
        m_ground_coord,
        data.crank_length,
        data.crank_mass,
        float(data.crank_inertia),  # type: ignore[arg-type]
        omega,
        data.crank_com,
    )

    def rigid_link(body: str, com: tuple[float, float], phi: float, rate: float, mass: float, inertia: float):
        g, vg, _ = kin.point(body, com, omega)
        node = mbs.AddNode(
            eii.NodeRigidBody2D(
                referenceCoordinates=[g[0, 0], g[0, 1], phi], initialVelocities=[vg[0, 0], vg[0, 1], rate]
            )
        )
        return mbs.AddObject(eii.ObjectRigidBody2D(nodeNumber=node, mass=mass, inertia=inertia))

    def marker(body: int, local: Sequence[float]) -> int:
        return int(mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=body, localPosition=[*local, 0.0])))

    coupler = rigid_link(
        "coupler", com3, float(kin.phi3[0]), float(kin.w3[0]), data.coupler_mass, float(data.coupler_inertia)
    )
    rocker = rigid_link(
        "rocker", com4, float(kin.phi4[0]), float(kin.w4[0]), data.rocker_mass, float(data.rocker_inertia)
    )
    # node positions are the centres of mass: markers at body-frame point p are at p - com
    m_journal = marker(coupler, (-com3[0], -com3[1]))
    m_coupler_b = marker(coupler, (l3 - com3[0], -com3[1]))
    m_rocker_b = marker(rocker, (l4 - com4[0], -com4[1]))
    m_rocker_o4 = marker(rocker, (-com4[0], -com4[1]))
    m_ground_o4 = int(
        mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=ground, localPosition=[data.ground_length, 0.0, 0.0]))
    )

    def joint(name: str, first: int, second: int) -> int:
        if name in contacts:
            return add_clearance_connector(mbs, first, second, contacts[name])
        return int(mbs.AddObject(eii.ObjectJointRevolute2D(markerNumbers=[first, second])))

    joint_b = joint("B", m_coupler_b, m_rocker_b)
    joint_o4 = joint("O4", m_ground_o4, m_rocker_o4)

    if cw.mass > 0.0:
        pos, vel, _ = kin.point("coupler", (com3[0] + cw.a, com3[1] + cw.b), omega)
        add_pinned_point_mass(mbs, marker(coupler, (cw.a, cw.b)), pos[0], vel[0], cw.mass)

    joint_a = joint("A", m_pin, m_journal)

    def sensor(obj: int) -> int:
        return int(
            mbs.AddSensor(
                eii.SensorObject(
                    objectNumber=obj, outputVariableType=exu.OutputVariableType.Force, storeInternal=True
                )
            )
        )

    sensors = Sensors(sensor(joint_a), sensor(joint_b), sensor(joint_o4))
    mbs.Assemble()
    return sc, mbs, sensors


@dataclass(frozen=True)
class FourBarRun:
    """The sampled joint forces of one Exudyn run (force on the second body from the first, (n, 2) [N])."""

    settings: ExudynSettings
    t: FloatArray
    force_a: FloatArray
    force_b: FloatArray
    force_o4: FloatArray
    normal_force: FloatArray
    """|force_a| [N]."""
    statistics: ContactStatistics
    wall_time_s: float
    steps: int
    nominal_steps: int
    newton_iterations: int


def run_exudyn(
    data: FourBarData,
    counterweight: Counterweight,
    omega: float,
    contact: ResolvedContact | None,
    settings: ExudynSettings,
    revolutions: float,
    t_start: float,
) -> FourBarRun:
    """Build and solve the Exudyn model over ``revolutions``; forces and statistics (t >= t_start)."""
    wall = time.perf_counter()
    _sc, mbs, sensors = build_model(data, counterweight, omega, contact)
    ss, n_steps = simulation_settings(
        revolutions * 2.0 * math.pi / omega,
        settings.step,
        settings.spectral_radius,
        settings.newton_relative_tolerance,
        settings.newton_absolute_tolerance,
        settings.modified_newton,
    )
    solve(mbs, ss, settings.label())
    wall = time.perf_counter() - wall
    t, data_a = stored_sensor(mbs, sensors.a)
    # the connector's force f acts as -f on the journal; the revolute joint's Force is the force on its
    # first marker (second body gets minus it): in both cases the force on the second body is -output
    force_a = -data_a[:, :2]
    _, data_b = stored_sensor(mbs, sensors.b)  # type: ignore[arg-type]
    _, data_o4 = stored_sensor(mbs, sensors.o4)  # type: ignore[arg-type]
    fn = np.hypot(force_a[:, 0], force_a[:, 1])
    counts = solver_counts(mbs)
    return FourBarRun(
        settings,
        t,
        force_a,
        -data_b[:, :2],
        -data_o4[:, :2],
        fn,
        statistics_from_trace(t, fn, omega, t_start),
        wall,
        counts.steps,
        n_steps,
        counts.newton_iterations,
    )


@dataclass(frozen=True)
class IdealCheck:
    """Exudyn's ideal-joint reactions against the closed form: max |dR| / max |R| per joint."""

    step: float
    relative_error: dict[str, float]
    max_force: dict[str, float]
    wall_time_s: float


def ideal_joint_check(
    data: FourBarData, counterweight: Counterweight, omega: float, step: float, revolutions: float
) -> IdealCheck:
    """Run Exudyn with every joint ideal and compare its reactions at A, B, O4 with :func:`four_bar_pin_forces`.

    The first 5 % of the run is left out (the start's initial-acceleration transient of generalized-alpha).
    """
    run = run_exudyn(data, counterweight, omega, None, ExudynSettings(step), revolutions, 0.0)
    keep = run.t >= 0.05 * run.t[-1]
    ref = four_bar_pin_forces(data, counterweight, omega, omega * run.t[keep])
    errors, peaks = {}, {}
    for name, mine, theirs in (
        ("A", run.force_a, ref.a),
        ("B", run.force_b, ref.b),
        ("O4", run.force_o4, ref.o4),
    ):
        peak = float(np.max(np.linalg.norm(theirs, axis=1)))
        errors[name] = float(np.max(np.linalg.norm(mine[keep] - theirs, axis=1))) / peak
        peaks[name] = peak
    return IdealCheck(step, errors, peaks, run.wall_time_s)


# ----------------------------------------------------------------------------------------------------------
# the package's side


@dataclass(frozen=True)
class PackageRun:
    """clearance_env.rigid.simulate_rigid on the four-bar: a densely sampled run and warm wall time."""

    result: SimulationResult
    tight: SimulationResult
    """The same run at rtol 1e-9 (the package's own convergence)."""
    wall_time_s: float
    m0: float
    """The package's cycle-mean M0 at A [kg] (:func:`package_m0`)."""


def package_scenario(case: Case) -> Any:
    """``Scenario(mechanism=FourBar(...), joint=ClearanceJoint(clearance, ContactModel(k, c)), ...)``."""
    from clearance_env.params import ClearanceJoint, OperatingConditions, Scenario

    joint = ClearanceJoint(
        clearance=case.clearance,
        contact=ContactModel(law="kv", stiffness=case.stiffness, damping=case.damping),
    )
    return Scenario(
        mechanism=case.data.package_mechanism(),
        counterweight=case.counterweight,
        joint=joint,
        operating=OperatingConditions(omega=case.omega),
    )


def package_m0(scenario: Any, n_angles: int = 360) -> float:
    """The package's cycle mean of ``(M11 + M22) / 2`` of ``mechanism.analysis.joint_inertia`` at A [kg]."""
    from clearance_env.mechanism.analysis import joint_inertia

    th = np.linspace(0.0, 2.0 * np.pi, n_angles, endpoint=False)
    m = joint_inertia(scenario.mechanism, scenario.counterweights, "A", th)
    return float(np.mean(0.5 * (m[:, 0, 0] + m[:, 1, 1])))


def run_package(case: Case, revolutions: float, transient: float, samples: int) -> PackageRun:
    """simulate_rigid on the case, densely sampled for the trace comparison; median of 3 warm default calls."""
    from clearance_env.rigid import IntegratorOptions, simulate_rigid

    scenario = package_scenario(case)
    kwargs = {"revolutions": revolutions, "transient_revolutions": transient}
    simulate_rigid(scenario, **kwargs)  # compile / warm up
    walls = []
    for _ in range(3):
        w0 = time.perf_counter()
        simulate_rigid(scenario, **kwargs)
        walls.append(time.perf_counter() - w0)
    dense = simulate_rigid(scenario, samples_per_revolution=samples, **kwargs)
    tight = simulate_rigid(
        scenario, samples_per_revolution=samples, options=IntegratorOptions(rtol=1e-9), **kwargs
    )
    return PackageRun(dense, tight, float(np.median(walls)), package_m0(scenario))


SEPARATION = 0.05
"""Two force traces have separated once they differ by more than this fraction of the reference's max |F|."""


def separation_time(t_ref: FloatArray, f_ref: FloatArray, t: FloatArray, f: FloatArray) -> float | None:
    """First time [s] at which ``|f - f_ref|`` exceeds ``SEPARATION`` max |f_ref| (None: never in the run).

    ``f`` is interpolated linearly onto ``t_ref``. In a chaotic regime any two runs that differ by round-off
    or truncation separate after a while; before that, their traces are comparable sample by sample.
    """
    d = np.abs(np.interp(t_ref, t, f) - f_ref)
    over = np.nonzero(d > SEPARATION * float(np.max(np.abs(f_ref))))[0]
    return None if over.size == 0 else float(t_ref[over[0]])


# ----------------------------------------------------------------------------------------------------------
# cases and report


def default_cases(
    data: FourBarData, omega: float, clearances: Sequence[float], designs: Sequence[Counterweight]
):
    """Every (clearance, design) pair, each with its own c (this script's M0 of that design)."""
    cases = []
    for cw in designs:
        c = contact_damping(data, cw)
        tag = "no counterweight" if cw.mass == 0.0 else f"cw ({cw.mass:g}, {cw.a:g}, {cw.b:g})"
        for e in clearances:
            cases.append(Case(f"{1e6 * e:g} um, {tag}", data, cw, omega, e, c))
    return cases


@dataclass
class CaseComparison:
    case: Case
    package: PackageRun | None
    levels: list[FourBarRun] = field(default_factory=list)
    """Exudyn runs, coarsest first; the last is the compared one."""

    @property
    def exudyn(self) -> FourBarRun:
        return self.levels[-1]


def _stats_cells(stats: ContactStatistics) -> list[str]:
    return [
        f"{stats.loss_events_per_rev:.2f}",
        first_loss_cell(stats.first_loss_crank_angle_deg),
        f"{stats.free_flight_fraction:.5f}",
        f"{stats.min_contact_force:.1f}",
        f"{stats.max_contact_force:.1f}",
    ]


def _relative(a: float, b: float) -> str:
    return "-" if b == 0.0 else f"{100.0 * (a - b) / b:+.2f} %"


def main_table(comparisons: Sequence[CaseComparison], t_start: Callable[[Case], float]) -> str:
    header = ["case", "code", *CONTACT_STATISTICS_HEADER, "RMS / max dF [N]", "dmax F", "wall [s]"]
    rows = []
    for cmp in comparisons:
        ex = cmp.exudyn
        if cmp.package is None:
            rows.append([cmp.case.name, "clearance-env", *["(not run)"] * 5, "", "", ""])
            rows.append(["", "Exudyn", *_stats_cells(ex.statistics), "", "", f"{ex.wall_time_s:.1f}"])
            continue
        ref = cmp.package.result
        rms, dmax, rel = trace_difference(ref.t, ref.normal_force, ex.t, ex.normal_force, t_start(cmp.case))
        pk_stats = ref.statistics
        rows.append(
            [
                cmp.case.name,
                "clearance-env",
                *_stats_cells(pk_stats),
                "(reference)",
                "",
                f"{cmp.package.wall_time_s:.4f}",
            ]
        )
        rows.append(
            [
                "",
                "Exudyn",
                *_stats_cells(ex.statistics),
                f"{rms:.2f} / {dmax:.1f} ({100 * rel:.2f} %)",
                _relative(ex.statistics.max_contact_force, pk_stats.max_contact_force),
                f"{ex.wall_time_s:.1f} ({ex.wall_time_s / cmp.package.wall_time_s:.0f}x)",
            ]
        )
    return markdown_table(header, rows)


def convergence_table(comparisons: Sequence[CaseComparison], t_start: Callable[[Case], float]) -> str:
    header = [
        "case",
        "Exudyn step h [s]",
        *CONTACT_STATISTICS_HEADER,
        "RMS dF vs clearance-env [N]",
        "RMS dF vs finest h [N]",
        "steps (end time / h)",
        "wall [s]",
    ]
    rows = []
    for cmp in comparisons:
        t0 = t_start(cmp.case)
        fine = cmp.exudyn
        for run in cmp.levels:
            if cmp.package is None:
                rms_ref = "-"
            else:
                ref = cmp.package.result
                rms_ref = f"{trace_difference(ref.t, ref.normal_force, run.t, run.normal_force, t0)[0]:.2f}"
            rms_fine = trace_difference(fine.t, fine.normal_force, run.t, run.normal_force, t0)[0]
            rows.append(
                [
                    cmp.case.name,
                    f"{run.settings.step:.3g}",
                    *_stats_cells(run.statistics),
                    rms_ref,
                    "-" if run is fine else f"{rms_fine:.2f}",
                    f"{run.steps} ({run.nominal_steps})",
                    f"{run.wall_time_s:.1f}",
                ]
            )
    return markdown_table(header, rows)


def loss_angle_table(comparisons: Sequence[CaseComparison]) -> str:
    rows = []
    for cmp in comparisons:
        a_ex = cmp.exudyn.statistics.loss_crank_angles_deg
        a_ref = () if cmp.package is None else cmp.package.result.statistics.loss_crank_angles_deg
        if not a_ref and not a_ex:
            continue
        rows.append([cmp.case.name, "clearance-env", ", ".join(f"{a:.2f}" for a in a_ref)])
        rows.append(["", "Exudyn", ", ".join(f"{a:.2f}" for a in a_ex)])
    return markdown_table(["case", "code", "crank angle of every loss, steady revolutions [deg]"], rows)


def separation_table(comparisons: Sequence[CaseComparison]) -> str:
    """When do the force traces of two runs part (crank revolutions from the start)?"""

    def cell(t: float | None, period: float) -> str:
        return "never" if t is None else f"{t / period:.2f}"

    rows = []
    for cmp in comparisons:
        period, ex = cmp.case.period, cmp.exudyn
        row = [cmp.case.name]
        if cmp.package is None:
            row += ["-", "-"]
        else:
            ref, tight = cmp.package.result, cmp.package.tight
            row.append(cell(separation_time(ref.t, ref.normal_force, ex.t, ex.normal_force), period))
            row.append(cell(separation_time(tight.t, tight.normal_force, ref.t, ref.normal_force), period))
        if len(cmp.levels) >= 2:
            half = cmp.levels[-2]
            row.append(cell(separation_time(ex.t, ex.normal_force, half.t, half.normal_force), period))
        else:
            row.append("-")
        rows.append(row)
    return markdown_table(
        [
            "case",
            "Exudyn (finest h) vs clearance-env [rev]",
            "clearance-env rtol 1e-7 vs 1e-9 [rev]",
            "Exudyn 2h vs h [rev]",
        ],
        rows,
    )


def damping_table(comparisons: Sequence[CaseComparison]) -> str:
    rows = []
    seen = set()
    for cmp in comparisons:
        cw = cmp.case.counterweight
        key = (cw.mass, cw.a, cw.b)
        if key in seen:
            continue
        seen.add(key)
        mine = cycle_mean_m0(cmp.case.data, cw)
        theirs = math.nan if cmp.package is None else cmp.package.m0
        rows.append(
            [
                f"({cw.mass:g}, {cw.a:g}, {cw.b:g})",
                f"{mine:.6f}",
                "-" if math.isnan(theirs) else f"{theirs:.6f} ({_relative(theirs, mine)})",
                f"{cmp.case.damping:.3f}",
            ]
        )
    return markdown_table(
        ["counterweight (m, a, b)", "M0 here [kg]", "M0 clearance-env [kg]", "c used by both [N s/m]"], rows
    )


def ideal_table(checks: Sequence[tuple[str, IdealCheck]]) -> str:
    rows = []
    for name, chk in checks:
        for joint in ("A", "B", "O4"):
            rows.append(
                [
                    name,
                    f"{chk.step:.3g}",
                    joint,
                    f"{chk.max_force[joint]:.2f}",
                    f"{chk.relative_error[joint]:.2e}",
                ]
            )
    return markdown_table(
        ["design", "Exudyn step h [s]", "joint", "max |R| closed form [N]", "max |dR| / max |R|"], rows
    )


@dataclass(frozen=True)
class LongRun:
    """A case whose Exudyn loss counts change with the step (chaotic rattling), run long in both codes."""

    case: Case
    revolutions: float
    exudyn: FourBarRun
    package: SimulationResult | None
    package_tight: SimulationResult | None


def is_step_sensitive(cmp: CaseComparison) -> bool:
    """Do the Exudyn step levels disagree on the number of contact losses (a sign of chaotic motion)?"""
    counts = {round(run.statistics.loss_events_per_rev * run.statistics.revolutions) for run in cmp.levels}
    return len(counts) > 1


def run_long(case: Case, revolutions: float, transient: float, step: float, package: bool) -> LongRun:
    """Exudyn at ``step`` and clearance-env (rtol 1e-7 and 1e-9) over ``revolutions``, 3600 samples/rev."""
    t_start = transient * case.period
    ex = run_exudyn(
        case.data, case.counterweight, case.omega, case.contact, ExudynSettings(step), revolutions, t_start
    )
    if not package:
        return LongRun(case, revolutions, ex, None, None)
    from clearance_env.rigid import IntegratorOptions, simulate_rigid

    sc = package_scenario(case)
    kwargs = {"revolutions": revolutions, "transient_revolutions": transient, "samples_per_revolution": 3600}
    pk = simulate_rigid(sc, **kwargs)  # type: ignore[arg-type]
    tight = simulate_rigid(sc, options=IntegratorOptions(rtol=1e-9), **kwargs)  # type: ignore[arg-type]
    return LongRun(case, revolutions, ex, pk, tight)


def long_table(runs: Sequence[LongRun], transient: float) -> str:
    """Steady-state statistics of the long runs: means over many revolutions, not single trajectories."""
    header = [
        "case",
        "code",
        "losses / rev (mean +- s.e.)",
        "losses in one rev (min-max)",
        "impacts / rev",
        "free-flight fraction",
        "median F [N]",
        "99th pct. F [N]",
        "max F [N]",
    ]
    rows = []
    for lr in runs:
        t0 = transient * lr.case.period
        entries: list[tuple[str, ContactStatistics, FloatArray, FloatArray]] = []
        if lr.package is not None and lr.package_tight is not None:
            entries.append(("clearance-env", lr.package.statistics, lr.package.t, lr.package.normal_force))
            entries.append(
                (
                    "clearance-env rtol 1e-9",
                    lr.package_tight.statistics,
                    lr.package_tight.t,
                    lr.package_tight.normal_force,
                )
            )
        ex = lr.exudyn
        entries.append((f"Exudyn h = {ex.settings.step:.3g} s", ex.statistics, ex.t, ex.normal_force))
        for code, st, t, f in entries:
            steady = f[t >= t0]
            per_rev = st.losses_per_revolution
            stderr = st.loss_events_per_rev_stderr
            named = {r[0] for r in rows}
            rows.append(
                [
                    lr.case.name if lr.case.name not in named else "",
                    code,
                    f"{st.loss_events_per_rev:.2f}" + ("" if stderr is None else f" +- {stderr:.2f}"),
                    f"{min(per_rev)}-{max(per_rev)}" if per_rev else "-",
                    f"{st.impacts_per_rev:.2f}",
                    f"{st.free_flight_fraction:.4f}",
                    f"{np.median(steady):.1f}",
                    f"{np.percentile(steady, 99.0):.1f}",
                    f"{st.max_contact_force:.1f}",
                ]
            )
    return markdown_table(header, rows)


def plot(cmp: CaseComparison, path: Path) -> None:
    """|F| at A vs crank angle over the last revolution (both codes, nominal force) and the difference."""
    plt = pyplot()
    case = cmp.case
    ex = cmp.exudyn
    t_end = ex.t[-1] if cmp.package is None else cmp.package.result.t[-1]
    m_ex, ang_ex = last_revolution(ex.t, t_end, case.omega)
    th = np.linspace(0.0, 2.0 * np.pi, 7201)
    nominal = np.linalg.norm(four_bar_pin_forces(case.data, case.counterweight, case.omega, th).a, axis=1)
    fig, axes = plt.subplots(2, 1, figsize=(11, 7), sharex=True, gridspec_kw={"height_ratios": [2.2, 1]})
    ax = axes[0]
    ax.plot(np.degrees(th), nominal, "k--", lw=1.0, label="nominal pin force (ideal joints, closed form)")
    if cmp.package is not None:
        ref = cmp.package.result
        m_ref, ang_ref = last_revolution(ref.t, t_end, case.omega)
        ax.plot(
            ang_ref, ref.normal_force[m_ref], "C0-", lw=2.2, alpha=0.7, label="clearance-env (simulate_rigid)"
        )
        diff = np.interp(ref.t[m_ref], ex.t, ex.normal_force) - ref.normal_force[m_ref]
        axes[1].plot(ang_ref, diff, "C2-", lw=0.7)
    ax.plot(
        ang_ex,
        ex.normal_force[m_ex],
        "C3-",
        lw=0.7,
        label=f"Exudyn {exu.__version__}, h = {ex.settings.step:.0e} s",
    )
    ax.set_ylabel("contact force magnitude at A [N]")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    axes[1].set_xlabel("crank angle [deg]")
    axes[1].set_ylabel("Exudyn - clearance-env [N]")
    axes[1].set_xticks(range(0, 361, 60))
    axes[1].grid(alpha=0.3)
    fig.suptitle(
        f"four-bar, {case.name}, {case.omega:g} rad/s, k = {case.stiffness:.0e} N/m, c = {case.damping:.1f} N s/m: "
        "last revolution",
        fontsize=11,
    )
    save_figure(fig, path, dpi=120)


def verdict(comparisons: Sequence[CaseComparison]) -> str:
    lines = []
    for cmp in comparisons:
        if cmp.package is None:
            continue
        a, b = cmp.package.result.statistics, cmp.exudyn.statistics
        same_count = abs(a.loss_events_per_rev - b.loss_events_per_rev) < 1e-6
        text = f"* {cmp.case.name}: contact {'lost' if a.contact_lost else 'kept'} in clearance-env, "
        text += f"{'lost' if b.contact_lost else 'kept'} in Exudyn; losses per revolution "
        text += f"{'equal' if same_count else 'DIFFERENT'}"
        text += f"; max force {_relative(b.max_contact_force, a.max_contact_force)}"
        if a.contact_lost and b.contact_lost:
            fa, fb = a.first_loss_crank_angle_deg or 0.0, b.first_loss_crank_angle_deg or 0.0
            text += f"; first loss {fb - fa:+.3f} deg apart (Exudyn - clearance-env)"
        else:
            text += f"; min force {_relative(b.min_contact_force, a.min_contact_force)}"
        lines.append(text + ".")
    return "\n".join(lines)


# ----------------------------------------------------------------------------------------------------------
# command line


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog=f"python -m {MODULE}",
        description="Compare the four-bar's rigid clearance simulation of clearance_env with an Exudyn model.",
    )
    p.add_argument("--omega", type=float, default=100.0, help="crank speed [rad/s] (default 100)")
    p.add_argument(
        "--clearance",
        type=float,
        action="append",
        help="radial clearance at A [m]; repeatable (default: 5e-5 and 3e-4)",
    )
    p.add_argument(
        "--design",
        type=design_argument,
        action="append",
        metavar="M,A,B",
        help="coupler counterweight [kg, m, m]; repeatable (default: none, and 0.15,-0.1,-0.03)",
    )
    p.add_argument("--revolutions", type=float, default=4.0)
    p.add_argument("--transient", type=float, default=1.0, help="revolutions discarded (default 1)")
    p.add_argument("--step", type=float, default=5e-7, help="finest Exudyn time step [s] (default 5e-7)")
    p.add_argument("--levels", type=int, default=4, help="step levels 2^(L-1) h, ..., 2h, h (default 4)")
    p.add_argument("--ideal-step", type=float, default=1e-5, help="Exudyn step of the ideal-joint check [s]")
    p.add_argument(
        "--samples-per-revolution",
        type=int,
        default=36000,
        help="clearance-env output grid used to compare traces (default 36000 = 0.01 deg)",
    )
    p.add_argument(
        "--long-revolutions",
        type=float,
        default=24.0,
        help="length of the long runs of the step-sensitive (chaotic) cases (default 24; 0: none)",
    )
    p.add_argument(
        "--long-step",
        type=float,
        action="append",
        help="Exudyn step of the long runs [s]; repeatable (default 1e-6 and 5e-7)",
    )
    p.add_argument(
        "--exudyn-only",
        action="store_true",
        help="skip clearance-env (before its four-bar exists): Exudyn tables and the ideal-joint check only",
    )
    add_output_arguments(p, "exudyn_four_bar_comparison")
    args = p.parse_args(argv)
    if args.levels < 1:
        p.error("--levels must be >= 1")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    require_matplotlib(args.no_write)
    load = load_average()
    print(banner(load))
    data = EXAMPLE
    designs = args.design or [Counterweight(), Counterweight(0.15, -0.1, -0.03)]
    clearances = args.clearance or [5e-5, 3e-4]
    cases = default_cases(data, args.omega, clearances, designs)

    def t_start(case: Case) -> float:
        return args.transient * case.period

    checks = []
    for cw in designs:
        chk = ideal_joint_check(data, cw, args.omega, args.ideal_step, 1.0)
        name = f"({cw.mass:g}, {cw.a:g}, {cw.b:g})"
        print(f"ideal joints {name}: " + ", ".join(f"{j} {e:.2e}" for j, e in chk.relative_error.items()))
        if chk.relative_error["A"] > 1e-3:
            raise AssertionError(
                f"Exudyn's ideal pin force at A differs from the closed form: {chk.relative_error}"
            )
        checks.append((name, chk))

    settings = ExudynSettings(args.step)
    comparisons = []
    for case in cases:
        check_contact_law(case.contact, n=500)
        package = (
            None
            if args.exudyn_only
            else run_package(case, args.revolutions, args.transient, args.samples_per_revolution)
        )
        cmp = CaseComparison(case, package)
        for i in range(args.levels - 1, -1, -1):
            s = replace(settings, step=settings.step * 2**i)
            run = run_exudyn(
                case.data, case.counterweight, case.omega, case.contact, s, args.revolutions, t_start(case)
            )
            cmp.levels.append(run)
            print(
                f"  {case.name}: Exudyn h = {s.step:.3g}: {run.wall_time_s:.1f} s, {_stats_cells(run.statistics)}"
            )
        comparisons.append(cmp)

    long_runs = []
    if args.long_revolutions > 0.0:
        for cmp in comparisons:
            if not is_step_sensitive(cmp):
                continue
            for i, step in enumerate(args.long_step or [1e-6, 5e-7]):
                with_package = i == 0 and not args.exudyn_only
                lr = run_long(cmp.case, args.long_revolutions, args.transient, step, with_package)
                print(
                    f"  {cmp.case.name}: long run ({args.long_revolutions:g} rev), Exudyn h = {step:.3g}: "
                    f"{lr.exudyn.wall_time_s:.1f} s, {_stats_cells(lr.exudyn.statistics)}"
                )
                long_runs.append(lr)

    command = command_line(MODULE, argv)
    parts = [
        "# Four-bar rigid clearance simulation against Exudyn",
        "",
        f"Generated by `{command}` (from the repository root, in a venv with the `validate` and `plot`",
        "extras); not run in CI. Models and settings: the docstring of `validation/exudyn_four_bar.py`.",
        "",
        versions_bullet(load),
        f"* Mechanism: the four-bar of `examples/four_bar.toml` (l2, l3, l4, d = {data.crank_length:g}, "
        f"{data.coupler_length:g}, {data.rocker_length:g}, {data.ground_length:g} m; m2, m3, m4 = "
        f"{data.crank_mass:g}, {data.coupler_mass:g}, {data.rocker_mass:g} kg; m l^2/12 about mid-link), "
        f"branch {data.branch}, omega = {args.omega:g} rad/s; clearance at A; Kelvin-Voigt k = "
        f"{STIFFNESS:.0e} N/m with the same explicit c in both codes (c = 2 zeta sqrt(k M0), zeta = "
        f"{DAMPING_RATIO:g}, M0 computed by this script); {args.revolutions:g} revolutions from the centred "
        f"start with the nominal velocities, the first {args.transient:g} discarded.",
        "* clearance-env: `simulate_rigid` with its defaults (event-located statistics); wall = median of 3 "
        f"warm calls. Traces compared on its {args.samples_per_revolution}-per-revolution output.",
        f"* Exudyn: generalized-alpha, index 3, {settings.label()}; statistics from the F_n samples (one per "
        "step); wall = build + assemble + solve, one run. `dmax F`: relative difference of the maximum force "
        "(Exudyn - clearance-env).",
        "",
        "## Ideal joints: Exudyn's reactions against the closed-form inverse dynamics",
        "",
        "Every joint ideal, one revolution, the first 5 % left out (generalized-alpha's start transient); "
        "force on the joint's second body from its first.",
        "",
        ideal_table(checks),
        "",
        "## Contact damping",
        "",
        damping_table(comparisons),
        "",
        "## Side by side",
        "",
        main_table(comparisons, t_start),
        "",
        verdict(comparisons),
        "",
        "## Crank angles of the contact losses",
        "",
        loss_angle_table(comparisons),
        "",
        "## Exudyn step convergence (halving)",
        "",
        convergence_table(comparisons, t_start),
        "",
        "## When the traces part",
        "",
        f"Time from the start at which two runs' |F| first differ by more than {100 * SEPARATION:g} % of the "
        "reference's maximum ('never': not within the run). Two runs of the same code that differ only by "
        "the integrator's tolerance or step part as early as the two codes do where the motion is chaotic; "
        "there only the statistics, not the traces, can agree.",
        "",
        separation_table(comparisons),
    ]
    if long_runs:
        parts += [
            "",
            "## Step-sensitive cases over many revolutions",
            "",
            "The cases whose Exudyn loss counts change when the step is halved, run for "
            f"{args.long_revolutions:g} revolutions (the first {args.transient:g} discarded) in both codes; "
            "statistics over all steady revolutions, with the standard error of the mean loss count "
            "from its per-revolution counts. Force percentiles from the uniform-in-time samples "
            "(clearance-env 3600 a revolution, Exudyn one per step).",
            "",
            long_table(long_runs, args.transient),
        ]
    text = "\n".join(parts) + "\n"
    print()
    print(text)
    if not args.no_write:
        write_report(text, args.out_dir, args.name, "contact force", lambda path: plot(comparisons[0], path))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
