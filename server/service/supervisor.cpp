#include "service/supervisor.hpp"

#include <fcntl.h>
#include <malloc.h>
#include <poll.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "protocol/reply.hpp"
#include "service/client_streams.hpp"
#include "service/listener.hpp"
#include "service/serve_log.hpp"
#include "service/version.hpp"
#include "service/worker.hpp"
#include "service/worker_pool.hpp"

namespace shadepipe::server {

namespace {

using nlohmann::json;
using ojson = ReplyJson;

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

/// What each worker is told, from the command line.
WorkerConfig worker_config(const ServeOptions& options) {
  return {options.common.context,
          options.common.limits,
          options.common.json,
          options.common.asset_root,
          FrameLimits{options.max_header_bytes, UINT64_MAX},
          std::uint64_t(options.worker_memory_mb) << 20,
          options.common.renderer,
          options.workers < static_cast<int>(std::thread::hardware_concurrency()),
          render_threads(options),
          options.sandbox};
}

}  // namespace

/// The glue: the loop polls the streams, the workers, the listeners and the signalfd; the
/// streams' Jobs go to the pool, the pool's replies to the streams; info requests are answered
/// here, from both.
struct Supervisor::State final : ClientStreams::Events, WorkerPool::Events {
  explicit State(const ServeOptions& serve_options)
      : options(serve_options),
        log(serve_options.quiet),
        streams(serve_options, *this),
        pool(serve_options, worker_config(serve_options), *this) {}

  ServeOptions options;
  ServeLog log;
  pid_t pid = ::getpid();

  UniqueFd signals;
  sigset_t old_mask{};
  struct sigaction old_pipe {};
  std::vector<std::unique_ptr<Listener>> listeners;
  int stdio_flags[2] = {-1, -1};  ///< fd 0/1 flags before we made them non-blocking

  ClientStreams streams;
  WorkerPool pool;
  struct InfoWaiter {
    std::uint64_t conn, seq;
    json id;
  };
  std::vector<InfoWaiter> info_waiters;

  bool draining = false;
  bool force_stop = false;
  int stop_signals = 0;

  // ---- between the streams and the pool ----------------------------------------------

  void job(Job job) override { pool.submit(std::move(job)); }
  void info(std::uint64_t conn, std::uint64_t seq, const json& id) override {
    answer_info(conn, seq, id);
  }
  void dropped(std::uint64_t conn) override { pool.drop(conn); }
  void input_ended(const ClientStream& c) override {
    if (c.is_stdio() && listeners.empty() && !draining) {
      // stdio without listeners: the end of stdin is the end of the service, once every
      // request read so far is answered.
      draining = true;
    }
  }

  void reply(std::uint64_t conn, std::uint64_t seq, Reply reply) override {
    streams.deliver(conn, seq, std::move(reply));
  }
  bool wants_reply(std::uint64_t conn) const override { return streams.wants_reply(conn); }
  void backend_changed() override { answer_info_waiters(); }

  // ---- info --------------------------------------------------------------------------

  ojson info_fields() const {
    ojson fields = {{"version", version()}, {"pid", pid}};
    for (const char* key : {"backend", "gl_vendor", "gl_renderer", "gl_version", "glsl_version",
                            "max_samples", "max_image_size", "sandbox"}) {
      if (pool.gl_info().contains(key)) fields[key] = pool.gl_info()[key];
    }
    ojson limits = limits_json(options.common, {{"max_header_bytes", options.max_header_bytes}});
    limits["max_queue"] = options.max_queue;
    limits["timeout_ms"] = options.timeout_ms;
    limits["max_requests"] = options.max_requests;
    limits["worker_memory_mb"] = options.worker_memory_mb;
    fields["limits"] = std::move(limits);
    fields["renderer"] = renderer_json(options.common);
    fields["renderer"]["render_threads"] = effective_render_threads(pool.config());
    fields["workers"] = pool.describe_workers();
    fields["queued"] = pool.queued();
    return fields;
  }

  void answer_info(std::uint64_t conn, std::uint64_t seq, const json& id) {
    if (!pool.gl_info().is_null()) {
      streams.deliver(conn, seq, info_reply(id, info_fields()));
    } else if (pool.backend_error()) {
      streams.deliver(conn, seq, error_reply(id, *pool.backend_error()));
    } else {
      info_waiters.push_back({conn, seq, id});  // answered when the first worker is up
    }
  }

  void answer_info_waiters() {
    std::vector<InfoWaiter> waiters = std::move(info_waiters);
    info_waiters.clear();
    for (const InfoWaiter& w : waiters) answer_info(w.conn, w.seq, w.id);
  }

  // ---- signals, listeners, shutdown --------------------------------------------------

  void stop_now() {
    force_stop = true;
    pool.force_stop();
  }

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
        stop_now();
      }
    }
    if (child) pool.reap();
  }

  void begin_shutdown(const char* why) {
    log("%s: finishing %zu requests in flight, then exiting", why, pool.in_flight());
    draining = true;
    listeners.clear();
    streams.stop_reading();
  }

  void accept_all(Listener& listener) {
    for (;;) {
      std::string error;
      UniqueFd fd = listener.accept(error);
      if (!fd) {
        if (!error.empty()) log("%s", error.c_str());
        return;
      }
      streams.open_socket(listener.describe(), std::move(fd));
    }
  }

  void open_stdio() {
    for (int fd : {0, 1}) {
      struct stat st {};
      if (::fstat(fd, &st) == 0 && (S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode))) {
        stdio_flags[fd] = ::fcntl(fd, F_GETFL);
        if (stdio_flags[fd] >= 0) ::fcntl(fd, F_SETFL, stdio_flags[fd] | O_NONBLOCK);
      }
    }
    streams.open_stdio();
  }

  // ---- the loop ----------------------------------------------------------------------

  void spawn_workers(Clock::time_point now) {
    pool.spawn_workers(now, !draining || pool.queued() > 0 || !info_waiters.empty());
  }

  int poll_timeout(Clock::time_point now) const {
    const std::optional<Clock::time_point> wake = pool.wake_time(draining);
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
    while (!force_stop && !(draining && streams.empty())) {
      fds.clear();
      targets.clear();
      auto add = [&](int fd, short events, Kind kind, std::uint64_t id) {
        fds.push_back({fd, events, 0});
        targets.push_back({kind, id});
      };
      add(signals.get(), POLLIN, Kind::signal_fd, 0);
      for (std::size_t i = 0; i < listeners.size(); ++i)
        add(listeners[i]->fd(), POLLIN, Kind::listener, i);
      streams.each_poll_fd([&](int fd, short events, std::uint64_t id, bool output) {
        add(fd, events, output ? Kind::conn_out : Kind::conn_in, id);
      });
      pool.each_poll_fd([&](int fd, short events, pid_t worker_pid) {
        add(fd, events, Kind::worker, static_cast<std::uint64_t>(worker_pid));
      });

      const int ready = ::poll(fds.data(), fds.size(), poll_timeout(Clock::now()));
      if (ready < 0 && errno != EINTR) {
        log("poll failed: %s", std::strerror(errno));
        stop_now();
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
          case Kind::conn_out:
            streams.on_ready(t.id, ev, t.kind == Kind::conn_out);
            break;
          case Kind::worker:
            pool.on_ready(static_cast<pid_t>(t.id), ev);
            break;
        }
      }

      const auto now = Clock::now();
      pool.check_deadlines(now);
      streams.pump_all();
      spawn_workers(now);
      pool.dispatch();
      streams.erase_finished([&](const ClientStream& c) {
        // stdio without listeners: when that stream is done, so is the service.
        if (c.is_stdio() && listeners.empty()) draining = true;
      });
    }
    pool.teardown();
    listeners.clear();
    return 0;
  }

  ~State() {
    for (int fd : {0, 1})
      if (stdio_flags[fd] >= 0) ::fcntl(fd, F_SETFL, stdio_flags[fd]);
    ::sigaction(SIGPIPE, &old_pipe, nullptr);
    ::sigprocmask(SIG_SETMASK, &old_mask, nullptr);
  }
};

Result<std::unique_ptr<Supervisor>> Supervisor::create(const ServeOptions& options) {
  auto state = std::make_unique<State>(options);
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
