r"""Contact force laws of the revolute clearance joint (seed eqs. 31-32) and the table that describes them.

Geometry. ``x`` is the offset of the journal centre (coupler big end) from the pin centre (crank pin), ``e`` the
radial clearance. Penetration ``delta = |x| - e`` (contact possible only for ``delta > 0``), normal ``n = x / |x|``,
tangent ``t = (-n_y, n_x)``, penetration rate ``delta_dot = n . x_dot``. The force on the coupler is
``F_c = -F_n n + F_t t`` (the pin pushes the journal back towards centring); the crank pin receives ``-F_c``.

Normal laws (the ``law`` of :class:`clearance_env.params.ContactModel`; ids in :data:`CONTACT_LAWS` are the ones
the compiled kernels branch on):

* ``"kv"`` (:data:`KELVIN_VOIGT`, default) Kelvin-Voigt on the normal penetration::

      F_n = max(0, k delta + c delta_dot)           for delta > 0, else 0

  The force starts at ``c delta_dot > 0`` at impact (the known Kelvin-Voigt jump) and contact ends when
  ``k delta + c delta_dot`` reaches zero, before ``delta`` does (no adhesion).
* ``"kv-eq32"`` (:data:`KELVIN_VOIGT_EQ32`) the seed's eq. (32) literally: a spring on the penetration and a damper
  on the FULL relative velocity of the journal centre (normal and tangential)::

      F_c = -(k delta n + c x_dot)                  for delta > 0, else 0

  The tangential part acts like viscous friction; the normal part may pull (adhesion) while the journal separates
  fast. Contact state is geometric (``delta > 0``).
* ``"ln"`` (:data:`LANKARANI_NIKRAVESH`) Lankarani-Nikravesh: Hertzian exponent with restitution-based
  hysteresis damping::

      F_n = K delta^n (1 + 3 (1 - c_r^2) / 4 * delta_dot / v_impact)   (>= 0), for delta > 0

  ``v_impact`` is the approach speed ``delta_dot`` at the start of the contact (floored at ``V_IMPACT_FLOOR`` so
  that grazing contacts stay finite). Valid for ``c_r`` near 1 (low dissipation): a free impact rebounds at
  ``c_r`` within 2 % for ``c_r >= 0.9``, but at 0.80 for ``c_r = 0.7``.

Default Kelvin-Voigt damping: ``c = 2 zeta sqrt(k m_eff)`` with ``m_eff`` the mean of Haines' ``M0`` over one
revolution (:func:`cycle_mean_inertia`). Potential energy stored in the contact (energy checks): ``k delta^2 / 2``
(KV) and ``K delta^(n+1) / (n + 1)`` (LN).

Friction (any law, off by default). Regularized Coulomb friction on the relative sliding velocity of the contact
points, journal relative to pin::

      v_t = x_dot . t + r_p (phi_dot - omega)          (r_p: pin radius, phi_dot / omega: coupler / crank rates)
      F_t = -mu F_n v_t / sqrt(v_t^2 + v_eps^2)

acting on the coupler at the contact point, so it also exerts the moment ``r_p F_t`` about the journal centre
(and ``-F_c`` with the opposite moment on the pin). ``v_eps`` (``friction_velocity``) regularizes the
discontinuity at ``v_t = 0`` (friction falls below 99 % of ``mu F_n`` only for ``|v_t| < 7 v_eps``). With
``pin_radius = 0`` the joint is Haines' point journal and friction acts on the translational slip only; with a real
pin radius the slip is dominated by the relative rotation of the links and seldom reverses, see the docs.

Switching function. All laws share ``psi`` with ``psi > 0`` exactly when the contact force is active; integrators
locate its zeros as events (contact onset and loss): ``psi = min(delta, delta + (c/k) delta_dot) / e`` (KV),
``delta / e`` (eq. 32), ``min(delta / e, 1 + 3 (1 - c_r^2)/4 delta_dot / v_impact)`` (LN).

Adding a law: one :class:`ContactLaw` entry in :data:`CONTACT_LAWS` (the table lives in the leaf module
:mod:`clearance_env.contact_laws`, re-exported here, so that :mod:`clearance_env.params` can validate law names
without importing this module) and its branches in :func:`contact_force`, :func:`contact_switch` and
:func:`contact_potential` (this module only); the simulators read every property they need (adhesive or not,
linearized stiffness) from the table. The compliant chart supports the laws it has a dimensionless form for and
refuses any other law by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit

from .contact_laws import (
    ADHESIVE,
    CONTACT_LAWS,
    KELVIN_VOIGT,
    KELVIN_VOIGT_EQ32,
    LANKARANI_NIKRAVESH,
    V_IMPACT_FLOOR,
    ContactLaw,
    contact_law,
)

if TYPE_CHECKING:
    from .params import ContactModel, Scenario

__all__ = [
    "ADHESIVE",
    "CONTACT_LAWS",
    "KELVIN_VOIGT",
    "KELVIN_VOIGT_EQ32",
    "LANKARANI_NIKRAVESH",
    "V_IMPACT_FLOOR",
    "ContactLaw",
    "ContactParams",
    "ContactScales",
    "ResolvedContact",
    "contact_force",
    "contact_law",
    "contact_potential",
    "contact_scales",
    "contact_switch",
    "contact_switch_sign",
    "cycle_mean_inertia",
    "kelvin_voigt_normal_force",
    "lankarani_nikravesh_normal_force",
    "resolve_contact",
]


class ContactParams(NamedTuple):
    """Every coefficient of a resolved contact law, as the compiled kernels take them."""

    law: int
    stiffness: float
    """k [N/m] or K [N/m^n]."""
    damping: float
    """c [N s/m] (Kelvin-Voigt laws; 0 for LN)."""
    restitution: float
    exponent: float
    clearance: float
    """e [m]."""
    friction: float
    """mu [-]."""
    friction_velocity: float
    """v_eps [m/s]."""
    pin_radius: float
    """r_p [m]."""


@dataclass(frozen=True)
class ResolvedContact:
    """A contact law with every coefficient numeric (damping resolved from the effective mass)."""

    law: str
    stiffness: float
    """k [N/m] (KV laws) or K [N/m^n] (LN)."""
    damping: float
    """c [N s/m] (KV laws; 0 for LN)."""
    restitution: float
    exponent: float
    clearance: float
    """e [m]."""
    friction: float = 0.0
    """mu [-]."""
    friction_velocity: float = 1e-3
    """v_eps [m/s]."""
    pin_radius: float = 0.0
    """r_p [m]."""

    @property
    def law_id(self) -> int:
        return CONTACT_LAWS[self.law].law_id

    @property
    def spec(self) -> ContactLaw:
        """The table entry of the law."""
        return CONTACT_LAWS[self.law]

    @property
    def params(self) -> ContactParams:
        """The coefficients for the compiled kernels."""
        return ContactParams(
            self.law_id,
            float(self.stiffness),
            float(self.damping),
            float(self.restitution),
            float(self.exponent),
            float(self.clearance),
            float(self.friction),
            float(self.friction_velocity),
            float(self.pin_radius),
        )

    def linearized_stiffness(self, force: float) -> float:
        """dF_n/d delta [N/m] at the static penetration under ``force`` [N] (``k`` for the Kelvin-Voigt laws)."""
        return self.spec.linearized_stiffness(self.stiffness, self.exponent, force)

    def static_penetration(self, force: float) -> float:
        """Penetration [m] at which the elastic part of the law carries ``force`` [N].

        ``F / k`` (Kelvin-Voigt laws), ``(F / K)^(1/n)`` (Lankarani-Nikravesh).
        """
        if self.law_id == LANKARANI_NIKRAVESH:
            return float((max(force, 0.0) / self.stiffness) ** (1.0 / self.exponent))
        return float(force / self.stiffness)


@dataclass(frozen=True)
class ContactScales:
    """Force, length and time scales of the clearance contact that set the integrators' error control."""

    force: float
    """F_ref: mean over one revolution of the nominal bearing force magnitude [N]."""
    penetration: float
    """delta_ref: static penetration of the contact law under F_ref [m]."""
    offset: float
    """d_ref = min(e, delta_ref) [m]: an offset error ``rtol * d_ref`` is a force error ~ rtol F_ref."""
    frequency: float
    """w_c = max(sqrt(k_lin / m_eff), omega) [rad/s], k_lin the law's stiffness linearized at delta_ref."""


def contact_scales(
    scenario: Scenario, contact: ResolvedContact, effective_mass: float, reference_force: float | None = None
) -> ContactScales:
    """Scales of the contact at joint A for error control (see :class:`ContactScales`).

    The contact force depends on the penetration ``delta = |x| - e``, a fraction ``F / (k e)`` of the clearance:
    from about 1 (soft contact, large force) down to 1e-6 (k = 1e11 N/m, e = 5e-4 m, 30 rad/s). An offset error
    measured against ``e`` would be a force error of ``rtol k e``, up to 1e6 times ``rtol F``; measured against
    ``d_ref`` it stays ``~ rtol F_ref``. ``reference_force`` [N]: F_ref if already known (default: computed).
    """
    if reference_force is None:
        from .nominal import mean_bearing_force

        reference_force = mean_bearing_force(scenario)
    force = float(reference_force)
    penetration = contact.static_penetration(force)
    k_lin = contact.linearized_stiffness(force)
    return ContactScales(
        force=force,
        penetration=penetration,
        offset=min(float(scenario.clearance), penetration),
        frequency=max(math.sqrt(k_lin / effective_mass), float(scenario.omega)),
    )


def resolve_contact(
    model: ContactModel, clearance: float, effective_mass: float, pin_radius: float = 0.0
) -> ResolvedContact:
    """Resolve the default damping ``c = 2 zeta sqrt(k m_eff)`` of the Kelvin-Voigt laws.

    Parameters
    ----------
    model : the contact law and its parameters.
    clearance : e [m], > 0.
    effective_mass : m_eff [kg], > 0; normally :func:`cycle_mean_inertia` of the scenario.
    pin_radius : r_p [m], >= 0 (enters the friction only).
    """
    if not (math.isfinite(effective_mass) and effective_mass > 0.0):
        raise ValueError(f"effective_mass = {effective_mass!r} must be finite and > 0 [kg]")
    if not (math.isfinite(clearance) and clearance > 0.0):
        raise ValueError(f"clearance = {clearance!r} must be finite and > 0 [m]")
    spec = contact_law(model.law)
    if not spec.damping_from_ratio:
        damping = 0.0
    elif model.damping is not None:
        damping = float(model.damping)
    else:
        damping = 2.0 * model.damping_ratio * math.sqrt(model.stiffness * effective_mass)
    return ResolvedContact(
        model.law,
        float(model.stiffness),
        damping,
        model.restitution,
        model.exponent,
        float(clearance),
        float(model.friction),
        float(model.friction_velocity),
        float(pin_radius),
    )


def cycle_mean_inertia(scenario: Scenario, n_angles: int = 360) -> float:
    """Mean over one revolution of Haines' M0 [kg] at the scenario's clearance joint: the default effective mass
    of the contact damping. The slider-crank at A with its one coupler counterweight keeps today's closed form
    (:func:`clearance_env.nominal.generalized_inertia`); any other joint, mechanism or set of counterweights takes
    :func:`clearance_env.mechanism.analysis.joint_inertia`."""
    from .nominal import generalized_inertia, mohr_circle
    from .params import SliderCrank

    th = np.linspace(0.0, 2.0 * np.pi, n_angles, endpoint=False)
    joint = getattr(scenario.joint, "name", "A")
    extra = getattr(scenario, "extra_counterweights", ())
    if isinstance(scenario.mechanism, SliderCrank) and joint == "A" and not extra:
        if getattr(scenario.counterweight, "body", "coupler") == "coupler":
            return float(np.mean(mohr_circle(generalized_inertia(scenario, th)).centre))
    from .mechanism.analysis import joint_inertia

    m = joint_inertia(scenario.mechanism, scenario.counterweights, joint, th)
    return float(np.mean(mohr_circle(m).centre))


@njit(cache=True)
def kelvin_voigt_normal_force(delta: float, delta_dot: float, k: float, c: float) -> float:
    """Kelvin-Voigt normal force ``max(0, k delta + c delta_dot)`` for ``delta > 0``, else 0 [N]."""
    if delta <= 0.0:
        return 0.0
    f = k * delta + c * delta_dot
    return f if f > 0.0 else 0.0


@njit(cache=True)
def lankarani_nikravesh_normal_force(
    delta: float, delta_dot: float, k: float, n: float, restitution: float, v_impact: float
) -> float:
    """Lankarani-Nikravesh normal force [N] (0 for ``delta <= 0``; never negative)."""
    if delta <= 0.0:
        return 0.0
    v0 = v_impact if v_impact > V_IMPACT_FLOOR else V_IMPACT_FLOOR
    f = k * delta**n * (1.0 + 0.75 * (1.0 - restitution * restitution) * delta_dot / v0)
    return f if f > 0.0 else 0.0


@njit(cache=True)
def contact_switch(delta: float, delta_dot: float, cp: ContactParams, v_impact: float) -> float:
    """Switching function ``psi``: > 0 exactly when the contact force is active."""
    e = cp.clearance
    if cp.law == KELVIN_VOIGT:
        a = delta / e
        b = (delta + (cp.damping / cp.stiffness) * delta_dot) / e
        return a if a < b else b
    if cp.law == KELVIN_VOIGT_EQ32:
        return delta / e
    v0 = v_impact if v_impact > V_IMPACT_FLOOR else V_IMPACT_FLOOR
    a = delta / e
    b = 1.0 + 0.75 * (1.0 - cp.restitution * cp.restitution) * delta_dot / v0
    return a if a < b else b


@njit(cache=True)
def contact_switch_sign(delta: float, delta_dot: float, cp: ContactParams, v_impact: float) -> float:
    """A function with the sign of :func:`contact_switch` (and its NaNs) without its divisions by the clearance,
    for the integrators' check of a mode switch at a step's points (the zero itself is located on ``psi``).

    ``psi`` is the smaller of terms each divided by ``e > 0`` (or not divided, the LN law's second); the smaller of
    the undivided terms, taken with the same comparison, is positive exactly when ``psi`` is.
    """
    if cp.law == KELVIN_VOIGT:
        a = delta
        b = delta + (cp.damping / cp.stiffness) * delta_dot
        return a if a < b else b
    if cp.law == KELVIN_VOIGT_EQ32:
        return delta
    v0 = v_impact if v_impact > V_IMPACT_FLOOR else V_IMPACT_FLOOR
    a = delta
    b = 1.0 + 0.75 * (1.0 - cp.restitution * cp.restitution) * delta_dot / v0
    return a if a < b else b


@njit(cache=True)
def contact_force(
    x0: float,
    x1: float,
    xd0: float,
    xd1: float,
    cp: ContactParams,
    v_impact: float,
    active: bool,
    rotation_slip: float,
) -> tuple[float, float, float, float]:
    """Contact force on the coupler ``(F_x, F_y)``, its normal magnitude ``F_n`` and tangential ``F_t`` [N].

    ``x`` journal offset from the pin [m], ``x_dot`` its rate [m/s], ``rotation_slip = r_p (phi_dot - omega)``
    [m/s] the sliding velocity of the links' relative rotation (0 without friction). With ``active`` the smooth
    law is evaluated without the ``delta > 0`` / ``F_n > 0`` cut-offs (the integrator's mode decides contact, so
    the force is smooth within a step); otherwise the force is zero. ``F_t`` acts along ``t = (-n_y, n_x)``; its
    moment about the journal centre is ``r_p F_t``.
    """
    if not active:
        return 0.0, 0.0, 0.0, 0.0
    d = math.sqrt(x0 * x0 + x1 * x1)
    if d == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    n0, n1 = x0 / d, x1 / d
    delta = d - cp.clearance
    delta_dot = n0 * xd0 + n1 * xd1
    if cp.law == KELVIN_VOIGT:
        fn = cp.stiffness * delta + cp.damping * delta_dot
        fx, fy = -fn * n0, -fn * n1
    elif cp.law == KELVIN_VOIGT_EQ32:
        fs = cp.stiffness * delta
        fx = -(fs * n0 + cp.damping * xd0)
        fy = -(fs * n1 + cp.damping * xd1)
        fn = -(fx * n0 + fy * n1)
    else:
        v0 = v_impact if v_impact > V_IMPACT_FLOOR else V_IMPACT_FLOOR
        sgn = 1.0 if delta >= 0.0 else -1.0
        fn = (
            cp.stiffness
            * sgn
            * abs(delta) ** cp.exponent
            * (1.0 + 0.75 * (1.0 - cp.restitution * cp.restitution) * delta_dot / v0)
        )
        fx, fy = -fn * n0, -fn * n1
    ft = 0.0
    if cp.friction > 0.0:
        vt = -n1 * xd0 + n0 * xd1 + rotation_slip
        fp = fn if fn > 0.0 else 0.0
        ft = -cp.friction * fp * vt / math.sqrt(vt * vt + cp.friction_velocity * cp.friction_velocity)
        fx -= ft * n1
        fy += ft * n0
    return fx, fy, fn, ft


@njit(cache=True)
def contact_potential(delta: float, cp: ContactParams) -> float:
    """Elastic energy stored in the contact [J] (``k delta^2/2`` or ``K delta^(n+1)/(n+1)``)."""
    if delta <= 0.0:
        return 0.0
    if cp.law == LANKARANI_NIKRAVESH:
        return cp.stiffness * delta ** (cp.exponent + 1.0) / (cp.exponent + 1.0)
    return 0.5 * cp.stiffness * delta * delta
