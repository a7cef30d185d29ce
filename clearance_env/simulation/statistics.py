r"""Contact statistics of a clearance-joint simulation, accumulated inside the compiled integrators.

Definitions
-----------
* The joint is *in contact* while the contact force is active (``F_n > 0``; for the literal eq. (32) law, which
  may pull, while the penetration ``delta > 0``). A *contact-loss event* is a transition from contact to free
  flight; an *impact* is the reverse transition.
* Statistics are taken over the *steady window* ``t >= t_start`` (:mod:`clearance_env.simulation.grid`; by default
  the first revolution is discarded as transient: a run starts with the journal centred on the pin).
* ``loss_events_per_rev`` = losses in the window / steady revolutions; ``losses_per_revolution`` the count in each
  full steady revolution and ``loss_events_per_rev_stderr`` the standard error of their mean,
  ``std(counts, ddof=1) / sqrt(n)`` (None with fewer than two full revolutions). Successive revolutions of a
  rattling joint are correlated, so this is an indication of the spread, not a rigorous confidence bound.
* ``free_flight_fraction`` = free-flight time / window length; ``min_contact_force`` / ``max_contact_force`` =
  extremes of ``F_n`` over the window (0 while in free flight); ``peak_impact_force`` = the largest ``F_n`` in the
  contact phases that begin with an impact inside the window (0 when there is none).
* Contact safety: ``reference_force`` is the mean magnitude of the nominal (zero-clearance) bearing force over a
  revolution, ``min_force_ratio = min_contact_force / reference_force`` and the signed, continuous
  ``contact_margin``: ``min_force_ratio`` while contact is kept, ``-free_flight_fraction`` when it is lost (both
  branches tend to 0 at the onset of separation, so the margin is continuous across it).

Compiled integrators feed an accumulator array (:func:`new_accumulator`) through :func:`record_interval` and
:func:`record_transition`; :meth:`ContactStatistics.from_log` turns it into the summary. Sampled traces from
other codes use :func:`statistics_from_trace` with the same definitions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = [
    "IMPACT",
    "LOSS",
    "ContactStatistics",
    "new_accumulator",
    "push_force_sample",
    "record_interval",
    "record_transition",
    "reset_force_samples",
    "statistics_from_trace",
]

FloatArray = NDArray[np.float64]

# accumulator slots (N_LOG is public: the number of logged transitions)
_FREE_TIME = 0
_MIN_F = 1
_MAX_F = 2
_PEAK_IMPACT = 3
_PHASE_MAX = 4
_PHASE_IS_IMPACT = 5
N_LOG = 6
_ACC_SIZE = 7

LOSS = -1
IMPACT = 1


@njit(cache=True)
def new_accumulator() -> np.ndarray:
    """Fresh accumulator: free time 0, min F = +inf, max F = 0, no impact phase, empty log."""
    acc = np.zeros(_ACC_SIZE)
    acc[_MIN_F] = np.inf
    return acc


@njit(cache=True, inline="always")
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


@njit(cache=True, inline="always")
def record_transition(
    acc: np.ndarray, log_t: np.ndarray, log_kind: np.ndarray, t: float, t_start: float, kind: int
) -> bool:
    """Log a transition (``kind`` = +1 impact, -1 loss) at time ``t``; False when the log is full."""
    n = int(acc[N_LOG])
    if n >= log_t.size:
        return False
    log_t[n] = t
    log_kind[n] = kind
    acc[N_LOG] = n + 1
    acc[_PHASE_MAX] = 0.0
    acc[_PHASE_IS_IMPACT] = 1.0 if (kind == IMPACT and t >= t_start) else 0.0
    return True


@njit(cache=True, inline="always")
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


@njit(cache=True, inline="always")
def reset_force_samples(buf: np.ndarray) -> None:
    buf[4] = 0.0


@dataclass(frozen=True)
class ContactStatistics:
    """Contact-loss summary over the steady window of a run (module docstring for the definitions)."""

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
    losses_per_revolution: tuple[int, ...] = ()
    """Losses in each full steady revolution."""
    loss_events_per_rev_stderr: float | None = None
    """Standard error of the mean of ``losses_per_revolution`` (None with fewer than two full revolutions)."""
    reference_force: float = math.nan
    """Mean nominal bearing force magnitude over a revolution [N] (NaN when not known)."""

    @property
    def contact_lost(self) -> bool:
        return self.loss_events_per_rev > 0.0

    @property
    def first_loss_crank_angle_deg(self) -> float | None:
        """Crank angle of the first loss in the window, or None."""
        return self.loss_crank_angles_deg[0] if self.loss_crank_angles_deg else None

    @property
    def min_force_ratio(self) -> float:
        """``min_contact_force / reference_force`` [-] (0 when contact is lost)."""
        return self.min_contact_force / self.reference_force

    @property
    def contact_margin(self) -> float:
        """Signed, continuous contact margin [-]: ``min_force_ratio`` when kept, ``-free_flight_fraction`` when lost."""
        if self.contact_lost or self.free_flight_fraction > 0.0:
            return -self.free_flight_fraction
        return self.min_force_ratio

    @classmethod
    def from_log(
        cls,
        acc: np.ndarray,
        log_t: np.ndarray,
        log_kind: np.ndarray,
        omega: float,
        t_start: float,
        t_end: float,
        reference_force: float = math.nan,
    ) -> ContactStatistics:
        """The summary of an accumulator and its transition log (window ``[t_start, t_end]``)."""
        n = int(acc[N_LOG])
        t, kind = log_t[:n], log_kind[:n]
        window = t >= t_start
        span = max(t_end - t_start, 0.0)
        revs = span * omega / (2.0 * np.pi)
        losses = t[window & (kind == LOSS)]
        impacts = t[window & (kind == IMPACT)]
        per = 1.0 / revs if revs > 0 else 0.0
        min_f = float(acc[_MIN_F]) if np.isfinite(acc[_MIN_F]) else 0.0
        n_full = math.floor(revs + 1e-9)
        period = 2.0 * np.pi / omega
        counts = (
            np.bincount(
                np.minimum(((losses - t_start) / period).astype(np.int64), max(n_full - 1, 0)),
                minlength=n_full,
            )[:n_full]
            if n_full > 0
            else np.zeros(0, dtype=np.int64)
        )
        stderr = float(np.std(counts, ddof=1) / math.sqrt(n_full)) if n_full >= 2 else None
        return cls(
            revolutions=float(revs),
            loss_events_per_rev=losses.size * per,
            loss_crank_angles_deg=tuple(float(a) for a in np.degrees(np.mod(omega * losses, 2.0 * np.pi))),
            impacts_per_rev=impacts.size * per,
            free_flight_fraction=float(acc[_FREE_TIME] / span) if span > 0 else 0.0,
            min_contact_force=min_f,
            max_contact_force=float(acc[_MAX_F]),
            peak_impact_force=float(acc[_PEAK_IMPACT]),
            losses_per_revolution=tuple(int(c) for c in counts),
            loss_events_per_rev_stderr=stderr,
            reference_force=float(reference_force),
        )

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready summary (every field and derived quantity)."""
        ratio = self.min_force_ratio if math.isfinite(self.reference_force) else None
        margin = self.contact_margin if math.isfinite(self.reference_force) or self.contact_lost else None
        return {
            "steady_revolutions": self.revolutions,
            "loss_events_per_rev": self.loss_events_per_rev,
            "loss_events_per_rev_stderr": self.loss_events_per_rev_stderr,
            "losses_per_revolution": list(self.losses_per_revolution),
            "loss_crank_angles_deg": list(self.loss_crank_angles_deg),
            "first_loss_crank_angle_deg": self.first_loss_crank_angle_deg,
            "impacts_per_rev": self.impacts_per_rev,
            "free_flight_fraction": self.free_flight_fraction,
            "min_contact_force": self.min_contact_force,
            "max_contact_force": self.max_contact_force,
            "peak_impact_force": self.peak_impact_force,
            "reference_force": self.reference_force if math.isfinite(self.reference_force) else None,
            "min_force_ratio": ratio,
            "contact_margin": margin,
        }


def statistics_from_trace(
    t: FloatArray,
    normal_force: FloatArray,
    omega: float,
    t_start: float,
    threshold: float = 0.0,
    reference_force: float = math.nan,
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
    return ContactStatistics.from_log(acc, log_t, log_kind, omega, t_start, float(t[-1]), reference_force)
