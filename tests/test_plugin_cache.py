"""Plugin discovery remembered between commands: fresh when distributions change, never fatal."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from episodic_cli import plugin_cache


@pytest.fixture
def cache_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("EPISODIC_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("EPISODIC_NO_PLUGIN_CACHE", raising=False)
    return tmp_path / "cache"


def _install(site: Path, dist: str, name: str, value: str) -> None:
    """A distribution's metadata as pip leaves it: a dist-info folder with entry points."""
    info = site / f"{dist.replace('-', '_')}-1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(f"[episodic]\n{name} = {value}\n")


def _names() -> list[str]:
    return [e.name for e in plugin_cache.entry_points("episodic")]


def test_a_second_discovery_reads_the_cache(cache_dir: Path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """With nothing installed meanwhile, the second look does not scan the metadata."""
    first = plugin_cache.entry_points("episodic")
    assert {"tending", "yumi"} <= {e.name for e in first}
    monkeypatch.setattr(plugin_cache, "_scan", lambda group: pytest.fail("scanned again"))
    assert plugin_cache.entry_points("episodic") == first


def test_installing_a_distribution_is_seen_at_once(cache_dir: Path, tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    """A dist-info folder appearing in a sys.path folder makes the next look scan again."""
    site = tmp_path / "site"
    site.mkdir()
    monkeypatch.setattr(sys, "path", [*sys.path, str(site)])
    assert "newkind" not in _names()
    _install(site, "episodic-newkind", "newkind", "newkind_mod:plugin")
    assert "newkind" in _names()
    found = next(e for e in plugin_cache.entry_points("episodic") if e.name == "newkind")
    assert (found.dist_name, found.version, found.value) == (
        "episodic-newkind", "1.0", "newkind_mod:plugin")


def test_a_damaged_cache_is_ignored_and_written_anew(cache_dir: Path) -> None:
    """Garbage in the cache file: discovery scans, answers, and leaves a good file."""
    good = _names()
    path = plugin_cache.cache_file()
    path.write_bytes(b"\x00{not json")
    assert _names() == good
    assert path.read_text().startswith("{")


def test_an_unwritable_cache_dir_only_costs_the_scan(tmp_path: Path,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    """A cache folder that cannot be made (a file is in the way): discovery still answers."""
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("EPISODIC_CACHE_DIR", str(blocker / "cache"))
    assert {"tending", "yumi"} <= set(_names())


def test_a_cached_entry_point_loads_its_object() -> None:
    """`module:attr` loads as importlib.metadata's EntryPoint.load would."""
    ep = plugin_cache.FoundEntryPoint("x", "episodic_cli.plugin_cache:FoundEntryPoint",
                                      "episodic", "d", "1")
    assert ep.load() is plugin_cache.FoundEntryPoint
