"""The fixtures the protocol, grading and reliability tests share (each conftest.py imports
them): `shadepipe_bin` (SHADEPIPE_BIN, checked once per session) and `serve`, which starts
`shadepipe serve` processes through wire.Serve and kills each at the end of its test."""

import os
from unittest import mock

import pytest

import wire


@pytest.fixture(scope="session", autouse=True)
def shadepipe_bin():
    path = os.environ.get("SHADEPIPE_BIN")
    if not path or not os.access(path, os.X_OK):
        pytest.fail("SHADEPIPE_BIN must name the built shadepipe executable")
    return path


@pytest.fixture
def serve():
    """serve(*args, env=None) -> wire.Serve; every process is killed at the end of the test."""
    started = []

    def start(*args, env=None):
        # wire.Serve starts the child with this process's environment (SHADEPIPE_BIN
        # included), so an env is applied around the start only.
        with mock.patch.dict(os.environ, env or {}):
            s = wire.Serve(*args)
        started.append(s)
        return s

    yield start
    for s in started:
        s.kill()


def one_reply(serve, scene=None, *args):
    """One render request (wire.SMALL unless a scene is given) on a fresh `shadepipe serve
    ARGS...`, which must answer it and exit 0 at the end of stdin; returns the reply."""
    s = serve(*args)
    s.send(wire.request("r", scene))
    s.close_stdin()
    (r,) = s.replies(1)
    assert s.wait() == 0, s.stderr()
    assert r.ok, r.header
    return r

