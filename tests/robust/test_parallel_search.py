"""The search's worker processes change nothing but the wall time: the multi-fidelity search with 2 workers
(simulations run ahead of the serial order, those past a failing point dropped) returns the design, history,
stages, dip constraints and simulator calls of the serial search (1 worker), on the rigid simulator."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import clearance_env.robust.methods as methods
from clearance_env.robust.envelope import EnvelopePoint, Lookahead
from clearance_env.robust.verify import SteadyPoint, worker_pool

from .test_dip_constraint import ENV, _quick_multi_fidelity


def _failing_verification(omega: float) -> SimpleNamespace:
    """A failed verification with one failing point at ``omega`` on the worn joint (a dip to repair)."""
    p = SteadyPoint(EnvelopePoint(omega, 1e-4, ENV.stiffness[0]), 0.05, 5.0, 0.05, 0.0, 100.0, 8, True)
    return SimpleNamespace(
        passed=False,
        failing=[p],
        coverage={"speeds": {"dense_relative_step": 0.02}},
        worst_min_force_ratio=0.05,
        worst_point=p.point,
        simulator_calls={"rigid": 1},
    )


def _design(workers: int, monkeypatch: pytest.MonkeyPatch):  # type: ignore[no-untyped-def]
    """Multi-fidelity on the paper preset over ``ENV``: rigid refinement with the omega line search, two
    repairs (each verification fails at a new speed: two dip windows), ``workers`` search processes."""
    seen: list[dict[str, object]] = []

    def fake_verify(problem, envelope, x, requirement, **kw):  # type: ignore[no-untyped-def]
        seen.append(kw)
        return _failing_verification((165.0, 185.0, 175.0)[len(seen) - 1])

    monkeypatch.setattr(methods, "verify_design", fake_verify)
    res = _quick_multi_fidelity(
        budget=600,
        bisections=1,
        step=0.2,
        omega_samples=2,
        max_repairs=2,
        workers=workers,
        verify_options={"workers": workers},
    )
    return res, seen


def test_parallel_search_is_the_serial_search(monkeypatch: pytest.MonkeyPatch) -> None:
    serial, _ = _design(1, monkeypatch)
    parallel, kws = _design(2, monkeypatch)
    np.testing.assert_array_equal(parallel.x, serial.x)  # bit for bit: the same simulations
    assert parallel.fun == serial.fun
    assert parallel.history == serial.history
    assert parallel.stages == serial.stages
    assert parallel.dip_constraints == serial.dip_constraints
    assert parallel.simulator_calls == serial.simulator_calls
    assert parallel.message == serial.message
    assert len(serial.dip_constraints) == 2  # the two repairs' windows were screened in every evaluation
    # the workers did run ahead, and some of it was dropped (screenings that stopped at a failing point)
    w = parallel.search_workers
    assert w["workers"] == 2 and w["used"] == serial.simulator_calls["rigid"] and w["runs"] > w["used"]
    assert serial.search_workers == {"workers": 1, "runs": 0, "used": 0}
    # the verification ran in the search's processes
    assert all(kw["executor"] is not None for kw in kws) and len(kws) == 3


def _square(v: float) -> float:
    return v * v


def test_lookahead_hands_out_results_in_the_callers_order() -> None:
    """Tasks run ahead are returned when asked for, in the caller's order; what is never asked for is dropped."""
    from functools import partial

    pool = worker_pool(2)
    try:
        la: Lookahead[float] = Lookahead(pool, 2)
        la.ahead([(k, partial(_square, float(k))) for k in range(5)])
        assert [la(k, partial(_square, float(k))) for k in (0, 1, 2)] == [0.0, 1.0, 4.0]
        assert la(7, partial(_square, 7.0)) == 49.0  # not planned: run when asked for
        la.close()
        assert la.used == 4 and 4 <= la.runs <= 6  # at most the 2 workers' worth run ahead in vain
    finally:
        pool.shutdown()
    with pytest.raises(ValueError, match=r"workers = 0 must be an integer in \[1, 256\]"):
        Lookahead(None, 0)
    serial: Lookahead[float] = Lookahead(None, 1)
    serial.ahead([(1, partial(_square, 1.0))])
    assert serial(3, partial(_square, 3.0)) == 9.0 and serial.runs == 0
