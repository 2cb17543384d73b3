"""Write the fitted presets: fit each data set, choose the model by AIC (or BIC), write ``fitted/<name>.toml``.

    python -m tetherflow.datasets.refit --n-unknown common --drop-rows-without-n \
        --figures docs/img/bonds-from-data           # what made the shipped presets and the docs' figures
    python -m tetherflow.datasets.refit pselectin_spsgl1 --n-unknown common --criterion bic
    python -m tetherflow.datasets.refit tcr_ot1_ova --assume-n 50        # a stated n instead of a fitted one
    python -m tetherflow.datasets.refit --from-fit fit.toml --dataset pselectin_spsgl1   # wrap a fit you made

For each set: :func:`tetherflow.inference.fit` of every candidate model (Bell, catch-slip, Dembo with k0 and
sigma_ts free, and a two-state Markov bond with all eight rates free; physics.md §10) to the set's file with its
data kind, the comparison table (AIC, BIC, the bootstrap likelihood-ratio test of Bell against catch-slip; a
candidate that cannot be fitted is listed under ``[preset.excluded]`` with the reason), the model with the
smallest criterion refitted from its optimum with its 95 % profile-likelihood intervals, and the fit file written
with a ``[preset]`` table (:mod:`tetherflow.datasets.fitted`) into the package's ``fitted/`` folder (or
``--out``). Nothing is invented: a set whose rows lack ``n`` and ``sem`` is refused unless ``--n-unknown common``
(one n common to all rows, fitted from the scatter of the means about the model, reported with its interval) or
``--assume-n`` is given, a set where only some rows lack them unless ``--drop-rows-without-n``; what was done is
written into the preset's ``assumptions`` (and into every run's notes), whether BIC agrees with AIC and which
parameters are not identifiable into its ``notes``. On the 2-core machine the run over all twelve sets takes
about a quarter of an hour (most of it the bootstrap test and the eight-rate Markov fits).

Test fixtures (``--test-fixture``: a fit to simulated events, e.g. ``--data lifetimes``) are marked as such and
are never registered as presets.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import hashlib
import json
import math
import sys
import tempfile
import tomllib
from pathlib import Path
from types import SimpleNamespace

from .._io import atomic_write
from ..validation import ParameterError
from .fitted import CRITERIA, CRITERION_TIE, read_preset, shipped_dir
from .registry import DATASETS, Dataset
from .tables import get, load, path, sha256

__all__ = ["DEFAULT_MODELS", "MODEL_DESCRIPTIONS", "main", "markov_start", "preset_table", "refit_dataset",
           "reproduce", "wrap_fit"]

#: Candidate models of a fitted preset: Bell, two-pathway catch-slip, Dembo and a two-state Markov bond.
DEFAULT_MODELS = ("bell", "catch_slip", "dembo", "markov")

#: What each candidate is (written into the preset).
MODEL_DESCRIPTIONS = {
    "bell": "Bell (1978) slip bond, k = k0 exp(F x_b / k_BT)",
    "catch_slip": "two-pathway catch-slip bond (Evans et al. 2004), k = k_c exp(-F x_c/k_BT) + k_s exp(F x_s/k_BT)",
    "dembo": "Dembo et al. (1988) spring model, k = k0 exp[(sigma - sigma_ts) F^2 / (2 sigma^2 k_BT)]",
    "markov": ("two-state Markov bond (the allosteric structure of Thomas et al. 2006): unbinding from each state, "
               "force-sped switching 1 -> 2 and force-slowed switching 2 -> 1, all eight rates free"),
}

#: Kinds whose rows need n or sem (the summary means).
_NEEDS_N = ("lifetime_means", "off_rates")


def markov_start():
    """The two-state Markov structure the ``markov`` candidate is fitted with (values are only start points)."""
    from ..bonds import MarkovBond

    return MarkovBond.two_state(10.0, 0.3e-9, 1.0, 0.3e-9, 1.0, 0.5e-9, 1.0, 0.5e-9, sign12=1, sign21=-1,
                                name="two_state_start", provenance="user")


def _rows_lacking_n(ds: Dataset) -> int:
    t = load(ds)
    n = t.columns.get("n")
    s = t.columns.get("sem")
    bad = 0
    for i in range(t.rows):
        has = (n is not None and math.isfinite(n[i])) or (s is not None and math.isfinite(s[i]) and s[i] > 0)
        bad += not has
    return bad


def _with_assumed_n(ds: Dataset, n_assumed: int, folder: Path) -> tuple[Path, str]:
    """A copy of the set's file with n = n_assumed on every row that has neither n nor sem -> (path, statement)."""
    t = load(ds)
    lines = path(ds).read_text(encoding="utf-8").splitlines()
    out, header_done, row = [], False, 0
    has_n = "n" in t.columns
    nn = t.columns.get("n")
    ss = t.columns.get("sem")
    for line in lines:
        s = line.strip()
        if not s or s.startswith("#"):
            out.append(line)
            continue
        if not header_done:
            header_done = True
            out.append(f"# assumed: n = {n_assumed} events per point where the source gives neither n nor sem")
            out.append(line if has_n else line + ",n")
            continue
        need = not ((nn is not None and math.isfinite(nn[row])) or (ss is not None and math.isfinite(ss[row])
                                                                    and ss[row] > 0))
        if has_n:
            fields = line.split(",")
            k = list(t.columns).index("n")
            if need:
                fields[k] = str(n_assumed)
            out.append(",".join(fields))
        else:
            out.append(line + "," + (str(n_assumed) if need else ""))
        row += 1
    p = folder / f"{ds.name}.assumed_n.csv"
    p.write_text("\n".join(out) + "\n", encoding="utf-8")
    statement = (f"n = {n_assumed} events per point assumed where the source gives neither n nor sem (not in the "
                 "digitization): with a common n the single-exponential (Gamma) likelihood's estimates do not "
                 "depend on n, but every interval scales as 1/sqrt(n)")
    return p, statement


def _best(rows: list, criterion: str) -> str:
    """The model with the smallest criterion; models within CRITERION_TIE of it tie, and the first of them in the
    table's order (the candidates' order: the simpler first) is chosen, not the one a rounding error favours."""
    low = min(float(r[criterion]) for r in rows)
    return next(r["model"] for r in rows if float(r[criterion]) <= low + CRITERION_TIE)


def preset_table(ds: Dataset, *, criterion: str, selected: str, candidates, assumptions=(), test_fixture=False,
                 fitted_sha256: str = "", generator: str = "", extra=None) -> str:
    """The ``[preset]`` table of a fitted preset, as TOML text. ``extra``: how the fitted data were made
    (``n_unknown``, ``dropped_rows``), ``notes`` and the candidates not fitted (``excluded``: model -> why)."""
    from .._version import __version__

    def s(x):
        return json.dumps(str(x), ensure_ascii=False)

    where = Path(ds.file).name if Path(ds.file).is_absolute() else f"tetherflow/datasets/data/{ds.file}"
    lines = ["[preset]", f"name = {s(ds.name)}", f"dataset = {s(ds.name)}", f"citation = {s(ds.citation)}",
             f"digitized_by = {s(ds.digitized_by)}", f"dataset_file = {s(where)}",
             f"dataset_sha256 = {s(sha256(ds))}", f"fitted_sha256 = {s(fitted_sha256 or sha256(ds))}",
             f"criterion = {s(criterion)}", f"selected_model = {s(selected)}",
             f"candidates = [{', '.join(s(c) for c in candidates)}]",
             f"assumptions = [{', '.join(s(a) for a in assumptions)}]",
             f"test_fixture = {'true' if test_fixture else 'false'}",
             f"generator = {s(generator or 'python -m tetherflow.datasets.refit ' + ds.name)}",
             f"tetherflow_version = {s(__version__)}",
             f"date = {s(_dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat())}"]
    extra = dict(extra or {})
    excluded = extra.pop("excluded", {}) or {}
    if extra.get("n_unknown"):
        lines.append(f"n_unknown = {s(extra['n_unknown'])}")
    if extra.get("dropped_rows"):
        lines.append(f"dropped_rows = [{', '.join(str(int(r)) for r in extra['dropped_rows'])}]")
    if extra.get("notes"):
        lines.append(f"notes = [{', '.join(s(n) for n in extra['notes'])}]")
    single = extra.get("single_force_rate")
    lines += ["", "[preset.model_descriptions]"]
    lines += [f"{s(c)} = {s(MODEL_DESCRIPTIONS.get(c, c))}" for c in list(candidates) + list(excluded)]
    if excluded:
        lines += ["", "[preset.excluded]"]
        lines += [f"{s(m)} = {s(why)}" for m, why in excluded.items()]
    if single:
        lines += ["", "[preset.single_force_rate]", f"force_n = {single['force_n']!r}",
                  f"k_1_s = {single['k_1_s']!r}", f"ci95 = [{single['ci95'][0]!r}, {single['ci95'][1]!r}]"]
    return "\n".join(lines) + "\n"


def _write_preset(fit_text: str, ds: Dataset, out_dir: Path, table: str, *, shipped: bool) -> Path:
    head = (f"# tetherflow fitted preset {ds.name}: {ds.title}\n"
            f"# data: {ds.citation}; digitized by {ds.digitized_by}\n"
            f"# Use it in a scenario file as:  [bond] preset = \"{ds.name}\"  (when shipped), or [bond] file = ...\n")
    body = "\n".join(ln for ln in fit_text.splitlines() if not ln.startswith("# Use it in a scenario file as:"))
    text = head + body.rstrip("\n") + "\n\n" + table
    tomllib.loads(text)  # never write a file that does not read back
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{ds.name}.toml"

    def writer(tmp):
        Path(tmp).write_text(text, encoding="utf-8")

    atomic_write(target, writer)
    read_preset(target, shipped=shipped)  # and never leave one that the loader refuses
    return target


def wrap_fit(fit_toml, ds: Dataset, *, out_dir=None, criterion: str = "aic", assumptions=(), test_fixture=False,
             fitted_sha256: str = "", generator: str = "", extra=None) -> Path:
    """Turn a fit file (``tetherflow fit ... -o fit.toml``, with ``--compare``) into a fitted preset of ``ds``.

    The fit's model must be the best of its comparison by ``criterion``; the candidates are the compared models.
    """
    if criterion not in CRITERIA:
        raise ParameterError(f"--criterion = {criterion!r} is not one of: {', '.join(CRITERIA)}")
    p = Path(fit_toml)
    text = p.read_text(encoding="utf-8")
    fit = tomllib.loads(text).get("bond", {}).get("fit", {})
    rows = fit.get("comparison") or []
    if not rows:
        raise ParameterError(f"fit file {str(p)!r} has no [[bond.fit.comparison]]: fit with --compare so that the "
                             "model choice is recorded")
    best = _best(rows, criterion)
    low = min(float(r[criterion]) for r in rows)
    mine = [float(r[criterion]) for r in rows if r["model"] == fit.get("model")]
    if mine and mine[0] <= low + CRITERION_TIE:
        best = fit.get("model")  # (a tie: the fit's own model is as good)
    if best != fit.get("model"):
        raise ParameterError(f"fit file {str(p)!r} is a fit of {fit.get('model')!r} but {best!r} is the best model by "
                             f"{criterion.upper()}: refit with --model {best}")
    if not fitted_sha256 and fit.get("data_sha256"):
        fitted_sha256 = fit["data_sha256"]
    table = preset_table(ds, criterion=criterion, selected=best, candidates=[r["model"] for r in rows],
                         assumptions=assumptions, test_fixture=test_fixture, fitted_sha256=fitted_sha256,
                         generator=generator, extra=extra)
    out = Path(out_dir) if out_dir is not None else shipped_dir()
    return _write_preset(text, ds, out, table, shipped=not test_fixture and out == shipped_dir())


#: The free parameters of each candidate (None: every parameter of the kind). Dembo: k0 and sigma_ts, sigma fixed
#: (only k0 and (sigma - sigma_ts)/sigma^2 enter a lifetime at constant force, docs/inference.md §5).
FREE = {"bell": None, "catch_slip": None, "dembo": ["bond.k0", "bond.sigma_ts"], "markov": None}

#: The spring constant Dembo's candidate is fitted with (N/m): a convention, not a fitted or published value.
DEMBO_SIGMA_N_M = 1e-2


def dembo_start():
    """The Dembo bond the ``dembo`` candidate is fitted with: sigma fixed at DEMBO_SIGMA_N_M (a convention: lifetimes
    at constant force do not depend on it once sigma_ts is free), k0 and sigma_ts only start values."""
    from ..bonds import DemboBond

    return DemboBond(k0_1_s=1.0, sigma_n_per_m=DEMBO_SIGMA_N_M, sigma_ts_n_per_m=0.5 * DEMBO_SIGMA_N_M,
                     name="dembo_start", provenance="user")


def _context(model: str):
    """The scenario-like object whose [bond] gives a candidate its structure and start (markov, dembo)."""
    if model == "markov":
        return SimpleNamespace(scenario=None, bond=markov_start())
    if model == "dembo":
        return SimpleNamespace(scenario=None, bond=dembo_start())
    return None


_DEMBO_NOTE = (f"Dembo's spring constant sigma is fixed at {DEMBO_SIGMA_N_M * 1e3:g} pN/nm, a convention: lifetimes at "
               "constant force depend only on k0 and (sigma - sigma_ts)/sigma^2, so sigma is not determined by "
               "these data (it matters where the bond's spring does, e.g. in tetherflow.adhesion)")


def _rows_without_n(ds: Dataset) -> list[int]:
    t = load(ds)
    n = t.columns.get("n")
    s = t.columns.get("sem")
    out = []
    for i in range(t.rows):
        has = (n is not None and math.isfinite(n[i])) or (s is not None and math.isfinite(s[i]) and s[i] > 0)
        if not has:
            out.append(i)
    return out


def _without_rows(ds: Dataset, rows, folder: Path) -> tuple[Path, str]:
    """A copy of the set's file without the data rows ``rows`` (0-based), with a ``# left out:`` line naming them ->
    (path, statement). Deterministic: the same rows give the same bytes (its sha256 is the preset's
    ``fitted_sha256``)."""
    t = load(ds)
    drop = sorted(set(int(r) for r in rows))
    forces = ", ".join(f"{t.columns['force'][i]:.4g} pN" for i in drop)
    what = (f"the row{'s' if len(drop) > 1 else ''} at {forces} (neither n nor sem: see the data set's 'missing' "
            "note) left out of the fit")
    out, header_done, row = [], False, 0
    for line in path(ds).read_text(encoding="utf-8").splitlines():
        st = line.strip()
        if not st or st.startswith("#"):
            out.append(line)
            continue
        if not header_done:
            header_done = True
            out.append(f"# left out: {what}")
            out.append(line)
            continue
        if row not in drop:
            out.append(line)
        row += 1
    p = folder / f"{ds.name}.fitted.csv"
    p.write_text("\n".join(out) + "\n", encoding="utf-8")
    return p, what


def fitted_data(info: dict, folder: Path | None = None):
    """The data set a fitted preset was fitted to, rebuilt from the shipped file and the preset's record of what
    was done to it (``dropped_rows``, ``n_unknown``) -> (data, path of the file read). Its sha256 must be the
    preset's ``fitted_sha256`` (checked)."""
    from .. import inference

    ds = get(info["dataset"])
    data_file = path(ds)
    tmp = None
    if info.get("dropped_rows"):
        tmp = tempfile.TemporaryDirectory(prefix="tetherflow-refit-")
        data_file, _ = _without_rows(ds, info["dropped_rows"], Path(folder or tmp.name))
    try:
        digest = hashlib.sha256(Path(data_file).read_bytes()).hexdigest()
        if info.get("fitted_sha256") and digest != info["fitted_sha256"]:
            raise ParameterError(f"fitted preset {info['name']}: the data rebuilt from {ds.file} (sha256 "
                                 f"{digest[:12]}...) are not those it was fitted to ({info['fitted_sha256'][:12]}...)")
        data = inference.read_data(data_file, ds.kind, n_unknown=info.get("n_unknown") or None)
    finally:
        if tmp is not None:
            tmp.cleanup()
    return data


def reevaluate(preset) -> tuple[float, float]:
    """(stored, recomputed) log-likelihood of a fitted preset: its likelihood rebuilt from the data it was fitted to
    (:func:`fitted_data`) and evaluated at its stored estimate (the bond's parameters, ``value_si``)."""
    from ..inference.likelihood import make_likelihood
    from ..inference.models import make_model

    bond, info = preset if isinstance(preset, tuple) else read_preset(preset)
    fit = info["fit"]
    data = fitted_data(info)
    names = list(fit.get("parameters") or {})
    model = make_model(info["selected_model"] if info["selected_model"] != "markov" else "markov", free=names,
                       kbt_j=bond.kbt_j, scenario_bond=bond)
    values = [float(fit["parameters"][k]["value_si"]) for k in names]
    lik = make_likelihood(data)
    return float(fit["log_likelihood"]), float(lik.loglik(model.terms(values)))


def reproduce(preset):
    """Redo the generator's fit of a fitted preset's selected model from its data, from scratch -> FitResult: the
    data :func:`fitted_data` rebuilds, the candidate's free parameters and start, the preset's seed, and the same two
    steps as :func:`refit_dataset` (the candidate's fit, then its refit with profile intervals from that optimum,
    which restarts wherever a profile finds a better point: for the eight-rate Markov bond that is what reaches the
    stored optimum).

    What the tests compare with the shipped file: its log-likelihood and its identifiable estimates must be the
    stored ones within the optimiser's tolerance, or the file is not what the generator makes."""
    from .. import inference
    from ..inference.fitresult import fit_model

    bond, info = preset if isinstance(preset, tuple) else read_preset(preset)
    model = info["selected_model"]
    data = fitted_data(info)
    seed = int(info["fit"].get("seed", 0))
    first = inference.fit(data, model, free=FREE.get(model), scenario=_context(model),
                          n_unknown=info.get("n_unknown") or None, seed=seed, profiles=False)
    return fit_model(first.model, first.problem.lik, first.data, seed=seed, profiles=True, extra_starts=[first.eta])


def _comparison_row(res, *, lr=None):
    row = {"model": res.model.name, "bond_kind": res.model.kind, "k": res.k, "log_likelihood": res.log_likelihood,
           "aic": res.aic, "bic": res.bic, "lr_p": None, "lr_statistic": None, "lr_null": None}
    if lr is not None:
        row.update(lr)
    return row


def _table(rows):
    aic_min = min(r["aic"] for r in rows)
    bic_min = min(r["bic"] for r in rows)
    for r in rows:
        r["delta_aic"] = r["aic"] - aic_min
        r["delta_bic"] = r["bic"] - bic_min
    return rows


def _rate_at_one_force(inference, data, force_n, n_unknown, seed) -> dict:
    """The one thing data at a single force determine: the rate k(F) there, with its 95 % profile interval (Bell
    with x_b held at its base value: k = k0 e^{F x_b/k_BT}, so the interval of k0 maps onto that of k)."""
    one = inference.fit(data, "bell", free=["bond.k0"], n_unknown=n_unknown, seed=seed)
    p = one.parameters()[0]
    fac = math.exp(force_n * one.model.base.x_b_m / one.model.kbt_j)
    ci = p["ci95"] or [math.nan, math.nan]
    return {"force_n": float(force_n), "k_1_s": p["value"] * fac, "ci95": [ci[0] * fac, ci[1] * fac]}


def _not_identifiable(res) -> list[str]:
    return [p["name"] for p in res.parameters() if not p.get("identifiable")]


def refit_dataset(ds, *, out_dir=None, models=DEFAULT_MODELS, criterion: str = "aic", assume_n: int | None = None,
                  n_boot: int | None = None, seed: int = 0, test_fixture: bool = False, n_unknown: str | None = None,
                  drop_rows_without_n: bool = False, figures=None) -> Path:
    """Fit every candidate model to a data set, choose by ``criterion`` and write its fitted preset -> the path.

    ``ds``: a registered name or a :class:`~tetherflow.datasets.Dataset` (a test fixture may point at any file).
    Each candidate is fitted with :func:`tetherflow.inference.fit` (``kind`` = the set's data kind; Bell and
    catch-slip together, for the bootstrap likelihood-ratio test of catch behaviour; Dembo with k0 and sigma_ts
    free; the two-state Markov bond with all eight rates free), the comparison table is written into the preset
    with the models that could not be fitted and why, and the chosen one is refitted from its optimum with its
    95 % profile-likelihood intervals. Sets whose mean rows give neither n nor sem are refused unless
    ``n_unknown="common"`` (one n common to all rows, fitted from the scatter: stated in the preset) or
    ``assume_n`` (a stated n) is given; a set where only some rows lack them needs ``drop_rows_without_n``
    (those rows are left out, stated). ``figures``: a folder to draw the data with the chosen fit into
    (``<name>.png``, :func:`tetherflow.datasets.figures.plot_preset_fit`).
    """
    from .. import inference
    from ..inference import constants as IC
    from ..inference.fitresult import fit_model

    ds = ds if isinstance(ds, Dataset) else get(ds)
    if criterion not in CRITERIA:
        raise ParameterError(f"--criterion = {criterion!r} is not one of: {', '.join(CRITERIA)}")
    models = list(dict.fromkeys(models))
    if not models:
        raise ParameterError("--models: give at least one model")
    for m in models:
        if m not in MODEL_DESCRIPTIONS:
            raise ParameterError(f"--models: {m!r} is not one of: {', '.join(MODEL_DESCRIPTIONS)}")
    if ds.kind not in inference.DATA_KINDS:
        raise ParameterError(f"dataset {ds.name}: its kind {ds.kind!r} is not a data kind of tetherflow.inference in "
                             f"this version ({', '.join(inference.DATA_KINDS)}): the summary data kinds must be "
                             "merged before it can be fitted")
    if n_unknown is not None and assume_n is not None:
        raise ParameterError("--n-unknown and --assume-n are two answers to the same question: give one")
    assumptions, notes, excluded, dropped = [], [], {}, []
    with tempfile.TemporaryDirectory(prefix="tetherflow-refit-") as tmp:
        data_file = path(ds)
        use_common = None
        if ds.kind in _NEEDS_N:
            lacking = _rows_without_n(ds)
            if lacking and len(lacking) < ds.rows:
                if not drop_rows_without_n:
                    raise ParameterError(f"dataset {ds.name}: {len(lacking)} of {ds.rows} rows have neither n nor sem "
                                         "while the others have: give --drop-rows-without-n to leave them out "
                                         "(stated in the preset), or add them")
                data_file, statement = _without_rows(ds, lacking, Path(tmp))
                dropped = lacking
                assumptions.append(statement)
            elif lacking and n_unknown is not None:
                use_common = n_unknown
            elif lacking and assume_n is not None:
                data_file, statement = _with_assumed_n(ds, int(assume_n), Path(tmp))
                assumptions.append(statement)
            elif lacking:
                raise ParameterError(f"dataset {ds.name}: {len(lacking)} of {ds.rows} rows have neither n nor sem "
                                     "(not in the source): give --n-unknown common (one n common to all rows, fitted "
                                     "from the scatter of the means about the model) or --assume-n N (a stated n), "
                                     "or add them")
        elif assume_n is not None or n_unknown is not None:
            raise ParameterError(f"--assume-n and --n-unknown are for lifetime_means and off_rates data: {ds.name} is "
                                 f"{ds.kind} data")
        for a in ds.assumptions:  # what the data set's file already assumes (its first clause; the rest is there)
            assumptions.append(f"as the data set states: {a.split(':')[0]} "
                               f"(tetherflow.datasets.provenance({ds.name!r}))")
        data = inference.read_data(data_file, ds.kind, n_unknown=use_common)
        kw = {"n_boot": IC.N_BOOT_DEFAULT if n_boot is None else int(n_boot), "seed": int(seed),
              "n_unknown": use_common, "profiles": False}
        fits, lr = {}, {}
        n_rows = getattr(data, "n_rows", 0)

        def cannot(m):
            """Why candidate m cannot be fitted to these data, or None."""
            from ..inference.models import make_model

            k = make_model(m, free=FREE.get(m), scenario_bond=getattr(_context(m), "bond", None)).k
            if use_common and n_rows <= k:
                return (f"not fitted: {n_rows} means cannot determine its {k} parameters and a common n "
                        "(--n-unknown common needs more means than parameters)")
            return None

        for m in models:
            why = cannot(m)
            if why:
                excluded[m] = why

        def fit_one(m):
            return inference.fit(data, m, free=FREE.get(m), scenario=_context(m), **kw)

        if "bell" in models and "catch_slip" in models and not excluded.keys() & {"bell", "catch_slip"}:
            res = inference.fit(data, "bell", compare=["catch_slip"], **kw)
            fits["bell"], fits["catch_slip"] = res, res.others["catch_slip"]
            row = next(r for r in res.comparison if r["model"] == "catch_slip")
            lr = {k: row.get(k) for k in ("lr_p", "lr_statistic", "lr_null", "lr_p_note") if row.get(k) is not None}
            catch = res.catch
        else:
            catch = None
        for m in models:
            if m not in fits and m not in excluded:
                fits[m] = fit_one(m)
        if not fits:
            raise ParameterError(f"dataset {ds.name}: no candidate model could be fitted "
                                 f"({'; '.join(excluded.values())})")
        rows = _table([_comparison_row(fits[m], lr=lr if m == "catch_slip" else None) for m in models if m in fits])
        best = _best(rows, criterion)
        other = "bic" if criterion == "aic" else "aic"
        best_other = _best(rows, other)
        if best_other != best:
            notes.append(f"{other.upper()} disagrees: it prefers {best_other} (Δ{other.upper()} of {best} = "
                         f"{next(r for r in rows if r['model'] == best)['delta_' + other]:.3g})")
        else:
            notes.append(f"{other.upper()} agrees: {best} is also its choice")
        first = fits[best]
        res = fit_model(first.model, first.problem.lik, first.data, seed=int(seed), profiles=True,
                        extra_starts=[first.eta])
        res.kind_inferred = False
        for r in rows:  # the profiled refit started from the comparison's optimum: never worse
            if r["model"] == best:
                r.update(_comparison_row(res, lr=lr if best == "catch_slip" else None))
        rows = _table(rows)
        if _best(rows, criterion) != best:  # (cannot happen: the refit only raises the best's likelihood)
            raise ParameterError(f"dataset {ds.name}: the profiled refit of {best} changed the model choice")
        res.comparison = rows
        res.catch = catch
        if use_common:
            nu = res.nuisance[0]
            ci = (f"[{nu['ci95'][0]:.3g}, {nu['ci95'][1]:.3g}]" if nu.get("ci95") else
                  f"[{nu.get('ci95_lower') or '-'}, {nu.get('ci95_upper') or '-'}]")
            assumptions.append(f"n is not reported by the source: one n common to all {n_rows} points, fitted from "
                               f"the scatter of the means about the model (--n-unknown common): n = {nu['value']:.3g} "
                               f"{ci}; the intervals include that scatter (digitisation error and model misfit) and "
                               "are not conditional on an assumed n")
        if best == "dembo":
            assumptions.append(_DEMBO_NOTE)
        if getattr(data, "kind", "") == "survival_curve" and data.truncated:
            assumptions.append("the survival curve has no n0 and no row at time 0: fitted conditionally on the bonds "
                               "still bound at its first time (left truncation, exact for any model)")
        single = None
        fr = data.force_range() if hasattr(data, "force_range") and data.kind != "ramp_means" else None
        if fr is not None and fr[0] == fr[1]:
            single = _rate_at_one_force(inference, data, fr[0], use_common, int(seed))
            notes.append(f"the data are at one force: they determine only the rate there, k({fr[0] * 1e12:.4g} pN) = "
                         f"{single['k_1_s']:.4g} 1/s [{single['ci95'][0]:.4g}, {single['ci95'][1]:.4g}] (95 % profile "
                         "interval; Bell with x_b held, whose k0 interval maps onto it), mean lifetime "
                         f"{1.0 / single['k_1_s']:.4g} s")
        bad = _not_identifiable(res)
        if bad:
            fr = data.force_range() if hasattr(data, "force_range") else None
            where = "" if fr is None else (f" at {fr[0] * 1e12:.3g} pN only" if fr[0] == fr[1] else
                                           f" between {fr[0] * 1e12:.3g} and {fr[1] * 1e12:.3g} pN")
            notes.append(f"not identifiable from these data: {', '.join(bad)} (the profile likelihood stays below "
                         "the 95 % threshold up to a bound, or the estimate is held by a bound): the fitted bond is "
                         f"one of many that fit equally well; trust it{where}, not beyond")
        for m, why in excluded.items():
            notes.append(f"{m}: {why}")
        fit_path = Path(tmp) / "fit.toml"
        res.write_toml(fit_path, data_path=f"package:tetherflow/datasets/data/{Path(ds.file).name}")
        gen = "python -m tetherflow.datasets.refit " + " ".join(
            [ds.name, f"--criterion {criterion}", f"--models {','.join(models)}", f"--seed {seed}"]
            + ([f"--assume-n {assume_n}"] if assume_n is not None else [])
            + ([f"--n-unknown {n_unknown}"] if n_unknown is not None else [])
            + (["--drop-rows-without-n"] if drop_rows_without_n else [])
            + ([f"--n-boot {n_boot}"] if n_boot is not None else []))
        fitted = hashlib.sha256(Path(data_file).read_bytes()).hexdigest()
        extra = {"n_unknown": use_common or "", "dropped_rows": dropped, "notes": notes,
                 "excluded": excluded, "single_force_rate": single}
        out = wrap_fit(fit_path, ds, out_dir=out_dir, criterion=criterion, assumptions=assumptions,
                       test_fixture=test_fixture, fitted_sha256=fitted, generator=gen, extra=extra)
        if figures is not None:
            from .figures import plot_preset_fit

            left_out = None
            if dropped:
                t = load(ds)
                left_out = (t.si("force")[dropped], t.si("mean_lifetime")[dropped])
            plot_preset_fit(res, ds, Path(figures) / f"{ds.name}.png", others=fits, left_out=left_out)
        return out


def main(argv=None) -> int:
    """``python -m tetherflow.datasets.refit``: see the module's docstring. Exit 0 ok, 2 bad input."""
    ap = argparse.ArgumentParser(prog="python -m tetherflow.datasets.refit",
                                 description="Fit the published data sets and write their fitted presets.")
    ap.add_argument("names", nargs="*", help="data sets to fit (default: every registered set that can be fitted)")
    ap.add_argument("--out", type=Path, default=None, help="folder to write to (default: the package's fitted/)")
    ap.add_argument("--criterion", default="aic", help="aic (default) or bic")
    ap.add_argument("--models", default=",".join(DEFAULT_MODELS), help="candidate models, comma-separated")
    ap.add_argument("--assume-n", type=int, default=None, help="events per point where a set gives neither n nor sem")
    ap.add_argument("--n-unknown", default=None, help="'common': for mean sets without n or sem, one n common to all "
                    "rows fitted from the scatter (stated in the preset)")
    ap.add_argument("--drop-rows-without-n", action="store_true", help="leave out the rows of a set that give "
                    "neither n nor sem while its others do (stated in the preset)")
    ap.add_argument("--figures", type=Path, default=None, help="also draw each set with its chosen fit and band "
                    "into this folder (<name>.png)")
    ap.add_argument("--n-boot", type=int, default=None, help="bootstrap replicates of the Bell/catch-slip LR test")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--from-fit", type=Path, default=None, help="wrap this fit file instead of fitting")
    ap.add_argument("--dataset", default=None, help="with --from-fit: the data set it was fitted to")
    ap.add_argument("--test-fixture", action="store_true", help="mark the output as a test fixture")
    a = ap.parse_args(argv)
    try:
        if a.from_fit is not None:
            if a.dataset is None:
                raise ParameterError("--from-fit needs --dataset NAME (the data set the fit was made to)")
            out = wrap_fit(a.from_fit, get(a.dataset), out_dir=a.out, criterion=a.criterion,
                           test_fixture=a.test_fixture)
            print(f"wrote {out}")
            return 0
        if a.assume_n is not None and a.assume_n < 1:
            raise ParameterError(f"--assume-n = {a.assume_n} is out of range: must be >= 1")
        names = a.names or [n for n in DATASETS]
        for n in names:
            get(n)
        models = [m.strip() for m in a.models.split(",") if m.strip()]
        if a.n_unknown is not None:
            from ..inference.summary import check_n_unknown

            check_n_unknown(a.n_unknown)
        for n in names:
            means = get(n).kind in _NEEDS_N  # (the n options concern the mean kinds only)
            try:
                out = refit_dataset(n, out_dir=a.out, models=models, criterion=a.criterion,
                                    assume_n=a.assume_n if means else None, n_boot=a.n_boot, seed=a.seed,
                                    test_fixture=a.test_fixture, n_unknown=a.n_unknown if means else None,
                                    drop_rows_without_n=a.drop_rows_without_n, figures=a.figures)
                print(f"wrote {out}", flush=True)
            except ParameterError as e:
                if a.names:
                    raise
                print(f"skipped {n}: {e}", file=sys.stderr)
        return 0
    except ParameterError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
