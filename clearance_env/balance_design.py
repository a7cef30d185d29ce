r"""Counterweights for balancing: the ``balance`` design method (full force balance, optimal balance).

The design vector is that of a :class:`clearance_env.robust.mechanism_file.CounterweightSpace` (one component per
free field of a list of counterweights on any bodies). Two kinds:

``kind = "full-force"`` (:func:`full_force_design`, four-bar only)
    The Berkof-Lowen conditions (BL) of :mod:`clearance_env.balancing` fix the first mass moment
    ``D = m p`` (complex, body frame, about the body's first joint) that the crank's and the rocker's
    counterweight must add. A counterweight of mass ``m`` then sits at ``p = D / m``, i.e. at
    ``(a, b) = (Re D / m - c_x, Im D / m - c_y)`` from the body's centre of mass ``c``. Each bound
    ``lo <= a <= hi`` (and ``b``, and the mass bounds) is an interval of ``u = 1 / m``; the balance is possible
    within the bounds iff the intervals intersect. Of the feasible masses the method takes the one that
    minimizes the counterweight's inertia cost ``J = m (a^2 + b^2) + m l_ref^2`` (the ``"mass-and-inertia"``
    objective): ``J(m) = |D|^2 / m - 2 D . c + m (|c|^2 + l_ref^2)`` is convex in ``m > 0`` with its minimum at
    ``m* = |D| / sqrt(|c|^2 + l_ref^2)``, clipped to the feasible interval. A ``ValueError`` names the two bounds
    that cannot hold together when the intersection is empty. The other counterweights of the space (e.g. on
    the coupler) keep their fixed values or the values given as ``others``.

``kind = "optimal"`` (:func:`optimal_balance`, any mechanism)
    Minimizes the weighted normalized balancing objective

    .. math:: \Phi(x) = w_F (F_{rms}/F_{rms,0})^2 + w_M (M_{rms}/M_{rms,0})^2 + w_T (\tau_{rms}/\tau_{rms,0})^2

    over the box of the space, with ``F_rms`` the RMS shaking force, ``M_rms`` the RMS shaking moment about O2,
    ``tau_rms`` the RMS deviation of the driving torque from its mean over the revolution (a smooth measure of
    its fluctuation; the peak-to-peak fluctuation is reported as well), and the subscript 0 the bare mechanism
    (no counterweights). At constant crank speed and without gravity every term scales with ``omega^2``, so
    ``Phi`` does not depend on the speed: one speed (the scenario's) serves the whole envelope. Solver: SciPy's
    L-BFGS-B from a few deterministic starts (the box centre and scrambled Sobol points of a fixed seed), the
    best kept. Why not the package's gradient projection (:func:`clearance_env.optimize.gradient_projection`):
    it exists for nonlinear inequality constraints (the Haines chart); here there are only box bounds, which
    L-BFGS-B handles directly, and ``Phi`` is smooth (the shaking force is linear in the counterweights' masses
    and first moments, so ``F_rms^2`` is a quadratic of those).

Samples: ``n_angles`` equally spaced crank angles over one revolution (RMS = mean over the revolution).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import minimize
from scipy.stats import qmc

from .balancing import BalancingQuantities, balancing_quantities
from .mechanism.analysis import nominal_solution
from .params import Counterweight, FourBar

__all__ = [
    "BALANCE_KINDS",
    "BalanceResult",
    "BalanceWeights",
    "balance_design",
    "balance_objective",
    "full_force_design",
    "optimal_balance",
    "torque_rms_fluctuation",
]

BALANCE_KINDS = ("full-force", "optimal")
DEFAULT_ANGLES = 360


@dataclass(frozen=True)
class BalanceWeights:
    """Weights [-] of the normalized balancing objective (module docstring); each >= 0, not all zero."""

    force: float = 1.0
    """w_F, on (F_rms / F_rms,0)^2."""
    moment: float = 0.0
    """w_M, on (M_rms / M_rms,0)^2."""
    torque: float = 0.0
    """w_T, on (tau_rms / tau_rms,0)^2."""

    def __post_init__(self) -> None:
        for name in ("force", "moment", "torque"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"BalanceWeights.{name} = {v!r} must be a finite number >= 0")
        if self.force + self.moment + self.torque <= 0.0:
            raise ValueError("BalanceWeights: at least one of force, moment, torque must be > 0")


@dataclass(frozen=True)
class BalanceResult:
    """A balancing design and its figures."""

    kind: str
    design: tuple[float, ...]
    """The space's design vector."""
    names: tuple[str, ...]
    counterweights: tuple[Counterweight, ...]
    """Every counterweight of the space at the design."""
    objective: float
    """Phi of :func:`balance_objective` with the weights used (full-force: force weight 1)."""
    quantities: BalancingQuantities
    """Balancing figures at the design (scenario speed)."""
    reference: BalancingQuantities
    """The same for the bare mechanism."""
    inertia_cost: float
    """J [kg m^2] of the designed counterweights (``CounterweightSpace.objective``, "mass-and-inertia")."""
    details: dict[str, Any] = field(default_factory=dict)


def _theta(n_angles: int) -> np.ndarray:
    n = int(n_angles)
    if n != n_angles or n < 8:
        raise ValueError(f"n_angles = {n_angles!r} must be an integer >= 8")
    return np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)


def torque_rms_fluctuation(driving_torque: ArrayLike) -> float:
    """RMS deviation of the driving torque from its mean over the samples [N m]."""
    t = np.asarray(driving_torque, dtype=float)
    return float(np.sqrt(np.mean((t - t.mean()) ** 2)))


def _figures(mechanism: Any, omega: float, theta: np.ndarray, cws: Sequence[Counterweight]) -> tuple:
    sol = nominal_solution(mechanism, omega, theta, counterweights=tuple(cws))
    q = balancing_quantities(
        omega, sol.shaking_force, sol.shaking_moment, sol.driving_torque, sol.joint_forces
    )
    return q, torque_rms_fluctuation(sol.driving_torque)


def balance_objective(
    mechanism: Any,
    omega: float,
    counterweights: Sequence[Counterweight],
    weights: BalanceWeights = BalanceWeights(),
    *,
    n_angles: int = DEFAULT_ANGLES,
    reference: tuple[BalancingQuantities, float] | None = None,
) -> float:
    """Phi (module docstring) of ``mechanism`` with ``counterweights`` at crank speed ``omega`` [rad/s]."""
    theta = _theta(n_angles)
    ref = _figures(mechanism, omega, theta, ()) if reference is None else reference
    q, t_rms = _figures(mechanism, omega, theta, counterweights)
    return _phi(q, t_rms, ref, weights)


def _phi(
    q: BalancingQuantities, t_rms: float, ref: tuple[BalancingQuantities, float], w: BalanceWeights
) -> float:
    r, r_t = ref
    out = 0.0
    for weight, value, base in (
        (w.force, q.shaking_force_rms, r.shaking_force_rms),
        (w.moment, q.shaking_moment_rms, r.shaking_moment_rms),
        (w.torque, t_rms, r_t),
    ):
        if weight > 0.0:
            if not base > 0.0:
                raise ValueError(
                    "the bare mechanism has a zero reference for a weighted term; set its weight to 0"
                )
            out += weight * (value / base) ** 2
    return float(out)


def _mass_interval(label: str, d: complex, c: tuple[float, float], entry: Any) -> tuple[float, float]:
    """Feasible masses of a counterweight with first moment ``d`` about its body's first joint (docstring)."""
    # u = 1 / m; every bound is an interval of u; collect (value, bound text) for lower and upper ends
    lows: list[tuple[float, str]] = [(0.0, f"{label}.mass > 0")]
    highs: list[tuple[float, str]] = [(math.inf, "")]
    m_lo, m_hi = entry.mass
    if m_hi <= 0.0:
        raise ValueError(f"{label}.mass = {list(entry.mass)} must allow a mass > 0 for the balance")
    lows.append((1.0 / m_hi, f"{label}.mass <= {m_hi:g} kg"))
    if m_lo > 0.0:
        highs.append((1.0 / m_lo, f"{label}.mass >= {m_lo:g} kg"))
    for name, dv, cv, (lo, hi) in (("a", d.real, c[0], entry.a), ("b", d.imag, c[1], entry.b)):
        # p = dv * u must lie in [lo + cv, hi + cv]
        plo, phi = lo + cv, hi + cv
        if abs(dv) < 1e-300:
            if not plo <= 0.0 <= phi:
                raise ValueError(
                    f"{label}.{name} = [{lo:g}, {hi:g}] m: the balance needs {label}.{name} = {-cv:.6g} m "
                    "(no first moment across that axis), outside the bound"
                )
            continue
        if dv > 0.0:
            lows.append((plo / dv, f"{label}.{name} >= {lo:g} m"))
            highs.append((phi / dv, f"{label}.{name} <= {hi:g} m"))
        else:
            lows.append((phi / dv, f"{label}.{name} <= {hi:g} m"))
            highs.append((plo / dv, f"{label}.{name} >= {lo:g} m"))
    u_lo, why_lo = max(lows, key=lambda t: t[0])
    u_hi, why_hi = min(highs, key=lambda t: t[0])
    if not u_lo < u_hi * (1.0 + 1e-12) or u_hi <= 0.0:
        raise ValueError(
            f"the full force balance cannot be met within the bounds: the {label} counterweight needs a first "
            f"mass moment of {abs(d):.4g} kg m (at {math.degrees(math.atan2(d.imag, d.real)):.1f} deg in the "
            f"{label} frame), and the bounds {why_lo} and {why_hi} cannot both hold"
        )
    return (1.0 / u_hi if u_hi < math.inf else 0.0), 1.0 / u_lo if u_lo > 0.0 else math.inf


def full_force_design(
    fourbar: FourBar,
    space: Any,
    others: ArrayLike | None = None,
    *,
    reference_length: float | None = None,
) -> tuple[np.ndarray, dict[str, Any]]:
    """The design vector of ``space`` that meets the Berkof-Lowen conditions (module docstring).

    Parameters
    ----------
    fourbar : the four-bar.
    space : CounterweightSpace with exactly one entry on the crank and one on the rocker (fixed or free) and any
        entries on the coupler.
    others : values of the free components of the coupler entries, in the space's order; default their lower
        bounds.
    reference_length : l_ref [m] of the inertia cost; default ``coupler_length / 2``.

    Returns
    -------
    The design vector and details (the required first moments and feasible mass intervals).
    """
    from .balancing import lumped_bodies

    if not isinstance(fourbar, FourBar):
        raise ValueError(f"mechanism = {type(fourbar).__name__}: the full force balance is for a four-bar")
    bodies = [e.body for e in space.entries]
    for body in ("crank", "rocker"):
        if bodies.count(body) != 1:
            raise ValueError(
                f"[[counterweight]]: the full force balance needs exactly one counterweight on the {body}, "
                f"got {bodies.count(body)}"
            )
    if "slider" in bodies:
        raise ValueError("[[counterweight]]: a four-bar has no slider")
    l_ref = 0.5 * fourbar.coupler_length if reference_length is None else float(reference_length)
    variables = space.variables
    x = np.array([v.bounds[0] for v in variables], dtype=float)
    coupler_idx = [k for k, v in enumerate(variables) if v.body == "coupler"]
    if others is not None:
        o = np.asarray(others, dtype=float).reshape(-1)
        if o.shape != (len(coupler_idx),) or not np.all(np.isfinite(o)):
            raise ValueError(
                f"others = {o.tolist()} must be {len(coupler_idx)} finite values (the coupler's)"
            )
        x[coupler_idx] = o
    coupler_cws = [
        c for c, e in zip(space.counterweights(x), space.entries, strict=True) if e.body == "coupler"
    ]
    crank, coupler, rocker = lumped_bodies(fourbar, coupler_cws)
    l2, l3, l4 = fourbar.crank_length, fourbar.coupler_length, fourbar.rocker_length
    c3 = complex(coupler.com_x, coupler.com_y)
    need = {
        "crank": -coupler.mass * l2 * (1.0 - c3 / l3) - crank.mass * complex(crank.com_x, crank.com_y),
        "rocker": -coupler.mass * c3 * l4 / l3 - rocker.mass * complex(rocker.com_x, rocker.com_y),
    }
    own = {"crank": fourbar.crank_com, "rocker": fourbar.rocker_com}
    details: dict[str, Any] = {}
    for i, e in enumerate(space.entries):
        if e.body not in need:
            continue
        d, c = need[e.body], own[e.body]
        m_min, m_max = _mass_interval(e.body, d, c, e)
        m_star = abs(d) / math.sqrt(c[0] ** 2 + c[1] ** 2 + l_ref**2)
        m = min(max(m_star, m_min), m_max)
        values = {"mass": m, "a": d.real / m - c[0], "b": d.imag / m - c[1]}
        for k, v in enumerate(variables):
            if v.entry == i:
                x[k] = min(max(values[v.field], v.bounds[0]), v.bounds[1])  # clip round-off only
        for f in ("a", "b"):  # a fixed a or b must agree with the balance (checked by the intervals)
            lo, hi = getattr(e, f)
            if lo == hi and abs(values[f] - lo) > 1e-9 * max(1.0, abs(lo)):
                raise ValueError(f"{e.body}.{f} = {lo:g} m is fixed but the balance needs {values[f]:.6g} m")
        details[e.body] = {
            "first_moment": [d.real, d.imag],
            "mass_interval": [m_min, m_max],
            "mass": m,
        }
    return x, details


def optimal_balance(
    mechanism: Any,
    omega: float,
    space: Any,
    weights: BalanceWeights = BalanceWeights(),
    *,
    n_angles: int = DEFAULT_ANGLES,
    starts: int = 5,
    seed: int = 0,
) -> tuple[np.ndarray, dict[str, Any]]:
    """Minimize Phi over the box of ``space`` (module docstring). Returns the design and solver details."""
    if space.size == 0:
        raise ValueError("[[counterweight]]: the optimal balance needs at least one free design variable")
    s = int(starts)
    if s != starts or s < 1:
        raise ValueError(f"starts = {starts!r} must be an integer >= 1")
    theta = _theta(n_angles)
    ref = _figures(mechanism, omega, theta, ())
    lo, hi = space.lower, space.upper

    def phi(x: np.ndarray) -> float:
        q, t_rms = _figures(mechanism, omega, theta, space.counterweights(np.clip(x, lo, hi)))
        return _phi(q, t_rms, ref, weights)

    points = [0.5 * (lo + hi)]
    if s > 1:
        sobol = qmc.Sobol(d=space.size, scramble=True, seed=seed).random(s - 1)
        points += [lo + u * (hi - lo) for u in sobol]
    best = None
    runs = []
    for x0 in points:
        r = minimize(
            phi,
            x0,
            method="L-BFGS-B",
            bounds=list(zip(lo, hi, strict=True)),
            options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 500},
        )
        runs.append(
            {"start": x0.tolist(), "objective": float(r.fun), "nfev": int(r.nfev), "message": str(r.message)}
        )
        if best is None or r.fun < best.fun:
            best = r
    assert best is not None
    return np.clip(best.x, lo, hi), {"runs": runs, "solver": "scipy L-BFGS-B"}


def balance_design(
    mechanism: Any,
    omega: float,
    space: Any,
    kind: str = "optimal",
    weights: BalanceWeights | None = None,
    *,
    others: ArrayLike | None = None,
    n_angles: int = DEFAULT_ANGLES,
    starts: int = 5,
) -> BalanceResult:
    """The ``balance`` design method: ``kind`` ``"full-force"`` or ``"optimal"`` (module docstring)."""
    if kind not in BALANCE_KINDS:
        raise ValueError(f"kind = {kind!r} must be one of {', '.join(BALANCE_KINDS)}")
    w = BalanceWeights() if weights is None else weights
    if kind == "full-force":
        if weights is not None and (weights.moment > 0 or weights.torque > 0):
            raise ValueError("weights: the full-force balance has no moment or torque weight (use 'optimal')")
        x, details = full_force_design(mechanism, space, others)
    else:
        x, details = optimal_balance(mechanism, omega, space, w, n_angles=n_angles, starts=starts)
    theta = _theta(n_angles)
    ref = _figures(mechanism, omega, theta, ())
    cws = space.counterweights(x)
    q, t_rms = _figures(mechanism, omega, theta, cws)
    details["torque_rms_fluctuation"] = t_rms
    details["reference_torque_rms_fluctuation"] = ref[1]
    return BalanceResult(
        kind=kind,
        design=tuple(float(v) for v in x),
        names=space.names,
        counterweights=cws,
        objective=_phi(q, t_rms, ref, w),
        quantities=q,
        reference=ref[0],
        inertia_cost=space.objective(x, "mass-and-inertia", 0.5 * mechanism.coupler_length),
        details=details,
    )
