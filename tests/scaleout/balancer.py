"""HAProxy for the scale-out tests: deploy/haproxy/haproxy.cfg, with this test's frontend
port and servers, shorter check intervals, and a stats socket to wait on.

The frontend port is picked free at runtime (bound to port 0, read back, released: HAProxy
then binds it); the services listen on port 0 themselves and print theirs. Nothing waits
by sleeping: `wait_status` polls the stats socket until the servers are in the state
asked for, within a deadline.
"""

import os
import pathlib
import re
import shutil
import socket
import subprocess
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
CONFIG = ROOT / "deploy" / "haproxy" / "haproxy.cfg"


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def tcp_port(address: str) -> int:
    return int(address.rsplit(":", 1)[1])


def agent_address(serve) -> str:
    for line in serve.log:
        if "agent check on " in line:
            return line.split("agent check on ", 1)[1].strip()
    raise AssertionError("serve printed no agent check address:\n" + serve.stderr())


class HAProxy:
    def __init__(self, tmp: pathlib.Path, services):
        """services: wire.Serve processes, each with --listen tcp:127.0.0.1:0 and
        --agent-listen tcp:127.0.0.1:0."""
        self.port = free_port()
        self.address = f"tcp:127.0.0.1:{self.port}"
        self.stats = tmp / "haproxy-stats.sock"
        self.names = [f"sp{i + 1}" for i in range(len(services))]
        text = CONFIG.read_text()
        servers = "".join(
            f"    server {name} 127.0.0.1:{tcp_port(s.addresses[0])} "
            f"agent-port {tcp_port(agent_address(s))}\n"
            for name, s in zip(self.names, services))
        # The backend is the file's last section: its servers are replaced by these.
        text = re.sub(r"(?m)^    server .*\n", "", text) + servers
        text = re.sub(r"(?m)^    bind .*$", f"    bind 127.0.0.1:{self.port}", text)
        text = re.sub(r"(?m)^(global\n)", rf"\1    stats socket {self.stats} level admin\n",
                      text)
        # Checks every 100 ms instead of 2 s, so that a dead server is noticed at once; a
        # refused connection is retried after min(timeout connect, 1 s).
        text = text.replace("inter 2s", "inter 100ms").replace("agent-inter 2s",
                                                               "agent-inter 100ms")
        text = text.replace("timeout connect 2s", "timeout connect 200ms")
        self.config = tmp / "haproxy.cfg"
        self.config.write_text(text)
        self.log = open(tmp / "haproxy.log", "wb")
        self.proc = subprocess.Popen(["haproxy", "-db", "-f", str(self.config)],
                                     stdout=self.log, stderr=subprocess.STDOUT)
        self.wait_status({name: "UP" for name in self.names})

    def status(self) -> dict:
        """Each server's status as `show stat` reports it ("UP", "DOWN", "DRAIN", ...)."""
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
            s.connect(str(self.stats))
            s.sendall(b"show stat\n")
            data = b""
            while chunk := s.recv(65536):
                data += chunk
        lines = data.decode().splitlines()
        fields = lines[0].lstrip("# ").split(",")
        out = {}
        for line in lines[1:]:
            row = dict(zip(fields, line.split(",")))
            if row.get("pxname") == "renderers" and row.get("svname") in self.names:
                out[row["svname"]] = row["status"]
        return out

    def wait_status(self, wanted: dict, deadline_s: float = 20):
        """Waits until every server named in `wanted` has a status starting with its value."""
        end = time.monotonic() + deadline_s
        seen = {}
        while time.monotonic() < end:
            assert self.proc.poll() is None, self.log_text()
            try:
                seen = self.status()
            except OSError:
                seen = {}  # the stats socket is not there yet
            if all(seen.get(k, "").startswith(v) for k, v in wanted.items()):
                return seen
            time.sleep(0.02)  # polling a condition, with a deadline
        raise AssertionError(f"HAProxy servers {seen}, wanted {wanted}:\n{self.log_text()}")

    def log_text(self) -> str:
        self.log.flush()
        return pathlib.Path(self.log.name).read_text(errors="replace")

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()


@pytest.fixture
def haproxy(tmp_path):
    """haproxy(services) -> HAProxy in front of them, all UP; stopped at the end."""
    if shutil.which("haproxy") is None:
        pytest.skip("haproxy is not installed (Debian's haproxy; scripts/install-deps.sh)")
    started = []

    def start(services):
        h = HAProxy(tmp_path, services)
        started.append(h)
        return h

    yield start
    for h in started:
        h.stop()
