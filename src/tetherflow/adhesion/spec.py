"""What a many-bond adhesion run is made of: frozen, validated dataclasses (SI inside; units at the edges only).

The cell, the fluid, the flow and the force switches come from a :class:`tetherflow.Scenario`; this module adds
what adhesive dynamics needs beyond them (Hammer & Apte 1992; Chang, Tees & Hammer 2000):

- :class:`Receptors`: the molecules on the cell (count, placement on the sphere);
- :class:`Ligands`: the molecules on the wall (surface density, placement: Poisson, lattice, or a continuum);
- :class:`Linker`: what a bond is mechanically (a Hookean spring with rest length, a one-sided Hookean tether,
  a stiff linker or a type 1 pilus);
- :class:`Kinetics`: the bond's rupture law (any :mod:`tetherflow.bonds` bond) and its formation rate;
- :class:`Repulsion`: the short-range repulsion that keeps the gap positive;
- :class:`Start`, :class:`AdhesionNumerics`, :class:`Outcomes`: where it starts, how it is stepped, how a run is
  classified;
- :class:`AdhesionSpec` composes them; :class:`AdhesionCase` pairs it with a scenario (what a sweep worker gets).

Every constructor raises :class:`~tetherflow.validation.ParameterError` naming the parameter, its value and the
valid range, before any work starts.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from .. import constants as C
from .._util import plain
from ..bonds import BellBond, Bond, bond_from_dict, thermal_energy_j
from ..scenario import Scenario
from ..tethers import HelixPilus
from ..validation import ParameterError, check_choice, check_int, check_real
from . import defaults as D

#: Receptor placements on the cell.
RECEPTOR_PLACEMENTS = ("random", "fibonacci", "centre", "explicit")
#: Ligand placements on the wall: a Poisson field, a square lattice, or a continuum (a receptor binds the wall point
#: straight below it, at a rate proportional to the density: the peer's model).
LIGAND_PLACEMENTS = ("random", "lattice", "continuum")
#: Linker kinds: a two-sided Hookean spring (Hammer & Apte 1992), a one-sided Hookean tether (tetherflow's
#: Hookean), a stiff linker (a one-sided, very stiff spring), a type 1 pilus (tetherflow's HelixPilus with a series
#: spring).
LINKER_KINDS = ("spring", "hookean", "stiff", "helix")
#: Repulsion laws.
REPULSION_KINDS = ("hammer_apte", "none")
#: How the cell may move: translate and rotate; translate only (rotation locked, the single-tether engine's
#: model); held fixed (kinetics only, e.g. a cell held in a trap).
MOTIONS = ("free", "no_rotation", "frozen")
#: How the cell moves at the start (:class:`Start`): as the force- and torque-free sphere at its start height, with
#: the wall corrections (a cell arriving near the wall); or with the undisturbed flow at its centre, U = S(0) y,
#: V = 0, Omega = S(0)/2 (the single-tether engine's start, physics.md §1 [paper]).
START_VELOCITIES = ("free", "flow")
#: Time-stepping schemes (as in the single-tether engine).
SCHEMES = ("bdf2", "euler")

_LEN_MAX_M = C.LENGTH_RANGE_M[1]
_DENSITY_MAX_1_M2 = 1e20  # 1e8 per um^2: far beyond any protein density
_RATE_MAX_1_S = D.FORMATION_RATE_MAX_1_S
_COUNT_MAX = 10**7
#: Largest repulsion energy F0 (J) a spec takes.
_REPULSION_ENERGY_MAX_J = 1e-3


def _real(obj, name, **kw):
    object.__setattr__(obj, name, check_real(f"{obj.SECTION}.{name}", getattr(obj, name), **kw))


@dataclass(frozen=True)
class Receptors:
    """Receptor sites on the cell.

    count : number of sites (0 = a bare sphere).
    placement : ``random`` (uniform on the sphere, seeded), ``fibonacci`` (the Fibonacci lattice, the most even
        deterministic covering), ``centre`` (every site at the centre: a central force, no torque; the single-
        tether limit), ``explicit`` (``positions_m``: body-frame (x, y, z) of each site, m, y up at the start,
        within the sphere).
    seed : placement seed for ``random`` (None: derived from the run's seed, so every run is a new cell).
    """

    count: int = 0
    placement: str = "random"
    positions_m: tuple | None = None
    seed: int | None = None

    SECTION = "receptors"

    def __post_init__(self):
        check_choice("receptors.placement", self.placement, RECEPTOR_PLACEMENTS)
        if self.placement == "explicit":
            if self.positions_m is None:
                raise ParameterError("receptors.positions_m is required with placement = 'explicit'")
            arr = np.asarray(self.positions_m, dtype=float)
            if arr.ndim != 2 or arr.shape[1] != 3 or not np.isfinite(arr).all():
                raise ParameterError(f"receptors.positions_m has shape {arr.shape}: must be (count, 3) finite "
                                     "body-frame coordinates in m")
            object.__setattr__(self, "positions_m", tuple(tuple(float(v) for v in r) for r in arr))
            object.__setattr__(self, "count", arr.shape[0])
        elif self.positions_m is not None:
            raise ParameterError(f"receptors.positions_m is only used with placement = 'explicit', not "
                                 f"{self.placement!r}")
        object.__setattr__(self, "count", check_int("receptors.count", self.count, ge=0, le=_COUNT_MAX))
        if self.seed is not None:
            object.__setattr__(self, "seed", check_int("receptors.seed", self.seed, ge=0, le=2**63 - 1))


@dataclass(frozen=True)
class Ligands:
    """Ligands on the wall: surface density (1/m^2; 1 per um^2 = 1e12 1/m^2) and placement (see
    :data:`LIGAND_PLACEMENTS`). A Poisson field and a lattice are generated tile by tile as the cell moves, from
    the run's seed (the same wall for the same seed, whatever path the cell takes)."""

    density_1_m2: float = D.PSGL_LIGAND_DENSITY_1_M2
    placement: str = "random"

    SECTION = "ligands"

    def __post_init__(self):
        _real(self, "density_1_m2", ge=0, le=_DENSITY_MAX_1_M2, unit="1/m^2")
        check_choice("ligands.placement", self.placement, LIGAND_PLACEMENTS)


@dataclass(frozen=True)
class Linker:
    """What a bond is mechanically, between its site on the cell and its ligand on the wall.

    kind : ``spring`` (two-sided Hookean, tension sigma (l - lambda), pushes when compressed: Hammer & Apte 1992;
        Bell 1978), ``hookean`` (one-sided: pulls only, tetherflow's :class:`~tetherflow.tethers.Hookean`),
        ``stiff`` (a one-sided spring of stiffness ``stiffness_n_per_m``, default 1 N/m: a stiff linker, taken
        implicitly), ``helix`` (a type 1 pilus: tetherflow's :class:`~tetherflow.tethers.HelixPilus` uncoiling by
        the sticky-chain law, in series with a spring of stiffness ``stiffness_n_per_m``, default EA / L).
    stiffness_n_per_m : spring constant sigma (N/m; 100 dyn/cm = 0.1 N/m).
    rest_length_m : rest length lambda (spring) or natural length L (the others), m.
    capture_width_m : one-sided kinds only: a bond forms at base-ligand distances from L - capture_width up
        (a slack tether exerts no force, so every such distance has zero energy).
    pilus : the :class:`~tetherflow.tethers.HelixPilus` of a ``helix`` linker (its length is rest_length_m).
    """

    kind: str = "spring"
    stiffness_n_per_m: float | None = None
    rest_length_m: float = D.PSGL_REST_LENGTH_M
    capture_width_m: float = D.CAPTURE_WIDTH_M
    pilus: HelixPilus | None = None

    SECTION = "linker"

    def __post_init__(self):
        check_choice("linker.kind", self.kind, LINKER_KINDS)
        _real(self, "rest_length_m", ge=0, le=_LEN_MAX_M, unit="m")
        _real(self, "capture_width_m", gt=0, le=_LEN_MAX_M, unit="m")
        if self.stiffness_n_per_m is None:
            k = {"spring": D.PSGL_SPRING_N_PER_M, "hookean": D.HOOKEAN_LINKER_N_PER_M, "stiff": D.STIFF_LINKER_N_PER_M,
                 "helix": D.PILUS_EA_N / max(self.rest_length_m, 1e-12)}[self.kind]
            object.__setattr__(self, "stiffness_n_per_m", k)
        _real(self, "stiffness_n_per_m", gt=0, le=C.STIFFNESS_MAX_N_PER_M, unit="N/m")
        if self.kind == "helix":
            p = self.pilus if self.pilus is not None else HelixPilus(length_m=max(self.rest_length_m, 1e-10))
            if not isinstance(p, HelixPilus):
                raise ParameterError(f"linker.pilus = {p!r} is not a HelixPilus")
            if self.rest_length_m <= 0:
                raise ParameterError("linker.rest_length_m = 0 m is out of range: a pilus needs a length > 0 m")
            object.__setattr__(self, "pilus", dataclasses.replace(p, length_m=self.rest_length_m))
        elif self.pilus is not None:
            raise ParameterError(f"linker.pilus is only used with kind = 'helix', not {self.kind!r}")

    @property
    def two_sided(self) -> bool:
        return self.kind == "spring"

    def window_m(self, kbt_j: float) -> float:
        """Width of the binding window in base-ligand distance (m): sqrt(k_BT / sigma) on the stretched side, and
        for a one-sided linker at most its capture width. The adaptive step moves a receptor by a fraction of it."""
        w = math.sqrt(kbt_j / self.stiffness_n_per_m)
        return w if self.two_sided else min(w, self.capture_width_m)


def _default_bond():
    return BellBond(k0_1_s=D.PSGL_K0_1_S, x_b_m=D.PSGL_XB_M, kbt_j=thermal_energy_j(D.PSGL_TEMPERATURE_K),
                    name="psgl1_eselectin", provenance="lit")


@dataclass(frozen=True)
class Kinetics:
    """Bond kinetics: rupture by any :mod:`tetherflow.bonds` bond, formation at a rate in detailed balance with it.

    bond : the rupture law (Bell, catch-slip, Dembo or an N-state Markov bond); its k_BT is the run's thermal energy.
        A new bond starts in the bond's initial distribution.
    on_rate_1_s : the formation rate k_on0 at the linker's rest length, 1/s: per receptor-ligand pair for a Poisson
        or lattice wall; per receptor for a ``continuum`` wall (the peer's "binding_rate_0 x density").
    formation, rupture : switch either process off (e.g. a pre-formed bond that only accumulates hazard).

    The formation rate at base-ligand distance l is (Bell 1978; Dembo et al. 1988; Hammer & Apte 1992, their
    forward-rate law [equation number not checked against the source])
    k_on(l) = k_on0 [k_off(F(l)) / k_off(0)] exp(-E(l) / k_BT), E the linker's elastic energy, F its force, so that
    k_on / k_off = (k_on0 / k_off(0)) exp(-E/k_BT) (detailed balance with the Boltzmann factor); for a Dembo bond
    this is Dembo's forward rate k_f0 exp(-sigma_ts (l - lambda)^2 / 2 k_BT) exactly.
    """

    bond: Bond = field(default_factory=_default_bond)
    on_rate_1_s: float = D.PSGL_ON_RATE_M2_S * D.PSGL_LIGAND_DENSITY_1_M2
    formation: bool = True
    rupture: bool = True

    SECTION = "kinetics"

    def __post_init__(self):
        if not isinstance(self.bond, Bond):
            raise ParameterError(f"kinetics.bond = {self.bond!r} is not a Bond (tetherflow.bonds)")
        _real(self, "on_rate_1_s", ge=0, le=_RATE_MAX_1_S, unit="1/s")
        for name in ("formation", "rupture"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"kinetics.{name} = {getattr(self, name)!r} is not one of: true, false")

    @property
    def kbt_j(self) -> float:
        return self.bond.kbt_j


@dataclass(frozen=True)
class Repulsion:
    """Short-range repulsion between cell and wall (steric / electrostatic), along the normal.

    ``hammer_apte``: F(d) = F0 tau e^(-tau d) / (1 - e^(-tau d)) at gap d (Hammer & Apte 1992, their repulsive
    force [recalled form]; the peer uses the same law), F0 = ``energy_j`` (J) and tau = ``decay_1_m``: ~F0/d at
    contact, so the gap stays positive, and it decays like e^(-tau d). ``none``: no repulsion (the gap can then
    close; a run that reaches contact is invalid). Defaults: the peer's calibration, which balances its cell's
    weight at 27.1 nm (:data:`defaults.PSGL_REPULSION_F0_J`).
    """

    kind: str = "hammer_apte"
    energy_j: float = D.PSGL_REPULSION_F0_J
    decay_1_m: float = D.PSGL_REPULSION_TAU_1_M

    SECTION = "repulsion"

    def __post_init__(self):
        check_choice("repulsion.kind", self.kind, REPULSION_KINDS)
        _real(self, "energy_j", ge=0, le=_REPULSION_ENERGY_MAX_J, unit="J")
        _real(self, "decay_1_m", gt=0, le=1e13, unit="1/m")

    @classmethod
    def balanced(cls, gap_m: float, force_n: float, decay_1_m: float = D.PSGL_REPULSION_TAU_1_M) -> Repulsion:
        """The Hammer-Apte law with F0 (J) chosen so that it equals ``force_n`` (e.g. the cell's net weight) at
        ``gap_m``: F0 = force (e^(tau gap) - 1) / tau. (Its messages name the arguments: gap_m, force_n,
        decay_1_m; a scenario file's are balance_gap, balance_force, decay_length.)"""
        g = check_real("repulsion.gap_m", gap_m, gt=0, le=1e-6, unit="m")
        f = check_real("repulsion.force_n", force_n, gt=0, le=1.0, unit="N")
        t = check_real("repulsion.decay_1_m", decay_1_m, gt=0, le=1e13, unit="1/m")
        if t * g > 600:
            raise ParameterError(f"repulsion.gap_m = {g:g} m is out of range: must be <= 600 decay lengths "
                                 f"(600 / decay_1_m = {600 / t:g} m)")
        energy = f * math.expm1(t * g) / t
        if not energy <= _REPULSION_ENERGY_MAX_J:  # (named by the arguments, not by the energy they give)
            raise ParameterError(
                f"repulsion.force_n = {f:g} N at repulsion.gap_m = {g:g} m is out of range: it needs an energy F0 = "
                f"{energy:.3g} J, more than {_REPULSION_ENERGY_MAX_J:g} J; at this gap the force must be <= "
                f"{_REPULSION_ENERGY_MAX_J * t / math.expm1(t * g):.3g} N (or use a smaller gap)")
        return cls("hammer_apte", energy, t)

    def force(self, gap_m):
        """F(d) in N (vectorised), + away from the wall."""
        d = np.asarray(gap_m, dtype=float)
        if self.kind == "none":
            return np.zeros_like(d)
        with np.errstate(over="ignore", divide="ignore"):
            return self.energy_j * self.decay_1_m / np.expm1(self.decay_1_m * d)


@dataclass(frozen=True)
class Start:
    """Where the cell starts: gap between its lowest point and the wall (m), downstream position x (m), rotation
    angle (rad), and bonds present at the start, ``bonds = ((receptor index, ligand x_m, ligand z_m), ...)``; and
    how it moves then, ``velocity`` (:data:`START_VELOCITIES`): ``"free"`` (the force- and torque-free sphere's
    velocity and spin at the start height, the default) or ``"flow"`` (the flow's at the centre, as the
    single-tether engine starts; the rotation as the motion allows)."""

    gap_m: float = D.PSGL_START_GAP_M
    x_m: float = 0.0
    angle_rad: float = 0.0
    bonds: tuple = ()
    velocity: str = "free"

    SECTION = "start"

    def __post_init__(self):
        _real(self, "gap_m", gt=0, le=1.0, unit="m")
        _real(self, "x_m", ge=-1.0, le=1.0, unit="m")
        _real(self, "angle_rad", ge=-1e6, le=1e6, unit="rad")
        out = []
        for i, b in enumerate(self.bonds):
            if len(b) != 3:
                raise ParameterError(f"start.bonds[{i}] = {b!r} is not (receptor index, ligand x_m, ligand z_m)")
            out.append((check_int(f"start.bonds[{i}][0]", b[0], ge=0),
                        check_real(f"start.bonds[{i}][1]", b[1], ge=-1.0, le=1.0, unit="m"),
                        check_real(f"start.bonds[{i}][2]", b[2], ge=-1.0, le=1.0, unit="m")))
        object.__setattr__(self, "bonds", tuple(out))
        check_choice("start.velocity", self.velocity, START_VELOCITIES)


@dataclass(frozen=True)
class AdhesionNumerics:
    """How a run is stepped.

    duration_s : simulated time. sample_interval_s : output interval of the trajectory (at most the duration; its
        samples must fit in the memory limit of a sweep's result, :data:`tetherflow.constants.SWEEP_MAX_RESULT_BYTES`;
        the summary numbers come from every step and do not depend on it).
    step_s : a uniform step (s) instead of the adaptive one (steps are still cut at bond events).
    max_step_s, max_move : the adaptive step: at most max_step_s; the gap changes by at most a tenth per step; a
        bond's rupture rate by at most e^0.5 (defaults.MAX_BOND_LOG_RATE_CHANGE). The formation hazards are
        integrated exactly along each site's path in a step, so the binding window does not bound the step; with
        max_move (default none) a near-wall receptor moves at most max_move binding-window widths per step (the
        step rule before the closed-form integrals). min_step_s : events closer than this fire together.
    scheme : ``bdf2`` (second order; first order at each bond event) or ``euler`` (first order).
    history_tol : accuracy of the exponential-sum Basset kernel.
    max_steps : cost limit, in time steps of the single-tether engine (default :data:`tetherflow.constants.MAX_STEPS`):
        a run whose estimated cost is larger is refused before it starts (:func:`tetherflow.adhesion.engine.cost`),
        and one that takes more steps is stopped and invalid.
    stop_height_m : stop when the centre height falls to this (the single-tether engine's stop at 1.2 r).
    stop_when_unbound : stop when the last bond breaks (after the cell was bound).
    """

    duration_s: float = D.DURATION_S
    sample_interval_s: float = D.SAMPLE_INTERVAL_S
    step_s: float | None = None
    max_step_s: float = D.MAX_STEP_S
    max_move: float | None = D.MAX_MOVE_WINDOWS
    min_step_s: float = D.MIN_STEP_S
    scheme: str = "bdf2"
    history_tol: float = 1e-6
    max_steps: int = C.MAX_STEPS
    stop_height_m: float | None = None
    stop_when_unbound: bool = False

    SECTION = "numerics"

    def __post_init__(self):
        _real(self, "duration_s", gt=0, le=C.TIME_MAX_S, unit="s")
        _real(self, "sample_interval_s", gt=0, le=self.duration_s, unit="s")
        samples = self.duration_s / self.sample_interval_s + 2
        need = samples * D.BYTES_PER_SAMPLE
        if not need <= C.SWEEP_MAX_RESULT_BYTES:
            raise ParameterError(
                f"numerics.sample_interval_s = {self.sample_interval_s:g} s gives {samples:.3g} samples of the "
                f"trajectory over numerics.duration_s = {self.duration_s:g} s, about {need / 2**30:.3g} GiB in memory, "
                f"more than {C.SWEEP_MAX_RESULT_BYTES / 2**30:g} GiB: use a sample interval >= "
                f"{self.duration_s * D.BYTES_PER_SAMPLE / C.SWEEP_MAX_RESULT_BYTES:.3g} s (the summary does not "
                "depend on it) or a shorter duration")
        if self.step_s is not None:
            _real(self, "step_s", gt=0, le=self.duration_s, unit="s")
        _real(self, "max_step_s", gt=0, le=C.TIME_MAX_S, unit="s")
        if self.max_move is not None:
            _real(self, "max_move", gt=0, le=100.0)
        _real(self, "min_step_s", gt=0, le=1e-3, unit="s")
        check_choice("numerics.scheme", self.scheme, SCHEMES)
        lo, hi = C.HISTORY_TOL_RANGE
        _real(self, "history_tol", ge=lo, lt=hi)
        object.__setattr__(self, "max_steps", check_int("numerics.max_steps", self.max_steps, ge=1, le=10**15))
        if self.stop_height_m is not None:
            _real(self, "stop_height_m", gt=0, le=1.0, unit="m")
        if not isinstance(self.stop_when_unbound, bool):
            raise ParameterError(f"numerics.stop_when_unbound = {self.stop_when_unbound!r} is not one of: true, false")


@dataclass(frozen=True)
class Outcomes:
    """Thresholds of the outcome classification (:mod:`tetherflow.adhesion.outcomes`), as fractions of the
    hydrodynamic (free) velocity of the cell at its gap, and of the observation time (the run after its first
    ``settle_fraction``). Defaults in :mod:`tetherflow.adhesion.defaults`; they are tetherflow's definitions in the
    spirit of Chang, Tees & Hammer (2000), not theirs."""

    pause_fraction: float = D.PAUSE_FRACTION
    firm_fraction: float = D.FIRM_FRACTION
    rolling_fraction: float = D.ROLLING_FRACTION
    bound_fraction: float = D.BOUND_FRACTION
    detach_fraction: float = D.DETACH_FRACTION
    settle_fraction: float = D.SETTLE_FRACTION

    SECTION = "outcomes"

    def __post_init__(self):
        for f in dataclasses.fields(self):
            _real(self, f.name, ge=0, lt=1)
        if not self.firm_fraction < self.rolling_fraction:
            raise ParameterError(f"outcomes.firm_fraction = {self.firm_fraction:g} is out of range: must be < "
                                 f"rolling_fraction = {self.rolling_fraction:g}")


@dataclass(frozen=True)
class AdhesionSpec:
    """Everything a many-bond run needs beyond the scenario (cell, fluid, flow, force switches)."""

    receptors: Receptors = field(default_factory=Receptors)
    ligands: Ligands = field(default_factory=Ligands)
    linker: Linker = field(default_factory=Linker)
    kinetics: Kinetics = field(default_factory=Kinetics)
    repulsion: Repulsion = field(default_factory=Repulsion)
    start: Start = field(default_factory=Start)
    numerics: AdhesionNumerics = field(default_factory=AdhesionNumerics)
    outcomes: Outcomes = field(default_factory=Outcomes)
    motion: str = "free"
    #: thermal motion (issue 22): Brownian translation and rotation of the cell at the bond's k_BT
    #: (kinetics.kbt_j), wall-corrected mobility with its drift (tetherflow.adhesion.thermal); default off
    brownian: bool = False

    def __post_init__(self):
        for name, typ in (("receptors", Receptors), ("ligands", Ligands), ("linker", Linker),
                          ("kinetics", Kinetics), ("repulsion", Repulsion), ("start", Start),
                          ("numerics", AdhesionNumerics), ("outcomes", Outcomes)):
            if not isinstance(getattr(self, name), typ):
                raise ParameterError(f"adhesion.{name} = {getattr(self, name)!r} is not a {typ.__name__}")
        check_choice("adhesion.motion", self.motion, MOTIONS)
        if not isinstance(self.brownian, bool):  # thermal motion (issue 22)
            raise ParameterError(f"adhesion.brownian = {self.brownian!r} is not one of: true, false")
        for i, b in enumerate(self.start.bonds):
            if b[0] >= self.receptors.count:
                raise ParameterError(f"start.bonds[{i}][0] = {b[0]} is out of range: must be < receptors.count = "
                                     f"{self.receptors.count}")
        if len({b[0] for b in self.start.bonds}) != len(self.start.bonds):
            raise ParameterError("start.bonds names a receptor twice: a receptor holds at most one bond")

    def replace(self, **changes) -> AdhesionSpec:
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """Plain description of every parameter (SI), for provenance and round trips."""
        d = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name == "kinetics":
                d[f.name] = {"bond": plain(v.bond.to_dict()), "on_rate_1_s": v.on_rate_1_s,
                             "formation": v.formation, "rupture": v.rupture}
            elif f.name == "linker":
                ld = {k.name: getattr(v, k.name) for k in dataclasses.fields(v) if k.name != "pilus"}
                ld["pilus"] = None if v.pilus is None else plain(v.pilus.to_dict())
                d[f.name] = ld
            elif dataclasses.is_dataclass(v):
                d[f.name] = plain(dataclasses.asdict(v))
            else:
                d[f.name] = v
        if d["start"]["velocity"] == "free":  # the default, written only when changed: earlier files and outputs
            del d["start"]["velocity"]  # stay as they were, and read back the same
        if not d["brownian"]:  # thermal motion (issue 22): written only when on, as start.velocity
            del d["brownian"]
        return plain(d)

    @classmethod
    def from_dict(cls, d: dict) -> AdhesionSpec:
        """Inverse of :meth:`to_dict`."""
        from ..tethers import tether_from_dict

        def tup(v):
            return tuple(tup(x) for x in v) if isinstance(v, list) else v

        kin = dict(d.get("kinetics", {}))
        if "bond" in kin:
            kin["bond"] = bond_from_dict(dict(kin["bond"]))
        lk = dict(d.get("linker", {}))
        if lk.get("pilus") is not None:
            lk["pilus"] = tether_from_dict(dict(lk["pilus"]))
        return cls(
            receptors=Receptors(**{k: tup(v) for k, v in d.get("receptors", {}).items()}),
            ligands=Ligands(**d.get("ligands", {})),
            linker=Linker(**lk),
            kinetics=Kinetics(**kin),
            repulsion=Repulsion(**d.get("repulsion", {})),
            start=Start(**{k: tup(v) for k, v in d.get("start", {}).items()}),
            numerics=AdhesionNumerics(**d.get("numerics", {})),
            outcomes=Outcomes(**d.get("outcomes", {})),
            motion=d.get("motion", "free"),
            brownian=d.get("brownian", False),  # thermal motion (issue 22)
        )


def placeholder(radius_m: float, gap_m: float, flow):
    """(tether, numerics) of the scenario of a many-bond case, which its run does not use (the bonds are the
    tethers, [adhesion.numerics] the numerics): a stiff rod to the surface, as long as the cell's start gap when the
    flow is a flow chamber's, so that the scenario's chamber check measures the many-bond cell (its top 2 r + gap
    above the wall; the rod is at least 0.002 r long, and the stop height at its least, for the scenario's stop
    check); else 2 r long, as always."""
    from ..scenario import ChamberFlow, Numerics
    from ..tethers import Stiff

    if not isinstance(flow, ChamberFlow):
        return Stiff(length_m=2 * radius_m), Numerics()
    lo = C.STOP_HEIGHT_RANGE_RADII[0]
    return Stiff(length_m=max(gap_m, 2 * (lo - 1) * radius_m)), Numerics(stop_height_radii=lo)


@dataclass(frozen=True)
class AdhesionCase:
    """A scenario (cell, fluid, flow, force switches) and an adhesion spec: one point of a sweep."""

    scenario: Scenario
    adhesion: AdhesionSpec

    def __post_init__(self):
        if not isinstance(self.scenario, Scenario):
            raise ParameterError(f"scenario = {self.scenario!r} is not a Scenario")
        if not isinstance(self.adhesion, AdhesionSpec):
            raise ParameterError(f"adhesion = {self.adhesion!r} is not an AdhesionSpec")

    def to_dict(self) -> dict:
        return {"scenario": plain(self.scenario.to_dict()), "adhesion": self.adhesion.to_dict()}

    @classmethod
    def from_dict(cls, d: dict) -> AdhesionCase:
        return cls(Scenario.from_dict(d["scenario"]), AdhesionSpec.from_dict(d["adhesion"]))
