"""What `episodic teach --headless` and `episodic learn` print: what was learned, whether it
reproduces the demonstration, what was saved or replaced, and how to go on when it was not."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import typer

from episodic_cli.run.teaching import Checked, NotSaved
from episodic_cli.store.library import Library, LibraryError
from episodic_cli.store.recordings import PARTIAL, recover


def _shape(app: Any) -> str:
    states = len(app.asm.states)
    branches = sum(1 for st in app.asm.states if len(app.asm.successors(st.id)) > 1)
    return f"{states} states, {branches} branch point(s)"


def _saved(lib: Library, name: str) -> str:
    """Where the app was saved, as which revision and why: "saved r3 to PATH (what)"."""
    rev = next((r for r in reversed(lib.history(name)) if r.current), None)
    if rev is None:
        return f"saved to {lib.app_path(name)}"
    return f"saved r{rev.rev} to {lib.app_path(name)} ({rev.what})"


def report_saved(lib: Library, app: Any, replaces: str | None) -> None:
    from episodic_cli.store.asm_render import render

    typer.echo(f"learned {app.name}: {_shape(app)}, {_saved(lib, app.name)}")
    typer.echo(f"checked: it reproduces its {len(app.episodes)} episode(s)")
    if replaces:
        typer.echo(f"(this {replaces}; --add adds a demonstration instead)")
    typer.echo(render(app, "tree"))


def report_learned(lib: Library, checked: Checked, saved: Path | None) -> None:
    app = checked.app
    where = _saved(lib, app.name) if saved is not None else "unchanged"
    typer.echo(f"learned {app.name}: {_shape(app)} from {len(app.episodes)} episode(s), {where}")
    if checked.ok:
        typer.echo(f"checked: it reproduces its {len(app.episodes)} episode(s)")
    else:
        typer.echo(f"saved although {checked.summary()} (--force):", err=True)
        for line in checked.findings():
            typer.echo(f"  {line}", err=True)


def report_not_saved(lib: Library, name: str, exc: NotSaved, cell: Any) -> None:
    checked = exc.checked
    typer.echo(f"NOT saved: {checked.summary()}", err=True)
    for line in checked.findings():
        typer.echo(f"  {line}", err=True)
    kept = " ".join(exc.recordings)
    typer.echo(f"the recording is kept in {lib.app_dir(name)} ({kept}); to save the app as it "
               f"is: episodic learn {name} {kept} --cell {cell.path} --force", err=True)


def adopt_episodes(lib: Library, name: str, episodes: Sequence[str]) -> list[str]:
    """The app's references (`episodes/<file>`) of the episodes given on the command line:
    the app's own by name, others copied in, recordings cut short recovered first."""
    refs = []
    folder = lib.app_dir(name)
    for e in episodes:
        own = folder / (e if e.startswith("episodes/") else f"episodes/{Path(e).name}")
        path = own if own.exists() else Path(e)
        if not path.exists():
            raise LibraryError(f"{e}: no such episode (in {folder / 'episodes'} or as a path)")
        if path.name.endswith(PARTIAL):
            path = recover(path)
            typer.echo(f"recovered {path.name}: the recording had been cut short", err=True)
        refs.append(lib.add_episode(name, path))
    return refs
