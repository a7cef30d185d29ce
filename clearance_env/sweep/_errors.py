"""Errors of a sweep: a task's own exception, a task whose worker keeps dying, an interrupt, a busy file."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

__all__ = ["OutputLockedError", "SweepInterrupted", "SweepTaskError", "WorkerLostError", "is_interrupt"]


class SweepTaskError(RuntimeError):
    """``fn`` (or the initializer) raised in a worker; the sweep stopped.

    Rows finished before it are kept in ``out``: fix the cause and run the same sweep again to compute
    only the rest.
    """

    def __init__(
        self, index: int, task_hash: str, stage: str, exc_type: str, message: str, traceback: str
    ) -> None:
        self.index = index
        """Position of the task in the sweep."""
        self.task_hash = task_hash
        self.stage = stage
        """``"task"`` (fn raised) or ``"initializer"``."""
        self.exc_type = exc_type
        """Name of the original exception class."""
        self.message = message
        """The original exception's message."""
        self.remote_traceback = traceback
        """The worker's formatted traceback."""
        what = "fn" if stage == "task" else "the worker's initializer (before the task)"
        super().__init__(
            f"task {index} (task_hash {task_hash}): {what} raised {exc_type}: {message}\n\n"
            f"worker traceback:\n{traceback}"
        )


class WorkerLostError(RuntimeError):
    """A scheduled unit's worker died (killed, ``os._exit``, crashed) on every allowed attempt."""

    def __init__(self, message: str, items: Sequence[int] = ()) -> None:
        self.items = tuple(items)
        """The lost work: task indices from run_sweep (item positions when an executor raises it)."""
        super().__init__(message)


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C (``KeyboardInterrupt``) stopped a sweep; says how many rows were kept and where.

    A ``KeyboardInterrupt``, so code that catches that still does; the message is the one line a command
    prints (``interrupted; 12 of 40 rows kept in scan.jsonl, rerun to resume``).
    """

    def __init__(self, finished: int, total: int, path: Path | None) -> None:
        self.finished = finished
        """Rows finished (in ``path`` when there is one)."""
        self.total = total
        self.path = path
        """The results file, or None (nothing was saved)."""
        if path is None:
            text = f"interrupted; {finished} of {total} rows were done, none saved (no results file)"
        else:
            text = f"interrupted; {finished} of {total} rows kept in {path}, rerun the same command to resume"
        super().__init__(text)


class OutputLockedError(ValueError):
    """The results file is in use by another running sweep (an exclusive lock is held on it)."""


def is_interrupt(exc: BaseException) -> bool:
    """Whether ``exc`` is a ``KeyboardInterrupt`` or was raised while handling one (numba's dispatcher turns a
    Ctrl-C during a compiled call into ``SystemError: ... returned a result with an exception set``)."""
    seen: set[int] = set()
    current: BaseException | None = exc
    while current is not None and id(current) not in seen:
        if isinstance(current, KeyboardInterrupt):
            return True
        seen.add(id(current))
        current = current.__cause__ or current.__context__
    return False
