"""Stable-Baselines3 helpers (imports stable_baselines3: extra ``rl``): the adapter for the batched vector
environments, and the design a saved policy gives for operating conditions (``clearance-env policy``).

SB3 trains on its own :class:`stable_baselines3.common.vec_env.VecEnv` interface and rejects Gymnasium's
``VectorEnv``. :class:`VectorEnvAdapter` presents a same-step-autoreset Gymnasium vector env (such as
:class:`clearance_env.envs.vector.SliderCrankClearanceVectorEnv`) as an SB3 ``VecEnv``: ``step_wait`` returns
``dones = terminated | truncated``, the observations of the new episodes, and the finished episodes' last
observation under ``infos[i]["terminal_observation"]`` (with ``TimeLimit.truncated``), exactly as SB3's own
VecEnvs do, so SAC, TD3 and PPO see the same data as with ``DummyVecEnv``.

    >>> import gymnasium as gym, clearance_env
    >>> from clearance_env.envs.sb3 import VectorEnvAdapter
    >>> venv = VectorEnvAdapter(gym.make_vec("SliderCrankClearance-v0", num_envs=8))
"""

from __future__ import annotations

import json
import math
import os
import warnings as _warnings
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import stable_baselines3 as sb3
from gymnasium.vector import AutoresetMode, VectorEnv
from stable_baselines3.common.vec_env import VecEnv

__all__ = [
    "POLICY_ALGOS",
    "POLICY_ENV_IDS",
    "VectorEnvAdapter",
    "envelope_check",
    "load_policy",
    "policy_design",
]

POLICY_ALGOS = ("SAC", "TD3", "PPO")
"""SB3 algorithms a saved design policy may be."""
POLICY_ENV_IDS = (
    "SliderCrankClearance-v0",
    "SliderCrankClearanceContextual-v0",
    "SliderCrankClearance-v1",
    "SliderCrankClearanceContextual-v1",
    "SliderCrankClearanceContextualAll-v1",
)
"""Environments whose observation is the operating conditions alone, so that a policy trained on one maps
conditions to a design (the default, when a sidecar names none: ``SliderCrankClearanceContextual-v0``, the id
of policies saved before v1). A v0 policy is run in its v1 environment (same spaces and numbers, honest
observations)."""
_UNITS = {"omega": "rad/s", "clearance": "m", "stiffness": "N/m", "length_scale": "", "mass_scale": ""}


class VectorEnvAdapter(VecEnv):
    """SB3 ``VecEnv`` over a Gymnasium ``VectorEnv`` with ``SAME_STEP`` autoreset (module docstring)."""

    def __init__(self, venv: VectorEnv) -> None:
        mode = venv.metadata.get("autoreset_mode")
        if mode is not AutoresetMode.SAME_STEP:
            raise ValueError(
                f"the vector env must autoreset in the same step (AutoresetMode.SAME_STEP), got {mode}"
            )
        self.venv = venv
        self._actions: np.ndarray | None = None
        self._seeds: list[int | None] = [None] * venv.num_envs
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)

    def reset(self) -> np.ndarray:
        seeds = self._seeds if any(s is not None for s in self._seeds) else None
        obs, _ = self.venv.reset(seed=seeds)
        self._seeds = [None] * self.num_envs
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        obs, rewards, terminated, truncated, vinfo = self.venv.step(self._actions)
        dones = terminated | truncated
        infos: list[dict[str, Any]] = []
        final_info = vinfo.get("final_info", {})
        for i in range(self.num_envs):
            info: dict[str, Any] = {}
            if dones[i]:
                info = _unbatch(final_info, i)
                info["terminal_observation"] = vinfo["final_obs"][i]
                info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            infos.append(info)
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        self._seeds = [None if seed is None else seed + i for i in range(self.num_envs)]
        return self._seeds

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [getattr(self.venv, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any
    ) -> list[Any]:
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result] * len(self._indices(indices))

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False] * len(self._indices(indices))

    def _indices(self, indices: Any) -> Iterable[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return list(indices)


def _unbatch(batched: dict[str, Any], i: int) -> dict[str, Any]:
    """Sub-environment i's entries of a Gymnasium vector info dict (``_key`` masks respected, nested dicts too)."""
    out: dict[str, Any] = {}
    for key, value in batched.items():
        if key.startswith("_"):
            continue
        mask = batched.get(f"_{key}")
        if mask is not None and not mask[i]:
            continue
        out[key] = _unbatch(value, i) if isinstance(value, dict) else _item(value[i])
    return out


def _item(v: Any) -> Any:
    return v.item() if isinstance(v, np.generic) else v


def load_policy(path: str | os.PathLike[str], algo: str | None = None) -> tuple[Any, dict[str, Any]]:
    """A saved SB3 policy and its JSON sidecar (``<path>.json``: algorithm, env id, envelope; ``{}`` when absent).

    ``algo`` (one of :data:`POLICY_ALGOS`): its algorithm; default the sidecar's, else each is tried. ValueError
    naming the file when it is missing, its sidecar is not a JSON object, names an environment that does not
    observe the conditions (not one of :data:`POLICY_ENV_IDS`) or has a malformed envelope, or no algorithm
    loads it.
    """
    path = Path(path)
    if algo is not None and algo not in POLICY_ALGOS:
        raise ValueError(f"algo = {algo!r} must be one of {POLICY_ALGOS}")
    if not path.is_file():
        raise ValueError(f"--policy {path}: no such file")
    meta: dict[str, Any] = {}
    sidecar = path.with_suffix(".json")
    if sidecar.is_file():
        try:
            meta = json.loads(sidecar.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ValueError(f"{sidecar}: not valid JSON ({exc})") from None
        if not isinstance(meta, dict):
            raise ValueError(f"{sidecar}: expected a JSON object (algo, env_id, envelope), got {meta!r}")
        env_id = meta.get("env_id", POLICY_ENV_IDS[1])
        if env_id not in POLICY_ENV_IDS:
            raise ValueError(
                f"{sidecar}: env_id {env_id!r} is not an environment whose observation is the operating "
                f"conditions; a design policy is trained on one of {POLICY_ENV_IDS}"
            )
        envelope = meta.get("envelope", {})
        if not isinstance(envelope, dict) or not all(
            isinstance(v, list | tuple) and len(v) == 2 for v in envelope.values()
        ):
            raise ValueError(f"{sidecar}: envelope = {envelope!r} must map conditions to [low, high]")
    names = [algo] if algo else ([meta["algo"]] if meta.get("algo") in POLICY_ALGOS else list(POLICY_ALGOS))
    errors = []
    for name in names:
        try:
            return getattr(sb3, name).load(path, device="cpu"), meta
        except Exception as exc:
            errors.append(f"{name}: {type(exc).__name__}: {exc}")
    raise ValueError(f"--policy {path}: cannot load it as {', '.join(names)} ({'; '.join(errors)})")


def policy_design(
    model: Any, meta: Mapping[str, Any], conditions: Mapping[str, float], *, evaluate: bool = False
) -> dict[str, Any]:
    """The design the deterministic policy ``model`` gives for ``conditions`` (the others: the reference).

    The environment is the one the policy was trained on (``meta``: ``env_id``, ``revolutions``, ``envelope``, as
    :func:`load_policy` reads them). Conditions not given are those of the reference scenario (never a random
    draw). A condition outside the training envelope is answered with a warning (extrapolation); one beyond
    what the policy can observe (its normalized value clipped, :func:`envelope_check`) or one the policy never
    observed (fixed in training, given at another value) raises ``ValueError``.
    Returns ``design`` (``m``, ``a``, ``b``), ``conditions``, ``observation``, ``algo``, ``env_id``,
    ``warnings`` (strings) and, with ``evaluate``, ``evaluation``: the environment's step on that action (rigid
    links; ``reward``, ``objective``, ``contact_lost``, ``loss_events_per_rev``, ``contact_margin``).
    """
    from .conditions import OutsideEnvelopeWarning, reference_conditions

    env_id = meta.get("env_id", POLICY_ENV_IDS[1])
    if env_id not in POLICY_ENV_IDS:
        raise ValueError(f"env_id {env_id!r}: a design policy is trained on one of {POLICY_ENV_IDS}")
    kwargs: dict[str, Any] = {"revolutions": float(meta.get("revolutions", 4.0))}
    if "envelope" in meta and env_id.startswith("SliderCrankClearanceContextual"):
        kwargs["envelope"] = {k: tuple(v) for k, v in meta["envelope"].items()}
    env = gym.make(env_id.replace("-v0", "-v1"), **kwargs)
    space = env.unwrapped.conditions_space
    full = space.override(
        reference_conditions(env.unwrapped.base_scenario), conditions
    )  # validates the values
    warnings = envelope_check(space, full, given=tuple(conditions))
    with _warnings.catch_warnings():  # envelope_check's warnings (above) are the ones returned
        _warnings.simplefilter("ignore", OutsideEnvelopeWarning)
        obs, info = env.reset(seed=0, options={"conditions": full})
    if model.observation_space.shape != obs.shape:
        raise ValueError(f"the policy observes {model.observation_space.shape}, the environment {obs.shape}")
    action, _ = model.predict(obs, deterministic=True)
    design = env.unwrapped.problem.bounds.from_unit(np.asarray(action, dtype=float))
    data: dict[str, Any] = {
        "design": {"m": float(design[0]), "a": float(design[1]), "b": float(design[2])},
        "conditions": info["conditions"],
        "observation": [float(v) for v in obs],
        "algo": type(model).__name__,
        "env_id": env_id,
        "warnings": warnings,
    }
    if evaluate:
        _, reward, _, _, step_info = env.step(action)
        data["evaluation"] = {
            "reward": reward,
            **{
                k: step_info[k]
                for k in ("objective", "contact_lost", "loss_events_per_rev", "contact_margin")
            },
        }
    return data


def envelope_check(space: Any, conditions: Mapping[str, float], given: Sequence[str] = ()) -> list[str]:
    """Warnings for ``conditions`` outside the training ranges of ``space`` (a
    :class:`clearance_env.envs.conditions.ConditionSpace`); ValueError for a value the policy cannot observe.

    A varying condition is observed as ``2 (v - low) / (high - low) - 1`` (on logarithms for the log-sampled
    ones) clipped to ``[-OBS_LIMIT, OBS_LIMIT]``: beyond one range width past either end every value gives the
    same observation, hence the same design, so such a value is refused, naming the observable range. Inside
    that range but outside ``[low, high]``, the design is an extrapolation: a warning. A condition that was fixed
    in training (``low == high``) and is ``given`` at another value is not observed at all: refused too (the
    policy would answer with the design for the training value, e.g. ``--stiffness 1e10`` with the 1e8 design).
    """
    from .conditions import LOG_SAMPLED, OBS_LIMIT

    out = []
    for name, value in conditions.items():
        lo, hi = space.ranges[name]
        unit = f" {_UNITS[name]}".rstrip()
        if hi == lo:
            if name in given and not math.isclose(value, lo, rel_tol=1e-12):
                raise ValueError(
                    f"{name} = {value:g}{unit}: the policy never saw it: it was trained with {name} fixed at "
                    f"{lo:g}{unit} and does not observe it (its design would be the one for {lo:g}{unit})"
                )
            continue
        if LOG_SAMPLED[name]:
            span = math.log(hi / lo)
            vmin, vmax = (
                lo * math.exp(-0.5 * (OBS_LIMIT - 1.0) * span),
                hi * math.exp(0.5 * (OBS_LIMIT - 1.0) * span),
            )
        else:
            span = hi - lo
            vmin, vmax = lo - 0.5 * (OBS_LIMIT - 1.0) * span, hi + 0.5 * (OBS_LIMIT - 1.0) * span
        tol = 1e-9 * abs(vmax)
        if not vmin - tol <= value <= vmax + tol:
            raise ValueError(
                f"{name} = {value:g}{unit} is beyond what the policy observes: its observation saturates outside "
                f"[{vmin:g}, {vmax:g}]{unit} (training envelope [{lo:g}, {hi:g}]{unit}), where every value gives "
                "the same design"
            )
        if not lo <= value <= hi:
            out.append(
                f"{name} = {value:g}{unit} lies outside the training envelope [{lo:g}, {hi:g}]{unit}: the design "
                "is an extrapolation"
            )
    return out
