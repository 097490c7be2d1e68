// Expected failures of the render library: a stable code, a message a user can act on, and
// where the problem came from (a JSON pointer, a glTF path, a shader stage). Broken
// invariants are asserts, not Errors.
#pragma once

#include <cassert>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace shadepipe {

/// Stable error codes. Their spellings (see to_string) are part of the wire protocol.
enum class ErrorCode {
  invalid_request,      ///< a field has the wrong type, an unknown name, or a bad value
  limit_exceeded,       ///< a value is past a configured limit (size, msaa, triangles...)
  backend_unavailable,  ///< a context backend could not be created (names backend and cause)
  gl_error,             ///< the GL driver reported an error or an incomplete framebuffer
  shader_compile,       ///< a GLSL stage failed to compile or link
  image_decode,         ///< bytes are not a decodable image
  image_encode,         ///< an image could not be encoded
  io_error,             ///< a file could not be read or written
  asset_denied,         ///< an asset path resolves outside the asset root
  invalid_gltf,         ///< a glTF asset is malformed or unsafe
  unsupported_format,   ///< an image format this build or host cannot read or write
  internal,             ///< a bug: please report it
};

/// The protocol spelling of a code, e.g. "invalid_request".
std::string_view to_string(ErrorCode code);

struct ShaderFailure;  // shader_diagnostics.hpp

struct Error {
  ErrorCode code = ErrorCode::internal;
  std::string message;
  /// Where the error came from: a JSON pointer into the request ("/lights/0/position"),
  /// empty when there is no better location.
  std::string path;
  /// For shader_compile: the stage, the diagnostics on the caller's own lines and the
  /// driver's log (include <shadepipe/shader_diagnostics.hpp> to read it); else null.
  std::shared_ptr<const ShaderFailure> shader;
};

/// A value or an Error. Small on purpose: C++20 has no std::expected.
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}      // NOLINT: implicit by design
  Result(Error error) : v_(std::move(error)) {}  // NOLINT: implicit by design
  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  T& value() & {
    assert(ok() && "Result::value() on an error");
    return std::get<0>(v_);
  }
  const T& value() const& {
    assert(ok() && "Result::value() on an error");
    return std::get<0>(v_);
  }
  T&& value() && {
    assert(ok() && "Result::value() on an error");
    return std::get<0>(std::move(v_));
  }
  const Error& error() const {
    assert(!ok() && "Result::error() on a value");
    return std::get<1>(v_);
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  std::variant<T, Error> v_;
};

/// Result of an operation with no value.
struct Ok {};
using Status = Result<Ok>;

inline Error make_error(ErrorCode code, std::string message, std::string path = {}) {
  Error e;
  e.code = code;
  e.message = std::move(message);
  e.path = std::move(path);
  return e;
}

}  // namespace shadepipe
