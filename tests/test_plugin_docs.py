"""Meta-tests, as datasette has: every hook is documented in docs/plugins.md and tested, and
every public API name is mentioned in the guide. A new hook or API name fails here until both
are done."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from episodic_cli import api, hookspecs

REPO = Path(__file__).resolve().parents[1]
GUIDE = REPO / "docs" / "plugins.md"
TESTS = Path(__file__).resolve().parent


def hook_names() -> list[str]:
    """The hooks declared in episodic_cli/hookspecs.py (functions marked as hookspecs)."""
    return sorted(
        name for name, obj in vars(hookspecs).items()
        if callable(obj) and hasattr(obj, "episodic_spec")
    )


def guide_headings() -> list[str]:
    """The text of every Markdown heading in the guide."""
    return [m.group(1) for m in re.finditer(r"^#{1,6}\s+(.*)$", GUIDE.read_text(), re.M)]


def defined_tests() -> set[str]:
    """Names of every test function in tests/test_*.py."""
    names: set[str] = set()
    for path in TESTS.glob("test_*.py"):
        tree = ast.parse(path.read_text(), str(path))
        names |= {
            node.name for node in ast.walk(tree)
            if isinstance(node, ast.FunctionDef) and node.name.startswith("test_")
        }
    return names


def test_the_hookspecs_are_found() -> None:
    """The hook list is what hookspecs.py declares (so the tests below check something)."""
    assert hook_names() == ["register_commands", "register_element_kinds"]


@pytest.mark.parametrize("hook", hook_names())
def test_every_hook_has_a_heading_in_the_guide(hook: str) -> None:
    """docs/plugins.md has a heading naming the hook."""
    assert [h for h in guide_headings() if re.search(rf"\b{hook}\b", h)], (
        f"docs/plugins.md has no heading for hook {hook!r}"
    )


@pytest.mark.parametrize("hook", hook_names())
def test_every_hook_has_a_test(hook: str) -> None:
    """Some test module has a test named test_hook_<hook>."""
    assert [t for t in defined_tests() if t.startswith(f"test_hook_{hook}")], (
        f"no test named test_hook_{hook} in tests/"
    )


@pytest.mark.parametrize("name", api.__all__)
def test_every_public_api_name_is_in_the_guide(name: str) -> None:
    """Each name episodic_cli.api exports appears in docs/plugins.md as code."""
    assert f"`{name}`" in GUIDE.read_text(), f"docs/plugins.md never mentions `{name}`"


def test_every_public_api_name_exists() -> None:
    """__all__ lists only names the module defines."""
    assert [n for n in api.__all__ if not hasattr(api, n)] == []


def test_the_api_docstring_documents_api_version() -> None:
    """The module a plugin imports from says how API_VERSION works."""
    assert "API_VERSION" in (api.__doc__ or "") and "docs/plugins.md" in (api.__doc__ or "")
