r"""Simulated-flypast margin: the clearance scale at which the simulated flypast first loses contact.

The simulated flypast (:mod:`clearance_env.haines.flypast_simulation`) gives a verdict per flypast, contact
kept or lost. A design constraint needs a number that is continuous in the design and changes sign at the
verdict. This module gives one.

Definition
----------
Scale the radial clearance of the design's scenario, ``e -> s e``, everything else fixed (mechanism,
counterweight, crank speed, contact law, stiffness, damping ratio, friction). Along this path Haines'
parameters move in one direction only: ``T = (e M0 / Rdot_v*)^(1/3) ~ e^(1/3)``, so
``h1 = R_u* / (Rdot_v* T) ~ s^(-1/3)``, while ``h2``, ``h3`` and the flypast's crank angle do not depend on
``e``. The compliant contact group ``Pi = sqrt(k e / F0)`` grows as ``s^(1/3)``, and the local ``zeta`` does
not change. Let ``phi_k(s)`` be the signed contact margin of flypast ``k``'s simulated window at clearance
``s e`` (:attr:`~clearance_env.haines.flypast_simulation.FlypastSimulation.contact_margin`: the minimum
force over the mean nominal bearing force while contact is kept, minus the free-flight fraction once it is
lost, -1 for a failed run). Both branches tend to 0 at the onset of a loss, so ``phi_k`` is continuous there.
The **critical clearance scale** ``s*_k`` is the sign change of ``phi_k`` nearest to ``s = 1`` on the
bracketing path:

* contact kept at ``s = 1``: ``s`` grows by the factor ``growth`` (default 1.25, a step of 7.7 % in ``h1``)
  until the window loses contact;
* contact lost at ``s = 1``: ``s`` shrinks by the same factor until it keeps contact;

then the bracket (contact kept at its lower end, lost at its upper end) is narrowed by the Illinois rule
(regula falsi that halves the retained end's value), with a bisection step whenever two iterations have not
halved the bracket, to a width ``xtol`` (default 1e-6) in ``log s``. ``s*_k`` is the bracket's geometric
midpoint, so the simulated flypast keeps contact at the bracket's lower end and loses it at its upper end.
``phi_k`` need not be monotone: a later minimum of the force can take over as ``s`` grows, and contact can
return at a larger clearance (measured at 150 rad/s, e = 300 um, k = 5e7 N/m: lost from s = 3.1 to about 4,
kept near 4.2, lost again from 5.5 to 16). The small bracketing step finds the first sign change unless the
lost interval is narrower than one step; with a coarser step (factor 2, tried first) the margin jumped
between sign changes when the design moved by 1e-4 of its bounds.

The **margin** is the physical margin of the simulated flypast in the rigid chart's units::

    margin_k = s*_k^(1/3) - 1 = h1 / h1*_sim - 1,      h1*_sim = h1 s*_k^(-1/3),

the ``h1`` at which the simulated flypast loses contact. It is ``>= 0`` when the simulated flypast keeps
contact at the design's clearance and ``< 0`` when it loses it. With the rigid chart's threshold in place of
the simulation it would be exactly the rigid chart's physical margin ``h1 / h1*(h3, h2) - 1``, since ``h2``
and ``h3`` do not change with ``e``. A design's margin is the smallest over its flypasts.

Limits. The bracket stays within ``[min_scale, max_scale]`` (default 1e-3 and 8: margins -0.9 and +1) and
within the clearances a :class:`~clearance_env.params.JointParams` accepts (1e-7 to 1e-2 m). When no sign
change lies inside, the margin is the limit's and the result is ``censored`` ("above": no loss up to the
largest scale; "below": a loss down to the smallest). A failed window counts as a loss (``phi = -1``) and is
counted in ``failures``.

Gradient
--------
:func:`simulated_flypast_margin_gradient`: central differences in the design ``(m, a, b)`` of the active
flypast's margin (the flypast with the smallest margin, tracked by its crank angle), with steps ``step``
times the widths of the default design bounds (``DesignBounds()``: 0.3 kg, 0.4 m, 0.2 m; ``step`` = 3e-4
by default), and a forward difference where a central step would leave ``m >= 0``. That is six margin
evaluations. The margin is resolved to about ``xtol / 6`` (1.7e-6 at the default ``xtol``), which sets how
small a step can be; its curvature sets how large. Measured on the margin-1.0 design (margin +0.61, active
second flypast): the a-derivative is -53.4, -51.8, -51.6 and -51.7 /m at steps 1e-3, 3e-4, 1e-4 and 3e-5
(curvature, then resolution), and the default step's gradient matches the margin's central change along a
direction (step 1e-4) to 0.2 % (the tests check 1 %).

Cost: one window is one rigid simulation of a few tens of ``T`` (about 6-8 ms at the reference on an idle
core). A flypast's margin took 11-16 windows on the four reference designs (11 when censored above).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .._validate import require_finite
from ..params import Scenario

if TYPE_CHECKING:
    from ..rigid import IntegratorOptions
    from .flypast_simulation import FlypastSimulationSettings
    from .hparams import HainesAnalysis

__all__ = [
    "CriticalScaleSettings",
    "FlypastMargin",
    "SimulatedFlypastMargin",
    "critical_clearance_scale",
    "simulated_flypast_margin",
    "simulated_flypast_margin_gradient",
]

_MIN_CLEARANCE, _MAX_CLEARANCE = 1e-7, 1e-2
"""The clearances :class:`clearance_env.params.JointParams` accepts [m]."""


@dataclass(frozen=True)
class CriticalScaleSettings:
    """Bracketing and root finding of the critical clearance scale (module docstring)."""

    min_scale: float = 1e-3
    """Smallest clearance scale tried [-], in (0, 1)."""
    max_scale: float = 8.0
    """Largest clearance scale tried [-], in (1, 1e6] (8: the margin is at most 1)."""
    growth: float = 1.25
    """Factor between the scales of the bracketing steps [-], in (1, 100]."""
    xtol: float = 1e-5
    """Width of the final bracket in ``log s`` [-], in [1e-12, 0.1] (the margin to about ``xtol / 3``)."""
    max_windows: int = 200
    """Simulated windows allowed per flypast, in [3, 10000]."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        lo = require_finite(f"{own}.min_scale", self.min_scale)
        hi = require_finite(f"{own}.max_scale", self.max_scale)
        if not 0.0 < lo < 1.0:
            raise ValueError(f"{own}.min_scale = {lo!r} must lie in (0, 1)")
        if not 1.0 < hi <= 1e6:
            raise ValueError(f"{own}.max_scale = {hi!r} must lie in (1, 1e6]")
        g = require_finite(f"{own}.growth", self.growth)
        if not 1.0 < g <= 100.0:
            raise ValueError(f"{own}.growth = {g!r} must lie in (1, 100]")
        x = require_finite(f"{own}.xtol", self.xtol)
        if not 1e-12 <= x <= 0.1:
            raise ValueError(f"{own}.xtol = {x!r} must lie in [1e-12, 0.1]")
        n = self.max_windows
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 3 <= n <= 10000:
            raise ValueError(f"{own}.max_windows = {n!r} must be an integer in [3, 10000]")


@dataclass(frozen=True)
class FlypastMargin:
    """The critical clearance scale of one flypast and its margin (module docstring)."""

    index: int
    """Index of the flypast in the design's :class:`~clearance_env.haines.hparams.HainesAnalysis`."""
    crank_angle_deg: float
    """theta* [deg]."""
    critical_scale: float
    """s* [-]: the simulated flypast keeps contact at clearance ``s e`` below it and loses it above."""
    margin: float
    """``s*^(1/3) - 1`` [-]: >= 0 when the simulated flypast keeps contact at the design's clearance."""
    bracket: tuple[float, float]
    """(s kept, s lost) [-]: the final bracket, ``s*`` its geometric midpoint (a limit when censored)."""
    kept_at_nominal: bool
    """The simulated flypast keeps contact at ``s = 1`` (the verdict of the criterion itself)."""
    censored: str | None
    """None; "above": no loss up to the largest scale; "below": a loss down to the smallest."""
    windows: int
    """Windows simulated."""
    failures: int
    """Windows whose simulation failed (counted as losses)."""
    message: str

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        return {
            "index": self.index,
            "crank_angle_deg": self.crank_angle_deg,
            "critical_scale": self.critical_scale,
            "margin": self.margin,
            "bracket": list(self.bracket),
            "kept_at_nominal": self.kept_at_nominal,
            "censored": self.censored,
            "windows": self.windows,
            "failures": self.failures,
            "message": self.message,
        }


@dataclass(frozen=True)
class SimulatedFlypastMargin:
    """Every flypast's margin; the design's is the smallest."""

    flypasts: tuple[FlypastMargin, ...]

    @property
    def critical(self) -> FlypastMargin:
        """The flypast with the smallest margin."""
        return min(self.flypasts, key=lambda f: f.margin)

    @property
    def margin(self) -> float:
        """The design's margin [-] (>= 0: the simulated flypast keeps contact at every flypast)."""
        return self.critical.margin

    @property
    def contact_lost_predicted(self) -> bool:
        """The simulated-flypast verdict at the design's clearance (a failed window: a loss)."""
        return not all(f.kept_at_nominal for f in self.flypasts)

    def as_dict(self) -> dict[str, Any]:
        return {
            "margin": self.margin,
            "critical": self.critical.index,
            "contact_lost_predicted": self.contact_lost_predicted,
            "flypasts": [f.as_dict() for f in self.flypasts],
        }


def _nearest(analysis: HainesAnalysis, crank_angle: float) -> int:
    """Index of the flypast of ``analysis`` nearest to ``crank_angle`` [rad]."""
    angles = np.array([f.crank_angle for f in analysis.flypasts])
    return int(np.argmin(np.abs(np.angle(np.exp(1j * (angles - crank_angle))))))


class _Window:
    """``phi(log s)`` of one flypast (module docstring), counted."""

    def __init__(
        self,
        scenario: Scenario,
        crank_angle: float,
        settings: FlypastSimulationSettings | None,
        options: IntegratorOptions | None,
        limit: int,
    ) -> None:
        self.scenario, self.crank_angle = scenario, crank_angle
        self.settings, self.options, self.limit = settings, options, limit
        self.windows = self.failures = 0
        self.last_message = ""

    def __call__(self, log_s: float) -> tuple[float, bool]:
        """``(phi, kept)``: the window's contact margin and its verdict (kept: no loss event, no failure)."""
        from .flypast_simulation import simulate_flypast
        from .hparams import haines_parameters

        if self.windows >= self.limit:
            raise _Budget
        self.windows += 1
        sc = self.scenario.with_clearance(self.scenario.clearance * math.exp(log_s))
        try:
            ha = haines_parameters(sc)
        except ValueError as exc:  # no flypast at this clearance: no contact guarantee
            self.failures += 1
            self.last_message = str(exc)
            return -1.0, False
        run = simulate_flypast(sc, ha, _nearest(ha, self.crank_angle), self.settings, options=self.options)
        if not run.success:
            self.failures += 1
            self.last_message = run.message
            return -1.0, False
        if run.contact_lost:
            return -run.free_flight_fraction, False
        # kept: the force may touch zero without a loss event (below the event's resolution): phi = 0 then
        return max(run.min_force_ratio, 0.0), True


class _Budget(Exception):
    """The flypast's window budget is spent."""


def _estimate(kept: list[tuple[float, float]]) -> float:
    """Zero of ``phi`` extrapolated from the points with a positive force (``(log s, phi)``, nearest last):
    inverse quadratic through the last three, else the secant through the last two, else NaN."""
    if len(kept) >= 3:
        (x0, f0), (x1, f1), (x2, f2) = kept[-3:]
        if f0 != f1 and f1 != f2 and f0 != f2:  # Lagrange form of x(phi) at phi = 0
            return (
                x0 * f1 * f2 / ((f0 - f1) * (f0 - f2))
                + x1 * f0 * f2 / ((f1 - f0) * (f1 - f2))
                + x2 * f0 * f1 / ((f2 - f0) * (f2 - f1))
            )
    if len(kept) >= 2:
        (x0, f0), (x1, f1) = kept[-2:]
        if f0 != f1:
            return x1 - f1 * (x1 - x0) / (f1 - f0)
    return math.nan


def _narrow(phi: _Window, kept: list[tuple[float, float]], b: float, xtol: float) -> tuple[float, float, str]:
    """Narrow ``[a, b]`` to width ``xtol``, ``a = kept[-1][0]`` (positive force), ``phi(b) <= 0``; the final
    bracket and a message.

    The trial is the zero ``r`` extrapolated from the points with a positive force (:func:`_estimate`: the
    smooth branch, nearly linear at the onset), moved 0.4 ``xtol`` up so that one accurate estimate reaches
    the other side; after a trial without a positive force, once ``r - 0.4 xtol``, then bisections until a
    trial has a positive force again.
    """
    lost_last, retried = False, False
    a = kept[-1][0]
    while b - a > xtol:
        r = _estimate(kept)
        x = math.nan
        if not lost_last:
            x = r + 0.4 * xtol
        elif not retried:
            x, retried = r - 0.4 * xtol, True
        if not a < x < b:  # also NaN: bisection
            x = 0.5 * (a + b)
        x = min(max(x, a + 0.1 * xtol), b - 0.1 * xtol)
        try:
            fx, _ = phi(x)
        except _Budget:
            return a, b, f"stopped at {phi.windows} windows (max_windows), bracket {b - a:.3g} in log s"
        if fx > 0.0:
            kept.append((x, fx))
            a, lost_last, retried = x, False, False
        else:
            b, lost_last = x, True
    return a, b, "converged"


def critical_clearance_scale(
    scenario: Scenario,
    index: int,
    *,
    analysis: HainesAnalysis | None = None,
    settings: CriticalScaleSettings | None = None,
    flypast_settings: FlypastSimulationSettings | None = None,
    options: IntegratorOptions | None = None,
) -> FlypastMargin:
    """The critical clearance scale ``s*`` of flypast ``index`` and its margin ``s*^(1/3) - 1``.

    Parameters
    ----------
    scenario : Scenario
        The design and operating point.
    index : int
        Which flypast of ``analysis``.
    analysis : HainesAnalysis, optional
        Its flypasts (default: :func:`clearance_env.haines.hparams.haines_parameters` of ``scenario``).
    settings : CriticalScaleSettings, optional
        Bracket and tolerance.
    flypast_settings : FlypastSimulationSettings, optional
        The simulated window (in units of the flypast's own ``T``, which scales with the clearance).
    options : IntegratorOptions, optional
        The rigid simulator's integrator.

    Returns
    -------
    FlypastMargin
    """
    from .hparams import haines_parameters

    st = settings or CriticalScaleSettings()
    ha = analysis if analysis is not None else haines_parameters(scenario)
    if (
        isinstance(index, bool)
        or not isinstance(index, int | np.integer)
        or not 0 <= index < len(ha.flypasts)
    ):
        raise ValueError(
            f"index = {index!r} must be an integer in [0, {len(ha.flypasts) - 1}] (the flypasts)"
        )
    fp = ha.flypasts[int(index)]
    e = scenario.clearance
    lo = math.log(max(st.min_scale, _MIN_CLEARANCE / e))
    hi = math.log(min(st.max_scale, _MAX_CLEARANCE / e))
    phi = _Window(scenario, fp.crank_angle, flypast_settings, options, st.max_windows)
    step = math.log(st.growth)

    def result(a: float, b: float, kept: bool, censored: str | None, message: str) -> FlypastMargin:
        if censored == "above":
            log_s = hi
        elif censored == "below":
            log_s = lo
        else:
            log_s = 0.5 * (a + b)
            if kept and log_s < 0.0:  # the window touches zero force at s = 1 without a resolved loss
                log_s = 0.0
        if phi.failures:
            message += f"; {phi.failures} failed window(s), counted as losses: {phi.last_message}"
        return FlypastMargin(
            index=int(index),
            crank_angle_deg=fp.crank_angle_deg,
            critical_scale=math.exp(log_s),
            margin=math.exp(log_s / 3.0) - 1.0,
            bracket=(math.exp(a), math.exp(b)),
            kept_at_nominal=kept,
            censored=censored,
            windows=phi.windows,
            failures=phi.failures,
            message=message,
        )

    fx, kept = phi(0.0)
    x = 0.0
    kept_points: list[tuple[float, float]] = []  # (log s, phi > 0), in the order of approach
    try:
        while True:  # bracketing: a positive contact force at a, not at b
            if fx > 0.0:
                if x >= hi:
                    return result(
                        x, x, kept, "above", f"no loss up to the clearance scale {math.exp(hi):.4g}"
                    )
                xn = min(x + step, hi)
                fn, _ = phi(xn)
                kept_points.append((x, fx))
                if fn <= 0.0:
                    b = xn
                    break
            else:
                if x <= lo:
                    return result(
                        x, x, kept, "below", f"a loss down to the clearance scale {math.exp(lo):.4g}"
                    )
                xn = max(x - step, lo)
                fn, _ = phi(xn)
                if fn > 0.0:
                    kept_points.append((xn, fn))
                    b = x
                    break
            x, fx = xn, fn
    except _Budget:
        return result(x, x, kept, "above" if fx > 0.0 else "below", "stopped while bracketing (max_windows)")
    a, b, message = _narrow(phi, kept_points, b, st.xtol)
    return result(a, b, kept, None, message)


def simulated_flypast_margin(
    scenario: Scenario,
    *,
    analysis: HainesAnalysis | None = None,
    settings: CriticalScaleSettings | None = None,
    flypast_settings: FlypastSimulationSettings | None = None,
    options: IntegratorOptions | None = None,
) -> SimulatedFlypastMargin:
    """Every flypast's critical clearance scale and margin (:func:`critical_clearance_scale`).

    Examples
    --------
    >>> from clearance_env import preset
    >>> m = simulated_flypast_margin(preset("paper"))
    >>> m.contact_lost_predicted, m.margin < 0.0
    (True, True)
    """
    from .hparams import haines_parameters

    ha = analysis if analysis is not None else haines_parameters(scenario)
    return SimulatedFlypastMargin(
        tuple(
            critical_clearance_scale(
                scenario,
                k,
                analysis=ha,
                settings=settings,
                flypast_settings=flypast_settings,
                options=options,
            )
            for k in range(len(ha.flypasts))
        )
    )


def simulated_flypast_margin_gradient(
    scenario: Scenario,
    *,
    step: float = 3e-4,
    settings: CriticalScaleSettings | None = None,
    flypast_settings: FlypastSimulationSettings | None = None,
    options: IntegratorOptions | None = None,
) -> tuple[SimulatedFlypastMargin, np.ndarray]:
    """The design's simulated-flypast margin and its gradient with respect to ``(m, a, b)`` [1/kg, 1/m, 1/m].

    Central differences of the active flypast's margin (module docstring), steps ``step`` times the widths
    of ``DesignBounds()``; a forward difference in ``m`` where ``m - h < 0``.

    Parameters
    ----------
    scenario : Scenario
        The design (its counterweight) and operating point.
    step : float
        Relative step, in [1e-6, 0.1].
    settings, flypast_settings, options
        As for :func:`critical_clearance_scale`.

    Returns
    -------
    (SimulatedFlypastMargin, numpy.ndarray)
        The margin at the design and its gradient, shape (3,).
    """
    from ..design import DesignBounds
    from .hparams import haines_parameters

    h_rel = require_finite("step", step)
    if not 1e-6 <= h_rel <= 0.1:
        raise ValueError(f"step = {step!r} must lie in [1e-6, 0.1] (a fraction of the design bounds' widths)")
    kw = {"settings": settings, "flypast_settings": flypast_settings, "options": options}
    base = simulated_flypast_margin(scenario, **kw)
    active = base.critical
    angle = math.radians(active.crank_angle_deg)
    cw = scenario.counterweight
    x = np.array([cw.mass, cw.a, cw.b])
    b = DesignBounds()
    h = h_rel * (b.upper - b.lower)

    def margin_at(xv: np.ndarray) -> float:
        sc = scenario.with_design(*(float(v) for v in xv))
        ha = haines_parameters(sc)
        return critical_clearance_scale(sc, _nearest(ha, angle), analysis=ha, **kw).margin

    grad = np.empty(3)
    for j in range(3):
        xp, xm = x.copy(), x.copy()
        xp[j] += h[j]
        xm[j] -= h[j]
        if j == 0 and xm[0] < 0.0:
            grad[j] = (margin_at(xp) - active.margin) / h[j]
        else:
            grad[j] = (margin_at(xp) - margin_at(xm)) / (2.0 * h[j])
    return base, grad
