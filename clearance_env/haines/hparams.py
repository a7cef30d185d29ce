r"""Flypasts of the nominal bearing force and Haines' dimensionless parameters (seed eq. 1).

A *flypast* is an instant of closest approach of the nominal bearing-force vector ``R(t)`` to the origin: a root
of ``g = R . dR/dtheta`` where ``g`` changes sign from - to + (a local minimum of ``|R|``). ``R`` is the nominal
reaction at the scenario's clearance joint (``scenario.joint.name``, any revolute joint): the force on the joint's
second body from its first, e.g. at the slider-crank's A the force on the coupler from the crank pin
(:func:`clearance_env.nominal.bearing_force`); ``M`` below is the generalized inertia seen at that joint (the 2x2
effective mass of the rest of the mechanism for a relative displacement there, driver prescribed, other joints
ideal; docs/models/haines.md, "Any joint"). Every flypast of a revolution is bracketed on an adaptively refined
grid of crank angles and refined by the Illinois rule to ``xtol``; ``dR/dtheta`` is exact (complex step), so the
located instants and the h-parameters do not depend on the sampling grid. The numerical core is compiled
(:mod:`clearance_env.haines.search`).

At a flypast (docs: conventions)::

    u = R*/|R*|,   v = unit vector of the part of dR/dt perpendicular to u  (so Rdot_v* > 0)
    R_u* = |R*|,   Rdot_v* = (dR/dt) . v
    T  = (e M0 / Rdot_v*)^(1/3)   (time scale),    F0 = Rdot_v* T   (force scale)
    h1 = R_u* / F0 = R_u* / (Rdot_v*^(2/3) e^(1/3) M0^(1/3))
    h2 = 2 eta [deg] in (-180, 180],  eta = angle from u (towards v) to the major principal axis of M_A
       = atan2(M_uv, (M_uu - M_vv)/2),  M_A written in the (u, v) frame
    h3 = eps = Mohr-circle radius / M0 of M_A

Convention notes. The seed prints ``e^(2/3)`` in h1; that is not dimensionless. Scaling the relative
motion ``e M_A y'' = R - F_n y_hat`` by ``T`` and ``F0`` gives ``e^(1/3)``, used here. The (u, v) frame
follows the force: it is right-handed when the force turns counter-clockwise and left-handed when it
turns clockwise, and the dimensionless flypast equation of :mod:`clearance_env.haines.flypast` is written
in that frame, so the threshold h1*(h3, h2) applies unchanged to both senses. The seed's own h2 sign and
axis convention is not recoverable from its text, and its Table 2 h2 values are not reproduced by this
(or any tried) convention.

Chart prediction (seed eqs. 5, 33). Each flypast is placed on Haines' chart
(:mod:`clearance_env.haines.surface`, the shipped threshold surface by default): ``margin = f(h1, h2) - h3``
(the largest design margin M with ``Y1 = h3 + M - f <= 0``), ``h1_threshold = h1*_chart(h3, h2)``,
``physical_margin = h1 / h1_threshold - 1`` and ``contact_lost_predicted = margin < 0``; ``extrapolated`` flags a
flypast whose h3 lies above the chart's largest solved eccentricity (0.95 for the shipped chart), where the
threshold is the chart's linear extension, not solved physics. The critical flypast is the one with the smallest
margin.

Compliant chart (on request: ``haines_parameters(scenario, compliant="solver" | "chart")``). Each flypast
also gets the contact groups ``Pi`` and ``zeta`` (local) of the scenario's contact law and its place on the
compliant threshold ``h1*_compliant(h3, h2; Pi, zeta)``: ``physical_margin_compliant = h1 / h1*_compliant -
1`` and ``contact_lost_predicted_compliant = physical_margin_compliant < 0``, by the criterion named
(:mod:`clearance_env.haines.compliant_criteria`: "solver" solves the threshold at the flypast, every law;
"chart" reads the shipped Kelvin-Voigt table). ``margin_compliant`` is None: a seed-style margin in h3 is
not defined on the compliant chart (same module). The default (``compliant=None``) computes none of this and
costs what the rigid chart costs (the environments call it at every step).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..mechanism.compiled import CompiledMechanism
from ..params import Scenario
from ._mechanism import clearance_joint_name, scenario_mechanism, scenario_mechanism_and_key
from .search import (
    FLYPAST_COLUMNS,
    MAX_FLYPASTS,
    find_flypast_angles,
    haines_table,
    haines_table_batch,
    nominal_track,
    stack_mechanisms,
)

if TYPE_CHECKING:
    from .compliant_criteria import CompliantCriterion, CompliantPrediction
    from .surface import ThresholdSurface

__all__ = [
    "Flypast",
    "HainesAnalysis",
    "find_flypasts",
    "flypast_from_row",
    "haines_parameters",
    "haines_parameters_batch",
    "place_on_chart",
    "place_on_compliant",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Flypast:
    """Conditions at one flypast and its Haines parameters."""

    crank_angle: float
    """theta* [rad] in [0, 2 pi)."""
    Ru: float
    """R_u* = |R*| [N]."""
    Rdot_v: float
    """Rdot_v* [N/s] (> 0 by the choice of v)."""
    M0: float
    """Mohr-circle centre of M_A at theta* [kg]."""
    h1: float
    h2: float
    """[deg], in (-180, 180]."""
    h3: float
    u: FloatArray = field(repr=False)
    """Unit vector along R* in the fixed frame."""
    v: FloatArray = field(repr=False)
    """Unit vector along the perpendicular force rate in the fixed frame."""
    generalized_inertia: FloatArray = field(repr=False)
    """M_A at theta* in the fixed frame [kg]."""
    time_scale: float = 0.0
    """T = (e M0 / Rdot_v*)^(1/3) [s]."""
    force_scale: float = 0.0
    """F0 = Rdot_v* T [N]."""
    h1_threshold: float = math.nan
    """h1*_chart(h3, h2) [-]: the chart keeps contact for h1 >= it (NaN until placed on a chart)."""
    margin: float = math.nan
    """Chart margin f(h1, h2) - h3 [-] (seed eq. 33: the largest M with h3 + M - f <= 0)."""
    physical_margin: float = math.nan
    """h1 / h1_threshold - 1 [-]: h1 >= (1 + physical_margin) h1*_chart."""
    contact_lost_predicted: bool = False
    """True when the chart predicts contact loss (margin < 0)."""
    extrapolated: bool = False
    """True when h3 lies above the chart's largest solved eccentricity: threshold and margins are extrapolated."""
    compliant: CompliantPrediction | None = field(default=None, repr=False)
    """The flypast on the compliant threshold (None unless asked for: "
    "``haines_parameters(compliant=...)``)."""

    @property
    def crank_angle_deg(self) -> float:
        """theta* [deg] in [0, 360)."""
        return float(np.degrees(self.crank_angle))

    @property
    def turns_counterclockwise(self) -> bool:
        """True when the force direction turns counter-clockwise at the flypast ((u, v) right-handed)."""
        return bool(self.u[0] * self.v[1] - self.u[1] * self.v[0] > 0.0)

    def as_dict(self) -> dict[str, float]:
        """JSON-ready summary."""
        return {
            "crank_angle_deg": self.crank_angle_deg,
            "Ru": self.Ru,
            "Rdot_v": self.Rdot_v,
            "M0": self.M0,
            "h1": self.h1,
            "h2": self.h2,
            "h3": self.h3,
            "time_scale": self.time_scale,
            "force_scale": self.force_scale,
            "turns_ccw": self.turns_counterclockwise,
            "h1_threshold": self.h1_threshold,
            "margin": self.margin,
            "physical_margin": self.physical_margin,
            "contact_lost_predicted": self.contact_lost_predicted,
            "extrapolated": self.extrapolated,
            **self._compliant_dict(),
        }

    def _compliant_dict(self) -> dict[str, float | bool | str | None]:
        c = self.compliant
        if c is None:
            keys = ("Pi", "zeta", "compliant_criterion", "h1_threshold_compliant", "margin_compliant")
            keys += ("physical_margin_compliant", "contact_lost_predicted_compliant", "compliant_message")
            return dict.fromkeys(keys)
        return {
            "Pi": c.pi,
            "zeta": c.zeta,
            "compliant_criterion": c.criterion,
            "h1_threshold_compliant": c.h1_threshold,
            "margin_compliant": c.margin,
            "physical_margin_compliant": c.physical_margin,
            "contact_lost_predicted_compliant": c.contact_lost_predicted,
            "compliant_message": c.message,
        }


@dataclass(frozen=True)
class HainesAnalysis:
    """All flypasts of one revolution and the critical one."""

    flypasts: tuple[Flypast, ...]
    critical: int
    """Index of the critical flypast: the smallest chart margin."""
    clearance: float
    """e [m]."""
    omega: float
    """[rad/s]."""
    compliant_criterion: str | None = None
    """Compliant criterion the flypasts were placed with: "solver", "chart-conservative", "chart-raw", ...
    (None: not placed)."""
    joint: str = "A"
    """Name of the clearance joint whose nominal reaction and generalized inertia the flypasts are of."""

    @property
    def critical_flypast(self) -> Flypast:
        return self.flypasts[self.critical]

    @property
    def critical_compliant(self) -> int | None:
        """Index of the flypast with the smallest compliant physical margin (a failed one counts as the
        smallest); None when the compliant quantities were not computed."""
        if self.compliant_criterion is None:
            return None
        pm = [f.compliant.physical_margin if f.compliant is not None else math.nan for f in self.flypasts]
        return int(np.argmin([-math.inf if math.isnan(v) else v for v in pm]))


def find_flypasts(
    scenario: Scenario, *, n_samples: int = 720, xtol: float = 1e-13, max_refinements: int = 40
) -> FloatArray:
    """Crank angles [rad] of every flypast (local minimum of |R|, R the nominal reaction at the scenario's
    clearance joint) in one revolution, sorted.

    The ``n_samples`` grid is refined adaptively (8 sub-intervals a round) wherever an interval is
    wider than the local flypast width ``|R| / |dR/dtheta|`` or hides a min-max pair of ``|R|^2``
    (cubic Hermite test), so flypasts narrower than the grid are not missed
    (:func:`clearance_env.haines.search.find_flypast_angles`).
    """
    cm = scenario_mechanism(scenario)
    return _find_flypasts(scenario, cm, nominal_track(cm), n_samples, xtol, max_refinements)


def _check_samples(n_samples: int) -> None:
    if int(n_samples) != n_samples or n_samples < 8:
        raise ValueError(f"n_samples = {n_samples!r} must be an integer >= 8")


def _find_flypasts(
    scenario: Scenario,
    cm: CompiledMechanism,
    track: np.ndarray,
    n_samples: int,
    xtol: float,
    max_refinements: int,
) -> FloatArray:
    _check_samples(n_samples)
    omega = float(scenario.omega)
    return find_flypast_angles(omega, cm, track, int(n_samples), float(xtol), int(max_refinements))


def flypast_from_row(row: np.ndarray, **placement: Any) -> Flypast:
    """A :class:`Flypast` from one row of :func:`clearance_env.haines.search.flypast_table`.

    ``placement``: more fields of :class:`Flypast` (the chart threshold, margins, prediction).
    """
    c = dict(zip(FLYPAST_COLUMNS, row.tolist(), strict=True))
    m = np.array([[c["M11"], c["M12"]], [c["M12"], c["M22"]]])
    return Flypast(
        crank_angle=c["crank_angle"],
        Ru=c["Ru"],
        Rdot_v=c["Rdot_v"],
        M0=c["M0"],
        h1=c["h1"],
        h2=c["h2"],
        h3=c["h3"],
        u=np.array([c["u_x"], c["u_y"]]),
        v=np.array([c["v_x"], c["v_y"]]),
        generalized_inertia=m,
        time_scale=c["time_scale"],
        force_scale=c["force_scale"],
        **placement,
    )


def place_on_chart(flypast: Flypast, surface: ThresholdSurface) -> Flypast:
    """``flypast`` with its chart threshold, margins and prediction (seed eqs. 5, 33)."""
    if not math.isfinite(flypast.h1):
        return replace(flypast, h1_threshold=math.nan, margin=math.inf, physical_margin=math.inf)
    margin = float(surface.margin(flypast.h1, flypast.h2, flypast.h3))
    h1s = float(surface.h1_threshold(flypast.h3, flypast.h2))
    return replace(
        flypast,
        h1_threshold=h1s,
        margin=margin,
        physical_margin=flypast.h1 / h1s - 1.0,
        contact_lost_predicted=bool(margin < 0.0),
        extrapolated=bool(flypast.h3 > surface.eps_max),
    )


def _analysis(table: np.ndarray, scenario: Scenario, surface: ThresholdSurface) -> HainesAnalysis:
    """Flypasts of one design from its table rows, placed on the chart in one vectorized call."""
    if table.shape[0] == 0:
        raise ValueError(
            "no flypast found: the nominal bearing force magnitude has no local minimum over the revolution "
            "(Haines' criterion does not apply to this design)"
        )
    h1, h2, h3 = table[:, 4], table[:, 5], table[:, 6]
    finite = np.isfinite(h1)
    margin = np.full(h1.shape, math.inf)
    h1s = np.full(h1.shape, math.nan)
    if finite.any():
        margin[finite] = surface.margin(h1[finite], h2[finite], h3[finite])
        h1s[finite] = surface.h1_threshold(h3[finite], h2[finite])
    physical = np.where(finite, h1 / h1s, math.inf) - 1.0
    flypasts = tuple(
        flypast_from_row(
            row,
            h1_threshold=float(h1s[k]),
            margin=float(margin[k]),
            physical_margin=float(physical[k]),
            contact_lost_predicted=bool(margin[k] < 0.0),
            extrapolated=bool(h3[k] > surface.eps_max),
        )
        for k, row in enumerate(table)
    )
    return HainesAnalysis(
        flypasts,
        int(np.argmin(margin)),
        float(scenario.clearance),
        scenario.omega,
        joint=clearance_joint_name(scenario),
    )


def place_on_compliant(
    analysis: HainesAnalysis, scenario: Scenario, compliant: str | CompliantCriterion
) -> HainesAnalysis:
    """``analysis`` of ``scenario`` with every flypast placed on the compliant threshold by ``compliant``
    (a name of :data:`clearance_env.haines.compliant_criteria.COMPLIANT_CRITERIA` or a criterion)."""
    from .compliant_criteria import compliant_criterion, scenario_contact

    crit = compliant_criterion(compliant)
    predictions = crit.predict(analysis.flypasts, scenario_contact(scenario))
    flypasts = tuple(replace(f, compliant=p) for f, p in zip(analysis.flypasts, predictions, strict=True))
    return replace(analysis, flypasts=flypasts, compliant_criterion=str(getattr(crit, "label", crit.name)))


def _check_compliant(compliant: object) -> None:
    if compliant is not None:  # fail before the flypast search, naming the argument
        from .compliant_criteria import compliant_criterion

        compliant_criterion(compliant)  # type: ignore[arg-type]


def haines_parameters_batch(
    scenarios: list[Scenario],
    *,
    n_samples: int = 720,
    xtol: float = 1e-13,
    surface: ThresholdSurface | None = None,
    compliant: str | CompliantCriterion | None = None,
) -> list[HainesAnalysis]:
    """:func:`haines_parameters` of many scenarios, the flypast searches in one compiled call.

    Identical, flypast for flypast, to calling :func:`haines_parameters` on each scenario (the compliant
    placement, when asked for, runs design by design).
    """
    _check_compliant(compliant)
    if surface is None:
        from .surface import shipped_surface

        surface = shipped_surface()
    if not scenarios:
        return []
    cms: list[CompiledMechanism] = []
    groups: dict[tuple[object, ...], list[int]] = {}
    for i, sc in enumerate(scenarios):  # one compiled call per mechanism structure (one group in practice)
        cm, key = scenario_mechanism_and_key(sc)
        cms.append(cm)
        groups.setdefault(key, []).append(i)
    out: list[HainesAnalysis | None] = [None] * len(scenarios)
    for idx in groups.values():
        if len(idx) == 1:  # one design (the environments' step): no stack, the kernels of haines_table_batch
            sc, cm = scenarios[idx[0]], cms[idx[0]]
            table = haines_table(
                float(sc.omega), cm, nominal_track(cm), float(sc.clearance), int(n_samples), float(xtol), 40
            )
            results = [(idx[0], table, table.shape[0] if table.shape[0] <= MAX_FLYPASTS else -1)]
        else:
            stack = stack_mechanisms([cms[i] for i in idx], check=False)
            tracks = np.array([nominal_track(cms[i]) for i in idx])
            omega = np.array([float(scenarios[i].omega) for i in idx])
            clearance = np.array([float(scenarios[i].clearance) for i in idx])
            tables, counts = haines_table_batch(
                stack, tracks, omega, clearance, int(n_samples), float(xtol), 40
            )
            results = list(zip(idx, tables, counts, strict=True))
        for i, tab, n in results:
            if n < 0:
                raise ValueError(
                    f"more than {MAX_FLYPASTS} flypasts in one revolution: the force history is degenerate"
                )
            sc = scenarios[i]
            ha = _analysis(tab[:n], sc, surface)
            out[i] = ha if compliant is None else place_on_compliant(ha, sc, compliant)
    return out  # type: ignore[return-value]


def haines_parameters(
    scenario: Scenario,
    *,
    n_samples: int = 720,
    xtol: float = 1e-13,
    surface: ThresholdSurface | None = None,
    compliant: str | CompliantCriterion | None = None,
) -> HainesAnalysis:
    """Flypasts of one revolution with their h-parameters (seed eq. 1, docs: conventions).

    Parameters
    ----------
    scenario : the design, joint and operating point.
    n_samples, xtol : crank-angle grid of the flypast search and root tolerance [rad].
    surface : rigid threshold surface (default: the shipped chart); the critical flypast is the one with the
        smallest chart margin.
    compliant : None (default, fast: no compliant quantities), ``"solver"`` (the compliant threshold solved
        at each flypast, every contact law), ``"chart"`` (the shipped Kelvin-Voigt table, conservative
        surface; "kv" only) or a criterion object (e.g.
        ``clearance_env.haines.compliant_criteria.ChartCriterion(conservative=False)``).

    Examples
    --------
    >>> from clearance_env.params import preset
    >>> fp = haines_parameters(preset("paper"), compliant="chart").critical_flypast
    >>> fp.compliant.contact_lost_predicted == (fp.compliant.physical_margin < 0)
    True
    """
    _check_compliant(compliant)
    if surface is None:
        from .surface import shipped_surface

        surface = shipped_surface()
    ha = _haines_of(scenario, scenario_mechanism(scenario), n_samples, xtol, surface)
    return ha if compliant is None else place_on_compliant(ha, scenario, compliant)


def _haines_of(
    scenario: Scenario, cm: CompiledMechanism, n_samples: int, xtol: float, surface: ThresholdSurface
) -> HainesAnalysis:
    """The flypasts of ``scenario`` (its operating point, clearance and joint name) on the compiled mechanism
    ``cm`` (the scenario's own, or the same mechanism compiled another way: the tests compare the kinds)."""
    _check_samples(n_samples)
    omega, e = float(scenario.omega), float(scenario.clearance)
    table = haines_table(omega, cm, nominal_track(cm), e, int(n_samples), float(xtol), 40)
    return _analysis(table, scenario, surface)
