// Keeping Mesa's shader disk cache from killing the process on a full disk.
//
// Mesa's multi-file shader cache maps its index (DIR/mesa_shader_cache/index, 1,310,728
// bytes) MAP_SHARED after only ftruncate()ing it when Mesa was built without
// posix_fallocate, as Debian 12's Mesa 22.3 is: the file is sparse, and on a full file
// system the first store into the index touches a hole and the process dies of SIGBUS
// (every render worker, on its first compile). Allocating the index for real before any
// context exists removes the holes; when the disk cannot hold it, Mesa's disk cache is
// turned off for this process instead (MESA_SHADER_CACHE_DISABLE=true), which costs compile
// time only. Entry files are written with write(), whose ENOSPC Mesa handles.
#pragma once

#include <string>

namespace shadepipe::server {

/// Resolves Mesa's cache directory as Mesa does (MESA_SHADER_CACHE_DIR, the deprecated
/// MESA_GLSL_CACHE_DIR, XDG_CACHE_HOME, then the user's ~/.cache), creates it and its index
/// file if missing, and fully allocates the index; on failure sets
/// MESA_SHADER_CACHE_DISABLE=true. Does nothing when the environment already disables the
/// cache. Call after the environment is final and before the first GL context of the
/// process (workers forked later inherit the result).
void make_mesa_disk_cache_safe();

/// The folder Mesa's disk cache writes to (resolved as make_mesa_disk_cache_safe does), or
/// "" when the environment disables the cache or there is no folder to resolve.
std::string mesa_disk_cache_dir();

}  // namespace shadepipe::server
