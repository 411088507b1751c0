"""Two of a person's habits, taught in the real sim, that learned wrong before (docs/learning.md):
a via-point close to the end of a motion, and a missed grip inside the loop."""

from __future__ import annotations

from pathlib import Path

from learn_support import behaviour
from run_support import run
from teach_support import SCRIPT, script_variant

from episodic_cli.learn.tutor_script import load_script
from episodic_cli.run.library_ops import teach_headless
from episodic_cli.store.cell_file import load_cell
from episodic_cli.store.library import Library

# The shipped script with the way into the tester through a point just in front of the door,
# 55 mm before where the person stops, just inside the door (instead of the front slot).
THROUGH_THE_DOOR = SCRIPT.read_text().replace(
    "  - jog: {arm: left, to: {element: tester, slot: front}}\n"
    "  - jog: {arm: left, to: {element: tester}}\n",
    "  - jog: {arm: left, to: [275, 400]}\n  - jog: {arm: left, to: [275, 455]}\n")

# The shipped script whose second pick from the infeed closes 12 mm off the part (slot 1 is at
# (160, 250)), opens, moves onto it and closes again.
MISS_IN_THE_LOOP = SCRIPT.read_text().replace(
    "  # --- part 2: the same, the test is negative, sort into bad\n"
    "  - jog: {arm: left, to: {element: infeed, slot: next_part}}\n"
    "  - grip: {arm: left, do: close}\n",
    "  # --- part 2: the same, the test is negative, sort into bad\n"
    "  - jog: {arm: left, to: [172, 250]}\n"
    "  - grip: {arm: left, do: close}\n"
    "  - grip: {arm: left, do: open}\n"
    "  - jog: {arm: left, to: [160, 250]}\n"
    "  - grip: {arm: left, do: close}\n",
)


def _teach(tmp: Path, text: str, name: str) -> tuple[Library, object]:
    from teach_support import CELL, kinds

    tmp.mkdir(parents=True, exist_ok=True)
    lib = Library(tmp / "lib")
    k = kinds()
    app = teach_headless(lib, name, load_cell(str(CELL), k), k,
                         load_script(script_variant(tmp, text)))
    return lib, app


def test_a_via_point_just_before_the_end_is_kept_and_the_app_runs(tmp_path: Path) -> None:
    """In through a point 55 mm before the end: kept, so the app goes in through the door."""
    assert THROUGH_THE_DOOR.count("[275, 400]") == 4
    lib, app = _teach(tmp_path, THROUGH_THE_DOOR, "door")
    put = next(s for s in app.asm.states if s.label == "move left arm → put into tester")
    assert (0.0, -120.0, "tester") in put.actions[0].via
    report, _ = run(lib, app="door")
    assert report["status"] == "completed", report["exception"]
    assert report["parts_done"] == 6


def test_a_missed_grip_inside_the_loop_learns_the_clean_app(tmp_path: Path) -> None:
    """The miss in the second cycle is discarded: the app is the clean script's, and runs."""
    assert "[172, 250]" in MISS_IN_THE_LOOP
    lib, app = _teach(tmp_path, MISS_IN_THE_LOOP, "miss")
    _, clean = _teach(tmp_path / "clean", SCRIPT.read_text(), "clean")
    assert behaviour(app.asm) == behaviour(clean.asm)
    report, _ = run(lib, app="miss")
    assert report["status"] == "completed", report["exception"]
    assert report["containers"]["good"]["positive"] == 3
    assert report["containers"]["bad"]["negative"] == 3
