"""Teaching and running a cell served on the in-process bus: the same app, the same report."""

from __future__ import annotations

import math
import shutil

import pytest
from bus_support import FlakyBus, same_run
from run_support import run
from teach_support import CELL, SCRIPT, cell_variant, kinds, script_variant

from episodic_cli.bus.base import Pending
from episodic_cli.bus.inprocess import InProcessBus
from episodic_cli.learn.tutor_script import load_script
from episodic_cli.remote.ahead_messages import RunAhead
from episodic_cli.remote.apps import run_headless_remote, teach_headless_remote
from episodic_cli.remote.cell import BUS_DOWN
from episodic_cli.remote.messages import StepUntil
from episodic_cli.remote.server import CellServer
from episodic_cli.run.library_ops import teach_headless
from episodic_cli.store.cell_file import load_cell
from episodic_cli.store.library import Library


def served(bus=None, path=CELL):
    """A cell served on `bus` (a new in-process bus by default), and the cell."""
    bus = bus or InProcessBus("test")
    cell = load_cell(str(path), kinds())
    CellServer(bus, cell, kinds())
    return bus, cell


def run_remote(library, bus, cell, lock_step=False, **kw):
    """The shipped app on the served cell; `lock_step`: no running ahead."""
    sessions = []

    def hook(session) -> None:
        session.run_ahead = not lock_step
        sessions.append(session)

    report, _ = run_headless_remote(library, library.load("machine_tending"), cell, kinds(), bus,
                                    session_hook=hook, **kw)
    return report, sessions[0]


@pytest.mark.parametrize("lock_step", [False, True], ids=["run ahead", "lock-step"])
def test_a_run_over_the_bus_reports_what_the_direct_run_does(library, lock_step):
    """Same status, parts, containers, sim time and cycle time as the run in process."""
    bus, cell = served()
    report, _ = run_remote(library, bus, cell, lock_step)
    assert report["status"] == "completed"
    assert same_run(report, run(library)[0]) == {}


@pytest.mark.parametrize("lock_step", [False, True], ids=["run ahead", "lock-step"])
def test_the_executor_enters_the_same_states_at_the_same_ticks(library, lock_step):
    """Batches and run-aheads are exact: the executor's history and cycle starts are the
    direct ones."""
    seen = []
    run(library, progress=seen.append)
    bus, cell = served()
    _, session = run_remote(library, bus, cell, lock_step)
    ex = session.executor
    assert (ex.history, ex.stats.picks) == (seen[-1].history, seen[-1].stats.picks)


def test_in_lock_step_a_run_costs_a_round_trip_per_executor_step_not_per_tick(library):
    """Far fewer steps than ticks, and every action's command is carried by a step."""
    bus, cell = served()
    _, session = run_remote(library, bus, cell, lock_step=True)
    port = session.port
    assert port.requests["step"] * 20 < port.tick
    assert port.requests["command"] == 0 and port.carried > 50


def test_run_ahead_a_run_costs_a_round_trip_per_stretch(library):
    """No step or command of its own: one run_ahead per stretch the run loop asks for
    (10 s of sim time each), whatever the executor does in it."""
    bus, cell = served()
    report, session = run_remote(library, bus, cell)
    stretches = math.ceil(report["sim_time_s"] / 10.0)
    assert session.port.requests["run"] == stretches
    assert session.port.requests["step"] == session.port.requests["command"] == 0


@pytest.mark.parametrize("lock_step", [False, True], ids=["run ahead", "lock-step"])
def test_a_refused_command_stops_the_run_as_in_process(library, tmp_path, lock_step):
    """A tray the app's (left) arm cannot reach: the refusal is the same exception, at the
    same tick. (Only the right arm reaches it: a tray no arm reaches is refused on loading.)"""
    path = cell_variant(tmp_path, **{r"good:     \{kind: tray, at: \[580, 380\]":
                                     "good:     {kind: tray, at: [1000, 420]"})
    bus, cell = served(path=path)
    report, _ = run_remote(library, bus, cell, lock_step)
    assert report["status"] == "exception" and "out of reach" in report["exception"]["reason"]
    assert same_run(report, run(library, path)[0]) == {}


def steps(topic, msg) -> bool:
    return isinstance(msg, StepUntil) and msg.ticks > 0


def carrying(topic, msg) -> bool:
    return isinstance(msg, StepUntil) and bool(msg.commands)


def runs_ahead(topic, msg) -> bool:
    return isinstance(msg, RunAhead)


@pytest.mark.parametrize(
    ("match", "nth", "after_running"),
    [
        (steps, 40, False),  # a step the cell never got
        (steps, 40, True),  # a step it ran, whose answer was lost
        (carrying, 9, False),  # a step carrying a command, lost on the way
        (carrying, 17, True),  # one that ran, command and all, its answer lost
        (runs_ahead, 1, False),  # the first, which carries the ASM, never got there
        (runs_ahead, 3, False),  # a run-ahead the cell never got
        (runs_ahead, 3, True),  # one it ran, whose answer was lost
    ],
)
def test_a_lost_request_is_a_protective_stop_and_continue_loses_nothing(
    library, match, nth, after_running
):
    """The bus goes mid-run: the executor stops; after continue the run is the direct one."""
    bus = FlakyBus()
    bus.lose(match, nth, after_running=after_running)
    bus, cell = served(bus)
    report, session = run_remote(library, bus, cell, lock_step=match is not runs_ahead,
                                 on_exception="continue")
    assert bus.lost and len(session.bus_stops) == 1
    assert same_run(report, run(library)[0]) == {}


def test_with_stop_a_lost_bus_ends_the_run_in_its_protective_stop(library):
    """`--on-exception stop`: the report's exception says the bus went."""
    bus = FlakyBus()
    bus.lose(runs_ahead, 3, after_running=True)
    bus, cell = served(bus)
    report, _ = run_remote(library, bus, cell, on_exception="stop")
    assert report["status"] == "exception" and BUS_DOWN in report["exception"]["reason"]


def test_a_bus_that_does_not_come_back_leaves_the_run_in_its_protective_stop(library):
    """continue waits at most recover_timeout; then the report says the bus went, no crash."""
    bus = FlakyBus()
    bus.lose(runs_ahead, 3, after_running=False)
    bus, cell = served(bus)

    def broker_gone(ex) -> None:
        bus.gone = bus.gone or bool(bus.lost)

    report, session = run_remote(library, bus, cell, on_exception="continue",
                                 recover_timeout=0.0, progress=broker_gone)
    assert report["status"] == "exception" and BUS_DOWN in report["exception"]["reason"]
    assert session.held is not None


def test_teaching_over_the_bus_records_the_demonstration_as_in_process(tmp_path):
    """The episode's records and the learned ASM are those of teaching in process."""
    bus, cell = served()
    here, there = Library(tmp_path / "here"), Library(tmp_path / "there")
    script = load_script(SCRIPT)
    a = teach_headless(here, "mt", cell, kinds(), script)
    b = teach_headless_remote(there, "mt", cell, kinds(), script, bus)

    def records(lib: Library, app) -> list[str]:
        return (lib.app_dir("mt") / app.episodes[0]).read_text().splitlines()[1:]

    assert records(here, a) == records(there, b)
    assert (a.asm.transitions, [s.actions for s in a.asm.states]) == (
        b.asm.transitions, [s.actions for s in b.asm.states])


def small_good(tmp_path):
    """A good tray of two and mostly good parts: the good tray fills up mid-run."""
    return cell_variant(tmp_path, **{
        r"good:     \{kind: tray, at: \[580, 380\], rows: 2, cols: 3":
            "good:     {kind: tray, at: [580, 380], rows: 1, cols: 2",
        r"outcomes: \[positive, negative\]": "outcomes: [positive, positive, positive, negative]",
    })


def second_library(taught, tmp_path) -> Library:
    root = tmp_path / "second"
    shutil.copytree(taught, root)
    return Library(root)


def test_learning_a_fix_over_the_bus_ends_as_in_process(library, taught, tmp_path):
    """learn:FIX on a served cell: the tutor's fix is recorded and used, the same report."""
    from test_run_e2e import FIX  # the tutor's fix of that suite: the bin takes the overflow

    cell_path, fix = small_good(tmp_path), script_variant(tmp_path, FIX, "fix.yaml")
    direct, _ = run(second_library(taught, tmp_path), cell_path, on_exception=f"learn:{fix}")
    bus, cell = served(path=cell_path)
    report, _ = run_remote(library, bus, cell, on_exception=f"learn:{fix}")
    assert report["status"] == "completed" and report["containers"]["overflow"]["positive"] >= 1
    assert same_run(report, direct) == {}


def test_continue_over_the_bus_allows_the_event_as_in_process(library, taught, tmp_path):
    """continue: the full good tray is allowed, saved with the app, the same report."""
    cell_path = small_good(tmp_path)
    other = second_library(taught, tmp_path)
    direct, _ = run(other, cell_path, on_exception="continue")
    bus, cell = served(path=cell_path)
    report, _ = run_remote(library, bus, cell, on_exception="continue")
    assert same_run(report, direct) == {}
    saved = library.load("machine_tending").allowed_extra
    assert saved == other.load("machine_tending").allowed_extra and saved


def test_in_lock_step_a_change_a_carried_command_causes_stops_the_run_at_its_tick(
    library, monkeypatch
):
    """The tester's door also trips the good tray (a fault put in here): the executor stops
    on that change at the tick the command was given, as in process, and not a batch later."""
    from episodic_tending.sim_tester import TestMachineBridge

    real = TestMachineBridge.command

    def tripping(self, element, cmd):
        refusal = real(self, element, cmd)
        if cmd.name == "open_door" and self.world.elements["good"].state == "empty":
            self.world.elements["good"].enter("partial", self.world.tick, "sim")
        return refusal

    monkeypatch.setattr(TestMachineBridge, "command", tripping)
    direct = run(library)[0]
    assert direct["status"] == "exception" and "good" in direct["exception"]["reason"]
    for lock_step in (True, False):
        bus, cell = served()
        report, _ = run_remote(library, bus, cell, lock_step)
        assert same_run(report, direct) == {}


class Order(InProcessBus):
    """An in-process bus noting when requests go out and when their answers are waited on."""

    def __init__(self) -> None:
        super().__init__("order")
        self.log: list[str] = []

    def begin(self, topic, message):
        pending = super().begin(topic, message)
        self.log.append(f"send {message.TYPE}")

        def wait(timeout, alive=None):
            self.log.append(f"wait {message.TYPE}")
            return pending.result(timeout, alive)

        return Pending(wait)


def test_a_session_sends_its_lease_hello_and_first_look_before_waiting_for_any(library):
    """Starting on a served cell is one round trip: the three requests go out together."""
    bus, cell = served(Order())
    run_remote(library, bus, cell)
    assert bus.log[:4] == ["send lease", "send cell_hello", "send step_until", "wait lease"]


def test_runs_one_after_another_on_one_bus_leave_no_handler_behind(library):
    """A finished remote run cancels what it subscribed (its cell's heartbeat): the third run
    on a reused bus has as many handlers as the first."""
    bus, cell = served()
    counts = []
    for _ in range(3):
        report, _ = run_remote(library, bus, cell)
        assert report["status"] == "completed"
        counts.append(len(bus._subs))
    assert counts[0] == counts[1] == counts[2]
