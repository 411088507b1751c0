"""The executor's own rules, as those who step a cell for it or run it elsewhere read them."""

from __future__ import annotations

from pathlib import Path

from teach_support import CELL, kinds

from episodic_cli.run.executor import EXCEPTION, RUNNING, ExceptionInfo, Executor, Status
from episodic_cli.run.executor_rules import ExceptionKind, timeout_tick, waited_past
from episodic_cli.run.run_ahead import decision_state, restore, snapshot
from episodic_cli.run.session import Session
from episodic_cli.run.targets import targets_of
from episodic_cli.store.cell_file import load_cell
from episodic_cli.store.library import Library

ROOT = Path(__file__).resolve().parent.parent


def started(ticks: int) -> tuple[Session, Executor]:
    """The shipped app run in the sim for `ticks` ticks."""
    k = kinds()
    app = Library(ROOT / "apps_library").load("machine_tending")
    session = Session(load_cell(str(CELL), k), k, seed=0)
    ex = session.start_run(app.asm, {s: set(v) for s, v in app.allowed_extra.items()})
    for _ in range(ticks):
        session.step()
    return session, ex


def test_the_timeout_tick_is_the_first_tick_past_the_states_timeout() -> None:
    """What remote/stepping batches up to is where the executor's own timeout test turns true."""
    session, ex = started(300)
    st, dt, entered = ex.state, session.world.dt, ex.entered_tick
    t = timeout_tick(ex)
    assert ex.status == RUNNING and st is not None and t is not None
    assert waited_past(st, t - entered, dt) and not waited_past(st, t - 1 - entered, dt)


def test_a_snapshot_taken_up_by_another_executor_decides_the_same() -> None:
    """restore(snapshot) gives a fresh executor of the same ASM the same decision state."""
    session, ex = started(300)
    other = Executor(ex.asm, session.world, roles=ex.roles)
    restore(other, snapshot(ex))
    assert decision_state(other) == decision_state(ex)
    assert isinstance(other.status, Status) and other.status == ex.status


def test_a_protective_stop_holds_every_arm_and_keeps_the_state() -> None:
    """Executor.protective_stop: Exception, the ASM state kept, no arm moving a tick later."""
    session, ex = started(300)
    here = ex.current
    ex.protective_stop(ExceptionInfo(here or "", None, None, "the bus went",
                                     kind=ExceptionKind.BUS))
    session.world.step()
    arms = [n for n, role in ex.roles.items() if role == "robot_arm"]
    assert ex.status == EXCEPTION and ex.current == here and ex.exception is not None
    assert arms and not any(session.world.motion(a).busy for a in arms)


def test_every_target_a_run_resolves_is_one_a_remote_run_watches() -> None:
    """targets_of lists what the executor resolves (a remote run watches them from the start)."""
    session, ex = started(0)
    world, asked = session.world, set()
    resolve = world.resolve

    def noted(element: str, slot: str | None = None):
        asked.add((element, slot))
        return resolve(element, slot)

    world.resolve = noted
    assert session.run_until_settled(120.0) == "completed"
    assert asked and asked <= {tuple(t) for t in targets_of(ex.asm)}
