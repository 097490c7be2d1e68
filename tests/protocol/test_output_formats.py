"""EXR and TIFF output and stored reference images through the service (api/REQUEST.md,
"EXR, TIFF and depth"; api/COMPARE.md): the reply names the format, OpenImageIO is mapped
only by the worker that needed it (never by the supervisor, not by a worker that served
PNG only), and it loads inside the default sandbox. Skips when the build has no
OpenImageIO module, after checking that such a build answers unsupported_format."""

import struct

import pytest

import wire

EXR_MAGIC = b"\x76\x2f\x31\x01"
SMALL = {"width": 32, "height": 24, "msaa": 1}


def maps_oiio(pid: int) -> bool:
    with open(f"/proc/{pid}/maps") as f:
        return "libOpenImageIO" in f.read()


def worker_of(reply) -> int:
    return reply.header["stats"]["worker_pid"]


@pytest.fixture
def service(serve):
    s = serve("--quiet", "--workers", "1")
    reply = s.call(wire.request("probe", SMALL, output={"format": "exr"}))
    if not reply.ok:
        assert reply.code == "unsupported_format"
        assert reply.header["error"]["path"] == "/output/format"
        pytest.skip("this build has no OpenImageIO module: " + reply.header["error"]["message"])
    return s


def test_openimageio_is_loaded_only_where_needed(serve):
    s = serve("--quiet", "--workers", "1")
    png = s.call(wire.request("png", SMALL))
    assert png.ok
    worker = worker_of(png)
    assert not maps_oiio(worker), "a PNG-only worker maps OpenImageIO"
    exr = s.call(wire.request("exr", SMALL, output={"format": "exr"}))
    if not exr.ok:
        assert exr.code == "unsupported_format"
        pytest.skip("this build has no OpenImageIO module")
    # The same (sandboxed) worker loaded the module on demand; the supervisor never does.
    assert worker_of(exr) == worker
    assert maps_oiio(worker)
    assert not maps_oiio(s.proc.pid)


def test_exr_and_tiff_replies_say_their_format(service):
    exr = service.call(wire.request("exr", SMALL, output={"format": "exr", "depth": True}))
    assert exr.ok, exr.header
    assert exr.header["format"] == "exr"
    assert exr.header["blobs"][0]["type"] == "image/x-exr"
    assert exr.blobs[0][:4] == EXR_MAGIC
    assert b"Z\x00\x02\x00\x00\x00" in exr.blobs[0]  # a float Z channel in the header
    tiff = service.call(wire.request("tiff", SMALL, output={"format": "tiff",
                                                            "encoding": "base64"}))
    assert tiff.ok, tiff.header
    assert tiff.header["format"] == "tiff" and tiff.header["image"]["type"] == "image/tiff"
    png = service.call(wire.request("png", SMALL))
    assert "format" not in png.header and png.header["blobs"][0]["type"] == "image/png"


def test_compare_against_a_stored_exr_reference(service):
    truth = service.call(wire.request("truth", SMALL, backend="reference",
                                      output={"format": "exr", "precision": "float"}))
    assert truth.ok, truth.header
    exr = truth.blobs[0]
    request = dict(SMALL, id="cmp", op="compare", backend="reference", blobs=[len(exr)],
                   output={"format": "exr", "precision": "float"}, reference_image=True,
                   reference={"image": {"blob": 0}})
    same = service.call(wire.frame(request, [exr]))
    assert same.ok, same.header
    # The candidate's float64 values against their float rounding in the file.
    assert same.header["verdict"] == "pass" and same.header["metrics"]["max_error"] < 1e-6
    types = {b["name"]: b["type"] for b in same.header["blobs"]}
    assert types == {"image": "image/x-exr", "reference": "image/x-exr"}
    assert same.blobs[1] == exr  # the stored reference comes back as it was sent

    # Hostile references: a TIFF cut short, and one whose header claims 2^31 - 1 columns.
    tiff = service.call(wire.request("tiff", SMALL, output={"format": "tiff"})).blobs[0]
    wide = bytearray(tiff)
    (ifd,) = struct.unpack("<I", wide[4:8])
    (count,) = struct.unpack("<H", wide[ifd:ifd + 2])
    for k in range(count):
        entry = ifd + 2 + 12 * k
        tag, kind = struct.unpack("<HH", wide[entry:entry + 4])
        if tag == 256:  # ImageWidth
            wide[entry + 2:entry + 12] = struct.pack("<HII", 4, 1, 2**31 - 1)
    for bad, code in ((tiff[: len(tiff) // 2], "image_decode"), (bytes(wide), None)):
        request = dict(SMALL, id="bad", op="compare", blobs=[len(bad)],
                       output={"format": "tiff"}, reference={"image": {"blob": 0}})
        reply = service.call(wire.frame(request, [bad]))
        assert not reply.ok
        assert reply.header["error"]["path"] == "/reference/image/blob"
        if code:
            assert reply.code == code, reply.header
        else:  # refused before decoding, as larger than the candidate could ever be
            assert reply.code in ("invalid_request", "image_decode"), reply.header
