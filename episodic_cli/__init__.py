"""episodic: teach a robot work cell a whole task from one demonstration."""

from typing import Any

__version__ = "0.1.0"

__all__ = ["__version__", "hookimpl"]


def __getattr__(name: str) -> Any:
    # pluggy (and importlib.metadata behind it) is imported only when a plugin asks for the
    # marker, so `episodic --help` does not pay for it.
    if name == "hookimpl":
        from episodic_cli.hookspecs import hookimpl

        return hookimpl
    raise AttributeError(name)
