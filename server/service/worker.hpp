// A render worker: the process that holds the GL context. The supervisor forks it before any
// GL exists in the supervisor; the worker creates its context after the fork, keeps it (and
// the renderer's caches) warm across requests, and talks to the supervisor over one
// socketpair with the protocol's own framing (framing.hpp).
//
// The channel, one message at a time in each direction:
//   supervisor -> worker  a client's request, forwarded verbatim: its header line (already
//                         validated by the supervisor) and its blobs.
//   worker -> supervisor  {"kind": "hello", "ok": true, "pid", "backend", "gl_vendor", ...}
//                         once the context is up, or "ok": false with an "error" (and exit);
//                         {"kind": "started"} as soon as a request has been read whole;
//                         {"kind": "ready"} when a render to PNG is drawn and its encode
//                         handed to the encode stage (encode_stage.hpp): the worker can
//                         take the next request now, and this one's result follows;
//                         {"kind": "result", "ok": true, "fields": {width, height,
//                         backend, ...}, "stats", "images": ["image", ...], "blobs": [N,
//                         ...]} and the images' PNG bytes, or
//                         {"kind": "result", "ok": false, "error": {...}}.
// "started" lets the supervisor tell a request that was running when the worker died (it
// gets worker_crashed and is not retried) from one that the worker never saw (it is sent to
// the next worker). After "ready" the supervisor may send one more request, so a worker
// holds at most two: one whose PNG is being encoded and sent, and one being drawn (the
// GL context stays on the worker's main thread). Results come in request order.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <shadepipe/context.hpp>
#include <shadepipe/json/json_text.hpp>
#include <shadepipe/renderer.hpp>

#include "protocol/framing.hpp"
#include "protocol/request.hpp"
#include "service/sandbox.hpp"

namespace shadepipe::server {

/// What a worker needs to know; copied into the child by fork().
struct WorkerConfig {
  ContextOptions context;
  RequestLimits limits;
  JsonLimits json;
  std::string asset_root;  ///< where glTF file references resolve; empty refuses them
  FrameLimits frame;       ///< for requests on the channel (the supervisor's limits, already met)
  /// Address-space cap (RLIMIT_AS) in bytes, applied once the worker's contexts exist (the
  /// compatibility one is then created up front); 0: none. Never set below what the idle
  /// worker already maps plus 64 MiB.
  std::uint64_t memory_limit = 0;
  RendererOptions renderer;  ///< the shader cache
  /// PNG encoding on a helper thread (PngOptions::parallel): only while the workers leave
  /// a core free, else the helper would take it from another worker's render.
  bool parallel_encode = true;
  /// Rasteriser threads (ServeOptions::render_threads, resolved); 0: leave LP_NUM_THREADS
  /// alone (it was set in the environment).
  int render_threads = 0;
  SandboxMode sandbox = SandboxMode::automatic;  ///< entered before the first request
  /// Tests only (nullptr in the service): called inside the sandbox, once the contexts
  /// exist and before the hello, to show from within what the worker can still do.
  void (*sandbox_probe)(const SandboxState& state) = nullptr;
};

/// The body of a forked worker process: creates the context, says hello on `fd`, and serves
/// requests until the supervisor closes its end. Returns the process's exit status: 0 after
/// a clean end, kExitBackend when no context could be created, kExitIo when the channel
/// broke. Call only in a child right after fork(), then _exit() with the result.
int run_worker(int fd, const WorkerConfig& config);

/// The blobs of a message as the byte spans parse_request takes.
std::vector<std::span<const std::uint8_t>> blob_views(const std::vector<std::string>& blobs);

}  // namespace shadepipe::server
