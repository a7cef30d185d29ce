"""``clearance-env hparams``: flypasts, Haines' h-parameters and both charts' predictions of designs."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from ..designs_file import read_designs_table
from ..haines.compliant_criteria import COMPLIANT_CRITERIA, ChartCriterion, CompliantCriterion
from ..haines.hparams import HainesAnalysis, haines_parameters, haines_parameters_batch
from ..params import Scenario
from ._common import (
    CliError,
    add_clearance_joints_option,
    add_contact_options,
    add_scenario_options,
    contact_scenario,
    format_table,
    print_json,
    scenario_summary,
)

OPTIONAL_COLUMNS = ("omega", "clearance")
"""Optional columns of a designs file (default: the scenario options)."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "hparams",
        help="flypasts and Haines h-parameters of the nominal mechanism, on the rigid and compliant charts",
        description="Locate every flypast of one revolution and print h1, h2, h3 (seed eq. 1), the rigid "
        "chart's "
        "prediction and, with the contact law's groups Pi and zeta, the compliant chart's (docs: "
        "models/chart).",
    )
    add_scenario_options(p)
    add_clearance_joints_option(p)
    g = p.add_argument_group("contact (enters the compliant chart through Pi and zeta)")
    add_contact_options(g)
    c = p.add_argument_group("compliant chart")
    c.add_argument(
        "--compliant-criterion",
        choices=(*COMPLIANT_CRITERIA, "none"),
        default="solver",
        help="solver: the compliant threshold solved at each flypast (every law; default); chart: the "
        "shipped "
        "Kelvin-Voigt table (kv only); none: rigid chart only",
    )
    c.add_argument(
        "--compliant-surface",
        choices=("conservative", "raw"),
        default="conservative",
        help="surface of the chart criterion (default conservative: never below the solved threshold in the "
        "interpolation study; raw: the interpolant, median error 0 but below the threshold at half the "
        "points)",
    )
    c.add_argument(
        "--simulated-flypast",
        action="store_true",
        help="also simulate each flypast with the rigid simulator from quasi-static contact (the validity "
        "map's best predictor: 99 %% agreement with steady running at the reference; ~30 ms a design); "
        "JSON key simulated_flypast",
    )
    p.add_argument(
        "--designs-file",
        type=Path,
        metavar="F.csv",
        help="many designs: a CSV file with a header and columns m,a,b (optional omega, clearance, name; "
        "'#' comment lines), as scan reads it; one result per row, in order",
    )
    p.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object (with --designs-file: one per line, per design)",
    )
    p.set_defaults(func=run)


def _criterion(args: argparse.Namespace) -> str | CompliantCriterion | None:
    if args.compliant_criterion == "none":
        if args.compliant_surface != "conservative":
            raise CliError("--compliant-surface applies to --compliant-criterion chart only")
        return None
    if args.compliant_criterion == "chart":
        return ChartCriterion(conservative=args.compliant_surface == "conservative")
    if args.compliant_surface != "conservative":
        raise CliError("--compliant-surface applies to --compliant-criterion chart only")
    return args.compliant_criterion


def read_designs(path: Path, base: Scenario) -> list[tuple[int, Scenario]]:
    """``(line number, scenario)`` of every row of a designs file (the reader every command shares,
    :mod:`clearance_env.designs_file`); ValueError naming the file, the line and the column."""
    out = []
    for r in read_designs_table(path, OPTIONAL_COLUMNS):
        try:
            sc = base.with_design(r.m, r.a, r.b)
            if "omega" in r.extra:
                sc = sc.with_omega(r.extra["omega"])
            if "clearance" in r.extra:
                sc = sc.with_clearance(r.extra["clearance"])
        except ValueError as exc:
            raise CliError(f"designs file {path}: line {r.line}: {exc}") from None
        out.append((r.line, sc))
    return out


def payload(sc: Scenario, ha: HainesAnalysis) -> dict[str, Any]:
    """The JSON object of one design (the same with and without ``--designs-file``)."""
    cw, ct = sc.counterweight, sc.joint.contact
    return {
        "flypasts": [f.as_dict() for f in ha.flypasts],
        "critical": ha.critical,
        "critical_compliant": ha.critical_compliant,
        "design": {"m": cw.mass, "a": cw.a, "b": cw.b, "Y0": cw.balancing_inertia},
        "omega": sc.omega,
        "clearance": sc.clearance,
        "contact": {"law": ct.law, "stiffness": ct.stiffness, "damping_ratio": ct.damping_ratio},
        "compliant_criterion": ha.compliant_criterion,
        "joint": str(getattr(sc.joint, "name", "A")),
        "conventions": {
            "h1": "R_u*/(Rdot_v*^(2/3) e^(1/3) M0^(1/3))",
            "h2": "2*eta [deg], eta from u towards v to the major axis of M_A",
            "margin": "f(h1, h2) - h3 on the shipped chart (seed eq. 33); critical = smallest",
            "physical_margin": "h1 / h1_threshold - 1, h1_threshold = h1*_chart(h3, h2)",
            "Pi": "sqrt(k/M0) T (sqrt(K e^n / F0) for ln)",
            "zeta": "c / (2 sqrt(k M0)), the damping ratio on the flypast's M0",
            "physical_margin_compliant": "h1 / h1_threshold_compliant - 1 (criterion: compliant_criterion); "
            "critical_compliant = smallest",
            "margin_compliant": "null: a seed-style margin in h3 is not defined on the compliant chart",
        },
    }


def _verdict(lost: bool) -> str:
    return "loss" if lost else "kept"


def _table(ha: HainesAnalysis, compact: bool) -> str:
    compliant = ha.compliant_criterion is not None
    rows = []
    for i, f in enumerate(ha.flypasts):
        row = [("*" if i == ha.critical else " ") + f"{f.crank_angle_deg:.3f}"]
        if not compact:
            row += [f"{f.Ru:.4g}", f"{f.Rdot_v:.4g}", f"{f.M0:.4f}"]
        row += [f"{f.h1:.4f}", f"{f.h2:.2f}", f"{f.h3:.4f}", f"{f.h1_threshold:.4f}"]
        row += [] if compact else [f"{f.margin:+.4f}"]
        row += [f"{f.physical_margin:+.4f}", _verdict(f.contact_lost_predicted)]
        if compliant and f.compliant is not None:
            c = f.compliant
            row += [f"{c.pi:.3f}", f"{c.zeta:.4f}", f"{c.h1_threshold:.4f}", f"{c.physical_margin:+.4f}"]
            row += [_verdict(c.contact_lost_predicted) + ("" if c.success else "?")]
        rows.append(row)
    header = ["crank [deg]"] + ([] if compact else ["Ru* [N]", "Rdot_v* [N/s]", "M0 [kg]"])
    header += ["h1", "h2 [deg]", "h3", "h1* chart"] + ([] if compact else ["margin"])
    header += ["phys. margin", "chart"]
    if compliant:
        header += ["Pi", "zeta", "h1* compl.", "phys. m. compl.", "compliant"]
    return format_table(header, rows)


def _warnings(ha: HainesAnalysis) -> list[str]:
    out = []
    for f in ha.flypasts:
        if f.extrapolated:
            out.append(
                f"warning: the flypast at {f.crank_angle_deg:.3f} deg has h3 = {f.h3:.4f} above the chart's solved "
                "range: its threshold and margins are extrapolated"
            )
        c = f.compliant
        if c is not None and (not c.success or c.message != "ok"):
            out.append(
                f"note: compliant threshold of the flypast at {f.crank_angle_deg:.3f} deg: {c.message}"
            )
    return out


def _describe(sc: Scenario, ha: HainesAnalysis) -> str:
    cw, ct = sc.counterweight, sc.joint.contact
    info = scenario_summary(sc)
    where = (
        ""
        if (info["mechanism"], info["joint"]) == ("slider-crank", "A")
        else (f"{info['mechanism']}, clearance at {info['joint']}; ")
    )
    text = where + (
        f"design m={cw.mass:g} kg, a={cw.a:g} m, b={cw.b:g} m (Y0={cw.balancing_inertia:.4g} kg m^2); "
        f"omega={sc.omega:g} rad/s; e={sc.clearance:g} m"
    )
    if ha.compliant_criterion is not None:
        damping = "" if ct.law == "ln" else f", zeta={ct.damping_ratio:g}"
        text += f"; contact {ct.law}, k={ct.stiffness:g}{damping}; compliant: {ha.compliant_criterion}"
    return text


def _simulated(sc: Scenario, ha: HainesAnalysis) -> dict[str, Any]:
    from ..haines.flypast_simulation import simulated_flypast_criterion

    return simulated_flypast_criterion(sc, ha).as_dict()


def _simulated_lines(sim: dict[str, Any]) -> list[str]:
    out = []
    for f in sim["flypasts"]:
        state = "lost" if f["contact_lost"] else "kept"
        if f["status"] != 0:
            state = f"failed ({f['message']}): a loss is predicted"
        out.append(
            f"simulated flypast at {f['crank_angle_deg']:.3f} deg: contact {state}, minimum force "
            f"{f['min_force_ratio']:.4f} of the mean nominal force"
        )
    verdict = "loss" if sim["contact_lost_predicted"] else "kept"
    return [*out, f"simulated flypast criterion: {verdict}"]


def _typed(args: argparse.Namespace) -> str:
    """The options that set Pi and zeta, as the user typed them."""
    pairs = (
        ("omega", args.omega),
        ("clearance", args.clearance),
        ("stiffness", args.stiffness),
        ("damping-ratio", args.damping_ratio),
    )
    return " ".join(f"--{name} {value:g}" for name, value in pairs if value is not None)


def _pi_range_error(args: argparse.Namespace, sc: Scenario, exc: ValueError, where: str = "") -> CliError:
    """The solver's Pi range error in terms of the options the user typed (Pi ~ 1 / omega, ~ sqrt(stiffness))."""
    from ..haines.compliant import PI_RUN_MAX, contact_groups
    from ..haines.compliant_criteria import scenario_contact

    contact = scenario_contact(sc)
    groups = [
        (contact_groups(f, contact).pi, f) for f in haines_parameters(sc).flypasts if math.isfinite(f.h1)
    ]
    pi, fp = max(groups, key=lambda t: t[0])
    law, k = sc.joint.contact.law, sc.joint.contact.stiffness
    return CliError(
        f"{where}{_typed(args) or 'the scenario'} with --contact {law} gives Pi = {pi:.4g} at the flypast at "
        f"{fp.crank_angle_deg:.1f} deg, above {PI_RUN_MAX:g}, the range of the compliant solver for this law (Pi "
        f"is proportional to 1/omega and to sqrt(stiffness)): use --omega >= {sc.omega * pi / PI_RUN_MAX:.3g} "
        f"rad/s, or --stiffness <= {k * (PI_RUN_MAX / pi) ** 2:.3g}, or --compliant-criterion none (law kv has no "
        "such limit: its threshold tends to the rigid one)"
    )


def _analyse(args: argparse.Namespace, sc: Scenario, criterion: Any, where: str = "") -> HainesAnalysis:
    try:
        return haines_parameters(sc, compliant=criterion)
    except ValueError as exc:
        if "largest Pi of a direct compliant run" in str(exc):
            raise _pi_range_error(args, sc, exc, where) from None
        if "outside the compliant chart" in str(exc):
            raise CliError(
                f"{where}{_typed(args) or 'the scenario'}: {exc} (Pi is proportional to 1/omega and to "
                "sqrt(stiffness))"
            ) from None
        raise


def run(args: argparse.Namespace) -> int:
    criterion = _criterion(args)
    base = contact_scenario(args)
    if base.extra_joints:
        if args.designs_file is not None:
            raise CliError(
                f"--designs-file takes one clearance joint; the scenario has clearance at "
                f"{', '.join(base.clearance_joint_names)} ([clearance] joints or --clearance-joints)"
            )
        return _run_several_joints(args, base, criterion)
    if args.designs_file is not None:
        if args.design is not None:
            raise CliError("--design and --designs-file exclude each other")
        items = read_designs(args.designs_file, base)
        scenarios = [sc for _, sc in items]
        try:
            analyses = haines_parameters_batch(scenarios, compliant=criterion)
        except ValueError as exc:
            if not any(
                s in str(exc) for s in ("largest Pi of a direct compliant run", "outside the compliant chart")
            ):
                raise
            for line, sc in items:  # the first design out of range, by line
                _analyse(args, sc, criterion, f"designs file {args.designs_file}: line {line}: ")
            raise
        for (line, sc), ha in zip(items, analyses, strict=True):
            sim = _simulated(sc, ha) if args.simulated_flypast else None
            if args.json:
                print_json(payload(sc, ha) | ({} if sim is None else {"simulated_flypast": sim}))
                continue
            print(f"[{args.designs_file.name} line {line}] {_describe(sc, ha)}")
            print(_table(ha, compact=True))
            for w in _warnings(ha) + ([] if sim is None else _simulated_lines(sim)):
                print(w)
            print()
        return 0
    ha = _analyse(args, base, criterion)
    sim = _simulated(base, ha) if args.simulated_flypast else None
    if args.json:
        print_json(payload(base, ha) | ({} if sim is None else {"simulated_flypast": sim}))
        return 0
    print(_describe(base, ha))
    print(_table(ha, compact=False))
    print("* critical flypast (smallest chart margin f - h3; phys. margin = h1 / h1* - 1)")
    if ha.compliant_criterion is not None:
        print(
            "compliant: h1* compl. = h1*(h3, h2; Pi, zeta), phys. m. compl. = h1 / h1* compl. - 1 "
            f"(criterion {ha.compliant_criterion}); critical: the flypast at "
            f"{ha.flypasts[ha.critical_compliant or 0].crank_angle_deg:.3f} deg"
        )
    for w in _warnings(ha) + ([] if sim is None else _simulated_lines(sim)):
        print(w)
    return 0


def _run_several_joints(args: argparse.Namespace, base: Scenario, criterion: Any) -> int:
    """Each clearance joint analysed with the other joints ideal, as Haines' theory assumes; the worst joint (the
    smallest critical chart margin) leads the JSON's top-level keys, ``joints`` holds every joint's object."""
    per_joint: dict[str, tuple[Scenario, HainesAnalysis, dict[str, Any] | None]] = {}
    for name in base.clearance_joint_names:
        sc = base.only_joint(name)
        ha = _analyse(args, sc, criterion, f"clearance joint {name}: ")
        per_joint[name] = (sc, ha, _simulated(sc, ha) if args.simulated_flypast else None)
    worst = min(per_joint, key=lambda n: per_joint[n][1].critical_flypast.margin)
    objects = {
        name: payload(sc, ha) | ({} if sim is None else {"simulated_flypast": sim})
        for name, (sc, ha, sim) in per_joint.items()
    }
    if args.json:
        print_json(
            objects[worst]
            | {
                "worst_joint": worst,
                "clearance_joints": list(base.clearance_joint_names),
                "joints": objects,
                "assumption": SEVERAL_JOINTS_NOTE,
            }
        )
        return 0
    for name, (sc, ha, sim) in per_joint.items():
        print(f"clearance joint {name} (the other joints ideal): {_describe(sc, ha)}")
        print(_table(ha, compact=True))
        for w in _warnings(ha) + ([] if sim is None else _simulated_lines(sim)):
            print(w)
        print()
    print(f"worst joint (smallest chart margin): {worst}")
    print(SEVERAL_JOINTS_NOTE)
    return 0


SEVERAL_JOINTS_NOTE = (
    "each joint is judged with the other joints ideal (Haines' assumption); a rattling joint can break contact at "
    "a joint that is safe alone: trust the mechanism only when every joint is predicted safe, and verify with the "
    "rigid simulation at every joint (docs: models/haines, Several clearance joints)"
)
