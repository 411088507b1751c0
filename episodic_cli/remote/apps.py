"""Headless teach and run against a served cell: `run.library_ops.teach_headless` / `run_headless`
with the world on a bus, returning the same app and the same report.

Both start by resetting the served world from the seed, because the in-process commands start
from a fresh world too; so a run here and a run in process tick the same and report the same.
Both hold the cell's lease (lease.py) from the start to the end, so no other client commands
or resets the cell meanwhile; a cell leased to somebody else is a CellError. A bus stop is
answered by `on_exception` as any exception is: `stop` ends the run with it (the
report says so), `continue` (or `learn:…`, which has nothing to learn from a lost broker)
waits for the bus, at most `recover_timeout` seconds, and resumes.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from contextlib import contextmanager
from typing import Any

from episodic_cli.bus.base import Bus
from episodic_cli.learn.tutor_script import TutorScript
from episodic_cli.model.cell import Cell
from episodic_cli.model.esm import ElementKind
from episodic_cli.remote.cell import CellDown, RemoteCell
from episodic_cli.remote.session import RemoteSession
from episodic_cli.run import library_ops
from episodic_cli.run.executor import EXCEPTION
from episodic_cli.store.app_file import App
from episodic_cli.store.library import Library

Broker = str | Bus  # a broker URL (connected and closed here) or a bus to use


@contextmanager
def _bus(broker: Broker, ca_file: str | None = None) -> Any:
    if not isinstance(broker, str):
        yield broker
        return
    from episodic_cli.bus import connect

    bus = connect(broker, ca_file=ca_file)
    try:
        yield bus
    finally:
        bus.close()


def session_on(bus: Bus, cell: Cell, kinds: Mapping[str, ElementKind],
               seed: int | None = 0, reset: bool = True) -> RemoteSession:
    """A session on the served `cell` (its world rebuilt from `seed` when `reset`)."""
    return RemoteSession(RemoteCell(bus, cell.name, kinds, reset=reset, seed=seed), cell, kinds)


def teach_headless_remote(
    library: Library,
    name: str,
    cell: Cell,
    kinds: Mapping[str, ElementKind],
    script: TutorScript,
    broker: Broker,
    seed: int = 0,
    add: bool = False,
    force: bool = False,
    ca_file: str | None = None,
) -> App:
    """`teach_headless` on the served cell: record the script, learn it, check it, save it."""
    with _bus(broker, ca_file) as bus:
        session = session_on(bus, cell, kinds, seed)
        try:
            return library_ops.teach_on(session, library, name, cell, script, add, force)
        finally:
            session.port.close()


def run_headless_remote(
    library: Library,
    app: App,
    cell: Cell,
    kinds: Mapping[str, ElementKind],
    broker: Broker,
    parts: int | None = None,
    max_sim_time: float = 3600.0,
    seed: int = 0,
    on_exception: str = "stop",
    progress: Callable[[Any], None] | None = None,
    recover_timeout: float = 120.0,
    session_hook: Callable[[RemoteSession], None] | None = None,
    ca_file: str | None = None,
) -> tuple[dict[str, Any], App]:
    """`run_headless` on the served cell; the same report. `session_hook(session)` sees the
    session before the run starts (tests and benches read its bus stops and round trips)."""
    with _bus(broker, ca_file) as bus:
        session = session_on(bus, cell, kinds, seed)
        if session_hook is not None:
            session_hook(session)

        def on_held(held: Any, status: str) -> bool:
            # the bus went down: with `stop` the run ends in its protective stop; otherwise
            # wait for the broker and resume where the executor was
            if on_exception == "stop" and status == EXCEPTION:
                return False
            try:
                held.recover(recover_timeout)
            except CellDown:
                return False  # still down: the run ends in its protective stop
            return True

        try:
            report, app = library_ops.drive_run(library, app, cell, session, parts, max_sim_time,
                                         on_exception, progress, on_held)
        finally:
            session.port.close()
    return report, app
