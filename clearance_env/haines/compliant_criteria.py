r"""Criteria that place a flypast of the mechanism on the COMPLIANT threshold h1*(h3, h2; Pi, zeta[, law]).

At a flypast the contact law of the scenario enters Haines' problem through two dimensionless groups
(:func:`clearance_env.haines.compliant.contact_groups`)::

    Pi   = sqrt(k / M0) T = sqrt(k e / F0)         ("kv", "kv-eq32"; sqrt(K e^n / F0) for "ln")
    zeta = c / (2 sqrt(k M0))                      (damping ratio on the flypast's own M0; 0 for "ln")

with ``T``, ``F0``, ``M0`` of the flypast (:mod:`clearance_env.haines.hparams`) and ``k``, ``c`` of the
contact resolved for the scenario (:func:`clearance_env.contact.resolve_contact`: ``c = 2 zeta_sim sqrt(k
m_eff)``, ``m_eff`` the cycle-mean M0, so ``zeta = zeta_sim sqrt(m_eff / M0)``). Friction is not part of the
flypast problem (both charts are frictionless).

A *criterion* turns (flypast, groups) into a threshold ``h1*_compliant`` and derives everything else from it,
so that the margin and the prediction always agree in sign::

    physical_margin_compliant        = h1 / h1*_compliant - 1
    contact_lost_predicted_compliant = physical_margin_compliant < 0

* ``"solver"`` (:class:`SolverCriterion`, every law): ``h1*_compliant`` is the outermost root in h1 of the
  continuous contact indicator, solved directly at the flypast's ``(h3, h2, Pi, zeta)``
  (:func:`clearance_env.haines.compliant.h1_threshold_compliant`; ~10 ms median, up to ~0.5 s). Contact is
  kept for every h1 above it. Where the search finds no root (contact kept at every scan point down to
  ``h1 = kept_down_to``) the threshold is that lowest kept scan point, an upper bound of any root (as in the
  shipped compliant chart); where contact is lost up to the search's h1 = 64 the threshold is +inf
  (margin -1). A failed search is reported (``success`` False, ``message``), its threshold and margin are
  NaN and contact loss is predicted (the safe side).
* ``"chart"`` (:class:`ChartCriterion`, law "kv" only): ``h1*_compliant`` from the shipped Kelvin-Voigt table
  (:func:`clearance_env.haines.compliant_chart.shipped_compliant_surface`), conservative (default) or raw.
  Microseconds, but an interpolation: against directly solved thresholds at cell mid-points the raw surface
  is below the solved value at 49 % of them (5th / 50th / 95th percentile of ``h1*_surface / h1*_solved - 1``:
  -8 % / 0 % / +17 %), the conservative one at none (+16 % / +53 % / +274 %). Points outside the table
  (``h3 > 0.95``, ``Pi < 2``, ``zeta`` outside [0, 0.3]) raise ``ValueError`` naming the flypast; other laws
  raise ``ValueError``.

``margin_compliant`` (the counterpart of the seed's ``f(h1, h2) - h3``, a margin measured in h3) is not
defined and is ``None``: the seed's margin is the distance in h3 to a surface ``h3 = f(h1, h2)`` that is
monotone in h1 (the rigid chart takes a running maximum of h1* over h3 to make it so). The compliant
threshold is not monotone in h3 (loss islands open and close with h3, Pi and zeta), so a running maximum
would give an h3 margin that disagrees in sign with the physical margin wherever a loss island lies at a
smaller h3; the signed distance to the nearest root in h3 instead would need threshold solves along h3
(the solver criterion) with no guarantee against islands narrower than the scan; and the table stops at
h3 = 0.95, so h3 margins of the seed's size (1.0, 1.4) could not be represented. The physical margin is
the compliant chart's margin.

Adding a criterion (e.g. one that simulates a window around the flypast): a class with the
:class:`CompliantCriterion` interface and one entry in :data:`COMPLIANT_CRITERIA`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, Protocol

from ..contact import ResolvedContact, cycle_mean_inertia, resolve_contact
from .compliant import (
    CompliantContact,
    CompliantThresholdSettings,
    FlypastScales,
    contact_groups,
    h1_threshold_compliant,
)

if TYPE_CHECKING:
    from ..params import Scenario
    from .compliant_chart import CompliantSurface

__all__ = [
    "COMPLIANT_CRITERIA",
    "ChartCriterion",
    "CompliantCriterion",
    "CompliantPrediction",
    "SolverCriterion",
    "compliant_criterion",
    "scenario_contact",
]

_SOLVER_H1_CAP = 64.0
"""Largest h1 the outermost-root search tries (:func:`clearance_env.haines.flypast.outermost_root_search`)."""


@dataclass(frozen=True)
class CompliantPrediction:
    """One flypast on the compliant threshold, by one criterion (module docstring)."""

    criterion: str
    """Criterion that made it: "solver", "chart-conservative", "chart-raw", ..."""
    contact: CompliantContact | None
    """Pi and the local zeta (None when the flypast's force rate vanishes: no group)."""
    h1_threshold: float
    """h1*_compliant [-] (+inf: lost up to the search's cap; NaN: failed search)."""
    physical_margin: float
    """h1 / h1*_compliant - 1 [-]."""
    contact_lost_predicted: bool
    """physical_margin < 0 (True as well when the criterion failed)."""
    success: bool = True
    message: str = "ok"

    @property
    def margin(self) -> None:
        """The seed-style margin in h3 is not defined on the compliant chart (module docstring)."""
        return None

    @property
    def pi(self) -> float:
        return math.nan if self.contact is None else self.contact.pi

    @property
    def zeta(self) -> float:
        return math.nan if self.contact is None else self.contact.zeta


class CompliantCriterion(Protocol):
    """Interface of a compliant criterion: the predictions of every flypast of one design."""

    name: str

    def predict(
        self, flypasts: Sequence[FlypastScales], contact: ResolvedContact
    ) -> tuple[CompliantPrediction, ...]:
        """One prediction per flypast, in order, for the resolved contact of the scenario."""
        ...


def scenario_contact(scenario: Scenario) -> ResolvedContact:
    """The scenario's contact law resolved with its default effective mass (the simulators' resolution)."""
    return resolve_contact(
        scenario.joint.contact, scenario.clearance, cycle_mean_inertia(scenario), scenario.joint.pin_radius
    )


def _prediction(
    name: str, ct: CompliantContact, h1: float, h1s: float, ok: bool, msg: str
) -> CompliantPrediction:
    if not ok or math.isnan(h1s):
        return CompliantPrediction(name, ct, math.nan, math.nan, True, False, msg)
    pm = h1 / h1s - 1.0
    return CompliantPrediction(name, ct, h1s, pm, bool(pm < 0.0), True, msg)


def _no_group(name: str, fp: FlypastScales) -> CompliantPrediction | None:
    """The prediction of a flypast without a finite h1 (vanishing force rate: no loss), else None."""
    if math.isfinite(fp.h1):
        return None
    return CompliantPrediction(name, None, math.nan, math.inf, False, True, "force rate vanishes: no group")


@dataclass(frozen=True)
class SolverCriterion:
    """``h1*_compliant`` solved directly at every flypast (every law; module docstring)."""

    settings: CompliantThresholdSettings | None = None
    """Search settings (default: those of the shipped compliant chart)."""

    name: ClassVar[str] = "solver"

    def predict(
        self, flypasts: Sequence[FlypastScales], contact: ResolvedContact
    ) -> tuple[CompliantPrediction, ...]:
        out = []
        for fp in flypasts:
            none = _no_group(self.name, fp)
            if none is not None:
                out.append(none)
                continue
            ct = contact_groups(fp, contact)
            th = h1_threshold_compliant(fp.h3, fp.h2, ct, self.settings)
            if th.success:
                msg = "ok" if th.method == "direct" else th.message
                out.append(_prediction(self.name, ct, fp.h1, th.h1_threshold, True, msg))
            elif math.isfinite(th.kept_down_to):
                msg = (
                    f"no root: contact kept down to h1 = {th.kept_down_to:.4g} (threshold = that upper bound)"
                )
                out.append(_prediction(self.name, ct, fp.h1, th.kept_down_to, True, msg))
            elif th.message.startswith("contact lost up to") and fp.h1 < _SOLVER_H1_CAP:
                out.append(_prediction(self.name, ct, fp.h1, math.inf, True, th.message))
            else:
                out.append(_prediction(self.name, ct, fp.h1, math.nan, False, f"search failed: {th.message}"))
        return tuple(out)


@dataclass(frozen=True)
class ChartCriterion:
    """``h1*_compliant`` from the shipped Kelvin-Voigt table ("kv" only; module docstring)."""

    conservative: bool = True
    """The conservative surface (never below the solved threshold at the study's mid-points) or the raw "
    "one."""
    surface: CompliantSurface | None = None
    """A surface to use instead of the shipped one (then ``conservative`` only labels it)."""

    name: ClassVar[str] = "chart"

    @property
    def label(self) -> str:
        return "chart-conservative" if self.conservative else "chart-raw"

    def predict(
        self, flypasts: Sequence[FlypastScales], contact: ResolvedContact
    ) -> tuple[CompliantPrediction, ...]:
        from .compliant_chart import shipped_compliant_surface

        if contact.law != "kv":
            raise ValueError(
                f"compliant criterion 'chart': the contact law is {contact.law!r}, but the compliant "
                f"chart is "
                "tabulated for 'kv' only; use the criterion 'solver'"
            )
        s = self.surface if self.surface is not None else shipped_compliant_surface(self.conservative)
        out = []
        for fp in flypasts:
            none = _no_group(self.label, fp)
            if none is not None:
                out.append(none)
                continue
            ct = contact_groups(fp, contact)
            try:
                h1s = float(s.h1_threshold(fp.h3, fp.h2, ct.pi, ct.zeta))
            except ValueError as exc:
                raise ValueError(
                    f"flypast at {fp.crank_angle_deg:.3f} deg (h3 = {fp.h3:.4g}, Pi = {ct.pi:.4g}, zeta = "
                    f"{ct.zeta:.4g}) is outside the compliant chart: {exc}; use the criterion 'solver'"
                ) from None
            out.append(_prediction(self.label, ct, fp.h1, h1s, True, "ok"))
        return tuple(out)


COMPLIANT_CRITERIA: dict[str, Callable[[], CompliantCriterion]] = {
    "solver": SolverCriterion,
    "chart": ChartCriterion,
}
"""Criteria by name (their default settings); the one place where a new criterion is registered."""


def compliant_criterion(criterion: str | CompliantCriterion) -> CompliantCriterion:
    """The criterion named ``criterion`` (one of :data:`COMPLIANT_CRITERIA`), or ``criterion`` itself."""
    if isinstance(criterion, str):
        try:
            return COMPLIANT_CRITERIA[criterion]()
        except KeyError:
            raise ValueError(
                f"compliant = {criterion!r} is not a compliant criterion; allowed: "
                f"{tuple(COMPLIANT_CRITERIA)} "
                "or None"
            ) from None
    if not callable(getattr(criterion, "predict", None)) or not isinstance(
        getattr(criterion, "name", None), str
    ):
        raise ValueError(f"compliant = {criterion!r} must be a criterion name or have .name and .predict()")
    return criterion
