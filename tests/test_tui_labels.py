"""Text on the cell drawing: labels on bare floor, glyphs on their shapes, readable colours."""

from __future__ import annotations

from rich.color import ColorSystem

from episodic_cli.cell.snapshot import Circle, Label, Polygon, Snapshot
from episodic_cli.tui.labels import place_labels
from episodic_cli.tui.raster import rasterise
from episodic_cli.tui.strips import readable

FLOOR = "#3a3a3a"


def _table(*shapes: object) -> Snapshot:
    table = Polygon(((0, 0), (100, 0), (100, 100), (0, 100)), FLOOR, fill=True, layer=0)
    return Snapshot(0, 0.0, (100.0, 100.0), (table, *shapes), ())  # type: ignore[arg-type]


def test_label_moves_off_a_shape_under_it() -> None:
    """A label anchored on a filled box is written beside it, on floor."""
    box = Polygon(((20, 40), (60, 40), (60, 60), (20, 60)), "#ff0000", fill=True, layer=2)
    frame = rasterise(_table(box, Label((25, 50), "box")), 100, 100)
    (line, col, text, _), = frame.labels
    red = 0xFF0000
    assert text == "box"
    for x in range(col, col + 3):
        assert red not in (frame.pixels[2 * line][x], frame.pixels[2 * line + 1][x])


def test_label_is_shortened_to_its_element_name_when_the_whole_does_not_fit() -> None:
    """With room for 6 cells only, "tester: loaded" shows as "tester"."""
    bare = [[True] * 6 + [False] * 14]
    placed = place_labels([(0, 0, "tester: loaded", 0xFFFFFF)], [], bare, 20)
    assert [p[2] for p in placed] == ["tester"]


def test_label_without_room_is_left_out() -> None:
    """No bare cell at all: the label is dropped rather than written over the drawing."""
    bare = [[False] * 20 for _ in range(3)]
    assert place_labels([(1, 2, "good", 0xFFFFFF)], [], bare, 20) == []


def test_part_and_slot_glyphs_are_on_their_cells() -> None:
    """A circle with a mark puts its glyph on the cell of its centre; the front one wins."""
    slot = Circle((50, 50), 5, "#56606a", fill=False, layer=1, mark="·")
    part = Circle((50, 50), 3, "#d8c060", mark="●")
    lonely = Circle((20, 80), 5, "#56606a", fill=False, layer=1, mark="·")
    frame = rasterise(_table(slot, part, lonely), 100, 100)
    glyphs = {(line, col): text for line, col, text, _ in frame.labels}
    assert glyphs[(25, 50)] == "●"
    assert glyphs[(10, 20)] == "·"


def test_text_colour_that_rounds_to_the_floor_is_replaced() -> None:
    """In 16 colours a dark grey glyph on the dark floor would vanish: it is drawn white."""
    slot, floor = 0x56606A, 0x3A3A3A
    assert readable(slot, floor, ColorSystem.STANDARD) == 0xFFFFFF


def test_text_colour_that_stands_out_is_kept() -> None:
    """A yellow part glyph on the dark floor keeps its colour in every colour system."""
    for system in (ColorSystem.STANDARD, ColorSystem.EIGHT_BIT, ColorSystem.TRUECOLOR):
        assert readable(0xD8C060, 0x3A3A3A, system) == 0xD8C060
