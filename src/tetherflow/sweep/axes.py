"""Sweep axes: which scenario parameter a name means, and its values in SI (lists or ranges, with units)."""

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

#: Unit suffixes of field names -> (units.to_si kind or None, SI unit). Longest first.
_SUFFIXES = (
    ("_n_per_m", "stiffness", "N/m"),
    ("_kg_m3", "density", "kg/m^3"),
    ("_m_s2", "acceleration", "m/s^2"),
    ("_pa_s", "viscosity", "Pa s"),
    ("_m_s", "velocity", "m/s"),
    ("_1_s", "rate", "1/s"),
    ("_m", "length", "m"),
    ("_s", "time", "s"),
    ("_n", "force", "N"),
    ("_j", "energy", "J"),
)


# ---------------------------------------------------------------------------------------------------------------
# axes: which parameter, what values
# ---------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Param:
    """A sweepable scenario parameter: its path, value type ("float", "int", "bool", "str") and SI unit."""

    path: str
    type: str
    kind: str | None = None
    units: str = ""


def _field_type(f) -> str:
    t = str(f.type)
    for name in ("bool", "int", "str", "float"):
        if t == name or t == f"{name} | None":
            return name
    return ""  # tuples and the like: not sweepable


def _suffix(field: str):
    for suf, kind, unit in _SUFFIXES:
        if field.endswith(suf):
            return suf, kind, unit
    return "", None, ""


@functools.lru_cache(maxsize=1)
def _registry() -> dict:
    """path -> _Param of every sweepable scenario parameter (built from the dataclasses, so it cannot drift)."""
    reg = {}

    def add(section, fields):
        for f in fields:
            typ = _field_type(f)
            if not typ:
                continue
            path = f"{section}.{f.name}" if section else f.name
            suf, kind, unit = _suffix(f.name) if typ == "float" else ("", None, "")
            if typ == "float" and not suf:
                kind, unit = "dimensionless", "1"
            reg[path] = _Param(path, typ, kind, unit)

    for section, cls in (("cell", Cell), ("flow", Flow), ("fluid", Fluid), ("forces", ForceModel),
                         ("numerics", Numerics)):
        add(section, dataclasses.fields(cls))
    seen = {f.name for f in dataclasses.fields(Tether)}
    add("tether", dataclasses.fields(Tether))
    for cls in TETHER_KINDS.values():
        add("tether", [f for f in dataclasses.fields(cls) if f.name not in seen])
        seen |= {f.name for f in dataclasses.fields(cls)}
    reg["gravity_m_s2"] = _Param("gravity_m_s2", "float", "acceleration", "m/s^2")
    reg["variant"] = _Param("variant", "str")
    reg["preset"] = _Param("preset", "str")
    reg["tether.kind"] = _Param("tether.kind", "str")
    reg["bond"] = _Param("bond", "bond")
    return reg


def axis_names() -> list[str]:
    """The canonical names of every parameter that can be an axis."""
    return sorted(_registry())


def _short(path: str) -> str:
    """A path without its unit suffix: flow.shear_rate_1_s -> flow.shear_rate."""
    suf = _suffix(path)[0]
    return path[: -len(suf)] if suf else path


def _resolve(name) -> _Param:
    """The parameter an axis name refers to (exact path, path without unit suffix, or unique bare field name)."""
    reg = _registry()
    if not isinstance(name, str) or not name.strip():
        raise ParameterError(f"axis {name!r} is not a parameter name (e.g. 'flow.shear_rate_1_s')")
    key = name.strip()
    if key.startswith("adhesion."):  # many-bond runs: the adhesion spec's parameters
        from .adhesion import adhesion_param

        return adhesion_param(key)
    if key == "forces.variant":
        key = "variant"
    if key in reg:
        return reg[key]
    if "." in key:
        cands = [p for p in reg if _short(p) == key]
    else:
        cands = [p for p in reg if key in (p.rsplit(".", 1)[-1], _short(p).rsplit(".", 1)[-1])]
    if len(cands) == 1:
        return reg[cands[0]]
    if len(cands) > 1:
        raise ParameterError(f"axis {name!r} is ambiguous: use one of: {', '.join(sorted(cands))}")
    raise ParameterError(f"axis {name!r} is not a scenario parameter: use one of: {', '.join(axis_names())}")


def _quantity(name: str, value, p: _Param) -> float:
    """A float in SI from a number or a string with units."""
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


def _value(name: str, value, p: _Param):
    """One axis value, converted (SI float, int, bool, str or Bond) and type-checked."""
    if p.type == "float":
        if value is None:
            raise ParameterError(f"{name} = None is not a quantity")
        return _quantity(name, value, p)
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


def _values(name: str, spec, p: _Param) -> list:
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
        a = _quantity(f"{name}.start", spec["start"], p)
        b = _quantity(f"{name}.stop", spec["stop"], p)
        log = spec.get("log", False)
        if not isinstance(log, bool):
            raise ParameterError(f"axis {name!r}: log = {log!r} is not one of: true, false")
        if "num" in spec:
            n = check_int(f"{name}.num", spec["num"], ge=1, le=10**7)
            if log:
                if not (a > 0 and b > 0):
                    raise ParameterError(f"axis {name!r}: a log range needs start > 0 and stop > 0")
                return [float(x) for x in np.geomspace(a, b, n)]
            return [float(x) for x in np.linspace(a, b, n)]
        if log:
            raise ParameterError(f"axis {name!r}: log = true needs num, not step")
        step = _quantity(f"{name}.step", spec["step"], p)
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
    return [_value(f"{name}[{i}]", v, p) for i, v in enumerate(vals)]


@dataclass(frozen=True)
class Axis:
    """One dimension of a sweep: the parameter it sets (its name, also the dimension's) and its values (SI)."""

    name: str
    values: tuple
    type: str
    units: str = ""

    @property
    def coord(self) -> np.ndarray:
        """The coordinate values (bond axes: the bonds' names)."""
        if self.type == "bond":
            return np.array([b.name for b in self.values], dtype=str)
        if self.type == "str":
            return np.array(self.values, dtype=str)
        return np.array(self.values, dtype={"float": np.float64, "int": np.int64, "bool": bool}[self.type])

    def to_json(self):
        vals = [_plain(b.to_dict()) for b in self.values] if self.type == "bond" else list(self.values)
        return {"values": vals, "units": self.units, "type": self.type}


