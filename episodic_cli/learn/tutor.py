"""Plays a tutor script through the lead-through API, on the sim clock.

It is a stand-in for the person at the keyboard: it only jogs, grips, commands and waits.
`jitter` adds hand tremor along a jog and a hesitation just before the target.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING

from episodic_cli.learn.tutor_script import (
    ElementCommand,
    Grip,
    Jog,
    Operator,
    ScriptStep,
    Target,
    TutorScript,
    Wait,
)
from episodic_cli.model.roles import DEFAULT_ROBOT, GRIPPER_DONE, arm_element, gripper_element

if TYPE_CHECKING:
    from episodic_cli.cell.port import CellPort, LeadThroughPort
    from episodic_cli.model.element import Element

COMMAND_SETTLE_S = 5.0  # a command's effect (a door) must show within this sim time


class TutorError(Exception):
    """A script step could not be done: says which line and why."""


class Tutor:
    """Runs a script step by step; `step()` advances the cell one tick (and records it)."""

    def __init__(
        self,
        world: CellPort,
        lead: LeadThroughPort,
        step: Callable[[], None],
        robot: str = DEFAULT_ROBOT,
    ) -> None:
        self.world = world
        self.lead = lead
        self.step = step
        self.robot = robot

    def arm(self, side: str) -> str:
        return arm_element(self.robot, side)

    def gripper(self, side: str) -> str:
        return gripper_element(self.robot, side)

    def run(self, script: TutorScript) -> None:
        for _ in self.ticks(script):
            self.step()

    def ticks(self, script: TutorScript) -> Iterator[None]:
        """The script, as a generator that yields whenever it wants a tick: the caller steps
        the cell between two `next`s (`run` does so at once; the TUI at its own pace)."""
        rng = random.Random(script.seed)
        end = self.world.tick + round(script.max_sim_time / self.world.dt)
        for st in script.steps:
            try:
                self._within(end, script)
                for _ in self.do(st, script, rng):
                    self._within(end, script)
                    yield
            except TutorError as exc:
                raise TutorError(f"{script.path}:{st.line}: {exc}") from None
        self._within(end, script)

    def _within(self, end: int, script: TutorScript) -> None:
        # Checked at every tick and between steps (a remote tutor waits without yielding):
        # the script's whole sim time is bounded, not only each wait's.
        if self.world.tick > end:
            raise TutorError(f"the script ran past its {script.max_sim_time:g} s of sim time "
                             "(--max-sim-time)")

    def do(self, st: ScriptStep, script: TutorScript, rng: random.Random) -> Iterator[None]:
        if isinstance(st, Jog):
            yield from self._jog(st, script, rng)
        elif isinstance(st, Grip):
            self._ok(self.lead.grip(st.arm, st.do))
            yield from self._until(
                lambda: self.world.elements[self.gripper(st.arm)].state in GRIPPER_DONE,
                5.0,
                f"the {st.arm} gripper did not finish",
            )
        elif isinstance(st, ElementCommand):
            el = self._element(st.element)
            before = el.state
            self._ok(self.lead.command(st.element, st.do, dict(st.args) or None))
            yield from self._until(lambda: el.state != before, COMMAND_SETTLE_S, None)
        elif isinstance(st, Operator):
            self._element(st.element)
            self._ok(self.lead.operator(st.element, st.do))
            yield
        elif isinstance(st, Wait):
            if st.seconds is not None:
                for _ in range(round(st.seconds / self.world.dt)):
                    yield
            else:
                el = self._element(st.element or "")
                yield from self._until(
                    lambda: el.state in st.states,
                    st.timeout,
                    f"{st.element} did not reach {' or '.join(st.states)} within {st.timeout:g} s",
                )

    def _element(self, name: str) -> Element:
        el = self.world.elements.get(name)
        if el is None:
            raise TutorError(f"the cell has no element {name!r}")
        return el

    def resolve(self, arm: str, target: Target) -> tuple[float, float]:
        if target.point is not None:
            return target.point
        if target.pose is not None:
            where = self.world.resolve(self.arm(arm), target.pose)
        else:
            self._element(target.element or "")
            where = self.world.resolve(target.element, target.slot)
        if isinstance(where, str):
            raise TutorError(where)
        return where

    def _jog(self, st: Jog, script: TutorScript, rng: random.Random) -> Iterator[None]:
        goal = self.resolve(st.arm, st.to)
        arm = self.arm(st.arm)
        for point in self._hand_path(arm, goal, script.jitter, rng):
            if point is None:  # a hesitation: the hand stops for a moment
                for _ in range(round(0.3 / self.world.dt)):
                    yield
                continue
            self._ok(self.lead.jog_to(arm, point, script.jog_speed))
            yield from self._until(lambda: not self.lead.busy(arm), 120.0,
                                   f"{arm} did not arrive")
            motion = self.world.motion(arm)
            if motion.refusal:
                raise TutorError(motion.refusal)

    def _hand_path(
        self, arm: str, goal: tuple[float, float], jitter: float, rng: random.Random
    ) -> list[tuple[float, float] | None]:
        if jitter <= 0:
            return [goal]
        x0, y0, _ = self.world.tool_pose(arm)
        dist = math.dist((x0, y0), goal)
        n = max(1, int(dist // 40))
        ux, uy = ((goal[0] - x0) / dist, (goal[1] - y0) / dist) if dist else (0.0, 0.0)
        pts: list[tuple[float, float] | None] = []
        for k in range(1, n):
            f = k / n
            wob = rng.uniform(-jitter, jitter)
            pts.append((x0 + f * (goal[0] - x0) - uy * wob, y0 + f * (goal[1] - y0) + ux * wob))
        if dist > 60:
            # hesitate just before the target, at the edge of whatever is there
            pts.append(
                (
                    goal[0] - ux * 25 + rng.uniform(-jitter, jitter),
                    goal[1] - uy * 25 + rng.uniform(-jitter, jitter),
                )
            )
            pts.append(None)
        pts.append(goal)
        return pts

    def _ok(self, refusal: str | None) -> None:
        if refusal:
            raise TutorError(refusal)

    def _until(self, done: Callable[[], bool], timeout_s: float,
               message: str | None) -> Iterator[None]:
        for _ in range(round(timeout_s / self.world.dt)):
            if done():
                return
            yield
        if done():
            return
        if message:
            raise TutorError(message)
