// Move-only owners of GL object names. Copy is deleted, move is noexcept and leaves the
// source empty (name 0), the destructor deletes the object. Every GL object the renderer
// creates lives in one of these, so an early error return never leaks GL state.
#pragma once

#include <utility>

#include "gl/gl_api.hpp"

namespace shadepipe::gl {

template <class Traits>
class Handle {
 public:
  Handle() = default;  ///< the explicit not-yet-created state
  Handle(const Api& gl, GLuint name) : gl_(&gl), name_(name) {}
  ~Handle() { reset(); }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& other) noexcept
      : gl_(std::exchange(other.gl_, nullptr)), name_(std::exchange(other.name_, 0)) {}
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      reset();
      gl_ = std::exchange(other.gl_, nullptr);
      name_ = std::exchange(other.name_, 0);
    }
    return *this;
  }

  /// Creates a new object with the traits' generator.
  static Handle create(const Api& gl) { return Handle(gl, Traits::create(gl)); }

  GLuint get() const { return name_; }
  explicit operator bool() const { return name_ != 0; }
  void reset() {
    if (name_ != 0 && gl_ != nullptr) Traits::destroy(*gl_, name_);
    name_ = 0;
  }

 private:
  const Api* gl_ = nullptr;
  GLuint name_ = 0;
};

struct BufferTraits {
  static GLuint create(const Api& gl) {
    GLuint n = 0;
    gl.GenBuffers(1, &n);
    return n;
  }
  static void destroy(const Api& gl, GLuint n) { gl.DeleteBuffers(1, &n); }
};
struct VertexArrayTraits {
  static GLuint create(const Api& gl) {
    GLuint n = 0;
    gl.GenVertexArrays(1, &n);
    return n;
  }
  static void destroy(const Api& gl, GLuint n) { gl.DeleteVertexArrays(1, &n); }
};
struct FramebufferTraits {
  static GLuint create(const Api& gl) {
    GLuint n = 0;
    gl.GenFramebuffers(1, &n);
    return n;
  }
  static void destroy(const Api& gl, GLuint n) { gl.DeleteFramebuffers(1, &n); }
};
struct RenderbufferTraits {
  static GLuint create(const Api& gl) {
    GLuint n = 0;
    gl.GenRenderbuffers(1, &n);
    return n;
  }
  static void destroy(const Api& gl, GLuint n) { gl.DeleteRenderbuffers(1, &n); }
};
struct TextureTraits {
  static GLuint create(const Api& gl) {
    GLuint n = 0;
    gl.GenTextures(1, &n);
    return n;
  }
  static void destroy(const Api& gl, GLuint n) { gl.DeleteTextures(1, &n); }
};
struct ProgramTraits {
  static GLuint create(const Api& gl) { return gl.CreateProgram(); }
  static void destroy(const Api& gl, GLuint n) { gl.DeleteProgram(n); }
};
struct ShaderTraits {
  static void destroy(const Api& gl, GLuint n) { gl.DeleteShader(n); }
};

using Buffer = Handle<BufferTraits>;
using VertexArray = Handle<VertexArrayTraits>;
using Framebuffer = Handle<FramebufferTraits>;
using Renderbuffer = Handle<RenderbufferTraits>;
using Texture = Handle<TextureTraits>;
using Program = Handle<ProgramTraits>;
using Shader = Handle<ShaderTraits>;  ///< created with Api::CreateShader(stage)

}  // namespace shadepipe::gl
