"""The data collector: every state change, every command and who gave it, the tool paths.

It works on any cell port (the sim world now, a bus client later): it only subscribes to
events and commands and reads tool poses.
"""

from __future__ import annotations

from collections.abc import Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from episodic_cli.learn.episode import ElementInfo, EpisodeWriter, header_for
from episodic_cli.model.element import ChangeEvent, Command
from episodic_cli.model.esm import ElementKind
from episodic_cli.model.roles import MOVING, NOT_PROCESS_ROLES, Role

if TYPE_CHECKING:
    from episodic_cli.cell.port import CellPort
    from episodic_cli.model.cell import Cell


def new_episode_id() -> str:
    return datetime.now(UTC).strftime("%Y%m%dT%H%M%S%f")[:-3]


def element_infos(port: CellPort, kinds: Mapping[str, ElementKind],
                  cell: Cell) -> dict[str, ElementInfo]:
    infos: dict[str, ElementInfo] = {}
    for entry in cell.elements:
        kind = kinds[entry.kind]
        for member in kind.members:
            m = member.machine
            infos[member.element_name(entry.name)] = ElementInfo(
                entry.kind, m.name, m.role, tuple(s.id for s in m.operational_states),
                m.active_states,
            )
    for name, el in port.elements.items():
        infos.setdefault(name, ElementInfo(el.machine.name, el.machine.name, el.machine.role))
    return infos


class Recorder:
    """Records one episode to `path` from `start()` to `stop()`."""

    def __init__(
        self,
        port: CellPort,
        path: Path,
        infos: Mapping[str, ElementInfo],
        cell_name: str,
        episode_id: str | None = None,
        fix: Mapping[str, str | None] | None = None,
        pose_every: int = 5,
        **header_extra: Any,
    ) -> None:
        self.port = port
        self.path = Path(path)
        self.id = episode_id or new_episode_id()
        self.infos = dict(infos)
        self.cell_name = cell_name
        self.fix = fix
        self.pose_every = max(1, pose_every)
        self.header_extra = header_extra
        self.arms = [n for n, i in self.infos.items() if i.role == Role.ROBOT_ARM]
        self._writer: EpisodeWriter | None = None
        self._subscribed = False
        self.events = 0

    @property
    def recording(self) -> bool:
        return self._writer is not None

    def start(self) -> None:
        poses: dict[str, dict[str, list[float]]] = {}
        for arm in self.arms:
            home = self.port.resolve(arm, "home")
            if not isinstance(home, str):
                poses[arm] = {"home": [round(home[0], 3), round(home[1], 3)]}
        anchors: dict[str, list[float]] = {}
        for name, info in self.infos.items():
            if info.role in NOT_PROCESS_ROLES:
                continue
            where = self.port.resolve(name, None)
            if not isinstance(where, str):
                anchors[name] = [round(where[0], 3), round(where[1], 3)]
        head = header_for(self.id, self.cell_name, self.port.dt, self.infos, poses, self.fix,
                          anchors=anchors, targets=self._targets(), **self.header_extra)
        self._writer = EpisodeWriter(self.path, head)
        if not self._subscribed:
            self.port.subscribe(self._on_event)
            self.port.subscribe_commands(self._on_command)
            self._subscribed = True
        t = self.port.tick
        states = {n: e.state for n, e in self.port.elements.items()}
        self._writer.write({"t": t, "ev": "boot", "states": states})
        for arm in self.arms:
            self._pose(arm, t)
        self._writer.write({"t": t, "ev": "begin"})

    def _targets(self) -> dict[str, dict[str, list[float]]]:
        """Each element's fixed targets (its kind's `targets` slots) where they are now."""
        out: dict[str, dict[str, list[float]]] = {}
        for name, el in self.port.elements.items():
            for slot in el.machine.targets:
                where = self.port.resolve(name, slot)
                if not isinstance(where, str):
                    out.setdefault(name, {})[slot] = [round(where[0], 3), round(where[1], 3)]
        return out

    def on_tick(self) -> None:
        """Call after every world step: samples the tool path of moving arms."""
        w = self._writer
        if w is None:
            return
        t = self.port.tick
        if t % self.pose_every:
            return
        for arm in self.arms:
            el = self.port.elements.get(arm)
            if el is not None and el.state == MOVING:
                self._pose(arm, t)

    def stop(self) -> Path:
        w = self._writer
        if w is None:
            raise RuntimeError("not recording")
        t = self.port.tick
        for arm in self.arms:
            self._pose(arm, t)
        w.write({"t": t, "ev": "end"})
        self._writer = None
        return w.close()

    def abandon(self) -> None:
        if self._writer is not None:
            self._writer.abandon()
            self._writer = None

    def _pose(self, arm: str, t: int) -> None:
        assert self._writer is not None
        x, y, yaw = self.port.tool_pose(arm)
        self._writer.write(
            {"t": t, "ev": "pose", "arm": arm, "x": round(x, 2), "y": round(y, 2),
             "yaw": round(yaw, 2)}
        )

    def _on_event(self, ev: ChangeEvent) -> None:
        if self._writer is None:
            return
        self.events += 1
        self._writer.write(
            {"t": ev.tick, "ev": "state", "el": ev.element, "from": ev.src, "to": ev.dst,
             "active": ev.active, "cause": ev.cause, "cmd": ev.command}
        )
        if ev.element in self.arms:
            self._pose(ev.element, ev.tick)
        # a change is what learning needs: a crash must not take the last ones with it
        self._writer.flush()

    def _on_command(self, cmd: Command, refusal: str | None) -> None:
        if self._writer is None:
            return
        self._writer.write(
            {"t": self.port.tick, "ev": "cmd", "el": cmd.element, "name": cmd.name,
             "args": _jsonable(cmd.args), "by": cmd.by, "refused": refusal}
        )
        self._writer.flush()


def _jsonable(args: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in args.items():
        out[k] = [list(p) if isinstance(p, tuple) else p for p in v] if isinstance(
            v, list | tuple
        ) else v
    return out
