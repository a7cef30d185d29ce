r"""The one verification of a robust design: a dense, refined, steady-state check on the flexible model that
cannot miss a narrow resonance dip (docs: robust-design, "Dense verification").

Why dense: the links' bending modes meet crank harmonics ``n omega`` (:mod:`clearance_env.robust.campbell`),
so the per-revolution minimum contact force dips over speed bands about ``2 zeta omega`` wide (``zeta`` about
1 % for the lowest, crank+coupler, mode of the preset: 1.9 rad/s at 95 rad/s). A grid of a few speeds falls
between them.

Algorithm (:func:`verify_design`):

1. **Neighbourhood.** A one-point envelope is verified over a default robustness neighbourhood (omega +- 10 %,
   clearance x 0.8-1.2, stiffness x 0.5-2) with a warning, unless ``neighbourhood=False`` (then only the
   warning).
2. **Dense pass.** Speeds on a geometric grid of ratio ``1 + resolution * 2 zeta_min`` (the Campbell
   diagram's relative step: one sample inside every half-power band) from the lowest to the highest speed,
   at every combination of ``clearances`` clearances and ``stiffnesses`` stiffnesses (geometric, the
   extremes included; default 2 x 2: the extremes).
3. **Refinement along omega.** On each (clearance, stiffness) line, every local minimum of the
   steady-state minimum-force curve, and every convex bend (second difference > ``bend``: the shoulder of
   an undersampled dip), below ``requirement + refine_margin``, the lowest ``max_dips`` per line, is
   refined by golden-section search on its bracket of neighbouring speeds to ``0.1`` of the local step.
4. **The other dimensions where the curve says so.** At the worst refined point, interior clearances and
   stiffnesses (3 each, geometric) are evaluated; when one is lower than the extremes there, a
   golden-section search in log(clearance) / log(stiffness) finds its minimum and omega is refined again
   on that line.
5. **Worst point and neighbourhood.** The worst point (smallest steady contact margin) is reported with
   the points at +- half and one local step in omega and x/÷ 1.1 in clearance and 1.5 in stiffness
   (inside the envelope).

Steady state, not a transient (:class:`SteadyState`, :func:`steady_point`): each point is simulated for
``revolutions`` revolutions from the centred start; the per-revolution minimum of the sampled normal force
(0 in a revolution with a contact loss) must vary by at most ``tolerance`` x the mean nominal bearing force
over the last ``window`` revolutions; if not, the run is repeated with twice the revolutions, up to
``max_revolutions``. The point is judged on the last ``window`` revolutions only (their exact statistics:
the simulator's ``transient_revolutions`` is set so that its steady window is exactly them): minimum
contact force, loss events, contact margin. The earlier revolutions are start-up, reported separately
(their minimum, from the samples, excluding the first revolution whose start is artificial), and neither
pass nor fail a design. The per-revolution minima come from 9000 samples per revolution with a parabolic
refinement (:func:`sampled_minimum`): the force can pass through a sharp V-shaped minimum about 0.3 ms wide.
A point that has not converged at the cap is judged on its last window and flagged. With clearance at several
joints the criterion holds at every joint, each joint's per-revolution minima over its own mean nominal force
(``extras["joint_histories"]`` of the run); the reported ``per_revolution`` and the judged numbers are the worst
joint's.

The design *passes* when every evaluated point keeps contact over its steady window (successful run, no
loss event) with ``min_force_ratio`` at least the requirement's.

Point evaluation is one function of a list of points (:class:`PointEvaluator`; :class:`SimulatorEvaluator` runs
:func:`steady_point` on the simulator registry in ``workers`` processes), so that a faster or warm-started
simulator can be dropped in without touching the algorithm.

Warm starts (:class:`WarmStartEvaluator`, on request, ``warm_start=True``; the default is the cold starts above). The
steady running is periodic in the crank angle and depends continuously on omega away from a bifurcation, so the final
state of a steady run at ``omega_0`` (at a whole number of revolutions, crank angle 0 mod 2 pi; its displacements as
they are, its rates times ``omega / omega_0``: :meth:`clearance_env.flexible.FlexibleState.at_speed`) is a start at
``omega`` that is already close to its periodic solution, where the centred, undeformed start is not. The points of
one call are grouped by everything but omega (clearance and stiffness: the design is the evaluator's), ordered by
omega and chained; a point starts from the nearest known state of its group within a relative speed step
``max_speed_step`` (default 5 %: the dense pass's step is 2 % at the preset), else cold. A warm point runs
``warm_revolutions`` revolutions (default ``revolutions``, the cold start's first run); while its last ``window``
per-revolution minima spread by more than ``tolerance`` it is continued from its final state until the revolutions
since its start have doubled, up to ``max_revolutions``: the criterion, the judged window (the last ``window``
revolutions of the run, the simulator's exact statistics) and the start-up record (the revolutions since the warm
start, the first excluded) are the cold start's. The saving is in the points that need more than their first run:
fewer of them (the start is nearer the periodic solution), and continued rather than run again from the start. Shorter
first runs save little more and judge worse: the switch of speed leaves a transient whose error in the per-revolution
minimum shrinks by about half each revolution near a dip, and a window that still holds it passes the spread test low
(on the line of 300 um, 5e7 N/m of examples/paper.toml's committed design, 33 speeds: 6 revolutions, 282 revolutions
in all and a judged minimum ratio up to 0.013 from the cold start's; 8, 304 and 0.006; cold, 424). What it assumes:
the neighbour's periodic solution lies in the basin of the point's; where several steady solutions coexist (a
clearance joint can have them near contact loss) a warm start may settle on another branch than the centred start,
which the criterion cannot see. Both starts pass the same spread test, which admits a slow drift: on the committed
paper design's verification (docs: robust-design, "Warm starts along omega") the judged ratios of the two agree within
0.006 at all common points but one inside the worst dip, 0.018 apart (the warm one 0.020 below a 32-revolution run),
for the same verdict and worst point at 85 % of the CPU time. The agreement within the criterion's tolerance at that
dip is tested (tests/robust/test_warm_verify.py). Because of that one point the cold verification stays the default: a
verdict must not rest on a start that can judge 0.02 low at a dip. Only the flexible slider-crank with one clearance
joint returns a final state; other models' points start cold.
"""

from __future__ import annotations

import math
import os
import signal
import threading
import time
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike

from .._validate import require_integer
from ..design import CounterweightProblem
from ..params import CLEARANCE_RANGE, CONTACT_STIFFNESS_RANGE, Scenario
from ..simulation.registry import get_simulator, simulator_names
from .envelope import FAILED_MARGIN, EnvelopePoint, OperatingEnvelope, RobustRequirement

__all__ = [
    "DEFAULT_NEIGHBOURHOOD",
    "PointEvaluator",
    "SimulatorEvaluator",
    "SteadyPoint",
    "SteadyState",
    "Verification",
    "WarmStartEvaluator",
    "dense_speeds",
    "golden_section",
    "sampled_minimum",
    "steady_chain",
    "steady_point",
    "verify_design",
    "worker_pool",
]

DEFAULT_NEIGHBOURHOOD = {"omega": (0.9, 1.1), "clearance": (0.8, 1.2), "stiffness": (0.5, 2.0)}
"""Factors of the robustness neighbourhood of a one-point envelope."""

_GOLD = 0.5 * (math.sqrt(5.0) - 1.0)


def _init_worker(parent_pid: int) -> None:
    """In a worker process of :func:`worker_pool`: Ctrl-C is the driver's (it stops the pool; a worker that
    raised KeyboardInterrupt too would only print a traceback), and the worker exits with its driver."""
    from ..sweep.executors import exit_with_parent

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    exit_with_parent(parent_pid)


def worker_pool(workers: int) -> ProcessPoolExecutor:
    """``workers`` spawned worker processes, started now, each with one thread per thread pool (OpenMP, BLAS,
    numba's parallel layer: :func:`clearance_env.sweep.executors.thread_environment`), so that the workers do
    not oversubscribe the cores; Ctrl-C is left to the driver, and a worker exits with it. The caller shuts
    it down."""
    import multiprocessing

    from ..sweep.executors import thread_environment

    require_integer("workers", workers, 1, 256)
    saved = {k: os.environ.get(k) for k in thread_environment(1)}
    os.environ.update(thread_environment(1))
    # a worker is spawned with Ctrl-C ignored (inherited through exec: a Ctrl-C while it imports the package
    # would print a traceback), in the main thread only (signal handlers are the main thread's)
    main = threading.current_thread() is threading.main_thread()
    handler = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        pool = ProcessPoolExecutor(
            workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_init_worker,
            initargs=(os.getpid(),),
        )
        started = [pool.submit(int, i) for i in range(workers)]  # one process each, spawned now
    finally:
        if main:
            signal.signal(signal.SIGINT, handler)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    for f in started:
        f.result()
    return pool


@dataclass(frozen=True)
class SteadyState:
    """Convergence criterion of the per-revolution minimum contact force (module docstring)."""

    revolutions: int = 8
    """Revolutions of the first run, in [window + 2, max_revolutions]."""
    max_revolutions: int = 24
    """Cap, in [revolutions, 200]."""
    window: int = 3
    """Steady revolutions judged, in [2, 20]."""
    tolerance: float = 0.01
    """Largest spread of the per-revolution minimum over the window, as a fraction of the mean nominal
    bearing force, in (0, 1]."""
    samples_per_revolution: int = 9000
    """Output samples per revolution of the sampled per-revolution minima, in [90, 36000]. The contact
    force can pass through a sharp V-shaped minimum (about 0.3 ms wide at the preset, 95 rad/s, 300 um): at
    1800 samples the sampled minimum missed it by 7 N, at 9000 by 0.4 N (after the parabolic refinement
    of :func:`sampled_minimum`); the run's cost does not depend on it."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        for name, low, high in (
            ("window", 2, 20),
            ("revolutions", self.window + 2, 200),
            ("max_revolutions", self.revolutions, 200),
            ("samples_per_revolution", 90, 36000),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or not low <= v <= high:
                raise ValueError(f"{own}.{name} = {v!r} must be an integer in [{low}, {high}]")
        t = self.tolerance
        if isinstance(t, bool) or not isinstance(t, int | float) or not (math.isfinite(t) and 0.0 < t <= 1.0):
            raise ValueError(f"{own}.tolerance = {t!r} must be a number in (0, 1]")

    def as_dict(self) -> dict[str, Any]:
        return {
            "revolutions": self.revolutions,
            "max_revolutions": self.max_revolutions,
            "window": self.window,
            "tolerance": self.tolerance,
            "samples_per_revolution": self.samples_per_revolution,
        }


@dataclass(frozen=True)
class SteadyPoint:
    """One envelope point simulated to steady state (module docstring)."""

    point: EnvelopePoint
    margin: float
    """Contact margin over the steady window (``min_force_ratio``, or ``-free_flight_fraction`` when contact
    is lost; -1 for a failed run)."""
    min_force: float
    """Minimum contact force over the steady window [N] (exact, from the simulator's statistics)."""
    min_force_ratio: float
    loss_events_per_rev: float
    """Loss events per revolution in the steady window."""
    reference_force: float
    revolutions: int
    """Revolutions simulated (of the last run)."""
    converged: bool
    per_revolution: tuple[float, ...] = ()
    """Sampled minimum force ratio of each revolution (0 where contact was lost)."""
    startup_min_force_ratio: float = math.nan
    """Smallest sampled minimum over the start-up revolutions (the first excluded)."""
    startup_loss_revolutions: int = 0
    """Start-up revolutions (the first excluded) with a contact loss."""
    status: int = 0
    message: str = ""
    joint: str = ""
    """The clearance joint of these numbers: the worst one (the scenario's single joint with one)."""
    joint_margins: dict[str, float] = field(default_factory=dict, compare=False)
    """Each clearance joint's steady contact margin at this point."""
    revolutions_simulated: int = field(default=0, compare=False)
    """Every revolution simulated for this point, the runs the criterion rejected included (0: not recorded)."""
    warm_from: float | None = field(default=None, compare=False)
    """Crank speed [rad/s] of the steady run whose final state started this point (a warm start); None: the
    centred, undeformed start."""

    def passes(self, requirement: RobustRequirement) -> bool:
        return (
            self.status == 0
            and self.loss_events_per_rev == 0.0
            and self.min_force_ratio >= requirement.min_force_ratio
        )

    def as_dict(self) -> dict[str, Any]:
        return {
            **self.point.as_dict(),
            "margin": self.margin,
            "min_force": self.min_force,
            "min_force_ratio": self.min_force_ratio,
            "loss_events_per_rev": self.loss_events_per_rev,
            "reference_force": self.reference_force,
            "revolutions": self.revolutions,
            "converged": self.converged,
            "startup_min_force_ratio": self.startup_min_force_ratio,
            "startup_loss_revolutions": self.startup_loss_revolutions,
            "status": self.status,
            "message": self.message,
            "joint": self.joint,
            "joint_margins": dict(self.joint_margins),
            "revolutions_simulated": self.revolutions_simulated,
            "warm_from": self.warm_from,
        }


def _failed(point: EnvelopePoint, revolutions: int, message: str, ref: float = math.nan) -> SteadyPoint:
    return SteadyPoint(
        point, FAILED_MARGIN, 0.0, 0.0, math.inf, ref, revolutions, False, status=-1, message=message
    )


def sampled_minimum(values: np.ndarray) -> float:
    """Minimum of equally spaced samples, refined by the parabola through the smallest sample and its two
    neighbours (never above the smallest sample, never below 0 for a force)."""
    v = np.asarray(values, dtype=float)
    i = int(np.argmin(v))
    low = float(v[i])
    if 0 < i < v.size - 1:
        a, b, c = float(v[i - 1]), low, float(v[i + 1])
        curv = a - 2.0 * b + c
        if curv > 0.0:
            low = max(b - (a - c) ** 2 / (8.0 * curv), 0.0 if b >= 0.0 else -math.inf)
    return min(low, float(v[i]))


def steady_point(
    task: tuple[Scenario, OperatingEnvelope, EnvelopePoint, str, dict[str, Any], SteadyState],
) -> SteadyPoint:
    """Simulate ``(scenario with the design, envelope, point, fidelity, simulator options, criterion)`` to
    steady state (module docstring). A top-level function: worker processes import it."""
    return _steady_cold(task)[0]


def _steady_cold(
    task: tuple[Scenario, OperatingEnvelope, EnvelopePoint, str, dict[str, Any], SteadyState],
) -> tuple[SteadyPoint, Any]:
    """:func:`steady_point` from the centred start, and the final state of its last run (``extras["final_state"]``,
    None when the simulator returns none or the run failed)."""
    base, envelope, point, fidelity, options, crit = task
    sc = envelope.scenario_at(base, point)
    sim = get_simulator(fidelity)
    n = crit.samples_per_revolution
    revs = crit.revolutions
    simulated = 0
    while True:
        try:
            res = sim.simulate(
                sc,
                revolutions=float(revs),
                transient_revolutions=float(revs - crit.window),
                samples_per_revolution=n,
                **options,
            )
        except (ValueError, ArithmeticError) as exc:
            return replace(_failed(point, revs, str(exc)), revolutions_simulated=simulated + revs), None
        simulated += revs
        ref = float(res.statistics.reference_force)
        if not res.success:
            failed = _failed(point, revs, res.message, ref)
            return replace(failed, joint=str(res.joint), revolutions_simulated=simulated), None
        per, lost, joints = _revolution_minima(res, sc, revs, n)
        converged = _settled(per, joints, crit)
        if converged or revs >= crit.max_revolutions:
            break
        revs = min(2 * revs, crit.max_revolutions)
    return _judged(point, res, per, lost, revs, converged, crit, simulated), res.extras.get("final_state")


def _steady_warm(
    task: tuple[Scenario, OperatingEnvelope, EnvelopePoint, str, dict[str, Any], SteadyState],
    state: Any,
    state_omega: float,
    first: int,
) -> tuple[SteadyPoint, Any]:
    """The point of ``task`` started from ``state``, the final state of a steady run at ``state_omega`` (its rates
    scaled to the point's speed by the simulator), with ``first`` revolutions; while the criterion is not met the
    run is continued from its final state until the revolutions since the start have doubled (up to
    ``max_revolutions``), and the last ``window`` revolutions are judged (module docstring, warm starts)."""
    base, envelope, point, fidelity, options, crit = task
    sc = envelope.scenario_at(base, point)
    sim = get_simulator(fidelity)
    n = crit.samples_per_revolution
    per: list[float] = []
    lost: list[bool] = []
    joints: list[list[float]] = []
    revs, add, start = 0, first, state
    while True:
        try:
            res = sim.simulate(
                sc,
                revolutions=float(add),
                transient_revolutions=float(add - crit.window),
                samples_per_revolution=n,
                initial_state=start,
                **options,
            )
        except (ValueError, ArithmeticError) as exc:
            failed = _failed(point, revs + add, str(exc))
            return replace(failed, revolutions_simulated=revs + add, warm_from=state_omega), None
        ref = float(res.statistics.reference_force)
        if not res.success:
            failed = _failed(point, revs + add, res.message, ref)
            return replace(
                failed, joint=str(res.joint), revolutions_simulated=revs + add, warm_from=state_omega
            ), None
        p, lo, js = _revolution_minima(res, sc, add, n, first_is_start=revs == 0)
        per, lost = per + p, lost + lo
        joints = js if not joints else [a + b for a, b in zip(joints, js, strict=True)]
        revs += add
        converged = _settled(per, joints, crit)
        add = min(revs, crit.max_revolutions - revs)
        start = res.extras.get("final_state")
        if converged or add < crit.window or start is None:
            break
    judged = _judged(point, res, per, lost, revs, converged, crit, revs)
    return replace(judged, warm_from=float(state_omega)), start


def _revolution_minima(
    res: Any, sc: Scenario, revs: int, n: int, first_is_start: bool = True
) -> tuple[list[float], list[bool], list[list[float]]]:
    """Per-revolution minima of a run (:func:`_per_revolution`) and, with clearance at several joints, each
    joint's on its own mean nominal force."""
    ref = float(res.statistics.reference_force)
    per, lost = _per_revolution(
        np.asarray(res.normal_force), np.asarray(res.in_contact), ref, revs, n, first_is_start
    )
    joints = []
    if sc.extra_joints:  # every joint's per-revolution minima must have settled, each on its own force
        for name, hist in res.extras["joint_histories"].items():
            per_j, _ = _per_revolution(
                np.asarray(hist["force"])[:, 2],
                np.asarray(hist["in_contact"]),
                float(res.joint_statistics[name].reference_force),
                revs,
                n,
                first_is_start,
            )
            joints.append(per_j)
    return per, lost, joints


def _settled(per: list[float], joints: list[list[float]], crit: SteadyState) -> bool:
    """The criterion at the worst joint's and at every joint's per-revolution minima."""
    return _spread_ok(per, crit) and all(_spread_ok(p, crit) for p in joints)


def _judged(
    point: EnvelopePoint,
    res: Any,
    per: list[float],
    lost: list[bool],
    revs: int,
    converged: bool,
    crit: SteadyState,
    simulated: int,
) -> SteadyPoint:
    """The point judged on the steady window of ``res`` (the last ``crit.window`` of ``revs`` revolutions)."""
    st = res.statistics
    startup = per[1 : revs - crit.window]
    return SteadyPoint(
        point=point,
        margin=float(st.contact_margin),
        min_force=float(st.min_contact_force),
        min_force_ratio=float(st.min_force_ratio),
        loss_events_per_rev=float(st.loss_events_per_rev),
        reference_force=float(st.reference_force),
        revolutions=int(revs),
        converged=bool(converged),
        per_revolution=tuple(per),
        startup_min_force_ratio=float(min(startup)) if startup else math.nan,
        startup_loss_revolutions=int(sum(lost[1 : revs - crit.window])),
        message=res.message,
        joint=str(res.joint),
        joint_margins={k: float(v.contact_margin) for k, v in res.joint_statistics.items()},
        revolutions_simulated=int(simulated),
    )


def _per_revolution(
    force: np.ndarray, in_contact: np.ndarray, ref: float, revs: int, n: int, first_is_start: bool = True
) -> tuple[list[float], list[bool]]:
    """Each revolution's sampled minimum normal force over ``ref`` and whether contact was lost in it (the
    first revolution of a run from a start never counts as lost: its start is artificial; ``first_is_start``
    False for a run continuing another); ``n`` samples a revolution."""
    contact = in_contact.astype(bool)
    per: list[float] = []
    lost: list[bool] = []
    for k in range(revs):
        seg = slice(k * n, (k + 1) * n + 1)
        per.append(sampled_minimum(force[seg]) / ref if force[seg].size else math.nan)
        lost.append(bool((k > 0 or not first_is_start) and not contact[seg].all()))
    return per, lost


def _spread_ok(per: list[float], crit: SteadyState) -> bool:
    """The steady-state criterion: the last ``crit.window`` per-revolution minima within ``crit.tolerance``."""
    tail = per[-crit.window :]
    return bool(max(tail) - min(tail) <= crit.tolerance)


class PointEvaluator(Protocol):
    """Evaluates a list of envelope points of one design to steady state (the verification's only access
    to a simulator)."""

    def __call__(self, points: Sequence[EnvelopePoint]) -> list[SteadyPoint]: ...


class SimulatorEvaluator:
    """:func:`steady_point` for each point on a registered simulator, in ``workers`` processes (cached).

    Parameters
    ----------
    base : Scenario
        The mechanism with the design's counterweight.
    envelope : OperatingEnvelope
        Contact law, damping and friction of the points.
    fidelity : str
        A registered simulator (default ``"flexible"``).
    simulation_options : dict, optional
        Further simulator arguments (e.g. ``links=FlexibleLinks(...)``).
    criterion : SteadyState, optional
    workers : int
        Worker processes (spawned once, kept until :meth:`close`); 1 runs in this process.
    executor : concurrent.futures.Executor, optional
        Run in these ``workers`` processes (e.g. a design run's :func:`worker_pool`, shared with its search)
        instead of spawning them; :meth:`close` leaves it open.
    """

    def __init__(
        self,
        base: Scenario,
        envelope: OperatingEnvelope,
        fidelity: str = "flexible",
        simulation_options: dict[str, Any] | None = None,
        criterion: SteadyState | None = None,
        workers: int = 1,
        executor: Executor | None = None,
    ) -> None:
        if fidelity not in simulator_names():
            raise ValueError(f"fidelity = {fidelity!r} must be one of {simulator_names()}")
        require_integer("workers", workers, 1, 256)
        self.base, self.envelope, self.fidelity = base, envelope, fidelity
        self.options = dict(simulation_options or {})
        self.criterion = criterion or SteadyState()
        self.workers = workers
        self.cache: dict[EnvelopePoint, SteadyPoint] = {}
        self._pool: Executor | None = executor
        self._own_pool = executor is None

    def _map(self, points: list[EnvelopePoint]) -> list[SteadyPoint]:
        tasks = [(self.base, self.envelope, p, self.fidelity, self.options, self.criterion) for p in points]
        return self._pool_map(steady_point, tasks)

    def _pool_map(self, fn: Callable[[Any], Any], tasks: list[Any]) -> list[Any]:
        """``[fn(t) for t in tasks]`` in the worker processes (in this one with 1 worker or 1 task)."""
        if self.workers == 1 or len(tasks) <= 1:
            return [fn(t) for t in tasks]
        if self._pool is None:
            self._pool = worker_pool(self.workers)
        return list(self._pool.map(fn, tasks))

    def __call__(self, points: Sequence[EnvelopePoint]) -> list[SteadyPoint]:
        new = list(dict.fromkeys(p for p in points if p not in self.cache))
        for p, r in zip(new, self._map(new), strict=True):
            self.cache[p] = r
        return [self.cache[p] for p in points]

    def close(self) -> None:
        """Stop the worker processes this evaluator started (a shared ``executor`` stays open)."""
        if self._pool is not None and self._own_pool:
            self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool = None if self._own_pool else self._pool


_ChainLink = tuple[EnvelopePoint, Any, float | None, bool]
"""One point of a warm-start chain: (point, start state, its speed, continue from the previous point)."""


def steady_chain(
    task: tuple[Scenario, OperatingEnvelope, str, dict[str, Any], SteadyState, int, list[_ChainLink]],
) -> list[tuple[SteadyPoint, Any]]:
    """The points of one warm-start chain in order (:class:`WarmStartEvaluator`): ``(scenario with the design,
    envelope, fidelity, simulator options, criterion, first revolutions of a warm point, links)``; each link
    starts from its given state, or from the previous point's final state, or (no state) cold. Returns each
    point's :class:`SteadyPoint` and final state. A top-level function: worker processes import it."""
    base, envelope, fidelity, options, crit, first, links = task
    out: list[tuple[SteadyPoint, Any]] = []
    prev_state, prev_omega = None, None
    for point, state, omega0, chained in links:
        if chained:
            state, omega0 = prev_state, prev_omega
        one = (base, envelope, point, fidelity, options, crit)
        if state is None or omega0 is None:
            r, end = _steady_cold(one)
        else:
            r, end = _steady_warm(one, state, omega0, first)
        out.append((r, end))
        prev_state, prev_omega = end, point.omega
    return out


class WarmStartEvaluator(SimulatorEvaluator):
    """:class:`SimulatorEvaluator` with warm starts along omega (module docstring, "Warm starts").

    The points of one call are grouped by (clearance, stiffness) (the design and everything else being the
    evaluator's) and ordered by omega; each point starts from the final state of the nearest point of its group
    whose state is known (evaluated earlier, or its predecessor in the chain) when their speeds differ by at most
    ``max_speed_step`` (relative), else cold. A warm point first runs ``warm_revolutions`` revolutions and is
    then held to the criterion exactly as a cold one (continued until the revolutions since its start double, up
    to ``max_revolutions``). Chains are distributed over the workers whole: the numbers do not depend on
    ``workers``. A simulator or scenario whose results carry no ``extras["final_state"]`` (every model but the
    flexible slider-crank with one clearance joint) gives no state: its points all start cold.

    Parameters
    ----------
    base, envelope, fidelity, simulation_options, criterion, workers, executor
        As for :class:`SimulatorEvaluator`.
    warm_revolutions : int, optional
        Revolutions of a warm point's first run, in [window + 1, criterion.revolutions] (default
        ``criterion.revolutions``, the cold start's; module docstring for shorter runs).
    max_speed_step : float
        Largest relative speed difference ``|ln(omega / omega_0)|`` of a warm start, in (0, 0.5] (default 0.05:
        2.5 steps of the preset's dense pass).
    """

    def __init__(
        self,
        base: Scenario,
        envelope: OperatingEnvelope,
        fidelity: str = "flexible",
        simulation_options: dict[str, Any] | None = None,
        criterion: SteadyState | None = None,
        workers: int = 1,
        warm_revolutions: int | None = None,
        max_speed_step: float = 0.05,
        executor: Executor | None = None,
    ) -> None:
        super().__init__(base, envelope, fidelity, simulation_options, criterion, workers, executor)
        crit = self.criterion
        w = crit.revolutions if warm_revolutions is None else warm_revolutions
        if (
            isinstance(w, bool)
            or not isinstance(w, int | np.integer)
            or not crit.window + 1 <= w <= crit.revolutions
        ):
            raise ValueError(
                f"warm_revolutions = {warm_revolutions!r} must be an integer in [window + 1, revolutions] = "
                f"[{crit.window + 1}, {crit.revolutions}]"
            )
        s = max_speed_step
        if isinstance(s, bool) or not isinstance(s, int | float) or not (math.isfinite(s) and 0.0 < s <= 0.5):
            raise ValueError(f"max_speed_step = {max_speed_step!r} must be a number in (0, 0.5]")
        self.warm_revolutions = int(w)
        self.max_speed_step = float(s)
        self.states: dict[tuple[float, float], list[tuple[float, Any]]] = {}
        """Final states of the evaluated points by (clearance, stiffness): (omega, state)."""

    def chains(self, points: Sequence[EnvelopePoint]) -> list[list[_ChainLink]]:
        """The warm-start chains of ``points`` (class docstring), longest first."""
        groups: dict[tuple[float, float], list[EnvelopePoint]] = {}
        for p in points:
            groups.setdefault((p.clearance, p.stiffness), []).append(p)
        chains: list[list[_ChainLink]] = []
        for key, pts in groups.items():
            known = self.states.get(key, [])
            chain: list[_ChainLink] = []
            prev: EnvelopePoint | None = None
            for p in sorted(pts, key=lambda q: q.omega):
                gap, state, w0 = min(
                    ((abs(math.log(p.omega / w)), s, w) for w, s in known),
                    key=lambda t: t[0],
                    default=(math.inf, None, None),
                )
                gap_prev = math.inf if prev is None else abs(math.log(p.omega / prev.omega))
                if gap_prev <= self.max_speed_step and gap_prev < gap:
                    chain.append((p, None, None, True))
                else:
                    chain = [(p, state, w0, False) if gap <= self.max_speed_step else (p, None, None, False)]
                    chains.append(chain)
                prev = p
        return sorted(chains, key=len, reverse=True)

    def _map(self, points: list[EnvelopePoint]) -> list[SteadyPoint]:
        tasks = [
            (self.base, self.envelope, self.fidelity, self.options, self.criterion, self.warm_revolutions, c)
            for c in self.chains(points)
        ]
        found: dict[EnvelopePoint, SteadyPoint] = {}
        for chain in self._pool_map(steady_chain, tasks):
            for r, end in chain:
                found[r.point] = r
                if end is not None:
                    self.states.setdefault((r.point.clearance, r.point.stiffness), []).append(
                        (r.point.omega, end)
                    )
        return [found[p] for p in points]


def dense_speeds(omega: tuple[float, float], relative_step: float) -> np.ndarray:
    """Geometric speed grid from ``omega[0]`` to ``omega[1]`` whose ratio is at most ``1 + relative_step``."""
    lo, hi = omega
    if not (math.isfinite(relative_step) and relative_step > 0.0):
        raise ValueError(f"relative_step = {relative_step!r} must be a positive number")
    if hi <= lo:
        return np.array([lo])
    n = max(2, math.ceil(math.log(hi / lo) / math.log1p(relative_step)) + 1)
    return np.geomspace(lo, hi, n)


def golden_section(
    brackets: list[tuple[float, float]],
    f: Callable[[list[tuple[int, float]]], list[float]],
    xtol: Sequence[float],
) -> list[tuple[float, float, list[tuple[float, float]]]]:
    """Golden-section minimization on every bracket at once: each iteration evaluates one new abscissa per
    unfinished bracket in one call ``f([(bracket index, x), ...])`` (a batch the evaluator can run in
    parallel), until each bracket is shorter than its ``xtol``. Returns, per bracket, ``(x_min, f_min,
    [(x, f) evaluated])`` (the smallest value seen)."""
    state = []
    first: list[tuple[int, float]] = []
    for j, (a, b) in enumerate(brackets):
        c, d = b - _GOLD * (b - a), a + _GOLD * (b - a)
        state.append([a, b, c, d, None, None, []])
        first += [(j, c), (j, d)]
    vals = f(first) if first else []
    for i, s in enumerate(state):
        s[4], s[5] = vals[2 * i], vals[2 * i + 1]
        s[6] += [(s[2], s[4]), (s[3], s[5])]
    while True:
        active = [i for i, s in enumerate(state) if s[1] - s[0] > xtol[i]]
        if not active:
            break
        xs = []
        for i in active:
            a, b, c, d, fc, fd, _ = state[i]
            if fc <= fd:  # minimum in [a, d]
                state[i][1], state[i][3], state[i][5] = d, c, fc
                state[i][2] = state[i][1] - _GOLD * (state[i][1] - a)
                xs.append(state[i][2])
            else:  # minimum in [c, b]
                state[i][0], state[i][2], state[i][4] = c, d, fd
                state[i][3] = state[i][0] + _GOLD * (b - state[i][0])
                xs.append(state[i][3])
        vals = f(list(zip(active, xs, strict=True)))
        for i, x, v in zip(active, xs, vals, strict=True):
            s = state[i]
            if x == s[2]:
                s[4] = v
            else:
                s[5] = v
            s[6].append((x, v))
    out = []
    for s in state:
        x, v = min(s[6], key=lambda t: t[1])
        out.append((x, v, sorted(s[6])))
    return out


def _geometric(lo: float, hi: float, n: int) -> list[float]:
    return [lo] if hi <= lo or n == 1 else [float(v) for v in np.geomspace(lo, hi, n)]


def _neighbourhood_envelope(envelope: OperatingEnvelope) -> OperatingEnvelope:
    from dataclasses import replace

    f = DEFAULT_NEIGHBOURHOOD
    w, e, k = envelope.omega[0], envelope.clearance[0], envelope.stiffness[0]  # type: ignore[index]
    return replace(
        envelope,
        omega=(w * f["omega"][0], w * f["omega"][1]),
        clearance=(
            max(e * f["clearance"][0], CLEARANCE_RANGE.low),
            min(e * f["clearance"][1], CLEARANCE_RANGE.high),
        ),
        stiffness=(
            max(k * f["stiffness"][0], CONTACT_STIFFNESS_RANGE.low),
            min(k * f["stiffness"][1], CONTACT_STIFFNESS_RANGE.high),
        ),
    )


@dataclass(frozen=True)
class Verification:
    """Result of :func:`verify_design`."""

    design: tuple[float, ...]
    """(m [kg], a [m], b [m]), or the problem's design vector (:attr:`names`)."""
    objective: float
    """J of the problem's objective [kg m^2]."""
    passed: bool
    worst_min_force_ratio: float
    """Smallest steady normalized minimum contact force over the points [-] (0 where contact is lost)."""
    worst_margin: float
    """Smallest steady contact margin [-] (negative: contact lost somewhere)."""
    worst_point: EnvelopePoint
    points: tuple[SteadyPoint, ...]
    requirement: RobustRequirement
    fidelity: str
    revolutions: float
    """Largest number of revolutions simulated at a point."""
    simulator_calls: dict[str, int]
    coverage: dict[str, Any] = field(default_factory=dict, compare=False)
    """What was examined (speeds and resolution, clearances, stiffnesses, revolutions, dips, warnings)."""
    dips: tuple[SteadyPoint, ...] = ()
    """The refined local minima along omega, by margin."""
    neighbourhood: tuple[SteadyPoint, ...] = ()
    """The worst point's neighbours."""
    envelope: OperatingEnvelope | None = field(default=None, compare=False)
    """The envelope verified (the robustness neighbourhood of a one-point envelope)."""
    warnings: tuple[str, ...] = ()
    wall_time_s: float = field(default=0.0, compare=False)
    names: tuple[str, ...] = ("m", "a", "b")
    """Names of the design's components (:attr:`clearance_env.design.CounterweightProblem.names`)."""

    @property
    def failing(self) -> list[SteadyPoint]:
        """The points that fail the requirement, worst first."""
        return sorted((p for p in self.points if not p.passes(self.requirement)), key=lambda p: p.margin)

    @property
    def worst(self) -> SteadyPoint:
        return min(self.points, key=lambda p: (p.margin, p.point))

    def table(self) -> list[dict[str, Any]]:
        """One row per point: omega, clearance, stiffness, min force, ratio, losses/rev, revolutions, pass."""
        return [
            {**p.as_dict(), "passed": p.passes(self.requirement)}
            for p in sorted(self.points, key=lambda r: r.point)
        ]

    def as_dict(self) -> dict[str, Any]:
        return {
            "design": dict(zip(self.names, self.design, strict=True)),
            "objective": self.objective,
            "passed": self.passed,
            "worst_min_force_ratio": self.worst_min_force_ratio,
            "worst_margin": self.worst_margin,
            "worst_point": self.worst_point.as_dict(),
            "min_force_ratio_required": self.requirement.min_force_ratio,
            "fidelity": self.fidelity,
            "revolutions": self.revolutions,
            "simulator_calls": dict(self.simulator_calls),
            "wall_time_s": self.wall_time_s,
            "coverage": self.coverage,
            "dips": [p.as_dict() for p in self.dips],
            "neighbourhood": [p.as_dict() for p in self.neighbourhood],
            "warnings": list(self.warnings),
            "points": self.table(),
        }


def verify_design(
    problem: CounterweightProblem,
    envelope: OperatingEnvelope,
    design: ArrayLike,
    requirement: RobustRequirement | None = None,
    *,
    fidelity: str = "flexible",
    clearances: int = 2,
    stiffnesses: int = 2,
    resolution: float = 1.0,
    criterion: SteadyState | None = None,
    refine_margin: float = 0.25,
    bend: float = 0.02,
    max_dips: int = 3,
    neighbourhood: bool = True,
    workers: int = 2,
    simulation_options: dict[str, Any] | None = None,
    evaluator: PointEvaluator | None = None,
    relative_step: float | None = None,
    stop_at_failure: bool = False,
    progress: Callable[[str], object] | None = None,
    warm_start: bool = False,
    executor: Executor | None = None,
) -> Verification:
    """Verify ``design`` on ``problem``'s mechanism over ``envelope`` (module docstring).

    Parameters
    ----------
    problem : CounterweightProblem
        Mechanism (``problem.scenario``) and objective J.
    envelope : OperatingEnvelope
    design : array_like
        (m [kg], a [m], b [m]).
    requirement : RobustRequirement, optional
        Default ``min_force_ratio = 0.1``.
    fidelity : str
        The simulator (default ``"flexible"``).
    clearances, stiffnesses : int
        Values of the dense pass in each range (geometric, extremes included), each in [1, 16].
    resolution : float
        Factor on the Campbell diagram's relative step, in [0.1, 4] (smaller: denser).
    criterion : SteadyState, optional
        Steady-state convergence (default: 8 revolutions, window 3, tolerance 0.01, cap 24).
    refine_margin, bend, max_dips : float, float, int
        Refinement of the omega lines (module docstring).
    neighbourhood : bool
        Verify a one-point envelope over the default robustness neighbourhood.
    workers : int
        Worker processes of the default evaluator.
    simulation_options : dict, optional
        Further simulator arguments (e.g. ``links=FlexibleLinks(...)``).
    evaluator : PointEvaluator, optional
        Replaces the default :class:`SimulatorEvaluator` (a faster or warm-started simulator).
    relative_step : float, optional
        Replaces the Campbell diagram's relative step (non-flexible fidelities default to 0.02).
    stop_at_failure : bool
        A verdict, not a search for the worst point: the dense pass runs the lines of the largest
        clearance and smallest stiffness first, in chunks, and stops at the first chunk with a failing point;
        a design that passes the dense pass is then refined as usual (the coverage says which).
    progress : callable, optional
        Called with a one-line message after each stage.
    warm_start : bool
        True: the evaluator warm-starts each point from the steady state of its neighbour along omega
        (:class:`WarmStartEvaluator`; module docstring, "Warm starts"); False (default): every point from the
        centred start (:class:`SimulatorEvaluator`).
    executor : concurrent.futures.Executor, optional
        The default evaluator's ``workers`` processes, already running (a design run's :func:`worker_pool`,
        shared with its search; left open); None: the evaluator spawns its own and stops them at the end.

    Returns
    -------
    Verification
    """
    t0 = time.perf_counter()
    req = requirement or RobustRequirement()
    if not isinstance(req, RobustRequirement):
        raise ValueError(f"requirement = {requirement!r} must be a RobustRequirement")
    if not isinstance(envelope, OperatingEnvelope):
        raise ValueError(f"envelope = {envelope!r} must be an OperatingEnvelope")
    for name, v in (("clearances", clearances), ("stiffnesses", stiffnesses), ("max_dips", max_dips)):
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 16:
            raise ValueError(f"{name} = {v!r} must be an integer in [1, 16]")
    if (
        isinstance(resolution, bool)
        or not isinstance(resolution, int | float)
        or not 0.1 <= resolution <= 4.0
    ):
        raise ValueError(f"resolution = {resolution!r} must be a number in [0.1, 4]")
    if not isinstance(warm_start, bool):
        raise ValueError(f"warm_start = {warm_start!r} must be True or False")
    x = problem._design(design)
    base = problem.scenario_for(x)
    notes: list[str] = []
    env = envelope
    if not envelope.dimensions:
        if neighbourhood:
            env = _neighbourhood_envelope(envelope)
            notes.append(
                "the envelope is a single point: verified over the default robustness neighbourhood "
                f"(omega {env.omega[0]:.4g}-{env.omega[1]:.4g} rad/s, clearance {env.clearance[0]:.3g}-"
                f"{env.clearance[1]:.3g} m, stiffness {env.stiffness[0]:.3g}-{env.stiffness[1]:.3g})"  # type: ignore[index]
            )
        else:
            notes.append(
                "the envelope is a single point and no neighbourhood was asked for: one point verified"
            )
    for n in notes:
        warnings.warn(n, stacklevel=2)
    own = evaluator is None
    crit = criterion or SteadyState()
    ev: PointEvaluator = evaluator or (WarmStartEvaluator if warm_start else SimulatorEvaluator)(
        base, env, fidelity, simulation_options, crit, workers=workers, executor=executor
    )
    campbell = None
    try:
        if relative_step is None:
            if fidelity == "flexible":
                from .campbell import campbell_diagram

                campbell = campbell_diagram(
                    base.with_omega(env.centre.omega), (simulation_options or {}).get("links"), env.omega
                )
                relative_step = campbell.relative_step
            else:
                relative_step = 0.02
        rel = float(np.clip(resolution * relative_step, 0.002, 0.1))
        speeds = dense_speeds(env.omega, rel)
        es = _geometric(*env.clearance, clearances)
        ks = _geometric(*env.stiffness, stiffnesses)  # type: ignore[misc]
        lines = [(e, k) for e in es for k in ks]
        dense = [EnvelopePoint(float(w), e, k) for e, k in lines for w in speeds]
        say = progress or (lambda msg: None)
        say(f"verification: dense pass, {len(speeds)} speeds x {len(lines)} lines (relative step {rel:.4f})")
        if stop_at_failure:
            # screening: the lines of the largest clearance and smallest stiffness first, in chunks; stop
            # at the first chunk with a failing point
            order = sorted(dense, key=lambda p: (-p.clearance, p.stiffness, p.omega))
            chunk = 4 * max(getattr(ev, "workers", 1), 1)
            results = {}
            for i in range(0, len(order), chunk):
                part = order[i : i + chunk]
                results.update(zip(part, ev(part), strict=True))
                if any(not r.passes(req) for r in results.values()):
                    break
        else:
            results = {p: r for p, r in zip(dense, ev(dense), strict=True)}
        say(
            f"verification: dense pass done ({time.perf_counter() - t0:.0f} s), worst steady margin "
            f"{min(r.margin for r in results.values()):.3f}"
        )
        rmin = req.min_force_ratio

        def refine_lines(
            line_list: list[tuple[float, float]], around: float | None = None
        ) -> list[SteadyPoint]:
            brackets, tol, keys = [], [], []
            for e, k in line_list:
                if around is None:
                    ws = list(speeds)
                else:
                    ws = [w for w in speeds if abs(w - around) <= 2.5 * rel * around] or [around]
                    ws = sorted({*ws, around})
                m = [results[EnvelopePoint(float(w), e, k)].margin for w in ws] if around is None else None
                if around is not None:
                    lo, hi = max(env.omega[0], around * (1 - rel)), min(env.omega[1], around * (1 + rel))
                    if hi > lo:
                        brackets.append((lo, hi))
                        tol.append(0.1 * rel * around)
                        keys.append((e, k))
                    continue
                cand = []
                for i in range(len(ws)):
                    left = m[i - 1] if i > 0 else math.inf
                    right = m[i + 1] if i + 1 < len(ws) else math.inf
                    is_min = m[i] <= left and m[i] <= right
                    is_bend = 0 < i < len(ws) - 1 and (left - 2 * m[i] + right) > bend
                    if (is_min or is_bend) and m[i] < rmin + refine_margin:
                        cand.append((m[i], i))
                for _, i in sorted(cand)[:max_dips]:
                    lo, hi = ws[max(i - 1, 0)], ws[min(i + 1, len(ws) - 1)]
                    if hi > lo:
                        brackets.append((float(lo), float(hi)))
                        tol.append(0.1 * rel * ws[i])
                        keys.append((e, k))

            def f(items: list[tuple[int, float]]) -> list[float]:
                pts = [EnvelopePoint(float(w), *keys[j]) for j, w in items]
                out = ev(pts)
                for p, r in zip(pts, out, strict=True):
                    results[p] = r
                return [r.margin for r in out]

            found = []
            for j, (w, _, _) in enumerate(golden_section(brackets, f, tol) if brackets else []):
                found.append(results[EnvelopePoint(float(w), *keys[j])])
            return found

        screened = stop_at_failure and any(not r.passes(req) for r in results.values())
        dips = [] if screened else refine_lines(lines)
        worst = min(results.values(), key=lambda r: (r.margin, r.point))
        say(
            f"verification: {len(dips)} dip(s) refined ({time.perf_counter() - t0:.0f} s), worst {worst.margin:.3f}"
        )
        # the other dimensions at the worst speed: interior clearances and stiffnesses
        w0 = worst.point.omega
        extra_lines: list[tuple[float, float]] = []
        for dim, values in (
            []
            if screened
            else (
                (
                    "clearance",
                    _geometric(*env.clearance, 5)[1:-1] if env.clearance[1] > env.clearance[0] else [],
                ),
                (
                    "stiffness",
                    _geometric(*env.stiffness, 5)[1:-1] if env.stiffness[1] > env.stiffness[0] else [],
                ),  # type: ignore[misc]
            )
        ):
            if not values:
                continue
            pts = [
                EnvelopePoint(w0, v, worst.point.stiffness)
                if dim == "clearance"
                else EnvelopePoint(w0, worst.point.clearance, v)
                for v in values
            ]
            for p, r in zip(pts, ev(pts), strict=True):
                results[p] = r
            best = min(pts, key=lambda p: results[p].margin)
            if results[best].margin < worst.margin:
                vals = [getattr(p, dim) for p in pts]
                i = vals.index(getattr(best, dim))
                grid = [
                    env.clearance[0] if dim == "clearance" else env.stiffness[0],
                    *vals,  # type: ignore[index]
                    env.clearance[1] if dim == "clearance" else env.stiffness[1],
                ]  # type: ignore[index]
                lo, hi = math.log(grid[i]), math.log(grid[i + 2])

                def g(
                    items: list[tuple[int, float]], dim: str = dim, wpt: EnvelopePoint = worst.point
                ) -> list[float]:
                    pts2 = [
                        EnvelopePoint(w0, math.exp(u), wpt.stiffness)
                        if dim == "clearance"
                        else EnvelopePoint(w0, wpt.clearance, math.exp(u))
                        for _, u in items
                    ]
                    out = ev(pts2)
                    for p, r in zip(pts2, out, strict=True):
                        results[p] = r
                    return [r.margin for r in out]

                u, _, _ = golden_section([(lo, hi)], g, [0.05 * (hi - lo)])[0]
                p_new = (
                    EnvelopePoint(w0, math.exp(u), worst.point.stiffness)
                    if dim == "clearance"
                    else EnvelopePoint(w0, worst.point.clearance, math.exp(u))
                )
                extra_lines.append((p_new.clearance, p_new.stiffness))
                worst = min(results.values(), key=lambda r: (r.margin, r.point))
        if extra_lines:
            dips += refine_lines(extra_lines, around=w0)
        worst = min(results.values(), key=lambda r: (r.margin, r.point))
        # the worst point's neighbourhood
        wp = worst.point
        cand = [
            EnvelopePoint(wp.omega * (1 + s * rel), wp.clearance, wp.stiffness)
            for s in (-1.0, -0.5, 0.5, 1.0)
        ] + [EnvelopePoint(wp.omega, wp.clearance * f, wp.stiffness) for f in (1 / 1.1, 1.1)]
        cand += [EnvelopePoint(wp.omega, wp.clearance, wp.stiffness * f) for f in (1 / 1.5, 1.5)]
        nb_pts = [
            p
            for p in ([] if screened else cand)
            if env.omega[0] <= p.omega <= env.omega[1]
            and env.clearance[0] <= p.clearance <= env.clearance[1]
            and env.stiffness[0] <= p.stiffness <= env.stiffness[1]  # type: ignore[index]
        ]
        for p, r in zip(nb_pts, ev(nb_pts), strict=True):
            results[p] = r
        worst = min(results.values(), key=lambda r: (r.margin, r.point))
    finally:
        if own:
            ev.close()  # type: ignore[attr-defined]
    pts = tuple(results.values())
    passed = all(p.passes(req) for p in pts)
    worst_ratio = min(p.min_force_ratio if p.status == 0 and p.loss_events_per_rev == 0 else 0.0 for p in pts)
    all_w = sorted({p.point.omega for p in pts})
    gaps = np.diff(all_w) if len(all_w) > 1 else np.array([0.0])
    dips_sorted = tuple(sorted({d.point: d for d in dips}.values(), key=lambda d: d.margin))
    coverage = {
        "envelope": env.as_dict(),
        "speeds": {
            "range": list(env.omega),
            "dense": len(speeds),
            "dense_relative_step": rel,
            "dense_step_min": float(np.min(np.diff(speeds))) if len(speeds) > 1 else 0.0,
            "dense_step_max": float(np.max(np.diff(speeds))) if len(speeds) > 1 else 0.0,
            "distinct": len(all_w),
            "finest_spacing": float(gaps[gaps > 0].min()) if np.any(gaps > 0) else 0.0,
        },
        "clearances": sorted({p.point.clearance for p in pts}),
        "stiffnesses": sorted({p.point.stiffness for p in pts}),
        "dense_lines": [list(line) for line in lines],
        "points": len(pts),
        "revolutions": {
            "min": int(min(p.revolutions for p in pts)),
            "max": int(max(p.revolutions for p in pts)),
            "total": int(sum(p.revolutions for p in pts)),
            "simulated": int(sum(p.revolutions_simulated for p in pts)),
            "warm_started": int(sum(p.warm_from is not None for p in pts)),
            "not_converged": int(sum(not p.converged for p in pts if p.status == 0)),
            "criterion": crit.as_dict(),
        },
        "startup_losses_only": int(
            sum(p.startup_loss_revolutions > 0 and p.loss_events_per_rev == 0 for p in pts)
        ),
        "campbell": None
        if campbell is None
        else {
            "lowest_frequency": campbell.lowest_frequency,
            "min_damping_ratio": campbell.min_damping_ratio,
            "relative_step": campbell.relative_step,
            "predicted_crossings": len(campbell.crossings()),
        },
        "dips": [d.as_dict() for d in dips_sorted],
        "failing_points": int(sum(not p.passes(req) for p in pts)),
        "stopped_after_dense_pass": bool(screened),
        "warm_start": bool(isinstance(ev, WarmStartEvaluator)),
        "warnings": notes,
    }
    return Verification(
        design=x,
        objective=problem.objective(x),
        passed=passed,
        worst_min_force_ratio=float(worst_ratio),
        worst_margin=float(worst.margin),
        worst_point=worst.point,
        points=pts,
        requirement=req,
        fidelity=fidelity,
        revolutions=float(max(p.revolutions for p in pts)),
        simulator_calls={fidelity: len(pts)},
        coverage=coverage,
        dips=dips_sorted,
        neighbourhood=tuple(results[p] for p in nb_pts),
        envelope=env,
        warnings=tuple(notes),
        wall_time_s=time.perf_counter() - t0,
        names=problem.names,
    )
