"""Craig-Bampton reduction (fem.reduction) against the full FE model: exact statics under boundary loads and
under the augmented load patterns, exact eigenfrequencies with every interior mode, convergence from above."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.linalg import eigh

from clearance_env.fem.assembly import link_matrices
from clearance_env.fem.element import BeamElement
from clearance_env.fem.mesh import LineMesh
from clearance_env.fem.reduction import craig_bampton

COUPLER = BeamElement.from_link(0.152, 0.341, 0.005)
MESH = LineMesh(0.152, 6)
LM = link_matrices(MESH, COUPLER)
K, M = LM.stiffness, LM.mass
N = MESH.n_dofs
END = N - 4
# boundary as in the flexible model's coupler: A (x, y, slope), B (x, y)
BOUNDARY = [0, 1, 2, END, END + 1]
TRANSLATIONS = [i for i in range(N) if i % 4 in (0, 1)]


def _pinned_frequencies(k: np.ndarray, m: np.ndarray, fixed: list[int], count: int) -> np.ndarray:
    free = np.setdiff1d(np.arange(k.shape[0]), fixed)
    w2 = eigh(k[np.ix_(free, free)], m[np.ix_(free, free)], eigvals_only=True)
    return np.sqrt(np.clip(w2[:count], 0.0, None))


def test_every_interior_mode_gives_the_full_model() -> None:
    """With all interior modes the basis is square and invertible: same eigenfrequencies (pinned-pinned:
    A x, A y and B y held)."""
    cb = craig_bampton(K, M, BOUNDARY, N - len(BOUNDARY), TRANSLATIONS)
    assert cb.n_coordinates == N
    full = _pinned_frequencies(K, M, [0, 1, END + 1], 6)
    red = _pinned_frequencies(cb.reduce_matrix(K), cb.reduce_matrix(M), [0, 1, 4], 6)
    np.testing.assert_allclose(red, full, rtol=1e-9)


def test_eigenfrequencies_converge_from_above() -> None:
    """Rayleigh-Ritz: each reduced frequency >= the full one, and the error shrinks as modes are added."""
    full = _pinned_frequencies(K, M, [0, 1, END + 1], 3)
    errors = []
    for m in (1, 2, 4, 8):
        cb = craig_bampton(K, M, BOUNDARY, m, TRANSLATIONS)
        red = _pinned_frequencies(cb.reduce_matrix(K), cb.reduce_matrix(M), [0, 1, 4], 3)
        assert np.all(red >= full * (1.0 - 1e-12))
        errors.append(red[0] / full[0] - 1.0)
    assert all(b <= a for a, b in itertools.pairwise(errors))
    assert errors[-1] < 1e-6


@pytest.mark.parametrize("modes", [0, 2])
def test_static_deflection_under_boundary_loads_is_exact(modes: int) -> None:
    """Clamped at A, a force at B (boundary DOFs): the constraint modes span the static response exactly."""
    cb = craig_bampton(K, M, BOUNDARY, modes, TRANSLATIONS)
    f = np.zeros(N)
    f[END], f[END + 1] = 120.0, -35.0
    free = np.setdiff1d(np.arange(N), [0, 1, 2])
    u_full = np.zeros(N)
    u_full[free] = np.linalg.solve(K[np.ix_(free, free)], f[free])
    kr, fr = cb.reduce_matrix(K), cb.reduce_vector(f)
    q = np.zeros(cb.n_coordinates)
    qfree = np.arange(3, cb.n_coordinates)
    q[qfree] = np.linalg.solve(kr[np.ix_(qfree, qfree)], fr[qfree])
    np.testing.assert_allclose(cb.expand(q), u_full, rtol=1e-9, atol=1e-12 * np.abs(u_full).max())


def test_static_response_to_augmented_loads_is_exact() -> None:
    """A distributed load (uniform transverse d'Alembert load) with A clamped and B pinned: exact with the load
    pattern in ``static_loads``, not without it (the truncated modes' static part is missing)."""
    load = LM.rigid_load[:, 1] * 250.0
    fixed = [0, 1, 2, END + 1]
    free = np.setdiff1d(np.arange(N), fixed)
    u_full = np.zeros(N)
    u_full[free] = np.linalg.solve(K[np.ix_(free, free)], load[free])
    for aug, tol in ((True, 1e-9), (False, None)):
        cb = craig_bampton(K, M, BOUNDARY, 1, TRANSLATIONS, load[:, None] if aug else None)
        kr, fr = cb.reduce_matrix(K), cb.reduce_vector(load)
        q = np.zeros(cb.n_coordinates)
        qfree = np.setdiff1d(np.arange(cb.n_coordinates), [0, 1, 2, 4])
        q[qfree] = np.linalg.solve(kr[np.ix_(qfree, qfree)], fr[qfree])
        err = np.abs(cb.expand(q) - u_full).max() / np.abs(u_full).max()
        if tol is None:
            assert err > 1e-4  # one mode alone is not exact
        else:
            assert err < tol


def test_modes_are_scaled_to_unit_translation() -> None:
    cb = craig_bampton(K, M, BOUNDARY, 3, TRANSLATIONS)
    modal = cb.basis[:, len(BOUNDARY) :]
    np.testing.assert_allclose(np.abs(modal[TRANSLATIONS]).max(axis=0), 1.0, rtol=1e-12)
    assert cb.frequencies.shape == (3,) and np.all(np.diff(cb.frequencies) > 0)


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="n_modes"):
        craig_bampton(K, M, BOUNDARY, N, TRANSLATIONS)
    with pytest.raises(ValueError, match="boundary"):
        craig_bampton(K, M, [0, 0, 1], 2)
    with pytest.raises(ValueError, match="not a boundary DOF"):
        craig_bampton(K, M, BOUNDARY, 2).coordinate_of(5)
