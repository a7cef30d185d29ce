"""A tiny timing harness: warm up, repeat, report the median (and the floor it must meet).

A case may name a ``reference`` callable (e.g. the compiled kernel a call wraps): the two are then timed
alternately, run after run, so that a change of the machine's load during the measurement affects both alike,
and the row reports the ratio of the medians, bounded by ``ratio_floor`` when one is given.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager, nullcontext
from dataclasses import dataclass


@dataclass(frozen=True)
class Case:
    """One benchmark: ``run`` is timed; ``floor`` [s] bounds the median (None: report only)."""

    name: str
    run: Callable[[], object]
    floor: float | None = None
    repeat: int = 20
    unit: str = "ms"
    per: str = "call"
    reference: Callable[[], object] | None = None
    """Timed alternately with ``run``; the row reports ``median(run) / median(reference)``."""
    ratio_floor: float | None = None
    """Upper bound of that ratio (None: report only)."""
    setting: Callable[[], AbstractContextManager[object]] | None = None
    """Entered around the warm-up and the timing (e.g. :func:`busy_core`, an artificial load)."""
    baseline: str | None = None
    """Name of another case of the same run: the table adds this case's median over that one's (a ratio)."""
    warmup: bool = True
    """Run once untimed first (JIT compilation, caches); False for long end-to-end runs."""


@dataclass(frozen=True)
class Timing:
    case: Case
    median: float
    best: float
    n: int
    reference_median: float | None = None

    @property
    def ratio(self) -> float | None:
        return None if self.reference_median is None else self.median / self.reference_median

    @property
    def ok(self) -> bool | None:
        checks = []
        if self.case.floor is not None:
            checks.append(self.median <= self.case.floor)
        if self.case.ratio_floor is not None and self.ratio is not None:
            checks.append(self.ratio <= self.case.ratio_floor)
        return None if not checks else all(checks)


def measure(case: Case, min_time: float = 0.5) -> Timing:
    with case.setting() if case.setting is not None else nullcontext():
        return _measure(case, min_time)


def _measure(case: Case, min_time: float) -> Timing:
    if case.warmup:
        case.run()  # warm-up (JIT compilation, caches)
        if case.reference is not None:
            case.reference()
    times: list[float] = []
    ref_times: list[float] = []
    start = time.perf_counter()
    while len(times) < case.repeat or (
        time.perf_counter() - start < min_time and len(times) < 10 * case.repeat
    ):
        if case.reference is not None:
            t0 = time.perf_counter()
            case.reference()
            ref_times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        case.run()
        times.append(time.perf_counter() - t0)
    ref = statistics.median(ref_times) if ref_times else None
    return Timing(case, statistics.median(times), min(times), len(times), ref)


@contextmanager
def busy_core(core: int = 0) -> Iterator[subprocess.Popen[bytes]]:
    """An artificial load: one process spinning on CPU ``core`` while the block runs (then killed); yields it."""
    code = f"import os\nif hasattr(os, 'sched_setaffinity'): os.sched_setaffinity(0, {{{core}}})\nwhile True: pass"
    proc = subprocess.Popen([sys.executable, "-c", code])
    try:
        time.sleep(0.2)  # let it start spinning
        yield proc
    finally:
        proc.kill()
        proc.wait()


def machine_load() -> str:
    """``uptime``'s load averages (1, 5, 15 min), the CPUs and the CPUs this process may use."""
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return (
        f"load average {load[0]:.2f}, {load[1]:.2f}, {load[2]:.2f} (1, 5, 15 min) on {os.cpu_count()} CPUs "
        f"({usable} usable)"
    )


_SCALE = {"s": 1.0, "ms": 1e3, "us": 1e6}


def format_rows(timings: list[Timing]) -> str:
    header = (
        f"{'benchmark':58s} {'median':>12s} {'best':>12s} {'floor':>12s} {'ratio':>14s} {'runs':>5s}  verdict"
    )
    lines = [header, "-" * len(header)]
    for t in timings:
        s = _SCALE[t.case.unit]
        floor = "-" if t.case.floor is None else f"{t.case.floor * s:.3g} {t.case.unit}"
        ratio = "-" if t.ratio is None else f"{t.ratio:.3f}"
        if t.ratio is not None and t.case.ratio_floor is not None:
            ratio += f" <={t.case.ratio_floor:g}"
        verdict = {None: "", True: "ok", False: "SLOWER THAN FLOOR"}[t.ok]
        lines.append(
            f"{t.case.name:58s} {t.median * s:9.3f} {t.case.unit:2s} {t.best * s:9.3f} {t.case.unit:2s} "
            f"{floor:>12s} {ratio:>14s} {t.n:5d}  {verdict}"
        )
    lines += ratio_lines(timings)
    return "\n".join(lines)


def ratio_lines(timings: list[Timing]) -> list[str]:
    """``ratio <case> / <baseline> = x`` for every case with a measured ``baseline`` (ratio of medians)."""
    by_name = {t.case.name: t for t in timings}
    out = []
    for t in timings:
        base = by_name.get(t.case.baseline) if t.case.baseline else None
        if base is not None:
            out.append(f"ratio of medians: {t.case.name} / {base.case.name} = {t.median / base.median:.3g}")
    return ([""] if out else []) + out
