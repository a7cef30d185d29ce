"""Run every benchmark (or those whose module name contains one of the arguments) and print a table.

python -m benchmarks                 # all
python -m benchmarks nominal rigid   # only benchmarks/bench_nominal.py and bench_rigid.py
python -m benchmarks --check         # exit status 1 when a median misses its floor
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys
from pathlib import Path

from .harness import format_rows, machine_load, measure


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="substrings of the bench_*.py modules to run (default: all)")
    parser.add_argument("--check", action="store_true", help="exit with status 1 when a floor is missed")
    args = parser.parse_args(argv)
    here = Path(__file__).parent
    names = sorted(m.name for m in pkgutil.iter_modules([str(here)]) if m.name.startswith("bench_"))
    if args.names:
        names = [n for n in names if any(a in n for a in args.names)]
    start_load = machine_load()
    print(f"start: {start_load}", file=sys.stderr, flush=True)
    timings = []
    for name in names:
        module = importlib.import_module(f"benchmarks.{name}")
        for case in module.cases():
            t = measure(case)
            timings.append(t)
            load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
            print(f"  measured {case.name} (load {load:.2f})", file=sys.stderr, flush=True)
    print(format_rows(timings))
    missed = [t.case.name for t in timings if t.ok is False]
    print(f"\nat start: {start_load}\nat end:   {machine_load()}\n{len(missed)} floor(s) missed")
    return 1 if (args.check and missed) else 0


if __name__ == "__main__":
    sys.exit(main())
