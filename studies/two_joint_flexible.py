"""Clearance at the crank pin A and the wrist pin B of the seed's slider-crank with flexible links.

    python -m studies.two_joint_flexible [--revolutions 4]

Writes ``results/two_joint_flexible.md`` and ``.json``.

What is run. The reference scenario (100 rad/s; Kelvin-Voigt k = 1e8 N/m, zeta = 0.1 with each joint's own cycle-mean
M0; no friction; 50 um at each clearance joint) on the original mechanism and the seed's margin-1.4 design (Table 2),
from the centred, undeformed start, the first revolution discarded: clearance at A and B together and at B alone (A
ideal), with rigid links (:func:`clearance_env.rigid_multi.simulate_rigid_multi`) and with the flexible model of
:func:`clearance_env.flexible_multi.simulate_flexible_multi` (2 + 4 elements, 2 % structural damping) for steel
(E = 207 GPa) and stiffer links (E x 10 ... x 1e4, the approach to the rigid limit). Per joint: losses per steady
revolution, free-flight fraction, peak and minimum contact force, the first loss angles.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

from clearance_env import preset
from clearance_env.flexible import FlexibleLinks
from clearance_env.flexible_multi import simulate_flexible_multi
from clearance_env.params import REFERENCE_DESIGNS
from clearance_env.rigid_multi import simulate_rigid_multi

RESULTS = Path(__file__).resolve().parent.parent / "results"
STEEL = 207e9
STIFFNESS_FACTORS = (1.0, 10.0, 100.0, 1e3, 1e4)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--revolutions", type=float, default=4.0)
    args = parser.parse_args(argv)
    rows = []
    for design in ("original", "margin-1.4"):
        sc = dataclasses.replace(preset("paper"), counterweight=REFERENCE_DESIGNS[design])
        a = sc.joint
        b = dataclasses.replace(a, name="B")
        for label, joints in (("A+B", (a, b)), ("B", (b,))):
            runs = [("rigid", None)] + [(f"E x {f:g}", f) for f in STIFFNESS_FACTORS]
            for links, factor in runs:
                wall = time.perf_counter()
                if factor is None:
                    res = simulate_rigid_multi(sc, joints, revolutions=args.revolutions)
                else:
                    res = simulate_flexible_multi(
                        sc,
                        joints,
                        revolutions=args.revolutions,
                        links=FlexibleLinks(youngs_modulus=STEEL * factor),
                    )
                wall = time.perf_counter() - wall
                for name, st in res.joints.items():
                    rows.append(
                        {
                            "design": design,
                            "clearance at": label,
                            "links": links,
                            "joint": name,
                            "status": res.status,
                            "losses per revolution": st.loss_events_per_rev,
                            "losses in each revolution": list(st.losses_per_revolution),
                            "free-flight fraction": st.free_flight_fraction,
                            "peak force [N]": st.max_contact_force,
                            "minimum force [N]": st.min_contact_force,
                            "loss angles [deg]": [round(x, 1) for x in st.loss_crank_angles_deg],
                            "wall [s]": wall,
                        }
                    )
                    print(rows[-1], flush=True)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "two_joint_flexible.json").write_text(json.dumps(rows, indent=1))
    lines = [
        "# Clearance at A and B of the seed's slider-crank, flexible links",
        "",
        f"`python -m studies.two_joint_flexible --revolutions {args.revolutions:g}` (50 um at each clearance "
        "joint, k = 1e8 N/m, zeta = 0.1, 100 rad/s, first revolution discarded; links: rigid, or flexible with "
        "Young's modulus E x factor of steel).",
        "",
        "| design | clearance at | links | joint | losses / rev | per revolution | free flight | peak force [N] | "
        "min. force [N] | first loss angles [deg] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        first = r["loss angles [deg]"][:8]
        lines.append(
            f"| {r['design']} | {r['clearance at']} | {r['links']} | {r['joint']} | "
            f"{r['losses per revolution']:.2f} | {r['losses in each revolution']} | "
            f"{r['free-flight fraction']:.5f} | {r['peak force [N]']:.1f} | {r['minimum force [N]']:.1f} | "
            f"{', '.join(f'{x:.1f}' for x in first)} |"
        )
    (RESULTS / "two_joint_flexible.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
