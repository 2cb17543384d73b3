"""The base of every tether: its natural length, where it is measured, and how a tether kind describes itself.

A tether kind is one module of :mod:`tetherflow.tethers` holding

- a frozen dataclass (subclass of :class:`Tether`) with its parameters in SI, validated in ``__post_init__``;
- ``KEYS``: its scenario-file keys (:class:`Key`: TOML key, field, quantity kind, documentation, provenance tag),
  read by the scenario-file parser, ``tetherflow init``, ``tetherflow presets``, the sweep axes and the docs;
- ``CODE`` (an integer of :mod:`tetherflow._codes`) and :meth:`Tether.pack`: the parameter vector of its kernel;
- its constraint step, a compiled function the engine's one loop calls through :mod:`tetherflow.engine.step`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np

from .. import constants as C
from .._codes import N_TETHER_PARAMS
from ..units import as_si, friendly_keywords
from ..validation import check_choice, check_real

#: Where the natural length L is measured: anchor to the sphere "surface" (R0 = L + r, the default [inferred],
#: physics.md §1) or to its "centre" (R0 = L).
LENGTH_TO = ("surface", "centre")


class Key(NamedTuple):
    """One scenario-file key of a tether kind: TOML key, dataclass field, quantity kind (tetherflow.units), a
    one-line description, and the confidence tag of its default value (physics.md tags)."""

    toml: str
    field: str
    kind: str
    doc: str
    tag: str = "setting"


#: Keys every tether kind takes (besides ``kind``).
COMMON_KEYS = (
    Key("length", "length_m", "length", "natural length (required)", "user"),
)


def _kbt_of(temperature_k: float) -> float:
    return C.BOLTZMANN_J_K * check_real("tether.temperature", temperature_k, gt=0, unit="K")


def tether_keywords(cls):
    """Class decorator of a tether kind: its scenario-file keys as keyword aliases (``HelixPilus(length="3 um",
    temperature="37 degC")``), quantities only (:func:`tetherflow.units.friendly_keywords`); a ``temperature``
    becomes k_B T. Put it above ``@dataclass``."""
    aliases = {}
    for k in COMMON_KEYS + cls.KEYS:
        aliases[k.toml] = (k.field, k.kind, _kbt_of) if k.kind == "temperature" else (k.field, k.kind)
    return friendly_keywords(aliases, "tether.")(cls)


@dataclass(frozen=True)
class Tether:
    """Base class: a tether of natural length ``length_m`` (m) measured to ``length_to`` (see :data:`LENGTH_TO`)."""

    length_m: float
    length_to: str = "surface"

    kind: ClassVar[str] = "tether"
    CODE: ClassVar[int] = -1
    #: The kind's own scenario-file keys (besides length and length_to).
    KEYS: ClassVar[tuple] = ()
    #: One line for listings (tetherflow presets, the docs) and the kind's confidence tag.
    DOC: ClassVar[str] = ""
    TAG: ClassVar[str] = ""
    #: What the ``extension`` column of a trajectory holds for this kind.
    EXTENSION: ClassVar[str] = "0"

    def __post_init__(self):
        # the one unit rule (tetherflow.units): every SI-named field also takes a string with units or a pint
        # quantity; the kinds' own checks then see SI floats
        for k in COMMON_KEYS + self.KEYS:
            if k.kind != "temperature":
                object.__setattr__(self, k.field, as_si(f"tether.{k.field}", getattr(self, k.field), k.kind))
        lo, hi = C.LENGTH_RANGE_M
        object.__setattr__(self, "length_m", check_real("tether.length_m", self.length_m, ge=lo, le=hi, unit="m"))
        check_choice("tether.length_to", self.length_to, LENGTH_TO)

    def rest_distance_m(self, radius_m: float) -> float:
        """Anchor-to-centre distance at zero extension (physics.md §1)."""
        return self.length_m + (radius_m if self.length_to == "surface" else 0.0)

    def pack(self) -> np.ndarray:
        """The kernel's parameter vector (SI; its layout is the kind module's)."""
        return np.zeros(N_TETHER_PARAMS)

    def time_scales(self, drag_n_s_per_m: float) -> dict:
        """The tether's own time scales (s), given the sphere's Stokes drag coefficient 6 pi eta r (N s/m)."""
        return {}

    def to_dict(self) -> dict:
        return {"kind": self.kind, **dataclasses.asdict(self)}
