"""Logged design trials for offline RL and surrogate models (docs: Dataset).

A *trial* is one episode of a one-trial design environment (``SliderCrankClearance-v1``,
``SliderCrankClearanceContextual-v1``, ``SliderCrankClearanceContextualAll-v1``, ``FourBarClearance-v1``,
``FourBarClearanceContextual-v1``): ``reset(seed=s)`` draws the operating conditions (observed, normalized), the
behaviour policy picks an action in ``[-1, 1]^3`` (the counterweight ``(m, a, b)`` in the unit box), and ``step``
simulates the design and returns the reward with its ``info``. The dataset holds, per trial, the transition
(observation, action, reward, next observation, termination, truncation), the episode's reset seed, the behaviour
that chose the action, the physical conditions and design, and every ``info`` quantity of the step (:data:`SCHEMA`:
name, dtype, shape, unit, meaning). Nothing is computed here: every number is what the environment gave.

Behaviour policy (a mixture, chosen per trial): ``uniform`` (each action component uniform on ``[-1, 1]``),
``reference`` (the protocol's best fixed design, ``results/protocol/<tier>/fixed.json``, ``nominal`` CMA-ES
seed 0, plus Gaussian noise of standard deviation ``noise`` in action units, clipped to ``[-1, 1]``) and
``policy`` (a trained agent of ``results/protocol/<tier>/policies/``, deterministic, plus the same noise; by
default the saved policy with the best final validation reward in ``agents.json``). Each trial draws, from one
generator in a fixed order, one uniform number (the behaviour), three uniform numbers (the uniform action) and
three standard normals (the noise), whatever the behaviour: a dataset of ``n`` trials is the prefix of one of
``n' > n`` trials with the same seed. Reset seeds come from an independent child of the same
:class:`numpy.random.SeedSequence`. Same seed, same environment and arguments: identical arrays.

Formats: NPZ (``trials.npz``, NumPy only: one array per field, plus ``metadata``, a JSON string with the dataset
version, environment id and arguments, seed, behaviour) and Minari (``minari`` package with its HDF5 storage, the
``rl`` extra; imported only when asked for): one Minari episode per trial, observations ``[o, o']``, actions
``[a]``, rewards ``[r]``, and the other fields as ``infos`` of length 2 (Minari's convention: row 0 is the reset's
info, with the conditions, flags and behaviour of the trial and the outcome fields not yet known: NaN, False, ""
and ``status = 1``; row 1 is the step's). The reset seed is the episode's ``seed``. :func:`load_dataset` reads
either into the same :class:`TrialDataset`.

``python -m baselines.dataset --env SliderCrankClearanceContextual-v1 --episodes 500 --seed 0 --out DIR``
writes ``DIR/trials.npz`` (``--format minari``: the Minari dataset under ``DIR/minari``; ``both``), and
``DIR/summary.json`` and ``DIR/README.md`` with the command, the counts and the surrogate check
(:func:`surrogate_check`).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import shlex
import sys
import warnings
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "BEHAVIOURS",
    "DATASET_VERSION",
    "ENVS",
    "SCHEMA",
    "FieldSpec",
    "TrialDataset",
    "collect",
    "load_dataset",
    "minari_dataset_id",
    "save_minari",
    "save_npz",
    "schema_markdown",
    "surrogate_check",
]

DATASET_VERSION = "1.0.0"
"""Version of the dataset layout (:data:`SCHEMA`); the major number is the Minari dataset id's version."""

ENVS = {
    "SliderCrankClearance-v1": None,
    "SliderCrankClearanceContextual-v1": "contextual",
    "SliderCrankClearanceContextualAll-v1": "all",
    "FourBarClearance-v1": None,
    "FourBarClearanceContextual-v1": None,
}
"""The one-trial environments a dataset can log -> their protocol tier (None: no reference design or policy)."""

BEHAVIOURS = ("uniform", "reference", "policy")
"""Behaviour codes of the ``behaviour`` field: 0, 1, 2."""

_REPO = Path(__file__).resolve().parents[1]
PROTOCOL = _REPO / "results" / "protocol"
MINARI_RESET_STATUS = 1
"""``status`` in the reset row of a Minari episode's infos (no trial yet)."""


@dataclass(frozen=True)
class FieldSpec:
    """One field of the dataset: ``name``, NumPy ``dtype`` (``"str"`` for text), per-trial ``shape``, ``unit``
    (``-`` dimensionless), ``meaning``; ``info``: the step-``info`` key it comes from (``""``: not from info)."""

    name: str
    dtype: str
    shape: tuple[int, ...]
    unit: str
    meaning: str
    info: str = ""


_TRANSITION = (
    FieldSpec(
        "observations", "float32", (5,), "-", "observation after reset: the five conditions normalized"
    ),
    FieldSpec("actions", "float32", (3,), "-", "action given to step: the design in the unit box [-1, 1]^3"),
    FieldSpec("rewards", "float64", (), "-", "reward of the step (clearance_env.rewards)"),
    FieldSpec("next_observations", "float32", (5,), "-", "observation returned by step"),
    FieldSpec("terminations", "bool", (), "-", "terminated flag of the step (True: one trial per episode)"),
    FieldSpec("truncations", "bool", (), "-", "truncated flag of the step"),
    FieldSpec("episode_seeds", "int64", (), "-", "seed given to reset (reproduces the episode's conditions)"),
    FieldSpec("behaviour", "int8", (), "-", "who chose the action: 0 uniform, 1 reference design, 2 policy"),
)
_INFO = (
    FieldSpec("omega", "float64", (), "rad/s", "crank speed", "conditions.omega"),
    FieldSpec(
        "clearance", "float64", (), "m", "radial clearance of the clearance joint", "conditions.clearance"
    ),
    FieldSpec(
        "stiffness",
        "float64",
        (),
        "N/m",
        "contact stiffness (N/m^n for the ln contact law)",
        "conditions.stiffness",
    ),
    FieldSpec("length_scale", "float64", (), "-", "factor on the link lengths", "conditions.length_scale"),
    FieldSpec("mass_scale", "float64", (), "-", "factor on the link masses", "conditions.mass_scale"),
    FieldSpec("out_of_envelope", "bool", (), "-", "a varying condition outside its range", "out_of_envelope"),
    FieldSpec(
        "observation_clipped", "bool", (), "-", "a normalized condition clipped at +-3", "observation_clipped"
    ),
    FieldSpec("design_m", "float64", (), "kg", "counterweight mass m", "design.m"),
    FieldSpec("design_a", "float64", (), "m", "counterweight position a along the coupler", "design.a"),
    FieldSpec("design_b", "float64", (), "m", "counterweight position b normal to the coupler", "design.b"),
    FieldSpec("Y0", "float64", (), "kg m^2", "m (a^2 + b^2), seed eq. 4", "Y0"),
    FieldSpec("objective", "float64", (), "kg m^2", "counterweight cost J of the objective", "objective"),
    FieldSpec("status", "int8", (), "-", "0 evaluated, -1 failed (penalized, reason in failure)", "status"),
    FieldSpec("failure", "str", (), "-", "why the evaluation failed (empty when it did not)", "failure"),
    FieldSpec(
        "contact_lost",
        "bool",
        (),
        "-",
        "contact lost in the steady window (True when failed)",
        "contact_lost",
    ),
    FieldSpec(
        "loss_events_per_rev",
        "float64",
        (),
        "1/rev",
        "contact-loss events per steady revolution L",
        "loss_events_per_rev",
    ),
    FieldSpec(
        "loss_events_per_rev_stderr",
        "float64",
        (),
        "1/rev",
        "standard error of L (NaN: not known)",
        "loss_events_per_rev_stderr",
    ),
    FieldSpec(
        "free_flight_fraction",
        "float64",
        (),
        "-",
        "free-flight time over the window F",
        "free_flight_fraction",
    ),
    FieldSpec(
        "contact_margin",
        "float64",
        (),
        "-",
        "signed contact margin M (min_force_ratio kept, -F lost)",
        "contact_margin",
    ),
    FieldSpec(
        "min_force_ratio",
        "float64",
        (),
        "-",
        "min contact force / mean nominal bearing force",
        "min_force_ratio",
    ),
    FieldSpec(
        "min_contact_force", "float64", (), "N", "minimum contact force over the window", "min_contact_force"
    ),
    FieldSpec(
        "max_contact_force", "float64", (), "N", "maximum contact force over the window", "max_contact_force"
    ),
    FieldSpec(
        "peak_impact_force",
        "float64",
        (),
        "N",
        "largest force of an impact in the window",
        "peak_impact_force",
    ),
    FieldSpec(
        "crank_angle_deg", "float64", (), "deg", "crank angle of the critical flypast", "crank_angle_deg"
    ),
    FieldSpec("h1", "float64", (), "-", "Haines h1 at the critical flypast", "h1"),
    FieldSpec("h2", "float64", (), "deg", "Haines h2 at the critical flypast", "h2"),
    FieldSpec("h3", "float64", (), "-", "Haines h3 at the critical flypast", "h3"),
    FieldSpec(
        "chart_margin",
        "float64",
        (),
        "-",
        "Haines chart margin f(h1, h2) - h3 (NaN: no chart)",
        "chart_margin",
    ),
    FieldSpec("physical_margin", "float64", (), "-", "h1 / h1* - 1 (NaN: no chart)", "physical_margin"),
    FieldSpec("h1_threshold", "float64", (), "-", "chart threshold h1* (NaN: no chart)", "h1_threshold"),
    FieldSpec("reward_inertia", "float64", (), "-", "reward term -w_J J / J_ref", "reward_inertia"),
    FieldSpec("reward_loss", "float64", (), "-", "reward term -w_L L", "reward_loss"),
    FieldSpec("reward_flight", "float64", (), "-", "reward term -w_F F", "reward_flight"),
    FieldSpec("reward_margin", "float64", (), "-", "reward term -w_M max(0, M* - M)", "reward_margin"),
    FieldSpec("reward_balance", "float64", (), "-", "reward term -w_B F_rms / F_rms,0", "reward_balance"),
    FieldSpec(
        "shaking_force_ratio",
        "float64",
        (),
        "-",
        "F_rms / F_rms,0 (NaN: not computed)",
        "shaking_force_ratio",
    ),
)
SCHEMA: tuple[FieldSpec, ...] = _TRANSITION + _INFO
"""Every field of the dataset, in the order written (one row per trial; ``shape`` is per trial)."""
_IGNORED_INFO = {"fidelity"}
"""Step-info keys not stored per trial: ``fidelity`` is constant and recorded in the metadata."""
_ONE_JOINT_INFO = {"joints", "worst_joint"}
"""Step-info keys of the per-joint breakdown: with the one clearance joint of these environments ``joints`` repeats
the top-level quantities and ``worst_joint`` names that joint (constant), so neither is stored; an environment with
several clearance joints is refused."""
_NUMERIC = {
    "float64": np.float64,
    "float32": np.float32,
    "int64": np.int64,
    "int8": np.int8,
    "bool": np.bool_,
}


def schema_markdown() -> str:
    """The schema as the Markdown table of docs/dataset.md."""
    rows = ["| field | dtype | shape | unit | meaning |", "|---|---|---|---|---|"]
    for f in SCHEMA:
        shape = "(N,)" if not f.shape else f"(N, {', '.join(map(str, f.shape))})"
        rows.append(f"| `{f.name}` | {f.dtype} | {shape} | {f.unit} | {f.meaning} |")
    return "\n".join(rows)


@dataclass(frozen=True)
class TrialDataset:
    """Logged trials: one array per :data:`SCHEMA` field (first axis: trials) and the collection metadata.

    ``ds["contact_margin"]`` or ``ds.contact_margin`` is a field's array, ``ds.units[name]`` its unit,
    ``len(ds)`` the number of trials.
    """

    arrays: Mapping[str, np.ndarray]
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        names = [f.name for f in SCHEMA]
        if sorted(self.arrays) != sorted(names):
            missing = sorted(set(names) - set(self.arrays))
            extra = sorted(set(self.arrays) - set(names))
            raise ValueError(f"arrays: fields missing {missing}, not in the schema {extra}")
        n = {len(self.arrays[k]) for k in names}
        if len(n) != 1:
            raise ValueError(f"arrays: every field must have one row per trial, got lengths {sorted(n)}")
        for f in SCHEMA:
            a = self.arrays[f.name]
            if a.shape[1:] != f.shape:
                raise ValueError(f"{f.name}: per-trial shape {a.shape[1:]} must be {f.shape}")
            if (f.dtype == "str") != (a.dtype.kind == "U") or (f.dtype != "str" and a.dtype != f.dtype):
                raise ValueError(f"{f.name}: dtype {a.dtype} must be {f.dtype}")

    def __len__(self) -> int:
        return len(self.arrays["rewards"])

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]

    def __getattr__(self, name: str) -> np.ndarray:
        arrays = self.__dict__.get("arrays")
        if arrays is not None and name in arrays:
            return arrays[name]
        raise AttributeError(name)

    @property
    def units(self) -> dict[str, str]:
        """Field name -> unit."""
        return {f.name: f.unit for f in SCHEMA}

    @property
    def version(self) -> str:
        """The dataset version it was written with."""
        return str(self.metadata.get("dataset_version", ""))


# -- behaviour policy ------------------------------------------------------------------------------------------
def _display(path: Path) -> str:
    """``path`` relative to the repository when inside it (metadata that does not depend on the checkout)."""
    try:
        return Path(path).resolve().relative_to(_REPO).as_posix()
    except ValueError:
        return str(path)


def parse_mix(text: str) -> dict[str, float]:
    """``"uniform=0.6,reference=0.2,policy=0.2"`` -> fractions (normalized to sum 1); ValueError naming a bad one."""
    mix: dict[str, float] = {}
    for part in text.split(","):
        name, sep, value = part.strip().partition("=")
        if name not in BEHAVIOURS or not sep:
            raise ValueError(f"mix: {part!r} must be NAME=FRACTION with NAME one of {BEHAVIOURS}")
        try:
            frac = float(value)
        except ValueError:
            raise ValueError(f"mix: {name} = {value!r} must be a number in [0, 1]") from None
        if not (0.0 <= frac <= 1.0):
            raise ValueError(f"mix: {name} = {frac!r} must be in [0, 1]")
        mix[name] = frac
    total = sum(mix.values())
    if total <= 0.0:
        raise ValueError(f"mix = {text!r}: the fractions must not all be 0")
    return {k: mix.get(k, 0.0) / total for k in BEHAVIOURS}


def reference_unit(tier: str, root: Path = PROTOCOL) -> np.ndarray:
    """The protocol's best fixed design of ``tier`` in the unit box: ``fixed.json`` ``nominal``, CMA-ES seed 0."""
    path = root / tier / "fixed.json"
    if not path.is_file():
        raise ValueError(f"reference: {path} not found (python -m baselines.protocol run --stage fixed)")
    fixed = json.loads(path.read_text())
    return np.asarray(next(e for e in fixed["nominal"] if e["seed"] == 0)["unit"], dtype=float)


def default_policy_file(tier: str, root: Path = PROTOCOL) -> Path:
    """The saved policy of ``tier`` with the best final validation reward in ``agents.json``."""
    path = root / tier / "agents.json"
    if not path.is_file():
        raise ValueError(f"policy: {path} not found (python -m baselines.protocol run --stage agents)")
    agents = json.loads(path.read_text())
    best = max(
        (
            (run["validation_curve"][-1][1], algo, run["seed"])
            for algo in ("SAC", "TD3")
            for run in agents.get(algo, [])
        ),
        default=None,
    )
    if best is None:
        raise ValueError(f"policy: {path} holds no agent runs")
    return root / tier / "policies" / f"{best[1].lower()}_seed{best[2]}.zip"


def _load_policy(path: Path, env_id: str) -> Any:
    """A deterministic observation -> action callable of a saved Stable-Baselines3 agent (the ``rl`` extra)."""
    if not path.is_file():
        raise ValueError(f"policy_file = {str(path)!r} not found")
    meta_path = path.with_suffix(".json")
    meta = json.loads(meta_path.read_text()) if meta_path.is_file() else {}
    if meta.get("env_id", env_id) != env_id:
        raise ValueError(f"policy_file = {str(path)!r} was trained on {meta['env_id']}, not {env_id}")
    import stable_baselines3
    import torch

    torch.set_num_threads(1)
    algo = meta.get("algo", "SAC")
    cls = getattr(stable_baselines3, algo, None)
    if cls is None:
        raise ValueError(f"policy_file: algorithm {algo!r} is not a Stable-Baselines3 class")
    model = cls.load(str(path), device="cpu")
    return lambda obs: np.asarray(model.predict(obs, deterministic=True)[0], dtype=np.float64)


# -- collection ------------------------------------------------------------------------------------------------
def _step_row(info: Mapping[str, Any]) -> dict[str, Any]:
    """The info fields of :data:`SCHEMA` from one step's ``info`` (None -> NaN, absent -> NaN); ValueError for an
    info key the schema does not hold (a quantity would be silently dropped)."""
    known = {f.info.split(".")[0] for f in _INFO} | _IGNORED_INFO | _ONE_JOINT_INFO
    unknown = sorted(set(info) - known)
    joints = info.get("joints") or {}
    if len(joints) > 1:
        raise ValueError(
            f"info['joints'] has clearance at {sorted(joints)}: the dataset schema holds one clearance joint, whose "
            "quantities are the step's top-level ones"
        )
    if unknown:
        raise ValueError(
            f"info keys {unknown} are not in the dataset schema (SCHEMA); the dataset cannot hold them"
        )
    row: dict[str, Any] = {}
    for f in _INFO:
        head, _, sub = f.info.partition(".")
        value = info.get(head)
        if sub and isinstance(value, Mapping):
            value = value.get(sub)
        if f.dtype == "str":
            row[f.name] = "" if value is None else str(value)
        elif f.dtype == "float64":
            row[f.name] = math.nan if value is None else float(value)
        elif f.dtype == "bool":
            row[f.name] = bool(value)
        else:
            row[f.name] = int(value)  # type: ignore[arg-type]
    return row


def collect(
    env_id: str = "SliderCrankClearanceContextual-v1",
    episodes: int = 100,
    seed: int = 0,
    *,
    mix: Mapping[str, float] | str = "uniform=1",
    noise: float = 0.1,
    policy_file: str | Path | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    protocol_root: str | Path = PROTOCOL,
) -> TrialDataset:
    """Run ``episodes`` one-trial episodes of ``env_id`` under the behaviour policy (module docstring).

    Parameters
    ----------
    env_id : str
        One of :data:`ENVS`.
    episodes : int
        Trials, >= 1.
    seed : int
        Seed of the reset seeds and of the behaviour, >= 0.
    mix : mapping or str
        Fractions of the behaviours (:data:`BEHAVIOURS`), e.g. ``"uniform=0.6,reference=0.2,policy=0.2"``.
    noise : float
        Standard deviation of the Gaussian noise on reference and policy actions [action units], >= 0.
    policy_file : path, optional
        A saved agent (``.zip``, with its ``.json``); default :func:`default_policy_file` of the tier.
    env_kwargs : mapping, optional
        Keyword arguments of ``gymnasium.make`` (JSON-serializable; rigid or flexible fidelity).
    protocol_root : path
        Where the protocol's results are (``results/protocol``).

    Returns
    -------
    TrialDataset
    """
    import gymnasium as gym

    import clearance_env  # noqa: F401  (registers the ids)

    if env_id not in ENVS:
        raise ValueError(f"env = {env_id!r} must be one of {tuple(ENVS)} (one trial per episode)")
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes = {episodes!r} must be an integer >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed = {seed!r} must be an integer >= 0")
    if not (isinstance(noise, int | float) and math.isfinite(noise) and noise >= 0.0):
        raise ValueError(f"noise = {noise!r} must be a finite number >= 0")
    fractions = (
        parse_mix(mix) if isinstance(mix, str) else parse_mix(",".join(f"{k}={v}" for k, v in mix.items()))
    )
    kwargs = dict(env_kwargs or {})
    try:
        json.dumps(kwargs)
    except TypeError as exc:
        raise ValueError(
            f"env_kwargs = {kwargs!r} must be JSON-serializable (the metadata records them)"
        ) from exc
    if kwargs.get("fidelity") == "chart":
        raise ValueError("env_kwargs: fidelity = 'chart' simulates nothing; log 'rigid' or 'flexible' trials")
    tier = ENVS[env_id]
    root = Path(protocol_root)
    behaviour_meta: dict[str, Any] = {"mix": fractions, "noise": float(noise)}
    ref = None
    if fractions["reference"] > 0.0:
        if tier is None:
            raise ValueError(f"mix: reference > 0 needs a protocol tier; {env_id} has none")
        ref = reference_unit(tier, root)
        behaviour_meta["reference_unit"] = ref.tolist()
        behaviour_meta["reference_source"] = _display(root / tier / "fixed.json") + " nominal seed 0"
    policy = None
    if fractions["policy"] > 0.0:
        if tier is None and policy_file is None:
            raise ValueError(f"mix: policy > 0 needs policy_file; {env_id} has no protocol tier")
        path = Path(policy_file) if policy_file is not None else default_policy_file(tier, root)  # type: ignore[arg-type]
        policy = _load_policy(path, env_id)
        behaviour_meta["policy_file"] = _display(path)
        behaviour_meta["policy_sha256"] = hashlib.sha256(path.read_bytes()).hexdigest()

    env = gym.make(env_id, **kwargs)
    obs_shape, act_shape = env.observation_space.shape, env.action_space.shape
    if obs_shape != (5,) or act_shape != (3,):
        raise ValueError(f"{env_id}: observation {obs_shape} and action {act_shape} must be (5,) and (3,)")
    episode_ss, behaviour_ss = np.random.SeedSequence(seed).spawn(2)
    reset_seeds = episode_ss.generate_state(episodes, np.uint32).astype(np.int64)
    rng = np.random.default_rng(behaviour_ss)
    cumulative = np.cumsum([fractions[k] for k in BEHAVIOURS])
    rows: dict[str, list[Any]] = {f.name: [] for f in SCHEMA}
    fidelity = None
    for s in reset_seeds:
        obs, _ = env.reset(seed=int(s))
        u, uniform, eps = rng.random(), rng.uniform(-1.0, 1.0, 3), rng.standard_normal(3)
        code = min(int(np.searchsorted(cumulative, u, side="right")), len(BEHAVIOURS) - 1)
        while fractions[BEHAVIOURS[code]] == 0.0:  # u on a boundary of an empty behaviour (round-off)
            code -= 1
        if code == 0:
            action = uniform
        else:
            base = ref if code == 1 else policy(obs)  # type: ignore[misc]
            action = np.clip(np.asarray(base, dtype=float) + noise * eps, -1.0, 1.0)
        action = action.astype(np.float32)
        next_obs, reward, terminated, truncated, info = env.step(action)
        if not terminated:
            raise ValueError(f"{env_id}: the episode did not end after one trial (terminated=False)")
        fidelity = info.get("fidelity", fidelity)
        for name, value in (
            ("observations", obs),
            ("actions", action),
            ("rewards", float(reward)),
            ("next_observations", next_obs),
            ("terminations", bool(terminated)),
            ("truncations", bool(truncated)),
            ("episode_seeds", int(s)),
            ("behaviour", code),
        ):
            rows[name].append(value)
        for name, value in _step_row(info).items():
            rows[name].append(value)
    env.close()
    arrays = {
        f.name: np.array(rows[f.name], dtype=str if f.dtype == "str" else _NUMERIC[f.dtype]).reshape(
            (episodes, *f.shape)
        )
        for f in SCHEMA
    }
    from clearance_env import __version__

    metadata = {
        "dataset_version": DATASET_VERSION,
        "env_id": env_id,
        "env_kwargs": kwargs,
        "fidelity": fidelity,
        "seed": seed,
        "episodes": episodes,
        "behaviour": behaviour_meta,
        "behaviour_codes": list(BEHAVIOURS),
        "clearance_env_version": __version__,
        "units": {f.name: f.unit for f in SCHEMA},
    }
    return TrialDataset(arrays, metadata)


# -- NPZ ---------------------------------------------------------------------------------------------------------
def save_npz(ds: TrialDataset, path: str | Path) -> Path:
    """Write ``ds`` as a compressed NPZ (one array per field, ``metadata`` a JSON string); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, metadata=np.array(json.dumps(dict(ds.metadata), sort_keys=True)), **ds.arrays)
    return path


def _load_npz(path: Path) -> TrialDataset:
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files if k != "metadata"}
        metadata = json.loads(str(z["metadata"])) if "metadata" in z.files else {}
    return TrialDataset(arrays, metadata)


# -- Minari --------------------------------------------------------------------------------------------------------
def minari_dataset_id(env_id: str) -> str:
    """``clearance-env/<environment name>/trials-v<major>``, e.g. ``clearance-env/SliderCrankClearanceContextual/
    trials-v1``."""
    return f"clearance-env/{env_id.rsplit('-v', 1)[0]}/trials-v{DATASET_VERSION.split('.')[0]}"


@contextmanager
def _minari_root(root: Path) -> Iterator[None]:
    """``MINARI_DATASETS_PATH`` set to ``root`` while Minari writes (never the home directory), then restored."""
    old = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(root)
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = old


def _reset_info_row(ds: TrialDataset, i: int, f: FieldSpec) -> Any:
    """Row 0 (the reset's info) of field ``f`` of trial ``i`` in a Minari episode (module docstring)."""
    if f.info.startswith("conditions.") or f.name in ("out_of_envelope", "observation_clipped", "behaviour"):
        return ds[f.name][i]
    if f.name == "status":
        return np.int8(MINARI_RESET_STATUS)
    return {"str": "", "bool": False, "float64": math.nan}[f.dtype]


def save_minari(ds: TrialDataset, root: str | Path) -> Path:
    """Write ``ds`` as a Minari dataset under ``root`` (its ``MINARI_DATASETS_PATH``); returns the dataset's dir.

    One episode per trial (module docstring), built as ``minari.data_collector.EpisodeBuffer`` objects and
    written by ``minari.create_dataset_from_buffers`` with the HDF5 storage (Minari's ``DataCollector`` wrapper
    would need JAX to stack its buffers; the episodes are the same). The collection metadata is stored as JSON
    under the dataset metadata key ``clearance_env``.
    """
    import gymnasium as gym
    import minari
    from minari.data_collector import EpisodeBuffer

    import clearance_env  # noqa: F401  (registers the ids)

    root = Path(root)
    env_id = str(ds.metadata["env_id"])
    info_fields = [f for f in SCHEMA if f.info or f.name == "behaviour"]
    buffers = []
    for i in range(len(ds)):
        infos = {}
        for f in info_fields:
            reset_value = _reset_info_row(ds, i, f)
            if f.dtype == "str":
                infos[f.name] = [str(reset_value), str(ds[f.name][i])]
            else:
                infos[f.name] = np.array([reset_value, ds[f.name][i]], dtype=_NUMERIC[f.dtype])
        buffers.append(
            EpisodeBuffer(
                id=i,
                seed=int(ds["episode_seeds"][i]),
                observations=np.stack([ds["observations"][i], ds["next_observations"][i]]),
                actions=ds["actions"][i][None],
                rewards=[float(ds["rewards"][i])],
                terminations=[bool(ds["terminations"][i])],
                truncations=[bool(ds["truncations"][i])],
                infos=infos,
            )
        )
    dataset_id = minari_dataset_id(env_id)
    behaviour = ds.metadata.get("behaviour", {})
    env = gym.make(env_id, **dict(ds.metadata.get("env_kwargs", {})))
    with _minari_root(root), warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # Minari's reminders of optional metadata left empty
        dataset = minari.create_dataset_from_buffers(
            dataset_id=dataset_id,
            buffer=buffers,
            env=env,
            algorithm_name="behaviour mixture " + json.dumps(behaviour.get("mix", {}), sort_keys=True),
            author="clearance-env developers",
            code_permalink="clearance-env baselines/dataset.py",
            description=(
                f"clearance-env logged design trials v{ds.metadata.get('dataset_version')}: one episode per "
                f"trial of {env_id} (docs/dataset.md)"
            ),
            data_format="hdf5",
        )
        dataset.storage.update_metadata({"clearance_env": json.dumps(dict(ds.metadata), sort_keys=True)})
    env.close()
    return root / dataset_id


def _load_minari(path: Path) -> TrialDataset:
    from minari import MinariDataset

    data = path / "data" if (path / "data" / "metadata.json").is_file() else path
    mds = MinariDataset(str(data))
    metadata = json.loads(mds.storage.metadata.get("clearance_env", "{}"))
    episodes = list(mds.iterate_episodes())
    seeds = [m.get("seed") for m in mds.storage.get_episode_metadata(range(mds.total_episodes))]
    arrays: dict[str, np.ndarray] = {
        "observations": np.stack([e.observations[0] for e in episodes]),
        "next_observations": np.stack([e.observations[1] for e in episodes]),
        "actions": np.stack([e.actions[0] for e in episodes]),
        "rewards": np.array([e.rewards[0] for e in episodes], dtype=np.float64),
        "terminations": np.array([e.terminations[0] for e in episodes], dtype=np.bool_),
        "truncations": np.array([e.truncations[0] for e in episodes], dtype=np.bool_),
        "episode_seeds": np.array(seeds, dtype=np.int64),
    }
    for f in SCHEMA:
        if f.name in arrays:
            continue
        values = [e.infos[f.name][1] for e in episodes]
        if f.dtype == "str":
            arrays[f.name] = np.array(
                [v.decode() if isinstance(v, bytes) else str(v) for v in values], dtype=str
            )
        else:
            arrays[f.name] = np.array(values, dtype=_NUMERIC[f.dtype])
    return TrialDataset(arrays, metadata)


def load_dataset(path: str | Path) -> TrialDataset:
    """Read a dataset: an NPZ file (:func:`save_npz`) or a Minari dataset directory (:func:`save_minari`'s, or
    its ``data`` subdirectory; needs ``minari``).

    Returns
    -------
    TrialDataset
        One array per :data:`SCHEMA` field and the collection metadata (dataset version, environment, seed,
        behaviour); ValueError when the path is neither, or the arrays do not match the schema.
    """
    p = Path(path)
    if p.is_file() and p.suffix == ".npz":
        ds = _load_npz(p)
    elif p.is_dir() and ((p / "data" / "metadata.json").is_file() or (p / "metadata.json").is_file()):
        ds = _load_minari(p)
    else:
        raise ValueError(f"path = {str(p)!r} must be a .npz file or a Minari dataset directory")
    major = str(ds.metadata.get("dataset_version", "")).split(".")[0]
    if major != DATASET_VERSION.split(".")[0]:
        raise ValueError(
            f"{p}: dataset version {ds.metadata.get('dataset_version')!r} cannot be read by version "
            f"{DATASET_VERSION} of the loader"
        )
    return ds


# -- surrogate check -----------------------------------------------------------------------------------------------
def _r2(y: np.ndarray, pred: np.ndarray) -> float:
    return float(1.0 - np.sum((y - pred) ** 2) / np.sum((y - y.mean()) ** 2))


def _features(ds: TrialDataset, rows: np.ndarray) -> np.ndarray:
    """Surrogate inputs: the varying observation components and the action (all in about [-1, 1])."""
    obs = ds["observations"].astype(np.float64)
    varying = np.ptp(obs[rows], axis=0) > 0.0
    return np.hstack([obs[:, varying], ds["actions"].astype(np.float64)])[rows]


def surrogate_check(
    ds: TrialDataset,
    target: str = "contact_margin",
    *,
    train_fraction: float = 0.8,
    seed: int = 0,
    smoothings: Sequence[float] = (0.0, 1e-3, 1e-2, 1e-1, 1.0),
    k: int = 5,
) -> dict[str, Any]:
    """Held-out R^2 of simple regressors of ``target`` on (varying conditions, action), evaluated trials only.

    The evaluated trials (``status == 0``) are split at random (``seed``) into ``train_fraction`` for fitting and
    the rest for the score. Regressors: the training mean (R^2 <= 0 by construction), least squares on a linear
    model, k-nearest-neighbour mean (``k``, Euclidean in the features) and a thin-plate-spline radial basis
    function interpolant (:class:`scipy.interpolate.RBFInterpolator`, linear polynomial tail) whose smoothing is
    chosen among ``smoothings`` by 5-fold cross-validation on the training part only.

    Returns
    -------
    dict
        ``target``, ``n_train``, ``n_test``, ``r2`` (name -> held-out R^2), ``rbf_smoothing`` and
        ``rbf_r2_by_behaviour`` (the RBF's R^2 on the test trials of each behaviour, each about its own mean;
        None with fewer than 5 of them).
    """
    from scipy.interpolate import RBFInterpolator
    from scipy.spatial import cKDTree

    if target not in ds.arrays or ds[target].dtype != np.float64:
        raise ValueError(f"target = {target!r} must be a float64 field of the dataset")
    ok = np.flatnonzero((ds["status"] == 0) & np.isfinite(ds[target]))
    if len(ok) < 20:
        raise ValueError(f"surrogate: {len(ok)} evaluated trials; at least 20 are needed")
    rng = np.random.default_rng(seed)
    perm = rng.permutation(ok)
    n_train = round(train_fraction * len(perm))
    train, test = perm[:n_train], perm[n_train:]
    x_all = _features(ds, ok)
    index = {r: j for j, r in enumerate(ok)}
    x_tr, x_te = x_all[[index[r] for r in train]], x_all[[index[r] for r in test]]
    y_tr, y_te = ds[target][train], ds[target][test]

    def linear(xa: np.ndarray, ya: np.ndarray, xb: np.ndarray) -> np.ndarray:
        a = np.hstack([np.ones((len(xa), 1)), xa])
        coef = np.linalg.lstsq(a, ya, rcond=None)[0]
        return np.hstack([np.ones((len(xb), 1)), xb]) @ coef

    def knn(xa: np.ndarray, ya: np.ndarray, xb: np.ndarray) -> np.ndarray:
        _, idx = cKDTree(xa).query(xb, k=min(k, len(xa)))
        return ya[np.atleast_2d(idx)].mean(axis=1) if idx.ndim > 1 else ya[idx]

    def rbf(xa: np.ndarray, ya: np.ndarray, xb: np.ndarray, s: float) -> np.ndarray:
        return RBFInterpolator(xa, ya, kernel="thin_plate_spline", smoothing=s)(xb)

    folds = np.array_split(np.arange(len(x_tr)), 5)
    cv = []
    for s in smoothings:
        err = 0.0
        for f in folds:
            keep = np.setdiff1d(np.arange(len(x_tr)), f)
            err += float(np.sum((y_tr[f] - rbf(x_tr[keep], y_tr[keep], x_tr[f], s)) ** 2))
        cv.append(err)
    s_best = float(smoothings[int(np.argmin(cv))])
    r2 = {
        "mean": _r2(y_te, np.full(len(y_te), y_tr.mean())),
        "linear": _r2(y_te, linear(x_tr, y_tr, x_te)),
        f"knn{k}": _r2(y_te, knn(x_tr, y_tr, x_te)),
        "rbf": _r2(y_te, rbf(x_tr, y_tr, x_te, s_best)),
    }
    pred = rbf(x_tr, y_tr, x_te, s_best)
    codes = ds["behaviour"][test]
    by_behaviour = {
        b: _r2(y_te[codes == i], pred[codes == i]) if np.sum(codes == i) >= 5 else None
        for i, b in enumerate(BEHAVIOURS)
    }
    return {
        "target": target,
        "n_train": len(train),
        "n_test": len(test),
        "r2": r2,
        "rbf_smoothing": s_best,
        "rbf_r2_by_behaviour": by_behaviour,
    }


# -- command line --------------------------------------------------------------------------------------------------
def _summary(ds: TrialDataset) -> dict[str, Any]:
    out: dict[str, Any] = {
        "dataset_version": ds.version,
        "trials": len(ds),
        "evaluated": int(np.sum(ds["status"] == 0)),
        "failed": int(np.sum(ds["status"] == -1)),
        "contact_lost": int(np.sum(ds["contact_lost"])),
        "behaviour_counts": {b: int(np.sum(ds["behaviour"] == i)) for i, b in enumerate(BEHAVIOURS)},
        "reward": {
            "min": float(ds["rewards"].min()),
            "median": float(np.median(ds["rewards"])),
            "max": float(ds["rewards"].max()),
        },
    }
    out["surrogate"] = {}
    for target in ("contact_margin", "rewards"):
        try:
            out["surrogate"][target] = surrogate_check(ds, target)
        except ValueError as exc:
            out["surrogate"][target] = {"skipped": str(exc)}
    return out


def _readme(command: str, ds: TrialDataset, summary: Mapping[str, Any], files: Sequence[str]) -> str:
    meta = ds.metadata
    lines = [
        "# Logged design trials",
        "",
        f"Written by `{command}` (baselines/dataset.py); schema, units and loader in docs/dataset.md.",
        "",
        f"* files: {', '.join(f'`{f}`' for f in files)}",
        f"* dataset version {ds.version}, environment `{meta['env_id']}` {json.dumps(meta['env_kwargs'])}, "
        f"fidelity {meta['fidelity']}, seed {meta['seed']}, clearance-env {meta['clearance_env_version']}",
        f"* behaviour: {json.dumps(meta['behaviour'], sort_keys=True)}",
        f"* {summary['trials']} trials ({json.dumps(summary['behaviour_counts'])}), {summary['evaluated']} "
        f"evaluated, {summary['failed']} failed, {summary['contact_lost']} with a contact loss; reward min "
        f"{summary['reward']['min']:.3f}, median {summary['reward']['median']:.3f}, max "
        f"{summary['reward']['max']:.3f}",
        "",
        "Surrogate check (held-out R^2, 80/20 split of the evaluated trials, inputs: varying conditions and action):",
        "",
        "| target | train | test | mean | linear | 5-NN | RBF (thin-plate, smoothing by 5-fold CV) "
        "| RBF on uniform / reference / policy test trials |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for target, res in summary["surrogate"].items():
        if "r2" not in res:
            lines.append(f"| `{target}` | {res['skipped']} | | | | | | |")
            continue
        r = res["r2"]
        lines.append(
            f"| `{target}` | {res['n_train']} | {res['n_test']} | {r['mean']:.3f} | {r['linear']:.3f} | "
            f"{r['knn5']:.3f} | {r['rbf']:.3f} (s = {res['rbf_smoothing']:g}) | "
            + " / ".join("-" if v is None else f"{v:.3f}" for v in res["rbf_r2_by_behaviour"].values())
            + " |"
        )
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m baselines.dataset", description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="SliderCrankClearanceContextual-v1", choices=tuple(ENVS))
    parser.add_argument("--episodes", type=int, default=100, help="trials (one per episode)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, required=True, help="directory of the dataset")
    parser.add_argument("--format", choices=("npz", "minari", "both"), default="npz")
    parser.add_argument(
        "--mix", default="uniform=1", help="behaviour fractions, e.g. uniform=0.6,reference=0.2,policy=0.2"
    )
    parser.add_argument(
        "--noise", type=float, default=0.1, help="std of the noise on reference/policy actions"
    )
    parser.add_argument(
        "--policy-file", type=Path, help="saved agent (default: the tier's best by validation)"
    )
    parser.add_argument("--env-kwargs", default="{}", help="JSON keyword arguments of gymnasium.make")
    args = parser.parse_args(argv)
    try:
        env_kwargs = json.loads(args.env_kwargs)
    except json.JSONDecodeError as exc:
        parser.error(f"--env-kwargs: {exc}")
    try:
        ds = collect(
            args.env,
            args.episodes,
            args.seed,
            mix=args.mix,
            noise=args.noise,
            policy_file=args.policy_file,
            env_kwargs=env_kwargs,
        )
    except ValueError as exc:
        parser.error(str(exc))
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    files = []
    if args.format in ("npz", "both"):
        files.append(save_npz(ds, out / "trials.npz").relative_to(out).as_posix())
    if args.format in ("minari", "both"):
        files.append(save_minari(ds, out / "minari").relative_to(out).as_posix())
    summary = _summary(ds)
    command = "python -m baselines.dataset " + " ".join(
        shlex.quote(a) for a in (argv if argv is not None else sys.argv[1:])
    )
    (out / "summary.json").write_text(
        json.dumps({"command": command, **summary}, indent=1, sort_keys=True) + "\n"
    )
    (out / "README.md").write_text(_readme(command, ds, summary, files))
    print((out / "README.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
