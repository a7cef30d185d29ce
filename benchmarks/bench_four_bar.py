"""Floor: the four-bar's closed-form nominal analysis (reactions at O2, A, B, O4, torque, shaking) at 3600 angles."""

from __future__ import annotations

import numpy as np

from clearance_env.mechanism.four_bar import four_bar_nominal
from clearance_env.params import Counterweight, FourBar

from .harness import Case


def cases() -> list[Case]:
    fourbar = FourBar()  # the four-bar of examples/four_bar.toml
    weights = (Counterweight(0.1, -0.05, 0.01),)
    theta = np.linspace(0.0, 2.0 * np.pi, 3600, endpoint=False)
    return [
        Case(
            "four-bar nominal analysis (closed form), 1 revolution, 3600 angles",
            lambda: four_bar_nominal(fourbar, weights, 100.0, theta),
            floor=20e-3,
            repeat=50,
        ),
    ]
