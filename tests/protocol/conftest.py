"""Fixtures of the protocol and fault tests: `serve` starts `shadepipe serve` processes
(found through SHADEPIPE_BIN) and makes sure none outlives its test."""

import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))

import wire  # noqa: E402


@pytest.fixture(scope="session", autouse=True)
def shadepipe_bin():
    path = os.environ.get("SHADEPIPE_BIN")
    if not path or not os.access(path, os.X_OK):
        pytest.fail("SHADEPIPE_BIN must name the built shadepipe executable")
    return path


@pytest.fixture
def serve():
    """serve(*args) -> wire.Serve; every process is killed at the end of the test."""
    started = []

    def start(*args):
        s = wire.Serve(*args)
        started.append(s)
        return s

    yield start
    for s in started:
        s.kill()
