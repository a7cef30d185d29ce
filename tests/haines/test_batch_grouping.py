"""The batched flypast search's grouping and its one-design path.

``haines_parameters_batch`` groups designs by :func:`clearance_env.haines.search.structure_key`, which the
slider-crank at A takes from its bare mechanism (computed once per mechanism): it must equal the key of the
design compiled in full, or designs would be stacked with the wrong structure. A group of one design skips the
stack and calls the single-design kernel: it must give what :func:`haines_parameters` gives, bit for bit.
"""

from __future__ import annotations

import numpy as np

from clearance_env.haines._mechanism import scenario_mechanism_and_key
from clearance_env.haines.hparams import haines_parameters, haines_parameters_batch
from clearance_env.haines.search import structure_key
from clearance_env.mechanism.compiled import compile_mechanism
from clearance_env.params import ClearanceJoint, FourBar, Scenario, SliderCrank, preset


def test_structure_key_of_the_fast_path_is_that_of_the_full_compilation() -> None:
    rng = np.random.default_rng(7)
    for mech in (preset("paper").mechanism, SliderCrank(offset=-0.02, crank_length=0.04, slider_mass=0.2)):
        for _ in range(10):
            sc = Scenario(mechanism=mech).with_design(
                rng.uniform(0, 0.3), rng.uniform(-0.2, 0.2), rng.uniform(-0.1, 0.1)
            )
            _cm, key = scenario_mechanism_and_key(sc)
            assert key == structure_key(compile_mechanism(sc.mechanism, sc.counterweights, "A"))
    sc = Scenario(mechanism=FourBar(), joint=ClearanceJoint(name="B"))
    cm, key = scenario_mechanism_and_key(sc)
    assert key == structure_key(cm)


def test_a_batch_of_one_design_is_the_single_call_bit_for_bit() -> None:
    base = preset("paper")
    for sc in (base, base.with_design(0.12, -0.05, 0.03).with_omega(140.0)):
        (hb,) = haines_parameters_batch([sc])
        hs = haines_parameters(sc)
        assert hb.critical == hs.critical
        assert [f.as_dict() for f in hb.flypasts] == [f.as_dict() for f in hs.flypasts]
