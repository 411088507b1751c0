"""The served cell's half of `run_ahead` (ahead_messages.py): a stand-in of the client's
executor, run on the world for one stretch, and the record of what it did.

The stand-in is the client's executor rebuilt from its snapshot, on a port that is the world
itself, except that every read is noted and every command goes through its element's driver
(the Façade and Decorator a command on the bus goes through). It is stepped as a run in process
is (`run.session.calm_ticks`: ticks on which nothing can change are stepped at once, and while
only an element's event can make the executor act, `Executor.idle_until_event`, the world
steps to the tick that tells one; the executor ticks after every other one), so a stretch is
exactly the in-process run.

The record is a list of frames (ahead_frames.py), in the world's order: every change, every
executor tick that did something, and every command, with the changes it caused inside it and,
for each tick and command, the values the executor read afterwards (the *view*). A tick that
changed nothing in the executor and gave no command is left out: the client would do nothing
on it either.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from episodic_cli.bus.messages import CommandMsg, StateChanged
from episodic_cli.model.asm import Asm
from episodic_cli.model.element import ChangeEvent, Command
from episodic_cli.model.roles import Refusal, RefusalCode, code_of
from episodic_cli.remote.ahead_frames import CheckMark, CmdMark, ExecMark, View
from episodic_cli.remote.ahead_messages import RunAhead
from episodic_cli.remote.messages import CellUpdate
from episodic_cli.remote.world_view import Client, WorldView, saw_poses
from episodic_cli.run.executor import Executor
from episodic_cli.run.run_ahead import decision_crc, decision_state, restore
from episodic_cli.run.session import calm_ticks

if TYPE_CHECKING:
    from episodic_cli.cell.bridge import MotionStatus
    from episodic_cli.cell.geometry import Point
    from episodic_cli.sim.world import World

BUDGET = 400  # frames in one answer, all levels: well inside a message (MAX_FRAMES, MAX_BYTES)
Key = tuple[Any, ...]  # ("arm", name) | ("contents",) | ("target", element, slot)


class _Cmd:
    """A command being recorded: its frames fill while it runs."""

    def __init__(self, msg: CommandMsg) -> None:
        self.msg, self.refusal = msg, None
        self.frames: list[Any] = []
        self.view = View()


class _Tick:
    def __init__(self, tick: int) -> None:
        self.tick = tick
        self.cmds: list[Any] = []
        self.view = View()
        self.after = 0


class StandInPort:
    """The world, as the stand-in executor's port: reads noted while a tick records."""

    def __init__(self, world: World, stand_in: StandIn) -> None:
        self.world, self.stand_in = world, stand_in
        self.elements, self.dt = world.elements, world.dt
        self.noting = False
        self.reads: dict[Key, None] = {}  # in order, once each
        self.listener: Callable[[ChangeEvent], None] | None = None

    @property
    def tick(self) -> int:
        return self.world.tick

    def subscribe(self, fn: Callable[[ChangeEvent], None]) -> None:
        self.listener = fn

    def command(self, cmd: Command) -> Refusal | None:
        # Its driver answers with the sentence, as over the bus. A goal an arm refused is the
        # refusal its motion keeps, code and all: read here, that arm goes into the view the
        # client replays, whose executor takes the same code from it (RemoteCell.command).
        text = self.stand_in.command(cmd)
        if text is None:
            return None
        if cmd.element in self.world.arms:
            kept = self.motion(cmd.element).refused
            if kept is not None and kept.text == text:
                return kept
        return Refusal(RefusalCode.OTHER, text)

    def motion(self, arm: str) -> MotionStatus:
        self._note(("arm", arm))
        return self.world.motion(arm)

    def tool_pose(self, arm: str) -> tuple[float, float, float]:
        self._note(("arm", arm))
        return self.world.tool_pose(arm)

    def resolve(self, element: str, slot: str | None = None) -> Point | str:
        self._note(("target", element, slot))
        return self.world.resolve(element, slot)

    def container_contents(self) -> dict[str, dict[str, int]]:
        self._note(("contents",))
        return self.world.container_contents()

    def _note(self, key: Key) -> None:
        if self.noting:
            self.reads[key] = None


class StandIn:
    """Runs `run_ahead` requests on `view.world` (one per served world; see the module doc).
    `give(msg)` hands a command to its driver and returns the refusal (None: accepted)."""

    def __init__(self, view: WorldView, give: Callable[[CommandMsg], str | None]) -> None:
        self.view, self.world, self.give = view, view.world, give
        self.port = StandInPort(self.world, self)
        self._streams: list[list[Any]] = []  # where changes and commands go, innermost last
        self._owner: _Tick | _Cmd | None = None  # whose view the reads are
        self._client: Client | None = None
        self._ids = 0
        self._id = ""
        self.size = 0
        self._spare = _Tick(0)
        self.world.subscribe(self._on_change)  # after the view's own: its log has the pose

    def run(self, msg: RunAhead, client: Client, asm: Asm) -> CellUpdate:
        world, view = self.world, self.view
        if msg.targets:
            client.targets = [list(t) for t in msg.targets]
        ex = Executor(asm, self.port, roles=msg.roles)
        restore(ex, msg.executor)
        top: list[Any] = []
        self._streams, self._client, self._id, self._ids, self.size = [top], client, msg.id, 0, 0
        try:
            # changes someone else caused since this client's last update: its executor sees
            # them first, so the stand-in does too
            for ev, pose in view.log[max(client.cursor, view.base) - view.base:]:
                self._change(ev, pose)
            client.cursor = view.end
            until = world.tick + msg.ticks
            while world.tick < until and ex.driving and self.size < BUDGET:
                if ex.idle_until_event():  # as a run in process (Session._run_unwatched)
                    stop = min(until, ex.deadline_tick)
                    if world.tick < stop:
                        told = world.events
                        world.step(stop - world.tick, True)
                        if world.events != told:
                            self._tick(ex)  # at the tick the event came
                        continue
                calm = calm_ticks(world, ex, until - world.tick)
                if calm > 0:
                    world.step(calm)
                    continue
                world.step()
                self._tick(ex)
            top.append(CheckMark(decision_crc(decision_state(ex))))
        finally:
            self._streams, self.port.listener, self._client = [], None, None
        client.cursor = view.end  # every change is in `top` already
        return view.update(msg.id, client, lead=[_frame(f) for f in top])

    # ---- recording
    def command(self, cmd: Command) -> str | None:
        """A command of the stand-in, through its driver, recorded where it was given."""
        self._close()
        self._ids += 1
        rec = _Cmd(CommandMsg.from_command(cmd, f"{self._id}.{self._ids}"))
        self._streams[-1].append(rec)
        self.size += 1
        self._streams.append(rec.frames)
        try:
            rec.refusal = self.give(rec.msg)
        finally:
            self._streams.pop()
        if self.port.noting:
            self._owner = rec  # what the tick reads after it goes with it
        if len(self._streams) == 1:  # given on a change, not in a tick: seen at once
            self._saw_cmd(rec)
        return rec.refusal

    def _tick(self, ex: Executor) -> None:
        # every executor tick of the stretch comes here (most do nothing): kept lean
        before, port, streams = ex.decision_key(), self.port, self._streams
        rec = self._spare  # a tick left out leaves its record for the next one
        rec.tick = self.world.tick
        self._owner, port.noting = rec, True
        if port.reads:
            port.reads = {}
        streams.append(rec.cmds)
        try:
            ex.tick()
        finally:
            streams.pop()
            port.noting = False
        if rec.cmds or ex.decision_key() != before:  # else: a tick that did nothing, left out
            self._close()  # the world has not moved since the tick's last reads
            self._streams[-1].append(rec)
            self._spare = _Tick(0)
            rec.after = decision_crc(decision_state(ex))
            self.size += 1
            self._saw(rec.view)
            for c in rec.cmds:
                self._saw_cmd(c)
        self._owner = None

    def _close(self) -> None:
        """The reads so far are what the owner's view shows (nothing moved since they were
        made: the world steps between ticks, and a command closes the view before it runs)."""
        owner, port = self._owner, self.port
        if owner is None or not port.reads:
            return
        arms, contents, targets = {}, {}, []
        for key in port.reads:
            if key[0] == "arm":
                a = self.world.arms[key[1]]
                m = a.motion()
                arms[key[1]] = [*a.pose(), m.busy, m.reached, m.refusal, code_of(m.refused)]
            elif key[0] == "contents":
                contents = self.world.container_contents()
            else:
                where = self.world.resolve(key[1], key[2])
                targets.append([key[1], key[2], where if isinstance(where, str) else list(where)])
        owner.view = View(arms, contents, targets)
        port.reads = {}

    def _on_change(self, event: ChangeEvent) -> None:
        if self._streams:
            ev, pose = self.view.log[-1]
            self._change(ev, pose, event)

    def _change(self, ev: StateChanged, pose: Any, event: ChangeEvent | None = None) -> None:
        self._streams[-1].append((ev, pose))
        self.size += 1
        if len(self._streams) == 1:
            self._saw_pose(ev.element, pose)
        if self.port.listener is not None:
            self.port.listener(event or ev.to_event())

    # ---- what the client has seen (so that the final update's view is exact)
    def _saw(self, view: View) -> None:
        seen = self._client.seen if self._client is not None else None
        if seen is None:
            return
        seen["arms"].update((a, list(v)) for a, v in view.arms.items())
        seen["contents"].update((k, dict(v)) for k, v in view.contents.items())
        seen["targets"].update(((e, s), w) for e, s, w in view.targets)

    def _saw_cmd(self, rec: _Cmd) -> None:
        for f in rec.frames:
            if isinstance(f, _Cmd):
                self._saw_cmd(f)
            else:
                self._saw_pose(f[0].element, f[1])
        self._saw(rec.view)

    def _saw_pose(self, element: str, pose: Any) -> None:
        if pose is not None and self._client is not None:
            saw_poses(self._client.seen["arms"], {element: pose})


def _frame(f: Any) -> Any:
    """A recorded frame as the update takes it: marks, or `{ev, pose}` changes."""
    if isinstance(f, _Tick):
        return ExecMark(f.tick, f.view, [_frame(c) for c in f.cmds], f.after)
    if isinstance(f, _Cmd):
        inner = [(None, _frame(x)) if isinstance(x, _Cmd) else x for x in f.frames]
        return CmdMark(f.msg, f.refusal, inner, f.view)
    if isinstance(f, CheckMark):
        return f
    ev, pose = f
    return {"ev": ev, "pose": None if pose is None else list(pose)}
