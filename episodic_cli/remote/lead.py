"""Lead-through and the tutor on a served cell: the tutor's hands reach the robot over the bus.

`RemoteLead` has the surface the tutor uses of `sim.leadthrough.LeadThrough`: jogs go to the
robot driver as `lead` requests (hand guidance, so not given to command listeners, as in
process), the gripper, element commands and hand actions are commands. `RemoteTutor` is the
tutor with one change: its waits ("until the arm has arrived, at most 120 s") step the cell in
batches that stop at the first change — the only ticks at which what it waits for can happen.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from typing import TYPE_CHECKING, Any

from episodic_cli.learn.tutor import Tutor, TutorError
from episodic_cli.model.element import Command, not_by_hand
from episodic_cli.model.roles import DEFAULT_ROBOT, text_of

if TYPE_CHECKING:
    from episodic_cli.cell.geometry import Point
    from episodic_cli.remote.cell import RemoteCell

TUTOR, OPERATOR = "tutor", "operator"  # who gives a command (sim.leadthrough's; no sim import)


class RemoteLead:
    """The tutor's hands on one robot of a served cell (see LeadThrough for the semantics)."""

    def __init__(self, port: RemoteCell, robot: str = DEFAULT_ROBOT) -> None:
        self.port = port
        self.robot = robot
        self._arms = {i["side"]: a for a, i in port.arm_info.items() if i["robot"] == robot}
        if not self._arms:
            raise ValueError(f"no robot {robot!r} with arms in cell {port.cell!r}")

    def arm(self, arm: str | None = None) -> str:
        """An arm's element by side ("left") or element name; the first one for None."""
        if arm is None:
            return next(iter(self._arms.values()))
        if arm in self._arms:
            return self._arms[arm]
        if arm in self._arms.values():
            return arm
        raise ValueError(f"{self.robot} has no arm {arm!r} (arms: {', '.join(self._arms)})")

    def jog_to(self, arm: str, point: Point | list[float],
               speed: float | None = None) -> str | None:
        return self.port.lead(self.arm(arm), "jog_to", [float(point[0]), float(point[1])],
                              speed)  # type: ignore[no-any-return]

    def busy(self, arm: str | None = None) -> bool:
        arms = [self.arm(arm)] if arm is not None else list(self._arms.values())
        return any(self.port.motion(a).busy for a in arms)

    def stop_all(self) -> None:
        for a in self._arms.values():
            self.port.lead(a, "stop")

    def grip(self, arm: str, do: str) -> str | None:
        a = self.arm(arm)
        gripper = self.port.arm_info[a]["gripper"]
        if do not in ("open", "close"):
            return f"{gripper}: grip is 'open' or 'close', not {do!r}"
        return text_of(self.port.command(Command(gripper, do, {}, TUTOR)))

    def command(self, element: str, name: str, args: Mapping[str, Any] | None = None) -> str | None:
        return text_of(self.port.command(Command(element, name, dict(args or {}), TUTOR)))

    def is_hand_action(self, element: str, name: str) -> bool:
        el = self.port.elements.get(element)
        spec = el.machine.command(name) if el is not None else None
        return bool(spec is not None and spec.operator)

    def operator(self, element: str, action: str) -> str | None:
        refusal = not_by_hand(self.port.elements.get(element), action)
        if refusal is not None:
            return refusal
        return text_of(self.port.command(Command(element, action, {}, OPERATOR)))


class RemoteTutor(Tutor):
    """The tutor, waiting in batches (`advance(limit)` → ticks moved, stopping at a change)."""

    def __init__(
        self,
        world: RemoteCell,
        lead: RemoteLead,
        step: Callable[[], None],
        robot: str,
        advance: Callable[[int], int],
    ) -> None:
        super().__init__(world, lead, step, robot=robot)
        self.advance = advance

    def _until(self, done: Callable[[], bool], timeout_s: float,
               message: str | None) -> Iterator[None]:
        # Tutor._until yields for a tick at a time and looks after each; what it looks at
        # (states, an arm's motion) only changes at a change, so a batch ending there sees the
        # same ticks. The batches step the cell themselves: nothing is yielded.
        yield from ()
        left = round(timeout_s / self.world.dt)
        while left > 0:
            if done():
                return
            left -= self.advance(left)
        if done():
            return
        if message:
            raise TutorError(message)
