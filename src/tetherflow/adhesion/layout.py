"""The layout of the many-bond loop's arrays (:mod:`tetherflow.adhesion.loop`): the indices of the float
parameters P, the integer switches I and the persistent state S, the accumulators of the motion, the bond table's
columns, the output rows and events, and the status codes of a chunk. Numbers only (a leaf of the adhesion
package): the packing (:mod:`tetherflow.adhesion.engine`), the compiled parts and the result read them here.
"""

from __future__ import annotations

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
