"""SIGKILL and SIGSTOP of the render worker at random phases of its life, round after round:
while it is idle, while it starts (before its context exists), right after requests were
sent (queued, or being read), at a random moment of a render or of writing its reply, and
between two pipelined requests. After each fault:

- every request is answered exactly once, in order, by id;
- no frame is torn: every reply validates against the reply schema and every PNG decodes
  whole (chunk CRCs, zlib stream, size);
- only the request the worker held can fail, with the fault's code (worker_crashed for a
  kill, timeout for a stop: the deadline of --timeout-ms finds a worker stopped mid-render;
  one stopped while idle, starting or before reading its request is replaced at once), and
  at most one request per fault;
- the service answers within 2 s of the fault and of every reply after it (the contract
  bound of issue 8), and the next request after the round is served.

CI runs ROUNDS (default 40, seeded) rounds; the long run is
    SHADEPIPE_FAULT_ROUNDS=1000 ctest --test-dir build -R reliability_signals
(or the same variable with pytest on this file). SHADEPIPE_FAULT_SEED picks the sequence.

The random delays before a timed fault are not synchronisation: they choose where in a
request the fault lands, and every outcome that point can produce is accepted. Everything
else waits on what the service writes or on the process table.
"""

import os
import random
import signal
import statistics
import threading
import time
from collections import Counter

from conftest import rounds
from soak import children_of, verify_png
from wire import SMALL, request

TIMEOUT_MS = 1000
GAP_S = 2.0  # the contract: the service answers within 2 s of a fault
ROUNDS = rounds("SHADEPIPE_FAULT_ROUNDS", 40)
SEED = rounds("SHADEPIPE_FAULT_SEED", 8)

# Tens of ms warm on llvmpipe, so that a timed fault lands before, during and after the
# render; about 150 ms cold (a fresh worker JITs its shaders at the first draw), far below
# TIMEOUT_MS even on a loaded CI machine.
MEDIUM = dict(SMALL, width=256, height=256, msaa=4,
              objects=[{"mesh": {"primitive": "sphere", "slices": 128, "stacks": 64}}])
# A 4 MiB uncompressed PNG: the worker spends a while encoding and writing it.
BIG = dict(SMALL, width=1024, height=1024, output={"compression": 0})
PHASES = ["idle", "starting", "queued", "timed", "between"]
FAULT_CODE = {signal.SIGKILL: "worker_crashed", signal.SIGSTOP: "timeout"}


def send_signal(pid, sig):
    try:
        os.kill(pid, sig)
    except ProcessLookupError:
        pass


def new_child(supervisor, old, before, deadline_s=GAP_S):
    """The worker started after `old` died: a child of the supervisor that is not among
    `before`, its children when the fault was sent. Waits on the process table, not a clock.
    (Not merely "not `old`": the supervisor starts a replacement without waiting for the
    worker it killed to be reaped, and on a loaded machine the killed worker's last thread
    can take 0.1 s and more to exit, so a worker killed one round earlier can still be
    listed, a zombie, when the next round begins: CI's clean run failed that way.)"""
    end = time.monotonic() + deadline_s
    while time.monotonic() < end:
        kids = [k for k in children_of(supervisor) if k != old and k not in before]
        if kids:
            return kids[0]
        os.sched_yield()
    raise AssertionError(f"no new worker within {deadline_s} s of killing {old}")


def children_once_reaped(supervisor, pid, deadline_s=GAP_S):
    """The supervisor's children once only `pid` is left, or as they are at the deadline: a
    worker killed in the last round can still be exiting (its last thread), unreaped, when
    the last reply has come, as for new_child. Waits on the process table, not a clock."""
    end = time.monotonic() + deadline_s
    kids = children_of(supervisor)
    while kids != [pid] and time.monotonic() < end:
        os.sched_yield()
        kids = children_of(supervisor)
    return kids


class Round:
    """Reads replies and keeps the longest wait since the fault or the previous reply."""

    def __init__(self, s):
        self.s = s
        self.fault_at = None
        self.last = None
        self.worst_gap = 0.0

    def fault(self, pid, sig):
        send_signal(pid, sig)
        self.fault_at = self.last = time.monotonic()

    def reply(self):
        r = self.s.reply()
        now = time.monotonic()
        if self.last is not None:
            self.worst_gap = max(self.worst_gap, now - self.last)
            self.last = now
        return r


def check_image(r, scene):
    (png,) = r.blobs
    assert verify_png(png, scene["width"], scene["height"])


def test_sigkill_and_sigstop_at_random_phases(serve):
    rng = random.Random(SEED)
    s = serve("--workers", "1", "--timeout-ms", str(TIMEOUT_MS), "--quiet")
    sup = s.proc.pid
    assert s.call(request("warm", MEDIUM)).ok
    durations = []
    for i in range(3):
        t0 = time.monotonic()
        assert s.call(request(f"warm{i}", MEDIUM)).ok
        durations.append(time.monotonic() - t0)
    render_s = statistics.median(durations)

    sent, answered, outcomes = [], Counter(), Counter()
    worst_gap = 0.0
    for rnd in range(ROUNDS):
        sig = rng.choice([signal.SIGKILL, signal.SIGSTOP])
        phase = rng.choice(PHASES)
        scenes = [rng.choice([MEDIUM, MEDIUM, BIG])
                  for _ in range(rng.randint(2 if phase == "between" else 1, 3))]
        ids = [f"{rnd}.{j}" for j in range(len(scenes))]
        batch = b"".join(request(i, sc) for i, sc in zip(ids, scenes))
        sent += ids
        (pid,) = [w["pid"] for w in s.info()["workers"]]
        rd = Round(s)
        replies, timer = [], None
        if phase == "idle":
            rd.fault(pid, sig)
            s.send(batch)
        elif phase == "starting":
            before = children_of(sup)
            send_signal(pid, signal.SIGKILL)  # set-up: the fault lands on its successor
            rd.fault(new_child(sup, pid, before), sig)
            s.send(batch)
        elif phase == "queued":
            s.send(batch)
            rd.fault(pid, sig)
        elif phase == "timed":
            s.send(batch)
            delay = rng.uniform(0, render_s * 1.5 * len(scenes))
            timer = threading.Timer(delay, rd.fault, args=(pid, sig))
            timer.start()
        else:  # between: the worker has just answered one request and holds the next
            s.send(batch)
            replies.append(rd.reply())
            rd.fault(pid, sig)
        while len(replies) < len(ids):
            replies.append(rd.reply())
        if timer:
            timer.join()  # a fault that came after the last reply still precedes the probe
        # The next request: answered within the bound too. A stop that lands after the
        # worker has started rendering this request costs it a timeout (then one more).
        s.send(request(f"p{rnd}"))
        probes = [rd.reply()]
        if probes[0].code == "timeout" and sig == signal.SIGSTOP:
            s.send(request(f"q{rnd}"))
            probes.append(rd.reply())
        sent += [p.id for p in probes]

        assert [r.id for r in replies] == ids, [r.header for r in replies]
        assert rd.fault_at is not None
        failed = [r for r in replies + probes if not r.ok]
        assert len(failed) <= 1, (sig.name, phase, [r.header for r in failed])
        for r in failed:
            assert r.code == FAULT_CODE[sig], (sig.name, phase, r.header)
            if sig == signal.SIGKILL:
                assert "SIGKILL" in r.header["error"]["message"] and str(pid) in r.header[
                    "error"]["message"]
        for r, scene in zip(replies, scenes):
            if r.ok:
                check_image(r, scene)
        assert probes[-1].ok, (sig.name, phase, probes[-1].header)
        check_image(probes[-1], SMALL)
        assert rd.worst_gap < GAP_S, (sig.name, phase, rd.worst_gap)
        worst_gap = max(worst_gap, rd.worst_gap)
        for r in replies + probes:
            answered[r.id] += 1
        outcomes[(sig.name, phase, failed[0].code if failed else "ok")] += 1

    assert sorted(answered) == sorted(sent) and set(answered.values()) == {1}
    (pid,) = [w["pid"] for w in s.info()["workers"]]
    # Nothing stopped, nothing unreaped is left behind (within the 2 s a fault may take).
    assert children_once_reaped(sup, pid) == [pid]
    print(f"\n{ROUNDS} rounds, seed {SEED}, {len(sent)} requests answered once each, "
          f"worst gap {worst_gap:.2f} s, a render {render_s * 1000:.0f} ms")
    for key, n in sorted(outcomes.items()):
        print(f"  {key[0]:<8} {key[1]:<9} {key[2]:<15} {n}")
    s.close_stdin()
    assert s.wait() == 0, s.stderr()


def test_a_worker_stopped_while_idle_is_replaced_before_the_next_request(serve):
    """SIGSTOP on an idle worker, twice: the supervisor sees the stop, replaces the worker,
    and the next request is served by the new one; it does not wait out --timeout-ms (60 s
    here, far above the 2 s of new_child) on the stopped one. (SIGTSTP is handled the same
    way, but the kernel discards it for a process group left orphaned, as a test run from a
    background job can be, so only SIGSTOP stops a worker whatever runs the tests.)"""
    s = serve("--workers", "1", "--timeout-ms", "60000", "--quiet")
    assert s.call(request("warm")).ok
    for sig in (signal.SIGSTOP, signal.SIGSTOP):
        (pid,) = [w["pid"] for w in s.info()["workers"]]
        before = children_of(s.proc.pid)
        os.kill(pid, sig)
        new = new_child(s.proc.pid, pid, before)
        t0 = time.monotonic()
        r = s.call(request(f"after-{new}"))
        assert r.ok, r.header
        assert r.header["stats"]["worker_pid"] == new != pid
        assert time.monotonic() - t0 < GAP_S
    s.close_stdin()
    assert s.wait() == 0, s.stderr()
