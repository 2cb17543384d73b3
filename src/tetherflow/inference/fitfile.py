"""Fit files: a fitted bond as TOML, usable anywhere a bond is (physics.md §10).

The file has a ``[bond]`` section with the scenario-file keys of the bond kind (values as strings with units, e.g.
``k0 = "0.0123 1/s"``; ``kbt`` in pN nm) and a ``[bond.fit]`` provenance table: model, data kind, data file and
its sha256, whether the data are synthetic, n, k, log-likelihood, AIC, BIC, the intervals of every parameter, the
fitted nuisance parameters (``[bond.fit.nuisance."n"]``: the common n of means whose n is not reported), the
fitted mechanics, the comparison with other models, the Bayes summary, the tetherflow version and the date.

:func:`load_fit_bond` reads it back -> (Bond, provenance dict); it is what ``[bond] file = "fit.toml"`` in a
scenario file calls. The bond's provenance tag is "derived" (fitted here), or "synthetic" when the data were.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import tomllib
from pathlib import Path

from .._io import atomic_write
from ..bonds import BOND_KEYS
from ..files.fitbond import read_fit_bond
from . import _engine
from .quantities import display_quantity  # (infer: below fitresult, which imports this module)

__all__ = ["bond_table", "load_fit_bond", "write_fit_toml"]

#: How the estimates and intervals were obtained, as recorded in fit files.
_METHOD = ("maximum likelihood (physics.md §10); 95 % profile-likelihood intervals (threshold 3.841); "
           "ci95_hessian from the observed information on the log scale")


_METHOD_NUISANCE = "maximum likelihood (physics.md §10); {}"


def _s(x) -> str:
    """A TOML basic string (JSON string escapes are valid TOML)."""
    return json.dumps(str(x), ensure_ascii=False)


def _num(x) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return _s("nan" if x is not None else "none")
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    return repr(float(x))


def _q(kind: str, v: float, name: str = "") -> str:
    return _s(display_quantity(name, kind, v, 12))


def bond_table(bond) -> list[str]:
    """Lines of a ``[bond]`` table (scenario-file keys, quantities with units) for a bond of any kind."""
    keys = BOND_KEYS[bond.kind]
    lines = [f"kind = {_s(bond.kind)}", f"name = {_s(bond.name)}"]
    for key, (fld, qkind) in keys.items():
        v = getattr(bond, fld)
        kind = qkind.split(":")[-1]
        if qkind == "initial":
            if isinstance(v, str):
                lines.append(f"{key} = {_s(v)}")
            else:
                lines.append(f"{key} = [{', '.join(_num(x) for x in v)}]")
        elif qkind.startswith("vector:"):
            if kind == "sign":
                lines.append(f"{key} = [{', '.join(_num(float(x)) for x in v)}]")
            else:
                lines.append(f"{key} = [{', '.join(_q(kind, x) for x in v)}]")
        elif qkind.startswith("matrix:"):
            if kind == "sign":
                rows = ["[" + ", ".join(_num(float(x)) for x in r) + "]" for r in v]
            else:
                rows = ["[" + ", ".join(_q(kind, x) for x in r) + "]" for r in v]
            lines.append(f"{key} = [{', '.join(rows)}]")
        else:
            lines.append(f"{key} = {_q(kind, v)}")
    lines.append(f"kbt = {_s(f'{bond.kbt_j * 1e21:.12g} pN*nm')}")
    return lines


def write_fit_toml(fit, path, *, data_path=None) -> Path:
    """Write ``fit`` as a fit file (atomically; nothing is left behind on failure)."""
    bond = fit.bond
    p = Path(path)
    src = data_path if data_path is not None else fit.data.source
    src_abs = str(Path(src).resolve()) if src and Path(src).exists() else str(src or "")
    syn = " [SYNTHETIC data: made by a program, not measured]" if fit.synthetic else ""
    out = [f"# tetherflow fit: {fit.model.name} ({bond.kind} bond) fitted to {fit.data.kind} data{syn}",
           f"# Use it in a scenario file as:  [bond] file = {_s(p.name)}",
           "", "[bond]"] + bond_table(bond)
    out += ["", "[bond.fit]",
            f"model = {_s(fit.model.name)}",
            f"bond_kind = {_s(bond.kind)}",
            f"structure = {_s(fit.model.description)}",
            f"data_kind = {_s(fit.data.kind)}",
            f"data_kind_inferred = {_num(bool(fit.kind_inferred))}",
            f"data_file = {_s(src_abs)}",
            f"data_sha256 = {_s(fit.data.sha256)}",
            f"synthetic_data = {_num(fit.synthetic)}",
            f"provenance = {_s(bond.provenance)}",
            f"n = {fit.n}",
            f"k = {fit.k}",
            f"log_likelihood = {_num(fit.log_likelihood)}",
            f"aic = {_num(fit.aic)}",
            f"bic = {_num(fit.bic)}",
            f"kbt_j = {_num(fit.kbt_j)}",
            f"method = {_s(_METHOD if not fit.nuisance else _METHOD_NUISANCE.format(fit.interval_method()))}",
            f"tetherflow_version = {_s(_engine.version())}",
            f"date = {_s(_dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat())}",
            f"seed = {fit.seed}",
            f"base_values = {_s(fit.model.base_source)}",
            f"starts = {_s(fit.start_text())}"]
    if fit.data.kind == "detachment":
        out.append(f"radius_spread = {_num(fit.problem.lik.radius_spread)}")
    if fit.warnings:
        out.append(f"warnings = [{', '.join(_s(w) for w in fit.warnings)}]")
    for d, par in zip(fit.parameters(), fit.model.free, strict=True):
        out += ["", f"[bond.fit.parameters.{_s(par.name)}]",
                f"value = {_q(par.kind, d['value'], par.name)}",
                f"value_si = {_num(d['value'])}",
                f"unit_si = {_s(d['unit'])}",
                f"identifiable = {_num(bool(d['identifiable']))}"]
        if d.get("at_bound"):
            out.append(f"at_bound = {_s(d['at_bound'])}")
        if d.get("bound_active"):
            out.append("bound_active = true")
        if d.get("conditional_on"):
            out.append(f"conditional_on = [{', '.join(_s(n) for n in d['conditional_on'])}]")
        if d.get("ci95_conditional") is not None:
            lo, hi = d["ci95_conditional"]
            out.append(f"ci95_conditional = [{_q(par.kind, lo, par.name)}, {_q(par.kind, hi, par.name)}]")
            out.append(f"ci95_conditional_si = [{_num(lo)}, {_num(hi)}]")
        if d["ci95"] is not None:
            out.append(f"ci95 = [{_q(par.kind, d['ci95'][0], par.name)}, {_q(par.kind, d['ci95'][1], par.name)}]")
            out.append(f"ci95_si = [{_num(d['ci95'][0])}, {_num(d['ci95'][1])}]")
        if d["ci95_hessian"] is not None:
            out.append(f"ci95_hessian_si = [{_num(d['ci95_hessian'][0])}, {_num(d['ci95_hessian'][1])}]")
        if d.get("note"):
            out.append(f"note = {_s(d['note'])}")
        if d.get("credible95") is not None:
            out.append(f"credible95_si = [{_num(d['credible95'][0])}, {_num(d['credible95'][1])}]")
        if par.mechanical:
            out.append("mechanical = true")
    for x in fit.nuisance:  # fitted nuisance parameters (a common n): not part of the bond
        out += ["", f"[bond.fit.nuisance.{_s(x['name'])}]", f"value = {_num(x['value'])}",
                f"mle = {_num(x['mle'])}", f"tag = {_s(x['tag'])}", f"method = {_s(x['method'])}"]
        if x.get("ci95") is not None:
            out.append(f"ci95 = [{_num(x['ci95'][0])}, {_num(x['ci95'][1])}]")
        for side in ("ci95_lower", "ci95_upper"):
            if x.get(side) is not None:
                out.append(f"{side} = {_num(x[side])}")
        out.append(f"note = {_s(x['note'])}")
    mech = fit.mechanics
    if mech:
        out += ["", "[bond.fit.mechanics]"]
        for key, v in mech:
            par = next(pp for pp in fit.model.free if pp.name == key)
            out.append(f"{_s(key)} = {_q(par.kind, v, key)}")
    fixed = fit.model.fixed()
    if fixed:
        out += ["", "[bond.fit.fixed]"]
        for f in fixed:
            kind = {"1/s": "rate", "m": "length", "N/m": "stiffness"}[f["unit"]]
            out.append(f"{_s(f['name'])} = {_q(kind, f['value'], f['name'])}")
    if fit.catch is not None:
        c = fit.catch
        out += ["", "[bond.fit.catch_behaviour]", f"supported = {_num(c['supported'])}",
                f"strength = {_s(c['strength'])}", f"delta_bic = {_num(c['delta_bic'])}",
                f"statement = {_s(c['statement'])}"]
        if c.get("lr_p") is not None:
            out.append(f"lr_p = {_num(c['lr_p'])}")
            out.append(f"n_boot = {c['n_boot']}")
    if fit.comparison:
        for row in fit.comparison:
            out += ["", "[[bond.fit.comparison]]"]
            for k in ("model", "bond_kind", "k", "log_likelihood", "aic", "delta_aic", "bic", "delta_bic", "lr_p",
                      "lr_p_note", "lr_statistic"):
                v = row.get(k)
                if v is None:
                    continue
                out.append(f"{k} = {_s(v) if isinstance(v, str) else _num(v)}")
    if fit.bayes is not None:
        b = fit.bayes
        out += ["", "[bond.fit.bayes]", f"prior = {_s(b['prior'])}", f"sampler = {_s(b['sampler'])}",
                f"walkers = {b['walkers']}", f"steps = {b['steps']}", f"burn_in = {b['burn_in']}",
                f"acceptance_fraction = {_num(b['acceptance_fraction'])}"]
        if b.get("samples_file"):
            out.append(f"samples_file = {_s(b['samples_file'])}")
        if b.get("samples_sha256"):
            out.append(f"samples_sha256 = {_s(b['samples_sha256'])}")
    text = "\n".join(out) + "\n"
    tomllib.loads(text)  # never write a file that does not read back

    def writer(tmp):
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)

    return atomic_write(p, writer)


def load_fit_bond(path):
    """Read a fit file -> (Bond, provenance dict): :func:`tetherflow.files.fitbond.read_fit_bond` (the one reader
    of fit files, also behind ``[bond] file = "fit.toml"`` in scenario files; its ``[bond]`` is read by
    :func:`tetherflow.toml_values.bond_table`)."""
    return read_fit_bond(path)

