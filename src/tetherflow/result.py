"""What came out: :class:`Trajectory`, arrays plus metadata, to and from xarray and netCDF."""

from __future__ import annotations

import contextlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._io import NetcdfResult, csv_text, data_checksum, param_attrs, sealed, write_text
from ._util import plain as _plain
from ._version import __version__
from .bonds import bond_from_dict
from .columns import NETCDF
from .columns import SERIES as COLUMN_SERIES
from .scenario import Scenario, flatten
from .units import output_columns
from .validation import ParameterError

#: Per-column units and descriptions of the time series (SI): name -> (unit, description), generated from the one
#: table of the trajectory's columns (:data:`tetherflow.columns.TRAJECTORY`).
SERIES = COLUMN_SERIES

#: netCDF name -> column name (the inverse of :data:`tetherflow.columns.NETCDF`).
_FROM_NETCDF = {v: k for k, v in NETCDF.items()}

#: Status of a run: "ok", or "invalid" when it failed numerically or left a model's range grossly (physics.md §6).
STATUSES = ("ok", "invalid")

#: The ``title`` attribute of each kind of result file: one run, a many-bond run, a sweep.
TRAJECTORY_TITLE = "tetherflow trajectory"
ADHESION_TITLE = "tetherflow many-bond adhesive dynamics"
SWEEP_TITLE = "tetherflow sweep"

#: What a result file of each kind (by its title) must hold to be read: (variables, attributes), those that
#: reading, summarising and drawing it use. A file titled so without them is refused in one line (damaged, or not
#: written by tetherflow) instead of failing deep inside.
RESULT_LAYOUTS = {
    TRAJECTORY_TITLE: (("time", "tension", "x", "y"), ("scenario_json",)),
    ADHESION_TITLE: (("time", "x", "y", "vx", "angle", "n_bonds", "gap", "max_tension", "shear_rate"),
                     ("scenario_json", "adhesion_json", "seed")),
    SWEEP_TITLE: (("status", "error"), ("dims", "axes_json", "keep", "base_scenario_json")),
}

#: What each kind of result is called in messages.
RESULT_KINDS = {TRAJECTORY_TITLE: "run result", ADHESION_TITLE: "many-bond result", SWEEP_TITLE: "sweep result"}


@dataclass
class Trajectory(NetcdfResult):
    """The time series of one run and why it stopped (the analogue of scipy's OdeResult).

    Attributes
    ----------
    data : dict of name -> 1-D array, keys as in :data:`SERIES`.
    scenario : the :class:`~tetherflow.scenario.Scenario` that produced it.
    stop_reason : "wall" (the centre reached the stop height, numerics.stop_height, 1.2 r by default), "time_limit"
        or "non_finite".
    warnings : validity warnings (physics.md §6): a model's range left a little; empty when it stayed inside.
    info : numerics (dt, steps, wall time, the peak over every step, diagnostics) and anything else worth keeping.
    bond : the bond whose survival was carried along the run (``data["survival"]``), or None.
    status : "ok" or "invalid"; invalid : why (failed numerically, or a model's range left grossly). The peak and
        the survival of an invalid run are NaN: never numbers that look fine.
    """

    data: dict
    scenario: Scenario
    stop_reason: str
    warnings: list = field(default_factory=list)
    info: dict = field(default_factory=dict)
    version: str = __version__
    bond: object = None
    status: str = "ok"
    invalid: list = field(default_factory=list)

    # --- convenient access -------------------------------------------------------------------------------------
    def __getitem__(self, name):
        return self.data[name]

    @property
    def t(self) -> np.ndarray:
        return self.data["t"]

    @property
    def tension(self) -> np.ndarray:
        return self.data["tension"]

    @property
    def reached_wall(self) -> bool:
        return self.stop_reason == "wall"

    @property
    def end_time(self) -> float:
        return float(self.t[-1])

    @property
    def is_valid(self) -> bool:
        return self.status == "ok"

    def peak(self) -> tuple[float, float]:
        """(time, tension) of the largest tether tension over every step of the run, whatever was recorded
        (NaN, NaN for an invalid run)."""
        if not self.is_valid:
            return math.nan, math.nan
        pk = self.info.get("peak")
        if pk is not None:
            return float(pk[0]), float(pk[1])
        if self.tension.size == 0:
            return math.nan, math.nan
        i = int(np.nanargmax(self.tension)) if np.isfinite(self.tension).any() else 0
        return float(self.t[i]), float(self.tension[i])

    @property
    def survival(self) -> np.ndarray | None:
        """The bond's survival at the recorded samples (carried along every step), or None without a bond."""
        return self.data.get("survival")

    @property
    def survival_at_end(self) -> float | None:
        """Survival when the run stopped (None without a bond; NaN for an invalid run)."""
        s = self.survival
        if s is None:
            return None
        if not self.is_valid or s.size == 0:
            return math.nan
        return float(s[-1])

    @property
    def survival_at_wall(self) -> float | None:
        """Survival when the centre reached the stop height (None without a bond; NaN if it never did, or for an
        invalid run)."""
        s = self.survival_at_end
        if s is None:
            return None
        return s if self.reached_wall else math.nan

    def tension_at(self, t: float) -> float:
        """Tension linearly interpolated at time t (s); NaN outside the simulated interval or for an invalid run."""
        if not self.is_valid or not (self.t[0] <= t <= self.t[-1]):
            return float("nan")
        return float(np.interp(t, self.t, self.tension))

    def __repr__(self):
        tp, fp = self.peak()
        return (
            f"Trajectory(preset={self.scenario.preset!r}, samples={len(self.t)}, stop={self.stop_reason!r}, "
            f"status={self.status!r}, t_end={self.end_time:.4g} s, peak={fp * 1e12:.4g} pN at {tp:.4g} s, "
            f"warnings={len(self.warnings)})"
        )

    # --- xarray / netCDF ---------------------------------------------------------------------------------------
    def attrs(self) -> dict:
        """Provenance attributes: version, preset, stop reason, warnings, every parameter (flat, SI)."""
        attrs = {
            "title": TRAJECTORY_TITLE,
            "tetherflow_version": self.version,
            "preset": self.scenario.preset,
            "stop_reason": self.stop_reason,
            "status": self.status,
            "invalid": json.dumps(list(self.invalid)),
            "warnings": json.dumps(list(self.warnings)),
            "n_warnings": len(self.warnings),
            "scenario_json": json.dumps(self.scenario.to_dict()),
            "info_json": json.dumps(self.info),
        }
        attrs.update(param_attrs(flatten(self.scenario.used_dict())))  # the values used (a default rule resolved)
        return attrs

    def netcdf_parts(self) -> tuple[dict, dict, dict]:
        """What :meth:`to_xarray` holds, without xarray: (data variables, coordinates, attributes), each variable
        ``name -> (dimension, array, attributes)``, the attributes ending with the data checksum ``data_sha256``."""
        time = NETCDF["t"]
        coords = {time: (time, np.asarray(self.t), {"units": SERIES["t"][0], "long_name": SERIES["t"][1]})}
        data_vars = {}
        for name, arr in self.data.items():
            if name == "t":
                continue
            unit, desc = SERIES.get(name, ("", name))
            data_vars[NETCDF.get(name, name)] = (time, np.asarray(arr), {"units": unit, "long_name": desc})
        attrs = self.attrs()
        if self.bond is not None:
            attrs["survival_bond_json"] = json.dumps(_plain(self.bond.to_dict()))
        return sealed(data_vars, coords, attrs)

    def csv_comments(self) -> list[str]:
        """The provenance lines of a CSV export (version, preset, stop, status, warnings, the scenario)."""
        lines = [f"tetherflow {self.version}; preset {self.scenario.preset}; stop {self.stop_reason}; "
                 f"status {self.status}"]
        lines += [f"invalid: {w}" for w in self.invalid]
        lines += [f"warning: {w}" for w in self.warnings]
        lines.append("scenario: " + json.dumps(self.scenario.to_dict()))
        return lines

    def csv_columns(self, units: str = "si") -> tuple[dict, dict]:
        """The time series as CSV columns, named as in netCDF (``time``, ``x``, ``tension``, ...), in SI units or
        ``units="friendly"`` ones (ms, µm, µm/s, pN; :data:`tetherflow.units.FRIENDLY_UNITS`): (columns, units)."""
        return output_columns(self.data, {n: SERIES.get(n, ("", ""))[0] for n in self.data}, units)

    def to_csv(self, path, *, units: str = "si") -> Path:
        """Write the time series as CSV: provenance in leading '#' lines, then a '#' line with each column's unit
        and a header of names as in netCDF (:meth:`csv_columns`; ``units`` "si" or "friendly")."""
        cols, unit_of = self.csv_columns(units)
        return write_text(path, csv_text(cols, unit_of, self.csv_comments() + [f"units: {units}"]))

    @classmethod
    def from_xarray(cls, ds) -> Trajectory:
        """Rebuild a trajectory from :meth:`to_xarray`'s Dataset (its data checksum, if any, must match)."""
        check_data(ds)
        data = {"t": np.asarray(ds[NETCDF["t"]].values)}
        for name in ds.data_vars:
            data[_FROM_NETCDF.get(name, name)] = np.asarray(ds[name].values)
        scen = Scenario.from_dict(json.loads(ds.attrs["scenario_json"]))
        bond = None
        if "survival_bond_json" in ds.attrs:
            bond = bond_from_dict(json.loads(ds.attrs["survival_bond_json"]))
        return cls(
            data=data,
            scenario=scen,
            stop_reason=ds.attrs.get("stop_reason", ""),
            warnings=json.loads(ds.attrs.get("warnings", "[]")),
            info=json.loads(ds.attrs.get("info_json", "{}")),
            version=ds.attrs.get("tetherflow_version", ""),
            bond=bond,
            status=ds.attrs.get("status", "ok"),
            invalid=json.loads(ds.attrs.get("invalid", "[]")),
        )

    @classmethod
    def from_netcdf(cls, path) -> Trajectory:
        return cls.from_xarray(read_netcdf(path, plain=True))


def check_result(ds, where: str = "the file") -> None:
    """Refuse a Dataset that cannot be a complete tetherflow result: one whose title names a kind of result but
    that lacks its variables or attributes (:data:`RESULT_LAYOUTS`), or whose data do not match its checksum
    (:func:`check_data`). ``where`` starts the one-line message (``result = 'x.nc'``)."""
    title = ds.attrs.get("title")
    if title in RESULT_LAYOUTS:
        variables, attrs = RESULT_LAYOUTS[title]
        missing = [f"variable {v!r}" for v in variables if v not in ds.variables]
        missing += [f"attribute {a!r}" for a in attrs if a not in ds.attrs]
        if missing:
            more = f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""
            raise ParameterError(f"{where} is titled as a tetherflow {RESULT_KINDS[title]} ({title!r}) but has no "
                                 f"{missing[0]}{more}: it is damaged or was not written by tetherflow")
        if "time" in variables and ds["time"].size == 0:
            raise ParameterError(f"{where} holds no time samples: it is not a complete result")
    try:
        check_data(ds)
    except ParameterError as e:
        raise ParameterError(f"{where}: {e}") from None


@contextlib.contextmanager
def reading(where: str, what: str = "tetherflow result"):
    """Reading a result's contents: a missing or malformed part (a KeyError, ValueError, TypeError or
    AttributeError from inside, e.g. an attribute whose JSON does not describe a scenario) becomes one line,
    ``<where> is not a complete <what> (...)``, instead of a traceback."""
    try:
        yield
    except ParameterError:
        raise
    except (KeyError, ValueError, TypeError, AttributeError, IndexError) as e:
        detail = " ".join(f"{type(e).__name__}: {e}".split())[:200]
        raise ParameterError(f"{where} is not a complete {what}: it is damaged or was not written by tetherflow "
                             f"({detail})") from e  # (the cause: tetherflow --debug shows where)


def _file_attrs(h5) -> dict:
    """The attributes of an h5netcdf file or variable as xarray reads them (bytes decoded as UTF-8; a variable's
    ``_FillValue`` and ``missing_value`` left out: xarray moves them to the encoding)."""
    out = {}
    for k, v in h5.attrs.items():
        if k in ("_FillValue", "missing_value"):
            continue
        if isinstance(v, bytes):
            try:
                v = v.decode("utf-8")
            except UnicodeDecodeError:
                pass
        out[k] = v
    return out


def result_title(path) -> str | None:
    """The ``title`` attribute of a netCDF file (None if it has none or does not open): what kind of result it is,
    read without loading its data (by h5netcdf: no xarray)."""
    p = Path(path)
    if not p.is_file():
        return None
    try:
        import h5netcdf

        with h5netcdf.File(p, "r") as f:
            title = _file_attrs(f).get("title")
    except Exception:
        return None
    return title if isinstance(title, str) else None


class _Variable:
    """One variable of a :class:`PlainDataset`: ``values``, ``dims``, ``attrs``, ``size`` as on xarray's."""

    def __init__(self, dims, values, attrs):
        self.dims, self.values, self.attrs = tuple(dims), values, attrs
        self.size = values.size


class PlainDataset:
    """A netCDF trajectory file read by h5netcdf directly, with the part of ``xarray.Dataset``'s interface that
    reading a single-tether result uses (``attrs``, ``variables``, ``data_vars``, ``coords``, ``ds[name].values``):
    ``tetherflow info`` and ``plot`` then need no xarray (~1 s of imports). Only files whose every variable is a
    float64 series on ``time`` with no scaling or time-decoding attributes are read so (:func:`_read_plain`), for
    which xarray's decoding is the identity; xarray reads every other file."""

    def __init__(self, variables: dict, attrs: dict):
        self.variables = variables
        self.attrs = attrs
        self.coords = {k: v for k, v in variables.items() if v.dims == (k,)}
        self.data_vars = {k: v for k, v in variables.items() if k not in self.coords}

    def __getitem__(self, name):
        return self.variables[name]

    def __contains__(self, name):
        return name in self.variables


#: Variable attributes that make xarray decode a variable (then it is read by xarray, not :class:`PlainDataset`).
_DECODED_ATTRS = ("scale_factor", "add_offset", "calendar", "dtype", "missing_value", "_Unsigned", "flag_values")


def _read_plain(p: Path):
    """The file as a :class:`PlainDataset` if it is a plain trajectory file (see there), else None (also if it does
    not open: xarray then says why)."""
    try:
        import h5netcdf

        with h5netcdf.File(p, "r") as f:
            attrs = _file_attrs(f)
            if attrs.get("title") != TRAJECTORY_TITLE or f.groups or set(f.dimensions) != {"time"}:
                return None
            variables = {}
            for name, var in f.variables.items():
                var_attrs = _file_attrs(var)
                fill = var.attrs.get("_FillValue", np.nan)
                if (var.dimensions != ("time",) or var.dtype != np.float64
                        or any(a in var_attrs for a in _DECODED_ATTRS)
                        or " since " in str(var_attrs.get("units", "")) or not np.isnan(fill).all()):
                    return None
                variables[name] = _Variable(var.dimensions, np.asarray(var[...]), var_attrs)
    except Exception:
        return None
    if "time" not in variables:
        return None
    return PlainDataset(variables, attrs)


def read_netcdf(path, *, plain: bool = False):
    """Open and load a netCDF file written by tetherflow (a ParameterError naming it if it cannot be read, is a
    folder, is titled as a kind of result it is not complete for, or its data do not match its checksum:
    :func:`check_result`). ``plain``: a plain trajectory file is returned as a :class:`PlainDataset` (read
    without xarray), any other as the xarray Dataset."""
    p = Path(path)
    if plain and p.is_file():
        ds = _read_plain(p)
        if ds is not None:
            check_result(ds, f"result = {str(p)!r}")
            return ds
    import xarray as xr  # (imported here: ~0.7 s)

    where = f"result = {str(p)!r}"
    if p.is_dir():
        hint = " (a zarr sweep: give it to tetherflow info or plot alone)" if p.suffix.lower() == ".zarr" else ""
        raise ParameterError(f"{where} is a folder, not a netCDF result file{hint}")
    if not p.is_file():
        raise ParameterError(f"{where}: no such file")
    try:
        with xr.open_dataset(p, engine="h5netcdf") as ds:
            ds.load()
    except Exception as e:  # not netCDF/HDF5, truncated, damaged
        raise ParameterError(" ".join(f"{where} is not a tetherflow netCDF result ({type(e).__name__})"
                                      .split())) from None
    check_result(ds, where)
    return ds


def check_data(ds) -> None:
    """Raise ParameterError if the Dataset's stored data checksum does not match its data (a damaged file)."""
    want = ds.attrs.get("data_sha256")
    if want is not None and data_checksum(ds) != want:
        raise ParameterError("the data do not match the file's checksum (data_sha256): the file is damaged or "
                             "was changed after it was written")
