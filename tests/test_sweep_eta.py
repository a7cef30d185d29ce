"""The sweep bar's remaining time is measured after the workers' warm-up, not from the compile-heavy first chunk."""

from __future__ import annotations

import pytest

from clearance_env.sweep._eta import WarmRate


class _Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_the_estimate_ignores_each_workers_first_chunk() -> None:
    """Two workers; each first chunk of 10 rows takes 60 s (imports, kernels), then a chunk of 10 rows lands
    every second. 1000 rows: the honest remaining time after 40 rows is 960 rows / 10 rows/s = 96 s (a rate
    from the start would say 40 rows in 62 s: 1488 s)."""
    clock = _Clock()
    eta = WarmRate(1000, warmup=2, clock=clock)
    assert eta.remaining_seconds is None and eta.postfix() == "eta ? (warming up)"
    clock.t = 60.0
    eta.landed(10)
    clock.t = 60.5
    eta.landed(10)  # the second worker's warm-up chunk starts the clock
    assert eta.remaining_seconds is None  # nothing landed since
    clock.t = 61.5
    eta.landed(10)
    clock.t = 62.5
    eta.landed(10)
    assert eta.rate == pytest.approx(10.0)
    assert eta.remaining_seconds == pytest.approx(96.0)
    assert eta.postfix() == "eta 1:36, 10 row/s"


def test_hours_are_shown_when_the_sweep_is_long() -> None:
    clock = _Clock()
    eta = WarmRate(100_011, warmup=1, clock=clock)
    eta.landed(1)
    clock.t = 10.0
    eta.landed(10)  # 1 row/s, 100000 rows left
    assert eta.postfix() == "eta 27:46:40, 1 row/s"


def test_a_sweep_shows_the_estimate_on_its_bar(capsys: pytest.CaptureFixture[str]) -> None:
    from clearance_env.sweep import run_sweep

    rows = run_sweep(
        lambda task: {"y": task["x"] * 2}, [{"x": i} for i in range(5)], executor="local", progress=True
    )
    assert [r["y"] for r in rows] == [0, 2, 4, 6, 8]
    err = capsys.readouterr().err
    assert "eta ? (warming up)" in err and "row/s" in err
