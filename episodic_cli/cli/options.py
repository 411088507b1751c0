"""Checks for the command line's numeric and name options: a bad value is a usage error.

Each check is a Typer callback: a value out of range, infinite or NaN stops the command before
it does anything, with exit code 2 and the allowed range in the message, never a traceback
from deep inside a run. The options and arguments several commands share are declared here
once. This module is on the CLI's start path: it imports only typer and completion.py.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Annotated

import typer

from episodic_cli.cli.completion import app_names

MAX_SIM_TIME_S = 1_000_000.0  # about 11.6 days of simulated time
MAX_PARTS = 1_000_000
# A seed travels as a JSON number between a served cell and its client; beyond 2**53 - 1 a
# JSON reader may round it, and the two ends would then simulate different worlds.
MAX_SEED = 2**53 - 1


def seconds_in(option: str, low: float, high: float) -> Callable[[float | None], float | None]:
    """A callback accepting a finite number of seconds with low < value <= high."""

    def check(value: float | None) -> float | None:
        if value is not None and not (math.isfinite(value) and low < value <= high):
            raise typer.BadParameter(
                f"must be a finite number of seconds, more than {low:g} and at most {high:.0f}; "
                f"got {value!r}",
                param_hint=option,
            )
        return value

    return check


def whole_in(option: str, low: int, high: int) -> Callable[[int | None], int | None]:
    """A callback accepting an integer from low to high (both included)."""

    def check(value: int | None) -> int | None:
        if value is not None and not low <= value <= high:
            raise typer.BadParameter(
                f"must be a whole number from {low} to {high}; got {value}", param_hint=option
            )
        return value

    return check


def app_name(value: str | None) -> str | None:
    """A callback for --app: the name is checked before any file is read or written."""
    if value is None:
        return None
    from episodic_cli.store.library import LibraryError, check_name

    try:
        return check_name(value)
    except LibraryError as exc:
        raise typer.BadParameter(str(exc)) from None


# Every command that reads or writes apps takes the same --library.
LibraryOption = Annotated[
    Path | None,
    typer.Option("--library", metavar="DIR", show_default=False,
                 help="The apps library (default: $EPISODIC_LIBRARY, else ./apps_library)."),
]

# An app of the library, named as a command's argument; Tab offers the library's apps.
AppArgument = Annotated[
    str, typer.Argument(metavar="APP", help="The app's name.", show_default=False,
                        autocompletion=app_names),
]

OutputOption = Annotated[
    Path | None,
    typer.Option("--output", "-o", metavar="FILE", help="Write to FILE instead of stdout.",
                 show_default=False),
]

SeedOpt = Annotated[
    int,
    typer.Option(
        "--seed",
        help=f"Seed of the simulation, from -{MAX_SEED} to {MAX_SEED}.",
        callback=whole_in("--seed", -MAX_SEED, MAX_SEED),
    ),
]
