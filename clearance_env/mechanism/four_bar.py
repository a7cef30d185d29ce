r"""Closed forms of the crank-rocker four-bar: the clearance-joint terms at A and the nominal analysis.

Model and assumptions
---------------------
Planar, rigid links, ideal joints except the clearance joint, no gravity, no friction in the nominal
analysis, crank driven at constant speed ``omega`` (``theta = omega t``). Notation and frames of
:class:`clearance_env.params.FourBar` (docs/conventions.md): O2 at the origin, O4 at ``(l1, 0)``; crank
O2->A (length l2), coupler A->B (l3), rocker O4->B (l4); ``J`` rotates a vector by +90 deg, ``a x b =
a_x b_y - a_y b_x``. Counterweights are lumped into the body that carries them (mass, centre of mass,
centroidal inertia: :func:`lumped_bodies`).

The dyad seen from the journal
------------------------------
Let ``q`` be the centre of the coupler's journal at A (``q = p + x``, ``p = l2 (cos theta, sin theta)`` the
crank pin, ``x`` the clearance offset; ``q = p`` in the nominal mechanism). The coupler and the rocker close on
the two circles ``|B - q| = l3``, ``|B - O4| = l4``. With ``d = O4 - q``, ``D = |d|``, ``e = d / D``::

    a = (l3^2 - l4^2 + D^2) / (2 D),   h = sqrt(l3^2 - a^2),   u = B - q = a e + sigma h J e,   w = B - O4 = u - d

``sigma = +1`` (branch ``"open"``: ``d x u = sigma h D > 0``, B to the left of q->O4) or ``-1`` (``"crossed"``).
Only arithmetic and ``sqrt``. The coupler angle is that of ``u``, the rocker angle that of ``w``.

Velocities. Differentiating ``B = q + u = O4 + w`` with ``u' = phi' J u``, ``w' = psi' J w``:
``q' + phi' J u = psi' J w``. Dotting with ``w`` and with ``u`` (``(J u).w = u x w = c``, ``c = d x u =
sigma h D``)::

    phi' = g . q',   g = -w / c;        psi' = k . q',   k = -u / c

Accelerations, from ``q'' + phi'' J u - phi'^2 u = psi'' J w - psi'^2 w`` dotted the same way, with
``b = phi'^2 u - psi'^2 w``::

    phi'' = g . q'' + kappa_c,  kappa_c = (b . w) / c;     psi'' = k . q'' + kappa_r,  kappa_r = (b . u) / c

Generalized inertia and bias at A (Lagrange, ``q`` as the coordinates)
---------------------------------------------------------------------
The crank is prescribed, so the coupler (with its counterweights: mass ``m_c``, centre of mass ``r_G`` from
``q``, ``d_G = J r_G``, moment of inertia ``I_A`` about ``q``) and the rocker (with its counterweights: only its
moment of inertia ``I_O4`` about the fixed pivot O4 matters) form a two-degree-of-freedom system with
coordinates ``q``. With ``v_G = q' + phi' d_G``::

    T = 1/2 m_c |v_G|^2 + 1/2 I_G phi'^2 + 1/2 I_O4 psi'^2 = 1/2 q'^T M(q) q',
    M = m_c I + m_c (d_G g^T + g d_G^T) + I_A g g^T + I_O4 k k^T            (I_A = I_G + m_c |r_G|^2)

The only force that works on this subsystem is the force ``F`` on the coupler from the crank at ``q``
(O4 is fixed). Lagrange's equations, written by virtual power
(``F = (dv_G/dq')^T m_c a_G + g I_G phi'' + k I_O4 psi''`` with ``a_G = q'' + phi'' d_G - phi'^2 r_G``), give::

    F = M(q) q'' + h(q, q'),    h = m_c (kappa_c d_G - phi'^2 r_G) + I_A kappa_c g + I_O4 kappa_r k      (1)

the structure of the slider-crank's :func:`clearance_env.nominal.coupler_terms` with its slider term
``m4 (1, t)(1, t)^T`` replaced by the rocker's ``I_O4 k k^T``. Unlike the slider-crank, ``M`` depends on both
``q_x`` and ``q_y`` (through ``d``), and ``h`` on both velocity components. ``g`` is also the rate of the
coupler's rotation relative to the (prescribed) crank per unit journal velocity, which the joint friction needs.

Nominal analysis (Newton-Euler, :func:`four_bar_nominal`)
---------------------------------------------------------
With ``q = p`` (``p' = omega J p``, ``p'' = -omega^2 p``) the kinematics above give every body's motion. The
reactions (force on the second body from the first: O2 on the crank from the ground, A on the coupler from the
crank, B on the rocker from the coupler, O4 on the rocker from the ground) follow from Newton-Euler per link,
independently of (1): the rocker's moment about the fixed O4, ``w x F_B = I_O4 psi''``, and the coupler's about
A, ``u x F_B = -(I_G3 phi'' + r_G x m_c a_G3)``, give ``F_B`` (a 2x2 solve, determinant ``-c``); then
``F_A = F_B + m_c a_G3``, ``F_O4 = m_4 a_G4 - F_B``, ``F_O2 = m_2 a_G2 + F_A`` and the driving torque
``tau = p x F_A`` (the crank turns at constant speed about the fixed O2). The shaking force on the ground is
``-(F_O2 + F_O4)``, the shaking moment about O2 ``-(tau + l1 F_O4,y)``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numba import njit
from numba.extending import register_jitable
from numpy.typing import ArrayLike, NDArray

from ..nominal import MohrCircle, PointMotion, mohr_circle
from ..params import Counterweight, FourBar

__all__ = [
    "BODIES",
    "JOINTS",
    "FourBarNominal",
    "LumpedBody",
    "four_bar_closed",
    "four_bar_dyad",
    "four_bar_nominal",
    "four_bar_pin_force_and_rate",
    "four_bar_terms",
    "lumped_bodies",
]

FloatArray = NDArray[np.float64]

BODIES = ("crank", "coupler", "rocker")
"""Moving bodies of the four-bar, in index order."""
JOINTS = ("O2", "A", "B", "O4")
"""Revolute joints of the four-bar: (ground, crank), (crank, coupler), (coupler, rocker), (ground, rocker)."""


@dataclass(frozen=True)
class LumpedBody:
    """A moving body with its counterweights lumped in: mass, centre of mass in the body frame, inertia."""

    mass: float
    """Mass [kg]."""
    com_x: float
    """Centre of mass along the body's x axis from its frame origin (first joint) [m]."""
    com_y: float
    """Centre of mass perpendicular to the body's x axis [m]."""
    inertia: float
    """Moment of inertia about the (lumped) centre of mass [kg m^2]."""

    @property
    def inertia_origin(self) -> float:
        """Moment of inertia about the body frame's origin (its first joint) [kg m^2]."""
        return self.inertia + self.mass * (self.com_x**2 + self.com_y**2)


def lumped_bodies(fourbar: FourBar, counterweights: Iterable[Counterweight] = ()) -> tuple[LumpedBody, ...]:
    """Crank, coupler and rocker with their counterweights lumped in (a counterweight sits at ``(a, b)`` from the
    body's own centre of mass, in the body frame)."""
    if not isinstance(fourbar, FourBar):
        raise ValueError(f"fourbar = {fourbar!r} must be a FourBar")
    cws = tuple(counterweights)
    for i, cw in enumerate(cws):
        if not isinstance(cw, Counterweight):
            raise ValueError(f"counterweights[{i}] = {cw!r} must be a Counterweight")
        if cw.body not in BODIES:
            raise ValueError(
                f"counterweights[{i}].body = {cw.body!r} is not a moving body of the four-bar; "
                f"allowed: {BODIES}"
            )
    out = []
    for name in BODIES:
        m0 = getattr(fourbar, f"{name}_mass")
        c0x, c0y = getattr(fourbar, f"{name}_com")
        points = [(m0, c0x, c0y)] + [(cw.mass, c0x + cw.a, c0y + cw.b) for cw in cws if cw.body == name]
        mass = sum(p[0] for p in points)
        cx = sum(p[0] * p[1] for p in points) / mass
        cy = sum(p[0] * p[2] for p in points) / mass
        inertia = getattr(fourbar, f"{name}_inertia") + sum(
            p[0] * ((p[1] - cx) ** 2 + (p[2] - cy) ** 2) for p in points
        )
        out.append(LumpedBody(mass, cx, cy, inertia))
    return tuple(out)


def four_bar_closed(fourbar: FourBar, counterweights: Iterable[Counterweight] = ()) -> np.ndarray:
    """Kind 2's ``closed`` array (float64): ``(l2, l3, l4, l1, sigma, m_c, com_x, com_y, I_A, I_O4)``.

    ``closed[1:]`` are the parameters of :func:`four_bar_terms` after the journal state, in order: coupler and
    rocker lengths, ground length, branch sign, then the coupler with its counterweights (mass, centre of mass in
    the coupler frame from A, moment of inertia about A) and the rocker's moment of inertia about O4 with its
    counterweights. Counterweights on the crank do not enter (the crank is prescribed).
    """
    _, coupler, rocker = lumped_bodies(fourbar, counterweights)
    return np.array(
        [
            fourbar.crank_length,
            fourbar.coupler_length,
            fourbar.rocker_length,
            fourbar.ground_length,
            fourbar.sigma,
            coupler.mass,
            coupler.com_x,
            coupler.com_y,
            coupler.inertia_origin,
            rocker.inertia_origin,
        ],
        dtype=np.float64,
    )


@register_jitable
def four_bar_dyad(qx, qy, coupler_length, rocker_length, ground_length, sigma):  # type: ignore[no-untyped-def]
    """The coupler-rocker dyad closed from the journal ``q``: ``(u_x, u_y, w_x, w_y, c)``.

    ``u = B - q``, ``w = B - O4`` and ``c = u x w`` (``sigma h D``, the sign of the branch); NaN (real input) where
    the two circles do not meet. Pure arithmetic and ``sqrt``; a plain Python function that numba also compiles
    inline where a jitted function (``njit(four_bar_terms)``) calls it.
    """
    dx = ground_length - qx
    dy = -qy
    d2 = dx * dx + dy * dy
    dist = np.sqrt(d2)
    along = (coupler_length * coupler_length - rocker_length * rocker_length + d2) / (2.0 * dist)
    height = sigma * np.sqrt(coupler_length * coupler_length - along * along)
    ex = dx / dist
    ey = dy / dist
    ux = along * ex - height * ey
    uy = along * ey + height * ex
    return ux, uy, ux - dx, uy - dy, height * dist


def four_bar_terms(  # type: ignore[no-untyped-def]
    qx,
    qy,
    vx,
    vy,
    coupler_length,
    rocker_length,
    ground_length,
    sigma,
    mass,
    com_x,
    com_y,
    inertia_a,
    inertia_o4,
):
    """Generalized inertia ``M`` and bias ``h`` of eq. (1) at journal centre ``q`` and velocity ``q'``.

    Returns ``(M11, M12, M22, h_x, h_y, j_x, j_y)``; ``(j_x, j_y) = g`` is the coupler's angular rate per unit
    journal velocity (``phi' = g . q'``). Arguments after the state are ``four_bar_closed(...)[1:]``. Pure
    arithmetic and ``sqrt`` only: floats, arrays, complex arrays and numba's nopython mode all work.
    """
    ux, uy, wx, wy, c = four_bar_dyad(qx, qy, coupler_length, rocker_length, ground_length, sigma)
    gx = -wx / c
    gy = -wy / c
    kx = -ux / c
    ky = -uy / c
    phid = gx * vx + gy * vy
    psid = kx * vx + ky * vy
    bx = phid * phid * ux - psid * psid * wx
    by = phid * phid * uy - psid * psid * wy
    kap_c = (bx * wx + by * wy) / c
    kap_r = (bx * ux + by * uy) / c
    # centre of mass of coupler + counterweights from q in the fixed frame, and its +90 deg rotation
    cphi = ux / coupler_length
    sphi = uy / coupler_length
    rgx = com_x * cphi - com_y * sphi
    rgy = com_x * sphi + com_y * cphi
    dgx = -rgy
    dgy = rgx
    m11 = mass + 2.0 * mass * dgx * gx + inertia_a * gx * gx + inertia_o4 * kx * kx
    m12 = mass * (dgx * gy + gx * dgy) + inertia_a * gx * gy + inertia_o4 * kx * ky
    m22 = mass + 2.0 * mass * dgy * gy + inertia_a * gy * gy + inertia_o4 * ky * ky
    w2 = phid * phid
    hx = mass * (kap_c * dgx - w2 * rgx) + inertia_a * kap_c * gx + inertia_o4 * kap_r * kx
    hy = mass * (kap_c * dgy - w2 * rgy) + inertia_a * kap_c * gy + inertia_o4 * kap_r * ky
    return m11, m12, m22, hx, hy, gx, gy


_COMPLEX_STEP = 1e-30


def four_bar_pin_force_and_rate(
    fourbar: FourBar, counterweights: Iterable[Counterweight], omega: float, theta: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Nominal force at A on the coupler from the crank ``R`` [N] and its time derivative ``dR/dt`` [N/s], ``(n, 2)``.

    ``R = M(p) p'' + h(p, p')`` (eq. (1) at ``q = p``); the derivative is exact to rounding, by the complex step
    in ``theta`` through :func:`four_bar_terms` (as :func:`clearance_env.nominal.bearing_force_and_rate` does for
    the slider-crank).
    """
    closed = four_bar_closed(fourbar, counterweights)
    omega = float(omega)
    if not (np.isfinite(omega) and omega > 0.0):
        raise ValueError(f"omega = {omega!r} must be a finite crank speed > 0 rad/s")
    th = np.asarray(theta, dtype=np.float64)
    if th.ndim != 1 or th.size == 0 or not np.all(np.isfinite(th)):
        raise ValueError(f"theta must be a non-empty 1-D array of finite crank angles, got shape {th.shape}")
    z = th + 1j * _COMPLEX_STEP
    px, py = closed[0] * np.cos(z), closed[0] * np.sin(z)
    vx, vy = -omega * py, omega * px
    ax, ay = -(omega**2) * px, -(omega**2) * py
    m11, m12, m22, hx, hy, _, _ = four_bar_terms(px, py, vx, vy, *closed[1:])
    fx = m11 * ax + m12 * ay + hx
    fy = m12 * ax + m22 * ay + hy
    rate = omega / _COMPLEX_STEP
    return np.stack([fx.real, fy.real], -1), np.stack([fx.imag * rate, fy.imag * rate], -1)


_four_bar_terms_jit = njit(cache=True)(four_bar_terms)


@dataclass(frozen=True)
class FourBarNominal:
    """Kinematics and inverse dynamics of the zero-clearance four-bar over crank angles.

    Forces are ``(n, 2)`` in the fixed frame [N], each the force on the joint's second body from its first;
    torques and moments ``(n,)`` [N m]. Body arrays ``(n, 3, ...)`` are in the order crank, coupler, rocker.
    """

    crank_angle: FloatArray
    """theta [rad]."""
    omega: float
    """Crank speed [rad/s]."""
    pin_a: PointMotion
    """A, the crank pin (= the coupler's journal centre in the nominal mechanism)."""
    pin_b: PointMotion
    """B, the coupler-rocker joint."""
    angle: FloatArray
    """(n, 3) angles of the body frames' x axes from +x: theta, phi (A->B), psi (O4->B) [rad]."""
    angular_velocity: FloatArray
    """(n, 3) [rad/s]."""
    angular_acceleration: FloatArray
    """(n, 3) [rad/s^2]."""
    com: tuple[PointMotion, PointMotion, PointMotion]
    """Centres of mass of the bodies with their counterweights lumped in."""
    poses: FloatArray
    """(n, 3, 3): (x, y, angle) of each body frame's origin (O2, A, O4) [m, rad]."""
    joint_forces: dict[str, FloatArray]
    """``"O2"``, ``"A"``, ``"B"``, ``"O4"``: force on the second body from the first, ``(n, 2)`` [N]."""
    driving_torque: FloatArray
    """Torque the motor applies to the crank [N m]."""
    shaking_force: FloatArray
    """Resultant force the mechanism exerts on the ground, ``-(F_O2 + F_O4)`` [N]."""
    shaking_moment: FloatArray
    """Moment about O2 the mechanism (motor included) exerts on the ground, ``-(tau + l1 F_O4,y)`` [N m]."""
    kinetic_energy: FloatArray
    """Total kinetic energy [J]."""
    transmission_angle: FloatArray
    """Angle between the coupler (B - A) and the rocker (B - O4) at B, in (0, pi) [rad]."""
    generalized_inertia: FloatArray
    """Haines' generalized inertia ``M(theta)`` at A, ``(n, 2, 2)`` [kg] (eq. (1))."""
    mohr: MohrCircle


# columns of the nominal kernel's output rows
_P, _B, _G2, _G3, _G4 = 0, 6, 12, 18, 24  # each: position (2), velocity (2), acceleration (2)
_PHI, _PSI, _PHID, _PSID, _PHIDD, _PSIDD = 30, 31, 32, 33, 34, 35
_FO2, _FA, _FB, _FO4, _TAU, _KIN, _MU, _M = 36, 38, 40, 42, 44, 45, 46, 47  # _M: M11, M12, M22
_NCOL = 50


@register_jitable
def _body_point(out, i, col, ox, oy, ovx, ovy, oax, oay, c, s, w, alpha, cx, cy):  # type: ignore[no-untyped-def]
    """Motion of the body-frame point (cx, cy) of a body at angle (cos, sin) = (c, s), rate w, acceleration
    alpha, whose frame origin moves as (o, o', o''), into ``out[i, col:col + 6]``; returns r = point - origin."""
    rx = cx * c - cy * s
    ry = cx * s + cy * c
    out[i, col] = ox + rx
    out[i, col + 1] = oy + ry
    out[i, col + 2] = ovx - w * ry
    out[i, col + 3] = ovy + w * rx
    out[i, col + 4] = oax - alpha * ry - w * w * rx
    out[i, col + 5] = oay + alpha * rx - w * w * ry
    return rx, ry


@njit(cache=True)
def _nominal_kernel(geometry, bodies, omega, theta, out):  # type: ignore[no-untyped-def]
    """The nominal analysis per crank angle (module docstring), into the rows of ``out`` (n, _NCOL).

    ``geometry = (l2, l3, l4, l1, sigma)``; ``bodies`` (3, 5): per body (mass, com_x, com_y, inertia about the
    centre of mass, inertia about the frame origin), counterweights lumped in.
    """
    l2, l3, l4, l1, sigma = geometry[0], geometry[1], geometry[2], geometry[3], geometry[4]
    m2, c2x, c2y, i2 = bodies[0, 0], bodies[0, 1], bodies[0, 2], bodies[0, 3]
    m3, c3x, c3y, i3, i3a = bodies[1, 0], bodies[1, 1], bodies[1, 2], bodies[1, 3], bodies[1, 4]
    m4, c4x, c4y, i4, i4o = bodies[2, 0], bodies[2, 1], bodies[2, 2], bodies[2, 3], bodies[2, 4]
    w2 = omega * omega
    for i in range(theta.size):
        cth = np.cos(theta[i])
        sth = np.sin(theta[i])
        px, py = l2 * cth, l2 * sth
        pvx, pvy = -omega * py, omega * px
        pax, pay = -w2 * px, -w2 * py
        ux, uy, wx, wy, c = four_bar_dyad(px, py, l3, l4, l1, sigma)
        phid = -(wx * pvx + wy * pvy) / c
        psid = -(ux * pvx + uy * pvy) / c
        bx = phid * phid * ux - psid * psid * wx - pax
        by = phid * phid * uy - psid * psid * wy - pay
        phidd = (bx * wx + by * wy) / c
        psidd = (bx * ux + by * uy) / c
        out[i, _P], out[i, _P + 1], out[i, _P + 2], out[i, _P + 3] = px, py, pvx, pvy
        out[i, _P + 4], out[i, _P + 5] = pax, pay
        c3, s3, c4, s4 = ux / l3, uy / l3, wx / l4, wy / l4
        _body_point(out, i, _B, l1, 0.0, 0.0, 0.0, 0.0, 0.0, c4, s4, psid, psidd, l4, 0.0)
        _body_point(out, i, _G2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, cth, sth, omega, 0.0, c2x, c2y)
        r3x, r3y = _body_point(out, i, _G3, px, py, pvx, pvy, pax, pay, c3, s3, phid, phidd, c3x, c3y)
        _body_point(out, i, _G4, l1, 0.0, 0.0, 0.0, 0.0, 0.0, c4, s4, psid, psidd, c4x, c4y)
        a3x, a3y = out[i, _G3 + 4], out[i, _G3 + 5]
        # Newton-Euler: rocker about the fixed O4, coupler about A, then the force balances
        m_o4 = i4o * psidd
        m_a = -(i3 * phidd + m3 * (r3x * a3y - r3y * a3x))
        fbx = (wx * m_a - m_o4 * ux) / c
        fby = (wy * m_a - m_o4 * uy) / c
        fax, fay = fbx + m3 * a3x, fby + m3 * a3y
        out[i, _FB], out[i, _FB + 1] = fbx, fby
        out[i, _FA], out[i, _FA + 1] = fax, fay
        out[i, _FO4] = m4 * out[i, _G4 + 4] - fbx
        out[i, _FO4 + 1] = m4 * out[i, _G4 + 5] - fby
        out[i, _FO2] = m2 * out[i, _G2 + 4] + fax
        out[i, _FO2 + 1] = m2 * out[i, _G2 + 5] + fay
        out[i, _TAU] = px * fay - py * fax
        v2 = out[i, _G2 + 2] ** 2 + out[i, _G2 + 3] ** 2
        v3 = out[i, _G3 + 2] ** 2 + out[i, _G3 + 3] ** 2
        v4 = out[i, _G4 + 2] ** 2 + out[i, _G4 + 3] ** 2
        out[i, _KIN] = 0.5 * (m2 * v2 + i2 * w2 + m3 * v3 + i3 * phid * phid + m4 * v4 + i4 * psid * psid)
        out[i, _PHI] = np.arctan2(uy, ux)
        out[i, _PSI] = np.arctan2(wy, wx)
        out[i, _PHID], out[i, _PSID], out[i, _PHIDD], out[i, _PSIDD] = phid, psid, phidd, psidd
        out[i, _MU] = np.arccos(min(1.0, max(-1.0, (ux * wx + uy * wy) / (l3 * l4))))
        m11, m12, m22, _, _, _, _ = _four_bar_terms_jit(
            px, py, 0.0, 0.0, l3, l4, l1, sigma, m3, c3x, c3y, i3a, i4o
        )
        out[i, _M], out[i, _M + 1], out[i, _M + 2] = m11, m12, m22


def _motion(out: np.ndarray, col: int) -> PointMotion:
    return PointMotion(out[:, col : col + 2], out[:, col + 2 : col + 4], out[:, col + 4 : col + 6])


def four_bar_nominal(
    fourbar: FourBar, counterweights: Iterable[Counterweight], omega: float, theta: ArrayLike
) -> FourBarNominal:
    """Closed-form nominal analysis of the four-bar at crank angles ``theta`` [rad].

    ``counterweights`` on any of ``"crank"``, ``"coupler"``, ``"rocker"``; ``omega`` the crank speed [rad/s].
    One compiled loop over the angles (numba, cached); the arrays of the result are views of its output rows.
    """
    cws = tuple(counterweights)
    lumped = lumped_bodies(fourbar, cws)
    omega = float(omega)
    if not (np.isfinite(omega) and omega > 0.0):
        raise ValueError(f"omega = {omega!r} must be a finite crank speed > 0 rad/s")
    th = np.ascontiguousarray(theta, dtype=np.float64)
    if th.ndim != 1 or th.size == 0 or not np.all(np.isfinite(th)):
        raise ValueError(f"theta must be a non-empty 1-D array of finite crank angles, got shape {th.shape}")
    l1 = fourbar.ground_length
    geometry = np.array(
        [fourbar.crank_length, fourbar.coupler_length, fourbar.rocker_length, l1, fourbar.sigma],
        dtype=np.float64,
    )
    bodies = np.array(
        [[b.mass, b.com_x, b.com_y, b.inertia, b.inertia_origin] for b in lumped], dtype=np.float64
    )
    n = th.size
    out = np.empty((n, _NCOL))
    _nominal_kernel(geometry, bodies, omega, th, out)

    inertia = np.empty((n, 2, 2))
    inertia[:, 0, 0], inertia[:, 0, 1], inertia[:, 1, 0], inertia[:, 1, 1] = (
        out[:, _M],
        out[:, _M + 1],
        out[:, _M + 1],
        out[:, _M + 2],
    )
    angle = np.stack([th, out[:, _PHI], out[:, _PSI]], -1)
    poses = np.empty((n, 3, 3))
    poses[:, 0, :2], poses[:, 1, :2], poses[:, 2, :2] = 0.0, out[:, _P : _P + 2], (l1, 0.0)
    poses[:, :, 2] = angle
    f_o2, f_o4, torque = out[:, _FO2 : _FO2 + 2], out[:, _FO4 : _FO4 + 2], out[:, _TAU]
    return FourBarNominal(
        crank_angle=th,
        omega=omega,
        pin_a=_motion(out, _P),
        pin_b=_motion(out, _B),
        angle=angle,
        angular_velocity=np.stack([np.full(n, omega), out[:, _PHID], out[:, _PSID]], -1),
        angular_acceleration=np.stack([np.zeros(n), out[:, _PHIDD], out[:, _PSIDD]], -1),
        com=(_motion(out, _G2), _motion(out, _G3), _motion(out, _G4)),
        poses=poses,
        joint_forces={"O2": f_o2, "A": out[:, _FA : _FA + 2], "B": out[:, _FB : _FB + 2], "O4": f_o4},
        driving_torque=torque,
        shaking_force=-(f_o2 + f_o4),
        shaking_moment=-(torque + l1 * f_o4[:, 1]),
        kinetic_energy=out[:, _KIN],
        transmission_angle=out[:, _MU],
        generalized_inertia=inertia,
        mohr=mohr_circle(inertia),
    )
