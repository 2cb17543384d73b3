"""A fit carried into flow: the survival band of a run whose bond comes from a fit file (physics.md §10).

``[bond] file = "fit.toml"`` puts a fitted bond into a scenario file; ``tetherflow run`` then prints the bond's
survival with its 95 % band. The band is the fit's own, computed by :mod:`.predict` (nothing here computes a band):

- :func:`load_fit` rebuilds the :class:`~.fitresult.FitResult` of a fit file: the data file it names (found where
  the fit file recorded it, or beside the fit file, and checked against its sha256), the model (name, free
  parameters, k_BT, the values of the parameters held fixed), its likelihood, checked to give the fit file's
  maximum ln L at the file's estimates, then the fit again (:func:`~.fitresult.fit_model` with the file's estimate
  among its starts, the file's seed) with its profile likelihoods; with the posterior samples the fit wrote beside
  it (``--bayes``), those samples instead.
- :func:`survival_band` is :func:`~.predict.predict_survival` of that fit along the run's own force history on
  the bond (the tension clipped at 0, at every sample kept): the profile-likelihood band (the extremes of the
  survival over the parameters inside the 95 % likelihood region), or the 2.5-97.5 % quantiles over the posterior
  samples when the fit has them (``band_method="auto"``).

What the band holds: the uncertainty of the fitted bond parameters given the data. What it leaves out, and every
output says so: the parameters held fixed in the fit, the mechanics (cell, tether, flow, force model: taken as
exact, with no uncertainty of their own), and the choice of the bond model. Fits of detachment assays are not
rebuilt (their likelihood needs the scenario's tension histories, which a fit file does not record): such a run
gets no band, with the reason.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import warnings
from importlib import resources
from pathlib import Path

import numpy as np

from ..validation import ParameterError
from . import _engine
from . import constants as C

__all__ = ["band_problem", "load_fit", "survival_band"]

#: Largest difference in ln L (the file's maximum against the rebuilt likelihood at the file's estimates, and
#: against the refit's maximum) for the rebuilt fit to be the file's: far below the 95 % threshold χ²₁ = 3.84.
LOGLIK_TOL = 1e-3

#: Relative tolerance between the fit file's bond and the rebuilt model's bond at the file's estimates (the file
#: writes quantities with 12 significant digits).
BOND_RTOL = 1e-9

#: Data kinds whose fit can be rebuilt from the data file alone.
REBUILDABLE = ("lifetimes", "ramp", "lifetime_means", "off_rates", "survival_curve", "ramp_means")


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


#: How a fit file names a file shipped inside an installed package (the fitted presets name their data so):
#: ``package:tetherflow/datasets/data/x.csv``.
PACKAGE_PREFIX = "package:"


def _package_file(recorded: str) -> Path | None:
    """The file ``package:<package>/<path>`` names, inside the installed package (None when the package is not
    installed, or the name is not of that form)."""
    parts = recorded[len(PACKAGE_PREFIX):].strip("/").split("/")
    if len(parts) < 2 or not all(parts):
        return None
    try:
        root = resources.files(parts[0])
    except (ModuleNotFoundError, TypeError, ValueError):
        return None
    return Path(str(root.joinpath(*parts[1:])))


def _locate(recorded: str, fit_path: Path, what: str, sha256: str | None) -> Path:
    """The file a fit file names: where it was recorded (absolute, or relative to the fit file's folder or to the
    current folder; ``package:...`` inside the installed package, as the shipped fitted presets name their data),
    else the same name beside the fit file; with ``sha256``, the one whose content matches."""
    if not recorded:
        raise ParameterError(f"the fit file names no {what}")
    if recorded.startswith(PACKAGE_PREFIX):
        shipped = _package_file(recorded)
        rec = Path(recorded[len(PACKAGE_PREFIX):])
        cands = [shipped] if shipped is not None else []
    else:
        rec = Path(recorded).expanduser()
        cands = [rec] if rec.is_absolute() else [fit_path.parent / rec, Path.cwd() / rec]
    cands.append(fit_path.parent / rec.name)
    changed = None
    for c in dict.fromkeys(p.resolve() for p in cands):
        if not c.is_file():
            continue
        if sha256 and _sha256(c) != sha256:
            changed = changed or c
            continue
        return c
    if changed is not None:
        raise ParameterError(f"the fit's {what} {str(changed)!r} has changed since the fit (its sha256 is not the "
                             f"fit file's {sha256[:12]}...): fit it again")
    raise ParameterError(f"the fit's {what} {recorded!r} is not found (nor beside the fit file): the band is "
                         "computed from the fit's likelihood, which needs it")


def _read_fit(path):
    from .fitfile import load_fit_bond

    p = Path(path)
    bond, prov = load_fit_bond(p)
    return p, bond, prov


def _plan(p: Path, prov: dict) -> dict:
    """Everything :func:`load_fit` needs from the fit file and the files beside it, checked (cheap: no fit)."""
    kind = prov.get("data_kind")
    if kind == "detachment":
        raise ParameterError("the fit is of detachment data, whose likelihood needs the scenario's tension "
                             "histories, which the fit file does not record: its band is not rebuilt")
    if kind not in REBUILDABLE:
        raise ParameterError(f"the fit file's bond.fit.data_kind = {kind!r} is not one of: {', '.join(REBUILDABLE)}")
    pars = prov.get("parameters")
    if not isinstance(pars, dict) or not pars or not all(isinstance(v, dict) for v in pars.values()):
        raise ParameterError("the fit file has no [bond.fit.parameters] tables: it names no fitted parameter")
    free = list(pars)
    mech = [n for n in free if not n.startswith("bond.")]
    if mech:
        raise ParameterError(f"the fit frees a mechanical parameter ({mech[0]}): its band needs the scenario's "
                             "tension histories, which the fit file does not record")
    try:
        values = np.array([float(pars[n]["value_si"]) for n in free])
        ll = float(prov["log_likelihood"])
        kbt = float(prov["kbt_j"])
        seed = int(prov.get("seed", 0))
        model = str(prov["model"])
    except (KeyError, TypeError, ValueError) as e:
        raise ParameterError(f"the fit file's [bond.fit] lacks or garbles {e}: write it again with tetherflow "
                             "fit") from None
    if not (np.all(np.isfinite(values)) and np.all(values > 0) and math.isfinite(ll) and kbt > 0):
        raise ParameterError("the fit file's estimates or ln L are not finite positive numbers: no band")
    data = _locate(str(prov.get("data_file", "")), p, "data file", str(prov.get("data_sha256", "")) or None)
    samples = None
    samples_note = ""
    b = prov.get("bayes")
    if isinstance(b, dict) and b.get("samples_file"):
        try:
            samples = _locate(str(b["samples_file"]), p, "posterior samples file", b.get("samples_sha256"))
        except ParameterError as e:
            samples_note = f"{e}; the profile likelihood is used instead"
    nuisance = prov.get("nuisance")
    n_unknown = "common" if isinstance(nuisance, dict) and "n" in nuisance else None  # (fitted with --n-unknown)
    return {"kind": kind, "free": free, "values": values, "log_likelihood": ll, "kbt_j": kbt, "seed": seed,
            "model": model, "data_file": data, "n_unknown": n_unknown, "samples_file": samples,
            "samples_note": samples_note, "fit_file": p, "bayes": b if isinstance(b, dict) else None}


def band_problem(fit_file) -> str:
    """"" when the fit file's band can be computed (its data file found and unchanged, its kind rebuildable),
    else why not, in one line. Cheap (no fit): ``tetherflow run`` asks it before simulating."""
    try:
        p, _bond, prov = _read_fit(fit_file)
        _plan(p, prov)
    except ParameterError as e:
        return str(e)
    return ""


def _same_bond(a, b) -> bool:
    from ..bonds import bond_to_dict

    da, db = bond_to_dict(a), bond_to_dict(b)
    if set(da) != set(db):
        return False
    for k, va in da.items():
        if k in ("name", "provenance"):
            continue
        x, y = np.asarray(va), np.asarray(db[k])
        if x.dtype.kind in "fiub" and y.dtype.kind in "fiub":
            if x.shape != y.shape or not np.allclose(x, y, rtol=BOND_RTOL, atol=0.0):
                return False
        elif va != db[k]:
            return False
    return True


def _read_samples(path: Path, free: list[str], problem) -> np.ndarray:
    """η = ln θ of the posterior samples file (``name [unit]`` header in the order of the free parameters)."""
    lines = [ln for ln in path.read_text(encoding="utf-8").splitlines() if ln.strip() and not ln.startswith("#")]
    where = f"posterior samples file {str(path)!r}"
    if not lines:
        raise ParameterError(f"{where} holds no samples")
    names = [h.split("[")[0].strip() for h in lines[0].split(",")]
    if names != free:
        raise ParameterError(f"{where}: its columns {', '.join(names)} are not the fit's parameters "
                             f"{', '.join(free)}")
    try:
        vals = np.loadtxt(lines[1:], delimiter=",", ndmin=2)
    except ValueError as e:
        raise ParameterError(f"{where} is not a table of numbers ({e})") from None
    if vals.shape[0] < 2 or vals.shape[1] != len(free) or not (np.all(np.isfinite(vals)) and np.all(vals > 0)):
        raise ParameterError(f"{where}: the samples must be finite positive values, one column per parameter")
    eta = np.log(vals)
    if np.any(eta < problem.lo - 1e-6) or np.any(eta > problem.hi + 1e-6):
        raise ParameterError(f"{where}: samples lie outside the parameters' bounds: not this fit's")
    return eta


def load_fit(fit_file, *, posterior: bool = True):
    """The :class:`~.fitresult.FitResult` of a fit file, rebuilt from the data it names (module docstring).

    Every check is a one-line ParameterError: the data file found and unchanged (sha256), a kind whose likelihood
    needs nothing but the data, the model rebuilt giving the file's bond at the file's estimates, its likelihood
    there equal to the file's ln L, the refit's maximum the file's. ``posterior``: read the posterior samples the
    fit wrote beside it (``--bayes``) into ``.samples`` (then no profiles are computed: the band uses the samples);
    if they cannot be read, the profiles are computed and ``.warnings`` says why.
    """
    from .data import read_data
    from .estimate import Problem
    from .fitresult import fit_model
    from .likelihood import make_likelihood
    from .models import make_model

    p, bond, prov = _read_fit(fit_file)
    plan = _plan(p, prov)
    where = f"fit file {str(p)!r}"
    data = read_data(plan["data_file"], plan["kind"], n_unknown=plan["n_unknown"])
    try:
        model = make_model(plan["model"], free=plan["free"], kbt_j=plan["kbt_j"], scenario_bond=bond)
    except ParameterError as e:
        raise ParameterError(f"{where}: its model cannot be rebuilt: {e}") from None
    if not _same_bond(model.bond(plan["values"]), bond):
        raise ParameterError(f"{where}: the model rebuilt from it ({plan['model']} with {', '.join(plan['free'])} "
                             "free) does not give its bond at its estimates (a preset whose values changed since "
                             "the fit?): fit it again")
    eta_file = np.log(plan["values"])
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        lik = make_likelihood(data)
        ll_file = Problem(model, lik).loglik(eta_file)
        if not abs(ll_file - plan["log_likelihood"]) <= LOGLIK_TOL:
            raise ParameterError(f"{where}: the likelihood rebuilt from its data gives ln L = {ll_file:.8g} at its "
                                 f"estimates, not the file's {plan['log_likelihood']:.8g}: fit it again")
        samples = None
        note = plan["samples_note"] if posterior else ""
        if posterior and plan["samples_file"] is not None:
            try:
                samples = _read_samples(plan["samples_file"], plan["free"], Problem(model, lik))
            except (ParameterError, OSError, UnicodeDecodeError) as e:
                note = f"{e}; the profile likelihood is used instead"
        res = fit_model(model, lik, data, seed=plan["seed"], profiles=samples is None, extra_starts=[eta_file])
    if res.log_likelihood > plan["log_likelihood"] + LOGLIK_TOL:
        raise ParameterError(f"{where}: its estimates are not the maximum of its likelihood (ln L = "
                             f"{plan['log_likelihood']:.8g}; the refit finds {res.log_likelihood:.8g}): fit it again")
    if samples is not None:
        res.samples = samples
        res.bayes = {k: v for k, v in (plan["bayes"] or {}).items()}
        res.bayes["samples"] = int(samples.shape[0])
    elif not res.profiles:
        raise ParameterError(f"{where}: the profile likelihoods of the rebuilt fit could not be computed (the "
                             "maximisation kept finding better points): no band")
    if note:
        res.warnings.append(note)
    #: where the rebuilt fit came from, and why its posterior samples were not used (if they were not)
    res.rebuilt_from = {"fit_file": str(p), "data_file": str(plan["data_file"]), "samples_note": note}
    return res


def _leaves_out(fit) -> str:
    fixed = [f["name"] for f in fit.model.fixed()]
    parts = [f"{', '.join(fixed)} (held fixed in the fit)"] if fixed else []
    parts.append("the mechanics' own uncertainty (cell, tether, flow and force model taken as exact)")
    parts.append(f"the choice of the bond model ({fit.model.name})")
    return ", ".join(parts[:-1]) + " and " + parts[-1]


def survival_band(run, *, level: float = C.LEVEL_DEFAULT, fit=None):
    """The 95 % band (``level``) of a run's survival when its bond comes from a fit file ->
    :class:`~tetherflow.run.SurvivalBand`; ``fit``: the fit already rebuilt (default :func:`load_fit` of the run's
    ``bond_file``).

    Refused with a one-line ParameterError for a run without a fitted bond (a preset or user-defined bond carries
    no fit uncertainty), an invalid run (no survival to put a band on), or a fit that cannot be rebuilt.
    """
    from ..run import SurvivalBand
    from .predict import predict_survival

    sp, traj = run.spec, run.trajectory
    if run.bond is None:
        raise ParameterError("the run has no bond: there is no survival to put a band on")
    if not sp.bond_file:
        what = f"preset {sp.bond_preset}" if sp.bond_preset else "defined in the scenario file"
        raise ParameterError(f"the run's bond {run.bond.name} is {what}, not fitted ([bond] file = \"fit.toml\"): "
                             "it carries no fit uncertainty, so there is no band")
    if not traj.is_valid:
        raise ParameterError("the run is invalid: its survival is NaN, and there is no band")
    if fit is None:
        fit = load_fit(sp.bond_file)
    _p, file_bond, _prov = _read_fit(sp.bond_file)
    if not _same_bond(file_bond, run.bond):
        raise ParameterError(f"the fit file {sp.bond_file!r} no longer holds the run's bond (it changed since the "
                             "run): no band")
    t, f, index = _engine.bond_history(traj)
    if t.size < 2:
        raise ParameterError("the run's force history has fewer than two samples: no band")
    pr = predict_survival(fit, history=(t, f), level=level)
    n = traj.t.size
    lower, upper = np.full(n, np.nan), np.full(n, np.nan)
    lower[:index.size], upper[:index.size] = pr.lower[index], pr.upper[index]
    thinned = int(traj.info.get("save_every", 1)) > 1
    posterior = fit.samples is not None
    method = "posterior" if posterior else "profile"
    if posterior:
        n_draws = fit.samples.shape[0]
        step = max(1, n_draws // C.N_BAND_DRAWS)
        used = f"every {step}th of the {n_draws} draws" if step > 1 else f"the {n_draws} draws"
        how = (f"posterior samples: the {100 * (1 - level) / 2:g} and {100 * (1 + level) / 2:g} % quantiles of the "
               f"survival over {used} (emcee; prior: "
               f"{(fit.bayes or {}).get('prior', 'log-uniform within the bounds')})")
    else:
        how = (f"profile likelihood, propagated: the extremes of the survival over the parameters inside the "
               f"{100 * level:g} % likelihood region, 2 delta ln L <= {float(_chi2(level)):.4g}")
    note = getattr(fit, "rebuilt_from", {}).get("samples_note", "")
    notes = [note] if note else []
    if thinned:
        notes.append(f"along the run's saved samples (every {int(traj.info['save_every'])}th step)")
    data_file = getattr(fit.data, "source", "")
    return SurvivalBand(
        level=float(level), method=method, method_text=how, estimate=float(pr.estimate[-1]),
        lower=float(pr.lower[-1]), upper=float(pr.upper[-1]), lower_series=lower, upper_series=upper,
        fit_file=str(sp.bond_file), data_file=str(data_file), free=tuple(p.name for p in fit.model.free),
        fixed=tuple(x["name"] for x in fit.model.fixed()), leaves_out=_leaves_out(fit), notes=tuple(notes))


def _chi2(level):
    from scipy.stats import chi2

    return chi2.ppf(level, 1)


def with_band(run, *, level: float = C.LEVEL_DEFAULT):
    """The run with its survival band (``run.band``), or with ``run.band_note`` saying why there is none when its
    bond is fitted; a run whose bond is not fitted is returned as it is."""
    if run.bond is None or not run.spec.bond_file:
        return run
    try:
        return dataclasses.replace(run, band=survival_band(run, level=level), band_note="")
    except ParameterError as e:
        return dataclasses.replace(run, band=None, band_note=str(e))
