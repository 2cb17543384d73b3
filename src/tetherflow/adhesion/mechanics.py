"""The mechanics of the many-bond loop: the bonds' forces and their Jacobian, the wall's repulsion, the pilus
bonds' linearised step law, and :func:`mech_step`, one implicit step of the sphere.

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
The BDF rule's coefficients are the single-tether engine's (:func:`tetherflow.engine.schemes.bdf.step_rule`).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit
from ..engine.forces import shear_at
from ..engine.schemes.bdf import step_rule
from ..hydro.expsum import history_affine_o1, history_affine_o2, history_prepare
from ..hydro.lift import lift_force
from ..hydro.wall import k_perp_fast
from ..tethers.helix import uncoil_speed, uncoil_speed_slope
from .geometry import site_position
from .hydro import free_velocity_per_shear, resistance_3
from .kinetics import linker_energy_force

# end thermal motion (issue 22)
from .layout import (
    BF_GX,
    BF_GZ,
    BF_H,
    BF_KEFF,
    BF_LEFF,
    BF_T,
    BF_U,
    BI_REC,
    I_ADDED,
    I_BASSET,
    I_BINT,
    I_BROWN,
    I_BUOY,
    I_BWALL,
    I_DEFN,
    I_DEFT,
    I_INERTIA,
    I_LIFT,
    I_LINKER,
    I_MOTION,
    I_NORM,
    I_PAR,
    I_REP,
    MOTION_FROZEN,
    MOTION_NOROT,
    P_A,
    P_BPREF,
    P_CONTACT,
    P_G,
    P_KBT,
    P_LK,
    P_LL,
    P_MU,
    P_REP_F0,
    P_REP_TAU,
    P_RHOF,
    P_RHOS,
    S_HPREP,
    S_HPREV,
    S_OM,
    S_OMM,
    S_T,
    S_TH,
    S_THM,
    S_U,
    S_UM,
    S_V,
    S_VM,
    S_X,
    S_XM,
    S_Y,
    S_YM,
)

# thermal motion (issue 22)
from .thermal import displacement as thermal_displacement


@jit
def _bdf(order, ratio):
    """(a0, a1, a2) of the step: the rule of :func:`~tetherflow.engine.schemes.bdf.step_rule` (backward Euler, or
    variable-step BDF2 with ratio = h_{n+1} / h_n), without its step length."""
    a0, a1, a2, _ = step_rule(order, ratio, 1.0)
    return a0, a1, a2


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
    linearised about the tension at the step's start (module docstring; tethers.helix for v(T))."""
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
