"""Command-line interface ``clearance-env``.

Each sub-command lives in its own module exposing ``register(subparsers)``; the module list below is the
one place where sub-commands are wired in. Bad input exits with status 2 and a one-line message; Ctrl-C
with status 130 and one line (for a sweep: how many rows its results file keeps).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from ..sweep import is_interrupt
from . import chart as _chart
from . import design as _design
from . import hparams as _hparams
from . import nominal as _nominal
from . import policy as _policy
from . import reproduce as _reproduce
from . import scan as _scan
from . import simulate as _simulate
from ._common import INTERRUPTED, CliError, CliParser, interrupt_message

_SUBCOMMANDS = (
    _hparams,
    _nominal,
    _chart,
    _simulate,
    _scan,
    _reproduce,
    _design,
    _policy,
)

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    parser = CliParser(prog="clearance-env", description=__doc__.splitlines()[0])
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"clearance-env {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=CliParser)
    for module in _SUBCOMMANDS:
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the process exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (CliError, ValueError, ImportError, OSError) as exc:  # user or environment errors: one line
        message = " ".join(str(exc).split()) or type(exc).__name__
        print(f"clearance-env {args.command}: error: {message}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, SystemError) as exc:  # Ctrl-C: one line, the shell's status for SIGINT
        if not is_interrupt(exc):
            raise
        print(f"clearance-env {args.command}: {interrupt_message(exc)}", file=sys.stderr)
        return INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
