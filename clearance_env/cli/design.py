"""``clearance-env design``: a robust counterweight for your mechanism, verified on the flexible or rigid model.

The mechanism file (TOML) describes the mechanism, its operating envelope, the design box and the requirement
(docs: design-cli). The command runs a design method over the envelope
(:func:`clearance_env.robust.methods.robust_design`), verifies the design with the flexible-link simulation
(``[verification] model``: the rigid one for a four-bar) at more envelope points than the method saw
(:func:`clearance_env.robust.verify.verify_design`) and prints the design, J and the verification table;
``--out DIR`` also writes the figures and ``design.json``.
"""

from __future__ import annotations

import argparse
import math
import sys
import textwrap
import time
from pathlib import Path
from typing import Any

from .._io import atomic_outputs, check_output_dir, ensure_dir
from ._common import (
    CliError,
    _finite_or_none,
    add_clearance_joints_option,
    format_table,
    parse_design,
    print_json,
)

FIGURES = ("design_chart.png", "worst_point_force.png", "min_force_vs_omega.png")


def _schema_help() -> str:
    from ..robust.config import SCHEMA

    lines = [
        'mechanism file (TOML; every key optional, falling back to preset = "paper", but a four-bar\'s '
        "lengths and masses):"
    ]
    for section, keys in SCHEMA.items():
        if section == "counterweight":
            text = (
                "[counterweight] (one table: the coupler's counterweight, mass, a, b the bounds [low, high] of "
                "its design variables) or [[counterweight]] (one table per counterweight):"
            )
            lines.append(textwrap.fill(text, 100, initial_indent="  ", subsequent_indent="    "))
        else:
            lines.append(f"  [{section}]")
        for key, text in keys.items():
            lines.append(
                textwrap.fill(f"{key}: {text}", 100, initial_indent="    ", subsequent_indent="      ")
            )
    return "\n".join(lines)


def register(sub: argparse._SubParsersAction) -> None:
    from ..robust.methods import METHODS

    p = sub.add_parser(
        "design",
        help="robust counterweight over an operating envelope, verified on the flexible (or rigid) model",
        description=__doc__.splitlines()[0],
        epilog=_schema_help(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--config", type=Path, required=True, metavar="FILE.toml", help="the study (see below)")
    p.add_argument(
        "--method", choices=METHODS, help="design method (default: [search] method, multi-fidelity)"
    )
    p.add_argument(
        "--budget", type=int, metavar="N", help="simulator calls of the search (default: [search] budget)"
    )
    p.add_argument("--seed", type=int, metavar="S", help="random seed (default: [search] seed, 0)")
    p.add_argument("--out", type=Path, metavar="DIR", help="write design.json and the figures into DIR")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quiet", action="store_true", help="no progress messages on stderr")
    add_clearance_joints_option(p)
    p.add_argument(
        "--verify-design",
        type=parse_design,
        metavar="m,a,b",
        help="no search: verify this design of the coupler's counterweight (mass [kg], a, b [m]) over the file's "
        "envelope (e.g. a design found for other clearance joints)",
    )
    p.add_argument(
        "--warm-verification",
        action="store_true",
        help="start each verification point from the steady state of its neighbour along omega, not from the "
        "centred, undeformed state ([verification] warm_start = true; flexible slider-crank only)",
    )
    p.set_defaults(func=run)


def _method_options(study: Any, method: str) -> dict[str, Any]:
    verify_options = study.verify_options()
    chart = {} if study.chart is None else {"chart": study.chart}
    if method == "multi-fidelity":
        return {
            "verify_options": verify_options,
            "simulation_options": study.simulation_options(study.verification_model),
            "refine_fidelity": study.verification_model,
            **study.search_options(),
            **chart,
            **({} if study.search_dip_lines is None else {"dip_lines": study.search_dip_lines}),
            **({"restore": True} if study.search_restore else {}),
        }
    if method.startswith("envelope-chart"):
        return chart
    return study.search_options() if _simulator_driven(method) else {}


DEFAULT_BUDGET = 600
"""Simulator calls of a simulator-driven search when neither --budget nor [search] budget is given
(:func:`clearance_env.robust.methods.robust_design`'s default)."""


def _simulator_driven(method: str) -> bool:
    """Whether ``method`` runs simulations in its search (the chart methods' callback is the optimizer's)."""
    return not method.startswith(("seed-chart", "compliant-chart", "envelope-chart"))


def _check_cost(study: Any) -> tuple[Any, float]:
    """Refuse, before any simulation, an envelope whose verification runs would not end (one line)."""
    from ..robust.cost import check_envelope_cost

    return check_envelope_cost(
        study.envelope, study.scenario, study.verification_model, study.verification_revolutions
    )


class _ProgressLog:
    """The design's callback: a progress line on stderr at most every ``every_s`` seconds, with an estimate of
    the time left from the simulator calls done and allowed (the search's; the verification comes after)."""

    def __init__(self, log: Any, budget: int | None, every_s: float = 10.0) -> None:
        self.log, self.budget, self.every_s = log, DEFAULT_BUDGET if budget is None else budget, every_s
        self.start = self.last = time.perf_counter()

    def __call__(self, r: Any) -> None:
        now = time.perf_counter()
        if now - self.last < self.every_s:
            return
        self.last = now
        elapsed = now - self.start
        text = f"design: {elapsed:.0f} s"
        if r.get("nfev"):
            text += f", {r['nfev']} envelope evaluations"
        calls = r.get("simulator_calls")
        if calls:
            text += f", {calls} of at most {self.budget} simulator calls"
            left = max(0.0, elapsed / calls * (self.budget - calls))
            text += f" (at most ~{left:.0f} s more in the search, then the verification)"
        if r.get("fun") is not None and math.isfinite(float(r["fun"])):
            text += f"; current J = {float(r['fun']):.4e}"
        self.log(text)


def run(args: argparse.Namespace) -> int:
    from ..robust.config import load_study

    study = load_study(args.config)
    if args.clearance_joints is not None:
        try:
            study = study.with_clearance_joints(args.clearance_joints)
        except ValueError as exc:
            raise CliError(
                f"--clearance-joints {','.join(args.clearance_joints)}: {' '.join(str(exc).split())}"
            ) from None
    if args.warm_verification:
        from dataclasses import replace

        study = replace(study, verification_warm_start=True)
    if args.out is not None:
        check_output_dir(args.out)
        from ..render import require_matplotlib

        require_matplotlib()
    if study.pareto is not None:
        return _run_pareto(args, study)
    method = args.method or study.method
    budget = study.budget if args.budget is None else args.budget
    if budget is not None and not 1 <= budget <= 100_000:
        raise CliError(f"--budget = {budget} must lie in [1, 100000]")
    seed = study.seed if args.seed is None else args.seed
    if not 0 <= seed < 2**32:
        raise CliError(f"--seed = {seed} must lie in [0, 2**32)")
    from ..robust.methods import robust_design
    from ..robust.verify import verify_design

    problem = study.problem()
    log = (lambda msg: None) if args.quiet or args.json else (lambda msg: print(msg, file=sys.stderr))
    point, steps = _check_cost(study)
    log(
        f"design: {method} over omega {study.envelope.omega} rad/s, clearance {study.envelope.clearance} m, "
        f"stiffness {study.envelope.stiffness}; the costliest {study.verification_model} verification run "
        f"(omega {point.omega:g} rad/s) takes about {steps:.2g} steps"
    )
    if args.verify_design is not None:  # no search: verify the given design
        import numpy as np
        from scipy.optimize import OptimizeResult

        if problem.names != ("m", "a", "b"):
            raise CliError(
                f"--verify-design m,a,b: this file's design vector is ({', '.join(problem.names)}), not the "
                "coupler's (m, a, b)"
            )
        x = np.array(args.verify_design, dtype=float)
        try:
            fun = problem.objective(x)
        except ValueError as exc:
            raise CliError(f"--verify-design: {exc}") from None
        method = "given"
        res = OptimizeResult(
            x=x,
            fun=fun,
            success=True,
            message="the given design (--verify-design), no search",
            wall_time_s=0.0,
        )
        res.simulator_calls = {}
    else:
        res = robust_design(
            problem,
            study.envelope,
            method,
            budget=budget,
            seed=seed,
            requirement=study.requirement,
            options=_method_options(study, method),
            callback=None
            if args.quiet or args.json or not _simulator_driven(method)
            else _ProgressLog(log, budget),
        )
    log(f"design: {res.message} ({res.wall_time_s:.1f} s); verifying on the {study.verification_model} model")
    verification = res.get("verification")
    if verification is None:
        verification = verify_design(
            problem, study.envelope, res.x, study.requirement, **study.verify_options()
        )
    calls = {k: int(v) for k, v in res.simulator_calls.items() if "verification" not in k}
    model = study.verification_model
    calls[f"{model} (verification)"] = int(verification.simulator_calls.get(model, 0))
    payload = {
        "design": dict(zip(problem.names, (float(v) for v in res.x), strict=True)),
        "objective": float(res.fun),
        "objective_name": study.objective,
        "passed": bool(verification.passed),
        "worst_min_force_ratio": verification.worst_min_force_ratio,
        "worst_point": verification.worst_point.as_dict(),
        "min_force_ratio_required": study.requirement.min_force_ratio,
        "coverage": verification.coverage,
        "dips": [d.as_dict() for d in verification.dips],
        "worst_neighbourhood": [p.as_dict() for p in verification.neighbourhood],
        "warnings": list(verification.warnings),
        "verification": [
            {
                k: row[k]
                for k in (
                    "omega",
                    "clearance",
                    "stiffness",
                    "min_force",
                    "min_force_ratio",
                    "loss_events_per_rev",
                    "revolutions",
                    "converged",
                    "passed",
                    "joint",
                    "joint_margins",
                    "warm_from",
                )
            }
            for row in verification.table()
        ],
        "joints": _joint_worst_margins(verification),
        "method": method,
        "method_success": bool(res.success),
        "method_message": str(res.message),
        "dip_constraints": list(res.get("dip_constraints") or []),
        "search_stages": list(res.get("stages") or []),
        "simulator_calls": calls,
        "wall_time_s": float(
            res.wall_time_s + (0.0 if res.get("verification") else verification.wall_time_s)
        ),
        "config": str(args.config),
        "mechanism": study.mechanism_type,
        "joint": study.joint,
        "clearance_joints": list(study.scenario.clearance_joint_names),
        "verification_model": study.verification_model,
    }
    if args.out is not None:
        _write_outputs(args.out, study, problem, res.x, verification, payload)
        payload["outputs"] = [str(args.out / n) for n in ("design.json", *FIGURES)]
    if args.json:
        print_json(payload)
    else:
        _print_text(payload, verification)
    return 0


def _run_pareto(args: argparse.Namespace, study: Any) -> int:
    """``[objective] kind = "pareto"``: the front of balancing against contact (clearance_env.balance_front),
    every front design verified on the rigid model; ``--out`` writes front.json, front.md and front.png."""
    from ..balance_front import pareto_study, write_front

    space = study.design_space
    if space.size == 0:
        raise CliError(f"{study.source}: [objective] kind = 'pareto' needs at least one design variable")
    seed = study.seed if args.seed is None else args.seed
    if not 0 <= seed < 2**32:
        raise CliError(f"--seed = {seed} must lie in [0, 2**32)")
    opts = study.pareto
    log = (lambda msg: None) if args.quiet or args.json else (lambda msg: print(msg, file=sys.stderr))
    log(
        f"design: Pareto front (NSGA-II, population {opts['population']}, {opts['generations']} generations) "
        f"of {', '.join(opts['objectives'])} over {', '.join(space.names)}; rigid verification"
    )
    payload = pareto_study(
        study,
        space,
        population=opts["population"],
        generations=opts["generations"],
        revolutions=float(opts["revolutions"]),
        seed=int(seed),
    )
    out = {k: v for k, v in payload.items() if not k.startswith("_")}
    out.update({"config": str(args.config), "mechanism": study.mechanism_type, "joint": study.joint})
    if args.out is not None:
        out["outputs"] = write_front(
            args.out,
            "front",
            payload,
            f"Balancing against contact: {args.config}",
            f"Generated by `clearance-env design --config {args.config} --seed {seed}`",
        )
    if args.json:
        print_json(out)
    else:
        a = out["answers"]
        print(f"front: {a['front_size']} designs, {a['front_passed']} pass the rigid verification")
        best = a["contact_safe_least_shaking"]
        if best is not None:
            print(
                f"contact-safe design with the least shaking force: F_rms ratio {best['force_ratio']:.4g}, "
                f"J = {best['inertia']:.4g} kg m^2, {best['design']}"
            )
        print(f"fully balanced design passes: {a['balanced_passes']}")
        k = a["knee"]
        print(
            f"knee: F_rms ratio {k['force_ratio']:.4g}, chart margin {k['chart_margin']:+.4g}, {k['design']}"
        )
    return 0


def _joint_worst_margins(verification: Any) -> dict[str, dict[str, Any]]:
    """Each clearance joint's worst steady margin over the verified points and where (the point's omega,
    clearance, stiffness)."""
    out: dict[str, dict[str, Any]] = {}
    for p in verification.points:
        for name, m in (p.joint_margins or {p.joint or "": p.margin}).items():
            if name not in out or m < out[name]["worst_margin"]:
                out[name] = {"worst_margin": float(m), "worst_point": p.point.as_dict()}
    return out


def _print_text(payload: dict[str, Any], verification: Any) -> None:
    d = payload["design"]
    verdict = "PASSED" if payload["passed"] else "FAILED"
    if tuple(d) == ("m", "a", "b"):
        print(f"design ({payload['method']}): m = {d['m']:.5f} kg, a = {d['a']:+.5f} m, b = {d['b']:+.5f} m")
    else:
        text = ", ".join(f"{k} = {v:+.5f} {'kg' if k.endswith('.mass') else 'm'}" for k, v in d.items())
        print(f"design ({payload['method']}): {text}")
    print(f"objective {payload['objective_name']}: J = {payload['objective']:.4e} kg m^2")
    print(
        f"{payload['verification_model']} verification {verdict}: worst min force ratio "
        f"{payload['worst_min_force_ratio']:.3f} "
        f"(required {payload['min_force_ratio_required']:g}) at "
        f"omega = {payload['worst_point']['omega']:.1f} rad/s, "
        f"e = {payload['worst_point']['clearance']:.3g} m, k = {payload['worst_point']['stiffness']:.3g}"
    )
    if not payload["passed"]:
        print(
            f"NO PASSING DESIGN: the design above fails the dense {payload['verification_model']} verification; "
            f"method: {payload['method_message']}"
        )
    for w in payload["warnings"]:
        print(f"WARNING: {w}")
    print(_coverage_text(payload["coverage"]))
    need = payload["min_force_ratio_required"]
    several = len(payload.get("clearance_joints", ())) > 1
    if several:
        print(
            "clearance joints (worst steady margin of each over the verified points): "
            + ", ".join(f"{k} {v['worst_margin']:+.3f}" for k, v in payload["joints"].items())
        )

    def rows(items: list[dict[str, Any]]) -> list[list[str]]:
        return [
            [
                f"{r['omega']:.2f}",
                f"{r['clearance']:.3g}",
                f"{r['stiffness']:.3g}",
                f"{r['min_force']:.1f}",
                f"{r['min_force_ratio']:.3f}",
                f"{r['loss_events_per_rev']:.2f}",
                f"{r['revolutions']}" + ("" if r.get("converged", True) else "*"),
                "yes"
                if r.get("status", 0) == 0 and r["loss_events_per_rev"] == 0 and r["min_force_ratio"] >= need
                else "NO",
            ]
            + ([str(r.get("joint", ""))] if several else [])
            for r in items
        ]

    head = ["omega", "clearance", "stiffness", "min F [N]", "min F ratio", "losses/rev", "revs", "pass"]
    if several:
        head.append("worst joint")
    print("dips found (refined local minima of the steady min force along omega, worst first):")
    print(format_table(head, rows(payload["dips"][:12])))
    print("the worst point and its neighbourhood:")
    worst = [r for r in payload["verification"] if _same_point(r, payload["worst_point"])]
    print(format_table(head, rows(worst + payload["worst_neighbourhood"])))
    failing = [r for r in payload["verification"] if not r["passed"]]
    if failing:
        print(f"failing points ({len(failing)}, worst 12):")
        print(format_table(head, rows(sorted(failing, key=lambda r: r["min_force_ratio"])[:12])))
    print("(revs: revolutions simulated; * not settled at the cap, judged on its last revolutions)")
    calls = ", ".join(f"{k}: {v}" for k, v in payload["simulator_calls"].items())
    print(f"simulator calls: {calls}; wall time {payload['wall_time_s']:.1f} s")
    for path in payload.get("outputs", []):
        print(f"wrote {path}", file=sys.stderr)


def _same_point(row: dict[str, Any], point: dict[str, Any]) -> bool:
    return all(row[k] == point[k] for k in ("omega", "clearance", "stiffness"))


def _coverage_text(cov: dict[str, Any]) -> str:
    """What the verification examined, in a few lines."""
    sp, rv = cov["speeds"], cov["revolutions"]
    lines = [
        f"coverage: {cov['points']} points; speeds {sp['range'][0]:g}-{sp['range'][1]:g} rad/s: dense pass of "
        f"{sp['dense']} speeds (relative step {sp['dense_relative_step']:.4f}, {sp['dense_step_min']:.2f}-"
        f"{sp['dense_step_max']:.2f} rad/s), {sp['distinct']} distinct speeds after refinement, finest "
        f"spacing {sp['finest_spacing']:.3f} rad/s",
        "  clearances [m]: " + ", ".join(f"{e:.3g}" for e in cov["clearances"]),
        "  stiffnesses: " + ", ".join(f"{k:.3g}" for k in cov["stiffnesses"]),
        f"  revolutions per point {rv['min']}-{rv['max']} (total {rv['total']}); steady when the per-revolution "
        f"min force varies by <= {rv['criterion']['tolerance']:g} x the mean nominal bearing force over the "
        f"last {rv['criterion']['window']}; {rv['not_converged']} point(s) not settled at "
        f"{rv['criterion']['max_revolutions']}; {cov['startup_losses_only']} point(s) lose contact in start-up "
        "only (not judged)",
    ]
    if "warm_start" in cov:
        lines.append(
            f"  starts: {rv.get('warm_started', 0)} point(s) warm-started from the steady state of a neighbour along "
            f"omega, the others centred; {rv.get('simulated', rv['total'])} revolutions simulated in all"
            if cov["warm_start"]
            else f"  starts: every point centred (cold); {rv.get('simulated', rv['total'])} revolutions simulated "
            "in all"
        )
    cb = cov.get("campbell")
    if cb:
        lines.append(
            f"  Campbell: lowest link mode {cb['lowest_frequency']:.0f} rad/s, damping ratio "
            f"{cb['min_damping_ratio']:.4f} -> step 2 zeta = {cb['relative_step']:.4f}; "
            f"{cb['predicted_crossings']} predicted harmonic crossings in the range"
        )
    return "\n".join(lines)


def _write_outputs(
    out: Path, study: Any, problem: Any, x: Any, verification: Any, payload: dict[str, Any]
) -> None:
    import json

    from ..render import require_matplotlib

    plt = require_matplotlib()
    ensure_dir(out)
    names = [out / "design.json", *(out / n for n in FIGURES)]
    with atomic_outputs(*names) as (json_tmp, chart_tmp, force_tmp, omega_tmp):
        json_tmp.write_text(json.dumps(_finite_or_none(payload), indent=1))
        _chart_figure(plt, study, x, chart_tmp)
        _force_figure(plt, study, x, verification, force_tmp)
        _omega_figure(plt, study, verification, omega_tmp)


def _chart_figure(plt: Any, study: Any, x: Any, path: Path) -> None:
    """The design's flypasts on the rigid chart at the smallest and largest clearance (cf. ``chart plot``)."""
    import numpy as np

    from ..haines.chart_data import shipped_chart
    from ..haines.hparams import haines_parameters
    from ..haines.surface import shipped_surface

    chart, surface = shipped_chart(), shipped_surface()
    theta = np.radians(np.append(chart.h2, chart.h2[0] + 360.0))
    fig = plt.figure(figsize=(9.5, 7.0))
    ax = fig.add_subplot(projection="polar")
    cmap = plt.get_cmap("viridis")
    for k in range(0, chart.h3.size, max(1, chart.h3.size // 6)):
        r = np.append(chart.h1_threshold[k], chart.h1_threshold[k, 0])
        ax.plot(theta, r, color=cmap(chart.h3[k] / chart.h3[-1]), lw=0.9, label=f"h3 = {chart.h3[k]:.2f}")
    env = study.envelope
    fine = np.linspace(-180.0, 180.0, 721)
    designs = {"design": x, "original (no counterweight)": (0.0,) * len(x)}
    colors = {"design": "crimson", "original (no counterweight)": "royalblue"}
    r_max = float(np.nanmax(chart.h1_threshold))
    for name, d in designs.items():
        for e, marker in ((env.clearance[0], "o"), (env.clearance[1], "s")):
            sc = study.problem().scenario_for(d).with_clearance(e)
            try:
                fp = haines_parameters(sc).critical_flypast
            except ValueError:
                continue
            ax.plot(np.radians(fine), surface.h1_threshold(fp.h3, fine), "--", color=colors[name], lw=0.6)
            ax.plot(
                math.radians(fp.h2),
                fp.h1,
                marker,
                color=colors[name],
                ms=8,
                mfc="none",
                mew=2,
                label=f"{name}, e = {e:.2g} m: h1={fp.h1:.2f}, h3={fp.h3:.2f}, "
                f"margin {fp.physical_margin:+.2f}",
            )
            r_max = max(r_max, fp.h1)
    ax.set_rlim(0.0, r_max * 1.15)
    ax.set_title(
        "Rigid Haines chart (contours h1*(h2) of constant h3; loss inside a contour):\n"
        "critical flypasts at the envelope's smallest (o) and largest (s) clearance; dashed: the contour at\n"
        "each point's own h3. The rigid chart does not see the contact stiffness (docs: robust-design)",
        fontsize=8,
    )
    ax.legend(loc="center left", bbox_to_anchor=(1.08, 0.5), fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=120, format="png")
    plt.close(fig)


def _force_figure(plt: Any, study: Any, x: Any, verification: Any, path: Path) -> None:
    """Contact force over the last steady revolution at the verification's worst point, design vs original."""
    import numpy as np

    from ..simulation.registry import get_simulator

    pt = verification.worst_point
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for name, d, color in (
        ("design", x, "crimson"),
        ("original (no counterweight)", (0.0,) * len(x), "royalblue"),
    ):
        sc = study.envelope.scenario_at(study.problem().scenario_for(d), pt)
        res = get_simulator(study.verification_model).simulate(
            sc,
            revolutions=verification.revolutions,
            samples_per_revolution=1440,
            **study.simulation_options(study.verification_model),
        )
        start = res.crank_angle[-1] - 2.0 * np.pi
        last = res.crank_angle >= start
        st = res.statistics
        ax.plot(
            np.degrees(res.crank_angle[last] - start),
            res.normal_force[last],
            color=color,
            lw=1.0,
            label=f"{name}: min {st.min_contact_force:.1f} N (ratio {st.min_force_ratio:.3f}), "
            f"{st.loss_events_per_rev:.2f} losses/rev",
        )
    ax.set_xlabel("crank angle [deg] (last revolution)")
    ax.set_ylabel("contact force F_n [N]")
    ax.set_title(
        f"{study.verification_model.capitalize()} links at the worst verification point: omega = {pt.omega:.1f} rad/s, "
        f"e = {pt.clearance:.3g} m, "
        f"k = {pt.stiffness:.3g}",
        fontsize=9,
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120, format="png")
    plt.close(fig)


def _omega_figure(plt: Any, study: Any, verification: Any, path: Path) -> None:
    """Normalized minimum force against omega, one line per clearance (verification points at each
    stiffness)."""
    import numpy as np

    fig, ax = plt.subplots(figsize=(8, 4.8))
    rows = verification.table()
    keys = sorted({(r["clearance"], r["stiffness"]) for r in rows})
    cmap = plt.get_cmap("plasma")
    e_lo, e_hi = study.envelope.clearance
    for e, k in keys:
        pts = sorted(
            (r["omega"], r["min_force_ratio"]) for r in rows if (r["clearance"], r["stiffness"]) == (e, k)
        )
        if not pts:
            continue
        arr = np.array(pts)
        frac = 0.0 if e_hi == e_lo else (e - e_lo) / (e_hi - e_lo)
        style = "-" if k == study.envelope.centre.stiffness else ":"
        ax.plot(
            arr[:, 0],
            arr[:, 1],
            style,
            marker="o",
            ms=3,
            color=cmap(0.85 * frac),
            lw=1.0,
            label=f"e = {e:.3g} m, k = {k:.2g}",
        )
    ax.axhline(study.requirement.min_force_ratio, color="k", lw=0.9, ls="--", label="requirement")
    ax.set_xlabel("crank speed omega [rad/s]")
    ax.set_ylabel("min contact force / mean nominal bearing force")
    ax.set_title(
        f"{study.verification_model.capitalize()} verification: normalized minimum contact force (0: contact lost)",
        fontsize=9,
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120, format="png")
    plt.close(fig)
