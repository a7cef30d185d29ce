"""Run every benchmark (or those whose module name contains one of the arguments) and print a table.

python -m benchmarks            # all
python -m benchmarks nominal    # only benchmarks/bench_nominal.py
"""

from __future__ import annotations

import importlib
import pkgutil
import sys
from pathlib import Path

from .harness import format_rows, measure


def main(argv: list[str]) -> int:
    here = Path(__file__).parent
    names = sorted(m.name for m in pkgutil.iter_modules([str(here)]) if m.name.startswith("bench_"))
    if argv:
        names = [n for n in names if any(a in n for a in argv)]
    timings = []
    for name in names:
        module = importlib.import_module(f"benchmarks.{name}")
        for case in module.cases():
            t = measure(case)
            timings.append(t)
            print(f"  measured {case.name}", file=sys.stderr, flush=True)
    print(format_rows(timings))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
