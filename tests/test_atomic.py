"""Crash-safe writes and the sweep of temp files they may leave behind."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from episodic_cli.store import atomic
from episodic_cli.store.atomic import (
    atomic_write_bytes,
    atomic_write_text,
    is_temp_file,
    sweep_temp_files,
)


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.rglob("*") if is_temp_file(p.name))


def make_stale(path: Path, age: float = 3600.0) -> None:
    path.write_text("half a file")
    old = time.time() - age
    os.utime(path, (old, old))


def test_write_creates_the_file(tmp_path: Path) -> None:
    """atomic_write_text creates a new file with exactly the text given."""
    target = tmp_path / "app.yaml"
    atomic_write_text(target, "a: 1\r\nb: caf\u00e9\n")
    assert target.read_bytes() == "a: 1\r\nb: caf\u00e9\n".encode()


def test_write_replaces_the_file(tmp_path: Path) -> None:
    """A second write replaces the content and leaves no temp file."""
    target = tmp_path / "app.yaml"
    atomic_write_text(target, "old\n")
    atomic_write_text(target, "new\n")
    assert target.read_text() == "new\n" and leftovers(tmp_path) == []


def test_write_bytes(tmp_path: Path) -> None:
    """atomic_write_bytes writes bytes as they are."""
    target = tmp_path / "blob.bin"
    atomic_write_bytes(target, b"\x00\xff\n")
    assert target.read_bytes() == b"\x00\xff\n"


def test_failed_replace_keeps_the_old_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """If the rename fails the old file is intact and no temp file is left."""
    target = tmp_path / "app.yaml"
    target.write_text("old\n")

    def broken_replace(src: object, dst: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic.os, "replace", broken_replace)
    with pytest.raises(OSError):
        atomic_write_text(target, "new\n")
    assert target.read_text() == "old\n" and os.listdir(tmp_path) == ["app.yaml"]


def test_failed_fsync_keeps_the_old_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """If flushing to disk fails mid-write the old file is intact and no temp file is left."""
    target = tmp_path / "app.yaml"
    target.write_text("old\n")

    def broken_fsync(fd: int) -> None:
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(atomic.os, "fsync", broken_fsync)
    with pytest.raises(OSError):
        atomic_write_text(target, "new\n")
    assert target.read_text() == "old\n" and os.listdir(tmp_path) == ["app.yaml"]


def test_unencodable_text_writes_nothing(tmp_path: Path) -> None:
    """Text that cannot be encoded fails before touching the folder."""
    target = tmp_path / "app.yaml"
    target.write_text("old\n")
    with pytest.raises(UnicodeEncodeError):
        atomic_write_text(target, "x\udc80")
    assert target.read_text() == "old\n" and os.listdir(tmp_path) == ["app.yaml"]


def test_write_into_missing_folder_fails_cleanly(tmp_path: Path) -> None:
    """Writing into a folder that does not exist raises and creates nothing."""
    with pytest.raises(FileNotFoundError):
        atomic_write_text(tmp_path / "nope" / "app.yaml", "x")
    assert os.listdir(tmp_path) == []


def test_rewrite_keeps_the_file_mode(tmp_path: Path) -> None:
    """Replacing a file keeps its permission bits."""
    target = tmp_path / "app.yaml"
    target.write_text("old\n")
    target.chmod(0o640)
    atomic_write_text(target, "new\n")
    assert stat.S_IMODE(target.stat().st_mode) == 0o640


def test_temp_file_is_hidden_in_the_same_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The temp file is `.{name}.{random}.tmp` next to the target (rename stays atomic)."""
    seen: list[str] = []
    real_replace = os.replace

    def spy(src: str | os.PathLike[str], dst: str | os.PathLike[str]) -> None:
        seen.append(os.fspath(src))
        real_replace(src, dst)

    monkeypatch.setattr(atomic.os, "replace", spy)
    atomic_write_text(tmp_path / "app.yaml", "x")
    temp = Path(seen[0])
    assert (
        temp.parent == tmp_path and temp.name.startswith(".app.yaml.") and is_temp_file(temp.name)
    )


def test_sweep_removes_stale_temp_files_recursively(tmp_path: Path) -> None:
    """sweep_temp_files removes old temp files in the folder and below and counts them."""
    (tmp_path / "app" / "episodes").mkdir(parents=True)
    make_stale(tmp_path / ".app.yaml.0123abcd.tmp")
    make_stale(tmp_path / "app" / "episodes" / ".1.jsonl.deadbeef.tmp")
    assert sweep_temp_files(tmp_path) == 2 and leftovers(tmp_path) == []


def test_sweep_leaves_other_files_alone(tmp_path: Path) -> None:
    """Files that merely end in .tmp, and real files, survive a sweep."""
    names = ["app.yaml", ".notes.tmp", "x.0123abcd.tmp", ".a.yaml.XYZ12345.tmp"]
    for name in names:
        make_stale(tmp_path / name)
    assert sweep_temp_files(tmp_path) == 0 and sorted(os.listdir(tmp_path)) == sorted(names)


def test_sweep_spares_a_fresh_temp_file(tmp_path: Path) -> None:
    """A temp file younger than the age limit may belong to a running writer: it stays."""
    (tmp_path / ".app.yaml.0123abcd.tmp").write_text("being written")
    assert sweep_temp_files(tmp_path) == 0
    assert sweep_temp_files(tmp_path, older_than=-1) == 1


def test_sweep_of_missing_folder_is_zero(tmp_path: Path) -> None:
    """Sweeping a folder that does not exist removes nothing."""
    assert sweep_temp_files(tmp_path / "nope") == 0


_KILLED_WRITER = """
import os, signal, sys
from episodic_cli.store import atomic
# Die by SIGKILL between the temp file's fsync and the rename: no cleanup code can run.
atomic.os.replace = lambda src, dst: os.kill(os.getpid(), signal.SIGKILL)
atomic.atomic_write_text(sys.argv[1], "new\\n")
"""


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs SIGKILL")
def test_kill_during_write_keeps_old_file_and_sweep_cleans_up(tmp_path: Path) -> None:
    """A writer killed mid-write leaves the old file, and a temp file the sweep removes."""
    target = tmp_path / "app.yaml"
    target.write_text("old\n")
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    child = subprocess.run(
        [sys.executable, "-c", _KILLED_WRITER, str(target)],
        env=env,
        capture_output=True,
        timeout=60,
    )
    assert child.returncode == -signal.SIGKILL, child.stderr.decode()
    assert target.read_text() == "old\n" and len(leftovers(tmp_path)) == 1
    assert sweep_temp_files(tmp_path, older_than=-1) == 1 and os.listdir(tmp_path) == ["app.yaml"]
