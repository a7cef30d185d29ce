"""Figures: contact force at a clearance joint against the nominal reaction there, force loci with flypasts
(matplotlib).

matplotlib is an optional dependency (extra ``plot``); it is imported only when a figure is drawn, with
the non-interactive Agg backend unless a window is requested.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .haines.hparams import haines_parameters
from .nominal import bearing_force
from .params import Scenario
from .simulation.result import SimulationResult

__all__ = [
    "close_window",
    "contact_force_figure",
    "design_frame",
    "force_vs_angle",
    "nominal_joint_force",
    "plot_contact_force",
    "require_matplotlib",
    "show_frame",
]


def require_matplotlib(interactive: bool = False) -> Any:
    """Import matplotlib.pyplot (Agg backend unless ``interactive``) or raise a clear error."""
    try:
        import matplotlib

        if not interactive:
            matplotlib.use("Agg", force=True)
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("plotting needs matplotlib: pip install 'clearance-env[plot]'") from exc
    return plt


def _last_revolution(result: SimulationResult, omega: float) -> np.ndarray:
    """The last steady revolution (inside the result's steady window)."""
    return result.steady & (result.t >= result.t[-1] - 2.0 * np.pi / omega - 1e-12)


def nominal_joint_force(scenario: Scenario, joint: str, theta: np.ndarray) -> np.ndarray:
    """Nominal (zero-clearance) reaction at the revolute ``joint`` [N], ``(n, 2)``: the force on the joint's second
    body from its first (at A: on the coupler from the crank pin, :func:`clearance_env.nominal.bearing_force`),
    from :func:`clearance_env.mechanism.analysis.joint_load_and_rate` (every joint ideal, the crank at constant
    ``omega``)."""
    from .mechanism.analysis import joint_load_and_rate

    force, _rate = joint_load_and_rate(
        scenario.mechanism, scenario.counterweights, joint, scenario.omega, np.asarray(theta, dtype=float)
    )
    return force


def _joint_history(res: SimulationResult, joint: str) -> tuple[np.ndarray, np.ndarray]:
    """The contact force ``(n, 2)`` and its magnitude ``(n,)`` at ``joint`` of ``res``: the top-level histories for
    the result's own joint, the run's per-joint histories (``extras["joint_histories"]``) for another clearance
    joint of a run with several."""
    if joint == res.joint:
        return res.contact_force, res.normal_force
    histories = res.extras.get("joint_histories", {})
    if joint not in histories:
        raise ValueError(
            f"joint = {joint!r}: the {res.model} result has no history there; allowed: "
            f"{(res.joint, *(n for n in histories if n != res.joint))}"
        )
    force = histories[joint]["force"]
    return force[:, :2], force[:, 2]


def _second_body(scenario: Scenario, joint: str) -> str:
    """The name of the body the joint's force acts on (its second body)."""
    from .mechanism.compiled import linkage_of

    for jt in linkage_of(scenario.mechanism).joints:
        if jt.name == joint:
            return str(jt.second)
    raise ValueError(f"joint = {joint!r} is not a joint of the mechanism")  # unreachable: a clearance joint


def _plotted_joints(results: dict[str, SimulationResult], joints: tuple[str, ...] | None) -> tuple[str, ...]:
    if joints is not None:
        return tuple(joints)
    own = {res.joint for res in results.values()}
    if len(own) != 1:
        raise ValueError(f"joints = None: the results are at different joints {sorted(own)}; name the joints")
    return (own.pop(),)


def force_vs_angle(
    ax: Any,
    scenario: Scenario,
    results: dict[str, SimulationResult],
    nominal: bool = True,
    joint: str | None = None,
) -> None:
    """|F| at the clearance joint ``joint`` (default: the results' joint) against crank angle over each run's last
    revolution, and the nominal reaction's magnitude there (line ``gid`` ``"nominal <joint>"``)."""
    name = _plotted_joints(results, None if joint is None else (joint,))[0]
    if nominal:
        th = np.linspace(0.0, 2 * np.pi, 3601)
        ax.plot(
            np.degrees(th),
            np.linalg.norm(nominal_joint_force(scenario, name, th), axis=1),
            "k--",
            lw=1.0,
            label="nominal (zero clearance)",
            gid=f"nominal {name}",
        )
    for label, res in results.items():
        m = _last_revolution(res, scenario.omega)
        order = np.argsort(res.crank_angle_deg[m])
        _force, magnitude = _joint_history(res, name)
        ax.plot(res.crank_angle_deg[m][order], magnitude[m][order], lw=0.8, label=label)
    ax.set_xlabel("crank angle [deg]")
    ax.set_ylabel(f"contact force at {name} [N]")
    ax.set_xlim(0, 360)
    ax.set_xticks(range(0, 361, 60))
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=7)


def contact_force_figure(
    scenario: Scenario,
    results: dict[str, SimulationResult],
    title: str = "",
    joints: tuple[str, ...] | None = None,
) -> Any:
    """The figure of :func:`plot_contact_force` (a pyplot figure, open: the caller saves and closes it)."""
    plt = require_matplotlib()
    names = _plotted_joints(results, joints)
    fig = plt.figure(figsize=(12, 5 * len(names)))
    th = np.linspace(0.0, 2 * np.pi, 3601)
    for row, name in enumerate(names):
        ax = fig.add_subplot(len(names), 2, 2 * row + 1)
        ax_polar = fig.add_subplot(len(names), 2, 2 * row + 2)
        force_vs_angle(ax, scenario, results, joint=name)
        nominal = nominal_joint_force(scenario, name, th)
        for label, res in results.items():
            m = _last_revolution(res, scenario.omega)
            force, _magnitude = _joint_history(res, name)
            ax_polar.plot(force[m, 0], force[m, 1], lw=0.8, label=label)
        ax_polar.plot(
            nominal[:, 0], nominal[:, 1], "k--", lw=1.0, label="nominal", gid=f"nominal locus {name}"
        )
        ha = haines_parameters(scenario.only_joint(name))
        for i, fp in enumerate(ha.flypasts):
            r = fp.Ru * fp.u
            ax_polar.plot(
                *r, "o", mfc="none", mec="r" if i == ha.critical else "orange", ms=8, gid=f"flypast {name}"
            )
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
        ax_polar.set_title(
            f"force locus at {name} on the {_second_body(scenario, name)} (flypasts circled)", fontsize=10
        )
        ax_polar.grid(alpha=0.3)
    cw = scenario.counterweight
    fig.suptitle(
        title
        or f"omega={scenario.omega:g} rad/s, e={scenario.clearance:g} m, "
        f"counterweight m={cw.mass:g} kg at ({cw.a:g}, {cw.b:g}) m"
    )
    fig.tight_layout()
    return fig


def plot_contact_force(
    scenario: Scenario,
    results: dict[str, SimulationResult],
    path: str | Path,
    title: str = "",
    fmt: str | None = None,
    joints: tuple[str, ...] | None = None,
) -> Path:
    """Seed Figs. 7-12 analogs: |F| against crank angle over the last revolution (the nominal reaction beside
    it), and the force locus in polar form with the flypasts marked; one row per joint of ``joints``.
    ``results`` maps a label to a simulation.

    ``joints`` (default: the results' own joint, :attr:`SimulationResult.joint`, which must be the same for all):
    the clearance joints to draw. At each the nominal curve is the reaction there with every joint ideal
    (:func:`nominal_joint_force`) and the flypasts are those of clearance at that joint alone
    (:func:`clearance_env.haines.hparams.haines_parameters` of ``scenario.only_joint(name)``); a run with several
    clearance joints gives each joint's force from its per-joint histories."""
    return _save(contact_force_figure(scenario, results, title, joints), path, fmt)


def _save(fig: Any, path: str | Path, fmt: str | None = None) -> Path:
    """Write the figure to ``path`` (its directory must exist) and close it."""
    plt = require_matplotlib()
    path = Path(path)
    fig.savefig(path, dpi=120, format=fmt)
    plt.close(fig)
    return path


def design_frame(scenario: Scenario, result: SimulationResult | None = None) -> np.ndarray:
    """RGB image ``(H, W, 3)`` uint8: the mechanism at its critical flypast with the counterweight, and the
    contact force over the last simulated revolution beside the nominal bearing force.

    Drawn on its own Agg canvas, without pyplot, so that drawing a frame never switches the process's
    backend (the ``"human"`` render mode shows the frames through pyplot's interactive backend)."""
    require_matplotlib(interactive=True)  # the import check only: the backend is left alone
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .nominal import nominal_analysis

    ha = haines_parameters(scenario)
    fp = ha.critical_flypast
    na = nominal_analysis(scenario, np.array([fp.crank_angle]))
    fig = Figure(figsize=(8, 3.6), dpi=80)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 2, 1)
    o = np.zeros(2)
    a = na.crank_pin.position[0]
    b = na.slider.position[0]
    p = na.counterweight.position[0]
    g = na.coupler_com.position[0]
    ax.plot([o[0], a[0]], [o[1], a[1]], "-", lw=4, color="tab:blue", solid_capstyle="round")
    ax.plot([a[0], b[0]], [a[1], b[1]], "-", lw=4, color="tab:green", solid_capstyle="round")
    ax.plot([b[0] - 0.02, b[0] + 0.02], [scenario.mechanism.offset] * 2, "-", lw=8, color="0.5")
    ax.axhline(scenario.mechanism.offset, color="0.8", lw=0.8, zorder=0)
    m = scenario.counterweight.mass
    if m > 0:
        ax.plot([g[0], p[0]], [g[1], p[1]], "-", lw=1.5, color="0.3")
        ax.plot(*p, "o", ms=4 + 30 * m, color="tab:red")
    r = fp.Ru * fp.u
    scale = 0.05 / max(fp.Ru, 1e-9)
    ax.annotate("", xy=a + scale * r, xytext=a, arrowprops=dict(arrowstyle="->", color="k"))
    ax.plot(*o, "k^", ms=8)
    ax.set_aspect("equal")
    ax.set_title(f"critical flypast {fp.crank_angle_deg:.0f} deg: h1={fp.h1:.2f} h3={fp.h3:.2f}", fontsize=9)
    ax.set_xticks([])
    ax.set_yticks([])
    ax2 = fig.add_subplot(1, 2, 2)
    th = np.linspace(0, 2 * np.pi, 721)
    ax2.plot(
        np.degrees(th), np.linalg.norm(bearing_force(scenario, th), axis=1), "k--", lw=1, label="nominal"
    )
    if result is not None and result.t.size > 1:
        msk = _last_revolution(result, scenario.omega)
        order = np.argsort(result.crank_angle_deg[msk])
        ax2.plot(
            result.crank_angle_deg[msk][order],
            result.normal_force[msk][order],
            lw=0.8,
            label=f"{result.model} simulation",
        )
    ax2.set_xlim(0, 360)
    ax2.set_xlabel("crank angle [deg]", fontsize=8)
    ax2.set_ylabel("contact force [N]", fontsize=8)
    ax2.tick_params(labelsize=7)
    ax2.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


_WINDOW: dict[str, Any] = {}


def _non_interactive_backend() -> str | None:
    """The name of matplotlib's backend if it cannot open a window (e.g. ``agg`` without a display), else None."""
    import matplotlib

    backend = str(matplotlib.get_backend()).lower()
    try:
        from matplotlib.backends import BackendFilter, backend_registry

        batch = backend_registry.list_builtin(BackendFilter.NON_INTERACTIVE)
    except ImportError:  # matplotlib < 3.9
        from matplotlib import rcsetup

        batch = rcsetup.non_interactive_bk
    return backend if backend in {b.lower() for b in batch} else None


def show_frame(frame: np.ndarray) -> None:
    """Show a frame in a window (render mode ``"human"``); warns once, naming the backend, if none can open."""
    plt = require_matplotlib(interactive=True)
    backend = _non_interactive_backend()
    if backend is not None:
        if not _WINDOW.get("warned"):
            import warnings

            warnings.warn(
                f"render_mode='human': matplotlib's backend {backend!r} is non-interactive (no display?), so "
                "no window is shown; use render_mode='rgb_array', or set MPLBACKEND to an interactive backend "
                "(e.g. TkAgg, QtAgg) on a machine with a display",
                UserWarning,
                stacklevel=2,
            )
            _WINDOW["warned"] = True
        return
    if "image" not in _WINDOW:
        fig, ax = plt.subplots()
        ax.axis("off")
        _WINDOW["fig"], _WINDOW["image"] = fig, ax.imshow(frame)
        plt.ion()
        plt.show(block=False)
    else:
        _WINDOW["image"].set_data(frame)
    _WINDOW["fig"].canvas.draw_idle()
    plt.pause(0.001)


def close_window() -> None:
    _WINDOW.pop("warned", None)
    if "fig" in _WINDOW:
        plt = require_matplotlib(interactive=True)
        plt.close(_WINDOW.pop("fig"))
        _WINDOW.clear()
