r"""Balancing quantities of a mechanism and the classic closed-form balancing counterweights.

Quantities (:func:`balancing_quantities`), from a nominal analysis sampled at equally spaced crank angles over one
revolution (constant crank speed ``omega``):

* shaking force ``F_s`` (the resultant force the mechanism exerts on the ground): peak ``max |F_s|`` and RMS
  ``sqrt(mean |F_s|^2)`` [N];
* shaking moment ``M_s`` about the crank pivot (O2, the origin; motor reaction included): peak ``max |M_s|`` and
  RMS ``sqrt(mean M_s^2)`` [N m];
* driving-torque fluctuation ``max tau - min tau`` [N m];
* the peak magnitude of the reaction at every joint [N].

At constant speed every inertial force is proportional to ``omega^2``, so over an envelope of speeds the extremes
are those at the largest speed; :func:`four_bar_balancing_over_speeds` evaluates each speed all the same.

Full shaking-force balance of the four-bar (Berkof and Lowen, 1969)
-------------------------------------------------------------------
The shaking force is minus the second time derivative of ``m_tot r_G``, the first mass moment of the moving
bodies; it vanishes at every angle iff the total centre of mass is stationary. In complex notation, with unit
vectors ``e_i = exp(i angle_i)`` of the body frames (crank O2->A, coupler A->B, rocker O4->B), lumped body masses
``M_i`` (counterweights included) and centres of mass ``C_i`` (complex, body frame, from the body's first joint)::

    m_tot r_G = M2 C2 e2 + M3 (l2 e2 + C3 e3) + M4 (l1 + C4 e4)

and the loop ``l2 e2 + l3 e3 = l1 + l4 e4`` eliminates ``e3``::

    m_tot r_G = e2 (M2 C2 + M3 l2 (1 - C3 / l3)) + e4 (M4 C4 + M3 C3 l4 / l3) + M3 C3 l1 / l3 + M4 l1

``e2`` and ``e4`` are independent functions of the crank angle, so the force balance holds iff

    M2 C2 = -M3 l2 (1 - C3 / l3),        M4 C4 = -M3 C3 l4 / l3                                   (BL)

:func:`four_bar_full_force_balance` meets (BL) with one counterweight on the crank and one on the rocker, of given
masses, for any coupler (its own counterweights included). The classic side effect is that the joint forces,
the driving torque and the shaking moment grow; :func:`four_bar_balancing` quantifies it.

Rotating balance of the slider-crank
------------------------------------
The same first-moment argument for the slider-crank (B on the guide ``y = s``): the coupler's mass moment is
``M3 (1 - C3 / l3) l2 e2 + M3 (C3 / l3) B``, so a crank counterweight with ``M2 C2 = -M3 l2 (1 - C3 / l3)``
(:func:`slider_crank_rotating_balance`) cancels everything that rotates with the crank, and the shaking force left
is that of the reciprocating part, ``F_s = -(M3 C3 / l3 + m4) x_B''`` (complex product; ``x_B''`` along the guide).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .mechanism.four_bar import four_bar_nominal, lumped_bodies
from .params import (
    MAX_COUNTERWEIGHT_ARM_RATIO,
    MAX_COUNTERWEIGHT_MASS_RATIO,
    Counterweight,
    FourBar,
    SliderCrank,
)

__all__ = [
    "BalancingQuantities",
    "balancing_quantities",
    "four_bar_balancing",
    "four_bar_balancing_over_speeds",
    "four_bar_full_force_balance",
    "slider_crank_rotating_balance",
]


@dataclass(frozen=True)
class BalancingQuantities:
    """Balancing figures of one revolution at one crank speed (definitions in the module docstring)."""

    omega: float
    """Crank speed [rad/s]."""
    shaking_force_peak: float
    """max |F_s| [N]."""
    shaking_force_rms: float
    """sqrt(mean |F_s|^2) [N]."""
    shaking_moment_peak: float
    """max |M_s| about O2 [N m]."""
    shaking_moment_rms: float
    """sqrt(mean M_s^2) about O2 [N m]."""
    torque_fluctuation: float
    """max tau - min tau [N m]."""
    joint_force_peaks: dict[str, float]
    """Peak |force| at each joint [N]."""


def balancing_quantities(
    omega: float,
    shaking_force: ArrayLike,
    shaking_moment: ArrayLike,
    driving_torque: ArrayLike,
    joint_forces: Mapping[str, ArrayLike],
) -> BalancingQuantities:
    """Balancing figures from nominal-analysis arrays sampled at equally spaced angles over one revolution.

    ``shaking_force`` ``(n, 2)`` [N], ``shaking_moment`` and ``driving_torque`` ``(n,)`` [N m], ``joint_forces``
    name -> ``(n, 2)`` [N]. The RMS values are the means over the samples, i.e. over the revolution when the
    samples are equally spaced in crank angle (time, at constant speed).
    """
    force = np.asarray(shaking_force, dtype=float)
    moment = np.asarray(shaking_moment, dtype=float)
    torque = np.asarray(driving_torque, dtype=float)
    if force.ndim != 2 or force.shape[1] != 2 or force.shape[0] < 2:
        raise ValueError(f"shaking_force must have shape (n, 2) with n >= 2, got {force.shape}")
    n = force.shape[0]
    for label, arr in (("shaking_moment", moment), ("driving_torque", torque)):
        if arr.shape != (n,):
            raise ValueError(f"{label} must have shape ({n},), got {arr.shape}")
    arrays = [force, moment, torque]
    peaks = {}
    for name, value in joint_forces.items():
        f = np.asarray(value, dtype=float)
        if f.shape != (n, 2):
            raise ValueError(f"joint_forces[{name!r}] must have shape ({n}, 2), got {f.shape}")
        arrays.append(f)
        peaks[str(name)] = float(np.max(np.hypot(f[:, 0], f[:, 1])))
    if not all(np.all(np.isfinite(a)) for a in arrays):
        raise ValueError("the nominal-analysis arrays must be finite")
    magnitude2 = force[:, 0] ** 2 + force[:, 1] ** 2
    return BalancingQuantities(
        omega=float(omega),
        shaking_force_peak=float(np.sqrt(magnitude2.max())),
        shaking_force_rms=float(np.sqrt(magnitude2.mean())),
        shaking_moment_peak=float(np.abs(moment).max()),
        shaking_moment_rms=float(np.sqrt(np.mean(moment**2))),
        torque_fluctuation=float(torque.max() - torque.min()),
        joint_force_peaks=peaks,
    )


def _angles(n_angles: int) -> np.ndarray:
    n = int(n_angles)
    if n != n_angles or n < 2:
        raise ValueError(f"n_angles = {n_angles!r} must be an integer >= 2")
    return np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)


def four_bar_balancing(
    fourbar: FourBar, counterweights: Iterable[Counterweight], omega: float, n_angles: int = 3600
) -> BalancingQuantities:
    """Balancing figures of the four-bar with ``counterweights`` at crank speed ``omega`` [rad/s]."""
    r = four_bar_nominal(fourbar, tuple(counterweights), omega, _angles(n_angles))
    return balancing_quantities(omega, r.shaking_force, r.shaking_moment, r.driving_torque, r.joint_forces)


def four_bar_balancing_over_speeds(
    fourbar: FourBar, counterweights: Iterable[Counterweight], omegas: Sequence[float], n_angles: int = 3600
) -> tuple[BalancingQuantities, ...]:
    """:func:`four_bar_balancing` at each speed of an envelope."""
    cws = tuple(counterweights)
    if len(omegas) == 0:
        raise ValueError("omegas must name at least one crank speed")
    return tuple(four_bar_balancing(fourbar, cws, w, n_angles) for w in omegas)


def _counterweight_for_moment(
    label: str,
    body: str,
    moment: complex,
    own_com: tuple[float, float],
    mass: float,
    length: float,
    scale: float,
) -> Counterweight:
    """The counterweight of ``mass`` whose first mass moment about the body frame's origin is ``moment``."""
    m = float(mass)
    if not (np.isfinite(m) and 0.0 < m <= MAX_COUNTERWEIGHT_MASS_RATIO * scale):
        raise ValueError(
            f"{label} = {mass!r} must lie in (0, {MAX_COUNTERWEIGHT_MASS_RATIO * scale:.4g}] kg "
            f"({MAX_COUNTERWEIGHT_MASS_RATIO:g} x the moving mass except the crank)"
        )
    position = moment / m
    a, b = position.real - own_com[0], position.imag - own_com[1]
    r_max = MAX_COUNTERWEIGHT_ARM_RATIO * length
    if max(abs(a), abs(b)) > r_max:
        raise ValueError(
            f"{label} = {m:.6g} kg is too light for the balance: the {body} counterweight would sit at (a, b) = "
            f"({a:.4g}, {b:.4g}) m from the {body}'s centre of mass, beyond the bound {r_max:.4g} m "
            f"({MAX_COUNTERWEIGHT_ARM_RATIO:g} x {body} length); it needs a first mass moment of "
            f"{abs(moment):.4g} kg m about the {body}'s first joint"
        )
    return Counterweight(m, float(a), float(b), body=body)


def four_bar_full_force_balance(
    fourbar: FourBar,
    counterweights: Iterable[Counterweight] = (),
    *,
    crank_counterweight_mass: float | None = None,
    rocker_counterweight_mass: float | None = None,
) -> tuple[Counterweight, Counterweight]:
    """Berkof-Lowen counterweights (crank, rocker) that make the four-bar's shaking force vanish (conditions BL).

    ``counterweights`` are those already on the mechanism (on the coupler, e.g. the design counterweight, or on the
    crank and rocker); the two returned counterweights are added to them. Their masses default to the crank's and
    the rocker's own mass; their positions follow from (BL). A ``ValueError`` names the counterweight whose arm
    would exceed ``MAX_COUNTERWEIGHT_ARM_RATIO`` body lengths (a heavier one is needed then).
    """
    cws = tuple(counterweights)
    crank, coupler, rocker = lumped_bodies(fourbar, cws)
    l2, l3, l4 = fourbar.crank_length, fourbar.coupler_length, fourbar.rocker_length
    c3 = complex(coupler.com_x, coupler.com_y)
    target_crank = -coupler.mass * l2 * (1.0 - c3 / l3)
    target_rocker = -coupler.mass * c3 * l4 / l3
    have_crank = crank.mass * complex(crank.com_x, crank.com_y)
    have_rocker = rocker.mass * complex(rocker.com_x, rocker.com_y)
    scale = fourbar.balancing_mass_scale
    m2 = fourbar.crank_mass if crank_counterweight_mass is None else crank_counterweight_mass
    m4 = fourbar.rocker_mass if rocker_counterweight_mass is None else rocker_counterweight_mass
    return (
        _counterweight_for_moment(
            "crank_counterweight_mass", "crank", target_crank - have_crank, fourbar.crank_com, m2, l2, scale
        ),
        _counterweight_for_moment(
            "rocker_counterweight_mass",
            "rocker",
            target_rocker - have_rocker,
            fourbar.rocker_com,
            m4,
            l4,
            scale,
        ),
    )


def slider_crank_rotating_balance(
    mechanism: SliderCrank,
    coupler_counterweight: Counterweight | None = None,
    *,
    mass: float | None = None,
) -> Counterweight:
    """The crank counterweight that balances everything rotating with the crank (module docstring).

    ``coupler_counterweight`` is the counterweight on the coupler (the design counterweight; None: none); ``mass``
    defaults to the crank's mass. The crank's centre of mass is at mid-link (:class:`SliderCrank`).
    """
    if not isinstance(mechanism, SliderCrank):
        raise ValueError(f"mechanism = {mechanism!r} must be a SliderCrank")
    if coupler_counterweight is None:
        coupler_counterweight = Counterweight()
    if coupler_counterweight.body != "coupler":
        raise ValueError(f"coupler_counterweight.body = {coupler_counterweight.body!r} must be 'coupler'")
    l2, l3 = mechanism.crank_length, mechanism.coupler_length
    m3, m = mechanism.coupler_mass, coupler_counterweight.mass
    mc = m3 + m
    c3 = (m3 * 0.5 * l3 + m * complex(0.5 * l3 + coupler_counterweight.a, coupler_counterweight.b)) / mc
    target = -mc * l2 * (1.0 - c3 / l3)
    have = mechanism.crank_mass * 0.5 * l2
    m2 = mechanism.crank_mass if mass is None else mass
    return _counterweight_for_moment(
        "mass", "crank", target - have, (0.5 * l2, 0.0), m2, l2, mechanism.balancing_mass_scale
    )
