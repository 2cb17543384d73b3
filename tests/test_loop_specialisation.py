"""The stepping loop is compiled per specialisation (issue 21 item 2): tether kind x bond kind x history mode x step
control (tetherflow.engine.loop). A case compiles only the kernels its specialisation reaches, the driver picks the
specialisation from the packed case, and ``tetherflow warmup`` has a case for every one. (The results are the ones
of the single loop before it, bit for bit: tests/test_snapshots.py with TETHERFLOW_SNAPSHOT_EXACT=1.)"""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from tetherflow import _codes as K
from tetherflow.bonds import bond_preset
from tetherflow.engine import loop as L
from tetherflow.engine.driver import specialisation_of
from tetherflow.presets import scenario

#: The kernels that only some specialisations reach, by what decides it.
TETHER_STEPS = {K.KIND_STIFF: "stiff_step", K.KIND_HOOKEAN: "hookean_step", K.KIND_HELIX: "helix_step",
                K.KIND_FREE: "free_step"}
BOND_STEPS = {L.BOND_NONE: None, L.BOND_RATE_LAW: "bond_step_rate_law", L.BOND_MARKOV: "bond_step_markov"}
HISTORY_KERNELS = {L.HISTORY_EXP1: {"history_affine_o1", "history_advance_o1", "history_prepare"},
                   L.HISTORY_EXP2: {"history_affine_o2", "history_advance_o2", "history_prepare"},
                   L.HISTORY_EXACT: {"exact_affine", "exact_advance"}}
ADAPTIVE_KERNELS = {"milne_constant", "extrapolation_weights", "predicted", "retry_step", "next_step"}


def _reached(key) -> set[str]:
    """The compiled functions a specialisation's loop calls once numba's dead-branch pruning (the pass that runs
    before typing, numba.core.analysis.dead_branch_prune) has removed the branches on its constants: read from
    the loop's untyped IR, without compiling anything."""
    from numba.core import analysis, compiler, ir, types
    from numba.core.dispatcher import Dispatcher

    func_ir = compiler.run_frontend(L.loop_for(*key).py_func)
    analysis.dead_branch_prune(func_ir, [types.unknown] * 5)
    dead = set(analysis.compute_cfg_from_blocks(func_ir.blocks).dead_nodes())
    names = set()
    for label, block in func_ir.blocks.items():
        if label in dead:
            continue
        for stmt in block.body:
            if (isinstance(stmt, ir.Assign) and isinstance(stmt.value, ir.Global | ir.FreeVar)
                    and isinstance(stmt.value.value, Dispatcher)):
                names.add(stmt.value.value.py_func.__name__)
    return names


@pytest.mark.skipif(os.environ.get("TETHERFLOW_DISABLE_JIT", "0") not in ("", "0"), reason="needs numba")
@pytest.mark.parametrize("key", [(K.KIND_STIFF, L.BOND_NONE, L.HISTORY_EXP2, False),
                                 (K.KIND_HELIX, L.BOND_MARKOV, L.HISTORY_EXP1, True),
                                 (K.KIND_HOOKEAN, L.BOND_RATE_LAW, L.HISTORY_EXACT, False),
                                 (K.KIND_FREE, L.BOND_NONE, L.HISTORY_EXP2, True)])
def test_a_specialisation_reaches_only_its_own_kernels(key):
    kind, bond, hist, adaptive = key
    got = _reached(key)
    assert {TETHER_STEPS[kind]} == got & set(TETHER_STEPS.values()), got
    assert {BOND_STEPS[bond]} - {None} == got & {v for v in BOND_STEPS.values() if v}, got
    every_history = set().union(*HISTORY_KERNELS.values())
    assert HISTORY_KERNELS[hist] == got & every_history, got
    assert (ADAPTIVE_KERNELS <= got) if adaptive else not (ADAPTIVE_KERNELS & got), got
    # what every case needs is there
    assert {"fluid_affine", "watch", "row_for_step", "all_finite", "position", "frame"} <= got


def test_the_driver_picks_the_specialisation_of_the_case():
    base = scenario("zakrisson2015", radius_m=1e-6, length_m=2e-6, shear_rate_1_s=100.0)
    assert specialisation_of(base) == (K.KIND_STIFF, L.BOND_NONE, L.HISTORY_EXP2, False)
    # without the Basset force the case keeps its history mode (Tables 1-2 run both in one loop)
    assert specialisation_of(base.with_variant("no_basset")) == specialisation_of(base)
    euler = base.replace(numerics=replace(base.numerics, scheme="euler"))
    assert specialisation_of(euler, bond_preset("fimh_mannose")) == (K.KIND_STIFF, L.BOND_MARKOV,
                                                                     L.HISTORY_EXP1, False)
    l1 = base.replace(numerics=replace(base.numerics, history="l1"))
    assert specialisation_of(l1, bond_preset("papg_galabiose")) == (K.KIND_STIFF, L.BOND_RATE_LAW,
                                                                    L.HISTORY_EXACT, False)
    adaptive = base.replace(numerics=replace(base.numerics, adaptive=True))
    assert specialisation_of(adaptive)[3] is True


def test_every_specialisation_has_a_warmup_case_and_no_other_exists():
    from tetherflow.cli.warmup import _loop_key_cases

    keys = []
    for key, label, sc, bond in _loop_key_cases():
        assert specialisation_of(sc, bond) == key, label
        keys.append(key)
    assert sorted(keys) == sorted(L.SPECIALISATIONS) and len(set(keys)) == len(keys) == 60
    with pytest.raises(ValueError, match="no loop specialisation"):
        L.loop_for(K.KIND_STIFF, L.BOND_NONE, L.HISTORY_EXACT, True)  # l1 needs uniform steps


@pytest.mark.slow
def test_a_first_run_compiles_only_what_its_case_needs(tmp_path):
    """In a fresh cache, the first run of a stiff tether without a bond compiles one loop and none of the other
    tethers', bonds' or history modes' kernels (numba's compile events)."""
    code = (
        "from numba.core import event as ev\n"
        "seen = []\n"
        "class L(ev.Listener):\n"
        "    def on_start(self, e): seen.append(e.data['dispatcher'].py_func.__name__)\n"
        "    def on_end(self, e): pass\n"
        "ev.register('numba:compile', L())\n"
        "from tetherflow.presets import scenario\n"
        "from tetherflow.engine import simulate\n"
        "simulate(scenario('zakrisson2015', radius_m=1e-6, length_m=2e-6, shear_rate_1_s=100.0))\n"
        "print(' '.join(seen))\n")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), TETHERFLOW_COMPILE_NOTE="0",
               PYTHONPATH=str(Path(__file__).resolve().parents[1] / "src"))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    seen = r.stdout.split()
    assert seen.count("run_loop") == 1 and "stiff_step" in seen and "history_affine_o2" in seen, seen
    others = {"helix_step", "hookean_step", "free_step", "bond_step_markov", "bond_step_rate_law", "markov_apply",
              "expm_stochastic", "bond_advance", "history_affine_o1", "exact_affine", "milne_constant"}
    assert not others & set(seen), sorted(others & set(seen))
