r"""Haines' prediction at each of several clearance joints, every other joint taken as ideal.

Model
-----
Haines' theory (seed eq. 1, :mod:`clearance_env.haines.hparams`) describes one joint with clearance in an otherwise
ideal mechanism: the journal offset ``x`` at that joint obeys ``e M_A y'' = R(t) - F_n y_hat``, with ``R`` the
nominal (zero-clearance) reaction there and ``M_A`` the generalized inertia of the rest of the mechanism for a
relative displacement at that joint, the driver prescribed and **all other joints ideal**. For a mechanism with
clearance at the joints ``J_1, ..., J_k`` this module applies the theory to each joint separately:
:func:`joint_predictions` runs :func:`~clearance_env.haines.hparams.haines_parameters` on
``dataclasses.replace(scenario, joint=J_i)`` (the same mechanism, counterweights and operating point; clearance,
contact law and pin radius of ``J_i``), so joint ``J_i`` gets its flypasts, h1-h3, the rigid chart's verdict
(``margin = f(h1, h2) - h3 < 0``, physical margin ``h1 / h1* - 1``) and the compliant chart's
(``h1 / h1*_compliant(h3, h2; Pi, zeta) - 1 < 0``) exactly as the single-joint analysis gives them. Nothing of
the other joints' clearance enters: the nominal reaction and ``M_A`` are properties of the ideal mechanism.

A joint is predicted to lose contact when any of its flypasts is (the critical flypast: the smallest chart
margin; the compliant one: the smallest compliant physical margin).

What this neglects, and how much it matters
-------------------------------------------
A rattling joint makes the bodies move off their nominal paths: the other joints then see a reaction that is not
the nominal one (impacts of a few times the nominal load, and a changed inertia coupling), which can break contact
at a joint whose own flypasts are safe. The validity study ``python -m studies.multi_joint_validity``
(``results/multi_joint_validity.md``; docs: models/haines, "Several clearance joints") measures it on random
coupler counterweights (uniform in the design box) at the reference (50 um, Kelvin-Voigt k = 1e8 N/m, zeta 0.1,
100 rad/s), against the steady rigid multi-joint simulation (:func:`clearance_env.rigid_multi.simulate_rigid_multi`)
and each joint's single-joint simulation:

* slider-crank, clearance at A and B (500 designs): of the 181 designs whose A keeps contact alone, 104 (57 %)
  lose contact at A once B is worn too, every one of them a design whose B rattles when worn alone (104 of 150);
  of the 31 designs where both joints keep contact alone, none loses contact with both worn. The mechanism
  predicted safe when every joint is: 97.4 % agreement with the multi-joint run for the rigid chart (1 missed,
  12 false alarms), 94.0 % for the compliant chart (0 missed, 30 false alarms). A worn A also keeps B in
  contact in 25 designs whose B loses it alone.
* four-bar, clearance at A and B, and at A, B and O4 (500 designs): B and O4 lose contact alone in every design
  of the coupler-counterweight box (every design is rightly predicted to lose contact somewhere); of the 142
  designs whose A keeps contact alone, 78 (55 %) lose contact at A with B worn too, 64 (45 %) with B and O4.

Against the joint's own single-joint run the charts agree at A in 89-98 % of the designs: most missed losses at
A are B's rattle, not the chart's error about A. The per-joint chart therefore certifies a joint only when every
other clearance joint is certified too (no rattle to excite it): judge the mechanism, contact kept only when
every joint's chart says so. A predicted loss at a joint is a loss of the mechanism in nearly every design
(docs: models/haines, "Several clearance joints").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

from ..params import ClearanceJoint, Scenario
from .hparams import Flypast, HainesAnalysis, haines_parameters

if TYPE_CHECKING:
    from .compliant_criteria import CompliantCriterion
    from .surface import ThresholdSurface

__all__ = ["JointPrediction", "joint_predictions"]


def _finite_or_none(x: float | None) -> float | None:
    """JSON has no infinities or NaN: None for them."""
    return None if x is None or not math.isfinite(x) else float(x)


@dataclass(frozen=True)
class JointPrediction:
    """Haines' analysis of one clearance joint, the other joints ideal (module docstring)."""

    joint: str
    """Name of the clearance joint."""
    analysis: HainesAnalysis = field(repr=False)
    """Every flypast of one revolution at this joint, placed on the rigid (and, when asked, compliant) chart."""
    clearance: float
    """e of the joint [m]."""

    @property
    def flypasts(self) -> tuple[Flypast, ...]:
        return self.analysis.flypasts

    @property
    def critical_flypast(self) -> Flypast:
        """The flypast with the smallest rigid-chart margin."""
        return self.analysis.critical_flypast

    @property
    def rigid_loss(self) -> bool:
        """True when Haines' rigid chart predicts a loss at some flypast (chart margin < 0)."""
        return any(f.contact_lost_predicted for f in self.flypasts)

    @property
    def rigid_chart_margin(self) -> float:
        """Smallest chart margin ``f(h1, h2) - h3`` over the flypasts [-] (seed eq. 33)."""
        return float(self.critical_flypast.margin)

    @property
    def rigid_margin(self) -> float:
        """Smallest physical margin ``h1 / h1* - 1`` over the flypasts [-] (< 0: loss predicted)."""
        return float(min(f.physical_margin for f in self.flypasts))

    @property
    def compliant_criterion(self) -> str | None:
        """Compliant criterion the flypasts were placed with (None: not placed)."""
        return self.analysis.compliant_criterion

    @property
    def compliant_loss(self) -> bool | None:
        """True when the compliant chart predicts a loss at some flypast (a failed threshold counts as a loss);
        None when not placed."""
        if self.compliant_criterion is None:
            return None
        return any(f.compliant is None or f.compliant.contact_lost_predicted for f in self.flypasts)

    @property
    def compliant_margin(self) -> float | None:
        """Smallest compliant physical margin ``h1 / h1*_compliant - 1`` [-] (NaN where a threshold failed);
        None when not placed."""
        idx = self.analysis.critical_compliant
        if idx is None:
            return None
        c = self.flypasts[idx].compliant
        return math.nan if c is None else float(c.physical_margin)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (non-finite margins as None) with every flypast's
        :meth:`~clearance_env.haines.hparams.Flypast.as_dict`."""
        return {
            "joint": self.joint,
            "clearance": self.clearance,
            "rigid_loss": self.rigid_loss,
            "rigid_margin": _finite_or_none(self.rigid_margin),
            "rigid_chart_margin": _finite_or_none(self.rigid_chart_margin),
            "compliant_criterion": self.compliant_criterion,
            "compliant_loss": self.compliant_loss,
            "compliant_margin": _finite_or_none(self.compliant_margin),
            "critical": self.analysis.critical,
            "critical_compliant": self.analysis.critical_compliant,
            "flypasts": [
                {k: (_finite_or_none(v) if isinstance(v, float) else v) for k, v in f.as_dict().items()}
                for f in self.flypasts
            ],
        }


def joint_predictions(
    scenario: Scenario,
    joints: tuple[ClearanceJoint, ...],
    *,
    compliant: str | CompliantCriterion | None = "solver",
    n_samples: int = 720,
    xtol: float = 1e-13,
    surface: ThresholdSurface | None = None,
) -> dict[str, JointPrediction]:
    """Each clearance joint's flypasts and both charts' predictions, the other joints ideal.

    Parameters
    ----------
    scenario : mechanism, counterweights and operating point (``scenario.joint`` is not used).
    joints : the clearance joints (distinct names, each a revolute joint of the mechanism), in the order of the
        returned dict.
    compliant : criterion of the compliant chart (as :func:`~clearance_env.haines.hparams.haines_parameters`:
        ``"solver"``, the default of ``clearance-env hparams``; ``"chart"``; a criterion; None: rigid chart only).
    n_samples, xtol, surface : passed to :func:`~clearance_env.haines.hparams.haines_parameters`.

    Returns
    -------
    dict of str to JointPrediction
        joint name -> :class:`JointPrediction` of ``haines_parameters(replace(scenario, joint=joint))``.

    Raises
    ------
    ValueError
        ``joints`` empty, not ``ClearanceJoint``, a repeated name or one the mechanism lacks; and whatever
        :func:`~clearance_env.haines.hparams.haines_parameters` raises (no flypast, Pi out of the compliant
        solver's range), naming the joint.

    Examples
    --------
    >>> from dataclasses import replace
    >>> from clearance_env.params import preset
    >>> sc = preset("paper")
    >>> p = joint_predictions(sc, (sc.joint, replace(sc.joint, name="B")), compliant=None)
    >>> list(p)
    ['A', 'B']
    """
    if not isinstance(joints, tuple) or not joints or not all(isinstance(j, ClearanceJoint) for j in joints):
        raise ValueError(f"joints = {joints!r} must be a non-empty tuple of ClearanceJoint")
    names = [j.name for j in joints]
    if len(set(names)) != len(names):
        raise ValueError(f"joints names = {names} must be distinct")
    out: dict[str, JointPrediction] = {}
    for j in joints:
        sc = replace(
            scenario, joint=j, extra_joints=()
        )  # checks the name against the mechanism's revolute joints
        try:
            ha = haines_parameters(sc, n_samples=n_samples, xtol=xtol, surface=surface, compliant=compliant)
        except ValueError as exc:
            raise ValueError(f"clearance joint {j.name}: {exc}") from exc
        out[j.name] = JointPrediction(j.name, ha, float(j.clearance))
    return out
