r"""One flypast of the exact rigid mechanism with a compliant contact, integrated by SciPy: an independent reference.

The compliant flypast problem (:mod:`clearance_env.haines.compliant`) freezes the generalized inertia and the
force rate at the flypast. This module integrates the same flypast without those simplifications: the exact
2-DOF model of the journal in the fixed frame,

    M_A(q) q'' + h(q, q') = F_c ,      q = p + x ,

with the crank prescribed (``p`` the crank pin, :func:`clearance_env.nominal.coupler_terms` for ``M_A`` and
``h``), Kelvin-Voigt contact ``F_c = -(k delta + c delta_dot) n`` applied bilaterally, and the first zero of
the switching function ``min(delta, delta + (c/k) delta_dot)`` located as a terminal event (the unilateral
motion is the same up to it). Time in units of the flypast's time scale ``T`` about the flypast time
``t* = theta* / omega``, offsets in units of ``e``. Start at ``tau = -tau_start`` pressed on the pin along the
nominal bearing force with the static penetration ``|R| / k`` and its rate (quasi-static contact, order 0).
SciPy's DOP853 (``rtol``, ``atol = rtol / 10``) shares no code with the package's compiled integrators.

Scope: law ``"kv"`` without friction (the normal law written here), any design and operating point. Used by
the compliant-flypast tests and ``python -m studies.compliant_vs_direct``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from ..contact import resolve_contact
from ..nominal import bearing_force_and_rate, coupler_body, coupler_terms
from ..params import Scenario

__all__ = ["mechanism_flypast_loss"]


def mechanism_flypast_loss(
    scenario: Scenario,
    theta_star: float,
    time_scale: float,
    m_eff: float,
    *,
    tau_start: float = 15.0,
    tau_end: float = 25.0,
    rtol: float = 1e-9,
) -> tuple[bool, float]:
    """Does the journal lose contact during the flypast at crank angle ``theta_star``?

    Parameters
    ----------
    scenario : Scenario
        Contact law ``"kv"`` without friction.
    theta_star : float
        Crank angle of the flypast [rad].
    time_scale : float
        The flypast's time scale ``T`` [s] (:attr:`clearance_env.haines.hparams.Flypast.time_scale`), > 0.
    m_eff : float
        Effective mass of the contact damping [kg] (normally :func:`clearance_env.contact.cycle_mean_inertia`).
    tau_start, tau_end : float
        The window ``[-tau_start, tau_end]`` in units of ``T``, both > 0.
    rtol : float
        SciPy's relative tolerance, in (0, 1e-3].

    Returns
    -------
    (bool, float)
        Whether contact is lost in the window, and the time of the loss in units of ``T`` (NaN if kept).
    """
    contact = scenario.joint.contact
    if contact.law != "kv" or contact.friction != 0.0:
        raise ValueError(
            f"scenario contact law = {contact.law!r}, friction = {contact.friction!r}: the direct flypast "
            "is written for law 'kv' without friction"
        )
    for name, value in (("time_scale", time_scale), ("m_eff", m_eff), ("tau_start", tau_start)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} = {value!r} must be finite and > 0")
    if not (math.isfinite(tau_end) and tau_end > 0.0):
        raise ValueError(f"tau_end = {tau_end!r} must be finite and > 0")
    if not (math.isfinite(rtol) and 0.0 < rtol <= 1e-3):
        raise ValueError(f"rtol = {rtol!r} must lie in (0, 1e-3]")
    mech, om, e = scenario.mechanism, scenario.omega, scenario.clearance
    body = coupler_body(mech, scenario.counterweight).as_tuple()
    rc = resolve_contact(contact, e, m_eff)
    k, c, l2, T = rc.stiffness, rc.damping, mech.crank_length, time_scale
    t_star = theta_star / om
    r0, rd0 = (a[0] for a in bearing_force_and_rate(scenario, np.array([om * (t_star - tau_start * T)])))
    rn = float(np.hypot(*r0))
    u = r0 / rn
    du = (rd0 - (rd0 @ u) * u) / rn
    x0 = -(e + rn / k) * u
    xd0 = -(rd0 @ u) / k * u - (e + rn / k) * du

    def rhs(tau: float, z: np.ndarray) -> list[float]:
        th = om * (t_star + tau * T)
        px, py = l2 * math.cos(th), l2 * math.sin(th)
        x, v = z[:2] * e, z[2:] * (e / T)
        m11, m12, m22, hx, hy = coupler_terms(py + x[1], om * px + v[1], *body)
        d = math.hypot(x[0], x[1])
        n = x / d
        fn = k * (d - e) + c * float(n @ v)
        fx, fy = -fn * n[0] - hx, -fn * n[1] - hy
        det = m11 * m22 - m12 * m12
        ax = (m22 * fx - m12 * fy) / det + om * om * px
        ay = (m11 * fy - m12 * fx) / det + om * om * py
        return [z[2], z[3], ax * T * T / e, ay * T * T / e]

    def switch(tau: float, z: np.ndarray) -> float:
        d = math.hypot(z[0], z[1])
        delta, rate = d - 1.0, (z[0] * z[2] + z[1] * z[3]) / d
        return min(delta, delta + c / (k * T) * rate)

    switch.terminal = True  # type: ignore[attr-defined]
    switch.direction = -1  # type: ignore[attr-defined]
    z0 = np.concatenate([x0 / e, xd0 * (T / e)])
    sol = solve_ivp(
        rhs, (-tau_start, tau_end), z0, method="DOP853", rtol=rtol, atol=0.1 * rtol, events=switch
    )
    if sol.status < 0:
        raise RuntimeError(f"direct flypast at theta* = {theta_star:.6g} rad failed: {sol.message}")
    return sol.status == 1, (float(sol.t_events[0][0]) if sol.status == 1 else math.nan)
