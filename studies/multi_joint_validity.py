"""Per-joint Haines prediction against steady running with clearance at several joints at once.

    python -m studies.multi_joint_validity [--designs N] [--four-bar-designs N] [--seed S] [--workers W]

Writes ``results/multi_joint_validity.md`` and ``.json`` (``--out`` changes the stem); ``--rows F.jsonl`` keeps
the rows as they finish, and a rerun with the same file resumes (or, with more designs, extends: the first designs
of a seed's stream do not depend on how many are drawn).

Cost. Median per design, two workers on two cores shared with other jobs: 2.4 s for the slider-crank (predictions
0.35 s, single-joint runs 0.9 s, the A+B run 1.1 s), 4.8 s for the four-bar (predictions 0.85 s, single-joint runs
1.6 s, A+B 0.9 s, A+B+O4 1.4 s). The default (500 slider-crank and 200 four-bar designs) took 19 min; the results
file holds ``--four-bar-designs 500`` (32 min in all).

What is run. Random coupler counterweights ``(m, a, b)``, uniform in the design box (slider-crank:
:meth:`clearance_env.robust.mechanism_file.CounterweightSpace.coupler`, the defaults of
:class:`clearance_env.design.DesignBounds`; four-bar: the box of ``examples/four_bar.toml``, the same bounds), one
seeded stream per mechanism. Reference conditions: 50 um at every clearance joint, Kelvin-Voigt k = 1e8 N/m,
zeta = 0.1 (each joint its own cycle-mean M0), no friction, 100 rad/s (the four-bar file's mechanism at the
reference point, not its envelope). Cases: slider-crank with clearance at A and B (``preset("paper")``); four-bar
at A and B, and at A, B and O4.

For every design:

* prediction: :func:`clearance_env.haines.per_joint.joint_predictions` at each joint (other joints ideal), rigid
  chart and compliant chart (criterion ``"solver"``, the default of ``clearance-env hparams``);
* alone: the single-joint rigid simulation of each joint (the other joints ideal: what the theory models);
* together: the rigid multi-joint simulation of the case
  (:func:`clearance_env.rigid_multi.simulate_rigid_multi`), from the centred start, ``--revolutions`` in all, the
  first discarded; contact at a joint is *lost* when a loss event occurs in the steady window.

Statistics (per case, per joint, per chart): the confusion table of the per-joint prediction against the joint's
verdict in the multi-joint run (``missed``: predicted safe, lost; ``false_alarm``: predicted loss, kept), the same
against the joint's single-joint run (the chart's own error), and the **induced losses**: designs where the joint
keeps contact alone but loses it with the other joints' clearance present. The mechanism-level rows treat a
design as predicted safe when every joint is, and as lost when any joint loses contact. Designs whose prediction
or any simulation failed are left out and counted.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import replace
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from clearance_env.haines.per_joint import joint_predictions
from clearance_env.haines.validity import confusion
from clearance_env.params import Scenario, preset
from clearance_env.rigid_multi import simulate_rigid_multi
from clearance_env.robust.mechanism_file import CounterweightSpace

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "results"
FOUR_BAR_FILE = ROOT / "examples" / "four_bar.toml"

CASES: dict[str, tuple[tuple[str, ...], ...]] = {
    "slider-crank": (("A", "B"),),
    "four-bar": (("A", "B"), ("A", "B", "O4")),
}
"""The clearance joints of each case, per mechanism."""
CHARTS = ("rigid", "compliant")
"""The per-joint predictions compared (keys ``rigid_loss``, ``compliant_loss`` of a row's prediction)."""
COMPLIANT = "solver"
"""Compliant criterion of the study."""
REVOLUTIONS = 3.0
"""Revolutions of every run, the first discarded (at k = 1e8 N/m a loss repeats every steady revolution:
:mod:`clearance_env.haines.validity`)."""
FOUR_BAR_DESIGNS = 200
"""Default four-bar designs (the study's default run within about 20 min on two shared cores)."""


@cache
def mechanism(name: str) -> tuple[Scenario, CounterweightSpace]:
    """Reference scenario (clearance at A; the other joints get copies of its joint) and design box."""
    if name == "slider-crank":
        return preset("paper"), CounterweightSpace.coupler()
    if name == "four-bar":
        from clearance_env.robust.config import load_study

        study = load_study(FOUR_BAR_FILE)
        return replace(preset("paper"), mechanism=study.scenario.mechanism), study.design_space
    raise ValueError(f"mechanism = {name!r} must be one of {sorted(CASES)}")


def sample_designs(space: CounterweightSpace, n: int, seed: int) -> np.ndarray:
    """``n`` design vectors uniform in the box of ``space``, ``(n, space.size)``, from ``default_rng(seed)``."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"n = {n!r} designs must be an integer >= 1")
    rng = np.random.default_rng(seed)
    return rng.uniform(space.lower, space.upper, size=(n, space.size))


def case_label(joints: tuple[str, ...]) -> str:
    return "+".join(joints)


def _joint_names(mech: str) -> tuple[str, ...]:
    seen: dict[str, None] = {}
    for case in CASES[mech]:
        seen.update(dict.fromkeys(case))
    return tuple(seen)


def _stats(st: Any) -> dict[str, Any]:
    return {
        "lost": bool(st.loss_events_per_rev > 0),
        "losses_per_rev": float(st.loss_events_per_rev),
        "contact_margin": float(st.contact_margin) if math.isfinite(st.contact_margin) else None,
        "free_flight": float(st.free_flight_fraction),
        "max_force": float(st.max_contact_force),
    }


def design_task(task: dict[str, Any]) -> dict[str, Any]:
    """Prediction, single-joint runs and multi-joint runs of one design of one mechanism (a sweep function)."""
    base, space = mechanism(task["mechanism"])
    sc = space.scenario_for(base, task["design"])
    names = _joint_names(task["mechanism"])
    joints = {n: replace(base.joint, name=n) for n in names}
    runs = {"revolutions": float(task["revolutions"]), "transient_revolutions": 1.0}
    wall: dict[str, float] = {}
    prediction: dict[str, Any] = {}
    for n in names:
        t0 = time.perf_counter()
        try:
            p = joint_predictions(sc, (joints[n],), compliant=task["compliant"])[n]
            prediction[n] = {
                "rigid_loss": p.rigid_loss,
                "rigid_margin": p.to_dict()["rigid_margin"],
                "compliant_loss": p.compliant_loss,
                "compliant_margin": p.to_dict()["compliant_margin"],
                "flypasts_deg": [round(f.crank_angle_deg, 3) for f in p.flypasts],
            }
        except ValueError as exc:
            prediction[n] = {"error": str(exc)}
        wall[f"predict {n}"] = time.perf_counter() - t0
    alone: dict[str, Any] = {}
    for n in names:
        t0 = time.perf_counter()
        res = simulate_rigid_multi(sc, (joints[n],), **runs)
        wall[f"alone {n}"] = time.perf_counter() - t0
        alone[n] = {"status": res.status, "message": res.message, **_stats(res.joints[n])}
    together: dict[str, Any] = {}
    for case in CASES[task["mechanism"]]:
        t0 = time.perf_counter()
        res = simulate_rigid_multi(sc, tuple(joints[n] for n in case), **runs)
        wall[case_label(case)] = time.perf_counter() - t0
        together[case_label(case)] = {
            "status": res.status,
            "message": res.message,
            "joints": {n: _stats(res.joints[n]) for n in case},
        }
    return {
        "mechanism": task["mechanism"],
        "design": list(task["design"]),
        "prediction": prediction,
        "alone": alone,
        "together": together,
        "wall": wall,
    }


def tasks(mech: str, n: int, seed: int, revolutions: float) -> list[dict[str, Any]]:
    """One task per design of ``mech`` (designs from :func:`sample_designs`)."""
    _base, space = mechanism(mech)
    return [
        {"mechanism": mech, "design": x.tolist(), "revolutions": float(revolutions), "compliant": COMPLIANT}
        for x in sample_designs(space, n, seed)
    ]


def _valid(row: dict[str, Any], case: tuple[str, ...]) -> bool:
    ok = row["together"][case_label(case)]["status"] == 0
    ok &= all(row["alone"][n]["status"] == 0 for n in case)
    return bool(ok and all("error" not in row["prediction"][n] for n in case))


def joint_statistics(
    predicted: np.ndarray,
    alone_lost: np.ndarray,
    together_lost: np.ndarray,
    others_alone_lost: np.ndarray | None = None,
) -> dict[str, Any]:
    """Statistics of one joint and one chart from three boolean arrays over the designs (True: contact lost).

    ``vs_together``: the prediction against the multi-joint run; ``vs_alone``: against the joint's single-joint
    run; ``induced``: designs kept alone but lost together (``of_kept_alone``: their share of the designs kept
    alone), ``induced_predicted_safe``: of those, the ones the chart also called safe (the losses a per-joint
    chart misses because another joint rattles), and ``recovered``: lost alone but kept together.
    """
    p = np.asarray(predicted, dtype=bool)
    a = np.asarray(alone_lost, dtype=bool)
    t = np.asarray(together_lost, dtype=bool)
    if not p.shape == a.shape == t.shape or p.ndim != 1:
        raise ValueError(
            f"predicted, alone_lost, together_lost shapes {p.shape}, {a.shape}, {t.shape} must agree"
        )
    kept_alone = int(np.sum(~a))
    induced = int(np.sum(~a & t))
    out: dict[str, Any] = {
        "vs_together": confusion(p, t),
        "vs_alone": confusion(p, a),
        "alone_vs_together": confusion(a, t),
        "kept_alone": kept_alone,
        "induced": induced,
        "of_kept_alone": induced / kept_alone if kept_alone else None,
        "induced_predicted_safe": int(np.sum(~p & ~a & t)),
        "recovered": int(np.sum(a & ~t)),
    }
    if others_alone_lost is not None:
        o = np.asarray(others_alone_lost, dtype=bool)
        if o.shape != p.shape:
            raise ValueError(f"others_alone_lost shape {o.shape} must be {p.shape}")
        out["others_kept"] = int(np.sum(~a & ~o))
        out["induced_others_kept"] = int(np.sum(~a & ~o & t))
        out["others_lost"] = int(np.sum(~a & o))
        out["induced_others_lost"] = int(np.sum(~a & o & t))
    return out


def summarize(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Per mechanism and case: per joint and chart :func:`joint_statistics`, and the mechanism-level rows."""
    out: dict[str, Any] = {}
    for mech, cases in CASES.items():
        mrows = [r for r in rows if r["mechanism"] == mech]
        if not mrows:
            continue
        for case in cases:
            label = case_label(case)
            good = [r for r in mrows if _valid(r, case)]
            entry: dict[str, Any] = {
                "designs": len(mrows),
                "used": len(good),
                "left_out": len(mrows) - len(good),
            }
            together = {n: np.array([r["together"][label]["joints"][n]["lost"] for r in good]) for n in case}
            alone = {n: np.array([r["alone"][n]["lost"] for r in good]) for n in case}
            joints: dict[str, Any] = {}
            for n in case:
                others = np.logical_or.reduce([alone[o] for o in case if o != n])
                joints[n] = {
                    chart: joint_statistics(
                        np.array([r["prediction"][n][f"{chart}_loss"] for r in good]),
                        alone[n],
                        together[n],
                        others,
                    )
                    for chart in CHARTS
                }
            entry["joints"] = joints
            any_together = np.logical_or.reduce([together[n] for n in case])
            any_alone = np.logical_or.reduce([alone[n] for n in case])
            entry["mechanism"] = {
                chart: joint_statistics(
                    np.logical_or.reduce(
                        [np.array([r["prediction"][n][f"{chart}_loss"] for r in good]) for n in case]
                    ),
                    any_alone,
                    any_together,
                )
                for chart in CHARTS
            }
            out[f"{mech} {label}"] = entry
    return out


def _timing(rows: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Median wall time of each run kind per mechanism [s]."""
    out: dict[str, dict[str, float]] = {}
    for mech in CASES:
        mrows = [r for r in rows if r["mechanism"] == mech]
        if mrows:
            keys = mrows[0]["wall"].keys()
            out[mech] = {k: float(np.median([r["wall"][k] for r in mrows])) for k in keys}
            out[mech]["total per design"] = float(np.median([sum(r["wall"].values()) for r in mrows]))
    return out


def _pct(x: float | None) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{100 * x:.1f} %"


def report(summary: dict[str, Any], meta: dict[str, Any], timing: dict[str, dict[str, float]]) -> str:
    """The Markdown report."""
    cmd = meta["command"]
    lines = [
        "# Per-joint Haines prediction against clearance at several joints",
        "",
        f"`{cmd}` (seed {meta['seed']}; 50 um at every clearance joint, Kelvin-Voigt k = 1e8 N/m, zeta = 0.1, "
        f"100 rad/s; {meta['revolutions']:g} revolutions from the centred start, the first discarded; designs "
        "uniform in the coupler counterweight box). Prediction: each joint's flypasts with the other joints "
        "ideal (`clearance_env.haines.per_joint.joint_predictions`), rigid chart and compliant chart "
        f"(criterion `{COMPLIANT}`). Truth: the rigid multi-joint simulation; alone: each joint's single-joint "
        "simulation.",
        "",
        "## Per joint",
        "",
        "Agreement, missed (predicted safe, lost) and false alarms (predicted loss, kept) of the per-joint "
        "prediction against the joint's verdict in the multi-joint run (`together`) and in its single-joint run "
        "(`alone`). Induced: designs where the joint keeps contact alone but loses it together, of the designs it "
        "keeps contact alone; split by whether every other joint of the case keeps contact in its own single-joint run "
        "(others kept) or some other joint loses it (others lost); induced, predicted safe: the induced losses the "
        "chart calls safe; recovered: designs where the joint loses contact alone but keeps it together.",
        "",
        "| case | joint | chart | designs | agree together | missed | false alarms | agree alone | missed alone "
        "| false alarms alone | kept alone | induced losses | induced, others kept | induced, others lost "
        "| induced, predicted safe | recovered |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for case, e in summary.items():
        for n, charts in e["joints"].items():
            for chart, s in charts.items():
                t, a = s["vs_together"], s["vs_alone"]
                lines.append(
                    f"| {case} | {n} | {chart} | {t['designs']} | {_pct(t['agreement'])} | {t['missed']} | "
                    f"{t['false_alarm']} | {_pct(a['agreement'])} | {a['missed']} | {a['false_alarm']} | "
                    f"{s['kept_alone']} | {s['induced']} ({_pct(s['of_kept_alone'])}) | "
                    f"{s['induced_others_kept']} / {s['others_kept']} | "
                    f"{s['induced_others_lost']} / {s['others_lost']} | {s['induced_predicted_safe']} | "
                    f"{s['recovered']} |"
                )
    lines += [
        "",
        "## Whole mechanism",
        "",
        "Predicted safe: every joint predicted safe; lost: some joint loses contact.",
        "",
        "| case | chart | designs | left out | agree together | missed | false alarms | agree alone | kept alone "
        "(all joints) | of them lost together |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for case, e in summary.items():
        for chart, s in e["mechanism"].items():
            t, a = s["vs_together"], s["vs_alone"]
            lines.append(
                f"| {case} | {chart} | {t['designs']} | {e['left_out']} | {_pct(t['agreement'])} | {t['missed']} | "
                f"{t['false_alarm']} | {_pct(a['agreement'])} | {s['kept_alone']} | "
                f"{s['induced']} ({_pct(s['of_kept_alone'])}) |"
            )
    lines += ["", "## Wall time per design (median, one process) [s]", ""]
    for mech, t in timing.items():
        lines.append(f"- {mech}: " + ", ".join(f"{k} {v:.3f}" for k, v in t.items()))
    if meta["wall_s"] is not None:
        resumed = meta.get("rows_from_checkpoint", 0)
        lines += [
            "",
            f"Wall time of the run: {meta['wall_s']:.0f} s with {meta['workers']} worker(s) on two cores shared with "
            "other jobs"
            + (f" ({resumed} designs were read from an earlier run's checkpoint)." if resumed else "."),
        ]
    lines.append("")
    return "\n".join(lines)


def run(
    designs: int,
    four_bar_designs: int,
    seed: int,
    revolutions: float,
    workers: int,
    rows_file: str | None = None,
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Rows of every design (slider-crank then four-bar) and their summary."""
    from clearance_env.sweep import run_sweep

    todo = tasks("slider-crank", designs, seed, revolutions)
    if four_bar_designs > 0:
        todo += tasks("four-bar", four_bar_designs, seed, revolutions)
    rows = run_sweep(
        design_task,
        todo,
        executor="local" if workers <= 1 else "process",
        workers=max(1, workers),
        out=rows_file,
        progress=False,
    )
    return rows, summarize(rows)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=500, help="slider-crank designs (default 500)")
    ap.add_argument(
        "--four-bar-designs",
        type=int,
        default=FOUR_BAR_DESIGNS,
        help=f"four-bar designs (default {FOUR_BAR_DESIGNS}: its runs cost about 3x the slider-crank's)",
    )
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--revolutions", type=float, default=REVOLUTIONS, help="revolutions per run, the first discarded"
    )
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--rows", default=None, help="JSONL checkpoint of the rows (resumes an interrupted run)")
    ap.add_argument(
        "--report-only",
        action="store_true",
        help="no runs: the report of the rows already in --rows (e.g. of an interrupted run)",
    )
    ap.add_argument("--out", default=str(RESULTS / "multi_joint_validity"))
    args = ap.parse_args(argv)
    fb = args.four_bar_designs
    resumed = 0
    if args.rows is not None and Path(args.rows).exists():
        from clearance_env.sweep import read_rows

        resumed = len(read_rows(args.rows))
    wall = time.perf_counter()
    if args.report_only:
        from clearance_env.sweep import read_rows

        if args.rows is None:
            ap.error("--report-only needs --rows")
        rows = sorted(read_rows(args.rows), key=lambda r: r["index"])
        summary = summarize(rows)
    else:
        rows, summary = run(args.designs, fb, args.seed, args.revolutions, args.workers, args.rows)
    wall = time.perf_counter() - wall
    cmd = f"python -m studies.multi_joint_validity --designs {args.designs} --four-bar-designs {fb} --seed {args.seed}"
    if args.revolutions != REVOLUTIONS:
        cmd += f" --revolutions {args.revolutions:g}"
    meta = {
        "command": cmd,
        "seed": args.seed,
        "revolutions": args.revolutions,
        "designs": {m: sum(r["mechanism"] == m for r in rows) for m in CASES},
        "workers": args.workers,
        "wall_s": None if args.report_only else wall,
        "rows_from_checkpoint": resumed,
        "compliant_criterion": COMPLIANT,
    }
    timing = _timing(rows)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    compact = [{k: v for k, v in r.items() if k not in ("index", "task_hash")} for r in rows]
    doc = {"meta": meta, "timing": timing, "summary": summary, "rows": compact}
    out.with_suffix(".json").write_text(json.dumps(doc, indent=1) + "\n")
    text = report(summary, meta, timing)
    out.with_suffix(".md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
