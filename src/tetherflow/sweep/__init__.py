"""Parameter sweeps: a grid of scenarios run on Dask, batch by batch into a resumable store.

- :mod:`.axes`: which parameter an axis name means and its values;
- :mod:`.plan`: the validated plan, and what a worker runs (one point, one batch);
- :mod:`.store`: where finished batches go (a spec hash and batch files);
- :mod:`.driver`: Dask, the store, assembling the Dataset, writing it;
- :mod:`.file`: sweep TOML files;
- :mod:`.adhesion`: sweeps of many-bond runs (a base with ``[adhesion]``: ``adhesion.*`` axes, the run's summary
  per point, the state diagram; docs/adhesion.md).

The user guide is ``docs/sweeps.md``.
"""

from .axes import Axis, axis_names
from .driver import default_batch_size, run_plan, sweep
from .file import SWEEP_FILE_KEYS, load_sweep_file
from .plan import DEFAULT_KEEP, QUANTITIES, STOCHASTIC, SweepPlan, pack_rows, plan_sweep, point_scenario, run_batch

__all__ = [
    "DEFAULT_KEEP",
    "QUANTITIES",
    "STOCHASTIC",
    "SWEEP_FILE_KEYS",
    "Axis",
    "SweepPlan",
    "axis_names",
    "default_batch_size",
    "load_sweep_file",
    "pack_rows",
    "plan_sweep",
    "point_scenario",
    "run_batch",
    "run_plan",
    "sweep",
]
