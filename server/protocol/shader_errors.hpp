// A shader compile or link failure (Error::shader) as reply fields and as terminal text.
// The reply's error object gains "stage", "errors" ([{"line", "column", "severity",
// "message"}], line and column only where the driver gave them) and "log" (api/SHADERS.md).
#pragma once

#include <cstdio>

#include <nlohmann/json.hpp>

#include <shadepipe/error.hpp>
#include <shadepipe/shader_diagnostics.hpp>

namespace shadepipe::server {

/// {"stage", "errors", "log"}; null when the error carries no shader detail.
nlohmann::ordered_json shader_failure_json(const Error& error);

/// Adds shader_failure_json's fields to an error object in place (no-op without detail).
void add_shader_failure(nlohmann::ordered_json& error_object, const Error& error);

/// One line per diagnostic, "  fragment:12:5: error: message", indented.
void print_shader_failure(std::FILE* out, const Error& error);

}  // namespace shadepipe::server
