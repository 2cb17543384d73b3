"""Sweeps of many-bond runs (:mod:`tetherflow.adhesion`): a base scenario with an adhesion spec, axes over its
parameters, and the run's summary quantities per point (a state diagram of outcome classes, in the spirit of
Chang, Tees & Hammer 2000, comes out of a sweep over shear rate and a bond parameter).

Axis names (besides the scenario's own, e.g. ``flow.shear_rate``):

- ``adhesion.<section>.<field>``: a field of the spec, with or without its unit suffix, e.g.
  ``adhesion.ligands.density`` (1/m^2; "750 1/um^2"), ``adhesion.kinetics.on_rate`` (1/s),
  ``adhesion.linker.stiffness`` (N/m), ``adhesion.receptors.count``, ``adhesion.motion``, ``adhesion.brownian``
  (the cell's thermal motion on or off);
- ``adhesion.kinetics.bond``: bond preset names (their k_BT is set to the base bond's, the run's temperature);
- ``adhesion.kinetics.bond.<field>``: a field of the base bond, e.g. ``adhesion.kinetics.bond.k0`` (1/s),
  ``adhesion.kinetics.bond.x_b`` (m);
- ``adhesion.seed``: the run's seed (replicates). Without it every point runs with the sweep's ``seed``: common
  random numbers, so that neighbouring points differ by their parameters, not their noise.

On a ``continuum`` wall the on-rate is per receptor (the file's area rate times the density, fixed when the file
is read), so an ``adhesion.ligands.density`` axis there scales the on-rate by density / base density (the
binding rate of a receptor is proportional to the ligands below it); a zero density forms no bond on any wall.

The scenario's tether, bond and numerics are not used by a many-bond run, so axes over them are refused.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np

from .._util import plain
from ..validation import ParameterError, check_choice, check_int
from .params import ADHESION_SUFFIXES, Param, field_type, short_name, unit_suffix
from .points import point_scenario

#: Axis names that are not fields of a spec section.
_SEED = "adhesion.seed"
_BOND = "adhesion.kinetics.bond"


def _sections() -> dict:
    from ..adhesion import spec as S

    return {"receptors": S.Receptors, "ligands": S.Ligands, "linker": S.Linker, "kinetics": S.Kinetics,
            "repulsion": S.Repulsion, "start": S.Start, "numerics": S.AdhesionNumerics, "outcomes": S.Outcomes}


def _float_param(path: str, field: str) -> Param:
    for suf, unit in ADHESION_SUFFIXES:
        if field.endswith(suf):
            return Param(path, "float", None, unit)
    suf, kind, unit = unit_suffix(field)
    if not suf:
        return Param(path, "float", "dimensionless", "1")
    return Param(path, "float", kind, unit)


def _match(fields: list[str], name: str, where: str) -> str:
    """A field by its name or its name without the unit suffix."""
    if name in fields:
        return name

    def short(f):
        for suf, _ in ADHESION_SUFFIXES:
            if f.endswith(suf):
                return f[: -len(suf)]
        suf = unit_suffix(f)[0]
        return f[: -len(suf)] if suf else f

    cands = [f for f in fields if short(f) == name]
    if len(cands) == 1:
        return cands[0]
    head = where.rsplit(".", 1)[0]
    raise ParameterError(f"axis {where!r} is not a parameter of the adhesion spec: use one of: "
                         f"{', '.join(head + '.' + f for f in fields)}")


def _bond_fields() -> dict:
    from ..bonds import BOND_CLASSES

    out = {}
    for cls in BOND_CLASSES.values():
        for f in dataclasses.fields(cls):
            if field_type(f) == "float":
                out[f.name] = f
    return out


def adhesion_param(name: str) -> Param:
    """The parameter an ``adhesion.*`` axis name means (see the module docstring)."""
    parts = name.split(".")
    if name == _SEED:
        return Param(_SEED, "int")
    if name == "adhesion.motion":
        return Param(name, "str")
    if name == "adhesion.brownian":  # thermal motion of the cell on or off (issue 22; adhesion.thermal)
        return Param(name, "bool")
    if name == _BOND:
        return Param(_BOND, "bond")
    secs = _sections()
    if len(parts) == 4 and name.startswith(_BOND + "."):
        fields = _bond_fields()
        f = _match(sorted(fields), parts[3], name)
        return _float_param(f"{_BOND}.{f}", f)
    if len(parts) != 3 or parts[1] not in secs:
        raise ParameterError(f"axis {name!r} is not a parameter of the adhesion spec: use adhesion.<section>.<field> "
                             f"with a section of {', '.join(secs)} (e.g. adhesion.ligands.density), "
                             f"{_BOND}[.<field>], adhesion.motion, adhesion.brownian or {_SEED}")
    fields = {f.name: f for f in dataclasses.fields(secs[parts[1]]) if field_type(f)}
    if parts[1] == "kinetics":
        fields.pop("bond", None)
    f = _match(sorted(fields), parts[2], name)
    typ = field_type(fields[f])
    path = f"adhesion.{parts[1]}.{f}"
    return _float_param(path, f) if typ == "float" else Param(path, typ)


# ---------------------------------------------------------------------------------------------------------------
# what is kept per point
# ---------------------------------------------------------------------------------------------------------------


def quantities() -> dict:
    """The sweep quantities of a many-bond point: the run's summary (:data:`tetherflow.adhesion.SUMMARY_QUANTITIES`)
    as name -> (dtype kind, units, description, needs a single-tether bond)."""
    from ..adhesion import SUMMARY_QUANTITIES

    return {q: ("U" if q == "outcome" else "f", u, d, False) for q, (u, d) in SUMMARY_QUANTITIES.items()}


def check_plan(axes, keep, adhesion):
    """Refuse what a many-bond sweep cannot do (axes over what it does not use, single-tether quantities) and what a
    single-tether sweep cannot (adhesion axes and quantities); returns the kept quantities (default: all of the
    summary)."""
    adh_q = quantities()
    names = [a.name for a in axes]
    if adhesion is None:
        bad = [n for n in names if n.startswith("adhesion.")]
        if bad:
            raise ParameterError(f"axis {bad[0]!r} needs a base scenario with an [adhesion] table")
        bad = [q for q in (keep or ()) if q in adh_q]
        if bad:
            raise ParameterError(f"keep = {bad[0]!r} is a many-bond quantity: it needs a base scenario with an "
                                 "[adhesion] table")
        return keep
    from ..adhesion import AdhesionSpec

    if not isinstance(adhesion, AdhesionSpec):
        raise ParameterError(f"adhesion = {adhesion!r} is not an AdhesionSpec")
    for n in names:
        head = n.split(".", 1)[0]
        if n == "bond" or head in ("tether", "numerics"):
            instead = {"bond": "adhesion.kinetics.bond", "tether": "adhesion.linker.*",
                       "numerics": "adhesion.numerics.*"}[head]
            raise ParameterError(f"axis {n!r}: a many-bond run does not use the scenario's {head}: sweep {instead}")
        if n.startswith(_BOND + ".") and not hasattr(adhesion.kinetics.bond, n.rsplit(".", 1)[1]):
            raise ParameterError(f"axis {n!r}: the base bond ({adhesion.kinetics.bond.kind}) has no "
                                 f"{n.rsplit('.', 1)[1]}")
        if n == "adhesion.ligands.density_1_m2" and adhesion.ligands.placement == "continuum" and \
                not adhesion.ligands.density_1_m2 > 0:
            raise ParameterError(f"axis {n!r}: on a continuum wall the density scales the base on-rate, so the base "
                                 "density must be > 0")
    if keep is None:
        return tuple(adh_q)
    for q in keep:
        check_choice("keep", q, tuple(adh_q))
    return keep


# ---------------------------------------------------------------------------------------------------------------
# one point (this runs on the workers)
# ---------------------------------------------------------------------------------------------------------------


def point_case(task: dict, index: int):
    """(Scenario, AdhesionSpec, seed) of point ``index`` (flat, C order) of a many-bond sweep."""
    from ..adhesion import AdhesionSpec
    from ..scenario import Scenario

    pos = np.unravel_index(int(index), task["shape"])
    assign = [(name, vals[int(i)]) for (name, vals), i in zip(task["axes"], pos, strict=True)]
    scen = [(n, (v,)) for n, v in assign if not n.startswith("adhesion.")]
    if scen:
        sc, _ = point_scenario({**task, "axes": scen, "shape": (1,) * len(scen)}, 0)
    else:
        sc = Scenario.from_dict(copy.deepcopy(task["base"]))
    d = copy.deepcopy(task["adhesion"])
    seed = task["seed"]
    base_kbt = d["kinetics"]["bond"]["kbt_j"]
    density_scale = 1.0
    for n, v in assign:
        if not n.startswith("adhesion."):
            continue
        parts = n.split(".")[1:]
        if n == _SEED:
            seed = int(v)
        elif n == "adhesion.motion":
            d["motion"] = v
        elif n == "adhesion.brownian":
            d["brownian"] = bool(v)
        elif n == _BOND:
            d["kinetics"]["bond"] = plain(dataclasses.replace(v, kbt_j=base_kbt).to_dict())
        elif n.startswith(_BOND + "."):
            d["kinetics"]["bond"][parts[2]] = v
        else:
            if n == "adhesion.ligands.density_1_m2" and d["ligands"]["placement"] == "continuum":
                density_scale = v / task["adhesion"]["ligands"]["density_1_m2"]
            d[parts[0]][parts[1]] = v
    d["kinetics"]["on_rate_1_s"] *= density_scale
    return sc, AdhesionSpec.from_dict(d), seed


def axis_spec(path: str, spec, adhesion):
    """The values of an axis as written, with an on-rate per area (``"0.06 um^2/s"``) on ``adhesion.kinetics.on_rate``
    turned into the rate it gives, times the base's ligand density (the rule of the file's ``on_rate`` key):
    ``"45 1/s"``. Other axes and values are returned as they are."""
    if adhesion is None or path != "adhesion.kinetics.on_rate_1_s":
        return spec
    from ..toml_values import extra_quantity  # (the one typed reader, as the file's on_rate key is read)

    density = adhesion.ligands.density_1_m2

    def one(v):
        if not isinstance(v, str):
            return v
        try:
            area_rate = extra_quantity("adhesion.kinetics.on_rate", v, "area_rate")
        except ParameterError:
            return v  # a rate (or a mistake, refused as a rate)
        return f"{area_rate * density!r} 1/s"

    if isinstance(spec, dict):
        return {k: (one(v) if k in ("start", "stop", "step") else v) for k, v in spec.items()}
    if isinstance(spec, list | tuple):
        return [one(v) for v in spec]
    return spec


def check_values(plan):
    """Put each axis value of a many-bond sweep alone into the base case and validate it, with every check of a run
    before its work (:func:`tetherflow.adhesion.engine.check_case`: the seed, the linker, the cost estimate):
    ParameterError naming the axis and the value, in the file's keys."""
    from ..adhesion.engine import SEED_MAX, check_case
    from ..adhesion.file import file_keys

    if plan.adhesion is None:
        return
    task = plan.task()
    for a in plan.axes:
        for v in a.values:
            try:
                if a.name == _SEED:
                    check_int(_SEED, v, ge=0, le=SEED_MAX)
                sc, spec, seed = point_case({**task, "axes": [(a.name, (v,))], "shape": (1,)}, 0)
                check_case(sc, spec, seed)
            except ParameterError as e:
                shown = f"{v:g} {a.units}".strip() if isinstance(v, float) else repr(getattr(v, "name", v))
                name = a.dim if a.name.startswith("adhesion.") else short_name(a.name)
                raise ParameterError(f"axis {name!r} value {shown}: {file_keys(str(e))}") from None


def run_point(task: dict, index: int) -> dict:
    """Run one many-bond point: ``{"status", "error", <summary quantity>: value}``; never raises (as
    :func:`tetherflow.sweep.plan.run_point`)."""
    from ..adhesion import simulate_adhesion
    from ..adhesion.file import file_keys

    try:
        sc, spec, seed = point_case(task, index)
        res = simulate_adhesion(sc, spec, seed)  # refused before work if it could not finish (its cost estimate)
        s = res.summary()
        row = {q: (s[q] if q == "outcome" else float(s[q])) for q in task["keep"]}
    except ParameterError as e:  # refused before work: recorded, the others go on
        return {"status": "error", "error": f"ParameterError: {file_keys(str(e))}"}
    except Exception as e:  # a failing point is recorded, the others go on
        return {"status": "error", "error": f"{type(e).__name__}: {e}"}
    if not res.is_valid:
        return {"status": "invalid", "error": "invalid: " + "; ".join(res.invalid), **row}
    return {"status": "ok", "error": "", **row}
