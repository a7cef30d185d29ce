"""The protocol's statistics against hand-computed cases and independent references; the regressions; the
protocol's condition sets."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from baselines.regression import GaussianProcessDesignRule, LinearDesignRule
from baselines.statistics import (
    iqm,
    normalized_scores,
    probability_of_improvement,
    stratified_bootstrap_ci,
    stratified_bootstrap_ci_pair,
)


def test_iqm_by_hand_and_against_scipy() -> None:
    assert iqm(np.arange(1.0, 9.0)) == 4.5  # 8 values: cut 2 each end, mean(3, 4, 5, 6)
    assert iqm(np.arange(1.0, 11.0)) == 5.5  # 10 values: cut floor(2.5) = 2 each end, mean(3..8)
    assert iqm([[1.0, 100.0], [2.0, -50.0]]) == 1.5  # pooled over runs x conditions: mean(1, 2)
    x = np.random.default_rng(0).standard_t(2, size=(7, 13))
    assert iqm(x) == pytest.approx(stats.trim_mean(x.ravel(), 0.25), rel=1e-14)
    with pytest.raises(ValueError, match="finite"):
        iqm([1.0, np.nan])


def test_bootstrap_is_stratified_over_conditions() -> None:
    # every run scores the same on each condition: resampling runs within a condition changes nothing, so the
    # interval is the point; a bootstrap that resampled conditions would widen it (the columns differ)
    x = np.tile([[0.0, 10.0, 20.0, 30.0]], (5, 1))
    point, lo, hi = stratified_bootstrap_ci(x, lambda m: float(m.mean()), reps=200)
    assert point == lo == hi == 15.0
    # one condition varying across runs, one constant: only the first contributes spread
    y = np.array([[0.0, 5.0], [1.0, 5.0], [2.0, 5.0], [3.0, 5.0]])
    reps = stratified_bootstrap_ci(y, lambda m: float(m[:, 1].mean()), reps=200)
    assert reps == (5.0, 5.0, 5.0)


def test_bootstrap_interval_of_a_mean_matches_normal_theory() -> None:
    x = np.random.default_rng(1).normal(0.0, 1.0, size=(400, 1))
    point, lo, hi = stratified_bootstrap_ci(x, lambda m: float(m.mean()), reps=4000, seed=3)
    half = (
        1.959964 * x.std(ddof=0) / np.sqrt(400)
    )  # the percentile bootstrap of a mean: +-1.96 sigma / sqrt(n)
    assert (hi - lo) / 2.0 == pytest.approx(half, rel=0.08)
    assert lo < point < hi
    assert stratified_bootstrap_ci(x, reps=50, seed=3) == stratified_bootstrap_ci(x, reps=50, seed=3)


def test_probability_of_improvement_by_hand() -> None:
    # condition 0: pairs (1 > 2: 0), (3 > 2: 1) -> 1/2; condition 1: ties -> 1/2
    assert probability_of_improvement([[1.0, 5.0], [3.0, 5.0]], [[2.0, 5.0]]) == 0.5
    assert probability_of_improvement([[3.0, 1.0]], [[2.0, 2.0]]) == 0.5  # 1 on one condition, 0 on the other
    assert probability_of_improvement([[3.0, 3.0], [4.0, 5.0]], [[2.0, 2.0], [1.0, 2.5]]) == 1.0
    # 3 runs vs 2 on one condition: x = (1, 2, 4), y = (2, 3): wins 0+0, 0.5+0, 1+1 -> 2.5 / 6
    assert probability_of_improvement([[1.0], [2.0], [4.0]], [[2.0], [3.0]]) == pytest.approx(2.5 / 6)
    rng = np.random.default_rng(2)
    a, b = rng.normal(size=(6, 9)), rng.normal(size=(4, 9))
    assert probability_of_improvement(a, b) + probability_of_improvement(b, a) == pytest.approx(1.0)
    p, lo, hi = stratified_bootstrap_ci_pair(a, b, reps=300)
    assert lo <= p <= hi and 0.0 <= lo and hi <= 1.0
    with pytest.raises(ValueError, match="same conditions"):
        probability_of_improvement(a, b[:, :3])


def test_normalized_score_by_hand() -> None:
    r = normalized_scores([[-3.5, -1.0], [-6.0, -2.0]], original=[-6.0, -4.0], optimum=[-1.0, -1.0])
    np.testing.assert_allclose(r, [[0.5, 1.0], [0.0, 2.0 / 3.0]])
    with pytest.raises(ValueError, match="condition 1: the optimum"):
        normalized_scores([[0.0, 0.0]], original=[-6.0, -1.0], optimum=[-1.0, -1.0])


def test_linear_rule_recovers_an_affine_map_and_clips() -> None:
    z = np.random.default_rng(4).uniform(-1, 1, size=(20, 2))
    coef = np.array([[0.1, -0.2, 0.3], [0.2, 0.1, -0.1], [-0.3, 0.2, 0.05]])
    y = np.hstack([np.ones((20, 1)), z]) @ coef
    rule = LinearDesignRule().fit(z, y)
    np.testing.assert_allclose(rule.coef_, coef, atol=1e-12)
    assert np.all(rule.predict(10.0 * np.ones((1, 2))) <= 1.0)


def test_gp_rule_fits_a_nonlinear_optimum_where_the_line_cannot() -> None:
    rng = np.random.default_rng(5)
    z = rng.uniform(-1, 1, size=(30, 2))
    f = lambda q: np.stack([0.8 * np.sin(2.5 * q[:, 0]), 0.5 * q[:, 1] ** 2, 0.3 + 0 * q[:, 0]], axis=1)  # noqa: E731
    zt = rng.uniform(-0.9, 0.9, size=(200, 2))
    gp = GaussianProcessDesignRule().fit(z, f(z))
    lin = LinearDesignRule().fit(z, f(z))
    err_gp = np.abs(gp.predict(zt) - f(zt)).max()
    err_lin = np.abs(lin.predict(zt) - f(zt)).max()
    assert err_gp < 0.05 and err_gp < err_lin / 5
    np.testing.assert_allclose(gp.predict(zt)[:, 2], 0.3, atol=1e-6)  # a constant target stays constant


def test_protocol_condition_sets_are_published_inside_or_outside_and_disjoint() -> None:
    from baselines.protocol import SIZES, condition_sets, space_of

    for tier in ("contextual", "all"):
        sets, again = condition_sets(tier), condition_sets(tier)
        assert sets == again  # regenerated from the published seeds
        space = space_of(tier)
        assert {k: len(v) for k, v in sets.items()} == SIZES
        for name in ("test", "validation", "train"):
            assert all(space.outside(c) == () for c in sets[name])
        assert all(space.outside(c) and not space.clipped(c) for c in sets["outside"])
        keys = [tuple(sorted(c.items())) for v in sets.values() for c in v]
        assert len(set(keys)) == len(keys)
    assert len(space_of("all").varying) == 5 and space_of("contextual").varying == ("omega", "clearance")
