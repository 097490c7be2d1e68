"""Determinism: one request gives the same PNG bytes every time — 20 times through one
service (two workers, so cold and warm caches and two processes), and across llvmpipe's
thread counts (LP_NUM_THREADS 0 (the worker's own thread, what --render-threads 1 sets), 1,
2 and 4, each a service of its own) — for the lecture's
modes: an S1-like Phong scene, Gouraud, flat, MSAA 4, transparency (blending, sorted far
faces first), the exact ray-cast sphere, wireframe lines and points, a student's custom
shaders, and the float64 reference renderer. On both GL paths: EGL (auto) and OSMesa.

A byte difference fails with the scene, the run and the first differing byte; nothing is
tolerated, since the golden tests and the autograder both rely on it."""

import json
import pathlib
import threading

import pytest

from soak import verify_png
from wire import request

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
REPEAT = 20


def example(name, **changes):
    scene = json.loads((EXAMPLES / f"{name}.json").read_text())
    scene.update(changes)
    return scene


# bench/scenes/s1.json, inline so that the test stands on the repository alone.
S1 = {"width": 512, "height": 512, "background": [0, 0, 0, 1],
      "camera": {"projection": "perspective", "eye": [0, 0, 3], "target": [0, 0, 0],
                 "up": [0, 1, 0], "fov_y_deg": 45, "near": 0.1, "far": 100},
      "shading": "phong", "reflection": "blinn-phong", "msaa": 1, "global_ambient": [0, 0, 0],
      "lights": [{"position": [2, 2, 2, 1], "ambient": [0.2, 0.2, 0.2], "diffuse": [1, 1, 1],
                  "specular": [1, 1, 1], "attenuation": [1, 0, 0]}],
      "materials": {"red": {"ambient": [0.2, 0.2, 0.2], "diffuse": [0.8, 0.3, 0.3, 1],
                            "specular": [1, 1, 1], "shininess": 32, "emission": [0, 0, 0]}},
      "objects": [{"name": "ball", "mesh": {"primitive": "sphere", "radius": 1, "slices": 64,
                                            "stacks": 32}, "material": "red"}]}


def student(name):
    d = EXAMPLES / "grading" / "submissions" / "correct"
    return {"vertex": (d / f"{name}.vert").read_text(),
            "fragment": (d / f"{name}.frag").read_text()}


SCENES = {
    "s1_phong": S1,
    "gouraud": example("gouraud_coarse_sphere"),
    "flat": example("gouraud_coarse_sphere", shading="flat"),
    "msaa4": example("phong_coarse_sphere", msaa=4),
    "transparency": example("transparency"),
    "exact_sphere": dict(S1, width=256, height=256,
                         objects=[dict(S1["objects"][0],
                                       mesh={"primitive": "sphere", "exact": True})]),
    "wireframe": example("wireframe"),
    "custom_shaders": example("phong_coarse_sphere", shaders=student("phong")),
    "reference_renderer": example("gouraud_coarse_sphere", width=96, height=96,
                                  backend="reference"),
}


def render_all(serve, repeat, env=None, backend=()):
    """{scene: [(png, worker pid), ...]} from one service with two workers."""
    s = serve("--workers", "2", *backend, env=env)
    names = [name for _ in range(repeat) for name in SCENES]
    batch = b"".join(request(f"{name}.{k}", SCENES[name]) for k, name in enumerate(names))
    writer = threading.Thread(target=s.send, args=(batch,))  # read while it writes
    writer.start()
    replies = s.replies(len(names))
    writer.join()
    out = {name: [] for name in SCENES}
    for name, r in zip(names, replies):
        assert r.ok, (name, r.header)
        scene = SCENES[name]
        verify_png(r.blobs[0], scene["width"], scene["height"])
        out[name].append((r.blobs[0], r.header["stats"].get("worker_pid")))
    s.close_stdin()
    assert s.wait() == 0
    return out


def first_difference(a, b):
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            return i
    return min(len(a), len(b))


def assert_all_equal(name, pngs, what):
    reference = pngs[0][0]
    bad = [(i, pid, len(png), first_difference(reference, png))
           for i, (png, pid) in enumerate(pngs) if png != reference]
    assert not bad, (f"{name}: {what}: {len(bad)} of {len(pngs)} differ from the first "
                     f"({len(reference)} bytes): (index, worker, bytes, first differing byte) "
                     f"{bad[:5]}")


BACKENDS = {"auto": (), "osmesa": ("--backend", "osmesa")}


@pytest.mark.parametrize("backend", BACKENDS)
def test_same_request_same_bytes_20_times_and_across_lp_num_threads(serve, backend):
    runs = {"default": render_all(serve, REPEAT, backend=BACKENDS[backend])}
    workers = {pid for pngs in runs["default"].values() for _, pid in pngs if pid}
    assert len(workers) == 2  # both workers served: two processes, each cold then warm
    for threads in ("0", "1", "2", "4"):
        runs[f"LP_NUM_THREADS={threads}"] = render_all(serve, 1, env={"LP_NUM_THREADS": threads},
                                                       backend=BACKENDS[backend])
    for name in SCENES:
        assert_all_equal(name, runs["default"][name], f"{REPEAT} times on one service")
        across = [(pngs[name][0][0], label) for label, pngs in runs.items()]
        assert_all_equal(name, across, "across LP_NUM_THREADS (label in place of the worker)")
