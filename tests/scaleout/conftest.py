"""Fixtures of the scale-out tests: the protocol tests' `serve` and `shadepipe_bin`
(tests/protocol/fixtures.py), and `haproxy`, which starts HAProxy on the configuration of
deploy/haproxy/ with this test's ports."""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "protocol"))
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "api", "python"))
sys.path.insert(0, os.path.dirname(__file__))

from fixtures import serve, shadepipe_bin  # noqa: E402,F401
from balancer import haproxy  # noqa: E402,F401
