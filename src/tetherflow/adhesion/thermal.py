"""Thermal motion of the many-bond engine's cell (issue 22; physics.md §11): the noise, the drift, the Wiener path.

With ``[adhesion] brownian = true`` (:attr:`tetherflow.adhesion.spec.AdhesionSpec.brownian`) the cell's generalised
coordinates q = (x, y, theta) of :mod:`tetherflow.adhesion.mechanics` move by the overdamped Ito equation of Brownian
dynamics (Ermak & McCammon 1978, J. Chem. Phys. 69, 1352; physics.md §11)

    dq = M(q) F(q) dt + k_BT (div M)(q) dt + sqrt(2 k_BT) M(q)^(1/2) dW,

M = R^-1 the inverse of the engine's own wall-corrected resistance R(h) (:func:`tetherflow.adhesion.hydro.resistance_3`:
Goldman, Cox & Brenner 1967 for the translation-rotation block, Brenner 1961 for the normal factor), so the noise
satisfies the fluctuation-dissipation theorem with exactly the drag the deterministic step uses. The temperature
is the run's one k_BT, the bond's (``[adhesion.kinetics] temperature``,
:attr:`~tetherflow.adhesion.spec.Kinetics.kbt_j`): the cell, its bonds and their formation are at the same temperature.

How the noise enters the engine's implicit step. The mechanics (kernel docstring) is backward Euler (BDF1) on
q' = q_n + h v' with the bond and repulsion forces implicit (linearised about the predicted state with their exact
Jacobian, Newton iterations to convergence). With thermal motion the step is the semi-implicit Euler-Maruyama scheme
of Brownian dynamics with stiff springs (Ottinger 1996, Stochastic Processes in Polymeric Fluids, §4.3 and §6.3.3;
Somasi, Khomami, Woo, Hur & Shaqfeh 2002, J. Non-Newtonian Fluid Mech. 108, 227): the deterministic part implicit,
the noise and the drift explicit (Ito: M, its square root and its divergence at the start of the step q_n), added as
a displacement:

    q' = q_n + h M(q_p) F(q') + k_BT (div M)(q_n) h + sqrt(2 k_BT) L(q_n) dW,     L L^T = M(q_n),

i.e. the engine's linear system gets J dq_th on its right-hand side (the linearised forces at q' = q_base + h v' +
dq_th) and dq_th is added to the new position (:func:`displacement`). The velocities the engine reports (vx, vy,
omega) are the deterministic part v' (the noise has no velocity); the positions include the noise. BDF2 would need
the noise of two steps combined and is not used: with ``brownian = true`` the scheme is BDF1 (the engine switches,
``numerics.scheme`` is ignored and the result records ``scheme_used = "euler"``). The Basset force (a memory kernel:
its noise is coloured, physics.md §11) and inertia (the noise of an unsteady particle is not white either) are refused
with thermal motion.

What the implicit step does to a stiff bond: for a harmonic bond of stiffness k on a cell of mobility m, BDF1 with
explicit noise gives the stationary variance (k_BT / k) x 2 / (2 + h m k) (derived: the Ornstein-Uhlenbeck recursion
x' = (x + xi)/(1 + c), c = h m k, Var xi = 2 k_BT m h): exact equipartition for h << 1/(m k), the bond's relaxation
time, and less at longer steps. The engine's steps after a bond event restart at a fraction of that time and grow;
a run that wants the bonds' own thermal fluctuations set ``numerics.max_step`` below 1/(m k).

The drift: analytic Ito, k_BT (div M) = (0, k_BT dM_yy/dy, 0) (:func:`drift_y`). M depends on the height only and
M_xy = M_thetay = 0 (a sphere above a plane wall), so only the normal component is non-zero; its slope is the exact
derivative of the engine's own normal factor (the Chebyshev fit of Brenner's lambda,
:func:`tetherflow.brownian.fitted_normal_slope`). Chosen over random finite differences (Delong et al. 2014) because it
is exact, costs one evaluation of lambda' a step, needs no extra random numbers and adds no O(h) noise to the step
(:mod:`tetherflow.brownian`, whose argument applies unchanged).

The formation hazards (kernel.site_hazard: erf integrals along the step) take the configuration linear in time over
the step: with thermal motion the step's displacement (deterministic + noise) is still taken straight within the
step (the Brownian path inside a step is not resolved; the move limit ``numerics.max_move`` bounds how far a near-wall
site moves in a step, noise included, and the thermal step bound :func:`step_bound` keeps the rms noise per step
within it).

The Wiener path under adaptive steps. The engine redoes a step smaller when it is rejected (a move, a gap, a rate
change too large, a wall crossed) or cut at an event time, and those decisions depend on the noise. Redrawing the noise
of a rejected step would bias the statistics (the rejected draws are the large ones); instead the path is refined:
the increment over the shorter step is drawn from the Brownian bridge conditioned on the increment already drawn, and
the rest of the interval is kept and used by the next steps (Gaines & Lyons 1997, SIAM J. Appl. Math. 57, 1455, their
Brownian-tree step control; :func:`sync`, :func:`take`). Kept intervals form a short stack in the work array ``th``
(:data:`STACK_SLOTS`; when it is full its two farthest intervals are merged, which forgets one intermediate value of
the path: counted in ``th[T_MERGED]``, recorded in the result's diagnostics).

Random numbers: a fifth :class:`numpy.random.SeedSequence` child of the run's seed (tetherflow.adhesion.engine), a
separate splitmix64 stream (:func:`tetherflow.brownian.rng_normal`), so a run without thermal motion draws exactly the
numbers it drew before and is byte-identical.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit
from ..brownian import fitted_normal_slope, ito_drift, mobility_sqrt, rng_normal
from ..hydro.resistance import NORMAL_FIT_COEFS

__all__ = ["N_TH", "STACK_SLOTS", "drift_y", "displacement", "mobility_3", "new_work", "step_bound", "sync", "take"]

#: Layout of the thermal work array ``th`` (float64): the current attempt's length (s; 0: none drawn) and its
#: Wiener increments (x, y, theta; units s^(1/2)), the stack depth, counters (bridge refinements, merges, normals
#: drawn), then the stack of kept intervals, (length, wx, wy, wt) each, the nearest in time on top (the last).
T_H, T_WX, T_WY, T_WT, T_DEPTH, T_REFINED, T_MERGED, T_DRAWN = range(8)
T_STACK = 8
#: Kept intervals at most (a step is cut at most a few times; beyond this the two farthest are merged).
STACK_SLOTS = 8
N_TH = T_STACK + 4 * STACK_SLOTS
#: The thermal step bound: the rms noise displacement of a step is at most this fraction of the gap (normal) and of
#: the move limit (along the wall), as the engine's deterministic bounds (defaults.MAX_GAP_CHANGE).
NOISE_GAP_FRACTION = 0.1
NOISE_MOVE_FRACTION = 0.5


def new_work():
    """A fresh thermal work array (zeros: no attempt drawn, empty stack)."""
    return np.zeros(N_TH)


@jit
def mobility_3(fac, motion_norot):
    """(M_xx, M_xth, M_thth, M_yy) (m/(N s), 1/(N s), 1/(N m s), m/(N s)): the inverse of the engine's resistance
    R over (x, theta, y) from ``fac`` = :func:`tetherflow.adhesion.hydro.resistance_3`'s factors (R_UU, R_UO, R_OU,
    R_OO, R_VV, ...).

    The 2 x 2 (x, theta) block inverted with its coupling symmetrised, c = (R_UO + R_OU)/2 (R_UO = R_OU by Lorentz
    reciprocity, Goldman, Cox & Brenner 1967 I; the fits of tetherflow.hydro.resistance agree to ~1e-7): det = R_UU
    R_OO - c^2, M_xx = R_OO/det, M_xth = -c/det, M_thth = R_UU/det; M_yy = 1/R_VV (Brenner 1961). With the rotation
    locked (``motion_norot``) the constrained mobility M_xx = 1/R_UU, M_xth = M_thth = 0. NaN entries if R is not
    positive definite (det <= 0 or a diagonal <= 0).
    """
    if not (fac[0] > 0.0 and fac[3] > 0.0 and fac[4] > 0.0):
        return math.nan, math.nan, math.nan, math.nan
    if motion_norot:
        return 1.0 / fac[0], 0.0, 0.0, 1.0 / fac[4]
    c = 0.5 * (fac[1] + fac[2])
    det = fac[0] * fac[3] - c * c
    if not det > 0.0:
        return math.nan, math.nan, math.nan, math.nan
    return fac[3] / det, -c / det, fac[0] / det, 1.0 / fac[4]


@jit
def drift_y(h, a, mu, kbt, normal_on):
    """The spurious drift velocity k_BT dM_yy/dy (m/s) at centre height h = y/a, the only non-zero component of
    k_BT div M (module docstring; Ermak & McCammon 1978): M_yy = 1/(6 pi mu a lambda(h)) with the engine's lambda
    (tetherflow.hydro.resistance.normal_drag) and its exact slope (:func:`tetherflow.brownian.fitted_normal_slope`),
    -k_BT lambda'/(6 pi mu a^2 lambda^2) > 0; zero with the normal wall correction off (lambda = 1)."""
    if normal_on == 0:
        return 0.0
    lam, dlam = fitted_normal_slope(h, NORMAL_FIT_COEFS)
    return ito_drift(lam, dlam, a, mu, kbt)


@jit
def _push(th, length, wx, wy, wt):
    n = int(th[T_DEPTH])
    if n >= STACK_SLOTS:  # full: merge the two farthest intervals (slots 0 and 1) and shift down
        b0 = T_STACK
        b1 = T_STACK + 4
        for c in range(4):
            th[b0 + c] += th[b1 + c]
        for k in range(2, n):
            for c in range(4):
                th[T_STACK + 4 * (k - 1) + c] = th[T_STACK + 4 * k + c]
        n -= 1
        th[T_MERGED] += 1.0
    base = T_STACK + 4 * n
    th[base] = length
    th[base + 1] = wx
    th[base + 2] = wy
    th[base + 3] = wt
    th[T_DEPTH] = n + 1


@jit
def take(th, state, need):
    """(wx, wy, wt): the Wiener increments of the next ``need`` seconds of the path, taken from the kept intervals
    (the nearest first; the one that straddles the end split by the Brownian bridge, its rest kept) and, beyond them,
    fresh: sqrt(remaining) x standard normals from ``state`` (Gaines & Lyons 1997)."""
    wx = 0.0
    wy = 0.0
    wt = 0.0
    rem = need
    while rem > 0.0:
        n = int(th[T_DEPTH])
        if n == 0:
            s = math.sqrt(rem)
            wx += s * rng_normal(state)
            wy += s * rng_normal(state)
            wt += s * rng_normal(state)
            th[T_DRAWN] += 3.0
            break
        base = T_STACK + 4 * (n - 1)
        ln = th[base]
        if ln <= rem * (1.0 + 1e-12):
            wx += th[base + 1]
            wy += th[base + 2]
            wt += th[base + 3]
            rem -= ln
            th[T_DEPTH] = n - 1
            if rem <= 1e-12 * need:
                break
            continue
        # the Brownian bridge over [0, ln] at rem: mean (rem/ln) w, variance rem (ln - rem)/ln
        f = rem / ln
        s = math.sqrt(rem * (ln - rem) / ln)
        px = f * th[base + 1] + s * rng_normal(state)
        py = f * th[base + 2] + s * rng_normal(state)
        pt = f * th[base + 3] + s * rng_normal(state)
        th[T_DRAWN] += 3.0
        wx += px
        wy += py
        wt += pt
        th[base] = ln - rem
        th[base + 1] -= px
        th[base + 2] -= py
        th[base + 3] -= pt
        break
    return wx, wy, wt


@jit
def sync(th, state, h):
    """Make the current attempt's Wiener increments those of a step of length h (s): drawn (:func:`take`) if none
    is, refined by the Brownian bridge if h is shorter than the attempt (the rest pushed on the stack, nearest on
    top), extended by :func:`take` if longer. Call before every mechanical attempt; set th[T_H] = 0 when the step
    is accepted (its increments are then used up)."""
    hc = th[T_H]
    if hc <= 0.0:
        wx, wy, wt = take(th, state, h)
        th[T_WX] = wx
        th[T_WY] = wy
        th[T_WT] = wt
        th[T_H] = h
        return
    if h == hc:
        return
    if h < hc:
        f = h / hc
        s = math.sqrt(h * (hc - h) / hc)
        nx = f * th[T_WX] + s * rng_normal(state)
        ny = f * th[T_WY] + s * rng_normal(state)
        nt = f * th[T_WT] + s * rng_normal(state)
        th[T_DRAWN] += 3.0
        _push(th, hc - h, th[T_WX] - nx, th[T_WY] - ny, th[T_WT] - nt)
        th[T_WX] = nx
        th[T_WY] = ny
        th[T_WT] = nt
        th[T_H] = h
        th[T_REFINED] += 1.0
        return
    wx, wy, wt = take(th, state, h - hc)
    th[T_WX] += wx
    th[T_WY] += wy
    th[T_WT] += wt
    th[T_H] = h


@jit
def displacement(fac, yn, a, mu, kbt, h, normal_on, motion_norot, th):
    """(dx, dy, dtheta, ok): the thermal displacement of a step of length h from q_n (module docstring):
    sqrt(2 k_BT) L dW + k_BT (div M) h, L the Cholesky factor of M(q_n) (:func:`mobility_3`,
    :func:`tetherflow.brownian.mobility_sqrt`; Ermak & McCammon 1978), dW the attempt's Wiener increments
    (th[T_WX..T_WT], :func:`sync`), the drift :func:`drift_y`. ``fac`` holds resistance_3's factors at q_n.
    ok is False if M is not positive definite there (then the displacement is NaN)."""
    mxx, mxt, mtt, myy = mobility_3(fac, motion_norot)
    lxx, ltx, ltt, lyy = mobility_sqrt(mxx, mxt, mtt, myy)
    if motion_norot and mxx > 0.0 and myy > 0.0:
        lxx, ltx, ltt, lyy = math.sqrt(mxx), 0.0, 0.0, math.sqrt(myy)
    if not (lxx > 0.0 and lyy > 0.0):
        return math.nan, math.nan, math.nan, False
    s = math.sqrt(2.0 * kbt)
    wx = th[T_WX]
    wy = th[T_WY]
    wt = th[T_WT]
    dx = s * lxx * wx
    dth = s * (ltx * wx + ltt * wt)
    dy = s * lyy * wy + drift_y(yn / a, a, mu, kbt, normal_on) * h
    return dx, dy, dth, True


@jit
def step_bound(fac, gap, a, kbt, move, contact, motion_norot):
    """The longest step (s) whose rms thermal displacement stays within NOISE_GAP_FRACTION of the gap (normal:
    2 k_BT M_yy h <= (f gap)^2) and NOISE_MOVE_FRACTION of the move limit ``move`` (m; along the wall, the engine's
    move measure |dx - a dtheta| + contact |dtheta|: variance 2 k_BT h (M_xx - 2 a M_xth + (a^2 + contact^2)
    M_thth)); +inf where a bound does not apply. ``fac``: resistance_3's factors at the step's end."""
    mxx, mxt, mtt, myy = mobility_3(fac, motion_norot)
    hb = math.inf
    if myy > 0.0 and gap > 0.0:
        hb = (NOISE_GAP_FRACTION * gap) ** 2 / (2.0 * kbt * myy)
    if math.isfinite(move) and move > 0.0:
        var = mxx - 2.0 * a * mxt + (a * a + contact * contact) * mtt
        if var > 0.0:
            hb = min(hb, (NOISE_MOVE_FRACTION * move) ** 2 / (2.0 * kbt * var))
    return hb
