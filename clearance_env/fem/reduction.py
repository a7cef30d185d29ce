r"""Craig-Bampton reduction of one link in its moving frame (docs/models/flexible.md#modal-reduction).

A link's DOFs ``u`` (link frame) are split into *boundary* DOFs ``u_b`` (those that carry joint loads, fixed
supports and the fixed-frame translations of eq. 29) and *interior* DOFs ``u_i``. The Craig-Bampton basis

.. math::

    u = \Phi q, \qquad \Phi = \begin{bmatrix} I & 0 \\ \Psi & \Phi_m \end{bmatrix}, \qquad
    q = (u_b, \eta), \qquad \Psi = -K_{ii}^{-1} K_{ib},

keeps the boundary DOFs as coordinates with their static constraint modes ``Psi`` (the interior's static
response to a unit boundary displacement) and adds the ``m`` lowest fixed-interface modes ``Phi_m``
(``K_ii phi = w^2 M_ii phi`` with every boundary DOF held). Optionally (``static_loads``) the interior's static
response to given distributed load patterns is appended (modal truncation augmentation): the links are loaded
mostly by the d'Alembert loads of their rigid motion, spread over the span, whose quasi-static response a few
fixed-interface modes miss by the truncated modes' static contributions. Every moving-frame matrix ``X`` of
eq. (26) (mass, stiffness, gyroscopic, translational mass, the geometric-stiffness matrices) becomes
``Phi^T X Phi`` and every load vector ``f`` becomes ``Phi^T f``. Because ``Phi`` is constant and the boundary
DOFs are coordinates of ``q``, the rotation of eq. (29) applies to ``q`` exactly as to ``u``.

Properties (tested): static deflections under boundary loads are exact for any ``m`` (the constraint modes
span the static response); with ``m`` equal to the interior size the basis is square and invertible, so the
reduced model is the full one; eigenfrequencies of the reduced model converge from above as ``m`` grows
(Rayleigh-Ritz). Interior distributed loads (the d'Alembert loads of the rigid motion) are represented by
their projection on the basis.

Each fixed-interface mode is scaled so that its largest translation is 1 (a modal coordinate of ``e`` moves
some point of the link by ``e``), which gives the modal coordinates the error-control scale of a translation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import eigh

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

__all__ = ["CraigBampton", "craig_bampton"]


@dataclass(frozen=True, eq=False)
class CraigBampton:
    """A Craig-Bampton basis ``u = basis @ q`` of one link, ``q = (u_b, eta)``."""

    basis: FloatArray
    """(n, n_b + m) the basis Phi."""
    boundary: IntArray
    """(n_b,) the link DOFs kept as coordinates, in the order of ``q``."""
    frequencies: FloatArray
    """(m,) fixed-interface natural frequencies [rad/s] of the kept modes."""
    n_static: int = 0
    """Load-dependent static vectors appended after the modes (``static_loads``)."""

    @property
    def n_coordinates(self) -> int:
        """Number of reduced coordinates ``n_b + m``."""
        return int(self.basis.shape[1])

    def reduce_matrix(self, matrix: ArrayLike) -> FloatArray:
        """``Phi^T X Phi``."""
        x = np.asarray(matrix, dtype=float)
        return np.ascontiguousarray(self.basis.T @ x @ self.basis)

    def reduce_vector(self, vector: ArrayLike) -> FloatArray:
        """``Phi^T f`` (``f`` of shape ``(n,)`` or ``(n, k)``)."""
        return np.ascontiguousarray(self.basis.T @ np.asarray(vector, dtype=float))

    def expand(self, coordinates: ArrayLike) -> FloatArray:
        """Link DOFs ``u = Phi q`` from coordinates ``q`` (last axis)."""
        return np.asarray(coordinates, dtype=float) @ self.basis.T

    def coordinate_of(self, dof: int) -> int:
        """Position in ``q`` of the boundary DOF ``dof``."""
        hit = np.flatnonzero(self.boundary == dof)
        if hit.size != 1:
            raise ValueError(
                f"dof = {dof} is not a boundary DOF of this basis (boundary {self.boundary.tolist()})"
            )
        return int(hit[0])


def craig_bampton(
    stiffness: ArrayLike,
    mass: ArrayLike,
    boundary: ArrayLike,
    n_modes: int,
    translation_dofs: ArrayLike | None = None,
    static_loads: ArrayLike | None = None,
) -> CraigBampton:
    """Craig-Bampton basis of a link with stiffness ``K`` and mass ``M`` (module docstring).

    Parameters
    ----------
    stiffness, mass : array_like, (n, n)
        Symmetric link matrices; ``K_ii`` (boundary DOFs held) must be positive definite.
    boundary : array_like of int
        Link DOFs kept as coordinates (joint, support and load DOFs), in the order they take in ``q``.
    n_modes : int
        Fixed-interface modes kept, in ``[0, n - n_b]``.
    translation_dofs : array_like of int, optional
        DOFs that are translations, used to scale each mode to a largest translation of 1 (default: all).
    static_loads : array_like, (n, k), optional
        Distributed load patterns (e.g. the d'Alembert loads of the rigid motion): the interior's static response
        to each, boundary held, M-orthogonalized against the kept modes and each other, is added to the basis
        (modal truncation augmentation), so that the quasi-static response to these loads is exact for any
        ``n_modes``. Patterns already spanned are dropped.

    Returns
    -------
    CraigBampton
    """
    k = np.asarray(stiffness, dtype=float)
    m = np.asarray(mass, dtype=float)
    n = k.shape[0]
    if k.shape != (n, n) or m.shape != (n, n):
        raise ValueError(f"stiffness {k.shape} and mass {m.shape} must be square and of the same size")
    b = np.asarray(boundary, dtype=np.int64).ravel()
    if b.size == 0 or np.unique(b).size != b.size or b.min() < 0 or b.max() >= n:
        raise ValueError(f"boundary = {b.tolist()} must be distinct DOFs in [0, {n - 1}]")
    interior = np.setdiff1d(np.arange(n), b)
    n_i = interior.size
    if isinstance(n_modes, bool) or int(n_modes) != n_modes or not 0 <= int(n_modes) <= n_i:
        raise ValueError(
            f"n_modes = {n_modes!r} must be an integer in [0, {n_i}] (interior DOFs of this link)"
        )
    n_modes = int(n_modes)
    kii = k[np.ix_(interior, interior)]
    kib = k[np.ix_(interior, b)]
    mii = m[np.ix_(interior, interior)]
    psi = -np.linalg.solve(kii, kib)
    if n_modes > 0:
        w2, vec = eigh(kii, mii, subset_by_index=(0, n_modes - 1))
    else:
        w2, vec = np.zeros(0), np.zeros((n_i, 0))
    basis = np.zeros((n, b.size + n_modes))
    basis[b, np.arange(b.size)] = 1.0
    basis[np.ix_(interior, np.arange(b.size))] = psi
    extra = []
    if static_loads is not None:
        f = np.asarray(static_loads, dtype=float).reshape(n, -1)[interior]
        kept = [vec[:, j] for j in range(n_modes)]  # M_ii-orthonormal (eigh)
        for col in np.linalg.solve(kii, f).T:
            x = col.copy()
            norm0 = math.sqrt(max(float(x @ mii @ x), 0.0))
            if norm0 == 0.0:
                continue
            for _pass in range(2):  # Gram-Schmidt, repeated once for round-off
                for y in kept:
                    x -= (y @ mii @ x) * y
            norm = math.sqrt(max(float(x @ mii @ x), 0.0))
            if norm > 1e-8 * norm0:
                x /= norm
                kept.append(x)
                extra.append(x)
    n_extra = len(extra)
    basis = np.concatenate([basis, np.zeros((n, n_extra))], axis=1)
    full = np.zeros((n, n_modes + n_extra))
    full[interior, :n_modes] = vec
    for j, x in enumerate(extra):
        full[interior, n_modes + j] = x
    tr = np.arange(n) if translation_dofs is None else np.asarray(translation_dofs, dtype=np.int64)
    for j in range(full.shape[1]):  # largest translation 1, with a deterministic sign
        col = full[:, j]
        amp = col[tr]
        big = int(np.argmax(np.abs(amp)))
        if amp[big] == 0.0:
            big = int(np.argmax(np.abs(col)))
            amp = col
        full[:, j] = col / amp[big]
    basis[:, b.size :] = full
    return CraigBampton(basis=basis, boundary=b, frequencies=np.sqrt(np.maximum(w2, 0.0)), n_static=n_extra)
