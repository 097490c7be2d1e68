// The log lines of `shadepipe serve` on stderr, and the names they give signals.
#pragma once

#include <string>

namespace shadepipe::server {

/// Writes "shadepipe serve: ..." lines on stderr, unless quiet (--quiet).
class ServeLog {
 public:
  explicit ServeLog(bool quiet = false) : quiet_(quiet) {}

  /// One line, printf-style (a line longer than 1 KiB is cut).
  __attribute__((format(printf, 2, 3))) void operator()(const char* format, ...) const;

 private:
  bool quiet_;
};

/// "SIGTERM", or "signal 64" for one without an abbreviation.
std::string signal_name(int sig);

}  // namespace shadepipe::server
