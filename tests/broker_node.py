"""A throwaway RabbitMQ node on loopback, for tests and benchmarks (Debian's rabbitmq-server).

The node gets its own HOME (hence its own Erlang cookie), mnesia, log and config files in a
folder of the caller's choosing, and free ports. It also gets an epmd of its own on a free port,
started here as a child process: the Debian server would otherwise start (or join) a shared epmd
on 4369 that outlives it, and stopping that one could break another node on the machine. Both
processes are ours, so both are stopped by their PIDs.

`low_latency=True` adds Erlang's low-latency scheduler flags (LOW_LATENCY): an idle scheduler
spins longer before it sleeps, so a message arriving a moment later is routed without waking
a sleeping one. A bare request/reply over loopback gets faster (~0.8 -> ~0.5 ms here), but the
spinning costs CPU: on this two-core machine it took ~130 ms of CPU per headless run from the
client and the served cell, and made the whole run slower. So it is off by default; a broker
with cores to spare takes the same flags in RABBITMQ_SERVER_ADDITIONAL_ERL_ARGS (README.md).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path

RABBIT_BIN = Path("/usr/lib/rabbitmq/bin")
SERVER = RABBIT_BIN / "rabbitmq-server"
CTL = RABBIT_BIN / "rabbitmqctl"
# busy-wait threshold of idle schedulers, and how soon a sleeping one is woken (erl(1))
LOW_LATENCY = "+sbwt very_long +swt very_low"


class NodeError(RuntimeError):
    """The node would not start or stop; the message holds the tail of its output."""


def installed() -> bool:
    """Whether the Debian rabbitmq-server package (and epmd) are on this machine."""
    return SERVER.exists() and CTL.exists() and shutil.which("epmd") is not None


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nobody listens on right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class RabbitNode:
    """One broker node. `start()`, `stop()` and `restart()` keep its ports, data and name."""

    def __init__(self, root: Path, name: str | None = None, low_latency: bool = False,
                 tls: bool = False) -> None:
        self.root = Path(root)
        # tls: an amqps listener too, with a CA and a server certificate of its own (openssl)
        self.tls_port = free_port() if tls else None
        self.erl_args = "-kernel inet_dist_use_interface {127,0,0,1}" + (
            f" {LOW_LATENCY}" if low_latency else "")
        self.name = name or f"episodic{os.getpid()}@localhost"
        self.port = free_port()
        self.dist_port = free_port()
        self.epmd_port = free_port()
        self._server: subprocess.Popen[bytes] | None = None
        self._epmd: subprocess.Popen[bytes] | None = None

    @property
    def url(self) -> str:
        return f"amqp://guest:guest@127.0.0.1:{self.port}/"

    @property
    def tls_url(self) -> str:
        """`amqps://` of the TLS listener (a node started with tls=True); check it against
        `ca_file`."""
        if self.tls_port is None:
            raise NodeError("this node has no TLS listener (RabbitNode(tls=True))")
        return f"amqps://guest:guest@127.0.0.1:{self.tls_port}/"

    @property
    def ca_file(self) -> Path:
        """The CA certificate (PEM) the TLS listener's certificate is signed by."""
        return self.root / "tls" / "ca.pem"

    @property
    def running(self) -> bool:
        return self._server is not None and self._server.poll() is None

    def env(self) -> dict[str, str]:
        """The environment both the server and rabbitmqctl need to find this node."""
        d = str(self.root)
        env = {k: v for k, v in os.environ.items() if not k.startswith(("RABBITMQ_", "ERL_"))}
        env.update(
            HOME=d,
            RABBITMQ_NODENAME=self.name,
            RABBITMQ_NODE_IP_ADDRESS="127.0.0.1",
            RABBITMQ_NODE_PORT=str(self.port),
            RABBITMQ_DIST_PORT=str(self.dist_port),
            RABBITMQ_MNESIA_BASE=f"{d}/mnesia",
            RABBITMQ_LOG_BASE=f"{d}/log",
            RABBITMQ_ENABLED_PLUGINS_FILE=f"{d}/enabled_plugins",
            RABBITMQ_PID_FILE=f"{d}/rabbit.pid",
            RABBITMQ_CONFIG_FILE=f"{d}/rabbitmq",
            ERL_EPMD_ADDRESS="127.0.0.1",
            ERL_EPMD_PORT=str(self.epmd_port),
            RABBITMQ_SERVER_ADDITIONAL_ERL_ARGS=self.erl_args,
        )
        return env

    def start(self, timeout: float = 60.0) -> None:
        """Start the node and return once it accepts AMQP connections."""
        if self.running:
            return
        self.root.mkdir(parents=True, exist_ok=True)
        (self.root / "enabled_plugins").write_text("[].\n")
        if self.tls_port is not None:
            self._write_tls()
        env = self.env()
        if self._epmd is None or self._epmd.poll() is not None:
            self._epmd = subprocess.Popen(
                ["epmd", "-port", str(self.epmd_port), "-address", "127.0.0.1"],
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                start_new_session=True,
            )
        # A pid file left by the node before a restart names a process that is gone: `wait`
        # could read it before the new node writes its own and give up at once. Without one,
        # `wait` waits for the file to appear.
        (self.root / "rabbit.pid").unlink(missing_ok=True)
        with open(self.root / "server.out", "ab") as out:
            # Its own session, so a Ctrl-C meant for pytest does not reach the broker first.
            self._server = subprocess.Popen(
                [str(SERVER)],
                env=env,
                stdout=out,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        wait = self._ctl(
            "wait",
            "--timeout",
            str(int(timeout)),
            str(self.root / "rabbit.pid"),
            timeout=timeout + 10,
        )
        if wait.returncode != 0 or not self.running:
            self._kill_server()
            why = (wait.stderr or wait.stdout or b"").decode(errors="replace")[-500:]
            raise NodeError(f"rabbitmq-server did not start (rabbitmqctl wait: {why}):\n"
                            f"{self._tail()}")

    def stop(self, timeout: float = 30.0) -> None:
        """Stop the node (its data stays, so durable queues survive a later `start()`)."""
        server, self._server = self._server, None
        if server is None:
            return
        if server.poll() is None:
            self._ctl("stop", timeout=timeout)
            try:
                server.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self._server = server
                self._kill_server()
        self._reap_beam()

    def restart(self, timeout: float = 60.0) -> None:
        """Stop, then start on the same ports and data: a broker that went away and came back."""
        self.stop()
        self.start(timeout)

    def drop_connections(self, reason: str = "dropped by the test") -> None:
        """Close every client connection, broker still up: a network blip, in a second."""
        done = self._ctl("close_all_connections", reason, timeout=30)
        if done.returncode != 0:
            raise NodeError(f"close_all_connections failed: {done.stderr.decode()[-500:]}")

    def close(self) -> None:
        """Stop the node and the epmd started for it."""
        try:
            self.stop()
        finally:
            epmd, self._epmd = self._epmd, None
            if epmd is not None and epmd.poll() is None:
                epmd.terminate()
                try:
                    epmd.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    epmd.kill()
                    epmd.wait()

    def __enter__(self) -> RabbitNode:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def ctl(self, *args: str, timeout: float = 30.0) -> str:
        """Run `rabbitmqctl ARGS` on this node (add_user, add_vhost, set_permissions…, as
        docs/broker.md has them); its output, or NodeError with the tail of its errors."""
        done = self._ctl(*args, timeout=timeout)
        if done.returncode != 0:
            raise NodeError(f"rabbitmqctl {' '.join(args[:2])} failed: "
                            f"{(done.stderr or done.stdout).decode(errors='replace')[-500:]}")
        return done.stdout.decode(errors="replace")

    def url_for(self, user: str, password: str, vhost: str = "/") -> str:
        """The AMQP URL of this node for `user` on `vhost` (URL-quoted)."""
        from urllib.parse import quote

        where = f"127.0.0.1:{self.port}/{quote(vhost, safe='')}"
        return f"amqp://{quote(user)}:{quote(password)}@{where}"

    # ---- internals
    def _write_tls(self) -> None:
        """A throwaway CA, a server certificate for 127.0.0.1 signed by it, and the listener's
        config (rabbitmq.conf), once."""
        tls = self.root / "tls"
        if not (tls / "server.pem").exists():
            tls.mkdir(parents=True, exist_ok=True)
            (tls / "ext.cnf").write_text(
                "subjectAltName=DNS:localhost,IP:127.0.0.1\nbasicConstraints=CA:FALSE\n"
                "keyUsage=digitalSignature,keyEncipherment\nextendedKeyUsage=serverAuth\n")
            for cmd in (
                ["req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key",
                 "-out", "ca.pem", "-days", "7", "-subj", "/CN=episodic throwaway CA"],
                ["req", "-newkey", "rsa:2048", "-nodes", "-keyout", "server.key", "-out",
                 "server.csr", "-subj", "/CN=localhost"],
                ["x509", "-req", "-in", "server.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
                 "-CAcreateserial", "-out", "server.pem", "-days", "7", "-extfile", "ext.cnf"],
            ):
                done = subprocess.run(["openssl", *cmd], cwd=tls, capture_output=True,
                                      check=False, timeout=60)
                if done.returncode != 0:
                    raise NodeError(f"openssl {cmd[0]} failed: {done.stderr.decode()[-500:]}")
        (self.root / "rabbitmq.conf").write_text(
            f"listeners.ssl.default = 127.0.0.1:{self.tls_port}\n"
            f"ssl_options.cacertfile = {tls / 'ca.pem'}\n"
            f"ssl_options.certfile = {tls / 'server.pem'}\n"
            f"ssl_options.keyfile = {tls / 'server.key'}\n"
            "ssl_options.verify = verify_none\n"
            "ssl_options.fail_if_no_peer_cert = false\n")

    def _ctl(self, *args: str, timeout: float) -> subprocess.CompletedProcess[bytes]:
        try:
            return subprocess.run(
                [str(CTL), "-n", self.name, *args],
                env=self.env(),
                capture_output=True,
                timeout=timeout,
                check=False,
            )
        except subprocess.TimeoutExpired as e:
            return subprocess.CompletedProcess(e.cmd, 124, b"", b"timed out")

    def _kill_server(self) -> None:
        server, self._server = self._server, None
        if server is not None and server.poll() is None:
            # The shell wrapper turns TERM into a clean stop of the VM; KILL if even that hangs.
            server.terminate()
            try:
                server.wait(timeout=15)
            except subprocess.TimeoutExpired:
                server.kill()
                server.wait()
        self._reap_beam()

    def _reap_beam(self) -> None:
        """Kill the Erlang VM by the PID it wrote, should it outlive its wrapper shell."""
        pid_file = self.root / "rabbit.pid"
        try:
            pid = int(pid_file.read_text().strip())
        except (OSError, ValueError):
            return
        for _ in range(50):
            if not _alive(pid):
                break
            time.sleep(0.1)  # a bounded wait on a real process exit, not on a guess
        else:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
        with contextlib.suppress(OSError):
            pid_file.unlink()

    def _tail(self, lines: int = 30) -> str:
        try:
            text = (self.root / "server.out").read_text(errors="replace")
        except OSError:
            return "(no output)"
        return "\n".join(text.splitlines()[-lines:])


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
