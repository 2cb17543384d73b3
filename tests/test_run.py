"""Results of runs (tetherflow.run): the netCDF and CSV round trip, the one force on the bond and the survival along
a trajectory, checksums and damaged files."""

from __future__ import annotations

import numpy as np
import pytest

import tetherflow as tf
from tetherflow import scenario_file as sf
from tetherflow._io import csv_units
from tetherflow.run import Run, run_file, survival_along
from tetherflow.validation import ParameterError

EXAMPLE = sf.example_text()


def test_run_round_trips_through_netcdf_and_csv(tmp_path):
    spec = sf.loads(EXAMPLE, source="case.toml")
    run = run_file(spec)
    traj = run.trajectory
    assert run.survival.shape == traj.t.shape and run.survival[0] == 1.0
    assert np.all(np.diff(run.survival) <= 0) and 0 < run.survival_at_end < 1
    expected = spec.bond.survival(traj.t, np.maximum(traj.tension, 0.0))
    np.testing.assert_allclose(run.survival, expected, rtol=0, atol=1e-15)

    run.to_netcdf(tmp_path / "case.nc")
    back = Run.from_netcdf(tmp_path / "case.nc")
    for name, arr in traj.data.items():
        assert np.array_equal(back.trajectory.data[name], arr), name
    assert np.array_equal(back.survival, run.survival)
    assert back.bond == spec.bond and back.spec.bond_preset == "fimh_mannose"
    assert back.trajectory.scenario == spec.scenario and back.spec.text == EXAMPLE and back.spec.source == "case.toml"

    import xarray as xr

    with xr.open_dataset(tmp_path / "case.nc", engine="h5netcdf") as ds:
        assert ds["survival"].attrs["units"] == "1" and ds["survival"].attrs["provenance"] == "synthetic"
        assert ds.attrs["survival_at_end"] == pytest.approx(run.survival_at_end, rel=0, abs=0)
        assert ds.attrs["bond_provenance"] == "synthetic" and ds.attrs["preset"] == "zakrisson2015"
        assert ds.attrs["tetherflow_version"] == tf.__version__
        assert ds.attrs["param.cell.radius_m"] == pytest.approx(1.5e-6)
        assert ds.attrs["param.bond.kbt_j"] == pytest.approx(4.11e-21)
        assert "[synthetic]" in ds.attrs["provenance_notes"]

    run.to_csv(tmp_path / "case.csv")
    lines = (tmp_path / "case.csv").read_text().splitlines()
    assert any("[synthetic]" in ln for ln in lines if ln.startswith("#"))
    header = next(ln for ln in lines if not ln.startswith("#"))
    with xr.open_dataset(tmp_path / "case.nc", engine="h5netcdf") as ds:  # the columns are named as in netCDF
        assert header.split(",") == ["time"] + [n for n in traj.data if n != "t"]
        assert set(header.split(",")) == set(ds.variables)
        netcdf_units = {n: ds[n].attrs["units"] for n in ds.variables}
    assert csv_units("\n".join(lines)) == netcdf_units  # the units line says the netCDF's units
    table = np.loadtxt(tmp_path / "case.csv", delimiter=",", comments="#", skiprows=len(lines) - len(traj.t))
    np.testing.assert_allclose(table[:, -1], run.survival, rtol=1e-9)


def test_csv_in_friendly_units(tmp_path):
    """--csv-units friendly: the same columns in ms, µm, µm/s and pN (1 N = 1e12 pN exactly), unitless ones as
    they are; the units line says so."""
    run = run_file(sf.loads(EXAMPLE, source="case.toml"))
    traj = run.trajectory
    run.to_csv(tmp_path / "si.csv")
    run.to_csv(tmp_path / "friendly.csv", units="friendly")
    text = (tmp_path / "friendly.csv").read_text(encoding="utf-8")
    units = csv_units(text)
    assert units["time"] == "ms" and units["x"] == "µm" and units["vx"] == "µm/s" and units["tension"] == "pN"
    assert units["survival"] == "1" and units["h"] == "1"
    n = len(traj.t)
    si = np.loadtxt(tmp_path / "si.csv", delimiter=",", comments="#", skiprows=len(
        (tmp_path / "si.csv").read_text().splitlines()) - n)
    fr = np.loadtxt(tmp_path / "friendly.csv", delimiter=",", comments="#", skiprows=len(text.splitlines()) - n,
                    encoding="utf-8")
    names = [ln for ln in text.splitlines() if not ln.startswith("#")][0].split(",")
    factor = {"ms": 1e3, "µm": 1e6, "µm/s": 1e6, "pN": 1e12, "1": 1.0}
    for j, name in enumerate(names):
        np.testing.assert_allclose(fr[:, j], si[:, j] * factor[units[name]], rtol=1e-9, atol=0, err_msg=name)
    np.testing.assert_allclose(fr[:, names.index("tension")], traj.tension * 1e12, rtol=1e-9)
    with pytest.raises(ParameterError, match="units = 'cgs' is not one of: si, friendly"):
        run.to_csv(tmp_path / "bad.csv", units="cgs")
    assert not (tmp_path / "bad.csv").exists()


def test_survival_clips_compression_and_repeated_times():
    spec = sf.loads(EXAMPLE)
    traj = tf.simulate(spec.scenario)
    traj.data["tension"] = traj.tension.copy()
    traj.data["tension"][:5] = -1e-9  # compression does not pull on the bond
    traj.data["t"] = traj.t.copy()
    traj.data["t"][-1] = traj.t[-2]  # a repeated time (last row at the stop height)
    s = survival_along(traj, spec.bond)
    np.testing.assert_array_equal(s[:5], spec.bond.survival(traj.t[:5], np.zeros(5)))
    assert s[-1] == s[-2] and np.all(np.isfinite(s)) and np.all(np.diff(s) <= 0)


