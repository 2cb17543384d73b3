"""Physical constants and model defaults, in one place, SI units unless the name says otherwise.

Sources are given beside each value; tags follow docs/physics.md: [paper], [lit], [derived], [inferred],
[recalled], [synthetic].
"""

from __future__ import annotations

#: Standard gravity, m/s^2 (physics.md §3.3).
GRAVITY_M_S2 = 9.81

#: Boltzmann constant, J/K (exact, SI 2019).
BOLTZMANN_J_K = 1.380649e-23

#: Default thermal energy k_B T, J (4.11 pN nm; physics.md §5).
KBT_DEFAULT_J = 4.11e-21

#: Default temperature of the fluid for thermal motion (``fluid.temperature``, forces.brownian), K: 37 degC, the
#: body temperature at which the bacterial adhesion experiments of physics.md §11 are run. The thermal energy of
#: the sphere's Brownian motion is k_B times it, whatever the bond's own k_BT (a parameter of its force law).
TEMPERATURE_DEFAULT_K = 310.0
#: Valid range of ``fluid.temperature``, K (a liquid: from supercooled to superheated water, generously).
TEMPERATURE_RANGE_K = (200.0, 500.0)

#: Default fluid density, kg/m^3 (water; physics.md §3.5 [inferred from Table 1's buoyancy column]).
FLUID_DENSITY_KG_M3 = 1000.0

#: Default dynamic viscosity, Pa s (1.0 mPa s; physics.md §3.5).
VISCOSITY_PA_S = 1.0e-3

#: Default cell density, kg/m^3 (physics.md §3.5 [inferred]: rho_s - rho_f ~ 70 kg/m^3 fixes Table 1's buoyancy).
CELL_DENSITY_KG_M3 = 1070.0

#: Stop when the centre reaches this height in sphere radii (physics.md §1 [paper]); the default of
#: ``numerics.stop_height``.
STOP_HEIGHT_RADII = 1.2
#: Valid range of ``numerics.stop_height`` in sphere radii: above contact (a gap of at least 0.1 % of r, where the
#: wall corrections are still evaluated accurately, hydro.wall) and at most 1000 r (it must also lie below the
#: start height, checked with the tether).
STOP_HEIGHT_RANGE_RADII = (1.001, 1e3)

#: Default number of time steps per natural time unit 1/S (physics.md §7: Table 1 converges at ~400).
STEPS_PER_SHEAR_TIME = 400

#: Default simulated time limit in units of 1/S (the cell reaches the wall at S t ~ 3-4 for L = 2 r).
MAX_SHEAR_TIMES = 60.0

#: Most time samples a trajectory keeps; longer runs record every k-th step (and always the last).
MAX_SAVED_ROWS = 2**18

#: Particle Reynolds number above which the additive low-Re model is outside its range (physics.md §6;
#: the paper stays below 0.15 and the additive approach is validated for Re <~ 1).
REYNOLDS_WARN = 1.0

#: Lift validity (physics.md §3.2): warn when y / min(nu/|w|, sqrt(nu/S)) exceeds this ratio. The paper treats
#: "y << min(...)" as y < min(...): it keeps r = 5 um, S = 2000 1/s (ratio 0.67) and drops S = 1e4 1/s (ratio 1.5).
LIFT_VALIDITY_RATIO = 1.0

#: Largest exponent argument used in rate laws (exp(700) ~ 1e304, just below float64 overflow).
EXP_ARG_CAP = 700.0

# --- helix-like type 1 pilus (physics.md §4) -----------------------------------------------------------------------
#: Steady-state uncoiling force F_ss, N (30 +- 2 pN, Andersson et al. 2007) [lit].
PILUS_FSS_N = 30e-12
#: Corner speed v* of the force-velocity curve, m/s (~6 nm/s, Andersson et al. 2007) [lit].
PILUS_CORNER_SPEED_M_S = 6e-9
#: Length gained per opened subunit, m (5.0 +- 0.3 nm, Forero et al. 2006, AFM) [lit].
PILUS_SUBUNIT_OPENING_M = 5.0e-9
#: Distance to the transition state of the opening reaction, m (~0.59 nm) [recalled].
PILUS_DX_AB_M = 0.59e-9
#: Rise of the helical rod per subunit, m (27 subunits per 19.31 nm repeat, Hahn et al. 2002) [lit].
PILUS_ROD_RISE_M = 0.715e-9

# --- when a run is invalid (physics.md §6: leaving a model's range grossly, or failing numerically) -------------
#: Particle Reynolds number above which a run is marked invalid: ten times the range of the additive low-Re model.
REYNOLDS_INVALID = 10.0

#: Lift validity ratio y / min(nu/|w|, sqrt(nu/S)) above which a run is marked invalid (ten times the range).
LIFT_INVALID_RATIO = 10.0

#: Largest displacement of the centre in one step, as a fraction of the anchor-to-centre rest distance, that the
#: step still resolves; a larger one marks the run invalid (the default step moves the cell ~1/400 of it).
MAX_MOVE_PER_STEP = 0.05

#: Largest change of a pilus' uncoiled length in one step, as a fraction of its range u_max, that the step resolves.
MAX_EXTENSION_JUMP = 0.05

#: Largest tether tension a valid run may reach, N (the rate laws stop at 1 N; every bond has long broken there).
MAX_TENSION_N = 1.0

# --- cost limits, checked before any work (raise them in [numerics]) ---------------------------------------------
#: Default largest number of time steps of one run (numerics.max_steps): ~15 min at ~1 us a step.
MAX_STEPS = 10**9

#: Default largest number of time steps with the O(N^2) L1 history reference (numerics.max_l1_steps): ~1 min.
MAX_L1_STEPS = 300_000

# --- valid ranges of the inputs (outside them a value is refused; they bracket every cell, fluid and tether the
# --- model is meant for by orders of magnitude, and keep the arithmetic far from under- and overflow) -----------
#: Cell radius, m: 1 nm to 1 cm.
RADIUS_RANGE_M = (1e-9, 1e-2)
#: Tether length, m: 0.1 nm to 1 m.
LENGTH_RANGE_M = (1e-10, 1.0)
#: Dynamic viscosity, Pa s: 1 uPa s (gases) to 10 kPa s.
VISCOSITY_RANGE_PA_S = (1e-6, 1e4)
#: Fluid and cell densities, kg/m^3.
DENSITY_RANGE_KG_M3 = (1e-2, 1e5)
#: Largest shear rate, 1/s.
SHEAR_RATE_MAX_1_S = 1e9
#: Largest gravity, m/s^2 (a centrifuge at 1000 g).
GRAVITY_MAX_M_S2 = 1e4
#: Largest Hookean or series-spring stiffness, N/m.
STIFFNESS_MAX_N_PER_M = 1e12
#: Largest time anywhere in an input (flow profiles, time limits), s (~30,000 years).
TIME_MAX_S = 1e12
#: Smallest and largest accuracy asked of the exponential-sum history kernel (double precision bounds it).
HISTORY_TOL_RANGE = (1e-14, 1e-2)

# --- flow chambers (tetherflow.channel) ---------------------------------------------------------------------------
#: Largest height of the cell's top above the wall (start distance R0 + r), as a fraction of the channel's depth
#: H (plate gap or tube diameter): near the wall u = S y (1 - y/H), so at 10 % of H the flow is within 10 % of the
#: linear shear the model assumes (and the shear rate at the cell's centre within ~15 %). Above it: an error.
CHANNEL_FIT_FRACTION = 0.1
#: Channel Reynolds number rho U D_h / eta above which the flow may leave the laminar range (pipe and duct flows
#: turn transitional above ~2000-2300; Shah & London 1978): a warning, the Poiseuille profile may not hold.
CHANNEL_REYNOLDS_LAMINAR = 2000.0
#: Valid range of a channel's height, width or diameter, m (100 nm to 1 m).
CHANNEL_SIZE_RANGE_M = (1e-7, 1.0)
#: Largest volumetric flow rate, m^3/s (1 m^3/s; a syringe pump gives ~1e-12 to 1e-6).
FLOW_RATE_MAX_M3_S = 1.0

# --- sweep limits, checked when a sweep is planned (raise them with max_points= / max_result_bytes=) --------------
#: Largest number of points of one sweep.
SWEEP_MAX_POINTS = 10**7
#: Largest estimated size of a sweep's result in memory, bytes (4 GiB).
SWEEP_MAX_RESULT_BYTES = 4 * 2**30
#: Bytes per point assumed for the status, error and warning strings when estimating a result's size.
SWEEP_STRING_BYTES_PER_POINT = 1024
#: Two values of one sweep axis closer than this (relative, in SI) are the same point ("1 um" and "1000 nm"): refused.
SWEEP_SAME_VALUE_RTOL = 1e-9

# --- adaptive steps (numerics.adaptive) -------------------------------------------------------------------------
#: Default relative tolerance of the adaptive step.
ADAPTIVE_RTOL = 1e-6
#: Smallest and largest adaptive step, in natural time units (1/S or the settling time): the exponential-sum
#: history kernel is built for lags from the smallest step to the run length.
ADAPTIVE_MIN_STEP = 1e-7
ADAPTIVE_MAX_STEP = 0.1
#: With the Basset force, the smallest step is ADAPTIVE_MIN_STEP times (rtol / ADAPTIVE_RTOL)^this below the default
#: tolerance. The history force of a cell started at rest relative to the fluid grows as t^(1/2), and so does the
#: tension: Milne's estimate of a step h ~ t there is ~ c t^(1/2), under the tolerance only once t (and so h) is
#: small enough. The steps the controller takes there (Table 1 case): 1.7e-10, 4.8e-12, 3.3e-13, 2.3e-14 s at
#: rtol 1e-6, 1e-8, 1e-9, 1e-10; with the floor at 1e-7 natural units (1e-10 s) the runs at rtol 1e-8 and below
#: took steps at the floor with their error above the tolerance and came back "invalid" (step_underflow).
ADAPTIVE_MIN_STEP_HISTORY_POWER = 1.5
#: First adaptive step, in natural time units, times rtol^(1/3) (the controller grows it from there).
ADAPTIVE_FIRST_STEP = 0.05
