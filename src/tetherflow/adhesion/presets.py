"""Named cases of the many-bond dynamics: the peer's PSGL-1 / E-selectin leukocyte, a bacterium on type 1 pili,
and the single-tether limit of a tetherflow scenario (the bridge to :func:`tetherflow.simulate`)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..bonds import BellBond, Bond, fimh_mannose, thermal_energy_j
from ..presets import force_model
from ..scenario import Cell, Flow, Fluid, ForceModel, Scenario
from ..tethers import Hookean, Stiff
from ..units import to_si
from ..validation import ParameterError
from . import defaults as D
from .spec import (
    AdhesionCase,
    AdhesionNumerics,
    AdhesionSpec,
    Kinetics,
    Ligands,
    Linker,
    Receptors,
    Repulsion,
    Start,
    placeholder,
)

#: Force switches of the peer comparison: wall-corrected drag only (the peer has no lift, Basset or inertia).
PEER_FORCES = ForceModel(parallel=True, normal=True, lift=False, buoyancy=True, basset=False, inertia=False,
                         added_mass=False, parallel_model="gcb_split", normal_model="brenner",
                         basset_integrand="relative", basset_wall="none")
#: Every force tetherflow has: the exact preset's choices (relative-velocity Basset, no wall factor) with lift,
#: Basset, inertia and added mass on.
FULL_FORCES = dataclasses.replace(force_model("exact"), normal_model="brenner")


def psgl1_eselectin_scenario(shear_rate="100 1/s", *, physics: str = "peer", flow: Flow | None = None) -> Scenario:
    """The peer's leukocyte (extrv params.py): r = 4.5 um, eta = 1 mPa s, rho_s - rho_f = 50 kg/m^3 [peer], in
    shear ``shear_rate`` (or the time-dependent ``flow``). ``physics``: "peer" (drag only, :data:`PEER_FORCES`) or
    "full" (lift, Basset, added mass and inertia too, :data:`FULL_FORCES`)."""
    if physics not in ("peer", "full"):
        raise ParameterError(f"physics = {physics!r} is not one of: peer, full")
    s = to_si("shear_rate", shear_rate, "rate")
    flow = flow if flow is not None else Flow(shear_rate_1_s=s)
    tether, numerics = placeholder(D.PSGL_RADIUS_M, D.PSGL_START_GAP_M, flow)
    return Scenario(
        cell=Cell(radius_m=D.PSGL_RADIUS_M, density_kg_m3=1000.0 + D.PSGL_DENSITY_DIFFERENCE_KG_M3),
        flow=flow,
        tether=tether,
        numerics=numerics,
        fluid=Fluid(density_kg_m3=1000.0, viscosity_pa_s=D.PSGL_VISCOSITY_PA_S),
        forces=PEER_FORCES if physics == "peer" else FULL_FORCES,
        preset="exact",
    )


def _pair_rate_for(continuum_rate_1_s, spec: AdhesionSpec) -> float:
    """The per-pair on-rate that gives a receptor at the rest height above a Poisson wall the same mean formation
    rate as the continuum model: k_pair = k_continuum / (density x integral of the formation factor over the wall)
    [derived]."""
    from .linker import formation_rate, linker_numbers

    ln = linker_numbers(spec)
    s0 = spec.linker.rest_length_m
    rmax = math.sqrt(max(ln["reach"] ** 2 - s0**2, 0.0))
    r = np.linspace(0.0, rmax, 4001)
    one = dataclasses.replace(spec, kinetics=dataclasses.replace(spec.kinetics, on_rate_1_s=1.0))
    g = formation_rate(one, np.sqrt(s0**2 + r**2))
    area = float(np.trapezoid(2 * np.pi * r * g, r))
    return continuum_rate_1_s / (spec.ligands.density_1_m2 * area)


def psgl1_eselectin_spec(*, wall: str = "continuum", duration_s: float = 1.0, receptors: int = D.PSGL_RECEPTOR_COUNT,
                         **numerics) -> AdhesionSpec:
    """The peer's PSGL-1 / E-selectin set [peer]: 20000 PSGL-1 sites uniformly on the cell, E-selectin at 750 per
    um^2 on the wall, Bell bond k0 = 2.6 1/s, x_b = 0.018 nm at 310 K, a spring of 100 dyn/cm and rest length 27 nm,
    binding 0.06 um^2/s x density = 45 1/s at rest length, the peer's repulsion, start at a gap of 30 nm.

    ``wall``: "continuum" (the peer's model: a site binds the point straight below it) or "random" (a Poisson field
    of discrete ligands, per-pair rate matched to the continuum at the rest height, :func:`_pair_rate_for`).
    Other keywords go to :class:`AdhesionNumerics`.
    """
    kbt = thermal_energy_j(D.PSGL_TEMPERATURE_K)
    bond = BellBond(k0_1_s=D.PSGL_K0_1_S, x_b_m=D.PSGL_XB_M, kbt_j=kbt, name="psgl1_eselectin", provenance="lit")
    k_cont = D.PSGL_ON_RATE_M2_S * D.PSGL_LIGAND_DENSITY_1_M2
    spec = AdhesionSpec(
        receptors=Receptors(count=receptors, placement="random"),
        ligands=Ligands(density_1_m2=D.PSGL_LIGAND_DENSITY_1_M2, placement=wall),
        linker=Linker(kind="spring", stiffness_n_per_m=D.PSGL_SPRING_N_PER_M, rest_length_m=D.PSGL_REST_LENGTH_M),
        kinetics=Kinetics(bond=bond, on_rate_1_s=k_cont),
        repulsion=Repulsion("hammer_apte", D.PSGL_REPULSION_F0_J, D.PSGL_REPULSION_TAU_1_M),
        start=Start(gap_m=D.PSGL_START_GAP_M),
        numerics=AdhesionNumerics(duration_s=duration_s, **numerics),
    )
    if wall != "continuum":
        spec = dataclasses.replace(spec, kinetics=dataclasses.replace(spec.kinetics,
                                                                        on_rate_1_s=_pair_rate_for(k_cont, spec)))
    return spec


def type1_pili_spec(*, n_pili: int = 200, pilus_length_m: float = 1e-6, mannose_density_1_m2: float = 1e15,
                    on_rate_1_s: float = 10.0, bond: Bond | None = None, duration_s: float = 1.0,
                    **numerics) -> AdhesionSpec:
    """A bacterium on ``n_pili`` type 1 pili (tetherflow's HelixPilus per bond, in series with a region-I spring of
    EA / L), FimH tips binding mannose on the wall. [synthetic] choices: mannose density (1000 per um^2), on-rate,
    the capture width (10 nm), the FimH bond (:func:`tetherflow.bonds.fimh_mannose`, itself [synthetic]).
    Use with a scenario of the bacterium (e.g. r = 0.7 um)."""
    return AdhesionSpec(
        receptors=Receptors(count=n_pili, placement="fibonacci"),
        ligands=Ligands(density_1_m2=mannose_density_1_m2, placement="random"),
        linker=Linker(kind="helix", rest_length_m=pilus_length_m, capture_width_m=D.PILI_CAPTURE_WIDTH_M),
        kinetics=Kinetics(bond=bond if bond is not None else fimh_mannose(), on_rate_1_s=on_rate_1_s),
        repulsion=Repulsion.balanced(D.PILI_REPULSION_GAP_M, D.PILI_REPULSION_FORCE_N),
        start=Start(gap_m=0.3 * pilus_length_m),
        numerics=AdhesionNumerics(duration_s=duration_s, **numerics),
    )


def single_tether_case(scenario: Scenario, *, rupture: bool = False, sample_interval_s: float | None = None,
                       bond: Bond | None = None, step_s: float | None = None, max_move: float | None = None,
                       max_step_s: float | None = None) -> AdhesionCase:
    """The one-bond, no-rotation limit of a single-tether scenario with a Hookean tether: one site at the centre
    (a central force, as in the single-tether engine), a one-sided spring of the tether's stiffness and rest
    distance R0, anchored at the origin, the cell started at (0, R0) with the flow's velocity at its centre (the
    engine's start, physics.md §1) and its rotation locked, stopped at the scenario's stop height, no repulsion, no
    formation. With ``rupture=False`` the bond only accumulates its hazard (``hazard_sum`` is then -ln S(t), the
    deterministic survival); with True it breaks at a sampled time.

    The same forces act as in :func:`tetherflow.simulate` when the scenario uses parallel_model "gcb_split" (the
    engine's non-rotating sphere) and normal_model "brenner": both engines call the same wall kernels
    (:mod:`tetherflow.hydro.resistance`). With ``step_s`` the engine's uniform step and ``sample_interval_s`` equal
    to it (every step recorded, so that the largest tension of the samples is that of the steps, as the engine's
    peak is), the two agree to ~1e-7 in the time to the wall, the peak tension and the hazard
    (tests/test_adhesion_single_tether.py).
    """
    if not isinstance(scenario.tether, Hookean):
        raise ParameterError(f"tether = {scenario.tether!r} is not a Hookean tether: the single-tether limit of "
                             "the many-bond dynamics needs a spring")
    if scenario.forces.parallel and scenario.forces.parallel_model != "gcb_split":
        raise ParameterError(f"forces.parallel_model = {scenario.forces.parallel_model!r}: the many-bond dynamics "
                             "has the exact GCB resistance only; use 'gcb_split' for the comparison")
    from ..engine import time_step

    a = scenario.cell.radius_m
    r0 = scenario.start_distance_m
    _dt, t_max = time_step(scenario)
    kb = bond if bond is not None else BellBond(k0_1_s=1e-3, x_b_m=0.5e-9, name="probe", provenance="user")
    spec = AdhesionSpec(
        receptors=Receptors(count=1, placement="centre"),
        ligands=Ligands(density_1_m2=0.0, placement="random"),
        linker=Linker(kind="hookean", stiffness_n_per_m=scenario.tether.stiffness_n_per_m, rest_length_m=r0),
        kinetics=Kinetics(bond=kb, on_rate_1_s=0.0, formation=False, rupture=rupture),
        repulsion=Repulsion("none", 0.0, 1.0),
        start=Start(gap_m=r0 - a, bonds=((0, 0.0, 0.0),), velocity="flow"),
        numerics=AdhesionNumerics(duration_s=t_max, sample_interval_s=sample_interval_s or t_max / 2000,
                                  stop_height_m=scenario.stop_height_m, step_s=step_s, max_move=max_move,
                                  max_step_s=max_step_s or t_max / 4000, stop_when_unbound=rupture),
        motion="no_rotation",
    )
    return AdhesionCase(scenario, spec)


def bare_sphere_case(*, radius_m: float = 1e-6, gap_m: float = 1e-7, shear_rate_1_s: float = 100.0,
                     gravity_m_s2: float = 0.0, duration_s: float = 1e-3, step_s: float | None = 1e-4,
                     forces: ForceModel | None = None, density_kg_m3: float = 1070.0) -> AdhesionCase:
    """A sphere without receptors or repulsion near the wall in shear (the free-sphere and settling checks):
    no gravity by default, wall-corrected drag only unless ``forces`` is given."""
    fm = forces if forces is not None else dataclasses.replace(PEER_FORCES, buoyancy=gravity_m_s2 > 0)
    sc = Scenario(cell=Cell(radius_m=radius_m, density_kg_m3=density_kg_m3), flow=Flow(shear_rate_1_s=shear_rate_1_s),
                  tether=Stiff(length_m=max(2 * radius_m, 1e-9)), forces=fm, gravity_m_s2=gravity_m_s2, preset="exact")
    spec = AdhesionSpec(receptors=Receptors(count=0), ligands=Ligands(density_1_m2=0.0),
                        repulsion=Repulsion("none", 0.0, 1.0), start=Start(gap_m=gap_m),
                        numerics=AdhesionNumerics(duration_s=duration_s, sample_interval_s=duration_s / 10,
                                                  step_s=step_s))
    return AdhesionCase(sc, spec)
