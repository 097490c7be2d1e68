"""Runs the client tests against the package in this tree and the executable named by
SHADEPIPE_BIN."""

import os
import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))


@pytest.fixture(scope="session")
def shadepipe_bin():
    path = os.environ.get("SHADEPIPE_BIN")
    if not path or not os.access(path, os.X_OK):
        pytest.fail("SHADEPIPE_BIN must name the built shadepipe executable")
    return path
