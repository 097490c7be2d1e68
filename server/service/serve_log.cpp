#include "service/serve_log.hpp"

#include <unistd.h>

#include <cstdarg>
#include <cstdio>
#include <cstring>

namespace shadepipe::server {

void ServeLog::operator()(const char* format, ...) const {
  if (quiet_) return;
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

std::string signal_name(int sig) {
  const char* abbrev = ::sigabbrev_np(sig);
  return abbrev ? std::string("SIG") + abbrev : "signal " + std::to_string(sig);
}

}  // namespace shadepipe::server
