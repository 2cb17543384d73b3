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
writes and reads its result. It is the public face of the reader, which lives by concern in :mod:`tetherflow.files`
(the file, its core sections, the registry of other sections such as ``[adhesion]``, fit-file bonds, the example)
and reads every value with :mod:`tetherflow.toml_values`.
"""

from __future__ import annotations

from .bonds import BOND_COMMON_KEYS, BOND_KEYS
from .files.core import CHANNEL_KEYS, FLOW_PROFILES, TETHER_KEYS, file_keys, rename_keys
from .files.fitbond import read_fit_bond
from .files.scenario import ScenarioFile, load, loads, other_kind, parse
from .files.template import EXAMPLE_FLOWS, EXAMPLE_TETHERS, example_text, write_example
from .toml_values import bond_table as _bond  # noqa: F401  (the [bond] parser under its old name)
from .toml_values import one_line as _one_line  # noqa: F401
from .toml_values import quantity
from .units import MAX_QUANTITY_CHARS  # noqa: F401  (re-exported: the limit on quantity strings)
from .validation import ParameterError  # noqa: F401  (what every reader raises)

__all__ = ["BOND_COMMON_KEYS", "BOND_KEYS", "CHANNEL_KEYS", "EXAMPLE_FLOWS", "EXAMPLE_TETHERS", "FLOW_PROFILES",
           "TETHER_KEYS", "ScenarioFile", "example_text", "file_keys", "load", "loads", "other_kind", "parse",
           "quantity", "read_fit_bond", "rename_keys", "write_example"]
