// AssetRoot: see asset_root.hpp for the rules and why there are two ways to open a file.
#include "gltf/asset_root.hpp"

#include <fcntl.h>
#include <linux/openat2.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>

namespace shadepipe {
namespace {

Error denied(std::string message, std::string path) {
  return make_error(ErrorCode::asset_denied, std::move(message), std::move(path));
}

std::string quoted(std::string_view s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '\0') {
      out += "\\0";
    } else if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

/// True when `s` starts with an RFC 3986 scheme followed by ':' ("file:", "http:").
bool has_scheme(std::string_view s) {
  const std::size_t colon = s.find(':');
  if (colon == std::string_view::npos || colon == 0) return false;
  const auto alpha = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); };
  if (!alpha(s[0])) return false;
  for (std::size_t i = 1; i < colon; ++i) {
    const char c = s[i];
    if (!alpha(c) && !(c >= '0' && c <= '9') && c != '+' && c != '-' && c != '.') return false;
  }
  return true;
}

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const { return fd_; }
  int release() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }

 private:
  int fd_;
};

FileStamp stamp_of(const struct stat& st, std::string_view relative) {
  FileStamp s;
  s.path = std::string(relative);
  s.device = static_cast<std::uint64_t>(st.st_dev);
  s.inode = static_cast<std::uint64_t>(st.st_ino);
  s.size = static_cast<std::uint64_t>(st.st_size);
  s.mtime_ns = static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1'000'000'000 + st.st_mtim.tv_nsec;
  return s;
}

Status check_regular(const struct stat& st, std::string_view relative) {
  if (S_ISDIR(st.st_mode))
    return denied(quoted(relative) + " is a directory beneath the asset root, not a file", "");
  if (!S_ISREG(st.st_mode))
    return denied(
        quoted(relative) + " is not a regular file (devices, FIFOs and sockets are refused)", "");
  return Ok{};
}

}  // namespace

Status check_relative_reference(std::string_view reference, const std::string& path) {
  if (reference.empty()) return denied("an empty file reference names no file", path);
  if (reference.find('\0') != std::string_view::npos)
    return denied("the file reference " + quoted(reference) + " contains a NUL byte", path);
  if (reference.front() == '/')
    return denied("the file reference " + quoted(reference) +
                      " is an absolute path; only paths relative to the asset root are allowed",
                  path);
  if (has_scheme(reference))
    return denied("the file reference " + quoted(reference) +
                      " has a URI scheme; only relative paths beneath the asset root (and data: "
                      "URIs for buffers) are allowed",
                  path);
  if (reference.back() == '/')
    return denied("the file reference " + quoted(reference) + " names a directory", path);
  bool any_name = false;
  std::size_t start = 0;
  while (start <= reference.size()) {
    std::size_t end = reference.find('/', start);
    if (end == std::string_view::npos) end = reference.size();
    const std::string_view part = reference.substr(start, end - start);
    if (part == "..")
      return denied("the file reference " + quoted(reference) +
                        " contains \"..\"; references may not climb out of their directory",
                    path);
    if (!part.empty() && part != ".") any_name = true;
    start = end + 1;
  }
  if (!any_name)
    return denied("the file reference " + quoted(reference) + " names a directory", path);
  return Ok{};
}

std::string join_relative(std::string_view dir, std::string_view name) {
  if (dir.empty()) return std::string(name);
  std::string out(dir);
  if (out.back() != '/') out += '/';
  out += name;
  return out;
}

std::string parent_of(std::string_view relative) {
  const std::size_t slash = relative.rfind('/');
  return slash == std::string_view::npos ? std::string() : std::string(relative.substr(0, slash));
}

Result<AssetRoot> AssetRoot::open(const std::string& dir, bool use_openat2) {
  if (dir.empty())
    return make_error(ErrorCode::asset_denied,
                      "no asset root is configured, so file references are refused (start the "
                      "server with --asset-root DIR)");
  Fd fd(::open(dir.c_str(), O_PATH | O_DIRECTORY | O_CLOEXEC));
  if (fd.get() < 0)
    return make_error(ErrorCode::io_error,
                      "cannot open the asset root " + quoted(dir) + ": " + std::strerror(errno));
  char* real = ::realpath(dir.c_str(), nullptr);
  if (real == nullptr)
    return make_error(ErrorCode::io_error,
                      "cannot resolve the asset root " + quoted(dir) + ": " + std::strerror(errno));
  std::string real_path(real);
  std::free(real);
  return AssetRoot(fd.release(), std::move(real_path), use_openat2);
}

AssetRoot::AssetRoot(AssetRoot&& other) noexcept
    : fd_(other.fd_), real_(std::move(other.real_)), use_openat2_(other.use_openat2_) {
  other.fd_ = -1;
}

AssetRoot& AssetRoot::operator=(AssetRoot&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    real_ = std::move(other.real_);
    use_openat2_ = other.use_openat2_;
    other.fd_ = -1;
  }
  return *this;
}

AssetRoot::~AssetRoot() {
  if (fd_ >= 0) ::close(fd_);
}

Result<int> AssetRoot::open_file(std::string_view relative) const {
  if (auto s = check_relative_reference(relative); !s) return s.error();
  const std::string rel(relative);
  // O_NONBLOCK: opening a FIFO must not hang the worker (it is refused after fstat).
  constexpr int kFlags = O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK;
  const auto failure = [&](int err) -> Error {
    if (err == EXDEV || err == ELOOP)
      return denied(
          quoted(relative) + " leads outside the asset root (through a symlink or mount point)",
          "");
    if (err == ENOENT || err == ENOTDIR)
      return make_error(ErrorCode::io_error,
                        "no file " + quoted(relative) + " beneath the asset root");
    return make_error(ErrorCode::io_error, "cannot open " + quoted(relative) +
                                               " beneath the asset root: " + std::strerror(err));
  };
  if (use_openat2_) {
    open_how how{};
    how.flags = static_cast<std::uint64_t>(kFlags);
    how.resolve = RESOLVE_BENEATH | RESOLVE_NO_MAGICLINKS;
    const long fd = ::syscall(SYS_openat2, fd_, rel.c_str(), &how, sizeof how);
    if (fd >= 0) return static_cast<int>(fd);
    const int err = errno;
    if (err != ENOSYS && err != EPERM && err != EINVAL && err != E2BIG) return failure(err);
  }
  // Fallback: resolve, check it stays beneath the root, open the result without following.
  const std::string full = join_relative(real_, rel);
  char* resolved = ::realpath(full.c_str(), nullptr);
  if (resolved == nullptr) return failure(errno);
  const std::string real(resolved);
  std::free(resolved);
  if (real.size() <= real_.size() || real.compare(0, real_.size(), real_) != 0 ||
      (real_ != "/" && real[real_.size()] != '/'))
    return denied(quoted(relative) + " leads outside the asset root (through a symlink)", "");
  const int fd = ::open(real.c_str(), kFlags | O_NOFOLLOW);
  if (fd < 0) return failure(errno);
  return fd;
}

Result<std::vector<std::uint8_t>> AssetRoot::read(std::string_view relative, std::size_t max_bytes,
                                                  FileStamp* stamp) const {
  auto opened = open_file(relative);
  if (!opened) return opened.error();
  const Fd fd(opened.value());
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0)
    return make_error(ErrorCode::io_error,
                      "cannot stat " + quoted(relative) + ": " + std::strerror(errno));
  if (auto s = check_regular(st, relative); !s) return s.error();
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (size > max_bytes)
    return make_error(ErrorCode::limit_exceeded, quoted(relative) + " has " + std::to_string(size) +
                                                     " bytes, over the limit of " +
                                                     std::to_string(max_bytes));
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::read(fd.get(), bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0)
      return make_error(ErrorCode::io_error,
                        "cannot read " + quoted(relative) + ": " + std::strerror(errno));
    if (n == 0) break;  // the file shrank while being read: take what is there
    done += static_cast<std::size_t>(n);
  }
  bytes.resize(done);
  if (stamp != nullptr) *stamp = stamp_of(st, relative);
  return bytes;
}

Result<FileStamp> AssetRoot::stamp(std::string_view relative) const {
  auto opened = open_file(relative);
  if (!opened) return opened.error();
  const Fd fd(opened.value());
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0)
    return make_error(ErrorCode::io_error,
                      "cannot stat " + quoted(relative) + ": " + std::strerror(errno));
  if (auto s = check_regular(st, relative); !s) return s.error();
  return stamp_of(st, relative);
}

}  // namespace shadepipe
