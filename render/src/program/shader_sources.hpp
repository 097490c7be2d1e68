// Access to the GLSL sources under shaders/, embedded at build time by
// cmake/EmbedShaders.cmake. Setting SHADEPIPE_SHADER_DIR makes the renderer read them from
// that directory instead (a development override: edit a shader, rerun, no rebuild).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <shadepipe/error.hpp>

namespace shadepipe::detail {

struct EmbeddedShader {
  const char* name;
  const char* text;
};

/// Every embedded shader file, by file name ("lighting.glsl").
const std::vector<EmbeddedShader>& embedded_shaders();

/// The source of one shader file: from `override_dir` when it is not empty, else embedded.
Result<std::string> shader_source(std::string_view name, const std::string& override_dir);

}  // namespace shadepipe::detail
