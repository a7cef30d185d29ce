"""What docs/baselines.md says is reproducible across machines: the chart methods' designs and the rigid
and flexible simulations under two BLAS kernels and thread counts (environment set for the child processes
only)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]

CHILD = """
import json, sys
import numpy as np
from baselines.compare import PHYSICAL_MARGIN, X0
from baselines.methods import chart_gradient_projection, chart_slsqp
from clearance_env.design import CounterweightProblem
from clearance_env.params import preset
out = {}
cases = (("A0", "seed", 0.0, "seed"), ("B", "mass-and-inertia", PHYSICAL_MARGIN, "physical"))
for name, objective, margin, kind in cases:
    for method in (chart_gradient_projection, chart_slsqp):
        p = CounterweightProblem(preset("paper"), objective=objective, fidelity="rigid")
        r = method(p, X0, margin=margin, kind=kind)
        out[f"{name} {method.__name__}"] = {"x": [v.hex() for v in r.x], "fun": float(r.fun).hex(),
                                          "nfev_chart": int(r.nfev_chart)}
from clearance_env.flexible import simulate_flexible
from clearance_env.rigid import simulate_rigid
sc = preset("paper").with_design(0.1605, -0.1177, -0.0542)
for name, simulate in (("rigid", simulate_rigid), ("flexible", simulate_flexible)):
    st = simulate(sc).statistics
    out[name] = [float(st.min_contact_force).hex(), float(st.max_contact_force).hex(), st.loss_events_per_rev]
json.dump(out, sys.stdout)
"""


def _run(core: str, threads: int) -> dict[str, dict]:
    env = {
        **os.environ,
        "PYTHONPATH": str(ROOT),
        "OPENBLAS_CORETYPE": core,
        "OPENBLAS_NUM_THREADS": str(threads),
        "OMP_NUM_THREADS": str(threads),
    }
    out = subprocess.run(
        [sys.executable, "-c", CHILD], env=env, cwd=ROOT, capture_output=True, text=True, timeout=600
    )
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout)


@pytest.mark.slow
def test_chart_designs_across_blas_kernels_and_threads() -> None:
    """Gradient projection (BLAS-free linear algebra, chart gradients without BLAS): the same bits under
    OpenBLAS Sandybridge with 2 threads and Haswell with 1 thread. SLSQP (SciPy's, BLAS inside): the same
    design to 1e-6 of the box width and the same objective to 1e-8 relative; its evaluation counts may
    differ (measured 205-212 at M = 1.0), so they are not compared."""
    a, b = _run("Sandybridge", 2), _run("Haswell", 1)
    assert a.keys() == b.keys()
    assert a["rigid"] == b["rigid"]  # compiled, no BLAS: the same bits
    # flexible links: LAPACK solves inside the compiled integrator (measured 1e-13 relative)
    fa, fb = (np.array([float.fromhex(v) for v in r["flexible"][:2]]) for r in (a, b))
    np.testing.assert_allclose(fa, fb, rtol=1e-9)
    assert a["flexible"][2] == b["flexible"][2]
    widths = np.array([0.3, 0.4, 0.2])
    for key in (k for k in a if "chart_" in k):
        if "gradient_projection" in key:
            assert a[key] == b[key], key
        else:
            xa, xb = (np.array([float.fromhex(v) for v in r[key]["x"]]) for r in (a, b))
            assert np.all(np.abs(xa - xb) <= 1e-6 * widths), key
            fa, fb = (float.fromhex(r[key]["fun"]) for r in (a, b))
            assert fa == pytest.approx(fb, rel=1e-8), key
