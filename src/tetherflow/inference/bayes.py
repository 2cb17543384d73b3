"""Optional Bayesian sampling of a fit's parameters with emcee (Foreman-Mackey, Hogg, Lang & Goodman 2013, PASP
125, 306; the affine-invariant ensemble sampler of Goodman & Weare 2010).

Prior (stated in every output): independent log-uniform priors on each free parameter within its bounds
(:mod:`.constants`), i.e. flat in η = ln θ — scale-free for rates, distances and stiffnesses, and proper because
bounded. The posterior is ℓ(η) + const inside the bounds (physics.md §10 likelihoods). Walkers start in a small
Gaussian ball around the maximum (BAYES_BALL_SE Hessian standard errors, 0.01 in ln where there is none); the
sampler's random state is seeded, so a run is reproducible.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from .._io import atomic_write
from ..validation import ParameterError
from . import constants as C
from .quantities import SI_UNITS

__all__ = ["PRIOR", "run_bayes", "write_samples"]

#: The prior, as stated in outputs.
PRIOR = "independent log-uniform priors within the parameter bounds (flat in ln theta)"


def run_bayes(fit, *, seed: int = 0, n_steps: int = C.BAYES_STEPS, n_burn: int = C.BAYES_BURN,
              walkers_per_param: int = C.BAYES_WALKERS_PER_PARAM):
    """Sample the posterior of ``fit``'s free parameters; stores ``fit.samples`` (η, flattened after burn-in) and
    ``fit.bayes`` (prior, sampler settings, acceptance, autocorrelation times, medians, 95 % credible intervals)."""
    try:
        import emcee
    except ImportError:  # pragma: no cover - emcee is a declared dependency
        raise ParameterError("--bayes needs the emcee package (pip install emcee)") from None
    if n_burn >= n_steps:
        raise ParameterError(f"n_burn = {n_burn} is out of range: must be < n_steps = {n_steps}")
    problem = fit.problem
    p = problem.p
    nw = max(2 * p + 2, walkers_per_param * p)
    nw += nw % 2
    lo, hi = problem.lo, problem.hi

    def log_prob(e):
        if np.any(e < lo) or np.any(e > hi):
            return -np.inf
        ll = problem.loglik(e)
        return ll if ll > C.LL_FLOOR else -np.inf

    rng = np.random.default_rng(np.random.SeedSequence([seed, 2013]))
    se = np.where(np.isfinite(fit.se), fit.se, 0.1)
    start = fit.eta + C.BAYES_BALL_SE * se * rng.standard_normal((nw, p))
    start = np.clip(start, lo + 1e-9, hi - 1e-9)
    sampler = emcee.EnsembleSampler(nw, p, log_prob)
    sampler.random_state = np.random.RandomState(int(rng.integers(2**31 - 1))).get_state()
    sampler.run_mcmc(start, n_steps, progress=False)
    chain = sampler.get_chain(discard=n_burn, flat=True)
    log = logging.getLogger("emcee")
    level = log.level
    log.setLevel(logging.ERROR)  # the "chain too short" message becomes a fit warning instead
    try:
        tau = [float(x) for x in sampler.get_autocorr_time(discard=n_burn, quiet=True)]
    except Exception:  # emcee raises when the chain is too short for any estimate
        tau = [math.nan] * p
    finally:
        log.setLevel(level)
    kept = n_steps - n_burn
    reliable = bool(all(np.isfinite(t) and kept > 50 * t for t in tau))
    if not reliable:
        fit.warnings.append(f"bayes: the chain ({kept} steps after burn-in) is shorter than 50 autocorrelation times "
                            f"(tau = {', '.join(f'{t:.3g}' for t in tau)}); the posterior summaries are rough")
    fit.samples = chain
    vals = np.exp(chain)
    med = np.median(vals, axis=0)
    q = np.quantile(vals, [0.025, 0.975], axis=0)
    fit.bayes = {
        "prior": PRIOR,
        "sampler": "emcee EnsembleSampler (affine-invariant stretch move)",
        "walkers": nw, "steps": n_steps, "burn_in": n_burn, "samples": int(chain.shape[0]),
        "acceptance_fraction": float(np.mean(sampler.acceptance_fraction)),
        "autocorrelation_time": tau,
        "autocorrelation_reliable": reliable,
        "medians": [float(x) for x in med],
        "intervals": [[float(q[0, i]), float(q[1, i])] for i in range(p)],
        "credible95": {par.name: [float(q[0, i]), float(q[1, i])] for i, par in enumerate(fit.model.free)},
        "summary": (f"emcee, {nw} walkers x {n_steps} steps ({n_burn} burn-in), acceptance "
                    f"{np.mean(sampler.acceptance_fraction):.2f}; prior: {PRIOR}"),
    }
    return fit


def write_samples(fit, path):
    """Posterior samples in SI as CSV (header ``name [unit]``), atomically."""
    if fit.samples is None:
        raise ParameterError("no posterior samples: fit with bayes=True (--bayes)")
    vals = np.exp(fit.samples)
    header = ",".join(f"{p.name} [{SI_UNITS[p.kind]}]" for p in fit.model.free)
    lines = [f"# posterior samples of a tetherflow fit ({fit.model.name} to {fit.data.kind} data); prior: {PRIOR}"]
    if fit.synthetic:
        lines.append("# the data are synthetic (made by a program, not measured)")

    def writer(tmp):
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write("\n".join(lines) + "\n")
            np.savetxt(fh, vals, delimiter=",", header=header, comments="", fmt="%.10g")

    return atomic_write(path, writer)
