// The supervisor of `shadepipe serve`: one process, one thread, one poll() loop that owns
// every transport (stdin/stdout, Unix and TCP listeners and their connections), the
// framing, request validation, the queue and its limits, and the render workers' lives.
// The client streams (framing, validation, replies in order) are client_streams.hpp, the
// workers and their queue worker_pool.hpp; this class is the loop, the signals, the
// listeners and the glue between the two.
//
// It never creates a GL context or encodes an image: that is the workers' job, each a
// process of its own (worker.hpp), so that a crash or a runaway render costs one request
// and one process, never the service. The supervisor forks workers before anything GL has
// happened in it, hands each one validated request at a time, kills one with SIGKILL when
// it passes --timeout-ms, and starts a replacement (with a growing delay when crashes
// repeat).
//
// Signals are not handled asynchronously: SIGTERM, SIGINT and SIGCHLD are blocked and read
// from a signalfd the supervisor owns, as one more event of the loop. There is no global
// state.
#pragma once

#include <memory>

#include <shadepipe/error.hpp>

#include "service/serve_options.hpp"

namespace shadepipe::server {

class Supervisor {
 public:
  /// Blocks SIGTERM/SIGINT/SIGCHLD into a signalfd, ignores SIGPIPE, and opens every
  /// listener (so a bad address fails at once, before any worker exists). Fails with
  /// io_error naming the address that could not be bound.
  static Result<std::unique_ptr<Supervisor>> create(const ServeOptions& options);

  ~Supervisor();
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;

  /// Serves until stdin ends (stdio mode without listeners) or SIGTERM/SIGINT arrives, then
  /// finishes and answers every request already read, stops the workers, and returns 0. A
  /// second SIGTERM/SIGINT while finishing stops at once (in-flight requests are lost).
  int run();

  struct State;

 private:
  explicit Supervisor(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace shadepipe::server
