"""The errors a file reader raises, at 1-based line and column, and the collector of several.

Every reader of the store reports a problem as a FileError, which the CLI prints as
`path:line:col: message`, or several at once as FileErrors (sorted by position), gathered with
Problems so that a person fixes a file in one go instead of one complaint per run.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any, TypeVar

T = TypeVar("T")


class FileError(Exception):
    """One problem in a file, at a 1-based line and column."""

    def __init__(self, path: str, line: int, col: int, message: str) -> None:
        # Passing every field to Exception keeps the error picklable (multiprocessing).
        super().__init__(path, line, col, message)
        self.path = path
        self.line = line
        self.col = col
        self.message = message

    def __str__(self) -> str:
        return f"{self.path}:{self.line}:{self.col}: {self.message}"


class FileErrors(Exception):
    """Several problems found at once, sorted by position; str() gives one per line."""

    def __init__(self, errors: Iterable[FileError]) -> None:
        ordered = sorted(errors, key=lambda e: (e.path, e.line, e.col))
        if not ordered:
            raise ValueError("FileErrors needs at least one FileError")
        super().__init__(ordered)
        self.errors: list[FileError] = ordered

    def __str__(self) -> str:
        return "\n".join(str(e) for e in self.errors)


class Problems:
    """Collects FileErrors so that every problem of a file is reported at once."""

    def __init__(self, initial: Iterable[FileError] = ()) -> None:
        self.errors: list[FileError] = list(initial)

    def __bool__(self) -> bool:
        return bool(self.errors)

    def add(self, error: FileError | FileErrors) -> None:
        """Record one error, or every error of a FileErrors."""
        self.errors.extend(error.errors if isinstance(error, FileErrors) else [error])

    def attempt(self, check: Callable[..., T], *args: Any) -> T | None:
        """Run a check; on FileError(s) record them and return None."""
        try:
            return check(*args)
        except (FileError, FileErrors) as err:
            self.add(err)
            return None

    def raise_if_any(self) -> None:
        """Raise FileErrors holding everything recorded so far, if anything was."""
        if self.errors:
            raise FileErrors(self.errors)
