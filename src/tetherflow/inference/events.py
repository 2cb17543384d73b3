"""The event data kinds, one observation a row (physics.md §10): bond lifetimes at constant force, rupture forces
under a ramp, and cells attached in a flow chamber; their columns and checks. Read from CSV by :mod:`.data` (with
the one reader of :mod:`.table`); the summary kinds are in :mod:`.summary`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..constants import SHEAR_RATE_MAX_1_S
from ..validation import ParameterError
from . import constants as C
from .table import DataSet

__all__ = ["COLUMNS", "DetachmentData", "LifetimeData", "RampData"]

#: Columns of each data kind: name -> (SI unit or None for a count/flag, required, example unit).
COLUMNS = {
    "lifetimes": {"force": ("N", True, "pN"), "lifetime": ("s", True, "s"), "censored": (None, False, "")},
    "ramp": {"loading_rate": ("N/s", True, "pN/s"), "rupture_force": ("N", True, "pN")},
    "detachment": {"shear_rate": ("1/s", True, "1/s"), "attached": (None, True, ""), "total": (None, True, ""),
                   "time": ("s", False, "s")},
}


@dataclass(frozen=True)
class LifetimeData(DataSet):
    """Lifetimes at constant force (physics.md §10): forces (N), lifetimes or observation times (s), censored."""

    force_n: np.ndarray = field(default_factory=lambda: np.zeros(0))
    lifetime_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    censored: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))

    kind = "lifetimes"

    @classmethod
    def from_arrays(cls, force_n, lifetime_s, censored=None, **kw) -> LifetimeData:
        """Validated data from arrays in SI (``censored`` True where the bond was still bound at the end)."""
        f = np.asarray(force_n, dtype=np.float64).ravel()
        t = np.asarray(lifetime_s, dtype=np.float64).ravel()
        c = np.zeros(t.shape, dtype=bool) if censored is None else np.asarray(censored, dtype=bool).ravel()
        if not (f.shape == t.shape == c.shape):
            raise ParameterError(f"force_n, lifetime_s and censored have {f.size}, {t.size} and {c.size} entries: "
                                 "must be equal")
        _check_array("force_n", f, ge=0.0, le=C.MAX_BOND_FORCE_N, unit="N")
        _check_array("lifetime_s", t, gt=0.0, unit="s")
        d = cls(force_n=f, lifetime_s=t, censored=c, **kw)
        d._check_whole()
        return d

    @property
    def n_rows(self) -> int:
        return int(self.lifetime_s.size)

    @property
    def n(self) -> int:
        """Number of observations (for BIC): one per lifetime."""
        return self.n_rows

    def _check_whole(self, where=""):
        if self.n_rows < 1:
            raise ParameterError(f"{where}no observations: the file has a header but no data rows")
        if self.censored.all():
            raise ParameterError(f"{where}every lifetime is censored: at least one bond must have broken for the "
                                 "rates to be estimable")


@dataclass(frozen=True)
class RampData(DataSet):
    """Rupture forces (N) under constant loading rates (N/s), F = r t (Evans & Ritchie 1997; physics.md §10)."""

    loading_rate_n_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    rupture_force_n: np.ndarray = field(default_factory=lambda: np.zeros(0))

    kind = "ramp"

    @classmethod
    def from_arrays(cls, loading_rate_n_s, rupture_force_n, **kw) -> RampData:
        r = np.asarray(loading_rate_n_s, dtype=np.float64).ravel()
        f = np.asarray(rupture_force_n, dtype=np.float64).ravel()
        if r.shape != f.shape:
            raise ParameterError(f"loading_rate_n_s and rupture_force_n have {r.size} and {f.size} entries: "
                                 "must be equal")
        _check_array("loading_rate_n_s", r, gt=0.0, unit="N/s")
        _check_array("rupture_force_n", f, gt=0.0, le=C.MAX_BOND_FORCE_N, unit="N")
        d = cls(loading_rate_n_s=r, rupture_force_n=f, **kw)
        d._check_whole()
        return d

    @property
    def n_rows(self) -> int:
        return int(self.rupture_force_n.size)

    @property
    def n(self) -> int:
        """Number of observations (for BIC): one per rupture."""
        return self.n_rows

    def _check_whole(self, where=""):
        if self.n_rows < 1:
            raise ParameterError(f"{where}no observations: the file has a header but no data rows")


@dataclass(frozen=True)
class DetachmentData(DataSet):
    """Detachment assay: at shear rate S_i (1/s), a_i of n_i cells still attached at time t_i (s, NaN = when the
    cell reaches the wall) (physics.md §10)."""

    shear_rate_1_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    attached: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    total: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    time_s: np.ndarray = field(default_factory=lambda: np.zeros(0))

    kind = "detachment"

    @classmethod
    def from_arrays(cls, shear_rate_1_s, attached, total, time_s=None, **kw) -> DetachmentData:
        s = np.asarray(shear_rate_1_s, dtype=np.float64).ravel()
        a = np.asarray(attached, dtype=np.float64).ravel()
        n = np.asarray(total, dtype=np.float64).ravel()
        t = np.full(s.shape, np.nan) if time_s is None else np.asarray(time_s, dtype=np.float64).ravel()
        if not (s.shape == a.shape == n.shape == t.shape):
            raise ParameterError(f"shear_rate_1_s, attached, total and time_s have {s.size}, {a.size}, {n.size} and "
                                 f"{t.size} entries: must be equal")
        _check_array("shear_rate_1_s", s, gt=0.0, le=SHEAR_RATE_MAX_1_S, unit="1/s")
        _check_array("total", n, ge=1.0, integer=True)
        _check_array("attached", a, ge=0.0, integer=True)
        bad = a > n
        if bad.any():
            i = int(np.argmax(bad))
            raise ParameterError(f"attached[{i}] = {a[i]:g} is out of range: must be <= total[{i}] = {n[i]:g}")
        tt = t[np.isfinite(t)]
        _check_array("time_s", tt, gt=0.0, unit="s")
        d = cls(shear_rate_1_s=s, attached=a.astype(np.int64), total=n.astype(np.int64), time_s=t, **kw)
        d._check_whole()
        return d

    @property
    def n_rows(self) -> int:
        return int(self.shear_rate_1_s.size)

    @property
    def n(self) -> int:
        """Number of observations (for BIC): one per cell (each cell is a Bernoulli trial)."""
        return int(self.total.sum())

    @property
    def at_wall(self) -> np.ndarray:
        """True for rows read when the cell reaches the wall (no ``time``)."""
        return ~np.isfinite(self.time_s)

    def _check_whole(self, where=""):
        if self.n_rows < 1:
            raise ParameterError(f"{where}no observations: the file has a header but no data rows")


_CLASSES = {"lifetimes": LifetimeData, "ramp": RampData, "detachment": DetachmentData}


def _check_array(name, x, gt=None, ge=None, le=None, unit="", integer=False):
    u = f" {unit}" if unit else ""
    for i, v in enumerate(x):
        ok = math.isfinite(v) and (gt is None or v > gt) and (ge is None or v >= ge) and (le is None or v <= le)
        if integer and ok:
            ok = float(v).is_integer()
        if not ok:
            rng = " and ".join(p for p in (f"> {gt:g}{u}" if gt is not None else "",
                                           f">= {ge:g}{u}" if ge is not None else "",
                                           f"<= {le:g}{u}" if le is not None else "") if p)
            what = "an integer " if integer else "finite and "
            raise ParameterError(f"{name}[{i}] = {v!r} is out of range: must be {what}{rng}")
