"""The exported chart, run in python-statemachine, behaves as episodic's executor did.

Each test records a real run in the sim (tests/chart_replay.py: the element events and the
cell's reports, in order), feeds it to the app's SCXML export loaded without trusted mode, and
compares the states passed through, where Exception is entered and whether the batch ended.
The mutation tests drop one transition or one guard from the document: the replay must then
differ, so the equivalence is not one that any chart would pass.
"""

from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

import pytest
from chart_replay import Recording, differences, record_run, replay
from teach_support import CELL, ROOT, kinds, script_variant
from test_run_e2e import FIX, _small_good

from episodic_cli.run.chart import Chart, chart_of, machines_for
from episodic_cli.run.library_ops import run_headless
from episodic_cli.store.app_file import App
from episodic_cli.store.cell_file import load_cell
from episodic_cli.store.library import Library
from episodic_cli.store.scxml import NS, to_scxml

pytestmark = pytest.mark.slow
Exported = tuple[App, Chart, str]


def export(app: App, k: object = None) -> Exported:
    chart = chart_of(app, machines_for(app, k or kinds()))
    return app, chart, to_scxml(chart, app)


@pytest.fixture(scope="module")
def library(tmp_path_factory: pytest.TempPathFactory) -> Library:
    """A copy of the shipped library (the fix test changes its app)."""
    root = tmp_path_factory.mktemp("scxml") / "apps_library"
    shutil.copytree(ROOT / "apps_library", root)
    return Library(root)


@pytest.fixture(scope="module")
def small_good(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The shipped cell with a two-slot good tray and mostly good parts: it fills up."""
    return _small_good(tmp_path_factory.mktemp("cell"))


@pytest.fixture(scope="module")
def shipped(library: Library) -> Exported:
    return export(library.load("machine_tending"))


@pytest.fixture(scope="module")
def shipped_run(shipped: Exported) -> Recording:
    app, chart, _ = shipped
    return record_run(app, CELL, kinds(), chart)


@pytest.fixture(scope="module")
def stopped_run(shipped: Exported, small_good: Path) -> Recording:
    app, chart, _ = shipped
    return record_run(app, small_good, kinds(), chart)


@pytest.fixture(scope="module")
def fixed(library: Library, small_good: Path, tmp_path_factory: pytest.TempPathFactory
          ) -> tuple[Exported, Recording]:
    """The shipped app after learning the overflow fix, and a new run of it on the small tray."""
    k = kinds()
    fix = script_variant(tmp_path_factory.mktemp("fix"), FIX, "fix.yaml")
    app = library.load("machine_tending")
    report, _ = run_headless(library, app, load_cell(str(small_good), k), k,
                             on_exception=f"learn:{fix}")
    assert report["status"] == "completed", report["exception"]
    exported = export(library.load("machine_tending"))
    return exported, record_run(exported[0], small_good, k, exported[1])


def test_shipped_run_passes_through_the_same_states(shipped: Exported, shipped_run: Recording):
    """The shipped app's whole run: same states in the same order, and Idle at the end."""
    _, chart, scxml = shipped
    assert shipped_run.status == "completed" and len(shipped_run.entered) > 80
    assert differences(shipped_run, replay(scxml, chart, shipped_run.inputs)) == []


def test_a_stopped_run_enters_exception_where_the_executor_stopped(
        shipped: Exported, stopped_run: Recording):
    """good entering full is a protective stop at that very event, in the same state."""
    _, chart, scxml = shipped
    assert stopped_run.status == "exception"
    assert stopped_run.inputs[stopped_run.stopped_at or 0][0] == "good.full"
    assert differences(stopped_run, replay(scxml, chart, stopped_run.inputs)) == []


def test_an_app_with_a_learned_fix_runs_its_fix_the_same(fixed: tuple[Exported, Recording]):
    """After the overflow fix, a run that uses it: the chart takes the fix's branch too."""
    (app, chart, scxml), rec = fixed
    into_overflow = {s.id for s in app.asm.states if "overflow" in s.label}
    assert rec.status == "completed" and into_overflow & set(rec.entered)
    assert differences(rec, replay(scxml, chart, rec.inputs)) == []


def test_the_conveyor_app_runs_the_same(tmp_path: Path):
    """The conveyor cell's app (an outside plugin's element as the source) replays the same."""
    from test_conveyor_e2e import APP, SCRIPT
    from test_conveyor_e2e import CELL as CONVEYOR
    from test_conveyor_e2e import kinds as conveyor_kinds

    from episodic_cli.learn.tutor_script import load_script
    from episodic_cli.run.library_ops import teach_headless

    k = conveyor_kinds()
    lib = Library(tmp_path / "apps_library")
    app = teach_headless(lib, APP, load_cell(str(CONVEYOR), k), k, load_script(SCRIPT))
    _, chart, scxml = export(app, k)
    rec = record_run(app, CONVEYOR, k, chart)
    assert rec.status == "completed" and len(rec.entered) > 80
    assert differences(rec, replay(scxml, chart, rec.inputs)) == []


# ----------------------------------------------------------------------------- mutations

Pick = Callable[[ET.Element, ET.Element], bool]  # (state element, transition element)


def mutate(scxml: str, pick: Pick, drop_guard: bool = False) -> str:
    """The document with the picked transition removed (or only its guard); exactly one."""
    ET.register_namespace("", NS)
    root = ET.fromstring(scxml)
    hits = [(st, tr) for st in root.iter(f"{{{NS}}}state")
            for tr in st.findall(f"{{{NS}}}transition") if pick(st, tr)]
    assert len(hits) == 1, f"{len(hits)} transitions picked"
    st, tr = hits[0]
    if drop_guard:
        del tr.attrib["cond"]
    else:
        st.remove(tr)
    return ET.tostring(root, encoding="unicode")


def test_dropping_the_negative_branch_is_caught(shipped: Exported, shipped_run: Recording):
    """Without s9.wait's transition on tester.result_negative, the replay differs."""
    _, chart, scxml = shipped
    bad = mutate(scxml, lambda st, tr: st.get("id") == "s9.wait"
                 and tr.get("event") == "tester.result_negative")
    assert differences(shipped_run, replay(bad, chart, shipped_run.inputs)) != []


def test_dropping_the_batch_end_guard_is_caught(shipped: Exported, shipped_run: Recording):
    """Without the guard that the source still has a part, the run never reaches Idle."""
    _, chart, scxml = shipped
    bad = mutate(scxml, lambda st, tr: st.get("id") == "s15.check"
                 and "supply.infeed.part" in tr.get("cond", ""), drop_guard=True)
    assert differences(shipped_run, replay(bad, chart, shipped_run.inputs)) != []


def test_dropping_a_transition_to_exception_is_caught(shipped: Exported, stopped_run: Recording):
    """Without the state's transition to Exception, the unexpected event is not a stop."""
    _, chart, scxml = shipped
    where = stopped_run.entered[-1]
    bad = mutate(scxml, lambda st, tr: st.get("id") == where and tr.get("event") == "*")
    assert differences(stopped_run, replay(bad, chart, stopped_run.inputs)) != []


def test_dropping_the_fix_guard_is_caught(fixed: tuple[Exported, Recording]):
    """Without the learned guard (good is not full), a full tray takes the old branch."""
    (app, chart, scxml), rec = fixed
    into_good = next(s.id for s in app.asm.states if s.label.endswith("place into good"))
    bad = mutate(scxml, lambda st, tr: st.get("id", "").endswith(".check")
                 and tr.get("target") == into_good
                 and "In('esm.good.full') == false" in tr.get("cond", ""), drop_guard=True)
    assert differences(rec, replay(bad, chart, rec.inputs)) != []
