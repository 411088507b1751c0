"""`episodic runs`: the journals of the library's runs (run.journal), listed and shown."""


from pathlib import Path
from typing import Annotated, Any

import typer

from episodic_cli.cli.help import fail_with
from episodic_cli.cli.options import LibraryOption

runs_app = typer.Typer(help="The runs' journals: list them, show one.", no_args_is_help=True)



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
        import json  # here, not at the top: `episodic --help` needs none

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
        import json  # here, not at the top: `episodic --help` needs none

        typer.echo(json.dumps(entries, ensure_ascii=False))
        return
    typer.echo(f"run {run_id} ({path})")
    for line in show_lines(path):
        typer.echo(line)


# ----------------------------------------------------------------------------- `run`'s ends


def progress_line(as_json: bool) -> Any:
    def progress(ex: Any) -> None:
        if not as_json:
            typer.echo(f"\r{ex.port.tick * ex.port.dt:8.1f} s sim  parts {ex.parts_done():3d}  "
                       f"{ex.status}", err=True, nl=False)

    return progress


def print_report(report: dict[str, Any], as_json: bool) -> None:
    """Print a run's report, the revisions it saved and its journal; exit as the run ended."""
    from episodic_cli.run.report import summary_lines

    if as_json:
        import json  # here, not at the top: `episodic --help` needs none

        typer.echo(json.dumps(report))
        if report.get("error"):
            typer.echo(f"episodic run: {report['error']}", err=True)
    else:
        typer.echo("", err=True)
        for line in summary_lines(report):
            typer.echo(line, err=True)
    for saved in report.get("saved", []):
        typer.echo(saved["line"], err=True)  # stdout is the report's: said on stderr
    if report.get("run"):
        typer.echo(f"run {report['run']['id']}: journal {report['run']['journal']}", err=True)
    raise typer.Exit(0 if report["status"] == "completed" else 1)


def resume_run(lib: Any, app_name: str, run_id: str | None, as_json: bool) -> None:
    """`episodic run APP --headless --resume [ID]`: go on with the run, report as a run."""
    from episodic_cli.cli.help import plugin_host
    from episodic_cli.plugin_guard import stdout_to_stderr
    from episodic_cli.run.journal import JournalError
    from episodic_cli.run.runs import find_run, resume_headless, summary
    from episodic_cli.store.library import LibraryError
    from episodic_cli.store.yamlio import FileError, FileErrors

    try:
        path = find_run(lib, run_id, app_name)
        if summary(path).app != app_name:
            fail_with(f"run {path.stem} is a run of {summary(path).app!r}, not {app_name!r}")
        with stdout_to_stderr():
            report, _ = resume_headless(lib, path, plugin_host().kinds, progress_line(as_json))
    except (JournalError, LibraryError, FileError, FileErrors) as err:
        fail_with(str(err))
    print_report(report, as_json)
