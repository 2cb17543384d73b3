"""The registry of a scenario file's sections beyond the core ones (``[adhesion]``; a new one is registered the same
way), so that the scenario reader never imports the packages that parse them.

A :class:`Section` says what its table becomes (``parse``), which core tables it replaces (refused beside it, with
what to give instead) and, when it replaces ``[tether]``, the placeholder tether and numerics of the file's
scenario (``stand_in``). A package registers its section with :func:`register_section` when it is imported;
:data:`KNOWN` names the module that registers each section shipped with tetherflow, so that :func:`section` can
import it on first use (a file without ``[adhesion]`` never imports :mod:`tetherflow.adhesion`).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["KNOWN", "Section", "names", "register_section", "section"]


@dataclass(frozen=True)
class Section:
    """One optional table of a scenario file and its parser.

    ``parse(table, where)`` -> the section's spec (raising one-line ParameterErrors that name ``where.<key>``);
    ``replaces`` is ``((core table, what to give instead), ...)``, refused beside it because ``why``;
    ``stand_in(cell, spec, flow)`` -> (tether, numerics, {internal name: file key}) of the file's scenario, and is
    needed when the section replaces ``[tether]``.
    """

    name: str
    parse: Callable
    replaces: tuple = ()
    why: str = ""
    stand_in: Callable | None = None

    def __post_init__(self):
        if any(core == "tether" for core, _ in self.replaces) and self.stand_in is None:
            raise TypeError(f"section [{self.name}] replaces [tether]: it needs a stand_in")


#: Sections shipped with tetherflow: table name -> the module that registers its :class:`Section` when imported.
KNOWN = {"adhesion": "tetherflow.adhesion.file"}

_REGISTRY: dict[str, Section] = {}


def register_section(s: Section) -> Section:
    """Make ``[s.name]`` a section of scenario files (a name already registered is replaced)."""
    if not isinstance(s, Section):
        raise TypeError(f"section = {s!r} is not a Section")
    _REGISTRY[s.name] = s
    return s


def names() -> tuple[str, ...]:
    """The table names of the registered and known sections (nothing is imported)."""
    return tuple(dict.fromkeys((*KNOWN, *_REGISTRY)))


def section(name: str) -> Section:
    """The :class:`Section` of ``[name]``, importing the module that registers it on first use."""
    if name not in _REGISTRY and name in KNOWN:
        importlib.import_module(KNOWN[name])
    return _REGISTRY[name]
