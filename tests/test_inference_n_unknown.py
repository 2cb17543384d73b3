"""Summary data without n (``--n-unknown common``) and survival curves without n0 or a row at t = 0 (left
truncation): the likelihoods against closed forms and direct computations, their gradients, the small-sample
threshold against the exact Student-t interval of a normal linear model, refusals with one line before any work,
and the fitted common n in every output (text, JSON, fit file, plot). Coverage over 200 replicates is in
test_inference_summary_coverage.py (``-m slow``). Every data set is synthetic (the package's samplers, fixed
seeds)."""

from __future__ import annotations

import json
import math
import os
import tomllib

import numpy as np
import pytest
from scipy import optimize, stats
from scipy.linalg import expm
from scipy.special import gammaln, polygamma, psi
from typer.testing import CliRunner

from tetherflow.bonds import BellBond, CatchSlipBond, MarkovBond
from tetherflow.inference import (
    LifetimeMeansData,
    OffRateData,
    SurvivalCurveData,
    fit,
    make_model,
    read_data,
    sample_lifetime_means,
    sample_off_rates,
    sample_survival_curve,
    write_csv,
)
from tetherflow.inference import summary_constants as SC
from tetherflow.inference.estimate import Problem
from tetherflow.inference.likelihood import make_likelihood
from tetherflow.inference.summary_n import (
    adjusted_n,
    gamma_h,
    gamma_h1,
    gamma_h2,
    gamma_shape_mle,
    profile_threshold,
    wald_z,
)
from tetherflow.inference.synthetic import resample_summary
from tetherflow.validation import ParameterError

KBT = 4.11e-21
BELL = BellBond(0.05, 0.5e-9, name="synthetic_bell", provenance="synthetic")
CATCH = CatchSlipBond(10.0, 0.5e-9, 0.1, 0.3e-9, name="synthetic_catch_slip", provenance="synthetic")
TWO = MarkovBond.two_state(1.0, 0.2e-9, 0.01, 0.35e-9, 0.1, 0.6e-9, 10.0, 1.0e-9, name="synthetic_two_state",
                           provenance="synthetic")
FORCES = np.linspace(2e-12, 30e-12, 8)


def _fd(lik, model, eta, h=1e-6):
    g = []
    for j in range(eta.size):
        ep, em = eta.copy(), eta.copy()
        ep[j] += h
        em[j] -= h
        g.append((lik.loglik(model.terms_eta(ep)) - lik.loglik(model.terms_eta(em))) / (2 * h))
    return np.array(g)


# ---------------------------------------------------------------------------------------------------------------
# the Gamma functions of the common n
# ---------------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [0.01, 0.5, 1.0, 3.0, 9.999, 10.0, 10.001, 37.0, 250.0])
def test_gamma_h_and_its_derivatives_against_scipy(n):
    """h = n ln n − n − ln Γ(n), h' = ln n − ψ(n), h'' = 1/n − ψ'(n): Stirling's series from n = 10 on agrees with
    scipy's gammaln/psi/polygamma where those have no cancellation to speak of (n ≤ 250: < 1e-12 absolute)."""
    assert gamma_h(n) == pytest.approx(n * math.log(n) - n - float(gammaln(n)), rel=1e-12, abs=1e-12)
    assert gamma_h1(n) == pytest.approx(math.log(n) - float(psi(n)), rel=1e-11)
    assert gamma_h2(n) == pytest.approx(1.0 / n - float(polygamma(1, n)), rel=1e-9)


def test_gamma_h_series_is_right_at_large_n_where_the_direct_form_cancels():
    """At n = 1e6 the direct n ln n − n − ln Γ(n) loses ~1e-9 to cancellation; the series is ½ ln(n/2π) − 1/(12n)
    to 1e-18, and h' ≈ 1/(2n) + 1/(12n²)."""
    n = 1e6
    assert gamma_h(n) == pytest.approx(0.5 * math.log(n / (2 * math.pi)) - 1 / (12 * n), abs=1e-15)
    assert gamma_h1(n) == pytest.approx(0.5 / n + 1 / (12 * n * n), rel=1e-12)


@pytest.mark.parametrize("g", [1e-8, 1e-4, 0.01, 0.3, 1.0, 5.0])
def test_gamma_shape_mle_solves_its_equation(g):
    n = gamma_shape_mle(g)
    assert gamma_h1(n) == pytest.approx(g, rel=1e-11)
    assert gamma_shape_mle(0.0) == SC.COMMON_N_BOUNDS[1]


def test_threshold_is_the_exact_student_t_interval_of_a_normal_linear_model():
    """The claim of summary_n: with the variance profiled out, {β_j : N ln(RSS_p(β_j)/RSS) ≤ c} with
    c = profile_threshold(N, p) is exactly the t interval β̂_j ± t_{N−p} se_j. Checked on a random design: the
    profile RSS at the t interval's end gives exactly c."""
    rng = np.random.default_rng(3)
    for n_rows, p in ((8, 2), (6, 4), (15, 3)):
        X = np.column_stack([np.ones(n_rows)] + [rng.normal(size=n_rows) for _ in range(p - 1)])
        y = X @ rng.normal(size=p) + rng.normal(size=n_rows)
        beta, rss, *_ = np.linalg.lstsq(X, y, rcond=None)
        rss = float(rss[0])
        s2 = rss / (n_rows - p)
        se = math.sqrt(s2 * np.linalg.inv(X.T @ X)[1, 1])
        end = beta[1] + stats.t.ppf(0.975, n_rows - p) * se
        others = np.delete(X, 1, axis=1)
        _, rss_p, *_ = np.linalg.lstsq(others, y - X[:, 1] * end, rcond=None)
        assert n_rows * math.log(float(rss_p[0]) / rss) == pytest.approx(profile_threshold(n_rows, p), rel=1e-10)
        # and the Wald multiplier on the observed information of the profile (which uses RSS/N)
        se_ml = math.sqrt(rss / n_rows * np.linalg.inv(X.T @ X)[1, 1])
        assert wald_z(n_rows, p) * se_ml == pytest.approx(stats.t.ppf(0.975, n_rows - p) * se, rel=1e-12)
    assert profile_threshold(10_000, 2) == pytest.approx(stats.chi2.ppf(0.95, 1), rel=1e-3)
    with pytest.raises(ParameterError, match="need more means than parameters"):
        profile_threshold(4, 4)


def test_adjusted_n_of_a_chi_square_likelihood_is_its_closed_form():
    """For f(n) = (ν/2) ln n − n Q/2 the maximum is ν/Q and the interval ends solve ν ln(n/ñ) − (n − ñ)Q = −3.841."""
    nu, q = 6.0, 0.4
    est, lo, hi = adjusted_n(lambda n: 0.5 * nu * math.log(n) - 0.5 * n * q)
    assert est == pytest.approx(nu / q, rel=1e-7)
    for end in (lo, hi):
        assert nu * math.log(end / est) - (end - est) * q == pytest.approx(-stats.chi2.ppf(0.95, 1), abs=1e-7)


# ---------------------------------------------------------------------------------------------------------------
# the likelihood with a common n
# ---------------------------------------------------------------------------------------------------------------


def _gamma_profile_brute(m, mu):
    """max over n of Σ ln Gamma(m; shape n, scale μ/n) by a bounded search in ln n (scipy.stats.gamma)."""
    def neg(y):
        n = math.exp(y)
        return -float(np.sum(stats.gamma.logpdf(m, a=n, scale=mu / n)))

    r = optimize.minimize_scalar(neg, bounds=(math.log(1e-3), math.log(1e7)), method="bounded",
                                 options={"xatol": 1e-12})
    return -r.fun, math.exp(r.x)


@pytest.mark.parametrize("bond, model", [(BELL, "bell"), (CATCH, "catch_slip")])
def test_common_n_likelihood_is_the_gamma_density_maximised_over_one_n(bond, model):
    d = sample_lifetime_means(bond, FORCES, 20, report="none", seed=4)
    assert d.n_unknown == "common" and np.all(np.isnan(d.n_eff))
    lik = make_likelihood(d)
    mdl = make_model(model)
    for scale in (1.0, 1.3, 0.7):
        vals = np.array([getattr(bond, f.field) for f in mdl.free]) * np.where(
            [p.kind == "rate" for p in mdl.free], scale, 1.0)
        terms = mdl.terms(vals)
        mu = lik.predict_mean(terms, d.force_n)
        ll_brute, n_brute = _gamma_profile_brute(d.mean_lifetime_s, mu)
        assert lik.loglik(terms) == pytest.approx(ll_brute, abs=1e-8)
        assert lik.common_n(terms) == pytest.approx(n_brute, rel=1e-5)


def test_common_n_estimates_of_the_rates_do_not_depend_on_n():
    """One n for all rows: the Gamma estimates of the model's parameters are the same whatever that n (given as
    n = 5 or n = 80 on every row, or fitted)."""
    d = sample_lifetime_means(BELL, FORCES, 20, report="none", seed=5)
    fits = [fit(d, "bell", profiles=False)]
    for n in (5, 80):
        given = LifetimeMeansData.from_arrays(d.force_n, d.mean_lifetime_s, n=np.full(d.n_rows, float(n)))
        fits.append(fit(given, "bell", profiles=False))
    for f in fits[1:]:
        assert np.allclose(f.values, fits[0].values, rtol=1e-5)


def test_common_n_markov_profile_is_closed_form():
    """Markov models, normal approximation: n̂ = N/Σ(m̄ − μ)²/σ² and ℓ_p = Σ[−½ ln(2πσ²/n̂) − n̂(m̄ − μ)²/(2σ²)]."""
    from tetherflow.inference.summary_likelihood import phase_type_moments

    d = sample_lifetime_means(TWO, FORCES[:6], 100, report="none", seed=6)
    lik = make_likelihood(d)
    mdl = make_model("markov", scenario_bond=TWO)
    terms = mdl.terms([float(v) * 1.1 for v in mdl.ln_start * 0 + np.exp(mdl.ln_start)])
    mu, var = phase_type_moments(terms, d.force_n)
    n = d.n_rows / np.sum((d.mean_lifetime_s - mu) ** 2 / var)
    want = np.sum(-0.5 * np.log(2 * math.pi * var / n) - n * (d.mean_lifetime_s - mu) ** 2 / (2 * var))
    assert lik.loglik(terms) == pytest.approx(float(want), rel=1e-12)
    assert lik.common_n(terms) == pytest.approx(float(n), rel=1e-12)


@pytest.mark.parametrize("model, data", [
    ("bell", lambda: sample_lifetime_means(BELL, FORCES, 20, report="none", seed=7)),
    ("catch_slip", lambda: sample_lifetime_means(CATCH, FORCES, 20, report="none", seed=7)),
    ("bell", lambda: sample_off_rates(BELL, FORCES, 20, report="none", seed=7)),
    ("markov", lambda: sample_lifetime_means(TWO, FORCES[:6], 100, report="none", seed=7)),
])
def test_common_n_gradients_against_finite_differences(model, data):
    d = data()
    lik = make_likelihood(d)
    mdl = make_model(model, scenario_bond=TWO if model == "markov" else None)
    eta = mdl.ln_start + 0.05
    ll, *g = lik.loglik_grad(mdl.terms_eta(eta))
    assert ll == pytest.approx(lik.loglik(mdl.terms_eta(eta)), abs=1e-12)
    assert mdl.grad_eta(eta, *g) == pytest.approx(_fd(lik, mdl, eta), rel=1e-5, abs=1e-6)
    assert Problem(mdl, lik).has_grad


def test_bell_recovered_with_n_common_and_the_common_n_reported():
    """60 lifetimes per point, fitted without n: the intervals hold the truth and the fitted n's interval holds
    60; AIC counts n (k = 3)."""
    d = sample_lifetime_means(BELL, FORCES, 60, report="none", seed=8)
    res = fit(d, "bell")
    for p, truth in zip(res.parameters(), (BELL.k0_1_s, BELL.x_b_m), strict=True):
        assert p["ci95"][0] < truth < p["ci95"][1]
    (nu,) = res.nuisance
    assert nu["name"] == "n" and nu["ci95"][0] < 60 < nu["ci95"][1] and "nuisance" in nu["tag"]
    assert res.k == 3 and res.aic == pytest.approx(6 - 2 * res.log_likelihood)
    assert res.bic == pytest.approx(3 * math.log(d.n_rows) - 2 * res.log_likelihood)
    assert res.threshold == pytest.approx(profile_threshold(d.n_rows, 2))


def test_resample_of_means_without_n_draws_gamma_means_with_the_fitted_n():
    d = sample_lifetime_means(BELL, FORCES, 25, report="none", seed=9)
    lik = make_likelihood(d)
    terms = make_model("bell").terms([BELL.k0_1_s, BELL.x_b_m])
    n_hat = lik.common_n(terms)
    rng = np.random.default_rng(1)
    reps = [resample_summary(d, BELL, rng, lik=lik, terms=terms)[0] for _ in range(400)]
    assert all(r.n_unknown == "common" and r.n_rows == d.n_rows for r in reps)
    x = np.array([r.mean_lifetime_s for r in reps]) * np.asarray(lik.predict_mean(terms, d.force_n)) ** -1
    assert np.mean(x) == pytest.approx(1.0, abs=0.01)  # E m̄ = μ
    assert np.var(x) == pytest.approx(1.0 / n_hat, rel=0.15)  # var m̄/μ² = 1/n
    with pytest.raises(ParameterError, match="need the likelihood"):
        resample_summary(d, BELL, rng)


# ---------------------------------------------------------------------------------------------------------------
# refusals (one line, before any work) and outputs
# ---------------------------------------------------------------------------------------------------------------


def _write(tmp_path, text, name="d.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _cli(tmp_path, args):
    from tetherflow.cli import app

    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        return CliRunner().invoke(app, ["fit", *args])
    finally:
        os.chdir(cwd)


MEANS = "force [pN],mean_lifetime [s]\n" + "".join(f"{f},{m}\n" for f, m in (
    (2, 0.21), (4, 0.18), (6, 0.2), (8, 0.14), (10, 0.15), (14, 0.11), (18, 0.08)))


def test_means_without_n_are_refused_naming_the_option(tmp_path):
    p = _write(tmp_path, MEANS)
    with pytest.raises(ParameterError, match=r"neither 'n' nor 'sem \[s\]' is there.*--n-unknown common") as e:
        read_data(p, "lifetime_means")
    assert "\n" not in str(e.value)
    p2 = _write(tmp_path, "force [pN],mean_lifetime [s],sem [s]\n2,0.2,0.02\n4,0.18,\n", "e.csv")
    with pytest.raises(ParameterError, match=r"e\.csv: line 3, column 'sem': the row has neither n nor sem.*"
                                             r"--n-unknown common"):
        read_data(p2, "lifetime_means")
    with pytest.raises(ParameterError, match="--n-unknown common"):
        LifetimeMeansData.from_arrays([1e-12], [0.2], n=[np.nan])
    assert read_data(p, "lifetime_means", n_unknown="common").n_unknown == "common"


@pytest.mark.parametrize("args, expect", [
    (["d.csv", "--data", "lifetime_means", "--n-unknown", "maybe"], "--n-unknown 'maybe' is not one of: common"),
    (["n.csv", "--data", "lifetime_means", "--n-unknown", "common"], "n.csv: line 2, column 'n': '30' is given, but "
                                                                     "with --n-unknown common no row may give n"),
    (["s.csv", "--data", "survival_curve", "--n-unknown", "common"], "--n-unknown common is for lifetime_means and "
                                                                     "off_rates data"),
    (["d.csv", "--data", "lifetime_means", "--n-unknown", "common", "--model", "catch_slip", "--compare", "bell",
      "--free", "bond.k_c,bond.x_c,bond.k_s,bond.x_s"], None),
    (["four.csv", "--data", "lifetime_means", "--n-unknown", "common", "--model", "catch_slip"],
     "4 means cannot determine the 4 parameters of catch_slip and a common n"),
    (["d.csv", "--data", "lifetime_means", "--n-unknown", "common", "--bayes", "-o", "f.toml"],
     "--bayes with --n-unknown common is not available"),
])
def test_n_unknown_refusals_are_one_line_before_any_work(tmp_path, args, expect, monkeypatch):
    _write(tmp_path, MEANS)
    _write(tmp_path, "force [pN],mean_lifetime [s],n\n2,0.2,30\n4,0.1,30\n", "n.csv")
    _write(tmp_path, "force [pN],time [s],remaining,n0\n5,1,8,10\n", "s.csv")
    _write(tmp_path, "".join(MEANS.splitlines(keepends=True)[:5]), "four.csv")
    if expect is None:  # a valid command: only checked to be accepted by prepare (no fit is run here)
        from tetherflow.inference.api import prepare

        spec = prepare(tmp_path / "d.csv", "catch_slip", kind="lifetime_means", compare=["bell"], n_unknown="common")
        assert spec["data"].n_unknown == "common"
        return
    import tetherflow.inference.api as api

    monkeypatch.setattr(api, "fit_prepared", lambda *a, **k: (_ for _ in ()).throw(AssertionError("work started")))
    r = _cli(tmp_path, args)
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and expect in lines[0], r.output
    assert not (tmp_path / "f.toml").exists()


def test_the_fitted_n_is_in_every_output(tmp_path):
    d = sample_lifetime_means(BELL, FORCES, 40, report="none", seed=10)
    write_csv(d, tmp_path / "m.csv")
    assert "n [" not in (tmp_path / "m.csv").read_text() and ",n\n" not in (tmp_path / "m.csv").read_text()
    r = _cli(tmp_path, ["m.csv", "--data", "lifetime_means", "--n-unknown", "common", "--model", "bell", "-o",
                        "fit.toml", "--plot", "fit.png", "--json"])
    assert r.exit_code == 0, r.output
    j = json.loads(r.stdout)
    (nu,) = j["nuisance"]
    assert nu["name"] == "n" and nu["ci95"][0] < nu["value"] < nu["ci95"][1] and nu["mle"] > 0
    assert j["k"] == 3 and "n profiled out" in j["interval_method"]
    assert any("n is not reported" in w for w in j["warnings"])
    t = tomllib.loads((tmp_path / "fit.toml").read_text())["bond"]["fit"]
    assert t["nuisance"]["n"]["value"] == pytest.approx(nu["value"]) and "nuisance" in t["nuisance"]["n"]["tag"]
    assert "profiled out" in t["method"] and t["k"] == 3
    assert (tmp_path / "fit.png").read_bytes()[:4] == b"\x89PNG"
    r = _cli(tmp_path, ["m.csv", "--data", "lifetime_means", "--n-unknown", "common", "--model", "bell"])
    assert r.exit_code == 0, r.output
    assert "n (nuisance)" in r.output and "fitted nuisance" in r.output and "n not reported" in r.output
    assert "intervals   profile likelihood with the nuisance parameter n profiled out" in r.output


def test_off_rates_without_n_read_and_fit():
    d = sample_off_rates(BELL, FORCES, 30, report="none", seed=11)
    assert isinstance(d, OffRateData) and d.n_unknown == "common" and d.n == d.n_rows
    res = fit(d, "bell", profiles=False)
    assert res.nuisance and res.nuisance[0]["value"] > 1


# ---------------------------------------------------------------------------------------------------------------
# survival curves without n0 or a row at t = 0: left truncation
# ---------------------------------------------------------------------------------------------------------------


def _truncated(bond, f, n0, times, seed):
    """A curve drawn from n0 bonds at t = 0, written without n0 and without t = 0 (the counts from its first
    time on): what eselectin_slex_48pn_survival is."""
    full = sample_survival_curve(bond, [f], n0, times, seed=seed)
    return SurvivalCurveData.from_arrays(full.force_n, full.time_s, remaining=full.remaining, synthetic=True)


def _survival_direct(bond, f, t):
    """S(t) = 1ᵀ e^{Q t} p₀ at constant force f from scipy's expm (Markov) or e^{−k t} (one state)."""
    if isinstance(bond, MarkovBond):
        n = bond.n_states
        Q = np.zeros((n, n))
        for i in range(n):
            for j in range(n):
                if i != j and bond.switch_k0_1_s[i][j] > 0:
                    k = bond.switch_k0_1_s[i][j] * math.exp(bond.switch_sign[i][j] * f * bond.switch_x_m[i][j] / KBT)
                    Q[j, i] += k
                    Q[i, i] -= k
            Q[i, i] -= bond.unbind_k0_1_s[i] * math.exp(bond.unbind_sign[i] * f * bond.unbind_x_m[i] / KBT)
        p0 = bond.initial_distribution()
        return np.array([float(np.sum(expm(Q * ti) @ p0)) for ti in t])
    return np.exp(-float(bond.rate(f)) * np.asarray(t))


@pytest.mark.parametrize("bond, model", [(BELL, "bell"), (TWO, "markov")])
def test_truncated_curve_likelihood_is_the_conditional_multinomial(bond, model):
    """ℓ = ln N₁! − Σ ln d_j! − ln N_J! + Σ_{j≥2} d_j ln([S(t_{j−1}) − S(t_j)]/S(t₁)) + N_J ln(S(t_J)/S(t₁)),
    computed directly (scipy expm) at the true parameters and at others."""
    f = 10e-12
    times = np.array([0.3, 0.8, 2.0, 5.0, 12.0, 30.0])
    d = _truncated(bond, f, 60, times, seed=12)
    assert d.truncated == [0] and d.starts[0] == pytest.approx(0.3)
    _, t, cnt, n1 = d.curves[0]
    assert n1 == d.remaining[0] and np.allclose(t, times[1:])
    lik = make_likelihood(d)
    mdl = make_model(model, scenario_bond=TWO if model == "markov" else None)
    for scale in (1.0, 2.0):
        if model == "bell":
            b = BellBond(bond.k0_1_s * scale, bond.x_b_m)
            vals = [b.k0_1_s, b.x_b_m]
        else:
            b = MarkovBond.two_state(1.0 * scale, 0.2e-9, 0.01, 0.35e-9, 0.1 * scale, 0.6e-9, 10.0, 1.0e-9)
            vals = [getattr(b, p.field)[p.index[0]] if len(p.index) == 1 else getattr(b, p.field)[p.index[0]][
                p.index[1]] for p in mdl.free]
        S = _survival_direct(b, f, np.concatenate(([0.3], t)))
        counts = np.concatenate(([n1], cnt))
        dj = -np.diff(counts)
        want = (gammaln(n1 + 1) - np.sum(gammaln(dj + 1)) - gammaln(cnt[-1] + 1)
                + np.sum(np.where(dj > 0, dj * np.log((S[:-1] - S[1:]) / S[0]), 0.0)) + cnt[-1] * np.log(S[-1] / S[0]))
        assert lik.loglik(mdl.terms(vals)) == pytest.approx(float(want), rel=1e-10, abs=1e-9)


def test_truncated_one_state_curve_is_the_curve_shifted_to_its_start():
    """Memoryless: a one-state bond's truncated curve has the likelihood of the curve with times t − t₁ and
    n0 = N₁, and the same analytic gradient (against finite differences)."""
    d = _truncated(CATCH, 20e-12, 80, [0.05, 0.1, 0.3, 0.6, 1.0, 2.0], seed=13)
    _, t, cnt, n1 = d.curves[0]
    shifted = SurvivalCurveData.from_arrays(np.full(t.size, 20e-12), t - d.starts[0], remaining=cnt,
                                            n0=np.full(t.size, n1))
    mdl = make_model("catch_slip")
    a, b = make_likelihood(d), make_likelihood(shifted)
    eta = mdl.ln_start + 0.1
    assert a.loglik(mdl.terms_eta(eta)) == pytest.approx(b.loglik(mdl.terms_eta(eta)), rel=1e-12)
    ll, *g = a.loglik_grad(mdl.terms_eta(eta))
    assert mdl.grad_eta(eta, *g) == pytest.approx(_fd(a, mdl, eta), rel=1e-5, abs=1e-6)


def test_truncated_curve_is_stated_and_fits_recover_the_rate():
    d = _truncated(BELL, 20e-12, 200, np.geomspace(0.5, 60, 12), seed=14)
    assert "left-truncated" in d.describe()
    res = fit(d, "bell", free=["bond.k0"])
    assert any("left truncation" in w and "exact for any model" in w for w in res.warnings)
    lo, hi = res.parameters()[0]["ci95"]  # k0 with x_b held at the base value: the rate at 20 pN is identified
    fac = math.exp(20e-12 * res.model.base.x_b_m / KBT)
    assert lo * fac < float(BELL.rate(20e-12)) < hi * fac


def test_truncated_curve_resample_keeps_the_design():
    d = _truncated(BELL, 20e-12, 50, [0.5, 2.0, 8.0, 30.0], seed=15)
    lik = make_likelihood(d)
    rng = np.random.default_rng(2)
    for _ in range(20):
        b, _ = resample_summary(d, BELL, rng)
        assert b.truncated == [0] and b.starts == d.starts and b.curves[0][3] == d.curves[0][3]
        assert np.allclose(b.time_s, d.time_s) and np.all(np.isnan(b.n0))
    assert lik.n == 50 or lik.n == d.curves[0][3]


@pytest.mark.parametrize("text, expect", [
    ("force [pN],time [s],remaining\n5,1,8\n", "has no n0, no row at time 0 and no time after its first"),
    ("force [pN],time [s],remaining\n5,1,0\n5,2,0\n", "no bond is left at its first time"),
])
def test_truncated_curves_that_cannot_be_fitted_are_refused(tmp_path, text, expect):
    with pytest.raises(ParameterError, match=expect) as e:
        read_data(_write(tmp_path, text), "survival_curve")
    assert "\n" not in str(e.value)
