"""The Gymnasium environments: checkers, defaults, determinism, pickling, registration, rewards, failures, SB3."""

from __future__ import annotations

import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest

import clearance_env  # noqa: F401  (registers the ids)
from clearance_env.rigid import IntegratorOptions

IDS = ["SliderCrankClearance-v1", "SliderCrankClearanceContextual-v1", "SliderCrankClearanceRefine-v1"]
FIDELITIES = ["chart", "rigid", "flexible"]
# the seed's Table 2 margin-1.4 design and the original mechanism, as actions on the default bounds
MARGIN_14 = np.array([2 * 0.1605 / 0.3 - 1, -0.1177 / 0.2, -0.0542 / 0.1], dtype=np.float32)
ORIGINAL = np.array([-1.0, 0.0, 0.0], dtype=np.float32)
HEAVY_FAR = np.array([1.0, 1.0, 1.0], dtype=np.float32)


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("fidelity", FIDELITIES)
def test_checkers_pass_without_warnings(env_id: str, fidelity: str) -> None:
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id, fidelity=fidelity, render_mode="rgb_array", revolutions=2.0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
        sb3_check_env(env.unwrapped, warn=True)
    # Gymnasium's checker also renders in "human" mode; without a display that mode warns that no window can open
    # (a property of the machine, tested in tests/test_refusals.py), which is not an API warning.
    machine = "render_mode='human': matplotlib's backend"
    assert [str(w.message) for w in caught if not str(w.message).startswith(machine)] == []


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_numbers(env_id: str) -> None:
    def rollout() -> list:
        key = "envelope" if "Contextual" in env_id else "randomize"
        env = gym.make(env_id, revolutions=2.0, **{key: {"omega": (80.0, 120.0), "clearance": (2e-5, 1e-4)}})
        obs, _ = env.reset(seed=123)
        out = [obs]
        for action in (MARGIN_14, ORIGINAL):
            obs, r, term, trunc, info = env.step(action)
            out += [obs, r, info["loss_events_per_rev"], info["conditions"]]
            if term or trunc:
                obs, _ = env.reset()
                out.append(obs)
        return out

    a, b = rollout(), rollout()
    for x, y in zip(a, b, strict=True):
        np.testing.assert_equal(x, y)


def test_one_trial_contract() -> None:
    env = gym.make("SliderCrankClearance-v1", revolutions=2.0)
    obs0, _ = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(MARGIN_14)
    assert terminated is True and truncated is False
    assert type(reward) is float and obs.dtype == np.float32 and obs is not obs0
    assert env.observation_space.contains(obs)
    for key in (
        "design",
        "Y0",
        "h1",
        "h2",
        "h3",
        "loss_events_per_rev",
        "free_flight_fraction",
        "min_contact_force",
        "max_contact_force",
        "reward_inertia",
        "reward_loss",
        "reward_flight",
    ):
        assert key in info, key
    assert info["design"]["m"] == pytest.approx(0.1605, abs=1e-7)
    assert info["Y0"] == pytest.approx(0.1605 * (0.1177**2 + 0.0542**2), rel=1e-6)
    terms = ("reward_inertia", "reward_loss", "reward_flight", "reward_margin")
    assert reward == pytest.approx(sum(info[k] for k in terms))
    assert not any("time" in k for k in info)


def test_reward_ordering_promised_in_the_docstring() -> None:
    env = gym.make("SliderCrankClearance-v1", fidelity="rigid")
    rewards = {}
    for name, action in (("margin-1.4", MARGIN_14), ("original", ORIGINAL), ("heavy-far", HEAVY_FAR)):
        env.reset(seed=0)
        rewards[name] = env.step(action)[1]
    assert rewards["margin-1.4"] > rewards["original"]
    assert rewards["margin-1.4"] > rewards["heavy-far"]
    # five losses a revolution, free flight 1.375 %, contact margin -0.01375 against the target 0.1
    assert rewards["original"] == pytest.approx(-(5.0 + 10 * 0.01375 + 10 * (0.1 + 0.01375)), abs=0.01)


def test_mass_and_inertia_objective_charges_mass() -> None:
    env = gym.make("SliderCrankClearance-v1", objective="mass-and-inertia", revolutions=2.0)
    env.reset(seed=0)
    at_com = np.array([1.0, 0.0, 0.0], dtype=np.float32)  # 0.3 kg at the coupler's centre of mass
    info = env.step(at_com)[4]
    assert info["Y0"] == 0.0
    assert info["objective"] == pytest.approx(0.3 * (0.152 / 2) ** 2)


def test_actions_clipped_and_nan_rejected() -> None:
    env = gym.make("SliderCrankClearance-v1", revolutions=2.0)
    env.reset(seed=0)
    info = env.step(np.array([5.0, -7.0, 0.0], dtype=np.float32))[4]
    assert info["design"] == {"m": 0.3, "a": -0.2, "b": 0.0}
    env.reset()
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0.0, 0.0], dtype=np.float32))


def test_failed_simulation_gives_a_penalized_step() -> None:
    env = gym.make(
        "SliderCrankClearance-v1",
        fidelity="rigid",
        simulation_options={"options": IntegratorOptions(max_steps=20)},
    )
    env.reset(seed=0)
    obs, reward, terminated, _, info = env.step(MARGIN_14)
    assert terminated and info["status"] == -1 and "budget" in info["failure"]
    assert reward == pytest.approx(info["reward_inertia"] - 10.0 - 10.0 - 10.0 * (0.1 + 1.0))
    assert env.observation_space.contains(obs)


def test_defaults_an_rl_user_expects() -> None:
    """Rigid links, the well-posed objective, the margin reward; the seed's setting one keyword away."""
    env = gym.make("SliderCrankClearance-v1")
    assert env.unwrapped.fidelity == "rigid" and env.unwrapped.problem.objective_name == "mass-and-inertia"
    assert env.unwrapped.trials.weights.margin_weight > 0
    obs, _ = env.reset(seed=0)
    assert obs.shape == (5,) and np.all(obs == 0.0)  # fixed conditions: a bandit
    seed_env = gym.make("SliderCrankClearance-v1", fidelity="flexible", objective="seed")
    assert seed_env.unwrapped.problem.objective_name == "seed"


def test_reset_options_set_the_conditions() -> None:
    env = gym.make("SliderCrankClearanceContextual-v1", revolutions=2.0)
    obs, info = env.reset(seed=0, options={"conditions": {"omega": 100.0, "clearance": 5e-5}})
    assert info["conditions"]["omega"] == 100.0 and info["conditions"]["clearance"] == 5e-5
    # log-normalized over 25-100 um: 50 um is at the middle of the log range -> 0
    assert obs[0] == pytest.approx(0.0) and obs[1] == pytest.approx(0.0, abs=1e-7)
    reward = env.step(ORIGINAL)[1]
    fixed = gym.make("SliderCrankClearance-v1", revolutions=2.0)
    fixed.reset(seed=0)
    assert reward == fixed.step(ORIGINAL)[1]  # the same physics as the reference scenario
    with pytest.warns(UserWarning, match="outside the training envelope"):
        obs, info = env.reset(options={"conditions": {"omega": 200.0}})  # outside: observed, clipped at 3
    assert obs[0] == pytest.approx(3.0) and info["out_of_envelope"] and info["observation_clipped"]
    with pytest.raises(ValueError, match="unknown condition"):
        env.reset(options={"conditions": {"speed": 1.0}})
    with pytest.raises(ValueError, match="mapping"):
        env.reset(options={"conditions": 3})


def test_contextual_envelope_and_held_out_set() -> None:
    from clearance_env.envs import CONTEXTUAL_ENVELOPE, HELD_OUT_CONDITIONS

    env = gym.make("SliderCrankClearanceContextual-v1", revolutions=2.0)
    seen = []
    for k in range(60):
        obs, info = env.reset(seed=k)
        c = info["conditions"]
        for key, (lo, hi) in CONTEXTUAL_ENVELOPE.items():
            assert lo <= c[key] <= hi
        assert np.all(np.abs(obs[:2]) <= 1.0) and np.all(obs[2:] == 0.0)
        seen.append(obs[:2])
    seen = np.array(seen)
    assert seen.min(axis=0).max() < -0.8 and seen.max(axis=0).min() > 0.8
    inside = [c for c in HELD_OUT_CONDITIONS if 80 <= c["omega"] <= 120 and 25e-6 <= c["clearance"] <= 100e-6]
    assert len(inside) == 16 and len(HELD_OUT_CONDITIONS) == 22
    wide = gym.make(
        "SliderCrankClearanceContextual-v1", envelope={"length_scale": (0.9, 1.1)}, revolutions=2.0
    )
    obs, info = wide.reset(seed=1)
    assert 0.9 <= info["conditions"]["length_scale"] <= 1.1 and obs[3] != 0.0
    with pytest.raises(ValueError, match="at least one"):
        gym.make("SliderCrankClearanceContextual-v1", envelope={})
    with pytest.raises(ValueError, match="envelope"):
        gym.make("SliderCrankClearanceContextual-v1", randomize={"omega": (80.0, 90.0)})


def test_scaled_mechanism_conditions_reach_the_physics() -> None:
    """length_scale s multiplies every length: the bearing force scales as s (R ~ m omega^2 l)."""
    from clearance_env.envs.conditions import apply_conditions
    from clearance_env.nominal import mean_bearing_force
    from clearance_env.params import preset

    base = preset()
    assert mean_bearing_force(apply_conditions(base, {"length_scale": 1.1})) == pytest.approx(
        1.1 * mean_bearing_force(base), rel=1e-12
    )
    assert mean_bearing_force(apply_conditions(base, {"mass_scale": 0.9})) == pytest.approx(
        0.9 * mean_bearing_force(base), rel=1e-12
    )


def test_randomized_conditions_stay_in_range() -> None:
    ranges = {"omega": (60.0, 140.0), "clearance": (1e-5, 2e-4), "stiffness": (1e7, 1e9)}
    env = gym.make("SliderCrankClearance-v1", fidelity="rigid", randomize=ranges, revolutions=2.0)
    seen = []
    obs, info = env.reset(seed=7)
    for _ in range(40):
        cond = info["conditions"]
        for key, (lo, hi) in ranges.items():
            assert lo <= cond[key] <= hi
        assert np.all(np.abs(obs) <= 1.0)
        seen.append(obs)
        obs, info = env.reset()
    seen = np.array(seen)[:, :3]
    assert seen.min(axis=0).max() < -0.5 and seen.max(axis=0).min() > 0.5  # the ranges are explored
    # the drawn conditions reach the physics: h1 ~ e^(-1/3)
    env.reset(seed=1)
    info = env.step(ORIGINAL)[4]
    from clearance_env.haines.hparams import haines_parameters
    from clearance_env.params import preset

    expected = haines_parameters(preset().with_clearance(info["conditions"]["clearance"])).critical_flypast.h1
    assert info["h1"] == pytest.approx(expected, rel=1e-9)


def test_invalid_arguments() -> None:
    with pytest.raises(ValueError, match="fidelity"):
        gym.make("SliderCrankClearance-v1", fidelity="quantum")
    with pytest.raises(ValueError, match="omega"):
        gym.make("SliderCrankClearance-v1", randomize={"omega": (-1.0, 5.0)})
    with pytest.raises(ValueError, match="inertia_ref"):
        gym.make("SliderCrankClearance-v1", inertia_ref=0.0)


def test_pickling_round_trip() -> None:
    env = gym.make("SliderCrankClearanceRefine-v1", revolutions=2.0)
    env.reset(seed=3)
    env.step(MARGIN_14)
    clone = pickle.loads(pickle.dumps(env))
    a = env.step(ORIGINAL)
    b = clone.step(ORIGINAL)
    np.testing.assert_array_equal(a[0], b[0])
    assert a[1] == b[1]


def test_refine_observes_the_last_trial() -> None:
    env = gym.make("SliderCrankClearanceRefine-v1", fidelity="rigid", revolutions=2.0)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (12,) and np.all(obs[5:] == 0.0)
    steps = 0
    truncated = False
    while not truncated:
        obs, _, terminated, truncated, info = env.step(ORIGINAL if steps == 0 else MARGIN_14)
        assert not terminated
        if steps == 0:
            np.testing.assert_allclose(obs[5:8], ORIGINAL, atol=1e-6)
            assert obs[11] == 1.0 and obs[8] == pytest.approx(np.tanh(5.0 / 5.0), abs=1e-3)
            assert obs[9] == pytest.approx(info["contact_margin"]) and obs[9] < 0.0
        steps += 1
    assert steps == 8 and obs[11] == -1.0 and obs[9] > 0.1


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ["SliderCrankClearance-v1", "clearance_env:SliderCrankClearance-v1"])
def test_make_from_a_fresh_process(env_id: str) -> None:
    code = (
        "import gymnasium, numpy as np\n"
        + ("import clearance_env\n" if ":" not in env_id else "")
        + f"env = gymnasium.make({env_id!r}, fidelity='rigid', revolutions=2.0)\n"
        "env.reset(seed=0)\n"
        "print(repr(env.step(np.array([0.2, -0.5, 0.3], dtype=np.float32))[1]))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    env = gym.make("SliderCrankClearance-v1", fidelity="rigid", revolutions=2.0)
    env.reset(seed=0)
    expected = env.step(np.array([0.2, -0.5, 0.3], dtype=np.float32))[1]
    assert float(proc.stdout.strip().splitlines()[-1]) == expected  # same numbers in another process


def test_render_rgb_array() -> None:
    env = gym.make("SliderCrankClearance-v1", render_mode="rgb_array", revolutions=2.0)
    env.reset(seed=0)
    env.step(MARGIN_14)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 10  # not a blank image


@pytest.mark.slow
def test_sac_trains_a_few_hundred_steps() -> None:
    import torch
    from stable_baselines3 import SAC

    torch.set_num_threads(1)
    env = gym.make("SliderCrankClearance-v1", fidelity="rigid", revolutions=2.0)
    model = SAC("MlpPolicy", env, learning_starts=50, batch_size=32, seed=0, verbose=0, device="cpu")
    model.learn(total_timesteps=200)
    assert model.num_timesteps == 200
    assert model.replay_buffer.size() == 200
    rewards = model.replay_buffer.rewards[:200, 0]
    assert np.all(np.isfinite(rewards)) and rewards.max() <= 0.0


def test_flexible_fidelity_measures_the_seed_finding() -> None:
    """Flexible links (the seed's model): the original mechanism keeps contact at 100 rad/s."""
    env = gym.make("SliderCrankClearance-v1", fidelity="flexible")
    env.reset(seed=0)
    info = env.step(ORIGINAL)[4]
    assert info["fidelity"] == "flexible" and info["loss_events_per_rev"] == 0.0
    assert info["min_contact_force"] > 20.0


def test_chart_fidelity_predicts_like_the_chart() -> None:
    """Chart fidelity: loss term 1 when Haines' chart predicts a loss, the margin shortfall as F."""
    env = gym.make("SliderCrankClearance-v1", fidelity="chart")
    env.reset(seed=0)
    lost = env.step(ORIGINAL)[4]
    assert lost["contact_lost"] and lost["reward_loss"] == -1.0
    assert lost["chart_shortfall"] == pytest.approx(-lost["physical_margin"]) and lost["physical_margin"] < 0
    env.reset()
    kept = env.step(MARGIN_14)[4]
    assert not kept["contact_lost"] and kept["reward_loss"] == 0.0 and kept["reward_flight"] == 0.0
    assert kept["chart_margin"] == pytest.approx(0.585, abs=0.01)
