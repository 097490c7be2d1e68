#include "protocol/compare_report.hpp"

#include <cmath>

namespace shadepipe::server {

namespace {

using ojson = nlohmann::ordered_json;

constexpr const char* kChannels[] = {"r", "g", "b", "a"};

/// Rounded to 9 significant digits: enough for any 8-bit ratio, no float noise.
double tidy(double v) {
  if (!std::isfinite(v) || v == 0.0) return v;
  const double scale = std::pow(10.0, 8 - std::floor(std::log10(std::abs(v))));
  return std::round(v * scale) / scale;
}

}  // namespace

ojson metrics_json(const CompareResult& r) {
  ojson per_channel = ojson::object();
  for (int c = 0; c < r.channels; ++c)
    per_channel[kChannels[c]] = {{"max", tidy(r.channel[c].max)},
                                 {"mean", tidy(r.channel[c].mean)}};
  return {{"width", r.width},
          {"height", r.height},
          {"channels", r.channels},
          {"max_error", tidy(r.max_error)},
          {"max_levels", static_cast<int>(std::lround(r.max_error * 255.0))},
          {"max_error_at", {{"x", r.max_x}, {"y", r.max_y}, {"channel", kChannels[r.max_channel]}}},
          {"mean_error", tidy(r.mean_error)},
          {"rmse", tidy(r.rmse)},
          {"psnr", std::isfinite(r.psnr) ? ojson(tidy(r.psnr)) : ojson(nullptr)},
          {"per_channel", per_channel},
          {"fail_pixels", r.fail_pixels},
          {"fail_percent", tidy(r.fail_percent)},
          {"warn_pixels", r.warn_pixels},
          {"warn_percent", tidy(r.warn_percent)}};
}

ojson tolerance_json(const CompareOptions& o) {
  ojson j = {{"fail", o.fail}, {"fail_percent", o.fail_percent}};
  if (std::isfinite(o.hard_fail)) j["hard_fail"] = o.hard_fail;
  j["warn"] = o.warn;
  j["warn_percent"] = o.warn_percent;
  if (std::isfinite(o.hard_warn)) j["hard_warn"] = o.hard_warn;
  j["shift"] = o.shift_tolerance;
  j["alpha"] = o.compare_alpha;
  return j;
}

ReplyBody compare_reply_body(const CompareOutcome& o, const CompareOptions& tolerance) {
  ReplyBody body = render_reply_body(o.candidate);
  body.fields["verdict"] = std::string(to_string(o.metrics.verdict));
  body.fields["metrics"] = metrics_json(o.metrics);
  body.fields["tolerance"] = tolerance_json(tolerance);
  if (!o.heatmap.empty()) body.images.push_back({"heatmap", {o.heatmap.begin(), o.heatmap.end()}});
  if (!o.reference.png.empty())
    body.images.push_back({"reference",
                           {o.reference.png.begin(), o.reference.png.end()},
                           std::string(mime_type(o.reference.format))});
  return body;
}

void print_report(std::FILE* out, const CompareResult& r, const CompareOptions& o) {
  std::fprintf(out, "  %dx%d, %d channels%s\n", r.width, r.height, r.channels,
               o.shift_tolerance > 0
                   ? (", edges may move " + std::to_string(o.shift_tolerance) + " px").c_str()
                   : "");
  std::fprintf(out, "  max error   %.6g (%ld/255) at (%d, %d) channel %s\n", r.max_error,
               std::lround(r.max_error * 255.0), r.max_x, r.max_y, kChannels[r.max_channel]);
  std::fprintf(
      out, "  mean error  %.6g   RMSE %.6g   PSNR %s\n", r.mean_error, r.rmse,
      std::isfinite(r.psnr) ? (std::to_string(r.psnr) + " dB").c_str() : "inf (identical)");
  std::fprintf(out, "  per channel max/mean:");
  for (int c = 0; c < r.channels; ++c)
    std::fprintf(out, " %s %.4g/%.4g", kChannels[c], r.channel[c].max, r.channel[c].mean);
  std::fprintf(out, "\n  over fail %.6g: %llu pixels (%.4g%%, %.4g%% allowed)\n", o.fail,
               static_cast<unsigned long long>(r.fail_pixels), r.fail_percent, o.fail_percent);
  std::fprintf(out, "  over warn %.6g: %llu pixels (%.4g%%, %.4g%% allowed)\n", o.warn,
               static_cast<unsigned long long>(r.warn_pixels), r.warn_percent, o.warn_percent);
  const char* verdict = r.verdict == Verdict::pass   ? "PASS"
                        : r.verdict == Verdict::warn ? "WARNING"
                                                     : "FAILURE";
  std::fprintf(out, "%s\n", verdict);
}

}  // namespace shadepipe::server
