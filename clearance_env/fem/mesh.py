"""Straight line meshes of one link, their DOF numbering, boundary conditions and constrained DOFs.

A link of length ``l`` is cut into elements at node stations ``0 = x_0 < x_1 < ... < x_n = l`` measured
along the link's axis from its end 1. Every node carries 4 DOFs, in the order of the element's nodal
coordinates (seed eq. 27): two translations, slope, curvature::

    node i -> DOFs first_dof + 4 i + (0, 1, 2, 3) = (ux, uy, slope, curvature)

The translations are (axial, transverse) in the link frame or (U_X, U_Y) in the fixed frame, whichever the
element matrices use (seed eq. 28; :func:`.element.transformation`); the numbering is the same. Element e
joins nodes e and e + 1 and its 8 DOFs are the two nodes' DOFs in order (``element_dofs``). ``first_dof``
offsets the numbering so that several links can share one global vector.

Boundary conditions fix components of a node's DOFs (essential conditions only; the zero moment at a pinned
or free end and the zero shear at a free end are natural and are left to the variational form):

* ``"clamped"``: translations and slope fixed (``ux, uy, slope``);
* ``"pinned"``: translations fixed (``ux, uy``);
* ``"free"``: nothing fixed;
* or any tuple of component names, e.g. ``("uy",)`` for a roller guided along the first translation.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .element import shape_functions

__all__ = [
    "BOUNDARY_CONDITIONS",
    "DOFS_PER_NODE",
    "NODE_COMPONENTS",
    "DofConstraints",
    "LineMesh",
    "Station",
]

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]

DOFS_PER_NODE = 4
NODE_COMPONENTS = ("ux", "uy", "slope", "curvature")
BOUNDARY_CONDITIONS: dict[str, tuple[str, ...]] = {
    "free": (),
    "pinned": ("ux", "uy"),
    "clamped": ("ux", "uy", "slope"),
}

BoundaryCondition = str | Iterable[str]


def _components(condition: BoundaryCondition) -> tuple[int, ...]:
    if isinstance(condition, str):
        if condition not in BOUNDARY_CONDITIONS:
            raise ValueError(
                f"boundary condition {condition!r} is unknown; allowed: {tuple(BOUNDARY_CONDITIONS)} "
                f"or a tuple of components from {NODE_COMPONENTS}"
            )
        names = BOUNDARY_CONDITIONS[condition]
    else:
        names = tuple(condition)
    bad = [n for n in names if n not in NODE_COMPONENTS]
    if bad:
        raise ValueError(f"node components {bad!r} are unknown; allowed: {NODE_COMPONENTS}")
    return tuple(NODE_COMPONENTS.index(n) for n in names)


class Station(NamedTuple):
    """Where a point of the link axis (or of a rigid arm beyond an end) sits in the mesh."""

    element: int
    """Index of the host element."""
    x_local: float
    """Station in the host element, in [0, L_e] [m]."""
    arm: float
    """Axial distance beyond the end of the link (0 inside; < 0 before end 1, > 0 after end 2) [m]."""


@dataclass(frozen=True)
class LineMesh:
    """A straight link of ``length`` [m] cut into ``n_elements`` beam elements.

    ``stations`` (optional) are the node positions along the link [m], strictly increasing from 0 to
    ``length``; the default is uniform.
    """

    length: float
    """Link length [m], > 0."""
    n_elements: int
    """Number of elements, >= 1."""
    first_dof: int = 0
    """Global index of the link's first DOF (node 0, ux), >= 0."""
    stations: tuple[float, ...] | None = None
    """Node positions along the link from end 1 [m]; None: uniform."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        try:
            length = float(self.length)
        except (TypeError, ValueError):
            raise ValueError(f"{own}.length = {self.length!r} is not a number") from None
        if not (math.isfinite(length) and length > 0.0):
            raise ValueError(
                f"{own}.length = {self.length!r} must be finite and > 0 (allowed range: (0, inf))"
            )
        object.__setattr__(self, "length", length)
        for name, low in (("n_elements", 1), ("first_dof", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or int(v) < low:
                raise ValueError(f"{own}.{name} = {v!r} must be an integer >= {low}")
            object.__setattr__(self, name, int(v))
        if self.stations is None:
            nodes = np.linspace(0.0, length, self.n_elements + 1)
        else:
            nodes = np.asarray(self.stations, dtype=float)
            if nodes.shape != (self.n_elements + 1,):
                raise ValueError(
                    f"{own}.stations has {nodes.size} entries; n_elements = {self.n_elements} needs "
                    f"{self.n_elements + 1}"
                )
            if not np.all(np.isfinite(nodes)) or np.any(np.diff(nodes) <= 0.0):
                raise ValueError(f"{own}.stations = {self.stations!r} must be finite and strictly increasing")
            if abs(nodes[0]) > 1e-12 * length or abs(nodes[-1] - length) > 1e-12 * length:
                raise ValueError(
                    f"{own}.stations must run from 0 to length = {length!r} m, "
                    f"got {nodes[0]!r} .. {nodes[-1]!r}"
                )
            nodes[0], nodes[-1] = 0.0, length
        nodes.setflags(write=False)
        object.__setattr__(self, "stations", tuple(float(x) for x in nodes))
        object.__setattr__(self, "_nodes", nodes)
        dofs = self.first_dof + DOFS_PER_NODE * np.arange(self.n_elements)[:, None] + np.arange(8)[None, :]
        dofs.setflags(write=False)
        object.__setattr__(self, "_element_dofs", dofs)

    # -- geometry -------------------------------------------------------------------------------------
    @property
    def nodes(self) -> FloatArray:
        """Node stations along the link [m], ``(n_nodes,)``."""
        return self._nodes  # type: ignore[attr-defined,no-any-return]

    @property
    def n_nodes(self) -> int:
        return self.n_elements + 1

    @property
    def element_lengths(self) -> FloatArray:
        """``(n_elements,)`` [m]."""
        return np.diff(self.nodes)

    @property
    def element_starts(self) -> FloatArray:
        """Station of each element's node 1 [m], ``(n_elements,)``."""
        return self.nodes[:-1].copy()

    # -- DOF numbering --------------------------------------------------------------------------------
    @property
    def n_dofs(self) -> int:
        """DOFs of this link: 4 per node."""
        return DOFS_PER_NODE * self.n_nodes

    @property
    def dof_end(self) -> int:
        """One past the link's last global DOF (``first_dof + n_dofs``)."""
        return self.first_dof + self.n_dofs

    @property
    def element_dofs(self) -> IntArray:
        """Element-to-global DOF map, ``(n_elements, 8)``."""
        return self._element_dofs  # type: ignore[attr-defined,no-any-return]

    def translation_pairs(self, local: bool = False) -> IntArray:
        """DOF pairs ``(ux, uy)`` of every node, ``(n_nodes, 2)``: global indices, or the link's own
        (``local=True``, counted from ``first_dof``) as in :func:`.assembly.link_matrices`."""
        start = 0 if local else self.first_dof
        return start + DOFS_PER_NODE * np.arange(self.n_nodes)[:, None] + np.arange(2)[None, :]

    def _node(self, node: int | str) -> int:
        if isinstance(node, str):
            if node not in ("start", "end"):
                raise ValueError(f"node = {node!r} must be an index or 'start' / 'end'")
            return 0 if node == "start" else self.n_nodes - 1
        i = int(node)
        if i != node or not -self.n_nodes <= i < self.n_nodes:
            raise ValueError(f"node = {node!r} must be an integer in [{-self.n_nodes}, {self.n_nodes - 1}]")
        return i % self.n_nodes

    def node_dofs(self, node: int | str) -> IntArray:
        """Global DOFs ``(ux, uy, slope, curvature)`` of ``node`` (an index, negative from the end, or
        ``"start"`` / ``"end"``)."""
        return self.first_dof + DOFS_PER_NODE * self._node(node) + np.arange(DOFS_PER_NODE)

    def dof(self, node: int | str, component: str) -> int:
        """Global index of one component (``"ux"``, ``"uy"``, ``"slope"``, ``"curvature"``) of a node."""
        if component not in NODE_COMPONENTS:
            raise ValueError(f"component = {component!r} is unknown; allowed: {NODE_COMPONENTS}")
        return int(self.node_dofs(node)[NODE_COMPONENTS.index(component)])

    def boundary_dofs(self, node: int | str, condition: BoundaryCondition) -> IntArray:
        """Global DOFs that ``condition`` (``"clamped"``, ``"pinned"``, ``"free"`` or components) fixes."""
        return self.node_dofs(node)[list(_components(condition))]

    def constraints(
        self,
        conditions: Mapping[int | str, BoundaryCondition] | None = None,
        n_dofs: int | None = None,
    ) -> DofConstraints:
        """DOF constraints of named boundary conditions, e.g. ``{"start": "clamped", "end": "free"}``.

        ``n_dofs`` is the size of the global vector (default: ``dof_end``, this link only).
        """
        total = self.dof_end if n_dofs is None else int(n_dofs)
        if total < self.dof_end:
            raise ValueError(f"n_dofs = {n_dofs!r} must be >= dof_end = {self.dof_end}")
        cons = DofConstraints(total)
        for node, condition in (conditions or {}).items():
            cons = cons.fix(self.boundary_dofs(node, condition))
        return cons

    # -- stations and fields --------------------------------------------------------------------------
    def locate(self, x: float) -> Station:
        """Host element, local station and arm of the link station ``x`` [m] (outside [0, l]: a rigid arm
        from the nearest end)."""
        x = float(x)
        if not math.isfinite(x):
            raise ValueError(f"x = {x!r} must be finite")
        if x <= 0.0:
            return Station(0, 0.0, x)
        if x >= self.length:
            e = self.n_elements - 1
            return Station(e, float(self.element_lengths[e]), x - self.length)
        e = int(np.clip(np.searchsorted(self.nodes, x, side="right") - 1, 0, self.n_elements - 1))
        return Station(e, x - float(self.nodes[e]), 0.0)

    def element_values(self, u: ArrayLike) -> FloatArray:
        """Gather element coordinates from a global vector ``(..., n)``: ``(..., n_elements, 8)``."""
        return np.asarray(u, dtype=float)[..., self.element_dofs]

    def interpolate(self, u: ArrayLike, x: ArrayLike, derivative: int = 0) -> FloatArray:
        """Displacement field ``(u_x, u_y)`` (or its x derivative) at link stations ``x`` in [0, l].

        ``u`` is a global vector ``(..., n)`` whose translations are in the link frame; returns
        ``(..., len(x), 2)``.
        """
        e, n = self.station_shape_functions(x, derivative)
        ue = np.asarray(u, dtype=float)[
            ..., self.element_dofs[e]
        ]  # (..., nx, 8): the host elements' coordinates
        return np.einsum("xrd,...xd->...xr", n, ue)

    def station_shape_functions(self, x: ArrayLike, derivative: int = 0) -> tuple[IntArray, FloatArray]:
        """Host elements ``(nx,)`` of the link stations ``x`` in [0, l] and their shape functions there (or their
        x derivatives) ``(nx, 2, 8)``: the field at ``x[j]`` is ``N[j] @ u[element_dofs[e[j]]]``
        (:meth:`interpolate`)."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        if np.any(x < 0.0) or np.any(x > self.length * (1 + 1e-12)):
            raise ValueError(f"stations must lie in [0, {self.length!r}] m")
        e = np.clip(np.searchsorted(self.nodes, x, side="right") - 1, 0, self.n_elements - 1)
        lengths = self.element_lengths[e]
        return e, shape_functions((x - self.nodes[e]) / lengths, lengths, derivative)


@dataclass(frozen=True)
class DofConstraints:
    """Which of ``n_dofs`` global DOFs are fixed (to zero); the rest are free."""

    n_dofs: int
    """Size of the global DOF vector, >= 1."""
    fixed: tuple[int, ...] = ()
    """Fixed DOFs (sorted, unique)."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        if isinstance(self.n_dofs, bool) or int(self.n_dofs) != self.n_dofs or int(self.n_dofs) < 1:
            raise ValueError(f"{own}.n_dofs = {self.n_dofs!r} must be an integer >= 1")
        object.__setattr__(self, "n_dofs", int(self.n_dofs))
        fixed = np.unique(np.asarray(self.fixed, dtype=np.int64).reshape(-1))
        if fixed.size and (fixed[0] < 0 or fixed[-1] >= self.n_dofs):
            raise ValueError(f"{own}.fixed = {self.fixed!r} has DOFs outside [0, {self.n_dofs - 1}]")
        object.__setattr__(self, "fixed", tuple(int(i) for i in fixed))

    def fix(self, dofs: ArrayLike) -> DofConstraints:
        """A copy with ``dofs`` fixed as well."""
        return DofConstraints(self.n_dofs, (*self.fixed, *np.asarray(dofs, dtype=np.int64).reshape(-1)))

    def release(self, dofs: ArrayLike) -> DofConstraints:
        """A copy with ``dofs`` free."""
        out = set(int(i) for i in np.asarray(dofs, dtype=np.int64).reshape(-1))
        return DofConstraints(self.n_dofs, tuple(i for i in self.fixed if i not in out))

    @property
    def fixed_dofs(self) -> IntArray:
        return np.array(self.fixed, dtype=np.int64)

    @property
    def free_dofs(self) -> IntArray:
        """Free DOFs in increasing order (the reduced system's ordering)."""
        mask = np.ones(self.n_dofs, dtype=bool)
        mask[list(self.fixed)] = False
        return np.flatnonzero(mask)

    @property
    def n_free(self) -> int:
        return self.n_dofs - len(self.fixed)
