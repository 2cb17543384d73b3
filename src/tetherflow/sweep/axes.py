"""Sweep axes: which scenario parameter a name means, and its values in SI (lists or ranges, with units).

Every axis has a name for people (:func:`axis_names`: ``shear_rate``, ``radius``, ``tether_length``,
``tether_kind``, ``variant``, ...): it is the name to use in a sweep file and in ``tetherflow.sweep(...)``, and the
name of the result's dimension, whose coordinate is in the display unit of :data:`DISPLAY_UNITS` (``radius`` in um,
``shear_rate`` in 1/s) with a ``units`` attribute. The parameter's path in :meth:`Scenario.to_dict`
(``cell.radius_m``, ``flow.shear_rate_1_s``) and the path without its unit suffix (``cell.radius``) are accepted
as well (sweep files of 0.1 keep working), and mean the same axis.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np

from .._util import plain as _plain
from ..bonds import Bond, bond_preset
from ..presets import FORCE_PRESETS
from ..scenario import VARIANTS, Cell, Flow, Fluid, ForceModel, Numerics
from ..tethers import TETHER_KINDS, Tether
from ..units import registry, to_si
from ..validation import ParameterError, check_choice, check_int
from .adhesion import adhesion_param
from .params import ADHESION_SUFFIXES, SUFFIXES, Param, field_type, short_name, unit_suffix

#: Display units of the result's coordinates, by quantity kind: (unit as written in files, factor from SI).
DISPLAY_UNITS = {
    "length": ("um", 1e6),
    "time": ("ms", 1e3),
    "rate": ("1/s", 1.0),
    "force": ("pN", 1e12),
    "stiffness": ("pN/um", 1e6),
    "velocity": ("um/s", 1e6),
    "energy": ("pN*nm", 1e21),
    "viscosity": ("mPa*s", 1e3),
    "density": ("kg/m^3", 1.0),
    "acceleration": ("m/s^2", 1.0),
    "temperature": ("K", 1.0),
    "dimensionless": ("1", 1.0),
}

#: Names for people where the bare field name would be ambiguous or unclear (the others: the field name without
#: its unit suffix, e.g. ``cell.radius_m`` -> ``radius``, ``forces.lift`` -> ``lift``).
_HUMAN = {
    "cell.density_kg_m3": "cell_density",
    "fluid.density_kg_m3": "fluid_density",
    "tether.kind": "tether_kind",
    "tether.length_m": "tether_length",
    "gravity_m_s2": "gravity",
    "fluid.temperature_k": "temperature",
}

# ---------------------------------------------------------------------------------------------------------------
# axes: which parameter, what values
# ---------------------------------------------------------------------------------------------------------------




@functools.lru_cache(maxsize=1)
def _registry() -> dict:
    """path -> Param of every sweepable scenario parameter (built from the dataclasses, so it cannot drift)."""
    reg = {}

    def add(section, fields):
        for f in fields:
            typ = field_type(f)
            if not typ:
                continue
            path = f"{section}.{f.name}" if section else f.name
            suf, kind, unit = unit_suffix(f.name) if typ == "float" else ("", None, "")
            if typ == "float" and not suf:
                kind, unit = "dimensionless", "1"
            reg[path] = Param(path, typ, kind, unit)

    for section, cls in (("cell", Cell), ("flow", Flow), ("fluid", Fluid), ("forces", ForceModel),
                         ("numerics", Numerics)):
        add(section, dataclasses.fields(cls))
    seen = {f.name for f in dataclasses.fields(Tether)}
    add("tether", dataclasses.fields(Tether))
    for cls in TETHER_KINDS.values():
        add("tether", [f for f in dataclasses.fields(cls) if f.name not in seen])
        seen |= {f.name for f in dataclasses.fields(cls)}
    reg["gravity_m_s2"] = Param("gravity_m_s2", "float", "acceleration", "m/s^2")
    # the temperature of thermal motion (forces.brownian): kelvin is not one of the unit suffixes of params.py
    reg["fluid.temperature_k"] = Param("fluid.temperature_k", "float", "temperature", "K")
    reg["variant"] = Param("variant", "str")
    reg["preset"] = Param("preset", "str")
    reg["tether.kind"] = Param("tether.kind", "str")
    reg["bond"] = Param("bond", "bond")
    return reg


@functools.lru_cache(maxsize=1)
def _human_names() -> dict:
    """path -> the name for people (unique: checked here)."""
    out = {}
    for path in _registry():
        out[path] = _HUMAN.get(path) or short_name(path).rsplit(".", 1)[-1]
    names = list(out.values())
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:  # a new field clashing with another's name: give one of them an entry in _HUMAN
        raise RuntimeError(f"sweep axis names clash: {dup}")
    return out


#: Display units of coordinates whose unit is not one of the kinds above (many-bond axes), by SI unit.
_DISPLAY_BY_UNIT = {"1/m^2": ("1/um^2", 1e-12), "1/m": ("1/um", 1e-6)}


def human_name(path: str) -> str:
    """The name for people of a parameter path (``flow.shear_rate_1_s`` -> ``shear_rate``; a many-bond axis keeps
    its path without the unit suffix, ``adhesion.ligands.density_1_m2`` -> ``adhesion.ligands.density``); ``path``
    itself when it is not a sweepable parameter (a registered worker's own axis)."""
    if path.startswith("adhesion.") and path not in _human_names():
        for suf in tuple(s for s, _ in ADHESION_SUFFIXES) + tuple(s for s, _, _ in SUFFIXES):
            if path.endswith(suf) and path.count(".") >= 2:
                return path[: -len(suf)]
        return path
    return _human_names().get(path, path)


def display_units(p) -> tuple[str, float]:
    """(unit, factor from SI) of an axis' coordinate (:data:`DISPLAY_UNITS`); ("", 1) for non-numeric axes."""
    if p.type != "float":
        return "", 1.0
    if p.kind is None:
        return _DISPLAY_BY_UNIT.get(p.units, (p.units, 1.0))
    return DISPLAY_UNITS.get(p.kind, (p.units, 1.0))


def axis_names() -> list[str]:
    """The names (for people) of every parameter that can be an axis."""
    return sorted(_human_names().values())


def axis_help() -> str:
    """The axis names with their units, for messages: ``radius (um), shear_rate (1/s), ..., variant``."""
    reg = _registry()
    items = []
    for path, name in sorted(_human_names().items(), key=lambda kv: kv[1]):
        unit = display_units(reg[path])[0]
        items.append(f"{name} ({unit})" if unit and unit != "1" else name)
    return ", ".join(items)


def carries_siunit_suffix(name: str) -> bool:
    """Whether an axis name ends in its SI unit (``cell.radius_m``, ``shear_rate_1_s``): then bare numbers are in
    SI, as for Python arguments so named; other names need strings with units (``"1.5 um"``)."""
    return bool(unit_suffix(str(name).strip())[0])


def resolve_axis(name) -> Param:
    """The parameter an axis name refers to (exact path, path without unit suffix, or unique bare field name)."""
    reg = _registry()
    if not isinstance(name, str) or not name.strip():
        raise ParameterError(f"axis {name!r} is not a parameter name (e.g. 'flow.shear_rate_1_s')")
    key = name.strip()
    if key.startswith("adhesion."):  # many-bond runs: the adhesion spec's parameters
        return adhesion_param(key)
    if key == "forces.variant":
        key = "variant"
    if key in reg:
        return reg[key]
    by_name = {v: k for k, v in _human_names().items()}
    if key in by_name:
        return reg[by_name[key]]
    if "." in key:
        cands = [p for p in reg if short_name(p) == key]
    else:
        cands = [p for p in reg if key in (p.rsplit(".", 1)[-1], short_name(p).rsplit(".", 1)[-1])]
    if len(cands) == 1:
        return reg[cands[0]]
    if len(cands) > 1:
        raise ParameterError(f"axis {name!r} is ambiguous: use one of: "
                             f"{', '.join(sorted(human_name(c) for c in cands))}")
    raise ParameterError(f"axis {name!r} is not a scenario parameter: use one of: {axis_help()}")


def _quantity(name: str, value, p: Param, bare_ok: bool = True) -> float:
    """A float in SI from a number or a string with units (a bare number only where ``bare_ok``, else refused)."""
    if (not bare_ok and p.units not in ("", "1") and isinstance(value, int | float | np.number)
            and not isinstance(value, bool) and value != 0):
        unit = display_units(p)[0]
        raise ParameterError(f"{name} = {value!r} has no unit: give a string with a unit, e.g. '{value!r} {unit}', "
                             f"or name the axis {p.path!r} for numbers in {p.units}")
    if p.kind is not None:
        return to_si(name, value, p.kind)
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise ParameterError(f"{name} = {value!r} is not a quantity: give a number in {p.units} or a string")
    if isinstance(value, str):
        try:
            v = float(registry().Quantity(value.strip()).to(p.units.replace(" ", "*")).magnitude)
        except Exception:
            raise ParameterError(f"{name} = {value!r} does not parse as a quantity in {p.units}") from None
    else:
        v = float(value)
    if not math.isfinite(v):
        raise ParameterError(f"{name} = {value!r} is not finite")
    return v


def _value(name: str, value, p: Param, bare_ok: bool = True):
    """One axis value, converted (SI float, int, bool, str or Bond) and type-checked."""
    if p.type == "float":
        if value is None:
            raise ParameterError(f"{name} = None is not a quantity")
        return _quantity(name, value, p, bare_ok)
    if p.type == "int":
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise ParameterError(f"{name} = {value!r} is not an integer")
        return int(value)
    if p.type == "bool":
        if not isinstance(value, bool | np.bool_):
            raise ParameterError(f"{name} = {value!r} is not one of: true, false")
        return bool(value)
    if p.type == "bond":
        if isinstance(value, Bond):
            return value
        if isinstance(value, str):
            return bond_preset(value)
        raise ParameterError(f"{name} = {value!r} is not a bond preset name or a Bond")
    if not isinstance(value, str):
        raise ParameterError(f"{name} = {value!r} is not a string")
    if p.path == "variant":
        check_choice(name, value, VARIANTS)
    elif p.path == "preset":
        check_choice(name, value, tuple(FORCE_PRESETS))
    elif p.path == "tether.kind":
        check_choice(name, value, tuple(TETHER_KINDS))
    return value


def _values(name: str, spec, p: Param, bare_ok: bool = True) -> list:
    """The list of an axis' values from a list or a range {start, stop, num[, log]} / {start, stop, step}."""
    if isinstance(spec, dict):
        if p.type != "float":
            raise ParameterError(f"axis {name!r}: a range needs a real-valued parameter; give a list")
        extra = set(spec) - {"start", "stop", "num", "step", "log"}
        if extra or "start" not in spec or "stop" not in spec or (("num" in spec) == ("step" in spec)):
            raise ParameterError(
                f"axis {name!r} = {spec!r} is not a range: give {{start, stop, num}} (optionally log = true) or "
                "{start, stop, step}"
            )
        a = _quantity(f"{name}.start", spec["start"], p, bare_ok)
        b = _quantity(f"{name}.stop", spec["stop"], p, bare_ok)
        log = spec.get("log", False)
        if not isinstance(log, bool):
            raise ParameterError(f"axis {name!r}: log = {log!r} is not one of: true, false")
        if "num" in spec:
            n = check_int(f"{name}.num", spec["num"], ge=1, le=10**7)
            if log:
                if not (a > 0 and b > 0):
                    raise ParameterError(f"axis {name!r}: a log range needs start > 0 and stop > 0")
                return np.geomspace(a, b, n).tolist()  # (Python floats; fast for 10^7 values)
            return np.linspace(a, b, n).tolist()
        if log:
            raise ParameterError(f"axis {name!r}: log = true needs num, not step")
        step = _quantity(f"{name}.step", spec["step"], p, bare_ok)
        if not step > 0 or b < a:
            raise ParameterError(f"axis {name!r}: a stepped range needs step > 0 and stop >= start")
        n = int(math.floor((b - a) / step * (1 + 1e-12) + 1e-9)) + 1
        if n > 10**7:
            raise ParameterError(f"axis {name!r}: the range has {n} values, more than 10^7")
        return [float(a + i * step) for i in range(n)]
    if isinstance(spec, str | bytes) or not hasattr(spec, "__iter__"):
        raise ParameterError(f"axis {name!r} = {spec!r} is not a list of values or a range")
    vals = list(np.asarray(spec).tolist()) if isinstance(spec, np.ndarray) else list(spec)
    if not vals:
        raise ParameterError(f"axis {name!r} has no values")
    return [_value(f"{name}[{i}]", v, p, bare_ok) for i, v in enumerate(vals)]


@dataclass(frozen=True)
class Axis:
    """One dimension of a sweep: the parameter it sets (``name``, its path, e.g. ``cell.radius_m``), its values
    (SI), and the dimension of the result (``dim``, the name for people, e.g. ``radius``) whose coordinate is in
    ``coord_units`` (``coord_scale`` times the SI value)."""

    name: str
    values: tuple
    type: str
    units: str = ""
    dim: str = ""
    coord_units: str = ""
    coord_scale: float = 1.0

    def __post_init__(self):
        if not self.dim:
            object.__setattr__(self, "dim", human_name(self.name))

    @property
    def coord(self) -> np.ndarray:
        """The coordinate values, in ``coord_units`` (bond axes: the bonds' names)."""
        if self.type == "bond":
            return np.array([b.name for b in self.values], dtype=str)
        if self.type == "str":
            return np.array(self.values, dtype=str)
        if self.type == "float":
            return np.array(self.values, dtype=np.float64) * self.coord_scale
        return np.array(self.values, dtype={"int": np.int64, "bool": bool}[self.type])

    def coord_attrs(self) -> dict:
        """Attributes of the coordinate: units (as written in files), the parameter it sets, the SI unit."""
        a = {"long_name": self.dim.replace("_", " "), "parameter": self.name}
        if self.coord_units and self.coord_units != "1":
            a["units"] = self.coord_units
        if self.units and self.units != "1":
            a["si_units"] = self.units
        return a

    def to_json(self):
        """The axis as the spec of a sweep records it (path-independent of the display names: values in SI)."""
        vals = [_plain(b.to_dict()) for b in self.values] if self.type == "bond" else list(self.values)
        return {"values": vals, "units": self.units, "type": self.type}


def make_axis(given_name: str, spec) -> Axis:
    """The :class:`Axis` of a name (any accepted form) and its values (a list or a range)."""
    p = resolve_axis(given_name)
    dim = human_name(p.path)
    vals = _values(dim, spec, p, bare_ok=carries_siunit_suffix(given_name) or p.units in ("", "1"))
    cu, scale = display_units(p)
    return Axis(p.path, tuple(vals), p.type, p.units, dim, cu, scale)


