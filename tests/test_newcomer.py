"""What a new user meets first (issue 18, newcomer items 1, 2, 5, 8, 9 and the usage box of item 26): help that
keeps every bracketed word, one-line usage errors, a first run that says it is compiling, unit hints with the right
number, and commands, presets and files that take the same things under the same names."""

from __future__ import annotations

import io
import json
import logging
import re
import time
from pathlib import Path

import pytest
import typer.main
from typer.testing import CliRunner

import tetherflow as tf
from tetherflow import _jit, _progress
from tetherflow import scenario_file as sf
from tetherflow.bonds import BOND_PRESETS, BellBond, bond_preset
from tetherflow.cli import app
from tetherflow.cli._app import argument_placeholder
from tetherflow.cli._common import TimeBar, bond_description, show_compile_note
from tetherflow.tethers import REGISTRY
from tetherflow.validation import ParameterError

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[1]
WIDE = {"terminal_width": 2000, "max_content_width": 2000}  # no wrapping: a bracketed phrase stays on one line


def _commands():
    group = typer.main.get_command(app)
    root = group.context_class(group, info_name="tetherflow")
    return group, root, [(n, group.get_command(root, n)) for n in group.list_commands(root)]


def _one_error_line(res) -> str:
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    assert "Traceback" not in res.output and "Usage" not in res.stderr and "╭" not in res.stderr
    return lines[0]


# --- item 1: help text ---------------------------------------------------------------------------------------------

_BRACKETED = re.compile(r"\[[^\[\]\s][^\[\]]*\]")


def test_every_command_help_keeps_every_bracketed_word_of_its_text():
    """Rich markup read "[pN]", "[bond]", "[flow]" and "[adhesion]" as style tags and dropped them: every bracketed
    word of a command's docstring and of its options' and arguments' help must be in its --help."""
    group, root, commands = _commands()
    assert len(commands) >= 10
    checked = 0
    for name, cmd in [("", group)] + commands:
        texts = [cmd.help or ""] + [getattr(p, "help", "") or "" for p in cmd.params]
        res = runner.invoke(app, ([name] if name else []) + ["-h"], **WIDE)
        assert res.exit_code == 0, (name, res.output)
        shown = " ".join(res.stdout.split())
        for text in texts:
            for word in _BRACKETED.findall(" ".join(text.split())):
                assert word in shown, f"tetherflow {name} -h lost {word!r}"
                checked += 1
    assert checked >= 15, checked  # fit's [pN] [s] [bond], init's [flow] [tether] [bond] [adhesion], run's ...


def test_fit_help_keeps_the_units_of_its_csv_example():
    res = runner.invoke(app, ["fit", "-h"], **WIDE)
    assert "'force [pN],lifetime [s],censored'" in " ".join(res.stdout.split())
    assert "--scenario's [bond]" in res.stdout and '[bond] file = "fit.toml"' in res.stdout


def test_usage_lines_name_arguments_one_way():
    """Arguments read SCENARIO.toml (required), [PATH] (optional), RESULT.nc... (several), as in the README: no
    typer braces ({SCENARIO.toml}, {file}, {number}) and no doubled brackets ([[PATH]])."""
    _, root, commands = _commands()
    for name, cmd in commands:
        res = runner.invoke(app, [name, "-h"], **WIDE)
        usage = res.stdout.splitlines()[0]
        assert usage.startswith(f"Usage: tetherflow {name} [OPTIONS]"), usage
        assert "{" not in usage and "[[" not in usage and "..." * 2 not in usage, usage
        for p in cmd.params:
            if p.param_type_name == "argument":
                assert p.metavar and p.metavar[:1].isupper(), (name, p.name, p.metavar)  # a placeholder of ours
                assert argument_placeholder(p) in usage, (name, usage)
    assert runner.invoke(app, ["init", "-h"]).stdout.splitlines()[0] == "Usage: tetherflow init [OPTIONS] [PATH]"
    assert runner.invoke(app, ["plot", "-h"]).stdout.splitlines()[0] == "Usage: tetherflow plot [OPTIONS] RESULT.nc..."


# --- item 26: the usage box ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("args, expected", [
    (["run", "SC.toml", "--seed", "1.5"], "error: --seed = '1.5': input should be a valid integer"),
    (["run"], "error: SCENARIO.toml is missing"),
    (["run", "SC.toml", "--sed", "1"], "error: no such option: --sed"),
    (["run", "SC.toml", "other.toml"], "error: got unexpected extra argument"),
    (["table", "1", "--preset"], "error: option '--preset' requires an argument"),
    (["table", "one"], "error: NUMBER = 'one': input should be a valid integer"),
    (["simulate", "--steps-per-shear-time", "many"], "error: --steps-per-shear-time = 'many'"),
    (["fit", "data.csv"], "error: data = 'data.csv': no such file"),
    (["no_such_command"], "error: no such command 'no_such_command'"),
])
def test_usage_errors_are_one_line_with_exit_code_2(tmp_path, monkeypatch, args, expected):
    """`tetherflow run base.toml --seed 1.5` printed a 6-line usage box: every parser error is one line
    ``error: ...`` naming the option as written, exit code 2, nothing written."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "SC.toml").write_text(sf.example_text())
    res = runner.invoke(app, args)
    assert res.exit_code == 2, (res.exit_code, res.output)
    assert _one_error_line(res).startswith(expected), res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["SC.toml"]


def test_no_arguments_still_prints_the_help():
    res = runner.invoke(app, [])
    assert "Usage: tetherflow [OPTIONS] COMMAND" in res.output and "simulate" in res.output


# --- item 2: the first run says it compiles, and its bar's clock ticks ------------------------------------------------


@pytest.fixture
def fresh_compile_state(monkeypatch):
    monkeypatch.setattr(_jit, "_STATE", {"depth": 0, "since": None, "noted": False})
    monkeypatch.delenv("TETHERFLOW_COMPILE_NOTE", raising=False)


def test_numba_compiling_a_tetherflow_kernel_logs_the_note_once(fresh_compile_state, caplog):
    """numba's compile event (fired on a cache miss, never on a hit) for a tetherflow function logs one WARNING on
    ``tetherflow.jit`` the moment compiling starts, naming the cache folder; ``compiling()`` is True meanwhile."""
    if _jit.DISABLE_JIT:
        pytest.skip("TETHERFLOW_DISABLE_JIT: nothing is compiled")
    seen = []

    def probe(x):
        return x + 1.0

    probe.__module__ = "tetherflow.probe_for_the_compile_note"  # a tetherflow kernel, not cached: compiles now
    kernel = _jit.jit(probe, cache=False)
    with caplog.at_level(logging.WARNING, logger="tetherflow.jit"):
        handler = logging.Handler()
        handler.emit = lambda record: seen.append(_jit.compiling())  # compiling() at the moment of the note
        logging.getLogger("tetherflow.jit").addHandler(handler)
        try:
            assert kernel(1.0) == 2.0
            assert kernel(2.0) == 3.0  # compiled: no second note
            again = _jit.jit(lambda x: x * 2.0, cache=False)  # not a tetherflow function: ignored
            assert again(2.0) == 4.0
        finally:
            logging.getLogger("tetherflow.jit").removeHandler(handler)
    notes = [r for r in caplog.records if r.name == "tetherflow.jit"]
    assert len(notes) == 1 and notes[0].levelno == logging.WARNING
    assert "compiling tetherflow's numba kernels" in notes[0].getMessage()
    from tetherflow._cache import FIRST_COMPILE_S

    assert f"~{FIRST_COMPILE_S:g} s" in notes[0].getMessage() and "tetherflow" in _jit.compile_note()
    assert seen == [True] and not _jit.compiling()


def test_the_compile_note_can_be_switched_off(fresh_compile_state, monkeypatch, caplog):
    monkeypatch.setenv("TETHERFLOW_COMPILE_NOTE", "0")
    with caplog.at_level(logging.WARNING, logger="tetherflow.jit"):
        _jit._on_compile_start("tetherflow.engine.loop")
        _jit._on_compile_end("tetherflow.engine.loop")
    assert not [r for r in caplog.records if r.name == "tetherflow.jit"]


def test_the_cli_shows_the_note_as_one_line_above_its_bar_only_on_a_terminal(monkeypatch, capsys):
    from tetherflow.cli import _common

    show_compile_note()
    show_compile_note()  # once per process, however many commands run
    log = logging.getLogger("tetherflow.jit")
    assert sum(isinstance(h, _common._CompileNote) for h in log.handlers) == 1
    monkeypatch.setattr(_common, "progress_wanted", lambda: True)
    log.warning("compiling tetherflow's numba kernels: a test")
    assert capsys.readouterr().err.strip() == "note: compiling tetherflow's numba kernels: a test"
    monkeypatch.setattr(_common, "progress_wanted", lambda: False)  # a pipe: stderr keeps only the error lines
    log.warning("compiling again")
    assert capsys.readouterr().err == ""


def test_the_bar_clock_ticks_while_nothing_moves_and_says_compiling(monkeypatch):
    """A bar sitting at 0 % (numba compiling before the first step) is redrawn by its own clock: the elapsed time
    goes on, labelled "compiling (first run)" while numba compiles, its own label after."""
    monkeypatch.setattr(_progress, "TICK_S", 0.05)
    out = io.StringIO()
    monkeypatch.setattr(_jit, "_STATE", {"depth": 1, "since": time.time(), "noted": True})  # compiling
    bar = _progress.bar(total=10, desc="simulating", file=out, bar_format="{desc} [{elapsed}]")
    time.sleep(1.3)
    during = out.getvalue()
    _jit._STATE["depth"] = 0
    time.sleep(0.3)
    after = out.getvalue()[len(during):]
    bar.close()
    assert bar.n == 0  # nothing updated it
    assert "compiling (first run) [00:01]" in during, during[-200:]
    assert "simulating [00:01]" in after, after[-200:]
    with TimeBar(True) as run_bar:  # the run command's bar is one of these
        assert isinstance(run_bar.bar, _progress._ticking_class())


# --- item 5: the unit hint -------------------------------------------------------------------------------------------


@pytest.mark.parametrize("make, good, bad", [
    (lambda: tf.Cell(radius=0.8e-6), ["radius='0.8 um'", "radius_m=8e-07"], ["8e-07 um"]),
    (lambda: BellBond(k0="0.01 1/s", x_b=5e-10), ["x_b='0.5 nm'", "x_b_m=5e-10"], ["5e-10 um"]),
    (lambda: tf.Hookean(length="2 um", stiffness=2e-4), ["stiffness='200 pN/um'"], ["0.0002 pN"]),
    (lambda: tf.Cell(radius=1.5), ["radius='1.5 um'", "radius_m=1.5 if it is already in m"], []),
    (lambda: BellBond(k0="0.01 1/s", x_b="0.5 nm", temperature=310), ["temperature='310 K'"], ["kbt_j=310"]),
    (lambda: tf.Cell(radius=10**400), ["radius='1.5 um'", "..."], ["0" * 100]),  # shortened, no OverflowError
])
def test_a_bare_number_gets_a_hint_with_the_right_number(make, good, bad):
    """``tf.Cell(radius=0.8e-6)`` suggested ``radius='8e-07 um'`` (wrong by 10^6): a number that reads as SI is
    suggested converted to a friendly unit, with the SI keyword; never the number with a unit it was not in."""
    with pytest.raises(ParameterError) as e:
        make()
    msg = str(e.value)
    assert "has no unit" in msg and "\n" not in msg
    for s in good:
        assert s in msg, msg
    for s in bad:
        assert s not in msg, msg


# --- item 8: the same things under the same names -------------------------------------------------------------------


def test_simulate_takes_a_tether_kind_and_a_bond_as_run_does():
    res = runner.invoke(app, ["simulate", "--radius", "1.5 um", "--length", "3 um", "--shear-rate", "2300 1/s",
                              "--tether", "helix", "--bond", "fimh_mannose", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    sc = tf.presets.scenario(radius="1.5 um", length="3 um", shear_rate="2300 1/s", tether="helix")
    traj = tf.simulate(sc, bond_preset("fimh_mannose"))
    assert out["tether"] == "helix" and out["bond"] == "fimh_mannose"
    assert out["peak_tension_n"] == traj.peak()[1] and out["survival_at_end"] == traj.survival_at_end
    # and the same case as a scenario file (what run simulates) gives the same numbers
    run = tf.run_file(sf.loads(sf.example_text(tether="helix", bond="fimh_mannose")))  # r 1.5 um, L 3 um, 2300 1/s
    assert run.survival_at_end == pytest.approx(out["survival_at_end"], rel=1e-12)


@pytest.mark.parametrize("args, expected", [
    (["--tether", "rope"], "--tether = 'rope' is not one of"),
    (["--bond", "velcro"], "--bond = 'velcro' is not one of"),
    (["--tether", "free", "--bond", "fimh_mannose"], "--tether free holds nothing"),
    (["--stiffness", "100 pN/um"], "--stiffness = '100 pN/um' is for --tether hookean"),
    (["--radius", "1.5"], "--radius = '1.5' has no unit"),
])
def test_simulate_refuses_bad_tethers_and_bonds_in_one_line(args, expected):
    res = runner.invoke(app, ["simulate", *args])
    assert res.exit_code == 2 and expected in _one_error_line(res), res.stderr


def test_a_number_without_unit_has_no_unit_on_the_command_line_as_in_files():
    """``simulate --radius 1.5`` said "wrong dimension" where a file says "has no unit"."""
    res = runner.invoke(app, ["simulate", "--radius", "1.5"])
    cli = _one_error_line(res)
    with pytest.raises(ParameterError) as e:
        sf.loads(sf.example_text().replace('radius = "1.5 um"', 'radius = 1.5'))
    with pytest.raises(ParameterError) as e_str:
        sf.loads(sf.example_text().replace('radius = "1.5 um"', 'radius = "1.5"'))
    for msg in (cli, str(e.value), str(e_str.value)):
        assert "has no unit" in msg and "wrong dimension" not in msg, msg
    assert tf.units.to_si("radius", "0", "length") == 0.0  # zero has no unit, as in files


def test_steps_per_shear_time_is_the_option_name_as_in_files():
    for cmd in ("simulate", "table"):
        res = runner.invoke(app, [cmd, "-h"], **WIDE)
        assert "--steps-per-shear-time, --steps" in res.stdout and "steps_per_shear_time" in res.stdout, cmd


def test_presets_scenario_takes_tether_kinds_as_files_do():
    for kind, cls in REGISTRY.items():
        sc = tf.presets.scenario(tether=kind, length="3 um")
        assert type(sc.tether) is cls and sc.tether.length_m == pytest.approx(3e-6, rel=1e-12)
    assert type(tf.presets.scenario(tether="type1_pilus").tether) is tf.HelixPilus  # a named tether preset
    with pytest.raises(ParameterError, match="tether = 'rope' is not a tether kind"):
        tf.presets.scenario(tether="rope")
    with pytest.raises(ParameterError, match="disagree"):
        tf.presets.scenario(tether=tf.HelixPilus(length="3 um"), length="2 um")
    tf.presets.scenario(tether=tf.HelixPilus(length="3 um"), length="3 um")  # the same length twice is fine


def test_init_help_lists_every_choice_it_accepts():
    shown = " ".join(runner.invoke(app, ["init", "-h"], **WIDE).stdout.split())

    def option_help(opt, nxt):
        return shown.split(f"{opt} <str>", 1)[1].split(nxt, 1)[0]

    assert "free" in sf.EXAMPLE_TETHERS
    for kind in sf.EXAMPLE_TETHERS:
        assert kind in option_help("--tether", "--bond <str>"), kind
    for flow in sf.EXAMPLE_FLOWS:
        assert flow in option_help("--flow", "--tether <str>"), flow
    for name in BOND_PRESETS:
        assert name in option_help("--bond", "--adhesion"), name


# --- item 9: the small ones -------------------------------------------------------------------------------------------


def test_sweep_help_lists_every_axis_name():
    from tetherflow.sweep.axes import axis_names

    shown = " ".join(runner.invoke(app, ["sweep", "-h"], **WIDE).stdout.split())
    for name in axis_names():
        assert re.search(rf"(?<![\w.]){re.escape(name)}\b", shown), name
    assert "adhesion.ligands.density" in shown and "GRID.toml" in shown


def test_a_bond_of_your_own_is_shown_with_its_parameters_not_as_user():
    """``info`` printed ``bond bell (bell) [user]``."""
    own = BellBond("0.01 1/s", "0.5 nm")
    assert bond_description(own) == "bell bond, your own: k0 = 0.01 1/s, x_b = 0.5 nm"
    named = BellBond("0.01 1/s", "0.5 nm", name="my_slip_bond")
    assert bond_description(named, "user-defined") == "my_slip_bond (bell bond, your own: k0 = 0.01 1/s, x_b = 0.5 nm)"
    preset = bond_preset("fimh_mannose")
    assert bond_description(preset, "preset fimh_mannose") == "fimh_mannose (markov, preset fimh_mannose) [synthetic]"


def test_run_and_info_print_your_own_bond_with_its_parameters(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    text = sf.example_text(bond=None) + '\n[bond]\nkind = "bell"\nk0 = "0.01 1/s"\nx_b = "0.5 nm"\n'
    (tmp_path / "own.toml").write_text(text)
    res = runner.invoke(app, ["run", "own.toml"])
    assert res.exit_code == 0, res.output
    info = runner.invoke(app, ["info", "own.nc"])
    for out in (res.stdout, info.stdout):
        line = next(ln for ln in out.splitlines() if ln.startswith("bond "))
        assert "bell bond, your own: k0 = 0.01 1/s, x_b = 0.5 nm" in line and "[user]" not in line, line


def test_many_bond_docs_and_template_name_extrv_and_say_what_it_is():
    from tetherflow.adhesion.file import example_text as adhesion_example

    for text in (Path(ROOT / "docs" / "adhesion.md").read_text(), adhesion_example(name="rolling.toml"),
                 (ROOT / "examples" / "rolling.toml").read_text()):
        assert not re.search(r"\bthe peer\b|\bpeer's\b|Issue 14", text, flags=re.I), text[:200]
        assert "extrv" in text and "adhesive-dynamics code" in text


def test_plot_title_option(tmp_path, monkeypatch):
    from PIL import Image

    monkeypatch.chdir(tmp_path)
    tf.run_file(sf.loads(sf.example_text())).to_netcdf(tmp_path / "a.nc")
    res = runner.invoke(app, ["plot", "a.nc", "-o", "a.png", "--title", "E. coli at 2300 1/s"])
    assert res.exit_code == 0, res.output
    assert Image.open(tmp_path / "a.png").text["Title"] == "E. coli at 2300 1/s"
    from tetherflow.plotting import apply_title, draw_run
    from tetherflow.run import Run

    fig = apply_title(draw_run(Run.from_netcdf(tmp_path / "a.nc").trajectory), "mine")
    assert fig._suptitle.get_text() == "mine"
    assert apply_title(fig, "")._suptitle is None


def test_many_bond_axis_labels_are_words():
    from tetherflow.plotting import axis_words

    assert axis_words("adhesion.ligands.density") == "ligand density"
    assert axis_words("adhesion.linker.rest_length") == "linker rest length"
    assert axis_words("shear_rate") == "shear rate"
    text = (ROOT / "src" / "tetherflow" / "adhesion" / "plotting.py").read_text()
    assert "a × angle" not in text and '"a x angle"' not in text
