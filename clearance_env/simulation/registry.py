"""The clearance simulators by fidelity name: the one place where a simulator is wired into the package.

Every simulator is a function ``simulate(scenario, *, revolutions, transient_revolutions, samples_per_revolution,
options, effective_mass, **settings) -> SimulationResult`` in its own module; the design problem
(:mod:`clearance_env.design`), the command line (``clearance-env simulate --model NAME``), the scans and the
environments find it here by name. A simulator may take *model settings* (a frozen dataclass, e.g. the flexible
links' material and mesh) under one keyword argument; the fields of that dataclass that carry ``metadata["cli"]``
become command-line options of ``simulate`` and ``scan`` automatically.

A simulator may also offer a *batch* function: the statistics of many scenarios in one (compiled, threaded) call,
``batch(scenarios, *, revolutions, threads, **kwargs) -> list`` of results with ``success``, ``status``,
``message`` and ``statistics``, each identical to those of its simulate function with the same arguments; the
design problem's batched evaluation uses it (:meth:`Simulator.batch_arguments` says when it can).

A simulator may also name its run with clearance at several joints (:attr:`Simulator.several_joints`): the rigid
simulator's is the multi-joint kernel of :mod:`clearance_env.rigid_multi`, which builds on
:mod:`clearance_env.rigid` (its integrator tableau, its error scales), so :func:`clearance_env.rigid.simulate_rigid`
finds it here rather than importing it (no import circle). In the same way the flexible simulator names its model
of linkages other than the slider-crank (:attr:`Simulator.linkage`).

Adding a fidelity: write its module, add one :class:`Simulator` entry to :data:`SIMULATORS`. Entries name their
functions as ``"module:attribute"`` strings, imported on first use, so this module imports no simulator.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from .result import SimulationResult

__all__ = ["SIMULATORS", "Simulator", "get_simulator", "simulator_names"]


def _load(target: str) -> Any:
    module, _, attribute = target.partition(":")
    return getattr(importlib.import_module(module), attribute)


@dataclass(frozen=True)
class Simulator:
    """One simulator: where it lives and how it is configured."""

    name: str
    """Fidelity name (``"rigid"``, ``"flexible"``)."""
    function: str
    """``"module:function"`` of the simulate function."""
    summary: str
    """One line for help texts."""
    options: str
    """``"module:Class"`` of its integrator options (passed as ``options=``)."""
    settings: str | None = None
    """``"module:Class"`` of its model settings dataclass, or None."""
    settings_argument: str | None = None
    """Keyword argument under which the model settings are passed."""
    batch: str | None = None
    """``"module:function"`` of its batched statistics-only run (module docstring), or None."""
    batch_ignores: tuple[str, ...] = ()
    """Keyword arguments of the simulate function that change no statistic (e.g. the output sampling), which the
    batch function therefore does not take."""
    several_joints: str | None = None
    """``"module:function"`` of its run with clearance at several joints (``Scenario.extra_joints``), the
    signature of :func:`clearance_env.rigid_multi.simulate_rigid_multi` (its simulate function hands such a
    scenario to it), or None: the simulator models one clearance joint and refuses more."""
    linkage: str | None = None
    """``"module:function"`` of its model of the mechanisms other than the slider-crank (the flexible simulator's
    is :func:`clearance_env.flexible_linkage.simulate_flexible_linkage`, which builds on
    :mod:`clearance_env.flexible`), or None: its simulate function handles every mechanism itself."""

    def simulate(self, scenario: Any, **kwargs: Any) -> SimulationResult:
        """Run the simulator (keyword arguments as its simulate function takes them)."""
        return self.function_object()(scenario, **kwargs)

    def function_object(self) -> Callable[..., SimulationResult]:
        return _load(self.function)

    def several_joints_function_object(self) -> Callable[..., Any] | None:
        return None if self.several_joints is None else _load(self.several_joints)

    def linkage_function_object(self) -> Callable[..., Any] | None:
        return None if self.linkage is None else _load(self.linkage)

    def batch_function_object(self) -> Callable[..., list[Any]] | None:
        return None if self.batch is None else _load(self.batch)

    def batch_arguments(self, kwargs: Mapping[str, Any]) -> dict[str, Any] | None:
        """The keyword arguments of the batch function for simulate arguments ``kwargs``, or None.

        None when the simulator has no batch function or ``kwargs`` holds an argument the batch function does not
        take and that may change a statistic (the runs must then be one by one, for the same numbers).
        """
        batch = self.batch_function_object()
        if batch is None:
            return None
        params = inspect.signature(batch).parameters
        if any(k not in params and k not in self.batch_ignores for k in kwargs):
            return None
        return {k: v for k, v in kwargs.items() if k in params}

    def options_class(self) -> type:
        return _load(self.options)

    def settings_class(self) -> type | None:
        return None if self.settings is None else _load(self.settings)

    def check_arguments(self, kwargs: Mapping[str, Any], exclude: Iterable[str] = ()) -> None:
        """Raise ValueError unless ``kwargs`` are keyword arguments the simulator takes, of the right types.

        ``exclude`` names arguments the caller sets itself (not allowed in ``kwargs``).
        """
        params = inspect.signature(self.function_object()).parameters
        allowed = [
            n for n, p in params.items() if p.kind is inspect.Parameter.KEYWORD_ONLY and n not in exclude
        ]
        unknown = sorted(set(kwargs) - set(allowed))
        if unknown:
            raise ValueError(
                f"simulator {self.name!r} takes no argument(s) {unknown}; allowed: {sorted(allowed)}"
            )
        typed = {"options": self.options_class()}
        if self.settings_argument is not None:
            typed[self.settings_argument] = self.settings_class()  # type: ignore[assignment]
        for name, cls in typed.items():
            if name in kwargs and kwargs[name] is not None and not isinstance(kwargs[name], cls):
                raise ValueError(
                    f"simulator {self.name!r}: {name} = {kwargs[name]!r} must be a {cls.__name__}"
                )


SIMULATORS: dict[str, Simulator] = {
    sim.name: sim
    for sim in (
        Simulator(
            "rigid",
            "clearance_env.rigid:simulate_rigid",
            "rigid links: exact 2-DOF model of the journal, event-located explicit Runge-Kutta",
            "clearance_env.rigid:IntegratorOptions",
            batch="clearance_env.rigid:simulate_rigid_batch",
            batch_ignores=("samples_per_revolution", "progress"),
            several_joints="clearance_env.rigid_multi:simulate_rigid_multi",
        ),
        Simulator(
            "flexible",
            "clearance_env.flexible:simulate_flexible",
            "flexible links: quintic Hermite finite elements (kineto-elastodynamics), generalized-alpha",
            "clearance_env.flexible:FlexibleOptions",
            settings="clearance_env.flexible:FlexibleLinks",
            settings_argument="links",
            several_joints="clearance_env.flexible_multi:simulate_flexible_multi",
            linkage="clearance_env.flexible_linkage:simulate_flexible_linkage",
        ),
    )
}
"""Every simulator, by fidelity name."""


def simulator_names() -> tuple[str, ...]:
    """Names of the registered simulators."""
    return tuple(SIMULATORS)


def get_simulator(name: str) -> Simulator:
    """The simulator called ``name`` (ValueError listing the known ones otherwise)."""
    try:
        return SIMULATORS[name]
    except (KeyError, TypeError):
        raise ValueError(f"simulator {name!r} is not known; allowed: {simulator_names()}") from None
