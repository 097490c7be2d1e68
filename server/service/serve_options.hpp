// What `shadepipe serve` is told on its command line: the common options of every command
// and the service's own. A header of its own, so that the supervisor's parts (the client
// streams, the worker pool) read their options without including the supervisor.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "service/cli_options.hpp"
#include "service/sandbox.hpp"

namespace shadepipe::server {

/// Everything `shadepipe serve` can be told on its command line.
struct ServeOptions {
  CommonOptions common;  ///< backend and request limits, as for `render`
  /// "unix:PATH" / "tcp:HOST:PORT" / "systemd" (every socket systemd passed) /
  /// "systemd:NAME" (those passed under FileDescriptorName=NAME)
  std::vector<std::string> listen;
  bool stdio = false;  ///< also serve stdin/stdout (implied without --listen)
  /// --agent-listen: "tcp:HOST:PORT" (or "unix:PATH") where each connection is written one
  /// line for a load balancer's agent check (HAProxy's agent-check: "up P%" with P the
  /// share of idle workers, "drain" while stopping) and closed; empty: none.
  std::string agent_listen;
  int workers = 1;  ///< render worker processes
  /// Rasteriser threads of each worker (llvmpipe's LP_NUM_THREADS; 1: the worker's own
  /// thread); 0: the cores divided among the workers. LP_NUM_THREADS set in the
  /// environment wins.
  int render_threads = 0;
  int timeout_ms = 10000;    ///< per-request render deadline
  int max_requests = 10000;  ///< recycle a worker after this many (0: never)
  int max_queue = 256;       ///< requests waiting for a worker before `overloaded`
  int worker_memory_mb = 0;  ///< address-space cap (RLIMIT_AS) of each worker; 0: none
  SandboxMode sandbox = SandboxMode::automatic;         ///< the workers' sandbox (sandbox.hpp)
  std::size_t max_header_bytes = std::size_t{1} << 20;  ///< one header line
  bool quiet = false;                                   ///< no log lines on stderr except errors

  // ---- access control of the sockets (SECURITY.md) ----
  std::string auth_token_file;  ///< --auth-token-file, as given; empty: no token
  /// The token read from auth_token_file (serve reads it at startup); empty: every socket
  /// connection is served without one. stdin/stdout never needs it.
  std::string auth_token;
  /// --allow-unauthenticated: serve a TCP address reachable from other hosts without a token.
  bool allow_unauthenticated = false;
  unsigned socket_mode = 0660;  ///< --socket-mode: permission bits of a Unix socket file
  int max_connections = 64;     ///< open socket connections; past it `overloaded` and closed
  int idle_timeout_s = 300;     ///< close a connection silent this long (0: never)
};

}  // namespace shadepipe::server
