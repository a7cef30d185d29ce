r"""Linkage descriptions of the standard mechanisms (frames and joint names of ``docs/models/linkage.md``).

* :func:`slider_crank_linkage`: the offset slider-crank of :class:`clearance_env.params.SliderCrank` (bodies
  ``crank``, ``coupler``, ``slider``; joints ``O2``, ``A``, ``B`` and the slider ``guide`` on the line ``y = s``).
  The slider is a point mass (zero centroidal inertia) whose frame, origin at B, stays parallel to the guide.
* :func:`four_bar_linkage`: the crank-rocker four-bar (bodies ``crank``, ``coupler``, ``rocker``; joints ``O2``,
  ``A``, ``B``, ``O4``; O2 at the origin, O4 at ``(ground_length, 0)``). Branch ``"open"``: B above the line O2-O4
  at ``theta = 0``, equivalently ``(B - A) x (O4 - A) < 0`` at every crank angle of a Grashof crank-rocker (the sign
  cannot change without the coupler and rocker folding onto one line); ``"crossed"``: the mirror assembly.
* :func:`inverted_slider_crank`: crank O2-A, a block pinned to the crank at A that slides on a rod pivoted at O4
  (the quick-return / oscillating-cylinder mechanism); test mechanism for a slider on a moving guide.
* :func:`watt_six_bar`: a Watt six-bar (the ground and the first loop's rocker are the two adjacent ternary
  links): the four-bar O2-A-B-O4 whose rocker carries a point C driving a second four-bar O4-C-D-O6.

The uniform-bar defaults (centre of mass mid-link, inertia ``m l^2 / 12``) are those of
:mod:`clearance_env.params`.
"""

from __future__ import annotations

import math
from typing import Any

from .._validate import require_finite, require_positive
from ..params import SliderCrank
from .description import Body, Driver, Linkage, Revolute, Slider

__all__ = ["four_bar_linkage", "inverted_slider_crank", "slider_crank_linkage", "watt_six_bar"]

FOUR_BAR_FIELDS = (
    "crank_length",
    "coupler_length",
    "rocker_length",
    "ground_length",
    "crank_mass",
    "coupler_mass",
    "rocker_mass",
)
"""Required fields of a four-bar (``params.FourBar``; also accepted from any object or keyword arguments)."""


def slider_crank_linkage(mechanism: SliderCrank) -> Linkage:
    """The offset slider-crank as a :class:`Linkage` (no counterweight: see :func:`compile_mechanism`)."""
    if not isinstance(mechanism, SliderCrank):
        raise ValueError(f"mechanism = {mechanism!r} must be a SliderCrank")
    l2, l3, s = mechanism.crank_length, mechanism.coupler_length, mechanism.offset
    phi = math.asin(s / l3)
    bx = l2 + l3 * math.cos(phi)
    return Linkage(
        bodies=(
            Body(
                "crank",
                mechanism.crank_mass,
                mechanism.crank_inertia,
                {"O2": (0, 0), "A": (l2, 0)},
                (l2 / 2, 0),
            ),
            Body(
                "coupler",
                mechanism.coupler_mass,
                mechanism.coupler_inertia,
                {"A": (0, 0), "B": (l3, 0)},
                (l3 / 2, 0),
            ),
            Body("slider", mechanism.slider_mass, 0.0, {"B": (0, 0), "guide": (0, 0)}, (0, 0)),
        ),
        joints=(
            Revolute("O2", "ground", "crank"),
            Revolute("A", "crank", "coupler"),
            Revolute("B", "coupler", "slider"),
            Slider("guide", body="slider", guide="ground", point="guide", direction=(1.0, 0.0)),
        ),
        driver=Driver("crank", "O2"),
        ground_points={"O2": (0.0, 0.0), "guide": (0.0, s)},
        assembly_guess={"crank": (0.0, 0.0, 0.0), "coupler": (l2, 0.0, phi), "slider": (bx, s, 0.0)},
    )


def _field(spec: Any, overrides: dict[str, Any], name: str, default: Any = None) -> Any:
    if name in overrides:
        return overrides[name]
    return getattr(spec, name, default) if spec is not None else default


def _com(label: str, value: Any, length: float) -> tuple[float, float]:
    if value is None:
        return (length / 2, 0.0)
    try:
        x, y = value
    except (TypeError, ValueError):
        raise ValueError(f"{label} = {value!r} must be None or a body-frame pair (x, y) [m]") from None
    return (require_finite(f"{label}[0]", x), require_finite(f"{label}[1]", y))


def four_bar_linkage(four_bar: Any = None, /, **fields: Any) -> Linkage:
    """The crank-rocker four-bar as a :class:`Linkage`.

    ``four_bar`` is a ``params.FourBar`` (or any object with its fields); keyword arguments override its fields or
    give them all. Fields: the lengths and masses of :data:`FOUR_BAR_FIELDS`, optional ``crank_inertia``,
    ``coupler_inertia``, ``rocker_inertia`` (None: ``m l^2 / 12``), ``crank_com``, ``coupler_com``, ``rocker_com``
    (None: mid-link) and ``branch`` (``"open"``, the default, or ``"crossed"``).
    """
    unknown = sorted(
        set(fields)
        - {*FOUR_BAR_FIELDS, "branch"}
        - {f"{b}_{k}" for b in ("crank", "coupler", "rocker") for k in ("inertia", "com")}
    )
    if unknown:
        raise ValueError(f"four_bar_linkage: unknown fields {unknown}")
    v: dict[str, Any] = {}
    for name in FOUR_BAR_FIELDS:
        value = _field(four_bar, fields, name)
        if value is None:
            raise ValueError(f"FourBar.{name} is missing")
        v[name] = require_positive(f"FourBar.{name}", value)
    l2, l3, l4, l1 = v["crank_length"], v["coupler_length"], v["rocker_length"], v["ground_length"]
    branch = _field(four_bar, fields, "branch", "open")
    if branch not in ("open", "crossed"):
        raise ValueError(f"FourBar.branch = {branch!r} must be 'open' or 'crossed'")
    bodies = []
    for name, length, points in (
        ("crank", l2, {"O2": (0.0, 0.0), "A": (l2, 0.0)}),
        ("coupler", l3, {"A": (0.0, 0.0), "B": (l3, 0.0)}),
        ("rocker", l4, {"O4": (0.0, 0.0), "B": (l4, 0.0)}),
    ):
        mass = v[f"{name}_mass"]
        inertia = _field(four_bar, fields, f"{name}_inertia")
        inertia = mass * length**2 / 12.0 if inertia is None else inertia
        com = _com(f"FourBar.{name}_com", _field(four_bar, fields, f"{name}_com"), length)
        bodies.append(Body(name, mass, inertia, points, com))
    # assembly at theta = 0: A = (l2, 0) on the line O2-O4, B on both circles
    d = l1 - l2
    u = (d * d + l3 * l3 - l4 * l4) / (2.0 * d) if d != 0.0 else 0.0
    h2 = l3 * l3 - u * u
    h = math.sqrt(h2) if h2 > 0.0 else 0.0
    by = h if branch == "open" else -h
    bx = l2 + u
    return Linkage(
        bodies=tuple(bodies),
        joints=(
            Revolute("O2", "ground", "crank"),
            Revolute("A", "crank", "coupler"),
            Revolute("B", "coupler", "rocker"),
            Revolute("O4", "ground", "rocker"),
        ),
        driver=Driver("crank", "O2"),
        ground_points={"O2": (0.0, 0.0), "O4": (l1, 0.0)},
        assembly_guess={
            "crank": (0.0, 0.0, 0.0),
            "coupler": (l2, 0.0, math.atan2(by, bx - l2)),
            "rocker": (l1, 0.0, math.atan2(by, bx - l1)),
        },
    )


def inverted_slider_crank(
    crank_length: float = 0.051,
    ground_length: float = 0.140,
    rod_length: float = 0.250,
    crank_mass: float = 0.114,
    block_mass: float = 0.120,
    rod_mass: float = 0.300,
    block_inertia: float = 2.0e-5,
) -> Linkage:
    """Crank O2-A; block pinned at A sliding on a rod pivoted at O4 = (ground_length, 0).

    Bodies ``crank`` (O2 -> A), ``block`` (origin A, frame parallel to the rod), ``rod`` (origin O4, x axis along the
    rod toward the block); joints ``O2``, ``A``, ``O4`` and the slider ``slide`` (the block's point ``slide`` = A on
    the rod's line through O4). The crank turns fully if ``crank_length < ground_length``.
    """
    l2 = require_positive("crank_length", crank_length)
    l1 = require_positive("ground_length", ground_length)
    lr = require_positive("rod_length", rod_length)
    if not l2 < l1:
        raise ValueError(f"crank_length = {crank_length!r} must be < ground_length = {ground_length!r}")
    angle = math.atan2(0.0, l2 - l1)  # rod from O4 toward A at theta = 0
    return Linkage(
        bodies=(
            Body("crank", crank_mass, crank_mass * l2**2 / 12, {"O2": (0, 0), "A": (l2, 0)}, (l2 / 2, 0)),
            Body("block", block_mass, block_inertia, {"A": (0, 0), "slide": (0, 0)}, (0, 0)),
            Body("rod", rod_mass, rod_mass * lr**2 / 12, {"O4": (0, 0), "slide": (0, 0)}, (lr / 2, 0)),
        ),
        joints=(
            Revolute("O2", "ground", "crank"),
            Revolute("A", "crank", "block"),
            Slider("slide", body="block", guide="rod"),
            Revolute("O4", "ground", "rod"),
        ),
        driver=Driver("crank", "O2"),
        ground_points={"O2": (0.0, 0.0), "O4": (l1, 0.0)},
        assembly_guess={"crank": (0, 0, 0), "block": (l2, 0.0, angle), "rod": (l1, 0.0, angle)},
    )


def watt_six_bar(
    rocker_point: tuple[float, float] = (-0.060, 0.030),
    link5_length: float = 0.100,
    rocker6_length: float = 0.060,
    o6: tuple[float, float] = (0.100, -0.150),
    link5_mass: float = 0.200,
    rocker6_mass: float = 0.150,
) -> Linkage:
    """A Watt six-bar: the four-bar of ``examples/four_bar.toml`` whose rocker (O4 -> B) carries the point C at
    ``rocker_point`` (rocker frame) driving the dyad C-D (``link5``, C -> D) and D-O6 (``rocker6``, O6 -> D).

    The defaults assemble over the full crank revolution (checked by the tests); other values may not.
    """
    base = four_bar_linkage(
        crank_length=0.051,
        coupler_length=0.152,
        rocker_length=0.127,
        ground_length=0.140,
        crank_mass=0.114,
        coupler_mass=0.341,
        rocker_mass=0.285,
    )
    l5 = require_positive("link5_length", link5_length)
    l6 = require_positive("rocker6_length", rocker6_length)
    cx, cy = (require_finite(f"rocker_point[{i}]", c) for i, c in enumerate(rocker_point))
    ox, oy = (require_finite(f"o6[{i}]", c) for i, c in enumerate(o6))
    rocker = base.body("rocker")
    rocker = Body("rocker", rocker.mass, rocker.inertia, {**rocker.points, "C": (cx, cy)}, rocker.com)
    # pose at theta = 0 of the first loop, then the dyad C-D-O6 (D on the side given by the cross product sign)
    rx, ry, ra = base.assembly_guess["rocker"]
    c_pt = (rx + cx * math.cos(ra) - cy * math.sin(ra), ry + cx * math.sin(ra) + cy * math.cos(ra))
    dx, dy = ox - c_pt[0], oy - c_pt[1]
    dist = math.hypot(dx, dy)
    u = (dist * dist + l5 * l5 - l6 * l6) / (2.0 * dist)
    h = math.sqrt(max(l5 * l5 - u * u, 0.0))
    ex, ey = dx / dist, dy / dist
    d_pt = (c_pt[0] + u * ex + h * ey, c_pt[1] + u * ey - h * ex)
    a5 = math.atan2(d_pt[1] - c_pt[1], d_pt[0] - c_pt[0])
    a6 = math.atan2(d_pt[1] - oy, d_pt[0] - ox)
    return Linkage(
        bodies=(
            base.body("crank"),
            base.body("coupler"),
            rocker,
            Body("link5", link5_mass, link5_mass * l5**2 / 12, {"C": (0, 0), "D": (l5, 0)}, (l5 / 2, 0)),
            Body(
                "rocker6", rocker6_mass, rocker6_mass * l6**2 / 12, {"O6": (0, 0), "D": (l6, 0)}, (l6 / 2, 0)
            ),
        ),
        joints=(
            *base.joints,
            Revolute("C", "rocker", "link5"),
            Revolute("D", "link5", "rocker6"),
            Revolute("O6", "ground", "rocker6"),
        ),
        driver=base.driver,
        ground_points={**base.ground_points, "O6": (ox, oy)},
        assembly_guess={
            **base.assembly_guess,
            "link5": (c_pt[0], c_pt[1], a5),
            "rocker6": (ox, oy, a6),
        },
    )
