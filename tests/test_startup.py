"""Start-up: ``import tetherflow`` and the commands load only what they use (issue 21).

Each check runs a fresh interpreter (a subprocess) and reads which modules it imported, from ``-X importtime`` or
``sys.modules``; no check times anything (speed is measured by benchmarks/cli.py).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

SRC = str(Path(__file__).resolve().parents[1] / "src")
#: The libraries that only a simulation (numba), a file (xarray, dask), a figure (matplotlib), a fit (scipy) or a
#: unit outside tetherflow.units.QUICK_UNITS (pint) needs.
HEAVY = ("numba", "xarray", "matplotlib", "scipy", "pint", "dask")


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = SRC + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _imported(code: str, cwd=None) -> tuple[set, str]:
    """(top-level modules imported by ``python -X importtime -c code``, its stdout)."""
    r = subprocess.run([sys.executable, "-X", "importtime", "-c", code], capture_output=True, text=True,
                       env=_env(), cwd=cwd, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    names = set()
    for line in r.stderr.splitlines():
        if line.startswith("import time:") and line.count("|") == 2:
            name = line.rsplit("|", 1)[1].strip()
            names.add(name.split(".")[0])
    assert "tetherflow" in names or "tetherflow" in code, r.stderr[-500:]
    return names, r.stdout


def test_import_tetherflow_loads_no_heavy_library():
    names, _ = _imported("import tetherflow")
    assert "tetherflow" in names
    assert not names & set(HEAVY), sorted(names & set(HEAVY))
    assert "numpy" not in names and "typer" not in names


def test_public_names_load_on_first_use():
    """Every name of ``tetherflow.__all__`` resolves (PEP 562), to the same object as its module's; the
    function ``tetherflow.sweep`` stays the function after the subpackage tetherflow.sweep is imported."""
    code = (
        "import json, sys, tetherflow as tf\n"
        "import tetherflow.sweep.plan\n"
        "ok = {n: getattr(tf, n) is not None for n in tf.__all__}\n"
        "from tetherflow.sweep import sweep\n"
        "from tetherflow.scenario import Scenario\n"
        "print(json.dumps({'ok': ok, 'sweep': tf.sweep is sweep, 'scenario': tf.Scenario is Scenario,"
        " 'dir': sorted(set(tf.__all__) - set(dir(tf)))}))\n"
    )
    _, out = _imported(code)
    got = json.loads(out)
    assert all(got["ok"].values()) and got["sweep"] and got["scenario"] and got["dir"] == [], got


def test_version_imports_neither_typer_nor_heavy_libraries():
    import tetherflow

    code = "import sys\nfrom tetherflow.cli import main\nsys.exit(main(['--version']))"
    names, out = _imported(code)
    assert out.strip() == f"tetherflow {tetherflow.__version__}"
    assert not names & set(HEAVY + ("typer", "numpy")), sorted(names & set(HEAVY + ("typer", "numpy")))


def test_version_of_the_console_script():
    """The installed ``tetherflow`` script (as a user runs it) answers --version without numba, xarray or
    matplotlib."""
    import tetherflow

    script = Path(sys.executable).with_name("tetherflow")
    if not script.is_file():
        pytest.skip("no tetherflow console script beside this interpreter")
    r = subprocess.run([sys.executable, "-X", "importtime", str(script), "--version"], capture_output=True,
                       text=True, env=_env(), timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == f"tetherflow {tetherflow.__version__}", r.stderr[-500:]
    names = {line.rsplit("|", 1)[1].strip().split(".")[0] for line in r.stderr.splitlines()
             if line.startswith("import time:") and line.count("|") == 2}
    assert not names & {"numba", "xarray", "matplotlib"}, names


_RUN = """
import json, sys
from tetherflow.cli import main
for args in {commands!r}:
    try:
        main(args)
    except SystemExit as e:
        assert e.code in (0, None), (args, e.code)
print(json.dumps(sorted(m for m in {heavy!r} if m in sys.modules)))
"""


def _loaded_after(commands, tmp_path) -> list:
    code = _RUN.format(commands=commands, heavy=HEAVY + ("typer", "h5netcdf"))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_env(), cwd=tmp_path,
                       timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_run_of_the_template_needs_no_xarray_pint_or_matplotlib(tmp_path):
    """``tetherflow run`` of the init template: numba (and the scipy numba itself loads) to simulate, h5netcdf to
    write; no xarray, dask, pint (its units are in tetherflow.units.QUICK_UNITS) or matplotlib."""
    loaded = _loaded_after([["init", "t.toml"], ["run", "t.toml", "-o", "t.nc"]], tmp_path)
    assert (tmp_path / "t.nc").is_file()
    assert "numba" in loaded and "h5netcdf" in loaded
    assert not set(loaded) & {"xarray", "dask", "pint", "matplotlib"}, loaded


def test_info_of_a_run_needs_no_xarray(tmp_path):
    """``tetherflow info`` of a single-tether result reads it with h5netcdf (tetherflow.result.PlainDataset)."""
    from tetherflow.cli import main

    (tmp_path / "t.toml").write_text(_template())
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        with pytest.raises(SystemExit) as e:
            main(["run", "t.toml", "-o", "t.nc"])
        assert e.value.code in (0, None)
    finally:
        os.chdir(cwd)
    loaded = _loaded_after([["info", "t.nc"], ["info", "t.nc", "--json"]], tmp_path)
    assert not set(loaded) & {"xarray", "dask", "pint", "matplotlib"}, loaded


def _template() -> str:
    from tetherflow.scenario_file import example_text

    return example_text()


def test_plain_reader_reads_what_xarray_reads(tmp_path):
    """A result read without xarray (PlainDataset) holds what xarray reads: the same variables in the same order,
    the same arrays bit for bit, the same attributes of the same types; and a Run rebuilt from either is the
    same."""
    import xarray as xr

    from tetherflow._util import json_text
    from tetherflow.result import PlainDataset, read_netcdf
    from tetherflow.run import Run, run_file
    from tetherflow.scenario_file import example_text, loads

    for text in (example_text(), example_text(tether="helix", flow="burst", bond=None)):
        run = run_file(loads(text))
        path = run.to_netcdf(tmp_path / "r.nc")
        plain = read_netcdf(path, plain=True)
        assert isinstance(plain, PlainDataset)
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds.load()
            assert list(plain.variables) == list(ds.variables)
            assert list(plain.data_vars) == list(ds.data_vars) and list(plain.coords) == list(ds.coords)
            assert list(plain.attrs) == list(ds.attrs)
            for k, v in ds.attrs.items():
                assert type(plain.attrs[k]) is type(v) and np.array_equal(plain.attrs[k], v), k
            for k in ds.variables:
                assert plain[k].attrs == ds[k].attrs, k
                assert plain[k].values.dtype == ds[k].values.dtype
                assert plain[k].values.tobytes() == ds[k].values.tobytes(), k
            a, b = Run.from_xarray(plain), Run.from_xarray(ds)
        assert json_text(a.summary()) == json_text(b.summary())
        assert all(np.array_equal(a.trajectory.data[k], b.trajectory.data[k], equal_nan=True)
                   for k in b.trajectory.data)


def test_netcdf_written_without_xarray_reads_back_as_xarrays(tmp_path):
    """Run.to_netcdf writes with h5netcdf directly; read back by xarray, the file is identical to the one xarray
    writes from Run.to_xarray() (variables, values, attributes, encodings)."""
    import xarray as xr

    from tetherflow._io import write_netcdf
    from tetherflow.run import run_file
    from tetherflow.scenario_file import example_text, loads

    for text in (example_text(), example_text(tether="hookean", flow="table"), example_text(tether="free")):
        run = run_file(loads(text))
        ours = run.to_netcdf(tmp_path / "ours.nc")
        theirs = write_netcdf(run.to_xarray(), tmp_path / "xarray.nc")
        with xr.open_dataset(ours, engine="h5netcdf") as a, xr.open_dataset(theirs, engine="h5netcdf") as b:
            assert a.identical(b)
            assert list(a.variables) == list(b.variables) and list(a.attrs) == list(b.attrs)
            for k in b.variables:
                ea = {x: y for x, y in a[k].encoding.items() if x != "source"}
                eb = {x: y for x, y in b[k].encoding.items() if x != "source"}
                assert str(ea) == str(eb), k
            for k, v in b.attrs.items():
                assert type(a.attrs[k]) is type(v), k


_NOTE = """
import logging, sys
from tetherflow.cli import _app
seen = []
class H(logging.Handler):
    def emit(self, r):
        seen.append((r.getMessage(), 'tetherflow.cli.paper' in sys.modules, 'numba' in sys.modules))
logging.getLogger('tetherflow.jit').addHandler(H())
g = _app.typer.main.get_command(_app.app)
ctx = g.make_context('tetherflow', [{command!r}, 'x'])
g.get_command(ctx, {command!r})
print(seen)
"""


def _notes(command, cache) -> list:
    env = _env()
    env["NUMBA_CACHE_DIR"] = str(cache)
    r = subprocess.run([sys.executable, "-c", _NOTE.format(command=command)], capture_output=True, text=True,
                       env=env, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    return eval(r.stdout.strip())  # noqa: S307 - our own repr of a list of tuples


def test_compile_note_before_the_engine_loads_on_an_empty_cache(tmp_path):
    """With an empty cache folder, a simulating command logs the compile note (naming the cache folder) before
    it imports its command module or numba; with a filled one, or for a command that does not simulate, not."""
    assert _notes("info", tmp_path) == []
    seen = _notes("table", tmp_path)
    assert len(seen) == 1, seen
    msg, module_loaded, numba_loaded = seen[0]
    assert "compiling tetherflow's numba kernels" in msg and str(tmp_path) in msg
    from tetherflow._cache import FIRST_COMPILE_S

    assert f"~{FIRST_COMPILE_S:g} s" in msg  # the estimate (its number lives in _cache)
    assert not module_loaded and not numba_loaded
    folder = Path(msg.split("cached in ", 1)[1].split(" and later", 1)[0])
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "x.nbi").write_bytes(b"")  # a filled cache: no note before the command
    assert _notes("table", tmp_path) == []


def test_the_command_line_notes_before_loading_typer(tmp_path):
    """``tetherflow table 1`` with an empty cache: the note is logged from main() before typer is imported."""
    code = ("import logging, sys\n"
            "from tetherflow import cli\n"
            "seen = []\n"
            "class H(logging.Handler):\n"
            "    def emit(self, r): seen.append('typer' in sys.modules)\n"
            "logging.getLogger('tetherflow.jit').addHandler(H())\n"
            "cli._note_if_cold(['table', '1'])\n"
            "cli._note_if_cold(['run', 'x.toml'])\n"
            "print(seen)\n")
    env = _env()
    env["NUMBA_CACHE_DIR"] = str(tmp_path)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "[False]", (r.stdout, r.stderr[-1000:])


def test_many_bond_netcdf_written_without_xarray_reads_back_as_xarrays(tmp_path):
    """A many-bond result (time series, event log, bond table, 2-D receptor sites) written by h5netcdf directly
    reads back with xarray identical to the file xarray writes, and as an AdhesionResult the same."""
    import xarray as xr

    from tetherflow import adhesion as ad
    from tetherflow._io import write_netcdf

    res = ad.simulate_adhesion(ad.psgl1_eselectin_scenario("100 1/s"),
                               ad.psgl1_eselectin_spec(duration_s=0.02, receptors=200), seed=3)
    ours = res.to_netcdf(tmp_path / "ours.nc")
    theirs = write_netcdf(res.to_xarray(), tmp_path / "xarray.nc")
    with xr.open_dataset(ours, engine="h5netcdf") as a, xr.open_dataset(theirs, engine="h5netcdf") as b:
        assert a.identical(b)
        assert list(a.variables) == list(b.variables) and list(a.dims) == list(b.dims)
        assert list(a.attrs) == list(b.attrs)
        for k in b.variables:
            assert a[k].dtype == b[k].dtype and a[k].dims == b[k].dims, k
            ea = {x: y for x, y in a[k].encoding.items() if x != "source"}
            eb = {x: y for x, y in b[k].encoding.items() if x != "source"}
            assert str(ea) == str(eb), k
    from tetherflow._util import json_text

    back = ad.AdhesionResult.from_netcdf(ours)
    assert json_text(back.summary()) == json_text(res.summary())


def test_warmup_runs_its_cases_and_says_what_it_compiled():
    """``tetherflow warmup --only run``: one line per case (seconds, kernels compiled, what), then the total."""
    from typer.testing import CliRunner

    from tetherflow.cli import app
    from tetherflow.cli.warmup import CASES

    r = CliRunner().invoke(app, ["warmup", "--only", "run"])
    assert r.exit_code == 0, r.output
    lines = r.stdout.strip().splitlines()
    assert lines[0].startswith("compiling tetherflow's kernels into ")
    cases = CASES["run"]()
    assert len(lines) == len(cases) + 2 and lines[-1].startswith("done: ")
    for line, (label, _) in zip(lines[1:-1], cases, strict=True):
        assert line.endswith(label) and " s " in line and " compiled " in line, line
    r = CliRunner().invoke(app, ["warmup", "--only", "nope"])
    assert r.exit_code == 2 and "--only" in r.output


def test_a_mistyped_command_is_suggested_without_loading_every_command():
    """``tetherflow tabel 1``: one line naming the command and the close match, as before the commands loaded
    lazily (typer suggests only among the commands already loaded)."""
    code = ("import sys\nfrom tetherflow.cli import main\n"
            "try:\n    main(['tabel', '1'])\nexcept SystemExit as e:\n    print(e.code)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_env(), timeout=300)
    assert r.stdout.strip() == "2", (r.stdout, r.stderr)
    assert r.stderr.strip() == ("error: no such command 'tabel'. Did you mean 'table'? (tetherflow -h shows the "
                                "commands)"), r.stderr
