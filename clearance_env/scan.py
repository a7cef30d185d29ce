r"""Scans: the contact prediction or simulation of many designs at many operating conditions, as sweep rows.

A scan is the product of a list of designs (counterweights ``(m, a, b)``) and a list of *conditions*, each a
dict of operating and joint values changed from the reference scenario (preset ``"paper"``,
``docs/reference-scenario.md``), over one *fidelity*:

* ``"chart"``: Haines' rigid chart at every flypast (:func:`clearance_env.haines.hparams.haines_parameters`):
  the prediction (contact lost if any flypast's margin is negative) and the margins, no simulation;
* any registered simulator (:mod:`clearance_env.simulation.registry`: ``"rigid"``, ``"flexible"``): the
  statistics of one run from the centred start (the first ``transient_revolutions`` discarded,
  :class:`clearance_env.simulation.statistics.ContactStatistics`).

Condition keys (:data:`CONDITION_KEYS`): ``omega`` [rad/s], ``clearance`` e [m], ``stiffness`` k [N/m] (K
[N/m^n] for ``"ln"``), ``damping_ratio`` [-], ``friction`` mu [-], ``friction_velocity`` v_eps [m/s],
``pin_radius`` r_p [m]; a key left out keeps the preset's value, and every row states the full condition.

Each (design, condition) pair is one task of :func:`clearance_env.sweep.run_sweep` (any executor, resumable
results file, rows identical whatever the executor). A task holds everything its row depends on (design,
condition, fidelity, run length, integrator options, model settings), so a results file cannot be resumed
by a different scan. Rows hold no clock field except ``wall_time_s``. A simulation that fails numerically is
a row with ``status`` -1 and its ``message`` (and no statistics); the scan goes on.

Row (besides ``index`` and ``task_hash``)::

    {"design": {"m", "a", "b"[, "name"]}, "condition": {omega, clearance, ...}, "fidelity",
     "status": 0 | -1, "message",
     "statistics": ContactStatistics.as_dict() | None, "nsteps"          (simulators)
     "joints": {name: ContactStatistics.as_dict()}   (a mechanism file with several clearance joints: each
               joint's; "statistics" is then the worst joint's)
     "chart": {"contact_lost_predicted", "critical", "margin", "physical_margin", "flypasts": [...]}  (chart)
     "wall_time_s"}

Designs file (:func:`read_designs_file`, the reader every command shares: :mod:`clearance_env.designs_file`):
CSV with a header naming the columns ``m``, ``a``, ``b`` and optionally ``name``; ``#`` starts a comment line.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import os
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .designs_file import read_designs_table
from .params import Scenario, preset
from .simulation.grid import check_run_arguments
from .simulation.registry import get_simulator, simulator_names

__all__ = [
    "CONDITION_KEYS",
    "SCAN_FIDELITIES",
    "DesignRow",
    "loss_table",
    "read_designs_file",
    "run_scan",
    "scan_conditions",
    "scan_scenario",
    "scan_task",
    "scan_tasks",
]

SCAN_FIDELITIES = ("chart", *simulator_names())
"""``"chart"`` (Haines' rigid chart, no simulation) and every registered simulator."""
CONDITION_KEYS = (
    "omega",
    "clearance",
    "stiffness",
    "damping_ratio",
    "friction",
    "friction_velocity",
    "pin_radius",
)
"""Operating and joint values a condition may change from the preset."""
_CONTACT_KEYS = ("stiffness", "damping_ratio", "friction", "friction_velocity")
_DESIGN_COLUMNS = ("m", "a", "b")


@dataclasses.dataclass(frozen=True)
class DesignRow:
    """One design of a designs file."""

    m: float
    """Counterweight mass [kg]."""
    a: float
    """Position along the coupler from its centre of mass [m]."""
    b: float
    """Position perpendicular to the coupler [m]."""
    name: str | None = None

    def as_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"m": self.m, "a": self.a, "b": self.b}
        if self.name is not None:
            d["name"] = self.name
        return d


def read_designs_file(path: str | os.PathLike[str]) -> list[DesignRow]:
    """The designs of a CSV file (:mod:`clearance_env.designs_file`: header ``m, a, b`` and optionally ``name``,
    ``#`` comment lines, blank lines, a byte-order mark), each checked to make a valid scenario.

    Raises
    ------
    ValueError
        One line naming the file and the line (:func:`clearance_env.designs_file.read_designs_table`).
    """
    return [DesignRow(r.m, r.a, r.b, r.name) for r in read_designs_table(path)]


def scan_conditions(**lists: Sequence[float] | None) -> list[dict[str, float]]:
    """The product of value lists, one condition dict per combination (keys of :data:`CONDITION_KEYS`).

    A key given as None (or left out) keeps the preset's value. The order is that of
    :data:`CONDITION_KEYS`, the last key varying fastest.

    Examples
    --------
    >>> scan_conditions(omega=[50.0, 100.0], stiffness=[1e8])
    [{'omega': 50.0, 'stiffness': 100000000.0}, {'omega': 100.0, 'stiffness': 100000000.0}]
    """
    unknown = sorted(set(lists) - set(CONDITION_KEYS))
    if unknown:
        raise ValueError(f"unknown condition key(s) {unknown}; allowed: {CONDITION_KEYS}")
    keys = [k for k in CONDITION_KEYS if lists.get(k) is not None]
    values = []
    for k in keys:
        vs = [float(v) for v in lists[k]]  # type: ignore[union-attr]
        if not vs:
            raise ValueError(f"condition {k!r}: an empty list of values")
        values.append(vs)
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*values)]


@functools.lru_cache(maxsize=8)
def _config_scenario(text: str, source: str) -> Scenario:
    from .robust.config import parse_study

    return parse_study(text, source).scenario


def scan_scenario(
    design: Mapping[str, Any] | Sequence[float],
    condition: Mapping[str, float],
    config: Mapping[str, str] | None = None,
) -> Scenario:
    """The preset scenario (or that of the mechanism file ``config = {"source", "text"}``, at its envelope's
    centre) with ``design`` (the coupler's counterweight ``{"m", "a", "b"}`` or ``(m, a, b)``) and
    ``condition``."""
    unknown = sorted(set(condition) - set(CONDITION_KEYS))
    if unknown:
        raise ValueError(f"unknown condition key(s) {unknown}; allowed: {CONDITION_KEYS}")
    m, a, b = (design["m"], design["a"], design["b"]) if isinstance(design, Mapping) else design
    base = preset("paper") if config is None else _config_scenario(config["text"], config["source"])
    sc = base.with_design(float(m), float(a), float(b))
    if "omega" in condition:
        sc = sc.with_omega(float(condition["omega"]))
    if "clearance" in condition:
        sc = sc.with_clearance(float(condition["clearance"]))
    contact = {k: float(condition[k]) for k in _CONTACT_KEYS if k in condition}
    if contact:
        sc = sc.with_contact(**contact)
    if "pin_radius" in condition:
        sc = sc.with_pin_radius(float(condition["pin_radius"]))
    return sc


def _full_condition(sc: Scenario) -> dict[str, float]:
    c = sc.joint.contact
    return {
        "omega": sc.omega,
        "clearance": sc.clearance,
        "stiffness": float(c.stiffness),  # type: ignore[arg-type]
        "damping_ratio": c.damping_ratio,
        "friction": c.friction,
        "friction_velocity": c.friction_velocity,
        "pin_radius": sc.joint.pin_radius,
    }


def _design_dict(design: DesignRow | Mapping[str, Any] | Sequence[float]) -> dict[str, Any]:
    if isinstance(design, DesignRow):
        return design.as_dict()
    if isinstance(design, Mapping):
        return {k: design[k] for k in ("m", "a", "b", "name") if k in design}
    values = [float(v) for v in design]
    if len(values) != 3:
        raise ValueError(f"design {design!r} must be (m, a, b)")
    return dict(zip(_DESIGN_COLUMNS, values, strict=True))


def _options_dict(fidelity: str, options: Any) -> dict[str, Any] | None:
    if options is None:
        return None
    cls = get_simulator(fidelity).options_class()
    if isinstance(options, Mapping):
        options = cls(**options)
    if not isinstance(options, cls):
        raise ValueError(f"options = {options!r} must be a {cls.__name__} (or a dict of its fields)")
    return dataclasses.asdict(options)


def _settings_dict(fidelity: str, settings: Any) -> dict[str, Any] | None:
    if settings is None:
        return None
    sim = get_simulator(fidelity)
    cls = sim.settings_class()
    if cls is None:
        raise ValueError(f"simulator {fidelity!r} takes no model settings (got {settings!r})")
    if isinstance(settings, Mapping):
        settings = cls(**settings)
    if not isinstance(settings, cls):
        raise ValueError(f"model settings {settings!r} must be a {cls.__name__} (or a dict of its fields)")
    return dataclasses.asdict(settings)


def scan_tasks(
    designs: Sequence[DesignRow | Mapping[str, Any] | Sequence[float]],
    conditions: Sequence[Mapping[str, float]],
    fidelity: str,
    *,
    revolutions: float = 4.0,
    transient_revolutions: float = 1.0,
    options: Any = None,
    settings: Any = None,
    config: Mapping[str, str] | None = None,
) -> list[dict[str, Any]]:
    """The tasks of a scan (designs x conditions, the conditions varying fastest), validated.

    ``config``: a mechanism file ``{"source": name, "text": TOML}`` whose scenario replaces the preset (the
    task holds the text, so a results file cannot be resumed with another file).

    Every (design, condition) is turned into a scenario here, so a bad value fails before any work, and
    each task records the full condition. ``options``: the simulator's integrator options (dataclass or dict
    of its fields); ``settings``: its model settings (``"flexible"``:
    :class:`clearance_env.flexible.FlexibleLinks`).
    """
    if fidelity not in SCAN_FIDELITIES:
        raise ValueError(f"fidelity = {fidelity!r} must be one of {SCAN_FIDELITIES}")
    if fidelity == "chart":
        if options is not None or settings is not None:
            raise ValueError("fidelity 'chart' simulates nothing: options and settings must be None")
        run: dict[str, Any] = {}
    else:
        check_run_arguments(revolutions, transient_revolutions, 8)
        run = {
            "revolutions": float(revolutions),
            "transient_revolutions": float(transient_revolutions),
            "options": _options_dict(fidelity, options),
            "settings": _settings_dict(fidelity, settings),
        }
    if len(designs) == 0 or len(conditions) == 0:
        raise ValueError(f"a scan needs designs and conditions (got {len(designs)} and {len(conditions)})")
    extra = (
        {} if config is None else {"config": {"source": str(config["source"]), "text": str(config["text"])}}
    )
    tasks = []
    for d in designs:
        dd = _design_dict(d)
        for c in conditions:
            sc = scan_scenario(dd, c, extra.get("config"))
            tasks.append(
                {"design": dd, "condition": _full_condition(sc), "fidelity": fidelity, **run, **extra}
            )
    return tasks


def _chart_row(sc: Scenario) -> dict[str, Any]:
    from .haines.hparams import haines_parameters

    ha = haines_parameters(sc)
    fp = ha.critical_flypast
    return {
        "contact_lost_predicted": bool(any(f.contact_lost_predicted for f in ha.flypasts)),
        "critical": ha.critical,
        "margin": fp.margin,
        "physical_margin": fp.physical_margin,
        "h1_threshold": fp.h1_threshold,
        "extrapolated": fp.extrapolated,
        "flypasts": [f.as_dict() for f in ha.flypasts],
    }


def scan_task(task: Mapping[str, Any]) -> dict[str, Any]:
    """One row of a scan (the sweep function; module docstring for the row)."""
    t0 = time.perf_counter()
    sc = scan_scenario(task["design"], task["condition"], task.get("config"))
    row: dict[str, Any] = {
        "design": task["design"],
        "condition": task["condition"],
        "fidelity": task["fidelity"],
    }
    if task["fidelity"] == "chart":
        try:
            row.update(status=0, message="ok", chart=_chart_row(sc))
        except ValueError as exc:  # no flypast: the criterion does not apply
            row.update(status=-1, message=str(exc), chart=None)
    else:
        sim = get_simulator(task["fidelity"])
        kwargs: dict[str, Any] = {}
        if task.get("options") is not None:
            kwargs["options"] = sim.options_class()(**task["options"])
        if task.get("settings") is not None:
            kwargs[sim.settings_argument] = sim.settings_class()(**task["settings"])  # type: ignore[index, misc]
        res = sim.simulate(
            sc,
            revolutions=task["revolutions"],
            transient_revolutions=task["transient_revolutions"],
            samples_per_revolution=8,
            **kwargs,
        )
        row.update(
            status=res.status,
            message=res.message,
            statistics=res.statistics.as_dict() if res.success else None,
            nsteps=res.nsteps,
        )
        if sc.extra_joints:  # several clearance joints: each joint's statistics, ``statistics`` the worst's
            row["joints"] = {k: v.as_dict() for k, v in res.joint_statistics.items()} if res.success else None
    row["wall_time_s"] = time.perf_counter() - t0
    return row


def run_scan(
    designs: Sequence[DesignRow | Mapping[str, Any] | Sequence[float]],
    conditions: Sequence[Mapping[str, float]],
    fidelity: str,
    *,
    revolutions: float = 4.0,
    transient_revolutions: float = 1.0,
    options: Any = None,
    settings: Any = None,
    executor: Any = "local",
    workers: int | None = None,
    address: str | None = None,
    chunk_size: int | None = None,
    out: str | os.PathLike[str] | None = None,
    progress: bool = True,
    retries: int = 2,
    config: Mapping[str, str] | None = None,
) -> list[dict[str, Any]]:
    """Scan ``designs`` x ``conditions`` at ``fidelity`` through :func:`clearance_env.sweep.run_sweep`.

    Parameters
    ----------
    designs : sequence
        :class:`DesignRow`, ``{"m", "a", "b"}`` dicts or ``(m, a, b)`` triples.
    conditions : sequence of dict
        Changes from the preset (:func:`scan_conditions`); ``[{}]`` is the preset itself.
    fidelity : str
        ``"chart"`` or a registered simulator.
    revolutions, transient_revolutions : float
        Run length of the simulators (the first ``transient_revolutions`` discarded).
    options, settings
        Integrator options and model settings of the simulator (:func:`scan_tasks`).
    executor, workers, address, chunk_size, out, progress, retries
        As for :func:`clearance_env.sweep.run_sweep`; ``out`` (JSONL) is checked before any work and makes
        the scan resumable.
    config : dict, optional
        A mechanism file ``{"source", "text"}`` (:mod:`clearance_env.robust.config`): its scenario at the
        envelope's centre replaces the preset (:func:`scan_tasks`).

    Returns
    -------
    list of dict
        One row per (design, condition), designs outermost.

    Examples
    --------
    >>> rows = run_scan([(0.0, 0.0, 0.0)], [{}], "chart", progress=False)
    >>> rows[0]["chart"]["contact_lost_predicted"]
    True
    """
    from ._io import check_output_path
    from .sweep import run_sweep

    tasks = scan_tasks(
        designs,
        conditions,
        fidelity,
        revolutions=revolutions,
        transient_revolutions=transient_revolutions,
        options=options,
        settings=settings,
        config=config,
    )
    if out is not None:
        check_output_path(out)
    return run_sweep(
        scan_task,
        tasks,
        executor=executor,
        workers=workers,
        address=address,
        chunk_size=chunk_size,
        out=out,
        progress=progress,
        desc=f"scan ({fidelity})",
        retries=retries,
    )


def loss_table(rows: Sequence[Mapping[str, Any]]) -> np.ndarray:
    """Contact lost (True), kept (False) per row, from statistics or the chart; NaN-free bool array.

    A failed row counts as lost (no guarantee of contact).
    """
    out = []
    for r in rows:
        if r["status"] != 0:
            out.append(True)
        elif r["fidelity"] == "chart":
            out.append(bool(r["chart"]["contact_lost_predicted"]))
        else:
            out.append(bool(r["statistics"]["loss_events_per_rev"] > 0.0))
    return np.array(out, dtype=bool)
