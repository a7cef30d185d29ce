r"""Haines' dimensionless flypast problem: minimum contact force and the threshold h1*(h3, h2).

Equation (docs/models/chart.md; Haines' governing equation behind the seed's eq. 1 and Fig. 2)
------------------------------------------------------------------------------------------
Rigid, frictionless contact at a revolute joint with clearance, during one flypast of the nominal bearing
force. In the ``(u, v)`` frame of :mod:`clearance_env.haines.hparams`, with ``tau = t / T`` and forces in
units of ``F0`` (both defined there), the journal offset over the clearance, ``y``, obeys::

    m y'' = r(tau) - N y_hat,   N >= 0,     r(tau) = (h1, tau),
    m = I + h3 [[cos h2, sin h2], [sin h2, -cos h2]]                       (h3 = eps in [0, 1))

While in contact ``y = (cos psi, sin psi)``. Projecting on the tangent ``t = (-sin psi, cos psi)`` and on
``y`` (``phi = 2 psi - h2``, ``m_tt = 1 - eps cos phi``, ``m_yy = 1 + eps cos phi``, ``t.m.y = -eps sin phi``)
solves the 2x2 linear system for ``(psi'', N)`` in closed form::

    psi'' = (r.t - psi'^2 eps sin phi) / m_tt
    N     = r.y + psi'^2 m_yy + psi'' eps sin phi
          = R (cos D - k sin D) + psi'^2 (1 - eps^2) / m_tt                 (*)

with ``R = |r|``, ``alpha = atan2(tau, h1)`` the force direction, ``D = psi - alpha`` and
``k = eps sin phi / m_tt``, ``|k| <= eps / sqrt(1 - eps^2)``. Contact is lost when ``N`` would become
negative: the run reports ``min N`` over the flypast; contact is kept iff ``min N > 0``.

Start. Quasi-static at ``tau = -start_time``: ``psi`` on the slow manifold of the equation expanded about
the force direction (``order`` 0: ``psi = alpha``, ``psi' = alpha'``; order ``k``: the tangential balance
``m_tt psi'' + psi'^2 eps sin phi = -R sin D`` solved for ``D`` with ``psi''`` and ``psi'`` of the order
``k - 1`` manifold, derivatives by central differences). The default order 2 with ``start_time = 25``
matches a start at ``tau = -120`` to ~1e-8 in ``min N``; order 0 needs ``tau = -60`` for ~1e-6.

Integration. Dormand-Prince 8(5,3) (Hairer's ``DOP853`` coefficients, :mod:`._dop853`), adaptive step with
``rtol``/``atol`` on the state ``(cos psi, sin psi, psi')`` (no trigonometric call per stage; the accepted
state is projected back on the unit circle), compiled with numba. ``N`` is sampled inside every accepted
step on the cubic Hermite interpolant; a step holding a candidate minimum is refined by golden-section
search on DOP853's own 7th-order dense output (the recorded minimum only ever comes from step ends or the
dense output), so narrow late dips of ``N`` (width ~1e-3 in ``tau`` at high eps, where the swing of
``psi`` crosses the low-inertia direction) are located inside steps.

Tail certificate. For ``tau > 0`` the quantity ``A = (m_tt psi'^2 / 2) / R + 1 - cos D`` obeys
``dA/dtau = -(R'/R^2) m_tt psi'^2 / 2 - alpha' sin D <= alpha' sqrt(2 A)``, so for every later time
``sqrt(A) <= sqrt(A_1) + (pi/2 - alpha_1) / sqrt(2)`` (exactly, for the ODE). With (*) this bounds ``N``
from below by ``R_1 (c - k_max sqrt(1 - c^2))``, ``c = 1 - A_max``. The run stops as soon as that bound is
at least the minimum found so far, which is then the minimum over the whole flypast (status
``"certified"``); otherwise it ends at ``tau = end_time`` (status ``"end"``).

Threshold. ``h1*(h3, h2)`` is the OUTERMOST root in ``h1`` of ``min N``: contact is kept for every
``h1 > h1*``. ``min N`` is not monotone in ``h1`` and can have several roots (at eps = 0.95, h2 = 60 deg
contact is lost below 0.9414, kept on 0.9414-1.6398, lost on 1.6398-2.0138: converged values, checked by
an independent SciPy solve), so :func:`h1_threshold` scans down
from ``h1_max`` with steps ``clamp(min N / scan_slope, scan_step_min, scan_step_max)``, minimizes
``min N`` wherever the scan shows a local minimum (a loss island between scan points), and refines the
first sign change by Brent's method. ``all_roots=True`` scans on down to ``h1_min`` and returns every
root the scan resolves. The search (:func:`outermost_root_search`, :class:`ScanSettings`) takes any
continuous signed indicator of h1; the compliant flypast (:mod:`clearance_env.haines.compliant`) uses
the same code.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple

import numba
import numpy as np

from .._validate import require_finite as _require_finite
from ..simulation.status import (
    CERTIFIED,
    CONTACT_LOST,
    END,
    NON_FINITE,
    STEP_BUDGET,
    STEP_UNDERFLOW,
    status_label,
    status_success,
)
from ._dop853_step import (
    N_STAGES,
    N_STAGES_EXTENDED,
    accepted_step,
    all_finite,
    dense_coefficients,
    dense_state,
    dop853_tableau,
    error_norm,
    hermite_state,
    propagate,
    rejected_step,
    stage_state,
)

__all__ = [
    "CachedIndicator",
    "FlypastRun",
    "FlypastSettings",
    "RootSearch",
    "ScanSettings",
    "SolveFailed",
    "Threshold",
    "ThresholdSettings",
    "h1_threshold",
    "min_normal_force",
    "outermost_root_search",
    "quasi_static_start",
]


class FlypastPoint(NamedTuple):
    """The flypast's parameters as the kernels use them: h1, cos h2, sin h2 (h2 in radians), eps = h3."""

    h1: float
    c2: float
    s2: float
    eps: float


class FlypastStart(NamedTuple):
    """Initial time (< 0) and state (psi, psi') of a rigid-contact flypast run."""

    tau: float
    psi: float
    dpsi: float


class FlypastRunSettings(NamedTuple):
    """The compiled settings of one rigid-contact flypast run (see :class:`FlypastSettings`)."""

    tau_end: float
    rtol: float
    atol: float
    samples_per_step: int
    max_step: float
    max_steps: int
    stop_at_loss: bool
    certify: bool


_FD_STEP = 1e-2
"""Central-difference step in tau for the quasi-static start (the manifold varies on the scale |tau|)."""


def _check_h(h1: float | None, h2: float, h3: float) -> tuple[float | None, float, float]:
    if h1 is not None:
        h1 = _require_finite("h1", h1)
        if h1 <= 0.0:
            raise ValueError(f"h1 = {h1!r} must be > 0 (allowed range: (0, inf))")
    h2 = _require_finite("h2", h2)
    h3 = _require_finite("h3", h3)
    if not 0.0 <= h3 < 1.0:
        raise ValueError(f"h3 = {h3!r} must be in [0, 1) (the Mohr-circle eccentricity eps)")
    return h1, h2, h3


@dataclass(frozen=True)
class FlypastSettings:
    """Numerical settings of one flypast run (defaults: converged to ~1e-8 in min N)."""

    start_time: float = 25.0
    """T_s: the run starts quasi-statically at tau = -T_s [-] (> 0)."""
    end_time: float = 60.0
    """T0: the run ends at tau = +T0 [-] at the latest (earlier once the tail is certified), > 0."""
    start_order: int = 2
    """Order of the quasi-static start (0: force direction and rate; 1, 2: slow-manifold corrections)."""
    rtol: float = 1e-10
    """Relative tolerance of the adaptive DOP853 step on (cos psi, sin psi, psi') [-], in (0, 1e-3]."""
    atol: float = 1e-10
    """Absolute tolerance on cos psi, sin psi [-] and psi' [rad per unit tau], > 0."""
    samples_per_step: int = 3
    """Interior samples of N per accepted step (candidate minima are then refined), >= 1."""
    max_step: float = 0.5
    """Largest step in tau [-], > 0."""
    max_steps: int = 2_000_000
    """Step budget; exceeding it is reported as a failed run, >= 100."""
    certify_tail: bool = True
    """Stop after the flypast once the remaining minimum of N is certified (see module docstring)."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        for name in ("start_time", "end_time", "atol", "max_step"):
            v = _require_finite(f"{own}.{name}", getattr(self, name))
            if v <= 0.0:
                raise ValueError(f"{own}.{name} = {v!r} must be > 0 (allowed range: (0, inf))")
        rtol = _require_finite(f"{own}.rtol", self.rtol)
        if not 0.0 < rtol <= 1e-3:
            raise ValueError(f"{own}.rtol = {rtol!r} must be in (0, 1e-3]")
        if int(self.start_order) not in (0, 1, 2):
            raise ValueError(f"{own}.start_order = {self.start_order!r} must be 0, 1 or 2")
        if int(self.samples_per_step) < 1:
            raise ValueError(f"{own}.samples_per_step = {self.samples_per_step!r} must be >= 1")
        if int(self.max_steps) < 100:
            raise ValueError(f"{own}.max_steps = {self.max_steps!r} must be >= 100")

    def as_dict(self) -> dict[str, float | int | bool]:
        return {
            "start_time": self.start_time,
            "end_time": self.end_time,
            "start_order": int(self.start_order),
            "rtol": self.rtol,
            "atol": self.atol,
            "samples_per_step": int(self.samples_per_step),
            "max_step": self.max_step,
            "max_steps": int(self.max_steps),
            "certify_tail": bool(self.certify_tail),
        }


@dataclass(frozen=True)
class FlypastRun:
    """Result of one flypast run at (h1, h2, h3)."""

    h1: float
    h2: float
    """[deg]."""
    h3: float
    min_normal_force: float
    """min over the run of N, in units of F0 [-]; <= 0 means contact is lost."""
    tau_at_min: float
    """tau [-] at which the minimum occurs."""
    tau_end: float
    """tau [-] at which the run stopped."""
    n_steps: int
    status: str
    """"certified", "end", "contact lost (...)" or a failure message."""
    success: bool
    """False when the integration failed (then min_normal_force is NaN)."""

    @property
    def contact_kept(self) -> bool:
        return bool(self.success and self.min_normal_force > 0.0)


@dataclass(frozen=True)
class ScanSettings:
    """Settings of the outermost-root search in h1 (:func:`outermost_root_search`), shared by the rigid and
    the compliant flypast thresholds."""

    h1_max: float = 4.0
    """Top of the scan [-]; doubled (up to 64) while contact is lost there, > 0."""
    h1_min: float = 0.05
    """Bottom of the scan for ``all_roots=True`` [-], in (0, h1_max)."""
    scan_step_max: float = 0.1
    """Largest scan step in h1 [-], > 0."""
    scan_step_min: float = 0.01
    """Smallest scan step in h1 [-], in (0, scan_step_max]."""
    scan_slope: float = 4.0
    """The scan steps by (indicator) / scan_slope (clamped), [-] > 0."""
    xtol: float = 1e-9
    """Absolute tolerance of the root in h1 [-], > 0."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        for name in ("h1_max", "h1_min", "scan_step_max", "scan_step_min", "scan_slope", "xtol"):
            v = _require_finite(f"{own}.{name}", getattr(self, name))
            if v <= 0.0:
                raise ValueError(f"{own}.{name} = {v!r} must be > 0 (allowed range: (0, inf))")
        if self.h1_min >= self.h1_max:
            raise ValueError(f"{own}.h1_min = {self.h1_min!r} must be < h1_max = {self.h1_max!r}")
        if self.scan_step_min > self.scan_step_max:
            raise ValueError(
                f"{own}.scan_step_min = {self.scan_step_min!r} must be <= scan_step_max = "
                f"{self.scan_step_max!r}"
            )

    def scan_dict(self) -> dict[str, float]:
        return {
            "h1_max": self.h1_max,
            "h1_min": self.h1_min,
            "scan_step_max": self.scan_step_max,
            "scan_step_min": self.scan_step_min,
            "scan_slope": self.scan_slope,
            "xtol": self.xtol,
        }


@dataclass(frozen=True)
class ThresholdSettings(ScanSettings):
    """Search settings of :func:`h1_threshold`: the scan (:class:`ScanSettings`) and the flypast runs."""

    flypast: FlypastSettings = field(default_factory=FlypastSettings)

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.flypast, FlypastSettings):
            raise ValueError(f"ThresholdSettings.flypast = {self.flypast!r} must be a FlypastSettings")

    def as_dict(self) -> dict[str, object]:
        return {**self.scan_dict(), "flypast": self.flypast.as_dict()}


@dataclass(frozen=True)
class Threshold:
    """h1*(h3, h2): contact is lost at h1 = h1* and kept for every larger h1."""

    h3: float
    h2: float
    """[deg]."""
    h1_threshold: float
    """Outermost root in h1 of min N [-] (NaN when the search failed)."""
    roots: tuple[float, ...]
    """Every root the scan resolved, ascending (only the outermost unless ``all_roots``)."""
    n_runs: int
    """Flypast runs used."""
    success: bool
    message: str


# ---------------------------------------------------------------------------------------------------
# compiled kernel


@numba.njit(cache=True, inline="always")
def _accel_and_force_cs(tau, c, s, w, h1, c2, s2, eps):  # type: ignore[no-untyped-def]
    """psi'' and N at y = (c, s) = (cos psi, sin psi) (closed form of the 2x2 contact system)."""
    rt = -h1 * s + tau * c
    ry = h1 * c + tau * s
    c2p = c * c - s * s
    s2p = 2.0 * s * c
    cphi = c2p * c2 + s2p * s2
    sphi = s2p * c2 - c2p * s2
    acc = (rt - w * w * eps * sphi) / (1.0 - eps * cphi)
    return acc, ry + w * w * (1.0 + eps * cphi) + acc * eps * sphi


@numba.njit(cache=True, inline="always")
def _rhs(tau, z, h1, c2, s2, eps, out):  # type: ignore[no-untyped-def]
    """y' = (-psi' sin psi, psi' cos psi, psi'') at the state z = (cos psi, sin psi, psi'), into ``out``."""
    out[0] = -z[2] * z[1]
    out[1] = z[2] * z[0]
    out[2] = _accel_and_force_cs(tau, z[0], z[1], z[2], h1, c2, s2, eps)[0]


@numba.njit(cache=True)
def _accel_and_force(tau, psi, w, h1, c2, s2, eps):  # type: ignore[no-untyped-def]
    return _accel_and_force_cs(tau, math.cos(psi), math.sin(psi), w, h1, c2, s2, eps)


@numba.njit(cache=True, inline="always")
def _force_on_circle(tau, c, s, w, h1, c2, s2, eps):  # type: ignore[no-untyped-def]
    """N at an interpolated state, projected back on the unit circle."""
    r = math.sqrt(c * c + s * s)
    return _accel_and_force_cs(tau, c / r, s / r, w, h1, c2, s2, eps)[1]


@numba.njit(cache=True)
def _slow_manifold_1(tau, h1, c2, s2, eps):  # type: ignore[no-untyped-def]
    """psi of the first-order quasi-static manifold (force-direction derivatives in closed form)."""
    rr2 = h1 * h1 + tau * tau
    al = math.atan2(tau, h1)
    ad = h1 / rr2
    add = -2.0 * h1 * tau / (rr2 * rr2)
    phi = 2.0 * al
    cphi = math.cos(phi) * c2 + math.sin(phi) * s2
    sphi = math.sin(phi) * c2 - math.cos(phi) * s2
    x = (add * (1.0 - eps * cphi) + ad * ad * eps * sphi) / math.sqrt(rr2)
    return al - math.asin(max(-1.0, min(1.0, x)))


@numba.njit(cache=True)
def _slow_manifold_2(tau, h1, c2, s2, eps, hh):  # type: ignore[no-untyped-def]
    pm = _slow_manifold_1(tau - hh, h1, c2, s2, eps)
    p0 = _slow_manifold_1(tau, h1, c2, s2, eps)
    pp = _slow_manifold_1(tau + hh, h1, c2, s2, eps)
    pd = (pp - pm) / (2.0 * hh)
    pdd = (pp - 2.0 * p0 + pm) / (hh * hh)
    phi = 2.0 * p0
    cphi = math.cos(phi) * c2 + math.sin(phi) * s2
    sphi = math.sin(phi) * c2 - math.cos(phi) * s2
    x = (pdd * (1.0 - eps * cphi) + pd * pd * eps * sphi) / math.sqrt(h1 * h1 + tau * tau)
    return math.atan2(tau, h1) - math.asin(max(-1.0, min(1.0, x)))


@numba.njit(cache=True)
def _start_state(tau, h1, c2, s2, eps, order, hh):  # type: ignore[no-untyped-def]
    if order == 0:
        return math.atan2(tau, h1), h1 / (h1 * h1 + tau * tau)
    if order == 1:
        pm = _slow_manifold_1(tau - hh, h1, c2, s2, eps)
        pp = _slow_manifold_1(tau + hh, h1, c2, s2, eps)
        return _slow_manifold_1(tau, h1, c2, s2, eps), (pp - pm) / (2.0 * hh)
    pm = _slow_manifold_2(tau - hh, h1, c2, s2, eps, hh)
    pp = _slow_manifold_2(tau + hh, h1, c2, s2, eps, hh)
    return _slow_manifold_2(tau, h1, c2, s2, eps, hh), (pp - pm) / (2.0 * hh)


@numba.njit(cache=True)
def _dense_force(x, tau, h, y0, F, zs, h1, c2, s2, eps):  # type: ignore[no-untyped-def]
    """N on DOP853's dense output (F: 7 x 3 coefficients) at x in [0, 1] of the step (zs: scratch)."""
    dense_state(x, y0, F, zs)
    return _force_on_circle(tau + x * h, zs[0], zs[1], zs[2], h1, c2, s2, eps)


@numba.njit(cache=True, inline="always")
def _hermite_force(x, tau, h, y, yn, K, zs, h1, c2, s2, eps):  # type: ignore[no-untyped-def]
    """N on the cubic Hermite interpolant of the step at x in [0, 1] (zs: scratch)."""
    hermite_state(x, h, y, yn, K, zs)
    return _force_on_circle(tau + x * h, zs[0], zs[1], zs[2], h1, c2, s2, eps)


@numba.njit(cache=True)
def _golden_min(lo, hi, tau, h, y0, F, zs, h1, c2, s2, eps):  # type: ignore[no-untyped-def]
    g = 0.3819660112501051
    x1 = lo + g * (hi - lo)
    x2 = hi - g * (hi - lo)
    f1 = _dense_force(x1, tau, h, y0, F, zs, h1, c2, s2, eps)
    f2 = _dense_force(x2, tau, h, y0, F, zs, h1, c2, s2, eps)
    for _ in range(30):
        if f1 < f2:
            hi = x2
            x2 = x1
            f2 = f1
            x1 = lo + g * (hi - lo)
            f1 = _dense_force(x1, tau, h, y0, F, zs, h1, c2, s2, eps)
        else:
            lo = x1
            x1 = x2
            f1 = f2
            x2 = hi - g * (hi - lo)
            f2 = _dense_force(x2, tau, h, y0, F, zs, h1, c2, s2, eps)
    if f1 < f2:
        return f1, x1
    return f2, x2


@numba.njit(cache=True)
def _flypast_run(point, start, run, tab):  # type: ignore[no-untyped-def]
    """Integrate one flypast; returns (min N, tau at min, n_steps, tau reached, status code).

    ``point``: :class:`FlypastPoint`, ``start``: :class:`FlypastStart`, ``run``:
    :class:`FlypastRunSettings`, ``tab``: :class:`~._dop853_step.DOP853Tableau`. State y = (cos psi,
    sin psi, psi'), y' = (-psi' sin psi, psi' cos psi, psi''): no trigonometric call per stage; the
    accepted state is projected back on the unit circle. The right-hand side and the sampled force are
    this kernel's; the step's arithmetic (stages, error, step size, dense output) is
    :mod:`._dop853_step`'s.
    """
    h1, c2, s2, eps = point
    tau0, psi0, w0 = start
    tau_end, rtol, atol, nsamp, max_step, max_steps, stop_at_loss, certify = run
    A, B, C, E3, E5, D = tab
    ns = N_STAGES
    K = np.empty((N_STAGES_EXTENDED, 3))
    F = np.empty((7, 3))
    y = np.empty(3)
    yn = np.empty(3)
    ys = np.empty(3)
    zs = np.empty(3)
    vals = np.empty(nsamp + 2)
    sk = math.sqrt(max(1.0 - eps * eps, 0.0))
    kmax = eps / sk if sk > 0.0 else 1e300
    tau = tau0
    y[0] = math.cos(psi0)
    y[1] = math.sin(psi0)
    y[2] = w0
    acc, n_here = _accel_and_force_cs(tau, y[0], y[1], y[2], h1, c2, s2, eps)
    nmin = n_here
    tmin = tau
    omega = math.sqrt(max(math.sqrt(h1 * h1 + tau * tau), 1.0) / max(1.0 - eps, 1e-12))
    h = min(max_step, 0.1 / omega)
    nsteps = 0
    next_check = 0.0  # the tail certificate is tested after the flypast, every 0.05 in tau
    while tau < tau_end:
        if nsteps >= max_steps:
            return nmin, tmin, nsteps, tau, STEP_BUDGET
        if h < 1e-13 * max(1.0, abs(tau)):
            return nmin, tmin, nsteps, tau, STEP_UNDERFLOW
        last = tau + h >= tau_end
        if last:
            h = tau_end - tau
        K[0, 0] = -y[2] * y[1]
        K[0, 1] = y[2] * y[0]
        K[0, 2] = acc
        for i in range(1, ns):
            stage_state(ys, y, K, A, i, h)
            _rhs(tau + C[i] * h, ys, h1, c2, s2, eps, K[i])
        propagate(yn, y, K, B, h)
        if not all_finite(yn):
            h *= 0.2
            if nsteps > 0 and h < 1e-13 * max(1.0, abs(tau)):
                return nmin, tmin, nsteps, tau, NON_FINITE
            continue
        accn, n_new = _accel_and_force_cs(tau + h, yn[0], yn[1], yn[2], h1, c2, s2, eps)
        K[ns, 0] = -yn[2] * yn[1]
        K[ns, 1] = yn[2] * yn[0]
        K[ns, 2] = accn
        err = error_norm(y, yn, K, E3, E5, h, rtol, atol)
        if err > 1.0:
            h = rejected_step(h, err)
            continue
        # accepted: sample N inside the step on the cubic Hermite interpolant
        vals[0] = n_here
        vals[nsamp + 1] = n_new
        for k in range(1, nsamp + 1):
            vals[k] = _hermite_force(k / (nsamp + 1.0), tau, h, y, yn, K, zs, h1, c2, s2, eps)
        kb = 0
        for k in range(1, nsamp + 2):
            if vals[k] < vals[kb]:
                kb = k
        vb = vals[kb]
        if vb < nmin + 0.05 * (1.0 + abs(nmin)):
            refine = True
            dx = 1e-3 / (nsamp + 1.0)
            if kb == nsamp + 1 or kb == 0:  # at an end: refine only if N turns back up inside the step
                x = 1.0 - dx if kb == nsamp + 1 else dx
                inner = _hermite_force(x, tau, h, y, yn, K, zs, h1, c2, s2, eps)
                refine = inner <= vb
            if refine:
                for k in range(ns + 1, N_STAGES_EXTENDED):
                    stage_state(ys, y, K, A, k, h)
                    _rhs(tau + C[k] * h, ys, h1, c2, s2, eps, K[k])
                dense_coefficients(F, y, yn, K, D, h)
                lo = max(kb - 1, 0) / (nsamp + 1.0)
                hi = min(kb + 1, nsamp + 1) / (nsamp + 1.0)
                vg, xg = _golden_min(lo, hi, tau, h, y, F, zs, h1, c2, s2, eps)
                xb = kb / (nsamp + 1.0)
                vb = _dense_force(xb, tau, h, y, F, zs, h1, c2, s2, eps)  # the sample, accurately
                if vb < vg:
                    vg, xg = vb, xb
                if vg < nmin:
                    nmin = vg
                    tmin = tau + xg * h
            elif kb == 0 or kb == nsamp + 1:  # an end point: exact
                if vb < nmin:
                    nmin = vb
                    tmin = tau + kb / (nsamp + 1.0) * h
        tau = tau_end if last else tau + h
        r = math.sqrt(yn[0] * yn[0] + yn[1] * yn[1])
        y[0] = yn[0] / r
        y[1] = yn[1] / r
        y[2] = yn[2]
        acc, n_here = _accel_and_force_cs(tau, y[0], y[1], y[2], h1, c2, s2, eps)
        nsteps += 1
        if stop_at_loss and nmin <= 0.0:
            return nmin, tmin, nsteps, tau, CONTACT_LOST
        if certify and tau > next_check:
            next_check = tau + 0.05
            rr = math.sqrt(h1 * h1 + tau * tau)
            cphi = (y[0] * y[0] - y[1] * y[1]) * c2 + 2.0 * y[0] * y[1] * s2
            cos_d = (y[0] * h1 + y[1] * tau) / rr  # cos(psi - alpha)
            a_now = 0.5 * (1.0 - eps * cphi) * y[2] * y[2] / rr + 1.0 - cos_d
            a_max = (math.sqrt(max(a_now, 0.0)) + math.atan2(h1, tau) / math.sqrt(2.0)) ** 2
            cd = 1.0 - a_max
            if cd > eps:
                bound = rr * (cd - kmax * math.sqrt(max(0.0, 1.0 - cd * cd)))
                if bound >= nmin:
                    return nmin, tmin, nsteps, tau, CERTIFIED
        h = accepted_step(h, err, max_step)
    return nmin, tmin, nsteps, tau, END


# ---------------------------------------------------------------------------------------------------
# public API


def quasi_static_start(tau: float, h1: float, h2: float, h3: float, order: int = 2) -> tuple[float, float]:
    """(psi, psi') on the quasi-static manifold of the given order at ``tau`` (< 0), h2 in degrees."""
    h1v, h2, h3 = _check_h(h1, h2, h3)
    r = math.radians(h2)
    if int(order) not in (0, 1, 2):
        raise ValueError(f"order = {order!r} must be 0, 1 or 2")
    psi, dpsi = _start_state(float(tau), h1v, math.cos(r), math.sin(r), h3, int(order), _FD_STEP)
    return float(psi), float(dpsi)


def min_normal_force(
    h1: float,
    h2: float,
    h3: float,
    settings: FlypastSettings | None = None,
    *,
    stop_at_loss: bool = False,
) -> FlypastRun:
    """Run one flypast at (h1, h2 [deg], h3) and return the minimum contact force over it.

    ``stop_at_loss=True`` stops at the first ``N <= 0`` (enough to decide contact loss; the reported
    minimum is then only an upper bound of the true one). Otherwise the minimum of ``N`` of the
    constrained motion is continuous in ``h1``, also where it is negative.
    """
    h1v, h2, h3 = _check_h(h1, h2, h3)
    assert h1v is not None
    st = settings or FlypastSettings()
    r = math.radians(h2)
    c2, s2 = math.cos(r), math.sin(r)
    tau0 = -float(st.start_time)
    psi0, w0 = _start_state(tau0, h1v, c2, s2, h3, int(st.start_order), _FD_STEP)
    nmin, tmin, nsteps, tau_reached, code = _flypast_run(
        FlypastPoint(h1v, c2, s2, h3),
        FlypastStart(tau0, psi0, w0),
        FlypastRunSettings(
            float(st.end_time),
            float(st.rtol),
            float(st.atol),
            int(st.samples_per_step),
            float(st.max_step),
            int(st.max_steps),
            bool(stop_at_loss),
            bool(st.certify_tail),
        ),
        dop853_tableau(),
    )
    ok = status_success(code) and math.isfinite(nmin)
    return FlypastRun(
        h1=h1v,
        h2=h2,
        h3=h3,
        min_normal_force=float(nmin) if ok else math.nan,
        tau_at_min=float(tmin),
        tau_end=float(tau_reached),
        n_steps=int(nsteps),
        status=status_label(code),
        success=bool(ok),
    )


class SolveFailed(RuntimeError):
    """A flypast run failed inside a threshold search (the message names h1 and the status)."""


class CachedIndicator:
    """A continuous signed contact indicator g(h1) at fixed other parameters, for the root search.

    ``run(h1, stop_at_loss)`` returns ``(value, success, status)``; ``value > 0`` iff contact is kept.
    Counts runs, caches full runs (a stopped run that kept contact is a full run), raises
    :class:`SolveFailed` on a failed run.
    """

    def __init__(self, run: Callable[[float, bool], tuple[float, bool, str]]) -> None:
        self._run = run
        self.runs = 0
        self._full: dict[float, float] = {}

    def __call__(self, h1: float, stop_at_loss: bool = False) -> float:
        h1 = float(h1)
        if h1 in self._full:
            return self._full[h1]
        self.runs += 1
        value, ok, status = self._run(h1, stop_at_loss)
        if not ok:
            raise SolveFailed(f"flypast run failed at h1 = {h1:.6g}: {status}")
        if value > 0.0 or not stop_at_loss:  # a kept run is exact either way
            self._full[h1] = value
        return value


def _bracketed_root(fun: CachedIndicator, a: float, b: float, xtol: float) -> float:
    """Root of the continuous indicator g(h1) between a and b, where contact is kept at one end only."""
    fa, fb = fun(a), fun(b)
    if fa == 0.0 or fb == 0.0:
        return a if fa == 0.0 else b
    if (fa > 0.0) == (fb > 0.0):  # a stopped run said lost, the full run grazes zero: root at that end
        return a if abs(fa) < abs(fb) else b
    from scipy.optimize import brentq

    return float(brentq(fun, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps, maxiter=200))


def _loss_between(fun: CachedIndicator, a: float, b: float) -> float | None:
    """Minimize g over [a, b] (a scan local minimum); an h1 where contact is lost, if any."""
    from scipy.optimize import minimize_scalar

    res = minimize_scalar(fun, bounds=(a, b), method="bounded", options={"xatol": 1e-4, "maxiter": 40})
    return float(res.x) if res.fun <= 0.0 else None


@dataclass(frozen=True)
class RootSearch:
    """Result of :func:`outermost_root_search`."""

    roots: tuple[float, ...]
    """Every root resolved, ascending (only the outermost unless ``all_roots``)."""
    success: bool
    message: str
    kept_down_to: float = math.nan
    """When no root was found because contact is kept at every scan point: the lowest of them [-]."""


def outermost_root_search(fun: CachedIndicator, scan: ScanSettings, *, all_roots: bool = False) -> RootSearch:
    """The outermost root in h1 of a continuous contact indicator g(h1) (contact kept iff g > 0).

    Scans down from ``scan.h1_max`` (doubled up to 64 while contact is lost there) with steps
    ``clamp(g / scan_slope, scan_step_min, scan_step_max)`` (runs stopped at the first loss), minimizes g
    wherever three consecutive kept scan points show a local minimum (a loss island between them), and
    refines the first sign change by Brent's method on full runs. ``all_roots=True`` scans on down to
    ``scan.h1_min`` and returns every root it resolves.
    """
    roots: list[float] = []
    h = scan.h1_max
    try:
        v = fun(h, stop_at_loss=True)
        while v <= 0.0:
            h *= 2.0
            if h > 64.0:
                return RootSearch((), False, "contact lost up to h1 = 64")
            v = fun(h, stop_at_loss=True)
        kept_run: list[tuple[float, float]] = [(h, v)]  # consecutive kept scan points, descending h1
        while True:
            kept = v > 0.0
            step = (
                min(scan.scan_step_max, max(scan.scan_step_min, v / scan.scan_slope))
                if kept
                else scan.scan_step_max
            )
            h_next = h - step
            if h_next < scan.h1_min:
                break
            v_next = fun(h_next, stop_at_loss=True)
            if kept != (v_next > 0.0):
                roots.append(_bracketed_root(fun, h_next, h, scan.xtol))
                if not all_roots:
                    break
                kept_run = []
            if v_next > 0.0:
                kept_run.append((h_next, v_next))
                if len(kept_run) >= 3 and kept_run[-2][1] < min(kept_run[-3][1], kept_run[-1][1]):
                    lo, mid, hi = kept_run[-1][0], kept_run[-2][0], kept_run[-3][0]
                    h_lost = _loss_between(fun, lo, hi)
                    if h_lost is not None:  # a loss island between scan points: bracket it by kept ones
                        above, below = (mid, lo) if h_lost < mid else (hi, mid)
                        roots.append(_bracketed_root(fun, h_lost, above, scan.xtol))
                        if not all_roots:
                            break
                        roots.append(_bracketed_root(fun, below, h_lost, scan.xtol))
            h, v = h_next, v_next
    except SolveFailed as exc:
        return RootSearch(tuple(sorted(roots)), False, str(exc))
    if not roots:
        return RootSearch((), False, f"contact kept down to h1 = {h:.4g}: no root found", kept_down_to=h)
    return RootSearch(tuple(sorted(roots)), True, "ok")


def h1_threshold(
    h3: float, h2: float, settings: ThresholdSettings | None = None, *, all_roots: bool = False
) -> Threshold:
    """Outermost root h1*(h3, h2 [deg]) of the minimum contact force over a flypast.

    Contact is kept for every ``h1 > h1*`` and lost at ``h1 = h1*`` (and just below). With
    ``all_roots=True`` the scan continues down to ``settings.h1_min`` and ``roots`` lists every sign
    change of ``min N`` it resolves (so contact is lost below the lowest root when their number is odd).
    """
    _, h2, h3 = _check_h(None, h2, h3)
    st = settings or ThresholdSettings()

    def run(h1: float, stop_at_loss: bool) -> tuple[float, bool, str]:
        r = min_normal_force(h1, h2, h3, st.flypast, stop_at_loss=stop_at_loss)
        return r.min_normal_force, r.success, r.status

    fun = CachedIndicator(run)
    res = outermost_root_search(fun, st, all_roots=all_roots)
    h1s = res.roots[-1] if res.success else math.nan
    return Threshold(h3, h2, h1s, res.roots, fun.runs, res.success, res.message)
