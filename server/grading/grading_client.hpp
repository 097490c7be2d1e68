// Where `shadepipe grade` sends its compare requests, and how it waits for the replies.
//
// By default a child `shadepipe serve` on two pipes (this same executable), so that a
// student's endless loop or a shader that takes minutes to link costs one worker and one
// `timeout` verdict, never the grader; requests are pipelined a window ahead of the replies,
// so `--jobs N` workers render N scenes at once. In-process, the grader renders each request
// itself, one at a time, with no deadline, and encodes the reply with the service's own
// encoders (reply.hpp, compare_report.hpp): the reply is the service's, bar the timings.
// With --connect, a running service (or a load balancer in front of several) on a socket,
// through a ResendingConnection: a connection lost mid-run is made again and the requests
// that got no reply are sent again.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <shadepipe/error.hpp>

#include "grading/submissions.hpp"
#include "protocol/reply.hpp"
#include "service/cli_options.hpp"

namespace shadepipe::server {

class RenderService;
class ResendingConnection;
class ServeChild;

/// How to reach the service.
struct TransportOptions {
  bool in_process = false;  ///< render here instead of in a child serve
  int jobs = 2;             ///< the child's render workers
  int timeout_ms = 10000;   ///< the child's deadline of one request
  int memory_mb = 0;        ///< the child's --worker-memory-mb; 0: none
  CommonOptions common;     ///< passed on to the child, or used to create the service here
  /// A running service to use instead of a child: "unix:PATH" or "tcp:HOST:PORT"; empty:
  /// start a child. Its own deadline, workers and options apply.
  std::string connect;
  std::string token;  ///< sent first on the connection when not empty (--auth-token-file)
  /// With connect: connections in a row without a reply before grading gives up. A lost
  /// connection is made again and the unanswered requests resent (service_connection.hpp),
  /// so a service behind a load balancer may die mid-run.
  int tries = 5;
};

/// Called once per job, in job order, with its reply and the seconds from sending the
/// request to receiving the reply.
using ReplyHandler =
    std::function<void(const GradingJob& job, const ReplyMessage& reply, double seconds)>;

class GradingClient {
 public:
  /// Starts the child `shadepipe serve` (io_error when it cannot be started), or creates
  /// the in-process service (its error when there is no context).
  static Result<std::unique_ptr<GradingClient>> start(const TransportOptions& options);

  GradingClient(const GradingClient&) = delete;
  GradingClient& operator=(const GradingClient&) = delete;
  /// Closes the child's input and waits for it to exit.
  ~GradingClient();

  /// Sends every job's request and hands each reply to `on_reply`. A job without a request
  /// gets its build error as the reply; once the service is lost, every job left gets an
  /// io_error reply.
  void run(std::vector<GradingJob> jobs, const ReplyHandler& on_reply);

  /// Whether the service ended or stopped reading before every reply came (for --connect:
  /// the tries were spent).
  bool service_lost() const { return service_lost_; }

 private:
  GradingClient() = default;

  TransportOptions options_;
  std::unique_ptr<ServeChild> child_;
  std::unique_ptr<ResendingConnection> remote_;
  std::unique_ptr<RenderService> service_;
  bool service_lost_ = false;
};

}  // namespace shadepipe::server
