"""The client's half of `run_ahead` (ahead_messages.py): the stand-in's record, replayed
through this run's own executor, which must do exactly what the stand-in did.

The frames (ahead_frames.py) go through the mirror in the world's order: a change reaches the
executor as it would in process; at each recorded tick the mirror shows what the stand-in read
and the executor ticks; each command it gives is matched with the next recorded one, answered
with the world's answer, and followed by the changes it caused, inside the call, as the world
emits them in process. Any difference is `Diverged`: a command given that the stand-in did not
give, or the other way round, a read of something the stand-in did not read, or another
decision state after a tick. It cannot be mended (the world has moved on), so it is an error
that says where; with the same episodic on both ends it does not happen.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

from episodic_cli.bus.wire import plain
from episodic_cli.model.element import Command
from episodic_cli.remote.ahead_frames import CheckMark, CmdMark, ExecMark, View
from episodic_cli.remote.messages import CellUpdate
from episodic_cli.remote.mirror import CellError
from episodic_cli.run.run_ahead import decision_crc, decision_state

if TYPE_CHECKING:
    from episodic_cli.bus.messages import CommandMsg
    from episodic_cli.remote.cell import RemoteCell
    from episodic_cli.run.executor import Executor

Frames = Iterator[tuple[Any, Any]]


class Diverged(CellError):
    """This executor and the served cell's stand-in of it did not do the same."""


class AheadReplay:
    """Replays one run-ahead answer on `port` (a RemoteCell) through `executor`."""

    def __init__(self, port: RemoteCell, executor: Executor) -> None:
        self.port, self.ex = port, executor
        self._open: list[Frames] = []  # the frames being replayed, innermost last

    def play(self, update: CellUpdate) -> None:
        port = self.port
        port.replaying = self
        try:
            self._frames(iter(update.replay()))
        finally:
            port.replaying = None
        port.tick = update.tick
        port.take_view(update.arms, update.contents, update.targets)

    def command(self, cmd: Command) -> str | None:
        """The executor gives `cmd`: it must be the stand-in's next command here."""
        item = next(self._open[-1], None) if self._open else None
        want = item[1] if item is not None and item[0] is None else None
        if not isinstance(want, CmdMark) or not _same(cmd, want.msg):
            got = f"the stand-in gave {_say(want.msg)}" if isinstance(want, CmdMark) else (
                "the stand-in gave no command here")
            raise self.diverged(f"this executor gave {_say(cmd)}; {got}")
        self.port.told(cmd, want.refusal)
        self._frames(iter(want.frames))
        self._view(want.view)
        return want.refusal

    def diverged(self, what: str) -> Diverged:
        return Diverged(f"cell {self.port.cell!r}, tick {self.port.tick}: the served cell ran "
                        f"this run ahead differently ({what}); the run cannot go on")

    # ---- internals
    def _frames(self, frames: Frames) -> None:
        self._open.append(frames)
        try:
            for ev, extra in frames:  # a command given on a change takes its frame from here
                if ev is not None:
                    self.port.take_change(ev, extra)
                elif isinstance(extra, ExecMark):
                    self._tick(extra)
                elif isinstance(extra, CheckMark):
                    self._check(extra.crc, "at the end of the stretch")
                elif isinstance(extra, CmdMark):
                    raise self.diverged(f"the stand-in gave {_say(extra.msg)}; this executor "
                                        "gave no command here")
                else:
                    raise self.diverged("a pose sample in a run-ahead")
        finally:
            self._open.pop()

    def _tick(self, mark: ExecMark) -> None:
        self.port.tick = mark.tick
        self._view(mark.view)
        cmds = iter([(None, c) for c in mark.cmds])
        self._open.append(cmds)
        try:
            self.ex.tick()
        finally:
            self._open.pop()
        left = next(cmds, None)
        if left is not None:
            raise self.diverged(f"the stand-in gave {_say(left[1].msg)} in its tick at "
                                f"{mark.tick}; this executor did not")
        self._check(mark.after, f"after the tick at {mark.tick}")

    def _check(self, crc: int, when: str) -> None:
        mine = decision_state(self.ex)
        if decision_crc(mine) != crc:
            raise self.diverged(f"another decision state {when}: here {mine}")

    def _view(self, view: View) -> None:
        self.port.take_view(view.arms, view.contents, view.targets)


def _same(cmd: Command, msg: CommandMsg) -> bool:
    return (cmd.element, cmd.name, cmd.by) == (msg.element, msg.name, msg.by) and plain(
        dict(cmd.args), "command.args") == msg.args


def _say(cmd: Command | CommandMsg) -> str:
    return f"{cmd.element}: {cmd.name} {dict(cmd.args)}"
