"""Thread count of batched kernels: the free-core rule, the measured choice, and that neither changes a number."""

from __future__ import annotations

import pytest

from clearance_env.simulation import threads as th
from clearance_env.simulation.threads import ThreadPolicy, free_cores, threads_for_batch


@pytest.fixture
def two_cores(monkeypatch: pytest.MonkeyPatch) -> pytest.MonkeyPatch:
    monkeypatch.setattr(th, "usable_cores", lambda: 2)
    monkeypatch.setattr(th, "_max_threads", lambda: 2)
    return monkeypatch


@pytest.mark.parametrize(
    ("load", "free", "threads"),
    [(0.0, 2.0, 2), (1.0, 2.0, 2), (1.5, 1.5, 1), (2.0, 1.0, 1), (8.0, 0.0, 1)],
)
def test_free_cores_subtract_the_other_processes_load(
    two_cores, load: float, free: float, threads: int
) -> None:  # type: ignore[no-untyped-def]
    """The calling thread counts 1 in the load average: alone on an idle 2-core machine both cores are free;
    one busy process elsewhere leaves one, and the batch runs serially."""
    two_cores.setattr(th.os, "getloadavg", lambda: (load, load, load))
    assert free_cores() == pytest.approx(free)
    assert threads_for_batch(8) == threads
    assert threads_for_batch(1) == 1  # one run is never threaded


def test_policy_keeps_the_faster_option_and_retries_the_slower(two_cores) -> None:  # type: ignore[no-untyped-def]
    two_cores.setattr(th.os, "getloadavg", lambda: (0.0, 0.0, 0.0))
    policy = ThreadPolicy(retry_every=4, smoothing=1.0)
    assert policy.choose(8) == 2  # nothing measured: free cores decide
    policy.record(2, 8, 30.0)  # the first threaded batch loads its kernel: not counted
    assert policy.choose(8) == 2
    policy.record(2, 8, 0.8)  # threaded: 0.1 s a run
    assert policy.choose(8) == 1  # the other option is measured too
    policy.record(1, 8, 20.0)  # its warm-up
    assert policy.choose(8) == 1
    policy.record(1, 8, 0.4)  # serial: 0.05 s a run (a loaded machine)
    picks = []
    for _ in range(8):
        n = policy.choose(8)
        picks.append(n)
        policy.record(n, 8, 0.4 if n == 1 else 0.8)
    assert picks == [1, 1, 1, 2, 1, 1, 1, 2]  # serial, with the threaded option retried every 4th batch
    policy.record(2, 8, 0.2)  # the load went away: threaded 0.025 s a run
    assert policy.choose(8) == 2
    assert policy.seconds_per_run == {"serial": pytest.approx(0.05), "threaded": pytest.approx(0.025)}


@pytest.mark.parametrize(
    "bad", [{"retry_every": 0}, {"retry_every": 1.5}, {"smoothing": 0.0}, {"smoothing": 2.0}]
)
def test_policy_refuses_bad_settings(bad: dict) -> None:
    with pytest.raises(ValueError, match="ThreadPolicy"):
        ThreadPolicy(**bad)


def test_threads_change_no_number() -> None:
    """Serial, two threads and the measured policy give the same statistics, bit for bit."""
    from clearance_env import preset
    from clearance_env.rigid import simulate_rigid_batch

    scs = [preset("paper").with_design(m, -0.1, 0.0) for m in (0.0, 0.05, 0.1)]
    serial = simulate_rigid_batch(scs, revolutions=2.0, threads=1)
    threaded = simulate_rigid_batch(scs, revolutions=2.0, threads=2)
    policy = ThreadPolicy()
    measured = [simulate_rigid_batch(scs, revolutions=2.0, threads=policy) for _ in range(4)]
    for runs in (threaded, *measured):
        assert [r.statistics for r in runs] == [r.statistics for r in serial]
        assert [r.nsteps for r in runs] == [r.nsteps for r in serial]
    assert set(policy.seconds_per_run) == {"serial", "threaded"}  # both options were measured


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_batch_refuses_a_bad_thread_count(bad: object) -> None:
    from clearance_env import preset
    from clearance_env.rigid import simulate_rigid_batch

    with pytest.raises(ValueError, match="threads"):
        simulate_rigid_batch([preset("paper")], threads=bad)  # type: ignore[arg-type]
