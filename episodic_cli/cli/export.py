"""`episodic apps export`: an app as a document another tool runs (W3C SCXML, docs/export.md)."""


from enum import StrEnum
from typing import Annotated

import typer

from episodic_cli.cli.help import fail_with, plugin_host, write_output
from episodic_cli.cli.options import AppArgument, LibraryOption, OutputOption


class ExportFormat(StrEnum):
    scxml = "scxml"


def register(apps_app: typer.Typer) -> None:
    apps_app.command("export")(apps_export)


def apps_export(
    name: AppArgument,
    fmt: Annotated[
        ExportFormat, typer.Option("--format", "-f", help="scxml: a W3C SCXML statechart.")
    ] = ExportFormat.scxml,
    output: OutputOption = None,
    library: LibraryOption = None,
) -> None:
    """Export an app's state machine, with the Init, Idle and Exception states, as SCXML."""
    from episodic_cli.cli.apps import open_library
    from episodic_cli.run.chart import ChartError
    from episodic_cli.store.library import LibraryError
    from episodic_cli.store.scxml import export_scxml
    from episodic_cli.store.yamlio import FileError, FileErrors

    lib = open_library(library)
    try:
        app = lib.load(name)
        text = export_scxml(app, plugin_host().kinds)
    except (LibraryError, FileError, FileErrors, ChartError) as err:
        fail_with(str(err))
    write_output(output, text.encode())
