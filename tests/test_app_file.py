"""App files: round trip, byte-stable text, and every class of damage reported at its position."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
from app_samples import NEEDS, machine_tending
from typer.testing import Result

from episodic_cli.model.asm import CMD, Action, Asm, AsmState, Condition
from episodic_cli.store.app_file import App, ElementNeed, app_to_yaml, load_app, load_app_text
from episodic_cli.store.yamlio import FileErrors

MARK = "⟨"  # in a damaged text: where the error must point (removed before parsing)

SMALL = """\
format: 2
name: tiny
cell: bench
cell_file: cells/bench.yaml
created: ""
updated: ""
elements:
  arm: {kind: yumi, machine: yumi_arm}
  tray: {kind: tray, machine: tray}
trigger: [tray=full]
first: s1
states:
  - id: s1
    type: RM
    arm: arm
    label: move arm → pick from tray
    do:
      - {do: move_to, element: arm, target: {element: tray, slot: next_part}, via: [[10, 20.5]]}
    allowed: [[arm, moving]]
    duration_s: 1.5
    learned_from:
      - {episode: e1, t: [0.0, 1.5]}
transitions:
  - {from: s1, to: s1, when: [tray!=empty]}
fixed_states: [start, init, idle, exception]
fixed:
  - {from: start, to: init, event: boot}
  - {from: init, to: s1, event: trigger, when: [tray=full]}
  - {from: s1, to: init, event: source_empty}
  - {from: init, to: idle, event: shift_over}
  - {from: s1, to: exception, event: stop}
  - {from: exception, to: idle, event: abort}
allowed_extra: {}
episodes:
  - episodes/e1.jsonl
"""
# The same app in format 1, as episodic wrote it before the fixed states were written out.
SMALL_V1 = SMALL.replace("format: 2", "format: 1").replace(
    SMALL[SMALL.index("fixed_states:"):SMALL.index("allowed_extra:")], "")


def small_app() -> App:
    """The app SMALL describes, built by hand."""
    from episodic_cli.model.asm import RM, Literal, Provenance, Transition

    target = {"element": "tray", "slot": "next_part"}
    state = AsmState(
        "s1",
        RM,
        "arm",
        (Action("move_to", "arm", target=target, via=((10.0, 20.5),)),),
        allowed=frozenset({("arm", "moving")}),
        provenance=(Provenance("e1", 0.0, 1.5),),
        duration_s=1.5,
        label="move arm → pick from tray",
    )
    loop = Transition("s1", "s1", Condition(frozenset({Literal("tray", "empty", True)})))
    asm = Asm((state,), (loop,), Condition.of({"tray": "full"}), "s1")
    needs = {"arm": ElementNeed("yumi", "yumi_arm"), "tray": ElementNeed("tray", "tray")}
    return App("tiny", "bench", "cells/bench.yaml", needs, asm, ("episodes/e1.jsonl",))


def position(marked: str) -> tuple[str, int, int]:
    """The text without its marker, and the marker's 1-based line and column."""
    at = marked.index(MARK)
    line = marked.count("\n", 0, at) + 1
    col = at - (marked.rfind("\n", 0, at) + 1) + 1
    return marked.replace(MARK, "", 1), line, col


# ----------------------------------------------------------------------------- writing


def test_layout_is_the_documented_one() -> None:
    """A small app is written exactly as the format describes it."""
    assert app_to_yaml(small_app()) == SMALL


def test_round_trip() -> None:
    """Loading an app's text gives back the very same app."""
    app = machine_tending()
    assert load_app_text(app_to_yaml(app)) == app


def test_same_app_built_in_another_order_gives_the_same_bytes() -> None:
    """Mapping and set order never reaches the file: elements, targets and args are sorted."""
    app = machine_tending()
    s1 = app.asm.states[0]
    action = s1.actions[0]
    shuffled_target = dict(reversed(list(action.target.items())))  # type: ignore[union-attr]
    s1b = replace(s1, actions=(replace(action, target=shuffled_target),))
    other = replace(
        app,
        elements=dict(reversed(list(NEEDS.items()))),
        asm=replace(app.asm, states=(s1b, *app.asm.states[1:])),
    )
    assert app_to_yaml(other) == app_to_yaml(app)


def test_float_noise_is_rounded_away() -> None:
    """4.200000000000001 s is written 4.2, and rewriting the loaded app changes no byte."""
    app = small_app()
    noisy = replace(app.asm.states[0], duration_s=4.2 + 1e-15)
    text = app_to_yaml(replace(app, asm=replace(app.asm, states=(noisy,))))
    assert "duration_s: 4.2\n" in text and app_to_yaml(load_app_text(text)) == text


@pytest.mark.parametrize(
    "label",
    [
        "yes",
        "no",
        "on",
        "null",
        "~",
        "true",
        "1e3",
        "0o17",
        "0x1F",
        "12",
        "-3",
        ".5",
        ".inf",
        "1_000",
        "12:30",
        "2026-12-13",
        "a: b",
        "x #y",
        "#tag",
        "- item",
        "? key",
        "!x",
        "&a",
        "*a",
        "[1]",
        "{a}",
        "'q'",
        '"q"',
        "back\\slash",
        "<<",
        " padded ",
        "tab\there",
        "line\nbreak",
        "\u2028",
        "\ufeff",
        "café → bin",
        "😀 emoji",
        "...",
        "---",
        "%YAML",
    ],
)
def test_labels_survive_any_text(label: str) -> None:
    """A label that YAML would read as something else is quoted and comes back unchanged."""
    app = small_app()
    state = replace(app.asm.states[0], label=label)
    app = replace(app, asm=replace(app.asm, states=(state,)))
    assert load_app_text(app_to_yaml(app)).asm.states[0].label == state.label


def test_element_names_survive_as_keys() -> None:
    """Element names are mapping keys: ones YAML would misread are quoted too."""
    names = ["yes", "1", "null", "a: b", "<<", "x.y"]
    app = replace(
        small_app(),
        elements={n: ElementNeed("tray", "tray") for n in names}
        | {"arm": ElementNeed("yumi", "yumi_arm"), "tray": ElementNeed("tray", "tray")},
    )
    assert load_app_text(app_to_yaml(app)).elements == app.elements


def test_args_keep_their_types() -> None:
    """Command arguments come back with the same types, so the learner's step identity holds."""
    args = {"speed": 3.0, "count": 3, "on": True, "none": None, "list": [1, 2.5], "map": {"k": "v"}}
    app = small_app()
    # A command state: a motion state's action needs a target (store/app_check.py).
    state = replace(app.asm.states[0], type=CMD, arm=None,
                    actions=(Action("start_test", "tray", args=args),))
    loaded = load_app_text(app_to_yaml(replace(app, asm=replace(app.asm, states=(state,)))))
    assert loaded.asm.states[0].actions[0].key() == state.actions[0].key()


def test_point_and_pose_targets_round_trip() -> None:
    """A metric point and a named pose are targets too."""
    actions = (
        Action("move_to", "arm", target={"point": [512.5, 300.0]}),
        Action("move_to", "arm", target={"pose": "home"}),
    )
    app = small_app()
    state = replace(app.asm.states[0], actions=actions)
    loaded = load_app_text(app_to_yaml(replace(app, asm=replace(app.asm, states=(state,)))))
    assert loaded.asm.states[0].actions == actions


# ----------------------------------------------------------------------------- the App value


def test_continue_adds_an_allowed_event() -> None:
    """with_allowed records an operator's "continue" on top of what was learned."""
    app = machine_tending().with_allowed("s2", "good", "full")
    assert app.allowed_in("s2") == {("yumi.left_gripper", "closing"), ("good", "full")}


def test_fit_names_missing_elements_and_other_kinds() -> None:
    """fit() lists elements the cell lacks and those of another kind, sorted by name."""
    available = {n: e.kind for n, e in NEEDS.items() if n not in ("good", "bad")}
    available["tester"] = "bin"
    fit = machine_tending().fit(available)
    assert (fit.ok, fit.missing, fit.other_kind) == (
        False,
        (("bad", "tray"), ("good", "tray")),
        (("tester", "test_machine", "bin"),),
    )


def test_fit_ok_with_extra_elements() -> None:
    """A cell with more elements than the app needs can run it."""
    available = {n: e.kind for n, e in NEEDS.items()} | {"overflow": "bin"}
    assert machine_tending().fit(available).ok


# ----------------------------------------------------------------------------- damage

# (id, text to replace in SMALL, replacement with MARK where the error points, message)
DAMAGE = [
    ("syntax", "first: s1\nstates:", "first: [s1\nstates⟨:", "invalid YAML: expected ',' or ']'"),
    ("duplicate_key", "cell: bench\n", "cell: bench\n⟨cell: again\n", "duplicate key 'cell'"),
    ("unknown_key", "first: s1\n", "first: s1\n⟨colour: blue\n", "unknown key 'colour' in the app"),
    (
        "unknown_state_key",
        "    type: RM\n",
        "    type: RM\n    ⟨speed: 3\n",
        "unknown key 'speed' in a state",
    ),
    ("wrong_type", "duration_s: 1.5", "duration_s: ⟨long", "expected a number, got the string"),
    (
        "missing_key",
        "  - id: s1\n    type: RM\n",
        "  - ⟨id: s1\n",
        "a state is missing the required key 'type'",
    ),
    ("missing_top_key", "format: 2\nname:", "⟨name:", "missing the required key 'format'"),
    ("dangling_transition", "to: s1,", "to: ⟨s7,", "the transition names no state: 's7'"),
    ("dangling_first", "first: s1", "first: ⟨s0", "first names no state: 's0' (states: s1)"),
    ("unknown_state_type", "type: RM", "type: ⟨XX", "expected one of RM, GM, SS, CMD"),
    ("bad_condition", "trigger: [tray=full]", "trigger: [⟨tray]", "expected 'element=state'"),
    (
        "unknown_element",
        "when: [tray!=empty]",
        "when: [⟨trya!=empty]",
        "unknown element 'trya': the app's elements are arm, tray",
    ),
    ("fixed_state_id", "  - id: s1\n", "  - id: ⟨init\n", "'init' is a fixed state"),
    ("bad_episode", "  - episodes/e1.jsonl", "  - ⟨../e1.jsonl", "expected episodes/<id>.jsonl"),
    (
        "extra_for_no_state",
        "allowed_extra: {}",
        "allowed_extra: {⟨s9: [[tray, full]]}",
        "allowed_extra names no state: 's9'",
    ),
    (
        "bad_target",
        "target: {element: tray, slot: next_part}",
        "target: ⟨{place: tray}",
        "a target needs 'element', 'pose' or 'point'",
    ),
    ("bad_name", "name: tiny", "name: ⟨Tiny App", "an app name is lowercase letters"),
    ("old_format", "format: 2", "format: ⟨0", "expected format 2, got 0"),
    (
        "fixed_names_no_state",
        "  - {from: s1, to: exception, event: stop}\n",
        "  - ⟨{from: s7, to: exception, event: stop}\n",
        "the fixed transition names no state: 's7'",
    ),
    (
        "fixed_unknown_event",
        "{from: exception, to: idle, event: abort}",
        "{from: exception, to: idle, event: ⟨explode}",
        "expected one of boot, trigger",
    ),
    ("bad_time_span", "t: [0.0, 1.5]", "t: ⟨[1.5, 0.0]", "the time span ends before it starts"),
]


def damaged(old: str, new: str) -> tuple[str, int, int]:
    assert old in SMALL, old
    return position(SMALL.replace(old, new, 1))


@pytest.mark.parametrize(
    ("old", "new", "message"), [d[1:] for d in DAMAGE], ids=[d[0] for d in DAMAGE]
)
def test_damage_is_reported_at_its_position(old: str, new: str, message: str) -> None:
    """Each class of damage is a FileError at the right line and column with a clear message."""
    text, line, col = damaged(old, new)
    with pytest.raises(FileErrors) as caught:
        load_app_text(text, "app.yaml")
    here = [e.message for e in caught.value.errors if (e.line, e.col) == (line, col)]
    assert any(message in m for m in here), str(caught.value)


def test_every_problem_is_reported_at_once() -> None:
    """Three problems in one file are three errors, in file order."""
    text = SMALL.replace("type: RM", "type: XX").replace("to: s1,", "to: s7,")
    text = text.replace("name: tiny", "name: Tiny")
    with pytest.raises(FileErrors) as caught:
        load_app_text(text)
    assert [e.line for e in caught.value.errors] == [2, 14, 24]


def test_newer_format_says_upgrade() -> None:
    """An app from a newer episodic is one clear error, however strange the rest looks to us."""
    text = SMALL.replace("format: 2", "format: 3").replace("first: s1\n", "wormholes: 3\n")
    with pytest.raises(FileErrors) as caught:
        load_app_text(text, "app.yaml")
    assert [str(e) for e in caught.value.errors] == [
        "app.yaml:1:9: this app is format 3, this episodic reads format 2: upgrade episodic"
    ]


def test_a_format_1_app_is_read_with_the_fixed_states_it_implies() -> None:
    """The reader for format 1 stays: the same app, its fixed states implied, not written."""
    old = load_app_text(SMALL_V1)
    assert old == small_app()
    assert old.asm.frame() == small_app().asm.frame()
    assert app_to_yaml(old) == SMALL


def test_the_app_file_shows_every_state_s_transition_to_exception() -> None:
    """Start, Init, Idle and Exception are in the file, each learned state going to Exception."""
    data = load_app_text(SMALL)
    frame = data.asm.frame()
    assert {(t.src, t.dst) for t in frame if t.dst == "exception"} == {
        (s.id, "exception") for s in data.asm.states}
    assert "fixed_states: [start, init, idle, exception]" in SMALL


def test_missing_file_is_a_file_error(tmp_path: Path) -> None:
    """A file that is not there is reported at 1:1 with the reason."""
    with pytest.raises(FileErrors, match=r"app\.yaml:1:1: cannot read file"):
        load_app(tmp_path / "app.yaml")


def test_root_must_be_a_mapping() -> None:
    """A list at the top is not an app."""
    with pytest.raises(FileErrors, match="1:1: expected a mapping for the app file"):
        load_app_text("- a\n")


# ----------------------------------------------------------------------------- through the CLI


@pytest.mark.parametrize(
    ("old", "new", "message"), [d[1:] for d in DAMAGE], ids=[d[0] for d in DAMAGE]
)
def test_cli_reports_damage_with_exit_2(
    invoke: object, tmp_path: Path, old: str, new: str, message: str
) -> None:
    """`apps show` on a damaged app prints file:line:col: message on stderr and exits 2."""
    text, line, col = damaged(old, new)
    folder = tmp_path / "lib" / "tiny"
    folder.mkdir(parents=True)
    (folder / "app.yaml").write_text(text, encoding="utf-8")
    result: Result = invoke("apps", "show", "tiny", "--library", str(tmp_path / "lib"))  # type: ignore[operator]
    expected = f"{folder / 'app.yaml'}:{line}:{col}: "
    here = [e for e in result.stderr.splitlines() if e.startswith(expected) and message in e]
    got = (result.exit_code, len(here), result.stdout, "Traceback" in result.stderr)
    assert got == (2, 1, "", False), result.stderr
