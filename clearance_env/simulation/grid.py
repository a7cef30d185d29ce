"""Times of one simulation run: length, steady window, output samples and the transition-log buffers.

A run starts at ``t = 0`` and lasts ``revolutions`` crank revolutions (``T_rev = 2 pi / omega`` each). The first
``transient_revolutions`` are discarded as transient (the run starts from the centred journal); the *steady
window* ``t >= t_start = transient_revolutions T_rev`` is where every statistic is taken
(:mod:`clearance_env.simulation.statistics`). It must hold at least one full revolution, so that every crank
angle (every flypast) is seen once in it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "ERROR_SCALES",
    "EVENTS_PER_REVOLUTION",
    "MAX_OUTPUT_SAMPLES",
    "MAX_REVOLUTIONS",
    "MIN_EVENTS",
    "MIN_STEPS",
    "STEPS_PER_CONTACT_RADIAN",
    "STEPS_PER_REVOLUTION",
    "RunBudgets",
    "RunGrid",
    "check_error_scale",
    "check_run_arguments",
    "run_budget",
    "run_grid",
    "steps_per_revolution",
]

FloatArray = NDArray[np.float64]

ERROR_SCALES = ("contact", "clearance")
"""The lengths the integrators measure the joint offset error against (``error_scale`` of
:class:`~clearance_env.rigid.IntegratorOptions` and :class:`~clearance_env.flexible.FlexibleOptions`):
``"contact"`` (default) the contact's scales of :func:`clearance_env.contact.contact_scales` (``d_ref = min(e,
static penetration under the mean bearing force)``, so a local error ``rtol`` is a force error ~ ``rtol`` times
that force); ``"clearance"`` the clearance ``e`` (the error control before the contact scales, kept to
reproduce the tolerance study: at stiff contacts its force error is up to ``k e / F`` times larger)."""


def check_error_scale(owner: str, value: object) -> str:
    """``value`` if it is one of :data:`ERROR_SCALES`, else a ValueError naming ``owner``."""
    if not isinstance(value, str) or value not in ERROR_SCALES:
        raise ValueError(f"{owner} = {value!r} must be one of {ERROR_SCALES}")
    return value


MAX_REVOLUTIONS = 10_000.0
"""Upper bound of ``revolutions`` (output buffers grow with it)."""

MAX_OUTPUT_SAMPLES = 2e7
"""Upper bound of ``revolutions * samples_per_revolution`` (output buffers)."""

STEPS_PER_REVOLUTION = 100_000
"""Default accepted-step budget per crank revolution simulated (``max_steps=None`` of the integrators'
options), or :data:`STEPS_PER_CONTACT_RADIAN` per radian of the contact's oscillation in a revolution
(``w_c T``, :func:`clearance_env.contact.contact_scales`) when that is more, and at least :data:`MIN_STEPS` in
all. Measured on the reference scenario: about 3300 (rigid) and 4100 (flexible) steps per revolution at 100
rad/s, 241000 and 327000 at 1 rad/s: the contact's time scale does not slow down with the crank, and the rigid
integrator takes about 2.6 steps per radian of the contact's oscillation (``tests/test_chunked_runs.py``). The
budget only stops a run that no longer advances."""
STEPS_PER_CONTACT_RADIAN = 50
MIN_STEPS = 5_000_000
EVENTS_PER_REVOLUTION = 200
"""Default capacity of the transition log per crank revolution (``max_events=None``; at least
:data:`MIN_EVENTS`). The reference scenario logs about 10 transitions (5 losses, 5 impacts) per revolution; a
run that fills the log is reported as chattering contact."""
MIN_EVENTS = 200_000


def run_budget(limit: int | None, per_revolution: float, minimum: int, revolutions: float) -> int:
    """A run's budget: ``limit`` when given, else ``max(minimum, per_revolution * revolutions)``.

    ``revolutions`` that are not a finite positive number give ``minimum`` (the run's own checks refuse them).
    """
    if limit is not None:
        return int(limit)
    try:
        revs = float(revolutions)
    except (TypeError, ValueError):
        return minimum
    if not (math.isfinite(revs) and revs > 0.0 and math.isfinite(per_revolution)):
        return minimum
    return max(minimum, math.ceil(per_revolution * min(revs, MAX_REVOLUTIONS)))


def steps_per_revolution(contact_frequency: float, omega: float) -> float:
    """Default step budget per crank revolution (:data:`STEPS_PER_REVOLUTION`) for a contact of linearized
    frequency ``contact_frequency`` [rad/s] at crank speed ``omega`` [rad/s]."""
    return max(STEPS_PER_REVOLUTION, STEPS_PER_CONTACT_RADIAN * 2.0 * math.pi * contact_frequency / omega)


def _sci(value: float) -> str:
    """``2e7`` as "2e7" (not "2e+07")."""
    return f"{value:.0e}".replace("e+0", "e").replace("e+", "e")


def check_run_arguments(revolutions: float, transient_revolutions: float, samples_per_revolution: int) -> int:
    """Validate the run length of a simulation; returns the samples per revolution as an int.

    ``revolutions - transient_revolutions`` must be >= 1 (one full steady revolution).
    """
    try:
        revs, trans = float(revolutions), float(transient_revolutions)
    except (TypeError, ValueError):
        raise ValueError(
            f"revolutions = {revolutions!r} and transient_revolutions = {transient_revolutions!r} must be numbers"
        ) from None
    if not (math.isfinite(trans) and trans >= 0.0):
        raise ValueError(f"transient_revolutions = {transient_revolutions!r} must be finite and >= 0")
    if not (math.isfinite(revs) and trans + 1.0 <= revs <= MAX_REVOLUTIONS):
        raise ValueError(
            f"revolutions = {revolutions!r} must lie in [transient_revolutions + 1, {MAX_REVOLUTIONS:g}] = "
            f"[{trans + 1.0:g}, {MAX_REVOLUTIONS:g}]: the steady window (after the transient) must hold at least "
            "one full revolution"
        )
    if isinstance(samples_per_revolution, bool):
        raise ValueError(
            f"samples_per_revolution = {samples_per_revolution!r} must be an integer in [8, 100000]"
        )
    try:
        n_per = int(samples_per_revolution)
    except (TypeError, ValueError):
        raise ValueError(
            f"samples_per_revolution = {samples_per_revolution!r} must be an integer in [8, 100000]"
        ) from None
    if n_per != samples_per_revolution or not 8 <= n_per <= 100_000:
        raise ValueError(
            f"samples_per_revolution = {samples_per_revolution!r} must be an integer in [8, 100000]"
        )
    if revs * n_per > MAX_OUTPUT_SAMPLES:
        raise ValueError(
            f"revolutions * samples_per_revolution = {revs * n_per:.3g} output samples exceeds "
            f"{_sci(MAX_OUTPUT_SAMPLES)}; lower samples_per_revolution"
        )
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
    t_end = float(revolutions) * period
    return RunGrid(
        period=period,
        t_end=t_end,
        t_start=float(transient_revolutions) * period,
        t_out=np.linspace(0.0, t_end, round(float(revolutions) * n_per) + 1),
        log_t=np.empty(int(max_events)),
        log_kind=np.empty(int(max_events), dtype=np.int64),
    )


class RunBudgets:
    """The step budget and event-log capacity of the integrators' options (a mixin of the frozen option
    dataclasses with fields ``max_steps`` and ``max_events``, each an integer or None for a budget that scales
    with the run)."""

    max_steps: int | None
    max_events: int | None

    def _check_budgets(self) -> None:
        own = type(self).__name__
        for name in ("max_steps", "max_events"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or int(value) != value or int(value) < 1):
                raise ValueError(f"{own}.{name} = {value!r} must be an integer >= 1 or None")

    def step_budget(self, revolutions: float, contact_frequency: float = 0.0, omega: float = 1.0) -> int:
        """Accepted-step budget of a run of ``revolutions`` crank revolutions at crank speed ``omega`` [rad/s]
        with a contact of linearized frequency ``contact_frequency`` [rad/s] (:func:`steps_per_revolution`)."""
        per_revolution = steps_per_revolution(contact_frequency, omega)
        return run_budget(self.max_steps, per_revolution, MIN_STEPS, revolutions)

    def event_capacity(self, revolutions: float) -> int:
        """Transition-log capacity of a run of ``revolutions`` crank revolutions."""
        return run_budget(self.max_events, EVENTS_PER_REVOLUTION, MIN_EVENTS, revolutions)
