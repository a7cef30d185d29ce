r"""Haines' flypast problem with a COMPLIANT contact: equations, compiled solver, threshold h1*.

Scales and equation
-------------------
The scales are those of the rigid problem (:mod:`clearance_env.haines.flypast`,
:mod:`clearance_env.haines.hparams`): length ``e`` (radial clearance), time ``T = (e M0 / Rdot_v*)^(1/3)``,
force ``F0 = Rdot_v* T = e M0 / T^2``. In the ``(u, v)`` frame of the flypast the nominal bearing force is
``r(tau) = (h1, tau)`` (``tau = t / T``) and the generalized inertia ``m = M_A / M0 = I + eps [[cos h2,
sin h2], [sin h2, -cos h2]]`` (``eps = h3``), both frozen at the flypast. With the journal offset written
as ``x = -e y`` (so that the journal is pressed along ``+r`` with ``y`` near ``r / |r|``), the relative
motion ``M_A x'' = F_c - R(t)`` of :mod:`clearance_env.rigid` (eq. 4.1 with ``M_A``, ``h`` frozen) becomes,
with ``y`` now free in the plane::

    m y'' = r(tau) + f(y, y'),       rho = |y|,  y_hat = y / rho,  d = rho - 1,  d' = y_hat . y'

where the contact force on the journal ``f`` (units ``F0``) is one of the laws of
:mod:`clearance_env.contact` made dimensionless (``delta = e d``, ``delta_dot = (e / T) d'``):

* ``"kv"`` (Kelvin-Voigt on the normal penetration)::

      f = -N y_hat,   N = Pi^2 d + 2 zeta Pi d'     while in contact

  ``Pi^2 = k e / F0 = (k / M0) T^2``, i.e. ``Pi = sqrt(k / M0) T`` (contact natural frequency times the
  flypast time scale), and ``zeta`` is the damping ratio on the LOCAL ``M0``: ``c e / (T F0) = c T / M0
  = 2 zeta Pi`` with ``zeta = c / (2 sqrt(k M0))``. The simulator's default ``c = 2 zeta_sim sqrt(k
  m_eff)`` (``m_eff`` the cycle-mean ``M0``) gives ``zeta = zeta_sim sqrt(m_eff / M0)``.
* ``"kv-eq32"`` (the seed's eq. 32 literally: the damper acts on the full relative velocity)::

      f = -(Pi^2 d y_hat + 2 zeta Pi y')                while d > 0 (geometric contact state)

* ``"ln"`` (Lankarani-Nikravesh, ``F_n = K delta^n (1 + 3 (1 - c_r^2)/4 delta_dot / delta_dot^-)``)::

      f = -N y_hat,   N = Pi^2 d^n (1 + beta d' / v_imp),   beta = 3 (1 - c_r^2) / 4

  with its own group ``Pi^2 = K e^n / F0`` (for ``n = 1`` the Kelvin-Voigt group) and the impact speed in
  units of ``e / T``, ``v_imp = delta_dot^- T / e``, floored like the simulator at
  ``V_IMPACT_FLOOR T / e``. The quasi-static start has no impact: its ``v_imp`` is an input
  (:attr:`CompliantContact.impact_speed`, default the floor); a re-contact inside the run sets it to
  the approach speed, as the simulator does.

The rigid chart is the limit ``Pi -> infinity`` at fixed ``zeta`` (``d -> 0``, ``N`` -> the constraint
force): for the normal-damped laws the correction to the minimum force is of order ``Pi^-2`` at a
fixed contact state (the damping term ``2 zeta N' / Pi`` only shifts the force history in time) plus the
excitation of the contact mode, whose frequency ``Pi / sqrt(m)`` must be far above the swing frequency
``sqrt(|r| / m_tt)`` of the journal round the pin; at ``Pi`` of 5-30 the two meet within a few ``T`` after
the flypast and the contact mode takes energy from the swing. The eq. (32) law has no rigid limit at fixed
``zeta``: its tangential damper ``2 zeta Pi`` grows without bound with ``Pi``, holds the journal back
while the force turns through the flypast, and the threshold grows with ``Pi`` instead of tending to
the rigid one.

Contact state, loss, and the continuous indicator
-------------------------------------------------
Contact is *active* exactly when the switching function of :mod:`clearance_env.contact` is positive; in
force units (times ``Pi^2``)::

    s = min(E, N)   with the elastic part E = Pi^2 d ("kv"), Pi^2 sgn(d) |d|^n ("ln");    s = Pi^2 d (eq. 32)

(for ``"kv"``, ``min(Pi^2 d, Pi^2 d + 2 zeta Pi d') = Pi^2 min(d, d + (c/k) delta_dot / e)``). A
contact-loss event is a transition from active contact to free flight (``s`` reaching 0 from above),
as in the simulators' statistics (:mod:`clearance_env.simulation.statistics`); an impact is the
reverse. The *unilateral* motion (:func:`compliant_flypast`) switches the force off and on at located
zeros of the switching function (Illinois on DOP853's 7th-order dense output, the step cut there and
restarted, as :mod:`clearance_env.rigid` does), and counts losses and impacts over the run.

The threshold needs a quantity that is continuous in ``h1`` through the loss boundary. ``N`` itself is
``>= 0`` by the cut-off, so the indicator is the minimum over the run of ``s`` on the *bilateral* motion:
the same equations with the contact force never switched off (the spring-damper may pull; it is the
compliant counterpart of the rigid problem's constrained motion with ``N < 0`` allowed). Until the
first zero of ``s`` the bilateral and unilateral motions coincide, so ``min s > 0`` iff the unilateral
motion keeps contact over the whole run, and a zero of ``min s`` in ``h1`` is exactly the loss boundary.
``min s`` is continuous in ``h1`` (a minimum over a fixed window of a continuous function of the
parameters), negative values included, and tends to the rigid ``min N`` as ``Pi -> infinity`` (both
``Pi^2 d`` and ``N`` tend to the constraint force).

Start, run window, integration
------------------------------
Quasi-static at ``tau = -start_time`` on the slow manifold of the compliant equations, in polar
coordinates ``y = rho (cos psi, sin psi)``: with ``a_r = rho'' - rho psi'^2``, ``a_t = rho psi'' + 2 rho'
psi'``, ``m_rr = 1 + eps cos phi``, ``m_tt = 1 - eps cos phi``, ``m_rt = -eps sin phi`` (``phi = 2 psi -
h2``) the equations are ``m_rr a_r + m_rt a_t = r . e_r - N`` and ``m_rt a_r + m_tt a_t = r . e_t (-
2 zeta Pi rho psi' for eq. 32)``. Order 0 is the static state under ``r`` (``psi = alpha``, the force
direction, and ``N(d) = |r|``: the static penetration); order ``k`` solves both balances for ``(psi,
d)`` with the accelerations and rates of order ``k - 1`` (central differences on a stencil). The default
(order 3 at ``tau = -25``) is converged (see the tests): the contact mode starts unexcited.
The run ends at ``tau = +end_time`` (default 60, as the rigid problem); :class:`CompliantSettings` holds
the numerical settings. Integration: DOP853 (:mod:`._dop853`) on the Cartesian state ``(y, y')`` with
``rtol``/``atol``, the step bounded by a fraction of the contact period ``2 pi sqrt(1 - eps) / Pi``;
``s`` is sampled inside every step on the cubic Hermite interpolant and, where a sample is a candidate
minimum or a zero, refined on the dense output (golden section for the minimum, Illinois for the zero).

Threshold
---------
``h1*(h3, h2; Pi, zeta[, law])``: the outermost root in ``h1`` of ``min s`` by the same robust scan,
local-minimum probing and Brent refinement as the rigid chart
(:func:`clearance_env.haines.flypast.outermost_root_search`, shared code).

Large Pi
--------
A run costs about ``60 Pi`` steps (the step follows the contact period), so the threshold at ``Pi = 1e5``
would take minutes and exhaust the step budget. For "kv" above ``PI_DIRECT_MAX`` (300) the threshold is the
rigid one (:func:`clearance_env.haines.flypast.h1_threshold`, the limit ``Pi -> infinity``) plus its ``Pi^-2``
tail fitted by one direct solve at ``PI_DIRECT_MAX``::

    h1*(Pi) = h1*_rigid + (h1*(PI_DIRECT_MAX) - h1*_rigid) (PI_DIRECT_MAX / Pi)^2

Tested bound (``python -m studies.compliant_large_pi``: 24 random ``(h3, h2, zeta)`` in [0, 0.95] x
[-180, 180) x [0, 0.3], direct solves at ``Pi`` = 600 and 1200): ``|tail - direct| <= 5.2e-6`` in ``h1*``
(3.5e-6 relative; the tail is the lower one), against up to 3.4e-4 relative for the rigid limit alone. "ln"
approaches the rigid limit more slowly and not as a clean power, "kv-eq32" has no rigid limit: both are
solved directly, and any direct run above ``PI_RUN_MAX`` (3000) raises ``ValueError`` at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, NamedTuple, Protocol

import numba
import numpy as np

from .._validate import require_finite as _require_finite
from ..contact_laws import CONTACT_LAWS, KELVIN_VOIGT, KELVIN_VOIGT_EQ32, LANKARANI_NIKRAVESH, V_IMPACT_FLOOR
from ..simulation.rootfind import event_bracket, event_bracket_open, event_bracket_point, event_bracket_update
from ..simulation.status import (
    CONTACT_LOST,
    END,
    NON_FINITE,
    STEP_BUDGET,
    STEP_UNDERFLOW,
    status_label,
    status_success,
)
from ._dop853_step import (
    N_STAGES,
    N_STAGES_EXTENDED,
    accepted_step,
    all_finite,
    dense_coefficients,
    dense_state,
    dop853_tableau,
    error_norm,
    hermite_state,
    propagate,
    rejected_step,
    stage_state,
)
from .flypast import (
    CachedIndicator,
    FlypastPoint,
    ScanSettings,
    SolveFailed,
    _bracketed_root,
    _check_h,
    outermost_root_search,
)

if TYPE_CHECKING:
    from ..contact import ResolvedContact

__all__ = [
    "SUPPORTED_LAWS",
    "CompliantContact",
    "CompliantMotion",
    "CompliantRun",
    "CompliantSettings",
    "CompliantThreshold",
    "CompliantThresholdSettings",
    "FlypastScales",
    "compliant_flypast",
    "compliant_indicator",
    "contact_groups",
    "h1_threshold_compliant",
    "quasi_static_state",
]

SUPPORTED_LAWS = tuple(
    name
    for name, law in CONTACT_LAWS.items()
    if law.law_id in (KELVIN_VOIGT, KELVIN_VOIGT_EQ32, LANKARANI_NIKRAVESH)
)
"""The contact laws (names of :data:`clearance_env.contact_laws.CONTACT_LAWS`) the compliant flypast has a
dimensionless form for; the kernel branches on their table ids. Any other law of the table is refused by name
(:class:`CompliantContact`, :func:`contact_groups`): a new law needs its dimensionless force here first."""


def _supported_law_id(owner: str, law: object) -> int:
    """The table id of ``law`` if the compliant flypast supports it, else a ValueError naming ``owner``."""
    if not isinstance(law, str) or law not in CONTACT_LAWS:
        raise ValueError(f"{owner} = {law!r} is not a known contact law; allowed: {tuple(CONTACT_LAWS)}")
    if law not in SUPPORTED_LAWS:
        raise ValueError(
            f"{owner} = {law!r}: the compliant flypast has no dimensionless form for this contact law; "
            f"supported: {SUPPORTED_LAWS}"
        )
    return CONTACT_LAWS[law].law_id


PI_DIRECT_MAX = 300.0
"""Largest Pi at which :func:`h1_threshold_compliant` solves the "kv" threshold directly (the shipped compliant
chart's largest Pi); above it the threshold is the rigid one plus its Pi^-2 tail fitted here (module docstring,
"Large Pi")."""
PI_RUN_MAX = 3000.0
"""Largest Pi of a direct compliant run. The step is bounded by a fraction of the contact period 2 pi
sqrt(1 - eps) / Pi, so a run costs ~Pi steps (~2e5 at Pi = 3000, about a second; a threshold needs 30-100 runs):
above it a run, and the threshold of a law without a rigid tail ("ln", "kv-eq32"), is refused at once."""

_FD_STEP_FRACTION = 0.0025
"""Central-difference step of the quasi-static start as a fraction of |tau| (the manifold varies on the
scale |tau|; nested differences of order k amplify rounding by step^-2k, so the step must not be small)."""


_EVENT_XTOL = 1e-14
"""Bracket width at which a zero of the switching function is located, as a fraction of the step."""


def _fd_step(tau: float) -> float:
    return _FD_STEP_FRACTION * max(abs(tau), 1.0)


# ---------------------------------------------------------------------------------------------------
# parameters and settings


@dataclass(frozen=True)
class CompliantContact:
    """Dimensionless contact law of the compliant flypast (module docstring)."""

    pi: float
    """Pi [-]: sqrt(k e / F0) for the Kelvin-Voigt laws, sqrt(K e^n / F0) for "ln"; finite, > 0 (a direct run
    needs Pi <= PI_RUN_MAX; the threshold of "kv" above PI_DIRECT_MAX is the rigid limit plus its tail)."""
    zeta: float = 0.1
    """Damping ratio on the local M0 [-] (Kelvin-Voigt laws; ignored by "ln"), in [0, 10]."""
    law: str = "kv"
    """"kv", "kv-eq32" or "ln"."""
    exponent: float = 1.5
    """n [-] of "ln", in [1, 3]."""
    restitution: float = 0.9
    """c_r [-] of "ln", in (0, 1]."""
    impact_speed: float = 0.0
    """v_imp [-] (units e/T) of "ln" for the contact entered before the run; 0: the floor."""
    impact_speed_floor: float = 1e-3
    """Floor of v_imp [-] (units e/T), the simulator's V_IMPACT_FLOOR T / e, > 0."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        _supported_law_id(f"{own}.law", self.law)
        pi = _require_finite(f"{own}.pi", self.pi)
        if not 0.0 < pi:
            raise ValueError(f"{own}.pi = {self.pi!r} must be > 0 (allowed range: (0, inf))")
        z = _require_finite(f"{own}.zeta", self.zeta)
        if not 0.0 <= z <= 10.0:
            raise ValueError(f"{own}.zeta = {self.zeta!r} must be in [0, 10]")
        n = _require_finite(f"{own}.exponent", self.exponent)
        if not 1.0 <= n <= 3.0:
            raise ValueError(f"{own}.exponent = {self.exponent!r} must be in [1, 3]")
        cr = _require_finite(f"{own}.restitution", self.restitution)
        if not 0.0 < cr <= 1.0:
            raise ValueError(f"{own}.restitution = {self.restitution!r} must be in (0, 1]")
        v = _require_finite(f"{own}.impact_speed", self.impact_speed)
        if v < 0.0:
            raise ValueError(f"{own}.impact_speed = {self.impact_speed!r} must be >= 0 (0: the floor)")
        vf = _require_finite(f"{own}.impact_speed_floor", self.impact_speed_floor)
        if vf <= 0.0:
            raise ValueError(f"{own}.impact_speed_floor = {self.impact_speed_floor!r} must be > 0")

    @property
    def law_id(self) -> int:
        return CONTACT_LAWS[self.law].law_id

    @property
    def beta(self) -> float:
        """3 (1 - c_r^2) / 4 of "ln" (0 otherwise)."""
        return 0.75 * (1.0 - self.restitution**2) if self.law_id == LANKARANI_NIKRAVESH else 0.0

    @property
    def exponent_used(self) -> float:
        return self.exponent if self.law_id == LANKARANI_NIKRAVESH else 1.0

    def as_dict(self) -> dict[str, float | str]:
        return {
            "law": self.law,
            "pi": self.pi,
            "zeta": self.zeta,
            "exponent": self.exponent,
            "restitution": self.restitution,
            "impact_speed": self.impact_speed,
            "impact_speed_floor": self.impact_speed_floor,
        }


class FlypastScales(Protocol):
    """What the compliant criterion reads of a flypast (:class:`clearance_env.haines.hparams.Flypast` has it).

    A protocol rather than the class itself, so that this module and :mod:`.compliant_criteria` (which
    :mod:`.hparams` imports) do not import :mod:`.hparams` back.
    """

    @property
    def h1(self) -> float: ...
    @property
    def h2(self) -> float:
        """[deg]."""
        ...

    @property
    def h3(self) -> float: ...
    @property
    def M0(self) -> float:
        """Mohr-circle centre of the generalized inertia at the flypast [kg]."""
        ...

    @property
    def force_scale(self) -> float:
        """F0 [N]."""
        ...

    @property
    def time_scale(self) -> float:
        """T [s]."""
        ...

    @property
    def crank_angle_deg(self) -> float: ...


def contact_groups(flypast: FlypastScales, contact: ResolvedContact) -> CompliantContact:
    """The dimensionless contact (Pi, local zeta; LN impact-speed floor) at one flypast.

    ``Pi = sqrt(k e / F0)`` (``sqrt(K e^n / F0)`` for "ln"), ``zeta = c / (2 sqrt(k M0))`` with the
    resolved damping ``c`` and the flypast's own ``M0``; ``F0``, ``T`` from ``flypast.force_scale``,
    ``flypast.time_scale``.
    """
    f0, t, m0, e = flypast.force_scale, flypast.time_scale, flypast.M0, contact.clearance
    if not (math.isfinite(f0) and f0 > 0.0 and math.isfinite(t) and t > 0.0):
        raise ValueError(
            f"flypast force_scale = {f0!r} and time_scale = {t!r} must be finite and > 0 "
            "(a flypast with a vanishing force rate has no compliant group)"
        )
    if _supported_law_id("contact.law", contact.law) == LANKARANI_NIKRAVESH:
        n = contact.exponent
        pi = math.sqrt(contact.stiffness * e**n / f0)
        return CompliantContact(
            pi=pi,
            zeta=0.0,
            law=contact.law,
            exponent=n,
            restitution=contact.restitution,
            impact_speed_floor=V_IMPACT_FLOOR * t / e,
        )
    pi = math.sqrt(contact.stiffness * e / f0)
    zeta = contact.damping / (2.0 * math.sqrt(contact.stiffness * m0))
    return CompliantContact(pi=pi, zeta=zeta, law=contact.law)


@dataclass(frozen=True)
class CompliantSettings:
    """Numerical settings of one compliant flypast run (defaults: converged, see the tests)."""

    start_time: float = 25.0
    """The run starts quasi-statically at tau = -start_time [-], > 0."""
    end_time: float = 30.0
    """The run ends at tau = +end_time [-], > 0 (thresholds equal those of 60 and 120, see the tests)."""
    start_order: int = 2
    """Order of the quasi-static start, 0..3 (0: static state under r; k: k corrections)."""
    rtol: float = 1e-9
    """Relative tolerance of the DOP853 step on (y, y') [-], in (0, 1e-3]."""
    atol: float = 1e-10
    """Absolute tolerance on y and y' [-], > 0."""
    samples_per_step: int = 3
    """Interior samples of s per accepted step (candidates are then refined), >= 1."""
    max_step: float = 0.5
    """Largest step in tau [-], > 0 (also bounded by contact_step_fraction of the contact period)."""
    contact_step_fraction: float = 0.25
    """Largest step as a fraction of the shortest contact period 2 pi sqrt(1 - eps) / Pi, in (0, 1]."""
    max_steps: int = 5_000_000
    """Step budget; exceeding it is reported as a failed run, >= 100."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        for name in ("start_time", "end_time", "atol", "max_step"):
            v = _require_finite(f"{own}.{name}", getattr(self, name))
            if v <= 0.0:
                raise ValueError(f"{own}.{name} = {v!r} must be > 0 (allowed range: (0, inf))")
        rtol = _require_finite(f"{own}.rtol", self.rtol)
        if not 0.0 < rtol <= 1e-3:
            raise ValueError(f"{own}.rtol = {rtol!r} must be in (0, 1e-3]")
        frac = _require_finite(f"{own}.contact_step_fraction", self.contact_step_fraction)
        if not 0.0 < frac <= 1.0:
            raise ValueError(f"{own}.contact_step_fraction = {frac!r} must be in (0, 1]")
        if int(self.start_order) not in range(4):
            raise ValueError(f"{own}.start_order = {self.start_order!r} must be 0, 1, 2 or 3")
        if int(self.samples_per_step) < 1:
            raise ValueError(f"{own}.samples_per_step = {self.samples_per_step!r} must be >= 1")
        if int(self.max_steps) < 100:
            raise ValueError(f"{own}.max_steps = {self.max_steps!r} must be >= 100")

    def as_dict(self) -> dict[str, float | int]:
        return {
            "start_time": self.start_time,
            "end_time": self.end_time,
            "start_order": int(self.start_order),
            "rtol": self.rtol,
            "atol": self.atol,
            "samples_per_step": int(self.samples_per_step),
            "max_step": self.max_step,
            "contact_step_fraction": self.contact_step_fraction,
            "max_steps": int(self.max_steps),
        }


def _default_scan_flypast() -> CompliantSettings:
    return CompliantSettings(start_time=15.0, rtol=1e-6, atol=1e-7, contact_step_fraction=1.0)


@dataclass(frozen=True)
class CompliantThresholdSettings(ScanSettings):
    """Search settings of :func:`h1_threshold_compliant`: the shared scan and the flypast runs.

    Two stages: the shared outermost-root search (:class:`ScanSettings`) on runs with the loose
    ``scan_flypast`` settings, to ``scan_xtol``; then every root found is re-bracketed and refined by
    Brent's method on runs with the accurate ``flypast`` settings, to ``xtol``. ``scan_flypast=None``
    runs the search on accurate runs only (slower, same roots up to the loose runs' error where the
    indicator has a root within ~1e-6 of zero).
    """

    scan_step_max: float = 0.2
    """Largest scan step in h1 [-] (the rigid search uses 0.1; 0.2 found the outermost root of a 0.01
    scan at every one of 50 random points, see the tests)."""
    flypast: CompliantSettings = field(default_factory=CompliantSettings)
    scan_flypast: CompliantSettings | None = field(default_factory=_default_scan_flypast)
    scan_xtol: float = 1e-5
    """Root tolerance of the loose stage [-], > 0."""

    def __post_init__(self) -> None:
        super().__post_init__()
        own = type(self).__name__
        if not isinstance(self.flypast, CompliantSettings):
            raise ValueError(f"{own}.flypast = {self.flypast!r} must be a CompliantSettings")
        if self.scan_flypast is not None and not isinstance(self.scan_flypast, CompliantSettings):
            raise ValueError(
                f"{own}.scan_flypast = {self.scan_flypast!r} must be a CompliantSettings or None"
            )
        v = _require_finite(f"{own}.scan_xtol", self.scan_xtol)
        if v <= 0.0:
            raise ValueError(f"{own}.scan_xtol = {v!r} must be > 0 (allowed range: (0, inf))")

    def as_dict(self) -> dict[str, object]:
        return {
            **self.scan_dict(),
            "flypast": self.flypast.as_dict(),
            "scan_flypast": None if self.scan_flypast is None else self.scan_flypast.as_dict(),
            "scan_xtol": self.scan_xtol,
        }


@dataclass(frozen=True)
class CompliantRun:
    """Bilateral compliant flypast at (h1, h2, h3): the continuous contact indicator."""

    h1: float
    h2: float
    """[deg]."""
    h3: float
    contact: CompliantContact
    indicator: float
    """min over the run of s (units F0) on the bilateral motion; <= 0 iff contact is lost (NaN: failed)."""
    tau_at_min: float
    contact_lost: bool
    """True when s reached 0 (a loss of the unilateral motion) inside the run."""
    tau_first_loss: float
    """tau [-] of the first loss (NaN if none)."""
    tau_end: float
    n_steps: int
    status: str
    success: bool

    @property
    def contact_kept(self) -> bool:
        return bool(self.success and self.indicator > 0.0)


@dataclass(frozen=True)
class CompliantMotion:
    """Unilateral compliant flypast at (h1, h2, h3): contact switched off and on at located events."""

    h1: float
    h2: float
    """[deg]."""
    h3: float
    contact: CompliantContact
    n_losses: int
    """Transitions from contact to free flight during the run."""
    n_impacts: int
    """Transitions from free flight to contact during the run."""
    tau_first_loss: float
    """tau [-] of the first loss (NaN if none)."""
    min_contact_force: float
    """min over the contact phases of s = min(elastic part, N) in units F0 (0 once contact is lost)."""
    max_contact_force: float
    """max over the contact phases of |f| in units F0, sampled (the peak impact force after a loss)."""
    free_flight_time: float
    """Time in free flight [-] (units T)."""
    tau_end: float
    n_steps: int
    status: str
    success: bool

    @property
    def contact_lost(self) -> bool:
        return self.n_losses > 0


@dataclass(frozen=True)
class CompliantThreshold:
    """h1*(h3, h2; contact): contact is lost at h1 = h1* and kept for every larger h1."""

    h3: float
    h2: float
    """[deg]."""
    contact: CompliantContact
    h1_threshold: float
    """Outermost root in h1 of min s [-] (NaN when the search failed)."""
    roots: tuple[float, ...]
    n_runs: int
    success: bool
    message: str
    kept_down_to: float = math.nan
    """No root (success False): contact is kept at every scan point down to this h1 [-]."""
    method: str = "direct"
    """"direct" (solved at this Pi) or "rigid-tail" (law "kv", Pi > PI_DIRECT_MAX: the rigid threshold plus
    the Pi^-2 tail fitted at PI_DIRECT_MAX; ``roots`` then holds the outermost root only)."""


# ---------------------------------------------------------------------------------------------------
# compiled kernel: state z = (y1, y2, w1, w2), w = y'


class CompliantLawArgs(NamedTuple):
    """The contact law as the compiled kernel uses it (see :class:`CompliantContact`)."""

    law_id: int
    pi: float
    zeta: float
    exponent: float
    beta: float
    impact_speed: float
    """Impact speed of the first contact phase (the start is in contact)."""
    impact_speed_floor: float


class CompliantRunSettings(NamedTuple):
    """The compiled settings of one compliant flypast run (see :class:`CompliantSettings`)."""

    tau_end: float
    rtol: float
    atol: float
    samples_per_step: int
    max_step: float
    max_steps: int
    unilateral: bool
    stop_at_loss: bool


@numba.njit(cache=True, inline="always")
def _force(z0, z1, z2, z3, law, pi, zeta, nexp, beta, vimp):  # type: ignore[no-untyped-def]
    """Contact force on the journal (f1, f2) and the indicator s = min(E, N) (s = Pi^2 d for eq. 32)."""
    rho = math.sqrt(z0 * z0 + z1 * z1)
    if rho == 0.0:
        return 0.0, 0.0, -pi * pi
    n0 = z0 / rho
    n1 = z1 / rho
    d = rho - 1.0
    dd = n0 * z2 + n1 * z3
    p2 = pi * pi
    if law == KELVIN_VOIGT:
        el = p2 * d
        nn = el + 2.0 * zeta * pi * dd
        return -nn * n0, -nn * n1, el if el < nn else nn
    if law == KELVIN_VOIGT_EQ32:
        el = p2 * d
        c = 2.0 * zeta * pi
        return -(el * n0 + c * z2), -(el * n1 + c * z3), el
    if law == LANKARANI_NIKRAVESH:
        el = p2 * abs(d) ** nexp
        if d < 0.0:
            el = -el
        nn = el * (1.0 + beta * dd / vimp)
        return -nn * n0, -nn * n1, el if el < nn else nn
    return math.nan, math.nan, math.nan  # not a law of SUPPORTED_LAWS (refused before a run starts)


@numba.njit(cache=True, inline="always")
def _rhs(tau, z, active, h1, mi11, mi12, mi22, law, pi, zeta, nexp, beta, vimp, out):  # type: ignore[no-untyped-def]
    if active:
        f0, f1, _ = _force(z[0], z[1], z[2], z[3], law, pi, zeta, nexp, beta, vimp)
    else:
        f0 = 0.0
        f1 = 0.0
    g0 = h1 + f0
    g1 = tau + f1
    out[0] = z[2]
    out[1] = z[3]
    out[2] = mi11 * g0 + mi12 * g1
    out[3] = mi12 * g0 + mi22 * g1


@numba.njit(cache=True, inline="always")
def _switch_value(z0, z1, z2, z3, active, law, pi, zeta, nexp, beta, vimp):  # type: ignore[no-untyped-def]
    """> 0 on the current mode's side: s while active, -s while free (one switching function)."""
    sv = _force(z0, z1, z2, z3, law, pi, zeta, nexp, beta, vimp)[2]
    return sv if active else -sv


@numba.njit(cache=True)
def _dense_switch(x, y0, F, zs, active, law, pi, zeta, nexp, beta, vimp):  # type: ignore[no-untyped-def]
    dense_state(x, y0, F, zs)
    return _switch_value(zs[0], zs[1], zs[2], zs[3], active, law, pi, zeta, nexp, beta, vimp)


@numba.njit(cache=True)
def _golden_min(lo, hi, y0, F, zs, law, pi, zeta, nexp, beta, vimp):  # type: ignore[no-untyped-def]
    g = 0.3819660112501051
    x1 = lo + g * (hi - lo)
    x2 = hi - g * (hi - lo)
    f1 = _dense_switch(x1, y0, F, zs, True, law, pi, zeta, nexp, beta, vimp)
    f2 = _dense_switch(x2, y0, F, zs, True, law, pi, zeta, nexp, beta, vimp)
    for _ in range(30):
        if f1 < f2:
            hi = x2
            x2 = x1
            f2 = f1
            x1 = lo + g * (hi - lo)
            f1 = _dense_switch(x1, y0, F, zs, True, law, pi, zeta, nexp, beta, vimp)
        else:
            lo = x1
            x1 = x2
            f1 = f2
            x2 = hi - g * (hi - lo)
            f2 = _dense_switch(x2, y0, F, zs, True, law, pi, zeta, nexp, beta, vimp)
    if f1 < f2:
        return f1, x1
    return f2, x2


@numba.njit(cache=True)
def _illinois(lo, hi, g_lo, g_hi, y0, F, zs, active, law, pi, zeta, nexp, beta, vimp):  # type: ignore[no-untyped-def]
    """First zero of the switch in (lo, hi] with g_lo > 0 >= g_hi, by the package's Illinois rule
    (:mod:`clearance_env.simulation.rootfind`) on the dense output; returns x on the new side (g <= 0)."""
    br = event_bracket(lo, g_lo, hi, g_hi)
    while event_bracket_open(br, _EVENT_XTOL):
        xm = event_bracket_point(br)
        gm = _dense_switch(xm, y0, F, zs, active, law, pi, zeta, nexp, beta, vimp)
        br = event_bracket_update(br, xm, gm, gm <= 0.0)
    return br.hi


@numba.njit(cache=True)
def _compliant_run(point, law_args, tau0, z_init, run, tab):  # type: ignore[no-untyped-def]
    """Integrate one compliant flypast from ``z_init`` at ``tau0``.

    ``point``: :class:`~.flypast.FlypastPoint`, ``law_args``: :class:`CompliantLawArgs`, ``run``:
    :class:`CompliantRunSettings`, ``tab``: :class:`~._dop853_step.DOP853Tableau`. Returns (min s over active
    phases, tau at min, tau of first loss, n_losses, n_impacts, max N, free time, n_steps, tau reached,
    status). Bilateral (``unilateral=False``): never switched off.
    """
    h1, c2, s2, eps = point
    law, pi, zeta, nexp, beta, vimp0, vfloor = law_args
    tau_end, rtol, atol, nsamp, max_step, max_steps, unilateral, stop_at_loss = run
    A, B, C, E3, E5, D = tab
    ns = N_STAGES
    K = np.empty((N_STAGES_EXTENDED, 4))
    F = np.empty((7, 4))
    y = np.empty(4)
    yn = np.empty(4)
    ys = np.empty(4)
    zs = np.empty(4)
    vals = np.empty(nsamp + 2)
    det = 1.0 - eps * eps
    mi11 = (1.0 - eps * c2) / det
    mi12 = -eps * s2 / det
    mi22 = (1.0 + eps * c2) / det
    vimp = vimp0 if vimp0 > vfloor else vfloor
    for q in range(4):
        y[q] = z_init[q]
    tau = tau0
    active = True
    smin = np.inf
    tmin = tau
    t_loss = np.nan
    n_loss = 0
    n_imp = 0
    fmax = 0.0
    t_free = 0.0
    _rhs(tau, y, active, h1, mi11, mi12, mi22, law, pi, zeta, nexp, beta, vimp, K[0])
    s_here = _switch_value(y[0], y[1], y[2], y[3], active, law, pi, zeta, nexp, beta, vimp)
    smin = s_here
    h = min(max_step, 0.1 / pi, 0.1)
    nsteps = 0
    while tau < tau_end:
        if nsteps >= max_steps:
            return smin, tmin, t_loss, n_loss, n_imp, fmax, t_free, nsteps, tau, STEP_BUDGET
        if h < 1e-13 * max(1.0, abs(tau)):
            return smin, tmin, t_loss, n_loss, n_imp, fmax, t_free, nsteps, tau, STEP_UNDERFLOW
        if h > max_step:
            h = max_step
        last = tau + h >= tau_end
        if last:
            h = tau_end - tau
        for i in range(1, ns):
            stage_state(ys, y, K, A, i, h)
            _rhs(tau + C[i] * h, ys, active, h1, mi11, mi12, mi22, law, pi, zeta, nexp, beta, vimp, K[i])
        propagate(yn, y, K, B, h)
        if not all_finite(yn):
            h *= 0.2
            if h < 1e-13 * max(1.0, abs(tau)):
                return smin, tmin, t_loss, n_loss, n_imp, fmax, t_free, nsteps, tau, NON_FINITE
            continue
        _rhs(tau + h, yn, active, h1, mi11, mi12, mi22, law, pi, zeta, nexp, beta, vimp, K[ns])
        err = error_norm(y, yn, K, E3, E5, h, rtol, atol)
        if err > 1.0:
            h = rejected_step(h, err)
            continue
        # accepted: sample the switch inside the step on the cubic Hermite interpolant
        s_new = _switch_value(yn[0], yn[1], yn[2], yn[3], active, law, pi, zeta, nexp, beta, vimp)
        vals[0] = s_here
        vals[nsamp + 1] = s_new
        for k in range(1, nsamp + 1):
            x = k / (nsamp + 1.0)
            hermite_state(x, h, y, yn, K, zs)
            vals[k] = _switch_value(zs[0], zs[1], zs[2], zs[3], active, law, pi, zeta, nexp, beta, vimp)
        detect = unilateral or s_here > 0.0  # bilateral: a loss is a crossing from s > 0
        kz = -1
        kb = 0
        for k in range(1, nsamp + 2):
            if vals[k] < vals[kb]:
                kb = k
            if detect and kz < 0 and vals[k] <= 0.0:
                kz = k
        need_min = active and vals[kb] < smin + 0.05 * (1.0 + abs(smin))
        x_cut = 1.0
        switched = False
        if kz >= 0 or need_min:
            for k in range(ns + 1, N_STAGES_EXTENDED):
                stage_state(ys, y, K, A, k, h)
                _rhs(tau + C[k] * h, ys, active, h1, mi11, mi12, mi22, law, pi, zeta, nexp, beta, vimp, K[k])
            dense_coefficients(F, y, yn, K, D, h)
            # accurate interior samples on the dense output (the end points are exact)
            for k in range(1, nsamp + 1):
                vals[k] = _dense_switch(k / (nsamp + 1.0), y, F, zs, active, law, pi, zeta, nexp, beta, vimp)
            kz = -1
            if detect:
                for k in range(1, nsamp + 2):
                    if vals[k] <= 0.0:
                        kz = k
                        break
            x_zero = 1.0
            if kz >= 0:  # the first zero of the switching function, located on the dense output
                x_zero = _illinois(
                    (kz - 1) / (nsamp + 1.0),
                    kz / (nsamp + 1.0),
                    vals[kz - 1],
                    vals[kz],
                    y,
                    F,
                    zs,
                    active,
                    law,
                    pi,
                    zeta,
                    nexp,
                    beta,
                    vimp,
                )
                switched = True
                if unilateral:
                    x_cut = x_zero
            if active:  # minimum of s on [0, x_cut]
                n_last = kz if (switched and unilateral) else nsamp + 1
                kb = 0
                for k in range(1, n_last + 1):
                    if vals[k] < vals[kb]:
                        kb = k
                lo_x = max(kb - 1, 0) / (nsamp + 1.0)
                hi_x = min(min(kb + 1, nsamp + 1) / (nsamp + 1.0), x_cut)
                vg, xg = _golden_min(lo_x, hi_x, y, F, zs, law, pi, zeta, nexp, beta, vimp)
                xb = kb / (nsamp + 1.0)
                if xb <= x_cut and vals[kb] < vg:
                    vg, xg = vals[kb], xb
                if switched:
                    vz = _dense_switch(x_zero, y, F, zs, True, law, pi, zeta, nexp, beta, vimp)
                    if vz < vg:
                        vg, xg = vz, x_zero
                if vg < smin:
                    smin = vg
                    tmin = tau + xg * h
        elif active and s_new < smin:
            smin = s_new
            tmin = tau + h
        if active and unilateral:  # peak contact force, sampled
            for k in range(1, nsamp + 2):
                x = k / (nsamp + 1.0) * x_cut
                hermite_state(x, h, y, yn, K, zs)
                fn0, fn1, _ = _force(zs[0], zs[1], zs[2], zs[3], law, pi, zeta, nexp, beta, vimp)
                fn = math.sqrt(fn0 * fn0 + fn1 * fn1)
                if fn > fmax:
                    fmax = fn
        if not active:
            t_free += x_cut * h
        nsteps += 1
        if switched and active:
            n_loss += 1
            if n_loss == 1:
                t_loss = tau + x_zero * h
            if stop_at_loss:
                return smin, tmin, t_loss, n_loss, n_imp, fmax, t_free, nsteps, tau + x_zero * h, CONTACT_LOST
        if switched and unilateral:
            dense_state(x_cut, y, F, y)
            tau = tau + x_cut * h
            active = not active
            if active:
                n_imp += 1
                if law == LANKARANI_NIKRAVESH:
                    rho = math.sqrt(y[0] * y[0] + y[1] * y[1])
                    dd = (y[0] * y[2] + y[1] * y[3]) / rho
                    vimp = dd if dd > vfloor else vfloor
            _rhs(tau, y, active, h1, mi11, mi12, mi22, law, pi, zeta, nexp, beta, vimp, K[0])
            s_here = _switch_value(y[0], y[1], y[2], y[3], active, law, pi, zeta, nexp, beta, vimp)
            h = max(h * x_cut, 1e-3 * h)
            continue
        for q in range(4):
            y[q] = yn[q]
            K[0, q] = K[ns, q]
        tau = tau_end if last else tau + h
        s_here = s_new
        h = accepted_step(h, err, max_step)
    return smin, tmin, t_loss, n_loss, n_imp, fmax, t_free, nsteps, tau, END


@numba.njit(cache=True)
def _static_penetration(n_req, law, pi, zeta, nexp, beta, vimp, rate):  # type: ignore[no-untyped-def]
    """d with N(d, d' = rate) = n_req: the normal balance solved for the penetration."""
    if law == LANKARANI_NIKRAVESH:
        x = n_req / (pi * pi * (1.0 + beta * rate / vimp))
        return x ** (1.0 / nexp) if x > 0.0 else -((-x) ** (1.0 / nexp))
    return (n_req - 2.0 * zeta * pi * rate) / (pi * pi)


@numba.njit(cache=True)
def _start_state(tau0, h1, h2r, eps, law, pi, zeta, nexp, beta, vimp, order, hh):  # type: ignore[no-untyped-def]
    """Quasi-static start (module docstring) on a stencil of 2 (order + 1) + 1 points; returns z (4,)."""
    jj = order + 1
    n = 2 * jj + 1
    psi = np.empty(n)
    rho = np.empty(n)
    psi_n = np.empty(n)
    rho_n = np.empty(n)
    for j in range(n):
        t = tau0 + (j - jj) * hh
        rr = math.sqrt(h1 * h1 + t * t)
        psi[j] = math.atan2(t, h1)
        rho[j] = 1.0 + _static_penetration(rr, law, pi, zeta, nexp, beta, vimp, 0.0)
    for lev in range(1, order + 1):
        for j in range(lev, n - lev):
            t = tau0 + (j - jj) * hh
            rr = math.sqrt(h1 * h1 + t * t)
            al = math.atan2(t, h1)
            pd = (psi[j + 1] - psi[j - 1]) / (2.0 * hh)
            pdd = (psi[j + 1] - 2.0 * psi[j] + psi[j - 1]) / (hh * hh)
            rd = (rho[j + 1] - rho[j - 1]) / (2.0 * hh)
            rdd = (rho[j + 1] - 2.0 * rho[j] + rho[j - 1]) / (hh * hh)
            a_r = rdd - rho[j] * pd * pd
            a_t = rho[j] * pdd + 2.0 * rd * pd
            phi = 2.0 * psi[j] - h2r
            m_rr = 1.0 + eps * math.cos(phi)
            m_tt = 1.0 - eps * math.cos(phi)
            m_rt = -eps * math.sin(phi)
            tang = m_rt * a_r + m_tt * a_t
            if law == KELVIN_VOIGT_EQ32:
                tang += 2.0 * zeta * pi * rho[j] * pd
            x = tang / rr
            p_new = al - math.asin(max(-1.0, min(1.0, x)))
            n_req = rr * math.cos(al - p_new) - m_rr * a_r - m_rt * a_t
            d = _static_penetration(n_req, law, pi, zeta, nexp, beta, vimp, rd)
            psi_n[j] = p_new
            rho_n[j] = 1.0 + d
        for j in range(lev, n - lev):
            psi[j] = psi_n[j]
            rho[j] = rho_n[j]
    p0 = psi[jj]
    r0 = rho[jj]
    pd = (psi[jj + 1] - psi[jj - 1]) / (2.0 * hh)
    rd = (rho[jj + 1] - rho[jj - 1]) / (2.0 * hh)
    z = np.empty(4)
    c = math.cos(p0)
    s = math.sin(p0)
    z[0] = r0 * c
    z[1] = r0 * s
    z[2] = rd * c - r0 * pd * s
    z[3] = rd * s + r0 * pd * c
    return z


# ---------------------------------------------------------------------------------------------------
# public API


def _as_contact(contact: CompliantContact | float, zeta: float | None, law: str | None) -> CompliantContact:
    if isinstance(contact, CompliantContact):
        if zeta is not None or law is not None:
            raise ValueError("give zeta and law inside the CompliantContact, not beside it")
        return contact
    return CompliantContact(pi=contact, zeta=0.1 if zeta is None else zeta, law=law or "kv")


def _initial_impact_speed(ct: CompliantContact) -> float:
    return max(ct.impact_speed, ct.impact_speed_floor)


def quasi_static_state(
    tau: float, h1: float, h2: float, h3: float, contact: CompliantContact, order: int = 2
) -> np.ndarray:
    """State ``(y1, y2, y1', y2')`` on the quasi-static manifold of the given order at ``tau`` (< 0)."""
    h1v, h2, h3 = _check_h(h1, h2, h3)
    if int(order) not in range(4):
        raise ValueError(f"order = {order!r} must be 0, 1, 2 or 3")
    ct = contact
    return _start_state(
        float(tau),
        h1v,
        math.radians(h2),
        h3,
        ct.law_id,
        ct.pi,
        ct.zeta,
        ct.exponent_used,
        ct.beta,
        _initial_impact_speed(ct),
        int(order),
        _fd_step(tau),
    )


def _check_run_pi(ct: CompliantContact) -> None:
    if ct.pi > PI_RUN_MAX:
        tail = (
            "; the threshold of law kv there is the rigid one plus its Pi^-2 tail (h1_threshold_compliant)"
            if ct.law == "kv"
            else f"; law {ct.law} has no rigid tail, its threshold is solved directly: Pi in (0, {PI_RUN_MAX:g}]"
        )
        raise ValueError(
            f"Pi = {ct.pi:g} is above {PI_RUN_MAX:g}, the largest Pi of a direct compliant run (its step follows "
            f"the contact period 2 pi sqrt(1 - h3) / Pi: ~{ct.pi * 60:.2g} steps a run){tail}"
        )


def _run(
    h1: float,
    h2: float,
    h3: float,
    ct: CompliantContact,
    st: CompliantSettings,
    unilateral: bool,
    stop_at_loss: bool,
) -> tuple:  # type: ignore[type-arg]
    _check_run_pi(ct)
    r = math.radians(h2)
    tau0 = -float(st.start_time)
    vimp = _initial_impact_speed(ct)
    z0 = _start_state(
        tau0,
        h1,
        r,
        h3,
        ct.law_id,
        ct.pi,
        ct.zeta,
        ct.exponent_used,
        ct.beta,
        vimp,
        int(st.start_order),
        _fd_step(tau0),
    )
    period = 2.0 * math.pi * math.sqrt(max(1.0 - h3, 1e-12)) / ct.pi
    max_step = min(float(st.max_step), float(st.contact_step_fraction) * period)
    return _compliant_run(
        FlypastPoint(h1, math.cos(r), math.sin(r), h3),
        CompliantLawArgs(ct.law_id, ct.pi, ct.zeta, ct.exponent_used, ct.beta, vimp, ct.impact_speed_floor),
        tau0,
        z0,
        CompliantRunSettings(
            float(st.end_time),
            float(st.rtol),
            float(st.atol),
            int(st.samples_per_step),
            max_step,
            int(st.max_steps),
            bool(unilateral),
            bool(stop_at_loss),
        ),
        dop853_tableau(),
    )


def compliant_indicator(
    h1: float,
    h2: float,
    h3: float,
    contact: CompliantContact | float,
    settings: CompliantSettings | None = None,
    *,
    zeta: float | None = None,
    law: str | None = None,
    stop_at_loss: bool = False,
) -> CompliantRun:
    """The continuous contact indicator ``min s`` of one bilateral compliant flypast.

    ``contact`` is a :class:`CompliantContact` or ``Pi`` (then ``zeta`` default 0.1, ``law`` default
    "kv"). ``stop_at_loss=True`` stops at the first loss (the returned minimum is then only an upper
    bound, <= 0).

    Examples
    --------
    >>> run = compliant_indicator(1.5, 60.0, 0.8, CompliantContact(pi=30.0, zeta=0.1))
    >>> run.contact_kept == (run.indicator > 0.0)
    True
    """
    h1v, h2, h3 = _check_h(h1, h2, h3)
    assert h1v is not None
    ct = _as_contact(contact, zeta, law)
    st = settings or CompliantSettings()
    smin, tmin, t_loss, n_loss, _, _, _, nsteps, tau_end, code = _run(
        h1v, h2, h3, ct, st, False, stop_at_loss
    )
    ok = status_success(code) and math.isfinite(smin)
    return CompliantRun(
        h1=h1v,
        h2=h2,
        h3=h3,
        contact=ct,
        indicator=float(smin) if ok else math.nan,
        tau_at_min=float(tmin),
        contact_lost=bool(n_loss > 0),
        tau_first_loss=float(t_loss),
        tau_end=float(tau_end),
        n_steps=int(nsteps),
        status=status_label(code),
        success=bool(ok),
    )


def compliant_flypast(
    h1: float,
    h2: float,
    h3: float,
    contact: CompliantContact | float,
    settings: CompliantSettings | None = None,
    *,
    zeta: float | None = None,
    law: str | None = None,
) -> CompliantMotion:
    """The unilateral compliant flypast: losses and impacts located on the dense output and counted."""
    h1v, h2, h3 = _check_h(h1, h2, h3)
    assert h1v is not None
    ct = _as_contact(contact, zeta, law)
    st = settings or CompliantSettings()
    smin, _, t_loss, n_loss, n_imp, fmax, t_free, nsteps, tau_end, code = _run(
        h1v, h2, h3, ct, st, True, False
    )
    ok = status_success(code)
    return CompliantMotion(
        h1=h1v,
        h2=h2,
        h3=h3,
        contact=ct,
        n_losses=int(n_loss),
        n_impacts=int(n_imp),
        tau_first_loss=float(t_loss),
        min_contact_force=max(float(smin), 0.0) if ok else math.nan,
        max_contact_force=float(fmax),
        free_flight_time=float(t_free),
        tau_end=float(tau_end),
        n_steps=int(nsteps),
        status=status_label(code),
        success=bool(ok),
    )


def h1_threshold_compliant(
    h3: float,
    h2: float,
    contact: CompliantContact | float,
    settings: CompliantThresholdSettings | None = None,
    *,
    zeta: float | None = None,
    law: str | None = None,
    all_roots: bool = False,
    rigid_tail: bool = True,
) -> CompliantThreshold:
    """Outermost root h1*(h3, h2 [deg]; contact) of the compliant contact indicator ``min s``.

    Contact is kept over the whole flypast for every ``h1 > h1*``; the search is the rigid chart's
    (:func:`clearance_env.haines.flypast.outermost_root_search`). For law "kv" at ``Pi > PI_DIRECT_MAX`` (with
    ``rigid_tail``, the default) the threshold is the rigid one plus its Pi^-2 tail fitted at ``PI_DIRECT_MAX``
    (module docstring, "Large Pi"; ``method`` "rigid-tail"); ``rigid_tail=False`` solves directly up to
    ``PI_RUN_MAX``. Any other law above ``PI_RUN_MAX`` raises ``ValueError`` at once.
    """
    _, h2, h3 = _check_h(None, h2, h3)
    ct = _as_contact(contact, zeta, law)
    st = settings or CompliantThresholdSettings()
    if rigid_tail and ct.law == "kv" and ct.pi > PI_DIRECT_MAX:
        return _rigid_tail_threshold(h3, h2, ct, st)
    _check_run_pi(ct)

    def run(h1: float, stop_at_loss: bool, fs: CompliantSettings) -> tuple[float, bool, str]:
        r = compliant_indicator(h1, h2, h3, ct, fs, stop_at_loss=stop_at_loss)
        return r.indicator, r.success, r.status

    fun = CachedIndicator(lambda h1, stop: run(h1, stop, st.flypast))
    if st.scan_flypast is None:
        res = outermost_root_search(fun, st, all_roots=all_roots)
        h1s = res.roots[-1] if res.success else math.nan
        return CompliantThreshold(
            h3, h2, ct, h1s, res.roots, fun.runs, res.success, res.message, res.kept_down_to
        )
    loose = CachedIndicator(lambda h1, stop: run(h1, stop, st.scan_flypast))
    res = outermost_root_search(loose, replace(st, xtol=st.scan_xtol), all_roots=all_roots)
    runs = loose.runs
    if not res.success:
        return CompliantThreshold(h3, h2, ct, math.nan, res.roots, runs, False, res.message, res.kept_down_to)
    roots = []
    try:
        for k, r0 in enumerate(res.roots):
            above_kept = (len(res.roots) - 1 - k) % 2 == 0
            r = _refine_root(fun, r0, above_kept, 10.0 * st.scan_xtol, st.scan_step_max, st.xtol)
            if r is None:  # the loose stage misplaced this root: search again on accurate runs only
                full = outermost_root_search(fun, st, all_roots=all_roots)
                h1s = full.roots[-1] if full.success else math.nan
                msg = full.message if not full.success else "ok (accurate search: loose stage disagreed)"
                return CompliantThreshold(h3, h2, ct, h1s, full.roots, runs + fun.runs, full.success, msg)
            roots.append(r)
    except SolveFailed as exc:
        return CompliantThreshold(h3, h2, ct, math.nan, tuple(roots), runs + fun.runs, False, str(exc))
    roots_t = tuple(sorted(roots))
    return CompliantThreshold(h3, h2, ct, roots_t[-1], roots_t, runs + fun.runs, True, "ok")


def _refine_root(
    fun: CachedIndicator, r0: float, above_kept: bool, delta: float, delta_max: float, xtol: float
) -> float | None:
    """Re-bracket the loose root r0 on accurate runs (kept on the side ``above_kept`` says) and refine
    it by Brent's method; None if no bracket is found within ``delta_max``."""
    while delta <= delta_max:
        a, b = max(r0 - delta, 1e-6), r0 + delta
        fa, fb = fun(a), fun(b)
        if (fb > 0.0) == above_kept and (fa > 0.0) != above_kept:
            return _bracketed_root(fun, a, b, xtol)
        delta *= 4.0
    return None


def _rigid_tail_threshold(
    h3: float, h2: float, ct: CompliantContact, st: CompliantThresholdSettings
) -> CompliantThreshold:
    """h1*(Pi) = h1*_rigid + (h1*(PI_DIRECT_MAX) - h1*_rigid) (PI_DIRECT_MAX / Pi)^2 (module docstring)."""
    from .flypast import h1_threshold

    at_max = h1_threshold_compliant(h3, h2, replace(ct, pi=PI_DIRECT_MAX), st, rigid_tail=False)
    if not at_max.success:
        msg = f"rigid tail not formed: at Pi = {PI_DIRECT_MAX:g} {at_max.message}"
        return replace(at_max, contact=ct, message=msg, method="rigid-tail")
    rigid = h1_threshold(h3, h2)
    if not rigid.success:
        msg = f"rigid tail not formed: the rigid threshold search failed ({rigid.message})"
        return CompliantThreshold(h3, h2, ct, math.nan, (), at_max.n_runs, False, msg, method="rigid-tail")
    h1s = rigid.h1_threshold + (at_max.h1_threshold - rigid.h1_threshold) * (PI_DIRECT_MAX / ct.pi) ** 2
    msg = (
        f"ok (Pi = {ct.pi:.4g} > {PI_DIRECT_MAX:g}: rigid h1* {rigid.h1_threshold:.6f} plus its Pi^-2 tail from "
        f"h1*(Pi = {PI_DIRECT_MAX:g}) = {at_max.h1_threshold:.6f})"
    )
    return CompliantThreshold(
        h3, h2, ct, h1s, (h1s,), at_max.n_runs + rigid.n_runs, True, msg, method="rigid-tail"
    )
