r"""Campbell diagram of the flexible model: link bending frequencies against crank harmonics (docs:
robust-design, "Dense verification").

Why: a flexible-link slider-crank is forced by the crank's harmonics ``n omega``; where one meets a bending
frequency of the links the elastic response, and with it the joint force, peaks. The per-revolution minimum
contact force is therefore *not* smooth in omega: it can dip over a band about ``2 zeta omega`` wide (the
half-power width of the resonance, ``zeta`` the modal damping ratio). This module predicts where such dips
can lie and how narrow they can be, and so fixes the speed resolution of the dense verification
(:mod:`clearance_env.robust.verify`).

Models (each from the FE matrices of :func:`clearance_env.flexible.build_flexible_model`, the same element,
mesh, material and counterweight as the simulation):

* **crank + coupler** (the first system mode): the crank beam clamped at O in its frame rotating at
  ``omega``, stiffness ``K + K_G(t) - omega^2 M_t`` (geometric stiffness of its nominal axial force, eq. A5
  of :mod:`clearance_env.flexible`, and the spin softening), carrying at its tip the coupler, counterweight
  and slider as a rigid body: the 2-by-2 fixed-frame mass matrix of that body for a displacement of A with
  B on its guide (``M_A = sum_i m_i J_i^T J_i + J_3 c c^T + m_4 g g^T``: ``c`` the coupler rotation and
  ``g`` the slider displacement per unit displacement of A), rotated into the crank frame. The joint is
  taken as a pin: the contact stiffness (>= 5e7 N/m at the preset) is 18 times the crank's tip stiffness
  ``3 EI / l2^3`` (2.8e6 N/m), so it shifts this mode by a few per cent at most;
* **coupler**, pinned at A and B in its frame, with the counterweight, stiffness
  ``K + K_G(t) - phi'^2 M_t`` (the circulatory ``phi'' G`` term is antisymmetric and left out of this
  symmetric eigenproblem).

Both depend on the crank angle (the tip mass turns relative to the crank; the axial forces vary over the
cycle), so each mode is a *band* ``[w_min(omega), w_max(omega)]`` over a revolution (36 frozen crank
angles). Crossing speeds of harmonic ``n`` with a band edge: ``omega = w_edge / n``. Modal damping is the
model's stiffness-proportional ``zeta_r = beta w_r / 2`` (``beta`` fixed by 2 % at the bare coupler's first
pinned-pinned mode), so the lowest mode is the least damped and the narrowest resonance; the contact
damping adds to it (neglected here: conservative for the step).

* **linkage** (every mechanism but the slider-crank: the flexible linkage model of
  :mod:`clearance_env.flexible_linkage`, e.g. the four-bar): the lowest mode of the whole linkage with its
  clearance joint taken as an ideal pin, from that model's own reduced matrices at the frozen crank angle
  (symmetric parts of its ``K`` and ``M``: geometric stiffness, spin softening and counterweights included) and
  its modal damping ``zeta_r = phi^T C_s phi / (2 w_r)`` (``phi`` mass-normalized, ``C_s`` the symmetric part of
  the damping matrix: every link's own stiffness-proportional ``beta``; the gyroscopic part is skew and drops
  out). Its links have different ``beta``, so the diagram's one ``beta`` is the smallest ``2 zeta_r / w_r`` over
  the frozen angles and speeds: ``zeta_min = beta w_min / 2`` is then at most the lowest mode's damping, and the
  step below no coarser than the narrowest resonance of that mode asks.

Step (the argument of the docs): a resonance of harmonic ``n`` with a mode ``w_r`` occupies, in omega,
the half-power band ``omega* (1 +- zeta_r)`` (``omega* = w_r / n``): relative width ``2 zeta_r`` whatever
``n``. A geometric speed grid of ratio ``1 + 2 zeta_min`` therefore puts a sample inside every half-power
band (a response within ``1/sqrt(2)`` of the peak), and the dip is then seen as a drop of the
minimum-force curve and refined to its minimum (:func:`clearance_env.robust.verify.refine_minimum`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from ..params import Scenario, SliderCrank

__all__ = ["CampbellDiagram", "campbell_diagram", "coupler_tip_mass", "crank_angles_modes", "linkage_modes"]

_ANGLES = 36


def _kinematics(scenario: Scenario, theta: np.ndarray) -> dict[str, np.ndarray]:
    """Nominal rigid kinematics at crank angles ``theta`` (the same formulas as the flexible model)."""
    mech, w = scenario.mechanism, scenario.omega
    l2, l3, s = mech.crank_length, mech.coupler_length, mech.offset
    px, py = l2 * np.cos(theta), l2 * np.sin(theta)
    vy = w * px
    ax, ay = -w * w * px, -w * w * py
    sphi = (s - py) / l3
    cphi = np.sqrt(1.0 - sphi * sphi)
    phid = -vy / (l3 * cphi)
    phidd = (-ay / l3 + sphi * phid * phid) / cphi
    abx = ax - l3 * (phidd * sphi + phid * phid * cphi)
    return {
        "theta": theta,
        "phi": np.arctan2(sphi, cphi),
        "phid": phid,
        "phidd": phidd,
        "aox": cphi * ax + sphi * ay,
        "aoy": -sphi * ax + cphi * ay,
        "abx": abx,
    }


def coupler_tip_mass(scenario: Scenario, phi: float) -> np.ndarray:
    """2-by-2 fixed-frame mass matrix of the rigid coupler + counterweight + slider for a displacement of
    the crank pin A, with B on its guide (module docstring), at coupler angle ``phi`` [rad]."""
    mech, cw = scenario.mechanism, scenario.counterweight
    l3 = mech.coupler_length
    c, s = math.cos(phi), math.sin(phi)
    rot = np.array([[c, -s], [s, c]])
    lx, ly = rot @ np.array([l3, 0.0])  # A -> B, fixed frame
    crot = np.array([0.0, -1.0 / lx])  # coupler rotation per unit displacement of A (B_y fixed)
    g = np.array([1.0, ly / lx])  # slider displacement per unit displacement of A
    m = np.zeros((2, 2))
    for mass, r_local in ((mech.coupler_mass, (0.5 * l3, 0.0)), (cw.mass, (0.5 * l3 + cw.a, cw.b))):
        if mass <= 0.0:
            continue
        rx, ry = rot @ np.asarray(r_local)
        jac = np.eye(2) + np.outer(np.array([-ry, rx]), crot)
        m += mass * jac.T @ jac
    m += mech.coupler_inertia * np.outer(crot, crot) + mech.slider_mass * np.outer(g, g)
    return m


def _lowest(k: np.ndarray, m: np.ndarray, free: np.ndarray, count: int) -> np.ndarray:
    kk, mm = k[np.ix_(free, free)], m[np.ix_(free, free)]
    kk, mm = 0.5 * (kk + kk.T), 0.5 * (mm + mm.T)
    lam = scipy.linalg.eigh(kk, mm, eigvals_only=True, subset_by_index=(0, count - 1))
    return np.sqrt(np.clip(lam, 0.0, None))


def crank_angles_modes(
    scenario: Scenario, links: Any = None, *, angles: int = _ANGLES, count: int = 2
) -> dict[str, np.ndarray]:
    """Frozen-angle bending frequencies [rad/s] of the two link models (module docstring) at ``angles``
    crank angles of one revolution at ``scenario.omega``: ``{"crank+coupler": (angles, count), "coupler":
    (angles, count), "beta": stiffness-proportional damping coefficient [s]}``."""
    from ..flexible import FlexibleLinks, axial_force_coefficients, build_flexible_model

    links = links or FlexibleLinks()
    model = build_flexible_model(scenario, links)
    mc, kc, _gc, mtc = model.crank[:4]
    ijc, wc, ac = model.crank[7], model.crank[8], model.crank[9]
    mp, kp, _gp, mtp = model.coupler[:4]
    ijp, wp, ap = model.coupler[7], model.coupler[8], model.coupler[9]
    n2, n3 = links.elements_crank, links.elements_coupler
    nc, npl = mc.shape[0], mp.shape[0]
    crank_free = np.setdiff1d(np.arange(nc), [0, 1, 2])
    coupler_free = np.setdiff1d(np.arange(npl), [0, 1, 4 * n3, 4 * n3 + 1])
    tip = np.array([4 * n2, 4 * n2 + 1])
    w = scenario.omega
    theta = np.linspace(0.0, 2.0 * np.pi, angles, endpoint=False)
    kin = _kinematics(scenario, theta)
    out_c = np.zeros((angles, count))
    out_p = np.zeros((angles, count))
    for i in range(angles):
        pc, pp, fcw = axial_force_coefficients(
            kin["theta"][i],
            kin["phi"][i],
            kin["phid"][i],
            kin["phidd"][i],
            kin["aox"][i],
            kin["aoy"][i],
            kin["abx"][i],
            w,
            ac,
            ap,
        )
        k_crank = kc - w * w * mtc
        if wc.shape[0]:
            vals = sum(float(pc[q]) * wc[q] for q in range(wc.shape[0]))
            k_crank = k_crank.copy()
            k_crank[ijc[:, 0], ijc[:, 1]] += vals
        m_crank = mc.copy()
        th = kin["theta"][i]
        q = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])  # crank frame -> fixed
        m_crank[np.ix_(tip, tip)] += q.T @ coupler_tip_mass(scenario, float(kin["phi"][i])) @ q
        out_c[i] = _lowest(k_crank, m_crank, crank_free, count)
        k_cpl = kp - kin["phid"][i] ** 2 * mtp
        if wp.shape[0]:
            coef = [float(pp[0]), float(pp[1]), float(pp[2])]
            if wp.shape[0] > 3:
                coef += [float(pp[3]), float(fcw[0]), float(fcw[1])]
            k_cpl = k_cpl.copy()
            k_cpl[ijp[:, 0], ijp[:, 1]] += sum(cq * wp[q] for q, cq in enumerate(coef))
        out_p[i] = _lowest(k_cpl, mp, coupler_free, count)
    return {"crank+coupler": out_c, "coupler": out_p, "beta": np.array(model.beta)}


def linkage_modes(scenario: Scenario, links: Any = None, *, angles: int = _ANGLES) -> dict[str, np.ndarray]:
    """Frozen-angle lowest mode of the flexible linkage model with its clearance joint as an ideal pin (module
    docstring, "linkage") at ``angles`` crank angles of one revolution at ``scenario.omega``: ``{"linkage":
    (angles, 1) frequency [rad/s], "damping_ratio": (angles,)}``."""
    import dataclasses

    from ..flexible import FlexibleLinks
    from ..flexible_linkage import _assemble, build_linkage_model, kernel_of

    links = dataclasses.replace(links or FlexibleLinks(), clearance=False)
    model = build_linkage_model(scenario, links)
    w = scenario.omega
    km = kernel_of(model, w)
    n, nl, nmax = model.n_dofs, len(model.beams), model.maps.shape[1]
    mr, cr, kr, fr = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n)), np.zeros(n)
    wk, nom = np.zeros((4, nmax, nmax)), np.zeros((nl, 6))
    freq, zeta = np.zeros((angles, 1)), np.zeros(angles)
    for i, th in enumerate(np.linspace(0.0, 2.0 * np.pi, angles, endpoint=False)):
        _assemble(th / w, km, nom, wk, mr, cr, kr, fr)
        ks, ms, cs = (0.5 * (x + x.T) for x in (kr, mr, cr))
        lam, vec = scipy.linalg.eigh(ks, ms, subset_by_index=(0, 0))
        wr = math.sqrt(max(float(lam[0]), 0.0))
        phi = vec[:, 0]  # mass-normalized by eigh
        freq[i, 0] = wr
        zeta[i] = float(phi @ cs @ phi) / (2.0 * wr) if wr > 0.0 else 0.0
    return {"linkage": freq, "damping_ratio": zeta}


@dataclass(frozen=True)
class CampbellDiagram:
    """Bands of the link bending frequencies over an omega range (module docstring)."""

    omega: np.ndarray
    """Crank speeds [rad/s] of the analysis, ``(n_omega,)``."""
    bands: dict[str, np.ndarray]
    """Mode name -> ``(n_omega, 2)`` band [w_min, w_max] over a revolution [rad/s]."""
    beta: float
    """Stiffness-proportional damping coefficient of the model [s]: zeta_r = beta w_r / 2."""
    envelope_omega: tuple[float, float]
    harmonics: int
    """Highest crank harmonic considered."""

    @property
    def lowest_frequency(self) -> float:
        """The lowest bending frequency over the range [rad/s] (the least damped mode)."""
        return float(min(b[:, 0].min() for b in self.bands.values()))

    @property
    def min_damping_ratio(self) -> float:
        """zeta of the lowest mode [-] (the narrowest resonance)."""
        return 0.5 * self.beta * self.lowest_frequency

    @property
    def relative_step(self) -> float:
        """Relative speed step ``2 zeta_min`` that puts a sample in every half-power band."""
        return 2.0 * self.min_damping_ratio

    def crossings(self) -> list[dict[str, float]]:
        """Crossings ``n omega = band edge`` inside the envelope's omega range, by speed."""
        lo, hi = self.envelope_omega
        rows = []
        for name, band in self.bands.items():
            for edge, col in (("low", 0), ("high", 1)):
                f = band[:, col]
                for n in range(1, self.harmonics + 1):
                    g = n * self.omega - f
                    for j in np.nonzero(np.sign(g[:-1]) != np.sign(g[1:]))[0]:
                        w = self.omega[j] - g[j] * (self.omega[j + 1] - self.omega[j]) / (g[j + 1] - g[j])
                        if lo <= w <= hi:
                            fr = float(np.interp(w, self.omega, f))
                            rows.append(
                                {
                                    "mode": name,
                                    "edge": edge,
                                    "harmonic": n,
                                    "omega": float(w),
                                    "frequency": fr,
                                    "damping_ratio": 0.5 * self.beta * fr,
                                    "half_power_width": float(w * self.beta * fr),
                                }
                            )
        return sorted(rows, key=lambda r: r["omega"])

    def as_dict(self) -> dict[str, Any]:
        return {
            "omega": self.omega.tolist(),
            "bands": {k: v.tolist() for k, v in self.bands.items()},
            "beta": self.beta,
            "lowest_frequency": self.lowest_frequency,
            "min_damping_ratio": self.min_damping_ratio,
            "relative_step": self.relative_step,
            "harmonics": self.harmonics,
        }


def campbell_diagram(
    scenario: Scenario,
    links: Any = None,
    omega: tuple[float, float] | None = None,
    *,
    points: int = 15,
    harmonics: int = 40,
) -> CampbellDiagram:
    """Bands of the two link models' lowest bending frequency over ``omega`` (default: the scenario's speed
    +- 10 %) for the design of ``scenario`` (module docstring)."""
    lo, hi = omega if omega is not None else (0.9 * scenario.omega, 1.1 * scenario.omega)
    if not (0.0 < lo <= hi) or not math.isfinite(hi):
        raise ValueError(f"omega = {omega!r} must be a range 0 < low <= high [rad/s]")
    if isinstance(points, bool) or not isinstance(points, int) or not 2 <= points <= 200:
        raise ValueError(f"points = {points!r} must be an integer in [2, 200]")
    if isinstance(harmonics, bool) or not isinstance(harmonics, int) or not 1 <= harmonics <= 500:
        raise ValueError(f"harmonics = {harmonics!r} must be an integer in [1, 500]")
    ws = np.linspace(0.8 * lo, 1.2 * hi, points)
    if not isinstance(
        scenario.mechanism, SliderCrank
    ):  # the flexible linkage model (module docstring, "linkage")
        band, betas = [], []
        for w in ws:
            modes = linkage_modes(scenario.with_omega(float(w)), links)
            f = modes["linkage"][:, 0]
            band.append([float(f.min()), float(f.max())])
            betas.append(float(np.min(2.0 * modes["damping_ratio"] / f)))
        return CampbellDiagram(
            omega=ws,
            bands={"linkage": np.asarray(band)},
            beta=min(betas),
            envelope_omega=(float(lo), float(hi)),
            harmonics=harmonics,
        )
    bands: dict[str, list[list[float]]] = {"crank+coupler": [], "coupler": []}
    beta = 0.0
    for w in ws:
        modes = crank_angles_modes(scenario.with_omega(float(w)), links, count=1)
        beta = float(modes["beta"])
        for name in bands:
            f = modes[name][:, 0]
            bands[name].append([float(f.min()), float(f.max())])
    return CampbellDiagram(
        omega=ws,
        bands={k: np.asarray(v) for k, v in bands.items()},
        beta=beta,
        envelope_omega=(float(lo), float(hi)),
        harmonics=harmonics,
    )
