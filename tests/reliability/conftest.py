"""Fixtures of the reliability tests: the shadepipe binary (SHADEPIPE_BIN) and `serve`
processes through tests/protocol/wire.py (each killed at the end of its test). The tests
also share bench/soak.py's helpers (the PNG decoder, the supervisor's children and fds from
/proc), which this puts on the import path with tests/protocol."""

import os
import pathlib
import sys
from unittest import mock

import pytest

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT / "tests" / "protocol"))
sys.path.insert(0, str(ROOT / "bench"))

import wire  # noqa: E402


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


def rounds(name, default):
    """A count a long run raises through the environment (SHADEPIPE_FAULT_ROUNDS, ...)."""
    return int(os.environ.get(name, default))
