"""The runtime half of an element: its current state, its variables and its change events."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from episodic_cli.model.esm import COMMON_STATES, CommandSpec, StateMachine
from episodic_cli.model.roles import Refusal, RefusalCode


@dataclass(frozen=True)
class ChangeEvent:
    """An element entered a new state. `cause` says who or what made it happen."""

    tick: int
    element: str
    src: str
    dst: str
    active: bool
    cause: str = "observed"
    command: str | None = None  # the ESM transition's output, when a command caused it


@dataclass(frozen=True)
class Command:
    """A command given to an element, and by whom: tutor, operator or executor."""

    element: str
    name: str
    args: Mapping[str, Any]
    by: str


class InvalidTransition(RuntimeError):
    """A bridge tried a state change its element's ESM does not declare (a plugin bug)."""


class Element:
    """One named element of a running cell."""

    __slots__ = ("name", "machine", "state", "variables", "_emit")

    def __init__(
        self, name: str, machine: StateMachine, emit: Callable[[ChangeEvent], None]
    ) -> None:
        self.name = name
        self.machine = machine
        self.state = "start"
        self.variables: dict[str, Any] = {}
        self._emit = emit

    @property
    def active(self) -> bool:
        return self.machine.is_active(self.state)

    def boot(self, first_state: str, tick: int = 0) -> None:
        """Walk the common states start → init → system_config → idle → first operational one."""
        for nxt in COMMON_STATES[1:]:
            self.enter(nxt, tick, "boot")
        self.enter(first_state, tick, "boot")

    def enter(
        self, dst: str, tick: int, cause: str = "observed", command: str | None = None
    ) -> ChangeEvent | None:
        """Change state and emit the event; entering the current state is no change."""
        if dst == self.state:
            return None
        spec = self.machine.transition(self.state, dst, command)
        if spec is None:
            raise InvalidTransition(
                f"{self.name} ({self.machine.name}): no transition {self.state} → {dst}"
            )
        event = ChangeEvent(
            tick, self.name, self.state, dst, self.machine.is_active(dst), cause, spec.command
        )
        self.state = dst
        self._emit(event)
        return event

    def refusal(self, name: str, args: Mapping[str, Any] | None = None) -> str | None:
        """Why this command cannot be accepted now (the sentence), or None when it can."""
        refused = self.refused(name, args)
        return None if refused is None else refused.text

    def refused(self, name: str, args: Mapping[str, Any] | None = None) -> Refusal | None:
        """Why this command cannot be accepted now, as a value, or None when it can."""
        spec = self.machine.command(name)
        if spec is None:
            known = ", ".join(c.name for c in self.machine.commands) or "none"
            return Refusal(RefusalCode.NOT_VALID,
                           f"{self.name} has no command {name!r} (it accepts: {known})")
        if self.state in COMMON_STATES or (spec.valid_in and self.state not in spec.valid_in):
            where = ", ".join(spec.valid_in) if spec.valid_in else "an operational state"
            return Refusal(RefusalCode.NOT_VALID,
                           f"{self.name}: {name} is not valid in {self.state} (valid in: {where})")
        why = _arg_refusal(self.name, spec, args or {})
        return None if why is None else Refusal(RefusalCode.BAD_ARGUMENT, why)


def _arg_refusal(element: str, spec: CommandSpec, args: Mapping[str, Any]) -> str | None:
    known = {a.name for a in spec.args}
    for key in args:
        if key not in known:
            return f"{element}.{spec.name}: unknown argument {key!r}"
    for a in spec.args:
        if a.required and a.name not in args:
            return f"{element}.{spec.name}: missing argument {a.name!r}"
    return None


def not_by_hand(element: Element | None, action: str) -> str | None:
    """Why a person cannot do `action` on `element` (it is a machine command), or None; the
    element's own state machine still has its say when the action is carried out."""
    if element is None:
        return None
    spec = element.machine.command(action)
    if spec is None or spec.operator:
        return None
    hands = [c.name for c in element.machine.commands if c.operator]
    return (f"{element.name}: {action} is a machine command, not a hand action "
            f"(hand actions: {', '.join(hands) or 'none'})")
