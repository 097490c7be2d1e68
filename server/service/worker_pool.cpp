#include "service/worker_pool.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>

namespace shadepipe::server {

namespace {

constexpr std::size_t kReadChunk = std::size_t{1} << 16;
constexpr int kBackoffBaseMs = 100;
constexpr int kBackoffCapMs = 5000;

std::string describe_exit(int status) {
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* what = ::strsignal(sig);
    return "was killed by " + signal_name(sig) + (what ? std::string(" (") + what + ")" : "");
  }
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  return "ended (wait status " + std::to_string(status) + ")";
}

}  // namespace

WorkerPool::WorkerPool(const ServeOptions& options, WorkerConfig config, Events& events)
    : options_(options),
      config_(std::move(config)),
      log_(options.quiet),
      events_(events),
      supervisor_pid_(::getpid()),
      read_buffer_(kReadChunk) {}

std::string_view WorkerPool::phase_name(Worker::Phase phase) {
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

// ---- the queue -----------------------------------------------------------------------

void WorkerPool::submit(Job job) {
  if (backend_error_ && !any_worker_up()) {
    events_.reply(job.conn, job.seq, error_reply(job.id, *backend_error_));
    return;
  }
  if (queue_.size() >= static_cast<std::size_t>(options_.max_queue)) {
    events_.reply(job.conn, job.seq,
                  error_reply(job.id, reply_error(ServiceError::overloaded,
                                                  "the service is overloaded: " +
                                                      std::to_string(queue_.size()) +
                                                      " requests are already waiting for a render "
                                                      "worker (the server's --max-queue); try "
                                                      "again later")));
    return;
  }
  queue_.push_back(std::move(job));
}

void WorkerPool::drop(std::uint64_t conn) {
  std::erase_if(queue_, [&](const Job& j) { return j.conn == conn; });
}

std::size_t WorkerPool::in_flight() const {
  std::size_t n = queue_.size();
  for (const auto& [worker_pid, w] : workers_) n += w.jobs.size();
  return n;
}

ReplyJson WorkerPool::describe_workers() const {
  ReplyJson list = ReplyJson::array();
  for (const auto& [worker_pid, w] : workers_) {
    if (w.phase == Worker::Phase::stopping) continue;
    // A worker still encoding a PNG is busy, though it may take the next request.
    const auto state = w.jobs.empty() ? phase_name(w.phase) : phase_name(Worker::Phase::busy);
    list.push_back({{"pid", worker_pid}, {"state", state}, {"requests", w.served}});
  }
  return list;
}

// ---- starting workers ----------------------------------------------------------------

bool WorkerPool::any_worker_up() const {
  return std::any_of(workers_.begin(), workers_.end(), [](const auto& kv) {
    return kv.second.phase == Worker::Phase::idle || kv.second.phase == Worker::Phase::busy;
  });
}

int WorkerPool::live_workers() const {
  return static_cast<int>(std::count_if(workers_.begin(), workers_.end(), [](const auto& kv) {
    return kv.second.phase != Worker::Phase::stopping;
  }));
}

int WorkerPool::backoff_ms(int streak) {
  if (streak <= 1) return 0;
  const int shift = std::min(streak - 2, 16);
  return std::min(kBackoffCapMs, kBackoffBaseMs << shift);
}

void WorkerPool::spawn_workers(Clock::time_point now, bool needed) {
  if (force_stop_) return;
  while (needed && live_workers() < options_.workers && now >= next_spawn_) {
    if (!spawn()) {
      ++crash_streak_;
      next_spawn_ = now + std::chrono::milliseconds(std::max(backoff_ms(crash_streak_), 100));
      return;
    }
  }
}

std::optional<Clock::time_point> WorkerPool::wake_time(bool draining) const {
  std::optional<Clock::time_point> wake;
  auto earliest = [&](Clock::time_point t) { wake = wake ? std::min(*wake, t) : t; };
  for (const auto& [worker_pid, w] : workers_) {
    if (w.phase == Worker::Phase::starting) earliest(w.deadline);
    if (!w.jobs.empty()) earliest(w.jobs.front().deadline);  // the first sent times out first
  }
  const bool want_spawn = (!draining || !queue_.empty()) && live_workers() < options_.workers;
  if (want_spawn) earliest(next_spawn_);
  return wake;
}

/// The child's side of fork(): a clean process around run_worker. Never returns.
void WorkerPool::become_worker(int channel) {
  // Die with the supervisor, even when it is killed without a chance to clean up.
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (::getppid() != supervisor_pid_) ::_exit(1);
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
  if (config_.render_threads > 0)
    ::setenv("LP_NUM_THREADS",
             std::to_string(config_.render_threads == 1 ? 0 : config_.render_threads).c_str(), 1);
  ::_exit(run_worker(3, config_));
}

bool WorkerPool::spawn() {
  int sv[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
    log_("cannot create a worker channel: %s", std::strerror(errno));
    return false;
  }
  const pid_t child = ::fork();
  if (child < 0) {
    log_("cannot fork a render worker: %s", std::strerror(errno));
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
  w.deadline = Clock::now() + std::chrono::milliseconds(options_.timeout_ms);
  workers_.emplace(child, std::move(w));
  log_("started render worker %d", static_cast<int>(child));
  return true;
}

// ---- the channel ---------------------------------------------------------------------

void WorkerPool::on_ready(pid_t pid, short revents) {
  auto it = workers_.find(pid);
  if (it == workers_.end()) return;
  if (revents & POLLOUT) flush(it->second);
  if (revents & (POLLIN | POLLHUP | POLLERR)) read_worker(it->second);
}

void WorkerPool::read_worker(Worker& w) {
  bool eof = false;
  while (w.channel) {
    const ssize_t n = ::read(w.channel.get(), read_buffer_.data(), read_buffer_.size());
    if (n > 0) {
      w.reader.feed({read_buffer_.data(), static_cast<std::size_t>(n)});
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
      ReplyJson doc = ReplyJson::parse(h->text, nullptr, false);
      if (doc.is_discarded() || !doc.is_object()) {
        protocol_violation(w, "a header that is not a JSON object");
        doc = ReplyJson::object();
      }
      w.reader.expect_blobs(declared_blob_lengths(doc));
      w.header = std::move(doc);
    } else if (auto* m = std::get_if<FrameReader::Message>(&*event)) {
      ReplyJson header = std::move(*w.header);
      w.header.reset();
      on_worker_message(w, std::move(header), std::move(m->blobs));
    }
    // A Failure is a message cut short by the worker's death: the exit status explains.
  }
}

void WorkerPool::protocol_violation(Worker& w, const char* what) {
  log_("render worker %d sent %s; stopping it", static_cast<int>(w.pid), what);
  ::kill(w.pid, SIGKILL);
  w.phase = Worker::Phase::stopping;
}

void WorkerPool::on_worker_message(Worker& w, ReplyJson header, std::vector<std::string> blobs) {
  if (w.stopped_by_us) return;  // timed out or retired: what it still says is moot
  const std::string kind = header.value("kind", std::string());
  if (kind == "hello") {
    if (header.value("ok", false)) {
      if (w.phase == Worker::Phase::starting) w.phase = Worker::Phase::idle;
      header.erase("kind");
      header.erase("ok");
      gl_info_ = std::move(header);
      backend_error_.reset();
      events_.backend_changed();
    } else {
      backend_error_ = reply_error_from_json(header.value("error", ReplyJson()));
      log_("render worker %d could not start: %s", static_cast<int>(w.pid),
           backend_error_->message.c_str());
      w.phase = Worker::Phase::stopping;  // it exits; the reap counts it as a crash
      if (!any_worker_up()) {
        std::deque<Job> failed = std::move(queue_);
        queue_.clear();
        for (Job& job : failed)
          events_.reply(job.conn, job.seq, error_reply(job.id, *backend_error_));
        events_.backend_changed();
      }
    }
    return;
  }
  if (kind == "started" && !w.jobs.empty() && !w.jobs.back().started) {
    w.jobs.back().started = true;
    return;
  }
  if (kind == "ready" && !w.jobs.empty() && w.jobs.back().started && !w.jobs.back().drawn) {
    w.jobs.back().drawn = true;  // its result follows; the next Job may go now
    if (w.phase == Worker::Phase::busy) w.phase = Worker::Phase::idle;
    return;
  }
  if (kind != "result" || w.jobs.empty()) {
    protocol_violation(w, "a message the supervisor did not expect");
    return;
  }
  Job job = std::move(w.jobs.front().job);
  w.jobs.pop_front();
  if (w.phase == Worker::Phase::busy && (w.jobs.empty() || w.jobs.back().drawn))
    w.phase = Worker::Phase::idle;
  ++w.served;
  crash_streak_ = 0;
  const auto now = Clock::now();
  const SupervisorTimings timings{job.parse_ms, ms_between(job.received, job.dispatched),
                                  ms_between(job.received, now)};
  Reply reply;
  if (header.value("ok", false)) {
    std::vector<ReplyImage> images;
    const ReplyJson names = header.value("images", ReplyJson::array());
    const ReplyJson types = header.value("types", ReplyJson::array());
    for (std::size_t i = 0; i < blobs.size(); ++i) {
      std::string name = i < names.size() && names[i].is_string() ? names[i].get<std::string>()
                                                                  : "blob" + std::to_string(i);
      std::string type =
          i < types.size() && types[i].is_string() ? types[i].get<std::string>() : "image/png";
      images.push_back({std::move(name), std::move(blobs[i]), std::move(type)});
    }
    reply = success_reply(job.id, header, std::move(images), job.encoding, timings);
  } else {
    reply = error_reply(job.id, reply_error_from_json(header.value("error", ReplyJson())));
  }
  events_.reply(job.conn, job.seq, std::move(reply));
  if (options_.max_requests > 0 && w.served >= options_.max_requests && w.jobs.empty() &&
      w.phase == Worker::Phase::idle) {
    log_("recycling render worker %d after %d requests", static_cast<int>(w.pid), w.served);
    w.phase = Worker::Phase::stopping;
    w.stopped_by_us = true;
    w.channel.reset();  // it reads EOF and exits
  }
}

void WorkerPool::flush(Worker& w) {
  if (!w.channel || w.out.empty()) return;
  if (w.out.flush(w.channel.get()) == OutQueue::Status::broken) {
    // The worker is dead or dying; the reap decides what its request gets.
    ::kill(w.pid, SIGKILL);
    w.phase = Worker::Phase::stopping;
    w.out.clear();
  }
}

// ---- dispatch and deadlines ----------------------------------------------------------

/// The next queued job whose client is still there to read the reply.
std::optional<Job> WorkerPool::next_job() {
  while (!queue_.empty()) {
    Job job = std::move(queue_.front());
    queue_.pop_front();
    if (events_.wants_reply(job.conn)) return job;
  }
  return std::nullopt;
}

void WorkerPool::dispatch() {
  const auto now = Clock::now();  // after the requests being dispatched were read
  for (auto& [worker_pid, w] : workers_) {
    if (w.phase != Worker::Phase::idle || !w.channel || w.jobs.size() >= 2) continue;
    // A worker due for recycling takes no more than --max-requests in all.
    if (options_.max_requests > 0 &&
        w.served + static_cast<int>(w.jobs.size()) >= options_.max_requests)
      continue;
    std::optional<Job> job = next_job();
    if (!job) return;
    w.out.push(job->header + "\n");
    for (const std::string& blob : job->blobs) w.out.push(blob);  // kept for a retry
    job->dispatched = now;
    w.jobs.push_back({std::move(*job), now + std::chrono::milliseconds(options_.timeout_ms)});
    w.phase = Worker::Phase::busy;
    flush(w);
  }
}

void WorkerPool::check_deadlines(Clock::time_point now) {
  for (auto& [worker_pid, w] : workers_) {
    if (w.phase == Worker::Phase::starting && now >= w.deadline) {
      // Killed as a crash (the reap counts it and backs off), not as one of ours.
      log_("render worker %d did not start within --timeout-ms %d; killed it",
           static_cast<int>(worker_pid), options_.timeout_ms);
      ::kill(worker_pid, SIGKILL);
      w.phase = Worker::Phase::stopping;
      continue;
    }
    if (w.jobs.empty() || now < w.jobs.front().deadline) continue;
    ::kill(worker_pid, SIGKILL);
    Job job = std::move(w.jobs.front().job);
    w.jobs.pop_front();
    w.phase = Worker::Phase::stopping;
    w.stopped_by_us = true;
    log_("request %s ran past --timeout-ms %d; killed render worker %d", job.id.dump().c_str(),
         options_.timeout_ms, static_cast<int>(worker_pid));
    // The request sent after it (it was being drawn, or not read yet) did not cause the kill:
    // it goes to the next worker, from the front of the queue.
    for (auto it = w.jobs.rbegin(); it != w.jobs.rend(); ++it) {
      log_("request %s goes to another worker", it->job.id.dump().c_str());
      queue_.push_front(std::move(it->job));
    }
    w.jobs.clear();
    events_.reply(
        job.conn, job.seq,
        error_reply(job.id, reply_error(ServiceError::timeout,
                                        "the render did not finish within " +
                                            std::to_string(options_.timeout_ms) +
                                            " ms (the server's --timeout-ms); its worker was "
                                            "stopped and replaced. Ask for a smaller image, "
                                            "fewer samples or triangles, or a longer timeout")));
  }
}

// ---- reaping -------------------------------------------------------------------------

void WorkerPool::reap() {
  for (;;) {
    int status = 0;
    const pid_t child = ::waitpid(-1, &status, WNOHANG | WUNTRACED);
    if (child <= 0) return;
    auto it = workers_.find(child);
    if (it == workers_.end()) continue;
    if (WIFSTOPPED(status)) {
      on_worker_stop(it->second, WSTOPSIG(status));
      continue;
    }
    on_worker_exit(it->second, status);
    workers_.erase(it);
  }
}

/// A worker stopped by a signal (SIGSTOP, SIGTSTP...) serves nobody until someone sends it
/// SIGCONT. One that holds no request it has read is replaced at once, so the next request
/// does not wait out --timeout-ms on it (a request it had not read yet goes to the next
/// worker). One in the middle of a render keeps its deadline: the render may go on.
void WorkerPool::on_worker_stop(Worker& w, int sig) {
  const bool rendering =
      std::any_of(w.jobs.begin(), w.jobs.end(), [](const Held& h) { return h.started; });
  if (w.phase == Worker::Phase::stopping || rendering) return;
  log_("render worker %d was stopped by %s while %s; killed it, a new one starts",
       static_cast<int>(w.pid), signal_name(sig).c_str(),
       w.phase == Worker::Phase::starting ? "starting" : "idle");
  ::kill(w.pid, SIGKILL);
  w.phase = Worker::Phase::stopping;
  w.stopped_by_us = true;
}

void WorkerPool::on_worker_exit(Worker& w, int status) {
  read_worker(w);  // whatever it wrote before it died (it cannot block: the peer is gone)
  const std::string how = describe_exit(status);
  std::deque<Held> held = std::move(w.jobs);
  w.jobs.clear();
  for (Held& h : held) {
    Job& job = h.job;
    if (!h.started) {
      // The worker never read this request (the last it was sent), so the request cannot
      // have caused the crash: it goes to the next worker.
      log_("render worker %d %s before reading request %s; it goes to another worker",
           static_cast<int>(w.pid), how.c_str(), job.id.dump().c_str());
      queue_.push_front(std::move(job));
    } else {
      log_("render worker %d %s while rendering request %s", static_cast<int>(w.pid), how.c_str(),
           job.id.dump().c_str());
      events_.reply(
          job.conn, job.seq,
          error_reply(job.id,
                      reply_error(ServiceError::worker_crashed,
                                  "the render worker (pid " + std::to_string(w.pid) + ") " + how +
                                      " while rendering this request; the service "
                                      "started a new worker, and this request was not "
                                      "retried")));
    }
  }
  if (held.empty() && !w.stopped_by_us && !force_stop_)
    log_("render worker %d %s", static_cast<int>(w.pid), how.c_str());
  if (!w.stopped_by_us) {
    ++crash_streak_;
    next_spawn_ = Clock::now() + std::chrono::milliseconds(backoff_ms(crash_streak_));
  }
}

void WorkerPool::teardown() {
  for (auto& [worker_pid, w] : workers_) {
    if (w.phase != Worker::Phase::idle || !w.jobs.empty()) ::kill(worker_pid, SIGKILL);
    w.channel.reset();  // an idle worker reads EOF and exits cleanly
  }
  for (auto& [worker_pid, w] : workers_) {
    int status = 0;
    while (::waitpid(worker_pid, &status, 0) < 0 && errno == EINTR) {
    }
  }
  workers_.clear();
}

}  // namespace shadepipe::server
