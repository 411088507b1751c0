"""Where a broker URL comes from, and how it is shown: never with its password.

A URL on the command line (`--broker amqp://user:pass@host/`) is visible to every user of the
machine in `ps`, so episodic also takes it from the environment (`EPISODIC_BROKER_URL`) or from
a file only its owner can read (`--broker-url-file FILE`). Wherever a URL is printed or logged
it goes through `redact` (episodic_cli/bus/url.py, since the bus names URLs too), and
`RedactingFilter` does the same for every log record, pika's included, since a library's
message may quote what it was given.

Only the standard library is imported here: this is on the CLI's start path.
"""

from __future__ import annotations

import logging
import os
import stat
from pathlib import Path

# the redaction itself is the bus's (it names URLs in its own errors); re-exported here
from episodic_cli.bus.url import HIDDEN, password_of, redact, scrub

__all__ = ["ENV", "HIDDEN", "MAX_FILE_BYTES", "BrokerUrlError", "RedactingFilter", "choose",
           "log_to_stderr_redacted", "password_of", "read_url_file", "redact", "scrub"]

ENV = "EPISODIC_BROKER_URL"
MAX_FILE_BYTES = 4096  # a URL, not a document: a bigger file is a mistake, not read whole


class BrokerUrlError(Exception):
    """A broker URL file that cannot be used: missing, readable by others, empty, too big."""


def read_url_file(path: Path) -> str:
    """The URL in `path`: one line, in a regular file that neither group nor others can read."""
    try:
        st = path.stat()
    except OSError as exc:
        raise BrokerUrlError(f"{path}: cannot read the broker URL file: {exc.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        raise BrokerUrlError(f"{path}: the broker URL file is not a regular file")
    if os.name == "posix" and st.st_mode & 0o077:
        raise BrokerUrlError(
            f"{path}: the broker URL file may be read by others (mode "
            f"{stat.S_IMODE(st.st_mode):03o}); make it private: chmod 600 {path}"
        )
    if st.st_size > MAX_FILE_BYTES:
        raise BrokerUrlError(f"{path}: a broker URL file holds one URL (at most "
                             f"{MAX_FILE_BYTES} bytes), this one is {st.st_size} bytes")
    try:
        with path.open("rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise BrokerUrlError(f"{path}: cannot read the broker URL file: {exc.strerror}") from None
    try:
        lines = [line.strip() for line in raw.decode("utf-8").splitlines() if line.strip()]
    except UnicodeDecodeError:
        raise BrokerUrlError(f"{path}: the broker URL file is not UTF-8 text") from None
    if len(lines) != 1:
        raise BrokerUrlError(f"{path}: expected one line with the broker URL, "
                             f"found {len(lines)}")
    return lines[0]


class RedactingFilter(logging.Filter):
    """Takes the password of `url` out of every record before a handler formats it.

    Tracebacks of expected faults (pika's connection errors) are dropped from the record: the
    command says what went wrong in one line, and a traceback could quote the URL's pieces."""

    def __init__(self, url: str | None) -> None:
        super().__init__()
        self.url = url

    def filter(self, record: logging.LogRecord) -> bool:
        record.msg = scrub(record.getMessage(), self.url)
        record.args = None
        record.exc_info = None
        record.exc_text = None
        return True


def log_to_stderr_redacted(url: str | None) -> None:
    """Warnings of episodic and pika to stderr, each record with the URL's password taken out."""
    import sys

    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(asctime)s %(name)s %(levelname)s %(message)s"))
    handler.addFilter(RedactingFilter(url))
    root = logging.getLogger()
    for old in list(root.handlers):
        if isinstance(old, logging.StreamHandler) and getattr(old, "stream", None) is sys.stderr:
            root.removeHandler(old)
    root.addHandler(handler)
    root.setLevel(logging.WARNING)
    # pika logs every failed connection attempt at ERROR with its traceback; the command says
    # the same thing once, in a sentence
    logging.getLogger("pika").setLevel(logging.CRITICAL)


def choose(option: str | None, url_file: Path | None, env: str | None = None) -> str | None:
    """The URL from `--broker` or `--broker-url-file` (not both), else from $EPISODIC_BROKER_URL.

    An option beats the variable, as a command line beats the environment everywhere."""
    if option is not None and url_file is not None:
        raise BrokerUrlError("give the broker as --broker URL or --broker-url-file FILE, not both")
    if url_file is not None:
        return read_url_file(url_file)
    return option or env or None
