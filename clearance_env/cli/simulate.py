"""``clearance-env simulate``: clearance-joint dynamics with rigid (or flexible) links."""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from ..events import SimulationResult
from ..flexible import FlexibleLinks, simulate_flexible
from ..params import CONTACT_LAWS, Scenario
from ..rigid import simulate_rigid
from ._common import CliError, add_scenario_options, print_json, scenario_from_args

MODELS = ("rigid", "flexible")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "simulate",
        help="simulate the mechanism with the clearance joint",
        description="Simulate the clearance joint from the centred start; statistics over the "
        "steady revolutions (the first is discarded).",
    )
    p.add_argument("--model", choices=MODELS, default="rigid", help="link model (default: rigid)")
    add_scenario_options(p)
    g = p.add_argument_group("simulation")
    g.add_argument(
        "--revolutions", type=float, default=4.0, metavar="N", help="crank revolutions (default 4)"
    )
    g.add_argument("--contact", choices=CONTACT_LAWS, help="contact law (default: preset, kv)")
    g.add_argument("--stiffness", type=float, metavar="K", help="contact stiffness (N/m; N/m^1.5 for ln)")
    g.add_argument(
        "--damping-ratio", type=float, metavar="Z", help="Kelvin-Voigt damping ratio (default 0.1)"
    )
    f = p.add_argument_group("flexible links (--model flexible)")
    f.add_argument("--elements-crank", type=int, default=2, metavar="N", help="crank elements (default 2)")
    f.add_argument(
        "--elements-coupler", type=int, default=4, metavar="N", help="coupler elements (default 4)"
    )
    f.add_argument("--youngs-modulus", type=float, default=207e9, metavar="E", help="[Pa] (default 207e9)")
    f.add_argument(
        "--depth",
        type=float,
        default=0.005,
        metavar="D",
        help="in-plane depth of the link sections [m] (default 0.005)",
    )
    f.add_argument("--no-clearance", action="store_true", help="ideal joint A (pin tied, no contact)")
    o = p.add_argument_group("output")
    o.add_argument("--json", action="store_true", help="print one JSON object")
    o.add_argument("--csv", type=Path, metavar="PATH", help="write the sampled time history as CSV")
    o.add_argument("--plot", type=Path, metavar="PATH", help="write contact-force figures (PNG)")
    p.set_defaults(func=run)


def contact_scenario(args: argparse.Namespace) -> Scenario:
    sc = scenario_from_args(args)
    changes: dict[str, object] = {}
    if args.contact is not None:
        changes["law"] = args.contact
        if args.stiffness is None:
            changes["stiffness"] = None  # the new law's default
    if args.stiffness is not None:
        changes["stiffness"] = args.stiffness
    if args.damping_ratio is not None:
        changes["damping_ratio"] = args.damping_ratio
    return sc.with_contact(**changes) if changes else sc


def summary(sc: Scenario, res: SimulationResult) -> dict[str, object]:
    st = res.statistics
    cw = sc.counterweight
    contact = res.extras["contact"]
    return {
        "model": res.model,
        "status": res.status,
        "message": res.message,
        "success": res.success,
        **st.as_dict(),
        "wall_time_s": res.extras["wall_time_s"],
        "nfev": res.nfev,
        "nsteps": res.nsteps,
        "design": {"m": cw.mass, "a": cw.a, "b": cw.b},
        "omega": sc.omega,
        "clearance": sc.clearance,
        "contact": {
            "law": contact.law,
            "stiffness": contact.stiffness,
            "damping": contact.damping,
            "restitution": contact.restitution if contact.law == "ln" else None,
        },
    }


def write_csv(path: Path, res: SimulationResult) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(
            [
                "t_s",
                "crank_angle_deg",
                "Fx_N",
                "Fy_N",
                "Fn_N",
                "penetration_m",
                "in_contact",
                "driving_torque_Nm",
                "slider_force_N",
            ]
        )
        for row in zip(
            res.t,
            res.crank_angle_deg,
            res.contact_force[:, 0],
            res.contact_force[:, 1],
            res.normal_force,
            res.penetration,
            res.in_contact.astype(int),
            res.driving_torque,
            res.slider_force,
            strict=True,
        ):
            w.writerow([f"{v:.9g}" if isinstance(v, float | np.floating) else v for v in row])


def run(args: argparse.Namespace) -> int:
    sc = contact_scenario(args)
    if not (np.isfinite(args.revolutions) and 1.0 < args.revolutions <= 1000.0):
        raise CliError(f"--revolutions = {args.revolutions!r} must lie in (1, 1000] (the first is transient)")
    if args.model == "flexible":
        links = FlexibleLinks(
            youngs_modulus=args.youngs_modulus,
            depth=args.depth,
            elements_crank=args.elements_crank,
            elements_coupler=args.elements_coupler,
            clearance=not args.no_clearance,
        )
        res = simulate_flexible(sc, links=links, revolutions=args.revolutions)
    else:
        if args.no_clearance:
            raise CliError("--no-clearance applies to --model flexible only")
        res = simulate_rigid(sc, revolutions=args.revolutions)
    if args.csv is not None:
        write_csv(args.csv, res)
    if args.plot is not None:
        from ..render import plot_contact_force

        label = f"{res.model} links, " + (
            "ideal joint" if args.no_clearance else f"clearance {sc.clearance:g} m"
        )
        plot_contact_force(sc, {label: res}, args.plot)
    data = summary(sc, res)
    if res.model == "flexible":
        steady = res.t >= res.t[-1] - (args.revolutions - 1.0) * 2.0 * np.pi / sc.omega - 1e-12
        defl = res.extras["midspan_deflection"][steady]
        data["midspan_deflection_min"] = float(defl.min()) if defl.size else None
        data["midspan_deflection_max"] = float(defl.max()) if defl.size else None
        data["first_bending_frequency"] = res.extras["first_bending_frequency"]
        data["clearance_joint"] = not args.no_clearance
    if args.json:
        print_json(data)
    else:
        st = res.statistics
        print(f"{res.model} model: {res.message} ({res.nsteps} steps, {data['wall_time_s']:.3f} s)")
        print(
            f"  contact-loss events per revolution: {st.loss_events_per_rev:.3g}"
            + (f" (first at {st.first_loss_crank_angle_deg:.1f} deg)" if st.contact_lost else "")
        )
        print(f"  free-flight fraction: {st.free_flight_fraction:.4g}")
        print(
            f"  contact force min / max: {st.min_contact_force:.4g} / {st.max_contact_force:.4g} N; "
            f"peak impact {st.peak_impact_force:.4g} N"
        )
    return 0 if res.success else 1
