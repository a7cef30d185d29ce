"""The optional balance term of the environments' reward: off by default (the reward as before, bit for bit),
``-balance_weight * F_rms / F_rms,0`` exactly when on, with the ratio checked against an independent computation
from the nominal analysis and against Berkof-Lowen's complete shaking-force balance of the four-bar."""

from __future__ import annotations

from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import clearance_env  # noqa: F401  (registers the ids)
from baselines.methods import RewardFunction
from clearance_env.balancing import four_bar_full_force_balance
from clearance_env.design import CounterweightProblem
from clearance_env.envs.slider_crank import SliderCrankClearanceEnv
from clearance_env.mechanism.analysis import nominal_solution
from clearance_env.params import FourBar, preset
from clearance_env.rewards import RewardWeights

ACTIONS = [np.array([-1.0, 0.0, 0.0]), np.array([0.07, -0.588, -0.542]), np.array([0.33, 0.75, -0.8])]
OLD_TERMS = ("reward_inertia", "reward_loss", "reward_flight", "reward_margin")


def _rms_ratio(scenario) -> float:  # type: ignore[no-untyped-def]
    """Independent F_rms / F_rms,0: the nominal analysis at 720 angles, RMS written out."""
    theta = np.linspace(0.0, 2.0 * np.pi, 720, endpoint=False)

    def rms(cws) -> float:  # type: ignore[no-untyped-def]
        f = nominal_solution(scenario.mechanism, 77.0, theta, counterweights=cws).shaking_force
        return float(np.sqrt(np.mean(f[:, 0] ** 2 + f[:, 1] ** 2)))

    return rms(scenario.counterweights) / rms(())


@pytest.mark.parametrize("env_id", ["SliderCrankClearance-v1", "FourBarClearance-v1"])
def test_default_unchanged_and_weighted_term_exact(env_id: str) -> None:
    w = 0.75
    plain = gym.make(env_id, revolutions=2.0)
    weighted = gym.make(env_id, revolutions=2.0, balance_weight=w)
    base = plain.unwrapped.base_scenario
    for action in ACTIONS:
        plain.reset(seed=0)
        weighted.reset(seed=0)
        _, r0, _, _, i0 = plain.step(action.astype(np.float32))
        _, rw, _, _, iw = weighted.step(action.astype(np.float32))
        # default: the four terms of the reward as it was, summed in the same order, bit for bit
        assert r0 == float(sum(i0[k] for k in OLD_TERMS))
        assert i0["reward_balance"] == 0.0 and i0["shaking_force_ratio"] is None
        ratio = iw["shaking_force_ratio"]
        assert iw["reward_balance"] == -w * ratio
        assert rw == r0 + (-w * ratio)  # exactly: the balance term is added last
        assert all(iw[k] == i0[k] for k in OLD_TERMS)
        d = i0["design"]
        expected = _rms_ratio(base.with_design(d["m"], d["a"], d["b"]))
        assert ratio == pytest.approx(expected, rel=1e-9, abs=1e-12)
    # no counterweight: the bare mechanism, ratio 1
    assert RewardFunction(CounterweightProblem(), RewardWeights(balance_weight=1.0)).ratio(np.zeros(3)) == 1.0


def test_berkof_lowen_four_bar_is_fully_balanced() -> None:
    """Crank and rocker counterweights from (BL) on the bare four-bar: the shaking force vanishes, ratio ~ 0."""
    fb = FourBar()
    crank_cw, rocker_cw = four_bar_full_force_balance(fb)
    sc = replace(preset("paper"), mechanism=fb, extra_counterweights=(crank_cw, rocker_cw))
    env = SliderCrankClearanceEnv(sc, revolutions=2.0, balance_weight=2.0)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([-1.0, 0.0, 0.0], dtype=np.float32))  # m = 0 on the coupler
    assert info["design"]["m"] == 0.0
    assert info["shaking_force_ratio"] <= 1e-9
    assert abs(info["reward_balance"]) <= 2e-9
    unbalanced = SliderCrankClearanceEnv(
        replace(sc, extra_counterweights=()), revolutions=2.0, balance_weight=2.0
    )
    unbalanced.reset(seed=0)
    _, _, _, _, bare = unbalanced.step(np.array([-1.0, 0.0, 0.0], dtype=np.float32))
    assert bare["shaking_force_ratio"] == 1.0


def test_env_and_baselines_agree_with_the_balance_term() -> None:
    w = 0.5
    problem = CounterweightProblem(fidelity="rigid", objective="mass-and-inertia", revolutions=2.0)
    fn = RewardFunction(problem, RewardWeights(balance_weight=w))
    env = gym.make("SliderCrankClearance-v1", revolutions=2.0, balance_weight=w)
    env.reset(seed=0)
    _, r_env, _, _, info = env.step(ACTIONS[1].astype(np.float32))
    x = np.array([info["design"][k] for k in "mab"])
    assert r_env == fn(x)
    assert fn.terms(x)["shaking_force_ratio"] == info["shaking_force_ratio"]


def test_checker_is_clean_with_the_balance_term() -> None:
    env = gym.make("SliderCrankClearance-v1", revolutions=2.0, balance_weight=1.0)
    check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("value", [-0.1, float("nan"), float("inf"), True, "1"])
def test_bad_balance_weight(value: object) -> None:
    with pytest.raises(ValueError, match="balance_weight") as err:
        SliderCrankClearanceEnv(balance_weight=value)  # type: ignore[arg-type]
    assert "\n" not in str(err.value)


def test_batched_vector_env_charges_each_trial_its_own_ratio() -> None:
    """The batched entry point (one compiled call) and single environments give the same balance terms."""
    kw = dict(fidelity="chart", balance_weight=0.3)
    vec = gym.make_vec("SliderCrankClearance-v1", num_envs=3, vectorization_mode="vector_entry_point", **kw)
    vec.reset(seed=0)
    actions = np.stack(ACTIONS).astype(np.float32)
    _, rewards, _, _, infos = vec.step(actions)
    for i, action in enumerate(actions):
        single = gym.make("SliderCrankClearance-v1", **kw)
        single.reset(seed=0)
        _, r, _, _, info = single.step(action)
        assert rewards[i] == r
        assert infos["final_info"]["shaking_force_ratio"][i] == info["shaking_force_ratio"]
        assert infos["final_info"]["reward_balance"][i] == info["reward_balance"]
    assert len(set(infos["final_info"]["shaking_force_ratio"].tolist())) == 3  # three designs, three ratios
