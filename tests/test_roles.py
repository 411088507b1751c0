"""The role contract (model/roles.py): checked when a plugin registers a kind, and its values."""

from __future__ import annotations

import subprocess
from collections.abc import Callable
from dataclasses import replace
from importlib import metadata
from pathlib import Path

import pytest
from plugin_support import Provides, write_dist

from episodic_cli.api import CommandSpec, ElementKind, Member, StateMachine, StateSpec
from episodic_cli.model.roles import (
    DEFAULT_ROBOT,
    Refusal,
    RefusalCode,
    arm_element,
    arm_of,
    contract_problems,
    gripper_element,
    refusal_from,
    robot_of,
)
from episodic_cli.plugins import PluginHost, load_plugins
from episodic_cli.store.cell_file import load_cell
from episodic_cli.store.yamlio import FileErrors
from episodic_tending.kinds import TRAY
from episodic_yumi.kinds import ARM, YUMI_KIND

RunCli = Callable[..., "subprocess.CompletedProcess[str]"]
EntryPoints = list[metadata.EntryPoint]

# A one-armed robot whose arm never reports that it moves.
STILL_ARM = StateMachine(
    name="still_arm", role="robot_arm",
    states=(StateSpec("standstill", "Standstill"),), transitions=(),
    commands=(CommandSpec("move_to"), CommandSpec("stop")),
)
STILL_KIND = ElementKind(name="still_robot", members=(Member("arm", STILL_ARM),))
MISSING = ("element kind 'still_robot', member arm (machine 'still_arm') "
           "role 'robot_arm' lacks state(s) moving")
BELL = ElementKind(
    name="bell",
    members=(Member("", StateMachine(name="bell", states=(StateSpec("silent", "Silent"),),
                                     transitions=())),),
)
BROKEN_BODY = '''
from episodic_cli import hookimpl
from episodic_cli.api import CommandSpec, ElementKind, Member, StateMachine, StateSpec

API_VERSION = 1
ARM = StateMachine(name="still_arm", role="robot_arm",
                   states=(StateSpec("standstill", "Standstill"),), transitions=(),
                   commands=(CommandSpec("move_to"), CommandSpec("stop")))

@hookimpl
def register_element_kinds(register):
    register(ElementKind(name="still_robot", members=(Member("arm", ARM),)))
'''


def loaded(first_party: EntryPoints, *kinds: ElementKind) -> PluginHost:
    """The first-party plugins and one test plugin 'odd' registering ``kinds``."""
    return load_plugins(entry_points=first_party, extra={"odd": Provides(*kinds)}, report=False)


def test_the_first_party_kinds_keep_their_roles_contracts(host: PluginHost) -> None:
    """Every installed first-party kind declares what its role promises."""
    assert {n: contract_problems(k) for n, k in host.kinds.items()} == {
        n: [] for n in host.kinds}


def test_an_arm_lacking_a_promised_state_is_refused_at_registration(
    first_party: EntryPoints,
) -> None:
    """The plugin's error names the kind, the member, the role and the missing state."""
    host = loaded(first_party, STILL_KIND)
    odd = next(p for p in host.plugins if p.name == "odd")
    assert (odd.error, "still_robot" in host.kinds) == (MISSING, False)


def test_a_broken_kind_leaves_the_plugins_other_kinds_in_use(first_party: EntryPoints) -> None:
    """Only the kind that breaks its contract is refused, not the whole plugin."""
    host = loaded(first_party, STILL_KIND, BELL)
    assert host.kind_owner.get("bell") == "odd"


def test_the_refusal_is_reported_on_stderr_naming_the_plugin(first_party: EntryPoints) -> None:
    """The host's error line names the plugin, as for any broken plugin."""
    host = loaded(first_party, STILL_KIND)
    assert host.errors == [f"episodic: plugin 'odd' (odd) failed: {MISSING}"]


def test_a_gripper_lacking_a_command_is_refused() -> None:
    """A gripper without `close` breaks its role's contract."""
    gripper = next(m.machine for m in YUMI_KIND.members if m.machine.role == "gripper")
    no_close = replace(gripper, states=gripper.operational_states,
                       transitions=tuple(t for t in gripper.transitions
                                         if t.command != "close" and t.src not in
                                         ("start", "init", "system_config", "idle")),
                       commands=tuple(c for c in gripper.commands if c.name != "close"))
    kind = ElementKind(name="g", members=(Member("", no_close),))
    assert contract_problems(kind) == [
        "element kind 'g', member (the entry itself) (machine 'smart_gripper') "
        "role 'gripper' lacks command(s) close"]


def test_a_container_without_an_interaction_state_is_refused() -> None:
    """A container that neither gives nor takes parts has nothing for the learner to pair."""
    box = StateMachine(name="box", role="container", states=(StateSpec("empty", "Empty"),),
                       transitions=())
    assert contract_problems(ElementKind(name="box", members=(Member("", box),))) == [
        "element kind 'box', member (the entry itself) (machine 'box') role 'container' "
        "lacks an interaction state (giving_object or getting_object)"]


def test_an_interaction_state_must_be_active() -> None:
    """A tray whose giving_object is not active is refused."""
    states = tuple(replace(s, active=False) if s.id == "giving_object" else s
                   for s in TRAY.operational_states)
    tray = StateMachine(name="tray", role="container", states=states,
                        transitions=TRAY.transitions[3 + len(TRAY.operational_states):])
    assert contract_problems(ElementKind(name="t", members=(Member("", tray),))) == [
        "element kind 't', member (the entry itself) (machine 'tray') role 'container': "
        "state(s) giving_object must be active"]


def test_an_unknown_role_is_refused() -> None:
    """A role the code does not know is named, with the roles it does."""
    odd = replace(ARM, role="robot", states=ARM.operational_states, transitions=())
    got = contract_problems(ElementKind(name="r", members=(Member("a", odd),)))
    assert got == ["element kind 'r', member a (machine 'yumi_arm') claims role 'robot', "
                   "which is none of robot_arm, gripper, container, machine, workpiece, other"]


def test_plugins_list_shows_the_kind_refused_by_its_contract(
    run_cli: RunCli, tmp_path: Path
) -> None:
    """An installed plugin with a broken kind is BROKEN in `plugins list`, which exits 0."""
    root = write_dist(tmp_path / "site", "episodic-test-still", "episodic_test_still", "still",
                      BROKEN_BODY)
    done = run_cli("plugins", "list", pythonpath=[root])
    lines = done.stdout.splitlines()
    row = next(i for i, line in enumerate(lines) if line.startswith("still"))
    assert (done.returncode, lines[row].split()[3], lines[row + 1].strip()) == (
        0, "BROKEN", f"error: {MISSING}")


@pytest.mark.parametrize(("gripper", "arm"), [("yumi.left_gripper", "yumi.left_arm"),
                                              ("r2.right_gripper", "r2.right_arm")])
def test_a_gripper_sits_on_the_arm_named_after_it(gripper: str, arm: str) -> None:
    """arm_of pairs `<robot>.<side>_gripper` with `<robot>.<side>_arm`."""
    assert arm_of(gripper) == arm


def test_the_robot_is_found_by_role(host: PluginHost) -> None:
    """The shipped cell's robot is the entry whose kind has arms, whatever its name."""
    cell = load_cell("cells/machine_tending.yaml", host.kinds)
    renamed = replace(cell, elements=tuple(
        replace(e, name="r2") if e.kind == "yumi" else e for e in cell.elements))
    assert robot_of(renamed, host.kinds) == "r2"


def test_a_cell_without_a_robot_gets_the_default_name(host: PluginHost) -> None:
    """No entry with an arm: the default robot name."""
    cell = load_cell("cells/machine_tending.yaml", host.kinds)
    bare = replace(cell, elements=tuple(e for e in cell.elements if e.kind != "yumi"))
    assert robot_of(bare, host.kinds) == DEFAULT_ROBOT


def test_a_refusal_reads_back_with_its_code() -> None:
    """A (text, code) pair from a message is the refusal it was."""
    assert refusal_from("left_arm: collision ahead: x", "collision") == Refusal(
        RefusalCode.COLLISION, "left_arm: collision ahead: x")


def test_a_refusal_from_an_older_file_has_no_code_of_its_own() -> None:
    """A refusal written before codes existed reads as OTHER, its text kept."""
    assert refusal_from("collision ahead", None) == Refusal(RefusalCode.OTHER, "collision ahead")


def test_a_cell_naming_a_refused_kind_says_why(first_party: EntryPoints, tmp_path: Path) -> None:
    """Not "unknown kind": the cell's error names the kind's broken contract and its plugin."""
    host = loaded(first_party, STILL_KIND)
    cell = tmp_path / "still.yaml"
    cell.write_text("format: 1\nname: still\nsize: [800, 600]\nelements:\n"
                    "  r: {kind: still_robot, at: [400, 0]}\n")
    with pytest.raises(FileErrors) as err:
        load_cell(cell, host.kinds)
    assert str(err.value) == (f"{cell}:5:13: {MISSING}: plugin 'odd' (odd) offers it, and it "
                              "is refused until that is fixed")


@pytest.mark.parametrize("side", ["left", "right"])
def test_a_sides_gripper_pairs_with_that_sides_arm(side: str) -> None:
    """The names a robot's side gets pair its gripper with its arm."""
    assert arm_of(gripper_element("r2", side)) == arm_element("r2", side)
