r"""The reward of a counterweight design: one definition for the environments, the baselines and the comparison.

A design ``x = (m, a, b)`` evaluated at some fidelity (:class:`clearance_env.design.DesignEvaluation`) scores

    r = -( w_J J / J_ref  +  w_L L  +  w_F F  +  w_M max(0, M* - M)  +  w_B F_rms / F_rms,0 )

* ``J`` the design problem's objective [kg m^2] (``Y0`` of seed eq. 4, or ``Y0 + m l_ref^2``), ``J_ref`` its
  scale (``inertia_ref``, default 1e-3 kg m^2, about the lightest design that keeps contact at the reference).
* ``L`` contact-loss events per steady revolution, ``F`` the free-flight fraction (both measured by the
  simulator). For the ``"chart"`` fidelity, which simulates nothing, ``L`` is 1 when the chart predicts loss at
  the critical flypast and ``F`` the shortfall ``max(0, -physical_margin)`` of the chart's physical margin.
* ``M`` the signed contact margin (:attr:`clearance_env.simulation.statistics.ContactStatistics.contact_margin`:
  the minimum contact force over the steady window divided by the mean nominal bearing force while contact is
  kept, minus the free-flight fraction when it is lost; the chart fidelity uses the chart's physical margin),
  ``M*`` the target margin (``target_margin``). With ``w_M > 0`` a design that keeps contact with margin
  ``M >= M*`` scores better than one that grazes (``M ~ 0``), which the loss terms alone cannot see.
* ``F_rms / F_rms,0`` the shaking-force ratio (:func:`shaking_force_ratio`): the RMS shaking force over one
  revolution of the mechanism with the design's counterweights (every counterweight of the scenario) over that of
  the bare mechanism (no counterweight), from the nominal analysis
  (:func:`clearance_env.mechanism.analysis.nominal_solution`, 360 equally spaced crank angles; constant crank
  speed, no gravity, so the ratio does not depend on the speed). It is 1 for the bare mechanism and 0 for a
  fully force-balanced one (Berkof-Lowen, :mod:`clearance_env.balancing`). ``w_B`` (``balance_weight``) is 0 by
  default, and then the term is exactly 0 and the ratio is not computed: the default reward is unchanged.
* Several clearance joints (``Scenario.extra_joints``): ``L`` is the sum of every joint's losses per revolution
  (a loss at any joint is charged), ``F`` the largest free-flight fraction and ``M`` the smallest contact margin
  over the joints (the worst joint's); with the chart fidelity ``L`` counts the joints whose chart (each joint
  with the others ideal) predicts a loss, ``F`` and ``M`` from the smallest physical margin. With one joint
  these are that joint's numbers, as above.
* A design whose evaluation failed (the simulation did not finish, or raised) is charged ``L = failure_loss``,
  ``F = failure_flight`` and ``M = -failure_flight``: a bounded, strongly penalized score, never NaN.

The terms are returned by name (``reward_inertia``, ``reward_loss``, ``reward_flight``, ``reward_margin``,
``reward_balance``) with
their sum, so that every consumer reports the same numbers.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .design import DesignEvaluation
    from .params import Scenario

__all__ = ["BALANCE_ANGLES", "RewardWeights", "contact_quantities", "reward_terms", "shaking_force_ratio"]

BALANCE_ANGLES = 360
"""Equally spaced crank angles of the shaking-force ratio's nominal analysis."""


@dataclass(frozen=True)
class RewardWeights:
    """Weights and scales of the design reward (module docstring)."""

    inertia_weight: float = 1.0
    """w_J [-], >= 0."""
    loss_weight: float = 1.0
    """w_L [-] per loss event per revolution, >= 0."""
    flight_weight: float = 10.0
    """w_F [-] per unit free-flight fraction, >= 0."""
    margin_weight: float = 10.0
    """w_M [-] per unit of contact margin below the target, >= 0."""
    target_margin: float = 0.1
    """M* [-]: contact margins at or above it cost nothing, in [0, 1]."""
    inertia_ref: float = 1e-3
    """J_ref [kg m^2], > 0."""
    balance_weight: float = 0.0
    """w_B [-] per unit of shaking-force ratio F_rms / F_rms,0, >= 0 (0: no balance term)."""
    failure_loss: float = 10.0
    """L charged to a failed evaluation [events/rev], >= 0."""
    failure_flight: float = 1.0
    """F charged to a failed evaluation [-], in [0, 1]."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        for name, low, high in (
            ("inertia_weight", 0.0, math.inf),
            ("loss_weight", 0.0, math.inf),
            ("flight_weight", 0.0, math.inf),
            ("margin_weight", 0.0, math.inf),
            ("balance_weight", 0.0, math.inf),
            ("target_margin", 0.0, 1.0),
            ("failure_loss", 0.0, math.inf),
            ("failure_flight", 0.0, 1.0),
        ):
            v = getattr(self, name)
            if not (
                isinstance(v, int | float)
                and not isinstance(v, bool)
                and math.isfinite(v)
                and low <= v <= high
            ):
                raise ValueError(f"{own}.{name} = {v!r} must be a finite number in [{low:g}, {high:g}]")
        v = self.inertia_ref
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0.0):
            raise ValueError(f"{own}.inertia_ref = {v!r} must be a finite number > 0 [kg m^2]")

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def contact_quantities(
    evaluation: DesignEvaluation | None, weights: RewardWeights
) -> tuple[float, float, float]:
    """``(L, F, M)`` of an evaluation: losses/rev, free-flight fraction (or chart shortfall), contact margin."""
    if evaluation is None or not evaluation.success:
        return weights.failure_loss, weights.failure_flight, -weights.failure_flight
    st = evaluation.statistics
    joints = getattr(evaluation, "joint_statistics", None) or {}
    if st is not None and len(joints) > 1:  # several clearance joints: every joint's losses count
        return (
            float(sum(s.loss_events_per_rev for s in joints.values())),
            float(max(s.free_flight_fraction for s in joints.values())),
            float(min(s.contact_margin for s in joints.values())),
        )
    if st is not None:
        return st.loss_events_per_rev, st.free_flight_fraction, st.contact_margin
    margins = getattr(evaluation, "joint_margins", None) or {}
    if len(margins) > 1 and all(math.isfinite(m) for m in margins.values()):  # chart, several joints
        return (
            float(sum(1.0 for m in margins.values() if m < 0.0)),
            max(0.0, -min(margins.values())),
            min(margins.values()),
        )
    pm = evaluation.chart.get("physical_margin", math.nan)
    if not math.isfinite(pm):  # no chart prediction available: a failure, not a NaN
        return weights.failure_loss, weights.failure_flight, -weights.failure_flight
    return (1.0 if evaluation.contact_lost else 0.0), max(0.0, -pm), pm


def shaking_force_ratio(scenario: Scenario, reference: float | None = None) -> float:
    """F_rms / F_rms,0 of ``scenario`` (module docstring): its mechanism with all of its counterweights over the
    bare mechanism. ``reference`` is F_rms,0 [N] when already known (it depends on the mechanism only)."""
    f_rms = shaking_force_rms(scenario.mechanism, scenario.counterweights, scenario.omega)
    f_ref = shaking_force_rms(scenario.mechanism, (), scenario.omega) if reference is None else reference
    if not (math.isfinite(f_ref) and f_ref > 0.0):
        raise ValueError(f"the bare mechanism's RMS shaking force is {f_ref!r} N: no shaking-force ratio")
    return float(f_rms / f_ref)


def shaking_force_rms(mechanism: Any, counterweights: Any, omega: float) -> float:
    """RMS shaking force [N] over one revolution at ``omega`` [rad/s] (:data:`BALANCE_ANGLES` angles)."""
    import numpy as np

    from .balancing import balancing_quantities
    from .mechanism.analysis import nominal_solution

    theta = np.linspace(0.0, 2.0 * np.pi, BALANCE_ANGLES, endpoint=False)
    sol = nominal_solution(mechanism, omega, theta, counterweights=tuple(counterweights))
    q = balancing_quantities(omega, sol.shaking_force, sol.shaking_moment, sol.driving_torque, {})
    return q.shaking_force_rms


def reward_terms(
    objective: float,
    evaluation: DesignEvaluation | None,
    weights: RewardWeights | None = None,
    *,
    shaking_force_ratio: float | None = None,
) -> dict[str, Any]:
    """The reward of one design and its named terms.

    Parameters
    ----------
    objective : float
        J of the design [kg m^2] (known even when the evaluation failed).
    evaluation : DesignEvaluation or None
        The design's evaluation (None when it raised).
    weights : RewardWeights, optional
    shaking_force_ratio : float, optional
        F_rms / F_rms,0 of the design (:func:`shaking_force_ratio`); required when ``weights.balance_weight > 0``
        (it depends on the design only, so it is charged even when the evaluation failed).

    Returns
    -------
    dict
        ``reward`` (their sum), ``reward_inertia``, ``reward_loss``, ``reward_flight``, ``reward_margin``,
        ``reward_balance`` and the quantities ``loss_events_per_rev``, ``free_flight_fraction``,
        ``contact_margin``, ``shaking_force_ratio`` (None when not given) they were computed from.
    """
    w = weights or RewardWeights()
    ratio = shaking_force_ratio
    if ratio is not None and not (isinstance(ratio, int | float) and math.isfinite(ratio) and ratio >= 0.0):
        raise ValueError(f"shaking_force_ratio = {ratio!r} must be a finite number >= 0")
    if w.balance_weight > 0.0 and ratio is None:
        raise ValueError(
            f"balance_weight = {w.balance_weight!r} > 0 needs the design's shaking_force_ratio (none given)"
        )
    loss, flight, margin = contact_quantities(evaluation, w)
    terms = {
        "reward_inertia": -w.inertia_weight * float(objective) / w.inertia_ref,
        "reward_loss": -w.loss_weight * loss,
        "reward_flight": -w.flight_weight * flight,
        "reward_margin": -w.margin_weight * max(0.0, w.target_margin - margin),
        # last, and exactly 0.0 at the default weight: the sum of the other terms is unchanged bit for bit
        "reward_balance": -w.balance_weight * ratio if w.balance_weight > 0.0 else 0.0,  # type: ignore[operator]
    }
    return {
        "reward": float(sum(terms.values())),
        **{k: float(v) for k, v in terms.items()},
        "loss_events_per_rev": float(loss),
        "free_flight_fraction": float(flight),
        "contact_margin": float(margin),
        "shaking_force_ratio": None if ratio is None else float(ratio),
    }
