"""The Python client against the real service: spawned on pipes, and over Unix and TCP
sockets."""

import signal
import struct
import subprocess

import pytest

import shadepipe

SMALL = {"width": 48, "height": 32,
         "objects": [{"mesh": {"primitive": "sphere", "slices": 16, "stacks": 8}}]}


def png_size(data: bytes):
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


@pytest.fixture
def client(shadepipe_bin):
    with shadepipe.Client(shadepipe_bin) as c:
        yield c


def test_render_returns_png(client):
    assert png_size(client.render(SMALL)) == (48, 32)


def test_executable_from_environment(monkeypatch, shadepipe_bin):
    monkeypatch.setenv("SHADEPIPE_BIN", shadepipe_bin)
    c = shadepipe.Client()
    assert png_size(c.render({"width": 8, "height": 8})) == (8, 8)
    assert c.close() == 0


def test_render_many_is_ordered_and_matches_render(client):
    scenes = [dict(SMALL, width=16 + i) for i in range(40)]
    pngs = client.render_many(scenes)
    assert [png_size(p)[0] for p in pngs] == [16 + i for i in range(40)]
    assert pngs[5] == client.render(scenes[5])


def test_base64_output_gives_the_same_png(client):
    assert client.render(dict(SMALL, output={"encoding": "base64"})) == client.render(SMALL)


def test_info(client):
    info = client.info()
    assert info["version"] and info["gl_renderer"]
    assert info["pid"] == client.pid
    assert len(info["workers"]) == 1 and info["workers"][0]["pid"] != client.pid


def test_typed_errors_carry_code_message_and_path(client):
    with pytest.raises(shadepipe.InvalidRequest) as e:
        client.render(dict(SMALL, shineness=3))
    assert e.value.code == "invalid_request" and e.value.path == "/shineness"
    assert "shineness" in e.value.message and "/shineness" in str(e.value)
    with pytest.raises(shadepipe.LimitExceeded) as e:
        client.render(dict(SMALL, width=100000))
    assert e.value.code == "limit_exceeded" and e.value.path == "/width"
    assert isinstance(e.value, shadepipe.ShadepipeError)
    # The stream is fine afterwards.
    assert png_size(client.render(SMALL)) == (48, 32)


def test_render_many_with_errors(client):
    scenes = [SMALL, dict(SMALL, msaa=3), SMALL]
    with pytest.raises(shadepipe.InvalidRequest) as e:
        client.render_many(scenes)
    assert e.value.path == "/msaa"
    out = client.render_many(scenes, return_exceptions=True)
    assert isinstance(out[1], shadepipe.InvalidRequest)
    assert out[0] == out[2] and png_size(out[0]) == (48, 32)


def test_timeout_is_typed_and_the_client_goes_on(shadepipe_bin):
    # Several seconds on llvmpipe (7.8M triangles; the near plane cuts the sphere open, so
    # that --cull-hidden leaves none of it out), far past the 3 s deadline.
    huge = {"width": 2048, "height": 2048, "msaa": 4, "camera": {"near": 2.5},
            "objects": [{"mesh": {"primitive": "sphere", "slices": 2800, "stacks": 1400}}]}
    with shadepipe.Client(shadepipe_bin, args=["--timeout-ms", "3000"]) as c:
        with pytest.raises(shadepipe.Timeout) as e:
            c.render(huge)
        assert e.value.code == "timeout"
        assert png_size(c.render(SMALL)) == (48, 32)


def test_compare_and_shader_errors(client):
    reply = client.compare(dict(SMALL, reference={"shading": "gouraud"}, heatmap=True))
    assert reply.header["verdict"] in ("pass", "warn", "fail")
    assert "rmse" in reply.header["metrics"]
    assert set(reply.images) == {"image", "heatmap"}
    assert png_size(reply.images["heatmap"]) == (48, 32)
    broken = {"vertex": "#version 330\nvoid main() { gl_Position = vec4(0); }",
              "fragment": "#version 330\nout vec4 c;\nvoid main() { c = vec4(1) oops; }"}
    with pytest.raises(shadepipe.ShaderCompileError) as e:
        client.render(dict(SMALL, shaders=broken))
    assert e.value.stage == "fragment" and e.value.errors[0]["line"] == 3
    assert e.value.path == "/shaders/fragment" and e.value.log


def test_error_classes_by_code():
    for code, cls in [("overloaded", shadepipe.Overloaded),
                      ("unauthorized", shadepipe.Unauthorized),
                      ("worker_crashed", shadepipe.WorkerCrashed),
                      ("timeout", shadepipe.Timeout),
                      ("invalid_json", shadepipe.InvalidRequest),
                      ("shader_compile", shadepipe.ShaderCompileError),
                      ("backend_unavailable", shadepipe.BackendUnavailable),
                      ("something_new", shadepipe.RenderFailed)]:
        err = shadepipe.error_from_reply({"id": 1, "ok": False,
                                          "error": {"code": code, "message": "m"}})
        assert type(err) is cls and err.code == code and err.path is None and err.id == 1


@pytest.fixture
def listening(shadepipe_bin, tmp_path):
    """A service on a Unix socket and a TCP port; yields their addresses."""
    proc = subprocess.Popen([shadepipe_bin, "serve", "--listen", f"unix:{tmp_path}/py.sock",
                             "--listen", "tcp:127.0.0.1:0", "--quiet"],
                            stdin=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    addresses = [proc.stderr.readline().split("listening on ")[1].strip() for _ in range(2)]
    yield addresses
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 0


def test_sockets(listening):
    for address in listening:
        with shadepipe.Client(address=address) as c:
            assert png_size(c.render(SMALL)) == (48, 32)
            assert len(c.render_many([SMALL] * 5)) == 5
            assert c.info()["workers"]


def test_token(shadepipe_bin, tmp_path):
    """A service with --auth-token-file: the right token renders, a wrong one or none is
    Unauthorized; on pipes a token is accepted and not needed."""
    (tmp_path / "token").write_text("py-s3cret\n")
    proc = subprocess.Popen([shadepipe_bin, "serve", "--listen", f"unix:{tmp_path}/tok.sock",
                             "--auth-token-file", str(tmp_path / "token"), "--quiet"],
                            stdin=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    address = proc.stderr.readline().split("listening on ")[1].strip()
    try:
        with shadepipe.Client(address=address, token="py-s3cret") as c:
            assert png_size(c.render(SMALL)) == (48, 32)
        with pytest.raises(shadepipe.Unauthorized) as e:
            shadepipe.Client(address=address, token="guess")
        assert e.value.code == "unauthorized"
        with shadepipe.Client(address=address) as c:
            with pytest.raises(shadepipe.Unauthorized):
                c.render(SMALL)
    finally:
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=60) == 0
    with shadepipe.Client(shadepipe_bin, token="anything") as c:
        assert png_size(c.render(SMALL)) == (48, 32)


def test_close_returns_exit_status(shadepipe_bin):
    c = shadepipe.Client(shadepipe_bin)
    c.render(SMALL)
    assert c.close() == 0


def test_missing_executable(monkeypatch):
    monkeypatch.delenv("SHADEPIPE_BIN", raising=False)
    monkeypatch.setenv("PATH", "/nonexistent")
    with pytest.raises(FileNotFoundError):
        shadepipe.Client()


def texture_png(width, height, rgba):
    """A width x height PNG of one RGBA colour, written here (zlib and struct)."""
    import zlib

    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data)))

    rows = b"".join(b"\0" + bytes(rgba) * width for _ in range(height))
    return (b"\x89PNG\r\n\x1a\n"
            + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


def test_render_many_takes_blobs(client):
    """Items may be (request, blobs) pairs; each blob goes with its own request."""
    scene = {"width": 16, "height": 16, "materials": {"m": {"texture": "t"}},
             "textures": {"t": {"blob": 0, "filter": "nearest"}},
             "objects": [{"material": "m", "mesh": {
                 "positions": [-1, -1, 0, 1, -1, 0, 0, 1, 0],
                 "texcoords": [0, 1, 1, 1, 0.5, 0]}}]}
    red, blue = texture_png(2, 2, (255, 0, 0, 255)), texture_png(2, 2, (0, 0, 255, 255))
    pngs = client.render_many([(scene, [red]), (scene, [blue]), (scene, [red])])
    assert pngs[0] == pngs[2] != pngs[1]
    assert pngs[1] == client.render(scene, [blue])


def test_send_raw_and_ping(client):
    """send_raw writes bytes as they are and returns the replies they get; a ping is
    answered by the supervisor."""
    info, bad = client.send_raw(b'{"op":"info","id":7}\nnot json\n', replies=2)
    assert info.ok and info.header["id"] == 7
    assert bad.header["error"]["code"] == "invalid_json"
    pong = client.ping()
    assert pong["pong"] is True and pong["workers"] == 1
