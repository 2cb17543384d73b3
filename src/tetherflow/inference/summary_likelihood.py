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
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import gammaln
from scipy.stats import chi2, norm

from .._jit import jit
from ..bonds.kernels import bound_step, expm_bound2, expm_stochastic, log_term_integral
from ..constants import EXP_ARG_CAP
from . import constants as C
from . import summary_constants as SC
from .likelihood_kernels import (
    _ACCEPT_LOG_DECAY,
    _advance_bound,
    _finite,
    _log_rate_one_state,
    _log_rates_at,
    full_rates,
)
from .summary_n import adjusted_n, gamma_h, gamma_shape_mle, profile_threshold, wald_z

__all__ = ["LifetimeMeansLikelihood", "RampMeansLikelihood", "SurvivalCurveLikelihood", "make_summary_likelihood",
           "phase_type_moments", "phase_type_moments_grad", "ramp_moments", "ramp_moments_grad"]

_LN_TINY = C.LN_TINY
_LN_2PI = math.log(2.0 * math.pi)


# ---------------------------------------------------------------------------------------------------------------
# moments
# ---------------------------------------------------------------------------------------------------------------


def phase_type_moments(terms, forces):
    """(mean, variance) of the lifetime at each constant force (N): phase-type with sub-generator Q(F) over the
    bound states and start p₀ (Neuts 1981; physics.md §10): μ = 1ᵀ(−Q)⁻¹p₀, E t² = 2·1ᵀ(−Q)⁻²p₀. NaN where −Q is
    singular (a bond that can never break)."""
    f = np.atleast_1d(np.asarray(forces, dtype=float))
    n = terms.n_states
    e = np.minimum(terms.log_k0[None, :] + terms.a[None, :] * f[:, None] + terms.b[None, :] * (f * f)[:, None],
                   EXP_ARG_CAP)
    k = np.exp(e)  # (forces, terms), the rate of each transition src -> dst
    Q = np.zeros((f.size, n, n))
    for t in range(terms.src.size):
        i, j = int(terms.src[t]), int(terms.dst[t])
        Q[:, i, i] -= k[:, t]
        if j < n:
            Q[:, j, i] += k[:, t]
    mu = np.full(f.size, np.nan)
    var = np.full(f.size, np.nan)
    try:
        x = np.linalg.solve(-Q, np.broadcast_to(terms.p0, (f.size, n))[..., None])
        y = np.linalg.solve(-Q, x)
    except np.linalg.LinAlgError:
        return _phase_type_one_by_one(Q, terms.p0)
    m, m2 = x[..., 0].sum(axis=1), 2.0 * y[..., 0].sum(axis=1)
    ok = np.isfinite(m) & np.isfinite(m2) & (m > 0)
    mu[ok], var[ok] = m[ok], m2[ok] - m[ok] ** 2
    return mu, var


def phase_type_moments_grad(terms, forces):
    """(mean, variance, ∂mean/∂e, ∂variance/∂e) of the phase-type lifetime at each force, e_t = ln k_t the
    log-rate of every transition (shape (forces, terms)); with A = −Q, x = A⁻¹p₀, y = A⁻¹x, z = A⁻ᵀ1, w = A⁻ᵀz:
    ∂μ = zᵀ(∂Q)x and ∂(1ᵀy) = zᵀ(∂Q)y + wᵀ(∂Q)x, where a transition i -> j of rate k contributes
    ∂Q/∂e = k(E_ji − E_ii) (no E_ji to the unbound state). None where −Q is singular."""
    f = np.atleast_1d(np.asarray(forces, dtype=float))
    n = terms.n_states
    e = terms.log_k0[None, :] + terms.a[None, :] * f[:, None] + terms.b[None, :] * (f * f)[:, None]
    capped = e > EXP_ARG_CAP
    k = np.exp(np.minimum(e, EXP_ARG_CAP))
    Q = np.zeros((f.size, n, n))
    src, dst = terms.src.astype(np.int64), terms.dst.astype(np.int64)
    for t in range(src.size):
        Q[:, src[t], src[t]] -= k[:, t]
        if dst[t] < n:
            Q[:, dst[t], src[t]] += k[:, t]
    A = -Q
    At = np.swapaxes(A, 1, 2)
    try:
        x = np.linalg.solve(A, np.broadcast_to(terms.p0, (f.size, n))[..., None])[..., 0]
        y = np.linalg.solve(A, x[..., None])[..., 0]
        z = np.linalg.solve(At, np.ones((f.size, n, 1)))[..., 0]
        w = np.linalg.solve(At, z[..., None])[..., 0]
    except np.linalg.LinAlgError:
        return None
    mu = x.sum(axis=1)
    e2 = 2.0 * y.sum(axis=1)
    zf = np.concatenate((z, np.zeros((f.size, 1))), axis=1)  # z of the unbound state is 0
    wf = np.concatenate((w, np.zeros((f.size, 1))), axis=1)
    dz = zf[:, dst] - z[:, src]  # (forces, terms)
    dw = wf[:, dst] - w[:, src]
    dmu = k * x[:, src] * dz
    de2 = 2.0 * k * (y[:, src] * dz + x[:, src] * dw)
    dmu[capped] = 0.0
    de2[capped] = 0.0
    var = e2 - mu * mu
    return mu, var, dmu, de2 - 2.0 * mu[:, None] * dmu


def _phase_type_one_by_one(Q, p0):
    mu = np.full(Q.shape[0], np.nan)
    var = np.full(Q.shape[0], np.nan)
    for i in range(Q.shape[0]):
        try:
            x = np.linalg.solve(-Q[i], p0)
            y = np.linalg.solve(-Q[i], x)
        except np.linalg.LinAlgError:
            continue
        m, m2 = float(x.sum()), 2.0 * float(y.sum())
        if np.isfinite(m) and np.isfinite(m2) and m > 0:
            mu[i], var[i] = m, m2 - m * m
    return mu, var


def _gl_u_nodes():
    """Gauss-Legendre nodes in u over the panels RAMP_U_EDGES with weights × e^{-u}, plus the last edge carrying the
    tail mass e^{-u_end}."""
    x, w = np.polynomial.legendre.leggauss(SC.RAMP_GL_NODES)
    edges = np.asarray(SC.RAMP_U_EDGES)
    us, ws = [], []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        u = 0.5 * (hi - lo) * x + 0.5 * (hi + lo)
        us.append(u)
        ws.append(0.5 * (hi - lo) * w * np.exp(-u))
    us.append([edges[-1]])
    ws.append([math.exp(-edges[-1])])
    return np.ascontiguousarray(np.concatenate(us)), np.ascontiguousarray(np.concatenate(ws))


_U_NODES, _U_WEIGHTS = _gl_u_nodes()


@jit
def _rate_over_r(f, r, log_k0, a, b):
    s = 0.0
    for m in range(log_k0.size):
        e = log_k0[m] + a[m] * f + b[m] * f * f
        if e > EXP_ARG_CAP:
            e = EXP_ARG_CAP
        s += math.exp(e)
    return s / r


@jit
def _hazard_between(f1, f2, r, log_k0, a, b):
    """∫_{f1}^{f2} k(F)/r dF (exact for b = 0: bonds.kernels.log_term_integral over dt = (f2 − f1)/r)."""
    if f2 <= f1:
        return 0.0
    s = 0.0
    for m in range(log_k0.size):
        s += math.exp(log_term_integral(log_k0[m], a[m], b[m], f1, f2, (f2 - f1) / r))
    return s


@jit
def _ramp_force_nodes(r, log_k0, a, b, u_nodes, f_cap, max_iter, rtol, gtol, f_first):
    """F(u) at the nodes u of a one-state bond under F = r t: the force where the integrated hazard
    H(F) = ∫₀^F k/r dF reaches u (Newton from the previous node, H' = k/r, kept inside a bracket, bisection when a
    step leaves it; converged when the hazard increment is right to gtol relative, or the step is below rtol x F).
    A bond still bound at f_cap breaks there (capped[i] True)."""
    n = u_nodes.size
    F = np.empty(n)
    capped = np.zeros(n, dtype=np.bool_)
    f_prev = 0.0
    u_prev = 0.0
    for i in range(n):
        if i > 0 and capped[i - 1]:
            F[i] = f_cap
            capped[i] = True
            continue
        target = u_nodes[i] - u_prev
        d0 = _rate_over_r(f_prev, r, log_k0, a, b)
        lo = f_prev
        hi = np.inf
        x = f_prev + target / d0 if d0 > 0.0 else f_prev + f_first
        if not x > lo:
            x = lo + max(lo * 1e-12, f_first * 1e-6)
        for _ in range(max_iter):
            if x >= f_cap:
                if _hazard_between(f_prev, f_cap, r, log_k0, a, b) < target:
                    capped[i] = True
                    x = f_cap
                    break
                hi = f_cap
                x = 0.5 * (lo + hi)
            g = _hazard_between(f_prev, x, r, log_k0, a, b) - target
            if abs(g) <= gtol * target:
                break
            if g > 0.0:
                hi = x
            else:
                lo = x
            d = _rate_over_r(x, r, log_k0, a, b)
            xn = x - g / d if d > 0.0 else np.nan
            newton = xn > lo and xn < hi
            if not newton:
                if hi == np.inf:
                    xn = f_prev + 2.0 * (x - f_prev)
                else:
                    xn = 0.5 * (lo + hi)
            if abs(xn - x) <= rtol * x:
                if newton:
                    x = xn
                break
            x = xn
        F[i] = x
        f_prev = x
        u_prev = u_nodes[i]
    return F, capped


@jit
def _one_state_ramp_moments(r, log_k0, a, b, u_nodes, u_w, f_cap, max_iter, rtol, gtol, f_first):
    """(mean, variance) of the rupture force of a one-state bond under F = r t: E g = Σ w_i g(F(u_i)) with the
    weights of ∫₀^∞ g(F(u)) e^{-u} du (u = H(F), :func:`_ramp_force_nodes`)."""
    F, _ = _ramp_force_nodes(r, log_k0, a, b, u_nodes, f_cap, max_iter, rtol, gtol, f_first)
    n = u_nodes.size
    tot = 0.0
    mean = 0.0
    for i in range(n):
        tot += u_w[i]
        mean += u_w[i] * F[i]
    mean /= tot
    var = 0.0
    for i in range(n):
        var += u_w[i] * (F[i] - mean) ** 2
    return mean, var / tot


@jit
def _term_increments(f1, f2, r, lk0, a):
    """(∫ k_m/r dF, ∫ F k_m/r dF) from f1 to f2 for a term k_m = e^{lk0 + aF}: from the end with the larger
    exponent F_hi towards F_lo, with D = |a ΔF|, dt = ΔF/r: dt e^{lk0 + a F_hi} A and
    dt e^{lk0 + a F_hi} [F_hi A + (F_lo − F_hi) B], A = (1 − e^{−D})/D, B = (1 − e^{−D}(1 + D))/D²."""
    if f2 <= f1:
        return 0.0, 0.0
    dt = (f2 - f1) / r
    if a * f1 >= a * f2:
        fh, fl = f1, f2
    else:
        fh, fl = f2, f1
    d = abs(a * (f2 - f1))
    if d < 1e-4:
        A = 1.0 - 0.5 * d + d * d / 6.0
        B = 0.5 - d / 3.0 + d * d / 8.0
    else:
        A = -math.expm1(-d) / d
        B = (-math.expm1(-d) - d * math.exp(-d)) / (d * d)
    e = lk0 + a * fh
    if e > EXP_ARG_CAP:
        e = EXP_ARG_CAP
    w = dt * math.exp(e)
    return w * A, w * (fh * A + (fl - fh) * B)


@jit
def _one_state_ramp_moments_grad(r, log_k0, a, u_nodes, u_w, f_cap, max_iter, rtol, gtol, f_first):
    """Mean, variance and their derivatives with respect to (ln k0_m, a_m) of every term (b = 0): at fixed u,
    ∂F/∂θ = −(∂H/∂θ)/(k/r), ∂H/∂ln k0_m = H_m(F), ∂H/∂a_m = ∫₀^F f k_m/r df; ∂mean = Σ w ∂F,
    ∂var = Σ w 2(F − mean) ∂F (the weights sum to 1)."""
    nt = log_k0.size
    zeros = np.zeros(nt)
    F, capped = _ramp_force_nodes(r, log_k0, a, zeros, u_nodes, f_cap, max_iter, rtol, gtol, f_first)
    n = u_nodes.size
    Hm = np.zeros(nt)
    Gm = np.zeros(nt)
    dF = np.zeros((n, 2 * nt))
    f_prev = 0.0
    for i in range(n):
        if capped[i]:
            continue
        for m in range(nt):
            dh, dg = _term_increments(f_prev, F[i], r, log_k0[m], a[m])
            Hm[m] += dh
            Gm[m] += dg
        kr = _rate_over_r(F[i], r, log_k0, a, zeros)
        if kr > 0.0:
            for m in range(nt):
                dF[i, m] = -Hm[m] / kr
                dF[i, nt + m] = -Gm[m] / kr
        f_prev = F[i]
    tot = 0.0
    mean = 0.0
    for i in range(n):
        tot += u_w[i]
        mean += u_w[i] * F[i]
    mean /= tot
    var = 0.0
    dmean = np.zeros(2 * nt)
    dvar = np.zeros(2 * nt)
    for i in range(n):
        var += u_w[i] * (F[i] - mean) ** 2
        for j in range(2 * nt):
            dmean[j] += u_w[i] * dF[i, j]
            dvar[j] += u_w[i] * 2.0 * (F[i] - mean) * dF[i, j]
    return mean, var / tot, dmean / tot, dvar / tot


@jit
def _markov_ramp_march(h, max_steps, f_max, log_tail, r, src, dst, log_k0, a, b, n_states, p0):
    """ln S and uᵀq (q = p/S) at the force nodes F_j = j h of a ramp F = r t, marched from F = 0: dp/dF = Q(F)p/r
    stepped exactly over each step (the exponential of the step-integrated generator,
    likelihood_kernels._advance_bound).
    The march stops at the first even step (Simpson) where ln S < log_tail or F >= f_max, or after max_steps
    steps -> (number of nodes used, done, ln S, uᵀq); done is False when max_steps ran out first. A step over
    which S underflows ends the march (S = 0 beyond)."""
    log_s = np.zeros(max_steps + 1)
    uq = np.zeros(max_steps + 1)
    q = p0.copy()
    ls = 0.0
    j = 0
    two = n_states == 2
    while True:
        if j > 0:
            f1, f2, dt = (j - 1) * h, j * h, h / r
            done = False
            if two:  # the bound block in closed form (bonds.kernels.expm_bound2), the same step as _advance_bound's
                s01, s10, u0, u1 = 0.0, 0.0, 0.0, 0.0
                for k in range(src.size):
                    w = math.exp(log_term_integral(log_k0[k], a[k], b[k], f1, f2, dt))
                    if dst[k] == n_states:
                        if src[k] == 0:
                            u0 += w
                        else:
                            u1 += w
                    elif src[k] == 0:
                        s01 += w
                    else:
                        s10 += w
                e00, e01, e10, e11 = expm_bound2(s01, s10, u0, u1)
                q0 = e00 * q[0] + e01 * q[1]
                q1 = e10 * q[0] + e11 * q[1]
                sv = q0 + q1
                if sv > 0.0 and -math.log(sv) <= _ACCEPT_LOG_DECAY:
                    q = np.array((q0 / sv, q1 / sv))
                    ls += math.log(sv)
                    done = True
            if not done:
                q, step = _advance_bound(q, f1, f2, dt, src, dst, log_k0, a, b, n_states)
                ls += step
        log_s[j] = ls
        if ls == -np.inf:
            if j % 2 == 1:  # the next node (Simpson's even count) carries no mass either
                j += 1
                log_s[j] = -np.inf
                uq[j] = 0.0
            return j + 1, True, log_s, uq
        lu = _log_rates_at(j * h, src, dst, log_k0, a, b, n_states, True)
        acc = 0.0
        for i in range(n_states):
            if lu[i] > -np.inf:
                acc += math.exp(lu[i]) * q[i]
        uq[j] = acc
        if j > 0 and j % 2 == 0 and (ls < log_tail or j * h >= f_max):
            return j + 1, True, log_s, uq
        if j == max_steps:
            return j + 1, False, log_s, uq
        j += 1


def _markov_ramp_moments(terms, r, f_hint):
    """(mean, variance, force steps) of the rupture force of a Markov bond under F = r t: the survival and the
    density uᵀp/r marched from 0 in steps h = f_hint/RAMP_MARKOV_STEPS (:func:`_markov_ramp_march`) until
    S < RAMP_MARKOV_TAIL (the mass left is put at the last node), Simpson's rule for the moments. h is fixed by
    the data (f_hint), so the likelihood is a smooth function of the parameters; only a bond that outlives
    RAMP_MARKOV_MAX_STEPS steps gets the march again with h x RAMP_MARKOV_COARSEN."""
    h = float(f_hint) / SC.RAMP_MARKOV_STEPS
    log_tail = math.log(SC.RAMP_MARKOV_TAIL)
    steps = 0
    while True:
        n, done, log_s, uq = _markov_ramp_march(h, SC.RAMP_MARKOV_MAX_STEPS, C.MAX_BOND_FORCE_N, log_tail, float(r),
                                                terms.src, terms.dst, terms.log_k0, terms.a, terms.b,
                                                terms.n_states, terms.p0)
        steps += n - 1
        if done or h * SC.RAMP_MARKOV_MAX_STEPS >= C.MAX_BOND_FORCE_N:
            break
        h *= SC.RAMP_MARKOV_COARSEN
    log_s, uq = log_s[:n], uq[:n]
    nodes = h * np.arange(n)
    s_end = math.exp(log_s[-1]) if log_s[-1] > -745 else 0.0
    with np.errstate(under="ignore"):
        dens = uq * np.exp(log_s) / r
    w = np.full(n, 2.0)
    w[1::2] = 4.0
    w[0] = w[-1] = 1.0
    w *= h / 3.0
    f_end = nodes[-1]
    tot = float(np.sum(w * dens)) + s_end
    mean = (float(np.sum(w * dens * nodes)) + f_end * s_end) / tot
    var = (float(np.sum(w * dens * (nodes - mean) ** 2)) + (f_end - mean) ** 2 * s_end) / tot
    return mean, var, steps


def ramp_moments_grad(terms, loading_rates_n_s):
    """(mean, variance, ∂mean, ∂var) at each loading rate for a one-state bond with b = 0; the derivatives with
    respect to (ln k0_m, a_m) of every term, shape (rates, 2 x terms)."""
    r = np.atleast_1d(np.asarray(loading_rates_n_s, dtype=float))
    nt = terms.log_k0.size
    mu, var = np.empty(r.size), np.empty(r.size)
    dmu, dvar = np.empty((r.size, 2 * nt)), np.empty((r.size, 2 * nt))
    for i, ri in enumerate(r):
        mu[i], var[i], dmu[i], dvar[i] = _one_state_ramp_moments_grad(
            float(ri), terms.log_k0, terms.a, _U_NODES, _U_WEIGHTS, C.MAX_BOND_FORCE_N, SC.RAMP_NEWTON_MAX_ITER,
            SC.RAMP_NEWTON_RTOL, SC.RAMP_NEWTON_GTOL, SC.RAMP_FIRST_FORCE_N)
    return mu, var, dmu, dvar


def ramp_moments(terms, loading_rates_n_s, f_hint_n=None):
    """(mean, variance) of the rupture force (N, N²) at each loading rate (N/s) under F = r t (Evans & Ritchie
    1997; physics.md §10). ``f_hint_n``: a force per rate beyond which few bonds survive (sets the Markov force
    step, f_hint/RAMP_MARKOV_STEPS; from the data), else RAMP_MARKOV_START_N."""
    return _ramp_moments(terms, loading_rates_n_s, f_hint_n)[:2]


def _ramp_moments(terms, loading_rates_n_s, f_hint_n=None):
    """(mean, variance, Markov force steps taken) of :func:`ramp_moments`."""
    r = np.atleast_1d(np.asarray(loading_rates_n_s, dtype=float))
    steps = 0
    mu = np.empty(r.size)
    var = np.empty(r.size)
    for i, ri in enumerate(r):
        if terms.n_states == 1:
            mu[i], var[i] = _one_state_ramp_moments(float(ri), terms.log_k0, terms.a, terms.b, _U_NODES, _U_WEIGHTS,
                                                    C.MAX_BOND_FORCE_N, SC.RAMP_NEWTON_MAX_ITER, SC.RAMP_NEWTON_RTOL,
                                                    SC.RAMP_NEWTON_GTOL, SC.RAMP_FIRST_FORCE_N)
        else:
            hint = SC.RAMP_MARKOV_START_N if f_hint_n is None else float(np.atleast_1d(f_hint_n)[i])
            mu[i], var[i], k = _markov_ramp_moments(terms, ri, hint)
            steps += k
    return mu, var, steps


# ---------------------------------------------------------------------------------------------------------------
# survival curves of Markov bonds
# ---------------------------------------------------------------------------------------------------------------


@jit
def _markov_curves_ll(Wg, p0, n_states, dt, d, offsets, n_last, cond):
    """Σ_j d_j ln[S(t_{j−1}) − S(t_j)] + N_J ln S(t_J) per curve g (intervals offsets[g]:offsets[g+1], lengths dt,
    ruptures d), full chain rates Wg[g] at the curve's force: the normalised bound vector is carried with the exact
    exponential of Q Δ (bonds._expm_stochastic), the rupture probability of an interval read from the absorbed
    mass (no cancellation); an interval over which S would underflow is split. A curve with cond[g] = 1 is
    left-truncated: its first interval (0, t₁] (no ruptures counted) only carries the bound vector to t₁, and ln S
    restarts from 0 there, so every term is conditional on being bound at t₁ (S(t)/S(t₁))."""
    M = n_states + 1
    ll = 0.0
    Wh = np.zeros((M, M))
    for g in range(offsets.size - 1):
        q = p0.copy()
        log_s = 0.0
        for k in range(offsets[g], offsets[g + 1]):
            h_all = dt[k]
            m = 1
            while True:
                h = h_all / m
                for i in range(M):
                    for j in range(M):
                        Wh[i, j] = Wg[g, i, j] * h
                P = expm_stochastic(Wh)
                qq = q.copy()
                ls = 0.0
                absorbed = 0.0
                ok = True
                for _ in range(m):
                    qn = np.zeros(n_states)
                    s = bound_step(qn, P, qq, n_states)
                    ab = 0.0
                    for c in range(n_states):
                        ab += P[n_states, c] * qq[c]
                    if not (s > 1e-280):
                        ok = False
                        break
                    for i in range(n_states):
                        qq[i] = qn[i] / s
                    ls += math.log(s)
                    absorbed = ab
                if ok:
                    break
                m *= 8
                if m > 1 << 15:
                    return -np.inf
            if d[k] > 0.0:
                if m == 1 and absorbed < 0.5:
                    lp = math.log(absorbed) if absorbed > 0.0 else _LN_TINY
                else:
                    lp = math.log(-math.expm1(ls)) if ls < 0.0 else _LN_TINY
                ll += d[k] * (log_s + lp)
            log_s += ls
            if cond[g] == 1 and k == offsets[g]:
                log_s = 0.0  # condition on being bound at the curve's first time
            for i in range(n_states):
                q[i] = qq[i]
        if n_last[g] > 0.0:
            ll += n_last[g] * log_s
    return ll


# ---------------------------------------------------------------------------------------------------------------
# one-state helpers
# ---------------------------------------------------------------------------------------------------------------


def _log_rate_and_weights(terms, f):
    """ln k(F) of a one-state bond and the weights w_m = k_m/k of its terms (0 where the exponent is capped)."""
    e = terms.log_k0[None, :] + terms.a[None, :] * f[:, None] + terms.b[None, :] * (f * f)[:, None]
    capped = e > EXP_ARG_CAP
    e = np.minimum(e, EXP_ARG_CAP)
    m = e.max(axis=1)
    ex = np.exp(e - m[:, None])
    tot = ex.sum(axis=1)
    w = ex / tot[:, None]
    w[capped] = 0.0
    return m + np.log(tot), w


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
