#include <shadepipe/error.hpp>

namespace shadepipe {

std::string_view to_string(ErrorCode code) {
  switch (code) {
    case ErrorCode::invalid_request:
      return "invalid_request";
    case ErrorCode::limit_exceeded:
      return "limit_exceeded";
    case ErrorCode::backend_unavailable:
      return "backend_unavailable";
    case ErrorCode::gl_error:
      return "gl_error";
    case ErrorCode::shader_compile:
      return "shader_compile";
    case ErrorCode::image_decode:
      return "image_decode";
    case ErrorCode::image_encode:
      return "image_encode";
    case ErrorCode::io_error:
      return "io_error";
    case ErrorCode::asset_denied:
      return "asset_denied";
    case ErrorCode::invalid_gltf:
      return "invalid_gltf";
    case ErrorCode::unsupported_format:
      return "unsupported_format";
    case ErrorCode::internal:
      return "internal";
  }
  return "internal";
}

}  // namespace shadepipe
