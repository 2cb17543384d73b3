"""Behaviour snapshots: what tetherflow prints and writes for a fixed set of commands, kept byte for byte.

These are **not** validation (that is the job of the tests against exact values, closed forms and published
tables): they pin today's behaviour so that a restructuring of the code (issue 20: one physics core) can show it
changed nothing — Tables 1-2 as text and JSON, Figure 5's JSON, and single-tether runs (every tether kind, flow
profile and stepping scheme), fits (event and summary data kinds) and a many-bond run, each as its ``--json``
summary plus the checksum of the data in the file it wrote (``data_sha256``).

When a change is *meant* to alter one of these outputs, regenerate the snapshots in the same commit and say in
its message which ones changed and why::

    python3 tests/snapshots/cases.py            # rewrites tests/snapshots/*.out
"""

from __future__ import annotations

import os
import re
import sys
from contextlib import contextmanager
from pathlib import Path

HERE = Path(__file__).parent
INPUTS = HERE / "inputs"

#: Single-tether scenario files: init options, then lines appended to the file (TOML tables).
RUNS = {
    "stiff_papg": (["--tether", "stiff", "--bond", "papg_galabiose"], ""),
    "hookean_fimh": (["--tether", "hookean", "--bond", "fimh_mannose"], ""),
    "helix_burst_fimh": (["--tether", "helix", "--flow", "burst", "--bond", "fimh_mannose"], ""),
    "stiff_step_exact": (["--tether", "stiff", "--flow", "step", "--bond", "none"], "preset"),
    "stiff_table": (["--tether", "stiff", "--flow", "table", "--bond", "papg_galabiose"], ""),
    "free": (["--tether", "free", "--bond", "none"], ""),
    "stiff_euler": (["--tether", "stiff", "--bond", "papg_galabiose"], 'scheme = "euler"'),
    "stiff_l1": (["--tether", "stiff", "--bond", "none"], 'history = "l1"\nsteps_per_shear_time = 200'),
    "stiff_adaptive": (["--tether", "stiff", "--bond", "none"],
                       'adaptive = true\nscheme = "bdf2x"\nforces.basset = false'),
    "helix_adaptive": (["--tether", "helix", "--bond", "fimh_mannose"],
                       'adaptive = true\nscheme = "bdf2x"\nforces.basset = false'),
    "hookean_adaptive_basset": (["--tether", "hookean", "--bond", "none"], "adaptive = true"),
    "stiff_rtol_extrapolate": (["--tether", "stiff", "--bond", "none"], "rtol = 1e-4\nextrapolate = true\n"),
}

#: Fits: (data file in inputs/, extra arguments).
FITS = {
    "fit_lifetimes": ("lifetimes.csv", ["--data", "lifetimes", "--model", "bell", "--compare", "catch_slip",
                                        "--n-boot", "10"]),
    "fit_ramp": ("ramp.csv", ["--data", "ramp", "--model", "bell"]),
    "fit_detachment": ("detachment.csv", ["--data", "detachment", "--model", "bell", "--scenario",
                                          str(INPUTS / "detachment_scenario.toml")]),
    "fit_lifetime_means": ("lifetime_means.csv", ["--data", "lifetime_means", "--model", "bell"]),
}


@contextmanager
def _in(folder: Path):
    old = os.getcwd()
    os.chdir(folder)
    try:
        yield
    finally:
        os.chdir(old)


def _cli(*args) -> str:
    from typer.testing import CliRunner

    from tetherflow.cli import app

    res = CliRunner().invoke(app, [str(a) for a in args])
    if res.exit_code != 0:
        raise AssertionError(f"tetherflow {' '.join(map(str, args))}: exit {res.exit_code}\n{res.output}")
    return res.stdout


def _fingerprint(path: Path) -> str:
    """The data of a netCDF result as numbers: per variable its size, count of NaN, sum, min, max, first and last
    value (so that two files can be compared to a tolerance as well as exactly), then the file's ``data_sha256``."""
    import h5py
    import numpy as np

    rows = []
    with h5py.File(path, "r") as f:
        sha = f.attrs.get("data_sha256")

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset) and obj.dtype.kind in "fiub" and obj.size:
                a = np.asarray(obj[()], dtype=np.float64).ravel()
                fin = a[np.isfinite(a)]
                stats = [a.size, int(np.isnan(a).sum())]
                stats += [float(fin.sum()), float(fin.min()), float(fin.max())] if fin.size else []
                stats += [float(a[0]), float(a[-1])]
                rows.append(f"{name} " + " ".join(repr(x) for x in stats))

        f.visititems(visit)
    sha = sha.decode() if isinstance(sha, bytes) else str(sha)
    return "\n".join(rows) + f"\ndata_sha256 {sha}\n"


def _numerics(text: str, extra: str) -> str:
    """The scenario text with ``extra`` lines added to its [numerics] table (or the preset switched)."""
    if extra == "preset":
        return text.replace('preset = "zakrisson2015"', 'preset = "exact"', 1)
    if not extra:
        return text
    lines = text.splitlines()
    for kv in extra.strip().splitlines():  # a key the template already sets is replaced in place
        table, kv = ("forces", kv[len("forces."):]) if kv.startswith("forces.") else ("numerics", kv)
        key = kv.split("=")[0].strip()
        hit = [i for i, ln in enumerate(lines) if ln.split("=")[0].strip() == key]
        if hit:
            lines[hit[0]] = kv
        elif f"[{table}]" in lines:
            lines.insert(lines.index(f"[{table}]") + 1, kv)
        else:
            lines += [f"[{table}]", kv]
    return "\n".join(lines) + "\n"


def produce(name: str, folder: Path) -> str:
    """The snapshot text of case ``name``, made in the empty folder ``folder``."""
    with _in(folder):
        if name.startswith("table") or name.startswith("figure"):
            words = name.split("_")
            args = [words[0], words[1]] + (["--preset", "exact"] if "exact" in words else []) \
                + (["--json"] if "json" in words else [])
            return _cli(*args)
        if name in RUNS:
            opts, extra = RUNS[name]
            _cli("init", "case.toml", *opts)
            p = Path("case.toml")
            p.write_text(_numerics(p.read_text(), extra))
            out = _cli("run", "case.toml", "--json", "-o", "case.nc")
            return out + _fingerprint(Path("case.nc"))
        if name in FITS:
            data, args = FITS[name]
            out = _cli("fit", INPUTS / data, *args, "--json", "-o", "fit.toml")
            return out + Path("fit.toml").read_text()
        if name == "adhesion":
            _cli("init", "roll.toml", "--adhesion")
            p = Path("roll.toml")
            text = p.read_text()
            p.write_text(text.replace('duration = "', 'duration = "0.2 s" # was "', 1))
            out = _cli("run", "roll.toml", "--seed", "1", "--json", "-o", "roll.nc")
            return out + _fingerprint(Path("roll.nc"))
    raise KeyError(name)


#: Relative tolerance of the numbers when a snapshot is not identical byte for byte (another CPU may round the
#: last bits of compiled code differently); TETHERFLOW_SNAPSHOT_EXACT=1 asks for byte identity.
RTOL = 1e-9

_NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def same(got: str, expected: str) -> tuple[bool, str]:
    """(True, "") when ``got`` equals ``expected`` byte for byte, or (unless TETHERFLOW_SNAPSHOT_EXACT is set) when
    they differ only in numbers within :data:`RTOL` and in checksum lines; else (False, the first difference)."""
    if got == expected:
        return True, ""
    if os.environ.get("TETHERFLOW_SNAPSHOT_EXACT", "0") not in ("", "0"):
        return False, "not byte-identical (TETHERFLOW_SNAPSHOT_EXACT=1)"
    g_lines = [ln for ln in got.splitlines() if not ln.startswith("data_sha256 ")]
    e_lines = [ln for ln in expected.splitlines() if not ln.startswith("data_sha256 ")]
    if len(g_lines) != len(e_lines):
        return False, f"{len(g_lines)} lines instead of {len(e_lines)}"
    for i, (g, e) in enumerate(zip(g_lines, e_lines, strict=True), start=1):
        if _NUMBER.sub("#", g) != _NUMBER.sub("#", e):
            return False, f"line {i}: {g[:200]!r} != {e[:200]!r}"
        for a, b in zip(_NUMBER.findall(g), _NUMBER.findall(e), strict=True):
            x, y = float(a), float(b)
            if abs(x - y) > RTOL * max(abs(x), abs(y)):
                return False, f"line {i}: {a} != {b}"
    return True, ""


CASES = (["table_1", "table_1_json", "table_2", "table_2_json", "table_1_exact_json", "figure_5_json"]
         + list(RUNS) + list(FITS) + ["adhesion"])


def _portable(text: str, folder: Path) -> str:
    """Paths of the temporary folder and of this checkout, and the time a file was written, replaced by
    placeholders."""
    text = re.sub(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?([+-]\d\d:\d\d|Z)?", "<time>", text)
    return text.replace(str(folder), "<tmp>").replace(str(INPUTS), "<inputs>")


def snapshot(name: str, folder: Path) -> str:
    return _portable(produce(name, folder), folder)


def make_inputs():
    """The fit data files in inputs/ (made once, with fixed seeds; kept in the repository)."""
    import numpy as np

    import tetherflow as tf
    from tetherflow.bonds import BellBond
    from tetherflow.inference import synthetic
    from tetherflow.inference.data import write_csv
    from tetherflow.inference.summary import write_summary_csv
    from tetherflow.inference.synthetic import sample_lifetime_means

    INPUTS.mkdir(exist_ok=True)
    bond = BellBond(k0_1_s=0.5, x_b_m=0.4e-9)
    f = np.array([5, 10, 20, 30]) * 1e-12
    write_csv(synthetic.sample_lifetimes(bond, f, 30, seed=1), INPUTS / "lifetimes.csv")
    write_csv(synthetic.sample_ramp(bond, np.array([100, 1000, 10000]) * 1e-12, 30, seed=2), INPUTS / "ramp.csv")
    write_summary_csv(sample_lifetime_means(bond, f, 25, seed=3), INPUTS / "lifetime_means.csv")
    sc_text = ('preset = "zakrisson2015"\n[cell]\nradius = "1 um"\n[flow]\nshear_rate = "1000 1/s"\n'
               '[tether]\nkind = "stiff"\nlength = "2 um"\n')
    (INPUTS / "detachment_scenario.toml").write_text(sc_text)
    from tetherflow import scenario_file

    sc = scenario_file.loads(sc_text).scenario
    det = synthetic.sample_detachment(BellBond(k0_1_s=0.01, x_b_m=0.7e-9), sc,
                                      np.array([100.0, 300.0, 1000.0, 3000.0]), 50, seed=4)
    write_csv(det, INPUTS / "detachment.csv")
    del tf


def main(argv):
    import tempfile

    if "--inputs" in argv or not (INPUTS / "lifetimes.csv").exists():
        make_inputs()
    names = [a for a in argv if not a.startswith("-")] or CASES
    for name in names:
        with tempfile.TemporaryDirectory() as d:
            text = snapshot(name, Path(d).resolve())
        (HERE / f"{name}.out").write_text(text)
        print(f"wrote {name}.out ({len(text)} bytes)")


if __name__ == "__main__":
    sys.path.insert(0, str(HERE.parent.parent / "src"))
    main(sys.argv[1:])
