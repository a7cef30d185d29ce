"""The sweep progress bar's remaining-time estimate, measured after the workers' warm-up.

Each worker's first chunk pays for starting the process, importing the package and loading (or compiling) the
numba kernels: seconds to a minute, against milliseconds a task later on. A rate taken from the first chunk, as
tqdm's own estimate is, overstates the remaining time many times over (hours for a sweep of minutes). So the
first ``warmup`` chunks to land (one per worker) only start the clock; the rate is the rows landed after them
over the time since, and no estimate is shown before a chunk has landed after the warm-up.
"""

from __future__ import annotations

import time
from collections.abc import Callable

__all__ = ["WarmRate"]


class WarmRate:
    """Rows per second after the first ``warmup`` landed chunks, and the time the remaining rows need."""

    def __init__(self, remaining_rows: int, warmup: int, clock: Callable[[], float] = time.monotonic) -> None:
        self._remaining = int(remaining_rows)
        self._warmup = max(1, int(warmup))
        self._clock = clock
        self._landed = 0
        self._start: float | None = None
        self._rows_since = 0

    def landed(self, rows: int) -> None:
        """Account for one chunk of ``rows`` rows that has just landed."""
        self._remaining -= rows
        self._landed += 1
        if self._landed == self._warmup:
            self._start = self._clock()
        elif self._landed > self._warmup:
            self._rows_since += rows

    @property
    def rate(self) -> float | None:
        """Rows per second since the warm-up (None before a chunk has landed after it)."""
        if self._start is None or self._rows_since == 0:
            return None
        elapsed = self._clock() - self._start
        return self._rows_since / elapsed if elapsed > 0.0 else None

    @property
    def remaining_seconds(self) -> float | None:
        rate = self.rate
        return None if rate is None else max(self._remaining, 0) / rate

    def postfix(self) -> str:
        """The bar's tail: ``eta 1:23, 4.5 row/s`` or ``eta ? (warming up)``."""
        left = self.remaining_seconds
        if left is None:
            return "eta ? (warming up)"
        minutes, seconds = divmod(round(left), 60)
        hours, minutes = divmod(minutes, 60)
        eta = f"{hours}:{minutes:02d}:{seconds:02d}" if hours else f"{minutes}:{seconds:02d}"
        return f"eta {eta}, {self.rate:.3g} row/s"
