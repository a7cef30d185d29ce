"""The a-priori cost of an envelope's simulations, checked against runs, and the design command's refusal."""

from __future__ import annotations

import pytest

from clearance_env.cli import main
from clearance_env.params import preset
from clearance_env.rigid import simulate_rigid
from clearance_env.robust.cost import MAX_SIMULATION_STEPS, check_envelope_cost, simulation_steps
from clearance_env.robust.envelope import OperatingEnvelope


@pytest.mark.parametrize("omega", [3.0, 30.0, 100.0])
def test_the_estimate_follows_the_rigid_runs(omega: float) -> None:
    """Estimated and counted accepted steps agree within 35 % from 3 to 100 rad/s (a 30-fold range of cost)."""
    sc = preset("paper").with_omega(omega)
    counted = simulate_rigid(sc, revolutions=2).nsteps
    assert simulation_steps(sc, "rigid", 2.0) == pytest.approx(counted, rel=0.35)


def test_the_cost_grows_like_one_over_omega() -> None:
    sc = preset("paper")
    slow, fast = simulation_steps(sc.with_omega(1.0), "flexible", 6), simulation_steps(sc, "flexible", 6)
    assert slow / fast == pytest.approx(100.0, rel=0.3)


def test_a_slow_envelope_is_refused_with_the_speed_that_would_do() -> None:
    base = preset("paper")
    env = OperatingEnvelope(omega=(1e-4, 150.0), clearance=(5e-5, 3e-4), stiffness=(5e7, 2e8))
    with pytest.raises(
        ValueError, match=r"\[operating\] omega .* raise the low end of omega to at least"
    ) as info:
        check_envelope_cost(env, base, "flexible", 6.0)
    omega_min = float(str(info.value).rsplit("at least ", 1)[1].split()[0])
    raised = OperatingEnvelope(omega=(omega_min * 1.01, 150.0), clearance=(5e-5, 3e-4), stiffness=(5e7, 2e8))
    point, steps = check_envelope_cost(raised, base, "flexible", 6.0)
    assert point.omega == raised.omega[0] and point.stiffness == 2e8 and steps <= MAX_SIMULATION_STEPS


def test_design_refuses_it_in_one_line(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    config = tmp_path / "slow.toml"
    config.write_text('preset = "paper"\n[operating]\nomega = [1e-4, 150]\n')
    assert main(["design", "--config", str(config)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(
        "clearance-env design: error: [operating] omega = [0.0001, 150.0]"
    )


def test_the_progress_line_counts_simulator_calls_and_the_time_left() -> None:
    from scipy.optimize import OptimizeResult

    from clearance_env.cli.design import _ProgressLog

    lines: list[str] = []
    progress = _ProgressLog(lines.append, 100, every_s=0.0)
    progress.start -= 10.0  # 10 s into the search
    progress(OptimizeResult(x=None, fun=1.5e-3, nfev=2, simulator_calls=25))
    assert len(lines) == 1
    assert "2 envelope evaluations, 25 of at most 100 simulator calls" in lines[0]
    assert "at most ~30 s more in the search" in lines[0]  # 10 s / 25 calls x 75 calls left
    assert lines[0].endswith("current J = 1.5000e-03")
