"""What runs in a worker: one chunk of tasks through ``fn``, after the worker's one-time setup.

This module must stay light: it is imported by every worker process, and nothing in it may change
the numbers ``fn`` computes.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ._errors import is_interrupt
from ._rows import normalize_row

__all__ = ["Chunk", "ChunkResult", "TaskFailure", "WorkerSetup", "run_chunk"]


@dataclass(frozen=True)
class Chunk:
    """Consecutive pending tasks scheduled as one unit."""

    indices: tuple[int, ...]
    """Positions of the tasks in the sweep, ascending."""
    tasks: tuple[Any, ...]
    """The tasks, in the same order."""


@dataclass(frozen=True)
class TaskFailure:
    """An exception raised by ``fn`` (or by the initializer) in a worker."""

    index: int
    """Sweep position of the task that raised (the chunk's first task for an initializer failure)."""
    stage: str
    """``"task"`` or ``"initializer"``."""
    exc_type: str
    message: str
    traceback: str
    """The worker's formatted traceback."""


@dataclass(frozen=True)
class ChunkResult:
    """Rows of a chunk (all of them, or those before a failure) and the worker time spent."""

    rows: tuple[dict[str, Any], ...]
    """Normalized rows of the first ``len(rows)`` tasks of the chunk, in order."""
    failure: TaskFailure | None
    busy_seconds: float
    """Worker time in ``fn`` for this chunk [s] (scheduling diagnostics; never part of a row)."""


@dataclass(frozen=True)
class WorkerSetup:
    """One-time setup of a worker process for one sweep."""

    key: str
    """Identifies the sweep: the setup runs once per worker process and key."""
    initializer: Callable[[], object] | None


_DONE: set[str] = set()  # keys of the setups this process has run (one entry per sweep it worked for)


def _failure(index: int, stage: str, exc: BaseException) -> TaskFailure:
    return TaskFailure(index, stage, type(exc).__qualname__, str(exc), traceback.format_exc())


def run_chunk(fn: Callable[[Any], Any], setup: WorkerSetup, chunk: Chunk) -> ChunkResult:
    """Run ``fn`` on every task of ``chunk``, in order, after ``setup`` (once per process and sweep).

    An ``Exception`` from ``fn`` ends the chunk: the rows before it are returned with the failure. A
    ``BaseException`` that is not an ``Exception`` (``KeyboardInterrupt``, ``SystemExit``) propagates, and so
    does an exception raised while handling a ``KeyboardInterrupt`` (as a ``KeyboardInterrupt``).
    """
    start = time.perf_counter()
    if setup.key not in _DONE:
        if setup.initializer is not None:
            try:
                setup.initializer()
            except Exception as exc:
                return ChunkResult((), _failure(chunk.indices[0], "initializer", exc), 0.0)
        _DONE.add(setup.key)
    rows: list[dict[str, Any]] = []
    for index, task in zip(chunk.indices, chunk.tasks, strict=True):
        try:
            rows.append(normalize_row(fn(task)))
        except Exception as exc:
            if is_interrupt(
                exc
            ):  # Ctrl-C inside a compiled call, wrapped by numba: an interrupt, not a failure
                raise KeyboardInterrupt from exc
            return ChunkResult(tuple(rows), _failure(index, "task", exc), time.perf_counter() - start)
    return ChunkResult(tuple(rows), None, time.perf_counter() - start)
