"""Framed transcripts piped into the real `shadepipe serve` over stdin/stdout: every kind of
bad input gets an error reply with its stable code, and the next request on the same
stream is served. Every reply is checked against api/schema/reply.schema.json."""

import base64
import json
import time

import pytest

import wire
from wire import SMALL, frame, png_size, request


def run_transcript(serve, data: bytes, n: int, *args):
    """Pipes `data` into a fresh service, closes stdin, and returns its n replies; checks
    that nothing else came and that the service exited 0."""
    s = serve(*args)
    s.send(data)
    s.close_stdin()
    replies = s.replies(n)
    assert s.reader.at_eof(), "more replies than expected"
    assert s.wait() == 0, s.stderr()
    return replies


def test_render_reply_carries_png_and_stats(serve):
    (r,) = run_transcript(serve, request("a"), 1)
    assert r.ok and r.id == "a"
    assert r.header["blobs"] == [{"name": "image", "type": "image/png", "bytes": len(r.blobs[0])}]
    assert png_size(r.blobs[0]) == (64, 64)
    assert (r.header["width"], r.header["height"]) == (64, 64)
    stats = r.header["stats"]
    for key in ("parse_ms", "queue_ms", "scene_ms", "compile_ms", "upload_ms", "draw_ms",
                "readback_ms", "encode_ms", "total_ms"):
        assert stats[key] >= 0
    assert stats["total_ms"] >= stats["queue_ms"]


def test_info_reports_version_gl_limits_and_workers(serve):
    s = serve("--workers", "2", "--max-width", "300", "--max-queue", "7", "--timeout-ms", "1234",
              "--max-connections", "9", "--idle-timeout-s", "0")
    info = s.info()
    assert info["pid"] == s.proc.pid
    assert info["version"]
    assert info["gl_renderer"] and info["gl_version"] and info["backend"]
    assert info["limits"]["max_width"] == 300
    assert info["limits"]["max_queue"] == 7
    assert info["limits"]["timeout_ms"] == 1234
    assert info["limits"]["max_connections"] == 9
    assert info["limits"]["idle_timeout_s"] == 0
    pids = [w["pid"] for w in info["workers"]]
    assert len(pids) == 2 and s.proc.pid not in pids
    s.close_stdin()
    assert s.wait() == 0


def test_ids_are_echoed_whatever_their_type(serve):
    ids = ["text", 7, 2.5, None]
    data = b"".join(request(i) for i in ids) + frame({"width": 8, "height": 8})
    replies = run_transcript(serve, data, 5)
    assert [r.id for r in replies] == ids + [None]
    assert all(r.ok for r in replies)


# Each case: raw message bytes, the expected code, the expected JSON pointer (or None), and
# a piece of the message a person would act on.
BAD_INPUTS = [
    (b"this is not json\n", "invalid_json", None, "malformed JSON"),
    (b'{"id": 1, "width": 64,\n', "invalid_json", None, "malformed JSON"),
    (b"[1, 2, 3]\n", "invalid_json", None, "must be a JSON object"),
    (b'{"id": "\xff\xfe"}\n', "invalid_utf8", None, "UTF-8"),
    (b'{"id": "u", "op": "render", "shineness": 3}\n', "invalid_request", "/shineness",
     "unknown field"),
    (b'{"id": "t", "width": "wide"}\n', "invalid_request", "/width", ""),
    (b'{"id": "d", "width": 8, "width": 9}\n', "invalid_request", "/width", "duplicate key"),
    (b'{"id": "op", "op": "dance"}\n', "invalid_request", "/op", ""),
    (b'{"id": "w", "width": 100000}\n', "limit_exceeded", "/width", "--max-width"),
    (b'{"id": "m", "msaa": 32}\n', "invalid_request", "/msaa", ""),
    (b'{"id": "n", "global_ambient": [1e400, 0, 0]}\n', "invalid_request", "/global_ambient/0",
     "finite"),
    (b'{"id": "deep", "x": ' + b"[" * 100 + b"]" * 100 + b"}\n", "limit_exceeded",
     "/x" + "/0" * 63, "--max-json-depth"),
    (b'{"id": "neg", "blobs": [-1]}\n', "invalid_request", "/blobs/0", "non-negative"),
]


@pytest.mark.parametrize("raw,code,path,hint", BAD_INPUTS,
                         ids=[c[1] + ":" + c[0][:24].decode(errors="replace") for c in BAD_INPUTS])
def test_bad_input_gets_error_and_stream_goes_on(serve, raw, code, path, hint):
    data = request("before") + raw + request("after")
    before, bad, after = run_transcript(serve, data, 3)
    assert before.ok and after.ok, (before.header, after.header)
    assert after.id == "after"
    assert bad.code == code, bad.header
    assert bad.header["error"].get("path") == path, bad.header
    assert hint.lower() in bad.header["error"]["message"].lower() or hint == "", bad.header
    if code in ("invalid_json", "invalid_utf8"):
        assert bad.id is None


def test_one_transcript_with_every_bad_input(serve):
    """All the bad inputs on one stream, each followed by a good request."""
    data = b"".join(raw + request(i) for i, (raw, *_rest) in enumerate(BAD_INPUTS))
    replies = run_transcript(serve, data, 2 * len(BAD_INPUTS))
    for i, (raw, code, path, _hint) in enumerate(BAD_INPUTS):
        bad, good = replies[2 * i], replies[2 * i + 1]
        assert bad.code == code and bad.header["error"].get("path") == path, (raw, bad.header)
        assert good.ok and good.id == i


def test_limits_from_flags(serve):
    data = (request("w", width=65) + request("h", height=65) +
            request("l", lights=[{"position": [0, 0, 2, 1]}] * 3) +
            request("t", objects=[{"mesh": {"primitive": "sphere", "slices": 64, "stacks": 32}}]) +
            request("m", msaa=4) + request("ok"))
    replies = run_transcript(serve, data, 6, "--max-width", "64", "--max-height", "64",
                             "--max-lights", "2", "--max-triangles", "1000", "--max-msaa", "2")
    expect = [("w", "/width"), ("h", "/height"), ("l", "/lights"), ("t", "/objects"),
              ("m", "/msaa")]
    for r, (id_, path) in zip(replies, expect):
        assert r.id == id_ and r.code == "limit_exceeded", r.header
        assert r.header["error"]["path"] == path
    assert replies[-1].ok


def test_json_depth_limit_flag(serve):
    nested = b'{"id": "d", "camera": {"eye": [0, 0, 3]}}\n'
    shallow = frame({"id": "ok", "width": 8, "height": 8})
    (r, ok) = run_transcript(serve, nested + shallow, 2, "--max-json-depth", "2")
    assert r.code == "limit_exceeded" and "deep" in r.header["error"]["message"]
    assert ok.ok


def test_header_over_limit_is_skipped_to_its_newline(serve):
    big = b'{"id": "big", "pad": "' + b"x" * 5000 + b'"}\n'
    data = request(1) + big + request(2)
    one, bad, two = run_transcript(serve, data, 3, "--max-header-bytes", "1024")
    assert bad.code == "header_too_large" and bad.id is None
    assert "--max-header-bytes" in bad.header["error"]["message"]
    assert one.ok and two.ok and two.id == 2


def test_request_bytes_limit_covers_blobs(serve):
    header = {"id": "blobby", "blobs": [5000]}
    data = request(1) + frame(header, [b"\0" * 5000]) + request(2)
    one, bad, two = run_transcript(serve, data, 3, "--max-request-bytes", "4096")
    assert bad.code == "limit_exceeded" and bad.id == "blobby", bad.header
    assert one.ok and two.ok and two.id == 2


def test_blobs_are_consumed_in_step(serve):
    # Blobs full of newlines and JSON-looking bytes must never be read as headers.
    junk = b'\n{"id": "evil"}\n' * 10
    data = frame(dict(SMALL, id="b", blobs=[len(junk), 0, 3]), [junk, b"", b"abc"]) + request("n")
    b, n = run_transcript(serve, data, 2)
    assert b.ok and b.id == "b"
    assert n.ok and n.id == "n"


def test_blank_lines_and_crlf(serve):
    data = b"\n\r\n  \n" + json.dumps(dict(SMALL, id="crlf")).encode() + b"\r\n\n" + request(2)
    a, b = run_transcript(serve, data, 2)
    assert a.ok and a.id == "crlf" and b.ok and b.id == 2


def test_blob_shorter_than_declared_at_end_of_stream(serve):
    data = request(1) + frame({"id": "short", "blobs": [100]}, [b"0123456789"])
    one, short = run_transcript(serve, data, 2)
    assert one.ok
    assert short.code == "truncated" and short.id == "short"
    assert "10 of the 100" in short.header["error"]["message"]


def test_stream_cut_inside_a_header(serve):
    data = request(1) + b'{"id": 2, "wid'
    one, cut = run_transcript(serve, data, 2)
    assert one.ok and cut.code == "truncated" and cut.id is None


def test_base64_output(serve):
    (r,) = run_transcript(serve, request("b64", output={"encoding": "base64"}), 1)
    assert r.ok and r.header["blobs"] == [] and not r.blobs
    png = base64.b64decode(r.header["image"]["base64"], validate=True)
    assert png_size(png) == (64, 64)


def test_compare_reply_carries_metrics_and_images(serve):
    scene = dict(SMALL, op="compare", reference={"shading": "flat"}, heatmap=True,
                 reference_image=True)
    binary, b64 = run_transcript(serve, request("cmp", scene) +
                                 request("cmp64", scene, output={"encoding": "base64"}), 2)
    assert binary.ok and binary.header["verdict"] in ("pass", "warn", "fail")
    assert [b["name"] for b in binary.header["blobs"]] == ["image", "heatmap", "reference"]
    assert all(png_size(blob) == (64, 64) for blob in binary.blobs)
    assert b64.header["blobs"] == []
    assert base64.b64decode(b64.header["heatmap"]["base64"]) == binary.blobs[1]
    assert binary.header["metrics"] == b64.header["metrics"]


def test_shader_compile_error_has_stage_lines_and_log(serve):
    shaders = {"vertex": "#version 330\nvoid main() { gl_Position = vec4(0); }",
               "fragment": "#version 330\nout vec4 c;\nvoid main() { c = vec4(1) oops; }"}
    bad, good = run_transcript(serve, request("sh", shaders=shaders) + request("ok"), 2)
    assert bad.code == "shader_compile" and bad.header["error"]["path"] == "/shaders/fragment"
    err = bad.header["error"]
    assert err["stage"] == "fragment" and err["errors"][0]["line"] == 3 and err["log"]
    assert good.ok


def test_same_request_twice_compiles_and_uploads_nothing(serve):
    scene = json.load(open(wire.ROOT / "examples" / "default.json"))
    scene.update(width=96, height=96)
    first, second = run_transcript(serve, request(1, scene) + request(2, scene), 2,
                                   "--workers", "1")
    s1, s2 = first.header["stats"], second.header["stats"]
    assert s1["worker_pid"] == s2["worker_pid"]
    assert s1["shader_misses"] >= 1 and s1["mesh_misses"] >= 1
    assert s2["shader_misses"] == 0 and s2["mesh_misses"] == 0
    assert s2["shader_hits"] >= 1 and s2["mesh_hits"] >= 1
    assert s2["compile_ms"] == 0 and s2["upload_ms"] == 0
    assert first.blobs[0] == second.blobs[0]


def test_overloaded_beyond_the_queue(serve):
    # One atomic pipe write (under PIPE_BUF), so the supervisor reads every request before
    # any can finish: the first waits for the worker, the queue (1) is then full.
    data = b"".join(request(i) for i in range(8))
    assert len(data) < 4096
    replies = run_transcript(serve, data, 8, "--max-queue", "1")
    assert [r.id for r in replies] == list(range(8))
    assert replies[0].ok
    assert all(r.ok or r.code == "overloaded" for r in replies)
    assert any(r.code == "overloaded" for r in replies)
    msg = next(r for r in replies if r.code == "overloaded").header["error"]["message"]
    assert "--max-queue" in msg


def test_thousand_pipelined_requests_in_order(serve):
    s = serve()
    data = b"".join(request(i) for i in range(1000))
    t0 = time.perf_counter()
    import threading

    writer = threading.Thread(target=lambda: (s.send(data), s.close_stdin()))
    writer.start()
    replies = s.replies(1000)
    elapsed = time.perf_counter() - t0
    writer.join()
    assert [r.id for r in replies] == list(range(1000))
    assert all(r.ok for r in replies), next(r.header for r in replies if not r.ok)
    assert all(png_size(r.blobs[0]) == (64, 64) for r in replies)
    assert s.reader.at_eof() and s.wait() == 0
    print(f"\n1000 pipelined 64x64 requests: {elapsed * 1000:.0f} ms "
          f"({elapsed:.3f} ms each on average)")


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGINT"])
def test_signal_finishes_requests_in_flight(serve, sig):
    import signal as signals

    s = serve("--workers", "1")
    scene = dict(SMALL, width=256, height=256, msaa=4)
    data = b"".join(request(i, scene) for i in range(6))
    assert len(data) < 4096  # one atomic write: all six are read together
    s.send(data)
    first = s.reply()  # now the supervisor has read all six
    s.signal(getattr(signals, sig))
    rest = s.replies(5)
    assert first.ok and all(r.ok for r in rest)
    assert [r.id for r in [first] + rest] == list(range(6))
    assert s.reader.at_eof()
    assert s.wait() == 0, s.stderr()


def test_serve_help_explains_every_option(shadepipe_bin):
    import subprocess

    out = subprocess.run([shadepipe_bin, "serve", "--help"], capture_output=True, text=True,
                         check=True).stdout
    for option in ("--listen", "--stdio", "--asset-root", "--workers", "--timeout-ms", "--max-requests",
                   "--max-queue", "--max-header-bytes", "--quiet", "--max-request-bytes",
                   "--max-json-depth", "--max-width", "--max-height", "--max-msaa",
                   "--max-triangles", "--max-lights", "--backend"):
        assert option in out, option


def test_bad_command_line(shadepipe_bin):
    import subprocess

    r = subprocess.run([shadepipe_bin, "serve", "--workers", "0"], capture_output=True,
                       text=True, stdin=subprocess.DEVNULL)
    assert r.returncode == 2 and "--workers" in r.stderr
    r = subprocess.run([shadepipe_bin, "serve", "--listen", "carrier-pigeon:home"],
                       capture_output=True, text=True, stdin=subprocess.DEVNULL)
    assert r.returncode == 2 and "unix:PATH or tcp:HOST:PORT" in r.stderr
    r = subprocess.run([shadepipe_bin, "serve", "--listen", "unix:/nonexistent-dir/x.sock"],
                       capture_output=True, text=True, stdin=subprocess.DEVNULL)
    assert r.returncode == 5 and "/nonexistent-dir/x.sock" in r.stderr
