"""Plots of a fit to summary data: the data with 95 % error bars and the fitted curve with its 95 % band
(the bands of :mod:`.predict`: profile likelihood by default, posterior with samples).

- lifetime_means: mean lifetime against force; bars m̄ ± 1.96 sem where a standard error is known (given, or
  sd/√n), else the exact interval of the mean of n exponential lifetimes, [2n m̄/χ²_{2n}(0.975), 2n m̄/χ²_{2n}(0.025)]
  (Cox 1953); the model's mean lifetime 1ᵀ(−Q)⁻¹p₀ with its band.
- off_rates: off-rate against force, bars k̂ ± 1.96 sem or the reciprocal of the exponential interval of 1/k̂; the
  model's 1/mean lifetime with its band.
  Means whose n is not reported (``n_unknown``) have no error bars; the legend gives the fitted common n.
- survival_curve: the fraction remaining against time per force, Clopper-Pearson 95 % bars at each time
  (N_j ~ Binomial(N₀, S(t_j)); Clopper & Pearson 1934), the model's S(t) = 1ᵀe^{Qt}p₀ with its band; for a
  left-truncated curve the fraction of the N₀ bonds bound at its first time t₁ and S(t)/S(t₁), from t₁ on.
- ramp_means: mean rupture force against loading rate, bars F̄ ± 1.96 sem (sem = sd/√n), the model's mean rupture
  force with its band (Evans & Ritchie 1997).
"""

from __future__ import annotations

import numpy as np
from scipy.stats import beta, chi2

from .._io import atomic_write
from . import constants as C
from . import summary_constants as SC
from .plot_base import fit_title, new_figure

__all__ = ["conditional_band", "plot_summary"]


def _force_grid(f):
    fmin, fmax = max(0.0, float(f.min())), float(f.max())
    span = fmax - fmin if fmax > fmin else max(fmax, 1e-12)
    return np.linspace(max(0.0, fmin - 0.05 * span), fmax + 0.05 * span, SC.PLOT_POINTS)


def _mean_intervals(m, n, sem):
    """95 % intervals of means: ± 1.96 sem where sem is known, else the exponential chi-square interval."""
    lo = np.where(np.isfinite(sem), m - C.Z_95 * sem, np.nan)
    hi = np.where(np.isfinite(sem), m + C.Z_95 * sem, np.nan)
    ex = ~np.isfinite(sem)
    if ex.any():
        nn = n[ex]
        lo[ex] = 2 * nn * m[ex] / chi2.ppf(0.975, 2 * nn)
        hi[ex] = 2 * nn * m[ex] / chi2.ppf(0.025, 2 * nn)
    return np.maximum(lo, m * 1e-2), hi


def _plot_means(fit, fig, band_method):
    d = fit.data
    ax = fig.add_subplot(1, 1, 1)
    f, m, _n_given, n_eff, sem_m = d.means_view()
    unknown = bool(getattr(d, "n_unknown", None))
    if unknown:  # no error bars: n is not reported (the scatter gives the fitted common n)
        lo, hi = m.copy(), m.copy()
    else:
        lo, hi = _mean_intervals(m, n_eff, sem_m)
    ff = _force_grid(f)
    pr = fit.predict_lifetime(ff, band_method=band_method)
    if d.kind == "off_rates":
        y, ylo, yhi = 1.0 / m, 1.0 / hi, 1.0 / lo
        k_sem = d.sem_1_s
        has = np.isfinite(k_sem) & (not unknown)
        ylo = np.where(has, np.maximum(y - C.Z_95 * k_sem, y * 1e-2), ylo)
        yhi = np.where(has, y + C.Z_95 * k_sem, yhi)
        est, band_lo, band_hi = 1.0 / pr.estimate, 1.0 / pr.upper, 1.0 / pr.lower
        ylabel, what = "off-rate (1/s)", "1/mean lifetime"
    else:
        y, ylo, yhi = m, lo, hi
        est, band_lo, band_hi = pr.estimate, pr.lower, pr.upper
        ylabel, what = "mean lifetime (s)", "mean lifetime"
    ax.fill_between(ff * 1e12, band_lo, band_hi, color="C0", alpha=0.25, lw=0, label=f"95 % band ({pr.method})")
    ax.plot(ff * 1e12, est, color="C0", label=f"{fit.model.name} fit ({what})")
    if unknown:
        nu = fit.nuisance[0] if fit.nuisance else None
        what = "" if nu is None else (f"; fitted common n = {nu['value']:.3g}" + (
            f" [{nu['ci95'][0]:.3g}, {nu['ci95'][1]:.3g}]" if nu.get("ci95") else ""))
        ax.plot(f * 1e12, y, "o", color="k", ms=4, label=f"data (n not reported: no error bars{what})")
    else:
        ax.errorbar(f * 1e12, y, yerr=[y - ylo, yhi - y], fmt="o", color="k", ms=4, capsize=2,
                    label="data, 95 % (±1.96 sem; exact exponential where only n)")
    ax.set_yscale("log")
    ax.set_xlabel("force (pN)")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7)
    ax.set_title(fit_title(fit), fontsize=9)


def _plot_curves(fit, fig, band_method):
    d = fit.data
    ax = fig.add_subplot(1, 1, 1)
    curves = d.curves[: SC.PLOT_MAX_CURVES]
    starts = d.starts
    for i, (f, t, cnt, n0) in enumerate(curves):
        col = f"C{i % 10}"
        t0 = float(starts[i])
        tt = np.linspace(t0, float(t[-1]) * 1.05, SC.PLOT_POINTS)
        if t0 > 0.0:  # left-truncated: S(t)/S(t0), the fraction of the bonds bound at t0
            est, lo, hi = conditional_band(fit, f, t0, tt, band_method)
        else:
            pr = fit.predict_survival(tt, force_n=f, band_method=band_method)
            est, lo, hi = pr.estimate, pr.lower, pr.upper
        ax.fill_between(tt, lo, hi, color=col, alpha=0.2, lw=0)
        ax.plot(tt, est, color=col, lw=1.2)
        frac = cnt / n0
        k = np.round(cnt)
        nn = round(n0)
        plo = np.where(k > 0, beta.ppf(0.025, np.maximum(k, 1e-9), nn - k + 1), 0.0)
        phi = np.where(k < nn, beta.ppf(0.975, k + 1, np.maximum(nn - k, 1e-9)), 1.0)
        label = (f"{f * 1e12:.4g} pN (N0 = {n0:.4g}" + (f" bound at {t0:.3g} s: left-truncated)" if t0 > 0 else ")"))
        ax.errorbar(np.concatenate(([t0], t)), np.concatenate(([1.0], frac)),
                    yerr=[np.concatenate(([0.0], np.maximum(frac - plo, 0))),
                          np.concatenate(([0.0], np.maximum(phi - frac, 0)))],
                    fmt="o", color=col, ms=3.5, capsize=2, label=label)
    ax.set_ylim(-0.03, 1.03)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("fraction of bonds remaining" + (" (of those bound at the first time)" if d.truncated else ""))
    extra = f" (first {len(curves)} of {len(d.curves)} forces)" if len(d.curves) > len(curves) else ""
    ax.legend(fontsize=7, title=f"data (Clopper-Pearson 95 %), {fit.model.name} fit with 95 % band{extra}",
              title_fontsize=7)
    ax.set_title(fit_title(fit), fontsize=9)


def conditional_band(fit, f, t0, tt, band_method):
    """S(t)/S(t0) at constant force f for t in tt (>= t0), with the fit's band: the survival of a left-truncated
    curve's bonds (:mod:`.predict`'s band of the conditional survival)."""
    from .predict import band

    grid = np.unique(np.concatenate(([0.0, t0], tt)))
    idx = np.searchsorted(grid, tt)
    i0 = int(np.searchsorted(grid, t0))
    one_state = fit.model.kind != "markov"

    def g(eta):
        b = fit.model.bond(np.exp(fit.problem.clip(eta)))
        if one_state:  # memoryless: S(t)/S(t0) = S(t - t0), without the underflow of S(t0) far out
            return b.survival(grid[i0:] - t0, np.full(grid.size - i0, f))[idx - i0]
        s = b.survival(grid, np.full(grid.size, f))
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(s[i0] > 0.0, s[idx] / s[i0], 0.0)

    est, lo, hi, _how = band(fit, g, kind="probability", method=band_method)
    return est, lo, hi


def _plot_ramp_means(fit, fig, band_method):
    from .predict import band
    from .summary_kernels import ramp_moments

    d = fit.data
    ax = fig.add_subplot(1, 1, 1)
    r = d.loading_rate_n_s
    rr = np.geomspace(r.min() / 1.5, r.max() * 1.5, SC.PLOT_POINTS)

    def g(eta):
        return ramp_moments(fit.model.terms_eta(fit.problem.clip(eta)), rr)[0]

    est, lo, hi, how = band(fit, g, kind="positive", method=band_method)
    ax.fill_between(rr * 1e12, lo * 1e12, hi * 1e12, color="C0", alpha=0.25, lw=0, label=f"95 % band ({how})")
    ax.plot(rr * 1e12, est * 1e12, color="C0", label=f"{fit.model.name} fit (mean rupture force)")
    m, sem = d.mean_rupture_force_n, d.sem_eff
    ax.errorbar(r * 1e12, m * 1e12, yerr=C.Z_95 * sem * 1e12, fmt="o", color="k", ms=4, capsize=2,
                label="data, ±1.96 sem")
    ax.set_xscale("log")
    ax.set_xlabel("loading rate (pN/s)")
    ax.set_ylabel("mean rupture force (pN)")
    ax.legend(fontsize=7)
    ax.set_title(fit_title(fit), fontsize=9)


def plot_summary(fit, path, *, band_method="auto", dpi: int = 120):
    """Draw a fit to summary data with its data into a PNG at ``path`` (atomically) and return the path."""
    fig = new_figure(6.4, 4.4)
    kind = fit.data.kind
    if kind in ("lifetime_means", "off_rates"):
        _plot_means(fit, fig, band_method)
    elif kind == "survival_curve":
        _plot_curves(fit, fig, band_method)
    else:
        _plot_ramp_means(fit, fig, band_method)
    return atomic_write(path, lambda tmp: fig.savefig(tmp, format="png", dpi=dpi))
