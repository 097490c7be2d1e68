"""Clients that write and read awkwardly: requests written a byte at a time or in odd chunk
sizes (so the supervisor sees every split a stream can have: inside the header, at its
newline, inside and between blobs), a client that reads its replies a little at a time
through a tiny receive buffer (so the supervisor's writes are partial), and clients that
go away before reading (EPIPE on the supervisor's write) or reset the connection
mid-reply (ECONNRESET). Replies must be byte-identical to those of a well-behaved client,
nobody else is held up, and every descriptor of a departed client is closed.

The pauses between the pieces of a request are round trips on a second connection, not
sleeps: when that connection's reply arrives, the supervisor has read every byte written
before its request."""

import io
import json
import random
import socket
import struct

from soak import fd_count, verify_png
from test_gltf import cube_document, glb
from wire import SMALL, Conn, Reader, frame, request

# A request whose blob is a whole glTF asset (newlines, NUL bytes and all): it only
# renders if every blob byte arrived in order.
DOC, BIN = cube_document()
ASSET = glb(DOC, BIN)
GLTF = dict(SMALL, width=48, height=48, camera={"eye": [1.6, 1.3, 2.4], "target": [0, 0, 0]},
            objects=[{"mesh": {"gltf": {"blob": 0}}}])


def gltf_request(id_):
    return frame(dict(GLTF, id=id_, blobs=[len(ASSET), 0, 3]), [ASSET, b"", b"\n{\n"])


def mixed_batch():
    """Renders, errors and blobs, as one pipelined byte string, and the reply count."""
    parts = [request(1), gltf_request(2), b"not json\n",
             frame({"id": 4, "shineness": 1}), request(5, dict(SMALL, width=33, height=17)),
             frame({"id": 6, "blobs": [5]}, [b"\n\n\n\n\n"]),
             request(7, output={"encoding": "base64"}), frame({"op": "info", "id": 8}),
             gltf_request(9), b"\r\n  \t\n", request(10)]
    return b"".join(parts), 10


def comparable(reply):
    """A reply without what differs from run to run (timings, worker and supervisor pids)."""
    h = json.loads(json.dumps(reply.header))
    h.pop("stats", None)
    for key in ("pid", "workers", "queued"):
        h.pop(key, None)
    return h, reply.blobs


def nodelay(conn):
    conn.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return conn


def test_a_request_written_byte_by_byte_is_served_like_a_whole_one(serve):
    s = serve("--listen", "tcp:127.0.0.1:0", "--quiet")
    with s.connect() as whole:
        ref = whole.call(gltf_request("g"))
    assert ref.ok, ref.header
    assert verify_png(ref.blobs[0], 48, 48)
    data = gltf_request("g")
    with nodelay(s.connect()) as slow, s.connect() as pacer:
        for i in range(len(data)):
            slow.send(data[i:i + 1])
            # The pause: once this round trip is answered, the supervisor has read byte i.
            assert pacer.call(frame({"op": "info", "id": i})).ok
        assert comparable(slow.reply()) == comparable(ref)


def test_odd_chunk_sizes_give_the_same_replies(serve):
    s = serve("--listen", "tcp:127.0.0.1:0", "--quiet")
    data, n = mixed_batch()
    with s.connect() as c:
        c.send(data)
        reference = [comparable(r) for r in c.replies(n)]
    codes = [h["error"]["code"] if not h["ok"] else "ok" for h, _ in reference]
    assert codes == ["ok", "ok", "invalid_json", "invalid_request", "ok", "ok", "ok", "ok", "ok",
                     "ok"]
    rng = random.Random(3)
    chunkings = {"primes": [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31],
                 "ones_and_sevens": [1, 1, 7], "random": [rng.randint(1, 4099) for _ in range(64)]}
    for name, sizes in chunkings.items():
        with nodelay(s.connect()) as c, s.connect() as pacer:
            pos, k = 0, 0
            while pos < len(data):
                step = sizes[k % len(sizes)]
                c.send(data[pos:pos + step])
                pos += step
                k += 1
                if k % 8 == 0:  # a pause now and then, on the protocol
                    assert pacer.call(frame({"op": "info", "id": k})).ok
            got = [comparable(r) for r in c.replies(n)]
        assert got == reference, name


class Trickle(io.RawIOBase):
    """A socket read at most `step` bytes at a time, with a round trip on `pacer` every 16
    reads: a reader that lags, so the supervisor's writes to it are partial."""

    def __init__(self, sock, pacer, step=4093):
        self.sock, self.pacer, self.step, self.reads = sock, pacer, step, 0

    def readable(self):
        return True

    def readinto(self, b):
        self.reads += 1
        if self.reads % 16 == 0:  # the other client is served while this one lags
            assert self.pacer.call(request(self.reads)).ok
        return self.sock.recv_into(memoryview(b)[:self.step])


def test_a_slow_reader_gets_partial_writes_and_holds_up_nobody(serve):
    s = serve("--listen", "tcp:127.0.0.1:0", "--quiet")
    big = dict(SMALL, width=512, height=512, output={"compression": 0})  # a 1 MiB PNG
    with s.connect() as c:
        ref = c.call(request("big", big))
    kind, rest = s.addresses[0].split(":", 1)
    host, port = rest.rsplit(":", 1)
    slow = socket.socket()
    slow.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # before connect: a tiny window
    slow.connect((host, int(port)))
    slow.sendall(request("big", big) * 3)
    with s.connect() as pacer:
        trickle = Trickle(slow, pacer)
        reader = Reader(io.BufferedReader(trickle, buffer_size=4093))
        for _ in range(3):
            got = reader.reply()
            assert got.ok and got.blobs == ref.blobs
        assert trickle.reads > 3 * len(ref.blobs[0]) // 4093
    slow.close()


def test_clients_gone_before_reading_cost_nothing_and_leave_no_descriptor(serve):
    s = serve("--listen", "tcp:127.0.0.1:0", "--workers", "1")
    pacer = s.connect()
    assert pacer.call(request("warm")).ok
    sup = s.proc.pid
    baseline = fd_count(sup)
    big = dict(SMALL, width=1024, height=1024, output={"compression": 0})  # 4 MiB each

    # 1. Writes its requests and closes at once, before any reply: the supervisor's writes
    #    then fail with EPIPE (or ECONNRESET once the peer's RST is in).
    c = Conn(s.addresses[0])
    c.send(b"".join(request(i, big) for i in range(6)))
    c.close()
    # 2. Reads one reply header, then resets the connection (SO_LINGER 0: an RST).
    c = Conn(s.addresses[0])
    c.send(b"".join(request(i, big) for i in range(6)))
    assert b'"ok":true' in c.file.readline()
    c.sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    c.close()
    # 3. Half a header, a blob cut short, then gone.
    c = Conn(s.addresses[0])
    c.send(frame({"id": "cut", "blobs": [100000]}, [b"x" * 999]))
    c.close()

    # With one worker, the next request is served after whatever of theirs was started:
    # once it is answered, both have been written to (and found gone) or dropped.
    r = pacer.call(request("after", big))
    assert r.ok and verify_png(r.blobs[0], 1024, 1024)
    assert pacer.call(frame({"op": "info", "id": "i"})).ok  # one more turn of the loop
    assert fd_count(sup) == baseline
    log = s.stderr()
    assert "went away" in log and ("Broken pipe" in log or "reset" in log), log
    info = pacer.call(frame({"op": "info", "id": "j"})).header
    assert len(info["workers"]) == 1 and info["queued"] == 0
    pacer.close()
