"""Are the default integrator tolerances converged over the documented envelope? A grid study.

    python -m studies.tolerance_study --ladder 1e-6,1e-8 --jobs 2   # the committed run (~1 h)
    python -m studies.tolerance_study --quick                       # a few minutes
    python -m studies.tolerance_study --model rigid --laws ln        # one part

Writes ``results/tolerance_study.md`` and ``.json`` (``--quick``: ``results/tolerance_study_quick.*``).

Per case (one scenario of the envelope) the contact statistics of the steady window (4 revolutions, the
first discarded, as the environments use) are computed with

* the previous defaults (``old``: rigid rtol 1e-7 and flexible rtol 3e-5 with the errors measured against
  the clearance ``e``: the options' ``error_scale="clearance"``),
* the current defaults (``new``: the same rtol numbers, errors measured against the contact scales of
  :func:`clearance_env.contact.contact_scales`),
* two tight runs on the current scales, ``tight_a`` and ``tight_b`` (rigid rtol 1e-10 and 1e-11,
  flexible 1e-6 and 3e-7), and optionally a ladder of further tolerances (``--ladder``, rigid only).

Compared figures: the number of contact losses in the window (exact), the minimum and maximum contact
force and the peak impact force (relative error ``|F - F_ref| / max(|F_ref|, 0.01 F_nom)``, ``F_nom`` the
mean nominal bearing force, so that a force near zero is judged against one percent of the force level;
required: 0.5 %). The reference is ``tight_b``. A case is **chaotic** when the two tight runs disagree
with each other (a different loss count, or a force differing by more than 0.5 %): no affordable
tolerance reaches an exact count there, so it is excluded from the exact-count requirement and listed
separately.

Envelope (rigid): crank speed 30/100/300 rad/s x Kelvin-Voigt stiffness 1e7/1e9/1e11 N/m (the dynamics
depends on them only through k / omega^2 (time omega t, forces scaled by omega^2): seven distinct values
1.1e2 .. 1.1e8 N/m), clearance 1e-5/5e-5/5e-4 m, damping ratio 0/0.1/0.3 (law ``"kv"``), six designs (the
original mechanism, the seed's Table 2 designs, two random designs in the default bounds, fixed seed);
the seed's eq. (32) (``"kv-eq32"``, damping ratios 0.1/0.3: at zero damping it is ``"kv"``) and
Lankarani-Nikravesh (``"ln"``, K = 1e9/1e12/1e15 N/m^1.5, restitution 1.0/0.9/0.7: its stiffness
linearized at the static penetration under the mean bearing force, ``1.5 K^(2/3) F^(1/3)``, spans
1e7..1e11 N/m at 100 rad/s) on three designs. Flexible (about 50 times slower): law ``"kv"``, k = 1e8 N/m,
zeta = 0.1, the same speeds and clearances, steel links and E x 1e4, two designs; k = 1e10 N/m with steel
links at 100 rad/s.

Also: the reported discrepancies re-measured (:func:`accuracy_table`) and long runs of chaotic cases
(per-revolution loss counts, their autocorrelation and the standard error of a mean over N revolutions).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import itertools
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from clearance_env.contact import contact_scales, cycle_mean_inertia
from clearance_env.design import DesignBounds
from clearance_env.flexible import FlexibleLinks, FlexibleOptions, simulate_flexible
from clearance_env.params import REFERENCE_DESIGNS, Counterweight, Scenario, preset
from clearance_env.rigid import IntegratorOptions, simulate_rigid

FORCE_TOLERANCE = 0.005
"""Required relative accuracy of the force statistics."""
FORCE_FLOOR = 0.01
"""Denominator floor of the relative force error, as a fraction of the mean nominal bearing force."""
RIGID_TIGHT = (1e-10, 1e-11)
FLEXIBLE_TIGHT = (1e-6, 3e-7)
OLD_RIGID_RTOL = 1e-7
OLD_FLEXIBLE_RTOL = 3e-5
STIFF_E = 207e9 * 1e4
REVOLUTIONS = 4.0
TRANSIENT = 1.0
SAMPLES = 360
"""Output samples per revolution: the statistics do not depend on them (event-located)."""


# ----------------------------------------------------------------------------------------------------------
# the grid


def designs(n_random: int = 2, seed: int = 20240) -> dict[str, Counterweight]:
    """The original mechanism, the seed's Table 2 designs and ``n_random`` uniform draws in the bounds."""
    out = dict(REFERENCE_DESIGNS)
    bounds = DesignBounds()
    rng = np.random.default_rng(seed)
    for i in range(n_random):
        m, a, b = bounds.lower + rng.uniform(size=3) * (bounds.upper - bounds.lower)
        out[f"random-{i + 1}"] = Counterweight(round(float(m), 4), round(float(a), 4), round(float(b), 4))
    return out


@dataclass(frozen=True)
class Case:
    """One envelope point."""

    model: str
    """``"rigid"`` or ``"flexible"``."""
    design: str
    omega: float
    clearance: float
    law: str
    stiffness: float
    """k [N/m] or K [N/m^1.5] (``"ln"``)."""
    damping_ratio: float = 0.1
    restitution: float = 0.9
    youngs_modulus: float = 207e9
    """Flexible links only."""

    def scenario(self, cws: dict[str, Counterweight]) -> Scenario:
        cw = cws[self.design]
        sc = preset("paper").with_design(cw.mass, cw.a, cw.b).with_omega(self.omega)
        sc = sc.with_clearance(self.clearance)
        if self.law == "ln":
            return sc.with_contact(law="ln", stiffness=self.stiffness, restitution=self.restitution)
        return sc.with_contact(law=self.law, stiffness=self.stiffness, damping_ratio=self.damping_ratio)

    @property
    def label(self) -> str:
        s = f"{self.model} {self.design} w={self.omega:g} e={self.clearance:g} {self.law}"
        s += f" k={self.stiffness:g}"
        s += f" cr={self.restitution:g}" if self.law == "ln" else f" zeta={self.damping_ratio:g}"
        if self.model == "flexible":
            s += f" E={self.youngs_modulus:g}"
        return s


def rigid_cases(quick: bool) -> list[Case]:
    omegas = (30.0, 100.0, 300.0)
    clearances = (1e-5, 5e-5, 5e-4)
    names = list(designs())
    if quick:
        cases = [
            Case("rigid", d, w, e, "kv", k, z)
            for d, w, e, k, z in itertools.product(
                ("original", "margin-1.4"), (30.0, 300.0), (1e-5, 5e-4), (1e7, 1e11), (0.0, 0.3)
            )
        ]
        cases += [Case("rigid", "original", 100.0, 5e-5, "ln", K, restitution=0.9) for K in (1e9, 1e15)]
        cases += [Case("rigid", "original", 100.0, 5e-5, "kv-eq32", 1e9, 0.1)]
        return cases
    cases = [
        Case("rigid", d, w, e, "kv", k, z)
        for d, w, e, k, z in itertools.product(names, omegas, clearances, (1e7, 1e9, 1e11), (0.0, 0.1, 0.3))
    ]
    few = ("original", "margin-1.0", "random-1")
    cases += [
        Case("rigid", d, w, e, "kv-eq32", k, z)
        for d, w, e, k, z in itertools.product(few, omegas, clearances, (1e7, 1e9, 1e11), (0.1, 0.3))
    ]
    cases += [
        Case("rigid", d, w, e, "ln", K, restitution=cr)
        for d, w, e, K, cr in itertools.product(few, omegas, clearances, (1e9, 1e12, 1e15), (1.0, 0.9, 0.7))
    ]
    return cases


def flexible_cases(quick: bool) -> list[Case]:
    if quick:
        return [
            Case("flexible", "original", 100.0, 5e-5, "kv", 1e8, 0.1, youngs_modulus=E)
            for E in (207e9, STIFF_E)
        ]
    cases = [
        Case("flexible", d, w, e, "kv", 1e8, 0.1, youngs_modulus=E)
        for d, w, e, E in itertools.product(
            ("original", "margin-1.0"), (30.0, 100.0, 300.0), (1e-5, 5e-5, 5e-4), (207e9, STIFF_E)
        )
    ]
    cases += [
        Case("flexible", d, 100.0, e, "kv", 1e10, 0.1, youngs_modulus=207e9)
        for d, e in itertools.product(("original", "margin-1.0"), (1e-5, 5e-5, 5e-4))
    ]
    return cases


# ----------------------------------------------------------------------------------------------------------
# runs


def run(case: Case, rtol: float, cws: dict[str, Counterweight], *, legacy: bool = False) -> dict[str, Any]:
    """Statistics of one simulation of ``case`` at tolerance ``rtol``."""
    sc = case.scenario(cws)
    kw: dict[str, Any] = dict(
        revolutions=REVOLUTIONS, transient_revolutions=TRANSIENT, samples_per_revolution=SAMPLES
    )
    scale = "clearance" if legacy else "contact"
    t0 = time.perf_counter()
    if case.model == "rigid":
        options = IntegratorOptions(rtol=rtol, max_steps=200_000_000, error_scale=scale)
        res = simulate_rigid(sc, options=options, **kw)
    else:
        links = FlexibleLinks(youngs_modulus=case.youngs_modulus)
        flex_options = FlexibleOptions(rtol=rtol, max_steps=50_000_000, error_scale=scale)
        res = simulate_flexible(sc, links=links, options=flex_options, **kw)
    wall = time.perf_counter() - t0
    st = res.statistics
    return {
        "rtol": rtol,
        "legacy": legacy,
        "status": res.status,
        "losses": round(st.loss_events_per_rev * st.revolutions),
        "min_force": st.min_contact_force,
        "max_force": st.max_contact_force,
        "peak_impact_force": st.peak_impact_force,
        "free_flight_fraction": st.free_flight_fraction,
        "nsteps": res.nsteps,
        "wall_s": wall,
    }


FORCES = ("min_force", "max_force", "peak_impact_force")


def compare(a: dict[str, Any], ref: dict[str, Any], force_scale: float) -> dict[str, Any]:
    """Count difference and relative force errors of run ``a`` against ``ref``."""
    floor = FORCE_FLOOR * force_scale
    errors = {f: abs(a[f] - ref[f]) / max(abs(ref[f]), floor) for f in FORCES}
    worst = max(errors.values())
    ok = a["status"] == 0 and ref["status"] == 0 and a["losses"] == ref["losses"] and worst <= FORCE_TOLERANCE
    return {
        "dlosses": a["losses"] - ref["losses"],
        **{f"err_{f}": v for f, v in errors.items()},
        "err": worst,
        "ok": ok,
    }


def evaluate(case: Case, cws: dict[str, Counterweight], ladder: tuple[float, ...]) -> dict[str, Any]:
    """All runs of one case and their comparison with the reference."""
    sc = case.scenario(cws)
    m_eff = cycle_mean_inertia(sc)
    from clearance_env.contact import resolve_contact

    scales = contact_scales(sc, resolve_contact(sc.joint.contact, sc.clearance, m_eff), m_eff)
    if case.model == "rigid":
        old_rtol, new_rtol, tight = OLD_RIGID_RTOL, IntegratorOptions().rtol, RIGID_TIGHT
    else:
        old_rtol, new_rtol, tight = OLD_FLEXIBLE_RTOL, FlexibleOptions().rtol, FLEXIBLE_TIGHT
    runs = {
        "old": run(case, old_rtol, cws, legacy=True),
        "new": run(case, new_rtol, cws),
        "tight_a": run(case, tight[0], cws),
        "tight_b": run(case, tight[1], cws),
    }
    for r in ladder:
        runs[f"rtol={r:g}"] = run(case, r, cws)
    ref = runs["tight_b"]
    tight_check = compare(runs["tight_a"], ref, scales.force)
    return classify(
        {
            "case": dataclasses.asdict(case),
            "label": case.label,
            "force_scale": scales.force,
            "penetration_over_clearance": scales.penetration / sc.clearance,
            "k_over_omega2": (scales.force / scales.penetration) / case.omega**2
            if case.law != "ln"
            else None,
            "runs": runs,
            "tight_check": tight_check,
            "vs_ref": {
                name: compare(r, ref, scales.force)
                for name, r in runs.items()
                if not name.startswith("tight")
            },
        }
    )


def classify(result: dict[str, Any]) -> dict[str, Any]:
    """Flag ``reference_failed`` (a tight run stopped early, e.g. a chattering contact filled the
    transition log) and ``chaotic`` (the two tight runs disagree); the other cases are *regular*."""
    ta, tb = result["runs"]["tight_a"], result["runs"]["tight_b"]
    result["reference_failed"] = ta["status"] != 0 or tb["status"] != 0
    result["chaotic"] = not result["reference_failed"] and not result["tight_check"]["ok"]
    return result


def regular(result: dict[str, Any]) -> bool:
    return not (result["chaotic"] or result["reference_failed"])


# ----------------------------------------------------------------------------------------------------------
# statistics of the chaotic regime


def loss_series(sc: Scenario, revolutions: int, rtol: float) -> np.ndarray:
    """Contact losses in each steady revolution of one long rigid run (the first revolution discarded)."""
    res = simulate_rigid(
        sc,
        revolutions=float(revolutions + 1),
        transient_revolutions=1.0,
        samples_per_revolution=8,
        options=IntegratorOptions(rtol=rtol, max_steps=200_000_000, max_events=2_000_000),
    )
    if res.status != 0:
        raise RuntimeError(res.message)
    period = 2.0 * np.pi / sc.omega
    t = res.event_times[res.event_kinds == -1]
    rev = np.floor(t / period).astype(int) - 1
    rev = rev[rev >= 0]
    return np.bincount(rev, minlength=revolutions)[:revolutions].astype(float)


def batch_standard_error(x: np.ndarray, n_rev: int) -> dict[str, float]:
    """Standard deviation of per-revolution counts, integrated autocorrelation time (initial positive
    sequence estimator) and the standard error of an ``n_rev``-revolution mean."""
    x = np.asarray(x, float)
    n = x.size
    sd = float(np.std(x, ddof=1))
    if sd == 0.0:
        return {"mean": float(x.mean()), "sd": 0.0, "tau": 1.0, f"se_{n_rev}": 0.0}
    y = x - x.mean()
    acf = np.correlate(y, y, "full")[n - 1 :] / (np.arange(n, 0, -1) * y.var())
    tau = 1.0
    for lag in range(1, n // 4):
        if acf[lag] <= 0.0:
            break
        tau += 2.0 * acf[lag]
    return {"mean": float(x.mean()), "sd": sd, "tau": float(tau), f"se_{n_rev}": sd * math.sqrt(tau / n_rev)}


def long_run_statistics(sc: Scenario, revolutions: int, rtols: tuple[float, ...]) -> dict[str, Any]:
    """Per-revolution loss counts over ``revolutions`` steady revolutions at each tolerance."""
    out: dict[str, Any] = {}
    for r in rtols:
        x = loss_series(sc, revolutions, r)
        s = batch_standard_error(x, 30)
        s["first_3"] = float(x[:3].mean())
        s["series"] = x.astype(int).tolist()
        out[f"{r:g}"] = s
    return out


# ----------------------------------------------------------------------------------------------------------
# the measurements a colleague reported, re-measured

COLLEAGUE_DESIGN = Counterweight(0.05, 0.03, 0.01)


def accuracy_table(cws: dict[str, Counterweight]) -> list[dict[str, Any]]:
    """Old default, new default and converged values of the reported discrepancies."""
    cws = {**cws, "m0.05-a0.03-b0.01": COLLEAGUE_DESIGN}
    rows = []
    specs = [
        (
            "original, 60 rad/s, e = 2e-4 m: max contact force [N]",
            Case("rigid", "original", 60.0, 2e-4, "kv", 1e8),
            "max_force",
        ),
        (
            "(0.05, 0.03, 0.01), 60 rad/s, e = 2e-4 m: losses/rev",
            Case("rigid", "m0.05-a0.03-b0.01", 60.0, 2e-4, "kv", 1e8),
            "losses",
        ),
        (
            "LN K = 1e11, c_r = 0.9, original, 100 rad/s: losses/rev",
            Case("rigid", "original", 100.0, 5e-5, "ln", 1e11),
            "losses",
        ),
        (
            "zeta = 0, k = 1e10, original, 100 rad/s: losses/rev",
            Case("rigid", "original", 100.0, 5e-5, "kv", 1e10, 0.0),
            "losses",
        ),
        (
            "zeta = 0, k = 1e10, margin-1.4, 100 rad/s: losses/rev",
            Case("rigid", "margin-1.4", 100.0, 5e-5, "kv", 1e10, 0.0),
            "losses",
        ),
        (
            "k = 1e10, zeta = 0.1, original, 100 rad/s: losses/rev",
            Case("rigid", "original", 100.0, 5e-5, "kv", 1e10, 0.1),
            "losses",
        ),
    ]
    for text, case, key in specs:
        old = run(case, OLD_RIGID_RTOL, cws, legacy=True)
        new = run(case, IntegratorOptions().rtol, cws)
        ta = run(case, RIGID_TIGHT[0], cws)
        tb = run(case, RIGID_TIGHT[1], cws)

        def conv(r: dict[str, Any], key: str = key) -> float:
            return r[key] / (REVOLUTIONS - TRANSIENT) if key == "losses" else r[key]

        rows.append(
            {
                "quantity": text,
                "old": conv(old),
                "new": conv(new),
                "tight_a": conv(ta),
                "tight_b": conv(tb),
                "old_steps": old["nsteps"],
                "new_steps": new["nsteps"],
            }
        )
    # flexible, practically rigid links (E x 1e4) against the converged rigid model
    sc = Case("rigid", "original", 100.0, 5e-5, "kv", 1e8).scenario(cws)
    rig = simulate_rigid(sc, options=IntegratorOptions(rtol=RIGID_TIGHT[1])).statistics
    for name in REFERENCE_DESIGNS:
        cw = cws[name]
        scd = sc.with_design(cw.mass, cw.a, cw.b)
        rig = simulate_rigid(scd, options=IntegratorOptions(rtol=RIGID_TIGHT[1])).statistics
        vals = {}
        for tag, rtol, legacy in (
            ("old", OLD_FLEXIBLE_RTOL, True),
            ("new", FlexibleOptions().rtol, False),
            ("tight", FLEXIBLE_TIGHT[1], False),
        ):
            options = FlexibleOptions(rtol=rtol, error_scale="clearance" if legacy else "contact")
            st = simulate_flexible(
                scd, links=FlexibleLinks(youngs_modulus=STIFF_E), options=options
            ).statistics
            vals[tag] = st
        for key, label in (("max_contact_force", "Fmax"), ("min_contact_force", "Fmin")):
            ref = getattr(rig, key)
            if ref == 0.0:
                continue
            rows.append(
                {
                    "quantity": f"flexible E x 1e4, {name}, 100 rad/s: {label} vs rigid (converged) [%]",
                    "old": 100.0 * (getattr(vals["old"], key) / ref - 1.0),
                    "new": 100.0 * (getattr(vals["new"], key) / ref - 1.0),
                    "tight_a": 100.0 * (getattr(vals["tight"], key) / ref - 1.0),
                    "tight_b": None,
                    "old_steps": None,
                    "new_steps": None,
                }
            )
    return rows


# ----------------------------------------------------------------------------------------------------------
# report


def _fmt(x: Any, spec: str = ".4g") -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    return format(x, spec)


def summarize(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in results:
        groups.setdefault((r["case"]["model"], r["case"]["law"]), []).append(r)
    rows = []
    for (model, law), rs in sorted(groups.items()):
        reg = [r for r in rs if regular(r)]
        row: dict[str, Any] = {
            "model": model,
            "law": law,
            "cases": len(rs),
            "chaotic": sum(r["chaotic"] for r in rs),
            "reference_failed": sum(r["reference_failed"] for r in rs),
        }
        for col in ("old", "new"):
            row[f"{col}_failures"] = sum(not r["vs_ref"][col]["ok"] for r in reg)
            row[f"{col}_count_failures"] = sum(r["vs_ref"][col]["dlosses"] != 0 for r in reg)
            row[f"{col}_max_force_error"] = max((r["vs_ref"][col]["err"] for r in reg), default=0.0)
            row[f"{col}_wall_s"] = sum(r["runs"][col]["wall_s"] for r in rs)
            row[f"{col}_steps"] = sum(r["runs"][col]["nsteps"] for r in rs)
        rows.append(row)
    return rows


def _pct(x: float) -> str:
    return f"{100 * x:.3g} %"


def _row(*cells: object) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def _regime_table(results: list[dict[str, Any]]) -> list[str]:
    """Failures of the regular cases by the reference's loss rate (rattling or not)."""
    bins = [(0.0, 0.0), (0.01, 1.0), (1.01, 5.0), (5.01, 20.0), (20.01, math.inf)]
    cols = ["old", "new", *sorted({k for r in results for k in r["vs_ref"] if k.startswith("rtol=")})]
    out = [
        "## Failures of the regular cases by regime (reference losses per steady revolution)",
        "",
        _row("losses/rev", "cases", *(f"fail {c}" for c in cols)),
        "|" + "---|" * (2 + len(cols)),
    ]
    reg = [r for r in results if regular(r)]
    for lo, hi in bins:
        sel = [r for r in reg if lo <= r["runs"]["tight_b"]["losses"] / (REVOLUTIONS - TRANSIENT) <= hi]
        fails = [sum(c in r["vs_ref"] and not r["vs_ref"][c]["ok"] for r in sel) for c in cols]
        out.append(_row(f"{lo:g} - {hi:g}", len(sel), *fails))
    return [*out, ""]


def _self_check_table(results: list[dict[str, Any]]) -> list[str]:
    """Does agreement of the default with a ten times tighter run predict agreement with the reference?"""
    tighter = f"rtol={IntegratorOptions().rtol / 10:g}"
    reg = [r for r in results if regular(r) and tighter in r["runs"]]
    if not reg:
        return []
    counts = {(a, b): 0 for a in (True, False) for b in (True, False)}
    for r in reg:
        agree = compare(r["runs"]["new"], r["runs"][tighter], r["force_scale"])["ok"]
        counts[(agree, r["vs_ref"]["new"]["ok"])] += 1
    return [
        f"## Self-check: the default against {tighter} (rigid, regular cases)",
        "",
        _row("", "default agrees with the reference", "default fails"),
        "|---|---|---|",
        _row("default agrees with the tighter run", counts[(True, True)], counts[(True, False)]),
        _row("default differs from the tighter run", counts[(False, True)], counts[(False, False)]),
        "",
    ]


def write_report(data: dict[str, Any], path: Path) -> None:
    results = data["results"]
    rig, flx = IntegratorOptions().rtol, FlexibleOptions().rtol
    lines = [
        "# Integrator tolerance study",
        "",
        f"Generated by `{data['command']}` ({data.get('jobs', 1)} worker process(es), "
        f"{data['wall_s'] / 60:.1f} min on a shared 2-core machine: wall times are noisy).",
        "",
        "Every case: 4 revolutions from the centred start, the first discarded (the environments' run). "
        "`old` = previous defaults (rigid rtol 1e-7, flexible rtol 3e-5, errors measured against the "
        f"clearance e); `new` = current defaults (rigid rtol {rig:g}, flexible rtol {flx:g}, errors "
        "measured against d_ref = min(e, static penetration under the mean nominal bearing force)); "
        f"reference = rigid rtol {RIGID_TIGHT[1]:g} / flexible rtol {FLEXIBLE_TIGHT[1]:g} on the current "
        f"scales, checked against rtol {RIGID_TIGHT[0]:g} / {FLEXIBLE_TIGHT[0]:g}. A case is *chaotic* when "
        "these two tight runs disagree (loss count, or a force by more than 0.5 %). Force errors: "
        "|F - F_ref| / max(|F_ref|, 0.01 F_nom), F_nom the mean nominal bearing force. A case passes when "
        "its loss count is exact and its min / max contact force and peak impact force are within 0.5 %.",
        "",
        "## Summary",
        "",
        _row(
            "model",
            "law",
            "cases",
            "chaotic",
            "reference failed",
            "old: failures (count)",
            "old: max force error",
            "new: failures (count)",
            "new: max force error",
            "wall old [s]",
            "wall new [s]",
            "steps new / old",
        ),
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in data["summary"]:
        lines.append(
            _row(
                s["model"],
                s["law"],
                s["cases"],
                s["chaotic"],
                s["reference_failed"],
                f"{s['old_failures']} ({s['old_count_failures']})",
                _pct(s["old_max_force_error"]),
                f"{s['new_failures']} ({s['new_count_failures']})",
                _pct(s["new_max_force_error"]),
                f"{s['old_wall_s']:.1f}",
                f"{s['new_wall_s']:.1f}",
                f"{s['new_steps'] / max(s['old_steps'], 1):.2f}",
            )
        )
    lines += [
        "",
        "Failures count the regular cases only (neither chaotic nor with a failed reference; in "
        "parentheses: those with a wrong loss count); the max force error is over the regular cases. "
        "*Reference failed*: a tight run stopped early (here: eq. (32) contacts chattering until the "
        "transition log is full, at every tolerance). Wall times: sums over all cases of the group.",
        "",
    ]
    lines += _regime_table(results) + _self_check_table(results)
    if data.get("accuracy"):
        lines += [
            "## The reported discrepancies, re-measured",
            "",
            _row(
                "quantity",
                "old default",
                "new default",
                f"rtol {RIGID_TIGHT[0]:g}",
                f"rtol {RIGID_TIGHT[1]:g}",
                "steps old",
                "steps new",
            ),
            "|---|---|---|---|---|---|---|",
        ]
        for r in data["accuracy"]:
            lines.append(
                _row(
                    r["quantity"],
                    _fmt(r["old"]),
                    _fmt(r["new"]),
                    _fmt(r["tight_a"]),
                    _fmt(r["tight_b"]),
                    _fmt(r["old_steps"], "d"),
                    _fmt(r["new_steps"], "d"),
                )
            )
        lines += [
            "",
            f"Flexible rows: the `rtol {RIGID_TIGHT[0]:g}` column is flexible rtol {FLEXIBLE_TIGHT[1]:g}; "
            f"the rigid reference is rigid rtol {RIGID_TIGHT[1]:g}; what remains at the tight flexible "
            "tolerance is the model difference (E x 1e4 is not infinite, rotary inertia, consistent beam "
            "mass).",
            "",
        ]
    if data.get("long_runs"):
        lines += [
            "## Chaotic cases: long-run loss statistics",
            "",
            "Per-revolution loss counts over long runs (the first revolution discarded). `tau` = integrated "
            "autocorrelation time in revolutions (initial positive sequence), SE(N) = sd sqrt(tau / N) the "
            "standard error of an N-revolution mean.",
            "",
            _row("case", "rtol", "revs", "mean losses/rev", "sd", "tau", "SE(30)", "mean of revs 2-4"),
            "|---|---|---|---|---|---|---|---|",
        ]
        for lr in data["long_runs"]:
            for rt, s in lr["stats"].items():
                lines.append(
                    _row(
                        lr["label"],
                        rt,
                        len(s["series"]),
                        f"{s['mean']:.2f}",
                        f"{s['sd']:.2f}",
                        f"{s['tau']:.2f}",
                        f"{s['se_30']:.2f}",
                        f"{s['first_3']:.2f}",
                    )
                )
        lines.append("")
    failed = [r for r in results if r["reference_failed"]]
    lines += [f"## Cases whose tight runs failed ({len(failed)} of {len(results)})", ""]
    for r in failed:
        st = ", ".join(f"{k}: {v['status']}" for k, v in r["runs"].items())
        lines.append(f"* {r['label']} (status {st})")
    lines.append("")
    chaotic = [r for r in results if r["chaotic"]]
    lines += [f"## Chaotic cases ({len(chaotic)} of {len(results)})", ""]
    if chaotic:
        lines += [
            _row(
                "model",
                "law",
                "design",
                "omega",
                "e",
                "k",
                "zeta / c_r",
                "E",
                "losses tight_a / b",
                "force diff",
            ),
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in chaotic:
            c = r["case"]
            lines.append(
                _row(
                    c["model"],
                    c["law"],
                    c["design"],
                    f"{c['omega']:g}",
                    f"{c['clearance']:g}",
                    f"{c['stiffness']:g}",
                    f"{c['restitution'] if c['law'] == 'ln' else c['damping_ratio']:g}",
                    f"{c['youngs_modulus']:g}",
                    f"{r['runs']['tight_a']['losses']} / {r['runs']['tight_b']['losses']}",
                    _pct(r["tight_check"]["err"]),
                )
            )
        lines.append("")
    for col in ("new", "old"):
        failing = [r for r in results if regular(r) and not r["vs_ref"][col]["ok"]]
        lines += [f"## Regular cases failing at the {col} defaults ({len(failing)})", ""]
        if failing:
            lines += [
                _row("case", "losses ref", "d losses", "err Fmin", "err Fmax", "err Fimpact", "status"),
                "|---|---|---|---|---|---|---|",
            ]
            for r in failing:
                v = r["vs_ref"][col]
                lines.append(
                    _row(
                        r["label"],
                        r["runs"]["tight_b"]["losses"],
                        f"{v['dlosses']:+d}",
                        _pct(v["err_min_force"]),
                        _pct(v["err_max_force"]),
                        _pct(v["err_peak_impact_force"]),
                        r["runs"][col]["status"],
                    )
                )
            lines.append("")
    ladder = sorted(
        {k for r in results for k in r["runs"] if k.startswith("rtol=")}, key=lambda k: -float(k[5:])
    )
    if ladder:
        lines += [
            "## Tolerance ladder (current error scales, regular cases)",
            "",
            _row("group", "rtol", "failures (count)", "max force error", "steps / steps at the new default"),
            "|---|---|---|---|---|",
        ]
        for model, law in sorted({(r["case"]["model"], r["case"]["law"]) for r in results}):
            grp = [
                r for r in results if (r["case"]["model"], r["case"]["law"]) == (model, law) and regular(r)
            ]
            new_rtol = rig if model == "rigid" else flx
            order = sorted([(float(k[5:]), k) for k in ladder] + [(new_rtol, "new")], reverse=True)
            for k in ["old", *(key for _, key in order)]:
                have = [r for r in grp if k in r["vs_ref"]]
                if not have:
                    continue
                fails = sum(not r["vs_ref"][k]["ok"] for r in have)
                cfails = sum(r["vs_ref"][k]["dlosses"] != 0 for r in have)
                err = max(r["vs_ref"][k]["err"] for r in have)
                steps = sum(r["runs"][k]["nsteps"] for r in have)
                base = max(sum(r["runs"]["new"]["nsteps"] for r in have), 1)
                name = {"old": "old defaults", "new": f"{rig if model == 'rigid' else flx:g} (new default)"}
                lines.append(
                    _row(
                        f"{model} {law}",
                        name.get(k, k[5:]),
                        f"{fails} ({cfails})",
                        _pct(err),
                        f"{steps / base:.2f}",
                    )
                )
        lines.append("")
    lines += [
        "## All cases",
        "",
        _row(
            "case",
            "chaotic",
            "losses old / new / ref",
            "err old",
            "err new",
            "steps old / new / ref",
            "ms old / new",
        ),
        "|---|---|---|---|---|---|---|",
    ]
    for r in results:
        ru, v = r["runs"], r["vs_ref"]
        lines.append(
            _row(
                r["label"],
                "chaotic" if r["chaotic"] else ("ref failed" if r["reference_failed"] else ""),
                f"{ru['old']['losses']} / {ru['new']['losses']} / {ru['tight_b']['losses']}",
                f"{100 * v['old']['err']:.2g} %",
                f"{100 * v['new']['err']:.2g} %",
                f"{ru['old']['nsteps']} / {ru['new']['nsteps']} / {ru['tight_b']['nsteps']}",
                f"{1e3 * ru['old']['wall_s']:.0f} / {1e3 * ru['new']['wall_s']:.0f}",
            )
        )
    path.write_text("\n".join(lines) + "\n")


def _evaluate_job(job: tuple[Case, dict[str, Counterweight], tuple[float, ...]]) -> dict[str, Any]:
    return evaluate(*job)


LONG_RUN_CASES = (
    Case("rigid", "original", 100.0, 5e-5, "kv", 1e10, 0.1),
    Case("rigid", "original", 100.0, 5e-5, "kv", 1e10, 0.0),
    Case("rigid", "original", 60.0, 2e-4, "kv", 1e8, 0.1),
    Case("rigid", "m0.05-a0.03-b0.01", 60.0, 2e-4, "kv", 1e8, 0.1),
)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m studies.tolerance_study", description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="a small grid (minutes)")
    ap.add_argument("--model", choices=("rigid", "flexible", "both"), default="both")
    ap.add_argument("--laws", default="kv,kv-eq32,ln", help="comma-separated contact laws (rigid)")
    ap.add_argument("--ladder", default="", help="comma-separated extra rtols run on every case")
    ap.add_argument("--long-revolutions", type=int, default=120, help="revolutions of the chaotic long runs")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (the machine is shared: 1 or 2)")
    ap.add_argument("--out", default=None, help="output stem (default results/tolerance_study[_quick])")
    ap.add_argument("--report", default=None, help="only rewrite the .md of this .json (no simulation)")
    args = ap.parse_args(argv)
    if args.report:
        data = json.loads(Path(args.report).read_text())
        data.setdefault("jobs", args.jobs)
        for r in data["results"]:
            classify(r)
        data["summary"] = summarize(data["results"])
        Path(args.report).write_text(json.dumps(data, separators=(",", ":")))
        write_report(data, Path(args.report).with_suffix(".md"))
        return 0
    cws = designs()
    ladder = tuple(float(x) for x in args.ladder.split(",") if x)
    laws = set(args.laws.split(","))
    cases: list[Case] = []
    if args.model in ("rigid", "both"):
        cases += [c for c in rigid_cases(args.quick) if c.law in laws]
    if args.model in ("flexible", "both"):
        cases += flexible_cases(args.quick)
    stem = Path(args.out or ("results/tolerance_study_quick" if args.quick else "results/tolerance_study"))
    stem.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    results = []
    jobs = [(case, cws, ladder if case.model == "rigid" else ()) for case in cases]
    partial = stem.with_suffix(".partial.jsonl")
    with contextlib.ExitStack() as stack, partial.open("w") as log:
        if args.jobs > 1:
            import multiprocessing

            pool = stack.enter_context(multiprocessing.get_context("spawn").Pool(args.jobs))
            it = pool.imap(_evaluate_job, jobs)  # order-preserving: the results do not depend on --jobs
        else:
            it = map(_evaluate_job, jobs)
        for i, r in enumerate(it):
            results.append(r)
            log.write(json.dumps(r) + "\n")
            log.flush()
            print(
                f"[{i + 1}/{len(cases)}] {r['label']}: chaotic={r['chaotic']} "
                f"old ok={r['vs_ref']['old']['ok']} new ok={r['vs_ref']['new']['ok']} "
                f"({time.perf_counter() - t0:.0f} s)",
                file=sys.stderr,
                flush=True,
            )
    data: dict[str, Any] = {
        "command": "python -m studies.tolerance_study "
        + " ".join(argv if argv is not None else sys.argv[1:]),
        "jobs": args.jobs,
        "defaults": {"rigid_rtol": IntegratorOptions().rtol, "flexible_rtol": FlexibleOptions().rtol},
        "designs": {k: dataclasses.asdict(v) for k, v in cws.items()},
        "results": results,
        "summary": summarize(results),
    }
    if args.model in ("rigid", "both") and not args.quick and laws >= {"kv", "ln"}:
        data["accuracy"] = accuracy_table(cws)
        data["long_runs"] = []
        for case in LONG_RUN_CASES:
            print(f"long run {case.label}", file=sys.stderr, flush=True)
            stats = long_run_statistics(
                case.scenario({**cws, "m0.05-a0.03-b0.01": COLLEAGUE_DESIGN}),
                args.long_revolutions,
                (IntegratorOptions().rtol, RIGID_TIGHT[0]),
            )
            data["long_runs"].append({"label": case.label, "case": dataclasses.asdict(case), "stats": stats})
    data["wall_s"] = time.perf_counter() - t0
    stem.with_suffix(".json").write_text(json.dumps(data, separators=(",", ":")))
    partial.unlink()
    write_report(data, stem.with_suffix(".md"))
    print(f"wrote {stem}.md and .json", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
