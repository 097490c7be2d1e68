// A comparison as data and as text: the compare reply (api/COMPARE.md) and the
// human-readable report of `shadepipe compare`. One place, so that the CLI, the service and
// `grade --in-process` spell every field and metric the same way.
#pragma once

#include <cstdio>

#include <nlohmann/json.hpp>

#include <shadepipe/compare.hpp>

#include "protocol/render_result.hpp"
#include "protocol/reply.hpp"

namespace shadepipe::server {

/// {"width", "height", "channels", "max_error", "max_levels", "max_error_at", "mean_error",
///  "rmse", "psnr" (null when identical), "per_channel", "fail_pixels", "fail_percent",
///  "warn_pixels", "warn_percent"}; errors in [0, 1] units.
nlohmann::ordered_json metrics_json(const CompareResult& result);

/// The tolerances as the request spells them ("fail", "fail_percent", ...); infinite hard
/// limits are left out.
nlohmann::ordered_json tolerance_json(const CompareOptions& options);

/// A compare's reply body (reply.hpp): the candidate's render fields (width, height,
/// backend, profile, warnings, interface, as for a render), then {"verdict", "metrics",
/// "tolerance"}; the images are "image" (the candidate), then "heatmap" and "reference" when the
/// outcome has them.
ReplyBody compare_reply_body(const CompareOutcome& outcome, const CompareOptions& tolerance);

/// A few lines for a terminal, ending with the verdict in capitals.
void print_report(std::FILE* out, const CompareResult& result, const CompareOptions& options);

}  // namespace shadepipe::server
