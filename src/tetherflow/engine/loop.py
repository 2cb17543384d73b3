"""The one stepping loop (compiled): time stepping, the history force, the fluid force, the tether's constraint
step, error control, the bond, the diagnostics, recording and the stop tests, once for every tether kind.

It is composed of parts that live apart, as diffrax composes a solver, a step-size controller and saved outputs:

- the scheme (:mod:`tetherflow.engine.schemes`, ``numerics.scheme``): a description as data (its BDF order and
  local extrapolation, written into the parameters by ``Scheme.pack``) read through the family's kernels
  (:mod:`tetherflow.engine.schemes.bdf`: the rule of each step, the predictor, Milne's device);
- the tether's constraint step (:mod:`tetherflow.tethers`), which sees the step's implicit rule
  (:mod:`tetherflow._steprule`), never a scheme's coefficients;
- the step-size controller (:mod:`tetherflow.engine.controller`);
- what is recorded (:mod:`tetherflow.columns`: one table) and the bundles of arrays the loop takes
  (:mod:`tetherflow.engine.bundles`).

Steps are uniform (``steps_per_shear_time``) or adaptive (``flags[F_ADAPTIVE]``): the local error of position,
velocity and tension (the stiff rod: with its frame at the end of the step, see n_pass) is estimated by Milne's
device (the corrector against the polynomial extrapolation of the last accepted steps, LTE ~ C (y_c - y_p),
C = 1/2 for order 1 and 2/11 for BDF2), a step whose error exceeds the tolerance is rejected (nothing is advanced
until a step is accepted) and the next step follows the PI controller. Steps land on the breakpoints of S(t) and
restart at first order there.

The history modes are advanced, the bond carried, the peak and the diagnostics accumulated and a row recorded at
every accepted step, whatever is kept (physics.md §5, §6).

The loop's body is written once, in :func:`_specialise`, and compiled per *specialisation*: a tether kind, a bond
kind (none, rate law, Markov), a history mode (exponential modes at first or second order, the exact L1 sums) and
the step control (uniform or adaptive); :data:`SPECIALISATIONS` lists them, :func:`specialisation` reads a case's
from its packed switches and :func:`loop_for` gives its compiled loop. They are constants of the closure, so
numba prunes the branches on them before it types the body, and a case compiles only the kernels it can reach
(numba types, and so compiles, every call it sees: one loop for every case cost ~35 s of CPU on a first run).
Each specialisation is cached on disk on its own (numba keys a closure's cache entry by its cell values).
"""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np

from .._codes import (
    B_HAS,
    B_MARKOV,
    D_ERR_MAX,
    D_H_MAX,
    D_H_MIN,
    D_MAX_DU,
    D_REJECTED,
    D_SAVE,
    D_SOLVER_FAIL,
    D_STEP_LIMIT,
    D_STEP_UNDERFLOW,
    D_STEPS,
    D_T_NOW,
    F_ADAPTIVE,
    F_BASSET,
    F_BROWN,
    F_HIST,
    F_KIND,
    F_LIFT,
    F_NBREAK,
    F_ORDER,
    F_SAVE,
    F_SEED,
    HIST_EXP,
    KIND_FREE,
    KIND_HELIX,
    KIND_HOOKEAN,
    KIND_STIFF,
    N_G,
    P_ATOL_T,
    P_ATOL_V,
    P_ATOL_X,
    P_DT,
    P_ETA,
    P_HMAX,
    P_HMIN,
    P_KBT,
    P_LOCAL_X,
    P_NMAX,
    P_R,
    P_R0,
    P_RHOF,
    P_RTOL,
    P_STOPY,
    P_TMAX,
    STOP_NONFINITE,
    STOP_TIME,
    STOP_WALL,
)
from .._jit import jit
from .._steprule import rule_base, rule_gain
from ..columns import Recorded
from ..hydro.expsum import (
    history_advance_o1,
    history_advance_o2,
    history_affine_o1,
    history_affine_o2,
    history_prepare,
)
from ..hydro.history import exact_advance, exact_affine
from ..tethers.free import free_step
from ..tethers.helix import helix_step
from ..tethers.hookean import hookean_step
from ..tethers.stiff import stiff_step
from .controller import next_step, retry_step
from .forces import fluid_affine, fluid_constants, fluid_model, history_value, masses, shear_at
from .monitor import all_finite, bond_step_markov, bond_step_rate_law, row_for_step, watch
from .record import record
from .schemes.bdf import extrapolate, extrapolation_weights, milne_constant, predicted, step_rule
from .step import extension, frame, position, predict, tether_start
from .thermal import thermal_force, thermal_normals

#: The bond kinds of a specialisation: none, a single-state rate law (the hazard), a Markov model (the matrix
#: exponential).
BOND_NONE, BOND_RATE_LAW, BOND_MARKOV = 0, 1, 2
#: The history modes of a specialisation: the exponential modes advanced at first order (euler) or second order
#: (bdf2, bdf2x), or the exact L1 sums (``numerics.history = "l1"``). (Without the Basset force the history is not
#: evaluated; the case's mode is kept, so a run with and without it share one loop, as Tables 1 and 2 run them.)
HISTORY_EXP1, HISTORY_EXP2, HISTORY_EXACT = 0, 1, 2
#: Every specialisation (tether kind, bond kind, history mode, adaptive steps) a case can need, what ``tetherflow
#: warmup`` compiles (the exact sums need uniform steps: numerics.history = "l1" is refused with adaptive = true).
SPECIALISATIONS = tuple(key for key in itertools.product((KIND_STIFF, KIND_HOOKEAN, KIND_HELIX, KIND_FREE),
                                                          (BOND_NONE, BOND_RATE_LAW, BOND_MARKOV),
                                                          (HISTORY_EXP1, HISTORY_EXP2, HISTORY_EXACT), (False, True))
                        if not (key[2] == HISTORY_EXACT and key[3]))


def specialisation(flags, bint) -> tuple[int, int, int, bool]:
    """(tether kind, bond kind, history mode, adaptive steps) of a case from its packed switches (``flags``,
    engine.packing.pack) and its bond's integer descriptor (``bint``, engine.packing.bond_arrays)."""
    if bint[B_HAS] == 0:
        bond = BOND_NONE
    else:
        bond = BOND_MARKOV if bint[B_MARKOV] != 0 else BOND_RATE_LAW
    if flags[F_HIST] != HIST_EXP:
        history = HISTORY_EXACT
    else:
        history = HISTORY_EXP1 if flags[F_ORDER] < 2 else HISTORY_EXP2
    return int(flags[F_KIND]), bond, history, bool(flags[F_ADAPTIVE] != 0)


@functools.cache
def loop_for(kind: int, bond: int, history: int, adaptive: bool):
    """The loop compiled for one specialisation (:data:`SPECIALISATIONS`): a numba dispatcher, made once per process,
    compiled at its first call (or loaded from the disk cache)."""
    key = (kind, bond, history, adaptive)
    if key not in SPECIALISATIONS:
        raise ValueError(f"no loop specialisation {key!r}")
    return _specialise(*key)


def run_loop(model, flow, history, bond, recording):
    """Run the loop of the bundles' specialisation (:func:`specialisation`, :func:`loop_for`): see :func:`_specialise`
    for the arguments; returns (rows written, stop code)."""
    return loop_for(*specialisation(model.flags, bond.ints))(model, flow, history, bond, recording)


def _specialise(KIND, BOND, HISTORY, ADAPTIVE):
    """The loop compiled for one tether kind, bond kind, history mode and step control (see :func:`loop_for`)."""

    @jit(nogil=True)
    def run_loop(model, flow, history, bond, recording):
        """Integrate one scenario from the start (physics.md §1) to the stop height, the time limit or a failure.

        The arguments are the bundles of :mod:`tetherflow.engine.bundles`: ``model`` (parameter, switch and
        tether-parameter vectors: tetherflow._codes, engine.pack), ``flow`` (the S(t) table and the times the adaptive
        steps land on), ``history`` (the work arrays of the exponential-sum history, hydro.expsum, and of the exact
        one, hydro.history.exact_affine), ``bond`` (the bond carried along every step, bonds.bond_advance) and
        ``recording``: ``out``, the (quantities, rows) output, column-major (rows in tetherflow.columns.RECORDED
        order, sample k is out[:, k]), thinned as it fills (monitor.row_for_step); ``prev``, the sample of the step
        before the last (for the interpolation to the stop height); ``diag``, the N_DIAG diagnostics
        (tetherflow._codes D_*). Returns (rows written, stop code).
        """
        # the bundles, unpacked once (the step then works on local arrays, as with positional arguments)
        p, flags, tp = model
        st, sv, breaks = flow
        hw, hrates, hz, hlast, hclock, hzeta, hcoef, ew, edq, ecq, eqn = history
        bint, bsrc, bdst, blogk0, ba, bb, bq, bq_prev = bond
        out, prev, diag = recording
        # what the loop is compiled for (loop_for): the branches on these are pruned before numba types the rest
        kind = KIND
        bond_kind = BOND
        hist = HISTORY
        adaptive = ADAPTIVE
        order = flags[F_ORDER]  # the scheme's (schemes.Scheme.pack): its BDF order and local extrapolation
        local_x = p[P_LOCAL_X]
        if not adaptive:
            local_x = 0.0
        basset = flags[F_BASSET] != 0
        lift_on = flags[F_LIFT] != 0
        r = p[P_R]
        rest = p[P_R0]
        rho = p[P_RHOF]
        eta = p[P_ETA]
        t_max = p[P_TMAX]
        stop_y = p[P_STOPY]
        dt = p[P_DT]
        m_eff = masses(p, flags)[0]
        consts = fluid_constants(p, flags)
        fmodel = fluid_model(flags)
        save = max(1, flags[F_SAVE])
        if adaptive:
            nmax = int(p[P_NMAX])
            rtol = p[P_RTOL]
            atol_x = p[P_ATOL_X]
            atol_t = p[P_ATOL_T]
            atol_v = p[P_ATOL_V]
            h_min = p[P_HMIN]
            h_max = p[P_HMAX]
        else:
            nmax = int(t_max / dt + 0.5) + 1
            rtol = atol_x = atol_t = atol_v = h_min = h_max = 0.0
        nbreak = flags[F_NBREAK]
        ib = 0
        # --- thermal motion (forces.brownian; engine/thermal.py, physics.md §11): overdamped uniform steps only ---
        brown = flags[F_BROWN] != 0
        bdrift = flags[F_BROWN] - 1
        kbt = p[P_KBT]
        bstate = np.zeros(1, dtype=np.uint64)
        bstate[0] = np.uint64(flags[F_SEED])
        ubx = 0.0  # the thermal x velocity of the last step (the lift sees the velocity without it)
        xi1 = xi2 = wr = ubx_new = 0.0
        # --- end thermal motion ---

        gn = np.zeros(N_G)
        gm = np.zeros(N_G)
        gs = np.zeros(N_G)
        gnew = np.zeros(N_G)
        vn = np.zeros(2)
        vm = np.zeros(2)
        hb = np.zeros(2)
        qnew = np.zeros(2)
        bwork = np.zeros((bq.shape[0] - 1, bq.shape[0] - 1))
        brow = np.zeros(bsrc.shape[0])

        # the start (physics.md §1): above the anchor, moving with the flow, no history yet
        s0 = shear_at(0.0, st, sv)
        rodlike = tether_start(kind, rest, s0, gn)
        x0, y0 = position(kind, gn)
        vn[0] = s0 * y0
        for i in range(N_G):
            gm[i] = gn[i]
        vm[0] = vn[0]
        aff = fluid_affine(fmodel, consts, y0, s0, vn[0], 0.0, 0.0, 0.0, y0, 0.0)
        drag_x0 = aff[5] - aff[6] * vn[0]
        tension = 0.0
        if rodlike:  # radial balance on the rod (e_r = (0, 1)): the fluid force plus the centripetal force
            tension = aff[8] + aff[9] + m_eff * rest * s0 * s0
        record(out, 0, Recorded(t=0.0, x=x0, y=y0, vx=vn[0], vy=0.0, drag_x=drag_x0, drag_y=0.0, lift_y=aff[8],
                                buoyancy_y=aff[9], basset_x=0.0, basset_y=0.0, tension=tension,
                                extension=extension(kind, gn, rest), ax=0.0, ay=0.0, shear_rate=s0, survival=1.0))
        q0x, q0y = history_value(flags, vn[0], 0.0, s0, y0, 0.0)
        hlast[0, 0] = q0x
        hlast[0, 1] = q0y
        eqn[0] = q0x
        eqn[1] = q0y

        # Milne's device: the last three accepted (t, x, y, T)
        mt = np.zeros(3)
        mx = np.zeros(3)
        my = np.zeros(3)
        mT = np.zeros(3)
        mvx = np.zeros(3)
        mvy = np.zeros(3)
        mg = np.zeros((3, N_G))
        for i in range(N_G):
            mg[2, i] = gn[i]
        mt[2] = 0.0
        mx[2] = x0
        my[2] = y0
        mT[2] = tension
        mvx[2] = vn[0]
        n_since_restart = 0
        err_prev = 1.0

        t = 0.0
        h = dt
        h_prev = dt
        h_prep = -1.0
        stop = STOP_TIME
        n = 0
        last_row = 0
        prev_row = 0
        yn = y0
        ym = y0
        diag[D_H_MIN] = math.inf
        diag[D_H_MAX] = 0.0
        vx = vy = ten_new = ax = ay = jump = 0.0
        ok = True
        while n < nmax:
            landed = False
            if adaptive:
                if t >= t_max * (1.0 - 1e-14):
                    break
                if t + h > t_max:
                    h = t_max - t
                while ib < nbreak and breaks[ib] <= t * (1.0 + 1e-14):
                    ib += 1
                if ib < nbreak and t + h >= breaks[ib] * (1.0 - 1e-14):
                    h = breaks[ib] - t
                    landed = True
            # -- one step, retried with a smaller h while its error is too large -------------------------------------
            while True:
                ord_eff = order if n_since_restart >= 1 else 1
                ratio = h / h_prev
                rule = step_rule(ord_eff, ratio, h)  # the implicit rule of the step (tetherflow._steprule)
                gs[0], gs[1], gs[2], gs[3] = predict(kind, ratio, ord_eff, gn[0], gn[1], gn[2], gn[3], gm[0], gm[1],
                                                     gm[2], gm[3])
                vlx = extrapolate(ord_eff, ratio, vn[0], vm[0])
                sn, cs, xs, ys = frame(kind, gs)
                t_new = (n + 1) * dt if not adaptive else t + h
                s_new = shear_at(t_new, st, sv)
                y_base = rule_base(rule, yn, ym)
                hoa0 = rule_gain(rule, 1.0)
                ha = 0.0
                hb[0] = 0.0
                hb[1] = 0.0
                if basset:
                    if hist != HISTORY_EXACT:
                        if h != h_prep:  # the mode coefficients depend on the step only: uniform runs compute them once
                            history_prepare(hrates, h, hcoef)
                            h_prep = h
                        if hist == HISTORY_EXP1:
                            ha = history_affine_o1(hw, hcoef, hz, hlast, hclock, h, hb)
                        else:
                            ha = history_affine_o2(hw, hcoef, hz, hlast, hclock, hzeta, h, hb)
                    else:
                        ha = exact_affine(order, n, h, ew, edq, ecq, eqn, hb)
                # the first (backward Euler) step of the second-order scheme takes a second pass with the geometry at
                # the end of the step, so that its lag does not leave an O(h) error at t_1 (later steps extrapolate
                # the geometry to second order). Adaptive steps of the stiff rod take it at every step: the rod's
                # velocity and tension are evaluated in the frame of the step, and where the inertial time is far
                # below the step its omega is that frame's quasi-static value, so the extrapolated frame leaves an
                # O(h_n^2) offset between steps that Milne's estimate sees whatever the next step (measured on the
                # history-free Table 1 case, rtol 1e-6: the tension's estimate stayed at ~6 tolerances from h = 5e-6 s
                # down to h_min, steps collapsed there every ~40 steps, 901 rejected for 1255 accepted, and the run
                # came back 'invalid'). With the frame at the end of the step: no rejections, status ok, 4x fewer
                # steps at equal error.
                n_pass = 2 if ord_eff < order or (adaptive and kind == KIND_STIFF) else 1
                if brown:  # --- thermal motion: the step's normals, drawn once per step (engine/thermal.py) ---
                    xi1, xi2, wr = thermal_normals(bstate, bdrift)
                for i_pass in range(n_pass):
                    if i_pass == 1:
                        for i in range(N_G):
                            gs[i] = gnew[i]
                        sn, cs, xs, ys = frame(kind, gs)
                        vlx = vx
                    f0x, f0y, mxx, mxy, myy, dsh, ctd, cnd, fl, fb, cbk = fluid_affine(
                        fmodel, consts, ys, s_new, vlx - ubx, ha, hb[0], hb[1], y_base, hoa0)
                    if brown:  # --- thermal motion: the thermal force of the step (engine/thermal.py) ---
                        fbx, fby, ubx_new = thermal_force(kind, bdrift, consts[0], r, kbt, h, ys, sn, cs, gs[1], ctd,
                                                          cnd, fmodel[0], fmodel[1], fmodel[2], fmodel[3], xi1, xi2, wr)
                        f0x += fbx
                        f0y += fby
                    force = (f0x, f0y, mxx, mxy, myy)
                    # the tether's constraint step, by kind (a new kind adds its line here; each step lives with its
                    # tether in tetherflow.tethers and has the signature of tethers.stiff.stiff_step). The dispatch is
                    # written in the loop, not in a helper: a compiled helper that passes arrays on takes and drops a
                    # reference to each of them (an atomic operation) on every call. Only the specialisation's kind
                    # is compiled (the other lines are pruned).
                    if kind == KIND_STIFF:
                        vx, vy, ten_new, ax, ay, ok, jump = stiff_step(tp, rest, m_eff, rule, gn, gm, gs, sn, cs, vn,
                                                                       vm, tension, force, gnew)
                    elif kind == KIND_HOOKEAN:
                        vx, vy, ten_new, ax, ay, ok, jump = hookean_step(tp, rest, m_eff, rule, gn, gm, gs, sn, cs, vn,
                                                                         vm, tension, force, gnew)
                    elif kind == KIND_HELIX:
                        vx, vy, ten_new, ax, ay, ok, jump = helix_step(tp, rest, m_eff, rule, gn, gm, gs, sn, cs, vn,
                                                                       vm, tension, force, gnew)
                    else:
                        vx, vy, ten_new, ax, ay, ok, jump = free_step(tp, rest, m_eff, rule, gn, gm, gs, sn, cs, vn,
                                                                      vm, tension, force, gnew)
                x_new, y_new = position(kind, gnew)
                if not adaptive:
                    break
                err = 0.0
                if n_since_restart >= ord_eff + 1:
                    sx = atol_x + rtol * max(abs(x_new), rest)
                    sy = atol_x + rtol * max(abs(y_new), rest)
                    st_ = atol_t + rtol * abs(ten_new)
                    cm = milne_constant(ord_eff)
                    w = extrapolation_weights(ord_eff, t_new, mt[0], mt[1], mt[2])
                    ex = abs(x_new - predicted(w, mx[0], mx[1], mx[2])) / sx
                    ey = abs(y_new - predicted(w, my[0], my[1], my[2])) / sy
                    et = abs(ten_new - predicted(w, mT[0], mT[1], mT[2])) / st_
                    sv_ = atol_v + rtol * math.sqrt(vx * vx + vy * vy)
                    evx = abs(vx - predicted(w, mvx[0], mvx[1], mvx[2])) / sv_
                    evy = abs(vy - predicted(w, mvy[0], mvy[1], mvy[2])) / sv_
                    if kind == KIND_HELIX:
                        # the pilus: tension and velocity are the algebraic variables of its constraint (the Lagrange
                        # multiplier while it is clamped coiled or fully uncoiled, the root of the uncoiling law while
                        # it uncoils) and they kink where it switches; only the position is tested, as DAE codes treat
                        # index-2 components (Hairer & Wanner, Solving ODEs II, ch. VII; RADAU5 scales their error by
                        # the step, here it is left out). With them in,
                        # every adaptive pilus run stalled at the smallest step at the coiled -> uncoiling switch
                        # (36-110 steps there, status invalid); without, 190-250 steps, none rejected, peak tension
                        # within 2e-5 of a uniform 8000-steps-per-1/S run at rtol 1e-6 (tests/test_engine.py).
                        et = evx = evy = 0.0
                    err = cm * max(ex, ey, et, evx, evy)
                    if not (err == err):  # NaN: the step failed; retry smaller, the finiteness test catches the rest
                        err = 1e6
                if err <= 1.0 or h <= h_min * (1.0 + 1e-12):
                    if err > 1.0:
                        diag[D_STEP_UNDERFLOW] += 1.0
                    break
                diag[D_REJECTED] += 1.0
                h = retry_step(h, err, ord_eff, h_min)
                landed = False
            # -- bdf2x: local extrapolation (the accepted BDF2 values less Milne's estimate of their local error, so
            # that the step is third order; the error test above still controls the second-order error)
            if adaptive and local_x > 0.0 and ord_eff == order and n_since_restart >= order + 1:
                w = extrapolation_weights(order, t_new, mt[0], mt[1], mt[2])
                for i in range(N_G):
                    pg = predicted(w, mg[0, i], mg[1, i], mg[2, i])
                    if pg == pg:
                        gnew[i] -= local_x * (gnew[i] - pg)
                vx -= local_x * (vx - predicted(w, mvx[0], mvx[1], mvx[2]))
                vy -= local_x * (vy - predicted(w, mvy[0], mvy[1], mvy[2]))
                ten_new -= local_x * (ten_new - predicted(w, mT[0], mT[1], mT[2]))
                x_new, y_new = position(kind, gnew)
            # -- accepted: the components, the history, the bond, the diagnostics, the row ---------------------------
            if brown:  # --- thermal motion: the lift of the next step sees the velocity without this one's noise ---
                ubx = ubx_new
            if not ok:
                diag[D_SOLVER_FAIL] += 1.0
            if not (jump <= diag[D_MAX_DU]):
                diag[D_MAX_DU] = jump
            q_x, q_y = history_value(flags, vx, vy, s_new, y_base, hoa0)
            bx = cbk * (ha * q_x + hb[0])
            by = cbk * (ha * q_y + hb[1])
            if basset:
                qnew[0] = q_x
                qnew[1] = q_y
                if hist != HISTORY_EXACT:
                    if hist == HISTORY_EXP1:
                        history_advance_o1(hcoef, hz, hlast, hclock, h, qnew)
                    else:
                        history_advance_o2(hcoef, hz, hlast, hclock, hzeta, h, qnew)
                else:
                    exact_advance(order, n, h, edq, ecq, eqn, qnew)
            surv = 1.0
            if bond_kind == BOND_RATE_LAW:  # (compiled only for a case with a bond of that kind)
                surv = bond_step_rate_law(bq, bq_prev, diag, tension, ten_new, h, bint, bsrc, bdst, blogk0, ba, bb,
                                          bwork, brow)
            elif bond_kind == BOND_MARKOV:
                surv = bond_step_markov(bq, bq_prev, diag, tension, ten_new, h, bint, bsrc, bdst, blogk0, ba, bb,
                                        bwork, brow)
            watch(diag, t, tension, h * math.sqrt(vx * vx + vy * vy) / rest, y_new, vx, vy, s_new, r, rho, eta,
                  lift_on)
            # the row of the step before this one (the stop-height row interpolates from it): copied to prev only when
            # it is about to be overwritten (a stride > 1) or dropped (thinning), else read from its row at the end
            n += 1
            row = (n + save - 1) // save
            if row >= out.shape[1] or row == last_row:
                for c in range(out.shape[0]):
                    prev[c] = out[c, last_row]
                prev_row = -1
                if row >= out.shape[1]:  # the buffer is full: thin it (a call only then, see the dispatch above)
                    row, save = row_for_step(out, n, save)
            else:
                prev_row = last_row
            last_row = row
            record(out, row, Recorded(t=t_new, x=x_new, y=y_new, vx=vx, vy=vy, drag_x=dsh - ctd * vx, drag_y=-cnd * vy,
                                      lift_y=fl, buoyancy_y=fb, basset_x=bx, basset_y=by, tension=ten_new,
                                      extension=extension(kind, gnew, rest), ax=ax, ay=ay, shear_rate=s_new,
                                      survival=surv))
            if h < diag[D_H_MIN]:
                diag[D_H_MIN] = h
            if h > diag[D_H_MAX]:
                diag[D_H_MAX] = h
            # shift the state
            for i in range(N_G):
                gm[i] = gn[i]
                gn[i] = gnew[i]
            vm[0] = vn[0]
            vm[1] = vn[1]
            vn[0] = vx
            vn[1] = vy
            ym = yn
            yn = y_new
            tension = ten_new
            h_prev = h
            t = t_new
            diag[D_T_NOW] = t
            if adaptive:
                for i in range(2):
                    mt[i] = mt[i + 1]
                    mx[i] = mx[i + 1]
                    my[i] = my[i + 1]
                    mT[i] = mT[i + 1]
                    mvx[i] = mvx[i + 1]
                    mvy[i] = mvy[i + 1]
                    for j in range(N_G):
                        mg[i, j] = mg[i + 1, j]
                for j in range(N_G):
                    mg[2, j] = gnew[j]
                mvx[2] = vx
                mvy[2] = vy
                mt[2] = t
                mx[2] = x_new
                my[2] = y_new
                mT[2] = ten_new
            n_since_restart += 1
            # stop tests
            if not all_finite(ten_new, x_new, y_new, vx + vy, dsh + fl + bx + by):
                stop = STOP_NONFINITE
                break
            if y_new <= stop_y:
                stop = STOP_WALL
                break
            if not adaptive and t_new >= t_max:
                stop = STOP_TIME
                break
            if adaptive:
                if err > diag[D_ERR_MAX]:
                    diag[D_ERR_MAX] = err
                h, err_prev = next_step(h, err, err_prev, ord_eff, n, n_since_restart, h_min, h_max)
                if landed:  # a kink of S(t): restart at first order, with a fresh error history
                    n_since_restart = 0
                    err_prev = 1.0
        else:
            if adaptive:
                diag[D_STEP_LIMIT] = 1.0
        if prev_row >= 0:
            for c in range(out.shape[0]):
                prev[c] = out[c, prev_row]
        diag[D_STEPS] = n
        diag[D_SAVE] = save
        return (n + save - 1) // save + 1, stop

    return run_loop
