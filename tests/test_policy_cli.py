"""``clearance-env policy``: a saved SB3 policy gives, for given conditions, the design its forward pass gives."""

from __future__ import annotations

import json

import numpy as np
import pytest

from clearance_env.cli import main

pytest.importorskip("stable_baselines3")


def test_policy_prints_the_design_of_its_deterministic_action(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    import gymnasium as gym
    import torch
    from stable_baselines3 import TD3

    import clearance_env  # noqa: F401

    torch.set_num_threads(1)
    env = gym.make("SliderCrankClearanceContextual-v1", fidelity="chart")
    model = TD3("MlpPolicy", env, learning_starts=8, batch_size=8, seed=0, device="cpu").learn(16)
    path = tmp_path / "td3.zip"
    model.save(path)
    (tmp_path / "td3.json").write_text(
        json.dumps({"algo": "TD3", "env_id": "SliderCrankClearanceContextual-v1"})
    )
    code = main(
        ["policy", "--policy", str(path), "--omega", "90", "--clearance", "7e-5", "--json", "--evaluate"]
    )
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["algo"] == "TD3" and data["conditions"]["omega"] == 90.0
    obs, _ = env.reset(options={"conditions": {"omega": 90.0, "clearance": 7e-5}})
    expected = env.unwrapped.problem.bounds.from_unit(model.predict(obs, deterministic=True)[0])
    assert [data["design"][k] for k in "mab"] == pytest.approx(expected.tolist(), rel=1e-6)
    assert np.isfinite(data["evaluation"]["reward"])
    # bad inputs: one line, status 2
    for argv in (
        ["policy", "--policy", str(tmp_path / "none.zip")],
        ["policy", "--policy", str(path), "--omega", "-5"],
    ):
        assert main(argv) == 2
        assert len(capsys.readouterr().err.strip().splitlines()) == 1
    # a condition the policy never observed (stiffness fixed at 1e8 in training) is refused, not answered
    assert main(["policy", "--policy", str(path), "--stiffness", "1e10"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--stiffness" in err[0] and "never saw" in err[0] and "fixed at 1e+08" in err[0]
    # outside the envelope but observable: one warning line on stderr (the environment's own warning is not
    # repeated), and the design
    assert main(["policy", "--policy", str(path), "--omega", "130", "--json"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "outside the training envelope [80, 120]" in err[0]
    # the reference value itself is not an override
    assert main(["policy", "--policy", str(path), "--stiffness", "1e8", "--json"]) == 0
    capsys.readouterr()
