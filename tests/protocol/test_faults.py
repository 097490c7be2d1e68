"""Faults: a worker killed with SIGKILL at random points of a request, a request past its
deadline, workers recycled, clients that vanish mid-reply or mid-message. In each case the
one request concerned gets an error reply (or none, when its client is gone), and every
other request is answered while the service goes on.

The only waits are on what the service writes. The random delays before a SIGKILL are not
synchronisation: they choose the point of the request at which the fault lands, and every
outcome that point can produce is accepted.
"""

import os
import random
import signal
import threading

import pytest

from wire import HUGE, HUGE_TIMEOUT_MS, SMALL, frame, png_size, request

# A request that keeps a worker busy for a while (tens of ms on llvmpipe), so that a random
# kill lands before, during and after it.
MEDIUM = dict(SMALL, width=384, height=384, msaa=4,
              objects=[{"mesh": {"primitive": "sphere", "slices": 256, "stacks": 128}}])


def kill_quietly(pid):
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def worker_pids(s):
    return [w["pid"] for w in s.info()["workers"]]


@pytest.mark.parametrize("seed", [1, 2])
def test_sigkill_worker_at_random_points(serve, seed):
    """Kills the worker before the request is sent, or at a random moment after: while it
    starts, while the request waits in its socket, mid-render (a cold render here takes a
    few hundred ms on llvmpipe), or once it is idle again."""
    rng = random.Random(seed)
    s = serve("--workers", "1")
    outcomes = []
    for round_ in range(6):
        (pid,) = worker_pids(s)
        timer = None
        if rng.random() < 0.25:
            kill_quietly(pid)
            s.send(request(f"r{round_}", MEDIUM))
        else:
            s.send(request(f"r{round_}", MEDIUM))
            timer = threading.Timer(rng.uniform(0, 0.8), kill_quietly, args=(pid,))
            timer.start()
        r = s.reply()
        if timer:
            timer.join()
        assert r.id == f"r{round_}"
        assert r.ok or r.code == "worker_crashed", r.header
        if not r.ok:
            assert "SIGKILL" in r.header["error"]["message"]
            assert str(pid) in r.header["error"]["message"]
        outcomes.append(r.code or "ok")
        # The next request is served, whether the kill hit a render, an idle worker, or a
        # worker that had not yet read its request (then that request goes to the next one).
        after = s.call(request(f"after{round_}"))
        assert after.ok, after.header
        assert after.header["stats"]["worker_pid"] != pid
    print(f"\nseed {seed}: {outcomes}")
    s.close_stdin()
    assert s.wait() == 0, s.stderr()


def test_sigkill_costs_only_the_requests_the_worker_held(serve):
    s = serve("--workers", "2")
    pids = worker_pids(s)
    assert len(pids) == 2
    ids = list(range(30))
    s.send(b"".join(request(i, MEDIUM) for i in ids))
    first = s.reply()  # the workers are up and busy with the rest now
    assert first.ok
    kill_quietly(pids[0])
    replies = [first] + s.replies(len(ids) - 1)
    assert [r.id for r in replies] == ids
    # At most the two the killed worker held: one being drawn and the one before it being
    # encoded (api/PROTOCOL.md, "Crashes"); whether it held two depends on when the kill
    # lands, so one or two may be lost, never a request it had not read.
    crashed = [r for r in replies if not r.ok]
    assert len(crashed) <= 2, [r.header for r in crashed]
    assert all(r.code == "worker_crashed" for r in crashed)
    assert all(str(pids[0]) in r.header["error"]["message"] for r in crashed)
    assert sum(r.ok for r in replies) >= len(ids) - 2
    assert pids[0] not in worker_pids(s)
    s.close_stdin()
    assert s.wait() == 0


def test_request_past_deadline_gets_timeout_and_others_are_served(serve):
    s = serve("--workers", "1", "--timeout-ms", str(HUGE_TIMEOUT_MS))
    warm = s.call(request("warm"))
    assert warm.ok
    pid = warm.header["stats"]["worker_pid"]
    s.send(request("huge", HUGE) + request("next") + request("after"))
    huge, nxt, after = s.replies(3)
    assert huge.code == "timeout" and huge.id == "huge"
    assert "--timeout-ms" in huge.header["error"]["message"]
    assert nxt.ok and after.ok
    assert nxt.header["stats"]["worker_pid"] != pid  # the stuck worker was replaced
    assert pid not in worker_pids(s)
    s.close_stdin()
    assert s.wait() == 0


def test_deadline_with_two_workers_does_not_hold_up_the_rest(serve):
    s = serve("--workers", "2", "--timeout-ms", str(HUGE_TIMEOUT_MS))
    s.send(request("huge", HUGE) + b"".join(request(i) for i in range(20)))
    huge, *rest = s.replies(21)
    assert huge.code == "timeout"
    assert [r.id for r in rest] == list(range(20)) and all(r.ok for r in rest)
    s.close_stdin()
    assert s.wait() == 0


def test_workers_are_recycled_after_max_requests(serve):
    s = serve("--workers", "1", "--max-requests", "3")
    pids = []
    for i in range(7):
        r = s.call(request(i))
        assert r.ok
        pids.append(r.header["stats"]["worker_pid"])
    assert pids[0] == pids[1] == pids[2]
    assert pids[3] == pids[4] == pids[5] != pids[0]
    assert pids[6] not in (pids[0], pids[3])
    s.close_stdin()
    assert s.wait() == 0


def test_client_closing_mid_reply_costs_nothing_else(serve, tmp_path):
    s = serve("--listen", f"unix:{tmp_path}/f.sock", "--workers", "2")
    # Uncompressed 1024x1024 PNGs, 4 MiB each: far more than the socket buffers hold, so
    # the service is still writing when the client goes.
    big = dict(SMALL, width=1024, height=1024, output={"compression": 0})
    gone = s.connect()
    gone.send(b"".join(request(i, big) for i in range(8)))
    header_line = gone.file.readline()
    assert b'"ok":true' in header_line
    gone.file.read(1000)
    gone.close()

    with s.connect() as c:
        c.send(b"".join(request(i) for i in range(10)))
        replies = c.replies(10)
        assert [r.id for r in replies] == list(range(10)) and all(r.ok for r in replies)
    with s.connect() as c:
        info = c.call(frame({"op": "info", "id": "i"}))
        assert info.ok and len(info.header["workers"]) == 2
    s.signal(signal.SIGTERM)
    assert s.wait() == 0, s.stderr()


def test_client_vanishing_mid_message(serve, tmp_path):
    s = serve("--listen", f"unix:{tmp_path}/g.sock")
    c = s.connect()
    c.send(request(1) + frame({"id": 2, "blobs": [100000]}, [b"x" * 10]))
    assert c.reply().ok
    c.close()  # mid-blob, and nobody to tell
    c = s.connect()
    c.send(b'{"id": 3, "width": 6')
    c.close()  # mid-header
    with s.connect() as d:
        r = d.call(request("alive"))
        assert r.ok and png_size(r.blobs[0]) == (64, 64)
    s.signal(signal.SIGTERM)
    assert s.wait() == 0


def test_stdio_reader_gone_mid_reply_exits_cleanly(serve):
    s = serve()
    big = dict(SMALL, width=1024, height=1024, output={"compression": 0})
    s.send(b"".join(request(i, big) for i in range(4)))
    s.stdout.readline()
    s.stdout.close()  # the reader of stdout goes away
    s.proc.stdout.close()
    assert s.wait() == 0, s.stderr()
