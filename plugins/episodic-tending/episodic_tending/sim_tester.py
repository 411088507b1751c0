"""The test machine in simulation: walls, a sliding door, a chamber, a timed test.

Geometry (``size`` is the footprint): the door side is the side facing the nearest robot. Half
of that side, toward the robot, is the opening into the chamber; the other half is solid and
hides the door when it is open (the door slides along the front into that pocket). The walls
and the door are static / kinematic pymunk segments and obstacles the arms must not pass; the
chamber is a sensor and the interaction zone. The load point is the chamber's centre; the
``front`` slot is the approach point in front of the door: a straight line from the front
to the load point passes the doorway, a straight line from most other places hits a wall.

The door body takes ``DOOR_TIME`` to slide and blocks the arm wherever it is. A door command
changes the state once the door is all the way: open_door when it is fully open, so
"ready_to_get" really means an arm can go in, and close_door when it is shut, so
"machine_full" really means the door is closed (an arm that waits for it does not move off
past a door still sliding). The element variable ``door`` tells where the door is: closed,
opening, open, closing (or stuck). A close_door with a tool in the doorway is ``error`` (the
door closes on it), and so is a tool getting into the doorway while the door slides shut (the
door stops on it, ``stuck``); reset needs the doorway clear.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import pymunk

from episodic_cli.api import Bridge, Command, Element, Obstacle, Point, Rect, Zone
from episodic_tending.sim_common import ACTIVE_COLOUR, point_of
from episodic_tending.sim_part import mark_result, mark_testing

if TYPE_CHECKING:  # drawn only on a screen: a headless run loads no canvas
    from episodic_cli.api import Canvas

DOOR_TIME = 0.5  # s to open or close
WALL_R = 5.0  # walls and door are 10 mm thick
ZONE_IN = 15.0  # the tool must be this far inside the door line to be in …
ZONE_OUT = 15.0  # … and this far out of it to have left
DOOR_CLEAR = 50.0  # a tool this close to the chamber blocks the closing door
FRONT_OUT = 95.0  # the approach point's distance in front of the door line
CAPACITY = 1
_STATE_FILL = {"test_running": "#c8b040", "result_positive": "#3c8c50",
               "result_negative": "#a04040", "error": "#ff4040"}
_DOOR_OPENED = {"machine_empty": "ready_to_get", "machine_full": "part_loaded",
                "result_positive": "ready_to_give", "result_negative": "ready_to_give"}
_DOOR_CLOSED = {"ready_to_get": "machine_empty", "part_loaded": "machine_full"}
# the states a closing door can be in when a tool gets in its way (its ESM has → error)
_MAY_JAM = ("ready_to_get", "part_loaded", "machine_empty", "machine_full")


class TestMachineBridge(Bridge):
    """Walls, a kinematic door, a sensor chamber, a test that takes ``test_time``."""

    __test__ = False  # not a pytest class, whatever its name

    def setup(self) -> None:
        o = self.options
        world = self.world
        cx, cy = point_of(o["at"])
        sx, sy = point_of(o["size"])
        bases = world.robot_bases()
        target = min(bases, key=lambda b: (b[0] - cx) ** 2 + (b[1] - cy) ** 2) if bases \
            else (cx, cy - 1.0)
        dx, dy = target[0] - cx, target[1] - cy
        # The outward normal of the door side: the axis direction closest to the robot.
        normals = [(0.0, -1.0), (1.0, 0.0), (0.0, 1.0), (-1.0, 0.0)]
        nx, ny = max(normals, key=lambda n: n[0] * dx + n[1] * dy)
        width, depth = (sx, sy) if nx == 0.0 else (sy, sx)
        ux, uy = -ny, nx  # along the front
        fx, fy = cx + nx * depth / 2, cy + ny * depth / 2  # middle of the front
        side = 1.0 if (target[0] - fx) * ux + (target[1] - fy) * uy >= 0 else -1.0

        def at(a: float, b: float) -> Point:
            """Cell point of local (a along the front, b inward from the front)."""
            return (fx + a * ux - b * nx, fy + a * uy - b * ny)

        half = width / 2
        self.width, self.depth = width, depth
        self.side, self.u = side, (ux, uy)
        self.walls = [
            (at(-half, depth), at(half, depth)),  # back
            (at(-half, 0), at(-half, depth)),
            (at(half, 0), at(half, depth)),
            (at(0, 0), at(0, depth)),  # chamber | pocket
            (at(-side * half, 0), at(0, 0)),  # pocket front
        ]
        self.door_closed = (at(0, 0), at(side * half, 0))
        self.travel = half  # the door slides this far into the pocket
        self.door_ticks = max(1, round(DOOR_TIME / world.dt))
        self.door_k = 0  # ticks of opening done: 0 closed … door_ticks open
        self.open_mm = 0.0
        self.door_dir = 0  # +1 opening, -1 closing
        self._open_by = "sim"  # who asked for the opening under way
        self._close_by = "sim"  # … and for the closing
        a, b = at(0, 0), at(side * half, depth)
        self.chamber = Rect(min(a[0], b[0]), min(a[1], b[1]), max(a[0], b[0]), max(a[1], b[1]))
        self.load_point = self.chamber.centre
        # The approach point: in front of the opening's middle, far enough out that a wrist
        # there is clear of the door line. Go through it in and out of the chamber.
        self.front = at(side * half / 2, -FRONT_OUT)
        self.zone = Zone(self, self.name, self.chamber.grown(-ZONE_IN),
                         self.chamber.grown(ZONE_OUT))
        world.add_zone(self.zone)
        self.blocked_area = self.chamber.grown(DOOR_CLEAR)
        space = world.space
        for p, q in self.walls:
            seg = pymunk.Segment(space.static_body, p, q, WALL_R)
            seg.friction = 0.5
            space.add(seg)
            world.add_obstacle(Obstacle(f"{self.name} wall", p, q, WALL_R))
        sensor = pymunk.Poly(space.static_body, self.chamber.corners())
        sensor.sensor = True
        space.add(sensor)
        self.door_body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        (p, q) = self.door_closed
        mid = ((p[0] + q[0]) / 2, (p[1] + q[1]) / 2)
        self.door_body.position = mid
        door = pymunk.Segment(self.door_body, (p[0] - mid[0], p[1] - mid[1]),
                              (q[0] - mid[0], q[1] - mid[1]), WALL_R)
        door.friction = 0.5
        space.add(self.door_body, door)
        self.door = Obstacle(f"{self.name} door", p, q, WALL_R)
        world.add_obstacle(self.door)
        self.inside: list[int] = []
        self.engaged: int | None = None
        self.test_end = 0  # the tick the running test ends on (0: none)
        self.test_time = float(o.get("test_time", 3.0))
        self.outcomes = list(o.get("outcomes") or ["positive", "negative"])
        self.p_positive = o.get("p_positive")
        self.rng = world.rng(f"{self.name}:{int(o.get('seed') or 0)}")
        self.next_outcome = 0

    def boot(self) -> None:
        self.element.variables["door"] = "closed"
        self.element.boot("machine_empty")

    # -- commands ---------------------------------------------------------------------------
    def command(self, element: Element, cmd: Command) -> str | None:
        tick = self.world.tick
        if cmd.name == "open_door":
            # The state follows when the door is fully open (_door_tick): only then may an
            # arm go in. Asked again while it opens, nothing changes.
            self._open_by = cmd.by
            self._move_door(+1)
            return None
        if cmd.name == "close_door":
            if self._blocker() is not None:
                element.enter("error", tick, "sim")  # the door closes on the tool at once
                return None
            # The state follows when the door is fully closed (_door_tick), as for opening:
            # "machine_full" means the door is shut, and what waits for it waits until then.
            self._close_by = cmd.by
            self._move_door(-1)
            return None
        if cmd.name == "reset":
            blocker = self._blocker()
            if blocker is not None:
                return f"{self.name}: reset refused, {blocker} is still in the doorway"
            element.enter("machine_full" if self.inside else "machine_empty", tick, cmd.by,
                          "reset")
            self._move_door(-1)
            return None
        if cmd.name == "start_test":
            if self.door_dir > 0:
                return f"{self.name}: start_test refused, the door is opening"
            self.test_end = tick + max(1, round(self.test_time / self.world.dt))
            element.enter("test_running", tick, cmd.by, "start_test")
            for pid in self.inside:
                mark_testing(self.world, pid)
            self.world.wake_at(self, self.test_end)
            return None
        return f"{self.name}: unknown command {cmd.name!r}"

    def _move_door(self, direction: int) -> None:
        """Start the door moving (or turn it round); it takes DOOR_TIME for the full way."""
        if not self.door_dir:
            self.world.obstacle_motion(True)
        self.door_dir = direction
        self.element.variables["door"] = "opening" if direction > 0 else "closing"
        self.world.wake(self)

    def _door_stopped(self) -> None:
        self.door_dir = 0
        self.door_body.velocity = (0.0, 0.0)
        self.world.obstacle_motion(False)

    def _blocker(self) -> str | None:
        for tool in self.world.tools:
            if self.blocked_area.contains(tool.x, tool.y):
                return tool.name
        return None

    # -- each tick while the door moves or a test runs ---------------------------------------
    def advance(self) -> None:
        tick = self.world.tick
        el = self.element
        if self.door_dir:
            self._door_tick()
        if self.test_end == tick:
            self.test_end = 0
            result = self._outcome()
            for pid in self.inside:
                mark_result(self.world, pid, result)
            el.enter(f"result_{result}", tick, "sim")
        if not self.door_dir:
            self.world.wake(self, False)

    def _door_tick(self) -> None:
        dt = self.world.dt
        if self.door_dir < 0 and self._blocker() is not None:
            # A tool got into the doorway while the door was closing: the door stops on it,
            # part open, and the machine is in error until a reset with the doorway clear.
            self._door_stopped()
            self.element.variables["door"] = "stuck"
            if self.element.state in _MAY_JAM:
                self.element.enter("error", self.world.tick, "sim")
            return
        was = self.door_k
        self.door_k = min(max(was + self.door_dir, 0), self.door_ticks)
        new = self.travel * self.door_k / self.door_ticks
        step = new - self.open_mm
        v = -self.side * step / dt
        self.door_body.velocity = (v * self.u[0], v * self.u[1])
        self.open_mm = new
        (p, q) = self.door_closed
        off = -self.side * new
        self.door.a = (p[0] + off * self.u[0], p[1] + off * self.u[1])
        self.door.b = (q[0] + off * self.u[0], q[1] + off * self.u[1])
        self.world.obstacle_moved(abs(step))
        if was == self.door_k:
            # The tick after the last step (the door body comes to rest), or a command that
            # asked for the way the door already is: either way it is at an end now, and the
            # variable and the state say which, whatever order the commands came in.
            self._door_stopped()
            self._arrived()
        elif self.door_k in (0, self.door_ticks):  # there at the end of this tick
            self._arrived()

    def _arrived(self) -> None:
        """The door is at an end: say so, and take the state that follows from it."""
        self.element.variables["door"] = "open" if self.door_k else "closed"
        el = self.element
        if self.door_k and el.state in _DOOR_OPENED:
            el.enter(_DOOR_OPENED[el.state], self.world.tick, self._open_by, "open_door")
            self.on_zone(self.zone)
        elif not self.door_k and el.state in _DOOR_CLOSED:
            el.enter(_DOOR_CLOSED[el.state], self.world.tick, self._close_by, "close_door")

    def _outcome(self) -> str:
        """The next result: drawn with the seeded generator, or the next of the outcomes."""
        n = self.next_outcome
        self.next_outcome += 1  # with the seed, this count fixes the generator's state too
        if self.p_positive is not None:
            return "positive" if self.rng.random() < float(self.p_positive) else "negative"
        return self.outcomes[n % len(self.outcomes)]

    # -- the chamber and the tools -----------------------------------------------------------
    def _door_open(self) -> bool:
        return self.door_k == self.door_ticks and self.door_dir >= 0

    def on_zone(self, zone: Any) -> None:
        el = self.element
        tick = self.world.tick
        if self.engaged is not None:
            if self.zone.inside[self.engaged]:
                return
            self.engaged = None
            if el.state == "getting_object":
                el.enter("part_loaded" if self.inside else "ready_to_get", tick, "sim")
            elif el.state == "giving_object":
                el.enter("ready_to_give" if self.inside else "ready_to_get", tick, "sim")
        if not self._door_open():
            return
        for tool in self.world.tools_in(self.zone):
            if not tool.settled:
                continue
            if el.state == "ready_to_get" and tool.holding is not None:
                self.engaged = tool.index
                el.enter("getting_object", tick, "sim")
                return
            if el.state == "ready_to_give" and tool.open_empty:
                self.engaged = tool.index
                el.enter("giving_object", tick, "sim")
                return

    def receive(self, part: int, point: Point) -> bool:
        if self.element.state != "getting_object" or len(self.inside) >= CAPACITY:
            return False
        if not self.zone.exit.contains(*point):
            return False
        c = self.chamber.grown(-20.0)
        x = min(max(point[0], c.x0), c.x1)
        y = min(max(point[1], c.y0), c.y1)
        self.inside.append(part)
        self.world.part_registry.store(part, self.name, None, x, y)
        return True

    def give_up(self, part: int) -> None:
        if part in self.inside:
            self.inside.remove(part)
        el = self.element
        if not self.inside and el.state in ("part_loaded", "ready_to_give"):
            el.enter("ready_to_get", self.world.tick, "sim")

    def contents(self) -> list[int]:
        return list(self.inside)

    def resolve(self, element: Element, slot: str | None) -> Point | str:
        if slot in (None, "load", "next_free", "next_part"):
            return self.load_point
        if slot == "front":
            return self.front
        return f"{self.name}: unknown slot {slot!r} (slots: load, front)"

    def draw(self, canvas: Canvas) -> None:
        state = self.element.state
        fill = _STATE_FILL.get(state)
        if state in ("getting_object", "giving_object"):
            fill = ACTIVE_COLOUR
        canvas.polygon(self.chamber.corners(), fill or "#4a4a58", fill=True, layer=1)
        for p, q in self.walls:
            canvas.segment(p, q, WALL_R, "#b4b4c4")
        canvas.segment(self.door.a, self.door.b, WALL_R, "#e0a040")
        canvas.label((self.chamber.x0, self.chamber.y1 + 12), f"{self.name}: {state}")

    def digest(self) -> tuple[Any, ...]:
        test_left = self.test_end - self.world.tick if self.test_end else 0
        return (self.door_k, self.door_dir, tuple(self.inside),
                self.engaged, test_left, self.next_outcome)
