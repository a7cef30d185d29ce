"""How many numba threads a batched kernel uses: the free cores, and serial whenever serial measures faster.

A batch of independent runs (:func:`clearance_env.rigid.simulate_rigid_batch`) can run on numba's thread pool or
serially. Threads pay only when cores are free: on a loaded machine a thread team waits for cores other processes
hold, and the batch ends later than the serial loop would (measured 0.76-0.97x of Gymnasium's ``SyncVectorEnv`` at
load 1.5-8 on 2 cores, 1.8x idle). Two rules decide:

* **Free cores** (:func:`free_cores`): the cores this process may use (``os.sched_getaffinity``) minus the load
  of the other processes, ``max(0, load_1min - 1)`` (the 1-minute load average counts the calling thread
  itself). With fewer than 2 free cores the batch runs serially.
* **Measured** (:class:`ThreadPolicy`, owned by a caller that runs many batches, e.g. a design problem or a
  vector env): the seconds per run of the serial and of the threaded kernel are tracked (exponential average) and
  the faster one is used; the slower one is retried every ``retry_every`` batches so that a change of load is
  seen. The first batch follows the free-core rule. The first batch of each option is not counted: it loads the
  compiled kernel from numba's cache (and starts the thread pool), a one-off second against milliseconds a run.

The choice changes no number: every run is the same compiled integrator on its own data
(``tests/test_rigid.py``); only the wall time depends on it.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

__all__ = ["ThreadPolicy", "free_cores", "threads_for_batch", "usable_cores"]


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity; ``os.cpu_count()`` where affinity is unknown)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def free_cores() -> float:
    """Usable cores minus the other processes' load: ``usable - max(0, load_1min - 1)`` (module docstring)."""
    usable = usable_cores()
    if not hasattr(os, "getloadavg"):
        return float(usable)
    others = max(0.0, os.getloadavg()[0] - 1.0)
    return max(0.0, usable - others)


def _max_threads() -> int:
    import numba

    return int(numba.config.NUMBA_NUM_THREADS)


def threads_for_batch(n_runs: int) -> int:
    """Threads for a batch of ``n_runs`` by the free-core rule: 1 (serial) unless at least 2 cores are free."""
    n = min(int(n_runs), _max_threads(), usable_cores(), math.floor(free_cores() + 1e-9))
    return n if n >= 2 else 1


@dataclass
class ThreadPolicy:
    """Serial or threaded, by the measured seconds per run of each (module docstring).

    Call :meth:`choose` before a batch and :meth:`record` with its wall time after it.
    """

    retry_every: int = 16
    """Batches between two retries of the option that measured slower."""
    smoothing: float = 0.3
    """Weight of the newest measurement in the exponential average of seconds per run."""
    _cost: dict[bool, float] = field(default_factory=dict, repr=False)
    _warm: set[bool] = field(default_factory=set, repr=False)
    _since_retry: int = field(default=0, repr=False)

    def __post_init__(self) -> None:
        if (
            isinstance(self.retry_every, bool)
            or not isinstance(self.retry_every, int)
            or self.retry_every < 1
        ):
            raise ValueError(f"ThreadPolicy.retry_every = {self.retry_every!r} must be an integer >= 1")
        if not (math.isfinite(self.smoothing) and 0.0 < self.smoothing <= 1.0):
            raise ValueError(f"ThreadPolicy.smoothing = {self.smoothing!r} must lie in (0, 1]")

    def choose(self, n_runs: int) -> int:
        """Threads for the next batch of ``n_runs`` runs (1: serial)."""
        n_par = min(int(n_runs), _max_threads(), usable_cores())
        if n_par < 2:
            return 1
        if not self._cost:  # nothing measured yet: the free-core rule
            return threads_for_batch(n_runs)
        if len(self._cost) == 1:  # measure the other option once
            return 1 if True in self._cost else n_par
        threaded_faster = self._cost[True] < self._cost[False]
        self._since_retry += 1
        if self._since_retry >= self.retry_every:
            self._since_retry = 0
            threaded_faster = not threaded_faster
        return n_par if threaded_faster else 1

    def record(self, threads: int, n_runs: int, seconds: float) -> None:
        """Account for a batch of ``n_runs`` runs that took ``seconds`` with ``threads`` threads."""
        if n_runs < 1 or not (math.isfinite(seconds) and seconds >= 0.0):
            return
        threaded = threads >= 2
        if threaded not in self._warm:  # the option's first batch: loading its kernel, not running it
            self._warm.add(threaded)
            return
        per_run = seconds / n_runs
        old = self._cost.get(threaded)
        self._cost[threaded] = per_run if old is None else old + self.smoothing * (per_run - old)

    @property
    def seconds_per_run(self) -> dict[str, float]:
        """The averages measured so far, ``{"serial": ..., "threaded": ...}`` [s]."""
        return {("threaded" if k else "serial"): v for k, v in self._cost.items()}
