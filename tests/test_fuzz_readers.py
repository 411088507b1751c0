"""Every reader is total: a mutated file loads or fails with the project's error, in time.

The inputs come from tests/reader_fuzz.py, a seeded mutator (no hypothesis: no new dependency,
and a failure is reproduced from reader, seed and index). A few hundred inputs per reader run
by default; the slow tier, a few thousand more, runs with EPISODIC_FUZZ=full (`make fuzz`,
~2 min), so that `make test` stays well under 10 min. The bus messages' own fuzz test is
tests/test_bus_messages.py. tests/corpus holds inputs that once crashed a reader.
"""

from __future__ import annotations

import os
import time
import traceback
from pathlib import Path
from typing import Any

import pytest
import reader_fuzz
from reader_fuzz import Readers, inputs, project_errors

CORPUS = Path(__file__).resolve().parent / "corpus"
LIMIT_S = 10.0  # no single input may take longer than this
DEFAULT = {"cell": 300, "script": 150, "app": 60, "episode": 300}
# The app reader is the slowest (PyYAML composes the 255-line app in ~0.1 s, then each
# accepted app runs): fewer of its inputs keep the slow tier to minutes (bench/fuzz.py).
SLOW = {"cell": 3000, "script": 2000, "app": 1000, "episode": 3000}
SUFFIX = {"cell": "yaml", "script": "yaml", "app": "yaml", "episode": "jsonl"}


@pytest.fixture
def readers(host: Any, tmp_path: Path) -> Readers:
    return Readers(host.kinds, tmp_path)


def _crashes(readers: Readers, reader: str, seed: int, n: int) -> list[str]:
    """Every input that raised something other than the project's error, or took too long."""
    bad: list[str] = []
    allowed = project_errors()
    for i, data in enumerate(inputs(reader, seed, n)):
        start = time.perf_counter()
        try:
            readers.read(reader, data)
        except allowed:
            pass
        except Exception as exc:  # noqa: BLE001 - what the test looks for
            where = traceback.extract_tb(exc.__traceback__)[-1]
            bad.append(f"{reader} seed {seed} input {i}: {type(exc).__name__}: {exc!s:.200} "
                       f"at {Path(where.filename).name}:{where.lineno}")
        took = time.perf_counter() - start
        if took > LIMIT_S:
            bad.append(f"{reader} seed {seed} input {i}: took {took:.1f} s")
    return bad


@pytest.mark.parametrize("reader", sorted(DEFAULT))
def test_mutated_inputs_load_or_fail_with_the_projects_error(readers: Readers, reader: str) -> None:
    """A few hundred mutated files per reader: no other exception, none over the time limit."""
    assert _crashes(readers, reader, seed=1, n=DEFAULT[reader]) == []


@pytest.mark.slow
@pytest.mark.skipif(os.environ.get("EPISODIC_FUZZ") != "full",
                    reason="the slow fuzz tier: EPISODIC_FUZZ=full (make fuzz)")
@pytest.mark.parametrize("reader", sorted(SLOW))
def test_many_mutated_inputs_load_or_fail_with_the_projects_error(
    readers: Readers, reader: str
) -> None:
    """A few thousand more mutated files per reader, other seeds: the same."""
    assert _crashes(readers, reader, seed=2, n=SLOW[reader]) == []


def _corpus() -> list[tuple[str, Path]]:
    return [(p.parent.name, p) for p in sorted(CORPUS.glob("*/*")) if p.is_file()]


@pytest.mark.parametrize(("reader", "path"), _corpus(), ids=lambda v: getattr(v, "name", v))
def test_an_input_that_once_crashed_is_the_projects_error(
    readers: Readers, reader: str, path: Path
) -> None:
    """Each input of tests/corpus (they crashed a reader once) is refused with a located error."""
    if path.stem.startswith("valid_"):
        readers.read(reader, path.read_bytes())
        return
    with pytest.raises(project_errors()) as info:
        readers.read(reader, path.read_bytes())
    assert ":" in str(info.value) and str(info.value).strip()


def _read_path(readers: Readers, reader: str, path: Path) -> None:
    from episodic_cli.learn.episode import read_episode
    from episodic_cli.learn.tutor_script import load_script
    from episodic_cli.store.app_file import load_app
    from episodic_cli.store.cell_file import load_cell

    {"cell": lambda p: load_cell(p, readers.kinds), "script": load_script, "app": load_app,
     "episode": read_episode}[reader](path)


@pytest.mark.parametrize("reader", sorted(SUFFIX))
def test_a_directory_is_refused(readers: Readers, reader: str, tmp_path: Path) -> None:
    """A directory where a file is meant: the project's error saying so."""
    where = tmp_path / f"dir.{SUFFIX[reader]}"
    where.mkdir()
    with pytest.raises(project_errors(), match="directory"):
        _read_path(readers, reader, where)


@pytest.mark.parametrize("reader", sorted(SUFFIX))
def test_a_fifo_is_refused_without_blocking(readers: Readers, reader: str, tmp_path: Path) -> None:
    """A named pipe nobody writes to: refused at once, never waited on."""
    fifo = tmp_path / f"pipe.{SUFFIX[reader]}"
    os.mkfifo(fifo)
    with pytest.raises(project_errors(), match="FIFO"):
        _read_path(readers, reader, fifo)


@pytest.mark.parametrize("reader", sorted(SUFFIX))
def test_dev_zero_is_refused(readers: Readers, reader: str) -> None:
    """/dev/zero (endless): refused as a device, nothing read."""
    with pytest.raises(project_errors(), match="device"):
        _read_path(readers, reader, Path("/dev/zero"))


@pytest.mark.parametrize("reader", sorted(SUFFIX))
def test_a_huge_file_is_refused_by_its_size(readers: Readers, reader: str, tmp_path: Path) -> None:
    """A file beyond the size limit (sparse: it costs no disk) is refused before it is read."""
    big = tmp_path / f"big.{SUFFIX[reader]}"
    with open(big, "wb") as handle:
        handle.truncate(300 << 20)
    with pytest.raises(project_errors(), match="MiB"):
        _read_path(readers, reader, big)


def test_the_mutator_is_seeded() -> None:
    """The same seed gives the same inputs, so a failure can be reproduced."""
    assert reader_fuzz.inputs("cell", 5, 20) == reader_fuzz.inputs("cell", 5, 20)


class _Hostile:
    """A plugin's API_VERSION whose repr and str raise."""

    def __repr__(self) -> str:
        raise RuntimeError("no repr")

    __str__ = __repr__


def test_plugin_api_versions_are_read_totally() -> None:
    """A plugin's declared API_VERSION, whatever it is, gives a refusal, a warning or neither:
    never an exception (huge numbers, NaN, long strings, objects that cannot be shown)."""
    import random

    from episodic_cli.plugin_version import check_api_version, shown

    rng = random.Random(3)
    values: list[object] = [10**5000, "9" * 5000, "1." + "9" * 5000, -1, 2**63, float("nan"),
                            float("inf"), b"1", "1.2.3", " 1 ", "", None, True, _Hostile(),
                            [1], {"major": 1}, "x" * 100_000, "\x00", 1.5]
    values += [rng.choice(["", "1", "1.", ".1", "01.02", "1.0a", "１"]) + str(rng.randrange(99))
               for _ in range(300)]
    for value in values:
        refusal, warning = check_api_version("p", "dist", value)
        assert refusal is None or isinstance(refusal, str)
        assert warning is None or isinstance(warning, str)
        assert shown(value) is None or len(shown(value) or "") <= 60
