#include "program/program_cache.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <libdeflate.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <utility>

namespace shadepipe::detail {

namespace {

namespace fs = std::filesystem;

constexpr char kMagic[8] = {'s', 'h', 'p', 'i', 'p', 'e', 'P', 'B'};
/// magic, version, binary format, binary length (u64), notes length, CRC, key.
constexpr std::size_t kHeaderSize = 8 + 4 + 4 + 8 + 4 + 4 + 32;
constexpr std::string_view kBinarySuffix = ".bin";
constexpr std::string_view kTempPrefix = ".tmp-";

void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_u64(std::uint8_t* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t{p[i]} << (8 * i);
  return v;
}
std::uint64_t get_u64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= std::uint64_t{p[i]} << (8 * i);
  return v;
}

/// A file descriptor that closes itself.
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  /// Closes now and reports whether close succeeded (a full disk may show only here).
  bool close() { return ::close(std::exchange(fd_, -1)) == 0; }

 private:
  int fd_;
};

bool read_exactly(int fd, std::uint8_t* p, std::size_t n) {
  while (n > 0) {
    const ssize_t got = ::read(fd, p, n);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) return false;
    p += got;
    n -= static_cast<std::size_t>(got);
  }
  return true;
}

bool write_exactly(int fd, const std::uint8_t* p, std::size_t n) {
  while (n > 0) {
    const ssize_t put = ::write(fd, p, n);
    if (put < 0 && errno == EINTR) continue;
    if (put <= 0) return false;
    p += put;
    n -= static_cast<std::size_t>(put);
  }
  return true;
}

std::string gl_string(const gl::Api& gl, GLenum name) {
  const GLubyte* s = gl.GetString(name);
  return s != nullptr ? reinterpret_cast<const char*>(s) : "";
}

}  // namespace

ProgramBinaryCache::ProgramBinaryCache(const gl::Api& gl, std::string dir, std::uint64_t max_bytes)
    : dir_(std::move(dir)), max_bytes_(max_bytes) {
  if (dir_.empty() || gl.GetProgramBinary == nullptr || gl.ProgramBinary == nullptr) return;
  GLint count = 0;
  gl.GetIntegerv(GL_NUM_PROGRAM_BINARY_FORMATS, &count);
  (void)gl::drain_errors(gl);  // a GL 3.3 context without the extension: GL_INVALID_ENUM
  if (count <= 0) {
    setup_warning_ =
        "the shader cache stores nothing: this context offers no program binary format (Mesa "
        "offers none while its own disk cache is disabled, e.g. by "
        "MESA_SHADER_CACHE_DISABLE=true); shaders are compiled as usual";
    return;
  }
  formats_.assign(static_cast<std::size_t>(count), 0);
  gl.GetIntegerv(GL_PROGRAM_BINARY_FORMATS, formats_.data());
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) {
    setup_warning_ = "the shader cache is off: cannot create its directory " + dir_ + " (" +
                     ec.message() + "); shaders are compiled as usual";
    return;
  }
  driver_ = gl_string(gl, GL_VENDOR);
  driver_ += '\n';
  driver_ += gl_string(gl, GL_RENDERER);
  driver_ += '\n';
  driver_ += gl_string(gl, GL_VERSION);
  gl_ = &gl;
}

Sha256Digest ProgramBinaryCache::key(std::span<const std::string_view> parts) const {
  Sha256 h;
  h.field("shadepipe program binary " + std::to_string(kFormatVersion));
  h.field(driver_);
  for (std::string_view part : parts) h.field(part);
  return h.finish();
}

std::string ProgramBinaryCache::path_of(const Sha256Digest& key) const {
  return dir_ + "/" + to_hex(key) + std::string(kBinarySuffix);
}

void ProgramBinaryCache::prepare_for_link(GLuint program) const {
  if (enabled() && gl_->ProgramParameteri != nullptr)
    gl_->ProgramParameteri(program, GL_PROGRAM_BINARY_RETRIEVABLE_HINT, GL_TRUE);
}

std::optional<ProgramBinaryCache::Loaded> ProgramBinaryCache::load(const Sha256Digest& key,
                                                                   std::string& earlier_errors) {
  if (!enabled()) return std::nullopt;
  const std::string path = path_of(key);
  Fd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) return std::nullopt;
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0 || !S_ISREG(st.st_mode)) return std::nullopt;
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (size < kHeaderSize || size > max_bytes_) return std::nullopt;
  std::vector<std::uint8_t> file(static_cast<std::size_t>(size));
  if (!read_exactly(fd.get(), file.data(), file.size())) return std::nullopt;

  const std::uint8_t* h = file.data();
  if (std::memcmp(h, kMagic, sizeof kMagic) != 0 || get_u32(h + 8) != kFormatVersion)
    return std::nullopt;
  const auto format = static_cast<GLenum>(get_u32(h + 12));
  const std::uint64_t binary_length = get_u64(h + 16);
  const std::uint64_t notes_length = get_u32(h + 24);
  const std::uint32_t crc = get_u32(h + 28);
  if (binary_length == 0 || binary_length > size || notes_length > size ||
      kHeaderSize + notes_length + binary_length != size)
    return std::nullopt;  // truncated, or lengths from another file
  if (std::memcmp(h + 32, key.data(), key.size()) != 0) return std::nullopt;      // foreign
  if (libdeflate_crc32(0, h + 32, file.size() - 32) != crc) return std::nullopt;  // corrupt
  if (std::find(formats_.begin(), formats_.end(), static_cast<GLint>(format)) == formats_.end())
    return std::nullopt;  // written by a driver offering other formats

  if (std::string e = gl::drain_errors(*gl_); !e.empty())
    earlier_errors += (earlier_errors.empty() ? "" : ", ") + e;
  Loaded out;
  out.program = gl::Program::create(*gl_);
  const std::uint8_t* binary = file.data() + kHeaderSize + notes_length;
  gl_->ProgramBinary(out.program.get(), format, binary, static_cast<GLsizei>(binary_length));
  GLint linked = GL_FALSE;
  gl_->GetProgramiv(out.program.get(), GL_LINK_STATUS, &linked);
  const std::string raised = gl::drain_errors(*gl_);
  if (linked != GL_TRUE || !raised.empty()) return std::nullopt;  // the driver said no
  out.notes.assign(reinterpret_cast<const char*>(file.data() + kHeaderSize),
                   static_cast<std::size_t>(notes_length));
  (void)::futimens(fd.get(), nullptr);  // recently used: last to be trimmed
  return out;
}

std::string ProgramBinaryCache::store(const Sha256Digest& key, GLuint program,
                                      std::string_view notes) {
  if (!enabled() || !writable_) return {};
  GLint length = 0;
  gl_->GetProgramiv(program, GL_PROGRAM_BINARY_LENGTH, &length);
  if (length <= 0 || notes.size() > UINT32_MAX ||
      kHeaderSize + notes.size() + static_cast<std::uint64_t>(length) > max_bytes_ / 2) {
    (void)gl::drain_errors(*gl_);
    return {};  // nothing to store, or too big to be worth a place in the cache
  }
  std::vector<std::uint8_t> file(kHeaderSize + notes.size() + static_cast<std::size_t>(length));
  GLsizei written = 0;
  GLenum format = 0;
  gl_->GetProgramBinary(program, length, &written, &format,
                        file.data() + kHeaderSize + notes.size());
  if (!gl::drain_errors(*gl_).empty() || written <= 0) return {};
  file.resize(kHeaderSize + notes.size() + static_cast<std::size_t>(written));
  std::memcpy(file.data(), kMagic, sizeof kMagic);
  put_u32(file.data() + 8, kFormatVersion);
  put_u32(file.data() + 12, static_cast<std::uint32_t>(format));
  put_u64(file.data() + 16, static_cast<std::uint64_t>(written));
  put_u32(file.data() + 24, static_cast<std::uint32_t>(notes.size()));
  std::memcpy(file.data() + 32, key.data(), key.size());
  if (!notes.empty()) std::memcpy(file.data() + kHeaderSize, notes.data(), notes.size());
  put_u32(file.data() + 28, libdeflate_crc32(0, file.data() + 32, file.size() - 32));

  // A name no other writer uses: this process, this cache object, a counter.
  const std::string temp = dir_ + "/" + std::string(kTempPrefix) + to_hex(key).substr(0, 16) + "-" +
                           std::to_string(::getpid()) + "-" +
                           std::to_string(reinterpret_cast<std::uintptr_t>(this)) + "-" +
                           std::to_string(temp_counter_++);
  const std::string final_path = path_of(key);
  int error = 0;
  {
    Fd fd(::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644));
    if (fd.get() < 0) {
      error = errno;
    } else {
      if (!write_exactly(fd.get(), file.data(), file.size())) error = errno != 0 ? errno : EIO;
      if (!fd.close() && error == 0) error = errno;
      if (error == 0 && ::rename(temp.c_str(), final_path.c_str()) != 0) error = errno;
      if (error != 0) ::unlink(temp.c_str());
    }
  }
  if (error != 0) {
    writable_ = false;
    return "the shader cache cannot store program binaries in " + dir_ + " (" +
           std::strerror(error) +
           "); this process compiles its shaders without it (renders are unaffected)";
  }
  trim();
  return {};
}

void ProgramBinaryCache::trim() {
  struct Entry {
    fs::file_time_type time;
    std::uint64_t size;
    fs::path path;
  };
  std::vector<Entry> entries;
  std::uint64_t total = 0;
  std::error_code ec;
  const auto now = fs::file_time_type::clock::now();
  for (fs::directory_iterator it(dir_, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path& p = it->path();
    const std::string name = p.filename().string();
    std::error_code e2;
    const fs::file_time_type time = it->last_write_time(e2);
    if (e2) continue;
    if (name.starts_with(kTempPrefix)) {
      // Left by a writer that died between open and rename; a live one takes milliseconds.
      if (now - time > std::chrono::minutes(10)) fs::remove(p, e2);
      continue;
    }
    if (!name.ends_with(kBinarySuffix) || !it->is_regular_file(e2)) continue;
    const std::uint64_t size = it->file_size(e2);
    if (e2) continue;
    total += size;
    entries.push_back({time, size, p});
  }
  if (total <= max_bytes_) return;
  std::sort(entries.begin(), entries.end(),
            [](const Entry& a, const Entry& b) { return a.time < b.time; });
  const std::uint64_t goal = max_bytes_ / 4 * 3;
  for (const Entry& e : entries) {
    if (total <= goal) break;
    std::error_code e2;
    if (fs::remove(e.path, e2) || !e2) total -= std::min(total, e.size);
  }
}

}  // namespace shadepipe::detail
