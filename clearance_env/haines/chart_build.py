"""Building Haines' chart: solve h1*(h3, h2) with every root on a grid, in parallel over grid points.

Each point is one robust outermost-root search of :func:`clearance_env.haines.flypast.h1_threshold`; the points
are independent, so the build is a sweep over the grid (:func:`build_chart`), returning
:class:`clearance_env.haines.chart_data.ChartData` with the solver settings and a build record in its metadata.
``clearance-env chart build`` writes the result (``--shipped`` rebuilds the package's own chart).
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .chart_data import CHART_FORMAT, ChartData, default_grid
from .flypast import FlypastSettings, ThresholdSettings, h1_threshold, min_normal_force

__all__ = ["build_chart", "chart_point", "settings_from_dict"]

FloatArray = NDArray[np.float64]


def _warm_up() -> None:
    min_normal_force(1.0, 0.0, 0.5)  # load the compiled kernel (numba cache) once per worker


def settings_from_dict(d: dict[str, Any]) -> ThresholdSettings:
    """The inverse of ``ThresholdSettings.as_dict`` (tasks carry their settings, so a resume cannot mix them)."""
    return ThresholdSettings(
        **{k: v for k, v in d.items() if k != "flypast"}, flypast=FlypastSettings(**d["flypast"])
    )


def chart_point(task: dict[str, Any]) -> dict[str, Any]:
    """One chart node as a sweep task: ``{"h3", "h2", "settings"}`` -> its threshold row (every root)."""
    r = h1_threshold(task["h3"], task["h2"], settings_from_dict(task["settings"]), all_roots=True)
    return {
        "h3": r.h3,
        "h2": r.h2,
        "h1_threshold": r.h1_threshold,
        "roots": list(r.roots),
        "n_runs": r.n_runs,
        "success": r.success,
        "message": r.message,
    }


def build_chart(
    h3: ArrayLike | None = None,
    h2: ArrayLike | None = None,
    settings: ThresholdSettings | None = None,
    *,
    executor: str | Any = "process",
    workers: int | None = None,
    address: str | None = None,
    chunk_size: int | None = None,
    checkpoint: str | os.PathLike[str] | None = None,
    progress: bool = True,
    retries: int = 2,
) -> ChartData:
    """Solve h1*(h3, h2) with every root on the grid, in parallel over grid points.

    Parameters
    ----------
    h3, h2 : array_like, optional
        The grid (default :func:`clearance_env.haines.chart_data.default_grid`).
    settings : ThresholdSettings, optional
        Search settings (recorded in the metadata).
    executor, workers, address, chunk_size, retries
        Where the points are solved (:func:`clearance_env.sweep.run_sweep`: ``"local"``, ``"process"``
        (default, ``workers`` processes), ``"ray"``); the thresholds do not depend on it.
    checkpoint : path, optional
        JSONL file of solved points: written as they finish, resumed after an interruption.
    progress : bool
        A tqdm bar on stderr.

    Returns
    -------
    ChartData
    """
    from .._version import __version__
    from ..sweep import run_sweep
    from .surface import SurfaceSettings

    g3, g2 = default_grid()
    h3v = g3 if h3 is None else np.asarray(h3, dtype=float)
    h2v = g2 if h2 is None else np.asarray(h2, dtype=float)
    st = settings or ThresholdSettings()
    tasks = [{"h3": float(a), "h2": float(b), "settings": st.as_dict()} for a in h3v for b in h2v]
    t0 = time.perf_counter()
    rows = run_sweep(
        chart_point,
        tasks,
        executor=executor,
        workers=None if executor == "local" else workers,
        address=address,
        chunk_size=chunk_size,
        out=checkpoint,
        progress=progress,
        desc="chart",
        retries=retries,
        initializer=_warm_up,
    )
    wall = time.perf_counter() - t0
    k, j = h3v.size, h2v.size
    thr = np.array([r["h1_threshold"] for r in rows], dtype=float).reshape(k, j)
    roots = np.full((k, j, max(1, max(len(r["roots"]) for r in rows))), np.nan)
    for idx, r in enumerate(rows):
        roots[divmod(idx, j)][: len(r["roots"])] = r["roots"]
    runs = np.array([r["n_runs"] for r in rows], dtype=np.int64).reshape(k, j)
    failures = [{"h3": r["h3"], "h2": r["h2"], "message": r["message"]} for r in rows if not r["success"]]
    import numba
    import scipy

    n_roots = np.sum(np.isfinite(roots), axis=2)
    name = executor if isinstance(executor, str) else type(executor).__name__
    meta = {
        "format": CHART_FORMAT,
        "package_version": __version__,
        "libraries": {"numpy": np.__version__, "scipy": scipy.__version__, "numba": numba.__version__},
        "grid": {"h3": _describe(h3v), "h2_deg": _describe(h2v), "points": len(tasks)},
        "solver": {
            "threshold": st.as_dict(),
            "all_roots": True,
            "h1_threshold": "outermost root in h1 of min N over the flypast",
        },
        "surface_defaults": SurfaceSettings().as_dict(),
        "build": {"wall_seconds": round(wall, 3), "executor": name, "workers": workers or os.cpu_count()},
        "summary": {
            "h1_threshold_h3_0": [float(np.nanmin(thr[0])), float(np.nanmax(thr[0]))],
            "points_with_several_roots": int(np.sum(n_roots > 1)),
            "median_runs_per_point": float(np.median(runs)),
        },
        "failures": failures,
    }
    return ChartData(h3v, h2v, thr, roots, runs, meta)


def _describe(v: FloatArray) -> dict[str, float | int]:
    d = np.diff(v)
    uniform = bool(v.size > 1 and np.allclose(d, d[0]))
    return {
        "n": int(v.size),
        "min": float(v[0]),
        "max": float(v[-1]),
        "step": float(d[0]) if uniform else -1.0,
    }
