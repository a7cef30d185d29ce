r"""Haines' chart data: the solved thresholds h1*(h3, h2) on a grid, their file format and the shipped chart.

``h1*(h3, h2)`` from :func:`clearance_env.haines.flypast.h1_threshold` (every root; the outermost is the
threshold) on a rectangular grid of ``h3 = eps`` and ``h2`` [deg], periodic in ``h2``
(:mod:`clearance_env.haines.chart_build` solves it). The package ships the default grid
(:func:`default_grid`) as ``clearance_env/data/chart.npz``, with its metadata (grid, solver settings, build
record, package version, SHA-256 of the arrays) embedded and repeated in ``chart.json`` beside it.

Loading checks the file: a missing file raises FileNotFoundError naming the path and the command that builds one;
an unreadable, truncated or corrupt file, missing entries, a wrong format, data that do not match their checksum,
or implausible values (non-positive thresholds, ``h1*(eps = 0) != 0.3187``) raise ValueError naming the file.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import zipfile
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._io import atomic_outputs

__all__ = [
    "CHART_FORMAT",
    "H1_THRESHOLD_EPS0",
    "ChartData",
    "array_checksum",
    "default_grid",
    "load_chart",
    "shipped_chart",
    "shipped_chart_path",
]

FloatArray = NDArray[np.float64]
CHART_FORMAT = 2
"""Version of the chart file layout (2: SHA-256 of the arrays in the metadata)."""
H1_THRESHOLD_EPS0 = 0.3187
"""h1* at eps = 0 (isotropic generalized inertia), the same for every h2 [-]."""
_CHART_FILE = ("data", "chart.npz")
_ARRAYS = ("h3", "h2", "h1_threshold", "roots", "n_runs")


def default_grid() -> tuple[FloatArray, FloatArray]:
    """h3 = 0, 0.025, ..., 0.95 and h2 = -180, -175, ..., 175 deg (the shipped chart)."""
    return np.round(np.arange(0.0, 0.95 + 1e-9, 0.025), 6), np.arange(-180.0, 180.0, 5.0)


def array_checksum(arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 over the named arrays (name, dtype, shape and bytes, in sorted name order)."""
    digest = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        digest.update(f"{name}:{a.dtype.str}:{a.shape};".encode())
        digest.update(a.tobytes())
    return digest.hexdigest()


@dataclass(frozen=True)
class ChartData:
    """Solved thresholds on a (h3, h2) grid."""

    h3: FloatArray
    """(K,) eps nodes, ascending, in [0, 1)."""
    h2: FloatArray
    """(J,) h2 nodes [deg], uniform over one period [-180, 180)."""
    h1_threshold: FloatArray
    """(K, J) outermost root h1* [-] (NaN where the search failed)."""
    roots: FloatArray
    """(K, J, R) every root resolved by the scan, ascending, NaN-padded."""
    n_runs: NDArray[np.int64]
    """(K, J) flypast runs per threshold."""
    metadata: dict[str, Any] = field(default_factory=dict)
    """Package version, grid, solver settings, build wall time."""

    def __post_init__(self) -> None:
        k, j = self.h3.size, self.h2.size
        if self.h1_threshold.shape != (k, j):
            raise ValueError(f"h1_threshold has shape {self.h1_threshold.shape}, expected {(k, j)}")
        if self.roots.ndim != 3 or self.roots.shape[:2] != (k, j):
            raise ValueError(f"roots has shape {self.roots.shape}, expected ({k}, {j}, R)")
        if k < 2 or np.any(np.diff(self.h3) <= 0.0) or self.h3[0] < 0.0 or self.h3[-1] >= 1.0:
            raise ValueError("h3 nodes must be at least two, ascending, in [0, 1)")
        step = 360.0 / j
        if not np.allclose(np.diff(self.h2), step) or not math.isclose(self.h2[0], -180.0):
            raise ValueError("h2 nodes must be uniform over [-180, 180) deg, starting at -180")

    @property
    def n_roots(self) -> NDArray[np.int64]:
        """(K, J) number of roots resolved at each node (> 1: min N has several roots in h1)."""
        return np.sum(np.isfinite(self.roots), axis=2)

    @property
    def running_max(self) -> FloatArray:
        """G = max over eps' <= eps of h1*(eps', h2), (K, J)."""
        return np.maximum.accumulate(self.h1_threshold, axis=0)

    def arrays(self) -> dict[str, np.ndarray]:
        """The data arrays by name, in the order they are stored and checksummed."""
        return {
            "h3": self.h3,
            "h2": self.h2,
            "h1_threshold": self.h1_threshold,
            "roots": self.roots,
            "n_runs": self.n_runs,
        }

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write ``path`` (.npz, metadata and checksum embedded) and its metadata beside it as ``.json``.

        Both files are written to temporary names and renamed at the end, so an interrupted or failed write
        never leaves a half-written chart behind. The parent directory must exist.
        """
        p = Path(path)
        meta = dict(self.metadata, sha256=array_checksum(self.arrays()))
        text = json.dumps(meta, indent=1, sort_keys=True)
        with atomic_outputs(p, p.with_suffix(".json")) as (tmp, tmp_json):
            with open(tmp, "wb") as fh:
                np.savez_compressed(fh, **self.arrays(), metadata=np.array(text))
            tmp_json.write_text(text + "\n")
        return p

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> ChartData:
        """Read a chart file, checking its structure, checksum and values (ValueError naming the file)."""
        p = Path(path)
        if p.is_file() and not zipfile.is_zipfile(p):
            with p.open("rb") as fh:
                damaged_archive = fh.read(4) == b"PK\x03\x04"  # a zip's start without its directory
            if damaged_archive:
                raise ValueError(
                    f"chart file {p} is unreadable or corrupt (a truncated or damaged .npz archive)"
                )
            raise ValueError(
                f"{p}: not a chart file (a chart is the .npz archive `clearance-env chart build` writes)"
            )
        try:
            with np.load(p, allow_pickle=False) as z:
                if {"pi", "zeta", "h1_rigid"} <= set(z.files):
                    raise _CompliantChartGiven
                missing = sorted({*_ARRAYS, "metadata"} - set(z.files))
                if missing:
                    raise ValueError(f"missing entries {missing}")
                meta = json.loads(str(z["metadata"]))
                data = {name: np.asarray(z[name]) for name in _ARRAYS}
        except FileNotFoundError:
            raise
        except _CompliantChartGiven:
            raise ValueError(
                f"{p} is a compliant chart (h1*(h3, h2; Pi, zeta) of Kelvin-Voigt contact), not the rigid chart; "
                "read it with clearance_env.haines.compliant_chart.load_compliant_chart, or draw one of its "
                "(Pi, zeta) layers with `clearance-env chart plot --chart FILE --pi P --zeta Z`"
            ) from None
        except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, json.JSONDecodeError) as exc:
            raise ValueError(
                f"chart file {p} is unreadable or corrupt ({type(exc).__name__}: {exc})"
            ) from None
        if not isinstance(meta, dict) or meta.get("format") != CHART_FORMAT:
            fmt = meta.get("format") if isinstance(meta, dict) else None
            raise ValueError(f"chart file {p}: format {fmt!r}, expected {CHART_FORMAT}; rebuild it")
        if meta.get("sha256") != array_checksum(data):
            raise ValueError(
                f"chart file {p}: the data do not match their checksum (corrupt file); rebuild it"
            )
        try:
            chart = cls(
                h3=data["h3"].astype(float),
                h2=data["h2"].astype(float),
                h1_threshold=data["h1_threshold"].astype(float),
                roots=data["roots"].astype(float),
                n_runs=data["n_runs"].astype(np.int64),
                metadata=meta,
            )
        except ValueError as exc:
            raise ValueError(f"chart file {p}: {exc}") from None
        chart.check_values(str(p))
        return chart

    def check_values(self, name: str = "chart") -> None:
        """Sanity of the thresholds: finite where solved, positive, and h1*(eps = 0) = 0.3187 (ValueError)."""
        thr = self.h1_threshold
        solved = np.isfinite(thr)
        if not solved.any() or np.any(thr[solved] <= 0.0):
            raise ValueError(f"{name}: thresholds must be positive numbers; rebuild the chart")
        if self.h3[0] == 0.0 and solved[0].all() and not np.allclose(thr[0], H1_THRESHOLD_EPS0, atol=1e-3):
            raise ValueError(
                f"{name}: h1*(h3 = 0) = {np.nanmin(thr[0]):.4g}..{np.nanmax(thr[0]):.4g}, expected "
                f"{H1_THRESHOLD_EPS0} for every h2 (isotropic inertia); rebuild the chart"
            )


def shipped_chart_path() -> Path:
    """Path of the chart shipped with the package."""
    return Path(str(resources.files("clearance_env").joinpath(*_CHART_FILE)))


class _CompliantChartGiven(Exception):
    """Raised inside :meth:`ChartData.load` when the file is a compliant chart."""


def load_chart(path: str | os.PathLike[str] | None = None) -> ChartData:
    """The chart at ``path`` (default: the shipped one), checked (module docstring)."""
    p = shipped_chart_path() if path is None else Path(path)
    if not p.exists():
        raise FileNotFoundError(
            f"no chart file at {p}; build one with `clearance-env chart build --out {p.name}`"
            + (" (the shipped chart: `clearance-env chart build --shipped`)" if path is None else "")
        )
    return ChartData.load(p)


@lru_cache(maxsize=1)
def shipped_chart() -> ChartData:
    """The shipped chart, loaded and checked once per process (immutable)."""
    return load_chart()
