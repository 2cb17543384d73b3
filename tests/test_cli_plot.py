"""``tetherflow plot`` for talks and papers (issue 13, item 3): the format by the extension with provenance in the
metadata, one panel, several runs overlaid, unit symbols, and legends that stay off the data.

Every check reads back what was written (magic bytes, metadata, the drawn data) and compares it with the result
files it was drawn from, not with stored images.
"""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from matplotlib.text import Text
from PIL import Image
from typer.testing import CliRunner

import tetherflow as tf
from image_files import pdf_string
from tetherflow import scenario_file as sf
from tetherflow.cli import app
from tetherflow.plotting import (
    FIGURE_FORMATS,
    axis_label,
    check_figure_output,
    draw_run,
    draw_runs,
    unit_symbol,
)
from tetherflow.run import Run, run_file
from tetherflow.validation import ParameterError

runner = CliRunner()

MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "pdf": b"%PDF-"}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Two short runs written as a user would: a stiff tether with a catch bond, and a type 1 pilus without bond."""
    folder = tmp_path_factory.mktemp("runs")
    a = run_file(sf.loads(sf.example_text(tether="stiff")))
    b = run_file(sf.loads(sf.example_text(tether="helix", bond=None)))
    a.to_netcdf(folder / "stiff_case.nc")
    b.to_netcdf(folder / "pilus_case.nc")
    return folder, a, b


def invoke(folder, monkeypatch, *args):
    monkeypatch.chdir(folder)
    return runner.invoke(app, list(args))


def one_error(res) -> str:
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), res.output
    assert "Traceback" not in res.output
    return lines[0]


def texts(fig) -> list[str]:
    fig.canvas.draw()
    return [t.get_text() for t in fig.findobj(Text) if t.get_text().strip()]


# --- units as typeset ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("unit, shown", [("um", "µm"), ("us", "µs"), ("1/s", "s⁻¹"), ("pN/um", "pN/µm"),
                                         ("kg/m^3", "kg/m³"), ("pN", "pN"), ("1", "")])
def test_unit_symbols(unit, shown):
    assert unit_symbol(unit) == shown
    assert axis_label("x", unit) == (f"x ({shown})" if shown else "x")


def test_no_ascii_units_left_on_a_run_figure(runs):
    _, a, _ = runs
    all_text = texts(draw_run(a.trajectory, a.survival, a.bond, a.provenance_notes()))
    joined = "\n".join(all_text)
    for ascii_unit in (r"\bum\b", r"\bus\b", r"1/s"):
        assert not re.search(ascii_unit, joined), (ascii_unit, [t for t in all_text if re.search(ascii_unit, t)])
    assert "x along the flow (µm)" in all_text and "s⁻¹" in joined


# --- format by extension, metadata --------------------------------------------------------------------------------


@pytest.mark.parametrize("ext", sorted(FIGURE_FORMATS))
def test_format_follows_the_extension_and_records_version_and_scenario(runs, monkeypatch, ext):
    folder, a, _ = runs
    out = folder / f"fig{ext}"
    res = invoke(folder, monkeypatch, "plot", "stiff_case.nc", "-o", out.name)
    assert res.exit_code == 0, res.output
    blob = out.read_bytes()
    software = f"tetherflow {tf.__version__}"
    radius = sf.loads(sf.example_text()).scenario.cell.radius_m  # what the scenario file asked for
    if ext == ".png":
        assert blob[:8] == MAGIC["png"]
        meta = Image.open(out).text
        assert meta["Software"] == software
        assert json.loads(meta["Description"])["cell"]["radius_m"] == radius
    elif ext == ".pdf":
        assert blob[:5] == MAGIC["pdf"] and blob.rstrip().endswith(b"%%EOF")
        assert f"/Creator ({software})".encode() in blob
        assert json.loads(pdf_string(blob, b"/Subject"))["cell"]["radius_m"] == radius
    else:
        root = ET.fromstring(blob)
        assert root.tag == "{http://www.w3.org/2000/svg}svg"
        ns = {"dc": "http://purl.org/dc/elements/1.1/"}
        assert root.find(".//dc:creator//dc:title", ns).text == software
        assert json.loads(root.find(".//dc:description", ns).text)["cell"]["radius_m"] == radius
    out.unlink()


@pytest.mark.parametrize("name", ["fig.jpg", "fig.eps", "fig", "fig.png.bak"])
def test_other_extensions_are_refused_before_any_work(runs, monkeypatch, name):
    folder, _, _ = runs
    before = sorted(p.name for p in folder.iterdir())
    # the result does not even exist: the output is checked first, so the message is about the extension
    res = invoke(folder, monkeypatch, "plot", "missing.nc", "-o", name)
    assert res.exit_code == 2
    line = one_error(res)
    assert f"--output = '{name}'" in line and ".png, .pdf, .svg" in line
    ext = name.rsplit(".", 1)[-1] if "." in name else ""
    assert (f"'.{ext}'" in line) if ext else ("no extension" in line)
    assert sorted(p.name for p in folder.iterdir()) == before
    with pytest.raises(ParameterError, match="extension '.tiff'"):
        check_figure_output(folder / "x.tiff")


# --- one panel ------------------------------------------------------------------------------------------------------


def test_one_panel_draws_exactly_the_runs_tension(runs, monkeypatch):
    folder, a, _ = runs
    traj = a.trajectory
    fig = draw_run(traj, a.survival, a.bond, panels=("tension",))
    titled = [ax for ax in fig.axes if ax.get_title()]
    assert [ax.get_title() for ax in titled] == ["force on the bond (stiff tether)"]
    (line,) = [ln for ln in titled[0].get_lines() if len(ln.get_xdata()) == traj.t.size]
    assert np.array_equal(line.get_ydata(), np.asarray(traj.tension) * 1e12)
    peak = float(np.max(traj.tension)) * 1e12
    assert f"peak {peak:.4g} pN" in texts(fig)
    res = invoke(folder, monkeypatch, "plot", "stiff_case.nc", "--panel", "survival", "-o", "s.png")
    assert res.exit_code == 0 and Image.open(folder / "s.png").size[0] < 1200  # one panel: a narrow figure
    (folder / "s.png").unlink()


@pytest.mark.parametrize("args, match", [
    (["stiff_case.nc", "--panel", "speed"], "--panel = 'speed' is not one of: forces, tension, path, survival"),
    (["pilus_case.nc", "--panel", "survival"], "'survival' needs a bond"),
    (["stiff_case.nc", "pilus_case.nc", "--panel", "forces"], "one run's force components"),
    (["stiff_case.nc", "pilus_case.nc", "--label", "A"], "--label given 1 time(s) for 2 result file(s)"),
    (["stiff_case.nc", "--x", "shear_rate"], "--x = 'shear_rate' is for sweep results"),
])
def test_bad_plot_options_one_line_no_file(runs, monkeypatch, args, match):
    folder, _, _ = runs
    before = sorted(p.name for p in folder.iterdir())
    res = invoke(folder, monkeypatch, "plot", *args, "-o", "bad.png")
    assert res.exit_code == 2
    assert match in one_error(res)
    assert sorted(p.name for p in folder.iterdir()) == before


# --- legends off the data -----------------------------------------------------------------------------------------


def _boxes(fig):
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    return r, [ax for ax in fig.axes if ax.get_visible()]


def test_legends_and_the_peak_label_stay_off_the_data(runs):
    _, a, b = runs
    for fig in (draw_run(a.trajectory, a.survival, a.bond), draw_run(b.trajectory),
                draw_run(a.trajectory, a.survival, a.bond, panels=("forces",)),
                draw_runs([a, b], ["A", "B"])):
        r, axes = _boxes(fig)
        legends = [leg for ax in axes if (leg := ax.get_legend()) is not None] + list(fig.legends)
        assert legends
        for leg in legends:
            lb = leg.get_window_extent(r)
            for ax in axes:
                assert not lb.overlaps(ax.get_window_extent(r)), (leg.get_texts()[0].get_text(), ax.get_title())
            for other in legends:
                assert other is leg or not lb.overlaps(other.get_window_extent(r))
        for ax in axes:
            for t in ax.texts:
                if t.get_text().startswith("peak "):
                    tb = t.get_window_extent(r)
                    box = ax.get_window_extent(r)
                    assert box.x0 <= tb.x0 and tb.x1 <= box.x1 and box.y0 <= tb.y0 and tb.y1 <= box.y1


# --- several runs -------------------------------------------------------------------------------------------------


def test_overlay_draws_each_run_under_its_label(runs, monkeypatch):
    folder, a, b = runs
    fig = draw_runs([a, b], ["stiff rod", "type 1 pilus"])
    tension_ax = next(ax for ax in fig.axes if ax.get_title().startswith("force on the bond"))
    assert [t.get_text() for t in tension_ax.get_legend().get_texts()] == ["stiff rod", "type 1 pilus"]
    scale = 1e3  # both runs end within a second: ms
    drawn = [ln for ln in tension_ax.get_lines() if len(ln.get_xdata()) > 2]
    for ln, run in zip(drawn, (a, b), strict=True):
        assert np.array_equal(ln.get_ydata(), np.asarray(run.trajectory.tension) * 1e12)
        assert np.array_equal(ln.get_xdata(), run.trajectory.t * scale)
    surv_ax = next(ax for ax in fig.axes if ax.get_title().startswith("survival"))
    assert [t.get_text() for t in surv_ax.get_legend().get_texts()] == ["stiff rod: fimh_mannose [synthetic]"]
    # the CLI: labels default to the file names, and the metadata lists each run's label and scenario
    res = invoke(folder, monkeypatch, "plot", "stiff_case.nc", "pilus_case.nc", "-o", "both.svg")
    assert res.exit_code == 0, res.output
    ns = {"dc": "http://purl.org/dc/elements/1.1/"}
    desc = json.loads(ET.parse(folder / "both.svg").getroot().find(".//dc:description", ns).text)
    assert [d["label"] for d in desc] == ["stiff_case", "pilus_case"]
    assert [d["scenario"]["tether"]["kind"] for d in desc] == ["stiff", "helix"]
    res = invoke(folder, monkeypatch, "plot", "stiff_case.nc", "pilus_case.nc", "--label", "A", "--label", "B",
                 "-o", "ab.png")
    assert res.exit_code == 0 and (folder / "ab.png").read_bytes()[:8] == MAGIC["png"]
    for f in ("both.svg", "ab.png"):
        (folder / f).unlink()


def test_overlay_of_a_bare_trajectory(runs):
    _, a, b = runs
    fig = draw_runs([Run.of(b.trajectory), a], ["pilus", "stiff"])
    assert sum(1 for ax in fig.axes if ax.get_title()) == 3  # tension, path, survival (a has a bond)
