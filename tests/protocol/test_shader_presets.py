"""Shaders written in the conventions of Angel's textbook and of LearnOpenGL
(tests/fixtures/shaders/), through the real `shadepipe serve`: each reproduces the built-in
model within one 8-bit level in an "op": "compare", and the reply names the interface it
was bound through ("interface", checked with every reply against
api/schema/reply.schema.json); a render of objects with programs of several conventions
lists them all, and a built-in render has none."""

import pytest

import wire
from wire import frame

FIXTURES = wire.ROOT / "tests" / "fixtures" / "shaders"


def program(vertex, fragment):
    return {"vertex": (FIXTURES / vertex).read_text(), "fragment": (FIXTURES / fragment).read_text()}


TORUS = {"mesh": {"primitive": "torus"},
         "transform": {"translate": [0.2, -0.1, 0], "rotate": {"axis": [1, 1, 0], "deg": 35},
                       "scale": [0.9, 0.9, 0.9]}}

CASES = {
    "angel_phong": ({}, program("angel/phong.vert", "angel/phong.frag"), "angel"),
    "angel_gouraud": ({"shading": "gouraud"}, program("angel/gouraud.vert", "angel/gouraud.frag"),
                      "angel"),
    "learnopengl_materials": ({"reflection": "phong"},
                              program("learnopengl/lighting.vert", "learnopengl/materials.frag"),
                              "learnopengl"),
}


def replies(serve, frames):
    s = serve()
    s.send(b"".join(frames))
    s.close_stdin()
    out = s.replies(len(frames))
    assert s.wait() == 0, s.stderr()
    return out


@pytest.mark.parametrize("case", CASES)
def test_each_preset_matches_the_built_in_model(serve, case):
    extra, shaders, interface = CASES[case]
    base = dict(width=96, height=96, op="compare", shaders=shaders, **extra)
    moved = dict(base, camera={"eye": [1, 2, 4]}, objects=[TORUS])
    for reply in replies(serve, [frame(dict(base, id=1)), frame(dict(moved, id=2))]):
        assert reply.ok, reply.header
        assert reply.header["interface"] == interface
        assert reply.header["metrics"]["max_levels"] <= 1, reply.header["metrics"]
        assert "warnings" not in reply.header


def test_objects_of_several_conventions_list_them_all(serve):
    objects = [dict(TORUS, shaders=CASES["angel_phong"][1]),
               {"transform": {"translate": [1, 0, 0]},
                "shaders": CASES["learnopengl_materials"][1]},
               {"transform": {"translate": [-1, 0, 0]}}]
    mixed, builtin = replies(serve, [frame({"id": "mixed", "width": 48, "height": 48,
                                            "objects": objects}),
                                     frame({"id": "builtin", "width": 48, "height": 48})])
    assert mixed.header["interface"] == ["angel", "learnopengl"]
    assert "interface" not in builtin.header
