"""Summary data kinds of tetherflow.inference (physics.md §10, "Summary data"): the likelihoods against closed forms
and direct computations, their gradients, the ramp moments against numerical integration of the Evans-Ritchie
density, malformed files refused with one line naming file, line and column, and fits end to end (Python API and
``tetherflow fit``). Every data set is synthetic (the package's own samplers, fixed seeds); the coverage over 200
replicates is in test_inference_summary_coverage.py (``-m slow``)."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate, optimize, stats
from scipy.linalg import expm
from scipy.special import erfi, exp1, gammaln
from typer.testing import CliRunner

from tetherflow.bonds import BellBond, CatchSlipBond, MarkovBond
from tetherflow.inference import (
    LifetimeData,
    LifetimeMeansData,
    OffRateData,
    RampMeansData,
    SurvivalCurveData,
    fit,
    load_fit_bond,
    make_model,
    read_data,
    sample_lifetime_means,
    sample_lifetimes,
    sample_off_rates,
    sample_ramp_means,
    sample_survival_curve,
    write_csv,
)
from tetherflow.inference.likelihood import LifetimeLikelihood, make_likelihood
from tetherflow.inference.summary_likelihood import phase_type_moments, ramp_moments
from tetherflow.inference.synthetic import resample_summary
from tetherflow.validation import ParameterError

KBT = 4.11e-21
BELL = BellBond(0.05, 0.5e-9, name="synthetic_bell", provenance="synthetic")
CATCH = CatchSlipBond(10.0, 0.5e-9, 0.1, 0.3e-9, name="synthetic_catch_slip", provenance="synthetic")
TWO = MarkovBond.two_state(1.0, 0.2e-9, 0.01, 0.35e-9, 0.1, 0.6e-9, 10.0, 1.0e-9, name="synthetic_two_state",
                           provenance="synthetic")
FORCES = [5e-12, 10e-12, 20e-12, 30e-12]


def _terms(model, values):
    return make_model(model).terms(values) if isinstance(model, str) else model.terms(values)


def _fd_grad(lik, model, eta, h=1e-6):
    out = []
    for j in range(eta.size):
        ep, em = eta.copy(), eta.copy()
        ep[j] += h
        em[j] -= h
        out.append((lik.loglik(model.terms_eta(ep)) - lik.loglik(model.terms_eta(em))) / (2 * h))
    return np.array(out)


def _analytic_grad(lik, model, eta):
    ll, *g = lik.loglik_grad(model.terms_eta(eta))
    assert ll == pytest.approx(lik.loglik(model.terms_eta(eta)), abs=1e-12)
    return model.grad_eta(eta, *g)


# ---------------------------------------------------------------------------------------------------------------
# lifetime means and off-rates
# ---------------------------------------------------------------------------------------------------------------


def test_gamma_likelihood_of_the_mean_is_the_exponential_likelihood_up_to_a_constant():
    ev = sample_lifetimes(BELL, FORCES, 12, seed=3)  # uncensored
    f_u = np.unique(ev.force_n)
    m = np.array([ev.lifetime_s[ev.force_n == f].mean() for f in f_u])
    n = np.array([np.sum(ev.force_n == f) for f in f_u], dtype=float)
    means = LifetimeMeansData.from_arrays(f_u, m, n)
    lm, le = make_likelihood(means), LifetimeLikelihood(ev)
    model = make_model("bell")
    diffs = []
    for k0, xb in [(0.05, 0.5e-9), (0.2, 0.3e-9), (0.01, 0.9e-9)]:
        t = model.terms([k0, xb])
        k = k0 * np.exp(f_u * xb / KBT)
        gamma = np.sum(stats.gamma.logpdf(m, a=n, scale=1.0 / (n * k)))  # n m ~ Gamma(n, k)
        assert lm.loglik(t) == pytest.approx(gamma, rel=1e-12, abs=0)
        diffs.append(lm.loglik(t) - le.loglik(t))
    # the mean is sufficient: the two differ by a constant, minus ln of the density of the lifetimes given their
    # mean (uniform on the simplex): n ln n + (n - 1) ln m - ln Γ(n) per force
    const = float(np.sum(n * np.log(n) + (n - 1) * np.log(m) - gammaln(n)))
    np.testing.assert_allclose(diffs, const, rtol=1e-10)


def test_mean_lifetimes_mle_is_the_reciprocal_mean_and_n_from_sem():
    d = LifetimeMeansData.from_arrays([10e-12], [2.5], [30])
    res = fit(d, "bell", free=["bond.k0"])
    x = res.model.base.x_b_m
    assert res.values[0] == pytest.approx(math.exp(-10e-12 * x / KBT) / 2.5, rel=1e-6, abs=0)
    # with only a standard error, n = (mean/sem)^2: sem = 0.5 gives n = 25
    lik = make_likelihood(LifetimeMeansData.from_arrays([10e-12, 20e-12], [2.5, 1.0], sem_s=[0.5, 0.25]))
    t = make_model("bell").terms([0.1, 0.4e-9])
    k = 0.1 * np.exp(np.array([10e-12, 20e-12]) * 0.4e-9 / KBT)
    ref = stats.gamma.logpdf([2.5, 1.0], a=[25, 16], scale=1 / (np.array([25, 16]) * k)).sum()
    assert lik.loglik(t) == pytest.approx(ref, rel=1e-12, abs=0)
    assert any("(mean/sem)²" in w for w in lik.warnings)


def test_off_rates_enter_as_mean_lifetimes():
    k_hat, n = np.array([0.3, 1.2, 4.0]), np.array([20.0, 30.0, 15.0])
    f = np.array([5e-12, 15e-12, 25e-12])
    a = make_likelihood(OffRateData.from_arrays(f, k_hat, n))
    b = make_likelihood(LifetimeMeansData.from_arrays(f, 1 / k_hat, n))
    c = make_likelihood(OffRateData.from_arrays(f, k_hat, sem_1_s=k_hat / np.sqrt(n)))  # n = (k/sem)^2
    for model, vals in (("bell", [0.2, 0.5e-9]), ("catch_slip", [3.0, 0.4e-9, 0.1, 0.5e-9])):
        t = _terms(model, vals)
        assert a.loglik(t) == pytest.approx(b.loglik(t), rel=1e-13, abs=0)
        assert c.loglik(t) == pytest.approx(b.loglik(t), rel=1e-12, abs=0)


def test_phase_type_moments_against_integration_of_the_survival():
    model = make_model("markov", scenario_bond=TWO)
    t = model.terms(np.exp(model.ln_start))
    f = np.array([0.0, 12e-12, 30e-12])
    mu, var = phase_type_moments(t, f)
    np.testing.assert_allclose(mu, TWO.mean_lifetime(f), rtol=1e-12)
    for i, fi in enumerate(f):
        Q, p0 = TWO.generator(fi), TWO.initial_distribution()

        def surv(s, Q=Q, p0=p0):
            return expm(Q * s).dot(p0).sum()

        m1 = integrate.quad(surv, 0, np.inf, limit=200)[0]  # E t = ∫ S, E t² = ∫ 2 t S
        m2 = integrate.quad(lambda s, surv=surv: 2 * s * surv(s), 0, np.inf, limit=200)[0]
        assert mu[i] == pytest.approx(m1, rel=1e-7, abs=0)
        assert var[i] == pytest.approx(m2 - m1 * m1, rel=1e-6, abs=0)


def test_markov_means_normal_likelihood_and_gradients():
    d = sample_lifetime_means(TWO, [0.0, 10e-12, 20e-12, 30e-12], 60, report="n,sem", seed=5)
    lik = make_likelihood(d)
    model = make_model("markov", scenario_bond=TWO)
    eta = model.ln_start + 0.05
    t = model.terms_eta(eta)
    mu, var = phase_type_moments(t, d.force_n)
    ref = stats.norm.logpdf(d.mean_lifetime_s, mu, np.sqrt(var / d.n_events)).sum()
    assert lik.loglik(t) == pytest.approx(ref, rel=1e-12, abs=0)
    np.testing.assert_allclose(_analytic_grad(lik, model, eta), _fd_grad(lik, model, eta), rtol=1e-5, atol=1e-6)
    assert any("normal approximation" in w for w in lik.warnings)
    # sem only: the sem is the standard error of the mean
    d2 = LifetimeMeansData.from_arrays(d.force_n, d.mean_lifetime_s, sem_s=d.sem_s)
    lik2 = make_likelihood(d2)
    assert lik2.loglik(t) == pytest.approx(stats.norm.logpdf(d.mean_lifetime_s, mu, d.sem_s).sum(), rel=1e-12, abs=0)
    np.testing.assert_allclose(_analytic_grad(lik2, model, eta), _fd_grad(lik2, model, eta), rtol=1e-5, atol=1e-6)


def test_one_state_means_gradients():
    d = sample_lifetime_means(CATCH, np.linspace(2e-12, 50e-12, 5), 20, seed=6)
    lik, model = make_likelihood(d), make_model("catch_slip")
    eta = np.log([8.0, 0.45e-9, 0.15, 0.28e-9])
    np.testing.assert_allclose(_analytic_grad(lik, model, eta), _fd_grad(lik, model, eta), rtol=1e-6, atol=1e-6)


def test_spread_unlike_an_exponential_is_flagged():
    d = sample_lifetime_means(TWO, [20e-12, 30e-12], 400, report="n,sd", seed=7)  # CV ~ 1.7-1.9
    assert any("not single-exponential" in w for w in make_likelihood(d).warnings)
    d = sample_lifetime_means(BELL, [20e-12, 30e-12], 400, report="n,sd", seed=7)
    assert not any("not single-exponential" in w for w in make_likelihood(d).warnings)


# ---------------------------------------------------------------------------------------------------------------
# survival curves
# ---------------------------------------------------------------------------------------------------------------


def _direct_curve_ll(data, bond):
    """Multinomial log-likelihood of interval-censored counts with S from scipy's expm (physics.md §10)."""
    tot = 0.0
    for f, t, cnt, n0 in data.curves:
        Q, p0 = bond.generator(f), bond.initial_distribution()
        S = np.array([1.0] + [expm(Q * tj).dot(p0).sum() for tj in t])
        N = np.concatenate(([n0], cnt))
        d = -np.diff(N)
        tot += gammaln(n0 + 1) - gammaln(d + 1).sum() - gammaln(N[-1] + 1)
        tot += np.sum(np.where(d > 0, d * np.log(S[:-1] - S[1:]), 0.0)) + N[-1] * np.log(S[-1])
    return tot


@pytest.mark.parametrize(("name", "bond"), [("bell", BELL), ("catch_slip", CATCH), ("markov", TWO)])
def test_survival_curve_likelihood_is_the_interval_censored_multinomial(name, bond):
    d = sample_survival_curve(bond, [0.0, 10e-12, 25e-12], 80, [0.2, 0.5, 1, 2, 5, 10, 20, 50], seed=4)
    lik = make_likelihood(d)
    model = make_model(name, scenario_bond=bond if name == "markov" else None)
    if name == "bell":
        vals = [bond.k0_1_s, bond.x_b_m]
    elif name == "catch_slip":
        vals = [bond.k_c_1_s, bond.x_c_m, bond.k_s_1_s, bond.x_s_m]
    else:
        vals = np.exp(model.ln_start)
    assert lik.loglik(model.terms(vals)) == pytest.approx(_direct_curve_ll(d, bond), rel=1e-11, abs=0)


def test_survival_curve_equals_events_when_every_interval_has_one_time():
    # with a time at every rupture, interval-censored counts carry nearly the information of the lifetimes: the
    # one-state ln L then differs from the events' by the (parameter-free) multinomial constant only up to O(dt)
    d = sample_survival_curve(BELL, [10e-12], 200, np.linspace(0.05, 60, 1200), seed=8)
    lik = make_likelihood(d)
    model = make_model("bell")
    a, b = model.terms([0.05, 0.5e-9]), model.terms([0.08, 0.45e-9])
    _, t, cnt, n0 = d.curves[0]
    N = np.concatenate(([n0], cnt))
    t0 = np.concatenate(([0.0], t))
    mids = np.repeat(0.5 * (t0[:-1] + t0[1:]), (-np.diff(N)).astype(int))
    ev = LifetimeData.from_arrays(np.full(mids.size + int(N[-1]), 10e-12),
                                  np.concatenate((mids, np.full(int(N[-1]), t[-1]))),
                                  np.concatenate((np.zeros(mids.size, bool), np.ones(int(N[-1]), bool))))
    le = LifetimeLikelihood(ev)
    dt = t[1] - t[0]
    # ln(S(t0) - S(t1)) = ln f(mid) + ln dt + O(dt²): the difference between parameter sets agrees
    assert lik.loglik(a) - lik.loglik(b) == pytest.approx(le.loglik(a) - le.loglik(b), abs=2e-3)
    assert dt < 0.06


@pytest.mark.parametrize("model", ["bell", "catch_slip"])
def test_survival_curve_gradients(model):
    d = sample_survival_curve(CATCH, [0.0, 10e-12, 25e-12, 40e-12], 60, [0.2, 1, 3, 10, 30], seed=9)
    lik, m = make_likelihood(d), make_model(model)
    eta = m.ln_start + 0.1
    np.testing.assert_allclose(_analytic_grad(lik, m, eta), _fd_grad(lik, m, eta), rtol=1e-6, atol=1e-6)


# ---------------------------------------------------------------------------------------------------------------
# ramp means
# ---------------------------------------------------------------------------------------------------------------


def _quad_moments(density, hazard):
    """Mean and variance of a rupture-force density by adaptive quadrature (scipy.integrate.quad, 40 panels up to
    the force where the integrated hazard reaches 60, S = 1e-26)."""
    f_hi = optimize.brentq(lambda f: hazard(f) - 60.0, 1e-16, 1e-9, xtol=1e-20)
    pts = np.linspace(0, f_hi, 41)

    def q(g):
        return sum(integrate.quad(g, a, b, epsabs=0, epsrel=1e-12, limit=200)[0]
                   for a, b in zip(pts, pts[1:], strict=False))

    m0 = q(density)
    mu = q(lambda f: f * density(f)) / m0
    return mu, q(lambda f: (f - mu) ** 2 * density(f)) / m0


@pytest.mark.parametrize("r", [1e-13, 1e-11, 1e-9, 1e-6])
def test_ramp_moments_of_bell_against_the_evans_ritchie_density(r):
    k0, xb = 0.05, 0.5e-9
    a = xb / KBT
    c = k0 / (r * a)

    def hazard(f):
        return c * math.expm1(a * f)

    def density(f):  # Evans & Ritchie 1997: f = k(F) S(F)/r, S = exp[-(k0/(r a))(e^{aF} - 1)]
        return k0 * math.exp(a * f) / r * math.exp(-hazard(f))

    mu_q, var_q = _quad_moments(density, hazard)
    mu, var = ramp_moments(make_model("bell").terms([k0, xb]), [r])
    assert mu[0] == pytest.approx(mu_q, rel=1e-8, abs=0)
    assert var[0] == pytest.approx(var_q, rel=1e-7, abs=0)
    if c < 600:  # the mean in closed form: E F = e^c E1(c)/a
        assert mu[0] == pytest.approx(math.exp(c) * exp1(c) / a, rel=1e-8, abs=0)


@pytest.mark.parametrize("r", [1e-12, 1e-10, 1e-8])
def test_ramp_moments_of_catch_slip_and_dembo_against_integration(r):
    # catch-slip: H(F) = Σ_m k_m/(r a_m) (e^{a_m F} - 1), a_c = -x_c/k_BT, a_s = x_s/k_BT (Evans et al. 2004)
    a_c, a_s = -CATCH.x_c_m / KBT, CATCH.x_s_m / KBT

    def h_cs(f):
        return CATCH.k_c_1_s / (r * a_c) * math.expm1(a_c * f) + CATCH.k_s_1_s / (r * a_s) * math.expm1(a_s * f)

    def dens_cs(f):
        k = CATCH.k_c_1_s * math.exp(a_c * f) + CATCH.k_s_1_s * math.exp(a_s * f)
        return k / r * math.exp(-h_cs(f))

    t = make_model("catch_slip").terms([CATCH.k_c_1_s, CATCH.x_c_m, CATCH.k_s_1_s, CATCH.x_s_m])
    mu, var = ramp_moments(t, [r])
    mu_q, var_q = _quad_moments(dens_cs, h_cs)
    assert mu[0] == pytest.approx(mu_q, rel=2e-8, abs=0)
    assert var[0] == pytest.approx(var_q, rel=1e-6, abs=0)
    # Dembo: k = k0 e^{b F²}, H(F) = (k0/r) √π erfi(√b F)/(2√b), b = (σ - σ_ts)/(2σ² k_BT) (Dembo et al. 1988)
    k0, sig, sts = 0.05, 1.0e-3, 0.9e-3
    b = (sig - sts) / (2 * sig * sig * KBT)

    def h_dembo(f):
        return k0 / r * math.sqrt(math.pi) * erfi(math.sqrt(b) * f) / (2 * math.sqrt(b))

    def dens_dembo(f):
        return k0 * math.exp(b * f * f) / r * math.exp(-h_dembo(f))

    m = make_model("dembo")
    vals = {"bond.k0": k0, "bond.sigma": sig, "bond.sigma_ts": sts}
    mu, var = ramp_moments(m.terms([vals[p.name] for p in m.free]), [r])
    mu_q, var_q = _quad_moments(dens_dembo, h_dembo)
    assert mu[0] == pytest.approx(mu_q, rel=1e-7, abs=0)
    assert var[0] == pytest.approx(var_q, rel=1e-6, abs=0)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # overflow inside Radau's finite-difference Jacobian
@pytest.mark.parametrize("r", [1e-11, 1e-10, 1e-9])
def test_ramp_moments_of_a_markov_bond_against_an_ode_solver(r):
    # dp/dF = Q(F)p/r with the moments ∫ F^j uᵀp/r dF carried along, by scipy's Radau at rtol 1e-12 (physics.md §10)
    model = make_model("markov", scenario_bond=TWO)
    t = model.terms(np.exp(model.ln_start))

    def rhs(f, y):
        p = y[:2]
        dens = TWO.unbinding_rates(f) @ p / r
        return np.concatenate((TWO.generator(f) @ p / r, [dens, f * dens, f * f * dens]))

    sol = integrate.solve_ivp(rhs, (0, 300e-12), [1, 0, 0, 0, 0], method="Radau", rtol=1e-12, atol=1e-30)
    m0, m1, m2 = sol.y[2:, -1]
    assert m0 == pytest.approx(1.0, abs=1e-9)
    mu, var = ramp_moments(t, [r])
    assert mu[0] == pytest.approx(m1 / m0, rel=3e-5, abs=0)
    assert var[0] == pytest.approx(m2 / m0 - (m1 / m0) ** 2, rel=3e-4, abs=0)


def test_ramp_means_likelihood_and_gradient():
    d = sample_ramp_means(CATCH, np.geomspace(1e-12, 1e-7, 4), 30, seed=10)
    lik, model = make_likelihood(d), make_model("catch_slip")
    eta = np.log([8.0, 0.4e-9, 0.12, 0.33e-9])
    t = model.terms_eta(eta)
    mu, var = ramp_moments(t, d.loading_rate_n_s)
    ref = stats.norm.logpdf(d.mean_rupture_force_n, mu, np.sqrt(var / d.n_events)).sum()
    assert lik.loglik(t) == pytest.approx(ref, rel=1e-12, abs=0)
    # h = 1e-4: the moments come from Newton iterations converged to ~1e-13, noise that h = 1e-6 would amplify
    np.testing.assert_allclose(_analytic_grad(lik, model, eta), _fd_grad(lik, model, eta, h=1e-4), rtol=1e-5,
                               atol=1e-5)


# ---------------------------------------------------------------------------------------------------------------
# fits and recovery (one replicate each; the coverage is in the slow tests)
# ---------------------------------------------------------------------------------------------------------------


def _inside(res, truth):
    for p, t in zip(res.parameters(), truth, strict=True):
        assert p["identifiable"] and p["ci95"][0] <= t <= p["ci95"][1], (p, t)


@pytest.mark.parametrize("kind", ["lifetime_means", "off_rates", "survival_curve", "ramp_means"])
def test_bell_recovered_from_each_summary_kind(kind):
    make = {"lifetime_means": lambda: sample_lifetime_means(BELL, FORCES, 30, seed=11),
            "off_rates": lambda: sample_off_rates(BELL, FORCES, 30, report="sem", seed=11),
            "survival_curve": lambda: sample_survival_curve(BELL, FORCES, 40, [0.5, 1, 2, 5, 10, 20, 40], seed=11),
            "ramp_means": lambda: sample_ramp_means(BELL, [1e-11, 1e-10, 1e-9], 30, seed=12)}[kind]
    res = fit(make(), "bell")
    assert res.data.kind == kind and res.n == res.data.n
    _inside(res, [BELL.k0_1_s, BELL.x_b_m])


def test_one_force_cannot_identify_the_bell_distance_from_means():
    res = fit(LifetimeMeansData.from_arrays([10e-12], [3.0], [40]), "bell")
    ps = {p["name"]: p for p in res.parameters()}
    assert ps["bond.x_b"]["identifiable"] is False and ps["bond.x_b"]["ci95"] is None


def test_resample_keeps_the_design():
    rng = np.random.default_rng(1)
    d = sample_lifetime_means(BELL, FORCES, 20, report="sem", seed=1)
    b, lik = resample_summary(d, BELL, rng)
    assert b.kind == d.kind and np.array_equal(b.force_n, d.force_n) and not np.isfinite(b.n_events).any()
    d = sample_survival_curve(BELL, FORCES, 30, [1, 3, 10], seed=2)
    b, _ = resample_summary(d, BELL, rng)
    assert [(c[0], tuple(c[1]), c[3]) for c in b.curves] == [(c[0], tuple(c[1]), c[3]) for c in d.curves]
    d = sample_ramp_means(BELL, [1e-11, 1e-10], 25, seed=3)
    b, _ = resample_summary(d, BELL, rng)
    assert np.array_equal(b.n_events, d.n_events) and np.array_equal(b.loading_rate_n_s, d.loading_rate_n_s)


def test_python_api_on_files_with_compare(tmp_path):
    p = write_csv(sample_lifetime_means(CATCH, np.linspace(2e-12, 50e-12, 6), 40, report="n,sd", seed=12),
                  tmp_path / "means.csv")
    res = fit(p, "catch_slip", kind="lifetime_means", compare=["bell"], n_boot=9)
    assert [c["model"] for c in res.comparison] == ["catch_slip", "bell"]
    assert res.catch is not None and res.comparison[1]["delta_bic"] > 10
    j = res.to_json()
    assert j["data"] == "lifetime_means" and {"parameters", "log_likelihood", "aic", "bic", "n"} <= set(j)
    assert {"name", "value", "unit", "ci95", "identifiable"} <= set(j["parameters"][0])


def test_round_trip_of_every_kind(tmp_path):
    sets = [sample_lifetime_means(BELL, FORCES, 10, report="n,sem,sd", seed=1),
            sample_off_rates(BELL, FORCES, 10, report="n,sem", seed=1),
            sample_survival_curve(BELL, FORCES, 20, [1, 5, 20], seed=1),
            sample_survival_curve(BELL, FORCES, 20, [1, 5, 20], fraction=True, seed=1),
            sample_ramp_means(BELL, [1e-11, 1e-10], 10, report="sd,sem", seed=1)]
    for d in sets:
        e = read_data(write_csv(d, tmp_path / f"{d.kind}.csv"), d.kind)
        assert e.synthetic and e.kind == d.kind and e.n == d.n
        assert make_likelihood(e).loglik(make_model("bell").terms([0.05, 0.5e-9])) == pytest.approx(
            make_likelihood(d).loglik(make_model("bell").terms([0.05, 0.5e-9])), rel=1e-8, abs=0)


# ---------------------------------------------------------------------------------------------------------------
# files: formats and one-line errors
# ---------------------------------------------------------------------------------------------------------------


def _write(tmp_path, text, name="d.csv"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_formats_with_units_and_optional_cells(tmp_path):
    d = read_data(_write(tmp_path, "force [pN],mean_lifetime [ms],n,sem [ms]\n5,1500,20,\n10,800,,100\n"),
                  "lifetime_means")
    np.testing.assert_allclose(d.mean_lifetime_s, [1.5, 0.8])
    np.testing.assert_allclose(d.n_eff, [20, 64])
    assert d.n_from_sem.tolist() == [False, True] and d.n == 84
    d = read_data(_write(tmp_path, "force [pN],off_rate [1/min],n\n5,6,10\n"), "off_rates")
    np.testing.assert_allclose(d.off_rate_1_s, [0.1])
    d = read_data(_write(tmp_path, "force [pN],time [s],remaining\n5,0,40\n5,1,30\n5,3,12\n8,0,20\n8,2,5\n"),
                  "survival_curve")
    assert [(c[0], c[3], c[2].tolist()) for c in d.curves] == [(5e-12, 40.0, [30.0, 12.0]), (8e-12, 20.0, [5.0])]
    d = read_data(_write(tmp_path, "force [pN],time [s],fraction [%],n0\n5,2,50,40\n5,1,75,40\n"), "survival_curve")
    assert d.curves[0][2].tolist() == [30.0, 20.0] and d.from_fraction
    d = read_data(_write(tmp_path, "loading_rate [nN/s],mean_rupture_force [pN],sem [pN],n\n1,40,2,25\n"),
                  "ramp_means")
    np.testing.assert_allclose(d.sd_eff, [10e-12])


@pytest.mark.parametrize(
    ("kind", "text", "expect"),
    [
        ("lifetime_means", "force [pN],n\n5,3\n", "line 1 (header): the required column 'mean_lifetime' is missing"),
        ("lifetime_means", "force [pN],mean_lifetime [s]\n5,3\n", "line 1 (header): neither 'n' nor 'sem [s]'"),
        ("lifetime_means", "force [pN],mean_lifetime [s],n,sem [s]\n5,3,10,\n6,2,,\n",
         "line 3, column 'n': the row has neither n nor sem"),
        ("lifetime_means", "force [pN],mean_lifetime [s],n\n5,3,-4\n", "line 2, column 'n': '-4' is out of range"),
        ("lifetime_means", "force [pN],mean_lifetime [s],n\n5,3,0\n", "line 2, column 'n': '0' is out of range"),
        ("lifetime_means", "force [pN],mean_lifetime [s],n\n5,3,2.5\n", "column 'n': '2.5' is out of range: must be "
         "an integer"),
        ("lifetime_means", "force [pN],mean_lifetime [s],sem [s]\n5,3,1\n5,3,0\n", "line 3, column 'sem': '0' is out "
         "of range: must be > 0"),
        ("lifetime_means", "force [pN],mean_lifetime [s],sem [s],sd [s]\n5,3,1,2\n", "line 2, column 'sd': sd needs n"),
        ("lifetime_means", "force [pN],mean_lifetime [s],sem [m]\n5,3,1\n", "column 'sem': unit [m] has the wrong"),
        ("lifetime_means", "force [pN],mean_lifetime [s],n [cells]\n5,3,1\n", "column 'n' is a count and takes no"),
        ("lifetime_means", "force [pN],mean_lifetime [s],n\n-5,3,10\n", "line 2, column 'force': '-5' is out of"),
        ("lifetime_means", "force [pN],mean_lifetime [s],n\n5,,10\n", "line 2, column 'mean_lifetime': the value is "
         "empty"),
        ("lifetime_means", "force [pN],mean_lifetime [s],n\n5,x,10\n", "line 2, column 'mean_lifetime': 'x' is not a"),
        ("lifetime_means", "force [pN],mean_lifetime [s],n,colour\n5,3,10,red\n", "'colour' is not a column of "
         "lifetime_means data"),
        ("lifetime_means", "force [pN]\tmean_lifetime [s]\tn\n5,3,10\n", "line 2 has 1 fields"),
        ("lifetime_means", "force [pN],mean_lifetime [s],n\n", "no observations"),
        ("lifetime_means", "force [pN],mean_lifetime [s],n\n5,3\n", "line 2 has 2 fields"),
        ("off_rates", "force [pN],off_rate [1/s],n\n5,0,10\n", "line 2, column 'off_rate': '0' is out of range"),
        ("off_rates", "force [pN],off_rate [1/s],sem [1/s]\n5,1,-0.1\n", "line 2, column 'sem': '-0.1' is out of"),
        ("off_rates", "force [pN],off_rate [s],n\n5,1,3\n", "column 'off_rate': unit [s] has the wrong dimension"),
        ("survival_curve", "force [pN],time [s],fraction,n0\n5,1,1.2,10\n", "line 2, column 'fraction': '1.2' is out "
         "of range: must be >= 0 and <= 1"),
        ("survival_curve", "force [pN],time [s],fraction [%],n0\n5,1,120,10\n", "column 'fraction': '120' is out of"),
        ("survival_curve", "force [pN],time [s],fraction\n5,1,0.5\n", "line 1 (header): 'fraction' needs the column "
         "'n0'"),
        ("survival_curve", "force [pN],time [s],remaining,fraction,n0\n5,1,3,0.5,6\n", "not both"),
        ("survival_curve", "force [pN],time [s],n0\n5,1,3\n", "the column 'remaining' (bonds still bound, a count) "
         "or 'fraction'"),
        ("survival_curve", "force [pN],time [s],remaining,n0\n5,1,8,10\n5,2,9,10\n5,3,2,10\n",
         "line 3, column 'remaining': '9' is more than 8 at the earlier time 1 s (line 2)"),
        ("survival_curve", "force [pN],time [s],remaining,n0\n5,2,3,10\n5,1,8,10\n5,3,9,10\n",
         "line 4, column 'remaining': '9' is more than 3 at the earlier time 2 s (line 2)"),
        ("survival_curve", "force [pN],time [s],remaining,n0\n5,1,8,10\n5,1,7,10\n", "line 3, column 'time': '1' "
         "appears twice"),
        ("survival_curve", "force [pN],time [s],remaining,n0\n5,1,8,10\n5,2,7,12\n", "line 3, column 'n0': '12' "
         "differs from n0 = 10 (line 2)"),
        ("survival_curve", "force [pN],time [s],remaining,n0\n5,1,11,10\n", "line 2, column 'remaining': '11' is out "
         "of range: must be <= n0 = 10"),
        # (a curve without n0 and without a row at time 0 is read as left-truncated at its first time, issue 19;
        # it is refused only when there is nothing after that time: tests/test_inference_n_unknown.py)
        ("survival_curve", "force [pN],time [s],remaining\n5,1,8\n", "line 2, column 'time': the curve at force "
         "5 pN has no n0, no row at time 0 and no time after its first"),
        ("survival_curve", "force [pN],time [s],fraction,n0\n5,0,0.9,10\n5,1,0.5,10\n", "line 2, column 'fraction': "
         "'0.9' at time 0 must be 1"),
        ("survival_curve", "force [pN],time [s],remaining,n0\n5,1,10,10\n5,2,10,10\n", "no bond broke in any curve"),
        ("survival_curve", "force [pN],time [s],remaining,n0\n5,1,2.5,10\n", "column 'remaining': '2.5' is out of"),
        ("survival_curve", "force [pN],time [s],remaining,n0\n5,-1,2,10\n", "line 2, column 'time': '-1' is out of"),
        ("survival_curve", "force [pN],time [s],fraction,n0\n5,1,0.5,\n", "line 2, column 'n0': the value is missing"),
        ("survival_curve", "force [pN],time [s],remaining\n5,0,10\n", "line 2, column 'time': the curve at force 5 pN "
         "has no time after 0"),
        ("ramp_means", "loading_rate [pN/s],mean_rupture_force [pN],sd [pN]\n10,40,5\n", "the required column 'n' is "
         "missing"),
        ("ramp_means", "loading_rate [pN/s],mean_rupture_force [pN],n\n10,40,5\n", "neither 'sd [pN]' nor 'sem [pN]'"),
        ("ramp_means", "loading_rate [pN/s],mean_rupture_force [pN],sd [pN],n\n10,40,0,5\n", "line 2, column 'sd': "
         "'0' is out of range: must be > 0"),
        ("ramp_means", "loading_rate [pN/s],mean_rupture_force [pN],sd [pN],sem [pN],n\n10,40,,,5\n",
         "line 2, column 'sd': the row has neither sd nor sem"),
        ("ramp_means", "loading_rate [pN/s],mean_rupture_force [pN],sd [pN],n\n10,40,3,\n", "line 2, column 'n': the "
         "value is empty"),
        ("ramp_means", "loading_rate [pN/s],mean_rupture_force [pN],sd [pN],n\n10,0,3,4\n", "line 2, column "
         "'mean_rupture_force': '0' is out of range"),
        ("ramp_means", "loading_rate [pN/s],mean_rupture_force [pN],sd [pN],n\n0,10,3,4\n", "line 2, column "
         "'loading_rate': '0' is out of range"),
    ],
)
def test_bad_summary_files_give_one_line_errors(tmp_path, kind, text, expect):
    p = _write(tmp_path, text, "bad.csv")
    with pytest.raises(ParameterError) as e:
        read_data(p, kind)
    msg = str(e.value)
    assert "\n" not in msg
    assert msg.startswith("bad.csv:"), msg
    assert expect in msg, msg


def test_from_arrays_validates_with_array_names():
    with pytest.raises(ParameterError, match=r"n\[1\]: -3.0 is out of range"):
        LifetimeMeansData.from_arrays([1e-12, 2e-12], [1.0, 2.0], [3, -3])
    with pytest.raises(ParameterError, match=r"sem_1_s\[0\]: 0.0 is out of range"):
        OffRateData.from_arrays([1e-12], [1.0], sem_1_s=[0.0])
    with pytest.raises(ParameterError, match=r"remaining\[1\]: 7.0 is more than 5"):
        SurvivalCurveData.from_arrays([1e-12, 1e-12], [1.0, 2.0], remaining=[5, 7], n0=[10, 10])
    with pytest.raises(ParameterError, match="need sd"):
        RampMeansData.from_arrays([1e-10], [4e-11], [10])
    with pytest.raises(ParameterError, match="has 1 entries"):
        LifetimeMeansData.from_arrays([1e-12, 2e-12], [1.0], [3, 3])


# ---------------------------------------------------------------------------------------------------------------
# the command line
# ---------------------------------------------------------------------------------------------------------------


def _cli(tmp_path, args):
    from tetherflow.cli import app

    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        return CliRunner().invoke(app, ["fit", *args])
    finally:
        os.chdir(cwd)


@pytest.mark.parametrize("kind", ["lifetime_means", "off_rates", "survival_curve", "ramp_means"])
def test_cli_end_to_end(tmp_path, kind):
    d = {"lifetime_means": sample_lifetime_means(BELL, FORCES, 25, report="n,sem", seed=2),
         "off_rates": sample_off_rates(BELL, FORCES, 25, report="sem", seed=2),
         "survival_curve": sample_survival_curve(BELL, FORCES[:3], 30, [1, 3, 10, 30], seed=2),
         "ramp_means": sample_ramp_means(BELL, [1e-11, 1e-10, 1e-9], 20, seed=2)}[kind]
    write_csv(d, tmp_path / "data.csv")
    r = _cli(tmp_path, ["data.csv", "--data", kind, "--model", "bell", "-o", "fit.toml", "--plot", "fit.png",
                        "--json"])
    assert r.exit_code == 0, r.output
    j = json.loads(r.stdout)
    assert j["data"] == kind and j["n"] == d.n and j["synthetic_data"] is True
    assert [p["name"] for p in j["parameters"]] == ["bond.k0", "bond.x_b"]
    for p in j["parameters"]:
        assert p["identifiable"] is True and p["ci95"][0] < p["value"] < p["ci95"][1]
    bond, prov = load_fit_bond(tmp_path / "fit.toml")
    assert bond.kind == "bell" and prov["data_kind"] == kind and bond.provenance == "synthetic"
    assert (tmp_path / "fit.png").stat().st_size > 10_000
    assert Path(tmp_path / "fit.png").read_bytes()[:4] == b"\x89PNG"


def test_cli_bad_summary_file_is_one_line_and_writes_nothing(tmp_path):
    _write(tmp_path, "force [pN],mean_lifetime [s],n,sem [s]\n5,3,10,\n6,2,,\n", "bad.csv")
    r = _cli(tmp_path, ["bad.csv", "--data", "lifetime_means", "-o", "fit.toml"])
    assert r.exit_code == 2
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "bad.csv: line 3, column 'n'" in lines[0], r.output
    assert not (tmp_path / "fit.toml").exists()
    r = _cli(tmp_path, ["bad.csv", "--data", "means"])
    assert r.exit_code == 2 and "lifetime_means, off_rates, survival_curve, ramp_means" in r.output


def test_tab_and_semicolon_separated_summaries_read_as_the_comma_separated_file():
    """The header decides the separator, as for the event kinds (data.py): the same numbers either way."""
    from tetherflow.inference.summary import parse_summary

    comma = parse_summary("force [pN],mean_lifetime [s],n\n5,3,10\n7.5,2,12\n", "lifetime_means")
    for sep in ("\t", ";"):
        other = parse_summary(f"force [pN]{sep}mean_lifetime [s]{sep}n\n5{sep}3{sep}10\n7.5{sep}2{sep}12\n",
                              "lifetime_means")
        assert np.array_equal(other.force_n, comma.force_n) and np.array_equal(other.mean_lifetime_s,
                                                                              comma.mean_lifetime_s)
        assert np.array_equal(other.n, comma.n)


# ---------------------------------------------------------------------------------------------------------------
# Markov ramp means: speed and cost (issue 18, /work/shared/repro/fit_markov_ramp_means_slow)
# ---------------------------------------------------------------------------------------------------------------

_REPRO_RAMP_MEANS = """loading_rate [pN/s],mean_rupture_force [pN],sd [pN],sem [pN],n
1.000e+00,12.89117439,2.466e+00,1.102865349,5
10.0,18.979751103435472,2.240e+00,1.002e+00,5
100.0,2.206e+01,2.206235200321636,2.206235200321636,1
10000,4.134e+01,1.2951761196391307,5.792e-01,5
"""


def test_closed_form_two_state_exponential_is_the_bound_block_of_the_full_chain():
    from tetherflow.bonds.kernels import expm_bound2, expm_stochastic

    # integrated rates up to 100 each: the steps the ramp march takes this way (a step whose survival falls below
    # e^-400 goes to likelihood._advance_bound's sub-steps instead)
    rng = np.random.default_rng(3)
    for _ in range(2000):
        s01, s10, u0, u1 = 10.0 ** rng.uniform(-8, 2, 4) * (rng.random(4) > 0.1)
        W = np.zeros((3, 3))
        W[1, 0], W[0, 1], W[2, 0], W[2, 1] = s01, s10, u0, u1
        ref = expm(np.array([[-(s01 + u0), s10], [s01, -(s10 + u1)]]))
        got = np.array(expm_bound2(s01, s10, u0, u1)).reshape(2, 2)
        scale = np.abs(ref).max()
        np.testing.assert_allclose(got, ref, rtol=0, atol=5e-12 * scale)  # (scipy and ours: exp of ~-50)
        np.testing.assert_allclose(got, expm_stochastic(W)[:2, :2], rtol=0, atol=5e-12 * scale)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # overflow inside Radau's finite-difference Jacobian
def test_markov_ramp_means_of_fimh_at_the_reproducers_rates_against_an_ode_solver(tmp_path):
    # the moments the fit uses (the data's force step, the march to S < 1e-12, the closed-form step) against
    # dp/dF = Q(F)p/r with the moments carried along by Radau at rtol 1e-12: mean within 1e-5, variance within 1e-4
    p = tmp_path / "d.csv"
    p.write_text(_REPRO_RAMP_MEANS)
    lik = make_likelihood(read_data(p))
    model = make_model("fimh_mannose", kbt_j=1.380649e-23 * 310.0)
    for scale in (1.0, 0.5):  # the preset's rates, and all of them halved
        t = model.terms_eta(np.asarray(model.ln_start) + math.log(scale) * np.isin(
            np.arange(model.k), [i for i, q in enumerate(model.free) if "k0" in q.name]))
        mu, var = lik.moments(t)
        for r, m_fit, v_fit in zip(lik.rates, mu, var, strict=True):
            def rhs(f, y, r=r, t=t):
                q = y[:2]
                u = np.exp(t.log_k0 + t.a * f)
                du = np.array([u[(t.src == i) & (t.dst == 2)].sum() for i in range(2)])
                Q = np.zeros((2, 2))
                for k in range(t.src.size):
                    Q[t.src[k], t.src[k]] -= u[k]
                    if t.dst[k] < 2:
                        Q[t.dst[k], t.src[k]] += u[k]
                dens = du @ q / r
                return np.concatenate((Q @ q / r, [dens, f * dens, f * f * dens]))

            sol = integrate.solve_ivp(rhs, (0, 600e-12), [1, 0, 0, 0, 0], method="Radau", rtol=1e-12, atol=1e-30)
            m0, m1, m2 = sol.y[2:, -1]
            assert m0 == pytest.approx(1.0, abs=1e-9)
            assert m_fit == pytest.approx(m1 / m0, rel=1e-5, abs=0), (scale, r)
            assert v_fit == pytest.approx(m2 / m0 - (m1 / m0) ** 2, rel=1e-4, abs=0), (scale, r)


def test_markov_ramp_means_likelihood_cost_is_counted_and_bounded(tmp_path):
    # issue 18: one likelihood evaluation of the reproducer's data with fimh_mannose marches at most
    # RAMP_MARKOV_MAX_STEPS force steps per loading rate, and about RAMP_MARKOV_STEPS_ESTIMATE (the cost estimate's
    # figure) at the preset's values (it stepped on far past the bond's death before, up to 1024 sub-steps a step)
    from tetherflow.inference import summary_constants as SC

    p = tmp_path / "d.csv"
    p.write_text(_REPRO_RAMP_MEANS)
    lik = make_likelihood(read_data(p))
    model = make_model("fimh_mannose", kbt_j=1.380649e-23 * 310.0)
    lik.loglik(model.terms_eta(np.asarray(model.ln_start)))
    assert lik.markov_steps <= 4 * SC.RAMP_MARKOV_MAX_STEPS
    assert 0.5 <= lik.markov_steps / (4 * SC.RAMP_MARKOV_STEPS_ESTIMATE) <= 2.0


def test_markov_ramp_means_fit_over_the_cost_limit_is_refused_before_any_work(tmp_path, monkeypatch):
    from tetherflow.inference import api, summary_kernels

    def boom(*a, **k):
        raise AssertionError("the Markov ramp moments ran: the refusal must come before any work")

    monkeypatch.setattr(summary_kernels, "_markov_ramp_march", boom)
    rates = np.geomspace(1.0, 1e5, 300)
    rows = "\n".join(f"{r:.6g},{20 + 2 * math.log(r):.6g},2.0,,20" for r in rates)
    p = tmp_path / "many.csv"
    p.write_text("loading_rate [pN/s],mean_rupture_force [pN],sd [pN],sem [pN],n\n" + rows + "\n")
    with pytest.raises(ParameterError, match=r"--compare fimh_mannose: .*300 loading rates.*numerics\.max_steps"):
        api.fit(p, "bell", compare=["fimh_mannose"], n_boot=0)
    res = CliRunner().invoke(__import__("tetherflow.cli", fromlist=["app"]).app,
                             ["fit", str(p), "--model", "fimh_mannose", "--n-boot", "0", "-o",
                              str(tmp_path / "f.toml")])
    assert res.exit_code == 2, res.output
    assert "--model fimh_mannose" in res.output and "raise numerics.max_steps" in res.output
    assert not (tmp_path / "f.toml").exists()
    # the estimate of the reproducer's fit is under the default limit (it is not refused)
    q = tmp_path / "d.csv"
    q.write_text(_REPRO_RAMP_MEANS)
    d = read_data(q)
    cost = api.ramp_means_cost(d, [make_model("fimh_mannose"), make_model("catch_slip")])
    from tetherflow.constants import MAX_STEPS

    assert list(cost) == ["fimh_mannose"] and cost["fimh_mannose"][0] < MAX_STEPS


def test_a_fit_shows_its_progress_note_on_stderr_after_the_delay(monkeypatch, capsys):
    from tetherflow.inference import api
    from tetherflow.inference import constants as IC

    d = sample_ramp_means(BELL, np.geomspace(1e-12, 1e-9, 3), 20, seed=2)
    monkeypatch.setattr(IC, "PROGRESS_DELAY_S", 0.0)
    res = api.fit_prepared(api.prepare(d, "bell", n_boot=0), progress=True)
    err = capsys.readouterr().err
    assert "fitting bell:" in err and "likelihood evaluations" in err
    assert res.problem.n_evals > 0
    monkeypatch.setattr(IC, "PROGRESS_DELAY_S", 1e6)  # a fit shorter than the delay says nothing
    api.fit_prepared(api.prepare(d, "bell", n_boot=0), progress=True)
    assert "likelihood evaluations" not in capsys.readouterr().err


def test_a_markov_model_with_more_free_rates_than_the_summary_gives_numbers_is_refused_before_any_work(tmp_path,
                                                                                                   monkeypatch):
    # the reproducer (fit_markov_ramp_means_slow): 4 loading rates, 3 spreads from n >= 2 (the row of n = 1 gives no
    # spread) = 7 numbers against fimh_mannose's 8 free rates: a ridge the optimiser searched for > 500 CPU-seconds.
    # Refused in one line before any likelihood is evaluated; catch_slip (4 parameters) on the same file is not.
    from tetherflow.cli import app
    from tetherflow.inference import api, summary_kernels

    p = tmp_path / "d.csv"
    p.write_text(_REPRO_RAMP_MEANS)
    d = read_data(p)
    assert api._summary_numbers(d) == 7
    monkeypatch.setattr(summary_kernels, "_markov_ramp_march", lambda *a, **k: 1 / 0)
    res = CliRunner().invoke(app, ["fit", str(p), "--model", "catch_slip", "--compare", "fimh_mannose",
                                   "--n-boot", "0", "-o", str(tmp_path / "f.toml")])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "--compare fimh_mannose" in lines[0] and "7 numbers" in lines[0], res.output
    assert "8 free parameters" in lines[0] and not (tmp_path / "f.toml").exists()
    assert api.prepare(d, "catch_slip", n_boot=0)["model"].k == 4  # fewer parameters than numbers: accepted
