"""The strict YAML reader: node tree, marks, core-schema scalars, errors, schema helpers."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest

from episodic_cli.store.yamlio import (
    FileError,
    FileErrors,
    Map,
    Problems,
    Scalar,
    Seq,
    as_bool,
    as_enum,
    as_int,
    as_number,
    as_point,
    as_size,
    as_str,
    as_str_list,
    check_keys,
    expect_map,
    load_file,
    load_text,
    parse_text,
)


def load(text: str) -> Map:
    node = load_text(text, "t.yaml")
    assert isinstance(node, Map)
    return node


def value_of(text: str) -> object:
    node = load(f"v: {text}\n").get("v")
    assert node is not None
    return node.to_python()


def error_of(text: str) -> FileError:
    with pytest.raises(FileError) as info:
        load_text(text, "t.yaml")
    return info.value


def where(err: FileError) -> tuple[int, int]:
    return err.line, err.col


# ----------------------------------------------------------------------------- errors


def test_file_error_str_is_path_line_col_message() -> None:
    """A FileError prints as path:line:col: message."""
    assert str(FileError("a.yaml", 3, 7, "boom")) == "a.yaml:3:7: boom"


def test_file_error_survives_pickling() -> None:
    """A FileError keeps its fields through pickle (sent across processes)."""
    err = pickle.loads(pickle.dumps(FileError("a.yaml", 3, 7, "boom")))
    assert (err.path, err.line, err.col, err.message) == ("a.yaml", 3, 7, "boom")


def test_file_errors_sorted_one_per_line() -> None:
    """FileErrors sorts its errors by position and prints one per line."""
    errs = FileErrors(
        [FileError("a", 5, 1, "late"), FileError("a", 2, 9, "b"), FileError("a", 2, 3, "a")]
    )
    assert str(errs) == "a:2:3: a\na:2:9: b\na:5:1: late"


def test_file_errors_refuses_empty_list() -> None:
    """FileErrors with nothing in it is a programming error."""
    with pytest.raises(ValueError):
        FileErrors([])


# ----------------------------------------------------------------------------- tree and marks


def test_nodes_carry_one_based_marks() -> None:
    """Keys, values and list items know their 1-based line and column."""
    root = load("a: 1\nb:\n  - x\n  - {c: 2}\n")
    key = root.key_node("b")
    seq = root.get("b")
    assert key is not None and (key.line, key.col) == (2, 1)
    assert isinstance(seq, Seq) and (seq.line, seq.col) == (3, 3)
    inner = seq.items[1]
    assert isinstance(inner, Map) and (inner.line, inner.col) == (4, 5)
    c = inner.get("c")
    assert c is not None and (c.line, c.col) == (4, 9)


def test_nodes_carry_the_path() -> None:
    """Every node knows the file it came from, for errors raised later."""
    root = load_text("a: [1]\n", "cells/x.yaml")
    assert isinstance(root, Map)
    seq = root.get("a")
    assert isinstance(seq, Seq) and seq.items[0].path == "cells/x.yaml"


def test_map_keeps_file_order_and_converts_to_python() -> None:
    """Map.keys() is in file order and to_python() gives plain dicts and lists."""
    root = load("z: 1\na: [1, {b: null}]\n")
    assert root.keys() == ("z", "a")
    assert root.to_python() == {"z": 1, "a": [1, {"b": None}]}


def test_map_get_missing_key_returns_default() -> None:
    """Map.get on a key that is absent returns the default."""
    root = load("a: 1\n")
    fallback = Scalar(0, 1, 1)
    assert root.get("b") is None and root.get("b", fallback) is fallback


def test_map_tells_true_from_one() -> None:
    """Keys `true` and `1` are different keys even though True == 1 in Python."""
    root = load("true: a\n1: b\n")
    node = root.get(1)
    assert node is not None and node.to_python() == "b"


# ----------------------------------------------------------------------------- scalars


@pytest.mark.parametrize("text", ["no", "No", "on", "off", "yes", "y", "n", "OFF"])
def test_yaml11_booleans_stay_strings(text: str) -> None:
    """`yes`/`no`/`on`/`off` are strings, as in YAML 1.2, not booleans."""
    assert value_of(text) == text


@pytest.mark.parametrize(
    ("text", "expected"), [("true", True), ("False", False), ("TRUE", True), ("tRuE", True)]
)
def test_true_false_in_any_case_are_booleans(text: str, expected: bool) -> None:
    """`true` and `false` in any case are booleans."""
    assert value_of(text) is expected


@pytest.mark.parametrize(
    ("text", "expected"),
    [("12", 12), ("-3", -3), ("+4", 4), ("0x1f", 31), ("0o17", 15), ("007", 7)],
)
def test_integers(text: str, expected: int) -> None:
    """Core-schema integers, including hex and octal, become ints."""
    value = value_of(text)
    assert type(value) is int and value == expected


@pytest.mark.parametrize(
    ("text", "expected"),
    [("1e3", 1000.0), (".5", 0.5), ("-2.5", -2.5), ("5.", 5.0), ("1.5E-2", 0.015)],
)
def test_floats(text: str, expected: float) -> None:
    """Core-schema floats, including 1e3 and .5, become floats."""
    value = value_of(text)
    assert type(value) is float and value == expected


@pytest.mark.parametrize("text", ["null", "Null", "~", ""])
def test_nulls(text: str) -> None:
    """`null`, `~` and an empty value are None."""
    assert value_of(text) is None


@pytest.mark.parametrize("text", ["'true'", '"12"', "'null'", '"no"', "''", "|\n  1\n"])
def test_quoted_and_block_scalars_are_strings(text: str) -> None:
    """A quoted or block scalar is always a string."""
    assert isinstance(value_of(text), str)


def test_dates_stay_strings() -> None:
    """A date is a string (no YAML 1.1 timestamps)."""
    assert value_of("2001-12-14") == "2001-12-14"


def test_standard_tags_are_honoured() -> None:
    """`!!str 12` is a string and `!!float 3` a float."""
    assert value_of("!!str 12") == "12" and value_of("!!float 3") == 3.0


def test_standard_tag_with_a_wrong_value_is_an_error() -> None:
    """`!!int abc` is an error at the value."""
    err = error_of("a: !!int abc\n")
    assert where(err) == (1, 4) and err.message == "!!int: expected an integer, got 'abc'"


def test_unknown_tag_is_an_error() -> None:
    """A custom tag is refused at the tagged node."""
    err = error_of("a:\n  b: !thing 1\n")
    assert where(err) == (2, 6) and err.message == "unsupported tag '!thing'"


# ----------------------------------------------------------------------------- bad documents


def test_duplicate_key_is_reported_at_the_second() -> None:
    """A duplicate key is an error at the second one, naming the first's line."""
    err = error_of("a: 1\nb: 2\n  # c\na: 3\n")
    assert str(err) == "t.yaml:4:1: duplicate key 'a': already defined at line 1, column 1"


def test_duplicate_key_in_a_flow_mapping() -> None:
    """A duplicate key inside `{...}` points at its own column."""
    err = error_of("x:\n  e: {kind: tray, kind: bin}\n")
    assert where(err) == (2, 19)


def test_parse_text_collects_every_duplicate() -> None:
    """parse_text keeps the first of each duplicate and reports all of them."""
    parsed = parse_text("a: 1\na: 2\nb: 3\nb: 4\n", "t.yaml")
    assert [where(p) for p in parsed.problems] == [(2, 1), (4, 1)]
    assert parsed.root.to_python() == {"a": 1, "b": 3}


def test_syntax_error_has_the_mark_of_the_problem() -> None:
    """An unclosed flow mapping is reported where the parser got stuck, with its context."""
    err = error_of("a: {x: 1\nb: 2\n")
    assert where(err) == (2, 2)
    assert err.message == (
        "invalid YAML: expected ',' or '}', but got ':' "
        "(in a flow mapping that starts at line 1, column 4)"
    )


def test_tab_indentation_is_a_syntax_error() -> None:
    """A tab used for indentation is reported at the tab."""
    err = error_of("a:\n\tb: 1\n")
    assert where(err) == (2, 1) and err.message.startswith("invalid YAML: found character")


def test_second_document_is_an_error() -> None:
    """A second `---` document is an error at its start."""
    err = error_of("a: 1\n---\nb: 2\n")
    assert where(err) == (2, 1) and "a second document" in err.message


def test_control_character_is_an_error_at_its_position() -> None:
    """A control character is reported at its own line and column."""
    err = error_of("a: 1\nb: x\x07\n")
    assert where(err) == (2, 5) and "#x0007" in err.message


def test_alias_is_refused() -> None:
    """Aliases are refused with a clear message at the alias."""
    err = error_of("a: &base 1\nb: *base\n")
    assert where(err) == (2, 4) and err.message.startswith("aliases (*name) are not supported")


def test_merge_key_is_refused() -> None:
    """`<<` merge keys are refused at the key."""
    err = error_of("a:\n  <<: {x: 1}\n")
    assert where(err) == (2, 3) and err.message.startswith("merge keys (<<) are not supported")


def test_complex_key_is_refused() -> None:
    """A list used as a key is refused."""
    err = error_of("? [1, 2]\n: x\n")
    assert where(err) == (1, 3) and "a key must be a single value" in err.message


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n"])
def test_empty_document(text: str) -> None:
    """A file with no document says so at 1:1."""
    err = error_of(text)
    assert str(err) == "t.yaml:1:1: the file is empty"


def test_missing_file(tmp_path: Path) -> None:
    """A missing file is a FileError at 1:1 with the OS's reason."""
    path = tmp_path / "nope.yaml"
    with pytest.raises(FileError) as info:
        load_file(path)
    assert str(info.value) == f"{path}:1:1: cannot read file: No such file or directory"


def test_folder_instead_of_file(tmp_path: Path) -> None:
    """Reading a folder is a FileError, not a traceback."""
    with pytest.raises(FileError) as info:
        load_file(tmp_path)
    assert info.value.message.startswith("cannot read file: ")


def test_not_utf8_file(tmp_path: Path) -> None:
    """A file that is not UTF-8 is a FileError at the first byte that is not."""
    path = tmp_path / "latin1.yaml"
    path.write_bytes("name: caf\u00e9\n".encode("latin-1"))
    with pytest.raises(FileError) as info:
        load_file(path)
    assert where(info.value) == (1, 10) and "not UTF-8" in info.value.message


def test_load_file_reads_with_byte_order_mark(tmp_path: Path) -> None:
    """A UTF-8 byte order mark at the start is ignored."""
    path = tmp_path / "bom.yaml"
    path.write_bytes(b"\xef\xbb\xbfa: 1\n")
    assert load_file(path).to_python() == {"a": 1}


# ----------------------------------------------------------------------------- schema helpers


def node_of(text: str) -> Scalar | Seq | Map:
    node = load(f"v: {text}\n").get("v")
    assert node is not None
    return node


def helper_error(helper: object, text: str, *args: object) -> FileError:
    with pytest.raises(FileError) as info:
        helper(node_of(text), *args)  # type: ignore[operator]
    return info.value


def test_as_number_refuses_a_string() -> None:
    """as_number on a word says what it got, at the value."""
    err = helper_error(as_number, "abc")
    assert str(err) == "t.yaml:1:4: expected a number, got the string 'abc'"


def test_as_number_refuses_a_boolean() -> None:
    """Booleans are not numbers."""
    assert helper_error(as_number, "true").message == "expected a number, got the boolean true"


def test_as_number_refuses_infinity() -> None:
    """.inf is a YAML float but not a usable number."""
    assert (
        helper_error(as_number, ".inf").message == "expected a finite number, got the number .inf"
    )


def test_as_number_accepts_ints_as_floats() -> None:
    """An integer is a number and comes back as a float."""
    value = as_number(node_of("60"))
    assert type(value) is float and value == 60.0


def test_as_int_refuses_a_float() -> None:
    """as_int on 2.5 names the number."""
    assert helper_error(as_int, "2.5").message == "expected an integer, got the number 2.5"


def test_as_int_refuses_a_boolean() -> None:
    """Booleans are not integers."""
    assert helper_error(as_int, "false").message == "expected an integer, got the boolean false"


def test_as_int_refuses_an_empty_value() -> None:
    """An empty value is described as such."""
    assert helper_error(as_int, "").message == "expected an integer, got an empty value"


def test_as_str_refuses_a_number_and_suggests_quotes() -> None:
    """as_str on 2024 suggests quoting it."""
    err = helper_error(as_str, "2024")
    assert err.message == (
        "expected a string, got the integer 2024 (write it in quotes, '2024', to make it a string)"
    )


def test_as_bool_refuses_yes() -> None:
    """`yes` is a string, so a boolean field refuses it."""
    assert helper_error(as_bool, "yes").message == "expected true or false, got the string 'yes'"


def test_as_point_reads_two_numbers() -> None:
    """as_point gives a pair of floats."""
    assert as_point(node_of("[330, 4.5e2]")) == (330.0, 450.0)


def test_as_point_refuses_three_numbers() -> None:
    """A point of three numbers is refused at the list."""
    err = helper_error(as_point, "[1, 2, 3]")
    assert err.message == "expected a point [x, y], got a list of 3 items"


def test_as_point_reports_the_bad_coordinate() -> None:
    """A non-number inside a point is reported at that item."""
    err = helper_error(as_point, "[1, x]")
    assert where(err) == (1, 8) and err.message == "expected a number, got the string 'x'"


def test_as_size_refuses_zero() -> None:
    """A size must be greater than 0, reported at the offending part."""
    err = helper_error(as_size, "[10, 0]")
    assert where(err) == (1, 9) and err.message == "the height must be greater than 0, got 0"


def test_as_str_list_reports_the_bad_item() -> None:
    """A non-string in a list of strings is reported at the item."""
    err = helper_error(as_str_list, "[a, 3]")
    assert where(err) == (1, 8) and err.message.startswith("expected a string, got the integer 3")


def test_as_str_list_refuses_a_single_string() -> None:
    """A bare string is not a list of strings."""
    err = helper_error(as_str_list, "a")
    assert err.message == "expected a list of strings, got the string 'a'"


def test_as_enum_lists_the_choices_and_suggests() -> None:
    """as_enum lists the choices and suggests the closest."""
    err = helper_error(as_enum, "ful", ("empty", "full"))
    assert err.message == "expected one of empty, full, got the string 'ful' (did you mean 'full'?)"


def test_as_enum_does_not_take_true_for_one() -> None:
    """`true` is not the choice 1."""
    err = helper_error(as_enum, "true", (1, 2))
    assert err.message == "expected one of 1, 2, got the boolean true"


def test_expect_map_names_what_it_wanted() -> None:
    """expect_map says what should have been a mapping."""
    err = helper_error(expect_map, "[1]", "the tray")
    assert err.message == "expected a mapping for the tray, got a list of 1 item"


def test_check_keys_reports_unknown_and_missing() -> None:
    """check_keys reports an unknown key at the key and a missing one at the mapping."""
    root = load("x: 1\nnmae: a\n")
    with pytest.raises(FileErrors) as info:
        check_keys(root, {"name"}, {"x", "size"}, "the cell file")
    assert [str(e) for e in info.value.errors] == [
        "t.yaml:1:1: the cell file is missing the required key 'name'",
        "t.yaml:2:1: unknown key 'nmae' in the cell file (did you mean 'name'?); "
        "allowed keys: name, size, x",
    ]


def test_check_keys_passes_a_good_mapping() -> None:
    """check_keys is silent when every key is allowed and the required ones are there."""
    check_keys(load("name: a\n"), {"name"}, {"size"}, "the cell file")


def test_problems_collects_from_several_checks() -> None:
    """Problems.attempt records each failure and raise_if_any raises them all."""
    root = load("a: x\nb: y\n")
    problems = Problems()
    got = [problems.attempt(as_int, root.get(k)) for k in ("a", "b")]
    assert got == [None, None]
    with pytest.raises(FileErrors) as info:
        problems.raise_if_any()
    assert [where(e) for e in info.value.errors] == [(1, 4), (2, 4)]


# ----------------------------------------------------------------------------- limits


def test_nesting_deeper_than_the_limit_is_a_file_error() -> None:
    """400 nested lists (a RecursionError in PyYAML's composer, once): refused where the
    limit is crossed."""
    from episodic_cli.store.yamlio import MAX_DEPTH

    with pytest.raises(FileError, match=f"nested deeper than {MAX_DEPTH} levels") as info:
        load_text("a: " + "[" * 400 + "]" * 400)
    assert where(info.value) == (1, 4 + MAX_DEPTH - 1)


def test_more_values_than_the_limit_is_a_file_error(monkeypatch: pytest.MonkeyPatch) -> None:
    """A file of more values than MAX_NODES is refused before it is all composed (the limit
    lowered to 1000 here: composing 200000 values takes PyYAML seconds)."""
    from episodic_cli.store import yamlio

    monkeypatch.setattr(yamlio, "MAX_NODES", 1000)
    with pytest.raises(FileError, match="more than 1000 values") as info:
        load_text("[" + "1, " * 5000 + "1]")
    assert where(info.value) == (1, 2 + 3 * 999)


def test_a_value_longer_than_the_limit_is_a_file_error() -> None:
    """One string of more than MAX_SCALAR characters: refused at it."""
    from episodic_cli.store.yamlio import MAX_SCALAR

    with pytest.raises(FileError, match="longer than") as info:
        load_text("a: 1\nb: " + "x" * (MAX_SCALAR + 1))
    assert where(info.value) == (2, 4)


def test_an_integer_beyond_float_range_is_not_a_number() -> None:
    """1 followed by 400 zeros where a number is meant (an OverflowError, once)."""
    from episodic_cli.store.yamlio import as_number

    with pytest.raises(FileError, match="a number of a sensible size"):
        as_number(load_text("1" + "0" * 400))


def test_a_huge_integer_is_shown_by_its_length() -> None:
    """format_number of a 400-digit integer says how long it is (no float overflow)."""
    from episodic_cli.store.yamlio import format_number

    assert format_number(10**400) == "a number of 401 digits"
