"""Batched vector env against Gymnasium's SyncVectorEnv (same-step autoreset) at 8 envs; the cost of one rigid
evaluation around its kernel. The harness reports seconds per call; one call is one step of 8 design trials.

Floors: the batched env makes >= 3 times the trials per second of SyncVectorEnv, for the chart and the rigid
fidelities (the floor below is the sync median / 3, measured in the same run); and it is never slower than
SyncVectorEnv (ratio of the step times <= 1, the two timed alternately), measured as the machine is and with an
artificial load, one process spinning on one core (:func:`benchmarks.harness.busy_core`).
"""

from __future__ import annotations

import numpy as np

from .harness import Case, busy_core, measure

N_ENVS = 8


def _vector(fidelity: str, mode: str):  # type: ignore[no-untyped-def]
    import gymnasium as gym
    from gymnasium.vector import AutoresetMode

    import clearance_env  # noqa: F401

    kw = {"vector_kwargs": {"autoreset_mode": AutoresetMode.SAME_STEP}} if mode == "sync" else {}
    venv = gym.make_vec(
        "SliderCrankClearanceContextual-v1", num_envs=N_ENVS, vectorization_mode=mode, fidelity=fidelity, **kw
    )
    venv.reset(seed=0)
    rng = np.random.default_rng(0)

    def step() -> None:
        venv.step(rng.uniform(-1, 1, (N_ENVS, 3)).astype(np.float32))

    return step


def _rigid_evaluation():  # type: ignore[no-untyped-def]
    from clearance_env.design import CounterweightProblem

    p = CounterweightProblem(fidelity="rigid", objective="mass-and-inertia")
    x = np.array([0.08, -0.09, 0.02])
    return lambda: p.evaluate_batch(x[None])


def _rigid_kernel():  # type: ignore[no-untyped-def]
    from clearance_env.params import preset
    from clearance_env.rigid import simulate_rigid_batch

    sc = preset("paper").with_design(0.08, -0.09, 0.02)
    return lambda: simulate_rigid_batch([sc])


def _old_rigid_evaluation():  # type: ignore[no-untyped-def]
    """The path of the previous release: the full simulation with time histories, then the design's analysis."""
    from clearance_env.design import CounterweightProblem

    p = CounterweightProblem(fidelity="rigid", objective="mass-and-inertia")
    x = np.array([0.08, -0.09, 0.02])
    return lambda: p.evaluate(x)


def cases() -> list[Case]:
    out = []
    for fid in ("chart", "rigid"):
        sync = Case(f"SyncVectorEnv({N_ENVS}) step, fidelity={fid}", _vector(fid, "sync"), repeat=10)
        t = measure(sync)
        out.append(sync)
        out.append(
            Case(
                f"batched vector env({N_ENVS}) step, fidelity={fid} (floor: sync / 3)",
                _vector(fid, "vector_entry_point"),
                floor=t.median / 3.0,
                repeat=10,
            )
        )
    for fid in ("chart", "rigid"):
        for loaded in (False, True):
            out.append(
                Case(
                    f"batched / sync step, fidelity={fid}" + (", one core busy" if loaded else ""),
                    _vector(fid, "vector_entry_point"),
                    repeat=10,
                    reference=_vector(fid, "sync"),
                    ratio_floor=1.0,
                    setting=busy_core if loaded else None,
                )
            )
    out += [
        Case(
            "rigid design evaluation, full simulation + h-parameters (evaluate)",
            _old_rigid_evaluation(),
            repeat=20,
        ),
        Case(
            "rigid design evaluation, statistics only (evaluate_batch of 1)", _rigid_evaluation(), repeat=20
        ),
        Case("rigid statistics kernel alone (simulate_rigid_batch of 1)", _rigid_kernel(), repeat=20),
    ]
    return out
