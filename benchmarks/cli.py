"""Benchmark: what a user feels at the command line, as ratios to ``python -c "import numpy"`` (issue 21).

Times whole processes, each command paired with the reference ``python -c "import numpy"`` run right before it
(A B A B ...), and prints per command the median of the pairwise ratios of wall time (and of CPU time, steadier on
a shared machine), with the medians of the commands' own times:

    --version                 tetherflow --version
    run <template>            tetherflow run of the `tetherflow init` template (a stiff tether, constant flow)
    run <helix template>      tetherflow run of the `tetherflow init --tether helix` template (a type 1 pilus)
    info                      tetherflow info of that run's file
    plot                      tetherflow plot of that run's file (PNG)
    table 1                   tetherflow table 1
    many-bond run (1st, 2nd)  tetherflow run of the `tetherflow init --adhesion` example, twice in a row

With a warm cache (the compiled kernels and pint's unit cache are there: one unpaired run of each command first),
and with ``--fresh`` also with a fresh cache: every timed command then starts with an empty cache folder
(NUMBA_CACHE_DIR and XDG_CACHE_HOME point to a new empty folder; the 2nd many-bond run reuses the folder its 1st
run just filled), as after an install: the rows then give the first run's wall and CPU seconds (the compile
and the run; the CPU of the process and its children). A fresh run compiles the stepping loop of its case only
(engine.loop's specialisations), 5-15 s of CPU on this machine, so ``--fresh`` takes minutes.

    python benchmarks/cli.py [-n 5] [--fresh] [--fresh-n 1] [--only version run helix info] [--json]

Targets (issue 21): --version <= 1.5x, warm run <= 5x, info <= 4x; the first table 1 with a fresh cache <= 10 s.
The commands run the ``tetherflow`` script beside this interpreter (the ``PYTHONPATH`` given is passed on, so
``PYTHONPATH=$PWD/src python benchmarks/cli.py`` times a working copy).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGETS = {"--version": 1.5, "run <template>": 5.0, "info": 4.0}
#: Targets of a fresh cache, seconds of wall time on 2 cores (issue 21).
FRESH_TARGETS = {"table 1": 10.0}


def _script() -> str:
    here = Path(sys.executable).with_name("tetherflow")
    found = str(here) if here.is_file() else shutil.which("tetherflow")
    if not found:
        sys.exit("no tetherflow script found (pip install -e . first)")
    return found


def _timed(cmd, cwd, env) -> tuple[float, float]:
    """(wall s, CPU s) of one process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode not in (0,):
        sys.exit(f"{' '.join(map(str, cmd))} exited {r.returncode}: {r.stderr.strip()[-500:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def _commands(tf: str) -> dict:
    """name -> list of argument lists run in turn (the 2nd many-bond run is timed after an untimed 1st)."""
    return {
        "--version": [[tf, "--version"]],
        "run <template>": [[tf, "run", "t.toml", "-o", "t.nc"]],
        "run <helix template>": [[tf, "run", "h.toml", "-o", "h.nc"]],
        "info": [[tf, "info", "t.nc"]],
        "plot": [[tf, "plot", "t.nc", "-o", "t.png"]],
        "table 1": [[tf, "table", "1"]],
        "many-bond run (1st)": [[tf, "run", "rolling.toml", "-o", "rolling.nc"]],
        "many-bond run (2nd)": [[tf, "run", "rolling.toml", "-o", "rolling.nc"]],
    }


def measure(names, n: int, fresh: bool, work: Path, base_env: dict) -> dict:
    tf = _script()
    ref = [sys.executable, "-c", "import numpy"]
    rows = {}
    for name in names:
        cmd = _commands(tf)[name][0]
        walls, cpus, ratios, cpu_ratios = [], [], [], []
        if not fresh:  # warm: one unpaired run fills the caches
            _timed(cmd, work, base_env)
        for _ in range(n):
            env = dict(base_env)
            tmp = None
            if fresh:
                tmp = tempfile.mkdtemp(prefix="tetherflow-bench-cache-")
                env["NUMBA_CACHE_DIR"] = tmp
                env["XDG_CACHE_HOME"] = tmp
                if name == "many-bond run (2nd)":  # the 1st run fills the fresh folder, untimed
                    _timed(cmd, work, env)
            rw, rc = _timed(ref, work, env)
            w, c = _timed(cmd, work, env)
            walls.append(w)
            cpus.append(c)
            ratios.append(w / rw)
            cpu_ratios.append(c / max(rc, 1e-3))
            if tmp is not None:
                shutil.rmtree(tmp, ignore_errors=True)
        rows[name] = {"wall_s": statistics.median(walls), "cpu_s": statistics.median(cpus),
                      "ratio": statistics.median(ratios), "ratio_min": min(ratios), "ratio_max": max(ratios),
                      "cpu_ratio": statistics.median(cpu_ratios), "n": n}
    return rows


def prepare(work: Path, env: dict):
    tf = _script()
    for args in (["init", "t.toml"], ["init", "--tether", "helix", "h.toml"], ["init", "--adhesion", "rolling.toml"],
                 ["run", "t.toml", "-o", "t.nc"]):
        r = subprocess.run([tf, *args, "--force"] if args[0] == "init" else [tf, *args], cwd=work, env=env,
                           capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"tetherflow {' '.join(args)} failed: {r.stderr.strip()[-500:]}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-n", type=int, default=5, help="paired runs per command, warm cache (default 5)")
    ap.add_argument("--fresh", action="store_true", help="also time with a fresh cache (minutes)")
    ap.add_argument("--fresh-n", type=int, default=1, help="paired runs per command, fresh cache (default 1)")
    ap.add_argument("--only", nargs="+", choices=["version", "run", "helix", "info", "plot", "table", "many-bond"],
                    help="only these commands")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    args = ap.parse_args()
    names = list(_commands("tetherflow"))
    if args.only:
        key = {"version": "--version", "run": "run <template>", "helix": "run <helix template>", "info": "info",
               "plot": "plot", "table": "table 1"}
        names = [n for n in names if any((key.get(o) == n) or (o == "many-bond" and n.startswith("many-bond"))
                                         for o in args.only)]
    env = dict(os.environ)
    env.pop("TETHERFLOW_COMPILE_NOTE", None)
    with tempfile.TemporaryDirectory(prefix="tetherflow-bench-") as tmp:
        work = Path(tmp)
        prepare(work, env)
        out = {"warm": measure(names, args.n, False, work, env)}
        if args.fresh:
            out["fresh"] = measure(names, args.fresh_n, True, work, env)
    if args.json:
        print(json.dumps(out))
        return
    print(f"tetherflow commands as ratios to `python -c \"import numpy\"` (paired runs A B A B, median of the ratios; "
          f"{_script()})")
    head = f"{'command':<22} {'warm x numpy':>13} {'(min-max)':>12} {'cpu x':>7} {'wall s':>7} {'cpu s':>6}"
    if args.fresh:
        head += f"   {'fresh x numpy':>13} {'cpu x':>7} {'wall s':>7} {'cpu s':>7}"
    print(head + f"   {'target':>6}")
    for name in names:
        w = out["warm"][name]
        line = (f"{name:<22} {w['ratio']:13.2f} {w['ratio_min']:5.2f}-{w['ratio_max']:<6.2f} {w['cpu_ratio']:7.2f} "
                f"{w['wall_s']:7.2f} {w['cpu_s']:6.2f}")
        if args.fresh:
            f = out["fresh"][name]
            line += f"   {f['ratio']:13.2f} {f['cpu_ratio']:7.2f} {f['wall_s']:7.1f} {f['cpu_s']:7.1f}"
        target = TARGETS.get(name)
        fresh_target = FRESH_TARGETS.get(name) if args.fresh else None
        mark = (f"<= {target:g}x" if target else "") + (f" fresh <= {fresh_target:g} s" if fresh_target else "")
        print(line + (f"   {mark:>6}" if mark else ""))
    print(f"(warm: {args.n} pairs per command after one unpaired run; fresh: {args.fresh_n} pair(s), each with an "
          "empty cache folder)" if args.fresh else f"(warm: {args.n} pairs per command after one unpaired run)")


if __name__ == "__main__":
    main()
