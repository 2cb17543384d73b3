"""The one CSV reader of data files, for every data kind (the event kinds of :mod:`.events`, the summary kinds of
:mod:`.summary`): tidy CSV, one observation a row, the unit of each column in brackets in the header
(``force [pN],lifetime [s],censored``; any unit pint reads), counts without a unit; ``#`` lines are comments (one
that says ``synthetic`` marks the data set synthetic); fields separated by commas, or, in a header without a comma,
tabs or semicolons.

:func:`read_table` reads the lines, the header (names, units to SI factors, the required columns) and the rows;
what a value may be is the kind's (its ``value`` callable). Every problem is a one-line
:class:`~tetherflow.validation.ParameterError` naming the file, the line and the column, before anything is computed.
Also here: :class:`DataSet`, the fields every data set has (its file, sha256, synthetic flag, notes, row lines).
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass
from pathlib import Path

from .._io import read_input
from ..units import registry, screen_quantity
from ..validation import ParameterError

__all__ = ["HEADER", "MAX_ROWS", "SEPARATORS", "DataSet", "Table", "check_required", "decode_file", "header_line",
           "read_table", "separator", "unit_factor"]

#: Most rows accepted in a data file (a guard against reading something that is not a data table).
MAX_ROWS = 10_000_000

#: A header field: ``name`` or ``name [unit]``.
HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[([^\]]*)\])?\s*$")

#: Field separators of data files, by name: a comma, or, in a header line without a comma, a tab or a semicolon.
SEPARATORS = {",": "comma", "\t": "tab", ";": "semicolon"}


@dataclass(frozen=True)
class DataSet:
    """What every data set carries besides its arrays: the file it came from, its sha256, whether it is
    synthetic, its ``#`` notes, and the line of the file each row came from (empty for data built from arrays)."""

    source: str = ""
    sha256: str = ""
    synthetic: bool = False
    notes: tuple = ()
    #: Line of the file each data row came from (empty for data built from arrays): for messages about a row.
    row_lines: tuple = ()

    def describe(self) -> str:
        tag = " [synthetic]" if self.synthetic else ""
        src = f" from {self.source}" if self.source else ""
        return f"{self.kind} data, {self.n_rows} row{'s' if self.n_rows != 1 else ''}{src}{tag}"


def unit_factor(unit: str, si: str, where: str, col: str, example: str) -> float:
    """SI factor of a header unit (``pN`` -> 1e-12 for N), via pint; errors name the file, line and column."""
    if not unit.strip():
        raise ParameterError(f"{where}, column {col!r} has no unit: write it as '{col} [{example}]'")
    try:
        screen_quantity(f"{where}, column {col!r}", f"1 {unit}", "dimensionless")
        q = registry().Quantity(1.0, unit.strip())
    except ParameterError:
        raise
    except Exception:
        raise ParameterError(f"{where}, column {col!r}: unit [{unit}] does not parse (e.g. [{example}])") from None
    try:
        v = float(q.to(si).magnitude)
    except Exception:
        raise ParameterError(f"{where}, column {col!r}: unit [{unit}] has the wrong dimension: expected a unit of "
                             f"{si} (e.g. [{example}])") from None
    if not (math.isfinite(v) and v > 0):
        raise ParameterError(f"{where}, column {col!r}: unit [{unit}] is not a usable unit")
    return v


def decode_file(path) -> tuple[Path, bytes, str]:
    """(path, its bytes, its text) of a data file: read (one-line errors naming ``data = '...'``) and decoded as
    UTF-8 (a byte-order mark is dropped)."""
    p = Path(path)
    raw = read_input(p, f"data = {str(p)!r}", "a data file")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ParameterError(f"{p.name}: not UTF-8 text (byte {e.start}): data files are UTF-8 CSV") from None
    return p, raw, text


def separator(line: str) -> str:
    """The field separator of a header line: a comma when it has one (outside brackets), else a tab, else a
    semicolon, else (a single column) a comma."""
    bare = re.sub(r"\[[^\]]*\]", "", line)
    for sep in SEPARATORS:
        if sep in bare:
            return sep
    return ","


def header_line(text: str):
    """(line number, line) of the header: the first line that is neither blank nor a comment; None if none."""
    for ln, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if s and not s.startswith("#"):
            return ln, line
    return None


@dataclass
class Table:
    """What :func:`read_table` read: the columns in the header's order, each column's values (as the kind's
    ``value`` returned them), the line of each row, the ``#`` notes, whether one said ``synthetic``, and the
    separator."""

    order: list
    values: dict
    row_lines: list
    notes: list
    synthetic: bool
    sep: str


def check_required(where: str, kind: str, spec: dict, order) -> None:
    """Every required column of ``spec`` is among the header's columns ``order`` (``where``: the header line, for
    the message), else a one-line error naming the first missing one, how to write it and all the required ones."""
    for col, (_, required, example) in spec.items():
        if required and col not in order:
            ex = f"{col} [{example}]" if example else col
            need = ", ".join(c for c, v in spec.items() if v[1])
            raise ParameterError(f"{where}: the required column {col!r} is missing (write it as '{ex}'; {kind} data "
                                 f"need {need})")


def read_table(text: str, name: str, kind: str, spec: dict, *, value, example: str, no_header: str,
               unit=None, check_header=None, separator_hints: bool = True) -> Table:
    """Read CSV ``text`` of data ``kind`` (``name``: the file's, for messages) whose columns are ``spec`` (name ->
    (SI unit or None for a count, required, example unit)).

    ``value(ln, col, text, sep, factor)`` turns one field into the value kept (or raises the one-line error);
    ``unit(col, unit, where)`` may give a column's factor itself (else None: a count takes no unit, the rest go
    through :func:`unit_factor`); ``check_header(order, where)`` checks the header's columns (by default
    :func:`check_required`); ``example`` is the header shown when a field is not ``name [unit]``,
    ``no_header`` what the message of a file without a header adds; ``separator_hints``: say when a line mixes
    separators.
    """
    notes, synthetic = [], False
    header = None
    order: list[str] = []
    factors: dict[str, float] = {}
    values: dict[str, list] = {}
    row_lines: list[int] = []
    sep = ","
    for ln, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            note = s.lstrip("#").strip()
            notes.append(note)
            if re.search(r"\bsynthetic\b", note, re.IGNORECASE):
                synthetic = True
            continue
        if header is None:
            sep = separator(line)  # (comma, tab or semicolon: the header decides)
        try:
            fields = next(csv.reader(io.StringIO(line), delimiter=sep))
        except (csv.Error, StopIteration):
            raise ParameterError(f"{name}: line {ln} is not a CSV row") from None
        if header is None:
            header = ln
            where = f"{name}: line {ln} (header)"
            for f in fields:
                m = HEADER.match(f)
                if not m:
                    mixed = [SEPARATORS[c] for c in SEPARATORS if c != sep and c in f] if separator_hints else []
                    hint = (f" (it contains a {' and a '.join(mixed)}: the header line's fields are separated by "
                            f"{SEPARATORS[sep]}s; use one separator throughout)") if mixed else ""
                    raise ParameterError(f"{where}: column {f.strip()!r} is not of the form 'name [unit]' (e.g. "
                                         f"'{example}')" + hint)
                col, u = m.group(1), m.group(2)
                if col not in spec:
                    raise ParameterError(f"{where}: column {col!r} is not a column of {kind} data: allowed are "
                                         f"{', '.join(spec)}")
                if col in order:
                    raise ParameterError(f"{where}: column {col!r} appears twice")
                si, _, ex = spec[col]
                factor = unit(col, u, where) if unit is not None else None
                if factor is None:
                    if si is None:
                        if (u or "").strip() not in ("", "1"):
                            raise ParameterError(f"{where}, column {col!r} is a count and takes no unit: write "
                                                 f"'{col}' (got [{u}])")
                        factor = 1.0
                    else:
                        factor = unit_factor(u or "", si, where, col, ex)
                factors[col] = factor
                order.append(col)
                values[col] = []
            if check_header is not None:
                check_header(order, where)
            else:
                check_required(where, kind, spec, order)
            continue
        if len(fields) != len(order):
            hint, plural = "", "s"
            if separator_hints:
                other = [SEPARATORS[c] for c in SEPARATORS if c != sep and c in line]
                hint = (f" (the header's fields are separated by {SEPARATORS[sep]}s, this line has a "
                        f"{' and a '.join(other)}: use one separator throughout)") if other else ""
                plural = "s" if len(fields) != 1 else ""
            raise ParameterError(f"{name}: line {ln} has {len(fields)} field{plural}: the header has {len(order)}"
                                 + hint)
        if len(row_lines) >= MAX_ROWS:
            raise ParameterError(f"{name}: more than {MAX_ROWS} rows")
        row_lines.append(ln)
        for col, v in zip(order, fields, strict=True):
            values[col].append(value(ln, col, v.strip(), sep, factors[col]))
    if header is None:
        raise ParameterError(f"{name}: no header line: the first non-comment line must name the columns "
                             f"{no_header}")
    return Table(order=order, values=values, row_lines=row_lines, notes=notes, synthetic=synthetic, sep=sep)
