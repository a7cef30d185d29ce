"""Simulation result type and contact-loss statistics shared by the clearance simulators.

Definitions (DESIGN.md section 4)
---------------------------------
* The joint is *in contact* while the contact force is active (``F_n > 0``; for the literal eq. (32) law:
  while ``delta > 0``). A *contact-loss event* is a transition from contact to free flight; an *impact*
  is the reverse transition.
* Statistics are taken over the *steady* part of a run, ``t >= t_start`` (by default the first
  revolution is discarded as transient: the run starts with the journal centred on the pin).
* ``loss_events_per_rev`` = losses in the steady window / steady revolutions; ``free_flight_fraction``
  = free-flight time / window length; ``min_contact_force`` / ``max_contact_force`` = extremes of ``F_n``
  over the window (0 while in free flight); ``peak_impact_force`` = the largest ``F_n`` in the contact
  phases that begin with an impact inside the window (0 when there is none).

Compiled integrators feed an accumulator array (:func:`new_accumulator`) through :func:`record_interval`
and :func:`record_transition`; :meth:`ContactStatistics.from_log` turns it into the summary. Sampled
traces from other codes use :func:`statistics_from_trace` with the same definitions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = [
    "ContactStatistics",
    "RunGrid",
    "SimulationResult",
    "check_run_arguments",
    "new_accumulator",
    "push_force_sample",
    "record_interval",
    "record_transition",
    "reset_force_samples",
    "run_grid",
    "statistics_from_trace",
    "status_message",
]

FloatArray = NDArray[np.float64]

# accumulator slots
_FREE_TIME = 0
_MIN_F = 1
_MAX_F = 2
_PEAK_IMPACT = 3
_PHASE_MAX = 4
_PHASE_IS_IMPACT = 5
_N_LOG = 6
_ACC_SIZE = 7

LOSS = -1
IMPACT = 1


@njit(cache=True)
def new_accumulator() -> np.ndarray:
    """Fresh accumulator: free time 0, min F = +inf, max F = 0, no impact phase, empty log."""
    acc = np.zeros(_ACC_SIZE)
    acc[_MIN_F] = np.inf
    return acc


@njit(cache=True)
def record_interval(
    acc: np.ndarray, t0: float, t1: float, t_start: float, active: bool, f_min: float, f_max: float
) -> None:
    """Account for ``[t0, t1]`` spent in one state, with the force extremes sampled on it."""
    if t1 <= t_start:
        return
    if active:
        if f_min < acc[_MIN_F]:
            acc[_MIN_F] = f_min
        if f_max > acc[_MAX_F]:
            acc[_MAX_F] = f_max
        if f_max > acc[_PHASE_MAX]:
            acc[_PHASE_MAX] = f_max
        if acc[_PHASE_IS_IMPACT] > 0.0 and acc[_PHASE_MAX] > acc[_PEAK_IMPACT]:
            acc[_PEAK_IMPACT] = acc[_PHASE_MAX]
    else:
        acc[_FREE_TIME] += t1 - (t0 if t0 > t_start else t_start)
        acc[_MIN_F] = 0.0


@njit(cache=True)
def record_transition(
    acc: np.ndarray, log_t: np.ndarray, log_kind: np.ndarray, t: float, t_start: float, kind: int
) -> bool:
    """Log a transition (``kind`` = +1 impact, -1 loss) at time ``t``; False when the log is full."""
    n = int(acc[_N_LOG])
    if n >= log_t.size:
        return False
    log_t[n] = t
    log_kind[n] = kind
    acc[_N_LOG] = n + 1
    acc[_PHASE_MAX] = 0.0
    acc[_PHASE_IS_IMPACT] = 1.0 if (kind == IMPACT and t >= t_start) else 0.0
    return True


@njit(cache=True)
def push_force_sample(buf: np.ndarray, t: float, f: float) -> tuple[float, float]:
    """Feed one force sample of the current contact phase; return refined (low, high) extremes.

    ``buf`` (5 floats) keeps the last two samples; when the middle of the last three is a local extremum,
    the vertex of the parabola through them refines it (so extremes converge at the integrator's order
    rather than at the sampling resolution). Call :func:`reset_force_samples` at every mode switch.
    """
    lo, hi = f, f
    if buf[4] >= 2.0:
        ta, fa, tb, fb = buf[0], buf[1], buf[2], buf[3]
        if ((fb >= fa and fb >= f) or (fb <= fa and fb <= f)) and ta < tb < t:
            d1 = (fb - fa) / (tb - ta)
            d2 = (f - fb) / (t - tb)
            a = (d2 - d1) / (t - ta)
            if a != 0.0:
                xs = 0.5 * (ta + tb) - 0.5 * d1 / a
                if ta <= xs <= t:
                    v = fa + d1 * (xs - ta) + a * (xs - ta) * (xs - tb)
                    lo = min(lo, v)
                    hi = max(hi, v)
    buf[0], buf[1], buf[2], buf[3] = buf[2], buf[3], t, f
    buf[4] = min(buf[4] + 1.0, 2.0)
    return lo, hi


@njit(cache=True)
def reset_force_samples(buf: np.ndarray) -> None:
    buf[4] = 0.0


@dataclass(frozen=True)
class ContactStatistics:
    """Contact-loss summary over the steady revolutions of a run."""

    revolutions: float
    """Steady revolutions analysed."""
    loss_events_per_rev: float
    loss_crank_angles_deg: tuple[float, ...]
    """Crank angle of every loss in the window, in [0, 360) [deg]."""
    impacts_per_rev: float
    free_flight_fraction: float
    min_contact_force: float
    """[N]"""
    max_contact_force: float
    """[N]"""
    peak_impact_force: float
    """[N]; 0 when no impact starts inside the window."""

    @property
    def contact_lost(self) -> bool:
        return self.loss_events_per_rev > 0.0

    @property
    def first_loss_crank_angle_deg(self) -> float | None:
        """Crank angle of the first loss in the window, or None."""
        return self.loss_crank_angles_deg[0] if self.loss_crank_angles_deg else None

    @classmethod
    def from_log(
        cls,
        acc: np.ndarray,
        log_t: np.ndarray,
        log_kind: np.ndarray,
        omega: float,
        t_start: float,
        t_end: float,
    ) -> ContactStatistics:
        n = int(acc[_N_LOG])
        t, kind = log_t[:n], log_kind[:n]
        window = t >= t_start
        span = max(t_end - t_start, 0.0)
        revs = span * omega / (2.0 * np.pi)
        losses = t[window & (kind == LOSS)]
        impacts = t[window & (kind == IMPACT)]
        per = 1.0 / revs if revs > 0 else 0.0
        min_f = float(acc[_MIN_F]) if np.isfinite(acc[_MIN_F]) else 0.0
        return cls(
            revolutions=float(revs),
            loss_events_per_rev=losses.size * per,
            loss_crank_angles_deg=tuple(float(a) for a in np.degrees(np.mod(omega * losses, 2.0 * np.pi))),
            impacts_per_rev=impacts.size * per,
            free_flight_fraction=float(acc[_FREE_TIME] / span) if span > 0 else 0.0,
            min_contact_force=min_f,
            max_contact_force=float(acc[_MAX_F]),
            peak_impact_force=float(acc[_PEAK_IMPACT]),
        )

    def as_dict(self) -> dict[str, Any]:
        return {
            "steady_revolutions": self.revolutions,
            "loss_events_per_rev": self.loss_events_per_rev,
            "loss_crank_angles_deg": list(self.loss_crank_angles_deg),
            "first_loss_crank_angle_deg": self.first_loss_crank_angle_deg,
            "impacts_per_rev": self.impacts_per_rev,
            "free_flight_fraction": self.free_flight_fraction,
            "min_contact_force": self.min_contact_force,
            "max_contact_force": self.max_contact_force,
            "peak_impact_force": self.peak_impact_force,
        }


def statistics_from_trace(
    t: FloatArray, normal_force: FloatArray, omega: float, t_start: float, threshold: float = 0.0
) -> ContactStatistics:
    """The same statistics from a sampled trace of ``F_n`` (contact where ``F_n > threshold``).

    Transitions are placed at the first sample of the new state; extremes are sample extremes. For traces
    produced by other codes (cross-checks); the simulators' own statistics are event-located.
    """
    t = np.asarray(t, dtype=float)
    f = np.asarray(normal_force, dtype=float)
    if t.ndim != 1 or t.shape != f.shape or t.size < 2:
        raise ValueError("t and normal_force must be 1-D arrays of the same length >= 2")
    active = f > threshold
    acc = new_accumulator()
    log_t = np.empty(t.size)
    log_kind = np.empty(t.size, dtype=np.int64)
    for i in range(1, t.size):
        if active[i] != active[i - 1]:
            record_transition(acc, log_t, log_kind, t[i], t_start, IMPACT if active[i] else LOSS)
        record_interval(
            acc,
            t[i - 1],
            t[i],
            t_start,
            bool(active[i]),
            min(f[i - 1], f[i]) if active[i - 1] else f[i],
            max(f[i - 1], f[i]),
        )
    return ContactStatistics.from_log(acc, log_t, log_kind, omega, t_start, float(t[-1]))


_STATUS_MESSAGES = {
    0: "The solver successfully reached the end of the integration interval.",
    1: "Accepted-step budget ({options}.max_steps) exhausted.",
    2: "Step size underflow: the solution could not be advanced.",
    3: "Non-finite state or error estimate.",
    4: "Transition log full ({options}.max_events): chattering contact.",
}


def status_message(status: int, options_name: str) -> str:
    """The message of a compiled integrator's status code (0 success; 1-4 failures)."""
    return _STATUS_MESSAGES[int(status)].format(options=options_name)


def check_run_arguments(revolutions: float, transient_revolutions: float, samples_per_revolution: int) -> int:
    """Validate the run length of a simulation; returns the samples per revolution as an int."""
    if not (math.isfinite(revolutions) and revolutions > 0):
        raise ValueError(f"revolutions = {revolutions!r} must be finite and > 0")
    if not (math.isfinite(transient_revolutions) and 0 <= transient_revolutions < revolutions):
        raise ValueError(
            f"transient_revolutions = {transient_revolutions!r} must lie in [0, revolutions={revolutions})"
        )
    n_per = int(samples_per_revolution)
    if n_per != samples_per_revolution or n_per < 8:
        raise ValueError(f"samples_per_revolution = {samples_per_revolution!r} must be an integer >= 8")
    return n_per


@dataclass(frozen=True)
class RunGrid:
    """Times of one simulation run and the buffers of its transition log."""

    period: float
    """One crank revolution [s]."""
    t_end: float
    """End of the run [s]."""
    t_start: float
    """Start of the steady window (statistics) [s]."""
    t_out: FloatArray
    """Uniform output times [s]."""
    log_t: FloatArray
    log_kind: NDArray[np.int64]


def run_grid(
    omega: float,
    revolutions: float,
    transient_revolutions: float,
    samples_per_revolution: int,
    max_events: int,
) -> RunGrid:
    """Validate the run length (:func:`check_run_arguments`) and lay out its times and event log."""
    n_per = check_run_arguments(revolutions, transient_revolutions, samples_per_revolution)
    period = 2.0 * np.pi / omega
    t_end = revolutions * period
    return RunGrid(
        period=period,
        t_end=t_end,
        t_start=transient_revolutions * period,
        t_out=np.linspace(0.0, t_end, round(revolutions * n_per) + 1),
        log_t=np.empty(int(max_events)),
        log_kind=np.empty(int(max_events), dtype=np.int64),
    )


@dataclass(frozen=True)
class SimulationResult:
    """Result of a clearance-joint simulation, shaped like SciPy's ``OdeResult``.

    Arrays are sampled uniformly in time (``samples_per_revolution``); statistics and events are
    computed by the integrator itself (event-located), not from the samples.
    """

    model: str
    """``"rigid"`` or ``"flexible"``."""
    status: int
    """0: reached the end; -1: integration failed (see ``message``)."""
    message: str
    nfev: int
    """Right-hand-side (or residual) evaluations."""
    nsteps: int
    """Accepted steps."""
    nrejected: int
    t: FloatArray
    """Time [s]."""
    crank_angle: FloatArray
    """omega t [rad] (not wrapped)."""
    contact_force: FloatArray
    """Force at A on the coupler from the crank pin [N], ``(n, 2)``."""
    normal_force: FloatArray
    """F_n [N]."""
    penetration: FloatArray
    """delta = |x| - e [m] (negative: inside the clearance)."""
    in_contact: NDArray[np.bool_]
    journal_offset: FloatArray
    """x: journal centre minus pin centre [m], ``(n, 2)``."""
    driving_torque: FloatArray
    """Motor torque on the crank [N m]."""
    slider_force: FloatArray
    """Normal force on the slider from its guide [N]."""
    statistics: ContactStatistics
    event_times: FloatArray = field(repr=False)
    """Every transition of the run [s]."""
    event_kinds: NDArray[np.int64] = field(repr=False)
    """+1 impact, -1 contact loss."""
    extras: dict[str, Any] = field(default_factory=dict, repr=False)
    """Model-specific outputs (e.g. elastic deflections)."""

    @property
    def success(self) -> bool:
        return self.status == 0

    @property
    def crank_angle_deg(self) -> FloatArray:
        """Crank angle wrapped to [0, 360) [deg]."""
        return np.degrees(np.mod(self.crank_angle, 2.0 * np.pi))
