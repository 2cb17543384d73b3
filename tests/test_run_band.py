"""A fit carried into flow (issue 19 item 4): ``tetherflow run`` on a scenario whose ``[bond] file`` is a fit prints
the survival with its 95 % band, from the fit's profile likelihood or posterior samples (tetherflow.inference.
predict), in the text, ``--json``, the netCDF file (and ``tetherflow info``), the CSV and ``tetherflow plot``.

The band from the command line is the band the Python API gives for the same fit and the same force history; it
contains the point value; a preset bond has none (refused in Python); an invalid run has none (NaN, invalid
status); a fit whose data cannot be found, or changed, gives none with the reason, and the run still succeeds."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from tetherflow import scenario_file as sf
from tetherflow.bonds import BellBond
from tetherflow.cli import app
from tetherflow.inference import fit, load_fit, sample_lifetimes, survival_band, with_band, write_csv
from tetherflow.inference._engine import bond_history
from tetherflow.inference.runband import band_problem
from tetherflow.run import Run, run_file
from tetherflow.validation import ParameterError

runner = CliRunner()

TRUTH = BellBond(0.5, 0.4e-9, name="synthetic_bell", provenance="synthetic")
FORCES_N = np.array([5.0, 10.0, 20.0, 30.0]) * 1e-12

#: A 1.5 um cell on a stiff 3 um tether at 500 1/s: the Bell bond above survives the swing to the wall with about
#: 0.8, so the band is neither pinned at 1 nor at 0.
CASE = '[cell]\nradius = "1.5 um"\n[flow]\nshear_rate = "{shear}"\n[tether]\n{tether}\n[bond]\n{bond}\n'
STIFF = 'kind = "stiff"\nlength = "3 um"'


def scenario(shear="500 1/s", tether=STIFF, bond='file = "fit.toml"'):
    return CASE.format(shear=shear, tether=tether, bond=bond)


def cli(*args):
    return runner.invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    """Synthetic lifetimes at four forces, fitted (Bell, k0 and x_b free) from the command line: the folder with
    lifetimes.csv, fit.toml (profiles) and fitb.toml with fitb.samples.csv (posterior)."""
    d = tmp_path_factory.mktemp("band")
    data = sample_lifetimes(TRUTH, FORCES_N, 40, censor_s=20.0, seed=3)
    write_csv(data, d / "lifetimes.csv", comments=["synthetic lifetimes: Bell k0 = 0.5 1/s, x_b = 0.4 nm, seed 3"])
    for out, extra in (("fit.toml", ()), ("fitb.toml", ("--bayes",))):
        r = cli("fit", d / "lifetimes.csv", "--data", "lifetimes", "--model", "bell", "-o", d / out, *extra)
        assert r.exit_code == 0, r.output
    return d


@pytest.fixture
def folder(fitted, tmp_path, monkeypatch):
    for name in ("lifetimes.csv", "fit.toml", "fitb.toml", "fitb.samples.csv"):
        shutil.copy(fitted / name, tmp_path / name)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _python_band(data_path, scenario_text, *, bayes=False):
    """The Python API: fit the same data, run the scenario, predict the survival along its force history."""
    res = fit(data_path, "bell", kind="lifetimes", bayes=bayes)
    run = run_file(sf.loads(scenario_text))
    t, f, _ = bond_history(run.trajectory)
    return res.predict_survival(t[-1:], history=(t, f)), run


@pytest.mark.parametrize("bayes", [False, True], ids=["profile", "posterior"])
def test_the_band_from_the_cli_is_the_python_apis(folder, bayes):
    name = "fitb.toml" if bayes else "fit.toml"
    Path("case.toml").write_text(scenario(bond=f'file = "{name}"'))
    r = cli("run", "case.toml", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    band = d["survival_band"]
    assert band["method"] == ("posterior" if bayes else "profile")
    assert band["level"] == 0.95 and band["free"] == ["bond.k0", "bond.x_b"] and band["fixed"] == []
    assert "mechanics' own uncertainty" in band["leaves_out"] and "bell" in band["leaves_out"]
    # the Python API, for the same data, model and force history (the posterior: the same seeded chain; the
    # samples file holds 10 digits)
    pr, run = _python_band("lifetimes.csv", scenario(bond='kind = "bell"\nname = "x"\nk0 = "1 1/s"\nx_b = "1 nm"'),
                           bayes=bayes)
    assert pr.method == ("posterior (emcee)" if bayes else "profile likelihood")
    assert band["lower"] == pytest.approx(float(pr.lower[-1]), rel=1e-6)
    assert band["upper"] == pytest.approx(float(pr.upper[-1]), rel=1e-6)
    assert band["estimate"] == pytest.approx(float(pr.estimate[-1]), rel=1e-6)
    # it contains the point value (the run's survival with the fitted bond), and is a real band
    s = d["survival_at_end"]
    assert band["lower"] <= s <= band["upper"]
    assert 0.5 < s < 0.95 and band["upper"] - band["lower"] > 0.02
    assert band["estimate"] == pytest.approx(s, rel=1e-9)
    # and it holds the truth's survival here (seeded data: the intervals hold the truth)
    truth = run_file(sf.loads(scenario(bond='kind = "bell"\nname = "t"\nk0 = "0.5 1/s"\nx_b = "0.4 nm"')))
    assert band["lower"] <= truth.survival_at_end <= band["upper"]


def test_text_info_netcdf_csv_and_plot_carry_the_band(folder):
    Path("case.toml").write_text(scenario())
    r = cli("run", "case.toml", "--csv")
    assert r.exit_code == 0, r.output
    lines = r.stdout.splitlines()
    surv = next(ln for ln in lines if ln.startswith("survival "))
    assert "at the end of the run (95 % band [" in surv and surv.endswith("from the fit's profile likelihood)")
    band_line = next(ln for ln in lines if ln.startswith("band "))
    assert "holds the uncertainty of the fitted bond.k0, bond.x_b given the fit's data" in band_line
    assert "profile likelihood, propagated" in band_line and "leaves out" in band_line
    assert "mechanics' own uncertainty" in band_line
    # the file: attributes, the band's series on the time axis, read back by Run and by tetherflow info
    ds = xr.open_dataset("case.nc")
    assert ds.attrs["survival_band_method"] == "profile" and ds.attrs["survival_band_level"] == 0.95
    lo, hi, s = ds["survival_lower"].values, ds["survival_upper"].values, ds["survival"].values
    assert ds["survival_lower"].dims == ("time",)
    assert np.all(lo <= s + 1e-12) and np.all(s <= hi + 1e-12) and hi[-1] - lo[-1] > 0.02
    assert lo[0] == pytest.approx(1.0) and hi[0] == pytest.approx(1.0)
    assert ds.attrs["survival_band_lower"] == pytest.approx(lo[-1])
    ds.close()
    back = Run.from_netcdf("case.nc")
    assert back.band is not None and back.band.upper == pytest.approx(hi[-1])
    assert "survival_lower" not in back.trajectory.data  # the band is the run's, not a time series of the model
    info = cli("info", "case.nc")
    assert info.exit_code == 0 and surv in info.stdout and band_line in info.stdout
    info_json = json.loads(cli("info", "case.nc", "--json").stdout)
    assert info_json["survival_band"]["upper"] == pytest.approx(hi[-1])
    # CSV: the band's columns and a comment line saying what it is
    text = Path("case.csv").read_text()
    assert "# survival band: 95 % band [" in text
    header = next(ln for ln in text.splitlines() if not ln.startswith("#"))
    assert "survival_lower" in header.split(",") and "survival_upper" in header.split(",")
    # the plot: the survival panel has the band shaded (a filled polygon) with its legend
    from matplotlib.collections import PolyCollection

    from tetherflow.plotting import draw_run

    fig = draw_run(back.trajectory, survival=back.survival, bond=back.bond, panels=["survival"], band=back.band)
    ax = fig.axes[0]
    fills = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert len(fills) == 1 and "95 % band, from the fit's profile likelihood" in [t.get_text() for t in
                                                                                   ax.get_legend().get_texts()]
    r = cli("plot", "case.nc", "-o", "case.png", "--panel", "survival")
    assert r.exit_code == 0 and Path("case.png").stat().st_size > 1000


def test_a_preset_bond_has_no_band(folder):
    Path("case.toml").write_text(scenario(bond='preset = "papg_galabiose"'))
    r = cli("run", "case.toml", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["survival_band"] is None and d["survival_band_note"] is None and math.isfinite(d["survival_at_end"])
    r = cli("run", "case.toml")
    assert r.exit_code == 0 and not any(ln.startswith("band ") for ln in r.stdout.splitlines())
    assert "band" not in next(ln for ln in r.stdout.splitlines() if ln.startswith("survival "))
    ds = xr.open_dataset("case.nc")
    assert not any(k.startswith("survival_band") for k in ds.attrs) and "survival_lower" not in ds
    ds.close()
    # the Python API refuses it in one line, and with_band leaves the run as it is
    run = run_file(sf.load("case.toml"))
    with pytest.raises(ParameterError, match="preset papg_galabiose, not fitted.*no fit uncertainty"):
        survival_band(run)
    assert with_band(run) is run


def test_an_invalid_run_has_no_band(folder):
    """The paper's spring at 1e5 1/s is an invalid run (tests/test_reliability.py): no survival, no band."""
    Path("case.toml").write_text(scenario(shear="1e5 1/s", tether='kind = "hookean"\nstiffness = "200 pN/um"\n'
                                          'length = "3 um"'))
    r = cli("run", "case.toml", "--json")
    assert r.exit_code == 3
    d = json.loads(r.stdout)
    assert d["status"] == "invalid" and d["survival_band"] is None
    assert d["survival_at_end"] is None or not math.isfinite(d["survival_at_end"])
    assert "run is invalid" in d["survival_band_note"]
    r = cli("run", "case.toml")
    assert r.exit_code == 3 and "band          none: the run is invalid" in r.stdout
    assert not any(ln.startswith("survival ") for ln in r.stdout.splitlines())
    run = Run.from_netcdf("case.nc")
    assert run.band is None and math.isnan(run.survival_at_end)
    with pytest.raises(ParameterError, match="invalid"):
        survival_band(run)


def test_no_band_when_the_data_cannot_be_found_or_changed(folder):
    """The data file is looked for where the fit recorded it, else beside the fit file (a folder moved); when it
    is found nowhere, or its content changed since the fit, the run succeeds without a band and says why."""
    text = Path("fit.toml").read_text()
    rec = next(ln for ln in text.splitlines() if ln.startswith("data_file = "))
    Path("fit.toml").write_text(text.replace(rec, 'data_file = "/nonexistent/elsewhere/lifetimes.csv"'))
    Path("case.toml").write_text(scenario())
    assert band_problem("fit.toml") == ""  # found beside the fit file
    r = cli("run", "case.toml", "--json")
    assert r.exit_code == 0 and json.loads(r.stdout)["survival_band"]["data_file"] == str(Path("lifetimes.csv")
                                                                                            .resolve())
    Path("lifetimes.csv").rename("kept.csv")
    r = cli("run", "case.toml")
    assert r.exit_code == 0, r.output
    assert "band          none: the fit's data file '/nonexistent/elsewhere/lifetimes.csv' is not found" in r.stdout
    assert "(95 % band" not in r.stdout and "survival      " in r.stdout
    Path("lifetimes.csv").write_text(Path("kept.csv").read_text() + "10,1.0,0\n")
    r = cli("run", "case.toml")
    assert r.exit_code == 0 and "has changed since the fit" in r.stdout
    assert json.loads(cli("run", "case.toml", "--json").stdout)["survival_band"] is None
    # --no-band: no band and no note
    r = cli("run", "case.toml", "--no-band", "--json")
    d = json.loads(r.stdout)
    assert r.exit_code == 0 and d["survival_band"] is None and d["survival_band_note"] is None


def test_a_fit_file_that_does_not_match_its_data_is_refused(folder):
    text = Path("fit.toml").read_text()
    ll = next(ln for ln in text.splitlines() if ln.startswith("log_likelihood = "))
    Path("bad.toml").write_text(text.replace(ll, "log_likelihood = -1.0"))
    with pytest.raises(ParameterError, match="gives ln L = .* not the file's -1"):
        load_fit("bad.toml")
    # a detachment fit's likelihood needs its scenario: no band, and the reason
    Path("det.toml").write_text(text.replace('data_kind = "lifetimes"', 'data_kind = "detachment"'))
    assert "detachment data" in band_problem("det.toml")
    Path("case.toml").write_text(scenario(bond='file = "det.toml"'))
    r = cli("run", "case.toml")
    assert r.exit_code == 0 and "band          none: the fit is of detachment data" in r.stdout


def test_load_fit_gives_back_the_fit(folder):
    res = fit("lifetimes.csv", "bell", kind="lifetimes")
    back = load_fit("fit.toml")
    np.testing.assert_allclose(back.values, res.values, rtol=1e-6)
    assert back.log_likelihood == pytest.approx(res.log_likelihood, abs=1e-8)
    for a, b in zip(back.parameters(), res.parameters(), strict=True):
        np.testing.assert_allclose(a["ci95"], b["ci95"], rtol=1e-5)
    post = load_fit("fitb.toml")
    assert post.samples is not None and post.samples.shape[1] == 2 and not post.profiles
    assert load_fit("fitb.toml", posterior=False).samples is None
    # with_band(run_file(...)) is the command line's band
    Path("case.toml").write_text(scenario())
    run = with_band(run_file(sf.load("case.toml")))
    d = json.loads(cli("run", "case.toml", "--json").stdout)["survival_band"]
    assert run.band.method == "profile" and run.band.lower == pytest.approx(d["lower"], rel=1e-12)
    assert run.band.upper == pytest.approx(d["upper"], rel=1e-12) and run.band_note == ""
    # samples changed since the fit: the profile likelihood instead, and the reason
    text = Path("fitb.toml").read_text()
    rec = next(ln for ln in text.splitlines() if ln.startswith("samples_file = "))
    Path("fitb.toml").write_text(text.replace(rec, 'samples_file = "fitb.samples.csv"'))
    Path("fitb.samples.csv").write_text(Path("fitb.samples.csv").read_text() + "1,1\n")
    alt = load_fit("fitb.toml")
    assert alt.samples is None and alt.profiles and "has changed since the fit" in alt.rebuilt_from["samples_note"]


def test_a_shipped_fitted_preset_file_has_its_band(tmp_path, monkeypatch):
    """``[bond] file`` naming a shipped fitted preset's file: the fit names its data as ``package:tetherflow/...``,
    found inside the installed package (and checked by its sha256), not "not found"; a preset fitted with
    ``--n-unknown common`` (its nuisance n) is rebuilt with it: the rebuilt ln L is the file's."""
    import tomllib

    from tetherflow.datasets import path as dataset_path
    from tetherflow.datasets.fitted import shipped_dir
    from tetherflow.inference.runband import _locate

    monkeypatch.chdir(tmp_path)
    fit_file = shipped_dir() / "lselectin_2gsp6.toml"
    prov = tomllib.loads(fit_file.read_text(encoding="utf-8"))["bond"]["fit"]
    assert prov["data_file"] == "package:tetherflow/datasets/data/lselectin_2gsp6.csv"
    found = _locate(prov["data_file"], fit_file, "data file", prov["data_sha256"])
    assert found == dataset_path("lselectin_2gsp6").resolve()
    with pytest.raises(ParameterError, match="has changed since the fit"):
        _locate(prov["data_file"], fit_file, "data file", "0" * 64)
    for name in ("lselectin_2gsp6", "tcr_ot1_g4"):  # (tcr_ot1_g4: n not reported, a fitted common n)
        assert band_problem(shipped_dir() / f"{name}.toml") == "", name
    common_n = shipped_dir() / "tcr_ot1_g4.toml"
    file_fit = tomllib.loads(common_n.read_text(encoding="utf-8"))["bond"]["fit"]
    assert "n" in file_fit["nuisance"]
    rebuilt = load_fit(common_n)  # (read with n_unknown = "common", as it was fitted; refused before)
    assert rebuilt.log_likelihood == pytest.approx(file_fit["log_likelihood"], abs=1e-3)
    Path("case.toml").write_text(scenario(bond=f'file = "{fit_file}"'))
    r = cli("run", "case.toml", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["survival_band_note"] is None and d["survival_band"]["lower"] <= d["survival_at_end"]
    assert d["survival_at_end"] <= d["survival_band"]["upper"]
