"""Field checks for the cell protocol's messages (remote/messages.py), kept apart so that the
messages read as a schema.

Each check walks a field once and returns a plain copy (lists, not tuples), so that a message
equals its round trip, or None when the value is not what the field holds. They are on the hot
path — every step of a served cell is answered with an update — so they test types directly.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from episodic_cli.bus.fast_read import read_command, read_state_changed
from episodic_cli.bus.messages import CommandMsg, StateChanged, parse
from episodic_cli.bus.wire import BadMessage, fail, is_element, is_name, is_number

MAX_ITEMS = 512  # entries in a list or map field
ANY = "*"
_KEY_SETS: dict[tuple[str, ...], frozenset[str]] = {}


def is_map(value: Any) -> bool:
    """`isinstance(value, Mapping)`, a JSON object (a dict) answered without the ABC's look-up."""
    return type(value) is dict or isinstance(value, Mapping)


def keyed(value: Any, keys: tuple[str, ...]) -> bool:
    """`isinstance(value, Mapping) and sorted(value) == list(keys)` (`keys` sorted): a dict
    with exactly those keys is answered by one set comparison, anything else as before."""
    if type(value) is dict:
        want = _KEY_SETS.get(keys)
        if want is None:
            want = _KEY_SETS[keys] = frozenset(keys)
        if value.keys() == want:
            return True
    return isinstance(value, Mapping) and sorted(value) == list(keys)




def seq(msg: Any, name: str, limit: int = MAX_ITEMS) -> list[Any]:
    value = getattr(msg, name)
    if not isinstance(value, list | tuple):
        raise fail(msg, name, "a list")
    if len(value) > limit:
        raise BadMessage(f"{msg.TYPE}: {name} has more than {limit} entries")
    return list(value)


def obj(msg: Any, name: str) -> dict[str, Any]:
    value = getattr(msg, name)
    if not isinstance(value, Mapping):
        raise fail(msg, name, "an object")
    if len(value) > MAX_ITEMS:
        raise BadMessage(f"{msg.TYPE}: {name} has more than {MAX_ITEMS} entries")
    return dict(value)


def keep(msg: Any, name: str, value: Any) -> None:
    object.__setattr__(msg, name, value)


def xy(value: Any) -> list[float] | None:
    if isinstance(value, list | tuple) and len(value) == 2 and all(map(is_number, value)):
        return [value[0], value[1]]
    return None


def pose(value: Any) -> list[float] | None:
    if isinstance(value, list | tuple) and len(value) == 3 and all(map(is_number, value)):
        return [value[0], value[1], value[2]]
    return None


def names(entry: Any, keys: list[str], test: Any) -> dict[str, str] | None:
    if isinstance(entry, Mapping) and sorted(entry) == keys and all(map(test, entry.values())):
        return dict(entry)
    return None


def quiet_pair(pair: Any) -> list[str] | None:
    if isinstance(pair, list | tuple) and len(pair) == 2 and (
            pair[0] == ANY or is_element(pair[0])) and (pair[1] == ANY or is_name(pair[1])):
        return [pair[0], pair[1]]
    return None


def target_key(pair: Any) -> list[Any] | None:
    if isinstance(pair, list | tuple) and len(pair) == 2 and is_element(pair[0]) and (
            pair[1] is None or is_name(pair[1])):
        return [pair[0], pair[1]]
    return None


def target(t: Any) -> list[Any] | None:
    if not (isinstance(t, list | tuple) and len(t) == 3 and target_key(t[:2])):
        return None
    where = t[2] if isinstance(t[2], str) and len(t[2]) <= 2000 else xy(t[2])
    return None if where is None else [t[0], t[1], where]


def arm_view(a: Any) -> list[Any] | None:
    """[x, y, yaw, busy, reached, refusal, code], checked (an older peer sends no code)."""
    if isinstance(a, list | tuple) and len(a) in (6, 7) and pose(a[:3]) is not None and isinstance(
            a[3], bool) and isinstance(a[4], bool) and (a[5] is None or (
            isinstance(a[5], str) and len(a[5]) <= 2000)) and (
            len(a) == 6 or a[6] is None or (isinstance(a[6], str) and is_name(a[6]))):
        return list(a)
    return None


def counts_view(value: Any) -> dict[str, dict[str, int]] | None:
    """container → {result: count}, checked; None when it is not that."""
    if not is_map(value) or len(value) > MAX_ITEMS:
        return None
    out = {}
    for el, counts in value.items():
        ok = is_element(el) and is_map(counts) and all(
            is_name(k) and type(n) is int and 0 <= n <= 2**53 for k, n in counts.items())
        if not ok:
            return None
        out[el] = dict(counts)
    return out


def frame_of(msg: Any, frame: Any) -> tuple[StateChanged | None, Any]:
    """The checked (change, pose) or (None, (tick, poses)) of one frame of a cell_update."""
    if keyed(frame, ("ev", "pose")):
        ev = frame["ev"]
        if not isinstance(ev, StateChanged):  # a StateChanged is valid: it was built so
            try:
                ev = read_state_changed(ev) or parse(ev)
            except BadMessage as e:
                raise BadMessage(f"cell_update: a frame's change: {e.reason}") from None
        at = None if frame["pose"] is None else pose(frame["pose"])
        if isinstance(ev, StateChanged) and (at is not None or frame["pose"] is None):
            return ev, at
    elif keyed(frame, ("poses", "tick")):
        tick, poses = frame["tick"], frame["poses"]
        if type(tick) is int and 0 <= tick <= 2**53 and isinstance(poses, Mapping):
            copy = {a: pose(p) for a, p in poses.items()}
            if all(is_element(a) and p is not None for a, p in copy.items()):
                return None, (tick, copy)
    raise fail(msg, "frames", "{ev, pose} changes and {tick, poses} samples")


def plain_frame(frame: Mapping[str, Any]) -> dict[str, Any]:
    """The frame as JSON (checked by `frame_of` already): lists for poses."""
    if "ev" in frame:
        at, ev = frame["pose"], frame["ev"]
        return {"ev": ev.to_json() if isinstance(ev, StateChanged) else dict(ev),
                "pose": None if at is None else list(at)}
    return {"tick": frame["tick"], "poses": {a: list(p) for a, p in frame["poses"].items()}}


def carried_command(value: Any) -> CommandMsg | None:
    """A command message carried inside another message, checked as if it came on its own."""
    if isinstance(value, CommandMsg):
        return value
    try:
        msg = read_command(value) or parse(value)
    except BadMessage:
        return None
    return msg if isinstance(msg, CommandMsg) else None
