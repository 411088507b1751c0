"""Reading an app file's fixed states (format 2): Start, Init, Idle, Exception and their
transitions, as `Asm.frame()` has them.

They follow from the learned states alone (`Asm.frame()`): the file shows them for whoever
reads, reviews or exports the app, and reading checks their form (keys, events, the states
they name). What they say is taken from the learned states again, so an ASM edited by hand
(and learned again with `episodic learn`) needs no edit here. A format 1 file has none
written: its frame is the same one, implied.
"""

from __future__ import annotations

from episodic_cli.model.asm import (
    APP_FIXED_STATES,
    ON_TEXT,
    Asm,
    Condition,
    FixedTransition,
    Literal,
)
from episodic_cli.store.yamlio import (
    Map,
    Node,
    Problems,
    as_enum,
    as_int,
    as_str,
    check_keys,
    error_at,
    expect_map,
    expect_seq,
)

KEYS = ("fixed_states", "fixed")


def format_of(root: Map, problems: Problems) -> int | None:
    node = root.get("format")
    return None if node is None else problems.attempt(as_int, node)


def check_frame(root: Map, asm: Asm, problems: Problems, version: int | None) -> None:
    """Check the fixed part of an app file of `version` against the learned `asm`."""
    nodes = {k: root.get(k) for k in KEYS}
    if version is not None and version < 2:
        for key, node in nodes.items():
            if node is not None:
                problems.add(error_at(node, f"{key!r} is a key of app format 2; this file "
                                      f"says format {version}"))
        return
    if any(n is None for n in nodes.values()) or problems.errors:
        return  # missing: check_keys says so; a broken learned part: its errors say enough
    states_node, fixed_node = nodes["fixed_states"], nodes["fixed"]
    assert states_node is not None and fixed_node is not None
    seq = problems.attempt(expect_seq, states_node, "fixed_states")
    if seq is not None:
        names = [problems.attempt(as_str, item) for item in seq.items]
        if tuple(names) != APP_FIXED_STATES:
            problems.add(error_at(states_node, "expected fixed_states: "
                                  f"[{', '.join(APP_FIXED_STATES)}]"))
    items = problems.attempt(expect_seq, fixed_node, "fixed")
    known = {st.id for st in asm.states} | set(APP_FIXED_STATES)
    for item in items.items if items is not None else ():
        got = problems.attempt(_fixed, item)
        if got is None:
            continue
        for name in (got.src, got.dst):
            if name not in known:
                problems.add(error_at(item, f"the fixed transition names no state: {name!r}"))
                break


def _fixed(node: Node) -> FixedTransition:
    m = expect_map(node, "a fixed transition")
    check_keys(m, ("from", "to", "event"), ("when",), "a fixed transition")
    src, dst = as_str(_need(m, "from")), as_str(_need(m, "to"))
    on = as_enum(_need(m, "event"), tuple(ON_TEXT))
    when = m.get("when")
    lits = frozenset(Literal.parse(as_str(x)) for x in expect_seq(when, "when").items) \
        if when is not None else frozenset()
    return FixedTransition(src, dst, on, Condition(lits))


def _need(m: Map, key: str) -> Node:
    node = m.get(key)
    assert node is not None  # check_keys raised on a missing key
    return node


def _text(t: FixedTransition) -> str:
    when = f", when: [{', '.join(t.condition.to_list())}]" if t.condition.literals else ""
    return f"{{from: {t.src}, to: {t.dst}, event: {t.on}{when}}}"

