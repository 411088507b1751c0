"""`run_ahead`: run this executor on the served world for a stretch, and say what it did.

Lock-step costs a round trip per executor decision (remote/messages.py). A headless run needs
none of them to be asked: its executor is deterministic, and so is the world. So the client
sends the ASM and its executor's state, and the served cell runs a stand-in of it on the world,
tick for tick as a run in process would, for at most `ticks` ticks: until the executor stops,
finishes, or the stretch fills one answer. The answer is a `cell_update` whose frames hold the
executor's ticks and commands among the changes (ahead_frames.py), which the client replays
through its own executor: it must give exactly the commands the stand-in gave.

`version` is the client's episodic version: a cell serving another version refuses (the client
then drives in lock-step), because the stand-in must be the same executor as the client's.

The ASM goes once (bus protocol version 2): every request names it by `asm_id`, its digest
(`asm_digest`), and carries it in `asm` only when the served cell may not have it yet — the
first stretch a client runs on a world, and the first after the ASM changed (a fix learnt at an
exception). The served cell checks that the ASM it is sent has that digest, and refuses a
request naming an ASM it does not have, saying so.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from episodic_cli.bus.messages import Message, register
from episodic_cli.bus.wire import (
    BadMessage,
    check_int,
    check_name,
    check_text,
    fail,
    is_element,
    is_name,
    is_number,
)
from episodic_cli.remote.checks import keep, obj, quiet_pair, seq, target_key, xy
from episodic_cli.remote.messages import MAX_TICKS

MAX_AHEAD_TICKS = MAX_TICKS  # a run-ahead stretch is bounded as a step_until is
STATUSES = ("init", "running")  # only a running (or waiting) executor is run ahead
_FLAGS = ("done", "dirty", "cmd_done", "detoured")
DIGEST = "sha256:"  # how an asm_id starts
_STATE_KEYS = sorted(("status", "current", "entered_tick", "deadline", "last_target",
                      "allowed_extra", "speed", "parts_goal", *_FLAGS))


@register
@dataclass(frozen=True)
class RunAhead(Message):
    """See the module docstring. `executor` is `run.run_ahead.snapshot(executor)`; `asm` the
    ASM as an app file has it (store/app_write.asm_data), or null when the cell has it
    already; `asm_id` its `asm_digest`; `roles` element → role, as the executor takes them;
    `targets` ([element, slot]) as in step_until: resolved into this and later updates."""

    TYPE: ClassVar[str] = "run_ahead"
    ONCE: ClassVar[bool] = True
    id: str
    ticks: int
    executor: Mapping[str, Any]
    asm: Mapping[str, Any] | None
    asm_id: str
    roles: Mapping[str, Any]
    version: str
    targets: list[Any] = ()  # type: ignore[assignment]

    def __post_init__(self) -> None:
        check_name(self, "id")
        check_int(self, "ticks", 1)
        if self.ticks > MAX_AHEAD_TICKS:
            raise fail(self, "ticks", f"at most {MAX_AHEAD_TICKS}")
        check_text(self, "version", limit=64)
        keep(self, "executor", _snapshot(self, obj(self, "executor")))
        if self.asm is not None:
            keep(self, "asm", obj(self, "asm"))
        check_name(self, "asm_id")
        if not self.asm_id.startswith(DIGEST):
            raise fail(self, "asm_id", f"an ASM digest, {DIGEST}<hex>")
        roles = obj(self, "roles")
        if not all(is_element(k) and is_name(v) for k, v in roles.items()):
            raise fail(self, "roles", "element → role")
        keep(self, "roles", roles)
        targets = [target_key(p) for p in seq(self, "targets")]
        if None in targets:
            raise fail(self, "targets", "a list of [element, slot or null]")
        keep(self, "targets", targets)


def asm_digest(data: Mapping[str, Any]) -> str:
    """The name of an ASM on the wire: a digest of its JSON, keys sorted (both ends compute
    it alike, whatever order the keys came in)."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return DIGEST + hashlib.sha256(text.encode()).hexdigest()


def _snapshot(msg: Any, ex: dict[str, Any]) -> dict[str, Any]:
    """The executor's snapshot, checked field by field (restore trusts it)."""
    if sorted(ex) != _STATE_KEYS:
        raise fail(msg, "executor", f"an object with exactly {', '.join(_STATE_KEYS)}")

    def need(ok: bool, key: str, what: str) -> None:
        if not ok:
            raise BadMessage(f"run_ahead: executor.{key} must be {what}")

    need(ex["status"] in STATUSES, "status", " or ".join(STATUSES))
    need(ex["current"] is None or is_name(ex["current"]), "current", "a state id or null")
    for key in _FLAGS:
        need(isinstance(ex[key], bool), key, "true or false")
    for key in ("entered_tick", "deadline"):
        need(type(ex[key]) is int and 0 <= ex[key] <= 2**53, key, "a tick")
    last = ex["last_target"]
    need(last is None or xy(last) is not None, "last_target", "[x, y] or null")
    speed, goal = ex["speed"], ex["parts_goal"]
    need(speed is None or (is_number(speed) and 0 < speed <= 1e4), "speed", "mm/s or null")
    need(goal is None or (type(goal) is int and 0 <= goal <= 2**53), "parts_goal",
         "a count or null")
    extra = ex["allowed_extra"]
    need(isinstance(extra, Mapping) and len(extra) <= 512 and all(
        is_name(k) and isinstance(v, list) and len(v) <= 512
        and all(quiet_pair(p) is not None and "*" not in p for p in v)
        for k, v in extra.items()), "allowed_extra", "state id → [[element, state], …]")
    if ex["status"] == "running":
        need(ex["current"] is not None, "current", "a state id while running")
    return {**ex, "allowed_extra": {k: [list(p) for p in v] for k, v in extra.items()}}

