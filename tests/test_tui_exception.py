"""Exceptions on the run screen: the inline panel, and continue / learn / abort by keys."""

from __future__ import annotations

from pathlib import Path

import pytest
from teach_support import cell_variant
from textual.app import ComposeResult
from textual.pilot import Pilot
from textual.screen import Screen
from tui_support import KeyTutor, SimTime, learned_app, one_cycle, run_pilot, run_tui

from episodic_cli.run.executor import ExceptionInfo
from episodic_cli.store.app_file import App
from episodic_cli.store.library import Library
from episodic_cli.tui.app import EpisodicApp
from episodic_cli.tui.exception_panel import ExceptionPanel
from episodic_cli.tui.run_screen import RunScreen

FULL = ExceptionInfo("s14", "good", "full", "good entered full during 'open left gripper' (s14); "
                     "expected good to be getting_object or partial",
                     ("good getting_object", "good partial"))


class PanelScreen(Screen[None]):
    def __init__(self) -> None:
        super().__init__()
        self.answers: list[str] = []

    def compose(self) -> ComposeResult:
        yield ExceptionPanel()

    def on_exception_panel_answered(self, event: ExceptionPanel.Answered) -> None:
        self.answers.append(event.answer)


def test_panel_shows_reason_and_expected_and_buttons_answer() -> None:
    """The panel says why and what was expected; its buttons post the answer."""

    async def body(pilot: Pilot) -> None:
        screen = pilot.app.screen
        assert isinstance(screen, PanelScreen)
        panel = screen.query_one(ExceptionPanel)
        assert not panel.shown
        panel.show(FULL)
        await pilot.pause()
        text = " ".join(str(w.render()) for w in panel.query("Static"))
        assert "good entered full" in text and "Expected: good getting_object" in text
        await pilot.click("#exc-abort")
        await pilot.click("#exc-continue")
        await pilot.pause()
        assert screen.answers == ["abort", "continue"]

    run_pilot(EpisodicApp(PanelScreen), body)


@pytest.fixture(scope="module")
def shipped(tmp_path_factory: pytest.TempPathFactory) -> tuple[App, Library]:
    return learned_app(tmp_path_factory.mktemp("exc"))


def small_good_cell(tmp: Path) -> Path:
    """The shipped cell with a good tray of two slots and mostly positive results."""
    return cell_variant(tmp, **{
        r"(good: +\{kind: tray, at: \[[0-9]+, [0-9]+\]), rows: 2, cols: 3": r"\1, rows: 1, cols: 2",
        r"outcomes: \[positive, negative\]": "outcomes: [positive, positive, positive, negative]",
    })


def run_until_stopped(screen: RunScreen, seconds: float = 300.0) -> str:
    ex = screen.executor
    assert ex is not None
    clock = SimTime(screen)
    for _ in range(round(seconds / 0.5)):
        clock.wall(0.5)
        if ex.status not in ("init", "running"):
            break
        if ex.waiting_for_trigger:
            return "batch done"
    return ex.status


def screen_of(pilot: Pilot) -> RunScreen:
    screen = pilot.app.screen
    assert isinstance(screen, RunScreen)
    return screen


def test_full_tray_stops_the_run_with_the_panel_inline(
    shipped: tuple[App, Library], tmp_path: Path
) -> None:
    """A good tray that fills up is a protective stop naming good and full; a aborts."""
    app, lib = shipped

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        await pilot.press("space")
        assert run_until_stopped(screen) == "exception"
        await pilot.pause()
        assert screen.panel.shown
        info = screen.panel.info
        assert info is not None and info.element == "good" and "full" in info.reason
        assert "protective stop" in screen.status_bar.text
        await pilot.press("a")
        assert screen.executor is not None and screen.executor.status == "stopped"
        assert not screen.panel.shown

    run_pilot(run_tui(app, lib, cell=small_good_cell(tmp_path)), body)


@pytest.mark.slow
def test_learning_the_full_tray_fix_by_keys_completes_the_run(
    shipped: tuple[App, Library], tmp_path: Path
) -> None:
    """l, the next part into the overflow bin shown by keys, f: new branch, run completes."""
    app, lib = shipped

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        ex = screen.executor
        assert ex is not None
        await pilot.press("space")
        assert run_until_stopped(screen) == "exception"
        assert ex.exception is not None and (ex.exception.element, ex.exception.state) == (
            "good", "full")
        await pilot.press("l")
        assert screen.teaching and not screen.panel.shown
        assert "● REC" in screen.status_bar.text
        # As the headless FIX script of tests/test_run_e2e.py: the next part, into the bin.
        tutor = KeyTutor(pilot, screen)
        await one_cycle(tutor, "overflow", {"result_positive"})
        await tutor.jog_to_target("infeed", "next_part")
        await pilot.press("f")
        assert not screen.teaching and screen.tree.rebuilds == 2
        assert any(a.target and a.target.get("element") == "overflow"
                   for s in ex.asm.states for a in s.actions)
        assert run_until_stopped(screen, 600.0) == "batch done", ex.exception
        contents = screen.session.world.container_contents()
        assert contents["good"]["positive"] == 2 and contents["overflow"]["positive"] >= 1
        assert contents["bad"]["positive"] == 0 and contents["good"]["negative"] == 0
        saved = lib.load(app.name)
        assert saved.asm == ex.asm and len(saved.episodes) == len(app.episodes) + 1

    run_pilot(run_tui(app, lib, cell=small_good_cell(tmp_path)), body)


def test_the_event_log_keeps_following_after_a_protective_stop(
    shipped: tuple[App, Library], tmp_path: Path
) -> None:
    """After a stop (the panel takes room from the log) and continue, new events scroll into
    view: the log shows its newest line."""
    app, lib = shipped

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        log = screen.event_log
        await pilot.press("space")
        assert run_until_stopped(screen) == "exception"
        await pilot.pause()
        await pilot.press("c")
        seen = len(log.history)
        SimTime(screen).wall(20.0)
        await pilot.pause()
        assert len(log.history) > seen
        assert log.max_scroll_y > 0 and log.scroll_y == log.max_scroll_y

    run_pilot(run_tui(app, lib, cell=small_good_cell(tmp_path)), body)


def test_a_fix_by_hand_on_the_screen_resumes_the_run(
    shipped: tuple[App, Library], tmp_path: Path
) -> None:
    """l, the full good tray emptied by hand from the palette, f: the fix is learned and
    saved through the same operator as headless, and the run goes on from where it stopped."""
    app, lib = shipped

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        ex = screen.executor
        assert ex is not None
        await pilot.press("space")
        assert run_until_stopped(screen) == "exception"
        stopped = ex.exception
        assert stopped is not None and (stopped.element, stopped.state) == ("good", "full")
        await pilot.press("l")
        await KeyTutor(pilot, screen).palette("operator: good unload")
        assert screen.session.world.elements["good"].state == "empty"
        await pilot.press("f")
        await pilot.pause()
        assert ex.status == "running", ex.exception
        assert any(s.actions[0].do == "unload" for s in ex.asm.states)
        assert "saved to" in screen.status_bar.text or "saved to" in screen._message
        assert lib.load(app.name).asm == ex.asm

    run_pilot(run_tui(app, lib, cell=small_good_cell(tmp_path)), body)
