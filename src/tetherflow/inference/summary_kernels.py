"""The model's summaries and the compiled kernels of the summary-data likelihoods (physics.md §10, "Summary data";
docs/inference.md §3): the phase-type moments of the lifetime, 1ᵀ(−Q)⁻¹p₀ and 2·1ᵀ(−Q)⁻²p₀ (Neuts 1981), with
their gradients; the mean and variance of the rupture force under a ramp F = r t (Evans & Ritchie 1997; one state
by Gauss-Legendre in the integrated hazard, N states by the exact march of dp/dF = Q(F)p/r and Simpson's rule),
with their gradients; and the interval-censored log-likelihood of the survival curves of Markov bonds. The
likelihoods built on them, and the notation, are in :mod:`.summary_likelihood`.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit
from ..bonds.kernels import bound_step, expm_bound2, expm_stochastic, log_term_integral
from ..constants import EXP_ARG_CAP
from . import constants as C
from . import summary_constants as SC
from .likelihood_kernels import (
    _ACCEPT_LOG_DECAY,
    _advance_bound,
    _log_rates_at,
    linear_step_factors,
)

__all__ = ["phase_type_moments", "phase_type_moments_grad", "ramp_moments", "ramp_moments_grad"]

_LN_TINY = C.LN_TINY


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
    A, B = linear_step_factors(abs(a * (f2 - f1)))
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
