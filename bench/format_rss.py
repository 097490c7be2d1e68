#!/usr/bin/env python3
"""Resident memory of `shadepipe serve` with and without OpenImageIO in play (issue 18):
one service, one worker, sandbox on (the default). The S1-sized default scene (512 x 512)
is rendered as PNG N times, then (with --exr) as EXR once more; after each phase the
supervisor's and the worker's VmHWM (peak) and VmRSS (now) are read from /proc, and
whether each maps libOpenImageIO. Run it against two builds to compare them:

    python3 bench/format_rss.py build/server/shadepipe [--exr] [-n 20]
"""

import argparse
import json
import subprocess
from pathlib import Path


def status(pid):
    out = {}
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        key, _, value = line.partition(":")
        if key in ("VmHWM", "VmRSS"):
            out[key] = round(int(value.split()[0]) / 1024, 1)
    out["oiio"] = "libOpenImageIO" in Path(f"/proc/{pid}/maps").read_text()
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binary")
    ap.add_argument("-n", type=int, default=20)
    ap.add_argument("--exr", action="store_true")
    args = ap.parse_args()
    proc = subprocess.Popen([args.binary, "serve", "--quiet", "--workers", "1"],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE)

    def call(request):
        proc.stdin.write((json.dumps(request) + "\n").encode())
        proc.stdin.flush()
        header = json.loads(proc.stdout.readline())
        for blob in header.get("blobs", []):
            proc.stdout.read(blob["bytes"])
        assert header["ok"], header
        return header

    worker = None
    for i in range(args.n):
        worker = call({"id": i, "width": 512, "height": 512})["stats"]["worker_pid"]
    report = {"png": {"supervisor": status(proc.pid), "worker": status(worker)}}
    if args.exr:
        call({"id": "exr", "width": 512, "height": 512, "output": {"format": "exr"}})
        report["after_exr"] = {"supervisor": status(proc.pid), "worker": status(worker)}
    proc.stdin.close()
    proc.wait(timeout=60)
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
