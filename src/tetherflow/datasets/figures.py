"""The figures of docs/bonds-from-data.md: each published set with the model chosen for its fitted preset.

Drawn by the generator (``python -m tetherflow.datasets.refit ... --figures docs/img/bonds-from-data``) from the
fit it has just made, because the 95 % band needs the fit's profile likelihood (:mod:`tetherflow.inference.predict`):

- mean lifetimes: the data with 95 % error bars where a standard error is known (±1.96 sem, the L-selectin sets),
  none where n is not reported (the fitted common n is in the legend); the chosen model's mean lifetime with its
  95 % profile-likelihood band; the other fitted candidates as thin lines with their ΔAIC;
- the survival curve: the fraction of the bonds bound at the first time still bound later, Clopper-Pearson 95 %
  bars, and the chosen model's S(t)/S(t₁) with its band (left truncation, docs/inference.md §3).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._io import atomic_write
from ..inference.compare import aic_weights

__all__ = ["plot_preset_fit"]

#: Points of the fitted curves; figure size (inches) and resolution of the PNGs.
CURVE_POINTS = 80
FIGSIZE_IN = (6.4, 4.2)
DPI = 110


def _weights(rows):
    return aic_weights(rows) if rows else {}


def _means(ax, res, others, rows, left_out=None):
    from ..inference import constants as IC

    d = res.data
    f, m, _n, _n_eff, sem_m = d.means_view()
    lo_f, hi_f = float(f.min()), float(f.max())
    span = hi_f - lo_f if hi_f > lo_f else hi_f
    ff = np.linspace(max(0.0, lo_f - 0.04 * span), hi_f + 0.04 * span, CURVE_POINTS)
    pr = res.predict_lifetime(ff)
    w = _weights(rows)
    ax.fill_between(ff * 1e12, pr.lower, pr.upper, color="C0", alpha=0.25, lw=0, label="95 % band (profile)")
    ax.plot(ff * 1e12, pr.estimate, color="C0", lw=1.8,
            label=f"{res.model.name} (chosen by AIC; weight {w.get(res.model.name, 1.0):.2f})")
    delta = {r["model"]: r["delta_aic"] for r in rows or []}
    for i, (name, fit) in enumerate((others or {}).items()):
        if name == res.model.name:
            continue
        y = fit.bond.mean_lifetime(ff)
        ax.plot(ff * 1e12, y, color=f"C{i + 2}", lw=0.9, ls="--",
                label=f"{name} (ΔAIC = {delta.get(name, float('nan')):.3g})")
    if getattr(d, "n_unknown", None):
        nu = res.nuisance[0]
        ci = f" [{nu['ci95'][0]:.2g}, {nu['ci95'][1]:.2g}]" if nu.get("ci95") else ""
        ax.plot(f * 1e12, m, "o", color="k", ms=4.5, zorder=5,
                label=f"data (n not reported: no error bars; fitted common n = {nu['value']:.2g}{ci})")
    else:
        ax.errorbar(f * 1e12, m, yerr=IC.Z_95 * sem_m, fmt="o", color="k", ms=4.5, capsize=2, zorder=5,
                    label="data, ±1.96 sem (error bars read as SEM)")
    if left_out is not None:
        ax.plot(np.asarray(left_out[0]) * 1e12, left_out[1], "o", mfc="none", mec="k", ms=5, zorder=5,
                label="left out of the fit (neither n nor sem)")
    ax.set_xlabel("force (pN)")
    ax.set_ylabel("mean lifetime (s)")
    top = max(float(np.nanmax(m)) * 1.6, float(np.nanmax(pr.estimate)) * 1.3)
    ax.set_ylim(0.0, top)


def _curve(ax, res):
    from scipy.stats import beta

    from ..inference.summary_plots import conditional_band

    d = res.data
    for i, ((f, t, cnt, n0), t0) in enumerate(zip(d.curves, d.starts, strict=True)):
        col = f"C{i}"
        tt = np.linspace(t0, float(t[-1]) * 1.05, CURVE_POINTS)
        if t0 > 0:
            est, lo, hi = conditional_band(res, f, t0, tt, "auto")
        else:
            pr = res.predict_survival(tt, force_n=f)
            est, lo, hi = pr.estimate, pr.lower, pr.upper
        ax.fill_between(tt, lo, hi, color=col, alpha=0.25, lw=0, label="95 % band (profile)")
        ax.plot(tt, est, color=col, lw=1.8, label=f"{res.model.name} (chosen by AIC)")
        k = np.round(cnt)
        nn = round(n0)
        frac = cnt / n0
        plo = np.where(k > 0, beta.ppf(0.025, np.maximum(k, 1e-9), nn - k + 1), 0.0)
        phi = np.where(k < nn, beta.ppf(0.975, k + 1, np.maximum(nn - k, 1e-9)), 1.0)
        ax.errorbar(np.concatenate(([t0], t)), np.concatenate(([1.0], frac)),
                    yerr=[np.concatenate(([0.0], np.maximum(frac - plo, 0))),
                          np.concatenate(([0.0], np.maximum(phi - frac, 0)))], fmt="o", color="k", ms=3.5,
                    capsize=2, zorder=5, label=f"data at {f * 1e12:.3g} pN: {n0:g} bonds bound at {t0:.3g} s "
                                               "(Clopper-Pearson 95 %)")
    ax.set_yscale("log")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("fraction still bound")


def plot_preset_fit(res, ds, path, *, others=None, left_out=None) -> Path:
    """Draw a data set with the fit chosen for its preset (and the other candidates' curves) into a PNG;
    ``left_out``: (forces N, means s) of rows the fit did not read, drawn as open circles."""
    from ..inference.plot_base import new_figure

    fig = new_figure(*FIGSIZE_IN)
    ax = fig.add_subplot(1, 1, 1)
    rows = res.comparison or []
    if res.data.kind == "survival_curve":
        _curve(ax, res)
    else:
        _means(ax, res, others, rows, left_out)
    ax.legend(fontsize=6.5, loc="best")
    ax.set_title(f"{ds.name}: {ds.title.split(',')[0]}\n{ds.short_citation}, digitized by "
                 f"{ds.digitized_by.split(' (')[0].split(',')[0]}", fontsize=8.5)
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write(p, lambda tmp: fig.savefig(tmp, format="png", dpi=DPI))
