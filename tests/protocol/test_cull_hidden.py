"""`--cull-hidden` through the real executable: by default the reply's
`stats.hidden_triangles` counts the far side of a sphere that was not drawn, `never` draws
every triangle, both give the same PNG bytes, `info` reports the choice, and a bad value
is a command-line error naming the flag."""

import subprocess

from fixtures import one_reply
from wire import image_of

# The default scene's 64 x 32 sphere from 3 radii away, with MSAA: two thirds are hidden.
SPHERE = {"width": 96, "height": 96, "msaa": 4}


def test_default_leaves_out_the_far_side_and_never_draws_it_all(serve):
    auto = one_reply(serve, SPHERE).header["stats"]
    never = one_reply(serve, SPHERE, "--cull-hidden", "never").header["stats"]
    assert auto["triangles"] == never["triangles"] == 64 * 31 * 2
    assert auto["hidden_triangles"] > auto["triangles"] // 2
    assert never["hidden_triangles"] == 0


def test_both_choices_give_the_same_bytes(serve):
    for request in (SPHERE, {**SPHERE, "shading": "flat"},
                    {**SPHERE, "objects": [{"mesh": {"primitive": "torus"}}]}):
        auto = one_reply(serve, request)
        never = one_reply(serve, request, "--cull-hidden", "never")
        assert auto.header["stats"]["hidden_triangles"] > 0, request
        assert image_of(auto) == image_of(never), request


def test_info_reports_the_choice(serve):
    s = serve("--cull-hidden", "never")
    assert s.info()["renderer"]["cull_hidden"] == "never"
    s.close_stdin()
    assert s.wait() == 0, s.stderr()


def test_a_bad_value_is_a_command_line_error(shadepipe_bin):
    for command in (["serve"], ["render", "-o", "/dev/null"], ["compare", "a", "b"]):
        p = subprocess.run([shadepipe_bin, *command, "--cull-hidden", "sometimes"],
                           input=b"{}", capture_output=True, timeout=60)
        assert p.returncode == 2, (command, p.stderr)
        assert b"--cull-hidden needs auto or never" in p.stderr
        assert b'"sometimes"' in p.stderr
