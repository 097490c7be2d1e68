"""How `shadepipe grade` is run: a folder of submissions or one submission (detected, or
--single, as the grading platforms run it), the --format choices and their usage errors,
a missing shader file graded as "ungraded" (not the student's zero), the exit codes, and
the same results for the same submission on one worker or two."""

import json
import shutil
import subprocess

import pytest

from conftest import EXAMPLE

ASSIGNMENT = EXAMPLE / "assignment.json"
SUBMISSIONS = EXAMPLE / "submissions"


def grade(shadepipe_bin, *args, timeout=300):
    return subprocess.run([shadepipe_bin, "grade", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout)


def stable(result):
    """result.json without its one varying field, each scene's "seconds"."""
    for scene in result["scenes"]:
        del scene["seconds"]
    return result


@pytest.fixture(scope="module")
def single(tmp_path_factory, shadepipe_bin):
    """The correct submission graded on its own, its folder found to hold the programs."""
    out = tmp_path_factory.mktemp("single")
    run = grade(shadepipe_bin, ASSIGNMENT, SUBMISSIONS / "correct", "-o", out, "--jobs", "1")
    return out, run


def test_a_folder_holding_the_programs_is_one_submission(single):
    out, run = single
    assert run.returncode == 0, run.stderr
    assert "1 submission x 7 scenes" in run.stderr
    result = json.loads((out / "correct" / "result.json").read_text())
    assert result["student"] == "correct"
    assert result["score"] == result["max_score"] == 10
    assert result["gradable"] is True
    summary = json.loads((out / "summary.json").read_text())
    assert [s["student"] for s in summary["students"]] == ["correct"]


def test_every_scene_has_its_three_images(single):
    out, _ = single
    result = json.loads((out / "correct" / "result.json").read_text())
    for scene in result["scenes"]:
        for key, suffix in (("image", ".png"), ("diff", ".diff.png"),
                            ("reference", ".reference.png")):
            assert scene[key] == f"correct/{scene['name']}{suffix}"
            assert (out / scene[key]).read_bytes().startswith(b"\x89PNG\r\n\x1a\n")


def test_the_same_submission_on_two_workers_writes_the_same_files(single, shadepipe_bin,
                                                                   tmp_path):
    first, _ = single
    run = grade(shadepipe_bin, ASSIGNMENT, SUBMISSIONS / "correct", "-o", tmp_path, "--jobs", "2",
                "--student", "correct")
    assert run.returncode == 0, run.stderr
    names = sorted(p.name for p in (first / "correct").iterdir())
    assert names == sorted(p.name for p in (tmp_path / "correct").iterdir())
    for name in names:
        a, b = (first / "correct" / name), (tmp_path / "correct" / name)
        if name == "result.json":
            assert stable(json.loads(a.read_text())) == stable(json.loads(b.read_text()))
        else:
            assert a.read_bytes() == b.read_bytes(), name
    assert (first / "summary.json").read_bytes() == (tmp_path / "summary.json").read_bytes()


def test_single_names_the_submission_and_exits_0_with_ungraded_scenes(shadepipe_bin, tmp_path):
    """--single with --student; phong.frag missing: the phong scenes are "ungraded" with the
    file named, the gouraud ones graded, and the run still exits 0 (results were written)."""
    sub = tmp_path / "upload"
    shutil.copytree(SUBMISSIONS / "correct", sub)
    (sub / "phong.frag").unlink()
    run = grade(shadepipe_bin, ASSIGNMENT, sub, "--single", "--student", "s123", "-o",
                tmp_path / "out", "-q")
    assert run.returncode == 0, run.stderr
    result = json.loads((tmp_path / "out" / "s123" / "result.json").read_text())
    assert result["gradable"] is False
    verdicts = {s["name"]: s["verdict"] for s in result["scenes"]}
    assert {v for k, v in verdicts.items() if k.startswith("phong")} == {"ungraded"}
    assert {v for k, v in verdicts.items() if k.startswith("gouraud")} == {"pass"}
    phong = next(s for s in result["scenes"] if s["name"] == "phong_front")
    assert phong["error"]["code"] == "io_error"
    assert phong["error"]["message"] == "the submission has no phong.frag"
    assert phong["earned"] == 0 and "image" not in phong
    assert result["errors"] == []  # a missing file is not a compile error
    assert "UNGRADED" in run.stdout


def test_a_folder_of_submissions_is_not_one(shadepipe_bin, tmp_path):
    run = grade(shadepipe_bin, ASSIGNMENT, SUBMISSIONS, "-o", tmp_path, "-q", "--only",
                "correct", "--only", "pow_zero_zero", "--no-images")
    assert run.returncode == 0, run.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert [s["student"] for s in summary["students"]] == ["correct", "pow_zero_zero"]
    assert not list((tmp_path / "correct").glob("*.png"))


@pytest.mark.parametrize("args, message", [
    (["--format", "pdf"],
     '--format needs json, gradescope, prairielearn, junit or html, optionally =PATH, got "pdf"'),
    (["--format", "html="],
     '--format needs json, gradescope, prairielearn, junit or html, optionally =PATH, got "html="'),
    (["--format", "junit", "--format", "junit=x.xml"], "--format junit given twice"),
    (["--format", "json=x"], "--format json writes into the -o folder; it takes no =PATH"),
    (["--single", "--only", "correct"], "--only needs a folder of submissions"),
])
def test_format_usage_errors(shadepipe_bin, tmp_path, args, message):
    run = grade(shadepipe_bin, ASSIGNMENT, SUBMISSIONS, "-o", tmp_path, *args)
    assert run.returncode == 2
    assert run.stderr == f"shadepipe grade: {message}; see shadepipe grade --help\n"


def test_a_path_for_a_per_submission_format_needs_one_submission(shadepipe_bin, tmp_path):
    run = grade(shadepipe_bin, ASSIGNMENT, SUBMISSIONS, "-o", tmp_path, "--format",
                "gradescope=results.json")
    assert run.returncode == 2
    assert "--format gradescope=PATH needs a single submission" in run.stderr
    assert not (tmp_path / "summary.json").exists()


def test_an_unreadable_assignment_without_a_platform_file_is_an_error(shadepipe_bin, tmp_path):
    run = grade(shadepipe_bin, tmp_path / "missing.json", SUBMISSIONS / "correct", "--single",
                "-o", tmp_path / "out")
    assert run.returncode == 5
    assert "missing.json" in run.stderr
    assert not (tmp_path / "out").exists()


@pytest.fixture
def token_service(serve, tmp_path):
    """A serve on a Unix socket that wants a token: (address, token file)."""
    token = tmp_path / "token"
    token.write_text("s3cret-for-grading\n")
    s = serve("--quiet", "--listen", f"unix:{tmp_path / 'sp.sock'}", "--auth-token-file",
              str(token), "--workers", "2")  # returns once it says where it listens
    return s.addresses[0], token


def test_grade_sends_the_token_to_a_running_service(shadepipe_bin, tmp_path, token_service):
    address, token = token_service
    run = grade(shadepipe_bin, ASSIGNMENT, SUBMISSIONS, "-o", tmp_path / "out", "--only",
                "no_nl_gate", "--connect", address, "--auth-token-file", token)
    assert run.returncode == 0, run.stderr
    assert f"through the service at {address}" in run.stderr
    result = json.loads((tmp_path / "out" / "no_nl_gate" / "result.json").read_text())
    assert result["score"] == 7 and result["gradable"] is True


def test_a_wrong_token_is_a_clear_error(shadepipe_bin, tmp_path, token_service):
    address, _ = token_service
    bad = tmp_path / "bad"
    bad.write_text("guess\n")
    run = grade(shadepipe_bin, ASSIGNMENT, SUBMISSIONS, "-o", tmp_path / "out", "--only",
                "correct", "--connect", address, "--auth-token-file", bad)
    assert run.returncode == 5
    assert f"{address} refused the token: " in run.stderr
    assert not (tmp_path / "out" / "summary.json").exists()


def test_without_the_token_nothing_is_graded(shadepipe_bin, tmp_path, token_service):
    """The service refuses the first request and closes: every scene is the grader's
    failure ("ungraded"), none the student's."""
    address, _ = token_service
    run = grade(shadepipe_bin, ASSIGNMENT, SUBMISSIONS, "-o", tmp_path, "-q", "--only",
                "correct", "--connect", address)
    result = json.loads((tmp_path / "correct" / "result.json").read_text())
    assert {s["verdict"] for s in result["scenes"]} == {"ungraded"}
    assert result["scenes"][0]["error"]["code"] == "unauthorized"
    assert result["gradable"] is False
    assert run.returncode == 5  # the service was lost


@pytest.mark.parametrize("args, message", [
    (["--connect", "unix:/x", "--in-process"], "--connect and --in-process exclude each other"),
    (["--auth-token-file", "t"], "--auth-token-file needs --connect (a child service needs no token)"),
])
def test_connect_usage_errors(shadepipe_bin, tmp_path, args, message):
    run = grade(shadepipe_bin, ASSIGNMENT, SUBMISSIONS, "-o", tmp_path, *args)
    assert run.returncode == 2
    assert run.stderr == f"shadepipe grade: {message}; see shadepipe grade --help\n"


def test_bytes_that_are_not_utf8_in_a_students_source_do_not_stop_the_grader(shadepipe_bin,
                                                                             tmp_path):
    """A Latin-1 comment on the line of a compile error is quoted in every results file as
    U+FFFD; the files are written and the run exits 0."""
    sub = tmp_path / "s"
    shutil.copytree(SUBMISSIONS / "compile_error", sub)
    frag = (sub / "phong.frag").read_bytes().split(b"\n")
    frag[34] += b" // caf\xe9 na\xefve"  # line 35, where the error is reported
    (sub / "phong.frag").write_bytes(b"\n".join(frag))
    run = grade(shadepipe_bin, ASSIGNMENT, sub, "--single", "-o", tmp_path / "out", "-q",
                "--format", "json", "--format", "gradescope", "--format", "prairielearn",
                "--format", "junit", "--format", "html")
    assert run.returncode == 0, run.stderr
    gradescope = json.loads((tmp_path / "out" / "gradescope.json").read_text())
    assert "caf\ufffd na\ufffdve" in gradescope["tests"][0]["output"]
    prairielearn = json.loads((tmp_path / "out" / "prairielearn.json").read_text())
    assert prairielearn["gradable"] is True and prairielearn["score"] == 0.3
    assert json.loads((tmp_path / "out" / "s" / "result.json").read_text())["score"] == 3
