"""Running the executor ahead on a served cell (run_ahead): refused where it cannot be exact,
and any difference between the stand-in and the client's executor is caught, not followed."""

from __future__ import annotations

import pytest
from bus_support import leased, same_run
from run_support import run
from teach_support import CELL, kinds

from episodic_cli import __version__
from episodic_cli.bus.inprocess import InProcessBus
from episodic_cli.bus.topics import ctl_topic
from episodic_cli.remote import stand_in
from episodic_cli.remote.ahead_messages import RunAhead, asm_digest
from episodic_cli.remote.ahead_replay import Diverged
from episodic_cli.remote.apps import run_headless_remote
from episodic_cli.remote.messages import CellHello, CellUpdate
from episodic_cli.remote.server import CellServer
from episodic_cli.store.app_write import asm_data
from episodic_cli.store.cell_file import load_cell

NOWHERE = "sha256:" + "0" * 64  # the digest of no ASM a cell was sent
SNAPSHOT = {"status": "init", "current": None, "done": False, "entered_tick": 0,
            "deadline": 0, "dirty": True, "cmd_done": False, "detoured": False,
            "last_target": None, "allowed_extra": {}, "speed": None, "parts_goal": None}


def serve(**kw):
    bus = InProcessBus("client")
    cell = load_cell(str(CELL), kinds())
    return CellServer(bus, cell, kinds(), **kw), bus, cell


def ask_ahead(bus, cell, library, **fields) -> CellUpdate:
    ids = leased(bus, cell.name)
    bus.request(ctl_topic(cell.name, "hello"), CellHello(next(ids)))
    asm = fields.pop("asm", asm_data(library.load("machine_tending").asm))
    msg = {"id": next(ids), "ticks": 100, "executor": SNAPSHOT, "roles": {}, "asm": asm,
           "asm_id": NOWHERE if asm is None else asm_digest(asm), "version": __version__,
           **fields}
    reply = bus.request(ctl_topic(cell.name, "run"), RunAhead(**msg))
    assert isinstance(reply, CellUpdate)
    return reply


def run_remote(library, bus, cell, hook=None):
    sessions = []

    def keep(session) -> None:
        sessions.append(session)
        if hook is not None:
            hook(session)

    report, _ = run_headless_remote(library, library.load("machine_tending"), cell, kinds(), bus,
                                    session_hook=keep)
    return report, sessions[0]


def tamper(server, change) -> None:
    """The server's run-ahead answers, with `change(frames)` done to their JSON frames."""
    real = server.on_run_ahead  # the world and its stand-in are rebuilt by each run's hello

    def run_and_change(*args):
        up = real(*args)
        frames = [dict(f) for f in up.frames]
        change(frames)
        return CellUpdate(up.id, up.ok, up.refusal, up.tick, frames, up.arms, up.contents,
                          up.targets, up.answers)

    server.on_run_ahead = run_and_change


def first_tick_with_a_command(frames):
    return next(f for f in frames if "exec" in f and f["cmds"])


def test_a_command_the_stand_in_gave_otherwise_stops_the_run_with_both_named(library):
    """The recorded move goes elsewhere than this executor's: Diverged, naming the two."""
    server, bus, cell = serve()

    def elsewhere(frames) -> None:
        cmd = first_tick_with_a_command(frames)["cmds"][0]["cmd"]
        cmd["args"] = {**cmd["args"], "target": [1.0, 2.0]}

    tamper(server, elsewhere)
    named = r"this executor gave .*; the stand-in gave .*\[1\.0, 2\.0\]"
    with pytest.raises(Diverged, match=named):
        run_remote(library, bus, cell)


def test_a_command_the_stand_in_did_not_give_stops_the_run(library):
    """A recorded tick without its command: this executor's command has no match."""
    server, bus, cell = serve()
    tamper(server, lambda frames: first_tick_with_a_command(frames)["cmds"].clear())
    with pytest.raises(Diverged, match="the stand-in gave no command here"):
        run_remote(library, bus, cell)


def test_another_decision_state_after_a_tick_stops_the_run(library):
    """The checksum after a recorded tick is not this executor's: Diverged says which tick."""
    server, bus, cell = serve()

    def wrong(frames) -> None:
        first_tick_with_a_command(frames)["after"] += 1

    tamper(server, wrong)
    with pytest.raises(Diverged, match="another decision state after the tick at"):
        run_remote(library, bus, cell)


def test_a_cell_of_another_episodic_is_driven_in_lock_step_with_the_same_report(library):
    """The hello names another version: no run_ahead is sent, and the run is still exact."""
    _, bus, cell = serve()

    def older(session) -> None:
        session.port.runs_ahead = "0.0.1"

    report, session = run_remote(library, bus, cell, older)
    assert session.port.requests["run"] == 0 and session.port.requests["step"] > 20
    assert same_run(report, run(library)[0]) == {}


def test_a_run_ahead_of_another_version_is_refused(library):
    """The stand-in must be the client's own executor: a version mismatch is refused."""
    _, bus, cell = serve()
    reply = ask_ahead(bus, cell, library, version="0.0.1")
    assert not reply.ok and "not 0.0.1" in reply.refusal


def test_a_cell_with_a_driver_elsewhere_does_not_run_ahead(library):
    """Its hello offers no run_ahead, and one sent anyway is refused."""
    server, bus, cell = serve(external=["tester"])
    assert server.info("i-1").runs_ahead is None
    reply = ask_ahead(bus, cell, library)
    assert not reply.ok and "lock-step" in reply.refusal


def test_an_asm_that_does_not_read_is_refused_with_the_reason(library):
    """The ASM is checked as an app file's is: the refusal says what is wrong."""
    _, bus, cell = serve()
    reply = ask_ahead(bus, cell, library, asm={"trigger": [], "states": [{"id": "s1"}]})
    assert not reply.ok and "missing the required key 'type'" in reply.refusal


def test_a_snapshot_in_a_state_the_asm_lacks_is_refused(library):
    """An executor that cannot be this ASM's: refused, the world not stepped."""
    server, bus, cell = serve()
    ex = {**SNAPSHOT, "status": "running", "current": "s99"}
    reply = ask_ahead(bus, cell, library, executor=ex)
    assert not reply.ok and "s99" in reply.refusal and server.world.tick == 0


def test_a_stretch_cut_short_by_the_answers_size_goes_on_exactly(library, monkeypatch):
    """With room for a few frames per answer, a run takes many run_aheads and is the same."""
    monkeypatch.setattr(stand_in, "BUDGET", 3)
    _, bus, cell = serve()
    report, session = run_remote(library, bus, cell)
    assert session.port.requests["run"] > 50
    assert same_run(report, run(library)[0]) == {}


class Spy(InProcessBus):
    """An in-process bus that keeps every run_ahead request it carries."""

    def __init__(self) -> None:
        super().__init__("spy")
        self.aheads: list[RunAhead] = []

    def request(self, topic, message, timeout=5.0):
        if isinstance(message, RunAhead):
            self.aheads.append(message)
        return super().request(topic, message, timeout)


def test_a_run_sends_its_asm_with_the_first_stretch_and_names_it_after(library):
    """Protocol 2: the ASM goes once, with its digest; later stretches carry the digest only."""
    bus = Spy()
    cell = load_cell(str(CELL), kinds())
    CellServer(bus, cell, kinds())
    report, _ = run_remote(library, bus, cell)
    first, *later = bus.aheads
    assert later and first.asm is not None and first.asm_id == asm_digest(first.asm)
    assert all(m.asm is None and m.asm_id == first.asm_id for m in later)
    assert same_run(report, run(library)[0]) == {}


def test_a_run_ahead_naming_an_asm_the_cell_was_not_sent_is_refused(library):
    """An ASM named by a digest the cell has no ASM for: refused, saying so, nothing run."""
    server, bus, cell = serve()
    reply = ask_ahead(bus, cell, library, asm=None)
    assert not reply.ok and f"no ASM {NOWHERE}" in reply.refusal and server.world.tick == 0


def test_an_asm_that_is_not_the_one_it_is_named_is_refused(library):
    """The digest named must be the ASM's: another is refused with both digests."""
    server, bus, cell = serve()
    reply = ask_ahead(bus, cell, library, asm_id=NOWHERE)
    assert not reply.ok and f"not {NOWHERE} as named" in reply.refusal
