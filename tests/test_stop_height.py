"""The adjustable stop height (numerics.stop_height): where the run stops, its validation and its record."""

from __future__ import annotations

import numpy as np
import pytest

import tetherflow as tf
from tetherflow import constants as C
from tetherflow import scenario_file as sf
from tetherflow.validation import ParameterError

BASE = tf.presets.scenario(radius="1 um", length="2 um", shear_rate="1000 1/s")


def _run(**numerics):
    return tf.simulate(BASE.replace(numerics=tf.Numerics(**numerics)))


def test_default_is_the_papers_1_2_r():
    assert BASE.stop_height_m == pytest.approx(C.STOP_HEIGHT_RADII * 1e-6, rel=1e-12)
    tr = _run()
    assert tr.stop_reason == "wall" and tr["y"][-1] == pytest.approx(1.2e-6, rel=1e-9)


@pytest.mark.parametrize("numerics, height_m", [({"stop_height_radii": 1.5}, 1.5e-6),
                                                ({"stop_height_m": "1.05 um"}, 1.05e-6),
                                                ({"stop_height_m": 2.5e-6}, 2.5e-6)])
def test_the_run_stops_where_asked(numerics, height_m):
    """The last sample is at the stop height (interpolated exactly), earlier for a higher stop, and the samples
    before it are the default run's (the stop changes where the run ends, nothing else)."""
    ref = _run()
    tr = _run(**numerics)
    assert tr.stop_reason == "wall"
    assert tr["y"][-1] == pytest.approx(height_m, rel=1e-9)
    assert np.all(tr["y"][:-1] > height_m)
    assert (tr.end_time < ref.end_time) == (height_m > 1.2e-6)
    n = min(len(tr.t), len(ref.t)) - 1
    np.testing.assert_array_equal(tr.tension[:n], ref.tension[:n])


def test_stop_height_is_validated():
    lo, hi = C.STOP_HEIGHT_RANGE_RADII
    with pytest.raises(ParameterError, match=f"numerics.stop_height_radii = 1 is out of range: must be >= {lo:g}"):
        tf.Numerics(stop_height_radii=1.0)
    with pytest.raises(ParameterError, match="numerics.stop_height_m = '1 s' has the wrong dimension"):
        tf.Numerics(stop_height_m="1 s")
    with pytest.raises(ParameterError, match="must be >= 1.001 r = 1.001e-06 m"):
        BASE.replace(numerics=tf.Numerics(stop_height_m="0.9 um"))
    with pytest.raises(ParameterError, match="inside the stop height numerics.stop_height_radii = 3 r"):
        BASE.replace(numerics=tf.Numerics(stop_height_radii=3.0))  # the start is at R0 = L + r = 3 r
    assert hi == 1e3


def test_scenario_file_stop_height_and_record(tmp_path):
    text = sf.example_text(bond=None).replace('# stop_height = 1.2 ', 'stop_height = 1.5 ')
    spec = sf.loads(text)
    assert spec.scenario.numerics.stop_height_radii == 1.5
    assert spec.scenario.stop_height_m == pytest.approx(1.5 * spec.scenario.cell.radius_m, rel=1e-12)
    as_length = sf.loads(text.replace("stop_height = 1.5 ", 'stop_height = "2 um" ')).scenario
    assert as_length.numerics.stop_height_m == pytest.approx(2e-6) and as_length.stop_height_m == pytest.approx(2e-6)
    for bad, msg in (("0.5", "numerics.stop_height (in cell radii) = 0.5 is out of range"),
                     ('"1 ms"', "numerics.stop_height = '1 ms' has the wrong dimension"),
                     ('"0.1 um"', "numerics.stop_height = 1e-07 m is out of range"),
                     ('"40 um"', "inside the stop height numerics.stop_height = 4e-05 m")):
        with pytest.raises(ParameterError) as e:
            sf.loads(text.replace("stop_height = 1.5 ", f"stop_height = {bad} "))
        assert msg in str(e.value), str(e.value)
    run = tf.run_file(spec)
    run.to_netcdf(tmp_path / "s.nc")
    import xarray as xr

    with xr.open_dataset(tmp_path / "s.nc", engine="h5netcdf") as ds:
        assert ds.attrs["param.numerics.stop_height_radii"] == 1.5
        assert ds.attrs["param.numerics.stop_height_m"] == pytest.approx(1.5 * 1.5e-6, rel=1e-12)
    assert run.trajectory["y"][-1] == pytest.approx(1.5 * 1.5e-6, rel=1e-9)


def test_numerics_stop_height_keyword_as_in_files():
    assert tf.Numerics(stop_height=1.5).stop_height_radii == 1.5
    assert tf.Numerics(stop_height="1.5 um").stop_height_m == pytest.approx(1.5e-6, rel=1e-12)
    assert tf.Numerics(max_time="20 ms").max_time_s == pytest.approx(0.02, rel=1e-12)
    with pytest.raises(ParameterError, match="numerics.max_time = 0.02 has no unit"):
        tf.Numerics(max_time=0.02)
    with pytest.raises(ParameterError, match="give one of them"):
        tf.Numerics(stop_height=1.5, stop_height_m=2e-6)
