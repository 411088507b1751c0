"""The bus's message schema: round trips, strict parsing, and a fuzz that nothing escapes."""

from __future__ import annotations

import subprocess
import sys
from typing import Any

import pytest
from bus_fuzz import SAMPLES, fuzz_inputs, valid_wire

from episodic_cli.bus.messages import (
    MAX_BYTES,
    VERSION,
    BadMessage,
    BadVersion,
    CommandMsg,
    Message,
    StateChanged,
    message_types,
    parse,
    register,
)
from episodic_cli.model.element import ChangeEvent, Command


@pytest.mark.parametrize("msg", SAMPLES, ids=lambda m: m.TYPE)
def test_every_type_survives_a_round_trip(msg: Message) -> None:
    """Encoding a message and parsing it back gives an equal message."""
    assert parse(msg.encode()) == msg


def test_every_type_has_a_sample() -> None:
    """The samples above cover every registered message type."""
    assert {m.TYPE for m in SAMPLES} == set(message_types())


def test_parse_takes_bytes_text_and_dicts_alike() -> None:
    """Bytes, str and an already decoded dict of the same message parse to the same value."""
    msg = SAMPLES[2]
    assert parse(msg.encode()) == parse(msg.encode().decode()) == parse(valid_wire(msg)) == msg


def test_wire_form_is_versioned_and_typed() -> None:
    """Every encoded message starts with its version and type."""
    wire = valid_wire(SAMPLES[0])
    assert (wire["v"], wire["type"]) == (VERSION, "state_changed")


def test_change_event_converts_both_ways() -> None:
    """A model ChangeEvent becomes a state_changed message and comes back equal."""
    ev = ChangeEvent(7, "tester", "open", "closed", False, "command", "close_door")
    assert StateChanged.from_event(ev).to_event() == ev


def test_command_converts_both_ways() -> None:
    """A model Command becomes a command message with an id and comes back equal."""
    cmd = Command("yumi.right_arm", "move_to", {"target": [1.0, 2.0]}, "executor")
    msg = CommandMsg.from_command(cmd, "c-1")
    assert (msg.id, msg.to_command()) == ("c-1", cmd)


def test_command_args_are_copied_as_plain_json() -> None:
    """Tuples in args become lists and later changes to the caller's dict do not leak in."""
    args: dict[str, Any] = {"target": (1.0, 2.0)}
    msg = CommandMsg("c", "tester", "go", args)
    args["target"] = "changed"
    assert msg.args == {"target": [1.0, 2.0]} and parse(msg.encode()) == msg


STEP = valid_wire(next(m for m in SAMPLES if m.TYPE == "step_until"))
AHEAD = valid_wire(next(m for m in SAMPLES if m.TYPE == "run_ahead"))
RAN = valid_wire(next(m for m in SAMPLES if m.TYPE == "cell_update" and m.id == "run-1"))
TICK = RAN["frames"][1]
CMD = TICK["cmds"][0]


def ran(*frames: Any) -> dict[str, Any]:
    """The run-ahead answer sample with other frames."""
    return {**RAN, "frames": list(frames)}


def nested(depth: int) -> dict[str, Any]:
    """A cmd frame with commands given on its changes, `depth` levels down."""
    frame = CMD
    for _ in range(depth):
        frame = {**CMD, "frames": [frame]}
    return frame

REJECTIONS: list[tuple[str, Any, str]] = [
    ("not json", b"{nope", "not JSON"),
    ("not utf-8", b'{"v": 1, "type": "\xff"}', "not UTF-8"),
    ("a list", b"[1, 2]", "JSON object"),
    ("no version", {"type": "step_done", "id": "a", "tick": 1}, "version"),
    ("version as bool", {"v": True, "type": "step_done", "id": "a", "tick": 1}, "version"),
    ("future version", {"v": VERSION + 1, "type": "step_done", "id": "a", "tick": 1},
     "unsupported"),
    ("unknown type", {"v": VERSION, "type": "tick", "tick": 1}, "unknown message type"),
    ("extra field", {"v": VERSION, "type": "step_done", "id": "a", "tick": 1, "x": 0},
     "unknown field"),
    ("missing field", {"v": VERSION, "type": "step_done", "id": "a"}, "missing field"),
    ("bool tick", {"v": VERSION, "type": "step_done", "id": "a", "tick": True}, "tick"),
    ("negative tick", {"v": VERSION, "type": "step_done", "id": "a", "tick": -1}, "tick"),
    ("float tick", {"v": VERSION, "type": "step_done", "id": "a", "tick": 1.0}, "tick"),
    ("NaN", b'{"v":1,"type":"step_done","id":"a","tick":NaN}', "NaN"),
    ("duplicate key", b'{"v":1,"v":1,"type":"step_done","id":"a","tick":1}', "duplicate"),
    ("deep nesting", b"[" * MAX_BYTES + b"]" * MAX_BYTES, "larger than"),
    ("deep but small", b"[" * 20_000, "not JSON"),
    ("too large", b" " * (MAX_BYTES + 1), "larger than"),
    ("bad element", {**valid_wire(SAMPLES[0]), "element": "Yumi Left"}, "element"),
    ("empty id", {**valid_wire(SAMPLES[4]), "id": ""}, "id"),
    ("ok with refusal", {**valid_wire(SAMPLES[4]), "refusal": "why"}, "refusal"),
    ("refused without reason", {**valid_wire(SAMPLES[5]), "refusal": None}, "refusal"),
    ("bad answer", {**valid_wire(SAMPLES[6]), "answer": "maybe"}, "answer"),
    ("args not an object", {**valid_wire(SAMPLES[2]), "args": [1]}, "args"),
    ("infinite arg", {**valid_wire(SAMPLES[2]), "args": {"x": 1e999}}, "finite"),
    ("huge int arg", {**valid_wire(SAMPLES[2]), "args": {"x": 2**60}}, "2**53"),
    ("args too deep", {**valid_wire(SAMPLES[2]), "args": {"a": [[[[[[[[[1]]]]]]]]]}}, "deep"),
    ("python object in a dict", {**valid_wire(SAMPLES[2]), "args": {"x": {1, 2}}}, "JSON"),
    ("not text at all", 12345, "bytes, text or a JSON object"),
    ("negative sample_every", {**STEP, "sample_every": -1}, "sample_every"),
    ("sample_every as text", {**STEP, "sample_every": "5"}, "sample_every"),
    ("run_ahead of an executor in its exception",
     {**AHEAD, "executor": {**AHEAD["executor"], "status": "exception"}}, "executor.status"),
    ("run_ahead snapshot short of a field",
     {**AHEAD, "executor": {k: v for k, v in AHEAD["executor"].items() if k != "dirty"}},
     "exactly"),
    ("run_ahead running nowhere",
     {**AHEAD, "executor": {**AHEAD["executor"], "current": None}}, "while running"),
    ("run_ahead with a wildcard allowed",
     {**AHEAD, "executor": {**AHEAD["executor"], "allowed_extra": {"s2": [["*", "*"]]}}},
     "allowed_extra"),
    ("run_ahead of no ticks", {**AHEAD, "ticks": 0}, "ticks"),
    ("a tick mark without its checksum",
     ran({k: v for k, v in TICK.items() if k != "after"}), "exec, cmd and check"),
    ("a tick mark whose view has no arms",
     ran({**TICK, "view": {"contents": {}, "targets": []}}), "a view"),
    ("a view's arm of five numbers",
     ran({**TICK, "view": {**TICK["view"], "arms": {"yumi.left_arm": [1, 2, 3, 4, 5]}}}),
     "arms"),
    ("a cmd mark with a refusal that is not text", ran({**CMD, "refusal": 3}), "refusal"),
    ("a cmd mark whose command is bad",
     ran({**CMD, "cmd": {**CMD["cmd"], "element": "Yumi Left"}}), "command"),
    ("a cmd mark with a pose sample in it",
     ran({**CMD, "frames": [{"tick": 1, "poses": {}}]}), "changes and cmd frames"),
    ("commands nested too deep", ran(nested(6)), "nested at most"),
    ("a negative checksum", ran({"check": -1}), "exec, cmd and check"),
]


@pytest.mark.parametrize(
    ("raw", "why"), [r[1:] for r in REJECTIONS], ids=[r[0] for r in REJECTIONS]
)
def test_malformed_input_is_rejected_with_its_reason(raw: Any, why: str) -> None:
    """Each kind of malformed input raises BadMessage whose reason names the problem."""
    with pytest.raises(BadMessage) as info:
        parse(raw)
    assert why in info.value.reason


@pytest.mark.parametrize("other", [VERSION - 1, VERSION + 1])
def test_a_message_of_another_version_is_refused_naming_both(other: int) -> None:
    """Another protocol version is a BadVersion that says which version came and which is ours."""
    wire = {**valid_wire(SAMPLES[0]), "v": other}
    with pytest.raises(BadVersion, match=f"unsupported version {other} .this is version "
                       f"{VERSION}.") as got:
        parse(wire)
    assert got.value.version == other


def test_invalid_message_cannot_be_built() -> None:
    """Constructing a message with a bad field raises BadMessage, as parsing it would."""
    with pytest.raises(BadMessage):
        StateChanged("tester", "open", "closed", "yes", 3)  # type: ignore[arg-type]


def test_a_name_checked_before_is_judged_the_same_again() -> None:
    """Names are remembered once valid: a good one passes twice, a bad one fails twice."""
    good, bad = valid_wire(SAMPLES[0]), {**valid_wire(SAMPLES[0]), "element": "Yumi Left"}
    assert parse(good) == parse(good) == SAMPLES[0]
    for _ in range(2):
        with pytest.raises(BadMessage):
            parse(bad)


# ---- the fuzz: whatever comes in, parse returns a message or raises BadMessage


def test_fuzzed_input_parses_or_raises_bad_message_only() -> None:
    """8000 seeded random and mutated inputs: each parses (re-encoding equal) or is BadMessage."""
    parsed = rejected = 0
    for raw in fuzz_inputs(seed=20240611, n=8000):
        try:
            msg = parse(raw)
        except BadMessage as e:
            # every rejection comes from a deliberate check, none from parse's catch-all
            assert e.reason and not e.reason.startswith("unreadable"), e.reason
            rejected += 1
            continue
        assert parse(msg.encode()) == msg
        parsed += 1
    # the mutations must explore both sides, or this test proves nothing
    assert parsed > 50 and rejected > 5000


def test_importing_the_bus_messages_loads_no_protocol_built_on_them() -> None:
    """The bus sits below the remote cell: importing its messages imports nothing of remote/."""
    code = "import sys, episodic_cli.bus.messages; " \
           "print([m for m in sys.modules if m.startswith('episodic_cli.remote')])"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout.strip() == "[]", done.stderr


def test_parse_knows_a_protocol_type_whose_module_nobody_imported() -> None:
    """A `cell_alive` parses in an interpreter that imported the bus's messages alone."""
    code = ("from episodic_cli.bus.messages import parse; "
            f"m = parse({{'v': {VERSION}, 'type': 'cell_alive', 'cell': 'c', 'server': 's', "
            "'seq': 3}); print(type(m).__module__, m.seq)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.split() == ["episodic_cli.remote.heartbeat", "3"], done.stderr


def test_the_protocol_alone_parses_the_bus_own_types() -> None:
    """A `command` parses in an interpreter that imported bus/protocol alone (not its types)."""
    code = ("import sys; from episodic_cli.bus.protocol import parse; "
            "print('episodic_cli.bus.messages' in sys.modules); "
            f"m = parse({{'v': {VERSION}, 'type': 'command', 'id': 'c1', 'element': 'tester', "
            "'name': 'open_door', 'args': {}, 'by': 'executor'}); "
            "print(type(m).__module__, m.name)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.split() == ["False", "episodic_cli.bus.messages", "open_door"], done.stderr


def test_every_registered_type_is_in_a_module_parse_loads() -> None:
    """PROTOCOLS names every module of the package that registers a type: none is left out."""
    code = "import importlib, pkgutil, episodic_cli; from episodic_cli.bus import messages; " \
           "known = set(messages.message_types()); " \
           "[importlib.import_module(m.name) for m in " \
           "pkgutil.walk_packages(episodic_cli.__path__, 'episodic_cli.') " \
           "if not m.name.endswith('__main__')]; " \
           "print(sorted(set(messages._TYPES) - known), len(known))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    left_out, known = done.stdout.rsplit(" ", 1)
    assert left_out == "[]" and int(known) > 6, done.stderr


def test_a_message_type_is_registered_once() -> None:
    """Registering a second class under a type's name is refused."""

    class Again(Message):
        TYPE = StateChanged.TYPE

    with pytest.raises(ValueError, match="taken"):
        register(Again)
