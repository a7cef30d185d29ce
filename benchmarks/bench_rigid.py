"""Rigid clearance model, 4 revolutions at 100 rad/s (converged settings).

Floors: a run <= 0.1 s; on the original design at the default 3600 samples a revolution, ``simulate_rigid``
<= 9 ms and within 20 % of its compiled kernel (the same integrator call with the same output grid, timed
alternately with it, so the ratio holds under any load: everything outside the kernel, i.e. the setup, the
statistics and the result assembly, costs at most a fifth of it). The kernel samples the state, the contact
mode and the impact velocity; the sampled contact forces are evaluated when first read (the row "... sampled
contact forces read" times a call that reads them, against the call alone). The four-bar of ``examples/four_bar.toml``
(clearance at A, 50 um, Kelvin-Voigt 1e8 N/m, zeta 0.1) costs at most twice the slider-crank's run (a ratio
timed alternately with it). The general kernel (kind 0) is reported against the slider-crank's closed form on
the same run (a ratio), and on the four-bar with its clearance at B (no closed form there).
"""

from __future__ import annotations

from dataclasses import replace

from clearance_env.params import Counterweight, FourBar, preset
from clearance_env.rigid import IntegratorOptions, _integrate, _setup, simulate_rigid, simulate_rigid_batch
from clearance_env.simulation.grid import run_grid

from .harness import Case


def _kernel(scenario, samples_per_revolution: int = 3600):  # type: ignore[no-untyped-def]
    """The compiled integrator of one ``simulate_rigid`` call, with the call's own inputs built once."""
    options = IntegratorOptions()
    grid = run_grid(scenario.omega, 4, 1, samples_per_revolution, options.event_capacity(4))
    cm, contact, run, _, _ = _setup(scenario, options, grid.period, grid.t_end, grid.t_start, None)
    return lambda: _integrate(cm, contact.params, run, grid.t_out, grid.log_t, grid.log_kind)


def cases() -> list[Case]:
    orig = preset("paper")
    kept = orig.with_design(0.1605, -0.1177, -0.0542)
    four_bar = replace(orig, mechanism=FourBar(), counterweight=Counterweight(0.0, 0.0, 0.0))
    four_bar_b = replace(four_bar, joint=replace(four_bar.joint, name="B"))
    return [
        Case(
            "rigid kernel alone, 4 rev @100 rad/s, original, 3600/rev",
            _kernel(orig),
            floor=None,
            repeat=20,
        ),
        Case(
            "rigid statistics only (simulate_rigid_batch of 1), original",
            lambda: simulate_rigid_batch([orig]),
            floor=None,
            repeat=20,
        ),
        Case(
            "simulate_rigid, 4 rev @100 rad/s, original, 3600/rev",
            lambda: simulate_rigid(orig, revolutions=4),
            floor=0.009,
            repeat=20,
            reference=_kernel(orig),
            ratio_floor=1.2,
        ),
        Case(
            "simulate_rigid and its sampled contact forces read, 3600/rev",
            lambda: simulate_rigid(orig, revolutions=4).normal_force,
            floor=None,
            repeat=20,
            reference=lambda: simulate_rigid(orig, revolutions=4),
        ),
        Case(
            "simulate_rigid, 4 rev @100 rad/s, original, 360/rev",
            lambda: simulate_rigid(orig, revolutions=4, samples_per_revolution=360),
            floor=None,
            repeat=20,
            reference=_kernel(orig, 360),
        ),
        Case(
            "rigid clearance sim, 4 rev @100 rad/s, margin-1.4 (keeps contact)",
            lambda: simulate_rigid(kept, revolutions=4),
            floor=0.1,
            repeat=20,
        ),
        Case(
            "rigid four-bar clearance at A, 4 rev @100 rad/s, 3600/rev (ratio: slider-crank's run)",
            lambda: simulate_rigid(four_bar, revolutions=4),
            floor=None,
            repeat=20,
            reference=lambda: simulate_rigid(orig, revolutions=4),
            ratio_floor=2.0,
        ),
        Case(
            "rigid general kernel (kind 0), slider-crank at A, 4 rev @100 rad/s (ratio: closed form)",
            lambda: simulate_rigid(orig, revolutions=4, closed_form=False),
            floor=None,
            repeat=10,
            reference=lambda: simulate_rigid(orig, revolutions=4),
        ),
        Case(
            "rigid general kernel (kind 0), four-bar at B, 4 rev @100 rad/s",
            lambda: simulate_rigid(four_bar_b, revolutions=4),
            floor=None,
            repeat=10,
        ),
        Case(
            "rigid clearance sim, 4 rev @100 rad/s, k=1e10 N/m",
            lambda: simulate_rigid(orig.with_contact(stiffness=1e10), revolutions=4),
            floor=None,
            repeat=10,
        ),
    ]
