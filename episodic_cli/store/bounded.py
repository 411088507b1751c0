"""Reading a file that may be hostile: at most a size limit, and never blocking.

`open(path).read()` on a FIFO waits for a writer forever, on `/dev/zero` fills the memory, and
on a directory raises an error whose text depends on the platform. Every reader of episodic goes
through `read_limited`, which refuses anything but a regular file and reads at most `limit`
bytes, so a wrong path is a message at once.
"""

from __future__ import annotations

import os
import stat
from os import PathLike

_CHUNK = 1 << 20


class ReadRefused(Exception):
    """The file cannot be read as a document; str() says why, for a user."""


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a named pipe (FIFO)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _size(n: int) -> str:
    return f"{n / (1 << 20):.1f} MiB" if n >= 1 << 20 else f"{n} bytes"


def read_limited(path: str | PathLike[str], limit: int) -> bytes:
    """The bytes of a regular file of at most `limit` bytes; anything else is ReadRefused."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except OSError as err:
        raise ReadRefused(f"cannot read file: {err.strerror or err}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise ReadRefused(f"cannot read file: it is {_kind(info.st_mode)}, not a file")
        if info.st_size > limit:
            raise ReadRefused(
                f"cannot read file: it is {_size(info.st_size)}, more than the "
                f"{_size(limit)} episodic reads"
            )
        chunks: list[bytes] = []
        total = 0
        while total <= limit:
            chunk = os.read(fd, min(_CHUNK, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
        if total > limit:  # it grew while we read it
            raise ReadRefused(f"cannot read file: it is more than the {_size(limit)} "
                              "episodic reads")
        return b"".join(chunks)
    except OSError as err:
        raise ReadRefused(f"cannot read file: {err.strerror or err}") from None
    finally:
        os.close(fd)
