#include "service/supervisor.hpp"

#include <fcntl.h>
#include <malloc.h>
#include <poll.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <sys/socket.h>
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
#include "service/systemd.hpp"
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

/// Whether a --listen names systemd's sockets: "systemd" (all) or "systemd:NAME".
bool names_systemd(std::string_view spec) {
  return spec == "systemd" || spec.starts_with("systemd:");
}

/// The sockets systemd passed that the --listen options name, adopted in the order of the
/// options (then of the descriptors). A passed socket no option names is closed, with a log
/// line; an option that names none is an error, as is "systemd" without any passed.
Result<std::vector<std::unique_ptr<Listener>>> systemd_listeners(const ServeOptions& options,
                                                                 const ServeLog& log) {
  std::vector<std::unique_ptr<Listener>> adopted;
  auto passed = take_passed_sockets();
  if (!passed) return passed.error();
  std::vector<bool> taken(passed->size(), false);
  std::string names;
  for (const PassedSocket& p : *passed) names += (names.empty() ? "\"" : ", \"") + p.name + "\"";
  for (const std::string& spec : options.listen) {
    if (!names_systemd(spec)) continue;
    const std::string_view wanted =
        spec == "systemd" ? std::string_view{} : std::string_view(spec).substr(8);
    bool any = false;
    for (std::size_t i = 0; i < passed->size(); ++i) {
      if (taken[i] || (!wanted.empty() && (*passed)[i].name != wanted)) continue;
      taken[i] = true;
      any = true;
      auto listener = Listener::adopt(UniqueFd((*passed)[i].fd), (*passed)[i].name);
      if (!listener) return listener.error();
      adopted.push_back(std::move(listener.value()));
    }
    if (!any) {
      return make_error(
          ErrorCode::invalid_request,
          "--listen " + spec + ": " +
              (passed->empty() ? std::string("systemd passed no sockets (LISTEN_FDS and "
                                             "LISTEN_PID are not set for this process)")
                               : "systemd passed none " +
                                     std::string(wanted.empty() ? "left" : "of that name") +
                                     "; it passed " + names));
    }
  }
  for (std::size_t i = 0; i < passed->size(); ++i) {
    if (taken[i]) continue;
    log("systemd passed descriptor %d as \"%s\", which no --listen names; closing it",
        (*passed)[i].fd, (*passed)[i].name.c_str());
    ::close((*passed)[i].fd);
  }
  return adopted;
}

/// Every listener of the command line: systemd's, then the addresses to bind.
Result<std::vector<std::unique_ptr<Listener>>> open_listeners(const ServeOptions& options,
                                                              const ServeLog& log) {
  std::vector<std::unique_ptr<Listener>> listeners;
  if (std::any_of(options.listen.begin(), options.listen.end(), names_systemd)) {
    auto adopted = systemd_listeners(options, log);
    if (!adopted) return adopted.error();
    listeners = std::move(adopted.value());
  } else if (const auto passed =
                 passed_sockets(std::getenv("LISTEN_PID"), std::getenv("LISTEN_FDS"),
                                std::getenv("LISTEN_FDNAMES"), ::getpid());
             passed && !passed->empty()) {
    log("systemd passed %zu sockets, which this service leaves alone: --listen systemd serves "
        "them",
        passed->size());
  }
  for (const std::string& spec : options.listen) {
    if (names_systemd(spec)) continue;
    auto listener = Listener::open(spec, options.socket_mode);
    if (!listener) return listener.error();
    listeners.push_back(std::move(listener.value()));
  }
  return listeners;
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

  SystemdNotifier systemd;
  UniqueFd signals;
  sigset_t old_mask{};
  struct sigaction old_pipe {};
  std::vector<std::unique_ptr<Listener>> listeners;
  /// --agent-listen: kept open while the service stops, so that it can say "drain".
  std::unique_ptr<Listener> agent;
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

  ServiceLoad load() const override {
    ServiceLoad load;
    for (const auto& worker : pool.describe_workers()) {
      ++load.workers;
      if (worker["state"] == "idle") ++load.free_workers;
    }
    load.queued = pool.queued();
    return load;
  }

  // ---- the agent check ---------------------------------------------------------------

  /// The line of --agent-listen, in HAProxy's agent-check words: "drain" once the service
  /// is stopping (no new connections; those open are served to the end), else "up P%",
  /// P the idle share of --workers (at least 1%: a weight of 0 would be a drain).
  std::string agent_line() const {
    if (draining) return "drain\n";
    const int idle = load().free_workers;
    const int percent = std::max(1, 100 * idle / std::max(1, options.workers));
    return "up " + std::to_string(percent) + "%\n";
  }

  /// Each agent connection gets its line and is closed; what the agent sent is not read.
  void answer_agents() {
    for (;;) {
      std::string error;
      UniqueFd fd = agent->accept(error);
      if (!fd) {
        if (!error.empty()) log("%s", error.c_str());
        return;
      }
      const std::string line = agent_line();
      (void)!::write(fd.get(), line.data(), line.size());
      ::shutdown(fd.get(), SHUT_WR);
    }
  }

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
    limits["max_connections"] = options.max_connections;
    limits["idle_timeout_s"] = options.idle_timeout_s;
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

  void notify_systemd(std::string_view state) {
    if (const auto error = systemd.notify(state)) log("%s", error->c_str());
  }

  void begin_shutdown(const char* why) {
    log("%s: finishing %zu requests in flight, then exiting", why, pool.in_flight());
    notify_systemd("STOPPING=1");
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
      if (streams.sockets() >= static_cast<std::size_t>(options.max_connections)) {
        refuse_connection(listener, std::move(fd));
        continue;
      }
      streams.open_socket(listener.describe(), std::move(fd));
    }
  }

  /// Past --max-connections: one `overloaded` reply, written at once (a fresh socket's
  /// buffer takes it whole), and the connection is closed; nothing of it is read.
  void refuse_connection(const Listener& listener, UniqueFd fd) {
    log("%s: %d connections are open (--max-connections); refusing a new one",
        listener.describe().c_str(), options.max_connections);
    const Reply reply = error_reply(
        nullptr, reply_error(ServiceError::overloaded,
                             "the service already has " + std::to_string(options.max_connections) +
                                 " connections open (the server's --max-connections); this "
                                 "one is closed. Retry later, or pipeline on fewer connections"));
    (void)!::write(fd.get(), reply.header.data(), reply.header.size());
    ::shutdown(fd.get(), SHUT_WR);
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
    std::optional<Clock::time_point> wake = pool.wake_time(draining);
    if (const auto idle = streams.idle_deadline(options.idle_timeout_s))
      wake = wake ? std::min(*wake, *idle) : *idle;
    if (!wake) return -1;
    if (*wake <= now) return 0;
    const double ms = std::ceil(ms_between(now, *wake));
    return static_cast<int>(std::min(ms, 60'000.0));
  }

  int run() {
    enum class Kind { signal_fd, listener, agent_port, conn_in, conn_out, worker };
    struct Target {
      Kind kind;
      std::uint64_t id;
    };
    std::vector<pollfd> fds;
    std::vector<Target> targets;

    spawn_workers(Clock::now());
    // Every listener is bound and every option checked: clients may connect now. (systemd
    // holds a connection that came before in the listener's backlog.)
    notify_systemd("READY=1");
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
      if (agent) add(agent->fd(), POLLIN, Kind::agent_port, 0);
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
          case Kind::agent_port:
            answer_agents();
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
      streams.close_idle(now, options.idle_timeout_s);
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
    agent.reset();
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

  auto listeners = open_listeners(options, state->log);
  if (!listeners) return listeners.error();
  // The agent port first: its line is printed before the listening lines, so that a client
  // that has read those knows both.
  if (!options.agent_listen.empty()) {
    auto agent = Listener::open(options.agent_listen, options.socket_mode);
    if (!agent) return agent.error();
    const std::string line = "shadepipe serve: agent check on " + (*agent)->describe() + "\n";
    (void)!::write(2, line.data(), line.size());
    state->agent = std::move(agent.value());
  }
  for (auto& listener : listeners.value()) {
    if (listener->reachable_from_network() && options.auth_token.empty() &&
        !options.allow_unauthenticated) {
      return make_error(ErrorCode::invalid_request,
                        listener->describe() +
                            " is reachable from other hosts, and anyone who reaches it could "
                            "render: give --auth-token-file FILE (each connection then "
                            "authenticates first), or --allow-unauthenticated to serve it "
                            "without a token");
    }
    // Always printed, --quiet or not: with port 0 it is how a client learns the port.
    const std::string line = "shadepipe serve: listening on " + listener->describe() + "\n";
    (void)!::write(2, line.data(), line.size());
    state->listeners.push_back(std::move(listener));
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
