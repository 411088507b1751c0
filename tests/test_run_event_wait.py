"""A run steps straight to the event it waits for (a door, a grip) and is the run tick by tick."""

from __future__ import annotations

from pathlib import Path

import pytest
from teach_support import CELL, cell_variant, kinds

from episodic_cli.model.element import Command
from episodic_cli.run.executor_rules import ExceptionKind
from episodic_cli.run.session import Session
from episodic_cli.sim.world import World
from episodic_cli.store.cell_file import load_cell
from episodic_cli.store.library import Library
from episodic_tending import sim_tester

TESTER = r"test_time: 3.0"
GOOD = r"good:     \{kind: tray, at: \[580, 380\], rows: 2, cols: 3"
OUTCOMES = r"outcomes: \[positive, negative\]"


def _cell(tmp: Path, case: str) -> Path:
    if case == "completes":
        return CELL
    if case == "stops on an event":  # the good tray fills up: an event the app never saw
        return cell_variant(tmp, **{
            GOOD: "good:     {kind: tray, at: [580, 380], rows: 1, cols: 2",
            OUTCOMES: "outcomes: [positive, positive, positive, negative]"})
    # the test never ends in time: the wait for its result times out (in a quiet cell)
    return cell_variant(tmp, **{TESTER: "test_time: 900.0"})


def _run(library: Library, cell: Path, every_tick: bool) -> tuple[object, ...]:
    k = kinds()
    app = library.load("machine_tending")
    session = Session(load_cell(str(cell), k), k, seed=0)
    if every_tick:
        session._tick_hooks.append(lambda: None)  # with a tick hook, each tick is its own
    ex = session.start_run(app.asm, {s: set(v) for s, v in app.allowed_extra.items()})
    entered: list[tuple[int, str | None, str]] = []
    ex.on_state_change(lambda e: entered.append((session.world.tick, e.current, e.status)))
    status = session.run_until_settled(300.0)
    info = ex.exception
    return (status, entered, ex.stats.picks, session.world.tick, session.world.state_hash(),
            None if info is None else (info.kind, info.asm_state, info.element, info.state))


@pytest.mark.parametrize("case", ["completes", "stops on an event", "times out"])
def test_a_run_that_skips_to_its_events_is_the_run_tick_by_tick(library, tmp_path, case):
    """Each state is entered at the same tick, and the run ends the same, as tick by tick."""
    cell = _cell(tmp_path, case)
    skipping, ticking = _run(library, cell, False), _run(library, cell, True)
    assert skipping[0] == {"completes": "completed"}.get(case, "exception")
    assert skipping == ticking


def test_a_run_in_short_stretches_is_the_run_tick_by_tick(library) -> None:
    """Run 7 ticks at a time (so that stretches end mid-wait and the next takes up there),
    it enters each state at the tick a run ticked one by one does, and ends the same."""
    runs = []
    for every_tick in (False, True):
        k = kinds()
        app = library.load("machine_tending")
        session = Session(load_cell(str(CELL), k), k, seed=0)
        if every_tick:
            session._tick_hooks.append(lambda: None)
        ex = session.start_run(app.asm, {s: set(v) for s, v in app.allowed_extra.items()})
        entered: list[tuple[int, str | None]] = []
        ex.on_state_change(lambda e, s=session, to=entered: to.append((s.world.tick, e.current)))
        stretches = 0
        while session.run_until_settled(0.07) == "running":
            stretches += 1
        runs.append((ex.status, entered, session.world.tick, session.world.state_hash()))
    assert stretches > 100 and runs[0] == runs[1]


def test_a_door_too_slow_times_out_at_the_tick_it_does_tick_by_tick(library, monkeypatch):
    """While a door moves for longer than its command may take, the stop comes at the same tick
    (the executor is left alone up to its deadline, and looks there)."""
    monkeypatch.setattr(sim_tester, "DOOR_TIME", 30.0)  # the taught door took 0.5 s
    skipping, ticking = _run(library, CELL, False), _run(library, CELL, True)
    assert skipping[-1] is not None and skipping[-1][0] == ExceptionKind.TIMEOUT
    assert skipping == ticking


def test_a_step_until_an_event_ends_on_the_tick_the_event_came() -> None:
    """step(n, until_event=True) stops after the first tick that told an event, no later."""
    k = kinds()
    cell = load_cell(str(CELL), k)
    by_tick, told = World(cell, k), []
    by_tick.subscribe(lambda ev: told.append(by_tick.tick))
    by_tick.command(Command("tester", "open_door", {}, "test"))
    while not told:
        by_tick.step()
    first = told[0]
    world = World(cell, k)
    world.command(Command("tester", "open_door", {}, "test"))
    world.step(10_000, until_event=True)
    assert (world.tick, world.state_hash()) == (first, by_tick.state_hash())


def test_a_step_until_an_event_runs_all_its_ticks_when_none_comes() -> None:
    """With nothing to tell, step(n, until_event=True) is step(n)."""
    k = kinds()
    cell = load_cell(str(CELL), k)
    a, b = World(cell, k), World(cell, k)
    a.step(500, until_event=True)
    b.step(500)
    assert (a.tick, a.state_hash()) == (500, b.state_hash())
