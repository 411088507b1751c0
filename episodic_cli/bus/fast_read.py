"""The bus's hottest nested messages, read fast with exactly `parse`'s strictness.

A run-ahead answer (remote/ahead_frames.py) holds hundreds of changes and commands, each of
them hostile input. `parse` reads each through its generic steps (version, type, the fields
named, the dataclass's own checks); a run's answers cost the client milliseconds that way.
Each reader here accepts only a wire dict that `parse` accepts as it is — exactly its keys,
every field of the type and within the bounds its checks demand, names the name checks
accept — and builds the equal message without the generic steps. For anything else it answers
None, and the caller then parses the input, which accepts it or refuses it with its own
reason: a malformed frame is refused with the same error as before
(tests/test_remote_fast_read.py compares both ways on mutated answers).
"""

from __future__ import annotations

from typing import Any, TypeVar

from episodic_cli.bus.messages import VERSION, CommandMsg, Message, StateChanged, wire_keys
from episodic_cli.bus.wire import MAX_INT, BadMessage, is_element, is_name, plain

M = TypeVar("M", bound=Message)


def _built(cls: type[M], values: dict[str, Any]) -> M:
    """A message of values checked already (its __post_init__ would check them again)."""
    msg = object.__new__(cls)
    msg.__dict__.update(values)
    return msg


def read_state_changed(d: Any) -> StateChanged | None:
    """`parse(d)` for a certainly valid state_changed wire dict, else None (see above)."""
    if type(d) is not dict or d.keys() != wire_keys(StateChanged):
        return None
    v, tick, cause, command = d["v"], d["tick"], d["cause"], d["command"]
    if (type(v) is int and v == VERSION and d["type"] == "state_changed"
            and is_element(d["element"]) and is_name(d["src"]) and is_name(d["dst"])
            and type(d["active"]) is bool and type(tick) is int and 0 <= tick <= MAX_INT
            and type(cause) is str and len(cause) <= 200
            and (command is None or is_name(command))):
        return _built(StateChanged, {"element": d["element"], "src": d["src"], "dst": d["dst"],
                                     "active": d["active"], "tick": tick, "cause": cause,
                                     "command": command})
    return None


def read_command(d: Any) -> CommandMsg | None:
    """`parse(d)` for a certainly valid command wire dict, else None (see above)."""
    if type(d) is not dict or d.keys() != wire_keys(CommandMsg):
        return None
    v, args = d["v"], d["args"]
    if not (type(v) is int and v == VERSION and d["type"] == "command" and is_name(d["id"])
            and is_element(d["element"]) and is_name(d["name"]) and is_name(d["by"])
            and type(args) is dict):
        return None
    try:
        args = plain(args, "command.args")
    except BadMessage:
        return None
    return _built(CommandMsg, {"id": d["id"], "element": d["element"], "name": d["name"],
                               "args": args, "by": d["by"]})
