#!/usr/bin/env python3
"""Soak: many mixed requests against one local `shadepipe serve` on loopback TCP.

    /usr/bin/python3 bench/soak.py                       # the long run: 100,000 requests
    /usr/bin/python3 bench/soak.py --requests 2500 --json out.json   # what CI runs

The mix (seeded, so a given --seed and --requests send exactly the same requests): valid
small renders (phong, gouraud, flat; several meshes, sizes, MSAA, binary and base64),
compare ops, info ops, malformed headers (not JSON, not an object, not UTF-8, over
--max-header-bytes), invalid fields, values past limits (size, MSAA, lights, triangles,
JSON depth, blobs past --max-request-bytes), shaders that fail to compile, broken glTF
blobs, student shaders with an endless loop (past --timeout-ms), and short-lived
connections whose last message is cut short. Several persistent connections pipeline up
to --window requests each. The soak itself kills a random worker (SIGKILL or SIGSEGV) now
and then: the portable way to crash one.

Every reply is checked against what its request must get (an exact error code per kind;
a render gets its image, or `worker_crashed` when a kill hit it), every PNG is decoded
(chunk CRCs, zlib stream, size). Every --sample-every replies it reads the RSS of the
supervisor and of each worker from /proc; every --checkpoint-every requests it stops
sending, waits for every reply, waits (on info replies) until all workers are idle, and
counts the supervisor's fds, threads and children.

It reports, as a table and as JSON (--json PATH, or - for stdout), and exits 1 when a
property fails:
  - answered == sent, and no reply with a code its request cannot get;
  - no torn frame, no PNG that does not decode to the size asked for;
  - worker_crashed <= the kills delivered;
  - the supervisor's fd, thread and child counts the same at every checkpoint;
  - RSS slopes (least squares, after warm-up) under --max-slope-kib per 10,000 requests:
    the supervisor's against requests answered (after the first tenth), each worker's
    against the requests it served, from its 5,000th on (--worker-warmup: a lone worker's
    RSS settles by then, with every shader variant and mesh of the mix compiled). The worker
    fit is within each worker life (each its own intercept), since kills and timeouts cut
    lives short; one life must run 10,000 requests past the warm-up, which is why the soak
    kills the younger worker and turns recycling off (--max-requests 0). Checked when
    --requests is at least --rss-min-requests (default 20,000): a short run measures only
    warm-up. A check that could not be measured (a short run; no worker life long enough,
    since endless-loop timeouts also end lives) is printed as SKIP with the reason and does
    not fail the run.

Standard library only. It drives the service the way any client could; it never sleeps to
wait for the service (it waits on replies, or on select() with a stall bound).
"""

from __future__ import annotations

import argparse
import base64
import json
import os
import random
import resource
import selectors
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
import zlib
from collections import Counter, defaultdict, deque
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ANY_ID = object()  # the reply's id is not checked (the header may not parse far enough)


# ---------------------------------------------------------------------------- PNG checks


class BadPng(Exception):
    pass


def verify_png(data: bytes, width: int | None = None, height: int | None = None):
    """Decodes a PNG far enough to prove it whole: signature, every chunk's CRC, IHDR, the
    zlib stream of the IDATs, the filtered scanline bytes it inflates to, IEND last.
    Returns (width, height); raises BadPng."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise BadPng("no PNG signature")
    pos, ihdr, idat, ended = 8, None, [], False
    while pos < len(data):
        if pos + 12 > len(data):
            raise BadPng(f"chunk header cut at byte {pos}")
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if len(body) != length or pos + 12 + length > len(data):
            raise BadPng(f"chunk {kind!r} cut short")
        (crc,) = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])
        if crc != zlib.crc32(data[pos + 4:pos + 8 + length]):
            raise BadPng(f"bad CRC in chunk {kind!r}")
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            ended = True
            pos += 12 + length
            break
        pos += 12 + length
    if not ihdr or not ended or pos != len(data):
        raise BadPng("no IHDR, no IEND, or bytes after IEND")
    w, h, depth, colour = ihdr[:4]
    channels = {0: 1, 2: 3, 4: 2, 6: 4}.get(colour)
    if depth != 8 or channels is None:
        raise BadPng(f"unexpected depth {depth} / colour type {colour}")
    try:
        raw = zlib.decompress(b"".join(idat))
    except zlib.error as e:
        raise BadPng(f"IDAT does not inflate: {e}") from e
    if len(raw) != h * (1 + w * channels):
        raise BadPng(f"IDAT inflates to {len(raw)} bytes, not {h * (1 + w * channels)}")
    if (width is not None and w != width) or (height is not None and h != height):
        raise BadPng(f"PNG is {w}x{h}, the request asked for {width}x{height}")
    return w, h


def reply_images(header: dict, blobs: list[bytes]) -> dict[str, bytes]:
    """The images of a reply by name, from its blobs or from base64 in the header."""
    if header.get("blobs"):
        return {b["name"]: data for b, data in zip(header["blobs"], blobs)}
    return {name: base64.b64decode(header[name]["base64"])
            for name in ("image", "heatmap", "reference") if name in header}


# ---------------------------------------------------------------------------- /proc


def proc_status(pid: int) -> dict[str, str]:
    out = {}
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                k, _, v = line.partition(":")
                out[k] = v.strip()
    except (FileNotFoundError, ProcessLookupError):
        pass
    return out


def rss_kib(pid: int) -> int | None:
    v = proc_status(pid).get("VmRSS")
    return int(v.split()[0]) if v else None


def children_of(pid: int) -> list[int]:
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            return [int(x) for x in f.read().split()]
    except FileNotFoundError:  # no CONFIG_PROC_CHILDREN: scan every process's parent
        kids = []
        for d in os.listdir("/proc"):
            if d.isdigit():
                try:
                    with open(f"/proc/{d}/stat") as f:
                        stat = f.read()
                    if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                        kids.append(int(d))
                except (FileNotFoundError, ProcessLookupError, IndexError, ValueError):
                    pass
        return kids


def fd_count(pid: int) -> int:
    return len(os.listdir(f"/proc/{pid}/fd"))


def slope(points):
    """Least-squares slope of [(x, y)], or None with fewer than 3 points or no spread."""
    if len(points) < 3:
        return None
    n = len(points)
    mx = sum(x for x, _ in points) / n
    my = sum(y for _, y in points) / n
    sxx = sum((x - mx) ** 2 for x, _ in points)
    if sxx == 0:
        return None
    return sum((x - mx) * (y - my) for x, y in points) / sxx


def within_slope(groups: dict):
    """Pooled within-group least-squares slope (each group its own intercept)."""
    sxy = sxx = 0.0
    used = 0
    for pts in groups.values():
        if len(pts) < 2:
            continue
        mx = sum(x for x, _ in pts) / len(pts)
        my = sum(y for _, y in pts) / len(pts)
        sxx += sum((x - mx) ** 2 for x, _ in pts)
        sxy += sum((x - mx) * (y - my) for x, y in pts)
        used += 1
    return (sxy / sxx if sxx else None), used


# ---------------------------------------------------------------------------- the mix


def jittered_gap(rng: random.Random, every: float):
    """A gap of `every` on average, anywhere from half to one and a half times it: faults
    at unpredictable points, but as many per run as asked for."""
    return int(rng.uniform(0.5, 1.5) * every) + 1 if every > 0 else None


def compact(obj) -> bytes:
    return json.dumps(obj, separators=(",", ":")).encode()


def load_shaders(student: str) -> dict:
    d = ROOT / "examples" / "grading" / "submissions" / student
    return {"vertex": (d / "phong.vert").read_text(), "fragment": (d / "phong.frag").read_text()}


MESHES = [
    {"primitive": "sphere", "slices": 16, "stacks": 8},
    {"primitive": "sphere", "slices": 32, "stacks": 16},
    {"primitive": "sphere", "exact": True},
    {"primitive": "cube", "size": 1.2},
    {"primitive": "torus", "major_radius": 0.7, "minor_radius": 0.25, "slices": 24, "stacks": 12},
    {"primitive": "plane", "size": 2, "subdivisions": 4},
]
SIZES = [16, 32, 48, 64, 96]
SHADINGS = ["phong", "gouraud", "flat"]

# Kind of request -> (weight in the mix, the error codes its reply may carry; None = ok).
RENDERED = {None, "worker_crashed"}  # a kill may land on whatever a worker is rendering
KINDS = {
    "render": (520, RENDERED),
    "compare": (40, RENDERED),
    "info": (20, {None}),
    "malformed_json": (60, {"invalid_json"}),
    "not_utf8": (15, {"invalid_utf8"}),
    "header_too_large": (5, {"header_too_large"}),
    "invalid_field": (120, {"invalid_request"}),
    "over_limit": (80, {"limit_exceeded"}),
    "blob_over_limit": (1, {"limit_exceeded"}),
    "shader_compile": (20, {"shader_compile", "worker_crashed"}),
    "broken_gltf": (20, {"invalid_gltf"}),
    "hang": (0, {"timeout", "worker_crashed"}),  # placed by --hang-every, not by weight
}
CHURN_CODES = [RENDERED, {"truncated"}]


class Mix:
    """Builds the seeded sequence of requests: (kind, bytes, expected id, check)."""

    def __init__(self, rng: random.Random, args):
        self.rng = rng
        self.args = args
        self.kinds = [k for k, (w, _) in KINDS.items() if w > 0]
        self.weights = [KINDS[k][0] for k in self.kinds]
        self.compile_error = load_shaders("compile_error")
        self.endless = load_shaders("endless_loop")
        self.next_hang = self._gap(args.hang_every)

    def _gap(self, every):
        return jittered_gap(self.rng, every)

    def next(self, n: int):
        """The n-th request: (kind, wire bytes, expected id or ANY_ID, expectation)."""
        if self.next_hang is not None:
            self.next_hang -= 1
            if self.next_hang <= 0:
                self.next_hang = self._gap(self.args.hang_every)
                return self.hang(n)
        kind = self.rng.choices(self.kinds, self.weights)[0]
        return getattr(self, kind)(n)

    # Each builder returns (kind, bytes, expected_id, extra) where extra describes a success.
    def render(self, n):
        r = self.rng
        w, h = r.choice(SIZES), r.choice(SIZES)
        req = {"id": n, "width": w, "height": h, "shading": r.choice(SHADINGS),
               "msaa": r.choice([1, 1, 2, 4]), "objects": [{"mesh": r.choice(MESHES)}]}
        if r.random() < 0.2:
            req["output"] = {"encoding": "base64"}
        return "render", compact(req) + b"\n", n, {"size": (w, h), "images": ["image"]}

    def compare(self, n):
        heat = self.rng.random() < 0.5
        req = {"id": n, "op": "compare", "width": 32, "height": 32, "shading": "gouraud",
               "reference": {"shading": "phong"}, "heatmap": heat,
               "objects": [{"mesh": MESHES[0]}]}
        return "compare", compact(req) + b"\n", n, {
            "size": (32, 32), "images": ["image", "heatmap"] if heat else ["image"]}

    def info(self, n):
        return "info", compact({"id": n, "op": "info"}) + b"\n", n, {}

    def malformed_json(self, n):
        bad = self.rng.choice([b'{"id": 5, "width": 6', b"not json", b"[1, 2, 3]", b'"a string"',
                               b'{"id": 1,, "width": 2}', b"{'id': 1}", b"nul", b"{]"])
        return "malformed_json", bad + b"\n", None, {}

    def not_utf8(self, n):
        return "not_utf8", b'{"id": 1, "name": "\xff\xfe\xc0\x80"}\n', None, {}

    def header_too_large(self, n):
        pad = b"x" * (self.args.max_header_bytes + 100)
        return "header_too_large", b'{"id": 1, "pad": "' + pad + b'"}\n', None, {}

    def invalid_field(self, n):
        body = self.rng.choice([
            {"shineness": 2},
            {"width": "big"},
            {"materials": {"m": {"shininess": -1}}, "objects": [{"material": "m"}]},
            {"objects": [{"material": "nope"}]},
            {"lights": [{"attenuation": [0, 0, 0]}]},
            {"shading": "toon"},
            {"blobs": "three"},
            {"camera": {"fov_y_deg": [1, 2]}},
        ])
        return "invalid_field", compact(dict(body, id=n)) + b"\n", n, {}

    def over_limit(self, n):
        r = self.rng
        choice = r.randrange(5)
        if choice == 4:  # nesting past --max-json-depth: the id is never reached
            deep = b'{"id": 1, "x": ' + b"[" * 80 + b"]" * 80 + b"}"
            return "over_limit", deep + b"\n", ANY_ID, {}
        body = [{"width": 100000},
                {"msaa": 8},  # a valid sample count past the soak's --max-msaa 4
                {"lights": [{"position": [0, 0, 1, 0]}] * 65},
                {"objects": [{"mesh": {"primitive": "sphere", "slices": 4096, "stacks": 4096}}]},
                ][choice]
        return "over_limit", compact(dict(body, id=n)) + b"\n", n, {}

    def blob_over_limit(self, n):
        size = self.args.max_request_bytes + 1
        return ("blob_over_limit", compact({"id": n, "blobs": [size]}) + b"\n" + bytes(size), n, {})

    def shader_compile(self, n):
        req = {"id": n, "width": 16, "height": 16, "shaders": self.compile_error}
        return "shader_compile", compact(req) + b"\n", n, {}

    def broken_gltf(self, n):
        junk = b"glTF" + bytes(self.rng.randrange(256) for _ in range(28))
        req = {"id": n, "blobs": [len(junk)], "objects": [{"mesh": {"gltf": {"blob": 0}}}]}
        return "broken_gltf", compact(req) + b"\n" + junk, n, {}

    def hang(self, n):
        req = {"id": n, "width": 32, "height": 32, "shaders": self.endless}
        return "hang", compact(req) + b"\n", n, {}


# ---------------------------------------------------------------------------- connections


class TornFrame(Exception):
    """A reply header that does not parse: the stream cannot be read any further."""


class Conn:
    """One TCP connection: bytes to send, replies expected in order, a frame parser."""

    def __init__(self, address, name, churn=False):
        self.sock = socket.create_connection(address)
        self.sock.setblocking(False)
        self.name = name
        self.churn = churn
        self.out = bytearray()
        self.inbuf = bytearray()
        self.expect = deque()  # (kind, id, allowed codes, extra)
        self.eof = False
        self.shut_after_send = False

    def fileno(self):
        return self.sock.fileno()

    def parse(self):
        """Complete replies in the input buffer: [(header, blobs)]."""
        out, pos = [], 0
        buf = self.inbuf
        while True:
            nl = buf.find(b"\n", pos)
            if nl < 0:
                break
            try:
                header = json.loads(bytes(buf[pos:nl]))
                sizes = [b["bytes"] for b in header.get("blobs", [])]
            except (ValueError, TypeError, KeyError, AttributeError) as e:
                raise TornFrame(f"{self.name}: {e}: {bytes(buf[pos:pos + 200])!r}") from e
            end = nl + 1 + sum(sizes)
            if end > len(buf):
                break
            blobs, p = [], nl + 1
            for s in sizes:
                blobs.append(bytes(buf[p:p + s]))
                p += s
            out.append((header, blobs))
            pos = end
        del buf[:pos]
        return out


class Soak:
    def __init__(self, args):
        self.args = args
        self.rng = random.Random(args.seed + 1)  # faults: when and whom to kill
        self.mix = Mix(random.Random(args.seed), args)  # the requests: the same every run
        self.sent = Counter()
        self.codes = defaultdict(Counter)  # kind -> code -> count
        self.answered = 0
        self.sent_total = 0
        self.problems = []  # (what, detail): the first few are kept
        self.problem_count = Counter()
        self.kills = Counter()
        self.worker_age = Counter()  # worker pid -> successful requests it served
        self.sup_rss = []            # (answered, KiB)
        self.worker_rss = defaultdict(list)  # pid -> [(age, KiB)]
        self.checkpoints = []
        self.stopped_early = None
        self.last_kill = None  # (answered, signal, pid) of the latest kill
        self.log = []

    # ---- service ----
    def start(self):
        a = self.args
        # Recycling off (--max-requests 0; serve_arg may set it again, the last one wins): a
        # worker recycled every 10,000 requests leaves no window to measure its RSS over.
        # tests/protocol/test_faults.py covers recycling.
        cmd = [a.bin, "serve", "--listen", "tcp:127.0.0.1:0", "--workers", str(a.workers),
               "--max-requests", "0",
               "--timeout-ms", str(a.timeout_ms), "--max-header-bytes", str(a.max_header_bytes),
               "--max-request-bytes", str(a.max_request_bytes), "--max-msaa", "4", *a.serve_arg]

        def no_core():  # SIGSEGV sent to a worker must not write a core file
            resource.setrlimit(resource.RLIMIT_CORE, (0, 0))

        self.proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE, preexec_fn=no_core)
        early = []
        while True:  # the address comes first; anything before it is kept for the report
            line = self.proc.stderr.readline().decode()
            if not line or "listening on tcp:" in line:
                break
            early.append(line)
        if "listening on tcp:" not in line:
            raise SystemExit("soak: serve did not start: " + "".join(early))
        host, port = line.split("listening on tcp:", 1)[1].strip().rsplit(":", 1)
        self.address = (host.strip("[]"), int(port))
        self.log_thread = threading.Thread(target=self._drain, daemon=True)
        self.log_thread.start()
        self.pid = self.proc.pid

    def _drain(self):
        """The service's log (worker starts, kills, timeouts: a few lines per fault), with
        the replies answered so far, to place a problem among the faults around it."""
        for raw in self.proc.stderr:
            if len(self.log) < 20000:
                self.log.append(f"[{self.answered}] {raw.decode(errors='replace').rstrip()}")

    # ---- bookkeeping ----
    def problem(self, what, detail):
        self.problem_count[what] += 1
        if self.problem_count[what] <= 5:
            self.problems.append({"what": what, "detail": str(detail)[:400],
                                  "answered": self.answered, "last_kill": self.last_kill,
                                  "log_before": self.log[-6:]})

    def check_reply(self, conn, header, blobs):
        if not conn.expect:
            self.problem("unexpected_reply", header)
            return
        kind, want_id, allowed, extra = conn.expect.popleft()
        self.answered += 1
        code = None if header.get("ok") else (header.get("error") or {}).get("code")
        self.codes[kind][code or "ok"] += 1
        if code not in allowed:
            self.problem("wrong_code", {"kind": kind, "allowed": sorted(map(str, allowed)),
                                        "got": header})
        if want_id is not ANY_ID and header.get("id") != want_id:
            self.problem("wrong_id", {"kind": kind, "want": want_id, "got": header.get("id")})
        if code is not None:
            if blobs:
                self.problem("error_with_blobs", header)
            return
        if kind == "info":
            if header.get("pid") != self.pid:
                self.problem("info_pid", header)
            return
        pid = (header.get("stats") or {}).get("worker_pid")
        if pid:
            self.worker_age[pid] += 1
        try:
            images = reply_images(header, blobs)
        except (KeyError, ValueError) as e:
            self.problem("torn_frame", f"{e}: {header}")
            return
        if sorted(images) != sorted(extra.get("images", [])):
            self.problem("wrong_images", {"want": extra.get("images"), "got": sorted(images)})
        for name, data in images.items():
            try:
                size = extra.get("size") if name != "heatmap" else None
                verify_png(data, *(size or (None, None)))
            except BadPng as e:
                self.problem("bad_png", f"{kind} {name}: {e}")
        if kind == "compare" and header.get("verdict") not in ("pass", "warn", "fail"):
            self.problem("compare_verdict", header)

    def sample_rss(self):
        s = rss_kib(self.pid)
        if s is not None:
            self.sup_rss.append((self.answered, s))
        for pid in children_of(self.pid):
            r = rss_kib(pid)
            age = self.worker_age[pid]
            # One sample per age: a worker whose count stands still is stuck in a request
            # (an endless loop compiling and running until the deadline kills it); what it
            # maps then is that request's, not growth.
            if r is not None and (not self.worker_rss[pid] or self.worker_rss[pid][-1][0] != age):
                self.worker_rss[pid].append((age, r))

    # ---- the fault the soak injects ----
    def maybe_kill(self):
        if self.next_kill is None or self.answered < self.next_kill:
            return
        self.next_kill = self.answered + jittered_gap(self.rng, self.args.kill_every)
        pids = children_of(self.pid)
        if not pids:
            return
        sig = [signal.SIGKILL, signal.SIGSEGV][sum(self.kills.values()) % 2]  # both, in turn
        # The youngest worker: the oldest then lives long enough to measure its RSS over
        # tens of thousands of requests (the endless loops still end it now and then).
        victim = min(pids, key=lambda pid: (self.worker_age[pid], self.rng.random()))
        try:
            os.kill(victim, sig)
            self.kills[signal.Signals(sig).name] += 1
            self.last_kill = (self.answered, signal.Signals(sig).name, victim)
        except ProcessLookupError:
            pass

    # ---- checkpoints: quiet, then count ----
    def checkpoint(self):
        """All replies are in. Waits, on info replies, until every worker is up and idle
        and no exited worker is left unreaped, then counts the supervisor's resources."""
        c = self.control
        for attempt in range(2000):
            info = self.call(c, "info", {"op": "info"})
            workers = info.get("workers", [])
            kids = children_of(self.pid)
            if (len(workers) == self.args.workers and all(w["state"] == "idle" for w in workers)
                    and sorted(kids) == sorted(w["pid"] for w in workers)):
                break
            # Not settled: a worker is starting, or a stopped one is not yet reaped. A render
            # on the control connection is served once a worker is up: wait on that.
            self.call(c, "render", {"width": 64, "height": 64, "msaa": 4})
        else:
            self.problem("checkpoint_unsettled", info)
        st = proc_status(self.pid)
        point = {"answered": self.answered, "fds": fd_count(self.pid),
                 "threads": int(st.get("Threads", "0")), "children": len(children_of(self.pid)),
                 "rss_kib": rss_kib(self.pid),
                 "worker_rss_kib": {str(w["pid"]): rss_kib(w["pid"]) for w in workers},
                 "settle_round_trips": attempt + 1}
        self.checkpoints.append(point)
        return point

    def call(self, conn, kind, body):
        """One request on a connection with nothing else in flight, and its reply."""
        n = self.sent_total
        body = dict(body, id=n)
        extra = {"size": (body.get("width", 64), body.get("height", 32)), "images": ["image"]}
        conn.expect.append((kind, n, {None} if kind == "info" else RENDERED, extra))
        self.sent[kind] += 1
        self.sent_total += 1
        conn.sock.setblocking(True)
        conn.sock.sendall(compact(body) + b"\n")
        while True:
            got = conn.parse()
            if got:
                (header, blobs), = got
                self.check_reply(conn, header, blobs)
                conn.sock.setblocking(False)
                return header
            chunk = conn.sock.recv(1 << 16)
            if not chunk:
                raise SystemExit("soak: the service closed the control connection")
            conn.inbuf += chunk

    # ---- the run ----
    def run(self):
        a = self.args
        self.start()
        sel = selectors.DefaultSelector()
        conns = [Conn(self.address, f"c{i}") for i in range(a.connections)]
        self.control = Conn(self.address, "control")
        for c in conns:
            sel.register(c.sock, selectors.EVENT_READ, c)
        self.next_kill = jittered_gap(self.rng, a.kill_every)
        churn_gap = a.churn_every
        next_sample = a.sample_every
        next_checkpoint = min(a.checkpoint_every, a.requests)
        generated = 0
        t0 = time.monotonic()
        self.checkpoint()  # before the first request: the baseline
        while True:
            quiet_wanted = generated >= next_checkpoint
            if not quiet_wanted and time.monotonic() - t0 > a.time_limit:
                self.stopped_early = f"time limit of {a.time_limit} s reached"
                next_checkpoint = generated
                quiet_wanted = True
            # Fill the pipelines, unless a checkpoint (or the end) is due.
            if not quiet_wanted:
                for c in conns:
                    if c.churn:
                        continue
                    while len(c.expect) < a.window and generated < next_checkpoint:
                        kind, data, want_id, extra = self.mix.next(self.sent_total)
                        c.out += data
                        c.expect.append((kind, want_id, KINDS[kind][1], extra))
                        self.sent[kind] += 1
                        self.sent_total += 1
                        generated += 1
                        churn_gap -= 1
                        if churn_gap <= 0 and a.churn_every > 0:
                            churn_gap = a.churn_every
                            conns.append(self.open_churn(sel))
            pending = sum(len(c.expect) for c in conns)
            if quiet_wanted and pending == 0:
                self.checkpoint()
                if generated >= a.requests or self.stopped_early:
                    break
                next_checkpoint = min(next_checkpoint + a.checkpoint_every, a.requests)
                continue
            for c in conns:
                events = selectors.EVENT_READ | (selectors.EVENT_WRITE if c.out else 0)
                if sel.get_key(c.sock).events != events:
                    sel.modify(c.sock, events, c)
            ready = sel.select(timeout=a.stall_seconds)
            fatal = False
            if not ready:
                self.stopped_early = f"stalled: no reply for {a.stall_seconds} s"
                self.problem("stall", {c.name: len(c.expect) for c in conns if c.expect})
                break
            for key, ev in ready:
                c = key.data
                if ev & selectors.EVENT_WRITE and c.out:
                    try:
                        n = c.sock.send(c.out)
                        del c.out[:n]
                    except BlockingIOError:
                        pass
                    if not c.out and c.shut_after_send:
                        c.sock.shutdown(socket.SHUT_WR)
                        c.shut_after_send = False
                if ev & selectors.EVENT_READ:
                    try:
                        chunk = c.sock.recv(1 << 18)
                    except (BlockingIOError, InterruptedError):
                        chunk = None
                    except OSError as e:  # reset by the service: a failure, see below
                        self.problem("connection_error", f"{c.name}: {e}")
                        chunk = b""
                    if chunk == b"":
                        c.eof = True
                    elif chunk:
                        c.inbuf += chunk
                        try:
                            replies = c.parse()
                        except TornFrame as e:
                            self.problem("torn_frame", e)
                            self.stopped_early = "a torn frame"
                            fatal = True
                            break
                        for header, blobs in replies:
                            self.check_reply(c, header, blobs)
                    if c.eof:
                        if c.expect or c.inbuf:
                            self.problem("connection_closed_early",
                                         {"conn": c.name, "unanswered": len(c.expect)})
                        sel.unregister(c.sock)
                        c.sock.close()
                        conns.remove(c)
                        if not c.churn:
                            self.stopped_early = "a persistent connection was closed"
                            fatal = True
            if fatal:
                break
            if self.answered >= next_sample:
                next_sample += a.sample_every
                self.sample_rss()
            if not quiet_wanted:
                self.maybe_kill()
        self.duration = time.monotonic() - t0
        for c in conns:
            c.sock.close()
        self.control.sock.close()
        self.proc.send_signal(signal.SIGTERM)
        try:
            self.exit_status = self.proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.exit_status = "did not exit within 60 s of SIGTERM"
        self.log_thread.join(timeout=10)

    def open_churn(self, sel):
        """A short-lived connection: one render, then a header cut short and the write side
        shut: the service answers `truncated` and closes, the fd must go."""
        c = Conn(self.address, f"churn{self.sent_total}", churn=True)
        n = self.sent_total
        c.out += compact({"id": n, "width": 16, "height": 16}) + b"\n"
        c.out += b'{"id": "cut", "width": 8'
        c.shut_after_send = True
        c.expect.append(("churn", n, CHURN_CODES[0], {"size": (16, 16), "images": ["image"]}))
        c.expect.append(("churn_truncated", ANY_ID, CHURN_CODES[1], {}))
        self.sent["churn"] += 1
        self.sent["churn_truncated"] += 1
        self.sent_total += 2
        sel.register(c.sock, selectors.EVENT_READ | selectors.EVENT_WRITE, c)
        return c

    # ---- the report ----
    def report(self):
        a = self.args
        errors = Counter()
        for kind, codes in self.codes.items():
            for code, n in codes.items():
                if code != "ok":
                    errors[code] += n
        warm_sup = max(a.requests // 10, 2000)
        sup_points = [(x, y) for x, y in self.sup_rss if x >= warm_sup]
        sup_slope = slope(sup_points)
        # Each life's samples from its warm-up on, but not those at its last count: a life
        # that ends in an endless loop maps that shader's compile and run there.
        worker_groups = {pid: [(x, y) for x, y in pts if a.worker_warmup <= x < pts[-1][0]]
                         for pid, pts in self.worker_rss.items() if pts}
        worker_slope, lives_used = within_slope(worker_groups)
        window = max((pts[-1][0] - pts[0][0] for pts in worker_groups.values() if pts), default=0)
        per10k = lambda s: None if s is None else round(s * 10000, 1)  # noqa: E731
        constant = {k: sorted({p[k] for p in self.checkpoints})
                    for k in ("fds", "threads", "children")}
        rss_checked = a.requests >= a.rss_min_requests
        checks = {}

        def check(name, ok, detail, measured=True):
            """A property; one that could not be measured in this run passes as SKIP."""
            checks[name] = {"ok": bool(ok) or not measured, "measured": bool(measured),
                            "detail": detail}

        check("answered_equals_sent", self.answered == self.sent_total and not self.stopped_early,
              f"{self.answered} of {self.sent_total}" +
              (f" ({self.stopped_early})" if self.stopped_early else ""))
        check("every_reply_as_expected", not self.problem_count,
              dict(self.problem_count) or "no wrong code, id, image or frame")
        crashed = errors.get("worker_crashed", 0)
        check("crashes_only_from_kills", crashed <= sum(self.kills.values()),
              f"{crashed} worker_crashed replies, {sum(self.kills.values())} kills")
        for k, v in constant.items():
            check(f"constant_{k}", len(v) == 1, f"{k} at the checkpoints: {v}")
        limit = a.max_slope_kib
        check("supervisor_rss_slope", sup_slope is not None and sup_slope * 10000 < limit,
              f"{per10k(sup_slope)} KiB per 10k requests (limit {limit})" +
              ("" if rss_checked else "; not checked: run shorter than --rss-min-requests"),
              measured=rss_checked)
        # Kills and endless-loop timeouts end worker lives at random; when none ran 10,000
        # requests past its warm-up, the slope of this run says nothing either way.
        long_enough = window >= 10000
        check("worker_rss_slope", worker_slope is not None and worker_slope * 10000 < limit,
              f"{per10k(worker_slope)} KiB per 10k requests served, over {lives_used} worker "
              f"lives, the longest {window} requests past warm-up (at least 10,000 needed; "
              f"limit {limit})" +
              ("" if rss_checked else "; not checked: run shorter than --rss-min-requests") +
              ("" if long_enough or not rss_checked else
               "; not measured: no worker life was that long (rerun with another --seed)"),
              measured=rss_checked and long_enough)
        check("clean_exit", self.exit_status == 0, f"exit status {self.exit_status} after SIGTERM")
        return {
            "ok": all(c["ok"] for c in checks.values()),
            "requests": a.requests, "seed": a.seed, "workers": a.workers,
            "connections": a.connections, "window": a.window, "timeout_ms": a.timeout_ms,
            "sent": self.sent_total, "answered": self.answered,
            "duration_s": round(self.duration, 1),
            "requests_per_s": round(self.answered / self.duration, 1) if self.duration else None,
            "sent_by_kind": dict(self.sent),
            "replies_by_kind": {k: dict(v) for k, v in self.codes.items()},
            "errors_by_code": dict(errors),
            "kills": dict(self.kills),
            "worker_lives": len(self.worker_rss),
            "supervisor_rss_kib": {"first": self.sup_rss[0][1] if self.sup_rss else None,
                                   "last": self.sup_rss[-1][1] if self.sup_rss else None,
                                   "slope_per_10k": per10k(sup_slope),
                                   "warmup_requests": warm_sup},
            "worker_rss_kib": {"slope_per_10k_served": per10k(worker_slope),
                               "lives_fitted": lives_used, "warmup_requests": a.worker_warmup,
                               "longest_window": window,
                               "max": max((y for p in self.worker_rss.values() for _, y in p),
                                          default=None)},
            "checkpoints": self.checkpoints,
            "constant": constant,
            "checks": checks,
            "problems": self.problems,
            "worker_rss_series": {str(pid): pts[::max(1, len(pts) // 40)]
                                  for pid, pts in self.worker_rss.items() if len(pts) >= 4},
            "service_log_tail": self.log[-40:],
        }


def print_table(r):
    out = sys.stderr
    print(f"\nshadepipe soak: {r['answered']} answered of {r['sent']} sent in {r['duration_s']} s "
          f"({r['requests_per_s']}/s), {r['workers']} workers, {r['connections']} connections "
          f"x {r['window']} pipelined, seed {r['seed']}", file=out)
    print(f"\n{'kind':<18} {'sent':>8}  replies", file=out)
    for kind, n in sorted(r["sent_by_kind"].items(), key=lambda kv: -kv[1]):
        codes = ", ".join(f"{c} {m}" for c, m in sorted(r["replies_by_kind"].get(kind, {}).items()))
        print(f"{kind:<18} {n:>8}  {codes}", file=out)
    print(f"\nerrors by code: {r['errors_by_code']}", file=out)
    print(f"kills delivered: {r['kills']}; worker lives seen: {r['worker_lives']}", file=out)
    s, w = r["supervisor_rss_kib"], r["worker_rss_kib"]
    print(f"supervisor RSS: {s['first']} -> {s['last']} KiB, slope {s['slope_per_10k']} KiB/10k "
          f"(after {s['warmup_requests']})", file=out)
    print(f"worker RSS: max {w['max']} KiB, slope {w['slope_per_10k_served']} KiB/10k served "
          f"({w['lives_fitted']} lives, after {w['warmup_requests']} each)", file=out)
    print(f"{'checkpoint':>10} {'answered':>9} {'fds':>4} {'threads':>7} {'children':>8} "
          f"{'rss KiB':>8}", file=out)
    for i, p in enumerate(r["checkpoints"]):
        print(f"{i:>10} {p['answered']:>9} {p['fds']:>4} {p['threads']:>7} {p['children']:>8} "
              f"{p['rss_kib']:>8}", file=out)
    print("", file=out)
    for name, c in r["checks"].items():
        verdict = "SKIP" if not c.get("measured", True) else "PASS" if c["ok"] else "FAIL"
        print(f"  {verdict}  {name}: {c['detail']}", file=out)
    for p in r["problems"][:10]:
        print(f"  problem: {p['what']}: {p['detail']}", file=out)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    default_bin = os.environ.get("SHADEPIPE_BIN", str(ROOT / "build" / "server" / "shadepipe"))
    p.add_argument("--bin", default=default_bin, help="the shadepipe executable")
    p.add_argument("--requests", type=int, default=100000)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--connections", type=int, default=4)
    p.add_argument("--window", type=int, default=32, help="requests in flight per connection")
    p.add_argument("--timeout-ms", type=int, default=2000, help="the service's --timeout-ms")
    p.add_argument("--max-header-bytes", type=int, default=65536)
    p.add_argument("--max-request-bytes", type=int, default=1 << 20)
    p.add_argument("--hang-every", type=float, default=20000,
                   help="mean requests between endless-loop shaders (0: none)")
    p.add_argument("--kill-every", type=float, default=8000,
                   help="mean replies between worker kills (0: none)")
    p.add_argument("--churn-every", type=int, default=500,
                   help="requests between short-lived connections (0: none)")
    p.add_argument("--sample-every", type=int, default=250, help="replies between RSS samples")
    p.add_argument("--checkpoint-every", type=int, default=10000)
    p.add_argument("--worker-warmup", type=int, default=5000,
                   help="requests a worker serves before its RSS counts (a lone worker's RSS "
                        "settles by then on llvmpipe, with every shader variant and mesh of "
                        "the mix compiled and cached)")
    p.add_argument("--max-slope-kib", type=float, default=1024,
                   help="the RSS slope limit, KiB per 10,000 requests")
    p.add_argument("--rss-min-requests", type=int, default=20000,
                   help="check the RSS slopes only in runs of at least this many requests")
    p.add_argument("--time-limit", type=float, default=3600, help="seconds; past it, fail")
    p.add_argument("--stall-seconds", type=float, default=30,
                   help="fail when no reply comes for this long")
    p.add_argument("--json", help="write the report as JSON to this file (- for stdout)")
    p.add_argument("serve_arg", nargs="*", help="more arguments for shadepipe serve (after --)")
    args = p.parse_args(argv)
    soak = Soak(args)
    try:
        soak.run()
    finally:
        if getattr(soak, "proc", None) and soak.proc.poll() is None:
            soak.proc.kill()
    report = soak.report()
    print_table(report)
    if args.json == "-":
        json.dump(report, sys.stdout, indent=1)
        print()
    elif args.json:
        Path(args.json).write_text(json.dumps(report, indent=1) + "\n")
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
