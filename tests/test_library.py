"""The apps library: where it is, saving and loading apps, episodes, sweeps, and kill -9."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest
from app_samples import big, machine_tending

from episodic_cli.model.asm import Action
from episodic_cli.store import atomic
from episodic_cli.store.app_file import app_to_yaml
from episodic_cli.store.atomic import is_temp_file
from episodic_cli.store.library import ENV, Library, LibraryError, resolve_root
from episodic_cli.store.yamlio import FileErrors

TESTS = Path(__file__).resolve().parent


def leftovers(folder: Path) -> list[str]:
    """The temp files anywhere under folder."""
    return sorted(p.name for p in folder.rglob("*") if is_temp_file(p.name))


def make_stale(path: Path) -> None:
    """Write a temp-looking file an hour old, as a writer killed long ago leaves one."""
    path.write_text("half an app")
    old = time.time() - 3600
    os.utime(path, (old, old))


@pytest.fixture
def lib(tmp_path: Path) -> Library:
    """An empty library in a temp folder."""
    return Library(tmp_path / "apps_library")


# ----------------------------------------------------------------------------- the root folder


def test_root_option_wins(tmp_path: Path) -> None:
    """--library beats $EPISODIC_LIBRARY."""
    assert resolve_root(tmp_path / "opt", {ENV: str(tmp_path / "env")}) == tmp_path / "opt"


def test_root_from_the_environment(tmp_path: Path) -> None:
    """Without --library, $EPISODIC_LIBRARY names the folder."""
    assert resolve_root(None, {ENV: str(tmp_path / "env")}) == tmp_path / "env"


def test_root_default() -> None:
    """Without either, the library is ./apps_library (an empty variable counts as unset)."""
    assert resolve_root(None, {ENV: ""}) == Path("apps_library")


# ----------------------------------------------------------------------------- save and load


def test_save_then_load(lib: Library) -> None:
    """An app saved is the same app loaded."""
    lib.save(machine_tending())
    assert lib.load("machine_tending") == machine_tending()


def test_save_creates_the_episodes_folder(lib: Library) -> None:
    """Saving makes `<app>/episodes/` for the recordings."""
    lib.save(machine_tending())
    assert (lib.root / "machine_tending" / "episodes").is_dir()


def test_save_writes_the_app_file_bytes(lib: Library) -> None:
    """The file on disk is exactly app_to_yaml's text, with no temp file left."""
    path = lib.save(machine_tending())
    assert path.read_bytes() == app_to_yaml(machine_tending()).encode()
    assert leftovers(lib.root) == []


def test_failed_save_keeps_the_old_app(lib: Library, monkeypatch: pytest.MonkeyPatch) -> None:
    """A save that fails at the rename says why, and leaves the previous app unchanged."""
    lib.save(machine_tending())

    def full_disk(src: object, dst: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic.os, "replace", full_disk)
    with pytest.raises(LibraryError, match="cannot save app 'machine_tending' to .*app.yaml: "
                       "No space left on device"):
        lib.save(replace(machine_tending(), updated="later"))
    monkeypatch.undo()
    assert lib.load("machine_tending") == machine_tending()


def test_save_refuses_an_app_that_would_not_load(lib: Library) -> None:
    """An ASM naming an element the app does not declare is refused before anything is written."""
    app = machine_tending()
    state = replace(app.asm.states[0], actions=(Action("move_to", "robot.elbow"),))
    broken = replace(app, asm=replace(app.asm, states=(state, *app.asm.states[1:])))
    with pytest.raises(ValueError, match="unknown element 'robot.elbow'"):
        lib.save(broken)
    assert not (lib.root / "machine_tending" / "app.yaml").exists()


def test_bad_app_name_is_refused(lib: Library) -> None:
    """Names are lowercase letters, digits, _ and -: nothing like ../x gets near the disk."""
    with pytest.raises(LibraryError, match="bad app name '../x'"):
        lib.load("../x")


def test_unknown_app_lists_the_others(lib: Library) -> None:
    """Loading an app that is not there names the apps that are."""
    lib.save(machine_tending("alpha"))
    with pytest.raises(LibraryError, match=r"no app 'beta' in .* \(apps: alpha\)"):
        lib.load("beta")


def test_damaged_app_is_a_file_error(lib: Library) -> None:
    """A damaged app file loads as FileErrors with its path, line and column."""
    lib.save(machine_tending())
    path = lib.root / "machine_tending" / "app.yaml"
    path.write_text(path.read_text().replace("type: GM", "type: XX", 1))
    with pytest.raises(FileErrors, match=r"app\.yaml:\d+:11: expected one of RM, GM, SS, CMD"):
        lib.load("machine_tending")


def test_folder_and_name_must_agree(lib: Library) -> None:
    """An app copied to another folder without renaming it is reported, not silently loaded."""
    lib.save(machine_tending())
    (lib.root / "machine_tending").rename(lib.root / "copy")
    with pytest.raises(LibraryError, match="folder 'copy' is named 'machine_tending'"):
        lib.load("copy")


# ----------------------------------------------------------------------------- listing


def test_list_shows_damaged_apps_with_their_error(lib: Library) -> None:
    """list() gives every app sorted by name; a damaged one carries its error, not a traceback."""
    lib.save(machine_tending("alpha"))
    lib.save(machine_tending("gamma"))
    (lib.root / "beta").mkdir()
    (lib.root / "beta" / "app.yaml").write_text("format: 1\nname: [beta\n")
    listed = [(s.name, s.ok, (s.error or "").split(":")[1:3]) for s in lib.list()]
    assert listed == [("alpha", True, []), ("beta", False, ["3", "1"]), ("gamma", True, [])]


def test_list_skips_folders_without_an_app_file(lib: Library) -> None:
    """A folder with no app.yaml (a first save killed early) and hidden folders are not apps."""
    lib.save(machine_tending())
    (lib.root / "half" / "episodes").mkdir(parents=True)
    (lib.root / ".trash").mkdir()
    (lib.root / ".trash" / "app.yaml").write_text("junk")
    assert [s.name for s in lib.list()] == ["machine_tending"]


def test_list_of_a_missing_library_is_empty(lib: Library) -> None:
    """A library folder that does not exist yet holds no apps."""
    assert lib.list() == []


# ----------------------------------------------------------------------------- episodes and paths


def test_add_episode_copies_the_file(lib: Library, tmp_path: Path) -> None:
    """add_episode copies the recording into `<app>/episodes/` and returns its app-file name."""
    src = tmp_path / "20261213T101500.jsonl"
    src.write_bytes(b'{"format": 1}\n{"ev": "begin"}\n')
    rel = lib.add_episode("machine_tending", src)
    copied = lib.episode_path("machine_tending", "20261213T101500")
    assert (rel, copied.read_bytes()) == ("episodes/20261213T101500.jsonl", src.read_bytes())


def test_add_episode_wants_jsonl(lib: Library, tmp_path: Path) -> None:
    """Only episode files (.jsonl) are taken."""
    (tmp_path / "notes.txt").write_text("x")
    with pytest.raises(LibraryError, match="ends in .jsonl"):
        lib.add_episode("machine_tending", tmp_path / "notes.txt")


def test_episode_id_cannot_leave_the_folder(lib: Library) -> None:
    """An episode id with a path separator is refused."""
    with pytest.raises(LibraryError, match="bad episode id"):
        lib.episode_path("machine_tending", "../../etc/passwd")


def test_cell_ref_is_relative_inside_the_project(tmp_path: Path) -> None:
    """A cell beside the library is recorded relative to the library's parent, with '/'."""
    library = Library(tmp_path / "apps_library")
    assert library.cell_ref(tmp_path / "cells" / "mt.yaml") == "cells/mt.yaml"


def test_cell_ref_is_absolute_outside(tmp_path: Path) -> None:
    """A cell elsewhere is recorded by its absolute path, which cell_path gives back."""
    library = Library(tmp_path / "project" / "apps_library")
    ref = library.cell_ref(tmp_path / "elsewhere" / "mt.yaml")
    app = replace(machine_tending(), cell_file=ref)
    assert library.cell_path(app) == (tmp_path / "elsewhere" / "mt.yaml").resolve()


# ----------------------------------------------------------------------------- sweeping


def test_operations_sweep_stale_temp_files(lib: Library) -> None:
    """Listing removes temp files that killed writers left long ago."""
    lib.save(machine_tending())
    make_stale(lib.root / "machine_tending" / ".app.yaml.0123abcd.tmp")
    lib.list()
    assert leftovers(lib.root) == []


def test_sweep_spares_a_fresh_temp_file(lib: Library) -> None:
    """A temp file written just now may be another process's save in progress: it stays."""
    lib.save(machine_tending())
    (lib.root / "machine_tending" / ".app.yaml.0123abcd.tmp").write_text("being written")
    lib.sweep()
    assert leftovers(lib.root) == [".app.yaml.0123abcd.tmp"]


# ----------------------------------------------------------------------------- kill -9

# The child saves one app over and over, version after version (`updated` = its number), and
# prints `saved N` after each. It may be told to stop dead inside save number K at one point of
# the write (half the temp file written, all of it written, renamed) by waiting on its stdin:
# the parent then kills it there, so every dangerous moment is hit for certain, not by luck.
CHILD = r"""
import os, stat, sys
from dataclasses import replace
from app_samples import big
from episodic_cli.store.library import Library

root, point, target = sys.argv[1], sys.argv[2], int(sys.argv[3])
current = 0
real_fdopen, real_fsync, real_replace = os.fdopen, os.fsync, os.replace

def pause(here):
    if here == point and current == target:
        print("paused", flush=True)
        sys.stdin.readline()

class HalfThenPause:
    def __init__(self, f): self.f = f
    def __enter__(self): return self
    def __exit__(self, *exc): return self.f.__exit__(*exc)
    def __getattr__(self, name): return getattr(self.f, name)
    def write(self, data):
        self.f.write(data[: len(data) // 2]); self.f.flush(); pause("half")
        return self.f.write(data[len(data) // 2 :])

def fdopen(fd, *args, **kwargs):
    return HalfThenPause(real_fdopen(fd, *args, **kwargs))

def fsync(fd):
    if not stat.S_ISDIR(os.fstat(fd).st_mode):  # the temp file's fsync, not the folder's
        pause("written")
    return real_fsync(fd)

def replace_file(src, dst):
    real_replace(src, dst); pause("renamed")

os.fdopen, os.fsync, os.replace = fdopen, fsync, replace_file
library, app = Library(root), big(cycles=3)
print("ready", flush=True)
while True:
    current += 1
    library.save(replace(app, updated=str(current)))
    print(f"saved {current}", flush=True)
"""

POINTS = ("half", "written", "renamed", "timer", "after")


def kill_child(root: Path, point: str, target: int, rng: random.Random) -> int:
    """Start a saving child, SIGKILL it at `point` in save `target`; return its last saved N."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("EPISODIC_")}
    env["PYTHONPATH"] = os.pathsep.join([str(TESTS), env.get("PYTHONPATH", "")])
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(root), point, str(target)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    assert child.stdout is not None
    try:
        assert child.stdout.readline() == "ready\n", child.stderr.read() if child.stderr else ""
        if point == "timer":
            # A truly random moment: wait on the child for a random time, then kill it.
            with pytest.raises(subprocess.TimeoutExpired):
                child.wait(timeout=rng.uniform(0.0, 0.3))
        else:
            want = "paused\n" if point != "after" else f"saved {target}\n"
            while (got := child.stdout.readline()) != want:
                assert got.startswith("saved"), f"child said {got!r}"
        child.send_signal(signal.SIGKILL)
        out, _ = child.communicate(timeout=30)
    finally:
        child.kill()
        child.wait()
    assert child.returncode == -signal.SIGKILL
    saved = [int(w.split()[1]) for w in out.splitlines() if w.startswith("saved")]
    return max(saved, default=target - 1 if point != "timer" else 0)


@pytest.mark.slow
@pytest.mark.skipif(sys.platform == "win32", reason="SIGKILL is POSIX")
def test_kill_minus_nine_never_breaks_the_library(lib: Library) -> None:
    """SIGKILL at any moment of a save leaves the old or the new app; a sweep clears the rest."""
    rng = random.Random(7)
    base = big(cycles=3)
    lib.save(replace(base, updated="0"))
    cut_short = 0
    for n in range(20):
        point, target = POINTS[n % len(POINTS)], rng.randint(1, 3)
        before = set(leftovers(lib.root))
        last = kill_child(lib.root, point, target, rng)
        loaded = lib.load("big")
        version = int(loaded.updated)
        # Old or new: the last finished save, or the one that was cut short by the kill.
        assert version in (last, last + 1), (point, target, last, version)
        assert app_to_yaml(loaded) == app_to_yaml(replace(base, updated=str(version)))
        cut_short += bool(set(leftovers(lib.root)) - before)
        lib.save(replace(base, updated="0"))  # the next child counts from 1 again
    assert cut_short >= 8  # every "half" and "written" kill leaves one: the kills hit mid-write
    lib.sweep(older_than=0)
    assert leftovers(lib.root) == [] and [s.ok for s in lib.list()] == [True]
