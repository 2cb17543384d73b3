"""The one adapter between the inference package and the rest of tetherflow (engine, scenarios, scenario files).

Every call into the simulation engine, the scenario dataclasses and the scenario-file machinery goes through this
module, so a restructuring of those only needs this file adapted. What the inference package needs:

- :func:`load_scenario` — a scenario file -> (Scenario, Bond or None);
- :func:`parse_bond_table` — a ``[bond]`` TOML table -> Bond, with the scenario file's rules and messages;
- :func:`bond_keys` — the ``[bond]`` keys of a bond kind and their quantity kinds;
- :func:`quantity` — a string with units -> SI float (pint, once, at the edge);
- :func:`tension_history` — simulate one scenario -> (t_s, force_n, reached_wall, end_time_s), the force on the
  bond being the tension clipped to [0, 1 N] (physics.md §5, §10); :func:`bond_history` — the same history of a
  trajectory already simulated (``tetherflow run``'s survival band);
- :func:`with_shear_rate`, :func:`with_parameter`, :func:`get_parameter`, :func:`with_time_window`,
  :func:`mechanics_keys` — modified copies of a scenario for the rows of a detachment assay and for freed
  mechanical parameters;
- :func:`simulate_histories` — many tension histories, in parallel processes when asked;
- :func:`check_single_tether`, :func:`check_cost`, :func:`valid_range`, :func:`radius_nodes_problem` — what
  can be simulated, checked before any work (a many-bond file, a run's cost, where freed mechanics and the
  radii of polydisperse cells keep the scenario valid).
"""

from __future__ import annotations

import dataclasses
import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from .._version import __version__
from ..validation import ParameterError
from . import constants as C

__all__ = ["MECHANICS", "InvalidSimulation", "bond_history", "bond_keys", "check_cost", "check_single_tether",
           "get_parameter", "load_scenario", "mechanics_keys", "parse_bond_table", "quantity", "radius_nodes_problem",
           "simulate_histories", "tension_history", "valid_range", "version", "with_parameter", "with_shear_rate",
           "with_time_window"]

#: Mechanical keys that can be freed: scenario-file key -> (part, dataclass field, quantity kind, SI unit, bounds,
#: tether kinds it applies to or None for any).
MECHANICS = {
    "tether.stiffness": ("tether", "stiffness_n_per_m", "stiffness", "N/m", C.TETHER_STIFFNESS_BOUNDS_N_M,
                         ("hookean",)),
    "tether.length": ("tether", "length_m", "length", "m", C.CELL_LENGTH_BOUNDS_M, None),
    "tether.plateau_force": ("tether", "plateau_force_n", "force", "N", C.FORCE_BOUNDS_N, ("helix",)),
    "tether.corner_speed": ("tether", "corner_speed_m_s", "velocity", "m/s", C.SPEED_BOUNDS_M_S, ("helix",)),
    "tether.dx_ab": ("tether", "dx_ab_m", "length", "m", C.LENGTH_BOUNDS_M, ("helix",)),
    "cell.radius": ("cell", "radius_m", "length", "m", C.CELL_LENGTH_BOUNDS_M, None),
    "cell.density": ("cell", "density_kg_m3", "density", "kg/m^3", C.DENSITY_BOUNDS_KG_M3, None),
    "fluid.viscosity": ("fluid", "viscosity_pa_s", "viscosity", "Pa*s", C.VISCOSITY_BOUNDS_PA_S, None),
}


def version() -> str:
    """The tetherflow version (recorded in fit files)."""
    return __version__


# ---------------------------------------------------------------------------------------------------------------
# scenario files and bond tables
# ---------------------------------------------------------------------------------------------------------------


def load_scenario(path):
    """Read a scenario file (tetherflow.scenario_file.load) -> (Scenario, Bond or None).

    A many-bond file (``[adhesion]``) is refused: the fit's likelihood is that of one bond on one tether, and such a
    file's scenario holds only a placeholder tether that the many-bond run does not use."""
    from ..scenario_file import load

    spec = load(path)
    check_single_tether(spec, str(path))
    return spec.scenario, spec.bond


def check_single_tether(spec, name: str = "") -> None:
    """Refuse a ScenarioFile with an ``[adhesion]`` table (many-bond adhesive dynamics) as a fit's scenario."""
    if getattr(spec, "adhesion", None) is not None:
        shown = f" = {name!r}" if name else ""
        raise ParameterError(f"--scenario{shown} is a many-bond [adhesion] file: tetherflow fit models cells held by "
                             "one bond on one tether (physics.md §10); give a scenario file with a [tether] table")


def parse_bond_table(table: dict):
    """A ``[bond]`` table (a dict from TOML) -> Bond, by the scenario file's rules (one-line ParameterError)."""
    from ..toml_values import bond_table, one_line

    if not isinstance(table, dict) or not table:
        raise ParameterError("bond: the [bond] table is missing or empty: give kind = \"...\" and its parameters")
    try:
        bond, _, _ = bond_table(table)
    except ParameterError as e:
        raise ParameterError(one_line(str(e))) from None
    return bond


def bond_keys(kind: str) -> dict:
    """``[bond]`` keys of a bond kind: key -> (dataclass field, quantity kind), as in scenario files."""
    from ..scenario_file import BOND_KEYS

    return dict(BOND_KEYS[kind])


def quantity(key: str, value, kind: str) -> float:
    """A value with units (``"1.5 um"``) -> SI float; ``key`` names it in errors (tetherflow.units / pint)."""
    from ..scenario_file import quantity as q

    return q(key, value, kind)


# ---------------------------------------------------------------------------------------------------------------
# modified scenarios
# ---------------------------------------------------------------------------------------------------------------


def with_shear_rate(scenario, shear_rate_1_s: float):
    """The scenario with its wall shear rate replaced by ``shear_rate_1_s`` (1/s).

    A constant flow gets the new rate; a time-dependent profile keeps its shape and is scaled so that its largest
    rate is ``shear_rate_1_s`` (the time step follows, being set by the largest rate).
    """
    from ..scenario import Flow

    s = float(shear_rate_1_s)
    fl = scenario.flow
    if fl.is_constant:
        return dataclasses.replace(scenario, flow=Flow(shear_rate_1_s=s))
    scale = s / fl.max_rate_1_s
    flow = Flow(shear_rate_1_s=fl.shear_rate_1_s * scale, times_s=fl.times_s,
                rates_1_s=tuple(r * scale for r in fl.rates_1_s))
    return dataclasses.replace(scenario, flow=flow)


def with_time_window(scenario, t_s: float):
    """The scenario with a time limit of at least ``t_s`` seconds (numerics.max_shear_times raised if needed)."""
    num = scenario.numerics
    need = t_s * (1.0 + C.TIME_WINDOW_MARGIN) * scenario.flow.max_rate_1_s
    if need <= num.max_shear_times:
        return scenario
    return dataclasses.replace(scenario, numerics=dataclasses.replace(num, max_shear_times=need))


def mechanics_keys(scenario=None) -> dict:
    """Mechanical keys that can be freed (for this scenario's tether kind when given): key -> (kind, unit, bounds)."""
    out = {}
    for key, (_, _, kind, unit, bounds, tethers) in MECHANICS.items():
        if scenario is not None and tethers is not None and scenario.tether.kind not in tethers:
            continue
        out[key] = (kind, unit, bounds)
    return out


def _check_key(scenario, key):
    if key not in MECHANICS:
        raise ParameterError(f"--free {key} is not a mechanical parameter: allowed are {', '.join(MECHANICS)}")
    tethers = MECHANICS[key][5]
    if tethers is not None and scenario.tether.kind not in tethers:
        raise ParameterError(f"--free {key} needs a {' or '.join(tethers)} tether: the scenario's tether is "
                             f"{scenario.tether.kind!r}")


def get_parameter(scenario, key: str) -> float:
    """Current SI value of a mechanical key (``tether.stiffness`` -> N/m)."""
    _check_key(scenario, key)
    part, fld = MECHANICS[key][:2]
    return float(getattr(getattr(scenario, part), fld))


def with_parameter(scenario, key: str, value_si: float):
    """The scenario with one mechanical parameter replaced (``tether.stiffness``, ``cell.radius`` ...; SI value)."""
    _check_key(scenario, key)
    part, fld = MECHANICS[key][:2]
    obj = dataclasses.replace(getattr(scenario, part), **{fld: float(value_si)})
    return dataclasses.replace(scenario, **{part: obj})


# ---------------------------------------------------------------------------------------------------------------
# tension histories
# ---------------------------------------------------------------------------------------------------------------


class InvalidSimulation(ParameterError):
    """A simulated tension history that came back invalid (``Trajectory.status``), with its shear rate (1/s), so
    that callers can name the data row it belongs to. Pickles across worker processes (both in ``args``)."""

    def __init__(self, message: str, shear_rate_1_s: float = float("nan")):
        super().__init__(message, shear_rate_1_s)
        self.shear_rate_1_s = shear_rate_1_s

    def __str__(self) -> str:
        return str(self.args[0])


def tension_history(scenario):
    """Simulate one scenario -> (t_s, force_n, reached_wall, end_time_s, thinned).

    force_n is the tether tension clipped to [0, 1 N] (a buckling tether does not pull; physics.md §5, §10),
    samples with repeated times (the last row is interpolated to the stop height) and everything after a
    non-finite sample are dropped; the times are strictly increasing. ``reached_wall`` is True when the run
    stopped at the wall (centre at 1.2 r, physics.md §1); ``end_time_s`` is the last time kept. ``thinned`` is
    True when the run was longer than the output buffer (:data:`tetherflow.constants.MAX_SAVED_ROWS`) and kept
    every n-th step only: the survival along it is then that of the piecewise-linear interpolant of the kept
    samples (callers warn). An invalid run
    (``Trajectory.status``, physics.md §6) is refused with a ParameterError naming its shear rate and why.
    """
    from ..engine import simulate

    traj = simulate(scenario)
    if traj.status != "ok":
        raise InvalidSimulation(
            f"the simulation at shear rate {scenario.flow.max_rate_1_s:.6g} 1/s is invalid "
            f"({'; '.join(traj.invalid)}): its tension history cannot enter a likelihood; change the scenario",
            float(scenario.flow.max_rate_1_s))
    thinned = int(traj.info.get("save_every", 1)) > 1
    t, f, _ = bond_history(traj)
    if t.size == 0:
        return np.zeros(1), np.zeros(1), False, 0.0, thinned
    reached = traj.stop_reason == "wall" and bool(np.isfinite(traj.t).all() and np.isfinite(traj.tension).all())
    return t, f, bool(reached), float(t[-1]), thinned


def bond_history(traj):
    """The force history on the bond of a trajectory -> (t_s, force_n, index): the tension clipped to [0, 1 N]
    (physics.md §5, §10), up to the first non-finite sample, with repeated times dropped (the run's last row is
    interpolated to the stop height), so that the times are strictly increasing. ``index`` maps each of the
    trajectory's samples up to the first non-finite one to its kept sample (a repeated time to the one before it):
    a quantity ``q`` along the kept history is ``q[index]`` on the trajectory's samples."""
    t = np.asarray(traj.t, dtype=np.float64)
    f = np.asarray(traj.tension, dtype=np.float64)
    ok = np.isfinite(t) & np.isfinite(f)
    n = int(np.argmin(ok)) if not ok.all() else t.size
    t, f = t[:n], np.clip(f[:n], 0.0, C.MAX_BOND_FORCE_N)
    keep = np.concatenate(([True], np.diff(t) > 0)) if n else np.zeros(0, dtype=bool)
    return np.ascontiguousarray(t[keep]), np.ascontiguousarray(f[keep]), np.cumsum(keep) - 1


def check_cost(scenario) -> None:
    """Refuse, before any work, a run the engine would refuse for its cost (tetherflow.engine.check_cost)."""
    from ..engine import check_cost as engine_check_cost

    engine_check_cost(scenario)


def _fails(build) -> str:
    """"" when ``build()`` gives a valid scenario, else its one-line ParameterError."""
    try:
        build()
    except ParameterError as e:
        return str(e)
    return ""


def radius_nodes_problem(scenario, multipliers) -> str:
    """"" when the scenario with each radius multiplier (polydisperse cells) is valid, else the first error."""
    r = scenario.cell.radius_m
    for m in multipliers:
        if m != 1.0:
            err = _fails(lambda m=m: with_parameter(scenario, "cell.radius", r * m))
            if err:
                return err
    return ""


def valid_range(scenario, key: str, lower: float, upper: float, multipliers=(1.0,), n_bisect: int = 60):
    """The part of [lower, upper] (SI) around the scenario's own value of the mechanical ``key`` where the scenario
    with that value (and every radius multiplier of polydisperse cells) is valid -> (lo, hi, lo_error, hi_error).

    Found by bisection in ln(value) between the scenario's value (valid) and each bound, assuming the valid values
    form one interval (true of the geometric conditions, e.g. a start height above the stop height, r < 5 L for a
    tether of length L to the surface and the default stop at 1.2 r); ``*_error`` is the message at the first
    invalid value beyond the end ("" where the bound itself is valid). An end set by validity is moved inward by
    VALID_RANGE_MARGIN_LN: at the very edge the model degenerates (e.g. a cell that starts at the stop height has
    no time to load its bond), and a fit must not creep towards it."""
    v0 = get_parameter(scenario, key)

    def problem(v):
        err = _fails(lambda: with_parameter(scenario, key, v))
        if err:
            return err
        return radius_nodes_problem(with_parameter(scenario, key, v), multipliers)

    out = []
    for bound in (lower, upper):
        err = problem(bound)
        if not err:
            out.append((bound, ""))
            continue
        good, bad = math.log(min(max(v0, lower), upper)), math.log(bound)
        for _ in range(n_bisect):
            mid = 0.5 * (good + bad)
            e = problem(math.exp(mid))
            if e:
                bad, err = mid, e
            else:
                good = mid
        edge = good - C.VALID_RANGE_MARGIN_LN if bound > v0 else good + C.VALID_RANGE_MARGIN_LN
        out.append((math.exp(edge), err))
    (lo, lo_err), (hi, hi_err) = out
    return lo, hi, lo_err, hi_err


def _history_worker(scenario):
    return tension_history(scenario)


_POOL = {"pool": None, "n": 0}


def _pool(n_jobs: int):
    if _POOL["pool"] is None or _POOL["n"] != n_jobs:
        if _POOL["pool"] is not None:
            _POOL["pool"].shutdown()
        import multiprocessing as mp

        ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None
        _POOL["pool"] = ProcessPoolExecutor(max_workers=n_jobs, mp_context=ctx)
        _POOL["n"] = n_jobs
    return _POOL["pool"]


def simulate_histories(scenarios, n_jobs: int = 1) -> list:
    """:func:`tension_history` of every scenario, in ``n_jobs`` worker processes when n_jobs > 1 and there is
    more than one scenario (the engine's compiled kernels hold the GIL, so threads would not help)."""
    scenarios = list(scenarios)
    if n_jobs <= 1 or len(scenarios) < 2:
        return [tension_history(s) for s in scenarios]
    chunk = max(1, math.ceil(len(scenarios) / n_jobs))
    try:
        return list(_pool(n_jobs).map(_history_worker, scenarios, chunksize=chunk))
    except ParameterError:  # an invalid scenario or run, raised in a worker: the pool is fine
        raise
    except Exception:  # a broken pool (e.g. no fork available): fall back to this process
        _POOL["pool"] = None
        return [tension_history(s) for s in scenarios]
