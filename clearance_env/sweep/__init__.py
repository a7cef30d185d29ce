r"""Sweeps: one function mapped over many independent tasks, serially, on local processes or on Ray.

Chart builds (one threshold solve per grid node), validity maps and robustness scans (one simulation per
design and operating condition) and multi-seed RL comparisons (one training per seed) are embarrassingly
parallel: :func:`run_sweep` is their one entry point::

    rows = run_sweep(fn, tasks, executor="local" | "process" | "ray" | Executor, workers=..., out="x.jsonl")

``fn`` maps one task (a JSON-serializable object, usually a dict) to one row (a dict of JSON values). The
sweep adds ``"index"`` (position of the task) and ``"task_hash"`` (:func:`task_hash` of the task) to every
row and returns the rows in task order.

Design
------
Chunking. The pending tasks, in task order, are cut into consecutive chunks of ``chunk_size`` tasks; a
chunk is the unit that is scheduled, retried, counted by the progress bar and appended to the results
file. The default (:func:`default_chunk_size`) is 1 for the local executor and otherwise about 32
chunks per worker (at most 2048 chunks), a rule of counts only (no timing), so the same sweep is always
cut the same way. A chunk runs its tasks one after the other in one worker, so the chunk size cannot
change a row.

Ordering. Chunks finish in any order; each row carries its index, rows are placed by it, and the results
file is rewritten in task order at the end.

Resume. With ``out``, every finished chunk's rows are appended to the file, one complete JSON line per
row, and flushed, so an interrupted run (Ctrl-C, a task error, a killed driver) keeps every chunk that
finished. A run with the same tasks and ``out`` reads the file first and computes only the missing
tasks. An interrupted write leaves a torn last line: it is discarded. A row whose ``task_hash`` is not the
hash of the task at its index (or whose index is out of range) raises ``ValueError`` naming the file: it
belongs to another sweep. While a sweep runs it holds an exclusive lock on ``out`` (``out + ".lock"``,
removed at the end): a second sweep started on the same file is refused at once (:class:`OutputLockedError`).
The hash covers the task only, so a task should hold everything its row depends
on (settings, model options), not only the point of the grid. At the end the file is rewritten in task
order through a temporary file and a rename: the final file is byte-identical whatever the executor, the
workers, the chunks and the interruptions.

Determinism. Rows are stored as their JSON round trip (floats as ``repr``: exact to the bit), in the
worker, so what is returned, what is written and what a resumed run reads are the same values. Given a
deterministic ``fn``, rows are bit-identical for every executor and number of workers. Rows hold no host
or clock field; ``fn`` may add ``"wall_time_s"``, the one key :func:`row_differences` ignores. Compiled
code (numba) targets the CPU it runs on: on a cluster of different CPU models, the last bits of a row may
differ between nodes unless the code is compiled for a common target (``NUMBA_CPU_NAME=generic``).

Errors and retries. An exception raised by ``fn`` is a result of the task, not an accident of the worker:
it is not retried; the sweep stops with :class:`SweepTaskError` (task index, task hash, the original
exception's type, message and the worker's traceback), after saving the rows that finished (those of the
failing chunk before the failing task included). A simulation that fails numerically should say so in its
row (status, message): that is ``fn``'s job, and then the scan goes on. Ctrl-C (``KeyboardInterrupt``)
stops the sweep with :class:`SweepInterrupted`, a ``KeyboardInterrupt`` whose message counts the rows kept in
``out``; worker processes ignore the terminal's SIGINT (the driver stops them), and exit when the driver
dies, ``kill -9`` included. A worker that dies (killed, ``os._exit``, segfault, out of memory, a lost node) is not the
task's fault: its chunk is rerun, up to ``retries`` times (Ray: the task's ``max_retries``; processes:
the broken pool is replaced and the unfinished chunks resubmitted, see :class:`ProcessExecutor`), then
:class:`WorkerLostError` names the tasks.

Workers. ``initializer`` runs once in every worker process, before its first task of the sweep (e.g.
``torch.set_num_threads(1)``, warming numba caches); its exception stops the sweep like a task's. The
process and Ray executors set ``OMP_NUM_THREADS``, ``MKL_NUM_THREADS``, ``OPENBLAS_NUM_THREADS`` and
``NUMBA_NUM_THREADS`` to ``worker_threads`` (default 1) in their workers, so that ``workers`` workers
use ``workers`` cores; the local executor runs in the calling process and leaves it alone.

Backends. ``"local"``: serial, in this process. ``"process"``: :class:`ProcessExecutor` (``spawn``
worker processes of ``concurrent.futures``). ``"ray"``: :class:`RayExecutor`, one Ray task per chunk, on
a local instance or a cluster (``address``). Ray is an optional dependency
(``pip install "clearance-env[distributed]"``) imported only when the Ray executor is used. Any object
with a ``workers`` count and a ``map_unordered`` method (:class:`Executor`) can be passed instead.

Command line. :func:`add_sweep_arguments` adds the flags ``--executor``, ``--workers``, ``--address``,
``--chunk-size``, ``--out`` and ``--retries`` to a command; :func:`sweep_options` turns them into the
keyword arguments of :func:`run_sweep`.

Scaling. Worth distributing: many tasks of milliseconds or more each (chart builds, scans, seeds). Not:
one simulation (a sequential time integration) or the inner loop of an RL training; parallelize over
designs, conditions or seeds around them.
"""

from __future__ import annotations

from ._cli import add_sweep_arguments, sweep_options
from ._errors import OutputLockedError, SweepInterrupted, SweepTaskError, WorkerLostError, is_interrupt
from ._rows import RESERVED_KEYS, WALL_TIME_KEY, canonical_json, read_rows, row_differences, task_hash
from ._runner import CHUNKS_PER_WORKER, MAX_CHUNKS, default_chunk_size, run_sweep
from .executors import (
    THREAD_VARIABLES,
    Executor,
    LocalExecutor,
    ProcessExecutor,
    RayExecutor,
    thread_environment,
)

__all__ = [
    "CHUNKS_PER_WORKER",
    "MAX_CHUNKS",
    "RESERVED_KEYS",
    "THREAD_VARIABLES",
    "WALL_TIME_KEY",
    "Executor",
    "LocalExecutor",
    "OutputLockedError",
    "ProcessExecutor",
    "RayExecutor",
    "SweepInterrupted",
    "SweepTaskError",
    "WorkerLostError",
    "add_sweep_arguments",
    "canonical_json",
    "default_chunk_size",
    "is_interrupt",
    "read_rows",
    "row_differences",
    "run_sweep",
    "sweep_options",
    "task_hash",
    "thread_environment",
]
