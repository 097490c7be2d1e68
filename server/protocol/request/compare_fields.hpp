// The request fields of "op": "compare" (api/COMPARE.md): "reference", "tolerance",
// "heatmap" and "reference_image", and the request that renders the reference. The request
// top level (request.cpp) reads them, then parses the reference request itself.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <shadepipe/compare.hpp>
#include <shadepipe/scene.hpp>

namespace shadepipe::server {

/// What "op": "compare" asks for besides the candidate scene (Request::scene).
struct CompareSpec {
  Scene reference;                ///< the reference configuration of the same scene
  std::string reference_backend;  ///< "" (the GL context) or "reference" (float64)
  CompareOptions tolerance;
  bool heatmap = false;          ///< also return a diff heatmap PNG
  double heatmap_scale = 0.0;    ///< the error drawn at full intensity; 0: the largest error
  bool reference_image = false;  ///< also return the reference image
  /// "reference": {"image": {"blob": N} | {"file": PATH}}: a stored reference image (PNG,
  /// EXR, TIFF or JPEG, told by its signature) instead of a configuration to render; its
  /// bytes, checked here up to the signature and the size limit, decoded by the worker.
  std::optional<std::vector<std::uint8_t>> reference_file;
  std::string reference_file_path;  ///< the pointer of its "blob" or "file" field
};

struct RequestLimits;
struct ParseContext;

/// The top-level request fields of the compare op.
inline constexpr const char* kCompareFields[] = {"reference", "tolerance", "heatmap",
                                                 "reference_image"};

/// The request that renders a compare request's reference: the request without its compare
/// fields, with "reference" applied as a JSON merge patch (RFC 7386), or, when there is no
/// "reference", with every "shaders" removed (the built-in model).
nlohmann::json reference_request(const nlohmann::json& j);

namespace request_detail {

/// The compare fields of the request `j`. For another op (`compare` false) there must be
/// none, and the result is nullopt. For the compare op, everything but the reference scene,
/// which the caller parses from reference_request(j). Throws json_reader::JsonFailure
/// (invalid_request) with the JSON pointer of the offending value.
/// A reference image's bytes come from `blobs` or from a file beneath context.asset_root,
/// at most limits.max_asset_bytes.
std::optional<CompareSpec> read_compare_fields(const nlohmann::json& j, bool compare,
                                               const RequestLimits& limits,
                                               std::span<const std::span<const std::uint8_t>> blobs,
                                               const ParseContext& context);

}  // namespace request_detail
}  // namespace shadepipe::server
