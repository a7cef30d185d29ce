"""The comparison's figure, drawn from its JSON report alone (``python -m baselines.compare --replot``).

Three panels: B's best-reward curves (median over seeds), B's designs of the first seed in the plane of the
objective J and the rigid contact margin, and C's held-out reward of the deployable policies against training
steps, with the fixed designs and the per-condition upper bound as horizontal lines. Every mark is named in a
legend (no free-floating labels: designs of nearly equal J and margin would print over each other); where
several designs crowd near the lightest one that keeps the target margin, an inset enlarges them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from clearance_env.render import require_matplotlib

__all__ = ["comparison_figure", "draw_comparison"]

_MARKERS = ("o", "s", "^", "v", "D", "P", "X", "*", "<", ">", "h", "p")
_TARGET_MARGIN = 0.1


def _design_points(report: dict[str, Any]) -> list[tuple[str, float, float]]:
    """(method, J [1e-3 kg m^2], rigid min-force ratio) of B's designs for the report's first seed."""
    out = []
    for row in report["B"]:
        j = row["judged"]
        if j.get("rigid_min_force") is None or row["seed"] != report["seed"]:
            continue
        out.append((row["method"], j["J_mass_and_inertia"] * 1e3, j["rigid_min_force_ratio"]))
    return out


def _crowd(points: list[tuple[str, float, float]], span_x: float, span_y: float) -> list[int]:
    """Indices of the designs within 4 % of the axes' spans of the lightest design at the target margin."""
    near = [i for i, (_, _, r) in enumerate(points) if r >= _TARGET_MARGIN - 0.02 * span_y]
    if not near:
        return []
    i0 = min(near, key=lambda i: points[i][1])
    x0, y0 = points[i0][1], points[i0][2]
    return [
        i
        for i, (_, x, y) in enumerate(points)
        if abs(x - x0) <= 0.04 * span_x and abs(y - y0) <= 0.04 * span_y
    ]


def _empty_corner(points: list[tuple[str, float, float]], ax: Any) -> list[float]:
    """Inset bounds (axes fraction) in the corner of ``ax`` that holds the fewest designs."""
    x_lo, x_hi = ax.get_xlim()
    y_lo, y_hi = ax.get_ylim()
    fx = [(x - x_lo) / (x_hi - x_lo) for _, x, _ in points]
    fy = [(y - y_lo) / (y_hi - y_lo) for _, _, y in points]
    w, h = 0.38, 0.36
    corners = [[0.12, 0.58], [0.58, 0.58], [0.12, 0.1], [0.58, 0.1]]

    def count(c: list[float]) -> int:
        return sum(
            c[0] - 0.05 <= a <= c[0] + w + 0.05 and c[1] - 0.05 <= b <= c[1] + h + 0.05
            for a, b in zip(fx, fy, strict=True)
        )

    best = min(corners, key=count)
    return [best[0], best[1], w, h]


def _panel_curves(ax: Any, report: dict[str, Any]) -> None:
    curves: dict[str, list[list[tuple[int, float]]]] = {}
    for row in report["B"]:
        if row.get("curve"):
            curves.setdefault(row["method"], []).append(row["curve"])
    for name, runs in curves.items():
        n = min(len(c) for c in runs)
        arr = np.array([[r for _, r in c[:n]] for c in runs])
        calls = [c for c, _ in runs[0][:n]]
        ax.plot(calls, np.maximum(np.median(arr, axis=0), -10.0), label=name, lw=1.2)
    ax.set_xlabel("simulator calls")
    ax.set_ylabel("best reward so far, median over seeds (clipped at -10)")
    ax.set_title("B: fixed conditions", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")


def _panel_designs(ax: Any, report: dict[str, Any]) -> None:
    points = _design_points(report)
    cmap = require_matplotlib().colormaps["tab20"]
    # hollow markers, so that designs at (nearly) the same point all stay visible
    styles = [
        dict(
            marker=_MARKERS[i % len(_MARKERS)],
            facecolors="none",
            edgecolors=cmap(i % 10 * 2),
            s=48,
            linewidths=1.4,
        )
        for i in range(len(points))
    ]
    for (name, x, y), st in zip(points, styles, strict=True):
        ax.scatter(x, y, label=f"{name} ({x:.3f}, {y:.3f})", **st)
    ax.axhline(_TARGET_MARGIN, color="k", lw=0.8, ls="--", label=f"target margin {_TARGET_MARGIN:g}")
    ax.margins(0.08)
    ax.set_xlabel("J = Y0 + m (l3/2)^2 [1e-3 kg m^2]")
    ax.set_ylabel("rigid min contact force / mean nominal force (0: lost)")
    ax.set_title("B: designs, first seed (legend: J, margin)", fontsize=10)
    ax.grid(alpha=0.3)
    if points:
        x_lo, x_hi = ax.get_xlim()
        y_lo, y_hi = ax.get_ylim()
        crowd = _crowd(points, x_hi - x_lo, y_hi - y_lo)
        if len(crowd) >= 3:
            inset = ax.inset_axes(_empty_corner(points, ax))
            xs = [points[i][1] for i in crowd]
            ys = [points[i][2] for i in crowd]
            for i in crowd:
                inset.scatter(points[i][1], points[i][2], **styles[i])
            inset.axhline(_TARGET_MARGIN, color="k", lw=0.8, ls="--")
            pad_x = max(0.15 * (max(xs) - min(xs)), 2e-3 * (x_hi - x_lo))
            pad_y = max(0.15 * (max(ys) - min(ys)), 2e-3 * (y_hi - y_lo))
            inset.set_xlim(min(xs) - pad_x, max(xs) + pad_x)
            inset.set_ylim(min(min(ys), _TARGET_MARGIN) - pad_y, max(max(ys), _TARGET_MARGIN) + pad_y)
            inset.tick_params(labelsize=6)
            inset.grid(alpha=0.3)
            ax.indicate_inset_zoom(inset, edgecolor="0.4")
    ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, frameon=False)


def _panel_amortized(ax: Any, report: dict[str, Any]) -> None:
    algos: list[str] = []
    for row in report["C"]:
        if row.get("curve"):
            algo = row["method"].split()[0]
            if algo not in algos:
                algos.append(algo)
            steps, rew = zip(*row["curve"], strict=True)
            ax.plot(
                steps,
                rew,
                marker=_MARKERS[int(row["seed"]) % len(_MARKERS)],
                ms=3.5,
                lw=1,
                color=f"C{algos.index(algo)}",
                label=f"{algo} policy, seed {row['seed']}",
            )
    fixed = [r for row in report["C"] for r in row.get("rows", [])]
    fixed += [
        row for row in report["C"] if not row.get("curve") and not row.get("rows") and "mean_reward" in row
    ]
    line_styles = (":", "-.", (0, (1, 3)), (0, (5, 2, 1, 2)))
    for k, r in enumerate(fixed):
        ax.axhline(
            r["mean_reward"],
            lw=1.1,
            ls=line_styles[k % len(line_styles)],
            color=f"C{len(algos) + k}",
            label=f"{r['method']}: {r['mean_reward']:.2f}",
        )
    ax.set_xlabel("training steps")
    ax.set_ylabel("held-out mean reward of the deployable policy")
    ax.set_title("C: amortized design (lines: fixed designs, per-condition bound)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, frameon=False)


def draw_comparison(report: dict[str, Any]) -> Any:
    """The comparison's figure (matplotlib ``Figure``) from ``report``, the JSON the comparison writes."""
    plt = require_matplotlib()
    fig, (ax1, ax2, ax3) = plt.subplots(1, 3, figsize=(18, 6.6))
    _panel_curves(ax1, report)
    _panel_designs(ax2, report)
    _panel_amortized(ax3, report)
    fig.tight_layout()
    return fig


def comparison_figure(report: dict[str, Any], path: str | Path) -> None:
    """Draw :func:`draw_comparison` into ``path`` (PNG)."""
    plt = require_matplotlib()
    fig = draw_comparison(report)
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)
