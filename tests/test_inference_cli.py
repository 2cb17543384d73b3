"""``tetherflow fit`` end to end (on the package's own command-line app), fit files (load_fit_bond), and a fit
carried into flow by ``[bond] file = "fit.toml"`` in a scenario file. Data files are the synthetic ones in
tests/data."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from tetherflow import scenario_file
from tetherflow.bonds import BellBond
from tetherflow.cli import app
from tetherflow.inference import load_fit_bond
from tetherflow.run import Run
from tetherflow.validation import ParameterError

DATA = Path(__file__).parent / "data"
KEYS = {"data", "model", "n", "kbt_j", "log_likelihood", "aic", "bic", "parameters"}
PARAM_KEYS = {"name", "value", "unit", "ci95", "identifiable"}

runner = CliRunner()


def _copy(tmp_path, *names):
    for n in names:
        shutil.copy(DATA / n, tmp_path / n)


def _run(tmp_path, args):
    import os

    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        return runner.invoke(app, ["fit", *args])
    finally:
        os.chdir(cwd)


def test_lifetimes_end_to_end(tmp_path):
    _copy(tmp_path, "inference_lifetimes_synthetic.csv")
    r = _run(tmp_path, ["inference_lifetimes_synthetic.csv", "--data", "lifetimes", "--model", "bell", "--compare",
                        "catch_slip", "--n-boot", "9", "-o", "fit.toml", "--plot", "fit.png", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert KEYS <= set(d) and "comparison" in d and "catch_behaviour" in d
    assert d["data"] == "lifetimes" and d["model"] == "bell" and d["synthetic_data"] is True
    assert [p["name"] for p in d["parameters"]] == ["bond.k0", "bond.x_b"]
    for p in d["parameters"]:
        assert PARAM_KEYS <= set(p)
        assert p["identifiable"] is True and p["ci95"][0] < p["value"] < p["ci95"][1]
    assert {p["unit"] for p in d["parameters"]} == {"1/s", "m"}
    assert [c["model"] for c in d["comparison"]] == ["bell", "catch_slip"]
    assert {"aic", "delta_aic", "lr_p"} <= set(d["comparison"][1])
    bond, prov = load_fit_bond(tmp_path / "fit.toml")
    assert isinstance(bond, BellBond) and bond.provenance == "synthetic"
    assert bond.k0_1_s == pytest.approx(d["parameters"][0]["value"], rel=1e-9)
    assert bond.x_b_m == pytest.approx(d["parameters"][1]["value"], rel=1e-9)
    assert prov["model"] == "bell" and len(prov["data_sha256"]) == 64
    assert prov["parameters"]["bond.x_b"]["identifiable"] is True
    assert (tmp_path / "fit.png").stat().st_size > 5000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fit.png", "fit.toml", "inference_lifetimes_synthetic.csv"]

    # the fit carried into flow: a scenario file in another folder names the fit file relative to itself
    (tmp_path / "flow").mkdir()
    toml = (tmp_path / "flow" / "cell.toml")
    toml.write_text('[cell]\nradius = "1 um"\n[tether]\nkind = "stiff"\nlength = "2 um"\n'
                    '[flow]\nshear_rate = "500 1/s"\n[bond]\nfile = "../fit.toml"\n')
    sp = scenario_file.load(toml)
    assert sp.bond == bond and sp.bond_file == str(tmp_path / "flow" / ".." / "fit.toml")
    r = runner.invoke(app, ["run", str(toml), "-o", str(tmp_path / "flow" / "cell.nc"), "--json"])
    assert r.exit_code == 0, r.output
    run = Run.from_netcdf(tmp_path / "flow" / "cell.nc")
    assert run.bond == bond and run.spec.bond_file.endswith("fit.toml") and run.bond.provenance == "synthetic"
    expected = bond.survival(run.trajectory.t, np.clip(run.trajectory.tension, 0, None))
    assert run.survival_at_end == pytest.approx(float(expected[-1]), rel=1e-6)
    r = runner.invoke(app, ["info", str(tmp_path / "flow" / "cell.nc")])
    assert r.exit_code == 0 and "fitted, from" in r.stdout and "[synthetic]" in r.stdout


@pytest.mark.parametrize("bond_table, expect", [
    ('file = "nowhere.toml"', "nowhere.toml'"),
    ('file = "fit.toml"\nkind = "bell"', "bond.file is given with bond.kind"),
    ('file = ""', "bond.file"),
    ("file = 3", "bond.file"),
])
def test_scenario_bond_file_errors(tmp_path, bond_table, expect):
    (tmp_path / "fit.toml").write_text('[bond]\nkind = "bell"\nk0 = "1 1/s"\nx_b = "0.1 nm"\n')
    toml = tmp_path / "cell.toml"
    toml.write_text('[cell]\nradius = "1 um"\n[tether]\nkind = "stiff"\nlength = "2 um"\n'
                    f'[flow]\nshear_rate = "500 1/s"\n[bond]\n{bond_table}\n')
    with pytest.raises(ParameterError) as e:
        scenario_file.load(toml)
    msg = str(e.value)
    assert expect in msg and "\n" not in msg
    r = runner.invoke(app, ["run", str(toml), "-o", str(tmp_path / "out.nc")])
    assert r.exit_code == 2 and not (tmp_path / "out.nc").exists()


def test_ramp_end_to_end_text_output(tmp_path):
    _copy(tmp_path, "inference_ramp_synthetic.csv")
    r = _run(tmp_path, ["inference_ramp_synthetic.csv", "--data", "ramp", "--model", "papg_galabiose",
                        "--temperature", "298.15 K", "-o", "ramp.toml", "--plot", "ramp.png"])
    assert r.exit_code == 0, r.output
    assert "95 % profile CI" in r.stdout and "SYNTHETIC" in r.stdout
    assert "wrote ramp.toml" in r.stdout and "wrote ramp.png" in r.stdout
    bond, prov = load_fit_bond(tmp_path / "ramp.toml")
    assert bond.kbt_j == pytest.approx(1.380649e-23 * 298.15, rel=1e-9)
    assert prov["data_kind"] == "ramp"


def test_detachment_end_to_end(tmp_path):
    _copy(tmp_path, "inference_detachment_synthetic.csv", "inference_detachment_scenario.toml")
    r = _run(tmp_path, ["inference_detachment_synthetic.csv", "--data", "detachment", "--scenario",
                        "inference_detachment_scenario.toml", "--free", "bond.k0,bond.x_b", "-o", "det.toml",
                        "--plot", "det.png", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert KEYS <= set(d) and d["data"] == "detachment"
    k0, xb = (p["value"] for p in d["parameters"])
    assert 1e-4 < k0 < 1.0 and 0.3e-9 < xb < 1.0e-9
    bond, prov = load_fit_bond(tmp_path / "det.toml")
    assert bond.kind == "bell" and prov["data_kind"] == "detachment"
    assert (tmp_path / "det.png").exists()


def _bad(tmp_path, text):
    p = tmp_path / "bad.csv"
    p.write_text(text, encoding="utf-8")
    return p


@pytest.mark.parametrize(
    ("text", "args", "expect"),
    [
        ("force [pN],lifetime [s]\n5,-1\n", [], "bad.csv: line 2, column 'lifetime'"),
        ("force [pN],lifetime [kg]\n5,1\n", [], "has the wrong dimension"),
        ("force [pN],lifetime [s]\n5,1\n10,2\n", ["--model", "slip"], "--model 'slip' is not one of"),
        ("force [pN],lifetime [s]\n5,1\n10,2\n", ["--free", "bond.k_c"], "is not a parameter of a bell bond"),
        ("force [pN],lifetime [s]\n5,1\n10,2\n", ["--free", "tether.stiffness"], "only be fitted to detachment"),
        ("force [pN],lifetime [s]\n5,1\n10,2\n", ["--temperature", "hot"], "--temperature"),
        ("force [pN],lifetime [s]\n5,1\n10,2\n", ["-o", "fit.txt"], "does not end in .toml"),
        ("force [pN],lifetime [s]\n5,1\n10,2\n", ["--plot", "nodir/x.png"], "does not exist"),
        ("force [pN],lifetime [s]\n5,1\n10,2\n", ["--compare", "nonsense"], "--compare 'nonsense' is not one of"),
    ],
)
def test_bad_input_one_line_error_exit_2_nothing_written(tmp_path, text, args, expect):
    _bad(tmp_path, text)
    before = sorted(p.name for p in tmp_path.iterdir())
    r = _run(tmp_path, ["bad.csv", "--data", "lifetimes", "-o", "fit.toml", "--plot", "fit.png", *args]
             if "-o" not in args and "--plot" not in args else ["bad.csv", "--data", "lifetimes", *args])
    assert r.exit_code == 2, r.output
    err = r.stderr.strip()
    assert err.startswith("error: ") and "\n" not in err, err
    assert expect in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_bad_data_kind_and_missing_scenario(tmp_path):
    _copy(tmp_path, "inference_detachment_synthetic.csv")
    r = _run(tmp_path, ["inference_detachment_synthetic.csv", "--data", "clamps"])
    assert r.exit_code == 2 and "--data 'clamps' is not one of" in r.stderr
    r = _run(tmp_path, ["inference_detachment_synthetic.csv", "--data", "detachment"])
    assert r.exit_code == 2 and "needs --scenario" in r.stderr


@pytest.mark.parametrize(
    ("text", "expect"),
    [
        (None, "no such file"),
        ("not = [toml", "is not valid TOML"),
        ('[cell]\nradius = "1 um"\n', "has no [bond] table"),
        ('[bond]\nkind = "bell"\nk0 = "1 1/s"\nx_b = "0.5 nm"\n', "has no [bond.fit] table"),
        ('[bond]\nkind = "bell"\nk0 = "1 1/s"\n[bond.fit]\nmodel = "bell"\n', "bond.x_b is missing"),
        ('[bond]\nkind = "bell"\nk0 = "1 kg"\nx_b = "0.5 nm"\n[bond.fit]\nmodel = "bell"\n', "bond.k0"),
        ('[bond]\nkind = "bell"\nk0 = "1 1/s"\nx_b = "0.5 nm"\nxb = 1\n[bond.fit]\n', "bond.xb is not a known key"),
    ],
)
def test_load_fit_bond_errors(tmp_path, text, expect):
    p = tmp_path / "fit.toml"
    if text is not None:
        p.write_text(text, encoding="utf-8")
    with pytest.raises(ParameterError) as e:
        load_fit_bond(p)
    msg = str(e.value)
    assert "\n" not in msg and "fit.toml" in msg and expect in msg, msg


def test_markov_fit_file_round_trip(tmp_path):
    from tetherflow.bonds import bond_preset
    from tetherflow.inference import fit, sample_lifetimes

    d = sample_lifetimes(bond_preset("fimh_mannose"), [2e-12, 10e-12], 30, censor_s=100.0, seed=41)
    res = fit(d, "fimh_mannose", free=["bond.unbind_k0[0]"])
    res.write_toml(tmp_path / "m.toml")
    bond, prov = load_fit_bond(tmp_path / "m.toml")
    ref = res.bond
    assert bond.kind == "markov" and bond.switch_sign == ref.switch_sign
    assert bond.unbind_k0_1_s[0] == pytest.approx(ref.unbind_k0_1_s[0], rel=1e-10)
    assert np.allclose(bond.switch_k0_1_s, ref.switch_k0_1_s, rtol=1e-10, atol=0)
    assert "bond.unbind_x[0]" in prov["fixed"]


def test_fit_errors_take_the_one_exit_code_path(tmp_path, monkeypatch):
    """``tetherflow fit`` decides its exit codes as every other command does (cli._common.errors_to_exit_codes):
    Ctrl-C is one line and 130, bad input one line and 2, and ``--debug`` shows the traceback instead."""
    from tetherflow.inference import api

    _copy(tmp_path, "inference_lifetimes_synthetic.csv")

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(api, "prepare", interrupted)
    r = _run(tmp_path, ["inference_lifetimes_synthetic.csv", "--data", "lifetimes"])
    assert r.exit_code == 130 and r.stderr.strip() == "error: interrupted", (r.exit_code, r.stderr)

    def bad(*a, **k):
        raise ParameterError("--model 'x' is not one of: bell")

    monkeypatch.setattr(api, "prepare", bad)
    r = _run(tmp_path, ["inference_lifetimes_synthetic.csv", "--data", "lifetimes"])
    assert r.exit_code == 2 and r.stderr.strip() == "error: --model 'x' is not one of: bell", (r.exit_code, r.stderr)
    import os

    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        r = runner.invoke(app, ["--debug", "fit", "inference_lifetimes_synthetic.csv", "--data", "lifetimes"])
    finally:
        os.chdir(cwd)
    assert isinstance(r.exception, ParameterError), r.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["inference_lifetimes_synthetic.csv"]
    # the same path as the other commands: the callback registered for "fit" is wrapped like "run"'s
    from tetherflow.cli import app as the_app

    wrapped = {c.name: c.callback for c in the_app.registered_commands}
    assert all(getattr(wrapped[n], "__wrapped__", None) is not None for n in ("fit", "run", "tracks"))
