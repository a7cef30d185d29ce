r"""Flexible-link slider-crank with radial clearance at the crank pin A, the wrist pin B, or both.

Model
-----
The kineto-elastodynamic model of :mod:`clearance_env.flexible` (flexible crank and coupler beams, eq. (26) in each
link's moving frame, the joint nodes' translations in the fixed frame by eq. (29), the counterweight on the coupler,
geometric stiffening from the nominal axial forces, stiffness-proportional damping, optional Craig-Bampton
reduction), with clearance at each joint ``j`` of a list ``joints`` (names ``"A"``, ``"B"``) and the other one ideal.
Assembly gives, as there, ``M Q'' + C Q' + K Q = F + sum_j D_j^T F_j`` with ``M, C, K, F`` functions of the
nominal motion only.

* Joint A (as in :mod:`clearance_env.flexible`): the coupler A node and the crank tip node are untied;
  ``x_A = U_A(coupler) - U_tip(crank)``; ``F_A`` on the coupler node, ``-F_A`` on the crank tip. Ideal A: the two
  nodes' translations tied.
* Joint B (new): the coupler's B node and the slider are untied. The slider becomes a body of its own, one DOF
  ``U_s`` (fixed-frame x displacement from its nominal position on the guide; the guide fixes its y) with the
  equation ``m4 U_s'' = -m4 x_B,nom'' - F_Bx``; the coupler's B node keeps both fixed-frame translations, free.
  ``x_B = U_B(coupler) - (U_s, 0)`` (the nominal positions coincide); ``F_B`` acts on the coupler B node and
  ``-F_B`` on the slider pin. The guide's normal force on the slider is then ``F_By`` (the slider's y balance);
  it is what ``slider_force`` reports. Ideal B: the slider is the x DOF of the coupler's B node, whose y the guide
  fixes (the single-joint model).
* Each joint has its own clearance, contact law and parameters: the default Kelvin-Voigt damping from that joint's
  cycle-mean Haines inertia ``M0`` and its offset error scale ``d_ref`` from its mean nominal reaction, as the rigid
  multi-joint simulator gives them (:func:`clearance_env.rigid._nominal_scales`,
  :func:`clearance_env.rigid_multi.simulate_rigid_multi`).
* Joint friction (optional, :mod:`clearance_env.contact`): the tangential force is part of each joint's force; with
  a pin radius ``r_p`` its moment ``r_p F_t`` acts on the second body's section rotation and the opposite moment on
  the first body's: at A on the coupler A slope and the crank tip slope (as in the single-joint model), at B on the
  coupler B slope and on the slider, which does not rotate (the guide takes it). The sliding velocity of the
  relative rotation is ``r_p ((phi' + slope_A') - (omega + slope_tip'))`` at A and ``r_p (phi' + slope_B')`` at B.
  With modal reduction the coupler's B slope is not a coordinate, so a friction moment at B needs the full model
  (refused otherwise).
* Not carried: warm starts and resumed runs (every run starts centred and undeformed).

Integration
-----------
Generalized-alpha as in :mod:`clearance_env.flexible`. Each step solves ``S Q''_{n+1} = r + sum_j D_j^T F_j`` for
the residual and the unit joint loads (one elimination with ``2k + 1`` or ``3k + 1`` right-hand sides), so every
joint state is affine in the loads, ``x_j = x0_j + sum_i A_ji F_i``, ``x_j' = xd0_j + sum_i B_ji F_i`` (the joints
are coupled through the structure). The ``2k`` unknown loads (``3k`` with friction moments; those of the joints out
of contact are zero) close by a Newton iteration on ``F_j = law_j(x_j, x_j', slip_j)``, its Jacobian by finite
differences, solved by the pivoted LU of :mod:`clearance_env.mechanism._linalg` (no BLAS).

Block structure of ``S = M + h gamma' C + h^2 beta' K``. The joint loads are condensed, so two bodies couple in
``S`` only where they share a reduced DOF. With A untied the crank and the coupler share none; with B untied the
slider's DOF ``U_s`` is in neither link and carries only its mass (no stiffness, no damping: its row of ``S`` is
``m4``, of the residual ``-m4 x_B,nom''``). ``S`` is then block diagonal, and each step builds and eliminates each
block on its own (the crank's, the coupler's, and with B untied the slider's 1-by-1 block; with B ideal the slider
mass sits on the coupler's B node, inside the coupler's block): each link's block and residual straight from its
eq. (29) matrices (:func:`clearance_env.flexible._link_alpha_system`), the blocks solved by
:func:`clearance_env.flexible._solve_blocks`, the slider's row divided by ``m4``. Assembling ``M, C, K`` and
eliminating the whole ``S`` does the same operations on the same numbers (the cross-block entries are exact zeros
that the pivoted elimination skips), so both routes give the same results (tested to 1e-12 relative; identical to
the bit on this machine); the block route costs less (crank 9, coupler 20 and slider 1 rows against 30 at A + B with
the default mesh). With an ideal A (clearance at B only) the crank tip and the coupler A node share their
translations: the links couple, and ``S`` is assembled and eliminated whole. The consistent accelerations at the
start and after a mode switch solve the assembled ``M`` (once a switch).

The step-size control is that of the single-joint model with the DOF scales taken for the smallest clearance and
every joint offset against its own ``rtol d_ref,j``. Events: one switching function per joint (hysteresis
``SWITCH_HYSTERESIS d_ref,j``) on the cubic Hermite interpolant of its joint state; the first quarter of the step
where any joint switches is searched, each switching joint's crossing located
(:mod:`clearance_env.simulation.rootfind`), the step cut at the earliest one and only that joint's mode flipped; the
integrator restarts with consistent accelerations. Statistics: one
:class:`~clearance_env.simulation.statistics.ContactStatistics` per joint, the top level the worst joint's.

With ``joints = (A,)`` the model and the equations are those of :func:`clearance_env.flexible.simulate_flexible`; only
the small solve differs (LU instead of Cramer's rule), so the results agree to rounding (tested). The single-joint
simulator keeps its own kernel.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
from numba import njit

from . import rigid as _rigid
from .contact import ADHESIVE, contact_force, contact_scales, resolve_contact
from .flexible import (
    SWITCH_HYSTERESIS,
    FlexibleLinks,
    FlexibleModel,
    FlexibleOptions,
    GeneralizedAlpha,
    KernelModel,
    SampledReactions,
    StepPattern,
    _acceleration_system,
    _alpha_system,
    _alpha_system_pattern,
    _alpha_update,
    _assemble,
    _hermite,
    _link_step_workspace,
    _links_uncoupled,
    _psi_of,
    _solve_blocks,
    _solve_dense,
    build_flexible_model,
    kernel_model,
    step_pattern,
)
from .mechanism._linalg import lu_factor, lu_solve
from .params import ClearanceJoint, Scenario
from .rigid_multi import MultiJointResult
from .simulation.grid import run_grid
from .simulation.result import Deferred, defer_fields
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
    ContactStatistics,
    new_accumulator,
    push_force_sample,
    record_interval,
    record_transition,
    reset_force_samples,
)
from .simulation.status import END, EVENT_LOG_FULL, NON_FINITE, STEP_BUDGET, STEP_UNDERFLOW, status_message

__all__ = [
    "FLEXIBLE_CLEARANCE_JOINTS",
    "FlexibleMultiModel",
    "FlexibleMultiResult",
    "build_flexible_multi_model",
    "simulate_flexible_multi",
]

FLEXIBLE_CLEARANCE_JOINTS = ("A", "B")
"""Joints of the flexible slider-crank that can carry a clearance (crank pin, wrist pin)."""


@dataclass(frozen=True, eq=False)
class FlexibleMultiModel:
    """The flexible model with its clearance joints: the assembled model and each joint's DOFs."""

    model: FlexibleModel
    """Link matrices and DOF maps (:class:`~clearance_env.flexible.FlexibleModel`; with B untied, ``slider_dof`` is
    the slider's own DOF and the coupler's B node has both translations free)."""
    names: tuple[str, ...]
    """The clearance joints, in the order of ``joint_dofs``."""
    joint_dofs: np.ndarray = field(repr=False)
    """(k, 4) reduced DOFs (second body x, y, first body x, y) of each joint's offset ``x = U_second - U_first``
    (A: coupler A node - crank tip; B: coupler B node - slider); -1 a DOF held at zero (the slider's y)."""
    slope_dofs: np.ndarray = field(repr=False)
    """(k, 2) reduced DOFs of the second and the first body's section rotation at each joint (A: coupler A slope,
    crank tip slope; B: coupler B slope, -1 for the slider, which does not rotate)."""
    crank_rate: np.ndarray = field(repr=False)
    """(k,) the first body's nominal rotation rate at each joint in units of omega (A: 1, the crank; B: 0); the
    second body is the coupler (rate phi')."""


def build_flexible_multi_model(
    scenario: Scenario, names: tuple[str, ...], links: FlexibleLinks | None = None
) -> FlexibleMultiModel:
    """The flexible model of :func:`~clearance_env.flexible.build_flexible_model` with clearance at ``names``
    (a non-empty subset of :data:`FLEXIBLE_CLEARANCE_JOINTS`): A untied when it is listed, B (slider as a body of
    its own) when it is listed; ``links.clearance`` is ignored."""
    if not names or len(set(names)) != len(names) or not set(names) <= set(FLEXIBLE_CLEARANCE_JOINTS):
        raise ValueError(
            f"joints = {names!r} must be distinct names among {FLEXIBLE_CLEARANCE_JOINTS} (the flexible model's "
            "clearance joints)"
        )
    links = links or FlexibleLinks()
    sc_a = replace(scenario, joint=replace(scenario.joint, name="A"), extra_joints=())
    base = build_flexible_model(sc_a, replace(links, clearance="A" in names))
    if "B" not in names:
        return FlexibleMultiModel(
            base,
            tuple(names),
            base.joint_dofs.reshape(1, 4).astype(np.int64),
            base.slope_dofs.reshape(1, 2).astype(np.int64),
            np.ones(1),
        )
    # untie B: number every coupler DOF (B's guided y included), the slider last
    n_crank = int(base.crank_map.max()) + 1
    coupler_map = -np.ones_like(base.coupler_map)
    k = n_crank
    for i, r in enumerate(base.coupler_map):
        if r >= 0 and r < n_crank:  # tied to the crank tip (ideal A)
            coupler_map[i] = r
            continue
        coupler_map[i] = k
        k += 1
    slider = k
    n = k + 1
    scale = np.ones(n)
    scale[:n_crank] = base.dof_scale[:n_crank]
    for i, r in enumerate(base.coupler_map):
        if r >= n_crank:
            scale[coupler_map[i]] = base.dof_scale[r]
    bx, by = base.guide_row - 1, base.guide_row  # the coupler's B node translations (fixed frame)
    jd_a = np.array([coupler_map[0], coupler_map[1], base.joint_dofs[2], base.joint_dofs[3]])
    model = replace(
        base,
        coupler_map=coupler_map,
        n_dofs=n,
        joint_dofs=jd_a,
        slope_dofs=np.array([coupler_map[2], base.slope_dofs[1]]),
        slider_dof=slider,
        dof_scale=scale,
    )
    rows = {"A": jd_a, "B": np.array([coupler_map[bx], coupler_map[by], slider, -1])}
    # the coupler's B slope is a DOF of the full model only (a modal coordinate's share with modes)
    b_slope = coupler_map[base.guide_row + 1] if links.modes is None else -1
    slopes = {"A": model.slope_dofs, "B": np.array([b_slope, -1])}
    table = np.stack([rows[j] for j in names]).astype(np.int64)
    return FlexibleMultiModel(
        model,
        tuple(names),
        table,
        np.stack([slopes[j] for j in names]).astype(np.int64),
        np.array([1.0 if j == "A" else 0.0 for j in names]),
    )


# ------------------------------------------------------------------------------------------------------------
# compiled k-joint kernel


@njit(cache=True)
def _dof(U, i):  # type: ignore[no-untyped-def]
    return U[i] if i >= 0 else 0.0


@njit(cache=True)
def _joint_state(U, V, jd):  # type: ignore[no-untyped-def]
    """Offset and rate (x0, x1, x0', x1') of one joint (row ``jd`` of the joint DOF table)."""
    return (
        _dof(U, jd[0]) - _dof(U, jd[2]),
        _dof(U, jd[1]) - _dof(U, jd[3]),
        _dof(V, jd[0]) - _dof(V, jd[2]),
        _dof(V, jd[1]) - _dof(V, jd[3]),
    )


@njit(cache=True)
def _joint_at_k(th, h, U, V, Un, Vn, jd):  # type: ignore[no-untyped-def]
    """One joint's offset and rate at fraction ``th`` of a step (cubic Hermite of the DOFs' interpolants)."""
    j0 = _joint_state(U, V, jd)
    j1 = _joint_state(Un, Vn, jd)
    x0, xd0 = _hermite(th, h, j0[0], j0[2], j1[0], j1[2])
    x1, xd1 = _hermite(th, h, j0[1], j0[3], j1[1], j1[3])
    return x0, x1, xd0, xd1


@njit(cache=True)
def _add_unit(sol, row, col, sign):  # type: ignore[no-untyped-def]
    if row >= 0:
        sol[row, col] += sign


@njit(cache=True)
def _loads_into(jdofs, slopes, F, rhs):  # type: ignore[no-untyped-def]
    """Add each joint's loads ``(F_x, F_y[, M])`` (stride ``F.size // k``): + on its second body's DOFs, - on its
    first body's."""
    k = jdofs.shape[0]
    nf = F.size // k
    for j in range(k):
        jd = jdofs[j]
        for c in range(2):
            if jd[c] >= 0:
                rhs[jd[c], 0] += F[nf * j + c]
            if jd[2 + c] >= 0:
                rhs[jd[2 + c], 0] -= F[nf * j + c]
        if nf > 2:
            if slopes[j, 0] >= 0:
                rhs[slopes[j, 0], 0] += F[nf * j + 2]
            if slopes[j, 1] >= 0:
                rhs[slopes[j, 1], 0] -= F[nf * j + 2]


@njit(cache=True)
def _slip_k(V, slopes, crank_rate, j, cp, phid, omega):  # type: ignore[no-untyped-def]
    """Sliding velocity of joint ``j``'s relative rotation, ``r_p (phi' + slope_2' - (rate_1 + slope_1'))``."""
    return cp.pin_radius * (phid + _dof(V, slopes[j, 0]) - crank_rate[j] * omega - _dof(V, slopes[j, 1]))


@njit(cache=True)
def _consistent_acceleration_k(U, V, mats, jdofs, slopes, F, out):  # type: ignore[no-untyped-def]
    S, rhs = _acceleration_system(U, V, mats)
    n = U.size
    _loads_into(jdofs, slopes, F, rhs)
    if not _solve_dense(S, rhs):
        return False
    for i in range(n):
        out[i] = rhs[i, 0]
    return True


@njit(cache=True)
def _law_k(base, G, f, cps, active, v_imp, y, law):  # type: ignore[no-untyped-def]
    """Each joint's contact-law loads at the joint states ``y = base + G f`` (5 rows a joint: offset, rate, slip;
    zero out of contact)."""
    k = active.size
    nf = f.size // k
    for r in range(5 * k):
        v = base[r]
        for c in range(f.size):
            v += G[r, c] * f[c]
        y[r] = v
    for j in range(k):
        fx, fy, ft = 0.0, 0.0, 0.0
        if active[j]:
            fx, fy, _fn, ft = contact_force(
                y[5 * j], y[5 * j + 1], y[5 * j + 2], y[5 * j + 3], cps[j], v_imp[j], True, y[5 * j + 4]
            )
        law[nf * j], law[nf * j + 1] = fx, fy
        if nf > 2:
            law[nf * j + 2] = cps[j].pin_radius * ft


def _step_blocks(km: KernelModel) -> tuple[StepPattern, int]:
    """The block structure of the several-joint step matrix: the links' blocks of
    :func:`clearance_env.flexible.step_pattern` and the slider's row.

    ``separate`` when the crank and the coupler share no reduced DOF and both maps increase, and the slider either
    sits on the coupler (clearance at A only: the single-joint model's pattern) or is a body of its own (clearance at
    B), whose DOF carries only its mass ``m4`` and is in neither link: ``S`` is then block diagonal with the crank's,
    the coupler's and (B) the slider's 1-by-1 block ``m4``. The second value is the slider's reduced DOF when it is
    such a block of its own, else -1. An ideal joint A (crank tip and coupler A node tied) couples the links: not
    ``separate``, the assembled ``S`` is eliminated whole."""
    pat = step_pattern(km)
    if pat.separate or pat.slider_link_dof >= 0:
        return pat, -1
    crank, coupler = pat.crank.rows, pat.coupler.rows
    links = np.union1d(crank, coupler)
    separate = (
        _links_uncoupled(crank, coupler)
        and links.size == km.dof_scale.size - 1
        and km.slider_dof not in links
    )
    return pat._replace(separate=bool(separate)), int(km.slider_dof) if separate else -1


@njit(cache=True, inline="always")
def _alpha_system_blocks(t, h, U, V, Acc, a, model, pat, slider_row, lws, sch, sol, d, qs, vs):  # type: ignore[no-untyped-def]
    """The step system at ``t`` block by block (``pat.separate``, :func:`_step_blocks`): each link's block and residual
    rows by :func:`clearance_env.flexible._alpha_system_pattern` (the slider on the coupler's DOF
    ``pat.slider_link_dof`` if it is there), the slider's row ``slider_row`` (its own body) with the residual
    ``-m4 x_B,nom''`` (no stiffness, no damping); the joint-load columns zeroed. The numbers of :func:`_assemble`
    and :func:`_alpha_system` (the other terms exact zeros). Returns ``(cb, cg, phi')``."""
    cb, cg, phid, abx = _alpha_system_pattern(t, h, U, V, Acc, a, model, pat, lws, sch, sol, d, qs, vs)
    if slider_row >= 0:
        sol[slider_row, 0] = 0.0 - model.slider_mass * abx
    return cb, cg, phid


@njit(cache=True, inline="always")
def _solve_blocks_k(pat, slider_row, slider_mass, lws, sol):  # type: ignore[no-untyped-def]
    """``sol <- S^-1 sol`` for the block-diagonal ``S`` of :func:`_alpha_system_blocks`: the links' blocks by
    :func:`clearance_env.flexible._solve_blocks`, the slider's row times ``1 / m4`` (the last row of the whole
    elimination: the same numbers). False when singular."""
    if not _solve_blocks(pat, lws, sol):
        return False
    if slider_row >= 0:
        if slider_mass == 0.0 or not math.isfinite(slider_mass):
            return False
        inv = 1.0 / slider_mass
        for c in range(sol.shape[1]):
            sol[slider_row, c] = sol[slider_row, c] * inv
    return True


@njit(cache=True)
def _step_k(
    h, t_new, U, V, Acc, a, mats, wk, model, pat, slider_row, jdofs, slopes, crank_rate, omega, cps, active,
    v_imp, F, sch, new, Fout, ws,
):  # type: ignore[no-untyped-def]  # fmt: skip
    """One generalized-alpha step to ``t_new = t + h`` with the joint loads condensed (module docstring); returns
    (success, phi' at ``t_new``). The step system is built and solved block by block when ``pat.separate``
    (:func:`_step_blocks`), else assembled into ``mats`` and eliminated whole: the same numbers either way."""
    S, sol, d, qs, vs, J, piv, lws, f, base, G, y, res, law, df = ws
    k = jdofs.shape[0]
    m = F.size
    nf = m // k
    if pat.separate:
        cb, cg, phid = _alpha_system_blocks(
            t_new, h, U, V, Acc, a, model, pat, slider_row, lws, sch, sol, d, qs, vs
        )
    else:
        phid = _assemble(t_new, model, wk, *mats)
        cb, cg = _alpha_system(h, U, V, Acc, a, mats, sch, S, sol, d, qs, vs)
    for j in range(k):
        for c in range(2):
            _add_unit(sol, jdofs[j, c], 1 + nf * j + c, 1.0)
            _add_unit(sol, jdofs[j, 2 + c], 1 + nf * j + c, -1.0)
        if nf > 2:
            _add_unit(sol, slopes[j, 0], 1 + nf * j + 2, 1.0)
            _add_unit(sol, slopes[j, 1], 1 + nf * j + 2, -1.0)
    if pat.separate:
        if not _solve_blocks_k(pat, slider_row, model.slider_mass, lws, sol):
            return False, phid
    elif not _solve_dense(S, sol):
        return False, phid
    for c in range(m):
        f[c] = 0.0
    any_active = False
    for j in range(k):
        any_active = any_active or active[j]
    if any_active:
        for j in range(k):
            # offset and rate (rows 0-3), then the slip (row 4), affine in the loads
            for c in range(3):
                if c < 2:
                    p, q = jdofs[j, c], jdofs[j, 2 + c]
                else:
                    p, q = slopes[j, 0], slopes[j, 1]
                dq = _dof(qs, p) - _dof(qs, q)
                dv = _dof(vs, p) - _dof(vs, q)
                dz = 0.0
                if p >= 0:
                    dz += sol[p, 0]
                if q >= 0:
                    dz -= sol[q, 0]
                if c < 2:
                    base[5 * j + c] = dq + cb * dz
                    base[5 * j + 2 + c] = dv + cg * dz
                else:
                    r_p = cps[j].pin_radius
                    base[5 * j + 4] = r_p * (phid - crank_rate[j] * omega + dv + cg * dz)
                for col in range(m):
                    dc = 0.0
                    if p >= 0:
                        dc += sol[p, 1 + col]
                    if q >= 0:
                        dc -= sol[q, 1 + col]
                    if c < 2:
                        G[5 * j + c, col] = cb * dc
                        G[5 * j + 2 + c, col] = cg * dc
                    else:
                        G[5 * j + 4, col] = cg * cps[j].pin_radius * dc
        for c in range(m):
            f[c] = F[c] if active[c // nf] else 0.0
        ok = False
        for _it in range(50):
            _law_k(base, G, f, cps, active, v_imp, y, law)
            scale = 1.0
            for c in range(m):
                res[c] = f[c] - law[c]
                scale += abs(law[c])
            err = 0.0
            for c in range(m):
                err += abs(res[c])
            if err < 1e-11 * scale:
                ok = True
                break
            eps = 1e-7 * scale
            for c in range(m):
                if not active[c // nf]:
                    for r in range(m):
                        J[r, c] = 1.0 if r == c else 0.0
                    continue
                f[c] += eps
                _law_k(base, G, f, cps, active, v_imp, y, df)
                f[c] -= eps
                for r in range(m):
                    J[r, c] = (1.0 if r == c else 0.0) - (df[r] - law[r]) / eps
            if not lu_factor(J, piv):
                break
            lu_solve(J, piv, res)
            for c in range(m):
                f[c] -= res[c]
        if not ok:
            return False, phid
    _alpha_update(sol, f, qs, vs, d, cb, cg, sch, new)
    for c in range(m):
        Fout[c] = f[c]
    return True, phid


@njit(cache=True)
def _loads_at_switch_k(U, V, jdofs, slopes, crank_rate, omega, phid, cps, active, v_imp, F):  # type: ignore[no-untyped-def]
    k = jdofs.shape[0]
    nf = F.size // k
    for j in range(k):
        x0, x1, xd0, xd1 = _joint_state(U, V, jdofs[j])
        slip = _slip_k(V, slopes, crank_rate, j, cps[j], phid, omega)
        fx, fy, _fn, ft = contact_force(x0, x1, xd0, xd1, cps[j], v_imp[j], active[j], slip)
        F[nf * j], F[nf * j + 1] = fx, fy
        if nf > 2:
            F[nf * j + 2] = cps[j].pin_radius * ft


@njit(cache=True)
def _switched(s, active):  # type: ignore[no-untyped-def]
    return (active and s <= 0.0) or ((not active) and s > 0.0)


@njit(cache=True)
def _integrate_k(
    model, pat, slider_row, jdofs, slopes, crank_rate, nf, cps, sch, t1, t_start, h0, rtol, dof_clearance,
    joint_scale, max_step, max_steps, t_out, log_t, log_kind, accs,
):  # type: ignore[no-untyped-def]  # fmt: skip
    """A run from the centred, undeformed start with clearance at the joints ``jdofs`` (contact laws ``cps``).

    ``pat``, ``slider_row``: the step matrix's blocks (:func:`_step_blocks`; ``pat.separate`` False: the assembled
    route); ``slopes``, ``crank_rate``: :class:`FlexibleMultiModel`; ``nf`` the loads a joint (2, or 3 with the friction
    moment); ``joint_scale`` (k,) each joint's ``d_ref``; ``accs`` (k, n_acc) and the logs ``log_t, log_kind``
    (k, L) are filled per joint. Returns
    ``(status, t, nsol, nacc, nrej, n_done, out_u, out_v, out_a, out_f, out_mode)``; ``out_f`` (n_out, k, 4) each
    joint's ``(F_x, F_y, F_n, F_t)`` on its second body, ``out_mode`` (n_out, k)."""
    k = jdofs.shape[0]
    m = nf * k
    omega = model.kinematics[1]
    n = model.dof_scale.size
    scale = model.dof_scale
    nc, npl = model.crank.mass.shape[0], model.coupler.mass.shape[0]
    nmax = max(nc, npl)
    wk = np.zeros((12, nmax, nmax))
    mats = (np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n)), np.zeros(n))
    U, V, Acc, a = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    new = (np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n))
    Un, Vn, An, an = new
    F = np.zeros(m)
    Fn = np.zeros(m)
    ws = (
        np.zeros((n, n)),
        np.zeros((n, 1 + m)),
        np.zeros(n),
        np.zeros(n),
        np.zeros(n),
        np.zeros((m, m)),
        np.zeros(m, dtype=np.int64),
        (
            _link_step_workspace(nc, pat.crank.free.size, 1 + m, model.crank.geometric_values.shape[0]),
            _link_step_workspace(npl, pat.coupler.free.size, 1 + m, model.coupler.geometric_values.shape[0]),
        ),
        np.zeros(m),
        np.zeros(5 * k),
        np.zeros((5 * k, m)),
        np.zeros(5 * k),
        np.zeros(m),
        np.zeros(m),
        np.zeros(m),
    )
    n_out = t_out.size
    out_u = np.zeros((n_out, n))
    out_v = np.zeros((n_out, n))
    out_a = np.zeros((n_out, n))
    out_f = np.zeros((n_out, k, 4))
    out_mode = np.zeros((n_out, k), dtype=np.bool_)
    fbuf = np.zeros((k, 5))
    active = np.zeros(k, dtype=np.bool_)
    v_imp = np.zeros(k)
    hyst = np.zeros(k)
    tol = np.zeros(k)
    for j in range(k):
        hyst[j] = SWITCH_HYSTERESIS * joint_scale[j] / cps[j].clearance
        tol[j] = rtol * joint_scale[j]
    t = 0.0
    phid = _assemble(t, model, wk, *mats)
    _consistent_acceleration_k(U, V, mats, jdofs, slopes, F, Acc)
    a[:] = Acc
    for j in range(k):
        push_force_sample(fbuf[j], t, 0.0)
    h = h0
    errc = abs(sch.beta - 1.0 / 6.0)
    nsol, nacc, nrej, status, j_out = 1, 0, 0, END, 0
    while t < t1 and status == END:
        if nacc >= max_steps:
            status = STEP_BUDGET
            break
        if h > max_step:
            h = max_step
        if t + h > t1:
            h = t1 - t
        if h < 1e-15 * max(1.0, t):
            status = STEP_UNDERFLOW
            break
        ok, phid_new = _step_k(
            h, t + h, U, V, Acc, a, mats, wk, model, pat, slider_row, jdofs, slopes, crank_rate, omega, cps,
            active, v_imp, F, sch, new, Fn, ws,
        )  # fmt: skip
        nsol += 1
        if not ok:
            h *= 0.25
            nrej += 1
            continue
        err = 0.0
        for i in range(n):
            ei = h * h * errc * (An[i] - Acc[i]) / (rtol * dof_clearance * scale[i])
            err += ei * ei
        err = math.sqrt(err / n)
        for j in range(k):
            jd = jdofs[j]
            ex = h * h * errc * ((_dof(An, jd[0]) - _dof(An, jd[2])) - (_dof(Acc, jd[0]) - _dof(Acc, jd[2])))
            ey = h * h * errc * ((_dof(An, jd[1]) - _dof(An, jd[3])) - (_dof(Acc, jd[1]) - _dof(Acc, jd[3])))
            err = max(err, math.sqrt(ex * ex + ey * ey) / tol[j])
        if not math.isfinite(err):
            status = NON_FINITE
            break
        if err > 1.0:
            h *= max(0.2, 0.9 * err ** (-1.0 / 3.0))
            nrej += 1
            continue
        # the first quarter where some joint switches, then each switching joint's crossing in it
        th_lo = 0.0
        th_hi = 1.0
        switched = False
        for q in range(1, 5):
            th_q = 0.25 * q
            for j in range(k):
                y0, y1, yd0, yd1 = _joint_at_k(th_q, h, U, V, Un, Vn, jdofs[j])
                target = -hyst[j] if active[j] else hyst[j]
                if _switched(_psi_of(y0, y1, yd0, yd1, cps[j], v_imp[j]) - target, active[j]):
                    switched = True
            if switched:
                th_hi = th_q
                break
            th_lo = th_q
        first = -1
        th_end = 1.0
        if switched:
            for j in range(k):
                target = -hyst[j] if active[j] else hyst[j]
                y0, y1, yd0, yd1 = _joint_at_k(th_hi, h, U, V, Un, Vn, jdofs[j])
                g_hi = _psi_of(y0, y1, yd0, yd1, cps[j], v_imp[j]) - target
                if not _switched(g_hi, active[j]):
                    continue
                y0, y1, yd0, yd1 = _joint_at_k(th_lo, h, U, V, Un, Vn, jdofs[j])
                g_lo = _psi_of(y0, y1, yd0, yd1, cps[j], v_imp[j]) - target
                br = event_bracket(th_lo, g_lo, th_hi, g_hi)
                while event_bracket_open(br, EVENT_XTOL):
                    th_m = event_bracket_point(br)
                    y0, y1, yd0, yd1 = _joint_at_k(th_m, h, U, V, Un, Vn, jdofs[j])
                    g_m = _psi_of(y0, y1, yd0, yd1, cps[j], v_imp[j]) - target
                    br = event_bracket_update(br, th_m, g_m, _switched(g_m, active[j]))
                if first < 0 or br.hi < th_end:
                    first = j
                    th_end = br.hi
        t_end = t + th_end * h
        for j in range(k):  # each joint's force extremes on [t, t_end] (old modes)
            f_lo, f_hi = np.inf, -np.inf
            for q in range(1, 5):
                th_q = 0.25 * q * th_end
                y0, y1, yd0, yd1 = _joint_at_k(th_q, h, U, V, Un, Vn, jdofs[j])
                fq = contact_force(y0, y1, yd0, yd1, cps[j], v_imp[j], active[j], 0.0)[2]
                lo_q, hi_q = push_force_sample(fbuf[j], t + th_q * h, fq)
                f_lo = min(f_lo, lo_q)
                f_hi = max(f_hi, hi_q)
            if not ADHESIVE[cps[j].law]:
                f_lo = max(f_lo, 0.0)
            record_interval(accs[j], t, t_end, t_start, active[j], f_lo, f_hi)
        while j_out < n_out and t_out[j_out] <= t_end:
            th_o = (t_out[j_out] - t) / h
            for i in range(n):
                out_u[j_out, i], out_v[j_out, i] = _hermite(th_o, h, U[i], V[i], Un[i], Vn[i])
                out_a[j_out, i] = (1.0 - th_o) * Acc[i] + th_o * An[i]
            for j in range(k):
                y0, y1, yd0, yd1 = _joint_at_k(th_o, h, U, V, Un, Vn, jdofs[j])
                slip = (1.0 - th_o) * _slip_k(V, slopes, crank_rate, j, cps[j], phid, omega) + th_o * _slip_k(
                    Vn, slopes, crank_rate, j, cps[j], phid_new, omega
                )
                fx, fy, fnn, ftt = contact_force(y0, y1, yd0, yd1, cps[j], v_imp[j], active[j], slip)
                out_f[j_out, j, 0], out_f[j_out, j, 1], out_f[j_out, j, 2], out_f[j_out, j, 3] = (
                    fx,
                    fy,
                    fnn,
                    ftt,
                )
                out_mode[j_out, j] = active[j]
            j_out += 1
        nacc += 1
        if first >= 0:
            for i in range(n):
                U[i], V[i] = _hermite(th_end, h, U[i], V[i], Un[i], Vn[i])
        else:
            for i in range(n):
                U[i], V[i], Acc[i], a[i] = Un[i], Vn[i], An[i], an[i]
            for c in range(m):
                F[c] = Fn[c]
        t = t_end
        if first >= 0:
            active[first] = not active[first]
            x0, x1, xd0, xd1 = _joint_state(U, V, jdofs[first])
            if active[first]:
                dd = math.sqrt(x0 * x0 + x1 * x1)
                v_imp[first] = (x0 * xd0 + x1 * xd1) / dd if dd > 0 else 0.0
            kind = IMPACT if active[first] else LOSS
            if not record_transition(accs[first], log_t[first], log_kind[first], t, t_start, kind):
                status = EVENT_LOG_FULL
                break
            phid = _assemble(t, model, wk, *mats)
            _loads_at_switch_k(U, V, jdofs, slopes, crank_rate, omega, phid, cps, active, v_imp, F)
            _consistent_acceleration_k(U, V, mats, jdofs, slopes, F, Acc)
            nsol += 1
            a[:] = Acc
            for j in range(k):  # a switch at one joint kinks every joint's force: restart every sampler
                reset_force_samples(fbuf[j])
                x0, x1, xd0, xd1 = _joint_state(U, V, jdofs[j])
                push_force_sample(
                    fbuf[j], t, contact_force(x0, x1, xd0, xd1, cps[j], v_imp[j], active[j], 0.0)[2]
                )
        else:
            phid = phid_new
            h *= min(2.0, max(0.2, 0.9 * (err if err > 1e-12 else 1e-12) ** (-1.0 / 3.0)))
    return status, t, nsol, nacc, nrej, j_out, out_u, out_v, out_a, out_f, out_mode


# ------------------------------------------------------------------------------------------------------------
# the Python entry point


@dataclass(frozen=True)
class FlexibleMultiResult(MultiJointResult):
    """Statistics (per joint, top level the worst joint's) and the sampled response of a flexible run with
    clearance at several joints."""

    t: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    """Output times [s]."""
    joint_forces: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    """Each joint's ``(F_x, F_y, F_n, F_t)`` [N] on its second body (A: the coupler; B: the coupler) at ``t``."""
    journal_offsets: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    """Each joint's offset ``x`` (n, 2) [m] (module docstring)."""
    in_contact: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    """Each joint's contact mode at ``t``."""
    driving_torque: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    """Reaction at the crank's clamped slope [N m] (computed from the samples' states on first read)."""
    slider_force: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    """The guide's normal force on the slider [N] (computed from the samples' states on first read)."""
    extras: dict[str, object] = field(default_factory=dict, repr=False)
    """``wall_time_s``, ``model`` (:class:`FlexibleMultiModel`), ``dofs`` and ``velocities`` (n, n_dofs),
    ``contacts`` (each joint's resolved contact), ``step_blocks`` (the sizes of the step matrix's diagonal blocks the
    kernel eliminated one by one: crank, coupler and, with clearance at B, the slider; one size, the whole matrix,
    with A ideal)."""


def _block_sizes(pat: StepPattern, slider_row: int, n: int) -> tuple[int, ...]:
    """Sizes of the step matrix's diagonal blocks as the kernel eliminated them (crank, coupler[, slider]; one block,
    the assembled matrix of ``n`` DOFs, when the links are coupled)."""
    if not pat.separate:
        return (n,)
    sizes = (pat.crank.rows.size, pat.coupler.rows.size)
    return (*sizes, 1) if slider_row >= 0 else sizes


# the reactions at the samples are evaluated on first read (no statistic needs them)
defer_fields(FlexibleMultiResult, "driving_torque", "slider_force")


def simulate_flexible_multi(
    scenario: Scenario,
    joints: tuple[ClearanceJoint, ...],
    *,
    revolutions: float = 4.0,
    transient_revolutions: float = 1.0,
    samples_per_revolution: int = 3600,
    options: FlexibleOptions | None = None,
    links: FlexibleLinks | None = None,
) -> FlexibleMultiResult:
    """Simulate the flexible slider-crank of ``scenario`` with clearance at every joint of ``joints`` (A and/or B,
    each its own clearance and contact law; ``scenario.joint`` is not used) from the centred, undeformed start.

    Parameters
    ----------
    scenario : Scenario
        Mechanism (the slider-crank), counterweight on the coupler, crank speed.
    joints : tuple of ClearanceJoint
        The clearance joints, named ``"A"`` and/or ``"B"``; each joint's default damping and error scale from its own
        nominal reaction and cycle-mean M0 (module docstring).
    revolutions, transient_revolutions, samples_per_revolution, options, links
        As for :func:`clearance_env.flexible.simulate_flexible` (``links.clearance`` is ignored).

    Returns
    -------
    FlexibleMultiResult
    """
    return _simulate_flexible_multi(
        scenario,
        joints,
        revolutions=revolutions,
        transient_revolutions=transient_revolutions,
        samples_per_revolution=samples_per_revolution,
        options=options,
        links=links,
    )


def _simulate_flexible_multi(
    scenario: Scenario,
    joints: tuple[ClearanceJoint, ...],
    *,
    revolutions: float,
    transient_revolutions: float,
    samples_per_revolution: int,
    options: FlexibleOptions | None,
    links: FlexibleLinks | None,
    link_blocks: bool = True,
) -> FlexibleMultiResult:
    """:func:`simulate_flexible_multi`; ``link_blocks=False`` eliminates the assembled step matrix whole even where
    it is block diagonal (:func:`_step_blocks`; the same numbers, for comparison)."""
    options = options or FlexibleOptions()
    if not isinstance(options, FlexibleOptions):
        raise ValueError(f"options = {options!r} must be a FlexibleOptions")
    if not joints or not all(isinstance(j, ClearanceJoint) for j in joints):
        raise ValueError(f"joints = {joints!r} must be a non-empty tuple of ClearanceJoint")
    links = links or FlexibleLinks()
    if not isinstance(links, FlexibleLinks):
        raise ValueError(f"links = {links!r} must be a FlexibleLinks")
    names = tuple(j.name for j in joints)
    mm = build_flexible_multi_model(scenario, names, links)
    grid = run_grid(
        scenario.omega,
        revolutions,
        transient_revolutions,
        samples_per_revolution,
        options.event_capacity(revolutions),
    )
    omega = float(scenario.omega)
    cps, refs, contacts, scales, w_max = [], [], [], [], omega
    moment = [j.contact.friction > 0.0 and j.pin_radius > 0.0 for j in joints]
    for joint, has_moment, slope in zip(joints, moment, mm.slope_dofs[:, 0], strict=True):
        if has_moment and slope < 0:
            raise ValueError(
                f"joint {joint.name!r}: friction = {joint.contact.friction!r} with pin_radius = "
                f"{joint.pin_radius!r} > 0 puts its friction moment on the coupler's B slope, a DOF of the full FE "
                f"model only: use links.modes = None (here {links.modes!r}) or pin_radius = 0"
            )
    for joint in joints:
        sc = replace(scenario, joint=joint, extra_joints=())
        reference_force, m0 = _rigid._nominal_scales(sc)
        contact = resolve_contact(joint.contact, joint.clearance, m0, joint.pin_radius)
        cs = contact_scales(sc, contact, m0, reference_force)
        scales.append(float(joint.clearance) if options.error_scale == "clearance" else float(cs.offset))
        cps.append(contact.params)
        refs.append(reference_force)
        contacts.append(contact)
        w_max = max(w_max, float(cs.frequency))
    k = len(joints)
    kmodel = kernel_model(scenario, mm.model)
    pat, slider_row = _step_blocks(kmodel)
    if not link_blocks:
        pat, slider_row = pat._replace(separate=False), -1
    log_t = np.zeros((k, grid.log_t.size))
    log_kind = np.zeros((k, grid.log_t.size), dtype=np.int64)
    base = new_accumulator()
    accs = np.zeros((k, base.size))
    accs[:] = base
    wall = time.perf_counter()
    status, t_reached, nsol, nacc, nrej, n_done, out_u, out_v, out_a, out_f, out_mode = _integrate_k(
        kmodel,
        pat,
        slider_row,
        mm.joint_dofs,
        mm.slope_dofs,
        mm.crank_rate,
        3 if any(moment) else 2,
        tuple(cps),
        GeneralizedAlpha.from_spectral_radius(float(options.spectral_radius)),
        grid.t_end,
        grid.t_start,
        1e-6 * grid.period,
        float(options.rtol),
        min(float(j.clearance) for j in joints),
        np.array(scales),
        options.max_step_fraction * grid.period,
        options.step_budget(revolutions, w_max, omega),
        grid.t_out,
        log_t,
        log_kind,
        accs,
    )
    wall = time.perf_counter() - wall
    t_end = min(float(t_reached), grid.t_end)
    stats = {
        name: ContactStatistics.from_log(accs[i], log_t[i], log_kind[i], omega, grid.t_start, t_end, refs[i])
        for i, name in enumerate(names)
    }
    u = out_u[:n_done]
    t = grid.t_out[:n_done].copy()
    reactions = SampledReactions(kmodel, t, u, out_v[:n_done], out_a[:n_done])
    offsets = {}
    for i, name in enumerate(names):
        jd = mm.joint_dofs[i]
        cols = [u[:, d] if d >= 0 else np.zeros(n_done) for d in jd]
        offsets[name] = np.stack([cols[0] - cols[2], cols[1] - cols[3]], -1)
    return FlexibleMultiResult(
        joints=stats,
        status=0 if status == END else -1,
        message=status_message(int(status), "FlexibleOptions"),
        nfev=int(nsol),
        n_accepted=int(nacc),
        n_rejected=int(nrej),
        t=t,
        joint_forces={name: out_f[:n_done, i].copy() for i, name in enumerate(names)},
        journal_offsets=offsets,
        in_contact={name: out_mode[:n_done, i].copy() for i, name in enumerate(names)},
        driving_torque=Deferred(reactions.column, (0,)),  # type: ignore[arg-type]
        slider_force=Deferred(reactions.column, (1,)),  # type: ignore[arg-type]
        extras={
            "wall_time_s": wall,
            "model": mm,
            "dofs": u,
            "velocities": out_v[:n_done].copy(),
            "accelerations": out_a[:n_done].copy(),
            "contacts": dict(zip(names, contacts, strict=True)),
            "step_blocks": _block_sizes(pat, slider_row, int(kmodel.dof_scale.size)),
        },
    )
