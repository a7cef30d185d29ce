r"""Generic assembly of element matrices and vectors, constrained DOFs, statics and natural frequencies.

Assembly (seed eq. 30): element e with global DOFs ``d_e`` (``(n_elements, k)``, e.g.
:attr:`.mesh.LineMesh.element_dofs`) contributes ``A[d_e, d_e] += A_e`` and ``f[d_e] += f_e``. Nothing
here knows about beams: element matrices may differ from element to element (other sections, or rotated
by other ``T(gamma)`` of eq. 28), point masses are "elements" on their host's DOFs, and the DOF maps of
several links are concatenated.

:class:`Assembler` precomputes the scatter pattern once per DOF layout (a sparse 0/1 matrix from element entries to
global entries, restricted to the free DOFs if given), so that re-assembling the time-dependent matrices
of a mechanism at every time step is one sparse product.

:class:`RotatedForm` evaluates ``T(g)^T A T(g)`` (and the forms with ``dT/dg``, ``d^2T/dg^2``) of a fixed
matrix ``A`` of a whole link (all its nodes rotate with the same ``g``) as a 9-term combination of
precomputed matrices: ``T = T0 + cos(g) Tc + sin(g) Ts`` (eq. 28 corrected), so
``T^T A T = sum_ij w_i w_j Ti^T A Tj`` with ``w = (1, cos g, sin g)``; a k-th derivative of ``T`` has
``w = (0, cos(g + k pi/2), sin(g + k pi/2))``.

Constrained DOFs are fixed to zero and removed: ``A_r = A[free][:, free]``. Natural frequencies solve
``K phi = omega^2 M phi`` on the free DOFs (``scipy.linalg.eigh``, after a symmetric diagonal scaling by
``diag(M)^(-1/2)``, which does not change the eigenvalues and evens out the DOFs' units: m, rad, 1/m),
as the inverse problem ``M phi = mu (K + s M) phi`` so that the low modes keep full relative accuracy.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse
from numpy.typing import ArrayLike, NDArray

from .element import (
    GEOMETRIC_MOMENTS,
    BeamElement,
    ElementMatrices,
    element_matrices,
    geometric_stiffness_moments,
)
from .mesh import DofConstraints, LineMesh

__all__ = [
    "Assembler",
    "LinkMatrices",
    "Modes",
    "RotatedForm",
    "RotatedVector",
    "assemble_matrix",
    "assemble_vector",
    "expand",
    "link_geometric_moments",
    "link_matrices",
    "natural_frequencies",
    "reduce_matrix",
    "reduce_vector",
    "solve_static",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


class Assembler:
    """Scatter of per-element ``(k, k)`` matrices and ``(k,)`` vectors into a global (or free-DOF) system.

    ``element_dofs`` ``(n_elements, k)`` global DOFs per element; ``n_dofs`` the global size; ``free_dofs``
    (optional) keeps only these DOFs, in this order (entries on other DOFs are dropped).
    """

    def __init__(self, element_dofs: ArrayLike, n_dofs: int, free_dofs: ArrayLike | None = None) -> None:
        dofs = np.asarray(element_dofs)
        if dofs.ndim != 2 or dofs.size == 0 or not np.issubdtype(dofs.dtype, np.integer):
            raise ValueError(
                f"element_dofs must be a non-empty integer array (n_elements, k), got {dofs.shape}"
            )
        n_dofs = int(n_dofs)
        if dofs.min() < 0 or dofs.max() >= n_dofs:
            raise ValueError(f"element_dofs must lie in [0, n_dofs - 1] = [0, {n_dofs - 1}]")
        free = None
        if free_dofs is not None:
            free = np.asarray(free_dofs, dtype=np.int64).reshape(-1)
            if free.size and (free.min() < 0 or free.max() >= n_dofs or np.unique(free).size != free.size):
                raise ValueError("free_dofs must be unique DOFs in [0, n_dofs - 1]")
        self.element_dofs: IntArray = dofs.astype(np.int64)
        self.n_dofs = n_dofs
        n_el, k = dofs.shape
        self.n_elements, self.k = n_el, k
        self.n_out, self._matrix_scatter, self._vector_scatter = _scatter_pattern(
            self.element_dofs.tobytes(), n_el, k, n_dofs, None if free is None else free.tobytes()
        )

    def matrix(self, element_matrices: ArrayLike) -> FloatArray:
        """Assemble ``(..., n_elements, k, k)`` into dense ``(..., n_out, n_out)``."""
        a = np.asarray(element_matrices, dtype=float)
        if a.shape[-3:] != (self.n_elements, self.k, self.k):
            raise ValueError(
                f"element matrices must be (..., {self.n_elements}, {self.k}, {self.k}), got {a.shape}"
            )
        batch = a.shape[:-3]
        flat = a.reshape(-1, self.n_elements * self.k * self.k).T
        out = self._matrix_scatter @ flat
        return np.ascontiguousarray(out.T).reshape(*batch, self.n_out, self.n_out)

    def vector(self, element_vectors: ArrayLike) -> FloatArray:
        """Assemble ``(..., n_elements, k)`` into ``(..., n_out)``; a trailing axis (``(n_elements, k, m)``,
        e.g. the 8x2 rigid-load matrices) gives ``(n_out, m)``."""
        v = np.asarray(element_vectors, dtype=float)
        if v.shape[-2:] != (self.n_elements, self.k):
            if v.ndim >= 3 and v.shape[-3:-1] == (self.n_elements, self.k):
                # (..., n_elements, k, m): assemble each column
                return np.moveaxis(self.vector(np.moveaxis(v, -1, 0)), 0, -1)
            raise ValueError(
                f"element vectors must be (..., {self.n_elements}, {self.k}[, m]), got {v.shape}"
            )
        batch = v.shape[:-2]
        out = self._vector_scatter @ v.reshape(-1, self.n_elements * self.k).T
        return np.ascontiguousarray(out.T).reshape(*batch, self.n_out)


@functools.lru_cache(maxsize=64)
def _scatter_pattern(
    dofs_bytes: bytes, n_el: int, k: int, n_dofs: int, free_bytes: bytes | None
) -> tuple[int, scipy.sparse.csr_matrix, scipy.sparse.csr_matrix]:
    """The scatter matrices of an :class:`Assembler` (element entries -> global entries) of one DOF layout: they
    depend on the topology only (element DOFs, size, free DOFs), so meshes of the same topology share them (the
    matrices are never modified)."""
    dofs = np.frombuffer(dofs_bytes, dtype=np.int64).reshape(n_el, k)
    if free_bytes is None:
        index = np.arange(n_dofs)
        n_out = n_dofs
    else:
        free = np.frombuffer(free_bytes, dtype=np.int64)
        index = np.full(n_dofs, -1)
        index[free] = np.arange(free.size)
        n_out = free.size
    local = index[dofs]  # (n_el, k), -1 for dropped DOFs
    rows = np.broadcast_to(local[:, :, None], (n_el, k, k)).reshape(-1)
    cols = np.broadcast_to(local[:, None, :], (n_el, k, k)).reshape(-1)
    keep = (rows >= 0) & (cols >= 0)
    src = np.flatnonzero(keep)
    matrix_scatter = scipy.sparse.csr_matrix(
        (np.ones(src.size), (rows[keep] * n_out + cols[keep], src)), shape=(n_out * n_out, n_el * k * k)
    )
    vrows = local.reshape(-1)
    vkeep = vrows >= 0
    vsrc = np.flatnonzero(vkeep)
    vector_scatter = scipy.sparse.csr_matrix(
        (np.ones(vsrc.size), (vrows[vkeep], vsrc)), shape=(n_out, n_el * k)
    )
    return n_out, matrix_scatter, vector_scatter


def _rotation_basis(n: int, translation_pairs: ArrayLike) -> FloatArray:
    """(T0, Tc, Ts), ``(3, n, n)``, with ``T(g) = T0 + cos(g) Tc + sin(g) Ts`` (u_local = T U_global)."""
    pairs = np.asarray(translation_pairs, dtype=np.int64).reshape(-1, 2)
    if pairs.size and (pairs.min() < 0 or pairs.max() >= n or np.unique(pairs).size != pairs.size):
        raise ValueError(f"translation_pairs must be distinct DOFs in [0, {n - 1}]")
    basis = np.zeros((3, n, n))
    basis[0] = np.eye(n)
    a, b = pairs[:, 0], pairs[:, 1]
    basis[0, a, a] = basis[0, b, b] = 0.0
    basis[1, a, a] = basis[1, b, b] = 1.0
    basis[2, a, b] = 1.0
    basis[2, b, a] = -1.0
    return basis


def _rotation_weights(gamma: ArrayLike, order: int) -> FloatArray:
    g = np.asarray(gamma, dtype=float) + 0.5 * np.pi * order
    w = np.empty((*g.shape, 3))
    w[..., 0] = 1.0 if order == 0 else 0.0
    w[..., 1] = np.cos(g)
    w[..., 2] = np.sin(g)
    return w


def _weights_scalar(gamma: float, order: int) -> tuple[float, float, float]:
    g = gamma + 0.5 * math.pi * order
    return (1.0 if order == 0 else 0.0, math.cos(g), math.sin(g))


class RotatedForm:
    """``T^(l)(g)^T A T^(r)(g)`` of fixed matrices ``A`` for any angle ``g``, as one small product.

    ``matrices`` ``(n, n)`` or a stack ``(k, n, n)``; ``translation_pairs`` ``(p, 2)``: the DOF pairs
    (U_X, U_Y) that rotate (e.g. :meth:`.mesh.LineMesh.translation_pairs`), every other DOF is unchanged.
    ``T^(l)`` is the ``l``-th derivative of ``T`` in ``g``.
    """

    def __init__(self, matrices: ArrayLike, translation_pairs: ArrayLike) -> None:
        a = np.asarray(matrices, dtype=float)
        self.single = a.ndim == 2
        if self.single:
            a = a[None]
        if a.ndim != 3 or a.shape[1] != a.shape[2]:
            raise ValueError(f"matrices must be (n, n) or (k, n, n), got {np.shape(matrices)}")
        self.k, self.n = a.shape[0], a.shape[1]
        basis = _rotation_basis(self.n, translation_pairs)
        parts = np.einsum("iab,kac,jcd->kijbd", basis, a, basis)  # Ti^T A_k Tj
        self._parts = parts.reshape(self.k * 9, self.n * self.n)

    def __call__(
        self, gamma: ArrayLike, coefficients: ArrayLike | None = None, left: int = 0, right: int = 0
    ) -> FloatArray:
        """The form at ``gamma`` [rad] (scalar or ``(...)``). With ``coefficients`` ``(k,)`` or ``(..., k)``:
        ``sum_k c_k T^T A_k T``, ``(..., n, n)`` (several combinations at one angle in one product: pass
        ``(r, k)`` coefficients); without: ``(..., n, n)`` for one matrix, ``(..., k, n, n)`` for a stack."""
        if coefficients is not None and np.ndim(gamma) == 0:  # fast path: one angle
            g = float(gamma)
            w = np.outer(_weights_scalar(g, int(left)), _weights_scalar(g, int(right))).ravel()
            c = np.asarray(coefficients, dtype=float)
            if c.shape[-1:] != (self.k,):
                raise ValueError(f"coefficients must be (..., {self.k}), got {c.shape}")
            weights = (c[..., :, None] * w).reshape(*c.shape[:-1], 9 * self.k)
            return (weights @ self._parts).reshape(*c.shape[:-1], self.n, self.n)
        g = np.asarray(gamma, dtype=float)
        wl, wr = _rotation_weights(g, int(left)), _rotation_weights(g, int(right))
        w = (wl[..., :, None] * wr[..., None, :]).reshape(*g.shape, 9)
        if coefficients is None:
            c = np.eye(self.k)  # (k, k): one output per matrix
            weights = (c[:, :, None] * w[..., None, None, :]).reshape(*g.shape, self.k, 9 * self.k)
            out = (weights @ self._parts).reshape(*g.shape, self.k, self.n, self.n)
            return out[..., 0, :, :] if self.single else out
        c = np.asarray(coefficients, dtype=float)
        if c.shape[-1:] != (self.k,):
            raise ValueError(f"coefficients must be (..., {self.k}), got {c.shape}")
        shape = np.broadcast_shapes(c.shape[:-1], g.shape)
        weights = (c[..., :, None] * w[..., None, :]).reshape(*shape, -1)
        return (weights @ self._parts).reshape(*shape, self.n, self.n)


class RotatedVector:
    """``T^(l)(g)^T F`` of fixed vectors ``F`` ``(n,)`` or columns ``(n, m)`` for any angle ``g``."""

    def __init__(self, vectors: ArrayLike, translation_pairs: ArrayLike) -> None:
        f = np.asarray(vectors, dtype=float)
        if f.ndim not in (1, 2):
            raise ValueError(f"vectors must be (n,) or (n, m), got {f.shape}")
        self.shape = f.shape
        basis = _rotation_basis(f.shape[0], translation_pairs)
        self._parts = np.einsum("iab,a...->ib...", basis, f).reshape(3, -1)  # Ti^T F

    def __call__(self, gamma: ArrayLike, coefficients: ArrayLike | None = None, order: int = 0) -> FloatArray:
        """``T^(order)(gamma)^T F`` ``(..., n[, m])``; with ``coefficients`` ``(m,)`` or ``(..., m)``:
        ``T^T (F c)``, ``(..., n)``."""
        if np.ndim(gamma) == 0:
            out = (np.array(_weights_scalar(float(gamma), int(order))) @ self._parts).reshape(self.shape)
        else:
            g = np.asarray(gamma, dtype=float)
            out = (_rotation_weights(g, int(order)) @ self._parts).reshape(*g.shape, *self.shape)
        if coefficients is None:
            return out
        if len(self.shape) != 2:
            raise ValueError("coefficients need column vectors (n, m)")
        return np.einsum("...nm,...m->...n", out, np.asarray(coefficients, dtype=float))


def assemble_matrix(element_matrices: ArrayLike, element_dofs: ArrayLike, n_dofs: int) -> FloatArray:
    """Global ``(n_dofs, n_dofs)`` matrix from ``(n_elements, k, k)`` element matrices."""
    return Assembler(element_dofs, n_dofs).matrix(element_matrices)


def assemble_vector(element_vectors: ArrayLike, element_dofs: ArrayLike, n_dofs: int) -> FloatArray:
    """Global ``(n_dofs,)`` (or ``(n_dofs, m)``) vector from ``(n_elements, k)`` (or ``(..., k, m)``)."""
    return Assembler(element_dofs, n_dofs).vector(element_vectors)


def _free(constraints: DofConstraints | ArrayLike | None, n: int) -> IntArray:
    if constraints is None:
        return np.arange(n)
    if isinstance(constraints, DofConstraints):
        if constraints.n_dofs != n:
            raise ValueError(f"constraints are for {constraints.n_dofs} DOFs, the system has {n}")
        return constraints.free_dofs
    return np.asarray(constraints, dtype=np.int64).reshape(-1)


def reduce_matrix(matrix: ArrayLike, constraints: DofConstraints | ArrayLike) -> FloatArray:
    """``A[free][:, free]`` (``constraints`` a :class:`DofConstraints` or the free DOFs)."""
    a = np.asarray(matrix, dtype=float)
    free = _free(constraints, a.shape[-1])
    return a[..., free[:, None], free[None, :]]


def reduce_vector(vector: ArrayLike, constraints: DofConstraints | ArrayLike) -> FloatArray:
    """``f[free]``."""
    f = np.asarray(vector, dtype=float)
    return f[..., _free(constraints, f.shape[-1])]


def expand(reduced: ArrayLike, constraints: DofConstraints) -> FloatArray:
    """Full vectors ``(..., n_dofs)`` from free-DOF values ``(..., n_free)`` (zeros on fixed DOFs)."""
    r = np.asarray(reduced, dtype=float)
    out = np.zeros((*r.shape[:-1], constraints.n_dofs))
    out[..., constraints.free_dofs] = r
    return out


def solve_static(stiffness: ArrayLike, load: ArrayLike, constraints: DofConstraints) -> FloatArray:
    """Static displacement ``K u = f`` with the fixed DOFs at zero; full vector ``(n_dofs,)``."""
    k = reduce_matrix(stiffness, constraints)
    f = reduce_vector(load, constraints)
    return expand(scipy.linalg.solve(k, f, assume_a="sym"), constraints)


@dataclass(frozen=True, eq=False)
class Modes:
    """Undamped natural modes ``K phi = omega^2 M phi``, in increasing frequency."""

    frequencies: FloatArray
    """omega [rad/s], ``(n_modes,)`` (eigenvalues clipped at 0: rigid modes give 0)."""
    eigenvalues: FloatArray
    """omega^2 [rad^2/s^2] as computed (rigid modes may be slightly negative)."""
    shapes: FloatArray
    """Mass-normalized mode shapes on all DOFs (zeros on fixed ones), ``(n_dofs, n_modes)``."""


def _lowest_modes(k: FloatArray, m: FloatArray, count: int) -> tuple[FloatArray, FloatArray]:
    """Lowest ``count`` eigenpairs of ``k phi = lam m phi`` by the inverse problem
    ``m phi = mu (k + s m) phi``, ``lam = 1/mu - s``: the low modes are then the large ``mu``, computed to
    full relative accuracy (the direct problem loses ``eps lam_max / lam`` to the stiff high modes, ~1e-9
    for a 12-element beam). The shift ``s`` is 0 if ``k`` is positive definite, otherwise the first elastic
    eigenvalue of a direct pass."""
    n = k.shape[0]
    shift = 0.0
    try:
        scipy.linalg.cholesky(k)
    except np.linalg.LinAlgError:
        lam0 = scipy.linalg.eigh(k, m, eigvals_only=True)
        elastic = lam0[lam0 > 1e-8 * max(lam0[-1], 0.0)]
        shift = float(elastic[0]) if elastic.size else 1.0
    mu, vec = scipy.linalg.eigh(m, k + shift * m, subset_by_index=(n - count, n - 1))
    vec = vec[:, ::-1]
    vec /= np.sqrt(np.einsum("im,ij,jm->m", vec, m, vec))  # mass-normalized
    return 1.0 / mu[::-1] - shift, vec


def natural_frequencies(
    stiffness: ArrayLike,
    mass: ArrayLike,
    constraints: DofConstraints | None = None,
    n_modes: int | None = None,
) -> Modes:
    """Natural frequencies and modes of ``(K, M)`` with the constrained DOFs removed."""
    k_full = np.asarray(stiffness, dtype=float)
    n = k_full.shape[-1]
    cons = DofConstraints(n) if constraints is None else constraints
    k = reduce_matrix(k_full, cons)
    m = reduce_matrix(mass, cons)
    diag = np.diag(m)
    if np.any(diag <= 0.0):
        raise ValueError("the mass matrix has a non-positive diagonal entry on a free DOF")
    scale = 1.0 / np.sqrt(diag)
    ks = scale[:, None] * k * scale[None, :]
    ms = scale[:, None] * m * scale[None, :]
    ks, ms = 0.5 * (ks + ks.T), 0.5 * (ms + ms.T)
    n_free = k.shape[0]
    count = n_free if n_modes is None else int(n_modes)
    if not 1 <= count <= n_free:
        raise ValueError(f"n_modes = {n_modes!r} must be in [1, {n_free}] (free DOFs)")
    lam, vec = _lowest_modes(ks, ms, count)
    shapes = expand((scale[:, None] * vec).T, cons).T
    return Modes(np.sqrt(np.clip(lam, 0.0, None)), lam, shapes)


@dataclass(frozen=True, eq=False)
class LinkMatrices:
    """Assembled matrices of one straight link in its own frame (translations axial/transverse).

    Same terms as :class:`.element.ElementMatrices`, summed over the elements with ``H`` referred to the
    link's end 1 (:meth:`.element.ElementMatrices.with_origin_at`), so that eq. (26) holds for the whole
    link with ``a_O`` the acceleration of end 1.
    """

    mesh: LineMesh
    element: ElementMatrices
    """The batched element matrices (``H`` referred to the link origin)."""
    translational_mass: FloatArray
    rotary_mass: FloatArray
    stiffness: FloatArray
    gyroscopic: FloatArray
    rigid_load: FloatArray
    first_moment: FloatArray
    rotary_load: FloatArray
    geometric_moments: FloatArray
    """``W_k = int x^k N_y'^T N_y' dx`` over the link, x from end 1, ``(3, n, n)``
    (:func:`link_geometric_moments`): ``K_G = sum_k p_k W_k`` for an axial force ``sum_k p_k x^k``."""

    @property
    def mass(self) -> FloatArray:
        return self.translational_mass + self.rotary_mass


def link_matrices(mesh: LineMesh, section: BeamElement) -> LinkMatrices:
    """Assemble a uniform link: ``section``'s material and cross-section on every element of ``mesh``
    (its length is replaced by each element's). The DOFs are the link's own (``first_dof`` ignored)."""
    em = element_matrices(section, lengths=mesh.element_lengths).with_origin_at(mesh.element_starts)
    dofs = mesh.element_dofs - mesh.first_dof
    asm = Assembler(dofs, mesh.n_dofs)
    return LinkMatrices(
        mesh=mesh,
        element=em,
        translational_mass=asm.matrix(em.translational_mass),
        rotary_mass=asm.matrix(em.rotary_mass),
        stiffness=asm.matrix(em.stiffness),
        gyroscopic=asm.matrix(em.gyroscopic),
        rigid_load=asm.vector(em.rigid_load),
        first_moment=asm.vector(em.first_moment),
        rotary_load=asm.vector(em.rotary_load),
        geometric_moments=_assemble_moments(asm, mesh, 0.0, mesh.length),
    )


def _assemble_moments(asm: Assembler, mesh: LineMesh, start: float, end: float) -> FloatArray:
    starts, lengths = mesh.element_starts, mesh.element_lengths
    lo = np.clip(start - starts, 0.0, lengths)
    hi = np.clip(end - starts, lo, lengths)  # elements outside [start, end] get an empty segment
    w = geometric_stiffness_moments(lengths, starts, lo, hi)  # (n_elements, 3, 8, 8)
    return np.stack([asm.matrix(w[:, k]) for k in range(GEOMETRIC_MOMENTS)])


def link_geometric_moments(mesh: LineMesh, start: float = 0.0, end: float | None = None) -> FloatArray:
    """``W_k = int_start^end x^k N_y'^T N_y' dx`` (k = 0, 1, 2) over link stations ``x`` from end 1 [m],
    assembled on the link's own DOFs, ``(3, n, n)``.

    The geometric stiffness of an axial force ``P(x) = sum_k p_k x^k`` [N] on ``[start, end]`` (default
    the whole link; clipped to ``[0, length]``, an interval may end inside an element, e.g. at a point load
    that makes ``P`` jump) is ``sum_k p_k W_k`` (:func:`.element.geometric_stiffness_moments`).
    """
    a = float(start)
    b = max(mesh.length, a) if end is None else float(end)
    if not (math.isfinite(a) and math.isfinite(b)) or b < a:
        raise ValueError(
            f"link_geometric_moments: need finite start <= end [m], got start = {start!r}, end = {end!r}"
        )
    asm = Assembler(mesh.element_dofs - mesh.first_dof, mesh.n_dofs)
    return _assemble_moments(asm, mesh, a, b)
