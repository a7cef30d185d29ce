r"""The balancing-against-contact trade-off: a Pareto front of counterweight designs, verified by simulation.

Objectives of a design ``x`` of a :class:`clearance_env.robust.mechanism_file.CounterweightSpace` (counterweights
on any bodies; :func:`design_objectives`):

1. balancing quality ``F_rms / F_rms,0`` [-]: the RMS shaking force over the revolution relative to the bare
   mechanism's (speed-independent: both scale with ``omega^2``; :mod:`clearance_env.balance_design`), minimized;
2. counterweight inertia cost ``J = sum m (a^2 + b^2) + m l_ref^2`` [kg m^2] of the designed counterweights
   (``"mass-and-inertia"``, ``l_ref = l3 / 2``), minimized;
3. the chart contact margin at the clearance joint over the envelope, maximized: the smallest Haines physical
   margin ``h1 / h1*(h3, h2) - 1`` on the rigid chart over every flypast of the revolution and over the
   envelope's clearances (the h-parameters do not depend on the crank speed and the rigid chart not on the
   contact stiffness, so the clearance interval's two ends are the envelope's distinct chart points).

Optimizer: NSGA-II (Deb et al. 2002) as implemented by Optuna's ``NSGAIISampler`` (the ``opt`` extra, already a
dependency of the robust methods), seeded: same seed, same front. Why NSGA-II rather than the gradient projection
over an epsilon-constraint sweep: the contact margin is the minimum over flypasts whose number changes with the
design (a flypast appears or vanishes), so it is continuous but not differentiable, and with three objectives an
epsilon-constraint sweep needs a two-dimensional grid of constrained solves; a population method samples the
whole front in one run, and every design it finds is verified anyway. The front is the non-dominated set of
every design evaluated (:func:`non_dominated`).

Verification (:func:`verify_front`): every front design is simulated with the rigid clearance simulator
(:func:`clearance_env.rigid.simulate_rigid_batch`) at each corner of the envelope (and its centre), a few
revolutions with the first discarded; a design passes when the contact force stays above ``min_force_ratio``
times the mean nominal bearing force at every point (no loss of contact). There is no flexible four-bar
model: the four-bar is verified on rigid links only; a slider-crank design is re-judged on the flexible-link
model at the envelope's corners by :func:`verify_flexible` (``studies.balance_front --flexible-verify``).

Knee (:func:`knee_index`): on a two-objective projection, the non-dominated point farthest from the chord
between the two extremes, both objectives scaled to [0, 1]. :func:`pareto_study` takes it on (J, F_rms ratio)
among the front designs that pass the verification (the price in counterweight inertia of balancing a
contact-safe design) when there are at least three, else on (F_rms ratio, -contact margin) over the whole
front.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .balance_design import _figures, _theta
from .params import Scenario

__all__ = [
    "SEED_COUPLER",
    "FrontDesign",
    "chart_contact_margin",
    "design_objectives",
    "knee_index",
    "non_dominated",
    "nsga2_front",
    "pareto_study",
    "verify_flexible",
    "verify_front",
    "write_front",
]


@dataclass
class FrontDesign:
    """One design of the front with its objectives and, once verified, its simulated figures."""

    design: tuple[float, ...]
    force_ratio: float
    """F_rms / F_rms,0 [-]."""
    inertia: float
    """J [kg m^2]."""
    chart_margin: float
    """Smallest rigid-chart physical margin over flypasts and envelope clearances [-]."""
    label: str = ""
    verification: dict[str, Any] = field(default_factory=dict)

    def as_dict(self, names: Sequence[str]) -> dict[str, Any]:
        return {
            "label": self.label,
            "design": dict(zip(names, self.design, strict=True)),
            "force_ratio": self.force_ratio,
            "inertia": self.inertia,
            "chart_margin": self.chart_margin,
            "verification": self.verification,
        }


def chart_contact_margin(scenario: Scenario, clearances: Sequence[float]) -> float:
    """Smallest rigid-chart physical margin over the flypasts of ``scenario`` at each clearance (module
    docstring); ``-inf`` when no flypast can be placed on the chart, ``+inf`` when there is none."""
    from .haines.hparams import haines_parameters

    worst = math.inf
    for c in clearances:
        ha = haines_parameters(scenario.with_clearance(float(c)))
        for fp in ha.flypasts:
            m = float(fp.physical_margin)
            worst = min(worst, m if math.isfinite(m) else -math.inf)
    return worst


class _Objectives:
    """The three objectives of a space's designs on a base scenario (module docstring)."""

    def __init__(self, base: Scenario, space: Any, clearances: Sequence[float], n_angles: int = 180) -> None:
        self.base, self.space, self.clearances = base, space, tuple(float(c) for c in clearances)
        self.theta = _theta(n_angles)
        self.mech = base.mechanism
        self.ref = _figures(self.mech, base.omega, self.theta, ())[0].shaking_force_rms
        self.l_ref = 0.5 * float(self.mech.coupler_length)

    def __call__(self, x: ArrayLike) -> tuple[float, float, float]:
        x = np.asarray(x, dtype=float)
        sc = self.space.scenario_for(self.base, x)
        q = _figures(self.mech, sc.omega, self.theta, sc.counterweights)[0]
        return (
            float(q.shaking_force_rms / self.ref),
            float(self.space.objective(x, "mass-and-inertia", self.l_ref)),
            chart_contact_margin(sc, self.clearances),
        )


def design_objectives(
    base: Scenario, space: Any, x: ArrayLike, clearances: Sequence[float], n_angles: int = 180
) -> tuple[float, float, float]:
    """(F_rms / F_rms,0, J, chart contact margin) of design ``x`` (module docstring)."""
    return _Objectives(base, space, clearances, n_angles)(x)


def non_dominated(points: ArrayLike) -> np.ndarray:
    """Indices of the non-dominated rows of ``points`` (every column minimized; duplicates kept once)."""
    p = np.asarray(points, dtype=float)
    if p.ndim != 2:
        raise ValueError(f"points must be a 2-d array, got shape {p.shape}")
    keep = []
    for i in range(p.shape[0]):
        if not np.all(np.isfinite(p[i])):
            continue
        dominated = np.all(p <= p[i], axis=1) & np.any(p < p[i], axis=1)
        same_before = np.all(p[:i] == p[i], axis=1)
        if not dominated.any() and not same_before.any():
            keep.append(i)
    return np.array(keep, dtype=int)


def knee_index(f1: ArrayLike, f2: ArrayLike) -> int:
    """Index of the knee of a two-objective set (both minimized; module docstring): of its non-dominated points,
    the farthest from the chord between the two extremes after scaling each objective to [0, 1]."""
    a = np.column_stack([np.asarray(f1, dtype=float), np.asarray(f2, dtype=float)])
    idx = non_dominated(a)
    if idx.size == 0:
        raise ValueError("knee_index: no finite point")
    if idx.size <= 2:
        return int(idx[0])
    q = a[idx]
    lo, span = q.min(axis=0), np.ptp(q, axis=0)
    span[span == 0.0] = 1.0
    s = (q - lo) / span
    p0, p1 = s[np.argmin(s[:, 0])], s[np.argmin(s[:, 1])]
    d = p1 - p0
    dist = np.abs(d[0] * (s[:, 1] - p0[1]) - d[1] * (s[:, 0] - p0[0])) / max(float(np.hypot(*d)), 1e-300)
    return int(idx[int(np.argmax(dist))])


def nsga2_front(
    base: Scenario,
    space: Any,
    clearances: Sequence[float],
    *,
    population: int = 24,
    generations: int = 12,
    seed: int = 0,
    extra_designs: Sequence[ArrayLike] = (),
    n_angles: int = 180,
) -> tuple[list[FrontDesign], list[FrontDesign]]:
    """Run NSGA-II (Optuna) on the three objectives; return (front, every design evaluated).

    ``extra_designs`` are evaluated first (enqueued: e.g. the seed's design, the fully balanced design) so that
    they compete in the first generation.
    """
    import optuna

    if population < 4 or generations < 1:
        raise ValueError(f"population = {population} must be >= 4 and generations = {generations} >= 1")
    objectives = _Objectives(base, space, clearances, n_angles)
    names, lo, hi = space.names, space.lower, space.upper
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.NSGAIISampler(population_size=int(population), seed=int(seed))
    study = optuna.create_study(directions=["minimize", "minimize", "maximize"], sampler=sampler)
    for x in extra_designs:
        study.enqueue_trial(dict(zip(names, (float(v) for v in np.clip(x, lo, hi)), strict=True)))
    evaluated: list[FrontDesign] = []

    def trial_fn(trial: Any) -> tuple[float, float, float]:
        x = np.array(
            [trial.suggest_float(n, float(a), float(b)) for n, a, b in zip(names, lo, hi, strict=True)]
        )
        f = objectives(x)
        margin = f[2] if math.isfinite(f[2]) else -1e3
        evaluated.append(FrontDesign(tuple(float(v) for v in x), f[0], f[1], f[2]))
        return f[0], f[1], margin

    study.optimize(trial_fn, n_trials=int(population) * int(generations) + len(extra_designs))
    pts = np.array([[d.force_ratio, d.inertia, -d.chart_margin] for d in evaluated])
    front = [evaluated[i] for i in non_dominated(pts)]
    front.sort(key=lambda d: d.chart_margin)
    return front, evaluated


def verify_front(
    base: Scenario,
    space: Any,
    designs: Sequence[FrontDesign],
    envelope: Any,
    *,
    min_force_ratio: float = 0.1,
    revolutions: float = 3.0,
    threads: int = 1,
) -> None:
    """Simulate every design (rigid) at the envelope's corners and centre; fill ``design.verification``."""
    from .rigid import simulate_rigid_batch
    from .robust.envelope import envelope_points

    points = envelope_points(envelope)
    scenarios = [envelope.scenario_at(space.scenario_for(base, d.design), p) for d in designs for p in points]
    runs = simulate_rigid_batch(
        scenarios, revolutions=revolutions, transient_revolutions=1.0, threads=threads
    )
    k = 0
    for d in designs:
        rows = []
        for p in points:
            r = runs[k]
            k += 1
            rows.append(_point_row(p, r))
        d.verification = _verdict("rigid", revolutions, rows, min_force_ratio)


def _point_row(point: Any, result: Any) -> dict[str, Any]:
    """One envelope point's verdict inputs from a simulation result (rigid or flexible)."""
    st = result.statistics
    return {
        "omega": point.omega,
        "clearance": point.clearance,
        "stiffness": point.stiffness,
        "status": result.status,
        "message": result.message,
        "min_force_ratio": float(st.min_force_ratio),
        "loss_events_per_rev": float(st.loss_events_per_rev),
    }


def _verdict(
    model: str, revolutions: float, rows: list[dict[str, Any]], min_force_ratio: float
) -> dict[str, Any]:
    """Pass when every point's run succeeded and the worst minimum force ratio reaches ``min_force_ratio``."""
    ok = all(r["status"] == 0 for r in rows)
    worst = min(r["min_force_ratio"] for r in rows) if ok else math.nan
    return {
        "model": model,
        "revolutions": revolutions,
        "points": rows,
        "all_succeeded": ok,
        "worst_min_force_ratio": worst,
        "loss_points": sum(r["loss_events_per_rev"] > 0 for r in rows),
        "passed": bool(ok and worst >= min_force_ratio),
    }


def verify_flexible(
    base: Scenario,
    space: Any,
    design: ArrayLike,
    envelope: Any,
    *,
    min_force_ratio: float = 0.1,
    revolutions: float = 2.0,
) -> dict[str, Any]:
    """Re-judge one slider-crank design on the flexible-link model at the envelope's corners.

    :func:`clearance_env.flexible.simulate_flexible` (the seed's FE model, default links) at each corner of the
    envelope's box, ``revolutions`` revolutions with the first discarded; pass as in :func:`verify_front`. The
    flexible model carries every counterweight of the design: the coupler's, and those on the crank as rigid point
    masses on the crank beam (their load bends the crank and stiffens it axially, though it does not enter the
    rigid bearing force at A: the crank's motion is prescribed).
    """
    from .flexible import simulate_flexible
    from .robust.envelope import envelope_points

    sc0 = space.scenario_for(base, np.asarray(design, dtype=float))
    centre = envelope.centre
    rows = []
    for p in envelope_points(envelope):
        if p == centre:
            continue
        r = simulate_flexible(
            envelope.scenario_at(sc0, p), revolutions=revolutions, transient_revolutions=1.0
        )
        rows.append(_point_row(p, r))
    return {
        **_verdict("flexible (simulate_flexible, default FlexibleLinks)", revolutions, rows, min_force_ratio),
        "note": "corners only (not the centre); all counterweights modelled (crank and coupler)",
    }


SEED_COUPLER = (0.15, -0.0873, -0.0197)
"""The seed's Table 2 coupler counterweight (m [kg], a, b [m])."""


def marked_designs(study: Any, space: Any) -> dict[str, np.ndarray]:
    """The designs every front is compared with: ``seed`` (the seed's coupler counterweight where the space has
    the coupler's three variables, nothing else), ``balanced`` (four-bar with one crank and one rocker
    counterweight: the Berkof-Lowen design without a coupler counterweight; otherwise the optimal RMS
    shaking-force balance over the space) and ``bare`` (every design variable at zero, clipped to the bounds)."""
    from .balance_design import balance_design, full_force_design

    lo, hi = space.lower, space.upper
    bare = np.clip(np.zeros(space.size), lo, hi)
    seed = bare.copy()
    names = list(space.names)
    for field_name, value in zip(("mass", "a", "b"), SEED_COUPLER, strict=True):
        if f"coupler.{field_name}" in names:
            seed[names.index(f"coupler.{field_name}")] = value
    seed = np.clip(seed, lo, hi)
    bodies = [e.body for e in space.entries]
    mech = study.scenario.mechanism
    if type(mech).__name__ == "FourBar" and bodies.count("crank") == 1 and bodies.count("rocker") == 1:
        n_coupler = sum(v.body == "coupler" for v in space.variables)
        coupler_lo = [v.bounds[0] for v in space.variables if v.body == "coupler"]
        others = np.clip(
            np.zeros(n_coupler), coupler_lo, [v.bounds[1] for v in space.variables if v.body == "coupler"]
        )
        balanced, _ = full_force_design(mech, space, others=others)
    else:
        balanced = np.asarray(
            balance_design(mech, float(study.scenario.omega), space, "optimal", starts=3).design
        )
    return {"seed": seed, "balanced": balanced, "bare": bare}


def _row(d: FrontDesign, names, f_ref: float) -> list[str]:
    v = d.verification
    x = ", ".join(f"{k}={val:.4g}" for k, val in zip(names, d.design, strict=True) if abs(val) > 0)
    return [
        d.label,
        f"{d.force_ratio:.3f}",
        f"{d.force_ratio * f_ref:.1f}",
        f"{d.inertia:.3e}",
        f"{d.chart_margin:+.3f}",
        f"{v.get('worst_min_force_ratio', math.nan):.3f}",
        str(v.get("loss_points", "")),
        "pass" if v.get("passed") else "fail",
        x,
    ]


def _figure(path: Any, title: str, evaluated, front, marked: dict[str, FrontDesign]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13.0, 5.0))
    ev = np.array([[d.chart_margin, d.force_ratio] for d in evaluated if math.isfinite(d.chart_margin)])
    if ev.size:
        ax.scatter(ev[:, 0], ev[:, 1], s=6, c="0.8", label="evaluated")
    fr = np.array([[d.chart_margin, d.force_ratio, d.inertia] for d in front])
    ok = np.array([bool(d.verification.get("passed")) for d in front])
    sc = ax.scatter(
        fr[:, 0], fr[:, 1], c=fr[:, 2], cmap="viridis", s=28, marker="o", label="front (colour: J)"
    )
    if (~ok).any():
        ax.scatter(fr[~ok, 0], fr[~ok, 1], s=60, facecolors="none", edgecolors="r", label="front, rigid fail")
    fig.colorbar(sc, ax=ax, label="J [kg m$^2$]")
    styles = {"seed": ("*", "k"), "balanced": ("s", "b"), "contact-only": ("^", "g"), "knee": ("D", "m")}
    for label, d in marked.items():
        m, c = styles.get(label, ("x", "k"))
        verdict = "pass" if d.verification.get("passed") else "fail"
        ax.scatter([d.chart_margin], [d.force_ratio], marker=m, s=110, c=c, label=f"{label} ({verdict})")
    ax.axvline(0.0, color="0.5", lw=0.8, ls="--")
    ax.set_xlabel("rigid-chart contact margin over the envelope (h1/h1* - 1, min) [-]")
    ax.set_ylabel("RMS shaking force / bare mechanism's [-]")
    ax.set_title("contact margin against balancing (colour: J)")
    fig.suptitle(title, fontsize=10)
    ax.legend(fontsize=7, loc="best")
    jr = np.array([[d.inertia, d.force_ratio] for d in front])
    ax2.scatter(jr[ok, 0], jr[ok, 1], s=28, c="g", label="front, rigid pass")
    ax2.scatter(jr[~ok, 0], jr[~ok, 1], s=28, facecolors="none", edgecolors="r", label="front, rigid fail")
    for label, d in marked.items():
        m, c = styles.get(label, ("x", "k"))
        ax2.scatter([d.inertia], [d.force_ratio], marker=m, s=110, c=c, label=label)
    ax2.set_xlabel("counterweight inertia cost J [kg m$^2$]")
    ax2.set_ylabel("RMS shaking force / bare mechanism's [-]")
    ax2.set_title("inertia against balancing (rigid verdicts)")
    ax2.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def pareto_study(
    study: Any,
    space: Any,
    *,
    population: int = 24,
    generations: int = 12,
    revolutions: float = 3.0,
    seed: int = 0,
) -> dict[str, Any]:
    """Front, marked designs and verification of a design study (module docstring); the designs are the
    :class:`FrontDesign` objects under ``"objects"``, the rest is JSON-ready."""
    base = space.scenario_for(study.scenario, np.zeros(space.size))
    env = study.envelope
    clearances = tuple(sorted(set(env.clearance)))
    marked_x = marked_designs(study, space)
    front, evaluated = nsga2_front(
        base,
        space,
        clearances,
        population=population,
        generations=generations,
        seed=seed,
        extra_designs=list(marked_x.values()),
    )
    marked: dict[str, FrontDesign] = {}
    for label, x in marked_x.items():
        f = design_objectives(base, space, x, clearances)
        marked[label] = FrontDesign(tuple(float(v) for v in x), *f, label=label)
    marked["contact-only"] = max(front, key=lambda d: d.chart_margin)
    for d in front:
        d.label = d.label or "front"
    marked["contact-only"].label = "contact-only"
    todo = [*front, *(d for lab, d in marked.items() if lab in ("seed", "balanced", "bare"))]
    verify_front(
        base,
        space,
        todo,
        env,
        min_force_ratio=study.requirement.min_force_ratio,
        revolutions=revolutions,
    )
    passed = [d for d in front if d.verification.get("passed")]
    if len(passed) >= 3:  # the designer's trade among contact-safe designs: inertia against shaking force
        knee_basis = "J against F_rms ratio among the rigid-verified contact-safe front designs"
        marked["knee"] = passed[knee_index([d.inertia for d in passed], [d.force_ratio for d in passed])]
    else:
        knee_basis = "F_rms ratio against chart margin over the whole front"
        marked["knee"] = front[knee_index([d.force_ratio for d in front], [-d.chart_margin for d in front])]
    marked["knee"].label = "knee" if marked["knee"] is not marked["contact-only"] else "contact-only, knee"
    f_rms_bare = {
        w: _figures(base.mechanism, w, _theta(360), base.counterweights)[0].shaking_force_rms
        for w in env.omega
    }
    safe = [d for d in front if d.verification.get("passed")]
    best_safe = min(safe, key=lambda d: d.force_ratio) if safe else None
    names = space.names
    payload = {
        "names": list(names),
        "method": {
            "optimizer": "NSGA-II (optuna NSGAIISampler)",
            "population": int(population),
            "generations": int(generations),
            "seed": int(seed),
            "objectives": ["shaking_force_rms ratio (min)", "inertia J (min)", "chart contact margin (max)"],
            "verification": "rigid clearance simulator at the envelope's corners and centre",
            "revolutions": float(revolutions),
        },
        "envelope": env.as_dict(),
        "space": "; ".join(f"{v.name} [{v.bounds[0]:g}, {v.bounds[1]:g}]" for v in space.variables),
        "min_force_ratio": study.requirement.min_force_ratio,
        "bare_shaking_force_rms": {str(w): v for w, v in f_rms_bare.items()},
        "evaluations": len(evaluated),
        "front": [d.as_dict(names) for d in front],
        "marked": {lab: d.as_dict(names) for lab, d in marked.items()},
        "answers": {
            "contact_safe_least_shaking": None if best_safe is None else best_safe.as_dict(names),
            "contact_safe_least_shaking_rms_N_at_max_speed": None
            if best_safe is None
            else best_safe.force_ratio * f_rms_bare[max(env.omega)],
            "balanced_passes": bool(marked["balanced"].verification.get("passed")),
            "balanced_worst_min_force_ratio": marked["balanced"].verification.get("worst_min_force_ratio"),
            "balanced_loss_points": marked["balanced"].verification.get("loss_points"),
            "knee": marked["knee"].as_dict(names),
            "knee_basis": knee_basis,
            "front_passed": len(safe),
            "front_size": len(front),
        },
    }
    payload["_objects"] = {"front": front, "evaluated": evaluated, "marked": marked}
    return payload


def write_front(directory: Any, stem: str, payload: dict[str, Any], title: str, provenance: str) -> list[str]:
    """Write ``<stem>.json``, ``<stem>.md`` (the front table) and ``<stem>.png`` (the front, the seed's, the fully
    balanced, the contact-only design and the knee marked) into ``directory``; returns the paths."""
    import json
    from pathlib import Path

    objects = payload["_objects"]
    front, evaluated, marked = objects["front"], objects["evaluated"], objects["marked"]
    names = payload["names"]
    env = payload["envelope"]
    method = payload["method"]
    f_rms_bare = {float(k): v for k, v in payload["bare_shaking_force_rms"].items()}
    base = Path(directory) / stem
    data = {k: v for k, v in payload.items() if not k.startswith("_")}
    data["provenance"] = provenance
    base.with_suffix(".json").write_text(json.dumps(data, indent=1, default=float) + "\n")
    safe = [d for d in front if d.verification.get("passed")]
    best_safe = min(safe, key=lambda d: d.force_ratio) if safe else None
    hi = max(env["omega"])
    head = [
        "design",
        "F_rms ratio",
        f"F_rms at {hi:g} rad/s [N]",
        "J [kg m^2]",
        "chart margin",
        "rigid min F ratio",
        "loss points",
        "verdict",
        "counterweights (nonzero)",
    ]
    rows = [
        _row(d, names, f_rms_bare[hi]) for d in [*front, *(marked[k] for k in ("seed", "balanced", "bare"))]
    ]
    lines = [
        f"# {title}",
        "",
        f"{provenance}; NSGA-II population {method['population']}, {method['generations']} generations, seed "
        f"{method['seed']}; {len(evaluated)} designs evaluated; rigid verification at the envelope's 8 corners "
        f"and centre, {method['revolutions']:g} revolutions (first discarded); pass: contact force >= "
        f"{payload['min_force_ratio']:g} x mean nominal bearing force at every point. Rigid links only (there is "
        "no flexible four-bar model).",
        "",
        f"Design variables: {payload['space']}.",
        f"Bare mechanism's RMS shaking force: {f_rms_bare[min(env['omega'])]:.1f} N at {min(env['omega']):g} rad/s, "
        f"{f_rms_bare[hi]:.1f} N at {hi:g} rad/s.",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
        *("| " + " | ".join(r) + " |" for r in rows),
        "",
    ]
    a = payload["answers"]
    if best_safe is not None:
        lines.append(
            f"* Contact-safe design with the least shaking force: F_rms ratio {best_safe.force_ratio:.3f} "
            f"({a['contact_safe_least_shaking_rms_N_at_max_speed']:.1f} N at {hi:g} rad/s), J = "
            f"{best_safe.inertia:.3e} kg m^2."
        )
    else:
        lines.append("* No front design passed the rigid verification.")
    b = marked["balanced"]
    lines.append(
        f"* Fully balanced design: F_rms ratio {b.force_ratio:.3g}, chart margin {b.chart_margin:+.3f}, rigid "
        f"verification {'pass' if a['balanced_passes'] else 'fail'} (worst min force ratio "
        f"{a['balanced_worst_min_force_ratio']:.3f}, contact lost at {a['balanced_loss_points']} of 9 points)."
    )
    kd = marked["knee"]
    lines.append(
        f"* Knee of the front ({a['knee_basis']}): F_rms ratio {kd.force_ratio:.3f}, chart margin "
        f"{kd.chart_margin:+.3f}, J = {kd.inertia:.3e} kg m^2, rigid "
        f"{'pass' if kd.verification.get('passed') else 'fail'}."
    )
    lines.append(f"* Front: {len(front)} designs, {len(safe)} pass the rigid verification.")
    base.with_suffix(".md").write_text("\n".join(lines) + "\n")
    _figure(base.with_suffix(".png"), title, evaluated, front, marked)
    return [str(base.with_suffix(s)) for s in (".json", ".md", ".png")]
