"""`--render-threads`: the cores are shared out among the workers by default, an explicit
count and LP_NUM_THREADS in the environment win, `info` reports what the workers use, and
the images do not depend on it (tests/reliability/test_determinism.py compares the bytes
across thread counts)."""

import os
import subprocess

from wire import SMALL, image_of, request


def threads_of(serve, *args, env=None):
    s = serve(*args, env=env)
    info = s.info()
    reply = s.call(request("r", SMALL))
    s.close_stdin()
    assert s.wait() == 0, s.stderr()
    assert reply.ok, reply.header
    return info["renderer"]["render_threads"], image_of(reply)


def test_cores_are_shared_out_among_the_workers(serve):
    cores = os.cpu_count()
    preset = os.environ.get("LP_NUM_THREADS")  # then it wins everywhere
    def expect(n):
        return max(1, int(preset)) if preset is not None else n
    one, image = threads_of(serve)
    assert one == expect(cores)
    two, image_two = threads_of(serve, "--workers", "2")
    assert two == expect(max(1, cores // 2))
    many, _ = threads_of(serve, "--workers", str(2 * cores))
    assert many == expect(1)
    assert image_two == image


def test_an_explicit_count_and_the_environment_win(serve):
    if "LP_NUM_THREADS" not in os.environ:
        assert threads_of(serve, "--render-threads", "3")[0] == 3
    assert threads_of(serve, "--render-threads", "3", env={"LP_NUM_THREADS": "4"})[0] == 4


def test_a_bad_count_is_a_command_line_error(shadepipe_bin):
    for value in ("0", "-1", "two"):
        p = subprocess.run([shadepipe_bin, "serve", "--render-threads", value], input=b"",
                           capture_output=True, timeout=60)
        assert p.returncode == 2, (value, p.stderr)
        assert b"--render-threads needs an integer of at least 1" in p.stderr
