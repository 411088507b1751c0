"""The executor's behaviour as a statechart: one function, `chart_of`, maps an app's ASM to it.

The chart is what `run/executor.py` does, written as states and transitions an outside engine
can run (store/scxml.py writes it as W3C SCXML, docs/export.md explains the mapping):

- one region per element, its state machine (ESM): an element event `tester.result_positive`
  moves region `esm.tester` to `esm.tester.result_positive`; guards read the regions (`In`);
- one region per part source the ASM picks from, saying whether it has a part to give
  (`cell.part.infeed` / `cell.no_part.infeed`): episodic asks the cell, a chart is told;
- the ASM region: Start → System config (until every region knows its state) → Init (until
  the trigger holds) → the learned states → back to Init when the source ran out (the batch
  is done, as the ASM's fixed transitions say), Idle when the last state is done, or
  Exception.

A learned state is `act` (its action under way) → `check` (a successor's condition holds
already?) → `wait` (for an event that makes one hold). An arm's move is done when the cell
says `cell.reached.<arm>`, a grip when the gripper is open/holding/closed_empty, a command when
its own event comes (the event's `command`), a standstill at once. Every state tolerates the
events the executor tolerates there and goes to Exception on any other, on `cell.refused` and
on `cell.timeout`.

The fixed states (Start, System config, Init, Idle, Exception) are derived here the way the
executor treats them today; when the ASM carries them itself, only this module changes.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from episodic_cli.model.asm import (
    CMD,
    EXCEPTION,
    GM,
    IDLE,
    INIT,
    RM,
    SS,
    START,
    SYSTEM_CONFIG,
    AsmState,
    Condition,
)
from episodic_cli.model.esm import StateMachine
from episodic_cli.model.roles import GRIPPER_DONE, OWN_MOTION, ROBOT_ROLES
from episodic_cli.run.executor_rules import batch_ends, cycle_source, timeout_s
from episodic_cli.store.app_file import App

UNKNOWN = "unknown"  # an element region before the cell reported the element's state
REACHED, REFUSED, TIMEOUT = "cell.reached", "cell.refused", "cell.timeout"
PART, NO_PART = "cell.part", "cell.no_part"
RESERVED = "cell"  # the namespace of the cell's reports; no element may be called so


class ChartError(ValueError):
    """The app cannot be written as a chart (a name the chart needs for itself, say)."""


@dataclass(frozen=True)
class Guard:
    """Chart states that must (not) be active, and the command that caused the event."""

    active: tuple[str, ...] = ()
    inactive: tuple[str, ...] = ()
    command: str | None = None

    def __bool__(self) -> bool:
        return bool(self.active or self.inactive or self.command)


@dataclass(frozen=True)
class Edge:
    """A transition: `event` is SCXML descriptors ("" = eventless); no target = tolerated."""

    event: str
    target: str | None = None
    guard: Guard = field(default_factory=Guard)
    internal: bool = False
    note: str = ""


@dataclass(frozen=True)
class Node:
    """A chart state: its transitions (in priority order) and its child states."""

    id: str
    edges: tuple[Edge, ...] = ()
    children: tuple[Node, ...] = ()
    parallel: bool = False
    data: Mapping[str, Any] | None = None  # what a learned state is, for the datamodel
    note: str = ""


@dataclass(frozen=True)
class Chart:
    """An app as one statechart: its root node and the names the run's events refer to."""

    name: str
    root: Node
    asm_states: tuple[str, ...]  # the ASM region's states: fixed ones and learned ones
    arms: tuple[str, ...]  # the cell says `cell.reached.<arm>` when an arm's move is done
    sources: tuple[tuple[str, str | None], ...]  # (element, slot) the cell reports parts of
    elements: tuple[str, ...]


def esm_id(element: str, state: str) -> str:
    return f"esm.{element}.{state}"


def supply_id(element: str, has_part: bool) -> str:
    return f"supply.{element}.{'part' if has_part else 'no_part'}"


def _timeout(state: AsmState) -> float:
    """How long the executor waits in a state before its protective stop, as written."""
    return round(timeout_s(state), 3)


def chart_of(app: App, machines: Mapping[str, StateMachine]) -> Chart:
    """The app's ASM as a chart; `machines` is every app element's ESM (from its kind)."""
    return _Mapper(app, machines).chart()


class _Mapper:
    def __init__(self, app: App, machines: Mapping[str, StateMachine]) -> None:
        self.app, self.asm = app, app.asm
        missing = sorted(set(app.elements) - set(machines))
        if missing:
            raise ChartError(f"no state machine for {', '.join(missing)}")
        self.machines = {e: machines[e] for e in sorted(app.elements)}
        self.trigger_elements = {lit.element for lit in self.asm.trigger.literals}
        self.seen_anywhere = {ev for st in self.asm.states for ev in st.allowed}
        self.ends = batch_ends(self.asm)
        found: dict[str, str | None] = {}
        for s in self.asm.states:
            src = self._source(s)
            if src is not None:
                found.setdefault(*src)
        self.sources = sorted(found.items())
        self._check_names()

    def _check_names(self) -> None:
        for el in self.machines:
            if el.split(".")[0] == RESERVED:
                raise ChartError(f"element {el!r}: the chart keeps the event names "
                                 f"{RESERVED}.* for the cell's reports")
        for sid in (s.id for s in self.asm.states):
            if sid in (START, SYSTEM_CONFIG, INIT, IDLE, EXCEPTION, "asm", "cell") or "." in sid:
                raise ChartError(f"state {sid!r}: a learned state's id may not be a fixed "
                                 "state's name nor contain a dot")

    # ---- what the executor decides on
    def _source(self, st: AsmState) -> tuple[str, str | None] | None:
        return cycle_source(st, self.ends)

    def _states_of(self, element: str) -> list[str]:
        m = self.machines.get(element)
        return [s.id for s in m.operational_states] if m else []

    def _role(self, element: str) -> str:
        m = self.machines.get(element)
        return m.role if m else "other"

    def _guard(self, literals: Iterable[Any], extra: Guard = Guard()) -> Guard:
        active = [esm_id(lit.element, lit.state) for lit in literals if not lit.negated]
        inactive = [esm_id(lit.element, lit.state) for lit in literals if lit.negated]
        return Guard(tuple(sorted(active)) + extra.active,
                     tuple(sorted(inactive)) + extra.inactive, extra.command)

    def _into(self, target: str, cond: Condition, event: str, note: str) -> list[Edge]:
        """Transitions into `target` when `cond` holds; into a cycle start only while its
        source has a part (else back to Init, as the ASM's fixed transitions say: the batch
        is done, the next waits for the trigger)."""
        st = self.by_id.get(target)
        src = self._source(st) if st else None
        if src is None:
            return [Edge(event, target, self._guard(cond.literals), note=note)]
        part, none = supply_id(src[0], True), supply_id(src[0], False)
        return [
            Edge(event, target, self._guard(cond.literals, Guard((part,))), note=note),
            Edge(event, INIT, self._guard(cond.literals, Guard((none,))),
                 note=f"{src[0]} has no part left: the batch is done"),
        ]

    def _triggers(self, cond: Condition) -> list[tuple[str, str, list[Any]]]:
        """The element events after which `cond` may newly hold: (element, state, the
        literals on other elements, which the guard checks)."""
        out = []
        for el in sorted({lit.element for lit in cond.literals}):
            own = [lit for lit in cond.literals if lit.element == el]
            others = [lit for lit in cond.literals if lit.element != el]
            for state in self._states_of(el):
                if all(lit.holds({el: state}) for lit in own):
                    out.append((el, state, others))
        return out

    # ---- the chart
    def chart(self) -> Chart:
        self.by_id = {s.id: s for s in self.asm.states}
        regions = [self._asm_region()]
        regions += [self._esm_region(el) for el in self.machines]
        regions += [self._supply_region(el) for el, _ in self.sources]
        learned = tuple(s.id for s in self.asm.states)
        arms = sorted({s.arm for s in self.asm.states if s.type == RM and s.arm})
        return Chart(
            name=self.app.name,
            root=Node("cell", parallel=True, children=tuple(regions)),
            asm_states=(START, SYSTEM_CONFIG, INIT, *learned, IDLE, EXCEPTION),
            arms=tuple(arms),
            sources=tuple(self.sources),
            elements=tuple(self.machines),
        )

    def _asm_region(self) -> Node:
        asm = self.asm
        unknown = tuple(esm_id(e, UNKNOWN) for e in self.machines)
        unknown += tuple(f"supply.{el}.{UNKNOWN}" for el, _ in self.sources)
        init_edges = (self._into(asm.first, asm.trigger, "", "the trigger holds: start")
                      if asm.first else [])
        fixed_wait = Edge("*", note="ignored here")
        children = [
            Node(START, (Edge("", SYSTEM_CONFIG),), note="the chart starts"),
            Node(SYSTEM_CONFIG, (Edge("", INIT, Guard(inactive=unknown),
                                      note="every element's state is known"), fixed_wait),
                 note="the cell reports every element's state and every source's parts"),
            Node(INIT, (*init_edges, fixed_wait), note="waits for the trigger: "
                 + asm.trigger.text()),
            *(self._learned(s) for s in asm.states),
            Node(IDLE, (fixed_wait,), note="the batch is done"),
            Node(EXCEPTION, (fixed_wait,), note="protective stop: the operator answers"),
        ]
        return Node("asm", children=tuple(children))

    def _learned(self, st: AsmState) -> Node:
        sid = st.id
        succ = self.asm.successors(sid)
        check: list[Edge] = []
        wait: list[Edge] = []
        for t in succ:
            check += self._into(t.dst, t.condition, "", f"to {t.dst}: {t.condition.text()}")
            for el, state, others in self._triggers(t.condition):
                cond = Condition.of(others)
                wait += self._into(t.dst, cond, f"{el}.{state}", f"to {t.dst}")
        if not succ:
            check.append(Edge("", IDLE, note="the last state: the run is done"))
        check.append(Edge("", f"{sid}.wait"))
        parts = [Node(f"{sid}.check", tuple(check)), Node(f"{sid}.wait", tuple(wait))]
        done = self._done(st)
        if done is not None:
            parts.insert(0, Node(f"{sid}.act", (done,), note="the action is under way"))
        return Node(sid, self._tolerated(st) + self._to_exception(st), tuple(parts),
                    data=state_data(st), note=f"{st.type} {st.label}")

    def _done(self, st: AsmState) -> Edge | None:
        """The event that ends a state's action (executor._finished); None for a standstill."""
        check = f"{st.id}.check"
        if st.type == RM:
            return Edge(f"{REACHED}.{st.arm}", check, note="the arm reached its target")
        if st.type == GM:
            el = st.actions[0].element or ""
            ends = [s for s in self._states_of(el) if s in GRIPPER_DONE]
            return Edge(" ".join(f"{el}.{s}" for s in ends), check, note="the grip is done")
        if st.type == CMD:
            a = st.actions[0]
            return Edge(a.element or "", check, Guard(command=a.do),
                        note=f"{a.element} answered {a.do}")
        assert st.type == SS
        return None

    def _tolerated(self, st: AsmState) -> tuple[Edge, ...]:
        """The events the executor lets pass in this state (executor.on_event)."""
        events = set(self.app.allowed_in(st.id))
        for t in self.asm.successors(st.id):
            events |= {(lit.element, lit.state) for lit in t.condition.literals
                       if not lit.negated}
        for el in self.machines:
            if self._role(el) in ROBOT_ROLES:
                events |= {(el, s) for s in self._states_of(el) if s in OWN_MOTION}
        whole: set[str] = set()
        for el in self.trigger_elements:
            if any(e == el for e, _ in st.allowed):
                whole.add(el)  # the source changes on its own clock
            else:
                events |= {ev for ev in self.seen_anywhere if ev[0] == el}
        names = sorted(whole) + sorted(f"{e}.{s}" for e, s in events if e not in whole)
        edges = [Edge(" ".join([REACHED, PART, NO_PART]), note="the cell's reports")]
        if st.type == CMD:
            a = st.actions[0]
            edges.append(Edge(a.element or "", guard=Guard(command=a.do),
                              note=f"caused by {a.do}"))
        edges.append(Edge(" ".join(names), note="seen here when taught"))
        return tuple(edges)

    def _to_exception(self, st: AsmState) -> tuple[Edge, ...]:
        return (
            Edge(REFUSED, EXCEPTION, note="the cell refused the command"),
            Edge(TIMEOUT, EXCEPTION, note=f"nothing expected within {_timeout(st):g} s"),
            Edge("*", EXCEPTION, note="anything else is unexpected: protective stop"),
        )

    def _esm_region(self, element: str) -> Node:
        states = [UNKNOWN, *self._states_of(element)]
        children = tuple(Node(esm_id(element, s)) for s in states)
        edges = tuple(Edge(f"{element}.{s}", esm_id(element, s), internal=True)
                      for s in states[1:])
        m = self.machines[element]
        return Node(f"esm.{element}", edges, children,
                    note=f"{element}: {m.name} ({m.role})")

    def _supply_region(self, element: str) -> Node:
        states = (f"supply.{element}.{UNKNOWN}", supply_id(element, True),
                  supply_id(element, False))
        edges = (Edge(f"{PART}.{element}", states[1], internal=True),
                 Edge(f"{NO_PART}.{element}", states[2], internal=True))
        return Node(f"supply.{element}", edges, tuple(Node(s) for s in states),
                    note=f"whether {element} has a part to give")


def state_data(st: AsmState) -> dict[str, Any]:
    """What a learned state is and where it was learned, as plain data (the datamodel)."""
    actions = []
    for a in st.actions:
        act: dict[str, Any] = {"do": a.do}
        if a.element:
            act["element"] = a.element
        if a.target:  # sorted: the same app gives the same document, however it was read
            act["target"] = dict(sorted(a.target.items()))
        if a.args:
            act["args"] = dict(sorted(a.args.items()))
        if a.via:
            act["via"] = [list(v) for v in a.via]
        actions.append(act)
    data: dict[str, Any] = {"type": st.type, "label": st.label, "actions": actions,
                            "duration_s": st.duration_s, "timeout_s": _timeout(st)}
    if st.arm:
        data["arm"] = st.arm
    data["learned_from"] = [{"episode": p.episode, "t": [p.t_start, p.t_end]}
                            for p in st.provenance]
    return data


def machines_for(app: App, kinds: Mapping[str, Any]) -> dict[str, StateMachine]:
    """Each app element's ESM from the installed kinds; a ChartError names what is missing."""
    out: dict[str, StateMachine] = {}
    missing = []
    for name, need in sorted(app.elements.items()):
        kind = kinds.get(need.kind)
        member = next((m for m in kind.members if m.machine.name == need.machine), None) \
            if kind else None
        if member is None:
            missing.append(f"{name} ({need.kind}/{need.machine})")
        else:
            out[name] = member.machine
    if missing:
        raise ChartError(f"{app.name}: no installed plugin has the element kinds of "
                         f"{', '.join(missing)}; `episodic plugins list` shows what is there")
    return out


__all__ = ["Chart", "ChartError", "Edge", "Guard", "Node", "chart_of", "machines_for",
           "state_data"]
