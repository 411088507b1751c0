"""A person at the keyboard, simulated: plays a tutor script the way people really teach.

A script says what to do (`jog to the infeed's next part`); a person does it by eye and by
hand. This tutor looks at the live cell for every jog (where the part really lies), and then
moves the way a person leads a robot with keys: to coordinates, never exactly on target
(noise inside the gripper's grasp tolerance), in 2–5 stop-and-go pieces with pauses, past the
target and back (overshoot and correct), sometimes around a slight detour, with reaction
pauses before each grip and command, at changing jog speeds, and with one missed grip (the
gripper closes 10–15 mm off the part, on nothing; the person opens it, moves onto the part
and closes again).

It drives only the lead-through API, like `Tutor`, and records nothing itself: the learner
still sees only the recording. The tests and `bench/human_demo.py` teach the shipped task
with it, seed by seed, to check that a person's demonstration learns as well as a script.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable, Generator, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

from episodic_cli.learn.tutor import Tutor, TutorError
from episodic_cli.learn.tutor_script import Grip, Jog, ScriptStep, TutorScript
from episodic_cli.model.roles import DEFAULT_ROBOT, GRIPPER_DONE, STANDSTILL

if TYPE_CHECKING:
    from episodic_cli.cell.port import KeyLead, LeadThroughPort, ViewPort
    from episodic_cli.run.session import Session

Pt = tuple[float, float]


@dataclass(frozen=True)
class Habits:
    """How a person moves; every range is drawn from uniformly, per motion or per pause."""

    pieces: tuple[int, int] = (2, 5)  # stop-and-go pieces of one motion
    pause_s: tuple[float, float] = (0.1, 1.5)  # between pieces
    reaction_s: tuple[float, float] = (0.2, 1.2)  # before a grip, a command, after a wait
    wobble_mm: float = 6.0  # sideways off the straight line, at the stops between pieces
    aim_mm: float = 3.5  # where a motion ends, off the target (grasp tolerance is 6 mm)
    home_aim_mm: float = 12.0  # a person parks near home, not on it
    overshoot: float = 0.5  # chance of going past the target and correcting
    overshoot_mm: tuple[float, float] = (5.0, 20.0)
    detour: float = 0.3  # chance of a slight detour on a long approach
    detour_mm: tuple[float, float] = (20.0, 45.0)
    miss_mm: tuple[float, float] = (10.0, 15.0)  # the missed grip's offset from the part
    misses: int = 1  # missed grips in the demonstration (in the first or second cycle)
    speeds: tuple[float, ...] = (50.0, 100.0, 250.0)  # jog speeds a person switches between


class PersonTutor(Tutor):
    """Plays `script` as a person would; `seed` fixes every habit drawn (deterministic)."""

    def __init__(self, world: ViewPort, lead: LeadThroughPort, step: Callable[[], None],
                 robot: str = DEFAULT_ROBOT, seed: int = 0, habits: Habits | None = None) -> None:
        super().__init__(world, lead, step, robot)
        self.seed = seed
        self.habits = habits or Habits()
        self.rng = random.Random(seed)
        self.missed: list[int] = []  # script lines of the grips that were missed

    def ticks(self, script: TutorScript) -> Iterator[None]:
        steps = script.steps
        miss = missed_grips(steps, self.rng, self.habits.misses)
        for k, st in enumerate(steps):
            try:
                if isinstance(st, Jog):
                    nxt = steps[k + 1] if k + 1 < len(steps) else None
                    yield from self._approach(st, nxt, k + 1 in miss)
                elif isinstance(st, Grip) and k in miss:
                    yield from self._missed_grip(st, steps[k - 1])
                else:
                    yield from self._pause(self.habits.reaction_s)
                    yield from self.do(st, script, self.rng)
            except TutorError as exc:
                raise TutorError(f"{script.path}:{st.line}: {exc}") from None

    # ---- motions
    def _approach(self, st: Jog, nxt: ScriptStep | None, will_miss: bool) -> Iterator[None]:
        h, rng = self.habits, self.rng
        arm = self.arm(st.arm)
        goal = self._aim_point(st, nxt)
        if will_miss:
            end = self._miss_point(goal)
        else:
            end = _jitter(rng, goal, h.home_aim_mm if st.to.pose else h.aim_mm)
        x0, y0, _ = self.world.tool_pose(arm)
        start = (x0, y0)
        dist = math.dist(start, end)
        points: list[Pt] = []
        if dist > 30.0:
            n = rng.randint(*h.pieces)
            cuts = sorted(rng.uniform(0.15, 0.9) for _ in range(n - 1))
            ux, uy = (end[0] - x0) / dist, (end[1] - y0) / dist
            detour_at = rng.randrange(len(cuts)) if cuts and dist > 200 and \
                rng.random() < h.detour else None
            for i, f in enumerate(cuts):
                side = rng.uniform(-h.wobble_mm, h.wobble_mm)
                if i == detour_at and f < 0.6:
                    side = math.copysign(rng.uniform(*h.detour_mm), rng.uniform(-1, 1))
                points.append((x0 + f * (end[0] - x0) - uy * side,
                               y0 + f * (end[1] - y0) + ux * side))
        if dist > 10.0 and rng.random() < h.overshoot:
            over = rng.uniform(*h.overshoot_mm)
            ux, uy = (end[0] - x0) / dist, (end[1] - y0) / dist
            points.append((end[0] + ux * over, end[1] + uy * over))
        points.append(end)
        last = start  # the last place the tool stopped on the way, clear of everything
        for p in points:
            reached = yield from self._jog_piece(arm, p, end)
            tries = 0
            while not reached and p == end:
                # it ran into something: back to where it was clear, then across and straight
                # in, the way a person tries again after bumping a wall (a miss that cannot
                # be reached there misses on another side)
                tries += 1
                if tries > 6:
                    raise TutorError(self.world.motion(arm).refusal or f"{arm} did not arrive")
                if will_miss:
                    p = end = self._miss_point(goal)
                yield from self._jog_piece(arm, last, last)
                yield from self._jog_piece(arm, (end[0], last[1]), end)
                reached = yield from self._jog_piece(arm, end, end)
            if reached:
                last = p
            yield from self._pause(h.pause_s)

    def _miss_point(self, goal: Pt) -> Pt:
        return miss_point(self.rng, goal, self.habits.miss_mm)

    def _aim_point(self, st: Jog, nxt: ScriptStep | None) -> Pt:
        """Where the person aims: the target, or the part they see there for a pick."""
        goal = self.resolve(st.arm, st.to)
        if isinstance(nxt, Grip) and nxt.do == "close" and st.to.element is not None:
            near = [(math.dist(goal, (p.x, p.y)), (p.x, p.y)) for p in self.world.parts()
                    if p.where is not None and "gripper" not in p.where]
            near = [n for n in near if n[0] < 30.0]
            if near:
                return min(near)[1]
        return goal

    def _jog_piece(self, arm: str, point: Pt, end: Pt) -> Generator[None, None, bool]:
        """Lead the tool to `point`; whether it got there (a refusal leaves that stop out)."""
        speed = self.rng.choice(self.habits.speeds)
        if math.dist(point, end) < 40.0:
            speed = min(speed, 50.0)  # close to the target a person slows down
        if self.lead.jog_to(arm, point, speed):
            return False
        yield from self._until(lambda: not self.lead.busy(arm), 120.0, f"{arm} did not arrive")
        return not self.world.motion(arm).refusal

    # ---- grips
    def _missed_grip(self, st: Grip, approach: ScriptStep) -> Iterator[None]:
        """Close off the part (on nothing), open, move onto the part, close again."""
        h = self.habits
        self.missed.append(st.line)
        yield from self._pause(h.reaction_s)
        yield from self._grip(st.arm, "close")
        yield from self._pause(h.reaction_s)
        yield from self._grip(st.arm, "open")
        yield from self._pause(h.pause_s)
        assert isinstance(approach, Jog)
        goal = self._aim_point(approach, st)
        end = _jitter(self.rng, goal, h.aim_mm)
        if not (yield from self._jog_piece(self.arm(st.arm), end, end)):
            raise TutorError(self.world.motion(self.arm(st.arm)).refusal or "no way to the part")
        yield from self._pause(h.reaction_s)
        yield from self._grip(st.arm, "close")

    def _grip(self, side: str, do: str) -> Iterator[None]:
        yield from self.do(Grip(side, do), TutorScript("", ()), self.rng)

    def _pause(self, span: tuple[float, float]) -> Iterator[None]:
        for _ in range(round(self.rng.uniform(*span) / self.world.dt)):
            yield


def missed_grips(steps: tuple[ScriptStep, ...], rng: random.Random, n: int) -> set[int]:
    """Which of the script's picks (a close right after a jog) the person misses: `n` of
    those in the first two cycles (the first half of the picks)."""
    picks = [k for k, st in enumerate(steps)
             if isinstance(st, Grip) and st.do == "close" and k > 0
             and isinstance(steps[k - 1], Jog)]
    early = picks[: max(1, len(picks) // 2 + 1)]
    return set(rng.sample(early, min(n, len(early))))


def miss_point(rng: random.Random, goal: Pt, span: tuple[float, float]) -> Pt:
    """A point `span` mm off `goal`, in any direction: where a missed grip closes."""
    a = rng.uniform(0, 2 * math.pi)
    r = rng.uniform(*span)
    return (goal[0] + r * math.cos(a), goal[1] + r * math.sin(a))


def _jitter(rng: random.Random, p: Pt, radius: float) -> Pt:
    a = rng.uniform(0, 2 * math.pi)
    r = radius * math.sqrt(rng.random())
    return (p[0] + r * math.cos(a), p[1] + r * math.sin(a))


# ---- the keyboard: a person who only presses keys ------------------------------------------

LEVEL_STEP = {1: 1.0, 2: 5.0, 3: 25.0}  # mm per press at each jog speed level (leadthrough)
Input = str | tuple[str, str] | None  # a key, a palette command (element, command), a tick


@dataclass(frozen=True)
class KeyHabits:
    """How a person presses keys (times in seconds of sim time)."""

    hold: float = 0.5  # chance that a stretch of presses is a held key rather than taps
    repeat_s: tuple[float, float] = (0.03, 0.08)  # auto-repeat of a held key
    tap_pause_s: tuple[float, float] = (0.1, 0.6)  # between taps
    halt: float = 0.08  # chance, per press, of a longer halt mid-way
    halt_s: tuple[float, float] = (0.5, 1.5)
    reaction_s: tuple[float, float] = (0.3, 1.5)  # before a grip or a command; after a wait
    aim_mm: float = 2.0  # per axis: how close the readout must say the tool is
    overshoot: float = 0.4  # chance of going past a target and coming back
    overshoot_mm: tuple[float, float] = (5.0, 20.0)
    detour: float = 0.25  # chance of an approach through a point off the way
    detour_mm: tuple[float, float] = (20.0, 45.0)
    miss_mm: tuple[float, float] = (10.0, 15.0)
    misses: int = 1
    home_key: float = 0.5  # chance of sending the arm home by its key rather than jogging


class KeyPerson:
    """Teaches a script's task by keys: yields the inputs (`inputs(script)`), and reads the
    cell only as the screen shows it (the tool readout, states, where the parts lie).

    Keys are the teach screen's: arrows, 1/2/3 (jog speed), space (grip), h (home), and
    palette commands as (element, command). Drive it headless with `play_keys`, or through
    the real screen with Pilot (the tests do)."""

    def __init__(self, world: ViewPort, lead: KeyLead, robot: str = DEFAULT_ROBOT, seed: int = 0,
                 habits: KeyHabits | None = None) -> None:
        self.world = world
        self.lead = lead
        self.robot = robot
        self.habits = habits or KeyHabits()
        self.rng = random.Random(seed)
        self.refusal: str | None = None  # what the screen said to the last key (set by driver)
        self.missed: list[int] = []
        self._tutor = Tutor(world, lead, lambda: None, robot)

    def arm(self) -> str:
        return self.lead.arm().name

    def inputs(self, script: TutorScript) -> Iterator[Input]:
        from episodic_cli.learn.tutor_script import ElementCommand, Operator, Wait

        steps = script.steps
        miss = missed_grips(steps, self.rng, self.habits.misses)
        for k, st in enumerate(steps):
            try:
                if isinstance(st, Jog):
                    nxt = steps[k + 1] if k + 1 < len(steps) else None
                    yield from self._travel_to(st, nxt, k + 1 in miss)
                elif isinstance(st, Grip):
                    if k in miss:
                        yield from self._missed_grip(st, steps[k - 1])
                    else:
                        yield from self._grip(st.do)
                elif isinstance(st, ElementCommand | Operator):
                    yield from self._command(st.element, st.do, isinstance(st, ElementCommand))
                elif isinstance(st, Wait):
                    if st.seconds is not None:
                        yield from self._ticks(st.seconds)
                    else:
                        yield from self._wait_for(st.element or "", st.states, st.timeout)
                    yield from self._pause(self.habits.reaction_s)
            except TutorError as exc:
                raise TutorError(f"{script.path}:{st.line}: {exc}") from None

    def _command(self, element: str, name: str, settles: bool) -> Iterator[Input]:
        """ctrl+p and the command; a machine command is watched until it shows."""
        yield from self._pause(self.habits.reaction_s)
        el = self.world.elements[element]
        before = el.state
        yield (element, name)
        if self.refusal:
            raise TutorError(self.refusal)
        if settles:
            yield from self._until(lambda: el.state != before, 5.0)

    def _wait_for(self, element: str, states: tuple[str, ...], timeout: float) -> Iterator[None]:
        el = self.world.elements[element]
        yield from self._until(lambda: el.state in states, timeout)

    # ---- motion by keys
    def _travel_to(self, st: Jog, nxt: ScriptStep | None, will_miss: bool) -> Iterator[None]:
        h, rng = self.habits, self.rng
        if st.to.pose == "home" and rng.random() < h.home_key:
            yield from self._pause(h.reaction_s)
            yield "h"
            yield from self._until(lambda: not self.lead.busy(), 60.0)
            yield from self._settled()
            return
        aimed = _aim(self._tutor, self.world, st, nxt)
        goal = self._miss(aimed) if will_miss else aimed
        x, y, _ = self.world.tool_pose(self.arm())
        dist = math.dist((x, y), goal)
        stops: list[Pt] = []
        if dist > 200 and rng.random() < h.detour:
            f = rng.uniform(0.2, 0.5)
            side = math.copysign(rng.uniform(*h.detour_mm), rng.uniform(-1, 1))
            ux, uy = (goal[0] - x) / dist, (goal[1] - y) / dist
            stops.append((x + f * (goal[0] - x) - uy * side, y + f * (goal[1] - y) + ux * side))
        if dist > 10 and rng.random() < h.overshoot:
            over = rng.uniform(*h.overshoot_mm)
            ux, uy = (goal[0] - x) / dist, (goal[1] - y) / dist
            stops.append((goal[0] + ux * over, goal[1] + uy * over))
        for p in stops:
            yield from self._keys_to(p, strict=False)
        for tries in range(8 if will_miss else 1):
            try:
                yield from self._keys_to(goal, strict=True)
                break
            except TutorError:
                if tries == 7 or not will_miss:
                    raise
                goal = self._miss(aimed)  # that side cannot be reached: miss on another
        yield from self._settled()

    def _keys_to(self, goal: Pt, strict: bool) -> Iterator[Input]:
        """Press arrows until the readout is within aim of `goal`: one axis at a time, the
        coarse level far away, finer ones close, held or tapped, with halts."""
        h, rng = self.habits, self.rng
        first_x = rng.random() < 0.5
        holding = rng.random() < h.hold
        blocked: set[str] = set()
        retreats = 0
        for _ in range(3000):
            x, y, _ = self.world.tool_pose(self.arm())
            dx, dy = goal[0] - x, goal[1] - y
            if abs(dx) <= h.aim_mm and abs(dy) <= h.aim_mm:
                yield from self._until(lambda: not self.lead.busy(), 5.0)
                x, y, _ = self.world.tool_pose(self.arm())
                if abs(goal[0] - x) <= h.aim_mm and abs(goal[1] - y) <= h.aim_mm:
                    return
                continue
            axes = [("x", dx), ("y", dy)] if first_x else [("y", dy), ("x", dx)]
            axes = [a for a in axes if abs(a[1]) > h.aim_mm]
            axes.sort(key=lambda a: a[0] in blocked)
            axis, d = axes[0]
            level = 3 if abs(d) > 60 else 2 if abs(d) > 6 else 1
            if level != self.lead.speed_level:
                yield str(level)
                holding = rng.random() < h.hold
            key = ("right" if d > 0 else "left") if axis == "x" else ("up" if d > 0 else "down")
            yield key
            if self.refusal:
                blocked.add(axis)
                if len(blocked) == 2 or len(axes) == 1:
                    if not strict:
                        return  # that stop is out of reach: the person goes on to the goal
                    if retreats >= 6:
                        raise TutorError(self.refusal)
                    # stuck: step back towards the arm's home (open space), then try again
                    retreats += 1
                    yield from self._step_back(rng.randint(2, 4) * retreats)
                    first_x = not first_x
                    blocked.clear()
                continue
            blocked.clear()
            if holding and abs(d) > 2 * LEVEL_STEP[level]:
                yield from self._pause(h.repeat_s)
            else:
                # a tap: the person waits for the tool to stop before the next look
                yield from self._until(lambda: not self.lead.busy(), 5.0)
                yield from self._pause(h.tap_pause_s)
            if rng.random() < h.halt:
                yield from self._until(lambda: not self.lead.busy(), 5.0)
                yield from self._pause(h.halt_s)
        raise TutorError(f"could not jog to ({goal[0]:.0f}, {goal[1]:.0f})")

    def _miss(self, goal: Pt) -> Pt:
        return miss_point(self.rng, goal, self.habits.miss_mm)

    def _step_back(self, presses: int) -> Iterator[Input]:
        """Presses towards the arm's home, on whichever axis the arm can move."""
        hx, hy = self.lead.arm().home()
        for _ in range(presses):
            x, y, _ = self.world.tool_pose(self.arm())
            keys = [("right" if hx > x else "left", abs(hx - x)),
                    ("up" if hy > y else "down", abs(hy - y))]
            keys.sort(key=lambda k: -k[1])
            for key, _ in keys:
                yield key
                if not self.refusal:
                    break
            yield from self._until(lambda: not self.lead.busy(), 5.0)

    def _settled(self) -> Iterator[None]:
        arm = self.world.elements[self.arm()]
        yield from self._until(lambda: arm.state == STANDSTILL, 2.0)

    # ---- grips
    def _grip(self, do: str) -> Iterator[Input]:
        gripper = self.world.elements[self.lead.arm().gripper]
        yield from self._pause(self.habits.reaction_s)
        if (gripper.state == "open") == (do == "open"):
            return  # already so
        yield "space"
        if self.refusal:
            raise TutorError(self.refusal)
        yield from self._ticks(0.05)
        yield from self._until(lambda: gripper.state in GRIPPER_DONE, 5.0)

    def _missed_grip(self, st: Grip, approach: ScriptStep) -> Iterator[Input]:
        self.missed.append(st.line)
        yield from self._grip("close")
        yield from self._grip("open")
        assert isinstance(approach, Jog)
        goal = _aim(self._tutor, self.world, approach, st)
        yield from self._keys_to(goal, strict=True)
        yield from self._settled()
        yield from self._grip("close")

    # ---- time
    def _until(self, done: Callable[[], bool], timeout_s: float) -> Iterator[None]:
        for _ in range(round(timeout_s / self.world.dt)):
            if done():
                return
            yield None
        if not done():
            raise TutorError(f"waited {timeout_s:g} s in vain")

    def _ticks(self, seconds: float) -> Iterator[None]:
        for _ in range(round(seconds / self.world.dt)):
            yield None

    def _pause(self, span: tuple[float, float]) -> Iterator[None]:
        yield from self._ticks(self.rng.uniform(*span))


def _aim(tutor: Tutor, world: ViewPort, st: Jog, nxt: ScriptStep | None) -> Pt:
    """Where a person aims for a jog: the target, or the part they see there for a pick."""
    goal = tutor.resolve(st.arm, st.to)
    if isinstance(nxt, Grip) and nxt.do == "close" and st.to.element is not None:
        near = [(math.dist(goal, (p.x, p.y)), (p.x, p.y)) for p in world.parts()
                if p.where is not None and "gripper" not in p.where]
        near = [n for n in near if n[0] < 30.0]
        if near:
            return min(near)[1]
    return goal


def play_keys(session: Session, person: KeyPerson, script: TutorScript) -> None:
    """Drive a session headless with a KeyPerson's inputs: each key does what the teach
    screen's binding does (the same LeadThrough calls), each None is one tick."""
    lead = session.lead
    for item in person.inputs(script):
        if item is None:
            session.step()
            continue
        person.refusal = press(lead, item)


def press(lead: KeyLead, item: str | tuple[str, str]) -> str | None:
    """One key (or palette command) on the lead-through, as the teach screen binds it."""
    if isinstance(item, tuple):
        element, name = item
        refusal = lead.operator(element, name) if lead.is_hand_action(element, name) \
            else lead.command(element, name)
        return refusal
    arrows = {"left": (-1, 0), "right": (1, 0), "up": (0, 1), "down": (0, -1)}
    if item in arrows:
        return lead.jog(*arrows[item])
    if item in ("1", "2", "3"):
        lead.set_speed_level(int(item))
        return None
    if item == "space":
        return lead.toggle_grip()
    if item == "h":
        return lead.go_home()
    raise ValueError(f"no key {item!r}")
