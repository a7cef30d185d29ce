r"""Rigid-link mechanism with one clearance revolute joint (docs: models/rigid, "Any mechanism"); the equations are
written out below for the slider-crank's joint A, every other case has the same structure with its own terms.

Model
-----
Planar, rigid links, no gravity; crank prescribed at constant ``omega``; joints O and B ideal and frictionless;
joint A has radial clearance ``e``. The coupler + counterweight + slider subsystem has two degrees of freedom, the
journal centre ``q`` of the coupler's big end, with the exact nonlinear equations::

    M_A(q) q'' + h(q, q') = F_c + (0, j r_p F_t),     F_c = -F_n n + F_t t,     x = q - p(t)       (4.1)

``M_A``, ``h`` from :func:`clearance_env.nominal.coupler_terms` (the same function gives the nominal bearing force
when ``x = 0``), ``p(t) = l2 (cos omega t, sin omega t)`` the crank-pin centre, ``n = x/|x|``, ``t`` the tangent and
``F_n`` one of the laws of :mod:`clearance_env.contact` (seed eqs. 31-32 for rigid links: ``U_i = U_j = 0``).
``F_t`` is the optional joint friction; its moment ``r_p F_t`` about the journal centre does virtual work through
the coupler angle, ``delta phi = j delta q_y`` with ``j = -1 / (l3 cos phi)``, hence the second generalized force.

Integration is in the *relative* coordinates ``x, x'`` (scale ``e``, not the link length), so error control works
at the scale of the clearance: ``x'' = M_A^-1 (Q - h) - p''``. A quadrature state ``W' = F_c . p' + omega r_p F_t``
accumulates the work done by the crank through the pin on the coupler side (energy checks).

Integrator
----------
An explicit embedded Runge-Kutta pair (Dormand-Prince 5(4), FSAL) with its 4th-order continuous
extension, compiled with numba. The contact law is smooth inside each *mode* (free flight, contact) and
non-smooth across modes (Kelvin-Voigt jumps by ``c delta'`` at impact; eq. (32) jumps by ``c x'``), so
the switching function ``psi`` of :mod:`clearance_env.contact` is monitored at the end and three interior
points of every step, its first zero located on the dense output (the Illinois rule of
:mod:`clearance_env.simulation.rootfind`), and the step cut there:
the state is taken from the dense output, the mode switched and the RK restarted. Contacts are not
stiff here (an undamped oscillator of ~0.4 ms period against a 63 ms revolution) and explicit steps
resolve them; compiled SciPy-style alternatives lack event location in compiled mode and SciPy's own
``solve_ivp`` pays a Python call per stage (see ``benchmarks/bench_rigid.py``). The output samples hold the
dense-output state, the mode and the impact velocity; their contact forces (and the histories derived from them)
are evaluated with the kernel's own contact law when first read, while the statistics (force extremes with their
parabolic refinement, free flight, events) are accumulated in the kernel from the steps themselves.

Error control. The contact force depends on the penetration ``delta = |x| - e``, a fraction ``F / (k e)`` of the
clearance that spans 1 to 1e-6 over the documented envelope (e up to 5e-4 m, k up to 1e11 N/m, 30-300 rad/s).
Offsets are therefore measured in units of ``d_ref = min(e, delta_ref)``, ``delta_ref`` the static penetration of
the law under the mean nominal bearing force ``F_ref``, with an absolute tolerance only (``|x| ~ e`` near contact: a
relative part would loosen it back to ``rtol e``): the local error of the contact force is ``~ rtol F_ref``. Rates:
``rtol (d_ref w_c + |x'|)``, ``w_c`` the contact frequency of the law linearized at ``delta_ref``
(:func:`clearance_env.contact.contact_scales`). Measuring offsets against ``e`` instead lets the force error grow to
``rtol k e`` (spurious chattering at k = 1e11 N/m, e = 5e-4 m: ``results/tolerance_study.md``).

Mechanisms. The kernel sees the mechanism only through :func:`_joint_terms`, a dispatcher on
``CompiledMechanism.kind`` returning ``(ok, M11, M12, M22, h_x, h_y, g_x, g_y, slip_rate, a_x, a_y, power)`` of
``M_x x'' + h_x = F_c + r_p F_t g``, then ``x'' -= a`` (:mod:`clearance_env.mechanism.compiled`): kind 1 is the
slider-crank above (``g = (0, j)``, ``a = p''``, the same arithmetic as before the dispatcher), kind 2 the four-bar
at A (:func:`clearance_env.mechanism.four_bar.four_bar_terms`, ``g`` the coupler's rate per unit journal rate),
kind 0 any linkage at any revolute joint (:func:`clearance_env.mechanism.general.joint_terms`: Newton on the loop
constraints with the clearance rows ``P_second - P_first = x``, so the offset stays the integrated state and the
error control keeps the clearance scale; ``a = 0``; ``W'`` the motor's power from
:func:`~clearance_env.mechanism.general.joint_power`, less the friction moment's share along the crank's
rotation). The general kind's Newton warm-starts from the run's work arrays (part of the resumable state),
restored from the last accepted step after a rejected one.

Initial state: journal centred on the pin with the nominal velocities (``x = x' = 0``) at ``t = 0``; the first
``transient_revolutions`` are excluded from the statistics. :func:`simulate_rigid_window` starts instead from a
given state at a given time (the kernel's ``RunSettings.t0`` and ``RunSettings.y0``), e.g. quasi-static contact
before one flypast (:mod:`clearance_env.haines.flypast_simulation`).
"""

from __future__ import annotations

import math
import time
import types
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import numpy as np
from numba import njit, prange

from .contact import (
    ADHESIVE,
    LANKARANI_NIKRAVESH,
    ContactParams,
    contact_force,
    contact_potential,
    contact_scales,
    contact_switch,
    contact_switch_sign,
    cycle_mean_inertia,
    resolve_contact,
)
from .mechanism import general
from .mechanism.analysis import joint_inertia, joint_load_and_rate
from .mechanism.compiled import (
    KIND_FOUR_BAR,
    KIND_GENERAL,
    KIND_SLIDER_CRANK,
    CompiledMechanism,
    compile_mechanism,
)
from .mechanism.four_bar import four_bar_closed, four_bar_terms
from .nominal import (
    PointMotion,
    coupler_body,
    coupler_motion,
    coupler_terms,
    crank_angles,
    mean_bearing_force,
    slider_joint_forces,
)
from .params import FourBar, Scenario, SliderCrank
from .simulation.chunked import advance_in_chunks
from .simulation.grid import (
    MAX_REVOLUTIONS,
    RunBudgets,
    check_error_scale,
    check_run_arguments,
    run_grid,
)
from .simulation.result import Deferred, SimulationResult, worst_joint_result
from .simulation.rootfind import (
    EVENT_XTOL,
    event_bracket,
    event_bracket_open,
    event_bracket_point,
    event_bracket_update,
)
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
)
from .simulation.status import status_message
from .simulation.threads import ThreadPolicy, threads_for_batch

__all__ = [
    "IntegratorOptions",
    "RigidSummary",
    "RunSettings",
    "simulate_rigid",
    "simulate_rigid_batch",
    "simulate_rigid_window",
    "subsystem_energy",
]

_coupler_terms = njit(cache=True)(coupler_terms)
# the contact law inlined in the kernel (the same Python function as contact.contact_force, hence the same numbers)
_contact_force = njit(cache=True, inline="always")(contact_force.py_func)
_contact_switch = njit(cache=True, inline="always")(contact_switch.py_func)
_contact_switch_sign = njit(cache=True, inline="always")(contact_switch_sign.py_func)
# error_model="numpy": a division by zero where the dyad cannot close gives inf/NaN (a rejected step), not a raise
_four_bar_terms = njit(cache=True, error_model="numpy")(four_bar_terms)


@dataclass(frozen=True)
class IntegratorOptions(RunBudgets):
    """Accuracy and safety settings of the compiled integrator."""

    rtol: float = 1e-7
    """Local error tolerance in units of the contact's scales (:func:`clearance_env.contact.contact_scales`):
    ``rtol * d_ref`` on each offset component (d_ref = min(e, static penetration under the mean nominal bearing
    force), so the local force error is about ``rtol`` times that force), ``rtol * (d_ref w_c + |x'|)`` on each
    rate component (``w_c`` the linearized contact frequency)."""
    max_step_fraction: float = 1.0 / 1000.0
    """Largest step as a fraction of a revolution period."""
    max_steps: int | None = None
    """Accepted-step budget of a run; beyond it the run stops with status -1. None: it scales with the run,
    :func:`~clearance_env.simulation.grid.steps_per_revolution` per simulated revolution (at least 5e6)."""
    max_events: int | None = None
    """Capacity of the transition log; beyond it the run stops with status -1. None: it scales with the run,
    :data:`~clearance_env.simulation.grid.EVENTS_PER_REVOLUTION` per simulated revolution (at least 2e5)."""
    error_scale: str = "contact"
    """What the offset error is measured against: ``"contact"`` (default, as ``rtol`` says) or ``"clearance"``
    (the earlier control: ``rtol`` relative plus ``rtol e`` (offsets), ``rtol e w`` (rates), LN linearized at
    0.1 e; :data:`~clearance_env.simulation.grid.ERROR_SCALES`)."""

    def __post_init__(self) -> None:
        check_error_scale("IntegratorOptions.error_scale", self.error_scale)
        if not (math.isfinite(self.rtol) and 1e-12 <= self.rtol <= 1e-2):
            raise ValueError(f"IntegratorOptions.rtol = {self.rtol!r} must lie in [1e-12, 1e-2]")
        if not (math.isfinite(self.max_step_fraction) and 0.0 < self.max_step_fraction <= 0.25):
            raise ValueError(
                f"IntegratorOptions.max_step_fraction = {self.max_step_fraction!r} must lie in (0, 0.25]"
            )
        self._check_budgets()


class RunSettings(NamedTuple):
    """Time span, error control and budgets of one compiled run."""

    t0: float
    t1: float
    h0: float
    """Initial step [s]."""
    rtol: np.ndarray
    """Relative tolerances of (x0, x1, xd0, xd1)."""
    atol: np.ndarray
    """Absolute tolerances of (x0, x1, xd0, xd1)."""
    max_step: float
    t_start: float
    """Start of the steady window [s]."""
    max_steps: int
    y0: np.ndarray
    """State ``(x0, x1, xd0, xd1, W)`` at ``t0`` (zeros: the centred start)."""
    omega: float
    """Crank speed [rad/s] (an operating condition, not part of the mechanism)."""
    ws0: np.ndarray
    """(3, n) the mechanism's work arrays at ``t0`` (:func:`_work_arrays`; n = 0 for the closed-form kinds)."""


# ----------------------------------------------------------------------------------------------------------
# compiled kernel; state y = [x0, x1, xd0, xd1, W]

_A21 = 1.0 / 5.0
_A31, _A32 = 3.0 / 40.0, 9.0 / 40.0
_A41, _A42, _A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
_A51, _A52, _A53, _A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
_A61, _A62, _A63, _A64, _A65 = (
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
)
_A71, _A73, _A74, _A75, _A76 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
_E1, _E3, _E4, _E5, _E6, _E7 = (
    71.0 / 57600.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
)
_D1, _D3, _D4 = -12715105075.0 / 11282082432.0, 87487479700.0 / 32700410799.0, -10690763975.0 / 1880347072.0
_D5, _D6, _D7 = 701980252875.0 / 199316789632.0, -1453857185.0 / 822651844.0, 69997945.0 / 29380423.0
_NY = 5


@njit(cache=True, inline="always")
def _slider_crank_terms(closed, c, s, omega, x0, x1, xd0, xd1):  # type: ignore[no-untyped-def]
    """Kind 1, the slider-crank with its clearance at A: ``joint_terms`` (module docstring of
    :mod:`clearance_env.mechanism.compiled`) from :func:`clearance_env.nominal.coupler_terms`, which works in the
    absolute journal coordinates ``q = p + x``; hence ``(a_x, a_y) = p''``, the crank pin's acceleration.
    ``closed = (l2, l3, s, m_c, com_x, com_y, I_A, m4)``. ``j = dphi/dq_y = -1 / (l3 cos phi)``; where the coupler
    cannot reach the journal (``|sin phi| >= 1``: a trial stage of a step flung far from the pin) ``ok`` is False
    and every term NaN, which makes the integrator reject the step. ``power`` is NaN: the crank's work rate
    ``F . p' + omega r_p F_t`` needs the contact force (:func:`_work_rate`). ``(c, s) = (cos, sin)(omega t)``."""
    nan = math.nan
    length, offset = closed[1], closed[2]
    px, py = closed[0] * c, closed[0] * s
    pvy = omega * px
    pax, pay = -omega * omega * px, -omega * omega * py
    qy = py + x1
    sphi = (offset - qy) / length
    c2 = 1.0 - sphi * sphi
    if not c2 > 0.0:
        return False, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan
    j = -1.0 / (length * math.sqrt(c2))
    vy = pvy + xd1
    m11, m12, m22, hx, hy = _coupler_terms(
        qy, vy, length, offset, closed[3], closed[4], closed[5], closed[6], closed[7]
    )
    return True, m11, m12, m22, hx, hy, 0.0, j, j * vy - omega, pax, pay, nan


@njit(cache=True)
def _four_bar_a_terms(c, s, omega, x0, x1, xd0, xd1, l2, l3, l4, l1, sigma, m_c, com_x, com_y, i_a, i_o4):  # type: ignore[no-untyped-def]
    """Kind 2, the four-bar with its clearance at A: ``joint_terms`` from
    :func:`clearance_env.mechanism.four_bar.four_bar_terms` (absolute journal coordinates ``q = p + x``, hence
    ``(a_x, a_y) = p''``); ``g`` is the coupler's rate per unit journal velocity, so the relative rotation rate of
    coupler and crank is ``g . q' - omega``. The parameters are ``four_bar_closed(...)`` (scalars: no array
    crosses this call, which is not inlined, so that the slider-crank's path stays lean). ``ok`` is False
    (every term NaN) where the coupler and the rocker cannot close on the journal. ``power`` is NaN, as for
    kind 1. ``(c, s) = (cos, sin)(omega t)``."""
    nan = math.nan
    px, py = l2 * c, l2 * s
    vx, vy = -omega * py + xd0, omega * px + xd1
    pax, pay = -omega * omega * px, -omega * omega * py
    m11, m12, m22, hx, hy, gx, gy = _four_bar_terms(
        px + x0, py + x1, vx, vy, l3, l4, l1, sigma, m_c, com_x, com_y, i_a, i_o4
    )
    if not math.isfinite(m11 + m12 + m22 + hx + hy + gx + gy):
        return False, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan
    return True, m11, m12, m22, hx, hy, gx, gy, gx * vx + gy * vy - omega, pax, pay, nan


@njit(cache=True, inline="always")
def _closed_terms(kind, closed, c, s, omega, x0, x1, xd0, xd1):  # type: ignore[no-untyped-def]
    """``joint_terms`` of the closed-form kinds (1, 2) from ``kind`` and ``closed`` alone, at the crank angle
    ``omega t`` given by ``(c, s) = (cos, sin)(omega t)`` (computed once for the terms and the work rate)."""
    if kind == KIND_SLIDER_CRANK:
        return _slider_crank_terms(closed, c, s, omega, x0, x1, xd0, xd1)
    if kind == KIND_FOUR_BAR:
        p = closed
        return _four_bar_a_terms(
            c, s, omega, x0, x1, xd0, xd1, p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9]
        )
    nan = math.nan
    return False, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan


@njit(cache=True, inline="always")
def _joint_terms(cm, t, omega, x0, x1, xd0, xd1, ws):  # type: ignore[no-untyped-def]
    """The one place where the mechanism enters the kernel: ``joint_terms`` of the clearance joint, dispatched on
    ``cm.kind`` (the contract of :mod:`clearance_env.mechanism.compiled`)::

        M_x x'' + h_x = F_c + r_p F_t (g_x, g_y),   then x'' -= (a_x, a_y)

    Returns ``(ok, M11, M12, M22, h_x, h_y, g_x, g_y, slip_rate, a_x, a_y, power)``; ``ok`` False where the
    mechanism cannot assemble at this offset. ``ws`` is the run's work array (the general kind's warm start).
    The closed-form kinds need ``kind`` and ``closed`` only (:func:`_closed_terms`), and the stages of a step
    pass only those (:func:`_rhs`): a compiled call that takes the whole CompiledMechanism (its nine arrays
    flattened into some eighty arguments) made the slider-crank's run twice as slow."""
    if cm.kind == KIND_GENERAL:
        return general.joint_terms(cm, t, omega, x0, x1, xd0, xd1, ws)
    return _closed_terms(
        cm.kind, cm.closed, math.cos(omega * t), math.sin(omega * t), omega, x0, x1, xd0, xd1
    )


@njit(cache=True, inline="always")
def _work_rate(kind, closed, c, s, omega, fx, fy, ft, pin_radius, power):  # type: ignore[no-untyped-def]
    """Rate of the energy-check quadrature ``W``. Kinds 1 and 2 (clearance at the crank pin A): the work rate of
    the crank through the pin on the coupler side, ``F_c . p' + omega r_p F_t``, which is also the motor's power
    ``tau omega`` (``tau = p x F_c + r_p F_t``); the general kind: the driver's power from ``joint_terms``.
    ``(c, s) = (cos, sin)(omega t)``."""
    if kind == KIND_SLIDER_CRANK or kind == KIND_FOUR_BAR:
        l2 = closed[0]
        px, py = l2 * c, l2 * s
        return fx * (-omega * py) + fy * (omega * px) + omega * pin_radius * ft
    return power


@njit(cache=True, inline="always")
def _force(t, y, cm, omega, cp, active, v_imp, ws):  # type: ignore[no-untyped-def]
    """Contact force on the clearance joint's second body ``(F_x, F_y, F_n, F_t)`` at state ``y``."""
    slip_rate = _joint_terms(cm, t, omega, y[0], y[1], y[2], y[3], ws)[8]
    return _contact_force(y[0], y[1], y[2], y[3], cp, v_imp, active, cp.pin_radius * slip_rate)


@njit(cache=True, inline="always")
def _derivatives(terms, c, s, y, kind, closed, omega, cp, active, v_imp, dy):  # type: ignore[no-untyped-def]
    """``dy`` from the joint's terms: the contact force, the 2x2 solve, the work rate."""
    ok, m11, m12, m22, hx, hy, gx, gy, slip_rate, ax, ay, power = terms
    if not ok:  # outside the mechanism's reach: no derivative (the step is rejected)
        for i in range(dy.size):
            dy[i] = math.nan
        return 0.0
    fx, fy, _fn, ft = _contact_force(y[0], y[1], y[2], y[3], cp, v_imp, active, cp.pin_radius * slip_rate)
    det = m11 * m22 - m12 * m12
    rx, ry = fx - hx, fy + gy * cp.pin_radius * ft - hy
    if gx != 0.0:  # (kind 1 has g_x = 0: its arithmetic stays today's)
        rx = rx + gx * cp.pin_radius * ft
    dy[0] = y[2]
    dy[1] = y[3]
    dy[2] = (m22 * rx - m12 * ry) / det - ax
    dy[3] = (m11 * ry - m12 * rx) / det - ay
    dy[4] = _work_rate(kind, closed, c, s, omega, fx, fy, ft, cp.pin_radius, power)
    return ft


@njit(cache=True)
def _rhs_general(t, y, cm, omega, cp, active, v_imp, ws, dy):  # type: ignore[no-untyped-def]
    """The state's derivative for the general kind. ``W'`` is the motor's power ``omega tau``: the general path
    gives ``omega w^T M q''`` (:func:`clearance_env.mechanism.general.joint_power`, ``w = dq/dtheta``), from which
    the friction moment's share along ``w`` is taken, ``r_p F_t (slip - g . x')`` (the relative rotation rate
    that the crank's own rotation causes), so that ``tau`` is the torque the motor applies."""
    terms = general.joint_terms(cm, t, omega, y[0], y[1], y[2], y[3], ws)
    ft = _derivatives(terms, 1.0, 0.0, y, cm.kind, cm.closed, omega, cp, active, v_imp, dy)  # W' set below
    if terms[0]:
        drift = terms[8] - terms[6] * y[2] - terms[7] * y[3]
        dy[4] = general.joint_power(cm, omega, dy[2], dy[3], ws) - cp.pin_radius * ft * drift


@njit(cache=True, inline="always")
def _rhs_closed_at(c, s, y, kind, closed, omega, cp, active, v_imp, dy):  # type: ignore[no-untyped-def]
    """The state's derivative for the closed-form kinds at the crank angle ``(c, s) = (cos, sin)(omega t)``
    (inlined in the kernel: no array crosses a call)."""
    terms = _closed_terms(kind, closed, c, s, omega, y[0], y[1], y[2], y[3])
    _derivatives(terms, c, s, y, kind, closed, omega, cp, active, v_imp, dy)


@njit(cache=True, inline="always")
def _rhs_closed(t, y, kind, closed, omega, cp, active, v_imp, dy):  # type: ignore[no-untyped-def]
    """The state's derivative for the closed-form kinds at time ``t``."""
    _rhs_closed_at(math.cos(omega * t), math.sin(omega * t), y, kind, closed, omega, cp, active, v_imp, dy)


@njit(cache=True, inline="always")
def _rhs(t, y, cm, omega, cp, active, v_imp, ws, dy):  # type: ignore[no-untyped-def]
    """The state's derivative ``dy`` at ``(t, y)`` in the current contact mode (eq. 4.1 and the W quadrature)."""
    if cm.kind == KIND_GENERAL:
        _rhs_general(t, y, cm, omega, cp, active, v_imp, ws, dy)
    else:
        _rhs_closed(t, y, cm.kind, cm.closed, omega, cp, active, v_imp, dy)


@njit(cache=True, inline="always")
def _gap4(x0, x1, xd0, xd1, cp):  # type: ignore[no-untyped-def]
    """Penetration and its rate at the offset ``x`` with rate ``x'``."""
    d = math.sqrt(x0 * x0 + x1 * x1)
    if d == 0.0:
        return -cp.clearance, 0.0
    return d - cp.clearance, (x0 * xd0 + x1 * xd1) / d


@njit(cache=True, inline="always")
def _gap(y, cp):
    """Penetration and its rate at state y."""
    return _gap4(y[0], y[1], y[2], y[3], cp)


@njit(cache=True, inline="always")
def _psi4(x0, x1, xd0, xd1, cp, v_imp):  # type: ignore[no-untyped-def]
    delta, ddot = _gap4(x0, x1, xd0, xd1, cp)
    return _contact_switch(delta, ddot, cp, v_imp)


@njit(cache=True, inline="always")
def _psi(y, cp, v_imp):
    return _psi4(y[0], y[1], y[2], y[3], cp, v_imp)


@njit(cache=True, inline="always")
def _normal_force4(x0, x1, xd0, xd1, cp, active, v_imp):  # type: ignore[no-untyped-def]
    """F_n at the offset ``x`` with rate ``x'`` (it does not depend on the rotation slip, which enters the friction
    force only)."""
    return _contact_force(x0, x1, xd0, xd1, cp, v_imp, active, 0.0)[2]


@njit(cache=True, inline="always")
def _normal_force(y, cp, active, v_imp):  # type: ignore[no-untyped-def]
    return _normal_force4(y[0], y[1], y[2], y[3], cp, active, v_imp)


@njit(cache=True, inline="always")
def _dense(theta, r1, r2, r3, r4, r5, out):
    t1 = 1.0 - theta
    for i in range(_NY):
        out[i] = r1[i] + theta * (r2[i] + t1 * (r3[i] + theta * (r4[i] + t1 * r5[i])))


@njit(cache=True, inline="always")
def _dense_offset(theta, r1, r2, r3, r4, r5, out, at):  # type: ignore[no-untyped-def]
    """The dense output's offset and rate ``(x0, x1, x0', x1')`` at ``theta`` into ``out[at:at + 4]``."""
    t1 = 1.0 - theta
    for i in range(4):
        out[at + i] = r1[i] + theta * (r2[i] + t1 * (r3[i] + theta * (r4[i] + t1 * r5[i])))


@njit(cache=True, inline="always")
def _copy(src, dst):  # type: ignore[no-untyped-def]
    for i in range(src.size):
        dst[i] = src[i]


@njit(cache=True)
def _integrate_start(cm, cp, run, t_out):
    """The state of a run at ``run.t0`` (``run.y0``) with its output buffers: what :func:`_integrate_resume`
    advances. ``(scalars (t, h, v_imp), counts (nfev, nacc, nrej, status, j_out, active), y, k1, fbuf, out_y,
    out_vimp, out_mode, acc, ws)``; every array is updated in place by each resumed chunk. A sample holds the
    state (dense output), the contact mode and the impact velocity of its contact phase: what the contact force
    there depends on (:func:`_sampled_forces` evaluates it when the histories are read). ``ws`` holds the
    mechanism's work arrays (``run.ws0``, copied): row 0 for the integration's stages, row 1 unused here (the
    sampled forces start from ``run.ws0``'s row 1, their own warm start, so that they cannot change the
    trajectory's arithmetic), row 2 the stages' array at the last accepted step."""
    omega = run.omega
    ws = run.ws0.copy()
    ws_int = ws[0]
    y = run.y0.copy()
    k1 = np.zeros(_NY)
    n_out = t_out.size
    out_y = np.zeros((n_out, _NY))
    out_vimp = np.zeros(n_out)
    out_mode = np.zeros(n_out, dtype=np.bool_)
    acc = new_accumulator()
    fbuf = np.zeros(5)
    j_out = 0
    v_imp = 0.0
    active = _psi(y, cp, v_imp) > 0.0
    t = run.t0
    _rhs(t, y, cm, omega, cp, active, v_imp, ws_int, k1)
    ws[2, :] = ws_int
    # record samples at t0
    while j_out < n_out and t_out[j_out] <= t:
        out_y[j_out, :] = y
        out_vimp[j_out] = v_imp
        out_mode[j_out] = active
        j_out += 1
    push_force_sample(fbuf, t, _normal_force(y, cp, active, v_imp))
    scalars = np.array([t, run.h0, v_imp])
    counts = np.array([1, 0, 0, 0, j_out, 1 if active else 0], dtype=np.int64)
    return scalars, counts, y, k1, fbuf, out_y, out_vimp, out_mode, acc, ws


@njit(cache=True)
def _integrate(cm, cp, run, t_out, log_t, log_kind):
    """One run to its end (or failure) in one call."""
    state = _integrate_start(cm, cp, run, t_out)
    _integrate_resume(cm, cp, run, t_out, log_t, log_kind, state, run.max_steps)
    scalars, counts, y, _k1, _fbuf, out_y, out_vimp, out_mode, acc, _ws = state
    return (
        counts[3],
        scalars[0],
        y,
        counts[0],
        counts[1],
        counts[2],
        out_y,
        out_vimp,
        out_mode,
        acc,
        scalars[2],
        counts[5] != 0,
    )


@njit(cache=True)
def _stages_general(t, h, y, k1, k2, k3, k4, k5, k6, k7, ytmp, ynew, cm, omega, cp, active, v_imp, ws):  # type: ignore[no-untyped-def]
    """The six new stages of a Dormand-Prince step on the general kind (the same formulas as in
    :func:`_integrate_resume`, which runs them inline for the closed-form kinds)."""
    for i in range(_NY):
        ytmp[i] = y[i] + h * _A21 * k1[i]
    _rhs_general(t + 0.2 * h, ytmp, cm, omega, cp, active, v_imp, ws, k2)
    for i in range(_NY):
        ytmp[i] = y[i] + h * (_A31 * k1[i] + _A32 * k2[i])
    _rhs_general(t + 0.3 * h, ytmp, cm, omega, cp, active, v_imp, ws, k3)
    for i in range(_NY):
        ytmp[i] = y[i] + h * (_A41 * k1[i] + _A42 * k2[i] + _A43 * k3[i])
    _rhs_general(t + 0.8 * h, ytmp, cm, omega, cp, active, v_imp, ws, k4)
    for i in range(_NY):
        ytmp[i] = y[i] + h * (_A51 * k1[i] + _A52 * k2[i] + _A53 * k3[i] + _A54 * k4[i])
    _rhs_general(t + 8.0 / 9.0 * h, ytmp, cm, omega, cp, active, v_imp, ws, k5)
    for i in range(_NY):
        ytmp[i] = y[i] + h * (_A61 * k1[i] + _A62 * k2[i] + _A63 * k3[i] + _A64 * k4[i] + _A65 * k5[i])
    _rhs_general(t + h, ytmp, cm, omega, cp, active, v_imp, ws, k6)
    for i in range(_NY):
        ynew[i] = y[i] + h * (_A71 * k1[i] + _A73 * k3[i] + _A74 * k4[i] + _A75 * k5[i] + _A76 * k6[i])
    _rhs_general(t + h, ynew, cm, omega, cp, active, v_imp, ws, k7)


@njit(cache=True)
def _integrate_resume(cm, cp, run, t_out, log_t, log_kind, state, pause_at):
    """Advance the run ``state`` (:func:`_integrate_start`) until ``run.t1``, a failure, or ``pause_at``
    accepted steps in all (status 0 with ``t < run.t1``: call again to go on). The state carries everything a
    step depends on, so a run cut into any chunks computes exactly the numbers of an uncut one."""
    scalars, counts, y, k1, fbuf, out_y, out_vimp, out_mode, acc, ws = state
    ws_int, ws_acc = ws[0], ws[2]
    general_kind = cm.kind == KIND_GENERAL
    kind, closed = cm.kind, cm.closed
    omega = run.omega
    adhesive = ADHESIVE[cp.law]
    t1, rtol, atol, max_step, t_start = run.t1, run.rtol, run.atol, run.max_step, run.t_start
    ynew = np.zeros(_NY)
    ytmp = np.zeros(_NY)
    yd = np.zeros(_NY)
    yq = np.zeros(16)  # offsets and rates at the quarter points of a step
    fq_step = np.zeros(4)  # the normal force there
    k2, k3, k4 = np.zeros(_NY), np.zeros(_NY), np.zeros(_NY)
    k5, k6, k7 = np.zeros(_NY), np.zeros(_NY), np.zeros(_NY)
    r1, r2, r3, r4, r5 = np.zeros(_NY), np.zeros(_NY), np.zeros(_NY), np.zeros(_NY), np.zeros(_NY)
    n_out = t_out.size
    t, h, v_imp = scalars[0], scalars[1], scalars[2]
    nfev, nacc, nrej, status, j_out = counts[0], counts[1], counts[2], counts[3], counts[4]
    active = counts[5] != 0
    while t < t1 and status == 0:
        if nacc >= run.max_steps:
            status = 1
            break
        if nacc >= pause_at:
            break
        if h > max_step:
            h = max_step
        if t + h > t1:
            h = t1 - t
        if h < 1e-14 * max(1.0, abs(t)):
            status = 2
            break
        if general_kind:  # one compiled call a step: the general path's arguments stay out of the closed path
            _stages_general(
                t, h, y, k1, k2, k3, k4, k5, k6, k7, ytmp, ynew, cm, omega, cp, active, v_imp, ws_int
            )
        else:
            for i in range(_NY):
                ytmp[i] = y[i] + h * _A21 * k1[i]
            _rhs_closed(t + 0.2 * h, ytmp, kind, closed, omega, cp, active, v_imp, k2)
            for i in range(_NY):
                ytmp[i] = y[i] + h * (_A31 * k1[i] + _A32 * k2[i])
            _rhs_closed(t + 0.3 * h, ytmp, kind, closed, omega, cp, active, v_imp, k3)
            for i in range(_NY):
                ytmp[i] = y[i] + h * (_A41 * k1[i] + _A42 * k2[i] + _A43 * k3[i])
            _rhs_closed(t + 0.8 * h, ytmp, kind, closed, omega, cp, active, v_imp, k4)
            for i in range(_NY):
                ytmp[i] = y[i] + h * (_A51 * k1[i] + _A52 * k2[i] + _A53 * k3[i] + _A54 * k4[i])
            _rhs_closed(t + 8.0 / 9.0 * h, ytmp, kind, closed, omega, cp, active, v_imp, k5)
            for i in range(_NY):
                ytmp[i] = y[i] + h * (
                    _A61 * k1[i] + _A62 * k2[i] + _A63 * k3[i] + _A64 * k4[i] + _A65 * k5[i]
                )
            c_end, s_end = math.cos(omega * (t + h)), math.sin(omega * (t + h))  # stages 6 and 7 share t + h
            _rhs_closed_at(c_end, s_end, ytmp, kind, closed, omega, cp, active, v_imp, k6)
            for i in range(_NY):
                ynew[i] = y[i] + h * (
                    _A71 * k1[i] + _A73 * k3[i] + _A74 * k4[i] + _A75 * k5[i] + _A76 * k6[i]
                )
            _rhs_closed_at(c_end, s_end, ynew, kind, closed, omega, cp, active, v_imp, k7)
        nfev += 6
        err = 0.0
        for i in range(4):
            sc = atol[i] + rtol[i] * max(abs(y[i]), abs(ynew[i]))
            ei = h * (_E1 * k1[i] + _E3 * k3[i] + _E4 * k4[i] + _E5 * k5[i] + _E6 * k6[i] + _E7 * k7[i]) / sc
            err += ei * ei
        err = math.sqrt(err / 4.0)
        if not math.isfinite(err):
            if h < 1e-12 * max(1.0, abs(t)):
                status = 3
                break
            h *= 0.1
            nrej += 1
            if general_kind:  # the next attempt warm-starts from the accepted state, not from a wild stage
                _copy(ws_acc, ws_int)
            continue
        if err > 1.0:
            h *= max(0.2, 0.9 * err**-0.2)
            nrej += 1
            if general_kind:
                _copy(ws_acc, ws_int)
            continue
        # accepted: dense-output coefficients
        for i in range(_NY):
            r1[i] = y[i]
            r2[i] = ynew[i] - y[i]
            r3[i] = h * k1[i] - r2[i]
            r4[i] = r2[i] - h * k7[i] - r3[i]
            r5[i] = h * (_D1 * k1[i] + _D3 * k3[i] + _D4 * k4[i] + _D5 * k5[i] + _D6 * k6[i] + _D7 * k7[i])
        # look for a mode switch at 3 interior points and the end
        th_hi = 1.0
        switched = False
        th_lo = 0.0
        for q in range(1, 5):
            th_q = 0.25 * q
            a = 4 * (q - 1)
            _dense_offset(th_q, r1, r2, r3, r4, r5, yq, a)
            x0, x1, xd0, xd1 = yq[a], yq[a + 1], yq[a + 2], yq[a + 3]
            delta, ddot = _gap4(x0, x1, xd0, xd1, cp)
            s_q = _contact_switch_sign(delta, ddot, cp, v_imp)  # psi's sign (the zero is located on psi)
            fq_step[q - 1] = _normal_force4(x0, x1, xd0, xd1, cp, active, v_imp)  # for an unswitched step
            if (active and s_q <= 0.0) or ((not active) and s_q > 0.0):
                th_hi = th_q
                switched = True
                break
            th_lo = th_q
        if switched:
            # locate the switch on the dense output; keep the bracket end on the new side
            _dense(th_lo, r1, r2, r3, r4, r5, yd)
            g_lo = _psi(yd, cp, v_imp)
            _dense(th_hi, r1, r2, r3, r4, r5, yd)
            g_hi = _psi(yd, cp, v_imp)
            br = event_bracket(th_lo, g_lo, th_hi, g_hi)
            while event_bracket_open(br, EVENT_XTOL):
                th_m = event_bracket_point(br)
                _dense(th_m, r1, r2, r3, r4, r5, yd)
                g_m = _psi(yd, cp, v_imp)
                new_side = (active and g_m <= 0.0) or ((not active) and g_m > 0.0)
                br = event_bracket_update(br, th_m, g_m, new_side)
            th_end = br.hi
        else:
            th_end = 1.0
        t_end = t + th_end * h
        # output samples and force extremes on [t, t_end] (old mode)
        f_lo = np.inf
        f_hi = -np.inf
        for q in range(1, 5):
            th_q = 0.25 * q * th_end
            a = 4 * (q - 1)
            if switched:
                _dense_offset(th_q, r1, r2, r3, r4, r5, yq, a)
                fq = _normal_force4(yq[a], yq[a + 1], yq[a + 2], yq[a + 3], cp, active, v_imp)
            else:  # the switch check's points (th_end = 1)
                fq = fq_step[q - 1]
            lo_q, hi_q = push_force_sample(fbuf, t + th_q * h, fq)
            f_lo = min(f_lo, lo_q)
            f_hi = max(f_hi, hi_q)
        while j_out < n_out and t_out[j_out] <= t_end:
            th_s = (t_out[j_out] - t) / h
            t1_s = 1.0 - th_s
            for i in range(_NY):  # _dense into the sample's row
                out_y[j_out, i] = r1[i] + th_s * (r2[i] + t1_s * (r3[i] + th_s * (r4[i] + t1_s * r5[i])))
            out_vimp[j_out] = v_imp
            out_mode[j_out] = active
            j_out += 1
        if not adhesive:  # the refined minimum of a non-adhesive law at a graze: no negative force
            f_lo = max(f_lo, 0.0)
        record_interval(acc, t, t_end, t_start, active, f_lo, f_hi)
        nacc += 1
        if switched:
            _dense(th_end, r1, r2, r3, r4, r5, y)
            t = t_end
            active = not active
            if active:
                _delta, ddot = _gap(y, cp)
                v_imp = ddot
            if not record_transition(acc, log_t, log_kind, t, t_start, IMPACT if active else LOSS):
                status = 4
                break
            _rhs(t, y, cm, omega, cp, active, v_imp, ws_int, k1)
            nfev += 1
            reset_force_samples(fbuf)
            push_force_sample(fbuf, t, _normal_force(y, cp, active, v_imp))
            h = max(h * th_end, 1e-3 * h)
        else:
            for i in range(_NY):
                y[i] = ynew[i]
                k1[i] = k7[i]
            t = t + h
            # err < 1.8e-4: 0.9 err^-0.2 > 5.04, beyond the cap (the same factor without the pow)
            fac = 5.0 if err < 1.8e-4 else min(5.0, max(0.2, 0.9 * err**-0.2))
            h *= fac
        if general_kind:
            _copy(ws_int, ws_acc)
    scalars[0], scalars[1], scalars[2] = t, h, v_imp
    counts[0], counts[1], counts[2], counts[3], counts[4] = nfev, nacc, nrej, status, j_out
    counts[5] = 1 if active else 0


def _pack_mechanisms(cms: list[CompiledMechanism]) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
    """Many compiled mechanisms as padded arrays for the batch kernel: ``mi`` (n, 7) int64 rows ``(kind,
    driver_body, driver_joint, clearance_joint, n_closed, n_bodies, n_joints)`` and the array fields of
    :class:`~clearance_env.mechanism.compiled.CompiledMechanism`, each stacked with zero padding."""
    nc = max(cm.closed.size for cm in cms)
    nb = max(cm.body_mass.size for cm in cms)
    nj = max(cm.joint_type.size for cm in cms)
    n = len(cms)
    mi = np.zeros((n, 7), dtype=np.int64)
    closed, mass, inertia = np.zeros((n, nc)), np.zeros((n, nb)), np.zeros((n, nb))
    com, q_guess = np.zeros((n, nb, 2)), np.zeros((n, 3 * nb))
    jtype, jbodies = np.zeros((n, nj), dtype=np.int64), np.zeros((n, nj, 2), dtype=np.int64)
    jpoints, jaxis = np.zeros((n, nj, 2, 2)), np.zeros((n, nj, 2))
    for i, cm in enumerate(cms):
        b, j = cm.body_mass.size, cm.joint_type.size
        mi[i] = (cm.kind, cm.driver_body, cm.driver_joint, cm.clearance_joint, cm.closed.size, b, j)
        closed[i, : cm.closed.size] = cm.closed
        mass[i, :b], inertia[i, :b], com[i, :b], q_guess[i, : 3 * b] = (
            cm.body_mass,
            cm.body_inertia,
            cm.body_com,
            cm.q_guess,
        )
        jtype[i, :j], jbodies[i, :j], jpoints[i, :j], jaxis[i, :j] = (
            cm.joint_type,
            cm.joint_bodies,
            cm.joint_points,
            cm.joint_axis,
        )
    return mi, (closed, mass, inertia, com, jtype, jbodies, jpoints, jaxis, q_guess)


@njit(cache=True)
def _unpack_mechanism(mi, mech, i):  # type: ignore[no-untyped-def]
    """Row ``i`` of :func:`_pack_mechanisms` as a CompiledMechanism (contiguous copies, as a single run has)."""
    closed, mass, inertia, com, jtype, jbodies, jpoints, jaxis, q_guess = mech
    kind, driver_body, driver_joint, clearance_joint, nc, nb, nj = (
        mi[i, 0],
        mi[i, 1],
        mi[i, 2],
        mi[i, 3],
        mi[i, 4],
        mi[i, 5],
        mi[i, 6],
    )
    return CompiledMechanism(
        kind,
        closed[i, :nc].copy(),
        mass[i, :nb].copy(),
        inertia[i, :nb].copy(),
        com[i, :nb].copy(),
        jtype[i, :nj].copy(),
        jbodies[i, :nj].copy(),
        jpoints[i, :nj].copy(),
        jaxis[i, :nj].copy(),
        driver_body,
        driver_joint,
        clearance_joint,
        q_guess[i, : 3 * nb].copy(),
        np.full(1, clearance_joint, dtype=np.int64),
    )


def _integrate_many_body(mi, mech, cps, runs, rtols, atols, y0s, ws0s, nws, t_out, max_events):  # type: ignore[no-untyped-def]
    """``_integrate`` for many runs; the rows of the arrays are the runs' NamedTuples (compiled twice below):
    ``mi`` and ``mech`` are the mechanisms packed by :func:`_pack_mechanisms`."""
    n = mi.shape[0]
    accs = np.zeros((n, new_accumulator().size))
    logs_t = np.zeros((n, max_events))
    logs_kind = np.zeros((n, max_events), dtype=np.int64)
    status = np.zeros(n, dtype=np.int64)
    t_reached = np.zeros(n)
    counts = np.zeros((n, 3), dtype=np.int64)
    for i in prange(n):
        cm = _unpack_mechanism(mi, mech, i)
        c = cps[i]
        cp = ContactParams(int(c[0]), c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8])
        r = runs[i]
        ws0 = ws0s[i, :, : nws[i]].copy()
        run = RunSettings(r[0], r[1], r[2], rtols[i], atols[i], r[3], r[4], int(r[5]), y0s[i], r[6], ws0)
        st, t, _y, nfev, nacc, nrej, _oy, _ov, _om, acc, _v, _a = _integrate(
            cm, cp, run, t_out, logs_t[i], logs_kind[i]
        )
        accs[i] = acc
        status[i] = st
        t_reached[i] = t
        counts[i, 0], counts[i, 1], counts[i, 2] = nfev, nacc, nrej
    return status, t_reached, counts, accs, logs_t, logs_kind


def _named_copy(func: Any, name: str) -> Any:
    """``func`` as a new function object called ``name``. Numba's cache names its files by qualified name and
    line, not by the compile flags: two dispatchers of ONE function (serial and ``parallel=True``) share a cache
    entry, and whichever is compiled first is then loaded by both (the parallel batch ran serially)."""
    copy = types.FunctionType(func.__code__, func.__globals__, name, func.__defaults__, func.__closure__)
    copy.__qualname__ = name
    copy.__doc__ = func.__doc__
    return copy


_integrate_serial = njit(cache=True)(_named_copy(_integrate_many_body, "_integrate_many_serial"))
_integrate_parallel = njit(cache=True, parallel=True)(
    _named_copy(_integrate_many_body, "_integrate_many_parallel")
)


def _integrate_many(mi, mech, cps, runs, rtols, atols, y0s, ws0s, nws, t_out, max_events, threads=1):  # type: ignore[no-untyped-def]
    """Serial with ``threads`` < 2 (always for one run: a thread team costs more than it saves there);
    otherwise ``threads`` numba threads over the runs in numba's default static chunks
    (``numba.parallel_chunksize(1)``, one run at a time, measured slower than the serial loop with the OpenMP
    layer: 74 ms against 59 ms serial and 34 ms static for 8 runs on 2 cores). The count is chosen by
    :mod:`clearance_env.simulation.threads`."""
    if mi.shape[0] == 1 or threads < 2:
        return _integrate_serial(mi, mech, cps, runs, rtols, atols, y0s, ws0s, nws, t_out, max_events)
    import numba

    previous = numba.get_num_threads()
    numba.set_num_threads(min(int(threads), int(numba.config.NUMBA_NUM_THREADS)))
    try:
        return _integrate_parallel(mi, mech, cps, runs, rtols, atols, y0s, ws0s, nws, t_out, max_events)
    finally:
        numba.set_num_threads(previous)


@dataclass(frozen=True)
class RigidSummary:
    """What a batched rigid simulation returns per run: status and statistics, no time histories."""

    status: int
    """0 success, -1 failure (see ``message``)."""
    message: str
    statistics: ContactStatistics
    nfev: int
    nsteps: int
    joint_statistics: dict[str, ContactStatistics] | None = None
    """Each clearance joint's statistics (``statistics`` the worst joint's), as
    :attr:`SimulationResult.joint_statistics`."""

    @property
    def success(self) -> bool:
        return self.status == 0


def _tolerances(
    scenario: Scenario,
    contact: Any,
    effective_mass: float,
    rtol: float,
    reference_force: float | None = None,
    error_scale: str = "contact",
) -> tuple[np.ndarray, np.ndarray, float]:
    """Relative and absolute tolerances of the state ``(x0, x1, x0', x1')`` and the contact frequency.

    ``error_scale="contact"``: offsets absolute only, ``rtol * d_ref`` (near contact ``|x| ~ e``, so a relative
    part would loosen it back to ``rtol * e``); rates ``rtol * d_ref * w_c`` plus the relative part ``rtol * |x'|``
    (module docstring). ``"clearance"``: the earlier control, ``rtol`` relative on every component plus ``rtol e``
    (offsets) and ``rtol e w`` (rates), ``w`` from the stiffness (LN linearized at ``delta = 0.1 e``).
    """
    if error_scale == "clearance":
        e = scenario.clearance
        if contact.law_id == LANKARANI_NIKRAVESH:
            k_lin = contact.stiffness * (0.1 * e) ** (contact.exponent - 1.0)
        else:
            k_lin = contact.stiffness
        w = max(math.sqrt(k_lin / effective_mass), scenario.omega)
        return np.full(4, rtol), np.array([rtol * e, rtol * e, rtol * e * w, rtol * e * w]), w
    sc = contact_scales(scenario, contact, effective_mass, reference_force)
    tol_x = rtol * sc.offset
    return (
        np.array([0.0, 0.0, rtol, rtol]),
        np.array([tol_x, tol_x, tol_x * sc.frequency, tol_x * sc.frequency]),
        sc.frequency,
    )


def _setup(
    scenario: Scenario,
    options: IntegratorOptions,
    grid_period: float,
    t_end: float,
    t_start: float,
    e_mass,
    t0: float = 0.0,
    closed_form: bool = True,
):  # type: ignore[no-untyped-def]
    """Everything a run needs besides the grid: kernel parameters, reference force, effective mass, contact."""
    cm = _compiled_mechanism(scenario, closed_form)
    reference_force, m0 = _nominal_scales(scenario)
    m_eff = m0 if e_mass is None else float(e_mass)
    contact = resolve_contact(scenario.joint.contact, scenario.clearance, m_eff, scenario.joint.pin_radius)
    rtol, atol, w_contact = _tolerances(
        scenario, contact, m_eff, float(options.rtol), reference_force, options.error_scale
    )
    run = RunSettings(
        t0=float(t0),
        t1=t_end,
        h0=0.01 / w_contact,
        rtol=rtol,
        atol=atol,
        max_step=options.max_step_fraction * grid_period,
        t_start=t_start,
        max_steps=options.step_budget(t_end / grid_period, w_contact, float(scenario.omega)),
        y0=np.zeros(_NY),
        omega=float(scenario.omega),
        ws0=_work_arrays(cm, float(scenario.omega), float(t0)),
    )
    return cm, contact, run, reference_force, m_eff


def _work_arrays(cm: CompiledMechanism, omega: float, t0: float) -> np.ndarray:
    """(3, n): the general kind's work array warm-started at ``t0`` (row 0 for the stages, row 1 for the
    samples, row 2 the stages' array at the last accepted step, restored after a rejected one so that a wild
    trial stage cannot poison the next attempt's warm start); the closed-form kinds need none."""
    if cm.kind != KIND_GENERAL:
        return np.zeros((3, 0))
    ws = general.new_workspace(cm, omega, t0)
    return np.stack([ws, ws, ws])


def simulate_rigid_batch(
    scenarios: list[Scenario],
    *,
    revolutions: float = 4.0,
    transient_revolutions: float = 1.0,
    options: IntegratorOptions | None = None,
    max_events: int = 20_000,
    threads: int | ThreadPolicy | None = None,
) -> list[RigidSummary]:
    """The statistics of :func:`simulate_rigid` for many scenarios at once, in parallel, without time histories.

    The same compiled integrator runs every scenario (threads over the batch), so each run's statistics are
    identical to those of ``simulate_rigid`` with the same arguments. ``max_events`` bounds each run's transition
    log (a run that exceeds it fails with status -1, as ``IntegratorOptions.max_events`` does).

    Parameters
    ----------
    scenarios : list of Scenario
        One run each (designs and operating conditions may all differ).
    revolutions, transient_revolutions, options
        As for :func:`simulate_rigid`.
    max_events : int
        Capacity of each run's transition log.
    threads : int, ThreadPolicy or None
        numba threads over the batch: an int (1: serial), a :class:`~clearance_env.simulation.threads.
        ThreadPolicy` that measures serial against threaded and keeps the faster, or None: as many as there are
        free cores (:func:`~clearance_env.simulation.threads.threads_for_batch`). It changes no number.

    Returns
    -------
    list of RigidSummary
        In the order of ``scenarios``.
    """
    options = options or IntegratorOptions()
    if not scenarios:
        return []
    several = [i for i, sc in enumerate(scenarios) if sc.extra_joints]
    if several:  # clearance at several joints: the multi-joint kernel, one run each; the others batched
        single = [i for i in range(len(scenarios)) if i not in set(several)]
        out: list[RigidSummary | None] = [None] * len(scenarios)
        for i in several:
            r = simulate_rigid(
                scenarios[i],
                revolutions=revolutions,
                transient_revolutions=transient_revolutions,
                samples_per_revolution=8,  # statistics only: few samples (they do not change the statistics)
                options=options,
            )
            out[i] = RigidSummary(r.status, r.message, r.statistics, r.nfev, r.nsteps, r.joint_statistics)
        rest = simulate_rigid_batch(
            [scenarios[i] for i in single],
            revolutions=revolutions,
            transient_revolutions=transient_revolutions,
            options=options,
            max_events=max_events,
            threads=threads,
        )
        for i, r in zip(single, rest, strict=True):
            out[i] = r
        return out  # type: ignore[return-value]
    max_events = min(int(max_events), options.event_capacity(revolutions))
    grids = [run_grid(sc.omega, revolutions, transient_revolutions, 8, 1) for sc in scenarios]
    setups = [
        _setup(sc, options, g.period, g.t_end, g.t_start, None)
        for sc, g in zip(scenarios, grids, strict=True)
    ]
    mi, mech = _pack_mechanisms([s[0] for s in setups])
    cps = np.array([s[1].params for s in setups], dtype=float)
    runs = np.array(
        [[r.t0, r.t1, r.h0, r.max_step, r.t_start, r.max_steps, r.omega] for r in (s[2] for s in setups)]
    )
    rtols = np.array([s[2].rtol for s in setups])
    atols = np.array([s[2].atol for s in setups])
    y0s = np.array([s[2].y0 for s in setups])
    nws = np.array([s[2].ws0.shape[1] for s in setups], dtype=np.int64)
    ws0s = np.zeros((len(setups), 3, int(nws.max())))
    for i, s in enumerate(setups):
        ws0s[i, :, : nws[i]] = s[2].ws0
    if isinstance(threads, ThreadPolicy):
        n_threads = threads.choose(len(scenarios))
    elif threads is None:
        n_threads = threads_for_batch(len(scenarios))
    elif isinstance(threads, bool) or not isinstance(threads, int | np.integer) or threads < 1:
        raise ValueError(f"threads = {threads!r} must be an integer >= 1, a ThreadPolicy or None")
    else:
        n_threads = int(threads)
    wall = time.perf_counter()
    status, t_reached, counts, accs, logs_t, logs_kind = _integrate_many(
        mi, mech, cps, runs, rtols, atols, y0s, ws0s, nws, np.zeros(0), max_events, n_threads
    )
    if isinstance(threads, ThreadPolicy):
        threads.record(n_threads, len(scenarios), time.perf_counter() - wall)
    out = []
    for i, (sc, g) in enumerate(zip(scenarios, grids, strict=True)):
        st = ContactStatistics.from_log(
            accs[i], logs_t[i], logs_kind[i], sc.omega, g.t_start, min(t_reached[i], g.t_end), setups[i][3]
        )
        code = int(status[i])
        out.append(
            RigidSummary(
                0 if code == 0 else -1,
                status_message(code, "IntegratorOptions"),
                st,
                int(counts[i, 0]),
                int(counts[i, 1]),
                {sc.joint.name: st},
            )
        )
    return out


def mechanism_type(mechanism: object) -> str:
    """The ``[mechanism] type`` of a mechanism object (:func:`clearance_env.mechanism.kinds.type_name`:
    ``"slider-crank"``, ``"four-bar"``, ... or ``"linkage"``)."""
    from .mechanism.kinds import type_name

    return type_name(mechanism)


def _clearance_joint(scenario: Scenario) -> str:
    return str(getattr(scenario.joint, "name", "A"))


def _nominal_scales(scenario: Scenario) -> tuple[float, float]:
    """The contact's scales from the nominal mechanism: the cycle mean of the nominal reaction's magnitude at the
    clearance joint (the reference force) and the cycle mean of Haines' M0 there (the default effective mass)."""
    mech, joint = scenario.mechanism, _clearance_joint(scenario)
    if isinstance(mech, SliderCrank) and joint == "A":  # today's functions (the same numbers)
        return mean_bearing_force(scenario), cycle_mean_inertia(scenario)
    th = crank_angles(360)
    force, _ = joint_load_and_rate(mech, scenario.counterweights, joint, scenario.omega, th)
    inertia = joint_inertia(mech, scenario.counterweights, joint, th)
    m0 = 0.5 * (inertia[:, 0, 0] + inertia[:, 1, 1])
    return float(np.mean(np.hypot(force[:, 0], force[:, 1]))), float(np.mean(m0))


def _compiled_mechanism(scenario: Scenario, closed_form: bool = True) -> CompiledMechanism:
    """The scenario's mechanism, counterweights and clearance joint as the kernel takes them
    (:func:`~clearance_env.mechanism.compiled.compile_mechanism`: a closed form where one exists, else the general
    kind); ``closed_form=False`` forces the general kind (a cross-check of the closed forms)."""
    mech = scenario.mechanism
    if isinstance(mech, SliderCrank) and scenario.counterweight.body != "coupler":
        raise ValueError(
            f"Counterweight.body = {scenario.counterweight.body!r}: the slider-crank's design counterweight "
            "sits on the coupler"
        )
    cm = compile_mechanism(mech, scenario.counterweights, _clearance_joint(scenario))
    if not closed_form and cm.kind != KIND_GENERAL:
        cm = cm._replace(kind=KIND_GENERAL, closed=np.zeros(0))
    return cm


def simulate_rigid(
    scenario: Scenario,
    *,
    revolutions: float = 4.0,
    transient_revolutions: float = 1.0,
    samples_per_revolution: int = 3600,
    options: IntegratorOptions | None = None,
    effective_mass: float | None = None,
    progress: bool = False,
    closed_form: bool = True,
) -> SimulationResult:
    """Simulate the rigid-link mechanism with the clearance joint (eq. 4.1) from the centred start.

    Parameters
    ----------
    scenario : Scenario
        Mechanism, counterweight, clearance joint (contact law) and crank speed.
    revolutions : float
        Crank revolutions to simulate, >= ``transient_revolutions + 1``.
    transient_revolutions : float
        Initial revolutions excluded from the statistics, >= 0.
    samples_per_revolution : int
        Uniform output samples per revolution (the statistics do not depend on it).
    options : IntegratorOptions, optional
        Integrator settings.
    effective_mass : float, optional
        m_eff [kg] of the default Kelvin-Voigt damping; None gives the cycle mean of M0.
    progress : bool
        Show a progress bar (crank revolutions, stderr) when the run takes longer than a few seconds. Long runs
        are advanced in chunks of a fraction of a second either way, so Ctrl-C stops them at once; the chunks
        do not change a number (:mod:`clearance_env.simulation.chunked`).
    closed_form : bool
        Use the mechanism's closed form (kinds 1 and 2) where one exists; False runs the general kernel (kind 0)
        on any mechanism, a cross-check of the closed forms.

    Returns
    -------
    SimulationResult
        Sampled histories, event-located statistics, ``status`` 0 or -1 with ``message``. With
        ``scenario.extra_joints`` (clearance at several joints) the run is that of
        :func:`clearance_env.rigid_multi.simulate_rigid_multi` on ``scenario.clearance_joints``:
        ``joint_statistics`` holds each joint's statistics, ``statistics`` the worst joint's, the joint
        histories (``contact_force``, ``normal_force``, ``journal_offset``, ``in_contact``, ``event_times``...)
        are the worst joint's, ``driving_torque`` the motor's, ``extras["joint_histories"]`` every joint's
        (``force`` (n, 4) ``F_x, F_y, F_n, F_t``, ``journal_offset``, ``journal_offset_rate``, ``in_contact``,
        ``impact_velocity``, ``event_times``, ``event_kinds``); a slider-crank's ``slider_force`` is
        ``-F_By`` of B's contact force when B is one of the clearance joints (reading it raises a ``ValueError``
        when B is ideal); ``effective_mass`` must then be None.

    Examples
    --------
    >>> from clearance_env import preset
    >>> simulate_rigid(preset("paper")).statistics.loss_events_per_rev
    5.0
    """
    options = options or IntegratorOptions()
    if scenario.extra_joints:
        return _simulate_several(
            scenario, revolutions, transient_revolutions, samples_per_revolution, options, effective_mass
        )
    grid = run_grid(
        scenario.omega,
        revolutions,
        transient_revolutions,
        samples_per_revolution,
        options.event_capacity(revolutions),
    )
    cm, contact, run, reference_force, m_eff = _setup(
        scenario, options, grid.period, grid.t_end, grid.t_start, effective_mass, closed_form=closed_form
    )
    return _run(
        scenario, cm, contact, run, reference_force, m_eff, grid.t_out, grid.log_t, grid.log_kind, progress
    )


def _no_slider_force(joints: tuple[str, ...]) -> np.ndarray:
    raise ValueError(
        f"SimulationResult.slider_force: a slider-crank run with clearance at several joints {joints} and B ideal "
        "samples each clearance joint's force, offset and mode and the motor torque, not B's constraint force that "
        "sets the guide force; add B to the clearance joints, or simulate one joint at a time "
        "(Scenario.only_joint(name)) for it"
    )


def _guide_force_from_b(force_b: np.ndarray) -> np.ndarray:
    """The guide's normal force on the slider [N], ``(n,)``, with clearance at B: ``N = -F_By``.

    The slider translates along the ideal guide (the x axis at the offset), so its y acceleration is zero and its
    y equation of motion ``m_s * 0 = F_By + N`` gives ``N = -F_By``, ``F_B`` B's contact force on the slider (B's
    second body) from the coupler, friction included: the relation :func:`clearance_env.nominal.slider_joint_forces`
    applies to the nominal ``F_B``, independent of the slider's mass. ``force_b``: B's ``(n, 4)`` history
    ``F_x, F_y, F_n, F_t``."""
    return -force_b[:, 1].copy()


def _resolved_contact(scenario: Scenario) -> Any:
    """The contact law of the scenario's joint as the kernel resolves it (default damping from its M0)."""
    _, m0 = _nominal_scales(scenario)
    return resolve_contact(scenario.joint.contact, scenario.clearance, m0, scenario.joint.pin_radius)


def _simulate_several(
    scenario: Scenario,
    revolutions: float,
    transient_revolutions: float,
    samples_per_revolution: int,
    options: IntegratorOptions,
    effective_mass: float | None,
) -> SimulationResult:
    """:func:`simulate_rigid` with clearance at every joint of ``scenario.clearance_joints`` (k > 1): the run of
    :func:`clearance_env.rigid_multi.simulate_rigid_multi`, its statistics and histories as a SimulationResult
    (the worst joint's at top level, every joint's in ``extras["joint_histories"]``)."""
    from .simulation.registry import get_simulator

    # the multi-joint kernel builds on this module: found through the registry, not imported (no import circle)
    simulate_rigid_multi = get_simulator("rigid").several_joints_function_object()
    names = scenario.clearance_joint_names
    if effective_mass is not None:
        raise ValueError(
            f"effective_mass = {effective_mass!r}: with clearance at several joints {names} each joint takes the "
            "cycle mean of its own M0 (give each ClearanceJoint's contact an explicit damping instead); "
            "effective_mass must be None"
        )
    check_run_arguments(revolutions, transient_revolutions, samples_per_revolution)
    wall = time.perf_counter()
    res = simulate_rigid_multi(
        replace(scenario, extra_joints=()),
        scenario.clearance_joints,
        revolutions=revolutions,
        transient_revolutions=transient_revolutions,
        samples_per_revolution=samples_per_revolution,
        options=options,
    )
    wall = time.perf_counter() - wall
    worst = res.worst_joint
    ev_t, ev_k = res.events[worst]
    mech = mechanism_type(scenario.mechanism)
    return worst_joint_result(
        "rigid",
        scenario,
        res,
        transient_revolutions,
        mechanism=mech,
        slider_force=(
            None
            if mech != "slider-crank"
            else _guide_force_from_b(res.joint_forces["B"])
            if "B" in names
            else Deferred(_no_slider_force, (names,))  # type: ignore[arg-type]
        ),
        event_times=ev_t,
        event_kinds=ev_k,
        extras={
            "wall_time_s": wall,
            "contact": _resolved_contact(scenario.only_joint(worst)),
            "journal_offset_rate": res.journal_offset_rates[worst],
            "work_by_crank": res.work_by_crank,
            "joint_histories": {
                n: {
                    "force": res.joint_forces[n],
                    "journal_offset": res.journal_offsets[n],
                    "journal_offset_rate": res.journal_offset_rates[n],
                    "in_contact": res.in_contact[n],
                    "impact_velocity": res.impact_velocities[n],
                    "event_times": res.events[n][0],
                    "event_kinds": res.events[n][1],
                }
                for n in names
            },
        },
    )


def simulate_rigid_window(
    scenario: Scenario,
    start_time: float,
    end_time: float,
    initial_state: Any,
    *,
    samples_per_revolution: int = 3600,
    options: IntegratorOptions | None = None,
    effective_mass: float | None = None,
    progress: bool = False,
    closed_form: bool = True,
) -> SimulationResult:
    """Simulate eq. (4.1) on ``[start_time, end_time]`` from a given state (e.g. contact before one flypast).

    The same compiled integrator as :func:`simulate_rigid`, started at ``t0 = start_time`` from
    ``initial_state`` instead of the centred journal at ``t = 0``; the crank angle is ``omega t`` throughout,
    so the force history is the mechanism's own. The statistics describe the whole window (no transient
    is discarded); their per-revolution rates are counts divided by the window's length in revolutions.
    :func:`clearance_env.haines.flypast_simulation.quasi_static_state` builds a start in quasi-static
    contact.

    Parameters
    ----------
    scenario : Scenario
    start_time, end_time : float
        The window [s], ``start_time < end_time``, at most 10000 revolutions long.
    initial_state : array_like
        ``(x0, x1, xd0, xd1)`` [m, m/s] (journal offset from the pin and its rate) or with the crank-work
        quadrature ``W`` [J] as a fifth entry (default 0).
    samples_per_revolution, options, effective_mass, progress, closed_form
        As for :func:`simulate_rigid` (at least 2 output samples are taken).

    Returns
    -------
    SimulationResult
        ``steady_start = start_time``.
    """
    options = options or IntegratorOptions()
    if scenario.extra_joints:
        raise ValueError(
            f"Scenario.extra_joints: simulate_rigid_window takes one clearance joint, not "
            f"{scenario.clearance_joint_names} (use simulate_rigid, or Scenario.only_joint(name))"
        )
    t0, t1 = (float(v) for v in (start_time, end_time))
    period = 2.0 * math.pi / scenario.omega
    if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1 <= t0 + MAX_REVOLUTIONS * period):
        raise ValueError(
            f"start_time = {start_time!r}, end_time = {end_time!r} must be finite with "
            f"start_time < end_time <= start_time + {MAX_REVOLUTIONS:g} revolutions"
        )
    y0 = np.zeros(_NY)
    state = np.asarray(initial_state, dtype=float).reshape(-1)
    if state.size not in (4, _NY) or not np.all(np.isfinite(state)):
        raise ValueError(
            f"initial_state = {initial_state!r} must hold 4 (x0, x1, xd0, xd1) or 5 (and W) finite numbers"
        )
    y0[: state.size] = state
    n_per = check_run_arguments(1.0, 0.0, samples_per_revolution)
    revs = (t1 - t0) / period
    if revs * n_per > 2e7:
        raise ValueError(
            f"the window holds {revs * n_per:.3g} output samples (more than 2e7): "
            "lower samples_per_revolution"
        )
    t_out = np.linspace(t0, t1, max(2, round(revs * n_per) + 1))
    cm, contact, run, reference_force, m_eff = _setup(
        scenario, options, period, t1, t0, effective_mass, t0=t0, closed_form=closed_form
    )
    w_contact = contact_scales(scenario, contact, m_eff, reference_force).frequency
    run = run._replace(t0=t0, y0=y0, max_steps=options.step_budget(revs, w_contact, float(scenario.omega)))
    n_ev = options.event_capacity(revs)
    log_t, log_kind = np.empty(n_ev), np.empty(n_ev, dtype=np.int64)
    return _run(scenario, cm, contact, run, reference_force, m_eff, t_out, log_t, log_kind, progress)


def _run(scenario, cm, contact, run, reference_force, m_eff, t_out, log_t, log_kind, progress=False):  # type: ignore[no-untyped-def]
    """Integrate one run (output samples ``t_out``) in chunks (:mod:`clearance_env.simulation.chunked`) and
    assemble its result (statistics from run.t_start)."""
    omega = scenario.omega
    wall = time.perf_counter()
    state = _integrate_start(cm, contact.params, run, t_out)
    scalars, counts, _y, _k1, _fbuf, out_y, out_vimp, out_mode, acc, _ws = state

    def advance(pause_at: int) -> tuple[float, int, int]:
        _integrate_resume(cm, contact.params, run, t_out, log_t, log_kind, state, pause_at)
        return float(scalars[0]), int(counts[1]), int(counts[3])

    period = 2.0 * math.pi / omega
    advance_in_chunks(
        advance, run.t0, run.t1, period, first_chunk_steps=20_000, progress=progress, desc="rigid"
    )
    status, t_reached, nfev, nacc, nrej = int(counts[3]), float(scalars[0]), counts[0], counts[1], counts[2]
    wall = time.perf_counter() - wall
    n_done = int(np.searchsorted(t_out, t_reached, side="right")) if status else t_out.size
    stats = ContactStatistics.from_log(
        acc, log_t, log_kind, omega, run.t_start, min(t_reached, run.t1), reference_force
    )
    n_log = int(acc[N_LOG])
    forces = SampledForces(
        cm,
        contact.params,
        omega,
        t_out[:n_done],
        out_y[:n_done],
        out_mode[:n_done],
        out_vimp[:n_done],
        run.ws0[1],
    )
    return _assemble_result(
        scenario,
        cm,
        status,
        nfev,
        nacc,
        nrej,
        t_out[:n_done],
        out_y[:n_done],
        forces,
        out_mode[:n_done],
        stats,
        run.t_start,
        log_t[:n_log].copy(),
        log_kind[:n_log].copy(),
        {
            "wall_time_s": wall,
            "effective_mass": m_eff,
            "contact": contact,
            "work_by_crank": out_y[:n_done, 4],  # views of the kernel's output, as the other arrays are
            "journal_offset_rate": out_y[:n_done, 2:4],
            # frictionless: F_t is 0 at every sample, no force evaluation needed
            "tangential_force": forces.array[:, 3] if contact.params.friction > 0.0 else np.zeros(n_done),
            "compiled_mechanism": cm,
        },
    )


@njit(cache=True)
def _sampled_forces(cm, cp, omega, t, out_y, out_mode, out_vimp, ws):  # type: ignore[no-untyped-def]
    """``(F_x, F_y, F_n, F_t)`` at the output samples, from each sample's state, mode and impact velocity: the
    kernel's contact force (:func:`_force`), with the general kind's warm start ``ws`` followed sample to sample
    from the run's start. Without friction the rotation slip does not enter the force (no joint terms)."""
    n = t.size
    out_f = np.zeros((n, 4))
    frictionless = not cp.friction > 0.0
    for j in range(n):
        y = out_y[j]
        if frictionless:
            fx, fy, fn, ft = contact_force(y[0], y[1], y[2], y[3], cp, out_vimp[j], out_mode[j], 0.0)
        else:
            fx, fy, fn, ft = _force(t[j], y, cm, omega, cp, out_mode[j], out_vimp[j], ws)
        out_f[j, 0], out_f[j, 1], out_f[j, 2], out_f[j, 3] = fx, fy, fn, ft
    return out_f


class SampledForces:
    """The contact force at a run's output samples, ``(n, 4)`` ``F_x, F_y, F_n, F_t``, evaluated once on first
    access (:attr:`array`) from the samples' states, modes and impact velocities (:func:`_sampled_forces`)."""

    def __init__(self, cm, cp, omega, t, out_y, out_mode, out_vimp, ws0) -> None:  # type: ignore[no-untyped-def]
        self._inputs = (cm, cp, float(omega), t, out_y, out_mode, out_vimp, ws0)
        self._array: np.ndarray | None = None

    @property
    def array(self) -> np.ndarray:
        if self._array is None:
            cm, cp, omega, t, out_y, out_mode, out_vimp, ws0 = self._inputs
            self._array = _sampled_forces(
                cm, cp, omega, np.ascontiguousarray(t), np.ascontiguousarray(out_y), np.ascontiguousarray(out_mode),
                np.ascontiguousarray(out_vimp), ws0.copy(),
            )  # fmt: skip
        return self._array


def _force_xy(forces: SampledForces) -> np.ndarray:
    return forces.array[:, 0:2]


def _force_normal(forces: SampledForces) -> np.ndarray:
    return forces.array[:, 2]


def _assemble_result(
    scenario: Scenario,
    cm: CompiledMechanism,
    status: int,
    nfev: int,
    nacc: int,
    nrej: int,
    t: np.ndarray,
    out_y: np.ndarray,
    forces: SampledForces,
    out_mode: np.ndarray,
    stats: ContactStatistics,
    t_start: float,
    event_t: np.ndarray,
    event_kind: np.ndarray,
    extras: dict,
) -> SimulationResult:
    """Post-process samples: penetration, driving torque and slider guide force on first access (they cost more
    than the rest of the result and most callers read only the statistics; same code either way)."""
    th = scenario.omega * t
    x = out_y[:, 0:2]
    return SimulationResult(
        model="rigid",
        status=0 if status == 0 else -1,
        message=status_message(status, "IntegratorOptions"),
        nfev=int(nfev),
        nsteps=int(nacc),
        nrejected=int(nrej),
        t=t,
        crank_angle=th,
        contact_force=Deferred(_force_xy, (forces,)),
        normal_force=Deferred(_force_normal, (forces,)),
        penetration=Deferred(_penetration, (x, scenario.clearance)),
        in_contact=out_mode,
        journal_offset=x,
        driving_torque=(
            Deferred(_driving_torque, (scenario, th, forces))
            if cm.kind != KIND_GENERAL
            else Deferred(_general_torque, (scenario, cm, t, out_y, forces))
        ),
        slider_force=(
            Deferred(_slider_guide_force, (scenario, th, out_y, forces))
            if cm.kind == KIND_SLIDER_CRANK
            else None
        ),
        statistics=stats,
        steady_start=t_start,
        event_times=event_t,
        event_kinds=event_kind,
        extras=extras,
        mechanism=mechanism_type(scenario.mechanism),
        joint=scenario.joint.name if hasattr(scenario.joint, "name") else "A",
    )


def _penetration(x: np.ndarray, clearance: float) -> np.ndarray:
    """delta = |x| - e [m] at the samples."""
    return np.hypot(x[:, 0], x[:, 1]) - clearance


def _driving_torque(scenario: Scenario, th: np.ndarray, forces: SampledForces) -> np.ndarray:
    """Motor torque on the crank [N m] from the sampled contact forces at crank angles ``th``."""
    out_f = forces.array
    l2, r_p = scenario.mechanism.crank_length, scenario.joint.pin_radius
    p = l2 * np.stack([np.cos(th), np.sin(th)], -1)
    force, ft = out_f[:, 0:2], out_f[:, 3]
    return p[:, 0] * force[:, 1] - p[:, 1] * force[:, 0] + r_p * ft


@njit(cache=True)
def _general_sampled(cm, omega, t, out_y, out_f, pin_radius, ws):  # type: ignore[no-untyped-def]
    """The general kind at the output samples: the motor torque (as the kernel's ``W'`` / omega) and the total
    kinetic energy of the moving bodies, from the sampled state and contact force (``ws`` warm-started at
    ``t[0]``, followed sample to sample)."""
    n = t.size
    nq = 3 * cm.body_mass.size
    tau = np.full(n, math.nan)
    kinetic = np.full(n, math.nan)
    for k in range(n):
        y = out_y[k]
        ok, m11, m12, m22, hx, hy, gx, gy, slip, _ax, _ay, _p = general.joint_terms(
            cm, t[k], omega, y[0], y[1], y[2], y[3], ws
        )
        if not ok:
            continue
        fx, fy, ft = out_f[k, 0], out_f[k, 1], out_f[k, 3]
        rx = fx - hx + gx * pin_radius * ft
        ry = fy + gy * pin_radius * ft - hy
        det = m11 * m22 - m12 * m12
        xdd0, xdd1 = (m22 * rx - m12 * ry) / det, (m11 * ry - m12 * rx) / det
        drift = slip - gx * y[2] - gy * y[3]
        tau[k] = (general.joint_power(cm, omega, xdd0, xdd1, ws) - pin_radius * ft * drift) / omega
        energy = 0.0
        for b in range(cm.body_mass.size):
            vx, vy, w = ws[nq + 3 * b], ws[nq + 3 * b + 1], ws[nq + 3 * b + 2]
            energy += 0.5 * (cm.body_mass[b] * (vx * vx + vy * vy) + cm.body_inertia[b] * w * w)
        kinetic[k] = energy
    return tau, kinetic


def _general_samples(
    scenario: Scenario, cm: CompiledMechanism, t: np.ndarray, out_y: np.ndarray, out_f: np.ndarray
):  # type: ignore[no-untyped-def]
    omega = float(scenario.omega)
    if t.size == 0:
        return np.zeros(0), np.zeros(0)
    ws = general.new_workspace(cm, omega, float(t[0]))
    return _general_sampled(
        cm, omega, np.ascontiguousarray(t), np.ascontiguousarray(out_y), np.ascontiguousarray(out_f),
        float(scenario.joint.pin_radius), ws,
    )  # fmt: skip


def _general_torque(scenario: Scenario, cm: CompiledMechanism, t, out_y, forces) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Motor torque on the crank [N m] at the samples, general kind."""
    return _general_samples(scenario, cm, t, out_y, forces.array)[0]


def _slider_guide_force(
    scenario: Scenario, th: np.ndarray, out_y: np.ndarray, forces: SampledForces
) -> np.ndarray:
    """Normal force on the slider from its guide [N]: eq. (4.1) solved for the journal's acceleration at each
    sample, then the coupler's motion and joint forces (vectorized)."""
    mech, cw, omega = scenario.mechanism, scenario.counterweight, scenario.omega
    r_p = scenario.joint.pin_radius
    l2 = mech.crank_length
    p = l2 * np.stack([np.cos(th), np.sin(th)], -1)
    pv = omega * l2 * np.stack([-np.sin(th), np.cos(th)], -1)
    x, xd = out_y[:, 0:2], out_y[:, 2:4]
    force, ft = forces.array[:, 0:2], forces.array[:, 3]
    q, qd = p + x, pv + xd
    body = coupler_body(mech, cw)
    m11, m12, m22, hx, hy = coupler_terms(q[:, 1], qd[:, 1], *body.as_tuple())
    j = -1.0 / (mech.coupler_length * np.sqrt(1.0 - ((mech.offset - q[:, 1]) / mech.coupler_length) ** 2))
    det = m11 * m22 - m12 * m12
    rx, ry = force[:, 0] - hx, force[:, 1] + j * r_p * ft - hy
    qdd = np.stack([(m22 * rx - m12 * ry) / det, (m11 * ry - m12 * rx) / det], -1)
    motion = coupler_motion(mech, cw, PointMotion(q, qd, qdd))
    _, guide = slider_joint_forces(mech, cw, motion, force)
    return guide


def subsystem_energy(scenario: Scenario, result: SimulationResult) -> np.ndarray:
    """Kinetic energy of the bodies beyond the clearance joint plus the contact's elastic energy [J] (the general
    kind: the kinetic energy of every moving body).

    Clearance at A: the coupler + counterweights + slider (slider-crank) or rocker (four-bar), whose kinetic energy
    is ``1/2 q'^T M_A(q) q'`` at the journal centre ``q = p + x``. With an undamped contact law, its change equals
    the work done through the crank pin (``result.extras["work_by_crank"]``, also the motor's work; the crank's own
    kinetic energy is constant): the energy balance of eq. (4.1).
    """
    mech, cw, omega = scenario.mechanism, scenario.counterweight, scenario.omega
    cm = result.extras.get("compiled_mechanism")
    cp = result.extras["contact"].params
    potential = np.array([contact_potential(d, cp) for d in result.penetration])
    potential = np.where(result.in_contact, potential, 0.0)
    if cm is not None and cm.kind == KIND_GENERAL:
        out_y = np.concatenate([result.journal_offset, result.extras["journal_offset_rate"]], axis=1)
        out_f = np.concatenate(
            [result.contact_force, result.normal_force[:, None], result.extras["tangential_force"][:, None]],
            axis=1,
        )
        return _general_samples(scenario, cm, result.t, out_y, out_f)[1] + potential
    th = result.crank_angle
    l2 = mech.crank_length
    x = result.journal_offset
    qd = omega * l2 * np.stack([-np.sin(th), np.cos(th)], -1) + result.extras["journal_offset_rate"]
    if isinstance(mech, FourBar):
        closed = four_bar_closed(mech, scenario.counterweights)
        q = l2 * np.stack([np.cos(th), np.sin(th)], -1) + x
        m11, m12, m22, *_ = four_bar_terms(q[:, 0], q[:, 1], qd[:, 0], qd[:, 1], *closed[1:])
    else:
        qy = l2 * np.sin(th) + x[:, 1]
        m11, m12, m22, _, _ = coupler_terms(qy, qd[:, 1], *coupler_body(mech, cw).as_tuple())
    kinetic = 0.5 * (m11 * qd[:, 0] ** 2 + 2.0 * m12 * qd[:, 0] * qd[:, 1] + m22 * qd[:, 1] ** 2)
    return kinetic + potential
