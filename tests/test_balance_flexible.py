"""Flexible-link re-judgement of balancing designs (:func:`clearance_env.balance_front.verify_flexible`): the judge
can fail (the bare slider-crank loses contact on flexible links, as in the seed) and passes a design the rigid
verification passes with a wide margin; its points are the envelope's eight corners."""

from __future__ import annotations

import json

import numpy as np
import pytest

from clearance_env.balance_front import verify_flexible
from clearance_env.robust.config import load_study
from clearance_env.robust.mechanism_file import CounterweightSpace
from studies.balance_front import CASES, ROOT


@pytest.mark.slow
def test_flexible_judge_fails_the_bare_mechanism_and_passes_a_safe_design() -> None:
    config, extras = CASES["seed"]
    study = load_study(ROOT / config)
    space = CounterweightSpace(tuple(study.counterweights) + extras)
    base = space.scenario_for(study.scenario, np.zeros(space.size))
    kw = dict(min_force_ratio=study.requirement.min_force_ratio, revolutions=2.0)
    bare = verify_flexible(base, space, np.zeros(space.size), study.envelope, **kw)  # type: ignore[arg-type]
    corners = {(p["omega"], p["clearance"], p["stiffness"]) for p in bare["points"]}
    assert len(corners) == 8 and all(len({c[i] for c in corners}) == 2 for i in range(3))
    assert bare["all_succeeded"] and not bare["passed"] and bare["loss_points"] > 0
    assert "all counterweights modelled" in bare["note"]
    # the written study's contact-safe design of least shaking force (results/balance_front_seed.json, rigid
    # worst min force ratio 0.709 over the envelope) keeps contact on flexible links too
    data = json.loads((ROOT / "results/balance_front_seed.json").read_text())
    best = data["answers"]["contact_safe_least_shaking"]
    x = np.array([best["design"][n] for n in data["names"]])
    safe = verify_flexible(base, space, x, study.envelope, **kw)  # type: ignore[arg-type]
    assert safe["passed"] and safe["loss_points"] == 0
    assert "all counterweights modelled" in safe["note"]  # its crank counterweight too
