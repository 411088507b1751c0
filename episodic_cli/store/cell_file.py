"""Cell files (`cells/*.yaml`): read, validate every entry, build a Cell.

The format: README, "Files", and the commented cells/machine_tending.yaml.

Every problem of a file is collected and reported at once, sorted by position, so a user fixes
a file in one pass instead of one error per run.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from os import PathLike
from typing import Any

from episodic_cli.model.cell import Cell, ElementEntry
from episodic_cli.model.esm import ElementKind, OptionSpec
from episodic_cli.model.kinds import why_missing
from episodic_cli.store.cell_check import layout_problems, setup_problems
from episodic_cli.store.yamlio import (
    FileError,
    FileErrors,
    Map,
    Node,
    Problems,
    Scalar,
    as_bool,
    as_enum,
    as_int,
    as_number,
    as_point,
    as_size,
    as_str,
    as_str_list,
    check_format,
    check_keys,
    describe,
    error_at,
    expect_map,
    format_number,
    parse_file,
    unknown_key_error,
)

FORMAT = 1
_REQUIRED = frozenset({"format", "name", "size", "elements"})
_OPTIONAL = frozenset({"description"})
_NAME = re.compile(r"[a-z][a-z0-9_]*")
_NUMERIC = frozenset({"int", "float", "number"})
_WHAT = "the cell file"

_CONVERT: Mapping[str, Callable[[Node], Any]] = {
    "int": as_int,
    "float": as_number,
    "number": as_number,
    "str": as_str,
    "bool": as_bool,
    "point": as_point,
    "size": as_size,
    "str_list": as_str_list,
    "map": lambda node: expect_map(node, "this option").to_python(),
}


def load_cell(path: str | PathLike[str], kinds: Mapping[str, ElementKind]) -> Cell:
    """Read and validate a cell file, raising FileErrors with every problem found."""
    try:
        parsed = parse_file(path)
    except FileError as err:
        raise FileErrors([err]) from None
    problems = Problems(parsed.problems)
    root = problems.attempt(expect_map, parsed.root, _WHAT)
    if root is None:
        problems.raise_if_any()
    assert root is not None
    check_format(root, problems, FORMAT, "file")
    problems.attempt(check_keys, root, _REQUIRED, _OPTIONAL, _WHAT)
    name = _field(root, "name", _cell_name, problems)
    size = _field(root, "size", as_size, problems)
    description = _field(root, "description", as_str, problems) or ""
    elements = _entries(root.get("elements"), kinds, problems)
    problems.raise_if_any()
    assert name is not None and size is not None
    cell = Cell(name, size, elements, str(path), description)
    # The layout only of a cell whose every entry reads well: options have their types.
    Problems(layout_problems(cell, kinds)).raise_if_any()
    return cell


def load_checked_cell(path: str | PathLike[str], kinds: Mapping[str, ElementKind]) -> Cell:
    """A cell file read, its layout checked and its world built once: what `cells validate`
    and every command that simulates it accept (the plugins' setup refusals included)."""
    cell = load_cell(path, kinds)
    Problems(setup_problems(cell, kinds)).raise_if_any()
    return cell


def _field(root: Map, key: str, convert: Callable[[Node], Any], problems: Problems) -> Any:
    node = root.get(key)
    return None if node is None else problems.attempt(convert, node)


def _cell_name(node: Node) -> str:
    name = as_str(node)
    if not name.strip():
        raise error_at(node, "the cell name must not be empty")
    return name


def _entries(
    node: Node | None, kinds: Mapping[str, ElementKind], problems: Problems
) -> tuple[ElementEntry, ...]:
    if node is None:
        return ()
    elements = problems.attempt(expect_map, node, "elements")
    if elements is None:
        return ()
    if not elements.entries:
        problems.add(error_at(elements, "expected at least one element, got an empty mapping"))
    out = []
    for key, value in elements.entries:
        entry = _entry(key, value, kinds, problems)
        if entry is not None:
            out.append(entry)
    return tuple(out)


def _entry(
    key: Scalar, node: Node, kinds: Mapping[str, ElementKind], problems: Problems
) -> ElementEntry | None:
    name_ok = _check_element_name(key, problems)
    name = str(key.value)
    entry = problems.attempt(expect_map, node, f"element {name!r}")
    if entry is None:
        return None
    kind = _entry_kind(entry, name, kinds, problems)
    if kind is None:
        return None
    options = _options(entry, kind, f"element {name!r} (kind {kind.name})", problems)
    if options is None or not name_ok:
        return None
    return ElementEntry(name, kind.name, options, key.line, key.col)


def _check_element_name(key: Scalar, problems: Problems) -> bool:
    if not isinstance(key.value, str):
        problems.add(error_at(key, f"expected an element name, got {describe(key)}"))
        return False
    if not _NAME.fullmatch(key.value):
        problems.add(
            error_at(
                key,
                f"element name {key.value!r} must start with a lower-case "
                "letter and hold only a-z, 0-9 and _",
            )
        )
        return False
    return True


def _entry_kind(
    entry: Map, name: str, kinds: Mapping[str, ElementKind], problems: Problems
) -> ElementKind | None:
    node = entry.get("kind")
    if node is None:
        problems.add(error_at(entry, f"element {name!r} is missing the required key 'kind'"))
        return None
    kind_name = problems.attempt(as_str, node)
    if kind_name is None:
        return None
    kind = kinds.get(kind_name)
    withheld = why_missing(kinds, kind_name) if kind is None else None
    if withheld is not None:
        problems.add(error_at(node, withheld))
    elif kind is None:
        installed = ", ".join(sorted(kinds)) or "none"
        problems.add(
            error_at(
                node,
                f"unknown element kind {kind_name!r}; installed kinds: "
                f"{installed}; run `episodic plugins list` to see installed "
                "plugins",
            )
        )
    return kind


def _options(entry: Map, kind: ElementKind, what: str, problems: Problems) -> dict[str, Any] | None:
    """Validate an entry's options against its kind; None if any of them is wrong."""
    allowed = {o.name for o in kind.options}
    for key, _ in entry.entries:
        if key.value != "kind" and not (isinstance(key.value, str) and key.value in allowed):
            problems.add(unknown_key_error(key, allowed, what, noun="option"))
    values: dict[str, Any] = {}
    ok = True
    for spec in kind.options:
        node = entry.get(spec.name)
        if node is None:
            if spec.required:
                problems.add(
                    error_at(entry, f"{what} is missing the required option {spec.name!r}")
                )
                ok = False
            values[spec.name] = spec.default
            continue
        try:
            values[spec.name] = _option_value(spec, node)
        except FileError as err:
            problems.add(err)
            ok = False
    # The kind's cross-check may assume every option has its declared type: run it only then.
    if ok and kind.check is not None:
        _cross_check(entry, kind, values, problems)
    return values if ok else None


def _option_value(spec: OptionSpec, node: Node) -> Any:
    if spec.type == "enum":
        return as_enum(node, spec.choices)
    value = _CONVERT[spec.type](node)
    if spec.choices:
        # str_list options check each item: `outcomes: [positive, negative]`.
        items = node.items if spec.type == "str_list" else (node,)  # type: ignore[union-attr]
        for item in items:
            as_enum(item, spec.choices)
    if spec.type in _NUMERIC:
        _check_bounds(spec, node, value)
    return value


def _check_bounds(spec: OptionSpec, node: Node, value: float) -> None:
    if spec.min is not None and value < spec.min:
        raise error_at(
            node,
            f"{spec.name!r} must be at least {format_number(spec.min)}, got {format_number(value)}",
        )
    if spec.max is not None and value > spec.max:
        raise error_at(
            node,
            f"{spec.name!r} must be at most {format_number(spec.max)}, got {format_number(value)}",
        )


def _cross_check(
    entry: Map, kind: ElementKind, values: Mapping[str, Any], problems: Problems
) -> None:
    assert kind.check is not None
    try:
        found = list(kind.check(values))
    except Exception as err:  # a plugin's bug must read as a message, not a traceback
        problems.add(
            error_at(
                entry,
                f"the {kind.name!r} kind could not check these options "
                f"({type(err).__name__}: {err}); report this to the "
                "plugin's authors",
            )
        )
        return
    for option, message in found:
        node = entry.get(option)
        problems.add(error_at(node if node is not None else entry, message))
