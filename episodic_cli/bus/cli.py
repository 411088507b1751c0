"""`episodic cell …`: serve a cell, or one element's driver, on a RabbitMQ broker.

    episodic cell serve CELL --broker URL [--seed S] [--external ENTRY]...
    episodic cell driver CELL ELEMENT --broker URL

`register(app)` adds the `cell` group to the episodic app (`python -m episodic_cli.bus` runs
the group on its own). Both commands print one line ending in "ready" on stdout once they
answer on the broker, then serve until interrupted (Ctrl-C, SIGTERM) or, for `serve`, until a
`shutdown` message. Only typer is imported at module level: this is on the CLI's start path.
"""

from __future__ import annotations

import contextlib
import logging
import signal
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated, Any

import typer

from episodic_cli.cliopts import SeedOpt

cell_app = typer.Typer(
    help="Serve a cell, or one element's driver, on a message broker (RabbitMQ).",
    no_args_is_help=True,
)

BrokerOpt = Annotated[
    str,
    typer.Option("--broker", help="The broker, amqp://user:pass@host:port/.", show_default=False),
]
CellArg = Annotated[Path, typer.Argument(help="The cell file (YAML).", show_default=False)]


def register(app: typer.Typer) -> None:
    """Add the `cell` group (serve, driver) to the episodic app."""
    app.add_typer(cell_app, name="cell")


@contextlib.contextmanager
def remote_errors() -> Iterator[None]:
    """Turn a broker that cannot be reached, or a cell nobody serves, into a message (exit 2)."""
    from episodic_cli.bus.ahead_replay import Diverged
    from episodic_cli.bus.base import BusError
    from episodic_cli.bus.remote_cell import CellDown, CellError
    from episodic_cli.clihelp import fail_with

    try:
        yield
    except Diverged as exc:  # both ends answer: they do not agree on what the executor does
        fail_with(f"{exc} (do both ends run the same episodic and plugins?)")
    except (BusError, CellDown, CellError) as exc:
        fail_with(f"the served cell cannot be driven: {exc} (is `episodic cell serve` running "
                  f"on that broker?)")


@cell_app.command("serve")
def serve(
    cell: CellArg,
    broker: BrokerOpt,
    seed: SeedOpt = 0,
    external: Annotated[
        list[str] | None,
        typer.Option("--external", help="An entry whose driver runs elsewhere "
                     "(`episodic cell driver`); repeat for more.", show_default=False),
    ] = None,
) -> None:
    """Run the cell's world and its element drivers, and serve them on the broker."""
    from episodic_cli.bus.cell_server import CellServer

    c, kinds = _cell_and_kinds(cell)
    with _connected(broker) as bus:
        try:
            server = CellServer(bus, c, kinds, seed=seed, external=external or ())
        except ValueError as exc:
            _fail(str(exc))
        outside = f", drivers elsewhere: {', '.join(sorted(server.external))}" \
            if server.external else ""
        typer.echo(f"serving cell {c.name} (seed {seed}{outside}): ready", err=False)
        try:
            server.serve()
        finally:
            server.close()


@cell_app.command("driver")
def driver(
    cell: CellArg,
    element: Annotated[str, typer.Argument(help="The entry to drive (served with --external).")],
    broker: BrokerOpt,
) -> None:
    """Run one element's driver (Façade + Decorator) in this process, for a served cell."""
    from episodic_cli.bus.facade import Retry
    from episodic_cli.bus.remote_driver import serve_driver

    c, kinds = _cell_and_kinds(cell)
    with _connected(broker) as bus:
        try:
            serve_driver(bus, c, kinds, element)
        except (ValueError, Retry) as exc:
            _fail(str(exc))
        typer.echo(f"driving {element} of cell {c.name}: ready")
        while True:
            bus.dispatch(0.5)


# ---- helpers
def _cell_and_kinds(path: Path) -> tuple[Any, Any]:
    from episodic_cli.clihelp import fail_with, plugin_host
    from episodic_cli.store.cell_file import load_checked_cell
    from episodic_cli.store.yamlio import FileError, FileErrors

    kinds = plugin_host().kinds
    try:
        return load_checked_cell(str(path), kinds), kinds
    except (FileError, FileErrors) as exc:
        fail_with(str(exc))


@contextlib.contextmanager
def _connected(url: str) -> Iterator[Any]:
    from episodic_cli.bus import BusError, connect

    logging.basicConfig(level=logging.WARNING, stream=sys.stderr,
                        format="%(asctime)s %(name)s %(levelname)s %(message)s")
    try:
        bus = connect(url)
    except (BusError, ValueError) as exc:
        _fail(f"cannot use broker {url!r}: {exc}")
    # SIGTERM (a supervisor, a test) ends the process as Ctrl-C does: cleanly, bus closed
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        yield bus
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
    finally:
        signal.signal(signal.SIGTERM, previous)
        bus.close()


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def _fail(message: str) -> None:
    from episodic_cli.clihelp import fail_with

    fail_with(message)


def main() -> None:
    """`python -m episodic_cli.bus`: the `cell` group as a program of its own."""
    app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                      rich_markup_mode=None)

    @app.callback()
    def root() -> None:
        """episodic's `cell` commands."""

    register(app)
    app()
