"""The one typed reader of TOML values: what every tetherflow file (scenario, ``[adhesion]``, sweep, fit) is made of.

Each reader takes the key as the file names it (a dotted path, ``cell.radius``), the raw value from
:mod:`tomllib` and what is allowed, and returns the value in SI (quantities, through :func:`tetherflow.units.to_si`)
or as given (choices, booleans, integers, strings), or raises :class:`~tetherflow.validation.ParameterError` with
one line naming the key, the value given and what is allowed. :func:`check_keys` refuses unknown keys with the list
of allowed ones and the closest match, and :class:`Names` renames the model's parameter names (``cell.radius_m``)
in a constructor's message to the file's keys.

The ``[bond]`` table is read here too (:func:`bond_table`): its kind comes from the bond registry
(:data:`tetherflow.bonds.BOND_CLASSES`, or a preset of :data:`tetherflow.bonds.BOND_PRESETS`) and its keys from
the kind (``KEYS``, plus :data:`tetherflow.bonds.BOND_COMMON_KEYS`), so one parser serves the scenario file's
``[bond]``, ``adhesion.kinetics.bond``, fit files and the fit command's bond tables.

This module only reads values; which keys a table has and what they become is said by the file readers:
:mod:`tetherflow.files` (scenario files), :mod:`tetherflow.adhesion.file`, :mod:`tetherflow.sweep.file` and
:mod:`tetherflow.files.fitbond`.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import tomllib

from ._io import read_input
from .bonds import BOND_CLASSES, BOND_COMMON_KEYS, BOND_PRESETS, Bond, thermal_energy_j
from .units import example_unit, quick_si, registry, screen_quantity, show, to_si
from .validation import ParameterError, check_int, check_real

__all__ = ["Names", "boolean", "bond_table", "bounds_text", "check_keys", "choice", "extra_quantity", "integer",
           "key_name", "number", "one_line", "quantity", "quantity_list", "read_text", "read_toml", "required",
           "string", "table"]

# ---------------------------------------------------------------------------------------------------------------
# one-line messages
# ---------------------------------------------------------------------------------------------------------------


def key_name(name) -> str:
    """A TOML key as written in messages: bare when it is a plain identifier, else quoted (never multi-line)."""
    return name if isinstance(name, str) and re.fullmatch(r"[A-Za-z0-9_-]+", name) else show(name, 40)


def one_line(msg: str) -> str:
    """``msg`` with every run of white space (newlines included) made one space."""
    return " ".join(str(msg).split())


def bounds_text(b: dict) -> str:
    """``{"ge": 4, "le": 10}`` -> ``": must be >= 4 and <= 10"`` (empty without bounds)."""
    parts = [f"{op} {b[k]:g}" for k, op in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")) if
             b.get(k) is not None]
    return (": must be " + " and ".join(parts)) if parts else ""


# ---------------------------------------------------------------------------------------------------------------
# typed values
# ---------------------------------------------------------------------------------------------------------------


def quantity(key: str, value, kind: str, *, example: bool = True) -> float:
    """A TOML value with units -> float in SI (``"1.5 um"`` -> 1.5e-6); ``key`` names it in errors.

    ``kind`` is a :data:`tetherflow.units.SI_UNITS` kind, or ``"velocity"``. A bare number is accepted only for 0
    (zero has no unit); anything else must carry its unit, so a radius of ``1.5`` is never read as 1.5 m.
    ``example`` ends the messages about a missing unit with one (``e.g. '1.5 um'``); the ``[adhesion]`` reader's
    messages have none.
    """
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        tail = f", e.g. '1.5 {example_unit(kind)}'" if example else ""
        raise ParameterError(f"{key} = {show(value)} is not a quantity: write it as a string with a {kind} unit{tail}")
    if not isinstance(value, str):
        if value == 0:
            return 0.0
        if not example:
            raise ParameterError(f"{key} = {show(value)} has no unit: write it as a string with a {kind} unit")
        try:
            shown = repr(value) if math.isfinite(value) and abs(value) < 1e300 else "1.5"
        except OverflowError:  # an integer too large for a float
            shown = "1.5"
        raise ParameterError(f"{key} = {show(value)} has no unit: write it as a string with a {kind} unit, "
                             f"e.g. '{shown} {example_unit(kind)}'")
    try:
        return to_si(key, value, kind)
    except ParameterError:
        raise
    except Exception:  # pint may fail in ways to_si does not expect (overflow, odd tokens)
        raise ParameterError(f"{key} = {show(value)} does not parse as a quantity (e.g. '1.5 "
                             f"{example_unit(kind)}')") from None


#: Units of the quantity kinds that :mod:`tetherflow.units` does not know: kind -> (SI unit, example unit).
EXTRA_UNITS = {"area_density": ("1/m^2", "1/um^2"), "area_rate": ("m^2/s", "um^2/s"),
               "inverse_length": ("1/m", "1/nm")}


def extra_quantity(key: str, value, kind: str) -> float:
    """A value with units of a kind of :data:`EXTRA_UNITS` (``"750 1/um^2"``) -> float in SI, with pint."""
    si, ex = EXTRA_UNITS[kind]
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise ParameterError(f"{key} = {show(value)} is not a quantity: write it with a unit, e.g. '1.5 {ex}'")
    if not isinstance(value, str):
        if value == 0:
            return 0.0
        raise ParameterError(f"{key} = {show(value)} has no unit: write it with a unit, e.g. '{value!r} {ex}'")
    try:
        screen_quantity(key, value, "dimensionless")
    except ParameterError as e:
        raise ParameterError(str(e).replace("(e.g. '1.5 ')", f"(e.g. '1.5 {ex}')")) from None
    try:
        v = quick_si(value, si)
        v = float(registry().Quantity(value.strip()).to(si).magnitude) if v is None else v
    except Exception:
        raise ParameterError(f"{key} = {show(value)} does not parse as a quantity in {si} (e.g. '1.5 {ex}')") from None
    if not math.isfinite(v):
        raise ParameterError(f"{key} = {show(value)} is not finite")
    return v


def number(key: str, value, *, checked: bool = True, **bounds) -> float:
    """A plain (unitless) TOML number, finite and in ``bounds`` (gt, ge, lt, le). ``checked=False`` leaves
    finiteness and range to the model's constructor (as the ``[adhesion]`` reader does)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError(f"{key} = {show(value)} is not a number{bounds_text(bounds)}")
    try:
        v = float(value)
    except OverflowError:
        raise ParameterError(f"{key} = {show(value)} is out of range{bounds_text(bounds)}") from None
    return check_real(key, v, **bounds) if checked else v


def integer(key: str, value, ge=None, le=None, *, whole_floats: bool = True) -> int:
    """A TOML integer in [ge, le]; a float with an integer value (``4.0``) is one unless ``whole_floats`` is
    false."""
    if isinstance(value, bool) or not isinstance(value, int | float) or (
            isinstance(value, float) and not (whole_floats and math.isfinite(value) and value.is_integer())):
        raise ParameterError(f"{key} = {show(value)} is not an integer{bounds_text({'ge': ge, 'le': le})}")
    return check_int(key, int(value), ge=ge, le=le)


def choice(key: str, value, choices) -> str:
    """One of the strings ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise ParameterError(f"{key} = {show(value)} is not one of: {', '.join(map(str, choices))}")
    return value


def boolean(key: str, value) -> bool:
    """``true`` or ``false``."""
    if not isinstance(value, bool):
        raise ParameterError(f"{key} = {show(value)} is not one of: true, false")
    return value


def string(key: str, value, max_len: int = 2000) -> str:
    """A string of at most ``max_len`` characters (a name, a description, a path)."""
    if not isinstance(value, str):
        raise ParameterError(f"{key} = {show(value)} is not a string")
    if len(value) > max_len:
        raise ParameterError(f"{key} is {len(value)} characters long: must be at most {max_len}")
    return value


def quantity_list(key: str, value, kind: str) -> tuple:
    """A non-empty list of quantities (``["0 ms", "2 ms"]``) -> tuple of floats in SI."""
    if not isinstance(value, list):
        raise ParameterError(f"{key} = {show(value)} is not a list: write e.g. {key.split('.')[-1]} = "
                             f"[\"0 {example_unit(kind)}\", \"1 {example_unit(kind)}\"]")
    if not value:
        raise ParameterError(f"{key} = [] is empty: give at least one value")
    return tuple(quantity(f"{key}[{i}]", v, kind) for i, v in enumerate(value))


# ---------------------------------------------------------------------------------------------------------------
# tables and keys
# ---------------------------------------------------------------------------------------------------------------


def table(d: dict, name: str, where: str = "") -> dict:
    """``d[name]`` as a table (``{}`` when absent); ``where`` is the path of ``d`` with its dot (``"flow."``)."""
    v = d.get(name, {})
    if not isinstance(v, dict):
        raise ParameterError(f"{where}{name} = {show(v)} is not a table: write it as a [{where}{name}] section")
    return v


def check_keys(t: dict, allowed, where: str, what: str | None = None, *, quote: bool = True):
    """Unknown keys are errors that list what is allowed (and the closest match).

    ``where`` is the table's path with its dot (``"cell."``; ``""`` at the top level); ``what`` replaces the
    place named in the message (default ``in [cell]``). ``quote`` writes an unusual key quoted (:func:`key_name`);
    the ``[adhesion]`` reader writes keys as given.
    """
    allowed = list(allowed)
    for k in t:
        if k not in allowed:
            hint = difflib.get_close_matches(k, allowed, n=1) if isinstance(k, str) else []
            dym = f" (did you mean {hint[0]}?)" if hint else ""
            place = what or (f"in [{where.rstrip('.')}]" if where else "at the top level")
            raise ParameterError(f"{where}{key_name(k) if quote else k} is not a known key: allowed {place} are "
                                 f"{', '.join(allowed)}{dym}")


def required(t: dict, key: str, where: str, example: str):
    """``t[key]``, which must be given (``example`` shows a value in the message)."""
    if key not in t:
        raise ParameterError(f"{where}{key} is missing: it is required (e.g. {key} = {example} in [{where[:-1]}])")
    return t[key]


def read_text(path, where: str, what: str, *, byte: bool = True) -> str:
    """A text file (UTF-8, a byte-order mark accepted) -> str; a missing, unreadable or non-UTF-8 file is a one-line
    ParameterError that starts with ``where`` (``scenario = 'x.toml'``). ``byte`` names the first byte that is not
    UTF-8."""
    raw = read_input(path, where, what)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        tail = f" (byte {e.start}): TOML files are UTF-8" if byte else ""
        raise ParameterError(f"{where} is not UTF-8 text{tail}") from None


def read_toml(path, where: str, what: str, *, byte: bool = False) -> dict:
    """A TOML file -> dict (:func:`read_text`); invalid TOML is a one-line ParameterError that starts with
    ``where`` (``sweep file 'x.toml'``)."""
    text = read_text(path, where, what, byte=byte)
    try:
        return tomllib.loads(text)
    except (tomllib.TOMLDecodeError, ValueError, RecursionError) as e:
        raise ParameterError(one_line(f"{where} is not valid TOML: {e}")) from None


# ---------------------------------------------------------------------------------------------------------------
# errors raised by the model's constructors, renamed to the file's keys
# ---------------------------------------------------------------------------------------------------------------


class Names:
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
                if m and m.group(1) in (raw, repr(raw), show(raw)):
                    msg = f"{key} = {show(raw)} {m.group(2)} {m.group(3)}"
                elif m:
                    msg = f"{key} = {show(raw)} (= {m.group(1)}) {m.group(2)} {m.group(3)}"
                else:
                    msg = f"{key} = {show(raw)}: {rest}"
        for internal in sorted(self.names, key=len, reverse=True):
            msg = re.sub(rf"(?<![\w.]){re.escape(internal)}(?!\w)", self.names[internal][0], msg)
        return msg

    def call(self, fn, *args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except ParameterError as e:
            raise ParameterError(self.rewrite(str(e))) from None


# ---------------------------------------------------------------------------------------------------------------
# the [bond] table
# ---------------------------------------------------------------------------------------------------------------


def _vector_or_matrix(key: str, value, qkind: str, matrix: bool):
    def one(k, v):
        if qkind == "sign":
            x = number(k, v)
            if x not in (1.0, -1.0):
                raise ParameterError(f"{k} = {show(v)} is out of range: must be +1 (force speeds) or -1 "
                                     "(force slows)")
            return x
        return quantity(k, v, qkind)

    if not isinstance(value, list) or not value:
        shape = "a list of lists (one row per bound state)" if matrix else "a non-empty list (one per bound state)"
        raise ParameterError(f"{key} = {show(value)} is not {shape}")
    if not matrix:
        return tuple(one(f"{key}[{i}]", v) for i, v in enumerate(value))
    rows = []
    for i, row in enumerate(value):
        if not isinstance(row, list):
            raise ParameterError(f"{key}[{i}] = {show(row)} is not a list: {key} is one row per bound state")
        rows.append(tuple(one(f"{key}[{i}][{j}]", v) for j, v in enumerate(row)))
    return tuple(rows)


def _initial(key: str, value):
    if isinstance(value, str):
        if len(value) > 40:
            raise ParameterError(f"{key} = {show(value)} is not a start distribution")
        return value
    if not isinstance(value, list) or not value:
        raise ParameterError(f"{key} = {show(value)} is not a start distribution: give \"state1\", \"state2\", "
                             "\"equilibrium\" or probabilities such as [0.9, 0.1]")
    return tuple(number(f"{key}[{i}]", v, ge=0, le=1) for i, v in enumerate(value))


def bond_table(t: dict) -> tuple[Bond | None, str | None, tuple]:
    """A ``[bond]`` table -> (bond, preset name or None, changed keys); ``{}`` -> (None, None, ()).

    Either ``preset = "..."`` with optional changes of its parameters, or ``kind = "..."`` (a registered bond kind)
    with all its parameters and an optional ``name``; the keys are the kind's ``KEYS`` and ``kbt`` or
    ``temperature``. Messages name the keys as ``bond.<key>`` (a caller reading the table under another name
    renames them).
    """
    if not t:
        return None, None, ()
    if "preset" in t and "kind" in t:
        raise ParameterError("bond.preset and bond.kind are both given: give a preset (with optional changes) or "
                             "a kind with all its parameters")
    if "preset" in t:
        preset = choice("bond.preset", t["preset"], tuple(BOND_PRESETS))
        base = BOND_PRESETS[preset]()
        kind = base.kind
    else:
        preset = None
        base = None
        kind = choice("bond.kind", required(t, "kind", "bond.", '"bell"'), tuple(BOND_CLASSES))
    cls = BOND_CLASSES[kind]
    kind_keys = cls.KEYS
    keys = {**kind_keys, **BOND_COMMON_KEYS}
    head = ("preset",) if preset else ("kind", "name")
    check_keys(t, head + tuple(keys), "bond.", f"in [bond] for a {kind} bond")
    if "kbt" in t and "temperature" in t:
        raise ParameterError("bond.temperature and bond.kbt are both given: give one of them")
    names = Names()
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
    needed = [k for k, (fld, _) in kind_keys.items()
              if cls.__dataclass_fields__[fld].default is dataclasses.MISSING]
    missing = [k for k in needed if kind_keys[k][0] not in kw]
    if missing:
        raise ParameterError(f"bond.{missing[0]} is missing: a {kind} bond needs {', '.join(needed)}")
    kw["name"] = string("bond.name", t["name"], 80) if "name" in t else kind
    if not kw["name"]:
        raise ParameterError("bond.name = '' is empty: give a name or leave it out")
    return names.call(cls, provenance="user", **kw), None, tuple(changed)
