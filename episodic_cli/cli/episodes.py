"""`episodic episodes`: an app's recorded episodes, as the paper's state-trajectory table."""


import io
import os
import sys
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from episodic_cli.cli.help import fail_with, write_output
from episodic_cli.cli.options import AppArgument, LibraryOption, OutputOption

if TYPE_CHECKING:
    from episodic_cli.learn.trajectory import Trajectory
    from episodic_cli.store.app_file import App

episodes_app = typer.Typer(
    help="Show an app's recorded demonstrations and fixes.", no_args_is_help=True
)


class TableFormat(StrEnum):
    table = "table"
    csv = "csv"
    json = "json"


@episodes_app.command("show")
def episodes_show(
    name: AppArgument,
    episode: Annotated[
        str | None,
        typer.Argument(metavar="EPISODE", show_default=False,
                       help="An episode id or file (default: the app's first episode)."),
    ] = None,
    fmt: Annotated[
        TableFormat,
        typer.Option("--format", "-f", help="table (paged in a terminal), csv or json."),
    ] = TableFormat.table,
    output: OutputOption = None,
    library: LibraryOption = None,
) -> None:
    """An episode as the paper's state-trajectory table: one row per system state (SS0, RM0,
    GM0, …) with its time, every element's state, the command given and the ASM state it
    became."""
    from episodic_cli.cli.apps import open_library
    from episodic_cli.learn.episode import EpisodeError, read_episode
    from episodic_cli.learn.trajectory import trajectory
    from episodic_cli.store.library import LibraryError
    from episodic_cli.store.yamlio import FileError, FileErrors

    lib = open_library(library)
    try:
        app = lib.load(name)
        path = lib.app_dir(name) / pick_episode(app, episode)
        table = trajectory(read_episode(path), app.asm)
    except (LibraryError, FileError, FileErrors, EpisodeError) as err:
        fail_with(str(err))
    if fmt is TableFormat.csv:
        write_output(output, table.to_csv().encode())
    elif fmt is TableFormat.json:
        write_output(output, table.to_json(app.name).encode())
    else:
        show_table(app, table, output)


def pick_episode(app: "App", wanted: str | None) -> str:
    """The app's episode file named by id or file name; an unknown one lists the others."""
    from episodic_cli.store.library import LibraryError

    if not app.episodes:
        raise LibraryError(f"{app.name} has no recorded episode")
    if wanted is None:
        return app.episodes[0]
    for rel in app.episodes:
        if wanted in (rel, Path(rel).name, Path(rel).stem):
            return rel
    known = ", ".join(Path(e).stem for e in app.episodes)
    raise LibraryError(f"{app.name} has no episode {wanted!r} (episodes: {known})")


def show_table(app: "App", table: "Trajectory", output: Path | None) -> None:
    """A Rich table as wide as it needs: paged when stdout is a terminal, else printed."""
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"{app.name} · episode {table.episode}", title_justify="left",
              header_style="bold")
    for col in table.header():
        t.add_column(col, no_wrap=True, justify="right" if col.endswith("_s") else "left")
    for r in table.rows:
        t.add_row(r.index, r.type, f"{r.t_start:.2f}", f"{r.t_end:.2f}", r.command,
                  r.asm_state or "—", *r.states)
    # As wide as the table needs, not the terminal: the pager scrolls sideways (less -S)
    # instead of every column being squeezed to nothing.
    width = max(Console().width, Console(width=10_000).measure(t).maximum)
    if output is None and sys.stdout.isatty():
        console = Console(width=width)
        os.environ.setdefault("LESS", "-RS")  # colours, and long lines scroll sideways
        with console.pager(styles=True):
            console.print(t)
        return
    plain = Console(record=True, width=width, file=io.StringIO())
    plain.print(t)
    lines = plain.export_text(styles=False).splitlines()
    write_output(output, "".join(line.rstrip() + "\n" for line in lines).encode())
