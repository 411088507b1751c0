"""The bus's own message types: an element's state changes, a command and its reply, the
operator's answer, and the `step_request`/`step_done` pair of lock-step driving.

There is deliberately no per-tick message: elements publish state *changes*; lock-step driving
of a remote world uses a `step_request`/`step_done` pair, or the cell protocol's `step_until`
(remote/messages.py), not a message per element per tick.

Each type registers with the protocol (protocol.py: the wire form, VERSION, `parse`) where it
is defined. This module exports the protocol's names too, so that a driver or a protocol built
on the bus imports its messages and their parsing from one place.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

from episodic_cli.bus.protocol import (
    _TYPES,
    MAX_BYTES,
    PROTOCOLS,
    VERSION,
    Message,
    message_types,
    parse,
    register,
    version_reply,
    wire_keys,
)
from episodic_cli.bus.wire import (
    BadMessage,
    BadVersion,
    check_bool,
    check_element,
    check_int,
    check_name,
    check_text,
    kind,
    plain,
)
from episodic_cli.model.element import ChangeEvent, Command

__all__ = [
    "_TYPES",
    "MAX_BYTES",
    "PROTOCOLS",
    "VERSION",
    "BadMessage",
    "BadVersion",
    "CommandMsg",
    "CommandReply",
    "Message",
    "OperatorAnswer",
    "StateChanged",
    "StepDone",
    "StepRequest",
    "message_types",
    "parse",
    "register",
    "version_reply",
    "wire_keys",
]

ANSWERS = ("continue", "learn", "abort")


@register
@dataclass(frozen=True)
class StateChanged(Message):
    """An element entered a new state (`model.element.ChangeEvent` on the wire)."""

    TYPE: ClassVar[str] = "state_changed"
    element: str
    src: str
    dst: str
    active: bool
    tick: int
    cause: str = "observed"
    command: str | None = None

    def __post_init__(self) -> None:
        check_element(self, "element")
        check_name(self, "src")
        check_name(self, "dst")
        check_bool(self, "active")
        check_int(self, "tick", 0)
        check_text(self, "cause", limit=200)
        check_name(self, "command", optional=True)

    @classmethod
    def from_event(cls, ev: ChangeEvent) -> StateChanged:
        global _from_last
        last = _from_last  # a served world's log and its element's driver both make one of
        if last[0] is ev:  # the same event in a row: it is checked once (both are frozen)
            return last[1]
        msg = cls(ev.element, ev.src, ev.dst, ev.active, ev.tick, ev.cause, ev.command)
        _from_last = (ev, msg)
        return msg

    def to_event(self) -> ChangeEvent:
        return ChangeEvent(
            self.tick, self.element, self.src, self.dst, self.active, self.cause, self.command
        )


_from_last: tuple[ChangeEvent | None, StateChanged | None] = (None, None)


@register
@dataclass(frozen=True)
class CommandMsg(Message):
    """Do `name` with `args` on `element`; `id` is unique per command, so resends are spotted."""

    TYPE: ClassVar[str] = "command"
    ONCE: ClassVar[bool] = True
    id: str
    element: str
    name: str
    args: Mapping[str, Any] = field(default_factory=dict)
    by: str = "executor"

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_element(self, "element")
        check_name(self, "name")
        check_name(self, "by")
        if not isinstance(self.args, Mapping):
            raise BadMessage(f"command: args must be an object, got {kind(self.args)}")
        # our own plain copy (tuples become lists), so the value equals its round trip
        object.__setattr__(self, "args", plain(dict(self.args), "command.args"))

    @classmethod
    def from_command(cls, cmd: Command, id: str) -> CommandMsg:
        return cls(id, cmd.element, cmd.name, dict(cmd.args), cmd.by)

    def to_command(self) -> Command:
        return Command(self.element, self.name, dict(self.args), self.by)


@register
@dataclass(frozen=True)
class CommandReply(Message):
    """The element's answer to command `id`: accepted, or refused with the reason."""

    TYPE: ClassVar[str] = "command_reply"
    id: str
    ok: bool
    refusal: str | None = None

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_bool(self, "ok")
        check_text(self, "refusal", optional=True)
        if self.ok != (self.refusal is None):
            raise BadMessage("command_reply: a refusal is given exactly when ok is false")


@register
@dataclass(frozen=True)
class OperatorAnswer(Message):
    """The operator's answer to the exception raised in ASM state `asm_state`."""

    TYPE: ClassVar[str] = "operator_answer"
    answer: str
    asm_state: str

    def __post_init__(self) -> None:
        if self.answer not in ANSWERS:
            raise BadMessage(f"operator_answer: answer must be one of {', '.join(ANSWERS)}")
        check_name(self, "asm_state")


@register
@dataclass(frozen=True)
class StepRequest(Message):
    """Advance a remote world by `ticks` fixed steps (lock-step driving)."""

    TYPE: ClassVar[str] = "step_request"
    ONCE: ClassVar[bool] = True
    id: str
    ticks: int = 1

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_int(self, "ticks", 1)


@register
@dataclass(frozen=True)
class StepDone(Message):
    """The world finished step request `id` and is now at `tick`."""

    TYPE: ClassVar[str] = "step_done"
    id: str
    tick: int

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_int(self, "tick", 0)

