"""Machinery shared by the clearance simulators: run grid, contact statistics, result type, status codes,
event location and the simulator registry.

* :mod:`.grid`: times of a run (revolutions, steady window, output samples, transition log buffers).
* :mod:`.statistics`: the compiled statistics accumulator and :class:`ContactStatistics`.
* :mod:`.result`: :class:`SimulationResult`, shaped like SciPy's ``OdeResult`` (derived arrays may be deferred).
* :mod:`.status`: integrator status codes and their messages.
* :mod:`.rootfind`: the Illinois (modified regula falsi) rule used by every event locator.
* :mod:`.registry`: the simulators by fidelity name (``"rigid"``, ``"flexible"``).
* :mod:`.threads`: how many numba threads a batch of runs uses (free cores; serial when it measures faster).
"""

from .grid import RunGrid, run_grid
from .registry import SIMULATORS, Simulator, get_simulator, simulator_names
from .result import SimulationResult
from .statistics import ContactStatistics, statistics_from_trace
from .status import status_message

__all__ = [
    "SIMULATORS",
    "ContactStatistics",
    "RunGrid",
    "SimulationResult",
    "Simulator",
    "get_simulator",
    "run_grid",
    "simulator_names",
    "statistics_from_trace",
    "status_message",
]
