"""A person at the teach screen: aiming by the readout, the grasp cue, why a close missed, and a
whole demonstration by keys at human pace (taps, pauses, a missed grip) that learns an app
which runs."""

from __future__ import annotations

from pathlib import Path

import pytest
from run_support import run
from teach_support import SCRIPT
from textual.pilot import Pilot
from tui_support import KeyTutor, run_pilot, settle, teach_tui

from episodic_cli.learn.person import KeyPerson
from episodic_cli.learn.tutor_script import load_script
from episodic_cli.tui.choice import Choice
from episodic_cli.tui.readout import ToolReadout
from episodic_cli.tui.teach_screen import TeachScreen

ARROWS = {"left", "right", "up", "down"}


def screen_of(pilot: Pilot) -> TeachScreen:
    screen = pilot.app.screen
    assert isinstance(screen, TeachScreen)
    return screen


def readout(screen: TeachScreen) -> str:
    return screen.query_one(ToolReadout).text


async def _near_part(pilot: Pilot, off: tuple[float, float] = (0.0, 0.0)) -> KeyTutor:
    """Jog by keys to the infeed's next part (plus `off`, mm) and stop there."""
    t = KeyTutor(pilot, screen_of(pilot))
    x, y = t.world.resolve("infeed", "next_part")
    await t.jog_to((x + off[0], y + off[1]))
    t.until(lambda: t.world.elements[t.arm()].state == "standstill", 2.0, "standstill")
    t.screen.sync()
    return t


def test_the_readout_shows_the_tool_point_and_the_nearest_target(tmp_path: Path) -> None:
    """Under the cell: the tool's x, y and yaw in mm, the jog speeds, the nearest target."""
    app, _ = teach_tui(tmp_path)

    async def body(pilot: Pilot) -> None:
        await _near_part(pilot, (0.0, 30.0))
        text = readout(screen_of(pilot))
        assert "◆ left arm" in text and "x  100.0  y  280.0  yaw  -45°" in text
        level = screen_of(pilot).session.lead.speed_level
        speeds = {1: "[1: 10]  2: 50  3: 250", 2: "1: 10  [2: 50]  3: 250",
                  3: "1: 10  2: 50  [3: 250]"}
        assert f"jog mm/s {speeds[level]}" in text
        assert "→ infeed next part 30 mm (30 down)" in text

    run_pilot(app, body)


def test_the_grasp_cue_marks_the_part_a_close_would_take(tmp_path: Path) -> None:
    """Over the part with the gripper open the readout says a close takes it, and the cell
    view rings it; 10 mm off, it does not."""
    app, _ = teach_tui(tmp_path)

    async def body(pilot: Pilot) -> None:
        t = await _near_part(pilot, (10.0, 0.0))
        assert "a close takes the part" not in readout(t.screen)
        assert t.screen.cell_view.grasp is None
        t = await _near_part(pilot)
        assert "a close takes the part" in readout(t.screen)
        assert t.screen.cell_view.grasp == t.world.resolve("infeed", "next_part")

    run_pilot(app, body)


def test_a_close_on_nothing_says_where_the_nearest_part_is(tmp_path: Path) -> None:
    """A close 9 mm right of the part ends closed_empty, and the status bar says why."""
    app, _ = teach_tui(tmp_path)

    async def body(pilot: Pilot) -> None:
        t = await _near_part(pilot, (9.0, 0.0))
        await t.grip()
        t.screen.sync()
        assert t.world.elements["yumi.left_gripper"].state == "closed_empty"
        message = t.screen.status_bar.status.message
        assert message.startswith("closed on nothing: nearest part 9 mm (9 left)")
        assert "a grasp needs 6 mm or less" in message

    run_pilot(app, body)


def test_home_and_zoom_keys(tmp_path: Path) -> None:
    """h leads the arm back to its home pose; z zooms the cell around the tool and back."""
    app, _ = teach_tui(tmp_path)

    async def body(pilot: Pilot) -> None:
        t = await _near_part(pilot)
        await t.press("h")
        t.until(lambda: not t.lead.busy(), 10.0, "going home")
        assert t.world.tool_pose(t.arm())[:2] == pytest.approx(t.lead.arm().home())
        await t.press("z")
        assert t.screen.cell_view.zoomed and "zoomed ×4" in t.screen.status_bar.status.message
        await t.press("z")
        assert not t.screen.cell_view.zoomed

    run_pilot(app, body)


def test_quitting_with_a_recording_asks_and_saving_keeps_it(tmp_path: Path) -> None:
    """ctrl+q while recording asks save / discard / cancel; cancel stays, save keeps it."""
    app, lib = teach_tui(tmp_path)

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        await pilot.press("r")
        await _near_part(pilot)
        await pilot.press("ctrl+q")
        await pilot.pause()
        assert isinstance(pilot.app.screen, Choice)
        await pilot.press("c")
        await pilot.pause()
        assert pilot.app.screen is screen and screen.session.recorder is not None
        await pilot.press("ctrl+q")
        await pilot.pause()
        await pilot.press("s")
        await pilot.pause()

    run_pilot(app, body)
    kept = list((lib.app_dir("demo") / "episodes").glob("*.jsonl"))
    assert len(kept) == 1  # the demonstration stays, learned or not


def test_quitting_and_discarding_drops_the_recording(tmp_path: Path) -> None:
    """ctrl+q, d: the recording under way is dropped, nothing is left in the library."""
    app, lib = teach_tui(tmp_path)

    async def body(pilot: Pilot) -> None:
        await pilot.press("r")
        await _near_part(pilot)
        await pilot.press("ctrl+q")
        await pilot.pause()
        await pilot.press("d")
        await pilot.pause()

    run_pilot(app, body)
    assert not list(lib.app_dir("demo").glob("episodes/*"))


@pytest.mark.slow
def test_a_person_teaching_by_keys_at_human_pace_gets_a_working_app(tmp_path: Path) -> None:
    """Taps with pauses, holds, halts, overshoots and a missed grip on the real screen: the
    screen shows the grasp cue and why the close missed, learning checks out, and the saved
    app sorts the infeed."""
    app, lib = teach_tui(tmp_path, name="person")
    cues: list[str] = []
    messages: list[str] = []

    async def body(pilot: Pilot) -> None:
        screen = screen_of(pilot)
        keys = KeyTutor(pilot, screen)
        person = KeyPerson(screen.session.world, screen.session.lead, seed=3)
        await pilot.press("r")
        for item in person.inputs(load_script(SCRIPT)):
            if item is None:
                screen.advance(1)  # what the sim clock does between two looks at the screen
                continue
            screen.sync()
            messages.append(screen.status_bar.status.message)
            if isinstance(item, tuple):
                await keys.palette(" ".join(item))
                person.refusal = None
                continue
            if item == "space":
                cues.append(readout(screen))
            await keys.press(item)
            person.refusal = (screen.status_bar.status.message or None) if item in ARROWS \
                else None
        assert person.missed
        await pilot.press("r", "l")
        await settle(pilot)
        assert screen.checked is not None and screen.checked.ok, screen.checked.findings()
        await pilot.press("s")
        assert screen.saved

    run_pilot(app, body)
    assert any("a close takes the part" in c for c in cues)
    assert any(m.startswith("closed on nothing: nearest part") for m in messages)
    report, _ = run(lib, app="person")
    assert report["status"] == "completed", report["exception"]
    assert report["parts_done"] == 6
