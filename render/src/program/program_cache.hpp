// The program binary cache: linked GL programs kept on disk (glGetProgramBinary /
// glProgramBinary, GL 4.1 or ARB_get_program_binary), so that a second cold start of a
// process skips GLSL compilation and linking (RendererOptions::shader_cache_dir).
//
// Files: DIR/<sha256 hex>.bin, named by the SHA-256 of the cache format version, the
// driver's GL_VENDOR, GL_RENDERER and GL_VERSION, and the program's final sources (what the
// driver compiled, #define preamble included). Each file holds a header (magic, format
// version, binary format, lengths, a CRC-32 over the rest, the key again), free-form notes
// (the compile warnings a cache hit must still report) and the driver's binary.
//
// Robustness, by design rather than by luck:
// - writers write a private temporary file and rename() it over the final name, so a
//   reader (another worker, another process) sees a whole old file or a whole new one,
//   never a torn one;
// - a file that is truncated, corrupt (CRC), of another format version, of another key, in
//   a binary format the context does not offer, or that the driver rejects (link status
//   false after glProgramBinary) is a miss: the caller compiles and the store replaces it;
// - nothing here fails a render: a directory that cannot be created or written turns the
//   stores off, with one warning per cache;
// - the directory is bounded: when a store takes it past max_bytes, the oldest files (by
//   modification time, which a hit refreshes) go until it holds 3/4 of max_bytes.
// A context without binary formats (GL_NUM_PROGRAM_BINARY_FORMATS = 0; Mesa reports 0 when
// its own disk cache is disabled) makes the whole cache a no-op, with one warning.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "gl/gl_api.hpp"
#include "gl/handles.hpp"
#include "program/sha256.hpp"

namespace shadepipe::detail {

class ProgramBinaryCache {
 public:
  /// Bumped whenever the file layout or the key's recipe changes.
  static constexpr std::uint32_t kFormatVersion = 1;

  /// A disabled cache: every call is a no-op.
  ProgramBinaryCache() = default;
  /// A cache in `dir` (created when missing) on the current context of `gl`. Disabled when
  /// dir is empty or the context has no program binary format.
  ProgramBinaryCache(const gl::Api& gl, std::string dir, std::uint64_t max_bytes);

  bool enabled() const { return gl_ != nullptr; }
  const std::string& dir() const { return dir_; }

  /// The key of a program: the format version, the driver strings, then each part as a
  /// length-prefixed field.
  Sha256Digest key(std::span<const std::string_view> parts) const;

  struct Loaded {
    gl::Program program;  ///< linked
    std::string notes;    ///< as stored
  };
  /// The program cached under `key`, linked from its binary, or nullopt on any miss (see the
  /// file comment). GL errors that were pending before the call are appended to
  /// `earlier_errors` (the caller decides what they mean); errors the driver raises for a
  /// rejected binary are consumed here.
  std::optional<Loaded> load(const Sha256Digest& key, std::string& earlier_errors);

  /// Sets GL_PROGRAM_BINARY_RETRIEVABLE_HINT on a program about to be linked.
  void prepare_for_link(GLuint program) const;

  /// Stores the binary of the linked `program` under `key`. Never fails: returns a warning
  /// for the caller to pass on the first time a store fails (then stores stop for this
  /// cache), "" otherwise.
  std::string store(const Sha256Digest& key, GLuint program, std::string_view notes);

  /// The warning of a directory that could not be created, once; "" afterwards.
  std::string take_setup_warning() { return std::exchange(setup_warning_, {}); }

 private:
  std::string path_of(const Sha256Digest& key) const;
  void trim();

  const gl::Api* gl_ = nullptr;
  std::string dir_;
  std::uint64_t max_bytes_ = 0;
  std::string driver_;              ///< vendor, renderer, version, as key fields
  std::vector<GLint> formats_;      ///< GL_PROGRAM_BINARY_FORMATS
  bool writable_ = true;            ///< false after the first failed store
  std::uint64_t temp_counter_ = 0;  ///< names this cache's temporary files apart
  std::string setup_warning_;
};

}  // namespace shadepipe::detail
