"""Thermal motion in the many-bond engine (issue 22; tetherflow.adhesion.thermal, physics.md §11), checked by exact
statistics of the engine's own runs.

The cell of the statistical tests is a sphere (a = 1 um, 2000 kg/m^3 in water: gravitational length k_BT/W = 104
nm) without receptors, under gravity and a Hammer-Apte repulsion (F0 = 10 k_BT, decay 10 nm), in a negligible
shear (1e-9 1/s: the engine needs a shear rate > 0; the drag of that flow moves the cell by ~1e-13 m in the runs).
Expected values come from outside the engine: Boltzmann's distribution of the gap
(:func:`tetherflow.brownian.equilibrium_gap_cdf`, a quadrature of exp(-U/k_BT)), and the diffusion coefficients
k_BT M from :func:`tetherflow.brownian.mobility_matrix` with Brenner's exact series (the engine uses its Chebyshev
fit) and the exact GCB factors. Runs are seeded: each test is deterministic, its tolerance a few standard errors of
the sample it draws (stated at each assertion), so a wrong noise, mobility or drift fails it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import stats

from tetherflow import adhesion as ad
from tetherflow import brownian as B
from tetherflow.adhesion import engine as E
from tetherflow.adhesion import thermal as TH
from tetherflow.adhesion.hydro import resistance_3
from tetherflow.adhesion.presets import bare_sphere_case
from tetherflow.validation import ParameterError

A = 1e-6
RHO = 2000.0
G = 9.81
MU = 1e-3
KBT = 4.2800119e-21  # the default bond's k_BT (310 K), what the spec's kinetics carries
W = 4.0 / 3.0 * math.pi * A**3 * (RHO - 1000.0) * G
REP = ad.Repulsion("hammer_apte", 10 * KBT, 1e8)


def _case(duration_s, sample_s, *, gap_m=100e-9, gravity=True, repulsion=True, step_s=None, max_step_s=1e-3,
          brownian=True):
    case = bare_sphere_case(radius_m=A, gap_m=gap_m, shear_rate_1_s=1e-9, gravity_m_s2=G if gravity else 0.0,
                            duration_s=1.0, step_s=None, density_kg_m3=RHO)
    num = dataclasses.replace(case.adhesion.numerics, duration_s=duration_s, sample_interval_s=sample_s,
                              step_s=step_s, max_step_s=max_step_s)
    spec = case.adhesion.replace(brownian=brownian, numerics=num,
                                 repulsion=REP if repulsion else case.adhesion.repulsion)
    assert spec.kinetics.kbt_j == pytest.approx(KBT, rel=1e-12)
    return case.scenario, spec


def _gap_cdf(d):
    return B.equilibrium_gap_cdf(d, kbt_j=KBT, net_weight_n=W, repulsion_energy_j=REP.energy_j,
                                 repulsion_decay_1_m=REP.decay_1_m)


def _equilibrium_gaps(duration_s, seed, drift=True):
    sc, spec = _case(duration_s, 2.0)
    res = E._simulate(sc, spec, seed, thermal_drift=drift)
    assert res.is_valid, res.invalid
    return np.asarray(res["gap"])[5:]  # 10 s of relaxation from the start gap dropped (~20 relaxation times)


# --- the mobility: positive definite at every gap, the engine's = brownian.py's --------------------------------
@pytest.mark.parametrize("eps", [1e-6, 1e-4, 1e-3, 1e-2, 0.1, 1.0, 10.0, 1e3])
def test_mobility_positive_definite_and_equal_to_the_exact_one(eps):
    """Near contact (gap 1e-6 a) to far away: the engine's mobility (the inverse of its resistance_3) is positive
    definite (its Cholesky factor finite) and equals brownian.mobility_matrix's (exact GCB, Brenner's series) to the
    fits' accuracy (1e-6)."""
    h = 1.0 + eps
    fac = np.zeros(7)
    resistance_3(h, A, MU, fac, 1, 1, 0, 0)
    mxx, mxt, mtt, myy = TH.mobility_3(fac, False)
    lxx, ltx, ltt, lyy = B.mobility_sqrt(mxx, mxt, mtt, myy)
    assert all(math.isfinite(v) and v > 0 for v in (lxx, ltt, lyy))
    assert mxx * mtt - mxt**2 > 0
    m, dm = B.mobility_matrix(h, radius_m=A, viscosity_pa_s=MU, normal="brenner")
    assert mxx == pytest.approx(m[0, 0], rel=1e-6)
    assert mxt == pytest.approx(m[0, 1], rel=1e-6, abs=1e-9 * abs(m[0, 0]) / A)
    assert mtt == pytest.approx(m[1, 1], rel=1e-6)
    assert myy == pytest.approx(m[2, 2], rel=1e-6)
    assert TH.drift_y(h, A, MU, KBT, 1) == pytest.approx(KBT * dm, rel=1e-5)
    assert TH.drift_y(h, A, MU, KBT, 0) == 0.0


def test_locked_rotation_mobility_is_the_constrained_one():
    fac = np.zeros(7)
    resistance_3(1.05, A, MU, fac, 1, 1, 0, 0)
    mxx, mxt, mtt, myy = TH.mobility_3(fac, True)
    assert (mxx, mxt, mtt) == (1.0 / fac[0], 0.0, 0.0)
    assert myy == 1.0 / fac[4]


# --- the Wiener path under step changes (the Brownian bridge) --------------------------------------------------
def test_refined_path_keeps_the_increment_and_the_bridge_statistics():
    """sync(h) then sync(h') < h (a rejected step redone shorter) then take(h - h'): the pieces add up to the first
    draw exactly, and over many paths W(h') has variance h' and the rest h - h', independent (Brownian bridge)."""
    n = 20000
    first = np.zeros((n, 3))
    part = np.zeros((n, 3))
    rest = np.zeros((n, 3))
    state = np.array([12345], dtype=np.uint64)
    for i in range(n):
        th = TH.new_work()
        TH.sync(th, state, 1.0)
        first[i] = th[TH.T_WX:TH.T_WT + 1]
        TH.sync(th, state, 0.3)
        part[i] = th[TH.T_WX:TH.T_WT + 1]
        assert th[TH.T_DEPTH] == 1
        th[TH.T_H] = 0.0  # accepted
        rest[i] = TH.take(th, state, 0.7)
        assert th[TH.T_DEPTH] == 0
    assert np.allclose(part + rest, first, rtol=0, atol=1e-12)
    se = math.sqrt(2.0 / n)  # standard error of a sample variance, relative
    assert np.allclose(first.var(axis=0), 1.0, rtol=4 * se)
    assert np.allclose(part.var(axis=0), 0.3, rtol=4 * se)
    assert np.allclose(rest.var(axis=0), 0.7, rtol=4 * se)
    c = np.corrcoef(part[:, 0], rest[:, 0])[0, 1]
    assert abs(c) < 4 / math.sqrt(n)


def test_take_splits_a_kept_interval():
    state = np.array([7], dtype=np.uint64)
    th = TH.new_work()
    TH.sync(th, state, 2.0)
    w = th[TH.T_WX]
    TH.sync(th, state, 0.5)
    th[TH.T_H] = 0.0
    a = TH.take(th, state, 0.5)[0]  # half of the kept 1.5
    b = TH.take(th, state, 1.0)[0]  # the rest of it, then 0 fresh
    assert th[TH.T_WX] + a + b == pytest.approx(w, abs=1e-12)
    assert th[TH.T_DEPTH] == 0


# --- exact statistics of the engine -------------------------------------------------------------------------------
def test_equilibrium_gap_is_boltzmann():
    """300 gaps 2 s apart (~4 relaxation times; lag-one correlation ~0.04) from a 600 s run: KS against Boltzmann.
    The drift-off run (next test) fails the same test with p ~ 1e-20."""
    gaps = _equilibrium_gaps(600.0, 3)
    assert gaps.size >= 290
    ks = stats.kstest(gaps, _gap_cdf)
    assert ks.pvalue > 1e-3, ks


def test_without_the_drift_the_height_distribution_is_wrong():
    """Ito noise without k_BT div M samples p ~ lambda(h) exp(-U/k_BT) (zero flux of its Fokker-Planck equation):
    too close to the wall. The KS test rejects it, and its mean gap is below Boltzmann's by far more than the
    sampling error (~5 nm)."""
    gaps = _equilibrium_gaps(600.0, 3, drift=False)
    ks = stats.kstest(gaps, _gap_cdf)
    assert ks.pvalue < 1e-8, ks
    d = np.linspace(0.0, 2e-6, 200001)
    mean_boltzmann = np.trapezoid(1.0 - _gap_cdf(d), d)
    assert gaps.mean() < mean_boltzmann - 25e-9


@pytest.mark.slow
def test_equilibrium_gap_is_boltzmann_long():
    """2000 gaps (a 4000 s run, ~15 s): KS p > 0.01 and the mean gap within 3 standard errors of Boltzmann's."""
    gaps = _equilibrium_gaps(4000.0, 11)
    ks = stats.kstest(gaps, _gap_cdf)
    assert ks.pvalue > 0.01, ks
    d = np.linspace(0.0, 2e-6, 200001)
    mean_boltzmann = np.trapezoid(1.0 - _gap_cdf(d), d)
    assert abs(gaps.mean() - mean_boltzmann) < 3 * gaps.std() / math.sqrt(gaps.size)


def _increments(res, lag):
    x = np.asarray(res["x"])
    y = np.asarray(res["y"])
    th = np.asarray(res["angle"])
    return y[:-lag], x[lag:] - x[:-lag], y[lag:] - y[:-lag], th[lag:] - th[:-lag]


def test_short_time_diffusion_at_three_gaps():
    """Increments over 1, 2 and 4 steps of 1e-5 s (every step recorded) of a 4 s equilibrium run near the wall,
    binned by the start gap (60, 110, 200 nm, +-5 %): var(dx) / (2 t) = k_BT M_xx (D_par, the rotation free:
    translation-rotation coupling included) and var(dy) / (2 t) = k_BT M_yy (D_perp) averaged over the bin, M from
    brownian.mobility_matrix (Brenner's series, exact GCB). Tolerance 4 standard errors of a sample variance
    (sqrt(2/n), n the bin's increments, ~2000-20000) plus 1 % (the steps' overlap at lags 2 and 4)."""
    dt = 1e-5
    sc, spec = _case(4.0, dt, gap_m=110e-9, step_s=dt, max_step_s=dt)
    res = E._simulate(sc, spec, 5)
    assert res.is_valid, res.invalid
    checked = 0
    for gap in (60e-9, 110e-9, 200e-9):
        for lag in (1, 2, 4):
            y0, dx, dy, _ = _increments(res, lag)
            sel = np.abs(y0 - A - gap) < 0.05 * gap
            n = int(sel.sum())
            if n < 500:
                continue
            mm = [B.mobility_matrix(float(v / A), radius_m=A, viscosity_pa_s=MU, normal="brenner")[0]
                  for v in y0[sel][:: max(1, n // 200)]]
            d_par = KBT * np.mean([m[0, 0] for m in mm])
            d_perp = KBT * np.mean([m[2, 2] for m in mm])
            tol = 4 * math.sqrt(2.0 / n) + 0.01 * (lag > 1)
            t = lag * dt
            assert dx[sel].var() / (2 * t) == pytest.approx(d_par, rel=tol), (gap, lag, n)
            assert dy[sel].var() / (2 * t) == pytest.approx(d_perp, rel=tol), (gap, lag, n)
            checked += 1
    assert checked >= 9, checked  # all three gaps, all three lags


def test_rotation_and_translation_far_from_the_wall():
    """At gap 50 a (no gravity, no repulsion) the increments of theta over a step give D_r = k_BT / (8 pi mu a^3) and
    those of x and y D = k_BT / (6 pi mu a), to the wall corrections there (mobility_matrix, ~1 % in x), within 4
    standard errors (n = 20000: 4 %)."""
    dt = 1e-4
    sc, spec = _case(2.0, dt, gap_m=50 * A, gravity=False, repulsion=False, step_s=dt, max_step_s=dt)
    res = E._simulate(sc, spec, 8)
    assert res.is_valid, res.invalid
    y0, dx, dy, dth = _increments(res, 1)
    n = dx.size
    tol = 4 * math.sqrt(2.0 / n)
    m, _ = B.mobility_matrix(float(np.mean(y0) / A), radius_m=A, viscosity_pa_s=MU, normal="brenner")
    d_r = KBT / (8 * math.pi * MU * A**3)
    d0 = KBT / (6 * math.pi * MU * A)
    assert KBT * m[1, 1] == pytest.approx(d_r, rel=1e-4)
    assert dth.var() / (2 * dt) == pytest.approx(d_r, rel=tol)
    assert dx.var() / (2 * dt) == pytest.approx(KBT * m[0, 0], rel=tol)
    assert dy.var() / (2 * dt) == pytest.approx(KBT * m[2, 2], rel=tol)
    assert KBT * m[0, 0] == pytest.approx(d0, rel=0.02)
    assert np.corrcoef(dx, dth)[0, 1] == pytest.approx(m[0, 1] / math.sqrt(m[0, 0] * m[1, 1]), abs=4 / math.sqrt(n))


# --- reproducibility, the switch, refusals ------------------------------------------------------------------------
def test_same_seed_same_numbers_other_seed_other_numbers():
    sc, spec = _case(0.05, 0.005)
    a = ad.simulate_adhesion(sc, spec, seed=2)
    b = ad.simulate_adhesion(sc, spec, seed=2)
    c = ad.simulate_adhesion(sc, spec, seed=3)
    assert np.array_equal(np.asarray(a["y"]), np.asarray(b["y"]))
    assert np.array_equal(np.asarray(a["angle"]), np.asarray(b["angle"]))
    assert not np.array_equal(np.asarray(a["y"]), np.asarray(c["y"]))
    assert a.info["thermal"]["scheme_used"] == "euler" and a.info["thermal"]["drift"] == "ito"
    assert a.info["thermal"]["kbt_j"] == KBT


def test_off_is_the_deterministic_run_and_is_not_recorded():
    """brownian = false (the default) is the run without the key: the same numbers, bit for bit, no thermal record,
    and the spec's dict has no brownian entry (files written before stay as they were)."""
    sc, spec_on = _case(0.05, 0.005)
    spec_off = spec_on.replace(brownian=False)
    assert "brownian" not in spec_off.to_dict() and spec_on.to_dict()["brownian"] is True
    assert ad.AdhesionSpec.from_dict(spec_on.to_dict()) == spec_on
    r0 = ad.simulate_adhesion(sc, spec_off, seed=2)
    r1 = ad.simulate_adhesion(sc, ad.AdhesionSpec.from_dict(spec_off.to_dict()), seed=2)
    assert "thermal" not in r0.info
    for col in ("x", "y", "angle", "vx", "vy"):
        assert np.array_equal(np.asarray(r0[col]), np.asarray(r1[col]))
    # the deterministic settling is smooth; the thermal one is not
    ron = ad.simulate_adhesion(sc, spec_on, seed=2)
    assert not np.array_equal(np.asarray(ron["y"]), np.asarray(r0["y"]))


def test_file_key_and_bad_values():
    spec = ad.parse_adhesion({"brownian": True, "receptors": {"count": 0}})
    assert spec.brownian is True
    assert ad.parse_adhesion({"receptors": {"count": 0}}).brownian is False
    with pytest.raises(ParameterError, match=r"^adhesion\.brownian = .*yes.* is not one of: true, false"):
        ad.parse_adhesion({"brownian": "yes"})
    with pytest.raises(ParameterError, match="adhesion.brownian"):
        ad.AdhesionSpec(brownian=1)


@pytest.mark.parametrize("switch", ["basset", "inertia"])
def test_refused_with_memory_or_inertia(switch):
    sc, spec = _case(0.01, 0.001)
    sc = sc.replace(forces=dataclasses.replace(sc.forces, **{switch: True}))
    with pytest.raises(ParameterError, match=rf"adhesion\.brownian = true with forces\.{switch} = true"):
        ad.simulate_adhesion(sc, spec, seed=0)
