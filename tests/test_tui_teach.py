"""The teach screen's keys: lead-through, refusals, the palette, recording."""

from __future__ import annotations

from pathlib import Path

from textual.command import CommandPalette
from textual.pilot import Pilot
from tui_support import SimTime, run_pilot, session, settle, teach_tui

from episodic_cli.learn.tutor_script import load_script
from episodic_cli.store.library import Library
from episodic_cli.tui.app import teach_app
from episodic_cli.tui.commands import valid_entries
from episodic_cli.tui.teach_screen import TeachScreen


def screen_of(pilot: Pilot) -> TeachScreen:
    screen = pilot.app.screen
    assert isinstance(screen, TeachScreen)
    return screen


def test_refused_jog_shows_its_reason(tmp_path: Path) -> None:
    """Jogging the left arm far out to the left is refused, and the status bar says why."""
    app, _ = teach_tui(tmp_path)

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        clock = SimTime(screen)
        await pilot.press("3")
        for _ in range(40):
            await pilot.press("left")
            clock.wall(0.1)
            if "out of reach" in screen.status_bar.text:
                break
        await pilot.pause()
        assert "yumi.left_arm: out of reach" in screen.status_bar.text

    run_pilot(app, body)


def test_arrow_jogs_the_selected_arm(tmp_path: Path) -> None:
    """One press of → moves the selected arm's tool one increment (5 mm at level 2)."""
    app, _ = teach_tui(tmp_path)

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        world = screen.session.world
        x0, y0, _ = world.tool_pose("yumi.left_arm")
        await pilot.press("right")
        SimTime(screen).wall(0.5)
        x1, y1, _ = world.tool_pose("yumi.left_arm")
        assert round(x1 - x0, 3) == 5.0 and round(y1 - y0, 3) == 0.0

    run_pilot(app, body)


def test_tab_selects_the_other_arm(tmp_path: Path) -> None:
    """Tab switches lead-through to the right arm; the status bar and the view follow."""
    app, _ = teach_tui(tmp_path)

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        await pilot.press("tab")
        assert screen.session.lead.selected == "right"
        assert "arm right" in screen.status_bar.text
        assert screen.cell_view.selected_arm == "yumi.right_arm"

    run_pilot(app, body)


def test_number_keys_set_the_jog_speed_level(tmp_path: Path) -> None:
    """Keys 1/2/3 set the lead-through speed level shown in the status bar."""
    app, _ = teach_tui(tmp_path)

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        await pilot.press("3")
        assert screen.session.lead.speed_level == 3
        assert "jog 3" in screen.status_bar.text

    run_pilot(app, body)


def test_space_toggles_the_gripper(tmp_path: Path) -> None:
    """Space closes an open gripper and opens it again."""
    app, _ = teach_tui(tmp_path)

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        clock = SimTime(screen)
        gripper = screen.session.world.elements["yumi.left_gripper"]
        await pilot.press("space")
        clock.wall(2.0)
        assert gripper.state == "closed_empty"
        await pilot.press("space")
        clock.wall(2.0)
        assert gripper.state == "open"

    run_pilot(app, body)


def test_palette_lists_the_commands_valid_now(tmp_path: Path) -> None:
    """With the tester's door closed the palette offers open_door, not close_door."""
    app, _ = teach_tui(tmp_path)

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        texts = [e.text for e in screen.palette_entries()]
        assert "tester open_door" in texts
        assert "tester close_door" not in texts
        assert "operator: good unload" not in texts  # an empty tray cannot be unloaded
        await pilot.press("ctrl+p")
        await pilot.pause()
        assert isinstance(pilot.app.screen, CommandPalette)
        await pilot.press(*"tester open")
        await _wait_for_hits(pilot)
        await pilot.press("enter")
        await pilot.pause()
        SimTime(screen).wall(2.0)
        assert screen.session.world.elements["tester"].state == "ready_to_get"

    run_pilot(app, body)


async def _wait_for_hits(pilot: Pilot) -> None:
    from textual.command import CommandList

    for _ in range(200):
        await pilot.pause(0.01)
        if pilot.app.screen.query_one(CommandList).option_count:
            return
    raise AssertionError("the palette found nothing")


def test_operator_actions_are_listed_when_they_apply(tmp_path: Path) -> None:
    """The infeed tray is full, so the operator may unload it by hand."""
    app, _ = teach_tui(tmp_path)

    async def body(pilot: Pilot) -> None:
        entries = valid_entries(screen_of(pilot).session.world.elements)
        assert any(e.operator and e.text == "operator: infeed unload" for e in entries)

    run_pilot(app, body)


def test_escape_stops_all_motion(tmp_path: Path) -> None:
    """Esc stops a jog in progress: the arm is still."""
    app, _ = teach_tui(tmp_path)

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        await pilot.press("3", "right", "right")
        SimTime(screen).wall(0.05)
        await pilot.press("escape")
        assert not screen.session.lead.busy()

    run_pilot(app, body)


def test_r_records_and_l_learns_into_the_tree(tmp_path: Path) -> None:
    """r starts and stops a recording (REC shows meanwhile); l learns it into the tree."""
    app, lib = teach_tui(tmp_path)

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        clock = SimTime(screen)
        await pilot.press("r")
        assert "● REC" in screen.status_bar.text
        for key in ("up",) * 3 + ("space",):
            await pilot.press(key)
            clock.wall(0.3)
        clock.wall(2.0)
        await pilot.press("r")
        await pilot.pause()
        assert "● REC" not in screen.status_bar.text
        assert screen.episodes and (lib.app_dir("demo") / screen.episodes[0]).is_file()
        await pilot.press("l")
        await settle(pilot)
        assert screen.learned is not None
        assert screen.tree.rebuilds == 1 and screen.tree.nodes

    run_pilot(app, body)


SHORT_SCRIPT = """format: 1
steps:
  - jog: {arm: left, to: {element: infeed, slot: next_part}}
  - grip: {arm: left, do: close}
  - jog: {arm: left, to: home}
"""


def test_a_tutor_script_plays_at_the_clocks_pace_then_is_learned(tmp_path: Path) -> None:
    """With --script the screen plays it tick by tick as the clock runs, then learns it."""
    path = tmp_path / "short.yaml"
    path.write_text(SHORT_SCRIPT)
    app = teach_app(session(), "short", Library(tmp_path / "lib"), script=load_script(path),
                    autorun=False)

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        clock = SimTime(screen)
        assert "● REC" in screen.status_bar.text and "tutor script" in screen.status_bar.text
        clock.wall(0.5)
        assert screen.session.world.tick == 50  # the script waits for the clock
        assert screen.player is not None
        for _ in range(40):
            clock.wall(0.5)
            if screen.player is None:
                break
        await settle(pilot)
        assert screen.player is None and screen.learned is not None
        assert [s.type for s in screen.learned.asm.states] == ["RM", "GM", "RM"]

    run_pilot(app, body)
