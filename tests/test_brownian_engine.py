"""Thermal motion in the single-tether engine (forces.brownian; tetherflow.engine.thermal; physics.md §11), checked
by exact statistics: equipartition of a Hookean tether's stretch, the Boltzmann distribution of the height (a
Hookean tether near the wall) and of the angle (a stiff rod), the short-time diffusion of a free sphere at three
gaps against tetherflow.brownian's mobility, the drift shown to be needed, and the bookkeeping (off is unchanged,
the same seed gives the same numbers, refusals, the record).

Every case is without flow (a shear rate of 1e-9 1/s) and overdamped (no Basset force, inertia or lift); the cell is
lighter than the fluid (its buoyancy pulls it up, away from the anchor on the wall, so the tether is loaded and the
run does not end at the wall). The expected values are Boltzmann's distribution, P(x, y) ~ exp(-U/k_BT) in the plane
(P(R, theta) ~ R exp(-U/k_BT) in polar form), integrated by quadrature here, and the mobility of
tetherflow.brownian (Goldman, Cox & Brenner 1967; Schaffer et al. 2007). Tolerances are a few standard errors,
estimated from independent runs (seeds), with an absolute bound beside them, so a wrong noise, mobility or drift
fails them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from tetherflow import brownian as B
from tetherflow._codes import NORMAL_SCHAFFER
from tetherflow.constants import BOLTZMANN_J_K, TEMPERATURE_DEFAULT_K
from tetherflow.engine import simulate
from tetherflow.scenario import Cell, Flow, Fluid, ForceModel, Numerics, Scenario
from tetherflow.tethers import Free, Hookean, Stiff
from tetherflow.validation import ParameterError

KBT = BOLTZMANN_J_K * TEMPERATURE_DEFAULT_K
A = 1e-6  # sphere radius, m
ETA = 1e-3
D6 = 6 * math.pi * ETA * A
RHO_F, RHO_S = 1000.0, 500.0
VOL = 4 / 3 * math.pi * A**3
OVERDAMPED = {"basset": False, "inertia": False, "added_mass": False, "lift": False}


def _scenario(tether, *, dt, t_end, seed=0, gravity=100.0, drift="ito", brownian=True, stop=1.001, **forces):
    fm = ForceModel(**{**OVERDAMPED, **forces}, brownian=brownian, brownian_drift=drift)
    return Scenario(cell=Cell(radius_m=A, density_kg_m3=RHO_S), flow=Flow(shear_rate_1_s=1e-9), tether=tether,
                    forces=fm, fluid=Fluid(density_kg_m3=RHO_F, viscosity_pa_s=ETA), gravity_m_s2=gravity,
                    numerics=Numerics(scheme="euler", dt_s=dt, max_time_s=t_end, seed=seed, stop_height_radii=stop))


def _run(sc):
    tr = simulate(sc)
    assert tr.status == "ok" and tr.stop_reason == "time_limit", (tr.status, tr.stop_reason, tr.invalid)
    return tr


def _polar_boltzmann(r0, k, lift_n, n_r=3001, n_th=1201):
    """Grid (R, theta) and the normalised Boltzmann weight R exp(-U/k_BT) of a one-sided spring (rest R0, stiffness
    k) holding a sphere pulled up by ``lift_n`` from an anchor on the wall: U = k (R - R0)_+^2 / 2 - F R cos theta,
    on the centre's side of the wall (R cos theta > a)."""
    s = math.sqrt(KBT / k)
    rr = np.linspace(max(A, r0 + lift_n / k - 12 * s), r0 + lift_n / k + 12 * s, n_r)
    th_w = 12 / math.sqrt(lift_n * rr[-1] / KBT)
    th = np.linspace(-min(th_w, 1.5), min(th_w, 1.5), n_th)
    R, T = np.meshgrid(rr, th, indexing="ij")
    u = 0.5 * k * np.clip(R - r0, 0, None) ** 2 - lift_n * R * np.cos(T)
    w = R * np.exp(-(u - u.min()) / KBT) * (R * np.cos(T) > A)
    return R, T, w / w.sum()


def _buoyancy():
    return (RHO_F - RHO_S) * VOL


# --- equipartition -----------------------------------------------------------------------------------------------
def test_hookean_stretch_equipartition_far_from_the_wall():
    """k <(R - <R>)^2> = k_BT (k_BT/2 in the one degree of freedom the spring constrains), against the exact
    variance of R under Boltzmann's distribution (quadrature); 8 seeds, 4 standard errors and 3 %."""
    k, g = 3e-7, 100.0
    f = _buoyancy() * g
    teth = Hookean(length_m=2e-6, stiffness_n_per_m=k)  # R0 = 3 um: the gap stays > 2 a
    tau = D6 * 1.4 / k  # the radial relaxation time (lambda ~ 1.4 at h ~ 3.7)
    R, _, w = _polar_boltzmann(3e-6, k, f)
    mean = (w * R).sum()
    var_exact = (w * (R - mean) ** 2).sum()
    ratios = []
    for seed in range(8):
        tr = _run(_scenario(teth, dt=tau / 400, t_end=500 * tau, seed=seed, gravity=g))
        ext = tr.data["extension"][len(tr.t) // 20:]  # drop the start (the spring at rest length)
        ratios.append(np.var(ext) / var_exact)
    ratios = np.array(ratios)
    se = ratios.std(ddof=1) / math.sqrt(ratios.size)
    assert abs(var_exact * k / KBT - 1) < 0.01  # the exact value is equipartition to 1 % here
    assert abs(ratios.mean() - 1) < max(4 * se, 0.005) and abs(ratios.mean() - 1) < 0.03, (ratios.mean(), se)


# --- the height near the wall, and the drift ------------------------------------------------------------------
def _near_wall_heights(drift, seeds, n_tau=2000):
    """A spring (rest R0 = 1.025 a) holds the buoyant sphere near the wall: the stretch's spread s = 25 nm, the
    mean stretch 5 s and the mean gap 6 s = 0.15 a (the run must not reach the wall: 6 standard deviations), the
    buoyancy F R ~ 230 k_BT keeps it nearly vertical."""
    s = 0.025e-6
    k = KBT / s**2
    lift = 5 * s * k
    g = lift / _buoyancy()
    r0 = A + 6 * s - 5 * s
    teth = Hookean(length_m=r0 - A, stiffness_n_per_m=k)
    tau = D6 * 8.0 / k  # lambda ~ 8 at the mean gap
    out = []
    for seed in seeds:
        tr = _run(_scenario(teth, dt=tau / 200, t_end=n_tau * tau, seed=seed, gravity=g, drift=drift))
        out.append(tr.data["y"][len(tr.t) // 20:])
    R, T, w = _polar_boltzmann(r0, k, lift)
    return out, (w * (R * np.cos(T) - A)).sum()


def test_height_near_the_wall_is_boltzmann_with_the_drift_and_wrong_without():
    """The mean gap of a sphere held 0.15 a above the wall by a spring: with the Ito drift it is Boltzmann's (4
    standard errors over 4 seeds, and 0.5 %); without the drift it is measurably smaller (the sphere lingers where
    its normal mobility is low, P ~ exp(-U/k_BT) lambda(h) to first order; 3 % here): > 6 standard errors and
    > 1 % off."""
    seeds = range(4)
    ys, gap_exact = _near_wall_heights("ito", seeds)
    gaps = np.array([np.mean(y) - A for y in ys])
    se = gaps.std(ddof=1) / math.sqrt(gaps.size)
    assert abs(gaps.mean() - gap_exact) < max(4 * se, 1e-4 * gap_exact), (gaps.mean(), gap_exact, se)
    assert abs(gaps.mean() / gap_exact - 1) < 0.005
    ys0, _ = _near_wall_heights("none", seeds)
    gaps0 = np.array([np.mean(y) - A for y in ys0])
    se0 = gaps0.std(ddof=1) / math.sqrt(gaps0.size)
    assert gap_exact - gaps0.mean() > 6 * max(se, se0) and gaps0.mean() / gap_exact < 0.99, (gaps0.mean(),
                                                                                              gap_exact)


def test_height_near_the_wall_with_random_finite_differences():
    """The "rfd" drift gives the same equilibrium (4 standard errors over 4 seeds, and 0.7 %)."""
    ys, gap_exact = _near_wall_heights("rfd", range(10, 14))
    gaps = np.array([np.mean(y) - A for y in ys])
    se = gaps.std(ddof=1) / math.sqrt(gaps.size)
    assert abs(gaps.mean() - gap_exact) < max(4 * se, 1e-4 * gap_exact) and abs(gaps.mean() / gap_exact - 1) < 0.007


# --- the stiff rod: the angle ---------------------------------------------------------------------------------
def _stiff_angles(drift, seeds, beta_f_r0=60.0, n_tau=4000):
    r0 = 1.3e-6  # the rod holds the centre 0.3 a above the wall at theta = 0
    g = beta_f_r0 * KBT / r0 / _buoyancy()
    tau = D6 * 1.9 * r0 * r0 / (beta_f_r0 * KBT)  # the angular relaxation time
    teth = Stiff(length_m=r0 - A)
    samples, all_th = [], []
    for seed in seeds:
        tr = _run(_scenario(teth, dt=tau / 200, t_end=n_tau * tau, seed=seed, gravity=g, drift=drift))
        t = tr.t
        th = np.arctan2(tr.data["x"], tr.data["y"])
        keep = t > 20 * tau
        all_th.append(th[keep])
        grid = np.arange(20 * tau, t[-1], 5 * tau)  # samples 5 relaxation times apart: close to independent
        samples.append(np.interp(grid, t, th))
    return np.concatenate(samples), all_th, beta_f_r0


def _angle_cdf(beta):
    th = np.linspace(-1.2, 1.2, 20001)
    p = np.exp(beta * (np.cos(th) - 1))
    c = np.cumsum(p)
    c /= c[-1]
    return lambda x: np.interp(x, th, c)


def test_stiff_rod_angle_is_boltzmann():
    """The angle of a buoyant sphere on a rod above its anchor (U = -F R0 cos theta, F R0 = 60 k_BT, the centre
    0.3 a above the wall): a Kolmogorov-Smirnov test of near-independent samples against P ~ exp(F R0 cos theta /
    k_BT) (p > 1e-3), and <theta^2> within 4 standard errors and 3 % of the exact value."""
    samples, runs, beta = _stiff_angles("ito", range(4))
    assert stats.kstest(samples, _angle_cdf(beta)).pvalue > 1e-3
    th = np.linspace(-1.2, 1.2, 20001)
    p = np.exp(beta * (np.cos(th) - 1))
    m2 = (p * th**2).sum() / p.sum()
    per = np.array([np.mean(r**2) for r in runs])
    se = per.std(ddof=1) / math.sqrt(per.size)
    assert abs(per.mean() - m2) < max(4 * se, 0.003 * m2) and abs(per.mean() / m2 - 1) < 0.03, (per.mean(), m2, se)


# --- short-time diffusion of a free sphere --------------------------------------------------------------------
@pytest.mark.parametrize("h", [1.1, 2.0, 10.0])
def test_free_sphere_short_time_diffusion_at_three_gaps(h):
    """The one-step and 20-step mean-square displacements of a free sphere started at centre height h a, parallel
    and normal, against 2 D t with D = k_BT M_xx, k_BT M_yy of :func:`tetherflow.brownian.wall_mobility` (a
    non-rotating sphere, f_t of Goldman, Cox & Brenner; Schaffer's normal factor): 1500 runs of 20 steps."""
    mxx, _, _, myy, _ = B.wall_mobility(h, A, ETA, 0, NORMAL_SCHAFFER, np.zeros((1, 2)))
    d_par, d_perp = KBT * mxx, KBT * myy
    gap = (h - 1) * A
    dt = (0.003 * gap) ** 2 / (2 * d_perp * 20)  # 20 steps move the centre ~0.3 % of the gap
    teth = Free(length_m=(h - 1) * A)  # the free sphere starts at R0 = L + a
    dx1, dy1, dx20, dy20 = [], [], [], []
    for seed in range(1500):
        tr = simulate(_scenario(teth, dt=dt, t_end=20 * dt, seed=seed, gravity=0.0, parallel_model="gcb_split"))
        x, y = tr.data["x"], tr.data["y"]
        dx1.append(np.diff(x))
        dy1.append(np.diff(y))
        dx20.append(x[-1] - x[0])
        dy20.append(y[-1] - y[0])
    dx1, dy1 = np.concatenate(dx1), np.concatenate(dy1)
    n1 = dx1.size
    assert np.mean(dx1**2) / (2 * d_par * dt) == pytest.approx(1.0, abs=4 * math.sqrt(2 / n1))
    assert np.var(dy1) / (2 * d_perp * dt) == pytest.approx(1.0, abs=4 * math.sqrt(2 / n1))
    n20 = len(dx20)
    assert np.mean(np.square(dx20)) / (2 * d_par * 20 * dt) == pytest.approx(1.0, abs=4 * math.sqrt(2 / n20))
    assert np.var(dy20) / (2 * d_perp * 20 * dt) == pytest.approx(1.0, abs=4 * math.sqrt(2 / n20))


def test_free_sphere_without_wall_corrections_is_stokes_einstein():
    """With the wall corrections off the one-step MSD is 2 D dt, D = k_BT/(6 pi eta a) (Einstein 1905)."""
    d0 = KBT / D6
    tr = _run(_scenario(Free(length_m=5e-6), dt=1e-4, t_end=2.0, gravity=0.0, parallel=False, normal=False))
    dx, dy = np.diff(tr.data["x"]), np.diff(tr.data["y"])
    tol = 4 * math.sqrt(2 / dx.size)
    assert np.mean(dx**2) / (2 * d0 * 1e-4) == pytest.approx(1.0, abs=tol)
    assert np.mean(dy**2) / (2 * d0 * 1e-4) == pytest.approx(1.0, abs=tol)


# --- bookkeeping ----------------------------------------------------------------------------------------------
def _hookean_case(**kw):
    return _scenario(Hookean(length_m=1e-6, stiffness_n_per_m=1e-6), dt=1e-4, t_end=0.05, **kw)


def test_same_seed_same_numbers_other_seed_other_numbers():
    a = simulate(_hookean_case(seed=7))
    b = simulate(_hookean_case(seed=7))
    c = simulate(_hookean_case(seed=8))
    for name in ("x", "y", "tension"):
        assert np.array_equal(a.data[name], b.data[name])
    assert not np.array_equal(a.data["x"], c.data["x"])


def test_brownian_off_is_unchanged_by_the_thermal_settings():
    """With forces.brownian off, the drift, temperature and seed do nothing (byte-identical data) and are not
    recorded (the record is what it was before thermal motion existed; tests/test_snapshots.py pins the rest)."""
    base = simulate(_hookean_case(brownian=False))
    sc = _hookean_case(brownian=False, drift="rfd", seed=5)
    sc = sc.replace(fluid=Fluid(density_kg_m3=RHO_F, viscosity_pa_s=ETA, temperature_k=300.0))
    other = simulate(sc)
    for name in base.data:
        assert np.array_equal(base.data[name], other.data[name]), name
    d = _hookean_case(brownian=False).to_dict()
    assert "brownian" not in d["forces"] and "seed" not in d["numerics"] and "temperature_k" not in d["fluid"]
    d = _hookean_case(seed=3).to_dict()
    assert d["forces"]["brownian"] is True and d["numerics"]["seed"] == 3
    assert d["fluid"]["temperature_k"] == TEMPERATURE_DEFAULT_K
    assert Scenario.from_dict(d) == _hookean_case(seed=3)


def test_temperature_sets_the_noise():
    """k_BT from fluid.temperature: the one-step MSD of a free sphere scales with T (450 K against 225 K: twice),
    4 standard errors."""
    out = []
    for tk in (225.0, 450.0):
        sc = _scenario(Free(length_m=5e-6), dt=1e-4, t_end=1.0, gravity=0.0, parallel=False, normal=False)
        sc = sc.replace(fluid=Fluid(density_kg_m3=RHO_F, viscosity_pa_s=ETA, temperature=f"{tk:g} K"))
        out.append(np.mean(np.diff(_run(sc).data["x"]) ** 2))
    assert out[1] / out[0] == pytest.approx(2.0, rel=4 * math.sqrt(4 / 10000))


@pytest.mark.parametrize("changes, words", [
    ({"forces": {"basset": True}}, "forces.basset = false"),
    ({"forces": {"inertia": True}}, "forces.inertia = false"),
    ({"numerics": {"scheme": "bdf2"}}, "numerics.scheme = 'euler'"),
    ({"numerics": {"adaptive": True, "dt_s": None}}, "numerics.adaptive = false"),
])
def test_refused_combinations_name_the_keys(changes, words):
    fm = {**OVERDAMPED, "brownian": True, **changes.get("forces", {})}
    num = {"scheme": "euler", "dt_s": 1e-4, "max_time_s": 0.01, **changes.get("numerics", {})}
    if num.get("adaptive"):
        num["scheme"] = "euler"
    with pytest.raises(ParameterError, match=words.replace(".", r"\.")):
        Scenario(cell=Cell(radius_m=A), flow=Flow(shear_rate_1_s=1.0), tether=Stiff(length_m=1e-6),
                 forces=ForceModel(**fm), numerics=Numerics(**num))


def test_the_preset_default_is_named(tmp_path):
    """From a file of the paper's preset (Basset and inertia on): exit 2, one line naming both switches and the
    preset, before any work (no output file)."""
    from typer.testing import CliRunner

    from tetherflow.cli import app

    runner = CliRunner()
    p = tmp_path / "case.toml"
    assert runner.invoke(app, ["init", str(p), "--tether", "stiff", "--bond", "none"]).exit_code == 0
    text = p.read_text().replace("[forces]\n", "[forces]\nbrownian = true\n", 1)
    p.write_text(text)
    res = runner.invoke(app, ["run", str(p), "-o", str(tmp_path / "out.nc")])
    assert res.exit_code == 2
    line = res.output.strip()
    assert "\n" not in line and "forces.basset = false" in line and "forces.inertia = false" in line
    assert "zakrisson2015" in line
    assert not (tmp_path / "out.nc").exists()


def test_file_keys_and_the_record(tmp_path):
    """forces.brownian, forces.brownian_drift, fluid.temperature and numerics.seed from a file; the netCDF result
    records the switch, the temperature, the drift and the seed."""
    from tetherflow.scenario_file import example_text, loads

    text = example_text(tether="hookean", bond=None)
    text = text.replace("[forces]\n", '[forces]\nbrownian = true\nbrownian_drift = "rfd"\n', 1)
    text = text.replace("basset = true", "basset = false").replace("inertia = true", "inertia = false")
    text = text.replace("[numerics]\n", '[numerics]\nscheme = "euler"\nseed = 42\nmax_time = "1 ms"\n', 1)
    text = text.replace("[fluid]\n", '[fluid]\ntemperature = "25 degC"\n', 1)
    sf = loads(text)
    sc = sf.scenario
    assert sc.forces.brownian and sc.forces.brownian_drift == "rfd" and sc.numerics.seed == 42
    assert sc.fluid.temperature_k == pytest.approx(298.15)
    tr = simulate(sc)
    path = tr.to_netcdf(tmp_path / "r.nc")
    import h5py

    with h5py.File(path, "r") as f:
        at = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
    assert at["param.forces.brownian"] == 1 and at["param.forces.brownian_drift"] == "rfd"
    assert at["param.numerics.seed"] == 42 and at["param.fluid.temperature_k"] == pytest.approx(298.15)


# --- long versions --------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_stiff_rod_angle_with_random_finite_differences_long():
    """The "rfd" drift on the arc: the same Boltzmann angle distribution (KS, p > 1e-3; <theta^2> to 2 %)."""
    samples, runs, beta = _stiff_angles("rfd", range(20, 28), n_tau=8000)
    assert stats.kstest(samples, _angle_cdf(beta)).pvalue > 1e-3
    th = np.linspace(-1.2, 1.2, 20001)
    p = np.exp(beta * (np.cos(th) - 1))
    m2 = (p * th**2).sum() / p.sum()
    per = np.array([np.mean(r**2) for r in runs])
    se = per.std(ddof=1) / math.sqrt(per.size)
    assert abs(per.mean() - m2) < max(4 * se, 0.003 * m2) and abs(per.mean() / m2 - 1) < 0.02


@pytest.mark.slow
def test_stiff_rod_angle_without_drift_is_wrong_long():
    """Without the drift on the arc, <theta^2> is measurably off the Boltzmann value (the sphere lingers where the
    tangential resistance is large, nearer the wall): > 6 standard errors."""
    _, runs, beta = _stiff_angles("none", range(30, 38), n_tau=8000)
    _, runs_ok, _ = _stiff_angles("ito", range(30, 38), n_tau=8000)
    th = np.linspace(-1.2, 1.2, 20001)
    p = np.exp(beta * (np.cos(th) - 1))
    m2 = (p * th**2).sum() / p.sum()
    bad = np.array([np.mean(r**2) for r in runs])
    ok = np.array([np.mean(r**2) for r in runs_ok])
    se = max(bad.std(ddof=1), ok.std(ddof=1)) / math.sqrt(bad.size)
    assert abs(ok.mean() - m2) < 4 * se
    assert abs(bad.mean() - m2) > 6 * se


def test_arc_drift_is_the_slope_of_the_tangential_mobility():
    """On the arc (stiff rod, pilus) the Ito drift force is -k_BT zeta_t'(theta)/(R0 zeta_t): against a central
    difference of :func:`tetherflow.engine.thermal.arc_resistance` in theta (1e-6 relative), and the mean of the
    random-finite-difference force over 4000 normals against it (4 standard errors)."""
    from tetherflow._codes import KIND_STIFF, PAR_GCB_SPLIT
    from tetherflow.engine.forces import wall_factors
    from tetherflow.engine.thermal import arc_resistance, thermal_force

    rad, th = 1.3e-6, 0.4
    sn, cs = math.sin(th), math.cos(th)
    args = (PAR_GCB_SPLIT, 1, NORMAL_SCHAFFER)
    _, ct, cn = wall_factors(rad * cs / A, 1, *args)
    ctd, cnd = D6 * ct, D6 * cn

    def force(drift, w=0.0):
        fx, fy, _ = thermal_force(KIND_STIFF, drift, D6, A, KBT, 1e-3, rad * cs, sn, cs, rad, ctd, cnd, 1, *args,
                                  0.0, 0.0, w)
        return fx * cs - fy * sn  # along the tangent (cos, -sin)

    d = 1e-5
    zp = arc_resistance(rad, math.sin(th + d), math.cos(th + d), A, D6, 1, *args)
    zm = arc_resistance(rad, math.sin(th - d), math.cos(th - d), A, D6, 1, *args)
    zeta = ctd * cs * cs + cnd * sn * sn
    expected = -KBT * (zp - zm) / (2 * d) / (rad * zeta)
    assert force(0) == pytest.approx(expected, rel=1e-6)
    rng = np.random.default_rng(5)
    samples = np.array([force(1, w) for w in rng.standard_normal(4000)])
    assert abs(samples.mean() - expected) < 4 * samples.std() / math.sqrt(samples.size)
