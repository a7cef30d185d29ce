"""``clearance-env chart``: build Haines' design chart, solve one threshold, draw the chart (seed Fig. 2)."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .._io import atomic_output, check_output_path
from ..sweep import add_sweep_arguments, sweep_options
from ._common import CliError, print_json


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "chart",
        help="Haines' design chart: build the shipped data, solve a threshold, plot",
        description="Haines' design chart from the dimensionless flypast equation (docs: models/chart).",
    )
    cmds = p.add_subparsers(dest="chart_command", required=True, parser_class=type(p))
    b = cmds.add_parser(
        "build",
        help="solve the chart's thresholds on its default grid and write the chart file",
        description="Solve h1*(h3, h2) (or, with --compliant, h1*(h3, h2; Pi, zeta) of Kelvin-Voigt contact) on the "
        "default grid, in parallel (--executor), resumable from --checkpoint, and write the chart file.",
    )
    b.add_argument(
        "--compliant", action="store_true", help="the compliant chart (Kelvin-Voigt, Pi x zeta layers)"
    )
    where = b.add_mutually_exclusive_group()
    where.add_argument(
        "--out", type=Path, metavar="PATH", help="output .npz (default: ./chart.npz or ./compliant_chart.npz)"
    )
    where.add_argument(
        "--shipped", action="store_true", help="rebuild the chart shipped inside the package (overwrites it)"
    )
    add_sweep_arguments(b, results_flag="--checkpoint")
    b.add_argument("--quiet", action="store_true", help="no progress bar")
    b.set_defaults(func=run_build)
    t = cmds.add_parser(
        "threshold",
        help="solve h1*(h3, h2) directly (every root, the outermost first); with --pi, the compliant one",
        description="Solve the rigid threshold h1*(h3, h2) directly; with --pi (and --zeta for the "
        "Kelvin-Voigt "
        "laws) the compliant threshold h1*(h3, h2; Pi, zeta) of the contact law --law, the rigid value "
        "beside it.",
    )
    t.add_argument("--h3", type=float, required=True, metavar="H3", help="eps in [0, 1)")
    t.add_argument("--h2", type=float, required=True, metavar="H2", help="h2 [deg]")
    t.add_argument(
        "--pi", type=float, metavar="P", help="compliant: Pi = sqrt(k/M0) T (omitted: the rigid chart)"
    )
    t.add_argument(
        "--zeta", type=float, metavar="Z", help="compliant: damping ratio on the local M0 (kv, kv-eq32)"
    )
    t.add_argument("--law", choices=("kv", "ln", "kv-eq32"), help="compliant: the contact law (default kv)")
    t.add_argument("--json", action="store_true", help="print one JSON object")
    t.set_defaults(func=run_threshold)
    q = cmds.add_parser(
        "plot",
        help="draw the chart (polar: radius h1, angle h2, one contour per h3)",
        description="Draw the rigid chart, or with --chart of a compliant chart (`chart build --compliant`) its "
        "layer at --pi and --zeta.",
    )
    q.add_argument("path", type=Path, metavar="PATH.png", help="output image (.png, .pdf or .svg)")
    q.add_argument("--chart", type=Path, metavar="NPZ", help="chart file (default: the shipped rigid one)")
    q.add_argument(
        "--pi", type=float, metavar="P", help="compliant chart: Pi of the layer (>= 2; inf: rigid)"
    )
    q.add_argument("--zeta", type=float, metavar="Z", help="compliant chart: zeta of the layer (in [0, 0.3])")
    q.add_argument(
        "--compliant-surface",
        choices=("conservative", "raw"),
        default="conservative",
        help="compliant chart: its conservative surface (default) or the raw interpolant",
    )
    q.set_defaults(func=run_plot)
    _register_validity(cmds)


def _register_validity(cmds: argparse._SubParsersAction) -> None:
    v = cmds.add_parser(
        "validity",
        help="agreement of the flypast criteria (charts, solver, simulated flypast) with steady running",
        description="Random designs in the default bounds at the reference scenario and each --stiffness: "
        "the steady rigid simulation (the truth: a loss in the steady revolutions after the first) against "
        "the rigid chart, the compliant chart (raw and conservative), the compliant flypast solver and the "
        "simulated flypast. Writes validity_map.md, .json and .png into --out (--sample stratified: "
        "validity_stratified.*; docs: models/chart).",
    )
    v.add_argument(
        "--sample",
        choices=("uniform", "stratified"),
        default="uniform",
        help="uniform designs in the box (default), or stratified by the rigid chart's physical margin: 80 %% "
        "within +-0.3 of the threshold",
    )
    v.add_argument(
        "--flypast-margin",
        action="store_true",
        help="also the simulated-flypast margin (critical clearance scale) of every flypast",
    )
    v.add_argument("--designs", type=int, default=2600, metavar="N", help="random designs (default 2600)")
    v.add_argument(
        "--stiffness",
        type=float,
        nargs="+",
        default=[1e8],
        metavar="K",
        help="contact stiffnesses [N/m] (default 1e8)",
    )
    v.add_argument("--seed", type=int, default=7, metavar="S", help="seed of the random designs (default 7)")
    v.add_argument(
        "--revolutions",
        type=float,
        default=21.0,
        metavar="N",
        help="revolutions of the steady simulation, the first discarded (default 21: 20 steady revolutions)",
    )
    v.add_argument("--friction", type=float, default=0.0, metavar="MU", help="joint friction (default 0)")
    v.add_argument(
        "--pin-radius", type=float, default=0.0, metavar="R", help="crank-pin radius [m] (default 0)"
    )
    v.add_argument(
        "--horizon", type=int, metavar="H", help="steady revolutions in which a loss counts (default: all)"
    )
    v.add_argument(
        "--out", type=Path, default=Path("results"), metavar="DIR", help="output directory (default: results)"
    )
    add_sweep_arguments(v, results_flag="--checkpoint")
    v.set_defaults(workers=2)
    v.add_argument("--quiet", action="store_true", help="no progress bar")
    v.set_defaults(func=run_validity)


def run_validity(args: argparse.Namespace) -> int:
    from ..haines.validity_report import report_paths, run_validity_map, write_validity_report

    for path in report_paths(args.out, args.sample):
        if path.exists():
            check_output_path(path)
    if args.sweep_out is not None:
        check_output_path(args.sweep_out, (".jsonl",))
    if args.workers is not None and not 1 <= args.workers <= 1024:
        raise CliError(f"--workers = {args.workers} must lie in [1, 1024]")
    top = 1_000_000 if args.sample == "uniform" else 100_000
    if not 1 <= args.designs <= top:
        raise CliError(f"--designs = {args.designs} must lie in [1, {top}] (--sample {args.sample})")
    from ..simulation.grid import MAX_REVOLUTIONS, check_run_arguments

    try:
        check_run_arguments(args.revolutions, 1.0, 8)
    except ValueError:
        raise CliError(
            f"--revolutions {args.revolutions}: must be a number in [2, {MAX_REVOLUTIONS:g}] (the first "
            "revolution is discarded, the rest is the steady window)"
        ) from None
    for flag, values in (
        ("--stiffness", args.stiffness),
        ("--friction", [args.friction]),
        ("--pin-radius", [args.pin_radius]),
    ):
        bad = [v for v in values if not math.isfinite(v)]
        if bad:
            raise CliError(f"{flag} {bad[0]}: must be a finite number")
    opts = sweep_options(args)
    opts["checkpoint"] = opts.pop("out")
    from ..render import require_matplotlib

    require_matplotlib()  # fail now, not after the sweep
    rows, summary, meta = run_validity_map(
        args.designs,
        args.stiffness,
        seed=args.seed,
        revolutions=args.revolutions,
        friction=args.friction,
        pin_radius=args.pin_radius,
        sample=args.sample,
        flypast_margin=args.flypast_margin,
        horizon=args.horizon,
        progress=not args.quiet,
        **opts,
    )
    paths = write_validity_report(args.out, rows, summary, meta)
    best = []
    for key, s in summary["by_stiffness"].items():
        name, c = max(s["confusion"].items(), key=lambda kv: kv[1]["agreement"])
        best.append(f"k = {key}: {name} {100 * c['agreement']:.1f} %")
    print(f"wrote {', '.join(str(p) for p in paths)} ({meta['wall_seconds']:.0f} s); best: {'; '.join(best)}")
    return 0


def run_build(args: argparse.Namespace) -> int:
    if args.workers is not None and not 1 <= args.workers <= 1024:
        raise CliError(f"--workers = {args.workers} must lie in [1, 1024]")
    if args.compliant:
        return _build_compliant(args)
    from ..haines.chart_build import build_chart
    from ..haines.chart_data import shipped_chart_path
    from ..haines.surface import threshold_surface

    out, opts = _build_outputs(args, shipped_chart_path, "chart.npz")
    chart = build_chart(progress=not args.quiet, **opts)
    surface = threshold_surface(chart)  # fails loudly if the data cannot make a surface
    chart.save(out)
    b = chart.metadata["build"]
    n_multi = int((chart.n_roots > 1).sum())
    print(
        f"wrote {out} ({chart.metadata['grid']['points']} points, {b['wall_seconds']:.1f} s on "
        f"{b['workers']} workers); "
        f"h1*(0) = {chart.h1_threshold[0].min():.4f}..{chart.h1_threshold[0].max():.4f}; "
        f"{n_multi} points with several roots; {len(chart.metadata['failures'])} failures; "
        f"surface {surface.f_nodes.shape[0]} x {surface.f_nodes.shape[1]} nodes"
    )
    return 0 if not chart.metadata["failures"] else 1


def _build_outputs(
    args: argparse.Namespace, shipped: Callable[[], Path], default: str
) -> tuple[Path, dict[str, Any]]:
    """The chart file of ``chart build`` (and its .json), its sweep checkpoint, checked before any work;
    the sweep options with the checkpoint under the build functions' name."""
    out = shipped() if args.shipped else (args.out or Path(default))
    check_output_path(out, (".npz",))
    check_output_path(out.with_suffix(".json"))
    if args.sweep_out is not None:
        check_output_path(args.sweep_out, (".jsonl",))
    opts = sweep_options(args)
    opts["checkpoint"] = opts.pop("out")
    return out, opts


def _build_compliant(args: argparse.Namespace) -> int:
    from ..haines.compliant_chart import build_compliant_chart, shipped_compliant_chart_path

    out, opts = _build_outputs(args, shipped_compliant_chart_path, "compliant_chart.npz")
    chart = build_compliant_chart(progress=not args.quiet, **opts)
    chart.save(out)
    b = chart.metadata["build"]
    print(
        f"wrote {out} ({b['nodes']} nodes, {b.get('wall_seconds', float('nan')):.1f} s); "
        f"{len(chart.metadata['failures'])} failures"
    )
    return 0 if not chart.metadata["failures"] else 1


def run_threshold(args: argparse.Namespace) -> int:
    from ..haines.flypast import h1_threshold

    if args.pi is None and (args.zeta is not None or args.law is not None):
        raise CliError("--zeta and --law apply to the compliant threshold: give --pi too")
    if args.pi is not None:
        return _compliant_threshold(args)
    th = h1_threshold(args.h3, args.h2, all_roots=True)
    if not th.success:
        raise CliError(f"threshold search failed at h3={args.h3}, h2={args.h2}: {th.message}")
    if args.json:
        print_json(
            {
                "h3": th.h3,
                "h2": th.h2,
                "h1_threshold": th.h1_threshold,
                "roots": list(th.roots),
                "n_runs": th.n_runs,
            }
        )
        return 0
    roots = ", ".join(f"{r:.6f}" for r in th.roots)
    print(f"h1*(h3={th.h3:g}, h2={th.h2:g} deg) = {th.h1_threshold:.6f}  (roots: {roots}; {th.n_runs} runs)")
    return 0


def _compliant_threshold(args: argparse.Namespace) -> int:
    from ..haines.compliant import CompliantContact, h1_threshold_compliant
    from ..haines.flypast import h1_threshold

    law = args.law or "kv"
    if law == "ln" and args.zeta is not None:
        raise CliError(
            "--zeta does not apply to --law ln (its damping comes from the restitution, c_r = 0.9)"
        )
    if law != "ln" and args.zeta is None:
        raise CliError(f"--law {law} needs --zeta (the damping ratio on the local M0, in [0, 10])")
    contact = CompliantContact(pi=args.pi, zeta=0.0 if args.zeta is None else args.zeta, law=law)
    th = h1_threshold_compliant(args.h3, args.h2, contact, all_roots=True)
    no_root = not th.success and math.isfinite(th.kept_down_to)
    if not th.success and not no_root:
        raise CliError(
            f"compliant threshold search failed at h3={args.h3}, h2={args.h2}, Pi={args.pi}: {th.message}"
        )
    rigid = h1_threshold(args.h3, args.h2)
    rigid_value = rigid.h1_threshold if rigid.success else math.nan
    if args.json:
        print_json(
            {
                "h3": th.h3,
                "h2": th.h2,
                "contact": contact.as_dict(),
                "h1_threshold": th.h1_threshold,
                "roots": list(th.roots),
                "kept_down_to": th.kept_down_to,
                "message": th.message,
                "method": th.method,
                "n_runs": th.n_runs,
                "h1_threshold_rigid": rigid_value,
            }
        )
        return 0
    head = f"h1*(h3={th.h3:g}, h2={th.h2:g} deg; {law}, Pi={args.pi:g}"
    head += ")" if law == "ln" else f", zeta={contact.zeta:g})"
    if no_root:
        print(f"{head}: no root, contact kept down to h1 = {th.kept_down_to:.6f} ({th.n_runs} runs)", end="")
    else:
        roots = ", ".join(f"{r:.6f}" for r in th.roots)
        print(f"{head} = {th.h1_threshold:.6f}  (roots: {roots}; {th.n_runs} runs)", end="")
    print(f"; rigid h1* = {rigid_value:.6f}")
    if th.method != "direct":
        print(f"  {th.message}")
    return 0


def run_plot(args: argparse.Namespace) -> int:
    check_output_path(args.path, (".png", ".pdf", ".svg"))
    from ..render import require_matplotlib

    plt = require_matplotlib()
    import numpy as np

    from ..haines.chart_data import load_chart
    from ..haines.hparams import haines_parameters
    from ..haines.surface import threshold_surface
    from ..params import REFERENCE_DESIGNS, preset

    if args.chart is not None and _is_compliant_chart(args.chart):
        return _plot_compliant(args, plt)
    if args.pi is not None or args.zeta is not None or args.compliant_surface != "conservative":
        raise CliError(
            "--pi, --zeta and --compliant-surface apply to a compliant chart (--chart FILE written by "
            "`chart build --compliant`)"
        )
    chart = load_chart(args.chart)
    surface = threshold_surface(chart)
    theta = np.radians(np.append(chart.h2, chart.h2[0] + 360.0))
    fig = plt.figure(figsize=(9.5, 7.0))
    ax = fig.add_subplot(projection="polar")
    cmap = plt.get_cmap("viridis")
    levels = [k for k, e in enumerate(chart.h3) if math.isclose(e * 10.0, round(e * 10.0), abs_tol=1e-9)]
    levels += [chart.h3.size - 1] if chart.h3.size - 1 not in levels else []
    for k in levels:
        r = np.append(chart.h1_threshold[k], chart.h1_threshold[k, 0])
        ax.plot(theta, r, color=cmap(chart.h3[k] / chart.h3[-1]), lw=1.1, label=f"h3 = {chart.h3[k]:.2f}")
    sc = preset("paper")
    fine = np.linspace(-180.0, 180.0, 721)
    colors = ("crimson", "darkorange", "royalblue", "darkviolet")
    for (name, cw), color in zip(REFERENCE_DESIGNS.items(), colors, strict=False):
        fp = haines_parameters(sc.with_design(cw.mass, cw.a, cw.b), surface=surface).critical_flypast
        verdict = "loss predicted" if fp.contact_lost_predicted else "contact kept"
        ax.plot(np.radians(fine), surface.h1_threshold(fp.h3, fine), "--", color=color, lw=0.9)
        ax.plot(
            math.radians(fp.h2),
            fp.h1,
            "x" if fp.contact_lost_predicted else "o",
            color=color,
            ms=9,
            mfc="none",
            mew=2,
            label=f"{name}: h1={fp.h1:.3f}, h3={fp.h3:.3f}\n  margin {fp.margin:+.3f}, {verdict}",
        )
    ax.set_rlim(0.0, float(np.nanmax(chart.h1_threshold)) * 1.4)
    ax.set_xlabel("angle: h2 [deg]; radius: h1", fontsize=8)
    ax.set_title(
        "Haines' design chart from the flypast equation: contours h1*(h2) of constant h3\n"
        "(contact lost inside a contour). Reference designs at their critical flypasts; dashed: the\n"
        "chart's conservative contour at each design's own h3 (x: loss predicted, o: contact kept)",
        fontsize=9,
    )
    return _save_chart_figure(fig, ax, args.path)


def _save_chart_figure(fig: Any, ax: Any, path: Path) -> int:
    """Legend beside the polar axes, then the figure written atomically to ``path`` (its suffix the format)."""
    import matplotlib.pyplot as plt

    ax.legend(loc="center left", bbox_to_anchor=(1.08, 0.5), fontsize=7)
    fig.tight_layout()
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=150, format=path.suffix.lstrip(".").lower())
    plt.close(fig)
    print(f"wrote {path}", file=sys.stderr)
    return 0


def _is_compliant_chart(path: Path) -> bool:
    """True when ``path`` is an .npz archive with the compliant chart's arrays (no pickle is ever loaded)."""
    import zipfile

    import numpy as np

    if not (path.is_file() and zipfile.is_zipfile(path)):
        return False
    try:
        with np.load(path, allow_pickle=False) as z:
            return {"pi", "zeta", "h1_rigid"} <= set(z.files)
    except (OSError, ValueError):
        return False


def _plot_compliant(args: argparse.Namespace, plt: Any) -> int:
    """One (Pi, zeta) layer of a compliant chart: contours h1*(h2) at its h3 nodes."""
    import numpy as np

    from ..haines.compliant_chart import compliant_surface, load_compliant_chart

    chart = load_compliant_chart(args.chart)
    lo_z, hi_z = float(chart.zeta[0]), float(chart.zeta[-1])
    if args.pi is None or args.zeta is None:
        raise CliError(
            f"{args.chart} is a compliant chart: give the layer to draw, --pi P (>= {chart.pi[0]:g}; inf: the "
            f"rigid limit) and --zeta Z (in [{lo_z:g}, {hi_z:g}])"
        )
    if not (args.pi >= chart.pi[0]):  # NaN fails too
        raise CliError(f"--pi {args.pi}: must be >= {chart.pi[0]:g} (the smallest tabulated Pi; inf allowed)")
    if not (lo_z <= args.zeta <= hi_z):
        raise CliError(f"--zeta {args.zeta}: must lie in [{lo_z:g}, {hi_z:g}] (the tabulated range)")
    surface = compliant_surface(chart, conservative=args.compliant_surface == "conservative")
    h2 = np.linspace(-180.0, 180.0, 721)
    fig = plt.figure(figsize=(8.5, 7.0))
    ax = fig.add_subplot(projection="polar")
    cmap = plt.get_cmap("viridis")
    rmax = 0.0
    for h3 in chart.h3:
        r = surface.h1_threshold(float(h3), h2, args.pi, args.zeta)
        rmax = max(rmax, float(np.nanmax(r)))
        ax.plot(np.radians(h2), r, color=cmap(h3 / chart.h3[-1]), lw=1.1, label=f"h3 = {h3:.3f}")
    ax.set_rlim(0.0, rmax * 1.1)
    ax.set_xlabel("angle: h2 [deg]; radius: h1", fontsize=8)
    ax.set_title(
        f"Compliant chart (Kelvin-Voigt), Pi = {args.pi:g}, zeta = {args.zeta:g}, {args.compliant_surface} "
        "surface:\ncontours h1*(h2) of constant h3 (contact lost inside a contour)",
        fontsize=9,
    )
    return _save_chart_figure(fig, ax, args.path)
