"""api/schema/gradescope-results.schema.json and prairielearn-results.schema.json are
valid draft 2020-12 schemas that accept a well-formed results file and refuse the mistakes
a writer could make (a missing field, a status or visibility the platform does not know, a
PrairieLearn score outside [0, 1], a test without max_points, an image URL that is not a
base64 PNG data URL). Run with the system interpreter (Debian's python3-jsonschema)."""

import copy
import json
import pathlib

import jsonschema
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def load(name):
    schema = json.loads((ROOT / "api" / "schema" / f"{name}-results.schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


GRADESCOPE = load("gradescope")
PRAIRIELEARN = load("prairielearn")
PNG_URL = "data:image/png;base64,iVBORw0KGgo="

GS_OK = {
    "score": 2, "execution_time": 1, "output": "2/3 points", "output_format": "text",
    "visibility": "visible", "stdout_visibility": "hidden", "extra_data": {"verdicts": {}},
    "tests": [{"score": 2, "max_score": 2, "status": "passed", "name": "a", "number": "1",
               "output": "<pre>a</pre>", "output_format": "html", "tags": ["phong"],
               "visibility": "visible"},
              {"score": 0, "max_score": 1, "status": "failed", "name": "b", "number": "2",
               "output": "b", "output_format": "md", "visibility": "after_published"}],
}

PL_OK = {
    "gradable": True, "score": 0.5, "message": "1/2", "output": "text",
    "tests": [{"name": "a", "description": "d", "points": 1, "max_points": 2, "message": "m",
               "output": "", "images": [{"label": "your render", "url": PNG_URL}]}],
}


def mutated(doc, path, value):
    doc = copy.deepcopy(doc)
    target = doc
    for key in path[:-1]:
        target = target[key]
    if value is KeyError:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return doc


def test_well_formed_files_are_accepted():
    assert list(GRADESCOPE.iter_errors(GS_OK)) == []
    assert list(PRAIRIELEARN.iter_errors(PL_OK)) == []
    assert list(PRAIRIELEARN.iter_errors({"gradable": False, "message": "no phong.frag"})) == []


@pytest.mark.parametrize("path,value", [
    (["score"], KeyError),
    (["execution_time"], -1),
    (["output_format"], "markdown"),
    (["visibility"], "public"),
    (["stdout_visibility"], KeyError),
    (["max_points"], 3),
    (["tests", 0, "status"], "pass"),
    (["tests", 0, "max_score"], KeyError),
    (["tests", 0, "number"], 1),
    (["tests", 0, "score"], -2),
    (["tests", 0, "tags"], "phong"),
    (["tests", 1, "output_format"], "pdf"),
], ids=lambda v: str(v))
def test_gradescope_mistakes_are_refused(path, value):
    assert list(GRADESCOPE.iter_errors(mutated(GS_OK, path, value))) != []


@pytest.mark.parametrize("path,value", [
    (["gradable"], KeyError),
    (["score"], 1.5),
    (["score"], -0.1),
    (["score"], KeyError),
    (["tests"], KeyError),
    (["max_score"], 2),
    (["tests", 0, "max_points"], KeyError),
    (["tests", 0, "points"], KeyError),
    (["tests", 0, "images", 0, "url"], "http://example.invalid/a.png"),
    (["tests", 0, "images", 0, "url"], "data:image/png;base64,not base64!"),
    (["tests", 0, "images", 0, "label"], KeyError),
    (["tests", 0, "max_points"], "2"),
], ids=lambda v: str(v))
def test_prairielearn_mistakes_are_refused(path, value):
    assert list(PRAIRIELEARN.iter_errors(mutated(PL_OK, path, value))) != []


def test_a_file_that_is_not_gradable_needs_a_message():
    assert list(PRAIRIELEARN.iter_errors({"gradable": False, "message": ""})) != []
    assert list(PRAIRIELEARN.iter_errors({"gradable": False})) != []
