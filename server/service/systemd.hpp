// systemd's two conventions for a service, read and written without libsystemd:
//
// - socket activation (sd_listen_fds(3)): systemd binds the sockets of a .socket unit
//   itself and starts the service with them open as descriptors 3, 4, ...; LISTEN_FDS says
//   how many, LISTEN_PID which process they are meant for (a child that inherited the
//   environment must not take them), LISTEN_FDNAMES their FileDescriptorName= names,
//   colon-separated;
// - readiness (sd_notify(3)): "READY=1" and "STOPPING=1" sent as one datagram each to the
//   Unix socket NOTIFY_SOCKET names (a path, or an abstract address written with a leading
//   '@').
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <sys/types.h>

#include <shadepipe/error.hpp>

namespace shadepipe::server {

/// One descriptor systemd passed: its number and its FileDescriptorName= (systemd's
/// default, "unknown", where the unit names none).
struct PassedSocket {
  int fd = -1;
  std::string name;
};

/// The descriptors the environment says were passed to process `self`: none when
/// LISTEN_PID is unset or another process's; fails with invalid_request when LISTEN_FDS or
/// LISTEN_PID is malformed or LISTEN_FDNAMES has the wrong number of names. The values are
/// those of the variables (null: unset).
Result<std::vector<PassedSocket>> passed_sockets(const char* listen_pid, const char* listen_fds,
                                                 const char* listen_fdnames, pid_t self);

/// passed_sockets() of this process's environment; the variables are then removed from it,
/// as sd_listen_fds(1) does, so that no child takes the descriptors for its own.
Result<std::vector<PassedSocket>> take_passed_sockets();

/// Sends systemd's notifications to NOTIFY_SOCKET; does nothing where it is unset.
class SystemdNotifier {
 public:
  /// Reads NOTIFY_SOCKET from the environment.
  SystemdNotifier();
  /// Notifies the socket at `address` ("/run/systemd/notify", "@abstract"); empty: none.
  explicit SystemdNotifier(std::string address) : address_(std::move(address)) {}

  bool enabled() const { return !address_.empty(); }
  /// Sends `state` ("READY=1", "STOPPING=1") as one datagram. Returns an error message
  /// when it could not be sent; nullopt when it was (or notifying is off).
  std::optional<std::string> notify(std::string_view state) const;

 private:
  std::string address_;
};

}  // namespace shadepipe::server
