r"""``clearance-env nominal``: joint reactions, driving torque and shaking force and moment of the nominal
(zero-clearance) mechanism over one revolution.

Samples at ``theta = 360 k / N`` deg, ``k = 0 .. N-1``. Conventions (docs: cli, nominal):

* the force of a joint (first body, second body) is the force ON THE SECOND body FROM THE FIRST, in the fixed
  frame [N]: ``O2`` on the crank from the ground, ``A`` on the coupler from the crank (Haines' bearing load),
  ``B`` on the rocker (slider) from the coupler, ``O4`` on the rocker from the ground; the slider-crank's
  ``guide`` (ground, slider) is the force on the slider from its guide, with its ``moment`` [N m];
* the driving torque is the torque the motor applies to the crank [N m];
* the shaking force is the resultant force the mechanism exerts on the ground (minus the sum of the forces on
  the moving bodies from the ground), the shaking moment its moment about O2 plus the reaction of the driving
  torque [N m];
* balancing quantities over the samples (:func:`clearance_env.balancing.balancing_quantities`; with the default
  equally spaced samples, over the revolution): ``shaking_force_peak`` ``max |F_s|`` and ``shaking_force_rms``
  ``sqrt(mean |F_s|^2)`` [N], ``shaking_moment_peak`` ``max |M_s|`` and ``shaking_moment_rms``
  ``sqrt(mean M_s^2)`` [N m], ``torque_fluctuation`` ``max tau - min tau`` [N m], ``joint_force_peaks`` the
  peak ``|F|`` of every joint [N] (at least 2 samples).
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from ..params import Scenario
from ._common import CliError, add_scenario_options, format_table, print_json, scenario_from_args

DEFAULT_SAMPLES = 360
MAX_SAMPLES = 100_000


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "nominal",
        help="joint reactions, driving torque and shaking force/moment of the nominal mechanism",
        description="Inverse dynamics of the zero-clearance mechanism (ideal joints, crank at constant speed) at "
        "theta = 360 k / N deg, k = 0..N-1: the force at every joint (on the joint's second body from its first: "
        "O2 on the crank from the ground, A on the coupler from the crank, B on the rocker or slider from the "
        "coupler, O4 on the rocker from the ground), the driving torque on the crank, and the shaking force and "
        "moment (about O2) on the ground.",
    )
    add_scenario_options(p, clearance=False)
    p.add_argument(
        "--samples",
        type=int,
        default=DEFAULT_SAMPLES,
        metavar="N",
        help=f"crank angles over one revolution, in [1, {MAX_SAMPLES}] (default {DEFAULT_SAMPLES}: every degree)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def crank_angles_deg(samples: int) -> np.ndarray:
    """``360 k / N`` [deg], ``k = 0 .. N-1``."""
    if isinstance(samples, bool) or not isinstance(samples, int) or not 1 <= samples <= MAX_SAMPLES:
        raise CliError(f"--samples = {samples!r} must be an integer in [1, {MAX_SAMPLES}]")
    return 360.0 * np.arange(samples) / samples


def nominal_loads(sc: Scenario, theta_deg: np.ndarray) -> dict[str, Any]:
    """Joint forces ``{name: (n, 2)}``, slider joints' moments ``{name: (n,)}``, driving torque ``(n,)``, shaking
    force ``(n, 2)`` and moment ``(n,)`` of the scenario's mechanism (all its counterweights) at ``theta_deg``
    (:func:`clearance_env.mechanism.analysis.nominal_solution`)."""
    from ..mechanism.analysis import nominal_solution

    sol = nominal_solution(sc.mechanism, sc.omega, np.radians(theta_deg), counterweights=sc.counterweights)
    return {
        "joints": {k: np.asarray(v, dtype=float) for k, v in sol.joint_forces.items()},
        "moments": {k: np.asarray(v, dtype=float) for k, v in sol.joint_moments.items()},
        "driving_torque": np.asarray(sol.driving_torque, dtype=float),
        "shaking_force": np.asarray(sol.shaking_force, dtype=float),
        "shaking_moment": np.asarray(sol.shaking_moment, dtype=float),
    }


def _joint(loads: dict[str, Any], name: str, i: int, magnitude: float) -> dict[str, Any]:
    f = loads["joints"][name]
    out: dict[str, Any] = {"force": [float(f[i, 0]), float(f[i, 1])], "magnitude": float(magnitude)}
    if name in loads["moments"]:  # a slider joint: the moment on the slider from its guide
        out["moment"] = float(loads["moments"][name][i])
    return out


def payload(omega: float, theta_deg: np.ndarray, loads: dict[str, Any]) -> dict[str, Any]:
    """The JSON object: ``{"omega", "samples": [{"theta_deg", "joints": {name: {"force", "magnitude"[,
    "moment"]}}, "driving_torque", "shaking_force", "shaking_moment"}]}`` (``moment``: slider joints only)."""
    joints = loads["joints"]
    mags = {k: np.hypot(v[:, 0], v[:, 1]) for k, v in joints.items()}
    samples = []
    for i, th in enumerate(theta_deg):
        samples.append(
            {
                "theta_deg": float(th),
                "joints": {k: _joint(loads, k, i, mags[k][i]) for k in joints},
                "driving_torque": float(loads["driving_torque"][i]),
                "shaking_force": [float(loads["shaking_force"][i, 0]), float(loads["shaking_force"][i, 1])],
                "shaking_moment": float(loads["shaking_moment"][i]),
            }
        )
    out: dict[str, Any] = {"omega": float(omega), "samples": samples}
    out.update(balancing_payload(omega, loads))
    return out


def balancing_payload(omega: float, loads: dict[str, Any]) -> dict[str, Any]:
    """The balancing quantities of the samples (module docstring); empty for fewer than 2 samples."""
    from ..balancing import balancing_quantities

    if loads["shaking_force"].shape[0] < 2:
        return {}
    q = balancing_quantities(
        omega, loads["shaking_force"], loads["shaking_moment"], loads["driving_torque"], loads["joints"]
    )
    names = ("shaking_force_peak", "shaking_force_rms", "shaking_moment_peak", "shaking_moment_rms")
    out: dict[str, Any] = {k: getattr(q, k) for k in (*names, "torque_fluctuation")}
    out["joint_force_peaks"] = dict(q.joint_force_peaks)
    return out


def _check_finite(loads: dict[str, Any]) -> None:
    arrays = [
        *loads["joints"].values(),
        loads["driving_torque"],
        loads["shaking_force"],
        loads["shaking_moment"],
    ]
    if not all(np.all(np.isfinite(a)) for a in arrays):
        raise CliError("the nominal analysis gave non-finite values (the mechanism does not assemble?)")


def _table(theta_deg: np.ndarray, loads: dict[str, Any]) -> str:
    names = list(loads["joints"])
    header = [
        "theta [deg]",
        *(f"|F_{k}| [N]" for k in names),
        "tau [N m]",
        "Fs_x [N]",
        "Fs_y [N]",
        "Ms [N m]",
    ]
    rows = []
    for i, th in enumerate(theta_deg):
        f = [float(np.hypot(*loads["joints"][k][i])) for k in names]
        rows.append(
            [
                f"{th:.3f}",
                *(f"{v:.5g}" for v in f),
                f"{loads['driving_torque'][i]:.5g}",
                f"{loads['shaking_force'][i, 0]:.5g}",
                f"{loads['shaking_force'][i, 1]:.5g}",
                f"{loads['shaking_moment'][i]:.5g}",
            ]
        )
    return format_table(header, rows)


def _extremes(theta_deg: np.ndarray, loads: dict[str, Any]) -> list[str]:
    out = []
    for k, v in loads["joints"].items():
        mag = np.hypot(v[:, 0], v[:, 1])
        lo, hi = int(np.argmin(mag)), int(np.argmax(mag))
        out.append(
            f"|F_{k}|: min {mag[lo]:.5g} N at {theta_deg[lo]:.3f} deg, max {mag[hi]:.5g} N at "
            f"{theta_deg[hi]:.3f} deg"
        )
    tau = loads["driving_torque"]
    out.append(f"driving torque: min {tau.min():.5g}, max {tau.max():.5g}, mean {tau.mean():.5g} N m")
    bal = balancing_payload(0.0, loads)
    if bal:
        out.append(
            f"balancing: shaking force peak {bal['shaking_force_peak']:.5g} N, RMS {bal['shaking_force_rms']:.5g} "
            f"N; shaking moment peak {bal['shaking_moment_peak']:.5g} N m, RMS {bal['shaking_moment_rms']:.5g} "
            f"N m; torque fluctuation {bal['torque_fluctuation']:.5g} N m"
        )
    return out


def run(args: argparse.Namespace) -> int:
    theta_deg = crank_angles_deg(args.samples)
    sc = scenario_from_args(args)
    loads = nominal_loads(sc, theta_deg)
    _check_finite(loads)
    if args.json:
        print_json(payload(sc.omega, theta_deg, loads))
        return 0
    from ._common import scenario_summary

    info = scenario_summary(sc)
    cws = ", ".join(
        f"{c['body']} {c['mass']:g} kg at ({c['a']:g}, {c['b']:g}) m" for c in info["counterweights"]
    )
    print(
        f"nominal {info['mechanism']} at omega = {sc.omega:g} rad/s, {theta_deg.size} crank angles; "
        f"counterweights: {cws or 'none'}"
    )
    print(
        "F_j: force on joint j's second body from its first (O2: crank from ground, A: coupler from crank, B: "
        "rocker/slider from coupler, O4: rocker from ground); tau: motor torque on the crank; Fs, Ms: force and "
        "moment about O2 on the ground"
    )
    print(_table(theta_deg, loads))
    for line in _extremes(theta_deg, loads):
        print(line)
    return 0
