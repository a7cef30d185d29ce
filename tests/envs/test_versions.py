"""Versioning, docstrings and honest observations of the environments; the benchmark tiers (a), (c), (d)."""

from __future__ import annotations

import inspect
import pydoc
import warnings

import gymnasium as gym
import numpy as np
import pytest

import clearance_env
from clearance_env import envs
from clearance_env.envs import conditions as cond_mod
from clearance_env.envs import sequential, slider_crank
from clearance_env.envs.conditions import CONDITIONS, FULL_ENVELOPE, OutsideEnvelopeWarning

ORIGINAL = np.array([-1.0, 0.0, 0.0], dtype=np.float32)
V1_IDS = [i for i in envs.IDS if i.endswith("-v1")]
V0_IDS = [i for i in envs.IDS if i.endswith("-v0")]
REF = {"omega": 100.0, "clearance": 5e-5, "stiffness": 1e8, "length_scale": 1.0, "mass_scale": 1.0}


def _env_classes() -> list[type]:
    out = []
    for module in (slider_crank, sequential):
        for _, obj in inspect.getmembers(module, inspect.isclass):
            if (
                issubclass(obj, gym.Env)
                and obj.__module__ == module.__name__
                and not obj.__name__.startswith("_")
            ):
                out.append(obj)
    return out


def _make(env_id: str, **kw):  # type: ignore[no-untyped-def]
    if "MultiFidelity" not in env_id:
        kw.setdefault("fidelity", "chart")
    return gym.make(env_id, **kw)


# -- versioning ------------------------------------------------------------------------------------------------


def test_every_env_class_has_its_own_docstring_with_a_version_history() -> None:
    classes = _env_classes()
    assert len(classes) == 9  # 3 v1 design envs, tier (a), tiers (c) and (d), 3 deprecated v0 classes
    for cls in classes:
        doc = cls.__dict__.get("__doc__")
        assert isinstance(doc, str) and len(doc) > 200, cls.__name__  # its own, not inherited or None
        assert "## Version History" in doc, cls.__name__
        assert "v1" in doc, cls.__name__
        first = doc.strip().splitlines()[0]
        assert first in pydoc.render_doc(cls, renderer=pydoc.plaintext), cls.__name__


def test_registered_entry_points_are_the_documented_classes() -> None:
    assert len(V1_IDS) == 8 and len(V0_IDS) == 3  # 6 slider-crank ids and the two four-bar ids
    for env_id in envs.IDS:
        cls = gym.spec(env_id).entry_point.split(":")[1]
        assert env_id.split("-")[0] in getattr(slider_crank, cls, getattr(sequential, cls, None)).__doc__ or (
            env_id.endswith("-v0")
        )


@pytest.mark.parametrize("env_id", V0_IDS)
def test_v0_stays_registered_and_warns_as_gymnasium_does(env_id: str) -> None:
    with pytest.warns(DeprecationWarning, match=f"{env_id} is out of date.*v1"):
        env = gym.make(env_id, fidelity="chart")
    assert env.unwrapped.refuse_unobserved is False
    if env_id != "SliderCrankClearanceRefine-v0":
        with pytest.warns(DeprecationWarning, match="out of date"):
            gym.make_vec(env_id, num_envs=2, fidelity="chart")


@pytest.mark.parametrize("env_id", V1_IDS)
def test_v1_makes_without_a_warning(env_id: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = _make(env_id)
        env.reset(seed=0)
    assert env.unwrapped.refuse_unobserved is True


def test_v0_and_v1_give_the_same_numbers_at_observed_conditions() -> None:
    with pytest.warns(DeprecationWarning):
        old = gym.make("SliderCrankClearanceContextual-v0", revolutions=2.0)
    new = gym.make("SliderCrankClearanceContextual-v1", revolutions=2.0)
    for seed in (0, 1):
        o0, i0 = old.reset(seed=seed)
        o1, i1 = new.reset(seed=seed)
        np.testing.assert_array_equal(o0, o1)
        assert i0["conditions"] == i1["conditions"]
        assert old.step(ORIGINAL)[1] == new.step(ORIGINAL)[1]


@pytest.mark.parametrize(
    "env_id", ["SliderCrankClearanceSequential-v1", "SliderCrankClearanceMultiFidelity-v1"]
)
def test_checkers_pass_on_the_sequential_tiers(env_id: str) -> None:
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = _make(env_id, revolutions=2.0, budget=3)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)
    assert [str(w.message) for w in caught] == []


# -- honest observations ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("vector", [False, True])
@pytest.mark.parametrize(("name", "value"), [("stiffness", 1e10), ("length_scale", 1.5), ("mass_scale", 0.7)])
def test_v1_refuses_to_override_a_condition_it_does_not_observe(
    vector: bool, name: str, value: float
) -> None:
    kw = {"fidelity": "chart"}
    if vector:
        env = gym.make_vec("SliderCrankClearanceContextual-v1", num_envs=2, **kw)
    else:
        env = gym.make("SliderCrankClearanceContextual-v1", **kw)
    with pytest.raises(ValueError, match=f"condition {name} = .* is not observed .* fixed at"):
        env.reset(seed=0, options={"conditions": {name: value}})
    # the same value as the fixed one is not an override
    env.reset(seed=0, options={"conditions": {name: REF[name]}})


def test_v0_simulated_unobserved_conditions_behind_the_same_observation() -> None:
    """The defect v1 removes, measured: one observation, three rewards (v0); v1 refuses two of them."""
    with pytest.warns(DeprecationWarning):
        old = gym.make("SliderCrankClearanceContextual-v0", revolutions=2.0)
    obs, rewards = [], []
    for extra in ({}, {"stiffness": 1e10}, {"mass_scale": 1.5}):
        o, _ = old.reset(seed=0, options={"conditions": {"omega": 100.0, "clearance": 5e-5, **extra}})
        obs.append(o)
        rewards.append(old.step(ORIGINAL)[1])
    np.testing.assert_array_equal(obs[0], obs[1])
    np.testing.assert_array_equal(obs[0], obs[2])
    assert len({round(r, 6) for r in rewards}) == 3  # different physics behind one observation


def test_every_physical_condition_is_observed_in_tier_a() -> None:
    env = gym.make("SliderCrankClearanceContextualAll-v1", fidelity="chart")
    base, _ = env.reset(seed=0, options={"conditions": dict(REF)})
    for i, name in enumerate(CONDITIONS):
        hi = FULL_ENVELOPE[name][1]
        obs, info = env.reset(seed=0, options={"conditions": {**REF, name: hi}})
        changed = np.flatnonzero(obs != base)
        assert changed.tolist() == [i] and obs[i] == pytest.approx(1.0)
        assert info["out_of_envelope"] is False


@pytest.mark.parametrize("vector", [False, True])
def test_out_of_envelope_is_flagged_warned_and_clipping_reported(vector: bool) -> None:
    kw = {"fidelity": "chart"}
    env = (
        gym.make_vec("SliderCrankClearanceContextual-v1", num_envs=2, **kw)
        if vector
        else gym.make("SliderCrankClearanceContextual-v1", **kw)
    )

    def flags(info):  # type: ignore[no-untyped-def]
        return bool(np.all(info["out_of_envelope"])), bool(np.all(info["observation_clipped"]))

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # inside: no warning
        _, info = env.reset(seed=0, options={"conditions": {"omega": 119.0, "clearance": 26e-6}})
    assert flags(info) == (False, False)
    # 130 rad/s: outside [80, 120] but observable (normalized 1.5 <= 3)
    with pytest.warns(OutsideEnvelopeWarning, match=r"omega = 130 outside \[80, 120\]") as rec:
        _, info = env.reset(seed=0, options={"conditions": {"omega": 130.0}})
    assert flags(info) == (True, False) and "clipped" not in str(rec[0].message)
    step_info = env.step(np.zeros((2, 3)) if vector else np.zeros(3))[4]
    final = step_info["final_info"] if vector else step_info
    assert flags(final) == (True, False)
    # 170 rad/s: normalized 3.5, clipped at 3
    with pytest.warns(OutsideEnvelopeWarning, match=r"clipped at \+-3"):
        obs, info = env.reset(seed=0, options={"conditions": {"omega": 170.0}})
    assert flags(info) == (True, True) and np.all(np.asarray(obs)[..., 0] == 3.0)


def test_condition_space_flags_by_hand() -> None:
    space = cond_mod.ConditionSpace.around(clearance_env.params.preset("paper"), {"omega": (80.0, 120.0)})
    assert space.outside(REF) == () and not space.clipped(REF)
    assert space.outside({**REF, "omega": 79.0}) == ("omega",) and not space.clipped({**REF, "omega": 79.0})
    # 2 (v - 80) / 40 - 1 = -3 at v = 40: the edge is not clipped, just below it is
    assert not space.clipped({**REF, "omega": 40.0}) and space.clipped({**REF, "omega": 39.9})


# -- tiers (c) and (d) -----------------------------------------------------------------------------------------


def test_sequential_tier_hides_the_conditions_and_scores_the_final_design() -> None:
    env = gym.make("SliderCrankClearanceSequential-v1", revolutions=2.0, budget=3)
    obs_a, info_a = env.reset(seed=1)
    obs_b, info_b = env.reset(seed=2)
    assert info_a["conditions"] != info_b["conditions"]  # the seed matters ...
    np.testing.assert_array_equal(obs_a, obs_b)  # ... but the agent does not see the conditions
    assert obs_a[0] == -1.0 and np.all(obs_a[1:] == 0.0)
    env.reset(seed=1)
    rewards, trial_rewards = [], []
    for t in range(3):
        obs, r, term, trunc, info = env.step(ORIGINAL)
        rewards.append(r)
        trial_rewards.append(info["trial_reward"])
        assert obs[0] == pytest.approx(2.0 * (t + 1) / 3 - 1.0) and term is (t == 2) and trunc is False
        assert np.any(obs[1 + 7 * t : 1 + 7 * (t + 1)] != 0.0) and np.all(obs[1 + 7 * (t + 1) :] == 0.0)
    assert rewards[:2] == [0.0, 0.0] and rewards[2] == trial_rewards[2]
    # the final reward is that of the one-trial env at the same (hidden) conditions
    one = gym.make("SliderCrankClearanceContextual-v1", revolutions=2.0)
    one.reset(seed=0, options={"conditions": info_a["conditions"]})
    assert one.step(ORIGINAL)[1] == rewards[2]
    with pytest.raises(RuntimeError, match="reset"):
        env.step(ORIGINAL)
    with pytest.raises(ValueError, match="budget = 0"):
        gym.make("SliderCrankClearanceSequential-v1", budget=0)


def test_multi_fidelity_tier_charges_each_fidelity_and_scores_with_rigid_links() -> None:
    env = gym.make("SliderCrankClearanceMultiFidelity-v1", revolutions=2.0, budget=5, cost_budget=0.0125)
    _, info0 = env.reset(seed=3)
    chart, flexible = (np.array([-1.0, 0.0, 0.0, s], dtype=np.float32) for s in (-1.0, 1.0))
    obs, r, term, _, info = env.step(chart)
    assert (info["fidelity"], info["cost_s"], r, term) == ("chart", 0.001, 0.0, False)
    assert obs[1] == pytest.approx(2.0 * (0.0125 - 0.001) / 0.0125 - 1.0)
    _, r, term, _, info = env.step(flexible)  # 0.2 s cannot be paid from 0.0115 s left: rigid instead
    assert (info["fidelity"], info["cost_s"], r, term) == ("rigid", 0.01, 0.0, False)
    assert info["cost_spent_s"] == pytest.approx(0.011)
    _, r, term, _, info = env.step(chart)  # 0.0005 s left after it: no further trial can be paid
    assert term is True and info["cost_spent_s"] == pytest.approx(0.012) and info["fidelity"] == "chart"
    # the final design (a chart trial) is scored by the rigid-link simulator
    one = gym.make("SliderCrankClearanceContextual-v1", revolutions=2.0)
    one.reset(seed=0, options={"conditions": info0["conditions"]})
    assert r == info["final_reward"] == one.step(ORIGINAL)[1] != info["trial_reward"]
