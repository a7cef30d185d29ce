"""An exclusive lock on a sweep's results file: two sweeps never write one file at once."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ._errors import OutputLockedError

__all__ = ["lock_path", "output_lock"]


def lock_path(path: Path) -> Path:
    """The lock file of results file ``path``: ``FILE.jsonl.lock`` beside it (removed when the sweep ends)."""
    return path.with_name(path.name + ".lock")


@contextmanager
def output_lock(path: Path) -> Iterator[None]:
    """Hold an exclusive ``flock`` on the lock file of ``path`` for the duration, or refuse at once.

    Raises :class:`OutputLockedError` (a ``ValueError``) naming the file and the holder's process id when
    another process holds it. The lock is the kernel's: it is released when its holder exits, even by
    ``kill -9`` (a stale lock file is then taken over). On platforms without ``fcntl`` (Windows) there is no
    lock.
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        yield
        return
    lock = lock_path(path)
    lock.parent.mkdir(parents=True, exist_ok=True)
    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 32).decode("ascii", "replace").strip() or "?"
            os.close(fd)
            raise OutputLockedError(
                f"{path} is being written by another running sweep (process {holder}, lock file {lock}): wait "
                "for it to finish or write to another file"
            ) from None
        try:  # the previous holder removes the file when it ends: make sure ours is the one at that path
            same = os.fstat(fd).st_ino == os.stat(lock).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode("ascii"))
        yield
    finally:
        try:
            os.unlink(lock)
        except FileNotFoundError:  # pragma: no cover - removed by hand
            pass
        os.close(fd)
