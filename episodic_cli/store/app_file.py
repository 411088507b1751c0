"""App files (`apps_library/<app>/app.yaml`, format 2; format 1 is read too): the App value,
writing and reading. docs/app-file.md describes the format.

Writing is byte-stable (same App, same bytes), so relearning from the same episodes reproduces
the file exactly and a diff shows only what was learned. Reading is strict: every problem is
reported at once as file:line:col, and an app from a newer episodic says so instead of guessing.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace
from os import PathLike
from types import MappingProxyType
from typing import Any

from episodic_cli.model.asm import Asm
from episodic_cli.store.app_check import check_asm
from episodic_cli.store.app_write import FORMAT, app_to_yaml
from episodic_cli.store.asm_read import Refs, need, pair_set, passes, read_asm
from episodic_cli.store.frame_read import KEYS as FRAME_KEYS
from episodic_cli.store.frame_read import check_frame, format_of
from episodic_cli.store.yamlio import (
    FileError,
    FileErrors,
    Node,
    Parsed,
    Problems,
    as_str,
    check_format,
    check_keys,
    error_at,
    expect_map,
    expect_seq,
    parse_file,
    parse_text,
)

__all__ = [
    "APP_NAME",
    "FORMAT",
    "MAX_APP_NAME",
    "App",
    "ElementNeed",
    "Fit",
    "app_to_yaml",
    "load_app",
    "load_app_text",
]

MAX_APP_NAME = 100  # an app's folder name: far below any file system's 255 bytes
APP_NAME = re.compile(rf"[a-z][a-z0-9_-]{{0,{MAX_APP_NAME - 1}}}")
_EPISODE = re.compile(r"episodes/[A-Za-z0-9][A-Za-z0-9_.-]*\.jsonl")
_REQUIRED = ("format", "name", "cell", "cell_file", "elements", "trigger", "first", "states")
_OPTIONAL = ("transitions", "allowed_extra", "episodes", "created", "updated")
_WHAT = "the app file"


@dataclass(frozen=True)
class ElementNeed:
    """An element the app needs: its kind (plugin) and its state machine within the kind."""

    kind: str
    machine: str


@dataclass(frozen=True)
class Fit:
    """Whether a cell has what an app needs: elements it lacks, and those of another kind."""

    missing: tuple[tuple[str, str], ...] = ()  # (element, kind the app needs)
    other_kind: tuple[tuple[str, str, str], ...] = ()  # (element, kind needed, kind in the cell)

    @property
    def ok(self) -> bool:
        return not self.missing and not self.other_kind

    def text(self) -> str:
        """`missing good (tray); tester is a bin here, the app needs a test_machine`."""
        parts = []
        if self.missing:
            parts.append("missing " + ", ".join(f"{e} ({k})" for e, k in self.missing))
        parts += [f"{e} is a {have} here, the app needs a {k}" for e, k, have in self.other_kind]
        return "; ".join(parts) or "has every element the app needs"


@dataclass(frozen=True)
class App:
    """A learned application: the ASM, what it needs from a cell, and where it came from."""

    name: str
    cell: str  # the name of the cell it was taught in
    cell_file: str  # relative to the library root's parent when it lies inside it
    elements: Mapping[str, ElementNeed]
    asm: Asm
    episodes: tuple[str, ...] = ()  # `episodes/<id>.jsonl`, in the order they were learned
    # Events an operator allowed with "continue", by ASM state id (docs/app-file.md).
    allowed_extra: Mapping[str, frozenset[tuple[str, str]]] = field(default_factory=dict)
    created: str = ""
    updated: str = ""

    def __post_init__(self) -> None:
        # Read-only copies: nobody can change a loaded app behind the library's back.
        extra = {k: frozenset(v) for k, v in self.allowed_extra.items()}
        object.__setattr__(self, "elements", MappingProxyType(dict(self.elements)))
        object.__setattr__(self, "allowed_extra", MappingProxyType(extra))
        object.__setattr__(self, "episodes", tuple(self.episodes))

    def allowed_in(self, state_id: str) -> frozenset[tuple[str, str]]:
        """The events allowed in a state: learned ones plus the operator's."""
        return self.asm.state(state_id).allowed | self.allowed_extra.get(state_id, frozenset())

    def fit(self, available: Mapping[str, str]) -> Fit:
        """Check a cell's elements (runtime name → kind) against what the app needs."""
        missing = tuple((n, e.kind) for n, e in sorted(self.elements.items()) if n not in available)
        other = tuple(
            (n, e.kind, available[n])
            for n, e in sorted(self.elements.items())
            if n in available and available[n] != e.kind
        )
        return Fit(missing, other)

    def with_allowed(self, state_id: str, element: str, state: str) -> App:
        """The app after an operator's "continue": the event is allowed in that state."""
        extra = dict(self.allowed_extra)
        extra[state_id] = extra.get(state_id, frozenset()) | {(element, state)}
        return replace(self, allowed_extra=extra)


# ----------------------------------------------------------------------------- reading


def load_app(path: str | PathLike[str], *, keep: bool = True) -> App:
    """Read and validate an app file, raising FileErrors with every problem found. ``keep``
    false: its tree is not kept in the parse cache (a file about to be replaced)."""
    try:
        parsed = parse_file(path, keep=keep)
    except FileError as err:
        raise FileErrors([err]) from None
    return _read(parsed)


def load_app_text(text: str, path: str = "<string>") -> App:
    """Validate an app file's text (what `save` checks before it writes)."""
    try:
        parsed = parse_text(text, path)
    except FileError as err:
        raise FileErrors([err]) from None
    return _read(parsed)


def _read(parsed: Parsed) -> App:
    problems = Problems(parsed.problems)
    root = problems.attempt(expect_map, parsed.root, _WHAT)
    if root is None:
        problems.raise_if_any()
    assert root is not None
    version = format_of(root, problems)
    if version != 1:  # the reader for format 1 (no fixed states written) stays
        check_format(root, problems, FORMAT, "app")
    required = _REQUIRED if version == 1 else (*_REQUIRED, *FRAME_KEYS)
    passes(problems, check_keys, root, required, (*_OPTIONAL, *FRAME_KEYS), _WHAT)

    def text(key: str, convert: Callable[[Node], str] = as_str) -> str:
        node = root.get(key)
        return "" if node is None else problems.attempt(convert, node) or ""

    name, cell = text("name", _app_name), text("cell", _non_empty)
    cell_file, created, updated = text("cell_file"), text("created"), text("updated")
    elements = _elements(root.get("elements"), problems)
    refs: Refs = []
    asm = read_asm(root, problems, refs)
    check_frame(root, asm, problems, version)
    ids = {s.id for s in asm.states}
    extra = _allowed_extra(root.get("allowed_extra"), ids, problems, refs)
    episodes = _episodes(root.get("episodes"), problems)
    if elements is not None:
        _check_refs(refs, elements, problems)
    if not problems:  # the whole as the executor uses it: only once every part reads well
        check_asm(root, asm, problems)
    problems.raise_if_any()
    return App(name, cell, cell_file, elements or {}, asm, episodes, extra, created, updated)


def _app_name(node: Node) -> str:
    name = as_str(node)
    if not APP_NAME.fullmatch(name):
        raise error_at(
            node,
            f"an app name is lowercase letters, digits, _ and -, starting with a letter, at most "
            f"{MAX_APP_NAME} characters, got {name!r}",
        )
    return name


def _non_empty(node: Node) -> str:
    value = as_str(node)
    if not value.strip():
        raise error_at(node, "expected a name, got an empty string")
    return value


def _elements(node: Node | None, problems: Problems) -> dict[str, ElementNeed] | None:
    if node is None:
        return None
    m = problems.attempt(expect_map, node, "elements")
    if m is None:
        return None
    out: dict[str, ElementNeed] = {}
    for key, value in m.entries:
        name = problems.attempt(_non_empty, key)
        need_map = problems.attempt(expect_map, value, f"element {key.raw!r}")
        if name is None or need_map is None:
            continue
        if not passes(problems, check_keys, need_map, ("kind", "machine"), (), f"element {name!r}"):
            continue
        kind = problems.attempt(as_str, need(need_map, "kind"))
        machine = problems.attempt(as_str, need(need_map, "machine"))
        if kind is not None and machine is not None:
            out[name] = ElementNeed(kind, machine)
    return out


def _allowed_extra(
    node: Node | None, ids: set[str], problems: Problems, refs: Refs
) -> dict[str, frozenset[tuple[str, str]]]:
    if node is None:
        return {}
    m = problems.attempt(expect_map, node, "allowed_extra")
    out: dict[str, frozenset[tuple[str, str]]] = {}
    for key, value in m.entries if m else ():
        sid = problems.attempt(as_str, key)
        if sid is not None and sid not in ids:
            problems.add(error_at(key, f"allowed_extra names no state: {sid!r}"))
            continue
        pairs = problems.attempt(pair_set, value, "an allowed event", refs)
        if sid is not None and pairs is not None:
            out[sid] = pairs
    return out


def _episodes(node: Node | None, problems: Problems) -> tuple[str, ...]:
    seq = None if node is None else problems.attempt(expect_seq, node, "episodes")
    out: list[str] = []
    for item in seq or ():
        path = problems.attempt(as_str, item)
        if path is None:
            continue
        if not _EPISODE.fullmatch(path):
            problems.add(error_at(item, f"expected episodes/<id>.jsonl, got {path!r}"))
        elif path in out:
            problems.add(error_at(item, f"episode {path!r} is listed twice"))
        else:
            out.append(path)
    return tuple(out)


def _check_refs(
    refs: Iterable[tuple[str, Node]], elements: Mapping[str, Any], problems: Problems
) -> None:
    known = ", ".join(sorted(elements)) or "none"
    for name, node in refs:
        if name not in elements:
            problems.add(
                error_at(node, f"unknown element {name!r}: the app's elements are {known}")
            )
