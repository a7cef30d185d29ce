"""Accuracy and cost of the fast routes of the flexible simulator against the full FE model.

    python -m benchmarks.flexible_routes            # writes results/flexible_routes.{json,md}

Routes (each a `simulate_flexible` call, 4 revolutions, 1 transient, 3600 samples per revolution):

* ``converged``: the full FE model (2 + 4 quintic elements) at ``rtol`` = 3e-7, a hundred times below the
  default: the reference. The step count grows as ``rtol^(-1/3)`` and the errors as ``rtol^(2/3)`` (a second-order
  scheme), so its own error is about 2 % of the default's.
* ``full``: the full FE model at the default ``rtol`` = 3e-5 (what every other route is meant to replace).
* ``full, rtol r``: the same model at other tolerances (how the error and the cost follow ``rtol``).
* ``full, rho_inf 1``: the default tolerance without numerical damping (spectral radius 1 instead of 0.8).
* ``modal m``: each link Craig-Bampton reduced to ``m`` fixed-interface modes (``FlexibleLinks(modes=m)``).
* ``modal m, rtol r``: the reduction with a relaxed local error tolerance (fewer steps).
* ``full, rtol r``: the relaxed tolerance alone.

Points: the seed's original design and the margin-1.4 design at 100 rad/s, 50 um; the robust design at
95 rad/s, 300 um, k = 1e8 N/m (a narrow resonance dip, small minimum force) and at 100 rad/s, 300 um. A route
passes at a point when its minimum and maximum contact force are within 0.5 % of the reference's (or
``ABS_TOL`` N for small forces) and its loss and impact counts are the reference's. The minimum force's error
is also given as a fraction of the mean nominal bearing force: the error of the contact margin the verification
judges (its steady-state tolerance is 0.01 of that force).

Second part: the cost of one step of the full model and of ``modal 3`` (original design), piece by piece: the
system built as the reduced ``M, C, K`` then ``S`` (:func:`clearance_env.flexible._assemble`,
:func:`~clearance_env.flexible._alpha_system`) and solved by dense elimination (the former route), against the
link-by-link build and per-block dense solve the kernel uses (:func:`~clearance_env.flexible._alpha_system_links`,
:func:`~clearance_env.flexible._solve_blocks`: the same numbers); the whole call divided by its linear solves.
Thread CPU seconds, the smallest of repeated loops (a shared machine inflates the others).

Third part: warm starts over a speed sweep (:func:`clearance_env.flexible.simulate_flexible_sweep`) against
cold starts with 1 and 10 transient revolutions. CPU seconds (``time.process_time``, robust to a loaded
machine) are reported for each call; the benchmark rows (``python -m benchmarks flexible``) give wall medians.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

from clearance_env import flexible as fx
from clearance_env.flexible import FlexibleLinks, FlexibleOptions, simulate_flexible, simulate_flexible_sweep
from clearance_env.nominal import mean_bearing_force
from clearance_env.params import preset

REL_TOL = 0.005
ABS_TOL = 0.05
"""Absolute force tolerance [N] at small forces (a 3.6 N dip: 1.4 %)."""

ORIGINAL = preset("paper")
MARGIN_14 = ORIGINAL.with_design(0.1605, -0.1177, -0.0542)
ROBUST = ORIGINAL.with_design(0.14666, -0.12613, -0.03911)
POINTS = {
    "original, 100 rad/s, 50 um": ORIGINAL,
    "margin-1.4, 100 rad/s, 50 um": MARGIN_14,
    "robust, 95 rad/s, 300 um, 1e8 N/m": ROBUST.with_omega(95.0)
    .with_clearance(300e-6)
    .with_contact(stiffness=1e8),
    "robust, 100 rad/s, 300 um, 1e8 N/m": ROBUST.with_clearance(300e-6).with_contact(stiffness=1e8),
}
ROUTES: dict[str, tuple[FlexibleLinks, FlexibleOptions]] = {
    "converged": (FlexibleLinks(), FlexibleOptions(rtol=3e-7)),
    "full": (FlexibleLinks(), FlexibleOptions()),
    "full, rtol 3e-6": (FlexibleLinks(), FlexibleOptions(rtol=3e-6)),
    "full, rtol 1e-5": (FlexibleLinks(), FlexibleOptions(rtol=1e-5)),
    "full, rtol 5e-5": (FlexibleLinks(), FlexibleOptions(rtol=5e-5)),
    "full, rtol 1e-4": (FlexibleLinks(), FlexibleOptions(rtol=1e-4)),
    "full, rho_inf 1": (FlexibleLinks(), FlexibleOptions(spectral_radius=1.0)),
    **{f"modal {m}": (FlexibleLinks(modes=m), FlexibleOptions()) for m in (0, 1, 2, 3, 4, 6)},
    "modal 2, rtol 1e-4": (FlexibleLinks(modes=2), FlexibleOptions(rtol=1e-4)),
    "modal 3, rtol 1e-4": (FlexibleLinks(modes=3), FlexibleOptions(rtol=1e-4)),
    "modal 3, rtol 3e-4": (FlexibleLinks(modes=3), FlexibleOptions(rtol=3e-4)),
}


def _row(res) -> dict[str, float]:  # type: ignore[no-untyped-def]
    s = res.statistics
    return {
        "status": int(res.status),
        "min_force": float(s.min_contact_force),
        "max_force": float(s.max_contact_force),
        "losses_per_revolution": [int(x) for x in s.losses_per_revolution],
        "impacts_per_rev": float(s.impacts_per_rev),
        "steps": int(res.nsteps),
        "rejected": int(res.nrejected),
        "dofs": int(res.extras["model"].n_dofs),
        "min_midspan_deflection_um": float(np.min(res.extras["midspan_deflection"]) * 1e6),
    }


def _timed(fn):  # type: ignore[no-untyped-def]
    t0 = time.process_time()
    out = fn()
    return out, time.process_time() - t0


def _force_ok(got: float, ref: float) -> bool:
    return abs(got - ref) <= max(REL_TOL * abs(ref), ABS_TOL)


def routes() -> dict[str, dict[str, dict[str, object]]]:
    table: dict[str, dict[str, dict[str, object]]] = {}
    simulate_flexible(ORIGINAL, links=FlexibleLinks(modes=2))  # compile outside the timings
    for pname, sc in POINTS.items():
        table[pname] = {}
        for rname, (links, opts) in ROUTES.items():
            res, cpu = _timed(
                lambda sc=sc, links=links, opts=opts: simulate_flexible(sc, links=links, options=opts)
            )
            row = _row(res)
            row["cpu_s"] = cpu
            table[pname][rname] = row
            print(
                f"  {pname:36s} {rname:22s} {cpu:7.3f} s  Fmin {row['min_force']:.4f}",
                file=sys.stderr,
                flush=True,
            )
        ref = table[pname]["converged"]
        f_mean = mean_bearing_force(sc)
        for row in table[pname].values():
            row["min_force_margin_err"] = (row["min_force"] - ref["min_force"]) / f_mean  # type: ignore[operator]
            row["min_force_rel_err"] = row["min_force"] / ref["min_force"] - 1.0  # type: ignore[operator]
            row["max_force_rel_err"] = row["max_force"] / ref["max_force"] - 1.0  # type: ignore[operator]
            row["pass"] = bool(
                row["status"] == 0
                and _force_ok(row["min_force"], ref["min_force"])  # type: ignore[arg-type]
                and _force_ok(row["max_force"], ref["max_force"])  # type: ignore[arg-type]
                and row["losses_per_revolution"] == ref["losses_per_revolution"]
                and row["impacts_per_rev"] == ref["impacts_per_rev"]
            )
    return table


@njit(cache=True)
def _step_pieces(km, sch, n_loops, piece):  # type: ignore[no-untyped-def]
    """``n_loops`` builds (and solves) of the step system at successive times: piece 0 the nominal motion and the
    geometric-stiffness coefficients, 1 the assembled route (``M, C, K``, ``S``), 2 it with the dense solve, 3 the
    link-by-link build, 4 it with the block solve."""
    nc, npl = km.crank.mass.shape[0], km.coupler.mass.shape[0]
    nmax, n = max(nc, npl), km.dof_scale.size
    wk = np.zeros((12, nmax, nmax))
    mats = (np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n)), np.zeros(n))
    S, sol = np.zeros((n, n)), np.zeros((n, 3))
    d, qs, vs = np.zeros(n), np.zeros(n), np.zeros(n)
    U, V, A, a = np.full(n, 1e-6), np.full(n, 1e-4), np.ones(n), np.ones(n)
    pat = km.pattern
    lws = (
        fx._link_step_workspace(nc, pat.crank.free.size, 3, km.crank.geometric_values.shape[0]),
        fx._link_step_workspace(npl, pat.coupler.free.size, 3, km.coupler.geometric_values.shape[0]),
    )
    acc = 0.0
    for k in range(n_loops):
        t, h = 1.7e-5 * k, 1.7e-5
        if piece == 0:
            acc += fx._geometric_coefficients(t, km)[0]
        elif piece <= 2:
            fx._assemble(t, km, wk, *mats)
            fx._alpha_system(h, U, V, A, a, mats, sch, S, sol, d, qs, vs)
            if piece == 2:
                sol[:, 1:] = 1.0
                fx._solve_dense(S, sol)
        else:
            fx._alpha_system_links(t, h, U, V, A, a, km, lws, sch, sol, d, qs, vs)
            if piece == 4:
                sol[:, 1:] = 1.0
                fx._solve_blocks(pat, lws, sol)
        acc += sol[0, 0]
    return acc


STEP_PIECES = (
    "nominal motion, geometric coefficients",
    "assembled M, C, K, then S and residual",
    "assembled, + dense solve (former route)",
    "link-by-link S blocks and residual",
    "link-by-link, + dense solve per link block (kernel)",
)


def step_costs(n_loops: int = 4000, repeats: int = 15) -> dict[str, dict[str, float]]:
    """Microseconds per step of each piece (:func:`_step_pieces`) and of whole calls, full model and modal 3."""
    out: dict[str, dict[str, float]] = {}
    sch = fx.GeneralizedAlpha.from_spectral_radius(FlexibleOptions().spectral_radius)
    for name, links in (("full", FlexibleLinks()), ("modal 3", FlexibleLinks(modes=3))):
        km = fx.kernel_model(ORIGINAL, fx.build_flexible_model(ORIGINAL, links))
        row: dict[str, float] = {}
        for piece, label in enumerate(STEP_PIECES):
            _step_pieces(km, sch, 10, piece)
            best = np.inf
            for _ in range(repeats):
                t0 = time.thread_time()
                _step_pieces(km, sch, n_loops, piece)
                best = min(best, time.thread_time() - t0)
            row[label] = best / n_loops * 1e6
        best, res = np.inf, None
        for _ in range(5):
            t0 = time.thread_time()
            res = simulate_flexible(ORIGINAL, links=links)
            best = min(best, time.thread_time() - t0)
        assert res is not None
        row["whole call [s]"] = best
        row["whole call per linear solve"] = best / res.nfev * 1e6
        row["linear solves"] = float(res.nfev)
        out[name] = row
        print(f"  step costs {name}: {row}", file=sys.stderr, flush=True)
    return out


SWEEPS = {
    "original, 50 um": (ORIGINAL, [float(w) for w in np.arange(95.0, 100.5, 1.0)]),
    "robust, 300 um, 1e8 N/m": (
        ROBUST.with_clearance(300e-6).with_contact(stiffness=1e8),
        [float(w) for w in np.arange(90.0, 100.5, 1.0)],
    ),
}
SWEEP_LINKS = FlexibleLinks(modes=3)
COLD_TRANSIENTS = (1.0, 10.0)


def warm_starts(design, omegas: list[float]) -> dict[str, object]:  # type: ignore[no-untyped-def]
    """Warm-started sweep against cold starts with 1 and 10 transient revolutions (3 steady revolutions each)."""
    sweep, cpu_warm = _timed(lambda: simulate_flexible_sweep(design, omegas, links=SWEEP_LINKS))
    rows = []
    cpu_cold = dict.fromkeys(COLD_TRANSIENTS, 0.0)
    for w, warm in zip(omegas, sweep, strict=True):
        row: dict[str, object] = {"omega": w, "warm": _row(warm)}
        for tr in cpu_cold:
            res, cpu = _timed(
                lambda tr=tr, w=w: simulate_flexible(
                    design.with_omega(w), links=SWEEP_LINKS, revolutions=3.0 + tr, transient_revolutions=tr
                )
            )
            cpu_cold[tr] += cpu
            row[f"cold_{tr:g}"] = _row(res)
        rows.append(row)
        print(f"  sweep {w:6.1f} rad/s", file=sys.stderr, flush=True)
    return {
        "links": "modal 3",
        "omegas": omegas,
        "warm_transient_revolutions": 0.5,
        "cpu_s": {"warm": cpu_warm, **{f"cold_{tr:g}": c for tr, c in cpu_cold.items()}},
        "rows": rows,
    }


def _markdown(table: dict, sweeps: dict, costs: dict | None = None, load: float = float("nan")) -> str:  # type: ignore[type-arg]
    lines = [
        "# Flexible simulator: fast routes against the full FE model",
        "",
        "Generated by `python -m benchmarks.flexible_routes`. Reference: the converged run (the full FE model at",
        f"rtol 3e-7, 1/100 of the default). Pass: min and max contact force within {REL_TOL:.1%} (or {ABS_TOL} N)",
        "and the same loss and impact counts. `err/F_mean`: the min force's error over the mean nominal bearing",
        "force (the contact margin's error; the verification's steady-state tolerance is 0.01). CPU seconds of",
        f"one call (process time; 1-minute load average {load:.1f} on {os.cpu_count()} CPUs when the run started).",
        "",
    ]
    for pname, rows in table.items():
        lines += [
            f"## {pname}",
            "",
            "| route | DOFs | steps | CPU s | F_min [N] | err | err/F_mean | F_max [N] | err | losses/rev | "
            "impacts/rev | pass |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for rname, r in rows.items():
            lines.append(
                f"| {rname} | {r['dofs']} | {r['steps']} | {r['cpu_s']:.3f} | {r['min_force']:.4f} | "
                f"{r['min_force_rel_err']:+.3%} | {r['min_force_margin_err']:+.1e} | {r['max_force']:.3f} | "
                f"{r['max_force_rel_err']:+.3%} | "
                f"{r['losses_per_revolution']} | {r['impacts_per_rev']:.2f} | {'yes' if r['pass'] else 'NO'} |"
            )
        lines.append("")
    if costs:
        names = list(costs)
        lines += [
            "## Cost of one step (original design, 100 rad/s)",
            "",
            "Microseconds of thread CPU time per step, the smallest of repeated loops (`step_costs`): the system",
            "built by the former route (reduced `M, C, K`, then `S`) or link by link (the kernel's route, the same",
            "numbers), with and without the linear solve (residual and two unit joint loads); the whole call",
            "(integration with the contact Newton iteration, error control, event location and samples, statistics,",
            "result; repeated calls of one design, so the model is built once; the driving torque and guide force",
            "at the samples are computed only when read, and are not read here) divided by its linear solves.",
            "",
            "| piece | " + " | ".join(names) + " |",
            "|---|" + "---|" * len(names),
        ]
        for label in (*STEP_PIECES, "whole call per linear solve"):
            lines.append(f"| {label} | " + " | ".join(f"{costs[n][label]:.2f}" for n in names) + " |")
        lines.append(
            "| whole call [s] | " + " | ".join(f"{costs[n]['whole call [s]']:.3f}" for n in names) + " |"
        )
        lines.append(
            "| linear solves | " + " | ".join(f"{costs[n]['linear solves']:.0f}" for n in names) + " |"
        )
        lines.append("")
    for sname, sweep in sweeps.items():
        c = sweep["cpu_s"]
        lines += [
            f"## Warm starts: {sname}, {sweep['links']}, {len(sweep['omegas'])} speeds",
            "",
            f"Warm: each point from its predecessor's final state, {sweep['warm_transient_revolutions']} transient",
            "revolution; cold: from rest with 1 or 10 transient revolutions; 3 steady revolutions each. CPU s: warm",
            f"sweep {c['warm']:.2f}, cold 1 {c['cold_1']:.2f}, cold 10 {c['cold_10']:.2f}.",
            "",
            "| omega | F_min warm | cold 1 | cold 10 | F_max warm | cold 1 | cold 10 | losses/rev warm, cold 10 |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in sweep["rows"]:
            w, c1, c3 = r["warm"], r["cold_1"], r["cold_10"]
            lines.append(
                f"| {r['omega']:.0f} | {w['min_force']:.4f} | {c1['min_force']:.4f} | {c3['min_force']:.4f} | "
                f"{w['max_force']:.3f} | {c1['max_force']:.3f} | {c3['max_force']:.3f} | "
                f"{w['losses_per_revolution']}, {c3['losses_per_revolution']} |"
            )
        lines.append("")
    return "\n".join(lines) + "\n"


def main() -> int:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    table = routes()
    costs = step_costs()
    sweeps = {name: warm_starts(design, omegas) for name, (design, omegas) in SWEEPS.items()}
    out = Path(__file__).resolve().parents[1] / "results"
    out.mkdir(exist_ok=True)
    doc = {
        "load_average": load,
        "cpus": os.cpu_count(),
        "routes": table,
        "step_costs_us": costs,
        "warm_starts": sweeps,
    }
    (out / "flexible_routes.json").write_text(json.dumps(doc, indent=1) + "\n")
    (out / "flexible_routes.md").write_text(_markdown(table, sweeps, costs, load))
    print(_markdown(table, sweeps, costs, load))
    return 0


if __name__ == "__main__":
    sys.exit(main())
