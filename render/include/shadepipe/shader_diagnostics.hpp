// Structured shader compile and link failures: which stage, each diagnostic with its line
// and column in the source as the caller wrote it, and the driver's whole log. An Error with
// code shader_compile carries one of these in Error::shader.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace shadepipe {

struct ShaderDiagnostic {
  int line = 0;    ///< 1-based line in the caller's source; 0 when the driver gave none
  int column = 0;  ///< 1-based column; 0 when the driver gave none
  std::string severity = "error";  ///< "error" or "warning"
  std::string message;
};

struct ShaderFailure {
  std::string stage;                     ///< "vertex", "fragment" or "link"
  std::vector<ShaderDiagnostic> errors;  ///< in the order the driver reported them
  std::string log;                       ///< the driver's info log, unchanged
};

/// Parses a GLSL info log into diagnostics. Understands Mesa's "0:12(5): error: ...",
/// NVIDIA's "0(12) : error C1008: ..." and the "ERROR: 0:12: ..." form of glslang, AMD and
/// Intel on Windows; a line in none of these forms becomes a diagnostic without a line (so
/// that nothing a driver says is lost). Reported line numbers are shifted by -line_offset
/// (the number of lines prepended to the caller's source) and dropped to 0 when they then
/// point into the prepended text.
std::vector<ShaderDiagnostic> parse_info_log(std::string_view log, int line_offset = 0);

}  // namespace shadepipe
