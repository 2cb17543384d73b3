"""The compiled loop of the many-bond dynamics: one step of the sphere, the bonds' hazards, the events.

Mechanics (one step h from t_n). Generalised coordinates q = (x, y, theta), velocities v = (U, V, Omega) (theta and
Omega in the rolling sense, :mod:`tetherflow.adhesion.hydro`). Forces on the sphere: the fluid's -R(h) v +
F_shear(h) gamma(t) (resistance.py's factors, Brenner's normal drag), the bonds (each a linker between its site and
its ligand; force and torque summed), the repulsion F(d) at gap d, buoyancy minus weight, the lift, the Basset
force on the translation, inertia m_eff dv/dt (m_eff = m + m_A on translation, the moment of inertia 2 m a^2 / 5
on rotation). The step is the engine's (physics.md §7): the BDF rule (backward Euler, or variable-step BDF2)
q' = q_base + (h / a0) v', drag, inertia and the newest history increment implicit in v', the geometry and the lift
at the predicted (extrapolated) state q_p, and the bond and repulsion forces linearised about q_p with their exact
Jacobian J (the springs' stiffness and the geometric stiffness of their lever arms), so stiff bonds are stable at
any step:

    [M a0/h + R(q_p) - (h/a0) J(q_p) + Basset] v'
        = F_shear + F_ext(q_p) + J (q_base - q_p) - M (a1 v_n + a2 v_n-1)/h + ...

a 3x3 linear solve (2x2 with the rotation locked, none when the cell is held). After a bond event the next step is
first order (the force jumps there).

Kinetics over the accepted path: every bond's exact hazard for its force linear over the step, every free
near-wall receptor's formation hazard by the trapezoid rule (its rate from its start and end configuration), each
against its own Exp(1) threshold. A crossing inside the step cuts the step at the crossing time (located exactly
for bonds, from the linear rate for formation) and the step is redone to there, so each event happens at its own
time with the mechanics up to it; then the event fires (a rupture, a switch of state, a formation to a ligand drawn
with probability proportional to its rate).

Adaptive steps: at most max_step; a near-wall receptor moves at most max_move window widths (checked after the step,
which is redone smaller if it moved twice that); the gap changes by at most a tenth; steps grow by at most 2x.

The loop runs in chunks (:func:`run_chunk`): it returns to Python when its row or event buffer is full, at the end,
or on a failure, with a status code; Python appends the buffers and calls it again (tetherflow.adhesion.engine).
"""

from __future__ import annotations

import math

import numpy as np

from .. import constants as C
from .._jit import jit
from ..engine.forces import shear_at
from ..hydro.expsum import (
    history_advance_o1,
    history_advance_o2,
    history_affine_o1,
    history_affine_o2,
    history_prepare,
)
from ..hydro.lift import lift_force
from ..hydro.wall import k_perp_fast
from ..tethers.helix import uncoil_speed, uncoil_speed_slope
from . import defaults as D
from .geometry import candidate_window, ensure_tile, floor_div
from .hydro import free_velocity_per_shear, resistance_3
from .kinetics import (
    LINKER_HELIX,
    bond_force_magnitude,
    choose_exit,
    exit_crossing,
    exit_hazard,
    formation_segment,
    initial_state,
    linker_energy_force,
    log_formation_factor,
    rng_exponential,
    rng_uniform,
)

# thermal motion (issue 22)
from .thermal import T_H as THERMAL_T_H
from .thermal import displacement as thermal_displacement
from .thermal import step_bound as thermal_step_bound
from .thermal import sync as thermal_sync

# end thermal motion (issue 22)

# --- float parameters P ----------------------------------------------------------------------------------------
P_A, P_MU, P_RHOF, P_RHOS, P_G, P_KBT, P_KON, P_LK, P_LL, P_LMIN = range(10)
P_REACH, P_REP_F0, P_REP_TAU, P_DENS, P_TSIDE, P_DUR, P_SAMPLE, P_HFIX, P_HMAX, P_MOVE = range(10, 20)
P_HMIN, P_STOPY, P_LOGKOFF0, P_UMAX, P_DL, P_DXAB, P_KAB0, P_FSS, P_BPREF, P_CONTACT = range(20, 30)
P_RHOMAX, P_MAXSTEPS, P_T0, P_TSETTLE, P_PAUSEF, P_WIN, P_FTOL = range(30, 37)
N_P = 37
# --- integer flags I -------------------------------------------------------------------------------------------
I_MOTION, I_SCHEME, I_LINKER, I_LIGANDS, I_REP, I_FORM, I_RUPT, I_PAR, I_NORM, I_LIFT = range(10)
I_BUOY, I_BASSET, I_BINT, I_BWALL, I_INERTIA, I_ADDED, I_NSTATES, I_DEFN, I_DEFT, I_STOPUNB = range(10, 20)
I_PER, I_NREC_ALL = range(20, 22)
N_I = 22
# thermal motion (issue 22): 0 off, 1 on (Ito drift), 2 on without the drift (tests only: shows the drift is needed)
I_BROWN = N_I
N_I += 1
# end thermal motion (issue 22)
MOTION_FREE, MOTION_NOROT, MOTION_FROZEN = 0, 1, 2
# --- persistent state S ----------------------------------------------------------------------------------------
S_T, S_X, S_Y, S_TH, S_U, S_V, S_OM, S_XM, S_YM, S_THM = range(10)
S_UM, S_VM, S_OMM, S_HPREV, S_HNEXT, S_NSTEP, S_SINCE, S_SERIAL, S_NEXTSAMPLE, S_EPOCH = range(10, 20)
S_EVERBOUND, S_MINGAP, S_MAXRE, S_MAXLIFT, S_NREJ, S_NFORM, S_NRUPT, S_NSWITCH, S_HPREP, S_PILUSFAIL = range(20, 30)
S_TILEOVER, S_NTRUNC, S_MAXMOVE, S_NRATE, S_NCAND, S_MAXNB, S_SHLAST, S_NSUBMAX, S_NNEWTON = range(30, 39)
N_S = 39
# --- accumulators of the motion, every step (acc[row, column]): the summary of a run comes from these, not from the
# --- samples (tetherflow.adhesion.outcomes). Rows: the running values (at S_T), and snapshots of them at the
# --- settle time settle_fraction x duration, at the first bond, and when the last bond broke (the latest time).
ACC_NOW, ACC_SETTLE, ACC_FIRST, ACC_UNBOUND = range(4)
N_ACC = 4
ACC_ROWS = ("now", "settle", "first_bond", "unbound")
A_T, A_X, A_TH, A_BOUND, A_NB, A_NB2, A_Y, A_SHEAR, A_XBOUND, A_TENSION = range(10)
A_PAUSED, A_NPAUSE, A_PFLAG, A_TAKEN = range(10, 14)
N_A = 14
#: What each accumulator column holds (integrals over time from 0, by the step; the run's own resolution).
ACC_COLUMNS = {
    "t": "time of the row, s",
    "x": "centre position x, m",
    "angle": "rotation angle, rad",
    "bound": "integral of [n_bonds > 0] dt, s",
    "n_bonds": "integral of n_bonds dt, s",
    "n_bonds_sq": "integral of n_bonds^2 dt, s",
    "y": "integral of the centre height y dt (trapezoid), m s",
    "shear_rate": "integral of the shear rate dt (trapezoid), 1",
    "x_bound": "distance travelled along x while bound, m",
    "tension_bound": "integral of the largest bond tension dt while bound, N s",
    "paused": "integral of [paused] dt (velocity < pause_fraction x the free velocity at the gap and shear), s",
    "pauses": "pauses begun (a step that is paused after one that was not)",
    "paused_now": "1 if the cell is paused at the row's time",
    "taken": "1 if the row holds a snapshot",
}
# --- bonds: int columns, float columns -------------------------------------------------------------------------
BI_REC, BI_TX, BI_TZ, BI_K, BI_SERIAL, BI_STATE = range(6)
N_BI = 6
BF_GX, BF_GZ, BF_H, BF_E, BF_F, BF_TFORM, BF_U, BF_KEFF, BF_LEFF, BF_FMAX, BF_T, BF_F1, BF_U1, BF_DH = range(14)
BF_T1 = 14
N_BF = 15
# --- output rows and events ------------------------------------------------------------------------------------
ROW_COLUMNS = ("t", "x", "y", "angle", "vx", "vy", "omega", "n_bonds", "gap", "bond_fx", "bond_fy", "bond_torque",
               "max_tension", "shear_rate", "hazard_sum", "lift_y", "basset_x")
N_ROW = len(ROW_COLUMNS)
EVENT_COLUMNS = ("type", "t", "serial", "receptor", "ligand_x", "ligand_z", "cell_x", "force", "state")
N_EV = len(EVENT_COLUMNS)
EV_FORM, EV_RUPT, EV_SWITCH = 0, 1, 2
#: A pause begins (the first paused step starts) or ends (the first step that is not paused starts): cell_x is the
#: centre's x then; serial, receptor and state are -1, the ligand position and the force 0.
EV_PAUSE, EV_RESUME = 3, 4
# --- status codes ----------------------------------------------------------------------------------------------
ST_RUNNING, ST_DONE, ST_BUFFER, ST_HEIGHT, ST_UNBOUND = 0, 1, 2, 3, 4
ST_GAP, ST_NONFINITE, ST_STEPLIMIT, ST_BONDCAP, ST_TILES = -1, -2, -3, -4, -5
#: The run left a model's range grossly (the validity limits of tetherflow.adhesion.defaults): stepping stops there.
ST_REYNOLDS, ST_LIFT, ST_THINGAP = -6, -7, -8
STATUS_NAMES = {ST_DONE: "time_limit", ST_HEIGHT: "stop_height", ST_UNBOUND: "unbound", ST_GAP: "gap_closed",
                ST_NONFINITE: "non_finite", ST_STEPLIMIT: "step_limit", ST_BONDCAP: "bond_capacity",
                ST_TILES: "tile_overflow", ST_REYNOLDS: "reynolds", ST_LIFT: "lift", ST_THINGAP: "thin_gap"}


@jit
def _bdf(order, ratio):
    if order < 2:
        return 1.0, -1.0, 0.0
    return (1.0 + 2.0 * ratio) / (1.0 + ratio), -(1.0 + ratio), ratio * ratio / (1.0 + ratio)


@jit
def site_position(x, y, th, rho, phi, z):
    """(p_x, p_y, p_z, rel_x, rel_y) of a site (geometry module docstring)."""
    ang = phi - th
    rx = rho * math.sin(ang)
    ry = -rho * math.cos(ang)
    return x + rx, y + ry, z, rx, ry


@jit
def _solve3(A, b, n):
    """Solve the leading n x n block of A v = b in place (Gaussian elimination, partial pivoting); returns v[0..2]."""
    M = A.copy()
    r = b.copy()
    for c in range(n):
        p = c
        for i in range(c + 1, n):
            if abs(M[i, c]) > abs(M[p, c]):
                p = i
        if p != c:
            for j in range(n):
                tmp = M[c, j]
                M[c, j] = M[p, j]
                M[p, j] = tmp
            tmp = r[c]
            r[c] = r[p]
            r[p] = tmp
        piv = M[c, c]
        for i in range(c + 1, n):
            f = M[i, c] / piv
            for j in range(c, n):
                M[i, j] -= f * M[c, j]
            r[i] -= f * r[c]
    v = np.zeros(3)
    for i in range(n - 1, -1, -1):
        s = r[i]
        for j in range(i + 1, n):
            s -= M[i, j] * v[j]
        v[i] = s / M[i, i]
    return v


@jit
def bond_forces(x, y, th, nb, bi, bf, rho, phi, rz, kind, use_step_law, k, rest, Q, J, want_j):
    """Generalised force Q = (F_x, F_y, T) of the bonds on the sphere at q = (x, y, theta) and its Jacobian J
    (dQ/dq), with each bond's step law (BF_KEFF, BF_LEFF) when ``use_step_law`` (the pilus' linearisation), else
    the linker's (k, rest). Returns (max tension, sum of hazards)."""
    tmax = 0.0
    hsum = 0.0
    for s in range(nb):
        i = bi[s, BI_REC]
        px, py, pz, rx, ry = site_position(x, y, th, rho[i], phi[i], rz[i])
        dx = px - bf[s, BF_GX]
        dy = py
        dz = pz - bf[s, BF_GZ]
        ell = math.sqrt(dx * dx + dy * dy + dz * dz)
        kk = bf[s, BF_KEFF] if use_step_law else k
        ll = bf[s, BF_LEFF] if use_step_law else rest
        _, t, dt_dl = linker_energy_force(kind, kk, ll, ell)
        hsum += bf[s, BF_H]
        if abs(t) > tmax:
            tmax = abs(t)
        if ell <= 0.0:
            continue
        ux = dx / ell
        uy = dy / ell
        fx = -t * ux
        fy = -t * uy
        Q[0] += fx
        Q[1] += fy
        Q[2] += fx * ry - fy * rx
        if want_j:
            # K = dt/dl u u^T + (t / l)(I - u u^T) on the (x, y) block; G = [e_x, e_y, (ry, -rx)]
            kt = t / ell
            kxx = dt_dl * ux * ux + kt * (1.0 - ux * ux)
            kxy = dt_dl * ux * uy - kt * ux * uy
            kyy = dt_dl * uy * uy + kt * (1.0 - uy * uy)
            g0 = ry
            g1 = -rx
            kg0 = kxx * g0 + kxy * g1
            kg1 = kxy * g0 + kyy * g1
            J[0, 0] -= kxx
            J[0, 1] -= kxy
            J[1, 0] -= kxy
            J[1, 1] -= kyy
            J[0, 2] -= kg0
            J[2, 0] -= kg0
            J[1, 2] -= kg1
            J[2, 1] -= kg1
            J[2, 2] -= g0 * kg0 + g1 * kg1 + (fx * rx + fy * ry)
    return tmax, hsum


@jit
def repulsion(gap, f0, tau):
    """(F, dF/dd) of the Hammer-Apte repulsion F0 tau / (e^(tau d) - 1) at gap d > 0 (spec.Repulsion)."""
    x = tau * gap
    if x > 700.0:
        return 0.0, 0.0
    em = math.expm1(x)
    f = f0 * tau / em
    return f, -f * tau * (em + 1.0) / em


@jit
def helix_linearise(nb, bf, h, p_dl, p_dxab, p_kab0, p_fss, kbt, ks, rest, umax):
    """The pilus bonds' step law: T' = k_eff (l' - L_eff) from backward Euler on the uncoiling, u' = u + h v(T'),
    linearised about the tension at the step's start (kernel docstring; tethers.helix for v(T))."""
    for s in range(nb):
        u = bf[s, BF_U]
        t0 = max(bf[s, BF_T], 0.0)
        v0 = uncoil_speed(t0, p_kab0, p_fss, p_dl, p_dxab, kbt)
        dv = uncoil_speed_slope(t0, p_kab0, p_fss, p_dl, p_dxab, kbt)
        if u >= umax and v0 >= 0.0:
            bf[s, BF_KEFF] = ks
            bf[s, BF_LEFF] = rest + umax
        else:
            bf[s, BF_KEFF] = ks / (1.0 + ks * h * dv)
            bf[s, BF_LEFF] = rest + u + h * v0 - h * dv * t0


@jit
def helix_finish(ell, u, h, ks, rest, umax, p_dl, p_dxab, p_kab0, p_fss, kbt):
    """(u', T', ok): backward Euler on the uncoiling at the new length l': the root of
    u' - u - h v(k_s (l' - L - u')) = 0 (monotone in u'), clipped to [0, u_max]; a slack pilus (l' < L + u')
    rewinds at its zero-force speed."""
    slack_u = u + h * uncoil_speed(0.0, p_kab0, p_fss, p_dl, p_dxab, kbt)
    if slack_u < 0.0:
        slack_u = 0.0
    if ell - rest - slack_u <= 0.0:
        return slack_u, 0.0, True
    lo = 0.0
    hi = min(umax, ell - rest)
    if hi < lo:
        hi = lo

    def g(uu):
        return uu - u - h * uncoil_speed(max(ks * (ell - rest - uu), 0.0), p_kab0, p_fss, p_dl, p_dxab, kbt)

    if g(hi) <= 0.0:
        un = hi
    elif g(lo) >= 0.0:
        un = lo
    else:
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            if g(mid) > 0.0:
                hi = mid
            else:
                lo = mid
            if hi - lo <= 1e-15 * max(hi, 1e-12):
                break
        un = 0.5 * (lo + hi)
    return un, max(ks * (ell - rest - un), 0.0), True


@jit
def receptor_rate(i, x, y, th, P, I, rho, phi, rz, ulogk0, ua, ub, seed, tag, cnt, lig, lbound, bi, nb, tflags,
                  tmp, pick, u_pick):
    """Formation rate (1/s) of free site i at configuration (x, y, theta): the sum of k_on(l) over the free ligands
    within reach (continuum: the wall point straight below). With ``pick`` also returns the ligand drawn with
    probability proportional to its rate (u_pick uniform): (rate, tile x, tile z, index, ligand x, ligand z)."""
    px, py, pz, rx, ry = site_position(x, y, th, rho[i], phi[i], rz[i])
    reach = P[P_REACH]
    lmin = P[P_LMIN]
    if py > reach or py <= 0.0:
        return 0.0, 0, 0, -1, 0.0, 0.0
    kon = P[P_KON]
    kind = I[I_LINKER]
    k = P[P_LK]
    rest = P[P_LL]
    kbt = P[P_KBT]
    lk0 = P[P_LOGKOFF0]
    nrm = math.sqrt(rx * rx + ry * ry + pz * pz)
    if I[I_LIGANDS] == 2:  # continuum
        if nrm > 0.0 and ry > 0.0:
            return 0.0, 0, 0, -1, 0.0, 0.0
        r = kon * math.exp(log_formation_factor(py, kind, k, rest, lmin, kbt, ulogk0, ua, ub, lk0))
        return r, -(1 << 62), -(1 << 62), -1, px, pz
    lat = math.sqrt(max(reach * reach - py * py, 0.0))
    side = P[P_TSIDE]
    ix0 = floor_div(px - lat, side)
    ix1 = floor_div(px + lat, side)
    iz0 = floor_div(pz - lat, side)
    iz1 = floor_div(pz + lat, side)
    total = 0.0
    for ix in range(ix0, ix1 + 1):
        for iz in range(iz0, iz1 + 1):
            sx, sz = ensure_tile(ix, iz, seed, P[P_DENS], side, I[I_LIGANDS], I[I_PER], tag, cnt, lig, lbound, bi,
                                 nb, tflags, tmp)
            for j in range(cnt[sx, sz]):
                if lbound[sx, sz, j] != 0:
                    continue
                dx = px - lig[sx, sz, j, 0]
                dz = pz - lig[sx, sz, j, 1]
                ell = math.sqrt(dx * dx + py * py + dz * dz)
                if ell > reach or ell < lmin:
                    continue
                if nrm > 0.0 and -dx * rx - py * ry - dz * pz < 0.0:
                    continue  # the ligand must lie outside the cell, seen from the site: (g - p) . rel >= 0
                total += kon * math.exp(log_formation_factor(ell, kind, k, rest, lmin, kbt, ulogk0, ua, ub, lk0))
    if not pick or total <= 0.0:
        return total, 0, 0, -1, 0.0, 0.0
    target = u_pick * total
    acc = 0.0
    for ix in range(ix0, ix1 + 1):
        for iz in range(iz0, iz1 + 1):
            sx, sz = ensure_tile(ix, iz, seed, P[P_DENS], side, I[I_LIGANDS], I[I_PER], tag, cnt, lig, lbound, bi,
                                 nb, tflags, tmp)
            for j in range(cnt[sx, sz]):
                if lbound[sx, sz, j] != 0:
                    continue
                dx = px - lig[sx, sz, j, 0]
                dz = pz - lig[sx, sz, j, 1]
                ell = math.sqrt(dx * dx + py * py + dz * dz)
                if ell > reach or ell < lmin:
                    continue
                if nrm > 0.0 and -dx * rx - py * ry - dz * pz < 0.0:
                    continue
                acc += kon * math.exp(log_formation_factor(ell, kind, k, rest, lmin, kbt, ulogk0, ua, ub, lk0))
                if acc >= target:
                    return total, ix, iz, j, lig[sx, sz, j, 0], lig[sx, sz, j, 1]
    return total, 0, 0, -1, 0.0, 0.0


@jit
def site_subdivisions(i, x0, y0, t0, dx, dy, dth, P, I, rho, phi):
    """Pieces of a step over which the base-ligand distance of free site i, along its path in the step (the
    configuration linear in time from (x0, y0, t0) to (x0 + dx, y0 + dy, t0 + dth): the site moves on an arc), is
    within P_FTOL window widths of its linear interpolation between the pieces' ends: the interpolation error of a
    function f over a piece of length ds is at most max|f''| ds^2 / 8, and in the step's time fraction s,
    |l''| <= rho dth^2 for the height above the wall (the continuum's distance) and |l''| <= |p'|^2 / l + |p''| for the
    distance to a ligand (|p''| <= rho dth^2, |p'| at most its larger end value plus rho dth^2; l >= the window's
    lower end). At least 1."""
    r = rho[i]
    a0 = phi[i] - t0
    a1 = a0 - dth
    acc = r * dth * dth
    if I[I_LIGANDS] == 2:
        bound = acc
    else:
        vx0 = dx - r * math.cos(a0) * dth
        vy0 = dy - r * math.sin(a0) * dth
        vx1 = dx - r * math.cos(a1) * dth
        vy1 = dy - r * math.sin(a1) * dth
        v = math.sqrt(max(vx0 * vx0 + vy0 * vy0, vx1 * vx1 + vy1 * vy1)) + acc
        lref = max(P[P_LMIN], 0.5 * P[P_LL], P[P_WIN])
        bound = v * v / lref + acc
    tol = 8.0 * P[P_FTOL] * P[P_WIN]
    n = math.ceil(math.sqrt(bound / tol)) if bound > 0.0 else 1
    return max(int(min(n, 1e9)), 1)


@jit
def site_hazard(i, x0, y0, t0, dx, dy, dth, u, nsub, P, I, rho, phi, rz, ulogk0, ua, ub, seed, tag, cnt, lig,
                lbound, bi, nb, tflags, tmp, nodes):
    """Integrated formation hazard / k_on0 of free site i over the fraction [0, u] of a step, in units of the step
    (multiply by h k_on0): the path of the step (:func:`site_subdivisions`) cut into nsub equal pieces, the
    base-ligand distance of every free ligand linear over each piece, and over each piece the exact integral of the
    rate (:func:`~tetherflow.adhesion.kinetics.formation_segment`: erf differences). The line over a piece is its
    chord shifted by 2/3 of the distance's departure from the chord at the piece's middle (the mean departure of a
    parabola through the three points), which removes the first-order error of the chord in the hazard. The rate's
    cut-offs of :func:`receptor_rate` (the site's half of the cell facing the wall, the ligand outside the cell seen
    from the site) are taken at each piece's middle. ``nodes`` is a work array of at least nsub + 2 rows."""
    reach = P[P_REACH]
    lmin = P[P_LMIN]
    kind = I[I_LINKER]
    k = P[P_LK]
    rest = P[P_LL]
    kbt = P[P_KBT]
    lk0 = P[P_LOGKOFF0]
    pz = rz[i]
    nsub = min(nsub, nodes.shape[0] - 2)
    nn = 0
    ymin = math.inf
    xlo = math.inf
    xhi = -math.inf
    for q in range(nsub + 1):
        sq = q / nsub
        last = sq >= u
        if last:
            sq = u
        px, py, _, rx, ry = site_position(x0 + sq * dx, y0 + sq * dy, t0 + sq * dth, rho[i], phi[i], pz)
        nodes[nn, 0] = sq
        nodes[nn, 1] = px
        nodes[nn, 2] = py
        nodes[nn, 3] = rx
        nodes[nn, 4] = ry
        if nn > 0:  # the middle of the piece that ends here
            sm = 0.5 * (nodes[nn - 1, 0] + sq)
            pxm, pym, _, _, _ = site_position(x0 + sm * dx, y0 + sm * dy, t0 + sm * dth, rho[i], phi[i], pz)
            nodes[nn - 1, 7] = pxm
            nodes[nn - 1, 8] = pym
            ymin = min(ymin, pym)
        nn += 1
        ymin = min(ymin, py)
        xlo = min(xlo, px)
        xhi = max(xhi, px)
        if last:
            break
    if ymin > reach + P[P_WIN] or nn < 2:
        return 0.0
    total = 0.0
    if I[I_LIGANDS] == 2:  # continuum: the wall point straight below
        for q in range(nn - 1):
            ds = nodes[q + 1, 0] - nodes[q, 0]
            if ds <= 0.0:
                continue
            rym = 0.5 * (nodes[q, 4] + nodes[q + 1, 4])
            if rym > 0.0:
                continue
            ya = nodes[q, 2]
            yb = nodes[q + 1, 2]
            ym = nodes[q, 8]
            if min(ya, yb, ym) > reach or max(ya, yb) <= 0.0:
                continue
            cor = (ym - 0.5 * (ya + yb)) * (2.0 / 3.0)
            total += ds * formation_segment(ya - rest + cor, yb - rest + cor, kind, k, rest, lmin, kbt, ulogk0, ua,
                                            ub, lk0)
        return total
    nrm = math.sqrt(nodes[0, 3] ** 2 + nodes[0, 4] ** 2 + pz * pz)
    lat = math.sqrt(max(reach * reach - max(ymin - P[P_WIN], 0.0) ** 2, 0.0)) if ymin < reach else P[P_WIN]
    side = P[P_TSIDE]
    ix0 = floor_div(xlo - lat, side)
    ix1 = floor_div(xhi + lat, side)
    iz0 = floor_div(pz - lat, side)
    iz1 = floor_div(pz + lat, side)
    for ix in range(ix0, ix1 + 1):
        for iz in range(iz0, iz1 + 1):
            sx, sz = ensure_tile(ix, iz, seed, P[P_DENS], side, I[I_LIGANDS], I[I_PER], tag, cnt, lig, lbound, bi,
                                 nb, tflags, tmp)
            for j in range(cnt[sx, sz]):
                if lbound[sx, sz, j] != 0:
                    continue
                gx = lig[sx, sz, j, 0]
                dz = pz - lig[sx, sz, j, 1]
                if abs(dz) > reach:
                    continue
                lmn = math.inf
                lmx = 0.0
                for q in range(nn):
                    ddx = nodes[q, 1] - gx
                    ell = math.sqrt(ddx * ddx + nodes[q, 2] ** 2 + dz * dz)
                    nodes[q, 5] = ell
                    nodes[q, 6] = -ddx * nodes[q, 3] - nodes[q, 2] * nodes[q, 4] - dz * pz
                    lmn = min(lmn, ell)
                    lmx = max(lmx, ell)
                    if q < nn - 1:
                        ddm = nodes[q, 7] - gx
                        ellm = math.sqrt(ddm * ddm + nodes[q, 8] ** 2 + dz * dz)
                        nodes[q, 9] = ellm
                        lmn = min(lmn, ellm)
                if lmn > reach or lmx < lmin:
                    continue
                for q in range(nn - 1):
                    ds = nodes[q + 1, 0] - nodes[q, 0]
                    if ds <= 0.0:
                        continue
                    la = nodes[q, 5]
                    lb = nodes[q + 1, 5]
                    lm = nodes[q, 9]
                    if min(la, lb, lm) > reach or max(la, lb) < lmin:
                        continue
                    if nrm > 0.0 and nodes[q, 6] + nodes[q + 1, 6] < 0.0:
                        continue  # the ligand must lie outside the cell, seen from the site
                    cor = (lm - 0.5 * (la + lb)) * (2.0 / 3.0)
                    total += ds * formation_segment(la - rest + cor, lb - rest + cor, kind, k, rest, lmin, kbt,
                                                    ulogk0, ua, ub, lk0)
    return total


@jit
def mech_step(P, I, S, st, sv, h, order, nb, bi, bf, rho, phi, rz, hw, hrates, hz, hlast, hclock, hzeta,
              hcoef, hb, out, qp, th_rng, th):
    """One mechanical step of length h (kernel docstring). Writes out = (x', y', th', U', V', Om', lift, basset_x,
    basset_y, q_hist_x, q_hist_y, shear rate, move, free U / shear rate, and the state (x, y, theta) the forces
    were linearised about); returns False if the solve failed or the gap closed. With qp[0] > 0 the forces are
    linearised about (qp[1], qp[2], qp[3]) instead of the extrapolated state (a Newton iteration of the implicit
    step)."""
    a = P[P_A]
    mu = P[P_MU]
    t_new = S[S_T] + h
    ratio = h / S[S_HPREV] if S[S_HPREV] > 0.0 else 1.0
    a0, a1, a2 = _bdf(order, ratio)
    hoa = h / a0
    xn, yn, tn = S[S_X], S[S_Y], S[S_TH]
    xm, ym, tm = S[S_XM], S[S_YM], S[S_THM]
    un, vn, on = S[S_U], S[S_V], S[S_OM]
    um, vm, om = S[S_UM], S[S_VM], S[S_OMM]
    if order < 2:
        xp, yp, tp = xn, yn, tn
        ulift = un
    else:
        xp, yp, tp = xn + ratio * (xn - xm), yn + ratio * (yn - ym), tn + ratio * (tn - tm)
        ulift = un + ratio * (un - um)
    if qp[0] > 0.0:
        xp, yp, tp = qp[1], qp[2], qp[3]
    if not yp > a:
        yp = yn
    out[14] = xp
    out[15] = yp
    out[16] = tp
    xb = -(a1 * xn + a2 * xm) / a0
    yb = -(a1 * yn + a2 * ym) / a0
    tb = -(a1 * tn + a2 * tm) / a0
    sh = shear_at(t_new, st, sv)
    fac = np.zeros(7)
    resistance_3(yp / a, a, mu, fac, I[I_PAR], I[I_NORM], I[I_DEFN], I[I_DEFT])
    A = np.zeros((3, 3))
    b = np.zeros(3)
    A[0, 0] = fac[0]
    A[0, 2] = fac[1]
    A[2, 0] = fac[2]
    A[2, 2] = fac[3]
    A[1, 1] = fac[4]
    b[0] = fac[5] * sh
    b[2] = fac[6] * sh
    # external forces at the predicted state, linearised
    Q = np.zeros(3)
    J = np.zeros((3, 3))
    bond_forces(xp, yp, tp, nb, bi, bf, rho, phi, rz, I[I_LINKER], True, P[P_LK], P[P_LL], Q, J, True)
    if I[I_REP] != 0:
        fr, dfr = repulsion(yp - a, P[P_REP_F0], P[P_REP_TAU])
        Q[1] += fr
        J[1, 1] += dfr
    vol = 4.0 / 3.0 * math.pi * a * a * a
    if I[I_BUOY] != 0:
        Q[1] += (P[P_RHOF] - P[P_RHOS]) * vol * P[P_G]
    flift = 0.0
    if I[I_LIFT] != 0:
        flift = lift_force(P[P_RHOF], a, yp, sh, sh * yp - ulift)
        Q[1] += flift
    dq0 = xb - xp
    dq1 = yb - yp
    dq2 = tb - tp
    for r in range(3):
        b[r] += Q[r] + J[r, 0] * dq0 + J[r, 1] * dq1 + J[r, 2] * dq2
        for c in range(3):
            A[r, c] -= hoa * J[r, c]
    # inertia (m_eff on translation, 2 m a^2 / 5 on rotation)
    if I[I_INERTIA] != 0:
        m = P[P_RHOS] * vol
        mt = m + (0.5 * P[P_RHOF] * vol if I[I_ADDED] != 0 else 0.0)
        mr = 0.4 * m * a * a
        A[0, 0] += mt * a0 / h
        A[1, 1] += mt * a0 / h
        A[2, 2] += mr * a0 / h
        b[0] -= mt * (a1 * un + a2 * um) / h
        b[1] -= mt * (a1 * vn + a2 * vm) / h
        b[2] -= mr * (a1 * on + a2 * om) / h
    # Basset history force on the translation (physics.md §3.4), newest increment implicit
    cb = 0.0
    ha = 0.0
    if I[I_BASSET] != 0:
        if h != S[S_HPREP]:
            history_prepare(hrates, h, hcoef)
            S[S_HPREP] = h
        if order < 2:
            ha = history_affine_o1(hw, hcoef, hz, hlast, hclock, h, hb)
        else:
            ha = history_affine_o2(hw, hcoef, hz, hlast, hclock, hzeta, h, hb)
        kw = 1.0
        if I[I_BWALL] != 0:
            kp = k_perp_fast(yp / a)
            kw = kp * math.sqrt(kp)
        cb = kw * P[P_BPREF]
        A[0, 0] += cb * ha
        A[1, 1] += cb * ha
        b[0] += cb * hb[0]
        b[1] += cb * hb[1]
        if I[I_BINT] != 0:  # relative: q_x = S y' - U', y' = y_base + (h/a0) V'
            b[0] += cb * ha * sh * yb
            A[0, 1] -= cb * ha * sh * hoa
    # thermal motion (issue 22): the noise and drift displacement dq_th from q_n (adhesion.thermal), entering the
    # forces linearised at q' = q_base + h v' + dq_th
    tdx = 0.0
    tdy = 0.0
    tdt = 0.0
    if I[I_BROWN] != 0 and I[I_MOTION] != MOTION_FROZEN:
        facn = np.zeros(7)
        resistance_3(yn / a, a, mu, facn, I[I_PAR], I[I_NORM], I[I_DEFN], I[I_DEFT])
        norot = I[I_MOTION] == MOTION_NOROT
        tdx, tdy, tdt, tok = thermal_displacement(facn, yn, a, mu, P[P_KBT], h, I[I_NORM] if I[I_BROWN] == 1 else 0,
                                                  norot, th)
        if not tok:
            return False
        if norot:
            tdt = 0.0
        for r in range(3):
            b[r] += J[r, 0] * tdx + J[r, 1] * tdy + J[r, 2] * tdt
    # end thermal motion (issue 22)
    mo = I[I_MOTION]
    if mo == MOTION_FROZEN:
        v = np.zeros(3)
    elif mo == MOTION_NOROT:
        v = _solve3(A, b, 2)
        v[2] = 0.0
    else:
        # reorder to (x, theta, y) is not needed: a pivoted solve of the full system
        v = _solve3(A, b, 3)
    if mo == MOTION_FROZEN:
        xq, yq, tq = xn, yn, tn
    else:
        xq = xb + hoa * v[0]
        yq = yb + hoa * v[1]
        tq = tb + hoa * v[2]
        # thermal motion (issue 22)
        xq += tdx
        yq += tdy
        tq += tdt
        # end thermal motion (issue 22)
    if not (math.isfinite(xq) and math.isfinite(yq) and math.isfinite(tq) and math.isfinite(v[0] + v[1] + v[2])):
        return False
    if not yq > a:
        return False
    qx = (sh * yq - v[0]) if I[I_BINT] != 0 else -v[0]
    qy = -v[1]
    out[0] = xq
    out[1] = yq
    out[2] = tq
    out[3] = v[0]
    out[4] = v[1]
    out[5] = v[2]
    out[6] = flift
    out[7] = cb * (ha * qx + hb[0]) if I[I_BASSET] != 0 else 0.0
    out[8] = cb * (ha * qy + hb[1]) if I[I_BASSET] != 0 else 0.0
    out[9] = qx
    out[10] = qy
    out[11] = sh
    # how far a near-wall site moved relative to the wall: the slip of the lowest point, the normal motion and the
    # rotation times the half-width of the contact zone (the same measure as the step's velocity bound)
    out[12] = abs((xq - xn) - a * (tq - tn)) + abs(yq - yn) + P[P_CONTACT] * abs(tq - tn)
    # the free (force- and torque-free) sphere's U / gamma at the step's height under the run's own force model
    # (what the outcome rules compare with; with forces.parallel off it is free-space Stokes, U = gamma y): from the
    # same factors unless they carry the peer's torque defect
    if I[I_DEFT] == 0:
        out[13] = (fac[3] * fac[5] - fac[1] * fac[6]) / (fac[0] * fac[3] - fac[1] * fac[2])
    else:
        out[13] = free_velocity_per_shear(yp / a, a, mu, fac, I[I_PAR])
    return True


@jit
def accumulate(acc, h, x1, th1, y0, y1, sh0, sh1, nb, tmax, paused):
    """Add one step of length h to the running accumulators acc[ACC_NOW] (the ACC_COLUMNS): the bond number nb
    and the pause state hold over the step (events fire at its end), the height and shear rate by the trapezoid rule,
    the largest tension at the step's end; x1, th1 the position at its end."""
    r = ACC_NOW
    bound = 1.0 if nb > 0 else 0.0
    acc[r, A_BOUND] += h * bound
    acc[r, A_NB] += h * nb
    acc[r, A_NB2] += h * nb * nb
    acc[r, A_Y] += 0.5 * h * (y0 + y1)
    acc[r, A_SHEAR] += 0.5 * h * (sh0 + sh1)
    acc[r, A_XBOUND] += bound * (x1 - acc[r, A_X])
    acc[r, A_TENSION] += bound * h * tmax
    if paused:
        acc[r, A_PAUSED] += h
        if acc[r, A_PFLAG] == 0.0:
            acc[r, A_NPAUSE] += 1.0
    acc[r, A_PFLAG] = 1.0 if paused else 0.0
    acc[r, A_T] += h
    acc[r, A_X] = x1
    acc[r, A_TH] = th1


@jit
def snapshot(acc, row, old, w):
    """acc[row] = the running accumulators at the fraction w of the step just added (old: their values before it),
    linear within the step (a pause begun by the step is counted from its start)."""
    for c in range(N_A):
        acc[row, c] = acc[ACC_NOW, c] if w >= 1.0 else old[c] + w * (acc[ACC_NOW, c] - old[c])
    acc[row, A_NPAUSE] = acc[ACC_NOW, A_NPAUSE]
    acc[row, A_PFLAG] = acc[ACC_NOW, A_PFLAG]
    acc[row, A_TAKEN] = 1.0


@jit
def accumulate_samples(t, x, th, y, sh, nb, tmax, paused, t_settle, acc):
    """The accumulators (ACC_COLUMNS) of a sampled trajectory, each sample interval taken as one step with the
    bond number and pause state of its end sample (for results that do not carry the loop's own accumulators: made
    by hand, or read from files written before they were recorded). acc[ACC_NOW] holds the start on entry."""
    old = np.zeros(N_A)
    for i in range(1, t.shape[0]):
        for c in range(N_A):
            old[c] = acc[ACC_NOW, c]
        h = t[i] - t[i - 1]
        accumulate(acc, h, x[i], th[i], y[i - 1], y[i], sh[i - 1], sh[i], nb[i], tmax[i], paused[i])
        if acc[ACC_SETTLE, A_TAKEN] == 0.0 and t[i] >= t_settle * (1.0 - 1e-14):
            snapshot(acc, ACC_SETTLE, old, min(max((t_settle - t[i - 1]) / h, 0.0), 1.0) if h > 0.0 else 1.0)
        if nb[i] > 0 and acc[ACC_FIRST, A_TAKEN] == 0.0:
            snapshot(acc, ACC_FIRST, old, 1.0)
        if nb[i - 1] > 0 and nb[i] == 0:
            snapshot(acc, ACC_UNBOUND, old, 0.0)


@jit(nogil=True)
def run_chunk(P, I, S, st, sv, seed_arr, rng, rho, phi, rz, rorig, rbond, rH, rE, rrate, rstamp, cand, c0, c1,
              ulogk0, ua, ub, src, dst, log_k0, ta, tb_, cdf0, bi, bf, nb_arr, tag, cnt, lig, lbound, tflags, tmp,
              hw, hrates, hz, hlast, hclock, hzeta, hcoef, hb, rows, nrows_arr, ev, nev_arr, acc, th_rng, th):
    """Run the loop from the state S until the end, a full buffer or a failure; returns the status code (module
    constants ST_*). Arrays: receptors (rho, phi, z sorted by phi; original index, bond slot, formation hazard,
    threshold, cached rate and its stamp), candidate work arrays, the bond's rupture terms and the p0-weighted
    unbinding terms, the bonds (bi, bf, count), the ligand tile cache, the Basset history state, the output row and
    event buffers with their counts, the accumulators of the motion (ACC_COLUMNS)."""
    a = P[P_A]
    seed = seed_arr[0]
    nrec = rho.shape[0]
    n_states = I[I_NSTATES]
    kind = I[I_LINKER]
    k_link = P[P_LK]
    rest = P[P_LL]
    kbt = P[P_KBT]
    helix = kind == LINKER_HELIX
    form_on = I[I_FORM] != 0 and P[P_KON] > 0.0 and nrec > 0
    rupt_on = I[I_RUPT] != 0
    fixed = P[P_HFIX] > 0.0
    hmin = P[P_HMIN]
    dur = P[P_DUR]
    stop_y = P[P_STOPY]
    cap_rows = rows.shape[0]
    cap_ev = ev.shape[0]
    ms = np.zeros(17)
    ms_try = np.zeros(17)
    qp = np.zeros(4)
    Qn = np.zeros(3)
    Jn = np.zeros((3, 3))
    nsub_cap = D.FORMATION_MAX_PIECES
    nodes = np.zeros((nsub_cap + 2, 10))
    ftol_log = D.MAX_BOND_LOG_RATE_CHANGE
    newton_tol = D.NEWTON_FORCE_TOL
    qnew = np.zeros(2)
    Qd = np.zeros(3)
    Jd = np.zeros((3, 3))
    acc_old = np.zeros(N_A)
    reach_base = P[P_REACH]
    while True:
        t = S[S_T]
        if t >= dur * (1.0 - 1e-14):
            return ST_DONE
        if nrows_arr[0] + 4 >= cap_rows or nev_arr[0] + 4 + nb_arr[0] >= cap_ev:
            return ST_BUFFER
        if S[S_NSTEP] >= P[P_MAXSTEPS]:
            return ST_STEPLIMIT
        nb = nb_arr[0]
        h = P[P_HFIX] if fixed else S[S_HNEXT]
        if t + h > dur:
            h = dur - t
        # a step writes a row for every sample time it crosses: keep it within the room left in the row buffer
        room = cap_rows - nrows_arr[0] - 3
        if h > room * P[P_SAMPLE]:
            if nrows_arr[0] > 0:
                return ST_BUFFER
            h = max(room, 1) * P[P_SAMPLE]
        h_nominal = h
        forced_kind = 0
        forced_idx = -1
        n_trunc = 0
        n_stop = 0
        ncand = 0
        n_newton = 0
        qp[0] = 0.0
        accepted = False
        nsub_max = 0
        rate_change = 0.0
        for _attempt in range(200):
            order = 2 if (I[I_SCHEME] == 1 and S[S_SINCE] >= 1.0) else 1
            if helix:
                helix_linearise(nb, bf, h, P[P_DL], P[P_DXAB], P[P_KAB0], P[P_FSS], kbt, k_link, rest, P[P_UMAX])
            else:
                for s in range(nb):
                    bf[s, BF_KEFF] = k_link
                    bf[s, BF_LEFF] = rest
            # thermal motion (issue 22): this attempt's Wiener increments (refined by the Brownian bridge if h shrank)
            if I[I_BROWN] != 0:
                thermal_sync(th, th_rng, h)
            # end thermal motion (issue 22)
            ok = mech_step(P, I, S, st, sv, h, order, nb, bi, bf, rho, phi, rz, hw, hrates, hz, hlast,
                           hclock, hzeta, hcoef, hb, ms_try, qp, th_rng, th)
            if not ok:
                S[S_NREJ] += 1.0
                if h <= hmin * 1.000001:
                    # test why: a gap that closes, or numbers that are not finite
                    return ST_GAP if math.isfinite(ms_try[0]) else ST_NONFINITE
                h = max(hmin, h * D.STEP_SHRINK)
                forced_kind = 0
                qp[0] = 0.0
                n_newton = 0
                continue
            # the implicit step's bond forces were linearised about the predicted state: where they differ at the
            # new state from that linearisation by more than NEWTON_FORCE_TOL of the largest tension (a slack bond
            # that went taut, a lever arm that turned), linearise again about the new state (Newton's method on the
            # implicit step) until they agree; if that does not converge, a smaller step
            if nb > 0 and I[I_MOTION] != MOTION_FROZEN:
                for c in range(3):
                    Qn[c] = 0.0
                    Qd[c] = 0.0
                    for c2 in range(3):
                        Jn[c, c2] = 0.0
                bond_forces(ms_try[14], ms_try[15], ms_try[16], nb, bi, bf, rho, phi, rz, kind, True, k_link, rest,
                            Qn, Jn, True)
                tnew, _ = bond_forces(ms_try[0], ms_try[1], ms_try[2], nb, bi, bf, rho, phi, rz, kind, True, k_link,
                                      rest, Qd, Jd, False)
                d0 = ms_try[0] - ms_try[14]
                d1 = ms_try[1] - ms_try[15]
                d2 = ms_try[2] - ms_try[16]
                mis = 0.0
                for c in range(3):
                    lin = Qn[c] + Jn[c, 0] * d0 + Jn[c, 1] * d1 + Jn[c, 2] * d2
                    mis = max(mis, abs(Qd[c] - lin) / (a if c == 2 else 1.0))
                if mis > newton_tol * tnew + 1e-18:
                    if n_newton < D.NEWTON_MAX_ITER:
                        n_newton += 1
                        S[S_NNEWTON] += 1.0
                        qp[0] = 1.0
                        qp[1] = ms_try[0]
                        qp[2] = ms_try[1]
                        qp[3] = ms_try[2]
                        continue
                    if (not fixed) and h > hmin * 1.000001:
                        S[S_NREJ] += 1.0
                        h = max(hmin, h * 0.5)
                        forced_kind = 0
                        qp[0] = 0.0
                        n_newton = 0
                        continue
            move = ms_try[12]
            if (not fixed) and move > 2.0 * P[P_MOVE] and h > hmin * 1.000001 and forced_kind == 0:
                S[S_NREJ] += 1.0
                h = max(hmin, h * max(0.2, 0.9 * P[P_MOVE] / move))
                qp[0] = 0.0
                n_newton = 0
                continue
            if stop_y > 0.0 and ms_try[1] < stop_y and n_stop < 6 and S[S_Y] > stop_y:
                fr = (S[S_Y] - stop_y) / (S[S_Y] - ms_try[1])
                if abs(ms_try[1] - stop_y) > 1e-9 * a and fr < 1.0:
                    h = max(hmin, h * fr)
                    n_stop += 1
                    qp[0] = 0.0
                    n_newton = 0
                    continue
            # --- kinetics over this step ------------------------------------------------------------------------
            xq, yq, tq = ms_try[0], ms_try[1], ms_try[2]
            earliest = 2.0
            who_kind = 0
            who = -1
            rate_change = 0.0
            for s in range(nb):
                i = bi[s, BI_REC]
                px, py, pz, rx, ry = site_position(xq, yq, tq, rho[i], phi[i], rz[i])
                dx = px - bf[s, BF_GX]
                dz = pz - bf[s, BF_GZ]
                ell = math.sqrt(dx * dx + py * py + dz * dz)
                if helix:
                    u1, t1, okh = helix_finish(ell, bf[s, BF_U], h, k_link, rest, P[P_UMAX], P[P_DL], P[P_DXAB],
                                               P[P_KAB0], P[P_FSS], kbt)
                    if not okh:
                        S[S_PILUSFAIL] += 1.0
                else:
                    u1 = 0.0
                    _, t1, _ = linker_energy_force(kind, k_link, rest, ell)
                f1 = bond_force_magnitude(kind, t1)
                bf[s, BF_F1] = f1
                bf[s, BF_T1] = t1
                bf[s, BF_U1] = u1
                dh = exit_hazard(bi[s, BI_STATE], bf[s, BF_F], f1, h, src, log_k0, ta, tb_)
                bf[s, BF_DH] = dh
                f0 = bf[s, BF_F]
                for j in range(src.shape[0]):
                    if src[j] == bi[s, BI_STATE]:
                        rate_change = max(rate_change, abs(ta[j] * (f1 - f0) + tb_[j] * (f1 * f1 - f0 * f0)))
                if rupt_on and bf[s, BF_H] + dh >= bf[s, BF_E]:
                    need = bf[s, BF_E] - bf[s, BF_H]
                    u = exit_crossing(bi[s, BI_STATE], bf[s, BF_F], f1, h, need, src, log_k0, ta, tb_) if need > 0 \
                        else 0.0
                    if u < earliest:
                        earliest = u
                        who_kind = 1
                        who = s
            # the bonds' rupture hazards take their force linear over the step: a step over which a bond's rate
            # changes by more than e^MAX_BOND_LOG_RATE_CHANGE (a bond loaded at its formation) is made smaller
            if (not fixed) and rupt_on and rate_change > ftol_log and h > hmin * 1.000001 and forced_kind == 0:
                S[S_NREJ] += 1.0
                h = max(hmin, h * max(0.2, 0.9 * ftol_log / rate_change))
                qp[0] = 0.0
                n_newton = 0
                continue
            nsub_max = 0
            too_fine = False
            if form_on:
                x0 = S[S_X]
                y0 = S[S_Y]
                t0 = S[S_TH]
                ddx = xq - x0
                ddy = yq - y0
                ddt = tq - t0
                margin = abs(ddx) + abs(ddy) + P[P_RHOMAX] * abs(ddt) + 1e-12
                ncand = candidate_window(tq, yq, reach_base + margin, P[P_RHOMAX], phi, cand)
                S[S_NCAND] += ncand
                for m in range(ncand):
                    i = cand[m]
                    c0[m] = 0.0
                    if rbond[i] >= 0:
                        continue
                    # out of reach over the whole step: the height above the wall dips below its chord by at most
                    # rho dth^2 / 8 (the bound of site_subdivisions)
                    ang = phi[i] - t0
                    hy0 = y0 - rho[i] * math.cos(ang)
                    hy1 = yq - rho[i] * math.cos(ang - ddt)
                    if min(hy0, hy1) - 0.125 * rho[i] * ddt * ddt - P[P_WIN] > reach_base:
                        continue
                    nsub = site_subdivisions(i, x0, y0, t0, ddx, ddy, ddt, P, I, rho, phi)
                    if nsub > nsub_cap:
                        if (not fixed) and h > hmin * 1.000001 and forced_kind == 0:
                            too_fine = True
                            nsub_max = max(nsub_max, nsub)
                            break
                        nsub = nsub_cap
                    nsub_max = max(nsub_max, nsub)
                    S[S_NRATE] += nsub
                    dH = h * P[P_KON] * site_hazard(i, x0, y0, t0, ddx, ddy, ddt, 1.0, nsub, P, I, rho, phi, rz,
                                                    ulogk0, ua, ub, seed, tag, cnt, lig, lbound, bi, nb, tflags, tmp,
                                                    nodes)
                    c0[m] = dH
                    c1[m] = nsub
                    if rH[i] + dH >= rE[i]:
                        # the event time: the fraction u of the step at which the integrated hazard reaches the
                        # threshold (bisection on the exact partial integral, 40 halvings)
                        need = rE[i] - rH[i]
                        lo = 0.0
                        hi = 1.0
                        if need > 0.0:
                            for _ in range(40):
                                mid = 0.5 * (lo + hi)
                                part = h * P[P_KON] * site_hazard(i, x0, y0, t0, ddx, ddy, ddt, mid, nsub, P, I, rho,
                                                                  phi, rz, ulogk0, ua, ub, seed, tag, cnt, lig, lbound,
                                                                  bi, nb, tflags, tmp, nodes)
                                if part >= need:
                                    hi = mid
                                else:
                                    lo = mid
                        u = hi if need > 0.0 else 0.0
                        if u < earliest:
                            earliest = u
                            who_kind = 2
                            who = i
            if too_fine:
                S[S_NREJ] += 1.0
                h = max(hmin, h * max(0.2, 0.9 * nsub_cap / nsub_max))
                qp[0] = 0.0
                n_newton = 0
                continue
            if tflags[0] != 0:
                S[S_TILEOVER] = 1.0
                return ST_TILES
            if who_kind != 0 and earliest < 1.0 - 1e-9 and earliest * h > hmin and n_trunc < 3:
                h = earliest * h
                forced_kind = who_kind
                forced_idx = who
                n_trunc += 1
                S[S_NTRUNC] += 1.0
                qp[0] = 0.0
                n_newton = 0
                continue
            if who_kind != 0 and forced_kind == 0:
                forced_kind = who_kind
                forced_idx = who
            accepted = True
            break
        if not accepted:
            return ST_NONFINITE
        # --- accept: rows, history, hazards, state -----------------------------------------------------------------
        th[THERMAL_T_H] = 0.0  # thermal motion (issue 22): the step's Wiener increments are used up
        for c in range(17):
            ms[c] = ms_try[c]
        if nsub_max > S[S_NSUBMAX]:
            S[S_NSUBMAX] = nsub_max
        xq, yq, tq = ms[0], ms[1], ms[2]
        t_new = t + h
        # recorded rows: samples in (t, t_new], positions interpolated, velocities of the step
        for c in range(3):
            Qd[c] = 0.0
        tmax, hsum = bond_forces(xq, yq, tq, nb, bi, bf, rho, phi, rz, kind, True, k_link, rest, Qd, Jd, False)
        while True:
            ts = P[P_T0] + S[S_NEXTSAMPLE] * P[P_SAMPLE]
            if ts > t_new * (1.0 + 1e-14) or nrows_arr[0] >= cap_rows or ts > dur * (1.0 + 1e-12):
                break
            w = (ts - t) / h if h > 0.0 else 1.0
            if w < 0.0:
                w = 0.0
            r = nrows_arr[0]
            rows[r, 0] = ts
            rows[r, 1] = S[S_X] + w * (xq - S[S_X])
            rows[r, 2] = S[S_Y] + w * (yq - S[S_Y])
            rows[r, 3] = S[S_TH] + w * (tq - S[S_TH])
            rows[r, 4] = S[S_U] + w * (ms[3] - S[S_U])
            rows[r, 5] = S[S_V] + w * (ms[4] - S[S_V])
            rows[r, 6] = S[S_OM] + w * (ms[5] - S[S_OM])
            rows[r, 7] = nb
            rows[r, 8] = rows[r, 2] - a
            rows[r, 9] = Qd[0]
            rows[r, 10] = Qd[1]
            rows[r, 11] = Qd[2]
            rows[r, 12] = tmax
            rows[r, 13] = ms[11]
            rows[r, 14] = 0.0
            for s in range(nb):
                rows[r, 14] += bf[s, BF_H] + w * bf[s, BF_DH]
            rows[r, 15] = ms[6]
            rows[r, 16] = ms[7]
            nrows_arr[0] += 1
            S[S_NEXTSAMPLE] += 1.0
        # accumulators of the motion over this step (what the summary is made of), and the settle-time snapshot
        for c in range(N_A):
            acc_old[c] = acc[ACC_NOW, c]
        accumulate(acc, h, xq, tq, S[S_Y], yq, S[S_SHLAST], ms[11], nb, tmax,
                   ms[3] < P[P_PAUSEF] * abs(ms[13] * ms[11]))
        S[S_SHLAST] = ms[11]
        if acc[ACC_NOW, A_PFLAG] != acc_old[A_PFLAG]:
            e = nev_arr[0]
            ev[e, 0] = EV_PAUSE if acc[ACC_NOW, A_PFLAG] != 0.0 else EV_RESUME
            ev[e, 1] = t
            ev[e, 2] = -1.0
            ev[e, 3] = -1.0
            ev[e, 4] = 0.0
            ev[e, 5] = 0.0
            ev[e, 6] = S[S_X]
            ev[e, 7] = 0.0
            ev[e, 8] = -1.0
            nev_arr[0] += 1
        if acc[ACC_SETTLE, A_TAKEN] == 0.0 and t_new >= P[P_TSETTLE] * (1.0 - 1e-14):
            snapshot(acc, ACC_SETTLE, acc_old, min(max((P[P_TSETTLE] - t) / h, 0.0), 1.0))
        nb_step = nb
        if I[I_BASSET] != 0:
            qnew[0] = ms[9]
            qnew[1] = ms[10]
            order = 2 if (I[I_SCHEME] == 1 and S[S_SINCE] >= 1.0) else 1
            if order < 2:
                history_advance_o1(hcoef, hz, hlast, hclock, h, qnew)
            else:
                history_advance_o2(hcoef, hz, hlast, hclock, hzeta, h, qnew)
        for s in range(nb):
            bf[s, BF_H] += bf[s, BF_DH]
            bf[s, BF_F] = bf[s, BF_F1]
            bf[s, BF_T] = bf[s, BF_T1]
            bf[s, BF_U] = bf[s, BF_U1]
            if bf[s, BF_F1] > bf[s, BF_FMAX]:
                bf[s, BF_FMAX] = bf[s, BF_F1]
        if form_on:
            ep = S[S_EPOCH] + 1.0
            for m in range(ncand):
                i = cand[m]
                if rbond[i] < 0:
                    rH[i] += c0[m]
            S[S_EPOCH] = ep
        S[S_XM], S[S_YM], S[S_THM] = S[S_X], S[S_Y], S[S_TH]
        S[S_UM], S[S_VM], S[S_OMM] = S[S_U], S[S_V], S[S_OM]
        S[S_X], S[S_Y], S[S_TH] = xq, yq, tq
        S[S_U], S[S_V], S[S_OM] = ms[3], ms[4], ms[5]
        S[S_HPREV] = h
        S[S_T] = t_new
        S[S_NSTEP] += 1.0
        S[S_SINCE] += 1.0
        gap = yq - a
        if gap < S[S_MINGAP]:
            S[S_MINGAP] = gap
        wx = ms[11] * yq - ms[3]
        re = P[P_RHOF] * math.sqrt(wx * wx + ms[4] * ms[4]) * 2.0 * a / P[P_MU]
        if re > S[S_MAXRE]:
            S[S_MAXRE] = re
        if I[I_LIFT] != 0:
            nu = P[P_MU] / P[P_RHOF]
            scale = math.sqrt(nu / ms[11]) if ms[11] > 0.0 else math.inf
            wabs = math.sqrt(wx * wx + ms[4] * ms[4])
            if wabs > 0.0:
                scale = min(scale, nu / wabs)
            if yq / scale > S[S_MAXLIFT]:
                S[S_MAXLIFT] = yq / scale
        if ms[12] > S[S_MAXMOVE]:
            S[S_MAXMOVE] = ms[12]
        # a run that has left a model's range grossly is invalid whatever follows: stop stepping now
        if S[S_MAXRE] > C.REYNOLDS_INVALID:
            return ST_REYNOLDS
        if I[I_LIFT] != 0 and S[S_MAXLIFT] > C.LIFT_INVALID_RATIO:
            return ST_LIFT
        if S[S_MINGAP] < D.GAP_INVALID_M:
            return ST_THINGAP
        # --- events ---------------------------------------------------------------------------------------------
        fired = False
        s = 0
        while s < nb_arr[0]:
            nb = nb_arr[0]
            cross = rupt_on and bf[s, BF_H] >= bf[s, BF_E]
            if forced_kind == 1 and forced_idx == s:
                cross = rupt_on
                forced_kind = -1
            if not cross:
                s += 1
                continue
            fired = True
            st_old = bi[s, BI_STATE]
            dest = choose_exit(st_old, bf[s, BF_F], rng_uniform(rng), src, dst, log_k0, ta, tb_)
            i = bi[s, BI_REC]
            e = nev_arr[0]
            ev[e, 1] = t_new
            ev[e, 2] = bi[s, BI_SERIAL]
            ev[e, 3] = rorig[i]
            ev[e, 4] = bf[s, BF_GX]
            ev[e, 5] = bf[s, BF_GZ]
            ev[e, 6] = xq
            ev[e, 7] = bf[s, BF_F]
            if dest < n_states:
                ev[e, 0] = EV_SWITCH
                ev[e, 8] = dest
                nev_arr[0] += 1
                bi[s, BI_STATE] = dest
                bf[s, BF_H] = 0.0
                bf[s, BF_E] = rng_exponential(rng)
                S[S_NSWITCH] += 1.0
                s += 1
                continue
            ev[e, 0] = EV_RUPT
            ev[e, 8] = -1.0
            nev_arr[0] += 1
            S[S_NRUPT] += 1.0
            # free the ligand and the receptor
            if bi[s, BI_K] >= 0:
                ns = tag.shape[0]
                sx = bi[s, BI_TX] % ns
                sz = bi[s, BI_TZ] % ns
                if tag[sx, sz, 0] == bi[s, BI_TX] and tag[sx, sz, 1] == bi[s, BI_TZ]:
                    lbound[sx, sz, bi[s, BI_K]] = 0
            rbond[i] = -1
            rH[i] = 0.0
            rE[i] = rng_exponential(rng)
            last = nb - 1
            if s != last:
                for c in range(N_BI):
                    bi[s, c] = bi[last, c]
                for c in range(N_BF):
                    bf[s, c] = bf[last, c]
                rbond[bi[s, BI_REC]] = s
                if forced_kind == 1 and forced_idx == last:
                    forced_idx = s
            nb_arr[0] = last
        if form_on:
            for m in range(ncand):
                i = cand[m]
                if rbond[i] >= 0:
                    continue
                cross = rH[i] >= rE[i]
                if forced_kind == 2 and forced_idx == i:
                    cross = True
                    forced_kind = -1
                if not cross:
                    continue
                nb = nb_arr[0]
                if nb >= bi.shape[0]:
                    return ST_BONDCAP
                tot, tx, tz, kj, gx, gz = receptor_rate(i, xq, yq, tq, P, I, rho, phi, rz, ulogk0, ua, ub, seed, tag,
                                                        cnt, lig, lbound, bi, nb, tflags, tmp, True,
                                                        rng_uniform(rng))
                if tot <= 0.0 or (kj < 0 and I[I_LIGANDS] != 2):
                    rH[i] = 0.0
                    rE[i] = rng_exponential(rng)
                    continue
                fired = True
                s = nb
                bi[s, BI_REC] = i
                bi[s, BI_TX] = tx
                bi[s, BI_TZ] = tz
                bi[s, BI_K] = kj
                bi[s, BI_SERIAL] = int(S[S_SERIAL])
                S[S_SERIAL] += 1.0
                bi[s, BI_STATE] = initial_state(cdf0, rng_uniform(rng))
                bf[s, BF_GX] = gx
                bf[s, BF_GZ] = gz
                bf[s, BF_H] = 0.0
                bf[s, BF_E] = rng_exponential(rng)
                px, py, pz, rx, ry = site_position(xq, yq, tq, rho[i], phi[i], rz[i])
                ell = math.sqrt((px - gx) ** 2 + py * py + (pz - gz) ** 2)
                _, t0, _ = linker_energy_force(kind, k_link, rest, ell)
                bf[s, BF_T] = t0
                bf[s, BF_F] = bond_force_magnitude(kind, t0)
                bf[s, BF_TFORM] = t_new
                bf[s, BF_U] = 0.0
                bf[s, BF_FMAX] = bf[s, BF_F]
                if kj >= 0:
                    ns = tag.shape[0]
                    lbound[tx % ns, tz % ns, kj] = 1
                rbond[i] = s
                nb_arr[0] = nb + 1
                S[S_EVERBOUND] = 1.0
                S[S_NFORM] += 1.0
                e = nev_arr[0]
                ev[e, 0] = EV_FORM
                ev[e, 1] = t_new
                ev[e, 2] = bi[s, BI_SERIAL]
                ev[e, 3] = rorig[i]
                ev[e, 4] = gx
                ev[e, 5] = gz
                ev[e, 6] = xq
                ev[e, 7] = bf[s, BF_F]
                ev[e, 8] = bi[s, BI_STATE]
                nev_arr[0] += 1
                if nev_arr[0] + 4 >= cap_ev:
                    break
        if fired:
            S[S_SINCE] = 0.0
            S[S_EPOCH] += 1.0
        nb_end = nb_arr[0]
        if nb_end > S[S_MAXNB]:
            S[S_MAXNB] = nb_end
        if nb_end > 0 and acc[ACC_FIRST, A_TAKEN] == 0.0:
            snapshot(acc, ACC_FIRST, acc_old, 1.0)
        if nb_step > 0 and nb_end == 0:
            snapshot(acc, ACC_UNBOUND, acc_old, 1.0)
        # --- stop tests and the next step ------------------------------------------------------------------------
        if stop_y > 0.0 and yq <= stop_y * (1.0 + 1e-9):
            return ST_HEIGHT
        if I[I_STOPUNB] != 0 and S[S_EVERBOUND] != 0.0 and nb_arr[0] == 0:
            return ST_UNBOUND
        if not fixed:
            vmax = abs(ms[3] - a * ms[5]) + abs(ms[4]) + abs(ms[5]) * P[P_CONTACT]
            hn = min(P[P_HMAX], D.STEP_GROWTH * max(h, h_nominal if forced_kind != 0 else h))
            if vmax > 0.0:
                hn = min(hn, P[P_MOVE] / vmax)
            if abs(ms[4]) > 0.0 and gap > 0.0:
                hn = min(hn, D.MAX_GAP_CHANGE * gap / abs(ms[4]))
            if nsub_max > 0:  # the pieces of the formation integrals grow with the step (site_subdivisions)
                hn = min(hn, h * 0.8 * nsub_cap / nsub_max)
            if rate_change > 0.0:
                hn = min(hn, h * ftol_log / rate_change)
            if fired:
                # after a bond event the cell relaxes onto its new bonds over drag / (their stiffness): the next
                # step starts at that relaxation time (Stokes drag 6 pi mu a, the least) and grows from there
                tau = 6.0 * math.pi * P[P_MU] * a / (k_link * max(nb_arr[0], 1))
                hn = min(hn, D.EVENT_RESTART_RELAXATIONS * tau)
            # thermal motion (issue 22): the rms noise displacement of the next step within a tenth of the gap and
            # half the move limit (adhesion.thermal.step_bound)
            if I[I_BROWN] != 0:
                facb = np.zeros(7)
                resistance_3(yq / a, a, P[P_MU], facb, I[I_PAR], I[I_NORM], I[I_DEFN], I[I_DEFT])
                hn = min(hn, thermal_step_bound(facb, gap, a, kbt, P[P_MOVE], P[P_CONTACT],
                                                I[I_MOTION] == MOTION_NOROT))
            # end thermal motion (issue 22)
            S[S_HNEXT] = max(hn, hmin)
