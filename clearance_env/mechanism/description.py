r"""A one-degree-of-freedom planar linkage as data: bodies, revolute and slider joints, the ground, one driver.

Conventions (``docs/models/linkage.md``)
----------------------------------------
* The ground is the body named ``"ground"``; its frame is the fixed frame and its points are
  :attr:`Linkage.ground_points`. Moving bodies are numbered in the order of :attr:`Linkage.bodies`.
* A body frame has its origin at the body's first joint point and its x axis toward its second joint point
  (crank O2 -> A, coupler A -> B, rocker O4 -> B). Body points, the centre of mass and counterweight positions are
  given in this frame [m].
* :class:`Revolute` ``(name, first, second)``: the point called ``name`` on the first body coincides with the point
  called ``name`` on the second. Its reaction is reported as the force ON THE SECOND body FROM THE FIRST, in the
  fixed frame [N]. A clearance at a revolute joint has the offset ``x = P_second - P_first``.
* :class:`Slider` ``(name, body, guide, point, direction)``: the point ``point`` of ``body`` stays on the line through
  the guide's point of the same name along ``direction`` (guide frame), and the body's frame stays parallel to the
  guide's frame (no relative rotation). The guide is the joint's first body, ``body`` its second.
* :class:`Driver` ``(body, joint)``: the body is pinned to the ground by the revolute ``joint`` and turns at the
  constant speed of the operating conditions, ``theta = omega t`` from the fixed +x axis to the body's x axis,
  counter-clockwise.
* Degrees of freedom (Gruebler): ``3 n_bodies - 2 n_joints`` must be exactly 1 (the driver removes it). Every joint
  here removes two.
* :attr:`Linkage.assembly_guess` is a pose ``(x, y, angle)`` of each moving body's frame at ``theta = 0``; it selects
  the assembly branch (Newton converges to the nearest assembly) and need not be exact.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from .._validate import require_finite, require_nonnegative, require_positive

__all__ = ["GROUND", "Body", "Driver", "Linkage", "Revolute", "Slider"]

GROUND = "ground"
"""Name of the fixed body."""


def _set(obj: object, name: str, value: object) -> None:
    object.__setattr__(obj, name, value)


def _point(label: str, value: object) -> tuple[float, float]:
    try:
        x, y = value  # type: ignore[misc]
    except (TypeError, ValueError):
        raise ValueError(f"{label} = {value!r} must be a pair (x, y) of finite floats [m]") from None
    return (require_finite(f"{label}[0]", x), require_finite(f"{label}[1]", y))


def _name(label: str, value: object) -> str:
    if not isinstance(value, str) or not value:
        raise ValueError(f"{label} = {value!r} must be a non-empty string")
    return value


def _points(label: str, value: object) -> Mapping[str, tuple[float, float]]:
    if not isinstance(value, Mapping) or not value:
        raise ValueError(f"{label} = {value!r} must be a non-empty mapping name -> (x, y)")
    return MappingProxyType(
        {_name(f"{label} key", k): _point(f"{label}[{k!r}]", v) for k, v in value.items()}
    )


@dataclass(frozen=True)
class Body:
    """A rigid moving body: mass properties and named points in its frame."""

    name: str
    """Unique name (not ``"ground"``)."""
    mass: float
    """Mass [kg], > 0."""
    inertia: float
    """Moment of inertia about the centre of mass [kg m^2], >= 0 (0: a point mass, e.g. a slider block)."""
    points: Mapping[str, tuple[float, float]]
    """Named points in the body frame [m]: one per joint of the body, named like the joint."""
    com: tuple[float, float] = (0.0, 0.0)
    """Centre of mass in the body frame [m]."""

    def __post_init__(self) -> None:
        own = f"Body({self.name!r})" if isinstance(self.name, str) else "Body"
        _set(self, "name", _name(f"{own}.name", self.name))
        if self.name == GROUND:
            raise ValueError(f"{own}.name = {self.name!r} is reserved for the fixed body")
        _set(self, "mass", require_positive(f"{own}.mass", self.mass))
        _set(self, "inertia", require_nonnegative(f"{own}.inertia", self.inertia))
        _set(self, "points", _points(f"{own}.points", self.points))
        _set(self, "com", _point(f"{own}.com", self.com))


@dataclass(frozen=True)
class Revolute:
    """A pin joint: the point ``name`` of ``first`` coincides with the point ``name`` of ``second``."""

    name: str
    first: str
    """First body (``"ground"`` allowed); the reported force acts on ``second`` from ``first``."""
    second: str

    def __post_init__(self) -> None:
        own = f"Revolute({self.name!r})" if isinstance(self.name, str) else "Revolute"
        for f in ("name", "first", "second"):
            _set(self, f, _name(f"{own}.{f}", getattr(self, f)))
        if self.first == self.second:
            raise ValueError(f"{own}.second = {self.second!r} must differ from first = {self.first!r}")


@dataclass(frozen=True)
class Slider:
    """A prismatic joint: ``point`` of ``body`` on the line of ``guide`` through its point ``point``."""

    name: str
    body: str
    """The sliding body (the joint's second body)."""
    guide: str
    """The body carrying the line (the joint's first body; ``"ground"`` allowed)."""
    point: str | None = None
    """Name of the point on both bodies (default: the joint's name)."""
    direction: tuple[float, float] = (1.0, 0.0)
    """Direction of the line in the guide's frame (normalized here)."""

    def __post_init__(self) -> None:
        own = f"Slider({self.name!r})" if isinstance(self.name, str) else "Slider"
        for f in ("name", "body", "guide"):
            _set(self, f, _name(f"{own}.{f}", getattr(self, f)))
        _set(self, "point", self.name if self.point is None else _name(f"{own}.point", self.point))
        if self.body == self.guide:
            raise ValueError(f"{own}.guide = {self.guide!r} must differ from body = {self.body!r}")
        dx, dy = _point(f"{own}.direction", self.direction)
        norm = math.hypot(dx, dy)
        if not norm > 0.0:
            raise ValueError(f"{own}.direction = {self.direction!r} must be a non-zero vector")
        _set(self, "direction", (dx / norm, dy / norm))

    @property
    def first(self) -> str:
        """The guide (the reported force acts on ``body`` from ``guide``)."""
        return self.guide

    @property
    def second(self) -> str:
        """The sliding body."""
        return self.body


Joint = Revolute | Slider


@dataclass(frozen=True)
class Driver:
    """The crank: ``body`` pinned to the ground by the revolute ``joint``, turning at constant speed."""

    body: str
    joint: str

    def __post_init__(self) -> None:
        _set(self, "body", _name("Driver.body", self.body))
        _set(self, "joint", _name("Driver.joint", self.joint))


@dataclass(frozen=True)
class Linkage:
    """A one-degree-of-freedom planar linkage of revolute and slider joints driven by one crank."""

    bodies: tuple[Body, ...]
    joints: tuple[Revolute | Slider, ...]
    driver: Driver
    ground_points: Mapping[str, tuple[float, float]]
    """Named points of the ground in the fixed frame [m]."""
    assembly_guess: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)
    """Body name -> pose ``(x, y, angle)`` of its frame at ``theta = 0`` [m, m, rad]; selects the branch."""

    def __post_init__(self) -> None:
        bodies, joints = tuple(self.bodies), tuple(self.joints)
        if not bodies:
            raise ValueError("Linkage.bodies = () must hold at least one moving body")
        for b in bodies:
            if not isinstance(b, Body):
                raise ValueError(f"Linkage.bodies: {b!r} is not a Body")
        for j in joints:
            if not isinstance(j, Revolute | Slider):
                raise ValueError(f"Linkage.joints: {j!r} is not a Revolute or a Slider")
        _set(self, "bodies", bodies)
        _set(self, "joints", joints)
        names = [b.name for b in bodies]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"Linkage.bodies: body names must be unique, repeated: {dup}")
        jnames = [j.name for j in joints]
        dup = sorted({n for n in jnames if jnames.count(n) > 1})
        if dup:
            raise ValueError(f"Linkage.joints: joint names must be unique, repeated: {dup}")
        _set(self, "ground_points", _points("Linkage.ground_points", self.ground_points))
        dof = 3 * len(bodies) - 2 * len(joints)
        if dof != 1:
            raise ValueError(
                f"Linkage has {dof} degrees of freedom (Gruebler: 3 x {len(bodies)} bodies - 2 x {len(joints)} "
                "joints); a driven linkage must have exactly 1"
            )
        known = {*names, "ground"}
        points = {b.name: b.points for b in bodies} | {"ground": self.ground_points}
        for j in joints:
            kind = type(j).__name__
            for role in ("first", "second"):
                body = getattr(j, role)
                if body not in known:
                    field_name = (
                        role if isinstance(j, Revolute) else {"first": "guide", "second": "body"}[role]
                    )
                    raise ValueError(
                        f"{kind}({j.name!r}).{field_name} = {body!r} is not a body of the linkage; known: "
                        f"{sorted(known)}"
                    )
                pname = j.name if isinstance(j, Revolute) else j.point
                if pname not in points[body]:
                    where = "Linkage.ground_points" if body == "ground" else f"Body({body!r}).points"
                    raise ValueError(
                        f"{kind}({j.name!r}) needs the point {pname!r} on {body!r}, missing from {where} "
                        f"(has {sorted(points[body])})"
                    )
        drv = self.driver
        if not isinstance(drv, Driver):
            raise ValueError(f"Linkage.driver = {drv!r} must be a Driver")
        if drv.body not in names:
            raise ValueError(
                f"Driver.body = {drv.body!r} is not a moving body of the linkage; known: {names}"
            )
        by_name = {j.name: j for j in joints}
        dj = by_name.get(drv.joint)
        if not isinstance(dj, Revolute) or {dj.first, dj.second} != {"ground", drv.body}:
            raise ValueError(
                f"Driver.joint = {drv.joint!r} must be a Revolute between 'ground' and {drv.body!r}"
            )
        connected = {"ground"}
        changed = True
        while changed:
            changed = False
            for j in joints:
                a, b = j.first, j.second
                if (a in connected) != (b in connected):
                    connected |= {a, b}
                    changed = True
        loose = [n for n in names if n not in connected]
        if loose:
            raise ValueError(f"Linkage.joints do not connect the bodies {loose} to the ground")
        guess = self.assembly_guess
        if not isinstance(guess, Mapping):
            raise ValueError(f"Linkage.assembly_guess = {guess!r} must be a mapping body -> (x, y, angle)")
        clean = {}
        for n in names:
            if n not in guess:
                raise ValueError(f"Linkage.assembly_guess has no pose for body {n!r}")
            pose = guess[n]
            try:
                x, y, a = pose
            except (TypeError, ValueError):
                raise ValueError(
                    f"Linkage.assembly_guess[{n!r}] = {pose!r} must be (x, y, angle) [m, m, rad]"
                ) from None
            clean[n] = tuple(
                require_finite(f"Linkage.assembly_guess[{n!r}][{i}]", v) for i, v in enumerate((x, y, a))
            )
        extra = sorted(set(guess) - set(names))
        if extra:
            raise ValueError(f"Linkage.assembly_guess names unknown bodies {extra}; known: {names}")
        _set(self, "assembly_guess", MappingProxyType(clean))

    def body(self, name: str) -> Body:
        """The moving body called ``name``."""
        for b in self.bodies:
            if b.name == name:
                return b
        raise ValueError(f"body {name!r} is not a moving body of the linkage; known: {self.body_names}")

    @property
    def body_names(self) -> tuple[str, ...]:
        """Names of the moving bodies, in index order."""
        return tuple(b.name for b in self.bodies)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the joints, in index order."""
        return tuple(j.name for j in self.joints)

    def joint_index(self, name: str) -> int:
        """Index of the joint called ``name``."""
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise ValueError(
                f"joint = {name!r} is not a joint of the linkage; known: {self.joint_names}"
            ) from None
