"""A served cell's owner and its faults, over a real RabbitMQ node: the lease against a second
client, the broker's own logins, one `cell serve` per cell, and a `cell serve` that dies."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
import uuid

import pytest
from bus_support import REPO, WAIT, cell_of, own_cell, same_run, served
from rabbit import rabbit_node, rabbit_tls_node, rabbit_url  # noqa: F401  (fixtures)
from run_support import run
from teach_support import kinds

from episodic_cli.bus import connect
from episodic_cli.bus.messages import CommandMsg
from episodic_cli.bus.topics import cmd_topic, ctl_topic, lead_topic
from episodic_cli.remote.apps import run_headless_remote
from episodic_cli.remote.cell import CellError, RemoteCell
from episodic_cli.remote.heartbeat import BOUND_S
from episodic_cli.remote.lease import lease_id, new_token
from episodic_cli.remote.messages import CellHello, LeadRequest

pytestmark = pytest.mark.amqp
SLACK_S = 1.5  # the client's own work between noticing the silence and ending the run


def run_remote(library, path, url, **kw):
    report, _ = run_headless_remote(library, library.load("machine_tending"), cell_of(path),
                                    kinds(), url, **kw)
    return report


def serve_cli(url: str, path, *extra: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "episodic_cli.cli.cell_serve", "cell", "serve",
                           str(path), "--broker", url, *extra], cwd=REPO, capture_output=True,
                          text=True, timeout=WAIT, env=dict(os.environ))


def test_a_second_client_without_the_lease_is_refused_while_a_run_holds_it(  # noqa: F811
    library, tmp_path, rabbit_url  # noqa: F811
):
    """Mid-run, another client's commands, reset, hand action and lease take are all refused,
    and the run reports exactly as the run in process: none of them reached an element."""
    path = own_cell(tmp_path)
    name = cell_of(path).name
    answers: list = []

    def intrude(ex) -> None:
        if answers:
            return
        ids = (lease_id(new_token(), i) for i in range(1, 100))
        with connect(rabbit_url) as other:
            answers.append(other.request(cmd_topic(name, "tester"),
                                         CommandMsg(next(ids), "tester", "open_door")))
            answers.append(other.request(cmd_topic(name, "yumi.left_arm"), CommandMsg(
                next(ids), "yumi.left_arm", "move_to", {"target": [400.0, 300.0]})))
            answers.append(other.request(ctl_topic(name, "hello"),
                                         CellHello(next(ids), reset=True)))
            answers.append(other.request(lead_topic(name, "yumi.left_arm"), LeadRequest(
                next(ids), "yumi.left_arm", "jog_to", [420.0, 320.0])))
            with pytest.raises(CellError, match="leased to"):
                RemoteCell(other, name, kinds())

    with served(rabbit_url, path):
        report = run_remote(library, path, rabbit_url, progress=intrude)
    assert len(answers) == 4 and not any(a.ok for a in answers)
    assert all("refused" in a.refusal for a in answers)
    assert same_run(report, run(library, path)[0]) == {}


def test_a_wrong_password_is_refused_by_the_broker(tmp_path, rabbit_node):  # noqa: F811
    """`cell serve` with a bad password: exit 2, the broker's refusal in words, no traceback."""
    url = rabbit_node.url_for("guest", "not-the-password")
    done = serve_cli(url, own_cell(tmp_path))
    assert done.returncode == 2 and "refused the login" in done.stderr
    assert "Traceback" not in done.stderr and "not-the-password" not in done.stderr


def test_a_user_without_rights_on_a_vhost_is_refused_by_the_broker(tmp_path, rabbit_node):  # noqa: F811
    """A user of its own vhost may not use another: the broker refuses it access."""
    tag = uuid.uuid4().hex[:8]
    user, own, other = f"op{tag}", f"cell{tag}", f"else{tag}"
    rabbit_node.ctl("add_vhost", own)
    rabbit_node.ctl("add_vhost", other)
    rabbit_node.ctl("add_user", user, "pw")
    rabbit_node.ctl("set_permissions", "-p", own, user, ".*", ".*", ".*")
    assert serve_cli(rabbit_node.url_for(user, "pw", other), own_cell(tmp_path)).returncode == 2
    with connect(rabbit_node.url_for(user, "pw", own)) as bus:
        assert bus.up


def test_a_second_cell_serve_of_the_same_cell_is_refused(tmp_path, rabbit_url):  # noqa: F811
    """While one serves the cell, another exits 2 saying so; the first goes on serving."""
    path = own_cell(tmp_path)
    with served(rabbit_url, path) as first:
        second = serve_cli(rabbit_url, path)
        assert second.returncode == 2 and "already served" in second.stderr
        assert first.poll() is None


def test_replace_takes_over_from_an_idle_cell_serve(tmp_path, rabbit_url):  # noqa: F811
    """With --replace the second one serves, and the first ended cleanly."""
    path = own_cell(tmp_path)
    with served(rabbit_url, path) as first, served(rabbit_url, path, "--replace"):
        assert first.wait(timeout=WAIT) == 0


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGSTOP], ids=["killed", "stopped"])
def test_a_cell_serve_gone_mid_run_stops_the_run_within_the_bound(  # noqa: F811
    library, tmp_path, rabbit_url, how  # noqa: F811
):
    """Killed (or frozen) at the first progress report: with --on-exception stop the run ends
    in its protective stop, naming the silent cell, within the heartbeat's bound."""
    path = own_cell(tmp_path)
    gone: list[float] = []
    with served(rabbit_url, path) as proc:

        def kill(ex) -> None:
            if not gone:
                os.kill(proc.pid, how)
                gone.append(time.monotonic())

        try:
            report = run_remote(library, path, rabbit_url, progress=kill)
            ended = time.monotonic()
        finally:
            if how == signal.SIGSTOP:
                proc.kill()
    assert report["status"] == "exception" and report["parts_done"] < 6
    assert ended - gone[0] < BOUND_S + SLACK_S, ended - gone[0]
    assert "stopped answering" in report["exception"]["reason"]


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGSTOP], ids=["killed", "stopped"])
def test_with_continue_a_restarted_cell_serve_resumes_the_run(  # noqa: F811
    library, tmp_path, rabbit_url, how  # noqa: F811
):
    """With --on-exception continue: the protective stop comes within the bound; a new
    `cell serve` started then is brought to the run's world, and the run reports exactly as
    the run in process."""
    path = own_cell(tmp_path)
    gone: list[float] = []
    stopped: list[float] = []
    with contextlib.ExitStack() as later, served(rabbit_url, path) as proc:

        def kill_then_restart(ex) -> None:
            if not gone:
                os.kill(proc.pid, how)
                gone.append(time.monotonic())
            elif ex.status == "exception" and not stopped:
                stopped.append(time.monotonic())
                proc.kill()  # a frozen one still holds the cell's name
                proc.wait(timeout=WAIT)
                later.enter_context(served(rabbit_url, path))

        report = run_remote(library, path, rabbit_url, progress=kill_then_restart,
                            on_exception="continue")
    assert stopped and stopped[0] - gone[0] < BOUND_S + SLACK_S, stopped[0] - gone[0]
    assert same_run(report, run(library, path)[0]) == {}


def test_a_restarted_cell_serve_serves_a_new_run(library, tmp_path, rabbit_url):  # noqa: F811
    """After one was killed mid-run, a new `cell serve` of the cell starts and a run on it
    completes as in process."""
    path = own_cell(tmp_path)
    with served(rabbit_url, path) as proc:
        run_remote(library, path, rabbit_url, progress=lambda ex: proc.kill())
    with served(rabbit_url, path):
        report = run_remote(library, path, rabbit_url)
    assert same_run(report, run(library, path)[0]) == {}


def test_a_cell_is_served_and_run_over_tls_with_a_ca_file(library, tmp_path, rabbit_tls_node):  # noqa: F811
    """`cell serve --broker amqps://… --ca-file ca.pem` serves; a run over amqps checked
    against the same CA reports as in process."""
    path = own_cell(tmp_path)
    url, ca = rabbit_tls_node.tls_url, str(rabbit_tls_node.ca_file)
    with served(url, path, "--ca-file", ca):
        report = run_remote(library, path, url, ca_file=ca)
    assert same_run(report, run(library, path)[0]) == {}


def test_tls_without_the_ca_file_is_refused_for_its_certificate(tmp_path, rabbit_tls_node):  # noqa: F811
    """The throwaway CA is not the system's: without --ca-file, exit 2 naming the check."""
    done = serve_cli(rabbit_tls_node.tls_url, own_cell(tmp_path))
    assert done.returncode == 2 and "CERTIFICATE_VERIFY_FAILED" in done.stderr
