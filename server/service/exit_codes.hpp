// Process exit codes of every shadepipe command (documented in `shadepipe --help` and the
// README). A request error never ends `serve`; these are for one-shot commands.
#pragma once

#include <shadepipe/error.hpp>

namespace shadepipe::server {

enum ExitCode : int {
  kExitOk = 0,
  kExitRequest = 1,  ///< the request was invalid or past a limit
  kExitUsage = 2,    ///< bad command line
  kExitBackend = 3,  ///< no OpenGL context could be created
  kExitRender = 4,   ///< the render itself failed (GL error, shader compile)
  kExitIo = 5,       ///< a file could not be read or written
};

/// The exit code for an error of the given code.
inline int exit_code_for(ErrorCode code) {
  switch (code) {
    case ErrorCode::invalid_request:
    case ErrorCode::limit_exceeded:
    case ErrorCode::asset_denied:
    case ErrorCode::invalid_gltf:
    case ErrorCode::unsupported_format:
      return kExitRequest;
    case ErrorCode::backend_unavailable:
      return kExitBackend;
    case ErrorCode::io_error:
    case ErrorCode::image_decode:
      return kExitIo;
    default:
      return kExitRender;
  }
}

}  // namespace shadepipe::server
