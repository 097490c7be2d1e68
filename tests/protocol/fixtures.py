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
