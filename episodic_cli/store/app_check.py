"""What an app must hold for the executor to follow it, checked when the file is read.

asm_read checks each value's shape; this checks the states as a whole, the way the executor
will use them: a state has the action its type needs (a motion an arm and a target, a gripper
or command state an element), a duration the clock can count, transitions into states it can
enter, and a trigger that can hold. Without it a damaged app loads and then fails mid-run
with an IndexError or KeyError; with it the problem is named at its line in app.yaml.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from episodic_cli.model.asm import CMD, GM, RM, Asm, AsmState
from episodic_cli.model.esm import ElementKind
from episodic_cli.model.roles import MOVE_TO
from episodic_cli.store.yamlio import FileError, Map, Node, Problems, Seq, error_at

MAX_DURATION_S = 86_400.0  # a day: one state of a cycle never takes longer


def _at(node: Map, key: str) -> Node:
    """The value at `key`, else the mapping (an empty list is falsy: no `or` here)."""
    value = node.get(key)
    return node if value is None else value


def _state_nodes(root: Map) -> dict[str, Map]:
    out: dict[str, Map] = {}
    states = root.get("states")
    for item in states if isinstance(states, Seq) else ():
        sid = item.get("id") if isinstance(item, Map) else None
        if isinstance(item, Map) and sid is not None and isinstance(sid.to_python(), str):
            out.setdefault(str(sid.to_python()), item)
    return out


def check_asm(root: Map, asm: Asm, problems: Problems) -> None:
    """Record every state, transition and trigger the executor could not follow."""
    nodes = _state_nodes(root)
    for st in asm.states:
        node = nodes.get(st.id, root)
        for message, key in _state_problems(st):
            problems.add(error_at(_at(node, key), message))
    _check_transitions(root, asm, problems)
    _check_start(root, asm, problems)


def _state_problems(st: AsmState) -> list[tuple[str, str]]:
    out: list[tuple[str, str]] = []
    if st.duration_s > MAX_DURATION_S:
        out.append((f"expected a duration of at most {MAX_DURATION_S:g} s, got "
                    f"{st.duration_s:g}", "duration_s"))
    if not st.actions:
        out.append((f"a {st.type} state needs an action in do, got none", "do"))
        return out
    action = st.actions[0]
    if st.type == RM:
        if st.arm is None:
            out.append(("a motion (RM) state needs the arm that moves", "arm"))
        if action.target is None:
            out.append(("a motion (RM) state's action needs a target", "do"))
    elif st.type in (GM, CMD) and not action.element:
        out.append((f"a {st.type} state's action needs the element it commands", "do"))
    # The executor issues each action by what it does (an optimised app overlaps a command
    # with a motion): every move, in whatever state, needs a target, and a pose an arm.
    for a in st.actions[1:] if st.type == RM else st.actions:
        if a.do != MOVE_TO:
            continue
        if a.target is None:
            out.append(("a move_to action needs a target", "do"))
        elif "pose" in a.target and st.arm is None:
            out.append((f"a move to the pose {a.target['pose']!r} needs the state's arm", "do"))
    return out


def _check_transitions(root: Map, asm: Asm, problems: Problems) -> None:
    ids = {s.id for s in asm.states}
    seq = root.get("transitions")
    items = list(seq) if isinstance(seq, Seq) else []
    for tr, node in zip(asm.transitions, items, strict=False):
        where: Node = _at(node, "to") if isinstance(node, Map) else node
        if tr.dst not in ids:
            problems.add(error_at(where, f"a transition goes to {tr.dst!r}, which is not a "
                                         "learned state: the executor cannot enter it"))


def _check_start(root: Map, asm: Asm, problems: Problems) -> None:
    if asm.states and asm.first is None:
        problems.add(error_at(_at(root, "first"),
                              "the app has states but no first state: its loop cannot start"))
    positive: dict[str, str] = {}
    for lit in sorted(asm.trigger.literals):
        if lit.negated:
            continue
        if positive.setdefault(lit.element, lit.state) != lit.state:
            problems.add(error_at(
                _at(root, "trigger"),
                f"the trigger wants {lit.element} in both {positive[lit.element]!r} and "
                f"{lit.state!r}: it can never hold, so the loop cannot start"))
    for lit in asm.trigger.literals:
        if lit.negated and positive.get(lit.element) == lit.state:
            problems.add(error_at(
                _at(root, "trigger"),
                f"the trigger wants {lit.element} both in and not in {lit.state!r}: it can "
                "never hold, so the loop cannot start"))


def unknown_commands(root: Map, asm: Asm, needs: Mapping[str, tuple[str, str]],
                     kinds: Mapping[str, ElementKind]) -> list[FileError]:
    """Actions naming a command the element's kind does not have (`needs`: element → (kind,
    machine) as the app declares them); kinds not installed are the cell check's to report."""
    nodes = _state_nodes(root)
    out: list[FileError] = []
    for st in asm.states:
        if st.type not in (GM, CMD):
            continue
        for action in st.actions:
            kind_machine = needs.get(action.element or "")
            kind = kinds.get(kind_machine[0]) if kind_machine else None
            if kind is None or kind_machine is None:
                continue
            machines = [m.machine for m in kind.members if m.machine.name == kind_machine[1]]
            if not machines:
                continue
            if machines[0].command(action.do) is None:
                known = ", ".join(sorted(c.name for c in machines[0].commands)) or "none"
                node = nodes.get(st.id, root)
                out.append(error_at(_at(node, "do"),
                                    f"{action.element} has no command {action.do!r} "
                                    f"(its commands: {known})"))
    return out


def command_problems(path: str, app: Any, kinds: Mapping[str, ElementKind]) -> list[FileError]:
    """unknown_commands of a loaded app, located in its file (read again for the positions)."""
    from episodic_cli.store.yamlio import parse_file

    try:
        root: Node = parse_file(path).root
    except FileError:
        root = Map((), 1, 1, path=str(path))
    if not isinstance(root, Map):
        root = Map((), 1, 1, path=str(path))
    needs = {n: (e.kind, e.machine) for n, e in app.elements.items()}
    return unknown_commands(root, app.asm, needs, kinds)
