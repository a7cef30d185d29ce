r"""Cross-check of the rigid simulator with clearance at two joints at once against Exudyn.

Run from the repository root: ``python -m validation.exudyn_two_joint`` (needs the optional extras ``validate``
and ``plot``; ``--help`` lists the options). It writes ``results/exudyn_two_joint_comparison.md`` (tables) and
``results/exudyn_two_joint_comparison.png`` (the force traces at both joints, both codes) and prints the same
tables. ``tests/validation/test_exudyn_two_joint.py`` runs a short piece of it.

What is compared
----------------
clearance-env: :func:`clearance_env.rigid_multi.simulate_rigid_multi`, the rigid mechanism with radial clearance
``e`` at joints A and B at once (the equations of motion in its module docstring: stacked journal offsets
``x_A, x_B``, each joint its own Kelvin-Voigt law ``F_n = max(0, k delta + c delta_dot)`` for ``delta = |x| - e >
0``). Exudyn: the peer models of :mod:`validation.exudyn_rigid` (slider-crank) and
:mod:`validation.exudyn_four_bar` (four-bar), built by their ``build_joints_model`` with the Kelvin-Voigt
connector of :mod:`validation.common` at both A and B instead of the ideal revolute joints: Exudyn's own rigid
bodies, ideal joints, prescribed crank rotation and implicit generalized-alpha integration; the contact force
is a Python user function of the connector's relative position and velocity (coded in ``validation.common``,
checked against the package's law at start-up). Nothing of the package's kernels enters the Exudyn run; the
package supplies only the parameters (below) and the comparison.

* Joint A: crank pin (first body crank, second coupler); joint B: the wrist pin of the slider-crank (coupler,
  slider) or the coupler-rocker pin of the four-bar (coupler, rocker). ``x`` = the second body's point minus the
  first's; the force of a joint is the one on its second body.
* Contact law and damping as :func:`~clearance_env.rigid_multi.simulate_rigid_multi` resolves them by default:
  ``c_i = 2 zeta sqrt(k M0_i)`` with ``M0_i`` the cycle mean of the Mohr-circle centre ``(M11 + M22) / 2`` of
  Haines' generalized inertia at joint ``i`` alone (the other joint ideal;
  :func:`clearance_env.mechanism.analysis.joint_inertia`, 360 crank angles). These ``c_i`` are given to both codes
  explicitly (``ContactModel(damping=c_i)``); the report checks that the package gives the same statistics with
  the default ``zeta`` (its own resolution) and lists ``M0`` with the independent closed forms where they
  exist (slider-crank A: :func:`clearance_env.contact.cycle_mean_inertia`; four-bar A:
  :func:`validation.exudyn_four_bar.cycle_mean_m0`).
* The run: ``omega`` = 100 rad/s, 50 um at both joints, ``k = 1e8`` N/m, ``zeta = 0.1``, no friction, no
  gravity; from the centred start (both journals on their pins' centres, every body with its nominal velocities
  at ``theta = 0``), 4 revolutions, the first discarded.
* Cases: the seed's slider-crank (``preset("paper")``) with the original mechanism and with the margin-1.4
  counterweight of ``params.REFERENCE_DESIGNS``; the four-bar of ``examples/four_bar.toml`` (read by
  :func:`clearance_env.robust.config.load_study`) without a counterweight and with the coupler counterweight of
  the single-joint four-bar check, 0.15 kg at (a, b) = (-0.1, -0.03) m (the file gives only its bounds).

Statistics. clearance-env: its own event-located statistics per joint (``MultiJointResult.joints``). Exudyn:
:func:`clearance_env.simulation.statistics_from_trace` on each joint's sampled ``F_n`` (one sample per step).
Traces: ``simulate_rigid_multi`` returns statistics, not traces, so the package's force traces are sampled by
:func:`package_traces`: the package's integrator (:func:`clearance_env.rigid_multi.integrate_multi`, the same
equations and event location) run from sample to sample of a uniform grid (``--samples-per-revolution``),
restarted at each sample from the state it reached, with tolerances tighter than the default (offsets 1e-12 m,
rates 1e-8 relative). Where the motion is not chaotic this trace is the same solution as the statistics'
(the report shows the trace's own loss counts and extremes beside them); the RMS of each trace and the RMS of
the two codes' difference are taken on that grid over the steady revolutions (Exudyn interpolated linearly).

Chaos check. Exudyn is run at the steps ``2h, h`` (``h = 5e-7`` s by default) and the package at rtol 1e-7 and
1e-9. A case whose loss counts change with either is step-sensitive (chaotic rattling): its traces are not
comparable beyond the first impacts, and it is run for ``--long-revolutions`` in both codes (Exudyn at ``2h`` and
``h``) to compare statistics (loss rate with its standard error, free-flight fraction, force percentiles).
"""

from __future__ import annotations

import argparse
import math
import shutil
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from clearance_env import preset
from clearance_env.contact import (
    ResolvedContact,
    contact_force,
    contact_switch,
    cycle_mean_inertia,
    resolve_contact,
)
from clearance_env.mechanism.analysis import joint_inertia, joint_load_and_rate
from clearance_env.mechanism.compiled import KIND_GENERAL, compile_mechanism
from clearance_env.mechanism.general import new_workspace
from clearance_env.params import (
    REFERENCE_DESIGNS,
    ClearanceJoint,
    ContactModel,
    Counterweight,
    FourBar,
    Scenario,
)
from clearance_env.rigid import IntegratorOptions
from clearance_env.rigid_multi import MultiJointResult, integrate_multi, simulate_rigid_multi, state_size
from clearance_env.simulation import ContactStatistics, statistics_from_trace

from . import exudyn_four_bar, exudyn_rigid
from .common import (
    ROOT,
    FloatArray,
    add_output_arguments,
    banner,
    check_contact_law,
    command_line,
    first_loss_cell,
    last_revolution,
    load_average,
    markdown_table,
    pyplot,
    require_matplotlib,
    save_figure,
    simulation_settings,
    solve,
    solver_counts,
    stored_sensor,
    trace_difference,
    versions_bullet,
    write_report,
)
from .exudyn_rigid import ExudynSettings

MODULE = "validation.exudyn_two_joint"
JOINTS = ("A", "B")
"""The clearance joints of every case."""
CLEARANCE = 5e-5
"""Radial clearance at each joint [m]."""
STIFFNESS = 1e8
"""Kelvin-Voigt k [N/m]."""
DAMPING_RATIO = 0.1
"""zeta [-]: c_i = 2 zeta sqrt(k M0_i) (module docstring)."""
OMEGA = 100.0
"""Crank speed [rad/s]."""
FOUR_BAR_FILE = ROOT / "examples" / "four_bar.toml"
FOUR_BAR_COUNTERWEIGHT = Counterweight(0.15, -0.1, -0.03)
"""The coupler counterweight of the four-bar cases with one (that of :mod:`validation.exudyn_four_bar`)."""
M0_ANGLES = 360
"""Crank angles of the cycle mean of M0 (those of the package's default damping)."""
TRACE_OFFSET_TOL = 1e-12
"""Absolute tolerance on each journal offset of :func:`package_traces` [m]."""
TRACE_RATE_RTOL = 1e-8
"""Relative tolerance on each offset rate of :func:`package_traces` (absolute: offset tol x contact frequency)."""
WORKSPACE_REFRESH = math.radians(1.0)
"""Crank angle after which :func:`package_traces` re-seeds the assembly warm start [rad]."""


# ----------------------------------------------------------------------------------------------------------
# cases and their contact parameters


def joint_m0(scenario: Scenario, joint: str, n_angles: int = M0_ANGLES) -> float:
    """Cycle mean of ``(M11 + M22) / 2`` of Haines' inertia at ``joint`` (the others ideal) [kg]."""
    th = np.linspace(0.0, 2.0 * np.pi, n_angles, endpoint=False)
    m = joint_inertia(scenario.mechanism, scenario.counterweights, joint, th)
    return float(np.mean(0.5 * (m[:, 0, 0] + m[:, 1, 1])))


def default_joint(name: str, clearance: float = CLEARANCE) -> ClearanceJoint:
    """A joint with the Kelvin-Voigt law and the damping ratio of the reference scenario (default damping)."""
    model = ContactModel(law="kv", stiffness=STIFFNESS, damping_ratio=DAMPING_RATIO)
    return ClearanceJoint(clearance=clearance, contact=model, name=name)


@dataclass(frozen=True)
class TwoJointCase:
    """One comparison: the mechanism (with its counterweight and speed) and its clearance joints."""

    name: str
    scenario: Scenario
    """Mechanism, counterweight, ``omega`` (its ``joint`` is not used)."""
    joints: tuple[ClearanceJoint, ...]
    """The clearance joints, each with its explicit damping ``c_i`` (module docstring)."""
    m0: dict[str, float]
    """Each joint's cycle-mean M0 [kg]."""

    @property
    def omega(self) -> float:
        return float(self.scenario.omega)

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.omega

    @property
    def is_four_bar(self) -> bool:
        return isinstance(self.scenario.mechanism, FourBar)

    @property
    def default_joints(self) -> tuple[ClearanceJoint, ...]:
        """The same joints with the default damping (``zeta``, resolved by the package itself)."""
        return tuple(default_joint(j.name, j.clearance) for j in self.joints)

    def contacts(self) -> dict[str, ResolvedContact]:
        """Each joint's resolved law (explicit ``c``) for the Exudyn connector."""
        return {j.name: resolve_contact(j.contact, j.clearance, self.m0[j.name]) for j in self.joints}


def make_case(
    name: str, scenario: Scenario, joints: Sequence[str] = JOINTS, clearance: float = CLEARANCE
) -> TwoJointCase:
    """The case with clearance at ``joints``, each with ``c_i = 2 zeta sqrt(k M0_i)`` made explicit."""
    out, m0 = [], {}
    for j in joints:
        m0[j] = joint_m0(scenario, j)
        default = default_joint(j, clearance)
        c = resolve_contact(default.contact, clearance, m0[j]).damping
        out.append(replace(default, contact=ContactModel(law="kv", stiffness=STIFFNESS, damping=c)))
    return TwoJointCase(name, scenario, tuple(out), m0)


def four_bar_scenario(counterweight: Counterweight, omega: float = OMEGA) -> Scenario:
    """The four-bar of ``examples/four_bar.toml`` at ``omega`` with ``counterweight`` on the coupler."""
    from clearance_env.robust.config import load_study

    base = load_study(FOUR_BAR_FILE).scenario
    return replace(base, counterweight=counterweight).with_omega(omega)


def slider_crank_scenario(design: str, omega: float = OMEGA) -> Scenario:
    """The seed's slider-crank (``preset("paper")``) with the counterweight ``REFERENCE_DESIGNS[design]``."""
    return replace(preset("paper"), counterweight=REFERENCE_DESIGNS[design]).with_omega(omega)


CASE_NAMES = ("slider-crank original", "slider-crank margin-1.4", "four-bar", "four-bar counterweight")


def default_cases(omega: float = OMEGA, clearance: float = CLEARANCE) -> list[TwoJointCase]:
    """The four cases of the module docstring, in :data:`CASE_NAMES` order."""
    scenarios = (
        slider_crank_scenario("original", omega),
        slider_crank_scenario("margin-1.4", omega),
        four_bar_scenario(Counterweight(), omega),
        four_bar_scenario(FOUR_BAR_COUNTERWEIGHT, omega),
    )
    return [make_case(n, s, clearance=clearance) for n, s in zip(CASE_NAMES, scenarios, strict=True)]


# ----------------------------------------------------------------------------------------------------------
# Exudyn


@dataclass(frozen=True)
class JointTrace:
    """One joint's sampled contact force and its statistics."""

    t: FloatArray
    force: FloatArray
    """Force on the joint's second body (n, 2) [N]."""
    normal_force: FloatArray
    """|force| [N]."""
    statistics: ContactStatistics


@dataclass(frozen=True)
class ExudynTwoJointRun:
    settings: ExudynSettings
    joints: dict[str, JointTrace]
    wall_time_s: float
    """Build + assemble + solve [s]."""
    steps: int
    nominal_steps: int
    newton_iterations: int


def build_exudyn(case: TwoJointCase) -> tuple[Any, Any, dict[str, int]]:
    """The case's Exudyn model (the builders of the single-joint checks) and each clearance joint's sensor."""
    contacts = case.contacts()
    if not case.is_four_bar:
        return exudyn_rigid.build_joints_model(case.scenario, contacts)
    data = exudyn_four_bar.FourBarData.from_mechanism(case.scenario.mechanism)
    sc, mbs, sensors = exudyn_four_bar.build_joints_model(
        data, case.scenario.counterweight, case.omega, contacts
    )
    by_name = {"A": sensors.a, "B": sensors.b, "O4": sensors.o4}
    return sc, mbs, {name: int(by_name[name]) for name in contacts}  # type: ignore[arg-type]


def run_exudyn(
    case: TwoJointCase, settings: ExudynSettings, revolutions: float, t_start: float
) -> ExudynTwoJointRun:
    """Build and solve the case's Exudyn model over ``revolutions``; each joint's trace and statistics."""
    wall = time.perf_counter()
    _sc, mbs, sensors = build_exudyn(case)
    ss, n_steps = simulation_settings(
        revolutions * case.period,
        settings.step,
        settings.spectral_radius,
        settings.newton_relative_tolerance,
        settings.newton_absolute_tolerance,
        settings.modified_newton,
    )
    solve(mbs, ss, f"{case.name}, {settings.label()}")
    wall = time.perf_counter() - wall
    joints = {}
    for name, sensor in sensors.items():
        t, data = stored_sensor(mbs, sensor)
        force = -data[:, :2]  # the connector's force f acts as -f on the joint's second body
        fn = np.hypot(force[:, 0], force[:, 1])
        joints[name] = JointTrace(t, force, fn, statistics_from_trace(t, fn, case.omega, t_start))
    counts = solver_counts(mbs)
    return ExudynTwoJointRun(settings, joints, wall, counts.steps, n_steps, counts.newton_iterations)


# ----------------------------------------------------------------------------------------------------------
# clearance-env


def _compiled(case: TwoJointCase) -> Any:
    names = tuple(j.name for j in case.joints)
    cm = compile_mechanism(case.scenario.mechanism, case.scenario.counterweights, names)
    return cm._replace(kind=KIND_GENERAL, closed=np.zeros(0))


def package_traces(
    case: TwoJointCase, t_from: float, t_to: float, samples_per_revolution: int
) -> tuple[FloatArray, dict[str, FloatArray]]:
    """Each joint's ``F_n`` of the package's equations of motion on a uniform grid over ``[t_from, t_to]``.

    :func:`clearance_env.rigid_multi.integrate_multi` from the centred start at 0 to ``t_from``, then from
    sample to sample, each leg restarted from the state the last one reached (the contact modes re-read from
    the state: the Kelvin-Voigt switch depends on the state only), offsets to :data:`TRACE_OFFSET_TOL`, rates
    to :data:`TRACE_RATE_RTOL`. Raises ``RuntimeError`` with the integrator's status where a leg fails.
    """
    cm = _compiled(case)
    k = len(case.joints)
    m = 2 * k
    omega = case.omega
    cps, rtol, atol, w_max = [], np.zeros(2 * m), np.zeros(2 * m), omega
    for i, (name, contact) in enumerate(case.contacts().items()):
        cps.append(contact.params)
        w_c = math.sqrt(contact.stiffness / case.m0[name])
        w_max = max(w_max, w_c)
        atol[2 * i : 2 * i + 2] = TRACE_OFFSET_TOL
        atol[m + 2 * i : m + 2 * i + 2] = TRACE_OFFSET_TOL * w_c
        rtol[m + 2 * i : m + 2 * i + 2] = TRACE_RATE_RTOL
    params = tuple(cps)
    h0, max_step = 0.01 / w_max, case.period / 1000.0
    log_t, log_kind = np.zeros((k, 4096)), np.zeros((k, 4096), dtype=np.int64)

    def leg(t0: float, t1: float, y: FloatArray, ws: FloatArray) -> FloatArray:
        status, t, y_end, *_ = integrate_multi(
            cm, params, omega, t0, t1, 0.0, h0, max_step, 10**8, rtol, atol, y, ws, log_t, log_kind
        )
        if status != 0 or abs(t - t1) > 1e-12 * max(1.0, t1):
            raise RuntimeError(
                f"{case.name}: the package's integrator stopped at t = {t} s (status {status})"
            )
        return np.asarray(y_end)

    def normal_forces(y: FloatArray) -> list[float]:
        out = []
        for i, cp in enumerate(params):
            x0, x1, v0, v1 = y[2 * i], y[2 * i + 1], y[m + 2 * i], y[m + 2 * i + 1]
            d = math.hypot(x0, x1)
            active = d > 0.0 and contact_switch(d - cp.clearance, (x0 * v0 + x1 * v1) / d, cp, 0.0) > 0.0
            out.append(contact_force(x0, x1, v0, v1, cp, 0.0, active, 0.0)[2])
        return out

    y = np.zeros(state_size(k))
    if t_from > 0.0:
        y = leg(0.0, t_from, y, new_workspace(cm, omega, 0.0))
    n = round((t_to - t_from) / case.period * samples_per_revolution)
    t_grid = t_from + (t_to - t_from) * np.arange(n + 1) / n
    forces = np.zeros((n + 1, k))
    forces[0] = normal_forces(y)
    t_ws, ws = -np.inf, None
    for s in range(n):
        if omega * (t_grid[s] - t_ws) > WORKSPACE_REFRESH:
            t_ws, ws = t_grid[s], new_workspace(cm, omega, t_grid[s])
        y = leg(t_grid[s], t_grid[s + 1], y, ws)  # type: ignore[arg-type]
        forces[s + 1] = normal_forces(y)
    return t_grid, {j.name: forces[:, i] for i, j in enumerate(case.joints)}


@dataclass(frozen=True)
class PackageTwoJointRun:
    result: MultiJointResult
    """``simulate_rigid_multi`` with its default options (the compared statistics)."""
    t: FloatArray
    normal_force: dict[str, FloatArray]
    """:func:`package_traces` over the steady revolutions."""
    trace_statistics: dict[str, ContactStatistics]
    """Statistics of those traces (a consistency check of the traces against ``result``)."""
    tight: MultiJointResult | None = None
    """The same at rtol 1e-9 (the package's own convergence); None where not run."""
    default_damping: MultiJointResult | None = None
    """The same with the default damping (``zeta``), which must equal ``result``; None where not run."""
    wall_time_s: float = math.nan
    """Median of three warm default calls [s] (NaN where not timed)."""


def run_package(
    case: TwoJointCase, revolutions: float, transient: float, samples: int, checks: bool = True
) -> PackageTwoJointRun:
    """``simulate_rigid_multi`` on the case and its sampled traces; with ``checks`` also at rtol 1e-9, with
    the default damping, and timed (median of three warm calls)."""
    kwargs = {"revolutions": revolutions, "transient_revolutions": transient}

    def run(joints: tuple[ClearanceJoint, ...], **options: Any) -> MultiJointResult:
        res = simulate_rigid_multi(case.scenario, joints, **kwargs, **options)  # type: ignore[arg-type]
        if res.status != 0:
            raise RuntimeError(f"{case.name}: simulate_rigid_multi failed: {res.message}")
        return res

    result = run(case.joints)
    t_start = transient * case.period
    t, fn = package_traces(case, t_start, revolutions * case.period, samples)
    stats = {name: statistics_from_trace(t, f, case.omega, t_start) for name, f in fn.items()}
    if not checks:
        return PackageTwoJointRun(result, t, fn, stats)
    walls = []
    for _ in range(3):
        w0 = time.perf_counter()
        run(case.joints)
        walls.append(time.perf_counter() - w0)
    tight = run(case.joints, options=IntegratorOptions(rtol=1e-9))
    default = run(case.default_joints)
    return PackageTwoJointRun(result, t, fn, stats, tight, default, float(np.median(walls)))


# ----------------------------------------------------------------------------------------------------------
# comparison


def rms(f: FloatArray) -> float:
    return float(np.sqrt(np.mean(np.asarray(f) ** 2)))


def loss_count(stats: ContactStatistics) -> int:
    """Contact losses over the steady revolutions."""
    return round(stats.loss_events_per_rev * stats.revolutions)


@dataclass
class CaseComparison:
    case: TwoJointCase
    package: PackageTwoJointRun
    levels: list[ExudynTwoJointRun] = field(default_factory=list)
    """Exudyn runs, coarsest first; the last is the compared one."""
    long_runs: list[LongRun] = field(default_factory=list)

    @property
    def exudyn(self) -> ExudynTwoJointRun:
        return self.levels[-1]

    def step_sensitive(self) -> dict[str, bool]:
        """Per joint: do the Exudyn steps, or the package's two tolerances, disagree on the loss count?"""
        out = {}
        for j in self.case.joints:
            counts = {loss_count(run.joints[j.name].statistics) for run in self.levels}
            runs = (self.package.result, self.package.tight or self.package.result)
            pk = {loss_count(r.joints[j.name]) for r in runs}
            out[j.name] = len(counts) > 1 or len(pk) > 1
        return out

    @property
    def chaotic(self) -> bool:
        return any(self.step_sensitive().values())


@dataclass(frozen=True)
class JointAgreement:
    """The compared numbers of one joint (package = clearance-env)."""

    losses_package: float
    losses_exudyn: float
    first_loss_package: float | None
    first_loss_exudyn: float | None
    min_package: float
    min_exudyn: float
    max_package: float
    max_exudyn: float
    rms_package: float
    """RMS of the package's F_n trace over the steady revolutions [N]."""
    rms_exudyn: float
    rms_difference: float
    """RMS of (Exudyn - package) F_n on the package's grid [N]."""

    @property
    def relative_rms_difference(self) -> float:
        return self.rms_difference / self.rms_package

    @property
    def relative_max(self) -> float:
        return (self.max_exudyn - self.max_package) / self.max_package


def joint_agreement(cmp: CaseComparison, joint: str, run: ExudynTwoJointRun | None = None) -> JointAgreement:
    run = run or cmp.exudyn
    pk, ex = cmp.package, run.joints[joint]
    a, b = pk.result.joints[joint], ex.statistics
    d_rms, _, _ = trace_difference(pk.t, pk.normal_force[joint], ex.t, ex.normal_force, float(pk.t[0]))
    ex_on_grid = np.interp(pk.t, ex.t, ex.normal_force)
    return JointAgreement(
        a.loss_events_per_rev,
        b.loss_events_per_rev,
        a.first_loss_crank_angle_deg,
        b.first_loss_crank_angle_deg,
        a.min_contact_force,
        b.min_contact_force,
        a.max_contact_force,
        b.max_contact_force,
        rms(pk.normal_force[joint]),
        rms(ex_on_grid),
        d_rms,
    )


# ----------------------------------------------------------------------------------------------------------
# long runs of the step-sensitive cases


@dataclass(frozen=True)
class LongRun:
    """A step-sensitive case run long: statistics, not trajectories."""

    revolutions: float
    code: str
    statistics: dict[str, ContactStatistics]
    percentiles: dict[str, tuple[float, float]]
    """Per joint: median and 99th percentile of the uniform-in-time F_n samples [N]."""
    wall_time_s: float


def run_long(
    case: TwoJointCase, revolutions: float, transient: float, steps: Sequence[float], samples: int
) -> list[LongRun]:
    """The package (rtol 1e-7 and 1e-9; percentiles from :func:`package_traces`) and Exudyn at each step."""
    t0 = transient * case.period
    out = []
    _, fn_pk = package_traces(case, t0, revolutions * case.period, samples)
    pct_pk = {n: (float(np.median(f)), float(np.percentile(f, 99.0))) for n, f in fn_pk.items()}
    for label, rtol in (("clearance-env", 1e-7), ("clearance-env rtol 1e-9", 1e-9)):
        w0 = time.perf_counter()
        res = simulate_rigid_multi(
            case.scenario,
            case.joints,
            revolutions=revolutions,
            transient_revolutions=transient,
            options=IntegratorOptions(rtol=rtol),
        )
        wall = time.perf_counter() - w0
        out.append(LongRun(revolutions, label, dict(res.joints), pct_pk if rtol == 1e-7 else {}, wall))
    for step in steps:
        ex = run_exudyn(case, ExudynSettings(step), revolutions, t0)
        pct = {}
        for n, tr in ex.joints.items():
            steady = tr.normal_force[tr.t >= t0]
            pct[n] = (float(np.median(steady)), float(np.percentile(steady, 99.0)))
        stats = {n: tr.statistics for n, tr in ex.joints.items()}
        out.append(LongRun(revolutions, f"Exudyn h = {step:.3g} s", stats, pct, ex.wall_time_s))
    return out


# ----------------------------------------------------------------------------------------------------------
# report


def _pct(x: float) -> str:
    return f"{100.0 * x:+.2f} %"


def damping_table(cases: Sequence[TwoJointCase]) -> str:
    rows = []
    for case in cases:
        for j in case.joints:
            if j.name == "A" and case.is_four_bar:
                data = exudyn_four_bar.FourBarData.from_mechanism(case.scenario.mechanism)
                own = f"{exudyn_four_bar.cycle_mean_m0(data, case.scenario.counterweight):.6f} (closed form here)"
            elif j.name == "A":
                own = f"{cycle_mean_inertia(case.scenario):.6f} (cycle_mean_inertia)"
            else:
                own = "-"
            rows.append(
                [
                    case.name if j is case.joints[0] else "",
                    j.name,
                    f"{case.m0[j.name]:.6f}",
                    own,
                    f"{j.contact.damping:.3f}",
                ]
            )
    return markdown_table(
        ["case", "joint", "M0 (joint_inertia) [kg]", "M0 other route [kg]", "c given to both codes [N s/m]"],
        rows,
    )


def main_table(comparisons: Sequence[CaseComparison]) -> str:
    header = [
        "case",
        "joint",
        "losses / rev (clearance-env / Exudyn)",
        "first loss [deg]",
        "min F [N]",
        "max F [N] (dmax)",
        "RMS F [N]",
        "RMS dF [N] (rel.)",
    ]
    rows = []
    for cmp in comparisons:
        for j in cmp.case.joints:
            g = joint_agreement(cmp, j.name)
            rows.append(
                [
                    (cmp.case.name + (" (step-sensitive)" if cmp.chaotic else ""))
                    if j is cmp.case.joints[0]
                    else "",
                    j.name,
                    f"{g.losses_package:.2f} / {g.losses_exudyn:.2f}",
                    f"{first_loss_cell(g.first_loss_package)} / {first_loss_cell(g.first_loss_exudyn)}",
                    f"{g.min_package:.1f} / {g.min_exudyn:.1f}",
                    f"{g.max_package:.1f} / {g.max_exudyn:.1f} ({_pct(g.relative_max)})",
                    f"{g.rms_package:.1f} / {g.rms_exudyn:.1f}",
                    f"{g.rms_difference:.2f} ({100 * g.relative_rms_difference:.2f} %)",
                ]
            )
    return markdown_table(header, rows)


def consistency_table(comparisons: Sequence[CaseComparison]) -> str:
    """The package's own checks: default damping = explicit c; the sampled trace against the statistics."""
    rows = []
    for cmp in comparisons:
        pk = cmp.package
        if pk.tight is None or pk.default_damping is None:
            continue
        for j in cmp.case.joints:
            a, d, tr, ti = (
                pk.result.joints[j.name],
                pk.default_damping.joints[j.name],
                pk.trace_statistics[j.name],
                pk.tight.joints[j.name],
            )
            same = (
                a.loss_events_per_rev == d.loss_events_per_rev and a.max_contact_force == d.max_contact_force
            )
            rows.append(
                [
                    cmp.case.name if j is cmp.case.joints[0] else "",
                    j.name,
                    "identical"
                    if same
                    else f"DIFFERENT ({d.loss_events_per_rev:.2f}, {d.max_contact_force:.1f})",
                    f"{a.loss_events_per_rev:.2f} / {ti.loss_events_per_rev:.2f} / {tr.loss_events_per_rev:.2f}",
                    f"{a.max_contact_force:.1f} / {ti.max_contact_force:.1f} / {tr.max_contact_force:.1f}",
                    f"{a.min_contact_force:.1f} / {ti.min_contact_force:.1f} / {tr.min_contact_force:.1f}",
                    f"{pk.wall_time_s:.2f}" if j is cmp.case.joints[0] else "",
                ]
            )
    return markdown_table(
        [
            "case",
            "joint",
            "default zeta vs explicit c",
            "losses / rev: default / rtol 1e-9 / sampled trace",
            "max F [N]: same order",
            "min F [N]: same order",
            "wall, default run [s]",
        ],
        rows,
    )


def loss_angle_table(comparisons: Sequence[CaseComparison]) -> str:
    rows = []
    for cmp in comparisons:
        for j in cmp.case.joints:
            a_ref = cmp.package.result.joints[j.name].loss_crank_angles_deg
            a_ex = cmp.exudyn.joints[j.name].statistics.loss_crank_angles_deg
            if not a_ref and not a_ex:
                continue
            name = cmp.case.name
            rows.append([name, j.name, "clearance-env", ", ".join(f"{a:.2f}" for a in a_ref)])
            rows.append(["", "", "Exudyn", ", ".join(f"{a:.2f}" for a in a_ex)])
    return markdown_table(
        ["case", "joint", "code", "crank angle of every loss, steady revolutions [deg]"], rows
    )


def convergence_table(comparisons: Sequence[CaseComparison]) -> str:
    rows = []
    for cmp in comparisons:
        for run in cmp.levels:
            cells = []
            for j in cmp.case.joints:
                g = joint_agreement(cmp, j.name, run)
                cells += [
                    f"{g.losses_exudyn:.2f}",
                    f"{g.max_exudyn:.1f}",
                    f"{100 * g.relative_rms_difference:.2f} %",
                ]
            rows.append(
                [
                    cmp.case.name,
                    f"{run.settings.step:.3g}",
                    *cells,
                    f"{run.steps} ({run.nominal_steps})",
                    f"{run.wall_time_s:.1f}",
                ]
            )
    header = ["case", "Exudyn step h [s]"]
    for j in JOINTS:
        header += [f"{j}: losses / rev", f"{j}: max F [N]", f"{j}: RMS dF vs clearance-env"]
    return markdown_table([*header, "steps (end time / h)", "wall [s]"], rows)


def long_table(comparisons: Sequence[CaseComparison]) -> str:
    rows = []
    for cmp in comparisons:
        first = True
        for lr in cmp.long_runs:
            for name, st in lr.statistics.items():
                stderr = st.loss_events_per_rev_stderr
                per_rev = st.losses_per_revolution
                med, p99 = lr.percentiles.get(name, (math.nan, math.nan))
                rows.append(
                    [
                        cmp.case.name if first else "",
                        lr.code,
                        name,
                        f"{st.loss_events_per_rev:.2f}" + ("" if stderr is None else f" +- {stderr:.2f}"),
                        f"{min(per_rev)}-{max(per_rev)}" if per_rev else "-",
                        f"{st.free_flight_fraction:.4f}",
                        "-" if math.isnan(med) else f"{med:.1f}",
                        "-" if math.isnan(p99) else f"{p99:.1f}",
                        f"{st.max_contact_force:.1f}",
                    ]
                )
                first = False
    return markdown_table(
        [
            "case",
            "code",
            "joint",
            "losses / rev (mean +- s.e.)",
            "losses in one rev (min-max)",
            "free-flight fraction",
            "median F [N]",
            "99th pct. F [N]",
            "max F [N]",
        ],
        rows,
    )


def verdict(comparisons: Sequence[CaseComparison], force_tolerance: float) -> str:
    lines = []
    for cmp in comparisons:
        parts = []
        for j in cmp.case.joints:
            g = joint_agreement(cmp, j.name)
            same = loss_count(cmp.package.result.joints[j.name]) == loss_count(
                cmp.exudyn.joints[j.name].statistics
            )
            text = f"{j.name}: losses / rev {'equal' if same else 'DIFFERENT'}"
            text += f", max F {_pct(g.relative_max)}, RMS dF {100 * g.relative_rms_difference:.2f} %"
            if g.min_package > 0.0:
                text += f", min F {_pct((g.min_exudyn - g.min_package) / g.min_package)}"
            if g.first_loss_package is not None and g.first_loss_exudyn is not None:
                text += f", first loss {g.first_loss_exudyn - g.first_loss_package:+.3f} deg apart"
            parts.append(text)
        if cmp.chaotic:
            tag = "step-sensitive (chaotic): statistics, not traces, are comparable"
        else:
            steps = " and ".join(f"{run.settings.step:.3g}" for run in cmp.levels)
            tag = (
                f"not step-sensitive: the same loss counts at Exudyn h = {steps} s and at rtol 1e-7 and 1e-9"
            )
        lines.append(f"* {cmp.case.name} ({tag}): " + "; ".join(parts) + ".")
    lines.append(
        f"* Tolerance of the non-chaotic cases: loss counts equal, max / min force and RMS within "
        f"{100 * force_tolerance:g} % of the package's."
    )
    return "\n".join(lines)


def plot(comparisons: Sequence[CaseComparison], path: Path) -> None:
    """|F| at A and at B vs crank angle over the last revolution: both codes and the nominal reaction."""
    plt = pyplot()
    n = len(comparisons)
    fig, axes = plt.subplots(n, 2, figsize=(13, 2.9 * n), sharex=True, squeeze=False)
    th = np.linspace(0.0, 2.0 * np.pi, 3601)
    for row, cmp in enumerate(comparisons):
        case = cmp.case
        for col, j in enumerate(case.joints):
            ax = axes[row, col]
            load, _ = joint_load_and_rate(
                case.scenario.mechanism, case.scenario.counterweights, j.name, case.omega, th
            )
            ax.plot(
                np.degrees(th),
                np.hypot(load[:, 0], load[:, 1]),
                "k--",
                lw=0.8,
                label="nominal (ideal joints)",
            )
            pk, ex = cmp.package, cmp.exudyn.joints[j.name]
            t_end = pk.t[-1]
            m_pk, ang_pk = last_revolution(pk.t, t_end, case.omega)
            ax.plot(ang_pk, pk.normal_force[j.name][m_pk], "C0-", lw=2.0, alpha=0.7, label="clearance-env")
            m_ex, ang_ex = last_revolution(ex.t, t_end, case.omega)
            ax.plot(
                ang_ex,
                ex.normal_force[m_ex],
                "C3-",
                lw=0.6,
                label=f"Exudyn, h = {cmp.exudyn.settings.step:.0e} s",
            )
            title = f"{case.name}: joint {j.name}" + (" (step-sensitive)" if cmp.chaotic else "")
            ax.set_title(title, fontsize=9)
            ax.set_ylabel("|F| [N]")
            ax.grid(alpha=0.3)
            if row == 0 and col == 0:
                ax.legend(loc="upper left", fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("crank angle [deg]")
        ax.set_xticks(range(0, 361, 60))
    fig.suptitle(
        f"clearance at A and B, 50 um each, k = 1e8 N/m, {comparisons[0].case.omega:g} rad/s: last revolution",
        fontsize=11,
    )
    save_figure(fig, path, dpi=110)


# ----------------------------------------------------------------------------------------------------------
# command line


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog=f"python -m {MODULE}",
        description="Compare simulate_rigid_multi (clearance at A and B) with two-joint Exudyn models.",
    )
    p.add_argument(
        "--case", action="append", choices=CASE_NAMES, help="run only these cases (repeatable; default all)"
    )
    p.add_argument("--omega", type=float, default=OMEGA, help="crank speed [rad/s] (default 100)")
    p.add_argument("--revolutions", type=float, default=4.0)
    p.add_argument("--transient", type=float, default=1.0, help="revolutions discarded (default 1)")
    p.add_argument("--step", type=float, default=5e-7, help="finest Exudyn time step [s] (default 5e-7)")
    p.add_argument("--levels", type=int, default=2, help="Exudyn steps 2^(L-1) h, ..., h (default 2)")
    p.add_argument(
        "--samples-per-revolution",
        type=int,
        default=3600,
        help="grid of the package's sampled traces (default 3600 = 0.1 deg)",
    )
    p.add_argument(
        "--long-revolutions",
        type=float,
        default=12.0,
        help="length of the long runs of the step-sensitive cases (default 12; 0: none)",
    )
    p.add_argument(
        "--force-tolerance", type=float, default=0.02, help="relative force tolerance of the verdict (0.02)"
    )
    p.add_argument(
        "--docs-figure",
        type=Path,
        default=None,
        help="also copy the figure here (default: docs/figures/<name>.png when --out-dir is results/; "
        "'-' for no copy)",
    )
    add_output_arguments(p, "exudyn_two_joint_comparison")
    args = p.parse_args(argv)
    if args.levels < 1:
        p.error("--levels must be >= 1")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    require_matplotlib(args.no_write)
    load = load_average()
    print(banner(load))
    cases = [c for c in default_cases(args.omega) if not args.case or c.name in args.case]
    settings = ExudynSettings(args.step)
    comparisons = []
    for case in cases:
        for contact in case.contacts().values():
            check_contact_law(contact, n=500)
        w0 = time.perf_counter()
        package = run_package(case, args.revolutions, args.transient, args.samples_per_revolution)
        print(
            f"{case.name}: clearance-env {time.perf_counter() - w0:.1f} s (with the sampled traces)",
            flush=True,
        )
        cmp = CaseComparison(case, package)
        for i in range(args.levels - 1, -1, -1):
            s = replace(settings, step=settings.step * 2**i)
            run = run_exudyn(case, s, args.revolutions, args.transient * case.period)
            cmp.levels.append(run)
            print(
                f"  Exudyn h = {s.step:.3g}: {run.wall_time_s:.1f} s; "
                + "; ".join(
                    f"{n}: {tr.statistics.loss_events_per_rev:.2f} losses/rev, "
                    f"max {tr.statistics.max_contact_force:.1f} N"
                    for n, tr in run.joints.items()
                ),
                flush=True,
            )
        if cmp.chaotic and args.long_revolutions > 0.0:
            steps = [settings.step * 2 ** min(1, args.levels - 1), settings.step]
            cmp.long_runs = run_long(
                case, args.long_revolutions, args.transient, sorted(set(steps), reverse=True), 360
            )
            print(f"  long runs ({args.long_revolutions:g} rev) done", flush=True)
        comparisons.append(cmp)

    command = command_line(MODULE, argv)
    parts = [
        "# Clearance at two joints at once: simulate_rigid_multi against Exudyn",
        "",
        f"Generated by `{command}` (from the repository root, in a venv with the `validate` and `plot` extras).",
        "Models, parameters and settings: the docstring of `validation/exudyn_two_joint.py`.",
        "",
        versions_bullet(load),
        f"* Clearance {1e6 * CLEARANCE:g} um at A and at B, Kelvin-Voigt k = {STIFFNESS:.0e} N/m, c_i = 2 zeta "
        f"sqrt(k M0_i) with zeta = {DAMPING_RATIO:g} and each joint's own cycle-mean M0 (the package's default, "
        f"given to both codes explicitly), no friction, omega = {args.omega:g} rad/s; {args.revolutions:g} "
        f"revolutions from the centred start, the first {args.transient:g} discarded.",
        "* clearance-env: `simulate_rigid_multi` with its defaults (event-located statistics); its force traces "
        f"sampled by `package_traces` at {args.samples_per_revolution} a revolution.",
        f"* Exudyn: generalized-alpha, index 3, {settings.label()} (and the coarser steps of the convergence "
        "table); statistics from the F_n samples (one per step).",
        "* Cells `a / b`: clearance-env / Exudyn. `dmax`: relative difference of the maximum force; `RMS dF`: RMS "
        "of the difference of the F_n traces over the steady revolutions, relative to the package's RMS F.",
        "",
        "## Contact damping",
        "",
        damping_table(cases),
        "",
        "## Side by side",
        "",
        main_table(comparisons),
        "",
        verdict(comparisons, args.force_tolerance),
        "",
        "## The package's own checks",
        "",
        "Default damping ratio (the package resolves c itself) against the explicit c both codes got; the "
        "default run against rtol 1e-9 and against the sampled trace (`package_traces`, whose loss counts and "
        "extremes come from its samples: a loss whose free flight is shorter than a sample, or an impact peak "
        "narrower than one, can be missed there; the compared statistics are the event-located ones). Wall: "
        "median of three warm default calls of `simulate_rigid_multi`.",
        "",
        consistency_table(comparisons),
        "",
        "## Crank angles of the contact losses",
        "",
        loss_angle_table(comparisons),
        "",
        "## Exudyn step convergence (halving)",
        "",
        convergence_table(comparisons),
    ]
    if any(cmp.long_runs for cmp in comparisons):
        parts += [
            "",
            "## Step-sensitive cases over many revolutions",
            "",
            f"The cases whose loss counts change with Exudyn's step or the package's tolerance, run for "
            f"{args.long_revolutions:g} revolutions (the first {args.transient:g} discarded); statistics over the "
            "steady revolutions with the standard error of the mean loss count from its per-revolution counts. "
            "Force percentiles from uniform-in-time samples (clearance-env: `package_traces` at 360 a "
            "revolution; Exudyn: one per step).",
            "",
            long_table(comparisons),
        ]
    text = "\n".join(parts) + "\n"
    print()
    print(text)
    if not args.no_write:
        write_report(
            text, args.out_dir, args.name, "contact force at A and B", lambda path: plot(comparisons, path)
        )
        target = docs_figure_path(args)
        if target is not None:
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(args.out_dir / f"{args.name}.png", target)
            print(f"copied the figure to {target}")
    return 0


DOCS_FIGURES = ROOT / "docs" / "figures"
"""Where the validation page (``docs/validation.md``) finds its figures."""


def docs_figure_path(args: argparse.Namespace) -> Path | None:
    """``--docs-figure``; by default ``docs/figures/<name>.png`` for a run that writes to ``results/``."""
    if args.docs_figure is not None:
        return None if str(args.docs_figure) == "-" else Path(args.docs_figure)
    if Path(args.out_dir).resolve() == (ROOT / "results").resolve():
        return DOCS_FIGURES / f"{args.name}.png"
    return None


if __name__ == "__main__":
    raise SystemExit(main())
