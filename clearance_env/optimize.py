r"""Gradient projection with constraint error correction (Haug and Arora 1979; seed section 2.3).

Problem (seed eqs. 2-3): minimize ``psi0(b)`` subject to ``psi_i(b) <= 0``. Constraints are given in
SciPy's convention (``{"type": "ineq", "fun": c, "jac": dc}`` meaning ``c(b) >= 0``; here
``psi = -c``), so the same problem feeds :func:`scipy.optimize.minimize` (SLSQP) unchanged. Box ``bounds``
are constraints with gradients ``-e_i`` / ``+e_i`` in the active set, and every trial design is clipped
into the box, so the cost is never evaluated outside it.

One iteration (seed Steps 2-5, eqs. 10-15), with ``W`` the positive-definite (diagonal) weighting matrix,
the epsilon-active set ``A = {i : psi_i >= -eps_active}`` and ``l`` the matrix of its constraint
gradients (one column per constraint)::

    mu1 = argmin_{mu >= 0} || W^-1/2 (grad psi0 + l mu) ||                                (13)
    db1 = W^-1 (grad psi0 + l mu1)        (the gradient projected on the active constraints)
    C   = {i in A : mu1_i > 0} + {violated i}
    B mu2 = psi_C,  B = l_C^T W^-1 l_C,   db2 = -W^-1 l_C mu2    (constraint error correction) (13)
    db  = t (-eta db1 + db2)                                                                (11)

The multipliers ``mu1`` solve the seed's ``B mu1 = -l^T W^-1 grad psi0`` (eq. 13) on the constraints that
bind, with the sign condition ``mu1 >= 0``: a non-negative least-squares problem, solved by Lawson and
Hanson's active-set method (add the constraint with the largest multiplier gradient, solve the least squares
on the chosen set, step back to drop every constraint whose multiplier would turn negative). So ``-db1`` is
the steepest feasible descent direction of the linearized active constraints (``l_A^T db1 >= 0``), also at a
degenerate corner where more constraints than variables meet or their gradients are dependent. ``db2`` moves
the binding and violated constraints onto ``psi = 0`` (to first order; slacks and violations below
``1e-3 ctol`` are left alone). With no active constraint the iteration is a steepest-descent step (the
seed's "unconstrained optimization step", Step 3).

Step length ``eta`` (option ``step_rule``):

* ``"armijo"`` (default, for any smooth cost): the first trial is the Barzilai-Borwein step of the last
  iteration (``s^T W s / s^T y``; the first iteration ``max_step / ||db1||_W``), then backtracking (``t``
  halved) until Armijo's condition holds on the actual decrease of the exact-penalty merit
  ``phi = psi0 + rho sum max(psi_i, 0)`` (``rho`` twice the largest multiplier so far):
  ``phi(b + db) <= phi(b) - c1 t eta ||db1||_W^2`` (``c1`` = option ``armijo``; a change below the cost's
  rounding, ``8 eps_mach (1 + |psi0|)``, counts as none). The merit makes neither a step into the violation
  that ``ctol`` allows nor its correction pay, so the iterates do not cycle in that band.
* ``"seed"``: eq. (12), ``eta = r |psi0| / (grad psi0 . db1)``, the step that reduces the cost by the
  fraction ``r`` (option ``reduction``) per iteration to first order. This presumes a cost whose minimum is
  near zero, as the seed's ``Y0 = m (a^2 + b^2) >= 0`` (eq. 4): for a minimum far from zero the rule keeps
  asking for a reduction ``r |psi0|`` that does not exist near the optimum, and as ``psi0`` crosses 0 it
  asks for none and stalls (status 2, the message says why). Haug and Arora adjust ``r`` by hand; here a
  trial that fails the same acceptance test is halved, ``r`` keeps the reduction that worked and recovers
  by 1.5 after a full step. At ``psi0 = 0`` the step is ``r max_step``.

Both rules cap ``||db||_W`` at ``max_step`` and stop the step where a linearized inactive constraint
(a bound, a linear constraint exactly) would be crossed (ratio test), so that a corner is reached
exactly. After a trial step the violated constraints are corrected again (up to ``max_corrections``
chord steps with the iteration's gradients, for curved constraints). Infeasible iterates accept a trial
that reduces the largest violation by ``t / 2`` of it, whatever the cost.

Kinks (a constraint that is a minimum over branches, as the chart margin over the flypasts): when every
trial fails and one violated a constraint by more than ``ctol`` before its correction, the linearization
missed a branch; that constraint's gradient at the trial point joins the active set as a cut (a linear
constraint through the trial point, never more violated than the constraint itself; at most ``max_cuts``,
kept while epsilon-active), and the step is recomputed. The KKT conditions are then those of the
constraints and their cuts (the multipliers of a constraint's cuts are added to its own).

The small linear algebra (Gram matrices, pivoted Cholesky, NNLS) uses elementwise products and numpy's
pairwise sums, not BLAS, so the iterates do not depend on the BLAS kernel or its thread count.

Convergence (first-order KKT conditions, to ``gtol``/``ctol``) at the current design:

* feasibility: ``max(psi, 0) <= ctol``;
* stationarity: ``||db1||_W = sqrt(db1^T W db1) <= gtol`` (eq. 15, the projected-gradient norm);
* multiplier signs: ``mu1 >= 0`` (by construction);
* complementarity: ``mu1_i max(-psi_i, 0) <= gtol`` (no multiplier on a constraint that is not active).

The result is a :class:`scipy.optimize.OptimizeResult` with ``x, fun, nit, nfev, njev, success, status,
message``, the constraint values ``constr`` (``c(x)``, SciPy's sign, user constraints' components first,
then the finite lower and the finite upper bounds), ``maxcv``, ``multipliers`` (``mu1`` of the final
design in the same order, ``>= 0``; zero off the active set; SciPy's sign: the Lagrangian is
``psi0 - sum mu_i c_i``), ``active`` (indices of the constraints with ``psi_i >= -ctol``),
``projected_gradient_norm`` (``||db1||_W``), ``complementarity``, ``kkt_residual`` (the largest of
``||db1||_W``, the complementarity and the violation) and ``history`` (one dict per iteration).

Status: 0 the KKT conditions hold (``success``); 1 the iteration limit; 2 no acceptable step longer than
``xtol`` at a feasible design that is not a KKT point (not a success: the line search found no decrease,
e.g. a non-smooth cost or inconsistent gradients); 3 stopped by the callback; 4 a constraint is violated by
more than ``ctol`` and no step reduces the violation.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import Bounds, OptimizeResult

__all__ = ["GRADIENT_PROJECTION_OPTIONS", "STEP_RULES", "gradient_projection"]

STEP_RULES = ("armijo", "seed")
"""Step-length rules (module docstring)."""

GRADIENT_PROJECTION_OPTIONS: dict[str, Any] = {
    "step_rule": "armijo",
    "reduction": 0.2,
    "weights": None,
    "eps_active": 1e-2,
    "max_step": 0.1,
    "gtol": 1e-6,
    "ctol": 1e-6,
    "maxiter": 200,
    "xtol": 1e-10,
    "armijo": 1e-4,
    "max_corrections": 3,
    "max_cuts": 4,
}
"""Defaults: ``step_rule`` (:data:`STEP_RULES`); ``reduction`` r of eq. (12) (``"seed"`` rule);
``weights`` W (vector: its diagonal; default ones); ``eps_active`` epsilon of the active set;
``max_step`` cap of ``||db||_W``; ``gtol`` on the projected-gradient norm ``||db1||_W`` and the
complementarity; ``ctol`` on constraint violation; ``maxiter``; ``xtol``: the line search gives up when the
trial step is shorter than ``xtol (1 + ||x||_W)``; ``armijo`` c1 of Armijo's condition; ``max_corrections``
chord corrections of violated constraints after a trial step; ``max_cuts`` linearizations of missed
branches (module docstring, kinks). ``minimize(tol=...)`` sets ``gtol`` and
``ctol`` unless they are given."""

_EPS = np.finfo(float).eps


def _constraint_list(
    constraints: Sequence[dict[str, Any]] | dict[str, Any] | None, bounds: Any, n: int
) -> tuple[
    list[tuple[Callable[[np.ndarray], np.ndarray], Callable[[np.ndarray], np.ndarray]]],
    np.ndarray,
    np.ndarray,
]:
    """(psi, dpsi) pairs with psi(b) <= 0 (vector valued), from SciPy-style constraints and bounds; and the
    box (lower, upper), infinite where unbounded."""
    if isinstance(constraints, dict):
        constraints = [constraints]
    out = []
    for c in constraints or []:
        if not isinstance(c, dict):
            raise ValueError(
                f"constraints must be SciPy dicts {{'type': 'ineq', 'fun': ..., 'jac': ...}}, got {c!r}"
            )
        if c.get("type") != "ineq":
            raise ValueError(f"only 'ineq' constraints (c(x) >= 0) are supported, got {c.get('type')!r}")
        fun, jac, cargs = c["fun"], c.get("jac"), tuple(c.get("args", ()))
        if jac is None or not callable(jac):
            raise ValueError("gradient projection needs a callable 'jac' for every constraint")
        out.append(
            (
                lambda x, f=fun, a=cargs: -np.atleast_1d(np.asarray(f(x, *a), dtype=float)).reshape(-1),
                lambda x, j=jac, a=cargs: -np.atleast_2d(np.asarray(j(x, *a), dtype=float)).reshape(-1, n),
            )
        )
    lb, ub = np.full(n, -np.inf), np.full(n, np.inf)
    if isinstance(bounds, Bounds):
        lb = np.broadcast_to(np.asarray(bounds.lb, dtype=float), (n,)).copy()
        ub = np.broadcast_to(np.asarray(bounds.ub, dtype=float), (n,)).copy()
        bounds = list(zip(lb, ub, strict=True))
    if bounds is not None:
        lb = np.array([-np.inf if b[0] is None else b[0] for b in bounds], dtype=float)
        ub = np.array([np.inf if b[1] is None else b[1] for b in bounds], dtype=float)
        if (
            lb.shape != (n,)
            or ub.shape != (n,)
            or np.any(lb > ub)
            or np.isnan(lb).any()
            or np.isnan(ub).any()
        ):
            raise ValueError(f"bounds must be {n} pairs (low, high) with low <= high")
        eye = np.eye(n)
        lo_idx, hi_idx = np.isfinite(lb), np.isfinite(ub)
        if lo_idx.any():
            out.append((lambda x, i=lo_idx: lb[i] - x[i], lambda x, i=lo_idx: -eye[i]))
        if hi_idx.any():
            out.append((lambda x, i=hi_idx: x[i] - ub[i], lambda x, i=hi_idx: eye[i]))
    return out, lb, ub


def _matvec(a: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``a @ v`` without BLAS: elementwise products and numpy's pairwise sums, so the bits do not depend
    on the BLAS kernel or its thread count (``@`` calls BLAS, whose kernels round differently)."""
    return (a * v[None, :]).sum(axis=1)


def _dot(u: np.ndarray, v: np.ndarray) -> float:
    return float((u * v).sum())


def _solve_spd(gram: np.ndarray, rhs: np.ndarray, rtol: float = 1e-12) -> np.ndarray:
    """Solve ``gram z = rhs`` for a small symmetric positive semi-definite ``gram`` by Cholesky with
    diagonal pivoting, in Python loops (deterministic bits). Directions whose pivot falls below ``rtol`` times
    the largest diagonal (dependent rows) get ``z = 0``: a least-squares-type solution of a singular
    system."""
    k = rhs.size
    if not k:
        return np.zeros(0)
    a = gram.astype(float).copy()
    perm = list(range(k))
    lo = np.zeros((k, k))
    top = max(float(np.max(np.diag(a))), 0.0)
    rank = 0
    for j in range(k):
        d = [a[i, i] - sum(lo[i, m] ** 2 for m in range(j)) for i in range(j, k)]
        piv = j + int(np.argmax(d))
        if d[piv - j] <= rtol * top or top <= 0.0:
            break
        if piv != j:  # swap rows/columns j and piv
            a[[j, piv]] = a[[piv, j]]
            a[:, [j, piv]] = a[:, [piv, j]]
            lo[[j, piv]] = lo[[piv, j]]
            perm[j], perm[piv] = perm[piv], perm[j]
        ljj = math.sqrt(d[piv - j])
        lo[j, j] = ljj
        for i in range(j + 1, k):
            lo[i, j] = (a[i, j] - sum(lo[i, m] * lo[j, m] for m in range(j))) / ljj
        rank += 1
    b = rhs[perm]
    y = np.zeros(rank)
    for i in range(rank):  # forward, then backward substitution on the leading rank x rank block
        y[i] = (b[i] - sum(lo[i, m] * y[m] for m in range(i))) / lo[i, i]
    z = np.zeros(rank)
    for i in reversed(range(rank)):
        z[i] = (y[i] - sum(lo[m, i] * z[m] for m in range(i + 1, rank))) / lo[i, i]
    out = np.zeros(k)
    out[[perm[i] for i in range(rank)]] = z
    return out


def _gram(a: np.ndarray) -> np.ndarray:
    """``a^T a`` without BLAS."""
    return (a[:, :, None] * a[:, None, :]).sum(axis=0)


def _nnls(e: np.ndarray, f: np.ndarray, max_iter: int) -> np.ndarray:
    """``argmin_{mu >= 0} ||e mu - f||`` by Lawson and Hanson's active-set method: add the constraint with
    the largest multiplier gradient to the passive set, solve the unconstrained least squares on it, and
    step back to drop every coefficient that would turn negative (the multiplier sign check)."""
    k = e.shape[1]
    mu = np.zeros(k)
    passive = np.zeros(k, dtype=bool)
    scale = float(np.abs(e).max(initial=0.0)) * (float(np.abs(f).max(initial=0.0)) + 1.0)
    tol = 1e3 * _EPS * max(scale, 1e-300) * max(k, 1)
    gram, ef = _gram(e), _matvec(e.T, f)
    for _ in range(max_iter):
        wgrad = ef - _matvec(gram, mu)
        free = ~passive & (wgrad > tol)
        if not free.any():
            break
        passive[int(np.argmax(np.where(free, wgrad, -np.inf)))] = True
        while True:
            idx = np.nonzero(passive)[0]
            z = np.zeros(k)
            z[idx] = _solve_spd(gram[np.ix_(idx, idx)], ef[idx])
            neg = passive & (z <= 0.0)
            if not neg.any():
                mu = z
                break
            alpha = float(np.min(mu[neg] / (mu[neg] - z[neg])))
            mu = mu + alpha * (z - mu)
            passive &= mu > tol * 1e-3
            mu[~passive] = 0.0
    return mu


def _projected_gradient(g: np.ndarray, la: np.ndarray, w_inv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(mu1, db1)``: ``mu1 = argmin_{mu >= 0} ||W^-1/2 (g + la mu)||`` and ``db1 = W^-1 (g + la mu1)``."""
    if not la.shape[1]:
        return np.zeros(0), w_inv * g
    s = np.sqrt(w_inv)
    scale = float(np.max(np.abs(s[:, None] * la))) or 1.0
    mu = _nnls(s[:, None] * la / scale, -s * g, 50 * (la.shape[1] + 1)) / scale
    return mu, w_inv * (g + _matvec(la, mu))


def _correction(psi_c: np.ndarray, lc: np.ndarray, w_inv: np.ndarray) -> np.ndarray:
    """The least W-norm step ``db2`` with ``psi_C + l_C^T db2 = 0`` (eq. 13; dependent rows dropped)."""
    if not psi_c.size:
        return np.zeros(w_inv.size)
    a = lc * np.sqrt(w_inv)[None, :]  # l_C^T W^-1/2: db2 = -W^-1/2 a^T (a a^T)^-1 psi_C
    u = _solve_spd(_gram(a.T), -psi_c)
    return np.sqrt(w_inv) * _matvec(a.T, u)


def gradient_projection(
    fun: Callable[..., float],
    x0: ArrayLike,
    args: tuple[Any, ...] = (),
    *,
    jac: Callable[..., ArrayLike] | None = None,
    bounds: Any = None,
    constraints: Sequence[dict[str, Any]] | dict[str, Any] | None = None,
    callback: Callable[[OptimizeResult], object] | None = None,
    hess: Any = None,
    hessp: Any = None,
    **options: Any,
) -> OptimizeResult:
    """Minimize ``fun`` by the seed's gradient projection method (module docstring).

    The signature is SciPy's for a custom method, so ``scipy.optimize.minimize(fun, x0, method=
    gradient_projection, jac=..., constraints=..., bounds=..., options={...})`` calls it directly; it can also be
    called on its own with the options as keyword arguments.

    Parameters
    ----------
    fun : callable
        ``fun(x, *args) -> float``, the cost ``psi0``.
    x0 : array_like
        Initial design (clipped into the bounds).
    args : tuple
        Extra arguments of ``fun`` and ``jac``.
    jac : callable
        ``jac(x, *args) -> array``, the cost gradient (required: the method is first order).
    bounds : sequence of (low, high) pairs or `scipy.optimize.Bounds`, optional
        Box bounds: constraints of the active set, and every trial design is clipped into the box.
    constraints : dict or sequence of dict, optional
        SciPy-style inequalities ``{"type": "ineq", "fun": c, "jac": dc}`` meaning ``c(x) >= 0``.
    callback : callable, optional
        ``callback(intermediate_result)`` after every iteration with an ``OptimizeResult`` (``x``, ``fun``,
        ``nit``, ``constr``); returning ``True`` stops the iteration (status 3).
    hess, hessp : ignored
        Accepted for SciPy's calling convention; the method uses no second derivatives (must be None).
    **options
        :data:`GRADIENT_PROJECTION_OPTIONS` (``tol``, passed by ``minimize(tol=...)``, sets ``gtol`` and
        ``ctol`` unless they are given).

    Returns
    -------
    OptimizeResult
        ``x, fun, nit, nfev, njev, success, status, message, constr, maxcv, multipliers, active,
        projected_gradient_norm, complementarity, kkt_residual, history``. Status 0: the KKT conditions hold
        to ``gtol``/``ctol`` (the only success); 1: iteration limit; 2: no acceptable step at a feasible
        design that is not a KKT point; 3: stopped by the callback; 4: infeasible and no step reduces the
        violation.
    """
    if jac is None or not callable(jac):
        raise ValueError("gradient projection needs the cost gradient: pass jac=callable")
    if hess is not None or hessp is not None:
        raise ValueError("gradient projection uses no Hessian: hess and hessp must be None")
    opts = dict(GRADIENT_PROJECTION_OPTIONS)
    options = dict(options)
    if "tol" in options:
        tol = options.pop("tol")
        if tol is not None:
            options.setdefault("gtol", tol)
            options.setdefault("ctol", tol)
    unknown = set(options) - set(opts)
    if unknown:
        raise ValueError(f"unknown options {sorted(unknown)}; allowed: {sorted(opts)}")
    opts.update(options)
    if opts["step_rule"] not in STEP_RULES:
        raise ValueError(f"step_rule = {opts['step_rule']!r} must be one of {STEP_RULES}")
    seed_rule = opts["step_rule"] == "seed"
    for key in ("eps_active", "max_step", "gtol", "ctol", "xtol", "armijo"):
        v = opts[key]
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
            raise ValueError(f"{key} = {v!r} must be a finite number >= 0")
    if not 0.0 < opts["max_step"]:
        raise ValueError(f"max_step = {opts['max_step']!r} must be > 0")
    if not 0.0 <= opts["armijo"] < 0.5:
        raise ValueError(f"armijo = {opts['armijo']!r} must lie in [0, 0.5)")
    for key in ("maxiter", "max_corrections", "max_cuts"):
        v = opts[key]
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 0:
            raise ValueError(f"{key} = {v!r} must be an integer >= 0")
    if args:
        fun_, jac_ = fun, jac
        fun = lambda x: fun_(x, *args)  # noqa: E731
        jac = lambda x: jac_(x, *args)  # noqa: E731
    x = np.asarray(x0, dtype=float).reshape(-1).copy()
    n = x.size
    if not np.all(np.isfinite(x)):
        raise ValueError(f"x0 = {x.tolist()} must be finite")
    w = np.ones(n) if opts["weights"] is None else np.asarray(opts["weights"], dtype=float).reshape(-1)
    if w.shape != (n,) or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise ValueError("weights must be a positive vector (the diagonal of W) of the design's size")
    w_inv = 1.0 / w
    r = float(opts["reduction"])
    if not 0.0 < r <= 1.0:
        raise ValueError(f"reduction = {r!r} must lie in (0, 1]")
    cons, lb, ub = _constraint_list(constraints, bounds, n)
    gtol, ctol, max_step = float(opts["gtol"]), float(opts["ctol"]), float(opts["max_step"])
    nfev = njev = 0
    history: list[dict[str, Any]] = []
    status, message = 1, "Maximum number of iterations reached (KKT conditions not met)."

    def evaluate(xx: np.ndarray) -> tuple[float, np.ndarray]:
        nonlocal nfev
        nfev += 1
        f0 = float(fun(xx))
        psi = np.concatenate([c[0](xx) for c in cons]) if cons else np.zeros(0)
        if not (math.isfinite(f0) and np.all(np.isfinite(psi))):
            raise FloatingPointError(f"non-finite objective or constraint at x = {xx.tolist()}")
        return f0, psi

    def wnorm(v: np.ndarray) -> float:
        return math.sqrt(_dot(v, w * v))

    def vmax(p: np.ndarray) -> float:
        return float(max(p.max(initial=0.0), 0.0))

    def kkt(g: np.ndarray, lmat: np.ndarray, psi: np.ndarray) -> dict[str, Any]:
        """Multipliers, directions and KKT measures at the current design."""
        active = np.nonzero(psi >= -opts["eps_active"])[0]
        mu_a, db1 = _projected_gradient(g, lmat[active].T, w_inv)
        mu = np.zeros(psi.size)
        mu[active] = mu_a
        comp = float(np.max(mu * np.maximum(-psi, 0.0), initial=0.0))
        pg = wnorm(db1)
        viol = vmax(psi[:m_con])
        return {
            "mu": mu,
            "db1": db1,
            "binding": np.nonzero((mu > 0.0) | (psi > 0.0))[0],
            "pg": pg,
            "comp": comp,
            "viol": viol,
            "ok": viol <= ctol and pg <= gtol and comp <= gtol,
        }

    x = np.clip(x, lb, ub)
    f0, psi = evaluate(x)
    m_con = psi.size
    block_of = (
        np.concatenate([np.full(c[0](x).size, i) for i, c in enumerate(cons)]) if cons else np.zeros(0, int)
    )
    first_row = np.searchsorted(block_of, np.arange(len(cons)))
    max_cuts = int(opts["max_cuts"])
    cuts: list[tuple[int, np.ndarray, float, np.ndarray]] = []  # (constraint, x_t, psi_t, gradient at x_t)
    r_eff = r
    rho = 0.0  # penalty weight of the merit function (module docstring)
    alpha_prev: float | None = None
    s_prev: np.ndarray | None = None
    g_prev: np.ndarray | None = None
    k: dict[str, Any] = {}
    nit = 0

    def gradients(xx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        nonlocal njev
        njev += 1
        gg = np.asarray(jac(xx), dtype=float).reshape(n)
        if not np.all(np.isfinite(gg)):
            raise FloatingPointError(f"non-finite gradient at x = {xx.tolist()}")
        return gg, (np.concatenate([c[1](xx) for c in cons], axis=0) if cons else np.zeros((0, n)))

    def augmented(
        xx: np.ndarray, ps: np.ndarray, lm: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Constraint values, gradients and owners: the constraints, then the cuts still epsilon-active."""
        # a cut is a linearization of one branch of its constraint, never more violated than the constraint
        lin = [min(c[2] + _dot(c[3], xx - c[1]), float(ps[c[0]])) for c in cuts]
        keep = [i for i, v in enumerate(lin) if v >= -opts["eps_active"]]
        cuts[:] = [cuts[i] for i in keep]
        vals = np.concatenate([ps, [lin[i] for i in keep]])
        rows = np.vstack([lm, *[c[3][None, :] for c in cuts]]) if cuts else lm
        owner = np.concatenate([np.arange(m_con), [c[0] for c in cuts]]).astype(int)
        return vals, rows, owner

    def measures(gg: np.ndarray, ps: np.ndarray, lm: np.ndarray, own: np.ndarray) -> dict[str, Any]:
        kk = kkt(gg, lm, ps)
        mu = np.zeros(m_con)
        np.add.at(mu, own, kk["mu"])
        kk["mu_constraints"] = mu
        return kk

    g, lmat = np.zeros(n), np.zeros((0, n))
    for nit in range(1, int(opts["maxiter"]) + 1):
        g, lmat = gradients(x)
        violation = vmax(psi)
        infeasible = violation > ctol
        accepted = False
        for attempt in range(max_cuts + 1):
            psi_a, lmat_a, owner = augmented(x, psi, lmat)
            k = measures(g, psi_a, lmat_a, owner)
            db1, binding = k["db1"], k["binding"]
            if attempt == 0:
                history.append(
                    {
                        "nit": nit,
                        "x": x.copy(),
                        "fun": f0,
                        "max_violation": violation,
                        "projected_gradient_norm": k["pg"],
                        "complementarity": k["comp"],
                        "reduction": r_eff,
                        "active": sorted({int(owner[i]) for i in binding}),
                        "cuts": len(cuts),
                    }
                )
            if k["ok"] and not infeasible:
                break
            floor = 1e-3 * ctol  # violations and slacks below it are left alone (the merit ignores them)
            psi_b = psi_a[binding]
            db2 = _correction(np.where(np.abs(psi_b) <= floor, 0.0, psi_b), lmat_a[binding], w_inv)
            norm_db1 = k["pg"]
            slope = _dot(g, db1)  # = ||db1||_W^2 >= 0
            # -- trial step length eta along -db1 ----------------------------------------------------------
            if norm_db1 <= 0.0:
                eta = 0.0
            elif seed_rule:
                eta = (
                    r_eff * abs(f0) / slope
                    if f0 != 0.0 and slope > 1e-300
                    else r_eff * max_step / norm_db1  # eq. (12) undefined at zero cost
                )
            else:
                eta = max_step / norm_db1 if alpha_prev is None else 4.0 * alpha_prev
                if s_prev is not None and g_prev is not None:
                    sy = _dot(s_prev, g - g_prev)
                    if sy > 0.0:
                        eta = _dot(s_prev, w * s_prev) / sy
            eta = min(eta, max_step / norm_db1) if norm_db1 > 0.0 else 0.0
            # ratio test: stop where a linearized inactive constraint would be crossed
            if eta > 0.0 and psi_a.size:
                rate = _matvec(lmat_a, -db1)
                base = psi_a + _matvec(lmat_a, db2)
                block = (rate > 1e-14 * (1.0 + np.abs(psi_a))) & (psi_a < 0.0)
                block[binding] = False
                if block.any():
                    eta = min(eta, float(np.min(np.maximum(-base[block], 0.0) / rate[block])))
            full = -eta * db1 + db2
            full_norm = wnorm(full)
            scale = 1.0
            if full_norm > max_step:
                scale = max_step / full_norm
                full *= scale
                full_norm = max_step
            x_scale = 1.0 + wnorm(x)
            rho = max(rho, 2.0 * float(k["mu_constraints"].max(initial=0.0)))
            merit0 = f0 + rho * float(np.maximum(psi - floor, 0.0).sum())
            t = 1.0
            candidate: tuple[np.ndarray, np.ndarray] | None = None
            while full_norm > 0.0 and (t == 1.0 or t * full_norm > opts["xtol"] * x_scale):
                x_new = np.clip(x + t * full, lb, ub)
                f_new, psi_new = evaluate(x_new)
                if vmax(psi_new) > ctol:  # the linearization missed: a candidate for a cut
                    candidate = (x_new, psi_new)
                for _ in range(int(opts["max_corrections"])):  # chord corrections of violated constraints
                    viol_idx = np.nonzero(psi_new > 0.0)[0]
                    if not viol_idx.size or vmax(psi_new) <= ctol:
                        break
                    keep = np.union1d(viol_idx, [i for i in binding if i < m_con]).astype(int)
                    x_c = np.clip(x_new + _correction(psi_new[keep], lmat[keep], w_inv), lb, ub)
                    f_c, psi_c = evaluate(x_c)
                    if vmax(psi_c) >= vmax(psi_new):
                        break
                    x_new, f_new, psi_new = x_c, f_c, psi_c
                v_new = vmax(psi_new)
                if infeasible:
                    ok = v_new <= max(ctol, (1.0 - 0.5 * t) * violation)
                else:
                    # Armijo on the exact-penalty merit f + rho sum(max(psi, 0)) (rho > multipliers), so
                    # that neither the correction of a violation within ctol nor a step into it cycles
                    decrease = opts["armijo"] * t * scale * eta * slope
                    rounding = 8.0 * _EPS * (1.0 + abs(f0))
                    merit_new = f_new + rho * float(np.maximum(psi_new - floor, 0.0).sum())
                    ok = v_new <= ctol and merit_new <= merit0 - decrease + rounding
                if ok:
                    accepted = True
                    break
                t *= 0.5
            if accepted or candidate is None or len(cuts) >= max_cuts:
                break
            # the linearization misses a constraint along the step (a kink, e.g. a min over branches, or
            # strong curvature): add the violated constraint's linearization at the nearest violating trial
            x_t, psi_t = candidate
            j = int(np.argmax(psi_t))
            b = int(block_of[j])
            rows_t = np.asarray(cons[b][1](x_t), dtype=float)
            cuts.append((j, x_t.copy(), float(psi_t[j]), rows_t[j - first_row[b]].copy()))
        if k.get("ok") and not infeasible and not accepted:
            status, message = 0, "Converged: KKT conditions hold (projected gradient, complementarity, "
            message += "feasibility within tolerance; multipliers >= 0)"
            message += f", with {len(cuts)} linearization(s) from nearby points." if cuts else "."
            break
        if not accepted:
            if infeasible:
                status = 4
                message = f"Stopped: constraint violated by {violation:.3g} > ctol and no step reduces the violation."
            else:
                status = 2
                message = (
                    "Stopped: no acceptable step longer than xtol reduces the cost, but the KKT conditions "
                    f"do not hold (projected-gradient norm {k['pg']:.3g}, complementarity {k['comp']:.3g}, "
                    f"gtol {gtol:g})."
                )
                if seed_rule:
                    message += (
                        f" The seed's step rule asks for a cost reduction r |f| = {r_eff * abs(f0):.3g} per "
                        "iteration, which presumes min f near 0; step_rule='armijo' does not."
                    )
            break
        s_prev, g_prev = x_new - x, g
        alpha_prev = t * scale * eta if eta > 0.0 else alpha_prev
        x, f0, psi = x_new, f_new, psi_new
        if seed_rule:
            r_eff = r_eff * t if t < 1.0 else min(r, 1.5 * r_eff)
        if callback is not None and callback(OptimizeResult(x=x.copy(), fun=f0, nit=nit, constr=-psi)):
            status, message = 3, "Stopped by the callback."
            break
    if status in (1, 3):  # the KKT measures of the returned design
        g, lmat = gradients(x)
        psi_a, lmat_a, owner = augmented(x, psi, lmat)
        k = measures(g, psi_a, lmat_a, owner)
        if status == 1 and k["ok"]:
            status, message = 0, "Converged: KKT conditions hold at the last iterate."
    viol = vmax(psi)
    return OptimizeResult(
        x=x,
        fun=f0,
        nit=nit,
        nfev=nfev,
        njev=njev,
        success=status == 0,
        status=status,
        message=message,
        constr=-psi,
        maxcv=viol,
        multipliers=k.get("mu_constraints", np.zeros(psi.size)),
        active=np.nonzero(psi >= -ctol)[0],
        projected_gradient_norm=float(k.get("pg", math.nan)),
        complementarity=float(k.get("comp", math.nan)),
        kkt_residual=float(max(k.get("pg", math.nan), k.get("comp", math.nan), viol)),
        history=history,
    )
