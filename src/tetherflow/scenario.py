"""What is simulated: frozen, validated dataclasses (SI units inside; friendly units only at the edges).

A :class:`Scenario` composes a :class:`Fluid`, a :class:`Cell`, a :class:`Flow`, a tether (see
:mod:`tetherflow.tethers`), a :class:`ForceModel` (which forces are on and which formula each uses) and
:class:`Numerics`. Every constructor validates its input and raises :class:`~tetherflow.validation.ParameterError`
naming the parameter, its value and the valid range.

Units follow the one rule of :mod:`tetherflow.units`: a field named with its SI unit (``radius_m``) takes a bare
number in that unit, a string with units or a pint quantity (``Cell(radius_m="1.5 um")``); the keyword without the
unit (``Cell(radius="1.5 um")``, the scenario file's key) takes a quantity only, and a bare number there is refused.
The fields always hold SI floats, which the engine reads.
"""

from __future__ import annotations

import dataclasses
import functools
import warnings
from dataclasses import dataclass, field, replace

import numpy as np

from . import _codes as K
from . import constants as C
from .channel import Channel, channel_from_dict, channel_reynolds, check_fits
from .tethers import Stiff, Tether, tether_from_dict
from .units import as_si, friendly_keywords, quantity_arg
from .validation import ParameterError, check_choice, check_int, check_real

#: Force-model switches that a variant can turn off (physics.md §3.5).
SWITCHES = ("parallel", "normal", "lift", "buoyancy", "basset", "inertia", "added_mass", "brownian")

#: The thermal-motion parameters (physics.md §11) as (dataclass, field, default): recorded by
#: :meth:`Scenario.to_dict` only when thermal motion is on or they differ from their defaults, so that the record
#: of a run without it is what it was before thermal motion existed.
THERMAL_FIELDS = (("forces", "brownian", False), ("forces", "brownian_drift", "ito"),
                  ("fluid", "temperature_k", C.TEMPERATURE_DEFAULT_K), ("numerics", "seed", 0))

#: The model variants of the paper's Tables 1-2 and Figures 2-4, in the paper's order.
VARIANTS = ("full", "no_inertia", "no_basset", "no_buoyancy", "no_lift", "no_parallel", "no_normal", "stokes")

#: Every model-choice string, the one table: option -> {choice: kernel code (tetherflow._codes), ...} with a line
#: of documentation per choice (physics.md §3). ForceModel and Numerics validate against it, the engine packs it,
#: scenario files and ``tetherflow presets`` list it.
MODEL_CHOICES = {
    "parallel_model": {
        "gcb_2h": (K.PAR_GCB_2H, "C_x = f*(2h) on the slip: reproduces the paper [inferred]"),
        "gcb": (K.PAR_GCB, "C_x = f*(h) on the slip"),
        "gcb_split": (K.PAR_GCB_SPLIT, "the exact Goldman-Cox-Brenner split f*(h) S y - f_t(h) v_bx"),
    },
    "normal_model": {
        "schaffer": (K.NORMAL_SCHAFFER, "Schaffer et al. 2007 interpolation of Brenner (paper Eq. 7)"),
        "brenner": (K.NORMAL_BRENNER, "Brenner's 1961 exact series"),
    },
    "basset_integrand": {
        "body": (K.BASSET_BODY, "q = -v_b, the body's own acceleration: reproduces the paper [inferred]"),
        "relative": (K.BASSET_RELATIVE, "q = v_f - v_b along the path (Maxey-Riley)"),
    },
    "basset_wall": {
        "k_perp_1.5": (K.BASSET_WALL_KPERP, "K_perp(h)^(3/2) (paper Eq. 13, series form)"),
        "none": (K.BASSET_WALL_NONE, "no wall factor"),
    },
    "history": {
        "exp": (K.HIST_EXP, "the newest interval exact, the older ones through ~35 exponential modes (fast)"),
        "l1": (K.HIST_EXACT, "exact product integration over every interval, O(N) a step: the reference"),
    },
    "brownian_drift": {
        "ito": (K.DRIFT_ITO, "the analytic Ito drift k_BT div M from the slopes of the wall factors (the default: "
                "exact, no extra random numbers)"),
        "rfd": (K.DRIFT_RFD, "random finite differences of the mobility (Delong et al. 2014): the same drift in the "
                "mean, no derivative needed"),
        "none": (K.DRIFT_NONE, "no drift: WRONG near the wall (the height distribution is biased); for the "
                 "validation tests that show the term is needed"),
    },
    "scheme": {
        "bdf2": (K.SCHEME_BDF2, "second order: BDF2, extrapolated geometry, quadratic-interpolant history"),
        "bdf2x": (K.SCHEME_BDF2X, "adaptive, history-free: BDF2 with local extrapolation by its error estimate "
                  "(third order)"),
        "euler": (K.SCHEME_EULER, "first order: physics.md §7's semi-implicit step (how the paper was computed)"),
    },
}

PARALLEL_MODELS = tuple(MODEL_CHOICES["parallel_model"])
NORMAL_MODELS = tuple(MODEL_CHOICES["normal_model"])
BASSET_INTEGRANDS = tuple(MODEL_CHOICES["basset_integrand"])
BASSET_WALLS = tuple(MODEL_CHOICES["basset_wall"])
HISTORY_METHODS = tuple(MODEL_CHOICES["history"])
SCHEMES = tuple(MODEL_CHOICES["scheme"])
BROWNIAN_DRIFTS = tuple(MODEL_CHOICES["brownian_drift"])


def model_code(option: str, choice: str) -> int:
    """The kernel code of a model choice (see :data:`MODEL_CHOICES`)."""
    return MODEL_CHOICES[option][choice][0]


@friendly_keywords({"density": ("density_kg_m3", "density"), "viscosity": ("viscosity_pa_s", "viscosity"),
                    "temperature": ("temperature_k", "temperature")}, "fluid.")
@dataclass(frozen=True)
class Fluid:
    """The fluid: density (kg/m^3) and dynamic viscosity (Pa s). Defaults: water at ~20 C (physics.md §3.5).

    ``temperature_k`` (K; the file's ``fluid.temperature``, e.g. ``"37 degC"``): the temperature of the sphere's
    thermal motion (``forces.brownian``, physics.md §11), k_BT = k_B T; default
    :data:`~tetherflow.constants.TEMPERATURE_DEFAULT_K` (310 K). One rule: it is the fluid's, not the bond's
    ``kbt_j`` (that is a parameter of the bond's force law and keeps its own value). The viscosity is not changed
    with it: give the viscosity at that temperature.
    """

    density_kg_m3: float = C.FLUID_DENSITY_KG_M3
    viscosity_pa_s: float = C.VISCOSITY_PA_S
    temperature_k: float = C.TEMPERATURE_DEFAULT_K

    def __post_init__(self):
        lo, hi = C.DENSITY_RANGE_KG_M3
        rho = as_si("fluid.density_kg_m3", self.density_kg_m3, "density")
        object.__setattr__(self, "density_kg_m3", check_real("fluid.density_kg_m3", rho, ge=lo, le=hi,
                                                             unit="kg/m^3"))
        lo, hi = C.VISCOSITY_RANGE_PA_S
        eta = as_si("fluid.viscosity_pa_s", self.viscosity_pa_s, "viscosity")
        object.__setattr__(self, "viscosity_pa_s", check_real("fluid.viscosity_pa_s", eta, ge=lo, le=hi,
                                                              unit="Pa s"))
        lo, hi = C.TEMPERATURE_RANGE_K
        tk = as_si("fluid.temperature_k", self.temperature_k, "temperature")
        object.__setattr__(self, "temperature_k", check_real("fluid.temperature_k", tk, ge=lo, le=hi, unit="K"))

    @property
    def kbt_j(self) -> float:
        """k_B T of the fluid's thermal motion, J (physics.md §11)."""
        return C.BOLTZMANN_J_K * self.temperature_k

    @property
    def kinematic_viscosity_m2_s(self) -> float:
        return self.viscosity_pa_s / self.density_kg_m3


@friendly_keywords({"radius": ("radius_m", "length"), "density": ("density_kg_m3", "density")}, "cell.")
@dataclass(frozen=True)
class Cell:
    """The cell, a rigid sphere: radius (m) and density (kg/m^3, default 1070 [inferred], physics.md §3.5)."""

    radius_m: float
    density_kg_m3: float = C.CELL_DENSITY_KG_M3

    def __post_init__(self):
        lo, hi = C.RADIUS_RANGE_M
        r = as_si("cell.radius_m", self.radius_m, "length")
        object.__setattr__(self, "radius_m", check_real("cell.radius_m", r, ge=lo, le=hi, unit="m"))
        lo, hi = C.DENSITY_RANGE_KG_M3
        rho = as_si("cell.density_kg_m3", self.density_kg_m3, "density")
        object.__setattr__(self, "density_kg_m3", check_real("cell.density_kg_m3", rho, ge=lo, le=hi,
                                                             unit="kg/m^3"))


@friendly_keywords({"shear_rate": ("shear_rate_1_s", "rate")}, "flow.")
@dataclass(frozen=True)
class Flow:
    """Linear shear flow v_f = S(t) y x-hat (paper; physics.md §1); shear rate in 1/s.

    ``shear_rate_1_s`` is the constant rate, or the reference rate that sets the time step when a time-dependent
    profile is given as a table ``times_s`` / ``rates_1_s`` (piecewise linear, constant beyond its ends; see
    :mod:`tetherflow.flows` for step and burst profiles). Bursts of shear that sweep into the viscous sublayer
    are the paper's motivation for S(t) (Discussion). The table's entries may be strings with units too.

    A flow chamber's pump rate and channel give S through :meth:`from_flow_rate` (a :class:`ChamberFlow`).
    """

    shear_rate_1_s: float
    times_s: tuple | None = None
    rates_1_s: tuple | None = None

    def __post_init__(self):
        object.__setattr__(
            self, "shear_rate_1_s", check_real("flow.shear_rate_1_s", as_si("flow.shear_rate_1_s",
                                                                            self.shear_rate_1_s, "rate"),
                                               gt=0, le=C.SHEAR_RATE_MAX_1_S, unit="1/s")
        )
        if (self.times_s is None) != (self.rates_1_s is None):
            raise ParameterError("flow.times_s and flow.rates_1_s must be given together (a table of S(t))")
        if self.times_s is not None:
            ts = tuple(check_real(f"flow.times_s[{i}]", as_si(f"flow.times_s[{i}]", v, "time"), ge=0,
                                  le=C.TIME_MAX_S, unit="s") for i, v in enumerate(self.times_s))
            ss = tuple(check_real(f"flow.rates_1_s[{i}]", as_si(f"flow.rates_1_s[{i}]", v, "rate"), ge=0,
                                  le=C.SHEAR_RATE_MAX_1_S, unit="1/s") for i, v in enumerate(self.rates_1_s))
            if len(ts) != len(ss) or len(ts) == 0:
                raise ParameterError(
                    f"flow.times_s has {len(ts)} entries and flow.rates_1_s {len(ss)}: must be equal and >= 1"
                )
            if any(b <= a for a, b in zip(ts, ts[1:], strict=False)):
                raise ParameterError(f"flow.times_s = {list(ts)} is not strictly increasing")
            if max(ss) <= 0:
                raise ParameterError(f"flow.rates_1_s = {list(ss)} is out of range: the largest must be > 0")
            object.__setattr__(self, "times_s", ts)
            object.__setattr__(self, "rates_1_s", ss)

    @property
    def is_constant(self) -> bool:
        return self.times_s is None

    def rate_at(self, t_s):
        """S(t) in 1/s (vectorised)."""
        if self.is_constant:
            return np.full_like(np.asarray(t_s, dtype=float), self.shear_rate_1_s)
        return np.interp(t_s, self.times_s, self.rates_1_s)

    @property
    def max_rate_1_s(self) -> float:
        return self.shear_rate_1_s if self.is_constant else max(max(self.rates_1_s), self.shear_rate_1_s)

    @staticmethod
    def from_flow_rate(flow_rate=None, channel: Channel | None = None, *, flow_rate_m3_s=None) -> ChamberFlow:
        """The constant shear flow at the wall of a flow chamber: pump rate Q and channel -> S (a
        :class:`ChamberFlow`).

        ``flow_rate``: a quantity (``"10 uL/min"``, a pint quantity; a bare number is refused), or
        ``flow_rate_m3_s`` in m^3/s; ``channel``: a :class:`~tetherflow.channel.ParallelPlate` (6 Q/(w h^2) with
        the finite-width correction) or a :class:`~tetherflow.channel.Capillary` (4 Q/(pi R^3)); see
        :mod:`tetherflow.channel` for the sources.
        """
        if (flow_rate is None) == (flow_rate_m3_s is None):
            raise ParameterError("flow.flow_rate and flow.flow_rate_m3_s: give exactly one of them")
        q = _flow_rate(flow_rate_m3_s if flow_rate is None else quantity_arg("flow.flow_rate", flow_rate,
                                                                             "flow_rate", "flow_rate_m3_s"))
        if not isinstance(channel, Channel):
            raise ParameterError(f"flow.channel = {channel!r} is not a channel (ParallelPlate, Capillary)")
        return ChamberFlow(shear_rate_1_s=channel.wall_shear_rate_1_s(q), flow_rate_m3_s=q, channel=channel)


def _flow_rate(value) -> float:
    return check_real("flow.flow_rate_m3_s", as_si("flow.flow_rate_m3_s", value, "flow_rate"), gt=0,
                      le=C.FLOW_RATE_MAX_M3_S, unit="m^3/s")


@dataclass(frozen=True)
class ChamberFlow(Flow):
    """A constant shear flow whose wall shear rate comes from a flow chamber: the pump's volumetric rate
    ``flow_rate_m3_s`` (m^3/s) through ``channel`` (:mod:`tetherflow.channel`). Build it with
    :meth:`Flow.from_flow_rate`; ``shear_rate_1_s`` must be the channel's wall shear rate at that flow rate.
    The scenario checks that the cell and tether fit well inside the channel and warns when the channel's
    Reynolds number leaves the laminar range (:mod:`tetherflow.channel`)."""

    flow_rate_m3_s: float = 0.0
    channel: Channel | None = None

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "flow_rate_m3_s", _flow_rate(self.flow_rate_m3_s))
        if not isinstance(self.channel, Channel):
            raise ParameterError(f"flow.channel = {self.channel!r} is not a channel (ParallelPlate, Capillary)")
        if self.times_s is not None:
            raise ParameterError("flow.flow_rate gives a constant shear rate: it cannot go with a table of S(t)")
        s = self.channel.wall_shear_rate_1_s(self.flow_rate_m3_s)
        if not abs(self.shear_rate_1_s - s) <= 1e-9 * s:
            raise ParameterError(f"flow.shear_rate_1_s = {self.shear_rate_1_s:g} 1/s disagrees with the wall shear "
                                 f"rate {s:g} 1/s of flow.flow_rate in this channel: give one of them "
                                 "(Flow.from_flow_rate derives it)")


@dataclass(frozen=True)
class ForceModel:
    """Which fluid forces act and which formula each uses (physics.md §3). All switches on = *full*, except
    ``brownian``, which is off by default.

    ``brownian``: thermal motion of the sphere (physics.md §11): random displacements with covariance
    2 k_BT M dt from the wall-corrected mobility M the drag uses, plus the drift k_BT div M
    (:mod:`tetherflow.engine.thermal`); k_BT from ``fluid.temperature``, the noise from ``numerics.seed``. It needs
    an overdamped first-order step: ``basset``, ``inertia`` (and so ``added_mass``) off, uniform steps with
    ``numerics.scheme = "euler"`` (the Basset force and inertia make the thermal noise coloured, physics.md §11).
    ``brownian_drift``: "ito" (the default: the exact analytic drift, no extra random numbers), "rfd" (random
    finite differences) or "none" (wrong near the wall; for the validation tests).
    """

    parallel: bool = True
    normal: bool = True
    lift: bool = True
    buoyancy: bool = True
    basset: bool = True
    inertia: bool = True
    added_mass: bool = True
    parallel_model: str = "gcb_2h"
    normal_model: str = "schaffer"
    basset_integrand: str = "body"
    basset_wall: str = "k_perp_1.5"
    brownian: bool = False
    brownian_drift: str = "ito"

    def __post_init__(self):
        for s in SWITCHES:
            v = getattr(self, s)
            if not isinstance(v, bool):
                raise ParameterError(f"forces.{s} = {v!r} is not one of: true, false")
        check_choice("forces.parallel_model", self.parallel_model, PARALLEL_MODELS)
        check_choice("forces.normal_model", self.normal_model, NORMAL_MODELS)
        check_choice("forces.basset_integrand", self.basset_integrand, BASSET_INTEGRANDS)
        check_choice("forces.basset_wall", self.basset_wall, BASSET_WALLS)
        check_choice("forces.brownian_drift", self.brownian_drift, BROWNIAN_DRIFTS)

    def variant(self, name: str) -> ForceModel:
        """The model with one component switched off (``no_<switch>``), all off (``stokes``) or as is (``full``).

        *Stokes* is the uncorrected Stokes drag alone: C_x = C_y = 1 and no lift, buoyancy, Basset or inertia
        (paper, Tables 1-2; physics.md §3.5).
        """
        check_choice("variant", name, VARIANTS)
        if name == "full":
            return self
        if name == "stokes":
            return replace(self, **{s: False for s in SWITCHES})
        return replace(self, **{name[3:]: False})

    def is_stokes(self) -> bool:
        return not any(getattr(self, s) for s in SWITCHES)


def _stop_height_keyword(cls):
    """``Numerics(stop_height=1.5)`` (in radii) or ``Numerics(stop_height="1.5 um")`` (a length), as in files."""
    init = cls.__init__

    @functools.wraps(init)
    def __init__(self, *args, **kwargs):
        if "stop_height" in kwargs:
            v = kwargs.pop("stop_height")
            if "stop_height_radii" in kwargs or "stop_height_m" in kwargs:
                raise ParameterError("numerics.stop_height is given with numerics.stop_height_radii or "
                                     "numerics.stop_height_m: give one of them")
            if isinstance(v, int | float) and not isinstance(v, bool):
                kwargs["stop_height_radii"] = v
            else:
                kwargs["stop_height_m"] = quantity_arg("numerics.stop_height", v, "length", "stop_height_m")
        init(self, *args, **kwargs)

    cls.__init__ = __init__
    return cls


@_stop_height_keyword
@friendly_keywords({"max_time": ("max_time_s", "time"), "dt": ("dt_s", "time"),
                    "atol_position": ("atol_position_m", "length"), "atol_tension": ("atol_tension_n", "force")},
                   "numerics.")
@dataclass(frozen=True)
class Numerics:
    """How the equations are stepped (physics.md §7; :mod:`tetherflow.engine.loop`).

    scheme: "bdf2" (second order, the default), "euler" (physics.md §7's first-order semi-implicit step, how
    the paper's numbers were made) or "bdf2x" (adaptive steps without the Basset force only: each accepted BDF2
    step less Milne's estimate of its local error, third order; the error test still controls the second-order
    estimate, so a given rtol gives a smaller error than with bdf2).
    steps_per_shear_time: uniform steps per natural time unit (dt = unit / n); the unit is 1/S (S the largest shear
    rate of the flow), or the time the cell takes to settle through its tether's rest distance when that is
    shorter (near-zero shear: the cell then falls to the wall under its weight). 400 converges Table 1.
    dt_s: an explicit uniform step (s) instead.
    stop_height_radii: the run stops when the centre comes down to this height, in sphere radii (default 1.2 r as
    in the paper, physics.md §1; valid :data:`~tetherflow.constants.STOP_HEIGHT_RANGE_RADII`); stop_height_m: the
    same as a length (m), which then takes precedence. Either must lie below the start height. The keyword
    ``stop_height`` takes either, as in scenario files: a number (radii) or a length (``"1.5 um"``).
    adaptive: error-controlled steps instead of uniform ones: the local error of position and tension is kept
    below atol + rtol |value| (rtol default :data:`~tetherflow.constants.ADAPTIVE_RTOL`; atol_position_m default
    rtol R0, atol_tension_n default rtol times the drag scale 6 pi eta r R0 S_max); the uniform grid remains for
    the L1 reference and for reproducing the paper.
    rtol: the adaptive tolerance; with uniform steps, the step is refined (doubled) until two successive runs
    agree in tether force to rtol relative to the peak (estimated for the scheme's order), up to
    max_steps_per_shear_time; otherwise the result carries a "convergence" warning.
    max_shear_times: time limit in natural time units; max_time_s: an explicit time limit in s (overrides it).
    history: "exp" (the newest interval exact, the older ones through the exponential modes, default) or "l1"
    (exact product integration of the same interpolant over every interval: the reference; uniform steps only).
    history_tol: relative accuracy of the exponential-sum kernel over every lag of the run.
    extrapolate: Richardson extrapolation of the last two uniform runs (n and 2n steps): removes the leading error
    of the scheme's order (2 T_fine - T_coarse for euler, (4 T_fine - T_coarse)/3 for bdf2).
    max_steps, max_l1_steps: cost limits, checked before any work: a uniform run that could take more steps (time
    limit over step) is refused with a message saying how to raise them (L1's O(N^2) cost has its own, lower
    limit); an adaptive run stops there and is marked invalid.
    seed: the seed of the thermal noise (``forces.brownian``; an integer >= 0, default 0): the same seed gives the
    same numbers, bit for bit (splitmix64 from numpy's SeedSequence, :mod:`tetherflow.engine.thermal`).
    """

    steps_per_shear_time: int = C.STEPS_PER_SHEAR_TIME
    max_shear_times: float = C.MAX_SHEAR_TIMES
    history: str = "exp"
    history_tol: float = 1e-8
    rtol: float | None = None
    max_steps_per_shear_time: int = 12800
    extrapolate: bool = False
    max_time_s: float | None = None
    max_steps: int = C.MAX_STEPS
    max_l1_steps: int = C.MAX_L1_STEPS
    scheme: str = "bdf2"
    adaptive: bool = False
    atol_position_m: float | None = None
    atol_tension_n: float | None = None
    dt_s: float | None = None
    stop_height_radii: float = C.STOP_HEIGHT_RADII
    stop_height_m: float | None = None
    seed: int = 0

    def __post_init__(self):
        object.__setattr__(
            self,
            "steps_per_shear_time",
            check_int("numerics.steps_per_shear_time", self.steps_per_shear_time, ge=4, le=10**7),
        )
        object.__setattr__(
            self,
            "max_shear_times",
            check_real("numerics.max_shear_times", self.max_shear_times, gt=0, le=1e7),
        )
        check_choice("numerics.history", self.history, HISTORY_METHODS)
        check_choice("numerics.scheme", self.scheme, SCHEMES)
        lo, hi = C.HISTORY_TOL_RANGE
        object.__setattr__(
            self, "history_tol", check_real("numerics.history_tol", self.history_tol, ge=lo, lt=hi)
        )
        if self.rtol is not None:
            object.__setattr__(self, "rtol", check_real("numerics.rtol", self.rtol, ge=1e-12, lt=1))
        for name in ("extrapolate", "adaptive"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"numerics.{name} = {getattr(self, name)!r} is not one of: true, false")
        object.__setattr__(
            self,
            "max_steps_per_shear_time",
            check_int("numerics.max_steps_per_shear_time", self.max_steps_per_shear_time, ge=4, le=10**7),
        )
        for name, unit, kind in (("max_time_s", "s", "time"), ("dt_s", "s", "time"),
                                 ("atol_position_m", "m", "length"), ("atol_tension_n", "N", "force"),
                                 ("stop_height_m", "m", "length")):
            if getattr(self, name) is not None:
                hi = C.TIME_MAX_S if unit == "s" else (1.0 if unit == "m" else C.MAX_TENSION_N)
                v = as_si(f"numerics.{name}", getattr(self, name), kind)
                object.__setattr__(self, name, check_real(f"numerics.{name}", v, gt=0, le=hi, unit=unit))
        lo, hi = C.STOP_HEIGHT_RANGE_RADII
        object.__setattr__(self, "stop_height_radii", check_real("numerics.stop_height_radii",
                                                                 self.stop_height_radii, ge=lo, le=hi))
        object.__setattr__(self, "max_steps", check_int("numerics.max_steps", self.max_steps, ge=1, le=10**15))
        object.__setattr__(self, "seed", check_int("numerics.seed", self.seed, ge=0, le=2**63 - 1))
        object.__setattr__(self, "max_l1_steps", check_int("numerics.max_l1_steps", self.max_l1_steps, ge=1,
                                                           le=10**9))
        if self.adaptive and self.history == "l1":
            raise ParameterError("numerics.history = 'l1' needs uniform steps (it is the reference): use "
                                 "adaptive = false, or history = 'exp'")
        if self.adaptive and self.extrapolate:
            raise ParameterError("numerics.extrapolate needs uniform steps: use adaptive = false, or give rtol")
        if self.adaptive and self.dt_s is not None:
            raise ParameterError("numerics.dt_s sets a uniform step: it cannot go with adaptive = true")
        if self.scheme == "bdf2x" and not self.adaptive:
            raise ParameterError("numerics.scheme = 'bdf2x' extrapolates with the adaptive error estimate: use "
                                 "adaptive = true, or scheme = 'bdf2'")

    @property
    def order(self) -> int:
        """The scheme's order of accuracy (1 for euler, 2 for bdf2, 3 for bdf2x)."""
        return {"bdf2": 2, "bdf2x": 3}.get(self.scheme, 1)


@dataclass(frozen=True)
class Scenario:
    """A complete simulation case. Build one directly or from a preset (:func:`tetherflow.presets.scenario`)."""

    cell: Cell
    flow: Flow
    tether: Tether = field(default_factory=lambda: Stiff(length_m=2e-6))
    fluid: Fluid = field(default_factory=Fluid)
    forces: ForceModel = field(default_factory=ForceModel)
    numerics: Numerics = field(default_factory=Numerics)
    preset: str = "custom"
    gravity_m_s2: float = C.GRAVITY_M_S2

    def __post_init__(self):
        for name, typ in (("cell", Cell), ("flow", Flow), ("fluid", Fluid), ("forces", ForceModel)):
            if not isinstance(getattr(self, name), typ):
                raise ParameterError(f"{name} = {getattr(self, name)!r} is not a {typ.__name__}")
        if not isinstance(self.numerics, Numerics):
            raise ParameterError(f"numerics = {self.numerics!r} is not a Numerics")
        if not isinstance(self.tether, Tether):
            raise ParameterError(f"tether = {self.tether!r} is not a tether (Stiff, Hookean, HelixPilus)")
        object.__setattr__(self, "gravity_m_s2", check_real("gravity_m_s2", self.gravity_m_s2, ge=0,
                                                            le=C.GRAVITY_MAX_M_S2, unit="m/s^2"))
        r = self.cell.radius_m
        r0 = self.start_distance_m
        num = self.numerics
        if num.scheme == "bdf2x" and self.forces.basset:
            raise ParameterError("numerics.scheme = 'bdf2x' is for the history-free model: use forces.basset = "
                                 "false, or scheme = 'bdf2'")
        if self.forces.brownian:
            check_thermal(self.forces, num, self.preset)
        stop = self.stop_height_m
        if num.stop_height_m is not None:
            lo = C.STOP_HEIGHT_RANGE_RADII[0]
            if not stop >= lo * r:
                raise ParameterError(
                    f"numerics.stop_height_m = {stop:g} m is out of range: must be >= {lo:g} r = {lo * r:g} m "
                    f"(above contact; cell.radius_m = {r:g} m)")
            shown = f"numerics.stop_height_m = {stop:g} m"
        else:
            shown = f"numerics.stop_height_radii = {num.stop_height_radii:g} r = {stop:g} m"
        if not r0 > stop:
            raise ParameterError(
                f"tether.length_m = {self.tether.length_m:g} m puts the start height {r0:g} m inside the stop "
                f"height {shown}: must give a start height > {stop:g} m"
            )
        if isinstance(self.flow, ChamberFlow):
            check_fits(self.flow.channel, r0 + r, "the cell's top above the wall (tether.length_m + "
                       f"{'2 ' if self.tether.length_to == 'surface' else ''}cell.radius_m)")
            re = self.channel_reynolds
            if re > C.CHANNEL_REYNOLDS_LAMINAR:
                warnings.warn(channel_note(re), stacklevel=3)

    @property
    def stop_height_m(self) -> float:
        """Height of the centre (m) at which the run stops: ``numerics.stop_height_m``, else
        ``numerics.stop_height_radii`` r (default 1.2 r, physics.md §1)."""
        num = self.numerics
        return num.stop_height_m if num.stop_height_m is not None else num.stop_height_radii * self.cell.radius_m

    @property
    def channel_reynolds(self) -> float | None:
        """The flow chamber's Reynolds number rho U D_h / eta (:func:`tetherflow.channel.channel_reynolds`), or
        None when the flow is not given by a flow rate."""
        if not isinstance(self.flow, ChamberFlow):
            return None
        return channel_reynolds(self.flow.channel, self.flow.flow_rate_m3_s, self.fluid.density_kg_m3,
                                self.fluid.viscosity_pa_s)

    @property
    def notes(self) -> list[str]:
        """Warnings about the inputs that do not stop a run (today: a flow chamber beyond the laminar range)."""
        re = self.channel_reynolds
        return [channel_note(re)] if re is not None and re > C.CHANNEL_REYNOLDS_LAMINAR else []

    @property
    def start_distance_m(self) -> float:
        """Anchor-to-centre distance at zero extension, R0 = L + r (length to the surface) or L (physics.md §1)."""
        return self.tether.rest_distance_m(self.cell.radius_m)

    def with_variant(self, name: str) -> Scenario:
        """This scenario with the force model replaced by one of :data:`VARIANTS`."""
        return replace(self, forces=self.forces.variant(name))

    def replace(self, **changes) -> Scenario:
        return replace(self, **changes)

    def to_dict(self) -> dict:
        """Nested plain-Python description of every parameter (SI), for provenance and round-trips."""
        flow = {f.name: getattr(self.flow, f.name) for f in dataclasses.fields(self.flow)}
        if isinstance(self.flow, ChamberFlow):
            flow["channel"] = self.flow.channel.to_dict()
        d = {
            "preset": self.preset,
            "gravity_m_s2": self.gravity_m_s2,
            "fluid": dataclasses.asdict(self.fluid),
            "cell": dataclasses.asdict(self.cell),
            "flow": flow,
            "tether": self.tether.to_dict(),
            "forces": dataclasses.asdict(self.forces),
            "numerics": dataclasses.asdict(self.numerics),
        }
        for table, name, default in THERMAL_FIELDS:  # (see THERMAL_FIELDS: absent means thermal motion off)
            if not self.forces.brownian and d[table][name] == default:
                del d[table][name]
        return d

    def used_dict(self) -> dict:
        """:meth:`to_dict` with the values the run uses where a parameter is left to a default rule (a pilus'
        u_max, the stop height) and the derived quantities of a flow chamber (its wall shear rate and Reynolds
        number): what outputs record for people (``param.*`` attributes)."""
        d = self.to_dict()
        if "max_extension_m" in d["tether"] and d["tether"]["max_extension_m"] is None:
            d["tether"]["max_extension_m"] = self.tether.u_max_m
        d["numerics"]["stop_height_m"] = self.stop_height_m
        if isinstance(self.flow, ChamberFlow):
            d["flow"]["channel"]["wall_shear_rate_1_s"] = self.flow.shear_rate_1_s
            d["flow"]["channel"]["reynolds"] = self.channel_reynolds
        return d

    @classmethod
    def from_dict(cls, d: dict) -> Scenario:
        """Inverse of :meth:`to_dict`."""
        fd = {k: (tuple(v) if isinstance(v, list) else v) for k, v in d["flow"].items()}
        if "channel" in fd:
            fd["channel"] = channel_from_dict(fd["channel"])
            flow = ChamberFlow(**fd)
        else:
            flow = Flow(**fd)
        return cls(
            cell=Cell(**d["cell"]),
            flow=flow,
            tether=tether_from_dict(d["tether"]),
            fluid=Fluid(**d.get("fluid", {})),
            forces=ForceModel(**d.get("forces", {})),
            numerics=Numerics(**d.get("numerics", {})),
            preset=d.get("preset", "custom"),
            gravity_m_s2=d.get("gravity_m_s2", C.GRAVITY_M_S2),
        )


def check_thermal(forces: ForceModel, numerics: Numerics, preset: str = "custom") -> None:
    """Refuse, with one line naming the keys, thermal motion with what it cannot go with (physics.md §11): the
    Basset force or inertia (the noise of an unsteady Stokes particle is coloured: its autocorrelation is k_BT times
    the memory kernel, so white noise added to a Basset or inertial step is wrong), adaptive steps (the error
    controller is for smooth paths) and a scheme other than the first-order one (BDF2's two-step rule filters white
    noise: its one-step variance is half of 2 D dt)."""
    on = [s for s in ("basset", "inertia") if getattr(forces, s)]
    if on:
        keys = " and ".join(f"forces.{s} = false" for s in on)
        where = f" (preset {preset!r} has {' and '.join(on)} on)" if preset != "custom" else ""
        raise ParameterError(f"forces.brownian = true needs an overdamped step: set {keys}{where}; with the Basset "
                             "force or inertia the thermal noise is coloured (physics.md §11)")
    if numerics.adaptive:
        raise ParameterError("forces.brownian = true needs uniform steps: set numerics.adaptive = false (the error "
                             "controller is for smooth paths)")
    if numerics.scheme != "euler":
        raise ParameterError(f"forces.brownian = true needs numerics.scheme = 'euler' (the Euler-Maruyama step), "
                             f"not {numerics.scheme!r}: the two-step BDF2 rule filters white noise")
    if numerics.extrapolate or numerics.rtol is not None:
        raise ParameterError("forces.brownian = true cannot go with numerics.rtol or numerics.extrapolate (they "
                             "compare runs step by step; a noisy path has no such limit): leave them out")


def channel_note(reynolds: float) -> str:
    """The warning about a flow chamber beyond the laminar range."""
    return (f"flow chamber: channel Reynolds number {reynolds:.4g} > {C.CHANNEL_REYNOLDS_LAMINAR:g}, beyond the "
            "laminar range: the Poiseuille profile, and so the wall shear rate derived from the flow rate, may not "
            "hold")


def flatten(d: dict, prefix: str = "") -> dict:
    """Flatten a nested dict into ``a.b.c`` keys (for netCDF attributes, which must be flat)."""
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out
