"""One compare reply: `shadepipe grade` through a child `shadepipe serve` and `grade
--in-process` get their replies from the same encoder, so they write the same results, and
what they write of a reply follows api/schema/reply.schema.json. A scene that asks for the
reference image gets it on disk, and its "diff" still names the heatmap."""

import copy
import json
import subprocess

import jsonschema
import pytest

import wire
from conftest import EXAMPLE, program

STUDENTS = ["compile_error", "correct", "no_nl_gate"]
MODES = {"serve": [], "in-process": ["--in-process"]}


def validator_for(definition):
    """A validator of one $defs entry of the reply schema."""
    schema = {"$defs": wire.REPLY_SCHEMA["$defs"], "$ref": f"#/$defs/{definition}"}
    return jsonschema.Draft202012Validator(schema)


@pytest.fixture(scope="module")
def assignment(tmp_path_factory):
    """The worked example's assignment, its first scene asking for the reference image."""
    a = json.loads((EXAMPLE / "assignment.json").read_text())
    a["scenes"][0]["request"]["reference_image"] = True
    path = tmp_path_factory.mktemp("assignment") / "assignment.json"
    path.write_text(json.dumps(a))
    return path, a


@pytest.fixture(scope="module")
def graded(tmp_path_factory, shadepipe_bin, assignment):
    """mode -> (output folder, {student: result.json})."""
    path, _ = assignment
    out = {}
    for mode, args in MODES.items():
        folder = tmp_path_factory.mktemp(mode)
        only = [arg for student in STUDENTS for arg in ("--only", student)]
        run = subprocess.run([shadepipe_bin, "grade", str(path), str(EXAMPLE / "submissions"),
                              "-o", str(folder), "-q", *only, *args],
                             capture_output=True, text=True, timeout=300)
        assert run.returncode == 0, run.stderr
        out[mode] = (folder, {s: json.loads((folder / s / "result.json").read_text())
                              for s in STUDENTS})
    return out


def without_seconds(result):
    result = copy.deepcopy(result)
    for scene in result["scenes"]:
        del scene["seconds"]
    return result


def test_serve_and_in_process_write_the_same_results(graded):
    _, served = graded["serve"]
    _, in_process = graded["in-process"]
    for student in STUDENTS:
        assert without_seconds(in_process[student]) == without_seconds(served[student]), student


@pytest.mark.parametrize("mode", MODES)
def test_the_reply_parts_in_the_results_follow_the_schema(graded, mode):
    metrics, error = validator_for("compare_metrics"), validator_for("error")
    verdicts = set(wire.REPLY_SCHEMA["$defs"]["compare_ok"]["properties"]["verdict"]["enum"])
    _, results = graded[mode]
    seen = set()
    for student, result in results.items():
        for scene in result["scenes"]:
            where = f"{mode}: {student}/{scene['name']}"
            if "metrics" in scene:
                assert scene["verdict"] in verdicts, where
                assert list(metrics.iter_errors(scene["metrics"])) == [], where
                seen.add("metrics")
            else:
                assert scene["verdict"] == "error", where
                reply = {"id": scene["name"], "ok": False, "error": scene["error"]}
                assert list(error.iter_errors(reply)) == [], where
                seen.add("error")
    assert seen == {"metrics", "error"}


@pytest.mark.parametrize("mode", MODES)
def test_a_reference_image_scene_keeps_its_diff(graded, mode):
    folder, results = graded[mode]
    scene = results["correct"]["scenes"][0]
    assert scene["name"] == "phong_front"
    assert scene["image"] == "correct/phong_front.png"
    assert scene["diff"] == "correct/phong_front.diff.png"
    heatmap = (folder / scene["diff"]).read_bytes()
    reference = (folder / "correct" / "phong_front.reference.png").read_bytes()
    assert heatmap.startswith(b"\x89PNG") and reference.startswith(b"\x89PNG")
    assert heatmap != reference


def test_the_service_reply_is_what_grade_wrote(serve, graded, assignment):
    """The reply the service gives to the request grade builds for correct/phong_front: the
    schema holds (wire checks every reply), its images are the files both modes wrote and
    its metrics are theirs."""
    _, a = assignment
    scene = a["scenes"][0]
    fields = dict(scene["request"], tolerance=a["tolerance"], heatmap=True,
                  shaders=program("correct", "phong"))
    s = serve()
    s.send(wire.request(scene["name"], fields, op="compare"))
    s.close_stdin()
    (reply,) = s.replies(1)
    assert s.wait() == 0, s.stderr()
    assert reply.ok, reply.header
    assert [b["name"] for b in reply.header["blobs"]] == ["image", "heatmap", "reference"]
    for mode in MODES:
        folder, results = graded[mode]
        written = results["correct"]["scenes"][0]
        assert reply.header["verdict"] == written["verdict"], mode
        assert reply.header["metrics"] == written["metrics"], mode
        files = [written["image"], written["diff"], "correct/phong_front.reference.png"]
        assert [(folder / f).read_bytes() for f in files] == reply.blobs, mode
