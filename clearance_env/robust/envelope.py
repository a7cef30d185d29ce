r"""The operating envelope of a design and the evaluation of a counterweight over it (docs: robust-design).

A counterweight is designed for one mechanism but runs over a range of conditions: crank speeds
``omega in [omega_lo, omega_hi]``, a radial clearance that grows with wear ``e in [e_lo, e_hi]`` and an
uncertain
contact stiffness ``k in [k_lo, k_hi]`` (with a given contact law, damping ratio and friction). An
:class:`OperatingEnvelope` holds those ranges (a single value is a degenerate range).

Robust requirement (:class:`RobustRequirement`): at every point of the envelope contact is kept with

    min_t F_n(t) / mean_theta |R_nominal(theta)|  >=  min_force_ratio      (default 0.1)

over the steady window of a simulation (:class:`clearance_env.simulation.statistics.ContactStatistics`,
``min_force_ratio``). The quantity optimizers see is the *worst contact margin* over the evaluated points,
``min_p contact_margin_p``, with ``contact_margin = min_force_ratio`` while contact is kept and
``-free_flight_fraction`` when it is lost (continuous at a quasi-static onset; the requirement is
``worst margin >= min_force_ratio``). A simulation that fails counts as margin -1.

Point set of one evaluation (:func:`envelope_points`, then the omega search of :func:`evaluate_envelope`):

* the corners of the box spanned by the non-degenerate ranges (up to 2^3 = 8 points);
* the centre: arithmetic mean of omega, geometric mean of clearance and stiffness (quantities that span
  decades: the h-parameters scale as ``e^(-1/3)``, the contact group as ``k / omega^2``);
* a 1-D search along omega at the clearance and stiffness of the worst of those points: ``omega_samples``
  interior points equally spaced, then the two midpoints beside the worst sample. Loss is not monotone in
  omega: at constant clearance ``h1`` does not depend on omega (the nominal force scales as omega^2 and its
  rate
  as omega^3), but the contact group ``Pi ~ k T^2 / M0`` does (T the flypast time scale, ``Pi ~
  omega^-2``), so the
  worst speed may lie inside the range.

Every point is simulated with ``revolutions`` crank revolutions, the first ``transient_revolutions`` discarded
(defaults 4 and 1). Contact must be *kept with margin*, so the requirement is decided on the steady
revolutions
seen: a design that keeps contact over them with margin gives a margin reproducible to 1e-3 under a tolerance
change (tests/robust). A design near the onset may still lose contact in a later revolution (the tangential
motion of a frictionless journal on its pin is undamped; the centred start excites it): the verification
(:mod:`clearance_env.robust.verify`) therefore simulates more revolutions at more points than the search.

Deterministic: the points and the simulations depend only on the arguments.

Simulations run ahead (:class:`Lookahead`, ``evaluate_envelope(lookahead=...)``): the evaluation is a serial
order of simulations, each point's decided by the results before it (the screening stops at the first point
below ``stop_below``; the omega line is the worst point's). The simulations of that order that are already
known (the remaining corners and centre; the line's samples; both midpoints) run up to ``workers`` at a time
in worker processes, and the evaluation takes their results in its own order, one at a time, as the serial
code does: a point it would not have reached (after the first failing one) is dropped, never counted nor
returned. A simulation is a pure function of its arguments (the same numbers in any process), so the result,
its points and its count of simulator calls are those of the serial evaluation whatever the worker count.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Callable, Hashable, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from dataclasses import dataclass, field, replace
from functools import partial
from typing import Any, Generic, TypeVar

import numpy as np
from numpy.typing import ArrayLike

from .._validate import require_integer
from ..contact import CONTACT_LAWS as _LAW_TABLE
from ..params import CLEARANCE_RANGE, CONTACT_LAWS, CONTACT_STIFFNESS_RANGE, MAX_OMEGA, Scenario
from ..simulation.grid import check_run_arguments
from ..simulation.registry import get_simulator, simulator_names
from ..simulation.statistics import ContactStatistics

__all__ = [
    "FAILED_MARGIN",
    "EnvelopeEvaluation",
    "EnvelopePoint",
    "Lookahead",
    "OperatingEnvelope",
    "PointResult",
    "RobustRequirement",
    "envelope_points",
    "evaluate_envelope",
    "evaluate_point",
]

ENVELOPE_JOINT_FIELDS = ("clearance", "stiffness", "law", "damping_ratio", "friction")
"""The envelope's fields that a clearance joint follows (or keeps fixed, :attr:`OperatingEnvelope.fixed`)."""

FAILED_MARGIN = -1.0
"""Contact margin charged to a point whose simulation failed (a full revolution of free flight)."""


def _range(
    owner: str, name: str, value: float | Sequence[float], low: float, high: float
) -> tuple[float, float]:
    """``value`` (one number or a pair) as an ordered pair inside [low, high]."""
    if isinstance(value, int | float) and not isinstance(value, bool):
        pair = (value, value)
    else:
        try:
            pair = tuple(value)  # type: ignore[arg-type]
        except TypeError:
            raise ValueError(f"{owner}.{name} = {value!r} must be a number or a pair (low, high)") from None
        if len(pair) == 1:
            pair = (pair[0], pair[0])
    if len(pair) != 2 or any(isinstance(v, bool) for v in pair):
        raise ValueError(f"{owner}.{name} = {value!r} must be a number or a pair (low, high)")
    try:
        lo, hi = float(pair[0]), float(pair[1])
    except (TypeError, ValueError):
        raise ValueError(
            f"{owner}.{name} = {value!r} must be a number or a pair (low, high) of numbers"
        ) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and low <= lo <= hi <= high):
        raise ValueError(
            f"{owner}.{name} = {value!r} must be a number or a pair low <= high inside [{low:g}, {high:g}]"
        )
    return lo, hi


@dataclass(frozen=True)
class OperatingEnvelope:
    """Ranges of the operating conditions a design must hold contact over (module docstring).

    A single number is a degenerate range. Ranges are closed intervals ``(low, high)``.

    Examples
    --------
    >>> env = OperatingEnvelope(omega=(80.0, 150.0), clearance=(5e-5, 3e-4))
    >>> env.dimensions
    ('omega', 'clearance')
    """

    omega: tuple[float, float] = (100.0, 100.0)
    """Crank speed range [rad/s], inside (0, 1e4]."""
    clearance: tuple[float, float] = (5e-5, 5e-5)
    """Radial clearance range [m] (wear makes it grow), inside [1e-7, 1e-2]."""
    stiffness: tuple[float, float] | None = None
    """Contact stiffness range (k [N/m] for the Kelvin-Voigt laws, K [N/m^n] for ``"ln"``), inside [1e3,
    1e15];
    None: the default stiffness of ``law``."""
    law: str = "kv"
    """Contact law, one of ``"kv"``, ``"kv-eq32"``, ``"ln"``."""
    damping_ratio: float = 0.1
    """zeta [-] of the Kelvin-Voigt laws, in [0, 10]."""
    friction: float = 0.0
    """Coulomb friction coefficient mu [-] of the joint, in [0, 2]."""
    fixed: tuple[tuple[str, tuple[str, ...]], ...] = ()
    """Clearance joints that do not follow some of the envelope's contact fields: pairs ``(joint name, fields)``,
    the fields among ``ENVELOPE_JOINT_FIELDS`` (``clearance``, ``stiffness``, ``law``, ``damping_ratio``,
    ``friction``) that keep that joint's own value at every point. A clearance joint not named here (all of them
    by default) takes every field at every point: several clearance joints wear, and are as stiff, together."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        try:
            fixed = tuple((str(n), tuple(str(f) for f in fs)) for n, fs in dict(self.fixed).items())
        except (TypeError, ValueError):
            raise ValueError(
                f"{own}.fixed = {self.fixed!r} must be pairs (joint name, fields) with fields among "
                f"{ENVELOPE_JOINT_FIELDS}"
            ) from None
        for name, fs in fixed:
            bad = [f for f in fs if f not in ENVELOPE_JOINT_FIELDS]
            if bad:
                raise ValueError(
                    f"{own}.fixed[{name!r}] = {fs!r}: {bad[0]!r} is not an envelope field; allowed: "
                    f"{ENVELOPE_JOINT_FIELDS}"
                )
        object.__setattr__(self, "fixed", fixed)
        if not isinstance(self.law, str) or self.law not in _LAW_TABLE:
            raise ValueError(f"{own}.law = {self.law!r} is not a known contact law; allowed: {CONTACT_LAWS}")
        object.__setattr__(self, "omega", _range(own, "omega", self.omega, 1e-300, MAX_OMEGA))
        if self.omega[0] <= 0.0:
            raise ValueError(f"{own}.omega = {self.omega!r} must lie in (0, {MAX_OMEGA:g}] rad/s")
        object.__setattr__(self, "clearance", _range(own, "clearance", self.clearance, *CLEARANCE_RANGE[:2]))
        k = _LAW_TABLE[self.law].default_stiffness if self.stiffness is None else self.stiffness
        object.__setattr__(self, "stiffness", _range(own, "stiffness", k, *CONTACT_STIFFNESS_RANGE[:2]))
        for name, low, high in (("damping_ratio", 0.0, 10.0), ("friction", 0.0, 2.0)):
            v = getattr(self, name)
            if (
                isinstance(v, bool)
                or not isinstance(v, int | float)
                or not (math.isfinite(v) and low <= v <= high)
            ):
                raise ValueError(f"{own}.{name} = {v!r} must be a number in [{low:g}, {high:g}]")
            object.__setattr__(self, name, float(v))

    @classmethod
    def around(cls, scenario: Scenario, **ranges: Any) -> OperatingEnvelope:
        """The degenerate envelope of ``scenario`` (its speed, clearance and contact), with ``ranges``
        replacing
        fields (e.g. ``omega=(80, 150)``)."""
        c = scenario.joint.contact
        base: dict[str, Any] = {
            "omega": scenario.omega,
            "clearance": scenario.clearance,
            "stiffness": c.stiffness,
            "law": c.law,
            "damping_ratio": c.damping_ratio,
            "friction": c.friction,
        }
        if "law" in ranges and "stiffness" not in ranges:
            base["stiffness"] = None
        base.update(ranges)
        return cls(**base)

    @property
    def dimensions(self) -> tuple[str, ...]:
        """Names of the non-degenerate ranges, in the order omega, clearance, stiffness."""
        return tuple(
            n for n in ("omega", "clearance", "stiffness") if getattr(self, n)[0] < getattr(self, n)[1]
        )

    @property
    def centre(self) -> EnvelopePoint:
        """Arithmetic centre in omega, geometric centre in clearance and stiffness."""
        return EnvelopePoint(
            0.5 * (self.omega[0] + self.omega[1]),
            math.sqrt(self.clearance[0] * self.clearance[1]),
            math.sqrt(self.stiffness[0] * self.stiffness[1]),  # type: ignore[index]
        )

    def scenario_at(self, base: Scenario, point: EnvelopePoint) -> Scenario:
        """``base`` at envelope point ``point`` with the envelope's contact law, damping and friction.

        Every clearance joint of ``base`` (``base.clearance_joints``) takes the point's clearance and stiffness
        and the envelope's law, damping ratio and friction, except the fields :attr:`fixed` names for it."""
        sc = base.with_omega(point.omega).with_clearance(point.clearance)
        if not self.fixed and not base.extra_joints:
            return sc.with_contact(
                law=self.law,
                stiffness=point.stiffness,
                damping_ratio=self.damping_ratio,
                friction=self.friction,
            )
        fixed = dict(self.fixed)
        joints = []
        for j in base.clearance_joints:
            keep = fixed.get(j.name, ())
            c = j.contact
            changes = {
                "law": self.law,
                "stiffness": point.stiffness,
                "damping_ratio": self.damping_ratio,
                "friction": self.friction,
            }
            contact = replace(c, **{k: v for k, v in changes.items() if k not in keep})
            joints.append(
                replace(j, clearance=j.clearance if "clearance" in keep else point.clearance, contact=contact)
            )
        return replace(sc, joint=joints[0], extra_joints=tuple(joints[1:]))

    def as_dict(self) -> dict[str, Any]:
        return {
            "omega": list(self.omega),
            "clearance": list(self.clearance),
            "stiffness": list(self.stiffness),  # type: ignore[arg-type]
            "law": self.law,
            "damping_ratio": self.damping_ratio,
            "friction": self.friction,
            **({"fixed": {n: list(fs) for n, fs in self.fixed}} if self.fixed else {}),
        }


@dataclass(frozen=True)
class RobustRequirement:
    """At every envelope point contact is kept with min F_n / mean nominal bearing force >=
    ``min_force_ratio``."""

    min_force_ratio: float = 0.1
    """Required normalized minimum contact force [-], in (0, 1]."""

    def __post_init__(self) -> None:
        v = self.min_force_ratio
        if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and 0.0 < v <= 1.0):
            raise ValueError(f"RobustRequirement.min_force_ratio = {v!r} must be a number in (0, 1]")
        object.__setattr__(self, "min_force_ratio", float(v))


@dataclass(frozen=True, order=True)
class EnvelopePoint:
    """One operating point: crank speed [rad/s], radial clearance [m], contact stiffness."""

    omega: float
    clearance: float
    stiffness: float

    def as_dict(self) -> dict[str, float]:
        return {"omega": self.omega, "clearance": self.clearance, "stiffness": self.stiffness}


def envelope_points(envelope: OperatingEnvelope) -> list[EnvelopePoint]:
    """The corners of the envelope's box and its centre (deduplicated, corners first)."""
    axes = [sorted(set(getattr(envelope, n))) for n in ("omega", "clearance", "stiffness")]
    pts = [EnvelopePoint(w, e, k) for w in axes[0] for e in axes[1] for k in axes[2]]
    c = envelope.centre
    if c not in pts:
        pts.append(c)
    return pts


@dataclass(frozen=True)
class PointResult:
    """The simulation of one design at one envelope point."""

    point: EnvelopePoint
    margin: float
    """Signed contact margin [-] (``contact_margin`` of the statistics; -1 when the simulation failed)."""
    min_force: float
    """Minimum contact force over the steady window [N]."""
    min_force_ratio: float
    """``min_force / reference_force`` [-]."""
    loss_events_per_rev: float
    reference_force: float
    """Mean nominal bearing force [N]."""
    status: int = 0
    message: str = ""
    statistics: ContactStatistics | None = field(default=None, repr=False, compare=False)
    joint: str = ""
    """The clearance joint of these numbers: the worst one (the scenario's single joint with one)."""
    joint_margins: dict[str, float] = field(default_factory=dict, compare=False)
    """Each clearance joint's margin at this point (simulated contact margin, or the chart's physical margin
    with the other joints ideal)."""

    def as_dict(self) -> dict[str, Any]:
        return {
            **self.point.as_dict(),
            "margin": self.margin,
            "min_force": self.min_force,
            "min_force_ratio": self.min_force_ratio,
            "loss_events_per_rev": self.loss_events_per_rev,
            "reference_force": self.reference_force,
            "status": self.status,
            "message": self.message,
            "joint": self.joint,
            "joint_margins": dict(self.joint_margins),
        }


@dataclass(frozen=True)
class EnvelopeEvaluation:
    """A design evaluated over the envelope at one fidelity."""

    design: tuple[float, ...]
    """(m [kg], a [m], b [m]), or the design vector of a counterweight space (:attr:`names`)."""
    fidelity: str
    worst_margin: float
    """Smallest contact margin over the points [-]."""
    worst_point: EnvelopePoint
    points: tuple[PointResult, ...]
    simulator_calls: dict[str, int]
    """Simulations run for this evaluation, by fidelity."""
    wall_time_s: float = field(default=0.0, compare=False)
    complete: bool = True
    """False when the evaluation stopped at the first point below ``stop_below`` (the design fails there)."""
    names: tuple[str, ...] = ("m", "a", "b")
    """Names of the design's components (a counterweight space's ``body.field``)."""

    @property
    def worst(self) -> PointResult:
        """The result at the worst point."""
        return min(self.points, key=lambda p: p.margin)

    def satisfies(self, requirement: RobustRequirement) -> bool:
        """True when every point keeps contact with the required normalized minimum force."""
        return all(p.status == 0 and p.loss_events_per_rev == 0.0 for p in self.points) and (
            self.worst_margin >= requirement.min_force_ratio
        )

    def as_dict(self) -> dict[str, Any]:
        return {
            "design": dict(zip(self.names, self.design, strict=True)),
            "fidelity": self.fidelity,
            "worst_margin": self.worst_margin,
            "worst_point": self.worst_point.as_dict(),
            "points": [p.as_dict() for p in self.points],
            "simulator_calls": dict(self.simulator_calls),
            "wall_time_s": self.wall_time_s,
            "complete": self.complete,
        }


_DEFAULT_SAMPLES = 360
"""Output samples per revolution of the envelope simulations (the statistics do not depend on it)."""

T = TypeVar("T")


def _call(fn: Callable[[], T]) -> T:
    """``fn()``: the task of a worker process (a top-level function, so that it pickles)."""
    return fn()


class Lookahead(Generic[T]):
    """Simulations run ahead of a serial order in worker processes and handed out in that order.

    A serial algorithm that screens (stops at its first failing simulation) or picks its next simulation from
    the results so far asks for one result at a time (:meth:`__call__`). :meth:`ahead` says which simulations
    it will probably ask for next, in order: up to ``workers`` of them (the one asked for included) run at once
    in ``pool``. The caller gets exactly the results it asks for, in its order, so what it computes from them
    (which simulations it runs, counts and keeps) is the serial algorithm's; a simulation run ahead that it
    never asks for is dropped by :meth:`close`. This holds when a task is a pure function of its arguments
    (a numba simulation gives the same numbers in any process). ``pool`` None (one worker): each task runs
    when asked for, in this process.

    Parameters
    ----------
    pool : concurrent.futures.Executor or None
        ``workers`` worker processes (:func:`clearance_env.robust.verify.worker_pool`), or None.
    workers : int
        Tasks run at once, in [1, 256] (1 when ``pool`` is None).
    """

    def __init__(self, pool: Executor | None, workers: int) -> None:
        require_integer("workers", workers, 1, 256)
        self.pool = pool if workers > 1 else None
        self.workers = workers if pool is not None else 1
        self._plan: list[tuple[Hashable, Callable[[], T]]] = []
        self._futures: dict[Hashable, Future[T]] = {}
        self.runs = 0
        """Tasks run in the pool (those asked for and those run ahead)."""
        self.used = 0
        """Of them, the ones asked for (``runs - used`` were run ahead in vain)."""

    def ahead(self, tasks: Sequence[tuple[Hashable, Callable[[], T]]]) -> None:
        """The tasks ``(key, fn)`` probably asked for next, in order (replaces the previous plan); the first of
        them that are not running start while workers are free."""
        if self.pool is None:
            return
        self._plan = list(tasks)
        self._fill()

    def __call__(self, key: Hashable, fn: Callable[[], T]) -> T:
        """The result of task ``key`` (``fn()``): its run ahead's, waited for, or run now."""
        if self.pool is None:
            return fn()
        if key not in self._futures:
            self._submit(key, fn)
        target = self._futures[key]
        while not target.done():
            self._fill()
            wait([f for f in self._futures.values() if not f.done()], return_when=FIRST_COMPLETED)
        del self._futures[key]
        self._plan = [t for t in self._plan if t[0] != key]
        self._fill()
        self.used += 1
        return target.result()

    def close(self) -> None:
        """Drop every result not asked for (a queued task is cancelled, a running one finishes unseen)."""
        for f in self._futures.values():
            if f.cancel():
                self.runs -= 1
        self._futures.clear()
        self._plan = []

    def _submit(self, key: Hashable, fn: Callable[[], T]) -> None:
        assert self.pool is not None
        self._futures[key] = self.pool.submit(_call, fn)
        self.runs += 1

    def _fill(self) -> None:
        running = sum(not f.done() for f in self._futures.values())
        for key, fn in self._plan:
            if running >= self.workers:
                break
            if key not in self._futures:
                self._submit(key, fn)
                running += 1


def evaluate_point(
    base: Scenario,
    envelope: OperatingEnvelope,
    design: ArrayLike,
    point: EnvelopePoint,
    fidelity: str = "rigid",
    *,
    revolutions: float = 4.0,
    transient_revolutions: float = 1.0,
    simulation_options: dict[str, Any] | None = None,
    samples_per_revolution: int = _DEFAULT_SAMPLES,
    space: Any = None,
) -> PointResult:
    """Simulate ``design`` (m, a, b) on ``base`` at ``point`` of ``envelope`` with the simulator ``fidelity``.

    A failed simulation (status -1, or a ValueError/ArithmeticError of the model) gives margin -1 and its
    message. ``space`` (a :class:`.mechanism_file.CounterweightSpace`): ``design`` is its vector instead.
    """
    sc = envelope.scenario_at(_designed(base, design, space), point)
    sim = get_simulator(fidelity)
    try:
        res = sim.simulate(
            sc,
            revolutions=revolutions,
            transient_revolutions=transient_revolutions,
            samples_per_revolution=samples_per_revolution,
            **(simulation_options or {}),
        )
    except (ValueError, ArithmeticError) as exc:
        return PointResult(
            point,
            FAILED_MARGIN,
            0.0,
            0.0,
            math.inf,
            math.nan,
            status=-1,
            message=str(exc),
            joint=sc.joint.name,
        )
    st = res.statistics
    joint = str(res.joint)
    margins = {k: float(v.contact_margin) for k, v in res.joint_statistics.items()}
    if not res.success:
        return PointResult(
            point,
            FAILED_MARGIN,
            0.0,
            0.0,
            math.inf,
            st.reference_force,
            status=-1,
            message=res.message,
            statistics=st,
            joint=joint,
            joint_margins={k: FAILED_MARGIN for k in margins},
        )
    return PointResult(
        point,
        float(st.contact_margin),
        float(st.min_contact_force),
        float(st.min_force_ratio),
        float(st.loss_events_per_rev),
        float(st.reference_force),
        message=res.message,
        statistics=st,
        joint=joint,
        joint_margins=margins,
    )


def _chart_point(
    base: Scenario, envelope: OperatingEnvelope, design: ArrayLike, point: EnvelopePoint, space: Any = None
) -> PointResult:
    """The chart's prediction at one point: the smallest physical margin h1 / h1* - 1 over the flypasts; with
    several clearance joints, each joint's with the other joints ideal, the smallest over the joints."""
    from ..haines._mechanism import mean_joint_load
    from ..haines.hparams import haines_parameters

    full = envelope.scenario_at(_designed(base, design, space), point)
    results = []
    for name in full.clearance_joint_names:
        sc = full.only_joint(name) if full.extra_joints else full
        ha = haines_parameters(sc)
        pm = min(fp.physical_margin for fp in ha.flypasts)
        ref = float(mean_joint_load(sc))
        ru = ha.critical_flypast.Ru
        results.append((float(pm), name, float(ru), ref))
    margins = {name: pm for pm, name, _, _ in results}
    pm, name, ru, ref = min(results, key=lambda r: r[0])
    return PointResult(
        point, pm, ru, ru / ref, 1.0 if pm < 0 else 0.0, ref, joint=name, joint_margins=margins
    )


def _designed(base: Scenario, design: ArrayLike, space: Any) -> Scenario:
    """``base`` at ``design``: (m, a, b) of the coupler's counterweight, or the vector of ``space``."""
    if space is not None:
        return space.scenario_for(base, _design(design, space))
    m, a, b = _design(design)
    return base.with_design(m, a, b)


def _design(design: ArrayLike, space: Any = None) -> tuple[float, ...]:
    x = np.asarray(design, dtype=float).reshape(-1)
    if space is not None:
        if x.shape != (space.size,) or not np.all(np.isfinite(x)):
            raise ValueError(
                f"design = {np.asarray(design).tolist()} must be {space.size} finite numbers "
                f"({', '.join(space.names)})"
            )
        for v, value in zip(space.variables, x, strict=True):
            if v.field == "mass" and value < 0.0:
                raise ValueError(f"design {v.name} = {float(value)!r} must be >= 0 [kg]")
        return tuple(float(v) for v in x)
    if x.shape != (3,) or not np.all(np.isfinite(x)):
        raise ValueError(f"design = {np.asarray(design).tolist()} must be three finite numbers (m, a, b)")
    if x[0] < 0.0:
        raise ValueError(f"design mass m = {x[0]!r} must be >= 0 [kg]")
    return float(x[0]), float(x[1]), float(x[2])


def omega_search_points(envelope: OperatingEnvelope, samples: int) -> list[float]:
    """``samples`` interior crank speeds of the envelope, equally spaced (none for a single speed)."""
    lo, hi = envelope.omega
    if hi <= lo or samples <= 0:
        return []
    return [lo + (hi - lo) * (i + 1) / (samples + 1) for i in range(samples)]


def evaluate_envelope(
    base: Scenario,
    envelope: OperatingEnvelope,
    design: ArrayLike,
    fidelity: str = "rigid",
    *,
    omega_samples: int = 3,
    revolutions: float = 4.0,
    transient_revolutions: float = 1.0,
    simulation_options: dict[str, Any] | None = None,
    extra_points: Sequence[EnvelopePoint] = (),
    first: Sequence[EnvelopePoint] = (),
    stop_below: float | None = None,
    space: Any = None,
    lookahead: Lookahead[PointResult] | None = None,
) -> EnvelopeEvaluation:
    """Evaluate ``design`` = (m, a, b) on the mechanism of ``base`` over ``envelope`` (module docstring).

    Parameters
    ----------
    base : Scenario
        The mechanism (its counterweight, speed, clearance and contact are replaced).
    envelope : OperatingEnvelope
    design : array_like
        (m [kg], a [m], b [m]).
    fidelity : str
        A registered simulator (``"rigid"``, ``"flexible"``) or ``"chart"`` (Haines' prediction, no
        simulation:
        the margin is then the chart's physical margin ``h1 / h1* - 1``, a different scale).
    omega_samples : int
        Interior speeds of the 1-D omega search (0: no search), in [0, 64].
    revolutions, transient_revolutions : float
        Simulated revolutions and those discarded as transient.
    simulation_options : dict, optional
        Further keyword arguments of the simulator (e.g. ``links=FlexibleLinks(...)``, ``options=...``).
    extra_points : sequence of EnvelopePoint
        Points evaluated besides the standard set (e.g. the verification grid).
    first : sequence of EnvelopePoint
        Points evaluated before the others (e.g. the worst points of earlier designs).
    stop_below : float, optional
        Stop at the first point whose margin is below it (a feasibility test: the design fails there). The
        result is then ``complete=False`` and its worst margin an upper bound of the full evaluation's.
    space : CounterweightSpace, optional
        The design space of ``design`` (:class:`clearance_env.robust.mechanism_file.CounterweightSpace`; n
        variables ``body.field``); None: ``design`` is the coupler's (m, a, b).
    lookahead : Lookahead, optional
        Runs the simulations that the serial order will probably ask for next in worker processes (module
        docstring, "Simulations run ahead"); the result is the serial one. It is keyed by point: one per
        design. None: every simulation in this process, when its turn comes.

    Returns
    -------
    EnvelopeEvaluation
    """
    t0 = time.perf_counter()
    if not isinstance(base, Scenario):
        raise ValueError(f"base = {base!r} must be a Scenario")
    if not isinstance(envelope, OperatingEnvelope):
        raise ValueError(f"envelope = {envelope!r} must be an OperatingEnvelope")
    allowed = ("chart", *simulator_names())
    if fidelity not in allowed:
        raise ValueError(f"fidelity = {fidelity!r} must be one of {allowed}")
    if isinstance(omega_samples, bool) or not isinstance(omega_samples, int) or not 0 <= omega_samples <= 64:
        raise ValueError(f"omega_samples = {omega_samples!r} must be an integer in [0, 64]")
    check_run_arguments(revolutions, transient_revolutions, _DEFAULT_SAMPLES)
    if simulation_options and fidelity != "chart":
        get_simulator(fidelity).check_arguments(
            simulation_options, exclude=("revolutions", "transient_revolutions", "samples_per_revolution")
        )
    x = _design(design, space)
    calls: Counter[str] = Counter()
    done: dict[EnvelopePoint, PointResult] = {}

    def simulation(pt: EnvelopePoint) -> Callable[[], PointResult]:
        return partial(
            evaluate_point,
            base,
            envelope,
            x,
            pt,
            fidelity,
            revolutions=revolutions,
            transient_revolutions=transient_revolutions,
            simulation_options=simulation_options,
            space=space,
        )

    def run(pt: EnvelopePoint) -> PointResult:
        if pt not in done:
            if fidelity == "chart":
                done[pt] = _chart_point(base, envelope, x, pt, space)
            elif lookahead is not None:
                done[pt] = lookahead(pt, simulation(pt))
            else:
                done[pt] = simulation(pt)()
            calls[fidelity] += 1
        return done[pt]

    def ahead(points: Sequence[EnvelopePoint]) -> None:
        if lookahead is not None and fidelity != "chart":
            lookahead.ahead([(p, simulation(p)) for p in dict.fromkeys(points) if p not in done])

    search_omega = fidelity != "chart" and omega_samples > 0 and envelope.omega[0] < envelope.omega[1]

    def line_of(worst: EnvelopePoint) -> list[EnvelopePoint]:
        """The omega search's samples on the line of ``worst``."""
        return [
            EnvelopePoint(w, worst.clearance, worst.stiffness)
            for w in omega_search_points(envelope, omega_samples)
        ]

    complete = True
    order = [*first, *envelope_points(envelope), *extra_points]
    for i, pt in enumerate(order):
        if lookahead is not None and pt not in done:
            # the rest of the order, then the omega line of the worst point so far (a guess: the line is
            # the worst point's of the whole order)
            guess = min(done.values(), key=lambda r: (r.margin, r.point)).point if done else pt
            ahead([*order[i:], *(line_of(guess) if search_omega else [])])
        if stop_below is not None and run(pt).margin < stop_below:
            complete = False
            break
        run(pt)
    if complete and search_omega:
        worst = min(done.values(), key=lambda r: (r.margin, r.point)).point
        line = line_of(worst)
        ahead(line)
        results = [run(p) for p in line]
        i = int(np.argmin([r.margin for r in results]))
        ws = [envelope.omega[0], *(p.omega for p in line), envelope.omega[1]]
        middles = [
            EnvelopePoint(w, worst.clearance, worst.stiffness)
            for w in (0.5 * (ws[i] + ws[i + 1]), 0.5 * (ws[i + 1] + ws[i + 2]))
        ]
        ahead(middles)
        for p in middles:
            if stop_below is not None and min(r.margin for r in done.values()) < stop_below:
                complete = False
                break
            run(p)
    pts = tuple(done.values())
    worst_r = min(pts, key=lambda r: (r.margin, r.point))
    return EnvelopeEvaluation(
        design=x,
        fidelity=fidelity,
        worst_margin=float(worst_r.margin),
        worst_point=worst_r.point,
        points=pts,
        simulator_calls=dict(calls),
        wall_time_s=time.perf_counter() - t0,
        complete=complete,
        names=("m", "a", "b") if space is None else tuple(space.names),
    )
