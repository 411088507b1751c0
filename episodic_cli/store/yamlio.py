"""Strict YAML: reading a file into a node tree that remembers where each value was written.

PyYAML's `safe_load` keeps the last of duplicate keys and reads `no`/`on` as booleans (YAML 1.1).
Our files are contracts, so we compose nodes ourselves, reject duplicates and resolve plain
scalars like the YAML 1.2 core schema. Every problem is a FileError that the CLI prints as
`path:line:col: message`; lines and columns are 1-based. The composing is store/yaml_parse's
(PyYAML is imported only when a text is parsed); store/parse_cache keeps the trees of files
that parsed before without a problem.

This module reads; the rest of the reading layer has a module each, and every reader imports
their names from here, as one place: the errors (file_errors), the node tree (yaml_nodes), the
core schema's scalars (yaml_core) and the typed reading of nodes (yaml_schema).
"""

from __future__ import annotations

from os import PathLike

from episodic_cli.store.bounded import ReadRefused, read_limited
from episodic_cli.store.file_errors import FileError, FileErrors, Problems
from episodic_cli.store.yaml_core import resolve_plain
from episodic_cli.store.yaml_nodes import Map, Node, Parsed, Scalar, ScalarValue, Seq, node_of
from episodic_cli.store.yaml_schema import (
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
    expect_seq,
    format_number,
    unknown_key_error,
)

__all__ = [
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "MAX_NODES",
    "MAX_SCALAR",
    "FileError",
    "FileErrors",
    "Map",
    "Node",
    "Parsed",
    "Problems",
    "Scalar",
    "ScalarValue",
    "Seq",
    "as_bool",
    "as_enum",
    "as_int",
    "as_number",
    "as_point",
    "as_size",
    "as_str",
    "as_str_list",
    "check_format",
    "check_keys",
    "describe",
    "error_at",
    "expect_map",
    "expect_seq",
    "format_number",
    "load_file",
    "load_text",
    "node_of",
    "parse_file",
    "parse_text",
    "resolve_plain",
    "unknown_key_error",
]

# Limits of what a file may hold: far beyond any cell, script or app a person writes, low
# enough that a hostile file is refused at once instead of exhausting the stack or memory.
MAX_FILE_BYTES = 4 << 20
MAX_DEPTH = 64  # nested lists/mappings; PyYAML's composer recurses once per level
MAX_NODES = 200_000  # values in one file: pure-Python PyYAML composes ~30000 a second
MAX_SCALAR = 100_000  # characters in one value


def load_file(path: str | PathLike[str]) -> Node:
    """Read and parse a YAML file, raising FileError for its first problem."""
    return _first_problem(parse_file(path))


def load_text(text: str, path: str = "<string>") -> Node:
    """Parse YAML text, raising FileError for its first problem."""
    return _first_problem(parse_text(text, path))


def parse_file(path: str | PathLike[str], *, keep: bool = True) -> Parsed:
    """Read a YAML file; duplicate keys come back as problems, anything worse raises FileError.
    A file whose very bytes parsed before without a problem comes from parse_cache; one parsed
    now is kept there unless ``keep`` is false (a file about to be replaced)."""
    name = str(path)
    try:
        data = read_limited(path, MAX_FILE_BYTES)
    except ReadRefused as err:
        raise FileError(name, 1, 1, str(err)) from None
    try:
        # utf-8-sig: editors on Windows like to start files with a byte order mark.
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        before = data[: err.start]
        line = before.count(b"\n") + 1
        col = err.start - (before.rfind(b"\n") + 1) + 1
        raise FileError(name, line, col, f"cannot read file: not UTF-8 text ({err.reason})"
                        ) from None
    from episodic_cli.store import parse_cache

    # The same bytes parsed before without a problem: their tree, without PyYAML.
    return parse_cache.parsed(name, data, lambda: parse_text(text, name), keep=keep)


def parse_text(text: str, path: str = "<string>") -> Parsed:
    """Parse YAML text; duplicate keys come back as problems, anything worse raises FileError."""
    if len(text) > MAX_FILE_BYTES:
        raise FileError(path, 1, 1, f"the text is longer than {MAX_FILE_BYTES} characters")
    # PyYAML (~12 ms to import: its reader compiles a large regex) only when text is parsed;
    # a file read before comes from parse_cache without it.
    from episodic_cli.store import yaml_parse

    return yaml_parse.parse(text, path)


def _first_problem(parsed: Parsed) -> Node:
    if parsed.problems:
        raise min(parsed.problems, key=lambda e: (e.line, e.col))
    return parsed.root

