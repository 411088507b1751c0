"""Crash-safe file writes: a reader sees the old file or the new one, never half of either.

The new content goes to a temp file in the same folder (os.replace is only atomic within one
file system), is flushed to disk, then renamed over the target; the folder is synced so the
rename itself survives a power cut. A process killed mid-write leaves a hidden temp file, which
`sweep_temp_files` removes at the next start.
"""

from __future__ import annotations

import contextlib
import os
import re
import stat
import time
from pathlib import Path

# `.{name}.{8 hex digits}.tmp`: specific enough that a sweep never deletes someone else's file.
_TEMP_NAME = re.compile(r"^\..+\.[0-9a-f]{8}\.tmp$")

StrPath = str | os.PathLike[str]


def atomic_write_text(path: StrPath, text: str, encoding: str = "utf-8") -> None:
    """Replace a file's content with text, atomically."""
    # Encoding up front: no newline translation, and a bad character fails before any temp file.
    atomic_write_bytes(path, text.encode(encoding))


def atomic_write_bytes(path: StrPath, data: bytes) -> None:
    """Replace a file's content with bytes, atomically."""
    target = Path(path)
    folder = target.parent
    # os.urandom is what secrets.token_hex reads; importing secrets (hmac, hashlib, random)
    # would cost every command a few ms for these 8 hex digits.
    temp = folder / f".{target.name}.{os.urandom(4).hex()}.tmp"
    # 0o666 lets the umask decide, as for any new file (mkstemp would force 0o600).
    fd = os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        _keep_mode(target, temp)
        os.replace(temp, target)
    except BaseException:
        # BaseException too: a Ctrl-C mid-write must not leave the temp file behind.
        with contextlib.suppress(OSError):
            os.unlink(temp)
        raise
    _fsync_folder(folder)


def _keep_mode(target: Path, temp: Path) -> None:
    # Rewriting a file should not change who may read it.
    try:
        mode = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        return
    os.chmod(temp, mode)


def _fsync_folder(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # Windows cannot open a folder; its rename is durable enough
        return
    try:
        os.fsync(fd)
    except OSError:
        pass  # some file systems (and platforms) refuse fsync on a folder
    finally:
        os.close(fd)


def is_temp_file(name: str) -> bool:
    """Tell whether a file name is one of our temp files."""
    return bool(_TEMP_NAME.match(name))


def sweep_temp_files(folder: StrPath, older_than: float = 60.0) -> int:
    """Remove temp files left by interrupted writes under folder; return how many."""
    # The age limit spares the temp file of another episodic process that is writing right now.
    cutoff = time.time() - older_than
    removed = 0
    for root, _dirs, files in os.walk(folder):
        for name in files:
            if not is_temp_file(name):
                continue
            file = Path(root) / name
            try:
                if file.lstat().st_mtime <= cutoff:
                    file.unlink()
                    removed += 1
            except FileNotFoundError:
                continue  # its writer finished (or another sweep got it) meanwhile
    return removed
