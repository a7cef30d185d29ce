"""The designs file: one reader for every command that takes ``--designs-file`` (``scan``, ``hparams``).

Format: CSV, UTF-8 (a byte-order mark is allowed and dropped). The first line that is neither blank nor a
comment is the header; it names the columns ``m`` (counterweight mass [kg]), ``a`` and ``b`` (its position [m]
from the coupler's centre of mass, along and across the coupler), optionally ``name`` (a label) and the extra
numeric columns the command accepts (``hparams``: ``omega`` [rad/s], ``clearance`` [m]), each once, in any
order; names are case-sensitive and stripped of spaces. Every following line is one design. Blank lines, and
lines whose first non-blank character is ``#``, are skipped (whole-line comments only: a ``#`` inside a line is
data). Every value must be a finite number (``name``: any text), and the design must make a valid
:class:`clearance_env.params.Counterweight`.

Every error is a ``ValueError`` of one line naming the file and the line (and the column where there is one),
including a file that is not UTF-8 text (the line of the first byte that does not decode).
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from .params import preset

__all__ = ["DESIGN_COLUMNS", "DesignRecord", "read_designs_table"]

DESIGN_COLUMNS = ("m", "a", "b")
"""Required columns."""


@dataclass(frozen=True)
class DesignRecord:
    """One design line of a designs file."""

    line: int
    """Line number in the file (1-based, counting blank and comment lines)."""
    m: float
    """Counterweight mass [kg]."""
    a: float
    """Position along the coupler from its centre of mass [m]."""
    b: float
    """Position across the coupler [m]."""
    name: str | None = None
    """The ``name`` column (None when absent or empty)."""
    extra: dict[str, float] = field(default_factory=dict)
    """The optional numeric columns given in the header, by name."""


def _decode(p: Path, data: bytes) -> str:
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        start = exc.start + (3 if data.startswith(b"\xef\xbb\xbf") else 0)  # utf-8-sig counts after the BOM
        line = data[:start].count(b"\n") + 1
        column = start - (data.rfind(b"\n", 0, start) + 1) + 1
        raise ValueError(
            f"designs file {p}: line {line}: not UTF-8 text (byte 0x{data[start]:02x} at column {column}); "
            "save it as UTF-8"
        ) from None


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_designs_table(
    path: str | os.PathLike[str], extra_columns: tuple[str, ...] = ()
) -> list[DesignRecord]:
    """The designs of the file at ``path`` (module docstring); ``extra_columns``: optional numeric columns.

    Raises
    ------
    ValueError
        One line naming the file and the line: a missing or unreadable file, text that is not UTF-8, a header
        without ``m, a, b`` or with an unknown or repeated column, a line with the wrong number of values, a
        value that is not a finite number, a design the counterweight refuses (e.g. a negative mass), or no
        design at all.
    """
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"designs file {p}: does not exist or is not a file")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise ValueError(f"designs file {p}: cannot be read ({exc.strerror or exc})") from None
    text = _decode(p, data)
    lines = [
        (n, line)
        for n, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    allowed = (*DESIGN_COLUMNS, "name", *extra_columns)
    if not lines:
        raise ValueError(
            f"designs file {p}: empty (a header line naming the columns m, a, b and one design per line expected)"
        )
    n_head, header_line = lines[0]
    header = [h.strip() for h in next(csv.reader([header_line]))]
    unknown = [h for h in header if h not in allowed]
    if unknown:
        hint = " (the header line is required)" if all(_is_number(h) for h in header) else ""
        raise ValueError(
            f"designs file {p}: line {n_head}: unknown column {unknown[0]!r}{hint}; allowed columns: {allowed}"
        )
    repeated = [h for h in header if header.count(h) > 1]
    if repeated:
        raise ValueError(
            f"designs file {p}: line {n_head}: column {repeated[0]!r} appears twice in the header"
        )
    missing = [c for c in DESIGN_COLUMNS if c not in header]
    if missing:
        raise ValueError(
            f"designs file {p}: line {n_head}: the header lacks the required column {missing[0]!r}"
        )
    base = preset("paper")
    out = []
    for n, line in lines[1:]:
        values = [v.strip() for v in next(csv.reader([line]))]
        if len(values) != len(header):
            raise ValueError(
                f"designs file {p}: line {n}: {len(values)} values, the header has {len(header)} columns"
            )
        rec = dict(zip(header, values, strict=True))
        nums: dict[str, float] = {}
        for c in header:
            if c == "name":
                continue
            try:
                v = float(rec[c])
            except ValueError:
                raise ValueError(
                    f"designs file {p}: line {n}: column {c!r}: {rec[c]!r} is not a number"
                ) from None
            if not math.isfinite(v):
                raise ValueError(f"designs file {p}: line {n}: column {c!r}: {rec[c]!r} is not finite")
            nums[c] = v
        try:
            base.with_design(nums["m"], nums["a"], nums["b"])
        except ValueError as exc:
            raise ValueError(f"designs file {p}: line {n}: {exc}") from None
        extra = {c: nums[c] for c in extra_columns if c in nums}
        out.append(DesignRecord(n, nums["m"], nums["a"], nums["b"], rec.get("name") or None, extra))
    if not out:
        raise ValueError(f"designs file {p}: no design rows after the header (line {n_head})")
    return out
