// The request fields of custom shaders and of "op": "compare" (api/SHADERS.md,
// api/COMPARE.md): "shaders" at the top level and per object, and the compare op's
// "reference", "tolerance", "heatmap" and "reference_image". parse_request calls
// parse_custom_fields once the scene is read; everything here is checked with the same
// care as the rest of the request (JSON pointers, limits).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include <nlohmann/json.hpp>

#include <shadepipe/compare.hpp>
#include <shadepipe/error.hpp>
#include <shadepipe/scene.hpp>

namespace shadepipe::server {

struct Request;
struct RequestLimits;
struct ParseContext;
/// As in request.hpp: the blobs that followed the request's header.
using Blobs = std::span<const std::span<const std::uint8_t>>;

/// What "op": "compare" asks for besides the candidate scene (Request::scene).
struct CompareSpec {
  Scene reference;                ///< the reference configuration of the same scene
  std::string reference_backend;  ///< "" (the GL context) or "reference" (float64)
  CompareOptions tolerance;
  bool heatmap = false;          ///< also return a diff heatmap PNG
  double heatmap_scale = 0.0;    ///< the error drawn at full intensity; 0: the largest error
  bool reference_image = false;  ///< also return the reference image
};

/// The top-level request fields this file reads (for the request's field table).
inline constexpr const char* kCompareFields[] = {"reference", "tolerance", "heatmap",
                                                 "reference_image"};

/// Reads "shaders" (top level and per object: every scene object an entry of "objects"
/// expanded into gets its shaders) into r.scene, and for op compare the reference
/// configuration (parsed with the same blobs and context) and tolerances into r.compare.
/// `j` is the whole request, already checked by parse_request for everything else. Fails
/// with invalid_request (or limit_exceeded for a source over limits.max_shader_bytes) with
/// the JSON pointer of the offending value.
Status parse_custom_fields(const nlohmann::json& j, const RequestLimits& limits, Blobs blobs,
                           const ParseContext& context, Request& r);

/// The request that renders a compare request's reference: the request without its compare
/// fields, with "reference" applied as a JSON merge patch (RFC 7386), or, when there is no
/// "reference", with every "shaders" removed (the built-in model).
nlohmann::json reference_request(const nlohmann::json& j);

}  // namespace shadepipe::server
