r"""Operating conditions of the design environments: what varies between episodes, how it is observed.

A *condition* is a physical quantity that the designer does not choose but the design must cope with:

| name | unit | sampled | applied to the scenario |
|---|---|---|---|
| ``omega`` | rad/s | uniform | crank speed |
| ``clearance`` | m | log-uniform | radial clearance e of joint A |
| ``stiffness`` | N/m (N/m^n for "ln") | log-uniform | contact stiffness |
| ``length_scale`` | - | uniform | factor on l2, l3, the offset s (four-bar: l1-l4, centres of mass); inertias ~ l^2 |
| ``mass_scale`` | - | uniform | factor on m2, m3, m4 (inertias scale with m) |

A :class:`ConditionSpace` gives every condition a range ``[low, high]`` (``low == high``: fixed at that value). An
episode draws the varying ones from the environment's ``np_random`` in the order of the table (one uniform number
each, so the draws do not depend on which conditions vary). The observation is each condition normalized over its
range, ``2 (v - low) / (high - low) - 1`` (on the logarithm for the log-sampled ones), 0 for a fixed condition, and
clipped to ``[-OBS_LIMIT, OBS_LIMIT]``: conditions set outside the range (``reset(options={"conditions": ...})``,
held-out extrapolation) stay observable up to one range width beyond either end.

Honesty of the observation (the ``-v1`` environments): a condition the observation does not carry (fixed, so
observed as 0) cannot be set to another value by ``reset(options=...)``: :meth:`ConditionSpace.refuse_unobserved`
raises ``ValueError`` naming it (give it a range to vary it), because the same observation would then stand for
different physics. A varying condition set outside its range is accepted but flagged:
:meth:`ConditionSpace.outside` names it (``info["out_of_envelope"]``), a :class:`OutsideEnvelopeWarning` is
issued, and :meth:`ConditionSpace.clipped` says when the observation saturates at ``+-OBS_LIMIT``
(``info["observation_clipped"]``: beyond that, different conditions give the same observation).

:data:`CONTEXTUAL_ENVELOPE` is the training envelope of ``SliderCrankClearanceContextual-v0`` and
:data:`HELD_OUT_CONDITIONS` the package's held-out evaluation set (the same for every user): a 4 x 4 grid of
speeds and clearances inside the envelope, none on the envelope's edges, plus 6 points outside it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from ..params import FourBar, Scenario

__all__ = [
    "CONDITIONS",
    "CONTEXTUAL_ENVELOPE",
    "FOUR_BAR_ENVELOPE",
    "FULL_ENVELOPE",
    "HELD_OUT_CONDITIONS",
    "OBS_LIMIT",
    "RESET_OPTIONS",
    "ConditionSpace",
    "OutsideEnvelopeWarning",
    "apply_conditions",
    "reference_conditions",
    "reset_conditions",
]

CONDITIONS = ("omega", "clearance", "stiffness", "length_scale", "mass_scale")
"""Every condition, in observation (and sampling) order."""
LOG_SAMPLED = {
    "omega": False,
    "clearance": True,
    "stiffness": True,
    "length_scale": False,
    "mass_scale": False,
}
OBS_LIMIT = 3.0
"""Observations are clipped to [-OBS_LIMIT, OBS_LIMIT] (the range is [-1, 1] inside the envelope)."""
_SCALE_LIMITS = (0.5, 2.0)

CONTEXTUAL_ENVELOPE: dict[str, tuple[float, float]] = {"omega": (80.0, 120.0), "clearance": (25e-6, 100e-6)}
"""Training envelope of the contextual environment (other conditions at the reference scenario)."""

FOUR_BAR_ENVELOPE: dict[str, tuple[float, float]] = {"omega": (80.0, 150.0), "clearance": (50e-6, 300e-6)}
"""Training envelope of ``FourBarClearanceContextual-v1``: the operating envelope of examples/four_bar.toml."""

FULL_ENVELOPE: dict[str, tuple[float, float]] = {
    "omega": (80.0, 120.0),
    "clearance": (25e-6, 100e-6),
    "stiffness": (5e7, 2e8),
    "length_scale": (0.9, 1.1),
    "mass_scale": (0.8, 1.2),
}
"""Envelope of tier (a), ``SliderCrankClearanceContextualAll-v1``: all five conditions vary."""

HELD_OUT_CONDITIONS: tuple[dict[str, float], ...] = tuple(
    [{"omega": w, "clearance": e} for w in (85.0, 95.0, 105.0, 115.0) for e in (30e-6, 45e-6, 65e-6, 90e-6)]
    + [
        {"omega": 70.0, "clearance": 50e-6},
        {"omega": 130.0, "clearance": 50e-6},
        {"omega": 100.0, "clearance": 20e-6},
        {"omega": 100.0, "clearance": 125e-6},
        {"omega": 70.0, "clearance": 125e-6},
        {"omega": 130.0, "clearance": 125e-6},
    ]
)
"""The held-out condition set: 16 inside the contextual envelope, then 6 outside it (extrapolation)."""


class OutsideEnvelopeWarning(UserWarning):
    """An episode's conditions lie outside the environment's ranges (its training envelope): extrapolation."""


RESET_OPTIONS = ("conditions",)
"""The keys ``reset(options=...)`` of the design environments accepts."""


def reset_conditions(options: Mapping[str, object] | None) -> Mapping[str, float] | None:
    """The ``conditions`` of ``reset(options=...)``; ValueError for an unknown key or a non-mapping value.

    An unknown key (e.g. the typo ``"condition"``) is refused rather than ignored: ignoring it would run the
    episode at drawn conditions while the caller believes it set them.
    """
    if options is None:
        return None
    if not isinstance(options, Mapping):
        raise ValueError(f"options = {options!r} must be a dict (allowed keys: {RESET_OPTIONS})")
    unknown = [k for k in options if k not in RESET_OPTIONS]
    if unknown:
        raise ValueError(f"reset options: unknown key {unknown[0]!r}; allowed keys: {RESET_OPTIONS}")
    given = options.get("conditions")
    if given is not None and not isinstance(given, Mapping):
        raise ValueError(f"options['conditions'] = {given!r} must be a mapping of condition values")
    return given  # type: ignore[return-value]


def reference_conditions(scenario: Scenario) -> dict[str, float]:
    """The conditions of ``scenario`` itself (scale factors 1)."""
    return {
        "omega": float(scenario.omega),
        "clearance": float(scenario.clearance),
        "stiffness": float(scenario.joint.contact.stiffness),  # type: ignore[arg-type]
        "length_scale": 1.0,
        "mass_scale": 1.0,
    }


def apply_conditions(base: Scenario, conditions: Mapping[str, float]) -> Scenario:
    """``base`` with the given conditions (any subset of :data:`CONDITIONS`); ValueError for a bad one."""
    sc = base
    unknown = set(conditions) - set(CONDITIONS)
    if unknown:
        raise ValueError(f"unknown condition(s) {sorted(unknown)}; allowed: {CONDITIONS}")
    if "omega" in conditions and conditions["omega"] != sc.omega:
        sc = sc.with_omega(conditions["omega"])
    if "clearance" in conditions and conditions["clearance"] != sc.clearance:
        sc = sc.with_clearance(conditions["clearance"])
    if "stiffness" in conditions and conditions["stiffness"] != sc.joint.contact.stiffness:
        sc = sc.with_contact(stiffness=conditions["stiffness"])
    ls, ms = float(conditions.get("length_scale", 1.0)), float(conditions.get("mass_scale", 1.0))
    for name, v in (("length_scale", ls), ("mass_scale", ms)):
        if not (math.isfinite(v) and _SCALE_LIMITS[0] <= v <= _SCALE_LIMITS[1]):
            raise ValueError(f"condition {name} = {v!r} must lie in [{_SCALE_LIMITS[0]}, {_SCALE_LIMITS[1]}]")
    if (ls != 1.0 or ms != 1.0) and isinstance(sc.mechanism, FourBar):
        m = sc.mechanism
        sc = replace(
            sc,
            mechanism=replace(
                m,
                **{
                    f"{b}_length": getattr(m, f"{b}_length") * ls
                    for b in ("crank", "coupler", "rocker", "ground")
                },
                **{f"{b}_mass": getattr(m, f"{b}_mass") * ms for b in ("crank", "coupler", "rocker")},
                **{
                    f"{b}_inertia": getattr(m, f"{b}_inertia") * ms * ls * ls
                    for b in ("crank", "coupler", "rocker")
                },
                **{
                    f"{b}_com": tuple(c * ls for c in getattr(m, f"{b}_com"))
                    for b in ("crank", "coupler", "rocker")
                },
            ),
        )
    elif ls != 1.0 or ms != 1.0:
        m = sc.mechanism
        sc = replace(
            sc,
            mechanism=replace(
                m,
                crank_length=m.crank_length * ls,
                coupler_length=m.coupler_length * ls,
                offset=m.offset * ls,
                crank_mass=m.crank_mass * ms,
                coupler_mass=m.coupler_mass * ms,
                slider_mass=m.slider_mass * ms,
                crank_inertia=m.crank_inertia * ms * ls * ls,  # type: ignore[operator]
                coupler_inertia=m.coupler_inertia * ms * ls * ls,  # type: ignore[operator]
            ),
        )
    return sc


@dataclass(frozen=True)
class ConditionSpace:
    """The range of every condition (module docstring). Build it with :meth:`around`."""

    ranges: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    """``name -> (low, high)`` for every name of :data:`CONDITIONS`."""

    @classmethod
    def around(
        cls, base: Scenario, varying: Mapping[str, tuple[float, float]] | None = None
    ) -> ConditionSpace:
        """Every condition fixed at ``base``'s value except those in ``varying`` (``name -> (low, high)``)."""
        ref = reference_conditions(base)
        ranges = {k: (v, v) for k, v in ref.items()}
        for key, value in (varying or {}).items():
            if key not in CONDITIONS:
                raise ValueError(f"condition {key!r} is not one of {CONDITIONS}")
            try:
                lo, hi = (float(v) for v in value)
            except (TypeError, ValueError):
                raise ValueError(f"condition range {key} = {value!r} must be a pair (low, high)") from None
            if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo <= hi):
                raise ValueError(f"condition range {key} = {value!r} must satisfy 0 < low <= high, finite")
            ranges[key] = (lo, hi)
        space = cls(ranges)
        for corner in (
            space.lows(),
            space.highs(),
        ):  # fails now, naming the value, if the range is unphysical
            apply_conditions(base, corner)
        return space

    def lows(self) -> dict[str, float]:
        return {k: self.ranges[k][0] for k in CONDITIONS}

    def highs(self) -> dict[str, float]:
        return {k: self.ranges[k][1] for k in CONDITIONS}

    @property
    def varying(self) -> tuple[str, ...]:
        """Names of the conditions whose range is not a single value."""
        return tuple(k for k in CONDITIONS if self.ranges[k][1] > self.ranges[k][0])

    def sample(self, rng: np.random.Generator) -> dict[str, float]:
        """One draw: a uniform number per condition (all of them, in order), mapped onto the varying ranges."""
        u = rng.uniform(0.0, 1.0, len(CONDITIONS))
        out = {}
        for k, uk in zip(CONDITIONS, u, strict=True):
            lo, hi = self.ranges[k]
            if hi == lo:
                out[k] = lo
            elif LOG_SAMPLED[k]:
                out[k] = math.exp(math.log(lo) + float(uk) * (math.log(hi) - math.log(lo)))
            else:
                out[k] = lo + float(uk) * (hi - lo)
        return out

    def override(self, drawn: dict[str, float], given: Mapping[str, float] | None) -> dict[str, float]:
        """``drawn`` with the conditions in ``given`` set explicitly (validated; any value, not only in range)."""
        out = dict(drawn)
        for k, v in (given or {}).items():
            if k not in CONDITIONS:
                raise ValueError(f"unknown condition {k!r}; allowed: {CONDITIONS}")
            try:
                fv = float(v)
            except (TypeError, ValueError):
                raise ValueError(f"condition {k} = {v!r} is not a number") from None
            if not (math.isfinite(fv) and fv > 0.0):
                raise ValueError(f"condition {k} = {v!r} must be finite and > 0")
            out[k] = fv
        return out

    def refuse_unobserved(self, given: Mapping[str, float] | None) -> None:
        """ValueError when ``given`` sets a condition that this space does not observe (fixed) to another value.

        A fixed condition is observed as 0 whatever its value, so overriding it would give the same observation
        for different physics. Values equal to the fixed one (relative 1e-12) are accepted.
        """
        for k, v in (given or {}).items():
            if k not in self.ranges:
                continue  # unknown names are refused by override()
            lo, hi = self.ranges[k]
            try:
                fv = float(v)
            except (TypeError, ValueError):
                continue  # refused by override(), naming the value
            if hi == lo and not math.isclose(fv, lo, rel_tol=1e-12):
                raise ValueError(
                    f"condition {k} = {fv:g} is not observed by this environment ({k} is fixed at {lo:g}, "
                    f"observed as 0): give it a range (randomize / envelope) to vary it"
                )

    def outside(self, conditions: Mapping[str, float]) -> tuple[str, ...]:
        """Names of the varying conditions of ``conditions`` outside their range ``[low, high]``."""
        out = []
        for k in self.varying:
            lo, hi = self.ranges[k]
            if not lo * (1.0 - 1e-12) <= conditions[k] <= hi * (1.0 + 1e-12):
                out.append(k)
        return tuple(out)

    def clipped(self, conditions: Mapping[str, float]) -> bool:
        """Whether the observation of ``conditions`` saturates at ``+-OBS_LIMIT`` (:meth:`normalize`)."""
        raw = self._raw(conditions)
        return bool(np.any(np.abs(raw) > OBS_LIMIT))

    def outside_message(self, conditions: Mapping[str, float]) -> str:
        """One line naming the conditions outside the envelope, their ranges, and whether the observation clips."""
        parts = [
            f"{k} = {conditions[k]:g} outside [{self.ranges[k][0]:g}, {self.ranges[k][1]:g}]"
            for k in self.outside(conditions)
        ]
        text = "conditions outside the training envelope (extrapolation): " + ", ".join(parts)
        if self.clipped(conditions):
            text += (
                f"; the observation is clipped at +-{OBS_LIMIT:g}, so farther values give the same "
                "observation"
            )
        return text

    def normalize(self, conditions: Mapping[str, float]) -> np.ndarray:
        """The observation of ``conditions`` (module docstring), float64 ``(len(CONDITIONS),)``."""
        return np.clip(self._raw(conditions), -OBS_LIMIT, OBS_LIMIT)

    def _raw(self, conditions: Mapping[str, float]) -> np.ndarray:
        out = np.zeros(len(CONDITIONS))
        for i, k in enumerate(CONDITIONS):
            lo, hi = self.ranges[k]
            if hi > lo:
                v = conditions[k]
                if LOG_SAMPLED[k]:
                    v, lo, hi = math.log(v), math.log(lo), math.log(hi)
                out[i] = 2.0 * (v - lo) / (hi - lo) - 1.0
        return out
