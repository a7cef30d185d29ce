"""The Kelvin-Voigt compliant threshold at large Pi: the rigid limit plus its Pi^-2 tail against direct solves.

    python -m studies.compliant_large_pi [--points 24] [--seed 0] [--pi 600 1200]

Random (h3, h2, zeta) with h3 in [0, 0.95], h2 in [-180, 180) deg, zeta in [0, 0.3] (the shipped compliant
chart's ranges). At each point: the threshold solved directly at ``PI_DIRECT_MAX`` (300) and at every ``--pi``
(``h1_threshold_compliant(..., rigid_tail=False)``), the rigid threshold, and the tail
``h1*_rigid + (h1*(300) - h1*_rigid) (300 / Pi)^2`` that ``h1_threshold_compliant`` returns above 300. Writes
``results/compliant_large_pi.json`` (every point) and prints the largest error of the tail, absolute and
relative to the direct threshold, and the largest deviation of the rigid limit alone.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from clearance_env.haines.compliant import PI_DIRECT_MAX, CompliantContact, h1_threshold_compliant
from clearance_env.haines.flypast import h1_threshold


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=24)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--pi", type=float, nargs="+", default=[600.0, 1200.0])
    ap.add_argument("--out", default="results/compliant_large_pi.json")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    rows = []
    t0 = time.perf_counter()
    for i in range(args.points):
        h3, h2, zeta = (
            float(rng.uniform(0.0, 0.95)),
            float(rng.uniform(-180.0, 180.0)),
            float(rng.uniform(0, 0.3)),
        )
        rigid = h1_threshold(h3, h2)
        at_max = h1_threshold_compliant(
            h3, h2, CompliantContact(pi=PI_DIRECT_MAX, zeta=zeta), rigid_tail=False
        )
        row = {
            "h3": h3,
            "h2": h2,
            "zeta": zeta,
            "h1_rigid": rigid.h1_threshold if rigid.success else None,
            "h1_at_pi_direct_max": at_max.h1_threshold if at_max.success else None,
            "by_pi": [],
        }
        for pi in args.pi:
            ct = CompliantContact(pi=pi, zeta=zeta)
            direct = h1_threshold_compliant(h3, h2, ct, rigid_tail=False)
            tail = h1_threshold_compliant(h3, h2, ct)
            row["by_pi"].append(
                {
                    "pi": pi,
                    "direct": direct.h1_threshold if direct.success else None,
                    "tail": tail.h1_threshold if tail.success else None,
                    "direct_message": direct.message,
                    "tail_message": tail.message,
                }
            )
        rows.append(row)
        print(f"{i + 1}/{args.points} h3={h3:.3f} h2={h2:.1f} zeta={zeta:.3f}: {row['by_pi']}", flush=True)
    ok = [(r, b) for r in rows for b in r["by_pi"] if b["direct"] is not None and b["tail"] is not None]
    tail_abs = [abs(b["tail"] - b["direct"]) for _, b in ok]
    tail_rel = [abs(b["tail"] / b["direct"] - 1.0) for _, b in ok]
    rigid_rel = [abs(r["h1_rigid"] / b["direct"] - 1.0) for r, b in ok if r["h1_rigid"] is not None]
    summary = {
        "points": args.points,
        "seed": args.seed,
        "pi": args.pi,
        "pi_direct_max": PI_DIRECT_MAX,
        "compared": len(ok),
        "failed": args.points * len(args.pi) - len(ok),
        "tail_max_abs_error": max(tail_abs),
        "tail_max_rel_error": max(tail_rel),
        "rigid_alone_max_rel_deviation": max(rigid_rel),
        "wall_seconds": round(time.perf_counter() - t0, 1),
    }
    with open(args.out, "w") as fh:
        json.dump({"summary": summary, "rows": rows}, fh, indent=1)
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
