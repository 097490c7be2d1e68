"""A full disk under a cache directory: Mesa's shader disk cache (MESA_SHADER_CACHE_DIR) and
the service's --shader-cache DIR (program binaries in DIR/programs, Mesa's cache in
DIR/mesa). Renders must still succeed, with the same bytes as without any cache, and the
worker must not die.

How the disk is made full, without touching the host's mounts: the service runs in a mount
namespace of its own (`unshare --mount --propagation private`) in which the cache
directory is a 2 MiB tmpfs. Before the service starts, a one-shot `shadepipe render` writes
the caches there (which shows that they do write there), its entries are deleted but the
cache indexes kept, and the rest of the tmpfs is filled with zeros up to ENOSPC. The test
reaches into the namespace through /proc/PID/root/... to check the disk is full and that
nothing was stored, while it asks for shader variants no worker has compiled: each compile
is a store that meets ENOSPC. Where no tmpfs can be mounted (no CAP_SYS_ADMIN), the
fallback is RLIMIT_FSIZE 0 with SIGXFSZ ignored: every write to a regular file fails with
EFBIG (SHADEPIPE_FULL_DISK_MODE=fsize forces it).

This found that Mesa 22.3 maps a sparse cache index and dies of SIGBUS on a full disk;
server/service/mesa_disk_cache.hpp is the fix (the index is allocated for real first, or Mesa's
disk cache turned off)."""

import json
import os
import pathlib
import shutil
import signal
import subprocess

import pytest

from soak import children_of
from wire import SMALL, request

ROOT = pathlib.Path(__file__).resolve().parents[2]
TMPFS_SIZE = "2m"


def _student_shaders():
    d = ROOT / "examples" / "grading" / "submissions" / "correct"
    return {"vertex": (d / "phong.vert").read_text(), "fragment": (d / "phong.frag").read_text()}


FIRST = dict(SMALL, shading="phong")
# Variants the first render did not compile: each is a program the caches would store.
LATER = [dict(SMALL, shading="gouraud"), dict(SMALL, shading="flat"),
         dict(SMALL, shading="phong", msaa=4),
         dict(SMALL, objects=[{"mesh": {"primitive": "sphere", "exact": True}}]),
         dict(SMALL, width=48, height=48, shaders=_student_shaders())]


def mount_mode(tmp_path):
    """'tmpfs' when a private mount namespace with a tmpfs works here, else 'fsize'
    (SHADEPIPE_FULL_DISK_MODE=fsize forces the fallback)."""
    if os.environ.get("SHADEPIPE_FULL_DISK_MODE") == "fsize" or not shutil.which("unshare"):
        return "fsize"
    probe = tmp_path / "probe"
    probe.mkdir()
    p = subprocess.run(["unshare", "--mount", "--propagation", "private", "/bin/sh", "-c",
                        f"mount -t tmpfs -o size=64k tmpfs {probe} && touch {probe}/x"],
                       capture_output=True, timeout=30)
    return "tmpfs" if p.returncode == 0 and not (probe / "x").exists() else "fsize"


def wrapper(tmp_path, mode, real, cache, seed=None):
    """An executable to give wire.Serve as SHADEPIPE_BIN: `real` with `cache` a full disk.

    tmpfs: in a mount namespace of its own, `cache` becomes a tmpfs. With `seed` (a shell
    command), that command first writes the caches there: its process's teardown waits for
    Mesa's cache writes, and the cache indexes it allocates stay (they are allocated in full
    up front); every other file it wrote is listed in seeded.txt and deleted. The rest of the
    tmpfs is then filled with zeros up to ENOSPC and `real` is exec'd, so the service's pid
    is this process's. fsize: RLIMIT_FSIZE 0, SIGXFSZ ignored."""
    script = tmp_path / f"shadepipe-{mode}.sh"
    if mode == "tmpfs":
        prep = tmp_path / "prep.sh"
        seeding = "" if seed is None else f"""
{seed}
entries=$(find '{cache}' -type f ! -name index)
echo "$entries" > '{cache}/seeded.txt'
rm -f $entries
"""
        prep.write_text(f"""set -e
mount -t tmpfs -o size={TMPFS_SIZE} tmpfs '{cache}'
{seeding}
dd if=/dev/zero of='{cache}/fill' bs=4096 2>/dev/null || true
set +e
""")
        body = (f"exec unshare --mount --propagation private /bin/sh -c "
                f"'. {prep}; exec \"$0\" \"$@\"' '{real}' \"$@\"\n")
    else:
        body = f"trap '' XFSZ\nulimit -f 0\nexec '{real}' \"$@\"\n"
    script.write_text("#!/bin/sh\n" + body)
    script.chmod(0o755)
    return str(script)


def ready_line(tmp_path):
    """Arguments that make wire.Serve wait for "listening on", printed once the wrapper has
    prepared the disk and exec'd the service; the requests still go through stdio."""
    return "--listen", f"unix:{tmp_path}/ready.sock", "--stdio"


def inside(pid, path):
    """`path` as the process `pid` sees it, through its mount namespace."""
    return pathlib.Path(f"/proc/{pid}/root{path}")


def files_under(d):
    return sorted(str(p.relative_to(d)) for p in d.rglob("*") if p.is_file())


def size_of(path):
    """Bytes in the file; 0 when it is gone (a temporary file Mesa removed meanwhile)."""
    try:
        return path.stat().st_size
    except FileNotFoundError:
        return 0


def assert_nothing_stored(seen, before):
    """No file but those of `before` holds a byte. Mesa writes its cache from a thread of its
    own, which may still hold an empty temporary file (NAME.tmp, removed once its write
    fails) when a reply arrives; any other new file, or any byte, was stored."""
    new = sorted(set(files_under(seen)) - set(before))
    stored = [p for p in new if not p.endswith(".tmp") or size_of(seen / p) > 0]
    assert stored == [], (before, new)


def nonempty_files(d):
    return sorted(p for p in files_under(d) if (d / p).stat().st_size > 0)


def reference_images(serve):
    s = serve(env={"MESA_SHADER_CACHE_DISABLE": "true"})
    images = [s.call(request(i, scene)) for i, scene in enumerate([FIRST] + LATER)]
    s.close_stdin()
    assert s.wait() == 0
    assert all(r.ok for r in images)
    return [r.blobs[0] for r in images]


def has_shader_cache_flag(shadepipe_bin):
    out = subprocess.run([shadepipe_bin, "serve", "--help"], capture_output=True, text=True)
    return "--shader-cache" in out.stdout


def test_a_full_disk_under_the_mesa_shader_cache(serve, shadepipe_bin, tmp_path):
    mode = mount_mode(tmp_path)
    expected = reference_images(serve)
    cache = tmp_path / "mesa-cache"
    cache.mkdir()
    seed = tmp_path / "seed.json"
    seed.write_text(json.dumps(FIRST))
    seeding = (f"MESA_SHADER_CACHE_DIR='{cache}' '{shadepipe_bin}' render --quiet "
               f"-o /dev/null '{seed}'")
    env = {"MESA_SHADER_CACHE_DIR": str(cache), "MESA_SHADER_CACHE_DISABLE": "false",
           "SHADEPIPE_BIN": wrapper(tmp_path, mode, shadepipe_bin, cache, seeding)}
    s = serve("--workers", "1", *ready_line(tmp_path), env=env)
    seen = inside(s.proc.pid, cache)
    if mode == "tmpfs":
        assert os.statvfs(seen).f_blocks != os.statvfs(tmp_path).f_blocks  # a tmpfs of its own
        # Mesa writes here: the seeding render left entries (now deleted) and the index.
        seeded = (seen / "seeded.txt").read_text().split()
        assert seeded and (seen / "mesa_shader_cache" / "index").stat().st_size > 0, seeded
        assert os.statvfs(seen).f_bavail == 0
    before = files_under(seen)
    # Every program compiled now is one Mesa tries to store: FIRST's entries are gone too.
    for i, scene in enumerate([FIRST] + LATER):
        r = s.call(request(i, scene))
        assert r.ok, r.header
        assert r.blobs[0] == expected[i], f"scene {i} differs from the uncached render"
    (pid,) = children_of(s.proc.pid)
    assert s.call(request("again", FIRST)).header["stats"]["worker_pid"] == pid  # no crash
    # Every store met ENOSPC (EFBIG): nothing was kept.
    if mode == "tmpfs":
        assert_nothing_stored(seen, before)
    else:
        assert nonempty_files(cache) == []
    s.signal(signal.SIGTERM)  # with --listen, the end of stdin does not end the service
    assert s.wait() == 0, s.stderr()
    print(f"\nfull disk simulated with {mode}")


def test_a_full_disk_under_the_shader_cache_directory(serve, shadepipe_bin, tmp_path):
    """--shader-cache DIR keeps program binaries in DIR/programs and Mesa's cache in
    DIR/mesa; DIR is the full tmpfs. (llvmpipe offers program binaries only while Mesa's
    disk cache is on, so the seeding leaves Mesa's index in place: a disk too full for it
    turns both off, which the fsize fallback shows.)"""
    if not has_shader_cache_flag(shadepipe_bin):
        pytest.skip("this build has no --shader-cache")
    mode = mount_mode(tmp_path)
    expected = reference_images(serve)
    cache = tmp_path / "shader-cache"
    cache.mkdir()
    seed = tmp_path / "seed.json"
    seed.write_text(json.dumps(FIRST))
    seeding = f"'{shadepipe_bin}' render --shader-cache '{cache}' --quiet -o /dev/null '{seed}'"
    env = {"SHADEPIPE_BIN": wrapper(tmp_path, mode, shadepipe_bin, cache, seeding)}
    s = serve("--workers", "1", "--shader-cache", str(cache), *ready_line(tmp_path), env=env)
    seen = inside(s.proc.pid, cache)
    if mode == "tmpfs":
        seeded = (seen / "seeded.txt").read_text().split()
        assert any(p.startswith(f"{cache}/programs/") for p in seeded), seeded
        assert os.statvfs(seen).f_bavail == 0
    before = files_under(seen)
    warnings, misses = [], 0
    for i, scene in enumerate([FIRST] + LATER):
        r = s.call(request(i, scene))
        assert r.ok, r.header
        assert r.blobs[0] == expected[i], f"scene {i} differs from the uncached render"
        assert r.header["stats"]["shader_cache_hits"] == 0
        misses += r.header["stats"]["shader_cache_misses"]
        warnings += r.header.get("warnings", [])
    if mode == "tmpfs":
        # The program cache tried, failed on ENOSPC, said so once, and kept nothing.
        assert misses >= 1
        assert any("cannot store program binaries" in w and "No space left on device" in w
                   for w in warnings), warnings
        assert_nothing_stored(seen, before)
    else:
        assert nonempty_files(cache) == []
    # A fresh worker (killed while idle: nobody's request) finds nothing and still renders.
    (pid,) = children_of(s.proc.pid)
    os.kill(pid, signal.SIGKILL)
    r = s.call(request("after-restart", FIRST))
    assert r.ok and r.blobs[0] == expected[0]
    assert r.header["stats"]["worker_pid"] != pid
    assert r.header["stats"]["shader_cache_hits"] == 0
    if mode == "tmpfs":
        assert_nothing_stored(seen, before)
    s.signal(signal.SIGTERM)  # with --listen, the end of stdin does not end the service
    assert s.wait() == 0, s.stderr()
    print(f"\nfull disk simulated with {mode}; warnings: {sorted(set(warnings))}")
