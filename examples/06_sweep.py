"""A sweep you can look at: bond survival at the wall vs shear rate, for a stiff tether and a type 1 pilus.

A FimH-mannose catch bond ([synthetic] parameters, physics.md §5) holds a cell of r = 1.5 um on a 3 um tether; the
sweep runs every (shear rate, tether) pair, keeps the survival when the cell reaches the wall, and draws one line
per tether. The axes are named for people (``shear_rate`` in 1/s, ``tether_kind``), in the call, in the file and
in the figure; ``tetherflow info sweep.nc`` and ``tetherflow plot sweep.nc`` show the same file from the shell.

Run: python examples/06_sweep.py   (writes sweep.nc and sweep_survival.png in the current folder; ~20 s with the
first compilation)
"""

import tetherflow as tf
from tetherflow.sweep import plot_sweep

base = tf.presets.scenario("zakrisson2015", radius="1.5 um", length="3 um", shear_rate="1000 1/s")
ds = tf.sweep(
    base,
    {"shear_rate": {"start": "500 1/s", "stop": "6000 1/s", "num": 12}, "tether_kind": ["stiff", "helix"]},
    keep=("survival_at_wall", "peak_tension", "stop_reason"),
    bond="fimh_mannose",
    output="sweep.nc",
    parallel=False,  # 24 short runs: in this process; leave it out to run on a Dask cluster of this machine's cores
)

surv = ds["survival_at_wall"]
print(f"{'S (1/s)':>8} {'stiff':>8} {'pilus':>8}   survival at the wall, {ds.attrs['points_failed']} failed points")
for s in ds["shear_rate"].values:
    print(f"{s:8.0f} {surv.sel(shear_rate=s, tether_kind='stiff').item():8.3f} "
          f"{surv.sel(shear_rate=s, tether_kind='helix').item():8.3f}")
print("wrote sweep.nc")

plot_sweep(ds, "sweep_survival.png", x="shear_rate", color="tether_kind", source="examples/06_sweep.py")
print("wrote sweep_survival.png")
