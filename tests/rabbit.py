"""A throwaway RabbitMQ node for the tests marked `amqp` (broker_node.py).

Import the fixtures into a test module (`from rabbit import rabbit_node, rabbit_url`). One node
serves the whole session: it binds 127.0.0.1 only, on free ports, with its own epmd and data in
a temporary folder, and both are stopped when the session ends. When the Debian package is not
installed the tests skip — unless EPISODIC_REQUIRE_RABBITMQ=1 (CI sets it), where a missing
broker is a failure, so CI cannot pass by skipping them.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable, Iterator

import pytest
from broker_node import RabbitNode, installed

REQUIRE_ENV = "EPISODIC_REQUIRE_RABBITMQ"


@pytest.fixture(scope="session")
def rabbit_node(tmp_path_factory: pytest.TempPathFactory) -> Iterator[RabbitNode]:
    """The session's broker node, started on first use; `.restart()`, `.stop()`, `.start()`,
    `.drop_connections()` act on it mid-test."""
    if not installed():
        message = "rabbitmq-server is not installed (apt-get install -y rabbitmq-server)"
        if os.environ.get(REQUIRE_ENV) == "1":
            pytest.fail(message)
        pytest.skip(message)
    node = RabbitNode(tmp_path_factory.mktemp("rabbit"))
    node.start()
    try:
        yield node
    finally:
        node.close()


@pytest.fixture(scope="session")
def rabbit_tls_node(tmp_path_factory: pytest.TempPathFactory) -> Iterator[RabbitNode]:
    """A second node with a TLS listener too (`.tls_url`, `.ca_file`: a throwaway CA and a
    server certificate for 127.0.0.1, made with openssl), started on first use."""
    if not installed() or shutil.which("openssl") is None:
        message = "rabbitmq-server or openssl is not installed"
        if os.environ.get(REQUIRE_ENV) == "1":
            pytest.fail(message)
        pytest.skip(message)
    node = RabbitNode(tmp_path_factory.mktemp("rabbit_tls"), tls=True,
                      name=f"episodictls{os.getpid()}@localhost")
    node.start()
    try:
        yield node
    finally:
        node.close()


@pytest.fixture(scope="session")
def rabbit_url(rabbit_node: RabbitNode) -> str:
    """`amqp://guest:guest@127.0.0.1:<port>/` of the session's node."""
    return rabbit_node.url


@pytest.fixture
def rabbit_restart(rabbit_node: RabbitNode) -> Callable[[], None]:
    """`restart()`: stop the broker and start it again on the same port (durable data kept);
    returns once it accepts connections again (clients reconnect on their own, shortly after)."""
    return rabbit_node.restart
