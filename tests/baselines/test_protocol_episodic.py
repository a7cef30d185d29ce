"""The protocol's episodic scoring (sequential tiers): roll-outs at hidden conditions scored on the final design by
the one-step scorer, and the condition sets of the new tiers."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("cma")

A = np.array([0.3, -0.2, 0.1])
B = np.array([-0.5, 0.4, 0.0])


def _two_conditions() -> list[dict[str, float]]:
    from baselines.protocol import condition_sets

    return condition_sets("sequential")["test"][:2]


def test_a_policy_proposing_one_design_scores_exactly_that_design_on_the_sequential_tiers() -> None:
    from baselines.protocol import _propose, rollout_episodes, score_designs

    conds = _two_conditions()
    units = np.stack([A, B])
    want = score_designs(units, conds)["reward"]
    for tier, trials, cost in (("sequential", 8, 0.08), ("multi-fidelity", 16, 0.016)):
        out = rollout_episodes(tier, conds, _propose(units, tier))
        assert out["reward"] == want.tolist()  # the same design, the same scorer: bit for bit
        assert out["env_reward"] == want.tolist()  # the environment's own final reward agrees
        assert out["trials"] == [trials] * 2  # 8 rigid trials; 16 chart trials (the trial cap) at 0.001 s
        np.testing.assert_allclose(out["cost_s"], cost, rtol=1e-12)
        np.testing.assert_allclose(out["units"], units, atol=1e-12)


def test_the_final_design_is_scored_not_an_earlier_one() -> None:
    from baselines.protocol import rollout_episodes, score_designs

    conds = _two_conditions()[:1]
    steps: list[int] = []

    def act(i: int, obs: np.ndarray, info: dict) -> np.ndarray:
        steps.append(int(np.rint((obs[0] + 1.0) * 8 / 2)))  # the observed step index 2 t / budget - 1
        return B if len(steps) == 8 else A  # A for seven trials, B for the last

    out = rollout_episodes("sequential", conds, act)
    assert steps == list(range(8))
    score_a, score_b = score_designs(np.stack([A, B]), conds * 2)["reward"]
    assert score_a != score_b
    assert out["reward"] == [score_b]


def test_the_hidden_conditions_are_not_in_the_observation() -> None:
    from baselines.protocol import rollout_episodes

    seen: dict[int, list[np.ndarray]] = {0: [], 1: []}

    def act(i: int, obs: np.ndarray, info: dict) -> np.ndarray:
        seen[i].append(obs.copy())
        return A

    conds = _two_conditions()
    assert conds[0]["omega"] != conds[1]["omega"] and conds[0]["clearance"] != conds[1]["clearance"]
    rollout_episodes("sequential", conds, act)
    # before any trial the two episodes look the same: the step index -1 and an empty history
    assert np.array_equal(seen[0][0], seen[1][0])
    assert seen[0][0][0] == -1.0 and not seen[0][0][1:].any()
    # what the agent sees later is its trials' outcomes (the conditions change them), not the conditions
    assert seen[0][0].shape == (1 + 7 * 8,)


def test_in_episode_cma_es_ends_on_the_best_trial_it_made() -> None:
    from baselines.protocol import POPSIZE, EpisodeCMAES, batched_cma_es, rollout_episodes

    conds = _two_conditions()[:1]
    es = EpisodeCMAES(8, seed=0)
    rewards: list[float] = []

    def act(i: int, obs: np.ndarray, info: dict) -> np.ndarray:
        if "trial_reward" in info:
            rewards.append(float(info["trial_reward"]))
        return es(i, obs, info)

    out = rollout_episodes("sequential", conds, act, begin=es.begin)
    assert len(rewards) == 7 and es.search == POPSIZE  # one generation of 7, then the best re-proposed
    assert out["reward"] == [max(rewards)]  # a deterministic simulator: the best trial again
    # the same first generation as the lockstep per-condition CMA-ES of the optima stage (same seeds)
    assert batched_cma_es(conds, POPSIZE, seed=0)["reward"] == [max(rewards)]


def test_new_tiers_condition_sets_come_from_the_published_seeds() -> None:
    from baselines.protocol import SIZES, condition_sets, problem_of, space_of
    from clearance_env.envs.conditions import FOUR_BAR_ENVELOPE
    from clearance_env.params import FourBar

    contextual = condition_sets("contextual")
    for tier in ("sequential", "multi-fidelity"):  # the same envelope, mechanism and seeds
        assert condition_sets(tier) == contextual
    sets = condition_sets("four-bar")
    assert sets == condition_sets("four-bar")
    assert {k: len(v) for k, v in sets.items()} == SIZES
    space = space_of("four-bar")
    assert space.varying == ("omega", "clearance")
    for name in ("test", "validation", "train"):
        for c in sets[name]:
            assert space.outside(c) == ()
            assert FOUR_BAR_ENVELOPE["omega"][0] <= c["omega"] <= FOUR_BAR_ENVELOPE["omega"][1]
            assert FOUR_BAR_ENVELOPE["clearance"][0] <= c["clearance"] <= FOUR_BAR_ENVELOPE["clearance"][1]
    assert all(space.outside(c) for c in sets["outside"])
    # its own draws (another envelope), scored on the four-bar
    assert sets["test"][0] != contextual["test"][0]
    assert isinstance(problem_of("four-bar").scenario.mechanism, FourBar)
