"""The `tetherflow init` templates: they run as written, their description follows the case, the commented
alternatives can be switched on without conflicts, and outputs record the parameters as used."""

from __future__ import annotations

import re

import pytest
from typer.testing import CliRunner

import tetherflow as tf
from tetherflow import constants as C
from tetherflow import scenario_file as sf
from tetherflow.channel import ParallelPlate
from tetherflow.cli import app
from tetherflow.validation import ParameterError


def _uncomment(text: str, key: str) -> str:
    """Switch on the commented line ``# key = ...`` (once)."""
    new, n = re.subn(rf"^# ({re.escape(key)} = .*)$", r"\1", text, count=1, flags=re.M)
    assert n == 1, key
    return new


def _comment(text: str, key: str) -> str:
    new, n = re.subn(rf"^({re.escape(key)} = .*)$", r"# \1", text, count=1, flags=re.M)
    assert n == 1, key
    return new


@pytest.mark.parametrize("flow", sf.EXAMPLE_FLOWS)
@pytest.mark.parametrize("tether", sf.EXAMPLE_TETHERS)
def test_description_follows_the_case_and_holds_no_numbers(flow, tether):
    spec = sf.loads(sf.example_text(flow, tether))
    d = spec.description
    # no value ("r = 1.5 um", "3 um", "2300 1/s") that an edit of the values would leave behind
    assert not re.search(r"\d\s*(um|µm|nm|mm|1/s|ms|pN)|\b[rLS] =", d), d
    assert {"constant": "constant shear", "step": "step", "burst": "burst", "table": "tabulated"}[flow] in d
    assert {"stiff": "stiff", "hookean": "Hookean", "helix": "pilus", "free": "free"}[tether] in d
    assert spec.scenario.tether.kind == tether


def test_time_limit_alternatives_do_not_conflict():
    text = sf.example_text()
    assert sf.loads(text).scenario.numerics.max_shear_times == C.MAX_SHEAR_TIMES  # the default, as the comment says
    by_time = sf.loads(_uncomment(text, "max_time")).scenario.numerics
    assert by_time.max_time_s == pytest.approx(30e-3)
    by_units = sf.loads(_uncomment(text, "max_shear_times")).scenario.numerics
    assert by_units.max_shear_times == 60 and by_units.max_time_s is None
    with pytest.raises(ParameterError, match="numerics.max_time and numerics.max_shear_times are both given"):
        sf.loads(_uncomment(_uncomment(text, "max_time"), "max_shear_times"))
    assert "or max_time" not in text.split("[numerics]")[1].split("max_shear_times = 60")[0]


def test_the_flow_chamber_block_switches_on():
    text = _comment(sf.example_text(), "shear_rate")
    for key in ("flow_rate", "height", "width"):
        text = _uncomment(text, key)
    text = text.replace("# [flow.channel]", "[flow.channel]")
    flow = sf.loads(text).scenario.flow
    assert flow == tf.Flow.from_flow_rate("10 uL/min", ParallelPlate(height="100 um", width="2 mm"))


def test_stop_height_line_switches_on():
    spec = sf.loads(_uncomment(sf.example_text(), "stop_height"))
    assert spec.scenario.numerics.stop_height_radii == C.STOP_HEIGHT_RADII


def test_init_round_trip_records_the_parameters_as_used(tmp_path, monkeypatch):
    """tetherflow init --tether helix, then run: param.tether.max_extension_m is the u_max used, (L / rod rise) dL,
    not 'none'; the stop height is recorded as a length too."""
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    res = runner.invoke(app, ["init", "case.toml", "--tether", "helix", "--bond", "none"])
    assert res.exit_code == 0, res.output
    text = (tmp_path / "case.toml").read_text()
    text = text.replace('length = "3 um"', 'length = "1 um"').replace("steps_per_shear_time = 400",
                                                                    "steps_per_shear_time = 100")
    (tmp_path / "case.toml").write_text(text)
    res = runner.invoke(app, ["run", "case.toml", "-o", "case.nc"])
    assert res.exit_code == 0, res.output
    import xarray as xr

    u_max = 1e-6 / C.PILUS_ROD_RISE_M * C.PILUS_SUBUNIT_OPENING_M  # 6.99 um for L = 1 um
    with xr.open_dataset(tmp_path / "case.nc", engine="h5netcdf") as ds:
        assert ds.attrs["param.tether.max_extension_m"] == pytest.approx(u_max, rel=1e-12)
        assert ds.attrs["param.numerics.stop_height_m"] == pytest.approx(1.2 * 1.5e-6, rel=1e-12)
        assert ds.attrs["description"] == "Example: a cell on a type 1 pilus near a wall in a constant shear flow"
    back = tf.Run.from_netcdf(tmp_path / "case.nc")
    assert back.trajectory.scenario.tether.max_extension_m is None  # the scenario itself keeps the default rule
    assert back.trajectory.scenario == sf.load(tmp_path / "case.toml").scenario
