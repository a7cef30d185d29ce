"""A tiny timing harness: warm up, repeat, report the median (and the floor it must meet)."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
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
    warmup: bool = True
    """Run once untimed first (JIT compilation, caches); False for long end-to-end runs."""


@dataclass(frozen=True)
class Timing:
    case: Case
    median: float
    best: float
    n: int

    @property
    def ok(self) -> bool | None:
        return None if self.case.floor is None else self.median <= self.case.floor


def measure(case: Case, min_time: float = 0.5) -> Timing:
    if case.warmup:
        case.run()  # warm-up (JIT compilation, caches)
    times: list[float] = []
    start = time.perf_counter()
    while len(times) < case.repeat or (
        time.perf_counter() - start < min_time and len(times) < 10 * case.repeat
    ):
        t0 = time.perf_counter()
        case.run()
        times.append(time.perf_counter() - t0)
    return Timing(case, statistics.median(times), min(times), len(times))


_SCALE = {"s": 1.0, "ms": 1e3, "us": 1e6}


def format_rows(timings: list[Timing]) -> str:
    header = f"{'benchmark':58s} {'median':>12s} {'best':>12s} {'floor':>12s} {'runs':>5s}  verdict"
    lines = [header, "-" * len(header)]
    for t in timings:
        s = _SCALE[t.case.unit]
        floor = "-" if t.case.floor is None else f"{t.case.floor * s:.3g} {t.case.unit}"
        verdict = {None: "", True: "ok", False: "SLOWER THAN FLOOR"}[t.ok]
        lines.append(
            f"{t.case.name:58s} {t.median * s:9.3f} {t.case.unit:2s} {t.best * s:9.3f} {t.case.unit:2s} "
            f"{floor:>12s} {t.n:5d}  {verdict}"
        )
    return "\n".join(lines)
