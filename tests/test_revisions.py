"""An app's history: every save a revision with who/what/when, a current pointer, revert."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
from app_samples import machine_tending

from episodic_cli.store.app_file import app_to_yaml
from episodic_cli.store.library import Library, LibraryError
from episodic_cli.store.revisions import History


@pytest.fixture
def lib(tmp_path: Path) -> Library:
    """A library holding the sample app, saved once (revision 1)."""
    library = Library(tmp_path / "apps_library")
    library.save(replace(machine_tending(), updated="1"), who="ann", what="teach")
    return library


def test_every_save_is_a_revision_with_who_what_when(lib: Library) -> None:
    """A second save adds revision 2 beside 1, and says who made it and why."""
    lib.save(replace(machine_tending(), updated="2"), who="bob", what="continue: good full")
    revs = lib.history("machine_tending")
    assert [(r.rev, r.who, r.what, r.current) for r in revs] == [
        (1, "ann", "teach", False), (2, "bob", "continue: good full", True)]
    assert all(r.when.endswith("Z") for r in revs)


def test_a_revision_not_made_current_leaves_the_app_as_it_was(lib: Library) -> None:
    """make_current=False stores the revision; app.yaml and load() stay on the current one."""
    before = lib.app_path("machine_tending").read_bytes()
    path = lib.save(replace(machine_tending(), updated="opt"), what="optimise",
                    make_current=False)
    assert lib.app_path("machine_tending").read_bytes() == before
    assert lib.load("machine_tending").updated == "1"
    assert lib.load_revision("machine_tending", 2).updated == "opt"
    assert path.name == "r0002.yaml"
    assert [r.current for r in lib.history("machine_tending")] == [True, False]


def test_revert_makes_an_old_revision_current_as_a_new_one(lib: Library) -> None:
    """Reverting to r1 after r2 gives r3 with r1's file; r2 stays in the history."""
    lib.save(replace(machine_tending(), updated="2"), what="fix")
    saved = lib.revert("machine_tending", 1, who="cid")
    assert (saved.revision.rev, saved.revision.what, saved.revision.who) == (
        3, "revert to r1", "cid")
    assert lib.load("machine_tending").updated == "1"
    assert lib.load_revision("machine_tending", 2).updated == "2"
    assert "saved machine_tending r3" in saved.line() and "revert to r1" in saved.line()


def test_revert_to_a_revision_that_is_not_there_names_those_that_are(lib: Library) -> None:
    """An unknown revision is a LibraryError listing the revisions."""
    with pytest.raises(LibraryError, match=r"no revision 7 \(revisions: r1\)"):
        lib.revert("machine_tending", 7)


def test_an_app_from_before_revisions_keeps_its_file_as_revision_1(tmp_path: Path) -> None:
    """An app.yaml with no history is r1 (dated by its `updated`); a save keeps it as r1."""
    lib = Library(tmp_path / "lib")
    old = replace(machine_tending(), updated="2025-01-01T00:00:00Z")
    folder = lib.app_dir("machine_tending")
    (folder / "episodes").mkdir(parents=True)
    (folder / "app.yaml").write_text(app_to_yaml(old), encoding="utf-8")
    assert [(r.rev, r.when) for r in lib.history("machine_tending")] == [
        (1, "2025-01-01T00:00:00Z")]
    lib.save(replace(old, updated="new"), what="relearn")
    assert lib.load_revision("machine_tending", 1) == old
    assert [r.rev for r in lib.history("machine_tending")] == [1, 2]


def test_a_save_killed_after_its_index_is_rolled_forward_at_load(lib: Library) -> None:
    """The index is the commit point: an app.yaml left behind it is brought up to date."""
    new = replace(machine_tending(), updated="2")
    lib.save(new)
    lib.app_path("machine_tending").write_text(app_to_yaml(replace(new, updated="1")))
    assert lib.load("machine_tending").updated == "2"


def test_a_revision_file_without_an_index_entry_is_not_in_the_history(lib: Library) -> None:
    """A save killed before its commit point leaves the old state: the stray file is ignored
    and the next save takes its number."""
    stray = lib.app_dir("machine_tending") / "revisions" / "r0002.yaml"
    stray.write_text(app_to_yaml(replace(machine_tending(), updated="stray")))
    assert [r.rev for r in lib.history("machine_tending")] == [1]
    assert lib.load("machine_tending").updated == "1"
    lib.save(replace(machine_tending(), updated="2"))
    assert lib.load_revision("machine_tending", 2).updated == "2"


def test_history_cli_lists_revisions_and_marks_the_current(invoke, lib: Library) -> None:
    """`apps history` prints one line per revision, * on the current one."""
    lib.save(replace(machine_tending(), updated="2"), who="bob", what="fix: at s9")
    result = invoke("apps", "history", "machine_tending", "--library", str(lib.root))
    lines = result.stdout.splitlines()
    assert result.exit_code == 0
    assert lines[0].startswith("  r1 ") and "ann" in lines[0] and "teach" in lines[0]
    assert lines[1].startswith("* r2") and "bob" in lines[1] and "fix: at s9" in lines[1]


def test_revert_cli_says_what_it_saved_and_where(invoke, lib: Library) -> None:
    """`apps revert APP r1` saves r3 and prints the app, revision, path and what."""
    lib.save(replace(machine_tending(), updated="2"))
    result = invoke("apps", "revert", "machine_tending", "r1", "--library", str(lib.root))
    assert result.exit_code == 0, result.output
    assert result.stdout.strip() == (
        f"saved machine_tending r3 to {lib.app_path('machine_tending')}: revert to r1")
    assert History(lib.app_dir("machine_tending")).current().rev == 3


def test_revert_cli_refuses_a_bad_revision_with_exit_2(invoke, lib: Library) -> None:
    """A REV that is not a number is a clear message and exit 2."""
    result = invoke("apps", "revert", "machine_tending", "latest", "--library", str(lib.root))
    assert result.exit_code == 2
    assert "a revision is a number like 3 or r3, got 'latest'" in result.stderr


def test_a_new_apps_first_revision_is_current_whatever_it_asks(tmp_path: Path) -> None:
    """There is no app to keep current before the first save: make_current=False still
    makes the app (an app.yaml that loads)."""
    lib = Library(tmp_path / "lib")
    lib.save(machine_tending(), make_current=False)
    assert lib.load("machine_tending") == machine_tending()
    assert [r.current for r in lib.history("machine_tending")] == [True]


def test_use_chooses_a_revision_saved_beside_the_current(invoke, lib: Library) -> None:
    """`apps use APP 2` makes a not-current revision the app, saved as r3 "use r2"."""
    lib.save(replace(machine_tending(), updated="opt"), what="optimise", make_current=False)
    result = invoke("apps", "use", "machine_tending", "2", "--library", str(lib.root))
    assert result.exit_code == 0, result.output
    assert result.stdout.strip().endswith("r3 to "
                                          f"{lib.app_path('machine_tending')}: use r2")
    assert lib.load("machine_tending").updated == "opt"
