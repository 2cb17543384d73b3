"""Data files of the experiments a bond is fitted to: tidy CSV, one observation a row, units in the header.

Three kinds (physics.md §10):

- ``lifetimes`` — bond lifetimes at constant force (AFM / biomembrane force-probe clamps):
  ``force [pN]``, ``lifetime [s]``, optional ``censored`` (1 = still bound when the observation ended, the
  lifetime column is then the observation time).
- ``ramp`` — rupture forces under a constant loading rate (dynamic force spectroscopy, Evans & Ritchie 1997):
  ``loading_rate [pN/s]``, ``rupture_force [pN]``.
- ``detachment`` — cells in a flow chamber: ``shear_rate [1/s]``, ``attached``, ``total``, optional ``time [s]``
  (the survival at that time after the flow started; without it, the survival when the cell reaches the wall).

Any unit pint reads may stand in the brackets (``force [N]``, ``lifetime [ms]``); counts and flags take no unit
(or ``[1]``). Fields are separated by commas; a header line without a comma may separate its fields by tabs or by
semicolons instead (as spreadsheets export them), and every row must then do the same. The kind of a file can be
told from its header (:func:`infer_kind`) when its columns fit exactly one kind. Lines starting with ``#`` are
comments; a comment that contains the word ``synthetic`` marks the data as synthetic (made by a program, not
measured), and every fit to it says so. Columns may come in any order.
Every problem is a one-line :class:`~tetherflow.validation.ParameterError` naming the file, the line and the
column, raised before anything is computed or written.

This module reads and writes every kind: the lines go through the one reader of :mod:`.table`; the event kinds'
classes are in :mod:`.events`, the summary kinds' (classes, checks) in :mod:`.summary`.
"""

from __future__ import annotations

import csv
import hashlib
import io
import math
import re
from pathlib import Path

import numpy as np

from .._io import atomic_write
from ..constants import SHEAR_RATE_MAX_1_S
from ..validation import ParameterError
from . import constants as C
from .events import COLUMNS, DetachmentData, LifetimeData, RampData
from .summary import COLUMNS as SUMMARY_COLUMNS
from .summary import check_n_unknown, parse_summary, write_summary_csv
from .table import HEADER, decode_file, header_line, read_table, separator

__all__ = ["DATA_KINDS", "DetachmentData", "LifetimeData", "RampData", "infer_kind", "read_data", "row_location",
           "write_csv"]

#: Summary kinds (what papers print: means, off-rates, survival curves, ramp means): columns, readers and
#: checks in :mod:`.summary`.
SUMMARY_KINDS = ("lifetime_means", "off_rates", "survival_curve", "ramp_means")
DATA_KINDS = tuple(COLUMNS) + SUMMARY_KINDS

# ---------------------------------------------------------------------------------------------------------------
# reading
# ---------------------------------------------------------------------------------------------------------------


def read_data(path, kind: str | None = None, *, n_unknown: str | None = None):
    """Read and validate a data file of ``kind`` (one of :data:`DATA_KINDS`; None: told from the header by
    :func:`infer_kind`) -> LifetimeData, RampData or DetachmentData (SI arrays, with the file's name, sha256 and
    synthetic flag), or a summary data set (:mod:`.summary`; ``n_unknown="common"`` for mean lifetimes or
    off-rates whose n is not reported).

    Errors are one-line ParameterErrors of the form ``data.csv: line 7, column 'lifetime': ...``.
    """
    if kind is not None and kind not in DATA_KINDS:
        raise ParameterError(f"--data {kind!r} is not one of: {', '.join(DATA_KINDS)}")
    p, raw, text = decode_file(path)
    if kind is None:
        kind = infer_kind_text(text, p.name)
    return parse_data(text, kind, source=str(p), sha256=hashlib.sha256(raw).hexdigest(), name=p.name,
                      n_unknown=n_unknown)


def infer_kind(path) -> str:
    """The data kind of a file, told from its header: the one kind whose columns (required ones all present,
    no others) the header names; a one-line ParameterError when none or several fit (then give the kind)."""
    p, _, text = decode_file(path)
    return infer_kind_text(text, p.name)


def _all_columns() -> dict:
    """The columns of every data kind: the event kinds' (:data:`COLUMNS`) and the summary kinds'."""
    return {**COLUMNS, **SUMMARY_COLUMNS}


def _kind_columns(kind: str) -> str:
    spec = _all_columns()[kind]
    need = [c for c, v in spec.items() if v[1]]
    opt = [c for c, v in spec.items() if not v[1]]
    return ", ".join(need) + (f" (optional {', '.join(opt)})" if opt else "")


def infer_kind_text(text: str, name: str = "<string>") -> str:
    """:func:`infer_kind` of CSV text (``name`` for messages)."""
    head = header_line(text)
    if head is None:
        raise ParameterError(f"{name}: no header line: the first non-comment line must name the columns")
    ln, line = head
    sep = separator(line)
    try:
        fields = next(csv.reader(io.StringIO(line), delimiter=sep))
    except (csv.Error, StopIteration):
        raise ParameterError(f"{name}: line {ln} (header) is not a CSV row") from None
    names = []
    for f in fields:
        m = HEADER.match(f)
        names.append(m.group(1) if m else f.strip())
    columns = _all_columns()
    fits = [k for k, spec in columns.items()
            if set(names) <= set(spec) and all(c in names for c, v in spec.items() if v[1])]
    kinds = "; ".join(f"{k}: {_kind_columns(k)}" for k in columns)
    if not fits:
        raise ParameterError(f"{name}: line {ln} (header): the columns {', '.join(repr(n) for n in names)} are not "
                             f"those of any data kind ({kinds}): fix the header or give --data")
    if len(fits) > 1:
        raise ParameterError(f"{name}: line {ln} (header): the columns fit {' and '.join(fits)} data: give --data")
    return fits[0]


def row_location(data, i: int, column: str) -> str:
    """Where row ``i`` of a data set came from, for messages: ``"data.csv: line 9, column 'shear_rate'"`` (or
    ``"row 9, column 'shear_rate'"`` for data built from arrays)."""
    lines = getattr(data, "row_lines", ())
    src = Path(data.source).name if getattr(data, "source", "") else ""
    if lines and i < len(lines):
        return f"{src or '<data>'}: line {lines[i]}, column {column!r}"
    return f"{src + ': ' if src else ''}row {i + 1}, column {column!r}"


def parse_data(text: str, kind: str, *, source: str = "<string>", sha256: str = "", name: str | None = None,
               n_unknown: str | None = None):
    """Parse CSV text of ``kind`` (see :func:`read_data`)."""
    if kind in SUMMARY_KINDS:
        return parse_summary(text, kind, source=source, sha256=sha256, name=name, n_unknown=n_unknown)
    if n_unknown is not None:
        check_n_unknown(n_unknown, kind)
    if kind not in COLUMNS:
        raise ParameterError(f"--data {kind!r} is not one of: {', '.join(DATA_KINDS)}")
    name = name or source
    spec = COLUMNS[kind]
    first = next(iter(spec))
    table = read_table(
        text, name, kind, spec, example=f"{first} [{spec[first][2]}]",
        no_header=f"({', '.join(f'{c} [{v[2]}]' if v[2] else c for c, v in spec.items())})",
        value=lambda ln, col, v, sep, factor: _value(name, ln, col, v, spec[col][0], factor, kind, sep))
    cols, row_lines, notes, synthetic = table.values, table.row_lines, table.notes, table.synthetic
    n_rows = len(row_lines)
    meta = {"source": source, "sha256": sha256, "synthetic": synthetic, "notes": tuple(notes),
            "row_lines": tuple(row_lines)}
    where = f"{name}: "
    arr = {k: np.asarray(v, dtype=np.float64) for k, v in cols.items()}
    if kind == "lifetimes":
        cens = arr.get("censored", np.zeros(n_rows)).astype(bool)
        d = LifetimeData(force_n=arr["force"], lifetime_s=arr["lifetime"], censored=cens, **meta)
    elif kind == "ramp":
        d = RampData(loading_rate_n_s=arr["loading_rate"], rupture_force_n=arr["rupture_force"], **meta)
    else:
        t = arr.get("time", np.full(n_rows, np.nan))
        d = DetachmentData(shear_rate_1_s=arr["shear_rate"], attached=arr["attached"].astype(np.int64),
                           total=arr["total"].astype(np.int64), time_s=t, **meta)
        # attached <= total needs both columns: check per row with the line numbers
        for i in range(n_rows):
            if d.attached[i] > d.total[i]:
                raise ParameterError(f"{name}: line {row_lines[i]}, column 'attached': {d.attached[i]} is out of "
                                     f"range: must be <= total = {d.total[i]}")
    d._check_whole(where)
    return d


def _value(name, ln, col, v, si, factor, kind, sep=","):
    where = f"{name}: line {ln}, column {col!r}"
    if v == "":
        raise ParameterError(f"{where}: the value is empty: every row needs a value in every column")
    try:
        x = float(v)
    except ValueError:
        hint = ""
        if sep != "," and re.fullmatch(r"[+-]?\d*,\d+(?:[eE][+-]?\d+)?", v):
            hint = f": write numbers with a decimal point ({v.replace(',', '.')})"
        raise ParameterError(f"{where}: {v[:40]!r} is not a number{hint}") from None
    if not math.isfinite(x):
        raise ParameterError(f"{where}: {v[:40]!r} is not finite")
    if si is None:
        if not x.is_integer():
            raise ParameterError(f"{where}: {v!r} is not an integer")
        if col == "censored" and x not in (0.0, 1.0):
            raise ParameterError(f"{where}: {v!r} is out of range: must be 0 (broke) or 1 (still bound at the end)")
        if col == "total" and x < 1:
            raise ParameterError(f"{where}: {v!r} is out of range: must be >= 1")
        if col == "attached" and x < 0:
            raise ParameterError(f"{where}: {v!r} is out of range: must be >= 0")
        return x
    y = x * factor
    if col == "force":
        if not (0.0 <= y <= C.MAX_BOND_FORCE_N):
            raise ParameterError(f"{where}: {v!r} is out of range: must be >= 0 and <= {C.MAX_BOND_FORCE_N:g} N")
    elif col == "rupture_force":
        if not (0.0 < y <= C.MAX_BOND_FORCE_N):
            raise ParameterError(f"{where}: {v!r} is out of range: must be > 0 and <= {C.MAX_BOND_FORCE_N:g} N")
    elif col == "shear_rate":
        if not (0.0 < y <= SHEAR_RATE_MAX_1_S):
            raise ParameterError(f"{where}: {v!r} is out of range: must be > 0 and <= {SHEAR_RATE_MAX_1_S:g} 1/s "
                                 "(the largest shear rate a scenario takes)")
    elif not y > 0:
        raise ParameterError(f"{where}: {v!r} is out of range: must be > 0")
    return y


# ---------------------------------------------------------------------------------------------------------------
# writing (synthetic data sets for tests and examples)
# ---------------------------------------------------------------------------------------------------------------


def write_csv(data, path, comments=()) -> Path:
    """Write a data set as a tidy CSV file atomically (forces in pN; the header carries the units).

    ``comments`` become ``#`` lines at the top; a synthetic data set gets a ``# synthetic ...`` line.
    """
    if data.kind in SUMMARY_KINDS:
        return write_summary_csv(data, path, comments)
    lines = [f"# {c}" for c in comments]
    if data.synthetic and not any(re.search(r"\bsynthetic\b", c, re.IGNORECASE) for c in comments):
        lines.append("# synthetic data: made by a program to exercise the code, not measured")
    if data.kind == "lifetimes":
        lines.append("force [pN],lifetime [s],censored")
        lines += [f"{f * 1e12:.10g},{t:.10g},{int(c)}" for f, t, c in
                  zip(data.force_n, data.lifetime_s, data.censored, strict=True)]
    elif data.kind == "ramp":
        lines.append("loading_rate [pN/s],rupture_force [pN]")
        lines += [f"{r * 1e12:.10g},{f * 1e12:.10g}" for r, f in
                  zip(data.loading_rate_n_s, data.rupture_force_n, strict=True)]
    else:
        has_t = bool(np.isfinite(data.time_s).any())
        if has_t and not np.isfinite(data.time_s).all():
            raise ParameterError("time_s: either every row has a time or none (write two files otherwise)")
        lines.append("shear_rate [1/s],attached,total" + (",time [s]" if has_t else ""))
        for i in range(data.n_rows):
            row = f"{data.shear_rate_1_s[i]:.10g},{data.attached[i]},{data.total[i]}"
            if has_t:
                row += f",{data.time_s[i]:.10g}"
            lines.append(row)
    text = "\n".join(lines) + "\n"

    def writer(tmp):
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)

    return atomic_write(path, writer)
