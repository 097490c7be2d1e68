// The render workers of `shadepipe serve`: their processes, their queue of Jobs, and their
// lives.
//
// The pool forks each worker (worker.hpp) before anything GL has happened in the supervisor,
// hands it a Job over its socketpair, and turns what comes back into the Job's Reply. A
// worker that says "ready" (its draw is done, its PNG is being encoded) gets the next
// queued Job at once, so it draws one request while it encodes the one before. It kills a worker
// with SIGKILL when its render passes --timeout-ms (or its hello is that late), recycles one after
// --max-requests, and reaps the dead: a request a dead worker had not read yet goes to the next
// worker, one it was rendering gets worker_crashed. A crash or a failed start makes the next spawn
// wait, longer each time crashes repeat (backoff_ms).
//
// It knows nothing of client streams: Jobs come in through submit(), replies leave through
// Events with the Job's (conn, seq). Like the streams, it does no polling itself.
#pragma once

#include <sys/types.h>

#include <poll.h>

#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/framing.hpp"
#include "protocol/reply.hpp"
#include "service/job.hpp"
#include "service/listener.hpp"
#include "service/out_queue.hpp"
#include "service/serve_log.hpp"
#include "service/serve_options.hpp"
#include "service/worker.hpp"

namespace shadepipe::server {

/// The render workers and the Jobs waiting for them.
class WorkerPool {
 public:
  /// What the pool needs from the rest of the service. Called from within the pool's
  /// methods.
  class Events {
   public:
    /// The reply of request `seq` of client stream `conn`.
    virtual void reply(std::uint64_t conn, std::uint64_t seq, Reply reply) = 0;
    /// Whether stream `conn` still reads replies (a Job of one that does not is skipped).
    virtual bool wants_reply(std::uint64_t conn) const = 0;
    /// A worker said hello, or none is up and the last one could not start: gl_info() or
    /// backend_error() has news.
    virtual void backend_changed() = 0;

   protected:
    ~Events() = default;
  };

  /// Uses options.workers, timeout_ms, max_queue, max_requests and quiet; each worker runs
  /// with `config`. `events` must outlive the pool.
  WorkerPool(const ServeOptions& options, WorkerConfig config, Events& events);

  /// Queues a Job, or answers it at once: with the backend's error when no worker can
  /// start, with overloaded past --max-queue.
  void submit(Job job);
  /// Forgets the queued Jobs of stream `conn` (its peer is gone).
  void drop(std::uint64_t conn);

  /// Starts workers up to --workers while `needed`, unless a back-off delay is running.
  void spawn_workers(Clock::time_point now, bool needed);
  /// Hands queued Jobs to idle workers.
  void dispatch();
  /// Kills the workers past their deadline; a render that timed out gets its reply.
  void check_deadlines(Clock::time_point now);
  /// Collects the workers that exited or stopped (after SIGCHLD).
  void reap();
  /// When check_deadlines or spawn_workers next has something to do; nullopt: nothing
  /// pending. Spawning counts unless `draining` with an empty queue.
  std::optional<Clock::time_point> wake_time(bool draining) const;

  /// Calls add(fd, events, pid) for every worker channel to poll now.
  template <class Add>
  void each_poll_fd(Add add) const {
    for (const auto& [worker_pid, w] : workers_) {
      if (!w.channel) continue;
      add(w.channel.get(), static_cast<short>(POLLIN | (w.out.empty() ? 0 : POLLOUT)), worker_pid);
    }
  }
  /// What poll() said of the channel of worker `pid`.
  void on_ready(pid_t pid, short revents);

  /// The service stops at once (a second SIGTERM): no worker starts any more, and an exit
  /// reaped from now on is not logged.
  void force_stop() { force_stop_ = true; }
  /// Stops every worker and waits for it: an idle one by closing its channel, the others with
  /// SIGKILL (their requests are lost).
  void teardown();

  /// Jobs queued or being rendered.
  std::size_t in_flight() const;
  std::size_t queued() const { return queue_.size(); }
  /// The workers as `info` lists them: [{"pid", "state", "requests"}, ...].
  ReplyJson describe_workers() const;
  /// The GL strings of the last worker that came up; null until one did.
  const ReplyJson& gl_info() const { return gl_info_; }
  /// Why the last worker could not start; empty once one did.
  const std::optional<ReplyError>& backend_error() const { return backend_error_; }
  const WorkerConfig& config() const { return config_; }

  /// The delay before the next spawn after `streak` crashes in a row: none for the first,
  /// then 100 ms doubling up to 5 s.
  static int backoff_ms(int streak);

 private:
  /// A Job sent to a worker.
  struct Held {
    Job job;
    Clock::time_point deadline;  ///< when it times out: --timeout-ms after it was sent
    bool started = false;        ///< the worker said it has read it
    bool drawn = false;          ///< the worker said "ready": its encode and result are left
  };
  struct Worker {
    /// idle: it can take a Job (it may still be encoding one); busy: it is drawing one.
    enum class Phase { starting, idle, busy, stopping };
    pid_t pid = -1;
    UniqueFd channel;
    FrameReader reader;
    OutQueue out;
    Phase phase = Phase::starting;
    /// Oldest first, as their results come: at most two, all drawn but the last.
    std::deque<Held> jobs;
    Clock::time_point deadline;  ///< while starting, when its hello is due
    int served = 0;
    bool stopped_by_us = false;       ///< killed for a timeout, or retired: no crash
    std::optional<ReplyJson> header;  ///< a message header whose blobs are still arriving
  };
  static std::string_view phase_name(Worker::Phase phase);

  bool any_worker_up() const;
  int live_workers() const;
  bool spawn();
  [[noreturn]] void become_worker(int channel);
  void read_worker(Worker& w);
  void protocol_violation(Worker& w, const char* what);
  void on_worker_message(Worker& w, ReplyJson header, std::vector<std::string> blobs);
  void flush(Worker& w);
  std::optional<Job> next_job();
  void on_worker_stop(Worker& w, int sig);
  void on_worker_exit(Worker& w, int status);

  ServeOptions options_;
  WorkerConfig config_;
  ServeLog log_;
  Events& events_;
  pid_t supervisor_pid_;
  std::map<pid_t, Worker> workers_;
  std::deque<Job> queue_;
  ReplyJson gl_info_;
  std::optional<ReplyError> backend_error_;
  int crash_streak_ = 0;
  Clock::time_point next_spawn_{};
  bool force_stop_ = false;
  std::vector<char> read_buffer_;
};

}  // namespace shadepipe::server
