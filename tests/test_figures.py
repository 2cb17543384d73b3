"""The paper's Figures 2-5: data layout, the physics the figures show, the paper's claims, files and the CLI.

The claims of the paper's Results for Figures 4-5 are tests. Where the presets as they stand do not reproduce a
claim, the test is ``xfail(strict=True)`` with the measured numbers and the parameter that decides it: the FimH
catch-bond values are [synthetic] (physics.md §5), so these are statements about that placeholder set, not about
the paper's model.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

import tetherflow as tf
from image_files import pdf_string
from tetherflow.cli import app
from tetherflow.reproduce.figures import (
    MAX_JSON_POINTS,
    crossing,
    crossing_bracket,
    figure_data,
    plot_figure,
)
from tetherflow.validation import ParameterError

runner = CliRunner()

#: Reduced Figure 5 grids (1/s): enough to see both survival drops, and the low-rate catch-bond dip in panel B.
FIG5_RATES = {
    "A": [100.0, 500.0, 700.0, 900.0, 1100.0, 1300.0, 1500.0, 2500.0],
    "B": [100.0, 1000.0, 2500.0, 3000.0, 5000.0, 6000.0, 8000.0],
}


@pytest.fixture(scope="module")
def fig2():
    return figure_data(2)


@pytest.fixture(scope="module")
def fig4():
    return figure_data(4)


@pytest.fixture(scope="module")
def fig5():
    return figure_data(5, shear_rates=FIG5_RATES)


def _curve(panel, model):
    (c,) = [c for c in panel["curves"] if c["model"] == model]
    return c


def _panel(data, letter):
    (p,) = [p for p in data["panels"] if p["panel"] == letter]
    return p


def _is_plain_json(obj) -> bool:
    """Only dict/list/str/float/int/bool/None (json.dumps would also accept numpy scalars via subclasses)."""
    if obj is None or isinstance(obj, bool | int | str):
        return True
    if isinstance(obj, float):
        return type(obj) is float
    if isinstance(obj, list):
        return all(_is_plain_json(x) for x in obj)
    if isinstance(obj, dict):
        return all(isinstance(k, str) and _is_plain_json(v) for k, v in obj.items())
    return False


# --- structure -------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "number, radius, length, rates", [(2, 1e-6, 2e-6, (10.0, 1e4)), (3, 5e-6, 10e-6, (10.0, 2000.0))]
)
def test_force_figures_structure(fig2, number, radius, length, rates):
    d = fig2 if number == 2 else figure_data(3)
    assert d["figure"] == number and d["preset"] == "zakrisson2015"
    assert _is_plain_json(d)
    json.dumps(d)
    assert [p["panel"] for p in d["panels"]] == ["A", "B"]
    for p, s in zip(d["panels"], rates, strict=True):
        assert p["shear_rate_1_s"] == s and p["radius_m"] == radius and p["tether_length_m"] == length
        assert [c["model"] for c in p["curves"]] == list(tf.VARIANTS)
        full = _curve(p, "full")
        assert p["peak_time_s"] == full["peak_time_s"]
        for c in p["curves"]:
            assert len(c["time_s"]) == len(c["tension_n"]) <= MAX_JSON_POINTS
            assert np.all(np.diff(c["time_s"]) > 0)
            assert c["stop_reason"] == "wall"
            assert max(c["tension_n"]) == c["peak_tension_n"]  # the downsampled curve keeps the peak


def test_figure2_peak_time_matches_paper(fig2):
    # paper: the dashed line in Fig 2A at ~110 ms; physics.md §9: 104.5 ms
    assert 0.100 < _panel(fig2, "A")["peak_time_s"] < 0.112


def test_figure4_structure_and_provenance(fig4):
    assert fig4["figure"] == 4 and _is_plain_json(fig4)
    assert [p["panel"] for p in fig4["panels"]] == ["A", "B", "C", "D"]
    expect = {"A": ("papg_galabiose", "stiff", "recalled"), "B": ("fimh_mannose", "stiff", "synthetic"),
              "C": ("fimh_mannose", "hookean", "synthetic"), "D": ("fimh_mannose", "helix", "synthetic")}
    for p in fig4["panels"]:
        bond, tether, tag = expect[p["panel"]]
        assert (p["bond"], p["tether"], p["provenance"]["bond"]["tag"]) == (bond, tether, tag)
        assert p["shear_rate_1_s"] == 2300.0 and p["radius_m"] == 1.5e-6 and p["tether_length_m"] == 3e-6
        assert [c["model"] for c in p["curves"]] == list(tf.VARIANTS)
        for c in p["curves"]:
            s = np.asarray(c["survival"])
            assert len(c["time_s"]) == s.size <= MAX_JSON_POINTS
            assert s[0] == 1.0 and np.all(np.diff(s) <= 1e-12) and np.all((s >= 0) & (s <= 1))
            assert c["survival_at_wall"] == pytest.approx(s[-1], abs=0)
            assert isinstance(c["reached_wall"], bool)
    assert _panel(fig4, "D")["provenance"]["tether"]["dx_ab_m"] == "recalled"


def test_figure5_structure(fig5):
    assert fig5["figure"] == 5 and _is_plain_json(fig5)
    assert [p["panel"] for p in fig5["panels"]] == ["A", "B"]
    for p in fig5["panels"]:
        assert [c["model"] for c in p["curves"]] == ["full", "stokes"]
        assert p["provenance"]["bond"]["tag"] in ("recalled", "synthetic")
        for c in p["curves"]:
            assert c["shear_rate"] == FIG5_RATES[p["panel"]]
            assert len(c["survival"]) == len(c["reached_wall"]) == len(c["shear_rate"])
            assert all(0.0 <= s <= 1.0 for s in c["survival"])
            assert c["s50_shear_rate"] == crossing(c["shear_rate"], c["survival"])
            if c["s50_shear_rate"] is not None:
                lo, hi = c["s50_bracket"]
                assert lo <= c["s50_shear_rate"] <= hi


def test_figure5_default_grid_is_linear_and_bounded():
    d = figure_data(5, n_rates=3, shear_rates={"B": [100.0, 8000.0]})
    assert _curve(_panel(d, "A"), "full")["shear_rate"] == [100.0, 1300.0, 2500.0]
    assert _curve(_panel(d, "B"), "stokes")["shear_rate"] == [100.0, 8000.0]


def test_crossing_interpolates_and_returns_none():
    assert crossing([1, 2, 3], [1.0, 0.8, 0.2]) == pytest.approx(2.5)
    assert crossing_bracket([1, 2, 3], [1.0, 0.8, 0.2]) == [2.0, 3.0]
    assert crossing([1, 2], [1.0, 0.9]) is None and crossing_bracket([1, 2], [0.4, 0.3]) is None


@pytest.mark.parametrize("bad", [1, 6, 9, "2", True])
def test_bad_figure_number(bad):
    with pytest.raises(ParameterError, match="figure"):
        figure_data(bad)


def test_bad_preset_and_variant():
    with pytest.raises(ParameterError, match="preset"):
        figure_data(2, preset="paper")
    with pytest.raises(ParameterError, match="variant"):
        figure_data(2, variants=("full", "no_magic"))


# --- physics of Figure 2 ---------------------------------------------------------------------------------------


def test_figure2_full_above_stokes_at_full_peak(fig2):
    for p in fig2["panels"]:
        tp = p["peak_time_s"]
        full, stokes = _curve(p, "full"), _curve(p, "stokes")
        assert tp <= stokes["time_s"][-1]
        f_full = np.interp(tp, full["time_s"], full["tension_n"])
        f_stokes = np.interp(tp, stokes["time_s"], stokes["tension_n"])
        assert f_full > f_stokes * 1.2  # "a few tens of percent lower" (paper); Table 1: 32-38 %


def test_figure2_stokes_peak_is_closed_form(fig2):
    # Stokes drag on a stiff tether: T = 6 pi eta r R S sin(theta) cos(theta), maximal (= half) at 45 degrees
    eta = tf.Fluid().viscosity_pa_s
    for p in fig2["panels"]:
        r = p["radius_m"]
        big_r = p["tether_length_m"] + r
        expected = 6 * math.pi * eta * r * big_r * p["shear_rate_1_s"] / 2
        peak = _curve(p, "stokes")["peak_tension_n"]
        assert peak == pytest.approx(expected, rel=0.01)
        # and it is reached when tan(theta) = S t = 1
        assert _curve(p, "stokes")["peak_time_s"] * p["shear_rate_1_s"] == pytest.approx(1.0, rel=0.01)


# --- the paper's claims for Figure 4 (S = 2300 1/s) -------------------------------------------------------------


def _at_wall(data, letter):
    return {c["model"]: c["survival_at_wall"] for c in _panel(data, letter)["curves"]}


def test_figure4_every_cell_reaches_the_wall(fig4):
    for p in fig4["panels"]:
        for c in p["curves"]:
            assert c["reached_wall"], (p["panel"], c["model"], c["stop_reason"])


def test_figure4A_slip_bond_breaks_before_the_wall_except_stokes(fig4):
    s = _at_wall(fig4, "A")
    for model, v in s.items():
        if model != "stokes":
            assert v < 0.01, (model, v)


@pytest.mark.xfail(
    strict=True,
    reason="measured full 0.628 (no_inertia 0.632, no_buoyancy 0.628, no_lift 0.634, no_basset 0.869) at the wall, "
    "not ~0: the full run peaks at 230 pN, where the [synthetic] FimH set activates the bond into state 2 "
    "(k_12 overtakes k_1U above ~24 pN) and state 2's unbinding k_2U = 4.3e-6 exp(F 0.35 nm/kBT) is only ~1e3 1/s "
    "over the ~1 ms at high force; k_2U0 / x_2U of the synthetic set decide it (physics.md §5)",
)
def test_figure4B_catch_stiff_full_breaks_before_the_wall(fig4):
    assert _at_wall(fig4, "B")["full"] < 0.01


def test_figure4B_catch_stiff_without_normal_correction_survives(fig4):
    s = _at_wall(fig4, "B")
    assert s["no_normal"] > 0.9 and s["stokes"] > 0.9


@pytest.mark.xfail(
    strict=True,
    reason="measured full 0.347 (no_basset 0.729, no_normal 0.982, stokes 0.995) at the wall, not ~0: the same "
    "[synthetic] FimH state-2 unbinding (k_2U0 = 4.3e-6 1/s, x_2U = 0.35 nm) decides it (physics.md §5)",
)
def test_figure4C_catch_hookean_full_breaks_before_the_wall(fig4):
    assert _at_wall(fig4, "C")["full"] < 0.01


def test_figure4C_catch_hookean_without_normal_correction_survives(fig4):
    s = _at_wall(fig4, "C")
    assert s["no_normal"] > 0.9 and s["stokes"] > 0.9


def test_figure4D_type1_pilus_keeps_every_variant_attached(fig4):
    for model, v in _at_wall(fig4, "D").items():
        assert v > 0.99, (model, v)


def test_figure4D_pilus_takes_longer_to_reach_the_wall(fig4):
    # paper: "the time needed to reach the surface is ~2 times longer" with the helix-like tether
    t_stiff = _curve(_panel(fig4, "B"), "full")["end_time_s"]
    t_helix = _curve(_panel(fig4, "D"), "full")["end_time_s"]
    assert t_helix > 1.5 * t_stiff


# --- Figure 5 ----------------------------------------------------------------------------------------------------


def test_figure5A_survival_non_increasing_in_shear_rate(fig5):
    for c in _panel(fig5, "A")["curves"]:
        assert np.all(np.diff(c["survival"]) <= 1e-9), (c["model"], c["survival"])


@pytest.mark.xfail(
    strict=True,
    reason="measured full survival 0.943 at 100 1/s but 0.994 at 1000 1/s (stokes 0.971 -> 0.998): a catch bond "
    "lives longer under force, and at low shear the cell takes ~40 ms to reach the wall in state 1, unbinding at "
    "k_1U0 = 1.0 1/s; the [synthetic] k_1U0 and the start in state 1 (fimh_mannose initial='state1') decide it",
)
def test_figure5B_survival_non_increasing_in_shear_rate(fig5):
    for c in _panel(fig5, "B")["curves"]:
        assert np.all(np.diff(c["survival"]) <= 1e-9), (c["model"], c["survival"])


def test_figure5A_full_never_above_stokes(fig5):
    p = _panel(fig5, "A")
    full, stokes = np.asarray(_curve(p, "full")["survival"]), np.asarray(_curve(p, "stokes")["survival"])
    assert np.all(full <= stokes + 1e-12)


def test_figure5_both_models_drop_through_one_half_full_first(fig5):
    for p in fig5["panels"]:
        s_full = _curve(p, "full")["s50_shear_rate"]
        s_stokes = _curve(p, "stokes")["s50_shear_rate"]
        assert s_full is not None and s_stokes is not None
        assert s_full < s_stokes  # Stokes overestimates survival over a range of shear rates (paper)


# --- files and CLI -------------------------------------------------------------------------------------------------


def test_plot_figure_writes_png_and_pdf_atomically(tmp_path, fig2):
    out = tmp_path / "f2.png"
    written = plot_figure(2, out, pdf=True, data=fig2)
    assert written == [out, tmp_path / "f2.pdf"]
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "f2.pdf").read_bytes()[:5] == b"%PDF-"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f2.pdf", "f2.png"]  # no temporary files left


def test_plot_figure_failure_leaves_no_file(tmp_path, fig2):
    bad = {**fig2, "panels": [{"broken": True}]}
    with pytest.raises(KeyError):
        plot_figure(2, tmp_path / "f.png", pdf=True, data=bad)
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ParameterError, match="does not exist"):
        plot_figure(2, tmp_path / "nope" / "f.png", data=fig2)


def test_cli_figure_writes_png(tmp_path):
    out = tmp_path / "tmp" / "x.png"
    out.parent.mkdir()
    res = runner.invoke(app, ["figure", "2", "--output", str(out)])
    assert res.exit_code == 0, res.output
    assert out.exists() and out.stat().st_size > 1000
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_cli_figure_json_is_one_object(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, ["figure", "3", "--json"])
    assert res.exit_code == 0, res.output
    obj = json.loads(res.stdout)
    assert obj["figure"] == 3 and [p["panel"] for p in obj["panels"]] == ["A", "B"]
    assert (tmp_path / "figure3.png").stat().st_size > 0


@pytest.mark.parametrize("args", [["figure", "9"], ["figure", "2", "--preset", "paper"],
                                  ["figure", "2", "--output", "x.jpg"], ["figure", "2", "--output", "no/x.png"]])
def test_cli_bad_figure_one_line_exit_2_no_file(tmp_path, monkeypatch, args):
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, args)
    assert res.exit_code == 2
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert "Traceback" not in res.output
    assert list(tmp_path.iterdir()) == []


# --- talk and paper output (issue 13, item 3): the format by the extension, metadata, symbols, legends ------------


@pytest.mark.parametrize("ext", [".png", ".pdf", ".svg"])
def test_plot_figure_format_by_extension_with_provenance(tmp_path, fig5, ext):
    import xml.etree.ElementTree as ET

    from PIL import Image

    out = tmp_path / f"f5{ext}"
    assert plot_figure(5, out, data=fig5) == [out]
    blob = out.read_bytes()
    software = f"tetherflow {tf.__version__}"
    if ext == ".png":
        assert blob[:8] == b"\x89PNG\r\n\x1a\n"
        meta = Image.open(out).text
        assert meta["Software"] == software
        desc = json.loads(meta["Description"])
    elif ext == ".pdf":
        assert blob[:5] == b"%PDF-" and f"/Creator ({software})".encode() in blob
        desc = json.loads(pdf_string(blob, b"/Subject"))
    else:
        root = ET.fromstring(blob)
        ns = {"dc": "http://purl.org/dc/elements/1.1/"}
        assert root.find(".//dc:creator//dc:title", ns).text == software
        desc = json.loads(root.find(".//dc:description", ns).text)
    assert desc["figure"] == 5 and desc["preset"] == "zakrisson2015"
    assert [p["shear_rate_range"] for p in desc["panels"]] == [[100.0, 2500.0], [100.0, 8000.0]]  # FIGURE5_PANELS
    assert sorted(p.name for p in tmp_path.iterdir()) == [out.name]


def test_plot_figure_refuses_other_extensions_before_any_work(tmp_path, monkeypatch):
    import tetherflow.reproduce.figures as figures

    def no_work(*a, **k):
        raise AssertionError("computed")

    monkeypatch.setattr(figures, "figure_data", no_work)
    with pytest.raises(ParameterError, match=r"output = '.*f\.eps' has extension '\.eps': .* \.png, \.pdf, \.svg"):
        plot_figure(2, tmp_path / "f.eps")
    res = runner.invoke(app, ["figure", "5", "-o", str(tmp_path / "f.gif")])
    assert res.exit_code == 2 and "extension '.gif'" in res.stderr
    assert list(tmp_path.iterdir()) == []


def test_figures_use_unit_symbols_and_keep_legends_off_the_data(fig2, fig5):
    from matplotlib.text import Text

    from tetherflow.reproduce.figures import draw_figure

    for data in (fig2, fig5):
        fig = draw_figure(data)
        fig.canvas.draw()
        r = fig.canvas.get_renderer()
        text = "\n".join(t.get_text() for t in fig.findobj(Text))
        assert "s⁻¹" in text and "µm" in text
        assert " um" not in text and "1/s" not in text and "$" not in text
        axes = [ax for ax in fig.axes if ax.get_visible() and ax.get_label() != "<colorbar>"]
        (leg,) = fig.legends
        for ax in axes:
            assert not leg.get_window_extent(r).overlaps(ax.get_window_extent(r))
            assert ax.get_legend() is None
        foot = [t for t in fig.texts if t.get_text().startswith("Parameters tagged")]
        for t in foot:  # the provenance note sits below the legend
            assert t.get_window_extent(r).y1 <= leg.get_window_extent(r).y0
