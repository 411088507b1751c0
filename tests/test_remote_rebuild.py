"""A new served cell brought back to a run's world by replaying the run's requests
(remote/rebuild.py), on the in-process bus: the server is replaced under a live RemoteCell."""

from __future__ import annotations

import pytest
from teach_support import CELL, kinds

from episodic_cli.bus.inprocess import InProcessBus
from episodic_cli.bus.messages import CommandMsg
from episodic_cli.model.element import Command
from episodic_cli.remote.cell import RemoteCell
from episodic_cli.remote.rebuild import Unreplayable
from episodic_cli.remote.server import CellServer
from episodic_cli.store.cell_file import load_cell

ARM = "yumi.left_arm"


def driven(tmp_path):
    """A served cell, a RemoteCell that reset it and moved the arm for 80 ticks."""
    bus = InProcessBus("client")
    server = CellServer(bus, load_cell(str(CELL), kinds()), kinds())
    cell = RemoteCell(bus, server.name, kinds(), reset=True, seed=0)
    assert cell.command(Command(ARM, "move_to", {"target": [400.0, 300.0]}, "executor")) is None
    cell.step(80)
    return bus, server, cell


def replaced(bus, server, cell_file) -> CellServer:
    """The served cell gone, and a new one of `cell_file` on the same bus."""
    server.close()
    return CellServer(bus, load_cell(str(cell_file), kinds()), kinds())


def test_a_new_server_of_the_same_cell_is_brought_to_the_runs_world(tmp_path):
    """After the replay its world is at the run's tick, with the arm where the run left it."""
    bus, server, cell = driven(tmp_path)
    pose = server.world.arm(ARM).pose()
    new = replaced(bus, server, CELL)
    cell.line.journal.replay(bus, 5.0)
    assert new.world.tick == server.world.tick == 80
    assert new.world.arm(ARM).pose() == pose


def test_a_new_server_of_another_cell_is_not_taken_for_the_runs_world(tmp_path):
    """The robot's home moved in the cell file: the replay's answers differ, and it says so."""
    bus, server, cell = driven(tmp_path)
    moved = tmp_path / "moved.yaml"
    moved.write_text(CELL.read_text().replace("left: [450, 330]", "left: [430, 330]"))
    replaced(bus, server, moved)
    with pytest.raises(Unreplayable, match="answered otherwise"):
        cell.line.journal.replay(bus, 5.0)


def test_the_replay_runs_each_request_once_on_the_new_world(tmp_path):
    """The command given before the restart is given once more there, not twice."""
    bus, server, cell = driven(tmp_path)
    new = replaced(bus, server, CELL)
    given: list[CommandMsg] = []
    build = new._build

    def watched(seed: int) -> None:  # the replay's reset builds the world it then drives
        build(seed)
        new.world.subscribe_commands(lambda cmd, refusal: given.append(cmd))

    new._build = watched
    cell.line.journal.replay(bus, 5.0)
    assert [c.name for c in given] == ["move_to"]
