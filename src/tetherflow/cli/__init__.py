"""The command line, thin: parse, validate, call the API, print or save.

One module per command group (:mod:`.paper`: table, figure, simulate; :mod:`.scenario`: init, run, info, plot,
presets; :mod:`.sweep`: sweep; :mod:`.tracks`: tracks; :mod:`.fit`: fit;
:mod:`.warmup`: warmup), each registering on the one app of :mod:`._app`; :mod:`._common` turns errors into
one-line messages and exit codes (see its docstring).

The ``tetherflow`` command imports only the module of the command it runs (:data:`._app.COMMANDS`), and
``tetherflow --version`` not even typer; ``tetherflow.cli.app`` (for typer's test runner) is the app with every
command registered.
"""

from __future__ import annotations

import logging
import signal
import sys

__all__ = ["app", "main"]


def __getattr__(name):
    """``app``, ``STATE`` and ``Command`` of :mod:`._app`, with every command registered (PEP 562)."""
    if name not in ("app", "STATE", "Command"):
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from . import _app

    _app.load_commands()
    return getattr(_app, name)


class EarlyNote(logging.Handler):
    """The compile note, logged before typer and the command's module load (:func:`_note_if_cold`), as one line
    ``note: ...`` on stderr where it is a terminal (as :class:`._common._CompileNote`, which replaces it)."""

    def emit(self, record):
        if sys.stderr.isatty():
            sys.stderr.write("note: " + " ".join(record.getMessage().split()) + "\n")
            sys.stderr.flush()


def _note_if_cold(args):
    """A command that simulates, run with an empty kernel cache: say so at once (tetherflow._cache.note_if_cold)."""
    from .._cache import SIMULATING_COMMANDS, note_if_cold

    command = next((a for a in args if not a.startswith("-")), None)
    if command in SIMULATING_COMMANDS and not any(a in ("-h", "--help") for a in args):
        log = logging.getLogger("tetherflow.jit")
        handler = EarlyNote()
        log.addHandler(handler)
        try:
            note_if_cold()
        finally:
            log.removeHandler(handler)


def main(argv=None):
    """Entry point of the ``tetherflow`` command."""
    args = sys.argv[1:] if argv is None else list(argv)
    if args == ["--version"]:  # (answered before typer and the package load: the commonest check of an install)
        from .._version import __version__

        sys.stdout.write(f"tetherflow {__version__}\n")
        return 0
    _note_if_cold(args)
    import typer

    from ..validation import ParameterError
    from ._app import STATE, app

    if hasattr(signal, "SIGXFSZ"):  # a file-size limit (ulimit -f) is then an OSError, not a killed process
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    # Ctrl-C (SIGINT) always stops a command with one line and exit code 130, also where the shell started it
    # with SIGINT ignored (a background job of a script): the commands turn KeyboardInterrupt into that
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        app(args=argv, standalone_mode=True)
    except ParameterError as e:  # validation outside a command (e.g. while typer converts an option)
        if STATE["debug"]:
            raise
        typer.echo("error: " + " ".join(str(e).split()), err=True)
        sys.exit(2)
