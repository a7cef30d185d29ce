"""Ctrl-C, a killed driver and concurrent sweeps: one line and status 130, no orphaned workers, no lost rows.

Every signal is sent only after the child shows that it is working (a progress line or a row in its file), so
the tests do not depend on timing; the waits have generous ceilings that only a hang reaches.
"""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from clearance_env.cli import main
from clearance_env.sweep import OutputLockedError, SweepInterrupted, read_rows, run_sweep
from clearance_env.sweep._lock import lock_path, output_lock

ROOT = Path(__file__).resolve().parents[1]
CEILING_S = 300.0  # a child that shows nothing for this long is a failure (cold numba caches take ~1 min)


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONUNBUFFERED": "1"}


def _start(args: list[str]) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [sys.executable, *args],
        cwd=ROOT,
        env=_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,  # its own process group: killpg reaches its workers, as a terminal's Ctrl-C
        preexec_fn=_default_sigint,
    )


def _default_sigint() -> None:
    """In the child: SIGINT's default action. A shell starts background jobs with SIGINT ignored, which
    children inherit, and Python installs its Ctrl-C handler only where SIGINT is not ignored."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _read_until(proc: subprocess.Popen[bytes], needle: bytes) -> bytes:
    """The child's stderr up to and including ``needle`` (fails if it exits or stays silent too long)."""
    assert proc.stderr is not None
    fd, buf, start = proc.stderr.fileno(), b"", time.monotonic()
    while needle not in buf:
        assert time.monotonic() - start < CEILING_S, f"no {needle!r} on stderr: {buf[-500:]!r}"
        ready, _, _ = select.select([fd], [], [], 0.1)
        if ready:
            chunk = os.read(fd, 65536)
            assert chunk, f"exited ({proc.wait()}) before {needle!r}: {buf[-2000:]!r}"
            buf += chunk
    return buf


def _interrupt(proc: subprocess.Popen[bytes], seen: bytes = b"") -> tuple[int, list[str]]:
    """SIGINT to the child's process group; its exit status and its stderr lines (progress bars dropped)."""
    os.killpg(proc.pid, signal.SIGINT)
    assert proc.stderr is not None
    rest = proc.stderr.read()
    status = proc.wait(timeout=60)
    text = (seen + rest).decode()
    lines = [ln for ln in text.replace("\r", "\n").splitlines() if ln.strip() and "rev [" not in ln]
    return status, lines


def _wait_for(condition, what: str) -> None:  # type: ignore[no-untyped-def]
    start = time.monotonic()
    while not condition():
        assert time.monotonic() - start < CEILING_S, f"timed out waiting for {what}"
        time.sleep(0.05)


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, dead but not yet reaped by its new parent, counts as dead)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != "Z"


# -- the task functions the worker processes import -------------------------------------------------------


def sleepy_row(task: dict) -> dict:
    """Write this worker's pid into ``task["dir"]``, then sleep (a long task)."""
    Path(task["dir"], f"{os.getpid()}.pid").write_text(str(os.getppid()))
    time.sleep(task["sleep"])
    return {"k": task["k"]}


def quick_row(task: dict) -> dict:
    return {"k": task["k"], "square": task["k"] ** 2}


# -- tests ------------------------------------------------------------------------------------------------


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_workers_exit_when_their_driver_is_killed(tmp_path: Path) -> None:
    driver = textwrap.dedent(
        f"""
        from clearance_env.sweep import run_sweep
        from tests.test_interrupts import sleepy_row
        tasks = [{{"k": k, "sleep": 600, "dir": {str(tmp_path)!r}}} for k in range(2)]
        run_sweep(sleepy_row, tasks, executor="process", workers=2, chunk_size=1, progress=False)
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", driver], cwd=ROOT, env=_env(), start_new_session=True)
    try:
        _wait_for(lambda: len(list(tmp_path.glob("*.pid"))) == 2, "both workers to start their task")
        workers = [int(p.stem) for p in tmp_path.glob("*.pid")]
        assert all(int(p.read_text()) == proc.pid for p in tmp_path.glob("*.pid"))  # the driver's children
        proc.kill()  # kill -9: no cleanup code runs in the driver
        proc.wait()
        _wait_for(lambda: not any(_alive(pid) for pid in workers), "the orphaned workers to exit")
    finally:
        for pid in [int(p.stem) for p in tmp_path.glob("*.pid")]:
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)


def test_a_second_sweep_on_a_held_file_is_refused_and_a_dead_holder_frees_it(tmp_path: Path) -> None:
    out = tmp_path / "rows.jsonl"
    tasks = [{"k": k} for k in range(5)]
    holder = textwrap.dedent(
        f"""
        import sys, time
        from pathlib import Path
        from clearance_env.sweep._lock import output_lock
        with output_lock(Path({str(out)!r})):
            print("held", file=sys.stderr, flush=True)
            time.sleep(600)
        """
    )
    proc = _start(["-c", holder])
    try:
        _read_until(proc, b"held")
        with pytest.raises(OutputLockedError, match=f"process {proc.pid}"):
            run_sweep(quick_row, tasks, out=out, progress=False)
        assert not out.exists()  # refused before reading or writing anything
    finally:
        proc.kill()  # kill -9: the kernel releases the lock; the stale lock file is taken over
        proc.wait()
    assert lock_path(out).exists()
    rows = run_sweep(quick_row, tasks, out=out, progress=False)
    assert [r["square"] for r in read_rows(out)] == [k * k for k in range(5)] == [r["square"] for r in rows]
    assert not lock_path(out).exists()  # removed when the sweep ends


def test_the_lock_excludes_within_one_process_too(tmp_path: Path) -> None:
    out = tmp_path / "rows.jsonl"
    with output_lock(out):
        with pytest.raises(OutputLockedError, match="another running sweep"):
            with output_lock(out):
                pass
    with output_lock(out):  # released
        pass


def test_scan_into_a_held_file_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    designs = tmp_path / "d.csv"
    designs.write_text("m,a,b\n0.0,0.0,0.0\n")
    out = tmp_path / "scan.jsonl"
    with output_lock(out):
        status = main(
            ["scan", "--designs-file", str(designs), "--fidelity", "chart", "--out", str(out), "--quiet"]
        )
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1
    assert str(out) in err[0] and "another running sweep" in err[0]


def test_sweep_interrupted_counts_the_rows_kept(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from tests.test_sweep import TASKS, cheap_row

    out = tmp_path / "rows.jsonl"
    monkeypatch.setenv("SWEEP_TEST_INTERRUPT_AT", "9")
    with pytest.raises(SweepInterrupted) as info:
        run_sweep(cheap_row, TASKS, chunk_size=4, out=out, progress=False)
    assert isinstance(info.value, KeyboardInterrupt)
    assert info.value.finished == len(read_rows(out)) == 8
    assert (
        str(info.value)
        == f"interrupted; 8 of {len(TASKS)} rows kept in {out}, rerun the same command to resume"
    )


@pytest.mark.parametrize(
    "model, revolutions", [("rigid", "3000"), pytest.param("flexible", "5000", marks=pytest.mark.slow)]
)
def test_ctrl_c_stops_a_long_simulation(model: str, revolutions: str) -> None:
    """A minute (rigid) or 20 minutes (flexible) of work: Ctrl-C once the bar shows -> status 130, one line."""
    proc = _start(["-m", "clearance_env.cli", "simulate", "--model", model, "--revolutions", revolutions])
    seen = _read_until(proc, b" rev [")
    status, lines = _interrupt(proc, seen)
    assert status == 130
    assert lines == ["clearance-env simulate: interrupted"]


def test_ctrl_c_during_a_scan_keeps_its_rows(tmp_path: Path) -> None:
    designs = tmp_path / "d.csv"
    designs.write_text("m,a,b\n" + "".join(f"0.0{k},-0.05,0.0\n" for k in range(10)))
    out = tmp_path / "scan.jsonl"
    args = ["-m", "clearance_env.cli", "scan", "--designs-file", str(designs), "--fidelity", "rigid"]
    args += ["--revolutions", "40", "--out", str(out), "--executor", "local", "--quiet"]
    proc = _start(args)
    _wait_for(lambda: out.exists() and out.read_bytes().count(b"\n") >= 1, "the first row")
    status, lines = _interrupt(proc)
    kept = len(read_rows(out))
    assert status == 130
    assert lines == [
        f"clearance-env scan: interrupted; {kept} of 10 rows kept in {out}, rerun the same command to resume"
    ]
    assert 1 <= kept < 10


@pytest.mark.slow
def test_ctrl_c_during_a_process_scan_is_one_line_and_leaves_no_process(tmp_path: Path) -> None:
    designs = tmp_path / "d.csv"
    designs.write_text("m,a,b\n" + "".join(f"0.0{k},-0.05,0.0\n" for k in range(10)))
    out = tmp_path / "scan.jsonl"
    args = ["-m", "clearance_env.cli", "scan", "--designs-file", str(designs), "--fidelity", "rigid"]
    args += ["--revolutions", "40", "--out", str(out), "--workers", "2", "--chunk-size", "1", "--quiet"]
    proc = _start(args)
    _wait_for(lambda: out.exists() and out.read_bytes().count(b"\n") >= 1, "the first row")
    status, lines = _interrupt(proc)
    assert status == 130
    assert len(lines) == 1 and lines[0].startswith("clearance-env scan: interrupted; ")
    group = subprocess.run(["ps", "-o", "pid=", "-g", str(proc.pid)], capture_output=True, text=True).stdout
    _wait_for(
        lambda: (
            not subprocess.run(
                ["ps", "-o", "pid=", "-g", str(proc.pid)], capture_output=True, text=True
            ).stdout.strip()
        ),
        f"the process group to end ({group.split()})",
    )


@pytest.mark.slow
def test_ctrl_c_during_design_is_one_line() -> None:
    proc = _start(["-m", "clearance_env.cli", "design", "--config", "examples/paper.toml"])
    seen = _read_until(proc, b"design: multi-fidelity")
    time.sleep(3.0)  # inside the search (any moment of it: the outcome must not depend on it)
    status, lines = _interrupt(proc, seen)
    assert status == 130
    assert lines[1:] == ["clearance-env design: interrupted"]


@pytest.mark.slow
def test_ctrl_c_during_the_comparison_is_one_line(tmp_path: Path) -> None:
    proc = _start(["-m", "baselines.compare", "--executor", "local", "--out", str(tmp_path)])
    seen = _read_until(proc, b"comparison:")
    status, lines = _interrupt(proc, seen)
    assert status == 130
    assert [ln for ln in lines if not ln.startswith("comparison:")] == [
        "python -m baselines.compare: interrupted; no report written (the tasks keep no results file)"
    ]


def test_comparison_on_ray_without_a_cluster_is_one_line(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    if Path("/tmp/ray/ray_current_cluster").exists():
        pytest.skip("a Ray cluster runs on this machine")
    args = [sys.executable, "-m", "baselines.compare", "--executor", "ray", "--address", "auto"]
    env = {k: v for k, v in _env().items() if k != "RAY_ADDRESS"}
    res = subprocess.run([*args, "--out", str(tmp_path)], cwd=ROOT, env=env, capture_output=True, text=True)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Ray address 'auto'" in lines[0], res.stderr
