"""run_sweep: tasks -> chunks -> an executor -> rows in task order, with a resumable results file."""

from __future__ import annotations

import math
import os
import sys
import uuid
from collections.abc import Callable, Iterable, Sequence
from contextlib import nullcontext
from functools import partial
from pathlib import Path
from typing import Any

from ._errors import SweepInterrupted, SweepTaskError, WorkerLostError, is_interrupt
from ._eta import WarmRate
from ._lock import output_lock
from ._rows import load_finished, row_line, task_hash, write_rows_atomically
from ._worker import Chunk, ChunkResult, WorkerSetup, run_chunk
from .executors import Executor, LocalExecutor, ProcessExecutor, RayExecutor

__all__ = ["CHUNKS_PER_WORKER", "MAX_CHUNKS", "default_chunk_size", "run_sweep"]

CHUNKS_PER_WORKER = 32
"""Default number of chunks per parallel worker (see :func:`default_chunk_size`)."""
MAX_CHUNKS = 2048
"""Default ceiling on the number of chunks of a sweep (see :func:`default_chunk_size`)."""

_EXECUTORS = ("local", "process", "ray")


def default_chunk_size(n_tasks: int, workers: int, executor: str = "process") -> int:
    """Tasks per chunk when ``chunk_size`` is None.

    ``"local"``: 1 (nothing is scheduled; every row is saved as soon as it exists). Otherwise
    ``ceil(n_tasks / min(CHUNKS_PER_WORKER * workers, MAX_CHUNKS))``: about 32 chunks per worker, and
    at most 2048 chunks.

    Why. The scheduling cost of one chunk, measured with tasks that do nothing
    (``benchmarks/bench_sweep.py``), is about 0.2 ms on local processes and 1.3 ms on a local Ray
    instance. It is under 10 % of a chunk's work once a chunk holds 10 times that: with 32 chunks per
    worker, once the sweep holds more than ``320 x workers x cost`` of work (0.1 s for processes, 1 s
    for Ray on 2 workers), which any sweep worth distributing exceeds. The other costs fall with the
    chunk: the workers that finish first wait for the last chunk (at most 1/32 of a worker's share when
    the tasks cost the same; more when the costly tasks are neighbours, as in a chart's high-eps rows); a
    dead worker loses one chunk; an interrupted run loses the running chunks; the progress bar moves per
    chunk. On a machine whose cores are shared with other jobs, small chunks balance best. The driver,
    though, handles the chunks one at a time (~1.3 ms each with Ray): 2048 chunks are ~3 s of its time,
    which keeps it ahead of the workers up to a few hundred of them. The rule uses counts only, so a given
    sweep is always cut the same way; pass ``chunk_size`` to trade differently (it never changes rows).
    """
    if executor == "local":
        return 1
    return max(1, math.ceil(n_tasks / min(CHUNKS_PER_WORKER * max(1, workers), MAX_CHUNKS)))


def _resolve_executor(
    executor: str | Executor, workers: int | None, address: str | None, worker_threads: int | None
) -> tuple[Executor, str, bool]:
    """(executor object, name for the chunk rule, whether run_sweep created it and must close it)."""
    if isinstance(executor, str):
        if executor not in _EXECUTORS:
            raise ValueError(f"executor = {executor!r} must be one of {_EXECUTORS} or an Executor object")
        if address is not None and executor != "ray":
            raise ValueError(
                f"address = {address!r} is only used by executor='ray' (executor = {executor!r})"
            )
        if executor == "local":
            if workers not in (None, 1):
                raise ValueError(f"workers = {workers!r}: executor='local' runs serially (use None or 1)")
            return LocalExecutor(), "local", True
        if executor == "process":
            return ProcessExecutor(workers, worker_threads=worker_threads), "process", True
        return RayExecutor(address, workers, worker_threads=worker_threads), "ray", True
    if not callable(getattr(executor, "map_unordered", None)):
        raise ValueError(
            f"executor = {executor!r} must be one of {_EXECUTORS} or have a map_unordered method (Executor)"
        )
    if workers is not None or address is not None:
        raise ValueError(
            "workers and address configure the built-in executors; set them on the executor object"
        )
    kind = "local" if isinstance(executor, LocalExecutor) else type(executor).__name__
    return executor, kind, False


def _task_list(tasks: Iterable[Any]) -> list[Any]:
    if isinstance(tasks, (set, frozenset, dict)) or isinstance(tasks, (str, bytes)):
        raise ValueError(f"tasks must be a sequence in a deterministic order, not a {type(tasks).__name__}")
    try:
        return list(tasks)
    except TypeError:
        raise ValueError(f"tasks = {tasks!r} must be a sequence of JSON-serializable tasks") from None


def _hashes(tasks: Sequence[Any]) -> list[str]:
    out = []
    for i, task in enumerate(tasks):
        try:
            out.append(task_hash(task))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"tasks[{i}] = {task!r:.200} is not JSON-serializable: {exc}") from None
    return out


def _check_count(name: str, value: Any, minimum: int, allow_none: bool = False) -> None:
    if value is None and allow_none:
        return
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        extra = " (or None)" if allow_none else ""
        raise ValueError(f"{name} = {value!r} must be an integer >= {minimum}{extra}")


def run_sweep(
    fn: Callable[[Any], dict[str, Any]],
    tasks: Sequence[Any],
    *,
    executor: str | Executor = "local",
    workers: int | None = None,
    address: str | None = None,
    chunk_size: int | None = None,
    out: str | os.PathLike[str] | None = None,
    progress: bool = True,
    desc: str = "",
    retries: int = 2,
    initializer: Callable[[], object] | None = None,
    worker_threads: int | None = 1,
) -> list[dict[str, Any]]:
    """Map ``fn`` over ``tasks`` (one row per task) on a local, process or Ray executor.

    Parameters
    ----------
    fn : a picklable top-level function mapping one task to one row (a dict of JSON values; NumPy
        scalars and arrays are converted). It must not use the keys ``"index"`` and ``"task_hash"``.
    tasks : JSON-serializable tasks in a deterministic order (typically dicts).
    executor : ``"local"`` (serial, in this process), ``"process"`` (``workers`` local processes),
        ``"ray"`` (Ray tasks; see ``address``) or an object implementing
        :class:`~clearance_env.sweep.Executor`.
    workers : parallel workers (default: ``os.cpu_count()``; for Ray on a cluster, its CPU count).
    address : Ray only: None starts a local instance with ``workers`` CPUs, ``"auto"`` joins the
        running cluster, ``"ray://host:10001"`` connects through Ray Client.
    chunk_size : tasks per scheduled unit; None: :func:`default_chunk_size`. Never changes the rows.
    out : JSONL results file. Rows are appended (one complete line each, flushed) as chunks finish;
        rows already in it are not recomputed; at the end it is rewritten in task order, atomically. The
        sweep holds an exclusive lock on it (``FILE.lock`` beside it, removed at the end): a second sweep
        on the same file, while this one runs, is refused (:class:`OutputLockedError`).
    progress : one tqdm bar on stderr, in rows, updated per finished chunk.
    desc : label of the bar (default: the name of ``fn``).
    retries : reruns of a chunk whose worker died (killed, ``os._exit``, crash, lost node), >= 0.
        An exception raised by ``fn`` is not retried: it stops the sweep (:class:`SweepTaskError`).
    initializer : picklable callable run once in every worker process before its first task (with
        ``"local"``: once, in this process, before the first task).
    worker_threads : thread-pool size (OpenMP, MKL, OpenBLAS, numba) set in the worker processes of the
        process and Ray executors; None leaves their environment alone. Not applied to ``"local"``.

    Returns
    -------
    list of dict
        One row per task, in task order: ``{"index": i, "task_hash": h, **fn(tasks[i])}``, each the JSON
        round trip of what ``fn`` returned (identical whatever the executor, the workers, the chunks and
        the interruptions, provided ``fn`` is deterministic).

    Raises
    ------
    SweepTaskError
        ``fn`` or the initializer raised; names the task index and the original exception. The rows that
        finished are in ``out``.
    WorkerLostError
        A chunk's worker died on ``retries + 1`` attempts; names the task indices.
    SweepInterrupted
        Ctrl-C (a ``KeyboardInterrupt``): the rows that finished are in ``out``; its message says how many.
    ValueError
        Bad arguments; a task that is not JSON-serializable; an ``out`` file that belongs to another sweep
        or that another running sweep holds (:class:`OutputLockedError`).

    Examples
    --------
    In a module (workers import ``fn`` from it)::

        from clearance_env import preset
        from clearance_env.rigid import simulate_rigid
        from clearance_env.sweep import run_sweep

        def rigid_row(task):
            res = simulate_rigid(preset("paper").with_design(*task["design"]), revolutions=2)
            return {"status": res.status, "message": res.message, **res.statistics.as_dict()}

        if __name__ == "__main__":
            tasks = [{"design": [m, -0.05, 0.0]} for m in (0.0, 0.1, 0.2)]
            rows = run_sweep(rigid_row, tasks, executor="process", workers=2, out="scan.jsonl")
    """
    if not callable(fn):
        raise ValueError(f"fn = {fn!r} must be callable (a top-level function task -> row)")
    if initializer is not None and not callable(initializer):
        raise ValueError(f"initializer = {initializer!r} must be callable or None")
    _check_count("chunk_size", chunk_size, 1, allow_none=True)
    _check_count("retries", retries, 0)
    task_list = _task_list(tasks)
    hashes = _hashes(task_list)
    path = None if out is None else Path(out)
    if path is not None and path.is_dir():
        raise ValueError(f"out = {str(path)!r} is a directory; it must be a file path (JSONL)")
    backend, kind, owned = _resolve_executor(executor, workers, address, worker_threads)
    rows: list[dict[str, Any] | None] = [None] * len(task_list)
    with nullcontext() if path is None else output_lock(path):
        if path is not None:
            for index, row in load_finished(path, hashes).items():
                rows[index] = row
        pending = [i for i, row in enumerate(rows) if row is None]
        try:
            if pending:
                if isinstance(
                    backend, RayExecutor
                ):  # connect before the progress bar: a bad address, one line
                    backend.connect()
                size = chunk_size or default_chunk_size(len(pending), backend.workers, kind)
                chunks = [
                    Chunk(tuple(pending[k : k + size]), tuple(task_list[i] for i in pending[k : k + size]))
                    for k in range(0, len(pending), size)
                ]
                work = partial(run_chunk, fn, WorkerSetup(uuid.uuid4().hex, initializer))
                _run_chunks(backend, work, chunks, rows, hashes, path, retries, progress, desc or _name(fn))
        except (KeyboardInterrupt, SystemError) as exc:
            if isinstance(exc, SweepInterrupted) or not is_interrupt(exc):
                raise
            raise SweepInterrupted(sum(r is not None for r in rows), len(rows), path) from None
        finally:
            if owned:
                backend.close()  # type: ignore[attr-defined]
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            write_rows_atomically(path, rows)  # type: ignore[arg-type]
    return rows  # type: ignore[return-value]


def _name(fn: Callable[..., Any]) -> str:
    return getattr(fn, "__name__", None) or type(fn).__name__


def _run_chunks(
    backend: Executor,
    work: Callable[[Chunk], ChunkResult],
    chunks: list[Chunk],
    rows: list[dict[str, Any] | None],
    hashes: list[str],
    path: Path | None,
    retries: int,
    progress: bool,
    desc: str,
) -> None:
    """Feed ``chunks`` to ``backend``, store each chunk's rows (and append them to ``path``) as it lands."""
    from tqdm import tqdm

    finished = sum(r is not None for r in rows)
    seen: set[int] = set()
    sink = None
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        sink = path.open("a", encoding="ascii", newline="\n")
    bar = tqdm(
        total=len(rows),
        initial=finished,
        desc=desc,
        unit="row",
        file=sys.stderr,
        disable=not progress,
        bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}{postfix}]",  # eta: WarmRate, not tqdm's
    )
    eta = WarmRate(len(rows) - finished, min(backend.workers, len(chunks)))
    bar.set_postfix_str(eta.postfix())
    results = backend.map_unordered(work, chunks, retries=retries)
    try:
        for position, result in results:
            if not 0 <= position < len(chunks) or position in seen:
                raise RuntimeError(
                    f"executor {backend!r} yielded position {position!r} twice or out of range"
                )
            seen.add(position)
            chunk = chunks[position]
            new = [
                {"index": i, "task_hash": hashes[i], **row}
                for i, row in zip(chunk.indices, result.rows, strict=False)
            ]
            for row in new:
                rows[row["index"]] = row
            if sink is not None and new:
                sink.write("".join(row_line(r) + "\n" for r in new))
                sink.flush()
            eta.landed(len(new))
            bar.set_postfix_str(eta.postfix(), refresh=False)
            bar.update(len(new))
            if result.failure is not None:
                f = result.failure
                raise SweepTaskError(f.index, hashes[f.index], f.stage, f.exc_type, f.message, f.traceback)
    except WorkerLostError as exc:
        indices = sorted(i for p in exc.items if 0 <= p < len(chunks) for i in chunks[p].indices)
        raise WorkerLostError(f"tasks {_ranges(indices)}: {exc}", indices) from exc
    finally:
        close = getattr(results, "close", None)
        if callable(close):
            close()
        bar.close()
        if sink is not None:
            sink.close()
    missing = [p for p in range(len(chunks)) if p not in seen]
    if missing:
        raise RuntimeError(f"executor {backend!r} finished without returning chunks {missing[:10]}")


def _ranges(indices: Sequence[int]) -> str:
    """[0, 1, 2, 5] -> '0-2, 5'."""
    parts, start = [], None
    for k, i in enumerate(indices):
        if start is None:
            start = i
        if k + 1 == len(indices) or indices[k + 1] != i + 1:
            parts.append(str(start) if start == i else f"{start}-{i}")
            start = None
    return ", ".join(parts)
