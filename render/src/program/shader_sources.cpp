#include "program/shader_sources.hpp"

#include <fstream>
#include <sstream>

namespace shadepipe::detail {

Result<std::string> shader_source(std::string_view name, const std::string& override_dir) {
  if (!override_dir.empty()) {
    const std::string path = override_dir + "/" + std::string(name);
    std::ifstream in(path, std::ios::binary);
    if (!in)
      return make_error(ErrorCode::io_error,
                        "SHADEPIPE_SHADER_DIR is set but " + path + " cannot be read");
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
  }
  for (const EmbeddedShader& s : embedded_shaders())
    if (name == s.name) return std::string(s.text);
  return make_error(ErrorCode::internal, "no embedded shader named " + std::string(name));
}

}  // namespace shadepipe::detail
