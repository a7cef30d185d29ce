"""The result of a clearance-joint simulation, shaped like SciPy's ``OdeResult``.

Derived histories (the driving torque, the slider's guide force, the penetration) cost more to assemble than the
rest of a rigid run's result, and most callers (designs, environments, sweeps) read only the statistics. A
simulator may therefore pass them as a :class:`Deferred` computation: it runs once, on first access, with the same
numpy code and inputs as an eager evaluation, so the values are identical.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .statistics import ContactStatistics

__all__ = ["Deferred", "SimulationResult", "defer_fields", "worst_joint_result"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Deferred:
    """A result array computed on first access: ``function(*arguments)`` (picklable when its parts are)."""

    function: Callable[..., np.ndarray]
    arguments: tuple[Any, ...] = ()


class _DeferredField:
    """Dataclass field descriptor: holds an array or a :class:`Deferred`, evaluated once when first read."""

    def __set_name__(self, owner: type, name: str) -> None:
        self._name = name

    def __get__(self, obj: Any, objtype: type | None = None) -> Any:
        if obj is None:  # class access: the field has no default (dataclasses' descriptor protocol)
            raise AttributeError(self._name)
        value = obj.__dict__[self._name]
        if isinstance(value, Deferred):
            value = value.function(*value.arguments)
            obj.__dict__[self._name] = value
        return value

    def __set__(self, obj: Any, value: Any) -> None:
        obj.__dict__[self._name] = value


def defer_fields(cls: type, *names: str) -> type:
    """Let the fields ``names`` of the dataclass ``cls`` be given as a :class:`Deferred` (evaluated once, on first
    read); their defaults, ``repr`` and comparison stay the dataclass's. Returns ``cls``."""
    for name in names:
        if name not in cls.__dataclass_fields__:  # type: ignore[attr-defined]
            raise ValueError(f"name = {name!r} must be a field of {cls.__name__}")
        descriptor = _DeferredField()
        descriptor.__set_name__(cls, name)
        setattr(cls, name, descriptor)
    return cls


@dataclass(frozen=True)
class SimulationResult:
    """Result of a clearance-joint simulation, shaped like SciPy's ``OdeResult``.

    Arrays are sampled uniformly in time (``samples_per_revolution``); statistics and events are
    computed by the integrator itself (event-located), not from the samples. A run with several clearance joints
    holds the worst joint's histories (:attr:`joint`), every joint's in ``extras["joint_histories"]``, every
    joint's statistics in :attr:`joint_statistics`; a history such a run does not sample raises a ``ValueError``
    saying so when read.
    """

    model: str
    """``"rigid"`` or ``"flexible"``."""
    status: int
    """0: reached the end; -1: integration failed (see ``message``)."""
    message: str
    nfev: int
    """Right-hand-side (or residual) evaluations."""
    nsteps: int
    """Accepted steps."""
    nrejected: int
    t: FloatArray = _DeferredField()  # type: ignore[assignment]
    """Time [s]."""
    crank_angle: FloatArray = _DeferredField()  # type: ignore[assignment]
    """omega t [rad] (not wrapped)."""
    contact_force: FloatArray = _DeferredField()  # type: ignore[assignment]
    """Contact force at the clearance joint on its second body from its first [N], ``(n, 2)`` (at A: on the
    coupler from the crank pin)."""
    normal_force: FloatArray = _DeferredField()  # type: ignore[assignment]
    """F_n [N]."""
    penetration: FloatArray = _DeferredField()  # type: ignore[assignment]
    """delta = |x| - e [m] (negative: inside the clearance; may be given as a :class:`Deferred`)."""
    in_contact: NDArray[np.bool_] = _DeferredField()  # type: ignore[assignment]
    journal_offset: FloatArray = _DeferredField()  # type: ignore[assignment]
    """x: journal centre (on the joint's second body) minus pin centre (on its first) [m], ``(n, 2)``."""
    driving_torque: FloatArray = _DeferredField()  # type: ignore[assignment]
    """Motor torque on the crank [N m] (may be given as a :class:`Deferred`)."""
    slider_force: FloatArray | None = _DeferredField()  # type: ignore[assignment]
    """Normal force on the slider from its guide [N] (may be given as a :class:`Deferred`); a slider-crank's only:
    None for a mechanism without that slider (the other joints' forces come from the mechanism's nominal
    analysis)."""
    statistics: ContactStatistics
    steady_start: float
    """Start of the steady window [s]: samples with ``t >= steady_start`` are the ones statistics describe."""
    event_times: FloatArray = _DeferredField()  # type: ignore[assignment]
    """Every transition of the run [s] (its clearance joint's; a run with several clearance joints: the worst
    joint's, see :attr:`joint_statistics`)."""
    event_kinds: NDArray[np.int64] = _DeferredField()  # type: ignore[assignment]
    """+1 impact, -1 contact loss."""
    extras: dict[str, Any] = field(default_factory=dict, repr=False)
    """Model-specific outputs (e.g. elastic deflections)."""
    mechanism: str = "slider-crank"
    """Type of the mechanism: ``"slider-crank"``, ``"four-bar"`` or ``"linkage"`` (the ``[mechanism] type`` of a
    TOML file)."""
    joint: str = "A"
    """Name of the clearance joint (``O2``, ``A``, ``B``, ``O4`` or a linkage's joint name). The joint arrays
    (``contact_force``, ``journal_offset``...) are those of this joint, as seen by its second body. With several
    clearance joints: the worst joint (the one of ``statistics``)."""
    joint_statistics: dict[str, ContactStatistics] = field(default_factory=dict, repr=False)
    """Each clearance joint's statistics (its name -> statistics), in the scenario's order
    (:attr:`clearance_env.params.Scenario.clearance_joints`); one entry, ``{joint: statistics}``, with one
    clearance joint (filled in when not given). ``statistics`` is the worst joint's: the most losses per
    revolution, ties broken by the smaller contact margin (:attr:`clearance_env.rigid_multi.MultiJointResult.
    worst_joint`)."""

    def __post_init__(self) -> None:
        if not self.joint_statistics:
            object.__setattr__(self, "joint_statistics", {self.joint: self.statistics})

    def __repr__(self) -> str:
        parts = []
        for f in fields(self):
            if not f.repr or f.name in ("event_times", "event_kinds"):
                continue
            try:
                value = getattr(self, f.name)
            except ValueError:  # a history this run did not record (several clearance joints)
                parts.append(f"{f.name}=<not recorded>")
                continue
            parts.append(f"{f.name}={value!r}")
        return f"{type(self).__name__}({', '.join(parts)})"

    @property
    def success(self) -> bool:
        return self.status == 0

    @property
    def steady(self) -> NDArray[np.bool_]:
        """Mask of the samples inside the steady window (the one definition used by every output)."""
        return self.t >= self.steady_start - 1e-12 * max(1.0, abs(self.steady_start))

    @property
    def crank_angle_deg(self) -> FloatArray:
        """Crank angle wrapped to [0, 360) [deg]."""
        return np.degrees(np.mod(self.crank_angle, 2.0 * np.pi))


def worst_joint_result(
    model: str,
    scenario: Any,
    run: Any,
    transient_revolutions: float,
    *,
    mechanism: str,
    slider_force: Any,
    event_times: Any,
    event_kinds: Any,
    extras: dict[str, Any],
    driving_torque: Any = None,
) -> SimulationResult:
    """The :class:`SimulationResult` of a run with clearance at several joints: the worst joint's statistics and
    histories at top level, every joint's statistics in ``joint_statistics``.

    ``run`` is a multi-joint run (:class:`clearance_env.rigid_multi.MultiJointResult` or the flexible one): its
    ``worst_joint``, ``statistics``, ``joints``, ``t``, ``joint_forces`` (per joint ``(n, 4)``: ``F_x, F_y, F_n,
    F_t``), ``journal_offsets``, ``in_contact`` and ``driving_torque`` (unless ``driving_torque``, an array or a
    :class:`Deferred`, is given). ``extras`` gains ``clearance_joints`` and the worst joint's ``tangential_force``.
    """
    worst = run.worst_joint
    force, x = run.joint_forces[worst], run.journal_offsets[worst]
    clearance = float(scenario.only_joint(worst).clearance)
    period = 2.0 * np.pi / scenario.omega
    return SimulationResult(
        model=model,
        status=0 if run.status == 0 else -1,
        message=run.message,
        nfev=run.nfev,
        nsteps=run.n_accepted,
        nrejected=run.n_rejected,
        t=run.t,
        crank_angle=scenario.omega * run.t,
        contact_force=force[:, :2].copy(),
        normal_force=force[:, 2].copy(),
        penetration=np.hypot(x[:, 0], x[:, 1]) - clearance,
        in_contact=run.in_contact[worst],
        journal_offset=x,
        driving_torque=run.driving_torque if driving_torque is None else driving_torque,
        slider_force=slider_force,
        statistics=run.statistics,
        steady_start=float(transient_revolutions) * period,
        event_times=event_times,
        event_kinds=event_kinds,
        extras={
            "clearance_joints": scenario.clearance_joint_names,
            "tangential_force": force[:, 3].copy(),
            **extras,
        },
        mechanism=mechanism,
        joint=worst,
        joint_statistics=dict(run.joints),
    )
