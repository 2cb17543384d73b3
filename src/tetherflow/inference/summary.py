"""Summary data: what papers print instead of one row per event (physics.md §10, "Summary data").

Four kinds, tidy CSV with the unit of each column in brackets (any unit pint reads), counts without a unit:

- ``lifetime_means`` — mean bond lifetime at constant force: ``force [pN]``, ``mean_lifetime [s]``, and ``n`` (the
  number of lifetimes behind the mean) or ``sem [s]`` (its standard error), or both; optional ``sd [s]`` (the
  standard deviation of the lifetimes, with ``n``: sem = sd/√n). A row without n or sem is refused, unless the
  set is read with ``n_unknown="common"`` (``--n-unknown common``): then no row gives n or sem, and one n common
  to all rows is fitted with the model (:mod:`.summary_likelihood`).
- ``off_rates`` — off-rates against force: ``force [pN]``, ``off_rate [1/s]``, ``sem [1/s]`` or ``n`` (or both;
  or neither on any row, with ``n_unknown="common"``).
- ``survival_curve`` — fraction of bonds remaining against time (a Kaplan-Meier-style table) at one or more
  forces: ``force [pN]``, ``time [s]``, and ``remaining`` (a count; with ``n0`` or a row at time 0 giving the
  number at the start) or ``fraction`` (``[1]`` or ``[%]``) with ``n0``. All rows of one force are one curve. A
  curve of counts with neither ``n0`` nor a row at time 0 is *left-truncated* at its first time t₁: it is fitted
  conditionally on the bonds still bound at t₁ (:attr:`SurvivalCurveData.curve_starts`).
- ``ramp_means`` — mean rupture force against loading rate: ``loading_rate [pN/s]``, ``mean_rupture_force [pN]``,
  ``sd [pN]`` or ``sem [pN]`` (the sd of the rupture forces, or the standard error of their mean), ``n``.

Comments (``#``) and the ``synthetic`` label work as in :mod:`.data`. Every problem is a one-line
:class:`~tetherflow.validation.ParameterError` naming the file, the line and the column, raised before anything is
computed; arrays given to ``from_arrays`` (SI) go through the same checks, named by array and index.

The lines are read by the one reader of :mod:`.table` (as the event kinds'). Also here: the event data with the
same statistics that the data-driven start values of :mod:`.estimate` read. Synthetic summary data and the
parametric-bootstrap replicate of a summary data set are in :mod:`.synthetic`.
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._io import atomic_write
from ..validation import ParameterError
from . import constants as C
from . import summary_constants as SC
from .events import LifetimeData, RampData
from .table import DataSet, check_required, decode_file, read_table

__all__ = ["COLUMNS", "SUMMARY_KINDS", "LifetimeMeansData", "OffRateData", "RampMeansData", "SurvivalCurveData",
           "parse_summary", "read_summary", "write_summary_csv"]

SUMMARY_KINDS = SC.SUMMARY_KINDS

#: Columns of each summary kind: name -> (SI unit, or None for a count or fraction; required; example unit).
COLUMNS = {
    "lifetime_means": {"force": ("N", True, "pN"), "mean_lifetime": ("s", True, "s"), "n": (None, False, ""),
                       "sem": ("s", False, "s"), "sd": ("s", False, "s")},
    "off_rates": {"force": ("N", True, "pN"), "off_rate": ("1/s", True, "1/s"), "n": (None, False, ""),
                  "sem": ("1/s", False, "1/s")},
    "survival_curve": {"force": ("N", True, "pN"), "time": ("s", True, "s"), "remaining": (None, False, ""),
                       "fraction": (None, False, ""), "n0": (None, False, "")},
    "ramp_means": {"loading_rate": ("N/s", True, "pN/s"), "mean_rupture_force": ("N", True, "pN"),
                   "sd": ("N", False, "pN"), "sem": ("N", False, "pN"), "n": (None, True, "")},
}

#: Array names of the columns in ``from_arrays`` (SI), per kind.
_ARRAY_NAMES = {
    "lifetime_means": {"force": "force_n", "mean_lifetime": "mean_lifetime_s", "n": "n", "sem": "sem_s",
                       "sd": "sd_s"},
    "off_rates": {"force": "force_n", "off_rate": "off_rate_1_s", "n": "n", "sem": "sem_1_s"},
    "survival_curve": {"force": "force_n", "time": "time_s", "remaining": "remaining", "fraction": "fraction",
                       "n0": "n0"},
    "ramp_means": {"loading_rate": "loading_rate_n_s", "mean_rupture_force": "mean_rupture_force_n", "sd": "sd_n",
                   "sem": "sem_n", "n": "n"},
}

#: Counts (integers): column -> smallest value.
_COUNTS = {"n": 1, "n0": 1, "remaining": 0}


def _nan(size=0):
    return np.full(size, np.nan)


def _pn(f):
    return f"{f * 1e12:.6g} pN"


# ---------------------------------------------------------------------------------------------------------------
# the data classes
# ---------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LifetimeMeansData(DataSet):
    """Mean lifetimes at constant forces (physics.md §10): force (N), mean lifetime (s), and per row the number of
    lifetimes n and/or the standard error of the mean (s) and/or the sd of the lifetimes (s); NaN = not given."""

    force_n: np.ndarray = field(default_factory=_nan)
    mean_lifetime_s: np.ndarray = field(default_factory=_nan)
    n_events: np.ndarray = field(default_factory=_nan)
    sem_s: np.ndarray = field(default_factory=_nan)
    sd_s: np.ndarray = field(default_factory=_nan)
    #: None (every row gives n or sem), or "common": no row gives them, one common n is fitted with the model.
    n_unknown: str | None = None

    kind = "lifetime_means"

    @classmethod
    def from_arrays(cls, force_n, mean_lifetime_s, n=None, sem_s=None, sd_s=None, *, n_unknown=None,
                    **kw) -> LifetimeMeansData:
        """Validated data from arrays in SI; ``n``, ``sem_s``, ``sd_s`` may hold NaN where a row does not give it.
        ``n_unknown="common"``: n is reported by no row (leave ``n`` and ``sem_s`` out) and is fitted as one n
        common to all rows."""
        cols = _arrays("lifetime_means", force=force_n, mean_lifetime=mean_lifetime_s, n=n, sem=sem_s, sd=sd_s)
        _validate("lifetime_means", cols, _array_locator("lifetime_means", cols), n_unknown=n_unknown)
        return _build("lifetime_means", cols, {**kw, "n_unknown": n_unknown})

    @property
    def n_rows(self) -> int:
        return int(self.force_n.size)

    @property
    def n_from_sem(self) -> np.ndarray:
        """True where n is not given and is taken as (mean/sem)² (exact for exponential lifetimes); False
        everywhere when n is unknown (``n_unknown``)."""
        if self.n_unknown:
            return np.zeros(self.n_rows, dtype=bool)
        return ~np.isfinite(self.n_events)

    @property
    def n_eff(self) -> np.ndarray:
        """n per row: as given, else (mean/sem)² (the number of exponential lifetimes with that standard error);
        NaN when n is unknown (``n_unknown``: the fit estimates it)."""
        if self.n_unknown:
            return _nan(self.n_rows)
        return np.where(self.n_from_sem, (self.mean_lifetime_s / self.sem_s) ** 2, self.n_events)

    @property
    def sem_eff(self) -> np.ndarray:
        """Standard error of each mean: as given, else sd/√n (NaN where neither is given)."""
        return np.where(np.isfinite(self.sem_s), self.sem_s, self.sd_s / np.sqrt(self.n_events))

    @property
    def n(self) -> int:
        """Number of observations (for BIC): the lifetimes behind the means, Σ n (n ≈ (mean/sem)² where not given);
        the number of means when n is unknown."""
        if self.n_unknown:
            return self.n_rows
        return max(1, int(round(float(np.sum(self.n_eff)))))

    def describe(self) -> str:
        if self.n_unknown:
            return _describe(self, f"{self.n_rows} means, n not reported: {_N_UNKNOWN_TEXT}")
        k = int(self.n_from_sem.sum())
        how = f"; n ≈ (mean/sem)² at {k} of {self.n_rows} rows" if k else ""
        return _describe(self, f"{self.n_rows} means of {self.n} lifetimes{how}")

    def force_range(self):
        return float(self.force_n.min()), float(self.force_n.max())

    def means_view(self):
        """(force, mean lifetime, n (NaN where not given), n_eff, sem of the mean (NaN where not given))."""
        return self.force_n, self.mean_lifetime_s, self.n_events, self.n_eff, self.sem_eff

    def proxy_for_starts(self) -> LifetimeData:
        """Event data with the same per-force rates and weights (round(n) lifetimes equal to the mean per row):
        what the data-driven start values of :mod:`.estimate` read."""
        return _means_proxy(self.force_n, self.mean_lifetime_s, _proxy_n(self))


@dataclass(frozen=True)
class OffRateData(DataSet):
    """Off-rates at constant forces (physics.md §10): force (N), off-rate (1/s), n and/or sem (1/s); NaN = not
    given. Each off-rate enters the likelihood as the mean lifetime 1/k̂ of n lifetimes (n ≈ (k̂/sem)²)."""

    force_n: np.ndarray = field(default_factory=_nan)
    off_rate_1_s: np.ndarray = field(default_factory=_nan)
    n_events: np.ndarray = field(default_factory=_nan)
    sem_1_s: np.ndarray = field(default_factory=_nan)
    #: None (every row gives n or sem), or "common": no row gives them, one common n is fitted with the model.
    n_unknown: str | None = None

    kind = "off_rates"

    @classmethod
    def from_arrays(cls, force_n, off_rate_1_s, n=None, sem_1_s=None, *, n_unknown=None, **kw) -> OffRateData:
        """Validated data from arrays in SI; ``n`` and ``sem_1_s`` may hold NaN where a row does not give it.
        ``n_unknown="common"``: as for :meth:`LifetimeMeansData.from_arrays`."""
        cols = _arrays("off_rates", force=force_n, off_rate=off_rate_1_s, n=n, sem=sem_1_s)
        _validate("off_rates", cols, _array_locator("off_rates", cols), n_unknown=n_unknown)
        return _build("off_rates", cols, {**kw, "n_unknown": n_unknown})

    @property
    def n_rows(self) -> int:
        return int(self.force_n.size)

    @property
    def n_from_sem(self) -> np.ndarray:
        if self.n_unknown:
            return np.zeros(self.n_rows, dtype=bool)
        return ~np.isfinite(self.n_events)

    @property
    def n_eff(self) -> np.ndarray:
        """n per row: as given, else (k̂/sem)² (the standard error k/√n of the rate from n exponential lifetimes);
        NaN when n is unknown."""
        if self.n_unknown:
            return _nan(self.n_rows)
        return np.where(self.n_from_sem, (self.off_rate_1_s / self.sem_1_s) ** 2, self.n_events)

    @property
    def sem_eff(self) -> np.ndarray:
        """Standard error of each off-rate: as given, else k̂/√n (exponential lifetimes)."""
        return np.where(np.isfinite(self.sem_1_s), self.sem_1_s, self.off_rate_1_s / np.sqrt(self.n_events))

    @property
    def n(self) -> int:
        if self.n_unknown:
            return self.n_rows
        return max(1, int(round(float(np.sum(self.n_eff)))))

    def describe(self) -> str:
        if self.n_unknown:
            return _describe(self, f"{self.n_rows} off-rates (as mean lifetimes 1/k), n not reported: "
                                   f"{_N_UNKNOWN_TEXT}")
        k = int(self.n_from_sem.sum())
        how = f"; n ≈ (k/sem)² at {k} of {self.n_rows} rows" if k else ""
        return _describe(self, f"{self.n_rows} off-rates (as mean lifetimes 1/k) of {self.n} lifetimes{how}")

    def force_range(self):
        return float(self.force_n.min()), float(self.force_n.max())

    def means_view(self):
        """The off-rates as mean lifetimes m = 1/k̂: (force, m, n (NaN where not given), n_eff, sem of m by the
        delta method, sem_k/k̂² (NaN where not given))."""
        m = 1.0 / self.off_rate_1_s
        return self.force_n, m, self.n_events, self.n_eff, self.sem_1_s * m * m

    def proxy_for_starts(self) -> LifetimeData:
        return _means_proxy(self.force_n, 1.0 / self.off_rate_1_s, _proxy_n(self))


@dataclass(frozen=True)
class SurvivalCurveData(DataSet):
    """Survival curves at constant forces (physics.md §10): per row a force (N), a time (s), the number of bonds
    still bound (``remaining``; fraction x n0 when read from fractions, not rounded) and the number at t = 0 (n0,
    NaN when the curve has a row at time 0 instead). ``curves`` holds, per force, (force, times after the
    curve's start, counts at those times, N0 = the number bound at the start); ``curve_starts`` the start of each
    curve: 0, or, for a curve of counts with neither n0 nor a row at time 0, its first time t₁ (left truncation:
    the curve is fitted conditionally on the N0 bonds still bound at t₁, and t₁ is not among its times)."""

    force_n: np.ndarray = field(default_factory=_nan)
    time_s: np.ndarray = field(default_factory=_nan)
    remaining: np.ndarray = field(default_factory=_nan)
    n0: np.ndarray = field(default_factory=_nan)
    from_fraction: bool = False
    curves: tuple = ()
    curve_starts: tuple = ()

    kind = "survival_curve"

    @classmethod
    def from_arrays(cls, force_n, time_s, remaining=None, fraction=None, n0=None, **kw) -> SurvivalCurveData:
        """Validated data from arrays in SI: ``remaining`` (counts) or ``fraction`` (0..1, with ``n0``)."""
        cols = _arrays("survival_curve", force=force_n, time=time_s, remaining=remaining, fraction=fraction, n0=n0)
        _validate("survival_curve", cols, _array_locator("survival_curve", cols))
        return _build("survival_curve", cols, kw)

    @property
    def n_rows(self) -> int:
        return int(self.force_n.size)

    @property
    def n(self) -> int:
        """Number of observations (for BIC): the bonds, Σ N0 over the curves (bound at each curve's start)."""
        return max(1, int(round(sum(c[3] for c in self.curves))))

    @property
    def truncated(self) -> list:
        """Indices of the left-truncated curves (no n0 and no row at time 0: they start at their first time)."""
        return [i for i, t0 in enumerate(self.starts) if t0 > 0.0]

    @property
    def starts(self) -> tuple:
        """The start time of each curve (s): :attr:`curve_starts`, or 0 for every curve when it is empty."""
        return self.curve_starts if self.curve_starts else tuple(0.0 for _ in self.curves)

    def describe(self) -> str:
        how = "; counts = fraction x n0" if self.from_fraction else ""
        tr = self.truncated
        if tr:
            how += (f"; {len(tr)} of {len(self.curves)} curves left-truncated (no n0 and no row at time 0: fitted "
                    "conditionally on the bonds still bound at their first time, " + ", ".join(
                        f"{self.starts[i]:.4g} s at {_pn(self.curves[i][0])}" for i in tr[:3])
                    + (", ..." if len(tr) > 3 else "") + ")")
        return _describe(self, f"{len(self.curves)} curves of {self.n} bonds{how}")

    def force_range(self):
        f = [c[0] for c in self.curves]
        return float(min(f)), float(max(f))

    def proxy_for_starts(self) -> LifetimeData:
        """Event data with the same counts: the events of each interval at its middle, the survivors censored at
        the last time (counts rounded, at most PROXY_MAX_EVENTS_PER_ROW per interval)."""
        fs, ts, cs = [], [], []
        cap = SC.PROXY_MAX_EVENTS_PER_ROW
        for (f, t, cnt, n0), t_start in zip(self.curves, self.starts, strict=True):
            prev_t, prev_n = 0.0, n0
            for tj, nj in zip(t - t_start, cnt, strict=True):  # a truncated curve: times since its start
                d = min(int(round(prev_n - nj)), cap)
                fs += [f] * d
                ts += [0.5 * (prev_t + tj)] * d
                cs += [False] * d
                prev_t, prev_n = tj, nj
            last = min(int(round(cnt[-1])), cap)
            fs += [f] * last
            ts += [float(t[-1] - t_start)] * last
            cs += [True] * last
        if not fs or all(cs):
            f, t, _, _ = self.curves[0]
            fs.append(f)
            ts.append(0.5 * float(t[0] - self.starts[0]))
            cs.append(False)
        return LifetimeData.from_arrays(fs, ts, cs)


@dataclass(frozen=True)
class RampMeansData(DataSet):
    """Mean rupture forces under constant loading rates (physics.md §10): loading rate (N/s), mean rupture force
    (N), n, and the sd of the rupture forces (N) and/or the standard error of the mean (N); NaN = not given."""

    loading_rate_n_s: np.ndarray = field(default_factory=_nan)
    mean_rupture_force_n: np.ndarray = field(default_factory=_nan)
    n_events: np.ndarray = field(default_factory=_nan)
    sd_n: np.ndarray = field(default_factory=_nan)
    sem_n: np.ndarray = field(default_factory=_nan)

    kind = "ramp_means"

    @classmethod
    def from_arrays(cls, loading_rate_n_s, mean_rupture_force_n, n, sd_n=None, sem_n=None, **kw) -> RampMeansData:
        """Validated data from arrays in SI; ``sd_n`` and ``sem_n`` may hold NaN where a row does not give it."""
        cols = _arrays("ramp_means", loading_rate=loading_rate_n_s, mean_rupture_force=mean_rupture_force_n, n=n,
                       sd=sd_n, sem=sem_n)
        _validate("ramp_means", cols, _array_locator("ramp_means", cols))
        return _build("ramp_means", cols, kw)

    @property
    def n_rows(self) -> int:
        return int(self.loading_rate_n_s.size)

    @property
    def sd_eff(self) -> np.ndarray:
        """sd of the rupture forces per row: as given, else sem·√n."""
        return np.where(np.isfinite(self.sd_n), self.sd_n, self.sem_n * np.sqrt(self.n_events))

    @property
    def sem_eff(self) -> np.ndarray:
        """Standard error of each mean: as given, else sd/√n."""
        return np.where(np.isfinite(self.sem_n), self.sem_n, self.sd_n / np.sqrt(self.n_events))

    @property
    def n(self) -> int:
        """Number of observations (for BIC): the ruptures behind the means, Σ n."""
        return max(1, int(round(float(np.sum(self.n_events)))))

    def describe(self) -> str:
        return _describe(self, f"{self.n_rows} means of {self.n} rupture forces")

    def force_range(self):
        return float(self.mean_rupture_force_n.min()), float(self.mean_rupture_force_n.max())

    def proxy_for_starts(self) -> RampData:
        """Rupture forces with the same mean and sd per loading rate (two forces, mean ± sd)."""
        m, s = self.mean_rupture_force_n, self.sd_eff
        lo = np.maximum(m - s, 0.1 * m)
        hi = 2.0 * m - lo
        return RampData.from_arrays(np.repeat(self.loading_rate_n_s, 2), np.column_stack((lo, hi)).ravel())


_CLASSES = {"lifetime_means": LifetimeMeansData, "off_rates": OffRateData, "survival_curve": SurvivalCurveData,
            "ramp_means": RampMeansData}


def _describe(d, what):
    tag = " [synthetic]" if d.synthetic else ""
    src = f" from {d.source}" if d.source else ""
    return f"{d.kind} data, {what}{src}{tag}"


def _means_proxy(force, mean, n_eff):
    reps = np.clip(np.round(n_eff), 1, SC.PROXY_MAX_EVENTS_PER_ROW).astype(np.int64)
    return LifetimeData.from_arrays(np.repeat(force, reps), np.repeat(mean, reps))


#: How a set without n is fitted (the describe line and the refusals name it).
_N_UNKNOWN_TEXT = ("one n common to all rows, estimated from the scatter of the means about the model "
                   "(--n-unknown common)")


def _proxy_n(d):
    """Pseudo-events per row for the start values: n_eff, or a common number when n is unknown."""
    return np.full(d.n_rows, float(SC.PROXY_EVENTS_N_UNKNOWN)) if d.n_unknown else d.n_eff


def check_n_unknown(n_unknown, kind=None):
    """None, or the name of a way to fit data without n (:data:`~.summary_constants.N_UNKNOWN_CHOICES`), for a
    kind that has n (``lifetime_means``, ``off_rates``); else a one-line ParameterError naming --n-unknown."""
    if n_unknown is None:
        return None
    if n_unknown not in SC.N_UNKNOWN_CHOICES:
        raise ParameterError(f"--n-unknown {n_unknown!r} is not one of: {', '.join(SC.N_UNKNOWN_CHOICES)}")
    if kind is not None and kind not in ("lifetime_means", "off_rates"):
        raise ParameterError(f"--n-unknown {n_unknown} is for lifetime_means and off_rates data (means whose n is "
                             f"not reported): {kind} data need no n")
    return n_unknown


# ---------------------------------------------------------------------------------------------------------------
# validation (one code path for files and arrays)
# ---------------------------------------------------------------------------------------------------------------


def _arrays(kind, **given):
    """Float arrays of the given columns (None = column absent); all must have the length of the first."""
    cols = {}
    size = None
    for col, v in given.items():
        if v is None:
            continue
        a = np.atleast_1d(np.asarray(v, dtype=np.float64)).ravel()
        if size is None:
            size = a.size
        elif a.size != size:
            first = _ARRAY_NAMES[kind][next(iter(cols))]
            raise ParameterError(f"{_ARRAY_NAMES[kind][col]} has {a.size} entries and {first} {size}: must be equal")
        cols[col] = a
    return cols


class _Locator:
    """How validation messages name a value: ``data.csv: line 7, column 'n'`` and the text of the file, or
    ``n[3]`` and the number given."""

    def __init__(self, where, shown, ref):
        self.where, self.shown, self.ref = where, shown, ref


def _array_locator(kind, cols):
    names = _ARRAY_NAMES[kind]
    return _Locator(lambda col, i: f"{names[col]}[{i}]", lambda col, i: f"{float(cols[col][i])!r}",
                    lambda i: f"index {i}")


def _range_text(col, si):
    if col == "force":
        return f"must be >= 0 and <= {C.MAX_BOND_FORCE_N:g} N"
    if col == "mean_rupture_force":
        return f"must be > 0 and <= {C.MAX_BOND_FORCE_N:g} N"
    if col == "time":
        return "must be >= 0"
    if col == "fraction":
        return "must be >= 0 and <= 1 (a fraction of the bonds at t = 0)"
    if col in _COUNTS:
        return f"must be an integer >= {_COUNTS[col]}"
    if col == "sem" or col == "sd":
        return f"must be > 0 (a {'standard error' if col == 'sem' else 'standard deviation'} of 0 would make the " \
               "value exact)"
    return "must be > 0"


def _value_ok(col, v):
    if col == "force":
        return 0.0 <= v <= C.MAX_BOND_FORCE_N
    if col == "mean_rupture_force":
        return 0.0 < v <= C.MAX_BOND_FORCE_N
    if col == "time":
        return v >= 0.0
    if col == "fraction":
        return 0.0 <= v <= 1.0
    if col in _COUNTS:
        return float(v).is_integer() and v >= _COUNTS[col]
    return v > 0.0


_N_UNKNOWN_HINT = ("(when the source reports neither, --n-unknown common fits one n common to all rows from the "
                   "scatter of the means about the model)")


def _validate(kind, cols, loc, n_unknown=None):
    """Every check of a summary data set; the first failure is a one-line ParameterError (``loc`` names it).

    ``cols``: column -> float array in SI, NaN where an optional value is not given (absent columns missing);
    ``n_unknown``: None or "common" (mean kinds only: then no row may give n or sem)."""
    check_n_unknown(n_unknown, kind)
    spec = COLUMNS[kind]
    for col, (_si, required, _ex) in spec.items():
        if required and col not in cols:
            raise ParameterError(f"{kind} data need {_ARRAY_NAMES[kind][col]} (column {col!r})")
    nrow = next(iter(cols.values())).size
    if nrow < 1:
        raise ParameterError(f"{kind} data: no observations (the arrays are empty)")
    # one value at a time
    for col, a in cols.items():
        required = spec[col][1]
        for i in range(nrow):
            v = a[i]
            if math.isnan(v):
                if required:
                    raise ParameterError(f"{loc.where(col, i)}: the value is missing: every row needs {col}")
                continue
            if not math.isfinite(v):
                raise ParameterError(f"{loc.where(col, i)}: {loc.shown(col, i)} is not finite")
            if not _value_ok(col, v):
                raise ParameterError(f"{loc.where(col, i)}: {loc.shown(col, i)} is out of range: "
                                     f"{_range_text(col, spec[col][0])}")
    has = {c: (cols[c] if c in cols else _nan(nrow)) for c in spec}
    fin = {c: np.isfinite(v) for c, v in has.items()}
    if kind in ("lifetime_means", "off_rates") and n_unknown:
        for i in range(nrow):
            for col in ("n", "sem", "sd"):
                if col in fin and fin[col][i]:
                    raise ParameterError(f"{loc.where(col, i)}: {loc.shown(col, i)} is given, but with --n-unknown "
                                         f"{n_unknown} no row may give n, sem or sd (one n common to all rows is "
                                         "fitted): leave the option out to use the reported values, or leave the "
                                         "column empty")
    elif kind in ("lifetime_means", "off_rates"):
        if "n" not in cols and "sem" not in cols:
            raise ParameterError(f"{kind} data need n (the number of lifetimes behind each value) or sem (its "
                                 f"standard error), or both {_N_UNKNOWN_HINT}")
        for i in range(nrow):
            if not (fin["n"][i] or fin["sem"][i]):
                col = "n" if "n" in cols else "sem"
                raise ParameterError(f"{loc.where(col, i)}: the row has neither n nor sem: each value needs the "
                                     f"number of lifetimes n or its standard error sem {_N_UNKNOWN_HINT}")
            if kind == "lifetime_means" and fin["sd"][i] and not fin["n"][i]:
                raise ParameterError(f"{loc.where('sd', i)}: sd needs n in the same row (sem = sd/√n)")
    if kind == "ramp_means":
        if "sd" not in cols and "sem" not in cols:
            raise ParameterError("ramp_means data need sd (the sd of the rupture forces) or sem (the standard error of "
                                 "their mean)")
        for i in range(nrow):
            if not (fin["sd"][i] or fin["sem"][i]):
                col = "sd" if "sd" in cols else "sem"
                raise ParameterError(f"{loc.where(col, i)}: the row has neither sd nor sem: each mean rupture force "
                                     "needs the sd of the forces or the standard error of the mean")
    if kind == "survival_curve":
        _validate_curves(cols, loc, fin, has, nrow)


def _validate_curves(cols, loc, fin, has, nrow):
    if ("remaining" in cols) == ("fraction" in cols):
        raise ParameterError("survival_curve data need either remaining (the number of bonds still bound, a count) "
                             "or fraction (with n0), not " + ("both" if "remaining" in cols else "neither"))
    frac = "fraction" in cols
    if frac and "n0" not in cols:
        raise ParameterError("survival_curve data: fraction needs n0 (the number of bonds at t = 0)")
    y = has["fraction"] if frac else has["remaining"]
    ycol = "fraction" if frac else "remaining"
    n0 = has["n0"]
    force, time = has["force"], has["time"]
    for i in range(nrow):
        if frac and not fin["n0"][i]:
            raise ParameterError(f"{loc.where('n0', i)}: the value is missing: a fraction needs n0 (the number of "
                                 "bonds at t = 0) in its row")
    for f in dict.fromkeys(force.tolist()):
        idx = [i for i in range(nrow) if force[i] == f]
        order = sorted(idx, key=lambda i: time[i])
        given = [i for i in idx if fin["n0"][i]]
        if given:
            ref = given[0]
            for i in given[1:]:
                if n0[i] != n0[ref]:
                    raise ParameterError(f"{loc.where('n0', i)}: {loc.shown('n0', i)} differs from n0 = {n0[ref]:g} "
                                         f"({loc.ref(ref)}) of the same curve (force {_pn(f)}): a curve has one n0")
            if not frac:
                for i in idx:
                    if y[i] > n0[ref]:
                        raise ParameterError(f"{loc.where('remaining', i)}: {loc.shown('remaining', i)} is out of "
                                             f"range: must be <= n0 = {n0[ref]:g} of its curve (force {_pn(f)})")
        for a, b in zip(order, order[1:], strict=False):
            if time[b] == time[a]:
                raise ParameterError(f"{loc.where('time', b)}: {loc.shown('time', b)} appears twice in the curve at "
                                     f"force {_pn(f)} (also {loc.ref(a)}): one row per time")
            if y[b] > y[a]:
                raise ParameterError(f"{loc.where(ycol, b)}: {loc.shown(ycol, b)} is more than {y[a]:g} at the earlier "
                                     f"time {time[a]:g} s ({loc.ref(a)}) in the curve at force {_pn(f)}: the bonds "
                                     "remaining cannot increase in time")
        first = order[0]
        if time[first] == 0.0:
            full = 1.0 if frac else (n0[first] if fin["n0"][first] else y[first])
            if y[first] != full:
                raise ParameterError(f"{loc.where(ycol, first)}: {loc.shown(ycol, first)} at time 0 must be "
                                     f"{full:g} (every bond is bound at t = 0)")
        elif not given and len(order) < 2:
            # (frac without n0 was refused above: this is a curve of counts, left-truncated at its first time)
            raise ParameterError(f"{loc.where('time', first)}: the curve at force {_pn(f)} has no n0, no row at time 0 "
                                 f"and no time after its first ({time[first]:g} s): give n0 (the number of bonds at "
                                 "t = 0), a row at time 0, or a later time (it is then fitted conditionally on the "
                                 "bonds still bound at its first time)")
        elif not given and y[first] < 1:
            raise ParameterError(f"{loc.where(ycol, first)}: the curve at force {_pn(f)} has no n0 and no row at "
                                 f"time 0, and no bond is left at its first time ({time[first]:g} s): nothing to fit")
        if not any(time[i] > 0.0 for i in idx):
            raise ParameterError(f"{loc.where('time', first)}: the curve at force {_pn(f)} has no time after 0")
    # at least one rupture in all the curves
    broke = False
    for _f, _t, cnt, n_start in _curves(cols, nrow)[0]:
        broke = broke or cnt[-1] < n_start
    if not broke:
        raise ParameterError("no bond broke in any curve (remaining stays at n0): the rates cannot be estimated")


def _curves(cols, nrow):
    """((force, times after the start sorted, counts, N0) per curve, in the order the forces first appear; the
    start of each curve). A curve of counts with neither n0 nor a row at time 0 starts at its first time t₁ with
    N0 = its count there (left truncation), and t₁ is not among its times; every other curve starts at 0."""
    force, time = cols["force"], cols["time"]
    frac = "fraction" in cols
    n0 = cols.get("n0", _nan(nrow))
    out, starts = [], []
    for f in dict.fromkeys(force.tolist()):
        idx = sorted((i for i in range(nrow) if force[i] == f), key=lambda i: time[i])
        given = [i for i in idx if np.isfinite(n0[i])]
        t = np.array([time[i] for i in idx])
        t_start = 0.0
        if frac:
            start = float(n0[given[0]])
            cnt = np.array([cols["fraction"][i] * start for i in idx])
        else:
            cnt = np.array([cols["remaining"][i] for i in idx], dtype=float)
            start = float(n0[given[0]]) if given else float(cnt[0])
            if not given and t[0] > 0.0:
                t_start = float(t[0])
        keep = t > t_start
        out.append((float(f), np.ascontiguousarray(t[keep]), np.ascontiguousarray(cnt[keep]), start))
        starts.append(t_start)
    return tuple(out), tuple(starts)


def _build(kind, cols, meta):
    nrow = next(iter(cols.values())).size

    def get(c):
        return cols[c] if c in cols else _nan(nrow)

    meta = dict(meta)
    n_unknown = meta.pop("n_unknown", None)
    if kind == "lifetime_means":
        return LifetimeMeansData(force_n=get("force"), mean_lifetime_s=get("mean_lifetime"), n_events=get("n"),
                                 sem_s=get("sem"), sd_s=get("sd"), n_unknown=n_unknown, **meta)
    if kind == "off_rates":
        return OffRateData(force_n=get("force"), off_rate_1_s=get("off_rate"), n_events=get("n"), sem_1_s=get("sem"),
                           n_unknown=n_unknown, **meta)
    if kind == "ramp_means":
        return RampMeansData(loading_rate_n_s=get("loading_rate"), mean_rupture_force_n=get("mean_rupture_force"),
                             n_events=get("n"), sd_n=get("sd"), sem_n=get("sem"), **meta)
    frac = "fraction" in cols
    rem = get("fraction") * get("n0") if frac else get("remaining")
    curves, starts = _curves(cols, nrow)
    n0 = get("n0")
    return SurvivalCurveData(force_n=get("force"), time_s=get("time"), remaining=rem, n0=n0, from_fraction=frac,
                             curves=curves, curve_starts=starts, **meta)


# ---------------------------------------------------------------------------------------------------------------
# reading
# ---------------------------------------------------------------------------------------------------------------


def read_summary(path, kind: str, *, n_unknown: str | None = None):
    """Read and validate a summary data file of ``kind`` (one of :data:`SUMMARY_KINDS`); errors are one-line
    ParameterErrors ``data.csv: line 7, column 'n': ...``. ``n_unknown="common"``: mean lifetimes or off-rates
    whose n is reported by no row (one common n is then fitted with the model)."""
    if kind not in COLUMNS:
        raise ParameterError(f"--data {kind!r} is not one of: {', '.join(SUMMARY_KINDS)}")
    check_n_unknown(n_unknown, kind)
    p, raw, text = decode_file(path)
    return parse_summary(text, kind, source=str(p), sha256=hashlib.sha256(raw).hexdigest(), name=p.name,
                         n_unknown=n_unknown)


def _header_example(kind):
    return ",".join(f"{c} [{v[2]}]" if v[2] else c for c, v in COLUMNS[kind].items())


def parse_summary(text: str, kind: str, *, source: str = "<string>", sha256: str = "", name: str | None = None,
                  n_unknown: str | None = None):
    """Parse CSV text of a summary ``kind`` (see :func:`read_summary`)."""
    if kind not in COLUMNS:
        raise ParameterError(f"--data {kind!r} is not one of: {', '.join(SUMMARY_KINDS)}")
    check_n_unknown(n_unknown, kind)
    name = name or source
    texts: dict[str, list] = {c: [] for c in COLUMNS[kind]}

    def unit(col, given, where):  # (a fraction: no unit, [1] or [%]; the other columns as every kind's)
        if col != "fraction":
            return None
        u = (given or "").strip()
        if u not in ("", "1", "%"):
            raise ParameterError(f"{where}, column 'fraction' takes no unit, [1] or [%] (got [{given}])")
        return 0.01 if u == "%" else 1.0

    def value(ln, col, v, sep, factor):
        where = f"{name}: line {ln}, column {col!r}"
        texts[col].append(repr(v))
        if v == "":
            if COLUMNS[kind][col][1]:
                raise ParameterError(f"{where}: the value is empty: every row needs a value in this column")
            return math.nan
        try:
            x = float(v)
        except ValueError:
            raise ParameterError(f"{where}: {v[:40]!r} is not a number") from None
        if not math.isfinite(x):
            raise ParameterError(f"{where}: {v[:40]!r} is not finite")
        return x * factor

    example = _header_example(kind)
    table = read_table(text, name, kind, COLUMNS[kind], value=value, unit=unit, example=example,
                       no_header=f"(e.g. '{example}')", separator_hints=False,
                       check_header=lambda order, where: _check_header(kind, order, where, n_unknown))
    order, values, lines, notes, synthetic = table.order, table.values, table.row_lines, table.notes, table.synthetic
    if not lines:
        raise ParameterError(f"{name}: no observations: the file has a header but no data rows")
    cols = {c: np.asarray(values[c], dtype=np.float64) for c in order}
    loc = _Locator(lambda col, i: f"{name}: line {lines[i]}, column {col!r}", lambda col, i: texts[col][i],
                   lambda i: f"line {lines[i]}")
    try:
        _validate(kind, cols, loc, n_unknown=n_unknown)
    except ParameterError as e:
        msg = str(e)
        raise ParameterError(msg if msg.startswith(f"{name}:") else f"{name}: {msg}") from None
    meta = {"source": source, "sha256": sha256, "synthetic": synthetic, "notes": tuple(notes)}
    if kind in ("lifetime_means", "off_rates"):
        meta["n_unknown"] = n_unknown
    return _build(kind, cols, meta)


def _check_header(kind, order, where, n_unknown=None):
    spec = COLUMNS[kind]
    check_required(where, kind, spec, order)
    has = set(order)
    if kind in ("lifetime_means", "off_rates") and not has & {"n", "sem"} and not n_unknown:
        u = spec["sem"][2]
        raise ParameterError(f"{where}: neither 'n' nor 'sem [{u}]' is there: each value needs the number of "
                             f"lifetimes n or its standard error sem (or both) {_N_UNKNOWN_HINT}")
    if kind == "ramp_means" and not has & {"sd", "sem"}:
        raise ParameterError(f"{where}: neither 'sd [pN]' nor 'sem [pN]' is there: each mean rupture force needs the "
                             "sd of the forces or the standard error of the mean")
    if kind == "survival_curve":
        if "remaining" in has and "fraction" in has:
            raise ParameterError(f"{where}: give either 'remaining' (a count) or 'fraction' (with 'n0'), not both")
        if not has & {"remaining", "fraction"}:
            raise ParameterError(f"{where}: the column 'remaining' (bonds still bound, a count) or 'fraction' (with "
                                 "'n0') is missing")
        if "fraction" in has and "n0" not in has:
            raise ParameterError(f"{where}: 'fraction' needs the column 'n0' (the number of bonds at t = 0)")


# ---------------------------------------------------------------------------------------------------------------
# writing
# ---------------------------------------------------------------------------------------------------------------


def _fmt(x):
    return "" if not np.isfinite(x) else f"{x:.10g}"


def write_summary_csv(data, path, comments=()) -> Path:
    """Write a summary data set as a tidy CSV file atomically (forces in pN; empty cells where a row does not give
    an optional value). A synthetic data set gets a ``# synthetic ...`` line."""
    lines = [f"# {c}" for c in comments]
    if data.synthetic and not any(re.search(r"\bsynthetic\b", c, re.IGNORECASE) for c in comments):
        lines.append("# synthetic data: made by a program to exercise the code, not measured")
    k = data.kind

    def opt(name, arr, scale=1.0):
        return (name, arr * scale) if np.isfinite(arr).any() else None

    if k == "lifetime_means":
        cols = [("force [pN]", data.force_n * 1e12), ("mean_lifetime [s]", data.mean_lifetime_s),
                opt("n", data.n_events), opt("sem [s]", data.sem_s), opt("sd [s]", data.sd_s)]
    elif k == "off_rates":
        cols = [("force [pN]", data.force_n * 1e12), ("off_rate [1/s]", data.off_rate_1_s), opt("n", data.n_events),
                opt("sem [1/s]", data.sem_1_s)]
    elif k == "ramp_means":
        cols = [("loading_rate [pN/s]", data.loading_rate_n_s * 1e12),
                ("mean_rupture_force [pN]", data.mean_rupture_force_n * 1e12), opt("sd [pN]", data.sd_n, 1e12),
                opt("sem [pN]", data.sem_n, 1e12), ("n", data.n_events)]
    elif data.from_fraction:
        cols = [("force [pN]", data.force_n * 1e12), ("time [s]", data.time_s),
                ("fraction", data.remaining / data.n0), ("n0", data.n0)]
    else:
        cols = [("force [pN]", data.force_n * 1e12), ("time [s]", data.time_s), ("remaining", data.remaining),
                opt("n0", data.n0)]
    cols = [c for c in cols if c is not None]
    lines.append(",".join(c[0] for c in cols))
    for i in range(data.n_rows):
        lines.append(",".join(_fmt(c[1][i]) for c in cols))
    text = "\n".join(lines) + "\n"

    def writer(tmp):
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)

    return atomic_write(path, writer)
