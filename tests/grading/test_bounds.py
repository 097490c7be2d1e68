"""Student shaders that never finish, or take minutes to compile, or are too large: each is
answered in time (a `timeout` within the deadline plus one second, or a `limit_exceeded`
at once) and the service goes on to serve the next request."""

import time

import pytest

import wire
from conftest import program

DEADLINE_MS = 2000
VERTEX = ("#version 330 core\nin vec4 aPosition;\nuniform mat4 uModelViewProjection;\n"
          "void main() { gl_Position = uModelViewProjection * aPosition; }\n")


def linker_bomb(depth=14):
    """~800 bytes: f(depth) calls f(depth - 1) twice, down to f0, so inlining makes 2^depth
    copies; Mesa's compiler runs for minutes (depth 14 took over 120 s on a 2-core host)."""
    lines = ["#version 330 core", "out vec4 c;", "uniform float u;",
             "float f0(float x) { return sin(x) * u; }"]
    lines += [f"float f{i}(float x) {{ return f{i - 1}(x) + f{i - 1}(x + u); }}"
              for i in range(1, depth + 1)]
    lines.append(f"void main() {{ c = vec4(f{depth}(u)); }}")
    return "\n".join(lines) + "\n"


def warm(s):
    """A first render, so that the worker is up and the deadline is all the shader's."""
    assert s.call(wire.request("warm", wire.SMALL)).ok


def answered_in_time(s, shaders, id_="bad"):
    warm(s)
    t0 = time.monotonic()
    s.send(wire.request(id_, dict(wire.SMALL, shaders=shaders)))
    s.send(wire.request("next", wire.SMALL))
    bad = s.reply()
    elapsed = time.monotonic() - t0
    after = s.reply()
    return bad, elapsed, after


def test_an_endless_loop_is_a_timeout_and_the_service_goes_on(serve):
    s = serve("--timeout-ms", str(DEADLINE_MS))
    bad, elapsed, after = answered_in_time(s, program("endless_loop", "phong"))
    assert bad.code == "timeout", bad.header
    assert elapsed < DEADLINE_MS / 1000 + 1.0
    assert after.ok and after.id == "next"


def test_a_shader_that_takes_minutes_to_link_is_a_timeout(serve):
    s = serve("--timeout-ms", str(DEADLINE_MS))
    bad, elapsed, after = answered_in_time(s, {"vertex": VERTEX, "fragment": linker_bomb()})
    assert bad.code == "timeout", bad.header
    assert elapsed < DEADLINE_MS / 1000 + 1.0
    assert after.ok and after.id == "next"


def test_the_same_bound_holds_inside_a_compare(serve):
    s = serve("--timeout-ms", str(DEADLINE_MS))
    warm(s)
    t0 = time.monotonic()
    r = s.call(wire.request("c", dict(wire.SMALL, op="compare",
                                      shaders={"vertex": VERTEX, "fragment": linker_bomb()})))
    assert r.code == "timeout"
    assert time.monotonic() - t0 < DEADLINE_MS / 1000 + 1.0
    assert s.call(wire.request("next", wire.SMALL)).ok


def test_sources_past_the_size_limit_are_refused_at_once(serve):
    s = serve("--max-shader-bytes", "4096")
    big = "#version 330 core\n" + "// padding\n" * 1000 + "out vec4 c;\nvoid main() { c = vec4(1.0); }\n"
    r = s.call(wire.request("big", dict(wire.SMALL, shaders={"vertex": VERTEX, "fragment": big})))
    assert r.code == "limit_exceeded"
    assert r.header["error"]["path"] == "/shaders/fragment"
    assert "--max-shader-bytes" in r.header["error"]["message"]
    assert s.call(wire.request("next", wire.SMALL)).ok


def test_a_compile_error_is_structured_and_on_the_students_line(serve):
    s = serve()
    r = s.call(wire.request("ce", dict(wire.SMALL, shaders=program("compile_error", "phong"))))
    error = r.header["error"]
    assert error["code"] == "shader_compile"
    assert error["stage"] == "fragment"
    assert error["path"] == "/shaders/fragment"
    assert error["errors"][0]["line"] == 35  # the token after line 34's missing semicolon
    assert error["errors"][0]["column"] >= 1
    assert "0:35(" in error["log"]
    assert s.call(wire.request("next", wire.SMALL)).ok


def test_warnings_and_profile_reach_the_reply(serve):
    s = serve()
    shaders = program("correct", "phong")
    shaders["uniforms"] = {"uUnused": 1.0}
    r = s.call(wire.request("w", dict(wire.SMALL, shaders=shaders)))
    assert r.ok, r.header
    assert r.header["profile"] == "compatibility"  # #version 120
    assert any("uUnused" in w for w in r.header["warnings"])


@pytest.mark.parametrize("memory_mb", [512])
def test_a_worker_memory_cap_bounds_a_linker_bomb(serve, shadepipe_bin, memory_mb):
    s = serve("--timeout-ms", "30000", "--worker-memory-mb", str(memory_mb))
    warm(s)
    t0 = time.monotonic()
    r = s.call(wire.request("bomb", dict(wire.SMALL, shaders={"vertex": VERTEX,
                                                               "fragment": linker_bomb(16)})))
    # Out of address space the compiler either fails (an error reply) or the worker dies
    # (worker_crashed); either way well before the 30 s deadline, and the service goes on.
    assert not r.ok
    assert r.code in ("worker_crashed", "shader_compile", "gl_error"), r.header
    assert s.call(wire.request("next", wire.SMALL)).ok
    assert time.monotonic() - t0 < 31
