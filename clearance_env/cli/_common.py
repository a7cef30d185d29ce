"""Shared CLI pieces: a parser whose errors are one line, and scenario options."""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Sequence
from dataclasses import fields, replace
from pathlib import Path
from typing import Any, NoReturn

from ..params import CONTACT_LAWS, Scenario, preset
from ..simulation.registry import SIMULATORS, Simulator


class CliError(Exception):
    """A user error reported as one line with exit status 2."""


INTERRUPTED = 130
"""Exit status after Ctrl-C (128 + SIGINT, as a shell reports it)."""


def interrupt_message(exc: BaseException) -> str:
    """The one line printed after Ctrl-C: a sweep's own message (rows kept, where), else "interrupted"."""
    text = " ".join(str(exc).split())
    return text if text.startswith("interrupted") else "interrupted"


class CliParser(argparse.ArgumentParser):
    """ArgumentParser that reports usage errors as a single line (exit status 2).

    A value that starts with ``-`` (``--design -0.1,0,0``) reads as an option to argparse, which then reports
    "expected one argument"; the message adds how to pass it (``--design=-0.1,0,0``).
    """

    _argv: Sequence[str] = ()

    def parse_known_args(self, args: Sequence[str] | None = None, namespace: Any = None) -> Any:  # type: ignore[override]
        CliParser._argv = tuple(sys.argv[1:] if args is None else args)
        return super().parse_known_args(args, namespace)

    def error(self, message: str) -> NoReturn:
        match = re.fullmatch(r"argument ([-\w]+)(?:/[-\w]+)*: expected one argument", message)
        if match:
            flag = match.group(1)
            argv = list(CliParser._argv)
            after = [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == flag]
            if after and after[0].startswith("-"):
                message += f" (a value starting with '-' must be attached with '=': {flag}={after[0]})"
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def parse_design(text: str) -> tuple[float, float, float]:
    """``"m,a,b"`` -> three floats."""
    parts = text.split(",")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(
            f"--design expects m,a,b (three comma-separated numbers), got {text!r}"
        )
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--design expects numbers m,a,b, got {text!r}") from None
    return values  # type: ignore[return-value]


def add_scenario_options(parser: argparse.ArgumentParser, clearance: bool = True) -> None:
    """--config, --preset, --design, --omega and (``clearance``) --clearance."""
    g = parser.add_argument_group("scenario")
    g.add_argument(
        "--config",
        type=Path,
        metavar="FILE.toml",
        help="mechanism file (docs: design-cli): the linkage, its counterweights, clearance joint, contact and "
        "operating envelope (its centre); the options below override it",
    )
    g.add_argument(
        "--preset",
        help="reference scenario (default: paper, docs: reference-scenario); excludes --config",
    )
    g.add_argument(
        "--design",
        type=parse_design,
        metavar="m,a,b",
        help="the coupler's counterweight: mass [kg] and position (a, b) [m] from the coupler's centre of mass "
        "in its frame (x from A to B)",
    )
    g.add_argument(
        "--omega", type=float, metavar="W", help="crank speed [rad/s] (default: the file's or preset's, 100)"
    )
    if clearance:
        g.add_argument(
            "--clearance",
            type=float,
            metavar="E",
            help="radial clearance e [m] (default: the file's or preset's, 5e-5)",
        )


def add_clearance_joints_option(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """--clearance-joints A,B: clearance at several revolute joints (rigid model)."""
    parser.add_argument(
        "--clearance-joints",
        type=parse_joint_names,
        metavar="A,B",
        help="clearance at each of these revolute joints (comma-separated; the first is the scenario's joint, "
        "the others copy its clearance and contact unless the mechanism file's [clearance.NAME] table gives "
        "their own). Simulators: the rigid model (any joints), the flexible model (A and B of the slider-crank, "
        "one joint of another linkage); "
        "hparams: each joint on the charts with the others ideal. JSON output: 'joints' holds each joint's "
        "object, the top-level keys are the worst joint's",
    )


def parse_joint_names(text: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(","))
    if not names or any(not n for n in names):
        raise argparse.ArgumentTypeError(
            f"--clearance-joints expects comma-separated joint names such as A,B, got {text!r}"
        )
    return names


def with_clearance_joints(sc: Scenario, names: tuple[str, ...] | None) -> Scenario:
    """``sc`` with clearance at the joints ``names`` (None: unchanged): a joint already among
    ``sc.clearance_joints`` keeps its settings, a new one copies ``sc.joint``'s (clearance, contact, pin radius).
    CliError naming the joint and the allowed names on a bad name."""
    if names is None:
        return sc
    from dataclasses import replace

    have = {j.name: j for j in sc.clearance_joints}
    joints = [have.get(n, replace(sc.joint, name=n)) for n in names]
    try:
        return replace(sc, joint=joints[0], extra_joints=tuple(joints[1:]))
    except ValueError as exc:
        raise CliError(f"--clearance-joints {','.join(names)}: {' '.join(str(exc).split())}") from None


def study_from_args(args: argparse.Namespace) -> Any:
    """The :class:`clearance_env.robust.config.DesignStudy` of --config (read once), or None."""
    config = getattr(args, "config", None)
    if config is None:
        return None
    if getattr(args, "preset", None) is not None:
        raise CliError("--preset and --config exclude each other (a mechanism file names its own preset)")
    if getattr(args, "_study", None) is None:
        from ..robust.config import load_study

        args._study = load_study(config)
    return args._study


def base_scenario(args: argparse.Namespace) -> Scenario:
    """The scenario of --config (the mechanism file at its envelope's centre) or of --preset."""
    study = study_from_args(args)
    if study is not None:
        return study.scenario
    return preset("paper" if args.preset is None else args.preset)


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """Build the scenario; invalid values raise ValueError with the field and allowed range."""
    sc = base_scenario(args)
    if args.design is not None:
        sc = sc.with_design(*args.design)
    if args.omega is not None:
        sc = sc.with_omega(args.omega)
    if getattr(args, "clearance", None) is not None:
        sc = sc.with_clearance(args.clearance)
    return sc


def check_model_supports(sc: Scenario, model: str, flag: str = "--model", linkages: bool = False) -> None:
    """CliError when the link model ``model`` does not model the scenario's mechanism or clearance joints (the
    flexible links are the slider-crank's two beams with clearance at A and/or B; with ``linkages``, e.g. for
    ``simulate``, also any other mechanism of binary links with one clearance joint, the flexible linkage model of
    :mod:`clearance_env.flexible_linkage`, which refuses what it does not carry itself)."""
    from ..robust.mechanism_file import mechanism_type

    kind = mechanism_type(sc.mechanism)
    names = tuple(getattr(sc, "clearance_joint_names", (str(getattr(sc.joint, "name", "A")),)))
    if model == "flexible" and kind != "slider-crank":
        if not linkages:
            raise CliError(
                f"{flag} flexible models the slider-crank only here (this mechanism is a {kind}; "
                "'simulate --model flexible' models it): use rigid"
            )
        if len(names) > 1:
            raise CliError(
                f"{flag} flexible has one clearance joint for a {kind}; clearance at {', '.join(names)} needs "
                "--model rigid"
            )
        return
    if model not in ("rigid", "flexible") and len(names) > 1:
        raise CliError(
            f"{flag} {model} has one clearance joint; clearance at {', '.join(names)} "
            "(--clearance-joints or [clearance] joints) needs --model rigid"
        )
    if model == "flexible" and not set(names) <= {"A", "B"}:
        raise CliError(
            f"{flag} flexible has its clearance at A (the crank pin) and/or B (the wrist pin); the clearance "
            f"joints here are {', '.join(names)} (the mechanism file's [clearance] joint(s) or --clearance-joints): "
            "use --model rigid"
        )


def scenario_summary(sc: Scenario) -> dict[str, Any]:
    """``mechanism`` (its type), ``joint`` (the clearance joint) and every counterweight of a scenario."""
    from ..robust.mechanism_file import mechanism_type

    cws = getattr(sc, "counterweights", (sc.counterweight,))
    return {
        "mechanism": mechanism_type(sc.mechanism),
        "joint": str(getattr(sc.joint, "name", "A")),
        **({"clearance_joints": list(sc.clearance_joint_names)} if getattr(sc, "extra_joints", ()) else {}),
        "counterweights": [
            {"body": getattr(c, "body", "coupler"), "mass": c.mass, "a": c.a, "b": c.b}
            for c in cws
            if c.mass > 0.0
        ],
    }


def add_contact_options(g: argparse._ArgumentGroup) -> None:
    """--contact, --stiffness, --damping-ratio, --friction, --pin-radius."""
    g.add_argument("--contact", choices=CONTACT_LAWS, help="contact law (default: preset, kv)")
    g.add_argument("--stiffness", type=float, metavar="K", help="contact stiffness (N/m; N/m^1.5 for ln)")
    g.add_argument(
        "--damping-ratio", type=float, metavar="Z", help="Kelvin-Voigt damping ratio (default 0.1)"
    )
    g.add_argument("--friction", type=float, metavar="MU", help="joint friction coefficient (default 0)")
    g.add_argument(
        "--pin-radius", type=float, metavar="R", help="crank pin radius [m] for the friction (default 0)"
    )


def contact_scenario(args: argparse.Namespace) -> Scenario:
    """The scenario of the scenario and contact options."""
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
    if args.friction is not None:
        changes["friction"] = args.friction
    sc = sc.with_contact(**changes) if changes else sc
    if args.pin_radius is not None:
        sc = sc.with_pin_radius(args.pin_radius)
    _refuse_unused_contact_options(args, sc.joint.contact.law)
    return with_clearance_joints(sc, getattr(args, "clearance_joints", None))


def _refuse_unused_contact_options(args: argparse.Namespace, law: str) -> None:
    """CliError for a contact-law option that ``law`` has no parameter for (it would be silently ignored)."""
    from ..contact import CONTACT_LAWS as LAW_TABLE

    entry = LAW_TABLE[law]
    if args.damping_ratio is not None and not entry.damping_from_ratio:
        users = ", ".join(n for n, t in LAW_TABLE.items() if t.damping_from_ratio)
        raise CliError(
            f"--damping-ratio does not apply to --contact {law} ({entry.title}: no damping ratio); it applies "
            f"to --contact {users}"
        )


def _settings_fields(sim: Simulator) -> list[Any]:
    cls = sim.settings_class()
    return [] if cls is None else [f for f in fields(cls) if f.metadata.get("cli")]


def add_simulator_options(parser: argparse.ArgumentParser) -> None:
    """One option group per simulator with model settings, from the fields of its settings dataclass."""
    for sim in SIMULATORS.values():
        flds = _settings_fields(sim)
        if not flds:
            continue
        g = parser.add_argument_group(f"{sim.name} model (--model {sim.name})")
        for f in flds:
            md = f.metadata
            kw: dict[str, Any] = {
                "dest": f"{sim.name}__{f.name}",
                "default": argparse.SUPPRESS,
                "help": md["help"],
            }
            if md.get("action"):
                kw["action"] = md["action"]
            else:
                kw["type"] = md.get("parse") or (int if f.type in ("int", int) else float)
                kw["metavar"] = md.get("metavar")
            g.add_argument(md["cli"], **kw)


def simulator_settings(args: argparse.Namespace, sim: Simulator) -> dict[str, Any]:
    """Keyword arguments of ``sim`` from the options given; options of another simulator are refused. The flexible
    model starts from the mechanism file's ``[links]`` (--config), the options replacing its fields."""
    given = {k: v for k, v in vars(args).items() if "__" in k}
    for key in given:
        owner, name = key.split("__", 1)
        if owner != sim.name:
            flag = next(f.metadata["cli"] for f in _settings_fields(SIMULATORS[owner]) if f.name == name)
            raise CliError(f"{flag} applies to --model {owner} only")
    cls = sim.settings_class()
    if cls is None:
        return {}
    values = {key.split("__", 1)[1]: v for key, v in given.items()}
    study = study_from_args(args)
    if study is not None and sim.name == "flexible":
        return {sim.settings_argument: replace(study.links, **values)}  # type: ignore[dict-item]
    return {sim.settings_argument: cls(**values)}  # type: ignore[dict-item]


def _json_default(obj: Any) -> Any:
    try:
        import numpy as np

        if isinstance(obj, np.generic):
            return obj.item()
        if isinstance(obj, np.ndarray):
            return obj.tolist()
    except ImportError:  # pragma: no cover
        pass
    raise TypeError(f"not JSON serializable: {type(obj).__name__}")


def _finite_or_none(obj: Any) -> Any:
    """``obj`` with every non-finite float, also in nested dicts, lists and tuples, as None (JSON null)."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite_or_none(v) for v in obj]
    return obj


def print_json(payload: dict[str, Any]) -> None:
    """One JSON object on stdout (non-finite floats become null, keeping it valid JSON)."""
    print(json.dumps(_finite_or_none(payload), default=_json_default))


def format_table(header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)]
    line = "  ".join(h.rjust(w) for h, w in zip(header, widths, strict=True))
    out = [line, "-" * len(line)]
    out += ["  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    return "\n".join(out)
