"""The Typer application every command module registers on (kept apart so that no module imports a loop).

Help is plain text (``rich_markup_mode=None``): rich markup would read ``[pN]``, ``[bond]`` or ``[adhesion]`` in
a docstring as style tags and drop them. Usage errors of the parser (an option that does not exist, ``--seed 1.5``
for an integer, a missing argument) are one line ``error: ...`` with exit code 2 like every other bad input, not
click's usage box (:meth:`Group.main`).

The commands load lazily: :data:`COMMANDS` names the module of each, and the group imports a command's module
(which registers it, and imports what it needs) only when that command is run or the help lists them all, so
``tetherflow run`` does not import the sweep, fit or figure code (:meth:`Group.get_command`).
"""

from __future__ import annotations

import difflib
import importlib
import sys

import typer
from typer.core import TyperGroup

from .._cache import SIMULATING_COMMANDS as _SIMULATING
from ..validation import ParameterError
from ._common import STATE, Command, PlainHelp, argument_placeholder, show_compile_note

#: (``STATE``, ``Command`` and ``argument_placeholder`` live in :mod:`._common`, below the app; named here too.)
__all__ = ["COMMANDS", "STATE", "Command", "Group", "app", "argument_placeholder", "load_commands",
           "usage_error_line"]

#: The click exceptions typer raises (typer vendors its own click from 0.2x on; older ones use click's).
_click_exceptions = importlib.import_module(typer.BadParameter.__module__)


def _param_name(param) -> str | None:
    """How the user writes a parameter: its long option (``--seed``) or the argument's placeholder."""
    if param is None:
        return None
    opts = list(getattr(param, "opts", None) or ())
    if getattr(param, "param_type_name", "") == "option" and opts:
        longs = [o for o in opts if o.startswith("--")]
        return (longs or opts)[0]
    return param.metavar or (param.name or "").upper() or None


def _sentence(text: str) -> str:
    text = " ".join(str(text).split()).rstrip(".")
    return text[:1].lower() + text[1:] if text[:2] != text[:2].upper() else text


def usage_error_line(e, command: str | None = None) -> str:
    """One line for a click usage error: ``--seed = '1.5': input should be a valid integer ...``; a missing
    argument or option, an unknown option and extra arguments name what the user wrote, with where to look
    (``command``: the command given, when the error carries no context)."""
    ctx = getattr(e, "ctx", None)
    if ctx is not None and ctx.command_path and " " in ctx.command_path:
        command = ctx.command_path.split(" ", 1)[1]
    elif ctx is not None:
        command = None
    where = f" (tetherflow {command} -h shows the usage)" if command else " (tetherflow -h shows the commands)"
    name = _param_name(getattr(e, "param", None))
    if isinstance(e, _click_exceptions.MissingParameter):
        kind = getattr(e, "param_type", None) or "parameter"
        return f"{name or kind} is missing: it is required{where}"
    if isinstance(e, _click_exceptions.BadParameter):
        cause = e.__cause__
        errors = cause.errors() if hasattr(cause, "errors") else None  # typer's pydantic conversion
        msg = _sentence(e.message)
        if errors and "input" in errors[0] and name:
            return f"{name} = {errors[0]['input']!r}: {msg}"
        if name:
            return f"{name}: {msg}"
        return _sentence(e.format_message())
    return _sentence(e.format_message()) + (where if isinstance(e, _click_exceptions.UsageError) else "")


#: Command -> the module of tetherflow.cli whose import registers it, in the order ``tetherflow -h`` lists them.
COMMANDS = {
    "table": "paper", "simulate": "paper", "figure": "paper",
    "init": "scenario", "run": "scenario", "info": "scenario", "plot": "scenario", "presets": "scenario",
    "sweep": "sweep", "tracks": "tracks", "fit": "fit", "warmup": "warmup",
}


#: The commands that simulate, and so compile the kernels on a first run: they say so before loading the engine.
SIMULATING = _SIMULATING


def load_commands(names=None) -> None:
    """Import the modules registering the commands ``names`` (all of :data:`COMMANDS` by default) on :data:`app`."""
    for module in dict.fromkeys(COMMANDS[n] for n in (COMMANDS if names is None else names) if n in COMMANDS):
        importlib.import_module(f"{__package__}.{module}")


class Group(PlainHelp, TyperGroup):
    """The tetherflow command group (see :class:`PlainHelp`); its :meth:`main` makes every usage error one line;
    a command's module is imported when the command is looked up (:data:`COMMANDS`)."""

    def get_command(self, ctx, cmd_name):
        if cmd_name not in self.commands and cmd_name in COMMANDS:
            asks_help = any(a in ("-h", "--help") for a in getattr(self, "_given", ()))
            if cmd_name in SIMULATING and not (ctx.resilient_parsing or asks_help):  # a first run says so at once
                from .. import _cache

                show_compile_note()
                _cache.note_if_cold()
            load_commands([cmd_name])
            for name, cmd in typer.main.get_command(app).commands.items():  # the click commands of what is registered
                self.commands.setdefault(name, cmd)
        return super().get_command(ctx, cmd_name)

    def make_context(self, info_name, args, parent=None, **extra):
        try:
            return super().make_context(info_name, args, parent=parent, **extra)
        except KeyboardInterrupt:  # while the options convert (typer loads pydantic): one line, exit 130
            typer.echo("error: interrupted", err=True)
            raise typer.Exit(130) from None

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt:  # while a command's module loads or its options convert: one line, exit 130
            typer.echo("error: interrupted", err=True)  # (typer would exit 130 silently)
            raise typer.Exit(130) from None

    def resolve_command(self, ctx, args):
        try:
            return super().resolve_command(ctx, args)
        except _click_exceptions.UsageError as e:  # a mistyped command: suggest among all, loaded or not
            if args and "Did you mean" not in e.message:
                names = list(COMMANDS) + [n for n in self.commands if n not in COMMANDS]
                matches = difflib.get_close_matches(args[0], names)
                if matches:
                    e.message = f"{e.message.rstrip('.')}. Did you mean {', '.join(repr(m) for m in matches)}?"
            raise

    def list_commands(self, ctx):
        for name in COMMANDS:
            self.get_command(ctx, name)
        return [n for n in COMMANDS if n in self.commands] + [n for n in self.commands if n not in COMMANDS]

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        given = list(sys.argv[1:] if args is None else args)
        self._given = given
        command = next((a for a in given if a in self.commands or a in COMMANDS), None)
        try:
            rv = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except _click_exceptions.ClickException as e:
            if type(e).__name__ == "NoArgsIsHelpError":  # "tetherflow" alone prints the help
                e.show()
            else:
                typer.echo("error: " + usage_error_line(e, command), err=True)
            sys.exit(e.exit_code)
        except typer.Abort:
            typer.echo("error: aborted", err=True)
            sys.exit(1)
        except ParameterError as e:  # validation outside a command (e.g. while an option is converted)
            if STATE["debug"]:
                raise
            typer.echo("error: " + " ".join(str(e).split()), err=True)
            sys.exit(2)
        # without standalone mode typer returns the command's value, or the code of a typer.Exit
        sys.exit(rv if isinstance(rv, int) and not isinstance(rv, bool) else 0)


app = typer.Typer(
    cls=Group,
    name="tetherflow",
    help="Forces on, and bond survival of, a cell tethered to a wall in shear flow (Zakrisson et al. 2015).",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"]},
)

def _show_version(value: bool):
    if value:
        from .._version import __version__

        typer.echo(f"tetherflow {__version__}")
        raise typer.Exit(0)


@app.callback()
def _main(
    debug: bool = typer.Option(False, "--debug", metavar="", help="Show full tracebacks on errors."),
    version: bool = typer.Option(False, "--version", metavar="", callback=_show_version, is_eager=True,
                                 help="Print the version and exit."),
):
    """tetherflow: a tethered sphere in near-wall shear flow, its tether force and its bond's survival.

    Example: tetherflow table 1
    """
    STATE["debug"] = debug
    show_compile_note()  # "note: compiling ..." above the progress bar when numba compiles (a first run)
