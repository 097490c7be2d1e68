"""`shadepipe serve --listen`: Unix and TCP sockets at once, many concurrent connections,
per-stream reply order, half-closed streams, and a clean exit on SIGTERM."""

import signal
import threading

from wire import SMALL, frame, png_size, request


def test_unix_and_tcp_listeners_serve_many_connections(serve, tmp_path):
    path = tmp_path / "sp.sock"
    s = serve("--listen", f"unix:{path}", "--listen", "tcp:127.0.0.1:0", "--workers", "2")
    assert s.addresses[0] == f"unix:{path}"
    assert s.addresses[1].startswith("tcp:127.0.0.1:") and not s.addresses[1].endswith(":0")

    errors = []

    def client(n):
        try:
            with s.connect(s.addresses[n % 2]) as c:
                ids = [f"c{n}-{i}" for i in range(15)]
                c.send(b"".join(request(i, dict(SMALL, width=32 + n, height=32)) for i in ids))
                replies = c.replies(len(ids))
                assert [r.id for r in replies] == ids
                for r in replies:
                    assert r.ok, r.header
                    assert png_size(r.blobs[0]) == (32 + n, 32)
        except Exception as e:  # reported by the main thread
            errors.append(e)

    threads = [threading.Thread(target=client, args=(n,)) for n in range(12)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors

    # stdin is not a stream with --listen: the service is still up after it ends.
    s.close_stdin()
    with s.connect() as c:
        assert c.call(frame({"op": "info", "id": 1})).ok
    s.signal(signal.SIGTERM)
    assert s.wait() == 0, s.stderr()
    assert not path.exists(), "the socket file is removed at exit"


def test_stdio_alongside_listeners(serve, tmp_path):
    s = serve("--listen", f"unix:{tmp_path}/a.sock", "--stdio")
    assert s.call(request("stdio")).ok
    with s.connect() as c:
        assert c.call(request("sock")).ok
    s.close_stdin()  # ends the stdio stream only
    with s.connect() as c:
        assert c.call(request("still")).ok
    s.signal(signal.SIGTERM)
    assert s.wait() == 0


def test_half_closed_socket_gets_every_reply(serve, tmp_path):
    s = serve("--listen", f"unix:{tmp_path}/b.sock")
    with s.connect() as c:
        c.send(request(1) + request(2) + b'{"id": 3, "wid')
        c.shutdown_write()
        one, two, cut = c.replies(3)
        assert one.ok and two.ok
        assert cut.code == "truncated" and cut.id is None
        assert c.reader.at_eof()  # the service closes a finished stream
    with s.connect() as c:
        assert c.call(request("next")).ok


def test_stale_socket_file_is_replaced(serve, tmp_path):
    path = tmp_path / "stale.sock"
    first = serve("--listen", f"unix:{path}")
    first.proc.kill()  # leaves the socket file behind
    first.proc.wait()
    assert path.exists()
    second = serve("--listen", f"unix:{path}")
    with second.connect() as c:
        assert c.call(request(1)).ok
    second.signal(signal.SIGINT)
    assert second.wait() == 0


def test_live_socket_is_not_stolen(serve, tmp_path, shadepipe_bin):
    import subprocess

    path = tmp_path / "live.sock"
    serve("--listen", f"unix:{path}")
    r = subprocess.run([shadepipe_bin, "serve", "--listen", f"unix:{path}"], capture_output=True,
                       text=True, stdin=subprocess.DEVNULL)
    assert r.returncode == 5 and "another server" in r.stderr


def test_sigterm_with_socket_requests_in_flight(serve, tmp_path):
    path = tmp_path / "c.sock"
    s = serve("--listen", f"unix:{path}", "--workers", "1")
    scene = dict(SMALL, width=256, height=256, msaa=4)
    with s.connect() as c:
        data = b"".join(request(i, scene) for i in range(5))
        assert len(data) < 4096  # one small send arrives as one piece: read all at once
        c.send(data)
        first = c.reply()  # so all five have been read by now
        s.signal(signal.SIGTERM)
        rest = c.replies(4)
        assert c.reader.at_eof()
    assert [r.id for r in [first] + rest] == list(range(5))
    assert all(r.ok for r in [first] + rest)
    assert s.wait() == 0, s.stderr()
    assert not path.exists()


def test_client_that_never_reads_holds_up_only_itself(serve, tmp_path):
    s = serve("--listen", f"unix:{tmp_path}/d.sock", "--workers", "2")
    # 4 MiB replies (uncompressed 1024x1024 PNGs) that the client never reads: far more
    # than its socket holds, so the service's writes to it would block if they could.
    big = dict(SMALL, width=1024, height=1024, output={"compression": 0})
    stuck = s.connect()
    stuck.send(b"".join(request(i, big) for i in range(12)))
    with s.connect() as c:
        c.send(b"".join(request(i) for i in range(5)))
        replies = c.replies(5)
        assert [r.id for r in replies] == list(range(5)) and all(r.ok for r in replies)
    stuck.close()
    with s.connect() as c:
        assert c.call(request("after")).ok
    s.signal(signal.SIGTERM)
    assert s.wait() == 0, s.stderr()
