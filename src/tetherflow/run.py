"""Where a result lives: a :class:`Run` is a scenario file (:class:`~tetherflow.scenario_file.ScenarioFile`) and
the :class:`~tetherflow.result.Trajectory` it gave, with the bond's survival; it is written to and read from
netCDF and CSV here.

The force on the bond is computed in one place, :func:`bond_force` (the engine applies the same rule at every
step: :func:`tetherflow.bonds.bond_force_of`), and the survival along a trajectory in one place,
:func:`survival_along`. ``tetherflow run``, the figures, sweeps and fits all call them.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._io import NetcdfResult, csv_text, sealed, write_text
from .bonds import MAX_BOND_FORCE_N, Bond, bond_from_dict, bond_to_dict
from .columns import ADDED
from .datasets.fitted import fitted_note
from .engine import simulate
from .result import Trajectory, read_netcdf
from .scenario import Scenario
from .scenario_file import ScenarioFile
from .validation import ParameterError

__all__ = ["BAND_VARIABLES", "Run", "SurvivalBand", "bond_force", "provenance_notes", "run_file", "survival_along"]

#: The variables of a result file that hold the survival band (on the ``time`` axis), with :class:`SurvivalBand`.
BAND_VARIABLES = tuple(c.name for c in ADDED)


def bond_force(traj: Trajectory) -> np.ndarray:
    """Force on the bond (N): the tether tension with compression clipped to 0 (a buckling tether does not pull).

    Absurd tensions (from absurd inputs) are capped at :data:`~tetherflow.bonds.MAX_BOND_FORCE_N`, where every
    bond has long broken. The engine applies the same rule at every step (:func:`tetherflow.bonds.bond_force_of`).
    """
    return np.clip(np.asarray(traj.tension, dtype=float), 0.0, MAX_BOND_FORCE_N)


def survival_along(traj: Trajectory, bond: Bond) -> np.ndarray:
    """Bond survival S(t) on the trajectory's samples (deterministic), under the clipped tension.

    Exact on every step: the survival the engine carried along the run when it ran with this bond; otherwise, on
    a run that kept every step, the exact survival along its piecewise-linear force; and on a run whose long
    history was thinned, the run is simulated again with the bond, so that no step is skipped. Repeated sample
    times (the run's last row is interpolated to the stop height) take the previous value; samples after a
    non-finite value (a run stopped as ``non_finite``) are NaN.
    """
    if traj.survival is not None and traj.bond == bond:
        return np.asarray(traj.survival, dtype=float)
    if traj.info.get("save_every", 1) > 1 and "extrapolated" not in traj.info:
        return np.asarray(simulate(traj.scenario, bond).survival, dtype=float)
    t = np.asarray(traj.t, dtype=float)
    f = bond_force(traj)
    out = np.full(t.shape, np.nan)
    bad = ~(np.isfinite(t) & np.isfinite(f))
    n = int(np.argmax(bad)) if bad.any() else t.size
    if n == 0:
        return out
    t, f = t[:n], f[:n]
    keep = np.concatenate(([True], np.diff(t) > 0))
    s = bond.survival(t[keep], f[keep])
    out[:n] = s[np.cumsum(keep) - 1]
    return out


def provenance_notes(scenario: Scenario, bond: Bond | None) -> list[str]:
    """The [recalled] / [synthetic] tags of a case, as readable notes (they must be visible in every output)."""
    notes = []
    if bond is not None and bond.provenance in ("recalled", "synthetic"):
        what = ("an unconfirmed literature value" if bond.provenance == "recalled"
                else "a placeholder made to exercise the code, not data")
        notes.append(f"bond {bond.name} [{bond.provenance}]: {what}")
    if bond is not None and (fitted := fitted_note(bond)):  # [fitted: <dataset>]: the model and the data's source
        notes.append(fitted)
    notes += scenario.notes  # e.g. a flow chamber beyond the laminar range
    teth_tags = getattr(scenario.tether, "provenance", {}) or {}
    for k, v in teth_tags.items():
        if v in ("recalled", "synthetic"):
            notes.append(f"tether {scenario.tether.kind} {k} [{v}]")
    return notes


def run_file(spec: ScenarioFile, *, progress=None) -> Run:
    """Simulate a scenario file: the trajectory with the bond's survival carried along every step.

    ``progress``: an optional callable ``progress(fraction)`` of the simulated time (see :func:`simulate`). When the
    bond comes from a fit file (``[bond] file = "fit.toml"``), :func:`tetherflow.inference.with_band` adds its
    survival band (what ``tetherflow run`` does): the band is the fit's, computed a floor above this module."""
    return Run(spec=spec, trajectory=simulate(spec.scenario, spec.bond, progress=progress))


@dataclass(frozen=True)
class SurvivalBand:
    """The band of a run's survival from the fit its bond came from (:func:`tetherflow.inference.runband.
    survival_band`, computed by :mod:`tetherflow.inference.predict`).

    ``level`` (0.95); ``method`` "profile" (the fit's profile likelihood, propagated) or "posterior" (the fit's
    posterior samples), ``method_text`` how, in words; ``estimate``, ``lower``, ``upper``: at the end of the run
    (the estimate is the survival at the fit's maximum, which is the run's); ``lower_series``, ``upper_series``:
    the band on the trajectory's samples (NaN after a non-finite one); ``fit_file``, ``data_file``; ``free``, the
    fitted parameters whose uncertainty it holds; ``fixed``, those held fixed in the fit; ``leaves_out``: what
    it does not include, in words; ``notes``.
    """

    level: float
    method: str
    method_text: str
    estimate: float
    lower: float
    upper: float
    lower_series: np.ndarray
    upper_series: np.ndarray
    fit_file: str = ""
    data_file: str = ""
    free: tuple = ()
    fixed: tuple = ()
    leaves_out: str = ""
    notes: tuple = ()

    @property
    def source(self) -> str:
        """"the fit's profile likelihood" or "the fit's posterior samples"."""
        return "the fit's posterior samples" if self.method == "posterior" else "the fit's profile likelihood"

    def text(self, digits: int = 6) -> str:
        """``95 % band [0.81, 0.87], from the fit's profile likelihood``."""
        return (f"{100 * self.level:g} % band [{self.lower:.{digits}g}, {self.upper:.{digits}g}], from "
                f"{self.source}")

    def to_dict(self) -> dict:
        """JSON-ready (without the series)."""
        return {"level": self.level, "method": self.method, "method_text": self.method_text,
                "estimate": self.estimate, "lower": self.lower, "upper": self.upper, "fit_file": self.fit_file,
                "data_file": self.data_file, "free": list(self.free), "fixed": list(self.fixed),
                "includes": f"the uncertainty of the fitted {', '.join(self.free)} given the fit's data",
                "leaves_out": self.leaves_out, "notes": list(self.notes)}

    @classmethod
    def from_dict(cls, d: dict, lower_series, upper_series) -> SurvivalBand:
        return cls(level=float(d["level"]), method=str(d["method"]), method_text=str(d["method_text"]),
                   estimate=float(d["estimate"]), lower=float(d["lower"]), upper=float(d["upper"]),
                   lower_series=np.asarray(lower_series, dtype=float),
                   upper_series=np.asarray(upper_series, dtype=float), fit_file=str(d.get("fit_file", "")),
                   data_file=str(d.get("data_file", "")), free=tuple(d.get("free", ())),
                   fixed=tuple(d.get("fixed", ())), leaves_out=str(d.get("leaves_out", "")),
                   notes=tuple(d.get("notes", ())))


@dataclass
class Run(NetcdfResult):
    """One simulated scenario file: what was asked (``spec``) and what came out (``trajectory``, with the bond's
    survival when the file has a bond)."""

    spec: ScenarioFile
    trajectory: Trajectory
    #: The survival band when the bond comes from a fit file and it was asked for
    #: (:func:`tetherflow.inference.with_band`), else None.
    band: SurvivalBand | None = None
    #: Why a run whose bond comes from a fit file has no band ("" otherwise).
    band_note: str = ""

    @classmethod
    def of(cls, trajectory: Trajectory, bond: Bond | None = None) -> Run:
        """A Run of a bare trajectory (e.g. from ``simulate``), optionally with a bond's survival along it."""
        spec = ScenarioFile(scenario=trajectory.scenario, bond=bond, bond_preset=None)
        if bond is not None and trajectory.bond != bond:
            s = survival_along(trajectory, bond)
            trajectory = dataclasses.replace(trajectory, data={**trajectory.data, "survival": s}, bond=bond)
        return cls(spec=spec, trajectory=trajectory)

    @property
    def bond(self) -> Bond | None:
        return self.spec.bond

    @property
    def survival(self) -> np.ndarray | None:
        """The bond's survival at the trajectory's samples (None without a bond)."""
        return None if self.bond is None else self.trajectory.survival

    @property
    def survival_at_end(self) -> float | None:
        """Survival when the run stopped (at the wall, the stop height 1.2 r by default, when
        ``stop_reason == "wall"``); None without a bond; NaN for an invalid run."""
        if self.survival is None:
            return None
        if not self.trajectory.is_valid:
            return math.nan
        finite = self.survival[np.isfinite(self.survival)]
        return float(finite[-1]) if finite.size else math.nan

    def provenance_notes(self) -> list[str]:
        return provenance_notes(self.trajectory.scenario, self.bond)

    def attrs(self) -> dict:
        """Attributes added to the trajectory's: the bond, its provenance, the survival at the end, the file."""
        sp = self.spec
        a = {
            "variant": sp.variant,
            "description": sp.description,
            "scenario_file": sp.source,
            "scenario_toml": sp.text,
            "provenance_notes": json.dumps(self.provenance_notes()),
            "force_on_bond": "tether tension, compression clipped to 0",
        }
        if self.bond is not None:
            d = bond_to_dict(self.bond)
            a.update({
                "bond_preset": sp.bond_preset or "none",
                "bond_kind": self.bond.kind,
                "bond_name": self.bond.name,
                "bond_provenance": self.bond.provenance,
                "bond_changes": json.dumps(list(sp.bond_changes)),
                "bond_file": sp.bond_file,
                "bond_json": json.dumps(d),
                "survival_at_end": self.survival_at_end,
                "survival_method": "deterministic, carried along every step",
            })
            if self.band is not None:
                b = self.band
                a.update({"survival_band_json": json.dumps(b.to_dict()), "survival_band_level": b.level,
                          "survival_band_lower": b.lower, "survival_band_upper": b.upper,
                          "survival_band_method": b.method, "survival_band_method_text": b.method_text,
                          "survival_band_leaves_out": b.leaves_out})
            if self.band_note:
                a["survival_band_note"] = self.band_note
            for k, v in d.items():
                if k in ("kind", "name", "provenance"):
                    continue
                a[f"param.bond.{k}"] = v if isinstance(v, int | float | str) else json.dumps(v)
        return a

    def netcdf_parts(self) -> tuple[dict, dict, dict]:
        """The trajectory's :meth:`~tetherflow.result.Trajectory.netcdf_parts` plus the attributes of
        :meth:`attrs` (the ``survival`` variable carries the bond's provenance tag)."""
        data_vars, coords, attrs = self.trajectory.netcdf_parts()
        if self.survival is not None:
            dim, arr, var_attrs = data_vars["survival"]
            var_attrs = {**var_attrs, "provenance": self.bond.provenance}
            var_attrs["long_name"] = (f"survival probability of the bond {self.bond.name} (force = tension clipped "
                                      "at 0)")
            data_vars["survival"] = (dim, arr, var_attrs)
        if self.band is not None:
            b = self.band
            for name, arr, end in (("survival_lower", b.lower_series, "lower"),
                                   ("survival_upper", b.upper_series, "upper")):
                data_vars[name] = ("time", np.asarray(arr, dtype=float),
                                   {"units": "1", "long_name": f"{end} end of the {100 * b.level:g} % band of the "
                                    f"survival (from {b.source}; it leaves out {b.leaves_out})"})
        attrs.update(self.attrs())
        return sealed(data_vars, coords, attrs)

    def to_csv(self, path, *, units: str = "si") -> Path:
        """The time series (and survival) as CSV: provenance in ``#`` lines, a ``#`` line of units, and a header of
        names as in netCDF (``time``, ``tension``, ...); ``units`` "si" (as in netCDF) or "friendly" (ms, µm,
        µm/s, pN; see :meth:`Trajectory.csv_columns`)."""
        traj = self.trajectory
        sp = self.spec
        cols, unit_of = traj.csv_columns(units)
        head = [f"tetherflow {traj.version}; preset {traj.scenario.preset}; variant {sp.variant}; "
                f"stop {traj.stop_reason}; status {traj.status}"]
        if sp.source:
            head.append(f"scenario file: {sp.source}")
        if self.bond is not None:
            head.append(f"bond: {self.bond.name} ({self.bond.kind}) [{self.bond.provenance}]; survival at the end "
                        f"{self.survival_at_end:.6g}; force on the bond = tension clipped at 0")
        if self.band is not None:
            head.append(f"survival band: {self.band.text()} (columns survival_lower, survival_upper); it leaves "
                        f"out {self.band.leaves_out}")
            traj = dataclasses.replace(traj, data={**traj.data, "survival_lower": self.band.lower_series,
                                                   "survival_upper": self.band.upper_series})
            cols, unit_of = traj.csv_columns(units)
        head += [f"note: {n}" for n in self.provenance_notes()]
        return write_text(path, csv_text(cols, unit_of, head + traj.csv_comments()[1:] + [f"units: {units}"]))

    def summary(self) -> dict:
        """A JSON-ready summary (what ``tetherflow run --json`` and ``tetherflow info --json`` print)."""
        traj = self.trajectory
        sc = traj.scenario
        sp = self.spec
        tp, fp = traj.peak()
        fl = sc.flow
        re = traj.info.get("diagnostics", {}).get("max_reynolds")
        if re is None and "reynolds" in traj.data and traj.data["reynolds"].size:
            re = float(np.nanmax(traj["reynolds"]))
        out = {
            "tetherflow_version": traj.version,
            "scenario_file": sp.source,
            "description": sp.description,
            "preset": sc.preset,
            "variant": sp.variant,
            "status": traj.status,
            "invalid": list(traj.invalid),
            "stop_reason": traj.stop_reason,
            "end_time_s": traj.end_time,
            "samples": int(len(traj.t)),
            "peak_time_s": tp,
            "peak_tension_n": fp,
            "max_reynolds": re,
            "bond": None,
            "survival_at_end": self.survival_at_end,
            "provenance_notes": self.provenance_notes(),
            "warnings": list(traj.warnings),
            "parameters": {
                "cell_radius_m": sc.cell.radius_m,
                "cell_density_kg_m3": sc.cell.density_kg_m3,
                "fluid_density_kg_m3": sc.fluid.density_kg_m3,
                "fluid_viscosity_pa_s": sc.fluid.viscosity_pa_s,
                "tether": sc.tether.to_dict(),
                "flow": {"shear_rate_1_s": fl.shear_rate_1_s, "times_s": fl.times_s, "rates_1_s": fl.rates_1_s},
                "forces": sc.to_dict()["forces"],  # (thermal-motion keys only when it is on: scenario.THERMAL_FIELDS)
                "numerics": sc.to_dict()["numerics"],
                "stop_height_m": sc.stop_height_m,
            },
        }
        if sc.forces.brownian:  # (thermal motion: its temperature; the switch, drift and seed are in forces, numerics)
            out["parameters"]["fluid_temperature_k"] = sc.fluid.temperature_k
        used = sc.used_dict()
        if "channel" in used["flow"]:  # a flow chamber: the flow rate, the channel, the derived S and Re
            out["parameters"]["flow"].update(flow_rate_m3_s=used["flow"]["flow_rate_m3_s"],
                                             channel=used["flow"]["channel"])
        out["parameters"]["tether"] = used["tether"]
        if self.bond is not None:
            out["bond"] = {"preset": sp.bond_preset, "changes": list(sp.bond_changes), **bond_to_dict(self.bond)}
            if sp.bond_file:
                out["bond"]["file"] = sp.bond_file
        out["survival_band"] = self.band.to_dict() if self.band is not None else None
        out["survival_band_note"] = self.band_note or None
        return out

    @classmethod
    def from_xarray(cls, ds) -> Run:
        """Rebuild a Run from :meth:`to_xarray`'s Dataset (or a bare trajectory's: then without a bond)."""
        if "scenario_json" not in ds.attrs:
            raise ParameterError("the file has no scenario_json attribute: it is not the result of one run "
                                 "(tetherflow run or tetherflow simulate)")
        if "time" not in ds.coords or ds["time"].size == 0:
            raise ParameterError("the file holds no time samples: it is not a complete result")
        missing = [n for n in ("tension", "x", "y") if n not in ds.data_vars]
        if missing:
            raise ParameterError(f"the file has no variable {missing[0]!r}: it is not a complete tetherflow result")
        try:
            traj = Trajectory.from_xarray(ds)
            bond = bond_from_dict(json.loads(ds.attrs["bond_json"])) if "bond_json" in ds.attrs else None
        except ParameterError:
            raise
        except (ValueError, KeyError, TypeError) as e:
            raise ParameterError(f"the file's attributes do not describe a run ({type(e).__name__}: {e})") from None
        if bond is not None and traj.bond is None and "survival" in traj.data:
            traj = dataclasses.replace(traj, bond=bond)
        band = None
        if "survival_band_json" in ds.attrs:
            missing = [v for v in BAND_VARIABLES if v not in traj.data]
            if missing:
                raise ParameterError(f"the file has a survival band but no variable {missing[0]!r}: it is damaged")
            try:
                band = SurvivalBand.from_dict(json.loads(ds.attrs["survival_band_json"]),
                                              traj.data["survival_lower"], traj.data["survival_upper"])
            except (ValueError, KeyError, TypeError) as e:
                raise ParameterError(f"the file's survival_band_json does not describe a band ({type(e).__name__}: "
                                     f"{e})") from None
        if any(v in traj.data for v in BAND_VARIABLES):
            traj = dataclasses.replace(traj, data={k: v for k, v in traj.data.items() if k not in BAND_VARIABLES})
        preset = ds.attrs.get("bond_preset")
        spec = ScenarioFile(
            scenario=traj.scenario,
            bond=bond,
            bond_preset=None if preset in (None, "none") else str(preset),
            bond_changes=tuple(json.loads(ds.attrs.get("bond_changes", "[]"))),
            bond_file=str(ds.attrs.get("bond_file", "")),
            variant=str(ds.attrs.get("variant", "full")),
            description=str(ds.attrs.get("description", "")),
            source=str(ds.attrs.get("scenario_file", "")),
            text=str(ds.attrs.get("scenario_toml", "")),
        )
        return cls(spec=spec, trajectory=traj, band=band, band_note=str(ds.attrs.get("survival_band_note", "")))

    @classmethod
    def from_netcdf(cls, path) -> Run:
        """Read a result written by :meth:`to_netcdf` (or by ``Trajectory.to_netcdf``: then without a bond)."""
        ds = read_netcdf(path, plain=True)  # (a plain trajectory file without xarray)
        try:
            return cls.from_xarray(ds)
        except ParameterError as e:
            raise ParameterError(f"result = {str(path)!r}: {e}") from None
