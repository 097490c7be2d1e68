// The render worker's sandbox (SECURITY.md#the-worker-sandbox). A worker runs strangers'
// GLSL through a driver as large as Mesa; once its GL context exists it needs little more
// than its channel to the supervisor, memory, threads and the files of the driver, so it
// gives up the rest before the first request, in two steps:
//   - before its context exists, no_new_privs (nothing it could still exec would gain
//     rights) and, where the kernel has Landlock, the file system confined to reading the
//     system's folders (the driver's libraries and configuration, /proc, /sys, /dev), the
//     asset root, and reading and writing the shader caches. It comes first because
//     Landlock binds the threads created after it, and making the context starts the
//     rasteriser threads that run the shaders;
//   - once the contexts exist, on every thread at once:
//   - a seccomp filter: no exec, no new sockets, no new processes (threads stay), no
//     ptrace or reading other processes' memory, no mount, namespace or root changes, no
//     kernel modules, BPF, perf, keyrings or io_uring; each denied call fails with EPERM
//     (so a driver that probes something sees an error, not a killed worker); signals
//     only to the worker itself; no keystrokes pushed into a terminal (TIOCSTI).
// Nothing undoes either: the sandbox lasts as long as the worker.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <shadepipe/error.hpp>

namespace shadepipe::server {

enum class SandboxMode {
  automatic,  ///< every layer the kernel offers (the default)
  off,        ///< none: a worker runs with the service's rights
};

/// "auto" / "off".
const char* to_string(SandboxMode mode);

/// The folders a sandboxed process may still reach.
struct SandboxPaths {
  std::vector<std::string> read;        ///< read files and list folders beneath each
  std::vector<std::string> read_write;  ///< also create, write, rename and remove
};

/// What a process's sandbox came to: each layer on or off, and why not.
struct SandboxState {
  bool no_new_privs = false;
  bool seccomp = false;
  int landlock_abi = 0;  ///< the Landlock ABI whose rights are applied (at most 3); 0: none
  std::string landlock_unavailable;  ///< why not, when landlock_abi is 0
};

/// The kernel's Landlock ABI version (0 when it has none or it is disabled).
int landlock_abi_version();

/// The first step: no_new_privs, then Landlock over `paths` when the kernel has it. Binds
/// the calling thread and the threads it creates later: call while it is the process's
/// only thread. Fails with `internal` when no_new_privs cannot be set, or Landlock exists
/// but refuses the rules; a kernel without Landlock is not a failure (the state says so).
Result<SandboxState> confine_file_system(const SandboxPaths& paths);

/// The second step: the seccomp filter, on every thread of the process. Fails with
/// `internal` (and leaves `state.seccomp` false) when it cannot be installed.
Status install_syscall_filter(SandboxState& state);

/// The paths a render worker needs: the system's folders to read, `asset_root` (when set)
/// to read, the OpenImageIO module's folder (image_codec_directory(), loaded on first need)
/// to read, and the shader caches (`cache_dirs`, those that are set) to read and write.
SandboxPaths worker_sandbox_paths(const std::string& asset_root,
                                  const std::vector<std::string>& cache_dirs);

/// {"serve_default": "auto", "seccomp": true, "landlock_abi": N[, "landlock": why not]}:
/// what `shadepipe info` reports of the sandbox `serve`'s workers get on this kernel.
nlohmann::ordered_json sandbox_support_json();

/// {"mode": "auto"|"off", "seccomp": bool, "landlock_abi": N, ...}: a state as `info` and
/// a worker's hello report it.
nlohmann::ordered_json to_json(SandboxMode mode, const SandboxState& state);

}  // namespace shadepipe::server
