"""The batched vector environments: the same numbers as Gymnasium's SyncVectorEnv, and SB3 through the adapter."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import clearance_env  # noqa: F401  (registers the ids)
from clearance_env.envs.vector import SliderCrankClearanceVectorEnv


def _pair(env_id: str, n: int, **kw):  # type: ignore[no-untyped-def]
    batched = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)
    sync = gym.make_vec(
        env_id,
        num_envs=n,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": AutoresetMode.SAME_STEP},
        **kw,
    )
    return batched, sync


@pytest.mark.parametrize("fidelity", ["chart", "rigid"])
@pytest.mark.parametrize("env_id", ["SliderCrankClearance-v1", "SliderCrankClearanceContextual-v1"])
def test_batched_equals_sync(env_id: str, fidelity: str) -> None:
    batched, sync = _pair(env_id, 4, fidelity=fidelity, revolutions=2.0)
    assert isinstance(batched.unwrapped, SliderCrankClearanceVectorEnv)
    assert batched.observation_space == sync.observation_space and batched.action_space == sync.action_space
    ob, _ = batched.reset(seed=11)
    os_, _ = sync.reset(seed=11)
    np.testing.assert_array_equal(ob, os_)
    rng = np.random.default_rng(2)
    for _ in range(2):
        actions = rng.uniform(-1.0, 1.0, (4, 3)).astype(np.float32)
        rb, rs = batched.step(actions), sync.step(actions)
        for a, b in zip(rb[:4], rs[:4], strict=True):
            np.testing.assert_array_equal(a, b)
        fb, fs = rb[4]["final_info"], rs[4]["final_info"]
        for key in ("reward_margin", "loss_events_per_rev", "contact_margin", "h1"):
            np.testing.assert_array_equal(fb[key], fs[key])
        np.testing.assert_array_equal(np.stack(rb[4]["final_obs"]), np.stack(rs[4]["final_obs"]))
        assert rb[2].all() and not rb[3].any()


def test_make_vec_prefers_the_batched_entry_point_and_refuses_bad_input() -> None:
    venv = gym.make_vec("SliderCrankClearance-v1", num_envs=3, fidelity="chart")
    assert isinstance(venv.unwrapped, SliderCrankClearanceVectorEnv)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros((2, 3), dtype=np.float32))
    with pytest.raises(ValueError, match="num_envs"):
        SliderCrankClearanceVectorEnv(0)
    with pytest.raises(ValueError, match="fidelity"):
        gym.make_vec("SliderCrankClearance-v1", num_envs=2, fidelity="quantum")


def test_a_failing_design_does_not_spoil_the_batch() -> None:
    from clearance_env.rigid import IntegratorOptions

    venv = gym.make_vec(
        "SliderCrankClearance-v1", num_envs=2, simulation_options={"options": IntegratorOptions(max_steps=20)}
    )
    venv.reset(seed=0)
    _, rewards, term, _, infos = venv.step(np.zeros((2, 3), dtype=np.float32))
    assert term.all() and np.all(np.isfinite(rewards))
    assert list(infos["final_info"]["status"]) == [-1, -1] and "budget" in infos["final_info"]["failure"][0]


def test_sb3_adapter_matches_dummy_vec_env_and_trains() -> None:
    pytest.importorskip("stable_baselines3")
    import torch
    from stable_baselines3 import SAC
    from stable_baselines3.common.vec_env import DummyVecEnv

    from clearance_env.envs.sb3 import VectorEnvAdapter

    torch.set_num_threads(1)
    kw = dict(fidelity="chart")
    adapter = VectorEnvAdapter(gym.make_vec("SliderCrankClearanceContextual-v1", num_envs=4, **kw))
    dummy = DummyVecEnv([lambda: gym.make("SliderCrankClearanceContextual-v1", **kw) for _ in range(4)])
    adapter.seed(5)
    dummy.seed(5)
    np.testing.assert_array_equal(adapter.reset(), dummy.reset())
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, (4, 3)).astype(np.float32)
    (oa, ra, da, ia), (od, rd, dd, idd) = adapter.step(actions), dummy.step(actions)
    np.testing.assert_array_equal(oa, od)
    np.testing.assert_array_equal(ra, rd)
    np.testing.assert_array_equal(da, dd)
    for a, d in zip(ia, idd, strict=True):
        np.testing.assert_array_equal(a["terminal_observation"], d["terminal_observation"])
        assert a["reward_margin"] == d["reward_margin"] and a["design"] == d["design"]
    model = SAC("MlpPolicy", adapter, learning_starts=16, batch_size=16, seed=0, device="cpu", verbose=0)
    model.learn(64)
    assert model.num_timesteps == 64
    with pytest.raises(ValueError, match="SAME_STEP"):
        VectorEnvAdapter(gym.make_vec("SliderCrankClearance-v1", num_envs=2, vectorization_mode="sync", **kw))
