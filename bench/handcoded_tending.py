"""The reference program: machine tending written by hand, the way a competent engineer would.

A robot programmer's fixed sequence against the cell's API — direct moves at program speed,
the tester entered through its front, the result read to choose the tray — with no learning.
`bench/cycle.py` and `bench/executor.py` compare the learned app's cycle time against it.

Why it is a fair baseline: it is not a copy of the tutor's script. By default (`tuned=True`)
it has the two improvements any engineer who writes this program makes without episodic: the
tester's door is opened while the arm fetches the next part (the door is shut and the tester
empty, nothing waits for it), and the arm waits for the test in front of the tester's door
instead of going home and back. It moves at the same program speed the learned app moves at,
and waits for every element the way the app does (on its state, tick by tick). `tuned=False`
is the naive program that copies the tutor step by step (home between load and unload, door
opened after the grip), kept to show what the tuning is worth.

Run alone: `python bench/handcoded_tending.py [--quick]` sorts the shipped cell's infeed (3
parts with --quick) and prints the mean cycle time of both programs.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from episodic_cli.model.element import Command  # noqa: E402

ARM, GRIPPER = "yumi.left_arm", "yumi.left_gripper"


class HandcodedTending:
    """`world` is a running cell (the sim World); `step` advances it one tick."""

    def __init__(self, world: Any, step: Callable[[], None], speed: float = 1000.0,
                 tuned: bool = True) -> None:
        self.world = world
        self.tuned = tuned
        self.step = step
        self.speed = speed
        self.cycle_starts: list[float] = []
        self.end_time: float | None = None

    def _until(self, done: Callable[[], bool], limit_s: float = 60.0) -> None:
        for _ in range(round(limit_s / self.world.dt)):
            if done():
                return
            self.step()
        raise RuntimeError("the cell did not respond in time")

    def move(self, *points: tuple[float, float]) -> None:
        *via, target = points
        args: dict[str, Any] = {"target": list(target), "speed": self.speed}
        if via:
            args["via"] = [list(p) for p in via]
        refusal = self.world.command(Command(ARM, "move_to", args, "program"))
        if refusal:
            raise RuntimeError(refusal)
        self._until(lambda: not self.world.motion(ARM).busy)
        if self.world.motion(ARM).refusal:
            raise RuntimeError(self.world.motion(ARM).refusal)

    def grip(self, do: str) -> None:
        self.world.command(Command(GRIPPER, do, {}, "program"))
        self._until(lambda: self.world.elements[GRIPPER].state in ("open", "holding",
                                                                    "closed_empty"))

    def tester(self, do: str, then: tuple[str, ...]) -> None:
        refusal = self.world.command(Command("tester", do, {}, "program"))
        if refusal:
            raise RuntimeError(refusal)
        self._until(lambda: self.world.elements["tester"].state in then)

    def run(self, parts: int | None = None) -> None:
        w = self.world
        front = w.resolve("tester", "front")
        load = w.resolve("tester")
        home = w.resolve(ARM, "home")
        done = 0
        while parts is None or done < parts:
            pick = w.resolve("infeed", "next_part")
            if isinstance(pick, str):
                break  # the infeed is empty: the batch is done
            self.cycle_starts.append(w.tick * w.dt)
            if self.tuned:
                # the door opens while the arm fetches the part: nothing waits for it
                self.send("tester", "open_door")
                self.move(pick)
                self.grip("close")
                self._until(lambda: w.elements["tester"].state == "ready_to_get")
            else:
                self.move(pick)
                self.grip("close")
                self.tester("open_door", ("ready_to_get",))
            self.move(front, load)
            self.grip("open")
            # tuned: wait for the test in front of the door, not at home
            self.move(front) if self.tuned else self.move(front, home)
            self.tester("close_door", ("machine_full",))
            self.tester("start_test", ("test_running",))
            self._until(lambda: w.elements["tester"].state.startswith("result_"))
            tray = "good" if w.elements["tester"].state == "result_positive" else "bad"
            self.tester("open_door", ("ready_to_give",))
            self.move(load) if self.tuned else self.move(front, load)
            self.grip("close")
            self.move(front, w.resolve(tray, "next_free"))
            self.grip("open")
            self.tester("close_door", ("machine_empty",))
            done += 1
        self.end_time = w.tick * w.dt

    def send(self, element: str, do: str) -> None:
        refusal = self.world.command(Command(element, do, {}, "program"))
        if refusal:
            raise RuntimeError(refusal)

    def mean_cycle(self) -> float:
        ends = [*self.cycle_starts[1:], self.end_time]
        spans = [b - a for a, b in zip(self.cycle_starts, ends, strict=True) if b is not None]
        return sum(spans) / len(spans)


def main() -> None:
    import argparse

    from teach_support import CELL, kinds

    from episodic_cli.sim.world import World
    from episodic_cli.store.cell_file import load_cell

    parser = argparse.ArgumentParser(description="the hand-written programs' cycle times")
    parser.add_argument("--quick", action="store_true", help="3 parts instead of 6")
    parts = 3 if parser.parse_args().quick else None
    k = kinds()
    for tuned in (True, False):
        world = World(load_cell(str(CELL), k), k)
        prog = HandcodedTending(world, world.step, tuned=tuned)
        prog.run(parts)
        name = "tuned" if tuned else "naive"
        print(f"{name}: parts {len(prog.cycle_starts)}, contents {world.container_contents()}")
        print(f"handcoded_{name}_mean_cycle_s: {prog.mean_cycle():.2f}")


if __name__ == "__main__":
    main()
