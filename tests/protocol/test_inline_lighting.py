"""`--inline-lighting` through the real executable: the reply's `stats.inlined_draws` says
which path drew (constants for `always`, uniforms for `never`, and `auto` by the size of the
work), `info` reports the choice, the two paths give images within one level of each other,
and a bad value is a command-line error naming the flag."""

import subprocess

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


def test_both_paths_draw_the_same_image_to_one_level(serve, shadepipe_bin, tmp_path):
    paths = []
    for choice in ("never", "always"):
        path = tmp_path / f"{choice}.png"
        path.write_bytes(image_of(one_reply(serve, LARGE, "--inline-lighting", choice)))
        paths.append(str(path))
    # One 8-bit level is 0.00392: --fail 0.004 fails any pixel off by two levels or more, and
    # --warn 0.004 lets the one-level differences pass (api/NUMERICS.md: the folded
    # constants and the integer powers round differently from the uniform path).
    p = subprocess.run([shadepipe_bin, "compare", *paths, "--fail", "0.004", "--warn", "0.004"],
                       capture_output=True, timeout=60)
    assert p.returncode == 0, p.stdout.decode() + p.stderr.decode()


def test_a_bad_value_is_a_command_line_error(shadepipe_bin):
    for command in (["serve"], ["render", "-o", "/dev/null"]):
        p = subprocess.run([shadepipe_bin, *command, "--inline-lighting", "sometimes"],
                           input=b"{}", capture_output=True, timeout=60)
        assert p.returncode == 2, (command, p.stderr)
        assert b"--inline-lighting needs auto, always or never" in p.stderr
        assert b'"sometimes"' in p.stderr
