"""The ``[adhesion]`` section of a scenario file: a TOML table -> a validated :class:`AdhesionSpec` (parses only).

Quantities are strings with units (``"27 nm"``, ``"100 dyn/cm"``, ``"750 1/um^2"``), converted with pint once,
here; a bare number is accepted only for 0 and for the unitless keys. Errors are one line naming the key (with its
full path, e.g. ``adhesion.linker.stiffness``), the value and the valid range; unknown keys are refused with the
list of allowed ones. :data:`ADHESION_KEYS` documents every key (for ``tetherflow init`` and the docs).

Every value is read by :mod:`tetherflow.toml_values`, the one typed reader of TOML values; the bond of
``[adhesion.kinetics]`` by its ``[bond]`` parser (:func:`tetherflow.toml_values.bond_table`, one parser for every
bond kind): ``bond = "fimh_mannose"`` (a preset name) or a table ``bond = {kind = "bell", k0 = "2.6 1/s",
x_b = "0.018 nm"}``. Importing this module registers the section (:data:`SECTION`) with the scenario file's reader
(:mod:`tetherflow.files.sections`), which imports it when a file has an ``[adhesion]`` table.
"""

from __future__ import annotations

import dataclasses
import re

from ..bonds import BOND_PRESETS, bond_preset, thermal_energy_j
from ..files.sections import Section, register_section
from ..tethers import HelixPilus, tether_keys
from ..toml_values import (
    EXTRA_UNITS,
    bond_table,
    boolean,
    check_keys,
    choice,
    extra_quantity,
    integer,
    number,
    quantity,
)
from ..units import show
from ..validation import ParameterError, check_real
from . import spec as S

#: Every key of ``[adhesion]``: section -> {key: (kind, description)}; kind is a units kind, "int", "number",
#: "bool", a choice tuple, or a special parser name.
ADHESION_KEYS = {
    "": {"motion": (S.MOTIONS, "how the cell may move: free, no_rotation (rotation locked), frozen (held)"),
         # thermal motion (issue 22)
         "brownian": ("bool", "thermal motion of the cell at the bond's temperature (kinetics.temperature), "
                              "default false")},
    "receptors": {
        "count": ("int", "number of receptor sites on the cell"),
        "placement": (S.RECEPTOR_PLACEMENTS, "random (seeded), fibonacci (lattice), centre, explicit"),
        "seed": ("int", "placement seed (default: from the run's seed)"),
        "positions": ("positions", "explicit body-frame sites, a list of [x, y, z] lengths (placement = explicit)"),
    },
    "ligands": {
        "density": ("area_density", "surface density of ligands on the wall, e.g. \"750 1/um^2\""),
        "placement": (S.LIGAND_PLACEMENTS, "random (Poisson), lattice, continuum (bind straight below)"),
    },
    "linker": {
        "kind": (S.LINKER_KINDS, "spring (two-sided Hookean), hookean (one-sided), stiff, helix (type 1 pilus)"),
        "stiffness": ("stiffness", "spring constant, e.g. \"100 dyn/cm\""),
        "rest_length": ("length", "rest (spring) or natural (others) length, e.g. \"27 nm\""),
        "capture_width": ("length", "one-sided linkers: bonds form from rest_length - capture_width up"),
        "pilus": ("pilus", "helix: a table of the pilus' keys (plateau_force, corner_speed, subunit_opening, dx_ab, "
                  "rod_rise, max_extension, temperature or kbt)"),
    },
    "kinetics": {
        "bond": ("bond", "the rupture law: a bond preset name or a table as in [bond]"),
        "on_rate": ("on_rate", "formation rate at rest length: \"45 1/s\" (per pair, per site on a continuum) or an "
                    "area rate \"0.06 um^2/s\" (times the ligand density)"),
        "formation": ("bool", "bonds form (default true)"),
        "rupture": ("bool", "bonds break (default true)"),
        "temperature": ("temperature", "sets the bond's k_B T (e.g. \"310 K\")"),
    },
    "repulsion": {
        "kind": (S.REPULSION_KINDS, "hammer_apte or none"),
        "energy": ("energy", "F0 of F = F0 tau / (e^(tau d) - 1), e.g. \"5.07e-9 J\""),
        "decay_length": ("length", "1 / tau, e.g. \"0.872 nm\""),
        "balance_gap": ("length", "instead of energy: the gap at which the repulsion equals balance_force"),
        "balance_force": ("force", "the force it balances there (e.g. the cell's net weight, \"0.19 pN\")"),
    },
    "start": {
        "gap": ("length", "start gap between the cell and the wall"),
        "x": ("length", "start position along the flow"),
        "angle": ("number", "start rotation angle, rad"),
        "bonds": ("bonds", "bonds present at the start: a list of [receptor index, ligand x, ligand z]"),
        "velocity": (S.START_VELOCITIES, "free (the force- and torque-free sphere's, default) or flow (the flow's "
                     "at the centre, as the single-tether engine starts)"),
    },
    "numerics": {
        "duration": ("time", "simulated time"),
        "sample_interval": ("time", "output interval"),
        "step": ("time", "a uniform step instead of the adaptive one"),
        "max_step": ("time", "largest adaptive step"),
        "max_move": ("number", "largest move of a near-wall site per step, in binding-window widths (default: none;"
                                " the formation hazards are integrated exactly along a step)"),
        "min_step": ("time", "smallest step"),
        "scheme": (S.SCHEMES, "bdf2 or euler"),
        "history_tol": ("number", "accuracy of the Basset kernel"),
        "max_steps": ("int", "cost limit"),
        "stop_height": ("length", "stop when the centre falls to this height"),
        "stop_when_unbound": ("bool", "stop when the last bond breaks"),
    },
    "outcomes": {k: ("number", f"classification threshold {k}") for k in
                 ("pause_fraction", "firm_fraction", "rolling_fraction", "bound_fraction", "detach_fraction",
                  "settle_fraction")},
}

#: Field of the spec dataclass behind each simple key (section -> key -> field).
_FIELDS = {
    "receptors": {"count": "count", "placement": "placement", "seed": "seed"},
    "ligands": {"density": "density_1_m2", "placement": "placement"},
    "linker": {"kind": "kind", "stiffness": "stiffness_n_per_m", "rest_length": "rest_length_m",
               "capture_width": "capture_width_m"},
    "start": {"gap": "gap_m", "x": "x_m", "angle": "angle_rad", "velocity": "velocity"},
    "numerics": {"duration": "duration_s", "sample_interval": "sample_interval_s", "step": "step_s",
                 "max_step": "max_step_s", "max_move": "max_move", "min_step": "min_step_s", "scheme": "scheme",
                 "history_tol": "history_tol", "max_steps": "max_steps", "stop_height": "stop_height_m",
                 "stop_when_unbound": "stop_when_unbound"},
    "outcomes": {k: k for k in ADHESION_KEYS["outcomes"]},
}
_CLASSES = {"receptors": S.Receptors, "ligands": S.Ligands, "linker": S.Linker, "start": S.Start,
            "numerics": S.AdhesionNumerics, "outcomes": S.Outcomes}


def _check_keys(t, allowed, where):
    check_keys(t, allowed, f"{where}.", quote=False)


def _quantity(key, value, kind):
    if kind in EXTRA_UNITS:  # (area_density, area_rate, inverse_length)
        return extra_quantity(key, value, kind)
    return quantity(key, value, kind, example=False)


def _value(key, value, kind):
    """One key's value in SI (or as given for choices, bools and ints)."""
    if isinstance(kind, tuple):
        return choice(key, value, kind)
    if kind == "bool":
        return boolean(key, value)
    if kind == "int":
        return integer(key, value, whole_floats=False)
    if kind == "number":  # (its range is the spec's to check)
        return number(key, value, checked=False)
    return _quantity(key, value, kind)


def _rename(fn, where, fields, section, **kw):
    """Call a spec constructor, with its internal names (``linker.rest_length_m``) renamed to the file's keys."""
    try:
        return fn(**kw)
    except ParameterError as e:
        msg = str(e)
        for k, f in sorted(fields.items(), key=lambda kv: -len(kv[1])):
            msg = msg.replace(f"{section}.{f}", f"{where}.{section}.{k}")
        raise ParameterError(msg) from None


#: Internal names that messages of the engine's checks use (spec fields, the scenario's) -> the file's keys.
_ENGINE_NAMES = {"cell.radius_m": "cell.radius", "kinetics.on_rate_1_s": "{w}.kinetics.on_rate",
                 "repulsion.energy_j": "{w}.repulsion.energy", "repulsion.decay_1_m": "{w}.repulsion.decay_length",
                 "receptors.positions_m": "{w}.receptors.positions"}


def file_keys(message: str, where: str = "adhesion") -> str:
    """A message of the many-bond engine's checks (:func:`tetherflow.adhesion.engine.check_case`) with the spec's
    field names (``linker.stiffness_n_per_m``, ``start.gap_m``, ...) replaced by the file's keys
    (``adhesion.linker.stiffness``, ``adhesion.start.gap``)."""
    names = {f"{sec}.{f}": f"{where}.{sec}.{k}" for sec, fields in _FIELDS.items() for k, f in fields.items()}
    names.update({k: v.format(w=where) for k, v in _ENGINE_NAMES.items()})
    pattern = re.compile(r"(?<![\w.])(" + "|".join(re.escape(k) for k in sorted(names, key=len, reverse=True))
                         + r")(?!\w)")
    return pattern.sub(lambda m: names[m.group(1)], message)


def _section(t, name, where):
    v = t.get(name, {})
    if not isinstance(v, dict):
        raise ParameterError(f"{where}.{name} = {show(v)} is not a table: write it as a [{where}.{name}] section")
    _check_keys(v, ADHESION_KEYS[name], f"{where}.{name}")
    return v


def _simple(t, name, where, extra=None):
    sec = _section(t, name, where)
    kw = dict(extra or {})
    for k, raw in sec.items():
        if k in _FIELDS[name]:
            kw[_FIELDS[name][k]] = _value(f"{where}.{name}.{k}", raw, ADHESION_KEYS[name][k][0])
    return sec, kw


def _positions(key, value):
    if not isinstance(value, list) or not value:
        raise ParameterError(f"{key} = {show(value)} is not a list of [x, y, z] lengths")
    out = []
    for i, row in enumerate(value):
        if not isinstance(row, list) or len(row) != 3:
            raise ParameterError(f"{key}[{i}] = {show(row)} is not [x, y, z] (three lengths, e.g. \"1 um\")")
        out.append(tuple(_quantity(f"{key}[{i}][{j}]", v, "length") for j, v in enumerate(row)))
    return tuple(out)


def _start_bonds(key, value):
    if not isinstance(value, list):
        raise ParameterError(f"{key} = {show(value)} is not a list of [receptor index, ligand x, ligand z]")
    out = []
    for i, row in enumerate(value):
        if not isinstance(row, list) or len(row) != 3 or isinstance(row[0], bool) or not isinstance(row[0], int):
            raise ParameterError(f"{key}[{i}] = {show(row)} is not [receptor index, ligand x, ligand z]")
        out.append((row[0], _quantity(f"{key}[{i}][1]", row[1], "length"),
                    _quantity(f"{key}[{i}][2]", row[2], "length")))
    return tuple(out)


def _pilus(key, value, length):
    if not isinstance(value, dict):
        raise ParameterError(f"{key} = {show(value)} is not a table of the pilus' keys")
    keys = tether_keys("helix")
    _check_keys(value, tuple(keys), key)
    kw = {}
    for k, raw in value.items():
        q = _quantity(f"{key}.{k}", raw, keys[k].kind)
        if keys[k].kind == "temperature":
            q = thermal_energy_j(check_real(f"{key}.{k}", q, gt=0, unit="K"))
        kw[keys[k].field] = q
    try:
        return HelixPilus(length_m=length, **kw)
    except ParameterError as e:
        msg = str(e)
        for k, kk in keys.items():
            msg = msg.replace(f"tether.{kk.field}", f"{key}.{k}")
        raise ParameterError(msg) from None


def _bond(key, value):
    if isinstance(value, str):
        return bond_preset(choice(key, value, tuple(BOND_PRESETS)))
    if not isinstance(value, dict):
        raise ParameterError(f"{key} = {show(value)} is not a bond: give a preset name or a table as in [bond]")
    try:
        bond, _, _ = bond_table(value)  # the one parser of bond tables
    except ParameterError as e:
        raise ParameterError(str(e).replace("bond.", f"{key}.").replace("in [bond]", f"in [{key}]")) from None
    if bond is None:
        raise ParameterError(f"{key} = {{}} is empty: give preset = \"...\" or kind = \"...\"")
    return bond


def parse_adhesion(table: dict, *, where: str = "adhesion") -> S.AdhesionSpec:
    """The ``[adhesion]`` TOML table -> a validated :class:`~tetherflow.adhesion.spec.AdhesionSpec`.

    ``where`` is the table's name in messages (keys are reported as ``<where>.<section>.<key>``). Raises
    :class:`~tetherflow.validation.ParameterError` (one line: key, value, valid range) for bad or unknown keys,
    before any work. Keys: :data:`ADHESION_KEYS`.
    """
    where = where.strip("[]")
    if not isinstance(table, dict):
        raise ParameterError(f"{where} = {show(table)} is not a table: write it as an [{where}] section")
    _check_keys(table, ("motion", "brownian", *_CLASSES, "kinetics", "repulsion"), where)
    out = {}
    if "motion" in table:
        out["motion"] = _value(f"{where}.motion", table["motion"], S.MOTIONS)
    if "brownian" in table:  # thermal motion (issue 22)
        out["brownian"] = _value(f"{where}.brownian", table["brownian"], "bool")
    # receptors
    sec, kw = _simple(table, "receptors", where)
    if "positions" in sec:
        kw["positions_m"] = _positions(f"{where}.receptors.positions", sec["positions"])
    out["receptors"] = _rename(S.Receptors, where, {**_FIELDS["receptors"], "positions": "positions_m"},
                               "receptors", **kw)
    _, kw = _simple(table, "ligands", where)
    out["ligands"] = _rename(S.Ligands, where, _FIELDS["ligands"], "ligands", **kw)
    # linker
    sec, kw = _simple(table, "linker", where)
    if "pilus" in sec:
        if kw.get("kind", "spring") != "helix":
            raise ParameterError(f"{where}.linker.pilus is only used with kind = \"helix\"")
        kw["pilus"] = _pilus(f"{where}.linker.pilus", sec["pilus"], kw.get("rest_length_m", 27e-9))
    out["linker"] = _rename(S.Linker, where, _FIELDS["linker"], "linker", **kw)
    # kinetics
    sec = _section(table, "kinetics", where)
    kin = S.Kinetics()
    kw = {}
    if "bond" in sec:
        kw["bond"] = _bond(f"{where}.kinetics.bond", sec["bond"])
    if "temperature" in sec:
        t = check_real(f"{where}.kinetics.temperature", _quantity(f"{where}.kinetics.temperature",
                                                                 sec["temperature"], "temperature"), gt=0, unit="K")
        kw["bond"] = dataclasses.replace(kw.get("bond", kin.bond), kbt_j=thermal_energy_j(t))
    for k in ("formation", "rupture"):
        if k in sec:
            kw[k] = _value(f"{where}.kinetics.{k}", sec[k], "bool")
    if "on_rate" in sec:
        raw = sec["on_rate"]
        key = f"{where}.kinetics.on_rate"
        try:
            kw["on_rate_1_s"] = _quantity(key, raw, "rate")
        except ParameterError as e1:
            try:
                area_rate = extra_quantity(key, raw, "area_rate")
            except ParameterError:
                raise ParameterError(str(e1).replace("expected a rate (e.g. '1.5 1/s')", "expected a rate (e.g. "
                                                     "'45 1/s') or an area rate (e.g. '0.06 um^2/s')")) from None
            kw["on_rate_1_s"] = area_rate * out["ligands"].density_1_m2
    out["kinetics"] = _rename(S.Kinetics, where, {"on_rate": "on_rate_1_s"}, "kinetics", **kw)
    # repulsion
    sec = _section(table, "repulsion", where)
    rkw = {}
    if "kind" in sec:
        rkw["kind"] = _value(f"{where}.repulsion.kind", sec["kind"], S.REPULSION_KINDS)
    if "decay_length" in sec:
        dl = check_real(f"{where}.repulsion.decay_length",
                        _quantity(f"{where}.repulsion.decay_length", sec["decay_length"], "length"), ge=1e-13,
                        unit="m")
        rkw["decay_1_m"] = 1.0 / dl
    balance = [k for k in ("balance_gap", "balance_force") if k in sec]
    if balance:
        if len(balance) != 2 or "energy" in sec:
            raise ParameterError(f"{where}.repulsion: give balance_gap and balance_force together, and no energy")
        gap = _quantity(f"{where}.repulsion.balance_gap", sec["balance_gap"], "length")
        force = _quantity(f"{where}.repulsion.balance_force", sec["balance_force"], "force")
        tau = rkw.get("decay_1_m", S.Repulsion().decay_1_m)
        if gap > 0 and tau * gap > 600:
            raise ParameterError(f"{where}.repulsion.balance_gap = {gap:g} m is out of range: must be <= 600 decay "
                                 f"lengths ({where}.repulsion.decay_length = {1 / tau:g} m), i.e. <= {600 / tau:g} m")
        r = _rename(S.Repulsion.balanced, where, {"balance_gap": "gap_m", "balance_force": "force_n"}, "repulsion",
                    gap_m=gap, force_n=force, decay_1_m=tau)
        out["repulsion"] = r if rkw.get("kind", "hammer_apte") == "hammer_apte" else S.Repulsion("none")
    else:
        if "energy" in sec:
            rkw["energy_j"] = _quantity(f"{where}.repulsion.energy", sec["energy"], "energy")
        out["repulsion"] = _rename(S.Repulsion, where, {"energy": "energy_j", "decay_length": "decay_1_m"},
                                   "repulsion", **rkw)
    # start, numerics, outcomes
    sec, kw = _simple(table, "start", where)
    if "bonds" in sec:
        kw["bonds"] = _start_bonds(f"{where}.start.bonds", sec["bonds"])
    out["start"] = _rename(S.Start, where, _FIELDS["start"], "start", **kw)
    for name in ("numerics", "outcomes"):
        _, kw = _simple(table, name, where)
        out[name] = _rename(_CLASSES[name], where, _FIELDS[name], name, **kw)
    try:
        return S.AdhesionSpec(**out)
    except ParameterError as e:
        raise ParameterError(f"{where}: {e}") from None


def _stand_in(cell, spec: S.AdhesionSpec, flow):
    """The scenario's (tether, numerics) of a many-bond file, which its run does not use (:func:`spec.placeholder`),
    and the name of the placeholder's length in messages."""
    tether, numerics = S.placeholder(cell.radius_m, spec.start.gap_m, flow)
    return tether, numerics, {"tether.length_m + 2 cell.radius_m": "2 cell.radius + adhesion.start.gap"}


#: The ``[adhesion]`` section of scenario files (:mod:`tetherflow.files.sections`): it replaces [tether], [bond]
#: and [numerics] (the bonds are the tethers), which are refused beside it.
SECTION = register_section(Section(
    "adhesion", parse=lambda t, where: parse_adhesion(t, where=where),
    replaces=(("tether", "[adhesion.linker]"), ("bond", "adhesion.kinetics.bond"), ("numerics", "[adhesion.numerics]")),
    why="the many-bond run does not use it", stand_in=_stand_in))


# ---------------------------------------------------------------------------------------------------------------
# the example file (tetherflow init --adhesion; examples/rolling.toml is this text for name = "rolling.toml")
# ---------------------------------------------------------------------------------------------------------------

_EXAMPLE = """# {name}: a leukocyte rolling on E-selectin (many-bond adhesive dynamics, docs/adhesion.md)
# The PSGL-1 / E-selectin set of extrv (github.com/jettjaniak/extrv, an open-source adhesive-dynamics code of
# leukocyte rolling): r = 4.5 um, 20000 PSGL-1 sites, E-selectin at 750 per um^2 as a continuum, Bell bonds
# k0 = 2.6 1/s, x_b = 0.018 nm at 310 K, springs of 100 dyn/cm and 27 nm.
# Run: tetherflow run {name} --seed 1, then tetherflow info {stem}.nc and tetherflow plot {stem}.nc
description = "PSGL-1 / E-selectin leukocyte at 10 1/s"
preset = "exact"

[fluid]
density = "1000 kg/m^3"
viscosity = "1 mPa*s"

[cell]
radius = "4.5 um"
density = "1050 kg/m^3"            # 50 kg/m^3 above the fluid (extrv's value)

[flow]
shear_rate = "10 1/s"

[forces]                           # drag only, as in extrv (switch lift, basset, inertia on to see them act)
lift = false
basset = false
inertia = false
added_mass = false
normal_model = "brenner"

[adhesion]
motion = "free"                    # free | no_rotation | frozen

[adhesion.receptors]
count = 20000
placement = "random"               # random | fibonacci | centre | explicit

[adhesion.ligands]
density = "750 1/um^2"
placement = "continuum"            # random (Poisson) | lattice | continuum

[adhesion.linker]
kind = "spring"                    # spring | hookean | stiff | helix
stiffness = "100 dyn/cm"
rest_length = "27 nm"

[adhesion.kinetics]
bond = {kind = "bell", k0 = "2.6 1/s", x_b = "0.018 nm"}
on_rate = "0.06 um^2/s"            # an area rate (times the ligand density) or a rate such as "45 1/s"
temperature = "310 K"

[adhesion.repulsion]
balance_gap = "27.1 nm"            # the repulsion holds the cell's net weight at this gap
balance_force = "0.187 pN"
decay_length = "0.872 nm"

[adhesion.start]
gap = "27.1 nm"

[adhesion.numerics]
duration = "0.5 s"
sample_interval = "1 ms"
"""


def example_text(name: str = "rolling.toml") -> str:
    """The commented many-bond scenario written by ``tetherflow init --adhesion`` (extrv's PSGL-1 / E-selectin
    leukocyte at 10 1/s; it parses back with :func:`tetherflow.scenario_file.loads` and runs in seconds)."""
    return _EXAMPLE.replace("{name}", name).replace("{stem}", name.rsplit(".", 1)[0])


def write_example(path, *, force: bool = False):
    """Write :func:`example_text` to ``path`` atomically; an existing file is an error unless ``force``."""
    from pathlib import Path

    from .._io import write_text

    p = Path(path)
    if p.is_dir():
        raise ParameterError(f"path = {str(p)!r} is a folder: give a file name such as {str(p / 'rolling.toml')!r}")
    if p.exists() and not force:
        raise ParameterError(f"path = {str(p)!r} already exists: use --force to overwrite it")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise ParameterError(f"path = {str(p)!r}: folder {str(parent)!r} does not exist")
    return write_text(p, example_text(p.name))
