"""The chunk loop of the many-bond dynamics: the accumulators of the motion and their snapshots, and
:func:`run_chunk`, which steps the sphere (:func:`tetherflow.adhesion.mechanics.mech_step`), integrates the
bonds' and the free sites' hazards over each step (:mod:`tetherflow.adhesion.hazards`) and fires the events.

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
from ..hydro.expsum import history_advance_o1, history_advance_o2
from . import defaults as D
from . import layout as L
from .geometry import candidate_window, site_position
from .hazards import receptor_rate, site_hazard, site_subdivisions

# end thermal motion (issue 22)
from .hydro import resistance_3
from .kinetics import (
    LINKER_HELIX,
    bond_force_magnitude,
    choose_exit,
    exit_crossing,
    exit_hazard,
    initial_state,
    linker_energy_force,
    rng_exponential,
    rng_uniform,
)
from .mechanics import bond_forces, helix_finish, helix_linearise, mech_step

# thermal motion (issue 22)
from .thermal import T_H as THERMAL_T_H
from .thermal import step_bound as thermal_step_bound
from .thermal import sync as thermal_sync


@jit
def accumulate(acc, h, x1, th1, y0, y1, sh0, sh1, nb, tmax, paused):
    """Add one step of length h to the running accumulators acc[ACC_NOW] (the ACC_COLUMNS): the bond number nb
    and the pause state hold over the step (events fire at its end), the height and shear rate by the trapezoid rule,
    the largest tension at the step's end; x1, th1 the position at its end."""
    r = L.ACC_NOW
    bound = 1.0 if nb > 0 else 0.0
    acc[r, L.A_BOUND] += h * bound
    acc[r, L.A_NB] += h * nb
    acc[r, L.A_NB2] += h * nb * nb
    acc[r, L.A_Y] += 0.5 * h * (y0 + y1)
    acc[r, L.A_SHEAR] += 0.5 * h * (sh0 + sh1)
    acc[r, L.A_XBOUND] += bound * (x1 - acc[r, L.A_X])
    acc[r, L.A_TENSION] += bound * h * tmax
    if paused:
        acc[r, L.A_PAUSED] += h
        if acc[r, L.A_PFLAG] == 0.0:
            acc[r, L.A_NPAUSE] += 1.0
    acc[r, L.A_PFLAG] = 1.0 if paused else 0.0
    acc[r, L.A_T] += h
    acc[r, L.A_X] = x1
    acc[r, L.A_TH] = th1


@jit
def snapshot(acc, row, old, w):
    """acc[row] = the running accumulators at the fraction w of the step just added (old: their values before it),
    linear within the step (a pause begun by the step is counted from its start)."""
    for c in range(L.N_A):
        acc[row, c] = acc[L.ACC_NOW, c] if w >= 1.0 else old[c] + w * (acc[L.ACC_NOW, c] - old[c])
    acc[row, L.A_NPAUSE] = acc[L.ACC_NOW, L.A_NPAUSE]
    acc[row, L.A_PFLAG] = acc[L.ACC_NOW, L.A_PFLAG]
    acc[row, L.A_TAKEN] = 1.0


@jit
def accumulate_samples(t, x, th, y, sh, nb, tmax, paused, t_settle, acc):
    """The accumulators (ACC_COLUMNS) of a sampled trajectory, each sample interval taken as one step with the
    bond number and pause state of its end sample (for results that do not carry the loop's own accumulators: made
    by hand, or read from files written before they were recorded). acc[ACC_NOW] holds the start on entry."""
    old = np.zeros(L.N_A)
    for i in range(1, t.shape[0]):
        for c in range(L.N_A):
            old[c] = acc[L.ACC_NOW, c]
        h = t[i] - t[i - 1]
        accumulate(acc, h, x[i], th[i], y[i - 1], y[i], sh[i - 1], sh[i], nb[i], tmax[i], paused[i])
        if acc[L.ACC_SETTLE, L.A_TAKEN] == 0.0 and t[i] >= t_settle * (1.0 - 1e-14):
            snapshot(acc, L.ACC_SETTLE, old, min(max((t_settle - t[i - 1]) / h, 0.0), 1.0) if h > 0.0 else 1.0)
        if nb[i] > 0 and acc[L.ACC_FIRST, L.A_TAKEN] == 0.0:
            snapshot(acc, L.ACC_FIRST, old, 1.0)
        if nb[i - 1] > 0 and nb[i] == 0:
            snapshot(acc, L.ACC_UNBOUND, old, 0.0)


@jit(nogil=True)
def run_chunk(P, I, S, st, sv, seed_arr, rng, rho, phi, rz, rorig, rbond, rH, rE, rrate, rstamp, cand, c0, c1,
              ulogk0, ua, ub, src, dst, log_k0, ta, tb_, cdf0, bi, bf, nb_arr, tag, cnt, lig, lbound, tflags, tmp,
              hw, hrates, hz, hlast, hclock, hzeta, hcoef, hb, rows, nrows_arr, ev, nev_arr, acc, th_rng, th):
    """Run the loop from the state S until the end, a full buffer or a failure; returns the status code (module
    constants ST_*). Arrays: receptors (rho, phi, z sorted by phi; original index, bond slot, formation hazard,
    threshold, cached rate and its stamp), candidate work arrays, the bond's rupture terms and the p0-weighted
    unbinding terms, the bonds (bi, bf, count), the ligand tile cache, the Basset history state, the output row and
    event buffers with their counts, the accumulators of the motion (ACC_COLUMNS)."""
    a = P[L.P_A]
    seed = seed_arr[0]
    nrec = rho.shape[0]
    n_states = I[L.I_NSTATES]
    kind = I[L.I_LINKER]
    k_link = P[L.P_LK]
    rest = P[L.P_LL]
    kbt = P[L.P_KBT]
    helix = kind == LINKER_HELIX
    form_on = I[L.I_FORM] != 0 and P[L.P_KON] > 0.0 and nrec > 0
    rupt_on = I[L.I_RUPT] != 0
    fixed = P[L.P_HFIX] > 0.0
    hmin = P[L.P_HMIN]
    dur = P[L.P_DUR]
    stop_y = P[L.P_STOPY]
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
    acc_old = np.zeros(L.N_A)
    reach_base = P[L.P_REACH]
    while True:
        t = S[L.S_T]
        if t >= dur * (1.0 - 1e-14):
            return L.ST_DONE
        if nrows_arr[0] + 4 >= cap_rows or nev_arr[0] + 4 + nb_arr[0] >= cap_ev:
            return L.ST_BUFFER
        if S[L.S_NSTEP] >= P[L.P_MAXSTEPS]:
            return L.ST_STEPLIMIT
        nb = nb_arr[0]
        h = P[L.P_HFIX] if fixed else S[L.S_HNEXT]
        if t + h > dur:
            h = dur - t
        # a step writes a row for every sample time it crosses: keep it within the room left in the row buffer
        room = cap_rows - nrows_arr[0] - 3
        if h > room * P[L.P_SAMPLE]:
            if nrows_arr[0] > 0:
                return L.ST_BUFFER
            h = max(room, 1) * P[L.P_SAMPLE]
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
            order = 2 if (I[L.I_SCHEME] == 1 and S[L.S_SINCE] >= 1.0) else 1
            if helix:
                helix_linearise(nb, bf, h, P[L.P_DL], P[L.P_DXAB], P[L.P_KAB0], P[L.P_FSS], kbt, k_link, rest,
                                P[L.P_UMAX])
            else:
                for s in range(nb):
                    bf[s, L.BF_KEFF] = k_link
                    bf[s, L.BF_LEFF] = rest
            # thermal motion (issue 22): this attempt's Wiener increments (refined by the Brownian bridge if h shrank)
            if I[L.I_BROWN] != 0:
                thermal_sync(th, th_rng, h)
            # end thermal motion (issue 22)
            ok = mech_step(P, I, S, st, sv, h, order, nb, bi, bf, rho, phi, rz, hw, hrates, hz, hlast,
                           hclock, hzeta, hcoef, hb, ms_try, qp, th_rng, th)
            if not ok:
                S[L.S_NREJ] += 1.0
                if h <= hmin * 1.000001:
                    # test why: a gap that closes, or numbers that are not finite
                    return L.ST_GAP if math.isfinite(ms_try[0]) else L.ST_NONFINITE
                h = max(hmin, h * D.STEP_SHRINK)
                forced_kind = 0
                qp[0] = 0.0
                n_newton = 0
                continue
            # the implicit step's bond forces were linearised about the predicted state: where they differ at the
            # new state from that linearisation by more than NEWTON_FORCE_TOL of the largest tension (a slack bond
            # that went taut, a lever arm that turned), linearise again about the new state (Newton's method on the
            # implicit step) until they agree; if that does not converge, a smaller step
            if nb > 0 and I[L.I_MOTION] != L.MOTION_FROZEN:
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
                        S[L.S_NNEWTON] += 1.0
                        qp[0] = 1.0
                        qp[1] = ms_try[0]
                        qp[2] = ms_try[1]
                        qp[3] = ms_try[2]
                        continue
                    if (not fixed) and h > hmin * 1.000001:
                        S[L.S_NREJ] += 1.0
                        h = max(hmin, h * 0.5)
                        forced_kind = 0
                        qp[0] = 0.0
                        n_newton = 0
                        continue
            move = ms_try[12]
            if (not fixed) and move > 2.0 * P[L.P_MOVE] and h > hmin * 1.000001 and forced_kind == 0:
                S[L.S_NREJ] += 1.0
                h = max(hmin, h * max(0.2, 0.9 * P[L.P_MOVE] / move))
                qp[0] = 0.0
                n_newton = 0
                continue
            if stop_y > 0.0 and ms_try[1] < stop_y and n_stop < 6 and S[L.S_Y] > stop_y:
                fr = (S[L.S_Y] - stop_y) / (S[L.S_Y] - ms_try[1])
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
                i = bi[s, L.BI_REC]
                px, py, pz, rx, ry = site_position(xq, yq, tq, rho[i], phi[i], rz[i])
                dx = px - bf[s, L.BF_GX]
                dz = pz - bf[s, L.BF_GZ]
                ell = math.sqrt(dx * dx + py * py + dz * dz)
                if helix:
                    u1, t1, okh = helix_finish(ell, bf[s, L.BF_U], h, k_link, rest, P[L.P_UMAX], P[L.P_DL], P[L.P_DXAB],
                                               P[L.P_KAB0], P[L.P_FSS], kbt)
                    if not okh:
                        S[L.S_PILUSFAIL] += 1.0
                else:
                    u1 = 0.0
                    _, t1, _ = linker_energy_force(kind, k_link, rest, ell)
                f1 = bond_force_magnitude(kind, t1)
                bf[s, L.BF_F1] = f1
                bf[s, L.BF_T1] = t1
                bf[s, L.BF_U1] = u1
                dh = exit_hazard(bi[s, L.BI_STATE], bf[s, L.BF_F], f1, h, src, log_k0, ta, tb_)
                bf[s, L.BF_DH] = dh
                f0 = bf[s, L.BF_F]
                for j in range(src.shape[0]):
                    if src[j] == bi[s, L.BI_STATE]:
                        rate_change = max(rate_change, abs(ta[j] * (f1 - f0) + tb_[j] * (f1 * f1 - f0 * f0)))
                if rupt_on and bf[s, L.BF_H] + dh >= bf[s, L.BF_E]:
                    need = bf[s, L.BF_E] - bf[s, L.BF_H]
                    u = exit_crossing(bi[s, L.BI_STATE], bf[s, L.BF_F], f1, h, need, src, log_k0, ta, tb_) if need > 0 \
                        else 0.0
                    if u < earliest:
                        earliest = u
                        who_kind = 1
                        who = s
            # the bonds' rupture hazards take their force linear over the step: a step over which a bond's rate
            # changes by more than e^MAX_BOND_LOG_RATE_CHANGE (a bond loaded at its formation) is made smaller
            if (not fixed) and rupt_on and rate_change > ftol_log and h > hmin * 1.000001 and forced_kind == 0:
                S[L.S_NREJ] += 1.0
                h = max(hmin, h * max(0.2, 0.9 * ftol_log / rate_change))
                qp[0] = 0.0
                n_newton = 0
                continue
            nsub_max = 0
            too_fine = False
            if form_on:
                x0 = S[L.S_X]
                y0 = S[L.S_Y]
                t0 = S[L.S_TH]
                ddx = xq - x0
                ddy = yq - y0
                ddt = tq - t0
                margin = abs(ddx) + abs(ddy) + P[L.P_RHOMAX] * abs(ddt) + 1e-12
                ncand = candidate_window(tq, yq, reach_base + margin, P[L.P_RHOMAX], phi, cand)
                S[L.S_NCAND] += ncand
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
                    if min(hy0, hy1) - 0.125 * rho[i] * ddt * ddt - P[L.P_WIN] > reach_base:
                        continue
                    nsub = site_subdivisions(i, x0, y0, t0, ddx, ddy, ddt, P, I, rho, phi)
                    if nsub > nsub_cap:
                        if (not fixed) and h > hmin * 1.000001 and forced_kind == 0:
                            too_fine = True
                            nsub_max = max(nsub_max, nsub)
                            break
                        nsub = nsub_cap
                    nsub_max = max(nsub_max, nsub)
                    S[L.S_NRATE] += nsub
                    dH = h * P[L.P_KON] * site_hazard(i, x0, y0, t0, ddx, ddy, ddt, 1.0, nsub, P, I, rho, phi, rz,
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
                                part = h * P[L.P_KON] * site_hazard(i, x0, y0, t0, ddx, ddy, ddt, mid, nsub, P, I, rho,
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
                S[L.S_NREJ] += 1.0
                h = max(hmin, h * max(0.2, 0.9 * nsub_cap / nsub_max))
                qp[0] = 0.0
                n_newton = 0
                continue
            if tflags[0] != 0:
                S[L.S_TILEOVER] = 1.0
                return L.ST_TILES
            if who_kind != 0 and earliest < 1.0 - 1e-9 and earliest * h > hmin and n_trunc < 3:
                h = earliest * h
                forced_kind = who_kind
                forced_idx = who
                n_trunc += 1
                S[L.S_NTRUNC] += 1.0
                qp[0] = 0.0
                n_newton = 0
                continue
            if who_kind != 0 and forced_kind == 0:
                forced_kind = who_kind
                forced_idx = who
            accepted = True
            break
        if not accepted:
            return L.ST_NONFINITE
        # --- accept: rows, history, hazards, state -----------------------------------------------------------------
        th[THERMAL_T_H] = 0.0  # thermal motion (issue 22): the step's Wiener increments are used up
        for c in range(17):
            ms[c] = ms_try[c]
        if nsub_max > S[L.S_NSUBMAX]:
            S[L.S_NSUBMAX] = nsub_max
        xq, yq, tq = ms[0], ms[1], ms[2]
        t_new = t + h
        # recorded rows: samples in (t, t_new], positions interpolated, velocities of the step
        for c in range(3):
            Qd[c] = 0.0
        tmax, hsum = bond_forces(xq, yq, tq, nb, bi, bf, rho, phi, rz, kind, True, k_link, rest, Qd, Jd, False)
        while True:
            ts = P[L.P_T0] + S[L.S_NEXTSAMPLE] * P[L.P_SAMPLE]
            if ts > t_new * (1.0 + 1e-14) or nrows_arr[0] >= cap_rows or ts > dur * (1.0 + 1e-12):
                break
            w = (ts - t) / h if h > 0.0 else 1.0
            if w < 0.0:
                w = 0.0
            r = nrows_arr[0]
            rows[r, 0] = ts
            rows[r, 1] = S[L.S_X] + w * (xq - S[L.S_X])
            rows[r, 2] = S[L.S_Y] + w * (yq - S[L.S_Y])
            rows[r, 3] = S[L.S_TH] + w * (tq - S[L.S_TH])
            rows[r, 4] = S[L.S_U] + w * (ms[3] - S[L.S_U])
            rows[r, 5] = S[L.S_V] + w * (ms[4] - S[L.S_V])
            rows[r, 6] = S[L.S_OM] + w * (ms[5] - S[L.S_OM])
            rows[r, 7] = nb
            rows[r, 8] = rows[r, 2] - a
            rows[r, 9] = Qd[0]
            rows[r, 10] = Qd[1]
            rows[r, 11] = Qd[2]
            rows[r, 12] = tmax
            rows[r, 13] = ms[11]
            rows[r, 14] = 0.0
            for s in range(nb):
                rows[r, 14] += bf[s, L.BF_H] + w * bf[s, L.BF_DH]
            rows[r, 15] = ms[6]
            rows[r, 16] = ms[7]
            nrows_arr[0] += 1
            S[L.S_NEXTSAMPLE] += 1.0
        # accumulators of the motion over this step (what the summary is made of), and the settle-time snapshot
        for c in range(L.N_A):
            acc_old[c] = acc[L.ACC_NOW, c]
        accumulate(acc, h, xq, tq, S[L.S_Y], yq, S[L.S_SHLAST], ms[11], nb, tmax,
                   ms[3] < P[L.P_PAUSEF] * abs(ms[13] * ms[11]))
        S[L.S_SHLAST] = ms[11]
        if acc[L.ACC_NOW, L.A_PFLAG] != acc_old[L.A_PFLAG]:
            e = nev_arr[0]
            ev[e, 0] = L.EV_PAUSE if acc[L.ACC_NOW, L.A_PFLAG] != 0.0 else L.EV_RESUME
            ev[e, 1] = t
            ev[e, 2] = -1.0
            ev[e, 3] = -1.0
            ev[e, 4] = 0.0
            ev[e, 5] = 0.0
            ev[e, 6] = S[L.S_X]
            ev[e, 7] = 0.0
            ev[e, 8] = -1.0
            nev_arr[0] += 1
        if acc[L.ACC_SETTLE, L.A_TAKEN] == 0.0 and t_new >= P[L.P_TSETTLE] * (1.0 - 1e-14):
            snapshot(acc, L.ACC_SETTLE, acc_old, min(max((P[L.P_TSETTLE] - t) / h, 0.0), 1.0))
        nb_step = nb
        if I[L.I_BASSET] != 0:
            qnew[0] = ms[9]
            qnew[1] = ms[10]
            order = 2 if (I[L.I_SCHEME] == 1 and S[L.S_SINCE] >= 1.0) else 1
            if order < 2:
                history_advance_o1(hcoef, hz, hlast, hclock, h, qnew)
            else:
                history_advance_o2(hcoef, hz, hlast, hclock, hzeta, h, qnew)
        for s in range(nb):
            bf[s, L.BF_H] += bf[s, L.BF_DH]
            bf[s, L.BF_F] = bf[s, L.BF_F1]
            bf[s, L.BF_T] = bf[s, L.BF_T1]
            bf[s, L.BF_U] = bf[s, L.BF_U1]
            if bf[s, L.BF_F1] > bf[s, L.BF_FMAX]:
                bf[s, L.BF_FMAX] = bf[s, L.BF_F1]
        if form_on:
            ep = S[L.S_EPOCH] + 1.0
            for m in range(ncand):
                i = cand[m]
                if rbond[i] < 0:
                    rH[i] += c0[m]
            S[L.S_EPOCH] = ep
        S[L.S_XM], S[L.S_YM], S[L.S_THM] = S[L.S_X], S[L.S_Y], S[L.S_TH]
        S[L.S_UM], S[L.S_VM], S[L.S_OMM] = S[L.S_U], S[L.S_V], S[L.S_OM]
        S[L.S_X], S[L.S_Y], S[L.S_TH] = xq, yq, tq
        S[L.S_U], S[L.S_V], S[L.S_OM] = ms[3], ms[4], ms[5]
        S[L.S_HPREV] = h
        S[L.S_T] = t_new
        S[L.S_NSTEP] += 1.0
        S[L.S_SINCE] += 1.0
        gap = yq - a
        if gap < S[L.S_MINGAP]:
            S[L.S_MINGAP] = gap
        wx = ms[11] * yq - ms[3]
        re = P[L.P_RHOF] * math.sqrt(wx * wx + ms[4] * ms[4]) * 2.0 * a / P[L.P_MU]
        if re > S[L.S_MAXRE]:
            S[L.S_MAXRE] = re
        if I[L.I_LIFT] != 0:
            nu = P[L.P_MU] / P[L.P_RHOF]
            scale = math.sqrt(nu / ms[11]) if ms[11] > 0.0 else math.inf
            wabs = math.sqrt(wx * wx + ms[4] * ms[4])
            if wabs > 0.0:
                scale = min(scale, nu / wabs)
            if yq / scale > S[L.S_MAXLIFT]:
                S[L.S_MAXLIFT] = yq / scale
        if ms[12] > S[L.S_MAXMOVE]:
            S[L.S_MAXMOVE] = ms[12]
        # a run that has left a model's range grossly is invalid whatever follows: stop stepping now
        if S[L.S_MAXRE] > C.REYNOLDS_INVALID:
            return L.ST_REYNOLDS
        if I[L.I_LIFT] != 0 and S[L.S_MAXLIFT] > C.LIFT_INVALID_RATIO:
            return L.ST_LIFT
        if S[L.S_MINGAP] < D.GAP_INVALID_M:
            return L.ST_THINGAP
        # --- events ---------------------------------------------------------------------------------------------
        fired = False
        s = 0
        while s < nb_arr[0]:
            nb = nb_arr[0]
            cross = rupt_on and bf[s, L.BF_H] >= bf[s, L.BF_E]
            if forced_kind == 1 and forced_idx == s:
                cross = rupt_on
                forced_kind = -1
            if not cross:
                s += 1
                continue
            fired = True
            st_old = bi[s, L.BI_STATE]
            dest = choose_exit(st_old, bf[s, L.BF_F], rng_uniform(rng), src, dst, log_k0, ta, tb_)
            i = bi[s, L.BI_REC]
            e = nev_arr[0]
            ev[e, 1] = t_new
            ev[e, 2] = bi[s, L.BI_SERIAL]
            ev[e, 3] = rorig[i]
            ev[e, 4] = bf[s, L.BF_GX]
            ev[e, 5] = bf[s, L.BF_GZ]
            ev[e, 6] = xq
            ev[e, 7] = bf[s, L.BF_F]
            if dest < n_states:
                ev[e, 0] = L.EV_SWITCH
                ev[e, 8] = dest
                nev_arr[0] += 1
                bi[s, L.BI_STATE] = dest
                bf[s, L.BF_H] = 0.0
                bf[s, L.BF_E] = rng_exponential(rng)
                S[L.S_NSWITCH] += 1.0
                s += 1
                continue
            ev[e, 0] = L.EV_RUPT
            ev[e, 8] = -1.0
            nev_arr[0] += 1
            S[L.S_NRUPT] += 1.0
            # free the ligand and the receptor
            if bi[s, L.BI_K] >= 0:
                ns = tag.shape[0]
                sx = bi[s, L.BI_TX] % ns
                sz = bi[s, L.BI_TZ] % ns
                if tag[sx, sz, 0] == bi[s, L.BI_TX] and tag[sx, sz, 1] == bi[s, L.BI_TZ]:
                    lbound[sx, sz, bi[s, L.BI_K]] = 0
            rbond[i] = -1
            rH[i] = 0.0
            rE[i] = rng_exponential(rng)
            last = nb - 1
            if s != last:
                for c in range(L.N_BI):
                    bi[s, c] = bi[last, c]
                for c in range(L.N_BF):
                    bf[s, c] = bf[last, c]
                rbond[bi[s, L.BI_REC]] = s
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
                    return L.ST_BONDCAP
                tot, tx, tz, kj, gx, gz = receptor_rate(i, xq, yq, tq, P, I, rho, phi, rz, ulogk0, ua, ub, seed, tag,
                                                        cnt, lig, lbound, bi, nb, tflags, tmp, True,
                                                        rng_uniform(rng))
                if tot <= 0.0 or (kj < 0 and I[L.I_LIGANDS] != 2):
                    rH[i] = 0.0
                    rE[i] = rng_exponential(rng)
                    continue
                fired = True
                s = nb
                bi[s, L.BI_REC] = i
                bi[s, L.BI_TX] = tx
                bi[s, L.BI_TZ] = tz
                bi[s, L.BI_K] = kj
                bi[s, L.BI_SERIAL] = int(S[L.S_SERIAL])
                S[L.S_SERIAL] += 1.0
                bi[s, L.BI_STATE] = initial_state(cdf0, rng_uniform(rng))
                bf[s, L.BF_GX] = gx
                bf[s, L.BF_GZ] = gz
                bf[s, L.BF_H] = 0.0
                bf[s, L.BF_E] = rng_exponential(rng)
                px, py, pz, rx, ry = site_position(xq, yq, tq, rho[i], phi[i], rz[i])
                ell = math.sqrt((px - gx) ** 2 + py * py + (pz - gz) ** 2)
                _, t0, _ = linker_energy_force(kind, k_link, rest, ell)
                bf[s, L.BF_T] = t0
                bf[s, L.BF_F] = bond_force_magnitude(kind, t0)
                bf[s, L.BF_TFORM] = t_new
                bf[s, L.BF_U] = 0.0
                bf[s, L.BF_FMAX] = bf[s, L.BF_F]
                if kj >= 0:
                    ns = tag.shape[0]
                    lbound[tx % ns, tz % ns, kj] = 1
                rbond[i] = s
                nb_arr[0] = nb + 1
                S[L.S_EVERBOUND] = 1.0
                S[L.S_NFORM] += 1.0
                e = nev_arr[0]
                ev[e, 0] = L.EV_FORM
                ev[e, 1] = t_new
                ev[e, 2] = bi[s, L.BI_SERIAL]
                ev[e, 3] = rorig[i]
                ev[e, 4] = gx
                ev[e, 5] = gz
                ev[e, 6] = xq
                ev[e, 7] = bf[s, L.BF_F]
                ev[e, 8] = bi[s, L.BI_STATE]
                nev_arr[0] += 1
                if nev_arr[0] + 4 >= cap_ev:
                    break
        if fired:
            S[L.S_SINCE] = 0.0
            S[L.S_EPOCH] += 1.0
        nb_end = nb_arr[0]
        if nb_end > S[L.S_MAXNB]:
            S[L.S_MAXNB] = nb_end
        if nb_end > 0 and acc[L.ACC_FIRST, L.A_TAKEN] == 0.0:
            snapshot(acc, L.ACC_FIRST, acc_old, 1.0)
        if nb_step > 0 and nb_end == 0:
            snapshot(acc, L.ACC_UNBOUND, acc_old, 1.0)
        # --- stop tests and the next step ------------------------------------------------------------------------
        if stop_y > 0.0 and yq <= stop_y * (1.0 + 1e-9):
            return L.ST_HEIGHT
        if I[L.I_STOPUNB] != 0 and S[L.S_EVERBOUND] != 0.0 and nb_arr[0] == 0:
            return L.ST_UNBOUND
        if not fixed:
            vmax = abs(ms[3] - a * ms[5]) + abs(ms[4]) + abs(ms[5]) * P[L.P_CONTACT]
            hn = min(P[L.P_HMAX], D.STEP_GROWTH * max(h, h_nominal if forced_kind != 0 else h))
            if vmax > 0.0:
                hn = min(hn, P[L.P_MOVE] / vmax)
            if abs(ms[4]) > 0.0 and gap > 0.0:
                hn = min(hn, D.MAX_GAP_CHANGE * gap / abs(ms[4]))
            if nsub_max > 0:  # the pieces of the formation integrals grow with the step (site_subdivisions)
                hn = min(hn, h * 0.8 * nsub_cap / nsub_max)
            if rate_change > 0.0:
                hn = min(hn, h * ftol_log / rate_change)
            if fired:
                # after a bond event the cell relaxes onto its new bonds over drag / (their stiffness): the next
                # step starts at that relaxation time (Stokes drag 6 pi mu a, the least) and grows from there
                tau = 6.0 * math.pi * P[L.P_MU] * a / (k_link * max(nb_arr[0], 1))
                hn = min(hn, D.EVENT_RESTART_RELAXATIONS * tau)
            # thermal motion (issue 22): the rms noise displacement of the next step within a tenth of the gap and
            # half the move limit (adhesion.thermal.step_bound)
            if I[L.I_BROWN] != 0:
                facb = np.zeros(7)
                resistance_3(yq / a, a, P[L.P_MU], facb, I[L.I_PAR], I[L.I_NORM], I[L.I_DEFN], I[L.I_DEFT])
                hn = min(hn, thermal_step_bound(facb, gap, a, kbt, P[L.P_MOVE], P[L.P_CONTACT],
                                                I[L.I_MOTION] == L.MOTION_NOROT))
            # end thermal motion (issue 22)
            S[L.S_HNEXT] = max(hn, hmin)
