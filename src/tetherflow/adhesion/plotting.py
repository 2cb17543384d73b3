"""A picture of one many-bond run: path and velocity (with the state shaded), rotation, bonds, gap.

:func:`draw_adhesion` returns a matplotlib ``Figure`` (Agg canvas, no pyplot state); :func:`plot_adhesion` writes it
(PNG, PDF or SVG) atomically, with the version and parameters in the file's metadata. The figure, its metadata and
the axis labels of a state diagram come from the helpers of :mod:`tetherflow.plotting`, the one home of the
figures' style.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .._io import check_output, save_figure
from ..plotting import apply_title, axis_label, axis_words, image_metadata, new_figure
from ..validation import ParameterError
from .result import AdhesionResult

#: Colours of the per-sample states (result.SERIES["state"]).
STATE_COLOURS = {0: ("#ffffff", "free"), 1: ("#fde0b6", "bound, moving"), 2: ("#f4a6a6", "bound, paused")}


def _shade_states(ax, t, state):
    """Shade the time axis by state (runs of equal state as spans)."""
    if t.size < 2:
        return
    edges = np.nonzero(np.diff(state))[0]
    starts = np.concatenate([[0], edges + 1])
    ends = np.concatenate([edges + 1, [t.size - 1]])
    for a, b in zip(starts, ends, strict=True):
        s = int(state[a])
        if s != 0:
            ax.axvspan(t[a], t[b], color=STATE_COLOURS[s][0], lw=0, zorder=0)


def draw_adhesion(res: AdhesionResult, notes=()):
    """The figure of a run: (1) distance travelled and velocity, states shaded; (2) rotation: a x angle against the
    distance (the diagonal is rolling without slip) and the angular velocity; (3) number of bonds and the largest
    bond tension; (4) the gap. Summary and warnings in the title and footer."""
    if not isinstance(res, AdhesionResult):
        raise ParameterError(f"result = {type(res).__name__} is not an AdhesionResult")
    d = res.data
    t = np.asarray(d["t"])
    state = np.asarray(d.get("state", np.zeros(t.size, dtype=int)))
    a = res.scenario.cell.radius_m
    fig = new_figure(9.5, 8.0, layout=None)
    axs = fig.subplots(4, 1, sharex=False)
    ax = axs[0]
    _shade_states(ax, t, state)
    ax.plot(t, (d["x"] - d["x"][0]) * 1e6, color="#1f77b4", lw=1.2)
    ax.set_ylabel("distance (µm)", color="#1f77b4")
    ax2 = ax.twinx()
    ax2.plot(t, d["vx"] * 1e6, color="#ff7f0e", lw=0.8)
    ax2.set_ylabel("velocity (µm/s)", color="#ff7f0e")
    from matplotlib.patches import Patch

    ax.legend(handles=[Patch(color=STATE_COLOURS[s][0], label=STATE_COLOURS[s][1]) for s in (1, 2)],
              loc="upper left", fontsize=7, frameon=False)
    ax = axs[1]
    dist = (d["x"] - d["x"][0]) * 1e6
    ax.plot(dist, a * (d["angle"] - d["angle"][0]) * 1e6, color="#2ca02c", lw=1.2,
            label="radius × rotation angle (the distance rolled)")
    if dist.size:
        ax.plot([0, dist.max()], [0, dist.max()], color="0.6", lw=0.8, ls="--", label="rolling without slip")
    ax.set_xlabel("distance (µm)")
    ax.set_ylabel("distance rolled (µm)")
    ax.legend(loc="upper left", fontsize=7, frameon=False)
    ax = axs[2]
    _shade_states(ax, t, state)
    ax.step(t, d["n_bonds"], where="post", color="#9467bd", lw=1.0)
    ax.set_ylabel("bonds", color="#9467bd")
    ax3 = ax.twinx()
    ax3.plot(t, d["max_tension"] * 1e12, color="#8c564b", lw=0.7)
    ax3.set_ylabel("largest tension (pN)", color="#8c564b")
    ax = axs[3]
    ax.plot(t, d["gap"] * 1e9, color="#17becf", lw=1.0)
    ax.set_ylabel("gap (nm)")
    ax.set_xlabel("time (s)")
    for x in (axs[0], axs[2], axs[3]):
        x.set_xlim(t[0], t[-1] if t.size > 1 else t[0] + 1)
    s = res.summary()
    fig.suptitle(f"{s['outcome']} - mean velocity {s['mean_velocity_m_s'] * 1e6:.3g} µm/s, bonds "
                 f"{s['mean_bonds']:.2f} (max {s['max_bonds']:.0f}), seed {res.seed}, status {res.status}",
                 fontsize=10)
    foot = list(notes) + [w.split(":")[0] + ": " + w.split(":", 1)[1][:90] for w in res.warnings] + \
        [f"invalid: {w[:100]}" for w in res.invalid]
    if foot:
        fig.text(0.01, 0.005, "\n".join(foot[:4]), fontsize=6, va="bottom")
    fig.tight_layout(rect=(0, 0.04 if foot else 0, 1, 0.97))
    return fig


def plot_adhesion(res: AdhesionResult, path=None, notes=(), title: str | None = None):
    """Draw the run (:func:`draw_adhesion`) and, with ``path`` (.png, .pdf or .svg), write it atomically; returns
    the path, or the Figure without one. ``title`` replaces the figure's title ("" for none)."""
    if path is not None:
        path = check_output(path, (".png", ".pdf", ".svg"), "output")
    fig = apply_title(draw_adhesion(res, notes), title)
    if path is None:
        return fig
    meta = image_metadata(json.dumps({"seed": res.seed, "summary": res.summary()}, default=str), version=res.version)
    p = Path(path)
    return save_figure(fig, [(p, p.suffix.lower().lstrip("."))], meta)[0]


#: Colours of the outcome classes on a state diagram (:data:`tetherflow.adhesion.outcomes.OUTCOMES`, then the
#: points that did not give an outcome).
OUTCOME_COLOURS = {"no_adhesion": "#f0f0f0", "transient_tethering": "#9ecae1", "rolling": "#fdae6b",
                   "firm_adhesion": "#d62728", "detachment": "#756bb1", "invalid": "#525252", "error": "#000000"}


def _outcome_grid(ds, x, y):
    """(x values, y values, outcome names on (y, x), x label, y label, notes) of a sweep or state_diagram Dataset;
    dimensions other than x and y (e.g. seeds) are reduced to their most frequent outcome."""
    if "outcome_mode" in ds:  # tetherflow.adhesion.state_diagram
        da = ds["outcome_mode"]
    elif "outcome" in ds:  # tetherflow sweep of a file with [adhesion]
        da = ds["outcome"]
    else:
        raise ParameterError("result: no 'outcome' variable: a state diagram needs a sweep of a scenario with an "
                             "[adhesion] table (keep 'outcome') or tetherflow.adhesion.state_diagram's result")
    dims = list(da.dims)
    # replicates (seed axes) are reduced, not drawn, unless nothing else is left
    cand = [d for d in dims if d.rsplit(".", 1)[-1] != "seed"]
    cand = cand if len(cand) >= 2 else dims
    big = [d for d in cand if da.sizes[d] > 1]
    if x is None:
        shear = [d for d in cand if "shear_rate" in d]
        x = shear[0] if shear else (big[0] if big else cand[0])
    if y is None:
        rest = [d for d in big if d != x] or [d for d in cand if d != x]
        if not rest:
            raise ParameterError(f"result: a state diagram needs two dimensions; this one has only {x!r}")
        y = rest[0]
    for name, d in (("x", x), ("y", y)):
        if d not in dims:
            raise ParameterError(f"{name} = {d!r} is not a dimension of the result: use one of {', '.join(dims)}")
    if x == y:
        raise ParameterError(f"x = y = {x!r}: a state diagram needs two different dimensions")
    arr = np.asarray(da.transpose(y, x, ...).values).astype(str)
    arr = arr.reshape(arr.shape[0], arr.shape[1], -1)
    notes = []
    if arr.shape[2] > 1:
        other = [d for d in dims if d not in (x, y)]
        notes.append(f"most frequent outcome over {', '.join(other)} ({arr.shape[2]} runs per point)")
    if "status" in ds and "outcome_mode" not in ds:
        st = np.asarray(ds["status"].transpose(y, x, ...).values).astype(str).reshape(arr.shape)
        arr = np.where(st == "error", "error", arr)
    grid = np.empty(arr.shape[:2], dtype=object)
    for i in range(arr.shape[0]):
        for j in range(arr.shape[1]):
            u, c = np.unique(arr[i, j], return_counts=True)
            grid[i, j] = str(u[int(np.argmax(c))])
    return np.asarray(ds[x].values), np.asarray(ds[y].values), grid, x, y, notes


def _label(ds, d):
    return axis_label(axis_words(d), ds[d].attrs.get("units", "") if ds[d].attrs.get("units") != "1" else "")


def draw_state_diagram(ds, x=None, y=None, notes=()):
    """A state diagram (in the spirit of Chang, Tees & Hammer 2000, PNAS 97, 11262, their Fig. 3): the outcome
    class of each point as a categorical map over two dimensions (``x``: default the shear-rate axis; ``y``: the
    other axis). ``ds``: a ``tetherflow sweep`` result of a scenario with ``[adhesion]`` (variable ``outcome``) or
    :func:`tetherflow.adhesion.state_diagram`'s Dataset (``outcome_mode``). Points are drawn at their index
    (values as tick labels, so log-spaced axes stay even). Returns a matplotlib Figure."""
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    xv, yv, grid, x, y, more = _outcome_grid(ds, x, y)
    names = list(OUTCOME_COLOURS)
    unknown = sorted({str(v) for v in grid.ravel()} - set(names))
    names += unknown
    colours = list(OUTCOME_COLOURS.values()) + ["#ffff00"] * len(unknown)
    codes = np.vectorize(names.index)(grid).astype(float)
    fig = new_figure(6.4, 4.8, layout=None)
    ax = fig.subplots()
    ax.pcolormesh(np.arange(len(xv) + 1) - 0.5, np.arange(len(yv) + 1) - 0.5, codes,
                  cmap=ListedColormap(colours), vmin=-0.5, vmax=len(names) - 0.5, edgecolors="0.7", linewidth=0.5)

    def ticks(v):
        return [f"{t:.3g}" if isinstance(t, float | np.floating) else str(t) for t in v]

    ax.set_xticks(range(len(xv)), ticks(xv), fontsize=8)
    ax.set_yticks(range(len(yv)), ticks(yv), fontsize=8)
    ax.set_xlabel(_label(ds, x))
    ax.set_ylabel(_label(ds, y))
    present = [n for n in names if (grid == n).any()]
    ax.legend(handles=[Patch(facecolor=OUTCOME_COLOURS.get(n, "#ffff00"), edgecolor="0.5", label=n)
                       for n in present], loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    ax.set_title("state diagram: outcome of each run", fontsize=10)
    foot = list(notes) + more
    if foot:
        fig.text(0.01, 0.005, "\n".join(foot[:3]), fontsize=6, va="bottom")
    fig.tight_layout(rect=(0, 0.04 if foot else 0, 1, 1))
    return fig


def plot_state_diagram(ds, path=None, x=None, y=None, notes=(), title: str | None = None):
    """Draw a state diagram (:func:`draw_state_diagram`) and, with ``path`` (.png, .pdf or .svg), write it
    atomically; returns the path, or the Figure without one. ``title`` replaces its title ("" for none)."""
    if path is not None:
        path = check_output(path, (".png", ".pdf", ".svg"), "output")
    fig = draw_state_diagram(ds, x, y, notes)
    if title is not None:
        fig.axes[0].set_title(title, fontsize=10)
    if path is None:
        return fig
    meta = image_metadata({"dims": [str(d) for d in ds.dims]}, version=ds.attrs.get("tetherflow_version", ""))
    p = Path(path)
    return save_figure(fig, [(p, p.suffix.lower().lstrip("."))], meta)[0]
