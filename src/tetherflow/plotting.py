"""Pictures of saved runs, and the one matplotlib style every tetherflow figure uses.

:func:`draw_run` returns a matplotlib ``Figure`` (Agg canvas, no pyplot state) of one run: force components, tether
tension (with S(t)), the cell's path and bond survival, or any one of these panels (:data:`PANELS`);
:func:`draw_runs` overlays several runs; :func:`plot_run` and :func:`plot_runs` write them atomically
(``tetherflow plot a.nc b.nc --label A --label B``), in the format the file name's extension says
(:data:`FIGURE_FORMATS`: PNG, PDF or SVG), with the package version and the scenario in the file's metadata. The
survival panel appears when the run has a bond (a ``[bond]`` section in its scenario file) or when a bond is passed
in; its provenance tag ([recalled], [synthetic]) is printed on the figure.

Shared by ``tetherflow plot``, ``tetherflow figure`` (:mod:`tetherflow.reproduce.figures`) and sweep plots
(:mod:`tetherflow.sweep.view`): :func:`style` (the rcParams), :func:`unit_symbol` / :func:`axis_label` (units as
typeset, µm, µs, s⁻¹), :func:`check_figure_output` (the extension decides the format, checked before any work),
:func:`new_figure` and :func:`save_image`. Legends sit outside the data (below each panel or beside it).
"""

from __future__ import annotations

import contextlib
import json
from pathlib import Path

import numpy as np

from ._io import check_output, save_figure
from ._version import __version__
from .result import Trajectory
from .run import Run, provenance_notes, survival_along
from .validation import ParameterError

#: Image formats by file extension (``-o fig.pdf``); anything else is refused before work starts.
FIGURE_FORMATS = {".png": "png", ".pdf": "pdf", ".svg": "svg"}

#: The panels of a run's figure, in their order on the page (``--panel``).
PANELS = ("forces", "tension", "path", "survival")

#: The one matplotlib style of tetherflow's figures (rcParams, applied with :func:`style`).
STYLE = {
    "font.family": "DejaVu Sans",  # ships with matplotlib; has µ, ⁻, ¹, ², ³
    "font.size": 9.0,
    "axes.titlesize": 9.0,
    "axes.labelsize": 9.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "legend.fontsize": 7.5,
    "legend.frameon": False,
    "figure.titlesize": 10.0,
    "axes.grid": True,
    "grid.alpha": 0.25,
    "grid.linewidth": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "lines.linewidth": 1.4,
    "savefig.dpi": 150,
    "pdf.fonttype": 42,  # TrueType in PDF: text stays editable in a journal's tools
    "svg.fonttype": "none",  # text as text in SVG
    "svg.hashsalt": "tetherflow",  # the same figure gives the same SVG
}

#: Units as written in tetherflow's files and messages -> as typeset on a figure.
UNIT_SYMBOLS = {
    "um": "µm", "us": "µs", "1/s": "s⁻¹", "pN/um": "pN/µm", "pN/nm": "pN/nm", "kg/m^3": "kg/m³", "m/s^2": "m/s²",
    "m^2": "m²", "um^2": "µm²", "1/um^2": "µm⁻²", "1/um": "µm⁻¹", "mPa*s": "mPa·s", "mPa s": "mPa·s", "Pa s": "Pa·s",
    "1": "", "": "",
}

#: Line colours of overlaid runs, in order (the matplotlib "tab10" colours, red kept for the single-run tension).
RUN_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
               "#bcbd22", "#17becf")

#: Line styles and markers cycled with the colours, so that overlapping lines stay distinguishable.
LINE_STYLES = ("-", "--", "-.", ":")
MARKERS = ("o", "s", "^", "D", "v", "P")

#: Force components drawn in the forces panel: (label, x column, y column, colour); a column may be None.
COMPONENTS = (
    ("drag", "drag_x", "drag_y", "#1f77b4"),
    ("lift", None, "lift_y", "#17becf"),
    ("buoyancy − weight", None, "buoyancy_y", "#9467bd"),
    ("Basset", "basset_x", "basset_y", "#2ca02c"),
    ("added mass", "added_mass_x", "added_mass_y", "#ff7f0e"),
    ("inertia (m a)", "inertia_x", "inertia_y", "#8c564b"),
)


# ---------------------------------------------------------------------------------------------------------------
# the shared style and helpers
# ---------------------------------------------------------------------------------------------------------------


@contextlib.contextmanager
def style():
    """Draw and save inside this context: tetherflow's rcParams (:data:`STYLE`), restored afterwards."""
    import matplotlib  # (imported here: matplotlib takes ~0.3 s)

    with matplotlib.rc_context(STYLE):
        yield


def unit_symbol(unit: str) -> str:
    """A unit as typeset: ``um`` -> ``µm``, ``us`` -> ``µs``, ``1/s`` -> ``s⁻¹`` (others unchanged)."""
    u = str(unit).strip()
    return UNIT_SYMBOLS.get(u, u.replace("um", "µm").replace("us", "µs"))


def apply_title(fig, title: str | None):
    """Replace a figure's title (its suptitle) by ``title`` (``tetherflow plot --title``); None keeps the drawn
    one, an empty string removes it."""
    if title is None:
        return fig
    if fig._suptitle is not None and not title:
        fig._suptitle.remove()
        fig._suptitle = None
    elif title:
        fig.suptitle(title)
    return fig


#: Axis names of many-bond sweeps (their paths in an [adhesion] table) as words for axis labels.
_AXIS_WORDS = {"adhesion.ligands.density": "ligand density", "adhesion.receptors.count": "receptors on the cell",
               "adhesion.linker.stiffness": "linker stiffness", "adhesion.linker.rest_length": "linker rest length",
               "adhesion.kinetics.on_rate": "on-rate", "adhesion.kinetics.bond": "bond", "adhesion.seed": "seed"}


def axis_words(name: str) -> str:
    """A sweep dimension's name as words for an axis label: ``shear_rate`` -> ``shear rate``,
    ``adhesion.ligands.density`` -> ``ligand density`` (other many-bond paths: their last two parts)."""
    if name in _AXIS_WORDS:
        return _AXIS_WORDS[name]
    if name.startswith("adhesion.") and name.count(".") >= 2:
        return " ".join(name.split(".")[-2:]).replace("_", " ")
    return name.replace("_", " ")


def axis_label(what: str, unit: str = "") -> str:
    """``"shear rate", "1/s"`` -> ``"shear rate (s⁻¹)"``; no parentheses for a dimensionless quantity."""
    u = unit_symbol(unit)
    return f"{what} ({u})" if u else what


def time_scale(t_end_s: float) -> tuple[float, str]:
    """(factor from seconds, unit) for a time axis that ends at ``t_end_s``: µs, ms or s."""
    if t_end_s < 1e-3:
        return 1e6, "µs"
    if t_end_s < 1.0:
        return 1e3, "ms"
    return 1.0, "s"


def check_figure_output(path, option: str = "--output") -> tuple[Path, str]:
    """(path, format) of an image to write: the extension must be one of :data:`FIGURE_FORMATS` and the folder
    writable, checked before any work starts (one-line :class:`ParameterError` otherwise)."""
    path = Path(path)
    ext = path.suffix.lower()
    if ext not in FIGURE_FORMATS:
        shown = f"extension {ext!r}" if ext else "no extension"
        raise ParameterError(f"{option} = {str(path)!r} has {shown}: a figure is written as "
                             f"{', '.join(FIGURE_FORMATS)} (the extension picks the format)")
    return check_output(path, ext, option), FIGURE_FORMATS[ext]


def new_figure(width_in: float, height_in: float, dpi: int = 120, layout: str | None = "constrained"):
    """A ``Figure`` with an Agg canvas (no pyplot state) and constrained layout, which keeps legends placed
    outside the axes on the page; call it inside :func:`style`. ``layout=None``: no layout engine (the figure
    places its axes itself, e.g. by ``tight_layout``)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # (imported here: matplotlib takes ~0.3 s)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=dpi, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def legend_below(ax, ncol: int = 3, handles=None, labels=None):
    """A legend under the axes' x label, outside the data."""
    kw = {} if handles is None else {"handles": handles, "labels": labels}
    return ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=ncol, borderaxespad=0.0, **kw)


#: Footer text: font size (points) and line height (times the font size).
FOOTER_POINTS = 6.5
_FOOTER_LINE = 1.4


def _footer_height(fig, lines) -> float:
    """The figure fraction the footer ``lines`` take (long lines wrap)."""
    if not lines:
        return 0.0
    width_pt = fig.get_figwidth() * 72 * 0.96
    per_line = max(20, int(width_pt / (0.56 * FOOTER_POINTS)))  # characters per line (DejaVu Sans, average)
    n = sum(-(-len(s) // per_line) for s in lines)
    return (n * FOOTER_POINTS * _FOOTER_LINE + 6) / (72 * fig.get_figheight())


def footer(fig, lines, legend=None) -> None:
    """Notes (provenance tags, warnings) as small grey text under everything else, and optionally a figure legend
    (``legend``: a dict of :meth:`Figure.legend` keywords) just above them, under the panels: the layout keeps the
    room both need (long lines wrap), so neither runs into the data nor into each other."""
    lines = [s for s in lines if s]
    height = _footer_height(fig, lines)
    if lines:
        fig.text(0.5, 0.004, "\n".join(lines), ha="center", va="bottom", fontsize=FOOTER_POINTS, color="0.3",
                 wrap=True)
    if legend is not None:
        leg = fig.legend(loc="lower center", bbox_to_anchor=(0.5, height), bbox_transform=fig.transFigure,
                         **legend)
        leg.set_in_layout(False)  # placed here, not by the layout engine
        r = fig.canvas.get_renderer()
        height += leg.get_window_extent(r).height / fig.bbox.height + 0.01
    if height:
        fig.get_layout_engine().set(rect=(0, height, 1, 1 - height))


def image_metadata(description, title: str = "", version: str | None = None) -> dict:
    """Metadata for an image file: the package version (``Software``; ``version``: that of the result drawn, if
    not this one) and a JSON ``Description`` (the scenario or the figure's parameters);
    :func:`tetherflow._io.save_figure` puts it in PNG text chunks or the PDF/SVG document information."""
    meta = {"Software": f"tetherflow {__version__ if version is None else version}",
            "Description": description if isinstance(description, str) else json.dumps(description)}
    if title:
        meta["Title"] = title
    return meta


def save_image(fig, path, metadata: dict | None = None) -> Path:
    """Save a figure atomically (no partial file on failure) in the format of its extension (PNG, PDF, SVG);
    ``metadata`` (:func:`image_metadata`) goes into the PNG text chunks or the PDF/SVG document information."""
    path, fmt = check_figure_output(path, "output")
    with style():
        return save_figure(fig, [(path, fmt)], metadata)[0]


# ---------------------------------------------------------------------------------------------------------------
# the panels of one run
# ---------------------------------------------------------------------------------------------------------------


def _forces_panel(ax, traj, ts, tu, below: bool):
    from matplotlib.lines import Line2D  # (imported here: matplotlib takes ~0.3 s)

    t = traj.t * ts
    handles, labels = [], []
    for label, cx, cy, color in COMPONENTS:
        drawn = False
        for col, ls in ((cx, "-"), (cy, "--")):
            if col is None or col not in traj.data:
                continue
            v = np.asarray(traj[col]) * 1e12
            if not np.any(np.abs(v[np.isfinite(v)]) > 0):
                continue
            ax.plot(t, v, color=color, ls=ls, lw=1.2)
            drawn = True
        if drawn:
            handles.append(Line2D([], [], color=color, lw=2.0))
            labels.append(label)
    handles += [Line2D([], [], color="0.3", ls="-", lw=1.2), Line2D([], [], color="0.3", ls="--", lw=1.2)]
    labels += ["x (along the flow)", "y (normal to the wall)"]
    ax.axhline(0, color="0.6", lw=0.6)
    ax.set_xlabel(axis_label("time", tu))
    ax.set_ylabel(axis_label("force on the cell", "pN"))
    ax.set_title("fluid force components")
    if below:
        legend_below(ax, 3, handles, labels)
    else:
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)


def _peak_mark(ax, t_peak, f_peak, t_lo, t_hi, color, text):
    """Mark the peak and write its value just above it (head room is added so the text stays inside the axes and
    off the curve; legends are outside the axes, so nothing else is there)."""
    ax.plot([t_peak], [f_peak], "o", color=color, ms=4, zorder=6)
    lo, hi = ax.get_ylim()
    if f_peak > 0:
        ax.set_ylim(lo, max(hi, f_peak + 0.14 * (f_peak - min(lo, 0.0))))
    frac = (t_peak - t_lo) / max(t_hi - t_lo, 1e-300)
    ha = "left" if frac < 0.25 else "right" if frac > 0.75 else "center"
    ax.annotate(text, xy=(t_peak, f_peak), xytext=(0, 6), textcoords="offset points", ha=ha, va="bottom",
                fontsize=7.5, color=color)


def _rate_twin(ax, traj_list, ts, colours):
    """S(t) of the runs whose flow is not constant, on a right-hand axis (dotted); None if all are constant."""
    flows = [(tr, c) for tr, c in zip(traj_list, colours, strict=True) if not tr.scenario.flow.is_constant]
    if not flows:
        return None
    ax2 = ax.twinx()
    for tr, c in flows:
        ax2.plot(tr.t * ts, tr.scenario.flow.rate_at(tr.t), color=c if len(traj_list) > 1 else "0.35", lw=1.0,
                 ls=":")
    ax2.set_ylabel(axis_label("shear rate S(t), dotted", "1/s"), color="0.35")
    ax2.tick_params(colors="0.35")
    ax2.spines["right"].set_visible(True)
    ax2.grid(False)
    ax2.set_ylim(bottom=0)
    return ax2


def _tension_panel(ax, traj, ts, tu):
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    t = traj.t * ts
    f = np.asarray(traj.tension) * 1e12
    ax.plot(t, f, color="#d62728", lw=1.6)
    handles, labels = [Line2D([], [], color="#d62728", lw=1.6)], ["tension"]
    fin = np.isfinite(f)
    neg = f < -1e-6 * float(np.max(np.abs(f[fin]), initial=0.0))  # (not the round-off of a rod at rest)
    if neg.any():
        ax.fill_between(t, f, 0, where=neg, color="#d62728", alpha=0.25, lw=0)
        handles.append(Patch(color="#d62728", alpha=0.25, lw=0))
        labels.append("compression")
    tp, fp = traj.peak()
    if np.isfinite(fp):
        _peak_mark(ax, tp * ts, fp * 1e12, float(t[0]), float(t[-1]), "#d62728", f"peak {fp * 1e12:.4g} pN")
    ax.set_xlabel(axis_label("time", tu))
    ax.set_ylabel(axis_label("tether tension", "pN"))
    ax.set_title(f"force on the bond ({traj.scenario.tether.kind} tether)")
    if _rate_twin(ax, [traj], ts, ["0.35"]) is not None:
        handles.append(Line2D([], [], color="0.35", lw=1.0, ls=":"))
        labels.append("S(t), right axis")
    legend_below(ax, 3, handles, labels)


def _path_limits(paths):
    lo, hi, top = np.inf, -np.inf, 0.0
    for x, y, r in paths:
        fin = np.isfinite(x) & np.isfinite(y)
        lo = min(lo, -r, float(np.min(x[fin], initial=0)) - r)
        hi = max(hi, r, float(np.max(x[fin], initial=0)) + r)
        top = max(top, float(np.max(y[fin], initial=0)) + r, 2 * r)
    return lo, hi, top


def _path_panel(ax, runs, labels, colours, below: bool):
    """The cell's centre from start to end; the cell drawn at both ends; the anchor, the wall and the stop height."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    paths = []
    handles, names = [], []
    one = len(runs) == 1
    for traj, label, c in zip(runs, labels, colours, strict=True):
        r = traj.scenario.cell.radius_m * 1e6
        x, y = np.asarray(traj["x"]) * 1e6, np.asarray(traj["y"]) * 1e6
        paths.append((x, y, r))
        ax.plot(x, y, color=c, lw=1.4)
        handles.append(Line2D([], [], color=c, lw=1.4))
        names.append("centre" if one else label)
        for i, alpha, what in ((0, 0.45, "start"), (-1, 0.75, "end")):
            if np.isfinite(x[i]) and np.isfinite(y[i]):
                ax.add_patch(Circle((x[i], y[i]), r, fill=False, color=c, alpha=alpha, lw=1.0))
                ax.plot([0, x[i]], [0, y[i]], color=c if not one else "0.3", lw=0.8, alpha=alpha)
                if one:
                    ax.annotate(what, (x[i], y[i]), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.plot([0], [0], "k^", ms=6, zorder=6)
    handles.append(Line2D([], [], color="k", marker="^", ls="none", ms=6))
    names.append("anchor")
    lo, hi, top = _path_limits(paths)
    ax.axhspan(-0.08 * top, 0, color="0.8", lw=0)
    radii = sorted({r for _, _, r in paths})
    for r in radii:
        ax.axhline(1.2 * r, color="0.5", ls="--", lw=0.8)
    handles.append(Line2D([], [], color="0.5", ls="--", lw=0.8))
    names.append("stop height 1.2 r")
    ax.set_xlim(lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
    ax.set_ylim(-0.08 * top, top * 1.08)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(axis_label("x along the flow", "um"))
    ax.set_ylabel(axis_label("y above the wall", "um"))
    if one:
        traj = runs[0]
        ax.set_title(f"path of the cell (r = {radii[0]:g} µm), stop: {traj.stop_reason}")
    else:
        ax.set_title("path of the cell's centre")
    if below:
        legend_below(ax, 3 if one else 2, handles, names)
    else:
        ax.legend(handles, names, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)


def _survival_limits(ax, curves):
    lows = [float(np.min(s[np.isfinite(s)])) for s in curves if np.isfinite(s).any()]
    lowest = min(lows) if lows else 0.0
    if lowest > 0.9:  # stretch the axis so the decay can be read
        pad = max(0.1 * (1 - lowest), 1e-6)
        ax.set_ylim(lowest - pad, 1 + pad)
        ax.ticklabel_format(axis="y", useOffset=False)
    else:
        ax.set_ylim(-0.03, 1.05)


def _end_mark(ax, traj, t, s, color, annotate: bool):
    fin = np.isfinite(s)
    if not fin.any():
        return
    i = int(np.flatnonzero(fin)[-1])
    wall = traj.stop_reason == "wall"
    ax.plot([t[i]], [s[i]], "o" if wall else "x", color=color, ms=5, zorder=6)
    if annotate:
        ax.annotate(f"{s[i]:.4g} at the {'wall' if wall else 'end'}", (t[i], s[i]), fontsize=7.5,
                    xytext=(-6, 8), textcoords="offset points", ha="right")


def _band_fill(ax, t, band, color, label: bool):
    """Shade a run's survival band (:class:`~tetherflow.run.SurvivalBand`) between its lower and upper series."""
    lo, hi = np.asarray(band.lower_series, dtype=float), np.asarray(band.upper_series, dtype=float)
    ok = np.isfinite(lo) & np.isfinite(hi)
    return ax.fill_between(t[ok], lo[ok], hi[ok], color=color, alpha=0.22, lw=0, zorder=1,
                           label=(f"{100 * band.level:g} % band, from {band.source}" if label else None))


def _survival_panel(ax, traj, survival, bond, ts, tu, band=None):
    t = traj.t * ts
    s = np.asarray(survival, dtype=float)
    curves = [s]
    if band is not None:
        _band_fill(ax, t, band, "#1f77b4", True)
        curves += [np.asarray(band.lower_series, dtype=float)]
        ax.legend(loc="lower left", fontsize=7.5)
    ax.plot(t, s, color="black", lw=1.6)
    _end_mark(ax, traj, t, s, "black", True)
    _survival_limits(ax, curves)
    name = getattr(bond, "name", "bond")
    tag = getattr(bond, "provenance", "")
    ax.set_title(f"survival of the bond {name}" + (f" [{tag}]" if tag in ("recalled", "synthetic") else ""))
    ax.set_xlabel(axis_label("time", tu))
    ax.set_ylabel("survival probability")


def _layout(n: int):
    """(width, height in inches, rows, columns) for n panels."""
    return {1: (6.4, 4.6, 1, 1), 2: (11.0, 4.8, 1, 2), 3: (15.0, 5.0, 1, 3), 4: (11.5, 9.4, 2, 2)}[n]


def check_panels(panels, has_survival: bool, option: str = "--panel") -> tuple:
    """The panels to draw: None means all that apply; a name not in :data:`PANELS`, or survival without a bond,
    is refused."""
    if panels is None:
        return tuple(p for p in PANELS if p != "survival" or has_survival)
    panels = (panels,) if isinstance(panels, str) else tuple(panels)
    for p in panels:
        if p not in PANELS:
            raise ParameterError(f"{option} = {p!r} is not one of: {', '.join(PANELS)}")
    if "survival" in panels and not has_survival:
        raise ParameterError(f"{option} = 'survival' needs a bond: the run has none (give --bond PRESET)")
    if len(set(panels)) != len(panels):
        raise ParameterError(f"{option} names a panel twice: {', '.join(panels)}")
    return tuple(p for p in PANELS if p in panels)


def _suptitle(traj, narrow: bool = False) -> str:
    sc = traj.scenario
    fl = sc.flow
    srate = f"S = {fl.shear_rate_1_s:g} s⁻¹" if fl.is_constant else f"S(t) up to {fl.max_rate_1_s:g} s⁻¹"
    return (f"tetherflow {traj.version}: preset {sc.preset}, {srate}," + ("\n" if narrow else " ")
            + f"r = {sc.cell.radius_m * 1e6:g} µm, L = {sc.tether.length_m * 1e6:g} µm {sc.tether.kind} tether")


def draw_run(traj, survival=None, bond=None, notes=(), panels=None, band=None):
    """A ``Figure`` of one trajectory: forces, tension (and S(t)), path, and survival when ``survival`` is given
    (with its band shaded when ``band``, a :class:`~tetherflow.run.SurvivalBand`, is given); ``panels`` (names
    from :data:`PANELS`) draws only those."""
    panels = check_panels(panels, survival is not None, "panels")
    ts, tu = time_scale(float(traj.t[-1]) if len(traj.t) else 1.0)
    w, h, nr, nc = _layout(len(panels))
    with style():
        fig = new_figure(w, h)
        axes = np.atleast_1d(fig.subplots(nr, nc)).ravel()
        below = len(panels) > 1
        for ax, p in zip(axes, panels, strict=True):
            if p == "forces":
                _forces_panel(ax, traj, ts, tu, below)
            elif p == "tension":
                _tension_panel(ax, traj, ts, tu)
            elif p == "path":
                _path_panel(ax, [traj], ["centre"], ["#1f77b4"], below)
            else:
                _survival_panel(ax, traj, survival, bond, ts, tu, band)
        fig.suptitle(_suptitle(traj, narrow=len(panels) == 1))
        foot = ["; ".join(notes)] if notes else []
        if traj.warnings:
            foot.append(f"{len(traj.warnings)} validity warning(s): see tetherflow info")
        footer(fig, foot)
    return fig


# ---------------------------------------------------------------------------------------------------------------
# several runs on one figure
# ---------------------------------------------------------------------------------------------------------------


def draw_runs(runs, labels, panels=None):
    """A ``Figure`` overlaying several runs (:class:`~tetherflow.run.Run` objects, one colour each, named by
    ``labels``): tension (with S(t) where it varies), path, and survival for the runs that have a bond. The forces
    panel shows one run's components and is refused here."""
    runs = [Run.of(r) if isinstance(r, Trajectory) else r for r in runs]
    if len(runs) < 1 or len(labels) != len(runs):
        raise ParameterError(f"labels: {len(labels)} label(s) for {len(runs)} run(s): give one per run")
    has_surv = any(r.survival is not None for r in runs)
    if panels is None:
        panels = ("tension", "path") + (("survival",) if has_surv else ())
    panels = check_panels(panels, has_surv, "panels")
    if "forces" in panels:
        raise ParameterError("--panel = 'forces' draws one run's force components: give one result file, or "
                             "--panel tension, path or survival to overlay several")
    trajs = [r.trajectory for r in runs]
    colours = [RUN_COLOURS[i % len(RUN_COLOURS)] for i in range(len(runs))]
    t_end = max((float(tr.t[-1]) for tr in trajs if len(tr.t)), default=1.0)
    ts, tu = time_scale(t_end)
    w, h, nr, nc = _layout(len(panels))
    from matplotlib.lines import Line2D

    run_handles = [Line2D([], [], color=c, lw=1.6) for c in colours]
    with style():
        fig = new_figure(w, h + 0.25 * (len(runs) // 4))
        axes = np.atleast_1d(fig.subplots(nr, nc)).ravel()
        for ax, p in zip(axes, panels, strict=True):
            if p == "tension":
                for tr, c in zip(trajs, colours, strict=True):
                    ax.plot(tr.t * ts, np.asarray(tr.tension) * 1e12, color=c, lw=1.5)
                    tp, fp = tr.peak()
                    if np.isfinite(fp):
                        ax.plot([tp * ts], [fp * 1e12], "o", color=c, ms=4, zorder=6)
                twin = _rate_twin(ax, trajs, ts, colours)
                ax.set_xlabel(axis_label("time", tu))
                ax.set_ylabel(axis_label("tether tension", "pN"))
                ax.set_title("force on the bond (dots: peaks)" + ("; S(t) dotted, right axis" if twin else ""))
                legend_below(ax, 2, run_handles, list(labels))
            elif p == "path":
                _path_panel(ax, trajs, list(labels), colours, True)
            else:
                hs, ls = [], []
                for r, lab, c in zip(runs, labels, colours, strict=True):
                    if r.survival is None:
                        continue
                    t = r.trajectory.t * ts
                    s = np.asarray(r.survival, dtype=float)
                    if r.band is not None:
                        _band_fill(ax, t, r.band, c, False)
                    ax.plot(t, s, color=c, lw=1.5)
                    _end_mark(ax, r.trajectory, t, s, c, False)
                    tag = r.bond.provenance if r.bond.provenance in ("recalled", "synthetic") else ""
                    hs.append(Line2D([], [], color=c, lw=1.5))
                    ls.append(f"{lab}: {r.bond.name}" + (f" [{tag}]" if tag else ""))
                _survival_limits(ax, [np.asarray(r.survival, dtype=float) for r in runs if r.survival is not None]
                                 + [np.asarray(r.band.lower_series, dtype=float) for r in runs if r.band is not None])
                ax.set_xlabel(axis_label("time", tu))
                ax.set_ylabel("survival probability")
                shaded = "; shaded: 95 % bands from the fits" if any(r.band is not None for r in runs) else ""
                ax.set_title(f"survival of the bond (o: at the wall, x: at the end{shaded})")
                legend_below(ax, 1, hs, ls)
        fig.suptitle(f"tetherflow {__version__}: {len(runs)} runs")
        notes = []
        for r in runs:
            for n in provenance_notes(r.trajectory.scenario, r.bond):
                if n not in notes:
                    notes.append(n)
        n_warn = sum(len(tr.warnings) for tr in trajs)
        foot = ["; ".join(notes)] if notes else []
        if n_warn:
            foot.append(f"{n_warn} validity warning(s) in all: see tetherflow info")
        footer(fig, foot)
    return fig


# ---------------------------------------------------------------------------------------------------------------
# writing
# ---------------------------------------------------------------------------------------------------------------


def _as_run(run) -> Run:
    if isinstance(run, Trajectory):
        run = Run.of(run)
    if not isinstance(run, Run):
        raise ParameterError(f"run = {type(run).__name__} is not a Run or Trajectory")
    return run


def plot_run(run, path, bond=None, panels=None, title: str | None = None) -> Path:
    """Draw a :class:`~tetherflow.run.Run` (or a bare ``Trajectory``) and write it to ``path`` (PNG, PDF or SVG by
    the extension; the version and the scenario go into the file's metadata).

    ``bond`` (a :class:`~tetherflow.bonds.Bond`) replaces the run's own bond: its survival is computed along the
    tension (clipped at 0). ``panels``: names from :data:`PANELS` (default: all that apply). ``title`` replaces
    the figure's title (default: version, preset, shear rate, radius and tether; "" for none).
    """
    run = _as_run(run)
    path, _ = check_figure_output(path, "output")
    traj = run.trajectory
    band = None
    if bond is not None:
        survival = survival_along(traj, bond)
    else:
        bond, survival, band = run.bond, run.survival, run.band
    check_panels(panels, survival is not None, "panels")
    notes = provenance_notes(traj.scenario, bond)
    fig = apply_title(draw_run(traj, survival=survival, bond=bond, notes=notes, panels=panels, band=band), title)
    meta = image_metadata(traj.scenario.to_dict(), _suptitle(traj) if title is None else title)
    meta["Software"] = f"tetherflow {traj.version}"
    return save_image(fig, path, meta)


def plot_runs(runs, path, labels=None, bond=None, panels=None, title: str | None = None) -> Path:
    """Overlay several runs (:func:`draw_runs`) and write the figure to ``path`` (PNG, PDF or SVG); ``labels``
    default to ``run1, run2, ...``; ``bond`` replaces every run's own bond; ``title`` the figure's title
    ("" for none). One run is :func:`plot_run`."""
    runs = [_as_run(r) for r in runs]
    labels = [f"run{i + 1}" for i in range(len(runs))] if labels is None else [str(s) for s in labels]
    if len(labels) != len(runs):
        raise ParameterError(f"labels: {len(labels)} label(s) for {len(runs)} run(s): give one per run or none")
    path, _ = check_figure_output(path, "output")
    if bond is not None:
        runs = [Run.of(r.trajectory, bond) for r in runs]
    fig = apply_title(draw_runs(runs, labels, panels), title)
    desc = [{"label": lab, "scenario": r.trajectory.scenario.to_dict()} for lab, r in zip(labels, runs, strict=True)]
    return save_image(fig, path, image_metadata(desc, f"tetherflow: {len(runs)} runs" if title is None else title))
