"""Report only: the dense flexible verification of the committed paper design (``clearance-env design --config
examples/paper.toml --verify-design m,a,b`` with the design of ``results/design_paper/design.json``), every point
started cold (centred, undeformed; the default) against warm starts along omega, in one worker process.

One timed run each, no warm-up (the compiled kernels are cached on disk); the verdict, worst point and the
revolutions simulated are printed to stderr next to the time. The warm row's ratio is over the cold row.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .harness import Case

CONFIG = Path(__file__).resolve().parents[1] / "examples" / "paper.toml"
DESIGN = (0.16102058819649565, -0.12656411807764184, -0.03706761259979287)
"""The design of results/design_paper/design.json."""
COLD = "verification of the paper design, cold starts, 1 worker"


def _verify(warm: bool) -> object:
    from clearance_env.robust.config import load_study
    from clearance_env.robust.verify import verify_design

    study = load_study(CONFIG)
    opts = {**study.verify_options(), "workers": 1, "warm_start": warm}
    v = verify_design(study.problem(), study.envelope, DESIGN, study.requirement, **opts)
    rv, wp = v.coverage["revolutions"], v.worst_point
    print(
        f"  {'warm' if warm else 'cold'}: {'PASSED' if v.passed else 'FAILED'}, worst ratio "
        f"{v.worst_min_force_ratio:.4f} at ({wp.omega:.3f} rad/s, {wp.clearance:.3g} m, {wp.stiffness:.3g}); "
        f"{v.coverage['points']} points, {rv['simulated']} revolutions simulated, {rv['warm_started']} warm-started",
        file=sys.stderr,
        flush=True,
    )
    return v


def cases() -> list[Case]:
    return [
        Case(COLD, lambda: _verify(False), repeat=1, unit="s", warmup=False),
        Case(
            "verification of the paper design, warm starts, 1 worker",
            lambda: _verify(True),
            repeat=1,
            unit="s",
            warmup=False,
            baseline=COLD,
        ),
    ]
