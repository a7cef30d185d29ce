r"""Rigid-link mechanism with clearance at several revolute joints: the equations of motion.

Model
-----
The assumptions of :mod:`clearance_env.rigid` (planar rigid links, no gravity, the crank driven at constant
``omega``), with radial clearance ``e_i`` at each of the ``k`` revolute joints ``cm.clearance_joints`` and the other
joints ideal. The coordinates are the stacked journal offsets ``x = (x_1, ..., x_k)``, ``x_i = P_second - P_first``
at joint ``i`` (:mod:`clearance_env.mechanism.general`, "several clearance joints"); with ``M_x, h_x, g_i`` of
:func:`~clearance_env.mechanism.general.joint_terms_multi`::

    M_x x'' + h_x = sum_i E_i F_i + sum_i r_i F_t,i g_i ,          (2k equations)

``E_i`` placing joint ``i``'s contact force ``F_i`` (on its second body; each joint its own contact law of
:mod:`clearance_env.contact`, its own mode flag and impact velocity) in rows ``2i, 2i + 1``, ``r_i`` its pin radius
and ``F_t,i`` its friction force (slip ``r_i (phi_b - phi_a)'``). The 2k x 2k system is solved by the pivoted LU of
:mod:`clearance_env.mechanism._linalg` (no BLAS: the same numbers on every CPU).

State ``y = (x (2k), x' (2k), W)``: ``W' = omega tau`` the motor's power, ``tau`` the torque the motor applies:
``omega w^T M q''`` (``w = dq/dtheta``) minus the share of the joints' friction moments along ``w``,
``sum_i r_i F_t,i (slip_i - g_i . x')``. Power balance (tested): ``dT/dt = omega tau + sum_i (F_i . x_i' +
r_i F_t,i slip_i)``, the second term the power of the clearance joints' forces on the bodies.

Output: per joint the event-located statistics and transition log, and histories sampled on the integrator's
5th-order dense output at ``samples_per_revolution`` uniform times a revolution (each joint's offset, its rate,
``F_i``, ``F_n,i``, ``F_t,i``, mode and impact velocity; the motor's ``tau = W'/omega`` and ``W``), the
right-hand side evaluated at each sample on a work array of its own (the samples do not change the trajectory).

With one clearance joint the rigid simulator keeps its single-joint kernel (:func:`clearance_env.rigid._rhs_general`
and the closed forms): this module serves k > 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numba import njit

from . import rigid as _rigid
from .contact import ADHESIVE, contact_force, contact_switch, resolve_contact
from .mechanism._linalg import lu_factor, lu_solve
from .mechanism.compiled import KIND_GENERAL, compile_mechanism
from .mechanism.general import joint_power_multi, joint_terms_multi, new_workspace
from .params import ClearanceJoint, Scenario
from .rigid import IntegratorOptions
from .simulation.grid import run_grid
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

__all__ = [
    "MultiJointResult",
    "integrate_multi",
    "integrate_multi_sampled",
    "multi_scratch",
    "rhs_multi",
    "simulate_rigid_multi",
    "state_size",
]

_R = _rigid
# the Dormand-Prince 5(4) tableau of clearance_env.rigid as arrays: stage coefficients, nodes, error and dense rows
_TABLEAU = np.zeros((7, 7))
_TABLEAU[1, 0] = _R._A21
_TABLEAU[2, :2] = (_R._A31, _R._A32)
_TABLEAU[3, :3] = (_R._A41, _R._A42, _R._A43)
_TABLEAU[4, :4] = (_R._A51, _R._A52, _R._A53, _R._A54)
_TABLEAU[5, :5] = (_R._A61, _R._A62, _R._A63, _R._A64, _R._A65)
_TABLEAU[6, :6] = (_R._A71, 0.0, _R._A73, _R._A74, _R._A75, _R._A76)
_NODES = np.array([0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0])
_ERR = np.array([_R._E1, 0.0, _R._E3, _R._E4, _R._E5, _R._E6, _R._E7])
_DENSE = np.array([_R._D1, 0.0, _R._D3, _R._D4, _R._D5, _R._D6, _R._D7])


def state_size(k: int) -> int:
    """Length of the state ``(x (2k), x' (2k), W)``."""
    return 4 * k + 1


@njit(cache=True)
def multi_scratch(k: int) -> tuple[np.ndarray, ...]:
    """Scratch arrays of :func:`rhs_multi` for ``k`` joints: ``(mx, hx, g, slip, pc, piv)``, zero-initialized
    (compiled: the kernels allocate theirs with it too)."""
    return (
        np.zeros((2 * k, 2 * k)),
        np.zeros(2 * k),
        np.zeros((k, 2 * k)),
        np.zeros(k),
        np.zeros(2 * k + 1),
        np.zeros(2 * k, dtype=np.int64),
    )


@njit(cache=True)
def rhs_multi(t, y, cm, omega, cps, active, v_imp, ws, dy, scratch, forces):  # type: ignore[no-untyped-def]
    """The state's derivative ``dy`` at ``(t, y)`` in the current contact modes.

    ``cps``: a tuple of k ``ContactParams`` (one per clearance joint, in ``cm.clearance_joints`` order);
    ``active`` (k,) bool modes; ``v_imp`` (k,) impact velocities; ``ws`` the mechanism's work array; ``scratch``
    from :func:`multi_scratch`; ``forces`` (k, 4) receives each joint's ``(F_x, F_y, F_n, F_t)``. Returns False
    (``dy`` NaN) where the mechanism does not assemble at these offsets or ``M_x`` is singular (a rejected step).
    """
    mx, hx, g, slip, pc, piv = scratch
    k = cm.clearance_joints.size
    m = 2 * k
    xs = np.empty((k, 2))
    xds = np.empty((k, 2))
    for i in range(k):
        xs[i, 0], xs[i, 1] = y[2 * i], y[2 * i + 1]
        xds[i, 0], xds[i, 1] = y[m + 2 * i], y[m + 2 * i + 1]
    if not joint_terms_multi(cm, t, omega, xs, xds, ws, mx, hx, g, slip, pc):
        for i in range(dy.size):
            dy[i] = math.nan
        return False
    for c in range(m):
        dy[m + c] = -hx[c]
    drift = 0.0
    for i in range(k):
        cp = cps[i]
        fx, fy, fn, ft = contact_force(
            xs[i, 0], xs[i, 1], xds[i, 0], xds[i, 1], cp, v_imp[i], active[i], cp.pin_radius * slip[i]
        )
        forces[i, 0], forces[i, 1], forces[i, 2], forces[i, 3] = fx, fy, fn, ft
        dy[m + 2 * i] += fx
        dy[m + 2 * i + 1] += fy
        moment = cp.pin_radius * ft
        if moment != 0.0:
            s = slip[i]
            for c in range(m):
                dy[m + c] += moment * g[i, c]
                s -= g[i, c] * y[m + c]
            drift += moment * s
    if not lu_factor(mx, piv):
        for i in range(dy.size):
            dy[i] = math.nan
        return False
    lu_solve(mx, piv, dy[m : 2 * m])
    for c in range(m):
        dy[c] = y[m + c]
    dy[2 * m] = joint_power_multi(omega, pc, dy[m : 2 * m]) - drift
    return True


# ------------------------------------------------------------------------------------------------------------
# the integrator: the Dormand-Prince 5(4) pair of clearance_env.rigid, one switching function and one contact flag
# per joint, the earliest crossing among them located on the dense output


@njit(cache=True)
def _dense_n(theta, r1, r2, r3, r4, r5, out):  # type: ignore[no-untyped-def]
    t1 = 1.0 - theta
    for i in range(out.size):
        out[i] = r1[i] + theta * (r2[i] + t1 * (r3[i] + theta * (r4[i] + t1 * r5[i])))


@njit(cache=True)
def _psi_joint(y, i, m, cp, v_imp):  # type: ignore[no-untyped-def]
    """Switching function of joint ``i`` (> 0 in contact) at state ``y``; also its penetration rate."""
    x0, x1 = y[2 * i], y[2 * i + 1]
    d = math.sqrt(x0 * x0 + x1 * x1)
    if d == 0.0:
        return contact_switch(-cp.clearance, 0.0, cp, v_imp), 0.0
    ddot = (x0 * y[m + 2 * i] + x1 * y[m + 2 * i + 1]) / d
    return contact_switch(d - cp.clearance, ddot, cp, v_imp), ddot


@njit(cache=True)
def _switched(y, i, m, cp, active, v_imp):  # type: ignore[no-untyped-def]
    s = _psi_joint(y, i, m, cp, v_imp)[0]
    return (active and s <= 0.0) or ((not active) and s > 0.0)


@njit(cache=True)
def _normal_force_joint(y, i, m, cp, active, v_imp):  # type: ignore[no-untyped-def]
    return contact_force(y[2 * i], y[2 * i + 1], y[m + 2 * i], y[m + 2 * i + 1], cp, v_imp, active, 0.0)[2]


@njit(cache=True)
def _stages_multi(t, h, y, ks, ytmp, ynew, cm, omega, cps, active, v_imp, ws, scratch, forces):  # type: ignore[no-untyped-def]
    """The six new stages of a Dormand-Prince step (``ks`` (7, ny), row 0 the first stage), the tableau of
    :mod:`clearance_env.rigid`."""
    a = _TABLEAU
    c = _NODES
    for s in range(1, 7):
        for i in range(y.size):
            acc = 0.0
            for r in range(s):
                acc += a[s, r] * ks[r, i]
            (ynew if s == 6 else ytmp)[i] = y[i] + h * acc
        rhs_multi(
            t + c[s] * h, ynew if s == 6 else ytmp, cm, omega, cps, active, v_imp, ws, ks[s], scratch, forces
        )


@njit(cache=True)
def integrate_multi(
    cm, cps, omega, t0, t1, t_start, h0, max_step, max_steps, rtol, atol, y0, ws0, log_t, log_kind
):  # type: ignore[no-untyped-def]
    """One run with clearance at the k joints of ``cm.clearance_joints`` (contact laws ``cps``), statistics only:
    :func:`integrate_multi_sampled` without output samples.

    Returns ``(status, t, y, nfev, nacc, nrej, accs (k, n_acc))``; status 0 success, 1 step budget, 2 step too
    small, 3 no finite step, 4 a log full.
    """
    res = integrate_multi_sampled(
        cm,
        cps,
        omega,
        t0,
        t1,
        t_start,
        h0,
        max_step,
        max_steps,
        rtol,
        atol,
        y0,
        ws0,
        log_t,
        log_kind,
        np.zeros(0),
    )
    return res[0], res[1], res[2], res[3], res[4], res[5], res[6]


@njit(cache=True)
def integrate_multi_sampled(
    cm, cps, omega, t0, t1, t_start, h0, max_step, max_steps, rtol, atol, y0, ws0, log_t, log_kind, t_out
):  # type: ignore[no-untyped-def]
    """One run with clearance at the k joints of ``cm.clearance_joints`` (contact laws ``cps``), its state
    sampled at the increasing times ``t_out``.

    Error control as in :mod:`clearance_env.rigid` (``rtol``, ``atol`` per state component, the RMS norm over the
    4k offsets and rates); at the end and three interior points of every accepted step each joint's switching
    function is checked; in the first quarter where some joint switched, each switching joint's crossing is
    located (Illinois on the dense output) and the step cut at the earliest; that joint's mode flips (its impact
    velocity recorded) and the RK restarts. Per joint: an accumulator of :mod:`clearance_env.simulation.statistics`
    and a transition log (rows of ``log_t``, ``log_kind``).

    Output samples (as in :func:`clearance_env.rigid._integrate_resume`): at each ``t_out[j]`` inside an
    accepted step (its end included, before a mode switch there) the step's 5th-order dense output gives the
    state ``out_y[j]``; the right-hand side evaluated there (in the step's modes, on a work array of its own, so
    that sampling cannot change the trajectory's arithmetic) gives each joint's ``(F_x, F_y, F_n, F_t)``
    ``out_f[j]`` (k, 4) and the motor torque ``out_tau[j] = W'/omega``; ``out_mode[j]`` (k,) the modes,
    ``out_vimp[j]`` (k,) the impact velocities of the contact laws. NaN where the mechanism does not assemble.

    Returns ``(status, t, y, nfev, nacc, nrej, accs (k, n_acc), out_y, out_f, out_mode, out_vimp, out_tau,
    n_out_done)``; status 0 success, 1 step budget, 2 step too small, 3 no finite step, 4 a log full.
    """
    k = cm.clearance_joints.size
    m = 2 * k
    ny = y0.size
    ws = ws0.copy()
    ws_acc = ws0.copy()
    y = y0.copy()
    ks = np.zeros((7, ny))
    ytmp, ynew, yd = np.zeros(ny), np.zeros(ny), np.zeros(ny)
    r1, r2, r3, r4, r5 = np.zeros(ny), np.zeros(ny), np.zeros(ny), np.zeros(ny), np.zeros(ny)
    scratch = multi_scratch(k)
    forces = np.zeros((k, 4))
    n_out = t_out.size
    out_y = np.zeros((n_out, ny))
    out_f = np.zeros((n_out, k, 4))
    out_mode = np.zeros((n_out, k), dtype=np.bool_)
    out_vimp = np.zeros((n_out, k))
    out_tau = np.zeros(n_out)
    ws_out = ws0.copy()
    scratch_out = multi_scratch(k)
    forces_out = np.zeros((k, 4))
    dy_out = np.zeros(ny)
    j_out = 0
    base = new_accumulator()
    accs = np.zeros((k, base.size))
    for i in range(k):
        accs[i, :] = base
    fbuf = np.zeros((k, 5))
    active = np.zeros(k, dtype=np.bool_)
    v_imp = np.zeros(k)
    th_root = np.ones(k)
    for i in range(k):
        active[i] = _psi_joint(y, i, m, cps[i], 0.0)[0] > 0.0
    t = t0
    h = h0
    rhs_multi(t, y, cm, omega, cps, active, v_imp, ws, ks[0], scratch, forces)
    while j_out < n_out and t_out[j_out] <= t:
        _sample(
            j_out, t, y, cm, omega, cps, active, v_imp, ws_out, scratch_out, forces_out, dy_out,
            out_y, out_f, out_mode, out_vimp, out_tau,
        )  # fmt: skip
        j_out += 1
    for i in range(k):
        push_force_sample(fbuf[i], t, _normal_force_joint(y, i, m, cps[i], active[i], v_imp[i]))
    _copy_n(ws, ws_acc)
    nfev, nacc, nrej, status = 1, 0, 0, 0
    while t < t1 and status == 0:
        if nacc >= max_steps:
            status = 1
            break
        if h > max_step:
            h = max_step
        if t + h > t1:
            h = t1 - t
        if h < 1e-14 * max(1.0, abs(t)):
            status = 2
            break
        _stages_multi(t, h, y, ks, ytmp, ynew, cm, omega, cps, active, v_imp, ws, scratch, forces)
        nfev += 6
        err = 0.0
        for i in range(2 * m):
            sc = atol[i] + rtol[i] * max(abs(y[i]), abs(ynew[i]))
            ei = 0.0
            for s in range(7):
                ei += _ERR[s] * ks[s, i]
            ei = h * ei / sc
            err += ei * ei
        err = math.sqrt(err / (2 * m))
        if not math.isfinite(err) or err > 1.0:
            if not math.isfinite(err):
                if h < 1e-12 * max(1.0, abs(t)):
                    status = 3
                    break
                h *= 0.1
            else:
                h *= max(0.2, 0.9 * err**-0.2)
            nrej += 1
            _copy_n(ws_acc, ws)  # the next attempt warm-starts from the accepted state, not from a wild stage
            continue
        for i in range(ny):
            r1[i] = y[i]
            r2[i] = ynew[i] - y[i]
            r3[i] = h * ks[0, i] - r2[i]
            r4[i] = r2[i] - h * ks[6, i] - r3[i]
            d = 0.0
            for s in range(7):
                d += _DENSE[s] * ks[s, i]
            r5[i] = h * d
        # the first quarter in which some joint switches, then each switching joint's crossing in it
        th_lo = 0.0
        th_hi = 1.0
        switched = False
        for q in range(1, 5):
            th_q = 0.25 * q
            _dense_n(th_q, r1, r2, r3, r4, r5, yd)
            for i in range(k):
                if _switched(yd, i, m, cps[i], active[i], v_imp[i]):
                    switched = True
            if switched:
                th_hi = th_q
                break
            th_lo = th_q
        first = -1
        th_end = 1.0
        if switched:
            for i in range(k):
                th_root[i] = 2.0
                _dense_n(th_hi, r1, r2, r3, r4, r5, yd)
                if not _switched(yd, i, m, cps[i], active[i], v_imp[i]):
                    continue
                a_lo, a_hi = th_lo, th_hi
                _dense_n(a_lo, r1, r2, r3, r4, r5, yd)
                g_lo = _psi_joint(yd, i, m, cps[i], v_imp[i])[0]
                _dense_n(a_hi, r1, r2, r3, r4, r5, yd)
                g_hi = _psi_joint(yd, i, m, cps[i], v_imp[i])[0]
                br = event_bracket(a_lo, g_lo, a_hi, g_hi)
                while event_bracket_open(br, EVENT_XTOL):
                    th_m = event_bracket_point(br)
                    _dense_n(th_m, r1, r2, r3, r4, r5, yd)
                    g_m = _psi_joint(yd, i, m, cps[i], v_imp[i])[0]
                    new_side = (active[i] and g_m <= 0.0) or ((not active[i]) and g_m > 0.0)
                    br = event_bracket_update(br, th_m, g_m, new_side)
                a_hi = br.hi
                th_root[i] = a_hi
                if first < 0 or a_hi < th_end:
                    first = i
                    th_end = a_hi
        t_end = t + th_end * h
        for i in range(k):  # force extremes of every joint on [t, t_end] (old modes)
            f_lo = np.inf
            f_hi = -np.inf
            for q in range(1, 5):
                th_q = 0.25 * q * th_end
                _dense_n(th_q, r1, r2, r3, r4, r5, yd)
                fq = _normal_force_joint(yd, i, m, cps[i], active[i], v_imp[i])
                lo_q, hi_q = push_force_sample(fbuf[i], t + th_q * h, fq)
                f_lo = min(f_lo, lo_q)
                f_hi = max(f_hi, hi_q)
            if not ADHESIVE[cps[i].law]:
                f_lo = max(f_lo, 0.0)
            record_interval(accs[i], t, t_end, t_start, active[i], f_lo, f_hi)
        while j_out < n_out and t_out[j_out] <= t_end:  # output samples on [t, t_end] (old modes)
            _dense_n((t_out[j_out] - t) / h, r1, r2, r3, r4, r5, yd)
            _sample(
                j_out, t_out[j_out], yd, cm, omega, cps, active, v_imp, ws_out, scratch_out, forces_out,
                dy_out, out_y, out_f, out_mode, out_vimp, out_tau,
            )  # fmt: skip
            j_out += 1
        nacc += 1
        if first >= 0:
            _dense_n(th_end, r1, r2, r3, r4, r5, y)
            t = t_end
            active[first] = not active[first]
            if active[first]:
                v_imp[first] = _psi_joint(y, first, m, cps[first], 0.0)[1]
            kind = IMPACT if active[first] else LOSS
            if not record_transition(accs[first], log_t[first], log_kind[first], t, t_start, kind):
                status = 4
                break
            rhs_multi(t, y, cm, omega, cps, active, v_imp, ws, ks[0], scratch, forces)
            nfev += 1
            for i in range(k):  # a switch at one joint kinks every joint's force: restart every sampler
                reset_force_samples(fbuf[i])
                push_force_sample(fbuf[i], t, _normal_force_joint(y, i, m, cps[i], active[i], v_imp[i]))
            h = max(h * th_end, 1e-3 * h)
        else:
            for i in range(ny):
                y[i] = ynew[i]
                ks[0, i] = ks[6, i]
            t = t + h
            fac = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err**-0.2))
            h *= fac
        _copy_n(ws, ws_acc)
    return status, t, y, nfev, nacc, nrej, accs, out_y, out_f, out_mode, out_vimp, out_tau, j_out


@njit(cache=True)
def _sample(
    j, t, y, cm, omega, cps, active, v_imp, ws, scratch, forces, dy, out_y, out_f, out_mode, out_vimp, out_tau
):  # type: ignore[no-untyped-def]
    """Output sample ``j`` at ``(t, y)``: the state, each joint's force, mode and impact velocity, the torque."""
    k = cm.clearance_joints.size
    ok = rhs_multi(t, y, cm, omega, cps, active, v_imp, ws, dy, scratch, forces)
    for c in range(y.size):
        out_y[j, c] = y[c]
    for i in range(k):
        for c in range(4):
            out_f[j, i, c] = forces[i, c] if ok else math.nan
        out_mode[j, i] = active[i]
        out_vimp[j, i] = v_imp[i]
    out_tau[j] = dy[4 * k] / omega if ok else math.nan


@njit(cache=True)
def _copy_n(src, dst):  # type: ignore[no-untyped-def]
    for i in range(src.size):
        dst[i] = src[i]


# ------------------------------------------------------------------------------------------------------------
# the Python entry point


@dataclass(frozen=True)
class MultiJointResult:
    """Statistics and sampled histories of a run with clearance at several joints."""

    joints: dict[str, ContactStatistics]
    """Each clearance joint's statistics over the steady window (its name -> statistics)."""
    status: int
    """0 success; else the integrator's failure code (``message``)."""
    message: str
    nfev: int
    n_accepted: int
    n_rejected: int
    t: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    """Output times [s] (``samples_per_revolution`` a revolution from 0; up to the failure of a failed run)."""
    joint_forces: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    """Each joint's contact force ``(F_x, F_y, F_n, F_t)`` (n, 4) [N] on its second body at ``t``."""
    journal_offsets: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    """Each joint's offset ``x = P_second - P_first`` (n, 2) [m] at ``t``."""
    journal_offset_rates: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    """Each joint's offset rate ``x'`` (n, 2) [m/s] at ``t``."""
    in_contact: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    """Each joint's contact mode (n,) at ``t`` (the integrator's flag, the mode the force was evaluated in)."""
    impact_velocities: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    """Each joint's impact velocity (n,) [m/s] at ``t``: the ``v_impact`` of its contact law (the penetration
    rate at the last impact), with which ``F_n`` is recomputed from the offsets
    (:func:`~clearance_env.contact.contact_force`). Not sampled when one joint runs on the single-joint
    simulator (empty then)."""
    driving_torque: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    """The motor's torque ``tau`` [N m] at ``t`` (module docstring: ``W' = omega tau``)."""
    work_by_crank: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    """The motor's work ``W`` [J] at ``t``."""
    events: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict, repr=False)
    """Each joint's logged transitions ``(times [s], kinds)`` (kinds ``IMPACT``/``LOSS`` of
    :mod:`clearance_env.simulation.statistics`), as ``SimulationResult.event_times``/``event_kinds``."""

    @property
    def worst_joint(self) -> str:
        """The joint with the most losses per revolution (ties: the smaller contact margin)."""
        return max(
            self.joints, key=lambda j: (self.joints[j].loss_events_per_rev, -self.joints[j].contact_margin)
        )

    @property
    def statistics(self) -> ContactStatistics:
        """The top-level statistics: the worst joint's."""
        return self.joints[self.worst_joint]


def simulate_rigid_multi(
    scenario: Scenario,
    joints: tuple[ClearanceJoint, ...],
    *,
    revolutions: float = 4.0,
    transient_revolutions: float = 1.0,
    samples_per_revolution: int = 3600,
    options: IntegratorOptions | None = None,
) -> MultiJointResult:
    """Simulate the rigid mechanism of ``scenario`` (mechanism, counterweights, ``omega``) with clearance at every
    joint of ``joints`` (each its own clearance, contact law, pin radius; named by ``ClearanceJoint.name``) from
    the centred start. ``scenario.joint`` and ``scenario.extra_joints`` are not used (a scenario whose
    ``clearance_joints`` are ``joints`` runs the same through :func:`clearance_env.rigid.simulate_rigid`). Each
    joint's error scales and default damping are those the single-joint simulator gives it
    (:func:`clearance_env.rigid._setup`: its nominal reaction, its cycle-mean M0).

    The histories are sampled at ``samples_per_revolution`` uniform times a revolution on the integrator's
    dense output (:func:`integrate_multi_sampled`); the statistics do not depend on them.
    """
    options = options or IntegratorOptions()
    if not joints or not all(isinstance(j, ClearanceJoint) for j in joints):
        raise ValueError(f"joints = {joints!r} must be a non-empty tuple of ClearanceJoint")
    if len(joints) == 1:  # one joint: the single-joint simulator itself (its closed forms, its numbers)
        name = joints[0].name
        res = _R.simulate_rigid(
            replace(scenario, joint=joints[0], extra_joints=()),
            revolutions=revolutions,
            transient_revolutions=transient_revolutions,
            samples_per_revolution=samples_per_revolution,
            options=options,
        )
        rate = np.asarray(res.extras["journal_offset_rate"])
        mode = np.asarray(res.in_contact)
        ev_t, ev_k = np.asarray(res.event_times), np.asarray(res.event_kinds)
        return MultiJointResult(
            {name: res.statistics},
            int(res.status),
            res.message,
            int(res.nfev),
            int(res.nsteps),
            int(res.nrejected),
            t=np.asarray(res.t),
            joint_forces={
                name: np.column_stack(
                    (res.contact_force, res.normal_force, np.asarray(res.extras["tangential_force"]))
                )
            },
            journal_offsets={name: np.asarray(res.journal_offset)},
            journal_offset_rates={name: rate},
            in_contact={name: mode},
            driving_torque=np.asarray(res.driving_torque),
            work_by_crank=np.asarray(res.extras["work_by_crank"]),
            events={name: (ev_t, ev_k)},
        )
    return _simulate_multi(
        scenario, joints, revolutions, transient_revolutions, samples_per_revolution, options
    )


def _simulate_multi(scenario, joints, revolutions, transient_revolutions, samples_per_revolution, options):  # type: ignore[no-untyped-def]
    """:func:`simulate_rigid_multi` on the multi-joint kernel for any k >= 1 (k = 1: a cross-check of the
    single-joint kernel)."""
    names = tuple(j.name for j in joints)
    grid = run_grid(
        scenario.omega,
        revolutions,
        transient_revolutions,
        samples_per_revolution,
        options.event_capacity(revolutions),
    )
    cm = compile_mechanism(scenario.mechanism, scenario.counterweights, names)
    cm = cm._replace(kind=KIND_GENERAL, closed=np.zeros(0))  # (k = 1 may have compiled to a closed form)
    k = len(joints)
    m = 2 * k
    rtol, atol = np.zeros(2 * m), np.zeros(2 * m)
    cps, refs, w_max = [], [], float(scenario.omega)
    for i, joint in enumerate(joints):
        sc = replace(scenario, joint=joint, extra_joints=())
        reference_force, m0 = _R._nominal_scales(sc)
        contact = resolve_contact(joint.contact, joint.clearance, m0, joint.pin_radius)
        r, a, w_c = _R._tolerances(sc, contact, m0, float(options.rtol), reference_force, options.error_scale)
        rtol[2 * i : 2 * i + 2], atol[2 * i : 2 * i + 2] = r[:2], a[:2]
        rtol[m + 2 * i : m + 2 * i + 2], atol[m + 2 * i : m + 2 * i + 2] = r[2:], a[2:]
        cps.append(contact.params)
        refs.append(reference_force)
        w_max = max(w_max, w_c)
    omega = float(scenario.omega)
    ws = new_workspace(cm, omega, 0.0)
    log_t = np.zeros((k, grid.log_t.size))
    log_kind = np.zeros((k, grid.log_t.size), dtype=np.int64)
    (status, t, _y, nfev, nacc, nrej, accs, out_y, out_f, out_mode, out_vimp, out_tau, n_done) = (
        integrate_multi_sampled(
            cm,
            tuple(cps),
            omega,
            0.0,
            grid.t_end,
            grid.t_start,
            0.01 / w_max,
            options.max_step_fraction * grid.period,
            options.step_budget(revolutions, w_max, omega),
            rtol,
            atol,
            np.zeros(state_size(k)),
            ws,
            log_t,
            log_kind,
            grid.t_out,
        )
    )
    stats = {
        name: ContactStatistics.from_log(
            accs[i], log_t[i], log_kind[i], omega, grid.t_start, min(float(t), grid.t_end), refs[i]
        )
        for i, name in enumerate(names)
    }
    code = -1 if status else 0
    message = "" if status == 0 else status_message(int(status), "IntegratorOptions")
    n_done = int(n_done)
    events = {}
    for i, name in enumerate(names):
        n_log = int(accs[i, N_LOG])
        events[name] = (log_t[i, :n_log].copy(), log_kind[i, :n_log].copy())
    return MultiJointResult(
        stats,
        code,
        message,
        int(nfev),
        int(nacc),
        int(nrej),
        t=grid.t_out[:n_done].copy(),
        joint_forces={name: out_f[:n_done, i].copy() for i, name in enumerate(names)},
        journal_offsets={name: out_y[:n_done, 2 * i : 2 * i + 2].copy() for i, name in enumerate(names)},
        journal_offset_rates={
            name: out_y[:n_done, m + 2 * i : m + 2 * i + 2].copy() for i, name in enumerate(names)
        },
        in_contact={name: out_mode[:n_done, i].copy() for i, name in enumerate(names)},
        impact_velocities={name: out_vimp[:n_done, i].copy() for i, name in enumerate(names)},
        driving_torque=out_tau[:n_done].copy(),
        work_by_crank=out_y[:n_done, 2 * m].copy(),
        events=events,
    )
