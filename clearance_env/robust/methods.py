r"""Robust counterweight design: minimize J subject to the robust requirement over an envelope (docs:
robust-design).

Problem::

    min_x J(x)   s.t.   w(x) = min_{p in envelope points} contact_margin_p(x) >= r,   x in the design box,

``J`` the problem's objective (``"mass-and-inertia"``: ``Y0 + m l_ref^2``; ``"seed"``: ``Y0``, seed eq. 4),
``r`` the
requirement's ``min_force_ratio`` and ``w`` the worst margin of
:func:`clearance_env.robust.envelope.evaluate_envelope`.

Methods (``robust_design(method=...)``):

* ``"seed-chart"`` (the reference): the seed's gradient projection
  (:func:`clearance_env.optimize.gradient_projection`)
  on Haines' rigid chart, constraint ``f(h1, h2) - h3 >= M`` with the seed's margin ``M = 1.4`` (eq. 33),
  evaluated
  at the envelope's largest clearance (``h1 ~ e^(-1/3)``: the worst clearance for the chart); no simulation.
* ``"seed-chart-slsqp"``: SciPy SLSQP on the same problem.
* ``"compliant-chart"`` / ``"compliant-chart-slsqp"``: gradient projection / SLSQP on the compliant chart's
  physical margin ``h1 / h1*(h3, h2; Pi, zeta) - 1 >= options["margin"]`` (default 0.25) over the envelope
  corners and centre (:class:`clearance_env.robust.chart.EnvelopeChartConstraint` with
  :class:`clearance_env.robust.chart.CompliantPhysicalMargin`: Pi and zeta depend on omega, the clearance and
  the stiffness, so no corner is dropped); Kelvin-Voigt envelopes only.
* ``"envelope-chart"`` / ``"envelope-chart-slsqp"``: the same generic method with the chart named by
  ``options["chart"]`` (default ``"rigid-physical"``: ``h1 / h1* - 1 >= options["margin"]``, default 0.25).
* ``"multi-fidelity"``: chart -> simulator -> verification. (1) The chart gives a one-parameter family of
  designs,
  ``x*(M)`` = the lightest design whose chart margin over the envelope (``options["chart"]``, default
  ``"rigid-physical"``; ``"simulated-flypast"``: the simulated flypast's margin, see
  :mod:`clearance_env.robust.chart`) is >= M (SLSQP, warm-started). (2) The simulator
  ``options["refine_fidelity"]``
  (default
  ``"flexible"``) calibrates M: the first feasible design up the ladder ``options["ladder"]`` (0.25, 0.5,
  1, 2, 4,
  8; the simulated-flypast chart's own default ladder 0, 0.05, 0.1, 0.25, 0.5, 1), then
  ``options["bisections"]`` (3) bisections. Feasibility is a binary test: at the onset of a dynamic
  (flypast) loss the margin jumps from about 0 to the quasi-static value, so a model-based local method
  (COBYLA,
  measured) stalls on the cliff, while bisection does not care. A margin the chart cannot design (its SLSQP
  meets a flypast outside the chart's table, e.g. the compliant chart's Pi < 2: a ValueError) gives no
  candidate and counts as infeasible; the stages record it (``{"stage": "chart", "chart_margin": M,
  "no_design": message}``). (3) A compass (pattern) search in the unit box
  from the calibrated design accepts only feasible moves that lower J (initial step ``options["step"]`` 0.1,
  halved down to ``options["min_step"]``). (4) The flexible verification
  (:func:`clearance_env.robust.verify.verify_design`, ``options["verify_options"]``); when it fails, *repair*:
  each failing dip (a band of neighbouring failing speeds on one clearance and stiffness; at most 6)
  becomes a **dip constraint** (:class:`DipConstraint`), the enforced requirement rises by
  ``options["repair_step"]`` (0.02: it covers the gap between the search's 4-revolution margin and the
  verification's steady one, 0.005 measured in the dip at 89.56 rad/s of ``examples/paper.toml``; a step of
  0.05 left no chart-family design feasible after 4 repairs there), and (2)-(4) are redone, at most
  ``options["max_repairs"]`` (6) times;
  the result says so when the last design still fails. A dip constraint is not a fixed point but

      w_dip(x) = min_{omega in [omega_c - h, omega_c + h]} contact_margin(x; omega, e_dip, k_dip) >= r,

  the minimum over an omega window at the dip's clearance and stiffness, found for every design by a
  golden-section search of the window (:func:`dip_minima`, the verification's refinement
  :func:`clearance_env.robust.verify.golden_section`) to ``options["dip_tolerance"]`` (0.05 rad/s): the dip
  is a link mode meeting a crank harmonic, ``n omega = omega_r(x)``, and moves in omega when the design
  changes the mode, so a fixed point falls beside it. Half-width ``h``: ``options["dip_window"]`` [rad/s],
  or by default :data:`DIP_WINDOW_STEPS` (1.5) local steps of the verification's dense pass (the dip's
  minimum lies within one step of the failing dense speed, and half a step more lets it move; 2.7 rad/s at
  90 rad/s on the paper envelope). Neighbouring failing speeds of one line (a band) share one window, from
  the lowest - h to the highest + h. A new dip inside the window of a constraint on the same line widens
  that window. ``options["dip_lines"] = "every-stiffness"`` (default ``"failing"``) opens each new window on
  every extreme stiffness of the envelope at its clearance as well, for dips that move little with the
  contact stiffness (a linkage mode's). When a repair leaves no chart margin of the ladder feasible, the loop
  stops with the last verified design, or, ``options["restore"] = True``, restores feasibility from it
  (:func:`_restore`: a compass search lowering the graded shortfall of :func:`_shortfall` on complete
  evaluations) and runs (3)-(4) from the restored design. The search screens the dip constraints first (they
  are the ones the last design failed), then the envelope's points; every window simulation counts in
  ``budget`` (about 12 a window and design). The loop's verifications screen (``stop_at_failure=True``): a
  design that fails stops at the first failing chunk of the dense pass, a design that passes it gets the full
  refinement, so the returned verification of a passing design is complete.
* ``"cma-es"`` (``cma``), ``"tpe"`` (Optuna's TPE), ``"random"``: black-box searches at ``fidelity`` at the
  same
  budget of simulator calls. Constraint handling: CMA-ES minimizes the penalized ``J / J_box + rho max(0, r
  - w)``
  (``J_box`` the largest J in the box, ``rho = options["penalty"]``, default 10); TPE passes ``r - w`` as
  Optuna's
  ``constraints_func`` (feasible when <= 0); random search keeps the lightest feasible design. All three
  return
  the lightest *feasible* design seen, or the one with the smallest shortfall when none was feasible.

Every result is a :class:`scipy.optimize.OptimizeResult` with ``x, fun (J), nit, nfev, success, status,
message,
history, simulator_calls`` (by fidelity, ``"chart"`` counting h-parameter evaluations), ``wall_time_s``,
``method``, ``worst_margin`` (at the method's own fidelity; the chart margin for chart methods) and, for
``"multi-fidelity"``, ``verification``, ``stages``, ``dip_constraints`` and ``search_workers`` (``workers``;
``runs``, the search's simulations run in worker processes, and ``used``, those of them the serial order asked
for: ``runs - used`` ran ahead in vain; both 0 with one worker). ``budget`` counts simulator
calls (the refinement's for ``"multi-fidelity"``, the verification not included); chart methods take no
simulator budget. Deterministic for a given ``seed``.

Worker processes of ``"multi-fidelity"``: ``options["workers"]`` (default: the ``workers`` of
``verify_options`` when given, else 1) runs the search's simulations in that many processes
(:class:`EnvelopeSearch` ``workers``), shared with the verifications when their ``workers`` is the same.
Each evaluation runs ahead the simulations its serial order will probably ask for (the rest of a
golden-section batch of the dip windows, after the last batch the envelope's points, the omega line's
samples) and takes their results in that order, one at a time; a screening drops what ran past its first
failing point. The design, history, stages and simulator calls do not depend on ``workers``: the serial order
decides what runs and counts, and a simulation gives the same numbers in any process.
"""

from __future__ import annotations

import importlib
import itertools
import math
import time
from collections import Counter
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import OptimizeResult

from .._validate import require_integer, require_positive
from ..design import CounterweightProblem
from .chart import EnvelopeChartConstraint, chart_margin
from .envelope import (
    EnvelopeEvaluation,
    EnvelopePoint,
    Lookahead,
    OperatingEnvelope,
    PointResult,
    RobustRequirement,
    envelope_points,
    evaluate_envelope,
    evaluate_point,
)
from .verify import _GOLD, golden_section, verify_design, worker_pool

__all__ = [
    "DIP_TOLERANCE",
    "DIP_WINDOW_STEPS",
    "METHODS",
    "SEED_DESIGN_MARGIN",
    "DipConstraint",
    "EnvelopeSearch",
    "dip_minima",
    "robust_design",
]

SEED_DESIGN_MARGIN = 1.4
"""The seed's largest design margin M (its Table 2, eq. 33)."""
X0_UNIT = (-1.0 / 3.0, 0.0, 0.0)
"""Default initial design of the chart methods in the unit box of the bounds (the seed gives none): the mass
at one third of its range, the arms at the centre of theirs (for the default box, mass [0, 0.3] kg: (0.1, 0,
0)). A start point always comes from the bounds, so every box has a feasible start."""

METHODS = (
    "seed-chart",
    "seed-chart-slsqp",
    "compliant-chart",
    "compliant-chart-slsqp",
    "envelope-chart",
    "envelope-chart-slsqp",
    "multi-fidelity",
    "cma-es",
    "tpe",
    "random",
)
"""Names accepted by :func:`robust_design`."""

_EVAL_KEYS = ("omega_samples", "revolutions", "transient_revolutions", "simulation_options")


DIP_WINDOW_STEPS = 1.5
"""Half-width of a dip constraint's omega window in local steps of the verification's dense pass
(``relative_step x omega``; :class:`DipConstraint`)."""
DIP_TOLERANCE = 0.05
"""Length [rad/s] to which a dip constraint's window minimization narrows its bracket."""

DIP_LINES = ("failing", "every-stiffness")
"""Lines a repaired dip constrains (``options["dip_lines"]``): the failing point's (clearance, stiffness) line
only, or that clearance at every extreme stiffness of the envelope."""


@dataclass(frozen=True)
class DipConstraint:
    r"""A repaired dip: the smallest contact margin of a design over an omega window at one clearance and
    stiffness,

    .. math:: w_\text{dip}(x) = \min_{\omega \in [\omega_c - h,\ \omega_c + h] \cap [\omega_{lo},
        \omega_{hi}]} \text{contact\_margin}(x; \omega, e, k) \ \ge\ r,

    found for each design by golden-section search on the window (:func:`dip_minima`, the refinement of
    :func:`clearance_env.robust.verify.golden_section`) to ``tolerance``.

    Why a window and not a point: the dip is a link bending mode meeting a crank harmonic, ``n omega =
    omega_r(x)`` (:mod:`clearance_env.robust.campbell`); the mode's frequency depends on the counterweight, so
    the dip's speed moves with the design (about 1 rad/s between successive designs of the paper envelope)
    and a fixed point falls beside it. The dip is about ``2 zeta omega`` wide (1.8 rad/s at 90 rad/s for the
    preset's zeta = 1 %); a window of half-width ``h`` = 1.5 local steps of the dense pass
    (:data:`DIP_WINDOW_STEPS`; 2.7 rad/s at 90 rad/s) holds the dip's minimum (it lies between the failing
    speed's two grid neighbours, one step either side: the verification's own refinement bracket) plus half
    a step of travel. Golden section assumes one minimum in the window: the window is narrower than the gap
    between crossings of one mode with neighbouring harmonics (``omega / n`` = 5.3 rad/s at 90 rad/s, n = 17);
    a second dip inside it that the search misses is found by the next verification.
    """

    omega: float
    """Centre of the window [rad/s] (the failing speed of the verification)."""
    clearance: float
    """Radial clearance [m] of the dip."""
    stiffness: float
    """Contact stiffness of the dip (the envelope's unit)."""
    half_width: float
    """Half-width h [rad/s] of the window, > 0."""
    tolerance: float = DIP_TOLERANCE
    """Bracket length [rad/s] at which the golden-section search stops, in (0, 2 h]."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        for name in ("omega", "clearance", "stiffness", "half_width", "tolerance"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise ValueError(f"{own}.{name} = {v!r} must be a positive finite number")
            object.__setattr__(self, name, require_positive(f"{own}.{name}", v))
        if self.tolerance > 2.0 * self.half_width:
            raise ValueError(
                f"{own}.tolerance = {self.tolerance!r} must be a number in (0, 2 half_width = "
                f"{2 * self.half_width:g}]"
            )

    def window(self, envelope: OperatingEnvelope) -> tuple[float, float]:
        """The window [rad/s] inside the envelope's speed range."""
        lo = max(envelope.omega[0], self.omega - self.half_width)
        hi = min(envelope.omega[1], self.omega + self.half_width)
        return (lo, hi) if hi >= lo else (envelope.omega[0], envelope.omega[0])

    def at(self, omega: float) -> EnvelopePoint:
        """The envelope point of the dip's line at ``omega``."""
        return EnvelopePoint(float(omega), self.clearance, self.stiffness)

    def covers(self, point: EnvelopePoint) -> bool:
        """Whether ``point`` lies on the dip's line inside its window."""
        return (
            point.clearance == self.clearance
            and point.stiffness == self.stiffness
            and abs(point.omega - self.omega) <= self.half_width
        )

    def merged(self, point: EnvelopePoint, half_width: float) -> DipConstraint:
        """The smallest window holding this one and ``point +- half_width`` (same line)."""
        lo = min(self.omega - self.half_width, point.omega - half_width)
        hi = max(self.omega + self.half_width, point.omega + half_width)
        return DipConstraint(0.5 * (lo + hi), self.clearance, self.stiffness, 0.5 * (hi - lo), self.tolerance)

    def as_dict(self) -> dict[str, float]:
        return {
            "omega": self.omega,
            "clearance": self.clearance,
            "stiffness": self.stiffness,
            "half_width": self.half_width,
            "tolerance": self.tolerance,
        }


class _Below(Exception):
    """A window minimization met a margin below the threshold (the design fails there)."""


def dip_minima(
    dips: Sequence[DipConstraint],
    envelope: OperatingEnvelope,
    margins: Callable[[list[EnvelopePoint]], list[float]],
    stop_below: float | None = None,
    ahead: Callable[[list[EnvelopePoint], bool], object] | None = None,
) -> list[tuple[float, float]] | None:
    """Each dip constraint's window minimum ``(omega_min, margin_min)`` for one design (:class:`DipConstraint`).

    All windows are minimized in lockstep by :func:`clearance_env.robust.verify.golden_section` (one batch of
    ``margins(points)`` per iteration, one new speed per unfinished window) to each constraint's tolerance; the
    smallest margin seen in a window is its minimum. A window reduced to one speed (an envelope of one speed)
    is that point. ``stop_below``: return None at the first margin below it (a feasibility test; the points
    evaluated so far are the caller's). ``ahead(points, last)``: told each batch before its points are asked
    for one at a time, and whether it is the last batch (every window then shorter than its tolerance: a
    golden-section step shortens a bracket by the golden ratio whichever side it keeps), so that a caller can
    run them ahead in worker processes (:class:`clearance_env.robust.envelope.Lookahead`)."""
    rounds = [0]

    def f(items: list[tuple[int, float]]) -> list[float]:
        if ahead is not None:
            k = rounds[0]  # golden-section batch: 0 the two first speeds per window, then one per step
            last = all(
                (windows[j][1] - windows[j][0]) * _GOLD**k <= dips[j].tolerance for j in {j for j, _ in items}
            )
            ahead([dips[j].at(w) for j, w in items], last)
        out = []
        for j, w in items:  # one at a time, so that a screening stops at the first failing point
            (v,) = margins([dips[j].at(w)])
            if stop_below is not None and v < stop_below:
                raise _Below
            out.append(v)
        return out

    windows = [d.window(envelope) for d in dips]
    wide = [j for j, (lo, hi) in enumerate(windows) if hi > lo]
    try:
        found: dict[int, tuple[float, float]] = {}
        for j, (lo, hi) in enumerate(windows):
            if hi <= lo:
                found[j] = (lo, f([(j, lo)])[0])
        if wide:

            def batch(items: list[tuple[int, float]]) -> list[float]:
                out = f([(wide[i], w) for i, w in items])
                rounds[0] += 1
                return out

            res = golden_section([windows[j] for j in wide], batch, [dips[j].tolerance for j in wide])
            for j, (w, v, _) in zip(wide, res, strict=True):
                found[j] = (float(w), float(v))
    except _Below:
        return None
    return [found[j] for j in range(len(dips))]


class _Stop(Exception):
    """Raised inside an optimizer's callback when the budget is spent or the user's callback asks to stop."""


class EnvelopeSearch:
    """The envelope constraint of a design at one fidelity: cached, counted, with the best design seen.

    Parameters
    ----------
    problem, envelope, requirement : the design problem, the envelope and the requirement.
    fidelity : a registered simulator name.
    budget : simulator calls allowed (None: no limit); an evaluation starts only while calls < budget.
    evaluate_options : keyword arguments of :func:`clearance_env.robust.envelope.evaluate_envelope`.
    callback : ``callback(OptimizeResult(x, fun, worst_margin, nfev, simulator_calls))`` after every
        evaluation (``nfev`` evaluations, ``simulator_calls`` so far); True stops.
    workers : worker processes of the simulations, in [1, 256] (default 1: all in this process). With more,
        an evaluation runs the simulations its serial order will probably ask for next (the rest of a
        golden-section batch of the dip windows, then the envelope's points; the omega line's samples) up to
        ``workers`` at a time, and takes their results in that order one at a time
        (:class:`clearance_env.robust.envelope.Lookahead`): a screening that stops at its first failing point
        drops what ran past it. Every result, count of simulator calls, budget decision and history is the
        serial one. The processes start at the first evaluation and stop at :meth:`close`.
    """

    def __init__(
        self,
        problem: CounterweightProblem,
        envelope: OperatingEnvelope,
        requirement: RobustRequirement,
        fidelity: str,
        *,
        budget: int | None = None,
        evaluate_options: dict[str, Any] | None = None,
        callback: Callable[[OptimizeResult], object] | None = None,
        workers: int = 1,
    ) -> None:
        require_integer("workers", workers, 1, 256)
        self.workers = workers
        self._pool: Executor | None = None
        self.lookahead_runs = Counter({"runs": 0, "used": 0})
        """Simulations run in the worker processes, and of them those the serial order asked for."""
        self.problem, self.envelope, self.requirement = problem, envelope, requirement
        self.fidelity = fidelity
        self.budget = budget
        self.evaluate_options = dict(evaluate_options or {})
        self.callback = callback
        self.calls: Counter[str] = Counter()
        self.history: list[dict[str, Any]] = []
        self._cache: dict[bytes, EnvelopeEvaluation] = {}
        self.best: tuple[tuple[float, ...], np.ndarray, EnvelopeEvaluation] | None = None
        self.stopped_by_callback = False
        self.required = requirement.min_force_ratio
        """The requirement the search enforces (raised by :meth:`repair`)."""
        self.extra_points: list[EnvelopePoint] = []
        """Fixed points evaluated besides the envelope's (:meth:`repair` ``points=``)."""
        self.dips: list[DipConstraint] = []
        """Dip constraints (:meth:`repair` ``dips=``): each design's margin minimum over each window."""
        self._hot: list[EnvelopePoint] = []
        self._dip_points: dict[bytes, dict[EnvelopePoint, PointResult]] = {}
        """Simulations of the dip windows, per design (a window search reuses the points it has run)."""

    @property
    def pool(self) -> Executor | None:
        """The ``workers`` worker processes (started on first use; None with one worker)."""
        if self.workers > 1 and self._pool is None:
            self._pool = worker_pool(self.workers)
        return self._pool

    def close(self) -> None:
        """Stop the worker processes (a later evaluation starts them again)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    @property
    def exhausted(self) -> bool:
        return self.budget is not None and sum(self.calls.values()) >= self.budget

    def clip(self, x: ArrayLike) -> np.ndarray:
        return np.clip(
            np.asarray(x, dtype=float).reshape(self.problem.size),
            self.problem.bounds.lower,
            self.problem.bounds.upper,
        )

    def repair(
        self,
        step: float,
        *,
        points: Sequence[EnvelopePoint] = (),
        dips: Sequence[DipConstraint] = (),
    ) -> None:
        """Raise the enforced requirement by ``step`` and add to every later evaluation fixed ``points`` and
        dip constraints ``dips``. A dip whose centre lies in the window of a constraint on the same line
        widens that window to hold both (:meth:`DipConstraint.merged`) instead of adding one."""
        self.extra_points += [p for p in points if p not in self.extra_points]
        self._hot = [*points, *self._hot][:4]
        for d in dips:
            i = next((i for i, c in enumerate(self.dips) if c.covers(d.at(d.omega))), None)
            if i is None:
                self.dips.append(d)
            else:
                self.dips[i] = self.dips[i].merged(d.at(d.omega), d.half_width)
        self.required = min(self.required + step, 1.0)
        self._cache.clear()
        self.best = None

    def evaluate_cached(self, x: ArrayLike) -> EnvelopeEvaluation | None:
        return self._cache.get(self.clip(x).tobytes())

    def feasible(self, x: ArrayLike) -> bool:
        """Whether ``x`` meets the enforced requirement; stops at the first failing point (worst points
        first)."""
        return self.evaluate(x, feasibility=True).satisfies(RobustRequirement(self.required))

    def evaluate(self, x: ArrayLike, feasibility: bool = False) -> EnvelopeEvaluation:
        """The envelope evaluation of ``x`` (clipped to the bounds); cached; raises _Stop past the budget.

        ``feasibility=True`` stops at the first point below the enforced requirement, the points that failed
        earlier designs first (the result is then incomplete; a feasible design is always fully evaluated).
        """
        x = self.clip(x)
        key = x.tobytes()
        cached = self._cache.get(key)
        if cached is not None and (cached.complete or feasibility):
            return cached
        if self.exhausted:
            raise _Stop("budget")
        t0 = time.perf_counter()
        kwargs = dict(self.evaluate_options)
        kwargs["extra_points"] = [*kwargs.get("extra_points", ()), *self.extra_points]
        if feasibility:
            kwargs["first"] = list(self._hot)
            kwargs["stop_below"] = self.required
        if self.problem.space is not None:
            kwargs["space"] = self.problem.space
        # the simulations of this design, run ahead in the worker processes (one worker: none)
        lookahead: Lookahead[PointResult] = Lookahead(self.pool, self.workers)
        try:
            envelope_order = [
                *kwargs.get("first", ()),
                *envelope_points(self.envelope),
                *kwargs["extra_points"],
            ]
            (dip_points, dips_complete), dip_calls = self._dip_windows(
                x, key, self.required if feasibility else None, lookahead, envelope_order
            )
            if dips_complete:
                ev = evaluate_envelope(
                    self.problem.scenario, self.envelope, x, self.fidelity, lookahead=lookahead, **kwargs
                )
                if dip_points:
                    ev = _with_points(ev, dip_points, dip_calls, ev.complete, time.perf_counter() - t0)
            else:  # a dip window fails the feasibility test: the evaluation stops there
                ev = _with_points(None, dip_points, dip_calls, False, time.perf_counter() - t0, self, x)
        finally:
            lookahead.close()
            self.lookahead_runs.update({"runs": lookahead.runs, "used": lookahead.used})
        in_dip = any(d.covers(ev.worst_point) for d in self.dips)  # the dips are screened first anyway
        if (not ev.complete or ev.worst_margin < self.required) and not in_dip:
            self._hot = [ev.worst_point, *(p for p in self._hot if p != ev.worst_point)][:4]
        self._cache[key] = ev
        for fid, n in ev.simulator_calls.items():
            self.calls[fid] += n
            self.problem.evaluation_counts[fid] += n
        j = self.problem.objective(x)
        feasible = ev.satisfies(RobustRequirement(self.required))
        rank = (0.0, j) if feasible else (1.0, self.required - ev.worst_margin, j)
        if self.best is None or rank < self.best[0]:
            self.best = (rank, x.copy(), ev)
        self.history.append(
            {
                "evaluation": len(self.history) + 1,
                "simulator_calls": int(sum(self.calls.values())),
                "x": x.tolist(),
                "J": j,
                "worst_margin": ev.worst_margin,
                "feasible": feasible,
                "best_J": float(self.best[0][-1]),
                "best_feasible": self.best[0][0] == 0.0,
            }
        )
        if self.callback is not None and self.callback(
            OptimizeResult(
                x=x.copy(),
                fun=j,
                worst_margin=ev.worst_margin,
                nfev=len(self.history),
                simulator_calls=int(sum(self.calls.values())),
            )
        ):
            self.stopped_by_callback = True
            raise _Stop("callback")
        return ev

    def margin(self, x: ArrayLike) -> float:
        return self.evaluate(x).worst_margin

    def _dip_windows(
        self,
        x: np.ndarray,
        key: bytes,
        stop_below: float | None,
        lookahead: Lookahead[PointResult] | None = None,
        then: Sequence[EnvelopePoint] = (),
    ) -> tuple[tuple[list[PointResult], bool], Counter[str]]:
        """The dip constraints of ``x`` (:func:`dip_minima`): the results of each window's minimum, worst
        first (with every point a stopped screening ran), whether every window was completed, and the new
        simulations by fidelity. ``lookahead`` runs each golden-section batch ahead, and after the last batch
        the points ``then`` (the envelope's, which the evaluation asks for next when every window passes)."""
        calls: Counter[str] = Counter()
        if not self.dips:
            return ([], True), calls
        done = self._dip_points.setdefault(key, {})
        opts = {k: self.evaluate_options[k] for k in _POINT_KEYS if k in self.evaluate_options}

        def simulation(pt: EnvelopePoint) -> Callable[[], PointResult]:
            return partial(
                evaluate_point,
                self.problem.scenario,
                self.envelope,
                x,
                pt,
                self.fidelity,
                space=self.problem.space,
                **opts,
            )

        def margins(points: list[EnvelopePoint]) -> list[float]:
            out = []
            for pt in points:
                if pt not in done:
                    done[pt] = simulation(pt)() if lookahead is None else lookahead(pt, simulation(pt))
                    calls[self.fidelity] += 1
                out.append(done[pt].margin)
            return out

        def ahead(points: list[EnvelopePoint], last: bool) -> None:
            assert lookahead is not None
            todo = [p for p in points if p not in done]
            lookahead.ahead([(p, simulation(p)) for p in dict.fromkeys([*todo, *(then if last else ())])])

        minima = dip_minima(
            self.dips, self.envelope, margins, stop_below, ahead=None if lookahead is None else ahead
        )
        if minima is None:  # stopped at a failing point: it is the worst seen so far
            seen = sorted(
                (r for d in self.dips for p, r in done.items() if d.covers(p)), key=lambda r: r.margin
            )
            return (seen[:1], False), calls
        results = sorted(
            (done[d.at(w)] for d, (w, _) in zip(self.dips, minima, strict=True)), key=lambda r: r.margin
        )
        return (results, True), calls

    @property
    def best_feasible(self) -> bool:
        return self.best is not None and self.best[0][0] == 0.0


_POINT_KEYS = ("revolutions", "transient_revolutions", "simulation_options")
"""The options of :func:`clearance_env.robust.envelope.evaluate_envelope` that a single point takes."""


def _with_points(
    ev: EnvelopeEvaluation | None,
    points: list[PointResult],
    calls: Counter[str],
    complete: bool,
    wall_time_s: float,
    search: EnvelopeSearch | None = None,
    x: np.ndarray | None = None,
) -> EnvelopeEvaluation:
    """``ev`` with the dip constraints' window minima ``points`` and their ``calls`` added (or, ``ev`` None,
    the evaluation of design ``x`` of ``search`` made of them only)."""
    pts = tuple(points) + (ev.points if ev is not None else ())
    worst = min(pts, key=lambda r: (r.margin, r.point))
    total = Counter(calls)
    if ev is not None:
        total.update(ev.simulator_calls)
    if ev is None:
        assert search is not None and x is not None
        design = tuple(float(v) for v in x)
        names = search.problem.names
    else:
        design, names = ev.design, ev.names
    return EnvelopeEvaluation(
        design=design,
        fidelity=ev.fidelity if ev is not None else search.fidelity,  # type: ignore[union-attr]
        worst_margin=float(worst.margin),
        worst_point=worst.point,
        points=pts,
        simulator_calls=dict(total),
        wall_time_s=wall_time_s,
        complete=complete,
        names=tuple(names),
    )


def _options(options: dict[str, Any] | None, allowed: dict[str, Any], method: str) -> dict[str, Any]:
    opts = dict(options or {})
    unknown = sorted(set(opts) - set(allowed))
    if unknown:
        raise ValueError(f"method {method!r} takes no option(s) {unknown}; allowed: {sorted(allowed)}")
    return {**allowed, **opts}


def _x0(problem: CounterweightProblem, x0: Any) -> np.ndarray:
    x = problem._design(problem.bounds.from_unit(np.asarray(X0_UNIT)) if x0 is None else x0)
    if not problem.bounds.contains(x):
        raise ValueError(f"x0 = {x.tolist()} must lie inside the design bounds")
    return x


def _box_scale(problem: CounterweightProblem) -> float:
    """The largest J in the design box (scale of the penalized objective)."""
    lo, hi = problem.bounds.lower, problem.bounds.upper
    arm = np.maximum(np.abs(lo), np.abs(hi))
    heaviest = np.where([n.split(".")[-1] in ("m", "mass") for n in problem.names], hi, arm)
    return max(problem.objective(heaviest), 1e-300)


# -- chart methods ------------------------------------------------------------------------------------------
def _chart_setup(
    envelope: OperatingEnvelope, method: str, options: dict[str, Any] | None
) -> tuple[dict[str, Any], str, list[EnvelopePoint] | None]:
    """A chart method's options, chart margin and points (None: the envelope's; module docstring)."""
    if method.startswith("seed-chart"):
        opts = _options(options, {"x0": None, "margin": SEED_DESIGN_MARGIN, "optimizer_options": {}}, method)
        c = envelope.centre
        return opts, "rigid-seed", [EnvelopePoint(c.omega, envelope.clearance[1], c.stiffness)]
    default_chart = "compliant" if method.startswith("compliant") else "rigid-physical"
    if default_chart == "compliant" and (options or {}).get("chart", "compliant") != "compliant":
        raise ValueError(
            f"method {method!r} uses the compliant chart; use 'envelope-chart' for another chart"
        )
    opts = _options(
        options, {"x0": None, "chart": default_chart, "margin": 0.25, "optimizer_options": {}}, method
    )
    return opts, str(opts["chart"]), None


def _chart_method(
    problem: CounterweightProblem,
    envelope: OperatingEnvelope,
    method: str,
    options: dict[str, Any] | None,
    callback: Callable[[OptimizeResult], object] | None,
) -> OptimizeResult:
    """J minimized under the method's chart margin >= ``options["margin"]`` (module docstring)."""
    opts, chart, points = _chart_setup(envelope, method, options)
    optimizer = "slsqp" if method.endswith("-slsqp") else "gradient-projection"
    threshold = float(opts["margin"])
    optimizer_options = dict(opts["optimizer_options"])
    t0 = time.perf_counter()
    con = EnvelopeChartConstraint(problem, envelope, chart_margin(chart), points=points)
    c = con.constraint(threshold)
    x_start = _x0(problem, opts["x0"])
    history: list[dict[str, Any]] = []

    def slsqp_callback(intermediate_result: OptimizeResult) -> None:  # SciPy passes it by this name
        r = intermediate_result
        history.append({"nit": len(history) + 1, "x": r.x.tolist(), "J": float(r.fun)})
        if callback is not None and callback(r):
            raise StopIteration

    slsqp = optimizer == "slsqp"
    res = problem.minimize_objective(
        c,
        x_start,
        optimizer=optimizer,
        options=optimizer_options,
        callback=slsqp_callback if slsqp else callback,
    )
    if not slsqp:
        history = [
            {"nit": h["nit"], "x": h["x"].tolist(), "J": h["fun"], "max_violation": h["max_violation"]}
            for h in res.history
        ]
    x, nit, status, message = res.x, int(res.nit), int(res.status), str(res.message)
    margin = con.value(x)
    feasible = margin >= threshold - 1e-4
    return OptimizeResult(
        x=np.asarray(x, dtype=float),
        fun=problem.objective(x),
        nit=int(nit),
        nfev=int(con.counts["chart"]),
        success=bool(status == 0 and feasible),
        status=status if feasible else max(status, 4),
        message=message
        if feasible
        else f"{message} (chart constraint violated: {margin:.4g} < {threshold:g})",
        history=history,
        simulator_calls={"chart": int(con.counts["chart"])},
        wall_time_s=time.perf_counter() - t0,
        method=method,
        worst_margin=float(margin),
        search_fidelity="chart",
        chart=con.margin.name,
        chart_threshold=float(threshold),
        active_point=con.active_point(x).as_dict(),
    )


# -- simulator in the loop -----------------------------------------------------------------------------------
def _search_result(
    search: EnvelopeSearch, name: str, t0: float, nit: int, message: str, **extra: Any
) -> OptimizeResult:
    if search.best is None:
        raise ValueError(f"method {name!r}: the budget allowed no evaluation; raise budget")
    rank, x, ev = search.best
    feasible = rank[0] == 0.0
    calls = dict(extra.pop("simulator_calls", search.calls))
    status = extra.pop("status", 0 if feasible else 1)
    if search.stopped_by_callback:
        status, message = 3, "Stopped by the callback."
    return OptimizeResult(
        x=x.copy(),
        fun=search.problem.objective(x),
        nit=int(nit),
        nfev=len(search.history),
        success=bool(feasible and status in (0, 3)),
        status=int(status),
        message=message if feasible else f"{message}; no design met the requirement (best shortfall shown)",
        history=search.history,
        simulator_calls=calls,
        wall_time_s=time.perf_counter() - t0,
        method=name,
        worst_margin=float(ev.worst_margin),
        worst_point=ev.worst_point.as_dict(),
        search_fidelity=search.fidelity,
        **extra,
    )


def _compass_directions(x: np.ndarray) -> list[tuple[int, float]]:
    """The poll order of the compass searches at design ``x`` (mass, a, b), as (component, sign): lighter first
    (less mass), then the arms towards the coupler's centre of mass, then the other ways."""
    toward = [-np.sign(x[1]) or -1.0, -np.sign(x[2]) or -1.0]
    return [(0, -1.0), (1, toward[0]), (2, toward[1]), (0, 1.0), (1, -toward[0]), (2, -toward[1])]


def _poll_start(search: EnvelopeSearch, x0: np.ndarray) -> np.ndarray:
    """The design :func:`_poll` starts from: ``x0`` through the unit box (clipped to it)."""
    bounds = search.problem.bounds
    return bounds.from_unit(np.clip(bounds.to_unit(x0), -1.0, 1.0))


def _poll(
    search: EnvelopeSearch,
    x0: np.ndarray,
    step: float,
    min_step: float,
    accepts: Callable[[np.ndarray], bool],
    done: Callable[[], bool] = lambda: False,
) -> tuple[np.ndarray, int]:
    """The compass (pattern) search of :func:`_compass` and :func:`_restore` in the unit box from ``x0``: poll the
    coordinate moves of :func:`_compass_directions` and take the first that ``accepts(x_trial)`` (which may
    simulate), halve the step when none does, until ``done()``, the step falls below ``min_step`` or the budget
    ends. Returns the last accepted design (the budget ending a poll included) and the iterations."""
    bounds = search.problem.bounds
    u = np.clip(bounds.to_unit(x0), -1.0, 1.0)
    nit = 0
    while not done() and step >= min_step and not search.exhausted:
        nit += 1
        moved = False
        for i, sign in _compass_directions(bounds.from_unit(u)):
            trial = u.copy()
            trial[i] = np.clip(trial[i] + sign * step, -1.0, 1.0)
            if np.array_equal(trial, u):
                continue
            try:
                ok = accepts(bounds.from_unit(trial))
            except _Stop as stop:
                if str(stop) != "budget":
                    raise
                return bounds.from_unit(u), nit
            if ok:
                u, moved = trial, True
                break
        if not moved:
            step *= 0.5
    return bounds.from_unit(u), nit


def _compass(search: EnvelopeSearch, x0: np.ndarray, step: float, min_step: float) -> tuple[np.ndarray, int]:
    """Compass (pattern) search in the unit box from the feasible ``x0`` (:func:`_poll`): accept the first
    coordinate move that lowers J and stays feasible, halve the step when none does; returns (design,
    iterations). When the budget ends the search in the middle of an iteration, the last accepted (feasible)
    design is returned."""
    best = [search.problem.objective(_poll_start(search, x0))]

    def lighter_and_feasible(x: np.ndarray) -> bool:
        jt = search.problem.objective(x)
        if jt >= best[0] or not search.feasible(x):
            return False
        best[0] = jt
        return True

    return _poll(search, x0, step, min_step, lighter_and_feasible)


def _shortfall(search: EnvelopeSearch, x: np.ndarray) -> float:
    """How far ``x`` is from the enforced requirement ``r`` on a complete evaluation (every dip window and envelope
    point): ``sum_p max(0, r - w_p) + r sum_p losses_p`` (``w_p`` the point's contact margin, ``losses_p`` its
    loss events a revolution), 0 exactly when ``x`` is feasible; graded where the worst margin alone is 0 at
    several points."""
    ev = search.evaluate(x)
    r = search.required
    return float(
        sum(
            max(0.0, r - p.margin) + r * p.loss_events_per_rev + (r if p.status != 0 else 0.0)
            for p in ev.points
        )
    )


def _restore(search: EnvelopeSearch, x0: np.ndarray, step: float, min_step: float) -> tuple[np.ndarray, int]:
    """Feasibility restoration: the compass search of :func:`_poll` from ``x0`` accepting the first move that
    lowers :func:`_shortfall` (whatever J), until the shortfall is 0, the step falls below ``min_step`` or the
    budget ends. Returns the last accepted design and the iterations."""
    try:
        gap = [_shortfall(search, _poll_start(search, x0))]
    except _Stop as stop:
        if str(stop) != "budget":
            raise
        return _poll_start(search, x0), 0

    def closer(x: np.ndarray) -> bool:
        g = _shortfall(search, x)
        if g >= gap[0]:
            return False
        gap[0] = g
        return True

    return _poll(search, x0, step, min_step, closer, done=lambda: gap[0] <= 0.0)


def _check_dip_lines(lines: object) -> None:
    """``ValueError`` unless ``lines`` is one of :data:`DIP_LINES` (``options["dip_lines"]``)."""
    if lines not in DIP_LINES:
        raise ValueError(f"option dip_lines = {lines!r} must be one of {', '.join(DIP_LINES)}")


def _repair_dips(
    verification: Any,
    half_width: float | None,
    tolerance: float,
    limit: int = 6,
    lines: str = "failing",
) -> list[DipConstraint]:
    """The dip constraints of a failing verification, worst first, at most ``limit`` (:class:`DipConstraint`).

    The failing points are taken worst first. A point inside a window already chosen on its (clearance,
    stiffness) line widens that window to ``omega +- h`` (a band of neighbouring failing speeds, e.g. a dip
    the dense pass saw at two speeds or a broad loss, is one window); a point on an interior line of the
    envelope (its clearance or stiffness not at an extreme: the verification's neighbourhood and interior
    lines) whose speed lies inside a window chosen on another line is the same dip seen off its worst line
    and is dropped; any other point opens the window ``omega +- h``. ``h`` = ``half_width`` [rad/s] or, None,
    :data:`DIP_WINDOW_STEPS` local steps of the dense pass (``coverage["speeds"]["dense_relative_step"] x
    omega``).

    ``lines="every-stiffness"`` also opens each window, at the same speeds, on the envelope's other extreme
    stiffness at the same clearance (a window there that overlaps those speeds widens to hold them): a dip
    set by a linkage mode moves little with the contact stiffness, and the verification, which stops at its
    first failing chunk, may have seen it on one stiffness line only; constrained there alone, the search
    moves the design until the dip fails on the other line (the flexible four-bar of ``examples/four_bar.toml``)."""
    _check_dip_lines(lines)
    rel = float(verification.coverage.get("speeds", {}).get("dense_relative_step", 0.02))
    env = getattr(verification, "envelope", None)

    def h_at(w: float) -> float:
        return DIP_WINDOW_STEPS * rel * w if half_width is None else float(half_width)

    def interior(p: EnvelopePoint) -> bool:
        return env is not None and (
            p.clearance not in env.clearance or p.stiffness not in env.stiffness  # type: ignore[operator]
        )

    windows: list[list[Any]] = []  # [clearance, stiffness, lo, hi]
    for r in verification.failing:
        p, h = r.point, h_at(r.point.omega)
        own = next(
            (w for w in windows if (w[0], w[1]) == (p.clearance, p.stiffness) and w[2] <= p.omega <= w[3]),
            None,
        )
        if own is not None:
            own[2], own[3] = min(own[2], p.omega - h), max(own[3], p.omega + h)
        elif interior(p) and any(w[2] <= p.omega <= w[3] for w in windows):
            continue
        elif len(windows) < limit:
            windows.append([p.clearance, p.stiffness, p.omega - h, p.omega + h])
    if lines == "every-stiffness" and env is not None:
        for e, k, lo, hi in [list(w) for w in windows]:
            for k_other in sorted(set(env.stiffness)):  # type: ignore[arg-type]
                if k_other == k:
                    continue
                there = next(
                    (w for w in windows if (w[0], w[1]) == (e, k_other) and w[2] <= hi and lo <= w[3]), None
                )
                if there is None:
                    windows.append([e, k_other, lo, hi])
                else:  # overlapping speeds on that line: one window holding both
                    there[2], there[3] = min(there[2], lo), max(there[3], hi)
    return [
        DipConstraint(0.5 * (lo + hi), e, k, 0.5 * (hi - lo), min(tolerance, hi - lo))
        for e, k, lo, hi in windows
    ]


def _multi_fidelity(problem, envelope, requirement, *, budget, seed, options, callback, eval_opts, name):
    # type: ignore[no-untyped-def]
    t0 = time.perf_counter()
    opts = _options(
        options,
        {
            "chart": "rigid-physical",
            "ladder": (0.25, 0.5, 1.0, 2.0, 4.0, 8.0),
            "bisections": 3,
            "refine_fidelity": "flexible",
            "step": 0.1,
            "min_step": 0.0125,
            "repair_step": 0.02,
            "max_repairs": 6,
            "dip_window": None,
            "dip_tolerance": DIP_TOLERANCE,
            "dip_lines": "failing",
            "restore": False,
            "verify": True,
            "verify_options": {},
            "workers": None,
        },
        name,
    )
    workers = opts["workers"]
    if workers is None:  # the verification's when given (the design command's [verification] workers)
        workers = dict(opts["verify_options"]).get("workers", 1)
    require_integer("option workers", workers, 1, 256)
    if "ladder" not in (options or {}):  # a chart may bring its own default (simulated-flypast: from 0)
        opts["ladder"] = getattr(chart_margin(opts["chart"]), "default_ladder", opts["ladder"])
    _check_dip_lines(opts["dip_lines"])
    ladder = [float(m) for m in opts["ladder"]]
    if not ladder or any(b <= a for a, b in itertools.pairwise(ladder)):
        raise ValueError(f"option ladder = {opts['ladder']!r} must be increasing chart margins")
    search = EnvelopeSearch(
        problem,
        envelope,
        requirement,
        opts["refine_fidelity"],
        budget=budget,
        evaluate_options=eval_opts,
        callback=callback,
        workers=workers,
    )
    try:
        return _multi_fidelity_search(problem, envelope, requirement, search, opts, name, t0)
    finally:
        search.close()


def _multi_fidelity_search(problem, envelope, requirement, search, opts, name, t0):
    # type: ignore[no-untyped-def]
    """Stages (1)-(4) of the multi-fidelity method (module docstring) with ``search``'s worker processes."""
    ladder = [float(m) for m in opts["ladder"]]
    chart_calls: Counter[str] = Counter()
    family: dict[float, OptimizeResult | None] = {}
    stages: list[dict[str, Any]] = []

    def on_chart(margin: float) -> np.ndarray | None:
        """The lightest design whose chart margin over the envelope is >= margin (SLSQP, warm-started); None
        when the chart cannot give it (an iterate outside the chart's table: a ValueError, kept in the stages)."""
        if margin not in family:
            below = [m for m, r in family.items() if m < margin and r is not None]
            x0 = family[max(below)].x if below else None  # type: ignore[union-attr]
            try:
                res = robust_design(
                    problem,
                    envelope,
                    method="envelope-chart-slsqp",
                    requirement=requirement,
                    options={
                        "chart": opts["chart"],
                        "margin": margin,
                        **({"x0": x0} if x0 is not None else {}),
                    },
                )
            except ValueError as exc:
                family[margin] = None
                stages.append(
                    {"stage": "chart", "chart_margin": margin, "no_design": " ".join(str(exc).split())}
                )
                return None
            chart_calls.update(res.simulator_calls)
            family[margin] = res
        res = family[margin]
        return None if res is None else res.x

    def feasible_at(margin: float) -> bool:
        """Whether the chart gives a design at ``margin`` and that design meets the enforced requirement."""
        x_m = on_chart(margin)
        return x_m is not None and search.feasible(x_m)

    def no_chart_design(attempt: int) -> str:
        return (
            f"after repair {attempt} no chart margin of the ladder (up to {ladder[-1]:g}) gave a design feasible "
            f"at the raised requirement {search.required:.3g} and the dip constraints"
        )

    verification = None
    x = None
    message = "no chart margin of the ladder gave a feasible design"
    nit = 0
    repairs = 0
    try:
        for attempt in range(int(opts["max_repairs"]) + 1):
            # 1. calibrate the chart margin on the simulator: the first feasible design of the ladder, then
            # bisection
            lo, hi = None, None
            for m in ladder:
                if feasible_at(m):
                    hi = m
                    break
                lo = m
            start = None
            if hi is None and attempt > 0 and opts["restore"] and x is not None:
                # no chart design is feasible after the repair: restore feasibility from the last design
                start, n = _restore(search, x, float(opts["step"]), float(opts["min_step"]))
                nit += n
                restored = search.feasible(start)
                stages.append(
                    {
                        "stage": f"restore {attempt}",
                        "x": start.tolist(),
                        "J": problem.objective(start),
                        "feasible": restored,
                        "shortfall": _shortfall(search, start),
                        "simulator_calls": int(sum(search.calls.values())),
                    }
                )
                if not restored:
                    message = (
                        f"{message}; {no_chart_design(attempt)}, nor did the restoration search from the last "
                        "design, so the last verified design is returned"
                    )
                    break
            elif hi is None:
                if attempt > 0:
                    message = (
                        f"{message}; {no_chart_design(attempt)}, so the last verified design is returned"
                    )
                break
            else:
                for _ in range(int(opts["bisections"])):
                    mid = 0.5 * ((lo if lo is not None else 0.0) + hi)
                    if feasible_at(mid):
                        hi = mid
                    else:
                        lo = mid
                stages.append(
                    {
                        "stage": f"calibrate {attempt}",
                        "chart_margin": hi,
                        "J": problem.objective(on_chart(hi)),  # type: ignore[arg-type]
                        "required": search.required,
                        "simulator_calls": int(sum(search.calls.values())),
                    }
                )
                start = on_chart(hi)
            # 2. pattern search from the calibrated (or restored) design, feasible moves only
            x, n = _compass(search, start, float(opts["step"]), float(opts["min_step"]))  # type: ignore[arg-type]
            nit += n
            stages.append(
                {
                    "stage": f"refine {attempt}",
                    "x": x.tolist(),
                    "J": problem.objective(x),
                    "simulator_calls": int(sum(search.calls.values())),
                }
            )
            message = "calibrated on the chart family and refined by pattern search"
            if not opts["verify"]:
                break
            # 3. the one verification; repair: its failing points join the search, the requirement is raised
            # a failing design only needs its failing points (screening stops at the first failing chunk
            # of the dense pass); a design that passes the dense pass is refined in full
            verify_options = {"stop_at_failure": True, **opts["verify_options"]}
            if search.workers > 1 and search.workers == verify_options.get("workers", 2):
                verify_options.setdefault("executor", search.pool)  # the same processes as the search's
            verification = verify_design(problem, envelope, x, requirement, **verify_options)
            stages.append(
                {
                    "stage": f"verify {attempt}",
                    "passed": verification.passed,
                    "worst_min_force_ratio": verification.worst_min_force_ratio,
                    "worst_point": verification.worst_point.as_dict(),
                }
            )
            if verification.passed or search.exhausted or attempt == int(opts["max_repairs"]):
                break
            new_dips = _repair_dips(
                verification, opts["dip_window"], float(opts["dip_tolerance"]), lines=str(opts["dip_lines"])
            )
            search.repair(float(opts["repair_step"]), dips=new_dips)
            repairs += 1
            stages.append(
                {
                    "stage": f"repair {attempt}",
                    "dip_constraints": [d.as_dict() for d in search.dips],
                    "required": search.required,
                }
            )
    except _Stop as stop:
        message = f"stopped: {stop}"
    if x is None:
        if search.best is None:
            raise ValueError(f"method {name!r}: the budget allowed no evaluation; raise budget")
        x = search.best[1]
    calls: Counter[str] = Counter(chart_calls)
    calls.update(search.calls)
    if verification is not None:
        for fid, k in verification.simulator_calls.items():
            calls[f"{fid} (verification)"] += k
    ev = search.evaluate_cached(x)
    feasible = ev is not None and ev.satisfies(RobustRequirement(search.required))
    passed = verification.passed if verification is not None else feasible
    return OptimizeResult(
        x=np.asarray(x, dtype=float),
        fun=problem.objective(x),
        nit=int(nit),
        nfev=len(search.history),
        success=bool(passed and not search.stopped_by_callback),
        status=3 if search.stopped_by_callback else (0 if passed else (5 if verification is not None else 1)),
        message=message
        if passed
        else (
            f"{message}; the design does not meet the requirement"
            + (
                f": the dense verification still fails after {repairs} repair(s) (each failing dip became a "
                "dip constraint, the minimum margin over an omega window, and the enforced requirement was "
                f"raised each time, to {search.required:.3g}); raise options['max_repairs'] or widen "
                "options['dip_window']"
                if verification is not None
                else ""
            )
        ),
        history=search.history,
        simulator_calls=dict(calls),
        wall_time_s=time.perf_counter() - t0,
        method=name,
        worst_margin=float(ev.worst_margin) if ev is not None else math.nan,
        worst_point=ev.worst_point.as_dict() if ev is not None else None,
        search_fidelity=search.fidelity,
        stages=stages,
        verification=verification,
        required=search.required,
        dip_constraints=[d.as_dict() for d in search.dips],
        search_workers={"workers": search.workers, **search.lookahead_runs},
    )


def _random(search: EnvelopeSearch, seed: int, name: str, t0: float) -> OptimizeResult:
    rng = np.random.default_rng(seed)
    n = 0
    try:
        while not search.exhausted:
            search.evaluate(search.problem.bounds.from_unit(rng.uniform(-1.0, 1.0, search.problem.size)))
            n += 1
        message = "budget spent"
    except _Stop as stop:
        message = f"stopped: {stop}"
    return _search_result(search, name, t0, n, message)


def _optional_import(module: str, method: str) -> Any:
    """``import module`` for ``method``; an ImportError naming the ``opt`` extra when it is missing."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            f"method {method!r} needs the {module!r} package: pip install 'clearance-env[opt]'"
        ) from exc


def _penalized(search: EnvelopeSearch, rho: float) -> Callable[[np.ndarray], float]:
    scale = _box_scale(search.problem)
    bounds = search.problem.bounds
    need = search.requirement.min_force_ratio

    def f(u: np.ndarray) -> float:
        x = bounds.from_unit(u)
        w = search.margin(x)
        return search.problem.objective(x) / scale + rho * max(0.0, need - w)

    return f


def _cma(search: EnvelopeSearch, seed: int, options: dict[str, Any], name: str, t0: float) -> OptimizeResult:
    cma = _optional_import("cma", "cma-es")
    opts = _options(options, {"x0": None, "sigma0": 0.3, "popsize": None, "penalty": 10.0}, name)
    bounds = search.problem.bounds
    u0 = np.zeros(search.problem.size) if opts["x0"] is None else np.clip(bounds.to_unit(opts["x0"]), -1, 1)
    cma_opts: dict[str, Any] = {"bounds": [-1.0, 1.0], "seed": int(seed) + 1, "verbose": -9}
    if opts["popsize"] is not None:
        cma_opts["popsize"] = int(opts["popsize"])
    es = cma.CMAEvolutionStrategy(u0.tolist(), float(opts["sigma0"]), cma_opts)
    f = _penalized(search, float(opts["penalty"]))
    nit = 0
    message = "budget spent"
    try:
        while not search.exhausted and not es.stop():
            pop = es.ask()
            es.tell(pop, [f(np.asarray(u)) for u in pop])
            nit += 1
        if es.stop():
            message = f"CMA-ES stopped: {dict(es.stop())}"
    except _Stop as stop:
        message = f"stopped: {stop}"
    return _search_result(search, name, t0, nit, message)


def _tpe(search: EnvelopeSearch, seed: int, options: dict[str, Any], name: str, t0: float) -> OptimizeResult:
    optuna = _optional_import("optuna", "tpe")
    opts = _options(options, {"n_startup_trials": 10}, name)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    need = search.requirement.min_force_ratio
    modern = hasattr(optuna.trial.Trial, "set_constraint")  # Optuna >= 5: constraints set on the trial
    sampler = optuna.samplers.TPESampler(
        seed=int(seed),
        n_startup_trials=int(opts["n_startup_trials"]),
        **({} if modern else {"constraints_func": lambda trial: [trial.user_attrs["shortfall"]]}),
    )
    study = optuna.create_study(direction="minimize", sampler=sampler)
    lo, hi = search.problem.bounds.lower, search.problem.bounds.upper

    def objective(trial: Any) -> float:
        x = np.array([trial.suggest_float(n, lo[i], hi[i]) for i, n in enumerate(search.problem.names)])
        ev = search.evaluate(x)
        shortfall = float(need - ev.worst_margin)
        trial.set_user_attr("shortfall", shortfall)
        if modern:
            trial.set_constraint("shortfall", shortfall)
        return search.problem.objective(x)

    message = "budget spent"
    n = 0
    try:
        while not search.exhausted:
            study.optimize(objective, n_trials=1, catch=())
            n += 1
    except _Stop as stop:
        message = f"stopped: {stop}"
    return _search_result(search, name, t0, n, message)


def robust_design(
    problem: CounterweightProblem,
    envelope: OperatingEnvelope,
    method: str = "multi-fidelity",
    *,
    budget: int | None = None,
    seed: int = 0,
    requirement: RobustRequirement | None = None,
    fidelity: str = "rigid",
    options: dict[str, Any] | None = None,
    callback: Callable[[OptimizeResult], object] | None = None,
) -> OptimizeResult:
    """The lightest counterweight meeting the robust requirement over ``envelope`` (module docstring).

    Parameters
    ----------
    problem : CounterweightProblem
        Mechanism (``problem.scenario``), bounds and objective J (``"mass-and-inertia"`` recommended).
    envelope : OperatingEnvelope
    method : str
        One of :data:`METHODS`.
    budget : int, optional
        Simulator calls allowed to the simulator-driven methods (default 600; for ``"multi-fidelity"`` the
        refinement's, the verification not included); ignored by the chart methods.
    seed : int
        Seed of the stochastic methods, in [0, 2**32).
    requirement : RobustRequirement, optional
        Default ``min_force_ratio = 0.1``.
    fidelity : str
        Simulator of the black-box methods (default ``"rigid"``).
    options : dict, optional
        Method options (module docstring); the envelope evaluation's ``omega_samples``, ``revolutions``,
        ``transient_revolutions`` and ``simulation_options`` are accepted by every simulator-driven method.
    callback : callable, optional
        Chart methods: the optimizer's callback (gradient projection: an ``OptimizeResult`` per iteration;
        SLSQP:
        ``intermediate_result``); simulator-driven methods: after every envelope evaluation. True stops
        (status 3).

    Returns
    -------
    OptimizeResult
    """
    if not isinstance(problem, CounterweightProblem):
        raise ValueError(f"problem = {problem!r} must be a CounterweightProblem")
    if not isinstance(envelope, OperatingEnvelope):
        raise ValueError(f"envelope = {envelope!r} must be an OperatingEnvelope")
    if method not in METHODS:
        raise ValueError(f"method = {method!r} must be one of {METHODS}")
    req = requirement or RobustRequirement()
    if not isinstance(req, RobustRequirement):
        raise ValueError(f"requirement = {requirement!r} must be a RobustRequirement")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not 0 <= int(seed) < 2**32:
        raise ValueError(f"seed = {seed!r} must be an integer in [0, 2**32)")
    if budget is not None and (
        isinstance(budget, bool) or not isinstance(budget, int | np.integer) or budget < 1
    ):
        raise ValueError(f"budget = {budget!r} must be a positive integer (simulator calls)")
    from ..simulation.registry import simulator_names

    if fidelity not in simulator_names():
        raise ValueError(f"fidelity = {fidelity!r} must be one of {simulator_names()}")
    if method.startswith(("seed-chart", "compliant-chart", "envelope-chart")) or method == "multi-fidelity":
        problem.require_coupler_design(method)
    if method.startswith(("seed-chart", "compliant-chart", "envelope-chart")):
        return _chart_method(problem, envelope, method, options, callback)
    opts = dict(options or {})
    eval_opts = {k: opts.pop(k) for k in _EVAL_KEYS if k in opts}
    budget = 600 if budget is None else int(budget)
    t0 = time.perf_counter()
    if method == "multi-fidelity":
        return _multi_fidelity(
            problem,
            envelope,
            req,
            budget=budget,
            seed=int(seed),
            options=opts,
            callback=callback,
            eval_opts=eval_opts,
            name=method,
        )
    search = EnvelopeSearch(
        problem, envelope, req, fidelity, budget=budget, evaluate_options=eval_opts, callback=callback
    )
    if method == "random":
        _options(opts, {}, method)
        return _random(search, int(seed), method, t0)
    if method == "cma-es":
        return _cma(search, int(seed), opts, method, t0)
    return _tpe(search, int(seed), opts, method, t0)
