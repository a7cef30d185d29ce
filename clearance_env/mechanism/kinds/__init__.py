r"""The registry of named mechanism types: ``[mechanism] type`` of a mechanism file, ``mechanism=`` of the envs.

A named type is one frozen :class:`MechanismType` entry: its parameter class, the keys of ``[mechanism]`` with
their help text (and the value each takes), the keys a file must give, the moving bodies (where counterweights may
sit), the revolute joints (where the clearance may sit), the assembly check over a crank revolution, the default
instance and the map from parameters to the mechanism a :class:`clearance_env.params.Scenario` holds (the
parameters themselves for ``SliderCrank`` and ``FourBar``, a :class:`clearance_env.mechanism.description.Linkage`
otherwise).

Each type is defined by one module of this package that calls :func:`register` at import; :func:`mechanism_types`
imports every module of the package first, so a new type is one new module here (plus its tests): the file parser
(:mod:`clearance_env.robust.config`), the CLI help (its ``SCHEMA``) and the environments read this registry.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["MechanismKey", "MechanismType", "get", "mechanism_types", "register", "type_name"]


@dataclass(frozen=True)
class MechanismKey:
    """One key of ``[mechanism]``: its help text and the value it takes."""

    help: str
    """What it takes (printed by ``clearance-env design --help``, listed in docs/design-cli.md)."""
    value: str | tuple[str, ...] = "number"
    """``"number"``, ``"point"`` (a body-frame pair [x, y] in m) or a tuple of allowed strings."""


def _no_defaults(base: Any) -> dict[str, Any]:
    return {}


def _same(params: Any) -> Any:
    return params


@dataclass(frozen=True)
class MechanismType:
    """A named mechanism type (module docstring)."""

    name: str
    """The ``[mechanism] type`` value, e.g. ``"four-bar"``."""
    params_class: type
    """Frozen, validated parameter class; its fields are the keys (``params_class(**values)``)."""
    keys: Mapping[str, MechanismKey]
    """The keys of ``[mechanism]`` besides ``type``."""
    bodies: tuple[str, ...]
    """Moving bodies (the bodies a counterweight may sit on)."""
    revolute_joints: tuple[str, ...]
    """Revolute joints (the joints ``[clearance] joint`` may name)."""
    assembly: Callable[[dict[str, Any], np.ndarray], tuple[np.ndarray, str] | None]
    """``(values, theta) -> (ok, why)``: where the mechanism with the lengths in ``values`` assembles at the crank
    angles ``theta`` [rad], and why not; None when the lengths are not valid to judge (the class refuses them)."""
    default: Callable[[], Any]
    """The default parameters (the envs' ``mechanism="name"``)."""
    required: tuple[str, ...] = ()
    """Keys a file must give (nothing to fall back to)."""
    defaults: Callable[[Any], dict[str, Any]] = _no_defaults
    """``base mechanism -> values`` the file's keys override (the slider-crank: the preset's)."""
    build: Callable[[Any], Any] = _same
    """``params -> mechanism`` of the scenario."""
    design_body: str = "coupler"
    """The body of the scenario's design counterweight (``Scenario.counterweight``, zero by default)."""
    order: int = 100
    """Position in listings (help, messages)."""
    extra: Mapping[str, Any] = field(default_factory=dict)

    def mechanism(self, params: Any = None) -> Any:
        """The scenario's mechanism of ``params`` (None: the default)."""
        return self.build(self.default() if params is None else params)


_REGISTRY: dict[str, MechanismType] = {}
_LOADED = False


def register(entry: MechanismType) -> MechanismType:
    """Add ``entry`` (ValueError for a name already taken by another entry)."""
    if not isinstance(entry, MechanismType):
        raise ValueError(f"entry = {entry!r} must be a MechanismType")
    old = _REGISTRY.get(entry.name)
    if old is not None and old is not entry:
        raise ValueError(f"mechanism type {entry.name!r} is already registered")
    _REGISTRY[entry.name] = entry
    return entry


def _load() -> None:
    global _LOADED
    if _LOADED:
        return
    for info in pkgutil.iter_modules(__path__):
        if not info.name.startswith("_"):
            importlib.import_module(f"{__name__}.{info.name}")
    _LOADED = True


def mechanism_types() -> dict[str, MechanismType]:
    """Every registered type by name, in listing order."""
    _load()
    return {e.name: e for e in sorted(_REGISTRY.values(), key=lambda e: (e.order, e.name))}


def get(name: str) -> MechanismType | None:
    """The entry named ``name``, or None."""
    return mechanism_types().get(name)


def type_name(mechanism: Any) -> str:
    """The type name of a mechanism object (its parameters or the scenario's mechanism), ``"linkage"`` for a
    general description of no registered type."""
    for entry in mechanism_types().values():
        if isinstance(mechanism, entry.params_class):
            return entry.name
    return "linkage"
