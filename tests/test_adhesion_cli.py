"""Many-bond runs from files (tetherflow.adhesion wired in): [adhesion] in scenario files, `tetherflow run` ->
netCDF -> `info` -> `plot`, one-line errors with exit code 2 and no file, and a rolling state diagram from
`tetherflow sweep` on a sweep file whose extremes are the outcomes physics predicts."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from tetherflow import adhesion as ad
from tetherflow import scenario_file
from tetherflow.cli import app
from tetherflow.sweep import plan_sweep
from tetherflow.sweep.adhesion import adhesion_param, point_case
from tetherflow.sweep.axes import resolve_axis
from tetherflow.validation import ParameterError

runner = CliRunner()
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

#: The PSGL-1 / E-selectin leukocyte of examples/rolling.toml, started at its balance gap, 0.1 s.
CASE = """
description = "test leukocyte"
preset = "exact"
[cell]
radius = "4.5 um"
density = "1050 kg/m^3"
[flow]
shear_rate = "10 1/s"
[forces]
lift = false
basset = false
inertia = false
added_mass = false
normal_model = "brenner"
[adhesion.receptors]
count = 20000
[adhesion.ligands]
density = "750 1/um^2"
placement = "continuum"
[adhesion.linker]
stiffness = "100 dyn/cm"
rest_length = "27 nm"
[adhesion.kinetics]
bond = {kind = "bell", k0 = "2.6 1/s", x_b = "0.018 nm"}
on_rate = "0.06 um^2/s"
temperature = "310 K"
[adhesion.repulsion]
balance_gap = "27.1 nm"
balance_force = "0.187 pN"
decay_length = "0.872 nm"
[adhesion.start]
gap = "27.1 nm"
[adhesion.numerics]
duration = "0.1 s"
"""


def _write(tmp_path, text, name="case.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _one_line_error(res, *names):
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    for n in names:
        assert n in lines[0], lines[0]
    assert "Traceback" not in res.output


# ---------------------------------------------------------------------------------------------------------------
# scenario files
# ---------------------------------------------------------------------------------------------------------------


def test_adhesion_table_is_parsed_by_the_one_adhesion_parser():
    sf = scenario_file.loads(CASE)
    d = tomllib.loads(CASE)
    assert sf.adhesion == ad.parse_adhesion(d["adhesion"], where="adhesion")
    assert sf.adhesion.kinetics.on_rate_1_s == pytest.approx(0.06e-12 * 750e12, rel=1e-12)
    assert sf.bond is None and sf.scenario.cell.radius_m == 4.5e-6
    assert scenario_file.loads(CASE.split("[adhesion.receptors]")[0] + '[tether]\nlength = "9 um"\n').adhesion is None


def test_example_files_parse():
    sf = scenario_file.load(EXAMPLES / "rolling.toml")
    assert sf.adhesion.receptors.count == 20000 and sf.scenario.flow.shear_rate_1_s == 10.0
    from tetherflow.sweep import load_sweep_file

    kw = load_sweep_file(EXAMPLES / "state_diagram.toml")
    plan = plan_sweep(kw["base"], kw["axes"], kw.get("keep"), kw.get("bond"), seed=kw["seed"],
                      adhesion=kw["adhesion"])
    assert plan.dims == ("shear_rate", "adhesion.ligands.density") and plan.shape == (5, 4)
    assert plan.axes[1].values == pytest.approx((0.0, 75e12, 250e12, 750e12), rel=1e-12)


def test_init_adhesion_writes_the_example_and_refuses_to_overwrite(tmp_path):
    p = tmp_path / "mine.toml"
    res = runner.invoke(app, ["init", str(p), "--adhesion"])
    assert res.exit_code == 0, res.output
    text = p.read_text()
    assert text.startswith("# mine.toml:") and "tetherflow info mine.nc" in text
    assert scenario_file.loads(text).adhesion == scenario_file.load(EXAMPLES / "rolling.toml").adhesion
    assert (EXAMPLES / "rolling.toml").read_text() == ad.file.example_text("rolling.toml")  # one text, no drift
    _one_line_error(runner.invoke(app, ["init", str(p), "--adhesion"]), "already exists", "--force")
    assert p.read_text() == text


@pytest.mark.parametrize("change, names", [
    (("[adhesion.receptors]\ncount = 20000", "[adhesion.receptors]\ncuont = 20000"),
     ("adhesion.receptors.cuont", "did you mean count")),
    (("count = 20000", "count = -3"), ("adhesion.receptors.count", "-3", ">= 0")),
    (('density = "750 1/um^2"', 'density = "750 um"'), ("adhesion.ligands.density",)),
    (("[adhesion.receptors]", '[tether]\nlength = "3 um"\n[adhesion.receptors]'),
     ("tether: a [tether] table does not go with [adhesion]", "[adhesion.linker]")),
    (("[adhesion.receptors]", '[bond]\npreset = "fimh_mannose"\n[adhesion.receptors]'),
     ("bond: a [bond] table does not go with [adhesion]", "adhesion.kinetics.bond")),
])
def test_bad_adhesion_file_one_line_error_exit_2_no_file(tmp_path, change, names):
    assert change[0] in CASE
    p = _write(tmp_path, CASE.replace(*change))
    out = tmp_path / "out.nc"
    res = runner.invoke(app, ["run", str(p), "-o", str(out), "--csv"])
    _one_line_error(res, *names)
    assert sorted(x.name for x in tmp_path.iterdir()) == ["case.toml"]


@pytest.mark.parametrize("change, names, internal", [
    (('balance_force = "0.187 pN"', 'balance_force = "1e5 pN"'),
     ("adhesion.repulsion.balance_force", "adhesion.repulsion.balance_gap", "F0 = ", "more than 0.001 J"), "energy_j"),
    (("count = 20000", 'placement = "explicit"\npositions = [["0 um", "-5 um", "0 um"]]'),
     ("adhesion.receptors.positions[0]", "from the centre"), "positions_m"),
])
def test_a_refused_derived_value_is_named_by_the_file_keys_it_came_from(tmp_path, change, names, internal):
    """A repulsion energy made from balance_gap and balance_force, a site placed outside the cell: the one-line
    error names the keys the user wrote (found by the fuzz: repulsion.energy_j, receptors.positions_m)."""
    assert change[0] in CASE
    p = _write(tmp_path, CASE.replace(*change))
    res = runner.invoke(app, ["run", str(p), "-o", str(tmp_path / "out.nc")])
    _one_line_error(res, *names)
    assert internal not in res.stderr
    assert sorted(x.name for x in tmp_path.iterdir()) == ["case.toml"]


def test_seed_is_refused_for_a_single_tether_file_and_checked(tmp_path):
    p = _write(tmp_path, CASE.split("[adhesion.receptors]")[0] + '[tether]\nlength = "9 um"\n')
    _one_line_error(runner.invoke(app, ["run", str(p), "-o", str(tmp_path / "x.nc"), "--seed", "3"]), "--seed")
    p = _write(tmp_path, CASE, "many.toml")
    _one_line_error(runner.invoke(app, ["run", str(p), "-o", str(tmp_path / "x.nc"), "--seed", "-1"]), "--seed")
    assert not (tmp_path / "x.nc").exists()


# ---------------------------------------------------------------------------------------------------------------
# run -> netCDF -> info -> plot
# ---------------------------------------------------------------------------------------------------------------


def test_run_info_plot_end_to_end(tmp_path):
    p = _write(tmp_path, CASE)
    out = tmp_path / "case.nc"
    res = runner.invoke(app, ["run", str(p), "-o", str(out), "--seed", "7", "--csv"])
    assert res.exit_code == 0, res.output
    assert f"wrote {out}" in res.stdout and "seed          7" in res.stdout
    # the file holds the run that the Python API gives for the same case and seed
    sf = scenario_file.load(p)
    ref = ad.simulate_adhesion(sf.scenario, sf.adhesion, seed=7)
    got = ad.AdhesionResult.from_netcdf(out)
    assert got.seed == 7 and got.spec == sf.adhesion and got.status == ref.status == "ok"
    np.testing.assert_array_equal(got["x"], ref["x"])
    np.testing.assert_array_equal(got["n_bonds"], ref["n_bonds"])
    assert got.summary()["outcome"] == ref.summary()["outcome"]
    assert got.info["scenario_file"]["source"] == "case.toml" and "[adhesion.kinetics]" in \
        got.info["scenario_file"]["text"]
    # the CSV has one row per sample, the same times
    rows = [ln for ln in (tmp_path / "case.csv").read_text().splitlines() if not ln.startswith("#")]
    assert rows[0].startswith("time,x,y,") and len(rows) - 1 == len(ref.t)
    assert float(rows[-1].split(",")[0]) == pytest.approx(float(ref.t[-1]), rel=1e-9)
    # info, text and JSON
    res = runner.invoke(app, ["info", str(out)])
    assert res.exit_code == 0, res.output
    assert f"outcome       {ref.summary()['outcome']}" in res.stdout and "seed          7" in res.stdout
    obj = json.loads(runner.invoke(app, ["info", str(out), "--json"]).stdout)
    assert obj["model"] == "adhesion" and obj["seed"] == 7
    assert obj["summary"]["mean_bonds"] == pytest.approx(ref.summary()["mean_bonds"], rel=1e-12)
    # plot: a PNG; --bond is for single tethers
    png = tmp_path / "case.png"
    res = runner.invoke(app, ["plot", str(out), "-o", str(png)])
    assert res.exit_code == 0, res.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    _one_line_error(runner.invoke(app, ["plot", str(out), "-o", str(tmp_path / "b.png"), "--bond", "fimh_mannose"]),
                    "--bond")
    assert not (tmp_path / "b.png").exists()


# ---------------------------------------------------------------------------------------------------------------
# sweeps: axes, and a state diagram from `tetherflow sweep`
# ---------------------------------------------------------------------------------------------------------------


def test_adhesion_axis_names():
    p = resolve_axis("adhesion.ligands.density")
    assert (p.path, p.type, p.units) == ("adhesion.ligands.density_1_m2", "float", "1/m^2")
    from tetherflow.sweep.axes import _values

    assert _values(p.path, ["750 1/um^2"], p) == [pytest.approx(7.5e14, rel=1e-12)]
    assert adhesion_param("adhesion.kinetics.on_rate").path == "adhesion.kinetics.on_rate_1_s"
    assert adhesion_param("adhesion.kinetics.bond.k0").units == "1/s"
    assert adhesion_param("adhesion.repulsion.decay").units == "1/m"
    assert adhesion_param("adhesion.receptors.count").type == "int"
    assert adhesion_param("adhesion.seed").type == "int" and adhesion_param("adhesion.kinetics.bond").type == "bond"
    assert resolve_axis("stiffness").path == "tether.stiffness_n_per_m"  # bare names: the scenario's, as before
    with pytest.raises(ParameterError, match="adhesion.ligands.density_1_m2"):
        adhesion_param("adhesion.ligands.densty")


def _case():
    sf = scenario_file.loads(CASE)
    return sf.scenario, sf.adhesion


def test_adhesion_sweep_plan_refusals_and_point_cases():
    sc, spec = _case()
    with pytest.raises(ParameterError, match="tether"):
        plan_sweep(sc, {"tether.length": ["1 um"]}, adhesion=spec)
    with pytest.raises(ParameterError, match="adhesion.kinetics.bond"):
        plan_sweep(sc, {"bond": ["fimh_mannose"]}, adhesion=spec)
    with pytest.raises(ParameterError, match="needs a base scenario with an"):
        plan_sweep(sc, {"adhesion.ligands.density": ["1 1/um^2"]})
    with pytest.raises(ParameterError, match="adhesion.receptors.count.*-1"):
        plan_sweep(sc, {"adhesion.receptors.count": [10, -1]}, adhesion=spec)
    with pytest.raises(ParameterError, match="has no k_c"):
        plan_sweep(sc, {"adhesion.kinetics.bond.k_c": ["1 1/s"]}, adhesion=spec)
    plan = plan_sweep(sc, {"flow.shear_rate": ["5 1/s", "50 1/s"],
                           "adhesion.ligands.density": ["0 1/um^2", "75 1/um^2"],
                           "adhesion.kinetics.bond.k0": ["1 1/s"], "adhesion.seed": [4]}, adhesion=spec, seed=2)
    assert plan.keep == tuple(ad.SUMMARY_QUANTITIES)
    s2, sp2, seed = point_case(plan.task(), 3)  # (50 1/s, 75 per um^2, k0 1, seed 4)
    assert s2.flow.shear_rate_1_s == 50.0 and sp2.ligands.density_1_m2 == pytest.approx(75e12, rel=1e-14) and seed == 4
    assert sp2.kinetics.bond.k0_1_s == 1.0 and sp2.kinetics.bond.kbt_j == spec.kinetics.bond.kbt_j
    # a continuum wall: the on-rate per receptor is proportional to the density below it
    assert sp2.kinetics.on_rate_1_s == pytest.approx(spec.kinetics.on_rate_1_s * 75e12 / 750e12, rel=1e-14)
    plan = plan_sweep(sc, {"adhesion.kinetics.bond": ["fimh_mannose"]}, adhesion=spec)
    _, sp3, seed = point_case(plan.task(), 0)
    assert sp3.kinetics.bond.name == "fimh_mannose" and sp3.kinetics.bond.kbt_j == spec.kinetics.bond.kbt_j
    assert seed == 0
    # thermal motion on and off as an axis (issue 22): the base is off, the second point has it on
    assert adhesion_param("adhesion.brownian").type == "bool"
    plan = plan_sweep(sc, {"adhesion.brownian": [False, True]}, adhesion=spec)
    assert [point_case(plan.task(), i)[1].brownian for i in (0, 1)] == [False, True]
    with pytest.raises(ParameterError, match="adhesion.brownian"):
        plan_sweep(sc, {"adhesion.brownian": ["yes"]}, adhesion=spec)


SWEEP = """
seed = 1
[axes]
"flow.shear_rate" = ["3 1/s", "300 1/s"]
"adhesion.seed" = [1, 2]
"adhesion.ligands.density" = ["0 1/um^2", "750 1/um^2"]
"""


def test_state_diagram_from_tetherflow_sweep(tmp_path):
    """The extremes of the state diagram (Chang, Tees & Hammer 2000): without ligands no bond can form at any
    shear (and the cell moves at the free-sphere velocity of its gap, from the exact resistance functions); at low
    shear with many bonds the cell is held (rolling or firm adhesion, v < v_H / 2); at 300 1/s the same bonds no
    longer hold it (the cell moves at more than half v_H; CTH's transient tethering / no adhesion). Two seeds per
    point, 0.3 s each: every seed must give the predicted class (10 of 10 seeds did when this was written, with
    v / v_H <= 0.22 at 3 1/s and >= 0.96 at 300 1/s)."""
    base = "\n".join(("[base." + ln[1:]) if ln.startswith("[") else ln for ln in CASE.splitlines())
    base = base.replace('duration = "0.1 s"', 'duration = "0.3 s"').replace('description = "test leukocyte"', "")
    p = _write(tmp_path, SWEEP + "[base]\n" + base, "grid.toml")
    out = tmp_path / "grid.nc"
    res = runner.invoke(app, ["sweep", str(p), "-o", str(out), "--serial"])
    assert res.exit_code == 0, res.output
    import xarray as xr

    with xr.open_dataset(out) as ds:
        ds.load()
    assert ds.attrs["title"] == "tetherflow sweep" and "adhesion_json" in ds.attrs
    assert (ds["status"].values == "ok").all(), ds["error"].values
    assert ds["outcome"].dims == ("shear_rate", "adhesion.seed", "adhesion.ligands.density")
    oc, ratio = ds["outcome"].values, ds["velocity_ratio"].values  # (shear, seed, density)
    assert (oc[:, :, 0] == "no_adhesion").all()
    assert (ds["bonds_formed"].values[:, :, 0] == 0).all() and (ds["max_bonds"].values[:, :, 0] == 0).all()
    np.testing.assert_allclose(ratio[:, :, 0], 1.0, atol=1e-3)
    assert set(oc[0, :, 1]) <= {"rolling", "firm_adhesion"} and (ratio[0, :, 1] < 0.5).all()
    assert (ds["mean_bonds"].values[0, :, 1] >= 1).all()
    assert set(oc[1, :, 1]) <= {"transient_tethering", "no_adhesion", "detachment"} and (ratio[1, :, 1] > 0.5).all()
    # the state diagram, from Python and from `tetherflow plot`: shear across, density up, the seeds reduced
    fig = ad.plot_state_diagram(ds)
    ax = fig.axes[0]
    assert ax.get_xlabel().startswith("shear rate (s⁻¹)")
    assert ax.get_ylabel().startswith("ligand density (µm⁻²)")  # words, not the path adhesion.ligands.density
    png = tmp_path / "grid.png"
    res = runner.invoke(app, ["plot", str(out), "-o", str(png)])
    assert res.exit_code == 0, res.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
