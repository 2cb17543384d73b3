"""Thermal motion of a sphere near a plane wall: the wall-corrected mobility, its noise and its drift.

Brownian dynamics of a rigid sphere (radius a, viscosity mu, temperature k_BT) above a plane wall, for the in-plane
motion the engines use: translation x along the wall and y normal to it, and rotation theta about the spanwise axis
(counted positive in the rolling sense, as in :mod:`tetherflow.hydro.resistance`). The overdamped Ito equation
(Ermak & McCammon 1978, J. Chem. Phys. 69, 1352, their position update; physics.md §11) is

    dq = M(q) F dt + k_BT (div M)(q) dt + sqrt(2 k_BT) M(q)^(1/2) dW,        q = (x, theta, y)

with M = R^-1 the inverse of the resistance matrix the engines use (:mod:`tetherflow.adhesion.hydro`):

    R = [[6 pi mu a f_t,     -6 pi mu a^2 f_r, 0               ],
         [-6 pi mu a^2 f_r,   8 pi mu a^3 t_r, 0               ],
         [0,                  0,               6 pi mu a lambda]]

(Goldman, Cox & Brenner 1967 I for f_t, f_r, t_r with t_t = (3/4) f_r by Lorentz reciprocity; Brenner 1961 for
lambda). A sphere that does not rotate (the single-tether engine) is the same with f_r = 0 and theta ignored.

What this module gives (compiled scalar kernels, :func:`tetherflow._jit.jit`, callable from the engines' loops):

- :func:`mobility` (M from the resistance factors), :func:`wall_mobility` (M at a height from the hydro kernels),
  :func:`mobility_sqrt` (its Cholesky factor, NaN when M is not positive definite);
- the normal factor with its slope d lambda/dh, for each normal model the engines have: Brenner's exact series
  (:func:`brenner_normal_slope`), the Schaffer interpolation (:func:`schaffer_normal_slope`) and the many-bond
  engine's Chebyshev fit (:func:`fitted_normal_slope`);
- the spurious drift k_BT div M: analytic (:func:`ito_drift`) or by random finite differences (:func:`rfd_drift`);
- the increment (:func:`thermal_increment`) with Gaussian numbers from the engines' splitmix64 generator
  (:func:`rng_normal`), so a run is reproducible from its seed;
- :func:`simulate_free_sphere`, the validation integrator (Euler-Maruyama) used by tests/test_brownian.py, and
  the Python helpers :func:`mobility_matrix` and :func:`equilibrium_gap_cdf`.

Which drift the engines should use: the analytic Ito drift (DRIFT_ITO). The mobility depends on the height only
and M_xy = M_thetay = 0, so div M has one component, (div M)_y = dM_yy/dy = -lambda'(h) / (6 pi mu a^2 lambda^2):
exact, one evaluation of lambda and lambda' per step (done together), no extra random numbers, and no noise added
to the step. Random finite differences (Delong et al. 2014; Sprinkle et al. 2017) give the same drift in the mean
from two extra mobility evaluations and three extra normal numbers, but add an O(dt) random term to each step; they
are what to use when M has no derivative in closed form (many spheres, a pilus bundle's constraint), which is not
the case here. Both are tested against the exact equilibrium distribution (physics.md §11).
"""

from __future__ import annotations

import math

import numpy as np

from ._codes import DRIFT_ITO, DRIFT_NONE, DRIFT_RFD, NORMAL_BRENNER, NORMAL_SCHAFFER
from ._jit import jit
from ._rng import rng_uniform
from .hydro.resistance import (
    COX_BRENNER_CONSTANT,
    NORMAL_FIT_COEFS,
    NORMAL_FIT_GAPS,
    resistance_kernel,
    translation_drag,
)
from .hydro.wall import schaffer_normal
from .validation import ParameterError

__all__ = [
    "brenner_normal_slope",
    "equilibrium_gap_cdf",
    "fitted_normal_slope",
    "hammer_apte",
    "ito_drift",
    "mobility",
    "mobility_matrix",
    "mobility_sqrt",
    "normal_slope",
    "rfd_drift",
    "rng_normal",
    "schaffer_normal_slope",
    "simulate_free_sphere",
    "thermal_increment",
    "wall_mobility",
    "DRIFT_ITO",
    "DRIFT_RFD",
    "DRIFT_NONE",
    "NORMAL_FIT",
    "RFD_DELTA_RADII",
]

#: Normal model code of the many-bond engine's Chebyshev fit of Brenner's lambda (tetherflow.adhesion.hydro);
#: NORMAL_SCHAFFER (0) and NORMAL_BRENNER (1) are the single-tether engine's codes (tetherflow._codes).
NORMAL_FIT = 2
#: Drift modes: the analytic Ito drift k_BT div M (the engines' choice), random finite differences, none (wrong:
#: for the validation tests that show the drift is needed).
#: (The codes live in tetherflow._codes, beside the other model choices: forces.brownian_drift.)
DRIFT_MODES = {"ito": DRIFT_ITO, "rfd": DRIFT_RFD, "none": DRIFT_NONE}
#: Default displacement of the random finite difference, in sphere radii (Sprinkle et al. 2017 use 1e-3 to 1e-6 of
#: the particle size; the truncation error is O(delta^2) relative, round-off O(1e-16 / delta)).
RFD_DELTA_RADII = 1e-4
#: Terms of Brenner's series stop when they fall below this fraction of the sum (as hydro.wall.brenner_normal).
BRENNER_SERIES_TOL = 1e-15


# --- the normal factor and its slope ---------------------------------------------------------------------------
@jit
def brenner_normal_slope(h):
    """(lambda, d lambda/dh) of Brenner's exact series for a sphere moving normal to a wall (Brenner 1961, Chem.
    Eng. Sci. 16, 242).

    lambda = (4/3) sinh(al) sum_n c_n (N_n/D_n - 1), c_n = n(n+1)/((2n-1)(2n+3)), N_n = 2 sinh(m al) + m sinh(2 al),
    D_n = 4 sinh^2(m al/2) - m^2 sinh^2(al), m = 2n + 1, cosh(al) = h (physics.md §3.1), the same series and stopping
    rule as :func:`tetherflow.hydro.wall.brenner_normal`; the slope is its term-by-term derivative (derived here):
    d lambda/d al = (4/3) cosh(al) S + (4/3) sinh(al) sum_n c_n (N_n' D_n - N_n D_n')/D_n^2 with
    N_n' = 2m cosh(m al) + 2m cosh(2 al), D_n' = 2m sinh(m al) - m^2 sinh(2 al), and dh/d al = sinh(al).
    Near contact lambda ~ 1/eps + (1/5) ln(1/eps), lambda' ~ -1/eps^2 - 1/(5 eps) (Cox & Brenner 1967).
    NaN for h <= 1 or NaN.
    """
    if not h > 1.0:
        return math.nan, math.nan
    al = math.acosh(h)
    sa = math.sinh(al)
    ca = h
    s2a = math.sinh(2.0 * al)
    c2a = math.cosh(2.0 * al)
    total = 0.0
    dtotal = 0.0
    n = 1
    while True:
        m = 2.0 * n + 1.0
        if m * al > 700.0:
            break
        smx = math.sinh(m * al)
        cmx = math.cosh(m * al)
        shx = math.sinh(0.5 * m * al)
        num = 2.0 * smx + m * s2a
        den = 4.0 * shx * shx - m * m * sa * sa
        dnum = 2.0 * m * cmx + 2.0 * m * c2a
        dden = 2.0 * m * smx - m * m * s2a
        c = n * (n + 1.0) / ((2.0 * n - 1.0) * (2.0 * n + 3.0))
        term = c * (num / den - 1.0)
        dterm = c * (dnum * den - num * dden) / (den * den)
        total += term
        dtotal += dterm
        if abs(term) < BRENNER_SERIES_TOL * abs(total) and abs(dterm) < BRENNER_SERIES_TOL * abs(dtotal) and n > 3:
            break
        n += 1
    lam = 4.0 / 3.0 * sa * total
    dlam_dal = 4.0 / 3.0 * (ca * total + sa * dtotal)
    return lam, dlam_dal / sa


@jit
def schaffer_normal_slope(h):
    """(C_y, dC_y/dh) of the Schaffer, Norrelykke & Howard (2007, Langmuir 23, 3654) interpolation of Brenner's lambda.

    C_y = 1/P(x), P = 1 - 9/8 x + 1/2 x^3 - 57/100 x^4 + 1/5 x^5 + 7/200 x^11 - 1/25 x^12, x = 1/h (the paper's
    Eq. 7, :func:`tetherflow.hydro.wall.schaffer_normal`); dC_y/dh = P'(x) / (P^2 h^2) (chain rule, dx/dh = -x^2).
    NaN for h <= 1 or NaN (P(1) = 0: C_y diverges at contact).
    """
    if not h > 1.0:
        return math.nan, math.nan
    x = 1.0 / h
    x2 = x * x
    x3 = x2 * x
    x4 = x3 * x
    x10 = x4 * x4 * x2
    cy = schaffer_normal(h)  # the engine's value itself (1/P), bit for bit
    dp = -1.125 + 1.5 * x2 - 2.28 * x3 + 1.0 * x4 + 0.385 * x10 - 0.48 * x10 * x
    return cy, dp * x2 * cy * cy


@jit
def fitted_normal_slope(h, coefs):
    """(lambda, d lambda/dh) of both engines' normal factor :func:`tetherflow.hydro.resistance.normal_drag`.

    That function evaluates Brenner's (1961) lambda through a piecewise Chebyshev fit ``coefs``
    (:data:`tetherflow.hydro.resistance.NORMAL_FIT_COEFS`) of g(u) = ln(lambda eps/(1 + eps)), u = ln eps; the slope is
    the fit's exact derivative (T_k' = k U_(k-1)): d lambda/dh = lambda [g'(u)/eps + 1/(1 + eps) - 1/eps] (derived
    here). Below the fit the Cox & Brenner (1967) expansion lambda = 1/eps + (1/5) ln(1/eps) + c and its derivative
    -1/eps^2 - 1/(5 eps); beyond it the exact series (:func:`brenner_normal_slope`). NaN for h <= 1.
    """
    if not h > 1.0:
        return math.nan, math.nan
    e = h - 1.0
    if e < NORMAL_FIT_GAPS[0]:
        return 1.0 / e + 0.2 * math.log(1.0 / e) + COX_BRENNER_CONSTANT, -1.0 / (e * e) - 0.2 / e
    if e >= NORMAL_FIT_GAPS[1]:
        return brenner_normal_slope(h)
    u = math.log(e)
    u0 = math.log(NORMAL_FIT_GAPS[0])
    width = (math.log(NORMAL_FIT_GAPS[1]) - u0) / coefs.shape[0]
    k = int((u - u0) / width)
    if k >= coefs.shape[0]:
        k = coefs.shape[0] - 1
    lo = u0 + k * width
    t = (2.0 * (u - lo) - width) / width
    c = coefs[k]
    # T_j(t) and U_j(t) by their recurrences; g = sum c_j T_j, dg/dt = sum j c_j U_(j-1)
    t_prev = 1.0
    t_cur = t
    u_prev = 1.0
    u_cur = 2.0 * t
    g = c[0] + c[1] * t
    dg = c[1]
    for j in range(2, c.shape[0]):
        t_next = 2.0 * t * t_cur - t_prev
        g += c[j] * t_next
        dg += j * c[j] * u_cur
        t_prev = t_cur
        t_cur = t_next
        u_next = 2.0 * t * u_cur - u_prev
        u_prev = u_cur
        u_cur = u_next
    lam = math.exp(g) * (1.0 + e) / e
    dg_du = dg * 2.0 / width
    return lam, lam * (dg_du / e + 1.0 / (1.0 + e) - 1.0 / e)


@jit
def normal_slope(h, normal_model, coefs):
    """(lambda, d lambda/dh) of the chosen normal model: NORMAL_SCHAFFER, NORMAL_BRENNER (the single-tether
    engine's codes, tetherflow._codes) or NORMAL_FIT (the many-bond engine's fit; ``coefs`` its coefficients,
    ignored otherwise). See :func:`schaffer_normal_slope`, :func:`brenner_normal_slope`, :func:`fitted_normal_slope`."""
    if normal_model == NORMAL_SCHAFFER:
        return schaffer_normal_slope(h)
    if normal_model == NORMAL_BRENNER:
        return brenner_normal_slope(h)
    return fitted_normal_slope(h, coefs)


# --- the mobility, its square root and the drift ---------------------------------------------------------------
@jit
def mobility(ft, fr, tr, lam, a, mu):
    """(M_xx, M_xtheta, M_thetatheta, M_yy) in SI (m/(N s), 1/(N s), 1/(N m s), m/(N s)): the inverse of the
    module docstring's resistance matrix from the GCB factors f_t, f_r, t_r (t_t = (3/4) f_r) and Brenner's lambda.

    With D = 4 f_t t_r - 3 f_r^2 (> 0: positive definite), M_xx = 4 t_r / (6 pi mu a D), M_xtheta =
    3 f_r / (6 pi mu a^2 D), M_thetatheta = 4 f_t / (8 pi mu a^3 D), M_yy = 1/(6 pi mu a lambda) (the 2 x 2 inverse
    of Goldman, Cox & Brenner 1967 I's resistance relations in tetherflow's signs, tetherflow.hydro.resistance;
    Brenner 1961). A non-rotating sphere:
    f_r = 0 gives M_xx = 1/(6 pi mu a f_t) (theta then unused). NaN entries if D <= 0 or a factor is NaN.
    """
    d = 4.0 * ft * tr - 3.0 * fr * fr
    if not d > 0.0:
        return math.nan, math.nan, math.nan, math.nan
    s6 = 6.0 * math.pi * mu * a
    return 4.0 * tr / (s6 * d), 3.0 * fr / (s6 * a * d), 4.0 * ft / (8.0 * math.pi * mu * a * a * a * d), 1.0 / (
        s6 * lam)


@jit
def wall_mobility(h, a, mu, rotating, normal_model, coefs):
    """(M_xx, M_xtheta, M_thetatheta, M_yy, dM_yy/dy) at centre height h = y/a > 1, from the engines' kernels.

    Parallel factors from :func:`tetherflow.hydro.resistance.resistance_kernel` (1e-7 of the exact bispherical
    solution) when ``rotating`` != 0 (the many-bond engine: rotation is a degree of freedom); when ``rotating`` = 0,
    a non-rotating sphere, f_t from :func:`tetherflow.hydro.resistance.translation_drag` and f_r = 0. Normal factor
    and slope from :func:`normal_slope`. dM_yy/dy = -lambda'(h)/(6 pi mu a^2 lambda^2) (chain rule, dh/dy = 1/a).
    """
    if rotating != 0:
        ft, fr, tt, tr = resistance_kernel(h)
    else:
        ft = translation_drag(h)
        fr = 0.0
        tr = 1.0
    lam, dlam = normal_slope(h, normal_model, coefs)
    mxx, mxt, mtt, myy = mobility(ft, fr, tr, lam, a, mu)
    return mxx, mxt, mtt, myy, -dlam / (6.0 * math.pi * mu * a * a * lam * lam)


@jit
def mobility_sqrt(mxx, mxt, mtt, myy):
    """(L_xx, L_thetax, L_thetatheta, L_yy): the Cholesky factor L (L L^T = M) of the mobility, lower triangular
    over (x, theta) and scalar in y (M_xy = M_thetay = 0 for a sphere above a plane wall, by symmetry).

    L_xx = sqrt(M_xx), L_thetax = M_xtheta / L_xx, L_thetatheta = sqrt(M_thetatheta - L_thetax^2), L_yy = sqrt(M_yy)
    (Cholesky 1924; the square root Ermak & McCammon 1978 take of the diffusion tensor). NaN entries when M is not
    positive definite.
    """
    if not (mxx > 0.0 and myy > 0.0):
        return math.nan, math.nan, math.nan, math.nan
    lxx = math.sqrt(mxx)
    ltx = mxt / lxx
    rest = mtt - ltx * ltx
    if not rest > 0.0:
        return math.nan, math.nan, math.nan, math.nan
    return lxx, ltx, math.sqrt(rest), math.sqrt(myy)


@jit
def ito_drift(lam, dlam_dh, a, mu, kbt):
    """The spurious drift velocity k_BT (div M)_y (m/s) of a sphere above a wall, the only non-zero component.

    (div M)_i = sum_j dM_ij/dq_j (Ermak & McCammon 1978; physics.md §11): M depends on y alone and
    M_xy = M_thetay = 0, so (div M) = (0, 0, dM_yy/dy) with M_yy = 1/(6 pi mu a lambda(h)), h = y/a:
    k_BT dM_yy/dy = -k_BT lambda'(h) / (6 pi mu a^2 lambda^2) > 0 (away from the wall, where the sphere is freer).
    """
    return -kbt * dlam_dh / (6.0 * math.pi * mu * a * a * lam * lam)


@jit
def rng_normal(state):
    """A standard normal variate from the engines' splitmix64 generator ``state`` (a one-element uint64 array,
    :func:`tetherflow._rng.rng_uniform`), by the Box-Muller transform (Box & Muller 1958), two
    uniforms per variate (the cosine branch): reproducible from the seed, no hidden state."""
    u1 = rng_uniform(state)
    u2 = rng_uniform(state)
    return math.sqrt(-2.0 * math.log1p(-u1)) * math.cos(2.0 * math.pi * u2)


@jit
def rfd_drift(h, a, mu, kbt, rotating, normal_model, coefs, delta_radii, wx, wt, wy):
    """Random-finite-difference drift velocity k_BT (div M) (m/s, rad/s, m/s), one sample, for normals (wx, wt, wy).

    Delong, Usabiaga & Donev (2014, J. Chem. Phys. 140, 134110) / Sprinkle et al. (2017, J. Chem. Phys. 147,
    244103): with W a standard normal vector and delta small, (k_BT/delta) [M(q + delta W/2) - M(q - delta W/2)] W
    has mean k_BT div M + O(delta^2). Here the displacement is scaled per component, s = (a, 1 rad, a), and the
    sample is (k_BT/delta) sum_j dM_ij W_j / s_j; M depends on y only, so dM = M(h + delta wy/2) - M(h - delta
    wy/2), and the (x, theta) parts have mean zero.
    Returns NaN if either displaced height is <= 1.
    """
    hp = h + 0.5 * delta_radii * wy
    hm = h - 0.5 * delta_radii * wy
    if not (hp > 1.0 and hm > 1.0):
        return math.nan, math.nan, math.nan
    p = wall_mobility(hp, a, mu, rotating, normal_model, coefs)
    m = wall_mobility(hm, a, mu, rotating, normal_model, coefs)
    s = kbt / (delta_radii * a)
    dxx = p[0] - m[0]
    dxt = p[1] - m[1]
    dtt = p[2] - m[2]
    dyy = p[3] - m[3]
    return s * (dxx * wx + a * dxt * wt), s * (dxt * wx + a * dtt * wt), s * dyy * wy


@jit
def thermal_increment(lxx, ltx, ltt, lyy, kbt, dt, xi_x, xi_t, xi_y):
    """(dx, dtheta, dy): the Brownian displacement sqrt(2 k_BT dt) L xi over a step dt, covariance 2 k_BT M dt
    (Ermak & McCammon 1978; physics.md §11), from the Cholesky factor (:func:`mobility_sqrt`) and three
    independent standard normals. The drift (:func:`ito_drift`) and M F dt are added by the caller."""
    s = math.sqrt(2.0 * kbt * dt)
    return s * lxx * xi_x, s * (ltx * xi_x + ltt * xi_t), s * lyy * xi_y


# --- the wall repulsion of the many-bond engine, as a potential -------------------------------------------------
@jit
def hammer_apte(gap, f0, tau):
    """(F, U) of the many-bond engine's wall repulsion at gap d > 0: F = F0 tau/(e^(tau d) - 1) (N, + away from the
    wall; Hammer & Apte 1992, :class:`tetherflow.adhesion.spec.Repulsion`) and its potential
    U = -F0 ln(1 - e^(-tau d)) (J; U(inf) = 0, F = -dU/dd). (+inf, +inf) for d <= 0."""
    if not gap > 0.0:
        return math.inf, math.inf
    x = tau * gap
    if x > 700.0:
        return 0.0, 0.0
    return f0 * tau / math.expm1(x), -f0 * math.log(-math.expm1(-x))


# --- the validation integrator ---------------------------------------------------------------------------------
@jit
def _simulate(y0, a, mu, kbt, weight, f0, tau, k_tether, r0_tether, dt, n_steps, every, rotating, normal_model,
              coefs, drift, delta_radii, state, out, counts):
    nw = y0.shape[0]
    nrec = out.shape[2]
    for i in range(nw):
        x = 0.0
        th = 0.0
        y = y0[i]
        r = 0
        for k in range(1, n_steps + 1):
            h = y / a
            mxx, mxt, mtt, myy, dmyy = wall_mobility(h, a, mu, rotating, normal_model, coefs)
            lxx, ltx, ltt, lyy = mobility_sqrt(mxx, mxt, mtt, myy)
            if not lxx > 0.0:
                counts[1] += 1
                break
            fx = 0.0
            fy = -weight
            if f0 > 0.0:
                fr, _ = hammer_apte(y - a, f0, tau)
                fy += fr
            if k_tether > 0.0:
                rr = math.sqrt(x * x + y * y)
                if rr > r0_tether:
                    tension = k_tether * (rr - r0_tether)
                    fx -= tension * x / rr
                    fy -= tension * y / rr
            vx = mxx * fx
            vt = mxt * fx
            vy = myy * fy
            if drift == DRIFT_ITO:
                vy += kbt * dmyy
            elif drift == DRIFT_RFD:
                gx = rng_normal(state)
                gt = rng_normal(state)
                gy = rng_normal(state)
                ux, ut, uy = rfd_drift(h, a, mu, kbt, rotating, normal_model, coefs, delta_radii, gx, gt, gy)
                vx += ux
                vt += ut
                vy += uy
            dx, dth, dy = thermal_increment(lxx, ltx, ltt, lyy, kbt, dt, rng_normal(state), rng_normal(state),
                                            rng_normal(state))
            ynew = y + vy * dt + dy
            if not ynew > a:
                counts[0] += 1  # the step would cross the wall: rejected (counted; a test bounds how often)
            else:
                x += vx * dt + dx
                th += vt * dt + dth
                y = ynew
            if k % every == 0 and r < nrec:
                out[i, 0, r] = x
                out[i, 1, r] = th
                out[i, 2, r] = y
                r += 1


def simulate_free_sphere(start_height_m, *, radius_m, viscosity_pa_s, kbt_j, dt_s, n_steps, record_every=None,
                         net_weight_n=0.0, repulsion_energy_j=0.0, repulsion_decay_1_m=1.0,
                         tether_stiffness_n_per_m=0.0, tether_rest_m=0.0, rotating=True, normal="brenner", drift="ito",
                         rfd_delta_radii=RFD_DELTA_RADII, seed=0):
    """The validation integrator: overdamped Euler-Maruyama Brownian dynamics of free spheres above a wall.

    Each walker starts at x = 0, theta = 0, centre height ``start_height_m`` (an array: one walker per entry) and
    moves by dq = M F dt + k_BT div M dt + sqrt(2 k_BT dt) L xi (Ermak & McCammon 1978; physics.md §11)
    under its net weight (``net_weight_n`` > 0 pulls to the wall) and the many-bond engine's Hammer-Apte repulsion
    (:func:`hammer_apte`; off when ``repulsion_energy_j`` = 0) and, if ``tether_stiffness_n_per_m`` > 0, the
    single-tether engine's one-sided Hookean tether (physics.md §4) from an anchor at the origin, T = k (R - R0) for
    R > R0 (R the anchor-centre distance, R0 = ``tether_rest_m``), along the line through the centre (no torque);
    no shear. ``normal``: "brenner",
    "schaffer" or "fit" (the engines' normal models); ``rotating``: rotation free (GCB coupling) or a non-rotating
    sphere; ``drift``: "ito" (analytic), "rfd" (random finite differences) or "none" (wrong, for the tests). A step
    that would put the centre below the wall is rejected and counted. Reproducible from ``seed`` (splitmix64, as
    the engines). First order weak (the equilibrium statistics carry an O(dt) bias: choose dt small).

    Returns (positions, counts): positions (n_walkers, 3, n_records) of (x m, theta rad, y m) every
    ``record_every`` steps (default: only the last), counts = {"rejected": steps that would cross the wall,
    "not_positive_definite": walkers stopped because M was not positive definite}.
    """
    y0 = np.ascontiguousarray(np.atleast_1d(np.asarray(start_height_m, dtype=float)))
    if not (np.all(np.isfinite(y0)) and np.all(y0 > radius_m)):
        raise ParameterError(f"start_height_m = {start_height_m!r} is out of range: every height must exceed the "
                             f"radius ({radius_m:g} m)")
    models = {"brenner": NORMAL_BRENNER, "schaffer": NORMAL_SCHAFFER, "fit": NORMAL_FIT}
    if normal not in models:
        raise ParameterError(f"normal = {normal!r} is not one of {', '.join(models)}")
    if drift not in DRIFT_MODES:
        raise ParameterError(f"drift = {drift!r} is not one of {', '.join(DRIFT_MODES)}")
    for name, v in (("radius_m", radius_m), ("viscosity_pa_s", viscosity_pa_s), ("kbt_j", kbt_j), ("dt_s", dt_s)):
        if not (math.isfinite(v) and v > 0):
            raise ParameterError(f"{name} = {v!r} is out of range: must be a finite number > 0")
    n_steps = int(n_steps)
    every = n_steps if record_every is None else int(record_every)
    if n_steps < 1 or every < 1:
        raise ParameterError(f"n_steps = {n_steps} and record_every = {every} must be >= 1")
    coefs = NORMAL_FIT_COEFS if normal == "fit" else np.zeros((1, 2))
    state = np.array([np.random.SeedSequence(int(seed)).generate_state(1, np.uint64)[0]], dtype=np.uint64)
    out = np.full((y0.size, 3, n_steps // every), np.nan)
    counts = np.zeros(2, dtype=np.int64)
    _simulate(y0, float(radius_m), float(viscosity_pa_s), float(kbt_j), float(net_weight_n),
              float(repulsion_energy_j), float(repulsion_decay_1_m), float(tether_stiffness_n_per_m),
              float(tether_rest_m), float(dt_s), n_steps, every, int(bool(rotating)), models[normal], coefs,
              DRIFT_MODES[drift], float(rfd_delta_radii), state, out, counts)
    return out, {"rejected": int(counts[0]), "not_positive_definite": int(counts[1])}


# --- Python helpers ---------------------------------------------------------------------------------------------
def mobility_matrix(h, *, radius_m=1.0, viscosity_pa_s=1.0, rotating=True, normal="brenner"):
    """The 3 x 3 mobility matrix over (x, theta, y) at centre height h = y/a > 1 (numpy array, SI), and dM_yy/dy:
    (M, dM_yy/dy) from :func:`wall_mobility`. Raises ParameterError for h <= 1 or non-finite h."""
    if not (isinstance(h, int | float) and math.isfinite(h) and h > 1.0):
        raise ParameterError(f"h = {h!r} is out of range: must be a finite number > 1 (centre height / radius)")
    models = {"brenner": NORMAL_BRENNER, "schaffer": NORMAL_SCHAFFER, "fit": NORMAL_FIT}
    coefs = NORMAL_FIT_COEFS if normal == "fit" else np.zeros((1, 2))
    mxx, mxt, mtt, myy, dm = wall_mobility(float(h), float(radius_m), float(viscosity_pa_s), int(bool(rotating)),
                                           models[normal], coefs)
    return np.array([[mxx, mxt, 0.0], [mxt, mtt, 0.0], [0.0, 0.0, myy]]), dm


def equilibrium_gap_cdf(gap_m, *, kbt_j, net_weight_n, repulsion_energy_j, repulsion_decay_1_m):
    """CDF of the gap d = y - a at equilibrium, P(d) ~ exp(-U(d)/k_BT) (Boltzmann; physics.md §11), for
    U = W d - F0 ln(1 - e^(-tau d)) (net weight W > 0, :func:`hammer_apte`): by quadrature of the density on a
    fine grid in d (cumulative trapezoid, 20000 points up to 60 gravitational lengths k_BT/W). Vectorised."""
    w, f0, tau, kt = float(net_weight_n), float(repulsion_energy_j), float(repulsion_decay_1_m), float(kbt_j)
    if not (w > 0 and kt > 0):
        raise ParameterError("net_weight_n and kbt_j must be > 0 for a normalisable height distribution")
    top = 60.0 * kt / w
    d = np.concatenate([np.geomspace(1e-12 * top, 1e-3 * top, 2000), np.linspace(1e-3 * top, top, 18000)[1:]])
    with np.errstate(divide="ignore"):
        logp = -w * d / kt + (f0 / kt) * np.log(-np.expm1(-tau * d)) if f0 > 0 else -w * d / kt
    p = np.exp(logp - logp.max())
    c = np.concatenate([[0.0], np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(d))])
    c /= c[-1]
    return np.interp(np.asarray(gap_m, dtype=float), d, c, left=0.0, right=1.0)
