"""Cell files: a good cell loads; every kind of bad cell names file, line, column and reason."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pytest

from episodic_cli.model.cell import Cell, ElementEntry
from episodic_cli.model.esm import ElementKind, Member, OptionSpec, StateMachine, StateSpec
from episodic_cli.store.cell_file import load_cell
from episodic_cli.store.yamlio import FileErrors

# ----------------------------------------------------------------------------- kind fixtures


def _machine(name: str, *states: str) -> StateMachine:
    return StateMachine(name, tuple(StateSpec(s, s.title()) for s in states), ())


def _tray_check(options: Mapping[str, Any]) -> list[tuple[str, str]]:
    problems = []
    if options["pitch"] * (options["cols"] - 1) > 500:
        problems.append(("pitch", "the slots do not fit: pitch × (cols − 1) is over 500 mm"))
    if options["parts"] == "partial" and options["fill"] is None:
        problems.append(("fill", "parts: partial needs fill, the number of full slots"))
    return problems


TRAY = ElementKind(
    "tray",
    (Member("", _machine("tray", "empty", "partial", "full")),),
    options=(
        OptionSpec("at", "point", required=True),
        OptionSpec("rows", "int", required=True, min=1, max=20),
        OptionSpec("cols", "int", required=True, min=1, max=20),
        OptionSpec("pitch", "number", default=60.0, min=10),
        OptionSpec("parts", "enum", default="empty", choices=("empty", "partial", "full")),
        OptionSpec("fill", "int", min=0),
        OptionSpec("label", "str", default=""),
    ),
    check=_tray_check,
)

_ARM = _machine("arm", "standstill", "moving")
_GRIPPER = _machine("gripper", "open", "closed_empty", "holding")
YUMI = ElementKind(
    "yumi",
    (
        Member("left_arm", _ARM),
        Member("right_arm", _ARM),
        Member("left_gripper", _GRIPPER),
        Member("right_gripper", _GRIPPER),
    ),
    options=(
        OptionSpec("at", "point", required=True),
        OptionSpec("heading", "float", default=90.0, min=-180, max=180),
        OptionSpec("home", "map", default=None),
        OptionSpec("lead_through", "bool", default=True),
        OptionSpec("mode", "enum", default="off", choices=("on", "off")),
    ),
)

TESTER = ElementKind(
    "test_machine",
    (Member("", _machine("test_machine", "machine_empty", "test_running")),),
    options=(
        OptionSpec("at", "point", required=True),
        OptionSpec("test_time", "float", default=3.0, min=0),
        OptionSpec("outcomes", "str_list", default=("positive",), choices=("positive", "negative")),
        OptionSpec("size", "size", default=(100.0, 100.0)),
    ),
)

KINDS: dict[str, ElementKind] = {k.name: k for k in (TRAY, YUMI, TESTER)}

GOOD = """\
format: 1
name: machine_tending
description: a small test cell
size: [1200, 800]
elements:
  yumi:   {kind: yumi, at: [600, 0], home: {left: [450, 250], right: [750, 250]}}
  infeed: {kind: tray, at: [330, 430], rows: 2, cols: 3, pitch: 60, parts: full}
  tester:
    kind: test_machine
    at: [870, 330]
    outcomes: [positive, negative]
"""


def cell_text(elements: str, head: str = "format: 1\nname: c\nsize: [1200, 800]\n") -> str:
    """A cell file whose elements block is given (already indented)."""
    return f"{head}elements:\n{elements}"


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "cell.yaml"
    path.write_text(text)
    return path


def load(tmp_path: Path, text: str) -> Cell:
    return load_cell(write(tmp_path, text), KINDS)


def problems(tmp_path: Path, text: str, kinds: Mapping[str, ElementKind] = KINDS) -> list[str]:
    """Every reported problem as 'line:col: message', after checking the path prefix."""
    path = write(tmp_path, text)
    with pytest.raises(FileErrors) as info:
        load_cell(path, kinds)
    out = []
    for err in info.value.errors:
        assert err.path == str(path)
        out.append(f"{err.line}:{err.col}: {err.message}")
    return out


def tray(extra: str = "", base: str = "at: [0, 0], rows: 2, cols: 3") -> str:
    return f"  infeed: {{kind: tray, {base}{extra}}}\n"


# ----------------------------------------------------------------------------- good cells


def test_good_cell_loads(tmp_path: Path) -> None:
    """A good cell loads with its name, size, description and entries in file order."""
    cell = load(tmp_path, GOOD)
    assert (cell.name, cell.size, cell.description) == (
        "machine_tending",
        (1200.0, 800.0),
        "a small test cell",
    )
    assert [(e.name, e.kind) for e in cell.elements] == [
        ("yumi", "yumi"),
        ("infeed", "tray"),
        ("tester", "test_machine"),
    ]
    assert cell.path == str(tmp_path / "cell.yaml")


def test_entries_know_where_they_were_written(tmp_path: Path) -> None:
    """Each entry keeps the line and column of its name."""
    cell = load(tmp_path, GOOD)
    assert [(e.line, e.col) for e in cell.elements] == [(6, 3), (7, 3), (8, 3)]


def test_defaults_are_filled_in(tmp_path: Path) -> None:
    """Options not written take their kind's defaults; written ones are converted."""
    cell = load(tmp_path, GOOD)
    infeed = cell.entry("infeed")
    assert infeed is not None
    assert dict(infeed.options) == {
        "at": (330.0, 430.0),
        "rows": 2,
        "cols": 3,
        "pitch": 60.0,
        "parts": "full",
        "fill": None,
        "label": "",
    }


def test_map_and_str_list_options(tmp_path: Path) -> None:
    """A map option passes through as plain python; a str_list becomes a tuple."""
    cell = load(tmp_path, GOOD)
    yumi, tester = cell.entry("yumi"), cell.entry("tester")
    assert yumi is not None and tester is not None
    assert yumi.options["home"] == {"left": [450, 250], "right": [750, 250]}
    assert tester.options["outcomes"] == ("positive", "negative")


def test_options_are_read_only(tmp_path: Path) -> None:
    """A loaded entry's options cannot be changed."""
    infeed = load(tmp_path, GOOD).entry("infeed")
    assert infeed is not None
    with pytest.raises(TypeError):
        infeed.options["rows"] = 5  # type: ignore[index]


def test_entry_copies_the_options_it_is_given() -> None:
    """Changing the dict an entry was built from does not change the entry."""
    source = {"rows": 2}
    entry = ElementEntry("infeed", "tray", source, 1, 1)
    source["rows"] = 9
    assert entry.options["rows"] == 2


def test_entries_are_hashable_and_compare_by_value() -> None:
    """Two entries with equal fields are equal and hash alike."""
    a = ElementEntry("infeed", "tray", {"rows": 2}, 3, 3)
    b = ElementEntry("infeed", "tray", {"rows": 2}, 3, 3)
    assert a == b and hash(a) == hash(b)


def test_unknown_entry_name_is_none(tmp_path: Path) -> None:
    """Cell.entry of a name not in the cell is None."""
    assert load(tmp_path, GOOD).entry("outfeed") is None


def test_element_names_expand_members(tmp_path: Path) -> None:
    """A YuMi entry makes four runtime elements; a tray makes one named like its entry."""
    assert load(tmp_path, GOOD).element_names(KINDS) == (
        "yumi.left_arm",
        "yumi.right_arm",
        "yumi.left_gripper",
        "yumi.right_gripper",
        "infeed",
        "tester",
    )


def test_element_names_with_a_missing_kind_raise(tmp_path: Path) -> None:
    """element_names with kinds that lack an entry's kind raises KeyError."""
    cell = load(tmp_path, GOOD)
    with pytest.raises(KeyError):
        cell.element_names({"tray": TRAY})


# ----------------------------------------------------------------------------- YAML-level errors


def test_syntax_error(tmp_path: Path) -> None:
    """A YAML syntax error is the only problem, at the parser's mark."""
    text = cell_text("  infeed: {kind: tray, at: [0, 0]\n  bad: {kind: tray}\n")
    assert problems(tmp_path, text) == [
        "6:3: invalid YAML: expected ',' or '}', but got '<scalar>' "
        "(in a flow mapping that starts at line 5, column 11)"
    ]


def test_missing_file(tmp_path: Path) -> None:
    """A missing cell file is one problem at 1:1."""
    path = tmp_path / "none.yaml"
    with pytest.raises(FileErrors) as info:
        load_cell(path, KINDS)
    assert str(info.value) == f"{path}:1:1: cannot read file: No such file or directory"


def test_empty_file(tmp_path: Path) -> None:
    """An empty cell file says so."""
    assert problems(tmp_path, "# nothing yet\n") == ["1:1: the file is empty"]


def test_top_level_must_be_a_mapping(tmp_path: Path) -> None:
    """A cell file that is a list is refused at its start."""
    assert problems(tmp_path, "- a\n- b\n") == [
        "1:1: expected a mapping for the cell file, got a list of 2 items"
    ]


def test_duplicate_top_level_key(tmp_path: Path) -> None:
    """A second `name:` is an error at the second, naming the first's line."""
    text = "format: 1\nname: a\nsize: [10, 10]\nname: b\nelements:\n" + tray()
    assert problems(tmp_path, text) == [
        "4:1: duplicate key 'name': already defined at line 2, column 1"
    ]


def test_duplicate_element_name_and_other_problems_together(tmp_path: Path) -> None:
    """A duplicate element name is reported along with the file's other problems."""
    text = cell_text(tray() + "  good: {kind: tray, at: [0, 0], rows: 0, cols: 3}\n" + tray())
    assert problems(tmp_path, text) == [
        "6:40: 'rows' must be at least 1, got 0",
        "7:3: duplicate key 'infeed': already defined at line 5, column 3",
    ]


# ----------------------------------------------------------------------------- top-level keys


def test_unknown_top_level_key(tmp_path: Path) -> None:
    """An unknown top-level key lists the allowed ones."""
    text = cell_text(tray(), head="format: 1\nname: c\nsize: [10, 10]\ncolour: red\n")
    assert problems(tmp_path, text) == [
        "4:1: unknown key 'colour' in the cell file; allowed keys: description, elements, "
        "format, name, size"
    ]


def test_missing_top_level_keys_at_the_start(tmp_path: Path) -> None:
    """Missing required keys are reported at the top mapping's position, one each."""
    assert problems(tmp_path, "format: 1\nelements:\n" + tray()) == [
        "1:1: the cell file is missing the required key 'name'",
        "1:1: the cell file is missing the required key 'size'",
    ]


def test_wrong_type_for_name(tmp_path: Path) -> None:
    """A number as the cell's name is a type error suggesting quotes."""
    text = cell_text(tray(), head="format: 1\nname: 2024\nsize: [10, 10]\n")
    assert problems(tmp_path, text) == [
        "2:7: expected a string, got the integer 2024 (write it in quotes, '2024', to make it a "
        "string)"
    ]


def test_bad_size(tmp_path: Path) -> None:
    """A size with a negative height is reported at the height."""
    text = cell_text(tray(), head="format: 1\nname: c\nsize: [1200, -5]\n")
    assert problems(tmp_path, text) == ["3:14: the height must be greater than 0, got -5"]


def test_newer_format_says_upgrade_and_nothing_else(tmp_path: Path) -> None:
    """A newer format asks for an upgrade, without the noise of keys this version lacks."""
    text = cell_text(tray(), head="format: 2\nname: c\nsize: [10, 10]\nlayers: 3\n")
    assert problems(tmp_path, text) == [
        "1:9: this file is format 2, this episodic reads format 1: upgrade episodic"
    ]


def test_older_format_is_refused(tmp_path: Path) -> None:
    """Format 0 is not a format this episodic reads."""
    text = cell_text(tray(), head="format: 0\nname: c\nsize: [10, 10]\n")
    assert problems(tmp_path, text) == ["1:9: expected format 1, got 0"]


def test_format_must_be_an_integer(tmp_path: Path) -> None:
    """`format: one` is a type error."""
    text = cell_text(tray(), head="format: one\nname: c\nsize: [10, 10]\n")
    assert problems(tmp_path, text) == ["1:9: expected an integer, got the string 'one'"]


def test_missing_format(tmp_path: Path) -> None:
    """A cell without `format:` is refused."""
    text = cell_text(tray(), head="name: c\nsize: [10, 10]\n")
    assert problems(tmp_path, text) == ["1:1: the cell file is missing the required key 'format'"]


def test_empty_elements(tmp_path: Path) -> None:
    """A cell with no elements is refused at the empty mapping."""
    assert problems(tmp_path, "format: 1\nname: c\nsize: [10, 10]\nelements: {}\n") == [
        "4:11: expected at least one element, got an empty mapping"
    ]


def test_elements_as_a_list(tmp_path: Path) -> None:
    """Elements written as a list (names would not be unique) are refused."""
    text = cell_text("  - {kind: tray}\n")
    assert problems(tmp_path, text) == [
        "5:3: expected a mapping for elements, got a list of 1 item"
    ]


# ----------------------------------------------------------------------------- entries


def test_bad_element_name(tmp_path: Path) -> None:
    """An element name must be lower-case snake case, reported at the name."""
    text = cell_text("  In-feed: {kind: tray, at: [0, 0], rows: 2, cols: 3}\n")
    assert problems(tmp_path, text) == [
        "5:3: element name 'In-feed' must start with a lower-case letter and hold only a-z, "
        "0-9 and _"
    ]


def test_entry_must_be_a_mapping(tmp_path: Path) -> None:
    """`infeed: tray` is refused at the value."""
    assert problems(tmp_path, cell_text("  infeed: tray\n")) == [
        "5:11: expected a mapping for element 'infeed', got the string 'tray'"
    ]


def test_missing_kind(tmp_path: Path) -> None:
    """An entry without `kind:` is refused at the entry."""
    assert problems(tmp_path, cell_text("  infeed: {at: [0, 0]}\n")) == [
        "5:11: element 'infeed' is missing the required key 'kind'"
    ]


def test_unknown_kind(tmp_path: Path) -> None:
    """An unknown kind is reported at the kind, listing installed kinds and the plugins hint."""
    assert problems(tmp_path, cell_text("  infeed: {kind: trey, at: [0, 0]}\n")) == [
        "5:18: unknown element kind 'trey'; installed kinds: test_machine, tray, yumi; "
        "run `episodic plugins list` to see installed plugins"
    ]


def test_unknown_kind_with_no_kinds_installed(tmp_path: Path) -> None:
    """With no plugins at all the message says none are installed."""
    assert problems(tmp_path, cell_text("  infeed: {kind: tray}\n"), kinds={}) == [
        "5:18: unknown element kind 'tray'; installed kinds: none; "
        "run `episodic plugins list` to see installed plugins"
    ]


def test_unknown_option(tmp_path: Path) -> None:
    """An unknown option is reported at the key, listing the kind's options."""
    assert problems(tmp_path, cell_text(tray(", colls: 4"))) == [
        "5:54: unknown option 'colls' in element 'infeed' (kind tray) (did you mean 'cols'?); "
        "allowed options: at, cols, fill, label, parts, pitch, rows"
    ]


def test_missing_required_option(tmp_path: Path) -> None:
    """A missing required option is reported at the entry."""
    assert problems(tmp_path, cell_text(tray(base="at: [0, 0], rows: 2"))) == [
        "5:11: element 'infeed' (kind tray) is missing the required option 'cols'"
    ]


def test_wrong_option_type(tmp_path: Path) -> None:
    """rows: two is a type error at the value."""
    assert problems(tmp_path, cell_text(tray(base="at: [0, 0], rows: two, cols: 3"))) == [
        "5:42: expected an integer, got the string 'two'"
    ]


def test_float_for_an_int_option(tmp_path: Path) -> None:
    """rows: 2.0 is not an integer."""
    assert problems(tmp_path, cell_text(tray(base="at: [0, 0], rows: 2.0, cols: 3"))) == [
        "5:42: expected an integer, got the number 2.0"
    ]


def test_bad_point(tmp_path: Path) -> None:
    """A point with one coordinate is reported at the list."""
    assert problems(tmp_path, cell_text(tray(base="at: [5], rows: 2, cols: 3"))) == [
        "5:28: expected a point [x, y], got a list of 1 item"
    ]


def test_option_above_its_maximum(tmp_path: Path) -> None:
    """cols: 25 is above the kind's maximum."""
    assert problems(tmp_path, cell_text(tray(base="at: [0, 0], rows: 2, cols: 25"))) == [
        "5:51: 'cols' must be at most 20, got 25"
    ]


def test_float_option_below_its_minimum(tmp_path: Path) -> None:
    """pitch: 2.5 is below the minimum of 10."""
    assert problems(tmp_path, cell_text(tray(", pitch: 2.5"))) == [
        "5:61: 'pitch' must be at least 10, got 2.5"
    ]


def test_enum_option_not_in_choices(tmp_path: Path) -> None:
    """parts: half lists the choices."""
    assert problems(tmp_path, cell_text(tray(", parts: half"))) == [
        "5:61: expected one of empty, partial, full, got the string 'half'"
    ]


def test_str_list_item_not_in_choices(tmp_path: Path) -> None:
    """An outcome that is not a choice is reported at that item."""
    text = cell_text("  tester: {kind: test_machine, at: [0, 0], outcomes: [positive, maybe]}\n")
    assert problems(tmp_path, text) == [
        "5:65: expected one of positive, negative, got the string 'maybe'"
    ]


def test_no_and_on_stay_strings(tmp_path: Path) -> None:
    """`label: no` is the string 'no' and `mode: on` the choice 'on', not booleans."""
    text = cell_text(tray(", label: no") + "  yumi: {kind: yumi, at: [0, 0], mode: on}\n")
    cell = load(tmp_path, text)
    infeed, yumi = cell.entry("infeed"), cell.entry("yumi")
    assert infeed is not None and yumi is not None
    assert infeed.options["label"] == "no" and yumi.options["mode"] == "on"


def test_on_is_not_a_boolean(tmp_path: Path) -> None:
    """A boolean option refuses `on`, which is a string."""
    text = cell_text("  yumi: {kind: yumi, at: [0, 0], lead_through: on}\n")
    assert problems(tmp_path, text) == ["5:48: expected true or false, got the string 'on'"]


def test_map_option_must_be_a_mapping(tmp_path: Path) -> None:
    """A map option given a list is a type error."""
    text = cell_text("  yumi: {kind: yumi, at: [0, 0], home: [1, 2]}\n")
    assert problems(tmp_path, text) == [
        "5:40: expected a mapping for this option, got a list of 2 items"
    ]


# ----------------------------------------------------------------------------- cross checks


def test_cross_check_reported_at_the_named_option(tmp_path: Path) -> None:
    """A cross-option problem is reported at the option the kind names."""
    assert problems(tmp_path, cell_text(tray(", pitch: 300"))) == [
        "5:61: the slots do not fit: pitch × (cols − 1) is over 500 mm"
    ]


def test_cross_check_on_an_absent_option_is_at_the_entry(tmp_path: Path) -> None:
    """A cross-option problem naming an option not written is reported at the entry."""
    assert problems(tmp_path, cell_text(tray(", parts: partial"))) == [
        "5:11: parts: partial needs fill, the number of full slots"
    ]


def test_cross_check_skipped_when_an_option_is_wrong(tmp_path: Path) -> None:
    """The cross-check does not run on options that already failed their own checks."""
    assert problems(tmp_path, cell_text(tray(", pitch: 300, fill: x"))) == [
        "5:72: expected an integer, got the string 'x'"
    ]


def test_crashing_cross_check_is_a_message(tmp_path: Path) -> None:
    """A kind whose check raises is reported as a problem at the entry, not a traceback."""

    def broken(options: Mapping[str, Any]) -> list[tuple[str, str]]:
        raise ZeroDivisionError("division by zero")

    kinds = {"tray": ElementKind("tray", TRAY.members, TRAY.options, check=broken)}
    assert problems(tmp_path, cell_text(tray()), kinds=kinds) == [
        "5:11: the 'tray' kind could not check these options (ZeroDivisionError: division by "
        "zero); report this to the plugin's authors"
    ]


# ----------------------------------------------------------------------------- many problems


def test_every_problem_of_a_file_is_reported_in_order(tmp_path: Path) -> None:
    """Problems across the whole file come back together, sorted by line and column."""
    text = (
        "format: 1\n"
        "name: c\n"
        "size: [10, x]\n"
        "elements:\n"
        "  yumi: {kind: yumi, at: [0, 0], heading: 200}\n"
        "  infeed: {kind: bin}\n"
        "  good: {kind: tray, at: [0, 0], rows: 2, cols: 3, parts: half, extra: 1}\n"
        "colour: red\n"
    )
    assert problems(tmp_path, text) == [
        "3:12: expected a number, got the string 'x'",
        "5:43: 'heading' must be at most 180, got 200",
        "6:18: unknown element kind 'bin'; installed kinds: test_machine, tray, yumi; "
        "run `episodic plugins list` to see installed plugins",
        "7:59: expected one of empty, partial, full, got the string 'half'",
        "7:65: unknown option 'extra' in element 'good' (kind tray); allowed options: at, cols, "
        "fill, label, parts, pitch, rows",
        "8:1: unknown key 'colour' in the cell file; allowed keys: description, elements, "
        "format, name, size",
    ]
