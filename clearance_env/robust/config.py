r"""A mechanism file: the linkage, its counterweights, operating envelope, design box and requirement (docs:
design-cli).

One TOML file serves every command (``clearance-env hparams|simulate|scan|nominal|design --config FILE.toml``).
Every key is optional and falls back to ``preset`` (the seed's Table 1 slider-crank, docs: reference-scenario),
except the four-bar's lengths and masses. Unknown sections and keys are refused. All values in SI units::

    preset = "paper"
    [mechanism]      type = "slider-crank" (default) or "four-bar" (the keys of each type:
                     :data:`clearance_env.robust.mechanism_file.MECHANISM_KEYS`)
                     slider-crank: crank_length, coupler_length, offset [m]; crank_mass, coupler_mass,
                     slider_mass [kg]; crank_inertia, coupler_inertia [kg m^2] (centroidal; default m l^2 / 12)
                     four-bar: crank_length, coupler_length, rocker_length, ground_length [m]; crank_mass,
                     coupler_mass, rocker_mass [kg]; crank_inertia, coupler_inertia, rocker_inertia [kg m^2];
                     crank_com, coupler_com, rocker_com [x, y] [m]; branch ("open" | "crossed")
    [links]          youngs_modulus, crank_youngs_modulus [Pa]; density [kg/m^3]; depth [m] (in-plane section
                     depth); elements_crank, elements_coupler; structural_damping [-]; rotary_inertia (bool)
    [operating]      omega [rad/s]: a number or [low, high]
    [clearance]      joint (the clearance joint: "A", or another revolute joint) or joints = ["A", "B"]
                     (several clearance joints, rigid model only); radius [m] (radial
                     clearance e): a number or [low, high] (wear); contact ("kv", "ln", "kv-eq32"); stiffness: a
                     number or [low, high]; damping_ratio; friction; restitution and exponent ("ln"); pin_radius
    [clearance.NAME] one per clearance joint, optional: numbers overriding the [clearance] defaults for that
                     joint (radius, contact, stiffness, damping_ratio, friction, restitution, exponent,
                     pin_radius); an overridden key stays at its value over the envelope, the others follow the
                     envelope's ranges at every joint (:attr:`OperatingEnvelope.fixed`)
    [counterweight]  mass [kg], a [m], b [m]: [low, high] bounds of the coupler counterweight's design variables
    [[counterweight]] one table per counterweight: body; mass, a, b each a number (fixed) or [low, high]
                     (a design variable)
    [requirement]    min_force_ratio (0, 1]; objective ("mass-and-inertia" | "seed"); reference_length [m]
    [objective]      kind = "pareto" (a front of balancing against contact); objectives; population;
                     generations; rigid_revolutions
    [search]         method; budget (simulator calls); seed; chart (the chart stage's margin); revolutions,
                     transient_revolutions (each search point's run and its start-up); dip_lines
                     (the lines a repaired dip constrains); restore (bool: feasibility restoration)
    [verification]   grid = [clearances, stiffnesses] of the dense pass; revolutions, max_revolutions,
                     tolerance (steady-state criterion); resolution; neighbourhood (bool); workers;
                     warm_start (bool: warm starts along omega); model

``[links]`` maps onto :class:`clearance_env.flexible.FlexibleLinks` (``structural_damping`` is its
``damping_ratio``); the flexible links' ``clearance`` switch is not exposed (the joint always has clearance).

The study's :attr:`DesignStudy.scenario` is the mechanism at the envelope's centre with its fixed counterweights
(a counterweight with a design variable is left off: the original mechanism); its design variables are the free
fields of the counterweights, in file order (:attr:`DesignStudy.design_variables`).
Errors are ``ValueError`` naming the file, the key and the allowed range (or why).
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import MISSING, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..design import OBJECTIVES, CounterweightProblem, DesignBounds
from ..flexible import (
    DENSITY_RANGE,
    ELEMENTS_RANGE,
    SECTION_DEPTH_RANGE,
    STRUCTURAL_DAMPING_RANGE,
    YOUNGS_MODULUS_RANGE,
    FlexibleLinks,
)
from ..mechanism.kinds import mechanism_types
from ..params import (
    CLEARANCE_RANGE,
    CONTACT_LAWS,
    CONTACT_STIFFNESS_RANGE,
    DAMPING_RATIO_RANGE,
    EXPONENT_RANGE,
    FRICTION_RANGE,
    OMEGA_RANGE,
    PIN_RADIUS_RANGE,
    RESTITUTION_RANGE,
    Counterweight,
    preset,
)
from ..params import Scenario as _Scenario
from .chart import CHART_MARGINS
from .envelope import OperatingEnvelope, RobustRequirement
from .mechanism_file import (
    BODIES,
    COUNTERWEIGHT_KEYS,
    MECHANISM_KEYS,
    MECHANISM_TYPES,
    REVOLUTE_JOINTS,
    CounterweightEntry,
    CounterweightSpace,
    DesignVariable,
    assembly_failure,
    counterweight,
    place_counterweights,
)
from .methods import DIP_LINES, METHODS

__all__ = ["SCHEMA", "DesignStudy", "load_study", "parse_study"]

JOINT_OVERRIDE_KEYS = (
    "radius",
    "contact",
    "stiffness",
    "damping_ratio",
    "friction",
    "restitution",
    "exponent",
    "pin_radius",
)
"""Keys of a per-joint table ``[clearance.NAME]`` (each a number, ``contact`` a law name): that joint's own
value instead of the ``[clearance]`` default, fixed over the envelope."""
_OVERRIDE_TO_ENVELOPE = {
    "radius": "clearance",
    "stiffness": "stiffness",
    "contact": "law",
    "damping_ratio": "damping_ratio",
    "friction": "friction",
}

_NUMBER = "a number"
_RANGE = "a number or a pair [low, high]"
_PAIR = "a pair [low, high]"


def _mechanism_schema() -> dict[str, str]:
    out = {"type": f"the linkage, one of {', '.join(MECHANISM_TYPES)} (default slider-crank)"}
    for keys in MECHANISM_KEYS.values():
        for key, text in keys.items():
            if key in out:
                continue
            having = [k for k in MECHANISM_TYPES if key in MECHANISM_KEYS[k]]
            out[key] = text if len(having) == len(MECHANISM_TYPES) else f"{text} ({', '.join(having)} only)"
    return out


def _sci(x: float) -> str:
    """``1e6`` rather than ``1e+06``."""
    mantissa, exponent = f"{x:.0e}".split("e")
    return f"{mantissa}e{int(exponent)}"


_E_RANGE = f"[{_sci(YOUNGS_MODULUS_RANGE[0])}, {_sci(YOUNGS_MODULUS_RANGE[1])}]"

PARETO_OBJECTIVES = ("shaking_force_rms", "inertia", "contact_margin")
"""Objectives of ``[objective] kind = "pareto"``: the RMS shaking force relative to the bare mechanism's, the
counterweight inertia cost J and the rigid-chart contact margin over the envelope."""

SCHEMA: dict[str, dict[str, str]] = {
    "mechanism": _mechanism_schema(),
    "links": {
        "youngs_modulus": f"Young's modulus of the links [Pa], in {YOUNGS_MODULUS_RANGE}",
        "crank_youngs_modulus": f"Young's modulus of the crank [Pa], in {YOUNGS_MODULUS_RANGE} "
        "(default: youngs_modulus)",
        "density": f"density [kg/m^3], in {DENSITY_RANGE}",
        "depth": f"in-plane section depth [m], in {SECTION_DEPTH_RANGE}",
        "elements_crank": f"crank elements, an integer in {ELEMENTS_RANGE}",
        "elements_coupler": f"coupler elements, an integer in {ELEMENTS_RANGE}",
        "structural_damping": f"structural damping ratio at the first coupler mode [-], in {STRUCTURAL_DAMPING_RANGE}",
        "rotary_inertia": "rotary inertia of the sections, true or false",
        "flexible": "names of the flexible links (moving bodies; the others rigid bodies), e.g. ['coupler', 'rocker'] "
        "(default: every link; the slider-crank: its crank and coupler); a linkage other than the slider-crank "
        "also takes tables [links.NAME] of one link's own youngs_modulus [Pa] and elements",
    },
    "operating": {"omega": f"crank speed [rad/s]: a number or [low, high] in {OMEGA_RANGE}"},
    "clearance": {
        "joint": "the revolute joint with clearance: "
        + "; ".join(f"{k}: {', '.join(v)}" for k, v in REVOLUTE_JOINTS.items())
        + " (default A, the crank pin)",
        "radius": f"radial clearance e [m]: a number or [low, high] in {CLEARANCE_RANGE}",
        "contact": f"contact law, one of {', '.join(CONTACT_LAWS)}",
        "stiffness": f"contact stiffness (N/m; N/m^n for ln): a number or [low, high] in {CONTACT_STIFFNESS_RANGE}",
        "damping_ratio": f"Kelvin-Voigt damping ratio [-], in {DAMPING_RATIO_RANGE}",
        "friction": f"Coulomb friction coefficient [-], in {FRICTION_RANGE}",
        "restitution": f"coefficient of restitution of ln [-], in {RESTITUTION_RANGE}",
        "exponent": f"force exponent of ln [-], in {EXPONENT_RANGE}",
        "pin_radius": f"crank pin radius [m] (friction moment), in {PIN_RADIUS_RANGE}",
        "joints": 'several clearance joints, a list of revolute joint names (e.g. ["A", "B"]; the first is the '
        "scenario's joint), instead of joint; the keys above are every joint's defaults, and a table "
        "[clearance.NAME] (keys: " + ", ".join(JOINT_OVERRIDE_KEYS) + ", numbers) overrides them for NAME",
    },
    "counterweight": {
        **COUNTERWEIGHT_KEYS,
    },
    "requirement": {
        "min_force_ratio": "required min contact force / mean nominal bearing force [-], in (0, 1]",
        "objective": f"objective, one of {', '.join(OBJECTIVES)}",
        "reference_length": "l_ref of mass-and-inertia [m], > 0 (default l3 / 2)",
    },
    "objective": {
        "kind": '"pareto" (the default and only kind): a Pareto front of balancing against contact instead of '
        "one design (clearance_env.balance_front; docs: balancing)",
        "objectives": f"the front's objectives, all of {', '.join(PARETO_OBJECTIVES)} (in any order)",
        "population": "NSGA-II population, an integer in [4, 1000] (default 24)",
        "generations": "NSGA-II generations, an integer in [1, 1000] (default 12)",
        "rigid_revolutions": "revolutions of each rigid verification run of a front design (the first "
        "discarded), an integer in [2, 50] (default 3)",
    },
    "search": {
        "method": f"design method, one of {', '.join(METHODS)}",
        "budget": "simulator calls of the search, an integer in [1, 100000]",
        "seed": "random seed, an integer in [0, 2**32)",
        "chart": f"chart margin of the chart stage (multi-fidelity, envelope-chart methods), one of "
        f"{', '.join(CHART_MARGINS)} (default: the method's)",
        "revolutions": "revolutions of each simulated point of the search, a number in [2, 200] (default 4)",
        "transient_revolutions": "of them discarded as start-up, a number in [0, revolutions - 1] (default 1; "
        "the contact margin is judged on the rest)",
        "dip_lines": "lines a repaired dip constrains (multi-fidelity), one of failing, every-stiffness "
        "(default failing)",
        "restore": "true or false: after a repair that leaves no chart design feasible, a restoration search "
        "from the last design (multi-fidelity; default false)",
    },
    "verification": {
        "grid": "values of the dense pass [clearances, stiffnesses], extremes included, integers in [1, 16]",
        "revolutions": "revolutions of a point's first run, an integer in [5, 200] (steady-state criterion)",
        "max_revolutions": "revolutions cap of a point that has not settled, an integer in [revolutions, 200]",
        "tolerance": "steady when the per-revolution min force varies by <= tolerance x the mean nominal "
        "bearing force over the last 3 revolutions, in (0, 1]",
        "resolution": "factor on the Campbell diagram's speed step, in [0.1, 4] (smaller: denser)",
        "neighbourhood": "verify a one-point envelope over omega +-10 %, clearance x0.8-1.2, stiffness "
        "x0.5-2 (true, the default) or at the point only (false)",
        "workers": "worker processes of the verification and of the multi-fidelity search's simulations, an "
        "integer in [1, 64]",
        "warm_start": "start each verification point from the steady state of its neighbour along omega (true; "
        "the flexible slider-crank, every other model starts cold) or from the centred, undeformed start (false, "
        "the default)",
        "model": 'link model of the verification: "flexible" (default for the slider-crank with its clearance '
        'at A; for the four-bar with one clearance joint other than O2 on request) or "rigid" (the four-bar\'s '
        "default, the only one otherwise)",
    },
}
"""Every section and key of the file, with what it takes (the ``--help`` of ``clearance-env design`` prints
it). ``[counterweight]`` is either one table (the coupler's counterweight, its ``mass``, ``a``, ``b`` the bounds
``[low, high]`` of the three design variables) or an array of tables ``[[counterweight]]`` (one per counterweight,
``body`` and each of ``mass``, ``a``, ``b`` a number or a pair)."""

_FIELD_TO_KEY = {
    **{
        f"{entry.params_class.__name__}.{k}": ("mechanism", k)
        for entry in mechanism_types().values()
        for k in entry.keys
    },
    "ClearanceJoint.name": ("clearance", "joint"),
    **{f"FlexibleLinks.{k}": ("links", k) for k in SCHEMA["links"]},
    "FlexibleLinks.link_youngs_modulus": ("links", "[links.NAME] youngs_modulus"),
    "FlexibleLinks.link_elements": ("links", "[links.NAME] elements"),
    "FlexibleLinks.damping_ratio": ("links", "structural_damping"),
    "OperatingEnvelope.omega": ("operating", "omega"),
    "OperatingEnvelope.clearance": ("clearance", "radius"),
    "OperatingEnvelope.stiffness": ("clearance", "stiffness"),
    "OperatingEnvelope.law": ("clearance", "contact"),
    "OperatingEnvelope.damping_ratio": ("clearance", "damping_ratio"),
    "OperatingEnvelope.friction": ("clearance", "friction"),
    "ContactModel.restitution": ("clearance", "restitution"),
    "ContactModel.exponent": ("clearance", "exponent"),
    "ClearanceJoint.pin_radius": ("clearance", "pin_radius"),
    "DesignBounds.mass": ("counterweight", "mass"),
    "DesignBounds.a": ("counterweight", "a"),
    "DesignBounds.b": ("counterweight", "b"),
    "RobustRequirement.min_force_ratio": ("requirement", "min_force_ratio"),
    "Counterweight.mass": ("counterweight", "mass"),
    "Counterweight.a": ("counterweight", "a"),
    "Counterweight.b": ("counterweight", "b"),
}


@dataclass(frozen=True)
class DesignStudy:
    """Everything a robust design run needs, as read from a configuration file."""

    scenario: _Scenario
    """The mechanism (its speed, clearance and contact are those of the envelope's centre)."""
    envelope: OperatingEnvelope
    bounds: DesignBounds
    requirement: RobustRequirement
    objective: str = "mass-and-inertia"
    reference_length: float | None = None
    """l_ref [m] of ``"mass-and-inertia"`` (None: l3 / 2)."""
    links: FlexibleLinks = field(default_factory=FlexibleLinks)
    method: str = "multi-fidelity"
    budget: int | None = None
    seed: int = 0
    chart: str | None = None
    """Chart margin of the chart stage (None: the method's default)."""
    search_revolutions: float | None = None
    """Revolutions of each simulated point of the search (``[search] revolutions``; None: the method's, 4)."""
    search_transient_revolutions: float | None = None
    """Of them discarded as start-up (``[search] transient_revolutions``; None: the method's, 1)."""
    search_dip_lines: str | None = None
    """Lines a repaired dip constrains (``[search] dip_lines``; None: the method's, ``"failing"``)."""
    search_restore: bool = False
    """Feasibility restoration after a repair that leaves no chart design feasible (``[search] restore``)."""
    verification_grid: tuple[int, int] = (2, 2)
    """Clearances x stiffnesses of the dense pass."""
    verification_revolutions: int = 8
    verification_max_revolutions: int = 24
    verification_tolerance: float = 0.01
    verification_resolution: float = 1.0
    verification_neighbourhood: bool = True
    verification_workers: int = 2
    verification_warm_start: bool = False
    """Warm starts along omega in the verification (``[verification] warm_start``)."""
    verification_model: str = "flexible"
    """The simulator of the verification (``[verification] model``)."""
    source: str = "<string>"
    mechanism_type: str = "slider-crank"
    """``[mechanism] type``."""
    pareto: dict[str, Any] | None = None
    """``[objective] kind = "pareto"``: the front's options (objectives, population, generations, revolutions);
    None: one design (``[search]``)."""
    counterweights: tuple[CounterweightEntry, ...] = ()
    """Every counterweight of the file, in file order (today's ``[counterweight]`` table: one entry on the
    coupler with three design variables)."""

    @property
    def joint(self) -> str:
        """The clearance joint's name."""
        return str(getattr(self.scenario.joint, "name", "A"))

    @property
    def design_space(self) -> CounterweightSpace:
        """The design vector of the file's counterweights (:class:`.mechanism_file.CounterweightSpace`)."""
        return CounterweightSpace(self.counterweights)

    @property
    def design_variables(self) -> tuple[DesignVariable, ...]:
        """The design vector's components: the free fields of the counterweights, in file order."""
        return self.design_space.variables

    @property
    def design_lower(self) -> np.ndarray:
        """Lower bounds of the design variables (in :attr:`design_variables` order)."""
        return self.design_space.lower

    @property
    def design_upper(self) -> np.ndarray:
        """Upper bounds of the design variables."""
        return self.design_space.upper

    def scenario_for(self, x: Any) -> _Scenario:
        """:attr:`scenario` with every counterweight of the file at the design ``x`` (one value per design
        variable, in :attr:`design_variables` order): the fixed ones at their values, the free ones at ``x``
        (:meth:`.mechanism_file.CounterweightSpace.scenario_for`)."""
        return self.design_space.scenario_for(self.scenario, x)

    def search_options(self) -> dict[str, Any]:
        """The envelope evaluation's ``revolutions`` / ``transient_revolutions`` of the simulator-driven search
        (:func:`clearance_env.robust.methods.robust_design` options), the keys the file gives."""
        out: dict[str, Any] = {}
        if self.search_revolutions is not None:
            out["revolutions"] = self.search_revolutions
        if self.search_transient_revolutions is not None:
            out["transient_revolutions"] = self.search_transient_revolutions
        return out

    def verify_options(self) -> dict[str, Any]:
        """Keyword arguments of :func:`clearance_env.robust.verify.verify_design` for this study."""
        from .verify import SteadyState

        return {
            "clearances": self.verification_grid[0],
            "stiffnesses": self.verification_grid[1],
            "criterion": SteadyState(
                revolutions=self.verification_revolutions,
                max_revolutions=self.verification_max_revolutions,
                tolerance=self.verification_tolerance,
            ),
            "resolution": self.verification_resolution,
            "neighbourhood": self.verification_neighbourhood,
            "workers": self.verification_workers,
            "warm_start": self.verification_warm_start,
            "fidelity": self.verification_model,
            "simulation_options": self.simulation_options(self.verification_model),
        }

    def problem(self) -> CounterweightProblem:
        """The design problem of the study (rigid fidelity, the study's objective and bounds).

        Its design vector is the design variables of the file: the coupler's counterweight with free mass, a and
        b alone is today's problem (``bounds``); any other set is the problem of :attr:`design_space` (the
        chart-based methods refuse it, the simulator-based ones take it). A file without design variables is
        refused with a ``ValueError``."""
        names = [v.name for v in self.design_variables]
        entries = {v.entry for v in self.design_variables}
        if not names:
            raise ValueError(
                f"{self.source}: [[counterweight]]: the file has no design variables (give at least one of "
                f"mass, a, b as a pair [low, high])"
            )
        if names == ["coupler.mass", "coupler.a", "coupler.b"] and len(entries) == 1:
            return CounterweightProblem(
                self.scenario,
                bounds=self.bounds,
                objective=self.objective,  # type: ignore[arg-type]
                reference_length=self.reference_length,
            )
        return CounterweightProblem(
            self.scenario,
            space=self.design_space,
            objective=self.objective,  # type: ignore[arg-type]
            reference_length=self.reference_length,
        )

    def with_clearance_joints(self, names: tuple[str, ...]) -> DesignStudy:
        """The study with clearance at the joints ``names`` (the first the scenario's joint): a joint already
        among the scenario's clearance joints keeps its settings, a new one takes the first's (the
        ``[clearance]`` defaults); the envelope keeps the fixed fields of the joints that remain. Several joints
        need the rigid verification (ValueError otherwise)."""
        sc = self.scenario
        have = {j.name: j for j in sc.clearance_joints}
        joints = [have.get(n, replace(sc.joint, name=n)) for n in names]
        scenario = replace(sc, joint=joints[0], extra_joints=tuple(joints[1:]))
        envelope = replace(self.envelope, fixed=tuple((n, f) for n, f in self.envelope.fixed if n in names))
        if len(names) > 1 and self.verification_model != "rigid":
            raise ValueError(
                f"{self.source}: clearance at {', '.join(names)} needs the rigid verification ([verification] "
                f"model = 'rigid'); this study verifies on the {self.verification_model} model"
            )
        return replace(self, scenario=scenario, envelope=envelope)

    def simulation_options(self, fidelity: str) -> dict[str, Any]:
        """Simulator arguments of ``fidelity`` (the flexible links' settings for ``"flexible"``)."""
        return {"links": self.links} if fidelity == "flexible" else {}


def _fail(source: str, where: str, message: str) -> ValueError:
    return ValueError(f"{source}: {where}: {message}")


def _number(source: str, where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _fail(source, where, f"{value!r} must be a finite number")
    return float(value)


def _boolean(source: str, where: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise _fail(source, where, f"{value!r} must be true or false")
    return value


def _pair_or_number(source: str, where: str, value: Any, pair_only: bool = False) -> tuple[float, float]:
    if isinstance(value, list):
        if len(value) != 2:
            raise _fail(source, where, f"{value!r} must be {_PAIR}")
        lo, hi = (_number(source, where, v) for v in value)
        if lo > hi or (pair_only and lo == hi):
            raise _fail(
                source, where, f"{value!r} must be {_PAIR} with low {'<' if pair_only else '<='} high"
            )
        return lo, hi
    if pair_only:
        raise _fail(source, where, f"{value!r} must be {_PAIR}")
    v = _number(source, where, value)
    return v, v


def _integer(source: str, where: str, value: Any, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise _fail(source, where, f"{value!r} must be an integer in [{low}, {high}]")
    return int(value)


def _remap(source: str, exc: ValueError, section: str) -> ValueError:
    """A dataclass's ValueError renamed to the file's key (``Owner.field`` -> ``[section] key``)."""
    text = " ".join(str(exc).split())
    for name in re.findall(r"\b([A-Z][A-Za-z]+\.[a-z_]+)\b", text):
        if name in _FIELD_TO_KEY:
            sec, key = _FIELD_TO_KEY[name]
            return _fail(source, f"[{sec}] {key}", text)
    return _fail(source, f"[{section}]", text)


def _allowed_keys(section: str, table: dict[str, Any]) -> tuple[str, ...]:
    if section == "mechanism":
        kind = table.get("type", "slider-crank")
        return ("type", *MECHANISM_KEYS.get(kind, MECHANISM_KEYS["slider-crank"]))
    if section == "counterweight":
        return ("mass", "a", "b")  # today's single table: the coupler's bounds
    return tuple(SCHEMA[section])


def _point(source: str, where: str, value: Any) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise _fail(source, where, f"{value!r} must be a pair [x, y] of numbers [m]")
    x, y = (_number(source, where, v) for v in value)
    return x, y


def _parse_mechanism(source: str, kind: str, table: dict[str, Any], base: Any) -> Any:
    """The mechanism of ``[mechanism]`` (``base``: the preset's slider-crank, the defaults of that type)."""
    entry = mechanism_types().get(kind)
    if entry is None:
        raise _fail(source, "[mechanism] type", f"{kind!r} must be one of {', '.join(MECHANISM_TYPES)}")
    kw: dict[str, Any] = entry.defaults(base)
    missing = [k for k in entry.required if k not in table]
    if missing:
        raise _fail(
            source,
            f"[mechanism] {missing[0]}",
            f"required for type = {kind!r} (required: {', '.join(entry.required)})",
        )
    for key, value in table.items():
        where = f"[mechanism] {key}"
        if key == "type":
            continue
        takes = entry.keys[key].value
        if isinstance(takes, tuple):
            if value not in takes:
                raise _fail(source, where, f"{value!r} must be {' or '.join(repr(t) for t in takes)}")
            kw[key] = value
        elif takes == "point":
            kw[key] = _point(source, where, value)
        else:
            kw[key] = _number(source, where, value)
    why = assembly_failure(kind, {**_field_defaults(entry.params_class), **kw})
    if why is not None:
        raise _fail(source, "[mechanism]", why)
    try:
        return entry.build(entry.params_class(**kw))
    except ValueError as exc:
        raise _remap(source, exc, "mechanism") from None


def _field_defaults(cls: type) -> dict[str, Any]:
    """The dataclass defaults of ``cls`` (the values a file's missing keys take)."""
    return {f.name: f.default for f in fields(cls) if f.default is not MISSING}


def _interval(source: str, where: str, value: Any, default: float | None) -> tuple[float, float]:
    """A number (fixed: (v, v)) or a pair [low, high] with low < high (a design variable)."""
    if value is None:
        if default is None:
            raise _fail(source, where, "required (a number, or [low, high] for a design variable)")
        return default, default
    if isinstance(value, list):
        return _pair_or_number(source, where, value, pair_only=True)
    v = _number(source, where, value)
    return v, v


def _parse_counterweights(source: str, kind: str, value: Any) -> list[CounterweightEntry]:
    """The counterweights of the file: today's ``[counterweight]`` table (the coupler's bounds, defaults
    :class:`clearance_env.design.DesignBounds`), ``[[counterweight]]`` tables, or the default coupler box."""
    default = DesignBounds()
    if value is None or isinstance(value, dict):
        table = value or {}
        box = {
            k: _pair_or_number(source, f"[counterweight] {k}", table[k], pair_only=True)
            if k in table
            else getattr(default, k)
            for k in ("mass", "a", "b")
        }
        try:
            DesignBounds(**box)
        except ValueError as exc:
            raise _remap(source, exc, "counterweight") from None
        return [CounterweightEntry("coupler", box["mass"], box["a"], box["b"], "[counterweight]")]
    entries = []
    for i, table in enumerate(value, start=1):
        label = f"[[counterweight]] #{i}"
        if not isinstance(table, dict):
            raise _fail(source, label, "must be a table")
        unknown = sorted(set(table) - set(COUNTERWEIGHT_KEYS))
        if unknown:
            raise _fail(
                source, f"{label} {unknown[0]}", f"unknown key; allowed: {', '.join(COUNTERWEIGHT_KEYS)}"
            )
        body = table.get("body")
        if body not in BODIES[kind]:
            raise _fail(
                source,
                f"{label} body",
                f"{body!r} must be a moving body of the {kind}, one of {', '.join(BODIES[kind])}",
            )
        mass = _interval(source, f"{label} mass", table.get("mass"), None)
        if mass[0] < 0.0:
            raise _fail(source, f"{label} mass", f"{table['mass']!r} must be >= 0 [kg]")
        a = _interval(source, f"{label} a", table.get("a"), 0.0)
        b = _interval(source, f"{label} b", table.get("b"), 0.0)
        entries.append(CounterweightEntry(str(body), mass, a, b, label))
    return entries


def _with_counterweights(source: str, scenario: _Scenario, entries: list[CounterweightEntry]) -> _Scenario:
    """``scenario`` with the fixed counterweights attached (the first counterweight on the coupler is the
    scenario's design counterweight, the others its extra counterweights; entries with a design variable are left
    off).

    Each entry's extreme (heaviest, farthest) counterweight is checked against the scenario's bounds first."""
    fixed: list[Counterweight] = []
    first_coupler = next((i for i, e in enumerate(entries) if e.body == "coupler"), None)
    design: Counterweight | None = None
    for i, e in enumerate(entries):
        cw = counterweight(e.body, *e.extreme())
        try:
            place_counterweights(
                scenario, [cw] if e.body != "coupler" else [], cw if e.body == "coupler" else None
            )
        except ValueError as exc:
            text = " ".join(str(exc).split())
            if e.label == "[counterweight]":
                raise _remap(source, exc, "counterweight") from None
            found = re.search(r"\.(mass|a|b) = ", text)
            field_ = found.group(1) if found else ""
            raise _fail(source, f"{e.label} {field_}".rstrip(), text) from None
        if e.fixed and i == first_coupler:
            design = counterweight(e.body, *e.values())
        elif e.fixed:
            fixed.append(counterweight(e.body, *e.values()))
    try:
        return place_counterweights(scenario, fixed, design)
    except ValueError as exc:
        raise _remap(source, exc, "counterweight") from None


def parse_study(text: str, source: str = "<string>") -> DesignStudy:
    """Parse a study from TOML ``text`` (module docstring); ``source`` names it in errors."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{source}: not valid TOML: {exc}") from None
    allowed_top = {"preset", *SCHEMA}
    for key, value in data.items():
        if key not in allowed_top:
            raise _fail(source, key, f"unknown key; allowed: preset, {', '.join(f'[{s}]' for s in SCHEMA)}")
        if key == "counterweight" and isinstance(value, list):
            continue  # [[counterweight]] tables: checked entry by entry
        if key in SCHEMA:
            if not isinstance(value, dict):
                raise _fail(source, key, f"must be a table [{key}]")
            allowed = _allowed_keys(key, value)
            if key in (
                "clearance",
                "links",
            ):  # per-joint tables [clearance.NAME], per-link [links.NAME]: checked
                allowed = (*allowed, *(k for k, v in value.items() if isinstance(v, dict)))  # when read
            unknown = sorted(set(value) - set(allowed))
            if unknown:
                kind = f" for type = {value.get('type', 'slider-crank')!r}" if key == "mechanism" else ""
                raise _fail(
                    source, f"[{key}] {unknown[0]}", f"unknown key{kind}; allowed: {', '.join(allowed)}"
                )
    name = data.get("preset", "paper")
    if not isinstance(name, str):
        raise _fail(source, "preset", f"{name!r} must be a preset name, one of ('paper',)")
    try:
        base = preset(name)
    except ValueError as exc:
        raise _fail(source, "preset", str(exc)) from None
    sec = {s: data.get(s, {}) for s in SCHEMA}

    # mechanism
    kind = str(sec["mechanism"].get("type", "slider-crank"))
    mechanism = _parse_mechanism(source, kind, sec["mechanism"], base.mechanism)

    # flexible links
    links_kw: dict[str, Any] = {}
    link_e: dict[str, float] = {}
    link_n: dict[str, int] = {}
    for key, value in sec["links"].items():
        where = f"[links] {key}"
        if isinstance(value, dict):  # [links.NAME]: one link's own modulus and mesh
            for sub, v in value.items():
                at = f"[links.{key}] {sub}"
                if sub == "youngs_modulus":
                    link_e[key] = _number(source, at, v)
                elif sub == "elements":
                    link_n[key] = _integer(source, at, v, 1, 64)
                else:
                    raise _fail(source, at, "unknown key; allowed: youngs_modulus, elements")
            continue
        if key == "flexible":
            if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
                raise _fail(source, where, f"{value!r} must be a list of link names, e.g. ['coupler']")
            links_kw[key] = tuple(value)
        elif key in ("elements_crank", "elements_coupler"):
            links_kw[key] = _integer(source, where, value, 1, 64)
        elif key == "rotary_inertia":
            links_kw[key] = _boolean(source, where, value)
        else:
            links_kw["damping_ratio" if key == "structural_damping" else key] = _number(source, where, value)
    if link_e:
        links_kw["link_youngs_modulus"] = link_e
    if link_n:
        links_kw["link_elements"] = link_n
    try:
        links = FlexibleLinks(**links_kw)
    except ValueError as exc:
        raise _remap(source, exc, "links") from None

    # envelope and contact
    contact = base.joint.contact
    cl = sec["clearance"]
    law = cl.get("contact", contact.law)
    if not isinstance(law, str) or law not in CONTACT_LAWS:
        raise _fail(source, "[clearance] contact", f"{law!r} must be one of {', '.join(CONTACT_LAWS)}")
    env_kw: dict[str, Any] = {
        "omega": _pair_or_number(source, "[operating] omega", sec["operating"].get("omega", base.omega)),
        "clearance": _pair_or_number(source, "[clearance] radius", cl.get("radius", base.clearance)),
        "law": law,
        "stiffness": None
        if "stiffness" not in cl and law != contact.law
        else _pair_or_number(source, "[clearance] stiffness", cl.get("stiffness", contact.stiffness)),
        "damping_ratio": _number(
            source, "[clearance] damping_ratio", cl.get("damping_ratio", contact.damping_ratio)
        ),
        "friction": _number(source, "[clearance] friction", cl.get("friction", contact.friction)),
    }
    try:
        envelope = OperatingEnvelope(**env_kw)
    except ValueError as exc:
        raise _remap(source, exc, "clearance") from None
    joint_names = _clearance_joint_names(source, kind, cl)
    joint = joint_names[0]
    try:
        centre = envelope.centre
        design_body = mechanism_types()[kind].design_body
        scenario = replace(base, mechanism=mechanism, counterweight=Counterweight(body=design_body))
        if joint != "A":
            scenario = replace(scenario, joint=replace(scenario.joint, name=joint))
        scenario = envelope.scenario_at(scenario, centre)
        extra = {
            k: _number(source, f"[clearance] {k}", cl[k]) for k in ("restitution", "exponent") if k in cl
        }
        if extra:
            scenario = scenario.with_contact(**extra)
        if "pin_radius" in cl:
            scenario = scenario.with_pin_radius(_number(source, "[clearance] pin_radius", cl["pin_radius"]))
    except ValueError as exc:
        raise _remap(source, exc, "clearance") from None
    scenario, envelope = _with_joint_overrides(source, kind, scenario, envelope, joint_names, cl)

    # counterweights and the design box
    entries = _parse_counterweights(source, kind, data.get("counterweight"))
    scenario = _with_counterweights(source, scenario, entries)
    design = [e for e in entries if e.free]
    coupler = design[0] if len(design) == 1 and design[0].body == "coupler" else None
    if coupler is not None and coupler.free == ("mass", "a", "b"):
        box = {k: getattr(coupler, k) for k in ("mass", "a", "b")}
    else:
        box = {k: getattr(DesignBounds(), k) for k in ("mass", "a", "b")}
    try:
        bounds = DesignBounds(**box)
    except ValueError as exc:
        raise _remap(source, exc, "counterweight") from None

    # requirement
    rq = sec["requirement"]
    try:
        requirement = RobustRequirement(
            _number(source, "[requirement] min_force_ratio", rq.get("min_force_ratio", 0.1))
        )
    except ValueError as exc:
        raise _remap(source, exc, "requirement") from None
    objective = rq.get("objective", "mass-and-inertia")
    if objective not in OBJECTIVES:
        raise _fail(
            source, "[requirement] objective", f"{objective!r} must be one of {', '.join(OBJECTIVES)}"
        )
    l_ref = None
    if "reference_length" in rq:
        l_ref = _number(source, "[requirement] reference_length", rq["reference_length"])
        if l_ref <= 0.0:
            raise _fail(source, "[requirement] reference_length", f"{l_ref!r} must be > 0 [m]")

    pareto = _parse_pareto(source, sec["objective"])

    # search and verification
    se = sec["search"]
    method = se.get("method", "multi-fidelity")
    if method not in METHODS:
        raise _fail(source, "[search] method", f"{method!r} must be one of {', '.join(METHODS)}")
    budget = _integer(source, "[search] budget", se["budget"], 1, 100_000) if "budget" in se else None
    seed = _integer(source, "[search] seed", se.get("seed", 0), 0, 2**32 - 1)
    chart = se.get("chart")
    if chart is not None and chart not in CHART_MARGINS:
        raise _fail(source, "[search] chart", f"{chart!r} must be one of {', '.join(CHART_MARGINS)}")
    search_revs = search_transient = None
    if "revolutions" in se:
        search_revs = _number(source, "[search] revolutions", se["revolutions"])
        if not 2.0 <= search_revs <= 200.0:
            raise _fail(source, "[search] revolutions", f"{search_revs!r} must lie in [2, 200]")
    if "transient_revolutions" in se:
        search_transient = _number(source, "[search] transient_revolutions", se["transient_revolutions"])
        total = 4.0 if search_revs is None else search_revs
        if not 0.0 <= search_transient <= total - 1.0:
            raise _fail(
                source,
                "[search] transient_revolutions",
                f"{search_transient!r} must lie in [0, revolutions - 1] = [0, {total - 1.0:g}]",
            )
    dip_lines = se.get("dip_lines")
    if dip_lines is not None and dip_lines not in DIP_LINES:
        raise _fail(source, "[search] dip_lines", f"{dip_lines!r} must be one of {', '.join(DIP_LINES)}")
    restore = _boolean(source, "[search] restore", se.get("restore", False))
    ve = sec["verification"]
    grid_value = ve.get("grid", [2, 2])
    if not isinstance(grid_value, list) or len(grid_value) != 2:
        raise _fail(source, "[verification] grid", f"{grid_value!r} must be [clearances, stiffnesses]")
    grid = tuple(_integer(source, "[verification] grid", g, 1, 16) for g in grid_value)
    revs = _integer(source, "[verification] revolutions", ve.get("revolutions", 8), 5, 200)
    max_revs = _integer(
        source, "[verification] max_revolutions", ve.get("max_revolutions", max(24, revs)), revs, 200
    )
    tol = _number(source, "[verification] tolerance", ve.get("tolerance", 0.01))
    if not 0.0 < tol <= 1.0:
        raise _fail(source, "[verification] tolerance", f"{tol!r} must lie in (0, 1]")
    resolution = _number(source, "[verification] resolution", ve.get("resolution", 1.0))
    if not 0.1 <= resolution <= 4.0:
        raise _fail(source, "[verification] resolution", f"{resolution!r} must lie in [0.1, 4]")
    nbh = _boolean(source, "[verification] neighbourhood", ve.get("neighbourhood", True))
    workers = _integer(source, "[verification] workers", ve.get("workers", 2), 1, 64)
    warm = _boolean(source, "[verification] warm_start", ve.get("warm_start", False))
    # the flexible links: the slider-crank with its clearance at A alone (clearance_env.flexible), the four-bar with
    # one clearance joint other than the driven pin O2 (clearance_env.flexible_linkage)
    flexible_ok = (kind == "slider-crank" and joint_names == ["A"]) or (
        kind == "four-bar" and len(joint_names) == 1 and joint_names[0] != "O2"
    )
    # the four-bar's default stays rigid (its flexible verification asks some 600 points at the Campbell step)
    models = ("flexible", "rigid") if kind == "slider-crank" and flexible_ok else ("rigid", "flexible")
    models = models if flexible_ok else ("rigid",)
    model = ve.get("model", models[0])
    if model not in models:
        raise _fail(
            source,
            "[verification] model",
            f"{model!r} must be one of {', '.join(models)} for the {kind} with its clearance at "
            f"{', '.join(joint_names)}"
            + (
                ""
                if flexible_ok
                else " (the flexible links model the slider-crank with its clearance at A alone and the four-bar "
                "with one clearance joint other than O2)"
            ),
        )
    # a slider-crank's [links] serve its flexible verification; another linkage's serve `simulate --model flexible`
    # (the flexible linkage model), its verification being rigid
    if model != "flexible" and "links" in data and kind == "slider-crank":
        raise _fail(
            source,
            "[links]",
            "the flexible links enter the flexible verification only, and this file's verification is rigid: "
            + (
                "remove [links] or set [verification] model = 'flexible'"
                if flexible_ok
                else "remove [links] (this mechanism verifies on the rigid model)"
            ),
        )
    return DesignStudy(
        scenario=scenario,
        envelope=envelope,
        bounds=bounds,
        requirement=requirement,
        objective=str(objective),
        reference_length=l_ref,
        links=links,
        method=str(method),
        budget=budget,
        seed=seed,
        chart=None if chart is None else str(chart),
        search_revolutions=search_revs,
        search_transient_revolutions=search_transient,
        search_dip_lines=dip_lines,
        search_restore=restore,
        verification_grid=grid,  # type: ignore[arg-type]
        verification_revolutions=revs,
        verification_max_revolutions=max_revs,
        verification_tolerance=tol,
        verification_resolution=resolution,
        verification_neighbourhood=nbh,
        verification_workers=workers,
        verification_warm_start=warm,
        verification_model=str(model),
        source=source,
        mechanism_type=kind,
        counterweights=tuple(entries),
        pareto=pareto,
    )


def _clearance_joint_names(source: str, kind: str, cl: dict[str, Any]) -> list[str]:
    """The clearance joints of ``[clearance]``: ``joint = "A"`` (default A) or ``joints = ["A", "B"]``."""
    allowed = REVOLUTE_JOINTS[kind]
    if "joint" in cl and "joints" in cl:
        raise _fail(
            source,
            "[clearance] joints",
            f"give joint = {cl['joint']!r} or joints = {cl['joints']!r}, not both (joints lists every clearance "
            "joint)",
        )
    if "joints" in cl:
        names = cl["joints"]
        if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
            raise _fail(
                source,
                "[clearance] joints",
                f"{names!r} must be a non-empty list of revolute joint names of the {kind}, from "
                f"{', '.join(allowed)}",
            )
        where = "[clearance] joints"
    else:
        names = [cl.get("joint", "A")]
        where = "[clearance] joint"
    for n in names:
        if not isinstance(n, str) or n not in allowed:
            raise _fail(
                source, where, f"{n!r} must be a revolute joint of the {kind}, one of {', '.join(allowed)}"
            )
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise _fail(source, where, f"{names!r} names {dup[0]!r} twice; each joint has at most one clearance")
    tables = [k for k, v in cl.items() if isinstance(v, dict)]
    for t in tables:
        if t not in names:
            raise _fail(
                source,
                f"[clearance.{t}]",
                f"{t!r} is not a clearance joint of this file (clearance joints: {', '.join(names)}; a per-joint "
                "table overrides the [clearance] defaults of a joint listed in joints)",
            )
    return list(names)


def _with_joint_overrides(
    source: str,
    kind: str,
    scenario: _Scenario,
    envelope: OperatingEnvelope,
    names: list[str],
    cl: dict[str, Any],
) -> tuple[_Scenario, OperatingEnvelope]:
    """Every clearance joint of ``names`` with the ``[clearance]`` defaults (``scenario.joint``, at the
    envelope's centre) and its ``[clearance.NAME]`` overrides; the envelope marks the overridden fields fixed
    for that joint (:attr:`OperatingEnvelope.fixed`: the envelope's ranges apply to the joints that follow the
    defaults)."""
    if len(names) == 1 and not isinstance(cl.get(names[0]), dict):
        return scenario, envelope
    defaults = scenario.joint
    joints = []
    fixed = []
    for name in names:
        table = cl.get(name, {})
        label = f"[clearance.{name}]"
        unknown = sorted(set(table) - set(JOINT_OVERRIDE_KEYS))
        if unknown:
            raise _fail(
                source, f"{label} {unknown[0]}", f"unknown key; allowed: {', '.join(JOINT_OVERRIDE_KEYS)}"
            )
        contact_kw: dict[str, Any] = {}
        joint_kw: dict[str, Any] = {"name": name}
        for key, value in table.items():
            where = f"{label} {key}"
            if key == "contact":
                if not isinstance(value, str) or value not in CONTACT_LAWS:
                    raise _fail(source, where, f"{value!r} must be one of {', '.join(CONTACT_LAWS)}")
                contact_kw["law"] = value
                if "stiffness" not in table:
                    contact_kw["stiffness"] = None  # the law's default stiffness
                continue
            if isinstance(value, list):
                raise _fail(
                    source,
                    where,
                    f"{value!r}: a per-joint value is a number, fixed over the envelope (a range [low, high] "
                    "belongs to [clearance], where it applies to every joint that does not override the key)",
                )
            v = _number(source, where, value)
            if key == "radius":
                joint_kw["clearance"] = v
            elif key == "pin_radius":
                joint_kw["pin_radius"] = v
            else:
                contact_kw[key] = v
        try:
            j = replace(defaults, **joint_kw, contact=replace(defaults.contact, **contact_kw))
        except ValueError as exc:
            text = " ".join(str(exc).split())
            found = re.search(r"\b(?:ContactModel|ClearanceJoint)\.([a-z_]+) = ", text)
            key = (
                {"clearance": "radius", "law": "contact"}.get(found.group(1), found.group(1)) if found else ""
            )
            raise _fail(source, f"{label} {key}".rstrip(), text) from None
        joints.append(j)
        keep = {_OVERRIDE_TO_ENVELOPE[k] for k in table if k in _OVERRIDE_TO_ENVELOPE}
        if "law" in keep:
            keep.add("stiffness")  # another law: its own stiffness, not the envelope's
        if keep:
            fixed.append((name, tuple(sorted(keep))))
    try:
        scenario = replace(scenario, joint=joints[0], extra_joints=tuple(joints[1:]))
        envelope = replace(envelope, fixed=tuple(fixed))
    except ValueError as exc:
        raise _remap(source, exc, "clearance") from None
    return scenario, envelope


def _parse_pareto(source: str, table: dict[str, Any]) -> dict[str, Any] | None:
    """``[objective]``: None when absent, else the front's options (kind "pareto")."""
    if not table:
        return None
    kind = table.get("kind", "pareto")
    if kind != "pareto":
        raise _fail(source, "[objective] kind", f"{kind!r} must be 'pareto'")
    objectives = table.get("objectives", list(PARETO_OBJECTIVES))
    if (
        not isinstance(objectives, list)
        or sorted(map(str, objectives)) != sorted(PARETO_OBJECTIVES)
        or len(objectives) != len(PARETO_OBJECTIVES)
    ):
        raise _fail(
            source, "[objective] objectives", f"{objectives!r} must list {', '.join(PARETO_OBJECTIVES)}"
        )
    return {
        "objectives": tuple(str(o) for o in objectives),
        "population": _integer(source, "[objective] population", table.get("population", 24), 4, 1000),
        "generations": _integer(source, "[objective] generations", table.get("generations", 12), 1, 1000),
        "revolutions": _integer(
            source, "[objective] rigid_revolutions", table.get("rigid_revolutions", 3), 2, 50
        ),
    }


def load_study(path: str | Path) -> DesignStudy:
    """Read a study from the TOML file ``path`` (ValueError naming the file and key on a bad value)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValueError(f"{p}: the configuration file does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{p}: cannot read the configuration file ({exc})") from None
    return parse_study(text, str(p))
