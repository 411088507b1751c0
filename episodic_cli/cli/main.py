"""The `episodic` command line's root: the Typer app every group is added to, and `main`, the
console script's entry point. Heavy modules (sim, TUI, learner) are imported inside commands so
that `--help` and light commands start fast."""


import copy
import os
import sys
from pathlib import Path
from typing import Annotated, NoReturn

import typer

from episodic_cli import __version__
from episodic_cli.cli import cell_serve, coerce, export, optimize, teach_run
from episodic_cli.cli.apps import apps_app
from episodic_cli.cli.completion import cell_files
from episodic_cli.cli.episodes import episodes_app
from episodic_cli.cli.help import conventional_help, fail_with, plugin_host
from episodic_cli.cli.plugins import plugins_app
from episodic_cli.cli.runs import runs_app

coerce.install()  # plain option values converted without importing pydantic

conventional_help()
app = typer.Typer(
    name="episodic",
    help="Teach a robot work cell a whole task from one demonstration, then run it.",
    no_args_is_help=True,
    # --install-completion / --show-completion: bash, zsh, fish (episodic_cli/cli/completion.py).
    add_completion=True,
    epilog="Plugins can add commands of their own: see `episodic plugins list`.",
    pretty_exceptions_enable=False,
    # Plain click help: rich's help formatter alone costs ~250 ms of startup on every --help.
    rich_markup_mode=None,
)
cells_app = typer.Typer(help="Validate and inspect cell files.", no_args_is_help=True)
app.add_typer(plugins_app, name="plugins")
app.add_typer(cells_app, name="cells")
app.add_typer(apps_app, name="apps")
app.add_typer(episodes_app, name="episodes")
app.add_typer(runs_app, name="runs")
export.register(apps_app)
optimize.register(apps_app)
teach_run.register(app)
cell_serve.register(app)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"episodic {__version__}")
        raise typer.Exit()


@app.callback()
def root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Show the version.")
    ] = False,
) -> None:
    """Teach a robot work cell a whole task from one demonstration, then run it."""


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


def only_the_named_command(root: typer.Typer, args: list[str]) -> typer.Typer:
    """``root`` with only the built-in command or group ``args`` starts with, when it names
    one (a copy: ``root`` itself keeps them all); else ``root``.

    Typer turns every command of the tree into its click object (reading each signature's
    annotations) before it parses a word of argv; a command line names one of them, so the
    rest is dropped first. What that command prints (its usage line, help, errors) does not
    change. The whole tree stays for anything else: the root's help, a word that names no
    command (click's "No such command" lists them), and shell completion, which may ask
    about any of them.
    """
    if not args or any(k.startswith("_EPISODIC_COMPLETE") for k in os.environ):
        return root
    name = args[0]
    commands = [c for c in root.registered_commands if c.name == name]
    groups = [g for g in root.registered_groups if g.name == name]
    if not (commands or groups):
        return root
    trimmed = copy.copy(root)
    trimmed.registered_commands, trimmed.registered_groups = commands, groups
    return trimmed


def main() -> NoReturn:
    """Console-script entry point: plugins may add commands before Typer parses argv."""
    from episodic_cli.cli.help import add_plugin_commands, wants_plugin_commands

    builtin = {c.name for c in app.registered_commands} | {g.name for g in app.registered_groups}
    if wants_plugin_commands(sys.argv[1:], {n for n in builtin if n}):
        add_plugin_commands(app)
        command = app
    else:
        command = only_the_named_command(app, sys.argv[1:])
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
