"""The result of a fit: estimates, profile and Hessian intervals, identifiability, model choice, Bayes samples;
JSON, TOML (a bond usable in scenario files), plots and predictions with bands (physics.md §10)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..validation import ParameterError
from . import _engine
from . import constants as C
from .estimate import BetterOptimum, Problem, active_bounds, fit_mle, limited_ends, profile, standard_errors
from .quantities import SI_UNITS, display_quantity

__all__ = ["FitResult", "SI_UNITS", "display_quantity", "fit_model"]

@dataclass
class FitResult:
    """One fitted model. Values in SI; η = ln(value) is the scale of the optimiser.

    Attributes: ``data``, ``model`` (:class:`~.models.Model`), ``eta`` (η̂), ``log_likelihood`` (ℓ̂), ``se``
    (standard errors in η from the observed information, NaN where undefined), ``profiles`` (index ->
    :class:`~.estimate.ProfileResult`), ``comparison`` (list of dicts, with ``--compare``), ``catch`` (the verdict on
    catch behaviour when Bell and catch-slip were compared), ``samples`` (posterior draws of η, with ``bayes``).
    """

    data: object
    model: object
    problem: object
    eta: np.ndarray
    log_likelihood: float
    se: np.ndarray
    cov: object = None
    interior: list = field(default_factory=list)
    profiles: dict = field(default_factory=dict)
    comparison: list | None = None
    catch: dict | None = None
    others: dict = field(default_factory=dict)
    samples: np.ndarray | None = None
    bayes: dict | None = None
    seed: int = 0
    restarts: int = 0
    warnings: list = field(default_factory=list)
    #: Parameters held at a bound where the likelihood still rises outward: {index: (side, slope)}
    #: (:func:`~.estimate.active_bounds`); the others' intervals then hold only given those bounds.
    active: dict = field(default_factory=dict)
    #: True when the data kind was told from the file's header (no ``--data``).
    kind_inferred: bool = False
    #: Threshold of the profile deviance for the 95 % intervals (3.841, or larger when a nuisance parameter such as
    #: a common n is profiled out: the likelihood's ``profile_threshold``), and the multiplier of the Wald interval.
    threshold: float = C.CHI2_1_95
    wald_z: float = C.Z_95
    #: Nuisance parameters fitted besides the model's (a common n of means whose n is not reported): dicts with
    #: name, value, ci95, tag, method, note (the likelihood's ``nuisance``).
    nuisance: list = field(default_factory=list)

    # -- basic numbers -----------------------------------------------------------------------------------------
    @property
    def values(self) -> np.ndarray:
        """Estimates in SI, in the order of ``model.free``."""
        return np.exp(self.eta)

    @property
    def k(self) -> int:
        """Fitted parameters: the model's free ones plus the nuisance ones (a common n), as AIC and BIC count them."""
        return self.model.k + int(getattr(self.problem.lik, "n_nuisance", 0) if self.problem is not None else 0)

    @property
    def n(self) -> int:
        return self.data.n

    @property
    def aic(self) -> float:
        """AIC = 2k − 2ℓ̂ (Akaike 1974; physics.md §10)."""
        return 2.0 * self.k - 2.0 * self.log_likelihood

    @property
    def bic(self) -> float:
        """BIC = k ln n − 2ℓ̂ (Schwarz 1978; physics.md §10), n = observations (cells for detachment data)."""
        return self.k * math.log(self.n) - 2.0 * self.log_likelihood

    @property
    def kbt_j(self) -> float:
        return self.model.kbt_j

    @property
    def synthetic(self) -> bool:
        return bool(getattr(self.data, "synthetic", False))

    @property
    def provenance(self) -> str:
        """Tag of the fitted bond: "synthetic" for synthetic data; else the base bond's tag when parameters were left
        fixed at [synthetic] or [recalled] preset values; else "derived" (fitted here)."""
        if self.synthetic:
            return "synthetic"
        if self.model.fixed() and self.model.base.provenance in ("synthetic", "recalled"):
            return self.model.base.provenance
        return "derived"

    @property
    def bond(self):
        """The fitted bond, tagged with :attr:`provenance`."""
        return self.model.bond(self.values, name=f"fit_{self.model.name}", provenance=self.provenance)

    @property
    def mechanics(self) -> tuple:
        """((key, SI value), ...) of the fitted mechanical parameters."""
        return self.model.mechanics(self.values)

    def scenario(self):
        """The data's scenario with the fitted mechanics (None for lifetimes and ramps without a scenario)."""
        sc = self.model.scenario
        if sc is None:
            return None
        for key, v in self.mechanics:
            sc = _engine.with_parameter(sc, key, v)
        return sc

    # -- parameters ----------------------------------------------------------------------------------------------
    def _hessian_interval(self, i, p):
        """exp(η̂ ± 1.96 se), or None where the observed information is (nearly) singular: the interval would not
        fit in a float or would span the parameter's whole range (it then says nothing the bounds do not)."""
        se = self.se[i]
        if not np.isfinite(se):
            return None
        lo, hi = self.eta[i] - self.wald_z * se, self.eta[i] + self.wald_z * se
        ln_lo, ln_hi = p.ln_bounds
        if not (abs(lo) < C.EXP_LN_MAX and abs(hi) < C.EXP_LN_MAX) or (lo <= ln_lo and hi >= ln_hi):
            return None
        return [math.exp(lo), math.exp(hi)]

    def _bound_text(self, p, side) -> str:
        v = p.lower if side == "lower" else p.upper
        why = p.lower_why if side == "lower" else p.upper_why
        return display_quantity(p.name, p.kind, v, 4) + (f", {why}" if why else "")

    def parameters(self) -> list[dict]:
        """One dict per free parameter: name, value (SI), unit, ci95 (profile) or None, identifiable, the Hessian
        interval, whether the estimate sits on a bound, and whether that bound (not the data) holds it there
        (``bound_active``; the other parameters then carry ``conditional_on`` and their profile interval moves
        to ``ci95_conditional``: it holds only given that bound, physics.md §10)."""
        out = []
        active = self.active or {}
        pinned = [self.model.free[j].name for j in active]
        for i, p in enumerate(self.model.free):
            pr = self.profiles.get(i)
            v = float(self.values[i])
            ci = None
            ident = None
            lim = {"lower": None, "upper": None}
            if pr is not None:
                ident = pr.identifiable
                if ident:
                    ci = [math.exp(pr.lower), math.exp(pr.upper)]
                lim = {"lower": None if pr.lower is None else math.exp(pr.lower),
                       "upper": None if pr.upper is None else math.exp(pr.upper)}
            se = self.se[i]
            hci = self._hessian_interval(i, p)
            at = None
            if self.eta[i] - p.ln_bounds[0] <= C.AT_BOUND_LN:
                at = "lower"
            elif p.ln_bounds[1] - self.eta[i] <= C.AT_BOUND_LN:
                at = "upper"
            d = {"name": p.name, "value": v, "unit": SI_UNITS[p.kind], "ci95": ci, "identifiable": ident,
                 "ci95_hessian": hci, "se_ln": float(se) if np.isfinite(se) else None, "at_bound": at,
                 "bounds": [p.lower, p.upper], "mechanical": p.mechanical}
            if pr is not None and not ident:
                d["profile_limits"] = lim
                d["note"] = ("not identifiable from these data: the profile likelihood stays below the 95 % "
                             f"threshold ({self.threshold:.4g}) up to the "
                             + " and ".join(s for s, b in (("lower", pr.lower_at_bound), ("upper", pr.upper_at_bound))
                                            if b) + " bound")
            if i in active:
                side, slope = active[i]
                d["bound_active"] = True
                d["identifiable"] = False
                d["ci95"] = None
                d["note"] = (f"held at its {side} bound ({self._bound_text(p, side)}) by the bound, not by the data: "
                             f"the likelihood still rises beyond it ({slope:.3g} in ln L per e-fold), so the data "
                             f"ask for a {'smaller' if side == 'lower' else 'larger'} value than the fit allows; not "
                             "identifiable")
            elif pr is not None and ident and (pr.lower_limited_by or pr.upper_limited_by):
                others = list(dict.fromkeys(pr.lower_limited_by + pr.upper_limited_by))
                ends = " and ".join(s for s, b in (("lower", pr.lower_limited_by), ("upper", pr.upper_limited_by))
                                    if b)
                d["conditional_on"] = others
                d["ci95_conditional"] = ci
                d["ci95"] = None
                d["identifiable"] = False
                held = "is held by its bound" if len(others) == 1 else "are held by their bounds"
                d["note"] = (f"not determined by these data on their own: the {ends} end of its 95 % profile "
                             f"interval exists only because {', '.join(others)} {held} there")
            elif active:
                others = [n for n in pinned if n != p.name]
                held = f"with {', '.join(others)} held at {'its bound' if len(others) == 1 else 'their bounds'}"
                d["conditional_on"] = others
                if ident:
                    d["ci95_conditional"] = ci
                    d["ci95"] = None
                    d["identifiable"] = False
                    d["note"] = ("not determined by these data on their own: its 95 % profile interval holds "
                                 f"only {held}")
                elif ident is False:
                    d["note"] += f"; and that profile holds only {held}"
                else:
                    d["note"] = f"its estimate holds only {held}"
            if self.bayes is not None and "intervals" in self.bayes:
                d["credible95"] = self.bayes["intervals"][i]
            out.append(d)
        return out

    def start_text(self) -> str:
        """Where the maximum-likelihood search started (what the estimate does not depend on, when the data
        identify the parameters): the data-driven estimates, the base bond's values and the scattered design."""
        st = getattr(self.problem, "starts", None)
        if not st:
            return ""
        parts = []
        if st["data"]:
            how = {"lifetimes": "per-force rates against force",
                   "ramp": "Bell-Evans: mean rupture force against ln(loading rate)"}.get(self.data.kind, "")
            parts.append(f"{st['data']} from the data" + (f" ({how})" if how else ""))
        parts.append(f"1 from {self.model.base_source or 'the base bond'}")
        if st["given"]:
            parts.append(f"{st['given']} from a nested model's fit")
        if st["rate_scale"]:
            parts.append("1 from it with all rates rescaled")
        if st["design"]:
            parts.append(f"{st['design']} of {st['candidates']} points scattered around it")
        text = f"best of {st['searches']} local searches: " + ", ".join(parts)
        if self.model.mechanical.any():
            text += "; free mechanics from the scenario's values"
        return text

    def to_json(self) -> dict:
        """The JSON object printed by ``tetherflow fit --json`` (values in SI with their units named)."""
        d = {
            "data": self.data.kind,
            "model": self.model.name,
            "bond_kind": self.model.kind,
            "n": self.n,
            "k": self.k,
            "kbt_j": self.kbt_j,
            "log_likelihood": self.log_likelihood,
            "aic": self.aic,
            "bic": self.bic,
            "parameters": self.parameters(),
            "fixed": self.model.fixed(),
            "data_file": self.data.source,
            "data_kind_inferred": bool(self.kind_inferred),
            "data_sha256": self.data.sha256,
            "synthetic_data": self.synthetic,
            "interval_method": self.interval_method(),
            "tetherflow_version": _engine.version(),
            "seed": self.seed,
            "structure": self.model.description,
            "base_values": self.model.base_source,
            "starts": self.start_text(),
            "warnings": list(self.warnings),
        }
        if self.data.kind == "detachment":
            lik = self.problem.lik
            d["radius_spread"] = lik.radius_spread
            d["simulations"] = lik.n_simulations
        if self.nuisance:
            d["nuisance"] = [dict(x) for x in self.nuisance]
        if self.comparison is not None:
            d["comparison"] = self.comparison
        if self.catch is not None:
            d["catch_behaviour"] = self.catch
        if self.bayes is not None:
            d["bayes"] = {k: v for k, v in self.bayes.items() if k != "intervals"}
        return d

    def interval_method(self) -> str:
        """How the intervals were obtained (JSON ``interval_method``, the fit file's ``method``)."""
        if self.nuisance:
            names = ", ".join(x["name"] for x in self.nuisance)
            return (f"profile likelihood with the nuisance parameter {names} profiled out, threshold "
                    f"{self.threshold:.4g} (95 %: N ln(1 + t^2/(N - k)), Student's t with N - k degrees of freedom, "
                    f"N = {self.data.n_rows} rows, k = {self.model.k}); ci95_hessian: exp(ln estimate +- "
                    f"{self.wald_z:.4g} se), observed information on the log scale")
        return (f"profile likelihood, threshold {self.threshold:.3f} (95 %); ci95_hessian: "
                f"exp(ln estimate +- {self.wald_z:.3g} se), observed information on the log scale")

    # -- outputs ------------------------------------------------------------------------------------------------
    def write_toml(self, path, *, data_path=None):
        """Write the fitted bond as TOML with a ``[bond]`` section usable by scenario files and a ``[bond.fit]``
        provenance table (see :mod:`.fitfile`)."""
        from .fitfile import write_fit_toml

        return write_fit_toml(self, path, data_path=data_path)

    def write_samples(self, path):
        """Write the posterior samples (SI, one column per parameter) as CSV, atomically (needs ``bayes``)."""
        from .bayes import write_samples

        return write_samples(self, path)

    def plot(self, path, **kwargs):
        """Draw the data with the fit and its 95 % band into a PNG (see :mod:`.plots`)."""
        from .plots import plot_fit

        return plot_fit(self, path, **kwargs)

    def predict_survival(self, t_s=None, **kwargs):
        """Survival with a 95 % band (see :func:`.predict.predict_survival`)."""
        from .predict import predict_survival

        return predict_survival(self, t_s, **kwargs)

    def predict_lifetime(self, force_n, **kwargs):
        """Mean lifetime at constant force with a 95 % band (see :func:`.predict.predict_lifetime`)."""
        from .predict import predict_lifetime

        return predict_lifetime(self, force_n, **kwargs)

    def summary_lines(self) -> list[str]:
        """Human-readable summary (the text output of ``tetherflow fit``)."""
        inferred = " (kind told from the header; --data overrides)" if self.kind_inferred else ""
        lines = [f"data        {self.data.describe()}{inferred}",
                 f"model       {self.model.name} ({self.model.description}); k_BT = {self.kbt_j * 1e21:.4g} pN nm"]
        starts = self.start_text()
        if starts:
            lines.append(f"start       {starts}")
        for f in self.model.fixed():
            kind = {"1/s": "rate", "m": "length", "N/m": "stiffness"}[f["unit"]]
            lines.append(f"fixed       {f['name']} = {display_quantity(f['name'], kind, f['value'], 5)} (from "
                         f"{self.model.base_source or 'the base bond'})")
        lines.append(f"fit         ln L = {self.log_likelihood:.6g}, AIC = {self.aic:.6g}, BIC = {self.bic:.6g} "
                     f"(n = {self.n}, k = {self.k})")
        for p, par in zip(self.parameters(), self.model.free, strict=True):
            v = display_quantity(par.name, par.kind, p["value"], 5)
            if p.get("bound_active"):
                side = p["at_bound"]
                ci = (f"held by its {side} bound, not by the data (they ask for a "
                      f"{'smaller' if side == 'lower' else 'larger'} value): not identifiable")
            elif p.get("ci95_conditional") is not None:
                lo = display_quantity(par.name, par.kind, p["ci95_conditional"][0], 4)
                hi = display_quantity(par.name, par.kind, p["ci95_conditional"][1], 4)
                cond = p["conditional_on"]
                ci = (f"not determined by the data: 95 % profile CI [{lo}, {hi}] holds only with "
                      f"{', '.join(cond)} at {'its bound' if len(cond) == 1 else 'their bounds'}")
            elif p["ci95"] is not None:
                lo = display_quantity(par.name, par.kind, p["ci95"][0], 4)
                hi = display_quantity(par.name, par.kind, p["ci95"][1], 4)
                ci = f"95 % profile CI [{lo}, {hi}]"
            elif p["identifiable"] is False:
                ci = "not identifiable from these data (profile reaches a bound below the threshold)"
            else:
                ci = "no interval computed"
            if p["ci95_hessian"] is not None:
                lo = display_quantity(par.name, par.kind, p["ci95_hessian"][0], 4)
                hi = display_quantity(par.name, par.kind, p["ci95_hessian"][1], 4)
                ci += f"; Hessian [{lo}, {hi}]"
            lines.append(f"  {p['name']:<22} {v:<18} {ci}")
        for x in self.nuisance:
            lo, hi = x.get("ci95_lower"), x.get("ci95_upper")
            ci = (f"95 % CI [{'-' if lo is None else f'{lo:.4g}'}, {'-' if hi is None else f'{hi:.4g}'}]"
                  f" ({x['method']}; maximum likelihood {x['mle']:.4g})")
            lines.append(f"  {x['name'] + ' (nuisance)':<22} {x['value']:<18.5g} {ci} [{x['tag']}]")
        if self.nuisance:
            lines.append(f"intervals   {self.interval_method()}")
        if self.comparison:
            lines.append("comparison  model          k    ln L         AIC      dAIC      BIC      dBIC   LR p")
            for c in self.comparison:
                lr = "" if c.get("lr_p") is None else f"{c['lr_p']:.3g}"
                if c.get("lr_p_note"):
                    lr = "not computed"
                lines.append(f"            {c['model']:<14} {c['k']:<4} {c['log_likelihood']:<12.6g} "
                             f"{c['aic']:<8.5g} {c['delta_aic']:<9.3g} {c['bic']:<8.5g} {c['delta_bic']:<6.3g} {lr}")
            notes = [c["lr_p_note"] for c in self.comparison if c.get("lr_p_note")]
            if notes:
                lines.append(f"            LR p {notes[0]}")
        if self.catch is not None:
            lines.append(f"catch       {self.catch['statement']}")
        if self.bayes is not None:
            lines.append(f"bayes       {self.bayes['summary']}")
        if self.synthetic:
            lines.append("note        the data are labelled SYNTHETIC (made by a program, not measured)")
        for w in self.warnings:
            lines.append(f"warning     {w}")
        return lines


def fit_model(model, lik, data, *, seed: int = 0, profiles: bool = True, extra_starts=()) -> FitResult:
    """Maximum likelihood, standard errors and (optionally) profile intervals of every free parameter.

    If profiling finds a point better than the maximum, the fit restarts from it (at most MAX_RESTARTS times).
    """
    problem = Problem(model, lik)
    # a nuisance parameter profiled out of the likelihood (a common n) widens the profile threshold
    threshold = lik.profile_threshold(model.k) if getattr(lik, "n_nuisance", 0) else C.CHI2_1_95
    try:
        eta, ll = fit_mle(problem, data, seed=seed, extra_starts=extra_starts)
    except ParameterError as e:
        hints = data_hints(data)
        if not hints:
            raise
        raise ParameterError(f"{e}; {'; '.join(hints)}") from None
    restarts = 0
    while True:
        se, cov, interior = standard_errors(problem, eta)
        profs = {}
        if not profiles:
            break
        try:
            for j in range(problem.p):
                profs[j] = profile(problem, eta, ll, j, se[j], threshold=threshold)
            break
        except BetterOptimum as b:
            restarts += 1
            from .estimate import maximize

            eta, ll = maximize(problem, b.eta)
            if restarts >= C.MAX_RESTARTS:
                profs = {}
                se, cov, interior = standard_errors(problem, eta)
                break
    res = FitResult(data=data, model=model, problem=problem, eta=eta, log_likelihood=ll, se=se, cov=cov,
                    interior=interior, profiles=profs, seed=seed, restarts=restarts, threshold=threshold)
    if getattr(lik, "n_nuisance", 0):
        res.wald_z = lik.wald_z(model.k)
        res.nuisance = lik.nuisance(problem.terms(eta), model.k)
    res.active = active_bounds(problem, eta, ll)
    for pr in profs.values():
        limited_ends(problem, pr)
    res.warnings.extend(getattr(lik, "warnings", []))
    if profiles and not profs:
        res.warnings.append("profiles: the maximisation kept finding better points; intervals were not computed")
    res.warnings.extend(_identifiability_warnings(res, lik))
    return res


def data_hints(data) -> list[str]:
    """Plain features of a data set that make a bond model unidentifiable or push it to a bound (for warnings)."""
    out = []
    if data.kind == "lifetimes":
        t, f = data.lifetime_s, data.force_n
        if data.n_rows == 1:
            out.append("there is a single lifetime")
        elif np.unique(f).size == 1:
            out.append(f"every lifetime is at one force ({f[0] * 1e12:.4g} pN): a rate at one force cannot tell k0 "
                       "from x_b")
        med = float(np.median(t))
        i = int(np.argmax(t))
        if data.n_rows > 2 and med > 0 and t[i] > C.OUTLIER_RATIO * med:
            where = f", line {data.row_lines[i]}" if getattr(data, "row_lines", ()) else ""
            out.append(f"the longest lifetime ({t[i]:.3g} s{where}) is {t[i] / med:.3g} times the median")
    elif data.kind == "ramp":
        f, r = data.rupture_force_n, data.loading_rate_n_s
        if np.ptp(f) == 0:
            out.append(f"every rupture force is the same ({f[0] * 1e12:.4g} pN)")
        elif all(np.ptp(f[r == x]) == 0 for x in np.unique(r)):
            out.append("at each loading rate every rupture force is the same")
        med = float(np.median(f))
        if data.n_rows > 2 and med > 0 and f.max() > C.OUTLIER_RATIO * med:
            i = int(np.argmax(f))
            where = f", line {data.row_lines[i]}" if getattr(data, "row_lines", ()) else ""
            out.append(f"the largest rupture force ({f[i] * 1e12:.3g} pN{where}) is {f[i] / med:.3g} times the "
                       "median")
    elif hasattr(data, "force_range") and data.kind != "ramp_means":  # summary data at constant forces
        lo, hi = data.force_range()
        if lo == hi:
            out.append(f"every value is at one force ({lo * 1e12:.4g} pN): a rate at one force cannot tell k0 from "
                       "x_b")
    elif data.kind == "detachment":
        if np.all(data.attached == data.total):
            out.append("every cell stayed attached at every shear rate: the data bound the rates from above only")
        elif np.all(data.attached == 0):
            out.append("no cell stayed attached at any shear rate: the data bound the rates from below only")
    return out


def _identifiability_warnings(res, lik) -> list[str]:
    out = []
    names = [p.name for p in res.model.free]
    params = res.parameters()
    hints = data_hints(res.data)
    mech = [p.name for p in res.model.free if p.mechanical]
    if mech and any(d.get("bound_active") or d.get("conditional_on") or d["identifiable"] is False for d in params):
        hints.append(f"{', '.join(mech)} and the bond parameters trade off in detachment data: fix "
                     f"{'it' if len(mech) == 1 else 'them'} at measured values, or add data that constrain "
                     f"{'it' if len(mech) == 1 else 'them'} (docs/inference.md §5)")
    spread = getattr(lik, "radius_spread", 0.0)
    if res.active and spread > 0 and not mech:
        hints.append(f"with --radius-spread {spread:g} the model's attached fraction cannot fall with shear rate "
                     "as steeply as the data do (a smaller spread may fit)")
    hint = "; ".join(hints) if hints else "check the data for outliers, identical values or wrong units"
    if res.active:
        held = []
        for j, (side, _slope) in res.active.items():
            p = res.model.free[j]
            held.append(f"{p.name} at its {side} bound ({res._bound_text(p, side)})")
        others = [n for j, n in enumerate(names) if j not in res.active]
        text = (f"{' and '.join(held)}: held there by the bound, not by the data (the likelihood still rises "
                f"beyond {'it' if len(held) == 1 else 'them'}); {hint}")
        if others:
            text += (f"; the intervals of {', '.join(others)} hold only given "
                     f"{'that bound' if len(res.active) == 1 else 'those bounds'} and are not reported as "
                     "identifiable")
        out.append(text)
    elif res.profiles and not any(d["identifiable"] for d in params):
        out.append(f"no parameter is identifiable from these data: {hint}")
    else:
        cond = [d for d in params if d.get("conditional_on") and d.get("ci95_conditional") is not None]
        if cond:
            out.append("; ".join(f"{d['name']}: its 95 % interval exists only because "
                                 f"{', '.join(d['conditional_on'])} is held by a bound at its end" for d in cond)
                       + f": not reported as identifiable ({hint})")
    n_rej = getattr(lik, "n_rejected", 0)
    if n_rej:
        out.append(f"{n_rej} trial value{'s' if n_rej > 1 else ''} of the free mechanics gave no valid simulation "
                   f"and {'were' if n_rej > 1 else 'was'} rejected as a step of the search (the first: "
                   f"{lik.rejected_reason})")
    return out
