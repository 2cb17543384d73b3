"""How a scenario is run: :func:`simulate` packs it (:mod:`.packing`), runs the compiled loop (:mod:`.loop`) once,
or refined until two runs agree (numerics.rtol), or twice for Richardson extrapolation, and returns a
:class:`~tetherflow.result.Trajectory` judged by :mod:`.validity`."""

from __future__ import annotations

import math
import threading
import time
from dataclasses import replace

import numpy as np

from .. import _codes as K
from .. import constants as C
from ..bonds import Bond, bond_force_of
from ..bonds.kernels import bond_advance_markov, bond_advance_rate_law
from ..columns import N_UNBONDED, NAMES, RECORDED, columns, derive
from ..result import Trajectory
from ..scenario import Scenario
from ..validation import ParameterError
from .bundles import BondCarry, FlowTable, HistoryWork, Model, Recording
from .forces import masses
from .loop import loop_for, specialisation
from .packing import bond_arrays, breakpoints, history_buffers, pack, shear_table
from .record import copy_rows_finite
from .schemes import REGISTRY as SCHEMES
from .timescales import check_cost, cost, natural_time_s, time_scales, time_step
from .validity import invalid_reasons, validity_warnings

__all__ = ["richardson", "simulate", "specialisation_of"]

#: Rows of the loop's output buffer (tetherflow.columns.RECORDED).
N_RECORDED = len(RECORDED)
#: Columns of a trajectory that _finish_at_stop_height reads, by their place in tetherflow.columns.TRAJECTORY.
_T, _Y, _TEN, _SURV = (NAMES.index(n) for n in ("t", "y", "tension", "survival"))
#: Which columns of a trajectory (with, and without a bond) are derived after the run.
_DERIVED = {b: np.array([c.derive is not None for c in columns(b)]) for b in (False, True)}


def specialisation_of(scenario: Scenario, bond=None) -> tuple:
    """The loop specialisation (:func:`tetherflow.engine.loop.specialisation`: tether kind, bond kind, history mode,
    adaptive steps) that a run of ``scenario`` with ``bond`` compiles and runs."""
    _, f, _ = pack(scenario, 1.0, 1.0)
    return specialisation(f, bond_arrays(bond)[0])


def _derived_finite(out, with_bond: bool) -> bool:
    """Whether every derived column of ``out`` (the recorded ones are checked as they are copied) is finite."""
    return bool(np.isfinite(out[_DERIVED[with_bond]]).all())


def simulate(scenario: Scenario, bond=None, *, progress=None) -> Trajectory:
    """Integrate one scenario from the start position (physics.md §1) to the wall or the time limit.

    With a ``bond`` (a :class:`~tetherflow.bonds.Bond`) its survival under the force on the bond (the tension,
    compression clipped to 0) is carried along every step (``traj.survival``), exactly as
    :meth:`Bond.survival` would compute it on the full history, whatever is recorded. The peak tension is likewise
    taken over every step.

    The cost is checked before any work (:func:`check_cost`). A run that leaves a model's range grossly or fails
    numerically comes back with ``status == "invalid"`` and the reasons in ``traj.invalid`` (its peak and survival
    are then NaN); leaving it a little is a warning in ``traj.warnings``.

    ``progress``: a callable ``progress(fraction)`` called about ten times a second with the simulated time over
    the time limit (the loop runs in a thread and releases the GIL), and with 1.0 at the end.

    With ``numerics.rtol`` set and uniform steps, the step is refined (steps per unit doubled) until two
    successive runs agree in tether force to ``rtol`` relative to the peak (the error estimated for the scheme's
    order); if ``max_steps_per_shear_time`` (or ``max_steps``) is reached first, the result carries a
    ``convergence`` warning. With ``numerics.adaptive`` the step is error-controlled within one run instead.
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"simulate() takes a Scenario, got {type(scenario).__name__}")
    if bond is not None and not isinstance(bond, Bond):
        raise ParameterError(f"bond = {bond!r} is not a Bond (tetherflow.bonds)")
    if progress is not None and not callable(progress):
        raise ParameterError(f"progress = {progress!r} is not callable")
    check_cost(scenario)
    num = scenario.numerics
    if num.adaptive or (num.rtol is None and not num.extrapolate):
        return _simulate_once(scenario, bond, progress=progress)
    n = num.steps_per_shear_time
    p = SCHEMES[num.scheme].accuracy
    coarse = _simulate_once(scenario, bond, progress=progress)
    while True:
        # with extrapolation the fine run keeps every other sample of a long run, so its rows stay aligned
        save = 2 * coarse.info["save_every"] if num.extrapolate else None
        fine_sc = scenario.replace(numerics=replace(num, steps_per_shear_time=2 * n))
        fine = _simulate_once(fine_sc, bond, save_every=save, progress=progress)
        if num.rtol is None:
            break
        err = _relative_difference(coarse, fine) / (2**p - 1)
        fine.info["convergence"] = {"rtol": num.rtol, "estimated_rel_error": err, "steps_per_shear_time": 2 * n}
        if err <= num.rtol:
            break
        next_sc = scenario.replace(numerics=replace(num, steps_per_shear_time=4 * n))
        if 4 * n > num.max_steps_per_shear_time or cost(next_sc)["steps"] > num.max_steps:
            fine.warnings.append(
                f"convergence: estimated relative error of the tether force {err:.2g} exceeds rtol = {num.rtol:g} "
                f"at {2 * n} steps per natural time unit (max_steps_per_shear_time = "
                f"{num.max_steps_per_shear_time}, max_steps = {num.max_steps:g}; or use adaptive = true)"
            )
            break
        coarse, n = fine, 2 * n
    return richardson(coarse, fine) if num.extrapolate else fine


def richardson(coarse: Trajectory, fine: Trajectory) -> Trajectory:
    """Richardson extrapolation of two runs with steps dt and dt/2 on the coarse time grid: (2^p fine - coarse) /
    (2^p - 1) for a scheme of order p (2 fine - coarse for euler, (4 fine - coarse)/3 for bdf2).

    Every column is combined, including the final sample when both runs stop at the wall (its time is
    extrapolated too). Long runs that keep every k-th sample are combined on their common samples (the fine run
    must keep every 2k-th step, as :func:`simulate` arranges). The peak is the largest combined sample; the
    survival is clipped to [0, 1].
    """
    step, rem = divmod(2 * coarse.info.get("save_every", 1), fine.info.get("save_every", 1))
    if rem or step < 1:
        fine.warnings.append("extrapolate: skipped, the two runs keep different samples (fine run returned)")
        return fine
    q = 2.0 ** SCHEMES[coarse.scenario.numerics.scheme].accuracy
    wall = coarse.stop_reason == "wall" and fine.stop_reason == "wall"
    nc = len(coarse.t) - (1 if coarse.stop_reason == "wall" else 0)
    nf = len(fine.t) - (1 if fine.stop_reason == "wall" else 0)
    m = min(nc, (nf - 1) // step + 1)
    data = {}
    for name, c in coarse.data.items():
        f = fine.data[name]
        rows = [(q * f[: step * m : step] - c[:m]) / (q - 1.0)]
        if wall and m == nc and nf > step * (m - 1):
            rows.append(np.array([(q * f[-1] - c[-1]) / (q - 1.0)]))
        data[name] = np.concatenate(rows)
    if data["t"].size > m and not data["t"][-1] > data["t"][m - 1]:
        data = {k: v[:m] for k, v in data.items()}
    if "survival" in data:
        data["survival"] = np.clip(data["survival"], 0.0, 1.0)
    stop = fine.stop_reason if data["t"].size > m or not wall else "time_limit"
    info = dict(fine.info)
    info["extrapolated"] = {"steps_per_shear_time": [coarse.scenario.numerics.steps_per_shear_time,
                                                      fine.scenario.numerics.steps_per_shear_time]}
    i = int(np.nanargmax(data["tension"])) if np.isfinite(data["tension"]).any() else 0
    info["peak"] = [float(data["t"][i]), float(data["tension"][i])]
    traj = Trajectory(data=data, scenario=coarse.scenario, stop_reason=stop, info=info, bond=fine.bond)
    traj.warnings.extend(validity_warnings(traj))
    traj.warnings.extend(w for w in fine.warnings if w.startswith("convergence"))
    traj.invalid = sorted(set(coarse.invalid) | set(fine.invalid), key=(coarse.invalid + fine.invalid).index)
    traj.status = "invalid" if traj.invalid else "ok"
    return traj


def _relative_difference(a: Trajectory, b: Trajectory) -> float:
    """Largest tension difference between two runs on a common time grid, relative to the larger peak."""
    t_end = min(a.end_time, b.end_time)
    t = np.linspace(0.0, t_end, 4001)
    with np.errstate(invalid="ignore"):
        scale = max(np.nanmax(np.abs(a.tension)), np.nanmax(np.abs(b.tension)), 1e-300)
        d = np.abs(np.interp(t, a.t, a.tension) - np.interp(t, b.t, b.tension))
    return float(np.max(d) / scale) if np.isfinite(d).all() else math.inf

def _simulate_once(scenario: Scenario, bond=None, save_every: int | None = None, progress=None) -> Trajectory:
    num = scenario.numerics
    dt, t_max = time_step(scenario)
    p, f, tp = pack(scenario, dt, t_max)
    n_max = int(num.max_steps) if num.adaptive else int(math.ceil(t_max / dt - 1e-9))
    st, sv = shear_table(scenario)
    breaks = breakpoints(scenario, t_max) if num.adaptive else np.zeros(0)
    f[K.F_NBREAK] = breaks.size
    save0 = max(1, int(save_every or 1))
    f[K.F_SAVE] = save0
    n_rows = min(-(-n_max // save0) + 2, C.MAX_SAVED_ROWS)
    cap = n_rows + (n_rows % 2)
    h_min = p[K.P_HMIN] if num.adaptive else dt
    *hist, n_modes = history_buffers(scenario, n_max, h_min, t_max)
    bint, bsrc, bdst, blogk0, ba, bb, bq = bond_arrays(bond)
    bq_prev = bq.copy()
    diag = np.zeros(K.N_DIAG)
    diag[K.D_PEAK_T] = -math.inf
    diag[K.D_PEAK_TIME] = math.nan
    prev = np.zeros(N_RECORDED)
    with_bond = bond is not None
    out, own = _scratch(cap, shared=progress is None)
    try:
        args = (Model(p, f, tp), FlowTable(st, sv, breaks), HistoryWork(*hist),
                BondCarry(bint, bsrc, bdst, blogk0, ba, bb, bq, bq_prev), Recording(out, prev, diag))
        loop = loop_for(*specialisation(f, bint))  # compiled for this case's tether, bond and history only
        t0 = time.perf_counter()
        with np.errstate(all="ignore"):
            rows, stop = _run(loop, args, diag, t_max, progress)
        wall = time.perf_counter() - t0
        # out of the buffer into one contiguous block, checked finite on the way (one pass)
        recorded = np.empty((N_RECORDED, rows))
        finite = copy_rows_finite(out, recorded, N_RECORDED if with_bond else N_UNBONDED)
    finally:
        if own:
            _SCRATCH.busy = False
    # every column of the trajectory (tetherflow.columns): the recorded ones and those derived from them
    m_eff, m_add = masses(p, f)
    consts = {"r": p[K.P_R], "rho": p[K.P_RHOF], "eta": p[K.P_ETA], "m_eff": m_eff, "m_add": m_add}
    out = derive(recorded, consts, with_bond)
    names = tuple(c.name for c in columns(with_bond))
    finite = finite and _derived_finite(out, with_bond)
    steps = int(diag[K.D_STEPS])
    if stop == K.STOP_WALL and steps >= 1:
        prev_row = derive(prev[:, None], consts, with_bond)[:, 0]
        finite = _finish_at_stop_height(out, prev_row, p[K.P_STOPY], bond, bq_prev, diag) and finite
    data = {name: out[i] for i, name in enumerate(names)}
    reason = K.STOP_REASONS[int(stop)]
    last_t, last_f = float(out[_T, -1]), float(out[_TEN, -1])
    pk_t, pk_f = float(diag[K.D_PEAK_TIME]), float(diag[K.D_PEAK_T])
    if not pk_f >= last_f and math.isfinite(last_f):
        pk_t, pk_f = last_t, last_f
    info = {"dt_s": dt, "t_max_s": t_max, "steps": steps, "save_every": int(diag[K.D_SAVE]),
            "kernel_seconds": wall, "history": num.history, "scheme": num.scheme, "adaptive": num.adaptive,
            "n_exp_modes": n_modes, "time_scales_s": time_scales(scenario), "time_unit_s": natural_time_s(scenario),
            "peak": [pk_t, pk_f],
            "diagnostics": {"max_move_per_step": float(diag[K.D_MAX_MOVE]), "max_extension_jump": float(
                diag[K.D_MAX_DU]), "solver_failures": int(diag[K.D_SOLVER_FAIL]),
                "max_reynolds": float(diag[K.D_MAX_RE]), "max_lift_ratio": float(diag[K.D_MAX_LIFT]),
                "rejected_steps": int(diag[K.D_REJECTED]), "smallest_step_s": float(diag[K.D_H_MIN]),
                "largest_step_s": float(diag[K.D_H_MAX]), "largest_error": float(diag[K.D_ERR_MAX]),
                "step_underflow": int(diag[K.D_STEP_UNDERFLOW]), "step_limit": bool(diag[K.D_STEP_LIMIT])}}
    if bond is not None:
        info["bond"] = bond.name
    traj = Trajectory(data=data, scenario=scenario, stop_reason=reason, info=info, bond=bond)
    traj.warnings.extend(validity_warnings(traj, finite=finite))
    traj.invalid = invalid_reasons(traj, finite=finite)
    traj.status = "invalid" if traj.invalid else "ok"
    return traj


#: Spare samples at the end of each series' row of the output buffer, so that the rows' starts are not a power
#: of two bytes apart (20 write streams that far apart share cache sets and evict each other).
OUT_PAD = 24


_SCRATCH = threading.local()


def _scratch(cap: int, shared: bool = True) -> tuple[np.ndarray, bool]:
    """The loop's (N_RECORDED, cap) output buffer, column-major: this thread's scratch, reused from run to run (fresh
    memory costs its first touch, ~4 ms per 16 MB here; the scratch is touched once per thread), never zero-filled
    (the loop writes every row it returns). A trajectory's columns are copied out of it. A run started while the
    scratch is in use gets a buffer of its own, and so does a run with a progress callback (its loop runs in a
    thread of its own, which goes on writing if the callback raises, e.g. on Ctrl-C). Returns (buffer, whether it
    is the scratch, which the caller releases: ``_SCRATCH.busy = False``)."""
    if not shared or getattr(_SCRATCH, "busy", False):
        return np.empty((N_RECORDED, cap + OUT_PAD))[:, :cap], False
    buf = getattr(_SCRATCH, "buf", None)
    if buf is None or buf.shape[1] < cap + OUT_PAD:
        buf = np.empty((N_RECORDED, cap + OUT_PAD))
        _SCRATCH.buf = buf
    _SCRATCH.busy = True
    return buf[:, :cap], True


#: How often a progress callback is called while the loop runs, s.
PROGRESS_INTERVAL_S = 0.1


def _run(run_loop, args, diag, t_max, progress):
    """Run the loop (a compiled specialisation of engine.loop); with a progress callback, in a thread (the loop
    releases the GIL) while this one reports diag[D_T_NOW] / t_max."""
    if progress is None:
        return run_loop(*args)
    box = {}

    def work():
        try:
            box["out"] = run_loop(*args)
        except BaseException as e:  # pragma: no cover - the loop does not raise
            box["err"] = e

    th = threading.Thread(target=work, daemon=True)
    th.start()
    while th.is_alive():
        th.join(PROGRESS_INTERVAL_S)
        progress(min(1.0, float(diag[K.D_T_NOW]) / t_max if t_max > 0 else 1.0))
    if "err" in box:  # pragma: no cover
        raise box["err"]
    progress(1.0)
    return box["out"]


def _finish_at_stop_height(out, prev, stop_y, bond, bq_prev, diag):
    """Replace the last row (the step that crossed y = 1.2 r) by the linear interpolation between the step before
    it (``prev``) and it, at the exact stop height; the bond's survival over that partial step is exact."""
    b = out[:, -1].copy()
    dy = prev[_Y] - b[_Y]
    if not dy > 0:
        return True
    frac = (prev[_Y] - stop_y) / dy
    row = prev + frac * (b - prev)
    if bond is not None:
        src, dst, log_k0, a, bb, n_states, markov, _ = bond.kernel_arrays()
        q = bq_prev.copy()
        h = row[_T] - prev[_T]
        if h > 0:
            W = np.zeros((n_states + 1, n_states + 1))
            f1, f2 = diag[K.D_F_PREV], bond_force_of(row[_TEN])
            if markov:  # (the kernel of the bond's kind only, as the loop: the other is not compiled)
                row[_SURV] = bond_advance_markov(q, f1, f2, h, src, dst, log_k0, a, bb, n_states, W, np.zeros(src.size))
            else:
                row[_SURV] = bond_advance_rate_law(q, f1, f2, h, log_k0, a, bb, n_states, np.zeros(src.size))
        else:
            row[_SURV] = prev[_SURV]
    out[:, -1] = row
    return bool(np.isfinite(row).all())
