"""Physical parameters of the mechanism (offset slider-crank or four-bar) with one clearance joint.

Every physical quantity is a field of a frozen dataclass, in SI units, validated in ``__post_init__``
(a ``ValueError`` names the field, the value and the allowed range). The defaults are the seed's
Table 1 mechanism with the reference scenario of the docs (``docs/reference-scenario.md``, preset ``"paper"``).

Conventions
-----------
* Frame: crank pivot O at the origin, crank angle ``theta = omega * t`` counter-clockwise from +x.
* Slider: a point mass on the line ``y = offset``, on the +x side of the crank pin (``cos(phi) > 0``).
* Links are uniform bars: centre of mass at mid-length; centroidal inertias default to ``m l^2 / 12``.
* Counterweight: a point mass ``m`` on the coupler at ``(a, b)`` from the coupler's centre of mass in the
  coupler frame (x from A to B, y 90 deg counter-clockwise from it). The seed's objective is
  ``Y0 = m (a^2 + b^2)`` (seed eq. 4).
* Clearance joint: a revolute joint (default A, between crank pin and coupler big end), radial clearance ``e``.

Four-bar (:class:`FourBar`, docs/conventions.md)
--------------------------------------------------
* Crank pivot O2 at the origin, rocker pivot O4 at ``(ground_length, 0)``; joints O2 (ground, crank),
  A (crank, coupler), B (coupler, rocker), O4 (ground, rocker).
* Body frames: origin at the body's first joint, x toward its second: crank O2->A, coupler A->B, rocker O4->B;
  y 90 deg counter-clockwise from x. Centres of mass ``*_com`` are body-frame points (default mid-link).
* Branch ``"open"``: B to the left of the directed line A->O4, ``(O4 - A) x (B - A) > 0`` (B above the line
  O2-O4 at theta = 0); ``"crossed"``: the mirror assembly, B to the right. The sign cannot change over a
  revolution (it would need the coupler and the rocker collinear, a toggle the validation refuses).
* Counterweights may sit on any moving body (``Counterweight.body``): a point mass at ``(a, b)`` from that
  body's centre of mass in its frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

from ._validate import Interval, require_finite, require_nonnegative, require_positive
from .contact_laws import CONTACT_LAWS as _LAW_TABLE

__all__ = [
    "CLEARANCE_RANGE",
    "CONTACT_LAWS",
    "CONTACT_STIFFNESS_RANGE",
    "DAMPING_RATIO_RANGE",
    "EXPONENT_RANGE",
    "FRICTION_RANGE",
    "FRICTION_VELOCITY_RANGE",
    "OMEGA_RANGE",
    "PIN_RADIUS_RANGE",
    "REFERENCE_DESIGNS",
    "RESTITUTION_RANGE",
    "SEED_TABLE2_DESIGNS",
    "ClearanceJoint",
    "ContactModel",
    "Counterweight",
    "FourBar",
    "OperatingConditions",
    "Scenario",
    "SliderCrank",
    "preset",
]

CONTACT_LAWS = tuple(_LAW_TABLE)
"""Names of the contact laws (the table is :data:`clearance_env.contact.CONTACT_LAWS`)."""
ContactLawName = Literal["kv", "kv-eq32", "ln"]

# Allowed ranges: the one statement each, used by the validation below, the TOML schema's help and checked
# against the docs (tests/test_ranges.py).
CONTACT_STIFFNESS_RANGE = Interval(1e3, 1e15)
"""ContactModel.stiffness: k [N/m] or K [N/m^n]."""
DAMPING_RATIO_RANGE = Interval(0.0, 10.0)
"""ContactModel.damping_ratio [-]."""
FRICTION_RANGE = Interval(0.0, 2.0)
"""ContactModel.friction: mu [-]."""
FRICTION_VELOCITY_RANGE = Interval(1e-6, 1.0)
"""ContactModel.friction_velocity: v_eps [m/s]."""
RESTITUTION_RANGE = Interval(0.0, 1.0, low_open=True)
"""ContactModel.restitution: c_r [-]."""
EXPONENT_RANGE = Interval(1.0, 3.0)
"""ContactModel.exponent: n [-]."""
CLEARANCE_RANGE = Interval(1e-7, 1e-2)
"""ClearanceJoint.clearance: e [m]."""
PIN_RADIUS_RANGE = Interval(0.0, 0.1)
"""ClearanceJoint.pin_radius: r_p [m]."""


def _require_finite(owner: str, name: str, value: float) -> float:
    return require_finite(f"{owner}.{name}", value)


def _require_positive(owner: str, name: str, value: float) -> float:
    return require_positive(f"{owner}.{name}", value)


def _require_nonnegative(owner: str, name: str, value: float) -> float:
    return require_nonnegative(f"{owner}.{name}", value)


def _require_range(owner: str, name: str, value: float, low: float, high: float) -> float:
    v = _require_finite(owner, name, value)
    if not low <= v <= high:
        raise ValueError(f"{owner}.{name} = {value!r} must lie in [{low:g}, {high:g}]")
    return v


def _set(obj: object, name: str, value: object) -> None:
    object.__setattr__(obj, name, value)


MAX_COUPLER_SINE = 0.985
"""Largest ``(|s| + l2) / l3``: the coupler angle stays below ~80 deg over a revolution."""


@dataclass(frozen=True)
class SliderCrank:
    """Geometry and inertia of the offset slider-crank (seed Table 1)."""

    crank_length: float = 0.051
    """l2: crank pivot O to crank pin A [m]."""
    coupler_length: float = 0.152
    """l3: crank pin A to slider pin B [m]."""
    offset: float = 0.051
    """s: the slider moves on the line y = s [m]; any sign, with |s| + l2 <= 0.985 l3 (coupler angle <= 80 deg)."""
    crank_mass: float = 0.114
    """m2 [kg]; centre of mass at mid-length."""
    coupler_mass: float = 0.341
    """m3 [kg]; centre of mass at mid-length."""
    slider_mass: float = 0.341
    """m4 [kg]; a point mass at B."""
    crank_inertia: float | None = None
    """Centroidal moment of inertia of the crank [kg m^2]; None gives m2 l2^2 / 12."""
    coupler_inertia: float | None = None
    """Centroidal moment of inertia of the coupler [kg m^2]; None gives m3 l3^2 / 12."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        for name in ("crank_length", "coupler_length", "crank_mass", "coupler_mass", "slider_mass"):
            _set(self, name, _require_positive(own, name, getattr(self, name)))
        _set(self, "offset", _require_finite(own, "offset", self.offset))
        if self.crank_inertia is None:
            _set(self, "crank_inertia", self.crank_mass * self.crank_length**2 / 12.0)
        if self.coupler_inertia is None:
            _set(self, "coupler_inertia", self.coupler_mass * self.coupler_length**2 / 12.0)
        for name in ("crank_inertia", "coupler_inertia"):
            _set(self, name, _require_positive(own, name, getattr(self, name)))
        reach = abs(self.offset) + self.crank_length
        if reach >= self.coupler_length:
            raise ValueError(
                f"{own} cannot assemble over a full revolution: |offset| + crank_length = {reach:.6g} m "
                f"must be < coupler_length = {self.coupler_length:.6g} m (otherwise |s - y_A| >= l3 at "
                "some crank angle)"
            )
        if reach > MAX_COUPLER_SINE * self.coupler_length:
            raise ValueError(
                f"{own} passes too close to a singular position: |offset| + crank_length = {reach:.6g} m must be "
                f"<= {MAX_COUPLER_SINE:g} coupler_length = {MAX_COUPLER_SINE * self.coupler_length:.6g} m "
                "(coupler angle <= 80 deg; near 90 deg the coupler rate 1/cos(phi) diverges)"
            )

    # The mechanism protocol used by Scenario (FourBar and the general Linkage provide the same three members).
    @property
    def moving_bodies(self) -> dict[str, float]:
        """Moving bodies and the length that scales a counterweight's arm on each [m] (the slider: l3)."""
        return {"crank": self.crank_length, "coupler": self.coupler_length, "slider": self.coupler_length}

    @property
    def revolute_joints(self) -> tuple[str, ...]:
        """Names of the revolute joints (a clearance can sit at any of them)."""
        return ("O2", "A", "B")

    @property
    def balancing_mass_scale(self) -> float:
        """Moving mass except the crank, coupler + slider [kg]: the scale of the counterweight mass bound."""
        return self.coupler_mass + self.slider_mass


MIN_TRANSMISSION_ANGLE_DEG = 20.0
"""Smallest transmission angle of a :class:`FourBar` over a revolution [deg]: the angle mu between coupler and
rocker at B must stay within [20, 160] deg. At mu = 0 or 180 deg (a toggle, reached at the Grashof change point
s + l = p + q) the coupler and rocker rates 1/sin(mu) diverge; 20 deg keeps them below 2.9 times their
well-conditioned value."""


def _transmission_angles(l2: float, l3: float, l4: float, l1: float) -> tuple[float, float]:
    """Transmission angle mu [rad] at theta = 0 and theta = pi (its extremes over a revolution).

    The diagonal A-O4 has length ``d(theta)^2 = l1^2 + l2^2 - 2 l1 l2 cos(theta)`` (monotone on [0, pi]) and
    ``cos(mu) = (l3^2 + l4^2 - d^2) / (2 l3 l4)``, so mu is extreme where d is: theta = 0 and theta = pi. Values
    outside [-1, 1] (no assembly) are returned as NaN.
    """

    def mu(d: float) -> float:
        c = (l3 * l3 + l4 * l4 - d * d) / (2.0 * l3 * l4)
        return math.acos(c) if -1.0 <= c <= 1.0 else math.nan

    return mu(abs(l1 - l2)), mu(l1 + l2)


def _assembly_gaps(l2: float, l3: float, l4: float, l1: float) -> list[tuple[float, float]]:
    """Open intervals of crank angle [deg] where the four-bar cannot assemble (one centred on 0 is ``(-a, a)``).

    It assembles iff the diagonal ``d(theta) = |A - O4|``, ``d^2 = l1^2 + l2^2 - 2 l1 l2 cos(theta)``, lies in
    ``[|l3 - l4|, l3 + l4]``; d grows monotonically from theta = 0 to 180 deg, so a gap is centred on 0 deg
    (d too short) or on 180 deg (d too long), with its ends where d meets the bound.
    """

    def crossing(bound: float) -> float:
        c = (l1 * l1 + l2 * l2 - bound * bound) / (2.0 * l1 * l2)
        return math.degrees(math.acos(min(1.0, max(-1.0, c))))

    gaps = []
    if abs(l1 - l2) < abs(l3 - l4):
        a = crossing(abs(l3 - l4))
        gaps.append((-a, a))  # centred on 0 deg: (-a, a) means (360 - a, 360) and [0, a)
    if l1 + l2 > l3 + l4:
        b = crossing(l3 + l4)
        gaps.append((b, 360.0 - b))
    return gaps


@dataclass(frozen=True)
class FourBar:
    """Geometry and inertia of a crank-rocker four-bar (O2 at the origin, O4 at ``(ground_length, 0)``).

    The defaults are the four-bar of ``examples/four_bar.toml``. The crank must be the shortest link and the
    linkage Grashof (``s + l <= p + q``) so that the crank turns through full revolutions; the transmission angle
    must stay within [MIN_TRANSMISSION_ANGLE_DEG, 180 - MIN_TRANSMISSION_ANGLE_DEG] deg over the revolution
    (closed form, :func:`_transmission_angles`), which also keeps the linkage away from the change point.

    The ``None`` defaults of the inertias and centres of mass are resolved to numbers when the object is made, so
    ``dataclasses.replace(fourbar, coupler_length=...)`` keeps the earlier coupler inertia and centre of mass;
    pass them as ``None`` again to have them recomputed (as for :class:`SliderCrank`'s inertias).
    """

    crank_length: float = 0.051
    """l2: O2 to the crank pin A [m]."""
    coupler_length: float = 0.152
    """l3: A to B [m]."""
    rocker_length: float = 0.127
    """l4: O4 to B [m]."""
    ground_length: float = 0.140
    """l1: O2 to O4, along +x [m]."""
    crank_mass: float = 0.114
    """m2 [kg]."""
    coupler_mass: float = 0.341
    """m3 [kg]."""
    rocker_mass: float = 0.285
    """m4 [kg]."""
    crank_inertia: float | None = None
    """Centroidal moment of inertia of the crank [kg m^2]; None gives m2 l2^2 / 12."""
    coupler_inertia: float | None = None
    """Centroidal moment of inertia of the coupler [kg m^2]; None gives m3 l3^2 / 12."""
    rocker_inertia: float | None = None
    """Centroidal moment of inertia of the rocker [kg m^2]; None gives m4 l4^2 / 12."""
    crank_com: tuple[float, float] | None = None
    """Crank centre of mass in the crank frame (origin O2, x toward A) [m]; None: mid-link (l2/2, 0)."""
    coupler_com: tuple[float, float] | None = None
    """Coupler centre of mass in the coupler frame (origin A, x toward B) [m]; None: mid-link (l3/2, 0)."""
    rocker_com: tuple[float, float] | None = None
    """Rocker centre of mass in the rocker frame (origin O4, x toward B) [m]; None: mid-link (l4/2, 0)."""
    branch: Literal["open", "crossed"] = "open"
    """``"open"``: B left of the line A->O4 (above O2-O4 at theta = 0); ``"crossed"``: the mirror assembly."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        lengths = ("crank_length", "coupler_length", "rocker_length", "ground_length")
        for name in (*lengths, "crank_mass", "coupler_mass", "rocker_mass"):
            _set(self, name, _require_positive(own, name, getattr(self, name)))
        for body, length in (
            ("crank", "crank_length"),
            ("coupler", "coupler_length"),
            ("rocker", "rocker_length"),
        ):
            inertia, mass = f"{body}_inertia", f"{body}_mass"
            if getattr(self, inertia) is None:
                _set(self, inertia, getattr(self, mass) * getattr(self, length) ** 2 / 12.0)
            _set(self, inertia, _require_positive(own, inertia, getattr(self, inertia)))
            com = f"{body}_com"
            value = getattr(self, com)
            if value is None:
                value = (0.5 * getattr(self, length), 0.0)
            try:
                cx, cy = value
            except (TypeError, ValueError):
                raise ValueError(f"{own}.{com} = {value!r} must be a body-frame point (x, y) [m]") from None
            _set(self, com, (_require_finite(own, f"{com}[0]", cx), _require_finite(own, f"{com}[1]", cy)))
        if not isinstance(self.branch, str) or self.branch not in ("open", "crossed"):
            raise ValueError(f"{own}.branch = {self.branch!r} must be 'open' or 'crossed'")
        l2, l3, l4, l1 = self.crank_length, self.coupler_length, self.rocker_length, self.ground_length
        sorted_lengths = sorted((l1, l2, l3, l4))
        s, p, q, big = sorted_lengths
        if l2 > s or s + big > p + q:
            if s + big > p + q:
                which = "s + l > p + q (non-Grashof: no link turns fully)"
            else:
                shortest = {l1: "ground", l3: "coupler", l4: "rocker"}[s]
                which = f"the {shortest} is the shortest link, not the crank" + (
                    " (a double crank)" if shortest == "ground" else ""
                )
            gaps = _assembly_gaps(l2, l3, l4, l1)
            consequence = (
                "it cannot assemble at crank angles "
                + " and ".join(f"({a:.4g}, {b:.4g}) deg" for a, b in gaps)
                + ", so the crank cannot be driven through a full revolution"
                if gaps
                else "only crank-rockers are supported"
            )
            raise ValueError(
                f"{own} is not a crank-rocker (Grashof s + l <= p + q with the crank shortest): {which} "
                f"(lengths crank {l2:.6g}, coupler {l3:.6g}, rocker {l4:.6g}, ground {l1:.6g} m; s + l = "
                f"{s + big:.6g}, p + q = {p + q:.6g}); {consequence}"
            )
        low = math.radians(MIN_TRANSMISSION_ANGLE_DEG)
        for theta_deg, mu in zip((0.0, 180.0), _transmission_angles(l2, l3, l4, l1), strict=True):
            if not low <= mu <= math.pi - low:
                mu_text = "undefined (no assembly)" if math.isnan(mu) else f"{math.degrees(mu):.4g} deg"
                raise ValueError(
                    f"{own} passes too close to a toggle (change point or dead centre of the rocker): at crank "
                    f"angle {theta_deg:g} deg the transmission angle is {mu_text}, it must stay within "
                    f"[{MIN_TRANSMISSION_ANGLE_DEG:g}, {180 - MIN_TRANSMISSION_ANGLE_DEG:g}] deg "
                    f"(Grashof margin p + q - (s + l) = {p + q - s - big:.6g} m)"
                )

    @property
    def sigma(self) -> float:
        """Branch sign: +1 for ``"open"``, -1 for ``"crossed"``."""
        return 1.0 if self.branch == "open" else -1.0

    @property
    def transmission_angle_range(self) -> tuple[float, float]:
        """Extremes of the transmission angle over a revolution, at theta = 0 and theta = pi [rad]."""
        return _transmission_angles(
            self.crank_length, self.coupler_length, self.rocker_length, self.ground_length
        )

    @property
    def moving_bodies(self) -> dict[str, float]:
        """Moving bodies and their lengths (the scale of a counterweight's arm on each) [m]."""
        return {"crank": self.crank_length, "coupler": self.coupler_length, "rocker": self.rocker_length}

    @property
    def revolute_joints(self) -> tuple[str, ...]:
        """Names of the revolute joints (a clearance can sit at any of them)."""
        return ("O2", "A", "B", "O4")

    @property
    def balancing_mass_scale(self) -> float:
        """Moving mass except the crank, coupler + rocker [kg]: the scale of the counterweight mass bound."""
        return self.coupler_mass + self.rocker_mass


@dataclass(frozen=True)
class Counterweight:
    """Balancing point mass on a moving body (on the coupler: the seed's design variables b1, b2, b3)."""

    mass: float = 0.0
    """m [kg], >= 0."""
    a: float = 0.0
    """Position along the body's x axis (coupler: A -> B) from the body's centre of mass [m]."""
    b: float = 0.0
    """Position perpendicular to the body's x axis (90 deg CCW) from its centre of mass [m]."""
    body: str = "coupler"
    """The moving body that carries it (``"crank"``, ``"coupler"``, ``"rocker"``, ``"slider"``, or a body of a
    general linkage); checked against the mechanism in :class:`Scenario`."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        if not isinstance(self.body, str) or not self.body:
            raise ValueError(
                f"{own}.body = {self.body!r} must be the name of a moving body (a non-empty string)"
            )
        _set(self, "mass", _require_nonnegative(own, "mass", self.mass))
        _set(self, "a", _require_finite(own, "a", self.a))
        _set(self, "b", _require_finite(own, "b", self.b))

    @property
    def balancing_inertia(self) -> float:
        """Y0 = m (a^2 + b^2) [kg m^2], the seed's objective (eq. 4)."""
        return self.mass * (self.a**2 + self.b**2)


@dataclass(frozen=True)
class ContactModel:
    """Contact force law at the clearance joint (the laws and their table live in :mod:`clearance_env.contact`).

    ``law``:
      * ``"kv"`` (default): Kelvin-Voigt on the normal penetration, F_n = max(0, k delta + c delta_dot).
      * ``"kv-eq32"``: the seed's eq. (32) literally: spring on the penetration plus a damper on the
        full relative velocity of the journal centre (normal and tangential).
      * ``"ln"``: Lankarani-Nikravesh, F_n = K delta^n (1 + 3 (1 - c_r^2) / 4 * delta_dot / delta_dot^-),
        delta_dot^- the normal approach speed at the start of the contact.

    Any law may add regularized Coulomb friction (``friction`` > 0), see :mod:`clearance_env.contact`.
    """

    law: ContactLawName = "kv"
    """One of ``"kv"``, ``"kv-eq32"``, ``"ln"``."""
    stiffness: float | None = None
    """k [N/m] for the Kelvin-Voigt laws (default 1e8); K [N/m^n] for ``"ln"`` (default 1e11); in [1e3, 1e15]."""
    damping_ratio: float = 0.1
    """zeta [-] for the Kelvin-Voigt laws: c = 2 zeta sqrt(k m_eff), m_eff the cycle-mean M0."""
    damping: float | None = None
    """c [N s/m]: an explicit damping coefficient that overrides ``damping_ratio`` (Kelvin-Voigt laws)."""
    restitution: float = 0.9
    """c_r [-], coefficient of restitution for ``"ln"``, in (0, 1]."""
    exponent: float = 1.5
    """n [-], force exponent for ``"ln"`` (Hertz: 1.5), in [1, 3]."""
    friction: float = 0.0
    """mu [-], Coulomb friction coefficient of the joint, in [0, 2] (0: frictionless, the default)."""
    friction_velocity: float = 1e-3
    """v_eps [m/s], regularization velocity of the friction law, in [1e-6, 1]."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        if not isinstance(self.law, str) or self.law not in _LAW_TABLE:
            raise ValueError(f"{own}.law = {self.law!r} is not a known contact law; allowed: {CONTACT_LAWS}")
        if self.stiffness is None:
            _set(self, "stiffness", _LAW_TABLE[self.law].default_stiffness)
        _set(
            self, "stiffness", _require_range(own, "stiffness", self.stiffness, *CONTACT_STIFFNESS_RANGE[:2])
        )
        _set(
            self,
            "damping_ratio",
            _require_range(own, "damping_ratio", self.damping_ratio, *DAMPING_RATIO_RANGE[:2]),
        )
        if self.damping is not None:
            _set(self, "damping", _require_nonnegative(own, "damping", self.damping))
        _set(self, "friction", _require_range(own, "friction", self.friction, *FRICTION_RANGE[:2]))
        _set(
            self,
            "friction_velocity",
            _require_range(own, "friction_velocity", self.friction_velocity, *FRICTION_VELOCITY_RANGE[:2]),
        )
        cr = _require_finite(own, "restitution", self.restitution)
        if not RESTITUTION_RANGE.contains(cr):
            raise ValueError(f"{own}.restitution = {self.restitution!r} must lie in {RESTITUTION_RANGE}")
        _set(self, "restitution", cr)
        n = _require_finite(own, "exponent", self.exponent)
        if not EXPONENT_RANGE.contains(n):
            raise ValueError(f"{own}.exponent = {self.exponent!r} must lie in {EXPONENT_RANGE}")
        _set(self, "exponent", n)


@dataclass(frozen=True)
class ClearanceJoint:
    """The revolute joint with radial clearance (default A: the crank pin in the coupler's big end)."""

    clearance: float = 5.0e-5
    """e: radial clearance = journal radius - pin radius [m], in [1e-7, 1e-2]."""
    contact: ContactModel = field(default_factory=ContactModel)
    """Contact law and its parameters."""
    pin_radius: float = 0.0
    """r_p: radius of the crank pin [m], in [0, 0.1]; it enters only the joint friction (the sliding velocity of
    the links' relative rotation and the friction moment). 0: Haines' point journal."""
    name: str = "A"
    """Name of the clearance joint (slider-crank: O2, A, B; four-bar: O2, A, B, O4); checked in :class:`Scenario`."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(
                f"{own}.name = {self.name!r} must be the name of a revolute joint (a non-empty string)"
            )
        _set(self, "clearance", _require_range(own, "clearance", self.clearance, *CLEARANCE_RANGE[:2]))
        _set(self, "pin_radius", _require_range(own, "pin_radius", self.pin_radius, *PIN_RADIUS_RANGE[:2]))
        if not isinstance(self.contact, ContactModel):
            raise ValueError(f"{own}.contact = {self.contact!r} must be a ContactModel")


MAX_OMEGA = 1e4
"""Largest crank speed [rad/s] accepted (about 1600 revolutions a second)."""
OMEGA_RANGE = Interval(0.0, MAX_OMEGA, low_open=True)
"""OperatingConditions.omega [rad/s]."""


@dataclass(frozen=True)
class OperatingConditions:
    """Operating point of the mechanism."""

    omega: float = 100.0
    """Constant crank speed [rad/s], in (0, 1e4] (counter-clockwise)."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        _set(self, "omega", _require_positive(own, "omega", self.omega))
        if self.omega > MAX_OMEGA:
            raise ValueError(f"{own}.omega = {self.omega!r} must lie in (0, {MAX_OMEGA:g}] rad/s")


MAX_COUNTERWEIGHT_MASS_RATIO = 100.0
"""Largest counterweight mass as a multiple of the moving mass except the crank (slider-crank: coupler + slider;
four-bar: coupler + rocker)."""
MAX_COUNTERWEIGHT_ARM_RATIO = 10.0
"""Largest |a|, |b| of a counterweight as a multiple of the length of the body that carries it."""

_MECHANISM_PROTOCOL = ("moving_bodies", "revolute_joints", "balancing_mass_scale")


@dataclass(frozen=True)
class _MechanismInfo:
    """What Scenario checks against: moving bodies (name -> arm length scale [m]), revolute joints, mass scale."""

    bodies: dict[str, float]
    revolute_joints: tuple[str, ...]
    mass_scale: float


def _linkage_info(obj: object) -> _MechanismInfo | None:
    """The protocol derived from a general linkage description (``bodies`` with named ``points``, ``joints``,
    ``driver``): a body's length is the largest distance between its frame origin and its points (a body with no
    extent, e.g. a slider block, takes the longest body's), revolute joints are the joints without a guide, and the
    mass scale is the moving mass except the driven body's."""
    try:
        bodies, joints, driver = obj.bodies, obj.joints, obj.driver  # type: ignore[attr-defined]
        lengths = {}
        for body in bodies:
            pts = [(0.0, 0.0), *(tuple(map(float, p)) for p in body.points.values())]
            lengths[str(body.name)] = max(math.dist(a, b) for a in pts for b in pts)
        longest = max(lengths.values())
        lengths = {k: (v if v > 0.0 else longest) for k, v in lengths.items()}
        revolutes = tuple(str(j.name) for j in joints if not hasattr(j, "guide"))
        scale = sum(float(b.mass) for b in bodies if b.name != driver.body)
    except (AttributeError, TypeError, ValueError):
        return None
    total = sum(float(b.mass) for b in bodies)
    return _MechanismInfo(lengths, revolutes, scale if scale > 0.0 else total)


def _mechanism_info(obj: object) -> _MechanismInfo | None:
    """A SliderCrank, a FourBar, any object with the mechanism protocol, or a general Linkage; None otherwise."""
    if isinstance(obj, type):
        return None
    if isinstance(obj, (SliderCrank, FourBar)) or all(hasattr(obj, name) for name in _MECHANISM_PROTOCOL):
        return _MechanismInfo(
            dict(obj.moving_bodies),  # type: ignore[attr-defined]
            tuple(obj.revolute_joints),  # type: ignore[attr-defined]
            float(obj.balancing_mass_scale),  # type: ignore[attr-defined]
        )
    return _linkage_info(obj)


def _check_counterweight(label: str, cw: Counterweight, mechanism: object, info: _MechanismInfo) -> None:
    bodies = info.bodies
    if cw.body not in bodies:
        raise ValueError(
            f"{label}.body = {cw.body!r} is not a moving body of the {type(mechanism).__name__}; "
            f"allowed: {tuple(bodies)}"
        )
    scale = info.mass_scale
    m_max = MAX_COUNTERWEIGHT_MASS_RATIO * scale
    if cw.mass > m_max:
        raise ValueError(
            f"{label}.mass = {cw.mass!r} must lie in [0, {m_max:.4g}] kg "
            f"({MAX_COUNTERWEIGHT_MASS_RATIO:g} x (moving mass except the crank = {scale:.4g} kg))"
            if not isinstance(mechanism, SliderCrank)
            else f"{label}.mass = {cw.mass!r} must lie in [0, {m_max:.4g}] kg "
            f"({MAX_COUNTERWEIGHT_MASS_RATIO:g} x (coupler mass + slider mass))"
        )
    length = float(bodies[cw.body])
    r_max = MAX_COUNTERWEIGHT_ARM_RATIO * length
    for name in ("a", "b"):
        if abs(getattr(cw, name)) > r_max:
            what = "coupler length" if isinstance(mechanism, SliderCrank) else f"{cw.body} length"
            raise ValueError(
                f"{label}.{name} = {getattr(cw, name)!r} must lie in [-{r_max:.4g}, {r_max:.4g}] m "
                f"({MAX_COUNTERWEIGHT_ARM_RATIO:g} x {what})"
            )


@dataclass(frozen=True)
class Scenario:
    """Everything that defines one analysis: mechanism, counterweights, clearance joint, operation.

    ``counterweight`` is the design counterweight (the design vector ``(m, a, b)``, on the coupler by default);
    ``extra_counterweights`` are fixed ones on any moving body. Each must sit on a moving body of the mechanism,
    within ``MAX_COUNTERWEIGHT_MASS_RATIO`` (100) times the moving mass except the crank (slider-crank: coupler +
    slider) and within ``MAX_COUNTERWEIGHT_ARM_RATIO`` (10) lengths of its body from the body's centre of mass.
    The clearance joint ``joint.name`` must be a revolute joint of the mechanism.

    ``extra_joints`` are further clearance joints beside ``joint`` (each its own clearance, contact law and pin
    radius; every one on a revolute joint of the mechanism, all names distinct). Only the rigid simulator takes
    them (:mod:`clearance_env.rigid_multi`); the other models refuse them. :attr:`clearance_joints` is
    ``(joint, *extra_joints)``. The ``with_*`` helpers change ``joint`` alone, the top-level :attr:`clearance`
    is ``joint``'s.
    """

    mechanism: SliderCrank | FourBar = field(default_factory=SliderCrank)
    """The mechanism: a SliderCrank, a FourBar, or a general linkage description."""
    counterweight: Counterweight = field(default_factory=Counterweight)
    joint: ClearanceJoint = field(default_factory=ClearanceJoint)
    operating: OperatingConditions = field(default_factory=OperatingConditions)
    extra_counterweights: tuple[Counterweight, ...] = ()
    """Fixed counterweights besides the design one, on any moving body."""
    extra_joints: tuple[ClearanceJoint, ...] = ()
    """Further clearance joints beside ``joint`` (rigid simulator only), names distinct from each other and from
    ``joint.name``; empty (the default): the single clearance joint ``joint``."""

    def __post_init__(self) -> None:
        info = _mechanism_info(self.mechanism)
        if info is None:
            raise ValueError(
                f"Scenario.mechanism = {self.mechanism!r} must be a SliderCrank, a FourBar or a Linkage"
            )
        for name, cls in (
            ("counterweight", Counterweight),
            ("joint", ClearanceJoint),
            ("operating", OperatingConditions),
        ):
            if not isinstance(getattr(self, name), cls):
                raise ValueError(f"Scenario.{name} = {getattr(self, name)!r} must be a {cls.__name__}")
        extras = self.extra_counterweights
        if not isinstance(extras, (tuple, list)) or not all(isinstance(c, Counterweight) for c in extras):
            raise ValueError(f"Scenario.extra_counterweights = {extras!r} must be a tuple of Counterweight")
        _set(self, "extra_counterweights", tuple(extras))
        mech = self.mechanism
        _check_counterweight("Counterweight", self.counterweight, mech, info)
        for i, cw in enumerate(self.extra_counterweights):
            _check_counterweight(f"Scenario.extra_counterweights[{i}]", cw, mech, info)
        joints = info.revolute_joints
        if self.joint.name not in joints:
            raise ValueError(
                f"ClearanceJoint.name = {self.joint.name!r} is not a revolute joint of the "
                f"{type(mech).__name__}; allowed: {joints}"
            )
        more = self.extra_joints
        if not isinstance(more, (tuple, list)) or not all(isinstance(j, ClearanceJoint) for j in more):
            raise ValueError(
                f"Scenario.extra_joints = {more!r} must be a tuple of ClearanceJoint (further clearance joints; "
                f"allowed names: {joints})"
            )
        _set(self, "extra_joints", tuple(more))
        seen = [self.joint.name]
        for i, j in enumerate(self.extra_joints):
            if j.name not in joints:
                raise ValueError(
                    f"Scenario.extra_joints[{i}].name = {j.name!r} is not a revolute joint of the "
                    f"{type(mech).__name__}; allowed: {joints}"
                )
            if j.name in seen:
                raise ValueError(
                    f"Scenario.extra_joints[{i}].name = {j.name!r} repeats a clearance joint (names in use: "
                    f"{tuple(seen)}); each revolute joint has at most one clearance, allowed: {joints}"
                )
            seen.append(j.name)

    @property
    def clearance_joints(self) -> tuple[ClearanceJoint, ...]:
        """Every clearance joint: ``joint`` first, then ``extra_joints``."""
        return (self.joint, *self.extra_joints)

    @property
    def clearance_joint_names(self) -> tuple[str, ...]:
        """Names of :attr:`clearance_joints`, in their order."""
        return tuple(j.name for j in self.clearance_joints)

    @property
    def counterweights(self) -> tuple[Counterweight, ...]:
        """All counterweights: the design one first, then the extra ones."""
        return (self.counterweight, *self.extra_counterweights)

    @property
    def omega(self) -> float:
        """Crank speed [rad/s]."""
        return self.operating.omega

    @property
    def clearance(self) -> float:
        """Radial clearance e [m]."""
        return self.joint.clearance

    def only_joint(self, name: str) -> Scenario:
        """A copy with clearance at the clearance joint ``name`` alone (the others ideal): ``joint`` that one of
        :attr:`clearance_joints`, ``extra_joints`` empty."""
        for j in self.clearance_joints:
            if j.name == name:
                return replace(self, joint=j, extra_joints=())
        raise ValueError(
            f"joint = {name!r} is not a clearance joint of the scenario; allowed: {self.clearance_joint_names}"
        )

    def with_design(self, mass: float, a: float, b: float) -> Scenario:
        """A copy with the design counterweight ``(mass, a, b)`` (on the same body; the coupler by default)."""
        return replace(self, counterweight=Counterweight(mass, a, b, body=self.counterweight.body))

    def with_omega(self, omega: float) -> Scenario:
        """A copy at crank speed ``omega`` [rad/s]."""
        return replace(self, operating=OperatingConditions(omega))

    def with_clearance(self, clearance: float) -> Scenario:
        """A copy with radial clearance ``clearance`` [m] (same contact law)."""
        return replace(self, joint=replace(self.joint, clearance=clearance))

    def with_pin_radius(self, pin_radius: float) -> Scenario:
        """A copy with crank-pin radius ``pin_radius`` [m] (enters the joint friction only)."""
        return replace(self, joint=replace(self.joint, pin_radius=pin_radius))

    def with_contact(self, **changes: object) -> Scenario:
        """A copy whose contact model has the given fields changed (e.g. ``stiffness=1e10``)."""
        return replace(self, joint=replace(self.joint, contact=replace(self.joint.contact, **changes)))


#: Counterweights of the seed's Table 2 (optimal designs for margins 0.0, 1.0, 1.4).
SEED_TABLE2_DESIGNS: dict[str, Counterweight] = {
    "margin-0.0": Counterweight(0.0980, 0.0004, 0.0002),
    "margin-1.0": Counterweight(0.1500, -0.0873, -0.0197),
    "margin-1.4": Counterweight(0.1605, -0.1177, -0.0542),
}

#: The four reference designs (docs/reference-scenario.md): the original mechanism and the seed's Table 2.
REFERENCE_DESIGNS: dict[str, Counterweight] = {"original": Counterweight(), **SEED_TABLE2_DESIGNS}

_PRESETS = ("paper",)


def preset(name: str = "paper") -> Scenario:
    """The named reference scenario; ``"paper"`` is seed Table 1 at 100 rad/s (docs/reference-scenario.md)."""
    if name != "paper":
        raise ValueError(f"unknown preset {name!r}; allowed: {_PRESETS}")
    return Scenario()
