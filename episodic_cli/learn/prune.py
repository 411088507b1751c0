"""Task state pruning: merge duplicate steps into loops and branches, keeping determinism.

Two steps are duplicates when type, arm and action match and the condition that led into the
later one also led into the earlier one (paper: type, condition, commands). Merging folds the
successors that are themselves duplicates; a merge after which some step would have two
successors whose conditions can both hold is undone (docs/learning.md, "Prune"). For a
learned fix, such a clash is instead resolved by the smallest guard that tells the new branch
from the old one.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from episodic_cli.learn.chain import Step
from episodic_cli.model.asm import Condition, Literal

Edge = tuple[Condition, int]


@dataclass
class Chain:
    """One episode's steps, in order, and what it is (a demonstration or a fix)."""

    steps: list[Step]
    fix: dict[str, str] | None = None
    first_index: int = 0


@dataclass
class Graph:
    """The steps of every chain, and the edges, merges and fix chains the pruning works on."""

    steps: list[Step] = field(default_factory=list)
    chain_of: list[int] = field(default_factory=list)  # chain number of each step
    fix_chain: set[int] = field(default_factory=set)
    parent: list[int] = field(default_factory=list)
    edges: dict[int, list[Edge]] = field(default_factory=dict)
    incoming: dict[int, set[Condition]] = field(default_factory=dict)
    preds: list[list[int]] = field(default_factory=list)  # predecessors in the chains
    ident: list[tuple[str, str | None, str]] = field(default_factory=list)  # identity of each
    group: dict[int, list[int]] = field(default_factory=dict)  # root → its merged steps
    fix_element: dict[int, str] = field(default_factory=dict)  # chain → the exception's element
    _log: list[tuple] = field(default_factory=list)

    def find(self, i: int) -> int:
        p = self.parent
        while p[i] != i:
            i = p[i]
        return i

    def members(self, root: int) -> list[int]:
        return self.group[root]

    def predecessors(self, root: int) -> set[int]:
        return {self.find(p) for m in self.group[root] for p in self.preds[m]}

    def successors(self, root: int) -> list[Edge]:
        seen: dict[tuple[Condition, int], None] = {}
        for cond, d in self.edges.get(root, ()):
            seen.setdefault((cond, self.find(d)), None)
        return list(seen)

    # --- an undo log makes a refused merge cheap to take back
    def _set_parent(self, b: int, a: int) -> None:
        self._log.append(("p", b, self.parent[b]))
        self.parent[b] = a
        self._log.append(("g", a, self.group[a]))
        self.group[a] = self.group[a] + self.group[b]

    def _set_edges(self, r: int, edges: list[Edge]) -> None:
        self._log.append(("e", r, self.edges.get(r, [])))
        self.edges[r] = edges

    def _set_incoming(self, r: int, inc: set[Condition]) -> None:
        self._log.append(("i", r, self.incoming.get(r, set())))
        self.incoming[r] = inc

    def _undo(self, mark: int) -> None:
        while len(self._log) > mark:
            kind, k, old = self._log.pop()
            if kind == "p":
                self.parent[k] = old
            elif kind == "g":
                self.group[k] = old
            elif kind == "e":
                self.edges[k] = old
            else:
                self.incoming[k] = old


def build_graph(chains: Sequence[Chain]) -> Graph:
    g = Graph()
    for ci, ch in enumerate(chains):
        ch.first_index = len(g.steps)
        if ch.fix is not None:
            g.fix_chain.add(ci)
            if ch.fix.get("element"):
                g.fix_element[ci] = ch.fix["element"]
        for k, st in enumerate(ch.steps):
            i = len(g.steps)
            g.steps.append(st)
            g.ident.append(identity(st))
            g.chain_of.append(ci)
            g.parent.append(i)
            g.group[i] = [i]
            g.edges[i] = []
            g.incoming[i] = {st.condition}
            g.preds.append([i - 1] if k > 0 else [])
            if k > 0:
                g.edges[i - 1].append((st.condition, i))
    return g


def identity(st: Step) -> tuple[str, str | None, str]:
    return (st.type, st.arm, st.action.key())


def prune(g: Graph, chains: Sequence[Chain]) -> None:
    """Merge every later duplicate into the earliest step it can join, chain by chain."""
    reps: dict[tuple[str, str | None, str], list[int]] = {}
    fix_starts = {ch.first_index: ch for ch in chains if ch.fix is not None and ch.steps}
    for j, st in enumerate(g.steps):
        if j in fix_starts:
            _splice_fix(g, fix_starts[j], j)
        if g.find(j) != j:
            continue  # already folded in by an earlier merge
        key = g.ident[j]
        for i in reps.get(key, []):
            ri = g.find(i)
            if ri == j or st.condition not in g.incoming[ri]:
                continue
            if try_merge(g, ri, j):
                break
        else:
            reps.setdefault(key, []).append(j)


def _splice_fix(g: Graph, ch: Chain, j: int) -> None:
    """A fix starts where the run stopped: it continues the interrupted step, or branches off
    it on the event that stopped the run."""
    assert ch.fix is not None
    x = _fix_origin(g, ch, j)
    if x is None:
        return
    if ch.fix.get("kind") == "command":
        # The step was refused (no free slot): it can never run in that situation, so the
        # fix branches off the step before it, where the cell already shows why.
        before = sorted(g.predecessors(x))
        if len(before) != 1:
            return  # no single step before: the fix stays unattached (learn says so)
        x = before[0]
    if g.ident[x] == g.ident[j] and try_merge(g, x, j):
        return
    g._set_edges(x, g.edges.get(x, []) + [(g.steps[j].condition, j)])
    if not _deterministic(g, x) and not _guard(g, x):
        g.edges[x] = [e for e in g.edges[x] if e[1] != j]


def _fix_origin(g: Graph, ch: Chain, j: int) -> int | None:
    """The step (root) the run stopped in, for a fix whose first step is `j`."""
    sid = (ch.fix or {}).get("asm_state", "")
    if not sid.startswith("s") or not sid[1:].isdigit() or int(sid[1:]) - 1 >= j:
        return None
    return g.find(int(sid[1:]) - 1)


def attached(g: Graph, ch: Chain) -> bool:
    """Whether a fix's first step can be reached from the rest of the ASM."""
    j = g.find(ch.first_index)
    return any(g.find(d) == j for r, edges in g.edges.items() if g.find(r) != j
               for _c, d in edges)


def link_ends(g: Graph, chains: Sequence[Chain]) -> None:
    """The end of a demonstration links to the step whose condition it matches; a fix that
    ends where no step matches (hand actions alone: the tray swapped) goes back to the step
    it interrupted, which is done again (its motion was held by the stop)."""
    for ch in chains:
        if not ch.steps:
            continue
        last = ch.first_index + len(ch.steps) - 1
        r = g.find(last)
        if g.successors(r):
            continue
        _link_end(g, r, last)
        if ch.fix is not None and not g.successors(r) and ch.fix.get("kind") != "command":
            x = _fix_origin(g, ch, ch.first_index)
            if x is not None and x != r:
                g._set_edges(r, g.edges[r] + [(Condition(), x)])


def _link_end(g: Graph, r: int, last: int) -> None:
    outcome = g.steps[last].outcome
    for x in sorted({g.find(i) for i in range(len(g.steps))}):
        if outcome in g.incoming[x] and any(
            p != r and g.ident[p] == g.ident[r]
            for p in g.predecessors(x)
        ):
            g._set_edges(r, g.edges[r] + [(outcome, x)])
            if _deterministic(g, r):
                break
            g.edges[r] = g.edges[r][:-1]


def try_merge(g: Graph, i: int, j: int) -> bool:
    mark = len(g._log)
    work = [(i, j)]
    touched: list[int] = []
    while work:
        a, b = work.pop()
        a, b = g.find(a), g.find(b)
        if a == b:
            continue
        if g.ident[a] != g.ident[b]:
            g._undo(mark)
            return False
        if b < a:
            a, b = b, a
        g._set_parent(b, a)
        # one edge per (condition, step): a loop taken a hundred times is still one edge
        merged = dict.fromkeys((c, g.find(d)) for c, d in g.edges.get(a, []) + g.edges.get(b, []))
        g._set_edges(a, list(merged))
        g._set_incoming(a, g.incoming[a] | g.incoming[b])
        touched.append(a)
        by_cond: dict[Condition, int] = {}
        for cond, d in g.edges[a]:
            d = g.find(d)
            other = by_cond.get(cond)
            if other is not None and other != d:
                # duplicates fold; different steps on one condition are a clash, which only a
                # learned fix's guard can settle (checked below)
                if g.ident[other] == g.ident[d]:
                    work.append((other, d))
            else:
                by_cond[cond] = d
    roots = {g.find(t) for t in touched}
    # predecessors of merged steps now point at the root: their choices can clash too
    for r in list(roots):
        roots |= g.predecessors(r)
    for r in sorted(roots):
        if not _deterministic(g, r) and not _guard(g, r):
            g._undo(mark)
            return False
    if not replays(g, roots):
        g._undo(mark)
        return False
    return True


def replays(g: Graph, roots: Iterable[int]) -> bool:
    """Whether every demonstrated step out of `roots` still leads where the tutor went:
    from the merged step, on the cell as the recording shows it when the tutor made the next
    step, the ASM takes that step (DESIGN: a merge that loses a branch the demonstrations
    took, on whatever decides it, is refused; determinism alone does not see that)."""
    for r in roots:
        for m in g.members(r):
            if not _leads_on(g, r, m):
                return False
    return True


def _leads_on(g: Graph, r: int, m: int) -> bool:
    nxt = m + 1
    if nxt >= len(g.steps) or g.chain_of[nxt] != g.chain_of[m]:
        return True  # the end of its episode: link_ends decides what follows
    vector = dict(g.steps[nxt].vector)
    want = g.find(nxt)
    return any(g.find(d) == want for c, d in g.edges.get(r, ()) if c.holds(vector))


def unreplayed(g: Graph) -> list[int]:
    """Steps after which the learned ASM does not take the step the tutor took next."""
    return [m for m in range(len(g.steps)) if not _leads_on(g, g.find(m), m)]


def _clashes(g: Graph, r: int) -> list[tuple[Edge, Edge]]:
    outs = g.successors(r)
    return [
        (a, b)
        for k, a in enumerate(outs)
        for b in outs[k + 1 :]
        if a[1] != b[1] and a[0].compatible(b[0])
    ]


def _deterministic(g: Graph, r: int) -> bool:
    return not _clashes(g, r)


def _is_fix(g: Graph, node: int) -> bool:
    return all(g.chain_of[m] in g.fix_chain for m in g.members(node))


def _guard(g: Graph, r: int) -> bool:
    """A learned fix that branches off an existing step gets the smallest telling guard."""
    for (_ca, da), (_cb, db) in _clashes(g, r):
        new, old = (db, da) if _is_fix(g, db) else (da, db)
        if not _is_fix(g, new) or _is_fix(g, old):
            return False
        lit = _telling_literal(g, new, old)
        if lit is None:
            return False
        edges = []
        for cond, d in g.edges[r]:
            fd = g.find(d)
            if fd == new:
                cond = cond.and_([lit])
            elif fd == old:
                cond = cond.and_([Literal(lit.element, lit.state, True)])
            edges.append((cond, d))
        g._set_edges(r, edges)
    return _deterministic(g, r)


def _telling_literal(g: Graph, new: int, old: int) -> Literal | None:
    new_vecs = [dict(g.steps[m].vector) for m in g.members(new)]
    old_vecs = [dict(g.steps[m].vector) for m in g.members(old)]
    elements = sorted({e for v in new_vecs for e in v})
    prefer = sorted(elements, key=lambda e: (0 if e == _exception_element(g, new) else 1, e))
    for el in prefer:
        values = {v.get(el) for v in new_vecs}
        if len(values) != 1:
            continue
        (value,) = values
        if value is None or any(v.get(el) == value for v in old_vecs):
            continue
        return Literal(el, value)
    return None


def _exception_element(g: Graph, node: int) -> str | None:
    for m in g.members(node):
        el = g.fix_element.get(g.chain_of[m])
        if el:
            return el
    return None
