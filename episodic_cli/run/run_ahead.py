"""The executor as plain data, for running it ahead elsewhere and taking it up again.

A served cell runs a stand-in of a remote run's executor on its world for a stretch
(remote/stand_in.py) from a `snapshot`; the client replays what the stand-in did through its own
executor and checks, after every tick, that both reached the same `decision_state`
(`decision_crc`; remote/ahead_replay.py). A run held by a lost bus resumes from a snapshot too.
"""

from __future__ import annotations

import json
import zlib
from collections.abc import Mapping
from typing import Any

from episodic_cli.run.executor import Executor

# what Executor.decision_key() holds, in its order
DECISION_FIELDS = ("status", "current", "done", "entered_tick", "deadline", "dirty", "cmd_done",
                   "detoured", "last_target")


def snapshot(ex: Executor) -> dict[str, Any]:
    """Everything `tick()` and `on_event` decide on, besides the ASM and the cell, as plain
    data: `restore` on an executor of the same ASM makes it act the same from here."""
    return {
        **decision_state(ex),
        "allowed_extra": {k: sorted([e, s] for e, s in v)
                          for k, v in sorted(ex.allowed_extra.items())},
        "speed": ex.speed,
        "parts_goal": ex.parts_goal,
    }


def decision_state(ex: Executor) -> dict[str, Any]:
    """The part of `snapshot` a tick or an event changes (`Executor.decision_key`, by name)."""
    state = dict(zip(DECISION_FIELDS, ex.decision_key(), strict=True))
    state["status"] = str(state["status"])  # plain, as the wire and a message show it
    last = state["last_target"]
    state["last_target"] = None if last is None else list(last)
    return state


def decision_crc(state: Mapping[str, Any]) -> int:
    """The checksum both ends take of `decision_state`."""
    return zlib.crc32(json.dumps(state, sort_keys=True).encode())


def restore(ex: Executor, data: Mapping[str, Any]) -> None:
    """Take up a `snapshot` (of a running or waiting executor: no exception)."""
    if data["current"] is not None and data["current"] not in ex.by_id:
        raise ValueError(f"no state {data['current']!r} in this ASM")
    last = data["last_target"]
    key = tuple(data[f] for f in DECISION_FIELDS[:-1])
    ex.allowed_extra = {k: {(e, s) for e, s in v} for k, v in data["allowed_extra"].items()}
    ex.speed, ex.parts_goal = data["speed"], data["parts_goal"]
    ex.take_up((*key, None if last is None else (float(last[0]), float(last[1]))))
