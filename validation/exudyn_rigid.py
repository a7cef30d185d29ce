r"""Cross-check of the rigid clearance simulator against an independent multibody code (Exudyn).

Run from the repository root: ``python -m validation.exudyn_rigid`` (needs the optional extras ``validate``
and ``plot``, i.e. ``pip install -e ".[validate,plot]"``; ``--help`` lists the options). It writes
``results/exudyn_rigid_comparison.md`` (tables) and ``results/exudyn_rigid_comparison.png`` (figure) and
prints the same tables. ``tests/validation`` runs a short piece of it.

What is modeled in Exudyn, a planar multibody system (the package's model: ``docs/models/rigid.md``)
----------------------------------------------------------------------------------------------------
* Crank: ``ObjectRigidBody2D`` (m2, centroidal inertia), node at its centre of mass; ideal revolute joint
  ``ObjectJointRevolute2D`` to the ground at O; rotation prescribed, ``theta = omega t``, by an
  ``ObjectConnectorCoordinate`` between a ground coordinate and the node's rotation coordinate (offset user
  function ``omega t`` and its derivative ``omega``).
* Coupler: ``ObjectRigidBody2D`` (m3, centroidal inertia ``m3 l3^2/12``), node at mid-length.
* Counterweight: an ``ObjectMassPoint2D`` joined to the coupler at ``(a, b)`` from its centre of mass (coupler
  frame) by an ideal ``ObjectJointRevolute2D``; a point mass has no rotation, so this is a rigid attachment.
  Omitted when ``m = 0``.
* Slider: an ``ObjectMassPoint2D`` at B, ``ObjectJointRevolute2D`` to the coupler, and an
  ``ObjectConnectorCoordinate`` fixing its y displacement (the guide ``y = s``; frictionless).
* Clearance joint A: the Kelvin-Voigt connector of :mod:`validation.common` (``F_n = max(0, k delta + c
  delta_dot)`` for ``delta = |x| - e > 0``, ``-F_n n`` on the coupler), the package's law coefficient for
  coefficient (checked at start-up; ``docs/models/contact.md``).
* No gravity, no friction. Initial state at ``theta = 0``: journal centred on the pin, every body with the
  nominal (zero-clearance) velocities (:func:`validation.common.initial_state`).
* Clearance at B as well (:func:`build_joints_model`, used by :mod:`validation.exudyn_two_joint`): the slider
  joined to the coupler end by a second Kelvin-Voigt connector (coupler end as the pin, slider as the journal)
  instead of the revolute joint.

How it is solved
----------------
Exudyn's implicit generalized-alpha solver (index-3 constraints, Exudyn's default) with a fixed step ``h``
and no event location: the contact law is evaluated at every Newton iterate and its kinks (impact: a jump
of ``c delta_dot``; loss: ``F_n`` reaching 0) are resolved only by ``h``. Settings:

* spectral radius ``rho_inf = 0.9`` (Exudyn's default): some algorithmic dissipation, which falls with
  ``omega_c h`` (contact frequency ``omega_c = sqrt(k / m_eff) ~ 1.5e4 rad/s``); the settings study shows
  its effect;
* modified Newton, relative tolerance 1e-8 (Exudyn's defaults), absolute tolerance 1e-8 N per coordinate
  (Exudyn's default 1e-10 N lies below round-off at ``h <= 1e-6 s``, where the relative criterion also
  stalls; Newton then failed at some kinks of the law and, at ``h = 5e-7 s``, the run stopped; 1e-8 N is
  1e-10 of the contact forces);
* ``adaptiveStep`` on as a safety net (where Newton fails the step is halved and recovered over the next
  steps; the step counts in the tables show whether that happened).

The steps ``8h, 4h, 2h, h`` (``h = 5e-7 s``) are run for every design (convergence by halving) and the
finest is compared; a settings study on the first design varies ``rho_inf`` (1.0: no algorithmic
dissipation; 0.6) at the coarsest and the finest step, and the Newton settings at the finest.

Statistics: :func:`clearance_env.simulation.statistics_from_trace` on the Exudyn trace of ``F_n`` (one sample
per step), over the steady revolutions (the first revolution is discarded), against
:func:`clearance_env.rigid.simulate_rigid`'s own event-located statistics. Force traces are compared on the
package's output grid (``--samples-per-revolution``, linear interpolation of the Exudyn trace), over the
steady revolutions: RMS and max of the difference of ``|F|``.

Wall times: Exudyn = model build + assembly + ``SolveDynamic`` at the finest step (one run); clearance-env =
median of three warm calls of ``simulate_rigid`` with its default options (numba compilation excluded).
Both are single-threaded; the machine load average at start is written with the table.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from clearance_env.contact import ResolvedContact, cycle_mean_inertia
from clearance_env.nominal import bearing_force
from clearance_env.params import REFERENCE_DESIGNS, Scenario
from clearance_env.rigid import IntegratorOptions, simulate_rigid
from clearance_env.simulation import ContactStatistics, SimulationResult, statistics_from_trace

from .common import (
    CONTACT_STATISTICS_HEADER,
    FloatArray,
    add_clearance_connector,
    add_output_arguments,
    add_pinned_point_mass,
    add_rigid_crank,
    add_slider,
    banner,
    base_scenario,
    check_contact_law,
    command_line,
    contact_of,
    eii,
    exu,
    first_loss_cell,
    initial_state,
    last_revolution,
    load_average,
    markdown_table,
    named_designs,
    pyplot,
    require_matplotlib,
    save_figure,
    script_parser,
    simulation_settings,
    solve,
    solver_counts,
    stored_sensor,
    trace_difference,
    versions_bullet,
    write_report,
)

MODULE = "validation.exudyn_rigid"


# ----------------------------------------------------------------------------------------------------------
# settings and results


@dataclass(frozen=True)
class ExudynSettings:
    """Time-integration settings of one Exudyn run."""

    step: float
    """Fixed time step h [s]."""
    spectral_radius: float = 0.9
    """Generalized-alpha rho_inf (1: no algorithmic dissipation; Exudyn's default 0.9)."""
    newton_relative_tolerance: float = 1e-8
    """Exudyn's Newton relative tolerance on the residual (its default 1e-8)."""
    newton_absolute_tolerance: float = 1e-8
    """Exudyn's Newton absolute tolerance, residual norm per coordinate [N] (Exudyn's default 1e-10 lies below
    round-off at h <= 1e-6, where the relative criterion cannot always be met either)."""
    modified_newton: bool = True
    """Exudyn's default: modified Newton (Jacobian updated only when convergence slows)."""

    def label(self) -> str:
        newton = "modified" if self.modified_newton else "full"
        return (
            f"h = {self.step:.3g} s, rho_inf = {self.spectral_radius:g}, "
            f"Newton {newton}, tol {self.newton_relative_tolerance:.0e} rel. / "
            f"{self.newton_absolute_tolerance:.0e} N abs."
        )


@dataclass(frozen=True)
class ExudynRun:
    """The sampled contact force of one Exudyn run and its statistics."""

    settings: ExudynSettings
    t: FloatArray
    """Time [s], one sample per step."""
    force: FloatArray
    """Contact force on the coupler from the crank pin [N], (n, 2)."""
    normal_force: FloatArray
    """F_n = |force| [N]."""
    statistics: ContactStatistics
    wall_time_s: float
    """Build + assemble + solve [s]."""
    steps: int
    """Steps taken (more than ``nominal_steps`` where adaptiveStep halved the step)."""
    nominal_steps: int
    """End time / h."""
    newton_iterations: int
    jacobian_updates: int
    algorithm: dict[str, float]
    """Generalized-alpha parameters Exudyn used (alpha_m, alpha_f, beta, gamma)."""


@dataclass(frozen=True)
class PackageRun:
    """clearance_env.rigid.simulate_rigid: a densely sampled run and the wall time of default runs."""

    result: SimulationResult
    wall_time_s: float
    """Median of three warm default calls [s]."""
    converged_check: float
    """RMS difference of F_n [N] between rtol 1e-7 (default) and rtol 1e-9, steady revolutions."""


# ----------------------------------------------------------------------------------------------------------
# Exudyn model


def build_model(scenario: Scenario, contact: ResolvedContact) -> tuple[Any, Any, int]:
    """Exudyn SystemContainer, MainSystem and the sensor number of the clearance connector's force."""
    sc, mbs, sensors = build_joints_model(scenario, {"A": contact})
    return sc, mbs, sensors["A"]


def build_joints_model(
    scenario: Scenario, contacts: Mapping[str, ResolvedContact]
) -> tuple[Any, Any, dict[str, int]]:
    """The model of :func:`build_model` with clearance at the joints named in ``contacts`` (``"A"``, ``"B"``).

    Joint A (crank pin on the crank, journal on the coupler) and joint B (coupler end, slider) are each the
    Kelvin-Voigt connector of :mod:`validation.common` with its own law where ``contacts`` names it, else an
    ideal revolute joint. Returns the SystemContainer, the MainSystem and, per clearance joint, the sensor
    number of its connector's force ``f`` (the joint's second body gets ``-f``).
    """
    unknown = sorted(set(contacts) - {"A", "B"})
    if unknown or not contacts:
        raise ValueError(
            f"contacts names the joints {sorted(contacts)}: allowed a non-empty subset of 'A', 'B'"
        )
    mech, cw = scenario.mechanism, scenario.counterweight
    l3 = mech.coupler_length
    ini = initial_state(scenario)

    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddObject(eii.ObjectGround())
    n_ground = mbs.AddNode(eii.NodePointGround())
    m_ground_coord = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n_ground, coordinate=0))

    # crank: node at its centre of mass, revolute joint at O, rotation prescribed
    m_pin = add_rigid_crank(mbs, ground, m_ground_coord, scenario)

    # coupler: node at mid-length, frame x from A to B
    n_coupler = mbs.AddNode(
        eii.NodeRigidBody2D(
            referenceCoordinates=[*ini.coupler_com, ini.coupler_angle],
            initialVelocities=[*ini.coupler_com_velocity, ini.coupler_rate],
        )
    )
    coupler = mbs.AddObject(
        eii.ObjectRigidBody2D(nodeNumber=n_coupler, mass=mech.coupler_mass, inertia=mech.coupler_inertia)
    )
    m_journal = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=coupler, localPosition=[-0.5 * l3, 0.0, 0.0]))
    m_coupler_b = mbs.AddMarker(
        eii.MarkerBodyPosition(bodyNumber=coupler, localPosition=[0.5 * l3, 0.0, 0.0])
    )

    # counterweight: point mass pinned to the coupler at (a, b) from its centre of mass
    if cw.mass > 0.0:
        m_cw_on_coupler = mbs.AddMarker(
            eii.MarkerBodyPosition(bodyNumber=coupler, localPosition=[cw.a, cw.b, 0.0])
        )
        add_pinned_point_mass(mbs, m_cw_on_coupler, ini.counterweight, ini.counterweight_velocity, cw.mass)

    # slider: point mass at B, joined to the coupler (pinned, or the clearance connector), y fixed (guide y = s)
    joints = {"B": add_slider(mbs, m_ground_coord, scenario, ini, m_coupler_b, contacts.get("B"))}

    # joint A: with clearance, displacement = journal - pin = x; connector force f = F_n n (coupler gets -f)
    if "A" in contacts:
        joints["A"] = add_clearance_connector(mbs, m_pin, m_journal, contacts["A"])
    else:
        mbs.AddObject(eii.ObjectJointRevolute2D(markerNumbers=[m_pin, m_journal]))
    sensors = {
        name: int(
            mbs.AddSensor(
                eii.SensorObject(
                    objectNumber=joints[name],
                    outputVariableType=exu.OutputVariableType.Force,
                    storeInternal=True,
                )
            )
        )
        for name in sorted(contacts)
    }
    mbs.Assemble()
    return sc, mbs, sensors


def run_exudyn(scenario: Scenario, settings: ExudynSettings, revolutions: float, t_start: float) -> ExudynRun:
    """Build and solve the Exudyn model; F_n trace and its statistics (steady window t >= t_start)."""
    wall = time.perf_counter()
    contact = contact_of(scenario)
    _sc, mbs, sensor = build_model(scenario, contact)
    period = 2.0 * math.pi / scenario.omega
    ss, n_steps = simulation_settings(
        revolutions * period,
        settings.step,
        settings.spectral_radius,
        settings.newton_relative_tolerance,
        settings.newton_absolute_tolerance,
        settings.modified_newton,
    )
    solve(mbs, ss, settings.label())
    wall = time.perf_counter() - wall
    t, data = stored_sensor(mbs, sensor)
    force = -data[:, :2]  # connector force f acts as -f on the coupler
    solver = mbs.sys["dynamicSolver"]
    counts = solver_counts(mbs)
    fn = np.hypot(force[:, 0], force[:, 1])
    return ExudynRun(
        settings=settings,
        t=t,
        force=force,
        normal_force=fn,
        statistics=statistics_from_trace(t, fn, scenario.omega, t_start),
        wall_time_s=wall,
        steps=counts.steps,
        nominal_steps=n_steps,
        newton_iterations=counts.newton_iterations,
        jacobian_updates=counts.jacobian_updates,
        algorithm={
            "alpha_m": float(solver.alphaM),
            "alpha_f": float(solver.alphaF),
            "beta": float(solver.newmarkBeta),
            "gamma": float(solver.newmarkGamma),
        },
    )


# ----------------------------------------------------------------------------------------------------------
# reference: clearance_env


def run_package(scenario: Scenario, revolutions: float, transient: float, samples: int) -> PackageRun:
    """simulate_rigid, densely sampled for the trace comparison; wall time of default calls."""
    kwargs = {"revolutions": revolutions, "transient_revolutions": transient}
    simulate_rigid(scenario, **kwargs)  # compile / warm up
    walls = []
    for _ in range(3):
        w0 = time.perf_counter()
        simulate_rigid(scenario, **kwargs)
        walls.append(time.perf_counter() - w0)
    dense = simulate_rigid(scenario, samples_per_revolution=samples, **kwargs)
    tight = simulate_rigid(
        scenario, samples_per_revolution=samples, options=IntegratorOptions(rtol=1e-9), **kwargs
    )
    steady = dense.t >= transient * 2.0 * math.pi / scenario.omega
    diff = dense.normal_force[steady] - tight.normal_force[steady]
    return PackageRun(dense, float(np.median(walls)), float(np.sqrt(np.mean(diff**2))))


# ----------------------------------------------------------------------------------------------------------
# report


def _stats_cells(stats: ContactStatistics) -> list[str]:
    return [
        f"{stats.loss_events_per_rev:.2f}",
        first_loss_cell(stats.first_loss_crank_angle_deg),
        f"{stats.free_flight_fraction:.5f}",
        f"{stats.min_contact_force:.1f}",
        f"{stats.max_contact_force:.1f}",
    ]


@dataclass
class DesignComparison:
    name: str
    scenario: Scenario
    package: PackageRun
    levels: list[ExudynRun]
    """Exudyn runs, coarsest first; the last is the compared one."""

    @property
    def exudyn(self) -> ExudynRun:
        return self.levels[-1]


def compare_design(
    name: str,
    scenario: Scenario,
    settings: ExudynSettings,
    n_levels: int,
    revolutions: float,
    transient: float,
    samples: int,
    log: Callable[[str], None],
) -> DesignComparison:
    period = 2.0 * math.pi / scenario.omega
    t_start = transient * period
    package = run_package(scenario, revolutions, transient, samples)
    levels = []
    for i in range(n_levels - 1, -1, -1):
        s = replace(settings, step=settings.step * 2**i)
        run = run_exudyn(scenario, s, revolutions, t_start)
        levels.append(run)
        log(f"  {name}: Exudyn {s.label()}: {run.wall_time_s:.1f} s, {_stats_cells(run.statistics)}")
    return DesignComparison(name, scenario, package, levels)


def main_table(comparisons: Sequence[DesignComparison], t_start_of: Callable[[Scenario], float]) -> str:
    header = [
        "design",
        "code",
        *CONTACT_STATISTICS_HEADER,
        "RMS / max dF [N]",
        "wall [s]",
    ]
    rows = []
    for cmp in comparisons:
        ref = cmp.package.result
        ex = cmp.exudyn
        rms, dmax, rel = trace_difference(
            ref.t, ref.normal_force, ex.t, ex.normal_force, t_start_of(cmp.scenario)
        )
        rows.append(
            [
                cmp.name,
                "clearance-env",
                *_stats_cells(ref.statistics),
                "(reference)",
                f"{cmp.package.wall_time_s:.4f}",
            ]
        )
        rows.append(
            [
                "",
                "Exudyn",
                *_stats_cells(ex.statistics),
                f"{rms:.2f} / {dmax:.1f} ({100 * rel:.2f} %)",
                f"{ex.wall_time_s:.1f}",
            ]
        )
    return markdown_table(header, rows)


def convergence_table(
    comparisons: Sequence[DesignComparison], t_start_of: Callable[[Scenario], float]
) -> str:
    header = [
        "design",
        "Exudyn step h [s]",
        *CONTACT_STATISTICS_HEADER,
        "RMS dF vs clearance-env [N]",
        "RMS dF vs finest h [N]",
        "steps (end time / h)",
        "Newton it.",
        "wall [s]",
    ]
    rows = []
    for cmp in comparisons:
        ref = cmp.package.result
        t0 = t_start_of(cmp.scenario)
        fine = cmp.exudyn
        for run in cmp.levels:
            rms_ref = trace_difference(ref.t, ref.normal_force, run.t, run.normal_force, t0)[0]
            rms_fine = trace_difference(fine.t, fine.normal_force, run.t, run.normal_force, t0)[0]
            rows.append(
                [
                    cmp.name,
                    f"{run.settings.step:.3g}",
                    *_stats_cells(run.statistics),
                    f"{rms_ref:.2f}",
                    "-" if run is fine else f"{rms_fine:.2f}",
                    f"{run.steps} ({run.nominal_steps})",
                    str(run.newton_iterations),
                    f"{run.wall_time_s:.1f}",
                ]
            )
    return markdown_table(header, rows)


def settings_table(
    cmp: DesignComparison,
    runs: Sequence[ExudynRun | ExudynSettings],
    t_start_of: Callable[[Scenario], float],
) -> str:
    """Settings variants (an ExudynSettings entry is a run that failed) against the default at the same h."""
    header = [
        "Exudyn settings",
        "alpha_m, alpha_f, beta, gamma",
        "losses / rev",
        "first loss [deg]",
        "free-flight fraction",
        "max F [N]",
        "RMS dF vs clearance-env [N]",
        "RMS dF vs default settings, same h [N]",
        "wall [s]",
    ]
    ref = cmp.package.result
    t0 = t_start_of(cmp.scenario)
    by_step = {run.settings.step: run for run in cmp.levels}
    rows = []
    for run in runs:
        if isinstance(run, ExudynSettings):
            rows.append([run.label(), *["failed (Newton did not converge)"], *[""] * (len(header) - 2)])
            continue
        base = by_step[run.settings.step]
        a = run.algorithm
        s = run.statistics
        d_base = (
            "-"
            if run is base
            else f"{trace_difference(base.t, base.normal_force, run.t, run.normal_force, t0)[0]:.3f}"
        )
        rows.append(
            [
                run.settings.label() + (" (default)" if run is base else ""),
                f"{a['alpha_m']:.4f}, {a['alpha_f']:.4f}, {a['beta']:.4f}, {a['gamma']:.4f}",
                f"{s.loss_events_per_rev:.2f}",
                first_loss_cell(s.first_loss_crank_angle_deg),
                f"{s.free_flight_fraction:.5f}",
                f"{s.max_contact_force:.1f}",
                f"{trace_difference(ref.t, ref.normal_force, run.t, run.normal_force, t0)[0]:.3f}",
                d_base,
                f"{run.wall_time_s:.1f}",
            ]
        )
    return markdown_table(header, rows)


def loss_angle_table(comparisons: Sequence[DesignComparison]) -> str:
    rows = []
    for cmp in comparisons:
        a_ref = cmp.package.result.statistics.loss_crank_angles_deg
        a_ex = cmp.exudyn.statistics.loss_crank_angles_deg
        if not a_ref and not a_ex:
            continue
        rows.append([cmp.name, "clearance-env", ", ".join(f"{a:.2f}" for a in a_ref)])
        rows.append(["", "Exudyn", ", ".join(f"{a:.2f}" for a in a_ex)])
    return markdown_table(["design", "code", "crank angle of every loss, steady revolutions [deg]"], rows)


def plot(cmp: DesignComparison, path: Path) -> None:
    """|F| vs crank angle over the last revolution (both codes, nominal force), zoom, and the difference."""
    plt = pyplot()
    sc = cmp.scenario
    period = 2.0 * math.pi / sc.omega
    ref, ex = cmp.package.result, cmp.exudyn
    m_ref, ang_ref = last_revolution(ref.t, ref.t[-1], sc.omega)
    m_ex, ang_ex = last_revolution(ex.t, ref.t[-1], sc.omega)
    diff = np.interp(ref.t[m_ref], ex.t, ex.normal_force) - ref.normal_force[m_ref]
    th = np.linspace(0.0, 2.0 * np.pi, 7201)
    nominal = np.linalg.norm(bearing_force(sc, th), axis=1)
    fig, axes = plt.subplots(
        2,
        2,
        figsize=(13, 7),
        sharex="col",
        gridspec_kw={"width_ratios": [1.5, 1], "height_ratios": [2.2, 1]},
    )
    zoom = (295.0, 335.0)
    for col, (lo, hi) in enumerate([(0.0, 360.0), zoom]):
        ax = axes[0, col]
        ax.plot(np.degrees(th), nominal, "k--", lw=1.0, label="nominal bearing force (zero clearance)")
        ax.plot(
            ang_ref, ref.normal_force[m_ref], "C0-", lw=2.2, alpha=0.7, label="clearance-env (simulate_rigid)"
        )
        ax.plot(
            ang_ex,
            ex.normal_force[m_ex],
            "C3-",
            lw=0.7,
            label=f"Exudyn {exu.__version__} (generalized-alpha, h = {ex.settings.step:.0e} s)",
        )
        ax.set_ylabel("contact force magnitude at A [N]")
        ax.grid(alpha=0.3)
        axd = axes[1, col]
        axd.plot(ang_ref, diff, "C2-", lw=0.7)
        axd.set_xlim(lo, hi)
        axd.set_xlabel("crank angle [deg]")
        axd.set_ylabel("Exudyn - clearance-env [N]")
        axd.grid(alpha=0.3)
    axes[1, 0].set_xticks(range(0, 361, 60))
    for ax in axes[:, 0]:
        ax.axvspan(*zoom, color="0.92", zorder=0)
    axes[0, 0].legend(loc="upper left", fontsize=8)
    axes[0, 1].set_title("zoom: after the critical flypast", fontsize=10)
    fig.suptitle(
        f"{cmp.name} mechanism, {sc.omega:g} rad/s, k = {sc.joint.contact.stiffness:.0e} N/m, "
        f"e = {sc.clearance:.1e} m: last of {ref.t[-1] / period:.0f} revolutions",
        fontsize=11,
    )
    save_figure(fig, path, dpi=120)


def header_lines(
    args: argparse.Namespace, command: str, comparisons: Sequence[DesignComparison], load: float
) -> list[str]:
    """Title, command, versions and the settings of both codes."""
    sc0 = comparisons[0].scenario
    contact0 = contact_of(sc0)
    ex0 = comparisons[0].exudyn
    alg = ", ".join(f"{k} = {v:.4f}" for k, v in ex0.algorithm.items())
    return [
        "# Rigid clearance simulator against Exudyn",
        "",
        f"Generated by `{command}` (from the repository root, in a venv with the `validate` and `plot`",
        "extras); not run in CI.",
        "",
        versions_bullet(load),
        f"* Scenario: preset `{args.preset}`, omega = {sc0.omega:g} rad/s, e = {sc0.clearance:g} m, "
        f"Kelvin-Voigt k = {contact0.stiffness:.3g} N/m, zeta = {sc0.joint.contact.damping_ratio:g}, "
        "c = 2 zeta sqrt(k m_eff) with m_eff the cycle mean of M0 (per design); "
        f"{args.revolutions:g} revolutions from the centred start with the nominal velocities, the first "
        f"{args.transient:g} discarded.",
        "* clearance-env: `simulate_rigid` with its defaults (compiled DOPRI5, rtol 1e-7, contact "
        "transitions located as events); its own event-located statistics; wall = median of 3 warm calls "
        "(numba compilation excluded). Traces compared on its "
        f"{args.samples_per_revolution}-per-revolution output.",
        "* Exudyn: planar rigid bodies and mass points, ideal revolute joints at O, B and the counterweight, "
        "slider guide and crank rotation (omega t) as coordinate constraints, joint A a "
        "CartesianSpringDamper whose force is a Python user function (the same Kelvin-Voigt law). "
        f"Generalized-alpha, index 3, {ex0.settings.label()} ({alg}); fixed step (adaptiveStep, which "
        "would halve it where Newton fails, is on as a safety net; the step counts show whether it acted). "
        "Statistics: "
        "`statistics_from_trace` on the F_n samples (one per step). Wall = build + assemble + solve, "
        "one run.",
        "* `RMS / max dF`: difference of |F| over the steady revolutions, Exudyn interpolated onto the "
        "clearance-env grid; the percentage is RMS dF over the RMS of |F|.",
    ]


def verdict(comparisons: Sequence[DesignComparison]) -> str:
    """One generated sentence per design: do the loss pattern and the loss count agree?"""
    lines = []
    for cmp in comparisons:
        a, b = cmp.package.result.statistics, cmp.exudyn.statistics
        same_pattern = a.contact_lost == b.contact_lost
        same_count = abs(a.loss_events_per_rev - b.loss_events_per_rev) < 1e-6
        text = f"* {cmp.name}: contact {'lost' if a.contact_lost else 'kept'} in clearance-env, "
        text += f"{'lost' if b.contact_lost else 'kept'} in Exudyn"
        if a.contact_lost and b.contact_lost:
            fa, fb = a.first_loss_crank_angle_deg or 0.0, b.first_loss_crank_angle_deg or 0.0
            ff = (b.free_flight_fraction - a.free_flight_fraction) / a.free_flight_fraction
            text += (
                f"; losses per revolution {'equal' if same_count else 'DIFFERENT'}; first loss "
                f"{fb - fa:+.3f} deg apart (Exudyn - clearance-env); free-flight fraction {100 * ff:+.2f} %"
            )
        lines.append(text + ("." if same_pattern else " (DISAGREEMENT)."))
    return "\n".join(lines)


# ----------------------------------------------------------------------------------------------------------
# command line


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    p = script_parser(
        MODULE,
        "Compare clearance_env.rigid.simulate_rigid with an independent Exudyn model.",
        "counterweight mass [kg] and position (a, b) [m]; repeatable; "
        "default: the four REFERENCE_DESIGNS (original, margin-0.0, margin-1.0, margin-1.4)",
    )
    p.add_argument("--step", type=float, default=5e-7, help="finest Exudyn time step [s] (default 5e-7)")
    p.add_argument("--levels", type=int, default=4, help="step levels 2^(L-1) h, ..., 2h, h (default 4)")
    p.add_argument(
        "--spectral-radius", type=float, default=0.9, help="generalized-alpha rho_inf (default 0.9)"
    )
    p.add_argument("--newton-tol", type=float, default=1e-8, help="Exudyn Newton relative tolerance")
    p.add_argument(
        "--newton-abs-tol",
        type=float,
        default=1e-8,
        help="Exudyn Newton absolute tolerance [N per coordinate]",
    )
    p.add_argument(
        "--no-settings-study", action="store_true", help="skip the rho_inf / Newton study on the first design"
    )
    p.add_argument(
        "--samples-per-revolution",
        type=int,
        default=36000,
        help="clearance-env output grid used to compare traces (default 36000 = 0.01 deg)",
    )
    add_output_arguments(p, "exudyn_rigid_comparison")
    args = p.parse_args(argv)
    if args.levels < 1:
        p.error("--levels must be >= 1")
    if not 0.0 <= args.spectral_radius <= 1.0:
        p.error("--spectral-radius must lie in [0, 1]")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    require_matplotlib(args.no_write)
    base = base_scenario(args)
    designs = named_designs(args.design) if args.design else dict(REFERENCE_DESIGNS)
    load = load_average()

    def t_start_of(sc: Scenario) -> float:
        return args.transient * 2.0 * math.pi / sc.omega

    settings = ExudynSettings(args.step, args.spectral_radius, args.newton_tol, args.newton_abs_tol, True)
    print(banner(load))
    comparisons = []
    for name, cw in designs.items():
        sc = base.with_design(cw.mass, cw.a, cw.b)
        check_contact_law(contact_of(sc))
        print(f"{name}: m_eff = {cycle_mean_inertia(sc):.5f} kg, c = {contact_of(sc).damping:.2f} N s/m")
        comparisons.append(
            compare_design(
                name,
                sc,
                settings,
                args.levels,
                args.revolutions,
                args.transient,
                args.samples_per_revolution,
                print,
            )
        )

    study: list[ExudynRun | ExudynSettings] = []
    if not args.no_settings_study:
        first = comparisons[0]
        coarse = replace(settings, step=settings.step * 2 ** (args.levels - 1))
        variants: list[ExudynSettings | None] = [
            replace(coarse, spectral_radius=1.0),
            replace(coarse, spectral_radius=0.6),
            None,  # the default settings at the finest step (already run)
            replace(settings, spectral_radius=1.0),
            replace(settings, spectral_radius=0.6),
            replace(settings, newton_relative_tolerance=1e-9, newton_absolute_tolerance=1e-9),
            replace(settings, modified_newton=False),
        ]
        study += [first.levels[0]]
        for v in variants:
            if v is None:
                study.append(first.exudyn)
                continue
            try:
                run = run_exudyn(first.scenario, v, args.revolutions, t_start_of(first.scenario))
            except (RuntimeError, exu.SolverError) as exc:
                print(f"  {first.name}: Exudyn {v.label()}: FAILED ({exc})")
                study.append(v)
                continue
            print(
                f"  {first.name}: Exudyn {v.label()}: {run.wall_time_s:.1f} s, {_stats_cells(run.statistics)}"
            )
            study.append(run)

    command = command_line(MODULE, argv)
    parts = header_lines(args, command, comparisons, load)
    parts += ["", "## Side by side", "", main_table(comparisons, t_start_of), "", verdict(comparisons)]
    parts += ["", "## Crank angles of the contact losses", "", loss_angle_table(comparisons)]
    own = ", ".join(f"{c.name} {c.package.converged_check:.3f} N" for c in comparisons)
    parts += [
        "",
        "## Exudyn step convergence (halving)",
        "",
        f"clearance-env's own convergence, RMS dF between rtol 1e-7 (default) and 1e-9: {own}.",
        "",
        convergence_table(comparisons, t_start_of),
    ]
    if study:
        parts += [
            "",
            f"## Exudyn integrator settings ({comparisons[0].name})",
            "",
            "rho_inf = 1 is the trapezoidal rule (no algorithmic dissipation); Exudyn's default is 0.9.",
            "",
            settings_table(comparisons[0], study, t_start_of),
        ]
    text = "\n".join(parts) + "\n"
    print()
    print(text)
    if not args.no_write:
        write_report(text, args.out_dir, args.name, "contact force", lambda path: plot(comparisons[0], path))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
