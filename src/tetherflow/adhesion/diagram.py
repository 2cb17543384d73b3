"""The state diagram of many-bond runs: the outcome of each run (:mod:`tetherflow.adhesion.outcomes`) on a grid of
shear rate x one adhesion parameter, several seeds per point (in the spirit of Chang, Tees & Hammer 2000, PNAS 97,
11262: their "state diagram for cell adhesion under flow").
"""

from __future__ import annotations

import math

import numpy as np

from .engine import run_adhesion
from .outcomes import OUTCOMES, SUMMARY_QUANTITIES

__all__ = ["state_diagram"]


def _point(args):
    case_dict, seed = args
    try:
        res = run_adhesion(case_dict, seed)
        return {"status": res.status, "error": "; ".join(res.invalid), **res.summary()}
    except Exception as e:  # a failing point is recorded, the others go on
        out = {k: math.nan for k in SUMMARY_QUANTITIES}
        out.update({"outcome": "error", "outcome_code": -2, "status": "error", "error": f"{type(e).__name__}: {e}"})
        return out


def state_diagram(case, shear_rates_1_s, parameter: str, values, seeds=(0,), *, workers: int = 1):
    """Outcomes on a grid of shear rate x one adhesion parameter, several seeds per point (CTH 2000 style).

    ``case``: an :class:`~tetherflow.adhesion.spec.AdhesionCase`; ``parameter``: a dotted path into its adhesion
    spec (e.g. ``"kinetics.on_rate_1_s"``, ``"ligands.density_1_m2"``, ``"linker.stiffness_n_per_m"``) or
    ``"bond.<field>"`` for a field of the bond (e.g. ``"bond.k0_1_s"``); ``workers`` > 1 runs the points in a
    process pool. Returns an xarray Dataset on (shear_rate, <parameter>, seed) with every summary quantity, plus
    ``fraction_<outcome>`` over the seeds and the most frequent outcome.
    """
    import dataclasses

    import xarray as xr

    from ..flows import constant
    from ..validation import ParameterError
    from .spec import AdhesionCase

    if not isinstance(case, AdhesionCase):
        raise ParameterError(f"case = {case!r} is not an AdhesionCase")
    shear = [float(s) for s in shear_rates_1_s]
    vals = list(values)
    seeds = [int(s) for s in seeds]
    if not shear or not vals or not seeds:
        raise ParameterError("state_diagram needs at least one shear rate, one value and one seed")

    def with_value(v):
        sp = case.adhesion
        path = parameter.split(".")
        if path[0] == "bond":
            kin = sp.kinetics
            return dataclasses.replace(sp, kinetics=dataclasses.replace(kin, bond=dataclasses.replace(
                kin.bond, **{path[1]: v})))
        if len(path) != 2 or not hasattr(sp, path[0]) or not hasattr(getattr(sp, path[0]), path[1]):
            raise ParameterError(f"parameter = {parameter!r} is not a field of the adhesion spec (e.g. "
                                 "'kinetics.on_rate_1_s', 'ligands.density_1_m2', 'bond.k0_1_s')")
        sec = getattr(sp, path[0])
        return dataclasses.replace(sp, **{path[0]: dataclasses.replace(sec, **{path[1]: v})})

    tasks = []
    for s in shear:
        sc = case.scenario.replace(flow=constant(s))
        for v in vals:
            c = AdhesionCase(sc, with_value(v)).to_dict()
            for sd in seeds:
                tasks.append((c, sd))
    if workers > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=workers) as ex:
            rows = list(ex.map(_point, tasks))
    else:
        rows = [_point(t) for t in tasks]
    shape = (len(shear), len(vals), len(seeds))
    dims = ("shear_rate", parameter, "seed")
    coords = {"shear_rate": ("shear_rate", shear, {"units": "1/s"}), parameter: (parameter, vals),
              "seed": ("seed", seeds)}
    dv = {}
    for q, (unit, desc) in SUMMARY_QUANTITIES.items():
        col = [r.get(q) for r in rows]
        arr = np.array(col, dtype=object if q == "outcome" else float).reshape(shape)
        if q == "outcome":
            arr = arr.astype(str)
        dv[q] = (dims, arr, {"units": unit, "long_name": desc})
    dv["status"] = (dims, np.array([r["status"] for r in rows], dtype=str).reshape(shape))
    dv["error"] = (dims, np.array([r["error"] for r in rows], dtype=str).reshape(shape))
    outc = np.array([r["outcome"] for r in rows], dtype=str).reshape(shape)
    for o in OUTCOMES:
        dv[f"fraction_{o}"] = (dims[:2], (outc == o).mean(axis=2), {"long_name": f"fraction of seeds: {o}"})
    mode = np.empty(shape[:2], dtype=object)
    for i in range(shape[0]):
        for j in range(shape[1]):
            u, c = np.unique(outc[i, j], return_counts=True)
            mode[i, j] = str(u[int(np.argmax(c))])
    dv["outcome_mode"] = (dims[:2], mode.astype(str), {"long_name": "most frequent outcome over the seeds"})
    from .._version import __version__

    return xr.Dataset(dv, coords=coords, attrs={"title": "tetherflow adhesion state diagram",
                                                 "tetherflow_version": __version__, "parameter": parameter,
                                                 "case_json": __import__("json").dumps(case.to_dict())})
