"""A scenario file as a whole: the top-level keys, the order in which the sections are read, and the
:class:`ScenarioFile` they become (the format: :mod:`tetherflow.scenario_file`).

The core sections are read by :mod:`tetherflow.files.core`, ``[bond]`` by
:func:`tetherflow.toml_values.bond_table` (or :func:`tetherflow.files.fitbond.file_bond` for ``file = ...``), and
every other table by the parser registered for it in :mod:`tetherflow.files.sections` (``[adhesion]``: its parser
is in :mod:`tetherflow.adhesion.file`, imported only when a file has that table).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..bonds import Bond
from ..engine import check_cost
from ..presets import DEFAULT_PRESET, FORCE_PRESETS
from ..scenario import VARIANTS, Scenario
from ..toml_values import Names, bond_table, check_keys, choice, one_line, quantity, read_text, string, table
from ..units import show
from ..validation import ParameterError
from . import sections as _sections
from .core import (
    CORE_SECTIONS,
    file_keys,
    read_cell,
    read_flow,
    read_fluid,
    read_forces,
    read_numerics,
    read_tether,
)
from .fitbond import file_bond

__all__ = ["ScenarioFile", "load", "loads", "other_kind", "parse"]

_TOP_KEYS = ("preset", "variant", "description", "gravity")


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
    #: Every registered section the file has (:mod:`tetherflow.files.sections`), as ((name, spec), ...).
    sections: tuple = ()

    def __post_init__(self):
        if self.adhesion is not None and not self.sections:  # (made from a result, not read from a file)
            object.__setattr__(self, "sections", (("adhesion", self.adhesion),))


def parse(d: dict, *, source: str = "", text: str = "", base_dir=None) -> ScenarioFile:
    """A decoded TOML document (a dict) -> :class:`ScenarioFile`; every error is a one-line ParameterError.

    ``base_dir`` is where relative paths in the file (``[bond] file = "fit.toml"``) are found: the scenario
    file's folder when read by :func:`load`, else the current folder.
    """
    try:
        return _parse(d, source, text, Path(base_dir) if base_dir is not None else Path("."))
    except ParameterError as e:
        raise ParameterError(one_line(str(e))) from None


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
        raise ParameterError(f"scenario = {show(d)} is not a table of keys")
    kind = other_kind(d)
    name = source or "the file"
    if kind == "sweep":
        raise ParameterError(f"{name} is a sweep file ([base] and [axes]), not a scenario file: run it with "
                             f"tetherflow sweep {name}")
    if kind == "fit":
        raise ParameterError(f"{name} is a fit file (written by tetherflow fit), not a scenario file: use it from a "
                             f"scenario file's [bond] table, file = \"{name}\"")
    check_keys(d, _TOP_KEYS + CORE_SECTIONS + _sections.names(), "")
    preset = choice("preset", d.get("preset", DEFAULT_PRESET), tuple(FORCE_PRESETS))
    variant = choice("variant", d.get("variant", "full"), VARIANTS)
    description = string("description", d.get("description", ""))
    specs = _sections_of(d)
    replaced = {core for name in specs for core, _ in _sections.section(name).replaces}
    fluid = read_fluid(table(d, "fluid"))
    cell, cell_names = read_cell(table(d, "cell"))
    flow = read_flow(table(d, "flow"))
    if "tether" not in replaced:
        tether, tether_names = read_tether(table(d, "tether"))
    forces = read_forces(table(d, "forces"), preset).variant(variant)
    numerics = read_numerics(table(d, "numerics"), flow)
    for sec_name, spec in specs.items():  # e.g. [adhesion]: the bonds are the tethers; the scenario's tether
        stand_in = _sections.section(sec_name).stand_in  # is a placeholder that the run does not use
        if stand_in is not None:
            tether, numerics, renamed = stand_in(cell, spec, flow)
            tether_names = Names()
            for internal, key in renamed.items():
                tether_names.add(internal, key)
    if d.get("bond") == {}:
        raise ParameterError('bond: the [bond] table is empty: give preset = "..." or kind = "..." (or leave the '
                             "table out for no bond)")
    bond_t = table(d, "bond")
    bond_file = ""
    if "file" in bond_t:
        (bond, bond_file), bond_preset, changes = file_bond(bond_t, base_dir), None, ()
    else:
        bond, bond_preset, changes = bond_table(bond_t)
    if bond is not None and tether.kind == "free":
        raise ParameterError('tether.kind = "free" holds nothing, so a [bond] has no force to carry: give a tether '
                             "kind (stiff, hookean, helix) or leave the [bond] table out")
    kw = {}
    names = Names()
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
            msg += f" (cell.radius = {show(table(d, 'cell').get('radius'))})"
        raise ParameterError(msg) from None
    check_cost(sc)
    return ScenarioFile(scenario=sc, bond=bond, bond_preset=bond_preset, bond_changes=changes, variant=variant,
                        description=description, source=source, text=text, bond_file=bond_file,
                        adhesion=specs.get("adhesion"), sections=tuple(specs.items()))


def _sections_of(d: dict) -> dict:
    """The registered sections (:mod:`tetherflow.files.sections`) that ``d`` has -> their specs, in the registry's
    order. The core tables a section replaces are refused beside it, not ignored."""
    out = {}
    for name in _sections.names():
        if name not in d:
            continue
        sec = _sections.section(name)
        for core, instead in sec.replaces:
            if core in d:
                raise ParameterError(f"{core}: a [{core}] table does not go with [{name}] ({sec.why}): give "
                                     f"{instead} instead")
        out[name] = sec.parse(table(d, name), name)
    return out


def loads(text: str, *, source: str = "<string>", base_dir=None) -> ScenarioFile:
    """Parse TOML text (see the module docstring for the format); relative paths are found in ``base_dir``
    (default: the current folder)."""
    if not isinstance(text, str):
        raise ParameterError(f"scenario text = {show(text)} is not a string")
    text = text.removeprefix("\ufeff")  # a UTF-8 byte-order mark (some editors write one) is not TOML, but harmless
    try:
        d = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ParameterError(one_line(f"{source}: not valid TOML: {e}")) from None
    except (ValueError, RecursionError) as e:  # e.g. absurdly deep nesting
        raise ParameterError(one_line(f"{source}: not valid TOML: {type(e).__name__}")) from None
    return parse(d, source=source, text=text, base_dir=base_dir)


def load(path) -> ScenarioFile:
    """Read and parse a scenario file; a missing or unreadable file is a ParameterError naming it."""
    p = Path(path)
    text = read_text(p, f"scenario = {str(p)!r}", "a scenario file")  # (a byte-order mark is accepted)
    return loads(text, source=p.name, base_dir=p.parent)
