"""SVG snapshots of the teach and run screens (pytest-textual-snapshot; Textual pinned in the
test extra): 80×24 and 160×48, true colour and NO_COLOR. `pytest --snapshot-update` rewrites
them after a deliberate change of the screens; look at the new ones before committing."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from tui_support import colour_env, learned_app, run_tui, teach_tui

SIZES = [(80, 24), (160, 48)]


async def _settle(pilot: Any) -> None:
    """Human pace: a pause, then the view drawn from the (sim-clocked) world."""
    await pilot.pause()
    pilot.app.screen.cell_view.redraw(force=True)
    await pilot.pause()


@pytest.mark.parametrize("mode", ["truecolor", "nocolor"])
@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_teach_screen_snapshot(snap_compare: Any, tmp_path: Path, monkeypatch: Any,
                               size: tuple[int, int], mode: str) -> None:
    """The teach screen looks as committed."""
    colour_env(monkeypatch, mode)
    app, _ = teach_tui(tmp_path)
    assert snap_compare(app, terminal_size=size, run_before=_settle)


@pytest.mark.parametrize("mode", ["truecolor", "nocolor"])
@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_run_screen_snapshot(snap_compare: Any, tmp_path: Path, monkeypatch: Any,
                             size: tuple[int, int], mode: str) -> None:
    """The run screen of the shipped app looks as committed."""
    colour_env(monkeypatch, mode)
    learned, lib = learned_app(tmp_path)
    assert snap_compare(run_tui(learned, lib), terminal_size=size, run_before=_settle)
