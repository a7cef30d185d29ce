r"""A designer's description of a robust counterweight study, read from a TOML file (docs: design-cli).

The file describes an offset slider-crank, its operating envelope, the design box and the requirement;
every key
is optional and falls back to ``preset`` (the seed's Table 1 mechanism, docs: reference-scenario). Unknown
sections and keys are refused. All values in SI units::

    preset = "paper"
    [mechanism]      crank_length, coupler_length, offset [m]; crank_mass, coupler_mass, slider_mass [kg];
                     crank_inertia, coupler_inertia [kg m^2] (centroidal; default m l^2 / 12)
    [links]          youngs_modulus, crank_youngs_modulus [Pa]; density [kg/m^3]; depth [m] (in-plane section
                     depth); elements_crank, elements_coupler; structural_damping [-]; rotary_inertia (bool)
    [operating]      omega [rad/s]: a number or [low, high]
    [clearance]      radius [m] (radial clearance e): a number or [low, high] (wear); contact ("kv", "ln",
                     "kv-eq32"); stiffness: a number or [low, high]; damping_ratio; friction; restitution and
                     exponent ("ln"); pin_radius [m]
    [counterweight]  mass [kg], a [m], b [m]: [low, high] bounds of the design variables
    [requirement]    min_force_ratio (0, 1]; objective ("mass-and-inertia" | "seed"); reference_length [m]
    [search]         method; budget (simulator calls); seed; chart (the chart stage's margin)
    [verification]   grid = [clearances, stiffnesses] of the dense pass; revolutions, max_revolutions,
                     tolerance (steady-state criterion); resolution; neighbourhood (bool); workers

``[links]`` maps onto :class:`clearance_env.flexible.FlexibleLinks` (``structural_damping`` is its
``damping_ratio``); the flexible links' ``clearance`` switch is not exposed (the joint always has clearance).
Errors are ``ValueError`` naming the file, the key and the allowed range.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from ..design import OBJECTIVES, CounterweightProblem, DesignBounds
from ..flexible import FlexibleLinks
from ..params import CONTACT_LAWS, SliderCrank, preset
from ..params import Scenario as _Scenario
from .chart import CHART_MARGINS
from .envelope import OperatingEnvelope, RobustRequirement
from .methods import METHODS

__all__ = ["SCHEMA", "DesignStudy", "load_study", "parse_study"]

_NUMBER = "a number"
_RANGE = "a number or a pair [low, high]"
_PAIR = "a pair [low, high]"

SCHEMA: dict[str, dict[str, str]] = {
    "mechanism": {
        "crank_length": "crank length l2 [m], > 0",
        "coupler_length": "coupler length l3 [m], > 0",
        "offset": "slider offset s [m], |s| + l2 <= 0.985 l3",
        "crank_mass": "crank mass m2 [kg], > 0",
        "coupler_mass": "coupler mass m3 [kg], > 0",
        "slider_mass": "slider mass m4 [kg], > 0",
        "crank_inertia": "centroidal inertia of the crank [kg m^2], > 0 (default m2 l2^2 / 12)",
        "coupler_inertia": "centroidal inertia of the coupler [kg m^2], > 0 (default m3 l3^2 / 12)",
    },
    "links": {
        "youngs_modulus": "Young's modulus of the links [Pa], in [1e6, 1e16]",
        "crank_youngs_modulus": "Young's modulus of the crank [Pa], in [1e6, 1e16] (default: youngs_modulus)",
        "density": "density [kg/m^3], in [100, 1e5]",
        "depth": "in-plane section depth [m], in (0, 0.5]",
        "elements_crank": "crank elements, an integer in [1, 64]",
        "elements_coupler": "coupler elements, an integer in [1, 64]",
        "structural_damping": "structural damping ratio at the first coupler mode [-], in [0, 1]",
        "rotary_inertia": "rotary inertia of the sections, true or false",
    },
    "operating": {"omega": "crank speed [rad/s]: a number or [low, high] in (0, 1e4]"},
    "clearance": {
        "radius": "radial clearance e [m]: a number or [low, high] in [1e-7, 1e-2]",
        "contact": f"contact law, one of {', '.join(CONTACT_LAWS)}",
        "stiffness": "contact stiffness (N/m; N/m^n for ln): a number or [low, high] in [1e3, 1e15]",
        "damping_ratio": "Kelvin-Voigt damping ratio [-], in [0, 10]",
        "friction": "Coulomb friction coefficient [-], in [0, 2]",
        "restitution": "coefficient of restitution of ln [-], in (0, 1]",
        "exponent": "force exponent of ln [-], in [1, 3]",
        "pin_radius": "crank pin radius [m] (friction moment), in [0, 0.1]",
    },
    "counterweight": {
        "mass": "bounds [low, high] of the counterweight mass [kg], low >= 0",
        "a": "bounds [low, high] of a [m] (along the coupler from its centre of mass)",
        "b": "bounds [low, high] of b [m] (perpendicular to the coupler)",
    },
    "requirement": {
        "min_force_ratio": "required min contact force / mean nominal bearing force [-], in (0, 1]",
        "objective": f"objective, one of {', '.join(OBJECTIVES)}",
        "reference_length": "l_ref of mass-and-inertia [m], > 0 (default l3 / 2)",
    },
    "search": {
        "method": f"design method, one of {', '.join(METHODS)}",
        "budget": "simulator calls of the search, an integer in [1, 100000]",
        "seed": "random seed, an integer in [0, 2**32)",
        "chart": f"chart margin of the chart stage (multi-fidelity, envelope-chart methods), one of "
        f"{', '.join(CHART_MARGINS)} (default: the method's)",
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
        "workers": "worker processes of the verification, an integer in [1, 64]",
    },
}
"""Every section and key of the file, with what it takes (the ``--help`` of ``clearance-env design`` prints
it)."""

_FIELD_TO_KEY = {
    **{f"SliderCrank.{k}": ("mechanism", k) for k in SCHEMA["mechanism"]},
    **{f"FlexibleLinks.{k}": ("links", k) for k in SCHEMA["links"]},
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
    verification_grid: tuple[int, int] = (2, 2)
    """Clearances x stiffnesses of the dense pass."""
    verification_revolutions: int = 8
    verification_max_revolutions: int = 24
    verification_tolerance: float = 0.01
    verification_resolution: float = 1.0
    verification_neighbourhood: bool = True
    verification_workers: int = 2
    source: str = "<string>"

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
            "simulation_options": self.simulation_options("flexible"),
        }

    def problem(self) -> CounterweightProblem:
        """The design problem of the study (rigid fidelity, the study's objective and bounds)."""
        return CounterweightProblem(
            self.scenario,
            bounds=self.bounds,
            objective=self.objective,  # type: ignore[arg-type]
            reference_length=self.reference_length,
        )

    def simulation_options(self, fidelity: str) -> dict[str, Any]:
        """Simulator arguments of ``fidelity`` (the flexible links' settings for ``"flexible"``)."""
        return {"links": self.links} if fidelity == "flexible" else {}


def _fail(source: str, where: str, message: str) -> ValueError:
    return ValueError(f"{source}: {where}: {message}")


def _number(source: str, where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _fail(source, where, f"{value!r} must be a finite number")
    return float(value)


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
        if key in SCHEMA:
            if not isinstance(value, dict):
                raise _fail(source, key, f"must be a table [{key}]")
            unknown = sorted(set(value) - set(SCHEMA[key]))
            if unknown:
                raise _fail(
                    source, f"[{key}] {unknown[0]}", f"unknown key; allowed: {', '.join(SCHEMA[key])}"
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
    mech_kw = {f.name: getattr(base.mechanism, f.name) for f in fields(SliderCrank)}
    for key in ("crank_inertia", "coupler_inertia"):  # recomputed from new lengths/masses unless given
        mech_kw[key] = None
    for key, value in sec["mechanism"].items():
        mech_kw[key] = _number(source, f"[mechanism] {key}", value)
    try:
        mechanism = SliderCrank(**mech_kw)
    except ValueError as exc:
        raise _remap(source, exc, "mechanism") from None

    # flexible links
    links_kw: dict[str, Any] = {}
    for key, value in sec["links"].items():
        where = f"[links] {key}"
        if key in ("elements_crank", "elements_coupler"):
            links_kw[key] = _integer(source, where, value, 1, 64)
        elif key == "rotary_inertia":
            if not isinstance(value, bool):
                raise _fail(source, where, f"{value!r} must be true or false")
            links_kw[key] = value
        else:
            links_kw["damping_ratio" if key == "structural_damping" else key] = _number(source, where, value)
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
    try:
        centre = envelope.centre
        scenario = replace(base, mechanism=mechanism).with_design(0.0, 0.0, 0.0)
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

    # design box
    default_bounds = DesignBounds()
    bounds_kw: dict[str, Any] = {}
    for key in ("mass", "a", "b"):
        if key in sec["counterweight"]:
            bounds_kw[key] = _pair_or_number(
                source, f"[counterweight] {key}", sec["counterweight"][key], pair_only=True
            )
    try:
        bounds = DesignBounds(**{**{k: getattr(default_bounds, k) for k in ("mass", "a", "b")}, **bounds_kw})
        # the box's extreme design must be a valid counterweight of this mechanism
        arm = [max(abs(v) for v in getattr(bounds, k)) for k in ("a", "b")]
        scenario.with_design(bounds.mass[1], arm[0], arm[1])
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
    nbh = ve.get("neighbourhood", True)
    if not isinstance(nbh, bool):
        raise _fail(source, "[verification] neighbourhood", f"{nbh!r} must be true or false")
    workers = _integer(source, "[verification] workers", ve.get("workers", 2), 1, 64)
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
        verification_grid=grid,  # type: ignore[arg-type]
        verification_revolutions=revs,
        verification_max_revolutions=max_revs,
        verification_tolerance=tol,
        verification_resolution=resolution,
        verification_neighbourhood=nbh,
        verification_workers=workers,
        source=source,
    )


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
