#!/usr/bin/env python3
"""shadepipe against the floor, through its real pipe (the performance issue).

Drives `shadepipe serve` with the canonical scenes S1 and S2 and reports warm latency
(median, p95), throughput with one client and with two, the cold process time of
`shadepipe render` (with an empty and a warm --shader-cache, and without one), peak RSS of
the worker and the supervisor, bytes per image and the per-phase split from the replies'
stats, next to the floor program (bench/floor_egl.cpp) measured in the same run, as ratios
against the targets. moderngl + Pillow runs as a peer when Debian's python3-moderngl is
installed; VTK when python3-vtk9 is (skipped with a message otherwise). Then the scaling
tables: time against triangles, pixels and lights, with a plot.

On a machine that other work also loads, absolute times drift during a run, so the floor
and shadepipe are measured in interleaved rounds and every ratio compares figures taken
side by side. Nothing here is a test: it prints and writes Markdown and JSON, it asserts
nothing.

Two narrower modes print one table and write nothing: --pipeline-against BIN (S1 pipelined
through one worker, --bin against another build, in interleaved rounds: the encode
overlapped with the next draw) and --split (S1's phases one request at a time, the default
service and --inline-lighting always, against the floor).
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import platform
import re
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
# Requests a default service gets before it counts as warm: `--inline-lighting auto` compiles
# S1's lighting in at its 8th request (2^21 of work with the same values, README), and warm
# means every compile it will make is behind it, as the floor's is before its frames.
WARM = 8


def median(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else float("nan")


def p95(xs):
    if not xs:
        return float("nan")
    s = sorted(xs)
    return s[min(len(s) - 1, int(round(0.95 * (len(s) - 1))))]


def log(*a):
    print(*a, file=sys.stderr, flush=True)


def frame(header: dict) -> bytes:
    return json.dumps(header, separators=(",", ":")).encode() + b"\n"


class Stream:
    """One framed stream (the pipes of a child, or a socket)."""

    def __init__(self, reader, writer):
        self.r, self.w = reader, writer

    def send(self, header: dict):
        self.w.write(frame(header))
        self.w.flush()

    def recv(self):
        line = self.r.readline()
        if not line:
            raise EOFError("the service closed the stream")
        header = json.loads(line)
        blobs = [self.r.read(b["bytes"]) for b in header.get("blobs", [])]
        return header, blobs


class Service:
    """A `shadepipe serve` child on stdin/stdout, optionally also on a Unix socket."""

    def __init__(self, binary, workers=1, listen=None, extra=()):
        args = [binary, "serve", "--quiet", "--workers", str(workers), *extra]
        if listen:
            args += ["--listen", listen, "--stdio"]
        self.listen = listen
        self.proc = subprocess.Popen(args, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE if listen else subprocess.DEVNULL)
        if listen:  # "listening on ..." comes before the service accepts: no connect race
            self.proc.stderr.readline()
        self.stream = Stream(self.proc.stdout, self.proc.stdin)

    def request(self, header):
        self.stream.send(header)
        return self.stream.recv()

    def info(self):
        h, _ = self.request({"op": "info", "id": "info"})
        return h

    def worker_pids(self):
        return [w["pid"] for w in self.info().get("workers", []) if "pid" in w]

    def close(self):
        self.proc.stdin.close()
        if self.listen:  # a listening service runs until SIGTERM
            self.proc.terminate()
        self.proc.wait(timeout=120)


def vm_hwm_mib(pid):
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return None


def cpu_seconds(pids):
    """User + system CPU seconds the processes (all their threads) have used so far."""
    tick = os.sysconf("SC_CLK_TCK")
    total = 0.0
    for pid in pids:
        try:  # fields 14 and 15 after the parenthesised command name
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            total += (int(fields[11]) + int(fields[12])) / tick
        except (OSError, IndexError, ValueError):
            pass
    return total


def timed_process(args, env=None):
    """Wall ms from spawn to exit, the child's peak RSS (MiB), its stdout and stderr."""
    t0 = time.perf_counter()
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    out, err = p.stdout.read(), p.stderr.read()
    _, status, usage = os.wait4(p.pid, 0)
    ms = (time.perf_counter() - t0) * 1000
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode != 0:
        raise RuntimeError(f"{args[0]} failed ({p.returncode}): {err.decode(errors='replace')}")
    return ms, usage.ru_maxrss / 1024, out, err


def render_stats(stderr: bytes):
    """The --stats line of `shadepipe render`, as numbers."""
    text = stderr.decode(errors="replace")
    m = re.search(r"compile ([\d.]+) ms.*draw ([\d.]+) ms.*shader cache (\d+) hit / (\d+) miss",
                  text)
    if not m:
        return {}
    return {"compile_ms": float(m[1]), "draw_ms": float(m[2]), "cache_hits": int(m[3]),
            "cache_misses": int(m[4])}


def peer_modules():
    have = {}
    for name, module, package in (("moderngl + Pillow", "moderngl", "python3-moderngl"),
                                  ("VTK offscreen", "vtk", "python3-vtk9")):
        try:
            __import__(module)
            have[name] = None
        except ImportError:
            have[name] = f"skipped: {package} is not installed"
    if have["VTK offscreen"] is None:
        have["VTK offscreen"] = ("skipped: VTK's offscreen rendering on Debian needs Xvfb; "
                                 "no VTK peer is scripted here")
    return have


# ---- the measurements of one scene --------------------------------------------------------

def cold_starts(a, scene, path, rounds, tmp):
    """Interleaved rounds of cold processes: the floor (Mesa's cache warm, as it is after
    any earlier run), the floor with an empty Mesa cache, and `shadepipe render` without a
    shader cache, with an empty one, and with a warm one."""
    warm_dir = tmp / f"cache-warm-{scene}"
    timed_process([a.bin, "render", "--quiet", str(path), "-o", os.devnull,
                   "--shader-cache", str(warm_dir)])  # fills it
    timed_process([a.floor, "--scene", scene, "--frames", "0"])  # warms Mesa's default cache
    rows = {k: [] for k in ("floor", "floor_empty", "render", "render_empty", "render_warm")}
    stats = {"render_empty": [], "render_warm": [], "render": []}
    for r in range(rounds):
        empty_mesa = tmp / f"mesa-empty-{scene}-{r}"
        env = dict(os.environ, MESA_SHADER_CACHE_DIR=str(empty_mesa))
        rows["floor"].append(timed_process([a.floor, "--scene", scene, "--frames", "0"])[0])
        rows["floor_empty"].append(
            timed_process([a.floor, "--scene", scene, "--frames", "0"], env=env)[0])
        for key, extra in (("render", []),
                           ("render_empty", ["--shader-cache", str(tmp / f"cache-{scene}-{r}")]),
                           ("render_warm", ["--shader-cache", str(warm_dir)])):
            ms, _, _, err = timed_process([a.bin, "render", "--quiet", "--stats", str(path),
                                           "-o", os.devnull, *extra])
            rows[key].append(ms)
            stats[key].append(render_stats(err))
    out = {k: median(v) for k, v in rows.items()}
    for key, runs in stats.items():
        out[key + "_compile_ms"] = median([s.get("compile_ms") for s in runs])
        out[key + "_first_draw_ms"] = median([s.get("draw_ms") for s in runs])
        out[key + "_cache_hits"] = sum(s.get("cache_hits", 0) for s in runs)
        out[key + "_cache_misses"] = sum(s.get("cache_misses", 0) for s in runs)
    out["runs"] = rounds
    return out


def floor_warm(a, scene, frames):
    ms, rss, out, _ = timed_process([a.floor, "--scene", scene, "--frames", str(frames)])
    j = json.loads(out)
    j["peak_rss_mib"] = rss
    return j


def peer_warm(scene, frames):
    ms, rss, out, _ = timed_process([sys.executable, str(HERE / "peer_moderngl.py"),
                                     "--scene", scene, "--frames", str(frames)])
    j = json.loads(out)
    j["cold_process_ms"] = ms
    j["peak_rss_mib"] = rss
    return j


def with_floor_shaders(request, scene):
    """The request drawn with the floor's own hard-wired shaders (bench/floor_egl.cpp) as
    custom shaders: what the pipeline costs apart from the built-in lighting code."""
    src = (HERE / "floor_egl.cpp").read_text()

    def literal(name):
        m = re.search(name + r' = R"\((.*?)\)";', src, re.S)
        if not m:
            raise RuntimeError(f"bench/floor_egl.cpp has no {name} raw string")
        return m.group(1)

    vs = (literal("kVertex")
          .replace("layout(location = 0) in vec3 aPos;", "in vec4 aPosition;")
          .replace("uniform mat4 uMV, uP;", "uniform mat4 uModelView, uProjection;")
          .replace("uMV * vec4(aPos, 1.0)", "uModelView * aPosition")
          .replace("mat3(uMV) * aPos", "mat3(uModelView) * aPosition.xyz")
          .replace("uP * e", "uProjection * e"))
    out = dict(request)
    out["shaders"] = {"vertex": vs, "fragment": literal("kFragmentS2" if scene == "s2"
                                                        else "kFragmentS1")}
    out["id"] = f"{scene}-floor-shaders"
    return out


def warm_requests(svc, request, n):
    lat, stats, size = [], [], 0
    for _ in range(n):
        t0 = time.perf_counter()
        h, blobs = svc.request(request)
        lat.append((time.perf_counter() - t0) * 1000)
        if not h.get("ok"):
            raise RuntimeError(f"request failed: {h}")
        stats.append(h.get("stats", {}))
        size = len(blobs[0]) if blobs else 0
    return lat, stats, size


def pipelined(stream, request, n, stats=None):
    """Requests/s of n requests sent back to back on one stream, replies read as they come
    (their stats appended to `stats` when it is a list)."""
    t0 = time.perf_counter()
    sender = threading.Thread(target=lambda: [stream.send(request) for _ in range(n)])
    sender.start()
    for _ in range(n):
        h, _ = stream.recv()
        if not h.get("ok"):
            raise RuntimeError(f"request failed: {h}")
        if stats is not None:
            stats.append(h.get("stats", {}))
    sender.join()
    return n / (time.perf_counter() - t0)


def sequential(stream, request, n):
    """Requests/s of one client that sends a request, waits for its reply, and so on."""
    t0 = time.perf_counter()
    for _ in range(n):
        stream.send(request)
        h, _ = stream.recv()
        if not h.get("ok"):
            raise RuntimeError(f"request failed: {h}")
    return n / (time.perf_counter() - t0)


def clients(binary, request, n, tmp, extra=()):
    """Throughput of one and of two clients against one service with two workers (one per
    core), each client on its own Unix socket: {"one": req/s of a client waiting for each
    reply, "two": two such clients at once, "two_pipelined": two clients sending all n
    requests back to back, and "cores_one" / "cores_two": the CPU cores the service
    (supervisor and workers) and the client kept busy on average during "one" and "two"}.
    Two clients cannot beat one by more than (cores) / cores_one."""
    path = str(tmp / f"bench-{os.getpid()}.sock")
    svc = Service(binary, workers=2, listen=f"unix:{path}", extra=extra)
    socks = []
    try:
        for _ in range(2):
            s = socket.socket(socket.AF_UNIX)
            s.connect(path)
            socks.append(s)
        streams = [Stream(s.makefile("rb"), s.makefile("wb")) for s in socks]
        # Warm both workers: two requests in flight at once land on both.
        for _ in range(2):
            for st in streams:
                st.send(request)
            for st in streams:
                st.recv()

        pids = [svc.proc.pid] + svc.worker_pids()

        def busy(fn):
            """fn's result and the cores the service and this process kept busy meanwhile."""
            c0, w0, t0 = cpu_seconds(pids), time.perf_counter(), os.times()
            result = fn()
            t1 = os.times()
            client = (t1.user - t0.user) + (t1.system - t0.system)
            return result, (cpu_seconds(pids) - c0 + client) / (time.perf_counter() - w0)

        def both(fn):
            rates = [0.0, 0.0]

            def run(i):
                rates[i] = fn(streams[i], request, n)

            t0 = time.perf_counter()
            threads = [threading.Thread(target=run, args=(i,)) for i in range(2)]
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            return 2 * n / (time.perf_counter() - t0)

        one, cores_one = busy(lambda: sequential(streams[0], request, n))
        two, cores_two = busy(lambda: both(sequential))
        return {"one": one, "two": two, "two_pipelined": both(pipelined),
                "cores_one": cores_one, "cores_two": cores_two}
    finally:
        for s in socks:
            s.close()
        svc.close()


PHASES = ["parse_ms", "queue_ms", "scene_ms", "compile_ms", "upload_ms", "draw_ms",
          "readback_ms", "encode_ms", "total_ms"]


def phase_split(stats):
    return {k: median([s.get(k) for s in stats]) for k in PHASES}


def measure_scene(a, scene, tmp, peers):
    path = Path(a.scenes) / f"{scene}.json"
    request = json.loads(path.read_text())
    request["id"] = scene
    s1 = scene == "s1"
    q = a.quick
    rounds = (2 if q else 5) if s1 else (2 if q else 3)
    per_round = (5 if q else 10) if s1 else (2 if q else 3)
    floor_frames = (10 if q else 20) if s1 else (3 if q else 5)

    log(f"{scene}: cold processes ({'3' if q else '7'} interleaved rounds)")
    cold = cold_starts(a, scene, path, 3 if q else 7, tmp)

    log(f"{scene}: warm, floor and service in {rounds} interleaved rounds")
    svc = Service(a.bin)
    floor_runs, peer_runs, lat, stats, size = [], [], [], [], 0
    custom = with_floor_shaders(request, scene)
    custom_lat, custom_stats = [], []
    # The default (--inline-lighting auto, --cull-hidden auto) against the fixed choices,
    # in the same rounds.
    inline = {mode: Service(a.bin, extra=("--inline-lighting", mode))
              for mode in ("always", "never")}
    inline["cull_never"] = Service(a.bin, extra=("--cull-hidden", "never"))
    inline_lat = {mode: [] for mode in inline}
    inline_stats = {mode: [] for mode in inline}
    try:
        warm_requests(svc, request, WARM)
        warm_requests(svc, custom, 2)
        for other in inline.values():
            warm_requests(other, request, WARM)
        for r in range(rounds):
            floor_runs.append(floor_warm(a, scene, floor_frames))
            if peers.get("moderngl + Pillow") is None:
                peer_runs.append(peer_warm(scene, max(2, floor_frames // 2)))
            # A fresh default service each round, warmed as the first was, as the floor is a
            # fresh process each round: one process can draw S1 1.5x slower than another
            # of the same build all its life (seen in issue 17's fifth pass, probably where
            # its buffers fall in the caches), so one service alone is one draw of that luck
            # where the floor's median is over `rounds` of them.
            if r > 0:
                svc.close()
                svc = Service(a.bin)
                warm_requests(svc, request, WARM)
                warm_requests(svc, custom, 2)
            # A block of requests to each diagnostic service, then the default service's
            # requests back to back, as the floor's warm frames are: each then finds its own
            # buffers in the caches, as each of the floor's frames does, and none of its
            # requests comes straight after the floor and peer processes (their exit, the
            # kernel unmapping their memory, loads the other core). Until issue 17's fifth
            # pass the default service's requests were interleaved one by one with the
            # diagnostic services', so that each followed another process's 4-16 MB of
            # framebuffers while the floor's frames followed each other (BENCHMARKS.md).
            diagnostic = (per_round + 1) // 2
            l, s, _ = warm_requests(svc, custom, diagnostic)
            custom_lat += l
            custom_stats += s
            for mode, other in inline.items():
                l, s, _ = warm_requests(other, request, diagnostic)
                inline_lat[mode] += l
                inline_stats[mode] += s
            l, s, size = warm_requests(svc, request, per_round)
            lat += l
            stats += s
        log(f"{scene}: throughput, one client pipelining, one worker")
        one = pipelined(svc.stream, request, (20 if q else 40) if s1 else (3 if q else 6))
        pids = svc.worker_pids()
        worker_rss = max((vm_hwm_mib(p) or 0) for p in pids) if pids else None
        supervisor_rss = vm_hwm_mib(svc.proc.pid)
    finally:
        svc.close()
        for other in inline.values():
            other.close()
    log(f"{scene}: throughput, one and two clients, two workers")
    n_clients = (10 if q else 30) if s1 else (2 if q else 4)
    rates = clients(a.bin, request, n_clients, tmp)
    # The same with llvmpipe's two rasteriser threads in each worker (both cores each), for
    # the trade-off of --render-threads' default (one thread each with 2 workers on 2 cores).
    log(f"{scene}: the same with --render-threads 2")
    rates_wide = clients(a.bin, request, n_clients, tmp, ("--render-threads", "2"))

    def fmed(key):
        return median([f[key] for f in floor_runs])

    # The floor is the faster of its two warm modes, culling on and off (bench/floor_egl.cpp
    # runs both, interleaved): every ratio is against the fastest minimal program.
    cull_ms = fmed("warm_render_readback_cull_ms")
    nocull_ms = fmed("warm_render_readback_nocull_ms")
    out = {
        "floor": {
            "cold_process_ms": cold["floor"],
            "cold_process_empty_mesa_cache_ms": cold["floor_empty"],
            "warm_render_readback_ms": min(cull_ms, nocull_ms),
            "warm_render_readback_cull_ms": cull_ms,
            "warm_render_readback_nocull_ms": nocull_ms,
            "culling": "on" if cull_ms <= nocull_ms else "off",
            "cull_pixels_differing": max(f["cull_pixels_differing"] for f in floor_runs),
            "warm_encode_ms": fmed("warm_encode_ms"),
            "png_bytes": floor_runs[-1]["png_bytes"],
            "peak_rss_mib": max(f["peak_rss_mib"] for f in floor_runs),
        },
        "cold": cold,
        "warm_median_ms": median(lat),
        "warm_p95_ms": p95(lat),
        "requests": len(lat),
        "throughput_pipelined_one_worker": one,
        "throughput_one_client": rates["one"],
        "throughput_two_clients": rates["two"],
        "throughput_two_clients_pipelined": rates["two_pipelined"],
        "cores_busy_one_client": rates["cores_one"],
        "cores_busy_two_clients": rates["cores_two"],
        "render_threads_2": rates_wide,
        "worker_peak_rss_mib": worker_rss,
        "supervisor_peak_rss_mib": supervisor_rss,
        "png_bytes": size,
        "split_ms": phase_split(stats),
        "floor_shaders_warm_median_ms": median(custom_lat),
        "floor_shaders_draw_ms": median([s.get("draw_ms") for s in custom_stats]),
        "inlined_draws_default": median([s.get("inlined_draws", 0) for s in stats]),
        "hidden_triangles_default": median([s.get("hidden_triangles", 0) for s in stats]),
        "triangles": median([s.get("triangles", 0) for s in stats]),
        "inline_lighting": {mode: {"warm_median_ms": median(inline_lat[mode]),
                                   "draw_ms": median([s.get("draw_ms") for s in inline_stats[mode]])}
                            for mode in inline},
    }
    if peer_runs:
        out["moderngl"] = {
            "cold_process_ms": median([p["cold_process_ms"] for p in peer_runs]),
            "warm_render_readback_ms": median([p["warm_render_readback_ms"] for p in peer_runs]),
            "warm_encode_ms": median([p["warm_encode_ms"] for p in peer_runs]),
            "png_bytes": peer_runs[-1]["png_bytes"],
            "peak_rss_mib": max(p["peak_rss_mib"] for p in peer_runs),
        }
    return out


# ---- the encode overlapped with the next draw (issue 17, item 4) ------------------------------

def pipeline_against(a):
    """S1 pipelined through one worker of this build (--bin) and of another (--pipeline-against,
    e.g. one built before the encode stage), in interleaved rounds that alternate which goes
    first: images/s pipelined and one at a time, and the stats' medians. A worker that draws
    one request while it encodes the one before approaches 1 / max(GL thread, encode)
    rather than 1 / (GL thread + encode), the GL thread's part being parse, scene, upload,
    draw and readback."""
    request = json.loads((Path(a.scenes) / "s1.json").read_text())
    request["id"] = "s1"
    builds = {"this build": a.bin, "against": a.pipeline_against}
    services = {name: Service(path, extra=a.serve_arg) for name, path in builds.items()}
    piped = {name: [] for name in builds}
    alone = {name: [] for name in builds}
    stats = {name: [] for name in builds}
    n = 10 if a.quick else 40
    rounds = 2 if a.quick else a.rounds
    try:
        for svc in services.values():
            warm_requests(svc, request, WARM)
        for r in range(rounds):
            order = list(builds) if r % 2 == 0 else list(reversed(builds))
            for name in order:
                piped[name].append(pipelined(services[name].stream, request, n, stats[name]))
            for name in order:
                alone[name].append(sequential(services[name].stream, request, n // 2))
    finally:
        for svc in services.values():
            svc.close()
    gl_keys = ("parse_ms", "scene_ms", "compile_ms", "upload_ms", "draw_ms", "readback_ms")
    lines = [f"S1 pipelined through one worker, {rounds} interleaved rounds of {n} requests, "
             f"serve {' '.join(a.serve_arg) or 'with its defaults'} (load {load1()} at the end)",
             "",
             "| build | pipelined img/s, median (best) | one at a time img/s, median (best) "
             "| draw_ms | readback_ms | GL thread ms | encode_ms | 1/(GL+encode) | 1/max(GL, encode) |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for name, path in builds.items():
        st = stats[name]
        gl = median([sum(x.get(k, 0) for k in gl_keys) for x in st])
        enc = median([x.get("encode_ms") for x in st])
        lines.append(
            f"| {name} ({path}) | {median(piped[name]):.1f} ({max(piped[name]):.1f}) "
            f"| {median(alone[name]):.1f} ({max(alone[name]):.1f}) "
            f"| {median([x.get('draw_ms') for x in st]):.2f} "
            f"| {median([x.get('readback_ms') for x in st]):.2f} | {gl:.2f} | {enc:.2f} "
            f"| {1000 / (gl + enc):.1f} | {1000 / max(gl, enc):.1f} |")
    print("\n".join(lines))


def split_s1(a):
    """Where S1's time goes, one request at a time, against the floor: the default service and
    one with --inline-lighting always, in interleaved rounds with the floor's frames. Each
    reply's stats give the phases; what the client waits beyond the supervisor's total_ms is
    the transport (both pipes, the Python client's framing included)."""
    scene = "s1"
    request = json.loads((Path(a.scenes) / "s1.json").read_text())
    request["id"] = scene
    services = {"default": Service(a.bin),
                "--inline-lighting always": Service(a.bin, extra=("--inline-lighting", "always"))}
    lat = {k: [] for k in services}
    stats = {k: [] for k in services}
    floor_runs = []
    rounds = 2 if a.quick else a.rounds
    try:
        for svc in services.values():
            warm_requests(svc, request, WARM)
        for _ in range(rounds):
            floor_runs.append(floor_warm(a, scene, 20))
            for _ in range(20):
                for name, svc in services.items():
                    l, st, _ = warm_requests(svc, request, 1)
                    lat[name] += l
                    stats[name] += st
    finally:
        for svc in services.values():
            svc.close()
    cull = median([f["warm_render_readback_cull_ms"] for f in floor_runs])
    nocull = median([f["warm_render_readback_nocull_ms"] for f in floor_runs])
    floor = min(cull, nocull)
    lines = [f"S1 one request at a time, {rounds} interleaved rounds (load {load1()} at the end); "
             f"the floor's render + readback {floor:.2f} ms (culling on {cull:.2f}, off "
             f"{nocull:.2f}), its libpng encode {median([f['warm_encode_ms'] for f in floor_runs]):.2f} ms",
             "", "| service | end to end ms | / floor | " +
             " | ".join(PHASES) + " | transport |",
             "| --- | ---: | ---: | " + " | ".join("---:" for _ in PHASES) + " | ---: |"]
    for name in services:
        split = phase_split(stats[name])
        e2e = median(lat[name])
        transport = median([l - st.get("total_ms", 0) for l, st in zip(lat[name], stats[name])])
        lines.append(f"| {name} | {e2e:.2f} | {e2e / floor:.2f} | " +
                     " | ".join(f"{split[k]:.2f}" for k in PHASES) + f" | {transport:.2f} |")
    print("\n".join(lines))


# ---- scaling --------------------------------------------------------------------------------

def scaling(a):
    base = json.loads((Path(a.scenes) / "s1.json").read_text())
    reps = 3 if a.quick else 7

    def tri(req, slices):
        req["objects"][0]["mesh"].update(slices=slices, stacks=slices // 2)
        return req

    def px(req, side):
        req["width"] = req["height"] = side
        return req

    def lights(req, n):
        light = req["lights"][0]
        req["lights"] = []
        for i in range(n):
            l = copy.deepcopy(light)
            l["position"] = [2 * ((i % 4) - 1.5), 2 * ((i // 4) - 1.5), 2, 1]
            l["diffuse"] = l["specular"] = [1 / n] * 3
            req["lights"].append(l)
        return req

    axes = {
        # slices x slices/2 spheres: 2 * slices * (stacks - 1) triangles, 4k to 1M
        "triangles": (tri, [64, 128, 256, 512, 1024] if a.quick else [64, 128, 256, 362, 512,
                                                                        724, 1024]),
        "pixels": (px, [256, 512, 1024, 2048, 4096] if a.quick else [256, 512, 1024, 1448,
                                                                      2048, 2896, 4096]),
        "lights": (lights, [1, 2, 4, 8, 16]),
    }
    svc = Service(a.bin)
    out = {}
    try:
        for axis, (mutate, values) in axes.items():
            reqs = []
            for v in values:
                req = mutate(copy.deepcopy(base), v)
                req["id"] = f"{axis}-{v}"
                reqs.append(req)
            lat = [[] for _ in values]
            stats = [[] for _ in values]
            sizes = [0 for _ in values]
            if axis == "pixels":
                # One size after the other: a new size means a new framebuffer, whose first
                # render pays for fresh memory; that is not what a warm render costs.
                for k, req in enumerate(reqs):
                    warm_requests(svc, req, WARM)
                    lat[k], stats[k], sizes[k] = warm_requests(svc, req, reps)
            else:
                # Interleaved rounds, so that a burst of load from elsewhere is spread over
                # every value rather than skewing one.
                for req in reqs:
                    warm_requests(svc, req, WARM)
                for _ in range(reps):
                    for k, req in enumerate(reqs):
                        l, st, sizes[k] = warm_requests(svc, req, 1)
                        lat[k] += l
                        stats[k] += st
            rows = []
            for k, v in enumerate(values):
                split = phase_split(stats[k])
                rows.append({"value": v, "total_ms": median(lat[k]),
                             "triangles": stats[k][0].get("triangles"),
                             "pixels": reqs[k]["width"] * reqs[k]["height"],
                             "draw_ms": split["draw_ms"], "readback_ms": split["readback_ms"],
                             "encode_ms": split["encode_ms"], "png_bytes": sizes[k]})
                log(f"  scaling {axis}={v}: {median(lat[k]):.1f} ms")
            out[axis] = rows
    finally:
        svc.close()
    return out


# ---- the report -----------------------------------------------------------------------------

def machine(a):
    cpu = "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    svc = Service(a.bin)
    try:
        info = svc.info()
    finally:
        svc.close()
    return {"cores": os.cpu_count(), "cpu": cpu, "kernel": platform.release(),
            "gl_renderer": info.get("gl_renderer"), "gl_version": info.get("gl_version"),
            "backend": info.get("backend")}


def fmt(v, digits=1, unit=""):
    if v is None or v != v:
        return "n/a"
    return f"{v:.{digits}f}{unit}"


def targets(r):
    s1, s2 = r["s1"], r["s2"]
    rows = []

    def add(name, value, limit, better, detail, unit="x"):
        ok = None if value is None or value != value else (value <= limit if better == "<="
                                                           else value >= limit)
        rows.append((name, value, f"{better} {limit}", ok, detail, unit))

    f1 = s1["floor"]["warm_render_readback_ms"]
    add("S1 warm end to end through the pipe / floor render+readback",
        s1["warm_median_ms"] / f1, 1.5, "<=",
        f"{fmt(s1['warm_median_ms'])} / {fmt(f1)} ms")
    for s, name in ((s1, "S1"), (s2, "S2")):
        add(f"{name} PNG bytes, default settings / floor zlib-6", s["png_bytes"] /
            s["floor"]["png_bytes"], 1.5, "<=", f"{s['png_bytes']} / {s['floor']['png_bytes']} B")
    if "moderngl" in s1:
        m = s1["moderngl"]
        mg = m["warm_render_readback_ms"] + m["warm_encode_ms"]
        add("S1 moderngl + Pillow warm / shadepipe warm", mg / s1["warm_median_ms"], 4.0, ">=",
            f"{fmt(mg)} / {fmt(s1['warm_median_ms'])} ms")
    f2 = s2["floor"]["warm_render_readback_ms"]
    add("S2 warm end to end through the pipe / floor render+readback",
        s2["warm_median_ms"] / f2, 1.0, "<=", f"{fmt(s2['warm_median_ms'])} / {fmt(f2)} ms")
    for s, name in ((s1, "S1"), (s2, "S2")):
        c = s["cold"]
        add(f"{name} cold `shadepipe render` (warm --shader-cache) / floor cold process",
            c["render_warm"] / c["floor"], 1.0, "<=",
            f"{fmt(c['render_warm'], 0)} / {fmt(c['floor'], 0)} ms")
    for s, name in ((s1, "S1"), (s2, "S2")):
        add(f"{name} two clients / one client (each waiting for its replies; 2 workers), req/s",
            s["throughput_two_clients"] / s["throughput_one_client"], 1.5, ">=",
            f"{fmt(s['throughput_two_clients'])} / {fmt(s['throughput_one_client'])} req/s")
    add("S1 warm worker peak RSS / floor peak RSS",
        (s1["worker_peak_rss_mib"] or float("nan")) / s1["floor"]["peak_rss_mib"], 1.2, "<=",
        f"{fmt(s1['worker_peak_rss_mib'], 0)} / {fmt(s1['floor']['peak_rss_mib'], 0)} MiB")
    add("supervisor peak RSS (MiB)", s1["supervisor_peak_rss_mib"], 20, "<=", "", " MiB")
    return rows


def report(r):
    m = r["machine"]
    L = [f"- Date: {r['date']}",
         f"- Machine: {m['cores']} cores, {m['cpu']}, kernel {m['kernel']}",
         f"- GL: {m['gl_renderer']}, {m['gl_version']}, backend {m['backend']}",
         f"- Load average (1 min) at start / end: {r['load_start']} / {r['load_end']}",
         f"- Command: `{r['command']}` ({r['elapsed_s']:.0f} s)", ""]
    L += ["The floor (bench/floor_egl.cpp: the light set compiled in as constants) is measured"
          " with back-face culling on and off in the same run; every ratio below is against"
          " the faster of the two, shown in the first rows of the second table.", ""]
    L += ["| target | measured | limit | met |", "| --- | ---: | --- | --- |"]
    for name, value, limit, ok, detail, unit in targets(r):
        mark = "n/a" if ok is None else ("yes" if ok else "**no**")
        shown = f"{fmt(value, 2)}x ({detail})" if unit == "x" else f"{fmt(value, 1)}{unit}"
        L.append(f"| {name} | {shown} | {limit} | {mark} |")

    L += ["", "| | S1 | S2 |", "| --- | ---: | ---: |"]

    def row(label, f):
        L.append(f"| {label} | {f(r['s1'])} | {f(r['s2'])} |")

    row("floor: warm render + readback, the faster of culling on and off (ms)",
        lambda s: f"{fmt(s['floor']['warm_render_readback_ms'], 2)} "
                  f"(culling {s['floor'].get('culling', '?')})")
    row("floor: warm render + readback, culling on / off (ms)",
        lambda s: f"{fmt(s['floor'].get('warm_render_readback_cull_ms'), 2)} / "
                  f"{fmt(s['floor'].get('warm_render_readback_nocull_ms'), 2)} "
                  f"({s['floor'].get('cull_pixels_differing', '?')} pixels differ)")
    row("floor: PNG zlib-6 (ms)", lambda s: fmt(s["floor"]["warm_encode_ms"], 1))
    row("shadepipe serve: warm end to end, median (ms)", lambda s: fmt(s["warm_median_ms"], 2))
    row("shadepipe serve: warm end to end, p95 (ms)", lambda s: fmt(s["warm_p95_ms"], 2))
    if "moderngl" in r["s1"]:
        row("moderngl + Pillow: warm render + readback + PNG zlib-6 (ms)",
            lambda s: fmt(s["moderngl"]["warm_render_readback_ms"] +
                          s["moderngl"]["warm_encode_ms"], 1))
    row("throughput, 1 client waiting for each reply, 2 workers (req/s)",
        lambda s: fmt(s["throughput_one_client"], 1))
    row("throughput, 2 clients waiting for each reply, 2 workers (req/s)",
        lambda s: fmt(s["throughput_two_clients"], 1))
    row("CPU cores busy (service + client): 1 client / 2 clients",
        lambda s: f"{fmt(s.get('cores_busy_one_client', float('nan')), 2)} / "
                  f"{fmt(s.get('cores_busy_two_clients', float('nan')), 2)}")
    row("... so 2 clients / 1 client can be at most (cores / busy with 1 client)",
        lambda s: fmt(r["machine"]["cores"] / s.get("cores_busy_one_client", float("nan")), 2)
        + "x")
    row("--render-threads 2: throughput 1 client / 2 clients (req/s); cores busy with 1",
        lambda s: f"{fmt(s['render_threads_2']['one'], 1)} / "
                  f"{fmt(s['render_threads_2']['two'], 1)}; "
                  f"{fmt(s['render_threads_2']['cores_one'], 2)}"
        if "render_threads_2" in s else "n/a")
    row("throughput, 2 clients pipelining, 2 workers (req/s)",
        lambda s: fmt(s["throughput_two_clients_pipelined"], 1))
    row("throughput, 1 client pipelining, 1 worker (the default) (req/s)",
        lambda s: fmt(s["throughput_pipelined_one_worker"], 1))
    row("floor: cold process, Mesa cache warm (ms)", lambda s: fmt(s["cold"]["floor"], 0))
    row("floor: cold process, Mesa cache empty (ms)", lambda s: fmt(s["cold"]["floor_empty"], 0))
    row("`shadepipe render`: cold, no --shader-cache (ms)", lambda s: fmt(s["cold"]["render"], 0))
    row("`shadepipe render`: cold, empty --shader-cache (ms)",
        lambda s: fmt(s["cold"]["render_empty"], 0))
    row("`shadepipe render`: cold, warm --shader-cache (ms)",
        lambda s: fmt(s["cold"]["render_warm"], 0))
    row("... compile ms, empty / warm cache (shader cache hits)",
        lambda s: f"{fmt(s['cold']['render_empty_compile_ms'])} / "
                  f"{fmt(s['cold']['render_warm_compile_ms'])} "
                  f"({s['cold']['render_warm_cache_hits']}/{s['cold']['runs']})")
    row("... first draw ms, empty / warm cache",
        lambda s: f"{fmt(s['cold']['render_empty_first_draw_ms'])} / "
                  f"{fmt(s['cold']['render_warm_first_draw_ms'])}")
    if "moderngl" in r["s1"]:
        row("moderngl + Pillow: cold process (ms)", lambda s: fmt(s["moderngl"]["cold_process_ms"], 0))
    row("peak RSS: worker / floor (MiB)",
        lambda s: f"{fmt(s['worker_peak_rss_mib'], 0)} / {fmt(s['floor']['peak_rss_mib'], 0)}")
    row("peak RSS: supervisor (MiB)", lambda s: fmt(s["supervisor_peak_rss_mib"], 1))
    row("PNG bytes: shadepipe default / floor zlib-6",
        lambda s: f"{s['png_bytes']} / {s['floor']['png_bytes']}")
    for k in PHASES:
        row(f"split: {k[:-3]} (ms, median)", lambda s, k=k: fmt(s["split_ms"][k], 2))
    row("split: transport and client (ms; end to end - total)",
        lambda s: fmt(s["warm_median_ms"] - s["split_ms"]["total_ms"], 2))
    row("diagnostic: the floor's own shaders through the pipe, end to end / draw (ms)",
        lambda s: f"{fmt(s['floor_shaders_warm_median_ms'], 2)} / "
                  f"{fmt(s['floor_shaders_draw_ms'], 2)}")
    row("diagnostic: built-in draw / the floor's shaders' draw",
        lambda s: fmt(s["split_ms"]["draw_ms"] / s["floor_shaders_draw_ms"], 2) + "x")
    row("draws with inlined lighting at the default (--inline-lighting auto)",
        lambda s: fmt(s["inlined_draws_default"], 0))
    for mode in ("always", "never"):
        row(f"--inline-lighting {mode}: warm end to end / draw (ms)",
            lambda s, m=mode: f"{fmt(s['inline_lighting'][m]['warm_median_ms'], 2)} / "
                              f"{fmt(s['inline_lighting'][m]['draw_ms'], 2)}")
    row("triangles left out as hidden at the default (--cull-hidden auto), of all",
        lambda s: f"{fmt(s.get('hidden_triangles_default', float('nan')), 0)} / "
                  f"{fmt(s.get('triangles', float('nan')), 0)}")
    row("--cull-hidden never: warm end to end / draw (ms)",
        lambda s: f"{fmt(s['inline_lighting']['cull_never']['warm_median_ms'], 2)} / "
                  f"{fmt(s['inline_lighting']['cull_never']['draw_ms'], 2)}")
    for name, why in r["peers"].items():
        if why:
            L.append(f"| {name} | {why} | |")

    if "scaling" in r:
        titles = {"triangles": "triangles (S1 with a slices x slices/2 sphere)",
                  "pixels": "pixels (S1 at side x side)", "lights": "point lights (S1)"}
        for axis, rows in r["scaling"].items():
            L += ["", f"Scaling with {titles[axis]}, warm, through the pipe:", "",
                  f"| {axis} | end to end ms | draw ms | readback ms | encode ms | PNG bytes |",
                  "| ---: | ---: | ---: | ---: | ---: | ---: |"]
            for row_ in rows:
                x = {"triangles": row_["triangles"], "pixels": f"{row_['value']}^2",
                     "lights": row_["value"]}[axis]
                L.append(f"| {x} | {fmt(row_['total_ms'])} | {fmt(row_['draw_ms'])} | "
                         f"{fmt(row_['readback_ms'])} | {fmt(row_['encode_ms'])} | "
                         f"{row_['png_bytes']} |")
    return "\n".join(L) + "\n"


def plot(r, out):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        log("matplotlib is missing: no scaling plot (apt-get install python3-matplotlib)")
        return None
    if "scaling" not in r:
        return None
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    specs = (("triangles", "triangles", "triangles", True),
             ("pixels", "pixels", "pixels", True), ("lights", "point lights", "value", False))
    for ax, (axis, label, xkey, logx) in zip(axes, specs):
        rows = r["scaling"][axis]
        xs = [row[xkey] for row in rows]
        for key, style, name in (("total_ms", "o-", "end to end"), ("draw_ms", "s--", "draw"),
                                 ("readback_ms", "v-.", "readback"),
                                 ("encode_ms", "^:", "encode")):
            ax.plot(xs, [row[key] for row in rows], style, label=name)
        if logx:
            ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel("ms")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend()
    fig.suptitle(f"shadepipe serve, warm, S1 varied ({r['machine']['gl_renderer']}, "
                 f"{r['machine']['cores']} cores)")
    fig.tight_layout()
    path = out / "scaling.png"
    fig.savefig(path, dpi=80)
    return path


def load1():
    try:
        return Path("/proc/loadavg").read_text().split()[0]
    except OSError:
        return "?"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", required=True, help="the shadepipe executable")
    ap.add_argument("--floor", help="the shadepipe_floor executable (needed but for "
                    "--pipeline-against)")
    ap.add_argument("--scenes", required=True, help="folder with s1.json and s2.json")
    ap.add_argument("--out", help="folder for results.json, results.md, scaling.png (needed "
                    "but for --pipeline-against and --split)")
    ap.add_argument("--pipeline-against", metavar="BIN",
                    help="only S1 pipelined through one worker, --bin against this other "
                    "shadepipe executable in interleaved rounds (printed, nothing written)")
    ap.add_argument("--serve-arg", action="append", default=[], metavar="ARG",
                    help="an argument for both services of --pipeline-against (repeatable)")
    ap.add_argument("--split", action="store_true",
                    help="only S1's phases one request at a time, the default service and "
                    "--inline-lighting always against the floor (printed, nothing written)")
    ap.add_argument("--rounds", type=int, default=7,
                    help="rounds of --pipeline-against and --split")
    ap.add_argument("--quick", action="store_true", help="fewer rounds and repetitions")
    ap.add_argument("--no-scaling", action="store_true", help="leave out the scaling tables")
    ap.add_argument("--command", default=" ".join(sys.argv), help="shown in the report")
    a = ap.parse_args()
    if a.pipeline_against:
        pipeline_against(a)
        return
    if not a.floor:
        ap.error("--floor is needed (but for --pipeline-against)")
    if a.split:
        split_s1(a)
        return
    if not a.out:
        ap.error("--out is needed (but for --pipeline-against and --split)")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    r = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "load_start": load1(),
         "command": a.command, "machine": machine(a)}
    r["peers"] = peer_modules()
    tmp = Path(tempfile.mkdtemp(prefix="shadepipe-bench-"))
    try:
        for scene in ("s1", "s2"):
            r[scene] = measure_scene(a, scene, tmp, r["peers"])
        if not a.no_scaling:
            log("scaling")
            r["scaling"] = scaling(a)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    r["load_end"] = load1()
    r["elapsed_s"] = time.time() - t0
    (out / "results.json").write_text(json.dumps(r, indent=2))
    md = report(r)
    (out / "results.md").write_text(md)
    print(md)
    if path := plot(r, out):
        log(f"wrote {out / 'results.md'}, {out / 'results.json'} and {path}")


if __name__ == "__main__":
    main()
