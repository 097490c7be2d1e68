// Reading one file beneath an asset root, with the checks every file reference of a request
// or an asset gets (api/REQUEST.md, "Assets"): for the files a request names outside glTF
// (textures), so that they are confined exactly as glTF files and buffers are.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <shadepipe/error.hpp>

namespace shadepipe {

/// Reads the regular file at `relative` beneath the directory `asset_root`: relative, no
/// `..`, no URI scheme, no NUL, no symlink or mount leading out (openat2 RESOLVE_BENEATH, or
/// the realpath fallback). Fails with asset_denied (an empty `asset_root`, a reference that
/// leaves it, a directory or a special file), io_error (missing, unreadable, or a root that
/// cannot be opened) or limit_exceeded (more than `max_bytes`). Error::path is left empty.
Result<std::vector<std::uint8_t>> read_asset_file(const std::string& asset_root,
                                                  std::string_view relative, std::size_t max_bytes);

}  // namespace shadepipe
