"""What the compiled loop receives, packed from a scenario: the parameter, switch and tether vectors (every model
choice through :data:`tetherflow.scenario.MODEL_CHOICES`, every tether through its own ``pack``), the S(t) table
and its breakpoints, the history's work arrays and the bond's; and the quantities read back from the same packing
(the stop height, the effective mass, the quasi-steady fluid force)."""

from __future__ import annotations

import numpy as np

from .. import _codes as K
from .. import constants as C
from ..bonds import bond_state_new
from ..hydro.expsum import sqrt_kernel_modes
from ..hydro.history import l1_weights
from ..scenario import Scenario, model_code
from .forces import fluid_affine, fluid_constants, fluid_model, masses
from .schemes import REGISTRY as SCHEMES
from .thermal import thermal_state
from .timescales import adaptive_h_min, error_scales, natural_time_s

__all__ = ["effective_mass_kg", "fluid_force", "pack", "stop_height_m"]


def shear_table(scenario: Scenario):
    """(times, rates) arrays of S(t) for the loop; a constant shear is a one-entry table."""
    fl = scenario.flow
    if fl.is_constant:
        return np.array([0.0]), np.array([fl.shear_rate_1_s])
    return np.array(fl.times_s, dtype=float), np.array(fl.rates_1_s, dtype=float)


#: Where the single-tether loop reads each switch and model choice of the force model (:func:`pack_forces`).
FORCE_FLAGS = {"parallel": K.F_PAR, "parallel_model": K.F_PARMODEL, "normal": K.F_NORM, "normal_model": K.F_NORMMODEL,
               "lift": K.F_LIFT, "buoyancy": K.F_BUOY, "basset": K.F_BASSET, "basset_integrand": K.F_BINT,
               "basset_wall": K.F_BWALL, "inertia": K.F_INERTIA, "added_mass": K.F_ADDED}


def pack_forces(fm, flags, at: dict) -> None:
    """Write the force model's switches (0 / 1) and model choices (their codes, :func:`tetherflow.scenario.model_code`)
    into the switch vector ``flags`` of a loop, each ForceModel field named in ``at`` at its index there (the
    single-tether loop's places: :data:`FORCE_FLAGS`; the many-bond loop names its own)."""
    for name, i in at.items():
        value = getattr(fm, name)
        flags[i] = model_code(name, value) if isinstance(value, str) else value


def pack(scenario: Scenario, dt: float, t_max: float):
    """(p, flags, tp): the parameter and switch vectors of the loop (indices in :mod:`tetherflow._codes`) and the
    tether's own parameter vector."""
    num = scenario.numerics
    p = np.zeros(K.N_PARAMS)
    p[K.P_R] = scenario.cell.radius_m
    p[K.P_ETA] = scenario.fluid.viscosity_pa_s
    p[K.P_RHOF] = scenario.fluid.density_kg_m3
    p[K.P_RHOS] = scenario.cell.density_kg_m3
    p[K.P_G] = scenario.gravity_m_s2
    p[K.P_R0] = scenario.start_distance_m
    p[K.P_DT] = dt
    p[K.P_TMAX] = t_max
    p[K.P_STOPY] = scenario.stop_height_m
    if num.adaptive:
        unit = natural_time_s(scenario)
        rtol = num.rtol if num.rtol is not None else C.ADAPTIVE_RTOL
        xs, vs, ts = error_scales(scenario)
        p[K.P_RTOL] = rtol
        p[K.P_ATOL_X] = num.atol_position_m if num.atol_position_m is not None else rtol * xs
        p[K.P_ATOL_V] = rtol * vs
        p[K.P_ATOL_T] = num.atol_tension_n if num.atol_tension_n is not None else rtol * ts
        p[K.P_HMIN] = min(adaptive_h_min(scenario, unit, t_max), dt)
        p[K.P_HMAX] = C.ADAPTIVE_MAX_STEP * min(unit, t_max)
        p[K.P_NMAX] = num.max_steps
    f = np.zeros(K.N_FLAGS, dtype=np.int64)
    fm = scenario.forces
    pack_forces(fm, f, FORCE_FLAGS)
    f[K.F_HIST] = model_code("history", num.history)
    f[K.F_ADAPTIVE] = num.adaptive
    f[K.F_KIND] = scenario.tether.CODE
    if fm.brownian:  # thermal motion (physics.md §11; engine.thermal): k_BT, the drift mode, the noise's state
        p[K.P_KBT] = scenario.fluid.kbt_j
        f[K.F_BROWN] = 1 + model_code("brownian_drift", fm.brownian_drift)
        f[K.F_SEED] = thermal_state(num.seed)
    SCHEMES[num.scheme].pack(p, f)
    return p, f, scenario.tether.pack()


def stop_height_m(scenario: Scenario) -> float:
    """The height of the centre (m) at which a run stops (physics.md §1), as the loop receives it (its parameter
    P_STOPY): the scenario's own stop height where it has one, else STOP_HEIGHT_RADII radii."""
    p, _, _ = pack(scenario, 1.0, 1.0)
    return float(p[K.P_STOPY])


def effective_mass_kg(scenario: Scenario) -> float:
    """m_eff = m + m_A (kg) of the sphere as the engine integrates it (physics.md §2; 0 with inertia off)."""
    p, f, _ = pack(scenario, 1.0, 1.0)
    return float(masses(p, f)[0])


def fluid_force(scenario: Scenario):
    """The quasi-steady fluid force of the scenario as a function ``force(y_m, vx_m_s, vy_m_s, shear_rate_1_s) ->
    (F_x, F_y)`` in N: wall-corrected drag, lift and buoyancy minus weight on the sphere with its centre at height
    y moving with (vx, vy), as the scenario's ForceModel chooses them (physics.md §3.1-3.3), without the Basset
    history and the inertia. It evaluates the engine's own :func:`~tetherflow.engine.forces.fluid_affine` (one
    implementation), for peers such as an ODE solver of the history-free model; the switches are read once here."""
    p, f, _ = pack(scenario, 1.0, 1.0)
    f[K.F_BASSET] = 0
    model, consts = fluid_model(f), fluid_constants(p, f)

    def force(y_m, vx_m_s, vy_m_s, shear_rate_1_s):
        f0x, f0y, mxx, mxy, myy, *_ = fluid_affine(model, consts, y_m, shear_rate_1_s, vx_m_s, 0.0, 0.0, 0.0, y_m,
                                                   0.0)
        return f0x + mxx * vx_m_s + mxy * vy_m_s, f0y + myy * vy_m_s

    return force


def history_buffers(scenario: Scenario, n_max: int, h_min: float, t_max: float):
    """Work arrays of the history integral: the exponential modes (hydro.expsum) and the exact sums' increments."""
    if not scenario.forces.basset:
        z = np.zeros((2, 1))
        return (np.zeros(1), np.ones(1), z, np.zeros((2, 2)), np.zeros(3), np.zeros(1), np.zeros((3, 1)),
                np.zeros(2), np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(2), 0)
    if scenario.numerics.history == "l1":
        z = np.zeros((2, 1))
        return (np.zeros(1), np.ones(1), z, np.zeros((2, 2)), np.zeros(3), np.zeros(1), np.zeros((3, 1)),
                l1_weights(n_max + 2), np.zeros((n_max + 2, 2)), np.zeros((n_max + 2, 2)), np.zeros(2), 0)
    ker = sqrt_kernel_modes(h_min, max(t_max, 2 * h_min), scenario.numerics.history_tol)
    m = ker.n_modes
    # (writeable copies, as the placeholders above: read-only modes would compile a second run_loop, ~7 s)
    return (np.array(ker.weights, dtype=float), np.array(ker.rates, dtype=float), np.zeros((2, m)), np.zeros((2, 2)),
            np.zeros(3), np.zeros(m), np.zeros((3, m)), np.zeros(2), np.zeros((1, 2)), np.zeros((1, 2)),
            np.zeros(2), m)

def bond_arrays(bond):
    """The bond's kernel arrays and its fresh state (an empty bond when there is none)."""
    if bond is None:
        z_i, z_f = np.zeros(0, dtype=np.int64), np.zeros(0)
        return np.array([0, 1, 0], dtype=np.int64), z_i, z_i, z_f, z_f, z_f, np.zeros(3)
    src, dst, log_k0, a, b, n_states, markov, p0 = bond.kernel_arrays()
    bint = np.array([1, n_states, int(markov)], dtype=np.int64)
    return bint, src, dst, log_k0, a, b, bond_state_new(n_states, p0)


def breakpoints(scenario: Scenario, t_max: float) -> np.ndarray:
    """The kinks of S(t) inside (0, t_max): adaptive steps land on them."""
    fl = scenario.flow
    if fl.is_constant:
        return np.zeros(0)
    ts = np.asarray(fl.times_s, dtype=float)
    return np.ascontiguousarray(ts[(ts > 0) & (ts < t_max)])
