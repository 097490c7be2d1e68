#include "gl/gl_api.hpp"

namespace shadepipe::gl {

std::string Api::load(const ProcLoader& loader) {
#define SHADEPIPE_GL_LOAD(type, name)                \
  name = reinterpret_cast<type>(loader("gl" #name)); \
  if (name == nullptr) return "gl" #name;
  SHADEPIPE_GL_FUNCTIONS(SHADEPIPE_GL_LOAD)
#undef SHADEPIPE_GL_LOAD
#define SHADEPIPE_GL_LOAD_OPTIONAL(type, name) name = reinterpret_cast<type>(loader("gl" #name));
  SHADEPIPE_GL_OPTIONAL_FUNCTIONS(SHADEPIPE_GL_LOAD_OPTIONAL)
#undef SHADEPIPE_GL_LOAD_OPTIONAL
  return {};
}

std::string error_name(GLenum e) {
  switch (e) {
    case GL_INVALID_ENUM:
      return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE:
      return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION:
      return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION:
      return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY:
      return "GL_OUT_OF_MEMORY";
    default: {
      static constexpr char kHex[] = "0123456789abcdef";
      std::string hex;
      for (int shift = 12; shift >= 0; shift -= 4) hex += kHex[(e >> shift) & 0xfu];
      return "GL error 0x" + hex;
    }
  }
}

std::vector<GLenum> take_errors(const Api& gl) {
  std::vector<GLenum> out;
  for (int i = 0; i < 16; ++i) {
    const GLenum e = gl.GetError();
    if (e == GL_NO_ERROR) break;
    out.push_back(e);
  }
  return out;
}

std::string error_names(const std::vector<GLenum>& errors) {
  std::string out;
  for (GLenum e : errors) {
    if (!out.empty()) out += ", ";
    out += error_name(e);
  }
  return out;
}

std::string drain_errors(const Api& gl) {
  return error_names(take_errors(gl));
}

}  // namespace shadepipe::gl
