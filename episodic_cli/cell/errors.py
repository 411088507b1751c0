"""The error a cell raises when it cannot be set up, whatever backs it (the sim, hardware)."""

from __future__ import annotations


class SimError(Exception):
    """A cell cannot be simulated (a kind without a bridge, a bridge that fails to load, an
    element its plugin cannot set up); `element` names the cell entry at fault, if one is,
    and `where` its place in the cell file: (path, line, column)."""

    def __init__(self, message: str, element: str | None = None,
                 where: tuple[str, int, int] | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.element = element
        self.where = where

    def located(self) -> str:
        """`path:line:col: element 'x' cannot be set up: …`, as a cell file's error reads."""
        if self.where is None or self.element is None:
            return f"the cell cannot be simulated: {self.message}"
        path, line, col = self.where
        return f"{path}:{line}:{col}: element {self.element!r} cannot be set up: {self.message}"
