"""The paper's training, taught entirely by key presses on the teach screen."""

from __future__ import annotations

from pathlib import Path

import pytest
from learn_support import behaviour
from teach_support import teach
from textual.pilot import Pilot
from tui_support import KeyTutor, run_pilot, settle, teach_shipped_task, teach_tui

from episodic_cli.tui.teach_screen import TeachScreen


@pytest.mark.slow
def test_teaching_by_keys_learns_the_shipped_scripts_asm(tmp_path: Path) -> None:
    """Jogging, the gripper and palette commands by keys give the script's ASM; s saves it."""
    app, lib = teach_tui(tmp_path, name="keys")
    scripted, _ = teach(tmp_path)

    async def body(pilot: Pilot) -> None:
        screen = pilot.app.screen
        assert isinstance(screen, TeachScreen)
        await pilot.press("r")
        await teach_shipped_task(KeyTutor(pilot, screen))
        await pilot.press("r", "l")
        await settle(pilot)
        assert screen.learned is not None, screen.status_bar.text
        assert behaviour(screen.learned.asm) == behaviour(scripted)
        assert screen.tree.nodes.keys() == {s.id for s in screen.learned.asm.states}
        await pilot.press("s")
        assert lib.load("keys").asm == screen.learned.asm

    run_pilot(app, body)
