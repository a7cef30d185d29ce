"""The seed's gradient projection method on problems with known solutions, against an exact KKT solve of
random convex QPs, and independent of the BLAS kernel."""

from __future__ import annotations

import itertools
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import Bounds, OptimizeResult, minimize

from clearance_env.optimize import gradient_projection


def test_linear_constraint_quadratic_cost() -> None:
    """min x^2 + y^2 s.t. x + y >= 1: (1/2, 1/2), multiplier 1."""
    res = gradient_projection(
        lambda x: x @ x,
        [2.0, -1.0],
        jac=lambda x: 2 * x,
        constraints={"type": "ineq", "fun": lambda x: x[0] + x[1] - 1, "jac": lambda x: np.array([1.0, 1.0])},
        maxiter=500,
        gtol=1e-8,
    )
    assert res.success
    np.testing.assert_allclose(res.x, [0.5, 0.5], atol=1e-5)
    assert res.maxcv <= 1e-6


def test_curved_constraint_matches_slsqp() -> None:
    """min (x - 2)^2 + (y - 1)^2 s.t. y >= x^2, from outside the feasible set: the same KKT point as SLSQP."""
    fun = lambda x: (x[0] - 2) ** 2 + (x[1] - 1) ** 2  # noqa: E731
    jac = lambda x: np.array([2 * (x[0] - 2), 2 * (x[1] - 1)])  # noqa: E731
    con = {"type": "ineq", "fun": lambda x: x[1] - x[0] ** 2, "jac": lambda x: np.array([-2 * x[0], 1.0])}
    ref = minimize(fun, [0.0, 0.0], jac=jac, constraints=[con], method="SLSQP", options={"ftol": 1e-14})
    res = gradient_projection(fun, [0.0, 0.0], jac=jac, constraints=[con], maxiter=2000)
    assert res.success and res.maxcv <= 1e-6
    np.testing.assert_allclose(res.x, ref.x, atol=1e-3)
    assert res.fun == pytest.approx(ref.fun, rel=1e-4)
    # KKT: the gradient is parallel to the active constraint's gradient
    g, n = jac(res.x), np.array([-2 * res.x[0], 1.0])
    assert abs(g[0] * n[1] - g[1] * n[0]) < 1e-3 * np.linalg.norm(g)


def test_bounds_are_respected_and_released() -> None:
    """min (x - 3)^2 + (y + 1)^2 on [0, 1] x [0, 1]: (1, 0); starting on the other corner."""
    res = gradient_projection(
        lambda x: (x[0] - 3) ** 2 + (x[1] + 1) ** 2,
        [0.0, 1.0],
        jac=lambda x: np.array([2 * (x[0] - 3), 2 * (x[1] + 1)]),
        bounds=[(0.0, 1.0), (0.0, 1.0)],
        maxiter=500,
    )
    assert res.success
    np.testing.assert_allclose(res.x, [1.0, 0.0], atol=1e-6)
    assert len(res.history) == res.nit


def test_unconstrained_steps_reduce_the_cost_by_the_ratio() -> None:
    """The seed's rule: far from any constraint each step asks for the reduction r |psi0| (eq. 12), to first
    order."""
    fun = lambda x: 10.0 + x @ x  # noqa: E731
    res = gradient_projection(
        fun, [1.0, 1.0], jac=lambda x: 2 * x, reduction=0.01, maxiter=3, max_step=10.0, step_rule="seed"
    )
    f = [h["fun"] for h in res.history]
    assert f[1] == pytest.approx(f[0] * (1 - 0.01), rel=1e-3)


def test_callback_and_invalid_input() -> None:
    calls = []
    res = gradient_projection(
        lambda x: x @ x, [1.0], jac=lambda x: 2 * x, callback=lambda r: calls.append(r.nit) or len(calls) >= 2
    )
    assert res.status == 3 and calls == [1, 2]
    with pytest.raises(ValueError, match="unknown options"):
        gradient_projection(lambda x: x @ x, [1.0], jac=lambda x: 2 * x, rr=1)
    with pytest.raises(ValueError, match="finite"):
        gradient_projection(lambda x: x @ x, [np.nan], jac=lambda x: 2 * x)
    with pytest.raises(ValueError, match="ineq"):
        gradient_projection(
            lambda x: x @ x,
            [1.0],
            jac=lambda x: 2 * x,
            constraints={"type": "eq", "fun": lambda x: x, "jac": lambda x: 1},
        )
    with pytest.raises(ValueError, match="jac"):
        gradient_projection(lambda x: x @ x, [1.0])
    with pytest.raises(ValueError, match="step_rule = 'newton' must be one of"):
        gradient_projection(lambda x: x @ x, [1.0], jac=lambda x: 2 * x, step_rule="newton")
    with pytest.raises(ValueError, match="max_step"):
        gradient_projection(lambda x: x @ x, [1.0], jac=lambda x: 2 * x, max_step=0.0)


def test_usable_as_a_scipy_minimize_method() -> None:
    """``minimize(..., method=gradient_projection)``: SciPy calls it with args, bounds, constraints, options."""
    fun = lambda x, c: (x[0] - c) ** 2 + (x[1] + 1) ** 2  # noqa: E731
    jac = lambda x, c: np.array([2 * (x[0] - c), 2 * (x[1] + 1)])  # noqa: E731
    con = {"type": "ineq", "fun": lambda x: 1.5 - x[0] - x[1], "jac": lambda x: np.array([-1.0, -1.0])}
    res = minimize(
        fun,
        [0.2, 0.9],
        args=(3.0,),
        method=gradient_projection,
        jac=jac,
        bounds=Bounds([0.0, 0.0], [2.0, 1.0]),
        constraints=[con],
        tol=1e-9,
        options={"maxiter": 2000},
    )
    ref = minimize(
        fun, [0.2, 0.9], args=(3.0,), method="SLSQP", jac=jac, bounds=[(0, 2), (0, 1)], constraints=[con]
    )
    assert res.success and res.status == 0 and res.maxcv <= 1e-9
    # the corner where the bound y >= 0 and the constraint x + y <= 1.5 meet, reached exactly
    np.testing.assert_allclose(res.x, [1.5, 0.0], atol=1e-8)
    np.testing.assert_allclose(res.x, ref.x, atol=1e-5)
    # KKT at (1.5, 0): grad f = (-3, 2) = lam_c (-1, -1) + lam_y (0, 1) gives lam_c = 3, lam_y = 5
    names = ["c", "y_lo", "x_lo", "x_hi", "y_hi"]  # constraint, then lower bounds, then upper bounds
    mu = dict(zip(names, [res.multipliers[0], *res.multipliers[[2, 1, 3, 4]]], strict=True))
    assert mu["c"] == pytest.approx(3.0, abs=1e-8) and mu["y_lo"] == pytest.approx(5.0, abs=1e-8)
    assert mu["x_lo"] == mu["x_hi"] == mu["y_hi"] == 0.0
    assert sorted(res.active.tolist()) == [0, 2]
    assert res.projected_gradient_norm <= 1e-9 and res.kkt_residual <= 1e-9


def _random_qp(rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    """A strictly convex QP in 2-4 variables, box [0, 2], two linear inequalities g x <= h with a feasible
    start x0 (a random point of the box, the inequalities' slack drawn in [0, 1])."""
    n = int(rng.integers(2, 5))
    a = rng.normal(size=(n, n))
    q = a @ a.T + 0.1 * np.eye(n)
    c = 3.0 * rng.normal(size=n)
    x0 = rng.uniform(0.0, 2.0, n)
    g = rng.normal(size=(2, n))
    h = g @ x0 + rng.uniform(0.0, 1.0, 2)
    return q, c, g, h, x0


def _exact_qp(q: np.ndarray, c: np.ndarray, g: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, float]:
    """The QP's minimizer by enumerating active sets: solve the KKT system of every set of at most n
    constraints, keep the feasible solutions with non-negative multipliers, the lowest cost wins (for a
    strictly convex QP that is the unique KKT point)."""
    n = c.size
    gg = np.vstack([g, -np.eye(n), np.eye(n)])
    hh = np.concatenate([h, np.zeros(n), 2.0 * np.ones(n)])
    best: tuple[np.ndarray, float] | None = None
    for k in range(n + 1):
        for s in map(list, itertools.combinations(range(hh.size), k)):
            kkt = np.block([[q, gg[s].T], [gg[s], np.zeros((k, k))]])
            if abs(np.linalg.det(kkt)) < 1e-12:
                continue
            sol = np.linalg.solve(kkt, np.concatenate([-c, hh[s]]))
            x, lam = sol[:n], sol[n:]
            if np.all(gg @ x <= hh + 1e-10) and np.all(lam >= -1e-10):
                f = 0.5 * x @ q @ x + c @ x
                if best is None or f < best[1]:
                    best = (x, float(f))
    assert best is not None
    return best


def _solve_qp(qp: tuple[np.ndarray, ...], step_rule: str, maxiter: int) -> OptimizeResult:
    q, c, g, h, x0 = qp
    cons = [
        {"type": "ineq", "fun": lambda x, j=j: h[j] - g[j] @ x, "jac": lambda x, j=j: -g[j]} for j in range(2)
    ]
    return minimize(
        lambda x: 0.5 * x @ q @ x + c @ x,
        x0,
        jac=lambda x: q @ x + c,
        method=gradient_projection,
        bounds=[(0.0, 2.0)] * c.size,
        constraints=cons,
        tol=1e-9,
        options={"maxiter": maxiter, "step_rule": step_rule},
    )


def _probe(step_rule: str, maxiter: int = 3000) -> list[tuple[OptimizeResult, np.ndarray, float]]:
    """The seeded probe: 30 random QPs, each solved by gradient projection and by :func:`_exact_qp`."""
    rng = np.random.default_rng(0)
    qps = [_random_qp(rng) for _ in range(30)]
    return [(_solve_qp(qp, step_rule, maxiter), *_exact_qp(*qp[:4])) for qp in qps]


def test_random_convex_qps_agree_with_an_exact_active_set_solve() -> None:
    """30 seeded random convex QPs: every run reports success (the KKT conditions at tol = 1e-9) and its
    design equals the exact active-set solution to 1e-8 (measured worst 6e-11), whatever the sign and size
    of min f."""
    runs = _probe("armijo")
    for res, x_ref, f_ref in runs:
        assert res.success, res.message
        np.testing.assert_allclose(res.x, x_ref, atol=1e-8)
        assert res.fun == pytest.approx(f_ref, abs=1e-9)
        assert np.all(res.multipliers >= 0.0) and res.kkt_residual <= 1e-9
    assert min(f for *_, f in runs) < -1.0  # minima far below 0: not the seed's min f ~ 0 setting


def test_seed_rule_never_claims_a_point_that_is_not_kkt() -> None:
    """The seed's rule (eq. 12) on the same QPs: where its assumption (min f near 0) fails it stalls as f
    crosses 0 and says so (status 2, "presumes min f near 0"), or runs out of iterations; every success it
    reports is the exact solution."""
    stalled = 0
    for res, x_ref, _ in _probe("seed", maxiter=300):
        if res.success:
            np.testing.assert_allclose(res.x, x_ref, atol=1e-8)
        else:
            assert res.status in (1, 2) and res.kkt_residual > 1e-9
            stalled += res.status == 2 and "presumes min f near 0" in res.message
    assert stalled >= 1


def test_negative_minimum_converges() -> None:
    """min ||x - p||^2 - 2.88 with p inside the box: min f = -2.88 at p, from a start with f > 0."""
    p = np.array([1.2, 0.8])
    res = gradient_projection(
        lambda x: (x - p) @ (x - p) - 2.88,
        [0.0, 0.0],
        jac=lambda x: 2.0 * (x - p),
        bounds=[(0.0, 2.0), (0.0, 2.0)],
        gtol=1e-10,
    )
    assert res.success and res.fun == pytest.approx(-2.88, abs=1e-12)
    np.testing.assert_allclose(res.x, p, atol=1e-8)
    assert res.active.size == 0 and not res.multipliers.any()


def test_seed_rule_converges_when_min_f_is_zero() -> None:
    """The seed's rule on a cost with min f = 0 at a corner of a bound and a linear constraint (its
    assumption holds): a KKT point, the same as Armijo's."""
    fun = lambda x: (x[0] - 1.0) ** 2 + (x[1] + 1.0) ** 2 - 1.0 + (x[0] + x[1] - 1.0) * 0  # noqa: E731
    jac = lambda x: np.array([2 * (x[0] - 1.0), 2 * (x[1] + 1.0)])  # noqa: E731
    con = {"type": "ineq", "fun": lambda x: x[0] - 1.0, "jac": lambda x: np.array([1.0, 0.0])}
    kw = {"bounds": [(0.0, 3.0), (0.0, 3.0)], "constraints": con, "maxiter": 500, "gtol": 1e-9, "ctol": 1e-9}
    seed = gradient_projection(fun, [2.5, 2.0], jac=jac, step_rule="seed", **kw)
    armijo = gradient_projection(fun, [2.5, 2.0], jac=jac, **kw)
    assert seed.success and armijo.success
    np.testing.assert_allclose(seed.x, [1.0, 0.0], atol=1e-8)  # f = 0 at the corner x = 1, y = 0
    np.testing.assert_allclose(armijo.x, seed.x, atol=1e-8)
    assert seed.fun == pytest.approx(0.0, abs=1e-9)


def test_no_decrease_is_not_success() -> None:
    """A cost whose gradient is wrong (it points uphill): no step reduces f, and the result says so
    (status 2) instead of claiming convergence."""
    res = gradient_projection(lambda x: x @ x, [1.0, 1.0], jac=lambda x: -2 * x, maxiter=50)
    assert not res.success and res.status == 2
    assert "KKT conditions do not hold" in res.message and res.projected_gradient_norm > 1.0


def test_kink_of_a_min_constraint_is_reached() -> None:
    """c(x) = min(c1, c2) >= 0 (two branches meeting at a kink, as the chart margin's minimum over the
    flypasts): the optimum of min (x - 2)^2 + (y - 2)^2 with c1 = 1 - x - y/2, c2 = 1 - y - x/2 is the kink
    (2/3, 2/3), where the gradient of the min is either branch's. The cut from the trial steps gives both."""
    c1 = lambda x: 1 - x[0] - 0.5 * x[1]  # noqa: E731
    c2 = lambda x: 1 - x[1] - 0.5 * x[0]  # noqa: E731
    con = {
        "type": "ineq",
        "fun": lambda x: min(c1(x), c2(x)),
        "jac": lambda x: np.array([-1.0, -0.5]) if c1(x) <= c2(x) else np.array([-0.5, -1.0]),
    }
    fun = lambda x: (x[0] - 2) ** 2 + (x[1] - 2) ** 2  # noqa: E731
    jac = lambda x: 2 * (x - 2)  # noqa: E731
    res = gradient_projection(fun, [0.1, 0.0], jac=jac, constraints=con, maxiter=500, gtol=1e-9, ctol=1e-9)
    assert res.success, res.message
    np.testing.assert_allclose(res.x, [2 / 3, 2 / 3], atol=1e-7)


KERNEL_TESTS = (
    "test_usable_as_a_scipy_minimize_method",
    "test_random_convex_qps_agree_with_an_exact_active_set_solve",
    "test_negative_minimum_converges",
    "test_kink_of_a_min_constraint_is_reached",
)


@pytest.mark.parametrize("core", ["Sandybridge", "Haswell", "Zen"])
def test_passes_under_every_openblas_kernel(core: str) -> None:
    """The key tests in a child process under OPENBLAS_CORETYPE = core (set for the child only); the corner
    case used to pass or fail by kernel."""
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "OPENBLAS_CORETYPE": core, "PYTHONPATH": str(root)}
    sel = " or ".join(KERNEL_TESTS)
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", __file__, "-k", sel],
        env=env,
        cwd=root,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stdout[-2000:]
    assert f"{len(KERNEL_TESTS)} passed" in out.stdout
