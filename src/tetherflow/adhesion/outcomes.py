"""What a many-bond run means: the outcome of a run, rolling velocity, pauses, bond lifetimes and bond numbers (the
state diagram of outcomes against shear rate and a bond parameter, in the spirit of Chang, Tees & Hammer 2000,
PNAS 97, 11262, is :mod:`tetherflow.adhesion.diagram`).

Every summary number comes from the motion itself: the compiled loop accumulates, at every step, the integrals a
summary needs (time bound, bond number and its square, height, shear rate, distance travelled while bound, tension
while bound, time paused, pauses begun; :data:`tetherflow.adhesion.layout.ACC_COLUMNS`) and snapshots them at the
settle time, at the first bond and when the last bond broke. How often the trajectory is sampled changes no
summary number (results without these accumulators, e.g. made by hand, are accumulated from their samples).

Classification of a run (thresholds in :class:`tetherflow.adhesion.spec.Outcomes`; these are tetherflow's
definitions, stated here, in the spirit of CTH 2000, not a copy of theirs). The observation window runs from
``settle_fraction`` x the duration, or from the first bond if that is later (from the first bond, or from the
start, if the run stopped before the settle time), to the end. With v the mean velocity over it and v_H the
hydrodynamic velocity of the same cell without bonds at its mean gap and shear:

- ``no_adhesion``: no bond during the window;
- ``detachment``: the cell was adherent (bound for at least ``bound_fraction`` of the window up to its last bond)
  and is unbound for the last ``detach_fraction`` of the run or more;
- where the flow cannot move the cell measurably over the window (v_H <= v_floor, below): ``firm_adhesion`` if it
  is bound for at least ``bound_fraction`` of the window, else ``transient_tethering`` (the velocity says nothing);
- ``firm_adhesion``: v < firm_fraction v_H;
- ``rolling``: bound for at least ``bound_fraction`` of the window and v < rolling_fraction v_H;
- ``transient_tethering``: anything else (bonds come and go, the cell mostly moves near v_H).

The velocity floor v_floor = max(sqrt(2 D T), l_bond) / T over a window of length T is the drift that cannot be
told from no drift: sqrt(2 D T) is the distance a Brownian cell diffuses along the wall in that time (D its
wall-corrected diffusivity at the mean gap, :func:`tetherflow.adhesion.hydro.parallel_diffusivity`; the model has
no Brownian motion, the real cell does), l_bond the reach of a bond (the longest base-ligand distance at which
bonds form), the distance the bonds' own mechanics can shift a held cell. At vanishing shear v_H falls below it and
a velocity ratio would compare noise with nothing; ``velocity_ratio`` is v / max(v_H, v_floor), always finite.

A step is "paused" when the velocity is below pause_fraction x v_H at its own gap and shear; a pause is a maximal
run of paused steps (the loop logs where each begins and ends: events EV_PAUSE, EV_RESUME); its part within the
window counts.
"""

from __future__ import annotations

import math

import numpy as np

from . import layout as L
from .hydro import free_velocity, parallel_diffusivity
from .loop import accumulate_samples

#: The outcomes, in order of their codes.
OUTCOMES = ("no_adhesion", "transient_tethering", "rolling", "firm_adhesion", "detachment")

#: Scalar summary quantities of a run: name -> (units, description). NaN (or "invalid") for an invalid run.
SUMMARY_QUANTITIES = {
    "outcome": ("", "no_adhesion, transient_tethering, rolling, firm_adhesion or detachment ('invalid' if invalid)"),
    "outcome_code": ("1", "index of the outcome in OUTCOMES (-1 if invalid)"),
    "mean_velocity_m_s": ("m/s", "mean velocity along the flow over the observation window (distance / time)"),
    "window_start_s": ("s", "start of the observation window"),
    "free_velocity_m_s": ("m/s", "hydrodynamic velocity of the cell without bonds at its mean gap and shear"),
    "velocity_floor_m_s": ("m/s", "smallest drift told from none over the window: max(sqrt(2 D T), bond reach) / T"),
    "velocity_ratio": ("1", "mean velocity / max(free velocity, velocity floor)"),
    "rolling_velocity_m_s": ("m/s", "distance travelled while bound / time bound, over the window"),
    "rotation_ratio": ("1", "a x angle turned / distance travelled over the window (1 = rolling without slip)"),
    "fraction_bound": ("1", "fraction of the window with at least one bond"),
    "mean_bonds": ("1", "time-averaged number of bonds over the window"),
    "std_bonds": ("1", "standard deviation of the number of bonds over the window"),
    "max_bonds": ("1", "largest number of bonds"),
    "bonds_formed": ("1", "bonds formed during the run"),
    "bonds_ruptured": ("1", "bonds broken during the run"),
    "mean_bond_lifetime_s": ("s", "mean lifetime of the bonds that broke"),
    "median_bond_lifetime_s": ("s", "median lifetime of the bonds that broke"),
    "mean_pause_s": ("s", "mean duration of the pauses in the window"),
    "n_pauses": ("1", "number of pauses in the window"),
    "fraction_paused": ("1", "fraction of the window paused"),
    "mean_gap_m": ("m", "mean gap over the window"),
    "mean_force_bonded_n": ("N", "mean largest bond tension while bound, over the window"),
}


def _free(res):
    sc = res.scenario
    return free_velocity(res.data["y"], sc.cell.radius_m, sc.fluid.viscosity_pa_s, res.data["shear_rate"],
                         parallel=sc.forces.parallel)


def sample_states(res) -> np.ndarray:
    """Per-sample state: 0 free (no bond), 1 bound and moving, 2 bound and paused (module docstring)."""
    nb = np.asarray(res.data["n_bonds"])
    vf = _free(res)
    with np.errstate(invalid="ignore"):
        paused = np.asarray(res.data["vx"]) < res.spec.outcomes.pause_fraction * np.abs(vf)
    return np.where(nb > 0, np.where(paused, 2, 1), 0).astype(np.int64)


def accumulators(res) -> dict:
    """The run's accumulators of the motion: row ("now" = the end, "settle", "first_bond", "unbound") -> column
    (:data:`tetherflow.adhesion.layout.ACC_COLUMNS`) -> value. From the loop (every step) when the result carries
    them; else accumulated from the samples (each sample interval one step)."""
    acc = res.info.get("accumulators")
    if acc is not None:
        return acc
    d = res.data
    t = np.ascontiguousarray(d["t"], dtype=float)
    arr = np.zeros((L.N_ACC, L.N_A))
    arr[L.ACC_NOW, L.A_T] = t[0]
    arr[L.ACC_NOW, L.A_X] = float(d["x"][0])
    arr[L.ACC_NOW, L.A_TH] = float(d["angle"][0])
    nb = np.ascontiguousarray(d["n_bonds"], dtype=np.int64)
    if nb[0] > 0:
        arr[L.ACC_FIRST] = arr[L.ACC_NOW]
        arr[L.ACC_FIRST, L.A_TAKEN] = 1.0
    with np.errstate(invalid="ignore"):
        paused = np.ascontiguousarray(np.asarray(d["vx"]) < res.spec.outcomes.pause_fraction * np.abs(_free(res)))

    def col(name):
        return np.ascontiguousarray(d[name], dtype=float) if name in d else np.zeros(t.size)

    accumulate_samples(t, col("x"), col("angle"), col("y"), col("shear_rate"), nb, col("max_tension"), paused,
                         res.spec.outcomes.settle_fraction * res.spec.numerics.duration_s, arr)
    return {row: {c: float(arr[i, j]) for j, c in enumerate(L.ACC_COLUMNS)} for i, row in enumerate(L.ACC_ROWS)}


def _window(res):
    """(the accumulator row at the start of the observation window, the row at its end): module docstring."""
    acc = accumulators(res)
    now, settle, first = acc["now"], acc["settle"], acc["first_bond"]
    t_end = now["t"]
    st = res.spec.start
    start = {c: 0.0 for c in L.ACC_COLUMNS}
    start.update({"x": st.x_m, "angle": st.angle_rad, "taken": 1.0})
    has_first = first["taken"] and first["t"] < t_end
    if has_first and (not settle["taken"] or first["t"] > settle["t"]):
        return first, now
    if settle["taken"] and settle["t"] < t_end:
        return settle, now
    return (first if has_first else start), now


def pauses(res) -> np.ndarray:
    """Durations (s) of the pauses in the observation window, the part of each within it (a pause in progress when
    the window opens counts from there): from the loop's pause events (every step), so that their number and total
    are the summary's n_pauses and fraction_paused; as the samples show them for results without those events."""
    w0, now = _window(res)
    if res.info.get("pause_events"):
        typ = np.asarray(res.events.get("type", []))
        te = np.asarray(res.events.get("t", []))
        sel = (typ == L.EV_PAUSE) | (typ == L.EV_RESUME)
        out, start = [], (w0["t"] if w0["paused_now"] else None)
        for ty, tt in zip(typ[sel], te[sel], strict=True):
            if ty == L.EV_PAUSE:
                start = max(float(tt), w0["t"])
            elif start is not None:
                if tt > w0["t"]:
                    out.append(float(tt) - start)
                start = None
        if start is not None and now["paused_now"]:
            out.append(now["t"] - start)
        return np.asarray([d for d in out if d > 0])
    vf = _free(res)
    with np.errstate(invalid="ignore"):
        p = (np.asarray(res.data["vx"]) < res.spec.outcomes.pause_fraction * np.abs(vf)) & \
            (np.asarray(res.data["t"]) >= w0["t"] - 1e-15)
    dt = res.spec.numerics.sample_interval_s
    out = []
    run = 0
    for v in p:
        if v:
            run += 1
        elif run:
            out.append(run * dt)
            run = 0
    if run:
        out.append(run * dt)
    return np.asarray(out)


def bond_lifetimes(res) -> np.ndarray:
    """Lifetimes (s) of the bonds that broke during the run (bonds still bound at the end are censored: left out)."""
    b = res.bonds
    if len(b.get("serial", [])) == 0:
        return np.zeros(0)
    ok = np.isfinite(b["t_ruptured"])
    return np.asarray(b["t_ruptured"][ok] - b["t_formed"][ok])


def bond_reach_m(res) -> float:
    """The longest base-ligand distance at which a bond forms (the linker's formation reach, m; a pilus adds its
    largest uncoiled length)."""
    ln = res.info.get("linker")
    if ln is None:
        from .linker import linker_numbers

        ln = linker_numbers(res.spec)
    reach = float(ln["reach"])
    if res.spec.linker.kind == "helix":
        reach += float(res.spec.linker.pilus.u_max_m)
    return reach


def classify(res) -> str:
    """The outcome of a run (module docstring); "invalid" for an invalid run."""
    if not res.is_valid:
        return "invalid"
    return _classify(res, _stats(res))


def _classify(res, s) -> str:
    o = res.spec.outcomes
    if s["bound_in_window"] == 0:
        return "no_adhesion"
    t_end = s["t_end"]
    if s["ever_bound"] and s["t_last_unbound_since"] is not None and \
            t_end - s["t_last_unbound_since"] >= o.detach_fraction * t_end and \
            s["fraction_bound_before_last"] >= o.bound_fraction:
        return "detachment"
    if not abs(s["v_free"]) > s["v_floor"]:  # the flow cannot move the cell measurably: the bonds decide
        return "firm_adhesion" if s["fraction_bound"] >= o.bound_fraction else "transient_tethering"
    r = s["mean_v"] / s["v_free"]
    if r < o.firm_fraction:
        return "firm_adhesion"
    if s["fraction_bound"] >= o.bound_fraction and r < o.rolling_fraction:
        return "rolling"
    return "transient_tethering"


def _stats(res) -> dict:
    d = res.data
    w0, now = _window(res)
    sc = res.scenario
    a = sc.cell.radius_m
    t0, t_end = float(w0["t"]), float(now["t"])
    span = t_end - t0

    def diff(c):
        return float(now[c] - w0[c])

    if span > 0:
        mean_v = diff("x") / span
        ybar = diff("y") / span
        sbar = diff("shear_rate") / span
    else:  # a window of no length (a run stopped at once): the final state
        mean_v, ybar, sbar = float(d["vx"][-1]), float(d["y"][-1]), float(d["shear_rate"][-1])
    # the free cell under the run's own force model (a "stokes" variant has no wall corrections: fuzz finding
    # adh_stokes_free_velocity, the ratio was 2.3 against the wall-corrected free sphere)
    vfree = float(free_velocity(ybar, a, sc.fluid.viscosity_pa_s, sbar, parallel=sc.forces.parallel))
    dif = parallel_diffusivity(ybar, a, sc.fluid.viscosity_pa_s, res.spec.kinetics.kbt_j, parallel=sc.forces.parallel)
    vfloor = max(math.sqrt(2.0 * dif * span), bond_reach_m(res)) / span if span > 0 else math.inf
    tb = diff("bound")
    nb = np.asarray(d["n_bonds"])
    ever = bool(res.info.get("max_bonds", 0) > 0 or (nb > 0).any() or len(res.bonds.get("serial", [])) > 0)
    unbound_since = None
    before = 0.0
    unb = accumulators(res)["unbound"]
    if nb[-1] == 0 and ever and unb["taken"]:
        unbound_since = float(unb["t"])
        before = (unb["bound"] - w0["bound"]) / (unbound_since - t0) if unbound_since > t0 else 0.0
    ev_t = np.asarray(res.events.get("t", []))
    formed_in_window = np.count_nonzero((np.asarray(res.events.get("type", [])) == 0) & (ev_t >= t0))
    dx = diff("x")
    mean_nb = diff("n_bonds") / span if span > 0 else float(nb[-1])
    var_nb = diff("n_bonds_sq") / span - mean_nb**2 if span > 0 else 0.0
    # pauses begun in the window, and one in progress when it opens; with the loop's pause events, their count
    n_p = float(len(pauses(res))) if res.info.get("pause_events") else diff("pauses") + float(w0["paused_now"])
    paused = diff("paused")
    return {
        "t0": t0, "t_end": t_end, "mean_v": float(mean_v), "v_free": vfree, "v_floor": float(vfloor),
        "velocity_ratio": float(mean_v / max(abs(vfree), vfloor)),
        # a fraction of the window: the accumulated bound time and the window's length are sums of the same steps
        # in different orders, so their ratio can pass 1 by rounding (1.0000000000000058 was printed)
        "fraction_bound": min(1.0, max(0.0, tb / span)) if span > 0 else float(nb[-1] > 0),
        "bound_in_window": float(tb > 0) + int(formed_in_window),
        "ever_bound": ever, "t_last_unbound_since": unbound_since,
        "fraction_bound_before_last": min(1.0, max(0.0, float(before))),
        "rolling_v": diff("x_bound") / tb if tb > 0 else math.nan,
        "rotation_ratio": a * diff("angle") / dx if dx != 0 else math.nan,
        "mean_bonds": float(mean_nb), "std_bonds": math.sqrt(max(var_nb, 0.0)),
        "max_bonds": float(res.info.get("max_bonds", np.max(nb))), "mean_gap": float(ybar - a),
        "mean_force": diff("tension_bound") / tb if tb > 0 else math.nan,
        "n_pauses": n_p, "paused_s": paused,
    }


def summarize(res) -> dict:
    """The scalar summary quantities (:data:`SUMMARY_QUANTITIES`) of a run; numbers NaN for an invalid run."""
    if not res.is_valid:
        out = {k: math.nan for k in SUMMARY_QUANTITIES}
        out["outcome"] = "invalid"
        out["outcome_code"] = -1
        return out
    s = _stats(res)
    life = bond_lifetimes(res)
    outcome = _classify(res, s)
    span = s["t_end"] - s["t0"]
    return {
        "outcome": outcome,
        "outcome_code": OUTCOMES.index(outcome),
        "mean_velocity_m_s": s["mean_v"],
        "window_start_s": s["t0"],
        "free_velocity_m_s": s["v_free"],
        "velocity_floor_m_s": s["v_floor"],
        "velocity_ratio": s["velocity_ratio"],
        "rolling_velocity_m_s": s["rolling_v"],
        "rotation_ratio": s["rotation_ratio"],
        "fraction_bound": s["fraction_bound"],
        "mean_bonds": s["mean_bonds"],
        "std_bonds": s["std_bonds"],
        "max_bonds": s["max_bonds"],
        "bonds_formed": float(res.info.get("bonds_formed", 0)),
        "bonds_ruptured": float(res.info.get("bonds_ruptured", 0)),
        "mean_bond_lifetime_s": float(np.mean(life)) if life.size else math.nan,
        "median_bond_lifetime_s": float(np.median(life)) if life.size else math.nan,
        "mean_pause_s": s["paused_s"] / s["n_pauses"] if s["n_pauses"] > 0 else 0.0,
        "n_pauses": float(s["n_pauses"]),
        "fraction_paused": s["paused_s"] / span if span > 0 else 0.0,
        "mean_gap_m": s["mean_gap"],
        "mean_force_bonded_n": s["mean_force"],
    }
