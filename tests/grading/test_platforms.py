"""The platform bundles of examples/grading on every example submission: Gradescope's
run_autograder (examples/grading/gradescope) and PrairieLearn's run.sh
(examples/grading/prairielearn), each run in its platform's directory layout laid out in a
temporary folder, with shadepipe from SHADEPIPE_BIN. What they write must validate against
api/schema/gradescope-results.schema.json and prairielearn-results.schema.json, score as
expected.json says, show compile errors on the student's lines, stay under PrairieLearn's
1 MB with PNG images inline, say "not gradable" (PrairieLearn) or score 0 with the
reason (Gradescope) for a missing file or a broken assignment, exit 0 whenever the file was
written, and be the same on one worker and on two (execution_time aside)."""

import base64
import json
import os
import shutil
import subprocess

import jsonschema
import pytest

from conftest import EXAMPLE, ROOT

GRADESCOPE = EXAMPLE / "gradescope" / "run_autograder"
PRAIRIELEARN = EXAMPLE / "prairielearn" / "run.sh"
SCHEMA = ROOT / "api" / "schema"
ASSIGNMENT = json.loads((EXAMPLE / "assignment.json").read_text())
SCENES = [s["name"] for s in ASSIGNMENT["scenes"]]
POINTS = {s["name"]: s["points"] for s in ASSIGNMENT["scenes"]}
MAX_SCORE = sum(POINTS.values())
STUDENTS = sorted(p.name for p in (EXAMPLE / "submissions").iterdir() if p.is_dir())
PL_LIMIT = 1_000_000
# The endless loop's four Phong scenes each wait out this deadline.
SHORT_TIMEOUT_MS = "1500"


def validator(name):
    schema = json.loads((SCHEMA / f"{name}-results.schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


GRADESCOPE_SCHEMA = validator("gradescope")
PRAIRIELEARN_SCHEMA = validator("prairielearn")


def assert_valid(schema, doc):
    errors = [f"{list(e.absolute_path)}: {e.message[:200]}" for e in schema.iter_errors(doc)]
    assert errors == []


def environment(shadepipe_bin, **extra):
    env = dict(os.environ, SHADEPIPE_BIN=shadepipe_bin)
    env.update(extra)
    return env


def copy_submission(student, dest):
    shutil.copytree(EXAMPLE / "submissions" / student, dest)
    return dest


def run_gradescope(shadepipe_bin, root, student=None, assignment_text=None, **env):
    """Lays out ROOT/source/assignment.json, ROOT/submission, ROOT/results as Gradescope
    does and runs run_autograder; returns (the process, results.json or None)."""
    (root / "source").mkdir(parents=True)
    (root / "results").mkdir()
    (root / "source" / "assignment.json").write_text(
        assignment_text if assignment_text is not None else (EXAMPLE / "assignment.json").read_text())
    if student and not (root / "submission").exists():
        copy_submission(student, root / "submission")
    run = subprocess.run([str(GRADESCOPE)], env=environment(shadepipe_bin, AUTOGRADER_ROOT=str(root), **env),
                         capture_output=True, text=True, timeout=300)
    results = root / "results" / "results.json"
    return run, (json.loads(results.read_text()) if results.exists() else None)


def run_prairielearn(shadepipe_bin, root, student=None, assignment_text=None, where="tests", **env):
    """Lays out ROOT/tests/assignment.json (or serverFilesCourse/shadepipe/assignment.json),
    ROOT/student, ROOT/results as PrairieLearn does and runs run.sh; returns (the process,
    the results file's bytes or None)."""
    folder = root / ("tests" if where == "tests" else "serverFilesCourse/shadepipe")
    folder.mkdir(parents=True)
    if assignment_text is not None or where is not None:
        (folder / "assignment.json").write_text(
            assignment_text if assignment_text is not None else (EXAMPLE / "assignment.json").read_text())
    if student and not (root / "student").exists():
        copy_submission(student, root / "student")
    run = subprocess.run([str(PRAIRIELEARN)], env=environment(shadepipe_bin, GRADE_ROOT=str(root), **env),
                         capture_output=True, text=True, timeout=300)
    results = root / "results" / "results.json"
    return run, (results.read_bytes() if results.exists() else None)


def timeout_env(student):
    return {"SHADEPIPE_TIMEOUT_MS": SHORT_TIMEOUT_MS} if student == "endless_loop" else {}


@pytest.fixture(scope="module")
def gradescope_runs(tmp_path_factory, shadepipe_bin):
    return {s: run_gradescope(shadepipe_bin, tmp_path_factory.mktemp(f"gs_{s}"), s, **timeout_env(s))
            for s in STUDENTS}


@pytest.fixture(scope="module")
def prairielearn_runs(tmp_path_factory, shadepipe_bin):
    return {s: run_prairielearn(shadepipe_bin, tmp_path_factory.mktemp(f"pl_{s}"), s, **timeout_env(s))
            for s in STUDENTS}


def want_verdicts(expected, student):
    return {name: expected[student].get(name, "pass") for name in SCENES}


def want_score(expected, student):
    return sum(POINTS[n] for n, v in want_verdicts(expected, student).items() if v in ("pass", "warn"))


def test_every_example_submission_is_a_student(expected):
    assert STUDENTS == sorted(expected)


# ---- Gradescope ------------------------------------------------------------------------


def bash_array(script, name):
    text = script.read_text()
    body = text.split(f"{name}=(", 1)[1].split(")", 1)[0]
    return body.split()


def test_gradescope_setup_installs_packages_install_deps_knows_and_parses():
    """setup.sh itself needs root, apt and a full build (the image Gradescope builds), so
    here: its packages are the build and runtime ones scripts/install-deps.sh lists, and
    bash reads it."""
    setup = EXAMPLE / "gradescope" / "setup.sh"
    wanted = bash_array(setup, "packages")
    known = bash_array(ROOT / "scripts" / "install-deps.sh", "packages")
    assert wanted and set(wanted) <= set(known)
    for needed in ("cmake", "libegl-mesa0", "libgl1-mesa-dri", "libpng-dev", "zlib1g-dev"):
        assert needed in wanted
    # Every library the build needs: install-deps' -dev packages but the tests' own.
    tests_only = {"libgtest-dev", "libgmock-dev", "libbenchmark-dev", "libclang-rt-dev"}
    build_libraries = {p for p in known if p.endswith("-dev")} - tests_only
    assert build_libraries <= set(wanted), build_libraries - set(wanted)
    assert subprocess.run(["bash", "-n", str(setup)]).returncode == 0
    for script in (setup, GRADESCOPE, PRAIRIELEARN):
        assert os.access(script, os.X_OK), script


@pytest.mark.parametrize("student", STUDENTS)
def test_gradescope_results_validate_and_score_as_expected(gradescope_runs, expected, student):
    run, doc = gradescope_runs[student]
    assert run.returncode == 0, run.stderr
    assert doc is not None, run.stderr
    assert_valid(GRADESCOPE_SCHEMA, doc)
    verdicts = want_verdicts(expected, student)
    assert doc["score"] == want_score(expected, student)
    assert doc["score"] == sum(t["score"] for t in doc["tests"])
    assert [t["name"] for t in doc["tests"]] == SCENES
    assert [t["number"] for t in doc["tests"]] == [str(k + 1) for k in range(len(SCENES))]
    for t in doc["tests"]:
        v = verdicts[t["name"]]
        assert t["max_score"] == POINTS[t["name"]]
        assert t["status"] == ("passed" if v in ("pass", "warn") else "failed"), t["name"]
        assert t["score"] == (POINTS[t["name"]] if v in ("pass", "warn") else 0)
        assert t["tags"] == [t["name"].split("_")[0]]
        assert t["output_format"] == "html" and t["visibility"] == "visible"
        assert t["output"].startswith(f"<pre>{t['name']}: {v.upper()}, ")
    assert doc["extra_data"]["verdicts"] == verdicts
    assert doc["output"].startswith(f"{ASSIGNMENT['title']}: {doc['score']:g}/{MAX_SCORE:g} points")


def test_gradescope_test_output_has_metrics_as_text_and_the_three_images(gradescope_runs):
    _, doc = gradescope_runs["no_nl_gate"]
    rim = next(t for t in doc["tests"] if t["name"] == "phong_rim")
    text = rim["output"].split("</pre>")[0]
    assert "largest difference 219/255" in text
    assert "% of the pixels" in text and "PSNR" in text
    assert "hint: The light is behind" in text
    assert rim["output"].count('<img alt="') == 3
    for label in ("your render", "reference", "difference heatmap"):
        url = rim["output"].split(f'<img alt="{label}" title="{label}" src="')[1].split('"')[0]
        assert decode_png_url(url)[:8] == b"\x89PNG\r\n\x1a\n"
    assert "phong_rim: FAIL, 0/2 points" in doc["output"]
    assert "largest difference 219/255" in doc["output"]


def test_gradescope_shows_the_compile_error_on_the_students_line(gradescope_runs):
    _, doc = gradescope_runs["compile_error"]
    front = next(t for t in doc["tests"] if t["name"] == "phong_front")
    assert "phong.frag:35:2: error: syntax error" in front["output"]
    source = (EXAMPLE / "submissions" / "compile_error" / "phong.frag").read_text().splitlines()
    assert f"&gt;   35 | {source[34]}" in front["output"]
    assert "<img" not in front["output"]


def test_gradescope_timeouts_say_so(gradescope_runs):
    _, doc = gradescope_runs["endless_loop"]
    front = next(t for t in doc["tests"] if t["name"] == "phong_front")
    assert front["status"] == "failed"
    assert f"did not finish within {SHORT_TIMEOUT_MS} ms" in front["output"]


def test_gradescope_missing_file_scores_0_and_names_it(shadepipe_bin, tmp_path):
    copy_submission("correct", tmp_path / "submission")
    (tmp_path / "submission" / "phong.frag").unlink()
    run, doc = run_gradescope(shadepipe_bin, tmp_path)
    assert run.returncode == 0, run.stderr
    assert_valid(GRADESCOPE_SCHEMA, doc)
    assert doc["score"] == 0 and doc["tests"] == []
    assert doc["output"].startswith("Not graded: the submission has no phong.frag.")


def test_gradescope_broken_assignment_scores_0_with_the_message(shadepipe_bin, tmp_path):
    run, doc = run_gradescope(shadepipe_bin, tmp_path, "correct", assignment_text='{"title": 3}')
    assert run.returncode == 0, run.stderr
    assert_valid(GRADESCOPE_SCHEMA, doc)
    assert doc["score"] == 0 and doc["tests"] == []
    assert doc["output"].startswith("The assignment cannot be graded: ")
    assert "/title" in doc["output"]


# ---- PrairieLearn ----------------------------------------------------------------------


def decode_png_url(url):
    prefix = "data:image/png;base64,"
    assert url.startswith(prefix)
    return base64.b64decode(url[len(prefix):], validate=True)


@pytest.mark.parametrize("student", STUDENTS)
def test_prairielearn_results_validate_and_score_as_expected(prairielearn_runs, expected, student):
    run, raw = prairielearn_runs[student]
    assert run.returncode == 0, run.stderr
    assert raw is not None, run.stderr
    assert len(raw) < PL_LIMIT
    doc = json.loads(raw)
    assert_valid(PRAIRIELEARN_SCHEMA, doc)
    verdicts = want_verdicts(expected, student)
    assert doc["gradable"] is True
    assert doc["score"] == pytest.approx(want_score(expected, student) / MAX_SCORE)
    assert [t["name"] for t in doc["tests"]] == SCENES
    for t in doc["tests"]:
        v = verdicts[t["name"]]
        assert t["max_points"] == POINTS[t["name"]]
        assert t["points"] == (POINTS[t["name"]] if v in ("pass", "warn") else 0)
        assert t["message"].startswith(f"{t['name']}: {v.upper()}, ")
        images = t.get("images", [])
        if v in ("error", "timeout"):
            assert images == [], t["name"]
            continue
        assert [i["label"] for i in images] == ["your render", "reference", "difference heatmap"]
        for i in images:
            png = decode_png_url(i["url"])
            assert png[:8] == b"\x89PNG\r\n\x1a\n"
            assert png[12:16] == b"IHDR"
            assert png[24:26] == b"\x08\x03"  # 8-bit palette
            assert int.from_bytes(png[16:20], "big") <= 192
    assert "left out" not in doc["message"]


def test_prairielearn_compile_error_message_is_on_the_students_line(prairielearn_runs):
    doc = json.loads(prairielearn_runs["compile_error"][1])
    source = (EXAMPLE / "submissions" / "compile_error" / "phong.frag").read_text().splitlines()
    for t in doc["tests"][:4]:
        assert "the fragment shader does not compile:" in t["message"]
        assert "phong.frag:35:2: error: syntax error" in t["message"]
        assert f">   35 | {source[34]}" in t["message"]
        assert "0:35(2): error" in t["output"]  # the driver's log


def test_prairielearn_timeout_message(prairielearn_runs):
    doc = json.loads(prairielearn_runs["endless_loop"][1])
    for t in doc["tests"][:4]:
        assert t["message"].startswith(f"{t['name']}: TIMEOUT, 0/")
        assert f"did not finish within {SHORT_TIMEOUT_MS} ms" in t["message"]


def test_prairielearn_sizes_stay_well_under_1_mb(prairielearn_runs):
    sizes = {s: len(raw) for s, (_, raw) in prairielearn_runs.items()}
    print("PrairieLearn results.json sizes:", sizes)
    assert max(sizes.values()) < PL_LIMIT


def test_prairielearn_missing_file_is_not_gradable(shadepipe_bin, tmp_path):
    copy_submission("correct", tmp_path / "student")
    (tmp_path / "student" / "gouraud.vert").unlink()
    run, raw = run_prairielearn(shadepipe_bin, tmp_path)
    assert run.returncode == 0, run.stderr
    doc = json.loads(raw)
    assert_valid(PRAIRIELEARN_SCHEMA, doc)
    assert doc["gradable"] is False
    assert doc["message"].startswith("Not graded: the submission has no gouraud.vert.")
    assert "tests" not in doc


@pytest.mark.parametrize("assignment", ['{"title": 3}', None], ids=["broken", "absent"])
def test_prairielearn_broken_or_absent_assignment_is_not_gradable(shadepipe_bin, tmp_path, assignment):
    if assignment is None:
        run, raw = run_prairielearn(shadepipe_bin, tmp_path, "correct", where=None)
    else:
        run, raw = run_prairielearn(shadepipe_bin, tmp_path, "correct", assignment_text=assignment)
    assert run.returncode == 0, run.stderr
    doc = json.loads(raw)
    assert_valid(PRAIRIELEARN_SCHEMA, doc)
    assert doc["gradable"] is False
    assert doc["message"].startswith("The assignment cannot be graded: ")
    assert ("/title" if assignment else "assignment.json") in doc["message"]


def test_prairielearn_reads_the_assignment_from_server_files_course(shadepipe_bin, tmp_path):
    run, raw = run_prairielearn(shadepipe_bin, tmp_path, "correct", where="serverFilesCourse")
    assert run.returncode == 0, run.stderr
    doc = json.loads(raw)
    assert doc["gradable"] is True and doc["score"] == 1


# ---- one worker or two -----------------------------------------------------------------


@pytest.mark.parametrize("student", ["no_nl_gate", "compile_error"])
def test_one_worker_or_two_write_the_same_files(shadepipe_bin, tmp_path, student):
    files = {}
    for jobs in ("1", "2"):
        out = tmp_path / f"jobs{jobs}"
        run = subprocess.run(
            [shadepipe_bin, "grade", str(EXAMPLE / "assignment.json"), str(EXAMPLE / "submissions" / student),
             "-o", str(out), "-q", "--jobs", jobs, "--format", f"gradescope={out}/gs.json",
             "--format", f"prairielearn={out}/pl.json"],
            capture_output=True, text=True, timeout=300)
        assert run.returncode == 0, run.stderr
        files[jobs] = ((out / "gs.json").read_text(), (out / "pl.json").read_bytes())
    (gs1, pl1), (gs2, pl2) = files["1"], files["2"]
    assert pl1 == pl2
    one, two = json.loads(gs1), json.loads(gs2)
    one.pop("execution_time")
    two.pop("execution_time")
    assert one == two
    # execution_time is the only difference, also in the text
    strip = lambda text: "\n".join(l for l in text.splitlines() if '"execution_time"' not in l)  # noqa: E731
    assert strip(gs1) == strip(gs2)
