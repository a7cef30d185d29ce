"""What two free cores give the multi-fidelity search, on a machine whose cores are not free: one envelope
evaluation of the committed paper design with its 4 dip windows (requirement 0.16), simulated serially with each
simulation's CPU time recorded, then replayed, serially and on 2 workers (the search's own
:class:`clearance_env.robust.envelope.Lookahead` schedule), by threads that sleep those times instead of
simulating (a simulation run ahead that the serial order never ran sleeps the mean time). A sleep needs no CPU,
so the other jobs' load does not enter; what is left out is the hand-over to a process (about a millisecond).

    python -m studies.search_workers_replay

Prints, for the committed design and two lighter ones (which fail the screening early), the simulator calls,
the serial time, the replayed serial and 2-worker times and the speed-up, and checks that every route gives the
same evaluation (docs: robust-design, "Worker processes of the search").
"""

from __future__ import annotations

import json
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import clearance_env.robust.envelope as envelope_module
import clearance_env.robust.methods as methods
from clearance_env.robust.config import load_study
from clearance_env.robust.envelope import RobustRequirement

REQUIRED = 0.16
"""The enforced requirement of the paper run's last search (``search_stages`` of its design.json)."""


def main() -> None:
    study = load_study("examples/paper.toml")
    committed = json.loads(Path("results/design_paper/design.json").read_text())
    dips = [methods.DipConstraint(**c) for c in committed["dip_constraints"]]
    x0 = [committed["design"][k] for k in ("m", "a", "b")]
    real = envelope_module.evaluate_point
    table: dict[tuple[Any, ...], tuple[Any, float]] = {}

    def recording(base, envelope, x, pt, *a, **k):  # type: ignore[no-untyped-def]
        c = time.process_time()
        r = real(base, envelope, x, pt, *a, **k)
        table[(tuple(float(v) for v in x), pt)] = (r, time.process_time() - c)
        return r

    def replay(base, envelope, x, pt, *a, **k):  # type: ignore[no-untyped-def]
        mean = sum(t for _, t in table.values()) / len(table)
        r, dt = table.get((tuple(float(v) for v in x), pt), (None, mean))
        time.sleep(dt)
        return r

    def search(workers: int, pool: Any = None) -> methods.EnvelopeSearch:
        s = methods.EnvelopeSearch(
            study.problem(),
            study.envelope,
            RobustRequirement(),
            "flexible",
            evaluate_options={"simulation_options": study.simulation_options("flexible")},
            workers=workers,
        )
        s.dips, s.required = list(dips), REQUIRED
        s._pool = pool  # the replay's threads instead of worker processes
        return s

    designs = {
        "committed design (complete)": x0,
        "m - 0.01 kg": [x0[0] - 0.01, *x0[1:]],
        "m - 0.03 kg": [x0[0] - 0.03, *x0[1:]],
    }
    try:
        for name, x in designs.items():
            envelope_module.evaluate_point = methods.evaluate_point = recording
            t = time.perf_counter()
            ev = search(1).evaluate(x, feasibility=True)
            serial = time.perf_counter() - t
            envelope_module.evaluate_point = methods.evaluate_point = replay
            t = time.perf_counter()
            ev_serial = search(1).evaluate(x, feasibility=True)
            serial_replay = time.perf_counter() - t
            with ThreadPoolExecutor(2) as pool:
                s2 = search(2, pool)
                t = time.perf_counter()
                ev_two = s2.evaluate(x, feasibility=True)
                two = time.perf_counter() - t
            print(
                f"{name}: {ev.simulator_calls} complete={ev.complete}; serial {serial:.1f} s, replayed "
                f"{serial_replay:.1f} s serial and {two:.1f} s on 2 workers (x{serial_replay / two:.2f}); run in "
                f"the workers {s2.lookahead_runs['runs']}, used {s2.lookahead_runs['used']}; same evaluation: "
                f"{ev == ev_serial == ev_two}"
            )
    finally:
        envelope_module.evaluate_point = methods.evaluate_point = real


if __name__ == "__main__":
    main()
