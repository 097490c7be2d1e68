#include "grading/grading_client.hpp"

#include <fcntl.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <iterator>
#include <limits>
#include <string>
#include <variant>

#include "protocol/compare_report.hpp"
#include "protocol/framing.hpp"
#include "protocol/request.hpp"
#include "service/render_service.hpp"
#include "service/service_connection.hpp"

namespace shadepipe::server {

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

/// The "id" of a request as the service echoes it (protocol/request.hpp), for the replies
/// grade makes itself.
ReplyJson reply_id(const json& request) {
  return ReplyJson(request_id(request));
}

/// A request as one header line, with its "\n".
std::string request_line(const json& request) {
  std::string line = request.dump(-1, ' ', false, json::error_handler_t::replace);
  line.push_back('\n');
  return line;
}

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

ReplyMessage error_message(const json& request, const Error& error) {
  return {error_header(reply_id(request), reply_error(error)), {}};
}

/// The reply the service would give, produced in this process.
ReplyMessage in_process(RenderService& service, const json& request_json,
                        const RequestLimits& limits) {
  const auto t0 = Clock::now();
  auto request = parse_request(request_json, limits);
  if (!request) return error_message(request_json, request.error());
  const double parse_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  auto outcome = service.compare(request.value());
  if (!outcome) return error_message(request_json, outcome.error());
  const CompareOutcome& out = outcome.value();
  ReplyBody body = compare_reply_body(out, request->compare->tolerance);
  const ReplyJson result = {{"fields", std::move(body.fields)},
                            {"stats", worker_stats_json({&out.candidate, &out.reference}, parse_ms,
                                                        static_cast<long>(::getpid()))}};
  return success_message(reply_id(request_json), result, std::move(body.images),
                         request->output.encoding, SupervisorTimings{});
}

}  // namespace

/// A child `shadepipe serve` on two pipes.
class ServeChild {
 public:
  static Result<std::unique_ptr<ServeChild>> start(const std::vector<std::string>& args) {
    int in[2], out[2];
    if (::pipe2(in, O_CLOEXEC) != 0 || ::pipe2(out, O_CLOEXEC) != 0)
      return make_error(ErrorCode::io_error, std::string("pipe: ") + std::strerror(errno));
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const pid_t pid = ::fork();
    if (pid < 0)
      return make_error(ErrorCode::io_error, std::string("fork: ") + std::strerror(errno));
    if (pid == 0) {
      ::dup2(in[0], STDIN_FILENO);
      ::dup2(out[1], STDOUT_FILENO);
      ::execv("/proc/self/exe", argv.data());
      std::fprintf(stderr, "shadepipe grade: cannot start the service: %s\n", std::strerror(errno));
      ::_exit(127);
    }
    ::close(in[0]);
    ::close(out[1]);
    auto child = std::make_unique<ServeChild>();
    child->pid_ = pid;
    child->to_ = in[1];
    child->from_ = out[0];
    return child;
  }

  ~ServeChild() {
    if (to_ >= 0) ::close(to_);  // end of input: the service answers what it has and exits
    if (from_ >= 0) ::close(from_);
    if (pid_ > 0) {
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
  }

  Status send(const json& header) {
    const std::string line = request_line(header);
    std::string_view rest = line;
    while (!rest.empty()) {
      const ssize_t n = ::write(to_, rest.data(), rest.size());
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return make_error(ErrorCode::io_error, "the service stopped reading requests");
      rest.remove_prefix(static_cast<std::size_t>(n));
    }
    return Ok{};
  }

  /// The next reply, whole. Once the service has ended, every call fails.
  Result<ReplyMessage> receive() {
    for (;;) {
      while (auto event = reader_.next()) {
        if (auto* h = std::get_if<FrameReader::Header>(&*event)) {
          // Our own service's reply: parsed keeping its key order, for the results on disk.
          header_ = ReplyJson::parse(h->text, nullptr, false);
          if (header_.is_discarded() || !header_.is_object()) {
            reader_.expect_blobs({});
            return make_error(ErrorCode::io_error, "the service sent a malformed reply");
          }
          reader_.expect_blobs(declared_blob_lengths(header_));
        } else if (auto* m = std::get_if<FrameReader::Message>(&*event)) {
          return ReplyMessage{std::move(header_), std::move(m->blobs)};
        } else {
          return ended();  // the stream stopped inside a reply
        }
      }
      if (reader_.done()) return ended();
      char chunk[1 << 16];
      const ssize_t n = ::read(from_, chunk, sizeof chunk);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) return ended();
      if (n == 0)
        reader_.finish();
      else
        reader_.feed({chunk, static_cast<std::size_t>(n)});
    }
  }

 private:
  static Error ended() {
    return make_error(ErrorCode::io_error, "the grading service ended unexpectedly");
  }

  pid_t pid_ = -1;
  int to_ = -1, from_ = -1;
  /// No bounds: the replies come from our own service, whose requests the grader built.
  FrameReader reader_{FrameLimits{std::numeric_limits<std::size_t>::max(),
                                  std::numeric_limits<std::uint64_t>::max()}};
  ReplyJson header_;  ///< the reply whose blobs are being read
};

Result<std::unique_ptr<GradingClient>> GradingClient::start(const TransportOptions& options) {
  std::unique_ptr<GradingClient> client(new GradingClient());
  client->options_ = options;
  // A service that ends or drops the connection is an EPIPE on the next write, handled as
  // a lost service, not a signal that ends the grader.
  std::signal(SIGPIPE, SIG_IGN);
  const CommonOptions& common = options.common;
  if (!options.connect.empty()) {
    client->remote_ = std::make_unique<ResendingConnection>(
        ConnectOptions{options.connect, options.token, options.tries});
    if (auto opened = client->remote_->open(); !opened) return opened.error();
    return client;
  }
  if (options.in_process) {
    apply_shader_cache_environment(common);
    auto created = RenderService::create(common.context, true, common.renderer);
    if (!created) return created.error();
    client->service_ = std::move(created.value());
    return client;
  }
  std::vector<std::string> serve_args = {"shadepipe",
                                         "serve",
                                         "--quiet",
                                         "--workers",
                                         std::to_string(options.jobs),
                                         "--timeout-ms",
                                         std::to_string(options.timeout_ms)};
  if (options.memory_mb > 0) {
    serve_args.push_back("--worker-memory-mb");
    serve_args.push_back(std::to_string(options.memory_mb));
  }
  for (std::string& arg : common_arguments(common)) serve_args.push_back(std::move(arg));
  auto started = ServeChild::start(serve_args);
  if (!started) return started.error();
  client->child_ = std::move(started.value());
  return client;
}

GradingClient::~GradingClient() = default;

void GradingClient::run(std::vector<GradingJob> jobs, const ReplyHandler& on_reply) {
  struct Sent {
    GradingJob job;
    Clock::time_point at;
  };
  std::deque<GradingJob> pending(std::make_move_iterator(jobs.begin()),
                                 std::make_move_iterator(jobs.end()));
  std::deque<Sent> in_flight;
  const std::size_t window = service_ ? 1 : static_cast<std::size_t>(2 * options_.jobs);
  while (!pending.empty() || !in_flight.empty()) {
    // Send ahead up to the window; requests that could not be built finish at once.
    while (!pending.empty() && in_flight.size() < window) {
      GradingJob job = std::move(pending.front());
      pending.pop_front();
      const Clock::time_point sent = Clock::now();
      if (job.request.is_null() || service_lost_) {
        const Error e = job.request.is_null()
                            ? job.build_error
                            : make_error(ErrorCode::io_error, "the grading service ended");
        on_reply(job, error_message(job.request, e), seconds_since(sent));
        continue;
      }
      if (service_) {
        const ReplyMessage reply = in_process(*service_, job.request, options_.common.limits);
        on_reply(job, reply, seconds_since(sent));
        continue;
      }
      if (remote_) {
        remote_->submit(request_line(job.request));
        in_flight.push_back({std::move(job), sent});
        continue;
      }
      if (auto s = child_->send(job.request); !s) {
        service_lost_ = true;
        pending.push_front(std::move(job));
        continue;
      }
      in_flight.push_back({std::move(job), sent});
    }
    if (in_flight.empty()) continue;
    auto reply = remote_ ? remote_->next_reply() : child_->receive();
    Sent done = std::move(in_flight.front());
    in_flight.pop_front();
    if (!reply) {
      service_lost_ = true;
      on_reply(done.job, error_message(done.job.request, reply.error()), seconds_since(done.at));
      continue;
    }
    on_reply(done.job, reply.value(), seconds_since(done.at));
  }
  child_.reset();
  remote_.reset();
}

}  // namespace shadepipe::server
