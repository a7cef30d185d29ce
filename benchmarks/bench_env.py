"""Floors: env steps per second per fidelity (rigid >= 20, chart >= 200, flexible >= 3), and with
SB3's SubprocVecEnv(2). The harness reports seconds per step; steps/s = 1 / median."""

from __future__ import annotations

import numpy as np

from clearance_env.flexible import FlexibleLinks

from .harness import Case


def _stepper(fidelity: str, refine: bool = False, **options: object):  # type: ignore[no-untyped-def]
    import gymnasium as gym

    import clearance_env  # noqa: F401

    kw = {"simulation_options": options} if options else {}
    env = gym.make(
        "SliderCrankClearanceRefine-v1" if refine else "SliderCrankClearance-v1", fidelity=fidelity, **kw
    )
    rng = np.random.default_rng(0)
    env.reset(seed=0)

    def step() -> None:
        _, _, term, trunc, _ = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        if term or trunc:
            env.reset()

    return step


def _vec_stepper(fidelity: str, n_envs: int):  # type: ignore[no-untyped-def]
    import gymnasium as gym
    from stable_baselines3.common.vec_env import SubprocVecEnv

    def make():  # type: ignore[no-untyped-def]
        import clearance_env  # noqa: F401

        return gym.make("SliderCrankClearance-v1", fidelity=fidelity)

    vec = SubprocVecEnv([make] * n_envs)
    vec.reset()
    rng = np.random.default_rng(0)

    def step() -> None:
        vec.step(rng.uniform(-1, 1, (n_envs, 3)).astype(np.float32))

    step.close = vec.close  # type: ignore[attr-defined]
    return step


def cases() -> list[Case]:
    out = [
        Case("env step, fidelity=rigid (floor 20 steps/s)", _stepper("rigid"), floor=1 / 20, repeat=40),
        Case(
            "env step, fidelity=flexible (floor 3 steps/s)",
            _stepper("flexible"),
            floor=1 / 3,
            repeat=10,
            unit="s",
        ),
        Case(
            "env step, fidelity=flexible, links modal 3",
            _stepper("flexible", links=FlexibleLinks(modes=3)),
            floor=None,
            repeat=10,
            unit="s",
        ),
        Case("Refine env step, fidelity=rigid", _stepper("rigid", refine=True), floor=None, repeat=40),
    ]
    try:
        import clearance_env.haines.surface  # noqa: F401

        out.insert(
            0,
            Case(
                "env step, fidelity=chart (floor 200 steps/s)", _stepper("chart"), floor=1 / 200, repeat=200
            ),
        )
    except ImportError:
        pass
    try:
        for fid, rep in (("rigid", 20), ("flexible", 6)):
            out.append(
                Case(
                    f"SubprocVecEnv(2) step (2 env steps), fidelity={fid}",
                    _vec_stepper(fid, 2),
                    floor=None,
                    repeat=rep,
                    unit="s" if fid == "flexible" else "ms",
                )
            )
    except ImportError:  # stable-baselines3 not installed
        pass
    return out
