"""The core sections of a scenario file: ``[fluid]``, ``[cell]``, ``[flow]`` (with ``[flow.channel]``),
``[tether]``, ``[forces]`` and ``[numerics]``, each a TOML table -> the frozen dataclass of
:mod:`tetherflow.scenario` it describes (``[bond]`` is :func:`tetherflow.toml_values.bond_table`).

Each reader checks its table's keys, reads every value with :mod:`tetherflow.toml_values` and calls the model's
constructor with its messages renamed to the file's keys. The ``[tether]`` keys are the tether kind's ``KEYS``
(:data:`tetherflow.tethers.REGISTRY`), the ``[forces]`` switches and model choices are read from
:data:`tetherflow.scenario.SWITCHES` and :data:`tetherflow.scenario.MODEL_CHOICES`, so a new switch, choice or
tether key is read here without a change.
"""

from __future__ import annotations

import dataclasses
import functools
import re

from .. import constants as C
from .. import flows
from ..bonds import thermal_energy_j
from ..channel import Capillary, ParallelPlate
from ..presets import FORCE_PRESETS
from ..scenario import HISTORY_METHODS, MODEL_CHOICES, SCHEMES, SWITCHES, Cell, Flow, Fluid, ForceModel, Numerics
from ..tethers import LENGTH_TO, REGISTRY, TETHER_KINDS
from ..toml_values import (
    Names,
    boolean,
    check_keys,
    choice,
    integer,
    number,
    quantity,
    quantity_list,
    required,
    table,
)
from ..units import show
from ..validation import ParameterError, check_real

__all__ = ["CHANNEL_KEYS", "CORE_SECTIONS", "FLOW_PROFILES", "TETHER_KEYS", "file_keys", "read_cell", "read_flow",
           "read_fluid", "read_forces", "read_numerics", "read_tether", "rename_keys"]

#: The core tables of a scenario file, in the order the allowed keys are listed in messages.
CORE_SECTIONS = ("fluid", "cell", "flow", "tether", "bond", "forces", "numerics")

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

#: [forces] model choices: key -> valid strings, every choice of the one table of model choices
#: (scenario.MODEL_CHOICES) that is a field of the force model (the others are [numerics] keys).
_FORCE_MODELS = {k: tuple(v) for k, v in MODEL_CHOICES.items()
                 if k in {f.name for f in dataclasses.fields(ForceModel)}}
_NUMERICS_KEYS = ("steps_per_shear_time", "max_shear_times", "max_time", "history", "history_tol", "rtol",
                  "max_steps_per_shear_time", "extrapolate", "max_steps", "max_l1_steps", "scheme", "adaptive",
                  "atol_position", "atol_tension", "dt", "stop_height", "seed")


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


def read_fluid(t: dict) -> Fluid:
    """``[fluid]`` (density, viscosity, temperature) -> Fluid."""
    check_keys(t, ("density", "viscosity", "temperature"), "fluid.")
    names = Names()
    kw = {}
    if "density" in t:
        kw["density_kg_m3"] = quantity("fluid.density", t["density"], "density")
        names.add("fluid.density_kg_m3", "fluid.density", t["density"])
    if "viscosity" in t:
        kw["viscosity_pa_s"] = quantity("fluid.viscosity", t["viscosity"], "viscosity")
        names.add("fluid.viscosity_pa_s", "fluid.viscosity", t["viscosity"])
    if "temperature" in t:  # the temperature of thermal motion (forces.brownian, physics.md §11)
        kw["temperature_k"] = quantity("fluid.temperature", t["temperature"], "temperature")
        names.add("fluid.temperature_k", "fluid.temperature", t["temperature"])
    return names.call(Fluid, **kw)


def read_cell(t: dict) -> tuple[Cell, Names]:
    """``[cell]`` (radius, density) -> (Cell, the names of its keys for later messages)."""
    check_keys(t, ("radius", "density"), "cell.")
    names = Names()
    raw = required(t, "radius", "cell.", '"1.5 um"')
    kw = {"radius_m": quantity("cell.radius", raw, "length")}
    names.add("cell.radius_m", "cell.radius", raw)
    if "density" in t:
        kw["density_kg_m3"] = quantity("cell.density", t["density"], "density")
        names.add("cell.density_kg_m3", "cell.density", t["density"])
    return names.call(Cell, **kw), names


def read_flow(t: dict) -> Flow:
    """``[flow]``: a constant shear rate, a step, a burst, a table or a flow chamber -> Flow."""
    names = Names()
    if "profile" in t:
        profile = choice("flow.profile", t["profile"], tuple(FLOW_PROFILES))
    elif "times" in t or "rates" in t:
        profile = "table"
    elif "flow_rate" in t or "channel" in t:
        if "shear_rate" in t:
            raise ParameterError("flow.flow_rate and flow.shear_rate are both given: give one of them (the flow rate "
                                 "and the channel give the wall shear rate)")
        profile = "chamber"
    else:
        profile = "constant"
    check_keys(t, ("profile",) + FLOW_PROFILES[profile], "flow.", f"in [flow] with profile = {profile!r}")
    for k in FLOW_PROFILES[profile]:
        names.add(f"flow.{k}_s", f"flow.{k}", t.get(k))
    names.add("flow.shear_rate_1_s", "flow.shear_rate", t.get("shear_rate"))
    names.add("flow.times_s", "flow.times")
    names.add("flow.rates_1_s", "flow.rates")

    def rate(k):
        return check_real(f"flow.{k}", quantity(f"flow.{k}", required(t, k, "flow.", '"2300 1/s"'), "rate"),
                          ge=0, unit="1/s")

    def time(k, default=None):
        if k not in t and default is not None:
            return default
        return quantity(f"flow.{k}", required(t, k, "flow.", '"1 ms"'), "time")

    if profile == "constant":
        return names.call(Flow, shear_rate_1_s=quantity("flow.shear_rate",
                                                        required(t, "shear_rate", "flow.", '"2300 1/s"'), "rate"))
    if profile == "chamber":
        return _chamber(t)
    if profile == "step":
        before, after = rate("before"), rate("after")
        if max(before, after) <= 0:
            raise ParameterError(f"flow.after = {show(t['after'])} is out of range: one of flow.before and "
                                 "flow.after must be > 0 1/s")
        return names.call(flows.step, before, after, time("at"), time("rise", 0.0))
    if profile == "burst":
        base, peak = rate("base"), rate("peak")
        if max(base, peak) <= 0:
            raise ParameterError(f"flow.peak = {show(t['peak'])} is out of range: one of flow.base and flow.peak "
                                 "must be > 0 1/s")
        rise = time("rise") if "rise" in t else None
        return names.call(flows.burst, base, peak, time("start"), time("duration"), rise)
    times = quantity_list("flow.times", required(t, "times", "flow.", '["0 ms", "1 ms"]'), "time")
    rates = quantity_list("flow.rates", required(t, "rates", "flow.", '["100 1/s", "2300 1/s"]'), "rate")
    if len(times) != len(rates):
        raise ParameterError(f"flow.times has {len(times)} entries and flow.rates {len(rates)}: must be equal")
    if max(rates) <= 0:
        raise ParameterError(f"flow.rates = {show(t['rates'])} is out of range: the largest must be > 0 1/s")
    ref = quantity("flow.shear_rate", t["shear_rate"], "rate") if "shear_rate" in t else max(rates)
    return names.call(Flow, shear_rate_1_s=ref, times_s=times, rates_1_s=rates)


#: [flow.channel] keys per channel shape (tetherflow.channel).
CHANNEL_KEYS = {"parallel_plate": ("height", "width"), "capillary": ("radius",)}


def _chamber(t: dict) -> Flow:
    """``[flow] flow_rate = "10 uL/min"`` with ``[flow.channel]``: the wall shear rate of a flow chamber."""
    q_raw = required(t, "flow_rate", "flow.", '"10 uL/min"')
    if "channel" not in t:
        raise ParameterError("flow.channel is missing: a flow_rate needs the channel, e.g. [flow.channel] with "
                             'height = "100 um" and width = "2 mm" (parallel plate) or radius = "50 um" (capillary)')
    ch = table(t, "channel", "flow.")
    if "shape" in ch:
        shape = choice("flow.channel.shape", ch["shape"], tuple(CHANNEL_KEYS))
    else:
        plate = [k for k in CHANNEL_KEYS["parallel_plate"] if k in ch]
        if "radius" in ch and plate:
            raise ParameterError(f"flow.channel.radius is given with flow.channel.{plate[0]}: give height and width "
                                 "(a parallel plate) or radius (a capillary)")
        shape = "capillary" if "radius" in ch else "parallel_plate"
    check_keys(ch, ("shape",) + CHANNEL_KEYS[shape], "flow.channel.", f"in [flow.channel] for shape = {shape!r}")
    names = Names()
    kw = {}
    for k in CHANNEL_KEYS[shape]:
        raw = required(ch, k, "flow.channel.", '"100 um"')
        kw[f"{k}_m"] = quantity(f"flow.channel.{k}", raw, "length")
        names.add(f"flow.channel.{k}_m", f"flow.channel.{k}", raw)
    names.add("flow.flow_rate_m3_s", "flow.flow_rate", q_raw)
    channel = names.call(ParallelPlate if shape == "parallel_plate" else Capillary, **kw)
    return names.call(Flow.from_flow_rate, channel=channel,
                      flow_rate_m3_s=quantity("flow.flow_rate", q_raw, "flow_rate"))


def read_tether(t: dict):
    """``[tether]``: its kind and the kind's ``KEYS`` -> (tether, the names of its keys for later messages)."""
    kind = choice("tether.kind", t.get("kind", "stiff"), tuple(TETHER_KEYS))
    extra = TETHER_KEYS[kind]
    check_keys(t, ("kind", "length", "length_to") + tuple(extra), "tether.",
                f"in [tether] with kind = {kind!r}")
    names = Names()
    raw = required(t, "length", "tether.", '"3 um"')
    kw = {"length_m": quantity("tether.length", raw, "length")}
    names.add("tether.length_m", "tether.length", raw)
    if "length_to" in t:
        kw["length_to"] = choice("tether.length_to", t["length_to"], LENGTH_TO)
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


def read_forces(t: dict, preset: str):
    """``[forces]``: the switches (``SWITCHES``) and model choices over the preset's -> ForceModel."""
    check_keys(t, SWITCHES + tuple(_FORCE_MODELS), "forces.")
    kw = {}
    for s in SWITCHES:
        if s in t:
            kw[s] = boolean(f"forces.{s}", t[s])
    for k, choices in _FORCE_MODELS.items():
        if k in t:
            kw[k] = choice(f"forces.{k}", t[k], choices)
    return dataclasses.replace(FORCE_PRESETS[preset], **kw)


def read_numerics(t: dict, flow: Flow) -> Numerics:
    """``[numerics]`` -> Numerics."""
    check_keys(t, _NUMERICS_KEYS, "numerics.")
    kw = {}
    names = Names()
    if "steps_per_shear_time" in t:
        kw["steps_per_shear_time"] = integer("numerics.steps_per_shear_time", t["steps_per_shear_time"], ge=4,
                                              le=10**7)
    if "max_shear_times" in t and "max_time" in t:
        raise ParameterError("numerics.max_time and numerics.max_shear_times are both given: give one of them")
    if "max_shear_times" in t:
        kw["max_shear_times"] = number("numerics.max_shear_times", t["max_shear_times"])
    if "max_time" in t:
        kw["max_time_s"] = quantity("numerics.max_time", t["max_time"], "time")
        names.add("numerics.max_time_s", "numerics.max_time", t["max_time"])
    for k in ("max_steps", "max_l1_steps"):
        if k in t:
            kw[k] = integer(f"numerics.{k}", t[k], ge=1, le=10**15)
    if "history" in t:
        kw["history"] = choice("numerics.history", t["history"], HISTORY_METHODS)
    if "history_tol" in t:
        kw["history_tol"] = number("numerics.history_tol", t["history_tol"])
    if "rtol" in t:
        kw["rtol"] = number("numerics.rtol", t["rtol"])
    if "max_steps_per_shear_time" in t:
        kw["max_steps_per_shear_time"] = integer(
            "numerics.max_steps_per_shear_time", t["max_steps_per_shear_time"], ge=4, le=10**7
        )
    for k in ("extrapolate", "adaptive"):
        if k in t:
            kw[k] = boolean(f"numerics.{k}", t[k])
    if "scheme" in t:
        kw["scheme"] = choice("numerics.scheme", t["scheme"], SCHEMES)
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
            kw["stop_height_radii"] = number("numerics.stop_height (in cell radii)", v, ge=lo, le=hi)
    if "seed" in t:  # the seed of the thermal noise (forces.brownian)
        kw["seed"] = integer("numerics.seed", t["seed"], ge=0, le=2**63 - 1)
    return names.call(Numerics, **kw)
