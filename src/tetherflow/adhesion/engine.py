"""How a many-bond run is packed for the compiled loop (:mod:`.loop`), run chunk by chunk, and returned as an
:class:`~tetherflow.adhesion.result.AdhesionResult`.

:func:`simulate_adhesion` is the public entry; :func:`run_adhesion` is the same as a pure function of a case and a
seed (what a sweep worker calls). Same seed, same numbers: every random stream (receptor placement, the wall's
ligands, the thresholds of the kinetics) is derived from the seed through :class:`numpy.random.SeedSequence`.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..channel import check_fits
from ..engine.packing import pack_forces, shear_table
from ..engine.schemes import REGISTRY as SCHEMES
from ..hydro.expsum import sqrt_kernel_modes
from ..hydro.history import basset_prefactor
from ..scenario import ChamberFlow, Scenario
from ..validation import ParameterError, check_int
from . import defaults as D
from . import layout as L
from . import thermal  # thermal motion (issue 22)
from .geometry import LIG_CONTINUUM, NO_TILE, receptor_arrays, receptor_positions, site_position, tile_layout
from .hydro import DEFECT_NONE, free_motion
from .kinetics import bond_force_magnitude, linker_energy_force, unbinding_terms
from .linker import linker_numbers
from .loop import run_chunk
from .mechanics import bond_forces
from .result import AdhesionResult
from .spec import LIGAND_PLACEMENTS, MOTIONS, AdhesionCase, AdhesionSpec

__all__ = ["check_case", "check_cost", "cost", "run_adhesion", "simulate_adhesion"]

#: Largest seed accepted (the streams are 64-bit).
SEED_MAX = 2**63 - 1


#: Where the many-bond loop reads the force model's switches and model choices (engine.packing.pack_forces).
FORCE_SWITCHES = {"parallel": L.I_PAR, "normal": L.I_NORM, "lift": L.I_LIFT, "buoyancy": L.I_BUOY, "basset": L.I_BASSET,
                  "basset_integrand": L.I_BINT, "basset_wall": L.I_BWALL, "inertia": L.I_INERTIA,
                  "added_mass": L.I_ADDED}


def _seeds(seed: int):
    ss = np.random.SeedSequence(seed)
    kids = ss.spawn(5)  # thermal motion (issue 22): a fifth child; the first four are those of spawn(4)
    return {"receptors": kids[0], "kinetics": kids[1], "wall": kids[2], "thresholds": kids[3], "thermal": kids[4]}


def _check_case(scenario, spec, seed):
    if not isinstance(scenario, Scenario):
        raise ParameterError(f"scenario = {scenario!r} is not a Scenario")
    if not isinstance(spec, AdhesionSpec):
        raise ParameterError(f"spec = {spec!r} is not an AdhesionSpec")
    seed = check_int("seed", seed, ge=0, le=SEED_MAX)
    a = scenario.cell.radius_m
    if spec.numerics.stop_height_m is not None and spec.numerics.stop_height_m >= a + spec.start.gap_m:
        raise ParameterError(f"numerics.stop_height_m = {spec.numerics.stop_height_m:g} m is out of range: must be "
                             f"below the start height {a + spec.start.gap_m:g} m")
    if isinstance(scenario.flow, ChamberFlow):  # the many-bond cell's top, not the scenario's placeholder tether's
        check_fits(scenario.flow.channel, 2 * a + spec.start.gap_m,
                   "the cell's top above the wall (2 cell.radius_m + start.gap_m)")
    # thermal motion (issue 22): white noise is the overdamped limit; with memory (Basset) or inertia it is coloured
    if spec.brownian:
        fm = scenario.forces
        for key, on in (("forces.basset", fm.basset), ("forces.inertia", fm.inertia)):
            if on:
                raise ParameterError(f"adhesion.brownian = true with {key} = true is not supported: the thermal "
                                     "noise of an unsteady Stokes particle has memory (physics.md §11); switch one "
                                     "of them off")
    # end thermal motion (issue 22)
    kbt = spec.kinetics.kbt_j
    k_min = kbt / a**2
    if spec.receptors.count > 0 and not spec.linker.stiffness_n_per_m >= k_min:
        raise ParameterError(
            f"linker.stiffness_n_per_m = {spec.linker.stiffness_n_per_m:g} N/m is out of range: must be >= k_BT / "
            f"r^2 = {k_min:.3g} N/m (cell.radius_m = {a:g} m): a linker this soft stretches by "
            f"sqrt(k_BT/k) = {math.sqrt(kbt / spec.linker.stiffness_n_per_m):.3g} m thermally, more than the cell's "
            "radius, so its bonds would reach across the whole cell: use a stiffer linker")
    return seed


def cost(scenario: Scenario, spec: AdhesionSpec, arrays: dict, info: dict) -> dict:
    """What a many-bond run may cost, before it starts (arrays and info of :func:`pack`), in the single-tether
    engine's unit, a time step (:func:`tetherflow.engine.cost`; its limit numerics.max_steps defaults to the same
    :data:`tetherflow.constants.MAX_STEPS`).

    steps: the duration over the step bound (the uniform step; else the largest step, and the move limit of the
    free cell at its start, which moves fastest: a bound cell is slower) plus two per expected bond event (each cuts
    a step): the sites near the wall turning over at k_on k_off / (k_on + k_off) each. sites: the sites in the
    near-wall window at the start (receptors in reach x the window's share of the angle). work = steps x (1 +
    sites x :data:`~tetherflow.adhesion.defaults.SITE_STEP_COST`): a step with many sites near the wall costs more.
    """
    num = spec.numerics
    P = arrays["P"]
    a = scenario.cell.radius_m
    y0 = a + spec.start.gap_m
    dur = num.duration_s
    s_max = float(np.max(np.abs(arrays["sv"])))
    if num.step_s:
        h = num.step_s
    else:
        u, om, _ = free_motion(y0 / a, radius_m=a, viscosity_pa_s=scenario.fluid.viscosity_pa_s,
                               shear_rate_1_s=s_max)
        if spec.motion == "frozen":
            u = om = 0.0
        elif spec.motion == "no_rotation":
            om = 0.0
        vmax = abs(u - a * om) + abs(om) * P[L.P_CONTACT]
        h = num.max_step_s
        if vmax > 0 and math.isfinite(P[L.P_MOVE]):
            h = min(h, P[L.P_MOVE] / vmax)
        if spec.kinetics.formation and P[L.P_KON] > 0 and info["receptors_in_reach"] and P[L.P_WIN] > 0:
            # the formation integrals' pieces (hazards.site_subdivisions) at most FORMATION_MAX_PIECES a step
            tol = 8.0 * P[L.P_FTOL] * P[L.P_WIN] * D.FORMATION_MAX_PIECES**2
            if spec.ligands.placement == "continuum":
                if om != 0:
                    h = min(h, math.sqrt(tol / P[L.P_RHOMAX]) / abs(om))
            else:
                lref = max(P[L.P_LMIN], 0.5 * P[L.P_LL], P[L.P_WIN])
                slip = abs(u - a * om) + abs(om) * P[L.P_CONTACT]
                if slip > 0:
                    h = min(h, math.sqrt(tol * lref) / slip)
    steps_time = dur / h
    nrec = info["receptors_in_reach"]
    rho_max = P[L.P_RHOMAX]
    if nrec and rho_max > 0:
        half = math.acos(min(max((y0 - P[L.P_REACH]) / rho_max, -1.0), 1.0))
        sites = nrec * half / math.pi
    else:
        sites = 0.0
    kon = P[L.P_KON] if spec.kinetics.formation else 0.0
    if spec.ligands.placement != "continuum":  # per pair: times the ligands within the lateral reach
        lat2 = max(P[L.P_REACH] ** 2 - spec.linker.rest_length_m**2, 0.0)
        kon *= spec.ligands.density_1_m2 * math.pi * lat2
    koff = math.exp(P[L.P_LOGKOFF0]) if spec.kinetics.rupture else 0.0
    turnover = kon * koff / (kon + koff) if kon + koff > 0 else 0.0
    if not spec.kinetics.rupture:
        turnover = kon
    events = 2.0 * max(sites, len(spec.start.bonds)) * turnover * dur
    steps = steps_time + events
    work = steps * (1.0 + D.SITE_STEP_COST * sites)
    return {"steps": steps, "step_bound_s": h, "steps_time": steps_time, "events": events, "sites": sites,
            "work": work}


def check_cost(scenario: Scenario, spec: AdhesionSpec, arrays: dict, info: dict) -> dict:
    """Refuse, before any work, a run whose estimated cost (:func:`cost`) is more than numerics.max_steps, naming
    the numbers and what to change."""
    c = cost(scenario, spec, arrays, info)
    lim = spec.numerics.max_steps
    if not c["work"] <= lim:
        parts = [f"duration {spec.numerics.duration_s:.3g} s / step bound {c['step_bound_s']:.3g} s"]
        if c["events"] >= 1:
            parts.append(f"~{c['events']:.3g} bond events")
        if c["sites"] >= 1:
            parts.append(f"~{c['sites']:.3g} sites near the wall a step")
        raise ParameterError(
            f"numerics: this run could cost {c['work']:.3g} steps ({'; '.join(parts)}), more than numerics.max_steps "
            f"= {lim:g}: shorten numerics.duration_s, use fewer receptors, a lower shear or a larger step "
            "(numerics.max_move, numerics.step_s), or raise numerics.max_steps")
    return c


def pack(scenario: Scenario, spec: AdhesionSpec, seed: int, defects=(DEFECT_NONE, 0), formation_terms=None,
         thermal_drift=True):
    """Every array of the compiled loop, in a dict (names as in :func:`tetherflow.adhesion.loop.run_chunk`).

    ``defects`` and ``formation_terms`` are for tetherflow.adhesion._peer only (the peer's defects emulated);
    ``thermal_drift`` False drops the spurious drift of the thermal motion (tests only: the wrong dynamics that
    shows the drift is needed)."""
    seeds = _seeds(seed)
    a = scenario.cell.radius_m
    fm = scenario.forces
    num = spec.numerics
    ln = linker_numbers(spec, formation_terms)
    kbt = spec.kinetics.kbt_j
    bond = spec.kinetics.bond
    # receptors
    rng_rec = np.random.default_rng(spec.receptors.seed if spec.receptors.seed is not None else seeds["receptors"])
    pos = receptor_positions(spec.receptors, a, rng_rec)
    reach = ln["reach"]
    idx, rho, phi, rz = receptor_arrays(pos, a, reach, keep=[b[0] for b in spec.start.bonds])
    nrec = idx.size
    rho_max = float(rho.max()) if nrec else 0.0
    # wall
    lig_code = LIGAND_PLACEMENTS.index(spec.ligands.placement)
    contact = math.sqrt(max(2.0 * a * reach, 0.0)) + reach
    side, cap, slots, per = tile_layout(spec.ligands.density_1_m2, lig_code, contact)
    if lig_code == LIG_CONTINUUM or spec.ligands.density_1_m2 <= 0:
        slots, cap = 1, 1
    # kinetics
    src, dst, log_k0, ta, tb, n_states, _markov, p0 = bond.kernel_arrays()
    ulogk0, ua, ub, lk0 = formation_terms or unbinding_terms(bond)
    on_rate = spec.kinetics.on_rate_1_s
    if spec.ligands.density_1_m2 <= 0:  # no ligand on the wall, no bond (a continuum's on-rate is per receptor)
        on_rate = 0.0
    # parameters
    P = np.zeros(L.N_P)
    P[L.P_A] = a
    P[L.P_MU] = scenario.fluid.viscosity_pa_s
    P[L.P_RHOF] = scenario.fluid.density_kg_m3
    P[L.P_RHOS] = scenario.cell.density_kg_m3
    P[L.P_G] = scenario.gravity_m_s2
    P[L.P_KBT] = kbt
    P[L.P_KON] = on_rate
    P[L.P_LK] = ln["k"]
    P[L.P_LL] = ln["rest"]
    P[L.P_LMIN] = ln["length_min"]
    P[L.P_REACH] = reach
    P[L.P_REP_F0] = spec.repulsion.energy_j
    P[L.P_REP_TAU] = spec.repulsion.decay_1_m
    P[L.P_DENS] = spec.ligands.density_1_m2
    P[L.P_TSIDE] = side
    P[L.P_DUR] = num.duration_s
    P[L.P_SAMPLE] = num.sample_interval_s
    P[L.P_HFIX] = num.step_s or 0.0
    P[L.P_HMAX] = num.max_step_s
    # the move limit keeps the formation hazards accurate: without formation (or no site in reach) it is not needed
    moving_sites = spec.kinetics.formation and on_rate > 0 and nrec > 0
    P[L.P_MOVE] = num.max_move * ln["window"] if (moving_sites and num.max_move is not None) else math.inf
    P[L.P_WIN] = ln["window"]
    P[L.P_FTOL] = D.FORMATION_PATH_TOL_WINDOWS
    P[L.P_HMIN] = num.min_step_s
    P[L.P_STOPY] = num.stop_height_m if num.stop_height_m is not None else -1.0
    P[L.P_LOGKOFF0] = lk0
    P[L.P_BPREF] = basset_prefactor(scenario.fluid.density_kg_m3, scenario.fluid.viscosity_pa_s, a)
    P[L.P_CONTACT] = contact
    P[L.P_RHOMAX] = rho_max
    P[L.P_MAXSTEPS] = num.max_steps
    P[L.P_TSETTLE] = spec.outcomes.settle_fraction * num.duration_s
    P[L.P_PAUSEF] = spec.outcomes.pause_fraction
    if spec.linker.kind == "helix":
        pil = spec.linker.pilus
        P[L.P_UMAX] = pil.u_max_m
        P[L.P_DL] = pil.subunit_opening_m
        P[L.P_DXAB] = pil.dx_ab_m
        P[L.P_KAB0] = pil.k_ab0_1_s
        P[L.P_FSS] = pil.plateau_force_n
    I = np.zeros(L.N_I, dtype=np.int64)  # noqa: E741
    I[L.I_MOTION] = MOTIONS.index(spec.motion)
    I[L.I_SCHEME] = 1 if SCHEMES[num.scheme].order >= 2 else 0  # the loop's switch: BDF2 after a first-order step
    # thermal motion (issue 22): BDF1 (the noise explicit, adhesion.thermal), whatever numerics.scheme says
    if spec.brownian:
        I[L.I_SCHEME] = 0
        I[L.I_BROWN] = 1 if thermal_drift else 2
    # end thermal motion (issue 22)
    I[L.I_LINKER] = ln["code"]
    I[L.I_LIGANDS] = lig_code
    I[L.I_REP] = spec.repulsion.kind != "none" and spec.repulsion.energy_j > 0
    I[L.I_FORM] = spec.kinetics.formation
    I[L.I_RUPT] = spec.kinetics.rupture
    pack_forces(fm, I, FORCE_SWITCHES)
    I[L.I_NSTATES] = n_states
    I[L.I_DEFN] = defects[0]
    I[L.I_DEFT] = defects[1]
    I[L.I_STOPUNB] = num.stop_when_unbound
    I[L.I_PER] = per
    I[L.I_NREC_ALL] = spec.receptors.count
    # state
    y0 = a + spec.start.gap_m
    sh0 = float(scenario.flow.rate_at(0.0))
    if spec.start.velocity == "flow":  # the undisturbed flow at the centre (the single-tether engine's start)
        u0, om0 = sh0 * y0, 0.5 * sh0
    else:
        u0, om0, _ = free_motion(y0 / a, radius_m=a, viscosity_pa_s=scenario.fluid.viscosity_pa_s,
                                 shear_rate_1_s=sh0)
    if spec.motion == "frozen":
        u0 = om0 = 0.0
    elif spec.motion == "no_rotation":
        om0 = 0.0
    S = np.zeros(L.N_S)
    S[L.S_X] = S[L.S_XM] = spec.start.x_m
    S[L.S_Y] = S[L.S_YM] = y0
    S[L.S_TH] = S[L.S_THM] = spec.start.angle_rad
    S[L.S_U] = S[L.S_UM] = u0
    S[L.S_OM] = S[L.S_OMM] = om0
    S[L.S_HNEXT] = min(num.max_step_s, num.step_s or 1e-6, 1e-6)
    S[L.S_MINGAP] = math.inf
    S[L.S_HPREP] = -1.0
    # bonds present at the start
    cap_b = int(min(max(nrec, 1), D.MAX_BONDS))
    bi = np.zeros((cap_b, L.N_BI), dtype=np.int64)
    bf = np.zeros((cap_b, L.N_BF))
    rbond = np.full(nrec, -1, dtype=np.int64)
    rng_thr = np.random.default_rng(seeds["thresholds"])
    kin_state = np.array([seeds["kinetics"].generate_state(1, np.uint64)[0]], dtype=np.uint64)
    cdf0 = np.ascontiguousarray(np.cumsum(p0))
    where = {int(o): j for j, o in enumerate(idx)}
    for n, (ri, gx, gz) in enumerate(spec.start.bonds):
        j = where[ri]
        bi[n] = (j, NO_TILE, NO_TILE, -1, n, int(np.searchsorted(cdf0, rng_thr.random(), side="right")))
        bi[n, L.BI_STATE] = min(bi[n, L.BI_STATE], n_states - 1)
        bf[n, L.BF_GX] = gx
        bf[n, L.BF_GZ] = gz
        bf[n, L.BF_E] = rng_thr.exponential()
        px, py, pz, _, _ = site_position(spec.start.x_m, y0, spec.start.angle_rad, rho[j], phi[j], rz[j])
        ell = math.sqrt((px - gx) ** 2 + py**2 + (pz - gz) ** 2)
        t0 = linker_energy_force(ln["code"], ln["k"], ln["rest"], ell)[1]
        bf[n, L.BF_T] = t0
        bf[n, L.BF_F] = bond_force_magnitude(ln["code"], t0)
        bf[n, L.BF_FMAX] = bf[n, L.BF_F]
        rbond[j] = n
    nb = len(spec.start.bonds)
    S[L.S_SERIAL] = nb
    S[L.S_EVERBOUND] = 1.0 if nb else 0.0
    S[L.S_MAXNB] = nb
    S[L.S_SHLAST] = float(scenario.flow.rate_at(0.0))
    # the accumulators of the motion (layout.ACC_COLUMNS): zero at the start; the first-bond snapshot is the start
    # itself when bonds are present there
    acc = np.zeros((L.N_ACC, L.N_A))
    acc[L.ACC_NOW, L.A_X] = spec.start.x_m
    acc[L.ACC_NOW, L.A_TH] = spec.start.angle_rad
    if nb:
        acc[L.ACC_FIRST] = acc[L.ACC_NOW]
        acc[L.ACC_FIRST, L.A_TAKEN] = 1.0
    # Basset history (translation, two components)
    if fm.basset:
        ker = sqrt_kernel_modes(num.min_step_s, max(num.duration_s, 2 * num.min_step_s), num.history_tol)
        m = ker.n_modes
        hw, hr = np.ascontiguousarray(ker.weights), np.ascontiguousarray(ker.rates)
    else:
        m = 1
        hw, hr = np.zeros(1), np.ones(1)
    hlast = np.zeros((2, 2))
    hlast[0, 0] = (sh0 * y0 - u0) if fm.basset_integrand == "relative" else -u0
    arrays = {
        "P": P, "I": I, "S": S, "st": None, "sv": None,
        "seed_arr": np.array([seeds["wall"].generate_state(1, np.uint64)[0]], dtype=np.uint64), "rng": kin_state,
        "rho": rho, "phi": phi, "rz": rz, "rorig": idx.astype(np.int64), "rbond": rbond,
        "rH": np.zeros(nrec), "rE": rng_thr.exponential(size=nrec), "rrate": np.zeros(nrec),
        "rstamp": np.full(nrec, -1, dtype=np.int64), "cand": np.zeros(max(nrec, 1), dtype=np.int64),
        "c0": np.zeros(max(nrec, 1)), "c1": np.zeros(max(nrec, 1)),
        "ulogk0": ulogk0, "ua": ua, "ub": ub, "src": src, "dst": dst, "log_k0": log_k0, "ta": ta, "tb_": tb,
        "cdf0": cdf0, "bi": bi, "bf": bf, "nb_arr": np.array([nb], dtype=np.int64),
        "tag": np.full((slots, slots, 2), NO_TILE, dtype=np.int64), "cnt": np.zeros((slots, slots), dtype=np.int64),
        "lig": np.zeros((slots, slots, cap, 2)), "lbound": np.zeros((slots, slots, cap), dtype=np.int8),
        "tflags": np.zeros(1, dtype=np.int64), "tmp": np.zeros(1, dtype=np.uint64),
        "hw": hw, "hrates": hr, "hz": np.zeros((2, m)), "hlast": hlast, "hclock": np.zeros(3), "hzeta": np.zeros(m),
        "hcoef": np.zeros((3, m)), "hb": np.zeros(2),
        "rows": np.zeros((D.CHUNK_ROWS, L.N_ROW)), "nrows_arr": np.zeros(1, dtype=np.int64),
        "ev": np.zeros((D.CHUNK_EVENTS, L.N_EV)), "nev_arr": np.zeros(1, dtype=np.int64), "acc": acc,
        # thermal motion (issue 22): its own splitmix64 stream and the Wiener path's work array
        "th_rng": np.array([seeds["thermal"].generate_state(1, np.uint64)[0]], dtype=np.uint64),
        "th": thermal.new_work(),
    }
    arrays["st"], arrays["sv"] = shear_table(scenario)
    info = {"linker": ln, "receptors_total": spec.receptors.count, "receptors_in_reach": int(nrec),
            "tile_side_m": side, "tile_slots": slots, "tile_capacity": cap, "n_exp_modes": m,
            "contact_half_width_m": contact}
    return arrays, info, pos


_ORDER = ("P", "I", "S", "st", "sv", "seed_arr", "rng", "rho", "phi", "rz", "rorig", "rbond", "rH", "rE",
          "rrate", "rstamp", "cand", "c0", "c1", "ulogk0", "ua", "ub", "src", "dst", "log_k0", "ta", "tb_", "cdf0",
          "bi", "bf", "nb_arr", "tag", "cnt", "lig", "lbound", "tflags", "tmp", "hw", "hrates", "hz", "hlast", "hclock",
          "hzeta", "hcoef", "hb", "rows", "nrows_arr", "ev", "nev_arr", "acc", "th_rng", "th")


def _final_row(arr):
    """The row of the state at the end of the run (its last time need not be a sample time)."""
    P, S = arr["P"], arr["S"]
    a = P[L.P_A]
    nb = int(arr["nb_arr"][0])
    Q = np.zeros(3)
    tmax, hsum = bond_forces(S[L.S_X], S[L.S_Y], S[L.S_TH], nb, arr["bi"], arr["bf"], arr["rho"], arr["phi"],
                               arr["rz"], int(arr["I"][L.I_LINKER]), True, P[L.P_LK], P[L.P_LL], Q,
                               np.zeros((3, 3)), False)
    sh = float(np.interp(S[L.S_T], arr["st"], arr["sv"])) if arr["st"].size > 1 else float(arr["sv"][0])
    return np.array([S[L.S_T], S[L.S_X], S[L.S_Y], S[L.S_TH], S[L.S_U], S[L.S_V], S[L.S_OM], nb, S[L.S_Y] - a,
                     Q[0], Q[1], Q[2], tmax, sh, hsum, np.nan, np.nan])


def _simulate(scenario: Scenario, spec: AdhesionSpec, seed: int = 0, *, progress=None, defects=(DEFECT_NONE, 0),
              formation_terms=None, thermal_drift=True):
    seed = _check_case(scenario, spec, seed)
    arr, info, pos = pack(scenario, spec, seed, defects, formation_terms, thermal_drift)
    info["cost_estimate"] = check_cost(scenario, spec, arr, info)
    args = [arr[k] for k in _ORDER]
    rows, events = [], []
    t0 = time.perf_counter()
    chunks = 0
    with np.errstate(all="ignore"):
        while True:
            status = run_chunk(*args)
            chunks += 1
            n, e = int(arr["nrows_arr"][0]), int(arr["nev_arr"][0])
            rows.append(arr["rows"][:n].copy())
            events.append(arr["ev"][:e].copy())
            arr["nrows_arr"][0] = 0
            arr["nev_arr"][0] = 0
            if progress is not None:
                progress(min(1.0, arr["S"][L.S_T] / spec.numerics.duration_s))
            if status != L.ST_BUFFER:
                break
    wall = time.perf_counter() - t0
    data = np.concatenate(rows) if rows else np.zeros((0, L.N_ROW))
    last = _final_row(arr)
    if data.shape[0] == 0 or last[0] > data[-1, 0] * (1 + 1e-12) + 1e-300:
        data = np.vstack([data, last[None, :]])
    ev = np.concatenate(events) if events else np.zeros((0, L.N_EV))
    S = arr["S"]
    info.update({
        "steps": int(S[L.S_NSTEP]), "rejected_steps": int(S[L.S_NREJ]), "event_cuts": int(S[L.S_NTRUNC]),
        "window_sites": int(S[L.S_NCAND]), "rate_evaluations": int(S[L.S_NRATE]),
        "kernel_seconds": wall, "chunks": chunks, "status_code": int(status),
        "bonds_formed": int(S[L.S_NFORM]), "bonds_ruptured": int(S[L.S_NRUPT]), "state_switches": int(S[L.S_NSWITCH]),
        "bonds_at_end": int(arr["nb_arr"][0]), "max_bonds": int(S[L.S_MAXNB]), "pause_events": True,
        "accumulators": {row: {col: float(arr["acc"][i, j]) for j, col in enumerate(L.ACC_COLUMNS)}
                         for i, row in enumerate(L.ACC_ROWS)},
        "diagnostics": {"min_gap_m": float(S[L.S_MINGAP]), "max_reynolds": float(S[L.S_MAXRE]),
                        "max_lift_ratio": float(S[L.S_MAXLIFT]), "max_move_per_step_m": float(S[L.S_MAXMOVE]),
                        "pilus_solver_failures": int(S[L.S_PILUSFAIL]),
                        "max_formation_pieces": int(S[L.S_NSUBMAX]), "newton_iterations": int(S[L.S_NNEWTON])},
    })
    # thermal motion (issue 22): what was used, recorded
    if spec.brownian:
        th = arr["th"]
        info["thermal"] = {"kbt_j": float(spec.kinetics.kbt_j), "scheme_used": "euler",
                           "drift": "ito" if thermal_drift else "none",
                           "bridge_refinements": int(th[thermal.T_REFINED]), "path_merges": int(th[thermal.T_MERGED]),
                           "normals_drawn": int(th[thermal.T_DRAWN])}
    # end thermal motion (issue 22)
    final_bonds = {"serial": arr["bi"][: int(arr["nb_arr"][0]), L.BI_SERIAL].copy(),
                   "hazard": arr["bf"][: int(arr["nb_arr"][0]), L.BF_H].copy(),
                   "max_force": arr["bf"][: int(arr["nb_arr"][0]), L.BF_FMAX].copy(),
                   "state": arr["bi"][: int(arr["nb_arr"][0]), L.BI_STATE].copy(),
                   "uncoiled": arr["bf"][: int(arr["nb_arr"][0]), L.BF_U].copy()}
    res = AdhesionResult.build(data=data, events=ev, scenario=scenario, spec=spec, seed=seed, status_code=int(status),
                               info=info, final_bonds=final_bonds, receptor_positions=pos)
    return res


def check_case(scenario: Scenario, spec: AdhesionSpec, seed: int = 0) -> dict:
    """Every check :func:`simulate_adhesion` makes before its work (the case, the flow chamber's fit, the linker, the
    cost estimate), without the run: raises ParameterError, else returns the cost estimate (:func:`cost`)."""
    seed = _check_case(scenario, spec, seed)
    arr, info, _ = pack(scenario, spec, seed)
    return check_cost(scenario, spec, arr, info)


def simulate_adhesion(scenario: Scenario, spec: AdhesionSpec, seed: int = 0, *, progress=None) -> AdhesionResult:
    """Run the many-bond adhesive dynamics of a cell (the scenario's cell, fluid, flow and force switches) with the
    receptors, ligands, linker, kinetics and repulsion of ``spec``, from ``spec.start`` for
    ``spec.numerics.duration_s``; reproducible for a given ``seed`` (an int >= 0).

    Force switches used from ``scenario.forces``: parallel and normal (wall corrections; off = unbounded-fluid
    factors), lift (Cherukat & McLaughlin, on the slip at the centre), buoyancy (with ``scenario.gravity_m_s2``),
    basset (translation, with its integrand and wall factor choices), inertia and added_mass. The scenario's
    tether is not used (the bonds are the tethers). Inputs are checked before any work (ParameterError; also a run
    whose estimated cost, :func:`cost`, is above ``numerics.max_steps``, or a flow chamber too shallow for the
    cell, :func:`check_case`); a run that leaves a model's range grossly stops stepping there; a run that
    fails numerically or leaves a model's range grossly comes back with ``status == "invalid"`` and NaN summary
    numbers; leaving it a little is a warning. ``progress(fraction)`` is called after every chunk.
    """
    return _simulate(scenario, spec, seed, progress=progress)


def run_adhesion(spec, seed: int = 0) -> AdhesionResult:
    """Pure function for sweeps: ``spec`` an :class:`AdhesionCase` (or its ``to_dict()``), ``seed`` an int.

    Returns the :class:`AdhesionResult`, whose :meth:`~AdhesionResult.summary` holds the scalar quantities
    (:data:`tetherflow.adhesion.outcomes.SUMMARY_QUANTITIES`)."""
    case = AdhesionCase.from_dict(spec) if isinstance(spec, dict) else spec
    if not isinstance(case, AdhesionCase):
        raise ParameterError(f"spec = {spec!r} is not an AdhesionCase or its dict")
    return simulate_adhesion(case.scenario, case.adhesion, seed)
