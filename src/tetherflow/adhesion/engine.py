"""How a many-bond run is packed for the compiled loop (:mod:`.kernel`), run chunk by chunk, and returned as an
:class:`~tetherflow.adhesion.result.AdhesionResult`.

:func:`simulate_adhesion` is the public entry; :func:`run_adhesion` is the same as a pure function of a case and a
seed (what a sweep worker calls). Same seed, same numbers: every random stream (receptor placement, the wall's
ligands, the thresholds of the kinetics) is derived from the seed through :class:`numpy.random.SeedSequence`.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..hydro.expsum import sqrt_kernel_modes
from ..hydro.history import basset_prefactor
from ..scenario import Scenario, model_code
from ..validation import ParameterError, check_int
from . import defaults as D
from . import kernel as K
from .geometry import LIG_CONTINUUM, NO_TILE, receptor_arrays, receptor_positions, tile_layout
from .hydro import DEFECT_NONE, free_motion, normal_fit
from .kinetics import bond_force_magnitude, linker_energy_force, log_formation_factor, unbinding_terms
from .result import AdhesionResult
from .spec import LIGAND_PLACEMENTS, LINKER_KINDS, MOTIONS, AdhesionCase, AdhesionSpec

__all__ = ["linker_numbers", "run_adhesion", "simulate_adhesion"]

#: Largest seed accepted (the streams are 64-bit).
SEED_MAX = 2**63 - 1


def linker_numbers(spec: AdhesionSpec, formation_terms=None) -> dict:
    """The linker's kernel numbers: code, stiffness k (N/m), rest length (m), and the formation window
    [length_min, reach] (m) outside which k_on(l) < k_on0 exp(-FORMATION_ENERGY_CUTOFF_KBT), found by scanning the
    formation factor; window: the binding-window width used by the adaptive step (m)."""
    lk = spec.linker
    code = LINKER_KINDS.index(lk.kind)
    kbt = spec.kinetics.kbt_j
    k = lk.stiffness_n_per_m
    rest = lk.rest_length_m
    ulogk0, ua, ub, lk0 = formation_terms or unbinding_terms(spec.kinetics.bond)
    w = math.sqrt(kbt / k)
    cut = -D.FORMATION_ENERGY_CUTOFF_KBT
    lmin_hard = -1.0 if lk.two_sided else max(rest - lk.capture_width_m, 0.0)

    def f(ell):
        return log_formation_factor(ell, code, k, rest, lmin_hard, kbt, ulogk0, ua, ub, lk0)

    step = w / 8.0
    hi = rest
    for _ in range(200000):
        if f(hi + step) < cut:
            break
        hi += step
    else:
        raise ParameterError(f"linker: the formation rate does not fall below e^{cut:g} of its rest value within "
                             f"{200000 * step:g} m of the rest length (the bond law grows as fast as the spring's "
                             f"Boltzmann factor decays): use a stiffer linker or a bond with a smaller distance")
    reach = hi + step
    if lk.two_sided:
        lo = rest
        while lo - step > 0.0 and f(lo - step) >= cut:
            lo -= step
        length_min = max(lo - step, 0.0)
    else:
        length_min = lmin_hard
    window = min(lk.window_m(kbt), (reach - length_min) / 2.0)
    return {"code": code, "k": k, "rest": rest, "length_min": length_min, "reach": reach, "window": window}


def _seeds(seed: int):
    ss = np.random.SeedSequence(seed)
    kids = ss.spawn(4)
    return {"receptors": kids[0], "kinetics": kids[1], "wall": kids[2], "thresholds": kids[3]}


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
    return seed


def pack(scenario: Scenario, spec: AdhesionSpec, seed: int, defects=(DEFECT_NONE, 0), formation_terms=None):
    """Every array of the compiled loop, in a dict (names as in :func:`tetherflow.adhesion.kernel.run_chunk`).

    ``defects`` and ``formation_terms`` are for tetherflow.adhesion._peer only (the peer's defects emulated)."""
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
    P = np.zeros(K.N_P)
    P[K.P_A] = a
    P[K.P_MU] = scenario.fluid.viscosity_pa_s
    P[K.P_RHOF] = scenario.fluid.density_kg_m3
    P[K.P_RHOS] = scenario.cell.density_kg_m3
    P[K.P_G] = scenario.gravity_m_s2
    P[K.P_KBT] = kbt
    P[K.P_KON] = on_rate
    P[K.P_LK] = ln["k"]
    P[K.P_LL] = ln["rest"]
    P[K.P_LMIN] = ln["length_min"]
    P[K.P_REACH] = reach
    P[K.P_REP_F0] = spec.repulsion.energy_j
    P[K.P_REP_TAU] = spec.repulsion.decay_1_m
    P[K.P_DENS] = spec.ligands.density_1_m2
    P[K.P_TSIDE] = side
    P[K.P_DUR] = num.duration_s
    P[K.P_SAMPLE] = num.sample_interval_s
    P[K.P_HFIX] = num.step_s or 0.0
    P[K.P_HMAX] = num.max_step_s
    # the move limit keeps the formation hazards accurate: without formation (or no site in reach) it is not needed
    moving_sites = spec.kinetics.formation and on_rate > 0 and nrec > 0
    P[K.P_MOVE] = num.max_move * ln["window"] if moving_sites else math.inf
    P[K.P_HMIN] = num.min_step_s
    P[K.P_STOPY] = num.stop_height_m if num.stop_height_m is not None else -1.0
    P[K.P_LOGKOFF0] = lk0
    P[K.P_BPREF] = basset_prefactor(scenario.fluid.density_kg_m3, scenario.fluid.viscosity_pa_s, a)
    P[K.P_CONTACT] = contact
    P[K.P_RHOMAX] = rho_max
    P[K.P_MAXSTEPS] = num.max_steps
    if spec.linker.kind == "helix":
        pil = spec.linker.pilus
        P[K.P_UMAX] = pil.u_max_m
        P[K.P_DL] = pil.subunit_opening_m
        P[K.P_DXAB] = pil.dx_ab_m
        P[K.P_KAB0] = pil.k_ab0_1_s
        P[K.P_FSS] = pil.plateau_force_n
    I = np.zeros(K.N_I, dtype=np.int64)  # noqa: E741
    I[K.I_MOTION] = MOTIONS.index(spec.motion)
    I[K.I_SCHEME] = 1 if num.scheme == "bdf2" else 0
    I[K.I_LINKER] = ln["code"]
    I[K.I_LIGANDS] = lig_code
    I[K.I_REP] = spec.repulsion.kind != "none" and spec.repulsion.energy_j > 0
    I[K.I_FORM] = spec.kinetics.formation
    I[K.I_RUPT] = spec.kinetics.rupture
    I[K.I_PAR] = fm.parallel
    I[K.I_NORM] = fm.normal
    I[K.I_LIFT] = fm.lift
    I[K.I_BUOY] = fm.buoyancy
    I[K.I_BASSET] = fm.basset
    I[K.I_BINT] = model_code("basset_integrand", fm.basset_integrand)
    I[K.I_BWALL] = model_code("basset_wall", fm.basset_wall)
    I[K.I_INERTIA] = fm.inertia
    I[K.I_ADDED] = fm.added_mass
    I[K.I_NSTATES] = n_states
    I[K.I_DEFN] = defects[0]
    I[K.I_DEFT] = defects[1]
    I[K.I_STOPUNB] = num.stop_when_unbound
    I[K.I_PER] = per
    I[K.I_NREC_ALL] = spec.receptors.count
    # state
    y0 = a + spec.start.gap_m
    u0, om0, _ = free_motion(y0 / a, radius_m=a, viscosity_pa_s=scenario.fluid.viscosity_pa_s,
                             shear_rate_1_s=float(scenario.flow.rate_at(0.0)))
    if spec.motion == "frozen":
        u0 = om0 = 0.0
    elif spec.motion == "no_rotation":
        om0 = 0.0
    S = np.zeros(K.N_S)
    S[K.S_X] = S[K.S_XM] = spec.start.x_m
    S[K.S_Y] = S[K.S_YM] = y0
    S[K.S_TH] = S[K.S_THM] = spec.start.angle_rad
    S[K.S_U] = S[K.S_UM] = u0
    S[K.S_OM] = S[K.S_OMM] = om0
    S[K.S_HNEXT] = min(num.max_step_s, num.step_s or 1e-6, 1e-6)
    S[K.S_MINGAP] = math.inf
    S[K.S_HPREP] = -1.0
    # bonds present at the start
    cap_b = int(min(max(nrec, 1), D.MAX_BONDS))
    bi = np.zeros((cap_b, K.N_BI), dtype=np.int64)
    bf = np.zeros((cap_b, K.N_BF))
    rbond = np.full(nrec, -1, dtype=np.int64)
    rng_thr = np.random.default_rng(seeds["thresholds"])
    kin_state = np.array([seeds["kinetics"].generate_state(1, np.uint64)[0]], dtype=np.uint64)
    cdf0 = np.ascontiguousarray(np.cumsum(p0))
    where = {int(o): j for j, o in enumerate(idx)}
    for n, (ri, gx, gz) in enumerate(spec.start.bonds):
        j = where[ri]
        bi[n] = (j, NO_TILE, NO_TILE, -1, n, int(np.searchsorted(cdf0, rng_thr.random(), side="right")))
        bi[n, K.BI_STATE] = min(bi[n, K.BI_STATE], n_states - 1)
        bf[n, K.BF_GX] = gx
        bf[n, K.BF_GZ] = gz
        bf[n, K.BF_E] = rng_thr.exponential()
        px, py, pz, _, _ = K.site_position(spec.start.x_m, y0, spec.start.angle_rad, rho[j], phi[j], rz[j])
        ell = math.sqrt((px - gx) ** 2 + py**2 + (pz - gz) ** 2)
        t0 = linker_energy_force(ln["code"], ln["k"], ln["rest"], ell)[1]
        bf[n, K.BF_T] = t0
        bf[n, K.BF_F] = bond_force_magnitude(ln["code"], t0)
        bf[n, K.BF_FMAX] = bf[n, K.BF_F]
        rbond[j] = n
    nb = len(spec.start.bonds)
    S[K.S_SERIAL] = nb
    S[K.S_EVERBOUND] = 1.0 if nb else 0.0
    # Basset history (translation, two components)
    if fm.basset:
        ker = sqrt_kernel_modes(num.min_step_s, max(num.duration_s, 2 * num.min_step_s), num.history_tol)
        m = ker.n_modes
        hw, hr = np.ascontiguousarray(ker.weights), np.ascontiguousarray(ker.rates)
    else:
        m = 1
        hw, hr = np.zeros(1), np.ones(1)
    hlast = np.zeros((2, 2))
    sh0 = float(scenario.flow.rate_at(0.0))
    hlast[0, 0] = (sh0 * y0 - u0) if fm.basset_integrand == "relative" else -u0
    arrays = {
        "P": P, "I": I, "S": S, "st": None, "sv": None, "ncoef": normal_fit(),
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
        "rows": np.zeros((D.CHUNK_ROWS, K.N_ROW)), "nrows_arr": np.zeros(1, dtype=np.int64),
        "ev": np.zeros((D.CHUNK_EVENTS, K.N_EV)), "nev_arr": np.zeros(1, dtype=np.int64),
    }
    fl = scenario.flow
    if fl.is_constant:
        arrays["st"], arrays["sv"] = np.array([0.0]), np.array([fl.shear_rate_1_s])
    else:
        arrays["st"], arrays["sv"] = np.array(fl.times_s, dtype=float), np.array(fl.rates_1_s, dtype=float)
    info = {"linker": ln, "receptors_total": spec.receptors.count, "receptors_in_reach": int(nrec),
            "tile_side_m": side, "tile_slots": slots, "tile_capacity": cap, "n_exp_modes": m,
            "contact_half_width_m": contact}
    return arrays, info, pos


_ORDER = ("P", "I", "S", "st", "sv", "ncoef", "seed_arr", "rng", "rho", "phi", "rz", "rorig", "rbond", "rH", "rE",
          "rrate", "rstamp", "cand", "c0", "c1", "ulogk0", "ua", "ub", "src", "dst", "log_k0", "ta", "tb_", "cdf0",
          "bi", "bf", "nb_arr", "tag", "cnt", "lig", "lbound", "tflags", "tmp", "hw", "hrates", "hz", "hlast", "hclock",
          "hzeta", "hcoef", "hb", "rows", "nrows_arr", "ev", "nev_arr")


def _final_row(arr):
    """The row of the state at the end of the run (its last time need not be a sample time)."""
    P, S = arr["P"], arr["S"]
    a = P[K.P_A]
    nb = int(arr["nb_arr"][0])
    Q = np.zeros(3)
    tmax, hsum = K.bond_forces(S[K.S_X], S[K.S_Y], S[K.S_TH], nb, arr["bi"], arr["bf"], arr["rho"], arr["phi"],
                               arr["rz"], int(arr["I"][K.I_LINKER]), True, P[K.P_LK], P[K.P_LL], Q,
                               np.zeros((3, 3)), False)
    sh = float(np.interp(S[K.S_T], arr["st"], arr["sv"])) if arr["st"].size > 1 else float(arr["sv"][0])
    return np.array([S[K.S_T], S[K.S_X], S[K.S_Y], S[K.S_TH], S[K.S_U], S[K.S_V], S[K.S_OM], nb, S[K.S_Y] - a,
                     Q[0], Q[1], Q[2], tmax, sh, hsum, np.nan, np.nan])


def _simulate(scenario: Scenario, spec: AdhesionSpec, seed: int = 0, *, progress=None, defects=(DEFECT_NONE, 0),
              formation_terms=None):
    seed = _check_case(scenario, spec, seed)
    arr, info, pos = pack(scenario, spec, seed, defects, formation_terms)
    args = [arr[k] for k in _ORDER]
    rows, events = [], []
    t0 = time.perf_counter()
    chunks = 0
    with np.errstate(all="ignore"):
        while True:
            status = K.run_chunk(*args)
            chunks += 1
            n, e = int(arr["nrows_arr"][0]), int(arr["nev_arr"][0])
            rows.append(arr["rows"][:n].copy())
            events.append(arr["ev"][:e].copy())
            arr["nrows_arr"][0] = 0
            arr["nev_arr"][0] = 0
            if progress is not None:
                progress(min(1.0, arr["S"][K.S_T] / spec.numerics.duration_s))
            if status != K.ST_BUFFER:
                break
    wall = time.perf_counter() - t0
    data = np.concatenate(rows) if rows else np.zeros((0, K.N_ROW))
    last = _final_row(arr)
    if data.shape[0] == 0 or last[0] > data[-1, 0] * (1 + 1e-12) + 1e-300:
        data = np.vstack([data, last[None, :]])
    ev = np.concatenate(events) if events else np.zeros((0, K.N_EV))
    S = arr["S"]
    info.update({
        "steps": int(S[K.S_NSTEP]), "rejected_steps": int(S[K.S_NREJ]), "event_cuts": int(S[K.S_NTRUNC]),
        "window_sites": int(S[K.S_NCAND]), "rate_evaluations": int(S[K.S_NRATE]),
        "kernel_seconds": wall, "chunks": chunks, "status_code": int(status),
        "bonds_formed": int(S[K.S_NFORM]), "bonds_ruptured": int(S[K.S_NRUPT]), "state_switches": int(S[K.S_NSWITCH]),
        "bonds_at_end": int(arr["nb_arr"][0]),
        "diagnostics": {"min_gap_m": float(S[K.S_MINGAP]), "max_reynolds": float(S[K.S_MAXRE]),
                        "max_lift_ratio": float(S[K.S_MAXLIFT]), "max_move_per_step_m": float(S[K.S_MAXMOVE]),
                        "pilus_solver_failures": int(S[K.S_PILUSFAIL])},
    })
    final_bonds = {"serial": arr["bi"][: int(arr["nb_arr"][0]), K.BI_SERIAL].copy(),
                   "hazard": arr["bf"][: int(arr["nb_arr"][0]), K.BF_H].copy(),
                   "max_force": arr["bf"][: int(arr["nb_arr"][0]), K.BF_FMAX].copy(),
                   "state": arr["bi"][: int(arr["nb_arr"][0]), K.BI_STATE].copy(),
                   "uncoiled": arr["bf"][: int(arr["nb_arr"][0]), K.BF_U].copy()}
    res = AdhesionResult.build(data=data, events=ev, scenario=scenario, spec=spec, seed=seed, status_code=int(status),
                               info=info, final_bonds=final_bonds, receptor_positions=pos)
    return res


def simulate_adhesion(scenario: Scenario, spec: AdhesionSpec, seed: int = 0, *, progress=None) -> AdhesionResult:
    """Run the many-bond adhesive dynamics of a cell (the scenario's cell, fluid, flow and force switches) with the
    receptors, ligands, linker, kinetics and repulsion of ``spec``, from ``spec.start`` for
    ``spec.numerics.duration_s``; reproducible for a given ``seed`` (an int >= 0).

    Force switches used from ``scenario.forces``: parallel and normal (wall corrections; off = unbounded-fluid
    factors), lift (Cherukat & McLaughlin, on the slip at the centre), buoyancy (with ``scenario.gravity_m_s2``),
    basset (translation, with its integrand and wall factor choices), inertia and added_mass. The scenario's
    tether is not used (the bonds are the tethers). Inputs are checked before any work (ParameterError); a run that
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
