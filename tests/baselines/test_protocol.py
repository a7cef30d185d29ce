"""The protocol's runner pieces: the warm-started lockstep CMA-ES, and the report's arithmetic on stage files
written by hand."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("cma")


@pytest.mark.slow  # 23 rigid simulations: about a minute on the loaded 2-core machine
def test_warm_started_cma_es_starts_at_the_given_design_and_never_gets_worse() -> None:
    from baselines.protocol import batched_cma_es, condition_sets, score_designs

    conds = condition_sets("contextual")["test"][:2]
    x0 = np.array([[-1.0, 0.0, 0.0], [0.2, 0.1, -0.3]])
    out = batched_cma_es(conds, 8, seed=0, x0=x0, sigma0=0.15)
    calls = [c for c, _ in out["history"]]
    assert calls == [1, 8]
    start = score_designs(x0, conds)["reward"]
    assert out["history"][0][1] == start.tolist()  # the curve starts at the warm start's own score
    best = np.array(out["history"][-1][1])
    assert np.all(best >= start) and best.tolist() == out["reward"]
    # the reported best design scores its reported reward (a deterministic simulator)
    assert score_designs(np.array(out["units"]), conds)["reward"].tolist() == out["reward"]


def _write(root: Path, stage: str, data: dict) -> None:
    path = root / "contextual" / f"{stage}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data))


def test_report_arithmetic_on_hand_written_stages(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import baselines.protocol as protocol
    import baselines.protocol_report as report

    monkeypatch.setattr(protocol, "RESULTS", tmp_path)
    monkeypatch.setattr(report, "RESULTS", tmp_path)
    four = {"units": [[0, 0, 0]] * 4, "reward": [-1.0] * 4, "lost": [False] * 4}
    two = {"units": [[0, 0, 0]] * 2, "reward": [-1.0] * 2, "lost": [False] * 2}
    _write(
        tmp_path,
        "optima",
        {
            "budget": 14,
            "popsize": 7,
            "test": {**four, "history": [[7, [-3.5] * 4], [14, [-1.0] * 4]]},
            "outside": {**two, "history": []},
            "train": two,
            "original": {
                "test": {"reward": [-6.0] * 4, "lost": [True] * 4},
                "outside": {"reward": [-6.0] * 2, "lost": [True] * 2},
            },
        },
    )
    rule = {
        "seed": 0,
        "test": {"reward": [-3.5, -3.5, -2.25, -2.25], "lost": [True, False, False, False]},
        "outside": {"reward": [-6.0, -1.0], "lost": [True, False]},
    }
    _write(
        tmp_path,
        "amortizers",
        {"subset": 2, "optimum_budget": 14, "linear": [rule], "gp": [rule], "warm": [], "warm_budget": 8},
    )
    summary = report.summarize("contextual", reps=50)
    rows = {r["method"]: r for r in summary["rows"]}
    lin = rows["linear regression on optima"]
    # normalized (r + 6) / 5: 0.5, 0.5, 0.75, 0.75 -> IQM of 4 values cuts one at each end: (0.5 + 0.75) / 2
    assert lin["test_normalized"][0] == pytest.approx(0.625)
    assert lin["test_loss_rate"][0] == 0.25 and lin["outside_normalized"][0] == pytest.approx(0.5)
    # per-condition CMA-ES reaches 0.625 only at 14 calls; training cost 2 x 14 -> break-even at 28 / 14 = 2
    assert (
        lin["train_calls"] == 28 and lin["matching_cma_calls"] == 14 and lin["break_even_conditions"] == 2.0
    )
    assert rows["original mechanism (no counterweight)"]["test_normalized"] == (0.0, 0.0, 0.0)
    assert rows["per-condition optimum (CMA-ES, 14 calls)"]["test_normalized"] == (1.0, 1.0, 1.0)
    text = report.write_report("contextual", reps=50, figure=False)
    assert (
        "| linear regression on optima | 1 | 28 | 0 | 0.625" in text
        and "Stages not run: fixed, agents" in text
    )


def test_report_states_the_agent_seeds_actually_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """An agents stage cut short (3 SAC seeds, 2 TD3 seeds) is reported with those counts, not the default 10."""
    import baselines.protocol as protocol
    import baselines.protocol_report as report

    monkeypatch.setattr(protocol, "RESULTS", tmp_path)
    monkeypatch.setattr(report, "RESULTS", tmp_path)
    two = {"units": [[0, 0, 0]] * 2, "reward": [-1.0] * 2, "lost": [False] * 2}
    _write(
        tmp_path,
        "optima",
        {
            "budget": 14,
            "popsize": 7,
            "test": {**two, "history": [[7, [-3.5] * 2], [14, [-1.0] * 2]]},
            "outside": {**two, "history": []},
            "train": two,
            "original": {s: {"reward": [-6.0] * 2, "lost": [True] * 2} for s in ("test", "outside")},
        },
    )
    scored = {s: {"reward": [-3.5, -1.0], "lost": [True, False]} for s in ("test", "outside")}
    run = {"validation_curve": [[4, -2.0]], "selected_step": 4, "final": scored, "selected": scored}
    agents = {
        "steps": 8,
        "checkpoints": 2,
        "SAC": [{**run, "seed": s, "train_calls": 40} for s in range(3)],
        "TD3": [{**run, "seed": s, "train_calls": 40} for s in (0, 2)],
    }
    _write(tmp_path, "agents", agents)
    text = report.write_report("contextual", reps=50, figure=False)
    assert "Agents: SAC 3 seeds (0-2), TD3 2 seeds (0, 2); 8 training steps per run" in text
    assert (
        "| SAC (selected checkpoint) | 3 | 40 | 0 |" in text
        and "| TD3 (final checkpoint) | 2 | 40 | 0 |" in text
    )
    assert "every 4 steps" in text and "`results/protocol/contextual/policies/`" in text


def test_sequential_tier_scores_a_final_design_as_the_contextual_protocol_does() -> None:
    """Tier (c) hides the contextual envelope's conditions and scores the last of its 8 trials by the one-step
    reward, so on the protocol's contextual test conditions a design repeated for 8 trials earns exactly the
    protocol's score of that design: fixed designs and per-condition optima of tier (c) are the contextual ones."""
    gym = pytest.importorskip("gymnasium")

    import clearance_env  # noqa: F401  (registers the ids)
    from baselines.protocol import condition_sets, score_designs

    conditions = condition_sets("contextual")["test"][:2]
    units = np.array([[0.3, -0.2, 0.1], [-0.5, 0.4, 0.0]], dtype=np.float32)
    expected = score_designs(units, conditions)["reward"]
    env = gym.make("SliderCrankClearanceSequential-v1")
    for u, c, want in zip(units, conditions, expected, strict=True):
        env.reset(seed=0, options={"conditions": c})
        rewards, done = [], False
        while not done:
            _, r, done, _, _ = env.step(u)
            rewards.append(r)
        assert len(rewards) == 8 and rewards[:-1] == [0.0] * 7
        # the same float32 design at the same conditions: the same simulation, up to round-off
        assert rewards[-1] == pytest.approx(want, rel=1e-6, abs=1e-9)
    env.close()


def test_resumed_agents_stage_trains_only_the_seeds_not_on_record(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``resume`` keeps every run on record (also of an agent not asked for), trains each missing seed once, in
    seed order, and refuses a record made at other settings instead of mixing runs of two step counts."""
    pytest.importorskip("torch")
    import baselines.protocol as protocol

    monkeypatch.setattr(protocol, "RESULTS", tmp_path)
    trained: list[tuple[str, int]] = []

    def fake_run(tier: str, algo: str, seed: int, steps: int, checkpoints: int) -> dict:
        trained.append((algo, seed))
        return {"seed": seed, "new": True, "wall_time_s": 1.0}

    monkeypatch.setattr(protocol, "_train_run", fake_run)
    record = {
        "steps": 500,
        "checkpoints": 2,
        "SAC": [{"seed": s, "new": False} for s in (0, 1, 3)],
        "TD3": [{"seed": s, "new": False} for s in (0, 1)],
        "wall_time_s": 100.0,
    }
    protocol._save("sequential", "agents", record)
    data = protocol.stage_agents("sequential", ("TD3",), seeds=4, steps=500, resume=True)
    assert trained == [("TD3", 2), ("TD3", 3)]
    assert data["SAC"] == record["SAC"]  # the agent not asked for is kept as it was
    assert [(r["seed"], r["new"]) for r in data["TD3"]] == [(0, False), (1, False), (2, True), (3, True)]
    assert data["wall_time_s"] >= 100.0  # the invocations' times summed
    assert protocol._load("sequential", "agents")["TD3"] == data["TD3"]  # saved after every run
    trained.clear()
    protocol._save("sequential", "agents", data)
    both = protocol.stage_agents("sequential", ("SAC", "TD3"), seeds=5, steps=500, resume=True)
    assert trained == [("SAC", 2), ("SAC", 4), ("TD3", 4)]  # seeds outermost, each missing seed once
    assert [r["seed"] for r in both["SAC"]] == [0, 1, 2, 3, 4]
    with pytest.raises(ValueError, match="steps = 1000 differs from the record's 500"):
        protocol.stage_agents("sequential", ("SAC",), seeds=6, steps=1000, resume=True)
    fresh = protocol.stage_agents("sequential", ("SAC",), seeds=1, steps=1000)  # no resume: a new record
    assert fresh["steps"] == 1000 and "TD3" not in fresh and [r["seed"] for r in fresh["SAC"]] == [0]


@pytest.mark.slow  # three 16-step trainings with validation and test scoring: 18 s on the shared 2-core machine
def test_a_seed_trained_after_other_runs_reproduces_the_same_seed_trained_alone(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A run depends only on its seed and settings, not on what the process ran before (SB3 reseeds torch,
    NumPy and the environments per agent), so seeds added by ``resume`` are the runs one invocation makes."""
    pytest.importorskip("stable_baselines3")
    import baselines.protocol as protocol

    monkeypatch.setattr(protocol, "RESULTS", tmp_path)
    protocol._train_run("contextual", "TD3", 0, 16, 2)  # another agent and seed first, in this process
    after = protocol._train_run("contextual", "SAC", 1, 16, 2)
    alone = protocol._train_run("contextual", "SAC", 1, 16, 2)
    assert len(after["validation_curve"]) == 2
    for key in ("validation_curve", "selected_step", "final", "selected", "train_calls"):
        assert after[key] == alone[key], key
