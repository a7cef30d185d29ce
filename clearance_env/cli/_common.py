"""Shared CLI pieces: a parser whose errors are one line, and scenario options."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any, NoReturn

from ..params import Scenario, preset


class CliError(Exception):
    """A user error reported as one line with exit status 2."""


class CliParser(argparse.ArgumentParser):
    """ArgumentParser that reports usage errors as a single line (exit status 2)."""

    def error(self, message: str) -> NoReturn:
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


def add_scenario_options(parser: argparse.ArgumentParser) -> None:
    """--preset, --design, --omega, --clearance."""
    g = parser.add_argument_group("scenario")
    g.add_argument(
        "--preset", default="paper", help="reference scenario (default: paper, DESIGN.md section 1)"
    )
    g.add_argument(
        "--design",
        type=parse_design,
        metavar="m,a,b",
        help="counterweight mass [kg] and position (a, b) [m] from the coupler's centre of mass",
    )
    g.add_argument("--omega", type=float, metavar="W", help="crank speed [rad/s] (default: preset, 100)")
    g.add_argument(
        "--clearance", type=float, metavar="E", help="radial clearance e [m] (default: preset, 5e-5)"
    )


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """Build the scenario; invalid values raise ValueError with the field and allowed range."""
    sc = preset(args.preset)
    if args.design is not None:
        sc = sc.with_design(*args.design)
    if args.omega is not None:
        sc = sc.with_omega(args.omega)
    if args.clearance is not None:
        sc = sc.with_clearance(args.clearance)
    return sc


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
