"""Byte-level helpers for the protocol and fault tests: framing, reading replies, and a
handle on a running `shadepipe serve`.

The tests speak the wire protocol directly (api/PROTOCOL.md) rather than through the
Python client, so that what they check is the bytes. Every reply read through this module
is validated against api/schema/reply.schema.json.

Nothing here waits by sleeping: a test synchronises on what the service writes (a reply,
the "listening on" line, the process's exit).
"""

from __future__ import annotations

import io
import json
import os
import pathlib
import signal
import socket
import struct
import subprocess
import threading
import zlib
from dataclasses import dataclass, field

import jsonschema

ROOT = pathlib.Path(__file__).resolve().parents[2]
REPLY_SCHEMA = json.loads((ROOT / "api" / "schema" / "reply.schema.json").read_text())
_VALIDATOR = jsonschema.Draft202012Validator(REPLY_SCHEMA)

# The small scene most tests render: fast on llvmpipe, still a lit sphere.
SMALL = {"width": 64, "height": 64, "objects": [{"mesh": {"primitive": "sphere", "slices": 16,
                                                          "stacks": 8}}]}

# A render that takes many seconds on llvmpipe (about 5.6 s on a 2-core machine: 7.8
# million triangles, 2048x2048 with 4x MSAA): the tests that need a request past its
# deadline run it with a --timeout-ms well below that and far above what SMALL takes on a
# cold worker. The near plane cuts the sphere open, so that no triangle of it is hidden
# (--cull-hidden would leave out most of its far side otherwise).
HUGE = {"width": 2048, "height": 2048, "msaa": 4, "camera": {"near": 2.5},
        "objects": [{"mesh": {"primitive": "sphere", "slices": 2800, "stacks": 1400}}]}
HUGE_TIMEOUT_MS = 3000


def binary() -> str:
    path = os.environ.get("SHADEPIPE_BIN")
    if not path:
        raise RuntimeError("set SHADEPIPE_BIN to the shadepipe executable")
    return path


def frame(header, blobs=()) -> bytes:
    """One message: the header (a dict, or raw bytes/str taken as they are) and its blobs."""
    if isinstance(header, dict):
        header = json.dumps(header, separators=(",", ":"))
    if isinstance(header, str):
        header = header.encode()
    return header + b"\n" + b"".join(blobs)


def request(id_, scene=None, **fields) -> bytes:
    """A framed render request with the given id (SMALL unless a scene is given)."""
    body = dict(SMALL if scene is None else scene)
    body.update(fields)
    body["id"] = id_
    return frame(body)


@dataclass
class Reply:
    header: dict
    blobs: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.header["ok"]

    @property
    def code(self):
        return None if self.ok else self.header["error"]["code"]

    @property
    def id(self):
        return self.header["id"]


class Reader:
    """Reads framed replies from a binary stream with read(n) and readline()."""

    def __init__(self, stream):
        self.stream = stream

    def _exactly(self, n: int) -> bytes:
        chunks = []
        while n > 0:
            chunk = self.stream.read(n)
            if not chunk:
                raise EOFError(f"stream ended with {n} blob bytes missing")
            chunks.append(chunk)
            n -= len(chunk)
        return b"".join(chunks)

    def reply(self) -> Reply:
        line = self.stream.readline()
        if not line:
            raise EOFError("stream ended before a reply")
        assert line.endswith(b"\n"), f"reply header without newline: {line[:200]!r}"
        header = json.loads(line)
        _VALIDATOR.validate(header)
        blobs = [self._exactly(b["bytes"]) for b in header.get("blobs", [])]
        return Reply(header, blobs)

    def replies(self, n: int) -> list[Reply]:
        return [self.reply() for _ in range(n)]

    def at_eof(self) -> bool:
        return self.stream.read(1) == b""


def png_size(data: bytes) -> tuple[int, int]:
    """Width and height of a PNG, after checking its signature and IHDR CRC."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    length, kind = struct.unpack(">I4s", data[8:16])
    assert kind == b"IHDR" and length == 13
    (crc,) = struct.unpack(">I", data[29:33])
    assert crc == zlib.crc32(data[12:29]), "bad IHDR CRC"
    return struct.unpack(">II", data[16:24])


def image_of(reply: Reply) -> bytes:
    assert reply.ok, reply.header
    if reply.header["blobs"]:
        return reply.blobs[0]
    import base64

    return base64.b64decode(reply.header["image"]["base64"])


class Serve:
    """A running `shadepipe serve`, on stdio and/or the sockets given by --listen.

    stderr is collected by a thread, so the service never blocks on its log; listening
    addresses are parsed from it as they appear (the service prints them before it serves).
    """

    def __init__(self, *args: str):
        self.args = [binary(), "serve", *args]
        self.proc = subprocess.Popen(self.args, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, bufsize=0)
        self.stdout = io.BufferedReader(self.proc.stdout, buffer_size=1 << 16)
        self.reader = Reader(self.stdout)
        self.log: list[str] = []
        self.addresses: list[str] = []
        self._listening = threading.Condition()
        self._log_done = False
        expected = sum(1 for a in args if a == "--listen")
        self._thread = threading.Thread(target=self._drain_stderr, daemon=True)
        self._thread.start()
        with self._listening:
            self._listening.wait_for(lambda: len(self.addresses) >= expected or self._log_done)
        if len(self.addresses) < expected:
            raise RuntimeError("serve did not listen:\n" + "".join(self.log))

    def _drain_stderr(self):
        for raw in self.proc.stderr:
            line = raw.decode(errors="replace")
            with self._listening:
                self.log.append(line)
                if "listening on " in line:
                    self.addresses.append(line.split("listening on ", 1)[1].strip())
                    self._listening.notify_all()
        with self._listening:
            self._log_done = True
            self._listening.notify_all()

    # ---- stdio ----
    def send(self, data: bytes):
        view = memoryview(data)
        while view:
            view = view[self.proc.stdin.write(view):]

    def close_stdin(self):
        self.proc.stdin.close()

    def reply(self) -> Reply:
        return self.reader.reply()

    def replies(self, n: int) -> list[Reply]:
        return self.reader.replies(n)

    def call(self, data: bytes) -> Reply:
        self.send(data)
        return self.reply()

    def info(self) -> dict:
        r = self.call(frame({"op": "info", "id": "info"}))
        assert r.ok, r.header
        return r.header

    # ---- sockets ----
    def connect(self, address: str | None = None) -> "Conn":
        address = address or self.addresses[0]
        return Conn(address)

    # ---- life ----
    def signal(self, sig=signal.SIGTERM):
        self.proc.send_signal(sig)

    def wait(self, timeout=120) -> int:
        rc = self.proc.wait(timeout=timeout)
        self._thread.join(timeout=10)
        return rc

    def stderr(self) -> str:
        with self._listening:
            return "".join(self.log)

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


class Conn:
    """A socket connection to the service (unix:PATH or tcp:HOST:PORT)."""

    def __init__(self, address: str):
        kind, rest = address.split(":", 1)
        if kind == "unix":
            self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            self.sock.connect(rest)
        else:
            host, port = rest.rsplit(":", 1)
            self.sock = socket.create_connection((host.strip("[]"), int(port)))
        self.file = self.sock.makefile("rb")
        self.reader = Reader(self.file)

    def send(self, data: bytes):
        self.sock.sendall(data)

    def reply(self) -> Reply:
        return self.reader.reply()

    def replies(self, n):
        return self.reader.replies(n)

    def call(self, data: bytes) -> Reply:
        self.send(data)
        return self.reply()

    def shutdown_write(self):
        self.sock.shutdown(socket.SHUT_WR)

    def close(self):
        self.file.close()
        self.sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
