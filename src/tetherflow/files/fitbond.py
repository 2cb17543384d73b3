"""``[bond] file = "fit.toml"``: the bond of a fit file (written by ``tetherflow fit ... -o fit.toml``), read with the
scenario file's rules for ``[bond]`` (:func:`tetherflow.toml_values.bond_table`).

:func:`read_fit_bond` is the one reader of fit files: scenario files, sweep files, the fitted presets of
:mod:`tetherflow.datasets` and :func:`tetherflow.inference.fitfile.load_fit_bond` call it.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from ..toml_values import bond_table, one_line, read_toml, string
from ..validation import ParameterError

__all__ = ["file_bond", "read_fit_bond"]


def file_bond(t: dict, base_dir: Path):
    """``[bond] file = "fit.toml"``: the bond of a fit file (tetherflow.inference), path relative to base_dir."""
    extra = sorted(set(t) - {"file"})
    if extra:
        raise ParameterError(f"bond.file is given with bond.{extra[0]}: a [bond] that names a fit file takes no "
                             "other keys (edit the fit file, or give kind/preset and the parameters instead)")
    name = string("bond.file", t["file"])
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
    d = read_toml(p, where, "a fit file")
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
        bond, _, _ = bond_table(table)
    except ParameterError as e:
        raise ParameterError(one_line(f"{where}: {e}")) from None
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
