"""Where the cell view writes its text: labels on bare floor only, glyphs on their shapes.

A label written over a tray or a machine hides the very thing it names, and in a small
terminal every label lands on something. So each label is moved to the nearest run of terminal
cells where nothing but the floor is drawn (a few lines up or down, a few columns aside); when
there is none, it is shortened to the element's name, and left out when even that does not fit
(the element panel names every element). The robot is avoided too: while an arm stands over a
label's place the label moves aside, and it comes back when the arm has gone.

Glyphs ("marks": a part, an empty slot, a tool) are single cells put where their shape is,
over whatever is drawn there: they are what tells a part from a slot without colour.
"""

from __future__ import annotations

from collections.abc import Sequence
from operator import and_, eq

Pixels = list[list[int]]
Text = tuple[int, int, str, int]  # line, column, text, colour

# Candidate offsets from a label's anchor, nearest first: lines weigh more than columns,
# since a label a line off still reads as belonging to its shape, one far aside does not.
_OFFSETS = sorted(
    ((dl, dc) for dl in range(-3, 4) for dc in range(-10, 11)),
    key=lambda o: (3 * abs(o[0]) + abs(o[1]), abs(o[0]), o[1]),
)


def bare_cells(ground: Pixels, scene: Pixels, lines: int, width: int) -> list[list[bool]]:
    """Per terminal cell: True when both its pixels in `scene` are the floor's in `ground`
    (nothing is drawn on it)."""
    out = []
    for line in range(lines):
        g0, g1 = ground[2 * line], ground[2 * line + 1]
        s0, s1 = scene[2 * line], scene[2 * line + 1]
        if g0 == s0 and g1 == s1:
            out.append([True] * width)
        else:  # map() keeps the per-cell loop in C: this runs for every line of every frame
            out.append(list(map(and_, map(eq, g0, s0), map(eq, g1, s1))))
    return out


def place_labels(labels: Sequence[Text], marks: Sequence[Text], bare: list[list[bool]],
                 width: int) -> list[Text]:
    """Each label moved onto bare floor (shortened or dropped when there is none)."""
    lines = len(bare)
    free = [row[:] for row in bare]
    for line, col, _, _ in marks:
        if 0 <= line < lines and 0 <= col < width:
            free[line][col] = False
    placed = []
    for line, col, text, fg in labels:
        for candidate in _shorter(text):
            spot = _find(free, line, col, len(candidate), width)
            if spot is not None:
                at_line, at_col = spot
                for x in range(at_col - 1, at_col + len(candidate) + 1):  # a gap to the next
                    if 0 <= x < width:
                        free[at_line][x] = False
                placed.append((at_line, at_col, candidate, fg))
                break
    return placed


def _shorter(text: str) -> list[str]:
    """The label, then its element's name alone ("tester: loaded" → "tester")."""
    out = [text]
    name = text.split(":", 1)[0].rstrip()
    if name and name != text:
        out.append(name)
    return out


def _find(free: list[list[bool]], line: int, col: int, n: int,
          width: int) -> tuple[int, int] | None:
    lines = len(free)
    for dl, dc in _OFFSETS:
        at_line, at_col = line + dl, min(max(col + dc, 0), width - n)
        if not 0 <= at_line < lines or at_col < 0:
            continue
        row = free[at_line]
        if all(row[at_col:at_col + n]) and len(row[at_col:at_col + n]) == n:
            return at_line, at_col
    return None
