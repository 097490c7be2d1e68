// The request's "shaders" (api/SHADERS.md), at the top level and per object: GLSL sources,
// uniform values and attribute names, mapped onto the scene model's CustomShaders. The
// request top level (request.cpp) calls this once the scene is read; everything is checked
// with the same care as the rest of the request (JSON pointers, limits).
//
// Throws json_reader::JsonFailure, which parse_request catches.
#pragma once

#include <cstddef>
#include <span>
#include <string_view>

#include <nlohmann/json.hpp>

#include <shadepipe/scene.hpp>

namespace shadepipe::server::request_detail {

/// A name GLSL's uniform interface knows: identifiers joined by ".", each with any number
/// of "[index]" ("uTex", "material.diffuse", "uLights[2].position"). gl_ names are not
/// refused here.
bool valid_uniform_name(std::string_view s);

/// Reads "shaders" of the request `j` into `scene`: the top-level one into scene.shaders,
/// and each entry of "objects" into every scene object it expanded into
/// (`object_sources[k]` is the entry scene object k came from). Refuses a source over
/// `max_shader_bytes` with limit_exceeded, anything else malformed with invalid_request.
void read_custom_shaders(const nlohmann::json& j, std::size_t max_shader_bytes,
                         std::span<const std::size_t> object_sources, Scene& scene);

}  // namespace shadepipe::server::request_detail
