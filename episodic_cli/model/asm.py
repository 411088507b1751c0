"""The application state machine (ASM): learned states, guarded transitions, provenance.

Conditions are on element states, as sets of literals ("tester is result_positive", "good is
not full"). Two conditions can both hold unless one literal contradicts the other; the learner
keeps every state's successors mutually exclusive, so execution is deterministic.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any


class StateType(StrEnum):
    """State types: robot motion, gripper motion, standstill (paper), plus element commands;
    the strings are what app files hold."""

    RM = "RM"
    GM = "GM"
    SS = "SS"
    CMD = "CMD"


RM, GM, SS, CMD = StateType.RM, StateType.GM, StateType.SS, StateType.CMD
STATE_TYPES = tuple(t.value for t in StateType)  # plain strings, as a file has them
# The fixed states every ASM has (paper, "Single shot learning of task").
START, SYSTEM_CONFIG, INIT, IDLE, EXCEPTION = "start", "system_config", "init", "idle", "exception"
FIXED_STATES = (START, SYSTEM_CONFIG, INIT, IDLE, EXCEPTION)
# The fixed states an app's ASM goes through (System Config is the cell's, before an app runs).
APP_FIXED_STATES = (START, INIT, IDLE, EXCEPTION)
# What takes the ASM along a fixed transition, in words.
ON_TEXT = {
    "boot": "the cell is up",
    "trigger": "the trigger holds",
    "source_empty": "the source has no part left: the batch is done, wait for the next",
    "shift_over": "the batches asked for are done",
    "done": "the task ends here",
    "stop": "an unexpected event, a refused command, a timeout",
    "abort": "the operator aborts",
}


@dataclass(frozen=True, order=True)
class Literal:
    """`element` is (or, negated, is not) in `state`."""

    element: str
    state: str
    negated: bool = False

    def holds(self, states: Mapping[str, str]) -> bool:
        return (states.get(self.element) == self.state) != self.negated

    def text(self) -> str:
        return f"{self.element} {'is not' if self.negated else 'is'} {self.state}"

    def to_str(self) -> str:
        return f"{self.element}{'!=' if self.negated else '='}{self.state}"

    @classmethod
    def parse(cls, text: str) -> Literal:
        if "!=" in text:
            el, st = text.split("!=", 1)
            return cls(el, st, True)
        el, sep, st = text.partition("=")
        if not sep or not el or not st:
            raise ValueError(f"expected 'element=state' or 'element!=state', got {text!r}")
        return cls(el, st)


@dataclass(frozen=True)
class Condition:
    """A conjunction of literals; the empty condition always holds."""

    literals: frozenset[Literal] = frozenset()

    @classmethod
    def of(cls, states: Mapping[str, str] | Iterable[Literal]) -> Condition:
        if isinstance(states, Mapping):
            return cls(frozenset(Literal(e, s) for e, s in states.items()))
        return cls(frozenset(states))

    def holds(self, states: Mapping[str, str]) -> bool:
        return all(lit.holds(states) for lit in self.literals)

    def compatible(self, other: Condition) -> bool:
        """Whether some element state vector could satisfy both."""
        need: dict[str, str] = {}
        forbid: dict[str, set[str]] = {}
        for lit in self.literals | other.literals:
            if lit.negated:
                forbid.setdefault(lit.element, set()).add(lit.state)
            elif need.setdefault(lit.element, lit.state) != lit.state:
                return False
        return all(need[e] not in forbid.get(e, ()) for e in need)

    def and_(self, extra: Iterable[Literal]) -> Condition:
        return Condition(self.literals | frozenset(extra))

    def sorted(self) -> list[Literal]:
        return sorted(self.literals)

    def text(self) -> str:
        return " and ".join(lit.text() for lit in self.sorted()) or "always"

    def to_list(self) -> list[str]:
        return [lit.to_str() for lit in self.sorted()]


@dataclass(frozen=True)
class Provenance:
    """Where a state was learned: which episode, which sim-time span."""

    episode: str
    t_start: float
    t_end: float

    def text(self) -> str:
        return f"learned from {self.episode}, {self.t_start:.1f} s–{self.t_end:.1f} s"


# A via-point: (x, y) in the cell; (dx, dy, element): an offset from that element's point, so a
# detour around a machine moves with the machine; (element, slot): through the element's fixed
# target (the approach in front of a door), resolved at run time.
Via = tuple[float, float] | tuple[float, float, str] | tuple[str, str]


@dataclass(frozen=True)
class Action:
    """What a state makes happen; `target` is semantic: element+slot, a named pose or a point."""

    do: str  # move_to | open | close | <element command> | wait
    element: str | None = None
    target: Mapping[str, Any] | None = None
    args: Mapping[str, Any] | None = None
    via: tuple[Via, ...] = ()

    def key(self) -> str:
        # via-points are the path, not the meaning: two moves to the same target are one step;
        # so are two moves to free space near the same element (where exactly is the hand's).
        target = self.target
        if target is not None and "point" in target and "near" in target:
            target = {"free": target["near"]}
        return json.dumps(
            {"do": self.do, "el": self.element, "target": target, "args": self.args},
            sort_keys=True,
        )


@dataclass(frozen=True)
class AsmState:
    """A learned state: what its `actions` do, by which arm, and the events it allows."""

    id: str
    type: StateType
    arm: str | None
    actions: tuple[Action, ...]
    allowed: frozenset[tuple[str, str]] = frozenset()
    provenance: tuple[Provenance, ...] = ()
    duration_s: float = 0.0  # longest demonstrated duration, for the timeout
    label: str = ""

    def identity(self) -> tuple[str, str | None, tuple[str, ...]]:
        return (self.type, self.arm, tuple(a.key() for a in self.actions))


@dataclass(frozen=True)
class Transition:
    """A learned transition from state `src` to `dst`, taken when `condition` holds."""

    src: str
    dst: str
    condition: Condition = field(default_factory=Condition)


@dataclass(frozen=True)
class FixedTransition:
    """A transition into or out of a fixed state: `on` what (ON_TEXT), when `condition`."""

    src: str
    dst: str
    on: str
    condition: Condition = field(default_factory=Condition)


@dataclass(frozen=True)
class Asm:
    """States by id in learned order, the transitions out of each, and the start trigger."""

    states: tuple[AsmState, ...]
    transitions: tuple[Transition, ...]
    trigger: Condition
    first: str | None

    def state(self, sid: str) -> AsmState:
        for s in self.states:
            if s.id == sid:
                return s
        raise KeyError(sid)

    def successors(self, sid: str) -> list[Transition]:
        return [t for t in self.transitions if t.src == sid]

    def predecessors(self, sid: str) -> list[Transition]:
        return [t for t in self.transitions if t.dst == sid]

    def ambiguities(self) -> list[tuple[str, Transition, Transition]]:
        """Pairs of successors of one state whose conditions can both hold (should be none)."""
        found = []
        for s in self.states:
            outs = self.successors(s.id)
            for i, a in enumerate(outs):
                for b in outs[i + 1 :]:
                    if a.dst != b.dst and a.condition.compatible(b.condition):
                        found.append((s.id, a, b))
        return found

    def batch_ends(self) -> frozenset[str]:
        """The states that take the next part from the source (the trigger's element): when
        it has none left the batch is done and the ASM goes back to Init."""
        source = {lit.element for lit in self.trigger.literals}
        return frozenset(
            s.id for s in self.states
            if s.type == RM and s.actions and s.actions[0].target is not None
            and s.actions[0].target.get("element") in source
        )

    def frame(self) -> tuple[FixedTransition, ...]:
        """The fixed states' transitions (paper: Start, Init, Idle, Exception; each learned
        state has its transition to Exception). They follow from the learned states alone,
        so an app file shows them and the executor goes by them."""
        out = [FixedTransition(START, INIT, "boot")]
        if self.first is not None:
            out.append(FixedTransition(INIT, self.first, "trigger", self.trigger))
        ends = self.batch_ends()
        out += [FixedTransition(s.id, INIT, "source_empty") for s in self.states if s.id in ends]
        out.append(FixedTransition(INIT, IDLE, "shift_over"))
        out += [FixedTransition(s.id, IDLE, "done") for s in self.states
                if not self.successors(s.id)]
        out += [FixedTransition(s.id, EXCEPTION, "stop") for s in self.states]
        out.append(FixedTransition(EXCEPTION, IDLE, "abort"))
        return tuple(out)
