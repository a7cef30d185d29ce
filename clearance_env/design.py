r"""The counterweight design problem (seed section 2.2): objective, constraint, bounds, evaluation.

Design variables ``x = (m, a, b)`` (seed ``b1, b2, b3``): mass [kg] and position [m] of the counterweight
in the coupler frame from the coupler's centre of mass.

Objectives (``objective``):

* ``"seed"``: ``J = Y0 = m (a^2 + b^2)`` (seed eq. 4). Degenerate (docs: seed-differences): a counterweight AT
  the coupler's centre of mass costs nothing however heavy it is, and it raises M0 and lowers eps, which
  helps contact, so its minimizers under the contact constraint sit on the upper mass bound.
* ``"mass-and-inertia"``: ``J = Y0 + m l_ref^2``, which also charges the added mass as if it sat at
  ``l_ref`` from the coupler's centre of mass (default ``l_ref = l3 / 2``, the distance to either joint).
  Well posed: heavy counterweights now cost.

Contact requirement, by fidelity (``fidelity``):

* ``"chart"``: Haines' prediction at every flypast from the threshold surface (seed eqs. 5, 33): contact is
  predicted lost at a flypast when its physical margin ``h1 / h1*(h3, h2) - 1`` is negative.
* any simulator of the registry (:mod:`clearance_env.simulation.registry`): ``"rigid"`` (the rigid clearance
  simulator, :mod:`clearance_env.rigid`) and ``"flexible"`` (the flexible-link simulator,
  :mod:`clearance_env.flexible`), events measured.

Haines-chart constraint (seed eqs. 5, 7-9, 33; :meth:`CounterweightProblem.chart_constraint`), on one of two
charts (``chart``):

* ``"rigid"`` (the seed's): the rigid chart, margin ``kind="seed"``: ``f(h1, h2) - h3`` (eq. 33) or
  ``kind="physical"``: ``h1 / h1*(h3, h2) - 1``, at the smallest over the flypasts.
* ``"compliant"``: the compliant chart of the scenario's Kelvin-Voigt contact
  (:mod:`clearance_env.haines.compliant_chart`), margin ``h1 / h1*(h3, h2; Pi, zeta) - 1`` with the flypast's
  contact groups ``Pi = sqrt(k / M0) T`` and local ``zeta = c / (2 sqrt(k M0))``
  (:func:`clearance_env.haines.compliant.contact_groups`), on the surface ``COMPLIANT_SURFACE``
  (``"conservative"``, see below) unless another is asked for. Only the physical margin exists there (a
  seed-style margin in h3 is not defined on the compliant chart:
  :mod:`clearance_env.haines.compliant_criteria`).

Default (``chart=None``): ``"compliant"`` for ``kind="physical"`` when the contact law is ``"kv"`` (the law
the compliant chart tabulates), ``"rigid"`` otherwise, and always for ``kind="seed"`` (the seed's margin
belongs to the seed's chart). The gradient is the seed's chain rule (eqs. 7-9) in either case: ``dmargin/dq``
from the surface's analytic derivatives (for the compliant chart ``q = (h1, h2, h3, Pi, zeta)``, so d/dPi and
d/dzeta too) times ``Dq/Dx`` by finite differences of ``q`` (the flypast tracked by its crank angle).

Why the conservative compliant surface: on the reference problem (``"mass-and-inertia"``, physical margin
``>= 0``, from ``(0.1, 0, 0)``), the design SLSQP finds on each surface, simulated with the rigid simulator
(4 revolutions, the first discarded)::

    chart / surface          M     design (m, a, b)            J [kg m^2]  losses/rev  min F ratio  solver m.
    compliant / conservative 0     (0.0857, -0.1134, -0.0191)  1.629e-03   0           0.409        +0.460
    compliant / raw          0     (0.0532, -0.1041, -0.0092)  8.870e-04   1           0.000        +0.077
    rigid (physical)         0     (0.0232, -0.1031, -0.0072)  3.820e-04   3           0.000        -0.195
    compliant / conservative 0.25  (0.1109, -0.1184, -0.0253)  2.267e-03   0           0.464        +0.816
    compliant / raw          0.25  (0.0749, -0.1092, -0.0145)  1.340e-03   0           0.217        +0.302
    rigid (physical)         0.25  (0.0423, -0.1070, -0.0108)  7.341e-04   1           0.000        +0.004

(``python -m studies.compliant_constraint``; "solver m.": the smallest physical margin on the compliant
threshold solved at the optimum's flypasts). At M = 0 the raw surface's optimum loses contact once a
revolution (its solver margin is small, +0.08, and steady running is not a sequence of independent
flypasts); the conservative surface's keeps contact with 41 % of the mean bearing force. The raw surface is
below the solved threshold at half the interpolation study's mid-points, so its constraint guarantees
nothing between nodes; the conservative one was below it at none. The price is weight: the raw surface with
M = 0.25 also keeps contact here (ratio 0.22) at 18 % less J than the conservative surface at M = 0; pass
``surface="raw"`` with a margin to trade the guarantee for weight.

Every evaluation is counted per fidelity (``evaluation_counts``) so that methods are compared at equal
simulator budgets. Physics only: no gymnasium here (:mod:`clearance_env.envs` wraps this module).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import OptimizeResult, minimize

from .haines.hparams import HainesAnalysis, haines_parameters
from .optimize import gradient_projection
from .params import Scenario, preset
from .simulation.grid import check_run_arguments
from .simulation.registry import get_simulator, simulator_names
from .simulation.result import SimulationResult
from .simulation.statistics import ContactStatistics
from .simulation.threads import ThreadPolicy

__all__ = [
    "CHARTS",
    "COMPLIANT_SURFACE",
    "FIDELITIES",
    "MARGIN_KINDS",
    "OBJECTIVES",
    "CounterweightProblem",
    "DesignBounds",
    "DesignEvaluation",
]

FIDELITIES = ("chart", *simulator_names())
"""``"chart"`` (Haines' prediction, no simulation) and every registered simulator."""
OBJECTIVES = ("seed", "mass-and-inertia")
MARGIN_KINDS = ("seed", "physical")
CHARTS = ("compliant", "rigid")
"""Charts of the chart constraint (module docstring)."""
COMPLIANT_SURFACE = "conservative"
"""Surface of the compliant chart used by the chart constraint by default ("conservative" or "raw"; module
docstring)."""
_SURFACES = ("conservative", "raw")
_COMPLIANT_LAW = "kv"
MarginKind = Literal["seed", "physical"]
Fidelity = str
Objective = Literal["seed", "mass-and-inertia"]

FloatArray = NDArray[np.float64]


def _interval(owner: str, name: str, value: Sequence[float]) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{owner}.{name} = {value!r} must be a pair (low, high) of numbers") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"{owner}.{name} = {value!r} must be finite with low < high")
    return lo, hi


def _compliant_margin_and_gradient(q: FloatArray, conservative: bool = True) -> tuple[float, FloatArray]:
    """Physical margin ``h1 / h1*(h3, h2; Pi, zeta) - 1`` on the shipped compliant chart and its gradient.

    Parameters
    ----------
    q : array_like
        A flypast's compliant-chart coordinates ``(h1, h2, h3, Pi, zeta)`` (h2 in degrees).
    conservative : bool
        The conservative surface (module docstring) or the raw interpolant.

    Returns
    -------
    tuple of float and ndarray
        The margin and ``dmargin/dq`` (shape ``(5,)``).

    Raises
    ------
    ValueError
        If ``q`` lies outside the tabulated chart (the message names the flypast's coordinates).
    """
    from .haines.compliant_chart import shipped_compliant_surface

    s = shipped_compliant_surface(conservative)
    try:
        pm, g = s.physical_margin_and_gradient(q[0], q[1], q[2], q[3], q[4])
    except ValueError as exc:
        raise ValueError(
            f"flypast (h1, h2, h3, Pi, zeta) = {np.round(q, 6).tolist()} is outside the compliant "
            f"chart: {exc}"
        ) from None
    return float(pm), np.asarray(g, dtype=float).reshape(5)


@dataclass(frozen=True)
class DesignBounds:
    """Box bounds of the design variables; wide enough for the seed's Table 2 designs by default."""

    mass: tuple[float, float] = (0.0, 0.3)
    """[kg], low >= 0."""
    a: tuple[float, float] = (-0.2, 0.2)
    """[m] along the coupler from its centre of mass."""
    b: tuple[float, float] = (-0.1, 0.1)
    """[m] perpendicular to the coupler."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        for name in ("mass", "a", "b"):
            object.__setattr__(self, name, _interval(own, name, getattr(self, name)))
        if self.mass[0] < 0.0:
            raise ValueError(f"{own}.mass = {self.mass!r}: the lower mass bound must be >= 0")

    @property
    def lower(self) -> FloatArray:
        return np.array([self.mass[0], self.a[0], self.b[0]])

    @property
    def upper(self) -> FloatArray:
        return np.array([self.mass[1], self.a[1], self.b[1]])

    def from_unit(self, u: ArrayLike) -> FloatArray:
        """Affine map of ``u`` in [-1, 1]^3 (clipped) to the physical design."""
        u = np.clip(np.asarray(u, dtype=float).reshape(3), -1.0, 1.0)
        return self.lower + 0.5 * (u + 1.0) * (self.upper - self.lower)

    def to_unit(self, x: ArrayLike) -> FloatArray:
        """Inverse of :meth:`from_unit` (not clipped)."""
        x = np.asarray(x, dtype=float).reshape(3)
        return 2.0 * (x - self.lower) / (self.upper - self.lower) - 1.0

    def contains(self, x: ArrayLike, tol: float = 1e-12) -> bool:
        x = np.asarray(x, dtype=float).reshape(3)
        return bool(np.all(x >= self.lower - tol) and np.all(x <= self.upper + tol))


@dataclass(frozen=True)
class DesignEvaluation:
    """Everything known about one design at one fidelity (no wall-clock values: deterministic)."""

    design: tuple[float, ...]
    """(m [kg], a [m], b [m]), or the problem's design vector (:attr:`CounterweightProblem.names`)."""
    fidelity: str
    objective: float
    """J of the problem's objective [kg m^2]."""
    balancing_inertia: float
    """Y0 = m (a^2 + b^2) [kg m^2] (seed eq. 4)."""
    haines: HainesAnalysis
    """Flypasts and h-parameters of the design (always computed: it is cheap)."""
    contact_lost: bool
    """Predicted (chart) or simulated (rigid, flexible) loss of contact."""
    statistics: ContactStatistics | None = None
    """Simulated statistics (None for the chart fidelity)."""
    status: int = 0
    """0 success; -1 the simulation failed (see ``message``)."""
    message: str = ""
    chart: dict[str, float] = field(default_factory=dict)
    """Chart quantities at the critical flypast when the chart is available: h1_threshold, margin (eq. 33),
    physical_margin (h1 / h1* - 1)."""
    result: SimulationResult | None = field(default=None, repr=False, compare=False)
    """The simulation itself (time histories), when one was run."""
    joint: str = ""
    """The clearance joint that decides: the worst joint of the simulation, or for the chart fidelity the joint
    with the smallest chart margin (``haines`` and ``chart`` are that joint's)."""
    joint_margins: dict[str, float] = field(default_factory=dict)
    """Each clearance joint's contact margin (simulated ``contact_margin``, or the chart's physical margin with
    the other joints ideal for ``"chart"``)."""
    joint_statistics: dict[str, ContactStatistics] = field(default_factory=dict, repr=False)
    """Each clearance joint's simulated statistics (empty for ``"chart"``); ``statistics`` is the worst
    joint's."""

    @property
    def success(self) -> bool:
        return self.status == 0

    @property
    def contact_margin(self) -> float:
        """Signed contact margin: the simulation's ``contact_margin``; the chart's physical margin for ``"chart"``."""
        if self.statistics is not None:
            return self.statistics.contact_margin
        return float(self.chart.get("physical_margin", math.nan))

    @property
    def critical(self) -> dict[str, float]:
        fp = self.haines.critical_flypast
        return {"crank_angle_deg": fp.crank_angle_deg, "h1": fp.h1, "h2": fp.h2, "h3": fp.h3}


class CounterweightProblem:
    """Counterweight sizing and placement for contact at the clearance joint (seed eqs. 2-5, 33).

    Parameters
    ----------
    scenario : the mechanism, joint and operating point (default: preset ``"paper"``).
    bounds : design box.
    objective : ``"seed"`` (Y0) or ``"mass-and-inertia"`` (Y0 + m l_ref^2).
    reference_length : l_ref [m] of ``"mass-and-inertia"``; default half the coupler length.
    fidelity : default fidelity of :meth:`evaluate`: ``"chart"`` or a registered simulator.
    revolutions : simulated revolutions (the first is discarded as transient), in [2, 10000].
    simulation_options : keyword arguments passed to the simulator (checked against its signature and types).
    space : :class:`clearance_env.robust.mechanism_file.CounterweightSpace`, optional
        The design vector of a list of counterweights (n variables ``body.field``, its own bounds; ``bounds``
        must then be None). None (default): today's ``x = (m, a, b)`` of the coupler's counterweight in
        ``bounds``. With a space, ``x`` maps onto the scenario by ``space.scenario_for`` and J is
        ``space.objective`` (summed over the designed counterweights); the chart constraint, whose gradient is
        the coupler's, is refused unless the space is the coupler's (m, a, b).
    """

    def __init__(
        self,
        scenario: Scenario | None = None,
        *,
        bounds: DesignBounds | None = None,
        objective: Objective = "seed",
        reference_length: float | None = None,
        fidelity: Fidelity = "rigid",
        revolutions: float = 4.0,
        simulation_options: dict[str, Any] | None = None,
        space: Any = None,
    ) -> None:
        self.scenario = scenario if scenario is not None else preset("paper")
        if not isinstance(self.scenario, Scenario):
            raise ValueError(f"scenario = {scenario!r} must be a Scenario")
        if space is not None:
            from .robust.mechanism_file import CounterweightSpace

            if not isinstance(space, CounterweightSpace) or space.size < 1:
                raise ValueError(f"space = {space!r} must be a CounterweightSpace with design variables")
            if bounds is not None:
                raise ValueError("give bounds or space, not both (a space holds its own bounds)")
        self.space = space
        """The design space (None: the coupler's (m, a, b) in :attr:`bounds`)."""
        self.bounds = (bounds if bounds is not None else DesignBounds()) if space is None else space
        if space is None and not isinstance(self.bounds, DesignBounds):
            raise ValueError(f"bounds = {bounds!r} must be a DesignBounds")
        if objective not in OBJECTIVES:
            raise ValueError(f"objective = {objective!r} must be one of {OBJECTIVES}")
        self.objective_name = objective
        l_ref = _half_design_body_length(self.scenario) if reference_length is None else reference_length
        if not (math.isfinite(l_ref) and l_ref > 0):
            raise ValueError(f"reference_length = {reference_length!r} must be finite and > 0 [m]")
        self.reference_length = float(l_ref)
        self.fidelity = self._check_fidelity(fidelity)
        check_run_arguments(revolutions, 1.0, 3600)
        self.revolutions = float(revolutions)
        if simulation_options is not None and not isinstance(simulation_options, dict):
            raise ValueError(
                f"simulation_options = {simulation_options!r} must be a dict of simulator arguments"
            )
        self.simulation_options = dict(simulation_options or {})
        if self.simulation_options and self.fidelity != "chart":
            get_simulator(self.fidelity).check_arguments(self.simulation_options, exclude=("revolutions",))
        self.evaluation_counts: Counter[str] = Counter()
        # serial or threaded batches of rigid runs, whichever measures faster (changes no number)
        self.thread_policy = ThreadPolicy()

    @staticmethod
    def _check_fidelity(fidelity: str) -> str:
        if fidelity not in FIDELITIES:
            raise ValueError(f"fidelity = {fidelity!r} must be one of {FIDELITIES}")
        return fidelity

    @property
    def size(self) -> int:
        """Number of design variables (3 for the coupler's (m, a, b))."""
        return 3 if self.space is None else int(self.space.size)

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the design variables: ``("m", "a", "b")`` or the space's ``body.field``."""
        return ("m", "a", "b") if self.space is None else tuple(self.space.names)

    def require_coupler_design(self, method: str) -> None:
        """ValueError (one line naming ``method``) unless the design vector is the coupler's (m, a, b)."""
        if self.space is None or self.space.names == ("coupler.mass", "coupler.a", "coupler.b"):
            return
        raise ValueError(
            f"method {method!r} needs the design vector (coupler.mass, coupler.a, coupler.b): its Haines-chart "
            f"margin and gradient are the coupler counterweight's; this design vector is "
            f"({', '.join(self.space.names)}); use a simulator-based method (cma-es, tpe, random)"
        )

    # -- objective ------------------------------------------------------------------------------------
    def _design(self, x: ArrayLike) -> FloatArray:
        x = np.asarray(x, dtype=float).reshape(-1)
        if self.space is not None:
            if x.shape != (self.size,) or not np.all(np.isfinite(x)):
                raise ValueError(
                    f"design {x.tolist()} must be {self.size} finite values ({', '.join(self.names)})"
                )
            for v, value in zip(self.space.variables, x, strict=True):
                if v.field == "mass" and value < 0.0:
                    raise ValueError(f"design {v.name} = {float(value)!r} must be >= 0 [kg]")
            return x
        if x.shape != (3,):
            raise ValueError(f"design must have 3 components (m, a, b), got shape {x.shape}")
        if not np.all(np.isfinite(x)):
            raise ValueError(f"design {x.tolist()} must be finite")
        if x[0] < 0.0:
            raise ValueError(f"design mass m = {x[0]!r} must be >= 0 [kg]")
        return x

    def objective(self, x: ArrayLike) -> float:
        """J(x) [kg m^2]."""
        if self.space is not None:
            return self.space.objective(self._design(x), self.objective_name, self.reference_length)
        m, a, b = self._design(x)
        y0 = m * (a * a + b * b)
        if self.objective_name == "seed":
            return float(y0)
        return float(y0 + m * self.reference_length**2)

    def objective_gradient(self, x: ArrayLike) -> FloatArray:
        """dJ/dx (seed eq. 6 for ``"seed"``)."""
        if self.space is not None:
            return self._space_objective_gradient(self._design(x))
        m, a, b = self._design(x)
        g = np.array([a * a + b * b, 2 * m * a, 2 * m * b])
        if self.objective_name == "mass-and-inertia":
            g[0] += self.reference_length**2
        return g

    def _space_objective_gradient(self, x: FloatArray) -> FloatArray:
        """dJ/dx of the space's objective: per designed counterweight, d[m (a^2 + b^2) (+ m l_ref^2)]."""
        cws = self.space.counterweights(x)
        g = np.zeros(self.size)
        for i, v in enumerate(self.space.variables):
            c = cws[v.entry]
            if v.field == "mass":
                g[i] = c.a * c.a + c.b * c.b
                g[i] += self.reference_length**2 if self.objective_name == "mass-and-inertia" else 0.0
            else:
                g[i] = 2.0 * c.mass * getattr(c, v.field)
        return g

    def scenario_for(self, x: ArrayLike) -> Scenario:
        if self.space is not None:
            return self.space.scenario_for(self.scenario, self._design(x))
        m, a, b = self._design(x)
        return self.scenario.with_design(m, a, b)

    def with_scenario(self, scenario: Scenario) -> CounterweightProblem:
        """The same problem at another operating point (counts are not shared)."""
        new = CounterweightProblem(
            scenario,
            bounds=self.bounds if self.space is None else None,
            objective=self.objective_name,  # type: ignore[arg-type]
            reference_length=self.reference_length,
            fidelity=self.fidelity,  # type: ignore[arg-type]
            revolutions=self.revolutions,
            simulation_options=self.simulation_options,
            space=self.space,
        )
        return new

    # -- evaluation -----------------------------------------------------------------------------------
    def haines(self, x: ArrayLike) -> HainesAnalysis:
        """h-parameters of the design (not counted: nominal analysis only)."""
        return haines_parameters(self.scenario_for(x))

    def simulate(self, x: ArrayLike, fidelity: str | None = None) -> SimulationResult:
        """Run the simulator of ``fidelity`` (a registered simulator) on design ``x`` (counted)."""
        fid = self._check_fidelity(fidelity or self.fidelity)
        if fid == "chart":
            raise ValueError("the chart fidelity simulates nothing; use evaluate()")
        sc = self.scenario_for(x)
        self.evaluation_counts[fid] += 1
        return get_simulator(fid).simulate(sc, revolutions=self.revolutions, **self.simulation_options)

    def evaluate(self, x: ArrayLike, fidelity: str | None = None) -> DesignEvaluation:
        """Evaluate design ``x`` at ``fidelity`` (default: the problem's); counted per fidelity."""
        fid = self._check_fidelity(fidelity or self.fidelity)
        x = self._design(x)
        sc = self.scenario_for(x)
        joint, ha, margins = self._worst_chart_joint(sc, [haines_parameters(s) for s in _joint_scenarios(sc)])
        chart = self._chart_quantities(ha)
        design = tuple(float(v) for v in x)
        base = dict(
            design=design,
            fidelity=fid,
            objective=self.objective(x),
            balancing_inertia=sc.counterweight.balancing_inertia,
            haines=ha,
            chart=chart,
        )
        if fid == "chart":
            self.evaluation_counts[fid] += 1
            if not chart:
                raise ValueError(
                    "the chart fidelity needs the shipped Haines chart (clearance_env.haines.chart_data)"
                )
            return DesignEvaluation(
                contact_lost=bool(chart["physical_margin"] < 0.0), joint=joint, joint_margins=margins, **base
            )
        res = self.simulate(x, fid)
        sim_margins = {k: float(v.contact_margin) for k, v in res.joint_statistics.items()}
        if not res.success:
            return DesignEvaluation(
                contact_lost=True,
                statistics=None,
                status=-1,
                message=res.message,
                result=res,
                joint=res.joint,
                joint_margins=sim_margins,
                **base,
            )
        return DesignEvaluation(
            contact_lost=res.statistics.contact_lost,
            statistics=res.statistics,
            message=res.message,
            result=res,
            joint=res.joint,
            joint_margins=sim_margins,
            joint_statistics=dict(res.joint_statistics),
            **base,
        )

    @staticmethod
    def _worst_chart_joint(
        sc: Scenario, analyses: Sequence[HainesAnalysis]
    ) -> tuple[str, HainesAnalysis, dict[str, float]]:
        """The clearance joint of ``sc`` with the smallest chart physical margin (``analyses``: one per joint of
        ``sc.clearance_joints``, each with the others ideal), its analysis and every joint's margin."""
        names = sc.clearance_joint_names
        margins = {}
        for name, ha in zip(names, analyses, strict=True):
            fp = ha.critical_flypast
            margins[name] = float(fp.physical_margin) if math.isfinite(fp.h1_threshold) else math.nan
        finite = [n for n in names if math.isfinite(margins[n])]
        worst = min(finite, key=lambda n: margins[n]) if finite else names[0]
        return worst, analyses[names.index(worst)], margins

    def joint_problems(self) -> dict[str, CounterweightProblem]:
        """One problem per clearance joint, that joint's clearance alone (the others ideal, as the chart sees
        them), sharing this problem's evaluation counts; ``{joint: self}`` with one clearance joint."""
        if not self.scenario.extra_joints:
            return {self.scenario.joint.name: self}
        out = {}
        for name in self.scenario.clearance_joint_names:
            sub = self.with_scenario(self.scenario.only_joint(name))
            sub.evaluation_counts = self.evaluation_counts
            out[name] = sub
        return out

    def evaluate_batch(
        self,
        designs: ArrayLike,
        scenarios: Sequence[Scenario] | None = None,
        fidelity: str | None = None,
    ) -> list[DesignEvaluation]:
        """Evaluate many designs at once; each at its own scenario (default: the problem's), counted.

        The h-parameters of all designs are found in one compiled call; the simulations run as one batched,
        multi-threaded compiled call where the simulator offers one (:attr:`~clearance_env.simulation.registry.
        Simulator.batch`: the rigid simulator's :func:`clearance_env.rigid.simulate_rigid_batch`) and the
        simulation options allow it, otherwise one by one. The statistics are those :meth:`evaluate` gives
        (identical numbers); no time histories are kept (``result`` is None).
        """
        from .haines.hparams import haines_parameters_batch

        fid = self._check_fidelity(fidelity or self.fidelity)
        n = self.size
        xs = np.asarray(designs, dtype=float).reshape(-1, n)
        xs = np.array([self._design(x) for x in xs]).reshape(-1, n)
        base = [self.scenario] * len(xs) if scenarios is None else list(scenarios)
        if len(base) != len(xs):
            raise ValueError(f"{len(xs)} designs but {len(base)} scenarios")
        if self.space is None:
            scs = [sc.with_design(*x) for sc, x in zip(base, xs, strict=True)]
        else:
            scs = [self.space.scenario_for(sc, x) for sc, x in zip(base, xs, strict=True)]
        per_joint = [_joint_scenarios(sc) for sc in scs]
        flat = haines_parameters_batch([s for group in per_joint for s in group])
        worst_charts, i = [], 0
        for sc, group in zip(scs, per_joint, strict=True):
            worst_charts.append(self._worst_chart_joint(sc, flat[i : i + len(group)]))
            i += len(group)
        common = [
            dict(
                design=tuple(float(v) for v in x),
                fidelity=fid,
                objective=self.objective(x),
                balancing_inertia=sc.counterweight.balancing_inertia,
                haines=wc[1],
                chart=self._chart_quantities(wc[1]),
            )
            for x, sc, wc in zip(xs, scs, worst_charts, strict=True)
        ]
        self.evaluation_counts[fid] += len(xs)
        if fid == "chart":
            return [
                DesignEvaluation(
                    contact_lost=bool(c["chart"]["physical_margin"] < 0.0),
                    joint=wc[0],
                    joint_margins=wc[2],
                    **c,
                )
                for c, wc in zip(common, worst_charts, strict=True)
            ]
        sim = get_simulator(fid)
        kw = sim.batch_arguments(self.simulation_options)
        batch = sim.batch_function_object()
        if kw is not None and batch is not None:
            runs = batch(scs, revolutions=self.revolutions, threads=self.thread_policy, **kw)
            return [
                DesignEvaluation(
                    contact_lost=True if not r.success else r.statistics.contact_lost,
                    statistics=r.statistics if r.success else None,
                    status=r.status,
                    message=r.message,
                    **c,
                    **_joint_fields(r, sc),
                )
                for r, c, sc in zip(runs, common, scs, strict=True)
            ]
        out = []
        for sc, c in zip(scs, common, strict=True):
            res = sim.simulate(sc, revolutions=self.revolutions, **self.simulation_options)
            out.append(
                DesignEvaluation(
                    contact_lost=True if not res.success else res.statistics.contact_lost,
                    statistics=res.statistics if res.success else None,
                    status=res.status,
                    message=res.message,
                    **c,
                    **_joint_fields(res, sc),
                )
            )
        return out

    def _chart_quantities(self, ha: HainesAnalysis) -> dict[str, float]:
        """Chart margins at the critical flypast."""
        fp = ha.critical_flypast
        if not math.isfinite(fp.h1_threshold):
            return {}
        return {"h1_threshold": fp.h1_threshold, "margin": fp.margin, "physical_margin": fp.physical_margin}

    # -- Haines-chart constraint (seed eqs. 5, 7-9, 33) ------------------------------------------------
    def _chart_haines(self, x: ArrayLike) -> HainesAnalysis:
        self.evaluation_counts["chart"] += 1
        return haines_parameters(self.scenario_for(x))

    def default_chart(self, kind: MarginKind = "physical") -> str:
        """The chart used when ``chart=None``: ``"compliant"`` for the physical margin of a "kv" contact,
        ``"rigid"`` otherwise (module docstring)."""
        if kind not in MARGIN_KINDS:
            raise ValueError(f"kind = {kind!r} must be one of {MARGIN_KINDS}")
        law = self.scenario.joint.contact.law
        return "compliant" if kind == "physical" and law == _COMPLIANT_LAW else "rigid"

    def _resolve(self, kind: str, chart: str | None, surface: str | None) -> tuple[str, str]:
        if kind not in MARGIN_KINDS:
            raise ValueError(f"kind = {kind!r} must be one of {MARGIN_KINDS}")
        ch = self.default_chart(kind) if chart is None else chart  # type: ignore[arg-type]
        if ch not in CHARTS:
            raise ValueError(f"chart = {chart!r} must be one of {CHARTS} or None (the default chart)")
        surf = COMPLIANT_SURFACE if surface is None else surface
        if surf not in _SURFACES:
            raise ValueError(
                f"surface = {surface!r} must be one of {_SURFACES} or None ({COMPLIANT_SURFACE!r})"
            )
        if ch == "compliant":
            if kind == "seed":
                raise ValueError(
                    "kind = 'seed' (f(h1, h2) - h3, eq. 33) is defined on the rigid chart only; use "
                    "kind='physical' with chart='compliant', or chart='rigid'"
                )
            law = self.scenario.joint.contact.law
            if law != _COMPLIANT_LAW:
                raise ValueError(
                    f"chart = 'compliant': the contact law is {law!r}, but the compliant chart is "
                    f"tabulated for "
                    f"{_COMPLIANT_LAW!r} only; use chart='rigid'"
                )
        elif surface is not None:
            raise ValueError("surface applies to chart='compliant' only")
        return ch, surf

    @staticmethod
    def _margin_of(fp: Any, kind: str) -> float:
        return float(fp.margin if kind == "seed" else fp.physical_margin)

    def _compliant_coordinates(self, x: FloatArray, ha: HainesAnalysis) -> list[tuple[Any, FloatArray]]:
        """(flypast, q = (h1, h2, h3, Pi, zeta)) of every flypast with a finite h1."""
        from .haines.compliant import contact_groups
        from .haines.compliant_criteria import scenario_contact

        rc = scenario_contact(self.scenario_for(x))
        out = []
        for fp in ha.flypasts:
            if math.isfinite(fp.h1):
                ct = contact_groups(fp, rc)
                out.append((fp, np.array([fp.h1, fp.h2, fp.h3, ct.pi, ct.zeta])))
        if not out:
            raise ValueError(f"no flypast of design {np.asarray(x).tolist()} has a finite h1")
        return out

    def chart_margin(
        self, x: ArrayLike, kind: MarginKind = "seed", *, chart: str | None = None, surface: str | None = None
    ) -> float:
        """Smallest chart margin over the flypasts of design ``x`` (counted as a chart evaluation).

        ``kind="seed"``: ``f(h1, h2) - h3`` (seed eq. 33; the constraint ``Y1 = h3 + M - f <= 0`` is
        ``margin >= M``); ``kind="physical"``: ``h1 / h1*(h3, h2) - 1`` (rigid chart) or ``h1 / h1*(h3, h2;
        Pi, zeta) - 1`` (compliant chart). ``chart``: ``"rigid"``, ``"compliant"`` or None (the default chart,
        :meth:`default_chart`); ``surface``: the compliant surface, ``"conservative"`` or ``"raw"`` (default
        :data:`COMPLIANT_SURFACE`).
        """
        self.require_coupler_design("chart_margin")
        ch, surf = self._resolve(kind, chart, surface)
        if self.scenario.extra_joints:  # every clearance joint with the others ideal: the smallest margin
            return min(
                p.chart_margin(x, kind, chart=chart, surface=surface) for p in self.joint_problems().values()
            )
        x = self._design(x)
        ha = self._chart_haines(x)
        if ch == "rigid":
            return min(self._margin_of(fp, kind) for fp in ha.flypasts)
        conservative = surf == "conservative"
        coords = self._compliant_coordinates(x, ha)
        return min(_compliant_margin_and_gradient(q, conservative)[0] for _, q in coords)

    def chart_margin_gradient(
        self,
        x: ArrayLike,
        kind: MarginKind = "seed",
        *,
        chart: str | None = None,
        surface: str | None = None,
        step: float = 1e-5,
        central: bool = False,
    ) -> FloatArray:
        """d(margin)/dx of the critical flypast by the seed's chain rule (eqs. 7-9).

        ``dmargin/dq`` comes from the threshold surface's shape-function derivatives (eq. 8; for the
        compliant chart the multilinear interpolant's derivatives in (h1, h2, h3, Pi, zeta)) and ``Dq/Db_j``
        from finite differences of the chart coordinates (eq. 9; forward by default, steps ``step`` times
        the bounds' widths), the flypast being tracked by its crank angle; h2 differences are wrapped to
        (-180, 180] deg. The critical flypast is the one with the smallest margin on the chart used.
        """
        from .haines.surface import shipped_surface

        self.require_coupler_design("chart_margin_gradient")
        ch, surf = self._resolve(kind, chart, surface)
        if (
            self.scenario.extra_joints
        ):  # the gradient of the joint whose margin is the smallest (the active one)
            probs = list(self.joint_problems().values())
            worst = min(probs, key=lambda p: p.chart_margin(x, kind, chart=chart, surface=surface))
            return worst.chart_margin_gradient(
                x, kind, chart=chart, surface=surface, step=step, central=central
            )
        x = self._design(x)
        ha = self._chart_haines(x)

        def coords(h: HainesAnalysis, at: FloatArray) -> list[tuple[Any, FloatArray]]:
            if ch == "rigid":
                return [(fp, np.array([fp.h1, fp.h2, fp.h3])) for fp in h.flypasts]
            return self._compliant_coordinates(at, h)

        if ch == "rigid":
            fp = ha.critical_flypast
            q0 = np.array([fp.h1, fp.h2, fp.h3])
            surface_r = shipped_surface()
            if kind == "seed":
                _, f1, f2 = surface_r.value_and_gradient(fp.h1, fp.h2)
                dm_dq = np.array([float(f1), float(f2), -1.0])
            else:
                pm_grad = surface_r.physical_margin_and_gradient(fp.h1, fp.h2, fp.h3)[1]
                dm_dq = np.asarray(pm_grad, dtype=float)
        else:
            conservative = surf == "conservative"
            scored = [(_compliant_margin_and_gradient(q, conservative), fp, q) for fp, q in coords(ha, x)]
            (_, dm_dq), fp, q0 = min(scored, key=lambda t: t[0][0])
        widths = self.bounds.upper - self.bounds.lower
        dq = np.zeros((q0.size, 3))
        for j in range(3):
            d = step * widths[j]
            pts = (x + d * np.eye(3)[j], x - d * np.eye(3)[j]) if central else (x + d * np.eye(3)[j],)
            vals = []
            for xp in pts:
                xp[0] = max(xp[0], 0.0)
                other = coords(self._chart_haines(xp), xp)
                _, q = min(
                    other, key=lambda t: abs(np.angle(np.exp(1j * (t[0].crank_angle - fp.crank_angle))))
                )
                vals.append(q)
            diff = vals[0] - (vals[1] if central else q0)
            diff[1] = (diff[1] + 180.0) % 360.0 - 180.0
            dq[:, j] = diff / ((2.0 if central else 1.0) * (pts[0][j] - x[j] if not central else d))
        return (dm_dq[:, None] * dq).sum(axis=0)  # not ``@``: BLAS kernels round differently

    def chart_constraint(
        self,
        design_margin: float = 0.0,
        kind: MarginKind = "seed",
        *,
        chart: str | None = None,
        surface: str | None = None,
    ) -> dict[str, Any]:
        """SciPy-style inequality ``margin(x) - M >= 0`` (seed eq. 33), with its gradient.

        ``chart``, ``surface``: as in :meth:`chart_margin` (checked here, so a bad value fails at once).
        """
        m = float(design_margin)
        if not math.isfinite(m):
            raise ValueError(f"design_margin = {design_margin!r} must be finite")
        self.require_coupler_design("chart_constraint")
        self._resolve(kind, chart, surface)
        return {
            "type": "ineq",
            "fun": lambda x: self.chart_margin(x, kind, chart=chart, surface=surface) - m,
            "jac": lambda x: self.chart_margin_gradient(x, kind, chart=chart, surface=surface),
        }

    def scipy_bounds(self) -> list[tuple[float, float]]:
        return list(zip(self.bounds.lower.tolist(), self.bounds.upper.tolist(), strict=True))

    def minimize_objective(
        self,
        constraint: dict[str, Any],
        x0: ArrayLike,
        *,
        optimizer: str = "slsqp",
        options: dict[str, Any] | None = None,
        callback: Callable[..., object] | None = None,
    ) -> OptimizeResult:
        """Minimize J over the design box subject to ``constraint`` (seed eqs. 2-3), from ``x0``.

        Parameters
        ----------
        constraint : dict
            SciPy-style inequality ``{"type": "ineq", "fun": c, "jac": dc}`` meaning ``c(x) >= 0``, e.g.
            :meth:`chart_constraint`.
        x0 : array_like
            Initial design (m [kg], a [m], b [m]).
        optimizer : str
            ``"slsqp"``: :func:`scipy.optimize.minimize` with SLSQP, default options ``maxiter=200,
            ftol=1e-12``; ``"gradient-projection"``: the seed's method
            (:func:`clearance_env.optimize.gradient_projection`) with the weights ``W = diag(1 / width^2)``
            of the design box (each variable measured in its own range), ``maxiter=300, ctol=1e-4`` and its
            default Armijo step rule (``options={"step_rule": "seed"}``: the seed's eq. 12). Both
            take J's analytic gradient (:meth:`objective_gradient`) and the box (:meth:`scipy_bounds`).
        options : dict, optional
            Options of the optimizer, replacing the defaults above.
        callback : callable, optional
            Passed to the optimizer as it takes it (SLSQP: ``callback(xk)`` or
            ``callback(intermediate_result)``; gradient projection: an ``OptimizeResult`` per iteration,
            True stops).

        Returns
        -------
        scipy.optimize.OptimizeResult
            The optimizer's result.
        """
        problem = {"jac": self.objective_gradient, "constraints": [constraint], "bounds": self.scipy_bounds()}
        if optimizer == "slsqp":
            opts = {"maxiter": 200, "ftol": 1e-12, **(options or {})}
            return minimize(self.objective, x0, method="SLSQP", options=opts, callback=callback, **problem)
        if optimizer == "gradient-projection":
            widths = self.bounds.upper - self.bounds.lower
            opts = {"weights": 1.0 / widths**2, "maxiter": 300, "ctol": 1e-4, **(options or {})}
            return gradient_projection(self.objective, x0, callback=callback, **problem, **opts)
        raise ValueError(f"optimizer = {optimizer!r} must be one of ('slsqp', 'gradient-projection')")

    def reset_counts(self) -> None:
        self.evaluation_counts.clear()


def _joint_scenarios(scenario: Scenario) -> list[Scenario]:
    """``scenario`` once per clearance joint, that joint alone (the others ideal): what the chart sees; the
    scenario itself when it has one clearance joint."""
    if not scenario.extra_joints:
        return [scenario]
    return [scenario.only_joint(name) for name in scenario.clearance_joint_names]


def _joint_fields(run: Any, scenario: Scenario) -> dict[str, Any]:
    """``joint`` and ``joint_margins`` of a DesignEvaluation from a simulation (a SimulationResult or a
    batched summary)."""
    stats = getattr(run, "joint_statistics", None) or {scenario.joint.name: run.statistics}
    margins = {k: float(v.contact_margin) for k, v in stats.items()}
    worst = max(stats, key=lambda j: (stats[j].loss_events_per_rev, -stats[j].contact_margin))
    return {"joint": worst, "joint_margins": margins, "joint_statistics": dict(stats)}


def _half_design_body_length(scenario: Scenario) -> float:
    """Default l_ref [m]: half the coupler's length (``l3 / 2``), or for a mechanism without a coupler half the
    length of the body carrying the design counterweight (the body lengths of :class:`Scenario`'s check)."""
    mechanism = scenario.mechanism
    if hasattr(mechanism, "coupler_length"):
        return 0.5 * float(mechanism.coupler_length)
    from .params import _mechanism_info

    info = _mechanism_info(mechanism)
    return 0.5 * float(info.bodies[scenario.counterweight.body]) if info is not None else math.nan
