"""One design trial, shared by the single and the batched environments (no Gymnasium here).

A trial maps an action in ``[-1, 1]^3`` to a counterweight design, evaluates it at the trial's operating
conditions through :meth:`clearance_env.design.CounterweightProblem.evaluate_batch` (so a batch of trials is one
compiled call), and turns each evaluation into the reward of :mod:`clearance_env.rewards` and an ``info`` dict.
An evaluation that raises or fails numerically becomes a penalized trial with the reason in ``info["failure"]``;
a trial never raises because of the physics.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from ..design import FIDELITIES, CounterweightProblem, DesignBounds, DesignEvaluation
from ..mechanism.kinds import mechanism_types
from ..params import CONTACT_LAWS, Counterweight, Scenario, preset
from ..rewards import RewardWeights, reward_terms, shaking_force_ratio, shaking_force_rms
from ..robust.mechanism_file import CounterweightSpace

__all__ = ["MECHANISMS", "DesignTrials", "resolve_mechanism", "resolve_scenario"]

MECHANISMS = tuple(mechanism_types())
"""Mechanism names of the environments' ``mechanism=`` argument (the types of :mod:`clearance_env.mechanism.kinds`)."""


def resolve_mechanism(base: Scenario, mechanism: Any, joint: str | None) -> Scenario:
    """``base`` with the mechanism (a name of :data:`MECHANISMS`, an instance of a type's parameter class, or a
    ``SliderCrank``/``FourBar``; None keeps base's) and the clearance joint ``joint`` (None: base's, ``"A"`` by
    default); ValueError naming a bad one."""
    sc = base
    if mechanism is not None:
        types = mechanism_types()
        if isinstance(mechanism, str):
            if mechanism not in types:
                raise ValueError(
                    f"mechanism = {mechanism!r} must be one of {MECHANISMS} or a SliderCrank/FourBar"
                )
            entry = types[mechanism]
            mechanism = entry.mechanism()
        else:
            entry = next((e for e in types.values() if isinstance(mechanism, e.params_class)), None)
            if entry is None:
                raise ValueError(
                    f"mechanism = {mechanism!r} must be one of {MECHANISMS} or a SliderCrank/FourBar"
                )
            mechanism = entry.mechanism(mechanism)
        if sc.counterweight.body in entry.bodies:
            sc = replace(sc, mechanism=mechanism)
        else:  # the base's design counterweight sits on a body this type has not
            sc = replace(sc, mechanism=mechanism, counterweight=Counterweight(body=entry.design_body))
    if joint is not None:
        sc = replace(sc, joint=replace(sc.joint, name=joint))  # Scenario validates the joint name
    return sc


def resolve_scenario(
    scenario: Scenario | str,
    omega: float | None = None,
    clearance: float | None = None,
    contact_law: str | None = None,
    contact_stiffness: float | None = None,
) -> Scenario:
    """A preset name or scenario, with the environments' overrides applied (validated)."""
    base = preset(scenario) if isinstance(scenario, str) else scenario
    if not isinstance(base, Scenario):
        raise ValueError(f"scenario = {scenario!r} must be a Scenario or a preset name")
    if omega is not None:
        base = base.with_omega(omega)
    if clearance is not None:
        base = base.with_clearance(clearance)
    if contact_law is not None:
        if contact_law not in CONTACT_LAWS:
            raise ValueError(f"contact_law = {contact_law!r} must be one of {CONTACT_LAWS}")
        base = base.with_contact(law=contact_law, stiffness=contact_stiffness)
    elif contact_stiffness is not None:
        base = base.with_contact(stiffness=contact_stiffness)
    return base


class DesignTrials:
    """The problem, the reward and the evaluation of batches of actions (docs: environments)."""

    def __init__(
        self,
        base: Scenario,
        *,
        fidelity: str,
        objective: str,
        bounds: DesignBounds | None,
        reference_length: float | None,
        revolutions: float,
        simulation_options: Mapping[str, Any] | None,
        reward_weights: RewardWeights,
        counterweights: CounterweightSpace | None = None,
    ) -> None:
        if fidelity not in FIDELITIES:
            raise ValueError(f"fidelity = {fidelity!r} must be one of {FIDELITIES}")
        self.fidelity = fidelity
        self.weights = reward_weights
        self.problem = CounterweightProblem(
            base,
            bounds=bounds,
            objective=objective,  # type: ignore[arg-type]
            reference_length=reference_length,
            fidelity=fidelity,
            revolutions=revolutions,
            simulation_options=simulation_options,  # type: ignore[arg-type]
        )
        if counterweights is not None and not isinstance(counterweights, CounterweightSpace):
            raise ValueError(f"counterweights = {counterweights!r} must be a CounterweightSpace")
        if counterweights is not None and counterweights.size == 0:
            raise ValueError(
                "counterweights: the space has no free field (mass, a or b given as an interval)"
            )
        self._bare: tuple[Any, float] | None = None  # (mechanism, its RMS shaking force) of the last ratio
        self.space = counterweights
        """The design vector's space (None: the coupler counterweight (m, a, b) within ``bounds``)."""
        if counterweights is not None:  # every counterweight of the box must be valid on this mechanism
            for x in (counterweights.lower, counterweights.upper):
                counterweights.scenario_for(base, x)
        # every fidelity reads Haines' chart (info has the chart margins): fail now, naming the file, if it is
        # missing or corrupt, rather than return penalized trials forever
        from ..haines.surface import shipped_surface

        shipped_surface()

    @property
    def action_size(self) -> int:
        """Components of an action: 3 (coupler m, a, b) or the size of :attr:`space`."""
        return 3 if self.space is None else self.space.size

    def design_from_action(self, action: Any) -> np.ndarray:
        """The physical design of an action (clipped to [-1, 1]); ValueError for a non-real or non-finite one."""
        raw = np.asarray(action)
        if raw.dtype.kind not in "fiub":
            raise ValueError(f"action {raw!r} must be real numbers (got dtype {raw.dtype})")
        a = raw.astype(np.float64)
        if a.shape != (self.action_size,):
            raise ValueError(f"action must have shape ({self.action_size},), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action {a.tolist()} must be finite (NaN or inf given)")
        if self.space is not None:
            return self.space.from_unit(a)
        return self.problem.bounds.from_unit(a)

    def _placed(
        self, designs: np.ndarray, scenarios: Sequence[Scenario]
    ) -> tuple[np.ndarray, list[Scenario]]:
        """Designs of :attr:`space` as coupler designs (n, 3) on scenarios carrying the other counterweights."""
        if self.space is None:
            return designs, list(scenarios)
        placed = [self.space.scenario_for(sc, x) for x, sc in zip(designs, scenarios, strict=True)]
        coupler = np.array([[s.counterweight.mass, s.counterweight.a, s.counterweight.b] for s in placed])
        return coupler.reshape(-1, 3), placed

    def objective(self, x: np.ndarray) -> float:
        """J [kg m^2] of design ``x`` (:meth:`CounterweightSpace.objective` for a space)."""
        if self.space is None:
            return self.problem.objective(x)
        return self.space.objective(x, self.problem.objective_name, self.problem.reference_length)

    def run(
        self, designs: np.ndarray, scenarios: Sequence[Scenario], conditions: Sequence[Mapping[str, float]]
    ) -> list[tuple[float, dict[str, Any], DesignEvaluation | None]]:
        """Evaluate the designs (n, action_size) at their scenarios; (reward, info, evaluation) per trial."""
        actions = designs
        designs, scenarios = self._placed(actions, scenarios)  # validated box: placing cannot fail
        try:
            evaluations: list[DesignEvaluation | None] = list(
                self.problem.evaluate_batch(designs, scenarios, self.fidelity)
            )
            failures = [""] * len(evaluations)
        except (ValueError, ArithmeticError, RuntimeError):  # one bad design: evaluate one by one
            evaluations, failures = [], []
            for x, sc in zip(designs, scenarios, strict=True):
                try:
                    evaluations.append(self.problem.evaluate_batch(x[None], [sc], self.fidelity)[0])
                    failures.append("")
                except (ValueError, ArithmeticError, RuntimeError) as exc:  # never crash training
                    evaluations.append(None)
                    failures.append(f"{type(exc).__name__}: {exc}")
        return [
            self._outcome(x, ev, failure, cond, v, sc)
            for x, ev, failure, cond, v, sc in zip(
                designs, evaluations, failures, conditions, actions, scenarios, strict=True
            )
        ]

    def balance_ratio(self, x: np.ndarray, scenario: Scenario) -> float | None:
        """F_rms / F_rms,0 of coupler design ``x`` on ``scenario`` (:func:`clearance_env.rewards.
        shaking_force_ratio`); None (not computed) when the reward has no balance term."""
        if self.weights.balance_weight <= 0.0:
            return None
        sc = scenario.with_design(float(x[0]), float(x[1]), float(x[2]))
        if self._bare is None or self._bare[0] != sc.mechanism:
            self._bare = (sc.mechanism, shaking_force_rms(sc.mechanism, (), sc.omega))
        return shaking_force_ratio(sc, reference=self._bare[1])

    def _outcome(
        self,
        x: np.ndarray,
        ev: DesignEvaluation | None,
        failure: str,
        conditions: Mapping[str, float],
        vector: np.ndarray | None = None,
        scenario: Scenario | None = None,
    ) -> tuple[float, dict[str, Any], DesignEvaluation | None]:
        j = self.objective(x if self.space is None or vector is None else vector)
        info: dict[str, Any] = {
            "design": {"m": float(x[0]), "a": float(x[1]), "b": float(x[2])},
            "Y0": float(x[0] * (x[1] ** 2 + x[2] ** 2)),
            "objective": float(j),
            "conditions": dict(conditions),
            "fidelity": self.fidelity,
        }
        if self.space is not None and vector is not None:
            info["design_vector"] = {n: float(v) for n, v in zip(self.space.names, vector, strict=True)}
        if ev is not None and not ev.success:
            failure = f"simulation failed: {ev.message}"
        ratio = None if scenario is None else self.balance_ratio(x, scenario)
        terms = reward_terms(j, None if failure else ev, self.weights, shaking_force_ratio=ratio)
        if ev is None or failure:
            info.update(status=-1, failure=failure, contact_lost=True)
        else:
            info.update(status=0, failure="", contact_lost=bool(ev.contact_lost))
            info.update({k: float(v) for k, v in ev.critical.items()})
            # None (not NaN) where the chart is unavailable: info must compare equal across identical runs
            for key, name in (
                ("chart_margin", "margin"),
                ("physical_margin", "physical_margin"),
                ("h1_threshold", "h1_threshold"),
            ):
                info[key] = float(ev.chart[name]) if name in ev.chart else None
            if ev.statistics is not None:
                st = ev.statistics
                info.update(
                    min_contact_force=st.min_contact_force,
                    max_contact_force=st.max_contact_force,
                    peak_impact_force=st.peak_impact_force,
                    min_force_ratio=st.min_force_ratio,
                    loss_events_per_rev_stderr=st.loss_events_per_rev_stderr,
                )
            info["worst_joint"] = ev.joint or None
        info["joints"] = {} if ev is None or failure else _joint_info(ev)
        reward = terms.pop("reward")
        info.update(terms)
        if ev is not None and ev.statistics is None and not failure:  # chart: no simulation
            info["chart_shortfall"] = info["free_flight_fraction"]
            info["free_flight_fraction"] = None
        return float(reward), info, ev

    @staticmethod
    def check_weight(name: str, value: float) -> float:
        if not (isinstance(value, int | float) and math.isfinite(value)):
            raise ValueError(f"{name} = {value!r} must be a finite number")
        return float(value)


def _joint_info(ev: DesignEvaluation) -> dict[str, dict[str, Any]]:
    """``info["joints"]``: each clearance joint's losses per revolution, free-flight fraction, contact margin and
    minimum force ratio (simulation), or its chart physical margin (the chart fidelity, the others ideal)."""
    if ev.joint_statistics:
        return {
            name: {
                "loss_events_per_rev": float(st.loss_events_per_rev),
                "free_flight_fraction": float(st.free_flight_fraction),
                "contact_margin": float(st.contact_margin),
                "min_force_ratio": float(st.min_force_ratio),
            }
            for name, st in ev.joint_statistics.items()
        }
    return {
        name: {"physical_margin": None if not math.isfinite(m) else float(m)}
        for name, m in ev.joint_margins.items()
    }
