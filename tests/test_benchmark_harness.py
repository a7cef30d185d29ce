"""Paired benchmark rows: the ratio floor decides the verdict; an artificial load is started and stopped."""

from __future__ import annotations

import pytest

from benchmarks.harness import Case, busy_core, format_rows, machine_load, measure


@pytest.mark.parametrize(("ratio_floor", "ok"), [(1e-9, False), (1e9, True)])
def test_the_ratio_floor_decides_a_paired_row(ratio_floor: float, ok: bool) -> None:
    calls = {"run": 0, "reference": 0}

    def run() -> None:
        calls["run"] += 1
        sum(range(1000))

    def reference() -> None:
        calls["reference"] += 1
        sum(range(1000))

    t = measure(Case("paired", run, repeat=3, reference=reference, ratio_floor=ratio_floor), min_time=0.0)
    assert calls["run"] == calls["reference"] == t.n + 1  # timed alternately, one warm-up each
    assert t.ratio is not None and t.ratio > 0 and t.ok is ok
    assert ("SLOWER THAN FLOOR" in format_rows([t])) is (not ok)


def test_busy_core_runs_a_spinning_process_only_inside_the_block() -> None:
    with busy_core() as proc:
        assert proc.poll() is None  # spinning
    assert proc.poll() is not None  # killed and reaped when the block ends


def test_machine_load_names_the_three_load_averages() -> None:
    text = machine_load()
    assert text.startswith("load average ") and "(1, 5, 15 min)" in text and "usable" in text
