"""Tutor scripts: what a tutor does, for headless teaching and tests.

The format, commented: cells/machine_tending.teach.yaml.

The learner never reads a script: a script only drives the lead-through inputs the keyboard
does. Validated like a cell file: every problem names the file, line and column.
"""

from __future__ import annotations

from dataclasses import dataclass
from os import PathLike
from typing import Any

from episodic_cli.store.yamlio import (
    FileError,
    FileErrors,
    Map,
    Node,
    Problems,
    Scalar,
    Seq,
    as_enum,
    as_int,
    as_number,
    as_point,
    as_str,
    check_format,
    check_keys,
    error_at,
    expect_map,
    expect_seq,
    parse_file,
)

FORMAT = 1
ARMS = ("left", "right")
# A wait longer than an hour is a typo or damage; a whole script runs at most MAX_SCRIPT_S of
# sim time (teach's --max-sim-time), so that no script can keep teaching busy for ever.
MAX_WAIT_S = 3600.0
MAX_SCRIPT_S = 14_400.0


@dataclass(frozen=True)
class Target:
    """A point, a named pose (`home`), or an element with an optional slot."""

    point: tuple[float, float] | None = None
    pose: str | None = None
    element: str | None = None
    slot: str | None = None


@dataclass(frozen=True)
class Jog:
    """A script step: jog an arm's tool to a target by lead-through."""

    arm: str
    to: Target
    line: int = 0


@dataclass(frozen=True)
class Grip:
    """A script step: open or close an arm's gripper."""

    arm: str
    do: str
    line: int = 0


@dataclass(frozen=True)
class ElementCommand:
    """A script step: give an element one of its commands."""

    element: str
    do: str
    args: tuple[tuple[str, Any], ...] = ()
    line: int = 0


@dataclass(frozen=True)
class Operator:
    """A script step: an operator's hand action on an element (fill, unload)."""

    element: str
    do: str
    line: int = 0


@dataclass(frozen=True)
class Wait:
    """A script step: wait some seconds, or until an element is in one of some states."""

    seconds: float | None = None
    element: str | None = None
    states: tuple[str, ...] = ()
    timeout: float = 60.0
    line: int = 0


ScriptStep = Jog | Grip | ElementCommand | Operator | Wait


@dataclass(frozen=True)
class TutorScript:
    """A tutor script as read from its file: the steps and how the tutor moves."""

    path: str
    steps: tuple[ScriptStep, ...]
    jog_speed: float = 100.0
    jitter: float = 0.0
    seed: int = 0
    max_sim_time: float = MAX_SCRIPT_S  # sim seconds; the tutor stops the script past it


def load_script(path: str | PathLike[str]) -> TutorScript:
    """Read and validate a tutor script; raise FileErrors naming file:line:col."""
    parsed = parse_file(path)
    problems = Problems()
    for p in parsed.problems:
        problems.add(p)
    root = expect_map(parsed.root, "the tutor script")
    problems.attempt(
        check_keys,
        root,
        {"format", "steps"},
        {"jog_speed", "jitter", "seed", "description"},
        "the tutor script",
    )
    check_format(root, problems, FORMAT, "script")
    jog_speed = _opt(problems, root, "jog_speed", as_number, 100.0)
    if not 1.0 <= jog_speed <= 250.0:
        problems.add(
            error_at(
                root.get("jog_speed") or root,
                f"jog_speed is 1–250 mm/s (manual jog limit), got {jog_speed:g}",
            )
        )
    jitter = _opt(problems, root, "jitter", as_number, 0.0)
    if not 0.0 <= jitter <= 20.0:
        problems.add(error_at(root.get("jitter") or root, f"jitter is 0–20 mm, got {jitter:g}"))
    seed = _opt(problems, root, "seed", as_int, 0)
    steps: list[ScriptStep] = []
    steps_node = root.get("steps")
    if steps_node is not None:
        seq = problems.attempt(expect_seq, steps_node, "steps")
        if isinstance(seq, Seq):
            for item in seq:
                step = problems.attempt(_step, item)
                if step is not None:
                    steps.append(step)
    problems.raise_if_any()
    return TutorScript(str(path), tuple(steps), jog_speed, jitter, seed)


def _opt(problems: Problems, root: Map, key: str, conv: Any, default: Any) -> Any:
    node = root.get(key)
    if node is None:
        return default
    value = problems.attempt(conv, node)
    return default if value is None else value


_KINDS = ("jog", "grip", "command", "operator", "wait")


def _step(node: Node) -> ScriptStep:
    m = expect_map(node, "a step")
    if len(m) != 1:
        raise error_at(m, f"a step is one of {', '.join(_KINDS)}: one key, got {len(m)}")
    key_node, body = m.entries[0]
    kind = key_node.value
    if kind not in _KINDS:
        raise error_at(key_node, f"unknown step {kind!r}; steps are: {', '.join(_KINDS)}")
    b = expect_map(body, f"the {kind} step")
    line = key_node.line
    if kind == "jog":
        _keys(b, {"arm", "to"}, set(), "jog")
        return Jog(as_enum(b.get("arm"), ARMS), _target(b.get("to")), line)
    if kind == "grip":
        _keys(b, {"arm", "do"}, set(), "grip")
        return Grip(as_enum(b.get("arm"), ARMS), as_enum(b.get("do"), ("open", "close")), line)
    if kind == "command":
        _keys(b, {"element", "do"}, {"args"}, "command")
        args = b.get("args")
        pairs = tuple(sorted(expect_map(args, "args").to_python().items())) if args else ()
        return ElementCommand(as_str(b.get("element")), as_str(b.get("do")), pairs, line)
    if kind == "operator":
        _keys(b, {"element", "do"}, set(), "operator")
        return Operator(as_str(b.get("element")), as_str(b.get("do")), line)
    return _wait(b, line)


def _keys(m: Map, required: set[str], optional: set[str], what: str) -> None:
    try:
        check_keys(m, required, optional, f"the {what} step")
    except FileErrors as errs:
        raise errs.errors[0] from None


def _wait(b: Map, line: int) -> Wait:
    if b.get("seconds") is not None:
        _keys(b, {"seconds"}, set(), "wait")
        secs = as_number(b.get("seconds"))
        if not 0 <= secs <= MAX_WAIT_S:
            raise error_at(b.get("seconds"), f"seconds must be 0 to {MAX_WAIT_S:g}, got {secs:g}")
        return Wait(seconds=secs, line=line)
    _keys(b, {"element", "state"}, {"timeout"}, "wait")
    st = b.get("state")
    states = (
        (as_str(st),)
        if isinstance(st, Scalar)
        else tuple(as_str(s) for s in expect_seq(st, "state"))
    )
    timeout = as_number(b.get("timeout")) if b.get("timeout") is not None else 60.0
    if not 0 <= timeout <= MAX_WAIT_S:
        raise error_at(b.get("timeout"), f"timeout must be 0 to {MAX_WAIT_S:g} s, "
                                         f"got {timeout:g}")
    return Wait(element=as_str(b.get("element")), states=states, timeout=timeout, line=line)


def _target(node: Node | None) -> Target:
    if node is None:
        raise FileError("<script>", 1, 1, "a jog needs `to`")
    if isinstance(node, Scalar):
        name = as_str(node)
        return Target(pose=name)
    if isinstance(node, Seq):
        return Target(point=as_point(node))
    m = expect_map(node, "a jog target")
    _keys(m, {"element"}, {"slot"}, "jog target")
    # slots are the element's own (a tray's next_part / next_free, the tester's front):
    # the cell checks them when the script runs
    slot = as_str(m.get("slot")) if m.get("slot") is not None else None
    return Target(element=as_str(m.get("element")), slot=slot)
