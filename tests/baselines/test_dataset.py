"""The logged-trials dataset (baselines.dataset): determinism, the NPZ and Minari round trips, the recorded numbers
against independent re-runs and identities of the reward, the schema against the docs, the published dataset."""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

from baselines.dataset import (
    BEHAVIOURS,
    DATASET_VERSION,
    SCHEMA,
    TrialDataset,
    _step_row,
    collect,
    load_dataset,
    minari_dataset_id,
    save_minari,
    save_npz,
    schema_markdown,
    surrogate_check,
)

ROOT = Path(__file__).resolve().parents[2]
ENV = "SliderCrankClearanceContextual-v1"
PUBLISHED = ROOT / "results" / "dataset"


@pytest.fixture(scope="module")
def small() -> TrialDataset:
    """6 trials, half uniform and half around the reference design (no policy: no torch)."""
    return collect(ENV, 6, seed=3, mix="uniform=0.5,reference=0.5")


def _assert_same(a: TrialDataset, b: TrialDataset) -> None:
    for f in SCHEMA:
        x, y = a[f.name], b[f.name]
        assert x.dtype == y.dtype and x.shape == y.shape, f.name
        assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), f.name


def test_same_seed_gives_identical_arrays_and_a_longer_run_extends_a_shorter(small: TrialDataset) -> None:
    again = collect(ENV, 6, seed=3, mix="uniform=0.5,reference=0.5")
    _assert_same(small, again)
    assert small.metadata == again.metadata
    prefix = collect(ENV, 4, seed=3, mix="uniform=0.5,reference=0.5")
    _assert_same(prefix, TrialDataset({k: v[:4] for k, v in small.arrays.items()}, prefix.metadata))
    other = collect(ENV, 4, seed=4, mix="uniform=0.5,reference=0.5")
    assert not np.array_equal(other["actions"], prefix["actions"])
    assert not np.array_equal(other["episode_seeds"], prefix["episode_seeds"])
    assert set(small["behaviour"].tolist()) <= {0, 1}


def test_npz_round_trip_preserves_every_field(small: TrialDataset, tmp_path: Path) -> None:
    back = load_dataset(save_npz(small, tmp_path / "trials.npz"))
    _assert_same(small, back)
    assert back.metadata == small.metadata and back.version == DATASET_VERSION
    assert back.units["clearance"] == "m" and back.contact_margin is back["contact_margin"]
    with np.load(tmp_path / "trials.npz", allow_pickle=False) as z:  # plain arrays, no pickles
        assert sorted(z.files) == sorted([f.name for f in SCHEMA] + ["metadata"])


def test_recorded_trials_match_an_independent_rerun_of_the_environment(small: TrialDataset) -> None:
    """A fresh environment, reset with the logged seed and stepped with the logged action, gives the logged
    observation, reward and simulator outputs."""
    import gymnasium as gym

    env = gym.make(ENV)
    for i in (0, 3, 5):
        obs, info = env.reset(seed=int(small["episode_seeds"][i]))
        np.testing.assert_array_equal(obs, small["observations"][i])
        assert info["conditions"]["omega"] == small["omega"][i]
        _, reward, terminated, _, info = env.step(small["actions"][i])
        np.testing.assert_allclose(reward, small["rewards"][i], rtol=1e-12, atol=0.0)
        assert terminated == small["terminations"][i]
        for name in ("contact_margin", "loss_events_per_rev", "min_contact_force", "h1"):
            np.testing.assert_allclose(info[name], small[name][i], rtol=1e-12, atol=0.0, err_msg=name)
    env.close()


def test_recorded_fields_obey_the_reward_and_the_design_mapping(small: TrialDataset) -> None:
    """Identities between fields written from different sources: a shuffled or mislabelled column fails them."""
    from clearance_env.design import DesignBounds
    from clearance_env.envs.conditions import CONTEXTUAL_ENVELOPE, ConditionSpace
    from clearance_env.params import preset

    d = small
    terms = (
        d["reward_inertia"] + d["reward_loss"] + d["reward_flight"] + d["reward_margin"] + d["reward_balance"]
    )
    np.testing.assert_allclose(d["rewards"], terms, rtol=1e-12, atol=1e-12)
    # default weights (docs/environments.md#reward): w_J = 1, J_ref = 1e-3, w_L = 1, w_F = 10, w_M = 10, M* = 0.1
    np.testing.assert_allclose(d["reward_inertia"], -d["objective"] / 1e-3, rtol=1e-12)
    np.testing.assert_allclose(d["reward_loss"], -d["loss_events_per_rev"], rtol=1e-12)
    np.testing.assert_allclose(d["reward_flight"], -10.0 * d["free_flight_fraction"], rtol=1e-12)
    np.testing.assert_allclose(
        d["reward_margin"], -10.0 * np.maximum(0.0, 0.1 - d["contact_margin"]), atol=1e-12
    )
    np.testing.assert_allclose(d["Y0"], d["design_m"] * (d["design_a"] ** 2 + d["design_b"] ** 2), rtol=1e-12)
    design = np.stack([DesignBounds().from_unit(a.astype(float)) for a in d["actions"]])
    np.testing.assert_allclose(
        design, np.stack([d["design_m"], d["design_a"], d["design_b"]], axis=1), rtol=1e-12
    )
    space = ConditionSpace.around(preset("paper"), CONTEXTUAL_ENVELOPE)
    names = ("omega", "clearance", "stiffness", "length_scale", "mass_scale")
    obs = np.stack([space.normalize({k: d[k][i] for k in names}) for i in range(len(d))]).astype(np.float32)
    np.testing.assert_array_equal(obs, d["observations"])
    np.testing.assert_array_equal(d["next_observations"], d["observations"])  # one trial: the context stays
    assert np.all(d["terminations"]) and not np.any(d["truncations"])
    assert np.all(d["contact_lost"] == (d["loss_events_per_rev"] > 0))


def test_reference_and_policy_behaviours_without_noise_give_their_designs() -> None:
    ref = collect(ENV, 3, seed=0, mix="reference=1", noise=0.0)
    unit = np.asarray(ref.metadata["behaviour"]["reference_unit"])
    np.testing.assert_array_equal(ref["actions"], np.tile(unit.astype(np.float32), (3, 1)))
    assert ref["behaviour"].tolist() == [1, 1, 1]
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import TD3

    pol = collect(ENV, 3, seed=0, mix="policy=1", noise=0.0)
    model = TD3.load(ROOT / pol.metadata["behaviour"]["policy_file"], device="cpu")
    expected, _ = model.predict(pol["observations"], deterministic=True)
    np.testing.assert_allclose(pol["actions"], expected, rtol=1e-6, atol=1e-6)
    assert pol["behaviour"].tolist() == [2, 2, 2]


def test_minari_dataset_holds_the_same_transitions(
    small: TrialDataset, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    minari = pytest.importorskip("minari")
    pytest.importorskip("h5py")
    from minari import MinariDataset

    before = os.environ.get("MINARI_DATASETS_PATH")
    path = save_minari(small, tmp_path / "minari")
    assert os.environ.get("MINARI_DATASETS_PATH") == before  # restored: nothing written to the home directory
    assert path == tmp_path / "minari" / minari_dataset_id(ENV)
    # through Minari's own reader
    mds = MinariDataset(str(path / "data"))
    assert mds.total_episodes == len(small) and mds.total_steps == len(small)
    for i, ep in enumerate(mds.iterate_episodes()):
        np.testing.assert_array_equal(
            ep.observations, [small["observations"][i], small["next_observations"][i]]
        )
        np.testing.assert_array_equal(ep.actions, small["actions"][i][None])
        assert ep.rewards.tolist() == [small["rewards"][i]]
        assert ep.terminations.tolist() == [small["terminations"][i]]
        assert ep.infos["contact_margin"][1] == small["contact_margin"][i]
        assert math.isnan(ep.infos["contact_margin"][0]) and ep.infos["status"][0] == 1  # the reset row
        assert ep.infos["omega"][0] == small["omega"][i]
    # by id, as a Minari user finds it, with the environment it was logged on
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    by_id = minari.load_dataset(minari_dataset_id(ENV))
    assert by_id.total_episodes == len(small)
    assert by_id.recover_environment().spec.id == ENV
    # and every field through the loader
    back = load_dataset(path)
    _assert_same(small, back)
    assert back.metadata == small.metadata


def test_docs_schema_lists_exactly_the_written_fields(small: TrialDataset, tmp_path: Path) -> None:
    page = (ROOT / "docs" / "dataset.md").read_text()
    assert schema_markdown() in page, (
        "docs/dataset.md: paste the table of baselines.dataset.schema_markdown()"
    )
    documented = re.findall(r"^\| `(\w+)` \|", page.split("## Schema", 1)[1].split("\n## ", 1)[0], flags=re.M)
    with np.load(save_npz(small, tmp_path / "t.npz"), allow_pickle=False) as z:
        written = [k for k in z.files if k != "metadata"]
    assert sorted(documented) == sorted(written) == sorted(f.name for f in SCHEMA)
    assert f"`{DATASET_VERSION}`" in page
    assert "dataset.md" in (ROOT / "mkdocs.yml").read_text()


def test_an_info_key_outside_the_schema_is_refused_not_dropped() -> None:
    with pytest.raises(ValueError, match=r"\['new_quantity'\] are not in the dataset schema"):
        _step_row({"new_quantity": 1.0, "status": 0})


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"env_id": "SliderCrankClearanceSequential-v1"},
            "env = 'SliderCrankClearanceSequential-v1' must be one",
        ),
        ({"episodes": 0}, "episodes = 0 must be an integer >= 1"),
        ({"mix": "greedy=1"}, "must be NAME=FRACTION with NAME one of"),
        ({"mix": "uniform=1.5"}, r"mix: uniform = 1.5 must be in \[0, 1\]"),
        ({"noise": -0.1}, "noise = -0.1 must be a finite number >= 0"),
        ({"env_id": "FourBarClearance-v1", "mix": "reference=1"}, "reference > 0 needs a protocol tier"),
    ],
)
def test_bad_arguments_are_refused_by_name(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        collect(**{"env_id": ENV, "episodes": 2, **kwargs})


def test_published_dataset_is_what_the_code_makes() -> None:
    """results/dataset: under 2 MB, the schema and version of this code, three of its trials (one of each
    behaviour) reproduced by re-running the environment, and the surrogate check's R^2 as written and quoted."""
    import gymnasium as gym

    path = PUBLISHED / "trials.npz"
    assert path.stat().st_size < 2_000_000
    ds = load_dataset(path)
    summary = json.loads((PUBLISHED / "summary.json").read_text())
    assert ds.version == DATASET_VERSION and len(ds) == summary["trials"] == 500
    assert summary["command"] in (PUBLISHED / "README.md").read_text()
    env = gym.make(ds.metadata["env_id"], **ds.metadata["env_kwargs"])
    for code in range(len(BEHAVIOURS)):
        i = int(np.flatnonzero(ds["behaviour"] == code)[0])
        obs, _ = env.reset(seed=int(ds["episode_seeds"][i]))
        np.testing.assert_array_equal(obs, ds["observations"][i])
        reward = env.step(ds["actions"][i])[1]
        assert reward == pytest.approx(ds["rewards"][i], rel=1e-6), (
            "results/dataset is out of date: regenerate it with the command in results/dataset/README.md"
        )
    env.close()
    page = (ROOT / "docs" / "dataset.md").read_text()
    for target in ("contact_margin", "rewards"):
        res = surrogate_check(ds, target)
        written = summary["surrogate"][target]
        assert res["rbf_smoothing"] == written["rbf_smoothing"]
        for name, r2 in res["r2"].items():
            assert r2 == pytest.approx(written["r2"][name], abs=1e-6), (target, name)
        assert f"{written['r2']['rbf']:.3f}" in page, f"docs/dataset.md must quote the RBF R^2 of {target}"
