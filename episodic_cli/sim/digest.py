"""Two views of a world: the plain-data snapshot for drawing and the state hash.

The hash covers every element's state and variables, each bridge's own digest (timers,
counters), every part, and every pymunk body's position, angle and velocities read in one
batch call, all floats rounded to 1e-6, so two runs that agree to a micrometre hash the same.
"""

from __future__ import annotations

import hashlib
from typing import TYPE_CHECKING, Any

import pymunk.batch

if TYPE_CHECKING:
    from episodic_cli.cell.snapshot import Snapshot
    from episodic_cli.sim.world import World

_BODY_FIELDS = (pymunk.batch.BodyFields.POSITION | pymunk.batch.BodyFields.ANGLE
                | pymunk.batch.BodyFields.VELOCITY | pymunk.batch.BodyFields.ANGULAR_VELOCITY)
_PART_COLOURS = {"positive": "#3cb371", "negative": "#e05050"}
_UNTESTED = "#d8c060"
# A part's result in its glyph too, so that it reads without colour (NO_COLOR, 16 colours).
_PART_MARKS = {"positive": "✓", "negative": "✗"}
PART_MARK = "●"  # an untested part


def draw_snapshot(world: World) -> Snapshot:
    # The snapshot types only when a world is drawn: a headless run hashes, never draws.
    from episodic_cli.cell.snapshot import Canvas, ElementView, Snapshot

    canvas = Canvas()
    w, h = world.cell.size
    canvas.polygon([(0, 0), (w, 0), (w, h), (0, h)], "#3a3a3a", fill=True, layer=0)
    for bridge in world.bridges:
        bridge.draw(canvas)
    for info in world.part_registry.info():
        result = info.result or ""
        canvas.circle((info.x, info.y), 14.0, _PART_COLOURS.get(result, _UNTESTED),
                      mark=_PART_MARKS.get(result, PART_MARK))
    views = tuple(
        ElementView(name, e.machine.name, e.state, e.active, e.machine.state(e.state).name)
        for name, e in world.elements.items()
    )
    tools = tuple((name, *arm.pose()) for name, arm in world.arms.items())
    return Snapshot(world.tick, world.time, (float(w), float(h)), canvas.shapes(), views, tools)


def state_hash(world: World) -> str:
    h = hashlib.sha256()
    h.update(str(world.tick).encode())
    for name, e in world.elements.items():
        h.update(repr((name, e.state, _plain(sorted(e.variables.items())))).encode())
    for bridge in world.bridges:
        h.update(repr(_plain(bridge.digest())).encode())
    for part in world.part_registry.parts.values():
        h.update(repr(_plain((part.id, part.mode, part.where, part.slot, part.result,
                              part.x, part.y))).encode())
    buf = pymunk.batch.Buffer()
    pymunk.batch.get_space_bodies(world.space, _BODY_FIELDS, buf)
    floats = memoryview(buf.float_buf()).cast("d")
    h.update(",".join(_num(v) for v in floats).encode())
    return h.hexdigest()


def _num(v: float) -> str:
    r = round(v, 6)
    return "0" if r == 0 else repr(r)


def _plain(value: Any) -> Any:
    """Floats rounded to 1e-6 (and -0 made 0), containers walked."""
    if isinstance(value, float):
        r = round(value, 6)
        return 0.0 if r == 0 else r
    if isinstance(value, list | tuple):
        return tuple(_plain(v) for v in value)
    if isinstance(value, dict):
        return tuple((k, _plain(v)) for k, v in value.items())
    return value
