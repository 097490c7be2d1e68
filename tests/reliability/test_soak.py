"""The soak, short: bench/soak.py with 2,500 seeded requests (the long run is 100,000, see
SECURITY.md), its report read back and checked here once more, kind by kind.

Exact: every kind of bad input gets its one error code, every time (the seed fixes how many
of each were sent). Renders, compares and shaders that fail to compile may instead get
`worker_crashed` when the soak's own kills land on them, never more often than it killed;
every endless loop gets `timeout` (or `worker_crashed`). The supervisor's fd, thread and
child counts are the same at every checkpoint, and the service exits 0 on SIGTERM.

The RSS slopes are printed but not checked here: over 2,500 requests they measure the
warm-up of llvmpipe's allocator, not a leak (soak.py checks them from 20,000 requests on).
"""

import json
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXACT = {"info": "ok", "malformed_json": "invalid_json", "not_utf8": "invalid_utf8",
         "header_too_large": "header_too_large", "invalid_field": "invalid_request",
         "over_limit": "limit_exceeded", "blob_over_limit": "limit_exceeded",
         "broken_gltf": "invalid_gltf", "churn_truncated": "truncated"}
MAY_CRASH = {"render": "ok", "compare": "ok", "churn": "ok", "shader_compile": "shader_compile",
             "hang": "timeout"}


def test_short_soak(shadepipe_bin, tmp_path):
    out = tmp_path / "soak.json"
    p = subprocess.run([sys.executable, str(ROOT / "bench" / "soak.py"), "--bin", shadepipe_bin,
                        "--requests", "2500", "--seed", "1", "--checkpoint-every", "500",
                        "--hang-every", "600", "--kill-every", "600", "--churn-every", "250",
                        "--json", str(out)], capture_output=True, text=True, timeout=500)
    print(p.stderr)
    report = json.loads(out.read_text())
    assert p.returncode == 0, [c for c in report["checks"].items() if not c[1]["ok"]]
    assert report["answered"] == report["sent"] >= 2500
    sent, replies = report["sent_by_kind"], report["replies_by_kind"]
    assert set(sent) == set(EXACT) | set(MAY_CRASH), sent  # every kind was in the mix
    for kind, code in EXACT.items():
        assert replies[kind] == {code: sent[kind]}, kind
    crashed = 0
    for kind, code in MAY_CRASH.items():
        got = dict(replies[kind])
        crashed += got.pop("worker_crashed", 0)
        assert set(got) <= {code}, (kind, replies[kind])
        assert sum(replies[kind].values()) == sent[kind], kind
    assert crashed <= sum(report["kills"].values())
    assert sum(report["kills"].values()) >= 1 and replies["hang"].get("timeout", 0) >= 1
    assert report["errors_by_code"].get("internal", 0) == 0
    checkpoints = report["checkpoints"]
    assert len(checkpoints) >= 6  # the baseline and one every 500 requests
    for key in ("fds", "threads", "children"):
        assert len({c[key] for c in checkpoints}) == 1, (key, [c[key] for c in checkpoints])
    assert {c["threads"] for c in checkpoints} == {1}  # one thread, one poll() loop
    assert {c["children"] for c in checkpoints} == {report["workers"]}
