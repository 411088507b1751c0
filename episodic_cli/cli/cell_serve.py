"""`episodic cell …`: serve a cell, or one element's driver, on a RabbitMQ broker.

    episodic cell serve CELL --broker URL [--seed S] [--external ENTRY]... [--replace]
    episodic cell driver CELL ELEMENT --broker URL

Both take `--ca-file PEM` for an `amqps://` broker whose certificate the system's CAs do not
vouch for. A cell is served once per broker: `serve` connects under the cell's own client name,
whose queues the broker lets one connection have, so a second `serve` of the same cell is
refused at once (exit 2) — or, with `--replace`, asks the first one to stop (it does, unless a
client holds the cell's lease: a run is not ended from under it) and takes over. `serve` also
beats (remote/heartbeat.py) on a connection of its own, so its clients know within seconds that it
is gone.

`register(app)` adds the `cell` group to the episodic app (`python -m episodic_cli.cli.cell_serve`
runs the group on its own). Both commands print one line ending in "ready" on stdout once they
answer on the broker, then serve until interrupted (Ctrl-C, SIGTERM) or, for `serve`, until a
`shutdown` message. Only typer is imported at module level: this is on the CLI's start path.
"""


import contextlib
import os
import signal
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated, Any, NoReturn

import typer

from episodic_cli.cli.completion import cell_files
from episodic_cli.cli.options import SeedOpt

cell_app = typer.Typer(
    help="Serve a cell, or one element's driver, on a message broker (RabbitMQ).",
    no_args_is_help=True,
)

BrokerOpt = Annotated[
    str | None,
    typer.Option("--broker", metavar="URL", show_default=False,
                 help="The broker, amqp://user:pass@host:port/ (amqps:// for TLS). On the "
                 "command line it shows in `ps`: prefer $EPISODIC_BROKER_URL or "
                 "--broker-url-file."),
]
BrokerFileOpt = Annotated[
    Path | None,
    typer.Option("--broker-url-file", metavar="FILE", show_default=False,
                 help="A file holding the broker URL, readable by its owner only (chmod 600)."),
]
CellArg = Annotated[Path, typer.Argument(metavar="CELL", help="The cell file (YAML).",
                                         show_default=False, autocompletion=cell_files)]
CaFileOpt = Annotated[
    Path | None,
    typer.Option("--ca-file", metavar="FILE", help="CA certificates (PEM) to check an amqps:// "
                 "broker against (default: the system's).", show_default=False),
]
REPLACE_WAIT_S = 15.0  # for the cell served now to stop once asked


def register(app: typer.Typer) -> None:
    """Add the `cell` group (serve, driver) to the episodic app."""
    app.add_typer(cell_app, name="cell")


@contextlib.contextmanager
def remote_errors(url: str | None = None) -> Iterator[None]:
    """Turn a broker that cannot be reached, or a cell nobody serves, into a message (exit 2).

    The message never holds the password of `url`."""
    from episodic_cli.bus.base import BusError
    from episodic_cli.cli.broker_url import scrub
    from episodic_cli.cli.help import fail_with
    from episodic_cli.remote.ahead_replay import Diverged
    from episodic_cli.remote.cell import CellDown, CellError

    try:
        yield
    except Diverged as exc:  # both ends answer: they do not agree on what the executor does
        fail_with(scrub(f"{exc} (do both ends run the same episodic and plugins?)", url))
    except (BusError, CellDown, CellError) as exc:
        fail_with(scrub(f"the served cell cannot be driven: {exc} (is `episodic cell serve` "
                        f"running on that broker?)", url))
    except ValueError as exc:  # connect's "not a broker URL"
        fail_with(scrub(str(exc), url))


@cell_app.command("serve")
def serve(
    cell: CellArg,
    broker: BrokerOpt = None,
    broker_url_file: BrokerFileOpt = None,
    seed: SeedOpt = 0,
    external: Annotated[
        list[str] | None,
        typer.Option("--external", help="An entry whose driver runs elsewhere "
                     "(`episodic cell driver`); repeat for more.", show_default=False),
    ] = None,
    replace: Annotated[
        bool,
        typer.Option("--replace", help="Take over from the `cell serve` of this cell running "
                     "now (it is asked to stop; it refuses while a client holds the lease)."),
    ] = False,
    ca_file: CaFileOpt = None,
) -> None:
    """Run the cell's world and its element drivers, and serve them on the broker."""
    from episodic_cli.remote.heartbeat import heartbeat_of
    from episodic_cli.remote.server import CellServer

    url = broker_needed(broker, broker_url_file)
    c, kinds = _cell_and_kinds(cell)
    if replace:
        _ask_to_stop(url, c.name, ca_file)
    with _connected(url, server_client(c.name), ca_file, c.name, replace) as bus:
        try:
            server = CellServer(bus, c, kinds, seed=seed, external=external or ())
        except ValueError as exc:
            _fail(str(exc))
        outside = f", drivers elsewhere: {', '.join(sorted(server.external))}" \
            if server.external else ""
        with _connected(url, ca_file=ca_file) as beat_bus:
            beat = heartbeat_of(beat_bus, server)
            typer.echo(f"serving cell {c.name} (seed {seed}{outside}): ready", err=False)
            try:
                server.serve()
            finally:
                beat.stop()
                server.close()


@cell_app.command("driver")
def driver(
    cell: CellArg,
    element: Annotated[str, typer.Argument(help="The entry to drive (served with --external).")],
    broker: BrokerOpt = None,
    broker_url_file: BrokerFileOpt = None,
    ca_file: CaFileOpt = None,
) -> None:
    """Run one element's driver (Façade + Decorator) in this process, for a served cell."""
    from episodic_cli.bus.facade import Retry
    from episodic_cli.remote.driver import serve_driver

    url = broker_needed(broker, broker_url_file)
    c, kinds = _cell_and_kinds(cell)
    with _connected(url, ca_file=ca_file) as bus:
        try:
            serve_driver(bus, c, kinds, element)
        except (ValueError, Retry) as exc:
            _fail(str(exc))
        typer.echo(f"driving {element} of cell {c.name}: ready")
        while True:
            bus.dispatch(0.5)


# ---- helpers
def broker_needed(option: str | None, url_file: Path | None) -> str:
    """The broker URL a command that serves needs: from the option, its variable or the file."""
    from episodic_cli.cli.broker_url import ENV, BrokerUrlError, choose

    try:
        url = choose(option, url_file, os.environ.get(ENV))
    except BrokerUrlError as exc:
        _fail(str(exc))
    if url is None:
        _fail(f"which broker? give --broker URL, --broker-url-file FILE or set ${ENV}")
    return url


def _cell_and_kinds(path: Path) -> tuple[Any, Any]:
    from episodic_cli.cli.help import fail_with, plugin_host
    from episodic_cli.store.cell_file import load_cell
    from episodic_cli.store.yamlio import FileError, FileErrors

    kinds = plugin_host().kinds
    try:
        return load_cell(str(path), kinds), kinds
    except (FileError, FileErrors) as exc:
        fail_with(str(exc))


def server_client(cell: str) -> str:
    """The bus client name `cell serve` of `cell` connects as: one per broker (module doc)."""
    return f"cell-{cell}"


def _ask_to_stop(url: str, cell: str, ca_file: Path | None) -> None:
    """--replace: ask the `cell serve` of `cell` running now to stop (nobody serving: fine)."""
    import uuid

    from episodic_cli.bus import BusError, NoReply, connect
    from episodic_cli.bus.topics import ctl_topic
    from episodic_cli.cli.broker_url import redact, scrub
    from episodic_cli.remote.messages import Shutdown

    try:
        with connect(url, ca_file=_str(ca_file)) as bus:
            reply = bus.request(ctl_topic(cell, "shutdown"),
                                Shutdown(f"replace-{uuid.uuid4().hex[:12]}", "replaced"), 10.0)
    except NoReply:
        return
    except (BusError, ValueError) as exc:
        _fail(scrub(f"cannot use broker {redact(url)}: {exc}", url))
    if not getattr(reply, "ok", False):
        _fail(f"cell {cell} is served, and its server will not stop: "
              f"{getattr(reply, 'refusal', reply.TYPE)}")


@contextlib.contextmanager
def _connected(url: str, client: str | None = None, ca_file: Path | None = None,
               cell: str | None = None, replacing: bool = False) -> Iterator[Any]:
    import time

    from episodic_cli.bus import BusError, BusRefused, connect
    from episodic_cli.cli.broker_url import log_to_stderr_redacted, redact, scrub

    log_to_stderr_redacted(url)
    end = time.monotonic() + (REPLACE_WAIT_S if replacing else 0.0)
    while True:
        try:
            bus = connect(url, client, _str(ca_file))
            break
        except BusRefused as exc:
            taken = cell is not None and "name is taken" in str(exc)
            if taken and time.monotonic() < end:
                time.sleep(0.2)  # the server asked to stop is closing its connection
                continue
            if taken:
                _fail(f"cell {cell} is already served on broker {redact(url)} (another "
                      "`episodic cell serve` of it runs): stop that one first, or pass "
                      "--replace to take over")
            _fail(scrub(f"cannot use broker {redact(url)}: {exc}", url))
        except (BusError, ValueError) as exc:
            _fail(scrub(f"cannot use broker {redact(url)}: {exc}", url))
    # SIGTERM (a supervisor, a test) ends the process as Ctrl-C does: cleanly, bus closed
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        yield bus
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
    finally:
        signal.signal(signal.SIGTERM, previous)
        bus.close()


def _str(path: Path | None) -> str | None:
    return None if path is None else str(path)


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def _fail(message: str) -> NoReturn:
    from episodic_cli.cli.help import fail_with

    fail_with(message)


def main() -> None:
    """`python -m episodic_cli.cli.cell_serve`: the `cell` group as a program of its own."""
    app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                      rich_markup_mode=None)

    @app.callback()
    def root() -> None:
        """episodic's `cell` commands."""

    register(app)
    app()


if __name__ == "__main__":
    main()
