#include "protocol/shader_errors.hpp"

#include <string>

namespace shadepipe::server {

using ojson = nlohmann::ordered_json;

ojson shader_failure_json(const Error& error) {
  if (!error.shader) return nullptr;
  const ShaderFailure& f = *error.shader;
  ojson errors = ojson::array();
  for (const ShaderDiagnostic& d : f.errors) {
    ojson e = ojson::object();
    if (d.line > 0) e["line"] = d.line;
    if (d.column > 0) e["column"] = d.column;
    e["severity"] = d.severity;
    e["message"] = d.message;
    errors.push_back(std::move(e));
  }
  return {{"stage", f.stage}, {"errors", std::move(errors)}, {"log", f.log}};
}

void add_shader_failure(ojson& error_object, const Error& error) {
  const ojson detail = shader_failure_json(error);
  if (detail.is_null()) return;
  for (const auto& [key, value] : detail.items()) error_object[key] = value;
}

void print_shader_failure(std::FILE* out, const Error& error) {
  if (!error.shader) return;
  const ShaderFailure& f = *error.shader;
  for (const ShaderDiagnostic& d : f.errors) {
    std::string where = "  " + f.stage;
    if (d.line > 0) where += ":" + std::to_string(d.line);
    if (d.column > 0) where += ":" + std::to_string(d.column);
    std::fprintf(out, "%s: %s: %s\n", where.c_str(), d.severity.c_str(), d.message.c_str());
  }
}

}  // namespace shadepipe::server
