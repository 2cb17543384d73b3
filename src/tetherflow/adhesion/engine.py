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

from ..channel import check_fits
from ..hydro.expsum import sqrt_kernel_modes
from ..hydro.history import basset_prefactor
from ..scenario import ChamberFlow, Scenario, model_code
from ..validation import ParameterError, check_int
from . import defaults as D
from . import kernel as K
from . import thermal  # thermal motion (issue 22)
from .geometry import LIG_CONTINUUM, NO_TILE, receptor_arrays, receptor_positions, tile_layout
from .hydro import DEFECT_NONE, free_motion
from .kinetics import bond_force_magnitude, linker_energy_force, log_formation_factor, unbinding_terms
from .result import AdhesionResult
from .spec import LIGAND_PLACEMENTS, LINKER_KINDS, MOTIONS, AdhesionCase, AdhesionSpec

__all__ = ["check_case", "check_cost", "cost", "linker_numbers", "run_adhesion", "simulate_adhesion"]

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
    peak = f(rest)
    for _ in range(D.REACH_SCAN_STEPS):
        v = f(hi + step)
        if v < cut:
            break
        peak = max(peak, v)
        hi += step
    else:
        raise ParameterError(_outgrown(spec, f"does not fall below e^{cut:g} of its rest value within "
                                             f"{D.REACH_SCAN_STEPS * step:g} m of the rest length"))
    if spec.kinetics.formation and spec.kinetics.on_rate_1_s > 0 and \
            not math.log(spec.kinetics.on_rate_1_s) + peak <= math.log(D.FORMATION_RATE_MAX_1_S):
        raise ParameterError(_outgrown(spec, f"peaks at k_on0 e^{peak:.3g} = "
                                             f"{_exp_text(math.log(spec.kinetics.on_rate_1_s) + peak)} 1/s, more "
                                             f"than {D.FORMATION_RATE_MAX_1_S:g} 1/s"))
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


def _exp_text(log_value: float) -> str:
    """e^x as a number, or as 10^(x / ln 10) where it overflows."""
    return f"{math.exp(log_value):.3g}" if log_value < 700 else f"1e{log_value / math.log(10):.4g}"


def _outgrown(spec: AdhesionSpec, what: str) -> str:
    """The message for a formation rate k_on0 [k_off(F)/k_off(0)] exp(-E/k_BT) that the bond's force law outgrows.

    In terms of the force F = sigma x of a linker of stiffness sigma, E = F^2 / (2 sigma): the Boltzmann factor is
    exp(-F^2 / (2 sigma k_BT)), which a *softer* linker makes steeper at every force, while log k_off grows like
    a F + b F^2 (Bell: a = x_b / k_BT; Dembo: b = (sigma_b - sigma_ts) / (2 sigma_b^2 k_BT)). The rate falls off
    for every force law when sigma < 1 / (2 k_BT b) and its peak, exp(a^2 sigma k_BT / 2) at F = a sigma k_BT,
    keeps k_on0 times it below FORMATION_RATE_MAX_1_S when sigma < 2 ln(FORMATION_RATE_MAX_1_S / k_on0) /
    (a^2 k_BT): the advice names the softer of the two bounds."""
    lk = spec.linker
    kbt = spec.kinetics.kbt_j
    _, ua, ub, _ = unbinding_terms(spec.kinetics.bond)
    bounds = []
    b = float(np.max(ub)) if ub.size else 0.0
    if b > 0:
        bounds.append(1.0 / (2.0 * kbt * b))
    a = float(np.max(ua)) if ua.size else 0.0
    kon = spec.kinetics.on_rate_1_s
    room = math.log(D.FORMATION_RATE_MAX_1_S / kon) if kon > 0 else D.FORMATION_ENERGY_CUTOFF_KBT
    if a > 0:
        bounds.append(2.0 * max(room, 1.0) / (a * a * kbt))
    advice = (f"use a softer linker (linker.stiffness_n_per_m below ~{min(bounds):.3g} N/m)" if bounds else
              "use a softer linker")
    return (f"linker.stiffness_n_per_m = {lk.stiffness_n_per_m:g} N/m with the {spec.kinetics.bond.kind} bond "
            f"{spec.kinetics.bond.name!r}: its formation rate k_on(l) = k_on0 [k_off(F)/k_off(0)] e^(-E/k_BT) {what}: "
            f"the bond's off-rate grows with force faster than the linker's Boltzmann factor e^(-F^2/(2 k k_BT)) "
            f"falls (a stiffer linker weakens that factor); {advice} or a bond whose off-rate grows more slowly "
            "with force")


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
        vmax = abs(u - a * om) + abs(om) * P[K.P_CONTACT]
        h = num.max_step_s
        if vmax > 0 and math.isfinite(P[K.P_MOVE]):
            h = min(h, P[K.P_MOVE] / vmax)
        if spec.kinetics.formation and P[K.P_KON] > 0 and info["receptors_in_reach"] and P[K.P_WIN] > 0:
            # the formation integrals' pieces (kernel.site_subdivisions) at most FORMATION_MAX_PIECES a step
            tol = 8.0 * P[K.P_FTOL] * P[K.P_WIN] * D.FORMATION_MAX_PIECES**2
            if spec.ligands.placement == "continuum":
                if om != 0:
                    h = min(h, math.sqrt(tol / P[K.P_RHOMAX]) / abs(om))
            else:
                lref = max(P[K.P_LMIN], 0.5 * P[K.P_LL], P[K.P_WIN])
                slip = abs(u - a * om) + abs(om) * P[K.P_CONTACT]
                if slip > 0:
                    h = min(h, math.sqrt(tol * lref) / slip)
    steps_time = dur / h
    nrec = info["receptors_in_reach"]
    rho_max = P[K.P_RHOMAX]
    if nrec and rho_max > 0:
        half = math.acos(min(max((y0 - P[K.P_REACH]) / rho_max, -1.0), 1.0))
        sites = nrec * half / math.pi
    else:
        sites = 0.0
    kon = P[K.P_KON] if spec.kinetics.formation else 0.0
    if spec.ligands.placement != "continuum":  # per pair: times the ligands within the lateral reach
        lat2 = max(P[K.P_REACH] ** 2 - spec.linker.rest_length_m**2, 0.0)
        kon *= spec.ligands.density_1_m2 * math.pi * lat2
    koff = math.exp(P[K.P_LOGKOFF0]) if spec.kinetics.rupture else 0.0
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
    """Every array of the compiled loop, in a dict (names as in :func:`tetherflow.adhesion.kernel.run_chunk`).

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
    P[K.P_MOVE] = num.max_move * ln["window"] if (moving_sites and num.max_move is not None) else math.inf
    P[K.P_WIN] = ln["window"]
    P[K.P_FTOL] = D.FORMATION_PATH_TOL_WINDOWS
    P[K.P_HMIN] = num.min_step_s
    P[K.P_STOPY] = num.stop_height_m if num.stop_height_m is not None else -1.0
    P[K.P_LOGKOFF0] = lk0
    P[K.P_BPREF] = basset_prefactor(scenario.fluid.density_kg_m3, scenario.fluid.viscosity_pa_s, a)
    P[K.P_CONTACT] = contact
    P[K.P_RHOMAX] = rho_max
    P[K.P_MAXSTEPS] = num.max_steps
    P[K.P_TSETTLE] = spec.outcomes.settle_fraction * num.duration_s
    P[K.P_PAUSEF] = spec.outcomes.pause_fraction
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
    # thermal motion (issue 22): BDF1 (the noise explicit, adhesion.thermal), whatever numerics.scheme says
    if spec.brownian:
        I[K.I_SCHEME] = 0
        I[K.I_BROWN] = 1 if thermal_drift else 2
    # end thermal motion (issue 22)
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
    S[K.S_MAXNB] = nb
    S[K.S_SHLAST] = float(scenario.flow.rate_at(0.0))
    # the accumulators of the motion (kernel.ACC_COLUMNS): zero at the start; the first-bond snapshot is the start
    # itself when bonds are present there
    acc = np.zeros((K.N_ACC, K.N_A))
    acc[K.ACC_NOW, K.A_X] = spec.start.x_m
    acc[K.ACC_NOW, K.A_TH] = spec.start.angle_rad
    if nb:
        acc[K.ACC_FIRST] = acc[K.ACC_NOW]
        acc[K.ACC_FIRST, K.A_TAKEN] = 1.0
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
        "rows": np.zeros((D.CHUNK_ROWS, K.N_ROW)), "nrows_arr": np.zeros(1, dtype=np.int64),
        "ev": np.zeros((D.CHUNK_EVENTS, K.N_EV)), "nev_arr": np.zeros(1, dtype=np.int64), "acc": acc,
        # thermal motion (issue 22): its own splitmix64 stream and the Wiener path's work array
        "th_rng": np.array([seeds["thermal"].generate_state(1, np.uint64)[0]], dtype=np.uint64),
        "th": thermal.new_work(),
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


_ORDER = ("P", "I", "S", "st", "sv", "seed_arr", "rng", "rho", "phi", "rz", "rorig", "rbond", "rH", "rE",
          "rrate", "rstamp", "cand", "c0", "c1", "ulogk0", "ua", "ub", "src", "dst", "log_k0", "ta", "tb_", "cdf0",
          "bi", "bf", "nb_arr", "tag", "cnt", "lig", "lbound", "tflags", "tmp", "hw", "hrates", "hz", "hlast", "hclock",
          "hzeta", "hcoef", "hb", "rows", "nrows_arr", "ev", "nev_arr", "acc", "th_rng", "th")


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
        "bonds_at_end": int(arr["nb_arr"][0]), "max_bonds": int(S[K.S_MAXNB]), "pause_events": True,
        "accumulators": {row: {col: float(arr["acc"][i, j]) for j, col in enumerate(K.ACC_COLUMNS)}
                         for i, row in enumerate(K.ACC_ROWS)},
        "diagnostics": {"min_gap_m": float(S[K.S_MINGAP]), "max_reynolds": float(S[K.S_MAXRE]),
                        "max_lift_ratio": float(S[K.S_MAXLIFT]), "max_move_per_step_m": float(S[K.S_MAXMOVE]),
                        "pilus_solver_failures": int(S[K.S_PILUSFAIL]),
                        "max_formation_pieces": int(S[K.S_NSUBMAX]), "newton_iterations": int(S[K.S_NNEWTON])},
    })
    # thermal motion (issue 22): what was used, recorded
    if spec.brownian:
        th = arr["th"]
        info["thermal"] = {"kbt_j": float(spec.kinetics.kbt_j), "scheme_used": "euler",
                           "drift": "ito" if thermal_drift else "none",
                           "bridge_refinements": int(th[thermal.T_REFINED]), "path_merges": int(th[thermal.T_MERGED]),
                           "normals_drawn": int(th[thermal.T_DRAWN])}
    # end thermal motion (issue 22)
    final_bonds = {"serial": arr["bi"][: int(arr["nb_arr"][0]), K.BI_SERIAL].copy(),
                   "hazard": arr["bf"][: int(arr["nb_arr"][0]), K.BF_H].copy(),
                   "max_force": arr["bf"][: int(arr["nb_arr"][0]), K.BF_FMAX].copy(),
                   "state": arr["bi"][: int(arr["nb_arr"][0]), K.BI_STATE].copy(),
                   "uncoiled": arr["bf"][: int(arr["nb_arr"][0]), K.BF_U].copy()}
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
