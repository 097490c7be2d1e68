"""The accuracy budget through the real executable (api/REQUEST.md, "Accuracy"): the
reply's `stats.accuracy` says what the model chose (and validates against the reply
schema), fields the request gives are kept, nothing changes without "accuracy", a bad
budget names /accuracy, and `shadepipe render --accuracy` and the Python client's
`accuracy=` set the same field."""

import pathlib
import subprocess
import sys

from fixtures import one_reply
from wire import image_of

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "api" / "python"))
import shadepipe  # noqa: E402

SCENE = {"width": 64, "height": 64,
         "objects": [{"name": "ball", "mesh": {"primitive": "sphere"}},
                     {"name": "ring", "mesh": {"primitive": "torus", "slices": 20},
                      "transform": {"translate": [0.6, 0, 0.5], "scale": [0.4, 0.4, 0.4]}}]}


def test_stats_say_what_was_chosen_and_explicit_fields_stay(serve):
    stats = one_reply(serve, {**SCENE, "accuracy": 2}).header["stats"]
    acc = stats["accuracy"]
    assert acc["budget"] == 2
    assert acc["met"] is True
    assert acc["predicted_error"] <= 2
    assert acc["msaa_chosen"] is True
    ball, ring = acc["objects"]
    assert (ball["name"], ball["primitive"]) == ("ball", "sphere")
    # An exact sphere's tessellation does not matter, so it is not listed as chosen.
    assert ball["chosen"] == (["exact"] if ball["exact"] else ["slices", "stacks", "exact"])
    assert ring["slices"] == 20 and ring["chosen"] == ["stacks"]
    assert abs(sum(o["predicted_error"] for o in acc["objects"]) - acc["predicted_error"]) < 1e-3


def test_without_accuracy_nothing_changes(serve):
    plain = one_reply(serve, SCENE)
    assert "accuracy" not in plain.header["stats"]
    # A budget the given fields already meet at msaa 1 chooses nothing else when all are given.
    given = {**SCENE, "msaa": 1, "objects": [
        {"name": "ball", "mesh": {"primitive": "sphere", "slices": 64, "stacks": 32,
                                  "exact": False}},
        SCENE["objects"][1] | {"mesh": {"primitive": "torus", "slices": 20, "stacks": 10}}]}
    fixed = one_reply(serve, {**given, "accuracy": 100})
    assert fixed.header["stats"]["accuracy"]["objects"][0]["chosen"] == []
    assert image_of(fixed) == image_of(one_reply(serve, given))


def test_a_bad_budget_names_the_field(serve):
    s = serve()
    s.send(b'{"id": 1, "accuracy": -2}\n')
    s.close_stdin()
    (r,) = s.replies(1)
    s.wait()
    assert not r.ok
    assert r.header["error"]["code"] == "invalid_request"
    assert r.header["error"]["path"] == "/accuracy"


def test_render_command_option(shadepipe_bin, tmp_path):
    p = subprocess.run([shadepipe_bin, "render", "-", "-o", str(tmp_path / "a.png"),
                        "--accuracy", "0.5", "--stats"],
                       input=b'{"width": 64, "height": 64}', capture_output=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert b"accuracy: budget 0.5 levels, predicted" in p.stderr
    assert b'accuracy: object 0 "ball" (sphere): ' in p.stderr
    bad = subprocess.run([shadepipe_bin, "render", "-o", "/dev/null", "--accuracy", "0"],
                         input=b"{}", capture_output=True, timeout=60)
    assert bad.returncode == 2
    assert b"--accuracy needs a number of levels > 0" in bad.stderr


def test_python_client_keyword(shadepipe_bin):
    with shadepipe.Client(shadepipe_bin) as c:
        png = c.render({"width": 48, "height": 48}, accuracy=2)
        reply = c.request({"width": 48, "height": 48, "accuracy": 2})
    assert png == reply.image
    assert reply.header["stats"]["accuracy"]["budget"] == 2
