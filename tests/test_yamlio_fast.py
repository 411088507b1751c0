"""The C-accelerated YAML path of store/yamlio: the pure path's trees and errors."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import REPO

from episodic_cli.store import yaml_parse, yamlio

pytestmark = pytest.mark.skipif(yaml_parse._CLoader is None, reason="PyYAML built without libyaml")

SHIPPED = sorted([*REPO.glob("cells/*.yaml"), *REPO.glob("apps_library/*/app.yaml"),
                  *REPO.glob("plugins/*/*/cells/*.yaml")])


def pure(text: str, path: str) -> yamlio.Parsed:
    """`parse_text` with the C loader switched off."""
    mp = pytest.MonkeyPatch()
    mp.setattr(yaml_parse, "_CLoader", None)
    try:
        return yamlio.parse_text(text, path)
    finally:
        mp.undo()


def error_of(parse, text: str) -> str:
    with pytest.raises(yamlio.FileError) as err:
        parse(text, "f.yaml")
    return str(err.value)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(REPO)))
def test_shipped_files_parse_to_the_same_tree(path: Path) -> None:
    """Each shipped cell and app file gives the pure parser's tree, lines and columns included."""
    text = path.read_text(encoding="utf-8-sig")
    assert yamlio.parse_text(text, str(path)) == pure(text, str(path))


@pytest.mark.parametrize("text", [
    "a: 1\nb: [1, 2\n",  # an unclosed flow sequence
    "a: &x 1\nb: *x\n",  # an alias
    "a: 1\n---\nb: 2\n",  # a second document
    "a:\n  b: 1\n c: 2\n",  # bad indentation
    "a: 'open\n",  # an unclosed quote
    "a: \x07\n",  # a control character
])
def test_errors_match_the_pure_parser(text: str) -> None:
    """A broken file gives the very message and line:col the pure parser gives."""
    assert error_of(yamlio.parse_text, text) == error_of(pure, text)


def test_duplicate_keys_are_reported_at_their_place() -> None:
    """A duplicate key found on the fast path is a problem at the second key's line:col."""
    parsed = yamlio.parse_text("a: 1\nb: 2\na: 3\n", "f.yaml")
    assert [str(p) for p in parsed.problems] == [
        "f.yaml:3:1: duplicate key 'a': already defined at line 1, column 1"]
