"""Composing YAML text into the node tree (yaml_nodes) with PyYAML: the parser behind parse_text.

Kept apart from yamlio so that the readers (and their node types) can be imported without
PyYAML: a file parsed before comes from parse_cache, and importing PyYAML costs a command
~12 ms (its reader compiles a large regular expression at import). The limits (MAX_DEPTH,
MAX_NODES, MAX_SCALAR) are yamlio's, read from there when a text is parsed.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import yaml

from episodic_cli.store import yamlio
from episodic_cli.store.file_errors import FileError
from episodic_cli.store.yaml_core import (
    NO_VALUE,
    NULLS,
    core_bool,
    core_int,
    resolve_plain,
    tagged_float,
)
from episodic_cli.store.yaml_nodes import Map, Node, Parsed, Scalar, ScalarValue, Seq, key_id

_PLAIN_TAG = "!episodic-plain"  # an untagged plain scalar: resolved by our core-schema rules
_STD = "tag:yaml.org,2002:"


class _Unsupported(yaml.MarkedYAMLError):
    """Valid YAML that our files do not allow (so not reported as "invalid YAML")."""


def _show_tag(tag: str) -> str:
    return "!!" + tag.removeprefix(_STD) if tag.startswith(_STD) else tag


class _Loader(yaml.SafeLoader):
    """SafeLoader that leaves plain scalars to us, refuses aliases and keeps to the limits."""

    _depth = 0
    _nodes = 0

    def compose_node(self, parent: yaml.Node | None, index: object) -> yaml.Node | None:
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise _Unsupported(
                problem="aliases (*name) are not supported: write the value out in full",
                problem_mark=event.start_mark,
            )
        self._nodes += 1
        if self._depth >= yamlio.MAX_DEPTH or self._nodes > yamlio.MAX_NODES:
            too = (f"lists and mappings nested deeper than {yamlio.MAX_DEPTH} levels"
                   if self._depth >= yamlio.MAX_DEPTH
                   else f"more than {yamlio.MAX_NODES} values in one file")
            raise _Unsupported(problem=f"{too} are not supported",
                               problem_mark=self.peek_event().start_mark)
        self._depth += 1
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def resolve(self, kind: type, value: Any, implicit: tuple[bool, bool] | None) -> str:
        if kind is yaml.ScalarNode and implicit and implicit[0]:
            return _PLAIN_TAG
        return super().resolve(kind, value, implicit)


_CSafeLoader: type | None = getattr(yaml, "CSafeLoader", None)  # None: PyYAML without libyaml


def _c_resolve(self: Any, kind: type, value: Any, implicit: tuple[bool, bool] | None) -> str:
    if kind is yaml.ScalarNode and implicit and implicit[0]:
        return _PLAIN_TAG
    return yaml.resolver.Resolver.resolve(self, kind, value, implicit)


_CLoader = type("_CLoader", (_CSafeLoader,), {"resolve": _c_resolve}) if _CSafeLoader else None


def _shares_nodes(root: yaml.Node) -> bool:
    """Whether a node appears twice in the tree (libyaml composed an alias, *name), or the
    tree is beyond MAX_DEPTH or MAX_NODES: the pure parser then says where, in our words."""
    seen: set[int] = set()
    todo = [(root, 1)]
    while todo:
        node, depth = todo.pop()
        if id(node) in seen or depth > yamlio.MAX_DEPTH or len(seen) >= yamlio.MAX_NODES:
            return True
        seen.add(id(node))
        if isinstance(node, yaml.SequenceNode):
            todo.extend((n, depth + 1) for n in node.value)
        elif isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                todo.extend(((key, depth + 1), (value, depth + 1)))
    return False


def _compose(text: str) -> yaml.Node | None:
    """The node tree of `text`: libyaml's C parser (about 10× faster) when it is installed and
    the text is one it reads without trouble; otherwise, and for every error, the pure parser,
    so that every message and its line:col are those of `_Loader`."""
    if _CLoader is not None:
        try:
            node = yaml.compose(text, Loader=_CLoader)
        except yaml.YAMLError:
            node = None  # the pure parser finds the same problem and words it our way
        else:
            if node is None or not _shares_nodes(node):
                return node
    return yaml.compose(text, Loader=_Loader)


def parse(text: str, path: str) -> Parsed:
    """The tree of ``text`` (a file's, named ``path``) and its duplicate keys; FileError for
    anything worse. The caller has checked the text's length."""
    try:
        node = _compose(text)
    except yaml.YAMLError as err:
        raise _syntax_error(err, path, text) from None
    except RecursionError:  # a last guard: MAX_DEPTH keeps the composer well within the stack
        raise FileError(path, 1, 1, f"nested deeper than {yamlio.MAX_DEPTH} levels") from None
    if node is None:
        raise FileError(path, 1, 1, "the file is empty")
    problems: list[FileError] = []
    root = _Builder(path, problems).build(node)
    return Parsed(root, tuple(problems))




def _syntax_error(err: yaml.YAMLError, path: str, text: str) -> FileError:
    if isinstance(err, yaml.reader.ReaderError):
        before = text[: err.position]
        line = before.count("\n") + 1
        col = err.position - (before.rfind("\n") + 1) + 1
        return FileError(
            path,
            line,
            col,
            f"invalid YAML: character #x{err.character:04x} is not allowed in a YAML file",
        )
    if not isinstance(err, yaml.MarkedYAMLError):
        return FileError(path, 1, 1, f"invalid YAML: {err}")
    mark = err.problem_mark or err.context_mark
    line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
    problem = err.problem or err.context or "invalid YAML"
    if problem == "but found another document":
        return FileError(
            path,
            line,
            col,
            "invalid YAML: a second document starts here; a file holds one document",
        )
    if isinstance(err, _Unsupported):
        return FileError(path, line, col, problem)
    message = f"invalid YAML: {problem}"
    if err.problem and err.context and err.context_mark:
        where = err.context.removeprefix("while parsing ").removeprefix("while scanning ")
        cm = err.context_mark
        message += f" (in {where} that starts at line {cm.line + 1}, column {cm.column + 1})"
    return FileError(path, line, col, message)



class _Builder:
    """Turns composed PyYAML nodes into our tree, collecting duplicate keys as it goes."""

    def __init__(self, path: str, problems: list[FileError]) -> None:
        self.path = path
        self.problems = problems

    def error(self, node: yaml.Node, message: str) -> FileError:
        return FileError(self.path, node.start_mark.line + 1, node.start_mark.column + 1, message)

    def build(self, node: yaml.Node) -> Node:
        line, col = node.start_mark.line + 1, node.start_mark.column + 1
        if isinstance(node, yaml.ScalarNode):
            return Scalar(self.scalar(node), line, col, raw=node.value, path=self.path)
        if isinstance(node, yaml.SequenceNode):
            self.expect_tag(node, _STD + "seq")
            return Seq(tuple(self.build(n) for n in node.value), line, col, path=self.path)
        assert isinstance(node, yaml.MappingNode)
        self.expect_tag(node, _STD + "map")
        return Map(self.entries(node), line, col, path=self.path)

    def entries(self, node: yaml.MappingNode) -> tuple[tuple[Scalar, Node], ...]:
        out: list[tuple[Scalar, Node]] = []
        seen: dict[tuple[type, ScalarValue], Scalar] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise self.error(key_node, "a key must be a single value, not a list or mapping")
            if key_node.tag == _PLAIN_TAG and key_node.value == "<<":
                raise self.error(key_node, "merge keys (<<) are not supported: write keys out")
            key = self.build(key_node)
            assert isinstance(key, Scalar)
            first = seen.get(key_id(key.value))
            if first is not None:
                # Keep the first and go on, so the rest of the file is still checked.
                self.problems.append(
                    self.error(
                        key_node,
                        f"duplicate key {key.raw!r}: already defined at line {first.line}, "
                        f"column {first.col}",
                    )
                )
                continue
            seen[key_id(key.value)] = key
            out.append((key, self.build(value_node)))
        return tuple(out)

    def expect_tag(self, node: yaml.Node, tag: str) -> None:
        if node.tag != tag:
            raise self.error(node, f"unsupported tag {_show_tag(node.tag)!r}")

    def scalar(self, node: yaml.ScalarNode) -> ScalarValue:
        text, tag = node.value, node.tag
        if len(text) > yamlio.MAX_SCALAR:
            raise self.error(
                node, f"a value longer than {yamlio.MAX_SCALAR} characters is not supported")
        if tag == _PLAIN_TAG:
            try:
                return resolve_plain(text)
            except ValueError:  # Python refuses to parse integers of more than 4300 digits
                raise self.error(node, "this number is too long") from None
        if tag == _STD + "str":
            return text
        if tag == _STD + "null":
            if text in NULLS:
                return None
            raise self.error(node, f"{text!r} is not null")
        rules: dict[str, tuple[Callable[[str], object], str]] = {
            _STD + "bool": (core_bool, "true or false"),
            _STD + "int": (core_int, "an integer"),
            _STD + "float": (tagged_float, "a number"),
        }
        if tag not in rules:
            raise self.error(node, f"unsupported tag {_show_tag(tag)!r}")
        rule, wanted = rules[tag]
        value = rule(text)
        if value is NO_VALUE:
            raise self.error(node, f"{_show_tag(tag)}: expected {wanted}, got {text!r}")
        return value  # type: ignore[return-value]
