"""The general path's assembly of the four-bar does not depend on what its scratch arrays held before.

``nominal_sweep`` and ``new_workspace`` hand ``np.empty`` arrays to the assembly; whatever those hold (NaN and
inf included) must not reach the result. A regression test: the assembly once took its complex/real zero from the
unfilled array, so garbage NaN made the Newton fail now and then (test order dependent)."""

from __future__ import annotations

import numpy as np
import pytest

from clearance_env.mechanism.compiled import compile_mechanism
from clearance_env.mechanism.factories import four_bar_linkage
from clearance_env.mechanism.four_bar import four_bar_nominal
from clearance_env.mechanism.general import _assemble_from_guess
from clearance_env.params import FourBar


@pytest.mark.parametrize("garbage", [np.nan, np.inf, 1e300])
@pytest.mark.parametrize("dtype", [np.float64, np.complex128])
def test_assembly_ignores_the_scratch_contents(garbage: float, dtype: type) -> None:
    fb = FourBar()
    cm = compile_mechanism(four_bar_linkage(fb), ())
    n = 3 * cm.body_mass.size
    q, w, wp, res, dq = (np.full(n, garbage, dtype=dtype) for _ in range(5))
    jac = np.full((n, n), garbage, dtype=dtype)
    cs = np.full((n // 3, 2), garbage, dtype=dtype)
    piv = np.zeros(n, dtype=np.int64)
    theta = dtype(0.7)
    assert _assemble_from_guess(cm, theta, q, w, wp, res, jac, piv, dq, cs)
    # the coupler's centre of mass where the closed form puts it
    ref = four_bar_nominal(fb, (), 100.0, [0.7]).com[1].position[0]
    np.testing.assert_allclose(q[3:5].real, ref, rtol=1e-12)
