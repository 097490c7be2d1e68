"""Scale-out: ping and the agent check, clients that survive a service dying (`shadepipe
client`, the Python client), HAProxy in front of three services with one SIGKILLed and one
SIGTERMed mid-run, `grade --connect` through HAProxy, and the GNU parallel recipe.

Renders are tiny (32 x 32) so that the whole file stays within a few seconds of CPU; every
wait is on a condition (a reply read, a process exited, a status seen) with a deadline.
"""

import json
import os
import pathlib
import shutil
import signal
import socket
import subprocess
import threading
import time

import pytest

import shadepipe
import wire
from balancer import agent_address

ROOT = pathlib.Path(__file__).resolve().parents[2]
GRADING = ROOT / "examples" / "grading"


def scene(i: int) -> dict:
    """Request i of a run: 50 distinct tiny scenes, so that byte identity means something."""
    k = i % 50
    return {"id": i, "width": 32, "height": 32, "background": [k / 50, 0.2, 1 - k / 50],
            "objects": [{"mesh": {"primitive": "sphere", "slices": 8, "stacks": 6},
                         "transform": {"translate": [0.02 * (k % 7), 0, 0]}}]}


def reference_pngs(serve) -> list:
    """The 50 scenes, rendered by a single local service on stdio."""
    s = serve("--workers", "1")
    s.send(b"".join(wire.frame(scene(i)) for i in range(50)))
    s.close_stdin()
    replies = s.replies(50)
    assert s.wait() == 0, s.stderr()
    return [wire.image_of(r) for r in replies]


def agent_line(address: str) -> str:
    host, port = address[4:].rsplit(":", 1)
    with socket.create_connection((host, int(port))) as s:
        data = b""
        while chunk := s.recv(100):
            data += chunk
    return data.decode()


def wait_for(condition, what: str, deadline_s: float = 20):
    end = time.monotonic() + deadline_s
    while time.monotonic() < end:
        if condition():
            return
        time.sleep(0.01)  # polling a condition, with a deadline
    raise AssertionError(f"timed out waiting for {what}")


def children(pid: int) -> list:
    """The live children of a process (its render workers), from /proc; none once it is gone."""
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            return [int(x) for x in f.read().split()]
    except FileNotFoundError:
        return []


def worker_pids(s) -> list:
    with s.connect() as c:
        r = c.call(wire.frame({"op": "info", "id": "i"}))
    assert r.ok, r.header
    return [w["pid"] for w in r.header["workers"]]


def ping(address: str) -> dict:
    with wire.Conn(address) as c:
        r = c.call(wire.frame({"op": "ping", "id": "p"}))
    assert r.ok, r.header
    return r.header


# ---- ping and the agent check -----------------------------------------------------------


def test_ping_is_answered_without_a_worker_and_in_order(serve, tmp_path):
    token = tmp_path / "token"
    token.write_text("sesame\n")
    s = serve("--listen", f"unix:{tmp_path}/sp.sock", "--workers", "1", "--timeout-ms", "2000",
              "--auth-token-file", str(token))
    address = s.addresses[0]
    with s.connect() as c:
        assert c.call(wire.frame({"op": "auth", "token": "sesame"})).ok
        # The only worker takes a render that runs into its deadline (2 s).
        c.send(wire.request("huge", wire.HUGE) + wire.frame({"op": "ping", "id": "after"}))
        # Another connection, without the token: a ping needs none, and is answered while
        # the worker renders.
        busy = {"id": "p", "ok": True, "pong": True, "workers": 1, "free_workers": 0,
                "queued": 0, "blobs": []}
        wait_for(lambda: ping(address) == busy, "the worker busy with the render")
        huge, after = c.replies(2)  # the ping waits for the render before it, in order
        assert huge.id == "huge" and huge.code == "timeout", huge.header
        assert after.header["pong"] is True and after.id == "after"
    # Before the token, only a bare ping: anything else, or a ping with more fields, is
    # refused and the connection closed.
    with wire.Conn(address) as c:
        assert c.call(wire.frame({"op": "ping"})).header["pong"] is True
        assert c.call(wire.frame(scene(2))).code == "unauthorized"
    with wire.Conn(address) as c:
        assert c.call(wire.frame({"op": "ping", "width": 3})).code == "unauthorized"


def test_agent_reports_idle_share_and_drain(serve):
    s = serve("--listen", "tcp:127.0.0.1:0", "--agent-listen", "tcp:127.0.0.1:0",
              "--workers", "2", "--render-threads", "1", "--timeout-ms", "2000")
    agent = agent_address(s)
    wait_for(lambda: ping(s.addresses[0])["free_workers"] == 2, "two idle workers")
    assert agent_line(agent) == "up 100%\n"
    with s.connect() as c:
        c.send(wire.request("huge", wire.HUGE))  # one worker busy until its deadline
        wait_for(lambda: ping(s.addresses[0])["free_workers"] == 1, "one busy worker")
        assert agent_line(agent) == "up 50%\n"
        s.signal(signal.SIGTERM)  # the stop waits for the render
        wait_for(lambda: agent_line(agent) == "drain\n", "the agent's drain")
        assert c.reply().code == "timeout"
    assert s.wait() == 0, s.stderr()


# ---- shadepipe client ------------------------------------------------------------------


def test_client_command_resends_across_a_killed_service(serve, tmp_path, shadepipe_bin):
    pngs = reference_pngs(serve)
    path = f"unix:{tmp_path}/sp.sock"
    first = serve("--listen", path, "--workers", "1")
    n = 60
    client = subprocess.Popen([shadepipe_bin, "client", path, "--tries", "50", "--window", "8"],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE)
    writer = threading.Thread(target=lambda: (client.stdin.write(
        b"".join(wire.frame(scene(i)) for i in range(n))), client.stdin.close()))
    writer.start()
    reader = wire.Reader(client.stdout)
    replies = reader.replies(10)
    first.proc.kill()  # mid-run: 10 replies read, up to 8 more in flight
    first.wait()
    serve("--listen", path, "--workers", "1")
    replies += reader.replies(n - 10)
    writer.join()
    assert reader.at_eof()
    log = client.stderr.read().decode()
    assert client.wait(timeout=60) == 0, log
    assert "the connection was made again" in log
    assert [r.id for r in replies] == list(range(n))
    for i, r in enumerate(replies):
        assert r.ok, r.header
        assert wire.image_of(r) == pngs[i % 50], i


def test_client_command_gives_up_with_a_clear_error(tmp_path, shadepipe_bin):
    path = f"unix:{tmp_path}/nobody.sock"
    run = subprocess.run([shadepipe_bin, "client", path, "--tries", "2"],
                         input=wire.frame(scene(0)), capture_output=True, timeout=30)
    assert run.returncode == 5
    assert run.stdout == b""
    assert (f"shadepipe client: gave up on {path} after 2 tries in a row without a reply: "
            f"cannot connect to {path}: No such file or directory") in run.stderr.decode()


def test_python_client_resends_across_a_killed_service(serve, tmp_path):
    pngs = reference_pngs(serve)
    path = f"unix:{tmp_path}/sp.sock"
    first = serve("--listen", path, "--workers", "1")
    with shadepipe.Client(address=path, tries=50) as sp:
        assert sp.ping()["pong"] is True
        assert sp.render_many([scene(i) for i in range(5)]) == pngs[:5]
        first.proc.kill()
        first.wait()
        serve("--listen", path, "--workers", "1")
        assert sp.render_many([scene(i) for i in range(5, 25)]) == pngs[5:25]
        assert sp.reconnects >= 1


# ---- HAProxy ---------------------------------------------------------------------------


def backend(serve):
    return serve("--listen", "tcp:127.0.0.1:0", "--agent-listen", "tcp:127.0.0.1:0",
                 "--workers", "1", "--render-threads", "1", "--quiet")


def test_haproxy_three_services_one_killed_one_stopped(serve, haproxy):
    pngs = reference_pngs(serve)
    services = [backend(serve) for _ in range(3)]
    for s in services:
        wait_for(lambda s=s: ping(s.addresses[0])["free_workers"] == 1, "a worker up")
    pids = [set(worker_pids(s)) for s in services]
    lb = haproxy(services)
    # Each service's workers, sampled while the test runs: a worker a service replaces (under
    # a heavy load one can be) still counts as that service's.
    sampling = threading.Event()

    def sample_workers():
        while not sampling.is_set():
            for known, s in zip(pids, services):
                known.update(children(s.proc.pid))
            sampling.wait(0.01)  # a sampling interval, not a synchronisation

    sampler = threading.Thread(target=sample_workers, daemon=True)
    sampler.start()

    total, clients, batch = 600, 4, 10
    answered = [0]
    lock = threading.Condition()
    results: dict = {}
    after_stop: list = []  # replies of batches sent once only the third service was left
    stopped = threading.Event()
    errors: list = []
    reconnects: list = []

    def run_client(c: int):
        try:
            mine = list(range(c, total, clients))
            with shadepipe.Client(address=lb.address, tries=20) as sp:
                for start in range(0, len(mine), batch):
                    ids = mine[start:start + batch]
                    late = stopped.is_set()
                    replies = sp.request_many([scene(i) for i in ids])
                    with lock:
                        for i, r in zip(ids, replies):
                            assert i not in results, f"request {i} answered twice"
                            results[i] = r
                            if late:
                                after_stop.append(r)
                        answered[0] += len(ids)
                        lock.notify_all()
                reconnects.append(sp.reconnects)
        except Exception as e:  # noqa: BLE001  # reported by the main thread
            errors.append(e)
            with lock:
                lock.notify_all()

    threads = [threading.Thread(target=run_client, args=(c,)) for c in range(clients)]
    for t in threads:
        t.start()
    with lock:
        assert lock.wait_for(lambda: answered[0] >= 150 or errors, timeout=60), answered
    services[0].proc.kill()  # SIGKILL mid-run
    with lock:
        assert lock.wait_for(lambda: answered[0] >= 300 or errors, timeout=60), answered
    services[1].signal(signal.SIGTERM)  # finishes what it has read, then exits
    assert services[1].wait(timeout=60) == 0
    lb.wait_status({"sp1": "DOWN"})  # the health check saw the killed one go
    stopped.set()
    for t in threads:
        t.join(timeout=120)
    sampling.set()
    sampler.join()
    assert not errors, errors
    assert sum(reconnects) >= 1, reconnects  # at least the clients of the killed one

    assert sorted(results) == list(range(total))  # each request answered, exactly once
    for i, r in results.items():
        assert r.header["ok"] and r.header["id"] == i, r.header
        assert r.image == pngs[i % 50], i
    served_by = [sum(r.header["stats"]["worker_pid"] in p for r in results.values())
                 for p in pids]
    # Each had its share before the end (HAProxy's log says where each connection went).
    assert all(n > 0 for n in served_by), (served_by, lb.log_text()[-4000:])
    assert after_stop, "every client finished before the two services were gone"
    assert all(r.header["stats"]["worker_pid"] in pids[2] for r in after_stop)


def test_grade_through_haproxy_matches_a_local_grade(serve, haproxy, tmp_path, shadepipe_bin):
    services = [serve("--listen", "tcp:127.0.0.1:0", "--agent-listen", "tcp:127.0.0.1:0",
                      "--workers", "1", "--timeout-ms", "2000", "--quiet") for _ in range(2)]
    lb = haproxy(services)
    only = [a for name in ("correct", "compile_error", "gouraud_for_phong", "no_nl_gate")
            for a in ("--only", name)]
    common = [shadepipe_bin, "grade", str(GRADING / "assignment.json"),
              str(GRADING / "submissions"), "--quiet", "--no-images", *only]
    remote = subprocess.run([*common, "-o", str(tmp_path / "remote"), "--connect", lb.address],
                            capture_output=True, timeout=120)
    assert remote.returncode == 0, remote.stderr.decode()
    local = subprocess.run([*common, "-o", str(tmp_path / "local"), "--timeout-ms", "2000"],
                           capture_output=True, timeout=120)
    assert local.returncode == 0, local.stderr.decode()
    assert remote.stdout == local.stdout
    for name in ("correct", "compile_error", "gouraud_for_phong", "no_nl_gate"):
        a = json.loads((tmp_path / "remote" / name / "result.json").read_text())
        b = json.loads((tmp_path / "local" / name / "result.json").read_text())
        assert without_timings(a) == without_timings(b), name


def without_timings(value):
    if isinstance(value, dict):
        return {k: without_timings(v) for k, v in value.items()
                if k not in ("seconds", "stats", "elapsed_s", "render_ms", "worker_pid")}
    if isinstance(value, list):
        return [without_timings(v) for v in value]
    return value


# ---- GNU parallel ----------------------------------------------------------------------


def test_parallel_recipe_with_local_slots(tmp_path, shadepipe_bin):
    if shutil.which("parallel") is None:
        pytest.skip("GNU parallel is not installed (Debian's parallel; scripts/install-deps.sh)")
    submissions = [str(GRADING / "submissions" / n) for n in ("correct", "compile_error")]
    joblog = tmp_path / "jobs.log"
    # The recipe of deploy/haproxy/README.md, with local slots (-S :) for hosts.
    run = subprocess.run(
        ["parallel", "-S", ":", "--joblog", str(joblog), "--retries", "2", "-j", "2",
         shadepipe_bin, "grade", str(GRADING / "assignment.json"), "{}", "--single",
         "--quiet", "--no-images", "--jobs", "1", "-o", str(tmp_path / "out" / "{/}"),
         ":::", *submissions],
        capture_output=True, timeout=120, env=dict(os.environ, HOME=str(tmp_path)))
    assert run.returncode == 0, run.stderr.decode()
    rows = [line.split("\t") for line in joblog.read_text().splitlines()[1:]]
    assert len(rows) == 2 and all(r[6] == "0" for r in rows), rows  # Exitval column
    verdicts = json.loads((GRADING / "expected.json").read_text())["verdicts"]
    for path in submissions:
        name = pathlib.Path(path).name
        result = json.loads((tmp_path / "out" / name / name / "result.json").read_text())
        assert {s["name"]: s["verdict"] for s in result["scenes"]} == {
            s["name"]: verdicts[name].get(s["name"], "pass") for s in result["scenes"]}, name
        assert len(result["scenes"]) == 7


# ---- the Python package ------------------------------------------------------------------


def test_python_client_installs_as_a_package(tmp_path, shadepipe_bin):
    """`pip install api/python` (here from a copy, offline, into a folder) gives a package
    that renders, with nothing but the standard library."""
    pip = subprocess.run(["/usr/bin/python3", "-m", "pip", "--version"], capture_output=True)
    if pip.returncode != 0:
        pytest.skip("pip is not installed (Debian's python3-pip)")
    source = tmp_path / "source"
    shutil.copytree(ROOT / "api" / "python", source, ignore=shutil.ignore_patterns("tests"))
    run = subprocess.run(["/usr/bin/python3", "-m", "pip", "install", "--quiet",
                          "--no-build-isolation", "--no-deps", "--no-index", "--target",
                          str(tmp_path / "site"), str(source)], capture_output=True, timeout=120)
    assert run.returncode == 0, run.stderr.decode()
    check = subprocess.run(
        ["/usr/bin/python3", "-I", "-c",
         "import sys; sys.path.insert(0, sys.argv[1]); import shadepipe; "
         "print(shadepipe.__file__); "
         "c = shadepipe.Client(sys.argv[2]); print(len(c.render({'width': 8, 'height': 8}))); "
         "print(c.close())", str(tmp_path / "site"), shadepipe_bin],
        capture_output=True, timeout=60)
    assert check.returncode == 0, check.stderr.decode()
    path, size, status = check.stdout.decode().split()
    assert path.startswith(str(tmp_path / "site")) and int(size) > 0 and status == "0"
