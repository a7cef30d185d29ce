r"""Pieces shared by the Exudyn cross-checks (:mod:`validation.exudyn_rigid`, :mod:`.exudyn_flexible`, ...).

Contact law at the clearance joint A
------------------------------------
Both Exudyn models carry joint A as an ``ObjectConnectorCartesianSpringDamper`` between the crank-pin marker
(marker 0) and the coupler big-end marker (marker 1) whose force is a Python user function of the relative
position ``u = q - p`` (journal centre minus pin centre, the package's ``x``) and velocity ``u_dot``:
the Kelvin-Voigt law of :mod:`clearance_env.contact` (docs: ``docs/models/contact.md``)::

    delta = |u| - e,   n = u / |u|,   delta_dot = n . u_dot
    F_n = max(0, k delta + c delta_dot)   for delta > 0, else 0

The connector's force vector is ``f = F_n n`` and Exudyn applies ``-f`` to marker 1, i.e. ``-F_n n`` on the
coupler, the package's sign convention. The law is coded here (:func:`kv_normal_force`) independently of the
package and checked against the package's own functions at start-up (:func:`check_contact_law`): the normal
force against :func:`clearance_env.contact.kelvin_voigt_normal_force`, the force vector on the coupler against
:func:`clearance_env.contact.contact_force`. ``k`` and ``e`` come from the scenario and
``c = 2 zeta sqrt(k m_eff)`` from :func:`clearance_env.contact.resolve_contact` with ``m_eff`` the cycle mean
of Haines' ``M0`` (:func:`clearance_env.contact.cycle_mean_inertia`), so the law is the same, coefficient for
coefficient. Only the frictionless Kelvin-Voigt law is modeled (:func:`contact_of` rejects the others).

Start at theta = 0
------------------
Every Exudyn model starts from the nominal (zero-clearance) configuration with the journal centred on the pin
(:func:`initial_state`), computed in closed form from the loop closure: crank pin ``A = (l2, 0)``,
``v_A = (0, omega l2)``; the coupler angle ``phi`` from ``l3 sin(phi) = s - y_A`` (slider B on the guide
``y = s``) and its rate from the time derivative, ``l3 cos(phi) phi_dot = -v_Ay``; a point at ``(xi, eta)``
in the coupler frame (origin A, x towards B) is at ``A + R(phi) (xi, eta)`` and moves at
``v_A + phi_dot k x R(phi) (xi, eta)``. The result is checked against
:func:`clearance_env.nominal.nominal_analysis` (the same kinematics, coded independently).

Exudyn building blocks and solver
---------------------------------
Planar items used by the models: a coordinate fixed or prescribed as ``omega t``
(:func:`constrain_coordinate`), the rigid crank with the revolute joint at O and the prescribed rotation
(:func:`add_driven_crank`; the slider-crank's, :func:`add_rigid_crank`, has its centre of mass at mid-length;
the four-bar of :mod:`validation.exudyn_four_bar` uses it too), the slider on its frictionless guide
(:func:`add_slider`), a point mass pinned to a link (:func:`add_pinned_point_mass`) and the clearance
connector (:func:`add_clearance_connector`). All use Exudyn's implicit generalized-alpha solver, index-3
constraints, a fixed step and ``adaptiveStep`` as a safety net (:func:`simulation_settings`, :func:`solve`,
:func:`solver_counts`).

Comparison and report
---------------------
Traces are compared on the package's output grid (:func:`trace_difference`, the Exudyn trace interpolated
linearly); :func:`markdown_table`, the versions line, the command line and the writing of the ``.md`` and
``.png`` pair are shared, as are the command-line options common to both scripts.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import subprocess
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from clearance_env.contact import (
    ResolvedContact,
    contact_force,
    cycle_mean_inertia,
    kelvin_voigt_normal_force,
    resolve_contact,
)
from clearance_env.nominal import nominal_analysis
from clearance_env.params import Counterweight, Scenario, preset

try:
    import exudyn as exu
    from exudyn import itemInterface as eii
except ImportError as exc:  # pragma: no cover - depends on the environment
    raise ImportError(
        "the Exudyn cross-checks (validation/) need Exudyn, which is not installed in this environment; "
        "install the optional extras:  pip install -e '.[validate,plot]'"
    ) from exc

__all__ = [
    "CONTACT_STATISTICS_HEADER",
    "ROOT",
    "FloatArray",
    "InitialState",
    "SolverCounts",
    "add_clearance_connector",
    "add_driven_crank",
    "add_output_arguments",
    "add_pinned_point_mass",
    "add_rigid_crank",
    "add_scenario_arguments",
    "add_slider",
    "banner",
    "base_scenario",
    "check_contact_law",
    "command_line",
    "constrain_coordinate",
    "contact_of",
    "design_argument",
    "eii",
    "exu",
    "first_loss_cell",
    "initial_state",
    "kv_normal_force",
    "last_revolution",
    "load_average",
    "markdown_table",
    "named_designs",
    "package_version",
    "pyplot",
    "require_matplotlib",
    "save_figure",
    "script_parser",
    "simulation_settings",
    "solve",
    "solver_counts",
    "stored_sensor",
    "trace_difference",
    "versions_bullet",
    "write_report",
]

FloatArray = NDArray[np.float64]
ROOT = Path(__file__).resolve().parents[1]
"""The repository root (default output folder: ``ROOT / "results"``)."""


# ----------------------------------------------------------------------------------------------------------
# contact law


def contact_of(scenario: Scenario) -> ResolvedContact:
    """The package's resolved Kelvin-Voigt law for this scenario (``m_eff`` = cycle mean of ``M0``).

    Raises
    ------
    ValueError
        If the scenario's contact law is not the frictionless Kelvin-Voigt law ``"kv"``, the only one the
        Exudyn models implement.
    """
    model = scenario.joint.contact
    if model.law != "kv":
        raise ValueError(
            f"scenario.joint.contact.law = {model.law!r}: the Exudyn cross-checks implement the Kelvin-Voigt "
            "law 'kv' only"
        )
    if model.friction != 0.0:
        raise ValueError(
            f"scenario.joint.contact.friction = {model.friction!r}: the Exudyn cross-checks model a "
            "frictionless joint (friction must be 0)"
        )
    return resolve_contact(model, scenario.clearance, cycle_mean_inertia(scenario), scenario.joint.pin_radius)


def kv_normal_force(
    u: Sequence[float], v: Sequence[float], k: float, c: float, e: float
) -> tuple[float, float]:
    """Kelvin-Voigt normal force and penetration for relative position ``u`` and velocity ``v`` [N, m]."""
    d = math.sqrt(u[0] * u[0] + u[1] * u[1])
    delta = d - e
    if delta <= 0.0:
        return 0.0, delta
    delta_dot = (u[0] * v[0] + u[1] * v[1]) / d
    fn = k * delta + c * delta_dot
    return (fn if fn > 0.0 else 0.0), delta


def check_contact_law(contact: ResolvedContact, n: int = 2000, seed: int = 0) -> None:
    """The law coded here equals the package's, at ``n`` random states within 20 % of the clearance circle.

    Checks ``F_n`` against :func:`clearance_env.contact.kelvin_voigt_normal_force` and the force on the
    coupler, ``-F_n n``, against :func:`clearance_env.contact.contact_force` (evaluated in the active mode
    where ``F_n > 0``); raises ``AssertionError`` at the first mismatch.
    """
    rng = np.random.default_rng(seed)
    e, k, c = contact.clearance, contact.stiffness, contact.damping
    params = contact.params
    for _ in range(n):
        r = e * (1.0 + rng.uniform(-0.2, 0.2))
        a = rng.uniform(0.0, 2.0 * np.pi)
        u = (r * math.cos(a), r * math.sin(a))
        v = tuple(rng.normal(0.0, 0.05, 2))
        mine, delta = kv_normal_force(u, v, k, c, e)
        ddot = (u[0] * v[0] + u[1] * v[1]) / r
        ref = kelvin_voigt_normal_force(delta, ddot, k, c)
        if abs(mine - ref) > 1e-9 * (1.0 + abs(ref)):
            raise AssertionError(f"contact law mismatch at u={u}, v={v}: {mine} != {ref}")
        fx, fy, _, _ = contact_force(u[0], u[1], v[0], v[1], params, 0.0, ref > 0.0, 0.0)
        on_coupler = (-mine * u[0] / r, -mine * u[1] / r)
        if math.hypot(fx - on_coupler[0], fy - on_coupler[1]) > 1e-9 * (1.0 + abs(ref)):
            raise AssertionError(f"contact force mismatch at u={u}, v={v}: {on_coupler} != {(fx, fy)}")


# ----------------------------------------------------------------------------------------------------------
# initial state


@dataclass(frozen=True)
class InitialState:
    """Nominal positions [m] and velocities [m/s] at theta = 0 (closed form); angle [rad], rate [rad/s]."""

    coupler_angle: float
    coupler_rate: float
    coupler_com: tuple[float, float]
    coupler_com_velocity: tuple[float, float]
    slider: tuple[float, float]
    slider_velocity: tuple[float, float]
    counterweight: tuple[float, float]
    counterweight_velocity: tuple[float, float]


def initial_state(scenario: Scenario) -> InitialState:
    """Loop closure at theta = 0: A = (l2, 0), v_A = (0, omega l2); l3 sin(phi) = s - y_A.

    Raises ``AssertionError`` if the result differs from :func:`clearance_env.nominal.nominal_analysis`.
    """
    mech, cw, w = scenario.mechanism, scenario.counterweight, scenario.omega
    l2, l3, s = mech.crank_length, mech.coupler_length, mech.offset
    ax, ay, vax, vay = l2, 0.0, 0.0, w * l2
    sphi = (s - ay) / l3
    cphi = math.sqrt(1.0 - sphi * sphi)
    phi = math.atan2(sphi, cphi)
    rate = -vay / (l3 * cphi)

    def point(xi: float, eta: float) -> tuple[tuple[float, float], tuple[float, float]]:
        rx, ry = xi * cphi - eta * sphi, xi * sphi + eta * cphi
        return (ax + rx, ay + ry), (vax - rate * ry, vay + rate * rx)

    g, vg = point(0.5 * l3, 0.0)
    b, vb = point(l3, 0.0)
    m, vm = point(0.5 * l3 + cw.a, cw.b)
    state = InitialState(phi, rate, g, vg, b, vb, m, vm)
    # the package's nominal analysis must agree (it is the same kinematics, coded independently)
    na = nominal_analysis(scenario, np.array([0.0]))
    ref = (
        na.coupler_angle[0],
        na.coupler_angular_velocity[0],
        *na.coupler_com.position[0],
        *na.coupler_com.velocity[0],
        *na.slider.position[0],
        *na.slider.velocity[0],
        *na.counterweight.position[0],
        *na.counterweight.velocity[0],
    )
    mine = (phi, rate, *g, *vg, *b, *vb, *m, *vm)
    if not np.allclose(mine, ref, rtol=1e-12, atol=1e-12):
        raise AssertionError(f"initial state differs from nominal_analysis: {mine} vs {ref}")
    if abs(vb[1]) > 1e-12:
        raise AssertionError("slider initial velocity leaves the guide")
    return state


# ----------------------------------------------------------------------------------------------------------
# Exudyn building blocks


def constrain_coordinate(
    mbs: Any, ground_coordinate: int, node: int, coordinate: int, omega: float | None = None
) -> None:
    """Fix coordinate ``coordinate`` of ``node`` at its reference value, or prescribe it as ``omega t``.

    An ``ObjectConnectorCoordinate`` between the ground coordinate marker and the node's coordinate; with
    ``omega`` its offset is the user function ``omega t`` (and its rate ``omega``): a rotation driven at
    constant speed from the reference angle.
    """
    marker = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=coordinate))
    if omega is None:
        mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[ground_coordinate, marker]))
        return

    def angle(mbs_: Any, t: float, item: int, offset: float) -> float:
        return omega * t

    def rate(mbs_: Any, t: float, item: int, offset: float) -> float:
        return omega

    mbs.AddObject(
        eii.ObjectConnectorCoordinate(
            markerNumbers=[ground_coordinate, marker], offsetUserFunction=angle, offsetUserFunction_t=rate
        )
    )


def add_rigid_crank(mbs: Any, ground: int, ground_coordinate: int, scenario: Scenario) -> int:
    """Rigid crank (``ObjectRigidBody2D``, node at its centre of mass) turning about O at ``omega``.

    Ideal revolute joint to the ground at O, rotation ``theta = omega t`` prescribed; starts at ``theta = 0``
    with its nominal velocities. Returns the crank-pin marker (at A). The slider-crank's crank
    (:func:`add_driven_crank` with its centre of mass at mid-length).
    """
    mech = scenario.mechanism
    return add_driven_crank(
        mbs, ground, ground_coordinate, mech.crank_length, mech.crank_mass, mech.crank_inertia, scenario.omega
    )


def add_driven_crank(
    mbs: Any,
    ground: int,
    ground_coordinate: int,
    length: float,
    mass: float,
    inertia: float,
    omega: float,
    com: Sequence[float] | None = None,
) -> int:
    """Rigid crank pinned to the ground at the origin O, driven at ``theta = omega t``; its crank-pin marker.

    ``ObjectRigidBody2D`` of ``mass`` and centroidal ``inertia``, node at the centre of mass ``com`` (body
    frame: origin O, x towards the crank pin A at ``(length, 0)``; default mid-length); ideal revolute joint
    to the ground at O; rotation prescribed by :func:`constrain_coordinate`. Starts at ``theta = 0`` (body
    frame = fixed frame) with its nominal velocities, ``omega k x com``.
    """
    cx, cy = (0.5 * length, 0.0) if com is None else (float(com[0]), float(com[1]))
    m_origin = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=ground, localPosition=[0.0, 0.0, 0.0]))
    n_crank = mbs.AddNode(
        eii.NodeRigidBody2D(
            referenceCoordinates=[cx, cy, 0.0], initialVelocities=[-omega * cy, omega * cx, omega]
        )
    )
    crank = mbs.AddObject(eii.ObjectRigidBody2D(nodeNumber=n_crank, mass=mass, inertia=inertia))
    m_crank_o = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=crank, localPosition=[-cx, -cy, 0.0]))
    mbs.AddObject(eii.ObjectJointRevolute2D(markerNumbers=[m_origin, m_crank_o]))
    constrain_coordinate(mbs, ground_coordinate, n_crank, 2, omega)
    return int(mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=crank, localPosition=[length - cx, -cy, 0.0])))


def add_pinned_point_mass(
    mbs: Any, host_marker: int, position: Sequence[float], velocity: Sequence[float], mass: float
) -> int:
    """A point mass (``ObjectMassPoint2D``) joined to ``host_marker`` by an ideal revolute joint; its body.

    A point mass has no rotation, so the revolute joint is a rigid attachment.
    """
    node = mbs.AddNode(eii.NodePoint2D(referenceCoordinates=list(position), initialVelocities=list(velocity)))
    body = mbs.AddObject(eii.ObjectMassPoint2D(nodeNumber=node, mass=mass))
    marker = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=body, localPosition=[0.0, 0.0, 0.0]))
    mbs.AddObject(eii.ObjectJointRevolute2D(markerNumbers=[host_marker, marker]))
    return int(body)


def add_slider(
    mbs: Any,
    ground_coordinate: int,
    scenario: Scenario,
    initial: InitialState,
    coupler_end: int,
    contact: ResolvedContact | None = None,
) -> int:
    """Slider: a point mass at B joined to the coupler end ``coupler_end``, its y fixed (guide ``y = s``).

    Joint B is an ideal revolute joint, or with ``contact`` the clearance connector of
    :func:`add_clearance_connector` (the coupler end as the pin, the slider as the journal: ``x`` = slider
    point minus coupler point, the package's convention at B). Returns the joint's object number.
    """
    node = mbs.AddNode(
        eii.NodePoint2D(
            referenceCoordinates=list(initial.slider), initialVelocities=list(initial.slider_velocity)
        )
    )
    body = mbs.AddObject(eii.ObjectMassPoint2D(nodeNumber=node, mass=scenario.mechanism.slider_mass))
    marker = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=body, localPosition=[0.0, 0.0, 0.0]))
    if contact is None:
        joint = int(mbs.AddObject(eii.ObjectJointRevolute2D(markerNumbers=[coupler_end, marker])))
    else:
        joint = add_clearance_connector(mbs, coupler_end, int(marker), contact)
    constrain_coordinate(mbs, ground_coordinate, node, 1)
    return joint


def add_clearance_connector(mbs: Any, pin: int, journal: int, contact: ResolvedContact) -> int:
    """Joint A with clearance: the Kelvin-Voigt connector between the pin and journal markers; its object.

    The connector's displacement is ``u = journal - pin`` (the package's ``x``); its force ``f = F_n n`` acts
    as ``-f`` on the journal (coupler), see the module docstring.
    """
    k, c, e = contact.stiffness, contact.damping, contact.clearance

    def force(
        mbs_: Any, t: float, item: int, u: Any, v: Any, stiffness: Any, damping: Any, offset: Any
    ) -> list[float]:
        fn, _ = kv_normal_force(u, v, k, c, e)
        if fn == 0.0:
            return [0.0, 0.0, 0.0]
        d = math.sqrt(u[0] * u[0] + u[1] * u[1])
        return [fn * u[0] / d, fn * u[1] / d, 0.0]

    return int(
        mbs.AddObject(
            eii.ObjectConnectorCartesianSpringDamper(
                markerNumbers=[pin, journal], springForceUserFunction=force
            )
        )
    )


# ----------------------------------------------------------------------------------------------------------
# solver


def simulation_settings(
    end: float,
    step: float,
    spectral_radius: float,
    relative_tolerance: float,
    absolute_tolerance: float,
    modified_newton: bool = True,
) -> tuple[Any, int]:
    """Exudyn ``SimulationSettings`` of a fixed-step generalized-alpha run over ``[0, end]``; and its steps.

    Index-3 constraints, initial accelerations computed, Newton tolerances as given (relative, and absolute
    in N per coordinate), ``adaptiveStep`` on (Exudyn halves the step where Newton fails at a kink of the
    contact law and recovers it over the next steps), sensors sampled at least once per step, no solution
    file.
    """
    n_steps = round(end / step)
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.startTime = 0.0
    ti.endTime = end
    ti.numberOfSteps = n_steps
    ti.adaptiveStep = True
    ti.verboseMode = 0
    ti.generalizedAlpha.spectralRadius = spectral_radius
    ti.generalizedAlpha.useNewmark = False
    ti.generalizedAlpha.useIndex2Constraints = False
    ti.generalizedAlpha.computeInitialAccelerations = True
    ti.newton.relativeTolerance = relative_tolerance
    ti.newton.absoluteTolerance = absolute_tolerance
    ti.newton.useModifiedNewton = modified_newton
    ss.solution.file.write = False
    ss.solution.sensors.writePeriod = 0.5 * step  # at least one sample per step
    ss.show.computationTime = False
    return ss, n_steps


def solve(mbs: Any, settings: Any, label: str) -> None:
    """``SolveDynamic``; raises ``RuntimeError`` naming the run (``label``) if Exudyn reports a failure."""
    if not mbs.SolveDynamic(settings):
        raise RuntimeError(f"Exudyn SolveDynamic failed ({label})")


@dataclass(frozen=True)
class SolverCounts:
    """Counters of Exudyn's dynamic solver after a run."""

    steps: int
    """Steps taken (more than end time / h where adaptiveStep halved the step)."""
    newton_iterations: int
    jacobian_updates: int


def solver_counts(mbs: Any) -> SolverCounts:
    """The step, Newton-iteration and Jacobian-update counts of the last ``SolveDynamic``."""
    it = mbs.sys["dynamicSolver"].it
    return SolverCounts(int(it.currentStepIndex) - 1, int(it.newtonStepsCount), int(it.newtonJacobiCount))


def stored_sensor(mbs: Any, sensor: int) -> tuple[FloatArray, FloatArray]:
    """Times and values of an internally stored sensor, one row per distinct time (duplicates dropped)."""
    data = np.asarray(mbs.GetSensorStoredData(sensor))
    t = data[:, 0]
    _, keep = np.unique(t, return_index=True)
    return t[keep], data[keep, 1:]


# ----------------------------------------------------------------------------------------------------------
# comparison


def trace_difference(
    t_ref: FloatArray, f_ref: FloatArray, t: FloatArray, f: FloatArray, t_start: float
) -> tuple[float, float, float]:
    """RMS, max and relative RMS of f - f_ref on the reference grid over t >= t_start."""
    m = t_ref >= t_start
    d = np.interp(t_ref[m], t, f) - f_ref[m]
    rms = float(np.sqrt(np.mean(d**2)))
    return rms, float(np.max(np.abs(d))), rms / float(np.sqrt(np.mean(f_ref[m] ** 2)))


def last_revolution(t: FloatArray, t_end: float, omega: float) -> tuple[NDArray[np.bool_], FloatArray]:
    """Mask of the samples of the last revolution before ``t_end``; their crank angle in [0, 360] [deg]."""
    t_last = t_end - 2.0 * math.pi / omega
    turns = 2.0 * np.pi * round(omega * t_last / (2.0 * np.pi))
    mask = t >= t_last - 1e-12
    return mask, np.degrees(omega * t[mask] - turns)


# ----------------------------------------------------------------------------------------------------------
# report

CONTACT_STATISTICS_HEADER = (
    "losses / rev",
    "first loss [deg]",
    "free-flight fraction",
    "min F [N]",
    "max F [N]",
)
"""Column titles of the contact statistics, in the order both reports write them."""


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def first_loss_cell(angle_deg: float | None) -> str:
    """A first-loss crank angle for a table cell ('-' when contact is never lost)."""
    return "-" if angle_deg is None else f"{angle_deg:.2f}"


def package_version(pkg: str) -> str:
    try:
        return metadata.version(pkg)
    except metadata.PackageNotFoundError:
        return "not installed"


def _git_revision() -> str:
    try:
        out = subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        )
        dirty = subprocess.run(
            ["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            check=True,
        )
        return out.stdout.strip() + (" (with uncommitted changes)" if dirty.stdout.strip() else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def load_average() -> float:
    """The 1-minute load average (NaN where the platform has none)."""
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")


def banner(load: float) -> str:
    """The first line the scripts print: versions and load."""
    return (
        f"Exudyn {exu.__version__}, clearance-env {package_version('clearance-env')}, load average {load:.2f}"
    )


def versions_bullet(load: float) -> str:
    """The report's versions bullet (Exudyn, clearance-env and its git revision, numpy, Python, load)."""
    return (
        f"* Versions: Exudyn {exu.__version__} (PyPI), clearance-env {package_version('clearance-env')} "
        f"(git {_git_revision()}), numpy {np.__version__}, Python {platform.python_version()} "
        f"({platform.machine()}). Load average at start {load:.2f} on a shared 2-core machine: wall times "
        "are indicative."
    )


def command_line(module: str, argv: Sequence[str] | None) -> str:
    """The command that generated a report: ``python -m <module>`` and its arguments."""
    args = sys.argv[1:] if argv is None else argv
    return f"python -m {module}" + "".join(f" {a}" for a in args)


def require_matplotlib(no_write: bool) -> None:
    """Exit with an installation hint, before any run, if the figure is wanted but matplotlib is missing."""
    if no_write:
        return
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        sys.exit("the figure needs matplotlib: pip install -e '.[validate,plot]' (or run with --no-write)")


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the non-interactive Agg backend."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: Path, dpi: int) -> None:
    """Lay out ``fig``, write it to ``path`` (creating its folder) at ``dpi`` and close it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def write_report(text: str, out_dir: Path, name: str, image_alt: str, plot: Callable[[Path], None]) -> None:
    """Write ``<name>.png`` (by ``plot``) and ``<name>.md`` (``text``, the figure before its first table)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    md = out_dir / f"{name}.md"
    png = out_dir / f"{name}.png"
    plot(png)
    md.write_text(text.replace("\n## Side by side", f"\n![{image_alt}]({png.name})\n\n## Side by side", 1))
    print(f"wrote {md} and {png}")


# ----------------------------------------------------------------------------------------------------------
# command line


def design_argument(text: str) -> Counterweight:
    """``--design M,A,B``: counterweight mass [kg] and position (a, b) [m]."""
    try:
        m, a, b = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--design expects m,a,b (three numbers), got {text!r}") from None
    return Counterweight(m, a, b)


def add_scenario_arguments(parser: argparse.ArgumentParser, design_help: str) -> None:
    """``--preset``, ``--design``, ``--omega``, ``--revolutions``, ``--transient``."""
    parser.add_argument("--preset", default="paper", help="scenario preset (default: paper)")
    parser.add_argument("--design", type=design_argument, action="append", metavar="M,A,B", help=design_help)
    parser.add_argument(
        "--omega", type=float, default=None, help="crank speed [rad/s] (default: the preset's)"
    )
    parser.add_argument("--revolutions", type=float, default=4.0)
    parser.add_argument("--transient", type=float, default=1.0, help="revolutions discarded (default 1)")


def script_parser(module: str, description: str, design_help: str) -> argparse.ArgumentParser:
    """The parser of ``python -m <module>`` with the scenario options (:func:`add_scenario_arguments`)."""
    parser = argparse.ArgumentParser(prog=f"python -m {module}", description=description)
    add_scenario_arguments(parser, design_help)
    return parser


def add_output_arguments(parser: argparse.ArgumentParser, name: str) -> None:
    """``--out-dir``, ``--name`` (default ``name``), ``--no-write``."""
    parser.add_argument("--out-dir", type=Path, default=ROOT / "results")
    parser.add_argument("--name", default=name, help="file stem of the .md and .png")
    parser.add_argument("--no-write", action="store_true", help="print only, write no files")


def base_scenario(args: argparse.Namespace) -> Scenario:
    """The preset of ``--preset``, at ``--omega`` when given."""
    base = preset(args.preset)
    return base if args.omega is None else base.with_omega(args.omega)


def named_designs(designs: Sequence[Counterweight]) -> dict[str, Counterweight]:
    """Designs given on the command line, named by their order and values."""
    return {f"design-{i + 1} ({d.mass:g},{d.a:g},{d.b:g})": d for i, d in enumerate(designs)}
