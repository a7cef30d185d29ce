"""Figures: contact force against the nominal bearing force, force loci with flypasts (matplotlib).

matplotlib is an optional dependency (extra ``plot``); it is imported only when a figure is drawn, with
the non-interactive Agg backend unless a window is requested.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .events import SimulationResult
from .haines.hparams import haines_parameters
from .nominal import bearing_force
from .params import Scenario

__all__ = ["plot_contact_force", "require_matplotlib"]


def require_matplotlib(interactive: bool = False) -> Any:
    """Import matplotlib.pyplot (Agg backend unless ``interactive``) or raise a clear error."""
    try:
        import matplotlib

        if not interactive:
            matplotlib.use("Agg", force=True)
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise RuntimeError("plotting needs matplotlib: pip install 'clearance-env[plot]'") from exc
    return plt


def _last_revolution(result: SimulationResult, omega: float, revolutions: float = 1.0) -> np.ndarray:
    return result.t >= result.t[-1] - revolutions * 2.0 * np.pi / omega - 1e-12


def plot_contact_force(
    scenario: Scenario, results: dict[str, SimulationResult], path: str | Path, title: str = ""
) -> Path:
    """Seed Figs. 7-12 analogs: |F| against crank angle over the last revolution (nominal beside it), and
    the force locus in polar form with the flypasts marked. ``results`` maps a label to a simulation."""
    plt = require_matplotlib()
    fig = plt.figure(figsize=(12, 5))
    ax = fig.add_subplot(1, 2, 1)
    ax_polar = fig.add_subplot(1, 2, 2)
    th = np.linspace(0.0, 2 * np.pi, 3601)
    nominal = bearing_force(scenario, th)
    ax.plot(np.degrees(th), np.linalg.norm(nominal, axis=1), "k--", lw=1.2, label="nominal (zero clearance)")
    for label, res in results.items():
        m = _last_revolution(res, scenario.omega)
        order = np.argsort(res.crank_angle_deg[m])
        ax.plot(res.crank_angle_deg[m][order], res.normal_force[m][order], lw=0.8, label=label)
        ax_polar.plot(res.contact_force[m, 0], res.contact_force[m, 1], lw=0.8, label=label)
    ax.set_xlabel("crank angle [deg]")
    ax.set_ylabel("contact force at A [N]")
    ax.set_xlim(0, 360)
    ax.set_xticks(range(0, 361, 60))
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    ax_polar.plot(nominal[:, 0], nominal[:, 1], "k--", lw=1.0, label="nominal")
    ha = haines_parameters(scenario)
    for i, fp in enumerate(ha.flypasts):
        r = fp.Ru * fp.u
        ax_polar.plot(*r, "o", mfc="none", mec="r" if i == ha.critical else "orange", ms=8)
        ax_polar.annotate(
            f"{fp.crank_angle_deg:.0f}°, h1={fp.h1:.2f}",
            r,
            fontsize=8,
            xytext=(5, 5),
            textcoords="offset points",
        )
    ax_polar.plot(0, 0, "k+", ms=10)
    ax_polar.set_aspect("equal", "datalim")
    ax_polar.set_xlabel("F_x [N]")
    ax_polar.set_ylabel("F_y [N]")
    ax_polar.set_title("force locus on the coupler (flypasts circled)", fontsize=10)
    ax_polar.grid(alpha=0.3)
    cw = scenario.counterweight
    fig.suptitle(
        title
        or f"omega={scenario.omega:g} rad/s, e={scenario.clearance:g} m, "
        f"counterweight m={cw.mass:g} kg at ({cw.a:g}, {cw.b:g}) m"
    )
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
