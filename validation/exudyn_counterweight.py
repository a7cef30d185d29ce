r"""Cross-check of counterweighted designs at their worst operating points: Exudyn against simulate_flexible.

Run from the repository root: ``python -m validation.exudyn_counterweight`` (needs the optional extras
``validate`` and ``plot``; ``--help`` lists the options). It writes
``results/exudyn_counterweight_comparison.md`` (tables) and ``results/exudyn_counterweight_comparison.png``
(figure) and prints the tables. Default run: points 1-4, the Exudyn convergence runs at two of them and
a speed scan, 56 minutes on a heavily loaded 2-core machine (load average 6-23). The current robust design's
points: ``python -m validation.exudyn_counterweight --points 5,6,7 --scan-point 0 --name
exudyn_counterweight_robust`` writes ``results/exudyn_counterweight_robust.md`` and ``.png`` (2.7 minutes at
load 3).
``tests/validation/test_exudyn_counterweight.py`` runs a short piece of it.

Why these points
----------------
A counterweight design is verified on clearance_env's flexible simulator (``docs/robust-design.md``). Its
verdict at the envelope's worst points rests on one model; this script checks those points with an
independent code. The points (:data:`POINTS`):

* the robust design of ``examples/paper.toml`` (m = 0.14666 kg, a = -0.12613 m, b = -0.03911 m) at
  95 rad/s, e = 300 um, k = 1e8 and 2e8 N/m: a narrow dip of the minimum contact force, 94-96 rad/s, where
  the flexible crank matters;
* the seed's margin-1.4 design (0.1605, -0.1177, -0.0542) at the reference point (100 rad/s, 50 um,
  1e8 N/m), where both codes keep contact by a wide margin, and at 93 rad/s, 300 um, 1e8 N/m, in a dip;
* the design ``examples/paper.toml`` returns now, with the dip search (m = 0.16102 kg, a = -0.12656 m,
  b = -0.03707 m), at the three worst points of its flexible verification
  (``results/design_paper/design.json``), all at e = 300 um: 89.3636 rad/s with k = 5e7 N/m (min force
  ratio 0.209, the worst), 90.8587 rad/s with 2e8 N/m (0.247) and 90.9061 rad/s with 5e7 N/m (0.264).
  The requirement there is a minimum force of at least 0.1 x the mean nominal bearing force; the verdicts
  give each code's ratio.

Points 1-2 document that the earlier design lost contact in Exudyn inside a dip its envelope missed;
points 5-7 check the current design where its margin is smallest.

The Exudyn model
----------------
The flexible mechanism of :mod:`validation.exudyn_flexible` (:func:`validation.exudyn_flexible.build_model`)
with both links flexible: an ANCF cable coupler (``--elements``, default 8) and an ANCF cable crank
(``--crank-elements``, default 4) clamped to the driven shaft, the slider pinned to the coupler's B node,
joint A the Kelvin-Voigt connector of :mod:`validation.common`. Both designs put the counterweight beyond
the coupler's A end (``l3/2 + a < 0``): it is an Exudyn rigid body of the counterweight's mass (centroidal
inertia ``1e-9 m``, a point mass) joined by an ``ObjectJointGeneric`` (x, y and the rotation constrained)
to a rigid marker at the coupler's A node. The marker's rotation is that of the node's slope vector
``r'``, so the mass sits at ``r_A + R(angle(r')) (l3/2 + a, b)``: a rigid arm on the end section, as
clearance_env has it (``docs/models/flexible.md#counterweight``), but geometrically exact (clearance_env
linearizes the arm's rotation).

Compared
--------
clearance_env: :func:`clearance_env.flexible.simulate_flexible` with its defaults (2 + 4 quintic elements,
both links steel, rtol 3e-5), and its converged variant (rtol 3e-6, 4 + 8 elements); also without rotary
inertia (the ANCF cable has none). Exudyn: generalized-alpha index 3, ``rho_inf = 0.9``, fixed step
``--step`` (default 2e-6 s) with ``adaptiveStep`` as a safety net; its convergence: the step halved and
both meshes doubled, at the points of ``--convergence``. Both start from the undeformed, centred state
with the nominal velocities and run ``--revolutions`` (default 6), the first ``--transient`` (default 2)
discarded; statistics over the steady revolutions. Per point the table gives the losses per revolution
(mean, and the count in each steady revolution), the free-flight fraction, the minimum and maximum force,
the crank angle of the minimum force, the minimum force of each steady revolution (the steady-state
check), and the RMS difference of ``|F|`` from clearance_env's default run.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from clearance_env.contact import cycle_mean_inertia
from clearance_env.flexible import FlexibleLinks, FlexibleOptions
from clearance_env.nominal import mean_bearing_force
from clearance_env.params import Counterweight, Scenario, preset

from .common import (
    ROOT,
    FloatArray,
    banner,
    check_contact_law,
    command_line,
    contact_of,
    first_loss_cell,
    load_average,
    markdown_table,
    pyplot,
    require_matplotlib,
    save_figure,
    trace_difference,
    versions_bullet,
    write_report,
)
from .exudyn_flexible import (
    DAMPING_RATIO,
    STEEL_E,
    ExudynRun,
    FlexSettings,
    PackageRun,
    package_damping,
    run_exudyn,
    run_package,
)

MODULE = "validation.exudyn_counterweight"

ROBUST_DESIGN = Counterweight(0.14666, -0.12613, -0.03911)
"""An earlier design of ``clearance-env design --config examples/paper.toml`` (before the dip search refined
the envelope); its points 1-2 document where it failed."""
ROBUST_DESIGN_DIPS = Counterweight(0.16102, -0.12656, -0.03707)
"""The design ``clearance-env design --config examples/paper.toml`` returns now
(``results/design_paper/design.json``, J = 3.7306e-3 kg m^2), rounded to 0.01 g and 0.01 mm."""
SEED_MARGIN_14 = Counterweight(0.1605, -0.1177, -0.0542)
"""The seed's published design with flypast margin 1.4 (``REFERENCE_DESIGNS['margin-1.4']``)."""


@dataclass(frozen=True)
class CheckPoint:
    """A design at one operating point: crank speed, radial clearance, contact stiffness."""

    design_name: str
    design: Counterweight
    omega: float
    """[rad/s]"""
    clearance: float
    """[m]"""
    stiffness: float
    """Kelvin-Voigt k [N/m]."""

    def scenario(self, preset_name: str = "paper") -> Scenario:
        """The preset with this design, speed, clearance and stiffness (damping ratio of the preset)."""
        d = self.design
        return (
            preset(preset_name)
            .with_design(d.mass, d.a, d.b)
            .with_omega(self.omega)
            .with_clearance(self.clearance)
            .with_contact(stiffness=self.stiffness)
        )

    @property
    def label(self) -> str:
        return (
            f"{self.design_name}, {self.omega:g} rad/s, {1e6 * self.clearance:g} um, "
            f"k = {self.stiffness:.0e} N/m"
        )


POINTS: tuple[CheckPoint, ...] = (
    CheckPoint("robust design", ROBUST_DESIGN, 95.0, 3e-4, 1e8),
    CheckPoint("robust design", ROBUST_DESIGN, 95.0, 3e-4, 2e8),
    CheckPoint("seed margin-1.4", SEED_MARGIN_14, 100.0, 5e-5, 1e8),
    CheckPoint("seed margin-1.4", SEED_MARGIN_14, 93.0, 3e-4, 1e8),
    CheckPoint("robust design (dip search)", ROBUST_DESIGN_DIPS, 89.3636, 3e-4, 5e7),
    CheckPoint("robust design (dip search)", ROBUST_DESIGN_DIPS, 90.8587, 3e-4, 2e8),
    CheckPoint("robust design (dip search)", ROBUST_DESIGN_DIPS, 90.9061, 3e-4, 5e7),
)
"""The checked points, numbered 1-7 on the command line (new points are appended: the numbers stay)."""


# ----------------------------------------------------------------------------------------------------------
# traces and statistics


@dataclass(frozen=True)
class Trace:
    """|F| at A over the steady revolutions of one run of either code, and its summary."""

    label: str
    t: FloatArray
    normal_force: FloatArray
    omega: float
    t_start: float
    losses_per_rev: float
    losses_each_rev: tuple[int, ...]
    free_flight_fraction: float
    first_loss_deg: float | None
    min_force: float
    max_force: float
    wall_time_s: float
    steps: str

    @property
    def min_force_angle_deg(self) -> float:
        """Crank angle of the smallest sampled |F| over the steady revolutions, in [0, 360) [deg]."""
        m = self.t >= self.t_start
        i = int(np.argmin(self.normal_force[m]))
        return float(np.degrees(np.mod(self.omega * self.t[m][i], 2.0 * math.pi)))

    def min_force_each_rev(self) -> list[float]:
        """The smallest sampled |F| in each full steady revolution [N]."""
        period = 2.0 * math.pi / self.omega
        n = math.floor((self.t[-1] - self.t_start) / period + 1e-9)
        out = []
        for i in range(n):
            lo, hi = self.t_start + i * period, self.t_start + (i + 1) * period
            m = (self.t >= lo - 1e-12) & (self.t <= hi + 1e-12)
            out.append(float(self.normal_force[m].min()))
        return out


def trace_of_package(run: PackageRun, omega: float, t_start: float) -> Trace:
    res, st = run.result, run.result.statistics
    return Trace(
        run.label,
        res.t,
        res.normal_force,
        omega,
        t_start,
        st.loss_events_per_rev,
        st.losses_per_revolution,
        st.free_flight_fraction,
        st.first_loss_crank_angle_deg,
        st.min_contact_force,
        st.max_contact_force,
        run.wall_time_s,
        str(res.nsteps),
    )


def trace_of_exudyn(run: ExudynRun, omega: float, t_start: float) -> Trace:
    s, st = run.settings, run.statistics
    return Trace(
        trace_of_label(s),
        run.t,
        run.normal_force,
        omega,
        t_start,
        st.loss_events_per_rev,
        st.losses_per_revolution,
        st.free_flight_fraction,
        st.first_loss_crank_angle_deg,
        st.min_contact_force,
        st.max_contact_force,
        run.wall_time_s,
        f"{run.steps} ({run.nominal_steps})",
    )


@dataclass
class PointResult:
    point: CheckPoint
    scenario: Scenario
    package: list[Trace]
    """clearance_env runs; the first is the reference (defaults)."""
    exudyn: list[Trace]
    """Exudyn runs; the first is the default settings, then the convergence runs."""


# ----------------------------------------------------------------------------------------------------------
# runs


def check_point(
    point: CheckPoint,
    revolutions: float,
    transient: float,
    exudyn_settings: Sequence[FlexSettings],
    samples: int = 3600,
    package_variants: bool = True,
    log: Callable[[str], None] = print,
) -> PointResult:
    """Both codes at one point: clearance_env's runs (default first) and Exudyn's (``exudyn_settings``)."""
    sc = point.scenario()
    check_contact_law(contact_of(sc))
    t_start = transient * 2.0 * math.pi / sc.omega
    variants: list[tuple[str, FlexibleLinks, FlexibleOptions | None]] = [
        ("clearance-env, defaults (2 + 4 el., rtol 3e-5)", FlexibleLinks(), None)
    ]
    if package_variants:
        variants += [
            (
                "clearance-env, 4 + 8 el., rtol 3e-6",
                FlexibleLinks(elements_crank=4, elements_coupler=8),
                FlexibleOptions(rtol=3e-6),
            ),
            ("clearance-env, no rotary inertia", FlexibleLinks(rotary_inertia=False), None),
            (
                "clearance-env, no geometric stiffening",
                FlexibleLinks(geometric_stiffening=False),
                None,
            ),
        ]
    package = []
    for label, links, options in variants:
        run = run_package(sc, links, revolutions, transient, samples, label, options)
        package.append(trace_of_package(run, sc.omega, t_start))
        log(f"  {point.label}: {_summary(package[-1])}")
    beta, _ = package_damping(sc, STEEL_E, DAMPING_RATIO)
    exudyn = []
    for s in exudyn_settings:
        run = run_exudyn(sc, s, revolutions, t_start, beta)
        exudyn.append(trace_of_exudyn(run, sc.omega, t_start))
        log(f"  {point.label}: {_summary(exudyn[-1])}")
    return PointResult(point, sc, package, exudyn)


def _summary(tr: Trace) -> str:
    return (
        f"{tr.label}: {tr.wall_time_s:.1f} s, losses/rev {tr.losses_per_rev:.2f} {list(tr.losses_each_rev)}, "
        f"F {tr.min_force:.2f}..{tr.max_force:.2f} N, min at {tr.min_force_angle_deg:.1f} deg"
    )


@dataclass
class SpeedScan:
    """One point's design, clearance and stiffness over a range of crank speeds, both codes."""

    point: CheckPoint
    package: list[Trace]
    """clearance-env default runs at ``package_speeds``."""
    package_speeds: list[float]
    exudyn: list[Trace]
    """Exudyn runs (default settings) at ``exudyn_speeds``."""
    exudyn_speeds: list[float]


def scan_speeds(
    point: CheckPoint,
    package_speeds: Sequence[float],
    exudyn_speeds: Sequence[float],
    revolutions: float,
    transient: float,
    settings: FlexSettings,
    known: PointResult | None = None,
    log: Callable[[str], None] = print,
) -> SpeedScan:
    """clearance-env and Exudyn at ``point`` with the crank speed varied (``known``: the point's own runs)."""
    pk, ex = [], []
    for w in package_speeds:
        sc = replace(point, omega=w).scenario()
        t_start = transient * 2.0 * math.pi / w
        run = run_package(sc, FlexibleLinks(), revolutions, transient, 3600, "clearance-env, defaults")
        pk.append(trace_of_package(run, w, t_start))
    for w in exudyn_speeds:
        if known is not None and w == known.point.omega and known.exudyn[0].label == trace_of_label(settings):
            ex.append(known.exudyn[0])
            continue
        pt = replace(point, omega=w)
        sc = pt.scenario()
        beta, _ = package_damping(sc, STEEL_E, DAMPING_RATIO)
        run = run_exudyn(sc, settings, revolutions, transient * 2.0 * math.pi / w, beta)
        ex.append(trace_of_exudyn(run, w, transient * 2.0 * math.pi / w))
        log(f"  scan {pt.label}: {_summary(ex[-1])}")
    return SpeedScan(point, pk, list(package_speeds), ex, list(exudyn_speeds))


def trace_of_label(settings: FlexSettings) -> str:
    """The label :func:`trace_of_exudyn` gives a run with these settings."""
    crank = "rigid crank" if settings.crank_elements == 0 else f"{settings.crank_elements} crank el."
    return f"Exudyn, {settings.elements} coupler + {crank}, h = {settings.step:.3g} s"


def scan_table(scan: SpeedScan) -> str:
    header = [
        "omega [rad/s]",
        "clearance-env min F [N]",
        "losses / rev",
        "min-F angle [deg]",
        "Exudyn min F [N]",
        "losses / rev",
        "free-flight fraction",
        "min-F angle [deg]",
    ]
    pk = dict(zip(scan.package_speeds, scan.package, strict=True))
    ex = dict(zip(scan.exudyn_speeds, scan.exudyn, strict=True))
    rows = []
    for w in sorted(set(pk) | set(ex)):
        a, b = pk.get(w), ex.get(w)
        rows.append(
            [
                f"{w:g}",
                *(
                    ["-"] * 3
                    if a is None
                    else [f"{a.min_force:.2f}", f"{a.losses_per_rev:.2f}", f"{a.min_force_angle_deg:.1f}"]
                ),
                *(
                    ["-"] * 4
                    if b is None
                    else [
                        f"{b.min_force:.2f}",
                        f"{b.losses_per_rev:.2f}",
                        f"{b.free_flight_fraction:.5f}",
                        f"{b.min_force_angle_deg:.1f}",
                    ]
                ),
            ]
        )
    return markdown_table(header, rows)


# ----------------------------------------------------------------------------------------------------------
# report


TABLE_HEADER = (
    "point",
    "code, settings",
    "losses / rev",
    "losses in each steady rev.",
    "free-flight fraction",
    "first loss [deg]",
    "min F [N]",
    "min-F angle [deg]",
    "max F [N]",
    "min F of each steady rev. [N]",
    "RMS dF vs clearance-env [N] (rel.)",
    "steps",
    "wall [s]",
)


def _row(point: str, tr: Trace, ref: Trace | None) -> list[str]:
    if ref is None:
        diff = "(reference)"
    else:
        rms, _, rel = trace_difference(ref.t, ref.normal_force, tr.t, tr.normal_force, ref.t_start)
        diff = f"{rms:.2f} ({100 * rel:.2f} %)"
    each = tr.losses_each_rev
    return [
        point,
        tr.label,
        f"{tr.losses_per_rev:.2f}",
        " ".join(str(c) for c in each) if each else "-",
        f"{tr.free_flight_fraction:.5f}",
        first_loss_cell(tr.first_loss_deg),
        f"{tr.min_force:.2f}",
        f"{tr.min_force_angle_deg:.1f}",
        f"{tr.max_force:.1f}",
        " ".join(f"{f:.1f}" for f in tr.min_force_each_rev()),
        diff,
        tr.steps,
        f"{tr.wall_time_s:.1f}",
    ]


def agreement_table(results: Sequence[PointResult]) -> str:
    rows = []
    for r in results:
        ref = r.package[0]
        name = f"{POINTS.index(r.point) + 1}: {r.point.label}" if r.point in POINTS else r.point.label
        for j, tr in enumerate([*r.package, *r.exudyn]):
            rows.append(_row(name if j == 0 else "", tr, None if tr is ref else ref))
    return markdown_table(TABLE_HEADER, rows)


def verdict_lines(results: Sequence[PointResult]) -> list[str]:
    """One line a point: do the default runs of both codes agree on contact kept / lost? With each code's
    minimum force over the mean nominal bearing force (the design requirement's ratio)."""
    out = []
    for r in results:
        pk, ex = r.package[0], r.exudyn[0]
        lost_pk, lost_ex = pk.losses_per_rev > 0.0, ex.losses_per_rev > 0.0
        if lost_pk == lost_ex:
            what = "both lose contact" if lost_pk else "both keep contact"
            agree = "agree"
        else:
            what = (
                f"clearance-env {'loses' if lost_pk else 'keeps'} contact, "
                f"Exudyn {'loses' if lost_ex else 'keeps'} it"
            )
            agree = "DISAGREE"
        f_ref = mean_bearing_force(r.scenario)
        out.append(
            f"* {r.point.label}: {agree}: {what} (min F / mean nominal bearing force {pk.min_force / f_ref:.3f} / "
            f"{ex.min_force / f_ref:.3f}, F_ref = {f_ref:.1f} N; losses / rev {pk.losses_per_rev:.2f} / "
            f"{ex.losses_per_rev:.2f}; min F {pk.min_force:.2f} / {ex.min_force:.2f} N at "
            f"{pk.min_force_angle_deg:.1f} / {ex.min_force_angle_deg:.1f} deg; max F {pk.max_force:.1f} / "
            f"{ex.max_force:.1f} N)."
        )
    return out


def plot(results: Sequence[PointResult], scan: SpeedScan | None, path: Path) -> None:
    """|F| over the last steady revolution (top) and around clearance-env's minimum (middle), each point;
    the speed scan's minimum force and Exudyn's free-flight fraction (bottom)."""
    plt = pyplot()
    n = len(results)
    rows = 3 if scan is not None else 2
    fig = plt.figure(figsize=(max(4.6 * n, 10.0), 3.7 * rows))
    grid = fig.add_gridspec(rows, n)
    axes = [[fig.add_subplot(grid[row, col]) for col in range(n)] for row in range(2)]
    for col, r in enumerate(results):
        omega = r.scenario.omega
        period = 2.0 * math.pi / omega
        ref = r.package[0]
        t_last = ref.t[-1] - period
        turns = 2.0 * math.pi * round(omega * t_last / (2.0 * math.pi))
        centre = ref.min_force_angle_deg
        styles = [("C0", "-", 2.6, 0.5, ref), ("k", "-", 0.8, 1.0, r.exudyn[0])]
        styles += [("C3", "--", 0.8, 1.0, tr) for tr in r.exudyn[1:2]]
        for color, ls, lw, alpha, tr in styles:
            m = tr.t >= t_last - 1e-12
            ang = np.degrees(tr.omega * tr.t[m] - turns)
            for row in (0, 1):
                axes[row][col].plot(
                    ang, tr.normal_force[m], color=color, ls=ls, lw=lw, alpha=alpha, label=tr.label
                )
        axes[0][col].set_title(r.point.label, fontsize=9)
        axes[0][col].set_xlim(0, 360)
        axes[0][col].set_xticks(range(0, 361, 60))
        axes[1][col].set_xlim(centre - 15.0, centre + 15.0)
        top = max(50.0, 4.0 * max(ref.min_force, r.exudyn[0].min_force))
        axes[1][col].set_ylim(-0.05 * top, top)
        axes[1][col].set_xlabel("crank angle [deg], last steady revolution")
        for row in (0, 1):
            axes[row][col].grid(alpha=0.3)
        axes[0][col].legend(fontsize=6, loc="upper left")
    axes[0][0].set_ylabel("|F| at A [N]")
    axes[1][0].set_ylabel("|F| at A [N], near clearance-env's minimum")
    if scan is not None:
        ax = fig.add_subplot(grid[2, :])
        ax.plot(
            scan.package_speeds,
            [tr.min_force for tr in scan.package],
            "o-",
            color="C0",
            ms=3,
            label="clearance-env: min F over the steady revolutions",
        )
        ax.plot(
            scan.exudyn_speeds,
            [tr.min_force for tr in scan.exudyn],
            "s-",
            color="k",
            ms=4,
            label="Exudyn: min F",
        )
        ax.set_xlabel("crank speed omega [rad/s]")
        ax.set_ylabel("min |F| at A [N]")
        ax.grid(alpha=0.3)
        twin = ax.twinx()
        twin.plot(
            scan.exudyn_speeds,
            [tr.free_flight_fraction for tr in scan.exudyn],
            "^:",
            color="C3",
            ms=4,
            label="Exudyn: free-flight fraction (right)",
        )
        twin.plot(
            scan.package_speeds,
            [tr.free_flight_fraction for tr in scan.package],
            "v:",
            color="C2",
            ms=3,
            label="clearance-env: free-flight fraction (right)",
        )
        twin.set_ylabel("free-flight fraction [-]")
        handles = ax.get_legend_handles_labels()
        more = twin.get_legend_handles_labels()
        ax.legend(handles[0] + more[0], handles[1] + more[1], fontsize=7, loc="upper right")
        ax.set_title(
            f"speed scan: {scan.point.design_name}, {1e6 * scan.point.clearance:g} um, "
            f"k = {scan.point.stiffness:.0e} N/m",
            fontsize=9,
        )
    fig.suptitle(
        "Counterweighted designs at their worst points: clearance-env flexible model against Exudyn ANCF"
    )
    save_figure(fig, path, dpi=100)


# ----------------------------------------------------------------------------------------------------------
# command line


def _index_list(text: str) -> list[int]:
    try:
        values = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected point numbers 1-{len(POINTS)} separated by commas, got {text!r}"
        ) from None
    if any(not 1 <= v <= len(POINTS) for v in values):
        raise argparse.ArgumentTypeError(f"point numbers must lie in 1-{len(POINTS)}, got {text!r}")
    return values


def _speed_list(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected crank speeds [rad/s] separated by commas, got {text!r}"
        ) from None
    if any(not (math.isfinite(v) and v > 0.0) for v in values):
        raise argparse.ArgumentTypeError(f"crank speeds must be positive and finite, got {text!r}")
    return values


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog=f"python -m {MODULE}",
        description="Check counterweighted designs at their worst points: simulate_flexible against Exudyn.",
    )
    numbered = "; ".join(f"{i + 1}: {pt.label}" for i, pt in enumerate(POINTS))
    p.add_argument(
        "--points",
        type=_index_list,
        default=[1, 2, 3, 4],
        help=f"{numbered} (default 1,2,3,4: results/exudyn_counterweight_comparison.md)",
    )
    p.add_argument(
        "--convergence",
        type=_index_list,
        default=[1, 4],
        help="points where Exudyn also runs with the step halved and both meshes doubled (default 1,4)",
    )
    p.add_argument("--revolutions", type=float, default=6.0, help="revolutions run (default 6)")
    p.add_argument("--transient", type=float, default=2.0, help="revolutions discarded (default 2)")
    p.add_argument("--step", type=float, default=2e-6, help="Exudyn step [s] (default 2e-6)")
    p.add_argument("--elements", type=int, default=8, help="ANCF coupler elements (default 8)")
    p.add_argument("--crank-elements", type=int, default=4, help="ANCF crank elements (default 4)")
    p.add_argument(
        "--scan-point",
        type=int,
        default=1,
        help="point whose crank speed is scanned in both codes (0: no scan; default 1)",
    )
    p.add_argument(
        "--scan-exudyn",
        type=_speed_list,
        default=[93.0, 94.0, 94.5, 95.0, 95.5, 96.0, 97.0],
        help="crank speeds of the scan's Exudyn runs [rad/s] (default 93,94,94.5,95,95.5,96,97)",
    )
    p.add_argument(
        "--scan-package",
        type=_speed_list,
        default=[float(w) for w in np.arange(91.0, 99.01, 0.25)],
        help="crank speeds of the scan's clearance-env runs [rad/s] (default 91 to 99 by 0.25)",
    )
    p.add_argument("--out-dir", type=Path, default=ROOT / "results")
    p.add_argument("--name", default="exudyn_counterweight_comparison", help="file stem of the .md and .png")
    p.add_argument("--no-write", action="store_true", help="print only, write no files")
    args = p.parse_args(argv)
    if not args.revolutions > args.transient + 1.0 - 1e-9 or args.transient < 0.0:
        p.error(
            f"--revolutions {args.revolutions:g} must exceed --transient {args.transient:g} by at least one "
            "revolution (transient >= 0)"
        )
    if not 0.0 < args.step <= 1e-4:
        p.error(f"--step {args.step:g} must lie in (0, 1e-4] s")
    if not 0 <= args.scan_point <= len(POINTS):
        p.error(f"--scan-point {args.scan_point} must lie in 0-{len(POINTS)}")
    if args.elements < 1 or args.crank_elements < 1:
        p.error(f"--elements {args.elements} and --crank-elements {args.crank_elements} must be >= 1")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    require_matplotlib(args.no_write)
    wall0 = time.perf_counter()
    load = load_average()
    print(banner(load))
    base = FlexSettings(args.step, elements=args.elements, crank_elements=args.crank_elements, clearance=True)
    finer = [
        replace(base, step=0.5 * args.step),
        replace(base, elements=2 * args.elements, crank_elements=2 * args.crank_elements),
    ]
    results = []
    for i in args.points:
        settings = [base, *finer] if i in args.convergence else [base]
        results.append(check_point(POINTS[i - 1], args.revolutions, args.transient, settings))
    scan = None
    if args.scan_point:
        point = POINTS[args.scan_point - 1]
        known = next((r for r in results if r.point == point), None)
        scan = scan_speeds(
            point, args.scan_package, args.scan_exudyn, args.revolutions, args.transient, base, known
        )

    converged = [c for c in args.convergence if c in args.points]
    command = command_line(MODULE, argv)
    first = results[0].scenario
    parts = [
        "# Counterweighted designs at their worst points: simulate_flexible against Exudyn",
        "",
        f"Generated by `{command}` (from the repository root, in a venv with the `validate` and `plot` "
        f"extras; not run in CI) in {(time.perf_counter() - wall0) / 60:.1f} min.",
        "",
        versions_bullet(load),
        f"* Runs: {args.revolutions:g} revolutions from the undeformed, centred start with the nominal "
        f"velocities, the first {args.transient:g} discarded; statistics over the remaining "
        f"{args.revolutions - args.transient:g}. Kelvin-Voigt contact, zeta = "
        f"{first.joint.contact.damping_ratio:g} on each design's m_eff (e.g. "
        f"{cycle_mean_inertia(first):.5f} kg for the first point), no friction, no gravity; links steel "
        "(E = 207 GPa, depth 5 mm), 2 % "
        "stiffness-proportional structural damping at the first coupler mode, the same beta in both codes.",
        "* clearance-env: `simulate_flexible` (both links flexible); its default run is the reference of the "
        "RMS column, output grid 3600 samples per revolution.",
        f"* Exudyn: ANCF cable coupler ({args.elements} elements) and crank ({args.crank_elements} elements, "
        "clamped to the driven shaft), the counterweight a rigid body joined rigidly to the coupler's A node "
        "and its slope (rigid arm), generalized-alpha index 3, rho_inf 0.9, modified Newton 1e-8, fixed step "
        f"{args.step:g} s with adaptiveStep as a safety net; one sample a step. "
        + (
            f"Convergence runs at points {', '.join(str(c) for c in converged)}: step halved, and both "
            "meshes doubled."
            if converged
            else "No convergence runs in this report."
        ),
        "* `min-F angle`: crank angle of the smallest sampled |F| in the steady revolutions (with contact "
        "lost, the first sample in free flight). `steps`: clearance-env's accepted steps; Exudyn's steps "
        "taken "
        "(end time / h).",
        "",
        "## Verdicts (default runs of both codes)",
        "",
        *verdict_lines(results),
        "",
        "## Side by side",
        "",
        agreement_table(results),
    ]
    if scan is not None:
        parts += [
            "",
            f"## Speed scan: {scan.point.design_name}, {1e6 * scan.point.clearance:g} um, "
            f"k = {scan.point.stiffness:.0e} N/m",
            "",
            "Default settings of both codes (as the first row of each code above), the crank speed varied:",
            "",
            scan_table(scan),
        ]
    text = "\n".join(parts) + "\n"
    print()
    print(text)
    if not args.no_write:
        write_report(text, args.out_dir, args.name, "force traces", lambda path: plot(results, scan, path))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
