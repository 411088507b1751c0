"""The `episodic` command line's root: the Typer app every group is added to, and `main`, the
console script's entry point. Heavy modules (sim, TUI, learner) are imported inside commands so
that `--help` and light commands start fast."""


import functools
import os
import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Annotated, NoReturn

import typer

from episodic_cli import __version__
from episodic_cli.cli import coerce
from episodic_cli.cli.completion import cell_files
from episodic_cli.cli.help import conventional_help, fail_with, plugin_host

coerce.install()  # plain option values converted without importing pydantic

conventional_help()
cells_app = typer.Typer(help="Validate and inspect cell files.", no_args_is_help=True)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"episodic {__version__}")
        raise typer.Exit()


def root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Show the version.")
    ] = False,
) -> None:
    """Teach a robot work cell a whole task from one demonstration, then run it."""


# Each built-in command or group, and what adds it to a root app: its module is imported only
# when the command line needs it (the root's help needs them all).
def _add_plugins(to: typer.Typer) -> None:
    from episodic_cli.cli.plugins import plugins_app

    to.add_typer(plugins_app, name="plugins")


def _add_cells(to: typer.Typer) -> None:
    to.add_typer(cells_app, name="cells")


@functools.cache
def _apps_group() -> typer.Typer:
    from episodic_cli.cli import export, optimize
    from episodic_cli.cli.apps import apps_app

    export.register(apps_app)  # once per process: the group is one object
    optimize.register(apps_app)
    return apps_app


def _add_apps(to: typer.Typer) -> None:
    to.add_typer(_apps_group(), name="apps")


def _add_episodes(to: typer.Typer) -> None:
    from episodic_cli.cli.episodes import episodes_app

    to.add_typer(episodes_app, name="episodes")


def _add_runs(to: typer.Typer) -> None:
    from episodic_cli.cli.runs import runs_app

    to.add_typer(runs_app, name="runs")


def _add_teach_run(to: typer.Typer) -> None:
    from episodic_cli.cli import teach_run

    teach_run.register(to)


def _add_cell(to: typer.Typer) -> None:
    from episodic_cli.cli import cell_serve

    cell_serve.register(to)


BUILTIN: dict[str, Callable[[typer.Typer], None]] = {
    "plugins": _add_plugins, "cells": _add_cells, "apps": _add_apps, "episodes": _add_episodes,
    "runs": _add_runs, "teach": _add_teach_run, "learn": _add_teach_run, "run": _add_teach_run,
    "cell": _add_cell,
}


def build(names: Iterable[str] | None = None) -> typer.Typer:
    """A root app with the built-in commands and groups ``names`` (default: all of them)."""
    top = typer.Typer(
        name="episodic",
        help="Teach a robot work cell a whole task from one demonstration, then run it.",
        no_args_is_help=True,
        # --install-completion / --show-completion: bash, zsh, fish (cli/completion.py).
        add_completion=True,
        epilog="Plugins can add commands of their own: see `episodic plugins list`.",
        pretty_exceptions_enable=False,
        # Plain click help: rich's help formatter alone costs ~250 ms on every --help.
        rich_markup_mode=None,
    )
    top.callback()(root)
    asked = None if names is None else set(names)
    wanted = BUILTIN if asked is None else [n for n in BUILTIN if n in asked]
    for add in dict.fromkeys(BUILTIN[n] for n in wanted):  # teach, learn, run: one adder
        add(top)
    return top


def __getattr__(name: str) -> typer.Typer:
    """``app``: the whole tree (tests and tools import it), built on first use."""
    if name == "app":
        whole = globals()["app"] = build()
        return whole
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@cells_app.command("validate")
def cells_validate(
    files: Annotated[
        list[Path], typer.Argument(help="Cell files (YAML).", show_default=False, metavar="FILE",
                                   autocompletion=cell_files)
    ],
) -> None:
    """Check cell files (the layout, and that the plugins can set every element up); report
    every problem as file:line:col."""
    from episodic_cli.store.cell_file import load_checked_cell
    from episodic_cli.store.yamlio import FileError, FileErrors

    host = plugin_host()
    bad = False
    for f in files:
        try:
            cell = load_checked_cell(str(f), host.kinds)
        except (FileError, FileErrors) as exc:
            typer.echo(str(exc), err=True)
            bad = True
            continue
        n = len(cell.elements)
        typer.echo(f"{f}: ok ({n} {'entry' if n == 1 else 'entries'})")
    if bad:
        raise typer.Exit(2)


@cells_app.command("show")
def cells_show(
    file: Annotated[
        Path, typer.Argument(help="A cell file (YAML).", show_default=False, metavar="FILE",
                             autocompletion=cell_files)
    ],
) -> None:
    """Show a cell: its elements, their kinds, states (active marked *) and commands."""
    from episodic_cli.cli.cell_text import describe_cell

    host = plugin_host()
    cell = load_cell_or_exit(file, host)
    typer.echo(describe_cell(cell, host.kinds))


def load_cell_or_exit(file: Path, host: object) -> object:
    from episodic_cli.store.cell_file import load_cell
    from episodic_cli.store.yamlio import FileError, FileErrors

    try:
        return load_cell(str(file), host.kinds)  # type: ignore[attr-defined]
    except (FileError, FileErrors) as exc:
        fail_with(str(exc))


def only_the_named_command(args: list[str]) -> typer.Typer:
    """A root app with only the built-in command or group ``args`` starts with, when it names
    one; else with them all.

    Typer turns every command of the tree into its click object (reading each signature's
    annotations) before it parses a word of argv, and each group's module costs its import;
    a command line names one of them, so only that one is built. What it prints (its usage
    line, help, errors) does not change. The whole tree is built for anything else: the
    root's help, a word that names no command (click's "No such command" lists them), and
    shell completion, which may ask about any of them.
    """
    if not args or args[0] not in BUILTIN or any(
            k.startswith("_EPISODIC_COMPLETE") for k in os.environ):
        return build()
    top = build([args[0]])
    top.registered_commands = [c for c in top.registered_commands if c.name == args[0]]
    return top


def main() -> NoReturn:
    """Console-script entry point: plugins may add commands before Typer parses argv."""
    from episodic_cli.cli.help import add_plugin_commands, wants_plugin_commands

    if wants_plugin_commands(sys.argv[1:], set(BUILTIN)):
        command = build()
        add_plugin_commands(command)
    else:
        command = only_the_named_command(sys.argv[1:])
    try:
        command()
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        sys.exit(130)
    except Exception as exc:
        # The library refusing a write mid-command (disk full, made read-only meanwhile) is
        # the user's to fix: a message, not a traceback. Imported here: not on the start path.
        from episodic_cli.store.library import LibraryError

        if isinstance(exc, LibraryError):
            typer.echo(f"episodic: {exc}", err=True)
            sys.exit(2)
        # A plugin refusing to set up an element of the cell (a YuMi home the arm cannot
        # take) when a command builds the world: the cell file's error, at that element.
        sim_error = getattr(sys.modules.get("episodic_cli.cell.errors"), "SimError", None)
        if sim_error is not None and isinstance(exc, sim_error):
            typer.echo(exc.located(), err=True)
            sys.exit(2)
        raise
    sys.exit(0)


def console() -> NoReturn:
    """The `episodic` console script: `main`, its first garbage collection put off while the
    command starts (cli/gc_window.py), then the process ends without the interpreter's
    teardown when nothing is left running (cli/leave.py); `main` itself raises SystemExit, as
    tests and embedders expect."""
    from episodic_cli.cli.gc_window import hold_off
    from episodic_cli.cli.leave import run_then_leave

    hold_off()  # no garbage collection over what a command builds at its start (gc_window)
    run_then_leave(main)
