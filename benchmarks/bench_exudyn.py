"""Exudyn ratios: the peer models of ``validation/`` timed in the same process as clearance_env's simulators.

Three pairs, each the same physical run in both codes, 4 revolutions from the centred start (the slider-crank
pairs: original design, preset ``paper``, 100 rad/s, e = 50 um, k = 1e8 N/m):

* rigid clearance: :func:`validation.exudyn_rigid.run_exudyn` (rigid bodies, Kelvin-Voigt connector,
  generalized-alpha, fixed step ``RIGID_STEP``) against :func:`clearance_env.rigid.simulate_rigid` (defaults);
* four-bar rigid clearance (``examples/four_bar.toml``, 100 rad/s, e = 50 um, no counterweight, k = 1e8 N/m
  with the same explicit c in both codes): :func:`validation.exudyn_four_bar.run_exudyn` (fixed step
  ``RIGID_STEP``) against :func:`clearance_env.rigid.simulate_rigid` on ``Scenario(mechanism=FourBar(...))``;
* flexible links + clearance: :func:`validation.exudyn_flexible.run_exudyn` (ANCF coupler, 8 elements, and
  ANCF crank, 4 elements; fixed step ``FLEXIBLE_STEP``) against
  :func:`clearance_env.flexible.simulate_flexible` (defaults: both links flexible, 2 + 4 quintic elements).

Each Exudyn row's name states its accuracy: the RMS difference of ``|F|`` at A from the clearance_env run over
the last 3 revolutions, relative to its RMS, measured once when the cases are built (the validation reports,
``docs/validation.md``, give the convergence of both codes). The table's ratio lines divide the medians
(Exudyn / clearance_env). No floor: the ratio is reported, the floors live on the clearance_env rows of
``bench_rigid`` and ``bench_flexible``.

Needs the ``validate`` extra (Exudyn). Without it the module prints why and contributes no row; that is not an
error of the benchmark run.
"""

from __future__ import annotations

import importlib.util
import math
import sys

import numpy as np

from clearance_env.flexible import simulate_flexible
from clearance_env.params import Counterweight, preset
from clearance_env.rigid import simulate_rigid

from .harness import Case

RIGID_STEP = 4e-6
"""Exudyn step of the rigid peer [s] (1.07 N RMS from clearance-env in results/exudyn_rigid_comparison.md)."""
FLEXIBLE_STEP = 2e-6
"""Exudyn step of the flexible peer [s] (0.03 N RMS from h = 5e-7 s: results/exudyn_flexible_comparison)."""
REVOLUTIONS = 4.0


def _relative_rms(
    t_ref: np.ndarray, f_ref: np.ndarray, t: np.ndarray, f: np.ndarray, t_start: float
) -> float:
    """RMS of the |F| difference relative to the RMS of the clearance_env trace, over t >= t_start."""
    from validation.common import trace_difference

    return trace_difference(t_ref, f_ref, t, f, t_start)[2]


def cases() -> list[Case]:
    if importlib.util.find_spec("exudyn") is None:
        print(
            "  bench_exudyn skipped: Exudyn is not installed "
            "(optional extra 'validate': pip install -e '.[validate]')",
            file=sys.stderr,
        )
        return []
    from validation import exudyn_flexible, exudyn_four_bar, exudyn_rigid

    sc = preset("paper")
    t_start = 1.0 * 2.0 * math.pi / sc.omega
    period_samples = 3600

    # rigid pair
    rigid_settings = exudyn_rigid.ExudynSettings(RIGID_STEP)
    ex = exudyn_rigid.run_exudyn(sc, rigid_settings, REVOLUTIONS, t_start)
    pk = simulate_rigid(sc, revolutions=REVOLUTIONS, samples_per_revolution=period_samples)
    rigid_rel = _relative_rms(pk.t, pk.normal_force, ex.t, ex.normal_force, t_start)

    # four-bar rigid pair
    fb = exudyn_four_bar.default_cases(exudyn_four_bar.EXAMPLE, sc.omega, [5e-5], [Counterweight()])[0]
    fb_scenario = exudyn_four_bar.package_scenario(fb)
    fb_t_start = 1.0 * fb.period

    def fb_exudyn() -> object:
        return exudyn_four_bar.run_exudyn(
            fb.data, fb.counterweight, fb.omega, fb.contact, rigid_settings, REVOLUTIONS, fb_t_start
        )

    fbx = fb_exudyn()
    fbp = simulate_rigid(fb_scenario, revolutions=REVOLUTIONS, samples_per_revolution=period_samples)
    fb_rel = _relative_rms(fbp.t, fbp.normal_force, fbx.t, fbx.normal_force, fb_t_start)

    # flexible pair
    beta, _ = exudyn_flexible.package_damping(sc, exudyn_flexible.STEEL_E, exudyn_flexible.DAMPING_RATIO)
    flex_settings = exudyn_flexible.FlexSettings(FLEXIBLE_STEP, elements=8, crank_elements=4, clearance=True)
    fx = exudyn_flexible.run_exudyn(sc, flex_settings, REVOLUTIONS, t_start, beta)
    fp = simulate_flexible(sc, revolutions=REVOLUTIONS, samples_per_revolution=period_samples)
    flex_rel = _relative_rms(fp.t, fp.normal_force, fx.t, fx.normal_force, t_start)

    rigid_pkg = "simulate_rigid, 4 rev @100 rad/s, original (Exudyn pair)"
    fb_pkg = "simulate_rigid, four-bar, 4 rev @100 rad/s, 50 um (Exudyn pair)"
    flex_pkg = "simulate_flexible, 4 rev @100 rad/s, original (Exudyn pair)"
    return [
        Case(
            f"Exudyn rigid peer, h = {RIGID_STEP:g} s, same run (RMS dF {100 * rigid_rel:.2f} %)",
            lambda: exudyn_rigid.run_exudyn(sc, rigid_settings, REVOLUTIONS, t_start),
            repeat=3,
            unit="s",
            baseline=rigid_pkg,
        ),
        Case(rigid_pkg, lambda: simulate_rigid(sc, revolutions=REVOLUTIONS), repeat=20, unit="ms"),
        Case(
            f"Exudyn four-bar rigid peer, h = {RIGID_STEP:g} s, same run (RMS dF {100 * fb_rel:.2f} %)",
            fb_exudyn,
            repeat=3,
            unit="s",
            baseline=fb_pkg,
        ),
        Case(fb_pkg, lambda: simulate_rigid(fb_scenario, revolutions=REVOLUTIONS), repeat=20, unit="ms"),
        Case(
            f"Exudyn flexible peer (ANCF 8 + 4 el.), h = {FLEXIBLE_STEP:g} s, same run "
            f"(RMS dF {100 * flex_rel:.2f} %)",
            lambda: exudyn_flexible.run_exudyn(sc, flex_settings, REVOLUTIONS, t_start, beta),
            repeat=3,
            unit="s",
            baseline=flex_pkg,
        ),
        Case(flex_pkg, lambda: simulate_flexible(sc, revolutions=REVOLUTIONS), repeat=7, unit="s"),
    ]
