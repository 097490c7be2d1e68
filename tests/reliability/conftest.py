"""Fixtures of the reliability tests: the shadepipe binary (SHADEPIPE_BIN) and `serve`
processes through tests/protocol/wire.py (each killed at the end of its test). The tests
also share bench/soak.py's helpers (the PNG decoder, the supervisor's children and fds from
/proc), which this puts on the import path with tests/protocol."""

import os
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT / "tests" / "protocol"))
sys.path.insert(0, str(ROOT / "bench"))

import wire  # noqa: E402,F401
from fixtures import serve, shadepipe_bin  # noqa: E402,F401


def rounds(name, default):
    """A count a long run raises through the environment (SHADEPIPE_FAULT_ROUNDS, ...)."""
    return int(os.environ.get(name, default))
