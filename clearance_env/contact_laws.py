"""The table of the normal contact laws: names, compiled ids and the properties the simulators rely on.

A leaf module (no imports from the package): :mod:`clearance_env.params` validates ``ContactModel.law`` against
it and :mod:`clearance_env.contact` (the force laws, re-exporting everything here) compiles its ids, so the
parameters never import the contact kernels and the kernels import the parameters only for type checking. Every
consumer of a law id (the rigid, flexible and compliant-flypast kernels, the compliant chart) reads it from
:data:`CONTACT_LAWS`; adding a law is one :class:`ContactLaw` entry here and its branches in
:mod:`clearance_env.contact`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

__all__ = [
    "ADHESIVE",
    "CONTACT_LAWS",
    "KELVIN_VOIGT",
    "KELVIN_VOIGT_EQ32",
    "LANKARANI_NIKRAVESH",
    "V_IMPACT_FLOOR",
    "ContactLaw",
    "contact_law",
]

KELVIN_VOIGT = 0
"""Compiled id of ``"kv"``."""
KELVIN_VOIGT_EQ32 = 1
"""Compiled id of ``"kv-eq32"``."""
LANKARANI_NIKRAVESH = 2
"""Compiled id of ``"ln"``."""

V_IMPACT_FLOOR = 1e-4
"""Lower bound of the impact speed in the Lankarani-Nikravesh damping term [m/s]."""


def _linear(stiffness: float, exponent: float, force: float) -> float:
    return float(stiffness)


def _hertzian(stiffness: float, exponent: float, force: float) -> float:
    # dF/d delta at the static penetration delta_s = (F / K)^(1/n) under ``force``
    return float(exponent * stiffness ** (1.0 / exponent) * max(force, 0.0) ** (1.0 - 1.0 / exponent))


@dataclass(frozen=True)
class ContactLaw:
    """One normal contact law: its compiled id and the properties the simulators and charts rely on."""

    name: str
    """Name used in :class:`clearance_env.params.ContactModel` and on the command line."""
    law_id: int
    """Id the compiled kernels branch on."""
    title: str
    adhesive: bool
    """True when the normal force may pull (contact is then geometric, ``delta > 0``)."""
    damps_tangential: bool
    """True when the law's damper acts on the tangential relative velocity too."""
    default_stiffness: float
    """Default ``k`` [N/m] or ``K`` [N/m^n]."""
    stiffness_unit: str
    damping_from_ratio: bool
    """True when the damping coefficient is ``c = 2 zeta sqrt(k m_eff)`` (Kelvin-Voigt laws)."""
    linearize: Callable[[float, float, float], float]
    """``(stiffness, exponent, force) -> dF_n/d delta`` [N/m] at the static penetration under ``force``."""

    def linearized_stiffness(self, stiffness: float, exponent: float, force: float) -> float:
        """Contact stiffness [N/m] seen by small motions about the static penetration under ``force`` [N]."""
        return self.linearize(stiffness, exponent, force)


CONTACT_LAWS: dict[str, ContactLaw] = {
    law.name: law
    for law in (
        ContactLaw(
            "kv", KELVIN_VOIGT, "Kelvin-Voigt, normal damping", False, False, 1e8, "N/m", True, _linear
        ),
        ContactLaw(
            "kv-eq32",
            KELVIN_VOIGT_EQ32,
            "Kelvin-Voigt on the full relative velocity (seed eq. 32 literally)",
            True,
            True,
            1e8,
            "N/m",
            True,
            _linear,
        ),
        ContactLaw(
            "ln",
            LANKARANI_NIKRAVESH,
            "Lankarani-Nikravesh (Hertz exponent, restitution damping)",
            False,
            False,
            1e11,
            "N/m^n",
            False,
            _hertzian,
        ),
    )
}
"""The contact-law table, by name."""

ADHESIVE = tuple(law.adhesive for law in sorted(CONTACT_LAWS.values(), key=lambda c: c.law_id))
"""``ADHESIVE[law_id]``: whether the law may pull (read by the compiled kernels as a constant tuple)."""


def contact_law(name: str) -> ContactLaw:
    """The table entry of ``name`` (ValueError listing the known laws otherwise)."""
    try:
        return CONTACT_LAWS[name]
    except (KeyError, TypeError):
        raise ValueError(f"contact law {name!r} is not known; allowed: {tuple(CONTACT_LAWS)}") from None
