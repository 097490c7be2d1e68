"""Access control of `shadepipe serve`'s sockets (SECURITY.md): a non-loopback TCP address
needs a token (or --allow-unauthenticated), the token file, the auth message, the mode of
a Unix socket file, --max-connections and --idle-timeout-s. stdin/stdout needs no token."""

import os
import signal
import stat
import subprocess

import pytest

from wire import Conn, frame, png_size, request

AUTH_OK = {"ok": True, "auth": "ok", "blobs": []}


def run_serve(shadepipe_bin, *args):
    """`shadepipe serve ARGS` that is expected to refuse to start."""
    return subprocess.run([shadepipe_bin, "serve", *args], capture_output=True, text=True,
                          stdin=subprocess.DEVNULL, timeout=60)


@pytest.fixture
def token_file(tmp_path):
    path = tmp_path / "token"
    path.write_text("s3cret-Token\n")
    return path


def authed(address, token="s3cret-Token"):
    c = Conn(address)
    c.sock.settimeout(60)
    r = c.call(frame({"op": "auth", "token": token, "id": "a"}))
    assert r.header == dict(AUTH_OK, id="a")
    return c


def test_a_network_address_needs_a_token_or_an_explicit_opt_out(serve, shadepipe_bin,
                                                                 token_file):
    r = run_serve(shadepipe_bin, "--listen", "tcp:0.0.0.0:0")
    assert r.returncode == 2
    assert "is reachable from other hosts" in r.stderr
    assert "--auth-token-file FILE" in r.stderr and "--allow-unauthenticated" in r.stderr
    assert "listening on" not in r.stderr

    s = serve("--listen", "tcp:0.0.0.0:0", "--allow-unauthenticated")
    port = s.addresses[0].rsplit(":", 1)[1]
    with Conn(f"tcp:127.0.0.1:{port}") as c:
        assert c.call(request("open")).ok

    s = serve("--listen", "tcp:0.0.0.0:0", "--auth-token-file", str(token_file))
    port = s.addresses[0].rsplit(":", 1)[1]
    with authed(f"tcp:127.0.0.1:{port}") as c:
        assert c.call(request("authed")).ok
    # Loopback needs neither.
    s = serve("--listen", "tcp:127.0.0.1:0")
    with s.connect() as c:
        assert c.call(request("local")).ok


def test_unreadable_or_empty_token_file_is_a_startup_error(shadepipe_bin, tmp_path):
    missing = tmp_path / "absent"
    r = run_serve(shadepipe_bin, "--listen", f"unix:{tmp_path}/x.sock", "--auth-token-file",
                  str(missing))
    assert r.returncode == 5
    assert r.stderr == (f"shadepipe serve: --auth-token-file {missing} cannot be read: "
                        "No such file or directory\n")
    empty = tmp_path / "empty"
    empty.write_text("\n")
    r = run_serve(shadepipe_bin, "--listen", f"unix:{tmp_path}/x.sock", "--auth-token-file",
                  str(empty))
    assert r.returncode == 2
    assert r.stderr == (f"shadepipe serve: --auth-token-file {empty} holds no token (the file "
                        "is empty)\n")


def test_every_socket_connection_authenticates_first(serve, tmp_path, token_file):
    s = serve("--listen", f"unix:{tmp_path}/t.sock", "--listen", "tcp:127.0.0.1:0",
              "--auth-token-file", str(token_file), "--stdio")
    for address in s.addresses:
        with authed(address) as c:
            r = c.call(request("r"))
            assert r.ok and png_size(r.blobs[0]) == (64, 64)
            # A second auth with the right token is answered again; the stream goes on.
            assert c.call(frame({"op": "auth", "token": "s3cret-Token"})).ok

        with Conn(address) as c:
            r = c.call(frame({"op": "auth", "token": "s3cret-token", "id": 7}))
            assert r.id == 7 and r.code == "unauthorized"
            assert r.header["error"]["message"] == (
                "the token is not the service's (--auth-token-file); the connection is closed")
            assert c.reader.at_eof()

        with Conn(address) as c:
            r = c.call(request("first"))
            assert r.id == "first" and r.code == "unauthorized"
            assert r.header["error"]["message"].startswith("this service needs a token")
            assert c.reader.at_eof()

    # stdin/stdout is the user's own: no token, and an auth message is not needed there.
    assert s.call(request("stdio")).ok
    r = s.call(frame({"op": "auth", "token": "whatever", "id": 1}))
    assert r.header == {"id": 1, "ok": True, "auth": "not_required", "blobs": []}
    s.signal(signal.SIGTERM)
    assert s.wait() == 0, s.stderr()


def test_unix_socket_file_mode(serve, shadepipe_bin, tmp_path):
    serve("--listen", f"unix:{tmp_path}/default.sock")
    assert stat.S_IMODE(os.stat(tmp_path / "default.sock").st_mode) == 0o660
    serve("--listen", f"unix:{tmp_path}/private.sock", "--socket-mode", "600")
    assert stat.S_IMODE(os.stat(tmp_path / "private.sock").st_mode) == 0o600
    r = run_serve(shadepipe_bin, "--listen", f"unix:{tmp_path}/x.sock", "--socket-mode", "0999")
    assert r.returncode == 2
    assert r.stderr == ('shadepipe serve: --socket-mode needs octal permission bits from 0 to '
                        '0777, got "0999"\n')


def test_connections_past_the_limit_are_refused(serve, tmp_path):
    s = serve("--listen", f"unix:{tmp_path}/m.sock", "--max-connections", "2")
    first, second = s.connect(), s.connect()
    for c in (first, second):  # both accepted and counted once each has its reply
        assert c.call(frame({"op": "info", "id": 1})).ok
    with s.connect() as third:
        r = third.reply()  # written as it is accepted, before anything is read
        assert r.code == "overloaded" and r.id is None
        assert "--max-connections" in r.header["error"]["message"]
        assert third.reader.at_eof()
    first.shutdown_write()
    assert first.reader.at_eof()  # the service has closed it: a place is free again
    first.close()
    with s.connect() as fourth:
        assert fourth.call(request("again")).ok
    assert second.call(request("still")).ok
    second.close()


def test_silent_connections_are_closed(serve, tmp_path):
    s = serve("--listen", f"unix:{tmp_path}/i.sock", "--idle-timeout-s", "1")
    with s.connect() as c:
        c.sock.settimeout(60)
        assert c.call(request("r")).ok
        assert c.reader.at_eof()  # a second of silence after its reply
    with s.connect() as c:
        c.sock.settimeout(60)
        c.send(b'{"id": "half')  # a message begun and never finished
        assert c.reader.at_eof()
    with s.connect() as c:  # the service itself goes on
        assert c.call(request("after")).ok
    s.signal(signal.SIGTERM)
    assert s.wait() == 0
    assert s.stderr().count("sent nothing for 1 s (--idle-timeout-s); closing it") >= 2
