"""Executors: where the chunks of a sweep run. The protocol, and the local, process and Ray backends.

An executor maps a picklable one-argument function over a list of items (the sweep's chunks) and yields
``(position, result)`` pairs as the calls finish, in any order. It owns fault handling: a call whose
worker dies is run again, up to ``retries`` times, then :class:`WorkerLostError` is raised. An exception
raised by the function itself propagates (the sweep's chunk runner catches ``fn``'s exceptions and returns
them as data, so in practice only worker deaths and interrupts reach the executor). When the consumer
stops early (an error, ``KeyboardInterrupt``) it closes the generator; the executor then cancels what is
still queued and stops its workers.

Ray is imported only inside :class:`RayExecutor`, when it is used.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import pickle
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from typing import Any, Protocol, TypeVar

from ._errors import WorkerLostError

__all__ = [
    "THREAD_VARIABLES",
    "Executor",
    "LocalExecutor",
    "ProcessExecutor",
    "RayExecutor",
    "import_ray",
    "thread_environment",
]

T = TypeVar("T")
R = TypeVar("R")

THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS")
"""Thread-pool sizes set in every worker process (OpenMP, MKL, OpenBLAS, numba's parallel layer)."""


class Executor(Protocol):
    """What :func:`clearance_env.sweep.run_sweep` needs from a backend.

    ``workers`` is the number of calls that run at once (it sets the default chunk size).
    ``map_unordered(fn, items, retries=r)`` yields ``(i, fn(items[i]))`` once for every ``i``, in any
    order. ``fn`` is picklable with the standard :mod:`pickle` when the user's ``fn`` is. A call whose
    worker dies is rerun up to ``r`` times, then :class:`WorkerLostError` is raised; any exception
    raised by ``fn`` propagates. The returned iterator may be closed early (``close()``): outstanding
    calls are then cancelled.
    """

    @property
    def workers(self) -> int: ...

    def map_unordered(
        self, fn: Callable[[T], R], items: Sequence[T], *, retries: int
    ) -> Iterator[tuple[int, R]]: ...


def _check_workers(workers: int | None) -> int | None:
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers = {workers!r} must be an integer >= 1 (or None: every CPU)")
    return workers


def thread_environment(worker_threads: int | None) -> dict[str, str]:
    """Environment that limits each worker's thread pools to ``worker_threads`` ({} for None)."""
    if worker_threads is None:
        return {}
    if isinstance(worker_threads, bool) or not isinstance(worker_threads, int) or worker_threads < 1:
        raise ValueError(
            f"worker_threads = {worker_threads!r} must be an integer >= 1 (or None: leave the environment)"
        )
    return dict.fromkeys(THREAD_VARIABLES, str(worker_threads))


def import_ray() -> Any:
    """The ``ray`` module, or an ``ImportError`` that says how to install it."""
    try:
        import ray
    except ImportError as exc:
        raise ImportError(
            'executor="ray" needs Ray, an optional dependency: pip install "clearance-env[distributed]"'
        ) from exc
    return ray


class _Closable:
    """``with executor: ...`` closes it at the end (see each executor's ``close``)."""

    def close(self) -> None:
        """Release what the executor holds (nothing by default)."""

    def __enter__(self) -> _Closable:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class LocalExecutor(_Closable):
    """Serial, in the calling process: the reference result, and no scheduling cost.

    A worker death is the caller's death here, so there is nothing to retry.
    """

    workers = 1

    def map_unordered(
        self, fn: Callable[[T], R], items: Sequence[T], *, retries: int = 0
    ) -> Iterator[tuple[int, R]]:
        for i, item in enumerate(items):
            yield i, fn(item)


# -- process backend --------------------------------------------------------------------------------

_STARTED: Any = None  # in a worker process: the pool's shared "call started" flags (set by its initializer)
_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def _init_process_worker(started: Any, parent_pid: int) -> None:
    global _STARTED
    _STARTED = started
    # Ctrl-C in a terminal reaches the whole process group: the driver handles it (it stops the pool), a
    # worker that also raised KeyboardInterrupt would only print a traceback
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    exit_with_parent(parent_pid)


def exit_with_parent(parent_pid: int) -> None:
    """Make this process exit when the process ``parent_pid`` (its parent) dies, even by ``kill -9``.

    Linux: ``prctl(PR_SET_PDEATHSIG, SIGKILL)``, then a check that the parent had not died before the call.
    Elsewhere: a daemon thread that polls ``os.getppid()`` every second (a dead parent's children are
    re-parented) and calls ``os._exit(1)``.
    """
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            if libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0:
                if os.getppid() != parent_pid:  # the parent died before prctl: nothing would signal us
                    os._exit(1)
                return
        except (OSError, AttributeError):  # no prctl in this libc: fall back to polling
            pass

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def _flag_and_call(fn: Callable[[Any], Any], position: int, item: Any) -> Any:
    _STARTED[position] = 1
    return fn(item)


@contextmanager
def _environment(env: Mapping[str, str]) -> Iterator[None]:
    """Set ``env`` in this process for the duration (new worker processes inherit it), then restore."""
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Terminate the pool's processes (its running calls are abandoned)."""
    terminate = getattr(pool, "terminate_workers", None)  # public from Python 3.14
    if callable(terminate):
        terminate()
        return
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        process.terminate()


class ProcessExecutor(_Closable):
    """Local worker processes (``concurrent.futures.ProcessPoolExecutor``, ``spawn`` start method).

    ``spawn`` gives every worker a fresh interpreter: no thread (tqdm's monitor, numba, torch, Ray) is
    forked in an unknown state, and the behaviour is the same on Linux, macOS and Windows. ``fn`` must be
    importable by the workers (a top-level function of a module; in a script, guard the driver code with
    ``if __name__ == "__main__":``).

    Thread limits: the worker processes are started with :data:`THREAD_VARIABLES` set to
    ``worker_threads`` (1 by default; ``None`` leaves the environment as it is), so ``workers`` processes
    use ``workers`` cores and not ``workers x cores`` threads. The variables are set in this process while
    the pool starts its processes (which inherit them) and restored right after.

    Worker deaths: a killed worker breaks the whole pool (``BrokenProcessPool``). The calls that had
    started and not finished are charged one death each and, with everything unfinished, resubmitted to
    a fresh pool; with ``retries >= 1`` a call's last allowed attempt runs alone in a pool of one
    process, so a call that kills its worker every time is named exactly, and calls that only shared a
    pool with it finish (with ``retries = 0`` every call running at the break is named).
    """

    def __init__(self, workers: int | None = None, *, worker_threads: int | None = 1) -> None:
        self._workers = _check_workers(workers) or os.cpu_count() or 1
        self._env = thread_environment(worker_threads)

    @property
    def workers(self) -> int:
        return self._workers

    def map_unordered(
        self, fn: Callable[[T], R], items: Sequence[T], *, retries: int
    ) -> Iterator[tuple[int, R]]:
        try:
            pickle.dumps(fn)
        except Exception as exc:
            raise ValueError(
                f"fn and initializer must be picklable for the process executor (top-level functions of "
                f"an importable module): {exc}"
            ) from None
        context = multiprocessing.get_context("spawn")
        pending = set(range(len(items)))
        deaths = dict.fromkeys(pending, 0)
        while pending:
            last_attempt = sorted(i for i in pending if retries > 0 and deaths[i] == retries)
            batch = last_attempt[:1] or sorted(pending)
            suspects = yield from self._round(context, fn, items, batch, pending)
            if suspects is None:
                continue
            for i in suspects:
                deaths[i] += 1
            lost = sorted(i for i in suspects if deaths[i] > retries)
            if lost:
                raise WorkerLostError(
                    f"item(s) {lost} lost their worker process {retries + 1} time(s) (killed, os._exit, a "
                    f"crash or out of memory; retries = {retries}). If fn is defined in an interactive "
                    "session, the workers cannot import it: put it in a module.",
                    lost,
                )

    def _round(
        self,
        context: Any,
        fn: Callable[[T], R],
        items: Sequence[T],
        batch: list[int],
        pending: set[int],
    ) -> Iterator[tuple[int, R]]:
        """Run ``batch`` in one pool; return None when it finished, else the suspects of a broken pool."""
        started = context.RawArray("b", len(items))
        pool = ProcessPoolExecutor(
            max_workers=min(self._workers, len(batch)),
            mp_context=context,
            initializer=_init_process_worker,
            initargs=(started, os.getpid()),
        )
        clean = False
        try:
            with _environment(self._env):
                futures = {pool.submit(_flag_and_call, fn, i, items[i]): i for i in batch}
            for future in as_completed(futures):
                i = futures[future]
                try:
                    result = future.result()
                except BrokenProcessPool:
                    clean = True  # the pool has stopped its processes itself
                    for other, j in futures.items():  # calls that finished before the break count
                        if (
                            j in pending
                            and other.done()
                            and not other.cancelled()
                            and other.exception() is None
                        ):
                            pending.discard(j)
                            yield j, other.result()
                    running = {j for j in batch if started[j] and j in pending}
                    return running or {j for j in batch if j in pending}
                pending.discard(i)
                yield i, result
            clean = True
            return None
        finally:
            if not clean:
                _stop_workers(pool)
            pool.shutdown(wait=True, cancel_futures=True)


# -- Ray backend -------------------------------------------------------------------------------------


def _call(fn: Callable[[Any], Any], item: Any) -> Any:
    return fn(item)


class RayExecutor(_Closable):
    """Ray tasks, one per chunk, on a local Ray instance or a running cluster.

    Parameters
    ----------
    address : None starts a local Ray instance with ``workers`` CPUs; ``"auto"`` joins the cluster this
        node belongs to (``ray start`` ran here); ``"ray://host:10001"`` connects through Ray Client
        (needs ``pip install "ray[client]"``). If Ray is already initialized in this process (you called
        ``ray.init`` yourself, e.g. with a ``runtime_env``), that connection is used as it is.
    workers : parallel calls, for the default chunk size (and the CPUs of a local instance); None: the
        cluster's CPU count.
    worker_threads : value of :data:`THREAD_VARIABLES` in the workers, through the job's ``runtime_env``
        when this executor initializes Ray (Ray itself sets ``OMP_NUM_THREADS`` to a task's CPU count, 1,
        when it is unset); None leaves the environment alone.
    init_options : more keyword arguments of ``ray.init``, e.g. ``{"runtime_env": {"working_dir": "."}}``
        to ship the driver's folder (the module of ``fn``) to a cluster that does not have it.

    Notes
    -----
    Each chunk is a Ray task with ``num_cpus=1``, ``max_retries=retries`` (a task whose worker process or
    node dies is resubmitted by Ray) and ``retry_exceptions=False``. The executor shuts Ray down in
    :meth:`close` only if it initialized it. ``run_sweep(..., executor="ray")`` connects and disconnects
    for each sweep, and Ray starts the job's worker processes anew each time (seconds: interpreter,
    imports, numba caches); to run several sweeps on warm workers, pass one executor object::

        with RayExecutor(address="auto") as ray_cluster:
            rows_a = run_sweep(fn_a, tasks_a, executor=ray_cluster)
            rows_b = run_sweep(fn_b, tasks_b, executor=ray_cluster)
    """

    def __init__(
        self,
        address: str | None = None,
        workers: int | None = None,
        *,
        worker_threads: int | None = 1,
        init_options: Mapping[str, Any] | None = None,
    ) -> None:
        if address is not None and not isinstance(address, str):
            raise ValueError(f"address = {address!r} must be a string such as 'auto' or 'ray://host:10001'")
        self.address = address
        self._workers = _check_workers(workers)
        self._env = thread_environment(worker_threads)
        self._init_options = dict(init_options or {})
        self._initialized_here = False

    def _ray(self) -> Any:
        ray = import_ray()
        if not ray.is_initialized():
            # "local": a new instance even where `ray start` left a cluster, which ray.init() would join
            options: dict[str, Any] = {"address": self.address or "local"}
            if self.address is None:
                options.update(num_cpus=self._workers or os.cpu_count() or 1, include_dashboard=False)
            options.update(self._init_options)
            if self._env:  # the thread limits join the caller's runtime_env (the caller's values win)
                runtime_env = dict(options.get("runtime_env") or {})
                runtime_env["env_vars"] = {**self._env, **(runtime_env.get("env_vars") or {})}
                options["runtime_env"] = runtime_env
            try:
                ray.init(**options)
            except ConnectionError as exc:  # no cluster at that address: say which, in one line
                message = " ".join(str(exc).split())
                raise ConnectionError(f"Ray address {options['address']!r}: {message}") from None
            self._initialized_here = True
        return ray

    def connect(self) -> None:
        """Initialize Ray (or join the cluster) now; a bad ``address`` raises ``ConnectionError`` naming it."""
        self._ray()

    @property
    def workers(self) -> int:
        if self._workers is not None:
            return self._workers
        return max(1, int(self._ray().cluster_resources().get("CPU", 1)))

    def map_unordered(
        self, fn: Callable[[T], R], items: Sequence[T], *, retries: int
    ) -> Iterator[tuple[int, R]]:
        ray = self._ray()
        lost_errors = tuple(
            getattr(ray.exceptions, name)
            for name in ("WorkerCrashedError", "NodeDiedError", "OutOfMemoryError", "ObjectLostError")
            if hasattr(ray.exceptions, name)
        )
        remote = ray.remote(_call).options(num_cpus=1, max_retries=retries, retry_exceptions=False)
        fn_ref = ray.put(fn)
        # a bounded number of chunks in flight: enough to keep every worker's next chunk queued and the
        # submissions pipelined (4 in flight on 2 CPUs doubled the cost per chunk, 64 matched submitting
        # everything), while the driver's ray.wait scans a short list, not every chunk of the sweep
        limit = max(64, 4 * self.workers)
        refs: dict[Any, int] = {}
        queued = iter(range(len(items)))

        def top_up() -> None:
            while len(refs) < limit:
                i = next(queued, None)
                if i is None:
                    return
                refs[remote.remote(fn_ref, items[i])] = i

        try:
            top_up()
            while refs:
                ready, _ = ray.wait(list(refs), num_returns=1)
                for ref in ready:
                    i = refs.pop(ref)
                    try:
                        value = ray.get(ref)
                    except lost_errors as exc:
                        raise WorkerLostError(
                            f"item {i}: Ray worker lost {retries + 1} time(s) (retries = {retries}): {exc}",
                            [i],
                        ) from exc
                    top_up()
                    yield i, value
        finally:
            for ref in refs:  # stopped early: queued chunks are dropped, running ones interrupted
                try:  # (not force=True: that would kill worker processes a held connection reuses)
                    ray.cancel(ref)
                except Exception:  # already finished or gone: nothing to cancel
                    pass

    def close(self) -> None:
        """Shut Ray down if this executor initialized it."""
        if self._initialized_here:
            import_ray().shutdown()
            self._initialized_here = False
