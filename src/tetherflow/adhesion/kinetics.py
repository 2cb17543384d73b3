"""Bond kinetics of the many-bond dynamics: linker force laws, formation rates in detailed balance, hazards, and
the seeded random numbers (compiled kernels, one implementation for the loop and the tests).

Formation (Bell 1978; Dembo, Torney, Saxman & Hammer 1988; Hammer & Apte 1992, Biophys. J. 63, 35: their
forward- and reverse-rate laws [recalled; the equation numbers are not checked against the source]). A free receptor
whose base is at distance l from a free ligand binds it at the rate

    k_on(l) = k_on0 [k_off(F(l)) / k_off(0)] exp(-E(l) / k_BT),

with E(l) the elastic energy and F(l) the force of the linker stretched to l (:func:`linker_energy_force`), and
k_off the rupture law of the bond (:mod:`tetherflow.bonds`; for an N-state bond the unbinding rate averaged over the
state a new bond starts in, sum_i p0_i k_iU). Then k_on(l) / k_off(F(l)) = (k_on0 / k_off(0)) exp(-E(l)/k_BT): the
ratio of forward to reverse rate at every length is the zero-force affinity times the Boltzmann factor of the
bond's elastic energy, i.e. detailed balance (exact for single-state bonds; for N-state bonds it holds for the
p0-averaged unbinding rate). Examples: Bell's slip bond with a Hookean spring gives Hammer & Apte's
k_f = k_f0 exp[sigma |l - lambda| (x_b - |l - lambda|/2) / k_BT]; Dembo's bond, k_r = k_r0 exp[(sigma - sigma_ts)
(l - lambda)^2 / 2 k_BT], gives Dembo's forward rate k_f0 exp[-sigma_ts (l - lambda)^2 / 2 k_BT] exactly.

Rupture: the exact hazard of each bond over a step in which its force goes linearly from F1 to F2
(:func:`tetherflow.bonds.kernels.log_term_integral`, the same arithmetic as :meth:`tetherflow.bonds.Bond.survival`),
carried as a state variable and compared with an Exp(1) threshold drawn when the bond entered its state (Gillespie 1977
with time-dependent rates; for an N-state bond the exit hazard of the current state, the destination drawn from
the rates at the jump).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit
from ..bonds.kernels import choose_exit, exit_hazard, exponent  # noqa: F401  (choose_exit: for kernel.py)
from ..constants import EXP_ARG_CAP

#: Linker kind codes (spec.LINKER_KINDS order).
LINKER_SPRING = 0
LINKER_HOOKEAN = 1
LINKER_STIFF = 2
LINKER_HELIX = 3

# --- random numbers: the splitmix64 generator lives in tetherflow._rng (one implementation for both engines and
# the thermal motion); its names are re-exported here for the many-bond loop and the tests.
from .._rng import mix64, rng_exponential, rng_poisson, rng_uniform, tile_state  # noqa: E402, F401


# --- linker laws ------------------------------------------------------------------------------------------------
@jit
def linker_energy_force(kind, k, rest, length):
    """(E, F, dF/dl) of a linker of stiffness k (N/m) and rest or natural length ``rest`` (m) at length l (m).

    Two-sided spring (Hammer & Apte 1992; Bell 1978): E = k (l - rest)^2 / 2, tension k (l - rest) (negative when
    compressed), and the force on the bond is its magnitude k |l - rest| (what the rupture law sees). One-sided
    (hookean, stiff, a pilus at formation; physics.md §4): E = k max(l - rest, 0)^2 / 2, F = k max(l - rest, 0).
    Returns the energy (J), the *signed* tension (N, > 0 pulls) and its slope.
    """
    d = length - rest
    if kind == LINKER_SPRING:
        return 0.5 * k * d * d, k * d, k
    if d > 0.0:
        return 0.5 * k * d * d, k * d, k
    return 0.0, 0.0, 0.0


@jit
def bond_force_magnitude(kind, tension):
    """Force on the bond (N) that the rupture law sees: |tension| for a two-sided spring (a compressed spring strains
    the bond too, Hammer & Apte 1992), the tension clipped at 0 for one-sided linkers; capped at 1 N."""
    f = abs(tension) if kind == LINKER_SPRING else max(tension, 0.0)
    return min(f, 1.0)


@jit
def log_unbinding(f, ulogk0, ua, ub):
    """log of the p0-averaged unbinding rate sum_i p0_i k_iU(F) (terms with log k0 shifted by log p0_i)."""
    m = -np.inf
    for j in range(ulogk0.shape[0]):
        e = ulogk0[j] + exponent(ua[j], ub[j], f)
        if e > m:
            m = e
    if m == -np.inf:
        return m
    s = 0.0
    for j in range(ulogk0.shape[0]):
        s += math.exp(ulogk0[j] + exponent(ua[j], ub[j], f) - m)
    return m + math.log(s)


@jit
def log_formation_factor(length, kind, k, rest, length_min, kbt, ulogk0, ua, ub, log_koff0):
    """log of k_on(l) / k_on0 = log[k_off(F(l)) / k_off(0)] - E(l)/k_BT (module docstring); -inf below length_min
    (a one-sided linker's capture window). Capped at EXP_ARG_CAP."""
    if length < length_min:
        return -np.inf
    e, t, _ = linker_energy_force(kind, k, rest, length)
    f = bond_force_magnitude(kind, t)
    v = log_unbinding(f, ulogk0, ua, ub) - log_koff0 - e / kbt
    return min(v, EXP_ARG_CAP)


@jit
def _gauss_segment(c, al, ga, x0, x1):
    """int_{x0}^{x1} exp(c + al x - ga x^2) dx for ga > 0, x0 <= x1: the closed form
    exp(c + al^2 / 4 ga) (1/2) sqrt(pi / ga) [erf(z1) - erf(z0)], z = sqrt(ga) (x - al / 2 ga), with the difference
    taken through erfc on the side of the peak where both z have one sign (no cancellation in the tails)."""
    sg = math.sqrt(ga)
    m = al / (2.0 * ga)
    z0 = sg * (x0 - m)
    z1 = sg * (x1 - m)
    if z0 >= 0.0:
        diff = math.erfc(z0) - math.erfc(z1)
    elif z1 <= 0.0:
        diff = math.erfc(-z1) - math.erfc(-z0)
    else:
        diff = math.erf(z1) - math.erf(z0)
    if diff <= 0.0:
        return 0.0
    lead = c + al * m * 0.5
    if lead > EXP_ARG_CAP:
        lead = EXP_ARG_CAP
    return math.exp(lead) * 0.5 * math.sqrt(math.pi) / sg * diff


@jit
def _gauss_sum(kind, k, kbt, ulogk0, ua, ub, lk0, x0, x1):
    """int_{x0}^{x1} k_on / k_on0 dx over a stretch x = |l - rest| in [x0, x1] (x0 <= x1) on the force-bearing side:
    the sum over the unbinding terms j of exp(log p0_j k0_j - log k_off(0) + a_j k x + b_j k^2 x^2 - k x^2 / 2 k_BT),
    each a Gaussian in x. A term that does not fall off (b_j k >= 1 / 2 k_BT, which the reach scan refuses) is
    integrated by Simpson's rule on 64 panels."""
    tot = 0.0
    for j in range(ulogk0.shape[0]):
        c = ulogk0[j] - lk0
        al = ua[j] * k
        ga = 0.5 * k / kbt - ub[j] * k * k
        if ga > 0.0:
            tot += _gauss_segment(c, al, ga, x0, x1)
        else:
            n = 64
            hh = (x1 - x0) / n
            acc = 0.0
            for q in range(n + 1):
                x = x0 + q * hh
                wq = 1.0 if (q == 0 or q == n) else (4.0 if q % 2 == 1 else 2.0)
                acc += wq * math.exp(min(c + al * x - ga * x * x, EXP_ARG_CAP))
            tot += acc * hh / 3.0
    return tot


@jit
def formation_segment(d0, d1, kind, k, rest, length_min, kbt, ulogk0, ua, ub, lk0):
    """int_0^1 k_on(l(s)) / k_on0 ds for a base-ligand distance l = rest + d(s) with d linear from d0 to d1 (m), in
    closed form (docs/adhesion.md §3, "Formation along a step"): k_on / k_on0 = [k_off(F)/k_off(0)] e^(-E/k_BT)
    (:func:`log_formation_factor`) is, on each side of the rest length, a sum of Gaussians in the stretch (F = k|d|,
    E = k d^2 / 2; one-sided linkers: 1 from length_min up to rest, where they are slack), so its integral over d is
    a sum of erf differences, divided by d1 - d0. Below length_min it is 0. A segment over which d changes by less
    than 1e-2 window widths sqrt(k_BT/k) is integrated by Simpson's rule (relative error < 1e-8 there)."""
    if d1 < d0:
        tmp = d0
        d0 = d1
        d1 = tmp
    span = d1 - d0
    w = math.sqrt(kbt / k)
    dmin = length_min - rest
    if span < 1e-2 * w:
        f0 = math.exp(log_formation_factor(rest + d0, kind, k, rest, length_min, kbt, ulogk0, ua, ub, lk0))
        fm = math.exp(log_formation_factor(rest + 0.5 * (d0 + d1), kind, k, rest, length_min, kbt, ulogk0, ua, ub,
                                           lk0))
        f1 = math.exp(log_formation_factor(rest + d1, kind, k, rest, length_min, kbt, ulogk0, ua, ub, lk0))
        return (f0 + 4.0 * fm + f1) / 6.0
    lo = max(d0, dmin)
    if lo >= d1:
        return 0.0
    tot = 0.0
    # the compressed side d < 0
    if lo < 0.0:
        hi = min(d1, 0.0)
        if kind == LINKER_SPRING:
            tot += _gauss_sum(kind, k, kbt, ulogk0, ua, ub, lk0, -hi, -lo)
        else:
            tot += hi - lo  # a slack one-sided linker: no force, no energy, k_on = k_on0
    # the stretched side d > 0
    if d1 > 0.0:
        tot += _gauss_sum(kind, k, kbt, ulogk0, ua, ub, lk0, max(lo, 0.0), d1)
    return tot / span


@jit
def exit_crossing(state, f1, f2, dt, need, src, log_k0, a, b):
    """Fraction u in (0, 1] of a step dt at which the exit hazard from its start reaches ``need`` (> 0, and at most
    the whole step's hazard): bisection on the exact partial hazard (60 halvings, relative 1e-18 of the step)."""
    lo = 0.0
    hi = 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        fm = f1 + (f2 - f1) * mid
        if exit_hazard(state, f1, fm, dt * mid, src, log_k0, a, b) >= need:
            hi = mid
        else:
            lo = mid
    return hi


@jit
def initial_state(cdf0, u):
    """Bound state a new bond starts in: the first i with u < cdf0[i] (cdf0 the cumulative start distribution)."""
    s = 0
    while s < cdf0.shape[0] - 1 and u >= cdf0[s]:
        s += 1
    return s


def unbinding_terms(bond):
    """(ulogk0, ua, ub, log k_off(0)): the p0-weighted unbinding terms of a bond for :func:`log_unbinding`."""
    src, dst, log_k0, a, b, n_states, _markov, p0 = bond.kernel_arrays()
    rows = [(math.log(p0[int(s)]) + lk, aa, bb) for s, d, lk, aa, bb in zip(src, dst, log_k0, a, b, strict=True)
            if d == n_states and p0[int(s)] > 0]
    ulogk0 = np.array([r[0] for r in rows], dtype=float)
    ua = np.array([r[1] for r in rows], dtype=float)
    ub = np.array([r[2] for r in rows], dtype=float)
    return ulogk0, ua, ub, float(log_unbinding(0.0, ulogk0, ua, ub))
