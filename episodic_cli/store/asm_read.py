"""Reading the ASM part of an app file from its YAML nodes, with full validation.

Every problem is collected with its position (yamlio's Problems), and every element name the ASM
mentions is remembered, so that the app file can check them against the elements it declares.
"""

from __future__ import annotations

from typing import Any

from episodic_cli.model.asm import (
    FIXED_STATES,
    STATE_TYPES,
    Action,
    Asm,
    AsmState,
    Condition,
    Literal,
    Provenance,
    StateType,
    Transition,
    Via,
)
from episodic_cli.store.yamlio import (
    Map,
    Node,
    Problems,
    Scalar,
    Seq,
    as_enum,
    as_number,
    as_point,
    as_str,
    check_keys,
    error_at,
    expect_map,
    expect_seq,
    node_of,
)

# (element name, where it is mentioned): checked against the app's `elements` by the caller.
Refs = list[tuple[str, Node]]

_STATE_REQUIRED = ("id", "type", "do")
_STATE_OPTIONAL = ("arm", "label", "allowed", "duration_s", "learned_from")
_TR = "a transition"
# A target is one of three shapes, told apart by its first key: (required keys, optional keys).
_TARGET_SHAPES = (
    (("element",), ("slot", "interaction")),  # semantic: resolved by the element at run time
    (("pose",), ()),  # a named pose of the arm, e.g. home
    (("point",), ("near",)),  # a point [x, y] in mm; with near, an offset from that element
)


def asm_of(data: Any, where: str) -> Asm:
    """An ASM sent as plain data (app_write.asm_data's shape), with the same checks as in an
    app file; raises FileErrors naming `where`."""
    problems, refs = Problems(), []
    root = problems.attempt(expect_map, node_of(data, where), "an ASM")
    if root is None:
        problems.raise_if_any()
    assert root is not None
    asm = read_asm(root, problems, refs)
    if not problems:  # as an app file is: what the executor could not follow is refused
        from episodic_cli.store.app_check import check_asm

        check_asm(root, asm, problems)
    problems.raise_if_any()
    return asm


def read_asm(root: Map, problems: Problems, refs: Refs) -> Asm:
    """Build the ASM from an app file's root; problems are recorded, never raised."""
    trigger = _condition(root.get("trigger"), "the trigger", problems, refs)
    states, ids = _states(root.get("states"), problems, refs)
    first_node = root.get("first")
    first = None if first_node is None else problems.attempt(_first, first_node, ids)
    transitions = _transitions(root.get("transitions"), ids, problems, refs)
    return Asm(tuple(states), tuple(transitions), trigger, first)


def optional_str(node: Node) -> str | None:
    """A string, or None for `null`."""
    if isinstance(node, Scalar) and node.value is None:
        return None
    return as_str(node)


def name_pair(node: Node, what: str, refs: Refs) -> tuple[str, str]:
    """An [element, state] pair of strings; the element is remembered as a reference."""
    seq = expect_seq(node, what)
    if len(seq) != 2:
        raise error_at(node, f"expected [element, state] for {what}, got {len(seq)} items")
    element, state = as_str(seq.items[0]), as_str(seq.items[1])
    refs.append((element, seq.items[0]))
    return element, state


def pair_set(node: Node, what: str, refs: Refs) -> frozenset[tuple[str, str]]:
    """A list of [element, state] pairs as a set."""
    return frozenset(name_pair(item, what, refs) for item in expect_seq(node, what))


def _condition(node: Node | None, what: str, problems: Problems, refs: Refs) -> Condition:
    if node is None:
        return Condition()
    seq = problems.attempt(expect_seq, node, what)
    literals = [problems.attempt(_literal, item, refs) for item in seq or ()]
    return Condition(frozenset(lit for lit in literals if lit is not None))


def _literal(node: Node, refs: Refs) -> Literal:
    text = as_str(node)
    try:
        lit = Literal.parse(text)
    except ValueError:
        lit = None
    if lit is None or not lit.element or not lit.state:
        raise error_at(node, f"expected 'element=state' or 'element!=state', got {text!r}")
    refs.append((lit.element, node))
    return lit


def _first(node: Node, ids: set[str]) -> str | None:
    first = optional_str(node)
    if first is not None and first not in ids:
        raise error_at(node, f"first names no state: {first!r}{_known(ids)}")
    return first


def _known(ids: set[str]) -> str:
    return f" (states: {', '.join(sorted(ids, key=_natural))})" if ids else " (there are none)"


def _natural(sid: str) -> tuple[str, int]:
    # s2 before s10, as a person counts.
    head = sid.rstrip("0123456789")
    tail = sid[len(head) :]
    return head, int(tail) if tail else -1


def _states(node: Node | None, problems: Problems, refs: Refs) -> tuple[list[AsmState], set[str]]:
    """The valid states, and the id of every state written (valid or not)."""
    if node is None:
        return [], set()
    seq = problems.attempt(expect_seq, node, "states")
    out: list[AsmState] = []
    seen: dict[str, Node] = {}
    for item in seq or ():
        id_node = item.get("id") if isinstance(item, Map) else None
        sid = id_node.value if isinstance(id_node, Scalar) else None
        if id_node is not None and isinstance(sid, str) and sid in seen:
            first = seen[sid]
            where = f"line {first.line}, column {first.col}"
            problems.add(error_at(id_node, f"state id {sid!r} is already used at {where}"))
            continue
        if id_node is not None and isinstance(sid, str) and sid.strip() and sid not in FIXED_STATES:
            # Known even if the state has other problems: the transitions to it are not wrong.
            seen[sid] = id_node
        state = _state(item, problems, refs)
        if state is not None:
            out.append(state)
    return out, set(seen)


def passes(problems: Problems, check: Any, *args: Any) -> bool:
    """Run a check that returns nothing; record its errors and tell whether it found none."""
    before = len(problems.errors)
    problems.attempt(check, *args)
    return len(problems.errors) == before


def need(m: Map, key: str) -> Node:
    """The value of a key that check_keys has already required."""
    node = m.get(key)
    assert node is not None, key
    return node


def _state(node: Node, problems: Problems, refs: Refs) -> AsmState | None:
    m = problems.attempt(expect_map, node, "a state")
    keys_ok = m is not None and passes(
        problems, check_keys, m, _STATE_REQUIRED, _STATE_OPTIONAL, "a state"
    )
    if m is None or not keys_ok:
        return None
    return _state_fields(m, problems, refs)


def _state_fields(m: Map, problems: Problems, refs: Refs) -> AsmState | None:
    before = len(problems.errors)

    def get(key: str, convert: Any, default: Any, *args: Any) -> Any:
        node = m.get(key)
        if node is None:
            return default
        value = problems.attempt(convert, node, *args)
        return default if value is None else value

    sid = get("id", _state_id, "")
    typ = get("type", as_enum, "", STATE_TYPES)
    arm = get("arm", optional_str, None)
    if arm is not None:
        refs.append((arm, need(m, "arm")))
    label = get("label", as_str, "")
    actions = get("do", _actions, (), problems, refs)
    allowed = get("allowed", pair_set, frozenset(), "an allowed event", refs)
    duration = get("duration_s", _non_negative, 0.0)
    provenance = get("learned_from", _provenance, ())
    if len(problems.errors) > before:
        return None
    return AsmState(sid, StateType(typ), arm, actions, allowed, provenance, duration, label)


def _state_id(node: Node) -> str:
    sid = as_str(node)
    if not sid.strip():
        raise error_at(node, "a state id must not be empty")
    if sid in FIXED_STATES:
        raise error_at(node, f"{sid!r} is a fixed state of every ASM: pick another id")
    return sid


def _non_negative(node: Node) -> float:
    value = as_number(node)
    if value < 0:
        raise error_at(node, f"expected a duration of 0 s or more, got {value:g}")
    return value


def _actions(node: Node, problems: Problems, refs: Refs) -> tuple[Action, ...]:
    seq = expect_seq(node, "do (the state's actions)")
    actions = [problems.attempt(_action, item, refs) for item in seq]
    return tuple(a for a in actions if a is not None)


def _action(node: Node, refs: Refs) -> Action:
    m = expect_map(node, "an action")
    check_keys(m, ("do",), ("element", "target", "args", "via"), "an action")
    do = as_str(need(m, "do"))
    if not do:
        raise error_at(need(m, "do"), "an action's do must not be empty")
    el_node = m.get("element")
    element = None if el_node is None else optional_str(el_node)
    if el_node is not None and element is not None:
        refs.append((element, el_node))
    target_node, args_node, via_node = m.get("target"), m.get("args"), m.get("via")
    target = None if target_node is None else _target(target_node, refs)
    args = None if args_node is None else _args(args_node)
    via = () if via_node is None else tuple(_via_point(p) for p in expect_seq(via_node, "via"))
    return Action(do, element, target, args, via)


def _via_point(node: Node) -> Via:
    """`[x, y]` in the cell, `[dx, dy, element]`: an offset from an element's point, or
    `[element, slot]`: through that element's fixed target."""
    seq = expect_seq(node, "a via point")
    items = list(seq)
    if len(items) == 2 and all(isinstance(i, Scalar) and isinstance(i.value, str)
                               for i in items):
        return (as_str(items[0]), as_str(items[1]))
    if len(seq) == 3:
        items = list(seq)
        x, y = as_point(Seq(tuple(items[:2]), seq.line, seq.col, path=seq.path))
        return (x, y, as_str(items[2]))
    return as_point(node)


def _is_null(node: Node) -> bool:
    return isinstance(node, Scalar) and node.value is None


def _target(node: Node, refs: Refs) -> dict[str, Any] | None:
    if _is_null(node):
        return None
    m = expect_map(node, "a target")
    for required, optional in _TARGET_SHAPES:
        if m.get(required[0]) is not None:
            check_keys(m, required, optional, f"a target with {required[0]!r}")
            break
    else:
        raise error_at(m, "a target needs 'element', 'pose' or 'point'")
    if "point" in required:
        point: dict[str, Any] = {"point": list(as_point(need(m, "point")))}
        if m.get("near") is not None:
            point["near"] = as_str(need(m, "near"))
            refs.append((point["near"], need(m, "near")))
        return point
    out = {str(k.value): as_str(v) for k, v in m.entries}
    if "element" in out:
        refs.append((out["element"], need(m, "element")))
    return out


def _args(node: Node) -> dict[str, Any] | None:
    if _is_null(node):
        return None
    m = expect_map(node, "args")
    for key, _ in m.entries:
        as_str(key)
    return m.to_python()


def _provenance(node: Node) -> tuple[Provenance, ...]:
    out = []
    for item in expect_seq(node, "learned_from"):
        m = expect_map(item, "a learned_from entry")
        check_keys(m, ("episode", "t"), (), "a learned_from entry")
        t_node = need(m, "t")
        start, end = _span(t_node)
        if end < start:
            raise error_at(t_node, f"the time span ends before it starts: [{start:g}, {end:g}]")
        out.append(Provenance(as_str(need(m, "episode")), start, end))
    return tuple(out)


def _span(node: Node) -> tuple[float, float]:
    """[start, end] seconds."""
    seq = expect_seq(node, "a time span [start, end]")
    if len(seq) != 2:
        raise error_at(node, f"expected a time span [start, end], got {len(seq)} items")
    return as_number(seq.items[0]), as_number(seq.items[1])


def _transitions(
    node: Node | None, ids: set[str], problems: Problems, refs: Refs
) -> list[Transition]:
    if node is None:
        return []
    seq = problems.attempt(expect_seq, node, "transitions")
    out = []
    for item in seq or ():
        m = problems.attempt(expect_map, item, "a transition")
        if m is None or not passes(problems, check_keys, m, ("from", "to"), ("when",), _TR):
            continue
        src = problems.attempt(_endpoint, need(m, "from"), ids)
        dst = problems.attempt(_endpoint, need(m, "to"), ids)
        cond = _condition(m.get("when"), "when", problems, refs)
        if src is not None and dst is not None:
            out.append(Transition(src, dst, cond))
    return out


def _endpoint(node: Node, ids: set[str]) -> str:
    sid = as_str(node)
    if sid not in ids and sid not in FIXED_STATES:
        raise error_at(node, f"the transition names no state: {sid!r}{_known(ids)}")
    return sid
