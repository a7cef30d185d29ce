"""Floor: ``clearance-env design --config examples/paper.toml`` (multi-fidelity design, the dense flexible
verification and its repair loop; the figures of ``--out`` not included) <= 5 minutes on 2 cores.

One timed run, no warm-up (the compiled kernels are cached on disk); the verification's coverage and verdict
are printed to stderr next to the time.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .harness import Case

CONFIG = Path(__file__).resolve().parents[1] / "examples" / "paper.toml"


def _design() -> object:
    from clearance_env.cli.design import _coverage_text, _method_options
    from clearance_env.robust.config import load_study
    from clearance_env.robust.methods import robust_design

    study = load_study(CONFIG)
    method = study.method
    res = robust_design(
        study.problem(),
        study.envelope,
        method,
        budget=study.budget,
        seed=study.seed,
        requirement=study.requirement,
        options=_method_options(study, method),
    )
    v = res.verification
    wp = v.worst_point
    print(
        f"  design m = {res.x[0]:.5f} kg, a = {res.x[1]:+.5f} m, b = {res.x[2]:+.5f} m, J = {res.fun:.4e} kg m^2; "
        f"verification {'PASSED' if v.passed else 'FAILED'}, worst ratio {v.worst_min_force_ratio:.3f} at "
        f"({wp.omega:.2f} rad/s, {wp.clearance:.3g} m, {wp.stiffness:.3g}); stages "
        + ", ".join(s["stage"] for s in res.stages),
        file=sys.stderr,
    )
    print(_coverage_text(v.coverage), file=sys.stderr, flush=True)
    return res


def cases() -> list[Case]:
    return [
        Case(
            "design command, examples/paper.toml, dense verification",
            _design,
            floor=300.0,
            repeat=1,
            unit="s",
            warmup=False,
        )
    ]
