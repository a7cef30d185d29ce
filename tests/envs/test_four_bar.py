"""The four-bar ids: checkers, the reward against an independent rigid run, action size, determinism, failures."""

from __future__ import annotations

import types
import warnings

import gymnasium as gym
import numpy as np
import pytest

import clearance_env  # noqa: F401  (registers the ids)
from clearance_env.params import Counterweight, FourBar, Scenario
from clearance_env.rewards import RewardWeights, reward_terms
from clearance_env.rigid import IntegratorOptions, simulate_rigid
from clearance_env.robust.mechanism_file import CounterweightEntry, CounterweightSpace

IDS = ["FourBarClearance-v1", "FourBarClearanceContextual-v1"]
REVS = 2.0
ACTION = np.array([0.2, -0.4, 0.3], dtype=np.float32)
ROCKER = CounterweightEntry("rocker", (0.0, 0.2), (-0.05, 0.05), (-0.02, 0.02))


def _coupler_design(u: np.ndarray) -> tuple[float, float, float]:
    """The action's design on examples/four_bar.toml's box, computed here by hand (not by the package)."""
    u = np.asarray(u, dtype=np.float64)
    return (
        0.0 + 0.5 * (u[0] + 1.0) * 0.3,
        -0.2 + 0.5 * (u[1] + 1.0) * 0.4,
        -0.1 + 0.5 * (u[2] + 1.0) * 0.2,
    )


def _independent_reward(scenario: Scenario, objective: float) -> dict:
    res = simulate_rigid(scenario, revolutions=REVS)
    ev = types.SimpleNamespace(success=res.success, statistics=res.statistics)
    return reward_terms(objective, ev, RewardWeights())  # type: ignore[arg-type]


@pytest.mark.parametrize("env_id", IDS)
def test_checkers_pass_without_warnings(env_id: str) -> None:
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id, revolutions=REVS)
    assert isinstance(env.unwrapped.base_scenario.mechanism, FourBar)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
        sb3_check_env(env.unwrapped, warn=True)
    assert [str(w.message) for w in caught] == []


def test_step_reward_is_reward_terms_of_an_independent_rigid_run() -> None:
    env = gym.make("FourBarClearance-v1", revolutions=REVS)
    env.reset(seed=0)
    _, reward, terminated, truncated, info = env.step(ACTION)
    assert terminated and not truncated and info["status"] == 0
    m, a, b = _coupler_design(ACTION)
    sc = Scenario(mechanism=FourBar()).with_design(m, a, b)  # examples/four_bar.toml: 100 rad/s, 50 um at A
    assert sc.joint.name == "A"
    j = m * (a * a + b * b) + m * (0.5 * 0.152) ** 2  # "mass-and-inertia", l_ref = l3 / 2
    ref = _independent_reward(sc, j)
    assert reward == ref["reward"]
    for key in ("reward_inertia", "reward_loss", "reward_flight", "reward_margin", "loss_events_per_rev"):
        assert info[key] == ref[key], key


def test_action_size_follows_the_counterweight_list() -> None:
    assert gym.make("FourBarClearance-v1").action_space.shape == (3,)
    coupler = CounterweightSpace.coupler()
    space = CounterweightSpace((*coupler.entries, ROCKER))
    env = gym.make("FourBarClearance-v1", counterweights=space, revolutions=REVS)
    assert env.action_space.shape == (6,)
    assert gym.make("FourBarClearanceContextual-v1", counterweights=space).action_space.shape == (6,)
    env.reset(seed=0)
    action = np.array([*ACTION, 0.5, -0.5, 1.0], dtype=np.float32)
    _, reward, _, _, info = env.step(action)
    assert list(info["design_vector"]) == [*space.names]
    # the rocker counterweight reaches the physics: the same reward as a rigid run carrying it
    m, a, b = _coupler_design(ACTION)
    rocker = Counterweight(0.75 * 0.2, -0.025, 0.02, body="rocker")
    sc = Scenario(mechanism=FourBar(), extra_counterweights=(rocker,)).with_design(m, a, b)
    l_ref = 0.5 * 0.152
    j = (
        m * (a * a + b * b)
        + m * l_ref**2
        + rocker.mass * (rocker.a**2 + rocker.b**2)
        + rocker.mass * l_ref**2
    )
    ref = _independent_reward(sc, j)
    assert reward == ref["reward"]
    with pytest.raises(ValueError, match=r"shape \(6,\)"):
        env.step(ACTION)


def test_same_seed_same_numbers_and_seeds_differ() -> None:
    def rollout(seed: int) -> list:
        env = gym.make("FourBarClearanceContextual-v1", revolutions=REVS)
        obs, info = env.reset(seed=seed)
        _, r, _, _, step_info = env.step(ACTION)
        return [obs, info["conditions"], r, step_info["loss_events_per_rev"]]

    a, b = rollout(7), rollout(7)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_equal(x, y)
    env = gym.make("FourBarClearanceContextual-v1")
    conditions = env.reset(seed=7)[1]["conditions"]
    assert 80.0 <= conditions["omega"] <= 150.0 and 50e-6 <= conditions["clearance"] <= 300e-6
    assert env.reset(seed=8)[1]["conditions"] != conditions


def test_honest_observation_and_joint_argument() -> None:
    env = gym.make("FourBarClearance-v1")
    with pytest.raises(ValueError, match=r"omega .* not observed"):
        env.reset(options={"conditions": {"omega": 120.0}})
    with pytest.raises(ValueError, match="joint"):
        gym.make("FourBarClearance-v1", joint="C")
    assert gym.make("FourBarClearance-v1", joint="B").unwrapped.base_scenario.joint.name == "B"


def test_failed_simulation_gives_a_penalized_step() -> None:
    env = gym.make(
        "FourBarClearance-v1",
        revolutions=REVS,
        simulation_options={"options": IntegratorOptions(max_steps=20)},
    )
    env.reset(seed=0)
    obs, reward, terminated, _, info = env.step(ACTION)
    assert terminated and info["status"] == -1 and "budget" in info["failure"]
    m, a, b = _coupler_design(ACTION)
    j = m * (a * a + b * b) + m * (0.5 * 0.152) ** 2
    assert reward == reward_terms(j, None)["reward"]
    assert env.observation_space.contains(obs)


def test_multi_trial_envs_refuse_a_larger_design_space() -> None:
    space = CounterweightSpace((*CounterweightSpace.coupler().entries, ROCKER))
    with pytest.raises(ValueError, match="counterweights: SliderCrankClearanceRefineEnv"):
        gym.make("SliderCrankClearanceRefine-v1", mechanism="four-bar", counterweights=space)
