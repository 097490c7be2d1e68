// GL errors of a render, said so that a user can act on them. glGetError only gives a code
// (GL_INVALID_OPERATION), and a code alone does not say which of a frame's draws raised it,
// at what step, or why. The renderer checks for errors after each step of each draw (upload,
// program and uniforms, texture binding, the draw call) and at the frame's own steps; this
// file turns what a check found into the gl_error it reports: the subject (an object, a
// texture, the frame), the step, and the causes that code most likely has at that step.
// Without GL calls, so the messages are unit-tested.
#pragma once

#include <GL/glcorearb.h>

#include <string>
#include <vector>

#include <shadepipe/error.hpp>

namespace shadepipe::detail {

/// The step of a render a GL error check follows.
enum class GlStage {
  setup,     ///< the frame's state reset, line width, point size and clear
  upload,    ///< a mesh's vertex and index buffers, or a texture's image
  program,   ///< binding the program and setting its uniforms
  textures,  ///< binding the textures of the program's samplers
  draw,      ///< the draw call
  readback,  ///< the MSAA resolve and reading the image back
};

/// "upload", "program bind and uniforms", ...
const char* stage_name(GlStage stage);

/// What a check was about: its JSON pointer ("/objects/2", "/textures/uTex"; empty for the
/// frame) and how the message names it ("object 2 (\"teapot\")", "texture \"uTex\"").
struct GlSubject {
  std::string path;
  std::string what;
  bool custom_program = false;  ///< an object drawn with custom shaders
};

/// The likely causes of `error` at `stage`; "" when there is nothing better to say than the
/// code.
std::string likely_cause(GLenum error, GlStage stage, bool custom_program);

/// The gl_error for `errors` (non-empty) raised at `stage` of `subject`, e.g.
/// "GL_INVALID_OPERATION at the draw of object 2 (\"teapot\", custom shaders): likely two
/// samplers of different types on one texture unit, or a sampler reading an incomplete
/// texture", with the subject's path.
Error gl_stage_error(const std::vector<GLenum>& errors, GlStage stage, const GlSubject& subject);

}  // namespace shadepipe::detail
