"""Plots of a fit against its data (matplotlib ``Figure`` on the Agg canvas: no pyplot state; written atomically).

- lifetimes: mean lifetime against force — per force level the censored-exponential estimate Σt/d with its exact
  95 % interval from the chi-square distribution (Cox 1953; d = number of ruptures), and the model's mean lifetime
  1ᵀ(−Q)⁻¹p₀ with its 95 % band (physics.md §5, §10);
- ramp: rupture-force histograms per loading rate with the fitted density uᵀp(F)/r (Evans & Ritchie 1997);
- detachment: attached fraction against shear rate with Clopper-Pearson 95 % error bars (Clopper & Pearson 1934)
  and the predicted survival with its band.
"""

from __future__ import annotations

import numpy as np
from scipy.stats import beta, chi2

from .._io import atomic_write
from . import constants as C
from .plot_base import fit_title, new_figure
from .summary_plots import plot_summary

__all__ = ["plot_fit"]


def _lifetime_groups(data):
    """(force, Σt, d) per force level, or per force bin when almost every row has its own force."""
    f, t, c = data.force_n, data.lifetime_s, data.censored
    uf = np.unique(f)
    if uf.size > max(C.PLOT_FORCE_BINS, data.n_rows // 3):
        edges = np.unique(np.quantile(f, np.linspace(0, 1, C.PLOT_FORCE_BINS + 1)))
        idx = np.clip(np.searchsorted(edges, f, side="right") - 1, 0, edges.size - 2)
        groups = [(float(np.mean(f[idx == i])), t[idx == i], c[idx == i]) for i in range(edges.size - 1)
                  if np.any(idx == i)]
    else:
        groups = [(float(v), t[f == v], c[f == v]) for v in uf]
    return [(fv, float(tt.sum()), int((~cc).sum())) for fv, tt, cc in groups]


def _plot_lifetimes(fit, fig, band_method):
    ax = fig.add_subplot(1, 1, 1)
    groups = _lifetime_groups(fit.data)
    for fv, tot, d in groups:
        est = tot / d if d > 0 else np.nan
        lo = 2 * tot / chi2.ppf(0.975, 2 * d + 2)
        hi = 2 * tot / chi2.ppf(0.025, 2 * d) if d > 0 else np.inf
        y = est if d > 0 else lo
        ax.errorbar([fv * 1e12], [y], yerr=[[y - lo], [(hi - y) if np.isfinite(hi) else y * 2]],
                    fmt="o" if d > 0 else "^", color="k", ms=4, capsize=2)
    fmin = max(0.0, fit.data.force_n.min())
    fmax = fit.data.force_n.max()
    span = fmax - fmin if fmax > fmin else max(fmax, 1e-12)
    ff = np.linspace(max(0.0, fmin - 0.05 * span), fmax + 0.05 * span, C.PLOT_POINTS)
    pr = fit.predict_lifetime(ff, band_method=band_method)
    ax.fill_between(ff * 1e12, pr.lower, pr.upper, color="C0", alpha=0.25, lw=0, label=f"95 % band ({pr.method})")
    ax.plot(ff * 1e12, pr.estimate, color="C0", label=f"{fit.model.name} fit")
    ax.set_yscale("log")
    ax.set_xlabel("force (pN)")
    ax.set_ylabel("mean lifetime (s)")
    ax.legend(fontsize=8, title="points: Σt/d per force, exact 95 % CI", title_fontsize=7)
    ax.set_title(fit_title(fit), fontsize=9)


def _ramp_density(bond, r, f):
    """Rupture-force density uᵀp(F)/r on a grid from 0 (Evans & Ritchie 1997; bonds.state_probabilities)."""
    grid = np.concatenate(([0.0], f[f > 0])) if f[0] > 0 else f
    p = bond.state_probabilities(grid / r, grid)
    u = bond.unbinding_rates(grid)
    dens = (p * u).sum(axis=1) / r
    return grid, dens


def _plot_ramp(fit, fig):
    d = fit.data
    rates = np.unique(d.loading_rate_n_s)
    n = min(rates.size, 6)
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    bond = fit.bond
    for i, r in enumerate(rates[:n]):
        ax = fig.add_subplot(rows, cols, i + 1)
        fo = d.rupture_force_n[d.loading_rate_n_s == r]
        bins = int(min(C.PLOT_MAX_BINS, max(5, np.sqrt(fo.size) * 1.5)))
        ax.hist(fo * 1e12, bins=bins, density=True, color="0.7", edgecolor="0.4", lw=0.5)
        grid = np.linspace(0.0, fo.max() * 1.2, 400)
        g, dens = _ramp_density(bond, r, grid)
        ax.plot(g * 1e12, dens * 1e-12, color="C0")
        ax.set_title(f"r = {r * 1e12:.4g} pN/s (n = {fo.size})", fontsize=8)
        ax.set_xlabel("rupture force (pN)", fontsize=8)
        if i % cols == 0:
            ax.set_ylabel("density (1/pN)", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.suptitle(fit_title(fit) + (f" (first 6 of {rates.size} loading rates)" if rates.size > 6 else ""), fontsize=9)


def _plot_detachment(fit, fig, band_method):
    ax = fig.add_subplot(1, 1, 1)
    d = fit.data
    frac = d.attached / d.total
    lo = np.where(d.attached > 0, beta.ppf(0.025, d.attached, d.total - d.attached + 1), 0.0)
    hi = np.where(d.attached < d.total, beta.ppf(0.975, d.attached + 1, d.total - d.attached), 1.0)
    ax.errorbar(d.shear_rate_1_s, frac, yerr=[frac - lo, hi - frac], fmt="o", color="k", ms=4, capsize=2,
                label="data (Clopper-Pearson 95 %)")
    times = d.time_s[np.isfinite(d.time_s)]
    same = d.at_wall.all() or (d.at_wall.sum() == 0 and np.unique(times).size == 1)
    if same:
        t_read = None if d.at_wall.all() else float(times[0])
        s = np.geomspace(d.shear_rate_1_s.min() / 1.3, d.shear_rate_1_s.max() * 1.3, C.PLOT_POINTS // 2)
        pr = fit.predict_survival(shear_rate_1_s=s, time_s=t_read, band_method=band_method)
        ax.fill_between(s, pr.lower, pr.upper, color="C0", alpha=0.25, lw=0, label=f"95 % band ({pr.method})")
        ax.plot(s, pr.estimate, color="C0", label=f"{fit.model.name} fit"
                + (" (at the wall)" if t_read is None else f" (at {t_read * 1e3:.3g} ms)"))
    else:
        pr = fit.predict_survival(shear_rate_1_s=d.shear_rate_1_s, time_s=d.time_s, band_method=band_method)
        ax.errorbar(d.shear_rate_1_s * 1.03, pr.estimate, yerr=[pr.estimate - pr.lower, pr.upper - pr.estimate],
                    fmt="s", color="C0", ms=4, capsize=2, label=f"{fit.model.name} fit, 95 % band ({pr.method})")
    ax.set_xscale("log")
    ax.set_ylim(-0.03, 1.03)
    ax.set_xlabel("wall shear rate (1/s)")
    ax.set_ylabel("fraction attached")
    ax.legend(fontsize=8)
    ax.set_title(fit_title(fit), fontsize=9)


def plot_fit(fit, path, *, band_method="auto", dpi: int = 120):
    """Draw the fit and its data into a PNG at ``path`` (atomically) and return the path."""
    if fit.data.kind in ("lifetime_means", "off_rates", "survival_curve", "ramp_means"):
        return plot_summary(fit, path, band_method=band_method, dpi=dpi)
    fig = new_figure(8.4 if fit.data.kind == "ramp" else 6.4, 5.2 if fit.data.kind == "ramp" else 4.4)
    if fit.data.kind == "lifetimes":
        _plot_lifetimes(fit, fig, band_method)
    elif fit.data.kind == "ramp":
        _plot_ramp(fit, fig)
    else:
        _plot_detachment(fit, fig, band_method)
    return atomic_write(path, lambda tmp: fig.savefig(tmp, format="png", dpi=dpi))
