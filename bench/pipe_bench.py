#!/usr/bin/env python3
"""shadepipe against the floor, through its real pipe (issue: performance).

Drives `shadepipe serve` with the canonical scenes S1 and S2 and reports warm latency (median,
p95), throughput with one client and with two, cold `shadepipe render` time, peak RSS of the
supervisor and the worker, bytes per image and the per-phase split — next to the floor program
(bench/floor_egl.cpp) measured in the same run, as ratios. Optional peers (moderngl + Pillow,
VTK) run when Debian's python3-moderngl / python3-vtk9 are installed. Then the scaling tables:
time against triangles, pixels and lights.

Nothing here is a test: it prints and writes Markdown/CSV, it asserts nothing.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path


def median(xs):
    return statistics.median(xs) if xs else float("nan")


def p95(xs):
    if not xs:
        return float("nan")
    s = sorted(xs)
    return s[min(len(s) - 1, int(round(0.95 * (len(s) - 1))))]


def frame(header: dict) -> bytes:
    return json.dumps(header, separators=(",", ":")).encode() + b"\n"


class Stream:
    """One framed stream (pipes of a child, or a socket file)."""

    def __init__(self, reader, writer):
        self.r, self.w = reader, writer

    def send(self, header: dict):
        self.w.write(frame(header))
        self.w.flush()

    def recv(self):
        line = self.r.readline()
        if not line:
            raise EOFError("service closed the stream")
        header = json.loads(line)
        blobs = []
        for b in header.get("blobs", []):
            n = b["bytes"] if isinstance(b, dict) else b
            blobs.append(self.r.read(n))
        return header, blobs


class Service:
    def __init__(self, binary, workers=1, listen=None, extra=()):
        args = [binary, "serve", "--quiet", "--workers", str(workers), *extra]
        if listen:
            args += ["--listen", listen, "--stdio"]
        self.listen = listen
        self.proc = subprocess.Popen(args, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE if listen else subprocess.DEVNULL)
        if listen:  # wait for "listening on ..." so connects cannot race the bind
            self.proc.stderr.readline()
        self.stream = Stream(self.proc.stdout, self.proc.stdin)

    def request(self, header):
        self.stream.send(header)
        return self.stream.recv()

    def info(self):
        h, _ = self.request({"op": "info", "id": "info"})
        return h

    def close(self):
        self.proc.stdin.close()
        if self.listen:  # a listening service runs until SIGTERM
            self.proc.terminate()
        self.proc.wait(timeout=60)


def vm_hwm_kib(pid):
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    except OSError:
        pass
    return None


def run_floor(floor, scene, frames):
    out = {}
    cold = []
    for _ in range(3):
        t0 = time.perf_counter()
        p = subprocess.Popen([floor, "--scene", scene, "--frames", str(frames)],
                             stdout=subprocess.PIPE)
        stdout, _ = p.communicate()
        cold.append((time.perf_counter() - t0) * 1000)
        out = json.loads(stdout)
    out["cold_process_ms"] = median(cold)
    # Peak RSS of one more run, as the kernel accounts it for a waited child.
    p = subprocess.Popen([floor, "--scene", scene, "--frames", "3"], stdout=subprocess.DEVNULL)
    _, _, usage = os.wait4(p.pid, 0)
    out["peak_rss_mib"] = usage.ru_maxrss / 1024
    return out


def warm_latency(svc, request, n):
    for _ in range(3):
        svc.request(request)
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


def pipelined(stream, request, n):
    t0 = time.perf_counter()
    sender = threading.Thread(target=lambda: [stream.send(request) for _ in range(n)])
    sender.start()
    for _ in range(n):
        h, _ = stream.recv()
        if not h.get("ok"):
            raise RuntimeError(f"request failed: {h}")
    sender.join()
    return time.perf_counter() - t0


def throughput_two_clients(binary, request, n):
    path = tempfile.mktemp(prefix="shadepipe-bench-", suffix=".sock")
    svc = Service(binary, workers=2, listen=f"unix:{path}")
    try:
        for _ in range(4):
            svc.request(request)
        socks = []
        for _ in range(2):
            s = socket.socket(socket.AF_UNIX)
            s.connect(path)
            socks.append(s)
        streams = [Stream(s.makefile("rb"), s.makefile("wb")) for s in socks]
        for st in streams:  # warm both workers
            st.send(request)
            st.recv()
        times = [0.0, 0.0]

        def client(i):
            times[i] = pipelined(streams[i], request, n)

        t0 = time.perf_counter()
        threads = [threading.Thread(target=client, args=(i,)) for i in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        wall = time.perf_counter() - t0
        for s in socks:
            s.close()
        return 2 * n / wall
    finally:
        svc.close()


def cold_render(binary, scene_path, runs=5):
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run([binary, "render", "--quiet", str(scene_path), "-o", os.devnull],
                       check=True)
        times.append((time.perf_counter() - t0) * 1000)
    return median(times)


def peers(scene):
    """moderngl and VTK, when Debian packages them on this machine."""
    rows = {}
    for name, module in (("moderngl + Pillow", "moderngl"), ("VTK offscreen", "vtk")):
        try:
            __import__(module)
        except ImportError:
            rows[name] = f"skipped: python3-{'moderngl' if module == 'moderngl' else 'vtk9'} is not installed"
    return rows


PHASES = ["parse_ms", "scene_ms", "compile_ms", "upload_ms", "draw_ms", "readback_ms", "encode_ms"]


def phase_split(stats):
    out = {}
    for k in PHASES:
        vals = [s.get(k) for s in stats if isinstance(s.get(k), (int, float))]
        if vals:
            out[k] = median(vals)
    return out


def scaling(svc, base, label, values, mutate, reps):
    rows = []
    for v in values:
        req = mutate(copy.deepcopy(base), v)
        req["id"] = f"{label}-{v}"
        lat, stats, _ = warm_latency(svc, req, reps)
        split = phase_split(stats)
        rows.append((v, median(lat), split.get("draw_ms", float("nan")),
                     split.get("encode_ms", float("nan"))))
        print(f"  scaling {label}={v}: {median(lat):.1f} ms", file=sys.stderr)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--floor", required=True)
    ap.add_argument("--scenes", required=True, help="folder with s1.json and s2.json")
    ap.add_argument("--out", required=True, help="folder for results.json, .md, plots")
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    n_warm = 10 if args.quick else 30
    n_pipe = 20 if args.quick else 60
    results = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}

    for scene in ("s1", "s2"):
        path = Path(args.scenes) / f"{scene}.json"
        request = json.loads(path.read_text())
        request["id"] = scene
        print(f"{scene}: floor", file=sys.stderr)
        floor = run_floor(args.floor, scene, 10 if scene == "s2" else 30)
        print(f"{scene}: cold shadepipe render", file=sys.stderr)
        cold = cold_render(args.bin, path)
        print(f"{scene}: warm latency through the pipe", file=sys.stderr)
        svc = Service(args.bin)
        try:
            lat, stats, size = warm_latency(svc, request, n_warm if scene == "s1" else 10)
            one = (n_pipe if scene == "s1" else 10) / pipelined(svc.stream, request,
                                                                 n_pipe if scene == "s1" else 10)
            info = svc.info()
            worker_pids = [w["pid"] for w in info.get("workers", []) if "pid" in w]
            sup_rss = vm_hwm_kib(svc.proc.pid)
            worker_rss = max((vm_hwm_kib(p) or 0) for p in worker_pids) if worker_pids else None
        finally:
            svc.close()
        print(f"{scene}: two clients", file=sys.stderr)
        two = throughput_two_clients(args.bin, request, n_pipe // 2 if scene == "s1" else 6)
        results[scene] = {
            "floor": floor,
            "cold_render_ms": cold,
            "warm_median_ms": median(lat),
            "warm_p95_ms": p95(lat),
            "throughput_one_client": one,
            "throughput_two_clients": two,
            "supervisor_peak_rss_mib": sup_rss / 1024 if sup_rss else None,
            "worker_peak_rss_mib": worker_rss / 1024 if worker_rss else None,
            "png_bytes": size,
            "split_ms": phase_split(stats),
            "peers": peers(scene),
        }

    print("scaling", file=sys.stderr)
    s1 = json.loads((Path(args.scenes) / "s1.json").read_text())
    svc = Service(args.bin)
    reps = 3 if args.quick else 7
    try:
        def tri(req, slices):
            req["objects"][0]["mesh"].update(slices=slices, stacks=slices // 2)
            return req

        def px(req, side):
            req["width"] = req["height"] = side
            return req

        def lights(req, n):
            base = req["lights"][0]
            req["lights"] = []
            for i in range(n):
                light = copy.deepcopy(base)
                light["position"] = [2 * ((i % 4) - 1.5), 2 * ((i // 4) - 1.5), 2, 1]
                light["diffuse"] = light["specular"] = [1 / n] * 3
                req["lights"].append(light)
            return req

        results["scaling"] = {
            "triangles": scaling(svc, s1, "slices", [64, 128, 256, 512, 724], tri, reps),
            "pixels": scaling(svc, s1, "side", [256, 512, 1024, 2048, 4096], px, reps),
            "lights": scaling(svc, s1, "lights", [1, 2, 4, 8, 16], lights, reps),
        }
    finally:
        svc.close()

    (out / "results.json").write_text(json.dumps(results, indent=2))
    md = report(results)
    (out / "results.md").write_text(md)
    print(md)
    plot(results, out)


def report(r):
    lines = [f"Measured {r['date']}.", ""]
    lines += ["| | S1 | S2 |", "|---|---|---|"]

    def row(label, f):
        lines.append(f"| {label} | {f(r['s1'])} | {f(r['s2'])} |")

    row("floor: cold process (start to PNG)", lambda s: f"{s['floor']['cold_process_ms']:.0f} ms")
    row("floor: warm render + readback", lambda s: f"{s['floor']['warm_render_readback_ms']:.1f} ms")
    row("floor: warm + PNG zlib-6", lambda s: f"{s['floor']['warm_render_readback_ms'] + s['floor']['warm_encode_ms']:.1f} ms")
    row("shadepipe serve: warm median through the pipe", lambda s: f"{s['warm_median_ms']:.1f} ms")
    row("shadepipe serve: warm p95", lambda s: f"{s['warm_p95_ms']:.1f} ms")
    row("**ratio: serve warm / floor render+readback**", lambda s: f"**{s['warm_median_ms'] / s['floor']['warm_render_readback_ms']:.2f}x**")
    row("**ratio: serve warm / floor render+readback+zlib-6**", lambda s: f"**{s['warm_median_ms'] / (s['floor']['warm_render_readback_ms'] + s['floor']['warm_encode_ms']):.2f}x**")
    row("shadepipe render: cold process", lambda s: f"{s['cold_render_ms']:.0f} ms")
    row("**ratio: cold render / floor cold**", lambda s: f"**{s['cold_render_ms'] / s['floor']['cold_process_ms']:.2f}x**")
    row("throughput, one client", lambda s: f"{s['throughput_one_client']:.1f} req/s")
    row("throughput, two clients (2 workers)", lambda s: f"{s['throughput_two_clients']:.1f} req/s")
    row("**ratio: two clients / one**", lambda s: f"**{s['throughput_two_clients'] / s['throughput_one_client']:.2f}x**")
    row("peak RSS: worker / floor", lambda s: f"{s['worker_peak_rss_mib'] or float('nan'):.0f} / {s['floor']['peak_rss_mib']:.0f} MiB")
    row("peak RSS: supervisor", lambda s: f"{s['supervisor_peak_rss_mib'] or float('nan'):.0f} MiB")
    row("PNG bytes: shadepipe default / floor zlib-6", lambda s: f"{s['png_bytes']} / {s['floor']['png_bytes']} ({s['png_bytes'] / s['floor']['png_bytes']:.2f}x)")
    row("split (median ms)", lambda s: ", ".join(f"{k[:-3]} {v:.2f}" for k, v in s["split_ms"].items()))
    for peer in r["s1"]["peers"]:
        row(peer, lambda s, p=peer: s["peers"][p])
    if "scaling" in r:
        for key, unit in (("triangles", "slices (triangles = slices^2 - slices)"),
                          ("pixels", "image side (px)"), ("lights", "point lights")):
            lines += ["", f"Scaling with {key} (S1 otherwise; warm median through the pipe):", "",
                      f"| {unit} | total ms | draw ms | encode ms |", "|---|---|---|---|"]
            for v, total, draw, enc in r["scaling"][key]:
                lines.append(f"| {v} | {total:.1f} | {draw:.1f} | {enc:.1f} |")
    return "\n".join(lines) + "\n"


def plot(r, out):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib missing: no scaling plot", file=sys.stderr)
        return
    if "scaling" not in r:
        return
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    specs = (("triangles", "triangles", lambda v: v * v - v), ("pixels", "pixels", lambda v: v * v),
             ("lights", "lights", lambda v: v))
    for ax, (key, xlabel, xf) in zip(axes, specs):
        rows = r["scaling"][key]
        xs = [xf(v) for v, *_ in rows]
        ax.plot(xs, [t for _, t, _, _ in rows], "o-", label="total")
        ax.plot(xs, [d for _, _, d, _ in rows], "s--", label="draw")
        ax.plot(xs, [e for _, _, _, e in rows], "^:", label="encode")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("ms")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend()
    fig.suptitle("shadepipe serve, warm, S1 varied (llvmpipe)")
    fig.tight_layout()
    fig.savefig(out / "scaling.png", dpi=80)


if __name__ == "__main__":
    main()
