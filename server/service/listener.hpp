// The socket transports of `shadepipe serve`: listening Unix and TCP sockets, and the file
// descriptor ownership every transport shares. Framing and dispatch live elsewhere; a
// listener only turns "unix:PATH" or "tcp:HOST:PORT" into a bound, non-blocking socket (or
// takes one that systemd bound and passed) and hands out accepted connections.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include <shadepipe/error.hpp>

namespace shadepipe::server {

/// Owns one file descriptor; closes it when destroyed. Move-only; -1 is "none".
class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) : fd_(fd) {}
  ~UniqueFd() { reset(); }
  UniqueFd(UniqueFd&& other) noexcept : fd_(other.release()) {}
  UniqueFd& operator=(UniqueFd&& other) noexcept {
    if (this != &other) reset(other.release());
    return *this;
  }
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;

  int get() const { return fd_; }
  explicit operator bool() const { return fd_ >= 0; }
  int release() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }
  void reset(int fd = -1);

 private:
  int fd_ = -1;
};

/// Sets O_NONBLOCK on `fd`; returns false when fcntl fails.
bool set_nonblocking(int fd);

/// A listening socket, non-blocking and close-on-exec.
class Listener {
 public:
  /// Binds and listens on `spec`:
  /// - "unix:PATH": a Unix stream socket at PATH. A stale socket file left at PATH by an
  ///   earlier run is replaced; any other existing file is an error. The file is removed
  ///   when the listener is destroyed.
  /// - "tcp:HOST:PORT": TCP on HOST (a name, an IPv4 address, or an IPv6 address in
  ///   brackets) and PORT; port 0 picks a free one (describe() tells which).
  /// A Unix socket file gets `unix_mode` (permission bits, e.g. 0660) before it listens.
  /// Fails with invalid_request for a malformed spec and io_error when the socket cannot be
  /// bound, naming the address and the system's reason.
  static Result<std::unique_ptr<Listener>> open(std::string_view spec, unsigned unix_mode = 0660);

  /// Takes `fd`, a listening stream socket (Unix or TCP) that someone else bound: systemd,
  /// which passed it under `name`. It is made non-blocking and close-on-exec; a Unix socket
  /// file is left in place at the end (its owner removes it). Fails with invalid_request
  /// when `fd` is not a listening stream socket of either kind; `fd` is closed then too.
  static Result<std::unique_ptr<Listener>> adopt(UniqueFd fd, const std::string& name);

  ~Listener();
  Listener(const Listener&) = delete;
  Listener& operator=(const Listener&) = delete;

  int fd() const { return fd_.get(); }
  /// The address actually bound: "unix:/run/x.sock", "tcp:127.0.0.1:40123".
  const std::string& describe() const { return description_; }
  /// Whether it is a TCP socket bound to an address that is not loopback (127.0.0.0/8,
  /// ::1, or 0.0.0.0 / :: which take every address): reachable from other hosts.
  bool reachable_from_network() const { return network_; }

  /// Accepts one pending connection as a non-blocking socket; an empty UniqueFd when none is
  /// waiting (or the accept failed: the error is in `error`).
  UniqueFd accept(std::string& error);

 private:
  Listener(UniqueFd fd, std::string description, std::string unix_path, bool tcp, bool network);
  UniqueFd fd_;
  std::string description_;
  std::string unix_path_;  ///< removed on destruction; empty for TCP and adopted sockets
  bool tcp_ = false;
  bool network_ = false;
};

}  // namespace shadepipe::server
