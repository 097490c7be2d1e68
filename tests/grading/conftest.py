"""Fixtures of the grading tests: the shadepipe binary (SHADEPIPE_BIN), `serve` processes
through tests/protocol/wire.py (killed at the end of each test), and the worked example."""

import json
import pathlib
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT / "tests" / "protocol"))

import wire  # noqa: E402,F401
from fixtures import serve, shadepipe_bin  # noqa: E402,F401

EXAMPLE = ROOT / "examples" / "grading"


@pytest.fixture(scope="session")
def expected():
    return json.loads((EXAMPLE / "expected.json").read_text())["verdicts"]


def program(student, name):
    d = EXAMPLE / "submissions" / student
    return {"vertex": (d / f"{name}.vert").read_text(), "fragment": (d / f"{name}.frag").read_text()}
