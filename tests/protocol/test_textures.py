"""Textures through the service (api/REQUEST.md, "Textures"): a PNG sent as a framed blob or
named as a file beneath --asset-root, what the reply says when it cannot apply, and the
typed errors of broken or oversized PNGs, after which the same worker goes on serving.

The PNGs are written here (zlib and struct); nothing is downloaded. Pixels of textured
renders are not asserted here: this file checks the request side of the protocol."""

import struct
import zlib

import wire


def png(width, height, rgba=(200, 120, 40, 255)):
    """A width x height PNG of one RGBA colour (colour type 6, 8 bits, filter 0 per row)."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(
            ">I", zlib.crc32(kind + data))

    rows = b"".join(b"\0" + bytes(rgba) * width for _ in range(height))
    return (b"\x89PNG\r\n\x1a\n"
            + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


def corrupt(data):
    """The same header, its image data overwritten: only decoding finds out."""
    return data[:33] + b"\x5a" * (len(data) - 33)


# One triangle with texture coordinates, its material reading texture "brick".
TRIANGLE = {"positions": [-1, -1, 0, 1, -1, 0, 0, 1, 0], "texcoords": [0, 1, 1, 1, 0.5, 0]}
SCENE = {"width": 32, "height": 32, "materials": {"wall": {"texture": "brick"}},
         "objects": [{"material": "wall", "mesh": TRIANGLE}]}


def textured(id_, texture, blobs=(), scene=SCENE):
    body = dict(scene, id=id_, textures={"brick": texture})
    if blobs:
        body["blobs"] = [len(b) for b in blobs]
    return wire.frame(body, blobs)


def worker_pid(reply):
    return reply.header["stats"]["worker_pid"]


def test_a_blob_texture_round_trips(serve):
    s = serve()
    r = s.call(textured("blob", {"blob": 0, "wrap": "clamp_to_edge", "filter": "nearest"},
                        [png(4, 4)]))
    assert r.ok, r.header
    assert r.id == "blob"
    assert wire.png_size(wire.image_of(r)) == (32, 32)
    assert not any("texture" in w for w in r.header.get("warnings", [])), r.header


def test_a_texture_that_cannot_apply_is_said_in_the_warnings(serve):
    s = serve()
    untextured = dict(SCENE, objects=[{"material": "wall"}])  # the default sphere: no texcoords
    r = s.call(textured("sphere", {"blob": 0}, [png(2, 2)], untextured))
    assert r.ok, r.header
    assert r.header["warnings"][0] == (
        'object 0 has material "wall" with the diffuse texture "brick", but its mesh has no '
        'texture coordinates: the texture is sampled at (0, 0) (after its transform), one '
        'colour for the whole object; give the mesh "texcoords"')


def test_broken_pngs_get_image_decode_and_the_worker_goes_on(serve):
    s = serve()
    first = s.call(textured("good", {"blob": 0}, [png(8, 8)]))
    assert first.ok, first.header
    pid = worker_pid(first)
    # Not a PNG at all: refused by the supervisor's check of the header.
    r = s.call(textured("jpeg", {"blob": 0}, [b"\xff\xd8\xff\xe0" + b"\0" * 60]))
    assert r.code == "image_decode", r.header
    assert r.header["error"]["path"] == "/textures/brick/blob"
    assert r.header["error"]["message"] == (
        "the texture of /textures/brick/blob is not a PNG image (it is a JPEG; only PNG is read)")
    # A sound header over corrupt data: the worker's decoder refuses it, at the same pointer.
    r = s.call(textured("corrupt", {"blob": 0}, [corrupt(png(8, 8))]))
    assert r.code == "image_decode", r.header
    assert r.id == "corrupt"
    assert r.header["error"]["path"] == "/textures/brick/blob"
    assert r.header["error"]["message"].startswith("the texture of /textures/brick/blob: ")
    after = s.call(textured("after", {"blob": 0}, [png(8, 8)]))
    assert after.ok and worker_pid(after) == pid, after.header


def test_texture_files_resolve_beneath_the_asset_root(serve, tmp_path):
    root = tmp_path / "root"
    (root / "img").mkdir(parents=True)
    (root / "img" / "brick.png").write_bytes(png(3, 5))
    (tmp_path / "secret.png").write_bytes(png(1, 1))
    s = serve("--asset-root", str(root))
    assert s.call(textured("file", {"file": "img/brick.png"})).ok
    for path, code in (("../secret.png", "asset_denied"), ("/etc/hostname", "asset_denied"),
                       ("img/none.png", "io_error")):
        r = s.call(textured(path, {"file": path}))
        assert r.code == code, (path, r.header)
        assert r.header["error"]["path"] == "/textures/brick/file"
    rootless = serve()
    r = rootless.call(textured("rootless", {"file": "img/brick.png"}))
    assert r.code == "asset_denied", r.header


def test_max_asset_bytes_bounds_the_decoded_textures(serve):
    big = png(64, 64)  # 16384 bytes of RGBA from a PNG of well under 1 KiB
    s = serve("--max-asset-bytes", str(64 * 64 * 4 - 1))
    r = s.call(textured("big", {"blob": 0}, [big]))
    assert r.code == "limit_exceeded", r.header
    assert r.header["error"]["path"] == "/textures/brick/blob"
    assert "--max-asset-bytes" in r.header["error"]["message"]
    roomy = serve("--max-asset-bytes", str(64 * 64 * 4))
    assert roomy.call(textured("fits", {"blob": 0}, [big])).ok
