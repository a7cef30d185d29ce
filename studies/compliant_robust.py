"""The compliant-chart robust methods on the envelope of ``examples/paper.toml``, judged by the dense
flexible verification of the comparison's full budget (:mod:`baselines.robust`).

    python -m studies.compliant_robust [--margin 0.25] [--out results/compliant_robust.json]

Runs ``robust_design(method)`` for "compliant-chart" and "compliant-chart-slsqp" (and "envelope-chart-slsqp",
the rigid chart's physical margin, for comparison) and verifies each design with
:func:`clearance_env.robust.verify.verify_design` at the full budget (the dense verification of the design
command: resolution factor 1, 2 x 2 clearance and stiffness extremes, 8-24 revolutions, flexible links).
"""

from __future__ import annotations

import argparse
import json
import time

from baselines.robust import BUDGETS, CONFIG, verify_kwargs
from clearance_env.robust.config import load_study
from clearance_env.robust.methods import robust_design
from clearance_env.robust.verify import verify_design

METHODS = ("compliant-chart", "compliant-chart-slsqp", "envelope-chart-slsqp")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--margin", type=float, default=None, help="chart margin (default: the method's, 0.25)")
    ap.add_argument("--out", default="results/compliant_robust.json")
    args = ap.parse_args()
    study = load_study(CONFIG)
    env, req = study.envelope, study.requirement
    verify_kw = verify_kwargs(BUDGETS["full"], study.simulation_options("flexible"))
    rows = []
    for method in METHODS:
        t0 = time.perf_counter()
        opts = {} if args.margin is None else {"margin": args.margin}
        res = robust_design(study.problem(), env, method, requirement=req, options=opts)
        t_method = time.perf_counter() - t0
        v = verify_design(study.problem(), env, res.x, req, **verify_kw)
        row = {
            "method": method,
            "x": [float(t) for t in res.x],
            "J": float(res.fun),
            "method_success": bool(res.success),
            "message": str(res.message),
            "chart_margin": float(res.worst_margin),
            "active_point": res.active_point,
            "chart_evaluations": int(res.simulator_calls.get("chart", 0)),
            "wall_time_s": round(t_method, 2),
            "verification_passed": bool(v.passed),
            "worst_min_force_ratio": float(v.worst_min_force_ratio),
            "worst_point": v.worst_point.as_dict(),
            "verification_wall_time_s": round(float(v.wall_time_s), 1),
        }
        rows.append(row)
        print(
            f"{method:24s} x={[round(t, 4) for t in row['x']]} J={row['J']:.4e} "
            f"success={row['method_success']} "
            f"chart margin={row['chart_margin']:.4f} verification passed={row['verification_passed']} "
            f"worst ratio={row['worst_min_force_ratio']:.3f} ({row['wall_time_s']} s + "
            f"{row['verification_wall_time_s']} s)",
            flush=True,
        )
    with open(args.out, "w") as fh:
        json.dump({"requirement": req.min_force_ratio, "rows": rows}, fh, indent=1)
        fh.write("\n")


if __name__ == "__main__":
    main()
