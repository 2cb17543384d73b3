"""Benchmark: the fast engine (exponential-sum history) against the L1 reference and scipy's solve_ivp.

Runs, in one process, the Table 1 case r = 1 um, L = 2 um, S = 1000 1/s (zakrisson2015, stiff tether) at about
10^3, 10^4, 10^5 and 10^6 steps through
  (a) the fast engine (history = "exp"),
  (b) the L1 reference path (history = "l1"; skipped where its O(N^2) cost would exceed --max-reference-s, with
      the time extrapolated from the largest run as N^2),
  (c) the same model with the Basset force off solved by scipy.integrate.solve_ivp (Radau, the stiff solver a
      user would pick: the inertial time m_eff/(6 pi eta r) ~ 1e-7 s makes the problem stiff), at the tolerance
      that matches the engine's own error against a converged reference,
and prints scenario, steps, wall time of each, speed-up and the largest relative tether-force difference between
(a) and (b). A second table times regenerating Tables 1 and 2 (64 runs) with each history method.

    python benchmarks/run.py [--json] [--quick]
    python benchmarks/run.py --accuracy-only [--scheme bdf2] [--repeat 3]   (the adaptive engine vs Radau only)
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

import tetherflow as tf
from tetherflow.engine import effective_mass_kg, fluid_force, stop_height_m, time_step
from tetherflow.reproduce.tables import compute_table

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from closed_forms import settling_basset_velocity  # noqa: E402  (the test suite's closed forms, one copy)

#: the scheme of the adaptive runs against Radau: BDF2 with local extrapolation (third order, history-free)
ADAPTIVE_SCHEME = "bdf2x"


def scenario(steps_per, history="exp", basset=True, s=1000.0, extrapolate=False):
    # the L1 reference is O(N^2): its cost guard counts steps to the time limit, the run stops at the wall (~4/S)
    num = tf.Numerics(steps_per_shear_time=steps_per, history=history, extrapolate=extrapolate,
                      max_l1_steps=10**8)
    sc = tf.presets.scenario(shear_rate_1_s=s, numerics=num)
    if not basset:
        sc = sc.replace(forces=sc.forces.variant("no_basset"))
    return sc


def timed(fn, repeat=1):
    best = math.inf
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def scipy_no_history(sc, rtol, atol_scale=1e-6):
    """The stiff-tether model without the Basset force as an ODE in (theta, omega) for solve_ivp, with the engine's
    own fluid force (tetherflow.engine.fluid_force) and masses: only the time stepping differs."""
    _, t_max = time_step(sc)
    m_eff = effective_mass_kg(sc)
    big_r = sc.start_distance_m
    s = sc.flow.shear_rate_1_s
    stop_y = stop_height_m(sc)
    force = fluid_force(sc)

    def fluid(th, om):
        sn, cs = math.sin(th), math.cos(th)
        fx, fy = force(big_r * cs, big_r * om * cs, -big_r * om * sn, s)
        return fx, fy, sn, cs

    def rhs(t, z):
        fx, fy, sn, cs = fluid(z[0], z[1])
        return [z[1], (fx * cs - fy * sn) / (m_eff * big_r)]

    def wall(t, z):
        return big_r * math.cos(z[0]) - stop_y

    wall.terminal = True
    sol = solve_ivp(rhs, (0, t_max), [0.0, s], method="Radau", rtol=rtol,
                    atol=[atol_scale * 1e-4, atol_scale * s], events=wall, dense_output=True)

    def tension(tq):
        """Tether tension from the dense output (no linear interpolation of sparse samples)."""
        th, om = sol.sol(np.asarray(tq, dtype=float))
        out = np.empty(th.shape)
        for i in range(th.size):
            fx, fy, sn, cs = fluid(th[i], om[i])
            out[i] = fx * sn + fy * cs + m_eff * big_r * om[i] ** 2
        return out

    return float(sol.t[-1]), tension


def error_vs_reference(t, f, ref):
    """max |T - T_ref| / max |T_ref| at the samples t (up to the reference's end); ref = (t_end, tension_fn)."""
    t_end, fn = ref
    keep = t <= t_end
    fr = fn(t[keep])
    return float(np.max(np.abs(f[keep] - fr)) / np.max(np.abs(fr)))


def versus_scipy(spt, extrapolate, ref):
    """Engine on the history-free model at spt steps per 1/S, and solve_ivp at the loosest rtol that matches its
    error against the converged reference: (engine_s, engine_err, scipy_s, rtol, scipy_err)."""
    rep = 3 if spt < 25000 else 1
    sc = scenario(spt, basset=False, extrapolate=extrapolate)  # built outside the timing (pint parsing)
    eng_s, eng = timed(lambda: tf.simulate(sc), repeat=rep)
    err = error_vs_reference(eng.t[:-1], eng.tension[:-1], ref)
    grid = np.linspace(0.0, min(eng.t[-1], ref[0]), 2000)
    sc_plain = scenario(spt, basset=False)
    for rtol in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10):
        s_s, (t_end, fn) = timed(lambda rtol=rtol: scipy_no_history(sc_plain, rtol))
        g = grid[grid <= t_end]
        e = error_vs_reference(g, fn(g), ref)
        if e <= err:
            return eng_s, err, s_s, rtol, e
    return eng_s, err, None, None, None


def peak_to_target(target=1e-6, quick=False):
    """The Table 1 case S = 1000 1/s with the Basset force (default scheme, uniform steps): the fewest steps per 1/S
    (from a doubling ladder) whose peak tension is within ``target`` relative of a converged run (10^6 steps, or
    5 10^5 with --quick; the two agree to ~1e-12), and the engine time of that run (best of 5: simulate() as a
    whole, and the compiled loop alone)."""
    def sc(spt):
        return tf.presets.scenario(shear_rate="1000 1/s", numerics=tf.Numerics(steps_per_shear_time=spt))

    ref_spt = 125000 if quick else 250000
    ref = tf.simulate(sc(ref_spt))
    t_ref = ref.info["peak"][1]
    for spt in (60, 125, 250, 500, 1000, 2000, 4000, 8000):
        s = sc(spt)
        tr = tf.simulate(s)  # untimed: this step's history kernel is built or read from the disk cache
        err = abs(tr.info["peak"][1] - t_ref) / abs(t_ref)
        if err <= target:
            best, kern = math.inf, math.inf
            for _ in range(5):
                t0 = time.perf_counter()
                tr = tf.simulate(s)
                best = min(best, time.perf_counter() - t0)
                kern = min(kern, tr.info["kernel_seconds"])
            return {"target": target, "steps_per_shear_time": spt, "steps": tr.info["steps"], "engine_s": best,
                    "kernel_s": kern, "peak_rel_error": err, "peak_n": tr.info["peak"][1],
                    "reference_peak_n": t_ref, "reference_steps": ref.info["steps"],
                    "n_exp_modes": tr.info["n_exp_modes"]}
    return {"target": target, "steps_per_shear_time": None, "steps": None, "engine_s": None, "kernel_s": None,
            "peak_rel_error": None, "reference_steps": ref.info["steps"]}


def accuracy_versus_radau(scheme=ADAPTIVE_SCHEME):
    """The adaptive engine (numerics.scheme = scheme) vs Radau at equal or better accuracy on the history-free
    Table 1 case, both against the converged reference: for each target error the cheapest of each that meets it."""
    ref = scipy_no_history(scenario(250, basset=False), 1e-13, atol_scale=1e-13)
    accuracy = []
    for target in (1e-4, 1e-6, 1e-8):
        found = None
        # (rtol bounds the local error of a step: the error of the run is ~1e2-1e3 rtol on this case with bdf2 and
        # ~1 rtol with bdf2x, so the ladder goes down to target / 1e4, within numerics.rtol >= 1e-12)
        for rtol in sorted(set(np.maximum(target * np.geomspace(10.0, 1e-4, 16), 1e-12).tolist()), reverse=True):
            num = tf.Numerics(adaptive=True, rtol=rtol, scheme=scheme)
            sc = tf.presets.scenario(shear_rate_1_s=1000.0, numerics=num, variant="no_basset")
            tf.simulate(sc)  # compiled and the step sizes warmed up outside the timing
            e_s, tr = timed(lambda sc=sc: tf.simulate(sc), repeat=3)
            e_err = error_vs_reference(tr.t[:-1], tr.tension[:-1], ref)
            if e_err <= target:
                found = (e_s, e_err, float(rtol), tr.info["steps"])
                break
        sc_plain = scenario(250, basset=False)
        s_found = None
        for rtol in (target * 10, target, target / 10, target / 100, target / 1000):
            s_s, (t_end, fn) = timed(lambda rtol=rtol, sc=sc_plain: scipy_no_history(sc, rtol, atol_scale=rtol))
            g = np.linspace(0.0, min(t_end, ref[0]), 2000)
            s_err = error_vs_reference(g, fn(g), ref)
            if s_err <= target:
                s_found = (s_s, s_err)
                break
        accuracy.append({"target": target, "scheme": scheme, "engine_s": found[0] if found else None,
                         "engine_error": found[1] if found else None,
                         "engine_rtol": found[2] if found else None, "engine_steps": found[3] if found else None,
                         "scipy_s": s_found[0] if s_found else None,
                         "scipy_error": s_found[1] if s_found else None,
                         "speedup_vs_scipy": (s_found[0] / found[0]) if (found and s_found) else None})
    return accuracy


def accuracy_only(scheme, repeat, as_json):
    """accuracy_versus_radau ``repeat`` times; per target the median speed-up, with every pass's times."""
    tf.simulate(scenario(50, basset=False))
    passes = [accuracy_versus_radau(scheme) for _ in range(repeat)]
    rows = []
    for k in range(len(passes[0])):
        ps = [p[k] for p in passes]
        ok = [p["speedup_vs_scipy"] for p in ps if p["speedup_vs_scipy"] is not None]
        rows.append({"target": ps[0]["target"], "scheme": scheme, "engine_rtol": ps[0]["engine_rtol"],
                     "engine_steps": ps[0]["engine_steps"], "engine_error": ps[0]["engine_error"],
                     "scipy_error": ps[0]["scipy_error"],
                     "engine_s": [p["engine_s"] for p in ps], "scipy_s": [p["scipy_s"] for p in ps],
                     "speedups": [p["speedup_vs_scipy"] for p in ps],
                     "median_speedup": float(np.median(ok)) if ok else None})
    if as_json:
        print(json.dumps(rows))
        return
    print(f"Adaptive engine ({scheme}) vs solve_ivp (Radau), history-free model, median of {repeat} passes")
    print(f"{'target':>8} {'steps':>7} {'engine (ms)':>11} {'error':>9} {'scipy (ms)':>10} {'speed-up':>9}")
    for a in rows:
        e_ms = np.median([x for x in a["engine_s"] if x is not None] or [np.nan]) * 1e3
        s_ms = np.median([x for x in a["scipy_s"] if x is not None] or [np.nan]) * 1e3
        sp = "-" if a["median_speedup"] is None else f"{a['median_speedup']:.1f}x"
        err = "-" if a["engine_error"] is None else f"{a['engine_error']:.2e}"
        print(f"{a['target']:>8.0e} {a['engine_steps'] or 0:>7d} {e_ms:>11.4g} {err:>9} {s_ms:>10.4g} {sp:>9}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--quick", action="store_true", help="only 10^3 and 10^4 steps")
    ap.add_argument("--max-reference-s", type=float, default=60.0, help="skip L1 runs predicted to take longer")
    ap.add_argument("--accuracy-only", action="store_true",
                    help="only the adaptive engine vs Radau (median of --repeat passes)")
    ap.add_argument("--scheme", default=ADAPTIVE_SCHEME, help="numerics.scheme of the adaptive runs")
    ap.add_argument("--repeat", type=int, default=3, help="passes of --accuracy-only")
    args = ap.parse_args(argv)
    if args.accuracy_only:
        accuracy_only(args.scheme, args.repeat, args.json)
        return

    # compile everything once, outside the timings
    for h in ("exp", "l1"):
        tf.simulate(scenario(50, h))
    tf.simulate(scenario(50, basset=False))

    sizes = (250, 2500, 25000) if args.quick else (250, 2500, 25000, 250000)  # steps per 1/S; ~4/S to the wall
    cases = []
    ref_scale = None
    for spt in sizes:
        sc_fast, sc_ref = scenario(spt, "exp"), scenario(spt, "l1")
        tf.simulate(sc_fast)  # untimed: this step size's history kernel is built (or read from the disk cache) once
        fast_s, fast = timed(lambda sc=sc_fast: tf.simulate(sc), repeat=3 if spt < 25000 else 1)
        steps = fast.info["steps"]
        predicted = None if ref_scale is None else ref_scale * steps**2
        if predicted is None or predicted <= args.max_reference_s:
            ref_s, ref = timed(lambda sc=sc_ref: tf.simulate(sc))
            ref_scale = ref_s / steps**2
            diff = float(np.max(np.abs(fast.tension - ref.tension)) / np.max(np.abs(ref.tension)))
            ref_note = ""
        else:
            ref_s, diff, ref_note = predicted, None, "extrapolated"
        # history-free model: engine (plain and Richardson-extrapolated) vs scipy at equal accuracy
        ref = scipy_no_history(scenario(spt, basset=False), 1e-13, atol_scale=1e-13)
        nb_s, err_engine, scipy_s, rtol_used, err_scipy = versus_scipy(spt, False, ref)
        rx_s, rx_err, rx_scipy_s, rx_rtol, _ = versus_scipy(spt, True, ref)
        cases.append({
            "name": f"table1 S=1000 r=1um, {spt} steps per 1/S",
            "steps": steps,
            "fast_s": fast_s,
            "reference_s": ref_s,
            "reference_note": ref_note,
            "speedup_vs_reference": ref_s / fast_s,
            "max_rel_diff": diff,
            "no_history_engine_s": nb_s,
            "scipy_s": scipy_s,
            "scipy_rtol": rtol_used,
            "no_history_engine_err": err_engine,
            "scipy_err": err_scipy,
            "speedup_vs_scipy": (scipy_s / nb_s) if scipy_s else None,
            "extrapolated_engine_s": rx_s,
            "extrapolated_engine_err": rx_err,
            "scipy_at_extrapolated_err_s": rx_scipy_s,
            "scipy_at_extrapolated_rtol": rx_rtol,
            "extrapolated_speedup_vs_scipy": (rx_scipy_s / rx_s) if rx_scipy_s else None,
            "fast_us_per_step": 1e6 * fast_s / steps,
            "us_per_step": 1e6 * fast_s / steps,
            "n_exp_modes": fast.info["n_exp_modes"],
        })

    accuracy = accuracy_versus_radau()

    # measured order of the default scheme on the settling sphere with the Basset force (closed form)
    errs, ns = [], []
    for n_per_a in (40, 80, 160, 320):
        ratio, r, eta, rho_f = 3.0, 1e-6, 1e-3, 1000.0
        a_time = 2 * r * r / (9 * eta / rho_f) * (ratio + 0.5)
        fm = tf.ForceModel(parallel=False, normal=False, lift=False, basset_wall="none", basset_integrand="body")
        num = tf.Numerics(dt_s=a_time / n_per_a, max_time_s=10.0 * a_time * (1 + 1e-9))
        sc = tf.Scenario(cell=tf.Cell(r, ratio * rho_f), flow=tf.Flow(1e-300), tether=tf.Free(0.5), forces=fm,
                         fluid=tf.Fluid(rho_f, eta), numerics=num)
        tr = tf.simulate(sc)
        v_t = 2 / 9 * (ratio - 1) * rho_f * 9.81 * r * r / eta
        tau, v = tr.t / a_time, -tr["vy"] / v_t
        errs.append(float(np.max(np.abs(v[1:] - settling_basset_velocity(tau[1:], ratio)))))
        ns.append(n_per_a)
    order = {"scheme": tf.Numerics().scheme, "case": "settling sphere with Basset, uniform steps, density ratio 3",
             "steps_per_A": ns, "errors": errs,
             "orders": [math.log2(errs[i] / errs[i + 1]) for i in range(len(errs) - 1)],
             "note": "uniform steps are capped at 1.5 by the t^(3/2) start singularity; adaptive steps give 2"}

    peak = peak_to_target(quick=args.quick)

    tables = {}
    for h in ("exp", "l1"):
        num = tf.Numerics(history=h)
        t0 = time.perf_counter()
        compute_table(1, numerics=num)
        compute_table(2, numerics=num)
        tables[h] = time.perf_counter() - t0

    if args.json:
        print(json.dumps({"cases": cases, "tables_1_and_2_s": tables, "accuracy": accuracy, "order": order,
                          "table1_basset_peak": peak}))
        return
    head = (f"{'steps':>8} {'fast (s)':>10} {'us/step':>8} {'L1 ref (s)':>11} {'speed-up':>9} {'max rel diff':>13}")
    print("Scenario: Table 1 case, r = 1 um, L = 2 um, S = 1000 1/s, zakrisson2015, stiff tether")
    print(head)
    print("-" * len(head))
    for c in cases:
        ref = f"{c['reference_s']:.4g}" + ("*" if c["reference_note"] else "")
        diff = "-" if c["max_rel_diff"] is None else f"{c['max_rel_diff']:.2e}"
        print(f"{c['steps']:>8d} {c['fast_s']:>10.4g} {c['fast_us_per_step']:>8.3f} {ref:>11} "
              f"{c['speedup_vs_reference']:>8.1f}x {diff:>13}")
    print("* extrapolated from the largest L1 run as N^2 (not run)")
    print()
    print("History-free model: engine vs scipy.integrate.solve_ivp (Radau) at equal accuracy")
    head2 = (f"{'steps':>8} {'engine (s)':>10} {'error':>9} {'scipy (s)':>10} {'rtol':>7} {'vs scipy':>9} | "
             f"{'Richardson (s)':>14} {'error':>9} {'scipy (s)':>10} {'rtol':>7} {'vs scipy':>9}")
    print(head2)
    print("-" * len(head2))

    def f(v, fmt):
        return "-" if v is None else format(v, fmt)

    for c in cases:
        print(f"{c['steps']:>8d} {c['no_history_engine_s']:>10.4g} {c['no_history_engine_err']:>9.2e} "
              f"{f(c['scipy_s'], '.4g'):>10} {f(c['scipy_rtol'], '.0e'):>7} "
              f"{f(c['speedup_vs_scipy'], '.1f') + 'x':>9} | {c['extrapolated_engine_s']:>14.4g} "
              f"{c['extrapolated_engine_err']:>9.2e} {f(c['scipy_at_extrapolated_err_s'], '.4g'):>10} "
              f"{f(c['scipy_at_extrapolated_rtol'], '.0e'):>7} {f(c['extrapolated_speedup_vs_scipy'], '.1f') + 'x':>9}")
    print("error: max |T - T_ref| / max T_ref against Radau at rtol 1e-13 (dense output); scipy runs at the "
          "loosest rtol whose error"
          " is <= the engine's ('-': none down to 1e-10). Richardson: numerics.extrapolate (runs at n and 2n).")
    print(f"Tables 1 and 2 (64 runs): exp {tables['exp']:.3f} s, l1 {tables['l1']:.3f} s")
    print()
    print(f"Adaptive engine ({ADAPTIVE_SCHEME}) vs solve_ivp (Radau), history-free model, both against the reference")
    print(f"{'target':>8} {'engine (s)':>10} {'error':>9} {'scipy (s)':>10} {'error':>9} {'vs scipy':>9}")
    for a in accuracy:
        print(f"{a['target']:>8.0e} {f(a['engine_s'], '.4g'):>10} {f(a['engine_error'], '.2e'):>9} "
              f"{f(a['scipy_s'], '.4g'):>10} {f(a['scipy_error'], '.2e'):>9} "
              f"{f(a['speedup_vs_scipy'], '.1f') + 'x':>9}")
    print()
    print(f"Table 1 case with the Basset force (S = 1000 1/s, default scheme, uniform steps), peak tension to "
          f"{peak['target']:g} relative: {peak['steps']} steps ({peak['steps_per_shear_time']} per 1/S), engine "
          f"{1e3 * peak['engine_s']:.3f} ms ({1e3 * peak['kernel_s']:.3f} ms in the loop), error "
          f"{f(peak['peak_rel_error'], '.2e')} against {peak['reference_steps']} steps")
    print()
    print(f"Order of the default scheme ({order['scheme']}) on {order['case']}: "
          + ", ".join(f"{o:.2f}" for o in order["orders"]) + f" ({order['note']})")


if __name__ == "__main__":
    main()
