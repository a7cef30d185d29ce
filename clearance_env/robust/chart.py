r"""Chart-based robust constraints: a chart margin evaluated over envelope points, with the seed's chain rule.

A *chart margin* maps the conditions at one flypast to a signed number (>= its threshold: contact kept by the
chart) and knows its gradient with respect to its chart coordinates ``q`` (:class:`ChartMargin`):

* ``"rigid-seed"`` (:class:`RigidSeedMargin`): ``f(h1, h2) - h3`` on Haines' rigid chart (seed eq. 33), with
  ``q = (h1, h2, h3)`` and ``dmargin/dq = (df/dh1, df/dh2, -1)`` (shape-function derivatives, seed eq. 8);
* ``"rigid-physical"`` (:class:`RigidPhysicalMargin`): ``h1 / h1*(h3, h2) - 1`` on the same chart
  (:attr:`clearance_env.haines.hparams.Flypast.physical_margin`), gradient from the surface's inverse;
* ``"compliant"`` (:class:`CompliantPhysicalMargin`): ``h1 / h1*(h3, h2; Pi, zeta) - 1`` on the shipped
  compliant chart of the Kelvin-Voigt contact (:mod:`clearance_env.haines.compliant_chart`; the
  conservative surface, :data:`clearance_env.design.COMPLIANT_SURFACE`), with ``q = (h1, h2, h3, Pi, zeta)``:
  the contact groups ``Pi = sqrt(k / M0) T`` and local ``zeta = c / (2 sqrt(k M0))`` of the flypast
  (:func:`clearance_env.haines.compliant.contact_groups`) at the envelope point's contact (law, stiffness,
  damping ratio; ``c`` resolved with the design's cycle-mean M0). ``T ~ 1/omega`` and ``T ~ e^(1/3)``, so it
  depends on the crank speed, the clearance and the stiffness: every corner of the envelope counts;
* ``"simulated-flypast"`` (:class:`SimulatedFlypastChartMargin`): the simulated flypast's margin
  ``s*^(1/3) - 1`` (:mod:`clearance_env.haines.flypast_margin`: ``s*`` the clearance scale at which the rigid
  simulator round the flypast, started in quasi-static contact, first reaches zero contact force), in the
  rigid chart's units ``h1 / h1*_sim - 1``, at each envelope point's speed, clearance, stiffness, contact law
  and friction, with ``q = (margin,)`` and ``dmargin/dq = 1``: the chain rule below is then a forward
  difference of the margin itself, with the larger step :attr:`SimulatedFlypastChartMargin.fd_step` (the
  margin is resolved to about 2e-6). About 11-16 rigid windows a flypast (several ms each), so a margin over
  the nine points of an envelope costs of order a second.

Over an envelope (:class:`EnvelopeChartConstraint`) the constraint value is the smallest margin over the
envelope's corners (:func:`clearance_env.robust.envelope.envelope_points`, reduced to the distinct values
of the
conditions the chart depends on: the rigid chart depends on the clearance only, since the h-parameters do not
depend on the crank speed) and over every flypast of the revolution. Its gradient is the seed's chain rule
(eqs. 7-9) at the active point and flypast::

    dmargin/dx_j = sum_k dmargin/dq_k  Dq_k/Dx_j,     Dq_k/Dx_j by forward differences

with steps ``step`` times the width of each design bound, the flypast tracked by its crank angle and angle
coordinates (h2) wrapped to (-180, 180] deg. Every h-parameter evaluation is counted as one chart evaluation.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..design import CounterweightProblem, _compliant_margin_and_gradient
from ..haines.hparams import Flypast, haines_parameters
from ..params import Scenario
from .envelope import EnvelopePoint, OperatingEnvelope, envelope_points

__all__ = [
    "CHART_MARGINS",
    "ChartMargin",
    "ChartUnavailableError",
    "CompliantPhysicalMargin",
    "EnvelopeChartConstraint",
    "RigidPhysicalMargin",
    "RigidSeedMargin",
    "SimulatedFlypastChartMargin",
    "chart_margin",
]

FloatArray = NDArray[np.float64]


class ChartUnavailableError(ImportError):
    """The chart a method needs is not part of this build."""


class ChartMargin(Protocol):
    """Interface of a chart margin (module docstring)."""

    name: str
    depends_on: tuple[str, ...]
    """Envelope conditions the margin depends on, among ``"omega"``, ``"clearance"``, ``"stiffness"``."""
    angle_coordinates: tuple[int, ...]
    """Indices of ``q`` that are angles in degrees (their differences are wrapped)."""

    def coordinates(self, flypast: Flypast, scenario: Scenario) -> FloatArray:
        """Chart coordinates ``q`` of a flypast of ``scenario``."""
        ...

    def margin_and_gradient(self, q: FloatArray) -> tuple[float, FloatArray]:
        """The margin at ``q`` and ``dmargin/dq``."""
        ...


@dataclass(frozen=True)
class _RigidChartMargin:
    """The rigid chart's coordinates ``q = (h1, h2, h3)``, which depend on the clearance only."""

    depends_on: ClassVar[tuple[str, ...]] = ("clearance",)
    angle_coordinates: ClassVar[tuple[int, ...]] = (1,)

    def coordinates(self, flypast: Flypast, scenario: Scenario) -> FloatArray:
        return np.array([flypast.h1, flypast.h2, flypast.h3])


@dataclass(frozen=True)
class RigidSeedMargin(_RigidChartMargin):
    """``f(h1, h2) - h3`` on the shipped rigid chart (seed eq. 33)."""

    name: ClassVar[str] = "rigid-seed"

    def margin_and_gradient(self, q: FloatArray) -> tuple[float, FloatArray]:
        from ..haines.surface import shipped_surface

        f, f1, f2 = shipped_surface().value_and_gradient(q[0], q[1])
        return float(f) - float(q[2]), np.array([float(f1), float(f2), -1.0])


@dataclass(frozen=True)
class RigidPhysicalMargin(_RigidChartMargin):
    """``h1 / h1*(h3, h2) - 1`` on the shipped rigid chart."""

    name: ClassVar[str] = "rigid-physical"

    def margin_and_gradient(self, q: FloatArray) -> tuple[float, FloatArray]:
        from ..haines.surface import shipped_surface

        pm, grad = shipped_surface().physical_margin_and_gradient(q[0], q[1], q[2])
        return float(pm), np.asarray(grad, dtype=float).reshape(3)


CHART_MARGINS = ("rigid-seed", "rigid-physical", "compliant", "simulated-flypast")
"""Names accepted by :func:`chart_margin`."""


@dataclass(frozen=True)
class CompliantPhysicalMargin:
    """``h1 / h1*(h3, h2; Pi, zeta) - 1`` on the shipped compliant chart ("kv" contact; module docstring)."""

    conservative: bool = True
    """The conservative surface (default, see :mod:`clearance_env.design`) or the raw interpolant."""

    name: ClassVar[str] = "compliant"
    depends_on: ClassVar[tuple[str, ...]] = ("omega", "clearance", "stiffness")
    angle_coordinates: ClassVar[tuple[int, ...]] = (1,)

    def coordinates(self, flypast: Flypast, scenario: Scenario) -> FloatArray:
        from ..haines.compliant import contact_groups
        from ..haines.compliant_criteria import scenario_contact

        law = scenario.joint.contact.law
        if law != "kv":
            raise ValueError(
                f"chart 'compliant': the envelope's contact law is {law!r}, but the compliant chart is "
                f"tabulated "
                "for 'kv' only; use the chart 'rigid-physical' or the method 'multi-fidelity'"
            )
        if not math.isfinite(flypast.h1):
            return np.full(5, math.nan)  # vanishing force rate: no group, skipped by the constraint
        ct = contact_groups(flypast, scenario_contact(scenario))
        return np.array([flypast.h1, flypast.h2, flypast.h3, ct.pi, ct.zeta])

    def margin_and_gradient(self, q: FloatArray) -> tuple[float, FloatArray]:
        return _compliant_margin_and_gradient(q, self.conservative)


@dataclass(frozen=True)
class SimulatedFlypastChartMargin:
    """The simulated flypast's margin ``s*^(1/3) - 1`` of one flypast (module docstring), every contact law."""

    name: ClassVar[str] = "simulated-flypast"
    depends_on: ClassVar[tuple[str, ...]] = ("omega", "clearance", "stiffness")
    angle_coordinates: ClassVar[tuple[int, ...]] = ()
    fd_step: ClassVar[float] = 1e-4
    """Forward-difference step of :class:`EnvelopeChartConstraint` as a fraction of each bound's width."""
    default_ladder: ClassVar[tuple[float, ...]] = (0.0, 0.05, 0.1, 0.25, 0.5, 1.0)
    """Margins the multi-fidelity method tries (the margin is at most 1: ``CriticalScaleSettings.max_scale``)."""

    def coordinates(self, flypast: Flypast, scenario: Scenario) -> FloatArray:
        from ..haines.flypast_margin import critical_clearance_scale

        if not math.isfinite(flypast.h1):
            return np.full(1, math.nan)  # vanishing force rate: no flypast window
        ha = haines_parameters(scenario)
        angles = np.array([f.crank_angle for f in ha.flypasts])
        k = int(np.argmin(np.abs(np.angle(np.exp(1j * (angles - flypast.crank_angle))))))
        return np.array([critical_clearance_scale(scenario, k, analysis=ha).margin])

    def margin_and_gradient(self, q: FloatArray) -> tuple[float, FloatArray]:
        return float(q[0]), np.ones(1)


def _compliant_chart_margin() -> ChartMargin:
    """The compliant chart's margin (the surface of :data:`clearance_env.design.COMPLIANT_SURFACE`)."""
    from ..design import COMPLIANT_SURFACE

    return CompliantPhysicalMargin(conservative=COMPLIANT_SURFACE == "conservative")


def chart_margin(name: str) -> ChartMargin:
    """The chart margin called ``name`` (one of :data:`CHART_MARGINS`)."""
    if name == "rigid-seed":
        return RigidSeedMargin()
    if name == "rigid-physical":
        return RigidPhysicalMargin()
    if name == "compliant":
        return _compliant_chart_margin()
    if name == "simulated-flypast":
        return SimulatedFlypastChartMargin()
    raise ValueError(f"chart = {name!r} must be one of {CHART_MARGINS}")


def _wrap_deg(d: FloatArray) -> FloatArray:
    return (d + 180.0) % 360.0 - 180.0


class EnvelopeChartConstraint:
    """The smallest chart margin of a design over envelope points, and its chain-rule gradient (module
    docstring).

    Parameters
    ----------
    problem : CounterweightProblem
        Mechanism (its scenario), bounds (finite-difference steps) and the counter
        ``evaluation_counts["chart"]``.
    envelope : OperatingEnvelope
    margin : ChartMargin or str
        The chart margin (a name of :data:`CHART_MARGINS` or an object with the :class:`ChartMargin`
        interface).
    points : sequence of EnvelopePoint, optional
        Where the margin is evaluated; default the envelope's corners and centre, reduced to the distinct
        values
        of ``margin.depends_on``.
    step : float, optional
        Forward-difference step as a fraction of each bound's width (seed eq. 9), in (0, 0.1]; default the
        margin's ``fd_step`` when it has one, else 1e-5.
    """

    def __init__(
        self,
        problem: CounterweightProblem,
        envelope: OperatingEnvelope,
        margin: ChartMargin | str = "rigid-physical",
        *,
        points: list[EnvelopePoint] | None = None,
        step: float | None = None,
    ) -> None:
        if not isinstance(problem, CounterweightProblem):
            raise ValueError(f"problem = {problem!r} must be a CounterweightProblem")
        if not isinstance(envelope, OperatingEnvelope):
            raise ValueError(f"envelope = {envelope!r} must be an OperatingEnvelope")
        problem.require_coupler_design("EnvelopeChartConstraint")
        self.problem = problem
        self.envelope = envelope
        self.margin = chart_margin(margin) if isinstance(margin, str) else margin
        step = getattr(self.margin, "fd_step", 1e-5) if step is None else step
        if not (isinstance(step, float | int) and math.isfinite(step) and 0.0 < step <= 0.1):
            raise ValueError(f"step = {step!r} must lie in (0, 0.1]")
        self.step = float(step)
        pts = envelope_points(envelope) if points is None else list(points)
        keep = set(self.margin.depends_on)
        reduced: dict[tuple[float, ...], EnvelopePoint] = {}
        centre = envelope.centre
        for p in pts:
            q = EnvelopePoint(
                p.omega if "omega" in keep else centre.omega,
                p.clearance if "clearance" in keep else centre.clearance,
                p.stiffness if "stiffness" in keep else centre.stiffness,
            )
            reduced.setdefault((q.omega, q.clearance, q.stiffness), q)
        self.points: tuple[EnvelopePoint, ...] = tuple(reduced.values())
        names = problem.scenario.clearance_joint_names
        self.joints: tuple[str, ...] = names
        """The clearance joints; with several, each is charted with the others ideal and the constraint is the
        smallest margin over (point, joint, flypast)."""
        self._targets: tuple[tuple[EnvelopePoint, str | None], ...] = tuple(
            (p, None if len(names) == 1 else n) for p in self.points for n in names
        )
        self.counts: Counter[str] = Counter()
        self._cache: tuple[bytes, Any] | None = None

    def _flypasts(
        self, x: FloatArray, point: EnvelopePoint, joint: str | None = None
    ) -> tuple[tuple[Flypast, ...], Scenario]:
        sc = self.envelope.scenario_at(self.problem.scenario_for(x), point)
        if joint is not None:
            sc = sc.only_joint(joint)
        self.problem.evaluation_counts["chart"] += 1
        self.counts["chart"] += 1
        return haines_parameters(sc).flypasts, sc

    def _evaluate(self, x: FloatArray) -> tuple[float, int, Flypast, FloatArray, FloatArray]:
        """(smallest margin, point index, its flypast, its q, dmargin/dq)."""
        key = x.tobytes()
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1]
        best: tuple[float, int, Flypast, FloatArray, FloatArray] | None = None
        for i, (pt, joint) in enumerate(self._targets):
            fps, sc = self._flypasts(x, pt, joint)
            for fp in fps:
                q = self.margin.coordinates(fp, sc)
                if not np.all(np.isfinite(q)):
                    continue
                m, g = self.margin_and_gradient(q)
                if best is None or m < best[0]:
                    best = (m, i, fp, q, g)
        if best is None:
            raise ValueError(f"no flypast of design {x.tolist()} can be placed on the chart")
        self._cache = (key, best)
        return best

    def margin_and_gradient(self, q: FloatArray) -> tuple[float, FloatArray]:
        m, g = self.margin.margin_and_gradient(q)
        return float(m), np.asarray(g, dtype=float)

    def value(self, x: ArrayLike) -> float:
        """Smallest chart margin of design ``x`` over the points and flypasts."""
        return self._evaluate(self.problem._design(x))[0]

    def active_point(self, x: ArrayLike) -> EnvelopePoint:
        """The envelope point where the smallest margin occurs."""
        return self._targets[self._evaluate(self.problem._design(x))[1]][0]

    def active_joint(self, x: ArrayLike) -> str:
        """The clearance joint where the smallest margin occurs."""
        joint = self._targets[self._evaluate(self.problem._design(x))[1]][1]
        return self.joints[0] if joint is None else joint

    def gradient(self, x: ArrayLike) -> FloatArray:
        """d(smallest margin)/dx by the seed's chain rule at the active point and flypast (module
        docstring)."""
        x = self.problem._design(x)
        _, i, fp, q0, dm_dq = self._evaluate(x)
        widths = self.problem.bounds.upper - self.problem.bounds.lower
        dq = np.zeros((q0.size, 3))
        for j in range(3):
            xp = x.copy()
            xp[j] += self.step * widths[j]
            if xp[j] > self.problem.bounds.upper[j]:  # step inwards at the upper bound
                xp[j] = x[j] - self.step * widths[j]
            xp[0] = max(xp[0], 0.0)
            fps, sc = self._flypasts(xp, *self._targets[i])
            near = min(fps, key=lambda f: abs(np.angle(np.exp(1j * (f.crank_angle - fp.crank_angle)))))
            diff = self.margin.coordinates(near, sc) - q0
            for k in self.margin.angle_coordinates:
                diff[k] = _wrap_deg(diff[k])
            dq[:, j] = diff / (xp[j] - x[j])
        return dm_dq @ dq

    def constraint(self, threshold: float) -> dict[str, Any]:
        """SciPy-style inequality ``smallest margin(x) - threshold >= 0`` with its gradient."""
        t = float(threshold)
        if not math.isfinite(t):
            raise ValueError(f"threshold = {threshold!r} must be finite")
        return {"type": "ineq", "fun": lambda x: self.value(x) - t, "jac": self.gradient}
