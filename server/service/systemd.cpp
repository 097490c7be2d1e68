#include "service/systemd.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstddef>
#include <cstdlib>
#include <cstring>

#include "service/listener.hpp"

namespace shadepipe::server {

namespace {

/// SD_LISTEN_FDS_START: the first descriptor systemd passes.
constexpr int kFirstPassedFd = 3;

std::optional<long> parse_number(std::string_view text) {
  long n = 0;
  const char* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data(), end, n);
  if (text.empty() || ec != std::errc() || p != end || n < 0) return std::nullopt;
  return n;
}

}  // namespace

Result<std::vector<PassedSocket>> passed_sockets(const char* listen_pid, const char* listen_fds,
                                                 const char* listen_fdnames, pid_t self) {
  std::vector<PassedSocket> sockets;
  if (listen_pid == nullptr || listen_fds == nullptr) return sockets;
  const auto pid = parse_number(listen_pid);
  if (!pid) {
    return make_error(ErrorCode::invalid_request,
                      "LISTEN_PID is \"" + std::string(listen_pid) + "\", not a process id");
  }
  if (*pid != self) return sockets;  // meant for another process
  const auto count = parse_number(listen_fds);
  if (!count || *count > 4096) {
    return make_error(ErrorCode::invalid_request,
                      "LISTEN_FDS is \"" + std::string(listen_fds) + "\", not a descriptor count");
  }
  std::vector<std::string> names;
  if (listen_fdnames != nullptr) {
    std::string_view rest = listen_fdnames;
    for (;;) {
      const auto colon = rest.find(':');
      names.emplace_back(rest.substr(0, colon));
      if (colon == std::string_view::npos) break;
      rest.remove_prefix(colon + 1);
    }
    if (static_cast<long>(names.size()) != *count) {
      return make_error(ErrorCode::invalid_request,
                        "LISTEN_FDNAMES names " + std::to_string(names.size()) +
                            " descriptors where LISTEN_FDS says " + std::to_string(*count));
    }
  }
  for (long i = 0; i < *count; ++i) {
    sockets.push_back(
        {kFirstPassedFd + static_cast<int>(i),
         names.empty() ? std::string("unknown") : names[static_cast<std::size_t>(i)]});
  }
  return sockets;
}

Result<std::vector<PassedSocket>> take_passed_sockets() {
  auto sockets = passed_sockets(std::getenv("LISTEN_PID"), std::getenv("LISTEN_FDS"),
                                std::getenv("LISTEN_FDNAMES"), ::getpid());
  for (const char* name : {"LISTEN_PID", "LISTEN_FDS", "LISTEN_FDNAMES"}) ::unsetenv(name);
  return sockets;
}

SystemdNotifier::SystemdNotifier() {
  if (const char* v = std::getenv("NOTIFY_SOCKET")) address_ = v;
}

std::optional<std::string> SystemdNotifier::notify(std::string_view state) const {
  if (address_.empty()) return std::nullopt;
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (address_.size() >= sizeof(addr.sun_path) ||
      (address_.front() != '/' && address_.front() != '@')) {
    return "NOTIFY_SOCKET \"" + address_ + "\" is not a socket path or an @abstract address";
  }
  std::memcpy(addr.sun_path, address_.data(), address_.size());
  socklen_t length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + address_.size());
  if (address_.front() == '@') {
    addr.sun_path[0] = '\0';  // abstract: the name is exactly the bytes after the '@'
  } else {
    ++length;  // a path counts its terminating NUL
  }
  UniqueFd fd(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0));
  if (!fd) return std::string("cannot notify systemd: ") + std::strerror(errno);
  const ssize_t sent = ::sendto(fd.get(), state.data(), state.size(), MSG_NOSIGNAL,
                                reinterpret_cast<const sockaddr*>(&addr), length);
  if (sent != static_cast<ssize_t>(state.size()))
    return "cannot notify systemd at " + address_ + ": " + std::strerror(errno);
  return std::nullopt;
}

}  // namespace shadepipe::server
