r"""Nominal (zero-clearance) analysis of any mechanism description, and Haines' quantities at any revolute joint.

Model: planar rigid bodies, ideal joints, no gravity, no friction, the crank driven at constant ``omega``
(``theta = omega t``). The general path (:mod:`clearance_env.mechanism.general`) solves the loop constraints by
Newton along the crank angles (continuation from ``theta = 0`` on the assembly branch of the description,
warm-starting each angle from the previous one), then the velocity and acceleration equations and the Lagrange
multipliers of ``M q'' + Phi_q^T lambda = 0``.

Sign conventions (``docs/models/linkage.md``): a joint's force is the force ON THE SECOND body FROM THE FIRST in the
fixed frame [N] (at A: on the coupler from the crank, Haines' bearing load); a slider's moment likewise. The driving
torque is the torque the motor applies to the crank. The shaking force is the resultant force the mechanism
exerts on the ground, the shaking moment its moment about the origin O2, the motor's reaction included.

:func:`joint_inertia` and :func:`joint_load_and_rate` are Haines' generalized inertia ``M_x`` at a revolute joint
(the other joints ideal, the driver prescribed) and the nominal reaction there with its exact time derivative
(complex step through the same compiled code). For the slider-crank at A they return today's closed forms
(:func:`clearance_env.nominal.generalized_inertia`, :func:`clearance_env.nominal.bearing_force_and_rate`), for the
``FourBar`` at A the four-bar's (:func:`clearance_env.mechanism.four_bar.four_bar_terms`); the general path
otherwise. :func:`nominal_solution` takes the four-bar's closed form for a ``FourBar`` and the general path for
every other description (or always, with ``method="general"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..nominal import coupler_terms
from ..params import Counterweight, FourBar
from .compiled import (
    JOINT_REVOLUTE,
    KIND_FOUR_BAR,
    KIND_SLIDER_CRANK,
    CompiledMechanism,
    compile_mechanism,
    linkage_of,
)
from .four_bar import four_bar_nominal, four_bar_terms, lumped_bodies
from .general import nominal_sweep

__all__ = ["NominalSolution", "joint_inertia", "joint_load_and_rate", "nominal_solution"]

FloatArray = NDArray[np.float64]
_COMPLEX_STEP = 1e-30


@dataclass(frozen=True)
class NominalSolution:
    """Kinematics and inverse dynamics of a mechanism over crank angles (``n`` angles, ``nb`` moving bodies)."""

    crank_angle: FloatArray
    """theta [rad], ``(n,)``."""
    omega: float
    """Crank speed [rad/s]."""
    body_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    poses: FloatArray
    """``(n, nb, 3)``: position of each body frame's origin [m] and the frame's angle [rad]."""
    com_position: FloatArray
    """``(n, nb, 2)``: centre of mass (counterweights included) [m]."""
    com_velocity: FloatArray
    """``(n, nb, 2)`` [m/s]."""
    com_acceleration: FloatArray
    """``(n, nb, 2)`` [m/s^2]."""
    angular_velocity: FloatArray
    """``(n, nb)`` [rad/s]."""
    angular_acceleration: FloatArray
    """``(n, nb)`` [rad/s^2]."""
    joint_forces: dict[str, FloatArray]
    """Joint name -> ``(n, 2)`` force on the joint's second body from its first [N]."""
    joint_moments: dict[str, FloatArray]
    """Slider name -> ``(n,)`` moment on the sliding body from its guide [N m] (revolutes transmit none)."""
    driving_torque: FloatArray
    """``(n,)`` torque the motor applies to the crank [N m]."""
    shaking_force: FloatArray
    """``(n, 2)`` resultant force the mechanism exerts on the ground [N]."""
    shaking_moment: FloatArray
    """``(n,)`` moment about O2 the mechanism (motor reaction included) exerts on the ground [N m]."""
    kinetic_energy: FloatArray
    """``(n,)`` total kinetic energy [J]."""
    driver_power: FloatArray
    """``(n,)`` driving torque times omega [W] (equals dT/dt: no other force does work)."""
    body_mass: FloatArray
    """``(nb,)`` masses, counterweights included [kg]."""
    body_inertia: FloatArray
    """``(nb,)`` centroidal inertias, counterweights included [kg m^2]."""

    def force_magnitude(self, joint: str) -> FloatArray:
        """``|F|`` at ``joint`` [N], ``(n,)``."""
        return np.hypot(self.joint_forces[joint][:, 0], self.joint_forces[joint][:, 1])


def _angles(theta: ArrayLike) -> FloatArray:
    th = np.asarray(theta, dtype=float)
    if th.ndim == 0:
        th = th.reshape(1)
    if th.ndim != 1 or th.size == 0:
        raise ValueError(f"theta: crank angles must be a non-empty 1-D array, got shape {th.shape}")
    if not np.all(np.isfinite(th)):
        raise ValueError("theta: crank angles must be finite")
    return th


def _omega(omega: float) -> float:
    w = float(omega)
    if not (math.isfinite(w) and w > 0.0):
        raise ValueError(f"omega = {omega!r} must be a finite crank speed > 0 [rad/s]")
    return w


def _sweep(
    cm: CompiledMechanism, omega: float, theta: np.ndarray, want_inertia: bool = False
) -> tuple[np.ndarray, ...]:
    n, m = theta.size, 3 * cm.body_mass.size
    dt = theta.dtype
    q, qd, qdd, lam = (np.empty((n, m), dtype=dt) for _ in range(4))
    mx = np.empty((n, 3), dtype=dt)
    bad = nominal_sweep(cm, omega, theta, q, qd, qdd, lam, mx, want_inertia)
    if bad >= 0:
        raise ValueError(
            f"the mechanism cannot be assembled at crank angle {math.degrees(theta[bad].real):.6g} deg "
            "(no solution of the loop constraints near the branch followed from crank angle 0)"
        )
    return q, qd, qdd, lam, mx


def _compile(mechanism: Any, counterweights: Any, joint: str) -> CompiledMechanism:
    if isinstance(mechanism, CompiledMechanism):
        return mechanism
    return compile_mechanism(mechanism, counterweights, joint)


def _four_bar_solution(
    fourbar: FourBar, counterweights: Any, omega: float, theta: FloatArray
) -> NominalSolution:
    cws = (counterweights,) if isinstance(counterweights, Counterweight) else tuple(counterweights)
    ref = four_bar_nominal(fourbar, cws, omega, theta)
    bodies = lumped_bodies(fourbar, cws)
    return NominalSolution(
        crank_angle=theta,
        omega=omega,
        body_names=("crank", "coupler", "rocker"),
        joint_names=("O2", "A", "B", "O4"),
        poses=ref.poses,
        com_position=np.stack([c.position for c in ref.com], 1),
        com_velocity=np.stack([c.velocity for c in ref.com], 1),
        com_acceleration=np.stack([c.acceleration for c in ref.com], 1),
        angular_velocity=ref.angular_velocity,
        angular_acceleration=ref.angular_acceleration,
        joint_forces=dict(ref.joint_forces),
        joint_moments={},
        driving_torque=ref.driving_torque,
        shaking_force=ref.shaking_force,
        shaking_moment=ref.shaking_moment,
        kinetic_energy=ref.kinetic_energy,
        driver_power=ref.driving_torque * omega,
        body_mass=np.array([b.mass for b in bodies]),
        body_inertia=np.array([b.inertia for b in bodies]),
    )


def nominal_solution(
    mechanism: Any, omega: float, theta: ArrayLike, counterweights: Any = (), *, method: str = "auto"
) -> NominalSolution:
    """Nominal analysis of ``mechanism`` (``SliderCrank``, ``FourBar`` or ``Linkage``) at crank angles ``theta``
    [rad] and speed ``omega`` [rad/s], counterweights lumped into their bodies.

    ``method``: ``"auto"`` (the four-bar's closed form, :func:`clearance_env.mechanism.four_bar.four_bar_nominal`,
    for a ``FourBar``; the general path otherwise) or ``"general"`` (always the general path; equal to the closed
    form to round-off, see ``tests/mechanism/test_general_four_bar.py``).

    Raises ``ValueError`` naming the crank angle [deg] where the mechanism cannot be assembled.
    """
    w = _omega(omega)
    th = _angles(theta)
    if method not in ("auto", "general"):
        raise ValueError(f"method = {method!r} must be 'auto' or 'general'")
    if method == "auto" and isinstance(mechanism, FourBar):
        return _four_bar_solution(mechanism, counterweights, w, th)
    linkage = linkage_of(mechanism)
    cm = compile_mechanism(mechanism, counterweights, _first_revolute(linkage))
    q, qd, qdd, lam, _mx = _sweep(cm, w, th)
    n, nb = th.size, cm.body_mass.size
    qr, qdr, qddr = q.reshape(n, nb, 3), qd.reshape(n, nb, 3), qdd.reshape(n, nb, 3)
    ang = qr[:, :, 2]
    c, s = np.cos(ang), np.sin(ang)
    cx, cy = cm.body_com[:, 0], cm.body_com[:, 1]
    poses = np.empty((n, nb, 3))
    poses[:, :, 0] = qr[:, :, 0] - (c * cx - s * cy)
    poses[:, :, 1] = qr[:, :, 1] - (s * cx + c * cy)
    poses[:, :, 2] = ang
    forces: dict[str, FloatArray] = {}
    moments: dict[str, FloatArray] = {}
    shaking_force = np.zeros((n, 2))
    shaking_moment = np.zeros(n)
    for j, name in enumerate(linkage.joint_names):
        a, b = cm.joint_bodies[j]
        l0, l1 = lam[:, 2 * j], lam[:, 2 * j + 1]
        # the joint's point in the fixed frame (the second body's; equal to the first's when assembled)
        body, side = (b, 1) if b >= 0 else (a, 0)
        ux = cm.joint_points[j, side, 0] - cm.body_com[body, 0]
        uy = cm.joint_points[j, side, 1] - cm.body_com[body, 1]
        px = qr[:, body, 0] + c[:, body] * ux - s[:, body] * uy
        py = qr[:, body, 1] + s[:, body] * ux + c[:, body] * uy
        if cm.joint_type[j] == JOINT_REVOLUTE:
            f = -np.stack([l0, l1], -1)  # on the second body from the first
            mom = np.zeros(n)
        else:
            dx, dy = cm.joint_axis[j]
            ga = ang[:, a] if a >= 0 else np.zeros(n)
            nx = -np.cos(ga) * dy - np.sin(ga) * dx
            ny = -np.sin(ga) * dy + np.cos(ga) * dx
            f = -np.stack([l0 * nx, l0 * ny], -1)
            mom = -l1
            moments[name] = mom
        forces[name] = f
        # what the mechanism exerts on the ground through this joint
        if a < 0:
            fg, mg = -f, -mom
        elif b < 0:
            fg, mg = f, mom
        else:
            continue
        shaking_force += fg
        shaking_moment += px * fg[:, 1] - py * fg[:, 0] + mg
    torque = -lam[:, -1]
    shaking_moment -= torque
    m, inertia = cm.body_mass, cm.body_inertia
    v2 = qdr[:, :, 0] ** 2 + qdr[:, :, 1] ** 2
    kinetic = 0.5 * (v2 @ m + qdr[:, :, 2] ** 2 @ inertia)
    return NominalSolution(
        crank_angle=th,
        omega=w,
        body_names=linkage.body_names,
        joint_names=linkage.joint_names,
        poses=poses,
        com_position=qr[:, :, :2].copy(),
        com_velocity=qdr[:, :, :2].copy(),
        com_acceleration=qddr[:, :, :2].copy(),
        angular_velocity=qdr[:, :, 2].copy(),
        angular_acceleration=qddr[:, :, 2].copy(),
        joint_forces=forces,
        joint_moments=moments,
        driving_torque=torque,
        shaking_force=shaking_force,
        shaking_moment=shaking_moment,
        kinetic_energy=kinetic,
        driver_power=torque * w,
        body_mass=m.copy(),
        body_inertia=inertia.copy(),
    )


def _first_revolute(linkage: Any) -> str:
    for jt in linkage.joints:
        if type(jt).__name__ == "Revolute":
            return jt.name
    raise ValueError("the mechanism has no revolute joint")  # unreachable: the driver's joint is one


def _stack(m11: np.ndarray, m12: np.ndarray, m22: np.ndarray) -> FloatArray:
    out = np.empty((*np.shape(m22), 2, 2))
    out[..., 0, 0] = m11
    out[..., 0, 1] = m12
    out[..., 1, 0] = m12
    out[..., 1, 1] = m22
    return out


def joint_inertia(mechanism: Any, counterweights: Any, joint: str, theta: ArrayLike) -> FloatArray:
    """Haines' generalized inertia ``M_x(theta)`` [kg] at the revolute ``joint``, ``(n, 2, 2)``: the kinetic energy
    ``T = 1/2 x'^T M_x x' + ...`` of the journal offset with the other joints ideal and the driver prescribed."""
    th = _angles(theta)
    cm = _compile(mechanism, counterweights, joint)
    if cm.kind == KIND_SLIDER_CRANK:
        p = cm.closed
        py = p[0] * np.sin(th)
        m11, m12, m22, _, _ = coupler_terms(py, np.zeros_like(py), *p[1:])
        return _stack(np.broadcast_to(m11, m22.shape), m12, m22)
    if cm.kind == KIND_FOUR_BAR:
        p = cm.closed
        px, py = p[0] * np.cos(th), p[0] * np.sin(th)
        m11, m12, m22, *_ = four_bar_terms(px, py, np.zeros_like(px), np.zeros_like(py), *p[1:])
        return _stack(m11, m12, m22)
    *_, mx = _sweep(cm, 1.0, th, want_inertia=True)
    return _stack(mx[:, 0], mx[:, 1], mx[:, 2])


def joint_load_and_rate(
    mechanism: Any, counterweights: Any, joint: str, omega: float, theta: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Nominal reaction ``R`` [N] at the revolute ``joint`` (on its second body from its first) and its exact time
    derivative ``dR/dt`` [N/s] (complex step in the crank angle), each ``(n, 2)``."""
    w = _omega(omega)
    th = _angles(theta)
    cm = _compile(mechanism, counterweights, joint)
    thc = th + 1j * _COMPLEX_STEP
    if cm.kind == KIND_SLIDER_CRANK:
        p = cm.closed
        px, py = p[0] * np.cos(thc), p[0] * np.sin(thc)
        ax, ay = -(w**2) * px, -(w**2) * py
        m11, m12, m22, hx, hy = coupler_terms(py, w * px, *p[1:])
        fx, fy = m11 * ax + m12 * ay + hx, m12 * ax + m22 * ay + hy
    elif cm.kind == KIND_FOUR_BAR:
        p = cm.closed
        px, py = p[0] * np.cos(thc), p[0] * np.sin(thc)
        m11, m12, m22, hx, hy, *_ = four_bar_terms(px, py, -w * py, w * px, *p[1:])
        ax, ay = -(w**2) * px, -(w**2) * py
        fx, fy = m11 * ax + m12 * ay + hx, m12 * ax + m22 * ay + hy
    else:
        _q, _qd, _qdd, lam, _mx = _sweep(cm, w, thc)
        j = cm.clearance_joint
        fx, fy = -lam[:, 2 * j], -lam[:, 2 * j + 1]
    rate = w / _COMPLEX_STEP
    return np.stack([fx.real, fy.real], -1), np.stack([fx.imag * rate, fy.imag * rate], -1)
