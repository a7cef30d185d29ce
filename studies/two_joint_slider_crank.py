"""Clearance at the crank pin A and at the wrist pin B of the seed's slider-crank at once.

    python -m studies.two_joint_slider_crank [--revolutions 5]

Writes ``results/two_joint_slider_crank.md`` and ``.json``.

What is run. The reference scenario (100 rad/s; Kelvin-Voigt k = 1e8 N/m, zeta = 0.1 with each joint's own
cycle-mean M0; no friction) on the original mechanism and the seed's margin-1.4 design (Table 2), from the centred
start, the first revolution discarded: clearance 50 um at A alone (the single-joint simulator, B ideal), at B alone
(A ideal), and at A and B together (:func:`clearance_env.rigid_multi.simulate_rigid_multi`). Per joint: losses per
steady revolution, free-flight fraction, peak contact force, the crank angles of the losses.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

from clearance_env import preset
from clearance_env.params import REFERENCE_DESIGNS
from clearance_env.rigid_multi import simulate_rigid_multi

RESULTS = Path(__file__).resolve().parent.parent / "results"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--revolutions", type=float, default=5.0)
    args = parser.parse_args(argv)
    rows = []
    for design in ("original", "margin-1.4"):
        sc = dataclasses.replace(preset("paper"), counterweight=REFERENCE_DESIGNS[design])
        a = sc.joint
        b = dataclasses.replace(a, name="B")
        for label, joints in (("A", (a,)), ("B", (b,)), ("A+B", (a, b))):
            wall = time.perf_counter()
            res = simulate_rigid_multi(sc, joints, revolutions=args.revolutions, transient_revolutions=1.0)
            wall = time.perf_counter() - wall
            for name, st in res.joints.items():
                rows.append(
                    {
                        "design": design,
                        "clearance at": label,
                        "joint": name,
                        "status": res.status,
                        "losses per revolution": st.loss_events_per_rev,
                        "losses in each revolution": list(st.losses_per_revolution),
                        "free-flight fraction": st.free_flight_fraction,
                        "peak force [N]": st.max_contact_force,
                        "loss angles [deg]": [round(x, 1) for x in st.loss_crank_angles_deg],
                        "wall [s]": wall,
                    }
                )
                print(rows[-1], flush=True)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "two_joint_slider_crank.json").write_text(json.dumps(rows, indent=1))
    lines = [
        "# Clearance at A and B of the seed's slider-crank",
        "",
        f"`python -m studies.two_joint_slider_crank --revolutions {args.revolutions:g}` (50 um at each clearance "
        "joint, k = 1e8 N/m, zeta = 0.1, 100 rad/s, first revolution discarded).",
        "",
        "| design | clearance at | joint | losses / rev | per revolution | free flight | peak force [N] | "
        "loss angles [deg] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['design']} | {r['clearance at']} | {r['joint']} | {r['losses per revolution']:.2f} | "
            f"{r['losses in each revolution']} | {r['free-flight fraction']:.4f} | {r['peak force [N]']:.0f} | "
            f"{', '.join(f'{x:.1f}' for x in r['loss angles [deg]'])} |"
        )
    (RESULTS / "two_joint_slider_crank.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
