"""A cell is checked as a whole before any sim runs: its layout, and its plugins' setup."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from conftest import REPO, RunCli

from episodic_cli.store.cell_file import load_cell, load_checked_cell
from episodic_cli.store.yamlio import FileErrors

SHIPPED = (REPO / "cells" / "machine_tending.yaml").read_text()


def _cell(tmp_path: Path, old: str, new: str) -> Path:
    assert old in SHIPPED
    path = tmp_path / "cell.yaml"
    path.write_text(SHIPPED.replace(old, new))
    return path


def _errors(path: Path, host: Any, checked: bool = False) -> str:
    read = load_checked_cell if checked else load_cell
    with pytest.raises(FileErrors) as info:
        read(path, host.kinds)
    return str(info.value)


def test_an_element_off_the_table_is_refused_at_its_line(tmp_path: Path, host: Any) -> None:
    """The issue's tray at [5000, -300] on a 1200 × 800 table: refused, at the tray's line."""
    path = _cell(tmp_path, "at: [800, 330]", "at: [5000, -300]")
    assert f"{path}:14:3: element 'bad': at [5000, -300] is off the 1200 × 800 mm table" in (
        _errors(path, host))


def test_an_element_reaching_over_the_edge_is_refused(tmp_path: Path, host: Any) -> None:
    """A tray whose centre is on the table but whose slots hang over its edge."""
    path = _cell(tmp_path, "at: [800, 330]", "at: [1150, 330]")
    assert "element 'bad' reaches beyond the 1200 × 800 mm table" in _errors(path, host)


def test_overlapping_elements_are_refused(tmp_path: Path, host: Any) -> None:
    """Two trays on the same spot: the second names the first and its line."""
    path = _cell(tmp_path, "at: [800, 330]", "at: [600, 390]")
    assert f"{path}:14:3: element 'bad' overlaps 'good' (line 13)" in _errors(path, host)


def test_an_element_out_of_every_arms_reach_is_refused(tmp_path: Path, host: Any) -> None:
    """A tray on the table, but farther than either YuMi arm reaches."""
    path = _cell(tmp_path, "at: [800, 330]", "at: [1100, 720]")
    assert "element 'bad' is out of the reach of every robot arm in the cell" in (
        _errors(path, host))


def test_a_cell_without_a_robot_has_no_reach_to_check(data_dir: Path, host: Any) -> None:
    """A tray on its own is a valid cell: there is no arm that should reach it."""
    assert load_checked_cell(data_dir / "good_tray_only.yaml", host.kinds).elements


def test_a_plugins_setup_refusal_is_the_cells_error(tmp_path: Path, host: Any) -> None:
    """A YuMi home the arm cannot take (the plugin's SimError at setup) names the yumi line."""
    path = _cell(tmp_path, "home: {left: [450, 330]", "home: {left: [450, 30]")
    load_cell(path, host.kinds)  # the file itself reads well
    text = _errors(path, host, checked=True)
    assert text.startswith(f"{path}:9:3: element 'yumi' cannot be set up:")
    assert "minimum reach" in text


def test_cells_validate_reports_the_setup_refusal(run_cli: RunCli, tmp_path: Path) -> None:
    """Through the CLI: exit 2, file:line, no traceback (it once passed, then crashed later)."""
    path = _cell(tmp_path, "home: {left: [450, 330]", "home: {left: [450, 30]")
    done = run_cli("cells", "validate", str(path))
    assert done.returncode == 2 and f"{path}:9:3: element 'yumi'" in done.stderr
    assert "Traceback" not in done.stderr


def test_a_kind_without_a_sim_bridge_still_validates(tmp_path: Path, host: Any) -> None:
    """An element of a kind only ever driven for real (no bridge) is valid in a cell file;
    the world is built of the others."""
    from dataclasses import replace

    kinds = dict(host.kinds)
    kinds["lamp"] = replace(kinds["bin"], name="lamp", bridge=None)
    path = tmp_path / "cell.yaml"
    path.write_text("format: 1\nname: lit\nsize: [400, 300]\nelements:\n"
                    "  infeed: {kind: tray, at: [100, 150]}\n"
                    "  lamp: {kind: lamp, at: [300, 150]}\n")
    assert [e.name for e in load_checked_cell(path, kinds).elements] == ["infeed", "lamp"]


def test_run_reports_the_setup_refusal_as_the_cells_error(run_cli: RunCli, tmp_path: Path) -> None:
    """`run` on that cell: the same error, exit 2, no traceback (the world it builds says so)."""
    path = _cell(tmp_path, "home: {left: [450, 330]", "home: {left: [450, 30]")
    done = run_cli("run", "machine_tending", "--cell", str(path), "--headless", "--library",
                   "apps_library")
    assert done.returncode == 2 and f"{path}:9:3: element 'yumi' cannot be set up" in done.stderr
    assert "Traceback" not in done.stderr
