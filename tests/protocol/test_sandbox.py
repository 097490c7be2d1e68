"""The render workers' sandbox (serve --sandbox, SECURITY.md): on by default, reported by
`op: info` with the layers in force, off on request; a bad mode is a usage error. Every
other protocol, grading and reliability test runs with it on (the default); what a worker
can no longer do is probed from inside one in tests/server/gl/sandbox_test.cpp."""

import ctypes
import json
import subprocess

import wire

SYS_LANDLOCK_CREATE_RULESET = 444  # x86-64 and arm64 alike
LANDLOCK_CREATE_RULESET_VERSION = 1


def kernel_landlock_abi():
    libc = ctypes.CDLL(None, use_errno=True)
    v = libc.syscall(SYS_LANDLOCK_CREATE_RULESET, None, ctypes.c_size_t(0),
                     ctypes.c_uint32(LANDLOCK_CREATE_RULESET_VERSION))
    return max(v, 0)


def test_workers_are_sandboxed_by_default(serve):
    s = serve("--quiet")
    s.send(wire.request("r"))  # a render first, so that a worker has said hello
    assert s.reply().ok
    sandbox = s.info()["sandbox"]
    assert sandbox["mode"] == "auto"
    assert sandbox["no_new_privs"] is True
    assert sandbox["seccomp"] is True
    abi = min(kernel_landlock_abi(), 3)  # the file rights applied reach up to ABI 3
    assert sandbox["landlock_abi"] == abi
    if abi == 0:
        assert "Landlock" in sandbox["landlock"]


def test_sandbox_off_is_reported(serve):
    s = serve("--quiet", "--sandbox", "off")
    s.send(wire.request("r"))
    assert s.reply().ok
    assert s.info()["sandbox"] == {"mode": "off", "no_new_privs": False, "seccomp": False,
                                   "landlock_abi": 0}


def test_a_sandboxed_worker_reads_assets_and_writes_its_shader_cache(serve, tmp_path):
    """The asset root is readable and the shader cache writable from inside the sandbox: a
    glTF file read beneath --asset-root renders, and the program cache gets its file."""
    cache = tmp_path / "cache"
    assets = tmp_path / "assets"
    assets.mkdir()
    s = serve("--quiet", "--shader-cache", str(cache), "--asset-root", str(assets))
    s.send(wire.request("r"))
    assert s.reply().ok
    assert any((cache / "programs").iterdir())


def test_a_bad_sandbox_mode_is_a_usage_error(shadepipe_bin):
    run = subprocess.run([shadepipe_bin, "serve", "--sandbox", "strict"], capture_output=True,
                         text=True, timeout=30, stdin=subprocess.DEVNULL)
    assert run.returncode == 2
    assert run.stderr == 'shadepipe serve: --sandbox needs auto or off, got "strict"\n'


def test_info_says_what_sandbox_this_kernel_gives(shadepipe_bin):
    run = subprocess.run([shadepipe_bin, "info"], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    sandbox = json.loads(run.stdout)["sandbox"]
    assert sandbox["serve_default"] == "auto"
    assert sandbox["seccomp"] is True
    assert sandbox["landlock_abi"] == min(kernel_landlock_abi(), 3)
