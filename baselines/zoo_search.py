"""RL Baselines3 Zoo hyperparameter search for the one-step design tiers, with gamma fixed.

In a one-step episode every transition is terminal, so the discount multiplies a bootstrap that is always zero:
``gamma`` (and PPO's ``gae_lambda``) change nothing, yet the zoo's samplers tune them (``one_minus_gamma``,
``one_minus_gae_lambda``), a wasted search dimension that Optuna then "explains" with noise. This launcher wraps
the zoo's SAC, TD3 and PPO samplers so that those two are fixed (gamma 0.99, gae_lambda 0.95: any value gives
the same training) and not recorded as trial parameters, and it evaluates each trial on
:data:`EVAL_EPISODES` episodes unless told otherwise: each episode is one condition, and the zoo's default of 5
evaluation episodes is dominated by condition-to-condition spread (the evaluation protocol scores 100).

    python -m baselines.zoo_search --algo sac --env SliderCrankClearanceContextual-v1 -n 5000 \\
        --n-trials 20 --conf-file hyperparams/sac.yml -f logs

(any ``rl_zoo3.train`` option; ``--optimize`` and ``--gym-packages clearance_env`` are added.)
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

__all__ = ["EVAL_EPISODES", "FIXED", "fixed_gamma_sampler", "main"]

EVAL_EPISODES = 100
"""Evaluation episodes (conditions) per trial, unless ``--eval-episodes`` is given."""
FIXED = {"one_minus_gamma": 0.01, "one_minus_gae_lambda": 0.05}
"""Sampler parameters held fixed for the one-step tiers."""


class _FixedTrial:
    """An Optuna trial whose ``suggest_float`` returns :data:`FIXED` values for the fixed names, unrecorded."""

    def __init__(self, trial: Any) -> None:
        self._trial = trial

    def suggest_float(self, name: str, *args: Any, **kwargs: Any) -> float:
        if name in FIXED:
            return FIXED[name]
        return self._trial.suggest_float(name, *args, **kwargs)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._trial, name)


def fixed_gamma_sampler(sampler: Callable[..., dict[str, Any]]) -> Callable[..., dict[str, Any]]:
    """The zoo sampler ``sampler`` with gamma (and gae_lambda) fixed (module docstring)."""

    def sample(trial: Any, n_actions: int, n_envs: int, additional_args: dict[str, Any]) -> dict[str, Any]:
        return sampler(_FixedTrial(trial), n_actions, n_envs, additional_args)

    sample.__doc__ = f"{sampler.__name__} with {sorted(FIXED)} fixed"
    return sample


def main(argv: list[str] | None = None) -> None:
    from rl_zoo3 import hyperparams_opt
    from rl_zoo3.train import train

    for algo in ("sac", "td3", "ppo"):
        hyperparams_opt.HYPERPARAMS_SAMPLER[algo] = fixed_gamma_sampler(
            hyperparams_opt.HYPERPARAMS_SAMPLER[algo]
        )
    args = list(sys.argv[1:] if argv is None else argv)
    if "-optimize" not in args and "--optimize" not in args and "--optimize-hyperparameters" not in args:
        args.append("--optimize")
    if "--eval-episodes" not in args:
        args += ["--eval-episodes", str(EVAL_EPISODES)]
    if "--gym-packages" not in args:
        args += ["--gym-packages", "clearance_env"]
    sys.argv = ["rl_zoo3.train", *args]
    train()


if __name__ == "__main__":
    main()
