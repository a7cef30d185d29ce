"""The benchmark runner: ``--check`` turns a missed floor into exit status 1 (and a met one into 0)."""

from __future__ import annotations

import sys
import types

import pytest

import benchmarks.__main__ as runner
from benchmarks.harness import Case


@pytest.mark.parametrize(("floor", "status"), [(1e-9, 1), (10.0, 0)])
def test_check_exit_status_follows_the_floors(monkeypatch, capsys, floor: float, status: int) -> None:  # type: ignore[no-untyped-def]
    fake = types.ModuleType("benchmarks.bench_fake")
    fake.cases = lambda: [Case("sleepless", lambda: sum(range(1000)), floor=floor, repeat=3)]  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "benchmarks.bench_fake", fake)
    monkeypatch.setattr(
        runner.pkgutil, "iter_modules", lambda paths: [types.SimpleNamespace(name="bench_fake")]
    )
    assert runner.main(["--check"]) == status
    assert runner.main([]) == 0  # without --check the table is printed and the status is 0
    assert "sleepless" in capsys.readouterr().out


def test_exudyn_ratios_are_skipped_with_a_reason_without_exudyn(monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    import benchmarks.bench_exudyn as bench

    real = bench.importlib.util.find_spec
    monkeypatch.setattr(
        bench.importlib.util, "find_spec", lambda name, *a: None if name == "exudyn" else real(name, *a)
    )
    assert bench.cases() == []
    assert "bench_exudyn skipped: Exudyn is not installed" in capsys.readouterr().err


def test_ratio_lines_divide_the_medians() -> None:
    from benchmarks.harness import Timing, format_rows

    fast = Case("fast", lambda: None)
    slow = Case("slow", lambda: None, baseline="fast")
    text = format_rows([Timing(slow, 3.0, 2.0, 3), Timing(fast, 0.5, 0.4, 3)])
    assert "ratio of medians: slow / fast = 6" in text
