"""Benchmark and validation table: Brownian motion near the wall (tetherflow.brownian; physics.md §11).

Prints (1) the short-time diffusion coefficients measured by the validation integrator (mean-square displacement
against time, 20000 walkers, 20 steps of 1e-5 a^2/D0) over their exact values at several gaps, with standard
errors from 20 batches of walkers; (2) the goodness of fit (Kolmogorov-Smirnov and chi-square on 20 equiprobable
bins) of the equilibrium gap distribution to Boltzmann's, with the Ito drift, random finite differences and no
drift, and the mean gap against the exact one; (3) the cost per step of the thermal part (mobility, Cholesky
factor, drift, three normals) for each normal model, next to the mobility alone; (4) the single-tether engine's
cost per step with thermal motion on (forces.brownian, Ito and rfd drifts) and off, per tether kind, paired: off and
on run in turn, --engine-rounds times, and the ratio on/off is taken round by round (median and range), the
overdamped model at S = 1 1/s, r = 1 um, L = 2 um, 2e5 steps of 5 us (the compiled loop's time,
info["kernel_seconds"] / info["steps"], after a compiling run).

Units: a = 1, 6 pi mu a = 1, k_BT = 1 (D0 = 1); net weight 2 k_BT/a, Hammer-Apte repulsion F0 = k_BT, decay a/10.

    python benchmarks/brownian.py [--walkers 20000] [--eq-walkers 8000] [--eq-time 2] [--engine-rounds 5]
                                  [--only engine] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np
from scipy import stats

from tetherflow import brownian as B
from tetherflow._jit import jit
from tetherflow.hydro.resistance import NORMAL_FIT_COEFS, exact_resistance

MU = 1.0 / (6.0 * math.pi)
EQ = {"kbt_j": 1.0, "net_weight_n": 2.0, "repulsion_energy_j": 1.0, "repulsion_decay_1_m": 10.0}
#: Brenner (1961) lambda and GCB (1967 I) f_t, published tables (tests/data/wall_corrections.csv).
BRENNER = {1.1: 11.459, 1.5: 3.2054, 3.0: 1.5692}
GCB_FT = {1.1276: 2.1514, 1.5431: 1.5675, 3.7622: 1.1738}


def msd_slope(disp, t, batches=20):
    def slope(x):
        return float(np.sum(np.mean(x * x, axis=0) * t) / np.sum(t * t)) / 2.0
    est = [slope(b) for b in np.array_split(disp, batches)]
    return slope(disp), float(np.std(est, ddof=1) / math.sqrt(batches))


def short_time(h, rotating, n, seed, dt=1e-5, k=20):
    out, _ = B.simulate_free_sphere(np.full(n, h), radius_m=1.0, viscosity_pa_s=MU, kbt_j=1.0, dt_s=dt, n_steps=k,
                                    record_every=1, rotating=rotating, normal="fit", seed=seed)
    return dt * np.arange(1, k + 1), out[:, 0, :], out[:, 1, :], out[:, 2, :] - h


def diffusion_rows(n):
    rows = []
    for h, lam in BRENNER.items():
        t, _, _, dy = short_time(h, True, n, round(1e4 * h))  # a seed per gap: independent estimates
        d, se = msd_slope(dy, t)
        rows.append(("D_perp", h, "Brenner table", d * lam, se * lam))
    for h, ft in GCB_FT.items():
        t, dx, _, _ = short_time(h, False, n, round(1e4 * h))
        d, se = msd_slope(dx, t)
        rows.append(("D_par (no rotation)", h, "GCB table", d * ft, se * ft))
        ex = exact_resistance(h)
        m = np.linalg.inv(np.array([[ex["f_t"], -ex["f_r"]], [-(4 / 3) * ex["t_t"], (4 / 3) * ex["t_r"]]]))
        t, dx, dth, _ = short_time(h, True, n, round(1e4 * h) + 1)
        d, se = msd_slope(dx, t)
        rows.append(("D_par (rotation free)", h, "exact M_xx", d / m[0, 0], se / m[0, 0]))
        d, se = msd_slope(dth, t)
        rows.append(("D_rot", h, "exact M_tt", d / m[1, 1], se / m[1, 1]))
    t, dx, dth, dy = short_time(2000.0, True, n, 13)
    for name, disp, want in (("D far (x)", dx, 1.0), ("D far (y)", dy, 1.0), ("D_r far", dth, 0.75)):
        d, se = msd_slope(disp, t)
        rows.append((name, 2000.0, "k_BT/(6 pi mu a), k_BT/(8 pi mu a^3)", d / want, se / want))
    return rows


def equilibrium_rows(n, t_end, dt=1e-3):
    g = np.linspace(0.0, 20.0, 400001)
    cdf = B.equilibrium_gap_cdf(g, **EQ)
    d0 = np.interp(np.random.default_rng(21).random(n), cdf, g)
    edges = np.interp(np.linspace(0, 1, 21), cdf, g)
    edges[0], edges[-1] = 0.0, np.inf
    exact_mean = (1 / 4 - 1 / 144) / (1 / 2 - 1 / 12)
    rows = []
    for drift, normal in (("ito", "fit"), ("ito", "brenner"), ("rfd", "fit"), ("none", "fit")):
        t0 = time.perf_counter()
        out, counts = B.simulate_free_sphere(1.0 + d0, radius_m=1.0, viscosity_pa_s=MU, kbt_j=1.0, dt_s=dt,
                                             n_steps=round(t_end / dt), drift=drift, normal=normal, seed=22,
                                             **{k: v for k, v in EQ.items() if k != "kbt_j"})
        gaps = out[:, 2, -1] - 1.0
        ks = stats.kstest(gaps, lambda x: B.equilibrium_gap_cdf(x, **EQ))
        chi = stats.chisquare(np.histogram(gaps, edges)[0])
        rows.append({"drift": drift, "normal": normal, "ks_D": float(ks.statistic), "ks_p": float(ks.pvalue),
                     "chi2": float(chi.statistic), "chi2_p": float(chi.pvalue), "mean_gap": float(gaps.mean()),
                     "mean_gap_se": float(gaps.std() / math.sqrt(n)), "exact_mean_gap": exact_mean,
                     "rejected_steps": counts["rejected"], "wall_s": time.perf_counter() - t0})
    return rows


@jit(cache=False)
def _cost_loop(h, model, coefs, thermal, state):
    s = 0.0
    for i in range(h.size):
        mxx, mxt, mtt, myy, dm = B.wall_mobility(h[i], 1.0, MU, 1, model, coefs)
        s += mxx + dm
        if thermal:
            lxx, ltx, ltt, lyy = B.mobility_sqrt(mxx, mxt, mtt, myy)
            dx, dt_, dy = B.thermal_increment(lxx, ltx, ltt, lyy, 1.0, 1e-4, B.rng_normal(state),
                                              B.rng_normal(state), B.rng_normal(state))
            s += dx + dt_ + dy
    return s


def cost_rows():
    h = 1.0 + np.geomspace(1e-4, 10.0, 20000)
    coefs = NORMAL_FIT_COEFS
    state = np.array([1], dtype=np.uint64)
    rows = []
    for name, model in (("fit (many-bond engine)", B.NORMAL_FIT), ("brenner series", B.NORMAL_BRENNER),
                        ("schaffer", B.NORMAL_SCHAFFER)):
        best = {}
        for thermal in (False, True):
            _cost_loop(h[:10], model, coefs, thermal, state)
            b = math.inf
            for _ in range(5):
                t0 = time.perf_counter()
                _cost_loop(h, model, coefs, thermal, state)
                b = min(b, time.perf_counter() - t0)
            best[thermal] = 1e9 * b / h.size
        rows.append({"normal": name, "mobility_and_slope_ns": best[False], "with_noise_ns": best[True]})
    return rows


def engine_rows(rounds):
    """The single-tether engine's time per step (ns) with thermal motion off and on, paired round by round."""
    import statistics
    from dataclasses import replace

    import tetherflow as tf

    rows = []
    for kind in ("free", "hookean", "stiff", "helix"):
        base = tf.presets.scenario(shear_rate_1_s=1.0, tether=kind, radius_m=1e-6, length_m=2e-6,
                                   numerics=tf.Numerics(scheme="euler", dt_s=5e-6, max_time_s=1.0))
        base = base.replace(forces=replace(base.forces, basset=False, inertia=False, added_mass=False))
        cases = {"off": base}
        for drift in ("ito", "rfd"):
            cases[drift] = base.replace(forces=replace(base.forces, brownian=True, brownian_drift=drift))
        for sc in cases.values():
            tf.simulate(sc)  # compiled (or read from the cache) outside the timing
        per = {k: [] for k in cases}
        for _ in range(rounds):
            for k, sc in cases.items():
                info = tf.simulate(sc).info
                per[k].append(1e9 * info["kernel_seconds"] / info["steps"])
        row = {"tether": kind, "off_ns": statistics.median(per["off"])}
        for drift in ("ito", "rfd"):
            ratios = [b / a for a, b in zip(per["off"], per[drift], strict=True)]
            row[f"{drift}_ns"] = statistics.median(per[drift])
            row[f"{drift}_ratio"] = statistics.median(ratios)
            row[f"{drift}_ratio_range"] = [min(ratios), max(ratios)]
        rows.append(row)
    return rows


def print_engine(rows, rounds):
    print(f"\nsingle-tether engine, ns per step, thermal motion off / on (median of {rounds} paired rounds; ratio "
          "on/off per round: median [range])")
    print(f"{'tether':8s} {'off':>8s} {'ito':>8s} {'ito/off':>18s} {'rfd':>8s} {'rfd/off':>18s}")
    for r in rows:
        ri, rr = r["ito_ratio_range"], r["rfd_ratio_range"]
        print(f"{r['tether']:8s} {r['off_ns']:8.1f} {r['ito_ns']:8.1f} {r['ito_ratio']:6.2f} "
              f"[{ri[0]:.2f}, {ri[1]:.2f}] {r['rfd_ns']:8.1f} {r['rfd_ratio']:6.2f} [{rr[0]:.2f}, {rr[1]:.2f}]")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--walkers", type=int, default=20000)
    ap.add_argument("--eq-walkers", type=int, default=8000)
    ap.add_argument("--eq-time", type=float, default=2.0)
    ap.add_argument("--engine-rounds", type=int, default=5)
    ap.add_argument("--only", choices=("engine",), default=None, help="only the engine's cost per step")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    if args.only == "engine":
        eng = engine_rows(args.engine_rounds)
        if args.json:
            print(json.dumps({"engine": eng}, indent=1))
        else:
            print_engine(eng, args.engine_rounds)
        return
    diff = diffusion_rows(args.walkers)
    eq = equilibrium_rows(args.eq_walkers, args.eq_time)
    cost = cost_rows()
    eng = engine_rows(args.engine_rounds)
    if args.json:
        print(json.dumps({"diffusion": diff, "equilibrium": eq, "cost": cost, "engine": eng}, indent=1))
        return
    print(f"short-time diffusion, measured / exact ({args.walkers} walkers, MSD vs t over 20 steps of 1e-5)")
    print(f"{'quantity':24s} {'h':>8s}  {'ratio':>8s} {'s.e.':>7s}  (ratio-1)/se  reference")
    for name, h, ref, r, se in diff:
        print(f"{name:24s} {h:8.4f}  {r:8.4f} {se:7.4f}  {(r - 1) / se:+8.2f}     {ref}")
    print(f"\nequilibrium gap distribution ({args.eq_walkers} walkers from Boltzmann, t = {args.eq_time} a^2/D0, "
          "dt = 1e-3)")
    print(f"{'drift':6s} {'normal':8s} {'KS D':>7s} {'KS p':>9s} {'chi2':>8s} {'chi2 p':>9s} {'<gap>':>8s} "
          f"{'s.e.':>7s} {'exact':>7s} {'rejected':>8s}")
    for r in eq:
        print(f"{r['drift']:6s} {r['normal']:8s} {r['ks_D']:7.4f} {r['ks_p']:9.3g} {r['chi2']:8.1f} "
              f"{r['chi2_p']:9.3g} {r['mean_gap']:8.4f} {r['mean_gap_se']:7.4f} {r['exact_mean_gap']:7.4f} "
              f"{r['rejected_steps']:8d}")
    print("\ncost per step (ns; gaps 1e-4 .. 10 a, log-uniform): the mobility and dM_yy/dy, and with the Cholesky "
          "factor and three normals")
    for r in cost:
        print(f"{r['normal']:24s} {r['mobility_and_slope_ns']:8.1f} {r['with_noise_ns']:8.1f}")
    print_engine(eng, args.engine_rounds)


if __name__ == "__main__":
    main()
