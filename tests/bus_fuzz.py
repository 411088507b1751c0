"""Sample messages and a seeded fuzz-input generator, shared by the bus tests."""

from __future__ import annotations

import json
import math
import random
from typing import Any

from episodic_cli.bus.messages import (
    CommandMsg,
    CommandReply,
    Message,
    OperatorAnswer,
    StateChanged,
    StepDone,
    StepRequest,
    message_types,
)
from episodic_cli.remote.ahead_frames import CheckMark, CmdMark, ExecMark, View
from episodic_cli.remote.ahead_messages import RunAhead, asm_digest
from episodic_cli.remote.heartbeat import Alive
from episodic_cli.remote.lease import LeaseReply, LeaseRequest
from episodic_cli.remote.messages import (
    CellHello,
    CellInfo,
    CellUpdate,
    LeadRequest,
    Shutdown,
    StepUntil,
    event_frame,
    sample_frame,
)

SAMPLES: list[Message] = [
    StateChanged("yumi.left_gripper", "closing", "holding", True, 812, "sim", None),
    StateChanged("tester", "testing", "done_good", True, 4000, "observed", "report"),
    CommandMsg("exec-17", "yumi.left_arm", "move_to", {"target": [310.5, 120.0], "via": []}),
    CommandMsg("op-3", "outfeed_good", "unload", {}, "operator"),
    CommandReply("exec-17", True, None),
    CommandReply("exec-18", False, "tester: close_door is not valid in closed"),
    OperatorAnswer("continue", "s12"),
    OperatorAnswer("learn", "s3"),
    StepRequest("step-1", 5),
    StepDone("step-1", 905),
    CellHello("hello-1", True, 7),
    CellInfo(
        "hello-1", "machine_tending", 7, 0, 0.01,
        {"tester": {"kind": "test_machine", "machine": "test_machine", "state": "machine_empty"}},
        {"yumi.left_arm": {"robot": "yumi", "side": "left", "gripper": "yumi.left_gripper"}},
        ["tester"],
    ),
    StepUntil(
        "step-2", 1000, True, [["infeed", "*"], ["*", "moving"]], [["good", "next_free"]], 5,
        [CommandMsg("exec-19", "tester", "close_door")], [["tester", "*"]],
    ),
    LeadRequest("lead-1", "yumi.left_arm", "jog_to", [310.0, 120.5], 100.0),
    Shutdown("bye-1", "tests are done"),
    Alive("machine_tending", "s0123456789ab", 41),
    LeaseRequest("k0123456789abcdef0123456789abcdef:1", "take", "ana@cell-pc pid 4242"),
    LeaseReply("k0123456789abcdef0123456789abcdef:1", False,
               "cell 'machine_tending' is leased to bo@pc2", "bo@pc2", 10.0, 0.5,
               "s0123456789ab"),
    CellUpdate(
        "step-2", True, None, 812,
        [
            event_frame(
                StateChanged("yumi.left_arm", "moving", "standstill", False, 811), (1, 2, 3)
            ),
            sample_frame(810, {"yumi.left_arm": (300.0, 118.25, -45.0)}),
        ],
        {"yumi.left_arm": [300.0, 118.25, -45.0, False, True, None]},
        {"good": {"positive": 1, "negative": 0, "untested": 0}},
        [["good", "next_free", [640.0, 350.0]], ["infeed", "next_part", "infeed is empty"]],
    ),
    CellUpdate("cmd-9", False, "tester: start_test is not valid in machine_empty", 3,
               answers={"exec-19": "tester: close_door is not valid in machine_empty"}),
    RunAhead(
        "run-1", 1000,
        {"status": "running", "current": "s2", "done": False, "entered_tick": 400,
         "deadline": 1500, "dirty": True, "cmd_done": False, "detoured": False,
         "last_target": [310.5, 120.0], "allowed_extra": {"s2": [["infeed", "empty"]]},
         "speed": None, "parts_goal": 6},
        {"trigger": ["infeed=full"], "first": "s1", "states": [], "transitions": []},
        asm_digest({"trigger": ["infeed=full"], "first": "s1", "states": [], "transitions": []}),
        {"yumi.left_arm": "robot_arm", "tester": "test_machine"}, "0.1.0",
        [["good", "next_free"]],
    ),
    RunAhead(  # a later stretch: the ASM named by its digest only
        "run-2", 1000,
        {"status": "running", "current": "s2", "done": False, "entered_tick": 400,
         "deadline": 1500, "dirty": True, "cmd_done": False, "detoured": False,
         "last_target": None, "allowed_extra": {}, "speed": 100.0, "parts_goal": None},
        None, "sha256:" + "0" * 64, {}, "0.1.0",
    ),
    CellUpdate(  # a run-ahead answer: ticks and commands among the changes
        "run-1", True, None, 905,
        [
            event_frame(StateChanged("tester", "testing", "done_good", True, 880), None),
            ExecMark(881, View({"yumi.left_arm": [300.0, 118.25, -45.0, False, True, None]}),
                     [CmdMark(CommandMsg("run-1.1", "tester", "open_door"), None,
                              [(StateChanged("tester", "done_good", "opening", False, 881,
                                             "command", "open_door"), None)],
                              View(targets=[["good", "next_free", [640.0, 350.0]]]))],
                     123456),
            CheckMark(654321),
        ],
    ),
]


def valid_wire(msg: Message) -> dict[str, Any]:
    """The decoded JSON object of a message, to mutate."""
    return json.loads(msg.encode())


WORDS = ["v", "type", "id", "element", "args", "tick", "ok", "refusal", "", "é", "\x00", "1"]


def random_json(rng: random.Random, depth: int = 0) -> Any:
    pick = rng.randrange(9 if depth < 4 else 6)
    if pick == 0:
        return None
    if pick == 1:
        return rng.random() < 0.5
    if pick == 2:
        return rng.choice([0, 1, -1, 2**53, 2**64, rng.randrange(-(10**6), 10**6)])
    if pick == 3:
        return rng.choice([0.5, -1e308, 1e-320, math.pi, rng.uniform(-1e6, 1e6)])
    if pick in (4, 5):
        return rng.choice(WORDS + list(message_types()) + ["continue", "yumi.left_arm", "x" * 3000])
    if pick == 6:
        return [random_json(rng, depth + 1) for _ in range(rng.randrange(4))]
    return {rng.choice(WORDS): random_json(rng, depth + 1) for _ in range(rng.randrange(5))}


def mutate_dict(rng: random.Random, wire: dict[str, Any]) -> Any:
    out = dict(wire)
    for _ in range(rng.randint(1, 3)):
        op = rng.randrange(5)
        key = rng.choice(list(out) or ["v"])
        if op == 0:
            out.pop(key, None)
        elif op == 1:
            out[rng.choice(WORDS)] = random_json(rng)
        elif op == 2:
            out[key] = random_json(rng)
        elif op == 3:
            out[key] = rng.choice([float("nan"), float("inf"), (1, 2), {1, 2}, b"raw", object()])
        else:
            return [out] if rng.random() < 0.5 else json.dumps(out, default=repr)
    return out


def mutate_bytes(rng: random.Random, raw: bytes) -> bytes:
    data = bytearray(raw)
    for _ in range(rng.randint(1, 4)):
        i = rng.randrange(len(data) + 1)
        op = rng.randrange(4)
        if op == 0 and data:
            data[min(i, len(data) - 1)] = rng.randrange(256)
        elif op == 1:
            data[i:i] = bytes([rng.randrange(256)])
        elif op == 2:
            del data[i : i + rng.randint(1, 8)]
        else:
            data = data[:i]
    return bytes(data)


def fuzz_inputs(seed: int, n: int, samples: list[Message] = SAMPLES) -> list[Any]:
    """n inputs, a quarter each: random bytes, random JSON, mutated dicts, mutated bytes."""
    rng = random.Random(seed)
    out: list[Any] = []
    for i in range(n):
        sample = samples[i % len(samples)]
        kind = i % 4
        if kind == 0:
            out.append(bytes(rng.randrange(256) for _ in range(rng.randrange(64))))
        elif kind == 1:
            out.append(json.dumps(random_json(rng)).encode())
        elif kind == 2:
            out.append(mutate_dict(rng, valid_wire(sample)))
        else:
            out.append(mutate_bytes(rng, sample.encode()))
    return out
