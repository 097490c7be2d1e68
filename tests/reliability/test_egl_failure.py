"""EGL initialisation failing: libglvnd's libEGL finds no vendor library when
__EGL_VENDOR_LIBRARY_FILENAMES names only a file that does not exist (it then reads neither
/usr/share/glvnd/egl_vendor.d nor anything else), so every EGL display is missing its
extensions: EGL_EXT_device_enumeration for egl-device, EGL_MESA_platform_surfaceless for
egl-surfaceless. OSMesa is Mesa's own library, outside glvnd, and still works.

Then `--backend auto` must fall back to OSMesa and say so (info, the render summary, every
reply's "backend"), while naming an EGL backend must fail clearly: exit status 3 for the
one-shot commands, `backend_unavailable` replies from the service, which stays up."""

import json
import os
import subprocess

import pytest

from soak import verify_png
from wire import SMALL, frame, request

NO_EGL = {"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/egl_vendor.json"}


def run(bin_, *args, env=None, input_=None):
    full = dict(os.environ, **(env or {}))
    return subprocess.run([bin_, *args], env=full, input=input_, capture_output=True, timeout=120)


@pytest.fixture(scope="module")
def osmesa_compiled(shadepipe_bin):
    info = json.loads(run(shadepipe_bin, "info", env=NO_EGL).stdout)
    if not info.get("osmesa_compiled"):
        pytest.skip("this build has no OSMesa backend to fall back to")
    return True


def test_info_without_egl_falls_back_to_osmesa(shadepipe_bin, osmesa_compiled):
    normal = json.loads(run(shadepipe_bin, "info").stdout)
    assert normal["backend"].startswith("egl"), normal  # EGL works here without the trick
    assert normal["egl_devices"]
    p = run(shadepipe_bin, "info", env=NO_EGL)
    assert p.returncode == 0, p.stderr
    info = json.loads(p.stdout)
    assert info["backend"] == "osmesa" and info["egl_devices"] == []


def test_render_auto_falls_back_and_names_the_backend(shadepipe_bin, osmesa_compiled, tmp_path):
    out = tmp_path / "fallback.png"
    p = run(shadepipe_bin, "render", "-o", str(out), env=NO_EGL)
    assert p.returncode == 0, p.stderr
    assert b"with backend osmesa" in p.stderr
    assert verify_png(out.read_bytes()) == (512, 512)  # the default scene
    # The image is the one OSMesa draws when asked for by name, byte for byte.
    named = tmp_path / "named.png"
    assert run(shadepipe_bin, "render", "--backend", "osmesa", "-o", str(named)).returncode == 0
    assert out.read_bytes() == named.read_bytes()


@pytest.mark.parametrize("backend,missing", [("egl-surfaceless", "EGL_MESA_platform_surfaceless"),
                                             ("egl-device", "EGL_EXT_device_enumeration")])
def test_a_named_egl_backend_fails_with_exit_status_3(shadepipe_bin, tmp_path, backend, missing):
    out = tmp_path / "never.png"
    p = run(shadepipe_bin, "render", "--backend", backend, "-o", str(out), env=NO_EGL)
    assert p.returncode == 3, (p.returncode, p.stderr)
    assert backend.encode() in p.stderr and missing.encode() in p.stderr, p.stderr
    assert not out.exists()
    p = run(shadepipe_bin, "info", "--backend", backend, env=NO_EGL)
    assert p.returncode == 3
    assert missing in json.loads(p.stdout)["error"]


def test_serve_auto_falls_back_and_every_reply_says_osmesa(serve, osmesa_compiled):
    s = serve("--workers", "2", env=NO_EGL)
    info = s.info()
    assert info["backend"] == "osmesa"
    s.send(b"".join(request(i) for i in range(6)))
    for r in s.replies(6):
        assert r.ok and r.header["backend"] == "osmesa"
        assert verify_png(r.blobs[0], 64, 64)
    s.close_stdin()
    assert s.wait() == 0


def test_serve_with_a_named_egl_backend_answers_backend_unavailable(serve):
    s = serve("--backend", "egl-surfaceless", env=NO_EGL)
    s.send(request(1) + frame({"op": "info", "id": 2}) + frame({"id": 3, "shineness": 1}) +
           request(4, dict(SMALL, output={"encoding": "base64"})))
    r1, r2, r3, r4 = s.replies(4)
    for r in (r1, r2, r4):
        assert r.code == "backend_unavailable", r.header
        assert "EGL_MESA_platform_surfaceless" in r.header["error"]["message"]
    assert r3.code == "invalid_request"  # validation needs no context: still the real error
    assert [r.id for r in (r1, r2, r3, r4)] == [1, 2, 3, 4]
    s.close_stdin()
    assert s.wait() == 0, s.stderr()  # the service itself did not fail
    assert "could not start" in s.stderr()
