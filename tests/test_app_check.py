"""An app is checked as the executor will use it, when it is read: each problem at its line."""

from __future__ import annotations

import copy
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml
from conftest import REPO, RunCli

from episodic_cli.store.app_file import load_app_text
from episodic_cli.store.yamlio import FileErrors

SHIPPED = REPO / "apps_library" / "machine_tending"
APP = yaml.safe_load((SHIPPED / "app.yaml").read_text())


def _text(edit: Callable[[dict[str, Any]], None]) -> str:
    app = copy.deepcopy(APP)
    edit(app)
    return yaml.safe_dump(app, sort_keys=False, allow_unicode=True)


def _error(edit: Callable[[dict[str, Any]], None]) -> str:
    with pytest.raises(FileErrors) as info:
        load_app_text(_text(edit), "app.yaml")
    return str(info.value)


def test_the_shipped_app_passes() -> None:
    """The learned app has everything the executor needs."""
    assert load_app_text((SHIPPED / "app.yaml").read_text()).asm.states


def test_a_state_without_actions_is_refused() -> None:
    """`do: []` (an IndexError at the loop's start, once) is named at the state's do."""
    assert "a RM state needs an action in do, got none" in _error(
        lambda a: a["states"][0].__setitem__("do", []))


def test_a_motion_without_a_target_is_refused() -> None:
    """A move with no target (a KeyError when resolved, once)."""
    assert "a motion (RM) state's action needs a target" in _error(
        lambda a: a["states"][0]["do"][0].pop("target"))


def test_a_move_in_a_command_state_needs_a_target_too() -> None:
    """The executor issues an action by what it does: a move_to in a CMD state, no target."""
    def edit(a: dict[str, Any]) -> None:
        next(s for s in a["states"] if s["type"] == "CMD")["do"][0]["do"] = "move_to"

    assert "a move_to action needs a target" in _error(edit)


def test_a_motion_without_an_arm_is_refused() -> None:
    """A move of no arm (a KeyError in the sim, once)."""
    assert "a motion (RM) state needs the arm that moves" in _error(
        lambda a: a["states"][0].__setitem__("arm", None))


def test_a_transition_into_a_fixed_state_is_refused() -> None:
    """A transition to `init`, which the executor cannot enter (a KeyError, once)."""
    assert "a transition goes to 'init', which is not a learned state" in _error(
        lambda a: a["transitions"][0].__setitem__("to", "init"))


def test_a_duration_beyond_a_day_is_refused() -> None:
    """duration_s 1e300 (an OverflowError computing the deadline, once)."""
    assert "expected a duration of at most 86400 s" in _error(
        lambda a: a["states"][0].__setitem__("duration_s", 1e300))


def test_states_without_a_first_cannot_start() -> None:
    """first: null with states: the loop can never start."""
    assert "no first state: its loop cannot start" in _error(lambda a: a.__setitem__("first", None))


def test_a_trigger_that_can_never_hold_is_refused() -> None:
    """infeed both full and empty: the trigger never holds."""
    assert "it can never hold, so the loop cannot start" in _error(
        lambda a: a.__setitem__("trigger", ["infeed=full", "infeed=empty"]))


def test_the_error_names_the_line_in_app_yaml() -> None:
    """The position is the offending key's, not the file's start."""
    text = _error(lambda a: a["states"][2].__setitem__("do", []))
    line = int(text.split(":")[1])
    assert _text(lambda a: a["states"][2].__setitem__("do", [])).splitlines()[line - 1].strip(
    ).startswith("do:")


def test_run_refuses_an_unknown_command_before_the_sim(run_cli: RunCli, tmp_path: Path) -> None:
    """A gripper told to `squeeze`: exit 2 at the action's line, the kind's commands listed."""
    lib = tmp_path / "lib"
    shutil.copytree(SHIPPED, lib / "machine_tending")
    path = lib / "machine_tending" / "app.yaml"
    path.write_text(path.read_text().replace("{do: close, element: yumi.left_gripper}",
                                             "{do: squeeze, element: yumi.left_gripper}", 1))
    done = run_cli("run", "machine_tending", "--headless", "--library", str(lib), "--cell",
                   "cells/machine_tending.yaml")
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert f"{path}:" in done.stderr and "no command 'squeeze' (its commands: close, open)" in (
        done.stderr)


def test_an_asm_sent_over_the_bus_is_checked_too() -> None:
    """A run_ahead's ASM (plain data from a client) with a state of no action is refused."""
    from dataclasses import replace

    from episodic_cli.store.app_write import asm_data
    from episodic_cli.store.asm_read import asm_of

    asm = load_app_text((SHIPPED / "app.yaml").read_text()).asm
    broken = replace(asm, states=(replace(asm.states[0], actions=()), *asm.states[1:]))
    with pytest.raises(FileErrors, match="needs an action in do"):
        asm_of(asm_data(broken), "run_ahead asm")
