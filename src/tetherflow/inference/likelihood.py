"""Exact log-likelihoods of the three data kinds, for every bond kind (physics.md §10).

Notation of physics.md §10: bound-state probabilities p, dp/dt = Q(F) p, unbinding rates u(F), survival
S = 1ᵀp, lifetime density f = uᵀp. One-state bonds (Bell 1978; two-pathway catch-slip, Evans et al. 2004; Dembo
et al. 1988) have closed forms; N-state Markov bonds are propagated with exact matrix exponentials (the
non-negative scaling-and-squaring kernel of ``tetherflow.bonds``, accurate for rates of 1e8 1/s and rate x time
far beyond), renormalised after every step so that ln S is accumulated in log space and never underflows.

- Lifetimes at constant force, right-censored: ℓ = Σ_unc ln f(tᵢ) + Σ_cens ln S(cᵢ), S(t) = 1ᵀe^{Qt}p₀,
  f(t) = uᵀe^{Qt}p₀ (phase-type); one state: ℓ = Σ_unc ln k(Fᵢ) − Σ_all k(Fᵢ)tᵢ.
- Rupture forces under a ramp F = r t (Evans & Ritchie 1997): f(F) = uᵀp(F)/r, dp/dF = Q(F)p/r; one state:
  ln f = ln k(F) − ln r − ∫₀^F k/r dF (the integral in closed form, in log space).
- Detachment assays: ℓ = Σ ln C(nᵢ, aᵢ) + aᵢ ln Pᵢ + (nᵢ − aᵢ) ln(1 − Pᵢ), Pᵢ the survival along the simulated
  tension of row i (clipped at 0), at the row's time or when the cell reaches the wall; the tension histories
  do not depend on the bond and are simulated once per mechanics (cached). Polydisperse cells: Pᵢ = Σ_k w_k
  Pᵢ(r_k), Gauss-Hermite nodes in ln r for a lognormal radius.

Stability: rate exponents are capped at EXP_ARG_CAP (700), ln(1 − P) is log(−expm1(−H)), and a log-likelihood
that is not finite is returned as LL_FLOOR, so optimisers never see NaN or inf.
"""

from __future__ import annotations

import math
from collections import OrderedDict

import numpy as np
from scipy.special import gammaln, logsumexp

from ..constants import EXP_ARG_CAP
from ..validation import ParameterError
from . import _engine
from . import constants as C
from .likelihood_kernels import (  # (re-exported: the tests read two of the kernels here)
    _finite,
    _log_rate_and_weights,
    _log_rate_one_state,
    _markov_lifetimes_ll,
    _markov_log_survivals,
    _markov_ramp_ll,
    _one_state_log_hazard_terms,
    _one_state_log_hazards,
    _one_state_ramp_ll,
    full_rates,
)

__all__ = ["DetachmentLikelihood", "LifetimeLikelihood", "RampLikelihood", "make_likelihood"]

# ---------------------------------------------------------------------------------------------------------------
# the likelihoods
# ---------------------------------------------------------------------------------------------------------------


class LifetimeLikelihood:
    """ℓ of lifetimes at constant force with right-censoring (physics.md §10)."""

    kind = "lifetimes"

    def __init__(self, data):
        self.data = data
        f, t, c = data.force_n, data.lifetime_s, data.censored
        self.force, self.time, self.cens = f, t, c
        self.log_t = np.log(t)
        self.unc = ~c
        # groups of equal force, times sorted within each (Markov kernel)
        uf, inv = np.unique(f, return_inverse=True)
        order = np.lexsort((t, inv))
        self.g_force = uf
        self.g_times = np.ascontiguousarray(t[order])
        self.g_cens = np.ascontiguousarray(c[order])
        counts = np.bincount(inv, minlength=uf.size)
        self.g_offsets = np.concatenate(([0], np.cumsum(counts))).astype(np.int64)
        self.warnings: list[str] = []

    @property
    def n(self) -> int:
        return self.data.n

    def loglik(self, terms, mech=()) -> float:
        if terms.n_states == 1:
            lk = _log_rate_one_state(terms, self.force)
            ll = lk[self.unc].sum() - np.exp(np.minimum(lk + self.log_t, EXP_ARG_CAP)).sum()
            return _finite(ll)
        Wg = np.stack([full_rates(terms, f) for f in self.g_force])
        ug = np.ascontiguousarray(Wg[:, terms.n_states, : terms.n_states])
        ll = _markov_lifetimes_ll(Wg, ug, terms.p0, terms.n_states, self.g_times, self.g_cens, self.g_offsets)
        return _finite(ll)

    def loglik_grad(self, terms, mech=()):
        """(ℓ, ∂ℓ/∂ln k0, ∂ℓ/∂a, ∂ℓ/∂b) per term for one-state bonds (None for Markov bonds).

        With e_im = ln k0_m + a_m F_i + b_m F_i², ∂ℓ/∂e_im = w_im (δ_i − k_i t_i), w_im = k_im / k_i,
        δ_i = 1 for an uncensored lifetime (from ℓ = Σ_unc ln k_i − Σ k_i t_i, physics.md §10).
        """
        if terms.n_states != 1:
            return None
        f = self.force
        lk, w = _log_rate_and_weights(terms, f)
        k_t = np.exp(np.minimum(lk + self.log_t, EXP_ARG_CAP))
        ll = lk[self.unc].sum() - k_t.sum()
        de = w * (self.unc.astype(float) - k_t)[:, None]
        return (_finite(ll), de.sum(axis=0), (de * f[:, None]).sum(axis=0), (de * (f * f)[:, None]).sum(axis=0))


class RampLikelihood:
    """ℓ of rupture forces under constant loading rates F = r t (Evans & Ritchie 1997; physics.md §10)."""

    kind = "ramp"

    def __init__(self, data):
        self.data = data
        self.rates = np.ascontiguousarray(data.loading_rate_n_s)
        self.forces = np.ascontiguousarray(data.rupture_force_n)
        self.groups = []
        for r in np.unique(self.rates):
            fo = np.sort(self.forces[self.rates == r])
            grid = np.linspace(0.0, fo.max(), C.RAMP_GRID_STEPS + 1)
            nodes = np.unique(np.concatenate((grid, fo)))
            idx = np.searchsorted(nodes, fo).astype(np.int64)
            self.groups.append((float(r), nodes, idx, np.ascontiguousarray(fo)))
        self.warnings: list[str] = []

    @property
    def n(self) -> int:
        return self.data.n

    def loglik(self, terms, mech=()) -> float:
        if terms.n_states == 1:
            return _finite(_one_state_ramp_ll(self.rates, self.forces, terms.log_k0, terms.a, terms.b))
        ll = 0.0
        for r, nodes, idx, fo in self.groups:
            ll += _markov_ramp_ll(nodes, r, idx, fo, terms.src, terms.dst, terms.log_k0, terms.a, terms.b,
                                  terms.n_states, terms.p0)
        return _finite(ll)

    def log_density(self, terms) -> np.ndarray:
        """ln f(F_i) of every observation (Evans & Ritchie 1997; physics.md §10), one-state or Markov."""
        out = np.empty(self.forces.size)
        for i in range(self.forces.size):
            f = self.forces[i : i + 1]
            r = self.rates[i : i + 1]
            if terms.n_states == 1:
                out[i] = _one_state_ramp_ll(r, f, terms.log_k0, terms.a, terms.b)
            else:
                nodes = np.linspace(0.0, f[0], C.RAMP_GRID_STEPS + 1)
                out[i] = _markov_ramp_ll(nodes, float(r[0]), np.array([nodes.size - 1]), f, terms.src, terms.dst,
                                         terms.log_k0, terms.a, terms.b, terms.n_states, terms.p0)
        return out

    def loglik_grad(self, terms, mech=()):
        """(ℓ, ∂ℓ/∂ln k0, ∂ℓ/∂a, ∂ℓ/∂b) per term for one-state bonds with b = 0 (None otherwise).

        ℓ_i = ln k(F_i) − ln r_i − Σ_m H_im, H_im = k0_m F_i φ(a_m F_i)/r_i, φ(z) = (e^z − 1)/z (Evans & Ritchie
        1997); ∂H_im/∂a_m = H_im F_i ψ(a_m F_i), ψ = d ln φ/dz = 1/(1 − e^{−z}) − 1/z (→ 1/2 + z/12 at 0).
        """
        if terms.n_states != 1 or terms.b.any():
            return None
        f, r = self.forces, self.rates
        z = terms.a[None, :] * f[:, None]
        e = terms.log_k0[None, :] + z
        capped = e > EXP_ARG_CAP
        e = np.minimum(e, EXP_ARG_CAP)
        m = e.max(axis=1)
        ex = np.exp(e - m[:, None])
        tot = ex.sum(axis=1)
        lk = m + np.log(tot)
        w = ex / tot[:, None]
        az = np.abs(z)
        small = az < 1e-6
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            log_phi = np.where(small, 0.5 * z, np.where(z > 0, z + np.log(-np.expm1(-az)) - np.log(az),
                                                        np.log(-np.expm1(-az)) - np.log(az)))
            psi = np.where(small, 0.5 + z / 12.0, 1.0 / (-np.expm1(-z)) - 1.0 / z)
        lh = np.minimum(terms.log_k0[None, :] + np.log(f / r)[:, None] + log_phi, EXP_ARG_CAP)
        h = np.exp(lh)
        ll = np.sum(lk - np.log(r)) - h.sum()
        d_lk0 = (np.where(capped, 0.0, w) - h).sum(axis=0)
        d_a = (np.where(capped, 0.0, w) * f[:, None] - h * f[:, None] * psi).sum(axis=0)
        return (_finite(ll), d_lk0, d_a, np.zeros(terms.b.size))


def gauss_hermite_lognormal(spread: float, n_nodes: int = C.GH_NODES):
    """Nodes (multipliers of the median radius) and weights of a lognormal radius, ln r ~ N(ln r_med, spread²),
    by Gauss-Hermite quadrature in ln r (physics.md §10): r_k = r_med exp(√2 spread x_k), w_k = ω_k/√π."""
    if spread <= 0.0:
        return np.ones(1), np.ones(1)
    x, w = np.polynomial.hermite.hermgauss(n_nodes)
    return np.exp(math.sqrt(2.0) * spread * x), w / math.sqrt(math.pi)


class DetachmentLikelihood:
    """ℓ of a detachment assay: binomial counts with P from the survival along simulated tension histories.

    Parameters
    ----------
    data : DetachmentData
    scenario : Scenario
        Cell, fluid, tether and flow profile; its shear rate is replaced by each row's
        (:func:`_engine.with_shear_rate`).
    radius_spread : float
        Standard deviation of ln r for polydisperse cells (0 = monodisperse); the scenario's radius is the median.
    n_nodes : int
        Gauss-Hermite nodes in ln r when ``radius_spread > 0``.
    n_jobs : int
        Processes used when histories must be re-simulated for new mechanics (after the first set).

    Notes
    -----
    A row with a ``time`` reads the survival at that time; if the cell reached the wall (1.2 r) before it, the
    survival is read at the wall: near the wall several pili attach (physics.md §1) and the single-bond model
    stops there, so a cell that survived to the wall counts as attached. A row without ``time`` reads the survival
    when the cell reaches the wall; if a run ends without reaching it (time limit), the survival at the end of
    the run is used and a warning says so.
    """

    kind = "detachment"

    def __init__(self, data, scenario, *, radius_spread: float = 0.0, n_nodes: int = C.GH_NODES,
                 n_jobs: int = C.N_JOBS_DEFAULT):
        if scenario is None:
            raise ParameterError("detachment data need --scenario: the cell, fluid, tether and flow profile whose "
                                 "tension histories carry the bond (each row's shear rate replaces the scenario's)")
        if not (radius_spread >= 0.0 and math.isfinite(radius_spread)):
            raise ParameterError(f"radius_spread = {radius_spread!r} is out of range: must be >= 0 (sd of ln r)")
        self.data = data
        self.scenario = scenario
        self.radius_spread = float(radius_spread)
        self.mult, self.weights = gauss_hermite_lognormal(self.radius_spread, n_nodes)
        self.log_w = np.log(self.weights)
        self.n_jobs = int(n_jobs)
        self.attached = data.attached.astype(np.float64)
        self.total = data.total.astype(np.float64)
        self.log_binom = float(np.sum(gammaln(self.total + 1) - gammaln(self.attached + 1)
                                      - gammaln(self.total - self.attached + 1)))
        self._cache: OrderedDict = OrderedDict()
        self._n_sim_batches = 0
        self.warnings: list[str] = []
        self.n_simulations = 0
        #: Trial values of the free mechanics that gave no valid simulation (rejected steps), and the first reason.
        self.n_rejected = 0
        self.rejected_reason = ""

    @property
    def n(self) -> int:
        return self.data.n

    def with_counts(self, attached) -> DetachmentLikelihood:
        """The same design (and cached histories) with other attached counts (parametric bootstrap)."""
        new = object.__new__(DetachmentLikelihood)
        new.__dict__.update(self.__dict__)
        new.attached = np.asarray(attached, dtype=np.float64)
        new.log_binom = float(np.sum(gammaln(self.total + 1) - gammaln(new.attached + 1)
                                     - gammaln(self.total - new.attached + 1)))
        new.data = type(self.data).from_arrays(self.data.shear_rate_1_s, new.attached, self.total,
                                               self.data.time_s, source=self.data.source, synthetic=True)
        new.warnings = []
        return new

    # -- histories ---------------------------------------------------------------------------------------------
    def scenario_for(self, mech=()):
        sc = self.scenario
        for key, v in mech:
            sc = _engine.with_parameter(sc, key, v)
        return sc

    def _prepare(self, mech, shear_rates=None, times=None):
        """Histories cut at each row's read-out time, concatenated: (t_all, f_all, offsets, warnings)."""
        sc = self.scenario_for(mech)
        s_rows = self.data.shear_rate_1_s if shear_rates is None else np.asarray(shear_rates, dtype=float)
        t_rows = self.data.time_s if times is None else np.asarray(times, dtype=float)
        r_med = sc.cell.radius_m
        uniq = sorted(set(float(s) for s in s_rows))
        jobs = []
        for s in uniq:
            need = t_rows[(s_rows == s) & np.isfinite(t_rows)]
            base = _engine.with_shear_rate(sc, s)
            if need.size:
                base = _engine.with_time_window(base, float(need.max()))
            for m in self.mult:
                jobs.append(_engine.with_parameter(base, "cell.radius", r_med * m) if m != 1.0 else base)
        n_jobs = self.n_jobs if self._n_sim_batches > 0 else 1
        try:
            hist = _engine.simulate_histories(jobs, n_jobs=n_jobs)
        except _engine.InvalidSimulation as e:  # name the data row (its first line) whose shear rate this was
            rows = np.flatnonzero(np.isclose(s_rows, e.shear_rate_1_s, rtol=1e-9, atol=0.0))
            if shear_rates is not None or rows.size == 0:
                raise
            from .data import row_location

            raise ParameterError(f"{row_location(self.data, int(rows[0]), 'shear_rate')}: {e}") from None
        self._n_sim_batches += 1
        self.n_simulations += len(jobs)
        by_s = {s: hist[i * self.mult.size:(i + 1) * self.mult.size] for i, s in enumerate(uniq)}
        t_parts, f_parts, offsets = [], [], [0]
        warn = []
        n_after, n_nowall, n_thin = 0, 0, 0
        for s, tr in zip(s_rows, t_rows, strict=True):
            for t, f, reached, t_end, thinned in by_s[float(s)]:
                end = t_end
                n_thin += bool(thinned)
                if math.isfinite(tr):
                    if tr <= t_end:
                        end = tr
                    elif reached:
                        n_after += 1
                    else:
                        n_nowall += 1
                elif not reached:
                    n_nowall += 1
                k = int(np.searchsorted(t, end, side="left"))
                if k < t.size and t[k] == end:
                    tt, ff = t[: k + 1], f[: k + 1]
                else:
                    fe = f[k - 1] + (f[k] - f[k - 1]) * (end - t[k - 1]) / (t[k] - t[k - 1])
                    tt, ff = np.concatenate((t[:k], [end])), np.concatenate((f[:k], [fe]))
                t_parts.append(tt)
                f_parts.append(ff)
                offsets.append(offsets[-1] + tt.size)
        if n_after:
            warn.append(f"detachment: {n_after} row/radius histories reach the wall (1.2 r) before the row's time; "
                        "their survival is read at the wall (multi-pilus attachment takes over there, physics.md §1)")
        if n_nowall:
            warn.append(f"detachment: {n_nowall} row/radius histories end without reaching the wall (time limit); "
                        "their survival is read at the end of the simulated time")
        if n_thin:
            warn.append(f"detachment: {n_thin} row/radius histories were longer than the output buffer and kept "
                        "every n-th step; their survival is that of the interpolated tension (shorter row times "
                        "avoid it)")
        return (np.ascontiguousarray(np.concatenate(t_parts)), np.ascontiguousarray(np.concatenate(f_parts)),
                np.asarray(offsets, dtype=np.int64), warn)

    def histories(self, mech=()):
        """The concatenated histories for mechanics ``mech`` (cached), or None for trial mechanics that give no
        valid simulation: such a point is a rejected step (ℓ = LL_FLOOR), counted in ``n_rejected``. The first
        set (the scenario's own mechanics) must be valid: its error is raised."""
        key = tuple(mech)
        if key in self._cache:
            self._cache.move_to_end(key)
            return self._cache[key]
        try:
            h = self._prepare(mech)
        except ParameterError as e:
            if not mech or self._n_sim_batches == 0:
                raise
            self._n_sim_batches += 1
            self.n_rejected += 1
            self.rejected_reason = self.rejected_reason or str(e)
            h = None
        self._cache[key] = h
        if not self.warnings and h is not None:
            self.warnings = list(h[3])
        while len(self._cache) > C.HISTORY_CACHE_SIZE:
            self._cache.popitem(last=False)
        return h

    # -- survival and likelihood -------------------------------------------------------------------------------
    def _log_p(self, terms, hist):
        t_all, f_all, offsets, _ = hist
        if terms.n_states == 1:
            lh = _one_state_log_hazards(t_all, f_all, offsets, terms.log_k0, terms.a, terms.b)
            with np.errstate(over="ignore", divide="ignore"):
                h = np.exp(np.minimum(lh, EXP_ARG_CAP))
                lp = -h
                l1m = np.where(h > 0.0, np.log(-np.expm1(-h)), C.LN_TINY)
        else:
            lp, l1m = _markov_log_survivals(t_all, f_all, offsets, terms.src, terms.dst, terms.log_k0, terms.a,
                                            terms.b, terms.n_states, terms.p0)
        nm = self.mult.size
        lp = lp.reshape(-1, nm)
        l1m = l1m.reshape(-1, nm)
        if nm > 1:
            lp = logsumexp(lp + self.log_w, axis=1)
            l1m = logsumexp(l1m + self.log_w, axis=1)
        else:
            lp, l1m = lp[:, 0], l1m[:, 0]
        return np.maximum(lp, -1e300), np.maximum(l1m, C.LN_TINY)

    def log_survival(self, terms, mech=()):
        """(ln P, ln(1 − P)) per row for the data's rows."""
        h = self.histories(mech)
        if h is None:
            raise ParameterError(f"detachment: the mechanics {dict(mech)} give no valid simulation: "
                                 f"{self.rejected_reason}")
        return self._log_p(terms, h)

    def loglik(self, terms, mech=()) -> float:
        if self.histories(mech) is None:
            return C.LL_FLOOR
        lp, l1m = self.log_survival(terms, mech)
        a, n = self.attached, self.total
        ll = self.log_binom + np.sum(np.where(a > 0, a * lp, 0.0)) + np.sum(np.where(n - a > 0, (n - a) * l1m, 0.0))
        return _finite(ll)

    def loglik_grad(self, terms, mech=()):
        """(ℓ, ∂ℓ/∂ln k0, ∂ℓ/∂a, ∂ℓ/∂b) per term for one-state bonds with b = 0 (None otherwise); the mechanics
        are held fixed. ∂ℓ/∂H_ik = −w_k e^{−H_ik} [a/P − (n − a)/(1 − P)] for row i and radius node k."""
        if terms.n_states != 1 or terms.b.any():
            return None
        hist = self.histories(mech)
        if hist is None:
            z = np.zeros(terms.log_k0.size)
            return C.LL_FLOOR, z, z.copy(), z.copy()
        t_all, f_all, offsets, _ = hist
        lh, dl = _one_state_log_hazard_terms(t_all, f_all, offsets, terms.log_k0, terms.a)
        nm = self.mult.size
        h_t = np.exp(lh)  # (rows * nodes, terms)
        H = h_t.sum(axis=1)
        with np.errstate(divide="ignore", over="ignore"):
            lp_k = -H
            l1m_k = np.where(H > 0.0, np.log(-np.expm1(-H)), C.LN_TINY)
        lp_k, l1m_k = lp_k.reshape(-1, nm), l1m_k.reshape(-1, nm)
        if nm > 1:
            lp = logsumexp(lp_k + self.log_w, axis=1)
            l1m = logsumexp(l1m_k + self.log_w, axis=1)
        else:
            lp, l1m = lp_k[:, 0], l1m_k[:, 0]
        lp = np.maximum(lp, -1e300)
        l1m = np.maximum(l1m, C.LN_TINY)
        a, n = self.attached, self.total
        ll = self.log_binom + np.sum(np.where(a > 0, a * lp, 0.0)) + np.sum(np.where(n - a > 0, (n - a) * l1m, 0.0))
        base = self.log_w[None, :] + lp_k
        with np.errstate(over="ignore"):
            r_p = np.exp(np.minimum(base - lp[:, None], EXP_ARG_CAP))
            r_q = np.exp(np.minimum(base - l1m[:, None], EXP_ARG_CAP))
        dH = -(a[:, None] * r_p - (n - a)[:, None] * r_q)  # (rows, nodes)
        dH = dH.reshape(-1)[:, None]
        d_lk0 = np.sum(dH * h_t, axis=0)
        d_a = np.sum(dH * h_t * dl, axis=0)
        return (_finite(ll), d_lk0, d_a, np.zeros(terms.b.size))

    def predict(self, terms, mech, shear_rates, times=None):
        """P (survival probability) at new shear rates (and times; NaN = at the wall), for predictions."""
        s = np.atleast_1d(np.asarray(shear_rates, dtype=float))
        t = np.full(s.shape, np.nan) if times is None else np.broadcast_to(np.asarray(times, dtype=float), s.shape)
        key = ("predict", tuple(mech), tuple(s), tuple(np.nan_to_num(t, nan=-1.0)))
        if key not in self._cache:
            self._cache[key] = self._prepare(mech, s, t)
            while len(self._cache) > C.HISTORY_CACHE_SIZE:
                self._cache.popitem(last=False)
        lp, _ = self._log_p(terms, self._cache[key])
        return np.exp(lp)


def make_likelihood(data, *, scenario=None, radius_spread: float = 0.0, n_jobs: int = C.N_JOBS_DEFAULT):
    """The likelihood object of a data set (LifetimeLikelihood, RampLikelihood or DetachmentLikelihood; the summary
    kinds' likelihoods are in :mod:`.summary_likelihood`)."""
    if data.kind in ("lifetime_means", "off_rates", "survival_curve", "ramp_means"):
        from .summary_likelihood import make_summary_likelihood

        return make_summary_likelihood(data)
    if data.kind == "lifetimes":
        return LifetimeLikelihood(data)
    if data.kind == "ramp":
        return RampLikelihood(data)
    return DetachmentLikelihood(data, scenario, radius_spread=radius_spread, n_jobs=n_jobs)
