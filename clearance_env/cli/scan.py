"""``clearance-env scan``: many designs x operating conditions, one JSON line each (chart or a simulator)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .._io import check_output_path
from ..scan import SCAN_FIDELITIES, loss_table, read_designs_file, run_scan, scan_conditions
from ..simulation.grid import check_run_arguments
from ..simulation.registry import get_simulator
from ..sweep import add_sweep_arguments, sweep_options
from ._common import (
    CliError,
    add_simulator_options,
    check_model_supports,
    simulator_settings,
    study_from_args,
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "scan",
        help="contact of many designs at many conditions (chart or a simulator), one JSON line each",
        description="Every design of --designs-file at every combination of the condition lists (each list "
        "defaults to the mechanism file's (--config) or the preset's value), at one fidelity: 'chart' "
        "(Haines' rigid chart at every flypast: prediction and margins) or a simulator (statistics of one run "
        "from the centred start, the first revolution discarded). Rows are written to --out as they finish "
        "(JSONL, resumable: run the same command again to complete an interrupted scan) and are identical "
        "whatever the executor. "
        "Exit status 1 if a simulation failed (its row says why).",
    )
    p.add_argument(
        "--designs-file",
        type=Path,
        required=True,
        metavar="F.csv",
        help="CSV with a header m,a,b[,name]: counterweight mass [kg] and position [m]; '#' comments",
    )
    p.add_argument(
        "--config",
        type=Path,
        metavar="FILE.toml",
        help="mechanism file (docs: design-cli): its scenario at the envelope's centre replaces the preset "
        "(the designs set the coupler's counterweight)",
    )
    p.add_argument("--fidelity", choices=SCAN_FIDELITIES, required=True, help="chart, or a simulator")
    c = p.add_argument_group("conditions (the product of the lists is scanned)")
    c.add_argument(
        "--omega",
        type=float,
        nargs="+",
        metavar="W",
        help="crank speeds [rad/s] (default: the file's, or 100)",
    )
    c.add_argument(
        "--clearance",
        type=float,
        nargs="+",
        metavar="E",
        help="radial clearances [m] (default: the file's, or 5e-5)",
    )
    c.add_argument(
        "--stiffness",
        type=float,
        nargs="+",
        metavar="K",
        help="contact stiffnesses [N/m] (default: the file's, or 1e8)",
    )
    c.add_argument(
        "--damping-ratio", type=float, nargs="+", metavar="Z", help="contact damping ratios (default 0.1)"
    )
    c.add_argument(
        "--friction", type=float, nargs="+", metavar="MU", help="joint friction coefficients (default 0)"
    )
    c.add_argument("--pin-radius", type=float, nargs="+", metavar="R", help="crank-pin radii [m] (default 0)")
    s = p.add_argument_group("simulation (simulators only)")
    s.add_argument(
        "--revolutions",
        type=float,
        metavar="N",
        help="crank revolutions, >= 2, the first discarded (default 4)",
    )
    s.add_argument("--rtol", type=float, metavar="R", help="integrator tolerance (default: the simulator's)")
    add_simulator_options(p)
    add_sweep_arguments(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.sweep_out is None:
        raise CliError("--out FILE.jsonl is required (the rows are written there, resumable)")
    check_output_path(args.sweep_out, (".jsonl",))
    if args.workers is not None and not 1 <= args.workers <= 1024:
        raise CliError(f"--workers = {args.workers} must lie in [1, 1024]")
    designs = read_designs_file(args.designs_file)
    config = None
    study = study_from_args(args)  # checked here: one line naming the key
    if study is not None:
        check_model_supports(study.scenario, args.fidelity, "--fidelity", linkages=True)
        config = {"source": study.source, "text": args.config.read_text(encoding="utf-8")}
    conditions = scan_conditions(
        omega=args.omega,
        clearance=args.clearance,
        stiffness=args.stiffness,
        damping_ratio=args.damping_ratio,
        friction=args.friction,
        pin_radius=args.pin_radius,
    )
    kwargs: dict[str, object] = {}
    if args.fidelity == "chart":
        given = [f for f, v in (("--revolutions", args.revolutions), ("--rtol", args.rtol)) if v is not None]
        given += [k.split("__", 1)[1] for k in vars(args) if "__" in k]
        if given:
            raise CliError(f"--fidelity chart simulates nothing: {', '.join(given)} do not apply")
    else:
        revolutions = 4.0 if args.revolutions is None else args.revolutions
        try:
            check_run_arguments(revolutions, 1.0, 8)
        except ValueError as exc:
            raise CliError(f"--revolutions: {exc}") from None
        sim = get_simulator(args.fidelity)
        settings = simulator_settings(args, sim)
        kwargs = {
            "revolutions": revolutions,
            "options": None if args.rtol is None else sim.options_class()(rtol=args.rtol),
            "settings": settings.get(sim.settings_argument or "", None),
        }
    opts = sweep_options(args)
    rows = run_scan(
        designs, conditions, args.fidelity, progress=not args.quiet, config=config, **opts, **kwargs
    )  # type: ignore[arg-type]
    failed = sum(r["status"] != 0 for r in rows)
    lost = int(loss_table([r for r in rows if r["status"] == 0]).sum()) if len(rows) > failed else 0
    verdict = "predicted lost" if args.fidelity == "chart" else "lost"
    print(
        f"wrote {args.sweep_out}: {len(rows)} rows ({len(designs)} designs x {len(conditions)} conditions); "
        f"contact {verdict} in {lost} of {len(rows) - failed}; {failed} failed",
        file=sys.stderr,
    )
    return 0 if failed == 0 else 1
