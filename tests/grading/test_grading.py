"""`shadepipe grade` on the worked example (examples/grading): every submission gets the
verdict expected.json records for each scene, through a child `shadepipe serve` (the
endless loop included), with results, images and a summary on disk."""

import json
import subprocess
import time

import pytest

from conftest import EXAMPLE


@pytest.fixture(scope="module")
def graded(tmp_path_factory, shadepipe_bin):
    out = tmp_path_factory.mktemp("grading")
    t0 = time.monotonic()
    run = subprocess.run([shadepipe_bin, "grade", str(EXAMPLE / "assignment.json"),
                          str(EXAMPLE / "submissions"), "-o", str(out), "--timeout-ms", "3000"],
                         capture_output=True, text=True, timeout=300)
    return out, run, time.monotonic() - t0


def test_grading_runs_and_reports_progress(graded):
    out, run, _ = graded
    assert run.returncode == 0, run.stderr
    assert "through shadepipe serve" in run.stderr
    assert "[" in run.stderr and "phong_front" in run.stderr
    assert run.stdout.splitlines()[0].split()[:2] == ["student", "score"]


def test_every_submission_gets_its_expected_verdicts(graded, expected):
    out, _, _ = graded
    assignment = json.loads((EXAMPLE / "assignment.json").read_text())
    for student, verdicts in expected.items():
        result = json.loads((out / student / "result.json").read_text())
        got = {s["name"]: s["verdict"] for s in result["scenes"]}
        want = {s["name"]: verdicts.get(s["name"], "pass") for s in assignment["scenes"]}
        assert got == want, student
        points = sum(s["points"] for s in assignment["scenes"] if want[s["name"]] in ("pass", "warn"))
        assert result["score"] == points, student
        assert result["max_score"] == sum(s["points"] for s in assignment["scenes"])


def test_results_carry_metrics_images_and_hints(graded):
    out, _, _ = graded
    result = json.loads((out / "no_nl_gate" / "result.json").read_text())
    rim = next(s for s in result["scenes"] if s["name"] == "phong_rim")
    assert rim["verdict"] == "fail"
    assert rim["metrics"]["fail_percent"] > 0.1
    assert "N.L" in rim["hint"]
    assert (out / rim["image"]).read_bytes().startswith(b"\x89PNG")
    assert (out / rim["diff"]).read_bytes().startswith(b"\x89PNG")
    front = next(s for s in result["scenes"] if s["name"] == "phong_front")
    assert front["verdict"] == "pass" and "hint" not in front


def test_compile_errors_are_on_the_students_lines(graded):
    out, _, _ = graded
    result = json.loads((out / "compile_error" / "result.json").read_text())
    assert len(result["errors"]) == 1  # one per program, not one per scene
    error = result["errors"][0]
    assert error["program"] == "phong"
    assert error["code"] == "shader_compile"
    assert error["stage"] == "fragment"
    assert error["errors"][0]["line"] == 35


def test_the_endless_loop_costs_only_timeouts(graded):
    out, _, elapsed = graded
    result = json.loads((out / "endless_loop" / "result.json").read_text())
    timeouts = [s for s in result["scenes"] if s["verdict"] == "timeout"]
    assert len(timeouts) == 4
    for s in timeouts:
        assert s["error"]["code"] == "timeout"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["mode"] == "serve"
    assert [s["student"] for s in summary["students"]] == sorted(s["student"] for s in summary["students"])
    assert elapsed < 240


def test_the_child_service_gets_the_graders_limits(shadepipe_bin, tmp_path):
    """--max-width reaches the child serve: every 256-pixel scene is refused there with
    limit_exceeded naming the field, instead of being rendered under serve's defaults."""
    run = subprocess.run([shadepipe_bin, "grade", str(EXAMPLE / "assignment.json"),
                          str(EXAMPLE / "submissions"), "-o", str(tmp_path), "--only", "correct",
                          "--no-images", "-q", "--max-width", "128"],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    result = json.loads((tmp_path / "correct" / "result.json").read_text())
    assert result["scenes"]
    for scene in result["scenes"]:
        assert scene["verdict"] == "error", scene
        assert scene["error"]["code"] == "limit_exceeded", scene
        assert "/width" in json.dumps(scene["error"]), scene
