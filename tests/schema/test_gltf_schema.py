"""The glTF request fields (api/REQUEST.md, "glTF") against api/schema/request.schema.json."""

import json
import pathlib

import jsonschema
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCHEMA = json.loads((ROOT / "api" / "schema" / "request.schema.json").read_text(encoding="utf-8"))
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)

VALID = {
    "blob": {"objects": [{"name": "duck", "mesh": {"gltf": {"blob": 0}}}], "blobs": [1024]},
    "file and scene index": {
        "objects": [{"mesh": {"gltf": {"file": "models/cube.glb"}, "scene": 1}}]},
    "scene name, no lights": {
        "objects": [{"mesh": {"gltf": {"blob": 0}, "scene": "Main", "lights": False}}]},
    "camera by index with override": {
        "camera": {"gltf": 0, "far": 500},
        "objects": [{"name": "duck", "mesh": {"gltf": {"blob": 0}}}]},
    "camera by name": {
        "camera": {"gltf": "duck/Camera"},
        "objects": [{"name": "duck", "mesh": {"gltf": {"blob": 0}}}]},
    "overrides by name": {
        "materials": {"duck/Yellow": {"shininess": 80}},
        "lights": [{"name": "duck/Lamp", "diffuse": [0.5, 0.5, 0.5]}],
        "objects": [{"name": "duck", "mesh": {"gltf": {"blob": 0}}, "material": "duck/Yellow",
                     "transform": {"translate": [0, -1, 0]}}]},
}

INVALID = {
    "blob and file": {"objects": [{"mesh": {"gltf": {"blob": 0, "file": "a.glb"}}}]},
    "no source": {"objects": [{"mesh": {"gltf": {}}}]},
    "blob negative": {"objects": [{"mesh": {"gltf": {"blob": -1}}}]},
    "blob string": {"objects": [{"mesh": {"gltf": {"blob": "0"}}}]},
    "file empty": {"objects": [{"mesh": {"gltf": {"file": ""}}}]},
    "unknown source field": {"objects": [{"mesh": {"gltf": {"blob": 0, "uri": "x"}}}]},
    "unknown mesh field": {"objects": [{"mesh": {"gltf": {"blob": 0}, "scnee": 0}}]},
    "gltf mixed with a primitive": {"objects": [{"mesh": {"gltf": {"blob": 0}, "radius": 1}}]},
    "lights not boolean": {"objects": [{"mesh": {"gltf": {"blob": 0}, "lights": 1}}]},
    "camera gltf negative": {"camera": {"gltf": -1}},
    "camera gltf empty name": {"camera": {"gltf": ""}},
    "light name empty": {"lights": [{"name": ""}]},
}


@pytest.mark.parametrize("name", sorted(VALID))
def test_gltf_requests_validate(name):
    assert list(VALIDATOR.iter_errors(VALID[name])) == [], name


@pytest.mark.parametrize("name", sorted(INVALID))
def test_bad_gltf_requests_fail(name):
    assert list(VALIDATOR.iter_errors(INVALID[name])) != [], name
