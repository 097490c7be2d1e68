// Reading files beneath a directory that the client must not be able to leave.
//
// Every file a request reaches (a .glb named by `{"file": ...}`, a buffer URI inside a
// .gltf) goes through AssetRoot. A reference is first checked as text (relative, no `..`,
// no scheme, no NUL, not a directory), then opened relative to a directory descriptor of
// the root with openat2(RESOLVE_BENEATH), which makes the kernel refuse any symlink or
// mount crossing that leads out. Where openat2 is missing (kernels before 5.6, seccomp
// filters) the fallback resolves the path with realpath, checks that it stays beneath the
// root's real path, and opens the result with O_NOFOLLOW; it is only as strong as the root
// is protected from concurrent writers (api/REQUEST.md, "Assets").
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <shadepipe/error.hpp>

namespace shadepipe {

/// Identity and version of a file that was read: a cache entry built from it is stale once
/// any of these change.
struct FileStamp {
  std::string path;  ///< relative to the root, as opened
  std::uint64_t device = 0, inode = 0, size = 0;
  std::int64_t mtime_ns = 0;
  bool operator==(const FileStamp&) const = default;
};

/// Checks `reference` as text: non-empty, relative, no NUL, no `..` component, no URI
/// scheme (`file:`, `http:`...), and not naming a directory (`.`, a trailing `/`). Fails
/// with asset_denied and a reason; `path` is copied into the Error.
Status check_relative_reference(std::string_view reference, const std::string& path = {});

/// `dir` joined with `name` by one `/`; `name` alone when `dir` is empty.
std::string join_relative(std::string_view dir, std::string_view name);

/// The directory part of a relative path ("models/cube.gltf" -> "models", "a.glb" -> "").
std::string parent_of(std::string_view relative);

class AssetRoot {
 public:
  /// Opens the root directory. Fails with io_error when `dir` is empty, missing or not a
  /// directory. `use_openat2 = false` forces the realpath fallback (for tests).
  static Result<AssetRoot> open(const std::string& dir, bool use_openat2 = true);

  AssetRoot(AssetRoot&& other) noexcept;
  AssetRoot& operator=(AssetRoot&& other) noexcept;
  AssetRoot(const AssetRoot&) = delete;
  AssetRoot& operator=(const AssetRoot&) = delete;
  ~AssetRoot();

  /// Reads the regular file at `relative` (checked with check_relative_reference). Fails
  /// with asset_denied (outside the root, a symlink out, a directory, not a regular file),
  /// io_error (missing, unreadable) or limit_exceeded (larger than `max_bytes`). Fills
  /// `stamp` when given.
  Result<std::vector<std::uint8_t>> read(std::string_view relative, std::size_t max_bytes,
                                         FileStamp* stamp = nullptr) const;

  /// The stamp of the file at `relative`, with the same checks as read.
  Result<FileStamp> stamp(std::string_view relative) const;

  /// The root's real path (symlinks resolved).
  const std::string& real_path() const { return real_; }

 private:
  AssetRoot(int fd, std::string real, bool use_openat2)
      : fd_(fd), real_(std::move(real)), use_openat2_(use_openat2) {}
  Result<int> open_file(std::string_view relative) const;

  int fd_ = -1;
  std::string real_;
  bool use_openat2_ = true;
};

}  // namespace shadepipe
