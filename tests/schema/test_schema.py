"""api/schema/request.schema.json: the examples and a set of requests against the schema.

The schema is the protocol's source of truth, so these tests keep it honest in both
directions: every ready request in examples/ (and the canonical benchmark scenes of bench/scenes/) must pass, and
requests the server rejects for a reason the schema can express must fail it, unknown fields
at every level above all. Run with the system interpreter (Debian's python3-jsonschema):

    /usr/bin/python3 -m pytest tests/schema
"""

import copy
import json
import pathlib
import re

import jsonschema
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCHEMA_PATH = ROOT / "api" / "schema" / "request.schema.json"
REQUEST_DOC = ROOT / "api" / "REQUEST.md"
EXAMPLES = sorted((ROOT / "examples").glob("*.json"))
CANONICAL_SCENES = sorted((ROOT / "bench" / "scenes").glob("*.json"))


@pytest.fixture(scope="module")
def schema():
    return json.loads(SCHEMA_PATH.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def validator(schema):
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def errors(validator, request):
    return list(validator.iter_errors(request))


def test_schema_is_valid_draft_2020_12(schema):
    jsonschema.Draft202012Validator.check_schema(schema)


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_examples_validate(validator, path):
    request = json.loads(path.read_text(encoding="utf-8"))
    assert errors(validator, request) == []


def test_canonical_scenes_are_in_the_repository():
    assert [p.name for p in CANONICAL_SCENES] == ["s1.json", "s2.json"]


@pytest.mark.parametrize("path", CANONICAL_SCENES, ids=lambda p: p.name)
def test_canonical_scenes_validate(validator, path):
    request = json.loads(path.read_text(encoding="utf-8"))
    assert errors(validator, request) == []


FULL = {
    "id": "client-1",
    "op": "render",
    "width": 512,
    "height": 256,
    "background": [0, 0, 0, 1],
    "camera": {
        "projection": "perspective",
        "eye": [0, 0, 3],
        "target": [0, 0, 0],
        "up": [0, 1, 0],
        "fov_y_deg": 45,
        "ortho_height": 2,
        "near": 0.1,
        "far": 100,
    },
    "shading": "phong",
    "reflection": "blinn-phong",
    "polygon_mode": "fill",
    "line_width": 1,
    "point_size": 1,
    "msaa": 4,
    "global_ambient": [0, 0, 0],
    "exposure": 1.5,
    "textures": {
        "brick": {"blob": 1, "wrap": "repeat", "wrap_s": "clamp_to_edge",
                  "wrap_t": "mirrored_repeat", "filter": "linear", "mag_filter": "nearest",
                  "min_filter": "linear", "mipmaps": False},
        "material.diffuse": {"file": "img/wood.png"},
        "uTex[1]": {"blob": 0},
    },
    "lights": [
        {
            "position": [2, 2, 2, 1],
            "space": "world",
            "ambient": [0.2, 0.2, 0.2],
            "diffuse": [1, 1, 1],
            "specular": [1, 1, 1],
            "attenuation": [1, 0, 0],
            "spot": {"direction": [-1, -1, -1], "cutoff_deg": 20, "exponent": 8},
        },
        {"position": [0, 0, 1, 0], "space": "view"},
        {"position": [0, 1, 0, 1], "space": "object:ball"},
    ],
    "materials": {
        "red": {
            "ambient": [0.2, 0.2, 0.2],
            "diffuse": [0.8, 0.3, 0.3, 1],
            "specular": [1, 1, 1],
            "shininess": 32,
            "emission": [0, 0, 0],
            "texture": "brick",
            "texture_transform": {"offset": [0, 1], "rotation": 1.5708, "scale": [0.5, 0.5]},
        }
    },
    "objects": [
        {
            "name": "ball",
            "mesh": {"primitive": "sphere", "radius": 1, "slices": 64, "stacks": 32},
            "material": "red",
            "transform": {
                "translate": [0, 0, 0],
                "rotate": {"axis": [0, 1, 0], "deg": 0},
                "scale": [1, 1, 1],
            },
            "polygon_mode": "line",
            "shading": "flat",
        },
        {"name": "box", "mesh": {"primitive": "cube", "size": 2}},
        {"mesh": {"primitive": "plane", "size": 4, "subdivisions": 3}},
        {
            "mesh": {
                "primitive": "torus",
                "major_radius": 1,
                "minor_radius": 0.25,
                "slices": 48,
                "stacks": 24,
            }
        },
        {
            "mesh": {
                "positions": [0, 0, 0, 1, 0, 0, 0, 1, 0],
                "normals": [0, 0, 1, 0, 0, 1, 0, 0, 1],
                "indices": [0, 1, 2],
                "colors": [1, 0, 0, 0, 1, 0, 0, 0, 1],
                "texcoords": [0, 0, 1, 0, 0, 1],
            },
            "transform": {"matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]},
        },
    ],
    "output": {"format": "png", "compression": 6, "filter": "adaptive", "encoding": "base64"},
    "backend": "reference",
    "blobs": [0, 12],
}

VALID = [
    {},
    {"op": "info"},
    {"id": 7},
    {"id": None},
    {"width": 64.0},
    {"lights": []},
    {"objects": []},
    {"background": [0.1, 0.2, 0.3]},
    {"output": {"compression": "fast"}},
    {"output": {"compression": 0}},
    {"objects": [{"mesh": {}}]},
    {"objects": [{"mesh": {"radius": 2}}]},
    {"objects": [{"mesh": {"positions": [0, 0, 0, 1, 0, 0, 0, 1, 0]}}]},
    {"lights": [{"position": [1, 2, 3, -2]}]},
    {"lights": [{"spot": {}}]},
    {"camera": {"projection": "orthographic", "ortho_height": 5}},
    {"materials": {"default": {"shininess": 0}}},
    {"materials": {"m": {"texture": None}}},
    {"camera": {"fit": True, "eye": [1, 1, 1], "ortho_height": 3}},
    {"camera": {"fit": True, "projection": "orthographic"}},
    {"camera": {"fit": False, "near": 1, "far": 10}},
    {"objects": [{"mesh": {"positions": [0, 0, 0, 1, 0, 0], "topology": "lines"}}]},
    {"objects": [{"mesh": {"positions": [0, 0, 0], "topology": "points", "indices": [0],
                           "colors": [0.5, 0.5, 0.5, 1]}}]},
    {"exposure": 0},
    {"op": "compare", "shaders": {"vertex": "v", "fragment": "f", "uniforms": {"uS": {"a": [1, 2]}},
                                  "attributes": {"position": "inPos"}},
     "reference": {"shaders": None, "shading": "phong"},
     "tolerance": {"fail": 0.02, "fail_percent": 0.1, "shift": 1, "alpha": False},
     "heatmap": {"scale": 0.25}, "reference_image": True,
     "objects": [{"shaders": {"vertex": "v", "fragment": "f"}}]},
    FULL,
]


@pytest.mark.parametrize("request_", VALID, ids=lambda r: json.dumps(r)[:60])
def test_valid_requests(validator, request_):
    assert errors(validator, request_) == []


INVALID = {
    # unknown fields, at every level
    "top": {"widht": 5},
    "camera": {"camera": {"fovy": 30}},
    "light": {"lights": [{"postion": [0, 0, 1, 0]}]},
    "spot": {"lights": [{"spot": {"cutoff": 20}}]},
    "material": {"materials": {"red": {"shineness": 32}}},
    "object": {"objects": [{"nmae": "x"}]},
    "sphere": {"objects": [{"mesh": {"primitive": "sphere", "size": 1}}]},
    "cube": {"objects": [{"mesh": {"primitive": "cube", "radius": 1}}]},
    "plane": {"objects": [{"mesh": {"primitive": "plane", "slices": 3}}]},
    "torus": {"objects": [{"mesh": {"primitive": "torus", "radius": 1}}]},
    "inline": {"objects": [{"mesh": {"positions": [0, 0, 0], "uvs": [0, 0]}}]},
    "transform": {"objects": [{"transform": {"translation": [0, 0, 0]}}]},
    "rotate": {"objects": [{"transform": {"rotate": {"angle": 5}}}]},
    "output": {"output": {"level": 3}},
    "texture": {"textures": {"t": {"blob": 0, "wrapmode": "repeat"}}},
    "texture transform": {"materials": {"m": {"texture_transform": {"rotate": 1}}}},
    # types and lengths
    "width string": {"width": "512"},
    "width fraction": {"width": 64.5},
    "width zero": {"width": 0},
    "eye length": {"camera": {"eye": [0, 3]}},
    "position length": {"lights": [{"position": [1, 1, 1]}]},
    "background length": {"background": [0, 0, 0, 1, 1]},
    "id object": {"id": {"a": 1}},
    "blobs negative": {"blobs": [-1]},
    # ranges
    "negative colour": {"materials": {"m": {"ambient": [0, -1, 0]}}},
    "alpha above 1": {"materials": {"m": {"diffuse": [0, 0, 0, 2]}}},
    "negative shininess": {"materials": {"m": {"shininess": -1}}},
    "negative attenuation": {"lights": [{"attenuation": [1, -1, 0]}]},
    "zero attenuation": {"lights": [{"attenuation": [0, 0, 0]}]},
    "zero parallel direction": {"lights": [{"position": [0, 0, 0, 0]}]},
    "spot on parallel light": {"lights": [{"position": [0, 0, 1, 0], "spot": {}}]},
    "cutoff above 90": {"lights": [{"spot": {"cutoff_deg": 91}}]},
    "negative exponent": {"lights": [{"spot": {"exponent": -1}}]},
    "zero spot direction": {"lights": [{"spot": {"direction": [0, 0, 0]}}]},
    "near zero": {"camera": {"near": 0}},
    "fov 180": {"camera": {"fov_y_deg": 180}},
    "ortho height zero": {"camera": {"ortho_height": 0}},
    "zero up": {"camera": {"up": [0, 0, 0]}},
    "msaa 3": {"msaa": 3},
    "line width zero": {"line_width": 0},
    "compression 13": {"output": {"compression": 13}},
    "compression fastest": {"output": {"compression": "fastest"}},
    "slices 2": {"objects": [{"mesh": {"slices": 2}}]},
    "radius zero": {"objects": [{"mesh": {"radius": 0}}]},
    "zero scale": {"objects": [{"transform": {"scale": [1, 0, 1]}}]},
    "negative index": {"objects": [{"mesh": {"positions": [0, 0, 0], "indices": [0, 0, -1]}}]},
    "matrix and translate": {
        "objects": [
            {
                "transform": {
                    "translate": [1, 0, 0],
                    "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1],
                }
            }
        ]
    },
    "empty object name": {"objects": [{"name": ""}]},
    "empty material name": {"materials": {"": {}}},
    # enumerations
    "shading typo": {"shading": "phonng"},
    "reflection typo": {"reflection": "blinn_phong"},
    "polygon mode typo": {"polygon_mode": "lines"},
    "projection typo": {"camera": {"projection": "ortho"}},
    "op typo": {"op": "comapre"},
    "tolerance outside compare fields": {"tolerance": {"failpercent": 1}},
    "shaders without fragment": {"shaders": {"vertex": "void main() {}"}},
    "format jpeg": {"output": {"format": "jpeg"}},
    "filter sub": {"output": {"filter": "sub"}},
    "encoding hex": {"output": {"encoding": "hex"}},
    "backend gpu": {"backend": "gpu"},
    "space typo": {"lights": [{"space": "wrld"}]},
    "space no name": {"lights": [{"space": "object:"}]},
    "primitive cylinder": {"objects": [{"mesh": {"primitive": "cylinder"}}]},
    "gltf blob and file": {"objects": [{"mesh": {"gltf": {"blob": 0, "file": "a.glb"}}}]},
    "gltf no source": {"objects": [{"mesh": {"gltf": {}}}]},
    "gltf scene negative": {"objects": [{"mesh": {"gltf": {"blob": 0}, "scene": -1}}]},
    "not an object": [],
    # textures, exposure, fit, topologies
    "texture name with a dot at the end": {"textures": {"a.": {"blob": 0}}},
    "texture name not an identifier": {"textures": {"brick-wall.png": {"blob": 0}}},
    "texture name gl_": {"textures": {"gl_Tex": {"blob": 0}}},
    "texture blob and file": {"textures": {"t": {"blob": 0, "file": "a.png"}}},
    "texture no source": {"textures": {"t": {"wrap": "repeat"}}},
    "texture wrap typo": {"textures": {"t": {"blob": 0, "wrap": "clamp"}}},
    "texture filter typo": {"textures": {"t": {"blob": 0, "min_filter": "bilinear"}}},
    "texture mipmaps not boolean": {"textures": {"t": {"blob": 0, "mipmaps": 1}}},
    "material texture number": {"materials": {"m": {"texture": 0}}},
    "texture offset length": {"materials": {"m": {"texture_transform": {"offset": [1]}}}},
    "exposure negative": {"exposure": -1},
    "fit with near": {"camera": {"fit": True, "near": 0.5}},
    "fit with far": {"camera": {"fit": True, "far": 50}},
    "orthographic fit with ortho_height": {
        "camera": {"fit": True, "projection": "orthographic", "ortho_height": 2}},
    "fit not boolean": {"camera": {"fit": 1}},
    "topology typo": {"objects": [{"mesh": {"positions": [0, 0, 0], "topology": "line"}}]},
    "colour above 1": {"objects": [{"mesh": {"positions": [0, 0, 0], "colors": [2, 0, 0]}}]},
}


@pytest.mark.parametrize("name", sorted(INVALID))
def test_invalid_requests(validator, name):
    assert errors(validator, INVALID[name]) != [], name


def walk_objects(node, where="#"):
    """Every subschema that describes a JSON object, with where it is."""
    if isinstance(node, dict):
        if node.get("type") == "object" or "properties" in node:
            yield where, node
        for key, value in node.items():
            yield from walk_objects(value, f"{where}/{key}")
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from walk_objects(value, f"{where}/{i}")


def test_every_object_closes_its_fields(schema):
    """additionalProperties false everywhere, except the maps of materials and textures."""
    for where, node in walk_objects(schema):
        if where == "#/properties/materials":
            assert node["additionalProperties"] == {"$ref": "#/$defs/material"}
            continue
        if where == "#/properties/textures":
            assert node["additionalProperties"] == {"$ref": "#/$defs/texture"}
            continue
        if "properties" not in node:  # e.g. a {"required": [...]} test inside "if"
            continue
        if where.endswith("/then") or where.endswith("/if"):  # conditions, not objects
            continue
        assert node.get("additionalProperties") is False, where


def test_unknown_field_rejected_in_every_object(schema, validator):
    """Adding a stray field to any object of the full request makes it invalid."""
    assert errors(validator, FULL) == []

    def objects_of(value, path=()):
        if isinstance(value, dict):
            yield path
            for k, v in value.items():
                if path == () and k in ("materials", "textures"):
                    for name, m in v.items():
                        yield from objects_of(m, (k, name))
                    continue
                yield from objects_of(v, path + (k,))
        elif isinstance(value, list):
            for i, v in enumerate(value):
                yield from objects_of(v, path + (i,))

    paths = list(objects_of(FULL))
    assert len(paths) > 15
    for path in paths:
        request = copy.deepcopy(FULL)
        target = request
        for step in path:
            target = target[step]
        target["shineness"] = 1
        assert errors(validator, request) != [], path


def test_request_doc_names_every_field(schema):
    """api/REQUEST.md documents every field the schema knows."""
    doc = REQUEST_DOC.read_text(encoding="utf-8")
    documented = set(re.findall(r"`([a-z_0-9]+)`", doc))
    names = set()
    for _, node in walk_objects(schema):
        names.update(node.get("properties", {}).keys())
    missing = sorted(names - documented)
    assert missing == []
