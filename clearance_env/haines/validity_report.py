"""The validity map's run, its report (Markdown and JSON) and its figure, written atomically.

:func:`run_validity_map` draws the random designs, runs
:func:`clearance_env.haines.validity.validity_task` over designs x stiffnesses through
:func:`clearance_env.sweep.run_sweep` and summarizes;
:func:`write_validity_report` writes ``validity_map.md``, ``.json`` and ``.png`` (the stratified sample:
``validity_stratified.*``) into a directory through
:func:`clearance_env._io.atomic_outputs` (all three or none).
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._io import atomic_outputs, check_output_dir, check_output_path
from .validity import (
    PREDICTORS,
    SAMPLES,
    random_designs,
    simulated_min_force_ratio,
    stratified_designs,
    summarize,
    validity_task,
    validity_tasks,
)

__all__ = ["REPORT_NAMES", "report_paths", "run_validity_map", "validity_markdown", "write_validity_report"]

REPORT_NAMES = ("validity_map.md", "validity_map.json", "validity_map.png")
"""Files of the uniform sample's report; the stratified sample's are ``validity_stratified.*``."""
_STEMS = {"uniform": "validity_map", "stratified": "validity_stratified"}
_MARGIN_NAMES = ("rigid_chart", "compliant_chart", "compliant_chart_conservative")
_LABELS = {
    "rigid_chart": "rigid chart",
    "compliant_chart": "compliant chart (raw)",
    "compliant_chart_conservative": "compliant chart (conservative)",
    "compliant_solver": "compliant solver",
    "simulated_flypast": "simulated flypast",
}


def report_paths(out_dir: str | os.PathLike[str], sample: str = "uniform") -> list[Path]:
    """The three output files of ``sample``'s report in ``out_dir``, checked (the directory may be created
    later)."""
    if sample not in SAMPLES:
        raise ValueError(f"sample = {sample!r} must be one of {SAMPLES}")
    d = check_output_dir(out_dir)
    return [d / f"{_STEMS[sample]}{ext}" for ext in (".md", ".json", ".png")]


def run_validity_map(
    n_designs: int,
    stiffnesses: Sequence[float],
    *,
    seed: int = 7,
    revolutions: float = 21.0,
    friction: float = 0.0,
    pin_radius: float = 0.0,
    sample: str = "uniform",
    flypast_margin: bool = False,
    horizon: int | None = None,
    executor: Any = "process",
    workers: int | None = 2,
    address: str | None = None,
    chunk_size: int | None = None,
    checkpoint: str | os.PathLike[str] | None = None,
    retries: int = 2,
    progress: bool = True,
) -> tuple[list[dict[str, Any]], dict[str, Any], dict[str, Any]]:
    """Rows, summary and metadata of the validity map (see :mod:`clearance_env.haines.validity`).

    ``horizon``: steady revolutions of the truth (default ``revolutions - 1``, all of them). ``sample``:
    ``"uniform"`` or ``"stratified"`` designs; ``flypast_margin``: also the simulated-flypast margin
    (:mod:`clearance_env.haines.validity`).
    """
    from .._version import __version__
    from ..sweep import run_sweep

    if not stiffnesses:
        raise ValueError("stiffnesses: give at least one contact stiffness")
    steady = math.floor(float(revolutions) - 1.0 + 1e-9)
    h = steady if horizon is None else horizon
    if isinstance(h, bool) or not isinstance(h, int) or not 1 <= h <= steady:
        raise ValueError(f"horizon = {horizon!r} must be an integer in [1, {steady}] (revolutions - 1)")
    if sample not in SAMPLES:
        raise ValueError(f"sample = {sample!r} must be one of {SAMPLES}")
    if sample == "uniform":
        designs = random_designs(n_designs, seed)
    else:
        designs, _ = stratified_designs(n_designs, seed)
    tasks = validity_tasks(
        designs,
        stiffnesses,
        revolutions=revolutions,
        friction=friction,
        pin_radius=pin_radius,
        flypast_margin=flypast_margin,
    )
    if checkpoint is not None:
        check_output_path(checkpoint, (".jsonl",))
    t0 = time.perf_counter()
    rows = run_sweep(
        validity_task,
        tasks,
        executor=executor,
        workers=workers,
        address=address,
        chunk_size=chunk_size,
        out=checkpoint,
        progress=progress,
        desc="validity map",
        retries=retries,
    )
    wall = time.perf_counter() - t0
    summary = summarize(rows, h)
    walls: dict[str, dict[str, float]] = {}
    for r in rows:
        w = walls.setdefault(f"{r['stiffness']:g}", {})
        for key, v in r["wall_time_s"].items():
            w[key] = w.get(key, 0.0) + v
    meta = {
        "version": __version__,
        "designs": int(n_designs),
        "seed": int(seed),
        "stiffnesses": [float(k) for k in stiffnesses],
        "revolutions": float(revolutions),
        "scenario": "preset 'paper' (omega 100 rad/s, e 50 um, Kelvin-Voigt zeta 0.1), "
        + (
            "no friction"
            if not (friction or pin_radius)
            else f"joint friction mu = {friction:g} (v_eps 1e-3 m/s), pin radius {pin_radius:g} m"
        ),
        "friction": float(friction),
        "pin_radius": float(pin_radius),
        "bounds": "DesignBounds(): m in [0, 0.3] kg, a in [-0.2, 0.2] m, b in [-0.1, 0.1] m",
        "sample": sample,
        "flypast_margin": bool(flypast_margin),
        "flypast_settings": tasks[0]["flypast"],
        "executor": executor if isinstance(executor, str) else type(executor).__name__,
        "workers": 1 if executor == "local" else workers,
        "checkpoint": None if checkpoint is None else os.fspath(checkpoint),
        "wall_seconds": wall,
        "task_seconds": walls,
        "load_average_1_5_15": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }
    return rows, summary, meta


def _pct(x: float) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{100.0 * x:.1f} %"


def validity_markdown(summary: Mapping[str, Any], meta: Mapping[str, Any]) -> str:
    """The report's Markdown text."""
    h = summary["horizon"]
    ks = summary["by_stiffness"]
    lines = [
        "# Validity map: flypast criteria against steady rigid-link running",
        "",
        f"Generated by `clearance-env chart validity --designs {meta['designs']} --stiffness "
        f"{' '.join(f'{k:g}' for k in meta['stiffnesses'])} --seed {meta['seed']} --revolutions "
        f"{meta['revolutions']:g}"
        + (
            f" --friction {meta['friction']:g} --pin-radius {meta['pin_radius']:g}"
            if meta.get("friction") or meta.get("pin_radius")
            else ""
        )
        + (f" --sample {meta['sample']}" if meta.get("sample", "uniform") != "uniform" else "")
        + (" --flypast-margin" if meta.get("flypast_margin") else "")
        + (f" --checkpoint {Path(meta['checkpoint']).name}" if meta.get("checkpoint") else "")
        + f"` (clearance-env {meta['version']}; {meta['executor']} executor, "
        f"{meta['workers']} workers, {meta['wall_seconds'] / 60.0:.1f} min wall time on a shared 2-core "
        "machine, "
        f"load average at the end {meta['load_average_1_5_15']}; summed task time "
        f"{sum(sum(v.values()) for v in meta['task_seconds'].values()) / 60.0:.1f} min, which counts the "
        "rows a `--checkpoint` run resumed at what they cost when computed).",
        "",
        (
            f"Designs: {meta['designs']} random counterweights, uniform in {meta['bounds']} (seed "
            f"{meta['seed']}), "
            if meta.get("sample", "uniform") == "uniform"
            else f"Designs: {meta['designs']} counterweights stratified by the raw compliant chart's physical "
            "margin h1 / h1*(h3, h2; Pi, zeta) - 1 of the design's worst flypast at the reference (k = 1e8 N/m, "
            "zeta 0.1, 100 rad/s, e = 50 um): uniform candidates in "
            f"{meta['bounds']} (seed {meta['seed']}) kept until 80 % of the designs lie within +-0.3 of it "
            "(six strata 0.1 wide, equally full) and 20 % outside, "
        )
        + f"the same designs at every stiffness. Scenario: {meta['scenario']}; the contact stiffness k varies.",
        "",
        f"**Truth**: the rigid simulator (exact 2-DOF model, rtol 1e-7) from the centred start, "
        f"{meta['revolutions']:g} revolutions, the first discarded; contact *lost* when a loss event occurs "
        "in the "
        f"first {h} steady revolutions. The agreement against the horizon is tabulated below (the tolerance "
        "study's rule, 4 revolutions with the first discarded, is the horizon-3 column).",
        "",
        "**Predictors** (a design is predicted to lose contact when any of its flypasts does): the shipped "
        "rigid "
        "chart (physical margin < 0); the shipped compliant chart at the flypast's Pi = sqrt(k e / F0) and "
        "local "
        "zeta, raw and conservative surfaces (outside its table: counted as a predicted loss); the compliant "
        "flypast problem solved at the design's h1 (indicator <= 0); the simulated flypast (the rigid "
        "simulator "
        f"round each flypast from quasi-static contact, window {meta['flypast_settings']} in units of T).",
        "",
        f"Failed runs: {summary['failed']}.",
        "",
        f"## Agreement with steady running (horizon {h} steady revolutions)",
        "",
        "| k [N/m] | designs | Pi (5/50/95 %) | lost | " + " | ".join(_LABELS[p] for p in PREDICTORS) + " |",
        "|---|---|---|---|" + "---|" * len(PREDICTORS),
    ]
    for key, s in ks.items():
        q = s["pi_quantiles_5_50_95"]
        lines.append(
            f"| {key} | {s['designs']} | {q[0]:.3g} / {q[1]:.3g} / {q[2]:.3g} | {_pct(s['lost_fraction'])} | "
            + " | ".join(_pct(s["confusion"][p]["agreement"]) for p in PREDICTORS)
            + " |"
        )
    lines += [
        "",
        "## Confusion tables",
        "",
        "lost/lost: loss predicted and lost; kept/kept; false alarm: loss predicted, contact kept; missed: "
        "contact "
        "predicted kept, lost (the unsafe error).",
        "",
    ]
    for key, s in ks.items():
        lines += [
            f"### k = {key} N/m ({s['designs']} designs, {s['outside_compliant_chart']} with a flypast "
            "outside the "
            "compliant chart's table)",
            "",
            "| predictor | agreement | lost/lost | kept/kept | false alarm | missed |",
            "|---|---|---|---|---|---|",
        ]
        for p in PREDICTORS:
            c = s["confusion"][p]
            lines.append(
                f"| {_LABELS[p]} | {_pct(c['agreement'])} | {c['lost_both']} | {c['kept_both']} | "
                f"{c['false_alarm']} | {c['missed']} |"
            )
        lines.append("")
    lines += [
        "## Agreement against the truth's horizon",
        "",
        "Steady revolutions in which a loss counts; `lost` is the fraction of designs that lose contact "
        "within "
        "them. First-loss revolution: how many losing designs lose contact first in steady revolution 1, 2, "
        "...",
        "",
    ]
    for key, s in ks.items():
        hs = s["horizons"]
        lines += [
            f"### k = {key} N/m",
            "",
            "| horizon | lost | " + " | ".join(_LABELS[p] for p in PREDICTORS) + " |",
            "|---|---|" + "---|" * len(PREDICTORS),
        ]
        for hk, v in hs.items():
            lines.append(
                f"| {hk} | {_pct(v['lost_fraction'])} | "
                + " | ".join(_pct(v["agreement"][p]) for p in PREDICTORS)
                + " |"
            )
        counts = s["first_loss_revolution_counts"]
        q = s["lossy_revolutions_of_losing_designs_quantiles_0_5_50"]
        lines += [
            "",
            f"First-loss revolution counts: {counts}. Revolutions with a loss among the losing designs "
            f"(min / 5 % / median of {summary['steady_revolutions']}): {q}.",
            "",
        ]
    lines += [
        f"## Agreement against Pi (every stiffness, horizon {h})",
        "",
        "Pi of the design's critical flypast (the smallest rigid-chart margin); bins a quarter decade wide.",
        "",
        "| Pi | designs | lost | " + " | ".join(_LABELS[p] for p in PREDICTORS) + " |",
        "|---|---|---|" + "---|" * len(PREDICTORS),
    ]
    for b in summary["by_pi"]:
        lo, hi = b["pi_range"]
        lines.append(
            f"| {lo:.3g} - {hi:.3g} | {b['designs']} | {_pct(b['lost_fraction'])} | "
            + " | ".join(_pct(b["agreement"][p]) for p in PREDICTORS)
            + " |"
        )
    lines += [
        "",
        "## Margins that cover steady running",
        "",
        "Per chart: the largest physical margin (the design's worst flypast) among the designs that lost "
        "contact "
        "in steady running, and how many of the designs that kept contact have a larger margin (those a "
        "chart "
        "requirement 'margin > it' would accept, with no loss in this sample). For the simulated flypast the "
        "same with its smallest minimum force ratio (minimum contact force over the mean nominal force).",
        "",
        "| k [N/m] | " + " | ".join(_LABELS[p] for p in (*_MARGIN_NAMES, "simulated_flypast")) + " |",
        "|---|" + "---|" * (len(_MARGIN_NAMES) + 1),
    ]
    for key, s in ks.items():
        cm = s["covering_margins"]
        cells = []
        for p in (*_MARGIN_NAMES, "simulated_flypast"):
            c = cm[p]
            v = c.get("largest_margin_of_a_loss", c.get("largest_min_force_ratio_of_a_loss"))
            cells.append(
                ("-" if v is None else f"{v:+.3f}")
                + f" ({c['kept_designs_above_it']} of {c['kept_designs']} kept)"
            )
        lines.append(f"| {key} | " + " | ".join(cells) + " |")
    lines += _margin_sections(ks, h)
    lines += ["", "## Ranking", ""]
    for key, s in ks.items():
        ranked = sorted(PREDICTORS, key=lambda p: -s["confusion"][p]["agreement"])
        lines.append(
            f"* k = {key} N/m: "
            + ", ".join(
                f"{_LABELS[p]} {_pct(s['confusion'][p]['agreement'])} ({s['confusion'][p]['missed']} missed)"
                for p in ranked
            )
        )
    w = meta["task_seconds"]
    lines += [
        "",
        "## Cost",
        "",
        "Summed task times per stiffness [s] (truth: the steady run; solver: compliant indicators; "
        "simulated: "
        "the flypast windows), over the workers:",
        "",
        "| k [N/m] | truth | solver | simulated | simulated margin |",
        "|---|---|---|---|---|",
    ]
    for key, v in w.items():
        lines.append(
            f"| {key} | {v.get('truth', 0):.1f} | {v.get('solver', 0):.1f} | {v.get('simulated', 0):.1f} | "
            + (f"{v['margin']:.1f}" if "margin" in v else "-")
            + " |"
        )
    return "\n".join(lines) + "\n"


def _range(lo: float | None, hi: float | None) -> str:
    if lo is None:
        return f"< {hi:+.1f}"
    if hi is None:
        return f">= {lo:+.1f}"
    return f"{lo:+.1f} to {hi:+.1f}"


def _margin_sections(ks: Mapping[str, Any], h: int) -> list[str]:
    """The tables by the charts' margins and of the simulated-flypast margin."""
    lines: list[str] = []
    for key_bins, title, what in (
        ("by_compliant_margin", "the raw compliant chart's physical margin", "h1 / h1*(h3, h2; Pi, zeta) - 1 "
         "of the design's worst flypast on the raw compliant chart at the row's stiffness (at the reference "
         "k = 1e8 N/m: the stratified sample's stratification margin)"),
        ("by_rigid_margin", "the rigid chart's physical margin", "h1 / h1* - 1 of the design's worst flypast "
         "on the rigid chart"),
    ):  # fmt: skip
        lines += [
            "",
            f"## Agreement against {title} (horizon {h})",
            "",
            f"Bins of {what}. Each cell: agreement (missed losses / false alarms).",
            "",
        ]
        for key, s in ks.items():
            lines += [
                f"### k = {key} N/m",
                "",
                "| margin | designs | lost | " + " | ".join(_LABELS[p] for p in PREDICTORS) + " |",
                "|---|---|---|" + "---|" * len(PREDICTORS),
            ]
            for b in s.get(key_bins, []):
                lines.append(
                    f"| {_range(*b['margin_range'])} | {b['designs']} | {_pct(b['lost_fraction'])} | "
                    + " | ".join(
                        f"{_pct(b['confusion'][p]['agreement'])} ({b['confusion'][p]['missed']} / "
                        f"{b['confusion'][p]['false_alarm']})"
                        for p in PREDICTORS
                    )
                    + " |"
                )
            lines.append("")
    sm = {k: s["simulated_margin"] for k, s in ks.items() if "simulated_margin" in s}
    if not sm:
        return lines
    lines += [
        "## The simulated-flypast margin",
        "",
        "Per flypast the critical clearance scale s* at which the simulated flypast first reaches zero contact "
        "force (bracketing from s = 1, then a secant / inverse-quadratic search; "
        "clearance_env.haines.flypast_margin); margin s*^(1/3) - 1 = h1 / h1*_sim - 1, the design's the "
        "smallest. Sign: how often margin < 0 coincides with the simulated flypast's verdict (a loss event). "
        "Requirement 'margin >= M': a design is predicted lost when its margin is below M.",
        "",
        "| k [N/m] | sign = verdict | censored flypasts | windows a flypast (median / max) | largest margin "
        "of a loss (kept designs above it) | "
        + " | ".join(
            f"margin >= {r}: agreement (missed / false alarms)"
            for r in next(iter(sm.values()))["requirements"]
        )
        + " |",
        "|---|---|---|---|---|" + "---|" * len(next(iter(sm.values()))["requirements"]),
    ]
    for key, v in sm.items():
        cover = v["largest_margin_of_a_loss"]
        lines.append(
            f"| {key} | {v['sign_agrees_with_verdict']} of {v['designs']} | {v['censored_flypasts']} | "
            f"{v['windows_per_flypast_median_max'][0]:g} / {v['windows_per_flypast_median_max'][1]} | "
            + ("-" if cover is None else f"{cover:+.4f}")
            + f" ({v['kept_designs_above_it']} of {v['kept_designs']}) | "
            + " | ".join(
                f"{_pct(c['agreement'])} ({c['missed']} / {c['false_alarm']})"
                for c in v["requirements"].values()
            )
            + " |"
        )
    return lines


def _columns(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Per-(design, stiffness) data, compact: one list per quantity."""
    ok = [r for r in rows if r["status"] == 0 and r["truth"]["status"] == 0]

    def worst(r: Mapping[str, Any], key: str) -> float | None:
        vals = [fp[key] for fp in r["flypasts"]]
        return None if any(v is None for v in vals) else float(min(vals))

    return {
        "design": [[round(v, 6) for v in r["design"]] for r in ok],
        "stiffness": [r["stiffness"] for r in ok],
        "pi": [round(r["flypasts"][r["critical"]]["pi"], 4) for r in ok],
        "losses_per_revolution": [r["truth"]["losses_per_revolution"] for r in ok],
        "contact_margin": [round(r["truth"]["contact_margin"], 6) for r in ok],
        "predictions": {p: [int(r["predictions"][p]) for r in ok] for p in PREDICTORS},
        "rigid_physical_margin": [worst(r, "rigid_physical_margin") for r in ok],
        "compliant_physical_margin": [worst(r, "compliant_physical_margin") for r in ok],
        "conservative_physical_margin": [worst(r, "conservative_physical_margin") for r in ok],
        "simulated_min_force_ratio": [_simulated_min(r) for r in ok],
        **(
            {"simulated_margin": [round(r["simulated_margin"], 7) for r in ok]}
            if ok and all("simulated_margin" in r for r in ok)
            else {}
        ),
    }


def _simulated_min(r: Mapping[str, Any]) -> float | None:
    """The design's smallest simulated-flypast force ratio, rounded; None (JSON null) when a window failed."""
    v = simulated_min_force_ratio(r)
    return round(v, 6) if math.isfinite(v) else None


def _figure(path: Path, summary: Mapping[str, Any], cols: Mapping[str, Any], fmt: str) -> None:
    from ..render import require_matplotlib

    plt = require_matplotlib()
    ks = np.array(cols["stiffness"])
    margin = np.array(cols["contact_margin"])
    fig, axes = plt.subplots(2, 2, figsize=(12.0, 9.5))
    cmap = plt.get_cmap("viridis")
    uniq = sorted(set(ks.tolist()))
    for ax, key, title in zip(
        axes.ravel()[:3],
        ("rigid_physical_margin", "compliant_physical_margin", "conservative_physical_margin"),
        ("rigid chart", "compliant chart (raw)", "compliant chart (conservative)"),
        strict=True,
    ):
        x = np.array([np.nan if v is None else v for v in cols[key]], dtype=float)
        for i, k in enumerate(uniq):
            sel = ks == k
            ax.scatter(
                np.clip(x[sel], -1.0, 3.0), margin[sel], s=3, alpha=0.5,
                color=cmap(i / max(1, len(uniq) - 1)), label=f"k = {k:g} N/m",
            )  # fmt: skip
        ax.axhline(0.0, color="k", lw=0.6)
        ax.axvline(0.0, color="k", lw=0.6)
        ax.set_xlim(-1.0, 3.0)
        ax.set_xlabel(
            f"{title}: physical margin h1 / h1* - 1 (worst flypast; clipped to [-1, 3])", fontsize=9
        )
        ax.set_ylabel(
            "steady contact margin: min F / mean F (kept), -free-flight fraction (lost)", fontsize=8
        )
        ax.set_title(f"steady rigid simulation against the {title}", fontsize=10)
        ax.legend(fontsize=7, markerscale=3, loc="upper left")
    ax = axes[1, 1]
    bins = summary["by_pi"]
    centres = [math.sqrt(b["pi_range"][0] * b["pi_range"][1]) for b in bins]
    big = [b["designs"] >= 30 for b in bins]
    for p in PREDICTORS:
        y = [100.0 * b["agreement"][p] for b in bins]
        ax.plot(
            [c for c, g in zip(centres, big, strict=True) if g],
            [v for v, g in zip(y, big, strict=True) if g], "o-", ms=4, label=_LABELS[p],
        )  # fmt: skip
    ax.set_xscale("log")
    ax.set_xlabel("Pi = sqrt(k e / F0) at the critical flypast (bins with >= 30 designs)", fontsize=9)
    ax.set_ylabel(f"agreement with steady running [%] (horizon {summary['horizon']} revolutions)", fontsize=9)
    ax.set_title("agreement against the contact's Pi", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130, format=fmt)
    plt.close(fig)


def write_validity_report(
    out_dir: str | os.PathLike[str],
    rows: Sequence[Mapping[str, Any]],
    summary: Mapping[str, Any],
    meta: Mapping[str, Any],
) -> list[Path]:
    """Write ``validity_map.md``, ``.json`` and ``.png`` into ``out_dir`` (created if missing), atomically."""
    from .._io import ensure_dir

    paths = report_paths(out_dir, str(meta.get("sample", "uniform")))
    ensure_dir(out_dir)
    cols = _columns(rows)
    with atomic_outputs(*paths) as (md, js, png):
        md.write_text(validity_markdown(summary, meta), encoding="utf-8")
        js.write_text(
            json.dumps(
                {"meta": meta, "summary": summary, "rows": cols}, separators=(",", ":"), allow_nan=False
            )
            + "\n",
            encoding="utf-8",
        )
        _figure(png, summary, cols, "png")
    return paths
