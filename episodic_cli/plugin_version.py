"""A plugin's declared API_VERSION against the one this episodic provides (episodic_cli.api).

A plugin built for another major version would fail later, at a worse moment, with a less
helpful message: it is refused when loaded, naming both versions.
"""

from __future__ import annotations

import re
import sys
import types

from episodic_cli.api import API_VERSION

# At most 9 digits each: int() refuses more than 4300, and no API reaches a billion.
_VERSION_TEXT = re.compile(r"(\d{1,9})(?:\.(\d{1,9}))?")
_MAX_SHOWN = 60


def _text(value: object, show: object = repr) -> str:
    """A plugin's value in a message: whatever its __repr__ does, short and never raising."""
    try:
        text = str(show(value))  # type: ignore[operator]
    except Exception:  # noqa: BLE001 - a plugin's object: its repr may be anything
        text = f"<{type(value).__name__} that cannot be shown>"
    return text if len(text) <= _MAX_SHOWN else text[: _MAX_SHOWN - 3] + "..."


def parse_api_version(value: object) -> tuple[int, int] | None:
    """(major, minor) of a declared API_VERSION: an int or a "major.minor" string; else None."""
    if isinstance(value, bool):  # bool is an int subclass; True is no version
        return None
    if isinstance(value, int):
        return (value, 0) if 0 <= value < 10**9 else None
    if isinstance(value, str) and len(value) <= _MAX_SHOWN:
        m = _VERSION_TEXT.fullmatch(value.strip())
        if m:
            return (int(m.group(1)), int(m.group(2) or 0))
    return None


def check_api_version(name: str, dist: str, declared: object) -> tuple[str | None, str | None]:
    """(refusal, warning) for a plugin declaring ``declared``; None declared means missing.

    Only the major number must match: a minor bump adds to the API and breaks nobody.
    """
    host = parse_api_version(API_VERSION)
    assert host is not None, "episodic_cli.api.API_VERSION must be an int or 'major.minor'"
    if declared is None:
        return None, f"declares no API_VERSION (this episodic provides plugin API {API_VERSION})"
    got = parse_api_version(declared)
    if got is None:
        return (
            f"plugin {name!r} declares API_VERSION {_text(declared)}: "
            "expected an int or a 'major.minor' string",
            None,
        )
    package = dist if dist != "?" else name
    declared = _text(declared, str)
    if got[0] > host[0]:
        return (
            f"plugin {name!r} was built for plugin API {declared}, this episodic provides API "
            f"{API_VERSION}: upgrade episodic or install an older {package}",
            None,
        )
    if got[0] < host[0]:
        return (
            f"plugin {name!r} was built for plugin API {declared}, this episodic provides API "
            f"{API_VERSION}: upgrade {package} or install an older episodic",
            None,
        )
    if got[1] > host[1]:
        return None, (
            f"built for plugin API {declared}, this episodic provides API {API_VERSION}: "
            "what was added since may be missing (upgrade episodic)"
        )
    return None, None


def declared_api_version(obj: object) -> object:
    """The API_VERSION of a plugin object, or of the module it was defined in; None if none."""
    if hasattr(obj, "API_VERSION"):
        return obj.API_VERSION  # type: ignore[attr-defined]
    if not isinstance(obj, types.ModuleType):
        module = sys.modules.get(getattr(obj, "__module__", "") or "")
        return getattr(module, "API_VERSION", None)
    return None


def shown(declared: object) -> str | None:
    """A declared API_VERSION as `plugins list` shows it; None when none was declared."""
    return None if declared is None else _text(declared, str)
