"""Bond kinetics of the many-bond dynamics: formation rates in detailed balance with every rupture law, the
equilibrium bound fraction at fixed geometry (Boltzmann), exact rupture statistics, reproducibility.

Closed forms: Hammer & Apte's (1992) forward rate for a Bell bond on a spring [recalled form],
k_f = k_f0 exp[sigma |d| (x_b - |d|/2) / k_BT]; Dembo et al. (1988), k_f = k_f0 exp(-sigma_ts d^2 / 2 k_BT); a
two-state telegraph process with rates a (on) and b (off) spends the fraction a / (a + b) bound, with the variance
of its time average 2ab / ((a + b)^3 T).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tetherflow import adhesion as ad
from tetherflow.adhesion.presets import PEER_FORCES
from tetherflow.bonds import BellBond, CatchSlipBond, DemboBond, MarkovBond, fimh_mannose
from tetherflow.scenario import Cell, Flow, Scenario
from tetherflow.tethers import Stiff
from tetherflow.validation import ParameterError

KBT = 4.11e-21
SIGMA = 0.01
REST = 30e-9
GAP = 20e-9
RADIUS = 2e-6


def _held_scenario():
    return Scenario(cell=Cell(radius_m=RADIUS), flow=Flow(shear_rate_1_s=1e-30), tether=Stiff(4e-6),
                    forces=dataclasses.replace(PEER_FORCES, buoyancy=False), gravity_m_s2=0.0)


def _sites(heights_m, spacing=0.1e-6):
    """Body-frame sites whose bases are at the given heights above the wall for a cell at gap GAP, on a grid of
    three columns ``spacing`` apart (inside the sphere: within ~0.19 um of the axis at these heights)."""
    return tuple((spacing * (i % 3 - 1), -(RADIUS + GAP - s), spacing * (i // 3 - 0.5))
                 for i, s in enumerate(heights_m))


def _held_spec(bond, heights, *, duration, on_rate=3.0, wall="continuum", start_bonds=(), formation=True):
    return ad.AdhesionSpec(
        receptors=ad.Receptors(placement="explicit", positions_m=_sites(heights)),
        ligands=ad.Ligands(density_1_m2=1e12 if wall == "lattice" else 750e12, placement=wall),
        linker=ad.Linker(kind="spring", stiffness_n_per_m=SIGMA, rest_length_m=REST),
        kinetics=ad.Kinetics(bond=bond, on_rate_1_s=on_rate, formation=formation),
        repulsion=ad.Repulsion("none", 0.0, 1.0),
        start=ad.Start(gap_m=GAP, bonds=start_bonds),
        numerics=ad.AdhesionNumerics(duration_s=duration, sample_interval_s=duration / 10, max_step_s=duration),
        motion="frozen",
    )


BONDS = {
    "bell": BellBond(k0_1_s=2.6, x_b_m=0.5e-9, kbt_j=KBT),
    "catch_slip": CatchSlipBond(k_c_1_s=2.0, x_c_m=0.4e-9, k_s_1_s=0.5, x_s_m=0.3e-9, kbt_j=KBT),
    "dembo": DemboBond(k0_1_s=2.0, sigma_n_per_m=SIGMA, sigma_ts_n_per_m=0.004, kbt_j=KBT),
    "markov": MarkovBond.two_state(2.0, 0.3e-9, 0.1, 0.2e-9, 1.0, 0.5e-9, 3.0, 0.4e-9, kbt_j=KBT,
                                   initial="equilibrium"),
}


@pytest.mark.parametrize("name", list(BONDS))
def test_formation_rate_detailed_balance_identity(name):
    """k_on(l) / k_off(F(l)) = (k_on0 / k_off(0)) exp(-sigma (l - lambda)^2 / 2 k_BT) for every bond kind, on both
    sides of the rest length, to 1e-12 (k_off the p0-averaged unbinding rate of an N-state bond)."""
    bond = BONDS[name]
    spec = _held_spec(bond, [REST], duration=1.0)
    d = np.linspace(-2e-9, 2e-9, 17)
    kon = ad.formation_rate(spec, REST + d)
    p0 = bond.initial_distribution()
    koff = bond.unbinding_rates(SIGMA * np.abs(d)) @ p0
    koff0 = bond.unbinding_rates(0.0) @ p0
    ratio = (kon / koff) / (3.0 / koff0)
    assert np.allclose(ratio, np.exp(-SIGMA * d**2 / (2 * KBT)), rtol=1e-12, atol=0)


def test_formation_rate_closed_forms():
    """Bell on a spring: Hammer & Apte's k_f0 exp[sigma |d| (x_b - |d|/2) / k_BT]; Dembo: k_f0 exp(-sigma_ts d^2 /
    2 k_BT) (Dembo et al. 1988). Both to 1e-12."""
    d = np.linspace(-1.5e-9, 1.5e-9, 13)
    b = BONDS["bell"]
    got = ad.formation_rate(_held_spec(b, [REST], duration=1.0), REST + d)
    want = 3.0 * np.exp(SIGMA * np.abs(d) * (b.x_b_m - np.abs(d) / 2) / KBT)
    assert np.allclose(got, want, rtol=1e-12, atol=0)
    dm = BONDS["dembo"]
    got = ad.formation_rate(_held_spec(dm, [REST], duration=1.0), REST + d)
    assert np.allclose(got, 3.0 * np.exp(-dm.sigma_ts_n_per_m * d**2 / (2 * KBT)), rtol=1e-12, atol=0)


def _bound_fraction(res, n_sites, duration):
    b = res.bonds
    out = np.zeros(n_sites)
    for r, t0, t1 in zip(b["receptor"], b["t_formed"], b["t_ruptured"], strict=True):
        out[int(r)] += (t1 if np.isfinite(t1) else duration) - t0
    return out / duration


@pytest.mark.parametrize("name,wall", [("bell", "continuum"), ("dembo", "continuum"), ("bell", "lattice")])
def test_detailed_balance_equilibrium_bound_fraction(name, wall):
    """A cell held fixed, sites at fixed base-wall distances l around the rest length (zero force at l = lambda):
    each site's time-averaged bound fraction is K / (1 + K), K = k_on(l) / k_off(F(l)) = (k_on0 / k_off(0))
    exp(-sigma (l - lambda)^2 / 2 k_BT), within 4.5 standard deviations of a telegraph process' time average
    (3000 s, ~5000 transitions per site). On a lattice wall only the ligand straight below is in reach."""
    bond = BONDS[name]
    w = math.sqrt(KBT / SIGMA)
    d = np.array([-1.5, -0.75, 0.0, 0.5, 1.0, 1.5]) * w
    duration = 3000.0
    heights = REST + d
    spec = _held_spec(bond, heights, duration=duration, wall=wall)
    if wall == "lattice":  # lattice spacing 50 nm (400 per um^2); sites straight above lattice points 100 nm apart
        spec = spec.replace(ligands=ad.Ligands(density_1_m2=1 / (50e-9) ** 2, placement="lattice"),
                            receptors=ad.Receptors(placement="explicit", positions_m=tuple(
                                (p[0] + 25e-9, p[1], p[2] + 25e-9) for p in _sites(heights))))
        assert ad.linker_numbers(spec)["reach"] ** 2 < REST**2 + (50e-9) ** 2  # one ligand in reach per site
    res = ad.simulate_adhesion(_held_scenario(), spec, seed=7)
    assert res.is_valid, res.invalid
    got = _bound_fraction(res, len(d), duration)
    kon = ad.formation_rate(spec, heights)
    koff = bond.rate(SIGMA * np.abs(d))
    K = kon / koff
    want = K / (1 + K)
    sd = np.sqrt(2 * kon * koff / ((kon + koff) ** 3 * duration))
    assert np.all(np.abs(got - want) < 4.5 * sd), (got, want, sd)
    # and the Boltzmann factor itself: K(l) / K(lambda)
    assert np.allclose(K / K[2], np.exp(-SIGMA * d**2 / (2 * KBT)), rtol=1e-12)


@pytest.mark.parametrize("name", ["bell", "catch_slip", "markov"])
def test_rupture_lifetimes_at_constant_force(name):
    """400 pre-formed bonds held at one stretch (cell fixed, no formation): the mean lifetime is the bond's own
    mean lifetime at that force (1/k for single-state bonds, 1^T (-Q)^-1 p0 for the Markov bond) within 4 standard
    errors, and the fraction alive at that mean is within 4 binomial sigma of the exact survival there."""
    bond = BONDS[name] if name != "markov" else dataclasses.replace(BONDS["markov"], initial="state1")
    stretch = 1.0e-9
    n = 400
    heights = [REST + stretch] * n
    pos = tuple((0.0, -(RADIUS + GAP - h), 0.0) for h in heights)  # one place, independent bonds (continuum)
    start = tuple((i, p[0], p[2]) for i, p in enumerate(pos))
    f = SIGMA * stretch
    mean = float(bond.mean_lifetime(f))
    spec = _held_spec(bond, heights, duration=30 * mean, formation=False, start_bonds=start)
    spec = spec.replace(receptors=ad.Receptors(placement="explicit", positions_m=pos))
    res = ad.simulate_adhesion(_held_scenario(), spec, seed=11)
    life = res.bonds["t_ruptured"]
    assert np.isfinite(life).sum() >= n - 2
    life = life[np.isfinite(life)]
    sd_mean = np.std(life) / math.sqrt(life.size)
    assert abs(np.mean(life) - mean) < 4 * sd_mean, (np.mean(life), mean)
    s_exact = float(bond.survival([0.0, mean], [f, f])[-1])
    s_emp = np.mean(life > mean)
    assert abs(s_emp - s_exact) < 4 * math.sqrt(s_exact * (1 - s_exact) / n)


def test_same_seed_same_numbers_and_other_seeds_differ():
    sc = ad.psgl1_eselectin_scenario("100 1/s")
    spec = ad.psgl1_eselectin_spec(duration_s=0.05).replace(start=ad.Start(gap_m=27.15e-9))
    a = ad.simulate_adhesion(sc, spec, seed=1)
    b = ad.simulate_adhesion(sc, spec, seed=1)
    c = ad.simulate_adhesion(sc, spec, seed=2)
    for k in a.data:
        assert np.array_equal(a.data[k], b.data[k], equal_nan=True), k
    for k in a.events:
        assert np.array_equal(a.events[k], b.events[k]), k
    assert a.info["bonds_formed"] > 0
    assert not np.array_equal(a.receptor_positions, c.receptor_positions)
    assert not np.array_equal(a.data["x"], c.data["x"])


def test_wall_is_the_same_whatever_the_path():
    """The ligands of a wall tile come from a hash of the seed and the tile: generated in any order, the same."""
    from tetherflow.adhesion.geometry import ensure_tile

    def make():
        tag = np.full((8, 8, 2), -(1 << 62), dtype=np.int64)
        return tag, np.zeros((8, 8), dtype=np.int64), np.zeros((8, 8, 200, 2)), np.zeros((8, 8, 200), dtype=np.int8)

    seed = np.uint64(12345)
    bi = np.zeros((1, 6), dtype=np.int64)
    tiles = [(0, 0), (3, -2), (-5, 7)]
    out = {}
    for order in (tiles, tiles[::-1]):
        tag, cnt, lig, lb = make()
        for ix, iz in order:
            sx, sz = ensure_tile(ix, iz, seed, 1e15, 1.5e-7, 0, 1, tag, cnt, lig, lb, bi, 0, np.zeros(1, np.int64),
                                 np.zeros(1, np.uint64))
            out.setdefault((ix, iz), []).append(lig[sx, sz, : cnt[sx, sz]].copy())
    for v in out.values():
        assert np.array_equal(v[0], v[1]) and v[0].shape[0] > 0


def test_poisson_wall_density():
    """Ligands per tile average density x area (400 tiles, within 4 standard errors)."""
    from tetherflow.adhesion.geometry import ensure_tile

    ns = 20
    tag = np.full((ns, ns, 2), -(1 << 62), dtype=np.int64)
    cnt = np.zeros((ns, ns), dtype=np.int64)
    lig = np.zeros((ns, ns, 100, 2))
    lb = np.zeros((ns, ns, 100), dtype=np.int8)
    side, dens = 1e-7, 2e15  # mean 20 per tile
    counts = []
    for ix in range(ns):
        for iz in range(ns):
            sx, sz = ensure_tile(ix, iz, np.uint64(9), dens, side, 0, 1, tag, cnt, lig, lb, np.zeros((1, 6), np.int64),
                                 0, np.zeros(1, np.int64), np.zeros(1, np.uint64))
            counts.append(cnt[sx, sz])
            p = lig[sx, sz, : cnt[sx, sz]]
            assert np.all((p[:, 0] >= ix * side) & (p[:, 0] < (ix + 1) * side))
    counts = np.array(counts)
    assert abs(counts.mean() - 20) < 4 * math.sqrt(20 / counts.size)
    assert abs(counts.var() / 20 - 1) < 0.3  # Poisson: variance = mean


def test_bad_inputs_are_refused_before_work():
    with pytest.raises(ParameterError, match="receptors.count"):
        ad.Receptors(count=-1)
    with pytest.raises(ParameterError, match="ligands.placement"):
        ad.Ligands(placement="grid")
    with pytest.raises(ParameterError, match="linker.stiffness_n_per_m"):
        ad.Linker(stiffness_n_per_m=-1.0)
    with pytest.raises(ParameterError, match="kinetics.bond"):
        ad.Kinetics(bond="bell")
    with pytest.raises(ParameterError, match="start.bonds"):
        ad.AdhesionSpec(start=ad.Start(bonds=((3, 0.0, 0.0),)))
    with pytest.raises(ParameterError, match="seed"):
        ad.simulate_adhesion(ad.psgl1_eselectin_scenario(), ad.psgl1_eselectin_spec(), seed=-1)
    with pytest.raises(ParameterError, match="outcomes.firm_fraction"):
        ad.Outcomes(firm_fraction=0.6, rolling_fraction=0.5)
    with pytest.raises(ParameterError, match="numerics.sample_interval_s"):
        ad.AdhesionNumerics(duration_s=1.0, sample_interval_s=1e-12)
    with pytest.raises(ParameterError, match="Hookean"):
        ad.single_tether_case(ad.psgl1_eselectin_scenario())


def test_markov_initial_state_and_fimh_runs():
    """A FimH catch bond (two states) on the PSGL geometry: runs, and its bonds start in state 1 (the bond's
    initial distribution "state1")."""
    sc = ad.psgl1_eselectin_scenario("50 1/s")
    spec = ad.psgl1_eselectin_spec(duration_s=0.05, receptors=2000).replace(start=ad.Start(gap_m=27.2e-9))
    spec = spec.replace(kinetics=dataclasses.replace(spec.kinetics, bond=fimh_mannose(kbt_j=spec.kinetics.kbt_j)))
    res = ad.simulate_adhesion(sc, spec, seed=2)
    assert res.is_valid
    form = res.events["type"] == 0
    assert np.all(res.events["state"][form] == 0)
    assert any("synthetic" in w for w in res.warnings)


def _formation_case(name, kind):
    """Kernel numbers of the linker and bond: (code, k, rest, length_min, kbt, ulogk0, ua, ub, lk0, reach)."""
    from tetherflow.adhesion.kinetics import unbinding_terms
    from tetherflow.adhesion.linker import linker_numbers

    spec = _held_spec(BONDS[name], [REST], duration=1.0)
    spec = spec.replace(linker=ad.Linker(kind=kind, stiffness_n_per_m=SIGMA, rest_length_m=REST))
    ln = linker_numbers(spec)
    ulogk0, ua, ub, lk0 = unbinding_terms(spec.kinetics.bond)
    return (ln["code"], ln["k"], ln["rest"], ln["length_min"], spec.kinetics.kbt_j, ulogk0, ua, ub, lk0, ln["reach"])


@pytest.mark.parametrize("kind", ["spring", "hookean"])
@pytest.mark.parametrize("name", list(BONDS))
def test_formation_segment_is_the_integral_of_the_rate(name, kind):
    """The closed form (erf differences) of int_0^1 k_on(rest + d(s)) / k_on0 ds for d linear from d0 to d1 against
    adaptive quadrature (scipy quad, the rate's kinks at d = 0 and length_min as break points) of
    kinetics.log_formation_factor, to 1e-8 relative, on segments across the peak, in one tail, across the rest
    length, reversed, and short enough for the Simpson branch."""
    from scipy.integrate import quad

    from tetherflow.adhesion.kinetics import formation_segment, log_formation_factor

    code, k, rest, lmin, kbt, ulogk0, ua, ub, lk0, reach = _formation_case(name, kind)
    w = math.sqrt(kbt / k)

    def rate(d):
        return math.exp(log_formation_factor(rest + d, code, k, rest, lmin, kbt, ulogk0, ua, ub, lk0))

    cases = [(-3 * w, 4 * w), (4 * w, -3 * w), (0.5 * w, 6 * w), (-6 * w, -0.2 * w), (1e-3 * w, 2e-3 * w),
             (lmin - rest - w, 0.5 * w), (-0.1 * w, 0.1 * w), (2 * w, 2 * w + 1e-4 * w)]
    for d0, d1 in cases:
        got = formation_segment(d0, d1, code, k, rest, lmin, kbt, ulogk0, ua, ub, lk0)
        lo, hi = min(d0, d1), max(d0, d1)
        pts = [p for p in (0.0, lmin - rest) if lo < p < hi]
        want = quad(rate, lo, hi, points=pts or None, epsabs=0, epsrel=1e-12, limit=200)[0] / (hi - lo)
        assert got == pytest.approx(want, rel=1e-8, abs=1e-300), (name, kind, d0 / w, d1 / w)


@pytest.mark.parametrize("wall", ["continuum", "random"])
def test_site_hazard_along_a_large_step(wall):
    """The integrated formation hazard of a site along one large step (hazards.site_hazard with
    hazards.site_subdivisions' pieces) against the rate summed over 4000 points of the step's path (the
    configuration linear in time, receptor_rate at each: the midpoint rule, error ~1e-7 here): within 2e-3
    relative (7.7e-4 measured at worst on the continuum, 2e-5 on the Poisson wall) plus 1e-5 of the hazard of a
    site held at the window's peak over the step, for 77 sites near the lowest point of the PSGL-1 cell sliding
    60 nm and rolling 4 mrad past the wall; its partial integrals grow with u and end at the whole step's."""
    from tetherflow.adhesion import engine as E
    from tetherflow.adhesion import hazards as K
    from tetherflow.adhesion import layout as L

    sc = ad.psgl1_eselectin_scenario("100 1/s")
    a = sc.cell.radius_m
    # sites on the sphere near its lowest point, whose bases pass through the window during the step
    pos = tuple((x, -math.sqrt(a * a - x * x - z * z), z) for x in np.linspace(-0.1e-6, 0.1e-6, 11)
                for z in np.linspace(-60e-9, 60e-9, 7))
    spec = ad.psgl1_eselectin_spec(duration_s=0.01, wall=wall).replace(
        start=ad.Start(gap_m=27e-9), receptors=ad.Receptors(placement="explicit", positions_m=pos))
    arr, _info, _pos = E.pack(sc, spec, 3)
    P, I = arr["P"], arr["I"]
    x0, y0, t0 = 0.0, a + 27e-9, 0.0
    dx, dy, dth = 60e-9, 0.3e-9, 4e-3  # the lowest point slips 42 nm
    phi, rho, rz = arr["phi"], arr["rho"], arr["rz"]
    nodes = np.zeros((1000, 10))
    args = (P, I, rho, phi, rz, arr["ulogk0"], arr["ua"], arr["ub"], arr["seed_arr"][0], arr["tag"], arr["cnt"],
            arr["lig"], arr["lbound"], arr["bi"], 0, arr["tflags"], arr["tmp"])
    n_pos = 0
    errs = []
    for i in range(rho.size):
        n = K.site_subdivisions(i, x0, y0, t0, dx, dy, dth, P, I, rho, phi)
        got = K.site_hazard(i, x0, y0, t0, dx, dy, dth, 1.0, n, *args, nodes)
        m = 4000
        s = (np.arange(m) + 0.5) / m
        ref = np.mean([K.receptor_rate(i, x0 + u * dx, y0 + u * dy, t0 + u * dth, P, I, rho, phi, rz,
                                       arr["ulogk0"], arr["ua"], arr["ub"], arr["seed_arr"][0], arr["tag"],
                                       arr["cnt"], arr["lig"], arr["lbound"], arr["bi"], 0, arr["tflags"],
                                       arr["tmp"], False, 0.0)[0] for u in s]) / P[L.P_KON]
        # the unit is the hazard of a site held at the window's peak (k_on = k_on0) for the whole step: the
        # distance's error (<= 0.01 windows) shifts the rate by a factor e^(0.01 |d - x_b| / w), so far out in the
        # window's tails the relative error grows while the hazard itself is negligible
        errs.append((abs(got - ref), ref, n))
        assert abs(got - ref) <= 2e-3 * ref + 1e-5, (i, n, got, ref)
        if ref > 1e-3:
            n_pos += 1
            parts = [K.site_hazard(i, x0, y0, t0, dx, dy, dth, u, n, *args, nodes) for u in (0.25, 0.5, 0.75, 1.0)]
            assert np.all(np.diff(parts) >= -1e-15 * got) and parts[-1] == pytest.approx(got, rel=1e-12)
    assert n_pos >= 2, errs
