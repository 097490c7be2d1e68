#include "service/listener.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstring>
#include <optional>

namespace shadepipe::server {

void UniqueFd::reset(int fd) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
}

bool set_nonblocking(int fd) {
  const int flags = ::fcntl(fd, F_GETFL);
  return flags >= 0 && ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) == 0;
}

namespace {

std::string errno_text() {
  return std::strerror(errno);
}

Error bind_error(std::string_view spec, const std::string& what) {
  return make_error(ErrorCode::io_error, "cannot listen on " + std::string(spec) + ": " + what);
}

Result<std::unique_ptr<Listener>> fail_spec(std::string_view spec) {
  return make_error(ErrorCode::invalid_request,
                    "--listen wants unix:PATH or tcp:HOST:PORT, got \"" + std::string(spec) + "\"");
}

/// Whether a bound TCP address is reachable from other hosts: anything but loopback.
bool network_address(const sockaddr_storage& bound) {
  if (bound.ss_family == AF_INET) {
    const auto& in = reinterpret_cast<const sockaddr_in&>(bound);
    return (ntohl(in.sin_addr.s_addr) >> 24) != 127;
  }
  const auto& in6 = reinterpret_cast<const sockaddr_in6&>(bound);
  if (IN6_IS_ADDR_LOOPBACK(&in6.sin6_addr)) return false;
  return !(IN6_IS_ADDR_V4MAPPED(&in6.sin6_addr) && in6.sin6_addr.s6_addr[12] == 127);
}

/// What a bound socket is, as describe() and reachable_from_network() say it.
struct BoundAddress {
  std::string description;
  bool tcp = false;
  bool network = false;
  std::string unix_path;
};

/// The address `fd` is bound to, when it is a Unix or an IP socket.
std::optional<BoundAddress> bound_address(int fd) {
  sockaddr_storage bound{};
  socklen_t len = sizeof(bound);
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &len) != 0) return std::nullopt;
  if (bound.ss_family == AF_UNIX) {
    const auto& un = reinterpret_cast<const sockaddr_un&>(bound);
    const std::size_t max = len > offsetof(sockaddr_un, sun_path)
                                ? static_cast<std::size_t>(len) - offsetof(sockaddr_un, sun_path)
                                : 0;
    std::string path(un.sun_path, ::strnlen(un.sun_path, max));
    if (max > 0 && un.sun_path[0] == '\0') path = "@" + std::string(un.sun_path + 1, max - 1);
    return BoundAddress{"unix:" + path, false, false, path};
  }
  if (bound.ss_family != AF_INET && bound.ss_family != AF_INET6) return std::nullopt;
  char name[NI_MAXHOST] = {}, serv[NI_MAXSERV] = {};
  ::getnameinfo(reinterpret_cast<const sockaddr*>(&bound), len, name, sizeof(name), serv,
                sizeof(serv), NI_NUMERICHOST | NI_NUMERICSERV);
  const bool v6 = bound.ss_family == AF_INET6;
  return BoundAddress{std::string("tcp:") + (v6 ? "[" : "") + name + (v6 ? "]" : "") + ":" + serv,
                      true,
                      network_address(bound),
                      {}};
}

}  // namespace

Listener::Listener(UniqueFd fd, std::string description, std::string unix_path, bool tcp,
                   bool network)
    : fd_(std::move(fd)),
      description_(std::move(description)),
      unix_path_(std::move(unix_path)),
      tcp_(tcp),
      network_(network) {}

Listener::~Listener() {
  if (!unix_path_.empty()) ::unlink(unix_path_.c_str());
}

Result<std::unique_ptr<Listener>> Listener::open(std::string_view spec, unsigned unix_mode) {
  if (spec.starts_with("unix:")) {
    const std::string path(spec.substr(5));
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    if (path.empty() || path.size() >= sizeof(addr.sun_path)) {
      return bind_error(spec, "the socket path must have 1 to " +
                                  std::to_string(sizeof(addr.sun_path) - 1) + " bytes");
    }
    std::memcpy(addr.sun_path, path.data(), path.size());
    UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
    if (!fd) return bind_error(spec, errno_text());
    struct stat st {};
    if (::lstat(path.c_str(), &st) == 0) {
      if (!S_ISSOCK(st.st_mode))
        return bind_error(spec, "the path exists and is not a socket; refusing to replace it");
      // A socket nobody accepts on is left over from an earlier run: replace it. One that
      // answers belongs to a live server, which we must not steal from.
      UniqueFd probe(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
      if (probe &&
          ::connect(probe.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) == 0) {
        return bind_error(spec, "another server is listening there");
      }
      ::unlink(path.c_str());
    }
    // The file is made with its mode (the umask around bind: the supervisor has one thread),
    // not given it after by path, which another user could swap for a link meanwhile.
    const mode_t before = ::umask(static_cast<mode_t>(~unix_mode & 0777));
    const int bound = ::bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr));
    const std::string bind_failure = bound != 0 ? errno_text() : std::string();
    ::umask(before);
    if (bound != 0) return bind_error(spec, bind_failure);
    if (::listen(fd.get(), SOMAXCONN) != 0) {
      const std::string why = errno_text();
      ::unlink(path.c_str());
      return bind_error(spec, why);
    }
    return std::unique_ptr<Listener>(
        new Listener(std::move(fd), "unix:" + path, path, false, false));
  }

  if (spec.starts_with("tcp:")) {
    const std::string_view rest = spec.substr(4);
    const auto colon = rest.rfind(':');
    if (colon == std::string_view::npos || colon + 1 == rest.size()) return fail_spec(spec);
    std::string host(rest.substr(0, colon));
    const std::string port(rest.substr(colon + 1));
    if (host.size() >= 2 && host.front() == '[' && host.back() == ']')
      host = host.substr(1, host.size() - 2);
    if (host.empty()) return fail_spec(spec);
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
    addrinfo* found = nullptr;
    if (const int rc = ::getaddrinfo(host.c_str(), port.c_str(), &hints, &found); rc != 0)
      return bind_error(spec, ::gai_strerror(rc));
    std::string last_error = "no address";
    UniqueFd fd;
    for (addrinfo* ai = found; ai; ai = ai->ai_next) {
      UniqueFd s(
          ::socket(ai->ai_family, ai->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, ai->ai_protocol));
      if (!s) {
        last_error = errno_text();
        continue;
      }
      const int one = 1;
      ::setsockopt(s.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
      if (::bind(s.get(), ai->ai_addr, ai->ai_addrlen) != 0 || ::listen(s.get(), SOMAXCONN) != 0) {
        last_error = errno_text();
        continue;
      }
      fd = std::move(s);
      break;
    }
    ::freeaddrinfo(found);
    if (!fd) return bind_error(spec, last_error);
    auto bound = bound_address(fd.get());
    if (!bound) return bind_error(spec, errno_text());
    return std::unique_ptr<Listener>(
        new Listener(std::move(fd), std::move(bound->description), {}, true, bound->network));
  }
  return fail_spec(spec);
}

Result<std::unique_ptr<Listener>> Listener::adopt(UniqueFd fd, const std::string& name) {
  const std::string what =
      "the descriptor " + std::to_string(fd.get()) + " systemd passed as \"" + name + "\"";
  int type = 0, listening = 0;
  socklen_t size = sizeof(int);
  if (::getsockopt(fd.get(), SOL_SOCKET, SO_TYPE, &type, &size) != 0)
    return make_error(ErrorCode::invalid_request, what + " is not a socket: " + errno_text());
  size = sizeof(int);
  if (type != SOCK_STREAM ||
      ::getsockopt(fd.get(), SOL_SOCKET, SO_ACCEPTCONN, &listening, &size) != 0 || !listening) {
    return make_error(
        ErrorCode::invalid_request,
        what + " is not a listening stream socket (ListenStream= in the .socket unit)");
  }
  auto bound = bound_address(fd.get());
  if (!bound)
    return make_error(ErrorCode::invalid_request, what + " is neither a Unix nor a TCP socket");
  const int flags = ::fcntl(fd.get(), F_GETFD);
  if (!set_nonblocking(fd.get()) || flags < 0 ||
      ::fcntl(fd.get(), F_SETFD, flags | FD_CLOEXEC) != 0) {
    return make_error(ErrorCode::io_error, what + ": fcntl: " + errno_text());
  }
  return std::unique_ptr<Listener>(
      new Listener(std::move(fd), std::move(bound->description), {}, bound->tcp, bound->network));
}

UniqueFd Listener::accept(std::string& error) {
  for (;;) {
    const int fd = ::accept4(fd_.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd >= 0) {
      if (tcp_) {
        // Replies are written whole; small ones should not wait for Nagle's timer.
        const int one = 1;
        ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
      }
      return UniqueFd(fd);
    }
    if (errno == EINTR) continue;
    // The peer may have gone between poll and accept; that is no error of ours.
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != ECONNABORTED)
      error = "accept on " + description_ + ": " + errno_text();
    return UniqueFd();
  }
}

}  // namespace shadepipe::server
