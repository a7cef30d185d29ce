"""Non-RL amortizers: regressions from the observed conditions to the per-condition optimal design.

Both map the environment's observation (the normalized conditions, :meth:`ConditionSpace.normalize`) to the design
in the unit box ``[-1, 1]^3`` (the action), fitted to per-condition CMA-ES optima at training conditions:

* :class:`LinearDesignRule`: least squares on ``[1, z]`` (``z`` the observation restricted to the varying
  conditions), one column per design coordinate;
* :class:`GaussianProcessDesignRule`: a Gaussian process per design coordinate with a squared-exponential
  kernel on ``z`` (one length scale shared by the coordinates of ``z``), a constant mean (the training mean) and
  Gaussian noise; the length scale, signal and noise variances maximize the log marginal likelihood (L-BFGS-B
  from the best point of a fixed grid: deterministic, no random restarts). Predictions are the posterior mean.

Predictions are clipped to ``[-1, 1]`` (the action box). NumPy only (no scikit-learn in the dependencies).
"""

from __future__ import annotations

import numpy as np

__all__ = ["GaussianProcessDesignRule", "LinearDesignRule"]


def _check(z: np.ndarray, y: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    z = np.atleast_2d(np.asarray(z, dtype=float))
    if not np.all(np.isfinite(z)):
        raise ValueError("features must be finite")
    if y is not None:
        y = np.atleast_2d(np.asarray(y, dtype=float))
        if y.shape[0] != z.shape[0]:
            raise ValueError(f"{z.shape[0]} feature rows but {y.shape[0]} targets")
        if not np.all(np.isfinite(y)):
            raise ValueError("targets must be finite")
    return z, y


class LinearDesignRule:
    """Least-squares affine map from features ``z (n, d)`` to unit-box designs ``(n, 3)``."""

    name = "linear regression on per-condition optima"

    def fit(self, z: np.ndarray, y: np.ndarray) -> LinearDesignRule:
        z, y = _check(z, y)
        a = np.hstack([np.ones((z.shape[0], 1)), z])
        self.coef_, *_ = np.linalg.lstsq(a, y, rcond=None)
        return self

    def predict(self, z: np.ndarray) -> np.ndarray:
        z, _ = _check(z)
        a = np.hstack([np.ones((z.shape[0], 1)), z])
        return np.clip(a @ self.coef_, -1.0, 1.0)


def _sqdist(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.maximum(0.0, (a * a).sum(1)[:, None] + (b * b).sum(1)[None, :] - 2.0 * a @ b.T)


def _neg_lml(theta: np.ndarray, d2: np.ndarray, r: np.ndarray) -> float:
    ell, sf2, sn2 = np.exp(theta)
    n = r.size
    k = sf2 * np.exp(-0.5 * d2 / ell**2) + (sn2 + 1e-10) * np.eye(n)
    try:
        chol = np.linalg.cholesky(k)
    except np.linalg.LinAlgError:
        return 1e300
    alpha = np.linalg.solve(chol.T, np.linalg.solve(chol, r))
    return float(0.5 * r @ alpha + np.log(np.diag(chol)).sum() + 0.5 * n * np.log(2.0 * np.pi))


class GaussianProcessDesignRule:
    """Gaussian-process regression (module docstring), one independent GP per design coordinate."""

    name = "Gaussian-process regression on per-condition optima"
    LENGTH_SCALES = (0.25, 0.5, 1.0, 2.0, 4.0)
    NOISE_FRACTIONS = (1e-4, 1e-2, 1e-1, 0.3)

    def fit(self, z: np.ndarray, y: np.ndarray) -> GaussianProcessDesignRule:
        from scipy.optimize import minimize

        z, y = _check(z, y)
        self.z_ = z
        self.mean_ = y.mean(axis=0)
        self.models_ = []
        d2 = _sqdist(z, z)
        n = z.shape[0]
        for j in range(y.shape[1]):
            r = y[:, j] - self.mean_[j]
            var = max(float(r.var()), 1e-12)
            starts = [
                np.log([ell, var, frac * var]) for ell in self.LENGTH_SCALES for frac in self.NOISE_FRACTIONS
            ]
            theta0 = min(starts, key=lambda t: _neg_lml(t, d2, r))
            bounds = [
                (np.log(0.05), np.log(20.0)),
                (np.log(1e-4 * var), np.log(1e2 * var)),
                (np.log(1e-8 * var), np.log(var)),
            ]
            res = minimize(_neg_lml, theta0, args=(d2, r), method="L-BFGS-B", bounds=bounds)
            theta = res.x if res.fun <= _neg_lml(theta0, d2, r) else theta0
            ell, sf2, sn2 = np.exp(theta)
            k = sf2 * np.exp(-0.5 * d2 / ell**2) + (sn2 + 1e-10) * np.eye(n)
            chol = np.linalg.cholesky(k)
            alpha = np.linalg.solve(chol.T, np.linalg.solve(chol, r))
            self.models_.append((float(ell), float(sf2), alpha))
        return self

    def predict(self, z: np.ndarray) -> np.ndarray:
        z, _ = _check(z)
        d2 = _sqdist(z, self.z_)
        cols = [
            self.mean_[j] + (var * np.exp(-0.5 * d2 / ell**2)) @ alpha
            for j, (ell, var, alpha) in enumerate(self.models_)
        ]
        return np.clip(np.stack(cols, axis=1), -1.0, 1.0)
