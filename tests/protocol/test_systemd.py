"""`shadepipe serve` under systemd's conventions, without systemd running: socket
activation through `systemd-socket-activate` (a Unix and a TCP listener on loopback, passed
by name, a render through each), READY=1 and STOPPING=1 on a NOTIFY_SOCKET the test binds,
and `systemd-analyze verify` on packaging/systemd's units. Each test skips, saying why,
where the tool it needs is missing (scripts/install-deps.sh installs Debian's systemd)."""

import os
import shutil
import signal
import socket
import subprocess
import threading

import pytest

from wire import ROOT, Conn, png_size, request

ACTIVATE = shutil.which("systemd-socket-activate")
ANALYZE = shutil.which("systemd-analyze")
UNITS = ROOT / "packaging" / "systemd"

# systemd-socket-activate gives its child a clean environment: pass on what selects or
# tunes the GL driver, as the rest of the tests see it.
PASSED_ENV = ("LP_", "GALLIUM_", "MESA_", "EGL_", "LIBGL_", "__EGL", "SHADEPIPE_")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Activated:
    """`systemd-socket-activate -l ... shadepipe serve ARGS`, with NOTIFY_SOCKET bound by
    the test. The tool binds the sockets, says so on stderr, and execs the service (same
    process) on the first connection."""

    def __init__(self, shadepipe_bin, listen, names, *args):
        self.notify_name = f"shadepipe-test-notify-{os.getpid()}-{id(self)}"
        self.notify = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self.notify.bind("\0" + self.notify_name)
        self.notify.settimeout(120)
        env_args = [f"-E{k}" for k in os.environ if k.startswith(PASSED_ENV)]
        argv = [ACTIVATE, *[f"-l{a}" for a in listen], f"--fdname={':'.join(names)}",
                f"-ENOTIFY_SOCKET=@{self.notify_name}", *env_args,
                shadepipe_bin, "serve", *args]
        self.proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
        self.log = []
        for _ in listen:  # "Listening on ADDR as FD." once each socket is bound
            line = self.proc.stderr.readline()
            self.log.append(line)
            assert line.startswith("Listening on "), line
        self._thread = threading.Thread(target=self._drain, daemon=True)
        self._thread.start()

    def _drain(self):
        for line in self.proc.stderr:
            self.log.append(line)

    def datagram(self) -> str:
        return self.notify.recv(256).decode()

    def wait(self) -> int:
        rc = self.proc.wait(timeout=120)
        self._thread.join(timeout=10)
        return rc

    def stderr(self) -> str:
        return "".join(self.log)

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        self.notify.close()


@pytest.fixture
def activate(shadepipe_bin):
    if ACTIVATE is None:
        pytest.skip("systemd-socket-activate is not installed (Debian's systemd package; "
                    "scripts/install-deps.sh)")
    started = []

    def start(listen, names, *args):
        a = Activated(shadepipe_bin, listen, names, *args)
        started.append(a)
        return a

    yield start
    for a in started:
        a.kill()


def test_unix_and_tcp_listeners_passed_by_name(activate, tmp_path):
    path = tmp_path / "activated.sock"
    port = free_port()
    a = activate([str(path), f"127.0.0.1:{port}"], ["local", "net"],
                 "--listen", "systemd:local", "--listen", "systemd:net", "--workers", "1")
    for address in (f"unix:{path}", f"tcp:127.0.0.1:{port}"):
        with Conn(address) as c:
            c.sock.settimeout(120)
            r = c.call(request(address))
            assert r.ok, r.header
            assert r.id == address and png_size(r.blobs[0]) == (64, 64)
    assert a.datagram() == "READY=1"
    a.proc.send_signal(signal.SIGTERM)
    assert a.datagram() == "STOPPING=1"
    assert a.wait() == 0, a.stderr()
    log = a.stderr()
    assert f"shadepipe serve: listening on unix:{path}\n" in log
    assert f"shadepipe serve: listening on tcp:127.0.0.1:{port}\n" in log
    assert path.exists(), "systemd's socket file is systemd's to remove"


def test_systemd_takes_every_passed_socket_and_the_token_still_applies(activate, tmp_path):
    path = tmp_path / "all.sock"
    (tmp_path / "token").write_text("tok\n")
    a = activate([str(path)], ["whatever"], "--listen", "systemd",
                 "--auth-token-file", str(tmp_path / "token"))
    with Conn(f"unix:{path}") as c:
        c.sock.settimeout(120)
        assert c.call(request("no token")).code == "unauthorized"
    with Conn(f"unix:{path}") as c:
        c.sock.settimeout(120)
        assert c.call(b'{"op":"auth","token":"tok"}\n').ok
        assert c.call(request("r")).ok
    assert a.datagram() == "READY=1"


def test_a_name_systemd_did_not_pass_is_a_startup_error(activate, tmp_path):
    path = tmp_path / "named.sock"
    a = activate([str(path)], ["web"], "--listen", "systemd:admin")
    with socket.socket(socket.AF_UNIX) as s:
        s.connect(str(path))  # starts the service, which refuses to run
    assert a.wait() == 2
    assert ('shadepipe serve: --listen systemd:admin: systemd passed none of that name; it '
            'passed "web"\n') in a.stderr()


def test_systemd_listen_without_passed_sockets(shadepipe_bin):
    env = {k: v for k, v in os.environ.items() if not k.startswith("LISTEN_")}
    r = subprocess.run([shadepipe_bin, "serve", "--listen", "systemd"], capture_output=True,
                       text=True, stdin=subprocess.DEVNULL, env=env, timeout=60)
    assert r.returncode == 2
    assert r.stderr == ("shadepipe serve: --listen systemd: systemd passed no sockets "
                        "(LISTEN_FDS and LISTEN_PID are not set for this process)\n")


def analyze_verify(*units):
    return subprocess.run([ANALYZE, "verify", *map(str, units)], capture_output=True, text=True,
                          timeout=120)


def test_units_pass_systemd_analyze_verify(shadepipe_bin, tmp_path):
    if ANALYZE is None:
        pytest.skip("systemd-analyze is not installed (Debian's systemd package)")
    # Whether verify can run here at all: a unit that is surely valid.
    probe = tmp_path / "probe" / "probe.service"
    probe.parent.mkdir()
    probe.write_text("[Service]\nType=oneshot\nExecStart=/bin/true\n")
    r = analyze_verify(probe)
    if r.returncode != 0 or r.stderr:
        pytest.skip(f"systemd-analyze verify cannot run in this container: {r.stderr.strip()}")
    # verify checks that ExecStart= is executable: point it at the built binary.
    units = tmp_path / "units"
    units.mkdir()
    for name in ("shadepipe.socket", "shadepipe.service"):
        text = (UNITS / name).read_text()
        (units / name).write_text(text.replace("/usr/bin/shadepipe", shadepipe_bin))
    r = analyze_verify(units / "shadepipe.socket", units / "shadepipe.service")
    assert (r.returncode, r.stdout, r.stderr) == (0, "", "")
    service = (UNITS / "shadepipe.service").read_text()
    assert "ExecStart=/usr/bin/shadepipe serve --listen systemd:shadepipe" in service
    assert "FileDescriptorName=shadepipe" in (UNITS / "shadepipe.socket").read_text()
    for hardening in ("DynamicUser=yes", "ProtectSystem=strict", "ProtectHome=yes",
                      "PrivateTmp=yes", "NoNewPrivileges=yes", "RestrictAddressFamilies=",
                      "SystemCallFilter=", "MemoryHigh=", "MemoryMax=", "Type=notify"):
        assert f"\n{hardening}" in service, hardening
