"""Aggregate statistics of the evaluation protocol, in NumPy (after Agarwal et al., NeurIPS 2021, "Deep RL at the
edge of the statistical precipice"; the ``rliable`` package that implemented them is archived).

Scores are arrays ``(n_runs, n_conditions)``: one row per training seed (or per seed of a baseline), one column per
held-out condition (a "task" in rliable's terms). The conditions are the strata: a bootstrap replicate resamples the
runs with replacement *within each condition*, independently across conditions, and keeps every condition.

* :func:`iqm`: interquartile mean of all scores pooled, the mean of the middle 50 % after sorting
  (``scipy.stats.trim_mean(x, 0.25)``: ``floor(n / 4)`` values cut at each end).
* :func:`stratified_bootstrap_ci`: percentile confidence interval of any statistic of the score matrix.
* :func:`probability_of_improvement`: ``P(X > Y)``, per condition the Mann-Whitney probability over all pairs of
  runs (ties count 1/2), averaged over conditions.
* :func:`normalized_scores`: ``(r - r_0) / (r_1 - r_0)`` per condition, with ``r_0`` the original mechanism's reward
  and ``r_1`` the per-condition optimum's, so 0 is the original mechanism and 1 the optimum.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = [
    "iqm",
    "normalized_scores",
    "probability_of_improvement",
    "stratified_bootstrap_ci",
    "stratified_bootstrap_ci_pair",
]


def _matrix(scores: np.ndarray, name: str = "scores") -> np.ndarray:
    x = np.asarray(scores, dtype=float)
    if x.ndim == 1:
        x = x[None, :]
    if x.ndim != 2 or x.size == 0:
        raise ValueError(
            f"{name} must be a non-empty (n_runs, n_conditions) array, got shape {np.shape(scores)}"
        )
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} must be finite (NaN or inf given)")
    return x


def iqm(scores: np.ndarray) -> float:
    """Interquartile mean of all scores pooled (module docstring)."""
    x = np.sort(_matrix(scores).ravel())
    cut = int(0.25 * x.size)
    return float(x[cut : x.size - cut].mean())


def _resample(x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    n_runs, n_cond = x.shape
    rows = rng.integers(0, n_runs, size=(n_runs, n_cond))
    return x[rows, np.arange(n_cond)[None, :]]


def stratified_bootstrap_ci(
    scores: np.ndarray,
    statistic: Callable[[np.ndarray], float] = iqm,
    *,
    reps: int = 2000,
    confidence: float = 0.95,
    seed: int = 0,
) -> tuple[float, float, float]:
    """``(point, low, high)``: the statistic and its stratified-bootstrap percentile interval (module docstring).

    With one run per condition every replicate equals the data: the interval is the point (no run-to-run
    variability is measured), which is reported as it is rather than widened by resampling conditions.
    """
    x = _matrix(scores)
    if not (isinstance(reps, int) and reps >= 1):
        raise ValueError(f"reps = {reps!r} must be an integer >= 1")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence!r} must be in (0, 1)")
    rng = np.random.default_rng(seed)
    values = np.array([statistic(_resample(x, rng)) for _ in range(reps)])
    alpha = 0.5 * (1.0 - confidence)
    low, high = np.quantile(values, [alpha, 1.0 - alpha])
    return float(statistic(x)), float(low), float(high)


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """``P(X > Y)`` (module docstring); ``x`` ``(n, m)`` and ``y`` ``(k, m)`` over the same m conditions."""
    a, b = _matrix(x, "x"), _matrix(y, "y")
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"x and y must score the same conditions: {a.shape[1]} != {b.shape[1]} columns")
    diff = a[:, None, :] - b[None, :, :]  # (n, k, m)
    wins = (diff > 0).astype(float) + 0.5 * (diff == 0)
    return float(wins.mean(axis=(0, 1)).mean())


def stratified_bootstrap_ci_pair(
    x: np.ndarray,
    y: np.ndarray,
    statistic: Callable[[np.ndarray, np.ndarray], float] = probability_of_improvement,
    *,
    reps: int = 2000,
    confidence: float = 0.95,
    seed: int = 0,
) -> tuple[float, float, float]:
    """As :func:`stratified_bootstrap_ci` for a statistic of two score matrices, each resampled on its own."""
    a, b = _matrix(x, "x"), _matrix(y, "y")
    rng = np.random.default_rng(seed)
    values = np.array([statistic(_resample(a, rng), _resample(b, rng)) for _ in range(reps)])
    alpha = 0.5 * (1.0 - confidence)
    low, high = np.quantile(values, [alpha, 1.0 - alpha])
    return float(statistic(a, b)), float(low), float(high)


def normalized_scores(rewards: np.ndarray, original: np.ndarray, optimum: np.ndarray) -> np.ndarray:
    """``(r - r_0) / (r_1 - r_0)`` per condition (columns); ValueError where the optimum does not beat r_0."""
    r = _matrix(rewards, "rewards")
    r0 = np.asarray(original, dtype=float).ravel()
    r1 = np.asarray(optimum, dtype=float).ravel()
    if r0.shape != (r.shape[1],) or r1.shape != (r.shape[1],):
        raise ValueError(f"original and optimum need one value per condition ({r.shape[1]})")
    span = r1 - r0
    if np.any(~np.isfinite(span)) or np.any(span <= 0.0):
        bad = int(np.flatnonzero(~(span > 0.0))[0])
        raise ValueError(
            f"condition {bad}: the optimum ({r1[bad]:g}) does not beat the original ({r0[bad]:g})"
        )
    return (r - r0[None, :]) / span[None, :]
