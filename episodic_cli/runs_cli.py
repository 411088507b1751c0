"""`episodic runs`: the journals of the library's runs (run.journal), listed and shown."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from episodic_cli.clihelp import fail_with

runs_app = typer.Typer(help="The runs' journals: list them, show one.", no_args_is_help=True)

LibraryOption = Annotated[
    Path | None,
    typer.Option("--library", metavar="DIR", show_default=False,
                 help="The apps library (default: $EPISODIC_LIBRARY, else ./apps_library)."),
]


def _library(option: Path | None):  # noqa: ANN202 - Library, imported late for a fast start
    from episodic_cli.store.library import Library, resolve_root

    lib = Library(resolve_root(option))
    if not lib.exists():
        fail_with(lib.missing())
    return lib


@runs_app.command("list")
def runs_list(
    app: Annotated[str | None, typer.Option("--app", help="Only this app's runs.")] = None,
    library: LibraryOption = None,
    as_json: Annotated[bool, typer.Option("--json", help="One JSON document on stdout.")] = False,
) -> None:
    """Every run, oldest first: id, app, when it started, how it ended (or that it did not:
    resume it with `episodic run APP --headless --resume ID`)."""
    from episodic_cli.run.journal import runs_dir
    from episodic_cli.run.runs import list_runs

    lib = _library(library)
    runs = list_runs(lib, app)
    if as_json:
        typer.echo(json.dumps({"library": str(lib.root), "runs": [r.to_json() for r in runs]},
                              indent=2, ensure_ascii=False))
        return
    if not runs:
        typer.echo(f"no runs in {runs_dir(lib.root)}")
        return
    for r in runs:
        rev = f"r{r.revision}" if r.revision else "-"
        parts = f"{r.parts_done} parts" if r.parts_done is not None else ""
        again = f", resumed {r.resumes}x" if r.resumes else ""
        typer.echo(f"{r.id}  {r.app} {rev:<4}  {r.started}  {r.status:<10} {parts}{again}")


@runs_app.command("show")
def runs_show(
    run_id: Annotated[str, typer.Argument(metavar="ID", help="The run (`episodic runs list`).")],
    library: LibraryOption = None,
    as_json: Annotated[bool, typer.Option("--json", help="The journal's lines as JSON.")] = False,
) -> None:
    """A run's journal: its commands, states, exceptions, answers and saves, in order."""
    from episodic_cli.run.journal import JournalError, read_lines
    from episodic_cli.run.runs import find_run, show_lines

    lib = _library(library)
    try:
        path = find_run(lib, run_id)
    except JournalError as err:
        fail_with(str(err))
    if as_json:
        entries, _ = read_lines(path)
        typer.echo(json.dumps(entries, ensure_ascii=False))
        return
    typer.echo(f"run {run_id} ({path})")
    for line in show_lines(path):
        typer.echo(line)
