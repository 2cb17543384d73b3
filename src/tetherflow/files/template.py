"""The commented example scenario file that ``tetherflow init`` writes (:func:`example_text`; it parses back with
:func:`tetherflow.scenario_file.loads` and runs as it is)."""

from __future__ import annotations

from pathlib import Path

from .._io import write_text
from ..bonds import BOND_PRESETS
from ..validation import ParameterError, check_choice
from .core import TETHER_KEYS

__all__ = ["EXAMPLE_FLOWS", "EXAMPLE_TETHERS", "example_text", "write_example"]

EXAMPLE_FLOWS = ("constant", "step", "burst", "table")
EXAMPLE_TETHERS = tuple(TETHER_KEYS)

_EXAMPLE = """\
# tetherflow scenario file (TOML). Run it with:   tetherflow run {name}
# Quantities are strings with units ("1.5 um", "2300 1/s", "200 pN/um"), converted to SI once when the file is
# read; a bare number is only accepted for 0. Keys marked "required" must be given; the other values shown are
# the defaults. Unknown keys, wrong units and out-of-range values are errors that name the key.

# A free-text label, shown by tetherflow run and info beside the values actually used (which are recorded in
# the outputs), so it need not repeat them.
description = "{description}"

# Force-model preset (tetherflow presets): "zakrisson2015" reproduces the paper, "exact" is the best physics.
preset = "zakrisson2015"
# Variant of the paper's tables: full, no_inertia, no_basset, no_buoyancy, no_lift, no_parallel, no_normal, stokes.
variant = "full"
# gravity = "9.81 m/s^2"

[fluid]
density = "1000 kg/m^3"
viscosity = "1 mPa*s"

[cell]
radius = "1.5 um"                # required
density = "1070 kg/m^3"

[flow]
# The wall shear rate S: constant ...
{c}shear_rate = "2300 1/s"
# ... or a step (S jumps, or ramps over `rise`, at time `at`) ...
{s}profile = "step"
{s}before = "230 1/s"
{s}after = "2300 1/s"
{s}at = "2 ms"
{s}rise = "0 ms"
# ... or a burst (base; ramp over `rise` at `start`; hold `peak` for `duration`; ramp back to base) ...
{b}profile = "burst"
{b}base = "230 1/s"
{b}peak = "2300 1/s"
{b}start = "2 ms"
{b}duration = "1 ms"
{b}rise = "0.1 ms"                # default: duration / 10
# ... or a table, piecewise linear and constant beyond its ends.
{t}times = ["0 ms", "2 ms", "3 ms", "5 ms"]
{t}rates = ["230 1/s", "2300 1/s", "2300 1/s", "230 1/s"]
# ... or a flow chamber: the pump's flow rate through the channel gives S (a parallel plate: 6 Q/(w h^2) with the
# finite-width correction; a capillary: 4 Q/(pi R^3)). The cell and tether must fit in 10 % of the channel's
# height (diameter); a channel Reynolds number above 2000 is warned about.
# flow_rate = "10 uL/min"
# [flow.channel]
# height = "100 um"              # parallel plate: the gap between the plates, and the width
# width = "2 mm"
# radius = "50 um"               # or a capillary: its radius (instead of height and width)
# The time step is 1/(S steps_per_shear_time) with the largest S of the profile.

[tether]
kind = "{kind}"                  # "stiff" (rigid rod), "hookean" (one-sided spring) or "helix" (type 1 pilus)
length = "3 um"                  # required: natural length
length_to = "surface"            # L measured to the sphere "surface" (R0 = L + r) or to its "centre" (R0 = L)
{h}stiffness = "200 pN/um"       # hookean only
# helix only (physics.md §4; dx_ab is [recalled], the others [lit]):
{p}plateau_force = "30 pN"
{p}corner_speed = "6 nm/s"
{p}subunit_opening = "5 nm"
{p}dx_ab = "0.59 nm"
{p}rod_rise = "0.715 nm"
# max_extension = "21 um"        # helix; default (length / rod_rise) * subunit_opening
# kbt = "4.11 pN*nm"             # helix; or temperature = "298 K"

{bond}[bond]
# The bond at the anchor; its survival is computed along the tether tension (compression counts as 0).
# Presets (tetherflow presets): papg_galabiose (slip, [recalled]), fimh_mannose (catch, [synthetic]),
# catch_slip_two_pathway and dembo_spring ([synthetic]). Leave the section out for no bond.
{bond}preset = "{bond_preset}"
# initial = "state1"             # Markov bonds: "state1", "state2", "equilibrium" or probabilities [0.9, 0.1]
# kbt = "4.11 pN*nm"             # or temperature = "298 K"; other keys change a preset's parameters (see
#                                  tetherflow presets), e.g. for papg_galabiose: x_b = "0.7 nm".
# Your own bond instead of a preset: kind = "bell", k0 = "8e-4 1/s", x_b = "0.7 nm" (and name = "...").

[forces]
# Switch a force off with false. The model choices default to the preset's.
parallel = true
normal = true
lift = true
buoyancy = true
basset = true
inertia = true
added_mass = true
# parallel_model = "gcb_2h"      # gcb_2h, gcb or gcb_split
# normal_model = "schaffer"      # schaffer or brenner
# basset_integrand = "body"      # body or relative
# basset_wall = "k_perp_1.5"     # k_perp_1.5 or none
# brownian = false              # thermal motion: needs basset, inertia = false, scheme = "euler" (docs: physics)

[numerics]
steps_per_shear_time = 400       # time steps per 1/S
# The time limit: give at most one of these two (default: 60 shear times 1/S).
# max_shear_times = 60           # in units of 1/S
# max_time = "30 ms"             # or as a time
# stop_height = 1.2              # stop when the centre is this many radii above the wall, or a length ("1.5 um")
history = "exp"                  # Basset history quadrature: exp (fast) or l1 (the O(N^2) reference)
history_tol = 1e-8
# rtol = 1e-3                    # refine the step until two runs agree to rtol (else a "convergence" warning)
# extrapolate = false            # Richardson extrapolation of runs at n and 2n steps per 1/S (second order)
"""


_FLOW_WORDS = {"constant": "a constant shear flow", "step": "a step in shear", "burst": "a burst of shear",
               "table": "a tabulated shear profile S(t)"}
_TETHER_WORDS = {"stiff": "a cell on a stiff tether", "hookean": "a cell on a Hookean (spring) tether",
                 "helix": "a cell on a type 1 pilus", "free": "a free sphere (no tether)"}


def _example_description(flow: str, tether: str) -> str:
    """The example's description: what kind of case it is, without numbers that an edit would leave behind."""
    what = _TETHER_WORDS.get(tether, f"a cell on a {tether} tether")
    return f"Example: {what} near a wall in {_FLOW_WORDS[flow]}"


def example_text(flow: str = "constant", tether: str = "stiff", bond: str | None = "fimh_mannose",
                 name: str = "scenario.toml") -> str:
    """The commented example scenario written by ``tetherflow init`` (it parses back with :func:`loads`)."""
    check_choice("flow", flow, EXAMPLE_FLOWS)
    check_choice("tether", tether, EXAMPLE_TETHERS)
    if bond is not None:
        check_choice("bond", bond, tuple(BOND_PRESETS))
    if tether == "free":  # a free sphere holds no bond: the [bond] section is written commented out
        bond = None

    def on(x):
        return "" if x else "# "

    return _EXAMPLE.format(
        name=name, description=_example_description(flow, tether), c=on(flow == "constant"), s=on(flow == "step"),
        b=on(flow == "burst"), t=on(flow == "table"),
        kind=tether, h=on(tether == "hookean"), p=on(tether == "helix"), bond=on(bond is not None),
        bond_preset=bond or "fimh_mannose",
    )


def write_example(path, *, force: bool = False, **kwargs) -> Path:
    """Write :func:`example_text` to ``path`` atomically; an existing file is an error unless ``force``."""
    p = Path(path)
    if p.is_dir():
        raise ParameterError(f"path = {str(p)!r} is a folder: give a file name such as {str(p / 'scenario.toml')!r}")
    if p.exists() and not force:
        raise ParameterError(f"path = {str(p)!r} already exists: use --force to overwrite it")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise ParameterError(f"path = {str(p)!r}: folder {str(parent)!r} does not exist")
    text = example_text(name=p.name, **kwargs)
    return write_text(p, text)
