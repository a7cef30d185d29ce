"""Floors: nominal analysis of one revolution at 3600 angles, one full h-parameter evaluation; the batched
h-parameters of 8 designs (the batched environments' call), the four-bar's at A (closed form) and at B (general
kernels) (no floors)."""

from __future__ import annotations

from clearance_env.haines.hparams import haines_parameters, haines_parameters_batch
from clearance_env.nominal import nominal_analysis
from clearance_env.params import ClearanceJoint, FourBar, Scenario, preset

from .harness import Case


def cases() -> list[Case]:
    sc = preset("paper").with_design(0.1605, -0.1177, -0.0542)
    four_a = Scenario(mechanism=FourBar(), joint=ClearanceJoint(name="A"))
    four_b = Scenario(mechanism=FourBar(), joint=ClearanceJoint(name="B"))
    batch = [sc.with_design(0.02 * k, -0.01 * k, 0.005 * k).with_omega(80.0 + 10.0 * k) for k in range(8)]
    return [
        Case(
            "nominal analysis, 1 revolution, 3600 angles",
            lambda: nominal_analysis(sc, n_angles=3600),
            floor=2e-3,
            repeat=50,
        ),
        Case(
            "h-parameters, every flypast of a revolution",
            lambda: haines_parameters(sc),
            floor=2e-3,
            repeat=50,
        ),
        Case(
            "h-parameters, four-bar at A (closed form)",
            lambda: haines_parameters(four_a),
            repeat=50,
        ),
        Case(
            "h-parameters, four-bar at B (general kernels)",
            lambda: haines_parameters(four_b),
            repeat=20,
        ),
        Case(
            "h-parameters of 8 designs, one batched call",
            lambda: haines_parameters_batch(batch),
            repeat=50,
        ),
    ]
