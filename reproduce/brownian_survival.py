"""Figure of docs/physics.md §11: the single-tether survival at low shear with and without thermal motion.

A bacterium (r = 0.5 um, and r = 1.5 um for comparison) on a type 1 pilus (the helix tether, L = 1 um; at these
forces it does not uncoil and holds like a rod) under a constant shear rate S from 0.1 to 100 1/s, with a catch bond
(fimh_mannose [synthetic]) and a slip bond (papg_galabiose [recalled]) at the anchor. Overdamped model (the Basset
force and inertia off, ``numerics.scheme = "euler"``, the zakrisson2015 wall corrections and lift) in both cases, so
that thermal motion (``forces.brownian``, 310 K, Ito drift) is the only difference; 16 seeds per point with it
(mean and standard error). The survival is the bond's at the end of the run (the cell at the wall, 1.2 r). The step
is the shear step 1/(400 S) or the one whose rms thermal move is 2 % of R0, whichever is shorter.

    PYTHONPATH=src python3 reproduce/brownian_survival.py      # writes docs/img/brownian_survival.png (+ .json)
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from tetherflow.bonds import bond_preset
from tetherflow.engine import simulate
from tetherflow.scenario import Cell, Flow, ForceModel, Numerics, Scenario
from tetherflow.tethers import HelixPilus

OUT = Path(__file__).resolve().parents[1] / "docs" / "img" / "brownian_survival.png"
SHEARS = np.geomspace(0.1, 100.0, 10)
RADII_M = (0.5e-6, 1.5e-6)
BONDS = ("fimh_mannose", "papg_galabiose")
SEEDS = range(16)


def scenario(radius_m, shear, brownian, seed):
    teth = HelixPilus(length_m=1e-6)
    sc0 = Scenario(cell=Cell(radius_m=radius_m), flow=Flow(shear_rate_1_s=shear), tether=teth)
    r0 = sc0.start_distance_m
    kbt = sc0.fluid.kbt_j
    d = kbt / (6 * math.pi * sc0.fluid.viscosity_pa_s * radius_m)
    dt = min(1.0 / (400 * shear), (0.02 * r0) ** 2 / (4 * d))
    fm = ForceModel(basset=False, inertia=False, added_mass=False, brownian=brownian)
    return sc0.replace(forces=fm, numerics=Numerics(scheme="euler", dt_s=dt, max_shear_times=60.0, seed=seed))


def survival(radius_m, shear, bond, brownian, seed=0):
    tr = simulate(scenario(radius_m, shear, brownian, seed), bond_preset(bond))
    if tr.status != "ok":
        return math.nan, math.nan
    return float(tr.data["survival"][-1]), float(tr.end_time)


def main():
    rows = []
    for a in RADII_M:
        for bond in BONDS:
            for s in SHEARS:
                det, t_det = survival(a, s, bond, False)
                th = np.array([survival(a, s, bond, True, seed) for seed in SEEDS])
                rows.append({"radius_um": a * 1e6, "bond": bond, "shear_1_s": float(s), "survival_no_thermal": det,
                             "time_to_wall_no_thermal_s": t_det,
                             "survival_thermal_mean": float(np.nanmean(th[:, 0])),
                             "survival_thermal_se": float(np.nanstd(th[:, 0], ddof=1) / math.sqrt(len(SEEDS))),
                             "time_to_wall_thermal_mean_s": float(np.nanmean(th[:, 1]))})
                r = rows[-1]
                print(f"r = {a * 1e6:.1f} um  {bond:<15} S = {s:8.3g} 1/s  survival {det:.4f} (no thermal)  "
                      f"{r['survival_thermal_mean']:.4f} +- {r['survival_thermal_se']:.4f} (thermal)  time to wall "
                      f"{t_det:.3g} s / {r['time_to_wall_thermal_mean_s']:.3g} s", flush=True)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, bond in zip(axes, BONDS, strict=True):
        slip = bond == "papg_galabiose"  # (its survival is close to 1: drawn as the probability it broke, log)
        for a, color in zip(RADII_M, ("C0", "C3"), strict=True):
            sel = [r for r in rows if r["bond"] == bond and r["radius_um"] == a * 1e6]
            s = [r["shear_1_s"] for r in sel]
            det = np.array([r["survival_no_thermal"] for r in sel])
            th = np.array([r["survival_thermal_mean"] for r in sel])
            se = [r["survival_thermal_se"] for r in sel]
            ax.plot(s, 1 - det if slip else det, "--", color=color, label=f"r = {a * 1e6:g} um, no thermal motion")
            ax.errorbar(s, 1 - th if slip else th, yerr=se, fmt="o-", color=color, ms=4, capsize=2,
                        label=f"r = {a * 1e6:g} um, thermal motion (16 seeds)")
        ax.set_xscale("log")
        if slip:
            ax.set_yscale("log")
        ax.set_xlabel("shear rate S (1/s)")
        ax.set_ylabel("bond broken before the cell reaches the wall" if slip else
                      "bond survival when the cell reaches the wall")
        ax.set_title(f"{bond} ({'slip' if slip else 'catch'} bond)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Type 1 pilus, L = 1 um, overdamped model, 310 K", fontsize=10)
    fig.tight_layout()
    OUT.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT, dpi=110)
    OUT.with_suffix(".json").write_text(json.dumps(rows, indent=1) + "\n")
    print(f"wrote {OUT}", file=sys.stderr)


if __name__ == "__main__":
    main()
