"""glTF through the service: assets as blobs and as files beneath --asset-root render like the
same scene given inline, and the hostile vectors of the glTF issue are answered with typed
errors while the same worker goes on serving.

The assets are built here, byte by byte (nothing is downloaded)."""

import json
import struct

import wire

# A unit cube, 24 vertices (4 per face, so each face has its own normal), 36 indices.
_FACES = [((1, 0, 0), (0, 1, 0)), ((-1, 0, 0), (0, 1, 0)), ((0, 1, 0), (0, 0, 1)),
          ((0, -1, 0), (0, 0, 1)), ((0, 0, 1), (0, 1, 0)), ((0, 0, -1), (0, 1, 0))]


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def cube_arrays():
    positions, normals, indices = [], [], []
    for n, up in _FACES:
        side = _cross(up, n)
        base = len(positions) // 3
        for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            positions += [0.5 * (n[k] + su * side[k] + sv * up[k]) for k in range(3)]
            normals += list(n)
        indices += [base, base + 1, base + 2, base, base + 2, base + 3]
    return positions, normals, indices


def cube_document(buffer_uri=None):
    """(glTF JSON dict, BIN bytes) of the cube; buffer 0 is the GLB's BIN chunk unless a URI
    is given."""
    positions, normals, indices = cube_arrays()
    pos = struct.pack(f"<{len(positions)}f", *positions)
    nor = struct.pack(f"<{len(normals)}f", *normals)
    idx = struct.pack(f"<{len(indices)}H", *indices)
    binary = pos + nor + idx
    buffer = {"byteLength": len(binary)}
    if buffer_uri is not None:
        buffer["uri"] = buffer_uri
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": "box"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2,
                                    "material": 0}]}],
        "materials": [{"name": "grey", "pbrMetallicRoughness": {
            "baseColorFactor": [0.8, 0.3, 0.2, 1], "metallicFactor": 0, "roughnessFactor": 0.5}}],
        "buffers": [buffer],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(pos), "target": 34962},
            {"buffer": 0, "byteOffset": len(pos), "byteLength": len(nor), "target": 34962},
            {"buffer": 0, "byteOffset": len(pos) + len(nor), "byteLength": len(idx),
             "target": 34963}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 24, "type": "VEC3",
             "min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]},
            {"bufferView": 1, "componentType": 5126, "count": 24, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5123, "count": 36, "type": "SCALAR"}],
    }
    return doc, binary


def glb(doc, binary=b""):
    def padded(data, pad):
        return data + pad * (-len(data) % 4)

    text = padded(json.dumps(doc).encode(), b" ")
    chunks = struct.pack("<II", len(text), 0x4E4F534A) + text
    if binary:
        binary = padded(binary, b"\0")
        chunks += struct.pack("<II", len(binary), 0x004E4942) + binary
    return b"glTF" + struct.pack("<II", 2, 12 + len(chunks)) + chunks


SCENE = {"width": 96, "height": 96,
         "camera": {"eye": [1.6, 1.3, 2.4], "target": [0, 0, 0]},
         "lights": [{"position": [2, 3, 4, 1]}]}

# The material the glTF one maps onto (api/REQUEST.md, glTF materials), given inline.
INLINE = dict(SCENE, materials={"grey": {
    "diffuse": [0.8, 0.3, 0.2, 1], "ambient": [0.8, 0.3, 0.2], "specular": [0.04, 0.04, 0.04],
    "shininess": 30}})


def gltf_request(id_, mesh, blobs=()):
    body = dict(SCENE, id=id_, objects=[{"name": "cube", "mesh": {"gltf": mesh}}])
    if blobs:
        body["blobs"] = [len(b) for b in blobs]
    return wire.frame(body, blobs)


def worker_pid(reply):
    return reply.header["stats"]["worker_pid"]


def test_blob_and_file_assets_render_like_the_inline_cube(serve, tmp_path):
    doc, binary = cube_document()
    asset = glb(doc, binary)
    root = tmp_path / "assets"
    (root / "models").mkdir(parents=True)
    (root / "models" / "cube.glb").write_bytes(asset)
    gdoc, gbin = cube_document("cube.bin")
    (root / "models" / "cube.gltf").write_text(json.dumps(gdoc))
    (root / "models" / "cube.bin").write_bytes(gbin)

    s = serve("--asset-root", str(root))
    from_blob = s.call(gltf_request("blob", {"blob": 0}, [asset]))
    from_glb = s.call(gltf_request("glb", {"file": "models/cube.glb"}))
    from_gltf = s.call(gltf_request("gltf", {"file": "models/cube.gltf"}))
    for r in (from_blob, from_glb, from_gltf):
        assert r.ok, r.header

    positions, normals, indices = cube_arrays()
    grey = {"name": "cube", "material": "grey",
            "mesh": {"positions": positions, "normals": normals, "indices": indices}}
    inline = s.call(wire.frame(dict(INLINE, id="inline", objects=[grey])))
    assert inline.ok, inline.header
    # The same triangles, the same material: the same pixels, hence the same PNG bytes.
    expected = wire.image_of(inline)
    for r in (from_blob, from_glb, from_gltf):
        assert wire.image_of(r) == expected, r.id


def png_bytes(width, height, rgba):
    """An 8-bit RGBA PNG of `rgba` (one tuple per pixel, rows top first), filter none."""
    import zlib

    def chunk(kind, body):
        return (struct.pack(">I", len(body)) + kind + body
                + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))

    rows = b"".join(b"\0" + bytes(c for px in rgba[y * width:(y + 1) * width] for c in px)
                    for y in range(height))
    header = struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows))
            + chunk(b"IEND", b""))


def test_textures_are_checked_by_the_supervisor_and_warnings_reach_the_reply(serve):
    """A textured asset renders (its image decoded by the worker only); what it leaves out is
    in the reply's warnings; a texture past the limit is refused before any worker."""
    doc, binary = cube_document()
    image = png_bytes(2, 2, [(255, 0, 0, 255)] * 4)
    doc["bufferViews"].append({"buffer": 0, "byteOffset": len(binary), "byteLength": len(image)})
    binary += image
    doc["buffers"][0]["byteLength"] = len(binary)
    doc["images"] = [{"bufferView": 3, "mimeType": "image/png"}]
    doc["textures"] = [{"source": 0}]
    doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
    doc["materials"][0]["normalTexture"] = {"index": 0}
    asset = glb(doc, binary)
    s = serve()
    r = s.call(gltf_request("tex", {"blob": 0}, [asset]))
    assert r.ok, r.header
    assert ('object "cube" (/objects/0): glTF /materials/0/normalTexture: the texture is not '
            "applied (only base colour textures are drawn)") in r.header["warnings"]
    assert ('object "cube" (/objects/0): glTF /meshes/0/primitives/0/attributes: the primitive '
            "has no TEXCOORD_0, so its material's base colour texture cannot be mapped onto "
            "it") in r.header["warnings"]
    pid = worker_pid(r)

    huge = bytearray(image)
    huge[16:24] = struct.pack(">II", 65536, 65536)  # 16 GiB decoded, by its header
    big = glb(doc, binary[:-len(image)] + bytes(huge))
    refused = s.call(gltf_request("huge", {"blob": 0}, [big]))
    assert not refused.ok
    assert refused.header["error"]["code"] == "limit_exceeded"
    assert "/images/0: the image is 65536 x 65536" in refused.header["error"]["message"]
    again = s.call(gltf_request("again", {"blob": 0}, [asset]))
    assert again.ok and worker_pid(again) == pid


def test_render_command_takes_an_asset_root(shadepipe_bin, tmp_path):
    import subprocess

    doc, binary = cube_document()
    (tmp_path / "cube.glb").write_bytes(glb(doc, binary))
    request = tmp_path / "r.json"
    request.write_text(json.dumps(dict(SCENE, objects=[{"mesh": {"gltf": {"file": "cube.glb"}}}])))
    out = tmp_path / "out.png"
    ok = subprocess.run([shadepipe_bin, "render", str(request), "-o", str(out), "--asset-root",
                         str(tmp_path)], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    assert wire.png_size(out.read_bytes()) == (96, 96)
    denied = subprocess.run([shadepipe_bin, "render", str(request), "-o", str(out)],
                            capture_output=True, text=True)
    assert denied.returncode == 1, denied.stderr  # an invalid request
    assert "asset_denied" in denied.stderr


def png_pixels(data):
    """(width, height, rows of RGBA tuples) of an 8-bit RGB or RGBA PNG, as shadepipe writes
    them (any of the five row filters)."""
    import zlib

    pos, idat, width, height, channels = 8, b"", 0, 0, 4
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and colour in (2, 6)
            channels = 3 if colour == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride = width * channels
    rows, previous = [], bytearray(stride)
    for y in range(height):
        kind = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b = previous[i]
            c = previous[i - channels] if i >= channels else 0
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        pixels = [tuple(line[x * channels:(x + 1) * channels]) for x in range(width)]
        rows.append([p if channels == 4 else p + (255,) for p in pixels])
        previous = line
    return width, height, rows


def test_render_command_renders_a_model_file_framed(shadepipe_bin, tmp_path):
    """`shadepipe render MODEL.glb` draws the model alone: fitted, lit by the headlight, what
    it leaves out said on stderr; a .gltf finds its buffer beside it."""
    import subprocess

    doc, binary = cube_document()
    doc["animations"] = [{"channels": [], "samplers": []}]
    (tmp_path / "cube.glb").write_bytes(glb(doc, binary))
    out = tmp_path / "out.png"
    ran = subprocess.run([shadepipe_bin, "render", str(tmp_path / "cube.glb"), "-o", str(out)],
                         capture_output=True, text=True)
    assert ran.returncode == 0, ran.stderr
    assert ("warning: glTF /animations/0: animations are not played; the asset is drawn in its "
            "rest pose\n") in ran.stderr
    width, height, rows = png_pixels(out.read_bytes())
    assert (width, height) == (512, 512)
    lit = [(x, y) for y in range(0, 512, 2) for x in range(0, 512, 2) if max(rows[y][x][:3]) > 0]
    xs, ys = [p[0] for p in lit], [p[1] for p in lit]
    # Framed: the cube reaches the 1/1.1 margin on one side at least, and stays inside it.
    assert min(xs) >= 20 and max(xs) <= 492 and min(ys) >= 20 and max(ys) <= 492
    assert max(xs) - min(xs) > 380 or max(ys) - min(ys) > 380
    # The three faces the raised three-quarter view sees are all lit, the top the most.
    top, front, right = rows[130][240], rows[330][170], rows[300][380]
    assert top[0] > front[0] > right[0] > 40, (top, front, right)

    models = tmp_path / "models"
    models.mkdir()
    doc, binary = cube_document("cube.bin")
    (models / "cube.bin").write_bytes(binary)
    (models / "cube.gltf").write_text(json.dumps(doc))
    for extra in ([], ["--asset-root", str(tmp_path)]):
        ran = subprocess.run([shadepipe_bin, "render", str(models / "cube.gltf"), "-o", str(out),
                              "--quiet"] + extra, capture_output=True, text=True)
        assert ran.returncode == 0, ran.stderr
        assert png_pixels(out.read_bytes())[2] == rows
    outside = subprocess.run([shadepipe_bin, "render", str(models / "cube.gltf"), "-o", str(out),
                              "--asset-root", str(tmp_path / "elsewhere")],
                             capture_output=True, text=True)
    assert outside.returncode != 0
    assert "asset_denied" in outside.stderr and "not beneath --asset-root" in outside.stderr


def _hostile_blobs():
    """(name, asset bytes, expected code, expected glTF pointer in the message or None)."""
    doc, binary = cube_document()

    def edited(edit):
        d = json.loads(json.dumps(doc))
        edit(d)
        return glb(d, binary)

    def escaping(uri):
        d, b = cube_document(uri)
        return json.dumps(d).encode()

    deep = b'{"asset": {"version": "2.0", "extras": ' + b"[" * 20000 + b"]" * 20000 + b"}}"
    cases = [
        ("dotdot", escaping("../secret.bin"), "asset_denied", "/buffers/0/uri"),
        ("percent", escaping("%2e%2e/secret.bin"), "asset_denied", "/buffers/0/uri"),
        ("deep_dotdot", escaping("../../../../etc/hostname"), "asset_denied", "/buffers/0/uri"),
        ("absolute", escaping("/etc/hostname"), "asset_denied", "/buffers/0/uri"),
        ("file_scheme", escaping("file:///etc/hostname"), "asset_denied", "/buffers/0/uri"),
        ("image_offset", edited(lambda d: (
            d["bufferViews"].append({"buffer": 0, "byteOffset": 1000000000, "byteLength": 16}),
            d.__setitem__("images", [{"bufferView": 3, "mimeType": "image/png"}]))),
         "invalid_gltf", "/bufferViews/3/byteOffset"),
        ("accessor_past_buffer", edited(lambda d: d["accessors"][0].__setitem__("count", 1000)),
         "invalid_gltf", "/accessors/0"),
        ("index_past_vertices", edited(lambda d: d["accessors"][1].__setitem__("count", 2)),
         "invalid_gltf", None),
        ("deep_extras", deep, "invalid_gltf", None),
        ("truncated_glb", glb(doc, binary)[:-7], "invalid_gltf", None),
        ("not_gltf", b"\x89PNG\r\n\x1a\n" + b"\0" * 64, "invalid_gltf", None),
    ]
    return cases


def test_hostile_assets_get_typed_errors_and_the_worker_goes_on(serve, tmp_path):
    root = tmp_path / "root"
    root.mkdir()
    (tmp_path / "secret.bin").write_bytes(b"\1" * 4096)
    s = serve("--asset-root", str(root))
    first = s.call(wire.request("warm"))
    assert first.ok
    pid = worker_pid(first)
    for name, asset, code, pointer in _hostile_blobs():
        r = s.call(gltf_request(name, {"blob": 0}, [asset]))
        assert r.code == code, (name, r.header)
        assert r.header["error"]["path"] == "/objects/0/mesh/gltf/blob", name
        if pointer:
            assert pointer in r.header["error"]["message"], (name, r.header)
        after = s.call(wire.request(name + "_next"))
        assert after.ok and worker_pid(after) == pid, name
    # Images are never decoded: "." (tinygltf read the directory and threw bad_alloc) renders.
    doc, binary = cube_document()
    doc["images"] = [{"uri": "."}]
    r = s.call(gltf_request("image_dot", {"blob": 0}, [glb(doc, binary)]))
    assert r.ok, r.header
    # File references leaving the root, and no root at all.
    for path in ("../secret.bin", "sub/../../secret.bin", "/etc/hostname", "."):
        r = s.call(gltf_request("file", {"file": path}))
        assert r.code == "asset_denied", (path, r.header)
        assert r.header["error"]["path"] == "/objects/0/mesh/gltf/file"
    rootless = serve()
    r = rootless.call(gltf_request("rootless", {"file": "cube.glb"}))
    assert r.code == "asset_denied"
    assert s.call(wire.request("last")).ok


def test_max_asset_bytes_flag_bounds_blobs_and_files(serve, tmp_path):
    doc, binary = cube_document()
    asset = glb(doc, binary)
    (tmp_path / "cube.glb").write_bytes(asset)
    s = serve("--asset-root", str(tmp_path), "--max-asset-bytes", str(len(asset) - 1))
    for mesh, blobs in (({"blob": 0}, [asset]), ({"file": "cube.glb"}, [])):
        r = s.call(gltf_request("big", mesh, blobs))
        assert r.code == "limit_exceeded", r.header
        assert "--max-asset-bytes" in r.header["error"]["message"]
    roomy = serve("--asset-root", str(tmp_path), "--max-asset-bytes", str(len(asset)))
    assert roomy.call(gltf_request("fits", {"file": "cube.glb"})).ok
    assert roomy.info()["limits"]["max_asset_bytes"] == len(asset)
