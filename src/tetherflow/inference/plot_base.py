"""What every plot of a fit shares: the figure (Agg canvas, no pyplot state) and its title. Below the plots of
event data (:mod:`.plots`), of summary data (:mod:`.summary_plots`) and the figures of :mod:`tetherflow.datasets`."""

from __future__ import annotations

__all__ = ["fit_title", "new_figure"]


def new_figure(w=6.4, h=4.4):
    """A matplotlib Figure on the Agg canvas (no pyplot state), ``w`` x ``h`` inches, constrained layout."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def fit_title(fit) -> str:
    """The title of a fit's plot: model, data kind, ln L, and SYNTHETIC when the data are."""
    syn = " — SYNTHETIC data" if fit.synthetic else ""
    return f"{fit.model.name} fit to {fit.data.kind} data (ln L = {fit.log_likelihood:.4g}){syn}"
