"""A client of `shadepipe serve` (api/PROTOCOL.md), on the standard library alone.

The protocol is one framing for every transport: a message is one line of JSON ended by
"\\n", then the binary blobs its "blobs" field lists. This module writes requests, reads
replies, and either spawns a private ``shadepipe serve`` on pipes or connects to a running
one on a Unix or TCP socket.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import socket
import subprocess
import threading
import time
from dataclasses import dataclass, field
from typing import Iterable, Sequence

from .errors import ConnectionLost, ProtocolError, ShadepipeError, error_from_reply

__all__ = ["Client", "Reply", "encode_message"]


def encode_message(header: dict, blobs: Sequence[bytes] = ()) -> bytes:
    """Frames one message: the header as one line of JSON, then the blobs.

    When blobs are given, their lengths are written into ``header["blobs"]``.
    """
    if blobs:
        header = dict(header, blobs=[len(b) for b in blobs])
    line = json.dumps(header, separators=(",", ":"), ensure_ascii=False, allow_nan=False)
    return line.encode("utf-8") + b"\n" + b"".join(bytes(b) for b in blobs)


@dataclass
class Reply:
    """One reply: its header (a dict) and the blobs that followed it."""

    header: dict
    blobs: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return bool(self.header.get("ok"))

    @property
    def images(self) -> dict:
        """The reply's PNGs by name ("image"; for compare also "heatmap" and "reference"
        when asked for), whether they came as blobs or as base64."""
        out = {}
        for descriptor, blob in zip(self.header.get("blobs", []), self.blobs):
            out[descriptor.get("name", "image")] = blob
        for name in ("image", "heatmap", "reference"):
            value = self.header.get(name)
            if isinstance(value, dict) and "base64" in value:
                out[name] = base64.b64decode(value["base64"])
        return out

    @property
    def image_types(self) -> dict:
        """The type of each image by name: "image/png", or for the request's "output"
        format "image/x-exr" or "image/tiff" (a compare's stored reference keeps its own,
        "image/jpeg" included)."""
        out = {}
        for descriptor in self.header.get("blobs", []):
            if isinstance(descriptor, dict):
                out[descriptor.get("name", "image")] = descriptor.get("type", "image/png")
        for name in ("image", "heatmap", "reference"):
            value = self.header.get(name)
            if isinstance(value, dict) and "base64" in value:
                out[name] = value.get("type", "image/png")
        return out

    @property
    def format(self) -> str:
        """The image's format: "png", or "exr" / "tiff" when the request asked for it."""
        return self.header.get("format", "png")

    @property
    def image(self) -> bytes:
        """The image of a render reply (the candidate's, for compare): PNG bytes, or EXR or
        TIFF bytes when the request's "output" asked for that format (see format)."""
        image = self.images.get("image")
        if image is None:
            raise ProtocolError("protocol_error", "the reply carries no image")
        return image

    def raise_for_error(self) -> "Reply":
        if not self.ok:
            raise error_from_reply(self.header)
        return self


class _Stream:
    """A byte stream in both directions: pipes to a child, or a socket."""

    def __init__(self, reader, write, close):
        self.reader = reader
        self.write = write
        self._close = close

    def read_exactly(self, n: int) -> bytes:
        data = self.reader.read(n)
        if data is None or len(data) != n:
            raise ConnectionLost("connection_lost",
                                 f"the service closed the stream {n - len(data or b'')} bytes "
                                 "short of a reply's blob")
        return data

    def read_reply(self) -> Reply:
        line = self.reader.readline()
        if not line:
            raise ConnectionLost("connection_lost", "the service closed the stream")
        if not line.endswith(b"\n"):
            raise ConnectionLost("connection_lost", "the stream ended inside a reply header")
        try:
            header = json.loads(line)
        except ValueError as e:
            raise ProtocolError("protocol_error", f"unreadable reply header: {e}") from None
        if not isinstance(header, dict) or "ok" not in header:
            raise ProtocolError("protocol_error", f"unexpected reply header: {line[:200]!r}")
        blobs = []
        for descriptor in header.get("blobs", []):
            n = descriptor.get("bytes") if isinstance(descriptor, dict) else descriptor
            if not isinstance(n, int) or n < 0:
                raise ProtocolError("protocol_error", f"bad blob descriptor {descriptor!r}")
            blobs.append(self.read_exactly(n))
        return Reply(header, blobs)

    def close(self):
        self._close()


def _parse_address(address: str):
    if address.startswith("unix:"):
        return socket.AF_UNIX, address[5:]
    if address.startswith("tcp:"):
        host, _, port = address[4:].rpartition(":")
        if not host or not port.isdigit():
            raise ValueError(f"bad address {address!r}; want tcp:HOST:PORT")
        return socket.AF_INET6 if ":" in host.strip("[]") else socket.AF_INET, \
            (host.strip("[]"), int(port))
    if address.startswith("/") or address.startswith("."):
        return socket.AF_UNIX, address
    raise ValueError(f"bad address {address!r}; want unix:PATH or tcp:HOST:PORT")


_RESEND_CODES = ("overloaded", "truncated")


class _Resend(Exception):
    """The service did not take a request (overloaded, or cut off while it stopped)."""


def _scene_and_blobs(item) -> tuple:
    """A render_many item: a request dict, or a (request, blobs) pair."""
    if isinstance(item, dict):
        return item, ()
    scene, blobs = item
    return scene, tuple(blobs)


class Client:
    """A connection to a shadepipe service.

    ``Client()`` spawns ``shadepipe serve`` on pipes: the executable is ``executable``, else
    the ``SHADEPIPE_BIN`` environment variable, else ``shadepipe`` on ``PATH``; ``args`` are
    extra options for ``serve`` (``["--workers", "2"]``). ``Client(address="unix:/run/sp.sock")``
    or ``Client(address="tcp:127.0.0.1:7000")`` connects to a running service instead (or
    to a load balancer in front of several: deploy/haproxy/).
    ``token`` is the service's access token (the content of its ``--auth-token-file``,
    without the trailing newline): it is sent as the connection's first message, and a
    wrong one raises :class:`Unauthorized`. Where the service needs none (pipes, or no
    ``--auth-token-file``) a token is accepted and ignored.

    On an address, a connection that is lost (the service was killed or stopped, a
    balancer closed it) or a request the service did not take (``overloaded``, or one it
    cut off while stopping) is not an error: the client connects again and sends every
    request that got no reply once more, so each is answered exactly once and in order
    (renders are idempotent). After ``tries`` connections in a row that bring no reply it
    raises :class:`ConnectionLost`. Between tries it waits 50 ms, doubling up to 2 s.

    One Client carries one request at a time; :meth:`render_many` pipelines many. It is not
    meant to be shared between threads without a lock of your own (calls are serialised by
    an internal lock, so sharing is safe but not concurrent). Use it as a context manager,
    or call :meth:`close`.
    """

    def __init__(self, executable: str | None = None, *, address: str | None = None,
                 args: Iterable[str] = (), quiet: bool = True, timeout: float | None = None,
                 token: str | None = None, tries: int = 5):
        self._lock = threading.Lock()
        self._next_id = 0
        self._proc = None
        self._address = address
        self._timeout = timeout
        self._token = token
        self._tries = max(1, tries)
        self.reconnects = 0
        """How many times a lost connection was made again."""
        if address is not None:
            _parse_address(address)  # a malformed address fails here, not as a retry
            self._stream = self._connect()
            self._authenticate(token)
            return
        exe = executable or os.environ.get("SHADEPIPE_BIN") or shutil.which("shadepipe")
        if not exe:
            raise FileNotFoundError("no shadepipe executable: pass executable=..., set "
                                    "SHADEPIPE_BIN, or put shadepipe on PATH")
        argv = [exe, "serve", *(["--quiet"] if quiet else []), *args]
        self._proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        proc = self._proc

        def write(data: bytes):
            proc.stdin.write(data)
            proc.stdin.flush()

        def close_pipes():
            try:
                proc.stdin.close()
            except OSError:
                pass  # the service is gone already
            proc.wait()
            proc.stdout.close()

        self._stream = _Stream(proc.stdout, write, close_pipes)
        self._authenticate(token)

    def _connect(self) -> _Stream:
        family, where = _parse_address(self._address)
        sock = socket.socket(family, socket.SOCK_STREAM)
        sock.settimeout(self._timeout)
        try:
            sock.connect(where)
        except OSError:
            sock.close()
            raise
        reader = sock.makefile("rb")

        def close_socket():
            reader.close()
            sock.close()

        return _Stream(reader, sock.sendall, close_socket)

    def _authenticate(self, token: str | None):
        if token is None:
            return
        try:
            self._send(encode_message({"op": "auth", "id": "auth", "token": token}))
            self._read_reply().raise_for_error()
        except ShadepipeError:
            self.close()
            raise

    # ---- lifetime --------------------------------------------------------------------

    def close(self) -> int | None:
        """Ends the stream. A spawned service answers what it has read and exits; its exit
        status is returned (0 on a clean exit)."""
        self._stream.close()
        return self._proc.returncode if self._proc else None

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def pid(self) -> int | None:
        """The process id of a spawned service (the supervisor), else None."""
        return self._proc.pid if self._proc else None

    # ---- the stream ------------------------------------------------------------------

    def _with_id(self, header: dict) -> dict:
        if "id" in header:
            return header
        self._next_id += 1
        return dict(header, id=f"py-{self._next_id}")

    def _send(self, data: bytes):
        try:
            self._stream.write(data)
        except OSError as e:
            raise ConnectionLost("connection_lost", f"cannot write to the service: {e}") from None

    def _read_reply(self) -> Reply:
        try:
            return self._stream.read_reply()
        except OSError as e:
            raise ConnectionLost("connection_lost", f"cannot read from the service: {e}") from None

    def _check_id(self, sent: dict, reply: Reply):
        # A reply to a header the service could not read carries id null.
        got = reply.header.get("id")
        if got is not None and got != sent.get("id"):
            raise ProtocolError("protocol_error",
                                f"reply for id {got!r} where {sent.get('id')!r} was expected")

    def _pipeline(self, messages: list, replies: list, count: int, resend: bool = True):
        """Writes `messages` (a helper thread) while reading replies into `replies` until it
        holds `count`. Raises ConnectionLost, or (with `resend`, on an address) _Resend for
        a request the service did not take."""
        def writer():
            try:
                self._send(b"".join(messages))
            except ShadepipeError:
                pass  # the reader finds the stream ended, and says so

        thread = threading.Thread(target=writer, daemon=True)
        thread.start()
        try:
            while len(replies) < count:
                reply = self._read_reply()
                error = reply.header.get("error")
                if (resend and self._address is not None and not reply.ok
                        and isinstance(error, dict)
                        and error.get("code") in _RESEND_CODES):
                    raise _Resend(f"{error.get('code')}: {error.get('message')}")
                replies.append(reply)
        except (ShadepipeError, _Resend):
            self._stream.close()  # ends the writer too, should it be blocked
            thread.join()
            raise
        thread.join()

    def _exchange(self, messages: list) -> list:
        """Sends the framed messages pipelined and returns one reply each, in order. On an
        address a lost connection is made again and the messages without a reply resent."""
        replies: list = []
        failures = 0
        last = ""
        while True:
            done = len(replies)
            try:
                self._pipeline(messages[done:], replies, len(messages))
                return replies
            except ConnectionLost as e:
                if self._address is None:
                    raise
                last = e.message
            except _Resend as e:
                last = str(e)
            failures = 1 if len(replies) > done else failures + 1
            while True:
                if failures >= self._tries:
                    raise ConnectionLost(
                        "connection_lost",
                        f"gave up on {self._address} after {self._tries} tries in a row "
                        f"without a reply: {last}")
                time.sleep(min(0.05 * 2 ** (failures - 1), 2.0))
                try:
                    self._stream = self._connect()
                    self.reconnects += 1
                    self._authenticate(self._token)
                    break
                except (OSError, ConnectionLost) as e:
                    last = str(e)
                    failures += 1

    # ---- requests --------------------------------------------------------------------

    def request(self, header: dict, blobs: Sequence[bytes] = ()) -> Reply:
        """Sends one request (any op) and returns its reply, error or not."""
        header = self._with_id(header)
        with self._lock:
            reply = self._exchange([encode_message(header, blobs)])[0]
        self._check_id(header, reply)
        return reply

    def request_many(self, requests: Iterable) -> list:
        """Sends many requests (any op; each a dict or a ``(request, blobs)`` pair)
        pipelined on one stream and returns their replies in order, errors included, as
        :meth:`request` does for one."""
        items = [_scene_and_blobs(item) for item in requests]
        headers = [self._with_id(header) for header, _ in items]
        messages = [encode_message(h, blobs) for h, (_, blobs) in zip(headers, items)]
        with self._lock:
            replies = self._exchange(messages)
        for h, reply in zip(headers, replies):
            self._check_id(h, reply)
        return replies

    def send_raw(self, data: bytes, replies: int = 1) -> list:
        """Writes `data` as it is (one or more framed messages, e.g. an op or field this
        client does not model, or bytes to test the service with) and returns the next
        `replies` replies. Nothing is checked or resent: a lost connection raises
        ConnectionLost."""
        with self._lock:
            got: list = []
            self._pipeline([bytes(data)], got, replies, resend=False)
            return got

    def render(self, scene: dict, blobs: Sequence[bytes] = (), *,
               accuracy: float | None = None) -> bytes:
        """Renders one request (api/REQUEST.md) and returns the image's bytes: PNG, or the
        EXR or TIFF its "output" asks for.

        ``accuracy`` sets the request's ``"accuracy"`` budget (levels of mean absolute error
        against the float64 reference, api/REQUEST.md "Accuracy"): the tessellation, msaa
        and exact fields the scene leaves out are chosen to meet it; ``request()`` returns
        the reply whose ``stats["accuracy"]`` says what was chosen.

        Raises the ShadepipeError subclass of the error code when the service refuses or
        fails (InvalidRequest, LimitExceeded, Timeout, WorkerCrashed, Overloaded, ...).
        """
        if accuracy is not None:
            scene = {**scene, "accuracy": accuracy}
        return self.request(scene, blobs).raise_for_error().image

    def render_many(self, scenes: Iterable, *, return_exceptions: bool = False) -> list:
        """Renders many requests pipelined on one stream; the PNGs come back in order.

        Each item is a request dict, or a ``(request, blobs)`` pair whose blobs (bytes: a
        .glb, textures) the request refers to by index. All requests are written (by a
        helper thread) while replies are read, so the stream never waits for a round trip.
        With ``return_exceptions`` a failed request's slot holds its ShadepipeError;
        otherwise the first error is raised after every reply has been read, so the stream
        stays usable.
        """
        results: list = []
        for reply in self.request_many(scenes):
            results.append(reply.image if reply.ok else error_from_reply(reply.header))
        if not return_exceptions:
            for r in results:
                if isinstance(r, ShadepipeError):
                    raise r
        return results

    def compare(self, request: dict) -> Reply:
        """Runs an ``"op": "compare"`` request (the op is set for you) and returns its reply:
        ``reply.header["verdict"]`` ("pass", "warn", "fail"), ``reply.header["metrics"]``,
        and ``reply.images`` ("image", plus "heatmap" / "reference" when asked for).
        A failed comparison is a reply, not an exception; a request that cannot be served
        raises as :meth:`render` does."""
        return self.request(dict(request, op="compare")).raise_for_error()

    def info(self) -> dict:
        """The service's version, backend, GL renderer and version, limits, and workers."""
        return self.request({"op": "info"}).raise_for_error().header

    def ping(self) -> dict:
        """A ping, answered by the service without a worker: ``{"pong": True, "workers":
        N, "free_workers": K, "queued": Q, ...}``."""
        return self.request({"op": "ping"}).raise_for_error().header
