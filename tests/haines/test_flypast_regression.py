"""The slider-crank's flypast tables are unchanged to the last bit by the mechanism dispatch of the search.

Reference: ``tests/haines/data/flypast_tables.json``, recorded by ``tests/haines/record_flypast_regression.py``
from the commit named in the file (the last one before the search took a compiled mechanism).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from clearance_env.haines.flypast_simulation import quasi_static_state
from clearance_env.haines.hparams import haines_parameters, haines_parameters_batch

from .record_flypast_regression import PATH, cases, flypast_values

REFERENCE = json.loads(PATH.read_text())
CASES = cases()


def _bits(values: list[str]) -> np.ndarray:
    return np.array([float.fromhex(v) for v in values])


def test_reference_is_from_the_stated_commit() -> None:
    assert REFERENCE["source_commit"] == "6af1841"
    assert set(REFERENCE["cases"]) == set(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_single_search_is_bit_identical(name: str) -> None:
    ref = REFERENCE["cases"][name]
    ha = haines_parameters(CASES[name])
    assert ha.critical == ref["critical"] and ha.joint == "A"
    assert len(ha.flypasts) == len(ref["single"])
    for fp, row in zip(ha.flypasts, ref["single"], strict=True):
        np.testing.assert_array_equal(np.array(flypast_values(fp)), _bits(row))


def test_batched_search_is_bit_identical() -> None:
    batch = haines_parameters_batch(list(CASES.values()))
    for name, ha in zip(CASES, batch, strict=True):
        rows = REFERENCE["cases"][name]["batch"]
        assert len(ha.flypasts) == len(rows)
        for fp, row in zip(ha.flypasts, rows, strict=True):
            np.testing.assert_array_equal(np.array(flypast_values(fp)), _bits(row))


@pytest.mark.parametrize("name", ["original", "margin-1.4"])
def test_quasi_static_start_is_bit_identical(name: str) -> None:
    ref = REFERENCE["cases"][name]
    state = quasi_static_state(CASES[name], float.fromhex(ref["quasi_static_t"]))
    np.testing.assert_array_equal(np.asarray(state), _bits(ref["quasi_static_state"]))
