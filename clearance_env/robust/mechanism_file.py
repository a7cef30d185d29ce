r"""The ``[mechanism]`` and counterweight sections of a mechanism file (docs: design-cli).

Every command reads one TOML file (:mod:`clearance_env.robust.config`); this module parses the part that says which
linkage it is and where its counterweights sit:

* ``[mechanism] type`` is ``"slider-crank"`` (the default: the keys of :class:`clearance_env.params.SliderCrank`)
  or ``"four-bar"`` (the keys of :class:`clearance_env.params.FourBar`: four lengths, three masses, optional
  centroidal inertias, centres of mass and the assembly branch).
* Counterweights are point masses at ``(a, b)`` from a moving body's centre of mass in that body's frame (x from
  the body's first joint to its second: crank O2->A, coupler A->B, rocker O4->B; the slider's frame is parallel to
  its guide). The single table ``[counterweight]`` (today's form) gives the bounds ``[low, high]`` of the coupler's
  three design variables; ``[[counterweight]]`` tables, one per counterweight, name the ``body`` and give each of
  ``mass``, ``a``, ``b`` as a number (fixed) or a pair ``[low, high]`` (a design variable with those bounds).

A mechanism that cannot assemble over a full revolution is refused before any dataclass sees it, with the crank
angles where it cannot (slider-crank: ``|s - l2 sin(theta)| >= l3``; four-bar: the distance ``|A - O4|`` leaves
``[|l3 - l4|, l3 + l4]``, which happens exactly when the four-bar is not a Grashof crank-rocker or double crank).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..mechanism.kinds import get, mechanism_types, type_name
from ..params import MAX_COUNTERWEIGHT_ARM_RATIO, MAX_COUNTERWEIGHT_MASS_RATIO, Counterweight, Scenario

__all__ = [
    "BODIES",
    "COUNTERWEIGHT_KEYS",
    "MECHANISM_KEYS",
    "MECHANISM_TYPES",
    "REVOLUTE_JOINTS",
    "CounterweightEntry",
    "CounterweightSpace",
    "DesignVariable",
    "assembly_failure",
    "mechanism_type",
]

_TYPES = mechanism_types()

MECHANISM_TYPES = tuple(_TYPES)
"""Values of ``[mechanism] type`` (default ``"slider-crank"``): the names of
:mod:`clearance_env.mechanism.kinds`."""

MECHANISM_KEYS: dict[str, dict[str, str]] = {
    name: {key: k.help for key, k in entry.keys.items()} for name, entry in _TYPES.items()
}
"""The keys of ``[mechanism]`` for each type (besides ``type``), with what they take."""

REQUIRED_FOUR_BAR = _TYPES["four-bar"].required
"""Keys a four-bar must give (the preset is a slider-crank: nothing to fall back to)."""

BODIES = {name: entry.bodies for name, entry in _TYPES.items()}
"""Moving bodies of each type, the bodies a counterweight may sit on."""

REVOLUTE_JOINTS = {name: entry.revolute_joints for name, entry in _TYPES.items()}
"""Revolute joints of each type (the joints ``[clearance] joint`` may name), as (first, second) body pairs:
O2 = (ground, crank), A = (crank, coupler), B = (coupler, rocker | slider), O4 = (ground, rocker)."""

COUNTERWEIGHT_KEYS: dict[str, str] = {
    "body": "the body it sits on, a moving body of the type: "
    + "; ".join(f"{name}: {', '.join(bodies)}" for name, bodies in BODIES.items()),
    "mass": f"point mass [kg]: a number (fixed) or [low, high] (a design variable), >= 0, at most "
    f"{MAX_COUNTERWEIGHT_MASS_RATIO:g} x the moving mass but the crank's (slider-crank: coupler + slider)",
    "a": f"position along the body's x axis from its centre of mass [m]: a number or [low, high], |a| <= "
    f"{MAX_COUNTERWEIGHT_ARM_RATIO:g} x the body's length (default 0)",
    "b": "position perpendicular to it (90 deg counter-clockwise) [m]: a number or [low, high], same bound "
    "(default 0)",
}
"""Keys of a ``[[counterweight]]`` table."""

_FIELDS = ("mass", "a", "b")


def mechanism_type(mechanism: Any) -> str:
    """The registered type name (``"slider-crank"``, ``"four-bar"``, ...) of a mechanism object, or
    ``"linkage"`` (a general description)."""
    return type_name(mechanism)


def _intervals(ok: np.ndarray, deg: np.ndarray) -> list[tuple[float, float]]:
    """Contiguous runs of ``~ok`` on the periodic grid ``deg`` as (first, last) angles."""
    bad = ~ok
    if not bad.any():
        return []
    runs: list[tuple[float, float]] = []
    start = None
    n = deg.size
    first_good = int(np.argmax(ok))  # start scanning after a good sample so wrapped runs stay whole
    for k in range(n + 1):
        i = (first_good + k) % n
        if bad[i] and start is None:
            start = i
        if (not bad[i] or k == n) and start is not None:
            last = (i - 1) % n
            runs.append((float(deg[start]), float(deg[last])))
            start = None
    return sorted(runs)


def assembly_failure(kind: str, values: dict[str, float], samples: int = 36000) -> str | None:
    """Why a mechanism of ``kind`` with the lengths in ``values`` cannot assemble at some crank angle, naming
    the angles (on a 0.01 deg grid), or None when it assembles over the whole revolution."""
    deg = np.arange(samples) * (360.0 / samples)
    entry = get(kind)
    judged = None if entry is None else entry.assembly(values, np.radians(deg))
    if judged is None:
        return None
    ok, why = judged
    runs = _intervals(ok, deg)
    if not runs:
        return None
    text = ", ".join(f"{a:.2f}" if a == b else f"{a:.2f}-{b:.2f}" for a, b in runs[:3])
    return f"the {kind} cannot assemble at crank angles {text} deg ({why})"


@dataclass(frozen=True)
class CounterweightEntry:
    """One counterweight of the file: its body and the interval of each of mass, a, b (low == high: fixed)."""

    body: str
    mass: tuple[float, float]
    a: tuple[float, float] = (0.0, 0.0)
    b: tuple[float, float] = (0.0, 0.0)
    label: str = "[counterweight]"
    """Where it is in the file (``[counterweight]`` or ``[[counterweight]] #k``), for messages."""

    @property
    def free(self) -> tuple[str, ...]:
        """The design variables of this entry (the fields given as a pair), in the order mass, a, b."""
        return tuple(f for f in _FIELDS if getattr(self, f)[0] < getattr(self, f)[1])

    @property
    def fixed(self) -> bool:
        """True when every field is a number (the counterweight is part of the mechanism)."""
        return not self.free

    def values(self, given: dict[str, float] | None = None) -> tuple[float, float, float]:
        """(mass, a, b) with the free fields from ``given`` (a fixed field takes its value)."""
        given = given or {}
        out = []
        for f in _FIELDS:
            lo, hi = getattr(self, f)
            out.append(float(given[f]) if f in given else lo if lo == hi else math.nan)
        return out[0], out[1], out[2]

    def extreme(self) -> tuple[float, float, float]:
        """The heaviest, farthest counterweight of the box (its validity bounds every design)."""
        return self.mass[1], max(abs(v) for v in self.a), max(abs(v) for v in self.b)


@dataclass(frozen=True)
class DesignVariable:
    """A free field of a counterweight entry: one component of the design vector."""

    entry: int
    """Index of the counterweight in the file's list."""
    body: str
    field: str
    """``"mass"``, ``"a"`` or ``"b"``."""
    bounds: tuple[float, float]

    @property
    def name(self) -> str:
        return f"{self.body}.{self.field}"


@dataclass(frozen=True)
class CounterweightSpace:
    """The design vector of a list of counterweights: one component per free field, in list order.

    ``x`` maps onto a scenario by :meth:`scenario_for`: every counterweight at its value (fixed) or at ``x``; the
    first one on the coupler is the scenario's ``counterweight`` (the one ``--design`` sets), the others its
    ``extra_counterweights``. :meth:`coupler` is today's space, ``(m, a, b)`` of the coupler's counterweight.

    Examples
    --------
    >>> space = CounterweightSpace.coupler()
    >>> space.names
    ('coupler.mass', 'coupler.a', 'coupler.b')
    """

    entries: tuple[CounterweightEntry, ...]

    @classmethod
    def coupler(
        cls,
        mass: tuple[float, float] = (0.0, 0.3),
        a: tuple[float, float] = (-0.2, 0.2),
        b: tuple[float, float] = (-0.1, 0.1),
    ) -> CounterweightSpace:
        """The coupler's counterweight with free mass, a and b (the defaults of
        :class:`clearance_env.design.DesignBounds`)."""
        return cls((CounterweightEntry("coupler", mass, a, b),))

    @property
    def variables(self) -> tuple[DesignVariable, ...]:
        return tuple(
            DesignVariable(i, e.body, f, getattr(e, f)) for i, e in enumerate(self.entries) for f in e.free
        )

    @property
    def names(self) -> tuple[str, ...]:
        """``body.field`` of each component."""
        return tuple(v.name for v in self.variables)

    @property
    def size(self) -> int:
        return len(self.variables)

    @property
    def lower(self) -> np.ndarray:
        return np.array([v.bounds[0] for v in self.variables], dtype=float)

    @property
    def upper(self) -> np.ndarray:
        return np.array([v.bounds[1] for v in self.variables], dtype=float)

    def from_unit(self, u: Any) -> np.ndarray:
        """Affine map of ``u`` in [-1, 1]^size (clipped) onto the box (an action of the environments)."""
        u = np.clip(np.asarray(u, dtype=float).reshape(self.size), -1.0, 1.0)
        return self.lower + 0.5 * (u + 1.0) * (self.upper - self.lower)

    def to_unit(self, x: Any) -> np.ndarray:
        """Inverse of :meth:`from_unit` (not clipped)."""
        x = np.asarray(x, dtype=float).reshape(self.size)
        return 2.0 * (x - self.lower) / (self.upper - self.lower) - 1.0

    def contains(self, x: Any, tol: float = 1e-12) -> bool:
        """Whether ``x`` lies in the box (within ``tol``)."""
        x = np.asarray(x, dtype=float).reshape(self.size)
        return bool(np.all(x >= self.lower - tol) and np.all(x <= self.upper + tol))

    def counterweights(self, x: Any) -> tuple[Counterweight, ...]:
        """Every counterweight at design ``x``, in list order (ValueError for a wrong size or a non-finite
        value)."""
        values = np.asarray(x, dtype=float).reshape(-1)
        variables = self.variables
        if values.shape != (len(variables),) or not np.all(np.isfinite(values)):
            raise ValueError(
                f"design {values.tolist()} must be {len(variables)} finite values "
                f"({', '.join(self.names) or 'no design variables'})"
            )
        given: list[dict[str, float]] = [{} for _ in self.entries]
        for v, value in zip(variables, values, strict=True):
            given[v.entry][v.field] = float(value)
        return tuple(counterweight(e.body, *e.values(g)) for e, g in zip(self.entries, given, strict=True))

    def scenario_for(self, base: Scenario, x: Any) -> Scenario:
        """``base`` with every counterweight of the space at design ``x`` (class docstring)."""
        cws = self.counterweights(x)
        first = next((i for i, e in enumerate(self.entries) if e.body == "coupler"), None)
        extras = [c for i, c in enumerate(cws) if i != first]
        return place_counterweights(base, extras, None if first is None else cws[first])

    def objective(
        self, x: Any, objective: str = "mass-and-inertia", reference_length: float = 0.076
    ) -> float:
        """J [kg m^2] of the designed counterweights (those with a free field): the sum of each one's
        ``m (a^2 + b^2)`` (``"seed"``: Y0, seed eq. 4) plus ``m l_ref^2`` (``"mass-and-inertia"``); for the
        coupler's space, :meth:`clearance_env.design.CounterweightProblem.objective`."""
        if objective not in ("seed", "mass-and-inertia"):
            raise ValueError(f"objective = {objective!r} must be 'seed' or 'mass-and-inertia'")
        total = 0.0
        for e, c in zip(self.entries, self.counterweights(x), strict=True):
            if e.free:
                total += c.mass * (c.a * c.a + c.b * c.b)
                total += c.mass * reference_length**2 if objective == "mass-and-inertia" else 0.0
        return float(total)


def counterweight(body: str, mass: float, a: float, b: float) -> Counterweight:
    """A counterweight on ``body``."""
    return Counterweight(mass, a, b, body=body)


def place_counterweights(
    scenario: Scenario, extras: list[Counterweight], design: Counterweight | None
) -> Scenario:
    """``scenario`` with ``design`` as its coupler counterweight (None: none, on the body of the scenario's) and
    ``extras`` on any body."""
    return replace(
        scenario,
        counterweight=design if design is not None else Counterweight(body=scenario.counterweight.body),
        extra_counterweights=tuple(extras),
    )
