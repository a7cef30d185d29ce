r"""Simulated flypast: the rigid clearance simulator round ONE flypast, started in quasi-static contact.

Criterion
---------
Haines' chart and the compliant flypast problem (:mod:`clearance_env.haines.compliant`) freeze the flypast: a
nominal force linear in time, ``R(t) = R_u* u + Rdot_v* (t - t*) v``, and the generalized inertia ``M_A`` at
the flypast. The *simulated flypast* keeps everything else of the exact model (eq. 4.1 of
:mod:`clearance_env.rigid`): the true force history (its curvature a few ``T`` from the flypast),
``M_A(q)`` and ``h(q, q')`` at the journal's actual position, the journal's relative motion feeding back into
the bias force, the contact law with its compliance and damping, and the joint friction. For each flypast
``k`` of the revolution (:func:`clearance_env.haines.hparams.haines_parameters`) the rigid simulator runs on
the window

    t in [t*_k - b T_k, t*_k + a T_k],   b = min(before, f gap_prev / T_k),   a = min(after, f gap_next / T_k)

(``T_k`` the flypast's time scale, ``gap`` the time to the neighbouring flypasts, ``f`` =
``neighbour_fraction``, 1/2 by default: the window stops half way to the neighbours, which have windows of
their own), started in quasi-static contact. Contact is predicted lost for the design when it is lost in any
window. What the criterion leaves out is the history: the swing of the journal left over from the previous
flypast (steady running carries it over from one flypast to the next, and from one revolution to the next).

Quasi-static start
------------------
At the start time ``t0`` the journal is pressed on the pin along the nominal force ``R`` (``u = R / |R|``, the
force on the coupler from the pin): ``x = -rho w``, ``w = (cos beta, sin beta)``, ``rho = e + delta``.

*Order 1.* The rates are those of the static path, ``rho' = d delta_s / dt = (d delta_s / dF) dR/dt . u``
(``delta_s(F)`` the law's static penetration: ``F / k`` Kelvin-Voigt, ``(F / K)^(1/n)`` Lankarani-Nikravesh)
and ``beta' = alpha'`` (the force direction's rate, ``alpha' = (u x dR/dt) / |R|``), i.e.
``x' = -rho' w - rho alpha' w_perp``; ``rho`` and ``beta`` then solve the force balance of eq. (4.1) with zero
relative acceleration::

    Q(x, x') = M_A(q) (p'' + x'') + h(q, q'),     x'' = 0,   q = p + x,  q' = p' + x'

where ``Q = F_c + (0, j r_p F_t)`` is the generalized contact force of the law (normal damper at the path's
rate, eq. 32's tangential damper, friction and its moment all included), by Newton's method on
``(rho, beta)`` (forward-difference Jacobian) to ``|Q - M_A (p'' + x'') - h| <= 1e-12 |R|``. Without damping
and friction this is ``beta = alpha``, ``delta = delta_s(|R|)`` up to the ``O(e / l)`` change of ``M_A`` and
``h`` with the offset; with them, the penetration carries the damper's share (``delta = (|R| - c rho') / k``
for Kelvin-Voigt) and the journal lags the force by the tangential force's angle. A law that cannot carry the
force at the path's rate (Lankarani-Nikravesh unloading faster than its floored impact speed allows) has no
such state: ``ValueError``.

*Order 2* (the default). The same balance with the relative acceleration ``x''`` and the rate ``x'`` of the
order-1 path (central differences over 1e-4 revolution). Order 1 leaves out ``M_A x''``, the journal's
acceleration round the pin along the quasi-static path, and so starts the contact and swing modes with that
force (a few 1e-4 of ``|R|`` at the reference). Measured at 15 T before the critical flypast of the original
and margin-1.4 designs (k = 1e8 and 1e10 N/m), against a run started at 30 T: the force differs by at most
1e-5 of ``|R|`` at order 2 (8e-5 in the first T at k = 1e10, the contact mode decaying), 4e-4 at order 1, 7e-3
for a static start with zero rates; the swing (direction of the journal) by 6e-6 rad, 1.3e-4 rad and 1.2e-2
rad (the tests).

Any joint
---------
At a clearance joint other than the slider-crank's A the same balance is solved with that joint's equations
(:func:`clearance_env.mechanism.general.joint_terms`: ``M_x (x'' + a) + h_x = F_c + r_p F_t g``, ``x`` the journal
centre on the joint's second body minus the pin centre on its first, ``R`` the nominal reaction on the second
body), and the window runs the rigid simulator with its clearance at that joint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .._validate import require_finite
from ..contact import ResolvedContact, contact_force, cycle_mean_inertia, resolve_contact
from ..mechanism.compiled import KIND_SLIDER_CRANK, CompiledMechanism
from ..mechanism.general import joint_terms, new_workspace
from ..nominal import bearing_force_and_rate, coupler_terms
from ..params import Scenario
from ..simulation.statistics import LOSS
from ._mechanism import mean_joint_load, scenario_mechanism

if TYPE_CHECKING:
    from ..rigid import IntegratorOptions
    from ..simulation.result import SimulationResult
    from .hparams import HainesAnalysis

__all__ = [
    "FlypastSimulation",
    "FlypastSimulationSettings",
    "SimulatedFlypastCriterion",
    "flypast_windows",
    "quasi_static_state",
    "simulate_flypast",
    "simulated_flypast_criterion",
]

_MAX_ITER = 100
_RESIDUAL_TOL = 1e-12
_FD_FRACTION = 1e-4
"""Central-difference step of the order-2 start as a fraction of a revolution."""


@dataclass(frozen=True)
class FlypastSimulationSettings:
    """Window of a simulated flypast, in units of the flypast's time scale ``T``."""

    before: float = 15.0
    """The run starts at most ``before`` T before the flypast [-], in (0, 1000]."""
    after: float = 25.0
    """The run ends at most ``after`` T after the flypast [-], in (0, 1000]."""
    neighbour_fraction: float = 0.5
    """The window also stops this fraction of the way to the neighbouring flypasts [-], in (0, 1]."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        for name in ("before", "after"):
            v = require_finite(f"{own}.{name}", getattr(self, name))
            if not 0.0 < v <= 1000.0:
                raise ValueError(
                    f"{own}.{name} = {v!r} must lie in (0, 1000] (units of the flypast time scale)"
                )
        f = require_finite(f"{own}.neighbour_fraction", self.neighbour_fraction)
        if not 0.0 < f <= 1.0:
            raise ValueError(f"{own}.neighbour_fraction = {f!r} must lie in (0, 1]")

    def as_dict(self) -> dict[str, float]:
        return {"before": self.before, "after": self.after, "neighbour_fraction": self.neighbour_fraction}


@dataclass(frozen=True)
class FlypastSimulation:
    """The rigid simulator over the window of one flypast."""

    index: int
    """Index of the flypast in the design's :class:`~clearance_env.haines.hparams.HainesAnalysis`."""
    crank_angle_deg: float
    """theta* [deg]."""
    time_scale: float
    """T [s] of the flypast."""
    window: tuple[float, float]
    """(tau_start, tau_end) of the run [-], in units of T from the flypast."""
    status: int
    """0 success, -1 the integration failed (see ``message``)."""
    message: str
    contact_lost: bool
    """A contact-loss event occurred in the window."""
    n_losses: int
    tau_first_loss: float
    """(t - t*) / T of the first loss [-] (NaN if none)."""
    min_contact_force: float
    """Minimum of F_n over the window [N] (0 once contact is lost)."""
    min_force_ratio: float
    """``min_contact_force`` over the mean nominal bearing force of the revolution [-]."""
    min_force_over_f0: float
    """``min_contact_force`` over the flypast's force scale F0 [-] (the compliant indicator's unit)."""
    nsteps: int
    free_flight_fraction: float = math.nan
    """Free-flight time over the window's length [-] (0 while contact is kept; NaN for a failed run)."""
    result: SimulationResult | None = field(default=None, repr=False, compare=False)
    """The simulation itself (time histories), when asked for."""

    @property
    def success(self) -> bool:
        return self.status == 0

    @property
    def contact_margin(self) -> float:
        """Signed, continuous margin of the window [-]: ``min_force_ratio`` while contact is kept,
        ``-free_flight_fraction`` once it is lost (both tend to 0 at the onset of a loss); -1 for a failed
        run (as :func:`clearance_env.robust.envelope.evaluate_envelope` counts one)."""
        if not self.success:
            return -1.0
        if self.contact_lost or self.free_flight_fraction > 0.0:
            return -self.free_flight_fraction
        return self.min_force_ratio

    def as_dict(self) -> dict[str, object]:
        """JSON-ready summary (no time histories)."""
        return {
            "index": self.index,
            "crank_angle_deg": self.crank_angle_deg,
            "time_scale": self.time_scale,
            "window": list(self.window),
            "status": self.status,
            "message": self.message,
            "contact_lost": self.contact_lost,
            "n_losses": self.n_losses,
            "tau_first_loss": None if math.isnan(self.tau_first_loss) else self.tau_first_loss,
            "min_contact_force": self.min_contact_force,
            "min_force_ratio": self.min_force_ratio,
            "min_force_over_f0": self.min_force_over_f0,
            "nsteps": self.nsteps,
            "free_flight_fraction": None
            if math.isnan(self.free_flight_fraction)
            else self.free_flight_fraction,
        }


@dataclass(frozen=True)
class SimulatedFlypastCriterion:
    """Every flypast of a design simulated; contact is predicted lost if it is lost in any window."""

    flypasts: tuple[FlypastSimulation, ...]

    @property
    def success(self) -> bool:
        return all(f.success for f in self.flypasts)

    @property
    def contact_lost_predicted(self) -> bool:
        """True when any window loses contact (or failed: no guarantee then)."""
        return any(f.contact_lost or not f.success for f in self.flypasts)

    @property
    def critical(self) -> FlypastSimulation:
        """The window with the first loss, else the smallest minimum force ratio."""
        lost = [f for f in self.flypasts if f.contact_lost]
        if lost:
            return min(lost, key=lambda f: f.tau_first_loss)
        return min(self.flypasts, key=lambda f: f.min_force_ratio)

    def as_dict(self) -> dict[str, object]:
        return {
            "contact_lost_predicted": self.contact_lost_predicted,
            "success": self.success,
            "critical": self.critical.index,
            "flypasts": [f.as_dict() for f in self.flypasts],
        }


def _resolved(scenario: Scenario, effective_mass: float | None) -> tuple[ResolvedContact, float]:
    m_eff = cycle_mean_inertia(scenario) if effective_mass is None else float(effective_mass)
    return resolve_contact(
        scenario.joint.contact, scenario.clearance, m_eff, scenario.joint.pin_radius
    ), m_eff


def _static_penetration_rate(contact: ResolvedContact, force: float, force_rate: float) -> float:
    """d delta_s / dt [m/s] of the law's static penetration under a force changing at ``force_rate``."""
    if contact.law == "ln":
        return contact.static_penetration(force) * force_rate / (contact.exponent * force)
    return force_rate / contact.stiffness


def _joint_terms(
    scenario: Scenario, cm: CompiledMechanism, ws: np.ndarray, t: float, x: np.ndarray, xd: np.ndarray
) -> tuple[float, ...] | None:
    """The equations of motion at the clearance joint at offset ``x``, rate ``xd`` and time ``t``.

    ``(m11, m12, m22, hx, hy, gx, gy, slip_rate, ax, ay)`` of the kernel contract
    (:func:`clearance_env.mechanism.general.joint_terms`): ``M_x (x'' + a) + h_x = F_c + r_p F_t g``,
    ``slip_rate`` the bodies' relative rotation rate; None where the mechanism cannot assemble with this offset.
    Kind 1 (the slider-crank at A) is eq. (4.1) of :mod:`clearance_env.rigid` with
    :func:`clearance_env.nominal.coupler_terms` in Python floats, ``a = p''`` the crank pin's acceleration and
    ``g = (0, j)`` (today's arithmetic); kinds 2 and 0 call the compiled kernel with the work array ``ws``.
    """
    omega = scenario.omega
    if cm.kind == KIND_SLIDER_CRANK:
        l2 = cm.closed[0]
        body = tuple(float(v) for v in cm.closed[1:])
        th = omega * t
        px, py = l2 * math.cos(th), l2 * math.sin(th)
        pvy = omega * px
        qy, vy = py + x[1], pvy + xd[1]
        sphi = (body[1] - qy) / body[0]
        if not abs(sphi) < 1.0:
            return None
        m11, m12, m22, hx, hy = coupler_terms(qy, vy, *body)
        j = -1.0 / (body[0] * math.sqrt(1.0 - sphi * sphi))
        return m11, m12, m22, hx, hy, 0.0, j, j * vy - omega, -omega * omega * px, -omega * omega * py
    ok, *terms = joint_terms(cm, t, omega, float(x[0]), float(x[1]), float(xd[0]), float(xd[1]), ws)
    values = tuple(float(v) for v in terms[:10])
    return values if ok and all(math.isfinite(v) for v in values) else None


def _nominal_load(
    scenario: Scenario, cm: CompiledMechanism, ws: np.ndarray, t: float
) -> tuple[np.ndarray, np.ndarray]:
    """Nominal reaction ``R`` at the clearance joint at time ``t`` and its rate ``dR/dt`` (complex step)."""
    if cm.kind == KIND_SLIDER_CRANK:
        r_vec, r_rate = (a[0] for a in bearing_force_and_rate(scenario, np.array([scenario.omega * t])))
        return r_vec, r_rate
    step = 1e-30
    zero = 0j
    _ok, m11, m12, m22, hx, hy, _gx, _gy, _s, ax, ay, _p = joint_terms(
        cm, t + 1j * step, scenario.omega, zero, zero, zero, zero, ws.copy()
    )
    r = np.array([m11 * ax + m12 * ay + hx, m12 * ax + m22 * ay + hy])
    return r.real, r.imag / step


def _first_order(
    scenario: Scenario,
    rc: ResolvedContact,
    t: float,
    acceleration: np.ndarray | None = None,
    rate: np.ndarray | None = None,
) -> np.ndarray:
    """The force balance at ``t`` solved for (rho, beta) (module docstring).

    ``acceleration``: the relative acceleration x'' assumed (None: 0); ``rate``: x' (None: the static path's,
    ``-rho' w - rho alpha' w_perp``).
    """
    cp = rc.params
    omega, r_p = scenario.omega, rc.pin_radius
    cm = scenario_mechanism(scenario)
    ws = new_workspace(cm, omega, t)
    r_vec, r_rate = _nominal_load(scenario, cm, ws, t)
    f = float(np.hypot(*r_vec))
    if not (math.isfinite(f) and f > 0.0):
        raise ValueError(f"the nominal bearing force vanishes at t = {t!r} s: no quasi-static contact there")
    u = r_vec / f
    f_rate = float(r_rate @ u)
    alpha_rate = float(u[0] * r_rate[1] - u[1] * r_rate[0]) / f
    rho_rate = _static_penetration_rate(rc, f, f_rate)
    k_lin = rc.linearized_stiffness(f)
    ax0, ay0 = (0.0, 0.0) if acceleration is None else (float(acceleration[0]), float(acceleration[1]))
    e = rc.clearance

    def residual(rho: float, beta: float) -> tuple[np.ndarray, np.ndarray]:
        w = np.array([math.cos(beta), math.sin(beta)])
        x = -rho * w
        xd = -rho_rate * w - rho * alpha_rate * np.array([-w[1], w[0]]) if rate is None else rate
        terms = _joint_terms(scenario, cm, ws, t, x, xd)
        if terms is None:
            return np.full(2, np.nan), np.concatenate([x, xd])
        m11, m12, m22, hx, hy, gx, gy, slip, ax, ay = terms
        pax, pay = ax + ax0, ay + ay0
        fx, fy, _fn, ft = contact_force(x[0], x[1], xd[0], xd[1], cp, 0.0, True, r_p * slip)
        res = np.array(
            [
                fx + gx * r_p * ft - (m11 * pax + m12 * pay + hx),
                fy + gy * r_p * ft - (m12 * pax + m22 * pay + hy),
            ]
        )
        return res, np.concatenate([x, xd])

    # Newton on (rho, beta) with a forward-difference Jacobian (any law: the damper and friction terms too)
    z = np.array([e + rc.static_penetration(f), math.atan2(u[1], u[0])])
    res, state = residual(*z)
    # converged: relative to the force, or at the floating-point floor of the penetration (rho ~ e resolves
    # penetrations to spacing(e) only; with a stiff contact, k_lin spacing(e) > 1e-12 f: 7e-10 N at 1e11 N/m)
    tol = max(_RESIDUAL_TOL * f, 4.0 * k_lin * float(np.spacing(z[0])))
    for _ in range(_MAX_ITER):
        if not np.all(np.isfinite(res)):
            break
        if float(np.hypot(*res)) <= tol:
            return state
        steps = (1e-7 * max(z[0] - e, f / k_lin), 1e-8)
        jac = np.empty((2, 2))
        for i, dz in enumerate(steps):
            zi = z.copy()
            zi[i] += dz
            jac[:, i] = (residual(*zi)[0] - res) / dz
        try:
            dz_newton = np.linalg.solve(jac, -res)
        except np.linalg.LinAlgError:
            break
        # damped: the penetration stays positive, the direction moves less than 0.1 rad a step
        lam = 1.0
        for _half in range(30):
            zn = z + lam * dz_newton
            if zn[0] > e and abs(zn[1] - z[1]) <= 0.1:
                rn, sn = residual(*zn)
                if np.all(np.isfinite(rn)) and np.hypot(*rn) < np.hypot(*res):
                    break
            lam *= 0.5
        else:
            break
        z, res, state = zn, rn, sn
    raise ValueError(
        f"no quasi-static contact state at t = {t!r} s (residual {float(np.hypot(*res)):.3g} N of a "
        f"{f:.4g} N force): the {rc.law!r} contact cannot carry the nominal force at the static path's "
        "penetration rate"
    )


def quasi_static_state(
    scenario: Scenario,
    t: float,
    *,
    order: int = 2,
    effective_mass: float | None = None,
    contact: ResolvedContact | None = None,
) -> np.ndarray:
    """Journal offset and rate ``(x0, x1, xd0, xd1)`` [m, m/s] in quasi-static contact at ``t`` (module doc).

    Parameters
    ----------
    scenario : Scenario
    t : float
        Time [s] (crank angle ``omega t``); the nominal bearing force must not vanish there.
    order : int
        1: the force balance with zero relative acceleration and the static path's rates; 2 (default): the
        balance with the relative acceleration and the rates of the order-1 path (central differences).
    effective_mass : float, optional
        m_eff [kg] of the default damping (None: the cycle mean of M0, as the simulator).
    contact : ResolvedContact, optional
        The resolved law (default: resolved from the scenario with ``effective_mass``).

    Returns
    -------
    numpy.ndarray
        The state, shape (4,).
    """
    t = require_finite("t", t)
    if order not in (1, 2):
        raise ValueError(f"order = {order!r} must be 1 or 2")
    rc = contact if contact is not None else _resolved(scenario, effective_mass)[0]
    if order == 1:
        return _first_order(scenario, rc, t)
    h = _FD_FRACTION * 2.0 * math.pi / scenario.omega
    xm, x0, xp = (_first_order(scenario, rc, t + s * h)[:2] for s in (-1.0, 0.0, 1.0))
    return _first_order(scenario, rc, t, (xp - 2.0 * x0 + xm) / (h * h), (xp - xm) / (2.0 * h))


def flypast_windows(
    analysis: HainesAnalysis, settings: FlypastSimulationSettings | None = None
) -> list[tuple[float, float]]:
    """``(tau_start, tau_end)`` of every flypast's window (module docstring), units of its own T."""
    st = settings or FlypastSimulationSettings()
    fps = analysis.flypasts
    rev = 2.0 * math.pi / analysis.omega
    angles = np.array([f.crank_angle for f in fps])
    out = []
    for k, f in enumerate(fps):
        gaps = np.mod(np.delete(angles, k) - f.crank_angle, 2.0 * math.pi) / analysis.omega
        gap_next = float(gaps.min()) if gaps.size else rev
        gap_prev = float((rev - gaps).min()) if gaps.size else rev
        t_scale = f.time_scale
        out.append(
            (
                -min(st.before, st.neighbour_fraction * gap_prev / t_scale),
                min(st.after, st.neighbour_fraction * gap_next / t_scale),
            )
        )
    return out


def simulate_flypast(
    scenario: Scenario,
    analysis: HainesAnalysis,
    index: int,
    settings: FlypastSimulationSettings | None = None,
    *,
    options: IntegratorOptions | None = None,
    effective_mass: float | None = None,
    samples_per_revolution: int = 8,
    keep_result: bool = False,
) -> FlypastSimulation:
    """The rigid simulator over the window of flypast ``index`` of ``analysis``, from quasi-static contact.

    Parameters
    ----------
    scenario : Scenario
        The design and operating point ``analysis`` was computed for.
    analysis : HainesAnalysis
        Its flypasts (:func:`clearance_env.haines.hparams.haines_parameters`).
    index : int
        Which flypast.
    settings : FlypastSimulationSettings, optional
        The window.
    options, effective_mass
        As for :func:`clearance_env.rigid.simulate_rigid`.
    samples_per_revolution : int
        Output samples (the statistics are event-located and do not depend on them).
    keep_result : bool
        Keep the :class:`~clearance_env.simulation.result.SimulationResult` (time histories).
    """
    from ..rigid import simulate_rigid_window

    if not 0 <= int(index) < len(analysis.flypasts):
        raise ValueError(f"index = {index!r} must lie in [0, {len(analysis.flypasts) - 1}] (the flypasts)")
    fp = analysis.flypasts[int(index)]
    tau0, tau1 = flypast_windows(analysis, settings)[int(index)]
    rc, m_eff = _resolved(scenario, effective_mass)
    t_star, t_scale = fp.crank_angle / scenario.omega, fp.time_scale
    t0, t1 = t_star + tau0 * t_scale, t_star + tau1 * t_scale
    try:
        y0 = quasi_static_state(scenario, t0, contact=rc)
    except ValueError as exc:
        return FlypastSimulation(
            int(index), fp.crank_angle_deg, t_scale, (tau0, tau1), -1, str(exc), False, 0, math.nan, math.nan,
            math.nan, math.nan, 0,
        )  # fmt: skip
    res = simulate_rigid_window(
        scenario,
        t0,
        t1,
        y0,
        samples_per_revolution=samples_per_revolution,
        options=options,
        effective_mass=m_eff,
    )
    losses = res.event_times[res.event_kinds == LOSS]
    st = res.statistics
    f_ref = mean_joint_load(scenario)
    return FlypastSimulation(
        index=int(index),
        crank_angle_deg=fp.crank_angle_deg,
        time_scale=t_scale,
        window=(tau0, tau1),
        status=res.status,
        message=res.message,
        contact_lost=bool(losses.size),
        n_losses=int(losses.size),
        tau_first_loss=float((losses[0] - t_star) / t_scale) if losses.size else math.nan,
        min_contact_force=st.min_contact_force,
        min_force_ratio=st.min_contact_force / f_ref,
        min_force_over_f0=st.min_contact_force / fp.force_scale,
        nsteps=res.nsteps,
        free_flight_fraction=st.free_flight_fraction if res.success else math.nan,
        result=res if keep_result else None,
    )


def simulated_flypast_criterion(
    scenario: Scenario,
    analysis: HainesAnalysis | None = None,
    settings: FlypastSimulationSettings | None = None,
    *,
    options: IntegratorOptions | None = None,
    effective_mass: float | None = None,
) -> SimulatedFlypastCriterion:
    """Simulate every flypast of the revolution (:func:`simulate_flypast`): loss predicted if a window loses.

    Examples
    --------
    >>> from clearance_env import preset
    >>> simulated_flypast_criterion(preset("paper")).contact_lost_predicted
    True
    """
    if analysis is None:
        from .hparams import haines_parameters

        analysis = haines_parameters(scenario)
    m_eff = cycle_mean_inertia(scenario) if effective_mass is None else float(effective_mass)
    return SimulatedFlypastCriterion(
        tuple(
            simulate_flypast(scenario, analysis, k, settings, options=options, effective_mass=m_eff)
            for k in range(len(analysis.flypasts))
        )
    )
