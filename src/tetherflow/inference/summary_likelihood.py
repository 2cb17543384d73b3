"""Log-likelihoods of the summary-data kinds (physics.md §10, "Summary data"; derivations in docs/inference.md §3).

Notation of physics.md §10: bound-state probabilities p, dp/dt = Q(F)p, unbinding rates u(F), survival
S = 1ᵀp; one-state bonds (Bell 1978; two-pathway catch-slip, Evans et al. 2004; Dembo et al. 1988) have the
single rate k(F).

- ``lifetime_means`` (mean m̄ of n lifetimes at force F). One state: the lifetimes are exponential with rate k, so
  n m̄ ~ Gamma(n, k) exactly and ln f(m̄) = n ln(n k) + (n − 1) ln m̄ − n k m̄ − ln Γ(n); ℓ differs from the
  log-likelihood of the n lifetimes themselves, Σ ln k e^{−k tᵢ} = n ln k − n k m̄, by a constant (m̄ is
  sufficient). Where only sem is given, n = (m̄/sem)² (for exponential lifetimes sd = mean). N states: the
  lifetime is phase-type with mean μ = 1ᵀ(−Q)⁻¹p₀ and E t² = 2·1ᵀ(−Q)⁻²p₀ (Neuts 1981), and m̄ ≈ Normal(μ, σ²/n),
  σ² = E t² − μ² (central limit theorem, an approximation for large n); where only sem is given,
  m̄ ≈ Normal(μ, sem²). n not reported (``n_unknown = "common"``): one n for every row, profiled out of ℓ at each
  evaluation (:mod:`.summary_n`): one state n̂ solves ln n − ψ(n) = G/N with G = Σ(x − ln x − 1), x = k m̄, and
  ℓ_p = N[n̂ ln n̂ − n̂ − ln Γ(n̂)] − n̂ G − Σ ln m̄; N states n̂ = N/Σ(m̄ − μ)²/σ².
- ``off_rates`` (k̂ ± sem or n): through m̄ = 1/k̂, the mean lifetime whose reciprocal is the off-rate (k̂ = n/Σtᵢ is
  the maximum-likelihood rate of n uncensored exponential lifetimes, so this is exact for one-state bonds when the
  off-rates were estimated that way); n = (k̂/sem)² where only sem is given (the standard error k/√n of that
  estimate); N states: Normal(μ, σ²/n) or Normal(μ, (sem/k̂²)²) (delta method).
- ``survival_curve`` (N_j of N₀ bonds still bound at times t_j, constant force): exact as interval-censored
  lifetimes, ℓ = ln[N₀!/(Π d_j! N_J!)] + Σ_j d_j ln[S(t_{j−1}) − S(t_j)] + N_J ln S(t_J), d_j = N_{j−1} − N_j
  ruptures in (t_{j−1}, t_j], the N_J survivors censored at the last time (a multinomial). One state:
  S = e^{−kt}, ln[S(t_{j−1}) − S(t_j)] = −k t_{j−1} + ln(1 − e^{−kΔ_j}); N states: exact matrix exponentials. A
  curve without N₀ and without a row at t = 0 is left-truncated at its first time t₁: N₀ = N₁, each term divided
  by S(t₁) (the probabilities conditional on being bound at t₁), exact for any model.
- ``ramp_means`` (mean F̄ of n rupture forces at loading rate r): F̄ ≈ Normal(μ_F, σ_F²/n) with μ_F, σ_F² the
  mean and variance of the rupture force under F = r t, from its density f(F) = uᵀp(F)/r (Evans & Ritchie 1997).
  One state: with u = H(F) = ∫₀^F k/r dF the integrated hazard, E g(F) = ∫₀^∞ g(F(u)) e^{−u} du, integrated by
  Gauss-Legendre on panels of u (summary_constants.RAMP_U_EDGES; F(u) by safeguarded Newton, H' = k/r); N states:
  dp/dF = Q(F)p/r stepped exactly over a uniform force grid from 0 (its step fixed by the data) until S < 1e-12,
  and Simpson's rule for the moments.

Stability: rate exponents are capped at EXP_ARG_CAP, ln(1 − e^{−x}) is log(−expm1(−x)), a log-likelihood that is
not finite is returned as LL_FLOOR.

The moments (phase-type, ramp) and the compiled kernels these likelihoods call are in :mod:`.summary_kernels`;
the one-state rate helpers shared with the event likelihoods in :mod:`.likelihood_kernels`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import gammaln
from scipy.stats import chi2, norm

from ..constants import EXP_ARG_CAP
from . import constants as C
from . import summary_constants as SC
from .likelihood_kernels import (
    _finite,
    _log_rate_and_weights,
    _log_rate_one_state,
    full_rates,
)
from .summary_kernels import (  # (phase_type_moments and ramp_moments are read here too)
    _markov_curves_ll,
    _ramp_moments,
    phase_type_moments,
    phase_type_moments_grad,
    ramp_moments,
    ramp_moments_grad,
)
from .summary_n import adjusted_n, gamma_h, gamma_shape_mle, profile_threshold, wald_z

__all__ = ["LifetimeMeansLikelihood", "RampMeansLikelihood", "SurvivalCurveLikelihood", "make_summary_likelihood",
           "phase_type_moments", "phase_type_moments_grad", "ramp_moments", "ramp_moments_grad"]

_LN_TINY = C.LN_TINY
_LN_2PI = math.log(2.0 * math.pi)


# ---------------------------------------------------------------------------------------------------------------
# one-state helpers
# ---------------------------------------------------------------------------------------------------------------


def _term_grads(terms, f, w, dl_dlnk):
    """(∂ℓ/∂ln k0, ∂ℓ/∂a, ∂ℓ/∂b) per term from ∂ℓ/∂ln k per row: ∂ln k/∂e_m = w_m, e_m = ln k0_m + a_m F + b_m F²."""
    de = w * dl_dlnk[:, None]
    return de.sum(axis=0), (de * f[:, None]).sum(axis=0), (de * (f * f)[:, None]).sum(axis=0)


# ---------------------------------------------------------------------------------------------------------------
# the likelihoods
# ---------------------------------------------------------------------------------------------------------------


class LifetimeMeansLikelihood:
    """ℓ of mean lifetimes (``lifetime_means``) or off-rates (``off_rates``, through m̄ = 1/k̂): the exact Gamma
    density of the mean for one-state bonds, the normal approximation with the phase-type mean and variance for
    N-state bonds (see the module docstring). With ``data.n_unknown == "common"`` n is one unknown common to all
    rows, profiled out of ℓ at every evaluation (:mod:`.summary_n`): ℓ_p(θ) = max_n ℓ(θ, n)."""

    def __init__(self, data):
        self.data = data
        self.kind = data.kind
        f, m, n_given, n_eff, sem_m = data.means_view()
        self.force = np.ascontiguousarray(f)
        self.mean = np.ascontiguousarray(m)
        self.log_mean = np.log(m)
        self.common = bool(getattr(data, "n_unknown", None))
        self.n_rows = int(self.force.size)
        if self.common:
            self.n_eff = np.full(self.n_rows, np.nan)
            self.has_n = np.ones(self.n_rows, dtype=bool)
            self.var_known = np.full(self.n_rows, np.nan)
            self.const = -float(np.sum(self.log_mean))
        else:
            self.n_eff = np.ascontiguousarray(n_eff)
            self.has_n = np.isfinite(n_given)
            self.var_known = np.where(self.has_n, np.nan, sem_m ** 2)
            n = self.n_eff
            self.const = float(np.sum(n * np.log(n) + (n - 1.0) * self.log_mean - gammaln(n)))
        self.g_force, self.g_inv = np.unique(self.force, return_inverse=True)
        self._last_n_states = 1
        self._notes = self._data_notes()

    #: Nuisance parameters fitted besides the model's (the common n), counted in AIC and BIC.
    @property
    def n_nuisance(self) -> int:
        return 1 if self.common else 0

    def _data_notes(self):
        d, notes = self.data, []
        k = int((~self.has_n).sum())
        what = "mean" if self.kind == "lifetime_means" else "off-rate"
        if self.kind == "off_rates":
            notes.append("off_rates: each off-rate k enters as the mean lifetime 1/k of n lifetimes (exact for "
                         "single-exponential models when k was estimated as 1/mean lifetime)")
        if self.common:
            notes.append(f"{self.kind}: n is not reported: one n common to all {self.n_rows} rows is fitted with the "
                         f"model from the scatter of the {what}s about it (--n-unknown common: the Gamma likelihood "
                         "of the means with a free common n, exact for single-exponential models if every row has "
                         "the same n), and reported as a fitted nuisance parameter; the intervals are profile "
                         "intervals with n profiled out and the threshold N ln(1 + t²/(N - k)) of Student's t with "
                         "N - k degrees of freedom: digitisation error and model misfit enter them as scatter "
                         "(docs/inference.md §3)")
        elif k:
            ratio = "(mean/sem)²" if self.kind == "lifetime_means" else "(k/sem)²"
            notes.append(f"{self.kind}: n is not given at {k} of {d.n_rows} rows: n ≈ {ratio}, exact for exponential "
                         f"lifetimes (sd = mean), used by single-exponential models; multi-state models use the sem "
                         f"as the standard error of the {what}")
        if self.kind == "lifetime_means" and not self.common:
            sd = np.where(np.isfinite(d.sd_s), d.sd_s, d.sem_s * np.sqrt(d.n_events))
            ok = np.isfinite(sd) & self.has_n & (self.n_eff >= 2)
            if ok.any():
                z = (sd[ok] / d.mean_lifetime_s[ok] - 1.0) / np.sqrt(2.0 / self.n_eff[ok])
                bad = int(np.sum(np.abs(z) > SC.SPREAD_CHECK_Z))
                if bad:
                    notes.append(f"lifetime_means: at {bad} of {int(ok.sum())} rows the reported spread (sd) differs "
                                 f"from the mean by more than {SC.SPREAD_CHECK_Z:g} standard errors of an "
                                 "exponential's (sd = mean): the lifetimes are not single-exponential there; "
                                 "single-exponential models use only the means, a multi-state model may describe "
                                 "them better")
        return notes

    @property
    def warnings(self) -> list[str]:
        """Statements attached to a fit: the data's (n from sem, n unknown, spread check) and, when the last model
        evaluated had several bound states, that its likelihood is the normal approximation of the mean."""
        out = list(self._notes)
        if self._last_n_states > 1:
            what = "mean" if self.kind == "lifetime_means" else "off-rate"
            smallest = "" if self.common else f" (smallest n here: {float(self.n_eff.min()):.3g})"
            out.append(f"{self.kind}: multi-state model: the likelihood of each {what} is the normal approximation "
                       "(phase-type mean and variance over n, physics.md §10), an approximation for large n"
                       f"{smallest}")
        return out

    @property
    def n(self) -> int:
        return self.data.n

    def _markov_mean_var(self, terms):
        mu, var = phase_type_moments(terms, self.g_force)
        return mu[self.g_inv], var[self.g_inv]

    # -- n common to all rows (n_unknown = "common") ---------------------------------------------------------------
    def _common_one_state(self, lk):
        """(ℓ_p, n̂, x − 1) of a one-state bond with ln k per row: G = Σ(x − ln x − 1), x = k m̄ (x − 1 by expm1,
        so G keeps its digits when the means lie close to the model)."""
        z = np.minimum(lk + self.log_mean, EXP_ARG_CAP)
        xm1 = np.expm1(z)
        G = float(np.sum(xm1 - z))
        n = gamma_shape_mle(G / self.n_rows)
        return self.n_rows * gamma_h(n) - n * G + self.const, n, xm1

    def _common_markov_n(self, mu, var):
        q = float(np.sum((self.mean - mu) ** 2 / var))
        lo, hi = SC.COMMON_N_BOUNDS
        return min(max(self.n_rows / q, lo), hi) if q > 0 else hi

    def common_n(self, terms) -> float:
        """The maximum-likelihood common n at the bond ``terms`` (n_unknown = "common" only)."""
        if terms.n_states == 1:
            return self._common_one_state(_log_rate_one_state(terms, self.force))[1]
        mu, var = self._markov_mean_var(terms)
        return self._common_markov_n(mu, var)

    def profile_threshold(self, k: int, level: float = C.LEVEL_DEFAULT) -> float:
        """Threshold of the profile deviance for a ``level`` interval: χ²₁ with n known, N ln(1 + t²/(N − k)) with n
        profiled out (:func:`.summary_n.profile_threshold`)."""
        if not self.common:
            return float(chi2.ppf(level, 1))
        return profile_threshold(self.n_rows, k, level)

    def wald_z(self, k: int, level: float = C.LEVEL_DEFAULT) -> float:
        """Multiplier of the Wald (Hessian) interval: the normal quantile, or t_{N−k}·√(N/(N − k)) with n profiled
        out (:func:`.summary_n.wald_z`)."""
        if not self.common:
            return float(norm.ppf(0.5 * (1.0 + level)))
        return wald_z(self.n_rows, k, level)

    def nuisance(self, terms, k: int) -> list[dict]:
        """The fitted common n at the estimate ``terms`` of a model with ``k`` free parameters, as reported with the
        fit: its adjusted-profile estimate and 95 % interval (Cox & Reid 1987), the plain maximum-likelihood value,
        and how it was obtained; [] when n is known."""
        if not self.common:
            return []
        nr = self.n_rows
        if terms.n_states == 1:
            _, n_mle, xm1 = self._common_one_state(_log_rate_one_state(terms, self.force))
            z = np.minimum(_log_rate_one_state(terms, self.force) + self.log_mean, EXP_ARG_CAP)
            G = float(np.sum(xm1 - z))

            def f(n):
                return nr * gamma_h(n) - n * G - 0.5 * k * math.log(n)
            how = "Gamma likelihood of the means with one n for all rows"
        else:
            mu, var = self._markov_mean_var(terms)
            n_mle = self._common_markov_n(mu, var)
            q = float(np.sum((self.mean - mu) ** 2 / var))

            def f(n):
                return 0.5 * (nr - k) * math.log(n) - 0.5 * n * q
            how = "normal approximation of the means, variances σ²/n with one n for all rows"
        est, lo, hi = adjusted_n(f)
        lo_b, hi_b = SC.COMMON_N_BOUNDS
        note = (f"n is not reported by the source: one n common to all {nr} rows, fitted from the scatter of the "
                f"{'means' if self.kind == 'lifetime_means' else 'off-rates'} about the model ({how}); estimate "
                "and 95 % interval from its adjusted profile likelihood (Cox & Reid 1987: the maximum-likelihood n, "
                f"{n_mle:.4g}, counts {nr} rather than {nr - k} residual degrees of freedom); it absorbs "
                "digitisation error and model misfit, so it is the number of lifetimes per point the scatter is "
                "worth, not a count of events")
        if hi is None:
            note += f"; no upper end below {hi_b:g}: the means lie on the model closer than any n explains"
        if lo is None:
            note += f"; no lower end above {lo_b:g}"
        return [{"name": "n", "value": float(est), "unit": "", "ci95": [lo, hi] if lo is not None and hi is not None
                 else None, "ci95_lower": lo, "ci95_upper": hi, "mle": float(n_mle), "nuisance": True,
                 "tag": "fitted nuisance: n not reported, one n common to all rows",
                 "method": "adjusted profile likelihood (Cox & Reid 1987), threshold 3.841", "note": note}]

    # -- the log-likelihood ---------------------------------------------------------------------------------------
    def loglik(self, terms, mech=()) -> float:
        self._last_n_states = terms.n_states
        if terms.n_states == 1:
            lk = _log_rate_one_state(terms, self.force)
            if self.common:
                return _finite(self._common_one_state(lk)[0])
            km = np.exp(np.minimum(lk + self.log_mean, EXP_ARG_CAP))
            return _finite(self.const + float(np.sum(self.n_eff * (lk - km))))
        mu, var1 = self._markov_mean_var(terms)
        if not (np.all(np.isfinite(mu)) and np.all(var1 > 0)):
            return C.LL_FLOOR
        if self.common:
            v = var1 / self._common_markov_n(mu, var1)
        else:
            v = np.where(self.has_n, var1 / self.n_eff, self.var_known)
        if not np.all(v > 0):
            return C.LL_FLOOR
        return _finite(float(np.sum(-0.5 * (_LN_2PI + np.log(v)) - (self.mean - mu) ** 2 / (2.0 * v))))

    def loglik_grad(self, terms, mech=()):
        """(ℓ, ∂ℓ/∂ln k0, ∂ℓ/∂a, ∂ℓ/∂b) per term. One state: ∂ℓᵢ/∂ln kᵢ = nᵢ(1 − kᵢ m̄ᵢ). N states (normal
        approximation): ∂ℓᵢ/∂μᵢ = (m̄ᵢ − μᵢ)/vᵢ, ∂ℓᵢ/∂σᵢ² = [(m̄ᵢ − μᵢ)²/vᵢ² − 1/vᵢ]/(2nᵢ) where vᵢ = σᵢ²/nᵢ
        (0 where v is the given sem²), through :func:`phase_type_moments_grad`. With n profiled out the same with
        nᵢ = n̂ (the envelope theorem: ∂ℓ_p/∂θ = ∂ℓ/∂θ at n̂, where ∂ℓ/∂n = 0)."""
        self._last_n_states = terms.n_states
        if terms.n_states != 1:
            out = phase_type_moments_grad(terms, self.g_force)
            if out is None:
                return None
            mu, var, dmu, dvar = (v[self.g_inv] for v in out)
            nt = terms.log_k0.size
            if not (np.all(np.isfinite(mu)) and np.all(var > 0)):
                return C.LL_FLOOR, np.zeros(nt), np.zeros(nt), np.zeros(nt)
            n_row = np.full(self.n_rows, self._common_markov_n(mu, var)) if self.common else self.n_eff
            v = np.where(self.has_n, var / n_row, self.var_known)
            if not np.all(v > 0):
                return C.LL_FLOOR, np.zeros(nt), np.zeros(nt), np.zeros(nt)
            res = self.mean - mu
            ll = _finite(float(np.sum(-0.5 * (_LN_2PI + np.log(v)) - res * res / (2.0 * v))))
            g_mu = res / v
            g_var = np.where(self.has_n, (res * res / (v * v) - 1.0 / v) / (2.0 * n_row), 0.0)
            de = g_mu[:, None] * dmu + g_var[:, None] * dvar  # (rows, terms): ∂ℓ/∂e_t
            f = self.force
            return ll, de.sum(axis=0), (de * f[:, None]).sum(axis=0), (de * (f * f)[:, None]).sum(axis=0)
        lk, w = _log_rate_and_weights(terms, self.force)
        if self.common:
            ll, n, xm1 = self._common_one_state(lk)
            return (_finite(ll), *_term_grads(terms, self.force, w, -n * xm1))
        km = np.exp(np.minimum(lk + self.log_mean, EXP_ARG_CAP))
        ll = _finite(self.const + float(np.sum(self.n_eff * (lk - km))))
        return (ll, *_term_grads(terms, self.force, w, self.n_eff * (1.0 - km)))

    def predict_mean(self, terms, forces):
        """The model's mean lifetime at forces (N): 1/k (one state) or the phase-type mean."""
        f = np.atleast_1d(np.asarray(forces, dtype=float))
        if terms.n_states == 1:
            return np.exp(-_log_rate_one_state(terms, f))
        return phase_type_moments(terms, f)[0]


class SurvivalCurveLikelihood:
    """ℓ of survival curves at constant force, exact as interval-censored lifetimes (see the module docstring); a
    left-truncated curve (no n0, no row at time 0: :attr:`.summary.SurvivalCurveData.curve_starts`) conditionally
    on its N₀ bonds still bound at its first time t₁: the probability of a rupture in (t_{j−1}, t_j] is
    [S(t_{j−1}) − S(t_j)]/S(t₁) and of surviving the last time S(t_J)/S(t₁), exact for any model."""

    kind = "survival_curve"

    def __init__(self, data):
        self.data = data
        f_int, t0, dt, d, offsets, f_end, t_end, n_end = [], [], [], [], [0], [], [], []
        m_dt, m_d, m_offsets, cond = [], [], [0], []
        const = 0.0
        for (f, t, cnt, n0), s0 in zip(data.curves, data.starts, strict=True):
            prev_t, prev_n = s0, n0
            if s0 > 0.0:  # Markov: propagate from 0 to the start, then condition on being bound there
                m_dt.append(s0)
                m_d.append(0.0)
            cond.append(1 if s0 > 0.0 else 0)
            for tj, nj in zip(t, cnt, strict=True):
                f_int.append(f)
                t0.append(prev_t - s0)  # one state (memoryless): times since the start
                dt.append(tj - prev_t)
                d.append(prev_n - nj)
                m_dt.append(tj - prev_t)
                m_d.append(prev_n - nj)
                const -= gammaln(prev_n - nj + 1.0)
                prev_t, prev_n = tj, nj
            offsets.append(len(dt))
            m_offsets.append(len(m_dt))
            f_end.append(f)
            t_end.append(float(t[-1]) - s0)
            n_end.append(float(cnt[-1]))
            const += gammaln(n0 + 1.0) - gammaln(cnt[-1] + 1.0)
        self.f_int, self.t0, self.dt, self.d = (np.ascontiguousarray(v, dtype=np.float64) for v in (f_int, t0, dt, d))
        self.offsets = np.asarray(offsets, dtype=np.int64)
        self.m_dt, self.m_d = (np.ascontiguousarray(v, dtype=np.float64) for v in (m_dt, m_d))
        self.m_offsets = np.asarray(m_offsets, dtype=np.int64)
        self.cond = np.asarray(cond, dtype=np.int64)
        self.f_end, self.t_end, self.n_end = (np.ascontiguousarray(v, dtype=np.float64) for v in (f_end, t_end, n_end))
        self.const = float(const)
        self.has_d = self.d > 0
        self.warnings: list[str] = []
        if data.from_fraction:
            self.warnings.append("survival_curve: counts are fraction x n0 (not rounded): a fraction read from a plot "
                                 "carries its reading error into the counts")
        for i in data.truncated:
            f, _t, _cnt, n0 = data.curves[i]
            self.warnings.append(
                f"survival_curve: the curve at {f * 1e12:.4g} pN has no n0 and no row at time 0: it is fitted "
                f"conditionally on the {n0:g} bonds still bound at its first time, {data.starts[i]:.4g} s (left "
                "truncation: P(rupture in (t_{j-1}, t_j] | bound at t_1) = [S(t_{j-1}) - S(t_j)]/S(t_1), exact for "
                "any model); bonds that broke before that time are not in the data")

    @property
    def n(self) -> int:
        return self.data.n

    def _one_state_parts(self, terms):
        lk_i, w_i = _log_rate_and_weights(terms, self.f_int)
        lk_e, w_e = _log_rate_and_weights(terms, self.f_end)
        k_i, k_e = np.exp(lk_i), np.exp(lk_e)
        x = k_i * self.dt
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            l1m = np.where(x > 0, np.log(-np.expm1(-x)), _LN_TINY)
        l1m = np.maximum(l1m, _LN_TINY)
        ll = self.const + float(np.sum(np.where(self.has_d, self.d * (-k_i * self.t0 + l1m), 0.0))) \
            - float(np.sum(self.n_end * k_e * self.t_end))
        return ll, k_i, w_i, k_e, w_e, x

    def loglik(self, terms, mech=()) -> float:
        if terms.n_states == 1:
            return _finite(self._one_state_parts(terms)[0])
        uf, inv = np.unique(self.f_end, return_inverse=True)
        Wu = np.stack([full_rates(terms, float(f)) for f in uf])
        Wg = np.ascontiguousarray(Wu[inv])
        ll = _markov_curves_ll(Wg, terms.p0, terms.n_states, self.m_dt, self.m_d, self.m_offsets, self.n_end,
                               self.cond)
        return _finite(self.const + ll)

    def loglik_grad(self, terms, mech=()):
        """(ℓ, ∂ℓ/∂ln k0, ∂ℓ/∂a, ∂ℓ/∂b) for one-state bonds (None otherwise): ∂ℓ/∂ln k of an interval is
        d k [−t_{j−1} + Δ e^{−kΔ}/(1 − e^{−kΔ})], of a curve's end −N_J k t_J."""
        if terms.n_states != 1:
            return None
        ll, k_i, w_i, k_e, w_e, x = self._one_state_parts(terms)
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            ratio = np.where(x > 1e-300, np.exp(-x) / -np.expm1(-x), 0.0)  # e^{-x}/(1 - e^{-x})
        g_i = np.where(self.has_d, self.d * (-k_i * self.t0 + x * ratio), 0.0)
        g_e = -self.n_end * k_e * self.t_end
        a = _term_grads(terms, self.f_int, w_i, g_i)
        b = _term_grads(terms, self.f_end, w_e, g_e)
        return (_finite(ll), a[0] + b[0], a[1] + b[1], a[2] + b[2])


class RampMeansLikelihood:
    """ℓ of mean rupture forces under constant loading rates: Normal(μ_F, σ_F²/n) per row, μ_F and σ_F² from the
    rupture-force density under F = r t (see the module docstring)."""

    kind = "ramp_means"

    def __init__(self, data):
        self.data = data
        self.rates = np.ascontiguousarray(data.loading_rate_n_s)
        self.means = np.ascontiguousarray(data.mean_rupture_force_n)
        self.n_ev = np.ascontiguousarray(data.n_events)
        sd = data.sd_eff
        self.f_hint = np.maximum(2.0 * self.means, self.means + SC.RAMP_MARKOV_SPAN_SD * sd)
        #: Markov force steps (matrix exponentials) taken by all likelihood evaluations so far (the fit's cost).
        self.markov_steps = 0

    @property
    def warnings(self) -> list[str]:
        out = []
        if float(self.n_ev.min()) < 10:
            out.append(f"ramp_means: the normal approximation of the mean rupture force is used with n as small as "
                       f"{float(self.n_ev.min()):g}")
        return out

    @property
    def n(self) -> int:
        return self.data.n

    def moments(self, terms):
        mu, var, steps = _ramp_moments(terms, self.rates, self.f_hint)
        self.markov_steps += steps
        return mu, var

    def _ll(self, mu, var):
        v = var / self.n_ev
        if not (np.all(np.isfinite(mu)) and np.all(v > 0)):
            return C.LL_FLOOR
        return _finite(float(np.sum(-0.5 * (_LN_2PI + np.log(v)) - (self.means - mu) ** 2 / (2.0 * v))))

    def loglik(self, terms, mech=()) -> float:
        return self._ll(*self.moments(terms))

    def loglik_grad(self, terms, mech=()):
        """(ℓ, ∂ℓ/∂ln k0, ∂ℓ/∂a, ∂ℓ/∂b) per term for one-state bonds with b = 0 (None otherwise), through
        ∂ℓ/∂μ = n(F̄ − μ)/σ², ∂ℓ/∂σ² = −1/(2σ²) + n(F̄ − μ)²/(2σ⁴) and the derivatives of the moments
        (:func:`_one_state_ramp_moments_grad`)."""
        if terms.n_states != 1 or terms.b.any():
            return None
        mu, var, dmu, dvar = ramp_moments_grad(terms, self.rates)
        ll = self._ll(mu, var)
        if ll <= C.LL_FLOOR:
            return ll, np.zeros(terms.log_k0.size), np.zeros(terms.a.size), np.zeros(terms.b.size)
        res = self.means - mu
        g_mu = self.n_ev * res / var
        g_var = -0.5 / var + self.n_ev * res * res / (2.0 * var * var)
        g = g_mu @ dmu + g_var @ dvar
        nt = terms.log_k0.size
        return ll, g[:nt], g[nt:], np.zeros(nt)


def make_summary_likelihood(data):
    """The likelihood object of a summary data set."""
    if data.kind in ("lifetime_means", "off_rates"):
        return LifetimeMeansLikelihood(data)
    if data.kind == "survival_curve":
        return SurvivalCurveLikelihood(data)
    return RampMeansLikelihood(data)
