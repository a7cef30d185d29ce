"""Small dense LU factorization with partial pivoting and its solves, in plain loops compiled by numba.

The linkage kernels solve systems of a dozen unknowns millions of times; BLAS/LAPACK calls would cost more in
overhead than the arithmetic and make results depend on the CPU's kernel. Every function here works unchanged for
float64 and complex128 arrays (numba compiles one specialization per dtype; pivots are chosen on ``abs``), so the
complex-step derivative runs through exactly the code of the real solve.

``lu_factor(a, piv)`` overwrites ``a`` (n x n) with ``L - I + U`` of ``P a = L U`` (L unit lower triangular) and
``piv`` with LAPACK-style row interchanges (row ``k`` swapped with ``piv[k]`` at step ``k``). It returns ``False``
when a pivot is zero, not finite, or below ``1e-13`` times the largest entry of ``a`` (numerically singular).
"""

from __future__ import annotations

from numba import njit

__all__ = ["lu_factor", "lu_solve", "lu_solve_transposed"]

SINGULAR_RATIO = 1e-13
"""A pivot smaller than this fraction of the matrix's largest entry counts as singular."""


@njit(cache=True)
def lu_factor(a, piv):  # type: ignore[no-untyped-def]
    """Factor ``a`` in place (``P a = L U``); ``piv`` (int64, n) receives the interchanges. ``True`` if regular."""
    n = a.shape[0]
    big = 0.0
    for i in range(n):
        for j in range(n):
            v = abs(a[i, j])
            if not v < 1e300:  # inf or NaN
                return False
            if v > big:
                big = v
    if big == 0.0:
        return False
    tiny = SINGULAR_RATIO * big
    for k in range(n):
        p = k
        vmax = abs(a[k, k])
        for i in range(k + 1, n):
            v = abs(a[i, k])
            if v > vmax:
                vmax = v
                p = i
        piv[k] = p
        if not vmax > tiny:
            return False
        if p != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            f = a[i, k] * inv
            a[i, k] = f
            if f != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= f * a[k, j]
    return True


@njit(cache=True)
def lu_solve(lu, piv, b):  # type: ignore[no-untyped-def]
    """Solve ``a z = b`` in place in ``b`` from the factors of :func:`lu_factor`."""
    n = lu.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(1, n):
        s = b[i]
        for j in range(i):
            s -= lu[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= lu[i, j] * b[j]
        b[i] = s / lu[i, i]


@njit(cache=True)
def lu_solve_transposed(lu, piv, b):  # type: ignore[no-untyped-def]
    """Solve ``a^T z = b`` (plain transpose, no conjugation) in place in ``b`` from the factors of ``a``."""
    n = lu.shape[0]
    # a^T = U^T L^T P: solve U^T w = b, then L^T v = w, then z = P^T v
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= lu[j, i] * b[j]
        b[i] = s / lu[i, i]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= lu[j, i] * b[j]
        b[i] = s
    for k in range(n - 1, -1, -1):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
