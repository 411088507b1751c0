"""Help screen (? and F1, "Keys" in the palette), the mouse on the cell, palette words."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from tui_support import KeyTutor, run_pilot, teach_tui

from episodic_cli.tui.cell_view import CellView
from episodic_cli.tui.help import HelpScreen
from episodic_cli.tui.panels import ElementPanel


async def _open_help(pilot: Any, key: str) -> HelpScreen:
    await pilot.press(key)
    await pilot.pause()
    screen = pilot.app.screen
    assert isinstance(screen, HelpScreen)
    return screen


def test_question_mark_opens_help_listing_each_key_once(tmp_path: Path) -> None:
    """? shows the teach screen's keys, each action on one line, save and quit among them."""

    async def body(pilot: Any) -> None:
        help_screen = await _open_help(pilot, "question_mark")
        whats = [r.what for r in help_screen.rows]
        assert len(whats) == len(set(whats))
        text = help_screen.text
        assert "save the learned app" in text and "quit" in text
        assert text.count("jog the selected arm") == 1

    run_pilot(teach_tui(tmp_path)[0], body)


def test_escape_closes_help(tmp_path: Path) -> None:
    """Esc closes the help screen (F1 opened it), back to the teach screen."""

    async def body(pilot: Any) -> None:
        await _open_help(pilot, "f1")
        await pilot.pause(0.05)
        await pilot.press("escape")
        await pilot.pause()
        assert not isinstance(pilot.app.screen, HelpScreen)

    run_pilot(teach_tui(tmp_path)[0], body)


def test_palette_keys_command_opens_the_help_screen(tmp_path: Path) -> None:
    """The palette's one "Keys" entry opens the help screen, not Textual's side panel."""

    async def body(pilot: Any) -> None:
        app = pilot.app
        keys = [c for c in app.get_system_commands(app.screen) if c.title == "Keys"]
        assert len(keys) == 1
        keys[0].callback()
        await pilot.pause()
        assert isinstance(app.screen, HelpScreen)

    run_pilot(teach_tui(tmp_path)[0], body)


def _cell_offset(view: CellView, point: tuple[float, float]) -> tuple[int, int]:
    """Where a cell point (mm) is drawn, as an offset in the widget (its border included)."""
    frame = view.frame
    assert frame is not None
    scale, ox, oy, top = frame.mapping
    col = int(ox + point[0] * scale)
    line = int(oy + (top - point[1]) * scale) // 2
    return col + 1, line + 1


def test_clicking_an_arm_selects_it(tmp_path: Path) -> None:
    """A click on the right arm's tool point makes it the arm the keys lead."""

    async def body(pilot: Any) -> None:
        screen = pilot.app.screen
        view = screen.query_one(CellView)
        view.redraw(force=True)
        assert screen.session.lead.selected == "left"
        where = view.tool_points()["yumi.right_arm"]
        await pilot.click(CellView, offset=_cell_offset(view, where))
        await pilot.pause()
        assert screen.session.lead.selected == "right"

    run_pilot(teach_tui(tmp_path)[0], body)


def test_clicking_an_element_shows_its_states_and_commands(tmp_path: Path) -> None:
    """A click on the tester opens it in the element panel: its states and commands now."""

    async def body(pilot: Any) -> None:
        screen = pilot.app.screen
        view = screen.query_one(CellView)
        view.redraw(force=True)
        where = screen.session.world.resolve("tester")
        await pilot.click(CellView, offset=_cell_offset(view, where))
        await pilot.pause()
        panel = screen.query_one(ElementPanel)
        assert panel.opened == "tester"
        states, commands = panel.detail
        assert "▸Machine empty" in states
        assert "open_door" in commands

    run_pilot(teach_tui(tmp_path)[0], body)


def test_palette_finds_words_in_any_order(tmp_path: Path) -> None:
    """Typing "door open" in the palette runs the tester's open_door."""

    async def body(pilot: Any) -> None:
        screen = pilot.app.screen
        t = KeyTutor(pilot, screen)
        tester = screen.session.world.elements["tester"]
        await t.palette("door open")
        t.until(lambda: tester.state != "machine_empty", 5.0, "the door opening")
        screen.sync()
        assert any("tester.open_door" in line for line in screen.event_log.history)

    run_pilot(teach_tui(tmp_path)[0], body)


def test_clicking_an_element_line_opens_it_and_again_closes_it(tmp_path: Path) -> None:
    """A click on the tester's line in the element panel opens its detail; a second closes."""

    async def body(pilot: Any) -> None:
        panel = pilot.app.screen.query_one(ElementPanel)
        row = [line.split()[0] for line in panel.lines].index("tester")
        offset = (4, 1 + row)  # inside the border, on the tester's line
        await pilot.click(ElementPanel, offset=offset)
        await pilot.pause()
        assert panel.opened == "tester" and panel.detail
        await pilot.pause(0.05)
        await pilot.click(ElementPanel, offset=offset)
        await pilot.pause()
        assert panel.opened is None

    run_pilot(teach_tui(tmp_path)[0], body)


def test_opened_element_follows_its_state(tmp_path: Path) -> None:
    """The opened tester's detail marks its new state once its door has opened."""

    async def body(pilot: Any) -> None:
        screen = pilot.app.screen
        panel = screen.query_one(ElementPanel)
        screen.open_element("tester")
        t = KeyTutor(pilot, screen)
        await t.command("tester", "open_door")
        screen.sync()
        tester = screen.session.world.elements["tester"]
        now = tester.machine.state(tester.state).name
        assert f"▸{now}" in panel.detail[0] and "▸Machine empty" not in panel.detail[0]

    run_pilot(teach_tui(tmp_path)[0], body)
