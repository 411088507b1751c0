"""The `episodic` command line. Heavy modules (sim, TUI, learner) are imported inside commands
so that `--help` and light commands start fast."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, NoReturn

import typer

from episodic_cli import __version__, teach_run_cli
from episodic_cli.clihelp import fail_with, plugin_host

app = typer.Typer(
    name="episodic",
    help="Teach a robot work cell a whole task from one demonstration, then run it.",
    no_args_is_help=True,
    add_completion=False,
    epilog="Plugins can add commands of their own: see `episodic plugins list`.",
    pretty_exceptions_enable=False,
    # Plain click help: rich's help formatter alone costs ~250 ms of startup on every --help.
    rich_markup_mode=None,
)
plugins_app = typer.Typer(help="List, install and create element plugins.", no_args_is_help=True)
cells_app = typer.Typer(help="Validate and inspect cell files.", no_args_is_help=True)
app.add_typer(plugins_app, name="plugins")
app.add_typer(cells_app, name="cells")
teach_run_cli.register(app)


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


@plugins_app.command("list")
def plugins_list(
    as_json: Annotated[bool, typer.Option("--json", help="One JSON document on stdout.")] = False,
) -> None:
    """Show installed plugins: distribution, version, element kinds, and errors."""
    host = plugin_host()
    rows = [
        {
            "name": p.name,
            "distribution": p.distribution,
            "version": p.version,
            "kinds": list(p.kinds),
            "error": p.error,
            "disabled": p.disabled,
        }
        for p in host.plugins
    ]
    if as_json:
        typer.echo(json.dumps({"plugins": rows}, indent=2))
        return
    if not rows:
        typer.echo("no plugins installed (element kinds come from plugins: see docs/plugins.md)")
        return
    name_w = max(12, *(len(r["name"]) for r in rows))
    dist_w = max(len(r["distribution"]) for r in rows)
    version_w = max(8, *(len(r["version"]) for r in rows))
    for r in rows:
        status = "disabled" if r["disabled"] else ("BROKEN" if r["error"] else "ok")
        kinds = ", ".join(r["kinds"]) or "-"
        typer.echo(
            f"{r['name']:<{name_w}} {r['distribution']:<{dist_w}} {r['version']:<{version_w}} "
            f"{status:<8} kinds: {kinds}"
        )
        if r["error"]:
            typer.echo(f"{'':<{name_w}} error: {r['error']}")


@cells_app.command("validate")
def cells_validate(
    files: Annotated[
        list[Path], typer.Argument(help="Cell files (YAML).", show_default=False, metavar="FILE")
    ],
) -> None:
    """Check cell files; report every problem as file:line:col."""
    from episodic_cli.store.cell_file import load_cell
    from episodic_cli.store.yamlio import FileError, FileErrors

    host = plugin_host()
    bad = False
    for f in files:
        try:
            cell = load_cell(str(f), host.kinds)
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
        Path, typer.Argument(help="A cell file (YAML).", show_default=False, metavar="FILE")
    ],
) -> None:
    """Show a cell: its elements, their kinds, states (active marked *) and commands."""
    from episodic_cli.cellview import describe_cell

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


def main() -> NoReturn:
    """Console-script entry point: plugins may add commands before Typer parses argv."""
    from episodic_cli.clihelp import add_plugin_commands, wants_plugin_commands

    builtin = {c.name for c in app.registered_commands} | {
        g.name for g in app.registered_groups
    }
    if wants_plugin_commands(sys.argv[1:], {n for n in builtin if n}):
        add_plugin_commands(app)
    try:
        app()
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        sys.exit(130)
    sys.exit(0)
