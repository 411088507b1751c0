"""The roles an element kind may claim, what each role promises, and a refusal as a value.

The learner, the recorder, the executor and the checks read an element by its role: an arm's
`moving`/`standstill`, a gripper's `holding`, a container's `giving_object`. Those names are
written here once, and a plugin's kind is checked against them when it registers
(``contract_problems``, called by episodic_cli/plugins.py), so a plugin author learns of a
missing state at registration, not in the learner. docs/plugins.md describes the roles.

A refusal (a command or a motion the cell will not do) is a ``Refusal``: a code the code
decides on (the executor's detour, verify's advice) and the sentence the operator reads.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING

from episodic_cli.model.esm import ElementKind, StateMachine

if TYPE_CHECKING:
    from episodic_cli.model.cell import Cell


class Role(StrEnum):
    """What an element is to the application; the same strings as in the files."""

    ROBOT_ARM = "robot_arm"
    GRIPPER = "gripper"
    CONTAINER = "container"
    MACHINE = "machine"
    WORKPIECE = "workpiece"
    OTHER = "other"


# The robot's own elements: their motion is the robot's, not an event of the process.
ROBOT_ROLES = frozenset({Role.ROBOT_ARM, Role.GRIPPER})
# The roles the recorder, the learner's vectors and verify leave out of the process state: the
# robot's own elements and the parts it carries (a part's state follows from the machines').
NOT_PROCESS_ROLES = frozenset({Role.ROBOT_ARM, Role.GRIPPER, Role.WORKPIECE})

# An arm: its tool point moves or stands still; it is sent to a target or stopped.
MOVING = "moving"
STANDSTILL = "standstill"
MOVE_TO = "move_to"
STOP = "stop"

# A gripper: open, closing, closed on nothing, holding a part, opening; told open or close.
OPEN = "open"
CLOSING = "closing"
CLOSED_EMPTY = "closed_empty"
HOLDING = "holding"
OPENING = "opening"
CLOSE = "close"  # the command; "open" is both a state and a command
GRIPPER_MOVING = frozenset({CLOSING, OPENING})
GRIPPER_DONE = frozenset({OPEN, HOLDING, CLOSED_EMPTY})  # where a grip (open or close) ends
GRIPPER_CLOSED = frozenset({CLOSING, CLOSED_EMPTY, HOLDING})  # the grip key opens these

# An arm or a gripper still on its way (a settled cell has none of these).
IN_MOTION = frozenset({MOVING}) | GRIPPER_MOVING
# Events the robot's own elements make by moving: never a reason to stop or to wait.
OWN_MOTION = frozenset({MOVING, STANDSTILL}) | GRIPPER_MOVING

# The interaction states (active states): a tool over a container or in a machine, ready to
# take a part (the element gives one) or to put one (the element gets one).
GIVING = "giving_object"
GETTING = "getting_object"
INTERACTION_STATES = (GIVING, GETTING)

# The slots a container resolves (`resolve(container, slot)`), by the interaction they serve.
NEXT_PART = "next_part"
NEXT_FREE = "next_free"
SLOT_FOR = {GIVING: NEXT_PART, GETTING: NEXT_FREE}

# The robot entry a cell names when the user names none (the first-party YuMi's kind).
DEFAULT_ROBOT = "yumi"


@dataclass(frozen=True)
class RoleContract:
    """What a machine claiming ``role`` must declare: every one of ``states`` and
    ``commands``, at least one of ``any_of``, and those of ``active`` it declares as active."""

    role: Role
    states: tuple[str, ...] = ()
    commands: tuple[str, ...] = ()
    any_of: tuple[str, ...] = ()
    active: tuple[str, ...] = ()


CONTRACTS: Mapping[Role, RoleContract] = {
    Role.ROBOT_ARM: RoleContract(Role.ROBOT_ARM, (STANDSTILL, MOVING), (MOVE_TO, STOP)),
    Role.GRIPPER: RoleContract(
        Role.GRIPPER, (OPEN, CLOSING, CLOSED_EMPTY, HOLDING, OPENING), (OPEN, CLOSE)
    ),
    # A container gives parts, takes them, or both (its slots are named by that, SLOT_FOR).
    Role.CONTAINER: RoleContract(Role.CONTAINER, any_of=INTERACTION_STATES,
                                 active=INTERACTION_STATES),
    # A machine may interact in its own active states (a station "serving" a tool).
    Role.MACHINE: RoleContract(Role.MACHINE, active=INTERACTION_STATES),
    Role.WORKPIECE: RoleContract(Role.WORKPIECE),
    Role.OTHER: RoleContract(Role.OTHER),
}


def machine_problems(machine: StateMachine) -> list[str]:
    """What ``machine`` lacks of its role's contract, one phrase each; [] when it keeps it."""
    try:
        contract = CONTRACTS[Role(machine.role)]
    except ValueError:
        known = ", ".join(r.value for r in Role)
        return [f"claims role {machine.role!r}, which is none of {known}"]
    role = contract.role.value
    problems = []
    missing = [s for s in contract.states if not machine.has_state(s)]
    if missing:
        problems.append(f"role {role!r} lacks state(s) {', '.join(missing)}")
    lacking = [c for c in contract.commands if machine.command(c) is None]
    if lacking:
        problems.append(f"role {role!r} lacks command(s) {', '.join(lacking)}")
    if contract.any_of and not any(machine.has_state(s) for s in contract.any_of):
        problems.append(f"role {role!r} lacks an interaction state "
                        f"({' or '.join(contract.any_of)})")
    passive = [s for s in contract.active if machine.has_state(s) and not machine.is_active(s)]
    if passive:
        problems.append(f"role {role!r}: state(s) {', '.join(passive)} must be active")
    return problems


def contract_problems(kind: ElementKind) -> list[str]:
    """Each member of ``kind`` whose machine breaks its role's contract, as a sentence."""
    out = []
    for m in kind.members:
        member = m.suffix or "(the entry itself)"
        out += [f"element kind {kind.name!r}, member {member} (machine {m.machine.name!r}) {p}"
                for p in machine_problems(m.machine)]
    return out


# A robot kind names its members by side: ``<robot>.<side>_arm`` carries
# ``<robot>.<side>_gripper``. The learner reads the pairing from a recording's names alone,
# without the bridge that knows it; a tutor script names arms by side.
def arm_element(robot: str, side: str) -> str:
    """The arm element on ``side`` of robot entry ``robot``."""
    return f"{robot}.{side}_arm"


def gripper_element(robot: str, side: str) -> str:
    """The gripper element on ``side`` of robot entry ``robot``."""
    return f"{robot}.{side}_gripper"


def arm_of(gripper: str) -> str:
    """The arm element a gripper element sits on."""
    return gripper.replace("_gripper", "_arm")


def robot_of(cell: Cell, kinds: Mapping[str, ElementKind]) -> str:
    """The cell's robot entry: the first whose kind has an arm or a gripper, found by role,
    not by kind name; ``DEFAULT_ROBOT`` when the cell has none."""
    for entry in cell.elements:
        kind = kinds.get(entry.kind)
        if kind is not None and any(m.machine.role in ROBOT_ROLES for m in kind.members):
            return entry.name
    return DEFAULT_ROBOT


class RefusalCode(StrEnum):
    """Why a cell refused a command or stopped a motion; the strings are stable."""

    OUT_OF_REACH = "out_of_reach"
    TOO_CLOSE = "too_close"  # too close to the arm's own shoulder
    JOINT_LIMIT = "joint_limit"
    COLLISION = "collision"  # the way ahead hits something
    SPEED = "speed"  # a joint would pass its speed limit
    BAD_ARGUMENT = "bad_argument"  # the command's arguments cannot be carried out
    NO_TARGET = "no_target"  # a semantic target resolves to nothing (no part left, no slot)
    NO_ELEMENT = "no_element"  # the command names an element the cell does not have
    NOT_VALID = "not_valid"  # the element's state machine does not take it (unknown, or not now)
    OTHER = "other"  # a refusal that says no more than its sentence


@dataclass(frozen=True, slots=True)
class Refusal:
    """A refusal: its code, and the sentence naming the element and the cause."""

    code: RefusalCode
    text: str

    def __str__(self) -> str:
        return self.text


def as_refusal(answer: Refusal | str | None) -> Refusal | None:
    """A command's answer as a value: a bridge may answer with a plain sentence (its code is
    then OTHER) or with a Refusal; None when it was accepted."""
    if answer is None or isinstance(answer, Refusal):
        return answer
    return Refusal(RefusalCode.OTHER, answer)


def text_of(refusal: Refusal | None) -> str | None:
    """A refusal's sentence, as people read it and files keep it; None when not refused."""
    return None if refusal is None else refusal.text


def code_of(refusal: Refusal | None) -> str | None:
    """A refusal's code as a message carries it beside the text; None when not refused."""
    return None if refusal is None else refusal.code.value


def refusal_from(text: str | None, code: str | None) -> Refusal | None:
    """A refusal read back from a message or file (text, code); an unknown or missing code
    (an older writer) reads as OTHER."""
    if text is None:
        return None
    try:
        known = RefusalCode(code) if code is not None else RefusalCode.OTHER
    except ValueError:
        known = RefusalCode.OTHER
    return Refusal(known, text)
