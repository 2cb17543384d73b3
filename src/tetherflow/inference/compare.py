"""Model choice: AIC, BIC and the likelihood-ratio test of Bell inside catch-slip (physics.md §10).

AIC = 2k − 2ℓ̂ (Akaike 1974), BIC = k ln n − 2ℓ̂ (Schwarz 1978); ΔBIC read on the scale of Kass & Raftery (1995).
Bell is nested in the two-pathway catch-slip model at a boundary (k_c -> 0 leaves x_c undefined; Evans et al.
2004), so the likelihood-ratio statistic 2(ℓ̂_cs − ℓ̂_bell) is not χ²-distributed (Self & Liang 1987): its p-value
comes from a parametric bootstrap under the fitted Bell model (Davison & Hinkley 1997, §4.2), p = (1 + #{LR* ≥
LR})/(B + 1), each replicate refitting both models to data simulated with the same design.
"""

from __future__ import annotations

import math

import numpy as np

from . import constants as C
from .estimate import Problem, fit_mle
from .models import make_model
from .synthetic import resample

__all__ = ["NESTED", "aic_weights", "catch_verdict", "comparison_table", "lr_bootstrap"]

#: (null, alternative) bond kinds that are nested, with how the null sits inside the alternative.
NESTED = {("bell", "catch_slip"): "k_c -> 0 (boundary; x_c undefined)"}


def aic_weights(rows) -> dict:
    """Akaike weights exp(-ΔAIC/2) / Σ exp(-ΔAIC/2) of a comparison table (Burnham & Anderson 2002, §2.9)."""
    a = min(r["aic"] for r in rows)
    w = {r["model"]: math.exp(-0.5 * (r["aic"] - a)) for r in rows}
    tot = sum(w.values())
    return {k: v / tot for k, v in w.items()}


def _evidence(delta: float) -> str:
    for cut, word in C.EVIDENCE_SCALE:
        if delta < cut:
            return word
    return "very strong"


def embed_bell_in_catch_slip(bell_fit, cs_model) -> np.ndarray:
    """A catch-slip start equal to the fitted Bell bond (k_s = k0, x_s = x_b, k_c at 10x its lower bound):
    ℓ_cs there equals ℓ_bell to ~1e-11, so the fitted catch-slip model is never worse than Bell."""
    vals = dict(zip(bell_fit.model.names, bell_fit.values, strict=True))
    eta = cs_model.ln_start.copy()
    for i, p in enumerate(cs_model.free):
        if p.name == "bond.k_s" and "bond.k0" in vals:
            eta[i] = math.log(vals["bond.k0"])
        elif p.name == "bond.x_s" and "bond.x_b" in vals:
            eta[i] = math.log(vals["bond.x_b"])
        elif p.name == "bond.k_c":
            eta[i] = math.log(p.lower * 10.0)
        elif p.name in vals:
            eta[i] = math.log(vals[p.name])
    return eta


def lr_bootstrap(bell_fit, cs_fit, lik, data, *, n_boot: int = C.N_BOOT_DEFAULT, seed: int = 0):
    """Parametric-bootstrap p-value of LR = 2(ℓ̂_cs − ℓ̂_bell) under the fitted Bell model.

    Returns (p, LR, LR* array). LR = 0 gives p = 1 without simulation (LR* >= 0 always); ``n_boot = 0`` gives
    p = None (not computed).
    """
    lr = max(0.0, 2.0 * (cs_fit.log_likelihood - bell_fit.log_likelihood))
    if n_boot <= 0:
        return None, lr, np.zeros(0)
    if lr <= 1e-8:
        return 1.0, lr, np.zeros(0)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 1978]))
    bond = bell_fit.bond
    mech = bell_fit.mechanics
    terms = bell_fit.problem.terms(bell_fit.eta)
    stats = np.empty(n_boot)
    for b in range(n_boot):
        d_b, lik_b = resample(data, bond, lik, mech, rng, terms=terms)
        p0 = Problem(bell_fit.model, lik_b)
        e0, l0 = fit_mle(p0, d_b, seed=seed + b + 1, extra_starts=[bell_fit.eta], quick=True)
        p1 = Problem(cs_fit.model, lik_b)

        class _B:  # the replicate's Bell fit, as embed_bell_in_catch_slip wants it
            model = bell_fit.model
            values = np.exp(e0)

        e_emb = embed_bell_in_catch_slip(_B, cs_fit.model)
        e1, l1 = fit_mle(p1, d_b, seed=seed + b + 1, extra_starts=[e_emb, cs_fit.eta], quick=True)
        stats[b] = max(0.0, 2.0 * (l1 - l0))
    p = (1.0 + np.sum(stats >= lr)) / (n_boot + 1.0)
    return float(p), lr, stats


def comparison_table(fits: list) -> list[dict]:
    """Rows {model, bond_kind, k, log_likelihood, aic, delta_aic, bic, delta_bic, lr_p, ...} for fits of several
    models to the same data; deltas relative to the best (smallest) AIC and BIC."""
    aic_min = min(f.aic for f in fits)
    bic_min = min(f.bic for f in fits)
    out = []
    for f in fits:
        out.append({"model": f.model.name, "bond_kind": f.model.kind, "k": f.k, "log_likelihood": f.log_likelihood,
                    "aic": f.aic, "delta_aic": f.aic - aic_min, "bic": f.bic, "delta_bic": f.bic - bic_min,
                    "lr_p": None, "lr_statistic": None, "lr_null": None})
    return out


def catch_verdict(bell_fit, cs_fit, p: float | None, lr: float, n_boot: int) -> dict:
    """Whether the data support catch behaviour, and how strongly (ΔBIC on the Kass-Raftery scale, the bootstrap
    LR p-value, and whether the fitted catch-slip lifetime actually rises with force somewhere in the data range)."""
    d_bic = bell_fit.bic - cs_fit.bic
    d_aic = bell_fit.aic - cs_fit.aic
    vals = dict(zip(cs_fit.model.names, cs_fit.values, strict=True))
    base = cs_fit.model.base
    k_c = vals.get("bond.k_c", base.k_c_1_s)
    x_c = vals.get("bond.x_c", base.x_c_m)
    k_s = vals.get("bond.k_s", base.k_s_1_s)
    x_s = vals.get("bond.x_s", base.x_s_m)
    kbt = cs_fit.kbt_j
    # lifetime maximum of k_c e^{-F x_c/kT} + k_s e^{F x_s/kT} (CatchSlipBond docstring)
    arg = (k_c * x_c) / (k_s * x_s) if k_s * x_s > 0 else math.inf
    f_star = kbt * math.log(arg) / (x_c + x_s) if arg > 0 and math.isfinite(arg) else (math.inf if arg > 0 else 0.0)
    f_data = _force_range(cs_fit.data)
    rises = f_star > 0 and (f_data is None or f_star > f_data[0])
    significant = p is not None and p < C.LR_ALPHA
    supported = d_bic > 0 and rises and (p is None or significant)
    strength = _evidence(abs(d_bic))
    if supported:
        statement = (f"the data support catch behaviour: {strength} evidence (ΔBIC = {d_bic:.3g} for catch-slip over "
                     "Bell)")
    elif d_bic > 0 and not rises:
        statement = (f"catch-slip fits better (ΔBIC = {d_bic:.3g}) but its fitted lifetime does not rise with force "
                     "within the data range: no catch behaviour")
    elif d_bic > 0:
        statement = (f"catch-slip is favoured by BIC (ΔBIC = {d_bic:.3g}) but the bootstrap likelihood-ratio test is "
                     f"not significant at {C.LR_ALPHA:g}: catch behaviour is not established")
    else:
        statement = (f"the data do not support catch behaviour: the Bell slip bond is preferred ({strength} evidence, "
                     f"ΔBIC = {-d_bic:.3g} for Bell)")
    if p is not None:
        statement += f"; LR = {lr:.3g}, bootstrap p = {p:.3g} ({n_boot} replicates under the fitted Bell bond)"
    else:
        statement += (f"; LR = {lr:.3g}, its bootstrap p-value not computed (--n-boot 0): the verdict rests on BIC "
                      "and the fitted lifetime alone")
    if f_star > 0 and math.isfinite(f_star):
        statement += f"; fitted catch-slip lifetime peaks at {f_star * 1e12:.3g} pN"
    # the force of the lifetime's peak, where it has one at a pulling force (none when it falls from F = 0 on, f* <= 0,
    # or when it never stops rising, f* infinite)
    peak = f_star if math.isfinite(f_star) and f_star > 0 else None
    return {"supported": bool(supported), "strength": strength, "delta_bic": d_bic, "delta_aic": d_aic,
            "lr_statistic": lr, "lr_p": p, "n_boot": n_boot, "lifetime_peak_force_n": peak, "statement": statement}


def _force_range(data):
    if hasattr(data, "force_range"):  # summary data (.summary)
        return data.force_range()
    if data.kind == "lifetimes":
        return float(data.force_n.min()), float(data.force_n.max())
    if data.kind == "ramp":
        return float(data.rupture_force_n.min()), float(data.rupture_force_n.max())
    return None


def fit_compared(primary, names, lik, data, *, free_mech, kbt_j, scenario, scenario_bond, seed, n_boot,
                 profiles=False, mech_bounds=None):
    """Fit the models ``names`` to the same data (same free mechanical keys as the primary fit, within the same
    bounds ``mech_bounds``, see :meth:`.models.Model.with_bounds`), build the comparison table (with the
    bootstrap LR p-value for Bell vs catch-slip; None with ``n_boot = 0``) and the catch verdict.

    Returns (table, verdict or None, {name: FitResult}).
    """
    from .fitresult import fit_model

    fits = {primary.model.name: primary}
    for name in names:
        if name in fits:
            continue
        m = make_model(name, free=None if not free_mech else _bond_keys_plus(name, kbt_j, scenario, scenario_bond,
                                                                             free_mech),
                       kbt_j=kbt_j, scenario=scenario, scenario_bond=scenario_bond,
                       mechanics_allowed=data.kind == "detachment").with_bounds(mech_bounds or {})
        extra = []
        bells = [f for f in fits.values() if f.model.kind == "bell"]
        if m.kind == "catch_slip" and bells:
            extra.append(embed_bell_in_catch_slip(bells[0], m))
        fits[name] = fit_model(m, lik, data, seed=seed, profiles=profiles, extra_starts=extra)
    # a catch-slip model fitted first (as the primary) must still be no worse than Bell: refit from the embedding
    bells = [f for f in fits.values() if f.model.kind == "bell"]
    for name, f in list(fits.items()):
        if f.model.kind == "catch_slip" and bells and f.log_likelihood < bells[0].log_likelihood:
            e = embed_bell_in_catch_slip(bells[0], f.model)
            p = f.problem
            from .estimate import maximize

            e2, l2 = maximize(p, e)
            if l2 > f.log_likelihood:
                refit = fit_model(f.model, lik, data, seed=seed, profiles=bool(f.profiles), extra_starts=[e2])
                fits[name] = refit
                if f is primary:
                    primary.__dict__.update(refit.__dict__)
    order = [primary.model.name] + [n for n in names if n != primary.model.name]
    ordered = [fits[n] for n in dict.fromkeys(order)]
    table = comparison_table(ordered)
    verdict = None
    bell = next((f for f in ordered if f.model.kind == "bell"), None)
    cs = next((f for f in ordered if f.model.kind == "catch_slip"), None)
    if bell is not None and cs is not None:
        p, lr, _ = lr_bootstrap(bell, cs, lik, data, n_boot=n_boot, seed=seed)
        for row in table:
            if row["model"] == cs.model.name:
                row["lr_p"], row["lr_statistic"], row["lr_null"] = p, lr, bell.model.name
                if p is None:
                    row["lr_p_note"] = "not computed (--n-boot 0: no bootstrap replicates)"
        verdict = catch_verdict(bell, cs, p, lr, n_boot)
    return table, verdict, fits


def _bond_keys_plus(name, kbt_j, scenario, scenario_bond, free_mech):
    m = make_model(name, kbt_j=kbt_j, scenario=scenario, scenario_bond=scenario_bond)
    return m.names + list(free_mech)
