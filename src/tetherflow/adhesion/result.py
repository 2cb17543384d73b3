"""What a many-bond run returns: :class:`AdhesionResult`, the trajectory, the bond events and the bond table, with
its status, validity warnings and provenance; to and from xarray / netCDF (atomic writes)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from .. import constants as C
from .._io import NetcdfResult, param_attrs, sealed
from .._util import plain
from .._version import __version__
from ..result import check_data, read_netcdf
from ..scenario import Scenario, flatten
from . import defaults as D
from . import layout as L

#: Units and descriptions of the trajectory columns (SI; angle and omega in the rolling sense).
SERIES = {
    "t": ("s", "time"),
    "x": ("m", "centre position along the flow"),
    "y": ("m", "centre height above the wall"),
    "angle": ("rad", "rotation angle about the spanwise axis, + in the rolling sense (top downstream)"),
    "vx": ("m/s", "translational velocity along the flow"),
    "vy": ("m/s", "translational velocity normal to the wall"),
    "omega": ("rad/s", "angular velocity, + in the rolling sense"),
    "n_bonds": ("1", "number of bonds"),
    "gap": ("m", "gap between the cell's lowest point and the wall"),
    "bond_fx": ("N", "sum of the bond forces on the cell, along the flow"),
    "bond_fy": ("N", "sum of the bond forces on the cell, normal (+ away from the wall)"),
    "bond_torque": ("N m", "sum of the bond torques about the centre, + in the rolling sense"),
    "max_tension": ("N", "largest bond tension"),
    "shear_rate": ("1/s", "wall shear rate"),
    "hazard_sum": ("1", "sum over the present bonds of their cumulative hazard in their current state (with one "
                   "bond and rupture off: -ln survival)"),
    "lift_y": ("N", "lift force (Cherukat-McLaughlin), + away from the wall"),
    "basset_x": ("N", "Basset history force along the flow"),
    "state": ("1", "0 free (no bond), 1 bound and moving, 2 bound and paused (velocity < pause_fraction x free)"),
}
#: Units and descriptions of the bond table.
BOND_COLUMNS = {
    "serial": ("1", "bond number, in order of formation"),
    "receptor": ("1", "index of the receptor site (row of receptor_positions)"),
    "t_formed": ("s", "time of formation (0 for a bond present at the start)"),
    "t_ruptured": ("s", "time of rupture (NaN if still bound at the end: a censored lifetime)"),
    "ligand_x": ("m", "ligand position along the flow"),
    "ligand_z": ("m", "ligand position across the flow"),
    "cell_x_formed": ("m", "centre position x at formation"),
    "cell_x_ruptured": ("m", "centre position x at rupture"),
    "force_ruptured": ("N", "force on the bond when it broke"),
    "state_formed": ("1", "bound state the bond started in"),
}
STATUSES = ("ok", "invalid")
#: Status codes of a run stopped because it left a model's range grossly (the reason comes from its diagnostics).
_STOPPED_INVALID = (L.ST_REYNOLDS, L.ST_LIFT, L.ST_THINGAP)
STOP_REASONS = {L.ST_DONE: "time_limit", L.ST_HEIGHT: "stop_height", L.ST_UNBOUND: "unbound"}

_INVALID = {
    L.ST_GAP: "gap: the gap closed at the smallest step (the repulsion cannot hold the cell; use a repulsion, or a "
              "larger numerics.min_step_s)",
    L.ST_NONFINITE: "non_finite: the integration produced non-finite values; the numbers of this run are not usable",
    L.ST_STEPLIMIT: "steps: the run reached numerics.max_steps before its end",
    L.ST_BONDCAP: "bonds: more simultaneous bonds than the bond table holds",
    L.ST_TILES: "ligands: a wall tile held more ligands than the cache can (a Poisson tail beyond 1e-12): the wall "
                "would be biased",
}


def _bond_table(ev: np.ndarray, start_bonds, rorig_of_start) -> dict:
    """The per-bond table from the event log (formation and rupture rows; switches are left in the event log)."""
    serial = {}
    rows = []
    for n, (ri, gx, gz) in enumerate(start_bonds):
        serial[n] = len(rows)
        rows.append([n, ri, 0.0, math.nan, gx, gz, math.nan, math.nan, math.nan, math.nan])
    for e in ev:
        typ, t, s = int(e[0]), e[1], int(e[2])
        if typ == L.EV_FORM:
            serial[s] = len(rows)
            rows.append([s, e[3], t, math.nan, e[4], e[5], e[6], math.nan, math.nan, e[8]])
        elif typ == L.EV_RUPT and s in serial:
            r = rows[serial[s]]
            r[3], r[7], r[8] = t, e[6], e[7]
    arr = np.array(rows, dtype=float).reshape(-1, len(BOND_COLUMNS))
    return {name: arr[:, j].copy() for j, name in enumerate(BOND_COLUMNS)}


@dataclass
class AdhesionResult(NetcdfResult):
    """The outcome of one many-bond run (the analogue of :class:`tetherflow.Trajectory`).

    data : trajectory columns (:data:`SERIES`), sampled every ``numerics.sample_interval_s`` plus the final state.
    events : the event log, columns of :data:`tetherflow.adhesion.layout.EVENT_COLUMNS` (type 0 formation,
        1 rupture, 2 switch of bound state), in time order.
    bonds : one row per bond (:data:`BOND_COLUMNS`).
    receptor_positions : body-frame sites (count, 3), m.
    status : "ok" or "invalid" (then ``invalid`` says why and the summary numbers are NaN); ``warnings``: a
        model's range left a little, or inputs tagged recalled / synthetic.
    """

    data: dict
    events: dict
    bonds: dict
    scenario: Scenario
    spec: object
    seed: int
    stop_reason: str
    status: str = "ok"
    invalid: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    info: dict = field(default_factory=dict)
    receptor_positions: np.ndarray | None = None
    version: str = __version__
    _summary: dict | None = None

    @classmethod
    def build(cls, *, data, events, scenario, spec, seed, status_code, info, final_bonds, receptor_positions):
        d = {name: np.ascontiguousarray(data[:, j]) for j, name in enumerate(L.ROW_COLUMNS)}
        d["n_bonds"] = d["n_bonds"].astype(np.int64)
        ev = {name: np.ascontiguousarray(events[:, j]) for j, name in enumerate(L.EVENT_COLUMNS)}
        bonds = _bond_table(events, spec.start.bonds, None)
        invalid = []
        if status_code in _INVALID:
            invalid.append(_INVALID[status_code])
        t_end = float(data[-1, 0]) if data.shape[0] else 0.0
        bad = [k for k in ("x", "y", "angle", "vx", "vy", "omega") if not np.isfinite(d[k]).all()]
        if bad and not invalid:
            invalid.append(f"non_finite: the trajectory has non-finite values ({', '.join(bad)})")
        dg = info.get("diagnostics", {})
        re = dg.get("max_reynolds", 0.0)
        if not re <= C.REYNOLDS_INVALID:
            invalid.append(f"reynolds: the particle Reynolds number reaches {re:.3g}, more than "
                           f"{C.REYNOLDS_INVALID:g} (ten times the range of the additive low-Re force model)")
        lr = dg.get("max_lift_ratio", 0.0)
        if scenario.forces.lift and not lr <= C.LIFT_INVALID_RATIO:
            invalid.append(f"lift: y / min(nu/|w|, sqrt(nu/S)) reaches {lr:.3g}, more than {C.LIFT_INVALID_RATIO:g}")
        mg = dg.get("min_gap_m", math.inf)
        if mg < D.GAP_INVALID_M:
            invalid.append(f"gap: the gap falls to {mg:.3g} m, below {D.GAP_INVALID_M:g} m: far outside continuum "
                           "hydrodynamics (give the cell a repulsion)")
        warnings = []
        if C.REYNOLDS_WARN < re <= C.REYNOLDS_INVALID:
            warnings.append(f"reynolds: the particle Reynolds number reaches {re:.3g}, above {C.REYNOLDS_WARN:g}")
        if scenario.forces.lift and C.LIFT_VALIDITY_RATIO < lr <= C.LIFT_INVALID_RATIO:
            warnings.append(f"lift: y / min(nu/|w|, sqrt(nu/S)) reaches {lr:.3g}, above 1: the Cherukat-McLaughlin "
                            "lift is outside its range")
        if scenario.forces.lift and spec.motion == "free" and spec.receptors.count > 0:
            warnings.append("lift: the Cherukat-McLaughlin lift is for a non-rotating sphere; a rolling cell rotates "
                            "(its lift is taken on the slip at the centre, an approximation)")
        if D.GAP_INVALID_M <= mg < D.GAP_WARN_M:
            warnings.append(f"gap: the gap falls to {mg:.3g} m, below {D.GAP_WARN_M:g} m, where continuum "
                            "lubrication is outside its range")
        if status_code in _STOPPED_INVALID:
            invalid.append(f"stopped: stepping stopped at t = {t_end:.4g} s, when the run left the model's range "
                           "(the reason above)")
        if dg.get("pilus_solver_failures", 0):
            warnings.append(f"pilus: the uncoiling solve did not converge in {dg['pilus_solver_failures']} steps")
        tag = getattr(spec.kinetics.bond, "provenance", "user")
        if tag in ("recalled", "synthetic"):
            warnings.append(f"bond: the bond {spec.kinetics.bond.name!r} has [{tag}] parameters")
        if spec.linker.kind == "helix":
            warnings.append("pilus: the type 1 pilus' dx_AB is [recalled] and its series (region I) stiffness is a "
                            "stand-in (P pili's EA / L)")
        if spec.linker.kind != "spring" and spec.kinetics.formation:
            warnings.append(f"linker: the capture width of a one-sided linker ({spec.linker.capture_width_m:g} m) is "
                            "[synthetic], a numerical choice")
        stop = STOP_REASONS.get(status_code, "failed")
        res = cls(data=d, events=ev, bonds=bonds, scenario=scenario, spec=spec, seed=int(seed), stop_reason=stop,
                  status="invalid" if invalid else "ok", invalid=invalid, warnings=warnings, info=info,
                  receptor_positions=receptor_positions)
        res.info["final_bonds"] = {k: np.asarray(v).tolist() for k, v in final_bonds.items()}
        from .outcomes import sample_states

        res.data["state"] = sample_states(res)
        return res

    # --- access ------------------------------------------------------------------------------------------------
    def __getitem__(self, name):
        return self.data[name]

    @property
    def t(self) -> np.ndarray:
        return self.data["t"]

    @property
    def is_valid(self) -> bool:
        return self.status == "ok"

    def summary(self) -> dict:
        """The scalar summary quantities (:func:`tetherflow.adhesion.outcomes.summarize`), NaN if invalid."""
        if self._summary is None:
            from .outcomes import summarize

            self._summary = summarize(self)
        return self._summary

    @property
    def outcome(self) -> str:
        return self.summary()["outcome"]

    def __repr__(self):
        s = self.summary()
        return (f"AdhesionResult(outcome={s['outcome']!r}, t_end={self.t[-1]:.4g} s, mean_velocity="
                f"{s['mean_velocity_m_s'] * 1e6:.4g} um/s, mean_bonds={s['mean_bonds']:.3g}, status={self.status!r}, "
                f"warnings={len(self.warnings)})")

    # --- xarray / netCDF ---------------------------------------------------------------------------------------
    def attrs(self) -> dict:
        """Provenance: version, seed, status, warnings, the scenario and the spec (JSON and flat), the summary."""
        attrs = {
            "title": "tetherflow many-bond adhesive dynamics",
            "tetherflow_version": self.version,
            "seed": int(self.seed),
            "stop_reason": self.stop_reason,
            "status": self.status,
            "invalid": json.dumps(list(self.invalid)),
            "warnings": json.dumps(list(self.warnings)),
            "scenario_json": json.dumps(plain(self.scenario.to_dict())),
            "adhesion_json": json.dumps(self.spec.to_dict()),
            "info_json": json.dumps(plain(self.info)),
            "summary_json": json.dumps(plain(self.summary())),
        }
        attrs.update(param_attrs(flatten({"scenario": self.scenario.to_dict(), "adhesion": self.spec.to_dict()}),
                                 containers_as_json=True))
        return attrs

    def netcdf_parts(self) -> tuple[dict, dict, dict]:
        """What the file (and :meth:`~tetherflow._io.NetcdfResult.to_xarray`'s Dataset) holds: the trajectory on
        ``time``, the event log on ``event``, the bond table on ``bond``, the receptor sites on ``receptor``; units
        on every variable; provenance attributes (as :meth:`tetherflow.result.Trajectory.netcdf_parts`)."""
        coords = {"time": ("time", np.asarray(self.t), {"units": "s", "long_name": "time"})}
        dv = {}
        for name, arr in self.data.items():
            if name == "t":
                continue
            u, desc = SERIES.get(name, ("", name))
            dv[name] = ("time", np.asarray(arr), {"units": u, "long_name": desc})
        for name, arr in self.events.items():
            dv[f"event_{name}"] = ("event", np.asarray(arr), {"long_name": f"event log: {name}"})
        for name, arr in self.bonds.items():
            u, desc = BOND_COLUMNS[name]
            dv[f"bond_{name}"] = ("bond", np.asarray(arr), {"units": u, "long_name": desc})
        if self.receptor_positions is not None:
            dv["receptor_position"] = (("receptor", "xyz"), np.asarray(self.receptor_positions),
                                       {"units": "m", "long_name": "body-frame receptor sites"})
        return sealed(dv, coords, self.attrs())

    def to_csv(self, path, *, units: str = "si"):
        """The trajectory columns (:data:`SERIES`) as CSV, named as in the netCDF file (``time``, ``x``, ...) with a
        ``#`` line of their units, in SI or ``units="friendly"`` ones (ms, µm, µm/s, pN, as a single-tether CSV:
        :data:`tetherflow.units.FRIENDLY_UNITS`); seed, status, outcome and warnings in ``#`` lines above (the bond
        table and the events are in the netCDF file only). Written atomically."""
        from .._io import csv_text, write_text
        from ..units import output_columns

        s = self.summary()
        head = [f"tetherflow {self.version} many-bond adhesive dynamics; seed {self.seed}; stop {self.stop_reason}; "
                f"status {self.status}; outcome {s['outcome']}"]
        head += [f"warning: {w}" for w in self.warnings] + [f"invalid: {w}" for w in self.invalid]
        cols, unit_of = output_columns(self.data, {n: SERIES.get(n, ("", ""))[0] for n in self.data}, units)
        return write_text(path, csv_text(cols, unit_of, head + [f"units: {units}"]))

    @classmethod
    def from_xarray(cls, ds) -> AdhesionResult:
        from .spec import AdhesionSpec

        check_data(ds)
        data = {"t": np.asarray(ds["time"].values)}
        events, bonds = {}, {}
        for name in ds.data_vars:
            v = np.asarray(ds[name].values)
            if name.startswith("event_"):
                events[name[6:]] = v
            elif name.startswith("bond_"):
                bonds[name[5:]] = v
            elif name != "receptor_position":
                data[name] = v
        res = cls(data=data, events=events, bonds=bonds,
                  scenario=Scenario.from_dict(json.loads(ds.attrs["scenario_json"])),
                  spec=AdhesionSpec.from_dict(json.loads(ds.attrs["adhesion_json"])), seed=int(ds.attrs["seed"]),
                  stop_reason=ds.attrs.get("stop_reason", ""), status=ds.attrs.get("status", "ok"),
                  invalid=json.loads(ds.attrs.get("invalid", "[]")),
                  warnings=json.loads(ds.attrs.get("warnings", "[]")),
                  info=json.loads(ds.attrs.get("info_json", "{}")),
                  receptor_positions=np.asarray(ds["receptor_position"].values) if "receptor_position" in ds else None,
                  version=ds.attrs.get("tetherflow_version", ""))
        res._summary = json.loads(ds.attrs["summary_json"]) if "summary_json" in ds.attrs else None
        return res

    @classmethod
    def from_netcdf(cls, path) -> AdhesionResult:
        return cls.from_xarray(read_netcdf(path))
