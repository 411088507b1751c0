"""`episodic apps`: list the apps library (and which apps a cell can run), show an app's ASM.

Every failure is a message on stderr and exit 2, never a traceback: a damaged app is listed with
its error, an unknown one names the apps there are.
"""


from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from episodic_cli.cli.help import fail_with, plugin_host, write_output
from episodic_cli.cli.options import AppArgument, LibraryOption, OutputOption

if TYPE_CHECKING:
    from episodic_cli.model.cell import Cell
    from episodic_cli.store.library import AppSummary, Library

apps_app = typer.Typer(
    help="List the learned apps and show their state machines.", no_args_is_help=True
)



class Format(StrEnum):
    tree = "tree"
    mermaid = "mermaid"
    dot = "dot"
    json = "json"
    svg = "svg"
    png = "png"


def open_library(option: Path | None) -> "Library":
    """The library chosen by --library, $EPISODIC_LIBRARY or the default."""
    from episodic_cli.store.library import Library, resolve_root

    return Library(resolve_root(option))


@apps_app.command("list")
def apps_list(
    cell: Annotated[
        Path | None,
        typer.Option(
            "--cell",
            metavar="CELL",
            help="A cell file (or the name of one in cells/): which apps can it run?",
            show_default=False,
        ),
    ] = None,
    library: LibraryOption = None,
    as_json: Annotated[bool, typer.Option("--json", help="One JSON document on stdout.")] = False,
) -> None:
    """List the apps; with --cell, which of them the cell can run and what the others lack."""
    lib = open_library(library)
    if not lib.exists():
        fail_with(lib.missing())
    loaded = load_cell(cell) if cell is not None else None
    available = cell_elements(loaded) if loaded is not None else None
    entries = lib.list()
    rows = [row(entry, available) for entry in entries]
    waiting = recordings_waiting(lib, entries)
    if as_json:
        doc = {
            "library": str(lib.root),
            "cell": loaded.name if loaded is not None else None,
            "apps": rows,
            "unlearned": waiting,
        }
        import json  # here, not at the top: `episodic --help` needs none

        typer.echo(json.dumps(doc, indent=2, ensure_ascii=False))
        return
    if not rows:
        typer.echo(f"no apps in {lib.root}")
    else:
        if loaded is not None:
            typer.echo(f"apps in {lib.root} for cell {loaded.name} ({loaded.path}):")
        width = max(len(r["name"]) for r in rows)
        for r in rows:
            typer.echo(f"{r['name']:<{width}}  {line(r)}")
    for name, recs in waiting.items():
        typer.echo(f"{name}: {len(recs)} recording(s) not learned into the app "
                   f"({', '.join(recs)}): episodic learn {name} {' '.join(recs)} [--add] "
                   "[--cell CELL]")


def recordings_waiting(lib: Any, entries: "list[AppSummary]") -> dict[str, list[str]]:
    """Per app folder, the recordings no app lists (cut short ones too): nothing is lost."""
    from episodic_cli.store.recordings import unlearned

    if not lib.root.is_dir():
        return {}
    learned = {e.name: e.app.episodes for e in entries if e.app is not None}
    out = {}
    for folder in sorted(p for p in lib.root.iterdir() if p.is_dir()
                         and not p.name.startswith(".")):
        recs = unlearned(folder, learned.get(folder.name, ()))
        if recs:
            out[folder.name] = recs
    return out


def row(entry: "AppSummary", available: dict[str, str] | None) -> dict[str, Any]:
    """One app as a JSON-able row; `runs` is None when no cell was given."""
    out: dict[str, Any] = {"name": entry.name, "path": str(entry.path), "error": entry.error}
    app = entry.app
    if app is None:
        return out | {"runs": False if available is not None else None}
    out |= {
        "cell": app.cell,
        "states": len(app.asm.states),
        "episodes": len(app.episodes),
        "updated": app.updated,
        "needs": {n: e.kind for n, e in sorted(app.elements.items())},
    }
    if available is None:
        return out | {"runs": None}
    fit = app.fit(available)
    return out | {
        "runs": fit.ok,
        "missing": [{"element": e, "kind": k} for e, k in fit.missing],
        "other_kind": [{"element": e, "kind": k, "cell_kind": c} for e, k, c in fit.other_kind],
        "why_not": None if fit.ok else fit.text(),
    }


def line(r: dict[str, Any]) -> str:
    """The text after an app's name in `apps list`."""
    if r["error"] is not None:
        first, _, more = r["error"].partition("\n")
        extra = f" (and {more.count(chr(10)) + 1} more)" if more else ""
        return f"DAMAGED     {first}{extra}"
    n, e = r["states"], r["episodes"]
    about = f"{n} state{'s' * (n != 1)}, {e} episode{'s' * (e != 1)}, taught in {r['cell']}"
    if r["runs"] is None:
        return about
    return f"can run     {about}" if r["runs"] else f"cannot run  {r['why_not']}"


def load_cell(option: Path) -> "Cell":
    """Load --cell: a path, or a name looked up as cells/<name>.yaml."""
    from episodic_cli.store.cell_file import load_cell as load
    from episodic_cli.store.yamlio import FileError, FileErrors

    path = option
    if not path.exists() and not path.suffix and len(path.parts) == 1:
        path = Path("cells") / f"{option}.yaml"
    try:
        return load(str(path), plugin_host().kinds)
    except (FileError, FileErrors) as err:
        fail_with(str(err))


def cell_elements(cell: "Cell") -> dict[str, str]:
    """Every runtime element of a cell (a YuMi entry makes four) with its kind."""
    kinds = plugin_host().kinds
    return {
        member.element_name(entry.name): entry.kind
        for entry in cell.elements
        for member in kinds[entry.kind].members
    }


@apps_app.command("show")
def apps_show(
    name: AppArgument,
    fmt: Annotated[
        Format,
        typer.Option("--format", "-f", help="tree (for people), mermaid, dot, json, or a "
                     "picture drawn by Graphviz: svg, png (needs -o)."),
    ] = Format.tree,
    output: OutputOption = None,
    library: LibraryOption = None,
) -> None:
    """Show an app's state machine: a tree from Init, a Mermaid or Graphviz drawing, JSON, or
    a picture (SVG, PNG)."""
    from episodic_cli.store.asm_render import render
    from episodic_cli.store.library import LibraryError
    from episodic_cli.store.yamlio import FileError, FileErrors

    if fmt is Format.png and output is None:
        fail_with("--format png writes a file: give it with -o FILE")
    lib = open_library(library)
    try:
        app = lib.load(name)
    except (LibraryError, FileError, FileErrors) as err:
        fail_with(str(err))
    if fmt in (Format.svg, Format.png):
        from episodic_cli.store.asm_picture import PictureError, render_picture

        try:
            data = render_picture(app, fmt.value)
        except PictureError as err:
            fail_with(str(err))
        write_output(output, data)
        return
    write_output(output, render(app, fmt.value).encode())


@apps_app.command("verify")
def apps_verify(
    name: AppArgument,
    cell: Annotated[
        Path | None, typer.Option("--cell", help="Replay on another cell (default: the app's).")
    ] = None,
    library: LibraryOption = None,
) -> None:
    """Replay the app against its own demonstrations; exit 1 when one is not reproduced."""
    from episodic_cli.learn.episode import EpisodeError
    from episodic_cli.run.verify import verify_app
    from episodic_cli.store.library import LibraryError
    from episodic_cli.store.yamlio import FileError, FileErrors

    lib = open_library(library)
    try:
        app = lib.load(name)
        c = load_cell(cell) if cell is not None else load_cell(lib.cell_path(app))
        paths = [lib.app_dir(name) / e for e in app.episodes]
        verdicts = verify_app(app, paths, c, plugin_host().kinds)
    except (LibraryError, FileError, FileErrors, EpisodeError) as err:
        fail_with(str(err))
    for v in verdicts:
        typer.echo(f"{v.episode}: {'reproduced' if v.ok else 'NOT reproduced'} ({v.status})")
        for d in v.differences:
            typer.echo(f"  {d}")
    if not verdicts:
        fail_with(f"{name} has no demonstration to replay", code=1)
    if not all(v.ok for v in verdicts):
        raise typer.Exit(1)


@apps_app.command("history")
def apps_history(
    name: Annotated[str, typer.Argument(metavar="APP", help="The app's name.", show_default=False)],
    library: LibraryOption = None,
    as_json: Annotated[bool, typer.Option("--json", help="One JSON document on stdout.")] = False,
) -> None:
    """An app's revisions, oldest first: who changed it, what, when; * marks the current one."""
    from episodic_cli.store.library import LibraryError
    from episodic_cli.store.yamlio import FileError, FileErrors

    lib = open_library(library)
    try:
        revs = lib.history(name)
    except (LibraryError, FileError, FileErrors) as err:
        fail_with(str(err))
    if as_json:
        import json  # here, not at the top: `episodic --help` needs none

        typer.echo(json.dumps({"app": name, "path": str(lib.app_dir(name)),
                               "revisions": [r.to_json() for r in revs]}, indent=2,
                              ensure_ascii=False))
        return
    for r in revs:
        mark = "*" if r.current else " "
        typer.echo(f"{mark} r{r.rev:<3} {r.when:<20}  {r.who:<12}  {r.what}")


@apps_app.command("use")
def apps_use(
    name: Annotated[str, typer.Argument(metavar="APP", help="The app's name.", show_default=False)],
    rev: Annotated[str, typer.Argument(metavar="REV", help="The revision to run from now on: "
                                       "3 or r3 (`episodic apps history APP`).",
                                       show_default=False)],
    library: LibraryOption = None,
) -> None:
    """Choose a revision saved beside the current one (say, a proposed optimisation) as the
    app; like revert, it is saved as a new revision."""
    _make_current(name, rev, library, "use r{}")


@apps_app.command("revert")
def apps_revert(
    name: Annotated[str, typer.Argument(metavar="APP", help="The app's name.", show_default=False)],
    rev: Annotated[str, typer.Argument(metavar="REV", help="The revision to make current: 3 "
                                       "or r3 (`episodic apps history APP` lists them).",
                                       show_default=False)],
    library: LibraryOption = None,
) -> None:
    """Make an earlier (or a saved, not yet current) revision the app again; it is saved as a
    new revision, so the one it replaces stays in the history."""
    _make_current(name, rev, library, "revert to r{}")


def _make_current(name: str, rev: str, library: Path | None, what: str) -> None:
    from episodic_cli.store.library import LibraryError
    from episodic_cli.store.revisions import parse_rev
    from episodic_cli.store.yamlio import FileError, FileErrors

    try:
        number = parse_rev(rev)
    except ValueError as err:
        fail_with(str(err))
    lib = open_library(library)
    try:
        lib.check_writable(name)
        saved = lib.revert(name, number, what=what.format(number))
    except (LibraryError, FileError, FileErrors, ValueError) as err:
        fail_with(str(err))
    typer.echo(saved.line())
