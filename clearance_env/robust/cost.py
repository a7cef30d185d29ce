r"""What simulating an operating envelope costs, known before any simulation (docs: design-cli).

The step of the clearance integrators is set by the contact, not by the crank: away from impacts they
resolve the contact's oscillation, of linearized frequency ``w_c`` (:func:`clearance_env.contact.
contact_scales`), which does not slow down with the crank. One crank revolution ``T = 2 pi / omega``
therefore takes about

    n_rev = max(1 / max_step_fraction, c w_c T)        accepted steps,

with ``c`` the steps per radian of the contact's oscillation, measured on the reference scenario from 1 to
100 rad/s (:data:`STEPS_PER_CONTACT_RADIAN`: 2.6 rigid, 3.5 flexible; ``tests/robust/test_cost.py`` checks
the estimate against runs). The cost grows like ``1 / omega``: the reference's flexible model takes about
4100 steps per revolution at 100 rad/s and 3.3e5 at 1 rad/s (counted; estimated 3250 and 3.25e5), and would
take 3.25e9 at 1e-4 rad/s. :func:`check_envelope_cost` refuses an
envelope one of whose simulations would exceed :data:`MAX_SIMULATION_STEPS`, naming the speed at which it
would not.
"""

from __future__ import annotations

import math

from ..contact import contact_scales, cycle_mean_inertia, resolve_contact
from ..haines._mechanism import mean_joint_load
from ..params import Scenario
from .envelope import EnvelopePoint, OperatingEnvelope, envelope_points

__all__ = [
    "MAX_SIMULATION_STEPS",
    "STEPS_PER_CONTACT_RADIAN",
    "check_envelope_cost",
    "costliest_point",
    "simulation_steps",
]

STEPS_PER_CONTACT_RADIAN = {"rigid": 2.6, "flexible": 3.5}
"""Accepted steps per radian of the contact's oscillation (reference scenario, 1-100 rad/s)."""
_MIN_STEPS_PER_REVOLUTION = {"rigid": 1000.0, "flexible": 2000.0}  # 1 / max_step_fraction of the defaults
MAX_SIMULATION_STEPS = 2e6
"""Largest estimated accepted-step count of one simulation of a design run (about 2 minutes of the flexible
model, 10 s of the rigid one, on one core; the reference's 6-revolution verification takes 2.5e4)."""


def simulation_steps(scenario: Scenario, simulator: str, revolutions: float) -> float:
    """Estimated accepted steps of a ``simulator`` run of ``revolutions`` revolutions of ``scenario``."""
    if simulator not in STEPS_PER_CONTACT_RADIAN:
        raise ValueError(f"simulator = {simulator!r} must be one of {sorted(STEPS_PER_CONTACT_RADIAN)}")
    m_eff = cycle_mean_inertia(scenario)
    contact = resolve_contact(scenario.joint.contact, scenario.clearance, m_eff, scenario.joint.pin_radius)
    w_c = contact_scales(scenario, contact, m_eff, mean_joint_load(scenario)).frequency
    radians = w_c * 2.0 * math.pi / scenario.omega
    per_revolution = max(_MIN_STEPS_PER_REVOLUTION[simulator], STEPS_PER_CONTACT_RADIAN[simulator] * radians)
    return float(revolutions) * per_revolution


def costliest_point(
    envelope: OperatingEnvelope, base: Scenario, simulator: str, revolutions: float
) -> tuple[EnvelopePoint, float]:
    """The corner (or centre) of ``envelope`` whose simulation costs most, and its estimated steps."""
    costs = [
        (simulation_steps(envelope.scenario_at(base, p), simulator, revolutions), i, p)
        for i, p in enumerate(envelope_points(envelope))
    ]
    steps, _, point = max(costs)
    return point, steps


def check_envelope_cost(
    envelope: OperatingEnvelope,
    base: Scenario,
    simulator: str,
    revolutions: float,
    limit: float = MAX_SIMULATION_STEPS,
) -> tuple[EnvelopePoint, float]:
    """:func:`costliest_point`, or a ``ValueError`` naming ``[operating] omega`` when it exceeds ``limit``.

    The message gives the estimated steps, the contact frequency that sets them and the lowest crank speed
    whose simulation stays within ``limit`` (the cost is ``~ 1 / omega``).
    """
    point, steps = costliest_point(envelope, base, simulator, revolutions)
    if steps <= limit:
        return point, steps
    omega_min = point.omega * steps / limit
    raise ValueError(
        f"[operating] omega = {list(envelope.omega)!r} rad/s: a {simulator} simulation of {revolutions:g} "
        f"revolutions at omega = {point.omega:g} rad/s (k = {point.stiffness:g}) takes about {steps:.2g} steps "
        f"(the contact's oscillation, not the crank, sets the step: the cost grows like 1/omega), more than "
        f"{limit:,.0f}; raise the low end of omega to at least {omega_min:.3g} rad/s"
    )
