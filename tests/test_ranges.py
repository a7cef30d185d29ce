"""One source of truth for the allowed parameter ranges: the module-level ``*_RANGE`` constants of the parameter
dataclasses. The validation uses them (tested at the edges), the TOML schema (``clearance-env design --help``) is
generated from them, and every range the docs, the CLI help and the field docstrings state is checked here."""

from __future__ import annotations

import ast
import itertools
import math
import re
from pathlib import Path

import pytest

from clearance_env import flexible, params
from clearance_env._validate import Interval
from clearance_env.robust.config import SCHEMA

ROOT = Path(__file__).resolve().parents[1]

# field -> (constant, the dataclass it validates, the TOML schema key or None)
FIELDS: dict[str, tuple[Interval, type, tuple[str, str] | None]] = {
    "youngs_modulus": (flexible.YOUNGS_MODULUS_RANGE, flexible.FlexibleLinks, ("links", "youngs_modulus")),
    "crank_youngs_modulus": (
        flexible.YOUNGS_MODULUS_RANGE,
        flexible.FlexibleLinks,
        ("links", "crank_youngs_modulus"),
    ),
    "density": (flexible.DENSITY_RANGE, flexible.FlexibleLinks, ("links", "density")),
    "depth": (flexible.SECTION_DEPTH_RANGE, flexible.FlexibleLinks, ("links", "depth")),
    "elements_crank": (flexible.ELEMENTS_RANGE, flexible.FlexibleLinks, ("links", "elements_crank")),
    "elements_coupler": (flexible.ELEMENTS_RANGE, flexible.FlexibleLinks, ("links", "elements_coupler")),
    "structural_damping": (
        flexible.STRUCTURAL_DAMPING_RANGE,
        flexible.FlexibleLinks,
        ("links", "structural_damping"),
    ),
    "modes": (flexible.MODES_RANGE, flexible.FlexibleLinks, None),
    "stiffness": (params.CONTACT_STIFFNESS_RANGE, params.ContactModel, ("clearance", "stiffness")),
    "damping_ratio": (params.DAMPING_RATIO_RANGE, params.ContactModel, ("clearance", "damping_ratio")),
    "friction": (params.FRICTION_RANGE, params.ContactModel, ("clearance", "friction")),
    "friction_velocity": (params.FRICTION_VELOCITY_RANGE, params.ContactModel, None),
    "restitution": (params.RESTITUTION_RANGE, params.ContactModel, ("clearance", "restitution")),
    "exponent": (params.EXPONENT_RANGE, params.ContactModel, ("clearance", "exponent")),
    "clearance": (params.CLEARANCE_RANGE, params.ClearanceJoint, ("clearance", "radius")),
    "radius": (params.CLEARANCE_RANGE, params.ClearanceJoint, ("clearance", "radius")),
    "pin_radius": (params.PIN_RADIUS_RANGE, params.ClearanceJoint, ("clearance", "pin_radius")),
    "omega": (params.OMEGA_RANGE, params.OperatingConditions, ("operating", "omega")),
}
DATACLASS_FIELD = {"structural_damping": "damping_ratio", "radius": "clearance"}
INTEGER_FIELDS = {"elements_crank", "elements_coupler", "modes"}

_NUM = r"-?(?:\d+(?:\.\d*)?|\.\d+)(?:e[+-]?\d+)?"
_INTERVAL = re.compile(rf"\bin\s+\$?([\[(])\s*({_NUM})\s*,\s*({_NUM})\s*([\])])")


def _parse(match: re.Match[str]) -> Interval:
    return Interval(
        float(match.group(2)), float(match.group(3)), match.group(1) == "(", match.group(4) == ")"
    )


def _same(a: Interval, b: Interval) -> bool:
    return (
        math.isclose(a.low, b.low, rel_tol=1e-12, abs_tol=0.0)
        and math.isclose(a.high, b.high, rel_tol=1e-12)
        and (a.low_open, a.high_open) == (b.low_open, b.high_open)
    )


_NAMES = "|".join(re.escape(n) for n in sorted(FIELDS, key=len, reverse=True))
_DOCS_NAME = re.compile(rf"`({_NAMES})`")
"""A field named in the docs: as code, ``name``."""
_HELP_NAME = re.compile(rf"(?<![\w-])({_NAMES}): |--({_NAMES.replace('_', '-')})\b")
"""A field named in a help text: a TOML key ``name: ...`` or an option ``--name``."""


def _stated(text: str, names: re.Pattern[str]) -> list[tuple[str, Interval, str]]:
    """(field, interval, context) for each 'in [a, b]' that follows a field's name in ``text`` (the nearest)."""
    out = []
    for m in _INTERVAL.finditer(text):
        before = text[max(0, m.start() - 160) : m.start()]
        found = list(names.finditer(before))
        if found:
            name = next(g for g in found[-1].groups() if g).replace("-", "_")
            out.append((name, _parse(m), before[found[-1].start() :] + m.group(0)))
    return out


def _docs_statements() -> list[tuple[str, str, Interval, str]]:
    out = []
    for path in [*sorted((ROOT / "docs").rglob("*.md")), ROOT / "README.md"]:
        if "api" in path.relative_to(ROOT / "docs").parts if path.is_relative_to(ROOT / "docs") else False:
            continue
        for i, line in enumerate(path.read_text().splitlines(), 1):
            for name, iv, ctx in _stated(line, _DOCS_NAME):
                out.append((f"{path.relative_to(ROOT)}:{i}", name, iv, ctx))
    return out


def test_the_docs_state_the_code_ranges() -> None:
    stated = _docs_statements()
    wrong = [f"{where}: {ctx!r} but the code says {FIELDS[n][0]}" for where, n, iv, ctx in stated]
    wrong = [w for (where, n, iv, _), w in zip(stated, wrong, strict=True) if not _same(iv, FIELDS[n][0])]
    assert not wrong, "\n".join(wrong)
    covered = {str(FIELDS[n][0]) for _, n, _, _ in stated}
    assert covered >= {
        str(flexible.YOUNGS_MODULUS_RANGE),
        str(params.CLEARANCE_RANGE),
        str(params.EXPONENT_RANGE),
    }


def test_the_toml_schema_and_design_help_state_the_code_ranges() -> None:
    from clearance_env.cli import build_parser

    for interval, _, key in FIELDS.values():
        if key is not None:
            assert str(interval) in SCHEMA[key[0]][key[1]], (key, SCHEMA[key[0]][key[1]], str(interval))
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for command, sp in sub.choices.items():
        text = " ".join(sp.format_help().split())
        for name, iv, ctx in _stated(text, _HELP_NAME):
            assert _same(iv, FIELDS[name][0]), (
                f"clearance-env {command} --help: {ctx!r}, code: {FIELDS[name][0]}"
            )


def _field_docstrings(module: object) -> dict[tuple[str, str], str]:
    tree = ast.parse(Path(module.__file__).read_text())  # type: ignore[attr-defined]
    out = {}
    for cls in (n for n in tree.body if isinstance(n, ast.ClassDef)):
        body = cls.body
        for a, b in itertools.pairwise(body):
            if isinstance(a, ast.AnnAssign) and isinstance(a.target, ast.Name):
                if (
                    isinstance(b, ast.Expr)
                    and isinstance(b.value, ast.Constant)
                    and isinstance(b.value.value, str)
                ):
                    out[(cls.name, a.target.id)] = " ".join(b.value.value.split())
    return out


def test_the_field_docstrings_state_the_code_ranges() -> None:
    docs = {**_field_docstrings(params), **_field_docstrings(flexible)}
    checked = 0
    for name, (interval, cls, _) in FIELDS.items():
        doc = docs.get((cls.__name__, DATACLASS_FIELD.get(name, name)), "")
        for m in _INTERVAL.finditer(doc):
            assert _same(_parse(m), interval), f"{cls.__name__}.{name} docstring {doc!r}, code: {interval}"
            checked += 1
    assert checked >= 10


def _make(cls: type, field: str, value: float) -> object:
    if cls is params.OperatingConditions:
        return cls(omega=value)
    return cls(**{field: value})


@pytest.mark.parametrize("name", sorted(FIELDS))
def test_the_validation_uses_the_constant(name: str) -> None:
    """The ends are accepted unless open; just outside (or at an open end) refused with the field named."""
    interval, cls, _ = FIELDS[name]
    field = DATACLASS_FIELD.get(name, name)
    step = 1 if name in INTEGER_FIELDS else None
    for end, is_open, sign in (
        (interval.low, interval.low_open, -1.0),
        (interval.high, interval.high_open, 1.0),
    ):
        if not is_open:
            _make(cls, field, int(end) if step else end)
        outside = (
            (int(end) + int(sign)) if step else (end if is_open else end + sign * max(abs(end), 1.0) * 1e-9)
        )
        with pytest.raises(ValueError, match=rf"{cls.__name__}\.{field} = "):
            _make(cls, field, outside)
