"""Flypasts and Haines' parameters at every revolute joint of the two shipped mechanisms, both charts' predictions.

    python -m studies.any_joint_flypasts [--simulate] [--out results/any_joint_flypasts]

The slider-crank of the reference scenario (``preset("paper")``, original design) at O2, A and B, and the
four-bar of ``examples/four_bar.toml`` (``FourBar()`` defaults, 100 rad/s, e = 50 um, Kelvin-Voigt k = 1e8 N/m,
damping ratio 0.1, no counterweight) at O2, A, B and O4. For each flypast: the crank angle, R_u*, Rdot_v*, M0,
h1-h3, the rigid chart's threshold, margin and verdict, and the compliant threshold solved at the flypast
(criterion "solver"). ``--simulate`` adds the simulated flypast's verdict (the rigid simulator round each
flypast from quasi-static contact), where the rigid simulator supports the joint. Writes ``OUT.md`` and
``OUT.json``.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from clearance_env.haines.hparams import haines_parameters
from clearance_env.params import ClearanceJoint, FourBar, Scenario, preset


def cases() -> list[tuple[str, Scenario]]:
    """(label, scenario) of every revolute joint of the two mechanisms."""
    paper = preset("paper")
    out = [
        (f"slider-crank {j}", Scenario(joint=ClearanceJoint(name=j))) for j in paper.mechanism.revolute_joints
    ]
    four = FourBar()
    out += [
        (f"four-bar {j}", Scenario(mechanism=four, joint=ClearanceJoint(name=j)))
        for j in four.revolute_joints
    ]
    return out


def _simulated(sc: Scenario, ha: object, notes: set[str]) -> list[object]:
    from clearance_env.haines.flypast_simulation import simulated_flypast_criterion

    try:
        crit = simulated_flypast_criterion(sc, ha)  # type: ignore[arg-type]
    except (ValueError, NotImplementedError) as exc:
        notes.add(str(exc).split(": ", 1)[-1])
        return ["n/a"] * len(ha.flypasts)  # type: ignore[attr-defined]
    return ["loss" if f.contact_lost else ("kept" if f.success else "failed") for f in crit.flypasts]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--simulate", action="store_true", help="add the simulated flypast's verdict")
    ap.add_argument("--out", default="results/any_joint_flypasts")
    args = ap.parse_args()
    rows, records = [], []
    notes: set[str] = set()
    for label, sc in cases():
        ha = haines_parameters(sc, compliant="solver")
        sim = _simulated(sc, ha, notes) if args.simulate else [None] * len(ha.flypasts)
        for k, (fp, verdict) in enumerate(zip(ha.flypasts, sim, strict=True)):
            c = fp.compliant
            comp = "-" if c is None else ("loss" if c.contact_lost_predicted else "kept")
            crit = " (critical)" if k == ha.critical else ""
            rows.append(
                f"| {label}{crit} | {fp.crank_angle_deg:.3f} | {fp.Ru:.4g} | {fp.Rdot_v:.4g} | {fp.M0:.4g} | "
                f"{fp.h1:.4f} | {fp.h2:.2f} | {fp.h3:.4f} | {fp.h1_threshold:.4f} | {fp.margin:+.4f} | "
                f"{'loss' if fp.contact_lost_predicted else 'kept'} | "
                f"{(c.h1_threshold if c is not None else math.nan):.4f} | {comp} |"
                + ("" if verdict is None else f" {verdict} |")
            )
            records.append({"case": label, "joint": ha.joint, "critical": k == ha.critical, **fp.as_dict(),
                            "simulated_flypast": verdict})  # fmt: skip
    head = "| joint | crank [deg] | R_u* [N] | Rdot_v* [N/s] | M0 [kg] | h1 | h2 [deg] | h3 | h1* chart | margin | "
    head += "rigid chart | h1* compliant | compliant chart |" + (" simulated |" if args.simulate else "")
    sep = "|" + "---|" * (head.count("|") - 1)
    text = "\n".join([f"Flypasts at every revolute joint (`python -m studies.any_joint_flypasts"
                      f"{' --simulate' if args.simulate else ''}`)", "", head, sep, *rows, ""]
                     + [f"n/a: {n}" for n in sorted(notes)] + [""])  # fmt: skip
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".md").write_text(text)
    out.with_suffix(".json").write_text(json.dumps(records, indent=1) + "\n")
    print(text)


if __name__ == "__main__":
    main()
