"""Element state machines as data: states, active states, transitions, commands, options.

An element kind is application-independent (paper, "State machines"): nothing here knows about
machine tending. Everything is a frozen value so kinds can be shared, compared and serialised.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from episodic_cli.model.layout import Footprint

COMMON_STATES: tuple[str, ...] = ("start", "init", "system_config", "idle")
_COMMON_NAMES = {"start": "Start", "init": "Init", "system_config": "System Config", "idle": "Idle"}

OPTION_TYPES = ("int", "float", "number", "str", "bool", "point", "size", "str_list", "enum", "map")


@dataclass(frozen=True)
class StateSpec:
    """A state of an element kind; an `active` one means the element interacts with another."""

    id: str
    name: str
    active: bool = False
    description: str = ""


@dataclass(frozen=True)
class TransitionSpec:
    """An element's move from `src` to `dst` on `condition`, started by `command` if any."""

    src: str
    dst: str
    condition: str
    command: str | None = None


@dataclass(frozen=True)
class ArgSpec:
    """An argument of a command: its name, type (an OPTION_TYPES name), whether required."""

    name: str
    type: str = "str"
    required: bool = True
    description: str = ""


@dataclass(frozen=True)
class CommandSpec:
    """A command the element accepts; `valid_in` empty means every operational state."""

    name: str
    valid_in: tuple[str, ...] = ()
    args: tuple[ArgSpec, ...] = ()
    description: str = ""
    operator: bool = False  # a person's hand action (unload a tray), not a machine command


@dataclass(frozen=True)
class OptionSpec:
    """One key an element entry may carry in a cell file."""

    name: str
    type: str
    required: bool = False
    default: Any = None
    choices: tuple[Any, ...] = ()
    min: float | None = None
    max: float | None = None
    description: str = ""

    def __post_init__(self) -> None:
        if self.type not in OPTION_TYPES:
            raise ValueError(f"option {self.name!r}: unknown type {self.type!r}")


@dataclass(frozen=True)
class StateMachine:
    """One element's ESM. The common states and the boot chain are added for every kind."""

    name: str
    states: tuple[StateSpec, ...]
    transitions: tuple[TransitionSpec, ...]
    commands: tuple[CommandSpec, ...] = ()
    role: str = "other"  # robot_arm | gripper | container | machine | workpiece | other
    description: str = ""
    # Fixed points of the element an arm can be led to, by slot name (`resolve(element,
    # slot)`): a motion a person ends there is learned as that target, and one that passes
    # there goes through it (a machine's load point, the approach in front of its door).
    targets: tuple[str, ...] = ()
    _index: Mapping[str, StateSpec] = field(init=False, repr=False, compare=False)
    _edges: Mapping[tuple[str, str], tuple[TransitionSpec, ...]] = field(
        init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        ids = [s.id for s in self.states]
        if len(ids) != len(set(ids)):
            dup = sorted({i for i in ids if ids.count(i) > 1})
            raise ValueError(f"{self.name}: states declared twice: {dup}")
        names = [c.name for c in self.commands]
        if len(names) != len(set(names)):
            raise ValueError(f"{self.name}: commands declared twice: {sorted(set(names))}")
        own = set(ids)
        clash = own.intersection(COMMON_STATES)
        if clash:
            raise ValueError(f"{self.name}: common states are added for you: {sorted(clash)}")
        common = tuple(StateSpec(s, _COMMON_NAMES[s]) for s in COMMON_STATES)
        boot = (
            TransitionSpec("start", "init", "powered on"),
            TransitionSpec("init", "system_config", "element found"),
            TransitionSpec("system_config", "idle", "configured"),
        ) + tuple(TransitionSpec("idle", s.id, "observed at start") for s in self.states)
        all_states = common + self.states
        object.__setattr__(self, "states", all_states)
        object.__setattr__(self, "transitions", boot + self.transitions)
        object.__setattr__(self, "_index", {s.id: s for s in all_states})
        edges: dict[tuple[str, str], tuple[TransitionSpec, ...]] = {}
        for t in self.transitions:
            for end in (t.src, t.dst):
                if end not in self._index:
                    raise ValueError(f"{self.name}: transition uses unknown state {end!r}")
            edges[(t.src, t.dst)] = edges.get((t.src, t.dst), ()) + (t,)
        object.__setattr__(self, "_edges", edges)
        for c in self.commands:
            for s in c.valid_in:
                if s not in self._index:
                    raise ValueError(f"{self.name}: command {c.name!r} valid in unknown {s!r}")

    @property
    def operational_states(self) -> tuple[StateSpec, ...]:
        return tuple(s for s in self.states if s.id not in COMMON_STATES)

    @property
    def active_states(self) -> tuple[str, ...]:
        return tuple(s.id for s in self.states if s.active)

    def has_state(self, state: str) -> bool:
        return state in self._index

    def state(self, state: str) -> StateSpec:
        return self._index[state]

    def is_active(self, state: str) -> bool:
        spec = self._index.get(state)
        return bool(spec and spec.active)

    def transition(self, src: str, dst: str, command: str | None = None) -> TransitionSpec | None:
        """The declared transition src → dst; with a command, the one that command outputs."""
        specs = self._edges.get((src, dst), ())
        for t in specs:
            if t.command == command:
                return t
        # A command's side effect that the ESM does not name as its output is still that
        # transition, but never one credited to a different command.
        for t in specs:
            if t.command is None:
                return t
        return None if command is not None else (specs[0] if specs else None)

    def command(self, name: str) -> CommandSpec | None:
        for c in self.commands:
            if c.name == name:
                return c
        return None

    def commands_valid_in(self, state: str) -> tuple[CommandSpec, ...]:
        if state in COMMON_STATES:
            return ()
        return tuple(c for c in self.commands if not c.valid_in or state in c.valid_in)


# A check across several options of one entry: returns (option name, message) pairs.
CrossCheck = Callable[[Mapping[str, Any]], list[tuple[str, str]]]


@dataclass(frozen=True)
class Member:
    """One element an entry of this kind makes; suffix "" means the entry itself."""

    suffix: str
    machine: StateMachine

    def element_name(self, entry: str) -> str:
        return f"{entry}.{self.suffix}" if self.suffix else entry


@dataclass(frozen=True)
class ElementKind:
    """What a cell file's `kind:` names. A YuMi entry makes four elements, a tray one.

    `bridge` is an import path "module:callable" so that listing or validating never imports
    simulation code (startup stays fast, a broken sim never blocks the CLI).
    """

    name: str
    members: tuple[Member, ...]
    options: tuple[OptionSpec, ...] = ()
    description: str = ""
    bridge: str | None = None
    check: CrossCheck | None = field(default=None, compare=False)
    # Where an element of this kind stands, from its options (model/layout.py); None: the
    # layout check leaves it out.
    footprint: Callable[[Mapping[str, Any]], Footprint] | None = field(default=None,
                                                                        compare=False)

    def __post_init__(self) -> None:
        if not self.members:
            raise ValueError(f"element kind {self.name!r} has no members")
        suffixes = [m.suffix for m in self.members]
        if len(suffixes) != len(set(suffixes)):
            raise ValueError(f"element kind {self.name!r}: member suffixes repeat: {suffixes}")

    def option(self, name: str) -> OptionSpec | None:
        for o in self.options:
            if o.name == name:
                return o
        return None
