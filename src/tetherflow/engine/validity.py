"""Is a run valid (physics.md §6)? :func:`invalid_reasons` (failed numerically, or a model's range left grossly) and
:func:`validity_warnings` (left a little), from the diagnostics the loop kept over every step and the recorded
samples."""

from __future__ import annotations

import math

import numpy as np

from .. import constants as C
from ..result import Trajectory
from ..tethers import HelixPilus, Hookean, Stiff

__all__ = ["invalid_reasons", "validity_warnings"]


def invalid_reasons(traj: Trajectory, finite: bool | None = None) -> list[str]:
    """Why a run is invalid (physics.md §6): it failed numerically or left a model's range grossly. Empty if valid.

    Non-finite values anywhere; the particle Reynolds number or the lift-validity ratio above ten times their
    range (:data:`~tetherflow.constants.REYNOLDS_INVALID`, :data:`~tetherflow.constants.LIFT_INVALID_RATIO`);
    a step that does not resolve the motion (the centre moving more than
    :data:`~tetherflow.constants.MAX_MOVE_PER_STEP` of the rest distance, or a pilus uncoiling more than
    :data:`~tetherflow.constants.MAX_EXTENSION_JUMP` of its range, in one step); a tether solve that did not
    converge; a tension above :data:`~tetherflow.constants.MAX_TENSION_N`. ``finite=True``: the caller has already
    checked every value of ``traj.data`` finite (the engine does, while copying them out of its buffer).
    """
    sc = traj.scenario
    dg = traj.info.get("diagnostics", {})
    out = []
    # one sum per column first (NaN and inf propagate; an overflow only sends it to the exact test)
    if finite or math.isfinite(sum(float(np.add.reduce(v)) for v in traj.data.values())):
        bad = []
    else:
        bad = [k for k, v in traj.data.items() if not np.isfinite(v).all()]
    if traj.stop_reason == "non_finite" or bad:
        out.append(f"non_finite: the integration produced non-finite values ({', '.join(bad) or 'state'}); the "
                   "numbers of this run are not usable")
    re = dg.get("max_reynolds", 0.0)
    if not re <= C.REYNOLDS_INVALID:
        out.append(f"reynolds: the particle Reynolds number reaches {re:.3g}, more than {C.REYNOLDS_INVALID:g} "
                   "(ten times the range of the additive low-Re force model)")
    lr = dg.get("max_lift_ratio", 0.0)
    if sc.forces.lift and not lr <= C.LIFT_INVALID_RATIO:
        out.append(f"lift: y / min(nu/|w|, sqrt(nu/S)) reaches {lr:.3g}, more than {C.LIFT_INVALID_RATIO:g} "
                   "(ten times the range of the Cherukat-McLaughlin lift)")
    mv = dg.get("max_move_per_step", 0.0)
    limit = C.MAX_MOVE_PER_STEP
    if sc.forces.brownian:  # thermal motion: the rms thermal step (far-field D, both directions) must be resolved,
        # and the largest move may exceed the limit by the noise's extremes (7 rms: < 1e-11 per step)
        rms = math.sqrt(4 * sc.fluid.kbt_j * traj.info.get("dt_s", 0.0) / (
            6 * math.pi * sc.fluid.viscosity_pa_s * sc.cell.radius_m)) / sc.start_distance_m
        if not rms <= C.MAX_MOVE_PER_STEP:
            out.append(f"resolution: the thermal motion moves the cell {rms:.3g} (rms) of the tether's rest distance "
                       f"in one step (at most {C.MAX_MOVE_PER_STEP:g}): lower numerics.dt")
        limit += 7 * rms
    if not mv <= limit:
        out.append(f"resolution: the cell moves {mv:.3g} of the tether's rest distance in one step (at most "
                   f"{C.MAX_MOVE_PER_STEP:g}): the step does not resolve the motion; raise "
                   "numerics.steps_per_shear_time")
    du = dg.get("max_extension_jump", 0.0)
    if not du <= C.MAX_EXTENSION_JUMP:
        out.append(f"resolution: the pilus uncoils {du:.3g} of its range in one step (at most "
                   f"{C.MAX_EXTENSION_JUMP:g}): the step does not resolve it; raise numerics.steps_per_shear_time")
    nf = dg.get("solver_failures", 0)
    if nf:
        out.append(f"solver: the tether's tension solve did not converge in {nf} steps")
    if dg.get("step_limit"):
        out.append(f"steps: the adaptive run reached numerics.max_steps = {sc.numerics.max_steps:g} before its end: "
                   "raise it, or loosen numerics.rtol")
    nu = dg.get("step_underflow", 0)
    if nu:
        out.append(f"steps: {nu} steps were taken at the smallest adaptive step with their error above the tolerance "
                   "(the solution changes faster than the step can follow)")
    pk = traj.info.get("peak", [0.0, 0.0])[1]
    if math.isfinite(pk) and pk > C.MAX_TENSION_N:
        out.append(f"tension: the tether tension reaches {pk:.3g} N, more than {C.MAX_TENSION_N:g} N (no bond or "
                   "tether holds that: the inputs are far outside the model's range)")
    return out


def validity_warnings(traj: Trajectory, finite: bool | None = None) -> list[str]:
    """The checks of physics.md §6 as human-readable warnings (empty if every model stayed in range).
    ``finite=True``: the caller has already checked every value of ``traj.data`` finite."""
    with np.errstate(all="ignore"):
        return _validity_warnings(traj, finite)


def _validity_warnings(traj: Trajectory, finite: bool | None = None) -> list[str]:
    sc = traj.scenario
    w = []
    # a run that blew up (e.g. lift far outside its range) ends in non-finite samples: judge the finite part
    if finite:
        ok = np.ones(traj.t.size, dtype=bool)
    else:
        ok = np.isfinite(traj["y"]) & np.isfinite(traj["vx"]) & np.isfinite(traj["vy"]) & np.isfinite(traj.tension)
    if not ok.any():
        ok[0] = True
    # the loop keeps the largest Reynolds number and lift ratio of every step (>= those of the kept rows): the
    # rows are searched for where only when that maximum passes the threshold
    # (not for an extrapolated result, whose rows are combinations of two runs)
    dg = {} if "extrapolated" in traj.info else traj.info.get("diagnostics", {})
    if not dg.get("max_reynolds", math.inf) <= C.REYNOLDS_WARN:
        re = np.where(ok & np.isfinite(traj["reynolds"]), traj["reynolds"], -np.inf)
    else:
        re = np.array([-np.inf])
    if re.max() > C.REYNOLDS_WARN:
        i = int(np.argmax(re))
        w.append(
            f"reynolds: particle Reynolds number reaches {re[i]:.3g} at t = {traj.t[i]:.4g} s, above "
            f"{C.REYNOLDS_WARN:g}: the additive low-Re force model is outside its validated range"
        )
    if sc.forces.lift and not dg.get("max_lift_ratio", math.inf) <= C.LIFT_VALIDITY_RATIO:
        nu = sc.fluid.kinematic_viscosity_m2_s
        y = traj["y"]
        s = sc.flow.rate_at(traj.t)
        slip = np.hypot(s * y - traj["vx"], traj["vy"])
        with np.errstate(divide="ignore"):
            scale = np.minimum(np.where(slip > 0, nu / slip, np.inf), np.sqrt(nu / np.maximum(s, 1e-300)))
        with np.errstate(invalid="ignore", over="ignore"):
            ratio = np.where(ok, y / scale, -np.inf)
        if ratio.max() > C.LIFT_VALIDITY_RATIO:
            i = int(np.argmax(ratio))
            w.append(
                f"lift: y / min(nu/|w|, sqrt(nu/S)) reaches {ratio[i]:.3g} at t = {traj.t[i]:.4g} s (must stay "
                f"below {C.LIFT_VALIDITY_RATIO:g}): the Cherukat-McLaughlin lift is outside its range"
            )
    ten = traj.tension if finite else traj.tension[ok]
    if isinstance(sc.tether, Stiff | HelixPilus) and ten.min() < 0:
        neg = ten < 0
        i = int(np.argmin(ten))
        n_neg = int(np.count_nonzero(neg))
        first_pos = int(np.argmax(~neg)) if (~neg).any() else len(ten)
        if n_neg == first_pos:  # only at the start: the weight exceeds lift before the drag builds up
            w.append(
                f"start: the tether cannot hold the start position: it is in compression for the first {n_neg} "
                f"samples (down to {ten[i] * 1e12:.3g} pN, the cell's weight exceeds the lift before the drag "
                f"builds up); a real pilus would buckle"
            )
        else:
            w.append(
                f"compression: the tether is in compression for {n_neg} of {len(ten)} samples (down to "
                f"{ten[i] * 1e12:.3g} pN at t = {traj.t[i]:.4g} s); a real pilus would buckle"
            )
    if isinstance(sc.tether, Hookean):
        slack = traj["extension"] < 0
        if slack[1:].any():
            w.append(
                f"slack: the Hookean tether is slack (shorter than its natural length, no force) for "
                f"{int(np.count_nonzero(slack[1:]))} of {len(slack) - 1} samples"
            )
    if traj.stop_reason == "time_limit":
        w.append(f"time_limit: the cell did not reach the wall within {traj.end_time:.4g} s")
    if traj.stop_reason == "non_finite":
        i = int(np.argmin(ok)) if not ok.all() else len(ok) - 1
        w.append(
            f"non_finite: the integration produced a non-finite value at t = {traj.t[i]:.4g} s and stopped "
            f"(the last finite sample is at t = {traj.t[max(i - 1, 0)]:.4g} s)"
        )
    return w
