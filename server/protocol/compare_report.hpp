// A comparison as data and as text: the "metrics" object of a compare reply (api/COMPARE.md)
// and the human-readable report of `shadepipe compare`. One place, so that the CLI, the
// service and the grader spell every metric the same way.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <shadepipe/compare.hpp>

#include "protocol/render_result.hpp"
#include "protocol/request.hpp"

namespace shadepipe::server {

/// {"width", "height", "channels", "max_error", "max_levels", "max_error_at", "mean_error",
///  "rmse", "psnr" (null when identical), "per_channel", "fail_pixels", "fail_percent",
///  "warn_pixels", "warn_percent"}; errors in [0, 1] units.
nlohmann::ordered_json metrics_json(const CompareResult& result);

/// The tolerances as the request spells them ("fail", "fail_percent", ...); infinite hard
/// limits are left out.
nlohmann::ordered_json tolerance_json(const CompareOptions& options);

/// A compare reply without "id", "ok" and "stats": {"verdict", "metrics", "tolerance",
/// "warnings", "candidate": {"backend", "profile"}, "reference": {...}, "blobs"} and the
/// blobs (image, then diff and reference when asked for); with base64 encoding the images
/// are "image", "diff", "reference" strings in the header and there are no blobs.
struct CompareReplyParts {
  nlohmann::ordered_json header;
  std::vector<std::string> blobs;
};
CompareReplyParts compare_reply_parts(const CompareOutcome& outcome, const CompareSpec& spec,
                                      OutputOptions::Encoding encoding);

/// The candidate's and the reference's render stats summed, as one RenderResult's.
RenderResult combined_stats(const CompareOutcome& outcome);

/// A few lines for a terminal, ending with the verdict in capitals.
void print_report(std::FILE* out, const CompareResult& result, const CompareOptions& options);

}  // namespace shadepipe::server
