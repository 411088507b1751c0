"""A cell served by `cell serve` in another process, driven over a real RabbitMQ node."""

from __future__ import annotations

import json
import threading

import pytest
from bus_fuzz import SAMPLES, fuzz_inputs
from bus_support import WAIT, cell_of, own_cell, process, same_run, served
from rabbit import rabbit_node, rabbit_url  # noqa: F401  (fixtures)
from run_support import run
from teach_support import SCRIPT, kinds

from episodic_cli.bus import connect
from episodic_cli.bus.base import NoReply
from episodic_cli.bus.messages import CommandMsg
from episodic_cli.bus.topics import cmd_topic, ctl_topic
from episodic_cli.learn.tutor_script import load_script
from episodic_cli.remote.apps import run_headless_remote, teach_headless_remote
from episodic_cli.remote.cell import RemoteCell
from episodic_cli.remote.messages import Shutdown
from episodic_cli.run.library_ops import teach_headless
from episodic_cli.store.library import Library

pytestmark = pytest.mark.amqp


def run_remote(library, path, url, **kw):
    sessions = []
    report, _ = run_headless_remote(library, library.load("machine_tending"), cell_of(path),
                                    kinds(), url, session_hook=sessions.append, **kw)
    return report, sessions[0]


def test_the_shipped_app_on_a_served_cell_reports_as_in_process(library, tmp_path, rabbit_url):  # noqa: F811
    """Same status, parts, containers and sim time as the run in this process."""
    path = own_cell(tmp_path)
    with served(rabbit_url, path):
        report, _ = run_remote(library, path, rabbit_url)
    assert report["status"] == "completed" and report["parts_done"] == 6
    assert same_run(report, run(library, path)[0]) == {}


def test_a_broker_restart_mid_run_is_a_protective_stop_and_the_run_completes(  # noqa: F811
    library, tmp_path, rabbit_url, rabbit_node  # noqa: F811
):
    """The broker goes at the first progress report and comes back: stop, continue, and no
    part lost or handled twice — the report is the one without a restart."""
    path = own_cell(tmp_path)
    back = threading.Thread(target=rabbit_node.start)

    def progress(ex) -> None:
        if not back.is_alive() and back.ident is None:
            rabbit_node.stop()  # gone now, in the middle of the run
            back.start()  # and back in a few seconds, while the run waits in its stop

    with served(rabbit_url, path):
        report, session = run_remote(library, path, rabbit_url, on_exception="continue",
                                     progress=progress)
    back.join(timeout=WAIT)
    assert session.bus_stops, "the run never saw the broker go"
    assert same_run(report, run(library, path)[0]) == {}


def test_fuzzed_messages_at_the_served_drivers_leave_them_answering(tmp_path, rabbit_url):  # noqa: F811
    """Malformed and hostile messages on every served topic: the process runs on and answers."""
    path = own_cell(tmp_path)
    name = cell_of(path).name
    topics = [ctl_topic(name, "step"), ctl_topic(name, "hello"), cmd_topic(name, "tester"),
              cmd_topic(name, "yumi.left_arm"), f"cell.{name}.lead.yumi.left_arm"]
    with served(rabbit_url, path) as proc, connect(rabbit_url) as bus:
        # a mutated shutdown may still be a valid one, which does end the cell
        hostile = [m for m in SAMPLES if m.TYPE != "shutdown"]
        for i, raw in enumerate(fuzz_inputs(seed=11, n=600, samples=hostile)):
            bus.publish(topics[i % len(topics)],
                        raw if isinstance(raw, bytes) else repr(raw).encode())
        refused = bus.request(cmd_topic(name, "tester"), CommandMsg("f1", "tester", "reset"))
        cell = RemoteCell(bus, name, kinds())
        cell.advance(3, until_change=False)
        assert proc.poll() is None and not refused.ok and cell.tick == 3


def test_a_shutdown_message_ends_the_served_cell(tmp_path, rabbit_url):  # noqa: F811
    """It answers, then the process exits 0."""
    path = own_cell(tmp_path)
    with served(rabbit_url, path) as proc, connect(rabbit_url) as bus:
        reply = bus.request(ctl_topic(cell_of(path).name, "shutdown"), Shutdown("s1", "test"))
        assert reply.ok and proc.wait(timeout=WAIT) == 0


def test_teaching_a_served_cell_records_what_teaching_in_process_does(tmp_path, rabbit_url):  # noqa: F811
    """The demonstration's records over the broker are those of teaching here."""
    path = own_cell(tmp_path)
    cell, script = cell_of(path), load_script(SCRIPT)
    here, there = Library(tmp_path / "here"), Library(tmp_path / "there")
    a = teach_headless(here, "mt", cell, kinds(), script)
    with served(rabbit_url, path):
        b = teach_headless_remote(there, "mt", cell, kinds(), script, rabbit_url)

    def records(lib, app) -> list[str]:
        return (lib.app_dir("mt") / app.episodes[0]).read_text().splitlines()[1:]

    assert records(here, a) == records(there, b)


def test_the_testers_driver_runs_in_a_process_of_its_own(library, tmp_path, rabbit_url):  # noqa: F811
    """Served with --external tester, nobody answers for it until `cell driver` runs; then the
    app runs through that process and reports as in process."""
    path = own_cell(tmp_path)
    name = cell_of(path).name
    with served(rabbit_url, path, "--external", "tester"), connect(rabbit_url) as bus:
        with pytest.raises(NoReply):
            bus.request(cmd_topic(name, "tester"), CommandMsg("x1", "tester", "open_door"))
        with process("cell", "driver", str(path), "tester", "--broker", rabbit_url) as (
            driver, readline,
        ):
            assert readline().endswith("ready")
            report, _ = run_remote(library, path, bus)
            assert driver.poll() is None
        assert same_run(report, run(library, path)[0]) == {}


def test_episodic_run_headless_on_a_served_cell_reports_as_in_process(  # noqa: F811
    library, tmp_path, rabbit_url, run_cli  # noqa: F811
):
    """The user's command, `episodic run APP --headless --broker URL`, against `episodic cell
    serve` in another process: exit 0 and the report of the same run in process."""
    path = own_cell(tmp_path)
    with served(rabbit_url, path):
        done = run_cli("run", "machine_tending", "--headless", "--json", "--broker", rabbit_url,
                       "--cell", str(path), "--library", str(library.root))
    assert done.returncode == 0, done.stderr
    assert same_run(json.loads(done.stdout), run(library, path)[0]) == {}
