"""What every command shares: one-line errors and exit codes, the command class, progress bars, JSON output.

It imports nothing of the app (:mod:`._app`, which imports it): the command modules register on the app with
:func:`command`.

Exit codes: 0 success; 1 a file could not be written or read, or the run failed outside the model; 2 bad input
(nothing was computed or written); 3 the result is invalid (the run failed numerically or left a model's range
grossly: see ``tetherflow info``); 130 interrupted.
"""

from __future__ import annotations

import errno
import functools
import logging
import sys

import typer
from typer.core import TyperCommand

from .._util import json_text
from ..validation import ParameterError

EXIT_IO = 1
EXIT_INPUT = 2
EXIT_INVALID = 3
EXIT_INTERRUPTED = 130

#: Process-wide CLI state: --debug shows tracebacks instead of one-line errors (set by the app's callback).
STATE = {"debug": False}


class PlainHelp:
    """The ``-h/--help`` flag shown as a plain flag (no ``<bool>`` type column), like every other flag here."""

    def get_help_option(self, ctx):
        opt = super().get_help_option(ctx)
        if opt is not None:
            opt.metavar = ""
        return opt


def argument_placeholder(param) -> str:
    """An argument as the usage line shows it: ``SCENARIO.toml`` (required), ``[PATH]`` (optional),
    ``RESULT.nc...`` (one or more), as in the README (typer would write ``{SCENARIO.toml}``)."""
    name = param.metavar or (param.name or "").upper()
    if param.nargs != 1 and not name.endswith("..."):
        name += "..."
    return name if param.required else f"[{name}]"


class Command(PlainHelp, TyperCommand):
    """A tetherflow command (see :class:`PlainHelp`); its usage line names arguments as
    :func:`argument_placeholder` does."""

    def collect_usage_pieces(self, ctx):
        pieces = [self.options_metavar] if self.options_metavar else []
        for p in self.get_params(ctx):
            if getattr(p, "param_type_name", "") == "argument":
                pieces.append(argument_placeholder(p))
        return pieces


def fail(msg: str, code: int = EXIT_INPUT):
    """Print ``error: <msg>`` (one line) on stderr and exit with ``code``."""
    typer.echo("error: " + " ".join(str(msg).split()), err=True)
    raise typer.Exit(code)


def os_message(e: OSError) -> str:
    """A one-line description of an OSError (what, and on which file)."""
    what = e.strerror or str(e) or type(e).__name__
    name = getattr(e, "filename", None)
    if not name and e.errno == errno.ENOSPC:  # (the room check's message names the files)
        return what
    return f"cannot write or read {str(name)!r}: {what}" if name else f"input/output error: {what}"


def errors_to_exit_codes(fn):
    """Decorate a command: a ParameterError is ``error: ...`` with exit code 2, an OSError exit code 1, Ctrl-C
    exit code 130, always one line (``tetherflow --debug`` shows the traceback instead)."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except typer.Exit:
            raise
        except ParameterError as e:
            if STATE["debug"]:
                raise
            fail(str(e), EXIT_INPUT)
        except OSError as e:
            if STATE["debug"]:
                raise
            fail(os_message(e), EXIT_IO)
        except KeyboardInterrupt:
            if STATE["debug"]:
                raise
            fail("interrupted", EXIT_INTERRUPTED)

    return wrapper


def command(app, name: str | None = None):
    """Register ``fn`` on ``app`` as a command, wrapped by :func:`errors_to_exit_codes`."""

    def deco(fn):
        wrapped = errors_to_exit_codes(fn)
        app.command(name, cls=Command)(wrapped)
        return wrapped

    return deco


def write_pair(out, csv_path, write_nc, write_csv) -> list[str]:
    """Write the result file ``out`` (``write_nc(out)``) and, when ``csv_path`` is given, the CSV beside it
    (``write_csv(csv_path)``): both or neither, the room for both checked before either is written
    (:func:`tetherflow._io.together`); an OSError becomes one line with exit code 1. Returns the paths written."""
    from .._io import together

    with together():
        write_nc(out)
        if csv_path is not None:
            try:
                write_csv(csv_path)
            except OSError as e:  # (nothing is written: the block writes both files at its end, or neither)
                fail(f"cannot write {str(csv_path)!r}: {e.strerror or e} ({out} not written either)", EXIT_IO)
    return [str(out)] + ([str(csv_path)] if csv_path is not None else [])


def progress_wanted() -> bool:
    """Progress bars go to stderr, only when it is a terminal."""
    return sys.stderr.isatty()


class _CompileNote(logging.Handler):
    """Shows the compile note of :mod:`tetherflow._jit` as one line ``note: ...`` on stderr, above any progress
    bar (tqdm.write), where progress is shown (stderr a terminal); elsewhere it is dropped, so that a script reading
    stderr sees only the one-line errors."""

    def emit(self, record):
        if not progress_wanted():
            return
        from tqdm import tqdm

        tqdm.write("note: " + " ".join(record.getMessage().split()), file=sys.stderr)


def show_compile_note():
    """Route the compile note (logger ``tetherflow.jit``) to :class:`_CompileNote` (once per process)."""
    log = logging.getLogger("tetherflow.jit")
    if not any(isinstance(h, _CompileNote) for h in log.handlers):
        log.addHandler(_CompileNote())


def to_json(obj) -> str:
    """One JSON object, strict: an undefined number (NaN, infinite) is ``null`` (:func:`tetherflow._util.json_text`)."""
    return json_text(obj)


class Phases:
    """A tqdm bar over the phases of a command (on stderr, only when wanted); the current phase is its label."""

    def __init__(self, phases, enabled: bool, unit: str = "phase"):
        self.phases = list(phases)
        self.bar = None
        if enabled:
            from .._progress import bar  # (its clock ticks while numba compiles, and it says so)

            self.bar = bar(total=len(self.phases), desc=self.phases[0], leave=False, unit=unit,
                           bar_format="{desc:<24} {bar:20} {n_fmt}/{total_fmt} [{elapsed}]")

    def __enter__(self):
        return self

    def next(self):
        if self.bar is not None:
            self.bar.update(1)
            if self.bar.n < len(self.phases):
                self.bar.set_description_str(self.phases[self.bar.n])

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.close()


class TimeBar:
    """A tqdm bar of the simulated time of one run (on stderr, only when wanted): ``callback(fraction)`` is the
    progress callable of :func:`tetherflow.simulate`. A second pass (Richardson extrapolation runs the scenario
    again at half the step) restarts the bar with the label "refining". Its clock ticks while numba compiles the
    kernels (labelled "compiling", :mod:`tetherflow._progress`)."""

    def __init__(self, enabled: bool, label: str = "simulating"):
        self.bar = None
        self.last = 0.0
        if enabled:
            from .._progress import bar

            self.bar = bar(total=1000, desc=label, leave=False,
                           bar_format="{desc:<24} {bar:20} {percentage:3.0f}% of the time limit [{elapsed}]")

    def callback(self, fraction: float):
        if self.bar is None:
            return
        if fraction < self.last - 1e-9:
            self.bar.reset()
            self.bar.set_description_str("refining")
        self.last = fraction
        self.bar.n = int(1000 * min(max(fraction, 0.0), 1.0))
        self.bar.refresh()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.close()


#: Display units of parameters in listings (tetherflow presets, a bond of your own in run/info): quantity kind ->
#: (unit, factor from SI).
DISPLAY_UNITS = {"length": ("nm", 1e9), "rate": ("1/s", 1.0), "force": ("pN", 1e12), "stiffness": ("pN/um", 1e6),
                 "velocity": ("nm/s", 1e9), "energy": ("pN*nm", 1e21), "temperature": ("K", 1.0)}


def display(v, kind) -> str:
    """A value in SI (number, list or matrix) in the display unit of its kind (:data:`DISPLAY_UNITS`)."""
    import numpy as np

    unit, fac = DISPLAY_UNITS.get(kind, ("", 1.0))
    if kind == "stiffness" and max(np.abs(np.asarray(v, dtype=float)).ravel(), default=0) >= 1e-3:
        unit, fac = "pN/nm", 1e3

    def num(x):
        if isinstance(x, list | tuple):
            return "[" + ", ".join(num(y) for y in x) + "]"
        return f"{x * fac:.4g}"

    return f"{num(v)} {unit}" if unit else num(v)


def bond_parameters(bond) -> str:
    """A bond's parameters as its scenario-file keys in display units: ``k0 = 0.01 1/s, x_b = 0.5 nm``."""
    from ..bonds import BOND_KEYS, bond_to_dict

    d = bond_to_dict(bond)
    out = []
    for key, (fld, qkind) in BOND_KEYS.get(bond.kind, {}).items():
        if fld in d:
            v = d[fld]
            out.append(f"{key} = {v if isinstance(v, str) else display(v, qkind.split(':')[-1])}")
    return ", ".join(out)


def bond_description(bond, how: str | None = None) -> str:
    """The ``bond`` line of run and info: a preset as ``fimh_mannose (markov, preset fimh_mannose) [synthetic]``;
    a bond of the user's own (provenance ``user``) with its parameters, ``bell, your own: k0 = 0.01 1/s, ...``
    (not ``bell (bell) [user]``)."""
    if bond.provenance == "user" and (how is None or how.startswith("user-defined")):
        own = f"your own: {bond_parameters(bond)}"
        return f"{bond.kind} bond, {own}" if bond.name == bond.kind else f"{bond.name} ({bond.kind} bond, {own})"
    return f"{bond.name} ({bond.kind}{', ' + how if how else ''}) [{bond.provenance}]"


def duration(t_s: float) -> str:
    """A time in friendly units (us, ms, s)."""
    if not (t_s == t_s):  # NaN
        return "nan"
    if abs(t_s) < 1e-3:
        return f"{t_s * 1e6:.4g} us"
    if abs(t_s) < 1:
        return f"{t_s * 1e3:.4g} ms"
    return f"{t_s:.4g} s"
