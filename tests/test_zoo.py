"""RL Baselines3 Zoo trains on the design environments with the repository's hyperparameter files."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
pytest.importorskip("rl_zoo3", reason="RL Baselines3 Zoo is part of the 'rl' extra")


def test_zoo_trains_200_steps_and_saves_a_usable_policy(tmp_path: Path) -> None:
    cmd = [
        sys.executable,
        "-m",
        "rl_zoo3.train",
        "--algo",
        "td3",
        "--env",
        "SliderCrankClearanceContextual-v1",
        "--gym-packages",
        "clearance_env",
        "--conf-file",
        str(ROOT / "hyperparams" / "td3.yml"),
        "-n",
        "200",
        "-f",
        str(tmp_path),
        "--seed",
        "0",
        "--eval-freq",
        "-1",
        "--num-threads",
        "1",
        "--log-interval",
        "-2",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False, cwd=ROOT, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    run = tmp_path / "td3" / "SliderCrankClearanceContextual-v1_1"
    with (run / "0.monitor.csv").open() as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    # one design trial per episode: 200 episodes of length 1, every reward a finite design score
    assert len(rows) == 200 and {r["l"] for r in rows} == {"1"}
    rewards = np.array([float(r["r"]) for r in rows])
    assert np.all(np.isfinite(rewards)) and rewards.max() <= 0.0 and rewards.min() > -100.0
    from stable_baselines3 import TD3

    model = TD3.load(run / "SliderCrankClearanceContextual-v1.zip", device="cpu")
    action, _ = model.predict(np.zeros(5, dtype=np.float32), deterministic=True)
    assert action.shape == (3,) and np.all(np.abs(action) <= 1.0)


@pytest.mark.parametrize("algo", ["sac", "td3", "ppo"])
def test_hyperparameter_files_cover_both_design_ids(algo: str) -> None:
    import yaml

    conf = yaml.safe_load((ROOT / "hyperparams" / f"{algo}.yml").read_text())
    assert {"SliderCrankClearance-v1", "SliderCrankClearanceContextual-v1"} <= set(conf)
    for params in conf.values():
        assert params["policy"] == "MlpPolicy" and params["n_timesteps"] >= 1000


@pytest.mark.parametrize("algo", ["sac", "td3", "ppo"])
def test_zoo_search_fixes_gamma_for_the_one_step_tiers(algo: str) -> None:
    optuna = pytest.importorskip("optuna")
    from rl_zoo3.hyperparams_opt import HYPERPARAMS_SAMPLER

    from baselines.zoo_search import FIXED, fixed_gamma_sampler

    sampler = fixed_gamma_sampler(HYPERPARAMS_SAMPLER[algo])
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    for _ in range(3):
        trial = study.ask()
        params = sampler(trial, 3, 1, {"using_her_replay_buffer": False})
        assert params["gamma"] == pytest.approx(1.0 - FIXED["one_minus_gamma"])
        assert (
            "one_minus_gamma" not in trial.params and "learning_rate" in trial.params
        )  # fixed, not searched
        if algo == "ppo":
            assert params["gae_lambda"] == pytest.approx(1.0 - FIXED["one_minus_gae_lambda"])
