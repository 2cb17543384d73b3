"""What thermal motion changes in the many-bond engine (issue 22): the capture of a cell against shear, with and
without it. Prints the table and writes the docs figure docs/img/capture_thermal.png (docs/adhesion.md).

Capture: the cell starts above the reach of its bonds (the start gap = the linker's reach + ``offset``) and is
captured when its first bond forms within the time ``T`` (the accumulators' first-bond snapshot). The fraction of
``--seeds`` seeded runs captured, with its binomial standard error sqrt(p (1 - p) / n) (and the Wilson 68 %
interval when p is 0 or 1), per shear rate, for

- the bacterium: r = 0.7 um, 1100 kg/m^3 (as tests/test_adhesion_rolling.py), on 200 type 1 pili
  (:func:`tetherflow.adhesion.type1_pili_spec`, [synthetic] choices there), start 50 nm beyond the reach, T = 50 ms;
- the leukocyte: extrv's PSGL-1 / E-selectin cell (:func:`tetherflow.adhesion.psgl1_eselectin_scenario`,
  :func:`~tetherflow.adhesion.psgl1_eselectin_spec`, 20000 sites, continuum wall [peer]), start 40 nm (11 nm beyond
  the reach), T = 200 ms;

both with extrv's forces (drag, buoyancy; no lift, Basset or inertia: thermal motion refuses those two), with
``adhesion.brownian`` false and true (the bacterium ``--seeds`` runs a point, the cheaper leukocyte 4x as many);
and the leukocyte's set on cells of other radii (same density, same 20000 sites, 100 1/s, T = 1 s): the median
time to the first bond (runs not captured by T count as later than T; quartiles as error bars), where the cell's
weight, not thermal motion, brings it within reach. Each point has its own seeds (independent points), the same
with and without thermal motion.

    python benchmarks/brownian_capture.py [--seeds 16] [--json out.json] [--no-figure] [--replot out.json]

(``--replot`` draws the figure again from a table written by ``--json``, without the runs.)
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time

import numpy as np

from tetherflow import adhesion as ad
from tetherflow.adhesion.engine import linker_numbers
from tetherflow.scenario import Cell, Flow, Scenario
from tetherflow.tethers import Stiff

BACTERIUM_SHEARS = (1.0, 10.0, 100.0, 1000.0)
LEUKOCYTE_SHEARS = (10.0, 100.0, 1000.0)
RADII_M = (1e-6, 2e-6, 4.5e-6, 9e-6, 18e-6)


def bacterium(shear, brownian):
    sc = Scenario(cell=Cell(radius_m=0.7e-6, density_kg_m3=1100.0), flow=Flow(shear_rate_1_s=shear),
                  tether=Stiff(2e-6), forces=ad.presets.PEER_FORCES)
    spec = ad.type1_pili_spec(duration_s=0.05, n_pili=200)
    gap = linker_numbers(spec)["reach"] + 50e-9
    return sc, spec.replace(brownian=brownian, start=dataclasses.replace(spec.start, gap_m=gap))


def leukocyte(shear, brownian):
    sc = ad.psgl1_eselectin_scenario(f"{shear} 1/s")
    spec = ad.psgl1_eselectin_spec(duration_s=0.2)
    return sc, spec.replace(brownian=brownian, start=dataclasses.replace(spec.start, gap_m=40e-9))


def leukocyte_radius(radius_m, brownian):
    sc, spec = leukocyte(100.0, brownian)
    spec = spec.replace(numerics=dataclasses.replace(spec.numerics, duration_s=1.0))
    return sc.replace(cell=dataclasses.replace(sc.cell, radius_m=radius_m)), spec


CELLS = {"bacterium (type 1 pili, r = 0.7 um)": (bacterium, BACTERIUM_SHEARS, "shear", 1),
         "leukocyte (PSGL-1 / E-selectin, r = 4.5 um)": (leukocyte, LEUKOCYTE_SHEARS, "shear", 4),
         "PSGL-1 / E-selectin cell, 100 1/s, radius": (leukocyte_radius, RADII_M, "radius", 1)}


def capture(make, shear, brownian, seeds, base=0):
    """The capture fraction of one point (``shear``: the shear rate, 1/s, or the radius, m, as ``make`` takes)."""
    hits, times, cost = 0, [], 0.0
    for seed in range(base, base + seeds):
        sc, spec = make(shear, brownian)
        horizon = spec.numerics.duration_s
        t0 = time.perf_counter()
        res = ad.simulate_adhesion(sc, spec, seed=seed)
        cost += time.perf_counter() - t0
        if not res.is_valid:
            raise RuntimeError(f"invalid run (shear {shear}, brownian {brownian}, seed {seed}): {res.invalid}")
        first = res.info["accumulators"]["first_bond"]
        if first["taken"]:
            hits += 1
            times.append(first["t"])
    p = hits / seeds
    se = math.sqrt(p * (1 - p) / seeds)
    if hits in (0, seeds):  # Wilson 68 % half-width at p = 0 or 1
        z = 1.0
        se = (z * z / (2 * seeds) + z * math.sqrt(z * z / (4 * seeds * seeds))) / (1 + z * z / seeds)
    return {"value": shear, "brownian": brownian, "captured": hits, "runs": seeds, "fraction": p, "se": se,
            "median_first_bond_s": float(np.median(times)) if times else None, "seconds": cost,
            "first_bond_quartiles_s": quartiles(times, seeds - hits) if hits else None, "horizon_s": horizon}


def quartiles(times, censored):
    """The quartiles of the first-bond times (numpy's linear quantiles), the runs not captured counted as later than
    any (inf): a quartile that falls among them is inf, one between the last time and them NaN (not drawn)."""
    x = np.concatenate([np.asarray(times, dtype=float), np.full(censored, np.inf)])
    with np.errstate(invalid="ignore"):
        return [float(np.quantile(x, q)) for q in (0.25, 0.5, 0.75)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=16)
    ap.add_argument("--json", default=None)
    ap.add_argument("--no-figure", action="store_true")
    ap.add_argument("--replot", default=None)
    args = ap.parse_args()
    if args.replot:
        with open(args.replot, encoding="utf-8") as f:
            figure(json.load(f))
        return
    out = {}
    print(f"{'cell':46s} {'shear/r':>9s} {'thermal':>7s} {'captured':>9s} {'fraction':>9s} {'+-':>6s} "
          f"{'median t1 ms':>12s} {'cost s':>7s}")
    for name, (make, shears, _, more) in CELLS.items():
        rows = []
        for i, s in enumerate(shears):
            for br in (False, True):
                r = capture(make, s, br, more * args.seeds, base=1000 * i)
                rows.append(r)
                mt = f"{1e3 * r['median_first_bond_s']:.1f}" if r["median_first_bond_s"] is not None else "-"
                print(f"{name:46s} {s:9g} {str(br):>7s} {r['captured']:4d}/{r['runs']:<4d} {r['fraction']:9.2f} "
                      f"{r['se']:6.2f} {mt:>12s} {r['seconds']:7.1f}", flush=True)
        out[name] = rows
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=1)
    if not args.no_figure:
        figure(out)


def figure(out):
    """The docs figure (docs/img/capture_thermal.png) from the table of :func:`main`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), constrained_layout=True)
    for ax, (name, rows) in zip(axes, out.items(), strict=True):
        radius = CELLS[name][2] == "radius"
        for br, style in ((False, "o--"), (True, "s-")):
            rr = [r for r in rows if r["brownian"] == br]
            label = "thermal motion" if br else "deterministic"
            if radius:  # the median time to the first bond, quartiles as error bars (censored at T: > T)
                rr = [r for r in rr if r["first_bond_quartiles_s"]
                      and math.isfinite(r["first_bond_quartiles_s"][1])]
                q = np.array([r["first_bond_quartiles_s"] for r in rr])
                q = np.where(np.isfinite(q), q, rr[0]["horizon_s"] if rr else 1.0)
                ax.errorbar([1e6 * r["value"] for r in rr], q[:, 1], yerr=[q[:, 1] - q[:, 0], q[:, 2] - q[:, 1]],
                            fmt=style, capsize=3, label=label)
            else:
                ax.errorbar([r["value"] for r in rr], [r["fraction"] for r in rr], yerr=[r["se"] for r in rr],
                            fmt=style, capsize=3, label=label)
        ax.set_xscale("log")
        if radius:
            ax.set_xlabel("cell radius (um)")
            ax.set_ylabel("median time to the first bond (s)")
        else:
            ax.set_ylim(-0.05, 1.05)
            ax.set_xlabel("shear rate (1/s)")
            ax.set_ylabel(f"fraction captured within {1e3 * rows[0]['horizon_s']:g} ms ({rows[0]['runs']} seeds)")
        ax.set_title(name, fontsize=9)
        if radius:
            none = [f"{1e6 * r['value']:g}" for r in rows if not r["brownian"] and r["captured"] == 0]
            if none:
                ax.text(0.03, 0.03, f"deterministic: no capture within {rows[0]['horizon_s']:g} s at r = "
                        f"{', '.join(none)} um", transform=ax.transAxes, fontsize=7)
    axes[0].legend(fontsize=8)
    fig.savefig("docs/img/capture_thermal.png", dpi=120)
    print("wrote docs/img/capture_thermal.png")


if __name__ == "__main__":
    main()
