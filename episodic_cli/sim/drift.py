"""Bodies that touch nothing, moved by the world itself while nothing else can move.

An arm's links are kinematic bodies whose shapes match no collision filter (categories 0 or
mask 0): they are in the space so that the world's hash includes the arm, and no physics acts
on them. While they are the only bodies moving (every other kinematic body still, every
dynamic one asleep), a physics step would do nothing but move them, and pymunk does that with
two sums per body (cpBodyUpdatePosition): ``p += (v + v_bias) * dt`` and
``angle += (w + w_bias) * dt``, the biases 0 for a kinematic body. ``Drift`` does the very
same sums, in the same order, so the poses are the same floats as stepping would give, and it
writes them back to the bodies before any bridge's tick and when World.step returns. Their
shapes' cached bounds are brought up to date by the next physics step, as pymunk does anyway;
nothing queries a shape that matches no filter.

The rule the world's skipping always had holds here too: whatever changes a body's velocity
(a bridge's tick, a command, a part set going) clears ``PartRegistry.at_rest``, and the world
looks again before it skips another step.
"""

from __future__ import annotations

import pymunk

_SET_POSITION = pymunk.Body.position.fset
_SET_ANGLE = pymunk.Body.angle.fset


def touches_nothing(body: pymunk.Body) -> bool:
    """Whether no shape of ``body`` can collide with anything (its filter matches nothing)."""
    return all(s.filter.categories == 0 or s.filter.mask == 0 for s in body.shapes)


def is_moving(body: pymunk.Body) -> bool:
    """Whether a kinematic body has a velocity. Its mass is infinite, so its kinetic energy
    is infinite when it moves and 0 when still: one read instead of two. (A speed whose
    square underflows, below 1e-154 mm/s, reads as still: it moves nothing by a micrometre
    in the life of a cell.)"""
    return bool(body.kinetic_energy)


class Drift:
    """The touch-nothing bodies that move, each with its pose and what a tick adds to it."""

    __slots__ = ("_state", "shown")

    def __init__(self, bodies: list[pymunk.Body], dt: float) -> None:
        self.shown = True  # the bodies show the poses
        self._state = []
        for body in bodies:
            p, v, w, a = body.position, body.velocity, body.angular_velocity, body.angle
            # (v + 0.0): pymunk adds the body's velocity bias, always 0 here, before the
            # product; kept so that even the sign of a zero comes out the same.
            dx, dy, da = (v.x + 0.0) * dt, (v.y + 0.0) * dt, (w + 0.0) * dt
            # A sum that adds 0 leaves the float as it is (but for -0.0): not written back.
            moves = bool(dx or dy or p.x == 0.0 or p.y == 0.0)
            turns = bool(da) or a == 0.0
            self._state.append([body, p.x, p.y, a, dx, dy, da, moves, turns])

    def advance(self, ticks: int) -> None:
        """Move every body as ``ticks`` physics steps would (shown by ``show``)."""
        for entry in self._state:
            _, x, y, a, dx, dy, da, _, _ = entry
            for _ in range(ticks):
                x += dx
                y += dy
                a += da
            entry[1], entry[2], entry[3] = x, y, a
        self.shown = False

    def show(self) -> None:
        """Write the poses to the bodies (World.step: before a bridge's tick, on return)."""
        for body, x, y, a, _, _, _, moves, turns in self._state:
            if moves:
                _SET_POSITION(body, (x, y))
            if turns:
                _SET_ANGLE(body, a)
        self.shown = True
