"""What thermal motion changes in the many-bond engine (issue 22): the capture of a cell against shear, with and
without it. Prints the table and writes the docs figure docs/img/capture_thermal.png (docs/adhesion.md).

Capture: the cell starts above the reach of its bonds (the start gap = the linker's reach + ``offset``) and is
captured when its first bond forms within the time ``T`` (the accumulators' first-bond snapshot). The fraction of
``--seeds`` seeded runs captured, with its binomial standard error sqrt(p (1 - p) / n) (and the Wilson 68 %
interval when p is 0 or 1), per shear rate, for

- the bacterium: r = 0.7 um, 1100 kg/m^3 (as tests/test_adhesion_rolling.py), on 200 type 1 pili
  (:func:`tetherflow.adhesion.type1_pili_spec`, [synthetic] choices there), start 50 nm beyond the reach, T = 50 ms;
- the leukocyte: the peer's PSGL-1 / E-selectin cell (:func:`tetherflow.adhesion.psgl1_eselectin_scenario`,
  :func:`~tetherflow.adhesion.psgl1_eselectin_spec`, 20000 sites, continuum wall [peer]), start 40 nm (11 nm beyond
  the reach), T = 200 ms;

both with the peer's forces (drag, buoyancy; no lift, Basset or inertia: thermal motion refuses those two), with
``adhesion.brownian`` false and true; and the leukocyte's set on cells of other radii (same density, same 20000
sites, 100 1/s): where the cell's weight, not thermal motion, brings it within reach. Each point has its own seeds
(independent points), the same with and without thermal motion.

    python benchmarks/brownian_capture.py [--seeds 16] [--json out.json] [--no-figure]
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
RADII_M = (1e-6, 2e-6, 4.5e-6, 6e-6, 9e-6)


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
    return sc.replace(cell=dataclasses.replace(sc.cell, radius_m=radius_m)), spec


CELLS = {"bacterium (type 1 pili, r = 0.7 um)": (bacterium, BACTERIUM_SHEARS, "shear"),
         "leukocyte (PSGL-1 / E-selectin, r = 4.5 um)": (leukocyte, LEUKOCYTE_SHEARS, "shear"),
         "PSGL-1 / E-selectin cell, 100 1/s, radius": (leukocyte_radius, RADII_M, "radius")}


def capture(make, shear, brownian, seeds, base=0):
    """The capture fraction of one point (``shear``: the shear rate, 1/s, or the radius, m, as ``make`` takes)."""
    hits, times, cost = 0, [], 0.0
    for seed in range(base, base + seeds):
        sc, spec = make(shear, brownian)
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
            "median_first_bond_s": float(np.median(times)) if times else None, "seconds": cost}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=16)
    ap.add_argument("--json", default=None)
    ap.add_argument("--no-figure", action="store_true")
    args = ap.parse_args()
    out = {}
    print(f"{'cell':46s} {'shear/r':>9s} {'thermal':>7s} {'captured':>9s} {'fraction':>9s} {'+-':>6s} "
          f"{'median t1 ms':>12s} {'cost s':>7s}")
    for name, (make, shears, _) in CELLS.items():
        rows = []
        for i, s in enumerate(shears):
            for br in (False, True):
                r = capture(make, s, br, args.seeds, base=1000 * i)
                rows.append(r)
                mt = f"{1e3 * r['median_first_bond_s']:.1f}" if r["median_first_bond_s"] is not None else "-"
                print(f"{name:46s} {s:9g} {str(br):>7s} {r['captured']:4d}/{r['runs']:<4d} {r['fraction']:9.2f} "
                      f"{r['se']:6.2f} {mt:>12s} {r['seconds']:7.1f}", flush=True)
        out[name] = rows
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=1)
    if not args.no_figure:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), constrained_layout=True)
        for ax, (name, rows) in zip(axes, out.items(), strict=True):
            scale = 1e6 if CELLS[name][2] == "radius" else 1.0
            for br, style in ((False, "o--"), (True, "s-")):
                rr = [r for r in rows if r["brownian"] == br]
                ax.errorbar([r["value"] * scale for r in rr], [r["fraction"] for r in rr],
                            yerr=[r["se"] for r in rr], fmt=style, capsize=3,
                            label="thermal motion" if br else "deterministic")
            ax.set_xscale("log")
            ax.set_ylim(-0.05, 1.05)
            ax.set_xlabel("cell radius (um)" if scale != 1.0 else "shear rate (1/s)")
            ax.set_title(name, fontsize=9)
        axes[0].set_ylabel(f"fraction captured ({args.seeds} seeds)")
        axes[0].legend(fontsize=8)
        fig.savefig("docs/img/capture_thermal.png", dpi=120)
        print("wrote docs/img/capture_thermal.png")


if __name__ == "__main__":
    main()
