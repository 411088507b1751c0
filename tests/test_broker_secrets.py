"""Broker credentials: taken from the environment or a private file, never printed or logged."""

from __future__ import annotations

import logging

import pytest
from broker_node import free_port
from rabbit import rabbit_node, rabbit_url  # noqa: F401 - fixtures

from episodic_cli.cli.broker_url import (
    BrokerUrlError,
    RedactingFilter,
    read_url_file,
    redact,
    scrub,
)

SECRET = "s3cret-Pa55"
CELL = "cells/machine_tending.yaml"


def dead_url() -> str:
    """A URL with a password, on a port nobody listens on."""
    return f"amqp://cell:{SECRET}@127.0.0.1:{free_port()}/"


def url_file(tmp_path, text: str, mode: int = 0o600):
    """A broker URL file holding `text`, with that mode."""
    f = tmp_path / "broker.url"
    f.write_text(text)
    f.chmod(mode)
    return f


def test_redact_hides_the_password_and_keeps_user_host_and_vhost():
    """redact keeps what tells brokers apart and drops the password."""
    assert redact("amqp://cell:pw@host:5672/plant") == "amqp://cell:***@host:5672/plant"


def test_redact_leaves_a_url_without_password_alone():
    """A URL with no password has nothing to hide."""
    assert redact("amqps://host/") == "amqps://host/"


def test_scrub_takes_the_password_out_of_any_text_quoting_it():
    """A library message that quotes the password loses it, percent-encoded or not."""
    url = "amqp://cell:p%40ss-word@host/"
    text = scrub("login p@ss-word refused for amqp://cell:p%40ss-word@host/", url)
    assert "p@ss-word" not in text and "p%40ss-word" not in text


def test_log_records_are_scrubbed_and_lose_their_traceback():
    """A log record quoting the URL is scrubbed and carries no traceback."""
    url = dead_url()
    record = logging.LogRecord("pika", logging.ERROR, __file__, 1, "cannot open %s", (url,),
                               (ValueError, ValueError("x"), None))
    RedactingFilter(url).filter(record)
    assert SECRET not in record.getMessage() and record.exc_info is None


def test_a_url_file_readable_by_others_is_refused_with_the_fix(tmp_path):
    """Mode 644 is refused and the message says chmod 600."""
    f = url_file(tmp_path, dead_url() + "\n", 0o644)
    with pytest.raises(BrokerUrlError, match="chmod 600"):
        read_url_file(f)


def test_a_private_url_file_gives_its_one_line(tmp_path):
    """A 600 file's single line (blank lines and spaces around it ignored) is the URL."""
    f = url_file(tmp_path, "\n  amqp://a:b@h/  \n", 0o600)
    assert read_url_file(f) == "amqp://a:b@h/"


def test_a_url_file_with_two_urls_is_refused(tmp_path):
    """Two lines are ambiguous: refused, naming the count."""
    f = url_file(tmp_path, "amqp://a/\namqp://b/\n", 0o600)
    with pytest.raises(BrokerUrlError, match="found 2"):
        read_url_file(f)


def test_cell_serve_failing_never_prints_the_password(run_cli):
    """A refused connection names the broker with *** and exits 2, no traceback."""
    result = run_cli("cell", "serve", CELL, "--broker", dead_url())
    err = result.stdout + result.stderr
    assert result.returncode == 2 and "cell:***@127.0.0.1" in err
    assert SECRET not in err and "Traceback" not in err


def test_cell_serve_takes_the_url_from_the_environment(run_cli):
    """EPISODIC_BROKER_URL is the broker when --broker is not given."""
    result = run_cli("cell", "serve", CELL, env={"EPISODIC_BROKER_URL": dead_url()})
    assert result.returncode == 2 and "cannot use broker amqp://cell:***@" in result.stderr
    assert SECRET not in result.stderr


def test_cell_serve_takes_the_url_from_a_private_file(run_cli, tmp_path):
    """--broker-url-file FILE is read and its password not shown."""
    f = url_file(tmp_path, dead_url(), 0o600)
    result = run_cli("cell", "serve", CELL, "--broker-url-file", str(f))
    assert result.returncode == 2 and "cannot use broker amqp://cell:***@" in result.stderr
    assert SECRET not in result.stderr


def test_cell_serve_refuses_a_url_file_others_can_read(run_cli, tmp_path):
    """A group-readable URL file is exit 2 before any connection, naming the file."""
    f = url_file(tmp_path, dead_url(), 0o640)
    result = run_cli("cell", "serve", CELL, "--broker-url-file", str(f))
    assert result.returncode == 2 and "broker.url" in result.stderr
    assert "may be read by others" in result.stderr


def test_run_over_a_dead_broker_never_prints_the_password(run_cli):
    """`run --headless --broker URL` that cannot connect hides the password."""
    result = run_cli("run", "machine_tending", "--headless", "--broker", dead_url())
    err = result.stdout + result.stderr
    assert result.returncode == 2 and SECRET not in err and "Traceback" not in err


def test_run_refuses_a_url_that_is_no_broker_without_showing_it(run_cli):
    """A mistyped scheme is exit 2 with the password hidden."""
    result = run_cli("run", "machine_tending", "--headless", "--broker",
                     f"amqq://cell:{SECRET}@host/")
    assert result.returncode == 2 and "not a broker URL" in result.stderr
    assert SECRET not in result.stderr


def test_run_with_both_broker_and_url_file_is_refused(run_cli, tmp_path):
    """Two sources of the broker are ambiguous: exit 2, saying which two."""
    f = url_file(tmp_path, dead_url(), 0o600)
    result = run_cli("run", "machine_tending", "--headless", "--broker", dead_url(),
                     "--broker-url-file", str(f))
    assert result.returncode == 2 and "not both" in result.stderr


@pytest.mark.amqp
def test_wrong_credentials_are_refused_by_the_broker_without_echo(run_cli, rabbit_url):  # noqa: F811
    """The real broker refuses a wrong password; the message hides it, no pika traceback."""
    url = rabbit_url.replace("guest:guest@", f"guest:{SECRET}@")
    result = run_cli("cell", "serve", CELL, "--broker", url)
    err = result.stdout + result.stderr
    assert result.returncode == 2 and "cannot use broker amqp://guest:***@" in err
    assert SECRET not in err and "Traceback" not in err
