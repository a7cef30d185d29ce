r"""Flexible-link slider-crank with the clearance joint (seed section 3; docs/models/flexible.md).

Model (kineto-elastodynamics)
-----------------------------
The nominal rigid motion (zero clearance, :mod:`clearance_env.nominal`) is computed first; small elastic
displacements are superposed on it in the moving frame of each link (seed eqs. 16-18). Crank and coupler
are uniform steel beams (area ``A = m / (rho l)`` from the link mass, rectangular in-plane depth ``d``,
``I = A d^2 / 12``) meshed with the element of :mod:`clearance_env.fem.element`: linear axial and quintic
Hermite transverse shape functions with displacement, slope and curvature nodal DOFs (seed eqs. 23-24),
rotary inertia on. In each link frame (angle ``gamma``, origin acceleration ``a_O``) the element equation
is seed eq. (26) in the form derived in :mod:`clearance_env.fem.element`::

    M u'' + (beta K + 2 gamma' G) u' + (K + gamma'' G - gamma'^2 M_t) u
        = -P0 a_O + gamma'^2 H0 - gamma'' (H1 + R) + f_ext                                   (26)

* Crank: frame at O rotating with ``theta = omega t`` (``gamma'' = 0, a_O = 0``); clamped to the driven
  shaft at O (axial, transverse and slope DOFs of node 0 fixed; its curvature is free).
* Coupler: frame at the nominal crank pin A along A->B (``gamma = phi``, ``a_O = p''``). The counterweight
  is a rigid point mass attached to the coupler's axis at station ``l3/2 + a`` (consistently
  interpolated by the host element's shape functions, with a rigid arm beyond an end) with the
  perpendicular offset ``b`` carried by the section rotation (:func:`.fem.element.point_mass_matrices`).
* Counterweights on the crank (any number; ``Counterweight(body="crank")``, ``a`` along O->A and ``b`` across it
  from the crank's centre of mass at ``l2/2``): rigid point masses at station ``x_c = l2/2 + a`` from O with the
  offset ``b``, attached to the crank beam by the same routine (:func:`_attach_point_mass`), in the crank's
  rotating frame. Beyond O (``x_c < 0``) the arm starts at the clamped node and loads only the fixed DOFs (the
  reaction at O, not the elastic motion); beyond the tip it hangs on the tip node. The coupler carries at most one.
* Joint nodes (crank tip, coupler A, coupler B) carry their translations in the fixed frame through the
  transformation of seed eq. (28), corrected to a rotation (``u = T U``, ``T = [[c, s], [-s, c]]`` on the
  node's translations); premultiplying (26) by ``T^T`` gives, with ``T' = dT/dt`` (terms the seed omits)::

      T^T M T U'' + T^T (C_l T + 2 M T') U' + T^T (K_l T + C_l T' + M T'') U = T^T f_l     (29)

  Every other DOF stays in its link frame. Assembly gives ``M Q'' + C Q' + K Q = F`` (seed eq. 30) with
  ``M, C, K, F`` functions of the rigid motion only.
* Slider: a point mass ``m4`` on the fixed-frame x translation of the coupler's B node; the guide fixes
  B's y translation (its reaction is the slider's normal force).
* Clearance joint A (seed eqs. 31-32): the coupler A node and the crank tip node are NOT tied. Their
  relative fixed-frame displacement ``x = U_A(coupler) - U_tip(crank)`` (the nominal positions coincide)
  enters the contact laws of :mod:`clearance_env.contact`; the force ``F_c`` acts on the coupler node and
  ``-F_c`` on the crank tip. The coupler's field therefore contains the small rigid-body motion the
  clearance allows (swing about B, slide on the guide), held only by the contact force, exactly as the
  2-DOF model of :mod:`clearance_env.rigid` (which this model reproduces as E -> infinity). With
  ``clearance=False`` the two nodes' translations are tied (an ideal pin) and the reported joint force is
  the coupler A node's reaction (its statistics are those of the sampled force).
* Structural damping: stiffness proportional, ``beta = 2 zeta / w1`` with ``zeta`` (2 %) at the first
  pinned-pinned bending mode ``w1`` of the bare coupler; it acts on strain only (rigid-body motion undamped).
* Joint friction (optional, :mod:`clearance_env.contact`): the tangential force is part of the joint force on
  the two nodes; with a pin radius ``r_p`` its moment ``r_p F_t`` acts on the coupler A slope DOF and the opposite
  moment on the crank tip slope DOF, and the sliding velocity includes the relative rotation of the two sections
  ``r_p ((phi' + slope_A') - (omega + slope_tip'))``.
* Geometric stiffening (``FlexibleLinks.geometric_stiffening``, on by default; next section): the
  link-frame stiffness of eq. (26) becomes ``K + gamma'' G - gamma'^2 M_t + K_G(t)``.
* Neglected: gravity; the axial forces' own elastic and clearance-induced variations (below).
* Modal reduction (``FlexibleLinks.modes``, off by default): each link's DOFs ``u = Phi q`` in its moving frame,
  ``Phi`` the Craig-Bampton basis of :mod:`.fem.reduction` (boundary DOFs: the supports, joints and slopes above;
  their static constraint modes; ``m`` fixed-interface modes; the static modes of the link's d'Alembert load
  patterns ``P0, H0, H1 + R``); every matrix of eq. (26) becomes ``Phi^T X Phi``, every load ``Phi^T f``, and
  eq. (29) applies to ``q`` unchanged (docs/models/flexible.md#modal-reduction).

Geometric stiffening
--------------------
Linear KED (eqs. 16-30 as printed) keeps only the linear strain, so a link carrying an axial force has
no string stiffness: the classical defect of the method, which grows with ``omega^2``. As is standard in
KED, each link's axial force ``P(x, t)`` [N, tension > 0] is taken from the nominal rigid motion: its own
axial d'Alembert load plus the axial components of the nominal joint forces at its ends, for the mass
distribution of this FE model (uniform ``rhoA``, ``rhoI`` of the sections if rotary inertia is on, the
point counterweight, the slider at B). Coupler frame (``x`` from A, rigid acceleration of the axis
``a(x) = a_O + (phi'' J - phi'^2) (x, 0)``, counterweight ``m`` at ``r_c = (x_c, b)``, ``x_c = l3/2 + a``,
rigid acceleration ``a_c``), ``F_A``, ``F_B`` the forces on the coupler at A and B, coupler-frame
components::

    l3 F_By = rhoA (a_Oy l3^2/2 + phi'' l3^3/3) + rhoI l3 phi'' + m (x_c a_cy - b a_cx)   (A1, moments at A)
    cos(phi) F_Bx - sin(phi) F_By = -m4 x_B''                           (A2, slider; the guide takes Y)
    F_A = rhoA l3 (a_O + (phi'' J - phi'^2) (l3/2, 0)) + m a_c - F_B    (A3, forces on the coupler)
    P(x) = -F_Ax + rhoA (a_Ox x - phi'^2 x^2/2) + [x > x_c] m a_cx      (A4, coupler)
    P(x) = -F_A . e_2 + rhoA_2 omega^2 (l2^2 - x^2)/2                   (A5, crank, e_2 = (cos th, sin th))
           + sum_c [x < x_c] m_c omega^2 x_c                             (crank counterweights at (x_c, b_c))

(:func:`axial_force_coefficients`; the crank tip carries ``-F_A``; a counterweight beyond an end loads
that end through its arm: ``[x > x_c]`` is then 0 or 1 on the whole span). With eq. (19a) of
:mod:`.fem.element`, ``K_G = sum_k p_k(t) W_k`` (``P = p0 + p1 x + p2 x^2``) ``+ m a_cx(t) W_jump``
(``W_jump = int_{x_c}^{l3} N_y'^T N_y' dx``) ``+ (F . d) N_theta^T N_theta`` (eq. 19b: the counterweight's
d'Alembert force ``F = -m a_c`` on its arm ``d`` = (0, b) on the span, (x_c - end, b) beyond an end), all
constant matrices built once with time coefficients from the nominal motion. A crank counterweight's rigid
acceleration is ``-omega^2 (x_c, b)`` (crank frame), its d'Alembert force ``F = m omega^2 (x_c, b)`` constant
there: its jump ``m x_c int_0^{x_c} N_y'^T N_y' dx`` and its arm term ``(F . d) N_theta^T N_theta`` make one
matrix per unit ``omega^2`` (on a small rigid rotation of the crank about O it cancels the counterweight's
``-omega^2 M_t``: the distance to O does not change). ``K_G`` is added in the link
frame before the transformation of eq. (29). It is not a second count of ``-gamma'^2 M_t`` (kinetic
energy of the displacement field, whereas ``K_G`` comes from the second-order strain; a beam rotating in
its plane needs both, see :mod:`.fem.element`). On the coupler's small rigid swing about B (the motion
the clearance allows) it is the turning of the axial force with the coupler, ``P delta``: a stiffness
``P / l3`` (about 3e3 N/m at 100 rad/s), 1e-4 of the contact stiffness, so the rigid limit is unchanged.

Assumptions and validity. ``P`` is the nominal one: the elastic motion and, with the clearance, the
contact force (impacts, free flight) change the actual joint forces. Taking the nominal ``P`` keeps
``M, C, K`` functions of time only (eq. 30), so each step stays linear and the contact condensation
exact; the neglected part is a correction of relative size ``|P - P_nom| / P_Euler`` to a term that is
itself ``|P| / P_Euler``. The axial response is quasi-static (axial modes of coupler and slider about
3.4e4 rad/s, far above the forcing). Largest ``|P| / P_Euler`` (coupler ``P_Euler = pi^2 EI / l3^2`` =
52.7 kN): 0.9-1.0 % at 100 rad/s, 8-9 % at 300 rad/s for the four reference designs; the model is
linear in the deflections and meant for ``|P|`` well below the buckling load. Measured effect (ideal
joints, practically rigid crank, original mechanism, minimum midspan deflection over a steady
revolution): -0.5 % at 100 rad/s, -2.0 %, -3.1 %, -4.5 % at 200, 250, 300 rad/s (the maximum moves by
< 0.1 %); at 250 rad/s -270.50 um (linear KED: -279.28 um) against -270.48 um from a geometrically exact
ANCF model (Exudyn, ``validation/exudyn_flexible.py``), and within 2e-4 of an independent modal solution
at 200-300 rad/s (tests). With the clearance, or near a resonance of the flexible crank (the first
system mode sweeps 7.5 to 11.3 omega at 250 rad/s), the actual joint forces depart from the nominal
ones and so does ``P``: the differences to Exudyn shrink but remain larger (RMS deflection difference
at 250 rad/s: 3.5 % -> 0.9 % with the clearance, 24 % -> 10 % with the flexible crank).
``geometric_stiffening=False`` gives the linear KED of the seed.

Outputs: the driving torque is the reaction at the crank's clamped slope DOF; the slider force the
reaction at B's guided translation; the coupler midspan deflection is the transverse displacement at
``l3/2`` relative to the chord through the deformed A and B (coupler frame).

Integration
-----------
Generalized-alpha (Chung-Hulbert, in Arnold and Bruls' form: equilibrium at ``t_{n+1}`` with physical
accelerations) with spectral radius ``rho_inf`` (default 0.8: the spurious highest FE modes are damped,
second-order accuracy kept). Each step solves ``S Q''_{n+1} = r + D^T F_c`` with
``S = M + h gamma' C + h^2 beta' K``; the contact force (and the friction moment, when there is one) is condensed to a
2-by-2 (3-by-3) Newton iteration on the joint state (``x = x0 + A F_c``, ``x' = xd0 + B F_c``). With the
clearance joint the links share no DOF (the contact force is condensed), so ``S`` is block diagonal: each link's
block and residual rows are built straight from its eq. (29) matrices and eliminated on their own
(:func:`_alpha_system_links`, :func:`_solve_blocks`), the arithmetic of assembling ``M, C, K`` and eliminating the
whole ``S`` operation by operation (the same numbers, at a quarter less cost a call). Steps are
sized by a local error estimate ``h^2 |beta - 1/6| |Q''_{n+1} - Q''_n|``: on the joint offset against
``rtol * d_ref``, with
``d_ref = min(e, static penetration under the mean nominal bearing force)``
(:func:`clearance_env.contact.contact_scales`), so that the offset error is a contact-force error of about
``rtol`` times that force whatever ``k e / F`` is (up to 1e6 in the envelope); on every DOF against ``rtol`` times
the DOF scales ``e``, ``e / L_e``, ``e / L_e^2``. Contact onset and loss are located on the cubic Hermite
interpolant of ``x`` (switching function of :mod:`clearance_env.contact`, with a hysteresis of
``SWITCH_HYSTERESIS`` d_ref), the step is cut there and the integrator restarted with consistent accelerations
(the Kelvin-Voigt force jumps at impact).
"""

from __future__ import annotations

import copy
import functools
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np
from numba import njit

from ._validate import Interval
from .contact import (
    ADHESIVE,
    ResolvedContact,
    contact_force,
    contact_scales,
    contact_switch,
    cycle_mean_inertia,
    resolve_contact,
)
from .fem.assembly import link_geometric_moments, link_matrices, natural_frequencies
from .fem.element import BeamElement, point_geometric_stiffness, point_mass_matrices
from .fem.mesh import LineMesh
from .fem.reduction import CraigBampton, craig_bampton
from .nominal import mean_bearing_force
from .params import Counterweight, Scenario, SliderCrank
from .simulation.chunked import advance_in_chunks
from .simulation.grid import (
    RunBudgets,
    check_error_scale,
    run_grid,
)
from .simulation.result import Deferred, SimulationResult, worst_joint_result
from .simulation.rootfind import (
    EVENT_XTOL,
    event_bracket,
    event_bracket_open,
    event_bracket_point,
    event_bracket_update,
)
from .simulation.statistics import (
    IMPACT,
    LOSS,
    N_LOG,
    ContactStatistics,
    new_accumulator,
    push_force_sample,
    record_interval,
    record_transition,
    reset_force_samples,
    statistics_from_trace,
)
from .simulation.status import END, EVENT_LOG_FULL, NON_FINITE, STEP_BUDGET, STEP_UNDERFLOW, status_message

__all__ = [
    "DENSITY_RANGE",
    "ELEMENTS_RANGE",
    "MODES_RANGE",
    "SECTION_DEPTH_RANGE",
    "STRUCTURAL_DAMPING_RANGE",
    "YOUNGS_MODULUS_RANGE",
    "FlexibleLinks",
    "FlexibleModel",
    "FlexibleOptions",
    "FlexibleState",
    "build_flexible_model",
    "require_flexible_scenario",
    "simulate_flexible",
    "simulate_flexible_sweep",
]


def _check(
    owner: str, name: str, value: float, low: float, high: float = math.inf, low_open: bool = True
) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{owner}.{name} = {value!r} is not a number") from None
    ok = math.isfinite(v) and (v > low if low_open else v >= low) and v <= high
    if not ok:
        lo = "(" if low_open else "["
        raise ValueError(f"{owner}.{name} = {value!r} must lie in {lo}{low}, {high}]")
    return v


def _cli(flag: str, help: str, metavar: str | None = None, action: str | None = None) -> dict[str, object]:
    """Field metadata that turns a settings field into a command-line option of ``simulate`` and ``scan``."""
    return {"cli": flag, "help": help, "metavar": metavar, "action": action}


YOUNGS_MODULUS_RANGE = Interval(1e6, 1e17)
"""Accepted Young's moduli [Pa]: from soft polymers to about 5e5 x steel (a practically rigid link: at 1e4 x steel
the rigid-link results are reproduced). Beyond, the stiffness matrix spans too many orders of magnitude for the error
control and the linear solves (at 1e20 Pa the original mechanism reports thousands of losses a revolution)."""
DENSITY_RANGE = Interval(100.0, 1e5)
"""FlexibleLinks.density [kg/m^3]."""
SECTION_DEPTH_RANGE = Interval(0.0, 0.5, low_open=True)
"""FlexibleLinks.depth [m]."""
ELEMENTS_RANGE = Interval(1, 64)
"""FlexibleLinks.elements_crank, elements_coupler (integers)."""
STRUCTURAL_DAMPING_RANGE = Interval(0.0, 1.0)
"""FlexibleLinks.damping_ratio [-] (the TOML file's ``structural_damping``)."""
MODES_RANGE = Interval(0, 256)
"""FlexibleLinks.modes (an integer, or None)."""


@dataclass(frozen=True)
class FlexibleLinks:
    """Material, section, mesh and damping of the flexible crank and coupler (docs: models/flexible), and of the links
    of any other linkage (docs: models/flexible-linkage): there the crank (the driven body) takes the crank's fields,
    every other link the coupler's, ``link_youngs_modulus`` / ``link_elements`` override them link by link, and
    ``flexible`` names the flexible links (the others rigid bodies)."""

    youngs_modulus: float = field(
        default=207e9,
        metadata=_cli("--youngs-modulus", "Young's modulus of the links [Pa] (default 207e9, steel)", "E"),
    )
    """E [Pa] of the coupler, and of the crank unless ``crank_youngs_modulus`` is given (steel), in [1e6, 1e17]."""
    crank_youngs_modulus: float | None = field(
        default=None,
        metadata=_cli(
            "--crank-youngs-modulus", "Young's modulus of the crank [Pa] (default: --youngs-modulus)", "E"
        ),
    )
    """E [Pa] of the crank; None: ``youngs_modulus`` (a large value gives a practically rigid crank)."""
    density: float = field(
        default=7850.0, metadata=_cli("--density", "density of the links [kg/m^3] (default 7850)", "RHO")
    )
    """rho [kg/m^3], in [100, 1e5]; the area follows from the link mass, A = m / (rho l)."""
    depth: float = field(
        default=0.005,
        metadata=_cli("--depth", "in-plane depth of the link sections [m] (default 0.005)", "D"),
    )
    """In-plane depth of the rectangular section [m], in (0, 0.5]: I = A d^2 / 12 (coupler EI = 123.25 N m^2)."""
    elements_crank: int = field(
        default=2, metadata=_cli("--elements-crank", "crank elements (default 2)", "N")
    )
    elements_coupler: int = field(
        default=4, metadata=_cli("--elements-coupler", "coupler elements (default 4)", "N")
    )
    damping_ratio: float = field(
        default=0.02,
        metadata=_cli(
            "--structural-damping", "structural damping ratio at the first coupler mode (default 0.02)", "Z"
        ),
    )
    """Stiffness-proportional structural damping ratio at the first coupler bending mode [-], in [0, 1]."""
    rotary_inertia: bool = field(
        default=True,
        metadata=_cli("--no-rotary-inertia", "neglect the sections' rotary inertia", None, "store_false"),
    )
    """Rotary inertia of the sections (seed eq. 18)."""
    clearance: bool = field(
        default=True,
        metadata=_cli("--no-clearance", "ideal joint A (pin tied, no contact)", None, "store_false"),
    )
    """False: ideal joint A (crank tip and coupler end tied), no contact."""
    geometric_stiffening: bool = field(
        default=True,
        metadata=_cli(
            "--no-geometric-stiffening",
            "linear KED without the axial forces' geometric stiffness",
            None,
            "store_false",
        ),
    )
    """Geometric stiffness of the axial forces of the nominal motion in both links (module docstring);
    False: the linear kineto-elastodynamics of the seed (at the preset, its largest coupler deflection is
    then too large by about 0.5 % (omega / 100 rad/s)^2)."""
    modes: int | None = field(
        default=None,
        metadata=_cli(
            "--modes",
            "Craig-Bampton reduction of each link to N fixed-interface modes (default: the full FE model)",
            "N",
        ),
    )
    """None: the full FE model. An integer ``m >= 0``: each link reduced in its moving frame to its joint and
    support DOFs with their static constraint modes plus its ``m`` lowest fixed-interface modes (Craig-Bampton,
    :mod:`.fem.reduction`; capped at the link's interior DOF count, where the reduction is exact)."""

    flexible: tuple[str, ...] | None = field(
        default=None,
        metadata={
            **_cli(
                "--flexible-links",
                "comma-separated names of the flexible links, the others rigid (default: every moving link; "
                "a linkage of binary links, e.g. the four-bar's crank,coupler,rocker)",
                "NAMES",
            ),
            "parse": lambda text: tuple(p.strip() for p in str(text).split(",") if p.strip()),
        },
    )
    """Names of the flexible links (moving bodies of the mechanism); the others are rigid bodies. None: every moving
    link. The slider-crank's model (crank and coupler beams, the slider a point mass) takes None or both its links;
    any other mechanism is the model of :mod:`clearance_env.flexible_linkage`."""

    link_youngs_modulus: tuple[tuple[str, float], ...] = ()
    """Per-link Young's moduli ``((body, E [Pa]), ...)`` (a mapping is accepted), each in [1e6, 1e17]: they replace
    ``youngs_modulus`` / ``crank_youngs_modulus`` for the links named (the flexible linkage model only)."""
    link_elements: tuple[tuple[str, int], ...] = ()
    """Per-link element counts ``((body, n), ...)`` (a mapping is accepted), each an integer in [1, 64]: they replace
    ``elements_crank`` / ``elements_coupler`` for the links named (the flexible linkage model only)."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        for name, kind in (("link_youngs_modulus", float), ("link_elements", int)):
            raw = getattr(self, name)
            items = raw.items() if isinstance(raw, Mapping) else raw
            try:
                pairs = [(k, v) for k, v in items]
            except (TypeError, ValueError):
                raise ValueError(
                    f"{own}.{name} = {raw!r} must be a mapping or pairs (body name, value)"
                ) from None
            clean = []
            for k, v in pairs:
                if not isinstance(k, str) or not k:
                    raise ValueError(f"{own}.{name}: key {k!r} must be a body name (a non-empty string)")
                if kind is float:
                    lo, hi = YOUNGS_MODULUS_RANGE.low, YOUNGS_MODULUS_RANGE.high
                    clean.append((k, _check(own, f"{name}[{k!r}]", v, lo, hi, False)))
                else:
                    if (
                        isinstance(v, bool)
                        or not isinstance(v, int | np.integer)
                        or not ELEMENTS_RANGE.contains(int(v))
                    ):
                        raise ValueError(
                            f"{own}.{name}[{k!r}] = {v!r} must be an integer in {ELEMENTS_RANGE}"
                        )
                    clean.append((k, int(v)))
            if len({k for k, _ in clean}) != len(clean):
                raise ValueError(f"{own}.{name} = {raw!r} names a body twice")
            object.__setattr__(self, name, tuple(sorted(clean)))
        if self.flexible is not None:
            names = (self.flexible,) if isinstance(self.flexible, str) else self.flexible
            try:
                names = tuple(names)
            except TypeError:
                raise ValueError(
                    f"{own}.flexible = {self.flexible!r} must be None or a tuple of body names"
                ) from None
            bad = [n for n in names if not isinstance(n, str) or not n]
            if bad or len(set(names)) != len(names):
                raise ValueError(
                    f"{own}.flexible = {self.flexible!r} must be None or a tuple of distinct body names "
                    "(non-empty strings)"
                )
            object.__setattr__(self, "flexible", names)
        lo, hi = YOUNGS_MODULUS_RANGE.low, YOUNGS_MODULUS_RANGE.high
        object.__setattr__(
            self, "youngs_modulus", _check(own, "youngs_modulus", self.youngs_modulus, lo, hi, False)
        )
        if self.crank_youngs_modulus is None:
            object.__setattr__(self, "crank_youngs_modulus", self.youngs_modulus)
        object.__setattr__(
            self,
            "crank_youngs_modulus",
            _check(own, "crank_youngs_modulus", self.crank_youngs_modulus, lo, hi, False),
        )
        d_lo, d_hi = DENSITY_RANGE.low, DENSITY_RANGE.high
        object.__setattr__(self, "density", _check(own, "density", self.density, d_lo, d_hi, False))
        object.__setattr__(
            self, "depth", _check(own, "depth", self.depth, SECTION_DEPTH_RANGE.low, SECTION_DEPTH_RANGE.high)
        )
        z_lo, z_hi = STRUCTURAL_DAMPING_RANGE.low, STRUCTURAL_DAMPING_RANGE.high
        object.__setattr__(
            self,
            "damping_ratio",
            _check(own, "damping_ratio", self.damping_ratio, z_lo, z_hi, low_open=False),
        )
        for name in ("elements_crank", "elements_coupler"):
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or not ELEMENTS_RANGE.contains(int(v)):
                raise ValueError(f"{own}.{name} = {v!r} must be an integer in {ELEMENTS_RANGE}")
            object.__setattr__(self, name, int(v))
        if self.modes is not None:
            v = self.modes
            if (
                isinstance(v, bool)
                or not isinstance(v, int | float | np.integer | np.floating)
                or int(v) != v
            ):
                raise ValueError(f"{own}.modes = {v!r} must be None or an integer in {MODES_RANGE}")
            if not MODES_RANGE.contains(int(v)):
                raise ValueError(f"{own}.modes = {v!r} must be None or an integer in {MODES_RANGE}")
            object.__setattr__(self, "modes", int(v))
        for name in ("rotary_inertia", "clearance", "geometric_stiffening"):
            if not isinstance(getattr(self, name), bool | np.bool_):
                raise ValueError(f"{own}.{name} = {getattr(self, name)!r} must be True or False")
            object.__setattr__(self, name, bool(getattr(self, name)))


@dataclass(frozen=True)
class FlexibleOptions(RunBudgets):
    """Settings of the generalized-alpha integrator."""

    rtol: float = 3e-5
    """Local error tolerance: joint offset against ``rtol * d_ref`` (``d_ref`` = min(e, static penetration under the
    mean nominal bearing force), a force error ~ rtol times that force), every DOF against ``rtol`` times its scale
    (``e``, ``e / L_e``, ``e / L_e^2``)."""
    spectral_radius: float = 0.8
    """rho_inf of generalized-alpha in [0, 1] (1: no numerical damping)."""
    max_step_fraction: float = 1.0 / 2000.0
    """Largest step as a fraction of a revolution period."""
    max_steps: int | None = None
    """Accepted-step budget of a run (status -1 beyond it). None: it scales with the run,
    :func:`~clearance_env.simulation.grid.steps_per_revolution` per simulated revolution (at least 5e6)."""
    max_events: int | None = None
    """Capacity of the transition log (status -1 beyond it). None: it scales with the run,
    :data:`~clearance_env.simulation.grid.EVENTS_PER_REVOLUTION` per simulated revolution (at least 2e5)."""
    error_scale: str = "contact"
    """What the joint offset error is measured against: ``"contact"`` (default, ``d_ref`` as ``rtol`` says) or
    ``"clearance"`` (the earlier control: ``e``; :data:`~clearance_env.simulation.grid.ERROR_SCALES`)."""

    def __post_init__(self) -> None:
        own = type(self).__name__
        check_error_scale(f"{own}.error_scale", self.error_scale)
        _check(own, "rtol", self.rtol, 1e-10, 1e-1)
        _check(own, "spectral_radius", self.spectral_radius, 0.0, 1.0, low_open=False)
        _check(own, "max_step_fraction", self.max_step_fraction, 0.0, 0.25)
        self._check_budgets()


@dataclass(frozen=True, eq=False)
class FlexibleModel:
    """Assembled link matrices, DOF maps and derived figures of one flexible mechanism."""

    links: FlexibleLinks
    crank_mesh: LineMesh
    coupler_mesh: LineMesh
    crank: tuple[np.ndarray, ...] = field(repr=False)
    """(M, K, G, M_t, P0, H0, H1 + R, ij, W, a) of the crank in its frame (its counterweights included): the
    constant geometric-stiffness matrices ``W`` ``(k, nnz)`` on their common pattern ``ij`` ``(nnz, 2)``
    (``k = 0`` without stiffening; ``W[3]``, with crank counterweights, their load per unit omega^2), ``a`` the
    constants of its axial force."""
    coupler: tuple[np.ndarray, ...] = field(repr=False)
    """The same for the coupler with the counterweight."""
    crank_map: np.ndarray = field(repr=False)
    """Crank DOF -> reduced DOF (-1: fixed)."""
    coupler_map: np.ndarray = field(repr=False)
    crank_pairs: np.ndarray = field(repr=False)
    """Crank DOF pairs whose translations are in the fixed frame."""
    coupler_pairs: np.ndarray = field(repr=False)
    n_dofs: int
    """Reduced DOFs."""
    joint_dofs: np.ndarray = field(repr=False)
    """Reduced DOFs (coupler A x, y, crank tip x, y)."""
    slope_dofs: np.ndarray = field(repr=False)
    """Reduced DOFs of the coupler A slope and the crank tip slope."""
    slider_dof: int
    dof_scale: np.ndarray = field(repr=False)
    """Error-control scale of each reduced DOF [m, rad, 1/m] for a clearance of 1 m."""
    beta: float
    """Stiffness-proportional damping coefficient [s]."""
    first_bending_frequency: float
    """First pinned-pinned bending frequency of the bare coupler [rad/s]."""
    torque_row: int
    """Crank DOF of the clamped slope (its reaction is the driving torque)."""
    guide_row: int
    """Coupler DOF of B's guided translation (its reaction is the guide force)."""
    crank_basis: CraigBampton | None = field(default=None, repr=False)
    """Craig-Bampton basis of the crank (``FlexibleLinks.modes``; None: full FE model, link DOFs = mesh DOFs)."""
    coupler_basis: CraigBampton | None = field(default=None, repr=False)
    """The same for the coupler."""


def _link_arrays(mesh: LineMesh, section: BeamElement) -> list[np.ndarray]:
    lm = link_matrices(mesh, section)
    return [
        lm.mass,
        lm.stiffness,
        lm.gyroscopic,
        lm.translational_mass,
        lm.rigid_load,
        lm.first_moment[:, 0].copy(),
        lm.first_moment[:, 1] + lm.rotary_load,
    ]


def _sparse_stack(matrices: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Common sparsity pattern ``(nnz, 2)`` and values ``(k, nnz)`` of ``k`` matrices ``(n, n)``."""
    if not matrices:
        return np.zeros((0, 2), dtype=np.int64), np.zeros((0, 0))
    w = np.stack(matrices)
    ij = np.argwhere(np.any(w != 0.0, axis=0)).astype(np.int64)
    return ij, np.ascontiguousarray(w[:, ij[:, 0], ij[:, 1]])


FLEXIBLE_BODIES = ("crank", "coupler")
"""The bodies that may carry counterweights in the flexible model (the slider is a point mass on the guide)."""


def _attach_point_mass(
    arrays: list[np.ndarray], mesh: LineMesh, x: float, offset: float, mass: float
) -> None:
    """Add a rigid point mass ``mass`` [kg] at link station ``x`` [m] with the perpendicular ``offset`` [m] to a link's
    arrays ``(M, K, G, M_t, P0, H0, H1 + R, ...)`` in place: consistently interpolated by the host element's shape
    functions, with a rigid arm from the nearest end beyond an end (:func:`.fem.element.point_mass_matrices`)."""
    st = mesh.locate(x)
    length = float(mesh.element_lengths[st.element])
    pm = point_mass_matrices(length, st.x_local, mass, (st.arm, offset)).with_origin_at(
        float(mesh.element_starts[st.element])
    )
    d = mesh.element_dofs[st.element]
    ix = np.ix_(d, d)
    arrays[0][ix] += pm.mass
    arrays[2][ix] += pm.gyroscopic
    arrays[3][ix] += pm.translational_mass
    arrays[4][d] += pm.rigid_load
    arrays[5][d] += pm.first_moment[:, 0]
    arrays[6][d] += pm.first_moment[:, 1] + pm.rotary_load


def _point_arm_stiffness(mesh: LineMesh, x: float, offset: float, force: tuple[float, float]) -> np.ndarray:
    """Link-size geometric stiffness ``(F . d) N_theta^T N_theta`` of the force ``F`` on a point mass's arm ``d``
    (eq. 19b: ``(0, offset)`` on the span, ``(x - end, offset)`` beyond an end)."""
    st = mesh.locate(x)
    length = float(mesh.element_lengths[st.element])
    d = mesh.element_dofs[st.element]
    k_arm = np.zeros((mesh.n_dofs, mesh.n_dofs))
    k_arm[np.ix_(d, d)] = point_geometric_stiffness(length, st.x_local, force, (st.arm, offset))
    return k_arm


def require_flexible_scenario(scenario: Scenario) -> None:
    """Refuse, in one line, what the flexible model does not carry: a mechanism other than the slider-crank, a
    clearance joint other than A, clearance at further joints (``Scenario.extra_joints``: the several-joint model's),
    a counterweight on a body other than the crank and the coupler, or more than one on the coupler."""
    if not isinstance(scenario.mechanism, SliderCrank):
        raise ValueError(
            f"the flexible model is the slider-crank's; mechanism = {type(scenario.mechanism).__name__} needs the "
            "rigid model"
        )
    joint = getattr(scenario.joint, "name", "A")
    if joint != "A":
        raise ValueError(
            f"the flexible model has its clearance at A (this model) or B (simulate_flexible's several-joint "
            f"model); joint = {joint!r} needs the rigid model"
        )
    if getattr(scenario, "extra_joints", ()):
        raise ValueError(
            f"the flexible model has one clearance joint (A); clearance at the joints "
            f"{scenario.clearance_joint_names} (Scenario.extra_joints) needs the rigid model"
        )
    for cw in scenario.counterweights:
        if cw.mass > 0.0 and getattr(cw, "body", "coupler") not in FLEXIBLE_BODIES:
            raise ValueError(
                f"the flexible model carries counterweights on the crank and the coupler only; the one on "
                f"{cw.body!r} (mass {cw.mass:g} kg) would be left out: use the rigid model, or drop it explicitly"
            )
    on_coupler = [cw for cw in scenario.counterweights if cw.mass > 0.0 and cw.body == "coupler"]
    if len(on_coupler) > 1:
        raise ValueError(
            f"the flexible model carries one counterweight on the coupler; this scenario has {len(on_coupler)} "
            "(counterweights on the crank may be several)"
        )


def build_flexible_model(scenario: Scenario, links: FlexibleLinks | None = None) -> FlexibleModel:
    """Meshes, link matrices (counterweights included), DOF maps and damping of the flexible model.

    The model is the seed's slider-crank with its clearance at A, at most one counterweight on the coupler and any
    number on the crank; any other scenario is refused with a ``ValueError`` (it would otherwise be simulated as
    something else).
    """
    require_flexible_scenario(scenario)
    links = links or FlexibleLinks()
    for name in ("link_youngs_modulus", "link_elements"):
        if getattr(links, name):
            raise ValueError(
                f"FlexibleLinks.{name} = {getattr(links, name)!r}: the slider-crank's flexible model takes "
                "youngs_modulus, crank_youngs_modulus, elements_crank and elements_coupler; allowed: ()"
            )
    if links.flexible is not None and set(links.flexible) != set(FLEXIBLE_BODIES):
        raise ValueError(
            f"FlexibleLinks.flexible = {links.flexible!r}: the slider-crank's flexible model has both its links "
            f"flexible; allowed: None or {FLEXIBLE_BODIES} (a large crank_youngs_modulus gives a practically rigid "
            "crank)"
        )
    mech = scenario.mechanism
    carried = [cw for cw in scenario.counterweights if cw.mass > 0.0]
    on_coupler = [cw for cw in carried if cw.body == "coupler"]
    on_crank = [cw for cw in carried if cw.body == "crank"]
    # the coupler's one counterweight (a massless one when there is none: the arrays keep today's layout)
    design = scenario.counterweight
    cw = on_coupler[0] if on_coupler else (design if design.body == "coupler" else Counterweight())
    kw = dict(depth=links.depth, density=links.density, rotary_inertia=links.rotary_inertia)
    crank_sec = BeamElement.from_link(
        mech.crank_length, mech.crank_mass, youngs_modulus=links.crank_youngs_modulus, **kw
    )
    coupler_sec = BeamElement.from_link(
        mech.coupler_length, mech.coupler_mass, youngs_modulus=links.youngs_modulus, **kw
    )
    crank_mesh = LineMesh(mech.crank_length, links.elements_crank)
    coupler_mesh = LineMesh(mech.coupler_length, links.elements_coupler)
    crank = _link_arrays(crank_mesh, crank_sec)
    coupler = _link_arrays(coupler_mesh, coupler_sec)
    # counterweight stations from end 1 (O on the crank, A on the coupler): the body's centre of mass (mid-link)
    # plus ``a`` along the axis; ``b`` perpendicular
    x_cw = 0.5 * mech.coupler_length + cw.a
    crank_stations = [(0.5 * mech.crank_length + c.a, c.b, c.mass) for c in on_crank]
    # geometric stiffness: W_k of P = p0 + p1 x + p2 x^2 (both links), and for the coupler counterweight the jump
    # of P at its station (int_{x_c}^{l3} N_y'^T N_y' dx) and its arm (eq. 19b per unit force component); the
    # crank counterweights' load is constant in the crank frame, m omega^2 (x_c, b): one matrix per unit omega^2
    crank_w: list[np.ndarray] = []
    coupler_w: list[np.ndarray] = []
    if links.geometric_stiffening:
        crank_w += [*link_geometric_moments(crank_mesh)]
        coupler_w += [*link_geometric_moments(coupler_mesh)]
        if cw.mass > 0.0:
            coupler_w.append(link_geometric_moments(coupler_mesh, start=x_cw)[0])
            for unit in ((1.0, 0.0), (0.0, 1.0)):
                coupler_w.append(_point_arm_stiffness(coupler_mesh, x_cw, cw.b, unit))
        if crank_stations:
            w_cw = np.zeros((crank_mesh.n_dofs, crank_mesh.n_dofs))
            for x_c, b_c, m_c in crank_stations:
                inboard = link_geometric_moments(crank_mesh, end=max(x_c, 0.0))[0]  # [x < x_c] (A5)
                w_cw += m_c * (x_c * inboard + _point_arm_stiffness(crank_mesh, x_c, b_c, (x_c, b_c)))
            crank_w.append(w_cw)
    crank.extend(_sparse_stack(crank_w))
    coupler.extend(_sparse_stack(coupler_w))
    crank.append(np.array([crank_sec.mass_per_length, mech.crank_length]))
    coupler.append(
        np.array(
            [
                coupler_sec.mass_per_length,
                coupler_sec.rotary_inertia_per_length,
                mech.coupler_length,
                mech.slider_mass,
                cw.mass,
                x_cw,
                cw.b,
            ]
        )
    )

    # first bending frequency of the bare coupler, pinned-pinned (before the counterweight is added)
    pinned = coupler_mesh.constraints({"start": "pinned", "end": "pinned"})
    w1 = float(natural_frequencies(coupler[1], coupler[0], pinned, n_modes=1).frequencies[0])

    if cw.mass > 0.0:
        _attach_point_mass(coupler, coupler_mesh, x_cw, cw.b, cw.mass)
    for x_c, b_c, m_c in crank_stations:
        _attach_point_mass(crank, crank_mesh, x_c, b_c, m_c)

    n2, n3 = links.elements_crank, links.elements_coupler
    nc, npl = 4 * (n2 + 1), 4 * (n3 + 1)
    tip = np.array([4 * n2, 4 * n2 + 1])
    tip_slope = 4 * n2 + 2
    cpl_a, cpl_b = np.array([0, 1]), np.array([4 * n3, 4 * n3 + 1])
    crank_fixed = {0, 1, 2}
    coupler_fixed = {4 * n3 + 1}
    torque_row, guide_row = 2, 4 * n3 + 1
    crank_basis = coupler_basis = None
    if (
        links.modes is not None
    ):  # Craig-Bampton: boundary DOFs (supports, joints, slopes) + fixed-interface modes
        crank_basis = _link_basis(crank, [0, 1, 2, tip[0], tip[1], tip_slope], links.modes)
        coupler_basis = _link_basis(coupler, [0, 1, 2, cpl_b[0], cpl_b[1]], links.modes)
        crank = _reduce_link(crank, crank_basis)
        coupler = _reduce_link(coupler, coupler_basis)
        nc, npl = crank_basis.n_coordinates, coupler_basis.n_coordinates
        tip, tip_slope = np.array([3, 4]), 5
        cpl_b = np.array([3, 4])
        coupler_fixed = {4}
        guide_row = 4
    crank_map = -np.ones(nc, dtype=np.int64)
    k = 0
    for i in range(nc):
        if i not in crank_fixed:
            crank_map[i] = k
            k += 1
    coupler_map = -np.ones(npl, dtype=np.int64)
    for i in range(npl):
        if i in coupler_fixed:
            continue
        if not links.clearance and i in (0, 1):
            coupler_map[i] = crank_map[tip[i]]
            continue
        coupler_map[i] = k
        k += 1
    # DOF scales for error control (per unit clearance): translations 1, slopes 1/L_e, curvatures 1/L_e^2; the
    # modal coordinates of a reduced link 1 (each mode's largest translation is 1)
    scale = np.zeros(k)
    for mesh, mp, basis in ((crank_mesh, crank_map, crank_basis), (coupler_mesh, coupler_map, coupler_basis)):
        le = float(np.min(mesh.element_lengths))
        per_node = np.array([1.0, 1.0, 1.0 / le, 1.0 / le**2])
        dof_of = np.arange(mp.size) if basis is None else basis.boundary
        for i, r in enumerate(mp):
            if r >= 0:
                s_i = per_node[dof_of[i] % 4] if i < dof_of.size else 1.0
                scale[r] = max(scale[r], s_i)
    return FlexibleModel(
        links=links,
        crank_mesh=crank_mesh,
        coupler_mesh=coupler_mesh,
        crank=tuple(np.ascontiguousarray(a) for a in crank),
        coupler=tuple(np.ascontiguousarray(a) for a in coupler),
        crank_map=crank_map,
        coupler_map=coupler_map,
        crank_pairs=tip.reshape(1, 2),
        coupler_pairs=np.stack([cpl_a, cpl_b]),
        n_dofs=k,
        joint_dofs=np.array([coupler_map[0], coupler_map[1], crank_map[tip[0]], crank_map[tip[1]]]),
        slope_dofs=np.array([coupler_map[2], crank_map[tip_slope]]),
        slider_dof=int(coupler_map[cpl_b[0]]),
        dof_scale=scale,
        beta=2.0 * links.damping_ratio / w1,
        first_bending_frequency=w1,
        torque_row=torque_row,
        guide_row=guide_row,
        crank_basis=crank_basis,
        coupler_basis=coupler_basis,
    )


class _Design:
    """The parts of a scenario the flexible model depends on (:func:`build_flexible_model`: the mechanism, its
    counterweights, the links), compared and hashed by them, with a scenario to build it from."""

    __slots__ = ("key", "scenario")

    def __init__(self, scenario: Scenario, links: FlexibleLinks) -> None:
        self.key = (scenario.mechanism, scenario.counterweights, scenario.counterweight, links)
        self.scenario = scenario

    def __hash__(self) -> int:
        return hash(self.key)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _Design) and self.key == other.key


@functools.lru_cache(maxsize=16)
def _built_model(design: _Design) -> FlexibleModel:
    return build_flexible_model(design.scenario, design.key[3])


def _design_model(scenario: Scenario, links: FlexibleLinks) -> FlexibleModel:
    """:func:`build_flexible_model`, built once per design (the last few are kept: runs of one design at other
    speeds, clearances, contact laws or lengths share it); each call gets its own copy."""
    require_flexible_scenario(scenario)
    return copy.deepcopy(_built_model(_Design(scenario, links)))


def _link_basis(arrays: list[np.ndarray], boundary: list[int], modes: int) -> CraigBampton:
    """Craig-Bampton basis of one link from its link-frame stiffness and mass (counterweight included), augmented
    with the static response to the d'Alembert loads of the rigid motion (:func:`.fem.reduction.craig_bampton`)."""
    n = arrays[0].shape[0]
    translations = np.array([i for i in range(n) if i % 4 in (0, 1)])
    n_interior = n - len(boundary)
    loads = np.column_stack(
        [arrays[4], arrays[5], arrays[6]]
    )  # d'Alembert loads of the rigid motion: P0, H0, H1+R
    return craig_bampton(arrays[1], arrays[0], boundary, min(modes, n_interior), translations, loads)


def _reduce_link(arrays: list[np.ndarray], basis: CraigBampton) -> list[np.ndarray]:
    """The link arrays (M, K, G, M_t, P0, H0, H1 + R, ij, W, axial constants) in the coordinates of ``basis``."""
    m, kk, g, mt, p0, h0, h1r, ij, wv, consts = arrays
    n = m.shape[0]
    out = [basis.reduce_matrix(x) for x in (m, kk, g, mt)]
    out += [basis.reduce_vector(v) for v in (p0, h0, h1r)]
    dense = []
    for q in range(wv.shape[0]):
        w = np.zeros((n, n))
        w[ij[:, 0], ij[:, 1]] = wv[q]
        dense.append(basis.reduce_matrix(w))
    out.extend(_sparse_stack(dense))
    out.append(consts)
    return out


# ----------------------------------------------------------------------------------------------------------
# compiled kernel

SWITCH_HYSTERESIS = 1e-6
"""Hysteresis of the contact switching function in units of ``d_ref`` = min(e, static penetration under the mean
nominal bearing force): contact starts when psi (units of e) exceeds +1e-6 d_ref / e and ends when it drops below
-1e-6 d_ref / e, a force error of order 1e-6 times that force (0.25 mN at the preset), so that a grazing contact
cannot cycle through zero-length phases."""


@njit(cache=True)
def _nominal(t, kin):
    """theta, phi, phi', phi'', coupler-origin acceleration in the coupler frame, slider acceleration."""
    l2, w, l3, s = kin[0], kin[1], kin[2], kin[3]
    th = w * t
    px, py = l2 * math.cos(th), l2 * math.sin(th)
    vy = w * px
    ax, ay = -w * w * px, -w * w * py
    sphi = (s - py) / l3
    cphi = math.sqrt(1.0 - sphi * sphi)
    phid = -vy / (l3 * cphi)
    phidd = (-ay / l3 + sphi * phid * phid) / cphi
    abx = ax - l3 * (phidd * sphi + phid * phid * cphi)
    return th, math.atan2(sphi, cphi), phid, phidd, cphi * ax + sphi * ay, -sphi * ax + cphi * ay, abx


def axial_force_coefficients(  # type: ignore[no-untyped-def]
    theta, phi, phid, phidd, aox, aoy, abx, omega, crank_constants, coupler_constants
):
    """Coefficients of the links' axial forces in the nominal motion (module docstring, eqs. A1-A5).

    Arguments: crank angle, coupler angle, rate and acceleration, the coupler origin's (A's) acceleration in
    the coupler frame, the slider acceleration (fixed x), the crank speed, and the constants
    ``(rhoA, l2)`` of the crank and ``(rhoA, rhoI, l3, m4, m, x_cw, b)`` of the coupler. Returns
    ``(crank (p0, p1, p2), coupler (p0, p1, p2, jump), counterweight force (F_x, F_y))``: in each link
    frame ``P(x) = p0 + p1 x + p2 x^2`` [N] (tension > 0), plus ``jump`` for ``x > x_cw`` on the coupler;
    ``F`` the d'Alembert force of the counterweight. Arithmetic, ``sin`` and ``cos`` only: floats, arrays
    and numba's nopython mode.
    """
    ra2, l2 = crank_constants[0], crank_constants[1]
    ra, ri, l3, m4 = coupler_constants[0], coupler_constants[1], coupler_constants[2], coupler_constants[3]
    m, xc, b = coupler_constants[4], coupler_constants[5], coupler_constants[6]
    w2 = phid * phid
    acx = aox - phidd * b - w2 * xc  # rigid acceleration of the counterweight, coupler frame
    acy = aoy + phidd * xc - w2 * b
    by = (ra * (0.5 * aoy * l3 * l3 + phidd * l3**3 / 3.0) + ri * l3 * phidd + m * (xc * acy - b * acx)) / l3
    bx = (-m4 * abx + np.sin(phi) * by) / np.cos(phi)
    fax = ra * l3 * (aox - 0.5 * w2 * l3) + m * acx - bx
    fay = ra * l3 * (aoy + 0.5 * phidd * l3) + m * acy - by
    tip = -(fax * np.cos(theta - phi) + fay * np.sin(theta - phi))
    zero = 0.0 * tip  # the crank's origin O is fixed (p1 = 0); arrays in, arrays out
    crank = (tip + 0.5 * ra2 * omega * omega * l2 * l2, zero, zero - 0.5 * ra2 * omega * omega)
    coupler = (-fax, ra * aox, -0.5 * ra * w2, m * acx)
    return crank, coupler, (-m * acx, -m * acy)


_axial_force_coefficients = njit(cache=True)(axial_force_coefficients)


@njit(cache=True, inline="always")
def _frame_rotation(g, gd, gdd):
    """Entries of T = [[c, s], [-s, c]] (c, s of the link angle g), D1 = [[-s, c], [-c, -s]] (T' = gd D1) and
    T'' = gdd D1 + gd^2 D2 with D2 = -T, row by row."""
    c, s = math.cos(g), math.sin(g)
    return (
        c, s, -s, c,
        -s, c, -c, -s,
        gdd * -s - gd * gd * c, gdd * c - gd * gd * s, gdd * -c + gd * gd * s, gdd * -s - gd * gd * c,
    )  # fmt: skip


@njit(cache=True, inline="always")
def _link_global_inplace(la, pw, pairs, g, gd, gdd, aox, aoy, beta, Mg, Cg, Kg, fg):
    """Eq. (29) for one link into ``Mg, Cg, Kg, fg``: fixed-frame translations at the ``pairs`` nodes, link frame
    elsewhere.

    ``pw`` (>= k): coefficients of the geometric stiffness ``sum_q pw[q] W[q]`` (link frame), the matrices ``W[q]``
    given on their common sparsity pattern (``la.geometric_pattern`` ``(nnz, 2)``, ``la.geometric_values``
    ``(k, nnz)``)."""
    M, K, G, Mt = la.mass, la.stiffness, la.gyroscopic, la.translational_mass
    P0, H0, H1R = la.rigid_load, la.first_moment, la.rotary_load
    Wij, Wv = la.geometric_pattern, la.geometric_values
    n = M.shape[0]
    for i in range(n):
        for j in range(n):
            cl = beta * K[i, j] + 2.0 * gd * G[i, j]
            Cg[i, j] = cl
            Kg[i, j] = K[i, j] + gdd * G[i, j] - gd * gd * Mt[i, j]
            Mg[i, j] = M[i, j]
        fg[i] = -(P0[i, 0] * aox + P0[i, 1] * aoy) + gd * gd * H0[i] - gdd * H1R[i]
    for e in range(Wij.shape[0]):  # geometric stiffness
        y = 0.0
        for q in range(Wv.shape[0]):
            y += pw[q] * Wv[q, e]
        Kg[Wij[e, 0], Wij[e, 1]] += y
    t00, t01, t10, t11, d00, d01, d10, d11, p00, p01, p10, p11 = _frame_rotation(g, gd, gdd)
    for q in range(pairs.shape[0]):
        a, b = pairs[q, 0], pairs[q, 1]
        for i in range(n):
            ma, mb = Mg[i, a], Mg[i, b]
            ca, cb = Cg[i, a], Cg[i, b]
            ka, kb = Kg[i, a], Kg[i, b]
            # columns: A T (+ derivative terms that use the untransformed M and C_l)
            Mg[i, a] = ma * t00 + mb * t10
            Mg[i, b] = ma * t01 + mb * t11
            Cg[i, a] = ca * t00 + cb * t10 + 2.0 * gd * (ma * d00 + mb * d10)
            Cg[i, b] = ca * t01 + cb * t11 + 2.0 * gd * (ma * d01 + mb * d11)
            Kg[i, a] = ka * t00 + kb * t10 + gd * (ca * d00 + cb * d10) + ma * p00 + mb * p10
            Kg[i, b] = ka * t01 + kb * t11 + gd * (ca * d01 + cb * d11) + ma * p01 + mb * p11
    for q in range(pairs.shape[0]):
        a, b = pairs[q, 0], pairs[q, 1]
        for j in range(n):
            ma, mb = Mg[a, j], Mg[b, j]
            Mg[a, j] = t00 * ma + t10 * mb
            Mg[b, j] = t01 * ma + t11 * mb
            ca, cb = Cg[a, j], Cg[b, j]
            Cg[a, j] = t00 * ca + t10 * cb
            Cg[b, j] = t01 * ca + t11 * cb
            ka, kb = Kg[a, j], Kg[b, j]
            Kg[a, j] = t00 * ka + t10 * kb
            Kg[b, j] = t01 * ka + t11 * kb
        fa, fb = fg[a], fg[b]
        fg[a] = t00 * fa + t10 * fb
        fg[b] = t01 * fa + t11 * fb


@njit(cache=True)
def _link_global(la, pw, pairs, g, gd, gdd, aox, aoy, beta, Mg, Cg, Kg, fg, X, Y):
    """:func:`_link_global_inplace`, with copies of ``C_g, K_g`` in the scratch ``X, Y`` (the former interface)."""
    _link_global_inplace(la, pw, pairs, g, gd, gdd, aox, aoy, beta, Mg, Cg, Kg, fg)
    X[:, :] = Cg
    Y[:, :] = Kg


class LinkArrays(NamedTuple):
    """Moving-frame matrices of one link (eq. 26 terms), as the kernel takes them."""

    mass: np.ndarray
    stiffness: np.ndarray
    gyroscopic: np.ndarray
    translational_mass: np.ndarray
    rigid_load: np.ndarray
    """P0 (n, 2): load per unit frame-origin acceleration."""
    first_moment: np.ndarray
    """H0 (n,): load per unit gamma'^2."""
    rotary_load: np.ndarray
    """H1 + R (n,): load per unit gamma''."""
    geometric_pattern: np.ndarray
    """(nnz, 2) common sparsity pattern of the geometric-stiffness matrices (empty without stiffening)."""
    geometric_values: np.ndarray
    """(k, nnz) the geometric-stiffness matrices W_q on that pattern."""
    axial_constants: np.ndarray
    """Constants of the link's nominal axial force (:func:`axial_force_coefficients`)."""


class LinkBlock(NamedTuple):
    """One link's diagonal block of the step matrix ``S``: its free DOFs."""

    free: np.ndarray
    """Link DOFs that are not fixed, ascending."""
    rows: np.ndarray
    """Their reduced DOFs (ascending)."""


class StepPattern(NamedTuple):
    """Static structure of the reduced step matrix ``S = M + c_g C + c_b K`` (:func:`step_pattern`)."""

    separate: bool
    """The two links share no reduced DOF, each link's DOF map is increasing and the slider sits on the coupler:
    ``S`` is block diagonal, built and solved link by link (:func:`_alpha_system_links`, :func:`_solve_blocks`)."""
    crank: LinkBlock
    coupler: LinkBlock
    slider_link_dof: int
    """The coupler DOF carrying the slider (its reduced DOF ``slider_dof``)."""


class KernelModel(NamedTuple):
    """The assembled flexible mechanism as the compiled kernel takes it."""

    kinematics: np.ndarray
    """(l2, omega, l3, s)."""
    beta: float
    crank: LinkArrays
    coupler: LinkArrays
    crank_pairs: np.ndarray
    coupler_pairs: np.ndarray
    crank_map: np.ndarray
    coupler_map: np.ndarray
    slider_dof: int
    slider_mass: float
    joint_dofs: np.ndarray
    """Reduced DOFs (coupler A x, y, crank tip x, y)."""
    slope_dofs: np.ndarray
    """Reduced DOFs of the coupler A slope and the crank tip slope (friction moment, relative rotation)."""
    has_joint: bool
    dof_scale: np.ndarray
    torque_row: int
    guide_row: int
    pattern: StepPattern


class GeneralizedAlpha(NamedTuple):
    """Coefficients of the generalized-alpha scheme for a spectral radius rho_inf (Chung-Hulbert)."""

    alpha_m: float
    alpha_f: float
    gamma: float
    beta: float
    c1: float
    """(1 - alpha_f) / (1 - alpha_m)."""

    @classmethod
    def from_spectral_radius(cls, rho: float) -> GeneralizedAlpha:
        am = (2.0 * rho - 1.0) / (rho + 1.0)
        af = rho / (rho + 1.0)
        gam = 0.5 - am + af
        return cls(am, af, gam, 0.25 * (gam + 0.5) ** 2, (1.0 - af) / (1.0 - am))


class KernelState(NamedTuple):
    """Where the compiled kernel starts (and ends): time, reduced DOFs, their rates, contact mode."""

    t: float
    displacements: np.ndarray
    velocities: np.ndarray
    in_contact: bool
    impact_velocity: float
    """Normal approach velocity at the last impact [m/s] (laws with an impact-velocity dependence)."""
    step: float = 0.0
    """Step size to try first [s]; <= 0: ``FlexRunSettings.h0``. An end state carries the controller's next step,
    so that a run resumed from it (e.g. in chunks) continues with the step size it had."""


class FlexRunSettings(NamedTuple):
    """Time span, error control and budgets of one compiled flexible run."""

    t1: float
    t_start: float
    h0: float
    rtol: float
    joint_scale: float
    """d_ref [m]: the joint offset error is measured against rtol * d_ref (module docstring)."""
    max_step: float
    max_steps: int
    scheme: GeneralizedAlpha


@njit(cache=True)
def _geometric_coefficients(t, model):
    """Nominal motion at ``t`` (:func:`_nominal`) and the coefficients of each link's geometric-stiffness
    matrices W (empty arrays without stiffening)."""
    pw_crank = np.zeros(model.crank.geometric_values.shape[0])
    pw_coupler = np.zeros(model.coupler.geometric_values.shape[0])
    return _geometric_coefficients_into(t, model, pw_crank, pw_coupler)


@njit(cache=True, inline="always")
def _geometric_coefficients_into(t, model, pw_crank, pw_coupler):
    """:func:`_geometric_coefficients` into the given coefficient arrays (zeroed first)."""
    th, phi, phid, phidd, aax, aay, abx = _nominal(t, model.kinematics)
    crank, coupler = model.crank, model.coupler
    pw_crank[:] = 0.0
    pw_coupler[:] = 0.0
    if pw_coupler.size > 0:
        pc, pp, fcw = _axial_force_coefficients(
            th,
            phi,
            phid,
            phidd,
            aax,
            aay,
            abx,
            model.kinematics[1],
            crank.axial_constants,
            coupler.axial_constants,
        )
        for q in range(3):
            pw_crank[q] = pc[q]
            pw_coupler[q] = pp[q]
        if pw_crank.size > 3:  # crank counterweights: their load m omega^2 (x_c, b), one matrix per omega^2
            pw_crank[3] = model.kinematics[1] * model.kinematics[1]
        if pw_coupler.size > 3:  # counterweight: jump of P at its station, its arm (eq. 19b)
            pw_coupler[3], pw_coupler[4], pw_coupler[5] = pp[3], fcw[0], fcw[1]
    return th, phi, phid, phidd, aax, aay, abx, pw_crank, pw_coupler


@njit(cache=True)
def _assemble(t, model, wk, Mr, Cr, Kr, fr):
    th, phi, phid, phidd, aax, aay, abx, pw_crank, pw_coupler = _geometric_coefficients(t, model)
    crank, coupler = model.crank, model.coupler
    Mr[:, :] = 0.0
    Cr[:, :] = 0.0
    Kr[:, :] = 0.0
    fr[:] = 0.0
    for link in range(2):
        if link == 0:
            la, pairs, mp, pw = crank, model.crank_pairs, model.crank_map, pw_crank
            g, gd, gdd, aox, aoy = th, model.kinematics[1], 0.0, 0.0, 0.0
            off = 0
        else:
            la, pairs, mp, pw = coupler, model.coupler_pairs, model.coupler_map, pw_coupler
            g, gd, gdd, aox, aoy = phi, phid, phidd, aax, aay
            off = 6
        n = la.mass.shape[0]
        Mg, Cg, Kg, fg = wk[off], wk[off + 1], wk[off + 2], wk[off + 3]
        _link_global_inplace(
            la, pw, pairs, g, gd, gdd, aox, aoy, model.beta, Mg[:n, :n], Cg[:n, :n], Kg[:n, :n], fg[:n, 0]
        )
        for i in range(n):
            ri = mp[i]
            if ri < 0:
                continue
            fr[ri] += fg[i, 0]
            for j in range(n):
                rj = mp[j]
                if rj < 0:
                    continue
                Mr[ri, rj] += Mg[i, j]
                Cr[ri, rj] += Cg[i, j]
                Kr[ri, rj] += Kg[i, j]
    Mr[model.slider_dof, model.slider_dof] += model.slider_mass
    fr[model.slider_dof] -= model.slider_mass * abx
    return phid


@njit(cache=True, inline="always")
def _link_alpha_system(
    la,
    pairs,
    mp,
    pw,
    g,
    gd,
    gdd,
    aox,
    aoy,
    beta,
    lw,
    free,
    extra,
    extra_mass,
    extra_load,
    cb,
    cg,
    qs,
    vs,
    sol,
):  # type: ignore[no-untyped-def]
    """One link's block of the generalized-alpha system (:func:`_alpha_system`) straight from its eq. (29) matrices
    (:func:`_link_global_inplace`): ``S_b = M + c_g C + c_b K`` on the link's free DOFs ``free`` (into ``lw``'s block)
    and the residual ``f - C v* - K q*`` into ``sol[:, 0]`` at their reduced DOFs ``mp[free]``. ``lw``: the link's
    scratch (:func:`link_step_workspace`). ``extra``: a link DOF carrying a point mass ``extra_mass`` in the fixed
    frame with the load ``-extra_load`` (the slider on the coupler), or -1. With no reduced DOF shared between the
    links and increasing maps, every number equals the assembled route's (:func:`_assemble`, :func:`_alpha_system`):
    the same operations in the same order (the residual of each row summed over ascending columns), the other terms
    exact zeros."""
    Mg, Cg, Kg, fg, ql, vl, Sb = lw[0], lw[1], lw[2], lw[3], lw[4], lw[5], lw[6]
    _link_global_inplace(la, pw, pairs, g, gd, gdd, aox, aoy, beta, Mg, Cg, Kg, fg)
    if extra >= 0:
        Mg[extra, extra] += extra_mass
        fg[extra] -= extra_load
    n = fg.size
    nb = free.size
    for j in range(n):
        rj = mp[j]
        if rj >= 0:
            ql[j], vl[j] = qs[rj], vs[rj]
        else:
            ql[j], vl[j] = 0.0, 0.0
    for ii in range(nb):
        i = free[ii]
        for jj in range(nb):
            j = free[jj]
            Sb[ii, jj] = Mg[i, j] + cg * Cg[i, j] + cb * Kg[i, j]
    ii = 0
    while ii + 4 <= nb:  # four rows at a time: four independent sums, each in ascending columns
        i0, i1, i2, i3 = free[ii], free[ii + 1], free[ii + 2], free[ii + 3]
        r0, r1, r2, r3 = fg[i0], fg[i1], fg[i2], fg[i3]
        for j in range(n):
            vj, qj = vl[j], ql[j]
            r0 -= Cg[i0, j] * vj + Kg[i0, j] * qj
            r1 -= Cg[i1, j] * vj + Kg[i1, j] * qj
            r2 -= Cg[i2, j] * vj + Kg[i2, j] * qj
            r3 -= Cg[i3, j] * vj + Kg[i3, j] * qj
        sol[mp[i0], 0], sol[mp[i1], 0], sol[mp[i2], 0], sol[mp[i3], 0] = r0, r1, r2, r3
        ii += 4
    while ii < nb:
        i = free[ii]
        r = fg[i]
        for j in range(n):
            r -= Cg[i, j] * vl[j] + Kg[i, j] * ql[j]
        sol[mp[i], 0] = r
        ii += 1


def link_step_workspace(n: int, n_free: int, n_rhs: int, n_geometric: int) -> tuple[np.ndarray, ...]:
    """Scratch of :func:`_link_alpha_system` and of the block solve for a link of ``n`` DOFs, ``n_free`` of them free,
    ``n_rhs`` right-hand sides and ``n_geometric`` geometric-stiffness matrices: ``(M_g, C_g, K_g, f_g, q*, v*, S_b,
    B_b, p_w)``."""
    return (
        np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n)), np.zeros(n), np.zeros(n), np.zeros(n),
        np.zeros((n_free, n_free)), np.zeros((n_free, n_rhs)), np.zeros(n_geometric),
    )  # fmt: skip


_link_step_workspace = njit(cache=True)(link_step_workspace)


@njit(cache=True, inline="always")
def _solve_blocks(pat, lws, sol):
    """``sol <- S^-1 sol`` for the block-diagonal ``S`` of :func:`_alpha_system_links` (each link's block in its
    scratch, solved by :func:`_solve_dense` on the block: the numbers of :func:`_solve_dense` on the whole ``S``, whose
    elimination skips the zero rows and adds exact zeros across the blocks). False when singular."""
    for link in range(2):
        blk = pat.crank if link == 0 else pat.coupler
        lw = lws[link]
        Sb, Bb = lw[6], lw[7]
        rows = blk.rows
        for ii in range(rows.size):
            for k in range(sol.shape[1]):
                Bb[ii, k] = sol[rows[ii], k]
        if not _solve_dense(Sb, Bb):
            return False
        for ii in range(rows.size):
            for k in range(sol.shape[1]):
                sol[rows[ii], k] = Bb[ii, k]
    return True


@njit(cache=True, inline="always")
def _alpha_predictors(h, U, V, Acc, a, sch, d, qs, vs):  # type: ignore[no-untyped-def]
    """The generalized-alpha predictors of a step of size ``h`` from ``(U, V, Acc, a)``: ``d`` (the old
    accelerations' share of ``a_{n+1}``), ``qs`` and ``vs`` (displacements and velocities without the new
    accelerations). Returns ``(cb, cg)``, the factors of the new acceleration in ``U_{n+1}`` and ``V_{n+1}``."""
    cb = h * h * sch.beta * sch.c1
    cg = h * sch.gamma * sch.c1
    for i in range(U.size):
        d[i] = (sch.alpha_f * Acc[i] - sch.alpha_m * a[i]) / (1.0 - sch.alpha_m)
        qs[i] = U[i] + h * V[i] + h * h * (0.5 - sch.beta) * a[i] + h * h * sch.beta * d[i]
        vs[i] = V[i] + h * (1.0 - sch.gamma) * a[i] + h * sch.gamma * d[i]
    return cb, cg


@njit(cache=True, inline="always")
def _alpha_system_links(t, h, U, V, Acc, a, model, lws, sch, sol, d, qs, vs):  # type: ignore[no-untyped-def]
    """:func:`_assemble` at ``t`` and :func:`_alpha_system` in one pass, link by link (:func:`_link_alpha_system`,
    ``lws`` the crank's and the coupler's scratch), without the reduced ``M, C, K``: the same ``S``, residual,
    predictors and ``(cb, cg)``, and ``phi'``; ``S`` as the links' diagonal blocks in ``lws`` (:func:`_solve_blocks`).
    Requires ``model.pattern.separate``."""
    cb, cg, phid, _ = _alpha_system_pattern(
        t, h, U, V, Acc, a, model, model.pattern, lws, sch, sol, d, qs, vs
    )
    return cb, cg, phid


@njit(cache=True, inline="always")
def _alpha_system_pattern(t, h, U, V, Acc, a, model, pat, lws, sch, sol, d, qs, vs):  # type: ignore[no-untyped-def]
    """:func:`_alpha_system_links` on the block pattern ``pat`` (a model's own, or the several-joint model's, whose
    slider may be a body of its own); also returns the slider's nominal acceleration ``x_B''``."""
    th, phi, phid, phidd, aax, aay, abx, pw_crank, pw_coupler = _geometric_coefficients_into(
        t, model, lws[0][8], lws[1][8]
    )
    cb, cg = _alpha_predictors(h, U, V, Acc, a, sch, d, qs, vs)
    for i in range(U.size):
        for k in range(sol.shape[1] - 1):
            sol[i, 1 + k] = 0.0
    _link_alpha_system(
        model.crank, model.crank_pairs, model.crank_map, pw_crank, th, model.kinematics[1], 0.0, 0.0, 0.0,
        model.beta, lws[0], pat.crank.free, -1, 0.0, 0.0, cb, cg, qs, vs, sol,
    )  # fmt: skip
    _link_alpha_system(
        model.coupler, model.coupler_pairs, model.coupler_map, pw_coupler, phi, phid, phidd, aax, aay,
        model.beta, lws[1], pat.coupler.free, pat.slider_link_dof, model.slider_mass, model.slider_mass * abx,
        cb, cg, qs, vs, sol,
    )  # fmt: skip
    return cb, cg, phid, abx


@njit(cache=True)
def _reaction(wk_off, n, mp, row, U, V, A, wk):
    """Generalized reaction at a fixed link DOF ``row``: [M U'' + C U' + K U - f]_row (link ``wk_off``)."""
    Mg, Cg, Kg, fg = wk[wk_off], wk[wk_off + 1], wk[wk_off + 2], wk[wk_off + 3]
    r = -fg[row, 0]
    for j in range(n):
        rj = mp[j]
        if rj >= 0:
            r += Mg[row, j] * A[rj] + Cg[row, j] * V[rj] + Kg[row, j] * U[rj]
    return r


@njit(cache=True, inline="always")
def _link_reaction(la, pw, pairs, g, gd, gdd, aox, aoy, beta, mp, row, U, V, A, u, v, w):
    """Row ``row`` of one link's eq. (29) residual, ``[M_g U'' + C_g U' + K_g U - f_g]_row``, without assembling.

    Equal to :func:`_reaction` on the matrices of :func:`_link_global`: the link-frame kinematics ``u = T U``,
    ``u' = T U' + T' U``, ``u'' = T U'' + 2 T' U' + T'' U`` (at the fixed-frame pairs; fixed DOFs zero) enter the
    link-frame rows of eq. (26), which are premultiplied by ``T^T`` when ``row`` belongs to a pair. Costs one or two
    rows instead of the link's matrices. ``u, v, w``: scratch of the link's size."""
    M, K, G, Mt = la.mass, la.stiffness, la.gyroscopic, la.translational_mass
    P0, H0, H1R = la.rigid_load, la.first_moment, la.rotary_load
    Wij, Wv = la.geometric_pattern, la.geometric_values
    n = M.shape[0]
    for i in range(n):
        r = mp[i]
        if r >= 0:
            u[i], v[i], w[i] = U[r], V[r], A[r]
        else:
            u[i], v[i], w[i] = 0.0, 0.0, 0.0
    t00, t01, t10, t11, d00, d01, d10, d11, p00, p01, p10, p11 = _frame_rotation(g, gd, gdd)
    ra, rb = row, -1
    for q in range(pairs.shape[0]):
        a, b = pairs[q, 0], pairs[q, 1]
        ua, ub, va, vb, wa, wb = u[a], u[b], v[a], v[b], w[a], w[b]
        u[a] = t00 * ua + t01 * ub
        u[b] = t10 * ua + t11 * ub
        v[a] = t00 * va + t01 * vb + gd * (d00 * ua + d01 * ub)
        v[b] = t10 * va + t11 * vb + gd * (d10 * ua + d11 * ub)
        w[a] = t00 * wa + t01 * wb + 2.0 * gd * (d00 * va + d01 * vb) + p00 * ua + p01 * ub
        w[b] = t10 * wa + t11 * wb + 2.0 * gd * (d10 * va + d11 * vb) + p10 * ua + p11 * ub
        if row == a or row == b:
            ra, rb = a, b
    res_a, res_b = 0.0, 0.0
    for k in range(2):
        i = ra if k == 0 else rb
        if i < 0:
            continue
        r = -(-(P0[i, 0] * aox + P0[i, 1] * aoy) + gd * gd * H0[i] - gdd * H1R[i])
        for j in range(n):
            r += (
                M[i, j] * w[j]
                + (beta * K[i, j] + 2.0 * gd * G[i, j]) * v[j]
                + (K[i, j] + gdd * G[i, j] - gd * gd * Mt[i, j]) * u[j]
            )
        for e in range(Wij.shape[0]):
            if Wij[e, 0] == i:
                y = 0.0
                for q in range(Wv.shape[0]):
                    y += pw[q] * Wv[q, e]
                r += y * u[Wij[e, 1]]
        if k == 0:
            res_a = r
        else:
            res_b = r
    if rb < 0:
        return res_a
    if row == ra:
        return t00 * res_a + t10 * res_b
    return t01 * res_a + t11 * res_b


@njit(cache=True, inline="always")
def _reactions_at_into(t, model, U, V, A, scratch, pw_crank, pw_coupler):
    """Driving torque, guide force and (ideal pin) the coupler A node's reaction (x, y) at ``t``, the
    geometric-stiffness coefficients in the given arrays."""
    th, phi, phid, phidd, aax, aay, _abx, pw_crank, pw_coupler = _geometric_coefficients_into(
        t, model, pw_crank, pw_coupler
    )
    crank, coupler = model.crank, model.coupler
    w0 = model.kinematics[1]
    u, v, w = scratch[0], scratch[1], scratch[2]
    nc, npl = crank.mass.shape[0], coupler.mass.shape[0]
    torque = _link_reaction(
        crank, pw_crank, model.crank_pairs, th, w0, 0.0, 0.0, 0.0, model.beta, model.crank_map, model.torque_row,
        U, V, A, u[:nc], v[:nc], w[:nc],
    )  # fmt: skip
    guide = _link_reaction(
        coupler, pw_coupler, model.coupler_pairs, phi, phid, phidd, aax, aay, model.beta, model.coupler_map,
        model.guide_row, U, V, A, u[:npl], v[:npl], w[:npl],
    )  # fmt: skip
    fx = fy = 0.0
    if not model.has_joint:
        fx = _link_reaction(
            coupler, pw_coupler, model.coupler_pairs, phi, phid, phidd, aax, aay, model.beta, model.coupler_map,
            0, U, V, A, u[:npl], v[:npl], w[:npl],
        )  # fmt: skip
        fy = _link_reaction(
            coupler, pw_coupler, model.coupler_pairs, phi, phid, phidd, aax, aay, model.beta, model.coupler_map,
            1, U, V, A, u[:npl], v[:npl], w[:npl],
        )  # fmt: skip
    return torque, guide, fx, fy


@njit(cache=True)
def _joint(U, V, jd):
    return (U[jd[0]] - U[jd[2]], U[jd[1]] - U[jd[3]], V[jd[0]] - V[jd[2]], V[jd[1]] - V[jd[3]])


@njit(cache=True)
def _hermite(th, h, x0, v0, x1, v1):
    t2, t3 = th * th, th * th * th
    h00, h10, h01, h11 = 2 * t3 - 3 * t2 + 1.0, t3 - 2 * t2 + th, -2 * t3 + 3 * t2, t3 - t2
    d00, d10, d01, d11 = 6 * t2 - 6 * th, 3 * t2 - 4 * th + 1.0, -6 * t2 + 6 * th, 3 * t2 - 2 * th
    return h00 * x0 + h10 * h * v0 + h01 * x1 + h11 * h * v1, (d00 * x0 + d01 * x1) / h + d10 * v0 + d11 * v1


@njit(cache=True)
def _joint_at(th, h, j0, j1):
    """Joint offset and rate at fraction ``th`` of a step from the cubic Hermite interpolant."""
    x0, xd0 = _hermite(th, h, j0[0], j0[2], j1[0], j1[2])
    x1, xd1 = _hermite(th, h, j0[1], j0[3], j1[1], j1[3])
    return x0, x1, xd0, xd1


@njit(cache=True)
def _psi_of(x0, x1, xd0, xd1, cp, v_imp):
    d = math.sqrt(x0 * x0 + x1 * x1)
    if d == 0.0:
        return contact_switch(-cp.clearance, 0.0, cp, v_imp)
    return contact_switch(d - cp.clearance, (x0 * xd0 + x1 * xd1) / d, cp, v_imp)


@njit(cache=True)
def _switch_in_step(h, j0, j1, cp, v_imp, active, hyst):
    """Contact-mode switch inside an accepted step: ``(switched, th_end)``.

    The switching function ``psi - target`` (``target = -hyst`` in contact, ``+hyst`` in flight: the hysteresis band
    around ``psi = 0``) is evaluated on the cubic Hermite interpolant of the joint offset between the step's ends
    ``j0 = (x0, x1, xd0, xd1)`` and ``j1`` at the quarter points; in the first quarter where it has crossed to the
    other mode's side the crossing is bracketed to ``EVENT_XTOL`` of the step fraction. ``th_end`` is the bracket's
    far end (the state there is in the new mode), 1.0 when the mode holds over the whole step.
    """
    switched = False
    th_lo = 0.0
    th_hi = 1.0
    target = -hyst if active else hyst
    for q in range(1, 5):
        th_q = 0.25 * q
        y0, y1, yd0, yd1 = _joint_at(th_q, h, j0, j1)
        s_q = _psi_of(y0, y1, yd0, yd1, cp, v_imp) - target
        if (active and s_q <= 0.0) or ((not active) and s_q > 0.0):
            switched = True
            th_hi = th_q
            break
        th_lo = th_q
    if not switched:
        return False, 1.0
    y0, y1, yd0, yd1 = _joint_at(th_lo, h, j0, j1)
    g_lo = _psi_of(y0, y1, yd0, yd1, cp, v_imp) - target
    y0, y1, yd0, yd1 = _joint_at(th_hi, h, j0, j1)
    g_hi = _psi_of(y0, y1, yd0, yd1, cp, v_imp) - target
    br = event_bracket(th_lo, g_lo, th_hi, g_hi)
    while event_bracket_open(br, EVENT_XTOL):
        th_m = event_bracket_point(br)
        y0, y1, yd0, yd1 = _joint_at(th_m, h, j0, j1)
        g_m = _psi_of(y0, y1, yd0, yd1, cp, v_imp) - target
        new_side = (active and g_m <= 0.0) or ((not active) and g_m > 0.0)
        br = event_bracket_update(br, th_m, g_m, new_side)
    return True, br.hi


@njit(cache=True)
def _step_force_extremes(fbuf, t, h, th_end, j0, j1, cp, v_imp, active):
    """Smallest and largest normal contact force on the accepted part ``[t, t + th_end h]`` of a step: ``(f_lo, f_hi)``.

    The normal force of the current mode (no friction slip) at the four quarter points of the accepted part, from the
    Hermite interpolant of the joint offset between ``j0`` and ``j1``, goes into the force sample buffer ``fbuf``;
    its refined extremes (``push_force_sample``) give the bounds.
    """
    f_lo, f_hi = np.inf, -np.inf
    for q in range(1, 5):
        th_q = 0.25 * q * th_end
        y0, y1, yd0, yd1 = _joint_at(th_q, h, j0, j1)
        fq = contact_force(y0, y1, yd0, yd1, cp, v_imp, active, 0.0)[2]
        lo_q, hi_q = push_force_sample(fbuf, t + th_q * h, fq)
        f_lo = min(f_lo, lo_q)
        f_hi = max(f_hi, hi_q)
    return f_lo, f_hi


@njit(cache=True)
def _slip(model, cp, V, phid):
    """Sliding velocity of the links' relative rotation, r_p ((phi' + slope_A') - (omega + slope_tip'))."""
    sd = model.slope_dofs
    return cp.pin_radius * (phid + V[sd[0]] - model.kinematics[1] - V[sd[1]])


@njit(cache=True)
def _solve_small(J, r, out):
    """out = J^-1 r for a 2x2 or 3x3 J (Cramer); returns False when J is singular."""
    n = r.size
    if n == 2:
        det = J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]
        if det == 0.0 or not math.isfinite(det):
            return False
        out[0] = (J[1, 1] * r[0] - J[0, 1] * r[1]) / det
        out[1] = (J[0, 0] * r[1] - J[1, 0] * r[0]) / det
        return True
    c00 = J[1, 1] * J[2, 2] - J[1, 2] * J[2, 1]
    c01 = J[1, 2] * J[2, 0] - J[1, 0] * J[2, 2]
    c02 = J[1, 0] * J[2, 1] - J[1, 1] * J[2, 0]
    det = J[0, 0] * c00 + J[0, 1] * c01 + J[0, 2] * c02
    if det == 0.0 or not math.isfinite(det):
        return False
    out[0] = (
        c00 * r[0]
        + (J[0, 2] * J[2, 1] - J[0, 1] * J[2, 2]) * r[1]
        + (J[0, 1] * J[1, 2] - J[0, 2] * J[1, 1]) * r[2]
    ) / det
    out[1] = (
        c01 * r[0]
        + (J[0, 0] * J[2, 2] - J[0, 2] * J[2, 0]) * r[1]
        + (J[0, 2] * J[1, 0] - J[0, 0] * J[1, 2]) * r[2]
    ) / det
    out[2] = (
        c02 * r[0]
        + (J[0, 1] * J[2, 0] - J[0, 0] * J[2, 1]) * r[1]
        + (J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]) * r[2]
    ) / det
    return True


@njit(cache=True)
def _joint_load(model, F, rhs, col):
    """Add the joint loads F = (F_x, F_y[, M]) to ``rhs[:, col]``: +F on the coupler A node, -F on the crank tip."""
    jd, sd = model.joint_dofs, model.slope_dofs
    rhs[jd[0], col] += F[0]
    rhs[jd[2], col] -= F[0]
    rhs[jd[1], col] += F[1]
    rhs[jd[3], col] -= F[1]
    if F.size > 2:
        rhs[sd[0], col] += F[2]
        rhs[sd[1], col] -= F[2]


@njit(cache=True)
def _solve_dense(S, B):
    """B <- S^-1 B in place (Gaussian elimination with partial pivoting; S is overwritten); False when singular.

    The systems are small (tens of DOFs) and solved once or twice a step: an in-place elimination avoids the
    copies, checks and allocations of a LAPACK call, which cost more than the arithmetic at this size."""
    n = S.shape[0]
    k = B.shape[1]
    for c in range(n):
        p = c
        big = abs(S[c, c])
        for r in range(c + 1, n):
            v = abs(S[r, c])
            if v > big:
                big, p = v, r
        if big == 0.0 or not math.isfinite(big):
            return False
        if p != c:
            for j in range(c, n):
                S[c, j], S[p, j] = S[p, j], S[c, j]
            for j in range(k):
                B[c, j], B[p, j] = B[p, j], B[c, j]
        inv = 1.0 / S[c, c]
        for r in range(c + 1, n):
            f = S[r, c] * inv
            if f != 0.0:
                for j in range(c + 1, n):
                    S[r, j] -= f * S[c, j]
                for j in range(k):
                    B[r, j] -= f * B[c, j]
    for c in range(n - 1, -1, -1):
        inv = 1.0 / S[c, c]
        for j in range(k):
            v = B[c, j]
            for m in range(c + 1, n):
                v -= S[c, m] * B[m, j]
            B[c, j] = v * inv
    return True


def step_workspace(n: int, nf: int) -> tuple[np.ndarray, ...]:
    """Scratch arrays of :func:`_step` for ``n`` DOFs and ``nf`` joint loads: (S, rhs|solution, d, q*, v*)."""
    return (np.zeros((n, n)), np.zeros((n, 1 + nf)), np.zeros(n), np.zeros(n), np.zeros(n))


_step_workspace = njit(cache=True)(step_workspace)


@njit(cache=True)
def _alpha_system(h, U, V, Acc, a, mats, sch, S, sol, d, qs, vs):  # type: ignore[no-untyped-def]
    """The generalized-alpha step's linear system at ``t + h``: the predictors ``qs``, ``vs`` (displacements and
    velocities without the new accelerations), ``d`` (the old accelerations' share of ``a_{n+1}``), the matrix
    ``S = M + cg C + cb K`` and the residual in ``sol[:, 0]``; the joint-load columns ``sol[:, 1:]`` zeroed for the
    caller's unit loads. Returns ``(cb, cg)``, the factors of the new acceleration in ``U_{n+1}`` and
    ``V_{n+1}``."""
    Mr, Cr, Kr, fr = mats
    n = U.size
    cb, cg = _alpha_predictors(h, U, V, Acc, a, sch, d, qs, vs)
    for i in range(n):
        r = fr[i]
        for j in range(n):
            S[i, j] = Mr[i, j] + cg * Cr[i, j] + cb * Kr[i, j]
            r -= Cr[i, j] * vs[j] + Kr[i, j] * qs[j]
        sol[i, 0] = r
        for k in range(sol.shape[1] - 1):
            sol[i, 1 + k] = 0.0
    return cb, cg


@njit(cache=True, inline="always")
def _alpha_update(sol, f, qs, vs, d, cb, cg, sch, new):  # type: ignore[no-untyped-def]
    """The new state ``new = (U, V, Acc, a)`` at ``t + h`` from the solved system (``sol[:, 0]`` the accelerations
    under the residual, ``sol[:, 1 + k]`` under unit load ``k``) and the joint loads ``f``."""
    Un, Vn, An, an = new
    for i in range(qs.size):
        acc_i = sol[i, 0]
        for k in range(f.size):
            acc_i += sol[i, 1 + k] * f[k]
        An[i] = acc_i
        Un[i] = qs[i] + cb * acc_i
        Vn[i] = vs[i] + cg * acc_i
        an[i] = sch.c1 * acc_i + d[i]


@njit(cache=True, inline="always")
def _step(h, t_new, U, V, Acc, a, mats, wk, model, cp, active, v_imp, F, sch, new, Fout, ws):
    """One generalized-alpha step from (U, V, Acc, a) to ``t_new = t + h``; returns (success, phi' at ``t_new``).

    The system at ``t_new``: built link by link (:func:`_alpha_system_links`) and solved block by block
    (:func:`_solve_blocks`) when ``model.pattern.separate``, else assembled into ``mats`` (:func:`_assemble`,
    :func:`_alpha_system`) and solved densely: the same numbers either way. The joint loads (force, and the
    friction moment when there is friction) are condensed: the linear solve gives the accelerations for the
    residual and for unit joint loads, and a small Newton iteration on the contact law closes the system. ``ws``:
    :func:`step_workspace`, the links' :func:`link_step_workspace` and the Newton iteration's scratch.
    """
    S, sol, d, qs, vs, lws, nw = ws
    nf = F.size
    jd, sd = model.joint_dofs, model.slope_dofs
    pat = model.pattern
    if pat.separate:
        cb, cg, phid = _alpha_system_links(t_new, h, U, V, Acc, a, model, lws, sch, sol, d, qs, vs)
    else:
        phid = _assemble(t_new, model, wk, *mats)
        cb, cg = _alpha_system(h, U, V, Acc, a, mats, sch, S, sol, d, qs, vs)
    # unit joint loads (+ on the coupler A node, - on the crank tip; :func:`_joint_load`)
    sol[jd[0], 1] += 1.0
    sol[jd[2], 1] -= 1.0
    sol[jd[1], 2] += 1.0
    sol[jd[3], 2] -= 1.0
    if nf > 2:
        sol[sd[0], 3] += 1.0
        sol[sd[1], 3] -= 1.0
    if pat.separate:
        if not _solve_blocks(pat, lws, sol):
            return False, phid
    elif not _solve_dense(S, sol):
        return False, phid
    f, base, G, y, res, law, J, df = nw
    for k in range(nf):
        f[k] = 0.0
    if active:
        # joint offset, its rate and the relative rotation rate as affine functions of the joint loads
        base[0] = qs[jd[0]] - qs[jd[2]] + cb * (sol[jd[0], 0] - sol[jd[2], 0])
        base[1] = qs[jd[1]] - qs[jd[3]] + cb * (sol[jd[1], 0] - sol[jd[3], 0])
        base[2] = vs[jd[0]] - vs[jd[2]] + cg * (sol[jd[0], 0] - sol[jd[2], 0])
        base[3] = vs[jd[1]] - vs[jd[3]] + cg * (sol[jd[1], 0] - sol[jd[3], 0])
        base[4] = cp.pin_radius * (
            phid - model.kinematics[1] + vs[sd[0]] - vs[sd[1]] + cg * (sol[sd[0], 0] - sol[sd[1], 0])
        )
        for k in range(nf):
            c = 1 + k
            G[0, k] = cb * (sol[jd[0], c] - sol[jd[2], c])
            G[1, k] = cb * (sol[jd[1], c] - sol[jd[3], c])
            G[2, k] = cg * (sol[jd[0], c] - sol[jd[2], c])
            G[3, k] = cg * (sol[jd[1], c] - sol[jd[3], c])
            G[4, k] = cg * cp.pin_radius * (sol[sd[0], c] - sol[sd[1], c])
        for k in range(nf):
            f[k] = F[k]
        ok = False
        for _it in range(50):
            _joint_state(base, G, f, y)
            _law_loads(y, cp, v_imp, law)
            scale = 1.0
            for k in range(nf):
                res[k] = f[k] - law[k]
                scale += abs(law[k])
            err = 0.0
            for k in range(nf):
                err += abs(res[k])
            if err < 1e-11 * scale:
                ok = True
                break
            # Jacobian of the residual by finite differences of the law along each load
            eps = 1e-7 * scale
            for k in range(nf):
                f[k] += eps
                _joint_state(base, G, f, y)
                _law_loads(y, cp, v_imp, df)
                f[k] -= eps
                for r in range(nf):
                    J[r, k] = (1.0 if r == k else 0.0) - (df[r] - law[r]) / eps
            if not _solve_small(J, res, df):
                break
            for k in range(nf):
                f[k] -= df[k]
        if not ok:
            return False, phid
    _alpha_update(sol, f, qs, vs, d, cb, cg, sch, new)
    for k in range(nf):
        Fout[k] = f[k]
    return True, phid


@njit(cache=True, inline="always")
def _joint_state(base, G, f, y):
    for r in range(5):
        v = base[r]
        for k in range(f.size):
            v += G[r, k] * f[k]
        y[r] = v


@njit(cache=True, inline="always")
def _law_loads(y, cp, v_imp, out):
    """Joint loads the contact law gives at joint state y = (x, x', slip): (F_x, F_y[, r_p F_t])."""
    fx, fy, _fn, ft = contact_force(y[0], y[1], y[2], y[3], cp, v_imp, True, y[4])
    out[0] = fx
    out[1] = fy
    if out.size > 2:
        out[2] = cp.pin_radius * ft


@njit(cache=True)
def _acceleration_system(U, V, mats):
    """The system ``M A = F - C V - K U`` of the consistent accelerations at the state ``(U, V)``, before the joint
    loads: a copy of ``M`` and the right-hand side as one column (``mats = (M, C, K, F)``)."""
    Mr, Cr, Kr, fr = mats
    n = U.size
    rhs = np.zeros((n, 1))
    S = np.empty((n, n))
    for i in range(n):
        r = fr[i]
        for j in range(n):
            r -= Cr[i, j] * V[j] + Kr[i, j] * U[j]
            S[i, j] = Mr[i, j]
        rhs[i, 0] = r
    return S, rhs


@njit(cache=True)
def _consistent_acceleration(U, V, mats, model, F, out):
    S, rhs = _acceleration_system(U, V, mats)
    n = U.size
    _joint_load(model, F, rhs, 0)
    if not _solve_dense(S, rhs):
        return False
    for i in range(n):
        out[i] = rhs[i, 0]
    return True


@njit(cache=True)
def _loads_at_switch(model, cp, U, V, phid, v_imp, active, F):
    """Joint loads from the law at the state (U, V) (after a mode switch)."""
    j1 = _joint(U, V, model.joint_dofs)
    fx, fy, _fn, ft = contact_force(j1[0], j1[1], j1[2], j1[3], cp, v_imp, active, _slip(model, cp, V, phid))
    F[0], F[1] = fx, fy
    if F.size > 2:
        F[2] = cp.pin_radius * ft


@njit(cache=True)
def _flexible_start(model, cp, run, t_out, state, acc):
    """The kernel state of a run starting from ``state`` (:class:`KernelState`), with its buffers: what
    :func:`_flexible_resume` advances. ``acc`` (:func:`new_accumulator`) is the statistics accumulator. Every
    array in the returned tuple is updated in place by each resumed chunk."""
    has_joint = model.has_joint
    n = model.dof_scale.size
    nc, npl = model.crank.mass.shape[0], model.coupler.mass.shape[0]
    nmax = max(nc, npl)
    wk = np.zeros((12, nmax, nmax))
    mats = (np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n)), np.zeros(n))
    U, V, Acc, a = state.displacements.copy(), state.velocities.copy(), np.zeros(n), np.zeros(n)
    new = (np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n))
    nf = 3 if (has_joint and cp.friction > 0.0 and cp.pin_radius > 0.0) else 2
    F = np.zeros(nf)
    Fn = np.zeros(nf)
    pat = model.pattern
    lws = (
        _link_step_workspace(nc, pat.crank.free.size, 1 + nf, model.crank.geometric_values.shape[0]),
        _link_step_workspace(npl, pat.coupler.free.size, 1 + nf, model.coupler.geometric_values.shape[0]),
    )
    nw = (
        np.zeros(nf),
        np.zeros(5),
        np.zeros((5, nf)),
        np.zeros(5),
        np.zeros(nf),
        np.zeros(nf),
        np.zeros((nf, nf)),
        np.zeros(nf),
    )
    ws = (*_step_workspace(n, nf), lws, nw)
    n_out = t_out.size
    out_u = np.zeros((n_out, n))
    out_v = np.zeros((n_out, n))
    out_a = np.zeros((n_out, n))
    out_f = np.zeros((n_out, 4))
    out_mode = np.zeros(n_out, dtype=np.bool_)
    out_r = np.zeros((n_out, 2))
    fbuf = np.zeros(5)
    v_imp = state.impact_velocity
    t = state.t
    active = state.in_contact and has_joint
    phid = _assemble(t, model, wk, *mats)
    f_start = 0.0
    if active:  # resumed in contact: the law's loads at the state
        _loads_at_switch(model, cp, U, V, phid, v_imp, active, F)
        js = _joint(U, V, model.joint_dofs)
        f_start = contact_force(js[0], js[1], js[2], js[3], cp, v_imp, active, 0.0)[2]
    _consistent_acceleration(U, V, mats, model, F, Acc)
    a[:] = Acc
    push_force_sample(fbuf, t, f_start)
    h = run.h0 if state.step <= 0.0 else state.step
    scalars = np.array([t, h, v_imp, phid])  # t, h, v_imp, phid
    counts = np.zeros(6, dtype=np.int64)  # nsol, nacc, nrej, status, j_out, active
    counts[0] = 1
    counts[5] = 1 if active else 0
    fields = (U, V, Acc, a, F, Fn, fbuf, acc)
    out = (out_u, out_v, out_a, out_f, out_mode, out_r)
    return scalars, counts, fields, new, wk, mats, out, ws


@njit(cache=True)
def _flexible_resume(model, cp, run, t_out, log_t, log_kind, state, pause_at):
    """Advance the run ``state`` (:func:`_flexible_start`) until ``run.t1``, a failure, or ``pause_at``
    accepted steps in all (status 0 with ``t < run.t1``: call again to go on). The state carries everything a
    step depends on, so a run cut into any chunks computes exactly the numbers of an uncut one."""
    scalars, counts, fields, new, wk, mats, out, ws = state
    U, V, Acc, a, F, Fn, fbuf, acc = fields
    out_u, out_v, out_a, out_f, out_mode, _out_r = out
    adhesive = ADHESIVE[cp.law]
    e = cp.clearance
    hyst = SWITCH_HYSTERESIS * run.joint_scale / e
    has_joint = model.has_joint
    jd = model.joint_dofs
    scale = model.dof_scale
    sch = run.scheme
    t1, t_start, rtol = run.t1, run.t_start, run.rtol
    joint_tol = rtol * run.joint_scale
    n = scale.size
    errc = abs(sch.beta - 1.0 / 6.0)
    Un, Vn, An, an = new
    nf = F.size
    n_out = t_out.size
    t, h, v_imp, phid = scalars[0], scalars[1], scalars[2], scalars[3]
    nsol, nacc, nrej, status, j_out = counts[0], counts[1], counts[2], counts[3], counts[4]
    active = counts[5] != 0
    while t < t1 and status == END:
        if nacc >= run.max_steps:
            status = STEP_BUDGET
            break
        if nacc >= pause_at:
            break
        if h > run.max_step:
            h = run.max_step
        if t + h > t1:
            h = t1 - t
        if h < 1e-15 * max(1.0, t):
            status = STEP_UNDERFLOW
            break
        ok, phid_new = _step(h, t + h, U, V, Acc, a, mats, wk, model, cp, active, v_imp, F, sch, new, Fn, ws)
        nsol += 1
        if not ok:
            h *= 0.25
            nrej += 1
            continue
        # local error estimate
        err = 0.0
        for i in range(n):
            ei = h * h * errc * (An[i] - Acc[i]) / (rtol * e * scale[i])
            err += ei * ei
        err = math.sqrt(err / n)
        if has_joint:
            ex = h * h * errc * ((An[jd[0]] - An[jd[2]]) - (Acc[jd[0]] - Acc[jd[2]])) / joint_tol
            ey = h * h * errc * ((An[jd[1]] - An[jd[3]]) - (Acc[jd[1]] - Acc[jd[3]])) / joint_tol
            err = max(err, math.sqrt(ex * ex + ey * ey))
        if not math.isfinite(err):
            status = NON_FINITE
            break
        if err > 1.0:
            h *= max(0.2, 0.9 * err ** (-1.0 / 3.0))
            nrej += 1
            continue
        # mode switch inside the step?
        switched = False
        th_end = 1.0
        if has_joint:
            j0 = _joint(U, V, jd)
            j1 = _joint(Un, Vn, jd)
            switched, th_end = _switch_in_step(h, j0, j1, cp, v_imp, active, hyst)
        # accepted part [t, t + th_end h] of the step, in the current mode: samples and statistics
        t_end = t + th_end * h
        if has_joint:
            f_lo, f_hi = _step_force_extremes(fbuf, t, h, th_end, j0, j1, cp, v_imp, active)
        else:
            f_lo, f_hi = 0.0, 0.0
        while j_out < n_out and t_out[j_out] <= t_end:
            th_o = (t_out[j_out] - t) / h
            for i in range(n):
                out_u[j_out, i], out_v[j_out, i] = _hermite(th_o, h, U[i], V[i], Un[i], Vn[i])
                out_a[j_out, i] = (1.0 - th_o) * Acc[i] + th_o * An[i]
            if has_joint:
                y0, y1, yd0, yd1 = _joint_at(th_o, h, _joint(U, V, jd), _joint(Un, Vn, jd))
                slip = (1.0 - th_o) * _slip(model, cp, V, phid) + th_o * _slip(model, cp, Vn, phid_new)
                fx, fy, fnn, ftt = contact_force(y0, y1, yd0, yd1, cp, v_imp, active, slip)
                out_f[j_out, 0], out_f[j_out, 1], out_f[j_out, 2], out_f[j_out, 3] = fx, fy, fnn, ftt
            out_mode[j_out] = active
            j_out += 1
        if not adhesive:  # the refined minimum of a non-adhesive law at a graze: no negative force
            f_lo = max(f_lo, 0.0)
        record_interval(acc, t, t_end, t_start, active, f_lo, f_hi)
        nacc += 1
        if switched:
            # the state at the located switch, from the step's cubic Hermite interpolant
            for i in range(n):
                U[i], V[i] = _hermite(th_end, h, U[i], V[i], Un[i], Vn[i])
        else:
            for i in range(n):
                U[i], V[i], Acc[i], a[i] = Un[i], Vn[i], An[i], an[i]
            for k in range(nf):
                F[k] = Fn[k]
        t = t_end
        if switched:
            active = not active
            j1 = _joint(U, V, jd)
            if active:
                d = math.sqrt(j1[0] ** 2 + j1[1] ** 2)
                v_imp = (j1[0] * j1[2] + j1[1] * j1[3]) / d if d > 0 else 0.0
            if not record_transition(acc, log_t, log_kind, t, t_start, IMPACT if active else LOSS):
                status = EVENT_LOG_FULL
                break
            phid = _assemble(t, model, wk, *mats)
            _loads_at_switch(model, cp, U, V, phid, v_imp, active, F)
            _consistent_acceleration(U, V, mats, model, F, Acc)
            nsol += 1
            a[:] = Acc
            reset_force_samples(fbuf)
            push_force_sample(fbuf, t, contact_force(j1[0], j1[1], j1[2], j1[3], cp, v_imp, active, 0.0)[2])
        else:
            phid = phid_new
            h *= min(2.0, max(0.2, 0.9 * (err if err > 1e-12 else 1e-12) ** (-1.0 / 3.0)))
    scalars[0], scalars[1], scalars[2], scalars[3] = t, h, v_imp, phid
    counts[0], counts[1], counts[2], counts[3], counts[4] = nsol, nacc, nrej, status, j_out
    counts[5] = 1 if active else 0


@njit(cache=True)
def _reactions_at_samples(model, t_out, out_u, out_v, out_a, n_done, out_r, out_f, out_mode):
    """Reactions at the first ``n_done`` output samples from their states ``(out_u, out_v, out_a)``: driving
    torque and guide force into ``out_r``; an ideal pin's joint force (the coupler A node's reaction) into
    ``out_f`` (``F_x, F_y, F_n``) with ``out_mode`` set (always in contact). With a clearance joint ``out_f`` and
    ``out_mode`` are not touched (they may be empty)."""
    has_joint = model.has_joint
    nc, npl = model.crank.mass.shape[0], model.coupler.mass.shape[0]
    nmax = max(nc, npl)
    scratch = np.zeros((3, nmax))
    pw_crank = np.zeros(model.crank.geometric_values.shape[0])
    pw_coupler = np.zeros(model.coupler.geometric_values.shape[0])
    for k in range(n_done):
        torque, guide, fx, fy = _reactions_at_into(
            t_out[k], model, out_u[k], out_v[k], out_a[k], scratch, pw_crank, pw_coupler
        )
        out_r[k, 0] = torque
        out_r[k, 1] = guide
        if not has_joint:  # ideal pin: the force on the coupler is its A node's residual
            out_f[k, 0], out_f[k, 1], out_f[k, 2] = fx, fy, math.sqrt(fx * fx + fy * fy)
            out_mode[k] = True


@njit(cache=True)
def _flexible_reactions(model, t_out, state):
    """Reactions (driving torque, guide force) at the output samples of a finished run ``state``
    (:func:`_reactions_at_samples`)."""
    _scalars, counts, _fields, _new, _wk, _mats, out, _ws = state
    out_u, out_v, out_a, out_f, out_mode, out_r = out
    _reactions_at_samples(model, t_out, out_u, out_v, out_a, counts[4], out_r, out_f, out_mode)


class SampledReactions:
    """The driving torque and the guide force at a run's output samples, ``(n, 2)``, evaluated once on first
    access (:attr:`array`) from the samples' states (:func:`_reactions_at_samples`, the code an eager evaluation
    runs, so the same numbers). A run with a clearance joint needs them for no statistic; most callers read only
    the statistics. Holds the samples' rates and accelerations until then. Also the several-joint model's
    (:mod:`clearance_env.flexible_multi`), whose A may be an ideal pin (``model.has_joint`` false)."""

    def __init__(
        self, model: KernelModel, t: np.ndarray, u: np.ndarray, v: np.ndarray, a: np.ndarray
    ) -> None:
        self._inputs: tuple | None = (model, t, u, v, a)
        self._array: np.ndarray | None = None

    @property
    def array(self) -> np.ndarray:
        if self._array is None:
            assert self._inputs is not None
            model, t, u, v, a = self._inputs
            out = np.zeros((t.size, 2))
            n_pin = 0 if model.has_joint else t.size  # an ideal pin at A: its force is written too (not kept)
            _reactions_at_samples(
                model, np.ascontiguousarray(t), np.ascontiguousarray(u), np.ascontiguousarray(v),
                np.ascontiguousarray(a), t.size, out, np.zeros((n_pin, 4)), np.zeros(n_pin, dtype=np.bool_),
            )  # fmt: skip
            self._array, self._inputs = out, None
        return self._array

    def column(self, k: int) -> np.ndarray:
        """Column ``k`` (0: driving torque [N m], 1: guide force [N]) as a new array."""
        return self.array[:, k].copy()


@njit(cache=True)
def _integrate_flexible(model, cp, run, t_out, log_t, log_kind, state, acc):
    """Integrate from ``state`` (:class:`KernelState`: t, U, V, contact flag, impact velocity) to ``run.t1``
    in one call (:func:`_flexible_start`, :func:`_flexible_resume`, :func:`_flexible_reactions`).

    ``t_out`` (times >= state.t) are the output samples; ``acc`` (:func:`new_accumulator`) and the event log
    ``log_t, log_kind`` are updated in place, so a run can be resumed from the returned state with the same
    accumulator and log (and ``run.t1`` further on). Returns ``(status, t, nsol, nacc, nrej, out_u, out_f,
    out_mode, out_r, acc, n_done, end_state)``."""
    ks = _flexible_start(model, cp, run, t_out, state, acc)
    _flexible_resume(model, cp, run, t_out, log_t, log_kind, ks, run.max_steps)
    _flexible_reactions(model, t_out, ks)
    scalars, counts, fields, _new, _wk, _mats, out, _ws = ks
    out_u, _out_v, _out_a, out_f, out_mode, out_r = out
    U, V = fields[0], fields[1]
    end_state = KernelState(scalars[0], U.copy(), V.copy(), counts[5] != 0, scalars[2], scalars[1])
    return (
        counts[3],
        scalars[0],
        counts[0],
        counts[1],
        counts[2],
        out_u,
        out_f,
        out_mode,
        out_r,
        fields[7],
        counts[4],
        end_state,
    )


def _joint_error_scale(
    scenario: Scenario,
    contact: ResolvedContact,
    effective_mass: float,
    reference_force: float | None = None,
    error_scale: str = "contact",
) -> float:
    """Length [m] against which the joint offset error is measured: d_ref = min(e, static penetration under the mean
    nominal bearing force) (:func:`clearance_env.contact.contact_scales`), or ``e`` for ``error_scale="clearance"``."""
    if error_scale == "clearance":
        return float(scenario.clearance)
    return contact_scales(scenario, contact, effective_mass, reference_force).offset


def _links_uncoupled(crank_rows: np.ndarray, coupler_rows: np.ndarray) -> bool:
    """Whether the two links' reduced DOFs ``crank_rows``, ``coupler_rows`` make separate blocks of the step matrix
    that can be built link by link: no DOF shared, each map increasing (a row's sum over its link's columns then
    runs in the assembled order)."""
    return bool(
        not np.intersect1d(crank_rows, coupler_rows).size
        and all(bool(np.all(np.diff(r) > 0)) for r in (crank_rows, coupler_rows))
    )


def step_pattern(km: KernelModel) -> StepPattern:
    """The block structure of the step matrix of a :class:`KernelModel`: each link's free DOFs and their reduced DOFs;
    ``separate`` when no reduced DOF is shared between the links (``S`` block diagonal: a clearance joint; an ideal
    pin ties the crank tip to the coupler), both maps increase (so a row's sum over its link's columns runs in the
    assembled order) and the slider's DOF is the coupler's."""
    n = km.dof_scale.size
    blocks = []
    for dof_map in (km.crank_map, km.coupler_map):
        free = np.flatnonzero(dof_map >= 0).astype(np.int64)
        blocks.append(LinkBlock(free, dof_map[free].astype(np.int64)))
    rows = [b.rows for b in blocks]
    slider_link = np.flatnonzero(km.coupler_map == km.slider_dof)
    separate = (
        _links_uncoupled(rows[0], rows[1])
        and np.union1d(rows[0], rows[1]).size == n
        and slider_link.size == 1
    )
    return StepPattern(bool(separate), blocks[0], blocks[1], int(slider_link[0]) if slider_link.size else -1)


def kernel_model(scenario: Scenario, model: FlexibleModel) -> KernelModel:
    """The flexible model in the compiled kernel's form."""
    mech = scenario.mechanism
    km = KernelModel(
        kinematics=np.array([mech.crank_length, scenario.omega, mech.coupler_length, mech.offset]),
        beta=float(model.beta),
        crank=LinkArrays(*model.crank),
        coupler=LinkArrays(*model.coupler),
        crank_pairs=model.crank_pairs,
        coupler_pairs=model.coupler_pairs,
        crank_map=model.crank_map,
        coupler_map=model.coupler_map,
        slider_dof=int(model.slider_dof),
        slider_mass=float(mech.slider_mass),
        joint_dofs=model.joint_dofs,
        slope_dofs=model.slope_dofs,
        has_joint=bool(model.links.clearance),
        dof_scale=model.dof_scale,
        torque_row=int(model.torque_row),
        guide_row=int(model.guide_row),
        pattern=None,  # type: ignore[arg-type]  # set below from the assembled model
    )
    return km._replace(pattern=step_pattern(km))


def simulate_flexible(
    scenario: Scenario,
    *,
    links: FlexibleLinks | None = None,
    revolutions: float = 4.0,
    transient_revolutions: float = 1.0,
    samples_per_revolution: int = 3600,
    options: FlexibleOptions | None = None,
    effective_mass: float | None = None,
    initial_state: FlexibleState | None = None,
    progress: bool = False,
) -> SimulationResult:
    """Simulate the flexible-link mechanism with the clearance joint from the centred, undeformed start.

    Same arguments and result as :func:`clearance_env.rigid.simulate_rigid`, plus ``links`` (material,
    mesh, damping, ``clearance=False`` for an ideal joint). ``extras`` holds ``midspan_deflection`` [m]
    (coupler, relative to the chord A-B), ``first_bending_frequency`` [rad/s] and the model. A mechanism other than
    the slider-crank (a ``FourBar``, a ``Linkage`` of binary links) is the model of
    :func:`clearance_env.flexible_linkage.simulate_flexible_linkage` (``links.flexible`` names its flexible links).

    Parameters
    ----------
    scenario : Scenario
        Mechanism, counterweight, clearance joint and crank speed.
    links : FlexibleLinks, optional
        Material, section, mesh and damping of the links (default: steel, 2 + 4 elements).
    revolutions, transient_revolutions, samples_per_revolution, options, effective_mass, progress
        As for :func:`clearance_env.rigid.simulate_rigid` (``options`` a :class:`FlexibleOptions`).
    initial_state : FlexibleState, optional
        Start from this state (a warm start: ``extras["final_state"]`` of another run of the same model, at this or
        another crank speed, :meth:`FlexibleState.at_speed`) instead of the centred, undeformed one. The run starts
        at the state's crank angle; ``revolutions`` and ``transient_revolutions`` count from there.

    Returns
    -------
    SimulationResult
    """
    if not isinstance(scenario.mechanism, SliderCrank):  # a linkage of binary links: the general model
        from .simulation.registry import get_simulator

        simulate_flexible_linkage = get_simulator("flexible").linkage_function_object()
        if initial_state is not None:
            raise ValueError(
                f"initial_state = {initial_state!r}: the flexible model of a {type(scenario.mechanism).__name__} "
                "starts centred and undeformed; initial_state must be None"
            )
        return simulate_flexible_linkage(
            scenario,
            links=links,
            revolutions=revolutions,
            transient_revolutions=transient_revolutions,
            samples_per_revolution=samples_per_revolution,
            options=options,
            effective_mass=effective_mass,
        )
    options = options or FlexibleOptions()
    if getattr(scenario, "extra_joints", ()) or getattr(scenario.joint, "name", "A") == "B":
        return _simulate_several(
            scenario,
            links,
            revolutions,
            transient_revolutions,
            samples_per_revolution,
            options,
            effective_mass,
            initial_state,
        )
    grid = run_grid(
        scenario.omega,
        revolutions,
        transient_revolutions,
        samples_per_revolution,
        options.event_capacity(revolutions),
    )
    links = links or FlexibleLinks()
    if not isinstance(links, FlexibleLinks):
        raise ValueError(f"links = {links!r} must be a FlexibleLinks")
    model = _design_model(scenario, links)
    m_eff = cycle_mean_inertia(scenario) if effective_mass is None else float(effective_mass)
    contact = resolve_contact(scenario.joint.contact, scenario.clearance, m_eff, scenario.joint.pin_radius)
    reference_force = mean_bearing_force(scenario)
    omega = scenario.omega
    run = FlexRunSettings(
        t1=grid.t_end,
        t_start=grid.t_start,
        h0=1e-6 * grid.period,
        rtol=float(options.rtol),
        joint_scale=_joint_error_scale(scenario, contact, m_eff, reference_force, options.error_scale),
        max_step=options.max_step_fraction * grid.period,
        max_steps=options.step_budget(
            revolutions, contact_scales(scenario, contact, m_eff, reference_force).frequency, omega
        ),
        scheme=GeneralizedAlpha.from_spectral_radius(float(options.spectral_radius)),
    )
    t0 = 0.0
    if initial_state is None:
        start = KernelState(0.0, np.zeros(model.n_dofs), np.zeros(model.n_dofs), False, 0.0, 0.0)
    else:
        if not isinstance(initial_state, FlexibleState):
            raise ValueError(f"initial_state = {initial_state!r} must be a FlexibleState")
        if initial_state.displacements.shape != (model.n_dofs,):
            raise ValueError(
                f"initial_state has {initial_state.displacements.size} DOFs; this model has {model.n_dofs} "
                "(a state of another mesh, reduction or joint)"
            )
        st = initial_state.at_speed(omega)
        t0 = float(np.mod(st.crank_angle, 2.0 * math.pi)) / omega
        start = KernelState(
            t0,
            st.displacements.copy(),
            st.velocities.copy(),
            bool(st.in_contact),
            float(st.impact_velocity),
            0.0,
        )
        run = run._replace(t1=run.t1 + t0, t_start=run.t_start + t0)
    t_out, log_t, log_kind = grid.t_out + t0, grid.log_t, grid.log_kind
    wall = time.perf_counter()
    kmodel = kernel_model(scenario, model)
    state = _flexible_start(kmodel, contact.params, run, t_out, start, new_accumulator())
    scalars, counts, fields, _new, _wk, _mats, (out_u, out_v, out_a, out_f, out_mode, out_r), _ws = state

    def advance(pause_at: int) -> tuple[float, int, int]:
        _flexible_resume(kmodel, contact.params, run, t_out, log_t, log_kind, state, pause_at)
        return float(scalars[0]), int(counts[1]), int(counts[3])

    advance_in_chunks(
        advance, t0, run.t1, grid.period, first_chunk_steps=2_000, progress=progress, desc="flexible"
    )
    if not links.clearance:  # ideal pin: the joint force (the statistics' input) is a reaction
        _flexible_reactions(kmodel, t_out, state)
    status, t_reached, nsol, nacc, nrej, n_done = (int(counts[3]), float(scalars[0]), *counts[[0, 1, 2, 4]])
    acc = fields[7]
    end = KernelState(
        float(scalars[0]),
        fields[0].copy(),
        fields[1].copy(),
        bool(counts[5]),
        float(scalars[2]),
        float(scalars[1]),
    )
    wall = time.perf_counter() - wall
    t = t_out[:n_done]
    if links.clearance:
        stats = ContactStatistics.from_log(
            acc, log_t, log_kind, omega, run.t_start, min(t_reached, run.t1), reference_force
        )
    else:  # ideal pin: statistics of the sampled pin force (always in contact)
        stats = statistics_from_trace(t, out_f[:n_done, 2], omega, run.t_start, -np.inf, reference_force)
    n_log = int(acc[N_LOG])
    u = out_u[:n_done]
    jd = model.joint_dofs
    x = np.stack([u[:, jd[0]] - u[:, jd[2]], u[:, jd[1]] - u[:, jd[3]]], -1)
    deflection = _midspan_deflection(scenario, model, t, u)
    reactions = SampledReactions(kmodel, t, u, out_v[:n_done], out_a[:n_done]) if links.clearance else None
    return SimulationResult(
        model="flexible",
        status=0 if status == END else -1,
        message=status_message(status, "FlexibleOptions"),
        nfev=int(nsol),
        nsteps=int(nacc),
        nrejected=int(nrej),
        t=t,
        crank_angle=omega * t,
        contact_force=out_f[:n_done, :2].copy(),
        normal_force=out_f[:n_done, 2].copy(),
        penetration=np.hypot(x[:, 0], x[:, 1]) - scenario.clearance,
        in_contact=out_mode[:n_done].copy(),
        journal_offset=x,
        driving_torque=out_r[:n_done, 0].copy() if reactions is None else Deferred(reactions.column, (0,)),
        slider_force=out_r[:n_done, 1].copy() if reactions is None else Deferred(reactions.column, (1,)),
        statistics=stats,
        steady_start=run.t_start,
        event_times=log_t[:n_log].copy(),
        event_kinds=log_kind[:n_log].copy(),
        extras={
            "wall_time_s": wall,
            "effective_mass": m_eff,
            "contact": contact,
            "midspan_deflection": deflection,
            "first_bending_frequency": model.first_bending_frequency,
            "tangential_force": out_f[:n_done, 3].copy(),
            "dofs": u,
            "model": model,
            "final_state": FlexibleState(
                crank_angle=omega * float(end.t),
                omega=omega,
                displacements=end.displacements,
                velocities=end.velocities,
                in_contact=bool(end.in_contact),
                impact_velocity=float(end.impact_velocity),
            ),
        },
    )


@dataclass(frozen=True, eq=False)
class FlexibleState:
    """State of a flexible run at one instant, to start another run from (:func:`simulate_flexible`).

    The steady running of a design is periodic in the crank angle, so the state at the end of a run at speed
    ``omega`` is a good start for a neighbouring speed: displacements as they are, rates scaled by the speed ratio
    (:meth:`at_speed`). The contact mode and the last impact velocity are carried over."""

    crank_angle: float
    """Crank angle theta [rad] at the instant."""
    omega: float
    """Crank speed [rad/s] of the run the state belongs to."""
    displacements: np.ndarray = field(repr=False)
    """Reduced DOFs Q (the model's numbering, :class:`FlexibleModel`)."""
    velocities: np.ndarray = field(repr=False)
    """Their time derivatives."""
    in_contact: bool = False
    impact_velocity: float = 0.0
    """Normal approach velocity at the last impact [m/s]."""

    def __post_init__(self) -> None:
        q = np.asarray(self.displacements, dtype=float).ravel()
        v = np.asarray(self.velocities, dtype=float).ravel()
        if q.shape != v.shape or not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            raise ValueError("FlexibleState.displacements and velocities must be finite and of the same size")
        _check("FlexibleState", "omega", self.omega, 0.0)
        _check("FlexibleState", "crank_angle", self.crank_angle, -math.inf)
        object.__setattr__(self, "displacements", q)
        object.__setattr__(self, "velocities", v)

    def at_speed(self, omega: float) -> FlexibleState:
        """The state for crank speed ``omega``: the same shape of the periodic solution in the crank angle,
        so rates (and the impact velocity) scaled by ``omega / self.omega``."""
        r = _check("FlexibleState", "omega", omega, 0.0) / self.omega
        return FlexibleState(
            self.crank_angle, float(omega), self.displacements, r * self.velocities, self.in_contact,
            r * self.impact_velocity,
        )  # fmt: skip


def _midspan_deflection(scenario: Scenario, model: FlexibleModel, t: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Coupler transverse deflection at l3/2 relative to the chord through the deformed ends [m].

    Link-frame displacements from the reduced DOFs (the fixed-frame pairs rotated back by the nominal coupler angle;
    a reduced link's expanded by its basis), then the midspan element's field minus the mean of the two ends'
    transverse displacements. Only the link DOFs this reads are formed (the midspan element's eight, the ends'
    transverse ones): the arithmetic of each is that of forming them all."""
    mech = scenario.mechanism
    th = scenario.omega * t
    sphi = (mech.offset - mech.crank_length * np.sin(th)) / mech.coupler_length
    cphi = np.sqrt(1.0 - sphi**2)
    mesh = model.coupler_mesh
    basis = model.coupler_basis
    host, shape = mesh.station_shape_functions([0.5 * mech.coupler_length])
    dofs = mesh.element_dofs[host[0]]
    end = mesh.n_dofs - 4
    if basis is None:  # the link DOFs are the model's: form the ones read
        wanted = sorted({1, end + 1, *(int(d) for d in dofs)})
    else:  # every coordinate enters the expansion
        wanted = list(range(model.coupler_map.size))

    def stored(i: int) -> np.ndarray:
        r = model.coupler_map[i]
        return u[:, r] if r >= 0 else np.zeros(t.size)

    columns = {i: stored(i) for i in wanted}
    for a, b in model.coupler_pairs:  # fixed-frame translations back to the coupler frame
        if a in columns or b in columns:
            gx, gy = stored(a), stored(b)
            columns[a] = cphi * gx + sphi * gy
            columns[b] = -sphi * gx + cphi * gy
    if basis is None:
        field_of = columns
    else:
        local = np.zeros((t.size, model.coupler_map.size))
        for i, c in columns.items():
            local[:, i] = c
        full = basis.expand(local)
        field_of = {i: full[:, i] for i in (1, end + 1, *(int(d) for d in dofs))}
    ue = np.stack([field_of[int(d)] for d in dofs], axis=-1)[:, None, :]  # (n, 1, 8): the host element's
    mid = np.einsum("xrd,...xd->...xr", shape, ue)[:, 0, 1]
    return mid - 0.5 * (field_of[1] + field_of[end + 1])


def _no_event_log(joints: tuple[str, ...], name: str) -> np.ndarray:
    raise ValueError(
        f"SimulationResult.{name}: a flexible run with clearance at {joints} keeps each joint's statistics "
        "(joint_statistics), not one event log; simulate one joint at a time (Scenario.only_joint(name)) for its "
        "events"
    )


def _simulate_several(
    scenario: Scenario,
    links: FlexibleLinks | None,
    revolutions: float,
    transient_revolutions: float,
    samples_per_revolution: int,
    options: FlexibleOptions,
    effective_mass: float | None,
    initial_state: FlexibleState | None,
) -> SimulationResult:
    """:func:`simulate_flexible` with clearance at B, or at several joints (``Scenario.extra_joints``): the run of
    :func:`clearance_env.flexible_multi.simulate_flexible_multi`, the worst joint's histories as the result's."""
    from .simulation.registry import get_simulator

    # the multi-joint model builds on this module: found through the registry, not imported (no import circle)
    simulate_flexible_multi = get_simulator("flexible").several_joints_function_object()
    names = scenario.clearance_joint_names
    for arg, value in (("effective_mass", effective_mass), ("initial_state", initial_state)):
        if value is not None:
            raise ValueError(
                f"{arg} = {value!r}: a flexible run with clearance at {names} starts centred and takes each "
                f"joint's own cycle-mean M0; {arg} must be None"
            )
    res = simulate_flexible_multi(
        replace(scenario, extra_joints=()),
        scenario.clearance_joints,
        revolutions=revolutions,
        transient_revolutions=transient_revolutions,
        samples_per_revolution=samples_per_revolution,
        options=options,
        links=links,
    )
    worst = res.worst_joint
    mm = res.extras["model"]
    return worst_joint_result(
        "flexible",
        scenario,
        res,
        transient_revolutions,
        mechanism="slider-crank",
        driving_torque=Deferred(getattr, (res, "driving_torque")),  # the run's reactions, read on demand
        slider_force=Deferred(getattr, (res, "slider_force")),
        event_times=Deferred(_no_event_log, (names, "event_times")),
        event_kinds=Deferred(_no_event_log, (names, "event_kinds")),
        extras={
            "wall_time_s": res.extras["wall_time_s"],
            "contact": res.extras["contacts"][worst],
            "first_bending_frequency": mm.model.first_bending_frequency,
            "dofs": res.extras["dofs"],
            "model": mm,
            "joint_histories": {
                n: {"force": res.joint_forces[n], "journal_offset": res.journal_offsets[n], "in_contact": c}
                for n, c in res.in_contact.items()
            },
        },
    )


def simulate_flexible_sweep(
    scenario: Scenario,
    omegas: Sequence[float] | np.ndarray,
    *,
    links: FlexibleLinks | None = None,
    revolutions: float = 4.0,
    transient_revolutions: float = 1.0,
    warm_transient_revolutions: float = 0.5,
    samples_per_revolution: int = 3600,
    options: FlexibleOptions | None = None,
) -> list[SimulationResult]:
    """Flexible runs of one design at a sequence of crank speeds, each warm-started from its predecessor.

    The first point (and any point after a failed one) starts from rest with ``transient_revolutions`` before its
    steady window; every other point starts from the previous point's final state at the new speed
    (:meth:`FlexibleState.at_speed`) with ``warm_transient_revolutions`` only. Every point has the same steady
    window, ``revolutions - transient_revolutions`` revolutions. Order the speeds so that neighbours are close
    (e.g. ascending). The warm start only shortens the transient; the steady statistics are those of a cold start
    with enough transient revolutions (tested).

    Parameters
    ----------
    scenario : Scenario
        The design and operating point; its ``omega`` is replaced by each of ``omegas``.
    omegas : sequence of float
        Crank speeds [rad/s], in the order they are run.
    links, samples_per_revolution, options
        As for :func:`simulate_flexible`.
    revolutions, transient_revolutions : float
        Total and transient revolutions of a cold start (as for :func:`simulate_flexible`).
    warm_transient_revolutions : float
        Transient revolutions of a warm-started point, in [0, transient_revolutions].

    Returns
    -------
    list of SimulationResult
        One per speed, in order; ``extras["warm_start"]`` says whether the point was warm-started.
    """
    speeds = [float(w) for w in np.atleast_1d(np.asarray(omegas, dtype=float))]
    if not speeds:
        raise ValueError("omegas must hold at least one crank speed")
    steady = float(revolutions) - float(transient_revolutions)
    if not steady > 0.0:
        raise ValueError(
            f"revolutions = {revolutions!r} must exceed transient_revolutions = {transient_revolutions!r}"
        )
    warm = _check("simulate_flexible_sweep", "warm_transient_revolutions", warm_transient_revolutions, 0.0)
    if warm > float(transient_revolutions):
        raise ValueError(
            f"warm_transient_revolutions = {warm_transient_revolutions!r} must lie in "
            f"[0, transient_revolutions = {transient_revolutions!r}]"
        )
    out: list[SimulationResult] = []
    state: FlexibleState | None = None
    for w in speeds:
        sc = scenario.with_omega(w)
        if state is None:
            res = simulate_flexible(
                sc,
                links=links,
                revolutions=revolutions,
                transient_revolutions=transient_revolutions,
                samples_per_revolution=samples_per_revolution,
                options=options,
            )
        else:
            res = simulate_flexible(
                sc,
                links=links,
                revolutions=warm + steady,
                transient_revolutions=warm,
                samples_per_revolution=samples_per_revolution,
                options=options,
                initial_state=state,
            )
        res.extras["warm_start"] = state is not None
        state = res.extras["final_state"] if res.status == 0 else None
        out.append(res)
    return out
