"""A client and a served cell of different bus protocol versions: a clear error at once."""

from __future__ import annotations

import json

import pytest
from teach_support import kinds

from episodic_cli.bus.inprocess import InProcessBus
from episodic_cli.bus.messages import VERSION
from episodic_cli.remote.cell import CellError, RemoteCell
from episodic_cli.remote.heartbeat import alive_topic


def other_version_cell(bus: InProcessBus, cell: str, answer: bool) -> None:
    """A `cell serve` of the next protocol version: it beats in its version and answers a
    request of ours with a line of its version (`answer`), or drops it unanswered."""

    def handle(delivery) -> bytes | None:
        beat = {"v": VERSION + 1, "type": "cell_alive", "cell": cell, "server": "s1", "seq": 0}
        bus.publish(alive_topic(cell), json.dumps(beat).encode())
        return json.dumps({"v": VERSION + 1, "type": "unsupported_version"}).encode() \
            if answer else None

    bus.subscribe(f"cell.{cell}.ctl.*", handle)


def test_a_cell_answering_in_another_version_is_a_cell_error_naming_both() -> None:
    """Its reply does not read: the error names its version and ours."""
    bus = InProcessBus("client")
    other_version_cell(bus, "c", answer=True)
    with pytest.raises(CellError, match=f"unsupported version {VERSION + 1} "
                       f"\\(this is version {VERSION}\\)"):
        RemoteCell(bus, "c", kinds())


def test_a_cell_that_drops_our_requests_but_beats_in_another_version_is_named() -> None:
    """An older `cell serve` drops what it cannot read; its heartbeat says why, at once."""
    bus = InProcessBus("client")
    other_version_cell(bus, "c", answer=False)
    with pytest.raises(CellError, match=f"speaks bus protocol version {VERSION + 1}, this "
                       f"episodic version {VERSION}"):
        RemoteCell(bus, "c", kinds())
