"""Numbers of the many-bond adhesive dynamics, in one place, SI units unless the name says otherwise.

Tags follow docs/physics.md: [paper], [lit], [derived], [inferred], [recalled], [synthetic]; [peer] marks a value
taken from the published parameter set of the peer code extrv (PSGL-1 / E-selectin, its ``params.py``), which
itself follows Hammer & Apte (1992) and Chang, Tees & Hammer (2000).
"""

from __future__ import annotations

# --- the PSGL-1 / E-selectin set of the peer (extrv params.py) ----------------------------------------------------
#: Cell radius, m (4.5 um, a leukocyte) [peer].
PSGL_RADIUS_M = 4.5e-6
#: Temperature, K [peer].
PSGL_TEMPERATURE_K = 310.0
#: Viscosity, Pa s (0.01 P) [peer].
PSGL_VISCOSITY_PA_S = 1.0e-3
#: Cell minus fluid density, kg/m^3 (0.05 g/cm^3) [peer].
PSGL_DENSITY_DIFFERENCE_KG_M3 = 50.0
#: Bond spring constant, N/m (100 dyn/cm) [peer].
PSGL_SPRING_N_PER_M = 0.1
#: Bond rest length, m (27 nm) [peer].
PSGL_REST_LENGTH_M = 27e-9
#: Zero-force unbinding rate, 1/s [peer].
PSGL_K0_1_S = 2.6
#: Bell distance (reactive compliance), m (0.018 nm) [peer].
PSGL_XB_M = 0.018e-9
#: E-selectin surface density on the wall, 1/m^2 (750 per um^2) [peer].
PSGL_LIGAND_DENSITY_1_M2 = 750e12
#: Area rate constant of binding, m^2/s (0.06 um^2/s; times the density: 45 1/s per receptor) [peer].
PSGL_ON_RATE_M2_S = 0.06e-12
#: PSGL-1 molecules on the whole cell [peer].
PSGL_RECEPTOR_COUNT = 20000
#: Repulsion of the peer's calibration: F = F0 tau e^(-tau d) / (1 - e^(-tau d)), F0 in J (F0 / d at contact)
#: and tau in 1/m; it balances the peer cell's weight (0.187 pN) at a gap of 27.1 nm [peer, derived: extrv
#: utils/f_rep.py, whose F0 = 5074.6 kg um^2/s^2 and tau = 1146.4 1/um].
PSGL_REPULSION_F0_J = 5.074616349947093e-9
PSGL_REPULSION_TAU_1_M = 1.146409200818891e9
#: Start gap of the peer's runs, m (0.03 um) [peer].
PSGL_START_GAP_M = 30e-9

# --- defaults of the specification ----------------------------------------------------------------------------------
#: Default capture width of a one-sided tether (hookean, stiff, helix): a bond forms at base-ligand distances
#: from natural length - width to the stretched side [synthetic: a numerical choice, not a measured value].
CAPTURE_WIDTH_M = 5e-9
#: Default stiffness of a one-sided Hookean linker, N/m (200 pN/um, the paper's soft tether [paper]).
HOOKEAN_LINKER_N_PER_M = 200e-6
#: Stiffness of a "stiff" linker, N/m: a one-sided spring so stiff that its stretch under 100 pN is 0.1 nm; the
#: implicit step makes it a rod without resolving its relaxation [setting].
STIFF_LINKER_N_PER_M = 1.0
#: Region-I stiffness of a type 1 pilus used as the series spring of a pilus bond: EA / L with EA = 154 pN, the
#: value measured for P pili (Jass et al. 2004), as a stand-in; unknown for type 1 (physics.md §4) [lit, stand-in].
PILUS_EA_N = 154e-12

#: The bacterium on type 1 pili (presets.type1_pili_spec) [synthetic choices]: the pili's capture width, m, and
#: a repulsion that holds the cell's net weight scale (0.1 pN) at a gap of 20 nm.
PILI_CAPTURE_WIDTH_M = 10e-9
PILI_REPULSION_GAP_M = 20e-9
PILI_REPULSION_FORCE_N = 1e-13

# --- kinetics ------------------------------------------------------------------------------------------------------
#: A formation rate is neglected where the Boltzmann factor exp(-E/k_BT) of the stretched linker is below
#: exp(-FORMATION_ENERGY_CUTOFF_KBT) (e^-30 ~ 1e-13 of the rate at rest length): this sets the reach of the
#: candidate search [setting].
FORMATION_ENERGY_CUTOFF_KBT = 30.0

# --- numerics ------------------------------------------------------------------------------------------------------
#: Default simulated time, s.
DURATION_S = 1.0
#: Default output interval, s.
SAMPLE_INTERVAL_S = 1e-3
#: Default largest adaptive step, s.
MAX_STEP_S = 1e-4
#: Default smallest step, s (an event closer than this to the previous one fires at it).
MIN_STEP_S = 1e-10
#: Default largest move of a near-wall receptor per adaptive step, in binding-window widths: none. The formation
#: hazards are integrated in closed form along each site's path in a step (hazards.site_hazard), so the step is not
#: bounded by the binding window; a number restores the old bound (a site moves at most that many windows a step).
MAX_MOVE_WINDOWS = None
#: Tolerance of the formation integrals along a step, in binding-window widths: each site's path in a step is cut
#: into pieces over which its base-ligand distance is within this of linear (hazards.site_subdivisions), and over
#: each piece the rate is integrated exactly (erf differences) [setting].
FORMATION_PATH_TOL_WINDOWS = 0.01
#: Most pieces of one site's path in a step; a step that needs more is made smaller [setting].
FORMATION_MAX_PIECES = 64
#: Largest change of a bond's log rupture rate over a step (the exact rupture hazard assumes the force linear over
#: the step: a bond loaded at its formation, over the linker's relaxation time drag / stiffness, gets small steps
#: while it loads) [setting].
MAX_BOND_LOG_RATE_CHANGE = 0.5
#: After a bond event the next step is this many relaxation times drag / (bond stiffness) of the cell on its bonds
#: (6 pi mu a / (k n_bonds)), then grows by STEP_GROWTH a step, so the jump onto the new set of bonds is resolved
#: [setting].
EVENT_RESTART_RELAXATIONS = 1.0
#: The implicit step linearises the bond forces about the predicted state; where they differ at the new state from
#: that linearisation by more than this fraction of the largest tension, the step is solved again linearised about
#: the new state (Newton's method), at most NEWTON_MAX_ITER times, else halved [setting].
NEWTON_FORCE_TOL = 1e-3
NEWTON_MAX_ITER = 8
#: Largest relative change of the gap per adaptive step.
MAX_GAP_CHANGE = 0.1
#: Largest growth of the adaptive step from one step to the next.
STEP_GROWTH = 2.0
#: Smallest fraction of the step tried after a rejection (the gap went <= 0 or a value went non-finite).
STEP_SHRINK = 0.25
#: Rows and events kept per chunk of the compiled loop before it returns to Python (which appends them).
CHUNK_ROWS = 1 << 15
CHUNK_EVENTS = 1 << 15
#: Slots of the ligand tile cache (direct-mapped, per direction) and mean ligands per tile.
TILE_SLOTS = 64
TILE_MEAN_LIGANDS = 24.0
#: Largest number of simultaneous bonds.
MAX_BONDS = 100_000
#: Steps (of a binding-window width / 8) of the scan for the linker's formation reach.
REACH_SCAN_STEPS = 200_000
#: Largest formation rate of a receptor-ligand pair (or of a site over a continuum), 1/s: the range of the on-rate
#: (kinetics.on_rate_1_s), and the most its peak k_on0 [k_off(F)/k_off(0)] e^(-E/k_BT) may reach.
FORMATION_RATE_MAX_1_S = 1e12

# --- cost and size limits, checked before any work -------------------------------------------------------------------
#: Cost of one receptor site in the near-wall window, in single-tether time steps (the unit of numerics.max_steps,
#: whose default is tetherflow.constants.MAX_STEPS): a many-bond step costs ~1 us plus 0.2-0.6 us per site near the
#: wall on the development machine (benchmarks/adhesion.py: 0.71 us at 0.1 site, 14.3 us at 75 sites; 15 ms at
#: 44 000 sites), ~1 us a single-tether step [measured].
SITE_STEP_COST = 0.5
#: Bytes of memory per trajectory sample while a run is made and written: 18 float64 columns held about four times
#: over (the loop's buffer chunks, the joined table, the columns, the netCDF encoding) [measured: ~430 B].
BYTES_PER_SAMPLE = 4 * 8 * 18

# --- validity (physics.md §6) -------------------------------------------------------------------------------------
#: Below this gap, m, the continuum lubrication hydrodynamics is outside its range (molecular roughness): warn.
GAP_WARN_M = 0.5e-9
#: Below this gap, m (a tenth of an atom), the run has left the model grossly: invalid (e.g. no repulsion, so only
#: lubrication, which never quite closes the gap, holds the cell off the wall).
GAP_INVALID_M = 1e-11

# --- outcome classification (in the spirit of Chang, Tees & Hammer 2000; thresholds are tetherflow's choice) -------
#: A cell is "paused" while its velocity is below this fraction of the hydrodynamic (free) velocity at its gap.
PAUSE_FRACTION = 0.05
#: Mean velocity below this fraction of the free velocity: firm adhesion.
FIRM_FRACTION = 0.01
#: Mean velocity below this fraction of the free velocity (and bound most of the time): rolling.
ROLLING_FRACTION = 0.5
#: Fraction of the observation time with at least one bond that makes a run "bound most of the time".
BOUND_FRACTION = 0.5
#: A cell that ends unbound for at least this fraction of the run (after it was bound) and is moving away: detached.
DETACH_FRACTION = 0.2
#: Fraction of the run discarded at its start before the averages (the fall to the wall, the first contacts).
SETTLE_FRACTION = 0.2

#: Seed of ``tetherflow run`` on a file with ``[adhesion]`` when ``--seed`` is not given (recorded in the result,
#: so that the run can be repeated exactly).
RUN_SEED = 0
