"""Sweeps (issue 6): the grid, a real Dask LocalCluster, the store, resume, failures, seeds, files and the CLI.

One 2-worker LocalCluster (processes, one thread each) serves the module. Every sweep result is compared bit for
bit (``np.array_equal``) with a plain loop over :func:`tetherflow.simulate`.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import signal
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

import tetherflow as tf
from tetherflow.bonds import BellBond, bond_preset
from tetherflow.cli import app
from tetherflow.sweep import STOCHASTIC, load_sweep_file, plan_sweep, sweep
from tetherflow.validation import ParameterError

runner = CliRunner()

BASE = tf.presets.scenario(radius="1.5 um", length="3 um", shear_rate="1000 1/s")
RATES = [300.0, 700.0, 1100.0, 1500.0, 1900.0, 2300.0]
AXES = {"shear_rate": [f"{s:g} 1/s" for s in RATES], "variant": ["full", "stokes"]}  # the names for people
KEEP = ("peak_tension", "survival_at_wall", "time_to_wall", "stop_reason", "end_time")
BOND = "papg_galabiose"


@pytest.fixture(scope="module")
def cluster():
    """2 worker processes, 1 thread each. One task at a time per worker (worker-saturation 1), so a worker that
    dies takes only its running batch with it, and a task is given up after 2 deaths (allowed-failures 1, default
    3) to keep the crashing-point test short; neither changes what the sweep does."""
    distributed = pytest.importorskip("distributed")
    import dask

    with dask.config.set({"distributed.scheduler.worker-saturation": 1.0,
                          "distributed.scheduler.allowed-failures": 1}):
        cl = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                      silence_logs=logging.ERROR)
    client = distributed.Client(cl)
    yield cl, client
    client.close()
    cl.close()


def serial_loop(rates=RATES, variants=("full", "stokes"), base=BASE, bond=BOND):
    """The reference: a bare loop over simulate(), same order as the sweep's dimensions."""
    b = bond_preset(bond)
    out = {k: np.empty((len(rates), len(variants)), dtype=object if k == "stop_reason" else float) for k in KEEP}
    for i, s in enumerate(rates):
        for j, v in enumerate(variants):
            traj = tf.simulate(base.replace(flow=tf.Flow(s)).with_variant(v), b)
            out["peak_tension"][i, j] = traj.peak()[1]
            out["survival_at_wall"][i, j] = traj.survival_at_wall
            out["time_to_wall"][i, j] = traj.end_time if traj.reached_wall else np.nan
            out["stop_reason"][i, j] = traj.stop_reason
            out["end_time"][i, j] = traj.end_time
    return out


@pytest.fixture(scope="module")
def reference():
    return serial_loop()


def assert_same(ds, ref):
    assert ds["peak_tension"].dims == ("shear_rate", "variant")
    assert ds["shear_rate"].values.tolist() == RATES and ds["shear_rate"].attrs["units"] == "1/s"
    for k, v in ref.items():
        got = ds[k].values
        if k == "stop_reason":
            assert got.tolist() == v.tolist()
        else:
            assert np.array_equal(got, v.astype(float), equal_nan=True), k  # bit for bit
    assert (ds["status"].values == "ok").all() and (ds["error"].values == "").all()


def stored_points(store: Path) -> np.ndarray:
    pts = [np.load(f)["point"] for f in sorted((store / "batches").glob("*.npz"))]
    return np.concatenate(pts) if pts else np.zeros(0, dtype=int)


# --- the grid ---------------------------------------------------------------------------------------------------


def test_axis_names_units_and_ranges():
    plan = plan_sweep(BASE, {
        "shear_rate": {"start": "100 1/s", "stop": "2.5 kHz", "num": 3},
        "cell.radius": ["1.5 um", "2 um"],
        "tether.length_m": {"start": "3 um", "stop": "4 um", "step": "0.5 um"},
        "forces.lift": [True, False],
        "numerics.steps_per_shear_time": [200, 400],
        "forces.variant": ["full"],
    }, bond=BOND)
    assert plan.dims == ("shear_rate", "radius", "tether_length", "lift", "steps_per_shear_time", "variant")
    assert plan.axes[0].values == (100.0, 1300.0, 2500.0) and plan.axes[0].units == "1/s"
    assert plan.axes[1].values == (1.5e-6, 2e-6) and plan.axes[1].units == "m"
    # the result's coordinates are in the display units: radius in um (1.5e-6 m * 1e6), shear rate in 1/s
    assert plan.axes[1].coord.tolist() == [1.5, 2.0] and plan.axes[1].coord_units == "um"
    assert plan.axes[0].coord.tolist() == [100.0, 1300.0, 2500.0] and plan.axes[0].coord_units == "1/s"
    assert plan.axes[2].values == pytest.approx((3e-6, 3.5e-6, 4e-6), rel=1e-15)
    assert plan.shape == (3, 2, 3, 2, 2, 1) and plan.size == 72
    assert plan.keep == ("peak_tension", "survival_at_wall", "time_to_wall", "stop_reason")
    log = plan_sweep(BASE, {"flow.shear_rate_1_s": {"start": 10, "stop": 1000, "num": 3, "log": True}})
    assert log.axes[0].values == pytest.approx((10.0, 100.0, 1000.0), rel=1e-14)
    assert "survival_at_wall" not in log.keep  # no bond: the bond quantities are left out of the default


@pytest.mark.parametrize("axes, keep, bond, match", [
    ({"density": [1000.0]}, None, None, "ambiguous"),
    ({"flow.speed": [1.0]}, None, None, "not a scenario parameter"),
    ({"radius": ["1.5 s"]}, None, None, "wrong dimension"),
    ({"radius": "1 um"}, None, None, "not a list"),
    ({"radius": []}, None, None, "no values"),
    ({"radius": ["1 um", "1 um"]}, None, None, "repeats a value"),
    ({"radius": ["1 um"], "cell.radius_m": [2e-6]}, None, None, "repeats"),
    ({"radius": [1.5]}, None, None, r"radius\[0\] = 1.5 has no unit: .* '1.5 um', or name the axis 'cell.radius_m'"),
    ({"shear_rate": {"start": 100, "stop": 200, "num": 2}}, None, None, "has no unit"),
    ({"tether.stiffness": ["200 pN/um"]}, None, None, "'stiffness': a stiff tether has no stiffness_n_per_m"),
    ({"tether_radius": ["1 um"]}, None, None, r"not a scenario parameter: use one of: .*radius \(um\), rod_rise"),
    ({"variant": ["fast"]}, None, None, "not one of"),
    ({"bond": ["velcro"]}, None, None, "not one of"),
    ({"radius": {"start": 1, "stop": 2}}, None, None, "not a range"),
    ({"cell.radius_m": [1e-6]}, ("peak",), None, "not one of"),
    ({"radius_m": [1e-6]}, ("survival_at_wall",), None, "needs a bond"),
])
def test_bad_plans_raise_naming_the_problem(axes, keep, bond, match):
    with pytest.raises(ParameterError, match=match):
        plan_sweep(BASE, axes, keep, bond)


def test_serial_sweep_equals_a_bare_loop(reference):
    ds = sweep(BASE, AXES, KEEP, BOND, parallel=False, batch_size=5)
    assert_same(ds, reference)
    assert ds.attrs["points_computed"] == 12 and ds.attrs["points_failed"] == 0
    assert ds["shear_rate"].attrs["units"] == "1/s" and ds["peak_tension"].attrs["units"] == "N"
    assert ds["shear_rate"].attrs["parameter"] == "flow.shear_rate_1_s"
    assert tf.Scenario.from_dict(json.loads(ds.attrs["base_scenario_json"])) == BASE
    assert ds.attrs["tetherflow_version"] == tf.__version__


def test_bond_and_tether_kind_axes():
    ds = sweep(BASE, {"bond": ["papg_galabiose", "fimh_mannose"], "tether_kind": ["stiff", "hookean"]},
               ("survival_at_wall", "peak_tension"), parallel=False)
    assert ds["bond"].values.tolist() == ["papg_galabiose", "fimh_mannose"]
    for bname in ("papg_galabiose", "fimh_mannose"):
        for kind, teth in (("stiff", tf.Stiff(3e-6)), ("hookean", tf.Hookean(3e-6))):
            traj = tf.simulate(BASE.replace(tether=teth), bond_preset(bname))
            # the survival carried along every step equals the survival along the recorded history (every step
            # is recorded here) to round-off
            s = bond_preset(bname).survival(traj.t, np.maximum(traj.tension, 0))[-1]
            got = ds["survival_at_wall"].sel(bond=bname, tether_kind=kind).item()
            assert got == traj.survival_at_wall
            assert got == pytest.approx(s, rel=1e-10, abs=1e-300)


def test_trajectory_is_kept_padded():
    ds = sweep(BASE, {"shear_rate_1_s": [500.0, 2000.0]}, ("trajectory", "peak_tension"), parallel=False)
    for s in (500.0, 2000.0):
        traj = tf.simulate(BASE.replace(flow=tf.Flow(s)))
        pt = ds.sel(shear_rate=s)
        n = int(pt["trajectory_length"])
        assert n == traj.t.size
        assert np.array_equal(pt["trajectory_time"].values[:n], traj.t)
        assert np.array_equal(pt["trajectory_tension"].values[:n], traj.tension)
        assert np.isnan(pt["trajectory_tension"].values[n:]).all()
    assert ds["trajectory_tension"].dims == ("shear_rate", "sample")


def test_stochastic_quantities_follow_the_per_point_seed():
    axes = {"flow.shear_rate_1_s": [300.0, 700.0, 1100.0], "variant": ["full", "stokes"]}
    keep = ("survival_sampled", "rupture_time")
    a = sweep(BASE, axes, keep, BOND, parallel=False, batch_size=1, seed=7, n_samples=200)
    b = sweep(BASE, axes, keep, BOND, parallel=False, batch_size=4, seed=7, n_samples=200)
    c = sweep(BASE, axes, keep, BOND, parallel=False, seed=8, n_samples=200)
    for k in keep:
        assert np.array_equal(a[k].values, b[k].values)
    assert not np.array_equal(a["rupture_time"].values, c["rupture_time"].values)
    # the documented rule: default_rng(SeedSequence(seed, spawn_key=(flat index, position in STOCHASTIC)))
    traj = tf.simulate(BASE.replace(flow=tf.Flow(700.0)).with_variant("stokes"))  # flat index 1 * 2 + 1 = 3
    rng = np.random.default_rng(np.random.SeedSequence(7, spawn_key=(3, STOCHASTIC.index("rupture_time"))))
    t1 = bond_preset(BOND).sample_rupture_times(traj.t, np.maximum(traj.tension, 0), 1, seed=rng)[0]
    assert a["rupture_time"].values[1, 1] == t1


def test_failing_point_is_recorded_and_the_rest_finish():
    # r = 1.5 um stops at 1.8 um: L = 0.5 um measured to the centre starts inside the stop height (each value
    # alone is valid, so only this combination fails, at its point)
    axes = {"tether.length": ["0.5 um", "3 um"], "tether.length_to": ["surface", "centre"]}
    ds = sweep(BASE, axes, ("peak_tension", "stop_reason"), parallel=False)
    status, err = ds["status"].values, ds["error"].values
    assert status.tolist() == [["ok", "error"], ["ok", "ok"]]
    assert err[0, 1].startswith("ParameterError: tether.length_m = 5e-07 m puts the start height")
    assert np.isnan(ds["peak_tension"].values[0, 1]) and ds["stop_reason"].values[0, 1] == ""
    for j, to in enumerate(("surface", "centre")):
        traj = tf.simulate(BASE.replace(tether=tf.Stiff(3e-6, length_to=to)))
        assert ds["peak_tension"].values[1, j] == traj.peak()[1]
    assert ds.attrs["points_failed"] == 1


def test_a_bad_axis_value_is_refused_before_any_point_runs():
    with pytest.raises(ParameterError, match=r"axis 'shear_rate' value -5 1/s: flow.shear_rate_1_s = -5"):
        plan_sweep(BASE, {"flow.shear_rate_1_s": [100.0, -5.0]})
    with pytest.raises(ParameterError, match=r"axis 'tether_length' value 0.2 um: .* inside the stop height"):
        plan_sweep(BASE, {"tether.length": ["0.2 um", "3 um"]})
    with pytest.raises(ParameterError, match=r"value 1e\+07: numerics: this run could take .* numerics.max_steps"):
        plan_sweep(BASE, {"numerics.max_shear_times": [60.0, 1e7]})


# --- store, resume and output files --------------------------------------------------------------------------------


def test_output_netcdf_is_written_and_the_implicit_store_removed(tmp_path, reference):
    out = tmp_path / "grid.nc"
    ds = sweep(BASE, AXES, KEEP, BOND, parallel=False, output=out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["grid.nc"]  # no .parts, no temporary files
    with xr.open_dataset(out, engine="h5netcdf") as back:
        back.load()
    assert_same(back, reference)
    assert back.attrs["spec_sha256"] == ds.attrs["spec_sha256"]
    assert back["shear_rate"].attrs["units"] == "1/s"


def test_output_zarr(tmp_path, reference):
    pytest.importorskip("zarr")
    out = tmp_path / "grid.zarr"
    sweep(BASE, AXES, KEEP, BOND, parallel=False, output=out)
    back = xr.open_zarr(out, consolidated=False).load()
    assert_same(back, reference)


def test_lost_batches_are_recomputed_and_only_they(tmp_path, reference):
    store = tmp_path / "store"
    sweep(BASE, AXES, KEEP, BOND, parallel=False, store=store, batch_size=2)
    files = sorted((store / "batches").glob("*.npz"))
    assert len(files) == 6 and (store / "manifest.json").exists()
    lost = sum(np.load(f)["point"].size for f in files[1:3])
    for f in files[1:3]:  # a crash that lost two batches
        f.unlink()
    ds = sweep(BASE, AXES, KEEP, BOND, parallel=False, store=store, resume=True)
    assert ds.attrs["points_computed"] == lost == 4 and ds.attrs["points_from_store"] == 8
    assert_same(ds, reference)
    again = sweep(BASE, AXES, KEEP, BOND, parallel=False, store=store, resume=True)
    assert again.attrs["points_computed"] == 0
    assert_same(again, reference)
    with pytest.raises(ParameterError, match="resume"):  # no silent overwrite of finished work
        sweep(BASE, AXES, KEEP, BOND, parallel=False, store=store)
    with pytest.raises(ParameterError, match="different sweep"):
        sweep(BASE, {**AXES, "variant": ["full"]}, KEEP, BOND, parallel=False, store=store, resume=True)


# --- on the cluster ----------------------------------------------------------------------------------------------


def test_cluster_sweep_equals_a_bare_loop(cluster, reference):
    _, client = cluster
    ds = sweep(BASE, AXES, KEEP, BOND, client=client, batch_size=2)
    assert_same(ds, reference)
    assert ds.attrs["points_computed"] == 12 and ds.attrs["executor"].startswith("dask client")


def test_scheduler_address_and_seeds_match_serial(cluster):
    cl, _ = cluster
    keep = ("survival_sampled", "rupture_time", "peak_tension")
    on_cluster = sweep(BASE, AXES, keep, BOND, scheduler=cl.scheduler_address, batch_size=1, n_samples=100)
    serial = sweep(BASE, AXES, keep, BOND, parallel=False, batch_size=12, n_samples=100)
    for k in keep:
        assert np.array_equal(on_cluster[k].values, serial[k].values)
    assert on_cluster.attrs["executor"] == f"dask scheduler {cl.scheduler_address}"


def test_cluster_failing_point_does_not_stop_the_others(cluster):
    _, client = cluster
    axes = {"tether.length": ["0.5 um", "3 um", "5 um"], "tether.length_to": ["surface", "centre"]}
    ds = sweep(BASE, axes, ("peak_tension",), client=client, batch_size=4)
    assert (ds["status"].values == "ok").sum() == 5
    assert ds["error"].values[0, 1].startswith("ParameterError")
    assert np.isfinite(ds["peak_tension"].values[1:]).all()


def test_killing_a_worker_mid_sweep_still_completes(cluster):
    cl, client = cluster
    client.wait_for_workers(2, timeout=60)
    slow = BASE.replace(numerics=tf.Numerics(steps_per_shear_time=8000))  # ~40 ms a point: batches in flight
    rates = [300.0, 500.0, 700.0, 900.0, 1100.0, 1300.0, 1500.0, 1700.0, 1900.0, 2100.0, 2300.0, 2500.0]
    killed = {}

    def kill_once(done, total):
        if killed:
            return
        busy = {w: ts for w, ts in client.processing().items() if ts}
        victim = sorted(busy)[0]
        (nanny,) = [n for n in cl.workers.values() if n.worker_address == victim]
        killed["addr"], killed["tasks"] = victim, len(busy[victim])
        os.kill(nanny.process.pid, signal.SIGKILL)  # the worker process dies at once, its batch unfinished

    ds = sweep(slow, {"flow.shear_rate_1_s": rates, "variant": ["full", "stokes"]}, KEEP, BOND, client=client,
               batch_size=3, on_batch=kill_once)
    assert killed["tasks"] >= 1  # the worker died with work in flight
    assert ds.attrs["points_computed"] == 24 and (ds["status"].values == "ok").all()
    assert_same(ds, serial_loop(rates, base=slow))
    client.wait_for_workers(2, timeout=60)  # the nanny restarted it, under a new address
    assert killed["addr"] not in client.nthreads()


@dataclasses.dataclass(frozen=True)
class CrashingBond(BellBond):
    """A slip bond whose sampled rupture kills the worker process above a force: a point that takes its worker
    down."""

    crash_above_n: float = 1.0

    def sample_rupture_times(self, t_s, force_n, *args, **kwargs):
        if np.max(force_n) > self.crash_above_n:
            os._exit(1)
        # (no super(): the class is pickled by value)
        return BellBond.sample_rupture_times(self, t_s, force_n, *args, **kwargs)


CrashingBond.__module__ = "__main__"  # so that it is pickled by value: the worker processes cannot import tests


def test_a_point_that_kills_its_worker_is_isolated_recorded_and_retried_on_resume(cluster, tmp_path, reference):
    _, client = cluster
    client.wait_for_workers(2, timeout=60)
    top = tf.simulate(BASE.replace(flow=tf.Flow(RATES[-1]))).peak()[1]  # only (2300 1/s, full) reaches it
    papg = {k: v for k, v in bond_preset(BOND).to_dict().items() if k != "kind"}
    bond = CrashingBond(**papg, crash_above_n=0.99 * top)
    store = tmp_path / "store"
    ds = sweep(BASE, AXES, KEEP + ("rupture_time",), bond, client=client, batch_size=4, store=store)
    status = ds["status"].values
    assert status[-1, 0] == "killed" and ds["error"].values[-1, 0].startswith("KilledWorker")
    ok = status == "ok"
    assert ok.sum() == 11  # its batch was split and the three others in it finished
    for k in ("peak_tension", "survival_at_wall", "end_time"):
        assert np.array_equal(ds[k].values[ok], reference[k].astype(float)[ok])
    client.wait_for_workers(2, timeout=60)
    again = sweep(BASE, AXES, KEEP + ("rupture_time",), bond, client=client, batch_size=4, store=store, resume=True)
    assert again.attrs["points_computed"] == 1 and again["status"].values[-1, 0] == "killed"
    client.wait_for_workers(2, timeout=60)


def test_interrupted_sweep_resumes_computing_only_the_missing_points(cluster, tmp_path, reference):
    _, client = cluster
    store = tmp_path / "store"

    def interrupt(done, total):
        if done >= 4:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep(BASE, AXES, KEEP, BOND, client=client, store=store, batch_size=2, on_batch=interrupt)
    stored = np.unique(stored_points(store))
    assert 4 <= stored.size < 12
    ds = sweep(BASE, AXES, KEEP, BOND, client=client, store=store, resume=True, batch_size=2)
    assert ds.attrs["points_computed"] == 12 - stored.size and ds.attrs["points_from_store"] == stored.size
    assert_same(ds, reference)


# --- sweep files and the CLI -------------------------------------------------------------------------------------

BASE_TOML = """
[base]
preset = "zakrisson2015"
[base.cell]
radius = "1.5 um"
[base.flow]
shear_rate = "1000 1/s"
[base.tether]
kind = "stiff"
length = "3 um"
"""

SWEEP_TOML = """
keep = ["peak_tension", "survival_at_wall", "time_to_wall", "stop_reason", "end_time"]
""" + BASE_TOML + """
[base.bond]
preset = "papg_galabiose"

[axes]
"flow.shear_rate" = {start = "300 1/s", stop = "2300 1/s", num = 6}
variant = ["full", "stokes"]
"""


def test_sweep_file_gives_the_same_sweep(tmp_path):
    f = tmp_path / "grid.toml"
    f.write_text(SWEEP_TOML)
    kw = load_sweep_file(f)
    assert kw["base"] == BASE and kw["bond"] == bond_preset(BOND)
    assert plan_sweep(kw["base"], kw["axes"], kw["keep"], kw["bond"]).axes[0].values == tuple(RATES)


def test_cli_sweep_on_the_cluster_and_resume(cluster, tmp_path, monkeypatch, reference):
    cl, client = cluster
    monkeypatch.chdir(tmp_path)
    Path("grid.toml").write_text(SWEEP_TOML)
    kw = load_sweep_file("grid.toml")

    def interrupt(done, total):
        if done >= 4:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):  # an earlier run of the same file, interrupted
        sweep(**kw, client=client, store="out.nc.parts", batch_size=2, on_batch=interrupt)
    res = runner.invoke(app, ["sweep", "grid.toml", "-o", "out.nc", "--scheduler", cl.scheduler_address, "--json"])
    assert res.exit_code == 2 and "--resume" in res.stderr  # refuses to overwrite the stored batches
    res = runner.invoke(app, ["sweep", "grid.toml", "-o", "out.nc", "--scheduler", cl.scheduler_address, "--json",
                              "--resume"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert summary["points_total"] == 12 and summary["points_failed"] == 0
    assert summary["points_from_store"] >= 4 and summary["points_computed"] == 12 - summary["points_from_store"]
    assert summary["dims"] == {"shear_rate": 6, "variant": 2}
    assert sorted(os.listdir()) == ["grid.toml", "out.nc"]
    with xr.open_dataset("out.nc", engine="h5netcdf") as ds:
        assert_same(ds.load(), reference)


AXES_TOML = "[axes]\nradius = ['2 um']\n"


@pytest.mark.parametrize("toml, args, match", [
    (None, [], "does not exist"),
    ("[axes\nradius = 1", [], "not valid TOML"),
    (AXES_TOML, [], "[base] table"),
    (BASE_TOML, [], "[axes] table"),
    (BASE_TOML + "[axes]\nspeed = ['1 m/s']\n", [], "not a scenario parameter"),
    (BASE_TOML + "[axes]\nradius = [1.5]\n", [], "has no unit"),
    (BASE_TOML + "[axes]\nradius = {start = '1 um', stop = '2 s', num = 3}\n", [], "wrong dimension"),
    ("keep = ['peak']\n" + BASE_TOML + AXES_TOML, [], "keep"),
    ("keep = ['survival_at_wall']\n" + BASE_TOML + AXES_TOML, [], "needs a bond"),
    ("colour = 'red'\n" + BASE_TOML + AXES_TOML, [], "colour"),
    (BASE_TOML.replace("[base.cell]", "colour = 'red'\n[base.cell]") + AXES_TOML, [], "[base] colour"),
    (BASE_TOML + AXES_TOML, ["-o", "no/such/out.nc"], "does not exist"),
    (BASE_TOML + AXES_TOML, ["-o", "out.csv"], "does not end in"),
    (BASE_TOML + AXES_TOML, ["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "--workers"),
])
def test_cli_bad_input_one_line_exit_2_no_output(tmp_path, monkeypatch, toml, args, match):
    monkeypatch.chdir(tmp_path)
    if toml is not None:
        Path("grid.toml").write_text(toml)
    res = runner.invoke(app, ["sweep", "grid.toml", "--serial", *args] if "--workers" not in args
                        else ["sweep", "grid.toml", *args])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and match in lines[0], lines
    assert "Traceback" not in res.output
    assert sorted(os.listdir()) == (["grid.toml"] if toml is not None else [])


def test_cli_serial_text_output_reports_failed_points(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    toml = SWEEP_TOML.replace("num = 6", "num = 2").replace(
        'variant = ["full", "stokes"]', '"tether.length" = ["0.5 um", "3 um"]\n"tether.length_to" = ["centre"]')
    assert '"tether.length" = ["0.5 um", "3 um"]' in toml
    Path("grid.toml").write_text(toml)
    res = runner.invoke(app, ["sweep", "grid.toml", "--serial"])
    assert res.exit_code == 0, res.output
    assert ("wrote grid.nc: 4 points over shear_rate (2) x tether_length (2) x length_to (1); "
            "4 computed") in res.stdout
    assert "2 failed" in res.stdout and res.stderr.count("warning: point") == 2
    assert "tether.length_m = 5e-07" in res.stderr
    with xr.open_dataset("grid.nc", engine="h5netcdf") as ds:
        assert ds["status"].values.tolist() == [[["error"], ["ok"]], [["error"], ["ok"]]]
