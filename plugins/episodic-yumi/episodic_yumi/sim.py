"""The YuMi in simulation: two arms on the planar IRB 14000 kinematics, two SmartGrippers.

Commands: ``<name>.left_arm move_to {target: [x, y] | {element, slot}, speed, via, yaw}`` and
``stop``; ``<name>.left_gripper close`` / ``open``. Lead-through (episodic_cli.sim.leadthrough)
drives the arms through the RobotArm objects this bridge registers with the world.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from episodic_cli.api import (
    Command,
    Element,
    GlidingBridge,
    Point,
    Refusal,
    RefusalCode,
    SimError,
)
from episodic_yumi.kinematics import ArmGeometry, ArmKinematics
from episodic_yumi.sim_arm import ArmSim
from episodic_yumi.sim_glider import Glider
from episodic_yumi.sim_gripper import GripperSim

if TYPE_CHECKING:  # drawn only on a screen: a headless run loads no canvas
    from episodic_cli.api import Canvas

# Home tool points in the body frame (x forward, y left) when the cell gives none.
_DEFAULT_HOME = {"left": (300.0, 200.0), "right": (300.0, -200.0)}
_ARM_COLOUR = {"left": "#5a8fd0", "right": "#d07a5a"}


class YumiBridge(GlidingBridge):
    """Both arms and grippers of one YuMi entry."""

    def setup(self) -> None:
        o = self.options
        base = (float(o["at"][0]), float(o["at"][1]))
        heading = float(o.get("heading", 90.0))
        self.base, self.heading = base, heading
        home_opt: Mapping[str, Any] = o.get("home") or {}
        # The tool yaw is kept in the cell frame while the arm translates, so the wrist angle
        # q3 = yaw - forearm direction. These yaws (toward the robot's centre line, 45° from
        # straight back) keep q3 well inside ±229° over the whole workspace of each arm.
        yaws = {"left": math.remainder(heading - 135.0, 360.0),
                "right": math.remainder(heading + 135.0, 360.0)}
        self.arms: list[ArmSim] = []
        self.grippers: list[GripperSim] = []
        for side in ("left", "right"):
            kin = ArmKinematics(ArmGeometry.yumi(side), base, heading)
            if side in home_opt:
                home = (float(home_opt[side][0]), float(home_opt[side][1]))
            else:
                bx, by = _DEFAULT_HOME[side]
                c, s = math.cos(math.radians(heading)), math.sin(math.radians(heading))
                home = (base[0] + c * bx - s * by, base[1] + s * bx + c * by)
            try:
                arm = ArmSim(self, self.elements[f"{side}_arm"], self.elements[f"{side}_gripper"],
                             kin, home, yaws[side], float(o.get("speed", 1000.0)),
                             float(o.get("jog_speed", 100.0)))
            except ValueError as exc:
                raise SimError(f"{self.name}: the {side} home {list(home)} is not a pose the "
                               f"arm can take: {exc}") from None
            grip = GripperSim(arm, self.elements[f"{side}_gripper"])
            arm.grip = grip
            self.arms.append(arm)
            self.grippers.append(grip)
        left, right = self.arms
        left.other, right.other = right, left
        for arm in self.arms:
            self.world.add_tool(arm.tool)
            self.world.add_arm(arm)
        self._by_element = {a.name: a for a in self.arms}
        self.glider = Glider(self)
        self._grip_by_element = {g.element.name: g for g in self.grippers}

    def boot(self) -> None:
        for arm in self.arms:
            _, hit = arm._clearance(arm.joints)
            if hit is not None:
                raise SimError(f"{self.name}: the {arm.side} arm's home is in collision: "
                               f"{hit.text}")
            arm.element.variables["lead_through"] = False
            arm.element.boot("standstill")
        for grip in self.grippers:
            grip.boot()

    def wake(self) -> None:
        self.world.wake(self)

    def advance(self) -> None:
        if self.glider.advance(self.world.tick):
            return
        busy = False
        for arm in self.arms:
            busy = arm.advance() or busy
        for grip in self.grippers:
            busy = grip.advance() or busy
        self.world.wake(self, busy)

    def commit(self) -> None:
        self.glider.commit()

    def materialize(self) -> None:
        self.glider.materialize()

    def command(self, element: Element, cmd: Command) -> Refusal | str | None:
        grip = self._grip_by_element.get(element.name)
        if grip is not None:
            return grip.command(cmd)
        arm = self._by_element[element.name]
        if cmd.name == "stop":
            arm.stop(cmd.by)
            return None
        if cmd.name == "move_to":
            return self._move_to(arm, cmd)
        return f"{element.name}: unknown command {cmd.name!r}"

    def _move_to(self, arm: ArmSim, cmd: Command) -> Refusal | None:
        args = cmd.args
        target = self._point(arm, args.get("target"), "target")
        if isinstance(target, Refusal):
            return arm._refuse(target)
        points: list[Point] = []
        for i, via in enumerate(args.get("via") or ()):
            p = self._point(arm, via, f"via[{i}]")
            if isinstance(p, Refusal):
                return arm._refuse(p)
            points.append(p)
        points.append(target)
        yaw = args.get("yaw")
        speed = args.get("speed")
        for key, value in (("yaw", yaw), ("speed", speed)):
            if value is not None and (isinstance(value, bool)
                                      or not isinstance(value, int | float)):
                return arm._refuse(Refusal(RefusalCode.BAD_ARGUMENT,
                                           f"{arm.name}.move_to: {key} must be a number, "
                                           f"got {value!r}"))
        return arm.go(points, None if yaw is None else float(yaw),
                      None if speed is None else float(speed), cmd.by)

    def _point(self, arm: ArmSim, value: Any, what: str) -> Point | Refusal:
        if isinstance(value, Mapping):
            if "element" not in value:
                return Refusal(RefusalCode.BAD_ARGUMENT,
                               f"{arm.name}.move_to: {what} needs an element, got {dict(value)!r}")
            where = self.world.resolve(str(value["element"]), value.get("slot"))
            return Refusal(RefusalCode.NO_TARGET, where) if isinstance(where, str) else where
        if (isinstance(value, list | tuple) and len(value) == 2
                and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)):
            return (float(value[0]), float(value[1]))
        return Refusal(RefusalCode.BAD_ARGUMENT,
                       f"{arm.name}.move_to: {what} must be a point [x, y], got {value!r}")

    def draw(self, canvas: Canvas) -> None:
        from episodic_cli.api import ROBOT  # the drawing layers come with the canvas

        canvas.polygon(self.arms[0].body.corners(), "#707880", fill=True, layer=ROBOT)
        for arm in self.arms:
            s, e, w = arm.kin.points(arm.joints)
            colour = _ARM_COLOUR[arm.side]
            canvas.segment(s, e, 32.0, colour, layer=ROBOT)
            canvas.segment(e, w, 28.0, colour, layer=ROBOT)
            grip = arm.grip
            assert grip is not None
            yaw = math.radians(arm.yaw)
            px, py = -math.sin(yaw), math.cos(yaw)  # the fingers close across the yaw
            for sign in (-1.0, 1.0):
                fx, fy = w[0] + sign * px * grip.opening, w[1] + sign * py * grip.opening
                canvas.segment((fx, fy), (fx + 12 * math.cos(yaw), fy + 12 * math.sin(yaw)),
                               3.0, "#e8e8e8", layer=ROBOT)
            canvas.circle(w, 4.0, "#ffffff", layer=ROBOT)

    def digest(self) -> tuple[Any, ...]:
        self.materialize()
        return tuple(a.digest() for a in self.arms) + tuple(g.digest() for g in self.grippers)

