"""Running a sweep: batches on Dask (or serially in this process), each stored as it completes, then the
Dataset assembled from the store and written out."""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
import sys
import uuid
import warnings
from pathlib import Path

import numpy as np

from .._io import check_output, data_checksum, write_dir, write_netcdf
from .._util import plain as _plain
from .._version import __version__
from ..validation import ParameterError, check_int
from .plan import QUANTITIES, SweepPlan, pack_rows, plan_sweep, run_batch
from .store import DirStore, MemoryStore

#: Dask key prefix of the batch tasks.
_KEY = "tetherflow-sweep"

#: Largest default batch (points per task).
_MAX_BATCH = 256


# ---------------------------------------------------------------------------------------------------------------
# assembling the Dataset, writing the output
# ---------------------------------------------------------------------------------------------------------------


def _assemble(plan: SweepPlan, parts: list, attrs: dict):
    import xarray as xr  # (imported here: ~0.5 s)

    point = np.concatenate([p["point"] for p in parts]) if parts else np.zeros(0, dtype=np.int64)
    killed = np.concatenate([p["status"] == "killed" for p in parts]) if parts else np.zeros(0, dtype=bool)
    order = np.lexsort((killed, point))  # a point stored twice (killed, then recomputed): the computed one first
    uniq, first = np.unique(point[order], return_index=True)
    first = order[first]
    if uniq.size != plan.size or (uniq.size and (uniq[0] != 0 or uniq[-1] != plan.size - 1)):
        raise RuntimeError(f"the store holds {uniq.size} of the sweep's {plan.size} points")

    def column(name):
        arrs = [p[name] for p in parts]
        if arrs[0].ndim == 2:  # trajectories: pad every batch to the longest
            n = max(a.shape[1] for a in arrs)
            arrs = [np.pad(a, ((0, 0), (0, n - a.shape[1])), constant_values=np.nan) for a in arrs]
        col = np.concatenate(arrs)[first]
        return col.reshape(plan.shape + col.shape[1:])

    dims = plan.dims
    coords = {a.dim: (a.dim, a.coord, a.coord_attrs()) for a in plan.axes}
    data = {
        "status": (dims, column("status"), {"long_name": "ok; invalid: the run failed numerically or left a model's "
                                            "range grossly (its numbers are NaN, error says why); error: the point "
                                            "raised (final); killed: its worker died running it, repeatedly "
                                            "(recomputed on resume)"}),
        "error": (dims, column("error"), {"long_name": "the error of a point that raised ('' if it did not)"}),
    }
    for q in plan.keep:
        kind, unit, desc, _ = QUANTITIES[q]
        if kind == "T":
            data["trajectory_time"] = (dims + ("sample",), column("trajectory_time"),
                                       {"units": "s", "long_name": "time of the saved samples (NaN: padding)"})
            data["trajectory_tension"] = (dims + ("sample",), column("trajectory_tension"),
                                          {"units": "N", "long_name": "tether tension (NaN: padding)"})
            data["trajectory_length"] = (dims, column("trajectory_length"),
                                         {"long_name": "number of saved samples of the run"})
            continue
        a = {"long_name": desc}
        if unit:
            a["units"] = unit
        data[q] = (dims, column(q), a)
    status = data["status"][1]
    attrs = {**attrs, "points_failed": int(np.count_nonzero(status != "ok"))}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _check_output(output):
    """The output path of a sweep, checked before any point is computed (suffix, folder, writable)."""
    if output is None:
        return None
    out = check_output(output, (".nc", ".zarr"), "output")
    if out.suffix.lower() == ".zarr":
        try:
            import zarr  # noqa: F401  (only to say early that it is missing)
        except ImportError:
            raise ParameterError(f"output = {str(out)!r}: writing zarr needs the zarr package; use .nc") from None
    return out


def _write_output(ds, out: Path):
    """netCDF (h5netcdf) or zarr, through a temporary name renamed into place."""
    if out.suffix.lower() == ".nc":
        return write_netcdf(ds, out)
    def writer(tmp):
        enc = ds.copy()
        for name in list(enc.variables):
            if enc[name].dtype.kind == "U":
                enc[name] = enc[name].astype(object)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            enc.to_zarr(tmp, mode="w", consolidated=False)

    return write_dir(out, writer)


# ---------------------------------------------------------------------------------------------------------------
# running: serially, or on Dask
# ---------------------------------------------------------------------------------------------------------------


def _batches(points: np.ndarray, size: int) -> list:
    return [points[i: i + size] for i in range(0, points.size, size)]


def default_batch_size(n_points: int, n_workers: int) -> int:
    """About four batches per worker (load balance, little lost with a worker), at most 256 points each."""
    return max(1, min(_MAX_BATCH, math.ceil(n_points / (4 * max(1, n_workers)))))


@contextlib.contextmanager
def _interrupts():
    """Ctrl-C during a sweep: remembered even where Dask's start-up swallows the KeyboardInterrupt, so that the
    sweep stops (:func:`_check_interrupt`) and Dask's own threads are quiet while it shuts down."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    state = {"hit": False, "defer": False}
    old = signal.getsignal(signal.SIGINT)
    main_pid = os.getpid()

    def handler(signum, frame):
        # Ctrl-C reaches the whole process group, worker processes forked from here included (they inherit this
        # handler): they leave the stopping to this process, so no worker prints a KeyboardInterrupt traceback
        if os.getpid() != main_pid:
            return
        state["hit"] = True
        if not state["defer"]:  # (while the cluster starts, only remembered: see _dask_client)
            raise KeyboardInterrupt

    signal.signal(signal.SIGINT, handler)
    _INTERRUPT["state"] = state
    try:
        yield
    except KeyboardInterrupt:
        for name in ("distributed", "tornado", "asyncio"):
            logging.getLogger(name).setLevel(logging.CRITICAL)
        raise
    finally:
        signal.signal(signal.SIGINT, old)
        _INTERRUPT["state"] = None


_INTERRUPT = {"state": None}


def _check_interrupt():
    st = _INTERRUPT["state"]
    if st is not None and st["hit"]:
        raise KeyboardInterrupt


#: How long the local cluster waits for a worker that died to come back before it closes that worker's nanny for
#: good (``distributed.deploy.lost-worker-timeout``, 15 s by default), s: in effect never. The nanny restarts a
#: worker that dies (a point that kills it, the OOM killer), and on a loaded machine the new process can take longer
#: than any fixed wait to start and register; the cluster would then run on fewer workers for the rest of the sweep
#: (seen as "Only 1/2 workers arrived" on a loaded 2-core machine). Ten years.
LOST_WORKER_TIMEOUT_S = 10 * 365 * 86400.0

#: How local worker processes are started: fork on Linux (no re-import of the caller's script, so ``tf.sweep``
#: works from a plain script without ``if __name__ == "__main__"``, and workers start faster), spawn elsewhere.
_START_METHOD = "fork" if sys.platform.startswith("linux") else "spawn"


@contextlib.contextmanager
def _dask_client(client, scheduler, workers):
    """The client to use and a description of it; a cluster started here is closed on exit."""
    if client is not None:
        yield client, f"dask client of {client.scheduler.address}"
        return
    import dask
    from distributed import Client, LocalCluster  # (imported here: dask.distributed takes ~1 s)

    if scheduler is not None:
        try:
            c = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError, TypeError) as e:
            raise ParameterError(f"scheduler = {scheduler!r}: cannot connect ({e})") from None
        try:
            yield c, f"dask scheduler {scheduler}"
        finally:
            c.close()
        return
    n = workers if workers is not None else (len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
                                             else os.cpu_count() or 1)
    cluster = c = None
    try:
        st = _INTERRUPT["state"]
        if st is not None:  # a Ctrl-C while Dask starts is remembered, and acted on once it has started
            st["defer"] = True
        # for the whole life of the cluster: the timeout is read when a worker leaves (no fixed wait for its return
        # that load could exceed)
        with dask.config.set({"distributed.deploy.lost-worker-timeout": LOST_WORKER_TIMEOUT_S}):
            try:
                with dask.config.set({"distributed.worker.multiprocessing-method": _START_METHOD}):
                    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                           dashboard_address=":0", silence_logs=logging.CRITICAL)
                c = Client(cluster)
            finally:
                if st is not None:
                    st["defer"] = False
            _check_interrupt()
            yield c, f"dask local cluster ({n} worker processes)"
    except RuntimeError as e:
        if "failed to start" in str(e):
            raise ParameterError(
                f"the local Dask cluster did not start ({e}): if tf.sweep is called from a script, put the call "
                "under `if __name__ == \"__main__\":` (worker processes import the script again), or pass "
                "parallel=False to run in this process") from None
        raise
    finally:
        with contextlib.suppress(Exception):
            if c is not None:
                c.close()
            if cluster is not None:
                cluster.close()


def _n_workers(client) -> int:
    return max(1, sum(client.nthreads().values()))


def _run_dask(client, task, batches, key, on_part):
    """Submit every batch, store each as it completes; split a batch whose worker kept dying."""
    from distributed import KilledWorker, as_completed  # (imported here: ~1 s)

    pending = {}

    def submit(idx):
        f = client.submit(run_batch, task, idx, key=f"{key}-{int(idx[0]):09d}-{uuid.uuid4().hex[:8]}", pure=False)
        pending[f.key] = (f, idx)
        return f

    try:
        ac = as_completed([submit(b) for b in batches])
        for fut in ac:
            _, idx = pending.pop(fut.key)
            try:
                part = fut.result()  # a result lost with its worker since it finished is recomputed first
            except KilledWorker as exc:
                if len(idx) > 1:  # find the point that kills its worker: retry them one by one
                    for i in idx:
                        ac.add(submit(np.array([i])))
                else:
                    row = {"status": "killed", "error": f"KilledWorker: the worker died running this point, "
                           f"more than once ({exc})"}
                    on_part(pack_rows(idx, [row], task["keep"]))
            except Exception as exc:
                raise RuntimeError(f"a batch of {len(idx)} points failed outside the point loop "
                                   f"({type(exc).__name__}: {exc})") from exc
            else:
                on_part(part)
            fut.release()
    except BaseException:
        client.cancel([f for f, _ in pending.values()])
        raise


def sweep(
    base,
    axes: dict,
    keep=None,
    bond=None,
    *,
    client=None,
    scheduler: str | None = None,
    workers: int | None = None,
    parallel: bool = True,
    store=None,
    output=None,
    resume: bool = False,
    batch_size: int | None = None,
    seed: int = 0,
    n_samples: int = 1000,
    progress: bool = False,
    on_batch=None,
    max_points: int | None = None,
    max_result_bytes: int | None = None,
    adhesion=None,
    names=None,
):
    """Run a grid of scenarios and gather what is kept of each into an ``xarray.Dataset`` (see the module doc).

    Parameters
    ----------
    base : Scenario (or its ``to_dict()``) that every point starts from.
    axes : ``{name: values}``, names for people (``shear_rate``, ``radius``, ``tether_kind``: see
        :func:`~tetherflow.sweep.axis_names`; a path such as ``cell.radius_m`` works too); values a list (strings
        with units, or numbers in SI where the name ends in its SI unit) or a range dict.
    keep : names from :data:`QUANTITIES` (default :data:`DEFAULT_KEEP`, bond quantities only with a bond).
    bond : bond preset name or :class:`~tetherflow.bonds.Bond` for the survival quantities (or a ``"bond"`` axis).
    client : a ``distributed.Client`` to run on. scheduler : ``"tcp://HOST:PORT"`` of a running cluster.
    workers : worker processes of the LocalCluster started when neither is given (default: this machine's cores).
    parallel : False runs the batches in this process (no Dask).
    store : folder for the finished batches (default ``<output>.parts``, removed when the output is written; in
        memory without an output).
    output : ``.nc`` or ``.zarr`` path to write the result to (atomically).
    resume : continue the sweep in ``store``: only the points not stored are computed.
    batch_size : points per task (default :func:`default_batch_size`).
    seed : root seed of the per-point random streams. n_samples : bonds sampled per point for survival_sampled.
    progress : a tqdm bar on stderr as batches complete. on_batch : called as ``on_batch(done, total)`` after each
        batch is stored (raise from it to stop the sweep; what is stored stays).
    adhesion : an :class:`~tetherflow.adhesion.AdhesionSpec`: a sweep of many-bond runs (``adhesion.*`` axes, the
        run's summary kept; :mod:`tetherflow.sweep.adhesion`).
    names : parameter path -> the name messages give it (:func:`~tetherflow.sweep.plan.plan_sweep`; a sweep file's
        keys, from :func:`~tetherflow.sweep.load_sweep_file`).

    Returns
    -------
    xarray.Dataset with one dimension per axis, named as the axis is for people, coordinates in display units
    (``radius`` in um) with a ``units`` attribute; attributes ``points_total``, ``points_computed`` (this call),
    ``points_failed``, provenance (``tetherflow_version``, ``base_scenario_json``, ``axes_json``, ``keep``,
    ``bond_json``, ``seed``, ``spec_sha256``, ``executor``).
    """
    plan = plan_sweep(base, axes, keep, bond, seed=seed, n_samples=n_samples, max_points=max_points,
                      max_result_bytes=max_result_bytes, adhesion=adhesion, names=names)
    return run_plan(plan, client=client, scheduler=scheduler, workers=workers, parallel=parallel, store=store,
                    output=output, resume=resume, batch_size=batch_size, progress=progress, on_batch=on_batch)


def run_plan(plan: SweepPlan, *, client=None, scheduler=None, workers=None, parallel=True, store=None, output=None,
             resume=False, batch_size=None, progress=False, on_batch=None):
    """Run a planned sweep (:func:`~tetherflow.sweep.plan.plan_sweep`); the keywords as for :func:`sweep`."""
    out = _check_output(output)
    if client is not None and scheduler is not None:
        raise ParameterError("give client or scheduler, not both")
    if scheduler is not None and not isinstance(scheduler, str):
        raise ParameterError(f"scheduler = {scheduler!r} is not an address such as 'tcp://host:8786'")
    if workers is not None:
        workers = check_int("workers", workers, ge=1, le=4096)
    if batch_size is not None:
        batch_size = check_int("batch_size", batch_size, ge=1, le=10**7)
    implicit = store is None and out is not None
    if resume:
        done = _finished_output(plan, out, store)
        if done is not None:
            return done
    if store is None and out is None:
        st = MemoryStore()
    else:
        path = Path(store) if store is not None else out.with_name(out.name + ".parts")
        st = DirStore(path, plan.manifest(), resume, plan.size, plan.column_names())
    try:
        st.open()
        ds = _run_in_store(plan, st, client, scheduler, workers, parallel, batch_size, progress, on_batch)
        if out is not None:
            _write_output(ds, out)
    finally:
        st.close()
    if implicit:
        st.remove()
    return ds


def _finished_output(plan: SweepPlan, out, store):
    """With ``resume``: the result already written to ``out`` when it holds this very sweep, finished (same spec
    sha256, no killed point) and no store is left to continue; else None. Nothing is computed or rewritten then;
    the Dataset returned carries ``already_finished = 1`` and ``points_computed = 0``."""
    if out is None or not out.exists():
        return None
    st = Path(store) if store is not None else out.with_name(out.name + ".parts")
    if st.exists():
        return None  # a store to continue from (checked there, damaged or not): the ordinary resume
    from .view import open_sweep  # (imported here: view imports plotting helpers only when drawing)

    try:
        ds = open_sweep(out)
    except ParameterError:
        return None
    if ds.attrs.get("spec_sha256") != plan.sha256 or np.any(np.asarray(ds["status"].values) == "killed"):
        return None
    ds.attrs.update({"points_computed": 0, "points_from_store": int(plan.size), "already_finished": 1})
    return ds


def _run_in_store(plan, st, client, scheduler, workers, parallel, batch_size, progress, on_batch):
    done = np.unique(st.done_points())
    missing = np.setdiff1d(np.arange(plan.size, dtype=np.int64), done)
    n_before = plan.size - missing.size
    counter = {"done": n_before, "computed": 0}
    bar = None
    if progress and missing.size:
        from tqdm import tqdm  # (imported here: only sweeps draw a bar of their own)

        bar = tqdm(total=plan.size, initial=n_before, desc="sweep", unit="point", file=sys.stderr, leave=False)

    def on_part(part):
        _check_interrupt()
        st.write(part)
        n = int(part["point"].size)
        counter["done"] += n
        counter["computed"] += n
        if bar is not None:
            bar.update(n)
        if on_batch is not None:
            on_batch(counter["done"], plan.size)

    task = plan.task()
    executor = "none (every point was in the store)"
    try:
        if missing.size and (not parallel and client is None and scheduler is None):
            executor = "serial (this process)"
            for b in _batches(missing, batch_size or default_batch_size(missing.size, 1)):
                on_part(run_batch(task, b))
        elif missing.size:
            with _interrupts(), _dask_client(client, scheduler, workers) as (c, executor):
                size = batch_size or default_batch_size(missing.size, _n_workers(c))
                _run_dask(c, task, _batches(missing, size), f"{_KEY}-{plan.sha256[:10]}", on_part)
    finally:
        if bar is not None:
            bar.close()

    attrs = {
        "title": "tetherflow sweep",
        "tetherflow_version": __version__,
        "dims": json.dumps(list(plan.dims)),
        "base_scenario_json": json.dumps(_plain(plan.base.to_dict())),
        "axes_json": json.dumps({a.dim: {"parameter": a.name, **a.to_json(), "coordinate_units": a.coord_units}
                                 for a in plan.axes}),
        "keep": json.dumps(list(plan.keep)),
        "bond_json": json.dumps(None if plan.bond is None else _plain(plan.bond.to_dict())),
        "seed": plan.seed,
        "n_samples": plan.n_samples,
        "seed_rule": "numpy.random.default_rng(SeedSequence(seed, spawn_key=(flat point index, "
                     "position in (survival_sampled, rupture_time))))",
        "bond_force": "tether tension clipped at zero (tetherflow.run.bond_force)",
        "spec_sha256": plan.sha256,
        "executor": executor,
        "points_total": plan.size,
        "points_computed": counter["computed"],
        "points_from_store": n_before,
        "store_notes": json.dumps(list(st.notes)),
    }
    if plan.scales_profile:  # the shear-rate axis scaled the base's S(t) (sweep.points.point_scenario)
        attrs["shear_rate_axis"] = ("each point's flow is the base's S(t) profile scaled so that its reference "
                                    "rate (the largest rate unless the base gives one) is the shear_rate value")
    if plan.adhesion is not None:  # a many-bond sweep: its spec, and the rule of its seeds
        attrs["adhesion_json"] = json.dumps(plan.adhesion.to_dict())
        attrs["seed_rule"] = "every point runs with seed (or the adhesion.seed axis' value)"
    parts = st.read_all()
    ds = _assemble(plan, parts, attrs)
    ds.attrs["data_sha256"] = data_checksum(ds)
    return ds
