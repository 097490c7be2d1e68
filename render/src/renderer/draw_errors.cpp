#include "renderer/draw_errors.hpp"

#include <algorithm>

#include "gl/gl_api.hpp"

namespace shadepipe::detail {

const char* stage_name(GlStage stage) {
  switch (stage) {
    case GlStage::setup:
      return "frame setup (state reset, line width, point size, clear)";
    case GlStage::upload:
      return "upload";
    case GlStage::program:
      return "program bind and uniforms";
    case GlStage::textures:
      return "texture bind";
    case GlStage::draw:
      return "draw";
    case GlStage::readback:
      return "resolve and read back";
  }
  return "render";
}

std::string likely_cause(GLenum error, GlStage stage, bool custom_program) {
  if (error == GL_OUT_OF_MEMORY) return "the driver ran out of memory";
  switch (stage) {
    case GlStage::setup:
      if (error == GL_INVALID_VALUE)
        return "a line_width or point_size outside what this context supports";
      if (error == GL_INVALID_FRAMEBUFFER_OPERATION) return "the render target is incomplete";
      break;
    case GlStage::upload:
      if (error == GL_INVALID_VALUE)
        return "a size the driver refuses (an image or buffer too large for it, or empty)";
      if (error == GL_INVALID_ENUM) return "a format this context does not support";
      break;
    case GlStage::program:
      if (error == GL_INVALID_OPERATION)
        return "a uniform set with a type other than its declared one, or a program that "
               "cannot be used on this context";
      break;
    case GlStage::textures:
      if (error == GL_INVALID_OPERATION)
        return "a texture bound to a target other than the one it was made for";
      if (error == GL_INVALID_ENUM) return "a texture target this context does not support";
      break;
    case GlStage::draw:
      if (error == GL_INVALID_OPERATION)
        return custom_program ? "two samplers of different types on one texture unit, a "
                                "sampler reading an incomplete texture, or program state the "
                                "driver cannot draw with (a geometry or tessellation stage "
                                "expecting other primitives)"
                              : "vertex array or program state that does not fit the draw";
      if (error == GL_INVALID_FRAMEBUFFER_OPERATION) return "the render target is incomplete";
      if (error == GL_INVALID_VALUE) return "a vertex or index count the driver refuses";
      break;
    case GlStage::readback:
      if (error == GL_INVALID_FRAMEBUFFER_OPERATION)
        return "the render target is incomplete (or its samples cannot be resolved)";
      if (error == GL_INVALID_OPERATION)
        return "a resolve between buffers of different formats or sizes";
      break;
  }
  return {};
}

Error gl_stage_error(const std::vector<GLenum>& errors, GlStage stage, const GlSubject& subject) {
  std::string message = gl::error_names(errors) + " at the " + stage_name(stage);
  if (!subject.what.empty())
    message += " of " + subject.what + (subject.custom_program ? " (custom shaders)" : "");
  std::vector<std::string> causes;
  for (GLenum e : errors) {
    std::string cause = likely_cause(e, stage, subject.custom_program);
    if (!cause.empty() && std::find(causes.begin(), causes.end(), cause) == causes.end())
      causes.push_back(std::move(cause));
  }
  for (std::size_t i = 0; i < causes.size(); ++i)
    message += (i == 0 ? ": likely " : "; or ") + causes[i];
  return make_error(ErrorCode::gl_error, std::move(message), subject.path);
}

}  // namespace shadepipe::detail
