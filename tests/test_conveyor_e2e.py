"""The conveyor cell end to end: taught from its tutor script, its app run headless.

The conveyor kind comes from the episodic-conveyor plugin, an outside plugin installed in the
project's environment; it is loaded here through its entry point with the first-party ones,
and nothing else that may be installed.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from functools import cache
from pathlib import Path
from typing import Any

import pytest
from conftest import FOREIGN_PLUGINS, RunCli
from sim_support import reach_targets

from episodic_cli.learn.tutor_script import load_script
from episodic_cli.model.asm import Literal
from episodic_cli.model.element import Command
from episodic_cli.model.esm import ElementKind
from episodic_cli.plugins import DISABLE_ENV, list_entry_points, load_plugins
from episodic_cli.run.library_ops import run_headless, teach_headless
from episodic_cli.sim.world import World
from episodic_cli.store.app_file import App
from episodic_cli.store.cell_file import load_cell
from episodic_cli.store.library import Library
from episodic_yumi.kinematics import Pose, Refusal

ROOT = Path(__file__).resolve().parent.parent
CELL = ROOT / "cells" / "conveyor_tending.yaml"
SCRIPT = ROOT / "cells" / "conveyor_tending.teach.yaml"
DISTS = ("episodic-tending", "episodic-yumi", "episodic-conveyor")
APP = "conveyor_tending"
LEFT = "yumi.left_arm"
SORTED_SIX = [("bad", "negative")] * 3 + [("good", "positive")] * 3


@cache
def kinds() -> dict[str, ElementKind]:
    """The first-party kinds and the conveyor, through their entry points.

    The entry points are named, so EPISODIC_DISABLE_PLUGINS (which the test session sets to
    every plugin that is not first-party, the conveyor too) is set aside while they load.
    """
    eps = [ep for ep in list_entry_points() if ep.dist and ep.dist.metadata["Name"] in DISTS]
    with pytest.MonkeyPatch.context() as mp:
        mp.delenv(DISABLE_ENV, raising=False)
        return load_plugins(entry_points=eps, report=False).kinds


@pytest.fixture(scope="module")
def taught(tmp_path_factory: pytest.TempPathFactory) -> tuple[Library, App]:
    """The app taught from the shipped script, in a library of its own (once per module)."""
    library = Library(tmp_path_factory.mktemp("conveyor") / "apps_library")
    k = kinds()
    app = teach_headless(library, APP, load_cell(str(CELL), k), k, load_script(SCRIPT))
    return library, app


def run(taught: tuple[Library, App], cell: Path = CELL) -> tuple[dict[str, Any], World]:
    """Run the taught app headless on a cell; the report and the world it ran in."""
    library, app = taught
    k = kinds()
    worlds: list[World] = []
    report, _ = run_headless(library, app, load_cell(str(cell), k), k,
                             progress=lambda ex: worlds.append(ex.port))
    return report, worlds[-1]


def placed(world: World) -> list[tuple[str | None, str | None]]:
    """Where every part of the cell is, with its true result, sorted."""
    return sorted((p.where, p.result) for p in world.parts())


def cell_variant(tmp: Path, **replace: str) -> Path:
    """The shipped conveyor cell with some text rewritten (regex → replacement)."""
    text = CELL.read_text()
    for pattern, repl in replace.items():
        text, n = re.subn(pattern, repl, text)
        assert n, f"pattern {pattern!r} not in the shipped cell"
    out = tmp / "cell.yaml"
    out.write_text(text)
    return out


@pytest.fixture(scope="module")
def shipped_run(taught: tuple[Library, App]) -> tuple[dict[str, Any], World]:
    """The taught app run once on the shipped cell."""
    return run(taught)


def test_the_demonstration_starts_from_a_part_waiting_at_the_end(
    taught: tuple[Library, App],
) -> None:
    """The learned trigger is the conveyor's part_at_end, as a full tray is for the infeed."""
    assert taught[1].asm.trigger.literals == frozenset({Literal("conveyor", "part_at_end")})


def test_the_taught_app_completes_a_cycle_for_every_part_of_the_feed(
    shipped_run: tuple[dict[str, Any], World],
) -> None:
    """Six parts on the conveyor, six cycles, then the batch is done."""
    report, _ = shipped_run
    assert (report["status"], report["cycles"], report["parts_done"]) == ("completed", 6, 6), \
        report["exception"]


def test_every_part_ends_in_the_tray_of_its_result(
    shipped_run: tuple[dict[str, Any], World],
) -> None:
    """Each positive part is in good, each negative in bad; none on the belt, table or gripper."""
    assert placed(shipped_run[1]) == SORTED_SIX


def test_the_conveyor_is_left_empty_with_its_feed_used_up(
    shipped_run: tuple[dict[str, Any], World],
) -> None:
    """The report counts no part on the belt, and the conveyor has no next part to give."""
    report, world = shipped_run
    assert report["containers"]["conveyor"] == {"negative": 0, "positive": 0, "untested": 0}
    assert world.resolve("conveyor", "next_part") == (
        "conveyor has no part to give (its feed is used up)")


def test_a_longer_feed_runs_to_its_end_without_teaching_again(
    taught: tuple[Library, App], tmp_path: Path,
) -> None:
    """Ten parts (the trays hold six each), fed from the far end as the belt runs: all sorted."""
    report, world = run(taught, cell_variant(tmp_path, **{r"feed: 6": "feed: 10"}))
    assert report["status"] == "completed", report["exception"]
    assert placed(world) == [("bad", "negative")] * 5 + [("good", "positive")] * 5


def test_a_belt_coming_from_below_needs_no_new_teaching(
    taught: tuple[Library, App], tmp_path: Path,
) -> None:
    """The app stores "pick from conveyor", not a path: a belt along +y works the same."""
    cell = cell_variant(tmp_path, **{r"heading: 0, length: 176": "heading: 90, length: 150"})
    report, world = run(taught, cell)
    assert report["status"] == "completed", report["exception"]
    assert placed(world) == SORTED_SIX


def _targets(world: World) -> dict[str, tuple[float, float]]:
    """The conveyor's pick end, and what a tending cell's arm must reach (sim_support)."""
    return {"conveyor": world.resolve("conveyor", "next_part"), **reach_targets(world)}


def test_every_target_of_the_cell_is_within_the_left_arms_reach() -> None:
    """IK succeeds for every target, the pose hitting nothing with the tester's door open."""
    k = kinds()
    world = World(load_cell(str(CELL), k), k)
    assert world.command(Command("tester", "open_door", {}, "tutor")) is None
    world.step(round(1.0 / world.dt))  # the door takes 0.5 s
    arm = world.arms[LEFT]
    shoulder = arm.kin.shoulder_point()
    for name, (x, y) in _targets(world).items():
        dist = ((x - shoulder[0]) ** 2 + (y - shoulder[1]) ** 2) ** 0.5
        assert 120.0 <= dist <= 495.0, f"{name} is {dist:.0f} mm from the left shoulder"
        joints = arm.kin.ik(Pose(x, y, arm.yaw), arm.joints)
        assert not isinstance(joints, Refusal), f"{name}: {joints.reason}"
        _, hit = arm._clearance(joints)
        assert hit is None, f"{name}: {hit.reason}"


def _without_conveyor(disabled: str) -> Mapping[str, str]:
    """EPISODIC_DISABLE_PLUGINS for the CLI: every foreign plugin but the conveyor."""
    names = [n for n in disabled.split(",") if n and n != "conveyor"]
    return {DISABLE_ENV: ",".join(names)}


@pytest.mark.slow
def test_the_cli_teaches_the_cell_and_runs_its_app(run_cli: RunCli, tmp_path: Path) -> None:
    """`episodic teach … --headless` then `episodic run … --headless --json`: completed."""
    env = {**_without_conveyor(FOREIGN_PLUGINS), "EPISODIC_LIBRARY": str(tmp_path)}
    taught = run_cli("teach", str(CELL), "--app", APP, "--script", str(SCRIPT), "--headless",
                     env=env)
    assert taught.returncode == 0, taught.stderr
    ran = run_cli("run", APP, "--headless", "--json", env=env)
    assert ran.returncode == 0, ran.stderr
    report = json.loads(ran.stdout)
    assert (report["status"], report["parts_done"]) == ("completed", 6)


@pytest.mark.parametrize("lock_step", [False, True], ids=["run ahead", "lock-step"])
def test_a_served_conveyor_cell_runs_the_app_as_in_process(
    taught: tuple[Library, App], shipped_run: tuple[dict[str, Any], World], lock_step: bool
) -> None:
    """The plugin's element on a served cell: the same report, run ahead or in lock-step."""
    from episodic_cli.bus.inprocess import InProcessBus
    from episodic_cli.remote.apps import run_headless_remote
    from episodic_cli.remote.server import CellServer

    library, app = taught
    k = kinds()
    cell = load_cell(str(CELL), k)
    bus = InProcessBus("conveyor")
    CellServer(bus, cell, k)
    sessions: list[Any] = []

    def hook(session: Any) -> None:
        session.run_ahead = not lock_step
        sessions.append(session)

    report, _ = run_headless_remote(library, app, cell, k, bus, session_hook=hook)
    direct = dict(shipped_run[0])
    assert {**report, "wall_time_s": 0} == {**direct, "wall_time_s": 0}
    assert (sessions[0].port.requests["run"] > 0) != lock_step
