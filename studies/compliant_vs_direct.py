"""Rigid chart, compliant flypast and compliant chart against a direct single-flypast simulation.

    python -m studies.compliant_vs_direct [--designs 150] [--seed 7]

Random counterweights in the default design bounds at the reference scenario (k = 1e8 N/m, zeta = 0.1,
omega = 100 rad/s, e = 50 um). For every flypast of the revolution: the direct simulation of the exact
2-DOF mechanism over tau in [-15, 25] (cut half way to the neighbouring flypasts) from quasi-static
contact (SciPy, :func:`clearance_env.haines.direct_flypast.mechanism_flypast_loss`), the rigid chart's prediction
(physical margin < 0), the compliant flypast problem solved directly (indicator <= 0) and the shipped
compliant chart (surface physical margin < 0). A design loses contact if any flypast does.
Prints agreement rates, the confusion counts and the disagreements.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from clearance_env.contact import cycle_mean_inertia, resolve_contact
from clearance_env.design import DesignBounds
from clearance_env.haines.compliant import compliant_indicator, contact_groups
from clearance_env.haines.compliant_chart import shipped_compliant_surface
from clearance_env.haines.direct_flypast import mechanism_flypast_loss
from clearance_env.haines.hparams import haines_parameters
from clearance_env.params import preset


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--designs", type=int, default=150)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--out", default="results/compliant_vs_direct.json")
    args = ap.parse_args()
    bounds = DesignBounds()
    rng = np.random.default_rng(args.seed)
    surface = shipped_compliant_surface()
    base = preset()
    rows = []
    t0 = time.perf_counter()
    for _ in range(args.designs):
        m, a, b = bounds.from_unit(rng.uniform(-1.0, 1.0, 3))
        sc = base.with_design(float(m), float(a), float(b))
        m_eff = cycle_mean_inertia(sc)
        rc = resolve_contact(sc.joint.contact, sc.clearance, m_eff)
        fps = haines_parameters(sc).flypasts
        for k, f in enumerate(fps):
            ct = contact_groups(f, rc)
            # window [-15, 25] T, cut at half way to the neighbouring flypasts (their own problems)
            gaps = [
                ((g.crank_angle - f.crank_angle) % (2 * np.pi)) / sc.omega / f.time_scale
                for g in fps
                if g is not f
            ]
            after = min([25.0] + [0.5 * x for x in gaps])
            before = min([15.0] + [0.5 * (2 * np.pi / sc.omega / f.time_scale - x) for x in gaps])
            sim_lost, tau_loss = mechanism_flypast_loss(
                sc, f.crank_angle, f.time_scale, m_eff, tau_start=before, tau_end=after
            )
            run = compliant_indicator(f.h1, f.h2, f.h3, ct)
            in_table = (
                f.h3 <= surface.h3_nodes[-1]
                and ct.pi >= surface.pi_nodes[0]
                and ct.zeta <= surface.zeta_nodes[-1]
            )
            chart_pm = (
                float(surface.physical_margin(f.h1, f.h2, f.h3, ct.pi, ct.zeta)) if in_table else float("nan")
            )
            rows.append({
                "design": [float(m), float(a), float(b)], "flypast": k, "h1": f.h1, "h2": f.h2, "h3": f.h3,
                "pi": ct.pi, "zeta": ct.zeta, "sim_lost": bool(sim_lost), "sim_tau_loss": tau_loss,
                "window": [before, after], "rigid_pm": f.physical_margin,
                "compliant_indicator": run.indicator, "compliant_tau_loss": run.tau_first_loss,
                "chart_pm": chart_pm,
            })  # fmt: skip
    wall = time.perf_counter() - t0
    by_design: dict[tuple[float, ...], dict[str, bool]] = {}
    for r in rows:
        d = by_design.setdefault(
            tuple(r["design"]), {"sim": False, "rigid": False, "compliant": False, "chart": False}
        )
        d["sim"] |= r["sim_lost"]
        d["rigid"] |= r["rigid_pm"] < 0.0
        d["compliant"] |= r["compliant_indicator"] <= 0.0
        d["chart"] |= bool(r["chart_pm"] < 0.0) or bool(np.isnan(r["chart_pm"]))
    print(f"{len(by_design)} designs, {len(rows)} flypasts, {wall:.0f} s")
    pis = np.array([r["pi"] for r in rows])
    zs = np.array([r["zeta"] for r in rows])
    print(f"Pi range {pis.min():.2f}..{pis.max():.2f}, zeta range {zs.min():.3f}..{zs.max():.3f}")
    summary = {}
    for name in ("rigid", "compliant", "chart"):
        tp = sum(d["sim"] and d[name] for d in by_design.values())
        tn = sum((not d["sim"]) and (not d[name]) for d in by_design.values())
        fp = sum((not d["sim"]) and d[name] for d in by_design.values())
        fn = sum(d["sim"] and (not d[name]) for d in by_design.values())
        acc = (tp + tn) / len(by_design)
        summary[name] = {
            "agreement": acc,
            "lost_both": tp,
            "kept_both": tn,
            "false_loss": fp,
            "missed_loss": fn,
        }
        print(f"{name:9s}: agreement {acc:.1%}  (lost/lost {tp}, kept/kept {tn}, ", end="")
        print(f"predicts loss but kept {fp}, misses a loss {fn})")
    flagged = [r for r in rows if (r["compliant_indicator"] <= 0.0) != r["sim_lost"]]
    print(f"compliant-flypast disagreements at flypast level: {len(flagged)}")
    for r in flagged[:20]:
        print({k: (round(v, 4) if isinstance(v, float) else v) for k, v in r.items() if k != "design"})
    with open(args.out, "w") as fh:
        json.dump({"summary": summary, "rows": rows, "wall_seconds": wall}, fh, indent=1)


if __name__ == "__main__":
    main()
