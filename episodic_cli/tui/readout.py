"""The aiming readout under the cell: the tool point in mm, the nearest target, the grasp cue.

A grasp tolerance of a few mm is finer than one pixel of the cell drawing, so a person aims by
these numbers (docs/learning.md). What they say comes from `sim.aim` (the same targets the
executor resolves); this widget only words them.
"""

from __future__ import annotations

from rich.text import Text
from textual.widgets import Static

from episodic_cli.sim.aim import Aim
from episodic_cli.sim.leadthrough import LEVELS


def readout_text(aim: Aim, level: int, zoomed: bool) -> Text:
    side = aim.arm.rsplit(".", 1)[-1].replace("_", " ")
    out = Text()
    out.append(f"◆ {side}", style="bold")
    out.append(f"  x {aim.x:6.1f}  y {aim.y:6.1f}  yaw {aim.yaw:4.0f}°")
    speeds = "  ".join(
        f"{'[' if n == level else ''}{n}: {v[0]:g}{']' if n == level else ''}"
        for n, v in sorted(LEVELS.items())
    )
    out.append(f"   jog mm/s {speeds}", style="dim")
    out.append(f"   {'z: whole cell' if zoomed else 'z: zoom'}  h: home", style="dim")
    out.append("\n")
    if aim.grasp is not None:
        out.append("● a close takes the part here   ", style="bold green")
    if aim.target is not None:
        out.append(f"→ {aim.target.text()}")
    if aim.part is not None and aim.grasp is None and aim.part.distance < 60:
        out.append(f"   · {aim.part.text()}", style="dim")
    return out


class ToolReadout(Static):
    """Two lines; repainted only when what they say changes."""

    DEFAULT_CSS = """
    ToolReadout { height: 2; padding: 0 1; }
    """

    def __init__(self, *, id: str | None = None, classes: str | None = None) -> None:
        super().__init__("", id=id, classes=classes)
        self.text = ""

    def show(self, aim: Aim | None, level: int, zoomed: bool) -> None:
        text = readout_text(aim, level, zoomed) if aim is not None else Text("")
        if text.plain != self.text:
            self.text = text.plain
            # Its height is fixed (two lines, one when short) and its width is the column's:
            # the text never changes its size, so no layout pass (a whole-screen reflow, at
            # every frame while an arm moves) is needed, only these lines.
            self.update(text, layout=False)
