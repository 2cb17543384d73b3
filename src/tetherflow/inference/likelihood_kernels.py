"""The compiled kernels of the exact log-likelihoods (physics.md §10): log rates at a force, the bound-state
propagation over a step, and the log-likelihood sums of lifetimes, ramps and detachment histories, one-state and
Markov; and the helpers both the event likelihoods (:mod:`.likelihood`) and the summary likelihoods
(:mod:`.summary_likelihood`) use. The notation and the numerics are those of :mod:`.likelihood`'s docstring; the
matrix exponentials and the hazard integrals are :mod:`tetherflow.bonds.kernels`'.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit
from ..bonds.kernels import bound_step, expm_stochastic, log_term_integral, markov_step, step_matrix
from ..constants import EXP_ARG_CAP
from . import constants as C

_SUBSTEP = C.SUBSTEP_LOG_DECAY
_ACCEPT_LOG_DECAY = 2.0 * C.SUBSTEP_LOG_DECAY
_LN_TINY = C.LN_TINY
_QSD_TOL = C.QSD_TOL
_MAX_FAILS = C.MAX_FAILS
_MAX_SUBSTEPS = C.MAX_SUBSTEPS


# ---------------------------------------------------------------------------------------------------------------
# compiled kernels
# ---------------------------------------------------------------------------------------------------------------


@jit
def _log_rates_at(f, src, dst, log_k0, a, b, n_states, want_unbind):
    """ln of the total rate from each state (want_unbind: only to unbound) at force f; -inf where none."""
    out = np.full(n_states, -np.inf)
    for k in range(src.size):
        if want_unbind and dst[k] != n_states:
            continue
        e = log_k0[k] + a[k] * f + b[k] * f * f
        if e > EXP_ARG_CAP:
            e = EXP_ARG_CAP
        s = src[k]
        hi = max(out[s], e)
        if hi == -np.inf:
            continue
        out[s] = hi + math.log(math.exp(out[s] - hi) + math.exp(e - hi))
    return out


# The Markov steps here call the kernels of tetherflow.bonds.kernels (step_matrix, expm_stochastic, markov_step,
# bound_step). _advance_bound, _markov_lifetimes_ll and summary_kernels._markov_curves_ll keep their own loops
# around them because their state differs from Bond.survival's: the bound probabilities renormalised to sum 1 with
# ln S carried apart (S reaches 1e-300 and below in a likelihood), sub-steps chosen by the decay, a quasi-stationary
# shortcut; _markov_log_survivals steps the full chain as Bond.survival does (markov_step) until S < 1e-100.


@jit
def _advance_bound(q, f1, f2, dt, src, dst, log_k0, a, b, n_states):
    """Propagate normalised bound-state probabilities q over a linear-force step; returns (q_new, ln s) with s the
    survival over the step. Split into sub-steps when s would fall below exp(-2 SUBSTEP_LOG_DECAY)."""
    M = n_states + 1
    W = np.zeros((M, M))
    m = 1
    while True:
        qq = q.copy()
        ls = 0.0
        ok = True
        need = 2.0
        for j in range(m):
            fa = f1 + (f2 - f1) * j / m
            fb = f1 + (f2 - f1) * (j + 1) / m
            step_matrix(W, fa, fb, dt / m, src, dst, log_k0, a, b)
            P = expm_stochastic(W)
            qn = np.zeros(n_states)
            s = bound_step(qn, P, qq, n_states)
            if not (s > 0.0) or -math.log(s) > _ACCEPT_LOG_DECAY:
                ok = False
                if s > 0.0:
                    need = max(2.0, -math.log(s) / _SUBSTEP)
                else:
                    need = 8.0
                break
            for i in range(n_states):
                qq[i] = qn[i] / s
            ls += math.log(s)
        if ok:
            return qq, ls
        m = int(math.ceil(m * need))
        if m > _MAX_SUBSTEPS:
            return qq, -np.inf


@jit
def _markov_lifetimes_ll(Wg, ug, p0, n_states, times, censored, offsets):
    """Σ ln f(t) (uncensored) + Σ ln S(t) (censored) for groups of lifetimes at constant forces.

    Wg[g] holds the rates of the full chain at group g's force (Wg[g, dst, src]), ug[g] the unbinding rates;
    times are sorted within each group (offsets[g]:offsets[g+1]). The bound probabilities are carried from one
    time to the next with exp(Q h) (exact for constant Q) and renormalised, ln S accumulated; a gap whose
    survival would underflow is split (exactly, since exp(Q(h1+h2)) = exp(Q h1) exp(Q h2)).
    """
    M = n_states + 1
    ll = 0.0
    Wh = np.zeros((M, M))
    for g in range(offsets.size - 1):
        q = p0.copy()
        log_s = 0.0
        t_prev = 0.0
        h_max = np.inf
        for idx in range(offsets[g], offsets[g + 1]):
            gap = times[idx] - t_prev
            n_fail = 0
            while gap > 0.0:
                h = min(gap, h_max)
                for i in range(M):
                    for j in range(M):
                        Wh[i, j] = Wg[g, i, j] * h
                P = expm_stochastic(Wh)
                qn = np.zeros(n_states)
                s = bound_step(qn, P, q, n_states)
                if not (s > 0.0) or -math.log(s) > _ACCEPT_LOG_DECAY:
                    if s > 0.0:
                        h_max = h * _SUBSTEP / (-math.log(s))
                    else:
                        h_max = h / 8.0
                    n_fail += 1
                    if h_max < 1e-300 or n_fail > _MAX_FAILS:
                        return -np.inf
                    continue
                diff = 0.0
                for i in range(n_states):
                    qn[i] /= s
                    diff = max(diff, abs(qn[i] - q[i]))
                    q[i] = qn[i]
                if h < gap and diff < _QSD_TOL:
                    # quasi-stationary: exp(Q h) q = e^{-lambda h} q, so the rest of the gap is exact in closed form
                    log_s += math.log(s) * (gap / h)
                    gap = 0.0
                    break
                log_s += math.log(s)
                gap -= h
            t_prev = times[idx]
            if censored[idx]:
                ll += log_s
            else:
                uq = 0.0
                for i in range(n_states):
                    uq += ug[g, i] * q[i]
                if uq > 0.0:
                    ll += log_s + math.log(uq)
                else:
                    ll += _LN_TINY
    return ll


@jit
def _one_state_ramp_ll(rates, forces, log_k0, a, b):
    """Σ ln f(F) for one-state bonds under F = r t: ln k(F) − ln r − exp(ln H), H = Σ_terms ∫₀^F k/r dF
    (closed form for b = 0, Gauss-Legendre otherwise; bonds.kernels.log_term_integral, capped at EXP_ARG_CAP)."""
    ll = 0.0
    for i in range(forces.size):
        f = forces[i]
        r = rates[i]
        lk = -np.inf
        lh = -np.inf
        for k in range(log_k0.size):
            e = min(log_k0[k] + a[k] * f + b[k] * f * f, EXP_ARG_CAP)
            hi = max(lk, e)
            lk = hi + math.log(math.exp(lk - hi) + math.exp(e - hi))
            li = log_term_integral(log_k0[k], a[k], b[k], 0.0, f, f / r)
            hi = max(lh, li)
            lh = hi + math.log(math.exp(lh - hi) + math.exp(li - hi))
        ll += lk - math.log(r) - math.exp(min(lh, EXP_ARG_CAP))
    return ll


@jit
def _markov_ramp_ll(nodes, r, obs_node, obs_force, src, dst, log_k0, a, b, n_states, p0):
    """Σ ln f(F) for a Markov bond under F = r t at one loading rate: dp/dF = Q(F)p/r stepped exactly over the
    force nodes (0 = nodes[0] < ... including every observed force), f = uᵀp/r."""
    nn = nodes.size
    log_s_at = np.zeros(nn)
    q_at = np.zeros((nn, n_states))
    q = p0.copy()
    log_s = 0.0
    for i in range(n_states):
        q_at[0, i] = q[i]
    for j in range(1, nn):
        f1 = nodes[j - 1]
        f2 = nodes[j]
        q, ls = _advance_bound(q, f1, f2, (f2 - f1) / r, src, dst, log_k0, a, b, n_states)
        log_s += ls
        log_s_at[j] = log_s
        for i in range(n_states):
            q_at[j, i] = q[i]
    ll = 0.0
    for o in range(obs_node.size):
        j = obs_node[o]
        if log_s_at[j] == -np.inf:
            ll += _LN_TINY
            continue
        lu = _log_rates_at(obs_force[o], src, dst, log_k0, a, b, n_states, True)
        uq = 0.0
        for i in range(n_states):
            if lu[i] > -np.inf:
                uq += math.exp(lu[i]) * q_at[j, i]
        if uq > 0.0:
            ll += log_s_at[j] + math.log(uq) - math.log(r)
        else:
            ll += _LN_TINY
    return ll


@jit
def _one_state_log_hazards(t_all, f_all, offsets, log_k0, a, b):
    """ln H of each history (offsets[h]:offsets[h+1] in t_all, f_all), H = ∫ Σ_terms k(F(t)) dt for
    piecewise-linear F: exact per step (physics.md §5), k0 dt (e^{aF2} − e^{aF1})/(a(F2 − F1)), scaled by the
    largest exponent of the history so nothing overflows; Gauss-Legendre (bonds) for Dembo terms (b != 0)."""
    nh = offsets.size - 1
    out = np.full(nh, -np.inf)
    for h in range(nh):
        i0 = offsets[h]
        i1 = offsets[h + 1]
        tot = -np.inf
        for k in range(log_k0.size):
            ak = a[k]
            if b[k] == 0.0:
                c = -np.inf
                for i in range(i0, i1):
                    e = ak * f_all[i]
                    if e > c:
                        c = e
                acc = 0.0
                for i in range(i0, i1 - 1):
                    dt = t_all[i + 1] - t_all[i]
                    e1 = ak * f_all[i] - c
                    e2 = ak * f_all[i + 1] - c
                    hi = max(e1, e2)
                    d = abs(e2 - e1)
                    if d < 1e-12:
                        phi = 1.0 - 0.5 * d
                    else:
                        phi = -math.expm1(-d) / d
                    acc += dt * math.exp(hi) * phi
                if acc > 0.0:
                    lg = log_k0[k] + c + math.log(acc)
                else:
                    lg = -np.inf
            else:
                lg = -np.inf
                for i in range(i0, i1 - 1):
                    dt = t_all[i + 1] - t_all[i]
                    li = log_term_integral(log_k0[k], ak, b[k], f_all[i], f_all[i + 1], dt)
                    hi = max(lg, li)
                    lg = hi + math.log(math.exp(lg - hi) + math.exp(li - hi))
            hi = max(tot, lg)
            if hi > -np.inf:
                tot = hi + math.log(math.exp(tot - hi) + math.exp(lg - hi))
        out[h] = tot
    return out


@jit
def linear_step_factors(d):
    """(A, B) of the integral of e^{aF} over a step on which aF changes linearly by d = |a ΔF| >= 0, taken from the
    end with the larger exponent: A = (1 − e^{−d})/d (the step integral over dt e^{a F_hi}) and
    B = (1 − e^{−d}(1 + d))/d² (its first moment); the series 1 − d/2 + d²/6 and 1/2 − d/3 + d²/8 for d < 1e-4.
    One home for the one-state hazard terms (:func:`_one_state_log_hazard_terms`) and the ramp moments of
    :mod:`.summary_kernels`."""
    if d < 1e-4:
        return 1.0 - 0.5 * d + d * d / 6.0, 0.5 - d / 3.0 + d * d / 8.0
    em = math.exp(-d)
    return -math.expm1(-d) / d, (-math.expm1(-d) - d * em) / (d * d)


@jit
def _one_state_log_hazard_terms(t_all, f_all, offsets, log_k0, a):
    """Per history h and term m (b = 0 only): ln H_hm = ln k0_m + ln ∫ e^{a_m F(t)} dt and
    ∂ ln H_hm/∂a_m = ∫ F e^{aF} dt / ∫ e^{aF} dt, exact for piecewise-linear F.

    On a step, from the end with the larger aF (F_hi) towards the other (F_lo), with D = |a ΔF|:
    ∫ e^{aF} dt = dt e^{a F_hi} A, A = (1 − e^{−D})/D; ∫ F e^{aF} dt = dt e^{a F_hi} [F_hi A + (F_lo − F_hi) B],
    B = (1 − e^{−D}(1 + D))/D² (series 1/2 − D/3 + D²/8 for small D). Scaled by the largest exponent."""
    nh = offsets.size - 1
    nm = log_k0.size
    lh = np.full((nh, nm), -np.inf)
    dl = np.zeros((nh, nm))
    for h in range(nh):
        i0 = offsets[h]
        i1 = offsets[h + 1]
        for k in range(nm):
            ak = a[k]
            c = -np.inf
            for i in range(i0, i1):
                e = ak * f_all[i]
                if e > c:
                    c = e
            acc = 0.0
            acc_f = 0.0
            for i in range(i0, i1 - 1):
                dt = t_all[i + 1] - t_all[i]
                f1 = f_all[i]
                f2 = f_all[i + 1]
                if ak * f1 >= ak * f2:
                    fh, fl = f1, f2
                else:
                    fh, fl = f2, f1
                A, B = linear_step_factors(abs(ak * (f2 - f1)))
                w = dt * math.exp(ak * fh - c)
                acc += w * A
                acc_f += w * (fh * A + (fl - fh) * B)
            if acc > 0.0:
                lh[h, k] = min(log_k0[k] + c + math.log(acc), EXP_ARG_CAP)
                dl[h, k] = acc_f / acc
    return lh, dl


@jit
def _markov_log_survivals(t_all, f_all, offsets, src, dst, log_k0, a, b, n_states, p0):
    """(ln S, ln(1 − S)) at the end of each history for a Markov bond: the full chain (bound states and unbound)
    is stepped with the exact exponential of the step-integrated generator (bonds.py's scheme); while S > 1e-100
    the unbound probability is kept (accurate 1 − S near S = 1), below that the bound part is renormalised and
    ln S accumulated."""
    nh = offsets.size - 1
    M = n_states + 1
    ls_out = np.zeros(nh)
    l1m_out = np.zeros(nh)
    W = np.zeros((M, M))
    for h in range(nh):
        q = np.zeros(M)
        for i in range(n_states):
            q[i] = p0[i]
        log_scale = 0.0
        renorm = False
        for i in range(offsets[h], offsets[h + 1] - 1):
            dt = t_all[i + 1] - t_all[i]
            f1 = f_all[i]
            f2 = f_all[i + 1]
            if renorm:
                qb = q[:n_states].copy()
                qb, lsx = _advance_bound(qb, f1, f2, dt, src, dst, log_k0, a, b, n_states)
                for c in range(n_states):
                    q[c] = qb[c]
                log_scale += lsx
                continue
            step_matrix(W, f1, f2, dt, src, dst, log_k0, a, b)
            qn = np.zeros(M)
            markov_step(qn, q, W)
            sb = 0.0
            for c in range(n_states):
                sb += qn[c]
            if sb < 1e-100:
                if sb > 0.0:
                    for c in range(n_states):
                        q[c] = qn[c] / sb
                    log_scale = math.log(sb)
                    renorm = True
                else:
                    qb = q[:n_states].copy()
                    s0 = 0.0
                    for c in range(n_states):
                        s0 += qb[c]
                    for c in range(n_states):
                        qb[c] /= s0
                    qb, lsx = _advance_bound(qb, f1, f2, dt, src, dst, log_k0, a, b, n_states)
                    for c in range(n_states):
                        q[c] = qb[c]
                    log_scale = math.log(s0) + lsx
                    renorm = True
            else:
                for r in range(M):
                    q[r] = qn[r]
        if renorm:
            ls_out[h] = log_scale
            l1m_out[h] = math.log1p(-math.exp(log_scale)) if log_scale < 0.0 else _LN_TINY
        else:
            sb = 0.0
            for c in range(n_states):
                sb += q[c]
            pu = q[n_states]
            if pu < 0.5:
                ls_out[h] = math.log1p(-pu)
                l1m_out[h] = math.log(pu) if pu > 0.0 else _LN_TINY
            else:
                ls_out[h] = math.log(sb) if sb > 0.0 else _LN_TINY
                l1m_out[h] = math.log1p(-sb)
    return ls_out, l1m_out


# ---------------------------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------------------------


def _finite(ll: float) -> float:
    return float(ll) if math.isfinite(ll) and ll > C.LL_FLOOR else C.LL_FLOOR


def _log_rate_one_state(terms, f):
    """ln k(F) of a one-state bond (log-sum-exp over its terms, exponents capped)."""
    if terms.log_k0.size == 1:
        e = terms.log_k0[0] + terms.a[0] * f
        if terms.b[0] != 0.0:
            e = e + terms.b[0] * f * f
        return np.minimum(e, EXP_ARG_CAP)
    e = terms.log_k0[None, :] + terms.a[None, :] * f[:, None]
    if terms.b.any():
        e = e + terms.b[None, :] * (f * f)[:, None]
    e = np.minimum(e, EXP_ARG_CAP)
    m = e.max(axis=1)
    return m + np.log(np.exp(e - m[:, None]).sum(axis=1))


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


def full_rates(terms, f: float) -> np.ndarray:
    """Rates of the full chain at force f: W[dst, src] (1/s), exponents capped."""
    M = terms.n_states + 1
    W = np.zeros((M, M))
    for k in range(terms.src.size):
        e = min(terms.log_k0[k] + terms.a[k] * f + terms.b[k] * f * f, EXP_ARG_CAP)
        W[terms.dst[k], terms.src[k]] += math.exp(e)
    return W
