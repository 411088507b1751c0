"""The served world as its clients see it: one ordered log of changes, a cursor per client.

Every change event of the world goes into one log, in the order the world emitted it, with the
arm's tool pose at that moment when an arm changed (the recorder writes it next to the change).
Each client that said hello has a cursor into the log; every `cell_update` it gets carries the
log from its cursor on, so a client's mirror sees every change exactly once and in order — also
the changes another client caused — whichever request the update answers. The update's view
(arms, contents, watched targets) is taken when it is built: nothing moves between requests.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from episodic_cli.bus.messages import StateChanged
from episodic_cli.model.element import ChangeEvent
from episodic_cli.model.roles import MOVING, code_of
from episodic_cli.remote.messages import (
    MAX_FRAMES,
    CellUpdate,
    StepUntil,
    event_frame,
    sample_frame,
)
from episodic_cli.remote.stepping import is_quiet

if TYPE_CHECKING:
    from episodic_cli.sim.world import World

FRAME_BUDGET = MAX_FRAMES - 100  # a batch stops early rather than outgrow one message
MAX_CLIENTS = 64  # hello'd clients remembered; the oldest is forgotten beyond this
KEEP_LOG = 20_000  # log entries kept behind the slowest cursor before trimming


@dataclass
class Client:
    """One client of a served world: what it has seen of the log and of the view."""

    cursor: int  # the log position of the next change this client has not seen
    targets: list[list[Any]] = field(default_factory=list)
    # the view as last sent to it: an update carries only what changed since
    seen: dict[str, dict[Any, Any]] = field(
        default_factory=lambda: {"arms": {}, "contents": {}, "targets": {}})


class WorldView:
    """Log, cursors, batched stepping and updates for one world (rebuilt with it on reset)."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.base = 0  # log position of self.log[0] (the log is trimmed from the front)
        self.log: list[tuple[StateChanged, tuple[float, float, float] | None]] = []
        self.clients: OrderedDict[str, Client] = OrderedDict()
        self._arms = list(world.arms.values())
        world.subscribe(self._on_change)

    @property
    def end(self) -> int:
        return self.base + len(self.log)

    def hello(self, key: str) -> Client:
        """A client starts: it has seen everything so far (its hello says what that is)."""
        client = Client(self.end)
        self.clients.pop(key, None)
        self.clients[key] = client
        while len(self.clients) > MAX_CLIENTS:
            self.clients.popitem(last=False)
        return client

    def client(self, key: str | None) -> Client | None:
        return self.clients.get(key) if key is not None else None

    # ---- stepping
    def step(
        self, msg: StepUntil, client: Client, answers: dict[str, str | None], mark: int
    ) -> CellUpdate:
        """Carry out a step_until for `client` whose carried commands were answered
        `answers` (their changes from log position `mark` on); see StepUntil."""
        world, arms = self.world, self._arms
        if msg.targets:
            client.targets = [list(t) for t in msg.targets]
        refused = [i for i, why in answers.items() if why is not None]
        if refused:  # no tick may pass before the refusal is seen
            return self.update(msg.id, client, f"not stepped: command {refused[0]} was refused",
                               answers=answers)
        ticks = msg.ticks
        if answers and msg.until_change:
            # what the carried commands caused, the executor sees at the tick they were given
            # (in process: inside the command): if it may act on it, nothing steps before
            caused = [ev for ev, _ in self.log[max(mark, self.base) - self.base:]]
            if any(not is_quiet(msg.quiet, ev.element, ev.dst)
                   and not is_quiet(msg.first, ev.element, ev.dst) for ev in caused):
                ticks = 0
            elif any(is_quiet(msg.first, ev.element, ev.dst) for ev in caused):
                ticks = min(ticks, 1)  # it finishes the state: seen at the next tick
        samples: list[tuple[int, int, dict[str, tuple[float, float, float]]]] = []
        # Ticks on which no bridge is due cannot change anything: they are stepped at once.
        # Per tick the rest only compares (the served cell's hottest code).
        log, quiet, every, until = self.log, msg.quiet, msg.sample_every, msg.until_change
        behind = self.base - client.cursor  # frames owed = behind + len(log) + len(samples)
        motion = [a.motion() for a in arms] if until else None
        left = ticks
        while left > 0:
            calm = world.quiet_ticks()
            if calm > 0:  # nothing can change on these: step them at once
                n = min(calm, left)
                if every:
                    n = min(n, every - 1 - world.tick % every)  # up to a sample tick
                if n > 0:
                    world.step(n)
                    left -= n
                    continue
            left -= 1
            seen = len(log)
            world.step()
            if every and world.tick % every == 0:
                poses = {a.name: a.pose() for a in arms
                         if world.elements[a.name].state == MOVING}
                if poses:
                    samples.append((self.base + len(log), world.tick, poses))
            if behind + len(log) + len(samples) >= FRAME_BUDGET:
                break
            if motion is not None:
                if len(log) > seen and self._changed(seen, quiet):
                    break
                now = [a.motion() for a in arms]
                if now != motion:
                    break
                motion = now
        return self.update(msg.id, client, None, samples, answers)

    def _changed(self, index: int, quiet: list[list[str]]) -> bool:
        """Whether a change from log index `index` on is not a quiet one."""
        return any(not is_quiet(quiet, ev.element, ev.dst) for ev, _ in self.log[index:])

    # ---- answers
    def update(
        self,
        request_id: str,
        client: Client,
        refusal: str | None = None,
        samples: list[tuple[int, int, dict[str, tuple[float, float, float]]]] = (),  # type: ignore[assignment]
        answers: dict[str, str | None] | None = None,
        lead: list[Any] = (),  # type: ignore[assignment]
    ) -> CellUpdate:
        """The answer to `request_id`: the changes this client has not seen, and the view.
        `lead`: frames that go first (a run-ahead's record, which has its changes in it)."""
        world = self.world
        seen = client.seen
        frames: list[Any] = list(lead)
        pending = list(samples)
        for pos in range(max(client.cursor, self.base), self.end):
            while pending and pending[0][0] <= pos:
                _, tick, poses = pending.pop(0)
                frames.append(sample_frame(tick, poses))
                saw_poses(seen["arms"], poses)
            ev, pose = self.log[pos - self.base]
            frames.append(event_frame(ev, pose))
            if pose is not None:
                saw_poses(seen["arms"], {ev.element: pose})
        for _, tick, poses in pending:
            frames.append(sample_frame(tick, poses))
            saw_poses(seen["arms"], poses)
        client.cursor = self.end
        self._trim()
        arms = {}
        for a in self._arms:
            x, y, yaw = a.pose()
            m = a.motion()
            arms[a.name] = [x, y, yaw, m.busy, m.reached, m.refusal, code_of(m.refused)]
        targets = {}
        for element, slot in client.targets:
            where = world.resolve(element, slot)
            targets[(element, slot)] = where if isinstance(where, str) else list(where)
        contents = world.container_contents()
        return CellUpdate(
            request_id, refusal is None, refusal, world.tick, frames,
            _changed(seen["arms"], arms), _changed(seen["contents"], contents),
            [[e, s, w] for (e, s), w in _changed(seen["targets"], targets).items()],
            answers or {},
        )

    # ---- internals
    def _on_change(self, ev: ChangeEvent) -> None:
        arm = self.world.arms.get(ev.element)
        self.log.append((StateChanged.from_event(ev), arm.pose() if arm is not None else None))

    def _trim(self) -> None:
        if len(self.log) <= 2 * KEEP_LOG:
            return
        slowest = min((c.cursor for c in self.clients.values()), default=self.end)
        # a client gone quiet for very long may not pin the log for ever
        keep_to = max(min(slowest, self.end - KEEP_LOG), self.end - 10 * KEEP_LOG)
        cut = max(0, keep_to - self.base)
        del self.log[:cut]
        self.base += cut


def saw_poses(seen: dict[str, Any], poses: Any) -> None:
    """A frame set these arms' poses in the client's mirror: what it has seen of them (`seen`
    is a Client's `seen["arms"]`)."""
    for arm, p in poses.items():
        if arm in seen:
            seen[arm] = [*p, *seen[arm][3:]]


def _changed(seen: dict[Any, Any], now: dict[Any, Any]) -> dict[Any, Any]:
    """The entries of `now` that differ from `seen`, which is brought up to date."""
    out = {k: v for k, v in now.items() if seen.get(k) != v}
    seen.update(out)
    return out
