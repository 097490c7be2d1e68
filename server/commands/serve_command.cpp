// `shadepipe serve`: the rendering service on stdin/stdout and/or sockets (api/PROTOCOL.md).
// This file only reads the command line; supervisor.hpp holds the service.
#include <charconv>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>

#include "commands/commands.hpp"
#include "service/access_token.hpp"
#include "service/argument_cursor.hpp"
#include "service/cli_options.hpp"
#include "service/exit_codes.hpp"
#include "service/supervisor.hpp"

namespace shadepipe::server {

namespace {

constexpr const char* kServeHelp =
    R"(Usage: shadepipe serve [--listen unix:PATH|tcp:HOST:PORT|systemd[:NAME]]... [options]

Serves render requests framed as in api/PROTOCOL.md: each message is one line of JSON
(the header) followed by the binary blobs its "blobs" field lists; each reply is framed
the same way and carries the PNG as a blob (or as base64 in the header on request).
Replies on one stream come in request order; clients may pipeline.

Without --listen it serves stdin/stdout and exits 0 when stdin ends, after answering
every request it has read. With --listen it serves each address (the option may be
repeated; add --stdio to serve stdin/stdout as well) until SIGTERM or SIGINT, which stop
it accepting, finish and answer every request already read, and exit 0; a second signal
stops it at once.

A supervisor process owns the streams and never touches OpenGL; --workers render worker
processes each keep a warm GL context and caches. A worker that crashes or runs past
--timeout-ms costs only its own request an error reply (worker_crashed, timeout); it is
replaced, with a growing delay (up to 5 s) while crashes repeat.

Transports:
  --listen ADDR       also serve ADDR: unix:PATH (a stale socket file is replaced and the
                      file removed at exit), tcp:HOST:PORT (port 0 picks a free port),
                      systemd (every socket systemd passed: LISTEN_FDS, socket
                      activation) or systemd:NAME (those of FileDescriptorName=NAME).
                      Each address is printed on stderr as "listening on ADDR". With
                      NOTIFY_SOCKET set, systemd is told READY=1 once the service
                      serves and STOPPING=1 when it begins to stop (Type=notify)
  --stdio             serve stdin/stdout too when --listen is given
  --agent-listen ADDR an agent-check port for a load balancer (tcp:HOST:PORT, or
                      unix:PATH): each connection is written one line and closed,
                      "up P%" (P: the share of idle workers, at least 1) or "drain"
                      once the service is stopping (HAProxy's agent-check;
                      deploy/haproxy/). Printed as "agent check on ADDR"
Access control (sockets only; stdin/stdout needs none):
  --auth-token-file FILE  a connection's first message must be {"op": "auth", "token":
                      T}, T the file's content without its trailing newline; anything
                      else gets an unauthorized error and the connection is closed
  --allow-unauthenticated  serve a TCP address reachable from other hosts (not loopback)
                      without a token; without this or a token, such a --listen is refused
  --socket-mode OCTAL permission bits of a Unix socket file (default 0660: the service's
                      user and group may connect)
  --max-connections N open socket connections; one more gets an overloaded error and is
                      closed (default 64)
  --idle-timeout-s S  close a connection that sends nothing for S seconds while none of
                      its requests is being served; 0 never does (default 300)
Service:
  --workers N         render worker processes (default 1). With fewer workers than
                      cores, each worker compresses a large PNG on two threads
  --render-threads N  rasteriser threads per worker (llvmpipe; 1: the worker's own
                      thread). Default: the cores divided among the workers, so that
                      busy workers do not share cores (with --workers 2 on 2 cores, one
                      thread each: two clients get up to twice the throughput of one, and
                      one client alone renders more slowly than on a 2-thread worker). An
                      LP_NUM_THREADS in the environment wins
  --timeout-ms N      render deadline of one request, from the moment a worker takes it;
                      past it the worker is killed and the request gets a timeout error
                      (default 10000)
  --max-requests N    replace a worker after it has served N requests; 0 never does
                      (default 10000)
  --max-queue N       requests waiting for a worker; past it a request gets an
                      overloaded error at once (default 256). One stream is read at most
                      64 requests ahead of its replies, so a pipelining client is slowed
                      down rather than refused
  --max-header-bytes N  longest header line; a longer one gets header_too_large and is
                      skipped up to its end of line (default 1048576)
  --worker-memory-mb N  cap each worker's address space at N MiB (RLIMIT_AS, set once its
                      contexts exist; never below the idle worker's own size plus 64 MiB):
                      a shader whose compilation eats memory then fails or kills its
                      worker (worker_crashed) instead of the host. 0: no cap (default)
  --sandbox MODE      auto (default): each worker, before its first request, gives up
                      what rendering does not need: no exec, no new sockets or
                      processes, no ptrace, mount or namespace changes (seccomp), and,
                      where the kernel has Landlock, files only to read in the system's
                      folders and the asset root, and to write in the shader caches
                      (SECURITY.md). off: none of it. `op: info` reports the state
  -q, --quiet         log nothing on stderr but the listening addresses
  -h, --help          this text
)";

/// Reads a numeric option of serve: an integer of at least `min`.
void at_least(ArgumentCursor& args, int& target, int min) {
  args.integer(target, min, "an integer of at least " + std::to_string(min));
}

}  // namespace

int run_serve(std::span<char*> arguments) {
  ServeOptions options;
  ArgumentCursor args(arguments);
  while (!args.done()) {
    const std::string_view a = args.next();
    if (a == "-h" || a == "--help") {
      std::printf("%s\n%s", kServeHelp, common_options_help().c_str());
      return kExitOk;
    } else if (a == "--listen") {
      if (const auto v = args.value()) options.listen.emplace_back(*v);
    } else if (a == "--stdio") {
      options.stdio = true;
    } else if (a == "--agent-listen") {
      if (const auto v = args.value("tcp:HOST:PORT or unix:PATH")) options.agent_listen = *v;
    } else if (a == "--workers") {
      at_least(args, options.workers, 1);
    } else if (a == "--render-threads") {
      at_least(args, options.render_threads, 1);
    } else if (a == "--timeout-ms") {
      at_least(args, options.timeout_ms, 1);
    } else if (a == "--max-requests") {
      at_least(args, options.max_requests, 0);
    } else if (a == "--max-queue") {
      at_least(args, options.max_queue, 1);
    } else if (a == "--worker-memory-mb") {
      at_least(args, options.worker_memory_mb, 0);
    } else if (a == "--max-header-bytes") {
      int n = 0;
      at_least(args, n, 1);
      if (!args.failed()) options.max_header_bytes = static_cast<std::size_t>(n);
    } else if (a == "--sandbox") {
      args.read(options.sandbox, "auto or off",
                [](std::string_view v) -> std::optional<SandboxMode> {
                  if (v == "auto") return SandboxMode::automatic;
                  if (v == "off") return SandboxMode::off;
                  return std::nullopt;
                });
    } else if (a == "-q" || a == "--quiet") {
      options.quiet = true;
    } else if (a == "--auth-token-file") {
      if (const auto v = args.value("a file name")) options.auth_token_file = *v;
    } else if (a == "--allow-unauthenticated") {
      options.allow_unauthenticated = true;
    } else if (a == "--socket-mode") {
      args.read(options.socket_mode, "octal permission bits from 0 to 0777",
                [](std::string_view v) -> std::optional<unsigned> {
                  unsigned mode = 0;
                  const char* end = v.data() + v.size();
                  const auto [p, ec] = std::from_chars(v.data(), end, mode, 8);
                  if (v.empty() || ec != std::errc() || p != end || mode > 0777)
                    return std::nullopt;
                  return mode;
                });
    } else if (a == "--max-connections") {
      at_least(args, options.max_connections, 1);
    } else if (a == "--idle-timeout-s") {
      at_least(args, options.idle_timeout_s, 0);
    } else if (!parse_common_option(args, options.common)) {
      std::fprintf(stderr, "shadepipe serve: unknown option \"%s\"; see shadepipe serve --help\n",
                   std::string(a).c_str());
      return kExitUsage;
    }
    if (args.failed()) {
      std::fprintf(stderr, "shadepipe serve: %s\n", args.error().c_str());
      return kExitUsage;
    }
  }

  if (!options.auth_token_file.empty()) {
    auto token = read_token_file(options.auth_token_file);
    if (!token) {
      std::fprintf(stderr, "shadepipe serve: %s\n", token.error().message.c_str());
      return token.error().code == ErrorCode::invalid_request ? kExitUsage : kExitIo;
    }
    options.auth_token = std::move(token.value());
  }

  auto supervisor = Supervisor::create(options);
  if (!supervisor) {
    std::fprintf(stderr, "shadepipe serve: %s\n", supervisor.error().message.c_str());
    return supervisor.error().code == ErrorCode::invalid_request ? kExitUsage : kExitIo;
  }
  return supervisor.value()->run();
}

}  // namespace shadepipe::server
