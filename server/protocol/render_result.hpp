// What a render or a compare produced, as the replies carry it: the PNG bytes, the image's
// size, the renderer's statistics, its warnings and the shader interfaces it bound. Plain
// data, filled by the service (service/render_service.hpp) and encoded by protocol/reply.hpp
// and protocol/compare_report.hpp.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <shadepipe/accuracy.hpp>
#include <shadepipe/compare.hpp>
#include <shadepipe/image_codec.hpp>
#include <shadepipe/renderer.hpp>

namespace shadepipe::server {

struct RenderResult {
  std::vector<std::uint8_t> png;  ///< the encoded image: PNG, or `format` when another
  ImageFormat format = ImageFormat::png;
  int width = 0, height = 0;
  RenderStats stats;
  double encode_ms = 0;
  std::string backend;                ///< the backend that served, or "reference"
  std::string profile;                ///< "core" or "compatibility"; "" for the reference renderer
  std::vector<std::string> warnings;  ///< RenderOutput::warnings
  /// RenderOutput::interfaces: the reply's "interface" (empty: built-in draws only).
  std::vector<std::string> interfaces;
  /// What the accuracy model chose (a request with "accuracy"): the reply's stats.accuracy.
  std::optional<AccuracyPlan> accuracy;
};

/// The outcome of "op": "compare".
struct CompareOutcome {
  RenderResult candidate;  ///< with the candidate's PNG
  RenderResult reference;  ///< with a PNG only when the request asked for it
  /// "reference": {"image": ...}: the format of the stored reference image (no render).
  std::optional<ImageFormat> reference_file;
  CompareResult metrics;              ///< error_map included
  std::vector<std::uint8_t> heatmap;  ///< PNG, when the request asked for it
};

}  // namespace shadepipe::server
