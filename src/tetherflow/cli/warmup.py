"""``tetherflow warmup``: compile every numba kernel for this machine once, ahead of the first real run (a lab
machine, a container image), by running a tiny case of each kind; prints what it compiled and how long it took.

The stepping loop is compiled per specialisation (:mod:`tetherflow.engine.loop`: a run compiles only its own), so
the last group, ``loops``, runs a tiny case of every specialisation the other cases have not compiled."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import typer

from ._app import app
from ._common import command


def _single_tether_cases():
    """(label, thunk) of single-tether runs: every ``tetherflow init`` template (tether kind x flow profile), the
    l1 history quadrature and every bond preset on the default template."""
    from ..bonds import BOND_PRESETS
    from ..run import run_file
    from ..scenario_file import EXAMPLE_FLOWS, EXAMPLE_TETHERS, example_text, loads

    def run(text):
        return lambda: run_file(loads(text))

    cases = [(f"run: {tether} tether, {flow} flow", run(example_text(flow=flow, tether=tether)))
             for tether in EXAMPLE_TETHERS for flow in EXAMPLE_FLOWS]
    cases.append(("run: Basset history by the l1 quadrature",
                  run(example_text().replace('history = "exp"', 'history = "l1"'))))
    cases += [(f"run: bond preset {name}", run(example_text(bond=name))) for name in BOND_PRESETS]
    return cases


def _table_case():
    from ..reproduce.tables import compute_table

    return [("table 1 (the paper's force contributions)", lambda: compute_table(1, "zakrisson2015", progress=False))]


def _adhesion_case():
    from ..adhesion.file import example_text
    from ..run import run_file  # noqa: F401  (the same modules tetherflow run imports)
    from ..scenario_file import loads

    def run():
        from ..adhesion import simulate_adhesion

        spec = loads(example_text("warmup.toml"))
        return simulate_adhesion(spec.scenario, spec.adhesion, 0)

    return [("many-bond run (the tetherflow init --adhesion example)", run)]


def _fit_case():
    def run():
        from ..bonds import bond_preset
        from ..inference import fit
        from ..inference.synthetic import sample_lifetimes

        data = sample_lifetimes(bond_preset("fimh_mannose"), [5e-12, 2e-11, 5e-11], 30, seed=0)
        return fit(data, "bell", compare=("catch_slip",), n_boot=2, profiles=False)

    return [("fit: lifetimes, Bell and catch-slip", run)]


#: The bond presets the loop cases carry: a rate law (the hazard) and a Markov model (the matrix exponential).
_LOOP_BONDS = {"rate law": "papg_galabiose", "Markov": "fimh_mannose"}


def _loop_key_cases():
    """(key, label, scenario, bond) of a tiny run (a tenth of a natural time unit) for every loop specialisation
    (:data:`tetherflow.engine.loop.SPECIALISATIONS`: tether kind x bond kind x history mode x step control)."""
    from dataclasses import replace

    from ..bonds import bond_preset
    from ..engine import loop as L
    from ..scenario_file import EXAMPLE_TETHERS, example_text, loads
    from ..tethers import REGISTRY

    kinds = {REGISTRY[name].CODE: name for name in EXAMPLE_TETHERS}
    bonds = {L.BOND_NONE: None, L.BOND_RATE_LAW: "rate law", L.BOND_MARKOV: "Markov"}
    history = {L.HISTORY_EXP1: ("exp", "euler"), L.HISTORY_EXP2: ("exp", "bdf2"), L.HISTORY_EXACT: ("l1", "bdf2")}
    for key in L.SPECIALISATIONS:
        kind, bond, hist, adaptive = key
        sc = loads(example_text(tether=kinds[kind], bond=None)).scenario
        method, scheme = history[hist]
        sc = sc.replace(numerics=replace(sc.numerics, history=method, scheme=scheme, adaptive=adaptive,
                                         max_shear_times=0.1))
        b = bond_preset(_LOOP_BONDS[bonds[bond]]) if bonds[bond] else None
        label = (f"loop: {kinds[kind]} tether, {bonds[bond] or 'no'} bond, {method} history ({scheme}), "
                 f"{'adaptive' if adaptive else 'uniform'} steps")
        yield key, label, sc, b


def _loop_cases():
    """(label, thunk) of every loop specialisation the cases before have not compiled (or loaded) in this process,
    each a tiny run of its kind (:func:`_loop_key_cases`)."""
    from ..engine import simulate
    from ..engine.driver import specialisation_of
    from ..engine.loop import loop_for

    def run(key, sc, bond):
        def thunk():
            if specialisation_of(sc, bond) != key:  # pragma: no cover - a case that misses its specialisation
                raise RuntimeError(f"warm-up case {key} runs the loop {specialisation_of(sc, bond)}")
            return simulate(sc, bond)

        return thunk

    return [(label, run(key, sc, bond)) for key, label, sc, bond in _loop_key_cases()
            if not loop_for(*key).signatures]


#: Groups of warm-up cases, in the order they run (``loops`` last: it compiles what the others left).
CASES = {"run": _single_tether_cases, "table": _table_case, "adhesion": _adhesion_case, "fit": _fit_case,
         "loops": _loop_cases}


def loops_ready() -> tuple[int, int]:
    """(compiled or loaded in this process, all): the loop specialisations (engine.loop.SPECIALISATIONS)."""
    from ..engine.loop import SPECIALISATIONS, loop_for

    return sum(1 for key in SPECIALISATIONS if loop_for(*key).signatures), len(SPECIALISATIONS)


def warm_up(only=None, echo=print) -> list[dict]:
    """Run every case of :data:`CASES` (or the groups ``only``), compiling what the numba cache lacks; ``echo``
    gets one line per case. Returns one record per case: label, kernels compiled, seconds."""
    from .. import _jit

    rows = []
    with tempfile.TemporaryDirectory(prefix="tetherflow-warmup-") as tmp:
        here = Path.cwd()
        import os

        os.chdir(tmp)  # (a case that writes a file writes it here, never beside the user's files)
        try:
            for group, make in CASES.items():
                if only and group not in only:
                    continue
                for label, thunk in make():
                    n0, t0 = _jit.compiled_count(), time.perf_counter()
                    thunk()
                    row = {"case": label, "compiled": _jit.compiled_count() - n0,
                           "seconds": time.perf_counter() - t0}
                    rows.append(row)
                    echo(f"{row['seconds']:7.1f} s  {row['compiled']:4d} compiled  {label}")
        finally:
            os.chdir(here)
    return rows


@command(app, "warmup")
def warmup_command(
    only: list[str] = typer.Option([], "--only", help="Only this group of cases: run, table, adhesion, fit or loops "
                                   "(repeatable; default all)."),
):
    """Compile every numba kernel for this machine now (once per install or upgrade), so that the first real run
    starts at once: for a lab machine or a container image (RUN tetherflow warmup). Runs a tiny case of each kind
    (every init template, every bond preset, table 1, a many-bond run, a fit, then one for every specialisation of
    the stepping loop not compiled yet: tether kind x bond kind x history x step control) and prints what it
    compiled and how long it took; the compiled code is kept in the cache folder it names.

    Example: tetherflow warmup
    """
    from .. import _jit
    from ..validation import check_choice

    for g in only:
        check_choice("--only", g, tuple(CASES))
    if _jit.DISABLE_JIT:
        typer.echo("TETHERFLOW_DISABLE_JIT is set: nothing to compile")
        return
    typer.echo(f"compiling tetherflow's kernels into {_jit.cache_dir()}")
    t0 = time.perf_counter()
    rows = warm_up(only or None, echo=typer.echo)
    total = sum(r["compiled"] for r in rows)
    ready, every = loops_ready()
    typer.echo(f"done: {total} kernel specialisations compiled in {time.perf_counter() - t0:.1f} s"
               + ("" if total else " (all were cached already)")
               + f"; the stepping loop: {ready} of its {every} specialisations ready")
