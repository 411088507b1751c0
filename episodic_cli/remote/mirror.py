"""The client's picture of a served world, kept from the `cell_update`s it receives.

Element states are set from the `state_changed` messages in an update's frames, replayed in
the world's order to whoever subscribed (the executor, the recorder), with the arm poses the
world had at each change and the tool-path samples in between; the rest of the update — arm
poses and motion, container contents, resolved targets — is what changed in the view since the
client's last update, and is merged in. Between requests nothing moves, so the picture is the
world's until the next request.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from typing import Any

from episodic_cli.bus.messages import StateChanged
from episodic_cli.cell.bridge import MotionStatus
from episodic_cli.model.element import ChangeEvent, Command, Element
from episodic_cli.model.esm import ElementKind
from episodic_cli.model.roles import Refusal, RefusalCode, refusal_from
from episodic_cli.remote.messages import CellInfo, CellUpdate

log = logging.getLogger("episodic.bus")


class CellError(Exception):
    """The served cell cannot be driven from here (wrong kinds, reset by someone else…)."""


class Mirror:
    """A served world as its updates show it; `cell` names it in messages and logs."""

    def __init__(self, cell: str, info: CellInfo, kinds: Mapping[str, ElementKind]) -> None:
        self.cell = cell
        self.seed, self.tick, self.dt = info.seed, info.tick, info.dt
        self.runs_ahead = info.runs_ahead  # the executor version the cell can run ahead
        self.arm_info: dict[str, dict[str, str]] = {k: dict(v) for k, v in info.arms.items()}
        self.external = tuple(info.external)
        self.elements = {n: _mirror(n, e, kinds, self._no_emit) for n, e in info.elements.items()}
        self._listeners: list[Callable[[ChangeEvent], None]] = []
        self._command_listeners: list[Callable[[Command, str | None], None]] = []
        self._arms: dict[str, list[Any]] = {}
        self._contents: dict[str, dict[str, int]] = {}
        self._targets: dict[tuple[str, str | None], Any] = {}
        self._applying = False
        self._queued: list[tuple[CellUpdate, Callable[[], None] | None]] = []

    def subscribe(self, fn: Callable[[ChangeEvent], None]) -> None:
        self._listeners.append(fn)

    def subscribe_commands(self, fn: Callable[[Command, str | None], None]) -> None:
        self._command_listeners.append(fn)

    def tool_pose(self, arm: str) -> tuple[float, float, float]:
        self._settle()
        a = self._arm(arm)
        return (a[0], a[1], a[2])

    def motion(self, arm: str) -> MotionStatus:
        self._settle()
        a = self._arm(arm)
        return MotionStatus(a[3], a[4], refusal_from(a[5], a[6] if len(a) > 6 else None))

    def refusal_of(self, element: str, text: str) -> Refusal:
        """A refusal that came over the bus as its sentence, as a value. A command an arm
        refused is the goal it keeps refused, and its view carries that refusal's code
        (docs/formats.md); any other is OTHER, as the bus carries no code for it."""
        a = self._arms.get(element)
        if a is not None and a[5] == text and len(a) > 6:
            return refusal_from(text, a[6]) or Refusal(RefusalCode.OTHER, text)
        return Refusal(RefusalCode.OTHER, text)

    def container_contents(self) -> dict[str, dict[str, int]]:
        self._settle()
        return {k: dict(v) for k, v in self._contents.items()}

    def told(self, cmd: Command, refusal: str | None) -> None:
        """A command was given and answered: its listeners hear it (before its changes)."""
        for fn in self._command_listeners:
            fn(cmd, refusal)

    def _settle(self) -> None:
        """Bring the picture up to date before it is read (a subclass may have answers due)."""

    def _apply(self, update: CellUpdate, on_sample: Callable[[], None] | None) -> None:
        # A listener may give a command while changes are replayed (the executor stopping the
        # arms): its update waits until this one is through, so changes stay in world order.
        self._queued.append((update, on_sample))
        if self._applying:
            return
        self._applying = True
        try:
            while self._queued:
                self._replay(*self._queued.pop(0))
        finally:
            self._applying = False

    def _replay(self, update: CellUpdate, on_sample: Callable[[], None] | None) -> None:
        for ev, extra in update.replay():
            if ev is not None:
                self.take_change(ev, extra)
                continue
            if not isinstance(extra, tuple):
                raise CellError(f"cell {self.cell!r} sent run-ahead frames unasked")
            self.tick, poses = extra
            for arm, pose in poses.items():
                self._set_pose(arm, pose)
            if on_sample is not None:
                on_sample()
        # the view comes as what changed since the last update (world_view.py)
        self.tick = update.tick
        self.take_view(update.arms, update.contents, update.targets)

    def take_change(self, ev: StateChanged, pose: list[float] | None) -> None:
        """One change, as it happened in the world: the element's state, then its listeners."""
        if pose is not None:
            self._set_pose(ev.element, pose)
        el = self.elements.get(ev.element)
        if el is None:
            log.warning("%s: a change of unknown element %s ignored", self.cell, ev.element)
            return
        el.state, self.tick = ev.dst, ev.tick
        event = ev.to_event()
        for fn in self._listeners:
            fn(event)

    def take_view(self, arms: Mapping[str, Any], contents: Mapping[str, Any],
                   targets: list[Any]) -> None:
        self._arms.update((a, list(v)) for a, v in arms.items())
        self._contents.update((k, dict(v)) for k, v in contents.items())
        self._targets.update(((e, s), where) for e, s, where in targets)

    def _set_pose(self, arm: str, pose: list[float]) -> None:
        a = self._arms.setdefault(arm, [0.0, 0.0, 0.0, False, False, None])
        a[0], a[1], a[2] = pose

    def _arm(self, arm: str) -> list[Any]:
        try:
            return self._arms[arm]
        except KeyError:
            raise KeyError(f"no arm {arm!r} (arms: {', '.join(self._arms) or 'none'})") from None

    @staticmethod
    def _no_emit(event: ChangeEvent) -> None:
        """Mirror elements are set from the world's changes, never entered here."""


def _mirror(name: str, entry: Mapping[str, str], kinds: Mapping[str, ElementKind],
            emit: Callable[[ChangeEvent], None]) -> Element:
    kind = kinds.get(entry["kind"])
    machine = next((m.machine for m in kind.members if m.machine.name == entry["machine"]),
                   None) if kind is not None else None
    if machine is None:
        raise CellError(f"the served cell's {name} is a {entry['kind']} ({entry['machine']}), "
                        f"which no plugin installed here provides")
    el = Element(name, machine, emit)
    el.state = entry["state"]
    return el
