r"""Compiled core of the flypast search and of Haines' parameters (used by :mod:`clearance_env.haines.hparams`).

The mechanism enters only through two compiled dispatchers on
:attr:`~clearance_env.mechanism.compiled.CompiledMechanism.kind`:

* :func:`_joint_load` ``(theta, omega, cm, track) -> (R_x, R_y)``: the nominal reaction at the clearance joint
  (the force on the joint's second body from its first, fixed frame), real or complex ``theta``;
* :func:`_joint_inertia` ``(theta, cm, track) -> (M11, M12, M22)``: Haines' generalized inertia seen at that
  joint (the 2x2 effective mass of the rest of the mechanism for a relative displacement at the joint, with the
  driver prescribed and the other joints ideal).

Kind 1 (the slider-crank at A) is :func:`clearance_env.nominal.coupler_terms` at the crank pin, the bearing
force on the coupler from the crank; kind 2 (the four-bar at A) is
:func:`clearance_env.mechanism.four_bar.four_bar_terms` there, ``R = M(p) p'' + h(p, p')``. Kind 0 (any joint of
any linkage) is :func:`clearance_env.mechanism.general.joint_terms` at zero offset: ``M_x = B^T M B`` and the
reaction ``R = h_x = B^T M q''_0`` (the force the joint must carry to keep the offset at zero), its Newton
iteration warm-started from the nearest row of a ``track`` of the nominal assembly at 0.5 deg steps
(:func:`nominal_track`, computed once per design), so every evaluation stays on the branch followed from crank
angle 0 however far apart the angles of the search are. The force's exact time derivative comes from the complex
step (``dR/dtheta = Im R(theta + i h) / h``, ``h = 1e-30``), through the Newton iteration too for kind 0.

A flypast is a root of ``g = R . dR/dtheta`` where ``g`` changes sign from - to + (a local minimum of ``|R|``).
The search samples ``n_samples`` crank angles and refines adaptively (8 sub-intervals a round, up to
``max_refinements`` rounds) every interval that is wider than twice the local flypast width ``|R| / |dR/dtheta|``
or whose cubic Hermite model of ``|R|^2`` hides a min-max pair, so flypasts narrower than the grid are not
missed; the bracketed roots are then refined together by the Illinois rule of
:mod:`clearance_env.simulation.rootfind` to ``xtol``.

At each flypast (definitions in :mod:`clearance_env.haines.hparams` and docs/conventions.md)::

    u = R*/|R*|,   v = unit vector of the part of dR/dt perpendicular to u  (Rdot_v* > 0)
    T = (e M0 / Rdot_v*)^(1/3),   F0 = Rdot_v* T,   h1 = |R*| / F0
    h2 = atan2(M_uv, (M_uu - M_vv)/2) [deg] in (-180, 180],   h3 = Mohr-circle radius / M0 of M_j

Everything is compiled, so one design costs about 0.1 ms and :func:`haines_table_batch` evaluates many designs in
one call, which the batched environments use: its designs share one mechanism structure (kind, joints, driver,
clearance joint) and differ in the per-design arrays of a :class:`MechanismStack`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..mechanism.compiled import KIND_FOUR_BAR, KIND_SLIDER_CRANK, CompiledMechanism
from ..mechanism.four_bar import four_bar_terms
from ..mechanism.general import joint_terms
from ..nominal import coupler_terms
from ..simulation.rootfind import ILLINOIS_MAX_ITER, illinois_point_jit, illinois_update_jit

__all__ = [
    "FLYPAST_COLUMNS",
    "MAX_FLYPASTS",
    "MechanismStack",
    "find_flypast_angles",
    "flypast_table",
    "force_and_angle_rate",
    "haines_table",
    "haines_table_batch",
    "joint_inertia_samples",
    "joint_load_samples",
    "nominal_track",
    "stack_mechanisms",
    "structure_key",
]

_coupler_terms = njit(cache=True)(coupler_terms)
_four_bar_terms = njit(cache=True)(four_bar_terms)
_COMPLEX_STEP = 1e-30
TWO_PI = 2.0 * math.pi

FLYPAST_COLUMNS = (
    "crank_angle",
    "Ru",
    "Rdot_v",
    "M0",
    "h1",
    "h2",
    "h3",
    "u_x",
    "u_y",
    "v_x",
    "v_y",
    "M11",
    "M12",
    "M22",
    "time_scale",
    "force_scale",
)
"""Columns of a flypast table (one row per flypast)."""
MAX_FLYPASTS = 32
"""Capacity of the batched table per design."""


@njit(cache=True, inline="always")
def _slider_crank_load(theta, omega, closed):
    """Kind 1: the bearing force on the coupler from the crank pin, ``closed = (l2, *CouplerBody)``."""
    l2 = closed[0]
    c, s = np.cos(theta), np.sin(theta)
    px, py = l2 * c, l2 * s
    vy = omega * px
    ax, ay = -(omega * omega) * px, -(omega * omega) * py
    m11, m12, m22, hx, hy = _coupler_terms(
        py, vy, closed[1], closed[2], closed[3], closed[4], closed[5], closed[6], closed[7]
    )
    return m11 * ax + m12 * ay + hx, m12 * ax + m22 * ay + hy


@njit(cache=True, inline="always")
def _slider_crank_inertia(theta, closed):
    """Kind 1: M_A at the crank pin (real ``theta``)."""
    m11, m12, m22, _hx, _hy = _coupler_terms(
        closed[0] * math.sin(theta), 0.0, closed[1], closed[2], closed[3], closed[4], closed[5], closed[6],
        closed[7],
    )  # fmt: skip
    return m11, m12, m22


@njit(cache=True, inline="always")
def _four_bar_load(theta, omega, closed):
    """Kind 2: the force on the coupler from the crank pin at A, ``closed`` of
    :func:`clearance_env.mechanism.four_bar.four_bar_closed` (eq. (1) there with ``q = p``)."""
    l2 = closed[0]
    c, s = np.cos(theta), np.sin(theta)
    px, py = l2 * c, l2 * s
    vx, vy = -omega * py, omega * px
    ax, ay = -(omega * omega) * px, -(omega * omega) * py
    m11, m12, m22, hx, hy, _gx, _gy = _four_bar_terms(
        px, py, vx, vy, closed[1], closed[2], closed[3], closed[4], closed[5], closed[6], closed[7], closed[8],
        closed[9],
    )  # fmt: skip
    return m11 * ax + m12 * ay + hx, m12 * ax + m22 * ay + hy


@njit(cache=True, inline="always")
def _four_bar_inertia(theta, closed):
    """Kind 2: M at A (real ``theta``; M does not depend on the journal velocity)."""
    l2 = closed[0]
    m11, m12, m22, _hx, _hy, _gx, _gy = _four_bar_terms(
        l2 * math.cos(theta), l2 * math.sin(theta), 0.0, 0.0, closed[1], closed[2], closed[3], closed[4],
        closed[5], closed[6], closed[7], closed[8], closed[9],
    )  # fmt: skip
    return m11, m12, m22


@njit(cache=True)
def _general_terms_at(theta, omega, cm, track):
    """Kind 0: :func:`clearance_env.mechanism.general.joint_terms` at offset 0, crank angle ``theta`` (real or
    complex), warm-started from the nearest row of ``track`` (:func:`nominal_track`).

    The angle is first reduced to [0, 2 pi) (the nominal motion is periodic); the row's second-order prediction
    (at most half a track step away) starts the Newton iteration on the loop constraints, which therefore stays
    on the branch the track followed from crank angle 0.
    """
    n = track.shape[1] // 3
    rows = track.shape[0] - 1
    step = TWO_PI / rows
    turns = math.floor(theta.real / TWO_PI)
    th = theta - TWO_PI * turns
    k = math.floor(th.real / step + 0.5)
    k = min(max(k, 0), rows)
    ws = np.empty(3 * n + 5)
    for i in range(n):
        ws[i] = track[k, i]
        ws[n + i] = omega * track[k, n + i]
        ws[2 * n + i] = omega * omega * track[k, 2 * n + i]
    ws[3 * n] = (k * step) / omega
    ws[3 * n + 1] = 1.0
    zero = th * 0.0
    return joint_terms(cm, th / omega, omega, zero, zero, zero, zero, ws)


@njit(cache=True, inline="always")
def _joint_load(theta, omega, cm, track):
    """Nominal reaction (R_x, R_y) at the clearance joint at crank angle ``theta`` (real or complex) [N].

    The force on the joint's second body from its first, in the fixed frame. ``track``: the nominal track of
    kind 0 (:func:`nominal_track`; unused by kinds 1 and 2). NaN where the mechanism does not assemble.
    """
    if cm.kind == KIND_SLIDER_CRANK:
        return _slider_crank_load(theta, omega, cm.closed)
    if cm.kind == KIND_FOUR_BAR:
        return _four_bar_load(theta, omega, cm.closed)
    # kind 0: the reaction that keeps the offset at 0 is the bias h_x of the joint's equations (a = 0 there)
    _ok, _m11, _m12, _m22, hx, hy, _gx, _gy, _slip, _ax, _ay, _p = _general_terms_at(theta, omega, cm, track)
    return hx, hy


@njit(cache=True, inline="always")
def _joint_inertia(theta, cm, track):
    """Generalized inertia (M11, M12, M22) seen at the clearance joint at crank angle ``theta`` (real) [kg]."""
    if cm.kind == KIND_SLIDER_CRANK:
        return _slider_crank_inertia(theta, cm.closed)
    if cm.kind == KIND_FOUR_BAR:
        return _four_bar_inertia(theta, cm.closed)
    _ok, m11, m12, m22, _hx, _hy, _gx, _gy, _slip, _ax, _ay, _p = _general_terms_at(theta, 1.0, cm, track)
    return m11, m12, m22


TRACK_ROWS = 720
"""Crank-angle steps of the kind-0 nominal track over one revolution (0.5 deg)."""
_NO_TRACK = np.zeros((0, 0))


def nominal_track(cm: CompiledMechanism, rows: int = TRACK_ROWS) -> np.ndarray:
    """The nominal assembly of a kind-0 mechanism at ``rows + 1`` crank angles ``2 pi k / rows`` (k = 0..rows),
    followed by continuation from crank angle 0 on ``cm``'s branch: ``(rows + 1, 3 n)`` of ``[q | dq/dtheta |
    d2q/dtheta2]`` (centre-of-mass coordinates, :mod:`clearance_env.mechanism.general`). An empty ``(0, 0)``
    array for kinds 1 and 2 (closed forms: no Newton iteration to warm-start).

    Raises ``ValueError`` naming the first crank angle where the mechanism does not assemble.
    """
    if cm.kind in (KIND_SLIDER_CRANK, KIND_FOUR_BAR):
        return _NO_TRACK
    from ..mechanism.general import nominal_sweep

    theta = np.linspace(0.0, TWO_PI, rows + 1)
    m = 3 * cm.body_mass.size
    q, qd, qdd, lam = (np.empty((theta.size, m)) for _ in range(4))
    mx = np.empty((theta.size, 3))
    bad = nominal_sweep(cm, 1.0, theta, q, qd, qdd, lam, mx, False)
    if bad >= 0:
        raise ValueError(
            f"the mechanism cannot be assembled at crank angle {math.degrees(theta[bad]):.6g} deg "
            "(no solution of the loop constraints near the branch followed from crank angle 0)"
        )
    return np.ascontiguousarray(np.concatenate((q, qd, qdd), axis=1))


@njit(cache=True, inline="always")
def _force_and_angle_rate(theta, omega, cm, track):
    """(R_x, R_y, dR_x/dtheta, dR_y/dtheta): exact derivative by the complex step."""
    fx, fy = _joint_load(theta + 1j * _COMPLEX_STEP, omega, cm, track)
    return fx.real, fy.real, fx.imag / _COMPLEX_STEP, fy.imag / _COMPLEX_STEP


force_and_angle_rate = _force_and_angle_rate


@njit(cache=True)
def joint_load_samples(theta, omega, cm, track):
    """Nominal reaction at the clearance joint at the real crank angles ``theta`` (n,): ``(n, 2)`` [N]."""
    out = np.empty((theta.size, 2))
    for i in range(theta.size):
        out[i, 0], out[i, 1] = _joint_load(theta[i], omega, cm, track)
    return out


@njit(cache=True)
def joint_inertia_samples(theta, cm, track):
    """Generalized inertia at the clearance joint at the crank angles ``theta`` (n,): ``(n, 3)`` of
    ``(M11, M12, M22)`` [kg]."""
    out = np.empty((theta.size, 3))
    for i in range(theta.size):
        out[i, 0], out[i, 1], out[i, 2] = _joint_inertia(theta[i], cm, track)
    return out


@njit(cache=True)
def _samples(theta, omega, cm, track):
    """|R|^2, g = R . dR/dtheta and |dR/dtheta| at the angles ``theta``."""
    n = theta.size
    f, g, rate = np.empty(n), np.empty(n), np.empty(n)
    if (
        cm.kind == KIND_SLIDER_CRANK
    ):  # the dispatch out of the loop: the closed form's loop alone (~10 % faster)
        closed = cm.closed
        for i in range(n):
            fx, fy = _slider_crank_load(theta[i] + 1j * _COMPLEX_STEP, omega, closed)
            rx, ry, dx, dy = fx.real, fy.real, fx.imag / _COMPLEX_STEP, fy.imag / _COMPLEX_STEP
            f[i] = rx * rx + ry * ry
            g[i] = rx * dx + ry * dy
            rate[i] = math.hypot(dx, dy)
        return f, g, rate
    for i in range(n):
        rx, ry, dx, dy = _force_and_angle_rate(theta[i], omega, cm, track)
        f[i] = rx * rx + ry * ry
        g[i] = rx * dx + ry * dy
        rate[i] = math.hypot(dx, dy)
    return f, g, rate


@njit(cache=True, inline="always")
def _g(theta, omega, cm, track):
    rx, ry, dx, dy = _force_and_angle_rate(theta, omega, cm, track)
    return rx * dx + ry * dy


@njit(cache=True)
def _hidden_pair(f0, f1, g0, g1, width):
    """The cubic Hermite model of |R|^2 on an interval has a min-max pair inside it (two hidden roots of g)."""
    d0, d1 = 2.0 * g0 * width, 2.0 * g1 * width
    df = f1 - f0
    a = 3.0 * (d0 + d1) - 6.0 * df
    b = 6.0 * df - 4.0 * d0 - 2.0 * d1
    if a == 0.0:
        return False
    s_ext = -b / (2.0 * a)
    if not (0.0 < s_ext < 1.0):
        return False
    p_ext = d0 + b * s_ext + a * s_ext * s_ext
    return np.sign(d0) == np.sign(d1) and np.sign(p_ext) != np.sign(d0)


@njit(cache=True)
def find_flypast_angles(omega, cm, track, n_samples, xtol, max_refinements):
    """Crank angles [rad] of every flypast in one revolution, sorted, in [0, 2 pi).

    ``cm`` is the :class:`~clearance_env.mechanism.compiled.CompiledMechanism` with its clearance joint.
    """
    th = np.linspace(0.0, TWO_PI, n_samples + 1)[:n_samples]
    f, g, rate = _samples(th, omega, cm, track)
    fractions = np.arange(1, 8) / 8.0
    for _ in range(max_refinements):
        n = th.size
        flag = np.zeros(n, dtype=np.bool_)
        n_flag = 0
        for i in range(n):
            j = i + 1 if i + 1 < n else 0
            nxt = th[i + 1] if i + 1 < n else TWO_PI + th[0]
            width = nxt - th[i]
            local = min(math.sqrt(f[i]) / max(rate[i], 1e-300), math.sqrt(f[j]) / max(rate[j], 1e-300))
            if width > 1e-9 and (local < 2.0 * width or _hidden_pair(f[i], f[j], g[i], g[j], width)):
                flag[i] = True
                n_flag += 1
        if n_flag == 0:
            break
        new = np.empty(7 * n_flag)
        k = 0
        for i in range(n):
            if flag[i]:
                nxt = th[i + 1] if i + 1 < n else TWO_PI + th[0]
                width = nxt - th[i]
                for q in range(7):
                    new[k] = th[i] + width * fractions[q]
                    k += 1
        fn, gn, rn = _samples(new, omega, cm, track)
        th_all = np.concatenate((th, new))
        order = np.argsort(th_all)
        th = th_all[order]
        f = np.concatenate((f, fn))[order]
        g = np.concatenate((g, gn))[order]
        rate = np.concatenate((rate, rn))[order]
    n = th.size
    count = 0
    for i in range(n):
        if g[i] < 0.0 and g[i + 1 if i + 1 < n else 0] >= 0.0:
            count += 1
    a, b, ga, gb = np.empty(count), np.empty(count), np.empty(count), np.empty(count)
    k = 0
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        if g[i] < 0.0 and g[j] >= 0.0:
            a[k], ga[k], gb[k] = th[i], g[i], g[j]
            b[k] = th[i + 1] if i + 1 < n else TWO_PI + th[0]
            k += 1
    # Illinois on every bracket together, until all have converged (one stopping rule for the set)
    side = np.zeros(count)
    x = b.copy()
    for _ in range(ILLINOIS_MAX_ITER):
        done = True
        for k in range(count):
            x_new = illinois_point_jit(a[k], ga[k], b[k], gb[k])
            gx = _g(x_new, omega, cm, track)
            a[k], ga[k], b[k], gb[k], side[k] = illinois_update_jit(
                a[k], ga[k], b[k], gb[k], x_new, gx, gx >= 0.0, side[k]
            )
            converged = abs(x_new - x[k]) <= xtol * (1.0 + abs(x_new)) or gx == 0.0 or b[k] - a[k] <= xtol
            done = done and converged
            x[k] = x_new
        if done:
            break
    roots = np.empty(count)
    for k in range(count):
        r = x[k] % TWO_PI
        roots[k] = 0.0 if r > TWO_PI - 1e-10 else r  # a flypast at theta = 0 found from below the seam
    return np.sort(roots)


@njit(cache=True)
def flypast_table(omega, cm, track, clearance, roots):
    """One row of :data:`FLYPAST_COLUMNS` per flypast angle in ``roots``."""
    out = np.empty((roots.size, len(FLYPAST_COLUMNS)))
    e = clearance
    for k in range(roots.size):
        th = roots[k]
        rx, ry, dx, dy = _force_and_angle_rate(th, omega, cm, track)
        rdx, rdy = dx * omega, dy * omega  # dR/dt
        ru = math.hypot(rx, ry)
        if ru > 0.0:
            ux, uy = rx / ru, ry / ru
            dot = rdx * ux + rdy * uy
            px, py = rdx - dot * ux, rdy - dot * uy
        else:  # the force passes through zero: u perpendicular to the force rate
            px, py = rdx, rdy
            nrm = max(math.hypot(px, py), 2.2250738585072014e-308)
            ux, uy = py / nrm, -px / nrm
        rv = math.hypot(px, py)
        if rv > 0.0:
            vx, vy = px / rv, py / rv
        else:
            vx, vy = -uy, ux
        m11, m12, m22 = _joint_inertia(th, cm, track)
        m0 = 0.5 * (m11 + m22)
        radius = math.hypot(0.5 * (m11 - m22), m12)
        if rv > 0.0:
            time_scale = (e * m0 / rv) ** (1.0 / 3.0)
            force_scale = rv * time_scale
            h1 = ru / force_scale
        else:
            time_scale, force_scale, h1 = math.inf, 0.0, math.inf
        m_uu = ux * (m11 * ux + m12 * uy) + uy * (m12 * ux + m22 * uy)
        m_vv = vx * (m11 * vx + m12 * vy) + vy * (m12 * vx + m22 * vy)
        m_uv = ux * (m11 * vx + m12 * vy) + uy * (m12 * vx + m22 * vy)
        h2 = math.degrees(math.atan2(m_uv, 0.5 * (m_uu - m_vv)))
        if h2 <= -180.0:
            h2 += 360.0
        row = out[k]
        row[0], row[1], row[2], row[3] = th, ru, rv, m0
        row[4], row[5], row[6] = h1, h2, radius / m0
        row[7], row[8], row[9], row[10] = ux, uy, vx, vy
        row[11], row[12], row[13] = m11, m12, m22
        row[14], row[15] = time_scale, force_scale
    return out


@njit(cache=True)
def haines_table(omega, cm, track, clearance, n_samples, xtol, max_refinements):
    """:func:`find_flypast_angles` then :func:`flypast_table` of one design in one compiled call (the mechanism
    crosses into compiled code once: a :class:`CompiledMechanism` costs ~3 us to pass in)."""
    roots = find_flypast_angles(omega, cm, track, n_samples, xtol, max_refinements)
    return flypast_table(omega, cm, track, clearance, roots)


class MechanismStack(NamedTuple):
    """Many designs of one mechanism structure: the fields of
    :class:`~clearance_env.mechanism.compiled.CompiledMechanism`, the per-design ones with a leading design axis.

    Shared: ``kind``, ``joint_type``, ``joint_bodies``, ``driver_body``, ``driver_joint``, ``clearance_joint``.
    Per design (leading axis n): ``closed``, ``body_mass``, ``body_inertia``, ``body_com``, ``joint_points``,
    ``joint_axis``, ``q_guess``.
    """

    kind: int
    closed: np.ndarray
    body_mass: np.ndarray
    body_inertia: np.ndarray
    body_com: np.ndarray
    joint_type: np.ndarray
    joint_bodies: np.ndarray
    joint_points: np.ndarray
    joint_axis: np.ndarray
    driver_body: int
    driver_joint: int
    clearance_joint: int
    q_guess: np.ndarray


_PER_DESIGN = ("closed", "body_mass", "body_inertia", "body_com", "joint_points", "joint_axis", "q_guess")


def structure_key(cm: CompiledMechanism) -> tuple[object, ...]:
    """What designs of one :class:`MechanismStack` share (the shared fields, and the per-design shapes)."""
    return (
        int(cm.kind),
        int(cm.driver_body),
        int(cm.driver_joint),
        int(cm.clearance_joint),
        np.asarray(cm.joint_type).tobytes(),
        np.asarray(cm.joint_bodies).tobytes(),
        *(np.shape(getattr(cm, f)) for f in _PER_DESIGN),
    )


def stack_mechanisms(cms: list[CompiledMechanism], *, check: bool = True) -> MechanismStack:
    """One :class:`MechanismStack` of designs of one structure (``ValueError`` otherwise; ``check=False``: the
    caller has grouped them by :func:`structure_key`)."""
    if not cms:
        raise ValueError("stack_mechanisms needs at least one mechanism")
    first = cms[0]
    if check:
        key = structure_key(first)
        for i, cm in enumerate(cms):
            if structure_key(cm) != key:
                raise ValueError(f"mechanism {i} differs in structure from mechanism 0: cannot stack them")
    per = [np.array([getattr(cm, f) for cm in cms], dtype=np.float64) for f in _PER_DESIGN]
    return MechanismStack(
        int(first.kind), per[0], per[1], per[2], per[3],
        np.ascontiguousarray(first.joint_type, dtype=np.int64),
        np.ascontiguousarray(first.joint_bodies, dtype=np.int64),
        per[4], per[5], int(first.driver_body), int(first.driver_joint), int(first.clearance_joint), per[6],
    )  # fmt: skip


@njit(cache=True)
def _design(stack, i):
    """Design ``i`` of a :class:`MechanismStack` as a :class:`CompiledMechanism`."""
    return CompiledMechanism(
        stack.kind, stack.closed[i], stack.body_mass[i], stack.body_inertia[i], stack.body_com[i],
        stack.joint_type, stack.joint_bodies, stack.joint_points[i], stack.joint_axis[i], stack.driver_body,
        stack.driver_joint, stack.clearance_joint, stack.q_guess[i],
        np.full(1, stack.clearance_joint, dtype=np.int64),
    )  # fmt: skip


@njit(cache=True)
def haines_table_batch(stack, tracks, omega, clearance, n_samples, xtol, max_refinements):
    """Flypast tables of many designs in one compiled call: ``stack`` (:class:`MechanismStack` of n designs),
    ``tracks`` (n, rows, cols) their :func:`nominal_track` (an (n, 0, 0) array for kinds 1 and 2), ``omega`` and
    ``clearance`` (n,).

    Serial on purpose: one design costs ~0.1 ms, less than what a thread team costs to wake up and join on a
    loaded 2-core machine (measured: ten times slower with 2 threads than with 1 under load).

    Returns ``(tables (n, MAX_FLYPASTS, columns), counts (n,))``; a design with more than ``MAX_FLYPASTS``
    flypasts has ``counts = -1``.
    """
    n = omega.shape[0]
    tables = np.full((n, MAX_FLYPASTS, len(FLYPAST_COLUMNS)), np.nan)
    counts = np.zeros(n, dtype=np.int64)
    for i in range(n):
        cm = _design(stack, i)
        roots = find_flypast_angles(omega[i], cm, tracks[i], n_samples, xtol, max_refinements)
        if roots.size > MAX_FLYPASTS:
            counts[i] = -1
            continue
        tab = flypast_table(omega[i], cm, tracks[i], clearance[i], roots)
        tables[i, : roots.size] = tab
        counts[i] = roots.size
    return tables, counts
