#!/usr/bin/env python3
"""A peer for bench/pipe_bench.py: the canonical scenes S1 / S2 drawn with moderngl on an
EGL context and written as PNG by Pillow at zlib level 6, the way a Python user would do it
without shadepipe. The same shaders and mesh as the floor program (bench/floor_egl.cpp), so
only the stack around GL differs.

    peer_moderngl.py --scene s1|s2 [--frames N] [--out FILE.png]

prints one JSON line like the floor's: cold phases and warm medians (render + readback, and
the PNG encode). Needs Debian's python3-moderngl, python3-numpy and python3-pil.
"""

import argparse
import io
import json
import math
import statistics
import time

T_START = time.perf_counter()

import moderngl  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

VERTEX = """#version 330 core
layout(location = 0) in vec3 aPos;
uniform mat4 uMV, uP;
out vec3 vP, vN;
void main() { vec4 e = uMV * vec4(aPos, 1.0); vP = e.xyz; vN = mat3(uMV) * aPos; gl_Position = uP * e; }
"""

FRAGMENT_S1 = """#version 330 core
in vec3 vP, vN;
out vec4 c;
void main() {
  vec3 N = normalize(vN), V = normalize(-vP), L = normalize(vec3(2.0, 2.0, -1.0) - vP);
  vec3 kd = vec3(0.8, 0.3, 0.3);
  float nl = dot(N, L);
  vec3 I = 0.2 * vec3(0.2) + kd * max(nl, 0.0);
  if (nl > 0.0) I += vec3(pow(max(dot(N, normalize(L + V)), 0.0), 32.0));
  c = vec4(clamp(I, 0.0, 1.0), 1.0);
}
"""

FRAGMENT_S2 = """#version 330 core
in vec3 vP, vN;
out vec4 c;
vec3 N, V;
const vec3 kd = vec3(0.8, 0.3, 0.3);
vec3 direct(vec3 L, vec3 col) {
  float nl = dot(N, L);
  vec3 r = kd * col * max(nl, 0.0);
  if (nl > 0.0) r += col * pow(max(dot(N, normalize(L + V)), 0.0), 32.0);
  return r;
}
vec3 point(vec3 P, vec3 att) {
  vec3 lv = P - vP; float d = length(lv);
  return direct(lv / d, vec3(0.5)) / (att.x + att.y * d + att.z * d * d);
}
vec3 spot(vec3 P, vec3 A) {
  vec3 L = normalize(P - vP); float cp = dot(-L, normalize(A));
  return cp >= cos(radians(20.0)) ? pow(max(cp, 0.0), 8.0) * direct(L, vec3(0.5)) : vec3(0.0);
}
void main() {
  N = normalize(vN); V = normalize(-vP);
  vec3 I = vec3(0.2) * 0.2;
  I += point(vec3(2, 2, -1), vec3(1, 0.1, 0.01)) + point(vec3(2, -2, -1), vec3(1, 0.1, 0.01));
  I += point(vec3(-2, 2, -1), vec3(1, 0.1, 0.01)) + point(vec3(-2, -2, -1), vec3(1, 0.1, 0.01));
  I += spot(vec3(0, 3, 0), vec3(0, -3, -3)) + spot(vec3(0, -3, 0), vec3(0, 3, -3));
  I += direct(normalize(vec3(0.7071, 0, 0.7071)), vec3(0.3));
  I += direct(normalize(vec3(-0.7071, 0, 0.7071)), vec3(0.3));
  c = vec4(clamp(I, 0.0, 1.0), 1.0);
}
"""


def sphere(slices, stacks):
    phi = np.pi * np.arange(stacks + 1) / stacks
    th = 2 * np.pi * np.arange(slices + 1) / slices
    p, t = np.meshgrid(phi, th, indexing="ij")
    pos = np.stack([np.sin(p) * np.sin(t), np.cos(p), np.sin(p) * np.cos(t)], -1)
    j, i = np.meshgrid(np.arange(stacks), np.arange(slices), indexing="ij")
    a = (j * (slices + 1) + i).astype(np.uint32)
    b = a + slices + 1
    upper = np.stack([a, b, a + 1], -1)[1:]         # j != 0
    lower = np.stack([a + 1, b, b + 1], -1)[:-1]    # j != stacks - 1
    idx = np.concatenate([upper.reshape(-1, 3), lower.reshape(-1, 3)])
    return pos.astype("f4").ravel(), idx.ravel()


def perspective(fovy_deg, aspect, n, f):
    t = 1.0 / math.tan(math.radians(fovy_deg) / 2)
    return np.array([t / aspect, 0, 0, 0, 0, t, 0, 0, 0, 0, (f + n) / (n - f), -1,
                     0, 0, 2 * f * n / (n - f), 0], dtype="f4")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", choices=["s1", "s2"], required=True)
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--out", default="")
    o = ap.parse_args()
    s2 = o.scene == "s2"
    size, slices, samples = (1024, 512, 4) if s2 else (512, 64, 0)

    ctx = moderngl.create_standalone_context(backend="egl", require=330)
    t_init = time.perf_counter()
    prog = ctx.program(vertex_shader=VERTEX, fragment_shader=FRAGMENT_S2 if s2 else FRAGMENT_S1)
    t_compile = time.perf_counter()
    pos, idx = sphere(slices, slices // 2)
    vao = ctx.vertex_array(prog, [(ctx.buffer(pos.tobytes()), "3f", "aPos")],
                           ctx.buffer(idx.tobytes()))
    prog["uMV"].write(np.array([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, -3, 1], "f4"))
    prog["uP"].write(perspective(45, 1, 0.1, 100))
    draw_fbo = ctx.framebuffer(ctx.renderbuffer((size, size), samples=samples),
                               ctx.depth_renderbuffer((size, size), samples=samples))
    read_fbo = ctx.framebuffer(ctx.renderbuffer((size, size))) if samples else draw_fbo
    ctx.enable(moderngl.DEPTH_TEST)

    def frame():
        draw_fbo.use()
        draw_fbo.clear(0, 0, 0, 1)
        vao.render(moderngl.TRIANGLES)
        if samples:
            ctx.copy_framebuffer(read_fbo, draw_fbo)
        return read_fbo.read(components=4)

    def encode(pixels, path=""):
        image = Image.frombytes("RGBA", (size, size), pixels).transpose(Image.FLIP_TOP_BOTTOM)
        out = io.BytesIO()
        image.save(out, "PNG", compress_level=6)
        if path:
            with open(path, "wb") as f:
                f.write(out.getvalue())
        return len(out.getvalue())

    pixels = frame()
    t_first = time.perf_counter()
    png_bytes = encode(pixels, o.out)
    t_cold = time.perf_counter()
    render_ms, encode_ms = [], []
    for _ in range(o.frames):
        a = time.perf_counter()
        pixels = frame()
        b = time.perf_counter()
        encode(pixels)
        c = time.perf_counter()
        render_ms.append((b - a) * 1000)
        encode_ms.append((c - b) * 1000)
    med = statistics.median
    print(json.dumps({
        "scene": o.scene, "init_ms": (t_init - T_START) * 1000,
        "compile_ms": (t_compile - t_init) * 1000, "first_frame_ms": (t_first - t_compile) * 1000,
        "cold_to_png_ms": (t_cold - T_START) * 1000,
        "warm_render_readback_ms": med(render_ms) if render_ms else None,
        "warm_encode_ms": med(encode_ms) if encode_ms else None,
        "png_bytes": png_bytes, "triangles": len(idx) // 3}))


if __name__ == "__main__":
    main()
