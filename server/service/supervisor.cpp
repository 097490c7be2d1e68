#include "service/supervisor.hpp"

#include <fcntl.h>
#include <malloc.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/signalfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include <shadepipe/gltf.hpp>
#include <shadepipe/json/json_text.hpp>

#include "protocol/framing.hpp"
#include "protocol/reply.hpp"
#include "protocol/request.hpp"
#include "service/listener.hpp"
#include "service/version.hpp"
#include "service/worker.hpp"

namespace shadepipe::server {

namespace {

using nlohmann::json;
using ojson = ReplyJson;
using Clock = std::chrono::steady_clock;

constexpr std::size_t kReadChunk = std::size_t{1} << 16;
/// Requests read ahead of their replies on one stream. Past it the supervisor stops reading
/// that stream until replies go out: a pipelining client is slowed down, never refused.
constexpr std::size_t kPipelineWindow = 64;
/// Reply bytes buffered for one stream before the supervisor stops reading its requests.
constexpr std::uint64_t kMaxBufferedReplies = std::uint64_t{16} << 20;
constexpr int kBackoffBaseMs = 100;
constexpr int kBackoffCapMs = 5000;

double ms_between(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double, std::milli>(to - from).count();
}

std::string signal_name(int sig) {
  const char* abbrev = ::sigabbrev_np(sig);
  return abbrev ? std::string("SIG") + abbrev : "signal " + std::to_string(sig);
}

std::string describe_exit(int status) {
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* what = ::strsignal(sig);
    return "was killed by " + signal_name(sig) + (what ? std::string(" (") + what + ")" : "");
  }
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  return "ended (wait status " + std::to_string(status) + ")";
}

/// Bytes waiting to go out on one descriptor, kept in the pieces they came in (a header, a
/// blob) so a large image is never copied into a bigger buffer.
class OutQueue {
 public:
  enum class Status { done, blocked, broken };

  void push(std::string bytes) {
    if (bytes.empty()) return;
    bytes_ += bytes.size();
    chunks_.push_back(std::move(bytes));
  }
  bool empty() const { return chunks_.empty(); }
  std::uint64_t bytes() const { return bytes_; }
  void clear() {
    chunks_.clear();
    offset_ = 0;
    bytes_ = 0;
  }

  /// Writes as much as the descriptor takes without blocking (when it is non-blocking).
  Status flush(int fd) {
    while (!chunks_.empty()) {
      iovec iov[64];
      int count = 0;
      for (auto it = chunks_.begin(); it != chunks_.end() && count < 64; ++it, ++count) {
        const std::size_t skip = count == 0 ? offset_ : 0;
        iov[count].iov_base = it->data() + skip;
        iov[count].iov_len = it->size() - skip;
      }
      const ssize_t n = ::writev(fd, iov, count);
      if (n < 0) {
        if (errno == EINTR) continue;
        if (errno == EAGAIN || errno == EWOULDBLOCK) return Status::blocked;
        return Status::broken;
      }
      std::size_t left = static_cast<std::size_t>(n);
      bytes_ -= left;
      while (left > 0) {
        const std::size_t in_front = chunks_.front().size() - offset_;
        if (left < in_front) {
          offset_ += left;
          break;
        }
        left -= in_front;
        chunks_.pop_front();
        offset_ = 0;
      }
    }
    return Status::done;
  }

 private:
  std::deque<std::string> chunks_;
  std::size_t offset_ = 0;  ///< bytes of the front chunk already written
  std::uint64_t bytes_ = 0;
};

/// A header whose blobs are still arriving, with what the supervisor made of it.
struct PendingHeader {
  std::uint64_t seq = 0;
  Clock::time_point received;
  std::string text;
  json doc;
  std::optional<ReplyError> error;
  json id;
  double parse_ms = 0;
};

/// One client stream: a socket, or stdin and stdout.
struct Connection {
  std::uint64_t id = 0;
  std::string name;
  UniqueFd socket;  ///< empty for stdio
  int in_fd = -1, out_fd = -1;
  FrameReader reader;
  bool reading = true;           ///< bytes may still arrive
  bool broken = false;           ///< the peer is gone: its replies are dropped
  bool cut_by_shutdown = false;  ///< reading stopped because the service is stopping
  std::optional<PendingHeader> pending;
  std::uint64_t next_seq = 0;  ///< sequence number of the next request read
  std::uint64_t next_out = 0;  ///< sequence number of the next reply to write
  std::size_t unanswered = 0;  ///< requests read whose reply is not yet queued for writing
  std::map<std::uint64_t, Reply> ready;  ///< replies waiting for earlier ones
  OutQueue out;
};

/// A validated render request waiting for, or held by, a worker.
struct Job {
  std::uint64_t conn = 0, seq = 0;
  json id;
  std::string header;
  std::vector<std::string> blobs;
  OutputOptions::Encoding encoding = OutputOptions::Encoding::binary;
  Clock::time_point received, dispatched;
  double parse_ms = 0;
};

struct Worker {
  enum class Phase { starting, idle, busy, stopping };
  pid_t pid = -1;
  UniqueFd channel;
  FrameReader reader;
  OutQueue out;
  Phase phase = Phase::starting;
  std::optional<Job> job;
  bool started = false;        ///< the worker said it has read `job`
  Clock::time_point deadline;  ///< when `job` times out; while starting, when its hello is due
  int served = 0;
  bool stopped_by_us = false;   ///< killed for a timeout, or retired: no crash
  std::optional<ojson> header;  ///< a message header whose blobs are still arriving
};

std::string_view phase_name(Worker::Phase phase) {
  switch (phase) {
    case Worker::Phase::starting:
      return "starting";
    case Worker::Phase::idle:
      return "idle";
    case Worker::Phase::busy:
      return "busy";
    case Worker::Phase::stopping:
      return "stopping";
  }
  return "stopping";
}

/// ServeOptions::render_threads resolved: the cores shared out among the workers, so that
/// busy workers do not take turns on the same cores (llvmpipe makes as many rasteriser
/// threads as there are cores in every process by default, and two clients then get little
/// more than one: BENCHMARKS.md). 0 when LP_NUM_THREADS is set already.
int render_threads(const ServeOptions& options) {
  if (std::getenv("LP_NUM_THREADS") != nullptr) return 0;
  if (options.render_threads > 0) return options.render_threads;
  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  return std::max(1, cores / std::max(1, options.workers));
}

/// The rasteriser threads a worker uses, as `info` reports them.
int effective_render_threads(const WorkerConfig& config) {
  if (config.render_threads > 0) return config.render_threads;
  const char* v = std::getenv("LP_NUM_THREADS");
  return std::max(1, v != nullptr ? std::atoi(v) : 1);
}

}  // namespace

struct Supervisor::State {
  ServeOptions options;
  FrameLimits client_frame;
  WorkerConfig worker_config;
  pid_t pid = ::getpid();

  UniqueFd signals;
  sigset_t old_mask{};
  struct sigaction old_pipe {};
  std::vector<std::unique_ptr<Listener>> listeners;
  int stdio_flags[2] = {-1, -1};  ///< fd 0/1 flags before we made them non-blocking

  std::map<std::uint64_t, Connection> connections;
  std::uint64_t next_connection = 0;
  std::map<pid_t, Worker> workers;
  std::deque<Job> queue;
  struct InfoWaiter {
    std::uint64_t conn, seq;
    json id;
  };
  std::vector<InfoWaiter> info_waiters;
  ojson gl_info;  ///< the GL strings of the last worker that came up; null until one did
  std::optional<ReplyError> backend_error;          ///< why the last worker could not start
  GltfCache gltf_cache{8, std::size_t{128} << 20};  ///< assets validated recently

  int crash_streak = 0;
  Clock::time_point next_spawn{};
  bool draining = false;
  bool force_stop = false;
  int stop_signals = 0;
  std::vector<char> read_buffer = std::vector<char>(kReadChunk);

  // ---- logging ---------------------------------------------------------------------

  /// A line on stderr, unless --quiet.
  __attribute__((format(printf, 2, 3))) void log(const char* format, ...) const {
    if (options.quiet) return;
    std::va_list args;
    va_start(args, format);
    std::string line = "shadepipe serve: ";
    char buf[1024];
    std::vsnprintf(buf, sizeof(buf), format, args);
    va_end(args);
    line += buf;
    line += '\n';
    (void)!::write(2, line.data(), line.size());
  }

  // ---- replies ---------------------------------------------------------------------

  /// Hands the reply of request `seq` to its connection, which writes replies in order.
  void deliver(std::uint64_t conn, std::uint64_t seq, Reply reply) {
    auto it = connections.find(conn);
    if (it == connections.end() || it->second.broken) return;
    Connection& c = it->second;
    c.ready.emplace(seq, std::move(reply));
    for (auto next = c.ready.find(c.next_out); next != c.ready.end();
         next = c.ready.find(c.next_out)) {
      c.out.push(std::move(next->second.header));
      for (std::string& blob : next->second.blobs) c.out.push(std::move(blob));
      c.ready.erase(next);
      ++c.next_out;
      --c.unanswered;
    }
    flush(c);
  }

  void flush(Connection& c) {
    if (c.broken || c.out.empty()) return;
    if (c.out.flush(c.out_fd) == OutQueue::Status::broken) mark_broken(c, std::strerror(errno));
  }

  /// The peer is gone (a write failed): drop what was meant for it, and its queued work.
  void mark_broken(Connection& c, const char* why) {
    if (c.broken) return;
    log("%s went away (%s); dropping %zu unanswered requests", c.name.c_str(), why, c.unanswered);
    c.broken = true;
    c.reading = false;
    c.out.clear();
    c.ready.clear();
    std::erase_if(queue, [&](const Job& j) { return j.conn == c.id; });
  }

  // ---- reading requests ------------------------------------------------------------

  void read_connection(Connection& c) {
    for (int i = 0; i < 4 && c.reading; ++i) {
      const ssize_t n = ::read(c.in_fd, read_buffer.data(), read_buffer.size());
      if (n > 0) {
        c.reader.feed({read_buffer.data(), static_cast<std::size_t>(n)});
        if (static_cast<std::size_t>(n) < read_buffer.size()) break;
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
      const bool reset = n < 0 && errno == ECONNRESET;
      end_of_input(c);
      if (reset) mark_broken(c, "connection reset");
      break;
    }
  }

  void end_of_input(Connection& c) {
    c.reading = false;
    c.reader.finish();
    if (c.socket.get() < 0 && listeners.empty() && !draining) {
      // stdio without listeners: the end of stdin is the end of the service, once every
      // request read so far is answered.
      draining = true;
    }
  }

  /// Takes complete messages from the connection's buffer while its window has room.
  void pump(Connection& c) {
    while (!c.broken && c.unanswered < kPipelineWindow && c.out.bytes() < kMaxBufferedReplies) {
      auto event = c.reader.next();
      if (!event) return;
      if (auto* h = std::get_if<FrameReader::Header>(&*event)) {
        on_header(c, std::move(h->text));
      } else if (auto* m = std::get_if<FrameReader::Message>(&*event)) {
        on_message(c, std::move(m->blobs));
      } else {
        on_failure(c, std::get<FrameReader::Failure>(*event));
      }
    }
  }

  void on_header(Connection& c, std::string text) {
    PendingHeader p;
    p.seq = c.next_seq++;
    ++c.unanswered;
    p.received = Clock::now();
    if (const std::size_t bad = first_invalid_utf8(text); bad != text.size()) {
      p.error = reply_error(ServiceError::invalid_utf8,
                            "the header line is not valid UTF-8: ill-formed byte sequence at "
                            "byte offset " +
                                std::to_string(bad) + " of the line");
    } else if (auto doc = parse_json_text(text, options.common.json); !doc) {
      p.error = header_error(doc.error());
    } else if (!doc->is_object()) {
      p.error = reply_error(
          ServiceError::invalid_json,
          std::string("a request header must be a JSON object, got ") + doc->type_name());
    } else {
      p.id = request_id(doc.value());
      p.doc = std::move(doc.value());
    }
    c.reader.expect_blobs(p.error ? std::vector<std::uint64_t>{} : declared_blob_lengths(p.doc));
    p.text = std::move(text);
    p.parse_ms = ms_between(p.received, Clock::now());
    c.pending = std::move(p);
  }

  void on_message(Connection& c, std::vector<std::string> blobs) {
    PendingHeader p = std::move(*c.pending);
    c.pending.reset();
    if (p.error) {
      deliver(c.id, p.seq, error_reply(p.id, *p.error));
      return;
    }
    const auto t0 = Clock::now();
    // glTF assets are checked here too (CPU only; images are never decoded), so a broken
    // asset costs no worker time. A small cache spares re-parsing a model sent many times.
    auto request = parse_request(p.doc, options.common.limits, blob_views(blobs),
                                 ParseContext{options.common.asset_root, &gltf_cache});
    p.parse_ms += ms_between(t0, Clock::now());
    if (!request) {
      deliver(c.id, p.seq, error_reply(p.id, reply_error(request.error())));
      return;
    }
    if (request->op == Op::info) {
      answer_info(c.id, p.seq, p.id);
      return;
    }
    if (backend_error && !any_worker_up()) {
      deliver(c.id, p.seq, error_reply(p.id, *backend_error));
      return;
    }
    if (queue.size() >= static_cast<std::size_t>(options.max_queue)) {
      deliver(c.id, p.seq,
              error_reply(p.id,
                          reply_error(ServiceError::overloaded,
                                      "the service is overloaded: " + std::to_string(queue.size()) +
                                          " requests are already waiting for a render "
                                          "worker (the server's --max-queue); try again "
                                          "later")));
      return;
    }
    Job job;
    job.conn = c.id;
    job.seq = p.seq;
    job.id = std::move(p.id);
    job.header = std::move(p.text);
    job.blobs = std::move(blobs);
    job.encoding = request->output.encoding;
    job.received = p.received;
    job.parse_ms = p.parse_ms;
    queue.push_back(std::move(job));
  }

  void on_failure(Connection& c, const FrameReader::Failure& failure) {
    ReplyError error = reply_error(failure);
    if (c.cut_by_shutdown && failure.code == FrameErrorCode::truncated)
      error.message =
          "the service is shutting down and stopped reading mid-message: " + error.message;
    if (failure.after_header && c.pending) {
      PendingHeader p = std::move(*c.pending);
      c.pending.reset();
      deliver(c.id, p.seq, error_reply(p.id, error));
      return;
    }
    const std::uint64_t seq = c.next_seq++;
    ++c.unanswered;
    deliver(c.id, seq, error_reply(nullptr, error));
  }

  // ---- info ------------------------------------------------------------------------

  ojson info_fields() const {
    ojson fields = {{"version", version()}, {"pid", pid}};
    for (const char* key : {"backend", "gl_vendor", "gl_renderer", "gl_version", "glsl_version",
                            "max_samples", "max_image_size"}) {
      if (gl_info.contains(key)) fields[key] = gl_info[key];
    }
    const RequestLimits& l = options.common.limits;
    fields["limits"] = {{"max_width", l.max_width},
                        {"max_height", l.max_height},
                        {"max_msaa", l.max_msaa},
                        {"max_triangles", l.max_triangles},
                        {"max_lights", l.max_lights},
                        {"max_objects", l.max_objects},
                        {"max_shader_bytes", l.max_shader_bytes},
                        {"max_asset_bytes", l.max_asset_bytes},
                        {"max_request_bytes", options.common.json.max_bytes},
                        {"max_header_bytes", options.max_header_bytes},
                        {"max_json_depth", options.common.json.max_depth},
                        {"max_queue", options.max_queue},
                        {"timeout_ms", options.timeout_ms},
                        {"max_requests", options.max_requests},
                        {"worker_memory_mb", options.worker_memory_mb}};
    fields["renderer"] = renderer_json(options.common);
    fields["renderer"]["render_threads"] = effective_render_threads(worker_config);
    ojson list = ojson::array();
    for (const auto& [worker_pid, w] : workers) {
      if (w.phase == Worker::Phase::stopping) continue;
      list.push_back({{"pid", worker_pid}, {"state", phase_name(w.phase)}, {"requests", w.served}});
    }
    fields["workers"] = std::move(list);
    fields["queued"] = queue.size();
    return fields;
  }

  void answer_info(std::uint64_t conn, std::uint64_t seq, const json& id) {
    if (!gl_info.is_null()) {
      deliver(conn, seq, info_reply(id, info_fields()));
    } else if (backend_error) {
      deliver(conn, seq, error_reply(id, *backend_error));
    } else {
      info_waiters.push_back({conn, seq, id});  // answered when the first worker is up
    }
  }

  void answer_info_waiters() {
    std::vector<InfoWaiter> waiters = std::move(info_waiters);
    info_waiters.clear();
    for (const InfoWaiter& w : waiters) answer_info(w.conn, w.seq, w.id);
  }

  // ---- workers ---------------------------------------------------------------------

  bool any_worker_up() const {
    return std::any_of(workers.begin(), workers.end(), [](const auto& kv) {
      return kv.second.phase == Worker::Phase::idle || kv.second.phase == Worker::Phase::busy;
    });
  }

  int live_workers() const {
    return static_cast<int>(std::count_if(workers.begin(), workers.end(), [](const auto& kv) {
      return kv.second.phase != Worker::Phase::stopping;
    }));
  }

  static int backoff_ms(int streak) {
    if (streak <= 1) return 0;
    const int shift = std::min(streak - 2, 16);
    return std::min(kBackoffCapMs, kBackoffBaseMs << shift);
  }

  void spawn_workers(Clock::time_point now) {
    if (force_stop) return;
    const bool needed = !draining || !queue.empty() || !info_waiters.empty();
    while (needed && live_workers() < options.workers && now >= next_spawn) {
      if (!spawn()) {
        ++crash_streak;
        next_spawn = now + std::chrono::milliseconds(std::max(backoff_ms(crash_streak), 100));
        return;
      }
    }
  }

  /// The child's side of fork(): a clean process around run_worker. Never returns.
  [[noreturn]] void become_worker(int channel) {
    // Die with the supervisor, even when it is killed without a chance to clean up.
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != pid) ::_exit(1);
    // Keep stdin and stdout away from the worker: in stdio mode they are the client's
    // stream, and a stray print from a driver must not land in it.
    const int null_fd = ::open("/dev/null", O_RDWR | O_CLOEXEC);
    if (null_fd >= 0) ::dup2(null_fd, 0);
    ::dup2(2, 1);
    if (channel != 3) ::dup2(channel, 3);
    ::close_range(4, ~0U, 0);  // listeners, clients, other workers' channels, the signalfd
    // Default signal handling, except SIGINT: a terminal's Ctrl-C reaches the whole process
    // group, and whether the request in flight finishes is the supervisor's decision.
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    ::signal(SIGINT, SIG_IGN);
    ::signal(SIGTERM, SIG_DFL);
    ::signal(SIGCHLD, SIG_DFL);
    // llvmpipe reads its thread count when the worker's first context is made. "0" is its
    // word for no rasteriser thread at all: the worker's own thread rasterises.
    if (worker_config.render_threads > 0)
      ::setenv("LP_NUM_THREADS",
               std::to_string(worker_config.render_threads == 1 ? 0 : worker_config.render_threads)
                   .c_str(),
               1);
    ::_exit(run_worker(3, worker_config));
  }

  bool spawn() {
    int sv[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
      log("cannot create a worker channel: %s", std::strerror(errno));
      return false;
    }
    const pid_t child = ::fork();
    if (child < 0) {
      log("cannot fork a render worker: %s", std::strerror(errno));
      ::close(sv[0]);
      ::close(sv[1]);
      return false;
    }
    if (child == 0) become_worker(sv[1]);
    ::close(sv[1]);
    set_nonblocking(sv[0]);
    Worker w;
    w.pid = child;
    w.channel.reset(sv[0]);
    w.reader = FrameReader(FrameLimits{std::size_t{64} << 20, UINT64_MAX});
    // A worker that hangs while it starts (a driver stuck creating its context) would hold
    // every queued request for ever: it gets --timeout-ms to say hello, like a render.
    w.deadline = Clock::now() + std::chrono::milliseconds(options.timeout_ms);
    workers.emplace(child, std::move(w));
    log("started render worker %d", static_cast<int>(child));
    return true;
  }

  void read_worker(Worker& w) {
    bool eof = false;
    while (w.channel) {
      const ssize_t n = ::read(w.channel.get(), read_buffer.data(), read_buffer.size());
      if (n > 0) {
        w.reader.feed({read_buffer.data(), static_cast<std::size_t>(n)});
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
      eof = true;  // the worker is gone; SIGCHLD tells how
      break;
    }
    if (eof) {
      w.reader.finish();
      w.channel.reset();
    }
    while (auto event = w.reader.next()) {
      if (auto* h = std::get_if<FrameReader::Header>(&*event)) {
        ojson doc = ojson::parse(h->text, nullptr, false);
        if (doc.is_discarded() || !doc.is_object()) {
          protocol_violation(w, "a header that is not a JSON object");
          doc = ojson::object();
        }
        w.reader.expect_blobs(declared_blob_lengths(doc));
        w.header = std::move(doc);
      } else if (auto* m = std::get_if<FrameReader::Message>(&*event)) {
        ojson header = std::move(*w.header);
        w.header.reset();
        on_worker_message(w, std::move(header), std::move(m->blobs));
      }
      // A Failure is a message cut short by the worker's death: the exit status explains.
    }
  }

  void protocol_violation(Worker& w, const char* what) {
    log("render worker %d sent %s; stopping it", static_cast<int>(w.pid), what);
    ::kill(w.pid, SIGKILL);
    w.phase = Worker::Phase::stopping;
  }

  void on_worker_message(Worker& w, ojson header, std::vector<std::string> blobs) {
    if (w.stopped_by_us) return;  // timed out or retired: what it still says is moot
    const std::string kind = header.value("kind", std::string());
    if (kind == "hello") {
      if (header.value("ok", false)) {
        if (w.phase == Worker::Phase::starting) w.phase = Worker::Phase::idle;
        header.erase("kind");
        header.erase("ok");
        gl_info = std::move(header);
        backend_error.reset();
        answer_info_waiters();
      } else {
        backend_error = reply_error_from_json(header.value("error", ojson()));
        log("render worker %d could not start: %s", static_cast<int>(w.pid),
            backend_error->message.c_str());
        w.phase = Worker::Phase::stopping;  // it exits; the reap counts it as a crash
        if (!any_worker_up()) {
          std::deque<Job> failed = std::move(queue);
          queue.clear();
          for (Job& job : failed) deliver(job.conn, job.seq, error_reply(job.id, *backend_error));
          answer_info_waiters();
        }
      }
      return;
    }
    if (kind == "started") {
      w.started = true;
      return;
    }
    if (kind != "result" || !w.job) {
      protocol_violation(w, "a message the supervisor did not expect");
      return;
    }
    Job job = std::move(*w.job);
    w.job.reset();
    w.started = false;
    if (w.phase == Worker::Phase::busy) w.phase = Worker::Phase::idle;
    ++w.served;
    crash_streak = 0;
    const auto now = Clock::now();
    const SupervisorTimings timings{job.parse_ms, ms_between(job.received, job.dispatched),
                                    ms_between(job.received, now)};
    Reply reply;
    if (header.value("ok", false)) {
      std::vector<ReplyImage> images;
      const ojson names = header.value("images", ojson::array());
      for (std::size_t i = 0; i < blobs.size(); ++i) {
        std::string name = i < names.size() && names[i].is_string() ? names[i].get<std::string>()
                                                                    : "blob" + std::to_string(i);
        images.push_back({std::move(name), std::move(blobs[i])});
      }
      reply = success_reply(job.id, header, std::move(images), job.encoding, timings);
    } else {
      reply = error_reply(job.id, reply_error_from_json(header.value("error", ojson())));
    }
    deliver(job.conn, job.seq, std::move(reply));
    if (options.max_requests > 0 && w.served >= options.max_requests &&
        w.phase == Worker::Phase::idle) {
      log("recycling render worker %d after %d requests", static_cast<int>(w.pid), w.served);
      w.phase = Worker::Phase::stopping;
      w.stopped_by_us = true;
      w.channel.reset();  // it reads EOF and exits
    }
  }

  void flush(Worker& w) {
    if (!w.channel || w.out.empty()) return;
    if (w.out.flush(w.channel.get()) == OutQueue::Status::broken) {
      // The worker is dead or dying; the reap decides what its request gets.
      ::kill(w.pid, SIGKILL);
      w.phase = Worker::Phase::stopping;
      w.out.clear();
    }
  }

  /// The next queued job whose client is still there to read the reply.
  std::optional<Job> next_job() {
    while (!queue.empty()) {
      Job job = std::move(queue.front());
      queue.pop_front();
      if (auto c = connections.find(job.conn); c != connections.end() && !c->second.broken)
        return job;
    }
    return std::nullopt;
  }

  void dispatch() {
    const auto now = Clock::now();  // after the requests being dispatched were read
    for (auto& [worker_pid, w] : workers) {
      if (w.phase != Worker::Phase::idle || !w.channel) continue;
      std::optional<Job> job = next_job();
      if (!job) return;
      w.out.push(job->header + "\n");
      for (const std::string& blob : job->blobs) w.out.push(blob);  // kept for a retry
      job->dispatched = now;
      w.deadline = now + std::chrono::milliseconds(options.timeout_ms);
      w.job = std::move(job);
      w.started = false;
      w.phase = Worker::Phase::busy;
      flush(w);
    }
  }

  void check_deadlines(Clock::time_point now) {
    for (auto& [worker_pid, w] : workers) {
      if (w.phase == Worker::Phase::starting && now >= w.deadline) {
        // Killed as a crash (the reap counts it and backs off), not as one of ours.
        log("render worker %d did not start within --timeout-ms %d; killed it",
            static_cast<int>(worker_pid), options.timeout_ms);
        ::kill(worker_pid, SIGKILL);
        w.phase = Worker::Phase::stopping;
        continue;
      }
      if (!w.job || now < w.deadline) continue;
      ::kill(worker_pid, SIGKILL);
      Job job = std::move(*w.job);
      w.job.reset();
      w.phase = Worker::Phase::stopping;
      w.stopped_by_us = true;
      log("request %s ran past --timeout-ms %d; killed render worker %d", job.id.dump().c_str(),
          options.timeout_ms, static_cast<int>(worker_pid));
      deliver(
          job.conn, job.seq,
          error_reply(job.id, reply_error(ServiceError::timeout,
                                          "the render did not finish within " +
                                              std::to_string(options.timeout_ms) +
                                              " ms (the server's --timeout-ms); its worker was "
                                              "stopped and replaced. Ask for a smaller image, "
                                              "fewer samples or triangles, or a longer timeout")));
    }
  }

  void reap() {
    for (;;) {
      int status = 0;
      const pid_t child = ::waitpid(-1, &status, WNOHANG | WUNTRACED);
      if (child <= 0) return;
      auto it = workers.find(child);
      if (it == workers.end()) continue;
      if (WIFSTOPPED(status)) {
        on_worker_stop(it->second, WSTOPSIG(status));
        continue;
      }
      on_worker_exit(it->second, status);
      workers.erase(it);
    }
  }

  /// A worker stopped by a signal (SIGSTOP, SIGTSTP...) serves nobody until someone sends
  /// it SIGCONT. One that holds no request it has read is replaced at once, so the next
  /// request does not wait out --timeout-ms on it (a request it had not read yet goes to the
  /// next worker). One in the middle of a render keeps its deadline: the render may go on.
  void on_worker_stop(Worker& w, int sig) {
    if (w.phase == Worker::Phase::stopping || (w.job && w.started)) return;
    log("render worker %d was stopped by %s while %s; killed it, a new one starts",
        static_cast<int>(w.pid), signal_name(sig).c_str(),
        w.phase == Worker::Phase::starting ? "starting" : "idle");
    ::kill(w.pid, SIGKILL);
    w.phase = Worker::Phase::stopping;
    w.stopped_by_us = true;
  }

  void on_worker_exit(Worker& w, int status) {
    read_worker(w);  // whatever it wrote before it died (it cannot block: the peer is gone)
    const std::string how = describe_exit(status);
    if (w.job) {
      Job job = std::move(*w.job);
      w.job.reset();
      if (!w.started) {
        // The worker never read this request, so the request cannot have caused the
        // crash: it goes to the next worker.
        log("render worker %d %s before reading request %s; it goes to another worker",
            static_cast<int>(w.pid), how.c_str(), job.id.dump().c_str());
        queue.push_front(std::move(job));
      } else {
        log("render worker %d %s while rendering request %s", static_cast<int>(w.pid), how.c_str(),
            job.id.dump().c_str());
        deliver(
            job.conn, job.seq,
            error_reply(job.id,
                        reply_error(ServiceError::worker_crashed,
                                    "the render worker (pid " + std::to_string(w.pid) + ") " + how +
                                        " while rendering this request; the service "
                                        "started a new worker, and this request was not "
                                        "retried")));
      }
    } else if (!w.stopped_by_us && !force_stop) {
      log("render worker %d %s", static_cast<int>(w.pid), how.c_str());
    }
    if (!w.stopped_by_us) {
      ++crash_streak;
      next_spawn = Clock::now() + std::chrono::milliseconds(backoff_ms(crash_streak));
    }
  }

  // ---- signals, connections, shutdown ---------------------------------------------

  void read_signals() {
    bool child = false;
    signalfd_siginfo info{};
    while (::read(signals.get(), &info, sizeof(info)) == static_cast<ssize_t>(sizeof(info))) {
      if (info.ssi_signo == SIGCHLD) {
        child = true;
      } else if (++stop_signals == 1) {
        begin_shutdown(signal_name(static_cast<int>(info.ssi_signo)).c_str());
      } else {
        log("second %s: stopping now", signal_name(static_cast<int>(info.ssi_signo)).c_str());
        force_stop = true;
      }
    }
    if (child) reap();
  }

  void begin_shutdown(const char* why) {
    std::size_t in_flight = queue.size();
    for (const auto& [worker_pid, w] : workers) in_flight += w.job ? 1 : 0;
    log("%s: finishing %zu requests in flight, then exiting", why, in_flight);
    draining = true;
    listeners.clear();
    for (auto& [id, c] : connections) {
      if (!c.reading) continue;
      c.reading = false;
      c.cut_by_shutdown = true;
      c.reader.finish();
    }
  }

  void accept_all(Listener& listener) {
    for (;;) {
      std::string error;
      UniqueFd fd = listener.accept(error);
      if (!fd) {
        if (!error.empty()) log("%s", error.c_str());
        return;
      }
      const std::uint64_t id = next_connection++;
      Connection& c = connections[id];
      c.id = id;
      c.name = listener.describe() + " client " + std::to_string(id);
      c.in_fd = c.out_fd = fd.get();
      c.socket = std::move(fd);
      c.reader = FrameReader(client_frame);
    }
  }

  bool finished(const Connection& c) const {
    return c.broken || (!c.reading && c.reader.done() && c.unanswered == 0 && c.out.empty());
  }

  void open_stdio() {
    for (int fd : {0, 1}) {
      struct stat st {};
      if (::fstat(fd, &st) == 0 && (S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode))) {
        stdio_flags[fd] = ::fcntl(fd, F_GETFL);
        if (stdio_flags[fd] >= 0) ::fcntl(fd, F_SETFL, stdio_flags[fd] | O_NONBLOCK);
      }
    }
    const std::uint64_t id = next_connection++;
    Connection& c = connections[id];
    c.id = id;
    c.name = "stdio";
    c.in_fd = 0;
    c.out_fd = 1;
    c.reader = FrameReader(client_frame);
  }

  // ---- the loop --------------------------------------------------------------------

  int poll_timeout(Clock::time_point now) const {
    std::optional<Clock::time_point> wake;
    auto earliest = [&](Clock::time_point t) { wake = wake ? std::min(*wake, t) : t; };
    for (const auto& [worker_pid, w] : workers)
      if (w.job || w.phase == Worker::Phase::starting) earliest(w.deadline);
    const bool want_spawn = (!draining || !queue.empty()) && live_workers() < options.workers;
    if (want_spawn) earliest(next_spawn);
    if (!wake) return -1;
    if (*wake <= now) return 0;
    const double ms = std::ceil(ms_between(now, *wake));
    return static_cast<int>(std::min(ms, 60'000.0));
  }

  int run() {
    enum class Kind { signal_fd, listener, conn_in, conn_out, worker };
    struct Target {
      Kind kind;
      std::uint64_t id;
    };
    std::vector<pollfd> fds;
    std::vector<Target> targets;

    spawn_workers(Clock::now());
    while (!force_stop && !(draining && connections.empty())) {
      fds.clear();
      targets.clear();
      auto add = [&](int fd, short events, Kind kind, std::uint64_t id) {
        fds.push_back({fd, events, 0});
        targets.push_back({kind, id});
      };
      add(signals.get(), POLLIN, Kind::signal_fd, 0);
      for (std::size_t i = 0; i < listeners.size(); ++i)
        add(listeners[i]->fd(), POLLIN, Kind::listener, i);
      for (const auto& [id, c] : connections) {
        const bool want_in = c.reading && !c.broken && c.unanswered < kPipelineWindow &&
                             c.out.bytes() < kMaxBufferedReplies;
        const bool want_out = !c.broken && !c.out.empty();
        if (c.in_fd == c.out_fd) {
          const short events =
              static_cast<short>((want_in ? POLLIN : 0) | (want_out ? POLLOUT : 0));
          if (events) add(c.in_fd, events, Kind::conn_in, id);
        } else {
          if (want_in) add(c.in_fd, POLLIN, Kind::conn_in, id);
          if (want_out) add(c.out_fd, POLLOUT, Kind::conn_out, id);
        }
      }
      for (const auto& [worker_pid, w] : workers) {
        if (!w.channel) continue;
        add(w.channel.get(), static_cast<short>(POLLIN | (w.out.empty() ? 0 : POLLOUT)),
            Kind::worker, static_cast<std::uint64_t>(worker_pid));
      }

      const int ready = ::poll(fds.data(), fds.size(), poll_timeout(Clock::now()));
      if (ready < 0 && errno != EINTR) {
        log("poll failed: %s", std::strerror(errno));
        force_stop = true;
        break;
      }
      for (std::size_t i = 0; ready > 0 && i < fds.size(); ++i) {
        const short ev = fds[i].revents;
        if (!ev) continue;
        const Target t = targets[i];
        switch (t.kind) {
          case Kind::signal_fd:
            read_signals();
            break;
          case Kind::listener:
            if (t.id < listeners.size()) accept_all(*listeners[t.id]);
            break;
          case Kind::conn_in:
          case Kind::conn_out: {
            auto it = connections.find(t.id);
            if (it == connections.end()) break;
            Connection& c = it->second;
            const bool in = t.kind == Kind::conn_in && (ev & (POLLIN | POLLHUP | POLLERR));
            if (in && c.reading) read_connection(c);
            if (ev & POLLOUT) flush(c);
            if (t.kind == Kind::conn_out && (ev & (POLLERR | POLLHUP)) && !(ev & POLLOUT))
              mark_broken(c, "its output was closed");
            if (ev & POLLNVAL) mark_broken(c, "its descriptor is not open");
            break;
          }
          case Kind::worker: {
            auto it = workers.find(static_cast<pid_t>(t.id));
            if (it == workers.end()) break;
            if (ev & POLLOUT) flush(it->second);
            if (ev & (POLLIN | POLLHUP | POLLERR)) read_worker(it->second);
            break;
          }
        }
      }

      const auto now = Clock::now();
      check_deadlines(now);
      for (auto& [id, c] : connections) pump(c);
      spawn_workers(now);
      dispatch();
      std::erase_if(connections, [&](const auto& kv) {
        if (!finished(kv.second)) return false;
        // stdio without listeners: when that stream is done, so is the service.
        if (!kv.second.socket && listeners.empty()) draining = true;
        return true;
      });
    }
    teardown();
    return 0;
  }

  void teardown() {
    for (auto& [worker_pid, w] : workers) {
      if (w.phase != Worker::Phase::idle) ::kill(worker_pid, SIGKILL);
      w.channel.reset();  // an idle worker reads EOF and exits cleanly
    }
    for (auto& [worker_pid, w] : workers) {
      int status = 0;
      while (::waitpid(worker_pid, &status, 0) < 0 && errno == EINTR) {
      }
    }
    workers.clear();
    listeners.clear();
  }

  ~State() {
    for (int fd : {0, 1})
      if (stdio_flags[fd] >= 0) ::fcntl(fd, F_SETFL, stdio_flags[fd]);
    ::sigaction(SIGPIPE, &old_pipe, nullptr);
    ::sigprocmask(SIG_SETMASK, &old_mask, nullptr);
  }
};

Result<std::unique_ptr<Supervisor>> Supervisor::create(const ServeOptions& options) {
  auto state = std::make_unique<State>();
  state->options = options;
  state->client_frame = {options.max_header_bytes, options.common.json.max_bytes};
  state->worker_config = {options.common.context,
                          options.common.limits,
                          options.common.json,
                          options.common.asset_root,
                          FrameLimits{options.max_header_bytes, UINT64_MAX},
                          std::uint64_t(options.worker_memory_mb) << 20,
                          options.common.renderer,
                          options.workers < static_cast<int>(std::thread::hardware_concurrency()),
                          render_threads(options)};
  // Before any worker exists: they inherit the environment, and read it at their first GL.
  apply_shader_cache_environment(options.common);
  // Every request allocates and frees image-sized buffers (readback, PNG, the reply). By
  // default glibc hands a freed heap top back to the kernel and takes it again on the next
  // request, which then pays a page fault per 4 KiB: about 20 us each on some virtual
  // machines (this project's benchmark machine), 5 ms per MiB, as much as a whole S1 render.
  // Keep freed memory for reuse instead (the peak is what it is either way). glibc's malloc
  // settings are per process and survive fork(), so the workers keep them too.
  ::mallopt(M_TRIM_THRESHOLD, 256 << 20);
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);

  // A client that goes away mid-reply must cost a failed write (EPIPE), not the process.
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  ::sigaction(SIGPIPE, &ignore, &state->old_pipe);

  sigset_t mask;
  sigemptyset(&mask);
  sigaddset(&mask, SIGTERM);
  sigaddset(&mask, SIGINT);
  sigaddset(&mask, SIGCHLD);
  if (::sigprocmask(SIG_BLOCK, &mask, &state->old_mask) != 0)
    return make_error(ErrorCode::internal, std::string("sigprocmask: ") + std::strerror(errno));
  state->signals.reset(::signalfd(-1, &mask, SFD_NONBLOCK | SFD_CLOEXEC));
  if (!state->signals)
    return make_error(ErrorCode::internal, std::string("signalfd: ") + std::strerror(errno));

  for (const std::string& spec : options.listen) {
    auto listener = Listener::open(spec);
    if (!listener) return listener.error();
    // Always printed, --quiet or not: with port 0 it is how a client learns the port.
    const std::string line = "shadepipe serve: listening on " + listener.value()->describe() + "\n";
    (void)!::write(2, line.data(), line.size());
    state->listeners.push_back(std::move(listener.value()));
  }
  if (options.stdio || options.listen.empty()) state->open_stdio();
  return std::unique_ptr<Supervisor>(new Supervisor(std::move(state)));
}

Supervisor::Supervisor(std::unique_ptr<State> state) : state_(std::move(state)) {}
Supervisor::~Supervisor() = default;

int Supervisor::run() {
  return state_->run();
}

}  // namespace shadepipe::server
