"""The comparison section "robust verified design": every robust method on the envelope of
``examples/paper.toml``.

Each method of :func:`clearance_env.robust.methods.robust_design` designs a counterweight for the seed's
mechanism
over the envelope of ``examples/paper.toml`` (80-150 rad/s, clearance 50-300 um, k = 5e7-2e8 N/m,
frictionless);
every design, and the seed's Table 2 margin-1.4 design, is then judged by the ONE dense verification
(:func:`clearance_env.robust.verify.verify_design`: flexible links, a Campbell-derived dense speed pass at the
clearance and stiffness extremes, every dip refined, each point run to steady state). ``robust_section(budget,
seed)`` returns the Markdown lines and a JSON-ready dict; it writes nothing. ``rejudge(report)`` re-judges
part D of a written comparison report and rewrites only that part of its files.

Budgets: ``quick`` (the chart methods and black-box methods at 100 rigid calls, no multi-fidelity run, and
**no verification**: the dense verification takes one to several minutes a design, and a coarser one passes
designs that the dense one fails - the published margin-1.4 design passes at resolution factor 3 and fails at
1 -, so the quick budget reports the designs and their search margins only) and ``full`` (every method;
black-box methods at 600 rigid calls and, at equal budget, at the flexible calls the multi-fidelity method
used; the verification of the CLI: resolution 1, 2 x 2 extremes, 8-24 revolutions).

    python -m baselines.robust --budget quick     # prints the section
    python -m baselines.robust --rejudge results/comparison_full.json   # part D of that report only
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from clearance_env.params import SEED_TABLE2_DESIGNS
from clearance_env.robust.config import load_study
from clearance_env.robust.methods import robust_design
from clearance_env.robust.verify import SteadyState, verify_design

__all__ = [
    "BUDGETS",
    "CONFIG",
    "rejudge",
    "robust_report",
    "robust_section",
    "robust_task",
    "robust_tasks",
]

CONFIG = Path(__file__).resolve().parents[1] / "examples" / "paper.toml"
"""The study of the section."""

BUDGETS: dict[str, dict[str, Any]] = {
    "quick": {
        "black_box_calls": 100,
        "black_box_flexible": False,
        "multi_fidelity": (),
        "chart_methods": ("seed-chart", "envelope-chart-slsqp", "compliant-chart-slsqp"),
        "black_box": ("cma-es", "tpe", "random"),
        "verify": None,
        "seed_chart_options": {"optimizer_options": {"maxiter": 60}},
    },
    "full": {
        "black_box_calls": 600,
        "black_box_flexible": True,
        "multi_fidelity": ("flexible", "rigid"),
        "chart_methods": (
            "seed-chart",
            "seed-chart-slsqp",
            "envelope-chart",
            "envelope-chart-slsqp",
            "compliant-chart",
            "compliant-chart-slsqp",
        ),
        "black_box": ("cma-es", "tpe", "random"),
        "verify": {
            "clearances": 2,
            "stiffnesses": 2,
            "resolution": 1.0,
            "max_dips": 3,
            "revolutions": 8,
            "max_revolutions": 24,
        },
        "seed_chart_options": {},
    },
}


def _fmt(v: Any, spec: str) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return format(v, spec)


def _calls(calls: dict[str, int]) -> str:
    keep = {k: v for k, v in calls.items() if v and "verification" not in k}
    return ", ".join(f"{k} {v}" for k, v in sorted(keep.items())) or "-"


def _check(budget: str, seed: int) -> dict[str, Any]:
    if budget not in BUDGETS:
        raise ValueError(f"budget = {budget!r} must be one of {sorted(BUDGETS)}")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**32:
        raise ValueError(f"seed = {seed!r} must be an integer in [0, 2**32)")
    return BUDGETS[budget]


def robust_tasks(budget: str, seed: int) -> list[dict[str, Any]]:
    """The section's independent tasks (one design method each, plus the published design), in report order."""
    cfg = _check(budget, seed)
    tasks: list[dict[str, Any]] = [{"kind": "published", "budget": budget, "seed": seed}]
    tasks += [{"kind": "chart", "method": m, "budget": budget, "seed": seed} for m in cfg["chart_methods"]]
    tasks += [
        {"kind": "multi-fidelity", "refine": r, "budget": budget, "seed": seed} for r in cfg["multi_fidelity"]
    ]
    tasks += [{"kind": "black-box", "method": m, "budget": budget, "seed": seed} for m in cfg["black_box"]]
    return tasks


def verify_kwargs(cfg: dict[str, Any], flex: dict[str, Any]) -> dict[str, Any] | None:
    """Keyword arguments of :func:`verify_design` of a budget (the dense verification; None: no verification)."""
    if cfg["verify"] is None:
        return None
    v = dict(cfg["verify"])
    crit = SteadyState(revolutions=v.pop("revolutions"), max_revolutions=v.pop("max_revolutions"))
    return {**v, "criterion": crit, "simulation_options": flex}


def robust_task(task: dict[str, Any]) -> dict[str, Any]:
    """Run one task of :func:`robust_tasks`: design (if a method), then the ONE verification of the design.

    ``kind = "given"`` re-judges a stored design (``task["entry"]``, a row of an earlier report) without
    running its method again (the designs of the methods without the verification loop do not depend on
    the verification)."""
    cfg = _check(task["budget"], task["seed"])
    study = load_study(CONFIG)
    env, req = study.envelope, study.requirement
    flex = study.simulation_options("flexible")
    verify_kw = verify_kwargs(cfg, flex)
    kind, seed = task["kind"], task["seed"]
    res = None
    if kind == "given":
        old = task["entry"]
        x = np.asarray(old["x"], dtype=float)
        v = verify_design(study.problem(), env, x, req, stop_at_failure=True, **verify_kw)
        entry = {**old, **_verdict(v)}
        print(
            f"robust  {old['method']:40s} x={np.round(x, 4)} J={entry['J']:.3e} passed={v.passed} "
            f"worst ratio={v.worst_min_force_ratio:.3f} (re-judged)",
            file=sys.stderr,
        )
        return entry
    if kind == "published":
        cw = SEED_TABLE2_DESIGNS["margin-1.4"]
        label, x = "seed Table 2, margin 1.4 (published design)", np.array([cw.mass, cw.a, cw.b])
    elif kind == "chart":
        opts = dict(cfg["seed_chart_options"]) if task["method"].startswith("seed-chart") else {}
        res = robust_design(study.problem(), env, task["method"], requirement=req, options=opts)
        label, x = task["method"], res.x
    elif kind == "multi-fidelity":
        refine = task["refine"]
        res = robust_design(
            study.problem(),
            env,
            "multi-fidelity",
            budget=cfg["black_box_calls"] if refine == "rigid" else 600,
            seed=seed,
            requirement=req,
            options={
                "refine_fidelity": refine,
                "verify_options": verify_kw,
                **({"simulation_options": flex} if refine == "flexible" else {}),
            },
        )
        label, x = f"multi-fidelity (chart -> {refine} -> flexible verification)", res.x
    else:
        res = robust_design(
            study.problem(), env, task["method"], budget=cfg["black_box_calls"], seed=seed, requirement=req
        )
        label, x = f"{task['method']} (rigid, {cfg['black_box_calls']} calls)", res.x
    v = res.get("verification") if res is not None else None
    if verify_kw is None:
        v = None
    elif v is None or not np.array_equal(np.asarray(v.design), np.asarray(x)):
        v = verify_design(study.problem(), env, x, req, stop_at_failure=True, **verify_kw)
    entry = {
        "method": label,
        "x": [float(t) for t in x],
        "J": float(study.problem().objective(x)),
        **_verdict(v),
        "simulator_calls": {} if res is None else {k: int(c) for k, c in res.simulator_calls.items()},
        "wall_time_s": None if res is None else float(res.wall_time_s),
        "method_success": None if res is None else bool(res.success),
        "message": "" if res is None else str(res.message),
        "search_fidelity": None if res is None else res.get("search_fidelity"),
        "search_worst_margin": None if res is None else float(res.get("worst_margin", math.nan)),
    }
    verdict = "not verified" if v is None else f"passed={v.passed} worst ratio={v.worst_min_force_ratio:.3f}"
    print(
        f"robust  {label:40s} x={np.round(x, 4)} J={entry['J']:.3e} {verdict} "
        f"calls={_calls(entry['simulator_calls'])}",
        file=sys.stderr,
    )
    return entry


def _verdict(v: Any) -> dict[str, Any]:
    """The verification's verdict fields of a row (None: not verified, the quick budget)."""
    if v is None:
        return {
            "passed": None,
            "worst_min_force_ratio": None,
            "worst_point": None,
            "verification_wall_time_s": None,
            "verification_points": 0,
            "failing_points": None,
            "refined": None,
            "dense_speeds": 0,
            "revolutions": None,
            "dips": [],
        }
    cov = v.coverage
    return {
        "passed": bool(v.passed),
        "worst_min_force_ratio": float(v.worst_min_force_ratio),
        "worst_point": v.worst_point.as_dict(),
        "verification_wall_time_s": float(v.wall_time_s),
        "verification_points": len(v.points),
        "failing_points": int(cov["failing_points"]),
        "refined": not cov["stopped_after_dense_pass"],
        "dense_speeds": int(cov["speeds"]["dense"]),
        "revolutions": [int(cov["revolutions"]["min"]), int(cov["revolutions"]["max"])],
        "dips": [
            {k: d[k] for k in ("omega", "clearance", "stiffness", "min_force_ratio", "loss_events_per_rev")}
            for d in cov["dips"][:5]
        ],
    }


def _verdict_text(e: dict[str, Any]) -> str:
    if e["passed"] is None:
        return "not verified (quick budget)"
    text = "pass" if e["passed"] else "FAIL"
    return text if e.get("rejudged", True) else f"{text} (old verification, not re-judged)"


def robust_report(
    budget: str, seed: int, rows: list[dict[str, Any]], wall: float
) -> tuple[list[str], dict[str, Any]]:
    """Markdown lines and a JSON-ready dict of the section from the rows of :func:`robust_task`."""
    cfg = _check(budget, seed)
    study = load_study(CONFIG)
    env, req = study.envelope, study.requirement
    entries = list(rows)
    ref_j = entries[0]["J"]
    verify_kw = cfg["verify"]
    k_lo, k_hi = env.stiffness  # type: ignore[misc]
    head = [
        "## D. Robust verified design",
        "",
        f"Envelope of `examples/paper.toml`: omega {env.omega[0]:g}-{env.omega[1]:g} rad/s, clearance "
        f"{env.clearance[0]:g}-{env.clearance[1]:g} m (wear), Kelvin-Voigt stiffness {k_lo:g}-"
        f"{k_hi:g} N/m, damping ratio {env.damping_ratio:g}, friction {env.friction:g}. "
        f"Requirement: min contact force >= {req.min_force_ratio:g} x mean nominal bearing force at every "
        "point. "
        "Objective J = Y0 + m (l3/2)^2.",
    ]
    if verify_kw is None:
        verification = [  # one paragraph
            "Budget `quick`: the designs are **not verified** (the dense flexible verification takes one to "
            "several minutes a design; `--budget full` and `clearance-env design` run it, docs: robust-design). "
            f"Seed {seed}; {wall:.0f} s of tasks.",
        ]
    else:
        verification = [
            "Verification (the same for every row, docs: robust-design, "
            '"Dense verification"): flexible links; a dense pass over omega on a geometric grid whose step '
            f"follows from the Campbell diagram (resolution factor {verify_kw['resolution']:g}), at "
            f"{verify_kw['clearances']} clearance(s) x {verify_kw['stiffnesses']} stiffness(es) (extremes "
            f"included); every local minimum of the steady min-force curve below requirement + 0.25 (at most "
            f"{verify_kw['max_dips']} per line) refined by golden-section search to 0.1 of the local step, "
            "interior clearances and stiffnesses at the worst speed, the worst point's neighbourhood. Each point "
            f"runs {verify_kw['revolutions']} revolutions, doubled up to {verify_kw['max_revolutions']} until the "
            "per-revolution min force varies by <= 1 % of the mean nominal bearing force over the last 3, "
            "and is judged on those 3 (start-up neither passes nor fails). For a verdict, the dense pass runs "
            "the largest clearance and smallest stiffness first and stops at the first failing chunk of points "
            "(column 'refined' no: the worst point is the worst seen before that stop). The searches "
            "evaluate at most 14 points with 4 revolutions. "
            f"Budget `{budget}`, seed {seed}; {wall:.0f} s of tasks.",
        ]
    lines = [
        *head[:-1],
        head[-1] + " " + verification[0],
        "",
        "| method | m [kg] | a [m] | b [m] | J [kg m^2] | J / J(seed 1.4) | verification | worst min F ratio "
        "| worst point (omega, e, k) | failing points / points | refined | simulator calls (search) "
        "| wall [s] |",
        "|" + "---|" * 13,
    ]
    for e in entries:
        wp = e["worst_point"]
        point = "-" if wp is None else f"({wp['omega']:.2f}, {wp['clearance']:.2e}, {wp['stiffness']:.1e})"
        refined = "-" if e.get("refined", True) is None else ("yes" if e.get("refined", True) else "no")
        failing = e.get("failing_points", "-")
        lines.append(
            f"| {e['method']} | {e['x'][0]:.4f} | {e['x'][1]:.4f} | {e['x'][2]:.4f} | {e['J']:.3e} | "
            f"{e['J'] / ref_j:.3f} | {_verdict_text(e)} | "
            f"{_fmt(e['worst_min_force_ratio'], '.3f')} | {point} | "
            f"{'-' if failing is None else failing} / {e['verification_points']} | {refined} | "
            f"{_calls(e['simulator_calls'])} | "
            f"{_fmt(e['wall_time_s'], '.1f')} |"
        )
    lines += [
        "",
        "Reading: a row passes when every verification point keeps contact with the required normalized "
        "minimum force. The chart methods see only a chart: Haines' rigid chart (no contact stiffness) or "
        "the compliant chart (contact stiffness and damping; neither has link compliance); "
        "the rigid-simulator methods see a frictionless rigid model whose journal slides "
        "undamped on its pin; it usually loses contact more readily than the flexible model, but not always "
        "(a design it accepts can fail the verification). Wall times exclude the verification "
        "(docs: robust-design).",
        "",
    ]
    data = {
        "budget": budget,
        "seed": seed,
        "config": str(CONFIG.name),
        "envelope": env.as_dict(),
        "requirement": req.min_force_ratio,
        "verification": None if verify_kw is None else dict(verify_kw),
        "rows": entries,
    }
    return lines, data


def robust_section(budget: str, seed: int) -> tuple[list[str], dict[str, Any]]:
    """Markdown lines and a JSON-ready dict of the section (module docstring), its tasks run one after the other.

    Parameters
    ----------
    budget : ``"quick"`` or ``"full"``.
    seed : seed of the stochastic methods, in [0, 2**32).
    """
    t0 = time.perf_counter()
    rows = [robust_task(t) for t in robust_tasks(budget, seed)]
    return robust_report(budget, seed, rows, time.perf_counter() - t0)


def rejudge(
    report_path: Path,
    *,
    design_json: Path | None = None,
    checkpoint: Path | None = None,
    time_limit: float | None = None,
    only: tuple[str, ...] = (),
) -> dict[str, Any]:
    """Re-judge part D of a written comparison report (``comparison_<budget>.json``) with this verification
    and rewrite that report's files (``.md``, ``.json``, ``.png``) with only part D replaced.

    The rows of the methods without a verification loop keep their design (it does not depend on the
    verification) and are verified again. The multi-fidelity row refined on the flexible model is the
    design command's (``design_json``, the ``design.json`` of ``clearance-env design --config
    examples/paper.toml --out DIR``: same method, budget, seed and verification); the one refined on the
    rigid model is run again (its loop changes its design). Each finished row is appended to
    ``checkpoint`` (JSON lines; a rerun resumes from it). With ``time_limit`` [s] no row starts after it:
    the rows not re-judged keep their old verdict, and a row that no run of this verification has judged is marked
    "old verification" in the table (a row re-judged by an earlier call keeps that status). ``only`` restricts the
    run to those method labels."""
    from .compare import _write

    report = json.loads(Path(report_path).read_text())
    budget, seed = report["D"]["budget"], int(report["D"]["seed"])
    old_rows = report["D"]["rows"]
    done: dict[str, dict[str, Any]] = {}
    if checkpoint is not None and Path(checkpoint).is_file():
        for line in Path(checkpoint).read_text().splitlines():
            if line.strip():
                row = json.loads(line)
                done[row["method"]] = row
    t0 = time.perf_counter()
    # the published design first, then the designs that failed before (a verdict stops early), then those
    # that passed, the multi-fidelity runs (a design search each) last
    order = sorted(
        range(len(old_rows)),
        key=lambda i: (i != 0, old_rows[i]["method"].startswith("multi-fidelity"), old_rows[i]["passed"], i),
    )
    for i in order:
        old = old_rows[i]
        label = old["method"]
        if label in done or (only and label not in only):
            continue
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            break
        if label.startswith("multi-fidelity") and "-> flexible ->" in label:
            if design_json is None:
                continue
            row = _design_command_row(old, json.loads(Path(design_json).read_text()))
        elif label.startswith("multi-fidelity"):
            row = robust_task({"kind": "multi-fidelity", "refine": "rigid", "budget": budget, "seed": seed})
            row["method"] = label
        else:
            row = robust_task({"kind": "given", "entry": old, "budget": budget, "seed": seed})
        row["rejudged"] = True
        done[label] = row
        if checkpoint is not None:
            with open(checkpoint, "a") as fh:
                fh.write(json.dumps(row, default=float) + "\n")
    # a row not re-judged now keeps what it was: re-judged by an earlier run of this verification, or not
    rows = [done.get(r["method"], {**r, "rejudged": bool(r.get("rejudged", False))}) for r in old_rows]
    wall = sum(float(r.get("verification_wall_time_s") or 0.0) for r in rows if r.get("rejudged"))
    lines, data = robust_report(budget, seed, rows, wall)
    report["D"], report["D_lines"] = data, lines
    _write(report, Path(report_path).parent, budget)
    return report


def _design_command_row(old: dict[str, Any], payload: dict[str, Any]) -> dict[str, Any]:
    """A part D row from the ``design.json`` of ``clearance-env design`` (multi-fidelity, chart -> flexible)."""
    cov = payload["coverage"]
    x = [payload["design"][k] for k in ("m", "a", "b")]
    return {
        "method": old["method"],
        "x": x,
        "J": float(payload["objective"]),
        "passed": bool(payload["passed"]),
        "worst_min_force_ratio": float(payload["worst_min_force_ratio"]),
        "worst_point": payload["worst_point"],
        "verification_wall_time_s": None,
        "verification_points": int(cov["points"]),
        "failing_points": int(cov["failing_points"]),
        "refined": not cov.get("stopped_after_dense_pass", False),
        "dense_speeds": int(cov["speeds"]["dense"]),
        "revolutions": [int(cov["revolutions"]["min"]), int(cov["revolutions"]["max"])],
        "dips": [
            {k: d[k] for k in ("omega", "clearance", "stiffness", "min_force_ratio", "loss_events_per_rev")}
            for d in cov["dips"][:5]
        ],
        "simulator_calls": {k: int(v) for k, v in payload["simulator_calls"].items()},
        "wall_time_s": float(payload["wall_time_s"]),
        "method_success": bool(payload["method_success"]),
        "message": str(payload["method_message"]),
        "search_fidelity": "flexible",
        "search_worst_margin": None,
        "source": "clearance-env design --config examples/paper.toml",
    }


def main(argv: list[str] | None = None) -> int:
    from clearance_env.cli._common import CliParser

    parser = CliParser(prog="python -m baselines.robust", description=__doc__.splitlines()[0])
    parser.add_argument("--budget", choices=sorted(BUDGETS), default="quick")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, metavar="PATH", help="also write the dict as JSON")
    parser.add_argument(
        "--rejudge",
        type=Path,
        metavar="REPORT.json",
        help="re-judge part D of a written comparison report and rewrite its files (part D only)",
    )
    parser.add_argument(
        "--design-json",
        type=Path,
        metavar="DESIGN.json",
        help="with --rejudge: the design.json of `clearance-env design --config examples/paper.toml --out DIR`",
    )
    parser.add_argument("--checkpoint", type=Path, metavar="ROWS.jsonl", help="with --rejudge: resume file")
    parser.add_argument(
        "--time-limit", type=float, metavar="S", help="with --rejudge: start no row after S s"
    )
    parser.add_argument(
        "--rows",
        nargs="+",
        default=(),
        metavar="METHOD",
        help="with --rejudge: only these rows (method labels)",
    )
    args = parser.parse_args(argv)
    if args.rejudge is not None:
        if not args.rejudge.is_file():
            parser.error(f"--rejudge {args.rejudge}: no such report")
        if args.design_json is not None and not args.design_json.is_file():
            parser.error(f"--design-json {args.design_json}: no such file")
        rejudge(
            args.rejudge,
            design_json=args.design_json,
            checkpoint=args.checkpoint,
            time_limit=args.time_limit,
            only=tuple(args.rows),
        )
        print("\n".join(json.loads(args.rejudge.read_text())["D_lines"]))
        return 0
    if args.json is not None:
        from clearance_env._io import check_output_path

        try:
            check_output_path(args.json, (".json",))
        except ValueError as exc:
            parser.error(str(exc))
    lines, data = robust_section(args.budget, args.seed)
    print("\n".join(lines))
    if args.json is not None:
        from clearance_env._io import atomic_output

        with atomic_output(args.json) as tmp:
            tmp.write_text(json.dumps(data, indent=1, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
