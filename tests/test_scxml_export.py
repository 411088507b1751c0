"""`episodic apps export --format scxml`: the document, read back by an engine written elsewhere.

The document is loaded in python-statemachine's SCXML reader without trusted mode (its
restricted evaluator: no calls, no scripts) and read with ElementTree for its structure.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import pytest
from app_samples import ARM, machine_tending
from statemachine.io import load
from typer.testing import Result

from episodic_cli.model.asm import Action
from episodic_cli.plugins import PluginHost
from episodic_cli.run.chart import ChartError, chart_of, machines_for, state_data
from episodic_cli.store.app_file import App, ElementNeed
from episodic_cli.store.library import Library
from episodic_cli.store.scxml import NS, export_scxml

InvokeCli = Callable[..., Result]
ROOT = Path(__file__).resolve().parent.parent
Q = f"{{{NS}}}"


def shipped() -> App:
    return Library(ROOT / "apps_library").load("machine_tending")


def states_by_id(doc: str) -> dict[str, ET.Element]:
    root = ET.fromstring(doc)
    return {el.get("id", ""): el for tag in ("state", "parallel") for el in root.iter(Q + tag)}


def transitions(state: ET.Element) -> list[dict[str, str]]:
    """A state's own transitions, as their attributes."""
    return [dict(t.attrib) for t in state.findall(Q + "transition")]


def with_near_and_via() -> App:
    """The sample app whose s3 moves to a point near the tester, through its front and a
    point offset from the good tray."""
    app = machine_tending()
    move = Action("move_to", ARM, target={"point": [12.0, -30.0], "near": "tester"},
                  via=(("tester", "front"), (10.0, 20.0, "good")))
    states = tuple(replace(s, actions=(move,)) if s.id == "s3" else s for s in app.asm.states)
    return replace(app, asm=replace(app.asm, states=states))


def test_the_shipped_app_loads_without_trusted_mode(host: PluginHost) -> None:
    """python-statemachine reads the export with its restricted evaluator and starts it."""
    machine = load(export_scxml(shipped(), host.kinds), format="scxml", trusted=False)
    assert "system_config" in machine().configuration_values


def test_every_learned_state_stops_on_anything_unexpected(host: PluginHost) -> None:
    """Each learned state's last transitions: refused, timeout and any other event → Exception."""
    app = shipped()
    states = states_by_id(export_scxml(app, host.kinds))
    for s in app.asm.states:
        last = [(t.get("event"), t.get("target")) for t in transitions(states[s.id])][-3:]
        assert last == [("cell.refused", "exception"), ("cell.timeout", "exception"),
                        ("*", "exception")], s.id


def test_the_fixed_states_are_in_the_chart(host: PluginHost) -> None:
    """Start, System config, Init, Idle and Exception are states of the ASM region."""
    states = states_by_id(export_scxml(shipped(), host.kinds))
    region = [el.get("id") for el in states["asm"].findall(Q + "state")]
    assert {"start", "system_config", "init", "idle", "exception"} <= set(region)
    assert region[:3] == ["start", "system_config", "init"]


def test_a_branch_is_transitions_on_element_events(host: PluginHost) -> None:
    """The test result branch: s9 waits for tester.result_positive / tester.result_negative."""
    states = states_by_id(export_scxml(shipped(), host.kinds))
    assert transitions(states["s9.wait"]) == [
        {"event": "tester.result_positive", "target": "s10"},
        {"event": "tester.result_negative", "target": "s25"},
    ]


def test_a_condition_is_a_guard_on_element_states(host: PluginHost) -> None:
    """`gripper=open, infeed!=empty` into s1 is In(…) and In(…) == false, plus the source."""
    states = states_by_id(export_scxml(machine_tending(), host.kinds))
    into_s1 = [t for t in transitions(states["s7.check"]) if t.get("target") == "s1"]
    assert into_s1 == [{"cond": "In('esm.yumi.left_gripper.open') && In('supply.infeed.part') "
                                "&& In('esm.infeed.empty') == false", "target": "s1"}]


def test_a_cycle_start_without_a_part_goes_back_to_init(host: PluginHost) -> None:
    """As the app's fixed transition source_empty says: the batch is done, wait in Init."""
    app = machine_tending()
    states = states_by_id(export_scxml(app, host.kinds))
    empty = [t for t in transitions(states["s7.check"])
             if "In('supply.infeed.no_part')" in t.get("cond", "")]
    fixed = {t.dst for t in app.asm.frame() if t.src == "s1" and t.on == "source_empty"}
    assert [t["target"] for t in empty] == ["init"] and fixed == {"init"}


def test_a_command_is_done_on_its_own_event(host: PluginHost) -> None:
    """A CMD state's action ends on its element's event caused by that command."""
    states = states_by_id(export_scxml(shipped(), host.kinds))
    assert transitions(states["s3.act"]) == [
        {"event": "tester", "cond": "_event.data.command == 'open_door'", "target": "s3.check"}]


def test_each_element_is_a_region_of_its_state_machine(host: PluginHost) -> None:
    """esm.tester has every tester state and moves on each tester event."""
    states = states_by_id(export_scxml(shipped(), host.kinds))
    machine = host.kinds["test_machine"].members[0].machine
    region = states["esm.tester"]
    kids = [el.get("id") for el in region.findall(Q + "state")]
    assert kids == ["esm.tester.unknown"] + [f"esm.tester.{s.id}"
                                              for s in machine.operational_states]
    assert {"event": "tester.error", "target": "esm.tester.error", "type": "internal"} \
        in transitions(region)


def test_the_datamodel_holds_actions_provenance_via_and_near(host: PluginHost) -> None:
    """Each state's datamodel entry, evaluated by the engine, is its action and learned_from,
    with via-points [element, slot] and [dx, dy, element] and a `near` point target."""
    app = with_near_and_via()
    sm = load(export_scxml(app, host.kinds), format="scxml")()
    s3 = sm.model.state_s3
    assert s3 == state_data(app.asm.state("s3"))
    assert s3["actions"][0]["target"] == {"point": [12.0, -30.0], "near": "tester"}
    assert s3["actions"][0]["via"] == [["tester", "front"], [10.0, 20.0, "good"]]
    assert sm.model.state_s5["learned_from"] == [
        {"episode": "20261213T101500", "t": [6.0, 9.0]},
        {"episode": "20261213T101500", "t": [30.0, 33.0]}]


def test_an_element_named_like_the_cell_reports_is_refused(host: PluginHost) -> None:
    """`cell.*` events are the cell's reports: an element called `cell` cannot be exported."""
    app = machine_tending()
    app = replace(app, elements={**app.elements, "cell": ElementNeed("tray", "tray")})
    with pytest.raises(ChartError, match="'cell'"):
        chart_of(app, machines_for(app, host.kinds))


# ----------------------------------------------------------------------------- the command


@pytest.fixture
def lib(tmp_path: Path) -> Library:
    library = Library(tmp_path / "apps_library")
    library.save(machine_tending())
    return library


def test_export_prints_the_document(invoke: InvokeCli, lib: Library, host: PluginHost) -> None:
    """`apps export APP` prints the SCXML document on stdout."""
    result = invoke("apps", "export", "machine_tending", "--library", str(lib.root))
    assert (result.exit_code, result.stdout) == (0, export_scxml(machine_tending(), host.kinds))


def test_export_writes_a_file(invoke: InvokeCli, lib: Library, tmp_path: Path,
                              host: PluginHost) -> None:
    """-o FILE writes the document there and says so on stderr."""
    out = tmp_path / "mt.scxml"
    result = invoke("apps", "export", "machine_tending", "--format", "scxml", "-o", str(out),
                    "--library", str(lib.root))
    assert (result.exit_code, out.read_text(encoding="utf-8")) == (
        0, export_scxml(machine_tending(), host.kinds))
    assert f"wrote {out}" in result.stderr


def test_export_of_an_unknown_app_is_exit_2(invoke: InvokeCli, lib: Library) -> None:
    """An unknown app names the apps there are, exit 2."""
    result = invoke("apps", "export", "nope", "--library", str(lib.root))
    assert (result.exit_code, "(apps: machine_tending)" in result.stderr) == (2, True)


def test_export_without_the_elements_plugin_names_it(invoke: InvokeCli, lib: Library) -> None:
    """An app whose element kind no installed plugin has: exit 2, the element and kind named."""
    app = machine_tending("belted")
    lib.save(replace(app, elements={**app.elements, "infeed": ElementNeed("conveyor",
                                                                          "conveyor")}))
    result = invoke("apps", "export", "belted", "--library", str(lib.root))
    assert result.exit_code == 2
    assert "infeed (conveyor/conveyor)" in result.stderr and "Traceback" not in result.stderr
