"""`episodic apps optimize`: an optimised revision of a learned app, checked in the sim first.

The learned app stays what `episodic run APP` runs: the optimised ASM is saved as a new
revision of the app that is not made current, until the user chooses it (`episodic apps use
APP REV`; `apps revert` goes back). `--as NAME` saves it as an app of its own instead, to run
the two side by side.
"""


from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from episodic_cli.cli.help import fail_with, plugin_host
from episodic_cli.cli.options import LibraryOption

if TYPE_CHECKING:
    from episodic_cli.model.cell import Cell
    from episodic_cli.store.app_file import App
    from episodic_cli.store.library import Library, SavedRevision

def register(apps_app: typer.Typer) -> None:
    apps_app.command("optimize")(apps_optimize)


def apps_optimize(
    name: Annotated[str, typer.Argument(metavar="APP", help="The app's name.", show_default=False)],
    save_as: Annotated[
        str | None,
        typer.Option("--as", metavar="NAME", show_default=False,
                     help="Save the optimised app as an app of its own, NAME (default: a "
                     "revision of APP that is not made current; `apps use` chooses it)."),
    ] = None,
    cell: Annotated[
        Path | None, typer.Option("--cell", help="Check on another cell (default: the app's).")
    ] = None,
    library: LibraryOption = None,
) -> None:
    """Make a faster revision of an app: overlap what its demonstrations show to be
    independent, check it in the sim, say what changed. Exit 1 when nothing can be changed
    safely."""
    from episodic_cli.cli.apps import load_cell, open_library
    from episodic_cli.store.library import LibraryError, check_name
    from episodic_cli.store.yamlio import FileError, FileErrors

    lib = open_library(library)
    try:
        if save_as is not None:
            check_name(save_as)
        app = lib.load(name)
        c = load_cell(cell) if cell is not None else load_cell(lib.cell_path(app))
    except (LibraryError, FileError, FileErrors) as err:
        fail_with(str(err))
    code = optimize_saved(lib, app, c, save_as)
    if code:
        raise typer.Exit(code)


def optimize_saved(lib: "Library", app: "App", cell: "Cell", save_as: str | None = None) -> int:
    """Optimise a saved app, check it in the sim, print what changed and save it: as a
    revision of the app, not made current, or as the app `save_as`. Returns the exit code
    (1: refused, with the reasons on stderr). `learn --optimize` calls it too."""
    from episodic_cli.learn.episode import EpisodeError, read_episode
    from episodic_cli.learn.optimize import is_optimized
    from episodic_cli.run.optimize_check import optimize_app
    from episodic_cli.store.library import LibraryError
    from episodic_cli.store.yamlio import FileError, FileErrors

    if save_as == app.name:
        fail_with(f"--as {save_as}: that is the app itself; without --as the optimised app is "
                  "saved as a revision of it that is not made current")
    try:
        if save_as is not None and save_as in lib.names() and not is_optimized(
                lib.load(save_as).asm):
            fail_with(f"{save_as}: a learned app of that name exists; choose another name "
                      "(--as NAME)")
    except (LibraryError, FileError, FileErrors) as err:
        fail_with(f"{save_as} exists and cannot be read, so it is not replaced: {err}")
    try:
        episodes = [read_episode(lib.app_dir(app.name) / e) for e in app.episodes]
    except EpisodeError as err:
        fail_with(str(err))
    if not any(ep.fix is None for ep in episodes):
        typer.echo(f"{app.name} has no demonstration to check an optimisation against",
                   err=True)
        return 1
    out = optimize_app(app, episodes, cell, plugin_host().kinds, save_as or app.name)
    for change in out.changes:
        typer.echo(f"changed: {change.text}")
    for kept in out.kept:
        typer.echo(f"kept:    {kept.text}")
    if out.app is None:
        typer.echo(f"{app.name} was not optimised:", err=True)
        for p in out.problems:
            typer.echo(f"  {p}", err=True)
        return 1
    demos = sum(1 for ep in episodes if ep.fix is None)
    typer.echo(f"checked: {demos} demonstration(s) replayed in the sim with the same element "
               "states; every part of a full batch ends where the learned app puts it")
    if out.before and out.after and out.before.cycle_s and out.after.cycle_s:
        typer.echo(f"cycle:   {out.before.cycle_s:.2f} s → {out.after.cycle_s:.2f} s "
                   f"({out.after.cycle_s / out.before.cycle_s:.2f}×)")
    what = f"optimize: {len(out.changes)} change(s)"
    try:
        if save_as is None:
            saved = save_revision(lib, out.app, what)
        else:
            where = save_optimized(lib, app, out.app, what)
    except (LibraryError, ValueError) as err:
        fail_with(str(err))
    if save_as is None:
        rev = saved.revision.rev
        typer.echo(f"saved:   {app.name} r{rev} (not current) to {saved.path}; "
                   f"`episodic apps use {app.name} {rev}` runs it from then on, "
                   f"`episodic run {app.name}` still runs the learned app")
    else:
        typer.echo(f"saved:   {where}; `episodic run {save_as}` runs it, "
                   f"`episodic run {app.name}` still runs the learned app")
    return 0


def save_revision(lib: "Library", optimized: "App", what: str) -> "SavedRevision":
    """The optimised app as the app's next revision, not made current (the default)."""
    from dataclasses import replace

    return lib.save_revision(replace(optimized, updated=_now()), who="optimize", what=what,
                             make_current=False)


def save_optimized(lib: "Library", original: "App", optimized: "App", what: str) -> Path:
    """The optimised app as an app of its own (`--as NAME`), with the original's episodes."""
    from dataclasses import replace

    for e in original.episodes:
        lib.add_episode(optimized.name, lib.app_dir(original.name) / e)
    now = _now()
    return lib.save(replace(optimized, created=now, updated=now), who="optimize", what=what)


def _now() -> str:
    from datetime import UTC, datetime

    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
