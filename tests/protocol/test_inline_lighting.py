"""`--inline-lighting` through the real executable: the reply's `stats.inlined_draws` says
which path drew (constants for `always`, uniforms for `never`, and `auto` by the size of the
work or because the worker drew the same values before), `info` reports the choice, the two
paths give the same image, and a bad value is a command-line error naming the flag."""

import subprocess

import wire
from fixtures import one_reply
from wire import SMALL, image_of

# 2^21 of width x height x lights: `auto` compiles the lighting in.
LARGE = {"width": 1024, "height": 1024,
         "lights": [{"position": [2, 2, 2, 1]}, {"position": [-2, 2, 2, 1]}],
         "objects": [{"mesh": {"primitive": "sphere", "slices": 16, "stacks": 8}}]}


def test_each_choice_says_which_path_drew(serve):
    assert one_reply(serve, SMALL, "--inline-lighting", "always").header["stats"][
        "inlined_draws"] == 1
    assert one_reply(serve, SMALL, "--inline-lighting", "never").header["stats"][
        "inlined_draws"] == 0
    assert one_reply(serve, SMALL).header["stats"]["inlined_draws"] == 0  # auto, 64x64
    assert one_reply(serve, LARGE).header["stats"]["inlined_draws"] == 1  # auto, 2^21


def test_info_reports_the_choice(serve):
    for args, want in (((), "auto"), (("--inline-lighting", "never"), "never")):
        s = serve(*args)
        renderer = s.info()["renderer"]
        assert renderer["inline_lighting"] == want
        assert renderer["shader_cache"] is None
        s.close_stdin()
        assert s.wait() == 0, s.stderr()


def test_auto_compiles_in_values_once_their_repeats_pay_and_draws_the_same_bytes(serve):
    # 512 x 512 x 2 lights = 2^19 a request: the 2^21 that pays for a compile at the 4th.
    scene = dict(LARGE, width=512, height=512)
    s = serve()
    for i in range(5):
        s.send(wire.request(f"r{i}", scene))
    s.close_stdin()
    replies = s.replies(5)
    assert s.wait() == 0, s.stderr()
    assert [r.header["stats"]["inlined_draws"] for r in replies] == [0, 0, 0, 1, 1]
    assert len({image_of(r) for r in replies}) == 1


def test_both_paths_draw_the_same_image(serve):
    # The same bits (shaders/lighting.glsl): the same pixels, so the same PNG bytes.
    never, always = (image_of(one_reply(serve, LARGE, "--inline-lighting", choice))
                     for choice in ("never", "always"))
    assert never[:8] == b"\x89PNG\r\n\x1a\n"
    assert never == always


def test_a_bad_value_is_a_command_line_error(shadepipe_bin):
    for command in (["serve"], ["render", "-o", "/dev/null"]):
        p = subprocess.run([shadepipe_bin, *command, "--inline-lighting", "sometimes"],
                           input=b"{}", capture_output=True, timeout=60)
        assert p.returncode == 2, (command, p.stderr)
        assert b"--inline-lighting needs auto, always or never" in p.stderr
        assert b'"sometimes"' in p.stderr
