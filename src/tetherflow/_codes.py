"""Integer codes and array indices shared by the Python front end and the compiled kernels (a leaf module: it
imports nothing, so the model layer, the tethers and the engine can all use it)."""

# --- float parameter vector p (engine.pack) ---------------------------------------------------------------------
P_R = 0  # sphere radius, m
P_ETA = 1  # dynamic viscosity, Pa s
P_RHOF = 2  # fluid density, kg/m^3
P_RHOS = 3  # cell density, kg/m^3
P_G = 4  # gravity, m/s^2
P_R0 = 5  # anchor-to-centre rest distance, m
P_DT = 6  # time step (uniform) or initial step (adaptive), s
P_TMAX = 7  # time limit, s
P_STOPY = 8  # stop height of the centre, m
P_RTOL = 9  # adaptive: relative tolerance
P_ATOL_X = 10  # adaptive: absolute tolerance on the position, m
P_ATOL_T = 11  # adaptive: absolute tolerance on the tension, N
P_HMIN = 12  # adaptive: smallest step, s
P_HMAX = 13  # adaptive: largest step, s
P_NMAX = 14  # adaptive: largest number of steps (numerics.max_steps)
P_ATOL_V = 15  # adaptive: absolute tolerance on the velocity, m/s
P_LOCAL_X = 16  # the scheme's local extrapolation: the fraction of Milne's estimate taken off a step (0: none)
P_KBT = 17  # thermal motion (forces.brownian): k_B T of the fluid, J (0 when off)
N_PARAMS = 18

# --- integer flag vector ----------------------------------------------------------------------------------------
F_PAR = 0
F_PARMODEL = 1
F_NORM = 2
F_NORMMODEL = 3
F_LIFT = 4
F_BUOY = 5
F_BASSET = 6
F_BINT = 7
F_BWALL = 8
F_INERTIA = 9
F_ADDED = 10
F_HIST = 11  # HIST_EXACT or HIST_EXP
F_SAVE = 12  # initial recording stride (steps per row; the buffer is thinned as it fills)
F_ORDER = 13  # the scheme's BDF order (engine.schemes: Scheme.pack)
F_ADAPTIVE = 14  # 0 uniform step, 1 error-controlled step
F_KIND = 15  # the tether kind (KIND_*)
F_NBREAK = 16  # number of breakpoints of S(t) the step lands on
F_BROWN = 17  # thermal motion: 0 off, else 1 + the drift mode (tetherflow.brownian.DRIFT_*)
F_SEED = 18  # thermal motion: the splitmix64 state the run starts from (an int64 holding the uint64's bits)
N_FLAGS = 19

# --- model choices (the strings are in scenario.MODEL_CHOICES) ----------------------------------------------------
DRIFT_ITO = 0  # forces.brownian_drift: the analytic Ito drift k_BT div M (tetherflow.brownian)
DRIFT_RFD = 1  # random finite differences (Delong et al. 2014)
DRIFT_NONE = 2  # no drift (wrong near the wall: for the validation tests)
PAR_GCB_2H = 0
PAR_GCB = 1
PAR_GCB_SPLIT = 2
NORMAL_SCHAFFER = 0
NORMAL_BRENNER = 1
BASSET_BODY = 0
BASSET_RELATIVE = 1
BASSET_WALL_NONE = 0
BASSET_WALL_KPERP = 1
HIST_EXACT = 0  # product integration of the interpolant over every interval (O(N) a step): the reference
HIST_EXP = 1  # the newest interval exact, the older ones through the exponential modes (O(N_exp) a step)
# the schemes' codes (engine.schemes.REGISTRY, one module each)
SCHEME_EULER = 0  # physics.md §7: backward Euler in the velocity, lagged geometry, L1 history (first order)
SCHEME_BDF2 = 1  # BDF2 with extrapolated geometry and the quadratic-interpolant history (second order)
SCHEME_BDF2X = 2  # adaptive BDF2 with local extrapolation by Milne's estimate (third order, history-free)

# --- tether kinds (tethers.REGISTRY) --------------------------------------------------------------------------
KIND_FREE = 0
KIND_STIFF = 1
KIND_HOOKEAN = 2
KIND_HELIX = 3

#: Length of every tether's parameter vector (each kind uses the first few, see its module).
N_TETHER_PARAMS = 8

# --- generalised coordinates g of the state (the tether kind decides what they mean) -----------------------------
# polar kinds: g = (theta, R, u, stretch); the free sphere: g = (x, y, 0, 0)
G_A, G_B, G_C, G_D = 0, 1, 2, 3
N_G = 4

# --- output columns: declared in tetherflow.columns (one table: the recorder, result.SERIES, the netCDF names) --

# --- diagnostics every run accumulates over every step, whatever it records ----------------------------------------
D_PEAK_T = 0  # largest tension over the steps before the last one, N (the last is the row at the stop)
D_PEAK_TIME = 1  # its time, s
D_MAX_MOVE = 2  # largest displacement of the centre in one step / anchor-to-centre rest distance
D_MAX_DU = 3  # helix: largest change of the uncoiled length in one step / u_max
D_SOLVER_FAIL = 4  # steps whose tether solve did not converge
D_MAX_RE = 5  # largest particle Reynolds number over every step
D_MAX_LIFT = 6  # largest y / min(nu/|w|, sqrt(nu/S)) over every step (lift validity, physics.md §3.2)
D_STEPS = 7  # accepted steps
D_F_PREV = 8  # force on the bond at the step before the last, N (for the exact partial step to the stop height)
D_SAVE = 9  # final recording stride (steps per row)
D_REJECTED = 10  # adaptive: rejected steps
D_H_MIN = 11  # smallest accepted step, s
D_H_MAX = 12  # largest accepted step, s
D_ERR_MAX = 13  # adaptive: largest accepted error estimate (in units of the tolerance)
D_STEP_UNDERFLOW = 14  # adaptive: steps taken at the smallest step with the error still above the tolerance
D_T_NOW = 15  # the simulated time reached so far, s (read by a progress bar while the loop runs)
D_STEP_LIMIT = 16  # adaptive: 1 if the run stopped at numerics.max_steps
N_DIAG = 17

# --- bond integer descriptor ----------------------------------------------------------------------------------------
B_HAS, B_NSTATES, B_MARKOV = 0, 1, 2
N_BINT = 3

# --- stop codes --------------------------------------------------------------------------------------------------
STOP_RUNNING = 0
STOP_WALL = 1
STOP_TIME = 2
STOP_NONFINITE = 3
STOP_REASONS = {
    STOP_RUNNING: "running",
    STOP_WALL: "wall",
    STOP_TIME: "time_limit",
    STOP_NONFINITE: "non_finite",
}
