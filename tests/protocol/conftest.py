"""Fixtures of the protocol and fault tests: `serve` starts `shadepipe serve` processes
(found through SHADEPIPE_BIN) and makes sure none outlives its test (fixtures.py)."""

import os
import sys

sys.path.insert(0, os.path.dirname(__file__))

from fixtures import serve, shadepipe_bin  # noqa: E402,F401
