r"""Validity map: how often each flypast criterion predicts what steady running does, against Pi.

Truth. The steady rigid-link simulation (:func:`clearance_env.rigid.simulate_rigid`, the exact 2-DOF model of
eq. 4.1) from the centred start, the first revolution discarded, ``revolutions - 1`` steady revolutions
(default 20); contact is *lost* when a loss event occurs in the first ``horizon`` steady revolutions. Every
row keeps the per-revolution counts, so the truth is available at every horizon up to ``revolutions - 1``
(:data:`HORIZONS`). Why 20: at the reference (k = 1e8 N/m) every design that loses contact loses it in the
first steady revolution and again in the following ones (the loss repeats every revolution), so any horizon
gives the same answer; at large ``Pi`` (k >= 1e10 N/m) the frictionless joint's swing carries over between
revolutions and losses start late, in bursts: the fraction of designs that lose contact still grows between
10 and 20 steady revolutions (the report shows it), and no finite horizon is final. The tolerance study's
4-revolution rule (3 steady revolutions) is reported as the horizon-3 column.

Predictors (each per flypast of the revolution, :func:`clearance_env.haines.hparams.haines_parameters`; the
design is predicted to lose contact when any flypast does):

* ``rigid_chart``: Haines' shipped rigid chart, physical margin ``h1 / h1*(h3, h2) - 1 < 0`` (eqs. 5, 33);
* ``compliant_chart``, ``compliant_chart_conservative``: the shipped compliant chart
  (:mod:`clearance_env.haines.compliant_chart`, raw and conservative surfaces) at the flypast's
  ``Pi = sqrt(k e / F0)`` and local ``zeta`` (:func:`clearance_env.haines.compliant.contact_groups`); a
  flypast outside the table (h3 > 0.95, Pi < 2, zeta outside [0, 0.3]) counts as a predicted loss (the chart
  cannot certify it) and is counted apart;
* ``compliant_solver``: the compliant flypast problem solved at the design's own h1
  (:func:`clearance_env.haines.compliant.compliant_indicator`, indicator ``<= 0``; a failed run: a loss);
* ``simulated_flypast``: the rigid simulator round each flypast from quasi-static contact
  (:mod:`clearance_env.haines.flypast_simulation`).

Confusion table per predictor against the truth: ``lost_both`` (loss predicted, lost), ``kept_both``,
``false_alarm`` (loss predicted, kept), ``missed`` (kept predicted, lost); agreement =
(lost_both + kept_both) / designs. Designs whose truth run failed are left out and counted. ``Pi`` of a
design: that of its rigid-chart critical flypast (the smallest margin).

Samples. ``uniform`` (:func:`random_designs`): counterweights uniform in the design box; most of them lie
far from any threshold. ``stratified`` (:func:`stratified_designs`): the same seeded stream of uniform
candidates, kept by the **stratification margin** until each stratum is full. That margin
(:func:`stratification_margin`) is the shipped raw compliant chart's physical margin
``h1 / h1*(h3, h2; Pi, zeta) - 1`` of the design's worst flypast at the reference (preset 'paper': k = 1e8
N/m, zeta 0.1, 100 rad/s, e = 50 um): of the cheap criteria the one whose threshold lies nearest to steady
running's there (its covering margin in the uniform map is +0.10; the rigid chart's is +0.46, so a sample
round the rigid chart's threshold is a sample of designs that lose contact). The same designs serve at every
stiffness; at a stiffness far from the reference they are not at that stiffness's threshold. By default
80 % of the designs lie within +-0.3 of it (six strata 0.1 wide, equally full), the rest are the first
candidates outside. Candidates without a flypast, or with one outside the compliant table, are skipped.
Design constraints act at the threshold; this sample weighs the designs there. :func:`summarize` tabulates
the agreement in bins of the rigid chart's margin (``by_rigid_margin``) and of the raw compliant chart's at
the row's stiffness (``by_compliant_margin``: at the reference, the stratification margin) for either sample.

Optional simulated-flypast margin (``flypast_margin=True``): every flypast also gets the critical clearance
scale of :mod:`clearance_env.haines.flypast_margin` and its margin ``s*^(1/3) - 1`` (bracket
:data:`MARGIN_XTOL`); the design's is the smallest. The summary then counts how often its sign agrees
with the simulated-flypast verdict and which margin covers the sample's losses.

One task per (design, stiffness) through :func:`clearance_env.sweep.run_sweep` (:func:`validity_task`), rows
identical whatever the executor; :func:`summarize` turns rows into the tables.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..contact import cycle_mean_inertia, resolve_contact
from ..params import Scenario, preset

__all__ = [
    "HORIZONS",
    "MARGIN_BIN_EDGES",
    "PREDICTORS",
    "SAMPLES",
    "confusion",
    "random_designs",
    "simulated_min_force_ratio",
    "stratification_margin",
    "stratified_designs",
    "summarize",
    "validity_task",
    "validity_tasks",
]

PREDICTORS = (
    "rigid_chart",
    "compliant_chart",
    "compliant_chart_conservative",
    "compliant_solver",
    "simulated_flypast",
)
"""Names of the criteria compared with steady running."""
HORIZONS = (1, 3, 5, 10, 20)
"""Steady revolutions at which the truth is also tabulated (those <= the run's steady revolutions)."""


def random_designs(n: int, seed: int, bounds: Any = None) -> np.ndarray:
    """``n`` counterweights ``(m, a, b)`` uniform in ``bounds`` (default: ``DesignBounds()``)."""
    from ..design import DesignBounds

    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 1_000_000:
        raise ValueError(f"n = {n!r} designs must be an integer in [1, 1000000]")
    b = bounds or DesignBounds()
    rng = np.random.default_rng(seed)
    return np.array([b.from_unit(rng.uniform(-1.0, 1.0, 3)) for _ in range(n)])


MARGIN_XTOL = 1e-3
"""Bracket width in ``log s`` of the validity map's simulated-flypast margins (the margin to about 3e-4: the
tables need no more; design constraints use the default 1e-5)."""
SAMPLES = ("uniform", "stratified")
"""Names of the design samples (module docstring)."""
MARGIN_BIN_EDGES = (-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3)
"""Inner edges of the bins of the physical margins (``by_rigid_margin``, ``by_compliant_margin``; two open
bins beyond)."""


def stratification_margin(design: Any) -> float:
    """The stratification margin (module docstring): the raw compliant chart's physical margin of the
    design's worst flypast at the reference scenario (preset 'paper').

    Raises ``ValueError`` when the design has no flypast or one outside the compliant chart's table.
    """
    from .compliant import contact_groups
    from .compliant_chart import shipped_compliant_surface
    from .hparams import haines_parameters

    m, a, b = (float(v) for v in np.asarray(design, dtype=float).reshape(3))
    sc = preset("paper").with_design(m, a, b)
    rc = resolve_contact(sc.joint.contact, sc.clearance, cycle_mean_inertia(sc), sc.joint.pin_radius)
    surface = shipped_compliant_surface(False)
    margins = [_compliant_margin(surface, f, contact_groups(f, rc)) for f in haines_parameters(sc).flypasts]
    if any(v is None for v in margins):
        raise ValueError(f"design {[m, a, b]} has a flypast outside the compliant chart's table")
    return float(min(margins))  # type: ignore[type-var]


def stratified_designs(
    n: int,
    seed: int,
    bounds: Any = None,
    *,
    band: float = 0.3,
    inside_fraction: float = 0.8,
    strata: int = 6,
) -> tuple[np.ndarray, np.ndarray]:
    """``n`` counterweights stratified by :func:`stratification_margin` (module docstring), and their margins.

    Uniform candidates from ``default_rng(seed)`` in ``bounds`` (default ``DesignBounds()``), kept in the order
    drawn: ``round(inside_fraction n)`` designs with the margin in ``[-band, band)``, split equally over
    ``strata`` equal bins (the first bins take the remainder), the others the first candidates outside.
    """
    from ..design import DesignBounds

    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 100_000:
        raise ValueError(f"n = {n!r} designs must be an integer in [1, 100000]")
    if not (isinstance(band, float | int) and math.isfinite(band) and 0.0 < band <= 2.0):
        raise ValueError(f"band = {band!r} must lie in (0, 2] (physical margin)")
    if not (isinstance(inside_fraction, float | int) and 0.0 <= inside_fraction <= 1.0):
        raise ValueError(f"inside_fraction = {inside_fraction!r} must lie in [0, 1]")
    if isinstance(strata, bool) or not isinstance(strata, int) or not 1 <= strata <= 100:
        raise ValueError(f"strata = {strata!r} must be an integer in [1, 100]")
    b = bounds or DesignBounds()
    rng = np.random.default_rng(seed)
    inside = round(inside_fraction * n)
    quota = [inside // strata + (1 if i < inside % strata else 0) for i in range(strata)] + [n - inside]
    picked: list[list[tuple[int, np.ndarray, float]]] = [[] for _ in quota]
    max_candidates = 1000 * n + 10_000
    for i in range(max_candidates):
        if all(len(p) >= q for p, q in zip(picked, quota, strict=True)):
            break
        x = b.from_unit(rng.uniform(-1.0, 1.0, 3))
        try:
            m = stratification_margin(x)
        except ValueError:  # no flypast, or one outside the compliant table: no margin
            continue
        k = math.floor((m + band) / (2.0 * band) * strata) if -band <= m < band else strata
        if len(picked[k]) < quota[k]:
            picked[k].append((i, x, m))
    else:
        raise ValueError(
            f"stratified_designs: {max_candidates} candidates did not fill the strata {quota} within +-{band:g}"
        )
    order = sorted((row for p in picked for row in p), key=lambda row: row[0])  # the order drawn
    return np.array([x for _, x, _ in order]), np.array([m for _, _, m in order])


def validity_tasks(
    designs: np.ndarray,
    stiffnesses: Sequence[float],
    *,
    revolutions: float = 21.0,
    flypast_settings: Mapping[str, float] | None = None,
    friction: float = 0.0,
    pin_radius: float = 0.0,
    flypast_margin: bool = False,
) -> list[dict[str, Any]]:
    """One task per (design, stiffness), stiffness outermost; each scenario checked here.

    ``friction`` (mu) and ``pin_radius`` [m] of the joint (default 0: the frictionless point journal) apply
    to the truth and to the simulated flypast; the chart and solver predictions are frictionless models.
    ``flypast_margin``: also the simulated-flypast margin of every flypast (module docstring).
    """
    from ..simulation.grid import check_run_arguments
    from .flypast_simulation import FlypastSimulationSettings

    check_run_arguments(revolutions, 1.0, 8)
    fs = FlypastSimulationSettings(**(flypast_settings or {})).as_dict()
    joint = {"friction": float(friction), "pin_radius": float(pin_radius)} if friction or pin_radius else None
    tasks = []
    for k in stiffnesses:
        for x in np.asarray(designs, dtype=float).reshape(-1, 3):
            task = {
                "design": x.tolist(),
                "stiffness": float(k),
                "revolutions": float(revolutions),
                "flypast": fs,
            }
            if (
                joint is not None
            ):  # absent for the frictionless joint (the tasks of earlier runs hash the same)
                task["joint"] = joint
            if flypast_margin:  # absent otherwise (earlier runs' tasks hash the same)
                task["flypast_margin"] = {"xtol": MARGIN_XTOL}
            _scenario(task)
            tasks.append(task)
    return tasks


def _scenario(task: Mapping[str, Any]) -> Scenario:
    sc = (
        preset("paper")
        .with_design(*(float(v) for v in task["design"]))
        .with_contact(stiffness=task["stiffness"])
    )
    joint = task.get("joint")
    if joint is not None:
        sc = sc.with_contact(friction=joint["friction"]).with_pin_radius(joint["pin_radius"])
    return sc


def _compliant_margin(surface: Any, f: Any, ct: Any) -> float | None:
    """Physical margin on a compliant surface, None outside its table."""
    inside = (
        surface.h3_nodes[0] <= f.h3 <= surface.h3_nodes[-1]
        and ct.pi >= surface.pi_nodes[0]
        and surface.zeta_nodes[0] <= ct.zeta <= surface.zeta_nodes[-1]
    )
    if not inside:
        return None
    return float(surface.physical_margin(f.h1, f.h2, f.h3, ct.pi, ct.zeta))


def validity_task(task: Mapping[str, Any]) -> dict[str, Any]:
    """Truth and every predictor for one design at one stiffness (a sweep function; module docstring)."""
    from ..rigid import simulate_rigid
    from .compliant import compliant_indicator, contact_groups
    from .compliant_chart import shipped_compliant_surface
    from .flypast_simulation import FlypastSimulationSettings, simulate_flypast
    from .hparams import haines_parameters

    walls: dict[str, float] = {}
    sc = _scenario(task)
    row: dict[str, Any] = {"design": task["design"], "stiffness": task["stiffness"]}
    t0 = time.perf_counter()
    res = simulate_rigid(sc, revolutions=task["revolutions"], samples_per_revolution=8)
    walls["truth"] = time.perf_counter() - t0
    st = res.statistics
    row["truth"] = {
        "status": res.status,
        "message": res.message,
        "losses_per_revolution": list(st.losses_per_revolution) if res.success else None,
        "min_force_ratio": st.min_force_ratio if res.success else None,
        "contact_margin": st.contact_margin if res.success else None,
        "free_flight_fraction": st.free_flight_fraction if res.success else None,
    }
    try:
        ha = haines_parameters(sc)
    except ValueError as exc:  # no flypast: no criterion applies
        row.update(status=-1, message=str(exc), flypasts=[], predictions=None, wall_time_s=walls)
        return row
    m_eff = cycle_mean_inertia(sc)
    rc = resolve_contact(sc.joint.contact, sc.clearance, m_eff, sc.joint.pin_radius)
    surfaces = {"raw": shipped_compliant_surface(False), "conservative": shipped_compliant_surface(True)}
    fs = FlypastSimulationSettings(**task["flypast"])
    flypasts = []
    walls["solver"] = walls["simulated"] = 0.0
    for k, f in enumerate(ha.flypasts):
        ct = contact_groups(f, rc)
        t1 = time.perf_counter()
        run = compliant_indicator(f.h1, f.h2, f.h3, ct)
        t2 = time.perf_counter()
        sim = simulate_flypast(sc, ha, k, fs, effective_mass=m_eff)
        t3 = time.perf_counter()
        walls["solver"] += t2 - t1
        walls["simulated"] += t3 - t2
        margin = None
        if task.get("flypast_margin"):
            from .flypast_margin import CriticalScaleSettings, critical_clearance_scale

            fm = critical_clearance_scale(
                sc,
                k,
                analysis=ha,
                flypast_settings=fs,
                settings=CriticalScaleSettings(**task["flypast_margin"]),
            )
            walls["margin"] = walls.get("margin", 0.0) + time.perf_counter() - t3
            margin = {
                "margin": fm.margin,
                "censored": fm.censored,
                "kept_at_nominal": fm.kept_at_nominal,
                "windows": fm.windows,
                "failures": fm.failures,
            }
        flypasts.append(
            {
                "crank_angle_deg": f.crank_angle_deg,
                "h1": f.h1,
                "h2": f.h2,
                "h3": f.h3,
                "pi": ct.pi,
                "zeta": ct.zeta,
                "rigid_physical_margin": f.physical_margin,
                "rigid_extrapolated": f.extrapolated,
                "compliant_physical_margin": _compliant_margin(surfaces["raw"], f, ct),
                "conservative_physical_margin": _compliant_margin(surfaces["conservative"], f, ct),
                "solver_indicator": run.indicator if run.success else None,
                "solver_tau_first_loss": None if math.isnan(run.tau_first_loss) else run.tau_first_loss,
                "simulated": sim.as_dict(),
                **({"simulated_margin": margin} if margin is not None else {}),
            }
        )

    def lost(key: str) -> bool:
        return any(fp[key] is None or fp[key] < 0.0 for fp in flypasts)

    row.update(
        status=0,
        message="ok",
        critical=ha.critical,
        flypasts=flypasts,
        predictions={
            "rigid_chart": any(f.contact_lost_predicted for f in ha.flypasts),
            "compliant_chart": lost("compliant_physical_margin"),
            "compliant_chart_conservative": lost("conservative_physical_margin"),
            "compliant_solver": any(
                fp["solver_indicator"] is None or fp["solver_indicator"] <= 0.0 for fp in flypasts
            ),
            "simulated_flypast": any(
                fp["simulated"]["contact_lost"] or fp["simulated"]["status"] != 0 for fp in flypasts
            ),
        },
        outside_compliant_chart=any(fp["compliant_physical_margin"] is None for fp in flypasts),
        wall_time_s=walls,
    )
    if task.get("flypast_margin"):
        row["simulated_margin"] = min(fp["simulated_margin"]["margin"] for fp in flypasts)
    return row


def truth_at(row: Mapping[str, Any], horizon: int) -> bool | None:
    """Contact lost in the first ``horizon`` steady revolutions (None: the truth run failed)."""
    counts = row["truth"]["losses_per_revolution"]
    if row["truth"]["status"] != 0 or counts is None:
        return None
    return bool(sum(counts[:horizon]) > 0)


def confusion(predicted: np.ndarray, truth: np.ndarray) -> dict[str, Any]:
    """Confusion counts and agreement of boolean predictions (True: contact lost) against the truth."""
    p, t = np.asarray(predicted, dtype=bool), np.asarray(truth, dtype=bool)
    n = int(p.size)
    c = {
        "designs": n,
        "lost_both": int(np.sum(p & t)),
        "kept_both": int(np.sum(~p & ~t)),
        "false_alarm": int(np.sum(p & ~t)),
        "missed": int(np.sum(~p & t)),
    }
    c["agreement"] = (c["lost_both"] + c["kept_both"]) / n if n else math.nan
    return c


MARGIN_KEYS = {
    "rigid_chart": "rigid_physical_margin",
    "compliant_chart": "compliant_physical_margin",
    "compliant_chart_conservative": "conservative_physical_margin",
}
"""The per-flypast physical margin of each chart predictor."""


def _worst(row: Mapping[str, Any], key: str) -> float:
    """The design's smallest physical margin on a chart (-inf when a flypast is outside the table)."""
    vals = [fp[key] for fp in row["flypasts"]]
    return -math.inf if any(v is None for v in vals) else float(min(vals))


def simulated_min_force_ratio(row: Mapping[str, Any]) -> float:
    """The smallest minimum force ratio of a row's simulated flypasts (-inf when one failed: a failed run
    predicts a loss)."""
    vals = [fp["simulated"]["min_force_ratio"] for fp in row["flypasts"]]
    return -math.inf if any(v is None or not math.isfinite(v) for v in vals) else float(min(vals))


def _covering_margins(rows: Sequence[Mapping[str, Any]], truth: np.ndarray) -> dict[str, Any]:
    """Per chart: the largest physical margin of a design that lost contact, and how many designs keep contact
    above it (the margin that covers every loss of the sample); for the simulated flypast the same with its
    minimum force ratio (the smallest over the windows)."""
    out: dict[str, Any] = {}
    for name, key in MARGIN_KEYS.items():
        m = np.array([_worst(r, key) for r in rows])
        cover = float(m[truth].max()) if truth.any() else -math.inf
        out[name] = {
            "largest_margin_of_a_loss": cover if math.isfinite(cover) else None,
            "kept_designs_above_it": int(np.sum(~truth & (m > cover))),
            "kept_designs": int(np.sum(~truth)),
        }
    f = np.array([simulated_min_force_ratio(r) for r in rows])
    cover = float(f[truth].max()) if truth.any() else -math.inf
    out["simulated_flypast"] = {
        "largest_min_force_ratio_of_a_loss": cover if math.isfinite(cover) else None,
        "kept_designs_above_it": int(np.sum(~truth & (f > cover))),
        "kept_designs": int(np.sum(~truth)),
    }
    return out


def _margin_bins(rows: Sequence[Mapping[str, Any]], truth: np.ndarray, key: str) -> list[dict[str, Any]]:
    """Agreement in bins of a chart's physical margin of the worst flypast (:data:`MARGIN_BIN_EDGES`; -inf:
    a flypast outside the table)."""
    m = np.array([_worst(r, key) for r in rows])
    edges = (-math.inf, *MARGIN_BIN_EDGES, math.inf)
    out = []
    for lo, hi in itertools.pairwise(edges):
        sel = (m >= lo) & (m < hi)
        if not sel.any():
            continue
        out.append(
            {
                "margin_range": [None if math.isinf(lo) else lo, None if math.isinf(hi) else hi],
                "designs": int(sel.sum()),
                "lost_fraction": float(truth[sel].mean()),
                "confusion": {
                    name: confusion(
                        np.array([r["predictions"][name] for r, s in zip(rows, sel, strict=True) if s]),
                        truth[sel],
                    )
                    for name in PREDICTORS
                },
            }
        )
    return out


SIMULATED_MARGIN_REQUIREMENTS = (0.0, 0.02, 0.05, 0.1)
"""Requirements ``simulated-flypast margin >= M`` tabulated against the truth."""


def _simulated_margin_summary(rows: Sequence[Mapping[str, Any]], truth: np.ndarray) -> dict[str, Any]:
    """The simulated-flypast margin against its own verdict and against the truth."""
    m = np.array([r["simulated_margin"] for r in rows])
    verdict = np.array([r["predictions"]["simulated_flypast"] for r in rows])
    cover = float(m[truth].max()) if truth.any() else -math.inf
    windows = [fp["simulated_margin"]["windows"] for r in rows for fp in r["flypasts"]]
    return {
        "sign_agrees_with_verdict": int(np.sum((m < 0.0) == verdict)),
        "designs": len(rows),
        "censored_flypasts": int(
            sum(fp["simulated_margin"]["censored"] is not None for r in rows for fp in r["flypasts"])
        ),
        "windows_per_flypast_median_max": [float(np.median(windows)), int(max(windows))],
        "largest_margin_of_a_loss": cover if math.isfinite(cover) else None,
        "kept_designs_above_it": int(np.sum(~truth & (m > cover))),
        "kept_designs": int(np.sum(~truth)),
        "requirements": {f"{req:g}": confusion(m < req, truth) for req in SIMULATED_MARGIN_REQUIREMENTS},
    }


def _pi(row: Mapping[str, Any]) -> float:
    return float(row["flypasts"][row["critical"]]["pi"])


def _pi_bins(pis: np.ndarray) -> np.ndarray:
    lo, hi = math.floor(math.log10(pis.min()) * 4) / 4, math.ceil(math.log10(pis.max()) * 4) / 4
    return 10.0 ** np.arange(lo, hi + 1e-9, 0.25)


def summarize(rows: Sequence[Mapping[str, Any]], horizon: int) -> dict[str, Any]:
    """Every table of the report from the sweep rows (truth at ``horizon`` steady revolutions)."""
    steady_revs = min(
        len(r["truth"]["losses_per_revolution"] or []) for r in rows if r["truth"]["status"] == 0
    )
    if not 1 <= horizon <= steady_revs:
        raise ValueError(f"horizon = {horizon!r} must lie in [1, {steady_revs}] (the steady revolutions run)")
    ok = [r for r in rows if r["status"] == 0 and r["truth"]["status"] == 0]
    failed = {
        "truth_failed": sum(r["truth"]["status"] != 0 for r in rows),
        "no_flypast": sum(r["status"] != 0 for r in rows),
    }
    stiffnesses = sorted({r["stiffness"] for r in ok})
    horizons = [h for h in HORIZONS if h <= steady_revs]
    by_k: dict[str, Any] = {}
    for k in stiffnesses:
        rk = [r for r in ok if r["stiffness"] == k]
        truth = np.array([truth_at(r, horizon) for r in rk])
        pis = np.array([_pi(r) for r in rk])
        counts = np.array([r["truth"]["losses_per_revolution"][:steady_revs] for r in rk])
        lost = counts.sum(axis=1) > 0
        first = np.where(lost, np.argmax(counts > 0, axis=1), -1)
        by_k[f"{k:g}"] = {
            "stiffness": k,
            "designs": len(rk),
            "lost_fraction": float(truth.mean()),
            "pi_quantiles_5_50_95": [float(q) for q in np.quantile(pis, [0.05, 0.5, 0.95])],
            "outside_compliant_chart": int(sum(r["outside_compliant_chart"] for r in rk)),
            "confusion": {
                name: confusion(np.array([r["predictions"][name] for r in rk]), truth) for name in PREDICTORS
            },
            "horizons": {
                str(h): {
                    "lost_fraction": float(np.mean([truth_at(r, h) for r in rk])),
                    "agreement": {
                        name: confusion(
                            np.array([r["predictions"][name] for r in rk]),
                            np.array([truth_at(r, h) for r in rk]),
                        )["agreement"]
                        for name in PREDICTORS
                    },
                }
                for h in horizons
            },
            "covering_margins": _covering_margins(rk, truth),
            "by_rigid_margin": _margin_bins(rk, truth, "rigid_physical_margin"),
            "by_compliant_margin": _margin_bins(rk, truth, "compliant_physical_margin"),
            **(
                {"simulated_margin": _simulated_margin_summary(rk, truth)}
                if all("simulated_margin" in r for r in rk)
                else {}
            ),
            "first_loss_revolution_counts": np.bincount(first[first >= 0], minlength=steady_revs).tolist(),
            "lossy_revolutions_of_losing_designs_quantiles_0_5_50": (
                [float(q) for q in np.quantile((counts[lost] > 0).sum(axis=1), [0.0, 0.05, 0.5])]
                if lost.any()
                else None
            ),
        }
    pis_all = np.array([_pi(r) for r in ok])
    edges = _pi_bins(pis_all)
    pi_table = []
    for lo, hi in itertools.pairwise(edges):
        sel = [r for r in ok if lo <= _pi(r) < hi]
        if not sel:
            continue
        truth = np.array([truth_at(r, horizon) for r in sel])
        pi_table.append(
            {
                "pi_range": [float(lo), float(hi)],
                "designs": len(sel),
                "lost_fraction": float(truth.mean()),
                "agreement": {
                    name: confusion(np.array([r["predictions"][name] for r in sel]), truth)["agreement"]
                    for name in PREDICTORS
                },
            }
        )
    return {
        "horizon": horizon,
        "steady_revolutions": steady_revs,
        "failed": failed,
        "by_stiffness": by_k,
        "by_pi": pi_table,
    }
