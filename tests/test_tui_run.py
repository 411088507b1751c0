"""The run screen: start, pause, step, speed; the current state moves through the tree."""

from __future__ import annotations

import pytest
from textual.pilot import Pilot
from tui_support import SimTime, learned_app, run_pilot, run_tui

from episodic_cli.store.app_file import App
from episodic_cli.store.library import Library
from episodic_cli.tui.run_screen import RunScreen


@pytest.fixture(scope="module")
def shipped(tmp_path_factory: pytest.TempPathFactory) -> tuple[App, Library]:
    """The app learned from the shipped script, in a library of its own."""
    return learned_app(tmp_path_factory.mktemp("run"))


def screen_of(pilot: Pilot) -> RunScreen:
    screen = pilot.app.screen
    assert isinstance(screen, RunScreen)
    return screen


def test_run_waits_paused_until_space(shipped: tuple[App, Library]) -> None:
    """The run screen opens paused; the sim does not move until space starts it."""
    app, lib = shipped

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        SimTime(screen).wall(1.0)
        assert screen.session.world.tick == 0
        assert "paused" in screen.status_bar.text.lower()
        await pilot.press("space")
        SimTime(screen).wall(1.0)
        assert screen.session.world.tick == 100

    run_pilot(run_tui(app, lib), body)


def test_current_state_moves_through_the_tree(shipped: tuple[App, Library]) -> None:
    """While running, the highlighted state follows the executor from state to state."""
    app, lib = shipped

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        clock = SimTime(screen)
        await pilot.press("space")
        seen: list[str] = []
        for _ in range(1500):
            clock.wall(0.02)
            current = screen.tree.current
            if current and (not seen or seen[-1] != current):
                seen.append(current)
                assert str(screen.tree.nodes[current].label).startswith("▶")
        assert len(seen) >= 8
        assert seen[0] == app.asm.first
        assert screen.tree.rebuilds == 1

    run_pilot(run_tui(app, lib), body)


def test_n_steps_exactly_one_state(shipped: tuple[App, Library]) -> None:
    """n runs until the executor enters the next ASM state, then pauses."""
    app, lib = shipped

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        clock = SimTime(screen)
        ex = screen.executor
        assert ex is not None
        for expected in (1, 2, 3):
            await pilot.press("n")
            clock.wall(10.0)
            assert len(ex.history) == expected
            assert not screen.clock.running

    run_pilot(run_tui(app, lib), body)


def test_plus_and_minus_change_the_speed(shipped: tuple[App, Library]) -> None:
    """+ goes 1× → 2× → 5× → max, − comes back; at 2× half a wall second is a sim second."""
    app, lib = shipped

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        await pilot.press("plus")
        assert "speed 2×" in screen.status_bar.text
        await pilot.press("space")
        SimTime(screen).wall(0.5)
        assert screen.session.world.tick == 100
        await pilot.press("plus", "plus")
        assert "speed max" in screen.status_bar.text
        await pilot.press("minus")
        assert "speed 5×" in screen.status_bar.text

    run_pilot(run_tui(app, lib), body)


def test_answer_keys_do_nothing_without_an_exception(shipped: tuple[App, Library]) -> None:
    """c / l / a are inactive while the run is fine; the panel stays hidden."""
    app, lib = shipped

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        await pilot.press("a", "c", "l")
        assert screen.executor is not None and screen.executor.status == "init"
        assert not screen.panel.shown

    run_pilot(run_tui(app, lib), body)


def test_after_a_batch_the_run_waits_in_init_and_a_refill_by_hand_goes_on(
    shipped: tuple[App, Library],
) -> None:
    """The infeed runs empty: the run waits in Init and says so; the operator fills the
    infeed from the command palette and the next batch starts."""
    from tui_support import KeyTutor

    app, lib = shipped

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        ex = screen.executor
        assert ex is not None
        await pilot.press("space")
        clock = SimTime(screen)
        for _ in range(600):
            clock.wall(0.5)
            if ex.waiting_for_trigger or ex.status not in ("init", "running"):
                break
        assert ex.waiting_for_trigger and ex.batches_done == 1, ex.exception
        await pilot.pause()
        assert "batch 1 done" in screen.status_bar.text
        picks = len(ex.stats.picks)
        await KeyTutor(pilot, screen).palette("operator: infeed fill")
        assert screen.session.world.elements["infeed"].state == "full"
        clock.wall(5.0)
        assert ex.status == "running" and len(ex.stats.picks) == picks + 1

    run_pilot(run_tui(app, lib), body)
