"""Long simulations in chunks: Ctrl-C within a fraction of a second, a progress bar, identical numbers.

A compiled kernel cannot be interrupted: Python handles a signal (Ctrl-C's ``KeyboardInterrupt``) only when
the call returns. The clearance integrators therefore advance a run through a resumable state (the
kernels' ``_integrate_start`` / ``_integrate_resume`` pairs): each call stops after a given number of
accepted steps and keeps everything the next step depends on (time, state, step size, mode, the first
stage of the next step, the statistics' accumulators and the output buffers). A run cut into chunks is
thus the same sequence of floating-point operations as an uncut run: bit-identical results, whatever the
chunk sizes (``tests/test_chunked_runs.py``).

:func:`advance_in_chunks` drives such a kernel: chunks of about :data:`CHUNK_SECONDS` of work (the first
is sized by a fixed step count, the next by the measured speed), a ``KeyboardInterrupt`` between two
chunks propagates at once, and with ``progress=True`` a tqdm bar in crank revolutions appears on stderr
once a run has taken longer than :data:`PROGRESS_DELAY_S`.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

__all__ = ["CHUNK_SECONDS", "PROGRESS_DELAY_S", "advance_in_chunks"]

CHUNK_SECONDS = 0.2
"""Target wall time of one chunk [s]: the delay before Ctrl-C takes effect and between bar updates."""
PROGRESS_DELAY_S = 2.0
"""A progress bar is shown only for runs longer than this [s]."""


class _LineTracker:
    """A text stream that writes through to ``stream`` and knows whether its last line is unfinished."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.open_line = False

    def write(self, text: str) -> int:
        if text:
            self.open_line = not text.endswith("\n")
        return self.stream.write(text)

    def flush(self) -> None:
        self.stream.flush()

    def __getattr__(self, name: str) -> object:  # encoding, isatty, fileno: the stream's
        return getattr(self.stream, name)


def advance_in_chunks(
    advance: Callable[[int], tuple[float, int, int]],
    t0: float,
    t1: float,
    period: float,
    *,
    first_chunk_steps: int,
    progress: bool = False,
    desc: str = "simulate",
) -> None:
    """Call ``advance(pause_at)`` until the run ends (``t >= t1``) or fails (status != 0).

    Parameters
    ----------
    advance : callable
        ``advance(pause_at) -> (t, accepted_steps, status)``: runs the kernel until ``pause_at`` accepted
        steps in all, the end or a failure.
    t0, t1, period : float
        Start and end of the run and one crank revolution [s] (for the progress bar).
    first_chunk_steps : int
        Accepted steps of the first chunk (a fraction of a second of work); later chunks are sized by the
        measured steps per second to :data:`CHUNK_SECONDS`.
    progress : bool
        Show a tqdm bar (crank revolutions) on stderr for runs longer than :data:`PROGRESS_DELAY_S`.
    desc : str
        Label of the bar.
    """
    chunk = max(1, int(first_chunk_steps))
    # the first chunk before the bar: it also compiles or loads the kernel, which would spoil the bar's rate
    t, steps, status = advance(chunk)
    if status != 0 or t >= t1:
        return
    bar, out = None, _LineTracker(sys.stderr)
    if progress:  # no tqdm object otherwise: its lock is a semaphore that a killed worker would leak
        from tqdm import tqdm

        bar = tqdm(
            total=round((t1 - t0) / period, 3),
            initial=(t - t0) / period,
            desc=desc,
            unit="rev",
            file=out,
            delay=PROGRESS_DELAY_S,
            bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} rev [{elapsed}<{remaining}]",
        )
    try:
        while True:
            start = time.perf_counter()
            t, done, status = advance(steps + chunk)
            elapsed = time.perf_counter() - start
            if bar is not None:
                bar.update((min(t, t1) - t0) / period - bar.n)
            if status != 0 or t >= t1:
                return
            if done > steps and elapsed > 0.0:  # steps per second of this chunk -> the next chunk's size
                chunk = max(100, min(100_000_000, int((done - steps) / elapsed * CHUNK_SECONDS)))
            steps = done
    finally:
        if bar is not None:
            bar.close()
            if out.open_line:  # interrupted mid-display: tqdm may not end its line, the next message would
                out.write("\n")
