"""Scenario files: one case described in TOML -> a validated :class:`~tetherflow.scenario.Scenario` and bond.

A file has a few top-level keys and one table per part of the model (``tetherflow init`` writes a commented
example; :func:`example_text` returns it)::

    preset = "zakrisson2015"          # force-model preset (tetherflow presets)
    variant = "full"                  # optional: no_basset, stokes, ... (the paper's variants)

    [cell]
    radius = "1.5 um"

    [flow]
    shear_rate = "2300 1/s"           # or profile = "step" / "burst" with their parameters, or times / rates

    [tether]
    kind = "stiff"                    # stiff, hookean (stiffness = "200 pN/um") or helix (type 1 pilus)
    length = "3 um"

    [bond]
    preset = "fimh_mannose"           # survival along the tension; optional overrides (kbt, initial, ...)

plus ``[fluid]``, ``[forces]`` (switches and model choices) and ``[numerics]``. Quantities are strings with units,
converted to SI here, once, with pint (:func:`tetherflow.units.to_si`); a bare number is only accepted for 0.
Unknown keys, wrong types, wrong dimensions and out-of-range values raise
:class:`~tetherflow.validation.ParameterError` with one line naming the key as a dotted path (``cell.radius``), the
value given and what is allowed.

This module only parses: :func:`tetherflow.run.run_file` simulates a parsed file, and :class:`tetherflow.run.Run`
writes and reads its result.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

from . import constants as C
from . import flows
from ._io import read_input, write_text
from .bonds import (
    BOND_CLASSES,
    BOND_COMMON_KEYS,
    BOND_KEYS,
    BOND_PRESETS,
    Bond,
    thermal_energy_j,
)
from .channel import Capillary, ParallelPlate
from .engine import check_cost
from .presets import DEFAULT_PRESET, FORCE_PRESETS
from .scenario import (
    HISTORY_METHODS,
    MODEL_CHOICES,
    SCHEMES,
    SWITCHES,
    VARIANTS,
    Cell,
    Flow,
    Fluid,
    Numerics,
    Scenario,
)
from .tethers import LENGTH_TO, REGISTRY, TETHER_KINDS
from .units import example_unit, show, to_si
from .validation import ParameterError, check_choice, check_int, check_real

__all__ = ["BOND_COMMON_KEYS", "BOND_KEYS", "EXAMPLE_FLOWS", "EXAMPLE_TETHERS", "FLOW_PROFILES", "TETHER_KEYS",
           "ScenarioFile", "example_text", "load", "loads", "parse", "quantity", "write_example"]

#: Longest string accepted as a quantity (pint parses expressions; long ones are never units).
from .units import MAX_QUANTITY_CHARS  # noqa: E402,F401  (re-exported: the limit on quantity strings)

#: Flow profiles of the [flow] table and their keys (besides ``profile``).
FLOW_PROFILES = {
    "constant": ("shear_rate",),
    "step": ("before", "after", "at", "rise"),
    "burst": ("base", "peak", "start", "duration", "rise"),
    "table": ("times", "rates", "shear_rate"),
    "chamber": ("flow_rate", "channel"),
}

#: [tether] keys: TOML key -> (dataclass field, quantity kind), per tether kind (besides kind, length, length_to),
#: read from the tethers' own descriptions (:data:`tetherflow.tethers.REGISTRY`, each kind's ``KEYS``).
TETHER_KEYS = {kind: {k.toml: (k.field, k.kind) for k in cls.KEYS} for kind, cls in REGISTRY.items()}

_BOND_CLASSES = BOND_CLASSES

#: [bond] parameter keys per bond kind (tetherflow.bonds.BOND_KEYS, also the constructors' keyword aliases) and
#: the keys every kind takes (tetherflow.bonds.BOND_COMMON_KEYS).

_TOP_KEYS = ("preset", "variant", "description", "gravity")
_TABLES = ("fluid", "cell", "flow", "tether", "bond", "forces", "numerics", "adhesion")
#: [forces] model choices: key -> valid strings, from the one table of model choices (scenario.MODEL_CHOICES).
_FORCE_MODELS = {k: tuple(MODEL_CHOICES[k]) for k in ("parallel_model", "normal_model", "basset_integrand",
                                                      "basset_wall", "brownian_drift")}  # (brown1: brownian_drift)
_NUMERICS_KEYS = ("steps_per_shear_time", "max_shear_times", "max_time", "history", "history_tol", "rtol",
                  "max_steps_per_shear_time", "extrapolate", "max_steps", "max_l1_steps", "scheme", "adaptive",
                  "atol_position", "atol_tension", "dt", "stop_height", "seed")  # (brown1: seed)

# ---------------------------------------------------------------------------------------------------------------
# one-line messages
# ---------------------------------------------------------------------------------------------------------------


_show = show


def _key(name) -> str:
    """A TOML key as written in messages: bare when it is a plain identifier, else quoted (never multi-line)."""
    return name if isinstance(name, str) and re.fullmatch(r"[A-Za-z0-9_-]+", name) else _show(name, 40)


def _one_line(msg: str) -> str:
    return " ".join(str(msg).split())


_example = example_unit


# ---------------------------------------------------------------------------------------------------------------
# typed values
# ---------------------------------------------------------------------------------------------------------------



def quantity(key: str, value, kind: str) -> float:
    """A TOML value with units -> float in SI (``"1.5 um"`` -> 1.5e-6); ``key`` names it in errors.

    ``kind`` is a :data:`tetherflow.units.SI_UNITS` kind, or ``"velocity"``. A bare number is accepted only for 0
    (zero has no unit); anything else must carry its unit, so a radius of ``1.5`` is never read as 1.5 m.
    """
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise ParameterError(f"{key} = {_show(value)} is not a quantity: write it as a string with a {kind} unit, "
                             f"e.g. '1.5 {_example(kind)}'")
    if not isinstance(value, str):
        if value == 0:
            return 0.0
        try:
            shown = repr(value) if math.isfinite(value) and abs(value) < 1e300 else "1.5"
        except OverflowError:  # an integer too large for a float
            shown = "1.5"
        raise ParameterError(f"{key} = {_show(value)} has no unit: write it as a string with a {kind} unit, "
                             f"e.g. '{shown} {_example(kind)}'")
    try:
        return to_si(key, value, kind)
    except ParameterError:
        raise
    except Exception:  # pint may fail in ways to_si does not expect (overflow, odd tokens)
        raise ParameterError(f"{key} = {_show(value)} does not parse as a quantity (e.g. '1.5 {_example(kind)}')") \
            from None


def _number(key: str, value, **bounds) -> float:
    """A plain (unitless) TOML number in range."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError(f"{key} = {_show(value)} is not a number{_bounds(bounds)}")
    try:
        v = float(value)
    except OverflowError:
        raise ParameterError(f"{key} = {_show(value)} is out of range{_bounds(bounds)}") from None
    return check_real(key, v, **bounds)


def _integer(key: str, value, ge=None, le=None) -> int:
    if isinstance(value, bool) or not isinstance(value, int | float) or (
            isinstance(value, float) and not (math.isfinite(value) and value.is_integer())):
        raise ParameterError(f"{key} = {_show(value)} is not an integer{_bounds({'ge': ge, 'le': le})}")
    return check_int(key, int(value), ge=ge, le=le)


def _bounds(b: dict) -> str:
    parts = [f"{op} {b[k]:g}" for k, op in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")) if
             b.get(k) is not None]
    return (": must be " + " and ".join(parts)) if parts else ""


def _choice(key: str, value, choices) -> str:
    if not isinstance(value, str):
        raise ParameterError(f"{key} = {_show(value)} is not one of: {', '.join(map(str, choices))}")
    if value not in choices:
        raise ParameterError(f"{key} = {_show(value)} is not one of: {', '.join(map(str, choices))}")
    return value


def _boolean(key: str, value) -> bool:
    if not isinstance(value, bool):
        raise ParameterError(f"{key} = {_show(value)} is not one of: true, false")
    return value


def _string(key: str, value, max_len: int = 2000) -> str:
    if not isinstance(value, str):
        raise ParameterError(f"{key} = {_show(value)} is not a string")
    if len(value) > max_len:
        raise ParameterError(f"{key} is {len(value)} characters long: must be at most {max_len}")
    return value


def _table(d: dict, name: str, where: str = "") -> dict:
    v = d.get(name, {})
    if not isinstance(v, dict):
        raise ParameterError(f"{where}{name} = {_show(v)} is not a table: write it as a [{where}{name}] section")
    return v


def _check_keys(table: dict, allowed, where: str, what: str | None = None):
    """Unknown keys are errors that list what is allowed (and the closest match)."""
    allowed = list(allowed)
    for k in table:
        if k not in allowed:
            hint = difflib.get_close_matches(k, allowed, n=1) if isinstance(k, str) else []
            dym = f" (did you mean {hint[0]}?)" if hint else ""
            place = what or (f"in [{where.rstrip('.')}]" if where else "at the top level")
            raise ParameterError(f"{where}{_key(k)} is not a known key: allowed {place} are "
                                 f"{', '.join(allowed)}{dym}")


def _required(table: dict, key: str, where: str, example: str):
    if key not in table:
        raise ParameterError(f"{where}{key} is missing: it is required (e.g. {key} = {example} in [{where[:-1]}])")
    return table[key]


# ---------------------------------------------------------------------------------------------------------------
# errors raised by the model's constructors, renamed to the file's keys
# ---------------------------------------------------------------------------------------------------------------


class _Names:
    """Maps the model's parameter names (``cell.radius_m``) to the file's keys (``cell.radius``) and raw values."""

    def __init__(self):
        self.names: dict[str, tuple[str, object]] = {}

    def add(self, internal: str, key: str, raw=None):
        self.names[internal] = (key, raw)

    def rewrite(self, msg: str) -> str:
        lead = re.match(r"([\w.]+) = ", msg)
        if lead and lead.group(1) in self.names:
            key, raw = self.names[lead.group(1)]
            if isinstance(raw, str):
                rest = msg[lead.end():]
                m = re.match(r"(.*?) (is|puts|has|does) (.*)", rest)
                if m and m.group(1) in (raw, repr(raw), _show(raw)):
                    msg = f"{key} = {_show(raw)} {m.group(2)} {m.group(3)}"
                elif m:
                    msg = f"{key} = {_show(raw)} (= {m.group(1)}) {m.group(2)} {m.group(3)}"
                else:
                    msg = f"{key} = {_show(raw)}: {rest}"
        for internal in sorted(self.names, key=len, reverse=True):
            msg = re.sub(rf"(?<![\w.]){re.escape(internal)}(?!\w)", self.names[internal][0], msg)
        return msg

    def call(self, fn, *args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except ParameterError as e:
            raise ParameterError(self.rewrite(str(e))) from None


@functools.lru_cache(maxsize=1)
def file_keys() -> dict:
    """The model's parameter paths (as :meth:`Scenario.to_dict` names them, in SI) -> the scenario file's keys
    (``tether.length_m`` -> ``tether.length``, ``numerics.stop_height_radii`` -> ``numerics.stop_height``): what a
    message about a file calls a parameter. Paths that are the file's keys already are not listed."""
    keys = {
        "gravity_m_s2": "gravity",
        "fluid.density_kg_m3": "fluid.density", "fluid.viscosity_pa_s": "fluid.viscosity",
        "cell.radius_m": "cell.radius", "cell.density_kg_m3": "cell.density",
        "flow.shear_rate_1_s": "flow.shear_rate", "flow.times_s": "flow.times", "flow.rates_1_s": "flow.rates",
        "flow.flow_rate_m3_s": "flow.flow_rate",
        "tether.length_m": "tether.length",
        "numerics.max_time_s": "numerics.max_time", "numerics.stop_height_m": "numerics.stop_height",
        "numerics.stop_height_radii": "numerics.stop_height", "numerics.dt_s": "numerics.dt",
        "numerics.atol_position_m": "numerics.atol_position", "numerics.atol_tension_n": "numerics.atol_tension",
    }
    for k in ("before", "after", "base", "peak"):  # the step and burst profiles (tetherflow.flows)
        keys[f"flow.{k}_1_s"] = f"flow.{k}"
    for k in ("at", "rise", "start", "duration"):
        keys[f"flow.{k}_s"] = f"flow.{k}"
    for shape_keys in CHANNEL_KEYS.values():
        for k in shape_keys:
            keys[f"flow.channel.{k}_m"] = f"flow.channel.{k}"
    for kind_keys in TETHER_KEYS.values():
        for toml, (fld, _) in kind_keys.items():
            if toml != "temperature":  # (kbt_j: kbt, or temperature; the message names kbt)
                keys[f"tether.{fld}"] = f"tether.{toml}"
    return keys


def rename_keys(msg: str, names: dict) -> str:
    """``msg`` with every parameter path that ``names`` maps replaced by its name there (whole paths only:
    ``flow.shear_rate_1_s`` is not replaced inside ``base.flow.shear_rate_1_s``)."""
    if not names:
        return msg
    alts = "|".join(re.escape(k) for k in sorted(names, key=len, reverse=True))
    return re.sub(rf"(?<![\w.])({alts})(?!\w)", lambda m: names[m.group(1)], msg)


# ---------------------------------------------------------------------------------------------------------------
# the sections
# ---------------------------------------------------------------------------------------------------------------


def _fluid(t: dict) -> Fluid:
    _check_keys(t, ("density", "viscosity", "temperature"), "fluid.")  # (brown1: temperature)
    names = _Names()
    kw = {}
    if "density" in t:
        kw["density_kg_m3"] = quantity("fluid.density", t["density"], "density")
        names.add("fluid.density_kg_m3", "fluid.density", t["density"])
    if "viscosity" in t:
        kw["viscosity_pa_s"] = quantity("fluid.viscosity", t["viscosity"], "viscosity")
        names.add("fluid.viscosity_pa_s", "fluid.viscosity", t["viscosity"])
    if "temperature" in t:  # (brown1: the temperature of thermal motion, forces.brownian)
        kw["temperature_k"] = quantity("fluid.temperature", t["temperature"], "temperature")
        names.add("fluid.temperature_k", "fluid.temperature", t["temperature"])
    return names.call(Fluid, **kw)


def _cell(t: dict) -> tuple[Cell, _Names]:
    _check_keys(t, ("radius", "density"), "cell.")
    names = _Names()
    raw = _required(t, "radius", "cell.", '"1.5 um"')
    kw = {"radius_m": quantity("cell.radius", raw, "length")}
    names.add("cell.radius_m", "cell.radius", raw)
    if "density" in t:
        kw["density_kg_m3"] = quantity("cell.density", t["density"], "density")
        names.add("cell.density_kg_m3", "cell.density", t["density"])
    return names.call(Cell, **kw), names


def _quantity_list(key: str, value, kind: str) -> tuple:
    if not isinstance(value, list):
        raise ParameterError(f"{key} = {_show(value)} is not a list: write e.g. {key.split('.')[-1]} = "
                             f"[\"0 {_example(kind)}\", \"1 {_example(kind)}\"]")
    if not value:
        raise ParameterError(f"{key} = [] is empty: give at least one value")
    return tuple(quantity(f"{key}[{i}]", v, kind) for i, v in enumerate(value))


def _flow(t: dict) -> Flow:
    names = _Names()
    if "profile" in t:
        profile = _choice("flow.profile", t["profile"], tuple(FLOW_PROFILES))
    elif "times" in t or "rates" in t:
        profile = "table"
    elif "flow_rate" in t or "channel" in t:
        if "shear_rate" in t:
            raise ParameterError("flow.flow_rate and flow.shear_rate are both given: give one of them (the flow rate "
                                 "and the channel give the wall shear rate)")
        profile = "chamber"
    else:
        profile = "constant"
    _check_keys(t, ("profile",) + FLOW_PROFILES[profile], "flow.", f"in [flow] with profile = {profile!r}")
    for k in FLOW_PROFILES[profile]:
        names.add(f"flow.{k}_s", f"flow.{k}", t.get(k))
    names.add("flow.shear_rate_1_s", "flow.shear_rate", t.get("shear_rate"))
    names.add("flow.times_s", "flow.times")
    names.add("flow.rates_1_s", "flow.rates")

    def rate(k):
        return check_real(f"flow.{k}", quantity(f"flow.{k}", _required(t, k, "flow.", '"2300 1/s"'), "rate"),
                          ge=0, unit="1/s")

    def time(k, default=None):
        if k not in t and default is not None:
            return default
        return quantity(f"flow.{k}", _required(t, k, "flow.", '"1 ms"'), "time")

    if profile == "constant":
        return names.call(Flow, shear_rate_1_s=quantity("flow.shear_rate",
                                                        _required(t, "shear_rate", "flow.", '"2300 1/s"'), "rate"))
    if profile == "chamber":
        return _chamber(t)
    if profile == "step":
        before, after = rate("before"), rate("after")
        if max(before, after) <= 0:
            raise ParameterError(f"flow.after = {_show(t['after'])} is out of range: one of flow.before and "
                                 "flow.after must be > 0 1/s")
        return names.call(flows.step, before, after, time("at"), time("rise", 0.0))
    if profile == "burst":
        base, peak = rate("base"), rate("peak")
        if max(base, peak) <= 0:
            raise ParameterError(f"flow.peak = {_show(t['peak'])} is out of range: one of flow.base and flow.peak "
                                 "must be > 0 1/s")
        rise = time("rise") if "rise" in t else None
        return names.call(flows.burst, base, peak, time("start"), time("duration"), rise)
    times = _quantity_list("flow.times", _required(t, "times", "flow.", '["0 ms", "1 ms"]'), "time")
    rates = _quantity_list("flow.rates", _required(t, "rates", "flow.", '["100 1/s", "2300 1/s"]'), "rate")
    if len(times) != len(rates):
        raise ParameterError(f"flow.times has {len(times)} entries and flow.rates {len(rates)}: must be equal")
    if max(rates) <= 0:
        raise ParameterError(f"flow.rates = {_show(t['rates'])} is out of range: the largest must be > 0 1/s")
    ref = quantity("flow.shear_rate", t["shear_rate"], "rate") if "shear_rate" in t else max(rates)
    return names.call(Flow, shear_rate_1_s=ref, times_s=times, rates_1_s=rates)


#: [flow.channel] keys per channel shape (tetherflow.channel).
CHANNEL_KEYS = {"parallel_plate": ("height", "width"), "capillary": ("radius",)}


def _chamber(t: dict) -> Flow:
    """``[flow] flow_rate = "10 uL/min"`` with ``[flow.channel]``: the wall shear rate of a flow chamber."""
    q_raw = _required(t, "flow_rate", "flow.", '"10 uL/min"')
    if "channel" not in t:
        raise ParameterError("flow.channel is missing: a flow_rate needs the channel, e.g. [flow.channel] with "
                             'height = "100 um" and width = "2 mm" (parallel plate) or radius = "50 um" (capillary)')
    ch = _table(t, "channel", "flow.")
    if "shape" in ch:
        shape = _choice("flow.channel.shape", ch["shape"], tuple(CHANNEL_KEYS))
    else:
        plate = [k for k in CHANNEL_KEYS["parallel_plate"] if k in ch]
        if "radius" in ch and plate:
            raise ParameterError(f"flow.channel.radius is given with flow.channel.{plate[0]}: give height and width "
                                 "(a parallel plate) or radius (a capillary)")
        shape = "capillary" if "radius" in ch else "parallel_plate"
    _check_keys(ch, ("shape",) + CHANNEL_KEYS[shape], "flow.channel.", f"in [flow.channel] for shape = {shape!r}")
    names = _Names()
    kw = {}
    for k in CHANNEL_KEYS[shape]:
        raw = _required(ch, k, "flow.channel.", '"100 um"')
        kw[f"{k}_m"] = quantity(f"flow.channel.{k}", raw, "length")
        names.add(f"flow.channel.{k}_m", f"flow.channel.{k}", raw)
    names.add("flow.flow_rate_m3_s", "flow.flow_rate", q_raw)
    channel = names.call(ParallelPlate if shape == "parallel_plate" else Capillary, **kw)
    return names.call(Flow.from_flow_rate, channel=channel,
                      flow_rate_m3_s=quantity("flow.flow_rate", q_raw, "flow_rate"))


def _tether(t: dict):
    kind = _choice("tether.kind", t.get("kind", "stiff"), tuple(TETHER_KEYS))
    extra = TETHER_KEYS[kind]
    _check_keys(t, ("kind", "length", "length_to") + tuple(extra), "tether.",
                f"in [tether] with kind = {kind!r}")
    names = _Names()
    raw = _required(t, "length", "tether.", '"3 um"')
    kw = {"length_m": quantity("tether.length", raw, "length")}
    names.add("tether.length_m", "tether.length", raw)
    if "length_to" in t:
        kw["length_to"] = _choice("tether.length_to", t["length_to"], LENGTH_TO)
    if "kbt" in t and "temperature" in t:
        raise ParameterError("tether.temperature and tether.kbt are both given: give one of them")
    for k, (fld, qkind) in extra.items():
        if k == "temperature" and k not in t:
            continue
        names.add(f"tether.{fld}", f"tether.{k}", t.get(k))
        names.add(fld, f"tether.{k}")
        if k not in t:
            continue
        v = quantity(f"tether.{k}", t[k], qkind)
        if qkind == "temperature":
            v = names.call(thermal_energy_j, check_real(f"tether.{k}", v, gt=0, unit="K"))
        kw[fld] = v
    return names.call(TETHER_KINDS[kind], **kw), names


def _vector_or_matrix(key: str, value, qkind: str, matrix: bool):
    def one(k, v):
        if qkind == "sign":
            x = _number(k, v)
            if x not in (1.0, -1.0):
                raise ParameterError(f"{k} = {_show(v)} is out of range: must be +1 (force speeds) or -1 "
                                     "(force slows)")
            return x
        return quantity(k, v, qkind)

    if not isinstance(value, list) or not value:
        shape = "a list of lists (one row per bound state)" if matrix else "a non-empty list (one per bound state)"
        raise ParameterError(f"{key} = {_show(value)} is not {shape}")
    if not matrix:
        return tuple(one(f"{key}[{i}]", v) for i, v in enumerate(value))
    rows = []
    for i, row in enumerate(value):
        if not isinstance(row, list):
            raise ParameterError(f"{key}[{i}] = {_show(row)} is not a list: {key} is one row per bound state")
        rows.append(tuple(one(f"{key}[{i}][{j}]", v) for j, v in enumerate(row)))
    return tuple(rows)


def _initial(key: str, value):
    if isinstance(value, str):
        if len(value) > 40:
            raise ParameterError(f"{key} = {_show(value)} is not a start distribution")
        return value
    if not isinstance(value, list) or not value:
        raise ParameterError(f"{key} = {_show(value)} is not a start distribution: give \"state1\", \"state2\", "
                             "\"equilibrium\" or probabilities such as [0.9, 0.1]")
    return tuple(_number(f"{key}[{i}]", v, ge=0, le=1) for i, v in enumerate(value))


def _bond(t: dict) -> tuple[Bond | None, str | None, tuple]:
    """The [bond] table -> (bond, preset name or None, changed keys)."""
    if not t:
        return None, None, ()
    if "preset" in t and "kind" in t:
        raise ParameterError("bond.preset and bond.kind are both given: give a preset (with optional changes) or "
                             "a kind with all its parameters")
    if "preset" in t:
        preset = _choice("bond.preset", t["preset"], tuple(BOND_PRESETS))
        base = BOND_PRESETS[preset]()
        kind = base.kind
    else:
        preset = None
        base = None
        kind = _choice("bond.kind", _required(t, "kind", "bond.", '"bell"'), tuple(_BOND_CLASSES))
    keys = {**BOND_KEYS[kind], **BOND_COMMON_KEYS}
    head = ("preset",) if preset else ("kind", "name")
    _check_keys(t, head + tuple(keys), "bond.", f"in [bond] for a {kind} bond")
    if "kbt" in t and "temperature" in t:
        raise ParameterError("bond.temperature and bond.kbt are both given: give one of them")
    names = _Names()
    kw = {}
    changed = []
    for k, (fld, _) in keys.items():
        if k != "temperature" or k in t:
            names.add(fld, f"bond.{k}", t.get(k))
    for k, (fld, qkind) in keys.items():
        if k not in t:
            continue
        key = f"bond.{k}"
        raw = t[k]
        if qkind == "initial":
            v = _initial(key, raw)
        elif qkind.startswith(("vector:", "matrix:")):
            v = _vector_or_matrix(key, raw, qkind.split(":")[1], qkind.startswith("matrix:"))
        else:
            v = quantity(key, raw, qkind)
            if qkind == "temperature":
                v = names.call(thermal_energy_j, check_real(key, v, gt=0, unit="K"))
        kw[fld] = v
        changed.append(k)
    names.add("temperature_k", "bond.temperature", t.get("temperature"))
    names.add("number of bound states", "bond.unbind_k0 (number of bound states)")
    if base is not None:
        bond = names.call(dataclasses.replace, base, **kw) if kw else base
        return bond, preset, tuple(changed)
    cls = _BOND_CLASSES[kind]
    needed = [k for k, (fld, _) in BOND_KEYS[kind].items()
              if cls.__dataclass_fields__[fld].default is dataclasses.MISSING]
    missing = [k for k in needed if BOND_KEYS[kind][k][0] not in kw]
    if missing:
        raise ParameterError(f"bond.{missing[0]} is missing: a {kind} bond needs {', '.join(needed)}")
    kw["name"] = _string("bond.name", t["name"], 80) if "name" in t else kind
    if not kw["name"]:
        raise ParameterError("bond.name = '' is empty: give a name or leave it out")
    return names.call(cls, provenance="user", **kw), None, tuple(changed)


def _forces(t: dict, preset: str):
    _check_keys(t, SWITCHES + tuple(_FORCE_MODELS), "forces.")
    kw = {}
    for s in SWITCHES:
        if s in t:
            kw[s] = _boolean(f"forces.{s}", t[s])
    for k, choices in _FORCE_MODELS.items():
        if k in t:
            kw[k] = _choice(f"forces.{k}", t[k], choices)
    return dataclasses.replace(FORCE_PRESETS[preset], **kw)


def _numerics(t: dict, flow: Flow) -> Numerics:
    _check_keys(t, _NUMERICS_KEYS, "numerics.")
    kw = {}
    names = _Names()
    if "steps_per_shear_time" in t:
        kw["steps_per_shear_time"] = _integer("numerics.steps_per_shear_time", t["steps_per_shear_time"], ge=4,
                                              le=10**7)
    if "max_shear_times" in t and "max_time" in t:
        raise ParameterError("numerics.max_time and numerics.max_shear_times are both given: give one of them")
    if "max_shear_times" in t:
        kw["max_shear_times"] = _number("numerics.max_shear_times", t["max_shear_times"])
    if "max_time" in t:
        kw["max_time_s"] = quantity("numerics.max_time", t["max_time"], "time")
        names.add("numerics.max_time_s", "numerics.max_time", t["max_time"])
    for k in ("max_steps", "max_l1_steps"):
        if k in t:
            kw[k] = _integer(f"numerics.{k}", t[k], ge=1, le=10**15)
    if "history" in t:
        kw["history"] = _choice("numerics.history", t["history"], HISTORY_METHODS)
    if "history_tol" in t:
        kw["history_tol"] = _number("numerics.history_tol", t["history_tol"])
    if "rtol" in t:
        kw["rtol"] = _number("numerics.rtol", t["rtol"])
    if "max_steps_per_shear_time" in t:
        kw["max_steps_per_shear_time"] = _integer(
            "numerics.max_steps_per_shear_time", t["max_steps_per_shear_time"], ge=4, le=10**7
        )
    for k in ("extrapolate", "adaptive"):
        if k in t:
            kw[k] = _boolean(f"numerics.{k}", t[k])
    if "scheme" in t:
        kw["scheme"] = _choice("numerics.scheme", t["scheme"], SCHEMES)
    for k, fld, qkind in (("atol_position", "atol_position_m", "length"), ("atol_tension", "atol_tension_n", "force"),
                          ("dt", "dt_s", "time")):
        if k in t:
            kw[fld] = quantity(f"numerics.{k}", t[k], qkind)
            names.add(f"numerics.{fld}", f"numerics.{k}", t[k])
    if "stop_height" in t:  # a multiple of r (a bare number), or a length ("1.3 um")
        v = t["stop_height"]
        if isinstance(v, str):
            kw["stop_height_m"] = quantity("numerics.stop_height", v, "length")
            names.add("numerics.stop_height_m", "numerics.stop_height", v)
        else:
            lo, hi = C.STOP_HEIGHT_RANGE_RADII
            kw["stop_height_radii"] = _number("numerics.stop_height (in cell radii)", v, ge=lo, le=hi)
    if "seed" in t:  # (brown1: the seed of the thermal noise, forces.brownian)
        kw["seed"] = _integer("numerics.seed", t["seed"], ge=0, le=2**63 - 1)
    return names.call(Numerics, **kw)


# ---------------------------------------------------------------------------------------------------------------
# the file
# ---------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ScenarioFile:
    """What a scenario file describes: the :class:`Scenario`, the bond (or None) and where it came from."""

    scenario: Scenario
    bond: Bond | None = None
    bond_preset: str | None = None
    bond_changes: tuple = ()
    #: The fit file of ``[bond] file = "fit.toml"`` (as resolved), or "" (tetherflow fit ... -o fit.toml).
    bond_file: str = ""
    variant: str = "full"
    description: str = ""
    source: str = ""
    text: str = ""
    #: The :class:`tetherflow.adhesion.AdhesionSpec` of an ``[adhesion]`` table (many-bond adhesive dynamics), or
    #: None (a single-tether file).
    adhesion: object = None


def parse(d: dict, *, source: str = "", text: str = "", base_dir=None) -> ScenarioFile:
    """A decoded TOML document (a dict) -> :class:`ScenarioFile`; every error is a one-line ParameterError.

    ``base_dir`` is where relative paths in the file (``[bond] file = "fit.toml"``) are found: the scenario
    file's folder when read by :func:`load`, else the current folder.
    """
    try:
        return _parse(d, source, text, Path(base_dir) if base_dir is not None else Path("."))
    except ParameterError as e:
        raise ParameterError(_one_line(str(e))) from None


def _fit_bond(t: dict, base_dir: Path):
    """``[bond] file = "fit.toml"``: the bond of a fit file (tetherflow.inference), path relative to base_dir."""
    extra = sorted(set(t) - {"file"})
    if extra:
        raise ParameterError(f"bond.file is given with bond.{extra[0]}: a [bond] that names a fit file takes no "
                             "other keys (edit the fit file, or give kind/preset and the parameters instead)")
    name = _string("bond.file", t["file"])
    if not name:
        raise ParameterError('bond.file = "" is empty: name a fit file written by tetherflow fit ... -o fit.toml')
    path = Path(name).expanduser()
    if not path.is_absolute():
        path = base_dir / path
    bond, _ = read_fit_bond(path)
    return bond, str(path)


def read_fit_bond(path):
    """Read a fit file -> (Bond, provenance dict). Every problem is a one-line ParameterError naming the file.

    The ``[bond]`` section is parsed with the scenario file's rules (keys, units, ranges); ``[bond.fit]`` must be
    present (it is what makes the file a fit) and becomes the provenance dict (with ``file`` added). The bond's
    provenance tag is "synthetic" when the fit says its data were synthetic, else ``bond.fit.provenance``
    ("derived", or "recalled"/"synthetic" when parameters were left fixed at such preset values).
    """
    p = Path(path)
    where = f"fit file {str(p)!r}"
    raw = read_input(p, where, "a fit file")
    try:
        d = tomllib.loads(raw.decode("utf-8-sig"))
    except UnicodeDecodeError:
        raise ParameterError(f"{where} is not UTF-8 text") from None
    except (tomllib.TOMLDecodeError, ValueError, RecursionError) as e:
        raise ParameterError(" ".join(f"{where} is not valid TOML: {e}".split())) from None
    bond_t = d.get("bond")
    if not isinstance(bond_t, dict):
        raise ParameterError(f"{where} has no [bond] table: it is not a tetherflow fit file")
    fit_t = bond_t.get("fit")
    if not isinstance(fit_t, dict):
        raise ParameterError(f"{where} has no [bond.fit] table: it is not a tetherflow fit file (write one with "
                             "tetherflow fit ... -o fit.toml)")
    table = {k: v for k, v in bond_t.items() if k != "fit"}
    if "kind" not in table:
        raise ParameterError(f"{where}: bond.kind is missing: a fit file's [bond] names its kind")
    try:
        bond, _, _ = _bond(table)
    except ParameterError as e:
        raise ParameterError(_one_line(f"{where}: {e}")) from None
    syn = fit_t.get("synthetic_data", False)
    if not isinstance(syn, bool):
        raise ParameterError(f"{where}: bond.fit.synthetic_data = {syn!r} is not one of: true, false")
    tag = fit_t.get("provenance", "derived")
    if tag not in ("derived", "synthetic", "recalled"):
        raise ParameterError(f"{where}: bond.fit.provenance = {tag!r} is not one of: derived, synthetic, recalled")
    bond = dataclasses.replace(bond, provenance="synthetic" if syn else tag)
    prov = dict(fit_t)
    prov["file"] = str(p)
    return bond, prov


def other_kind(d: dict) -> str | None:
    """What a TOML document that is not a scenario is, when it is another tetherflow file: "sweep" (a [base] and
    [axes]: ``tetherflow sweep``), "fit" (a [bond] with [bond.fit]: written by ``tetherflow fit``) or None."""
    if not isinstance(d, dict):
        return None
    if isinstance(d.get("base"), dict) or isinstance(d.get("axes"), dict):
        return "sweep"
    bond = d.get("bond")
    if isinstance(bond, dict) and isinstance(bond.get("fit"), dict) and not ({"cell", "tether", "flow"} & set(d)):
        return "fit"
    return None


def _parse(d, source, text, base_dir) -> ScenarioFile:
    if not isinstance(d, dict):
        raise ParameterError(f"scenario = {_show(d)} is not a table of keys")
    kind = other_kind(d)
    name = source or "the file"
    if kind == "sweep":
        raise ParameterError(f"{name} is a sweep file ([base] and [axes]), not a scenario file: run it with "
                             f"tetherflow sweep {name}")
    if kind == "fit":
        raise ParameterError(f"{name} is a fit file (written by tetherflow fit), not a scenario file: use it from a "
                             f"scenario file's [bond] table, file = \"{name}\"")
    _check_keys(d, _TOP_KEYS + tuple(f"{s}" for s in _TABLES), "")
    preset = _choice("preset", d.get("preset", DEFAULT_PRESET), tuple(FORCE_PRESETS))
    variant = _choice("variant", d.get("variant", "full"), VARIANTS)
    description = _string("description", d.get("description", ""))
    adhesion = _adhesion(d)
    fluid = _fluid(_table(d, "fluid"))
    cell, cell_names = _cell(_table(d, "cell"))
    flow = _flow(_table(d, "flow"))
    if adhesion is None:
        tether, tether_names = _tether(_table(d, "tether"))
    forces = _forces(_table(d, "forces"), preset).variant(variant)
    numerics = _numerics(_table(d, "numerics"), flow)
    if adhesion is not None:  # the bonds are the tethers; the scenario's tether is a placeholder the run does not use
        from .adhesion.spec import placeholder

        (tether, numerics), tether_names = placeholder(cell.radius_m, adhesion.start.gap_m, flow), _Names()
        tether_names.add("tether.length_m + 2 cell.radius_m", "2 cell.radius + adhesion.start.gap")
    if d.get("bond") == {}:
        raise ParameterError('bond: the [bond] table is empty: give preset = "..." or kind = "..." (or leave the '
                             "table out for no bond)")
    bond_t = _table(d, "bond")
    bond_file = ""
    if "file" in bond_t:
        (bond, bond_file), bond_preset, changes = _fit_bond(bond_t, base_dir), None, ()
    else:
        bond, bond_preset, changes = _bond(bond_t)
    if bond is not None and tether.kind == "free":
        raise ParameterError('tether.kind = "free" holds nothing, so a [bond] has no force to carry: give a tether '
                             "kind (stiff, hookean, helix) or leave the [bond] table out")
    kw = {}
    names = _Names()
    for internal, key in file_keys().items():  # the model's names -> the file's keys (raw values: below)
        names.add(internal, key)
    names.names.update(tether_names.names)
    names.names.update(cell_names.names)
    if "gravity" in d:
        kw["gravity_m_s2"] = quantity("gravity", d["gravity"], "acceleration")
    try:
        sc = Scenario(cell=cell, flow=flow, tether=tether, fluid=fluid, forces=forces, numerics=numerics,
                      preset=preset, **kw)
    except ParameterError as e:
        msg = names.rewrite(str(e))
        if "stop height" in msg:
            msg += f" (cell.radius = {_show(_table(d, 'cell').get('radius'))})"
        raise ParameterError(msg) from None
    check_cost(sc)
    return ScenarioFile(scenario=sc, bond=bond, bond_preset=bond_preset, bond_changes=changes, variant=variant,
                        description=description, source=source, text=text, bond_file=bond_file, adhesion=adhesion)


def _adhesion(d: dict):
    """The ``[adhesion]`` table (many-bond adhesive dynamics, :func:`tetherflow.adhesion.parse_adhesion`) -> an
    AdhesionSpec, or None without one. The single-tether tables it replaces are refused, not ignored."""
    if "adhesion" not in d:
        return None
    for name, instead in (("tether", "[adhesion.linker]"), ("bond", "adhesion.kinetics.bond"),
                          ("numerics", "[adhesion.numerics]")):
        if name in d:
            raise ParameterError(f"{name}: a [{name}] table does not go with [adhesion] (the many-bond run does not "
                                 f"use it): give {instead} instead")
    from .adhesion import parse_adhesion  # (imported here: only files with [adhesion] need the package)

    return parse_adhesion(_table(d, "adhesion"), where="adhesion")


def loads(text: str, *, source: str = "<string>", base_dir=None) -> ScenarioFile:
    """Parse TOML text (see the module docstring for the format); relative paths are found in ``base_dir``
    (default: the current folder)."""
    if not isinstance(text, str):
        raise ParameterError(f"scenario text = {_show(text)} is not a string")
    text = text.removeprefix("\ufeff")  # a UTF-8 byte-order mark (some editors write one) is not TOML, but harmless
    try:
        d = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ParameterError(_one_line(f"{source}: not valid TOML: {e}")) from None
    except (ValueError, RecursionError) as e:  # e.g. absurdly deep nesting
        raise ParameterError(_one_line(f"{source}: not valid TOML: {type(e).__name__}")) from None
    return parse(d, source=source, text=text, base_dir=base_dir)


def load(path) -> ScenarioFile:
    """Read and parse a scenario file; a missing or unreadable file is a ParameterError naming it."""
    p = Path(path)
    raw = read_input(p, f"scenario = {str(p)!r}", "a scenario file")
    try:
        text = raw.decode("utf-8-sig")  # (a byte-order mark is accepted, as the CSV readers accept one)
    except UnicodeDecodeError as e:
        raise ParameterError(f"scenario = {str(p)!r} is not UTF-8 text (byte {e.start}): TOML files are UTF-8") \
            from None
    return loads(text, source=p.name, base_dir=p.parent)


# ---------------------------------------------------------------------------------------------------------------
# the example file
# ---------------------------------------------------------------------------------------------------------------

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
