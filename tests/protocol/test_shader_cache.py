"""`--shader-cache DIR` through the real executable: a second `shadepipe serve` (or
`shadepipe render`) with the same directory loads its programs from disk instead of
compiling them, says so in the reply's stats, and answers with the same PNG bytes; a
damaged cache file (corrupt, truncated, foreign, or a valid file whose driver binary the
driver rejects) is compiled again, rewritten, and changes nothing in the reply; a directory
that cannot be created still renders.

A context without program binary formats (Mesa offers none when its disk cache is off)
makes the cache a no-op: those tests skip with a message."""

import pathlib
import struct
import subprocess
import zlib

import pytest

import wire
from fixtures import one_reply
from wire import SMALL, image_of, request

HEADER = 64  # magic 8, version 4, format 4, binary length 8, notes length 4, CRC 4, key 32


def render_once(serve, cache, scene=None):
    """One request on a fresh service; returns its reply."""
    args = ["--shader-cache", str(cache)] if cache is not None else []
    return one_reply(serve, scene, *args)


def programs(cache: pathlib.Path):
    return sorted((cache / "programs").glob("*.bin"))


def skip_without_binaries(reply):
    stats = reply.header["stats"]
    if stats["shader_cache_hits"] == 0 and stats["shader_cache_misses"] == 0:
        pytest.skip("this context offers no program binary format (Mesa has none when its "
                    "disk cache is disabled): the shader cache is a no-op")


def test_second_service_loads_the_program_and_answers_the_same_bytes(serve, tmp_path):
    cache = tmp_path / "cache"
    first = render_once(serve, cache)
    skip_without_binaries(first)
    assert first.header["stats"]["shader_cache_misses"] == 1
    assert first.header["stats"]["shader_cache_hits"] == 0
    assert len(programs(cache)) == 1
    assert (cache / "mesa").is_dir(), "Mesa's own cache was not pointed at DIR/mesa"

    second = render_once(serve, cache)
    stats = second.header["stats"]
    assert stats["shader_cache_hits"] == 1 and stats["shader_cache_misses"] == 0
    assert stats["shader_misses"] == 1  # a new worker: not in its memory, but on disk
    assert image_of(second) == image_of(first)
    assert "warnings" not in second.header
    assert image_of(render_once(serve, None)) == image_of(first)


def test_render_command_uses_the_same_cache(tmp_path):
    cache = tmp_path / "cache"
    outputs = []
    for i in range(2):
        out = tmp_path / f"out{i}.png"
        p = subprocess.run([wire.binary(), "render", "-", "-o", str(out), "--stats",
                            "--shader-cache", str(cache)],
                           input=request("r").rstrip(b"\n"), capture_output=True, timeout=120)
        assert p.returncode == 0, p.stderr
        outputs.append((out.read_bytes(), p.stderr.decode()))
    if "shader cache 0 hit / 0 miss" in outputs[0][1]:
        pytest.skip("no program binary format on this context")
    assert "shader cache 0 hit / 1 miss" in outputs[0][1], outputs[0][1]
    assert "shader cache 1 hit / 0 miss" in outputs[1][1], outputs[1][1]
    assert outputs[0][0] == outputs[1][0]


def rejected_by_the_driver(data: bytes) -> bytes:
    """A file our own checks accept (header, key, CRC all valid) whose driver binary is
    damaged: only glProgramBinary can tell."""
    (notes,) = struct.unpack_from("<I", data, 24)
    body = bytearray(data)
    at = HEADER + notes + (len(data) - HEADER - notes) // 2
    body[at] ^= 0xA5
    struct.pack_into("<I", body, 28, zlib.crc32(bytes(body[32:])))
    return bytes(body)


@pytest.mark.parametrize("damage", ["flipped", "truncated", "empty", "foreign", "rejected"])
def test_damaged_cache_file_is_compiled_again_and_replaced(serve, tmp_path, damage):
    cache = tmp_path / "cache"
    good = render_once(serve, cache)
    skip_without_binaries(good)
    (path,) = programs(cache)
    original = path.read_bytes()
    if damage == "flipped":
        data = bytearray(original)
        data[len(data) // 2] ^= 0x5A
        path.write_bytes(bytes(data))
    elif damage == "truncated":
        path.write_bytes(original[: len(original) // 2])
    elif damage == "empty":
        path.write_bytes(b"")
    elif damage == "foreign":
        other = tmp_path / "other"
        render_once(serve, other, dict(SMALL, shading="gouraud"))
        path.write_bytes(programs(other)[0].read_bytes())
    else:
        path.write_bytes(rejected_by_the_driver(original))

    fallback = render_once(serve, cache)
    stats = fallback.header["stats"]
    assert stats["shader_cache_hits"] == 0 and stats["shader_cache_misses"] == 1
    assert image_of(fallback) == image_of(good)
    assert "warnings" not in fallback.header
    assert path.read_bytes() == original, "the damaged file was not replaced"
    assert render_once(serve, cache).header["stats"]["shader_cache_hits"] == 1


def test_a_cache_directory_that_cannot_be_created_still_renders(serve, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("a file, so nothing can be created below it")
    r = render_once(serve, blocker / "cache")
    assert image_of(r) == image_of(render_once(serve, None))
    for warning in r.header.get("warnings", []):
        assert "shader cache" in warning


def test_no_temporary_files_are_left_behind(serve, tmp_path):
    cache = tmp_path / "cache"
    skip_without_binaries(render_once(serve, cache))
    render_once(serve, cache, dict(SMALL, shading="flat"))
    names = [p.name for p in (cache / "programs").iterdir()]
    assert names and all(n.endswith(".bin") for n in names), names


def test_a_context_without_binary_formats_says_the_cache_stores_nothing(serve, tmp_path):
    """Mesa offers no program binary format while its own disk cache is disabled: the first
    reply says so, the render is the same, and nothing is written."""
    cache = tmp_path / "cache"
    s = serve("--shader-cache", str(cache), env={"MESA_SHADER_CACHE_DISABLE": "true"})
    s.send(request("r"))
    s.send(request("again"))
    s.close_stdin()
    first, again = s.replies(2)
    assert s.wait() == 0, s.stderr()
    assert first.ok and again.ok
    assert any("shader cache stores nothing" in w and "MESA_SHADER_CACHE_DISABLE" in w
               for w in first.header.get("warnings", [])), first.header
    assert "warnings" not in again.header  # once per worker
    assert first.header["stats"]["shader_cache_misses"] == 0
    assert programs(cache) == []
    assert image_of(first) == image_of(render_once(serve, None))

