"""What every stepping kernel does at every step, whatever it records (compiled, one implementation).

- :func:`row_for_step`: the output row of step n. The stride is chosen from the steps actually run: every step
  is kept until the buffer is full, then every other row is dropped and the stride doubles, so a long time limit
  that the run never reaches changes nothing (the last step is always kept).
- :func:`bond_step_rate_law`, :func:`bond_step_markov`: the bond's survival carried along every step (exact
  per-step hazard or matrix exponential, :func:`tetherflow.bonds.bond_advance`), never on thinned samples; one per
  bond kind, so that a loop compiles only its case's (:func:`tetherflow.engine.loop.loop_for`).
- :func:`watch`: the diagnostics of every step: the peak tension (lagged by one step, so that the row
  interpolated to the stop height can stand for the last step), the largest move per step, the largest particle
  Reynolds number and lift-validity ratio (physics.md §6).
- :func:`all_finite`: the test for a run that failed numerically.
"""

from __future__ import annotations

import math

from .._codes import (
    B_NSTATES,
    D_F_PREV,
    D_MAX_LIFT,
    D_MAX_MOVE,
    D_MAX_RE,
    D_PEAK_T,
    D_PEAK_TIME,
)
from .._jit import jit
from ..bonds.kernels import bond_advance_markov, bond_advance_rate_law, bond_force_of


@jit
def row_for_step(out, n, save):
    """(row, save): the row (sample) of ``out`` that step ``n`` goes to, thinning the buffer first if it is full.

    ``out`` is column-major, (N_COLS, rows): row k of the output is ``out[:, k]``. Row k holds step k*save (the
    newest row holds the latest step until the next boundary). When step n would need row ``out.shape[1]`` (even),
    rows 0, 2, 4, ... are kept and the stride doubles; the kept rows are then exactly the steps 0, 2 save, 4 save,
    ... .
    """
    row = (n + save - 1) // save
    if row >= out.shape[1]:
        m = out.shape[1]
        for c in range(out.shape[0]):
            k = 0
            for j in range(0, m, 2):
                out[c, k] = out[c, j]
                k += 1
        save *= 2
        row = (n + save - 1) // save
    return row, save


@jit
def bond_forces(bq, bq_prev, diag, ten_old, ten_new):
    """The start of a bond's step (:func:`bond_step_rate_law`, :func:`bond_step_markov`): keeps the state before it in
    ``bq_prev`` (the exact partial step to the stop height starts from it) and the force at its start in
    diag[D_F_PREV]; returns the forces on the bond (N) at the start and the end of the step (the tensions clipped to
    [0, 1 N], :func:`tetherflow.bonds.kernels.bond_force_of`)."""
    for i in range(bq.shape[0]):
        bq_prev[i] = bq[i]
    f1 = bond_force_of(ten_old)
    f2 = bond_force_of(ten_new)
    diag[D_F_PREV] = f1
    return f1, f2


@jit
def bond_step_rate_law(bq, bq_prev, diag, ten_old, ten_new, dt, bint, bsrc, bdst, blogk0, ba, bb, bwork, brow):
    """Advance a single-state bond (a rate law: the exact hazard) over one step (force = tension clipped to [0, 1 N],
    linear over the step); returns S. (:func:`bond_step_markov`'s arguments, so that the loop calls either alike.)"""
    f1, f2 = bond_forces(bq, bq_prev, diag, ten_old, ten_new)
    if not (math.isfinite(f1) and math.isfinite(f2)):
        return math.nan
    return bond_advance_rate_law(bq, f1, f2, dt, blogk0, ba, bb, bint[B_NSTATES], brow)


@jit
def bond_step_markov(bq, bq_prev, diag, ten_old, ten_new, dt, bint, bsrc, bdst, blogk0, ba, bb, bwork, brow):
    """Advance a Markov bond (the exact matrix exponential) over one step (force = tension clipped to [0, 1 N],
    linear over the step); returns S."""
    f1, f2 = bond_forces(bq, bq_prev, diag, ten_old, ten_new)
    if not (math.isfinite(f1) and math.isfinite(f2)):
        return math.nan
    return bond_advance_markov(bq, f1, f2, dt, bsrc, bdst, blogk0, ba, bb, bint[B_NSTATES], bwork, brow)


@jit
def watch(diag, t_old, ten_old, move, y, vx, vy, s, r, rho, eta, lift_on):
    """Fold one step into the diagnostics: peak of the previous step's tension, move per step, Re, lift ratio."""
    if ten_old > diag[D_PEAK_T] or not math.isfinite(diag[D_PEAK_T]):
        if math.isfinite(ten_old):
            diag[D_PEAK_T] = ten_old
            diag[D_PEAK_TIME] = t_old
    if not (move <= diag[D_MAX_MOVE]):
        diag[D_MAX_MOVE] = move
    wx = s * y - vx
    w = math.sqrt(wx * wx + vy * vy)
    re = rho * w * 2.0 * r / eta
    if not (re <= diag[D_MAX_RE]):
        diag[D_MAX_RE] = re
    if lift_on:
        nu = eta / rho
        scale = math.sqrt(nu / s) if s > 0.0 else math.inf
        if w > 0.0:
            scale = min(scale, nu / w)
        ratio = y / scale
        if not (ratio <= diag[D_MAX_LIFT]):
            diag[D_MAX_LIFT] = ratio


@jit
def all_finite(a, b, c, d, e):
    """True when all five values are finite."""
    return math.isfinite(a) and math.isfinite(b) and math.isfinite(c) and math.isfinite(d) and math.isfinite(e)
