"""Compiled bond kernels (physics.md §5): step integrals of the rate laws, hazards, the stochastic matrix
exponential, the Markov propagation, the engine's per-step bond update and the rupture-time sampler.

One implementation, used by :meth:`tetherflow.bonds.Bond.survival`, the single-tether engine, the likelihoods of
:mod:`tetherflow.inference` and the many-bond kinetics of :mod:`tetherflow.adhesion`. A bond is given to them as
its flat transition list (``src``, ``dst``, ``log_k0``, ``a``, ``b``: every transition from bound state ``src`` to
``dst``, ``dst = N`` the unbound state, at the rate k = exp(log_k0 + a F + b F^2)).

- Rate laws and step integrals: :func:`exponent`, :func:`log_term_integral` (log of the exact integral of one rate
  over a step with F linear), :func:`step_log_integrals` (a whole history).
- Single-state hazard: :func:`hazard_increment` (one step), :func:`cumulative_hazard` (a history).
- Markov chain: :func:`expm_stochastic` (the non-negative matrix exponential), :func:`expm_bound2` (the
  two-state bound block in closed form), :func:`step_rates` /
  :func:`step_matrix` (a step's integrated rates), :func:`markov_step` (one full-chain step), :func:`bound_step`
  (its bound block, for renormalised propagation), :func:`markov_apply` (a step and the survival read from it),
  :func:`markov_propagate` (a history).
- The engine's per-step update: :func:`bond_force_of`, :func:`bond_state_new`, :func:`bond_advance` (one
  step, by bond kind: :func:`bond_advance_rate_law`, :func:`bond_advance_markov`).
- Jumps and sampling: :func:`exit_hazard`, :func:`partial_hazard`, :func:`exit_rate`, :func:`choose_exit` (also
  the many-bond kinetics'), :func:`sample_ruptures` (rupture times, Gillespie 1977 with time-dependent rates).

Numerics
--------
- Every step integral int k(F(t)) dt is exact for F linear over the step (b = 0):
  k0 dt (e^{aF2} - e^{aF1}) / (a (F2 - F1)), evaluated in log space with the F2 -> F1 limit handled; with b != 0
  (Dembo) it is 8-point Gauss-Legendre on sub-steps over which the exponent changes by at most 1.
- Single-state bonds accumulate the hazard H and return S = exp(-H) (exact for piecewise-linear F).
- Markov bonds step p with the exact matrix exponential of the step-averaged generator, exp(int Q dt) (the
  second-order Magnus step; ``scheme="midpoint"`` uses exp(Q(F_mid) dt) instead). Both are second order in dt, and
  the averaged one is exact whenever the Q(t) commute (e.g. no switching: the model reduces to Bell exactly). The
  exponential is computed by scaling and squaring of the full (N+1)-state stochastic matrix with only
  non-negative arithmetic (Taylor series of Q dt + lambda I, a non-negative matrix), the diagonal kept as one minus
  the escape probability: safe for rates of 1e8 1/s and far beyond, for rate x dt >> 1, never negative or NaN.
- Exponent arguments (log-rates and log step-integrals) are capped at ``EXP_ARG_CAP`` so huge forces give
  survival 0, never overflow. The cap binds only where the survival is 0 to double precision anyway.
- The stochastic mode samples rupture times exactly for piecewise-linear F (inversion of the cumulative hazard of
  the current state, then the destination drawn from the rates at the jump time; Gillespie 1977 with
  time-dependent rates).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit
from ..constants import EXP_ARG_CAP

#: Cumulative hazard is saturated here (S = exp(-1e300) = 0 exactly), so it can never overflow.
_HAZARD_MAX = 1e300

#: Gauss-Legendre nodes and weights on [0, 1] (8 points) for step integrals of exp(quadratic).
_GL_X_NP, _GL_W_NP = np.polynomial.legendre.leggauss(8)
_GL_X = 0.5 * (_GL_X_NP + 1.0)
_GL_W = 0.5 * _GL_W_NP


@jit
def exponent(a, b, f):
    """Exponent a F + b F^2 of a rate law (b F^2 only when b != 0, so huge F never gives 0 * inf)."""
    e = a * f
    if b != 0.0:
        e += b * f * f
    return e


@jit
def log_term_integral(log_k0, a, b, f1, f2, dt):
    """log of int_0^dt k0 exp(a F + b F^2) ds for F linear from f1 to f2 over dt > 0; capped at EXP_ARG_CAP.

    b = 0: exact, log[k0 dt (e^{a f2} - e^{a f1}) / (a (f2 - f1))] = log(k0 dt) + max(e1, e2) + log[(1 - e^-d)/d],
    d = |a (f2 - f1)|, with (1 - e^-d)/d -> 1 - d/2 as d -> 0. b != 0: 8-point Gauss-Legendre on m equal sub-steps,
    m chosen so the exponent varies by at most ~1 over each (relative error < 1e-13), with log-sum-exp.
    """
    if b == 0.0:
        e1 = a * f1
        e2 = a * f2
        hi = max(e1, e2)
        d = abs(e2 - e1)
        if d < 1e-12:
            lphi = -0.5 * d
        elif d < 40.0:
            lphi = math.log(-math.expm1(-d) / d)
        else:
            lphi = math.log1p(-math.exp(-d)) - math.log(d)
        out = log_k0 + math.log(dt) + hi + lphi
    else:
        fmax = max(abs(f1), abs(f2))
        var = abs(f2 - f1) * (abs(a) + 2.0 * abs(b) * fmax)
        if var < 512.0:
            m = max(1, int(math.ceil(var)))
        else:
            m = 512
        emax = -np.inf
        for j in range(m):
            for q in range(_GL_X.size):
                s = (j + _GL_X[q]) / m
                e = exponent(a, b, f1 + (f2 - f1) * s)
                if e > emax:
                    emax = e
        if emax > 1e300:
            return EXP_ARG_CAP
        acc = 0.0
        for j in range(m):
            for q in range(_GL_X.size):
                s = (j + _GL_X[q]) / m
                acc += _GL_W[q] * math.exp(exponent(a, b, f1 + (f2 - f1) * s) - emax)
        out = log_k0 + math.log(dt / m) + emax + math.log(acc)
    if out > EXP_ARG_CAP:
        out = EXP_ARG_CAP
    return out


@jit
def step_log_integrals(t, f, log_k0, a, b, midpoint):
    """(n_steps, n_terms) array of log int k dt over each step (or log(k(F_mid) dt) when ``midpoint``)."""
    n = t.size - 1
    m = log_k0.size
    out = np.empty((n, m))
    for i in range(n):
        dt = t[i + 1] - t[i]
        for k in range(m):
            if midpoint:
                v = log_k0[k] + exponent(a[k], b[k], 0.5 * (f[i] + f[i + 1])) + math.log(dt)
                out[i, k] = min(v, EXP_ARG_CAP)
            else:
                out[i, k] = log_term_integral(log_k0[k], a[k], b[k], f[i], f[i + 1], dt)
    return out


@jit
def hazard_increment(h, L_row):
    """One step of the cumulative hazard: h + sum_k exp(L_row[k]), saturating at _HAZARD_MAX (never overflows)."""
    if h < _HAZARD_MAX:
        inc = 0.0
        for k in range(L_row.shape[0]):
            inc += math.exp(L_row[k])
        h = min(h + inc, _HAZARD_MAX)
    return h


@jit
def cumulative_hazard(L):
    """Cumulative hazard H[0..n] (H[0] = 0) from per-step log integrals; saturates at _HAZARD_MAX."""
    n = L.shape[0]
    H = np.empty(n + 1)
    H[0] = 0.0
    h = 0.0
    for i in range(n):
        h = hazard_increment(h, L[i])
        H[i + 1] = h
    return H


@jit
def _fix_columns(P):
    """Keep P column-stochastic: diagonal = 1 - escape when the escape is <= 1/2 (accurate), no column sum > 1."""
    M = P.shape[0]
    for j in range(M):
        c = 0.0
        for i in range(M):
            if i != j:
                c += P[i, j]
        if c <= 0.5:
            P[j, j] = 1.0 - c
        tot = c + P[j, j]
        if tot > 1.0:
            for i in range(M):
                P[i, j] /= tot


@jit
def _matmul(A, B):
    """A @ B for small square matrices (plain loops; all entries are non-negative here)."""
    M = A.shape[0]
    C = np.zeros((M, M))
    for i in range(M):
        for k in range(M):
            aik = A[i, k]
            if aik != 0.0:
                for j in range(M):
                    C[i, j] += aik * B[k, j]
    return C


@jit
def expm_stochastic(W):
    """exp(G) for the generator G with off-diagonal part W (W[i, j] = integrated rate j -> i, diagonal ignored).

    G[j, j] = -sum_{i != j} W[i, j], so exp(G) is column-stochastic. Scaling and squaring: B = G / 2^s with
    lambda = max escape of B <= 1/2; exp(B) = e^-lambda sum_k (B + lambda I)^k / k!, a series of non-negative
    matrices (no cancellation); then s squarings of non-negative matrices. After every stage the diagonal of a
    column whose escape probability c is <= 1/2 is set to 1 - c, so slow escapes are carried accurately through the
    squarings and fast ones are products of non-negative numbers. Entry-wise relative error ~1e-16 against a
    60-digit reference for rate x dt up to 1e12 when nothing survives a slow mode; with fast switching on top of a
    slow unbinding mode it grows roughly like 1e-17 x (largest rate x dt) (2e-9 at 3e8).
    """
    M = W.shape[0]
    ex = np.zeros(M)
    for j in range(M):
        s = 0.0
        for i in range(M):
            if i != j:
                s += W[i, j]
        ex[j] = s
    lam = ex.max()
    P = np.eye(M)
    if lam <= 0.0:
        return P
    n_sq = 0
    if lam > 0.5:
        n_sq = int(math.ceil(math.log2(lam / 0.5)))
    A = np.empty((M, M))
    lb = math.ldexp(lam, -n_sq)
    for j in range(M):
        for i in range(M):
            if i == j:
                A[i, j] = lb - math.ldexp(ex[j], -n_sq)
            else:
                A[i, j] = math.ldexp(W[i, j], -n_sq)
    E = np.eye(M)
    T = np.eye(M)
    for k in range(1, 60):
        T = _matmul(A, T)
        for i in range(M):
            for j in range(M):
                T[i, j] /= k
        worst = 0.0
        for i in range(M):
            for j in range(M):
                E[i, j] += T[i, j]
                if E[i, j] > 0.0:
                    r = T[i, j] / E[i, j]
                    if r > worst:
                        worst = r
        if k >= M and worst < 1e-17:
            break
    g = math.exp(-lb)
    for i in range(M):
        for j in range(M):
            P[i, j] = E[i, j] * g
    _fix_columns(P)
    for _ in range(n_sq):
        Pn = _matmul(P, P)
        _fix_columns(Pn)
        same = True
        for i in range(M):
            for j in range(M):
                if Pn[i, j] != P[i, j]:
                    same = False
        P = Pn
        if same:
            break
    return P


@jit
def expm_bound2(s01, s10, u0, u1):
    """exp(B) of the bound block of a two-state bond's step generator, B = [[-(s01 + u0), s10], [s01, -(s10 + u1)]]
    (s01, s10 the integrated switching rates 0 -> 1 and 1 -> 0, u0, u1 the integrated unbinding rates; all >= 0)
    in closed form -> (E00, E01, E10, E11). Sylvester's formula with the eigenvalues l- = m - d, l+ = det/l-
    (m = tr/2, d = sqrt(h^2 + s01 s10), h = (B00 - B11)/2, det = s01 u1 + s10 u0 + u0 u1 > 0, so the slow mode
    l+ has no cancellation), E = [e^{l+}(B - l- I) - e^{l-}(B - l+ I)] / (l+ - l-): the diagonal a sum of
    non-negative terms (B00 - l- and l+ - B00 as h + d, or s01 s10/(d - h)), the off-diagonals
    s e^{l+} (1 - e^{-x})/x, x = l+ - l-. The same matrix as the bound block of :func:`expm_stochastic` of the full
    chain to ~1e-12 of its largest entry (tests/test_inference_summary.py). Moler & Van Loan 2003, method 17."""
    a = -(s01 + u0)
    dd = -(s10 + u1)
    m = 0.5 * (a + dd)
    h = 0.5 * (a - dd)
    bc = s01 * s10
    d = math.sqrt(h * h + bc)
    lm = m - d
    if lm == 0.0:  # B = 0
        return 1.0, 0.0, 0.0, 1.0
    det = s01 * u1 + s10 * u0 + u0 * u1
    lp = det / lm if det > 0.0 else 0.0
    lp = -abs(lp)
    ep = math.exp(lp)
    x = lp - lm if lp > lm else 0.0  # the gap l+ - l- (= 2d)
    phi = -math.expm1(-x) / x if x > 1e-300 else 1.0  # (1 - e^{-x})/x
    off = ep * phi
    # a - l- and l+ - a (and for the other state), each >= 0, without cancellation
    if h >= 0.0:
        a_m, p_a = h + d, (bc / (d + h) if d + h > 0.0 else 0.0)
        d_m, p_d = (bc / (d + h) if d + h > 0.0 else 0.0), h + d
    else:
        a_m, p_a = bc / (d - h), d - h
        d_m, p_d = d - h, bc / (d - h)
    if x > 1e-3:
        em = math.exp(lm)
        e00 = (ep * a_m + em * p_a) / x
        e11 = (ep * d_m + em * p_d) / x
    else:
        e00 = ep * (1.0 - p_a * phi)
        e11 = ep * (1.0 - p_d * phi)
    return max(e00, 0.0), s10 * off, s01 * off, max(e11, 0.0)


@jit
def step_rates(W, L_row, src, dst):
    """The integrated rates of one step as the off-diagonal part of the full-chain generator: W[dst, src] = sum of
    exp(L_row[k]) over the transitions k (``L_row`` the step's log integrals, :func:`log_term_integral`), all other
    entries 0. ``W`` is (N+1, N+1); its diagonal is ignored by :func:`expm_stochastic`."""
    M = W.shape[0]
    for i in range(M):
        for j in range(M):
            W[i, j] = 0.0
    for k in range(L_row.shape[0]):
        W[dst[k], src[k]] += math.exp(L_row[k])


@jit
def step_matrix(W, f1, f2, dt, src, dst, log_k0, a, b):
    """:func:`step_rates` of a step of length dt (s) in which the force goes linearly from f1 to f2 (N): W[dst, src]
    = exact integral of every transition's rate over the step (:func:`log_term_integral`)."""
    for i in range(W.shape[0]):
        for j in range(W.shape[1]):
            W[i, j] = 0.0
    for k in range(src.size):
        W[dst[k], src[k]] += math.exp(log_term_integral(log_k0[k], a[k], b[k], f1, f2, dt))


@jit
def markov_step(qn, q, W):
    """One exact step of the full (N+1)-state chain (bound states and the unbound one): qn <- exp(G) q, G the
    generator with off-diagonal part W (:func:`step_rates`, :func:`step_matrix`; :func:`expm_stochastic`). ``q`` may
    be longer than N+1 (the engine's bond state); only its first N+1 entries are used."""
    P = expm_stochastic(W)
    M = W.shape[0]
    for i in range(M):
        acc = 0.0
        for j in range(M):
            acc += P[i, j] * q[j]
        qn[i] = acc


@jit
def bound_step(qn, P, q, n_states):
    """The bound block of one step with the full-chain transition matrix P (:func:`expm_stochastic`): qn[i] =
    sum_c P[i, c] q[c] over the bound states i, c < N; returns the bound mass sum_i qn[i]. For the likelihoods,
    which carry the bound probabilities renormalised (q sums to 1) and ln S apart, so S never underflows."""
    s = 0.0
    for i in range(n_states):
        acc = 0.0
        for c in range(n_states):
            acc += P[i, c] * q[c]
        qn[i] = acc
        s += acc
    return s


@jit
def markov_apply(q, L_row, src, dst, n_states, W, s_prev):
    """One step of the (N+1)-state chain (index N = unbound): q <- exp(W) q, W from the step's log integrals.

    Returns the survival after the step: 1 - p_U while p_U < 1/2 (accurate near 1), else the sum of the bound
    probabilities (accurate when small); clipped to [0, s_prev]. ``W`` is an (N+1, N+1) work array.
    """
    M = n_states + 1
    step_rates(W, L_row, src, dst)
    qn = np.zeros(M)
    markov_step(qn, q, W)
    for i in range(M):
        q[i] = qn[i]
    if q[n_states] < 0.5:
        s_val = 1.0 - q[n_states]
    else:
        s_val = 0.0
        for i in range(n_states):
            s_val += q[i]
    if s_val > s_prev:
        s_val = s_prev
    if s_val < 0.0:
        s_val = 0.0
    return s_val


@jit
def markov_propagate(L, src, dst, n_states, p0):
    """Bound-state probabilities p[0..n] (n+1, N) and survival S[0..n] from per-step log integrals ``L``.

    Works on the full (N+1)-state chain, one :func:`markov_apply` per step.
    """
    n = L.shape[0]
    M = n_states + 1
    q = np.zeros(M)
    for i in range(n_states):
        q[i] = p0[i]
    S = np.empty(n + 1)
    probs = np.empty((n + 1, n_states))
    S[0] = 1.0
    for i in range(n_states):
        probs[0, i] = q[i]
    W = np.zeros((M, M))
    for step in range(n):
        S[step + 1] = markov_apply(q, L[step], src, dst, n_states, W, S[step])
        for i in range(n_states):
            probs[step + 1, i] = q[i]
    return probs, S


#: Largest force passed to a bond, N: the rate laws accept |F| <= 1 N and every bond is broken long before.
MAX_BOND_FORCE_N = 1.0


@jit
def bond_force_of(tension_n):
    """Force on the bond (N) from the tether tension: compression clipped to 0 (a buckling tether does not pull),
    absurd tensions capped at MAX_BOND_FORCE_N (every bond has long broken there); NaN stays NaN."""
    if tension_n < 0.0:
        return 0.0
    if tension_n > MAX_BOND_FORCE_N:
        return MAX_BOND_FORCE_N
    return tension_n


@jit
def bond_state_new(n_states, p0):
    """Work state of :func:`bond_advance`: [p_1..p_N, p_U or hazard, survival]; survival 1 at the start.

    Markov bonds (N > 1 or any switching): bound-state probabilities, unbound probability, survival. Single-state
    bonds: slot N holds the cumulative hazard H (S = exp(-H), integrated exactly for piecewise-linear F).
    """
    q = np.zeros(n_states + 2)
    for i in range(n_states):
        q[i] = p0[i]
    q[n_states + 1] = 1.0
    return q


@jit
def bond_advance(q, f1, f2, dt, src, dst, log_k0, a, b, n_states, markov, W, L_row):
    """Advance the bond state ``q`` (see :func:`bond_state_new`) over one step of length dt (s) in which the force
    on the bond goes linearly from f1 to f2 (N); returns the survival after the step.

    The same arithmetic as :meth:`Bond.survival` (physics.md §5): the exact step integral of every rate
    (:func:`log_term_integral`), then the hazard (single-state, :func:`bond_advance_rate_law`) or the exact matrix
    exponential (Markov, :func:`bond_advance_markov`). ``W`` ((N+1)^2) and ``L_row`` (n_terms) are work arrays.
    """
    if markov:
        return bond_advance_markov(q, f1, f2, dt, src, dst, log_k0, a, b, n_states, W, L_row)
    return bond_advance_rate_law(q, f1, f2, dt, log_k0, a, b, n_states, L_row)


@jit
def _step_log_row(L_row, f1, f2, dt, log_k0, a, b):
    """L_row[k] = log of the exact integral of transition k's rate over the step (:func:`log_term_integral`)."""
    for k in range(log_k0.shape[0]):
        L_row[k] = log_term_integral(log_k0[k], a[k], b[k], f1, f2, dt)


@jit
def bond_advance_rate_law(q, f1, f2, dt, log_k0, a, b, n_states, L_row):
    """:func:`bond_advance` of a single-state bond: the hazard of the step added to q[N], S = exp(-H). (One kernel
    per bond kind, so that a compiled caller that knows its kind compiles only its own.)"""
    _step_log_row(L_row, f1, f2, dt, log_k0, a, b)
    h = hazard_increment(q[n_states], L_row)
    q[n_states] = h
    s = math.exp(-h)
    q[n_states + 1] = s
    return s


@jit
def bond_advance_markov(q, f1, f2, dt, src, dst, log_k0, a, b, n_states, W, L_row):
    """:func:`bond_advance` of a Markov bond: one exact step of the full chain (:func:`markov_apply`)."""
    _step_log_row(L_row, f1, f2, dt, log_k0, a, b)
    s = markov_apply(q, L_row, src, dst, n_states, W, q[n_states + 1])
    q[n_states + 1] = s
    return s


@jit
def partial_hazard(state, f0, f1, h, u1, u2, src, log_k0, a, b):
    """Hazard of leaving ``state`` over [u1, u2] within a step of length h where F goes linearly f0 -> f1."""
    if u2 <= u1:
        return 0.0
    fa = f0 + (f1 - f0) * (u1 / h)
    fb = f0 + (f1 - f0) * (u2 / h)
    return exit_hazard(state, fa, fb, u2 - u1, src, log_k0, a, b)


@jit
def exit_hazard(state, f1, f2, dt, src, log_k0, a, b):
    """Exact hazard of leaving bound ``state`` over a step dt (s) in which the force goes linearly f1 -> f2 (N)."""
    if dt <= 0.0:
        return 0.0
    tot = 0.0
    for j in range(src.shape[0]):
        if src[j] == state:
            tot += math.exp(log_term_integral(log_k0[j], a[j], b[j], f1, f2, dt))
    return tot


@jit
def choose_exit(state, f, u, src, dst, log_k0, a, b):
    """Destination of a jump out of ``state`` at force f (N): term j with probability k_j(F) / sum k (u uniform in
    [0, 1)), the log-rates capped at EXP_ARG_CAP and scaled by their largest. Returns dst[j] (N = unbound)."""
    lmax = -np.inf
    for j in range(src.shape[0]):
        if src[j] == state:
            lr = min(log_k0[j] + exponent(a[j], b[j], f), EXP_ARG_CAP)
            if lr > lmax:
                lmax = lr
    tot = 0.0
    for j in range(src.shape[0]):
        if src[j] == state:
            tot += math.exp(min(log_k0[j] + exponent(a[j], b[j], f), EXP_ARG_CAP) - lmax)
    r = u * tot
    acc = 0.0
    dest = -1
    for j in range(src.shape[0]):
        if src[j] == state:
            acc += math.exp(min(log_k0[j] + exponent(a[j], b[j], f), EXP_ARG_CAP) - lmax)
            dest = dst[j]
            if r < acc:
                break
    return dest


@jit
def exit_rate(state, f, src, log_k0, a, b):
    """Total rate of leaving ``state`` at force f (log-rates capped at EXP_ARG_CAP)."""
    tot = 0.0
    for k in range(src.size):
        if src[k] == state:
            tot += math.exp(min(log_k0[k] + exponent(a[k], b[k], f), EXP_ARG_CAP))
    return tot


@jit
def sample_ruptures(t, f, HS, src, dst, log_k0, a, b, n_states, cdf0, n, rng, max_jumps):
    """Rupture times of n independent bonds (inf if bound at t[-1]); exact for piecewise-linear F.

    Each sojourn: draw E ~ Exp(1), walk the steps subtracting the exact hazard of the current state until it
    would exceed E, solve for the jump time inside that step (safeguarded Newton), then draw the destination with
    probabilities proportional to the rates at the jump time. ``HS[step, state]`` holds whole-step hazards.
    Returns the times and the number of samples that hit ``max_jumps`` state changes (then left at inf).
    """
    nst = t.size - 1
    out = np.empty(n)
    n_stuck = 0
    for m in range(n):
        u = rng.random()
        state = 0
        while state < n_states - 1 and u >= cdf0[state]:
            state += 1
        step = 0
        off = 0.0
        e_left = rng.standard_exponential()
        t_rupt = np.inf
        jumps = 0
        while True:
            found = False
            h = 1.0
            while step < nst:
                h = t[step + 1] - t[step]
                if off == 0.0:
                    hr = HS[step, state]
                else:
                    hr = partial_hazard(state, f[step], f[step + 1], h, off, h, src, log_k0, a, b)
                if hr >= e_left:
                    found = True
                    break
                e_left -= hr
                step += 1
                off = 0.0
            if not found:
                break
            f0 = f[step]
            f1 = f[step + 1]
            lo = off
            hi = h
            x = 0.5 * (lo + hi)
            for _ in range(200):
                g = partial_hazard(state, f0, f1, h, off, x, src, log_k0, a, b) - e_left
                if g < 0.0:
                    lo = x
                else:
                    hi = x
                if g == 0.0:
                    break
                rate = exit_rate(state, f0 + (f1 - f0) * (x / h), src, log_k0, a, b)
                xn = x - g / rate if rate > 0.0 else 0.5 * (lo + hi)
                if not (lo < xn < hi):
                    xn = 0.5 * (lo + hi)
                if xn == x or abs(g) <= 1e-13 * e_left:
                    break
                x = xn
                if hi - lo <= 1e-15 * h:
                    break
            uj = x
            fj = f0 + (f1 - f0) * (uj / h)
            dest = choose_exit(state, fj, rng.random(), src, dst, log_k0, a, b)
            if dest == n_states:
                t_rupt = t[step] + uj
                break
            state = dest
            off = uj
            if off >= h:
                step += 1
                off = 0.0
            e_left = rng.standard_exponential()
            jumps += 1
            if jumps > max_jumps:
                n_stuck += 1
                break
        out[m] = t_rupt
    return out, n_stuck

