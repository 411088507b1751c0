"""store/parse_cache: a YAML file's tree kept between commands, used only for the very bytes it
was parsed from, only when trusted, never for a file with a problem."""

from __future__ import annotations

import json
import os
import pickle
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import REPO, cli_env, episodic_main

from episodic_cli.store import parse_cache, yamlio

APP = REPO / "apps_library" / "machine_tending" / "app.yaml"


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A cache folder of this test's own, and no tree remembered in this process."""
    monkeypatch.setenv("EPISODIC_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv(parse_cache.OFF_ENV, raising=False)
    monkeypatch.setattr(parse_cache, "_MEMO", {})
    return tmp_path / "cache" / "parsed"


class Counting:
    """parse_text of one text, counting how often the cache had to call it."""

    def __init__(self, text: str, name: str = "f.yaml") -> None:
        self.text, self.name, self.calls = text, name, 0

    def __call__(self) -> yamlio.Parsed:
        self.calls += 1
        return yamlio.parse_text(self.text, self.name)


def fresh_process(monkeypatch: pytest.MonkeyPatch) -> None:
    """Forget what this process remembered, as a new command would start."""
    monkeypatch.setattr(parse_cache, "_MEMO", {})


def through_cache(parse: Counting) -> yamlio.Parsed:
    return parse_cache.parsed(parse.name, parse.text.encode(), parse)


def test_a_file_parsed_before_is_read_back(cache: Path, monkeypatch) -> None:
    """The same bytes in a later command: the kept tree, equal to a fresh parse, no parsing."""
    parse = Counting(APP.read_text(encoding="utf-8"), str(APP))
    first = through_cache(parse)
    fresh_process(monkeypatch)
    again = through_cache(parse)
    assert (parse.calls, again) == (1, yamlio.parse_text(parse.text, str(APP)))
    assert again == first


def test_changed_bytes_are_parsed_afresh(cache: Path, monkeypatch) -> None:
    """An edited file (other bytes under the same name) is parsed, not taken from the cache."""
    through_cache(Counting("a: 1\n"))
    fresh_process(monkeypatch)
    edited = Counting("a: 2\n")
    assert (through_cache(edited).root.to_python(), edited.calls) == ({"a": 2}, 1)


def test_another_name_is_parsed_afresh(cache: Path, monkeypatch) -> None:
    """The same bytes under another path: parsed, since every node names its file."""
    through_cache(Counting("a: 1\n", "one.yaml"))
    fresh_process(monkeypatch)
    other = Counting("a: 1\n", "two.yaml")
    assert (through_cache(other).root.path, other.calls) == ("two.yaml", 1)


def test_other_parser_code_means_a_fresh_parse(cache: Path, monkeypatch) -> None:
    """A tree kept by other code (yamlio, PyYAML or Python changed since) is not used."""
    parse = Counting("a: 1\n")
    through_cache(parse)
    fresh_process(monkeypatch)
    stamp = parse_cache.code_stamp()
    monkeypatch.setattr(parse_cache, "code_stamp", lambda: stamp + " upgraded")
    through_cache(parse)
    assert parse.calls == 2


def test_a_damaged_cache_file_is_parsed_afresh_and_replaced(cache: Path, monkeypatch) -> None:
    """Garbage in the cache file: the text is parsed, and the file holds a good tree again."""
    parse = Counting("a: [1, 2]\n")
    through_cache(parse)
    (kept,) = cache.iterdir()
    kept.write_bytes(b"\x80\x05not a pickle")
    fresh_process(monkeypatch)
    assert through_cache(parse).root.to_python() == {"a": [1, 2]}
    fresh_process(monkeypatch)
    through_cache(parse)
    assert parse.calls == 2


def test_a_file_others_can_write_is_not_used(cache: Path, monkeypatch) -> None:
    """A cache file the group may write (anyone could have put a pickle there) is ignored."""
    parse = Counting("a: 1\n")
    through_cache(parse)
    (kept,) = cache.iterdir()
    kept.chmod(0o664)
    fresh_process(monkeypatch)
    through_cache(parse)
    assert parse.calls == 2


def test_a_file_of_another_user_is_not_used(cache: Path, monkeypatch) -> None:
    """A cache file (and folder) owned by someone else is ignored."""
    parse = Counting("a: 1\n")
    through_cache(parse)
    fresh_process(monkeypatch)
    monkeypatch.setattr(os, "getuid", lambda: os.stat(cache).st_uid + 1)
    through_cache(parse)
    assert parse.calls == 2


def test_a_pickle_that_builds_anything_else_is_refused(cache: Path, monkeypatch) -> None:
    """A trusted file whose pickle names another callable (os.system) is not unpickled."""
    parse = Counting("a: 1\n")
    through_cache(parse)
    (kept,) = cache.iterdir()
    kept.write_bytes(b"cos\nsystem\n(S'exit 3'\ntR.")
    fresh_process(monkeypatch)
    assert through_cache(parse).root.to_python() == {"a": 1}
    assert parse.calls == 2


def test_a_tree_kept_before_the_node_types_moved_is_parsed_afresh(cache: Path,
                                                                  monkeypatch) -> None:
    """A cache file naming the node types at their former home, store.yamlio, is refused (even
    under this code's stamp), parsed afresh and replaced by one that is read back."""
    from episodic_cli.store import yaml_nodes

    parse = Counting("a: [1, {b: c}]\n")
    path = parse_cache.file_for(parse.name, parse.text.encode())
    path.parent.mkdir(mode=0o700, parents=True)
    types = (yaml_nodes.Parsed, yaml_nodes.Map, yaml_nodes.Seq, yaml_nodes.Scalar)
    for t in types:  # pickled by module and name: as the code before the split wrote them
        monkeypatch.setattr(t, "__module__", "episodic_cli.store.yamlio")
    tree = yamlio.parse_text(parse.text, parse.name)
    path.write_bytes(pickle.dumps((parse_cache._TAG, parse_cache.FORMAT,
                                   parse_cache.code_stamp(), parse.name,
                                   parse.text.encode(), tree)))
    assert b"episodic_cli.store.yamlio" in path.read_bytes()
    path.chmod(0o600)
    for t in types:
        monkeypatch.setattr(t, "__module__", "episodic_cli.store.yaml_nodes")
    assert through_cache(parse) == tree
    fresh_process(monkeypatch)
    assert (through_cache(parse), parse.calls) == (tree, 1)
    assert b"episodic_cli.store.yamlio" not in path.read_bytes()


def test_the_stamp_covers_the_modules_that_make_a_tree(monkeypatch) -> None:
    """The code stamp names the files of the node types, the scalar rules, the composer and
    the limits, wherever they live: an edit to any of them means a fresh parse."""
    from episodic_cli.store import yaml_parse

    stamped: list[str] = []
    real = parse_cache._stat
    monkeypatch.setattr(parse_cache, "_stat", lambda p: stamped.append(str(p)) or real(p))
    parse_cache.code_stamp.__wrapped__()
    makers = {yaml_parse.Map.__module__, yaml_parse.resolve_plain.__module__,
              yaml_parse.__name__, yamlio.__name__, parse_cache.__name__}
    assert {sys.modules[m].__file__ for m in makers} <= set(stamped)


def test_a_file_with_a_problem_is_never_kept(cache: Path, monkeypatch) -> None:
    """A duplicate key: the problem comes back from the parser every time, nothing is kept."""
    parse = Counting("a: 1\na: 2\n")
    first = through_cache(parse)
    fresh_process(monkeypatch)
    again = through_cache(parse)
    assert [str(p) for p in again.problems] == [str(p) for p in first.problems] == [
        "f.yaml:2:1: duplicate key 'a': already defined at line 1, column 1"]
    assert (parse.calls, list(cache.glob("*.pickle"))) == (2, [])


def test_a_syntax_error_is_raised_each_time(cache: Path, monkeypatch) -> None:
    """Broken YAML: the same FileError (file:line:col) on every read, and nothing kept."""
    parse = Counting("a: [1, 2\n")
    errors = []
    for _ in range(2):
        fresh_process(monkeypatch)
        with pytest.raises(yamlio.FileError) as info:
            through_cache(parse)
        errors.append(str(info.value))
    assert errors[0] == errors[1] and errors[0].startswith("f.yaml:2:1: invalid YAML")
    assert not cache.exists() or list(cache.glob("*.pickle")) == []


def test_a_file_about_to_be_replaced_is_not_kept(cache: Path) -> None:
    """keep=False (a save reading the file it replaces): parsed, and no cache file written."""
    parse = Counting("a: 1\n")
    parse_cache.parsed(parse.name, parse.text.encode(), parse, keep=False)
    assert (parse.calls, cache.exists()) == (1, False)


def test_a_big_file_is_not_kept(cache: Path, monkeypatch) -> None:
    """A file over MAX_KEPT_BYTES (lowered here) is parsed each time, and nothing is kept."""
    monkeypatch.setattr(parse_cache, "MAX_KEPT_BYTES", 4)
    parse = Counting("a: 12345\n")
    through_cache(parse)
    assert (parse.calls, cache.exists()) == (1, False)


def test_a_process_remembers_the_last_few_files_only(cache: Path) -> None:
    """The in-process memo holds at most MEMO_SIZE trees, the ones read last."""
    for n in range(parse_cache.MEMO_SIZE + 3):
        through_cache(Counting(f"a: {n}\n"))
    assert [data for _, data in parse_cache._MEMO] == [
        f"a: {n}\n".encode() for n in range(3, parse_cache.MEMO_SIZE + 3)]


def test_turned_off_every_read_parses_and_nothing_is_written(cache: Path, monkeypatch) -> None:
    """EPISODIC_NO_PARSE_CACHE=1: each read parses the text, and no cache folder is made."""
    monkeypatch.setenv(parse_cache.OFF_ENV, "1")
    parse = Counting("a: 1\n")
    through_cache(parse)
    through_cache(parse)
    assert (parse.calls, cache.exists()) == (2, False)


def test_the_cache_folder_is_private(cache: Path) -> None:
    """The folder is made readable and writable by its owner only: the files copy app text."""
    through_cache(Counting("a: 1\n"))
    assert (cache.stat().st_mode & 0o777, next(cache.iterdir()).stat().st_mode & 0o777) == (
        0o700, 0o600)


def test_a_later_command_reads_an_app_without_pyyaml(tmp_path: Path) -> None:
    """Loading the shipped app a second time, in a new process, imports no PyYAML."""
    code = (
        "import sys\n"
        "from episodic_cli.store.app_file import load_app\n"
        f"load_app({str(APP)!r})\n"
        "print('yaml' in sys.modules)\n"
    )
    env = cli_env(EPISODIC_CACHE_DIR=str(tmp_path))
    seen = [subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True,
                           text=True, timeout=60, check=True).stdout for _ in range(2)]
    assert seen == ["True\n", "False\n"]


def test_a_second_headless_run_imports_no_pyyaml(run_python, tmp_path: Path) -> None:
    """`episodic run APP --headless` of the shipped app, run again in a new process, reads its
    app and cell without importing PyYAML, and reports the same."""
    for folder in ("apps_library", "cells"):  # the app names its cell file beside the library
        shutil.copytree(REPO / folder, tmp_path / folder)
    argv = ["run", "machine_tending", "--headless", "--json", "--library",
            str(tmp_path / "apps_library")]
    runs = [episodic_main(run_python, argv, ("yaml",), timeout=120,
                          EPISODIC_CACHE_DIR=str(tmp_path / "cache")) for _ in range(2)]
    done = [d for _, d in runs]
    reports = [json.loads(d.stdout) for d in done]
    for report in reports:
        report.pop("wall_time_s"), report.pop("run")
    assert [{"code": r["code"], "yaml": "yaml" in r["loaded"]} for r, _ in runs] == [
        {"code": 0, "yaml": True}, {"code": 0, "yaml": False}]
    assert reports[0] == reports[1]
