"""Synthetic data drawn with the package's own stochastic samplers (for tests, examples, benchmarks and the
parametric bootstrap). Everything made here is labelled synthetic.

- Lifetimes: :meth:`Bond.sample_rupture_times` on a constant-force history [0, c] (censored at c).
- Ramps: the same sampler on a ramp history F = r t (Evans & Ritchie 1997).
- Detachment: the same sampler along the engine's tension history of each shear rate (physics.md §5, §10);
  a cell counts as attached if its bond is intact when the survival is read (the row's time or the wall).

- Summary data (lifetime means, off-rates, survival curves, mean rupture forces): the same samplers, summarised as
  a paper prints them; and their parametric bootstrap (:func:`resample_summary`).

The sampler is exact for piecewise-linear F (Gillespie 1977 with time-dependent rates, bonds.py).
"""

from __future__ import annotations

import math

import numpy as np

from ..validation import ParameterError
from . import _engine
from . import constants as C
from . import summary_constants as SC
from .events import DetachmentData, LifetimeData, RampData
from .summary import LifetimeMeansData, OffRateData, RampMeansData, SurvivalCurveData, _pn

__all__ = ["resample", "resample_summary", "sample_detachment", "sample_lifetime_means", "sample_lifetimes",
           "sample_off_rates", "sample_ramp", "sample_ramp_means", "sample_survival_curve"]

_HORIZON_MEAN_LIFETIMES = C.HORIZON_MEAN_LIFETIMES


def _horizon(bond, f):
    m = float(bond.mean_lifetime(f))
    if not math.isfinite(m) or m <= 0:
        return 1e12
    return m * _HORIZON_MEAN_LIFETIMES


def sample_lifetimes(bond, forces_n, n_per_force, *, censor_s=None, seed=0, source="synthetic") -> LifetimeData:
    """Lifetimes at each constant force (N), n_per_force each, right-censored at ``censor_s`` (s; None = never),
    drawn with ``bond.sample_rupture_times`` on the history t = [0, c], F = [F, F]. Labelled synthetic."""
    rng = np.random.default_rng(seed)
    fs, ts, cs = [], [], []
    for f in np.atleast_1d(np.asarray(forces_n, dtype=float)):
        c = censor_s if censor_s is not None else _horizon(bond, f)
        t = bond.sample_rupture_times(np.array([0.0, c]), np.array([f, f]), int(n_per_force), seed=rng)
        cens = ~np.isfinite(t) | (t >= c)
        fs.append(np.full(t.size, f))
        ts.append(np.where(cens, c, t))
        cs.append(cens)
    return LifetimeData.from_arrays(np.concatenate(fs), np.concatenate(ts), np.concatenate(cs), synthetic=True,
                                    source=source, notes=(f"synthetic: {bond.kind} bond {bond.name}, seed {seed}",))


_RAMP_SAMPLER_STEPS = C.RAMP_SAMPLER_STEPS
_RAMP_SURVIVAL_END = C.RAMP_SURVIVAL_END


def _ramp_history(bond, r):
    """A ramp history F = r t from 0 to a force where S < 1e-15 (doubling from 10 pN, at most 1 N)."""
    f_hi = 10e-12
    while True:
        f = np.linspace(0.0, f_hi, _RAMP_SAMPLER_STEPS + 1)
        s = bond.survival(f / r, f)[-1]
        if s < _RAMP_SURVIVAL_END or f_hi >= C.MAX_BOND_FORCE_N:
            return f / r, f
        f_hi = min(2.0 * f_hi, C.MAX_BOND_FORCE_N)


def _ramp_forces(bond, r, n, rng):
    """n rupture forces under F = r t: the sampler on a piecewise-linear ramp history (exact on each step)."""
    t, f = _ramp_history(bond, r)
    times = bond.sample_rupture_times(t, f, int(n), seed=rng)
    return np.where(np.isfinite(times), times * r, np.nan)


def sample_ramp(bond, loading_rates_n_s, n_per_rate, *, seed=0, source="synthetic") -> RampData:
    """Rupture forces at each loading rate (N/s), n_per_rate each, drawn with ``bond.sample_rupture_times`` on the
    ramp history F = r t. Bonds that survive to 1 N are dropped (none do for slip bonds). Labelled synthetic."""
    rng = np.random.default_rng(seed)
    rs, fs = [], []
    for r in np.atleast_1d(np.asarray(loading_rates_n_s, dtype=float)):
        f = _ramp_forces(bond, r, n_per_rate, rng)
        f = f[np.isfinite(f) & (f > 0)]
        rs.append(np.full(f.size, r))
        fs.append(f)
    return RampData.from_arrays(np.concatenate(rs), np.concatenate(fs), synthetic=True, source=source,
                                notes=(f"synthetic: {bond.kind} bond {bond.name}, seed {seed}",))


def sample_detachment(bond, scenario, shear_rates_1_s, total, *, time_s=None, seed=0,
                      source="synthetic") -> DetachmentData:
    """Attached counts of ``total`` cells at each shear rate: each cell's bond is sampled along the engine's
    tension history (the scenario with that shear rate; force = tension clipped at 0) and counted attached if
    intact at ``time_s`` (or at the wall when None; after the wall the cell counts as attached). Synthetic."""
    rng = np.random.default_rng(seed)
    s_all = np.atleast_1d(np.asarray(shear_rates_1_s, dtype=float))
    n_all = np.broadcast_to(np.asarray(total), s_all.shape).astype(np.int64)
    t_all = np.full(s_all.shape, np.nan) if time_s is None else np.broadcast_to(
        np.asarray(time_s, dtype=float), s_all.shape)
    att = []
    for s, n, tr in zip(s_all, n_all, t_all, strict=True):
        sc = _engine.with_shear_rate(scenario, s)
        if math.isfinite(tr):
            sc = _engine.with_time_window(sc, tr)
        t, f, _reached, t_end, _ = _engine.tension_history(sc)
        read = t_end if not math.isfinite(tr) else min(tr, t_end)
        times = bond.sample_rupture_times(t, f, int(n), seed=rng)
        att.append(int(np.sum(~(times <= read))))
    return DetachmentData.from_arrays(s_all, np.array(att), n_all, None if time_s is None else t_all,
                                      synthetic=True, source=source,
                                      notes=(f"synthetic: {bond.kind} bond {bond.name}, seed {seed}",))


# ---------------------------------------------------------------------------------------------------------------
# synthetic summary data (the package's own sampler) and the parametric bootstrap
# ---------------------------------------------------------------------------------------------------------------


def _lifetimes_at(bond, f, n, rng):
    """n lifetimes at constant force f, uncensored (a bond still bound after 50 mean lifetimes counts as breaking
    there: probability e^-50 for an exponential)."""
    h = _horizon(bond, f)
    t = bond.sample_rupture_times(np.array([0.0, h]), np.array([f, f]), int(n), seed=rng)
    return np.where(np.isfinite(t), t, h)


def _spreads(report):
    parts = set(str(report).replace("+", ",").replace(" ", "").split(","))
    bad = parts - {"n", "sem", "sd"}
    if bad or not parts & {"n", "sem"}:
        raise ParameterError(f"report = {report!r}: must name n and/or sem (and optionally sd), e.g. 'n', 'sem', "
                             "'n,sem'")
    return parts


def _note(bond, seed):
    return (f"synthetic: {bond.kind} bond {bond.name}, seed {seed}",)


def sample_lifetime_means(bond, forces_n, n, *, report="n", seed=0, source="synthetic") -> LifetimeMeansData:
    """Mean lifetimes of ``n`` lifetimes at each constant force (N), drawn with ``bond.sample_rupture_times``;
    ``report`` names what the rows give: ``"n"``, ``"sem"``, ``"n,sem"``, ``"n,sd"`` (sd with ddof 1), or
    ``"none"`` (the means only, read with ``n_unknown="common"``). Synthetic."""
    parts = {"none"} if report == "none" else _spreads(report)
    rng = np.random.default_rng(seed)
    rows = []
    for f in np.atleast_1d(np.asarray(forces_n, dtype=float)):
        t = _lifetimes_at(bond, f, n, rng)
        sd = float(t.std(ddof=1)) if t.size > 1 else math.nan
        rows.append((f, t.mean(), t.size, sd / math.sqrt(t.size), sd))
    r = np.array(rows)
    if "none" in parts:
        return LifetimeMeansData.from_arrays(r[:, 0], r[:, 1], n_unknown="common", synthetic=True, source=source,
                                             notes=_note(bond, seed))
    return LifetimeMeansData.from_arrays(r[:, 0], r[:, 1], r[:, 2] if "n" in parts else None,
                                         r[:, 3] if "sem" in parts else None, r[:, 4] if "sd" in parts else None,
                                         synthetic=True, source=source, notes=_note(bond, seed))


def sample_off_rates(bond, forces_n, n, *, report="n", seed=0, source="synthetic") -> OffRateData:
    """Off-rates k̂ = 1/mean of ``n`` lifetimes at each force, with sem = sem of the mean / mean² (delta method);
    ``report`` as in :func:`sample_lifetime_means` (no sd; ``"none"``: the off-rates only). Synthetic."""
    parts = {"none"} if report == "none" else _spreads(report) - {"sd"}
    rng = np.random.default_rng(seed)
    rows = []
    for f in np.atleast_1d(np.asarray(forces_n, dtype=float)):
        t = _lifetimes_at(bond, f, n, rng)
        m = t.mean()
        sem_m = float(t.std(ddof=1)) / math.sqrt(t.size) if t.size > 1 else math.nan
        rows.append((f, 1.0 / m, t.size, sem_m / (m * m)))
    r = np.array(rows)
    if "none" in parts:
        return OffRateData.from_arrays(r[:, 0], r[:, 1], n_unknown="common", synthetic=True, source=source,
                                       notes=_note(bond, seed))
    return OffRateData.from_arrays(r[:, 0], r[:, 1], r[:, 2] if "n" in parts else None,
                                   r[:, 3] if "sem" in parts else None, synthetic=True, source=source,
                                   notes=_note(bond, seed))


def sample_survival_curve(bond, forces_n, n0, times_s, *, fraction=False, seed=0,
                          source="synthetic") -> SurvivalCurveData:
    """Survival curves: ``n0`` bonds at each constant force (N), the number still bound at each of ``times_s``
    (s, > 0), drawn with ``bond.sample_rupture_times``; ``fraction`` writes fractions with n0. Synthetic."""
    rng = np.random.default_rng(seed)
    times = np.sort(np.atleast_1d(np.asarray(times_s, dtype=float)))
    fs, ts, rem = [], [], []
    for f in np.atleast_1d(np.asarray(forces_n, dtype=float)):
        t = bond.sample_rupture_times(np.array([0.0, times[-1]]), np.array([f, f]), int(n0), seed=rng)
        for tj in times:
            fs.append(f)
            ts.append(tj)
            rem.append(float(np.sum(~(t <= tj))))
    fs, ts, rem = np.array(fs), np.array(ts), np.array(rem)
    n0s = np.full(fs.size, float(n0))
    meta = {"synthetic": True, "source": source, "notes": _note(bond, seed)}
    if fraction:
        return SurvivalCurveData.from_arrays(fs, ts, fraction=rem / n0, n0=n0s, **meta)
    return SurvivalCurveData.from_arrays(fs, ts, remaining=rem, n0=n0s, **meta)


def sample_ramp_means(bond, loading_rates_n_s, n, *, report="sd", seed=0, source="synthetic") -> RampMeansData:
    """Mean (and sd, ddof 1, or sem) of ``n`` rupture forces at each loading rate (N/s), drawn with
    ``bond.sample_rupture_times`` on the ramp F = r t (as :func:`.synthetic.sample_ramp`). Synthetic."""
    if report not in ("sd", "sem", "sd,sem"):
        raise ParameterError(f"report = {report!r}: must be 'sd', 'sem' or 'sd,sem'")
    rng = np.random.default_rng(seed)
    rows = []
    for r in np.atleast_1d(np.asarray(loading_rates_n_s, dtype=float)):
        f = _ramp_forces(bond, r, n, rng)
        f = f[np.isfinite(f) & (f > 0)]
        sd = float(f.std(ddof=1))
        rows.append((r, f.mean(), f.size, sd, sd / math.sqrt(f.size)))
    a = np.array(rows)
    return RampMeansData.from_arrays(a[:, 0], a[:, 1], a[:, 2], a[:, 3] if "sd" in report else None,
                                     a[:, 4] if "sem" in report else None, synthetic=True, source=source,
                                     notes=_note(bond, seed))


def _alive_after(bond, f, t_start, t_end, n, rng):
    """n lifetimes at constant force f of bonds still bound at t_start (drawn from t = 0 and kept when they
    outlive t_start: exact for any bond); inf beyond t_end."""
    out = []
    need = int(n)
    batch = max(64, 2 * need)
    for _ in range(SC.TRUNCATED_MAX_BATCHES):
        t = bond.sample_rupture_times(np.array([0.0, t_end]), np.array([f, f]), batch, seed=rng)
        keep = t[~(t <= t_start)]
        out.append(keep[:need])
        need -= min(need, keep.size)
        if need == 0:
            return np.concatenate(out)
        frac = max(keep.size / batch, 1.0 / batch)
        batch = int(min(max(64, 2 * need / frac), SC.TRUNCATED_MAX_BATCH))
    raise ParameterError(f"bootstrap of a left-truncated survival curve at {_pn(f)}: too few of the bonds drawn "
                         f"survive to its first time {t_start:g} s under the fitted bond")


def _resample_n_unknown(data, bond, rng, lik, terms):
    """A replicate of means (or off-rates) whose n is unknown, under ``bond`` with the common n estimated for it:
    single-exponential bonds m̄ ~ Gamma(n̂, μ/n̂) exactly (n̂ real); multi-state ones the mean of round(n̂)
    lifetimes (at least 2) drawn with the bond's sampler."""
    if lik is None or terms is None:
        raise ParameterError("resample: data with n_unknown need the likelihood and the bond's transition list "
                             "(the common n is estimated for the bond)")
    n_hat = float(lik.common_n(terms))
    meta = {"synthetic": True, "source": "bootstrap", "n_unknown": data.n_unknown}
    f = data.force_n
    if terms.n_states == 1:
        mu = lik.predict_mean(terms, f)
        m = rng.gamma(n_hat, mu / n_hat)
    else:
        k = max(2, int(round(min(n_hat, SC.PROXY_MAX_EVENTS_PER_ROW))))
        m = np.array([_lifetimes_at(bond, fi, k, rng).mean() for fi in f])
    if data.kind == "lifetime_means":
        new = LifetimeMeansData.from_arrays(f, m, **meta)
    else:
        new = OffRateData.from_arrays(f, 1.0 / m, **meta)
    from .summary_likelihood import make_summary_likelihood

    return new, make_summary_likelihood(new)


def resample_summary(data, bond, rng, *, lik=None, terms=None):
    """A parametric-bootstrap replicate of a summary data set under ``bond``, same design (forces, n per row
    (round((mean/sem)²) where only sem was given), the same spreads reported; times and N0 of every curve, a
    left-truncated curve drawn from bonds still bound at its start; loading rates and n) -> (data, likelihood).
    Means whose n is unknown are drawn with the common n estimated for ``bond`` (``lik``, ``terms``: the
    likelihood of ``data`` and the bond's transition list)."""
    from .summary_likelihood import make_summary_likelihood
    meta = {"synthetic": True, "source": "bootstrap"}
    if data.kind in ("lifetime_means", "off_rates") and data.n_unknown:
        return _resample_n_unknown(data, bond, rng, lik, terms)
    if data.kind in ("lifetime_means", "off_rates"):
        n_rep = np.maximum(2, np.round(data.n_eff)).astype(np.int64)
        rows = []
        for f, n in zip(data.force_n, n_rep, strict=True):
            t = _lifetimes_at(bond, f, n, rng)
            m = t.mean()
            sd = float(t.std(ddof=1))
            rows.append((m, sd))
        m = np.array([r[0] for r in rows])
        sd = np.array([r[1] for r in rows])
        given_n = np.isfinite(data.n_events)
        n_col = np.where(given_n, n_rep, np.nan) if given_n.any() else None
        if data.kind == "lifetime_means":
            sem = np.where(np.isfinite(data.sem_s), sd / np.sqrt(n_rep), np.nan)
            sd_col = np.where(np.isfinite(data.sd_s), sd, np.nan) if np.isfinite(data.sd_s).any() else None
            new = LifetimeMeansData.from_arrays(data.force_n, m, n_col, sem if np.isfinite(sem).any() else None,
                                                sd_col, **meta)
        else:
            sem = np.where(np.isfinite(data.sem_1_s), sd / np.sqrt(n_rep) / (m * m), np.nan)
            new = OffRateData.from_arrays(data.force_n, 1.0 / m, n_col, sem if np.isfinite(sem).any() else None,
                                          **meta)
    elif data.kind == "survival_curve":
        fs, ts, rem, n0s = [], [], [], []
        last = []
        for (f, t, _cnt, n0), t0 in zip(data.curves, data.starts, strict=True):
            n_b = max(1, int(round(n0)))
            if t0 > 0.0:  # left-truncated: n_b bonds still bound at t0, a row there and no n0
                life = _alive_after(bond, f, t0, t[-1], n_b, rng)
                fs.append(f)
                ts.append(t0)
                rem.append(float(n_b))
                n0s.append(math.nan)
            else:
                life = bond.sample_rupture_times(np.array([0.0, t[-1]]), np.array([f, f]), n_b, seed=rng)
            for tj in t:
                fs.append(f)
                ts.append(tj)
                rem.append(float(np.sum(~(life <= tj))))
                n0s.append(float(n_b) if t0 == 0.0 else math.nan)
            last.append((len(rem) - 1, n_b))
        rem = np.array(rem)
        n0s = np.array(n0s)
        if not any(rem[i] < nb for i, nb in last):  # every bond survived: one rupture at the end of the first
            rem[last[0][0]] -= 1.0  # curve, so that the replicate is valid
        new = SurvivalCurveData.from_arrays(np.array(fs), np.array(ts), remaining=rem, n0=n0s, **meta)
    else:
        means, sds, ns = [], [], []
        for r, n in zip(data.loading_rate_n_s, data.n_events, strict=True):
            f = _ramp_forces(bond, r, int(n), rng)
            f = np.where(np.isfinite(f) & (f > 0), f, C.MAX_BOND_FORCE_N)
            means.append(f.mean())
            sds.append(float(f.std(ddof=1)) if f.size > 1 else float(f.mean()) * 0.1)
            ns.append(f.size)
        means, sds, ns = np.array(means), np.array(sds), np.array(ns, dtype=float)
        new = RampMeansData.from_arrays(data.loading_rate_n_s, means, ns, sds, None, **meta)
    return new, make_summary_likelihood(new)


def resample(data, bond, lik, mech, rng, terms=None):
    """A parametric-bootstrap replicate of ``data`` under ``bond`` (and mechanics), same design (physics.md §10).

    Lifetimes: each row's force; censored rows keep their censoring time, uncensored rows are censored at the
    largest censoring time seen at their force (type I censoring; never when none was). Ramps: each row's loading
    rate. Detachment: a_i ~ Binomial(n_i, P_i) with P_i from the likelihood's cached tension histories.
    ``terms`` (the likelihood's transition list of ``bond``) is needed for detachment data.
    Returns (data, likelihood) for the replicate.
    """
    from .likelihood import DetachmentLikelihood, LifetimeLikelihood, RampLikelihood

    if data.kind in ("lifetime_means", "off_rates", "survival_curve", "ramp_means"):
        return resample_summary(data, bond, rng, lik=lik, terms=terms)
    if data.kind == "lifetimes":
        f, c = data.force_n, data.censored
        cmax = {}
        for fi, ti, ci in zip(f, data.lifetime_s, c, strict=True):
            if ci:
                cmax[fi] = max(cmax.get(fi, 0.0), ti)
        cut = np.array([ti if ci else cmax.get(fi, np.inf) for fi, ti, ci in zip(f, data.lifetime_s, c, strict=True)])
        out_t = np.empty(f.size)
        out_c = np.zeros(f.size, dtype=bool)
        keys = {}
        for i, key in enumerate(zip(f, cut, strict=True)):
            keys.setdefault(key, []).append(i)
        for (fi, ci), idx in keys.items():
            horizon = ci if math.isfinite(ci) else _horizon(bond, fi)
            t = bond.sample_rupture_times(np.array([0.0, horizon]), np.array([fi, fi]), len(idx), seed=rng)
            cens = ~np.isfinite(t) | (t >= horizon)
            out_t[idx] = np.where(cens, horizon, t)
            out_c[idx] = cens
        if out_c.all():
            out_c[np.argmin(out_t)] = False
        new = LifetimeData.from_arrays(f, out_t, out_c, synthetic=True, source="bootstrap")
        return new, LifetimeLikelihood(new)
    if data.kind == "ramp":
        r = data.loading_rate_n_s
        out = np.empty(r.size)
        for ri in np.unique(r):
            idx = np.flatnonzero(r == ri)
            fo = _ramp_forces(bond, ri, idx.size, rng)
            fo = np.where(np.isfinite(fo) & (fo > 0), fo, C.MAX_BOND_FORCE_N)
            out[idx] = fo
        new = RampData.from_arrays(r, out, synthetic=True, source="bootstrap")
        return new, RampLikelihood(new)
    assert isinstance(lik, DetachmentLikelihood)
    lp, _ = lik.log_survival(terms, mech)
    a = rng.binomial(data.total, np.exp(lp))
    new_lik = lik.with_counts(a)
    return new_lik.data, new_lik

