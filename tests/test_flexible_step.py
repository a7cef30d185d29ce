"""The flexible slider-crank's step system built link by link equals the assembled one (same arithmetic)."""

from __future__ import annotations

import numpy as np
import pytest

from clearance_env import flexible as fx
from clearance_env.params import Scenario


def _systems(scenario: Scenario, links: fx.FlexibleLinks, t: float, h: float) -> tuple[np.ndarray, ...]:
    """Solved step system ``S^-1 [r, e_x, e_y]`` and ``(cb, cg, phi')`` by both routes at one state."""
    km = fx.kernel_model(scenario, fx.build_flexible_model(scenario, links))
    n = km.dof_scale.size
    rng = np.random.default_rng(7)
    U, V = 1e-5 * rng.standard_normal(n), 1e-3 * rng.standard_normal(n)
    A, a = rng.standard_normal(n), rng.standard_normal(n)
    sch = fx.GeneralizedAlpha.from_spectral_radius(0.8)
    nc, npl = km.crank.mass.shape[0], km.coupler.mass.shape[0]
    # assembled route: reduced M, C, K, then S, dense elimination of the whole S
    wk = np.zeros((12, max(nc, npl), max(nc, npl)))
    mats = (np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n)), np.zeros(n))
    S, sol_a = np.zeros((n, n)), np.zeros((n, 3))
    d, qs, vs = np.zeros(n), np.zeros(n), np.zeros(n)
    phid_a = fx._assemble(t, km, wk, *mats)
    cb_a, cg_a = fx._alpha_system(h, U, V, A, a, mats, sch, S, sol_a, d, qs, vs)
    sol_a[:, 1:] = rng.standard_normal((n, 2))
    unit = sol_a[:, 1:].copy()
    assert fx._solve_dense(S, sol_a)
    # link route: each link's block and residual from its eq. (29) matrices, the blocks solved one by one
    pat = km.pattern
    lws = (
        fx._link_step_workspace(nc, pat.crank.free.size, 3, km.crank.geometric_values.shape[0]),
        fx._link_step_workspace(npl, pat.coupler.free.size, 3, km.coupler.geometric_values.shape[0]),
    )
    sol_l = np.zeros((n, 3))
    cb_l, cg_l, phid_l = fx._alpha_system_links(t, h, U, V, A, a, km, lws, sch, sol_l, d, qs, vs)
    sol_l[:, 1:] = unit
    assert fx._solve_blocks(pat, lws, sol_l)
    return sol_a, sol_l, np.array([cb_a, cg_a, phid_a]), np.array([cb_l, cg_l, phid_l])


@pytest.mark.parametrize(
    "links",
    [fx.FlexibleLinks(), fx.FlexibleLinks(modes=3), fx.FlexibleLinks(geometric_stiffening=False)],
    ids=["full", "modal-3", "linear-KED"],
)
def test_link_by_link_step_equals_the_assembled_step(paper: Scenario, links: fx.FlexibleLinks) -> None:
    """Same operations in the same order (exact zeros skipped): equal to rounding on any CPU (no BLAS enters)."""
    scenario = paper.with_design(0.1605, -0.1177, -0.0542)  # a coupler counterweight (the margin-1.4 design)
    for t, h in ((0.0, 1e-6), (0.0123, 1.7e-5), (0.2, 4e-4)):
        sol_a, sol_l, c_a, c_l = _systems(scenario, links, t, h)
        np.testing.assert_allclose(c_l, c_a, rtol=1e-14, atol=0.0)
        for k in range(3):
            scale = np.max(np.abs(sol_a[:, k]))
            np.testing.assert_allclose(sol_l[:, k], sol_a[:, k], rtol=0.0, atol=1e-12 * scale)


def test_block_structure_of_the_step(paper: Scenario) -> None:
    """A clearance joint leaves the links uncoupled in S (the joint force is condensed): 9 + 19 free DOFs of the
    2 + 4 element mesh (crank clamped at O, the guide holding B's y); an ideal pin ties them: the assembled route."""
    km = fx.kernel_model(paper, fx.build_flexible_model(paper, fx.FlexibleLinks()))
    pat = km.pattern
    assert pat.separate
    assert (pat.crank.rows.size, pat.coupler.rows.size) == (9, 19)
    assert np.array_equal(np.sort(np.concatenate([pat.crank.rows, pat.coupler.rows])), np.arange(28))
    assert km.coupler_map[pat.slider_link_dof] == km.slider_dof
    tied = fx.kernel_model(paper, fx.build_flexible_model(paper, fx.FlexibleLinks(clearance=False)))
    assert not tied.pattern.separate
