"""The Typer application every command module registers on (kept apart so that no module imports a loop)."""

from __future__ import annotations

import typer
from typer.core import TyperCommand, TyperGroup


class _PlainHelp:
    """The ``-h/--help`` flag shown as a plain flag (no ``<bool>`` type column), like every other flag here."""

    def get_help_option(self, ctx):
        opt = super().get_help_option(ctx)
        if opt is not None:
            opt.metavar = ""
        return opt


class Command(_PlainHelp, TyperCommand):
    """A tetherflow command (see :class:`_PlainHelp`)."""


class Group(_PlainHelp, TyperGroup):
    """The tetherflow command group (see :class:`_PlainHelp`)."""


app = typer.Typer(
    cls=Group,
    name="tetherflow",
    help="Forces on, and bond survival of, a cell tethered to a wall in shear flow (Zakrisson et al. 2015).",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)

#: Process-wide CLI state: --debug shows tracebacks instead of one-line errors.
STATE = {"debug": False}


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
