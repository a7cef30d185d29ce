"""``clearance-env simulate``: clearance-joint dynamics with any registered simulator (rigid or flexible links)."""

from __future__ import annotations

import argparse
import csv
import math
from dataclasses import asdict
from pathlib import Path

import numpy as np

from .._io import atomic_outputs, check_output_path
from ..simulation.convergence import convergence_check
from ..simulation.grid import MAX_OUTPUT_SAMPLES, _sci, check_run_arguments
from ..simulation.registry import get_simulator, simulator_names
from ..simulation.result import SimulationResult
from ._common import (
    CliError,
    add_clearance_joints_option,
    add_contact_options,
    add_scenario_options,
    add_simulator_options,
    check_model_supports,
    contact_scenario,
    print_json,
    scenario_summary,
    simulator_settings,
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "simulate",
        help="simulate the mechanism with the clearance joint",
        description="Simulate the clearance joint from the centred start; statistics over the steady revolutions "
        "(the first is discarded). A run that fails numerically prints its status and message, no statistics, "
        "and exits with status 1.",
    )
    p.add_argument(
        "--model", choices=simulator_names(), default="rigid", help="link model / simulator (default: rigid)"
    )
    add_scenario_options(p)
    add_clearance_joints_option(p)
    g = p.add_argument_group("simulation")
    g.add_argument(
        "--revolutions",
        type=float,
        default=4.0,
        metavar="N",
        help="crank revolutions, >= 2: the first is discarded, the rest is the steady window (default 4); for a "
        "relative standard error r of the mean loss count run (0.6 / r)^2 steady revolutions (36 for 10 %%)",
    )
    g.add_argument(
        "--samples-per-revolution",
        type=int,
        metavar="S",
        help="uniform output samples per revolution for --csv, --plot and the deflection extremes, in "
        f"[8, 100000] (default {DEFAULT_SAMPLES}, fewer on long runs: at most {_sci(MAX_DEFAULT_SAMPLES)} samples "
        "in all); the contact statistics are event-located and do not depend on it",
    )
    g.add_argument(
        "--no-convergence-check",
        action="store_true",
        help="when contact is lost, do not rerun at rtol/10 to flag a chaotic count (the check costs one more run)",
    )
    add_contact_options(g)
    add_simulator_options(p)
    o = p.add_argument_group("output")
    o.add_argument("--json", action="store_true", help="print one JSON object")
    o.add_argument(
        "--csv",
        type=Path,
        metavar="PATH",
        help="write the sampled time history as CSV (with several clearance joints: the worst joint's)",
    )
    o.add_argument(
        "--plot",
        type=Path,
        metavar="PATH",
        help="write contact-force figures (.png, .pdf, .svg): at each clearance joint, the worst first, against "
        "its nominal reaction and flypasts",
    )
    o.add_argument(
        "--quiet", action="store_true", help="no progress bar (shown on stderr for runs longer than 2 s)"
    )
    p.set_defaults(func=run)


DEFAULT_SAMPLES = 3600
"""Output samples per revolution when --samples-per-revolution is not given (short runs)."""
MAX_DEFAULT_SAMPLES = 1e6
"""Total output samples of a run when --samples-per-revolution is not given (long runs: fewer per revolution)."""


def samples_per_revolution(revolutions: float, given: int | None) -> int:
    """The run's output samples per revolution: ``given`` (checked), else :data:`DEFAULT_SAMPLES` lowered so
    that the run holds at most :data:`MAX_DEFAULT_SAMPLES` samples (at least 8 per revolution)."""
    if given is None:
        return max(8, min(DEFAULT_SAMPLES, math.floor(MAX_DEFAULT_SAMPLES / revolutions)))
    if not 8 <= given <= 100_000:
        raise CliError(f"--samples-per-revolution = {given} must lie in [8, 100000]")
    if revolutions * given > MAX_OUTPUT_SAMPLES:
        raise CliError(
            f"--revolutions {revolutions:g} x --samples-per-revolution {given} = {revolutions * given:.3g} output "
            f"samples exceeds {_sci(MAX_OUTPUT_SAMPLES)}: lower --samples-per-revolution"
        )
    return given


def summary(res: SimulationResult) -> dict[str, object]:
    """The JSON summary of a run: status, statistics (only when it succeeded), cost, scenario."""
    data: dict[str, object] = {
        "model": res.model,
        "success": res.success,
        "status": res.status,
        "message": res.message,
        "nfev": res.nfev,
        "nsteps": res.nsteps,
        "wall_time_s": res.extras["wall_time_s"],
    }
    several = len(res.joint_statistics) > 1
    if res.success:
        data.update(res.statistics.as_dict())
        data["joints"] = {name: st.as_dict() for name, st in res.joint_statistics.items()}
        data["worst_joint"] = res.joint
    if res.success and not several:
        steady = res.steady
        if "midspan_deflection" in res.extras:
            defl = res.extras["midspan_deflection"][steady]
            data["midspan_deflection_min"] = float(defl.min()) if defl.size else None
            data["midspan_deflection_max"] = float(defl.max()) if defl.size else None
        for name, defl_b in res.extras.get("midspan_deflections", {}).items():  # every link of a linkage
            d_b = defl_b[steady]
            data[f"midspan_deflection_{name}_min"] = float(d_b.min()) if d_b.size else None
            data[f"midspan_deflection_{name}_max"] = float(d_b.max()) if d_b.size else None
        if "flexible_links" in res.extras:
            data["flexible_links"] = list(res.extras["flexible_links"])
        if "first_bending_frequency" in res.extras:
            data["first_bending_frequency"] = res.extras["first_bending_frequency"]
    contact = res.extras["contact"]
    data["contact"] = {
        "law": contact.law,
        "stiffness": contact.stiffness,
        "damping": contact.damping,
        "restitution": contact.restitution if contact.law == "ln" else None,
        "friction": contact.friction,
        "pin_radius": contact.pin_radius,
    }
    return data


def write_csv(path: Path, res: SimulationResult) -> None:
    """The sampled history of ``res`` as CSV: its clearance joint's (with several, the worst joint's:
    ``res.joint``); ``slider_force_N`` empty where the run has no slider guide force (a mechanism without that
    slider, or a rigid run with several clearance joints of which B is not one)."""
    try:
        slider = res.slider_force
    except ValueError:  # not sampled by this run
        slider = None
    slider_column = [""] * res.t.size if slider is None else slider
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(
            [
                "t_s",
                "crank_angle_deg",
                "Fx_N",
                "Fy_N",
                "Fn_N",
                "penetration_m",
                "in_contact",
                "driving_torque_Nm",
                "slider_force_N",
            ]
        )
        for row in zip(
            res.t,
            res.crank_angle_deg,
            res.contact_force[:, 0],
            res.contact_force[:, 1],
            res.normal_force,
            res.penetration,
            res.in_contact.astype(int),
            res.driving_torque,
            slider_column,
            strict=True,
        ):
            w.writerow([f"{v:.9g}" if isinstance(v, float | np.floating) else v for v in row])


def run(args: argparse.Namespace) -> int:
    outputs = []
    if args.csv is not None:
        outputs.append(check_output_path(args.csv, (".csv",)))
    if args.plot is not None:
        outputs.append(check_output_path(args.plot, (".png", ".pdf", ".svg")))
    if args.plot is not None:
        from ..render import require_matplotlib

        require_matplotlib()  # fail now, not after the simulation
    try:
        check_run_arguments(args.revolutions, 1.0, 8)
    except ValueError as exc:
        raise CliError(f"--revolutions: {exc}") from None
    n_per = samples_per_revolution(args.revolutions, args.samples_per_revolution)
    sc = contact_scenario(args)
    check_model_supports(sc, args.model, linkages=True)
    sim = get_simulator(args.model)
    kwargs = simulator_settings(args, sim)
    kwargs.update(samples_per_revolution=n_per, progress=not args.quiet)
    res = sim.simulate(sc, revolutions=args.revolutions, **kwargs)
    data = summary(res)
    check = None
    if res.success and res.statistics.contact_lost and not args.no_convergence_check:
        check = convergence_check(res, sc, args.model, revolutions=args.revolutions, **kwargs)
        data.update(check.as_dict())
    elif res.success:
        data["chaotic"] = False if not res.statistics.contact_lost else None
    data.update(
        design={"m": sc.counterweight.mass, "a": sc.counterweight.a, "b": sc.counterweight.b},
        omega=sc.omega,
        clearance=sc.clearance,
    )
    data.update(scenario_summary(sc))
    if sim.settings_argument is not None:
        settings = kwargs.get(sim.settings_argument) or sim.settings_class()()  # type: ignore[misc]
        data["settings"] = asdict(settings)
    if res.success and outputs:
        with atomic_outputs(*outputs) as temps:
            tmp = dict(zip(outputs, temps, strict=True))
            if args.csv is not None:
                write_csv(tmp[outputs[0]], res)
            if args.plot is not None:
                from ..render import plot_contact_force

                joint = kwargs.get(sim.settings_argument or "", None)
                ideal = joint is not None and not getattr(joint, "clearance", True)
                label = f"{res.model} links, " + ("ideal joint" if ideal else f"clearance {sc.clearance:g} m")
                # one row per clearance joint, the worst (the top-level statistics') first
                joints = (res.joint, *(n for n in sc.clearance_joint_names if n != res.joint))
                plot_contact_force(
                    sc,
                    {label: res},
                    tmp[outputs[-1]],
                    fmt=args.plot.suffix.lstrip(".").lower(),
                    joints=joints,
                )
    if args.json:
        print_json(data)
    elif not res.success:
        print(f"{res.model} model: the run failed: {res.message} (status {res.status}); no statistics")
    else:
        st = res.statistics
        print(f"{res.model} model: {res.message} ({res.nsteps} steps, {data['wall_time_s']:.3f} s)")
        stderr = st.loss_events_per_rev_stderr
        print(
            f"  contact-loss events per revolution: {st.loss_events_per_rev:.3g}"
            + (
                f" +- {stderr:.2g} (standard error over {len(st.losses_per_revolution)} revolutions)"
                if st.contact_lost and stderr is not None
                else ""
            )
            + (f" (first at {st.first_loss_crank_angle_deg:.1f} deg)" if st.contact_lost else "")
        )
        if check is not None:
            print(
                f"  at rtol/10: {check.loss_events_per_rev_tight:.3g} losses/rev -> "
                + (
                    "CHAOTIC: the count depends on the tolerance; report a long-run mean (--revolutions)"
                    if check.chaotic
                    else "the count is converged"
                )
            )
        print(f"  free-flight fraction: {st.free_flight_fraction:.4g}")
        print(
            f"  contact force min / max: {st.min_contact_force:.4g} / {st.max_contact_force:.4g} N; "
            f"peak impact {st.peak_impact_force:.4g} N"
        )
        print(
            f"  contact margin: {st.contact_margin:+.4g} (min force / mean nominal force {st.reference_force:.4g} N "
            "when kept; minus the free-flight fraction when lost)"
        )
    return 0 if res.success else 1
