"""Benchmark: the cost per step that thermal motion adds to the many-bond engine (issue 22; adhesion.thermal).

Cost per step = the loop's own time (``info["kernel_seconds"]``, the compiled loop only) over its steps
(``info["steps"]``), measured for each case with ``adhesion.brownian`` off (A) and on (B), paired A B A B ...
``--repeats`` times (the machine's load drifts: each pair is measured side by side), and the median of the pairs'
ratios B/A printed with its range. Cases:

- bare: a sphere without receptors 100 nm above the wall under gravity (uniform step 1e-5 s, 0.2 s): the thermal
  part alone (the resistance at q_n, the Cholesky factor, the drift, three normals) against the cheapest step;
- leukocyte: extrv's PSGL-1 / E-selectin cell (20000 sites) at 100 1/s from a gap of 27.1 nm (the linker's
  rest length: bonds form at once, and break; adaptive steps, 50 ms): a step with bonds, formation windows and
  Newton iterations.

A first untimed run of each compiles the kernels.

    python benchmarks/brownian_adhesion.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics

from tetherflow import adhesion as ad
from tetherflow.adhesion.presets import bare_sphere_case


def bare(brownian):
    case = bare_sphere_case(radius_m=1e-6, gap_m=100e-9, shear_rate_1_s=1.0, gravity_m_s2=9.81, duration_s=0.2,
                            step_s=1e-5, density_kg_m3=2000.0)
    spec = case.adhesion.replace(brownian=brownian, repulsion=ad.Repulsion("hammer_apte", 4.28e-20, 1e8))
    return case.scenario, spec


def leukocyte(brownian):
    sc = ad.psgl1_eselectin_scenario("100 1/s")
    spec = ad.psgl1_eselectin_spec(duration_s=0.05)
    return sc, spec.replace(brownian=brownian, start=dataclasses.replace(spec.start, gap_m=27.1e-9))


CASES = {"bare sphere, uniform step": bare, "leukocyte, 20000 sites, 100 1/s": leukocyte}


def per_step(make, brownian, seed=1):
    sc, spec = make(brownian)
    res = ad.simulate_adhesion(sc, spec, seed=seed)
    assert res.is_valid, res.invalid
    return res.info["kernel_seconds"] / res.info["steps"], res.info["steps"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    print(f"{'case':34s} {'off us/step':>11s} {'on us/step':>10s} {'steps off':>9s} {'steps on':>8s} "
          f"{'ratio (median)':>14s} {'range':>13s}")
    for name, make in CASES.items():
        per_step(make, False)
        per_step(make, True)  # compile both
        a, b, ratios = [], [], []
        for _ in range(args.repeats):
            ca, na = per_step(make, False)
            cb, nb = per_step(make, True)
            a.append(ca)
            b.append(cb)
            ratios.append(cb / ca)
        print(f"{name:34s} {1e6 * statistics.median(a):11.2f} {1e6 * statistics.median(b):10.2f} {na:9d} {nb:8d} "
              f"{statistics.median(ratios):14.2f} {min(ratios):6.2f}-{max(ratios):<6.2f}", flush=True)


if __name__ == "__main__":
    main()
