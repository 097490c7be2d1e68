#include "service/mesa_disk_cache.hpp"

#include <fcntl.h>
#include <pwd.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

namespace shadepipe::server {

namespace {

/// Mesa's index: a uint64 of the cache size, then CACHE_INDEX_MAX_KEYS (1 << 16) keys of
/// CACHE_KEY_SIZE (20) bytes (src/util/disk_cache_os.c), all zero when new.
constexpr off_t kIndexBytes = 8 + (off_t{1} << 16) * 20;

bool env_true(const char* name) {
  const char* v = std::getenv(name);
  if (v == nullptr) return false;
  const std::string_view s(v);
  return s == "1" || s == "true" || s == "yes" || s == "y" || s == "TRUE" || s == "True";
}

/// mkdir -p; false when a component cannot be made a directory.
bool make_directories(const std::string& path) {
  for (std::size_t i = 1; i <= path.size(); ++i) {
    if (i != path.size() && path[i] != '/') continue;
    const std::string part = path.substr(0, i);
    if (::mkdir(part.c_str(), 0755) != 0 && errno != EEXIST) return false;
  }
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

std::string mesa_cache_dir() {
  for (const char* name : {"MESA_SHADER_CACHE_DIR", "MESA_GLSL_CACHE_DIR"}) {
    if (const char* v = std::getenv(name); v != nullptr && *v != '\0')
      return std::string(v) + "/mesa_shader_cache";
  }
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg != nullptr && *xdg != '\0')
    return std::string(xdg) + "/mesa_shader_cache";
  std::vector<char> buf(16384);
  passwd pw{};
  passwd* found = nullptr;
  if (::getpwuid_r(::getuid(), &pw, buf.data(), buf.size(), &found) != 0 || found == nullptr ||
      pw.pw_dir == nullptr)
    return {};
  return std::string(pw.pw_dir) + "/.cache/mesa_shader_cache";
}

}  // namespace

std::string mesa_disk_cache_dir() {
  if (env_true("MESA_SHADER_CACHE_DISABLE") || env_true("MESA_GLSL_CACHE_DISABLE")) return {};
  return mesa_cache_dir();
}

void make_mesa_disk_cache_safe() {
  if (env_true("MESA_SHADER_CACHE_DISABLE") || env_true("MESA_GLSL_CACHE_DISABLE")) return;
  const std::string dir = mesa_cache_dir();
  if (dir.empty() || !make_directories(dir)) return;  // Mesa fails the same way, safely
  const std::string index = dir + "/index";
  const int fd = ::open(index.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return;  // Mesa cannot open it either and runs without its disk cache
  struct stat st {};
  bool safe = ::fstat(fd, &st) == 0 && st.st_size != 0 && st.st_size != kIndexBytes;
  if (!safe) safe = ::posix_fallocate(fd, 0, kIndexBytes) == 0;  // another layout: not ours
  ::close(fd);
  if (!safe) ::setenv("MESA_SHADER_CACHE_DISABLE", "true", 1);
}

}  // namespace shadepipe::server
