r"""Compliant chart: h1*(h3, h2; Pi, zeta) of the Kelvin-Voigt flypast, tabulated, interpolated, shipped.

Data. :func:`clearance_env.haines.compliant.h1_threshold_compliant` (law "kv", outermost root) on the
grid ``h3 x h2 x zeta x Pi`` (:func:`default_compliant_grid`), plus the rigid limit ``Pi = inf`` taken
from the shipped rigid chart (:mod:`clearance_env.haines.chart_data`, its solved outermost roots at the same
``(h3, h2)`` nodes). :func:`build_compliant_chart` solves the grid through
:func:`clearance_env.sweep.run_sweep` (local processes by default; a JSONL checkpoint makes it
resumable; the result does not depend on the number of workers). The package ships the default grid as
``clearance_env/data/compliant_chart.npz`` with its metadata (grid, solver settings, sha256 of every
array, build time) also in ``compliant_chart.json``.

Surface. ``h1*(h3, h2, Pi, zeta)`` is interpolated multilinearly in ``(h3, h2, x = ln Pi, zeta)``
(``h2`` periodic) on the solved nodes, with analytic derivatives of the interpolant: in a cell with
local coordinates ``t_i in [0, 1]`` and corner values ``H_c``, ``H = sum_c H_c prod_i w_i(c_i)``,
``w(0) = 1 - t``, ``w(1) = t``, ``dH/dq_i = (sum_c H_c dw_i/dt_i prod_{j != i} w_j) / dq_i``
(``dH/dPi = dH/dx / Pi``). Above the largest solved ``Pi_max`` the threshold tends to the rigid one as
``Pi^-2`` (measured, see the tests): ``H(Pi) = H_rig + (H(Pi_max) - H_rig) (Pi_max / Pi)^2``, with
``dH/dPi = -2 (H(Pi_max) - H_rig) Pi_max^2 / Pi^3``. Below ``Pi_min`` and outside the ``h3`` and
``zeta`` ranges the surface raises ``ValueError`` (no extrapolation).

Conservative surface. The compliant threshold is not smooth in its parameters: loss islands appear and
disappear with ``Pi`` and ``zeta`` (the contact mode resonating with the swing of the journal), so the
outermost root jumps. ``conservative=True`` (the default) replaces every node value by the maximum over
all cells that contain the node (the node and its neighbours, the rigid layer counting as the next
``Pi`` node). The multilinear interpolant in a cell is a convex combination of its (dilated) corners,
each at least the largest solved corner of that cell, so the surface is at least the largest of the
solved corners of the cell it is evaluated in. A threshold that rises between nodes above all of them
(a loss island born between nodes) is not covered by this: the interpolation-error study
(:func:`interpolation_error_study`) solves the threshold at cell mid-points and reports how often and
by how much the surface is below it (unconservative), and the price paid elsewhere.

Measured on the shipped grid (``python -m studies.compliant_interpolation``, 360 thresholds solved at
random mid-points: 60 each midway in h3, h2, zeta, Pi, in all four, and at Pi = 600, 1050): the raw
surface has relative errors ``h1*_surface / h1*_solved - 1`` of -8 % / 0 % / +17 % (5th / 50th / 95th
percentile; extremes -54 % and +308 %) and is below the solved threshold at 49 % of the points, by up to
+119 % in physical margin (the worst in h2, then h3; in zeta at most 3.9 %; beyond Pi_max at most
0.014 %: the Pi^-2 tail is accurate). The conservative surface is below the solved threshold at none of
the 360 points; its price is +16 % / +53 % / +274 % in h1* (5th / 50th / 95th percentile). The compliant
threshold is rough at this resolution (loss islands that open and close with every parameter): use the
raw surface for estimates, the conservative one for guarantees, and the solver for decisions near a
margin of zero.

Margins. ``physical_margin = h1 / h1*_surface - 1`` (the compliant counterpart of the rigid chart's
physical margin); contact loss is predicted iff ``physical_margin < 0``
(:func:`place_on_compliant_chart` for a flypast of the mechanism).

Other laws. The table is for "kv". "kv-eq32" has no rigid limit (its tangential damper grows with Pi)
and is not mapped. "ln" is not mapped either: linearized at the static load ``|r| = h1`` it has
``Pi_eq^2 = n Pi^(2/n) h1^((n-1)/n)`` and ``2 zeta_eq Pi_eq = beta h1 / v_imp``, which depends on the
impact speed the contact was entered with (history; ``zeta_eq`` ~ 6 at the simulator's 1e-4 m/s floor),
and at the reference scenario's critical flypast the equivalent-KV threshold is off by -3 % to +30 %
over impact speeds 1e-4 to 3e-2 m/s (``python -m studies.ln_equivalence``): solve LN flypasts with
:func:`clearance_env.haines.compliant.h1_threshold_compliant` directly.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .compliant import (
    CompliantContact,
    CompliantSettings,
    CompliantThresholdSettings,
    FlypastScales,
    h1_threshold_compliant,
)

if TYPE_CHECKING:
    from ..contact import ResolvedContact

__all__ = [
    "COMPLIANT_CHART_FORMAT",
    "CompliantChartData",
    "CompliantPlacement",
    "CompliantSurface",
    "InterpolationStudy",
    "build_compliant_chart",
    "compliant_surface",
    "default_compliant_grid",
    "interpolation_error_study",
    "load_compliant_chart",
    "place_on_compliant_chart",
    "shipped_compliant_chart_path",
    "shipped_compliant_surface",
    "solve_compliant_task",
]

FloatArray = NDArray[np.float64]
COMPLIANT_CHART_FORMAT = 1
_CHART_FILE = ("data", "compliant_chart.npz")
_ARRAYS = ("h3", "h2", "pi", "zeta", "h1_threshold", "h1_rigid", "n_runs")
RIGID_RATE = 2.0
"""Exponent p of the approach to the rigid limit above Pi_max: H - H_rig ~ Pi^-p."""


def default_compliant_grid() -> dict[str, FloatArray]:
    """The shipped grid: h3 (10), h2 every 15 deg (24), zeta (5), Pi log-spaced 2..300 (10)."""
    return {
        "h3": np.array([0.0, 0.15, 0.3, 0.45, 0.6, 0.7, 0.8, 0.875, 0.925, 0.95]),
        "h2": np.arange(-180.0, 180.0, 15.0),
        "zeta": np.array([0.0, 0.05, 0.1, 0.2, 0.3]),
        "pi": np.round(np.geomspace(2.0, 300.0, 10), 6),
    }


# ---------------------------------------------------------------------------------------------------
# solving one node (a sweep task)


def _settings_from_dict(d: dict[str, Any]) -> CompliantThresholdSettings:
    d = dict(d)
    fly = CompliantSettings(**d.pop("flypast"))
    scan = d.pop("scan_flypast")
    return CompliantThresholdSettings(
        flypast=fly, scan_flypast=None if scan is None else CompliantSettings(**scan), **d
    )


def solve_compliant_task(task: dict[str, Any]) -> dict[str, Any]:
    """One chart node: ``task = {"h3", "h2", "pi", "zeta", "settings"}`` -> a JSON row (sweep function)."""
    st = _settings_from_dict(task["settings"])
    ct = CompliantContact(pi=float(task["pi"]), zeta=float(task["zeta"]), law="kv")
    t0 = time.perf_counter()
    th = h1_threshold_compliant(
        float(task["h3"]), float(task["h2"]), ct, st, rigid_tail=False
    )  # direct: a table
    return {
        "h1_threshold": th.h1_threshold if th.success else None,
        "kept_down_to": None if math.isnan(th.kept_down_to) else th.kept_down_to,
        "roots": list(th.roots),
        "n_runs": th.n_runs,
        "success": th.success,
        "message": th.message,
        "seconds": round(time.perf_counter() - t0, 4),
    }


def _node_value(row: dict[str, Any]) -> float:
    """The node's threshold; where no root exists above the scan's bottom (contact kept at every scan
    point: soft, damped contact at high h3), the lowest kept scan point, an upper bound of any root, so
    the table stays conservative there."""
    if row["h1_threshold"] is not None:
        return float(row["h1_threshold"])
    if row.get("kept_down_to") is not None:
        return float(row["kept_down_to"])
    return math.nan


def _tasks(grid: dict[str, FloatArray], st: CompliantThresholdSettings) -> list[dict[str, Any]]:
    sd = st.as_dict()
    return [
        {"h3": float(a), "h2": float(b), "zeta": float(z), "pi": float(p), "settings": sd}
        for a in grid["h3"]
        for b in grid["h2"]
        for z in grid["zeta"]
        for p in grid["pi"]
    ]


# ---------------------------------------------------------------------------------------------------
# chart data


def _sha256(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()


@dataclass(frozen=True)
class CompliantChartData:
    """Solved compliant thresholds on an (h3, h2, zeta, Pi) grid plus the rigid limit."""

    h3: FloatArray
    """(K,) ascending, in [0, 1)."""
    h2: FloatArray
    """(J,) uniform over [-180, 180) [deg]."""
    zeta: FloatArray
    """(Z,) ascending, >= 0."""
    pi: FloatArray
    """(P,) ascending, > 0."""
    h1_threshold: FloatArray
    """(K, J, Z, P) outermost root h1* [-] (NaN where the search failed; where contact is kept at every
    scan point, the lowest of them: metadata "no_root_nodes")."""
    h1_rigid: FloatArray
    """(K, J) rigid-limit outermost root (the shipped rigid chart at these nodes)."""
    n_runs: NDArray[np.int64]
    """(K, J, Z, P) flypast runs per threshold."""
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        k, j, z, p = self.h3.size, self.h2.size, self.zeta.size, self.pi.size
        if self.h1_threshold.shape != (k, j, z, p):
            raise ValueError(f"h1_threshold has shape {self.h1_threshold.shape}, expected {(k, j, z, p)}")
        if self.h1_rigid.shape != (k, j):
            raise ValueError(f"h1_rigid has shape {self.h1_rigid.shape}, expected {(k, j)}")
        for name in ("h3", "zeta", "pi"):
            v = getattr(self, name)
            if v.size < 2 or np.any(np.diff(v) <= 0.0):
                raise ValueError(f"{name} nodes must be at least two and ascending")
        if self.h3[0] < 0.0 or self.h3[-1] >= 1.0 or self.zeta[0] < 0.0 or self.pi[0] <= 0.0:
            raise ValueError("h3 nodes must lie in [0, 1), zeta nodes >= 0, Pi nodes > 0")
        if not np.allclose(np.diff(self.h2), 360.0 / j) or not math.isclose(self.h2[0], -180.0):
            raise ValueError("h2 nodes must be uniform over [-180, 180) deg, starting at -180")

    def arrays(self) -> dict[str, np.ndarray]:
        return {name: getattr(self, name) for name in _ARRAYS}

    def checksums(self) -> dict[str, str]:
        """sha256 of every array's bytes (the content check of the shipped file)."""
        return {name: _sha256(a) for name, a in self.arrays().items()}

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write ``path`` (.npz, metadata with checksums embedded) and the metadata beside it as .json."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        meta = {**self.metadata, "format": COMPLIANT_CHART_FORMAT, "sha256": self.checksums()}
        text = json.dumps(meta, indent=1, sort_keys=True)
        np.savez_compressed(p, **self.arrays(), metadata=np.array(text))
        p.with_suffix(".json").write_text(text + "\n")
        return p

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> CompliantChartData:
        """Read and content-check a chart written by :meth:`save` (ValueError naming the file if corrupt)."""
        p = Path(path)
        try:
            with np.load(p, allow_pickle=False) as z:
                meta = json.loads(str(z["metadata"]))
                arrays = {name: np.asarray(z[name]) for name in _ARRAYS}
        except (OSError, KeyError, ValueError, json.JSONDecodeError) as exc:
            raise ValueError(f"{p}: not a readable compliant chart ({exc})") from exc
        if meta.get("format") != COMPLIANT_CHART_FORMAT:
            raise ValueError(
                f"{p}: compliant chart format {meta.get('format')!r}, expected {COMPLIANT_CHART_FORMAT}"
            )
        sums = meta.get("sha256", {})
        for name, a in arrays.items():
            if sums.get(name) != _sha256(a):
                raise ValueError(
                    f"{p}: array {name!r} does not match its sha256 in the metadata (corrupt file)"
                )
        return cls(
            h3=arrays["h3"].astype(float),
            h2=arrays["h2"].astype(float),
            zeta=arrays["zeta"].astype(float),
            pi=arrays["pi"].astype(float),
            h1_threshold=arrays["h1_threshold"].astype(float),
            h1_rigid=arrays["h1_rigid"].astype(float),
            n_runs=arrays["n_runs"].astype(np.int64),
            metadata=meta,
        )


def _rigid_at(h3: FloatArray, h2: FloatArray) -> FloatArray:
    """Outermost rigid roots at (h3, h2) nodes from the shipped rigid chart (nodes must be chart nodes)."""
    from .chart_data import load_chart

    ch = load_chart()
    out = np.empty((h3.size, h2.size))
    for a, x in enumerate(h3):
        ia = np.flatnonzero(np.isclose(ch.h3, x, atol=1e-9))
        if ia.size != 1:
            raise ValueError(f"h3 = {x} is not a node of the shipped rigid chart (step 0.025)")
        for b, y in enumerate(h2):
            ib = np.flatnonzero(np.isclose(ch.h2, y, atol=1e-9))
            if ib.size != 1:
                raise ValueError(f"h2 = {y} is not a node of the shipped rigid chart (step 5 deg)")
            out[a, b] = ch.h1_threshold[ia[0], ib[0]]
    return out


def build_compliant_chart(
    h3: ArrayLike | None = None,
    h2: ArrayLike | None = None,
    pi: ArrayLike | None = None,
    zeta: ArrayLike | None = None,
    settings: CompliantThresholdSettings | None = None,
    *,
    executor: str | Any = "process",
    workers: int | None = None,
    address: str | None = None,
    chunk_size: int | None = None,
    checkpoint: str | os.PathLike[str] | None = None,
    progress: bool = True,
    retries: int = 2,
) -> CompliantChartData:
    """Solve h1*(h3, h2; Pi, zeta) of the "kv" law on the grid (defaults: :func:`default_compliant_grid`).

    Parameters
    ----------
    executor, workers, address, chunk_size, retries : passed to :func:`clearance_env.sweep.run_sweep`
        ("process": local processes; "ray": a Ray cluster); the thresholds do not depend on them.
    checkpoint : JSONL file of finished nodes; a restart skips what is there (resumable build).
    progress : tqdm progress bar on stderr.
    """
    from .._version import __version__
    from ..sweep import run_sweep

    g = default_compliant_grid()
    grid = {
        "h3": g["h3"] if h3 is None else np.asarray(h3, dtype=float),
        "h2": g["h2"] if h2 is None else np.asarray(h2, dtype=float),
        "zeta": g["zeta"] if zeta is None else np.asarray(zeta, dtype=float),
        "pi": g["pi"] if pi is None else np.asarray(pi, dtype=float),
    }
    st = settings or CompliantThresholdSettings()
    tasks = _tasks(grid, st)
    t0 = time.perf_counter()
    rows = run_sweep(
        solve_compliant_task,
        tasks,
        executor=executor,
        workers=None if executor == "local" else workers,
        address=address,
        chunk_size=chunk_size,
        retries=retries,
        out=checkpoint,
        progress=progress,
        desc="compliant chart",
    )
    wall = time.perf_counter() - t0
    shape = (grid["h3"].size, grid["h2"].size, grid["zeta"].size, grid["pi"].size)
    thr = np.array([_node_value(r) for r in rows]).reshape(shape)
    runs = np.array([r["n_runs"] for r in rows], dtype=np.int64).reshape(shape)
    where = [{k: t[k] for k in ("h3", "h2", "zeta", "pi")} for t in tasks]
    no_root = [
        {**w, "kept_down_to": r["kept_down_to"]}
        for w, r in zip(where, rows, strict=True)
        if not r["success"] and r.get("kept_down_to") is not None
    ]
    failures = [
        {**w, "message": r["message"]}
        for w, r in zip(where, rows, strict=True)
        if not r["success"] and r.get("kept_down_to") is None
    ]
    import numba as nb
    import scipy

    meta = {
        "package_version": __version__,
        "libraries": {"numpy": np.__version__, "scipy": scipy.__version__, "numba": nb.__version__},
        "law": "kv",
        "grid": {k: [float(x) for x in v] for k, v in grid.items()},
        "solver": {
            "threshold": st.as_dict(),
            "h1_threshold": "outermost root in h1 of min s over the flypast",
        },
        "rigid_limit": "outermost roots of the shipped rigid chart (chart.npz) at the (h3, h2) nodes",
        "rigid_rate": RIGID_RATE,
        "build": {
            "wall_seconds": round(wall, 3),
            "cpu_seconds_in_solves": round(sum(r["seconds"] for r in rows), 3),
            "executor": executor,
            "workers": workers,
            "nodes": len(tasks),
        },
        "failures": failures,
        "no_root_nodes": no_root,
    }
    return CompliantChartData(
        h3=grid["h3"],
        h2=grid["h2"],
        zeta=grid["zeta"],
        pi=grid["pi"],
        h1_threshold=thr,
        h1_rigid=_rigid_at(grid["h3"], grid["h2"]),
        n_runs=runs,
        metadata=meta,
    )


def shipped_compliant_chart_path() -> Path:
    """Path of the compliant chart shipped with the package."""
    return Path(str(resources.files("clearance_env").joinpath(*_CHART_FILE)))


def load_compliant_chart(path: str | os.PathLike[str] | None = None) -> CompliantChartData:
    """The compliant chart at ``path`` (default: the shipped one); clear errors if missing or corrupt."""
    p = shipped_compliant_chart_path() if path is None else Path(path)
    if not p.exists():
        raise FileNotFoundError(
            f"no compliant chart file at {p}; build one with "
            "clearance_env.haines.compliant_chart.build_compliant_chart(...).save(path)"
        )
    return CompliantChartData.load(p)


# ---------------------------------------------------------------------------------------------------
# surface


def _dilate(h: FloatArray, rigid: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Max over every cell containing each node: 3-point neighbourhoods in each axis, h2 periodic, the
    rigid layer the Pi node after the last (its dilated value is then maximized over zeta)."""
    k, j, z, _p = h.shape
    full = np.concatenate([h, np.broadcast_to(rigid[:, :, None, None], (k, j, z, 1))], axis=3)
    for axis in range(4):
        if axis == 1:
            lo, hi = np.roll(full, 1, axis=1), np.roll(full, -1, axis=1)
        else:
            n = full.shape[axis]
            lo = np.take(full, np.r_[0, 0 : n - 1], axis=axis)
            hi = np.take(full, np.r_[1:n, n - 1], axis=axis)
        full = np.maximum(full, np.maximum(lo, hi))
    return np.ascontiguousarray(full[..., :-1]), np.ascontiguousarray(full[..., -1].max(axis=2))


@numba.njit(cache=True)
def _locate(x, nodes):  # type: ignore[no-untyped-def]
    i = np.searchsorted(nodes, x, side="right") - 1
    i = min(max(i, 0), nodes.size - 2)
    return i, (x - nodes[i]) / (nodes[i + 1] - nodes[i]), nodes[i + 1] - nodes[i]


@numba.njit(cache=True)
def _interp(q3, q2, qp, qz, h3n, h2_0, dh2, xn, zn, H, R, pmax, rate):  # type: ignore[no-untyped-def]
    """Multilinear value and gradient (d/dh3, d/dh2 [per deg], d/dPi, d/dzeta) at each point."""
    n = q3.size
    out = np.empty((5, n))
    nj = H.shape[1]
    for m in range(n):
        i3, t3, d3 = _locate(q3[m], h3n)
        w = (q2[m] - h2_0) % 360.0
        j = min(math.floor(w / dh2), nj - 1)
        t2 = w / dh2 - j
        jn = (j + 1) % nj
        iz, tz, dz = _locate(qz[m], zn)
        above = qp[m] > pmax
        x = math.log(min(qp[m], pmax))
        ip, tp, dx = _locate(x, xn)
        v = 0.0
        g3 = 0.0
        g2 = 0.0
        gx = 0.0
        gz = 0.0
        rv = 0.0
        r3 = 0.0
        r2 = 0.0
        for c3 in range(2):
            w3 = t3 if c3 else 1.0 - t3
            s3 = 1.0 if c3 else -1.0
            for c2 in range(2):
                w2 = t2 if c2 else 1.0 - t2
                s2 = 1.0 if c2 else -1.0
                jj = jn if c2 else j
                rc = R[i3 + c3, jj]
                rv += w3 * w2 * rc
                r3 += s3 * w2 * rc
                r2 += w3 * s2 * rc
                for cz in range(2):
                    wz = tz if cz else 1.0 - tz
                    sz = 1.0 if cz else -1.0
                    for cp in range(2):
                        wp = tp if cp else 1.0 - tp
                        sp = 1.0 if cp else -1.0
                        hc = H[i3 + c3, jj, iz + cz, ip + cp]
                        v += w3 * w2 * wz * wp * hc
                        g3 += s3 * w2 * wz * wp * hc
                        g2 += w3 * s2 * wz * wp * hc
                        gz += w3 * w2 * sz * wp * hc
                        gx += w3 * w2 * wz * sp * hc
        g3 /= d3
        g2 /= dh2
        gz /= dz
        r3 /= d3
        r2 /= dh2
        if above:  # H_rig + (H(Pi_max) - H_rig) (Pi_max / Pi)^rate
            f = (pmax / qp[m]) ** rate
            out[0, m] = rv + (v - rv) * f
            out[1, m] = r3 + (g3 - r3) * f
            out[2, m] = r2 + (g2 - r2) * f
            out[3, m] = -rate * (v - rv) * f / qp[m]
            out[4, m] = gz * f
        else:
            out[0, m] = v
            out[1, m] = g3
            out[2, m] = g2
            out[3, m] = gx / dx / qp[m]
            out[4, m] = gz
    return out


@dataclass(frozen=True)
class CompliantSurface:
    """h1*(h3, h2, Pi, zeta) of the "kv" law, multilinear on the chart nodes (module docstring)."""

    h3_nodes: FloatArray
    h2_nodes: FloatArray
    zeta_nodes: FloatArray
    pi_nodes: FloatArray
    node_values: FloatArray
    """(K, J, Z, P) values interpolated (dilated when conservative)."""
    rigid_values: FloatArray
    """(K, J) rigid-limit values (dilated when conservative)."""
    conservative: bool

    def _check(self, h3: ArrayLike, h2: ArrayLike, pi: ArrayLike, zeta: ArrayLike) -> tuple[FloatArray, ...]:
        a3, a2, ap, az = (np.asarray(v, dtype=float) for v in (h3, h2, pi, zeta))
        lo3, hi3 = self.h3_nodes[0], self.h3_nodes[-1]
        if not np.all(np.isfinite(a3)) or np.any(a3 < lo3) or np.any(a3 > hi3):
            raise ValueError(f"h3 = {h3!r} must be in [{lo3}, {hi3}] (the tabulated range)")
        if not np.all(np.isfinite(a2)):
            raise ValueError(f"h2 = {h2!r} must be finite (degrees, any value: periodic)")
        if np.any(np.isnan(ap)) or np.any(ap < self.pi_nodes[0]):
            raise ValueError(
                f"pi = {pi!r} must be >= {self.pi_nodes[0]} (the smallest tabulated Pi; inf allowed)"
            )
        lz, hz = self.zeta_nodes[0], self.zeta_nodes[-1]
        if not np.all(np.isfinite(az)) or np.any(az < lz) or np.any(az > hz):
            raise ValueError(f"zeta = {zeta!r} must be in [{lz}, {hz}] (the tabulated range)")
        return tuple(np.broadcast_arrays(a3, a2, ap, az))

    def h1_threshold_and_gradient(
        self, h3: ArrayLike, h2: ArrayLike, pi: ArrayLike, zeta: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """h1* and its gradient (d/dh3, d/dh2 [per deg], d/dPi, d/dzeta) on the last axis."""
        a3, a2, ap, az = self._check(h3, h2, pi, zeta)
        shape = a3.shape
        out = _interp(
            a3.ravel(), a2.ravel(), ap.ravel(), az.ravel(), self.h3_nodes, float(self.h2_nodes[0]),
            360.0 / self.h2_nodes.size, np.log(self.pi_nodes), self.zeta_nodes, self.node_values,
            self.rigid_values, float(self.pi_nodes[-1]), RIGID_RATE,
        )  # fmt: skip
        return out[0].reshape(shape), np.moveaxis(out[1:], 0, -1).reshape((*shape, 4))

    def h1_threshold(self, h3: ArrayLike, h2: ArrayLike, pi: ArrayLike, zeta: ArrayLike) -> FloatArray:
        """h1*(h3, h2 [deg], Pi, zeta): contact kept by the chart for h1 >= it."""
        return self.h1_threshold_and_gradient(h3, h2, pi, zeta)[0]

    def physical_margin(
        self, h1: ArrayLike, h2: ArrayLike, h3: ArrayLike, pi: ArrayLike, zeta: ArrayLike
    ) -> FloatArray:
        """h1 / h1*(h3, h2, Pi, zeta) - 1."""
        a1 = np.asarray(h1, dtype=float)
        if not np.all(np.isfinite(a1)) or np.any(a1 <= 0.0):
            raise ValueError(f"h1 = {h1!r} must be finite and > 0 (allowed range: (0, inf))")
        return a1 / self.h1_threshold(h3, h2, pi, zeta) - 1.0

    def physical_margin_and_gradient(
        self, h1: ArrayLike, h2: ArrayLike, h3: ArrayLike, pi: ArrayLike, zeta: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """Physical margin and its gradient w.r.t. (h1, h2 [per deg], h3, Pi, zeta) on the last axis."""
        a1 = np.asarray(h1, dtype=float)
        if not np.all(np.isfinite(a1)) or np.any(a1 <= 0.0):
            raise ValueError(f"h1 = {h1!r} must be finite and > 0 (allowed range: (0, inf))")
        t, g = self.h1_threshold_and_gradient(h3, h2, pi, zeta)
        a1 = np.broadcast_to(a1, t.shape)
        c = -a1 / t**2
        grad = np.stack([1.0 / t, c * g[..., 1], c * g[..., 0], c * g[..., 2], c * g[..., 3]], axis=-1)
        return a1 / t - 1.0, grad

    def contact_lost_predicted(
        self, h1: ArrayLike, h2: ArrayLike, h3: ArrayLike, pi: ArrayLike, zeta: ArrayLike
    ) -> NDArray[np.bool_]:
        """True where h1 < h1*(h3, h2, Pi, zeta) (physical margin < 0)."""
        return self.physical_margin(h1, h2, h3, pi, zeta) < 0.0


def compliant_surface(chart: CompliantChartData, *, conservative: bool = True) -> CompliantSurface:
    """The interpolated compliant threshold surface of ``chart`` (module docstring); read-only arrays."""
    h, r = chart.h1_threshold, chart.h1_rigid
    if not (np.all(np.isfinite(h)) and np.all(np.isfinite(r))):
        raise ValueError("compliant chart has failed nodes (NaN thresholds): rebuild it")
    if conservative:
        h, r = _dilate(h, r)
    arrays = [np.array(a, dtype=float) for a in (chart.h3, chart.h2, chart.zeta, chart.pi, h, r)]
    for a in arrays:
        a.flags.writeable = False
    return CompliantSurface(*arrays, conservative=conservative)


@lru_cache(maxsize=2)
def shipped_compliant_surface(conservative: bool = True) -> CompliantSurface:
    """Surface of the shipped compliant chart (loaded lazily, once per process)."""
    return compliant_surface(load_compliant_chart(), conservative=conservative)


# ---------------------------------------------------------------------------------------------------
# interpolation-error study


@dataclass(frozen=True)
class InterpolationStudy:
    """Directly solved thresholds at check points against a surface."""

    points: FloatArray
    """(n, 4) check points (h3, h2, Pi, zeta)."""
    kind: tuple[str, ...]
    """Which mid-point each check point is (e.g. "h3", "pi", "all")."""
    h1_solved: FloatArray
    h1_surface: FloatArray

    @property
    def relative_error(self) -> FloatArray:
        """h1*_surface / h1*_solved - 1 (< 0: the surface is unconservative there)."""
        return self.h1_surface / self.h1_solved - 1.0

    @property
    def margin_error(self) -> FloatArray:
        """Physical margin the surface gives a design exactly at the solved threshold (> 0: it claims
        contact kept where it is lost): h1*_solved / h1*_surface - 1."""
        return self.h1_solved / self.h1_surface - 1.0

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k in [*sorted(set(self.kind)), "every"]:
            m = np.ones(len(self.kind), bool) if k == "every" else np.array([x == k for x in self.kind])
            e, me = self.relative_error[m], self.margin_error[m]
            out[k] = {
                "n": int(m.sum()),
                "relative_error_quantiles_5_50_95": [float(x) for x in np.quantile(e, [0.05, 0.5, 0.95])],
                "relative_error_min_max": [float(e.min()), float(e.max())],
                "unconservative_fraction": float(np.mean(me > 0.0)),
                "margin_error_max": float(me.max()),
                "margin_error_q99": float(np.quantile(me, 0.99)),
            }
        return out


def _check_points(chart: CompliantChartData, n_random: int, seed: int) -> tuple[FloatArray, list[str]]:
    h3, h2, zs, ps = chart.h3, chart.h2, chart.zeta, chart.pi
    mid3, mid2 = 0.5 * (h3[:-1] + h3[1:]), h2 + 0.5 * (h2[1] - h2[0])
    midz, midp = 0.5 * (zs[:-1] + zs[1:]), np.sqrt(ps[:-1] * ps[1:])
    rng = np.random.default_rng(seed)
    pts, kind = [], []
    beyond = np.array([2.0, 3.5]) * ps[-1]
    for name, axes in (
        ("pi>max", (h3, h2, beyond, zs)),
        ("h3", (mid3, h2, ps, zs)),
        ("h2", (h3, mid2, ps, zs)),
        ("zeta", (h3, h2, ps, midz)),
        ("pi", (h3, h2, midp, zs)),
        ("all", (mid3, mid2, midp, midz)),
    ):
        for _ in range(n_random):
            pts.append([float(rng.choice(a)) for a in axes])
            kind.append(name)
    return np.array(pts), kind


def interpolation_error_study(
    chart: CompliantChartData,
    surface: CompliantSurface,
    *,
    n_per_kind: int = 60,
    seed: int = 0,
    settings: CompliantThresholdSettings | None = None,
    executor: str = "process",
    workers: int | None = None,
    progress: bool = True,
) -> InterpolationStudy:
    """Solve h1* at random mid-points between chart nodes (in h3, h2, zeta, Pi singly and in all four
    at once; ``n_per_kind`` each) and compare with ``surface``."""
    from ..sweep import run_sweep

    pts, kind = _check_points(chart, n_per_kind, seed)
    st = settings or _settings_from_dict(chart.metadata["solver"]["threshold"])
    sd = st.as_dict()
    tasks = [{"h3": p[0], "h2": p[1], "pi": p[2], "zeta": p[3], "settings": sd} for p in pts.tolist()]
    rows = run_sweep(solve_compliant_task, tasks, executor=executor, workers=workers, progress=progress,
                     desc="interpolation study")  # fmt: skip
    solved = np.array([_node_value(r) for r in rows])
    ok = np.isfinite(solved)
    surf = surface.h1_threshold(pts[ok, 0], pts[ok, 1], pts[ok, 2], pts[ok, 3])
    return InterpolationStudy(pts[ok], tuple(k for k, o in zip(kind, ok, strict=True) if o), solved[ok], surf)


# ---------------------------------------------------------------------------------------------------
# a flypast of the mechanism on the compliant chart


@dataclass(frozen=True)
class CompliantPlacement:
    """One flypast on the compliant chart."""

    contact: CompliantContact
    """Pi and the local zeta of the flypast (:func:`clearance_env.haines.compliant.contact_groups`)."""
    h1: float
    h2: float
    """[deg]."""
    h3: float
    h1_threshold: float
    """h1*_surface(h3, h2, Pi, zeta) [-]."""
    physical_margin: float
    """h1 / h1_threshold - 1 [-]."""
    contact_lost_predicted: bool
    """physical_margin < 0."""


def place_on_compliant_chart(
    flypast: FlypastScales, contact: ResolvedContact, surface: CompliantSurface | None = None
) -> CompliantPlacement:
    """``flypast`` (from :func:`clearance_env.haines.hparams.haines_parameters`) on the compliant chart.

    Only the "kv" law is tabulated; for "kv-eq32" and "ln" use
    :func:`clearance_env.haines.compliant.h1_threshold_compliant` with
    :func:`clearance_env.haines.compliant.contact_groups` (their thresholds are not those of an
    equivalent Kelvin-Voigt contact, see the module docstring of the compliant chart study).
    """
    from .compliant import contact_groups

    if contact.law != "kv":
        raise ValueError(
            f"contact.law = {contact.law!r}: the compliant chart is tabulated for 'kv' only; solve "
            "h1_threshold_compliant(h3, h2, contact_groups(flypast, contact)) for this law"
        )
    ct = contact_groups(flypast, contact)
    s = surface or shipped_compliant_surface()
    h1s = float(s.h1_threshold(flypast.h3, flypast.h2, ct.pi, ct.zeta))
    pm = flypast.h1 / h1s - 1.0
    return CompliantPlacement(ct, flypast.h1, flypast.h2, flypast.h3, h1s, pm, bool(pm < 0.0))
