"""The executor and verify decide on a refusal's code, never on the words of its sentence; a
command refused when issued stops the run with its code beside the sentence."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from teach_support import CELL, kinds

from episodic_cli.api import MotionStatus
from episodic_cli.model.asm import CMD, RM, Action, Asm, AsmState, Condition
from episodic_cli.model.element import Command
from episodic_cli.model.roles import Refusal, RefusalCode
from episodic_cli.remote.checks import arm_view
from episodic_cli.remote.messages import CellInfo
from episodic_cli.remote.mirror import Mirror
from episodic_cli.run.executor import EXCEPTION, ExceptionInfo, Executor
from episodic_cli.run.report import run_report
from episodic_cli.run.session import Session
from episodic_cli.run.verify import _advice
from episodic_cli.store.cell_file import load_cell

ARM = "r.left_arm"
HOME = (10.0, 20.0)
MOVE = AsmState("s1", RM, ARM, (Action("move_to", ARM, target={"point": [300.0, 200.0]}),),
                label="move left arm")


@dataclass
class Port:
    """A cell whose one arm takes every command and stops every goal with ``refused``."""

    refused: Refusal
    tick: int = 0
    dt: float = 0.01
    elements: dict[str, Any] = field(default_factory=dict)
    commands: list[Command] = field(default_factory=list)

    def subscribe(self, fn: Any) -> None:
        """No element changes state in this cell."""

    def motion(self, arm: str) -> MotionStatus:
        return MotionStatus(False, False, self.refused)

    def resolve(self, element: str, slot: str | None) -> tuple[float, float] | str:
        return HOME if slot == "home" else "nowhere"

    def command(self, cmd: Command) -> Refusal | None:
        self.commands.append(cmd)
        return None

    def container_contents(self) -> dict[str, dict[str, int]]:
        return {}


def run(refused: Refusal, ticks: int = 3) -> tuple[Executor, Port]:
    """An executor on the one-motion ASM, ticked ``ticks`` times."""
    port = Port(refused)
    ex = Executor(Asm((MOVE,), (), Condition(), "s1"), port, roles={ARM: "robot_arm"})
    for _ in range(ticks):
        port.tick += 1
        ex.tick()
    return ex, port


def moves(port: Port) -> list[dict[str, Any]]:
    """The move_to commands' arguments, in order."""
    return [dict(c.args) for c in port.commands if c.name == "move_to"]


def test_a_collision_coded_refusal_is_tried_again_through_home() -> None:
    """Code COLLISION, whatever the words: the executor goes once more, via the arm's home."""
    _, port = run(Refusal(RefusalCode.COLLISION, "r.left_arm: blocked"))
    assert moves(port)[1] == {"target": [300.0, 200.0], "via": [list(HOME)]}


def test_a_sentence_saying_collision_without_the_code_is_no_detour() -> None:
    """Another code with "collision" in its sentence stops the run at once."""
    ex, port = run(Refusal(RefusalCode.OTHER, "r.left_arm: collision ahead: who knows"))
    assert (ex.status, len(moves(port))) == (EXCEPTION, 1)


def test_the_protective_stop_keeps_the_refusals_code() -> None:
    """The exception (and so the run report) carries the code beside the sentence."""
    ex, _ = run(Refusal(RefusalCode.OUT_OF_REACH, "r.left_arm: out of reach: far"))
    assert ex.exception is not None
    assert (ex.exception.to_json()["code"], ex.exception.reason) == (
        "out_of_reach", "r.left_arm: out of reach: far")


def issued(st: AsmState) -> dict[str, Any]:
    """The run report's exception after the shipped cell's executor entered `st` alone."""
    k = kinds()
    session = Session(load_cell(str(CELL), k), k, seed=0)
    ex = session.start_run(Asm((st,), (), Condition(), st.id))
    for _ in range(3):
        session.step()
    exception: dict[str, Any] = run_report("t", "c", ex, 0.0, 0.0)["exception"]
    return exception


def test_a_command_the_element_does_not_take_now_stops_with_its_code() -> None:
    """start_test on an empty tester, refused when issued: code not_valid, sentence as ever."""
    st = AsmState("s1", CMD, None, (Action("start_test", "tester"),), label="start the test")
    e = issued(st)
    assert (e["kind"], e["code"], e["reason"]) == (
        "command", "not_valid", "cannot start the test: tester: start_test is not valid in "
        "machine_empty (valid in: machine_full)")


def test_a_move_refused_when_issued_stops_with_the_arms_code() -> None:
    """A move_to out of the arm's reach, refused by its bridge at once: code out_of_reach."""
    arm = "yumi.left_arm"
    st = AsmState("s1", RM, arm, (Action("move_to", arm, target={"point": [1150.0, 700.0]}),),
                  label="move far")
    e = issued(st)
    assert (e["kind"], e["code"]) == ("command", "out_of_reach")
    assert e["reason"].startswith(f"cannot move far: {arm}: out of reach: ")


def test_the_episode_keeps_a_refused_commands_sentence(tmp_path: Path) -> None:
    """A command refused while teaching is recorded with its sentence, as before the code."""
    k = kinds()
    session = Session(load_cell(str(CELL), k), k, seed=0)
    session.start_recording(tmp_path / "e.jsonl")
    said = session.lead.command("tester", "start_test")
    path = session.stop_recording()
    records = [json.loads(line) for line in path.read_text().splitlines()]
    refused = [r["refused"] for r in records if r.get("ev") == "cmd"]
    assert said is not None and refused == [said]
    assert said == "tester: start_test is not valid in machine_empty (valid in: machine_full)"


def test_verify_advises_a_clear_way_for_a_collision_by_its_code() -> None:
    """A refused motion coded COLLISION gets the advice to show the motion on a clear way."""
    info = ExceptionInfo("s1", ARM, None, "r.left_arm: blocked", kind="command",
                         code=RefusalCode.COLLISION)
    assert _advice(info).startswith("show that motion again, on a way clear of the obstacle")


def test_verify_gives_the_general_advice_for_other_refusals() -> None:
    """A refusal whose sentence says collision but whose code does not gets the plain advice."""
    info = ExceptionInfo("s1", ARM, None, "collision ahead", kind="command",
                         code=RefusalCode.OTHER)
    assert _advice(info) == "show that step again: the cell could not do it as learned"


def test_an_arm_view_carries_the_refusals_code_on_the_bus() -> None:
    """[x, y, yaw, busy, reached, refusal, code] is a valid arm view."""
    view = [1.0, 2.0, 0.0, False, False, "r.left_arm: blocked", "collision"]
    assert arm_view(view) == view


def test_an_arm_view_from_an_older_peer_has_no_code() -> None:
    """The six entries an older cell sends are still read."""
    view = [1.0, 2.0, 0.0, False, False, "r.left_arm: blocked"]
    assert arm_view(view) == view


def test_an_arm_view_with_a_malformed_code_is_refused() -> None:
    """A code that is not a name makes the view invalid."""
    assert arm_view([1.0, 2.0, 0.0, False, False, "x", 7]) is None


def mirrored(view: list[Any]) -> MotionStatus:
    """The motion a remote client's mirror reads from an arm view."""
    info = CellInfo("h1", "c", 0, 0, 0.01, {}, {}, [])
    mirror = Mirror("c", info, {})
    mirror.take_view({ARM: view}, {}, [])
    return mirror.motion(ARM)


def test_a_remote_client_reads_the_code_a_cell_sent() -> None:
    """The mirror's motion has the refusal the served cell's arm has, code and text."""
    got = mirrored([1.0, 2.0, 0.0, False, False, "r.left_arm: blocked", "collision"])
    assert got.refused == Refusal(RefusalCode.COLLISION, "r.left_arm: blocked")


def test_a_remote_client_reads_an_older_cells_refusal_as_other() -> None:
    """An arm view without a code (an older cell) gives a refusal coded OTHER, text kept."""
    got = mirrored([1.0, 2.0, 0.0, False, False, "r.left_arm: collision ahead"])
    assert got.refused == Refusal(RefusalCode.OTHER, "r.left_arm: collision ahead")
