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
  measured) stalls on the cliff, while bisection does not care. (3) A compass (pattern) search in the unit box
  from the calibrated design accepts only feasible moves that lower J (initial step ``options["step"]`` 0.1,
  halved down to ``options["min_step"]``). (4) The flexible verification
  (:func:`clearance_env.robust.verify.verify_design`, ``options["verify_options"]``); when it fails, *repair*:
  its failing points join the search's point set, the enforced requirement rises by ``options["repair_step"]``
  (0.05), and (2)-(4) are redone, at most ``options["max_repairs"]`` (3) times; the result says so when
  the last design still fails (the failing points added are the worst of each dip, at most 6). The loop's
  verifications screen (``stop_at_failure=True``): a design that fails stops at the first failing chunk of
  the dense pass, a design that passes it gets the full refinement, so the returned verification of a
  passing design is complete.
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
``"multi-fidelity"``, ``verification``. ``budget`` counts simulator calls (the refinement's for
``"multi-fidelity"``, the verification not included); chart methods take no simulator budget. Deterministic
for
a given ``seed``.
"""

from __future__ import annotations

import importlib
import itertools
import math
import time
from collections import Counter
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import OptimizeResult

from ..design import CounterweightProblem
from .chart import EnvelopeChartConstraint, chart_margin
from .envelope import (
    EnvelopeEvaluation,
    EnvelopePoint,
    OperatingEnvelope,
    RobustRequirement,
    evaluate_envelope,
)
from .verify import verify_design

__all__ = ["METHODS", "SEED_DESIGN_MARGIN", "EnvelopeSearch", "robust_design"]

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
    ) -> None:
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
        self._hot: list[EnvelopePoint] = []

    @property
    def exhausted(self) -> bool:
        return self.budget is not None and sum(self.calls.values()) >= self.budget

    def clip(self, x: ArrayLike) -> np.ndarray:
        return np.clip(
            np.asarray(x, dtype=float).reshape(self.problem.size),
            self.problem.bounds.lower,
            self.problem.bounds.upper,
        )

    def repair(self, points: list[EnvelopePoint], step: float) -> None:
        """Add ``points`` to every later evaluation and raise the enforced requirement by ``step``."""
        self.extra_points += [p for p in points if p not in self.extra_points]
        self._hot = [*points, *self._hot][:4]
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
        kwargs = dict(self.evaluate_options)
        kwargs["extra_points"] = [*kwargs.get("extra_points", ()), *self.extra_points]
        if feasibility:
            kwargs["first"] = list(self._hot)
            kwargs["stop_below"] = self.required
        if self.problem.space is not None:
            kwargs["space"] = self.problem.space
        ev = evaluate_envelope(self.problem.scenario, self.envelope, x, self.fidelity, **kwargs)
        if not ev.complete or ev.worst_margin < self.required:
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

    @property
    def best_feasible(self) -> bool:
        return self.best is not None and self.best[0][0] == 0.0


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


def _compass(search: EnvelopeSearch, x0: np.ndarray, step: float, min_step: float) -> tuple[np.ndarray, int]:
    """Compass (pattern) search in the unit box from the feasible ``x0``: accept the first coordinate move
    that
    lowers J and stays feasible, halve the step when none does; returns (design, iterations)."""
    bounds = search.problem.bounds
    u = np.clip(bounds.to_unit(x0), -1.0, 1.0)
    j = search.problem.objective(bounds.from_unit(u))
    nit = 0
    while step >= min_step and not search.exhausted:
        nit += 1
        moved = False
        # lighter first: less mass, then the arms towards the coupler's centre of mass, then the other ways
        x = bounds.from_unit(u)
        toward = [-np.sign(x[1]) or -1.0, -np.sign(x[2]) or -1.0]
        directions = [(0, -1.0), (1, toward[0]), (2, toward[1]), (0, 1.0), (1, -toward[0]), (2, -toward[1])]
        for i, sign in directions:
            trial = u.copy()
            trial[i] = np.clip(trial[i] + sign * step, -1.0, 1.0)
            jt = search.problem.objective(bounds.from_unit(trial))
            if jt >= j or np.array_equal(trial, u):
                continue
            if search.feasible(bounds.from_unit(trial)):
                u, j, moved = trial, jt, True
                break
        if not moved:
            step *= 0.5
    return bounds.from_unit(u), nit


def _repair_points(verification: Any, limit: int = 6) -> list[EnvelopePoint]:
    """The failing points of a verification that go back into the search: the worst of each dip (points
    within 2 % in speed on the same clearance and stiffness count as one), at most ``limit``, worst first."""
    chosen: list[EnvelopePoint] = []
    for p in verification.failing:
        q = p.point
        if any(
            c.clearance == q.clearance
            and c.stiffness == q.stiffness
            and abs(c.omega - q.omega) <= 0.02 * q.omega
            for c in chosen
        ):
            continue
        chosen.append(q)
        if len(chosen) == limit:
            break
    return chosen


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
            "repair_step": 0.05,
            "max_repairs": 3,
            "verify": True,
            "verify_options": {},
        },
        name,
    )
    if "ladder" not in (options or {}):  # a chart may bring its own default (simulated-flypast: from 0)
        opts["ladder"] = getattr(chart_margin(opts["chart"]), "default_ladder", opts["ladder"])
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
    )
    chart_calls: Counter[str] = Counter()
    family: dict[float, OptimizeResult] = {}

    def on_chart(margin: float) -> np.ndarray:
        """The lightest design whose chart margin over the envelope is >= margin (SLSQP, warm-started)."""
        if margin not in family:
            below = [m for m in family if m < margin]
            x0 = family[max(below)].x if below else None
            res = robust_design(
                problem,
                envelope,
                method="envelope-chart-slsqp",
                requirement=requirement,
                options={"chart": opts["chart"], "margin": margin, **({"x0": x0} if x0 is not None else {})},
            )
            chart_calls.update(res.simulator_calls)
            family[margin] = res
        return family[margin].x

    stages: list[dict[str, Any]] = []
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
                if search.feasible(on_chart(m)):
                    hi = m
                    break
                lo = m
            if hi is None:
                break
            for _ in range(int(opts["bisections"])):
                mid = 0.5 * ((lo if lo is not None else 0.0) + hi)
                if search.feasible(on_chart(mid)):
                    hi = mid
                else:
                    lo = mid
            stages.append(
                {
                    "stage": f"calibrate {attempt}",
                    "chart_margin": hi,
                    "J": problem.objective(on_chart(hi)),
                    "required": search.required,
                    "simulator_calls": int(sum(search.calls.values())),
                }
            )
            # 2. pattern search from the calibrated design, feasible moves only
            x, n = _compass(search, on_chart(hi), float(opts["step"]), float(opts["min_step"]))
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
            verification = verify_design(
                problem, envelope, x, requirement, **{"stop_at_failure": True, **opts["verify_options"]}
            )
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
            search.repair(_repair_points(verification), float(opts["repair_step"]))
            repairs += 1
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
                f": the dense verification still fails after {repairs} repair(s) (its failing points "
                "joined the search and the enforced requirement was raised each time)"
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
