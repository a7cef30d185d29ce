r"""Kinematics, inverse dynamics and clearance-joint terms of any compiled linkage (kind 0), in numba.

Coordinates and constraints
---------------------------
Each moving body ``i`` has the absolute coordinates ``q_i = (x_Gi, y_Gi, phi_i)``: its centre of mass (counterweights
lumped, :mod:`clearance_env.mechanism.compiled`) in the fixed frame and the angle of its frame. (The descriptions
and the reported poses use the frame origin; ``r_origin = r_G - A(phi) c``.) With ``A(phi)`` the rotation and
``s = A(phi) (u - c)`` a body point ``u`` relative to the centre of mass, the ``3 n`` constraints are

* revolute ``j`` = (first a, second b): ``P_b - P_a = 0`` (2 rows), ``P = r_G + s``; at the clearance joint
  ``P_b - P_a - x = 0`` with the offset ``x`` a given coordinate (the journal centre on the second body minus the pin
  centre on the first);
* slider ``j`` (guide a, body b, direction ``d`` in the guide frame): ``n . (P_b - P_a) = 0``,
  ``n = A(phi_a) R d`` (``R`` the +90 deg rotation), and ``phi_b - phi_a = 0``;
* the driver: ``phi_crank - theta = 0``, ``theta = omega t``.

Positions: Newton on ``Phi(q, theta, x) = 0`` warm-started from a second-order prediction (the previous state's
``q, q', q''``), at least one step, converged when the residual is below ``RESIDUAL_TOL`` times the largest
coordinate (position rows) or angle (angle rows; round-off); a singular Jacobian, a non-finite value or
``MAX_NEWTON_ITERATIONS`` without convergence report failure (never a silent wrong answer). Velocities
``Phi_q q' = nu`` (``nu`` = ``omega`` in the driver row, ``x'`` in the clearance rows), accelerations
``Phi_q q'' = gamma(q, q') + E x''`` with ``E`` selecting the clearance rows.

Dynamics: ``M q'' + Phi_q^T lambda = Q`` with ``M = diag(m, m, I_G)`` (no gravity, no friction in the ideal joints).
The reaction of a revolute (the force ON THE SECOND body FROM THE FIRST) is ``-lambda_j``; of a slider, the force
``-lambda_n n`` on the body at its point and the moment ``-lambda_r``; the driving torque is ``-lambda_driver``.

Clearance joint (``joint_terms``): with ``B = dq/dx = Phi_q^-1 E`` and ``w = dq/dtheta = Phi_q^-1 e_driver``
(other joints ideal, driver prescribed), ``q' = omega w + B x'`` and the projection of the equations of motion on
``delta q = B delta x`` (the ideal reactions do no work on it) gives

    M_x x'' + h_x = F_c + r_p F_t g,     M_x = B^T M B,   h_x = B^T M q''_0,   g = B_(phi_b) - B_(phi_a)

with ``q''_0 = Phi_q^-1 gamma`` the acceleration at ``x'' = 0`` and ``F_c`` the contact force on the second body
(its virtual work is ``F_c . delta x``). At ``x = x' = 0`` the nominal reaction is ``h_x``. The driving torque in the
clearance state is ``tau = w^T M q'' = c0 + c . x''`` (``c0 = w^T M q''_0``, ``c = B^T M w``), known only once
``x''`` is: :func:`joint_terms` stores ``c0, c`` in the work array and :func:`joint_power` returns ``omega tau``.

Every function serves float64 and complex128 (complex-step derivatives run through the same code inside numba).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..nominal import coupler_terms
from ._linalg import lu_factor, lu_solve, lu_solve_transposed
from .compiled import JOINT_REVOLUTE, KIND_FOUR_BAR, KIND_SLIDER_CRANK, CompiledMechanism
from .four_bar import four_bar_terms

__all__ = [
    "MAX_NEWTON_ITERATIONS",
    "MAX_PREDICTION_GAP",
    "MAX_TRACKING_STEP",
    "RESIDUAL_TOL",
    "joint_power",
    "joint_power_multi",
    "joint_terms",
    "joint_terms_multi",
    "new_workspace",
    "nominal_sweep",
    "workspace_size",
]

RESIDUAL_TOL = 1e-14
"""Newton stops when the constraint residual is below this fraction of the largest coordinate (position rows) or
angle (angle rows): about 50 ulp, round-off."""
MAX_NEWTON_ITERATIONS = 30
"""Iteration cap: more means no assembly near the prediction (reported as a failure)."""
MAX_PREDICTION_GAP = 0.3
""":func:`joint_terms` refuses an assembly farther than this from its prediction (angles [rad]; positions as a
fraction of the length scale): Newton may have jumped to another assembly branch (e.g. at a wild trial offset).
The prediction is the warm start's second-order extrapolation, or, when the crank has turned by more than
``MAX_TRACKING_STEP`` since the warm start, the branch followed there at offset 0."""
MAX_TRACKING_STEP = math.radians(2.0)
"""Largest crank-angle step of the continuation that follows the assembly branch [rad]."""

_coupler_terms = njit(cache=True)(coupler_terms)
_four_bar_terms = njit(cache=True)(four_bar_terms)


@njit(cache=True)
def _length_scale(cm):  # type: ignore[no-untyped-def]
    big = 0.0
    p = cm.joint_points
    for j in range(p.shape[0]):
        for k in range(2):
            for i in range(2):
                v = abs(p[j, k, i])
                if v > big:
                    big = v
    return big if big > 0.0 else 1.0


@njit(cache=True)
def _rotations(q, cs):  # type: ignore[no-untyped-def]
    """``cs[b] = (cos phi_b, sin phi_b)`` of every moving body."""
    for b in range(cs.shape[0]):
        cs[b, 0] = np.cos(q[3 * b + 2])
        cs[b, 1] = np.sin(q[3 * b + 2])


@njit(cache=True)
def _body_state(cm, q, cs, b, j, k):  # type: ignore[no-untyped-def]
    """(r_x, r_y, cos, sin, s_x, s_y) of body ``b`` (-1: ground) and its point of joint ``j`` (side ``k``)."""
    zero = q[0] * 0.0
    ux = cm.joint_points[j, k, 0]
    uy = cm.joint_points[j, k, 1]
    if b < 0:
        return zero, zero, zero + 1.0, zero, zero + ux, zero + uy
    ux -= cm.body_com[b, 0]
    uy -= cm.body_com[b, 1]
    c = cs[b, 0]
    s = cs[b, 1]
    return q[3 * b], q[3 * b + 1], c, s, c * ux - s * uy, s * ux + c * uy


@njit(cache=True)
def _rate(qd, b):  # type: ignore[no-untyped-def]
    zero = qd[0] * 0.0
    if b < 0:
        return zero, zero, zero
    return qd[3 * b], qd[3 * b + 1], qd[3 * b + 2]


@njit(cache=True)
def _constraints(cm, q, theta, x0, x1, res, jac, cs):  # type: ignore[no-untyped-def]
    """Residual ``Phi(q, theta, x)`` into ``res`` and its Jacobian ``Phi_q`` into ``jac`` (``cs``: scratch of
    :func:`_rotations`, left valid for ``q``)."""
    nj = cm.joint_type.size
    _rotations(q, cs)
    for i in range(jac.shape[0]):
        for k in range(jac.shape[1]):
            jac[i, k] = 0.0
    for j in range(nj):
        a = cm.joint_bodies[j, 0]
        b = cm.joint_bodies[j, 1]
        rax, ray, ca, sa, sax, say = _body_state(cm, q, cs, a, j, 0)
        rbx, rby, _cb, _sb, sbx, sby = _body_state(cm, q, cs, b, j, 1)
        pax, pay = rax + sax, ray + say
        pbx, pby = rbx + sbx, rby + sby
        r0, r1 = 2 * j, 2 * j + 1
        if cm.joint_type[j] == JOINT_REVOLUTE:
            res[r0] = pbx - pax
            res[r1] = pby - pay
            if j == cm.clearance_joint:
                res[r0] -= x0
                res[r1] -= x1
            if b >= 0:
                jac[r0, 3 * b] = 1.0
                jac[r1, 3 * b + 1] = 1.0
                jac[r0, 3 * b + 2] = -sby
                jac[r1, 3 * b + 2] = sbx
            if a >= 0:
                jac[r0, 3 * a] = -1.0
                jac[r1, 3 * a + 1] = -1.0
                jac[r0, 3 * a + 2] = say
                jac[r1, 3 * a + 2] = -sax
        else:
            dx, dy = cm.joint_axis[j, 0], cm.joint_axis[j, 1]
            nx = -ca * dy - sa * dx
            ny = -sa * dy + ca * dx
            res[r0] = nx * (pbx - pax) + ny * (pby - pay)
            zero = q[0] * 0.0
            res[r1] = (q[3 * b + 2] if b >= 0 else zero) - (q[3 * a + 2] if a >= 0 else zero)
            if b >= 0:
                jac[r0, 3 * b] = nx
                jac[r0, 3 * b + 1] = ny
                jac[r0, 3 * b + 2] = -nx * sby + ny * sbx
                jac[r1, 3 * b + 2] = 1.0
            if a >= 0:
                jac[r0, 3 * a] = -nx
                jac[r0, 3 * a + 1] = -ny
                jac[r0, 3 * a + 2] = -ny * (pbx - rax) + nx * (pby - ray)
                jac[r1, 3 * a + 2] = -1.0
    d = cm.driver_body
    res[2 * nj] = q[3 * d + 2] - theta
    jac[2 * nj, 3 * d + 2] = 1.0


@njit(cache=True)
def _gamma(cm, q, qd, out, cs):  # type: ignore[no-untyped-def]
    """Right-hand side ``gamma`` of ``Phi_q q'' = gamma`` at ``x'' = 0`` (velocity-quadratic terms); ``cs`` must
    hold the rotations of ``q`` (as :func:`_constraints` leaves them)."""
    nj = cm.joint_type.size
    for j in range(nj):
        a = cm.joint_bodies[j, 0]
        b = cm.joint_bodies[j, 1]
        rax, ray, ca, sa, sax, say = _body_state(cm, q, cs, a, j, 0)
        rbx, rby, _cb, _sb, sbx, sby = _body_state(cm, q, cs, b, j, 1)
        vax, vay, wa = _rate(qd, a)
        vbx, vby, wb = _rate(qd, b)
        wa2, wb2 = wa * wa, wb * wb
        r0, r1 = 2 * j, 2 * j + 1
        if cm.joint_type[j] == JOINT_REVOLUTE:
            out[r0] = sbx * wb2 - sax * wa2
            out[r1] = sby * wb2 - say * wa2
        else:
            dx, dy = cm.joint_axis[j, 0], cm.joint_axis[j, 1]
            nx = -ca * dy - sa * dx
            ny = -sa * dy + ca * dx
            ux = rbx + sbx - rax - sax
            uy = rby + sby - ray - say
            udx = vbx - sby * wb - vax + say * wa
            udy = vby + sbx * wb - vay - sax * wa
            c = -wa2 * (nx * ux + ny * uy) + 2.0 * wa * (-ny * udx + nx * udy)
            c += nx * (-sbx * wb2 + sax * wa2) + ny * (-sby * wb2 + say * wa2)
            out[r0] = -c
            out[r1] = 0.0
    out[2 * nj] = 0.0


_NO_JOINTS = np.zeros(0, dtype=np.int64)
_NO_OFFSETS = np.zeros((0, 2))


@njit(cache=True)
def _constraints_at(cm, q, theta, x0, x1, cjs, xs, res, jac, cs):  # type: ignore[no-untyped-def]
    """:func:`_constraints` with, in addition, the offsets ``xs[i]`` at the revolute joints ``cjs[i]`` (pass
    ``x0 = x1 = 0`` then, and ``cjs`` may include ``cm.clearance_joint``: ``r - 0.0`` is ``r`` exactly)."""
    _constraints(cm, q, theta, x0, x1, res, jac, cs)
    for i in range(cjs.size):
        res[2 * cjs[i]] -= xs[i, 0]
        res[2 * cjs[i] + 1] -= xs[i, 1]


@njit(cache=True)
def _newton(cm, theta, x0, x1, q, res, jac, piv, dq, cs):  # type: ignore[no-untyped-def]
    """Assemble at ``theta`` with offset ``x`` (at ``cm.clearance_joint``) from the guess ``q`` (overwritten); see
    :func:`_newton_at`."""
    return _newton_at(cm, theta, x0, x1, _NO_JOINTS, _NO_OFFSETS, q, res, jac, piv, dq, cs)


@njit(cache=True)
def _newton_at(cm, theta, x0, x1, cjs, xs, q, res, jac, piv, dq, cs):  # type: ignore[no-untyped-def]
    """Assemble at ``theta`` with offset ``x`` at ``cm.clearance_joint`` and ``xs[i]`` at the joints ``cjs[i]``
    from the guess ``q`` (overwritten). On success ``jac`` holds the
    LU factors of ``Phi_q`` at the solution. Returns the number of iterations, or -1 on failure.

    At least one Newton step is taken (so the imaginary part of a complex-step solve is converged too: the step
    multiplies its error by the real error), and the solution is accepted when the residual is at round-off:
    ``RESIDUAL_TOL`` times the largest coordinate (joint points and body positions) in the position rows, times the
    largest angle (at least 1 rad; the crank angle grows with time) in the angle rows (driver, slider rotation).
    """
    n = q.size
    nj = cm.joint_type.size
    length = _length_scale(cm)
    _constraints_at(cm, q, theta, x0, x1, cjs, xs, res, jac, cs)
    for it in range(MAX_NEWTON_ITERATIONS):
        if not lu_factor(jac, piv):
            return -1
        for i in range(n):
            dq[i] = -res[i]
        lu_solve(jac, piv, dq)
        for i in range(n):
            q[i] += dq[i]
            if not abs(dq[i]) < 1e300:
                return -1
        _constraints_at(cm, q, theta, x0, x1, cjs, xs, res, jac, cs)
        # round-off scales: the largest coordinate [m] and the largest angle [rad] (the crank angle grows with t)
        pos_scale = length
        ang_scale = 1.0
        for b in range(n // 3):
            pos_scale = max(pos_scale, abs(q[3 * b]), abs(q[3 * b + 1]))
            ang_scale = max(ang_scale, abs(q[3 * b + 2]))
        pos_tol = RESIDUAL_TOL * pos_scale
        ang_tol = RESIDUAL_TOL * ang_scale
        done = abs(res[n - 1]) <= ang_tol  # the driver row
        for j in range(nj):
            if not abs(res[2 * j]) <= pos_tol:
                done = False
            if not abs(res[2 * j + 1]) <= (pos_tol if cm.joint_type[j] == JOINT_REVOLUTE else ang_tol):
                done = False
        if done:
            if not lu_factor(jac, piv):
                return -1
            return it + 1
    return -1


@njit(cache=True)
def _mass_times(cm, v, out):  # type: ignore[no-untyped-def]
    nb = cm.body_mass.size
    for b in range(nb):
        out[3 * b] = cm.body_mass[b] * v[3 * b]
        out[3 * b + 1] = cm.body_mass[b] * v[3 * b + 1]
        out[3 * b + 2] = cm.body_inertia[b] * v[3 * b + 2]


@njit(cache=True)
def _dot(a, b):  # type: ignore[no-untyped-def]
    s = a[0] * 0.0
    for i in range(a.size):
        s += a[i] * b[i]
    return s


@njit(cache=True)
def _origin_to_com(cm, q_origin, q):  # type: ignore[no-untyped-def]
    """Centre-of-mass coordinates of frame-origin poses (x, y, angle) per body."""
    for b in range(cm.body_mass.size):
        c = np.cos(q_origin[3 * b + 2])
        s = np.sin(q_origin[3 * b + 2])
        cx, cy = cm.body_com[b, 0], cm.body_com[b, 1]
        q[3 * b] = q_origin[3 * b] + c * cx - s * cy
        q[3 * b + 1] = q_origin[3 * b + 1] + s * cx + c * cy
        q[3 * b + 2] = q_origin[3 * b + 2]


@njit(cache=True)
def _derivatives(cm, q, jac, piv, w, wp, cs):  # type: ignore[no-untyped-def]
    """``w = dq/dtheta`` and ``wp = d2q/dtheta2`` at offset 0 (``Phi_q w = e_driver``, ``Phi_q wp = gamma(q, w)``)."""
    for i in range(w.size):
        w[i] = 0.0
    w[w.size - 1] = 1.0
    lu_solve(jac, piv, w)
    _gamma(cm, q, w, wp, cs)
    lu_solve(jac, piv, wp)


@njit(cache=True)
def _track(cm, theta_from, theta_to, q, w, wp, res, jac, piv, dq, cs):  # type: ignore[no-untyped-def]
    """Continue the assembly ``q`` (offset 0; at ``theta_from`` with its ``w, wp`` there) to ``theta_to`` in steps
    of at most ``MAX_TRACKING_STEP`` with a second-order predictor; ``jac`` ends factored at the solution, ``w``
    and ``wp`` updated. Returns False if an assembly fails."""
    zero = q[0] * 0.0
    span = theta_to - theta_from
    nsteps = int(abs(span.real) / MAX_TRACKING_STEP) + 1
    dth = span / nsteps
    th = theta_from
    for _ in range(nsteps):
        th = th + dth
        for i in range(q.size):
            q[i] += (w[i] + 0.5 * dth * wp[i]) * dth
        if _newton(cm, th, zero, zero, q, res, jac, piv, dq, cs) < 0:
            return False
        _derivatives(cm, q, jac, piv, w, wp, cs)
    return True


@njit(cache=True)
def _assemble_from_guess(cm, theta, q, w, wp, res, jac, piv, dq, cs):  # type: ignore[no-untyped-def]
    """Assembly at ``theta`` on the branch of ``cm.q_guess`` (solved at 0, then continued), offset 0."""
    zero = theta * 0.0  # the dtype of theta (float or complex); ``q`` holds no values yet (np.empty)
    _origin_to_com(cm, cm.q_guess, q)
    if _newton(cm, zero, zero, zero, q, res, jac, piv, dq, cs) < 0:
        return False
    _derivatives(cm, q, jac, piv, w, wp, cs)
    return _track(cm, zero, theta, q, w, wp, res, jac, piv, dq, cs)


@njit(cache=True)
def nominal_sweep(cm, omega, theta, q_out, qd_out, qdd_out, lam_out, mx_out, want_inertia):  # type: ignore[no-untyped-def]
    """Nominal state (offset 0) at the crank angles ``theta`` (visited in order, continuation between them).

    Fills ``q_out, qd_out, qdd_out`` (n_angles, 3 nb; centre-of-mass coordinates), ``lam_out`` (n_angles, 3 nb;
    multipliers) and, if ``want_inertia``, ``mx_out`` (n_angles, 3: ``M11, M12, M22`` of the generalized inertia at
    the clearance joint).
    ``theta`` float64 or complex128 (the outputs' dtype). Returns -1, or the index of the first angle that does not
    assemble.
    """
    n = 3 * cm.body_mass.size
    dt = theta.dtype
    q = np.empty(n, dtype=dt)
    w = np.empty(n, dtype=dt)
    wp = np.empty(n, dtype=dt)
    res = np.empty(n, dtype=dt)
    jac = np.empty((n, n), dtype=dt)
    dq = np.empty(n, dtype=dt)
    piv = np.zeros(n, dtype=np.int64)
    cs = np.empty((n // 3, 2), dtype=dt)
    mv = np.empty(n, dtype=dt)
    b0 = np.empty(n, dtype=dt)
    b1 = np.empty(n, dtype=dt)
    cj = cm.clearance_joint
    if theta.size == 0:
        return -1
    if not _assemble_from_guess(cm, theta[0], q, w, wp, res, jac, piv, dq, cs):
        return 0
    w2 = omega * omega
    for k in range(theta.size):
        if k > 0 and not _track(cm, theta[k - 1], theta[k], q, w, wp, res, jac, piv, dq, cs):
            return k
        for i in range(n):
            mv[i] = -w2 * wp[i]
        _mass_times(cm, mv, mv)
        lu_solve_transposed(jac, piv, mv)
        for i in range(n):
            q_out[k, i] = q[i]
            qd_out[k, i] = omega * w[i]
            qdd_out[k, i] = w2 * wp[i]
            lam_out[k, i] = mv[i]
        if not want_inertia:
            continue
        for i in range(n):
            b0[i] = 0.0
            b1[i] = 0.0
        b0[2 * cj] = 1.0
        b1[2 * cj + 1] = 1.0
        lu_solve(jac, piv, b0)
        lu_solve(jac, piv, b1)
        _mass_times(cm, b0, mv)
        mx_out[k, 0] = _dot(b0, mv)
        mx_out[k, 1] = _dot(b1, mv)
        _mass_times(cm, b1, mv)
        mx_out[k, 2] = _dot(b1, mv)
    return -1


# ------------------------------------------------------------------------------------------------------------
# the clearance-joint kernel; work array: [q (n) | q' (n) | q'' (n) | t, valid | c0, c1, c2]


def workspace_size(cm: CompiledMechanism) -> int:
    """Length of the float64 work array of :func:`joint_terms` for ``cm``."""
    return 3 * 3 * int(cm.body_mass.size) + 5


@njit(cache=True)
def _init_workspace(cm, omega, t0, ws):  # type: ignore[no-untyped-def]
    n = 3 * cm.body_mass.size
    q = np.empty(n)
    w = np.empty(n)
    wp = np.empty(n)
    res = np.empty(n)
    jac = np.empty((n, n))
    dq = np.empty(n)
    piv = np.zeros(n, dtype=np.int64)
    cs = np.empty((n // 3, 2))
    if not _assemble_from_guess(cm, omega * t0, q, w, wp, res, jac, piv, dq, cs):
        return False
    for i in range(n):
        ws[i] = q[i]
        ws[n + i] = omega * w[i]
        ws[2 * n + i] = omega * omega * wp[i]
    ws[3 * n] = t0
    ws[3 * n + 1] = 1.0
    return True


def new_workspace(cm: CompiledMechanism, omega: float, t0: float = 0.0) -> np.ndarray:
    """The work array of :func:`joint_terms`, warm-started on ``cm``'s assembly branch at time ``t0`` (offset 0).

    Raises ``ValueError`` if the mechanism cannot be assembled (followed from crank angle 0) at ``omega t0``.
    """
    ws = np.zeros(workspace_size(cm))
    if cm.kind == KIND_SLIDER_CRANK:
        return ws
    if not _init_workspace(cm, float(omega), float(t0), ws):
        raise ValueError(
            f"the mechanism cannot be assembled between crank angle 0 and {math.degrees(omega * t0):.6g} deg"
        )
    return ws


@njit(cache=True)
def _assemble_offset(cm, t, omega, x0, x1, cjs, xs, ws, q, pred, res, jac, piv, dq, cs, s0, s1):  # type: ignore[no-untyped-def]
    """Assemble at time ``t`` with the offsets (``x`` at ``cm.clearance_joint``, ``xs[i]`` at ``cjs[i]``) from
    the warm start ``ws``; ``jac`` ends factored at the solution ``q``. ``pred``, ``s0``, ``s1`` (n) are
    scratch, ``s0`` and ``s1`` left at zero. False if the Newton fails, or lands farther than
    ``MAX_PREDICTION_GAP`` from its prediction, or the warm start is not valid."""
    n = q.size
    zero = (t + x0 + x1) * 0.0
    if ws[3 * n + 1] != 1.0:
        return False
    tau = t - ws[3 * n]
    if abs((omega * tau).real) > MAX_TRACKING_STEP:
        # far from the warm start (a new run, a jump in time): follow the branch there at offset 0 first
        for i in range(n):
            q[i] = ws[i]
        th_ws = zero + omega * ws[3 * n]
        if _newton(cm, th_ws, zero, zero, q, res, jac, piv, dq, cs) < 0:
            return False
        _derivatives(cm, q, jac, piv, s0, s1, cs)
        if not _track(cm, th_ws, omega * t, q, s0, s1, res, jac, piv, dq, cs):
            return False
        for i in range(n):
            s0[i] = 0.0
            s1[i] = 0.0
    else:
        for i in range(n):
            q[i] = ws[i] + (ws[n + i] + 0.5 * tau * ws[2 * n + i]) * tau
    for i in range(n):
        pred[i] = q[i]  # the prediction, kept to detect a jump to another assembly
    if _newton_at(cm, omega * t, x0, x1, cjs, xs, q, res, jac, piv, dq, cs) < 0:
        return False
    scale = _length_scale(cm)
    for i in range(n):
        gap = abs(q[i] - pred[i]) if i % 3 == 2 else abs(q[i] - pred[i]) / scale
        if not gap <= MAX_PREDICTION_GAP:
            return False
    return True


@njit(cache=True)
def _general_terms(cm, t, omega, x0, x1, xd0, xd1, ws):  # type: ignore[no-untyped-def]
    n = 3 * cm.body_mass.size
    zero = (t + x0 + x1 + xd0 + xd1) * 0.0
    nan = zero + math.nan
    fail = (False, nan, nan, nan, nan, nan, nan, nan, nan, zero, zero, nan)
    buf = np.full((9, n), zero)
    q, res, dq, w, b0, b1, qd, qdd, mv = (
        buf[0],
        buf[1],
        buf[2],
        buf[3],
        buf[4],
        buf[5],
        buf[6],
        buf[7],
        buf[8],
    )
    jac = np.full((n, n), zero)
    cs = np.full((n // 3, 2), zero)
    piv = np.zeros(n, dtype=np.int64)
    if not _assemble_offset(
        cm, t, omega, x0, x1, _NO_JOINTS, _NO_OFFSETS, ws, q, qd, res, jac, piv, dq, cs, b0, b1
    ):
        return fail
    cj = cm.clearance_joint
    w[n - 1] = 1.0
    b0[2 * cj] = 1.0
    b1[2 * cj + 1] = 1.0
    lu_solve(jac, piv, w)
    lu_solve(jac, piv, b0)
    lu_solve(jac, piv, b1)
    for i in range(n):
        qd[i] = omega * w[i] + b0[i] * xd0 + b1[i] * xd1
    _gamma(cm, q, qd, qdd, cs)
    lu_solve(jac, piv, qdd)
    _mass_times(cm, b0, mv)
    m11 = _dot(b0, mv)
    m12 = _dot(b1, mv)
    c1 = _dot(w, mv)
    _mass_times(cm, b1, mv)
    m22 = _dot(b1, mv)
    c2 = _dot(w, mv)
    _mass_times(cm, qdd, mv)
    hx = _dot(b0, mv)
    hy = _dot(b1, mv)
    c0 = _dot(w, mv)
    a = cm.joint_bodies[cj, 0]
    b = cm.joint_bodies[cj, 1]
    gx, gy, slip = zero, zero, zero
    if b >= 0:
        gx += b0[3 * b + 2]
        gy += b1[3 * b + 2]
        slip += qd[3 * b + 2]
    if a >= 0:
        gx -= b0[3 * a + 2]
        gy -= b1[3 * a + 2]
        slip -= qd[3 * a + 2]
    for i in range(n):
        ws[i] = q[i].real
        ws[n + i] = qd[i].real
        ws[2 * n + i] = qdd[i].real
    ws[3 * n] = t.real
    ws[3 * n + 2] = c0.real
    ws[3 * n + 3] = c1.real
    ws[3 * n + 4] = c2.real
    return (True, m11, m12, m22, hx, hy, gx, gy, slip, zero, zero, nan)


@njit(cache=True)
def joint_terms(cm, t, omega, x0, x1, xd0, xd1, ws):  # type: ignore[no-untyped-def]
    """Equations of motion at the clearance joint in its offset coordinates (the kernel contract).

    ``M_x x'' + h_x = F_c + r_p F_t (gx, gy)``, then ``x'' -= (ax, ay)``. Returns ``(ok, m11, m12, m22, hx, hy, gx,
    gy, slip_rate, ax, ay, power)``. Kind 1: today's closed form (:func:`clearance_env.nominal.coupler_terms` in the
    journal's absolute coordinates, ``(ax, ay)`` the crank pin's acceleration, ``power`` NaN: the caller forms
    ``F . p' + omega r_p F_t``). Kind 2: the four-bar's closed form
    (:func:`clearance_env.mechanism.four_bar.four_bar_terms`), likewise in absolute journal coordinates with ``a``
    the crank pin's acceleration and ``power`` NaN. Kind 0: the general path, ``a = 0``, ``power`` NaN (the driver
    power needs ``x''``: :func:`joint_power` after the solve). ``ok`` False (NaN outputs) where the mechanism does
    not assemble.
    ``ws``: the float64 work array of :func:`new_workspace`, updated in place (warm start, power coefficients).
    """
    if cm.kind == KIND_SLIDER_CRANK:
        p = cm.closed
        zero = (t + x0 + x1 + xd0 + xd1) * 0.0
        nan = zero + math.nan
        th = omega * t
        px = p[0] * np.cos(th)
        py = p[0] * np.sin(th)
        pvy = omega * px
        qy = py + x1
        sphi = (p[2] - qy) / p[1]
        c2 = 1.0 - sphi * sphi
        if not c2.real > 0.0:
            return (False, nan, nan, nan, nan, nan, nan, nan, nan, zero, zero, nan)
        j = -1.0 / (p[1] * np.sqrt(c2))
        m11, m12, m22, hx, hy = _coupler_terms(qy, pvy + xd1, p[1], p[2], p[3], p[4], p[5], p[6], p[7])
        return (
            True,
            m11 + zero,
            m12 + zero,
            m22 + zero,
            hx + zero,
            hy + zero,
            zero,
            j + zero,
            j * (pvy + xd1) - omega + zero,
            -omega * omega * px + zero,
            -omega * omega * py + zero,
            nan,
        )
    if cm.kind == KIND_FOUR_BAR:
        p = cm.closed
        zero = (t + x0 + x1 + xd0 + xd1) * 0.0
        nan = zero + math.nan
        th = omega * t
        px = p[0] * np.cos(th)
        py = p[0] * np.sin(th)
        m11, m12, m22, hx, hy, jx, jy = _four_bar_terms(
            px + x0,
            py + x1,
            -omega * py + xd0,
            omega * px + xd1,
            p[1],
            p[2],
            p[3],
            p[4],
            p[5],
            p[6],
            p[7],
            p[8],
            p[9],
        )
        if not (abs(m11) < 1e300 and abs(m22) < 1e300 and abs(hx) < 1e300 and abs(hy) < 1e300):
            return (False, nan, nan, nan, nan, nan, nan, nan, nan, zero, zero, nan)
        slip = jx * (-omega * py + xd0) + jy * (omega * px + xd1) - omega
        return (True, m11, m12, m22, hx, hy, jx, jy, slip, -omega * omega * px, -omega * omega * py, nan)
    return _general_terms(cm, t, omega, x0, x1, xd0, xd1, ws)


@njit(cache=True)
def joint_power(cm, omega, xdd0, xdd1, ws):  # type: ignore[no-untyped-def]
    """Driver power ``omega tau`` [W] of the state of the last :func:`joint_terms` call on ``ws`` (kind 0), with
    ``x''`` its solved offset acceleration: ``tau = c0 + c . x''`` (module docstring). NaN for kinds 1 and 2."""
    if cm.kind != 0:
        return math.nan
    n = 3 * cm.body_mass.size
    return omega * (ws[3 * n + 2] + ws[3 * n + 3] * xdd0 + ws[3 * n + 4] * xdd1)


# ------------------------------------------------------------------------------------------------------------
# several clearance joints: offsets x_i = P_second - P_first at every joint of cm.clearance_joints


@njit(cache=True)
def joint_terms_multi(cm, t, omega, xs, xds, ws, mx, hx, g, slip, pc):  # type: ignore[no-untyped-def]
    """Equations of motion in the offsets of every clearance joint (kind 0; ``k = cm.clearance_joints.size``).

    With ``x = (x_1, ..., x_k)`` (``x_i = P_second - P_first`` at joint ``cm.clearance_joints[i]``, 2 each),
    ``B = dq/dx`` (3 nb x 2k, the other joints ideal, the driver prescribed) and ``w = dq/dtheta``:

        M_x x'' + h_x = F + sum_i r_i F_t,i g_i,     M_x = B^T M B,   h_x = B^T M q''_0,

    ``F`` the stacked contact forces (each on its joint's second body), ``g_i = B_(phi_b,i) - B_(phi_a,i)`` (row
    ``i`` of ``g``, length 2k: the rate of joint ``i``'s relative rotation per unit offset rate; its friction torque
    ``r_i F_t,i`` does the virtual work ``r_i F_t,i g_i . delta x``), and the driver power
    ``omega tau = omega (c0 + c . x'')``.

    Parameters: ``xs, xds`` (k, 2) offsets and rates; ``ws`` the work array of :func:`new_workspace` (updated:
    warm start); outputs (filled in place) ``mx`` (2k, 2k), ``hx`` (2k), ``g`` (k, 2k), ``slip`` (k) the relative
    rotation rate of each joint's bodies, ``pc`` (2k + 1) = ``(c0, c)`` for :func:`joint_power_multi`.
    Returns False (outputs undefined) where the mechanism does not assemble at these offsets.
    For k = 1 the numbers are those of :func:`joint_terms`' general path, bit for bit.
    """
    n = 3 * cm.body_mass.size
    cjs = cm.clearance_joints
    k = cjs.size
    zero = t * 0.0
    buf = np.full((7, n), zero)
    q, res, dq, w, qd, qdd, mv = buf[0], buf[1], buf[2], buf[3], buf[4], buf[5], buf[6]
    bm = np.full((2 * k, n), zero)
    jac = np.full((n, n), zero)
    cs = np.full((n // 3, 2), zero)
    piv = np.zeros(n, dtype=np.int64)
    if not _assemble_offset(cm, t, omega, zero, zero, cjs, xs, ws, q, qd, res, jac, piv, dq, cs, bm[0], w):
        return False
    w[n - 1] = 1.0
    lu_solve(jac, piv, w)
    for c in range(2 * k):
        bm[c, 2 * cjs[c // 2] + c % 2] = 1.0
        lu_solve(jac, piv, bm[c])
    for i in range(n):
        qd[i] = omega * w[i]
        for c in range(2 * k):
            qd[i] += bm[c, i] * xds[c // 2, c % 2]
    _gamma(cm, q, qd, qdd, cs)
    lu_solve(jac, piv, qdd)
    for a in range(2 * k):
        _mass_times(cm, bm[a], mv)
        for b in range(a, 2 * k):
            mx[a, b] = _dot(bm[b], mv)
            mx[b, a] = mx[a, b]
        pc[1 + a] = _dot(w, mv)
    _mass_times(cm, qdd, mv)
    for a in range(2 * k):
        hx[a] = _dot(bm[a], mv)
    pc[0] = _dot(w, mv)
    for i in range(k):
        ja = cm.joint_bodies[cjs[i], 0]
        jb = cm.joint_bodies[cjs[i], 1]
        s = zero
        for c in range(2 * k):
            g[i, c] = zero
            if jb >= 0:
                g[i, c] += bm[c, 3 * jb + 2]
            if ja >= 0:
                g[i, c] -= bm[c, 3 * ja + 2]
        if jb >= 0:
            s += qd[3 * jb + 2]
        if ja >= 0:
            s -= qd[3 * ja + 2]
        slip[i] = s
    for i in range(n):
        ws[i] = q[i].real
        ws[n + i] = qd[i].real
        ws[2 * n + i] = qdd[i].real
    ws[3 * n] = t.real
    return True


@njit(cache=True)
def joint_power_multi(omega, pc, xdd):  # type: ignore[no-untyped-def]
    """Driver power ``omega (c0 + c . x'')`` [W] from the ``pc`` of :func:`joint_terms_multi` and the solved
    stacked offset accelerations ``xdd`` (2k)."""
    p = pc[0]
    for a in range(xdd.size):
        p += pc[1 + a] * xdd[a]
    return omega * p
