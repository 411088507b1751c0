"""The frames of a run-ahead answer: the executor's ticks and commands among the changes.

A served cell's stand-in (stand_in.py) runs the client's executor ahead on the world. Its answer
is a `cell_update` whose frames hold, in the order they happened in the world:

- changes, `{ev, pose}`, as in any update;
- `{"exec": tick, "view": …, "cmds": […], "after": crc}`: an executor tick that did something
  (a tick that changes nothing is left out: skipping it changes nothing). `view` is what the
  tick read, as the world had it; `cmds` the commands it gave; `after` a checksum of the
  executor's decision state once the tick was over;
- `{"cmd": command, "refusal": text | null, "frames": […], "view": …}`: a command the executor
  gave (in a tick, or on a change: stopping the arms), the world's answer, the changes it
  caused in order (with any command given on them) and what was read after it;
- `{"check": crc}`: the decision state at the end.

The executor's side of it (its snapshot, decision state and checksum) is run/run_ahead.py.

A view is `{"arms": {arm: [x, y, yaw, busy, reached, refusal, code]}, "contents": {container:
{result: n}}, "targets": [[element, slot, where]]}`, each part as a cell_update has it.

The client replays the frames through its own executor (ahead_replay.py), which must give the
same commands and reach the same checksums: the stand-in predicts, the client decides.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from episodic_cli.bus.fast_read import read_command, read_state_changed
from episodic_cli.bus.messages import CommandMsg, StateChanged, parse
from episodic_cli.bus.wire import BadMessage, is_element
from episodic_cli.remote import checks
from episodic_cli.remote.checks import is_map, keyed

MAX_DEPTH = 4  # commands given on changes a command caused, and so on: a hostile bound
MAX_NESTED = 2000  # frames inside one frame, all levels


@dataclass(frozen=True)
class View:
    """What the executor read from the port, as the world had it then."""

    arms: dict[str, list[Any]] = field(default_factory=dict)
    contents: dict[str, dict[str, int]] = field(default_factory=dict)
    targets: list[list[Any]] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        return {"arms": self.arms, "contents": self.contents, "targets": self.targets}


@dataclass(frozen=True)
class CmdMark:
    """A command the stand-in gave: its refusal, the changes it caused, the view after it."""

    msg: CommandMsg
    refusal: str | None
    frames: list[tuple[StateChanged | None, Any]]  # (change, pose) or (None, CmdMark)
    view: View


@dataclass(frozen=True)
class ExecMark:
    """An executor tick of the stand-in that did something: its commands and the view after."""

    tick: int
    view: View
    cmds: list[CmdMark]
    after: int


@dataclass(frozen=True)
class CheckMark:
    """The checksum of the stand-in's decision state at the end of a stretch."""

    crc: int


Mark = ExecMark | CmdMark | CheckMark
MARK_KEYS = {"exec": ("after", "cmds", "exec", "view"),
             "cmd": ("cmd", "frames", "refusal", "view"), "check": ("check",)}
EV_KEYS = ("ev", "pose")
VIEW_KEYS = ("arms", "contents", "targets")


def is_mark(frame: Any) -> bool:
    if type(frame) is dict:  # a frame off the wire: its keys, looked up once
        return "exec" in frame or "cmd" in frame or "check" in frame
    return isinstance(frame, ExecMark | CmdMark | CheckMark) or (
        isinstance(frame, Mapping) and any(k in frame for k in MARK_KEYS))


def mark_of(frame: Any) -> Mark:
    """The checked mark of a frame (a mark object is taken as built); BadMessage if not one."""
    if isinstance(frame, ExecMark | CmdMark | CheckMark):
        return frame
    budget = [MAX_NESTED]
    if keyed(frame, MARK_KEYS["exec"]):
        tick, after, cmds = frame["exec"], frame["after"], frame["cmds"]
        if _count(tick) and _count(after) and isinstance(cmds, list):
            return ExecMark(tick, _view(frame["view"]), [_cmd(c, 1, budget) for c in cmds], after)
    elif keyed(frame, MARK_KEYS["cmd"]):
        return _cmd(frame, 0, budget)
    elif keyed(frame, MARK_KEYS["check"]) and _count(frame["check"]):
        return CheckMark(frame["check"])
    raise _bad("exec, cmd and check frames as ahead_frames.py has them")


def plain_mark(mark: Mark) -> dict[str, Any]:
    """The mark as JSON."""
    if isinstance(mark, CheckMark):
        return {"check": mark.crc}
    if isinstance(mark, ExecMark):
        return {"exec": mark.tick, "view": mark.view.to_json(),
                "cmds": [plain_mark(c) for c in mark.cmds], "after": mark.after}
    frames = [plain_mark(x) if ev is None else
              {"ev": ev.to_json(), "pose": None if x is None else list(x)}
              for ev, x in mark.frames]
    return {"cmd": mark.msg.to_json(), "refusal": mark.refusal, "frames": frames,
            "view": mark.view.to_json()}


# ---- internals
def _cmd(frame: Any, depth: int, budget: list[int]) -> CmdMark:
    if depth > MAX_DEPTH:
        raise _bad(f"commands nested at most {MAX_DEPTH} deep")
    if not keyed(frame, MARK_KEYS["cmd"]):
        raise _bad("a cmd frame")
    try:
        msg = read_command(frame["cmd"]) or parse(frame["cmd"])
    except BadMessage as e:
        raise _bad(f"a cmd frame's command: {e.reason}") from None
    refusal, frames = frame["refusal"], frame["frames"]
    if not isinstance(msg, CommandMsg) or not (
            refusal is None or (isinstance(refusal, str) and len(refusal) <= 2000)):
        raise _bad("a cmd frame: a command and its refusal or null")
    if not isinstance(frames, list) or len(frames) > budget[0]:
        raise _bad(f"a cmd frame's frames: a list of at most {MAX_NESTED} in all")
    budget[0] -= len(frames)
    out: list[tuple[StateChanged | None, Any]] = []
    for f in frames:
        if is_map(f) and "cmd" in f:
            out.append((None, _cmd(f, depth + 1, budget)))
        else:
            out.append(_change(f))
    return CmdMark(msg, refusal, out, _view(frame["view"]))


def _change(frame: Any) -> tuple[StateChanged, Any]:
    if keyed(frame, EV_KEYS):
        try:
            ev = read_state_changed(frame["ev"]) or parse(frame["ev"])
        except BadMessage as e:
            raise _bad(f"a change in a cmd frame: {e.reason}") from None
        at = None if frame["pose"] is None else checks.pose(frame["pose"])
        if isinstance(ev, StateChanged) and (at is not None or frame["pose"] is None):
            return ev, at
    raise _bad("a cmd frame's frames: {ev, pose} changes and cmd frames")


def _view(value: Any) -> View:
    if not keyed(value, VIEW_KEYS):
        raise _bad("a view: {arms, contents, targets}")
    arms, contents, targets = value["arms"], value["contents"], value["targets"]
    if not (is_map(arms) and isinstance(targets, list) and len(targets) <= 512
            and len(arms) <= 64):
        raise _bad("a view: arms an object, targets a list")
    checked = {a: checks.arm_view(v) for a, v in arms.items() if is_element(a)}
    if len(checked) != len(arms) or None in checked.values():
        raise _bad("a view's arms: arm → [x, y, yaw, busy, reached, refusal]")
    counts = checks.counts_view(contents)
    if counts is None:
        raise _bad("a view's contents: container → {result: count}")
    where = [checks.target(t) for t in targets]
    if None in where:
        raise _bad("a view's targets: [element, slot, [x, y] or reason]")
    return View(checked, counts, where)  # type: ignore[arg-type]


def _count(value: Any) -> bool:
    return type(value) is int and 0 <= value <= 2**53


def _bad(what: str) -> BadMessage:
    return BadMessage(f"cell_update: frames: {what}")
